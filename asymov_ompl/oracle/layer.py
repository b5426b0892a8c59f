"""The geometric part of hybrid states, and validation of actions in their context (paper 4.2):
the geometry oracle of the search (search/oracle.py) on OMPL roadmaps and coal.

A geometric instantiation maps every active robot or composed robot to a node of its roadmap and
every placed object to its placement site. Validating a motion finds a path on the entity's
roadmap (built in the static world) whose nodes and edges are also free of the other objects where
they are now (lazy checks, cached per edge and per placed object), to any node of the target
position that is free in this context.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..roadmaps.avoidance import Avoided, Holding, Other, avoided, config_validity
from ..roadmaps.context import ObjectContacts
from ..roadmaps.roadmap_set import RoadmapSet
from ..scene.model import Scene
from ..search.oracle import Config, Geo, MotionRecord, Outcome
from ..symbolic.effects import Compose, Decompose, GeometricEffect, Motion
from ..symbolic.grounding import GroundAction
from ..symbolic.state import SymbolicState
from ..symbolic.task import SymbolicTask

# Geo: sorted ((entity, value), ...); value = ("node", roadmap key, id) | ("site", site name)
# Two marks of the collision rule's history live in the instantiation too, one of each per holder
# (composed robot), keyed mark(PICKED, holder) and mark(RAISED, holder); the other robots' actions
# leave them as they are:
PICKED = "~picked"  # ("picked", site): its object was just taken there (held above that stack)
RAISED = "~raised"  # ("raised", site): it was raised above that stack to be put there: its put must follow


def mark(kind: str, holder: str) -> str:
    """The instantiation's key of a mark (PICKED or RAISED) of one holder."""
    return f"{kind} {holder}"


def holder_of(effect: GeometricEffect) -> str | None:
    """The composed robot an effect moves or puts down (a take makes one: not its holder yet)."""
    if isinstance(effect, Motion):
        return effect.entity
    if isinstance(effect, Decompose):
        return effect.composite
    return None


def _nearest_first(roadmap, node: int, nodes) -> list[int]:
    """`nodes` by their distance from `node` on the roadmap (ties: by id): the instances a
    re-instantiation or a bridge tries first."""
    states, space = roadmap.states, roadmap.space
    here = states[node]
    return sorted(nodes, key=lambda n: (space.distance(here, states[n]), n))


# a robot in the way of a failed action: how many of the nearest other nodes of its position are
# tried as where it could have stood instead (each a check of its body against the action's path
# without it, or of the take with it there; benchmarks/README.md, "Two fork-lifts: where the robot
# in the way could stand")
PARKINGS_CHECKED = 8


@dataclass
class _MotionContext:
    key: str  # the mover's roadmap
    roadmap: object
    bodies: list[Avoided]  # every other placed object and robot (roadmaps/avoidance.py)
    placed: list[Avoided]  # ... the placed objects among them
    moving: list[Avoided]  # ... the other robots
    goal_site: str | None
    avoid_by: dict  # edges known blocked by placed objects -> the objects
    avoid_nodes: dict  # nodes known blocked by placed objects -> the objects


