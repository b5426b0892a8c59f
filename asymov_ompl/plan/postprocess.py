"""Post-processing of a found plan (design: "After the goal"): drop redundant actions, then shorten
every trajectory in its own context. The independent validator has the last word: a processed plan
it rejects is never returned (the motion it rejects keeps its search path, or the whole plan falls
back to the unprocessed one).

Redundant actions, each change kept only if the symbolic replay (the task's ground actions from the
initial state) still reaches the goal:
- a run of successive motions of one entity that brings it back to the configuration it started
  from (a zero-length motion, a transit there and back): dropped;
- two successive motions of one entity on one roadmap: merged into the ground action that goes
  from the first's start position to the second's goal position, when the task has one.
"Successive" is the entity's own order: other entities' actions may come in between (a plan of
several robots). Then the change alters the world those actions see, so it is kept only if the
validator accepts the whole plan it makes (a merged motion goes where the first was, else where
the second was), and only within the time budget.

Smoothing: OMPL's PathSimplifier on the robot's own space, checked as the planner checks (the
roadmap's footprint and step) against the static world and the objects and robots where they are at
that step (the carried object exempt from the objects below the site it was just taken from and
the one it is put on next, by its holder's own previous and next actions whatever the other robots
do in between: docs/scene-format.md "Collision rule").
"""
from __future__ import annotations

import copy
import math
import time

from ompl import geometric as og
from ompl import util as ou

from ..checker.validate import CheckInputs, load_inputs, validate_plan
from ..errors import InputError
from ..geometry.collision import Footprint
from ..roadmaps.avoidance import Holding, Other, avoided, config_validity
from ..roadmaps.roadmap_set import RoadmapSet
from ..roadmaps.spaces import make_space
from ..scene.model import Pose, Robot, Scene
from ..symbolic.effects import Compose, Decompose, Motion, classify
from ..symbolic.task import SymbolicTask
from .plan_io import path_length, show_arg, unscheduled

SAME_TOL = 1e-6  # m and rad: "the same configuration" (the validator's endpoint tolerance)
GAIN_TOL = 1e-6  # m: a smoothed path must be shorter by more than this to be kept
SIMPLIFY_ROUNDS = 8  # rope shortcut + collapse rounds at most (each is deterministic)
# states of a motion's path given to the simplifier at most: its vertex collapsing costs the square
# of their number, inside one OMPL call that neither the time limit nor a signal can stop (a
# turning radius of 0.01 m: paths of 14,658 states, over 15 min). A longer path is given every
# k-th state (its ends kept). Of the 59 reference plans only passing seed 1's transfer is longer:
# thinned, it was shortened to 1.4 cm less than before (the others have at most 750 states)
MAX_SIMPLIFY_STATES = 1000
# s: paths are shortened for this long at most (one motion's shortening runs to its end; the later
# motions keep the search's paths). GHTP-3: 0.5-4 s; a turning radius of 0.01 m: 197 s without it
SMOOTH_BUDGET_S = 30.0


def plan_path_length(doc: dict, joints: bool = False) -> float:
    return sum(path_length(s["motion"]["path"], joints) for s in doc["plan"] if s.get("motion"))


