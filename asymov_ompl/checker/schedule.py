"""The validator's checks of a schedule (format `asymov-plan/2`, docs/plan-format.md "The schedule"):
when each action of a plan runs, and whether the plan run that way is still valid.

They run after the sequential replay of the plan list (checker/validate.py), which fills one `Done`
per step: what the step requires and changes (ground from the lifted schema), and what it does
geometrically. Written from the spec, not from the planner's scheduler (plan/schedule.py), with the
validator's own planar geometry and collision rule (the replay's helpers):

1. each step's times: `t_start <= t_end`, finite, from 0; a motion's `times` one per path state,
   non-decreasing, from `t_start` to `t_end` (within TIME_TOL); each step of a path within its
   robot's speed and turn rate (the scene's `timing`; slack CLOCK_SLACK s per step and relative);
   the step's `robot` is the one the validator derives; `after` lists earlier actions that end
   before it starts (within ORDER_TOL);
2. a robot does one action at a time, in the plan's order;
3. two actions `i < j` with `t_start(j) < t_end(i)` are independent: no atom one adds or deletes is
   a precondition (positive or negative) or an effect of the other, no numeric fluent one changes
   is read or changed by the other;
4. the replay in time: each motion is checked at instants such that no point of any moving body
   moves more than the resolution between two consecutive ones: the union of its own instants and
   those of every motion of another robot running meanwhile, each motion's instants cutting each of
   its path steps into pieces along which no point of its body (and load) moves more than the
   resolution (a point at distance r from the reference point moves at most d + r |turn| along a
   step that moves the reference point d and turns it by turn, interpolated linearly), plus every
   action's start and end. At each instant the mover (body and load) is checked against the
   obstacles, the workspace border, every object on its site and every other robot with its load
   where they are at that instant, under the sequential replay's collision rule per holder.

Arms (robots with `arm`, checked in 3D by the sequential replay, checker/arm.py): a motion's path
steps are timed in joint space (`speed`: rad/s of the joint-space path, the Euclidean length of
each step's change of q), q linear in time between two path states. An arm's motion `a` is
replayed in time when another robot's motion, take or put runs out of the plan's order with it:
overlaps it, or comes before it in the plan and ends after it starts, or after it and starts
before it ends. Otherwise every other robot and every object is,
all along `a`, where the sequential replay had it when `a` came, and that check is the check in
time. Replayed, the arm (links that move, and its load) is checked (checker/arm.py, rules 4 and 5,
coal with no margin) against every other arm at that instant (all its links, and its load when it
holds one: linear in q on its own clock while it moves, at its configuration otherwise) and every
object standing on its site at that instant (where the arm that put it left it), under the
collision rule per holder, and every mobile base (body and load, as prisms: checker/arm.py rule 7)
where it is at that instant (linear on its clock while it moves, as in 4.); the obstacles are where
the sequential replay checked them. A mobile base's motion, replayed in time as in 4., is also
checked against every arm (all its links and its load, in 3D) where it is at each instant (linear
in q on its clock while it moves, at its configuration otherwise); its instants are the union of
4.'s and those of every arm's motion running meanwhile. Between two consecutive ones no point of
the base or its load moves more than the resolution in the plane (4.'s pieces), so no point of
its prisms does (a prism is its outline at every height), and no point of any arm or its load
more than the resolution (the arm's pieces below); a base and an arm therefore meet, if at all, at
a checked instant or within twice the resolution of one, as two mobile robots do in 4. What a
robot holds changes only at a take's or a put's start or end, which are instants. So a base's
motion, take or put may run while an arm moves: a base's take or put stands still, and the arm's
motion replayed in time meets it at the arm's instants.
The instants, and why they suffice (dense checking, no margin: the guarantee of the sequential
replay, checker/arm.py "Sampling bound"): each arm motion's own instants cut each path step into
m = ceil(sum_i R_i |dq_i| / resolution) equal pieces of time, R_i the arm's (and load's) sweep
radii, so that along a piece no point of that arm or its load moves more than the resolution (q
is linear in time along it). `a` is checked at the union of its own instants, those of every
other arm's motion running meanwhile and every action's start and end in its span: that union
refines each motion's pieces, so between two consecutive checked instants no point of any arm
moves more than the resolution (two points of two arms, at most twice it relative to each other,
as for two mobile robots above), and nothing else changes between them (takes and puts change
what is held only at those starts and ends). Both arms of two overlapping motions are each checked
as the mover, so the link of one that moves meets the base of the other.

Convention for takes and puts: during a take or a put the object stands on its site and the robot
stands unladen at its grasp; the object is lifted at the take's `t_end` and set down at the put's
`t_start` (it is at the same place either way; what changes is only whose load it is, which
matters for the collision rule's exemptions).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from . import arm as arm3d
from .planar import fmt, wrap, xyyaw

SCHEDULE_FORMAT = "asymov-plan/2"
TIME_TOL = 1e-6  # s: a motion's first and last times against its step's t_start and t_end; the makespan
ORDER_TOL = 1e-9  # s: an action starts before another ends when earlier by more than this
CLOCK_SLACK = 1e-6  # s per path step, and relative: the written times' rounding


@dataclass
class Done:
    """One step of the plan as the sequential replay applied it."""

    i: int
    text: str  # "(TRANSIT R P1 P2)"
    schema: object  # the lifted ActionSchema
    binding: dict
    pre: frozenset  # ground atoms of its preconditions, positive and negative
    add: frozenset
    delete: frozenset
    kind: str | None  # 'motion' | 'take' | 'put' | None (symbolic)
    entity: str | None = None  # PDDL robot or composition that moves, or the composition made or broken
    path: np.ndarray | None = None  # motion: (n, 3)
    taken: str | None = None  # motion: the site its load was just taken from, if exempt from there
    sites: list = field(default_factory=list)  # motion: sites whose lower objects its load passes above
    held: str | None = None  # motion: the holder's "just taken" site when it starts (any other's view)
    obj: str | None = None  # take, put: the object
    site: object = None  # take, put: the Placement
    config: np.ndarray | None = None  # take, put: the robot's configuration
    load3: list = field(default_factory=list)  # an arm's motion, take: what it holds then (checker/arm.py Geoms)
    pose3: np.ndarray | None = None  # an arm's put: where the object stands (4x4)


@dataclass
class _Timed:
    """A step with its times (seconds) and its robot (scene name, None for none)."""

    done: Done
    t0: float
    t1: float
    robot: str | None
    times: np.ndarray | None = None  # motion: one per path state
    yaw: np.ndarray | None = None  # motion: the path's yaw unwrapped (interpolated linearly)
    instants: np.ndarray | None = None  # motion: its own sample instants


@dataclass
class _State:
    """A robot's state from time t on (until its next state)."""

    t: float
    entity: str
    q: np.ndarray | None  # (1, 3) at rest
    move: _Timed | None  # in motion
    held: str | None  # site its load was just taken from (the collision rule), else None
    act: int | None  # the action that brought it into this state (None: the plan's start)
    load3: list = field(default_factory=list)  # an arm: what it holds (checker/arm.py Geoms)


