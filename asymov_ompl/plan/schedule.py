"""The schedule of a found plan (docs/plan-format.md, "The schedule"): which of its actions must
stay ordered, and when each runs on the robots' clocks, so that several robots act at once.

Two actions stay ordered when they interfere symbolically, when one robot performs both, or when
both are motions and the volumes they sweep (robot and load, grown by half the sampling step)
meet. The last rule makes the schedule collision-free in time without a check at instants: only
motions move shapes (a take or a put leaves every shape where it is), so any body a motion could
meet stands where it stood at that point of the sequential plan (which was validated) or in the
swept volume of a motion unordered with it, which is disjoint from the motion's. One exception:
to an arm, what a mobile base holds is a prism at every height (the collision rule), so a base's
take or put changes what an arm must avoid; it occupies the base holding the object where it
stands, and stays ordered with every arm motion whose sweep meets that.

It is conservative: two motions that cross the same spot at different times would stay ordered.
Synchronisation relaxes it for a motion and the next motion of another robot in the plan: the
later may start while the earlier runs if their bodies are apart at every instant, checked at
the instants of both motions' samples (`_clear`); otherwise it waits.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..geometry.collision import ContextChecker, Footprint
from ..scene.model import Pose, Scene, Shape, Timing, wrap_angle
from ..symbolic.effects import Compose, Decompose, Motion
from ..symbolic.numeric import fluents_of
from ..symbolic.task import SymbolicTask
from .postprocess import footprint_of, world_replay

SWEEP_STEP = 0.1  # m: the largest motion of any body point between two samples of a swept volume
DIGITS = 9  # decimals of the written times
SYNC_MIN_WAIT = 0.05  # s: a motion waiting for another one to pass waits at least this long a step


@dataclass
class _Step:
    """What one action of the plan reads, changes, occupies, and how long it lasts."""

    robot: str | None  # scene robot name
    reads: frozenset  # atoms and numeric fluents it reads
    writes: frozenset  # atoms and numeric fluents it changes
    footprint: Footprint | None  # a motion's moving shapes, grown by half the sampling step
    configs: np.ndarray | None  # (N, 3) the samples of a motion's path
    duration: float
    times: list[float] | None = None  # per path state, from the action's start (motions)
    path: np.ndarray | None = None  # (N, 3) the path's states, yaw unwrapped
    sample_times: np.ndarray | None = None  # when the motion is at each of `configs`, from its start
    spheres: np.ndarray | None = None  # an arm's motion among arms: (samples, G, 4), see _ArmSweep
    # a mobile base's take or put in a scene with arms: (footprint holding the object, its
    # configuration (1, 3)), what an arm must avoid while it lasts (module docstring)
    prism: tuple[Footprint, np.ndarray] | None = None
    sweep: _ArmSweep | None = None
    held: str | None = None  # the object the arm carries (scene name)

    def at(self, t: np.ndarray) -> np.ndarray:
        """(len(t), 3) configurations at times t from the motion's start (linear between states;
        at its ends before and after)."""
        times = np.asarray(self.times)
        return np.stack([np.interp(t, times, self.path[:, k]) for k in range(self.path.shape[1])], axis=1)


def schedule_plan(doc: dict, task: SymbolicTask, scene: Scene, parallel: bool = True) -> dict:
    """Write the schedule into a solved plan document (format asymov-plan/2: each step's robot,
    t_start, t_end, after, a motion's times; the document's `schedule`) and return `schedule`.
    Not `parallel`: each action after the one before it (the plan run one action at a time)."""
    arms: dict[str, _ArmSweep] = {}
    steps = [_describe(step, eff, task, scene, arms, config) for _, step, eff, config, _ in
             world_replay(doc["plan"], task, scene)]
    starts, ends, after = timetable(steps, parallel)
    for j, (step, s) in enumerate(zip(doc["plan"], steps)):
        t0 = starts[j]
        step.update(robot=s.robot, t_start=round(t0, DIGITS), t_end=round(ends[j], DIGITS), after=after[j])
        if s.times is not None:
            times = [round(t0 + t, DIGITS) for t in s.times]
            times[-1] = step["t_end"]
            step["motion"]["times"] = times
    schedule = {"parallel": parallel, "makespan": round(max(ends, default=0.0), DIGITS),
                "sequential": round(sum(s.duration for s in steps), DIGITS),
                "timing": {r.name: {"speed": r.timing.speed, "turn_rate": r.timing.turn_rate,
                                    "action": r.timing.action} for r in scene.robots}}
    doc["format"] = "asymov-plan/2"
    doc["schedule"] = schedule
    return schedule


def timetable(steps: list[_Step], parallel: bool = True) -> tuple[list[float], list[float], list[list[int]]]:
    """Start and end of each action, and the actions each one waits for (reduced), for actions
    in the order of the plan; not `parallel`: one after the other."""
    hard, soft = _orders(steps) if parallel else ([list(range(j)) for j in range(len(steps))],
                                                    [[] for _ in steps])
    starts: list[float] = []
    ends: list[float] = []
    for j, s in enumerate(steps):
        t0 = _earliest(j, steps, hard[j], soft[j], starts, ends)
        starts.append(t0)
        ends.append(t0 + s.duration)
    after = _reduced([sorted(set(hard[j]) | {i for i in soft[j] if starts[j] >= ends[i]})
                      for j in range(len(steps))])
    return starts, ends, after


def _orders(steps: list[_Step]) -> tuple[list[list[int]], list[list[int]]]:
    """Each action's earlier actions it must follow (hard), and those whose motions only meet
    its motion in space (soft: it may run at the same time as one when their bodies are apart at
    every instant). A soft pair is a motion and the next motion of another robot in the plan; any
    later motion of that robot whose space meets it stays hard (the argument: _clear)."""
    hard, soft = [], []
    for j, b in enumerate(steps):
        h, s = [], []
        for i in range(j):
            a = steps[i]
            if _ordered(a, b):
                h.append(i)
            elif a.spheres is not None and b.spheres is not None and _spheres_meet(a.spheres, b.spheres):
                first = next(k for k in range(i + 1, j + 1) if steps[k].robot == b.robot and steps[k].spheres is not None)
                (s if first == j else h).append(i)
            elif a.spheres is not None and b.footprint is not None and _prism_meets_spheres(b.footprint, b.configs,
                                                                                            a.spheres):
                h.append(i)  # an arm's and a mobile base's motions: one after the other where they meet
            elif a.footprint is not None and b.spheres is not None and _prism_meets_spheres(a.footprint, a.configs,
                                                                                              b.spheres):
                h.append(i)
            elif a.spheres is not None and b.prism is not None and _prism_meets_spheres(*b.prism, a.spheres):
                h.append(i)  # an arm's motion and a base's take or put there
            elif a.prism is not None and b.spheres is not None and _prism_meets_spheres(*a.prism, b.spheres):
                h.append(i)
            elif a.footprint is not None and b.footprint is not None and _meet(a, b):
                first = next(k for k in range(i + 1, j + 1) if steps[k].robot == b.robot and steps[k].footprint)
                (s if first == j else h).append(i)
        hard.append(h)
        soft.append(s)
    return hard, soft


def _earliest(j: int, steps: list[_Step], hard: list[int], soft: list[int], starts, ends) -> float:
    """The earliest start of action j after its hard predecessors' ends such that, against each
    soft predecessor i it overlaps, it starts no earlier than i and their bodies stay apart until
    both end; j waits in steps of a sixteenth of the overlap, at worst until i ends."""
    t0 = max((ends[i] for i in hard), default=0.0)
    while True:
        c = max([t0] + [starts[i] for i in soft if t0 < ends[i]])
        late = [i for i in soft if c < ends[i] and not _clear(steps[i], starts[i], steps[j], c)]
        if not late:
            return c
        wait = (ends[late[0]] - c) / 16
        t0 = ends[late[0]] if wait < SYNC_MIN_WAIT else c + wait


def _clear(a: _Step, start_a: float, b: _Step, start_b: float) -> bool:
    """Whether motion b started at start_b (>= start_a) keeps its bodies apart from motion a's
    at every instant until both have ended, each robot resting where its motion ends. Checked at
    the instants where either body's grown shapes were sampled (every point moves at most
    SWEEP_STEP between two, linearly in time, so half of it is the margin each was grown by).
    Before start_b, b's robot stands where b starts, as it stood in the sequential plan while a
    ran; after both, the sequential plan's own validation covers what follows (module docstring)."""
    end = max(start_a + a.duration, start_b + b.duration)
    ts = np.concatenate([start_a + a.sample_times, start_b + b.sample_times, [start_b, end]])
    ts = np.unique(ts[(ts >= start_b) & (ts <= end)])
    qa, qb = a.at(ts - start_a), b.at(ts - start_b)
    if a.spheres is not None:  # two arms: their grown spheres at each instant
        sa, sb = a.sweep.spheres(qa, a.held), b.sweep.spheres(qb, b.held)
        return not any(_spheres_meet(sa[k], sb[k]) for k in range(len(ts)))
    near = np.hypot(*(qa[:, :2] - qb[:, :2]).T) <= a.footprint.bounding_radius() + b.footprint.bounding_radius()
    if not near.any():
        return True
    checker, shapes = ContextChecker(a.footprint), [sh for _, sh in b.footprint.shapes()]
    return not any(checker.any_hit(qa[k:k + 1], [("b", shapes, Pose(*qb[k]))]) for k in np.flatnonzero(near))