def postprocess(doc: dict, task: SymbolicTask, scene: Scene, roadmaps: RoadmapSet | None = None,
                check: CheckInputs | None = None, budget_s: float = SMOOTH_BUDGET_S) -> tuple[dict, dict]:
    """A new, validated plan document (sequential, format 1: with a `postprocess` stats entry)
    and the stats. Paths are shortened for `budget_s` seconds at most (the motion under way
    finishes; the later ones keep their paths: `unsmoothed_motions`). `roadmaps`
    (the planner's, built or not) gives the footprints and check steps the planner used; without
    it, an unbuilt RoadmapSet of the scene does. `check` is what the independent validator reads
    (checker/validate.py); without it, it is read from the files the document names."""
    if check is None:
        check = load_inputs(doc["inputs"]["domain"], doc["inputs"]["problem"], scene)

    t0 = time.perf_counter()
    doc = unscheduled(doc)  # a processed plan is a sequential one, to be scheduled again
    joints = any(r.arm is not None for r in scene.robots)
    stats = {"plan_length_before": len(doc["plan"]), "path_length_before": plan_path_length(doc, joints)}
    if not doc.get("solved"):
        return _unchanged(doc, stats, "the document holds no solved plan", t0)
    if not _replays(doc["plan"], task):  # not a plan of this task: nothing to improve safely
        return _unchanged(doc, stats, "the plan does not reach the goal in the symbolic replay", t0)
    steps = copy.deepcopy(doc["plan"])
    rest = {k: v for k, v in doc.items() if k != "plan"}

    def valid(plan: list[dict]) -> bool:  # (a whole validation each: within the budget only)
        return time.perf_counter() < t0 + budget_s and validate_plan(dict(rest, plan=plan), check).valid

    steps, removed, merged = _reduce(steps, task, valid)
    originals = [s["motion"]["path"] if s["motion"] else None for s in steps]
    if roadmaps is None:
        roadmaps = RoadmapSet(scene, task.vocabulary, doc["inputs"]["seed"], None)  # footprints only: no OMPL
    steps, smoothed, late = _smooth(steps, task, scene, roadmaps, t0 + budget_s)
    new = copy.deepcopy({k: v for k, v in doc.items() if k != "plan"})
    new["plan"] = steps
    reverted = 0
    while True:
        report = validate_plan(new, check)
        if report.valid:
            break
        k = report.violations[0].index
        if 0 <= k < len(steps) and originals[k] is not None and steps[k]["motion"]["path"] is not originals[k]:
            steps[k]["motion"]["path"] = originals[k]  # this motion keeps its search path
            reverted += 1
            continue
        return _unchanged(doc, stats, report.violations[0].message, t0)
    stats.update({"plan_length_after": len(steps), "path_length_after": plan_path_length(new, joints),
                  "removed_actions": removed, "merged_motions": merged, "smoothed_motions": smoothed - reverted,
                  "reverted_motions": reverted, "unsmoothed_motions": late, "fallback": False,
                  "time_s": time.perf_counter() - t0})
    new["stats"] = dict(new.get("stats", {}), plan_length=len(steps))
    new["postprocess"] = stats
    return new, stats


def _unchanged(doc: dict, stats: dict, reason: str, t0: float) -> tuple[dict, dict]:
    """The input plan, with stats saying why post-processing gave up."""
    stats.update({"plan_length_after": stats["plan_length_before"], "path_length_after": stats["path_length_before"],
                  "removed_actions": 0, "merged_motions": 0, "smoothed_motions": 0, "reverted_motions": 0,
                  "fallback": True, "fallback_reason": reason, "time_s": time.perf_counter() - t0})
    new = copy.deepcopy(doc)
    new["postprocess"] = stats
    return new, stats


# --- redundant actions ------------------------------------------------------------------------

def _ground(step: dict, task: SymbolicTask):
    return task.action(step["action"], tuple(step["args"]))


def _replays(steps: list[dict], task: SymbolicTask) -> bool:
    """Does the action sequence apply from the initial state and reach the goal?"""
    state = task.init
    for s in steps:
        a = _ground(s, task)
        if a is None or not a.applicable(state):
            return False
        state = a.apply(state)
    return task.is_goal(state)


def _motion_of(step: dict, task: SymbolicTask) -> Motion | None:
    a = _ground(step, task)
    eff = classify(a, task.vocabulary) if a is not None and step.get("motion") else None
    return eff if isinstance(eff, Motion) else None