def check_schedule(replay, doc: dict) -> None:
    """Check the schedule of a format 2 document whose plan list `replay` has replayed (its `done`);
    raise the replay's failure at the first violation."""
    schedule = doc.get("schedule")
    if not isinstance(schedule, dict):
        replay.fail_at(-1, "", "format", f"a {SCHEDULE_FORMAT} document needs a 'schedule' mapping")
    timed = _read_steps(replay, doc["plan"])
    _check_summary(replay, schedule, timed)
    _check_robots(replay, timed)
    _check_independence(replay, timed)
    _replay_in_time(replay, timed)


# --- 1. each step's times ----------------------------------------------------------------------

def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _fail(replay, d: Done, kind: str, message: str, time: float | None = None, **details):
    replay.fail_at(d.i, d.text, kind, f"action {d.i} {d.text}: {message}", time, **details)


def _performers(replay, d: Done) -> tuple[set, str]:
    """The robots (scene names, None for none) the step may say performs it, and in words."""
    vocab = replay.vocab
    if d.kind == "motion":
        name = replay.robot_of(d.entity)[0].name
        return {name}, f"robot {name}, whose motion it is"
    if d.kind in ("take", "put"):
        name = replay.name(vocab.composed[d.entity][0])
        return {name}, f"robot {name}, whose composition it {'makes' if d.kind == 'take' else 'breaks'}"
    robots = {r.pddl_name.lower(): r.name for r in replay.scene.robots}
    among = []
    for a in d.binding.values():
        r = vocab.composed.get(a, (a, None))[0]
        if r in robots and robots[r] not in among:
            among.append(robots[r])
    return set(among) | {None}, ("null or one of the robots among its arguments (" + ", ".join(among) + ")"
                                 if among else "null: no robot is among its arguments")