def motion_times(path, timing: Timing) -> list[float]:
    """When the reference point is at each state of `path`, from the motion's start: between two
    states max(distance / speed, |turn| / turn_rate) (the robot's clock, docs/scene-format.md)."""
    p = np.asarray(path, dtype=float).reshape(-1, 3)
    if len(p) < 2:
        return [0.0] * len(p)
    d = np.hypot(*np.diff(p[:, :2], axis=0).T)
    turn = np.abs([wrap_angle(a) for a in np.diff(p[:, 2])])
    dt = np.maximum(d / timing.speed, turn / timing.turn_rate)
    return [0.0] + np.cumsum(dt).tolist()


def arm_motion_times(path, timing: Timing) -> list[float]:
    """When an arm is at each state of `path`, from the motion's start: the joint-space distance
    between two states over `speed` (rad/s of the Euclidean norm of the joint motion)."""
    p = np.asarray(path, dtype=float)
    if len(p) < 2:
        return [0.0] * len(p)
    return [0.0] + np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1) / timing.speed).tolist()


class _ArmSweep:
    """What an arm's motions sweep. Every collision geometry of the arm (and of what it holds) is
    held by a sphere (about the centre of its own bounding box); a motion is sampled so that no
    point moves more than SWEEP_STEP between two samples (the planner's bound on how far a point
    moves per joint-space distance, geometry/arm_body.py), and its spheres at the samples, grown by
    half of that, hold every point of the arm at every instant of the motion. Two motions whose
    grown spheres are apart can run at the same time; `box` bounds them all, to skip far pairs."""

    def __init__(self, scene: Scene, robot):
        from ..geometry.arm_body import holding, joint_reach, load_arm

        self.scene, self.robot = scene, robot
        self._load, self._holding, self._reach = load_arm, holding, joint_reach
        self._bodies: dict[str | None, tuple] = {}

    def _body(self, obj: str | None):
        if obj not in self._bodies:
            body = self._load(self.scene, self.robot) if obj is None else self._body(None)[0]
            if obj is not None:
                body = self._holding(body, self.scene.object(obj), self.scene.grasp(self.robot.name, obj))
            local = []
            for g in body.geometry.geometryObjects:
                g.geometry.computeLocalAABB()
                local.append((np.asarray(g.geometry.aabb_center, dtype=float), float(g.geometry.aabb_radius)))
            self._bodies[obj] = (body, self._reach(body), local)
        return self._bodies[obj]

    def spheres(self, configs: np.ndarray, obj: str | None) -> np.ndarray:
        """(len(configs), G, 4): centre and radius (grown by SWEEP_STEP / 2) of each geometry's
        sphere at each configuration."""
        body, _, local = self._body(obj)
        out = np.empty((len(configs), len(local), 4))
        for i, q in enumerate(configs):
            for k, (p, (c, r)) in enumerate(zip(body.placed(q), local)):
                tf = p.obj.getTransform()
                out[i, k, :3] = np.asarray(tf.getRotation()) @ c + np.asarray(tf.getTranslation())
                out[i, k, 3] = r + SWEEP_STEP / 2
        return out

    def samples(self, path: np.ndarray, times: np.ndarray, obj: str | None) -> tuple[np.ndarray, np.ndarray]:
        """Configurations along the path (linear between its states) with no point moving more
        than SWEEP_STEP between two, and when the motion is at each."""
        step = SWEEP_STEP / self._body(obj)[1]
        qs, ts = [path[:1]], [times[:1]]
        for k in range(len(path) - 1):
            a, b = path[k], path[k + 1]
            m = max(1, math.ceil(float(np.linalg.norm(b - a)) / step))
            f = (np.arange(1, m + 1) / m)[:, None]
            qs.append(a + f * (b - a))
            ts.append(times[k] + f[:, 0] * (times[k + 1] - times[k]))
        return np.vstack(qs), np.concatenate(ts)