def _same(a, b) -> bool:
    if len(a) != 3:  # an arm's joint values
        return max(abs(x - y) for x, y in zip(a, b)) <= SAME_TOL
    return (math.hypot(a[0] - b[0], a[1] - b[1]) <= SAME_TOL
            and abs(math.remainder(a[2] - b[2], 2 * math.pi)) <= SAME_TOL)


def _reduce(steps: list[dict], task: SymbolicTask, valid=None) -> tuple[list[dict], int, int]:
    """Apply the first change that keeps the replay valid, until none does. Returns the steps and
    the numbers of actions removed and of merges. A change that moves an entity's motions across
    other entities' actions (a plan of several robots) changes the world those actions see: it
    is kept only if `valid(steps)` (the independent validator) accepts the plan it makes."""
    removed = merged = 0
    while True:
        change = _drop_return(steps, task, valid) or _merge_pair(steps, task, valid)
        if change is None:
            return steps, removed, merged
        steps, r, m = change
        removed, merged = removed + r, merged + m


def _own_motions(steps: list[dict], motions: list, i: int) -> list[int]:
    """The indices of the run of motions of step i's entity that starts at i: its next steps,
    skipping those of other entities (which do not name it), up to its first step that is not a
    motion."""
    entity = motions[i].entity
    run = [i]
    for k in range(i + 1, len(steps)):
        if entity not in (x.lower() for x in steps[k]["args"]):
            continue
        if motions[k] is None or motions[k].entity != entity:
            break
        run.append(k)
    return run


def _accepted(candidate: list[dict], task: SymbolicTask, across: bool, valid) -> bool:
    return _replays(candidate, task) and (not across or (valid is not None and valid(candidate)))


def _drop_return(steps, task, valid=None):
    """Drop the longest run of motions of one entity ending where it started."""
    motions = [_motion_of(s, task) for s in steps]
    for i, m in enumerate(motions):
        if m is None:
            continue
        run = _own_motions(steps, motions, i)
        for n in range(len(run), 0, -1):
            k = run[n - 1]
            if _same(steps[i]["motion"]["path"][0], steps[k]["motion"]["path"][-1]):
                dropped = set(run[:n])
                candidate = [s for j, s in enumerate(steps) if j not in dropped]
                if _accepted(candidate, task, k - i + 1 > n, valid):
                    return candidate, n, 0
    return None


def _merge_pair(steps, task, valid=None):
    """Merge two successive motions i and j of one entity on one roadmap into one ground action,
    done where the first was or where the second was when other entities act in between."""
    motions = [_motion_of(s, task) for s in steps]
    for i in range(len(steps) - 1):
        m1 = motions[i]
        if m1 is None:
            continue
        run = _own_motions(steps, motions, i)
        if len(run) < 2:
            continue
        j = run[1]
        m2 = motions[j]
        if m1.roadmap != m2.roadmap:
            continue
        a, a2 = _ground(steps[i], task), _ground(steps[j], task)
        # the first's start with the second's goal: either the first's arguments with the goal
        # replaced, or the second's with the start replaced (its other arguments may describe
        # the goal, as GHTP's TRANSFER does)
        want = Motion(m1.entity, m1.start, m2.goal, m1.roadmap)
        b = None
        for base, old, new in ((a, m1.goal, m2.goal), (a2, m2.start, m1.start)):
            if base.name != a.name:
                continue
            c = task.action(base.name, tuple(new if x == old else x for x in base.args))
            if c is not None and classify(c, task.vocabulary) == want:
                b = c
                break
        if b is None:
            continue
        motion = dict(steps[i]["motion"], path=steps[i]["motion"]["path"] + steps[j]["motion"]["path"][1:])
        step = {"action": steps[i]["action"], "args": [show_arg(task, x) for x in b.args], "motion": motion}
        between = steps[i + 1:j]
        for candidate in ([*steps[:i], step, *between, *steps[j + 1:]], [*steps[:i], *between, step, *steps[j + 1:]]):
            if _accepted(candidate, task, bool(between), valid):
                return candidate, 1, 1
            if not between:
                break
    return None