def _read_steps(replay, steps: list) -> list[_Timed]:
    out: list[_Timed] = []
    for step, d in zip(steps, replay.done):
        t0, t1 = step.get("t_start"), step.get("t_end")
        if not _number(t0) or not _number(t1):
            _fail(replay, d, "format", "a format 2 step needs 't_start' and 't_end', finite numbers of seconds")
        t0, t1 = float(t0), float(t1)
        if t0 < 0:
            _fail(replay, d, "schedule", f"it starts at t={t0:.6f} s, before the plan's start (t=0)")
        if t1 < t0:
            _fail(replay, d, "schedule", f"it ends at t={t1:.6f} s, before it starts (t={t0:.6f} s)")
        if "robot" not in step or not (step["robot"] is None or isinstance(step["robot"], str)):
            _fail(replay, d, "format", "a format 2 step needs 'robot', a robot's name or null")
        allowed, words = _performers(replay, d)
        if step["robot"] not in allowed:
            _fail(replay, d, "schedule", f"the step says robot {step['robot']!r}, but it is performed by {words}")
        after = step.get("after")
        if not isinstance(after, list) or not all(isinstance(k, int) and not isinstance(k, bool) for k in after):
            _fail(replay, d, "format", "a format 2 step needs 'after', a list of action indices")
        for k in after:
            if not 0 <= k < d.i:
                _fail(replay, d, "schedule", f"it waits for action {k} ('after'), which is not an earlier action "
                                             "of the plan")
            if t0 < out[k].t1 - ORDER_TOL:
                _fail(replay, d, "schedule", f"it starts at t={t0:.6f} s, before action {k} {out[k].done.text}, "
                                             f"which it waits for ('after'), ends at t={out[k].t1:.6f} s")
        timed = _Timed(d, t0, t1, step["robot"])
        if d.kind == "motion":
            _read_times(replay, timed, step["motion"])
        out.append(timed)
    return out


def _read_times(replay, s: _Timed, motion: dict) -> None:
    d, path = s.done, s.done.path
    times = motion.get("times")
    if not isinstance(times, list) or not all(_number(t) for t in times):
        _fail(replay, d, "format", "a format 2 motion needs 'times', finite numbers of seconds")
    if len(times) != len(path):
        _fail(replay, d, "schedule", f"the motion has {len(times)} times for {len(path)} path states")
    t = np.array(times, dtype=float)
    n = max(len(t) - 1, 1)
    back = np.flatnonzero(np.diff(t) < 0)
    if len(back):
        k = int(back[0])
        _fail(replay, d, "schedule", f"the motion's times decrease from {t[k]:.6f} s to {t[k + 1]:.6f} s between "
                                     f"states {k} and {k + 1}", k / n, state=k)
    if abs(t[0] - s.t0) > TIME_TOL:
        _fail(replay, d, "schedule", f"the motion's first time is {t[0]:.6f} s, its t_start {s.t0:.6f} s", 0.0)
    if abs(t[-1] - s.t1) > TIME_TOL:
        _fail(replay, d, "schedule", f"the motion's last time is {t[-1]:.6f} s, its t_end {s.t1:.6f} s", 1.0)
    robot = replay.robot_of(d.entity)[0]
    clock = robot.timing
    if robot.arm is not None:
        _read_arm_times(replay, s, t, robot)
        return
    step = np.diff(path, axis=0)
    dist, turn = np.hypot(step[:, 0], step[:, 1]), np.abs(wrap(step[:, 2]))
    need = np.maximum(dist / clock.speed, turn / clock.turn_rate)
    fast = np.flatnonzero(np.diff(t) < need * (1 - CLOCK_SLACK) - CLOCK_SLACK)
    if len(fast):
        k = int(fast[0])
        _fail(replay, d, "schedule", f"robot {robot.name} moves {dist[k]:.4f} m and turns {turn[k]:.4f} rad in "
                                     f"{t[k + 1] - t[k]:.6f} s between states {k} and {k + 1} (t={t[k]:.3f} s): its "
                                     f"speed {clock.speed} m/s and turn rate {clock.turn_rate} rad/s need "
                                     f"{need[k]:.6f} s", k / n, state=k, needed=float(need[k]))
    s.times = t
    s.yaw = path[0, 2] + np.concatenate([[0.0], np.cumsum(wrap(step[:, 2]))])
    # own instants: each path step cut so that no point of the body and load moves more than the
    # resolution between two of them (a point r from the reference point moves at most d + r |turn|)
    sweep = max(p.reach() for _, p in replay.parts(d.entity))
    m = np.maximum(1, np.ceil((dist + sweep * turn) / replay.resolution)).astype(int)
    seg = np.repeat(np.arange(len(m)), m)
    frac = (np.arange(int(m.sum())) - np.repeat(np.cumsum(m) - m, m)) / m[seg]
    s.instants = np.concatenate([t[seg] + frac * (t[seg + 1] - t[seg]), t[-1:]])


