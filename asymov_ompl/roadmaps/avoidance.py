"""What a moving robot must avoid in its context, and the test of a configuration against it: the
collision rule (scene/collision_rule.py) applied to one world, written once for the planner. The
geometric layer (validation in the search, with its caches) and post-processing (smoothing each
trajectory where the plan has the world at that step) both describe the world and the mover's
history here and get the same bodies and exemptions; the independent validator has its own
(checker/validate.py).

A world: the placed objects at their sites, the other robots (or composed robots) at their
configurations, each with the site its object was just taken from when it has not moved since.
The mover's history (`Holding`): the site it just took its object from, the site it brings it to
to put it there next. The rule: the mover's body avoids every body; its carried object does not
avoid the objects stacked below those two sites (held above them), nor the loads of other robots
that were just taken from another level of the column it just took its own from (held one above
the other).
"""
from __future__ import annotations

import math
from collections.abc import Hashable, Mapping
from dataclasses import dataclass

import numpy as np

from ..scene.collision_rule import held_above, held_apart
from ..scene.model import Pose
from .roadmap_set import RoadmapSet


@dataclass(frozen=True)
class Holding:
    """A composed robot's own history, as the collision rule reads it (None: not so)."""
    took_from: str | None = None  # the site its object was just taken from (not moved since)
    puts_on: str | None = None  # the site it brings its object to, to put it there next


@dataclass(frozen=True)
class Other:
    """Another robot where it stands: its roadmap, configuration, a hashable name of that
    configuration (a roadmap node, the configuration itself) and the site its object was just
    taken from when it has not moved since (None otherwise, and for a robot that holds nothing)."""
    key: str
    q: tuple
    ref: Hashable
    took_from: str | None = None


class Avoided:
    """One body the mover must avoid: an object at its site, another robot (whole, or its body
    and its load as two entries of one name when its load was just taken). A plain class with
    slots: the search reads these in its innermost loops."""

    __slots__ = ("name", "shapes", "pose", "tag", "held_passes", "for_put", "kind", "site")

    def __init__(self, name: str, shapes, pose: Pose | None, tag: tuple, held_passes: bool,
                 for_put: bool = False):
        self.name = name  # the PDDL entity
        self.shapes = shapes  # scene shapes in the entity's frame, or an arm's Solids (placed in the world)
        self.pose = pose  # the entity's frame (None for Solids)
        self.tag = tag  # ("site", name, site) | ("node"|"body", name, key, ref) | ("load", name, key, ref, site)
        self.held_passes = held_passes  # the mover's carried object passes above or below it: its body counts
        self.for_put = for_put  # ... only because the mover brings its object to be put above it
        self.kind = tag[0]
        self.site = tag[2] if tag[0] == "site" else None

    def blocks(self, body_hit: bool, held_hit: bool) -> bool:
        """Whether contacts of the mover's body and of its carried object with this body block it."""
        return body_hit or (held_hit and not self.held_passes)

    def __repr__(self) -> str:
        return f"Avoided({self.tag!r}, held_passes={self.held_passes}, for_put={self.for_put})"


def avoided(rm: RoadmapSet, mover: str, placed: Mapping[str, str], others: Mapping[str, Other],
            holding: Holding = Holding()) -> list[Avoided]:
    """Every body the mover avoids in the world (`placed`: object -> site, `others`: robot ->
    where it is), with the exemptions of its carried object, in the order of the entities' names."""
    sites = {p.name: p for p in rm.scene.placements}
    at = {o: sites[s] for o, s in placed.items()}
    took = [sites[holding.took_from]] if holding.took_from is not None else []
    above = held_above(at, took)
    for_put = (held_above(at, [sites[holding.puts_on]]) - above) if holding.puts_on is not None else set()
    out = []
    for name in sorted(set(placed) | set(others)):
        if name == mover:
            continue
        if name in placed:
            obj = rm.scene.object(rm.vocab.entity_of[name])
            out.append(Avoided(name, tuple(obj.shapes), sites[placed[name]].pose, ("site", name, placed[name]),
                               name in above or name in for_put, name in for_put))
            continue
        o = others[name]
        if o.took_from is None:
            out.append(Avoided(name, *rm.placed(o.key, o.q), ("node", name, o.key, o.ref), False))
            continue
        apart = bool(took) and held_apart(took[0], sites[o.took_from])
        out.append(Avoided(name, *rm.placed(o.key, o.q, "body"), ("body", name, o.key, o.ref), False))
        out.append(Avoided(name, *rm.placed(o.key, o.q, "held"), ("load", name, o.key, o.ref, o.took_from), apart))
    return out


def blockers(checker, states: np.ndarray, bodies: list[Avoided]) -> list[str]:
    """The names of the bodies that block the mover (checked by `checker`, the roadmap's context
    checker) at any of `states`, in the bodies' order."""
    if not bodies:
        return []
    hits = checker.part_hits(states, [(i, b.shapes, b.pose) for i, b in enumerate(bodies)])
    body, held = hits.get("body", set()), hits.get("held", set())
    out = []
    for i, b in enumerate(bodies):
        if b.blocks(i in body, i in held) and b.name not in out:
            out.append(b.name)
    return out


def config_validity(rm: RoadmapSet, key: str, static, bodies: list[Avoided]):
    """`valid(*q)`: one configuration of the mover on roadmap `key` free of the static world
    (`static`, for the footprint as the roadmap checks it) and of the bodies. On a planar roadmap
    a configuration whose every part's bounding disc is clear of every body's shapes' discs is
    free without asking coal (the common case when smoothing)."""
    checker = rm.context_checker(key)
    if rm.is_arm(key):
        def valid_arm(*q):
            return static.is_valid(*q) and not blockers(checker, np.array([q], dtype=float), bodies)

        return valid_arm
    # every part against every body's shapes by their bounding discs (an arm's geometries by the
    # discs of their shadows), coal only where the discs meet: blockers() for one configuration.
    # Only the pairs whose contact blocks are kept (a carried object passing above a body may
    # touch it: `blocks` is an "or" of one part's contact each), and the first contact decides.
    table = checker.pair_table([(i, b.shapes, b.pose) for i, b in enumerate(bodies)]) if bodies else []
    table = [(k, ax, ay, ayaw, kept) for k, part, ax, ay, ayaw, shapes in table
             if (kept := [(cx, cy, r2, geom, tf) for cx, cy, r2, i, geom, tf in shapes
                          if bodies[i].blocks(part == "body", part == "held")])]
    touches = checker.touches

    def valid(x, y, yaw):
        if not static.is_valid(x, y, yaw):
            return False
        c, s = math.cos(yaw), math.sin(yaw)
        for k, ax, ay, ayaw, shapes in table:
            wx, wy = x + c * ax - s * ay, y + s * ax + c * ay
            for cx, cy, r2, geom, tf in shapes:
                if (wx - cx) ** 2 + (wy - cy) ** 2 < r2 and touches(k, wx, wy, yaw + ayaw, geom, tf):
                    return False
        return True

    return valid