# --- smoothing in context ---------------------------------------------------------------------

def world_replay(steps: list[dict], task: SymbolicTask, scene: Scene):
    """Yield (index, step, effect, config, site) with the world before each step: config = PDDL
    robot or composed robot -> (x, y, yaw), site = PDDL object -> placement name (carried objects
    are absent). Shared with the pictures, so both read the plan the same way."""
    config = {r.pddl_name.lower(): tuple(r.start_config()) for r in scene.robots}
    site = {o.pddl_name.lower(): o.initial for o in scene.objects}
    for i, step in enumerate(steps):
        a = _ground(step, task)
        if a is None:
            raise InputError(f"action {i} ({' '.join([step['action']] + step['args'])}) is not an action of "
                             f"this domain and problem", key=f"plan[{i}]")
        eff = classify(a, task.vocabulary)
        yield i, step, eff, dict(config), dict(site)
        advance(step, eff, config, site, task)


def advance(step: dict, eff, config: dict, site: dict, task: SymbolicTask) -> None:
    """Update the world (config, site) by one step."""
    if isinstance(eff, Motion):
        config[eff.entity] = tuple(step["motion"]["path"][-1])
    elif isinstance(eff, Compose):
        config[eff.composite] = config.pop(eff.robot)
        site.pop(eff.obj)
    elif isinstance(eff, Decompose):
        config[eff.robot] = config.pop(eff.composite)
        site[eff.obj] = task.vocabulary.positions[eff.obj_pos].site


def _smooth(steps: list[dict], task: SymbolicTask, scene: Scene, roadmaps: RoadmapSet,
            until: float = math.inf) -> tuple[list[dict], int, int]:
    """Shorten each motion in its context (the world replayed up to it), while the clock
    (perf_counter) is before `until`: (steps, motions shortened, motions left as they were for
    lack of time)."""
    replay = list(world_replay(steps, task, scene))
    smoothed, late, statics = 0, 0, {}  # one StaticChecker per roadmap (its clearance grid takes a while)
    for i, step, eff, config, site in replay:
        if isinstance(eff, Motion):
            if time.perf_counter() > until:
                late += 1
                continue
            earlier = replay[i - 1::-1] if i > 0 else []
            before = _holders_step(earlier, eff.entity)
            after = _holders_step(replay[i + 1:], eff.entity)
            key = roadmaps.key_of(eff.entity)
            if key not in statics:
                statics[key] = roadmaps.static_checker(key)  # the roadmap's own (built once)
            bodies = avoided(roadmaps, eff.entity, site, _others(eff, earlier, config, task, roadmaps),
                             _holding(eff, before, after, task))
            valid = config_validity(roadmaps, key, statics[key], bodies)
            path = _shorten(step["motion"]["path"], eff, valid, task, scene, roadmaps)
            if path is not None:
                step["motion"] = dict(step["motion"], path=path)  # same ends: the replay goes on
                smoothed += 1
    return steps, smoothed, late


def _holders_step(replay, entity: str):
    """The effect of the first step of `replay` (world_replay entries, in the order to look) that
    makes, moves or puts down `entity`, or None: the other robots' steps and the purely symbolic
    ones leave a holder's collision rule as it is."""
    for _, _, eff, _, _ in replay:
        if (isinstance(eff, Motion) and eff.entity == entity) or \
                (isinstance(eff, (Compose, Decompose)) and eff.composite == entity):
            return eff
    return None


def _holding(m: Motion, before, after, task: SymbolicTask) -> Holding:
    """The mover's history as the collision rule reads it (roadmaps/avoidance.py), from its holder's
    step before motion m and after it: the site it was just taken from, the one it is put on next."""
    if m.roadmap != "ta":
        return Holding()
    pos = task.vocabulary.positions
    took = pos[m.start].site if isinstance(before, Compose) and pos[before.obj_pos].site == pos[m.start].site else None
    puts = pos[m.goal].site if isinstance(after, Decompose) and pos[after.obj_pos].site == pos[m.goal].site else None
    return Holding(took, puts)