def _read_arm_times(replay, s: _Timed, t: np.ndarray, robot) -> None:
    """An arm's path steps against its clock: `speed` is rad/s of the joint-space path (the
    Euclidean length of a step's change of q)."""
    d, path, n = s.done, s.done.path, max(len(s.done.path) - 1, 1)
    dq = np.linalg.norm(np.diff(path, axis=0), axis=1)
    need = dq / robot.timing.speed
    fast = np.flatnonzero(np.diff(t) < need * (1 - CLOCK_SLACK) - CLOCK_SLACK)
    if len(fast):
        k = int(fast[0])
        _fail(replay, d, "schedule", f"robot {robot.name} moves {dq[k]:.4f} rad in joint space in "
                                     f"{t[k + 1] - t[k]:.6f} s between states {k} and {k + 1} (t={t[k]:.3f} s): its speed "
                                     f"{robot.timing.speed} rad/s needs {need[k]:.6f} s", k / n, state=k,
              needed=float(need[k]))
    # own instants: each path step cut so that no point of the arm and its load moves more than the
    # resolution between two of them (checker/arm.py, the sampling bound)
    model = replay.arm_model(robot)
    radii = np.maximum(model.radius, model.held_radii(d.load3)) if d.load3 else model.radius
    m = np.maximum(1, np.ceil(np.abs(np.diff(path, axis=0)) @ radii / replay.resolution)).astype(int)
    seg = np.repeat(np.arange(len(m)), m)
    frac = (np.arange(int(m.sum())) - np.repeat(np.cumsum(m) - m, m)) / m[seg]
    s.times, s.instants = t, np.concatenate([t[seg] + frac * (t[seg + 1] - t[seg]), t[-1:]])


def _check_summary(replay, schedule: dict, timed: list[_Timed]) -> None:
    """`makespan` is when the last action ends; `timing` is each robot's clock in the scene."""
    end = max((s.t1 for s in timed), default=0.0)
    if "makespan" in schedule and (not _number(schedule["makespan"]) or abs(schedule["makespan"] - end) > TIME_TOL):
        replay.fail_at(-1, "", "schedule", f"schedule.makespan is {schedule['makespan']!r}, but the last action ends "
                                           f"at t={end:.6f} s")
    timing = schedule.get("timing")
    if isinstance(timing, dict):
        for name, clock in sorted(timing.items()):
            robot = next((r for r in replay.scene.robots if r.name == name), None)
            if robot is None:
                replay.fail_at(-1, "", "schedule", f"schedule.timing names {name!r}, which is not a robot of the scene")
            mine = {"speed": robot.timing.speed, "turn_rate": robot.timing.turn_rate, "action": robot.timing.action}
            if not isinstance(clock, dict) or any(not _number(clock.get(k)) or abs(clock[k] - v) > 1e-9 * max(1.0, v)
                                                  for k, v in mine.items()):
                replay.fail_at(-1, "", "schedule", f"schedule.timing gives robot {name} the clock {clock!r}, the scene "
                                                   f"{mine}")


