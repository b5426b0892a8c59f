"""All roadmaps of a scene and the roadmap nodes of every symbolic position.

One roadmap per robot (transit, TI) and per composition robot+object (transfer, TA), each built in
the static world only. Grasp positions are node sets sampled from the continuous radial grasp
family (paper section 1: any radial contact around a disk): for each placement site, `samples`
approach angles with a random phase; the same configurations are nodes of the robot's TI roadmap
and of the composition's TA roadmap, which is the connection of paper Fig. 3.
"""
from __future__ import annotations

import dataclasses
import logging
import math
import time
from pathlib import Path
from typing import TYPE_CHECKING

import coal
import numpy as np

from ..errors import InputError
from ..geometry.collision import ContextChecker, Footprint, StaticChecker
from ..geometry.shapes import Extruded, Solids
from ..scene.model import MovableObject, Pose, Robot, RoadmapSettings, Scene, wrap_angle
from ..symbolic.vocabulary import Vocabulary
from . import cache
from .bridge import bridge
from .roadmap import Roadmap, restart_seeds
from .spaces import make_space

if TYPE_CHECKING:  # imported for real by _arm(), when a scene has an arm
    from ..geometry.arm_body import ArmChecks
    from ..geometry.articulated import ArticulatedBody

log = logging.getLogger(__name__)


def _arm():
    """geometry.arm_body, imported when a scene has an arm: pinocchio takes 30 ms to import, which
    a planar scene need not pay."""
    from ..geometry import arm_body
    return arm_body

GRASP_TOL = 1e-6
GRASP_IK_VERSION = 2  # bump when the inverse kinematics changes what it returns (2: the arm broad phase mended)
APPROACH_LIFT = 0.1  # m: an arm's approach node holds the end-effector this far above its grasp
ROADMAP_VERSION = 3  # bump when building a roadmap from the same inputs gives another graph (cache keys; 3: the arm broad phase mended, arm_body.py)
BRIDGE_ITERATIONS = 10  # per milestone of an expansion: the budget of a path sought for one motion (bridge.py)


def scene_is_3d(scene: Scene) -> bool:
    """Whether heights matter: a scene with an arm."""
    return any(r.arm is not None for r in scene.robots)


class TimeLimitReached(Exception):
    """The run's time limit came while the roadmaps were still being built."""