def _prism_meets_spheres(footprint: Footprint, configs: np.ndarray, spheres: np.ndarray) -> bool:
    """Whether a mobile base's footprint at `configs` (a motion's: grown by half the sampling
    step, at its samples), a prism at every height to an arm, meets an arm's swept spheres: in
    the plane, the footprint against the spheres' discs."""
    discs = spheres.reshape(-1, 4)
    rb = footprint.bounding_radius()
    lo, hi = configs[:, :2].min(0) - rb, configs[:, :2].max(0) + rb
    discs = discs[((discs[:, :2] + discs[:, 3:] >= lo) & (discs[:, :2] - discs[:, 3:] <= hi)).all(1)]
    if not len(discs):
        return False
    shapes = [Shape("cylinder", radius=float(r), at=Pose(float(x), float(y), 0.0)) for x, y, _, r in discs.tolist()]
    return ContextChecker(footprint).any_hit(configs, [("arm", shapes, Pose(0.0, 0.0, 0.0))])


def _spheres_meet(a: np.ndarray, b: np.ndarray) -> bool:
    """Whether any sphere of `a` (..., 4) meets any of `b`, in blocks (memory stays small)."""
    a, b = a.reshape(-1, 4), b.reshape(-1, 4)
    lo = np.maximum(a[:, :3].min(0) - a[:, 3].max(), b[:, :3].min(0) - b[:, 3].max())
    hi = np.minimum(a[:, :3].max(0) + a[:, 3].max(), b[:, :3].max(0) + b[:, 3].max())
    if (lo > hi).any():
        return False
    a = a[((a[:, :3] + a[:, 3:] >= lo) & (a[:, :3] - a[:, 3:] <= hi)).all(1)]
    b = b[((b[:, :3] + b[:, 3:] >= lo) & (b[:, :3] - b[:, 3:] <= hi)).all(1)]
    for k in range(0, len(a), 256):
        blk = a[k:k + 256]
        d2 = ((blk[:, None, :3] - b[None, :, :3]) ** 2).sum(-1)
        if (d2 <= (blk[:, None, 3] + b[None, :, 3]) ** 2).any():
            return True
    return False