# --- 2. one action at a time -------------------------------------------------------------------

def _check_robots(replay, timed: list[_Timed]) -> None:
    last: dict[str, _Timed] = {}
    for s in timed:
        if s.robot is None:
            continue
        p = last.get(s.robot)
        if p is not None and s.t0 < p.t1 - ORDER_TOL:
            a, b = p.done, s.done
            if s.t1 <= p.t0 + ORDER_TOL and s.t1 < p.t1:
                why = (f"robot {s.robot} performs it (t={s.t0:.3f}-{s.t1:.3f} s) before action {a.i} {a.text} "
                       f"(t={p.t0:.3f}-{p.t1:.3f} s), which comes first in the plan: a robot performs its actions "
                       "in the plan's order")
            else:
                why = (f"robot {s.robot} performs it (t={s.t0:.3f}-{s.t1:.3f} s) and action {a.i} {a.text} "
                       f"(t={p.t0:.3f}-{p.t1:.3f} s) at once: a robot does one action at a time")
            _fail(replay, b, "schedule", why, other=a.i)
        last[s.robot] = s


# --- 3. independence of the actions that overlap ---------------------------------------------

def _fluents(expr, binding: dict, out: set) -> None:
    if isinstance(expr, Fraction) or not isinstance(expr, tuple):
        return
    if expr[0] == "f":
        out.add((expr[1],) + tuple(binding.get(a, a) for a in expr[2]))
        return
    for e in expr[1:]:
        _fluents(e, binding, out)


def _numeric(d: Done) -> tuple[set, set]:
    """The numeric fluents a step reads and those it changes (ground)."""
    reads, writes = set(), set()
    for c in d.schema.num_pre:
        _fluents(c.left, d.binding, reads)
        _fluents(c.right, d.binding, reads)
    for e in d.schema.num_eff:
        _fluents(e.fluent, d.binding, writes)
        _fluents(e.value, d.binding, reads)
    return reads, writes


def _interference(replay, a: Done, b: Done, na, nb) -> str | None:
    """Why two steps are not independent (the first reason, in words), or None."""
    show = replay.numeric.show
    changes = lambda d, atom: "adds" if atom in d.add else "deletes"
    for x, y in ((a, b), (b, a)):
        hit = sorted((x.add | x.delete) & y.pre)
        if hit:
            return f"action {x.i} {changes(x, hit[0])} {show(hit[0])}, a precondition of action {y.i}"
    hit = sorted((a.add | a.delete) & (b.add | b.delete))
    if hit:
        return f"both change {show(hit[0])} (action {a.i} {changes(a, hit[0])} it, action {b.i} {changes(b, hit[0])} it)"
    for (x, nx), (y, ny) in (((a, na), (b, nb)), ((b, nb), (a, na))):
        hit = sorted(nx[1] & ny[0])
        if hit:
            return f"action {x.i} changes {show(hit[0])}, which action {y.i} reads"
    hit = sorted(na[1] & nb[1])
    if hit:
        return f"both change {show(hit[0])}"
    return None


def _check_independence(replay, timed: list[_Timed]) -> None:
    numeric = [_numeric(s.done) for s in timed]
    for j, b in enumerate(timed):
        for i in range(j):
            a = timed[i]
            if b.t0 < a.t1 - ORDER_TOL:
                why = _interference(replay, a.done, b.done, numeric[i], numeric[j])
                if why:
                    _fail(replay, b.done, "schedule",
                          f"it starts at t={b.t0:.3f} s, before action {i} {a.done.text} ends at t={a.t1:.3f} s, but "
                          f"they are not independent: {why}", other=i)


# --- 4. the replay in time ---------------------------------------------------------------------

def _at(s: _Timed, ts: np.ndarray) -> np.ndarray:
    """A motion's configurations at instants ts (linear in x, y and yaw between its states)."""
    path = s.done.path
    if len(path) == 1:
        return np.repeat(path, len(ts), axis=0)
    return np.stack([np.interp(ts, s.times, path[:, 0]), np.interp(ts, s.times, path[:, 1]),
                     np.interp(ts, s.times, s.yaw)], axis=1)