class GeometricLayer:
    def __init__(self, scene: Scene, task: SymbolicTask, roadmaps: RoadmapSet, ctx: ObjectContacts):
        self.scene, self.task, self.rm, self.ctx = scene, task, roadmaps, ctx
        self._lazy_checks, self._lazy_time = 0, 0.0
        self.vocab = task.vocabulary
        self._edge_cache: dict[tuple, tuple[bool, bool]] = {}
        self._node_cache: dict[tuple, tuple[bool, bool]] = {}
        # (key, tag of another robot where it stands) -> (edges, nodes) found touching it, as
        # ObjectContacts keeps them for a placed object: a later motion past it skips them
        self._moving_known: dict[tuple, tuple[dict, dict]] = {}
        self._questions: set[tuple] = set()

    # --- instantiation -------------------------------------------------------------------------
    def initial(self) -> Geo:
        geo = {}
        for atom in sorted(self.task.init.atoms):
            if atom[0] != "on":
                continue
            ent, pos = atom[1], self.vocab.positions[atom[2]]
            if pos.kind == "placement":
                geo[ent] = ("site", pos.site)
            else:
                key = self.rm.key_of(ent)
                nodes = self.rm.position_nodes(pos.name)
                if not nodes:
                    raise ValueError(f"position {pos.name} has no roadmap node")
                geo[ent] = ("node", key, min(nodes))
        return tuple(sorted(geo.items()))

    def apply(self, geo: Geo, sym: SymbolicState, action: GroundAction, effect: GeometricEffect,
              goal_instances: frozenset[int] | None = None) -> Outcome:
        """Validate the action's geometric effect in the context `geo`; a motion may be told to
        end at one of `goal_instances` only (re-instantiation of its target position)."""
        g = dict(geo)
        why = self.refused(geo, effect)
        if why:
            return Outcome(False, reason=why)
        if effect is None:
            return Outcome(True, geo)
        if isinstance(effect, Motion):
            return self._motion(g, effect, goal_instances, shortcut=bool(action.geometric))
        if isinstance(effect, Compose):
            return self._compose(g, effect)
        if isinstance(effect, Decompose):
            return self._decompose(g, effect)
        raise TypeError(effect)

    def refused(self, geo: Geo, effect: GeometricEffect) -> str:
        """Why the collision rule refuses the effect in `geo` whatever the geometry ('' if it does
        not): a holder that raised its object above a stack to put it there must put it there
        next (its motion there was checked with that exemption)."""
        holder = holder_of(effect)
        raised = dict(geo).get(mark(RAISED, holder)) if holder is not None else None
        if raised is not None and not (isinstance(effect, Decompose)
                                       and self.vocab.positions[effect.obj_pos].site == raised[1]):
            return (f"{holder.upper()} holds its object raised above {raised[1]} (over the objects stacked "
                    f"there): only putting it there can follow")
        return ""

    # --- what else the search asks (search/oracle.py) ---------------------------------------------
    @property
    def version(self) -> int:
        return self.rm.version

    def goal_instances(self, motion: Motion, configs=None) -> set[int]:
        nodes = set(self.rm.position_nodes(motion.goal))
        if configs is None:
            return nodes
        key = self.rm.key_of(motion.entity)
        return nodes & {i for i in (self.rm.node_of(key, q) for q in configs) if i is not None}

    def connected(self, motion: Motion) -> bool:
        return self.rm.connected(motion.start, motion.goal)

    def all_connected(self) -> bool:
        return self.rm.all_connected()

    def length_bound(self, motion: Motion) -> float:
        """The smallest xy distance between a node of the start and one of the goal position: no
        trajectory between them is shorter (0 while either has no node)."""
        a, b = (sorted(self.rm.position_nodes(p)) for p in (motion.start, motion.goal))
        if not a or not b:
            return 0.0
        key = self.rm.key_of(motion.entity)
        states = self.rm.roadmaps[key].states
        cols = slice(None) if self.rm.is_arm(key) else slice(0, 2)  # an arm: joint-space distance
        pa, pb = states[a][:, cols], states[b][:, cols]
        return float(np.sqrt(((pa[:, None, :] - pb[None, :, :]) ** 2).sum(axis=-1)).min())

    def expand(self, motions) -> None:
        keys = [self.rm.key_of(m.entity) for m in motions] or sorted(self.rm.roadmaps)
        self.rm.expand(list(dict.fromkeys(keys)))

    def bridge(self, geo: Geo, m: Motion) -> bool:
        """Expansion for the motion m from `geo`, where it failed: a path from the mover's node to
        the nearest node of its target free in this context, sought in this context (the bodies
        the motion avoids, by the one collision rule) and added to the mover's roadmap. Whether
        one was found."""
        g = dict(geo)
        cur = g.get(m.entity)
        if cur is None or cur[0] != "node":
            return False
        mc = self._setup(g, m)
        goals, _ = self._free_nodes(mc, self.rm.position_nodes(m.goal))
        if not goals:
            return False
        states = mc.roadmap.states
        goal = _nearest_first(mc.roadmap, cur[2], goals)[0]
        valid = config_validity(self.rm, mc.key, self.rm.static_checker(mc.key), mc.bodies)
        return self.rm.bridge(mc.key, valid, tuple(float(v) for v in states[cur[2]]),
                              tuple(float(v) for v in states[goal]))

    def sites(self, geo: Geo) -> dict[str, str]:
        return {e: v[1] for e, v in geo if v[0] == "site"}

    def counters(self) -> dict[str, float]:
        return {"connectivities_explored": len(self._questions), "bridges": self.rm.bridges,
                "bridges_found": self.rm.bridges_found,
                "collision_checks": self.ctx.checks + self._lazy_checks,
                "collision_bounded": self.ctx.bounded,
                "collision_time_s": self.ctx.time_s + self._lazy_time,
                "roadmap_time_s": self.rm.build_time_s + self.rm.grow_time_s,
                "roadmap_growth_s": self.rm.grow_time_s}

    # --- context --------------------------------------------------------------------------------
    def _avoided(self, g: dict, mover: str, holding: Holding = Holding()) -> list[Avoided]:
        """What the mover avoids in the instantiation `g` (roadmaps/avoidance.py): each other
        robot's node names its configuration, its PICKED mark says it has just taken its object."""
        placed = {e: v[1] for e, v in g.items() if v[0] == "site"}
        others = {}
        for ent, val in g.items():
            if ent == mover or ent.startswith("~") or val[0] != "node":
                continue
            picked = g.get(mark(PICKED, ent))
            others[ent] = Other(val[1], tuple(self.rm.roadmaps[val[1]].states[val[2]]), val[2],
                                picked[1] if picked is not None else None)
        return avoided(self.rm, mover, placed, others, holding)

    def _blockers(self, key: str, what: tuple, states: np.ndarray, bodies: list[Avoided],
                  cache: dict) -> list[str]:
        """Names of the bodies that block the mover at `states` (each contact cached per body)."""
        t0 = time.perf_counter()
        hit = []
        checker = self.rm.context_checker(key)
        for b in bodies:
            ck = (key, what, b.tag)
            res = cache.get(ck)
            if res is None:
                res = cache[ck] = self._contact(checker, states, b)
                if res[0] or res[1]:
                    edges, nodes = self._moving_known.setdefault((key, b.tag), ({}, {}))
                    if what[0] == "e":
                        edges[what[1:]] = res
                    else:
                        nodes[what[1]] = res
            if b.blocks(*res) and b.name not in hit:
                hit.append(b.name)  # (a robot's body and its load are two entries of one name)
        self._lazy_time += time.perf_counter() - t0
        return hit

    # --- actions ----------------------------------------------------------------------------------
    def _setup(self, g: dict, m: Motion) -> _MotionContext:
        """What a motion of `m.entity` from where it is now must avoid."""
        key = g[m.entity][1]
        p2 = self.vocab.positions[m.goal]
        bodies = self._avoided(g, m.entity, self._holding(g, m))
        # placed objects: edges already found blocked by an object at its site are skipped by the
        # search; the others are checked lazily, only on candidate paths, once per object and site
        placed = [b for b in bodies if b.kind == "site"]
        moving = [b for b in bodies if b.kind != "site"]
        avoid_by: dict[tuple[int, int], set[str]] = {}  # edges known blocked, by which bodies
        avoid_nodes: dict[int, set[str]] = {}  # nodes known blocked, by which bodies
        for b in bodies:
            if b.kind == "site":
                edges, nodes = self.ctx.known_edges(key, b.name, b.site), self.ctx.known_nodes(key, b.name, b.site)
            else:  # another robot where it stands: what earlier motions found touching it there
                edges, nodes = self._moving_known.get((key, b.tag), ({}, {}))
            for e, hits in edges.items():
                if b.blocks(*hits):
                    avoid_by.setdefault(e, set()).add(b.name)
            for n, hits in nodes.items():
                if b.blocks(*hits):
                    avoid_nodes.setdefault(n, set()).add(b.name)
        return _MotionContext(key, self.rm.roadmaps[key], bodies, placed, moving, p2.site, avoid_by, avoid_nodes)

    def _holding(self, g: dict, m: Motion) -> Holding:
        """The collision rule for what a moving holder carries: held above the stack it was just
        taken from, and raised above the stack it is brought to only to be put there (then its
        put must follow); the marks are the mover's own, whatever the other robots did since."""
        if m.roadmap != "ta":
            return Holding()
        p1, p2 = self.vocab.positions[m.start], self.vocab.positions[m.goal]
        picked = g.get(mark(PICKED, m.entity))
        return Holding(p1.site if picked is not None and picked[1] == p1.site else None, p2.site)

    def _free_nodes(self, mc: _MotionContext, nodes) -> tuple[set[int], set[str]]:
        """The nodes where the mover is free in the context, and the objects that block the others."""
        free, blocked_by = set(), set()
        for n in nodes:
            hits = set()
            for b in mc.placed:
                if b.blocks(*self.ctx.node_hit(mc.key, b.name, b.site, n)):
                    hits.add(b.name)
            if mc.moving:
                hits |= set(self._blockers(mc.key, ("n", n), mc.roadmap.states[n:n + 1], mc.moving,
                                           self._node_cache))
            if hits:
                blocked_by |= hits
            else:
                free.add(n)
        return free, blocked_by

    def alternative_starts(self, geo: Geo, m: Motion | Compose) -> list[Config]:
        """The configurations of the other nodes of the motion's start position, free in this
        context, from which the motion would be valid here: the instances its start could have
        been given instead, the nearest to the current one first. Only starts that reach a free
        goal node around the edges known to be blocked are tried (each try is a motion
        validated), and what a failed try finds blocked narrows the next. For a take: the other
        nodes of the robot's position from which the take would be valid here (another grasp
        of the object, clear of what stands around it)."""
        g = dict(geo)
        if isinstance(m, Compose):
            return self._alternative_grasps(g, m)
        cur = g.get(m.entity)
        if cur is None or cur[0] != "node":
            return []
        mc = self._setup(g, m)
        goals, _ = self._free_nodes(mc, self.rm.position_nodes(m.goal))
        if not goals:
            return []
        states = mc.roadmap.states
        starts, _ = self._free_nodes(mc, self.rm.position_nodes(m.start) - {cur[2]})
        order = _nearest_first(mc.roadmap, cur[2], starts)
        out: list[Config] = []
        region = None
        for n in order:
            if region is None:  # what the mover avoids does not depend on where it stands
                region = mc.roadmap.reachable(goals, set(mc.avoid_by), reverse=True, bad=mc.avoid_nodes)
            if n not in region:
                continue
            g[m.entity] = ("node", mc.key, n)
            if self._motion(dict(g), m, mc=mc).ok:
                out.append(tuple(float(v) for v in states[n]))
            else:  # the edges it found blocked are known now: fewer starts can reach a goal
                mc, region = self._setup(g, m), None
        return out

    def alternative_parkings(self, geo: Geo, m: Motion | Compose, blocker: str, position: str,
                             wanted: int) -> list[Config]:
        """The configurations of other nodes of `position`, where the robot `blocker` stands in
        the way, at which the motion or take would be valid here, all else as it is: the
        instances a re-instantiation of the blocker's own motion can aim at (at most `wanted`,
        nearest first, of the PARKINGS_CHECKED nodes nearest to where it stands). None if the
        action fails even with the blocker gone. For a motion: the path it takes with the blocker
        gone, where the blocker at the node does not touch it (then the motion is valid with the
        blocker there; a node that touches it is not tried further). For a take: the take
        checked with the blocker there."""
        g = dict(geo)
        cur = g.get(blocker)
        if cur is None or cur[0] != "node":
            return []
        without = {k: v for k, v in g.items() if k != blocker}
        free = self._motion(without, m) if isinstance(m, Motion) else self._compose(without, m)
        if not free.ok:
            return []
        roadmap = self.rm.roadmaps[cur[1]]
        out: list[Config] = []
        for n in _nearest_first(roadmap, cur[2], self.rm.position_nodes(position) - {cur[2]})[:PARKINGS_CHECKED]:
            there = {**g, blocker: ("node", cur[1], n)}
            if isinstance(m, Motion):
                bodies = [b for b in self._avoided(there, m.entity, self._holding(there, m)) if b.name == blocker]
                clear = not self._touches(g[m.entity][1], free.motion.path, bodies)
            else:
                clear = self._compose(there, m).ok
            if clear:
                out.append(tuple(float(v) for v in roadmap.states[n]))
                if len(out) >= wanted:
                    break
        return out

    def _touches(self, key: str, path: np.ndarray, bodies: list[Avoided]) -> bool:
        """Whether the mover on roadmap `key`, along `path`, is blocked by one of `bodies` (by
        the collision rule of each)."""
        t0 = time.perf_counter()
        checker = self.rm.context_checker(key)
        try:
            return any(b.blocks(*self._contact(checker, path, b)) for b in bodies)
        finally:
            self._lazy_time += time.perf_counter() - t0

    def _contact(self, checker, states: np.ndarray, b: Avoided) -> tuple[bool, bool]:
        """Whether the mover's body, and what it holds, touch the body b at any of `states`."""
        self._lazy_checks += 1
        parts = checker.part_hits(states, [(b.name, b.shapes, b.pose)])
        return bool(parts.get("body")), bool(parts.get("held"))

    def _alternative_grasps(self, g: dict, c: Compose) -> list[Config]:
        cur = g.get(c.robot)
        if cur is None or cur[0] != "node":
            return []
        roadmap = self.rm.roadmaps[cur[1]]
        states = roadmap.states
        out = []
        for n in _nearest_first(roadmap, cur[2], self.rm.position_nodes(c.robot_pos) - {cur[2]}):
            if self._compose({**g, c.robot: ("node", cur[1], n)}, c).ok:
                out.append(tuple(float(v) for v in states[n]))
        return out

    def _motion(self, g: dict, m: Motion, goal_nodes: frozenset[int] | None = None,
                mc: _MotionContext | None = None, shortcut: bool = False) -> Outcome:
        """A path for `m` in the context `g`. With `shortcut` (the action pays for its
        trajectory's length), the roadmap path's detours are cut before it is measured."""
        cur = g.get(m.entity)
        if cur is None or cur[0] != "node":
            return Outcome(False, reason=f"{m.entity} has no configuration")
        start = cur[2]
        mc = mc or self._setup(g, m)
        key, roadmap = mc.key, mc.roadmap
        ctx = tuple(b.tag for b in mc.bodies)
        self._questions.add((key, start, m.goal, ctx, tuple(b.name for b in mc.placed if b.held_passes)))
        targets = self.rm.position_nodes(m.goal)
        if goal_nodes is not None:
            targets = targets & goal_nodes
        goals, blocked_goals = self._free_nodes(mc, targets)
        if not goals:
            none = not self.rm.position_nodes(m.goal)
            if blocked_goals:
                why = f"every node of {m.goal.upper()} is blocked by {', '.join(sorted(blocked_goals)).upper()}"
            elif none:
                why = f"{m.goal.upper()} has no node: none of its configurations is free of the static world"
            else:
                why = f"none of the nodes of {m.goal.upper()} asked for is free"
            # a position gains no node after the roadmaps are built: those answers stand for good
            return Outcome(False, reason=why, blocking=tuple(sorted(blocked_goals)), final=bool(blocked_goals) or none)
        found_by: dict[tuple[int, int], set[str]] = {}  # edges found blocked by this search

        def edge_ok(i: int, j: int) -> bool:
            e = self.ctx.edge_key(key, i, j)  # as the roadmap's search names blocked edges
            hits = [b.name for b in mc.placed if b.blocks(*self.ctx.edge_hit(key, b.name, b.site, i, j))]
            if mc.moving:
                hits += self._blockers(key, ("e", *e), roadmap.edge_states(*e), mc.moving, self._edge_cache)
            if hits:
                found_by[e] = set(hits)
            return not hits

        blocked_nodes = dict(mc.avoid_nodes)  # nodes found blocked (a configuration each), by what

        def node_ok(n: int) -> bool:
            free, hits = self._free_nodes(mc, (n,))  # the collision rule, as for the goal nodes
            if not free:
                blocked_nodes[n] = hits
            return bool(free)

        if start in goals:
            nodes = [start]
        else:
            nodes = roadmap.shortest_path(start, goals, edge_ok, set(mc.avoid_by), node_ok, mc.avoid_nodes)
        if nodes is None:
            if not any(roadmap.same_component(start, n) for n in goals):
                return Outcome(False, reason=f"no roadmap path: {m.goal.upper()} is not in the component of the start")
            for n, hits in blocked_nodes.items():  # a blocked node blocks each of its edges
                if n != start:
                    for v in roadmap.neighbors(n):
                        for e in {self.ctx.edge_key(key, n, v), self.ctx.edge_key(key, v, n)}:
                            found_by.setdefault(e, set()).update(hits)
            blocking = self._cut_by(roadmap, start, {**mc.avoid_by, **found_by})
            why = (f"every path to {m.goal.upper()} is blocked by {', '.join(blocking).upper()}" if blocking else
                   f"no roadmap path to {m.goal.upper()} in this context")
            return Outcome(False, reason=why, blocking=tuple(blocking))
        path = self._shortcut(mc, nodes) if shortcut and len(nodes) > 2 else roadmap.path_states(nodes)
        g[m.entity] = ("node", key, nodes[-1])
        g.pop(mark(PICKED, m.entity), None)
        over = [(b.name, b.shapes, b.pose) for b in mc.bodies if b.for_put]
        if over:
            if self.rm.context_checker(key).part_hits(path, over).get("held"):
                g[mark(RAISED, m.entity)] = ("raised", mc.goal_site)
        length = roadmap.space.path_length(path)
        return Outcome(True, tuple(sorted(g.items())),
                       motion=MotionRecord(m.entity, m.roadmap, key, tuple(nodes), path, length))

    def _shortcut(self, mc: _MotionContext, nodes: list[int]) -> np.ndarray:
        """The path along `nodes` with its detours cut: from each node kept, the local curve to
        the farthest later node that it reaches more shortly than the path does, free of the
        static world and of what the context holds (the rule the search's edges are checked
        by). A task that pays for trajectory lengths then pays about what the plan drives
        after post-processing, not the roadmap's zigzags (GHTP-3 with 50 m of battery: no plan
        in 120 s before, as the search paid 54.9 m for what 48.5 m drive)."""
        rm = mc.roadmap
        q = [tuple(rm.states[n]) for n in nodes]
        along = [0.0]
        for a, b in zip(nodes, nodes[1:]):
            along.append(along[-1] + rm.edge_length(a, b))
        pieces, i = [rm.states[nodes[0]][None, :]], 0
        while i < len(nodes) - 1:
            for j in range(len(nodes) - 1, i + 1, -1):  # the farthest first
                if rm.space.distance(q[i], q[j]) >= along[j] - along[i] - 1e-9:
                    continue  # no shorter
                curve = rm.free_curve(q[i], q[j])
                if curve is not None and not self._touches(mc.key, curve, mc.bodies):
                    pieces.append(curve[1:])
                    i = j
                    break
            else:
                pieces.append(rm.edge_states(nodes[i], nodes[i + 1])[1:])
                i += 1
        return np.concatenate(pieces)

    @staticmethod
    def _cut_by(roadmap, start: int, blocked_by: dict[tuple[int, int], set[str]]) -> list[str]:
        """The objects that close off the region the start can reach: those of the blocked edges
        with one end inside it (not every object that blocks some edge somewhere)."""
        inside = roadmap.reachable([start], set(blocked_by))
        names: set[str] = set()
        for (a, b), who in blocked_by.items():
            if (a in inside) != (b in inside):
                names |= who
        return sorted(names)

    def _node_of(self, entity: str, q, position: str) -> tuple[str, int | None]:
        """The entity's roadmap and its node at configuration q, if that node belongs to the position
        (a take or a put keeps the configuration and changes the roadmap)."""
        key = self.rm.key_of(entity)
        node = self.rm.node_of(key, q)
        return key, (node if node is not None and node in self.rm.position_nodes(position) else None)

    def _compose(self, g: dict, c: Compose) -> Outcome:
        cur, osite = g.get(c.robot), g.get(c.obj)
        if cur is None or osite is None or cur[0] != "node" or osite[0] != "site":
            return Outcome(False, reason="composition of entities that are not in place")
        q = self.rm.roadmaps[cur[1]].states[cur[2]]
        target = self.vocab.positions[c.composite_pos]
        if not self.rm.is_grasp(c.robot, c.obj, q, osite[1]) or target.site != osite[1]:
            return Outcome(False, reason=f"{c.robot.upper()} is not at a grasp of {c.obj.upper()} at {osite[1]}")
        key, node = self._node_of(c.composite, q, c.composite_pos)
        if node is None:
            return Outcome(False, reason=f"the grasp is not a node of {c.composite_pos.upper()}")
        g.pop(c.robot)
        g.pop(c.obj)
        g[mark(PICKED, c.composite)] = ("picked", osite[1])
        bodies = self._avoided(g, c.composite, Holding(took_from=osite[1]))
        hits = self._blockers(key, ("n", node), self.rm.roadmaps[key].states[node:node + 1], bodies,
                              self._node_cache)
        if hits:
            return Outcome(False, reason=f"taking {c.obj.upper()} collides with {', '.join(hits).upper()}",
                           blocking=tuple(hits))
        g[c.composite] = ("node", key, node)
        return Outcome(True, tuple(sorted(g.items())))

    def _decompose(self, g: dict, d: Decompose) -> Outcome:
        cur = g.get(d.composite)
        if cur is None or cur[0] != "node":
            return Outcome(False, reason=f"{d.composite} has no configuration")
        q = self.rm.roadmaps[cur[1]].states[cur[2]]
        site = self.vocab.positions[d.obj_pos].site
        if not self.rm.is_grasp(d.robot, d.obj, q, site):
            return Outcome(False, reason=f"{d.obj.upper()} is not held above {site}")
        key, node = self._node_of(d.robot, q, d.robot_pos)
        if node is None:
            return Outcome(False, reason=f"the release configuration is not a node of {d.robot_pos.upper()}")
        g.pop(d.composite)
        g.pop(mark(RAISED, d.composite), None)
        g.pop(mark(PICKED, d.composite), None)
        g[d.robot] = ("node", key, node)
        g[d.obj] = ("site", site)
        return Outcome(True, tuple(sorted(g.items())))