def _describe(step: dict, eff, task: SymbolicTask, scene: Scene, arms: dict, config: dict) -> _Step:
    """What one plan step reads and changes (atoms, numeric fluents), who performs it, its motion;
    `config`: where each robot stands before it (world_replay)."""
    action = task.action(step["action"], tuple(step["args"]))
    reads = set(action.pre | action.pre_neg)
    for _, left, right in action.num_pre:
        reads |= fluents_of(left) | fluents_of(right)
    writes = set(action.add | action.delete)
    for _, fluent, value in action.num_eff:
        writes.add(fluent)
        reads |= fluents_of(value)
    robot = _robot_of(action, eff, task, scene)
    timing = scene.robot(robot).timing if robot else Timing()
    return _step_of(step, eff, task, scene, arms, robot, reads, writes, timing, config)


def _step_of(step: dict, eff, task: SymbolicTask, scene: Scene, arms: dict, robot, reads, writes, timing,
             config: dict | None = None) -> _Step:
    """The _Step of `_describe`: its motion's samples and swept volume, or a take's or put's time
    (and, a mobile base's among arms, the prism it holds where it stands)."""
    if isinstance(eff, Motion) and scene.robot(robot).arm is not None:
        # its clock runs on the joint-space distance; with other robots in the scene, what it
        # sweeps orders it with their motions (and with a base's takes and puts)
        times = arm_motion_times(step["motion"]["path"], timing)
        if len(scene.robots) == 1:
            return _Step(robot, frozenset(reads), frozenset(writes), None, None, times[-1], times)
        sweep = arms.setdefault(robot, _ArmSweep(scene, scene.robot(robot)))
        held = task.vocabulary.composed.get(eff.entity, (None, None))[1]
        held = task.vocabulary.entity_of[held] if held else None
        path = np.asarray(step["motion"]["path"], dtype=float)
        configs, sample_times = sweep.samples(path, np.asarray(times), held)
        return _Step(robot, frozenset(reads), frozenset(writes), None, configs, times[-1], times, path, sample_times,
                     spheres=sweep.spheres(configs, held), sweep=sweep, held=held)
    if isinstance(eff, Motion):
        return motion_step(robot, reads, writes, footprint_of(eff.entity, task, scene)[1], step["motion"]["path"],
                           timing)
    # a take or a put changes no shape's place: it occupies nothing new, except, to an arm, a
    # mobile base's load (a prism at every height from the take to the put)
    prism = None
    if (isinstance(eff, (Compose, Decompose)) and config is not None and scene.robot(robot).arm is None
            and any(r.arm is not None for r in scene.robots)):
        q = config[eff.robot] if isinstance(eff, Compose) else config[eff.composite]
        prism = (footprint_of(eff.composite, task, scene)[1].inflated(SWEEP_STEP / 2), np.asarray([q], dtype=float))
    return _Step(robot, frozenset(reads), frozenset(writes), None, None, timing.action, prism=prism)