def _at_q(s: _Timed, ts: np.ndarray) -> np.ndarray:
    """An arm's motion's configurations at instants ts (linear in each joint between its states)."""
    path = s.done.path
    if len(path) == 1:
        return np.repeat(path, len(ts), axis=0)
    return np.stack([np.interp(ts, s.times, path[:, j]) for j in range(path.shape[1])], axis=1)


def _timelines(replay, timed: list[_Timed]):
    """Each robot's states ({scene name: [_State]}), each object's ({PDDL name: [(t, placement or
    None when carried, action)]}), in time order (the per-robot check made it the plan's order)."""
    robots = {r.name: [_State(-math.inf, r.pddl_name.lower(),
                              (xyyaw(r.start) if r.arm is None else np.array(r.start_q, dtype=float))[None],
                              None, None, None)]
              for r in replay.scene.robots}
    objects = {o.pddl_name.lower(): [(-math.inf, replay.scene.placement(o.initial), None)]
               for o in replay.scene.objects}
    for s in timed:
        d = s.done
        if d.kind == "motion":
            states = robots[s.robot]
            states.append(_State(s.t0, d.entity, None, s, d.held, d.i, d.load3))
            states.append(_State(s.t1, d.entity, d.path[-1:], None, None, d.i, d.load3))
        elif d.kind in ("take", "put"):
            r = replay.vocab.composed[d.entity][0]
            robots[s.robot].append(_State(s.t0, r, d.config[None], None, None, d.i))
            if d.kind == "take":
                robots[s.robot].append(_State(s.t1, d.entity, d.config[None], None, d.site.name, d.i, d.load3))
                objects[d.obj].append((s.t1, None, d.i))
            else:
                objects[d.obj].append((s.t0, d.site, d.i))
    return robots, objects


def _replay_in_time(replay, timed: list[_Timed]) -> None:
    robots, objects = _timelines(replay, timed)
    nexts = {}  # robot or object -> for each of its states, the action that ends it (None: none)
    for key, acts in [(name, [st.act for st in states]) for name, states in robots.items()] + \
                     [(o, [st[2] for st in states]) for o, states in objects.items()]:
        nexts[key] = [next((b for b in acts[k + 1:] if b != a), None) for k, a in enumerate(acts)]
    starts = {name: np.array([st.t for st in states]) for name, states in robots.items()}
    object_starts = {o: np.array([st[0] for st in states]) for o, states in objects.items()}
    events = np.array(sorted({s.t0 for s in timed} | {s.t1 for s in timed}))
    motions = [s for s in timed if s.done.kind == "motion"]
    arms = {r.name for r in replay.scene.robots if r.arm is not None}
    best = None  # (t, -index, violation arguments)
    for a in motions:
        if a.robot in arms:
            if not _out_of_order(a, timed):
                continue  # the world of the sequential replay all along: checked there
            lo, hi = a.times[0], a.times[-1]
            ts = [a.instants, events[(events >= lo) & (events <= hi)]]
            for b in motions:
                if b.robot != a.robot and b.robot in arms and b.times[0] <= hi and b.times[-1] >= lo:
                    ts.append(b.instants[(b.instants >= lo) & (b.instants <= hi)])
            ts = np.unique(np.concatenate(ts))
            replay.checked += len(ts)
            found = _first_arm_collision(replay, a, ts, robots, starts, objects, object_starts, nexts)
            if found is not None and (best is None or (found[0], -a.done.i) < best[:2]):
                best = (found[0], -a.done.i, found[1], found[2])
            continue
        lo, hi = a.times[0], a.times[-1]
        ts = [a.instants, events[(events >= lo) & (events <= hi)]]
        for b in motions:  # every other robot's: the other bases' and the arms' (checked against it in 3D)
            if b.robot != a.robot and b.times[0] <= hi and b.times[-1] >= lo:
                ts.append(b.instants[(b.instants >= lo) & (b.instants <= hi)])
        ts = np.unique(np.concatenate(ts))
        replay.checked += len(ts)
        found = _first_collision(replay, a, ts, robots, starts, objects, object_starts, nexts)
        if found is not None and (best is None or (found[0], -a.done.i) < best[:2]):
            best = (found[0], -a.done.i, found[1], found[2])
    if best is not None:
        replay.fail_at(*best[2], **best[3])