class RoadmapSet:
    def __init__(self, scene: Scene, vocab: Vocabulary, seed: int, cache_dir: Path | None):
        self.scene, self.vocab, self.seed, self.cache_dir = scene, vocab, seed, cache_dir
        self.roadmaps: dict[str, Roadmap] = {}
        self.footprints: dict[str, Footprint] = {}  # as others see the robot
        self.checked: dict[str, Footprint] = {}  # as it is checked: grown by half the resolution
        self.settings: dict[str, RoadmapSettings] = {}
        self._checkers: dict[str, ContextChecker] = {}
        self._static: dict[str, StaticChecker] = {}
        self._key: dict[str, str] = {}
        self._arm_bodies: dict[str, ArticulatedBody] = {}  # scene robot name -> its arm, holding nothing
        self._robot_of: dict[str, str] = {}  # roadmap key -> scene robot name
        self._grasps: dict[tuple[str, str, str], list[tuple[float, float, float]]] = {}
        self._reach: dict[str, frozenset[int]] = {}
        self._reach_version = -1
        self._all, self._all_version = False, -1  # all_connected() of that version
        self._positions: dict[str, set[int]] = {}
        self.loaded_from_cache: list[str] = []
        self.build_time_s = 0.0
        self.version = 0  # bumped by every change of any roadmap (connectivity answers expire)
        self.deadline: float | None = None  # perf_counter time: the run's time limit (growth stops there)
        self.expansions = 0
        self.bridges = self.bridges_found = 0  # paths sought in a motion's context, and found
        self.grow_time_s = 0.0
        self._pos_comps: dict[str, frozenset[int]] = {}
        self._arms: dict[str, ArticulatedBody] = {}  # roadmap key -> the arm (holding its object)
        self._exact: dict[str, ArmChecks] = {}  # an arm's checks without the margin (start checks)
        self._extra: dict[str, list[tuple[float, ...]]] = {}  # nodes that are no position (approaches)
        self._arm_sig: dict[str, dict] = {}
        rng = np.random.default_rng(seed)
        for r in scene.robots:
            rp = r.pddl_name.lower()
            if r.arm is not None:
                self._define_arm(f"{rp}/ti", r, None, scene.transit)
            else:
                self._define(f"{rp}/ti", r.name, Footprint({"body": r.footprint}), scene.transit)
            self._key[rp] = f"{rp}/ti"
        for rc, (rp, op) in sorted(vocab.composed.items()):
            robot = scene.robot(vocab.entity_of[rp])
            obj = scene.object(vocab.entity_of[op])
            grasp = scene.grasp(robot.name, obj.name)
            self._key[rc] = f"{rc}/ta"
            if robot.arm is not None:
                self._define_arm(f"{rc}/ta", robot, obj, scene.transfer)
                self._arm_grasps(rp, rc, robot, obj, grasp, rng)
                continue
            fp = Footprint.holding(robot.footprint, obj.shapes, Pose(grasp.reach, 0.0))
            self._define(f"{rc}/ta", robot.name, fp, scene.transfer)
            for site in scene.placements_for(obj.name):
                phase = rng.uniform(0, 2 * math.pi)
                angles = phase + 2 * math.pi * np.arange(grasp.samples) / grasp.samples
                self._grasps[(robot.name, obj.name, site.name)] = [
                    (site.pose.x - grasp.reach * math.cos(a), site.pose.y - grasp.reach * math.sin(a), wrap_angle(a))
                    for a in angles]
        self._warn_unreached_starts()

    def _warn_unreached_starts(self) -> None:
        """An object that only arms may take, none of them at the site it starts at, never moves:
        said before the search, which would end with the task planner finding no plan (and a hint
        that larger roadmaps might help, which they cannot)."""
        scene = self.scene
        for obj in scene.objects:
            takers = [r for r in scene.robots if scene.grasp(r.name, obj.name) is not None]
            if takers and all(r.arm is not None for r in takers) and not any(
                    self._grasps.get((r.name, obj.name, obj.initial)) for r in takers):
                log.warning("asymov: warning: %sno arm that may take object %s (%s) reaches it at %s, where it "
                            "starts: a plan that moves %s cannot exist", self._at_line(f"objects.{obj.name}"), obj.name,
                            ", ".join(r.name for r in takers), obj.initial, obj.name)

    def _define(self, key: str, robot_name: str, fp: Footprint, settings: RoadmapSettings) -> None:
        """A roadmap's footprint and check step. `settings.resolution` is the largest distance any
        point of the footprint moves between two checks; checking the footprint grown by half of
        it then covers the motion in between (every point between two checks is within half a
        step of one of them), so no collision hides between the samples."""
        robot = self.scene.robot(robot_name)
        self.footprints[key] = fp
        margin = 0.5 * settings.resolution
        self.checked[key] = checked = fp.inflated(margin)
        reach = checked.bounding_radius()
        if robot.space in ("reeds-shepp", "dubins"):
            per_metre = 1.0 + reach / robot.turning_radius  # a point at distance d moves ds (1 + d / r)
        else:
            per_metre = max(1.0, reach)  # SE(2) distance: |dxy| + |dyaw|
        self.settings[key] = dataclasses.replace(settings, resolution=settings.resolution / per_metre)
        self._robot_of[key] = robot_name
        self._static[key] = StaticChecker(self.scene.workspace, self.scene.obstacles, checked)

    def _define_arm(self, key: str, robot: Robot, obj: MovableObject | None, settings: RoadmapSettings) -> None:
        """An arm's roadmap: its body (holding `obj`), checks with a margin of half the resolution,
        and the joint-space check step that moves no point more than the resolution
        (geometry/arm_body.py says why that covers the motion)."""
        if robot.name not in self._arm_bodies:
            self._arm_bodies[robot.name] = _arm().load_arm(self.scene, robot)
        body = self._arm_bodies[robot.name]
        if obj is not None:
            try:
                body = _arm().holding(body, obj, self.scene.grasp(robot.name, obj.name))
            except InputError as e:
                raise InputError(e.message, file=self.scene.path, key=f"objects.{obj.name}",
                                 line=self.scene.lines.get(f"objects.{obj.name}")) from None
        world = [_arm().solid(sh, _arm().pose_matrix(o.pose)) for o in self.scene.obstacles for sh in o.shapes]
        margin = 0.5 * settings.resolution
        self._arms[key] = body
        self._static[key] = self._checkers[key] = _arm().ArmChecks(body, world, margin)
        self._exact[key] = _arm().ArmChecks(body, world, 0.0)
        self.settings[key] = dataclasses.replace(settings, resolution=settings.resolution / _arm().joint_reach(body))
        self._robot_of[key] = robot.name
        self._extra[key] = []
        a = robot.arm
        self._arm_sig[key] = {"arm": a.source, "joints": list(a.joints), "fixed": [list(f) for f in a.fixed],
                              "base": list(a.base.xyyaw()) + [a.base.z], "ee": a.ee, "margin": margin,
                              "held": None if obj is None else [[sh.kind, sh.radius, sh.height, list(sh.at.xyyaw()),
                                                                 sh.at.z] for sh in obj.shapes]}

    def _arm_grasps(self, rp: str, rc: str, robot: Robot, obj: MovableObject, grasp, rng) -> None:
        """An arm's grasp configurations of the object at each of its sites (valid for the arm
        alone and holding it), and for each an approach from above, a node of both roadmaps."""
        ti, ta = self._key[rp], self._key[rc]
        body = self._arm_bodies[robot.name]
        both = lambda q: self._static[ti].is_valid(*q) and self._static[ta].is_valid(*q)  # noqa: E731
        sites = self.scene.placements_for(obj.name)
        names = [site.name for site in sites]
        # the inverse kinematics costs seconds and gives the same answer for the same inputs: cached
        # with the roadmaps, keyed by everything it reads (the random generator's state included,
        # which is left as computing them would leave it)
        key = None if self.cache_dir is None else cache.digest(
            "arm-grasps", GRASP_IK_VERSION, self._arm_sig[ti], self._arm_sig[ta], _world_sig(self.scene),
            [(site.name, list(site.pose.xyyaw()), site.pose.z) for site in sites], grasp, list(robot.start_q),
            APPROACH_LIFT, rng.bit_generator.state)
        name = f"grasps-{robot.name}-{obj.name}"
        hit = None if key is None else cache.load_grasps(self.cache_dir, name, key, names)
        if hit is not None:
            grasps, approaches, state = hit
            rng.bit_generator.state = state
        else:
            grasps, approaches = [], []
            for site in sites:
                qs = _arm().top_grasps(body, site, grasp, rng, both, seed=robot.start_q)
                grasps.append(qs)
                approaches.append([_arm().approach(body, q, APPROACH_LIFT, rng, both) for q in qs])
            if key is not None:
                try:
                    cache.save_grasps(self.cache_dir, name, key, names, grasps, approaches, rng.bit_generator.state)
                except OSError as e:
                    log.warning("cannot write the grasp cache in %s: %s", self.cache_dir, e)
        if sites and not any(grasps):
            log.warning("asymov: warning: arm %s has no grasp of object %s at any of its sites (%s): no "
                        "collision-free configuration of the top grasp was found; a plan that moves %s "
                        "cannot exist", robot.name, obj.name, ", ".join(names), obj.name)
        elif sites and all(self._exact[ti].part_hits([q], [(obj.name, obj.shapes, site.pose)])["body"]
                           for site, qs in zip(sites, grasps) for q in qs):
            # (the arm reaches its grasps with the object still where it stands: none is reachable)
            log.warning("asymov: warning: arm %s: at each of its grasps of object %s the arm overlaps %s itself "
                        "(is the object wider than the gripper opens?); a plan that moves %s cannot exist",
                        robot.name, obj.name, obj.name, obj.name)
        for site, qs, pres in zip(sites, grasps, approaches):
            self._grasps[(robot.name, obj.name, site.name)] = qs
            for pre in pres:
                if pre is not None:
                    self._extra[ti].append(pre)
                    self._extra[ta].append(pre)

    # --- building ---------------------------------------------------------------------------
    def _budget(self) -> float | None:
        """Seconds a growth may take: what is left before the run's deadline (at most 300 s, the
        guard against a space with no valid sample), or 300 s without one."""
        if self.deadline is None:
            return 300.0
        return max(0.01, min(300.0, self.deadline - time.perf_counter()))

    def build(self, precompute: bool) -> None:
        """Load each roadmap from the cache or build it: grow (when precomputing), add the
        configurations of its positions. Roadmaps are built in a fixed order (determinism).
        Past `self.deadline` (perf_counter time), TimeLimitReached (nothing half-grown is cached)."""
        t0 = time.perf_counter()
        self.check_start()
        graphs, made, digests, configs, writable = {}, {}, {}, {}, True
        for key in sorted(self._robot_of):
            robot = self.scene.robot(self._robot_of[key])
            space = make_space(robot, self.scene.workspace)
            made[key], configs[key] = (space, self._static[key].is_valid), self._configs_of(key)
            body_sig = self._arm_sig[key] if key in self._arms else _footprint_sig(self.checked[key])
            digests[key] = cache.digest(space.signature(), body_sig, _world_sig(self.scene),
                                        _settings_sig(self.settings[key]), configs[key],
                                        {"seed": self.seed, "precompute": precompute, "version": ROADMAP_VERSION})
            if self.cache_dir is not None:
                arrays = cache.load_arrays(self.cache_dir, key, digests[key], space)
                if arrays is not None:
                    graphs[key] = arrays
        # All or nothing: a roadmap built after others draws OMPL's random numbers in sequence, so
        # building some and loading the rest would give other roadmaps than a cold run.
        if len(graphs) < len(made):
            graphs = {}
        self.loaded_from_cache = sorted(graphs)
        for key in sorted(made):
            if key in graphs:
                continue
            space, valid = made[key]
            rm = Roadmap(key, space, valid, self.settings[key])
            if precompute:
                want = self.settings[key].milestones
                got = rm.grow_to(want, self._budget())
                if got < want and self.deadline is not None and time.perf_counter() >= self.deadline:
                    raise TimeLimitReached(f"while building the {key} roadmap ({got} of {want} milestones)")
            rm.add_configurations(configs[key])
            if self.cache_dir is not None and writable:
                try:
                    cache.save(rm, self.cache_dir, digests[key])
                except OSError as e:  # a cache is a convenience: the run goes on without it
                    log.warning("asymov: warning: cannot write the roadmap cache in %s (%s): "
                                "planning without it", self.cache_dir, e)
                    writable = False
            graphs[key] = rm.to_arrays()
        # What the search samples (expansions) must not depend on whether the roadmaps were built
        # or loaded: restart OMPL's seeds from this run's seed, then make every roadmap as the
        # cache gives it back (a fresh PRM whose random numbers nothing has drawn from yet).
        restart_seeds(self.seed + 1)
        for key in sorted(graphs):
            space, valid = made[key]
            self.roadmaps[key] = Roadmap.from_arrays(key, space, valid, self.settings[key], **graphs[key])
        self._index_positions()
        self.build_time_s = time.perf_counter() - t0

    def _configs_of(self, key: str) -> list[tuple[float, float, float]]:
        """The configurations that symbolic positions need as nodes of this roadmap."""
        out = []
        for ent, k in self._key.items():
            if k != key:
                continue
            if ent in self.vocab.composed:
                rp, op = self.vocab.composed[ent]
                robot, obj = self.vocab.entity_of[rp], self.vocab.entity_of[op]
                for site in self.scene.placements_for(obj):
                    out += self._grasps[(robot, obj, site.name)]
            else:
                robot = self.scene.robot(self.vocab.entity_of[ent])
                out.append(robot.start_config())
                out += [p.pose.xyyaw() for p in self.scene.poses if p.robot == robot.name]
                for (rname, _o, _s), qs in sorted(self._grasps.items()):
                    if rname == robot.name:
                        out += qs
        return out + self._extra.get(key, [])

    def expand(self, keys: list[str]) -> dict[str, int]:
        """A roadmap-expansion action: grow each roadmap by its `expand_milestones`, half by
        uniform sampling (new regions) and half by PRM expansion (random bounces from poorly
        connected milestones, which finds narrow passages). Returns milestones added per roadmap."""
        t0 = time.perf_counter()
        added = {}
        for key in keys:
            rm, k = self.roadmaps[key], self.settings[key].expand_milestones
            added[key] = rm.grow_by(max(1, k // 2), self._budget()) + rm.expand_by(max(1, k - k // 2), self._budget())
        self.expansions += 1
        self.version += 1
        self._pos_comps = {}
        self.grow_time_s += time.perf_counter() - t0
        return added

    def bridge(self, key: str, valid, start, goal) -> bool:
        """Expansion for one motion (roadmaps/bridge.py): a path from `start` to `goal` on roadmap
        `key` valid for `valid(*q)` (the mover in the motion's context), added to the roadmap.
        The planner gets BRIDGE_ITERATIONS per milestone an expansion adds (`expand_milestones`)."""
        t0 = time.perf_counter()
        ids = bridge(self.roadmaps[key], valid, start, goal,
                     BRIDGE_ITERATIONS * self.settings[key].expand_milestones)
        self.bridges += 1
        if ids is not None:
            self.bridges_found += 1
            self.version += 1
            self._pos_comps = {}
        self.grow_time_s += time.perf_counter() - t0
        return ids is not None

    def position_components(self, position: str) -> frozenset[int]:
        """Connected components of the roadmap that hold a node of the position (this version)."""
        comps = self._pos_comps.get(position)
        if comps is None:
            rm = self.roadmaps[self._key[self.vocab.positions[position].owner]]
            c = rm.components
            comps = self._pos_comps[position] = frozenset(int(c[n]) for n in self.position_nodes(position))
        return comps

    def connected(self, start: str, goal: str) -> bool:
        """Whether some node of `start` and some node of `goal` share a component that the
        position's owner can reach (static world: `reachable`)."""
        owner = self.vocab.positions[start].owner
        return bool(self.position_components(start) & self.position_components(goal) & self.reachable(owner))

    def all_connected(self) -> bool:
        """Whether, on every mover's roadmap, one component the mover can reach holds a node of
        each of its motion positions: then `connected` holds for every two of them (this
        version). False does not say some pair is apart: only that this test cannot tell."""
        if self._all_version != self.version:
            self._all, self._all_version = self._one_component_each(), self.version
        return self._all

    def _one_component_each(self) -> bool:
        shared: dict[str, frozenset[int]] = {}
        for name, pos in self.vocab.positions.items():
            if pos.roadmap == "pl":
                continue
            comps = shared.get(pos.owner)
            comps = self.reachable(pos.owner) if comps is None else comps
            comps = shared[pos.owner] = comps & self.position_components(name)
            if not comps:
                return False
        return True

    def reachable(self, entity: str) -> frozenset[int]:
        """The components of the entity's roadmap it can ever be in (this version): from the
        robots' starts, through takes and puts at grasp configurations, which join a node of the
        robot's transit roadmap to the node of the composed robot's transfer roadmap at the same
        configuration. A relaxation: objects may be at any site, nothing blocks. A position
        whose nodes fall into several components is thereby split into the parts it can reach
        (a grasp on the far side of a wall is not one)."""
        if self._reach_version != self.version:
            self._reach, self._reach_version = self._reachable_components(), self.version
        return self._reach.get(entity, frozenset())

    def _reachable_components(self) -> dict[str, frozenset[int]]:
        vocab = self.vocab
        comp = {key: rm.components for key, rm in self.roadmaps.items()}
        links = []  # (robot, its transit component, composed robot, its transfer component)
        for rc, (rp, op) in vocab.composed.items():
            robot, obj = vocab.entity_of[rp], vocab.entity_of[op]
            ti, ta = self.roadmaps[self._key[rp]], self.roadmaps[self._key[rc]]
            for (r, o, _), qs in self._grasps.items():
                if (r, o) != (robot, obj):
                    continue
                for q in qs:
                    i, j = ti.node_id(q), ta.node_id(q)
                    if i is not None and j is not None:
                        links.append((rp, int(comp[self._key[rp]][i]), rc, int(comp[self._key[rc]][j])))
        reach: dict[str, set[int]] = {e: set() for e in self._key}
        for r in self.scene.robots:
            rp = r.pddl_name.lower()
            n = self.roadmaps[self._key[rp]].node_id(r.start_config())
            if n is not None:
                reach[rp].add(int(comp[self._key[rp]][n]))
        changed = True
        while changed:
            changed = False
            for rp, ci, rc, cj in links:
                if ci in reach[rp] and cj not in reach[rc]:
                    reach[rc].add(cj)
                    changed = True
                if cj in reach[rc] and ci not in reach[rp]:
                    reach[rp].add(ci)
                    changed = True
        return {e: frozenset(c) for e, c in reach.items()}

    def _index_positions(self) -> None:
        self._positions = {}
        for name, pos in self.vocab.positions.items():
            if pos.kind == "placement":
                continue
            key = self._key[pos.owner]
            rm = self.roadmaps[key]
            if pos.kind == "pose":
                robot = self.scene.robot(pos.robot)
                q = robot.start_config() if pos.pose == "start" else next(
                    p.pose.xyyaw() for p in self.scene.poses if p.name == pos.pose)
                qs = [q]
            else:
                qs = self._grasps[(pos.robot, pos.obj, pos.site)]
            self._positions[name] = {i for i in (rm.node_id(q) for q in qs) if i is not None}

    def _check_objects(self) -> None:
        """Objects overlapping a wall, the border or each other at the start (stacked ones excepted:
        in the plane a stack's objects share their footprint) make the scene meaningless."""
        scene, ws = self.scene, self.scene.workspace
        placed = [(o, scene.placement(o.initial)) for o in scene.objects]
        walls = [(ob.name, ob.shapes, ob.pose) for ob in scene.obstacles]
        for k, (o, p) in enumerate(placed):
            where = dict(file=scene.path, key=f"objects.{o.name}.initial", line=scene.lines.get(f"objects.{o.name}"))
            checker = ContextChecker(Footprint({"body": o.shapes}))
            pose = np.array([p.pose.xyyaw()])
            reach = max(sh.bounding_radius() for sh in o.shapes)
            if not (ws.xmin <= p.pose.x - reach and p.pose.x + reach <= ws.xmax
                    and ws.ymin <= p.pose.y - reach and p.pose.y + reach <= ws.ymax):
                raise InputError(f"object {o.name} at {p.name} reaches outside the workspace", **where)
            hits = checker.part_hits(pose, walls)["body"]
            if hits:
                raise InputError(f"object {o.name} at {p.name} overlaps the obstacle(s) {', '.join(sorted(hits))}",
                                 **where)
            others = [(q.name, q.shapes, s.pose) for q, s in placed[k + 1:] if s.column != p.column]
            hits = checker.part_hits(pose, others)["body"]
            if hits:
                raise InputError(f"object {o.name} at {p.name} overlaps object(s) {', '.join(sorted(hits))} at "
                                 f"their initial placements", **where)
        self._warn_unusable_sites(walls)

    def _warn_unusable_sites(self, walls) -> None:
        """A placement where every object that may be put there overlaps an obstacle is never used:
        not an error (no object starts there, and a plan may not need it), but likely a mistake in
        the scene, and a plan that needs it would end with no word of why."""
        scene = self.scene
        users: dict[str, list] = {}
        for o in scene.objects:
            for site in scene.placements_for(o.name):
                users.setdefault(site.name, []).append(o)
        for site in scene.placements:
            objs = users.get(site.name, [])
            blocked = {}
            for o in objs:
                hits = ContextChecker(Footprint({"body": o.shapes})).part_hits(
                    np.array([site.pose.xyyaw()]), walls)["body"]
                if hits:
                    blocked[o.name] = hits
            if objs and len(blocked) == len(objs):
                walls_hit = sorted(set().union(*blocked.values()))
                log.warning("asymov: warning: %splacement %s: every object that may be put there (%s) overlaps "
                            "the obstacle(s) %s, so it can never be used", self._at_line(f"placements.{site.name}"),
                            site.name,
                            ", ".join(sorted(blocked)), ", ".join(walls_hit))

    def check_start(self) -> None:
        """A start configuration in collision makes every plan impossible: say so up front."""
        if self._arms:
            self._check_arm_start()  # the objects too, in 3D
        else:
            self._check_objects()
        for r in self.scene.robots:
            if r.arm is not None:
                continue
            key = self._key[r.pddl_name.lower()]
            where = self._start_line(r)
            exact = StaticChecker(self.scene.workspace, self.scene.obstacles, self.footprints[key])
            if not exact.is_valid(*r.start.xyyaw()):
                static = [(o.name, o.shapes, o.pose) for o in self.scene.obstacles]
                hits = ContextChecker(self.footprints[key]).part_hits(np.array([r.start.xyyaw()]), static)["body"]
                what = (f"the static obstacle(s) {', '.join(sorted(hits))}" if hits else
                        "the workspace border (it is not wholly inside the workspace)")
                raise InputError(f"the start configuration of robot {r.name} ({r.start.x:g}, {r.start.y:g}, "
                                 f"{r.start.yaw:g}) is in collision with {what}", **where)
            if not self._static[key].is_valid(*r.start.xyyaw()):
                margin = 0.5 * self.scene.transit.resolution
                raise InputError(f"the start configuration of robot {r.name} is closer than {margin:g} m (half "
                                 f"the roadmap resolution, the planner's safety margin) to a static obstacle or "
                                 f"the workspace border", **where)
            checker = ContextChecker(self.footprints[key])  # the start itself: exact footprint
            others = [(o.name, o.shapes, self.scene.placement(o.initial).pose) for o in self.scene.objects]
            hits = checker.part_hits(np.array([r.start.xyyaw()]), others)["body"]
            if hits:
                raise InputError(f"the start configuration of robot {r.name} is in collision with object(s) "
                                 f"{', '.join(sorted(hits))} at their initial placements", **where)
            arms = [(o.name, *self.placed(self._key[o.pddl_name.lower()], o.start_config()))
                    for o in self.scene.robots if o.arm is not None]
            hits = checker.part_hits(np.array([r.start.xyyaw()]), arms)["body"]
            if hits:
                raise InputError(f"the start configuration of robot {r.name} is in collision with arm(s) "
                                 f"{', '.join(sorted(hits))} at their starts (an arm's links, seen from above)",
                                 **where)
            earlier = self.scene.robots[:self.scene.robots.index(r)]  # (each pair once, named at the later)
            bases = [(o.name, o.footprint, o.start) for o in earlier if o.arm is None]
            hits = checker.part_hits(np.array([r.start.xyyaw()]), bases)["body"]
            if hits:
                raise InputError(f"the start configuration of robot {r.name} is in collision with robot(s) "
                                 f"{', '.join(sorted(hits))} at their starts", **where)

    def _at_line(self, key: str) -> str:
        """'FILE:LINE: ' (or 'FILE: ') of an entity of the scene, for a warning's start."""
        line = self.scene.lines.get(key)
        return f"{self.scene.path}:{line}: " if line else f"{self.scene.path}: "

    def _start_line(self, robot) -> dict:
        """Where a robot's start is written: the file, the key and the line of `start:` (of the
        robot's entry if the loader did not record it)."""
        lines = self.scene.lines
        return dict(file=self.scene.path, key=f"robots.{robot.name}.start",
                    line=lines.get(f"robots.{robot.name}.start", lines.get(f"robots.{robot.name}")))

    def _check_arm_start(self) -> None:
        """The arm's start, and the objects at their initial placements, clear of the static world
        (by the margin) and of each other (objects of one stack excepted)."""
        scene = self.scene
        for r in scene.robots:
            if r.arm is None:
                continue
            key = self._key[r.pddl_name.lower()]
            where = self._start_line(r)
            if not self._exact[key].is_valid(*r.start_q):
                raise InputError(f"the start configuration of arm {r.name} is in collision (with itself or a "
                                 f"static obstacle)", **where)
            if not self._static[key].is_valid(*r.start_q):
                raise InputError(f"the start configuration of arm {r.name} is closer than "
                                 f"{0.5 * scene.transit.resolution:g} m (half the roadmap resolution, the "
                                 f"planner's safety margin) to itself or a static obstacle", **where)
            others = [(o.name, o.shapes, scene.placement(o.initial).pose) for o in scene.objects]
            hits = self._exact[key].part_hits([r.start_q], others)["body"]
            if hits:
                raise InputError(f"the start configuration of arm {r.name} is in collision with object(s) "
                                 f"{', '.join(sorted(hits))} at their initial placements", **where)
            robots = [(o.name, *self.placed(self._key[o.pddl_name.lower()], o.start_config()))
                      for o in scene.robots if o is not r]
            hits = self._static[key].part_hits([r.start_q], robots)["body"]
            if hits:
                raise InputError(f"the start configuration of arm {r.name} is in collision with robot(s) "
                                 f"{', '.join(sorted(hits))} at their starts, or closer to them than "
                                 f"{0.5 * scene.transit.resolution:g} m (the planner's safety margin)", **where)
        margin = 0.5 * scene.transfer.resolution
        req, placed = coal.CollisionRequest(), [(o, scene.placement(o.initial)) for o in scene.objects]
        req.security_margin = margin
        for k, (o, p) in enumerate(placed):
            where = dict(file=scene.path, key=f"objects.{o.name}.initial", line=scene.lines.get(f"objects.{o.name}"))
            mine = [_arm().solid(sh, _arm().pose_matrix(p.pose)) for sh in o.shapes]
            for name, world_part in [(ob.name, _arm().solid(sh, _arm().pose_matrix(ob.pose))) for ob in scene.obstacles
                                     for sh in ob.shapes]:
                if any(_touch(a, world_part, req) for a in mine):
                    raise InputError(f"object {o.name} at {p.name} is closer than {margin:g} m (half the transfer "
                                     f"resolution, the planner's margin) to the obstacle {name}: a carried object "
                                     f"could not be put there", **where)
            for o2, p2 in placed[k + 1:]:
                if p2.column != p.column and any(_touch(a, _arm().solid(sh, _arm().pose_matrix(p2.pose)), coal.CollisionRequest())
                                                 for a in mine for sh in o2.shapes):
                    raise InputError(f"object {o.name} at {p.name} overlaps object {o2.name} at {p2.name}", **where)

    # --- queries used by the search ---------------------------------------------------------
    def key_of(self, entity: str) -> str:
        return self._key[entity]

    def position_nodes(self, position: str) -> set[int]:
        return self._positions.get(position, set())

    def node_of(self, key: str, q) -> int | None:
        return self.roadmaps[key].node_id(tuple(float(v) for v in q))

    def static_checker(self, key: str):
        """The roadmap's static validity (`is_valid(*q)`), as the roadmap checks it (with its margin)."""
        return self._static[key]

    def placed(self, key: str, q, part: str | None = None) -> tuple:
        """The body of roadmap `key` at configuration q as the others see it (exact, no margin):
        (Extruded shapes, their frame's pose) for a planar robot (prisms at every height, to an
        arm), (Solids, None) for an arm placed by its kinematics; all of it, or its `part` ("body", or "held": what it carries). The checkers
        take either as an entry (name, shapes, pose)."""
        if self.is_arm(key):
            return self.solids(key, q, part), None
        fp = self.footprints[key]
        shapes = self.footprint_shapes(key) if part is None else fp.parts[part]
        return Extruded(shapes), Pose(*q)

    def solids(self, key: str, q, part: str | None = None) -> Solids:
        """An arm of roadmap `key` at configuration q as the others see it (its exact geometry, no
        margin: the mover's checks carry it): all of it, or its `part` ("body" or "held")."""
        q = tuple(float(v) for v in q)
        return _arm().arm_solids(self._arms[key], q, ("arm", key, q, part), part)

    def is_arm(self, key: str) -> bool:
        """Whether the roadmap is an arm's (joint space, 3D checks)."""
        return key in self._arms

    def context_checker(self, key: str) -> ContextChecker | ArmChecks:
        if key not in self._checkers:
            self._checkers[key] = ContextChecker(self.checked[key])
        return self._checkers[key]

    def footprint_shapes(self, key: str):
        """All shapes of a robot (and what it holds), in its frame: how others see it."""
        return tuple(sh for _, sh in self.footprints[key].shapes())

    def is_grasp(self, robot_pddl: str, obj_pddl: str, q, site: str) -> bool:
        """Whether configuration q of the robot holds the object at the site's pose."""
        robot = self.scene.robot(self.vocab.entity_of[robot_pddl])
        obj = self.vocab.entity_of[obj_pddl]
        grasp = self.scene.grasp(robot.name, obj)
        if grasp is None:
            return False
        if robot.arm is not None:
            return _arm().is_top_grasp(self._arm_bodies[robot.name], q, self.scene.placement(site), grasp)
        p = self.scene.placement(site).pose
        hx, hy = q[0] + grasp.reach * math.cos(q[2]), q[1] + grasp.reach * math.sin(q[2])
        return math.hypot(hx - p.x, hy - p.y) < GRASP_TOL

    def sizes(self) -> dict[str, int]:
        return {k: rm.num_nodes for k, rm in sorted(self.roadmaps.items())}


def _touch(a, b, req) -> bool:
    """Whether two placed solids (coal geometry, 4x4) touch (closer than the request's margin)."""
    res = coal.CollisionResult()
    ta = coal.Transform3s(np.ascontiguousarray(a[1][:3, :3]), np.ascontiguousarray(a[1][:3, 3]))
    tb = coal.Transform3s(np.ascontiguousarray(b[1][:3, :3]), np.ascontiguousarray(b[1][:3, 3]))
    return coal.collide(a[0], ta, b[0], tb, req, res) > 0


def _footprint_sig(fp: Footprint):
    return [[name, sh.kind, list(sh.size), sh.radius, list(sh.at.xyyaw())] for name, sh in fp.shapes()]


def _world_sig(scene: Scene):
    w = scene.workspace
    obs = [[o.name, list(o.pose.xyyaw()), [[s.kind, list(s.size), s.radius, list(s.at.xyyaw())] for s in o.shapes]]
           + ([[o.pose.z] + [[s.height, s.at.z] for s in o.shapes]] if scene_is_3d(scene) else [])
           for o in scene.obstacles]
    return {"workspace": [w.xmin, w.xmax, w.ymin, w.ymax], "obstacles": obs}


def _settings_sig(s: RoadmapSettings):
    return {"milestones": s.milestones, "max_neighbors": s.max_neighbors, "resolution": s.resolution}