def motion_step(robot: str, reads, writes, footprint: Footprint, path, timing: Timing) -> _Step:
    """A motion of `robot`'s `footprint` (as it is: grown here) along `path` on its clock."""
    path = _unwrapped(path)
    times = motion_times(path, timing)
    configs, sample_times = _samples(path, np.asarray(times), footprint.bounding_radius())
    return _Step(robot, frozenset(reads), frozenset(writes), footprint.inflated(SWEEP_STEP / 2), configs,
                 times[-1], times, path, sample_times)


def _robot_of(action, eff, task: SymbolicTask, scene: Scene) -> str | None:
    """The scene robot performing the action: a motion's, the one of a composition made or broken,
    else the first robot among the arguments; None when no robot does."""
    vocab = task.vocabulary
    if isinstance(eff, Motion):
        entity = vocab.composed.get(eff.entity, (eff.entity, None))[0]
        return vocab.entity_of[entity]
    if isinstance(eff, (Compose, Decompose)):
        return vocab.entity_of[eff.robot]
    robots = {r.pddl_name.lower(): r.name for r in scene.robots}
    for a in action.args:
        name = vocab.composed.get(a, (a, None))[0]
        if name in robots:
            return robots[name]
    return None


def _unwrapped(path) -> np.ndarray:
    """The path's states with yaw made continuous (each step the short way round)."""
    p = np.asarray(path, dtype=float).reshape(-1, 3).copy()
    if len(p) > 1:
        p[1:, 2] = p[0, 2] + np.cumsum([wrap_angle(d) for d in np.diff(p[:, 2])])
    return p


def _samples(path: np.ndarray, times: np.ndarray, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """Configurations along `path` (linear between its states, yaw unwrapped) such that no point
    within `reach` of the reference point moves more than SWEEP_STEP between two of them (it
    moves at most the translation plus `reach` times the turn), and
    when the motion is at each (its states' `times`, linear between)."""
    qs, ts = [path[:1]], [times[:1]]
    for k in range(len(path) - 1):
        a, b = path[k], path[k + 1]
        m = max(1, math.ceil((math.hypot(*(b[:2] - a[:2])) + abs(b[2] - a[2]) * reach) / SWEEP_STEP))
        s = (np.arange(1, m + 1) / m)[:, None]
        qs.append(a + s * (b - a))
        ts.append(times[k] + s[:, 0] * (times[k + 1] - times[k]))
    return np.vstack(qs), np.concatenate(ts)


def _ordered(a: _Step, b: _Step) -> bool:
    """Whether two actions must keep their order whatever the geometry: they interfere
    symbolically, or one robot performs both."""
    if a.writes & (b.reads | b.writes) or b.writes & a.reads:
        return True
    return a.robot is not None and a.robot == b.robot


def _meet(a: _Step, b: _Step) -> bool:
    """Whether the space a occupies meets the space b occupies (shapes already grown)."""
    ra, rb = a.footprint.bounding_radius(), b.footprint.bounding_radius()
    lo_a, hi_a = a.configs[:, :2].min(0) - ra, a.configs[:, :2].max(0) + ra
    lo_b, hi_b = b.configs[:, :2].min(0) - rb, b.configs[:, :2].max(0) + rb
    if (hi_a < lo_b).any() or (hi_b < lo_a).any():
        return False
    # b's configurations near a's swept box, as placed shapes; a's configurations against them
    near = ((b.configs[:, :2] > lo_a - rb) & (b.configs[:, :2] < hi_a + rb)).all(axis=1)
    shapes = [sh for _, sh in b.footprint.shapes()]
    others = [(f"b{k}", shapes, Pose(*q)) for k, q in enumerate(b.configs[near].tolist())]
    return ContextChecker(a.footprint).any_hit(a.configs, others)


def _reduced(preds: list[list[int]]) -> list[list[int]]:
    """The transitive reduction of an order given as each action's earlier predecessors."""
    below: list[set[int]] = []  # every action each one comes after
    out = []
    for ps in preds:
        implied = set().union(*(below[i] for i in ps)) if ps else set()
        out.append([i for i in ps if i not in implied])
        below.append(implied | set(ps))
    return out