def _out_of_order(a: _Timed, timed: list[_Timed]) -> bool:
    """Whether another robot's motion, take or put runs out of the plan's order with motion `a`:
    overlaps it in time, or comes before it in the plan and ends after it starts, or after it and
    starts before it ends. If none does, the world `a` meets in time is the sequential replay's."""
    return any(s.robot is not None and s.robot != a.robot and s.done.kind in ("motion", "take", "put")
               and (s.t1 > a.t0 + ORDER_TOL if s.done.i < a.done.i else s.t0 < a.t1 - ORDER_TOL)
               for s in timed)


def _culprit(d: Done, act, late):
    """The action a collision message names beside `d`'s: the next action of the body hit when
    the plan has it before d (it is late), else the one that brought the body where it is."""
    return late if late is not None and (late < d.i or act is None) else act


def _arms_at(replay, d: Done, ts: np.ndarray, robots, starts, nexts, skip: str | None = None) -> list:
    """(arm3d.Placed, action to name) of every arm but `skip` at instants ts, each at its
    configuration then (on its clock while it moves, where it rests otherwise), with its load."""
    out = []
    for name, states in robots.items():
        other = replay.scene.robot(name)
        if name == skip or other.arm is None:
            continue
        body = replay.arm_model(other)
        idx = np.searchsorted(starts[name], ts, side="right") - 1
        qb = np.empty((len(ts), len(other.arm.joints)))
        for e in np.unique(idx):
            st, rows = states[e], idx == e
            qb[rows] = _at_q(st.move, ts[rows]) if st.move is not None else st.q
        poses = body.link_poses(qb)
        for e in np.unique(idx):
            st = states[e]
            act = st.act if st.move is not None else _culprit(d, st.act, nexts[name][e])
            for item in body.placed(qb, st.load3, replay.held_apart(d.taken, st.held), idx == e, poses):
                out.append((item, act))
    return out


def _first_arm_collision(replay, a: _Timed, ts: np.ndarray, robots, starts, objects, object_starts, nexts):
    """The earliest collision of arm motion `a` at instants ts, in time (the module docstring):
    (t, fail_at arguments, details) or None. The other action a message names: the other arm's
    motion when it is moving, else as in _first_collision."""
    d = a.done
    robot = replay.robot_of(d.entity)[0]
    model = replay.arm_model(robot)
    qs = _at_q(a, ts)
    load = replay.vocab.composed.get(d.entity, (None, None))[1]

    def culprit(act, late):
        return _culprit(d, act, late)

    others, tags = [], []  # arm3d.Placed; (action or None, where)
    for o, states in objects.items():
        if o == load:
            continue
        idx = np.searchsorted(object_starts[o], ts, side="right") - 1
        for e in np.unique(idx):
            _, at, act = states[e]
            if at is None:
                continue  # carried: part of its holder's load
            put = replay.done[act] if act is not None else None
            pose = put.pose3 if put is not None and put.pose3 is not None else arm3d.pose_matrix(at.pose)
            obj = replay.scene.object(replay.name(o))
            exempt = o in replay.below(d.sites, {o: at})
            for item in arm3d.placed_shapes(obj.shapes, pose, f"object {obj.name}", exempt, idx == e):
                others.append(item)
                tags.append((culprit(act, nexts[o][e]), f" on site {at.name}"))
    for item, act in _arms_at(replay, d, ts, robots, starts, nexts, skip=a.robot):
        others.append(item)
        tags.append((act, ""))
    bases, base_tags = [], []  # the mobile bases' prisms (checker/arm.py rule 7), where they stand
    for name, states in robots.items():
        if replay.scene.robot(name).arm is not None:
            continue
        idx = np.searchsorted(starts[name], ts, side="right") - 1
        for e in np.unique(idx):
            st, rows = states[e], idx == e
            q = np.zeros((len(ts), 3))
            q[rows] = _at(st.move, ts[rows]) if st.move is not None else st.q
            act = st.act if st.move is not None else culprit(st.act, nexts[name][e])
            for item, _ in replay.prism_parts(st.entity, q, replay.held_apart(d.taken, st.held), rows):
                bases.append(item)
                base_tags.append((act, ""))
    first = model.first_hit(qs, [], d.load3, others, own=False, bases=bases)
    if first is None:
        return None
    k, label, name, hit = first
    act, where = (tags + base_tags)[next(n for n, o in enumerate(others + bases) if o is hit)]
    t = float(ts[k])
    n_states = max(len(d.path) - 1, 1)
    frac = float(np.interp(t, a.times, np.arange(len(d.path)))) / n_states if len(d.path) > 1 else 0.0
    head = f"action {d.i} {d.text}"
    if act is not None and act != d.i:
        head += f" and action {act} {replay.done[act].text}"
    message = f"{head}: {label} hits {name}{where} at t={t:.3f} s, {d.entity.upper()} at {arm3d.fmt_q(qs[k])}"
    details = dict(part=label, other=name + where, t=t, config=qs[k].tolist(), other_action=act)
    return t, (d.i, d.text, "collision", message, frac), details