def _others(m: Motion, earlier, config: dict, task: SymbolicTask, roadmaps: RoadmapSet) -> dict[str, Other]:
    """The other robots where they are before motion m, each composed one with the site it just took
    its object from when its last step (in `earlier`, latest first) is that take."""
    pos = task.vocabulary.positions
    out = {}
    for e, q in config.items():
        if e == m.entity:
            continue
        took = _holders_step(earlier, e) if e in task.vocabulary.composed else None
        out[e] = Other(roadmaps.key_of(e), tuple(q), tuple(q),
                       pos[took.obj_pos].site if isinstance(took, Compose) else None)
    return out


def footprint_of(entity: str, task: SymbolicTask, scene: Scene) -> tuple[Robot, Footprint]:
    """(scene robot, footprint) of a robot or a composed robot, as it is (not grown by the
    planner's margin): what the pictures draw."""
    vocab = task.vocabulary
    if entity in vocab.composed:
        rp, op = vocab.composed[entity]
        robot, obj = scene.robot(vocab.entity_of[rp]), scene.object(vocab.entity_of[op])
        grasp = scene.grasp(robot.name, obj.name)
        return robot, Footprint.holding(robot.footprint, obj.shapes, Pose(grasp.reach, 0.0))
    robot = scene.robot(vocab.entity_of[entity])
    return robot, Footprint({"body": robot.footprint})


def _thinned(path: list, most: int) -> list:
    """At most `most` states of the path, every k-th one and its last (the simplifier's input;
    what it returns is checked again by the validator, a motion that fails keeps its path)."""
    if len(path) <= most:
        return path
    k = -(-(len(path) - 1) // (most - 1))
    return path[::k] + ([path[-1]] if (len(path) - 1) % k else [])


def _shorten(path, m: Motion, valid, task, scene, roadmaps) -> list | None:
    """The motion's path shortened in its context, or None when no shorter valid path was found.

    PathSimplifier's rope shortcutting and vertex collapsing draw no random numbers, so the result
    does not depend on what else used OMPL's RNG in the process (roadmaps built or loaded from the
    cache); they are repeated while they gain (its randomised simplify() gave longer paths)."""
    vocab = task.vocabulary
    robot = scene.robot(vocab.entity_of[vocab.composed[m.entity][0] if m.entity in vocab.composed else m.entity])
    resolution = roadmaps.settings[roadmaps.key_of(m.entity)].resolution  # the roadmap's check step (path length)
    space = make_space(robot, scene.workspace)
    si = space.space_information(valid, resolution)
    si.setup()
    geometric = og.PathGeometric(si)
    for q in _thinned(path, MAX_SIMPLIFY_STATES):
        geometric.append(space.to_state(q))
    simplifier, best = og.PathSimplifier(si), geometric.length()
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_ERROR)  # an invalid input path makes OMPL warn per step; the validator reports it
    try:
        for _ in range(SIMPLIFY_ROUNDS):
            simplifier.ropeShortcutPath(geometric)
            simplifier.collapseCloseVertices(geometric)
            if geometric.length() > best - GAIN_TOL:
                break
            best = geometric.length()
    finally:
        ou.setLogLevel(level)
    waypoints = [space.from_state(s) for s in geometric.getStates()]
    dense = [list(path[0])]
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        dense += space.interpolate_batch(a, b, resolution)[1:].tolist()
    dense[-1] = list(path[-1])  # the ends stay exactly where the plan had them
    joints = robot.arm is not None
    if path_length(dense, joints) >= path_length(path, joints) - GAIN_TOL:
        return None
    return [[round(float(v), 9) for v in q] for q in dense]