def _first_collision(replay, a: _Timed, ts: np.ndarray, robots, starts, objects, object_starts, nexts):
    """The earliest collision of motion `a` at instants ts: (t, fail_at arguments, details) or None.
    The other action a message names is the one whose order with `a` the schedule changed: the
    next action of the robot (or object) hit if the plan has it before `a` (it is late), else the
    one that brought it where it is."""
    d = a.done

    def culprit(act, late):
        return _culprit(d, act, late)

    qs = _at(a, ts)
    parts = replay.parts(d.entity)
    load = replay.vocab.composed.get(d.entity, (None, None))[1]
    others, tags = [], []  # (label, exempt, part, pose, rows); (action or None, where)
    for o in replay.obstacle_parts():
        others.append(o + (None,))
        tags.append((None, ""))
    for o, states in objects.items():
        if o == load:
            continue
        idx = np.searchsorted(object_starts[o], ts, side="right") - 1
        for e in np.unique(idx):
            t, at, act = states[e]
            if at is None:
                continue  # carried: part of its holder's load
            rows = np.flatnonzero(idx == e)
            exempt = o in replay.below(d.sites, {o: at})
            for item in replay.object_parts(o, at, exempt):
                others.append(item + (rows,))
                tags.append((culprit(act, nexts[o][e]), f" on site {at.name}"))
    for name, states in robots.items():
        if name == a.robot or replay.scene.robot(name).arm is not None:
            continue
        idx = np.searchsorted(starts[name], ts, side="right") - 1
        for e in np.unique(idx):
            st = states[e]
            rows = np.flatnonzero(idx == e)
            q = _at(st.move, ts[rows]) if st.move is not None else st.q
            for item in replay.entity_parts(st.entity, q, replay.held_apart(d.taken, st.held)):
                others.append(item + (rows,))
                tags.append((culprit(st.act, nexts[name][e]), ""))
    arms = _arms_at(replay, d, ts, robots, starts, nexts)  # in 3D (checker/arm.py rule 7), where they are
    solids, solid_tags = [item for item, _ in arms], [act for _, act in arms]
    first = replay.first_hit(parts, qs, others)
    hit3 = arm3d.prism_first_hit(replay.prism_parts(d.entity, qs), solids)
    if hit3 is not None and (first is None or hit3[0] < first[0]):
        k, label, other, hit = hit3
        act, what = solid_tags[next(n for n, o in enumerate(solids) if o is hit)], f"hits {other}"
    elif first is None:
        return None
    else:
        k, label, n = first
        if n < 0:
            what, act, other = "leaves the workspace", None, "the workspace border"
        else:
            act, where = tags[n]
            other = others[n][0] + where
            what = f"hits {other}"
    t = float(ts[k])
    n_states = max(len(d.path) - 1, 1)
    frac = float(np.interp(t, a.times, np.arange(len(d.path)))) / n_states if len(d.path) > 1 else 0.0
    q = qs[k].copy()
    q[2] = float(wrap(q[2]))
    head = f"action {d.i} {d.text}"
    if act is not None and act != d.i:
        head += f" and action {act} {replay.done[act].text}"
    message = f"{head}: {label} {what} at t={t:.3f} s, {d.entity.upper()} at {fmt(q)}"
    details = dict(part=label, other=other, t=t, config=q.tolist(), other_action=act)
    return t, (d.i, d.text, "collision", message, frac), details
