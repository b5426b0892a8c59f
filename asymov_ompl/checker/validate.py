"""Independent plan validator: replays a plan JSON symbolically and geometrically.

It shares nothing with the planner's checking path on purpose (no grounder, pinocchio, OMPL,
geometry, roadmaps or search package: tests/test_validate.py inspects its imports), so that a bug
there shows up here: the symbolic replay uses the lifted schemas, the geometric replay its own exact
planar tests in numpy (checker/planar.py), at a finer resolution than the planner's. An arm
(`robot.arm`) is replayed in 3D by checker/arm.py: its own URDF kinematics and collision rule, with
coal only as the narrow-phase test of two placed geometries (that module's docstring says why); with
several arms, each motion, take and put of one is checked against the others where they stand. With
arms and mobile bases in one scene, a base and its load are vertical prisms to an arm (checker/arm.py,
rule 7): each motion, take and put of a base is checked against every arm where it stands, and each
of an arm against every base where it stands.
What it shares are the file readers (scene, URDF/SRDF, PDDL and its lifting); the basic vocabulary
derived from the scene is its own (checker/vocabulary.py, written from docs/pddl-vocabulary.md).

A format 2 document (`asymov-plan/2`, docs/plan-format.md "The schedule") is replayed as a
sequential plan first, then its schedule is checked in time (checker/schedule.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import arm as arm3d
from .numeric import NumericState
from .planar import Part, compose, fmt, outside, overlap, shape_parts, wrap, xyyaw
from .schedule import SCHEDULE_FORMAT, Done, check_schedule
from .vocabulary import Position, Vocabulary, derive
from ..errors import InputError
from ..input_files import read_json
from ..scene.loader import load_scene
from ..scene.model import Placement, Scene
from ..symbolic.pddl_io import parse_domain, parse_problem
from ..symbolic.schema import ActionSchema, Atom, LiftedTask, Literal, lift

POS_TOL = 1e-6  # m: continuity and endpoint tolerance
YAW_TOL = 1e-6  # rad
# kinematics: slack on each step for the paths' 9-decimal rounding, and per metre travelled (a
# car may deviate this much from an exact arc between two recorded states); no slack that lets
# many small steps add up to a slide or a turn on the spot
STEP_SLACK = 1e-6  # m or rad per step
LATERAL_PER_METRE = 0.03  # m sideways per m travelled (the planner's smoothed paths: up to 1.3 % where arcs join)
MAX_STEP = 0.25  # m between consecutive path states
MAX_TURN = 0.5  # rad between consecutive path states


@dataclass
class Violation:
    index: int  # action index (0-based); -1 for the document, len(plan) for the goal
    action: str
    kind: str  # 'symbolic' | 'numeric' | 'goal' | 'continuity' | 'endpoint' | 'collision' | 'kinematics' | 'format' | 'schedule'
    message: str
    time: float | None = None  # fraction of the path's states (state i of n at i / (n - 1)); a
    # collision in the schedule's replay also has its time in seconds in details['t']
    details: dict = field(default_factory=dict)


@dataclass
class ValidationReport:
    valid: bool
    violations: list[Violation]
    checked_states: int  # configurations checked for collision


class _Fail(Exception):
    """Carries the first violation out of the replay."""

    def __init__(self, violation: Violation):
        self.violation = violation


@dataclass(frozen=True)
class CheckInputs:
    """What a plan is checked against: the scene, the lifted task and every true atom of the
    initial state (the user's and the basic vocabulary's)."""

    scene: Scene
    lifted: LiftedTask
    vocabulary: Vocabulary
    init: frozenset[Atom]


def load_inputs(domain: str | Path, problem: str | Path, scene: str | Path | Scene) -> CheckInputs:
    """Read the inputs as the validator needs them: parsed and lifted, never grounded."""
    scene = scene if isinstance(scene, Scene) else load_scene(scene)
    domain, problem = Path(domain), Path(problem)
    d, dtext = parse_domain(domain)
    p, ptext = parse_problem(problem)
    lifted = lift(d, dtext, domain, p, ptext, problem)
    vocab = derive(scene, lifted)
    lifted.objects.update(vocab.new_objects)
    return CheckInputs(scene, lifted, vocab, frozenset(set(lifted.init) | vocab.facts | vocab.initial_on))


def validate_plan(plan: dict, inputs: CheckInputs, resolution: float = 0.01,
                  turning_tolerance: float = 0.05, max_step: float = MAX_STEP,
                  max_turn: float = MAX_TURN, schedule: bool = True,
                  max_joint_step: float = arm3d.MAX_JOINT_STEP) -> ValidationReport:
    """Replay `plan` (the `asymov plan --json` document) from the initial state; stop at the first
    violation. A format 2 document's schedule is checked after its sequential replay, unless
    `schedule` is False (the plan list only, as a sequential plan: for a document whose schedule
    is not made yet, or no longer matches its paths). An arm's motions (robots with `arm`) are
    checked in 3D (checker/arm.py), `max_joint_step` (rad) being their largest joint change
    between two path states."""
    replay = _Replay(inputs, resolution, turning_tolerance, max_step, max_turn, max_joint_step)
    try:
        replay.run(plan)
        if schedule and plan.get("format") == SCHEDULE_FORMAT:
            check_schedule(replay, plan)
    except _Fail as f:
        return ValidationReport(False, [f.violation], replay.checked)
    return ValidationReport(True, [], replay.checked)


def validate_files(domain: str | Path, problem: str | Path, scene_path: str | Path,
                   plan_json_path: str | Path, **options) -> ValidationReport:
    """Load the inputs and the plan JSON (unreadable JSON is an InputError naming the file)."""
    inputs = load_inputs(domain, problem, scene_path)
    plan = read_json(plan_json_path, "plan file")
    known = ("asymov-plan/1", SCHEDULE_FORMAT)
    if isinstance(plan, dict) and "format" in plan and plan["format"] not in known:
        raise InputError(f"{plan['format']!r} is not a plan format this validator reads ({', '.join(known)})",
                         file=plan_json_path, key="format")
    return validate_plan(plan, inputs, **options)


class _Replay:
    """Symbolic state plus the geometric one: configurations of the active robots and
    compositions, poses (and sites) of the placed objects."""

    def __init__(self, inputs: CheckInputs, resolution: float, turning_tolerance: float,
                 max_step: float, max_turn: float, max_joint_step: float = arm3d.MAX_JOINT_STEP):
        self.scene, self.lifted, self.vocab = inputs.scene, inputs.lifted, inputs.vocabulary
        scene = self.scene
        self.resolution, self.tolerance = resolution, turning_tolerance
        self.max_step, self.max_turn = max_step, max_turn
        self.schemas: dict[str, ActionSchema] = {a.name: a for a in self.lifted.actions}
        self.state: set[Atom] = set(inputs.init)
        self.numeric = NumericState(self.lifted, lambda n: n.upper() if n in self.vocab.new_objects
                                    else self.lifted.names.show(n))
        self.config: dict[str, np.ndarray] = {}  # PDDL robot or composition -> (x, y, yaw), an arm's q
        self.site: dict[str, Placement] = {}  # PDDL object -> placement it stands on
        for r in scene.robots:
            self.config[r.pddl_name.lower()] = xyyaw(r.start) if r.arm is None else np.array(r.start_q, dtype=float)
        # arms (checker/arm.py): where an object an arm put down stands (4x4; else its placement's
        # pose), and how an arm's composition holds its object (object frame in the EE frame)
        self.max_joint_step = max_joint_step
        self.pose3: dict[str, np.ndarray] = {}
        self.hold: dict[str, np.ndarray] = {}
        self._statics3: list | None = None
        for o in scene.objects:
            self.site[o.pddl_name.lower()] = scene.placement(o.initial)
        self.checked = 0
        self.i, self.action = -1, None  # where we are, for the messages
        # the collision rule's history, per holder (a composition), whatever the other robots do:
        # a carried object is held above the stack it was just taken from (until its holder's first
        # motion), and raised above a stack only when its holder's next action puts it there
        self.taken: dict[str, str] = {}  # composition -> site its object was taken from, before it moved
        self.steps: list = []
        self.done: list[Done] = []  # what each replayed step did (for the schedule's checks)
        self._obstacles: list | None = None

    # violations
    def fail(self, kind: str, message: str, time: float | None = None, **details):
        prefix = "" if self.action is None else f"action {self.i}{self.action}: "
        raise _Fail(Violation(self.i, (self.action or "").strip(), kind, prefix + message, time, details))

    def fail_at(self, index: int, action: str, kind: str, message: str, time: float | None = None, **details):
        """A violation of action `index` (its text `action`), the message written whole."""
        raise _Fail(Violation(index, action, kind, message, time, details))

    def run(self, plan) -> None:
        if not isinstance(plan, dict) or not isinstance(plan.get("plan"), list):
            self.fail("format", "the plan document must be a mapping with a 'plan' list")
        if "solved" in plan and not isinstance(plan["solved"], bool):
            self.fail("format", f"'solved' must be true or false, got {plan['solved']!r}")
        if plan.get("solved") is False:
            self.fail("format", "the plan document says solved: false; there is no plan to check")
        steps = self.steps = plan["plan"]
        for i, step in enumerate(steps):
            self.i, self.action = i, ""
            self.step(step)
        self.i, self.action = len(plan["plan"]), None
        for lit in self.lifted.goal:
            if not self.holds(lit, {}):
                self.fail("goal", f"after the last action, goal {_show(lit, {})} is false")
        why = self.numeric.failed_goal()
        if why:
            self.fail("goal", f"after the last action, {why}")
        metric = (plan.get("numeric") or {}).get("metric") if isinstance(plan.get("numeric"), dict) else None
        if isinstance(metric, dict) and self.lifted.metric is not None and metric.get("value") is not None:
            why = self.numeric.wrong_metric(metric["value"])
            if why:
                self.fail("numeric", why)

    # symbolic part
    def holds(self, lit: Literal, binding: dict[str, str]) -> bool:
        args = tuple(binding.get(a, a) for a in lit.args)
        true = args[0] == args[1] if lit.pred == "=" else (lit.pred,) + args in self.state
        return true == lit.positive

    def step(self, step) -> None:
        if not isinstance(step, dict) or not isinstance(step.get("action"), str) \
                or not isinstance(step.get("args"), list) \
                or not all(isinstance(a, str) for a in step["args"]):
            self.fail("format", "a step needs 'action' (a name) and 'args' (a list of names)")
        self.action = f" ({' '.join([step['action']] + step['args'])})"
        schema = self.schemas.get(step["action"].lower())
        if schema is None:
            self.fail("format", f"'{step['action']}' is not an action of the domain")
        args = [a.lower() for a in step["args"]]
        if len(args) != len(schema.params):
            self.fail("format", f"{schema.name} takes {len(schema.params)} arguments, got {len(args)}")
        binding = {}
        for (var, typ), arg in zip(schema.params, args):
            have = self.lifted.objects.get(arg)
            if have is None:
                self.fail("symbolic", f"'{arg}' is not an object of the task")
            if not self.lifted.is_subtype(have, typ):
                self.fail("symbolic", f"{var} = {arg} has type {have}, not {typ}")
            binding[var] = arg
        for lit in schema.pre:
            if not self.holds(lit, binding):
                self.fail("symbolic", f"precondition {_show(lit, binding)} is false")
        ground = lambda lits: {(l.pred,) + tuple(binding.get(a, a) for a in l.args) for l in lits}
        delete, add = ground(schema.delete), ground(schema.add)
        kind, *what = self.change(delete, add) or (None,)
        pre = frozenset((l.pred,) + tuple(binding.get(a, a) for a in l.args) for l in schema.pre if l.pred != "=")
        done = Done(self.i, self.action.strip(), schema, binding, pre, frozenset(add), frozenset(delete), kind)
        motion = step.get("motion")
        if kind == "motion":
            arm = self.scene.robot(what[1].robot).arm is not None if what[1].robot else False
            self.numeric.measure(what[1].name, what[2].name, motion, joints=arm)
        else:
            self.numeric.measure()
        why = self.numeric.failed_precondition(schema, binding)
        if why:
            self.fail("numeric", why)
        if kind == "motion" and motion is None:
            self.fail("format", f"the action moves {what[0].upper()}, but the step has no motion")
        if kind != "motion" and motion is not None:
            self.fail("format", "the action moves no robot along a roadmap, so it must have no motion")
        if kind == "motion":
            self.motion(*what, motion, done)
        elif kind == "take":
            self.take(*what, done)
        elif kind == "put":
            self.put(*what, done)
        self.state = (self.state - delete) | add
        why = self.numeric.apply(schema, binding)
        if why:
            self.fail("numeric", why)
        if "values" in step:
            why = self.numeric.wrong_report(step["values"])
            if why:
                self.fail("numeric", why)
        self.done.append(done)

    def change(self, delete: set[Atom], add: set[Atom]):
        """What an action does geometrically, read from its `on` effects."""
        old = {a[1]: a[2] for a in delete if a[0] == "on"}
        new = {a[1]: a[2] for a in add if a[0] == "on"}
        moved = [x for x in old if x in new and old[x] != new[x]]
        gone, came = set(old) - set(new), set(new) - set(old)
        pos = self.vocab.positions
        if not moved and not gone and not came:
            return None
        if len(moved) == 1 and not gone and not came:
            x = moved[0]
            p1, p2 = pos.get(old[x]), pos.get(new[x])
            if p1 and p2 and p1.roadmap == p2.roadmap and p1.roadmap in ("ti", "ta"):
                return ("motion", x, p1, p2)
        if not moved and len(came) == 1 and set(self.vocab.composed.get(next(iter(came)), ())) == gone:
            return ("take", next(iter(came)))
        if not moved and len(gone) == 1 and set(self.vocab.composed.get(next(iter(gone)), ())) == came:
            rc = next(iter(gone))
            return ("put", rc, pos.get(new[self.vocab.composed[rc][1]]))
        self.fail("symbolic", f"the action changes the positions of {', '.join(sorted(old | new))} "
                              "in a way that is neither a motion, a take nor a put")

    # geometric part
    def robot_of(self, entity: str):
        """(scene robot, PDDL object held or None) of a robot or a composition."""
        r, o = self.vocab.composed.get(entity, (entity, None))
        return self.scene.robot(self.vocab.entity_of[r]), o

    def reach(self, robot: str, obj: str) -> float:
        return self.scene.grasp(robot, self.vocab.entity_of[obj]).reach

    def name(self, entity: str) -> str:
        return self.vocab.entity_of[entity]

    def parts(self, entity: str) -> list[tuple[str, Part]]:
        """(label, part) of a robot's body and of the object it carries, in the robot frame."""
        robot, o = self.robot_of(entity)
        out = [(f"robot {robot.name} body", p) for p in shape_parts(robot.footprint)]
        if o is not None:
            obj = self.scene.object(self.name(o))
            held = shape_parts(obj.shapes, (self.reach(robot.name, o), 0.0, 0.0))
            out += [(f"object {obj.name} carried by robot {robot.name}", p) for p in held]
        return out

    def ahead(self, q: np.ndarray, robot: str, obj: str) -> np.ndarray:
        return q[:2] + self.reach(robot, obj) * np.array([math.cos(q[2]), math.sin(q[2])])

    def motion(self, x: str, p1: Position, p2: Position, motion, done: Done | None = None) -> None:
        if self.robot_of(x)[0].arm is not None:
            self.arm_motion(x, p1, p2, motion, done)
            return
        self.check_motion_format(x, p2, motion)
        path = np.array(motion["path"], dtype=float)
        if done is not None:
            done.entity, done.path = x, path
            done.taken, done.sites = self.exempt_sites(x, p1, p2)
            done.held = self.taken.get(x)
        q0 = self.config[x]
        if np.hypot(*(path[0, :2] - q0[:2])) > POS_TOL or abs(wrap(path[0, 2] - q0[2])) > YAW_TOL:
            self.fail("continuity", f"the path starts at {fmt(path[0])} but {x.upper()} is at "
                                    f"{fmt(q0)}", 0.0, state=0)
        n = len(path) - 1
        step = np.diff(path, axis=0)
        d, turn = np.hypot(step[:, 0], step[:, 1]), np.abs(wrap(step[:, 2]))
        jumps = np.flatnonzero((d > self.max_step) | (turn > self.max_turn))
        # collisions first (the gravest), but only up to a jump: its interpolation means nothing
        self.check_collisions(x, p1, p2, path, int(jumps[0]) if len(jumps) else n)
        if len(jumps):
            k = int(jumps[0])
            self.fail("continuity", f"path jumps {d[k]:.3f} m and {turn[k]:.3f} rad between states {k} "
                                    f"and {k + 1}", k / n, state=k, distance=float(d[k]), turn=float(turn[k]))
        self.check_kinematics(x, path)
        self.check_at(path[-1], p2)
        self.config[x] = path[-1]
        self.taken.pop(x, None)

    def check_motion_format(self, x: str, p2: Position, motion) -> None:
        if not isinstance(motion, dict) or not isinstance(motion.get("path"), list) or not motion["path"]:
            self.fail("format", "a motion needs 'robot', 'roadmap' and a non-empty 'path'")
        if str(motion.get("robot", "")).lower() != x:
            self.fail("format", f"the motion's robot is {motion.get('robot')!r}, but the action moves "
                                f"{x.upper()}")
        if str(motion.get("roadmap", "")).lower() != p2.roadmap:
            self.fail("format", f"the motion's roadmap is {motion.get('roadmap')!r}, but the action "
                                f"moves on {p2.roadmap.upper()}")
        arm = self.robot_of(x)[0].arm
        dim = 3 if arm is None else len(arm.joints)
        for k, q in enumerate(motion["path"]):
            if not (isinstance(q, list) and len(q) == dim
                    and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                            and math.isfinite(v) for v in q)):
                if arm is None:
                    self.fail("format", f"path state {k} is not 3 finite numbers: {q!r}")
                self.fail("format", f"path state {k} is not {dim} finite numbers (the joints "
                                    f"{', '.join(arm.joints)}): {q!r}")

    def check_kinematics(self, x: str, path: np.ndarray) -> None:
        """A car turns no tighter than its turning radius and moves along its heading; a Dubins
        car only forwards. The bounds use the chord between states, so a path must have a state
        at each cusp (a step across one is shorter than its arc): the planner's paths do."""
        robot, _ = self.robot_of(x)
        if robot.space not in ("reeds-shepp", "dubins") or robot.turning_radius <= 0:
            return
        n, step = len(path) - 1, np.diff(path, axis=0)
        d, dyaw = np.hypot(step[:, 0], step[:, 1]), wrap(step[:, 2])
        turn, mid = np.abs(dyaw), path[:-1, 2] + 0.5 * dyaw
        forward = step[:, 0] * np.cos(mid) + step[:, 1] * np.sin(mid)  # signed, along the heading
        # across the heading at either end: d sin(turn / 2) on an arc
        side = np.maximum(*(np.abs(step[:, 1] * np.cos(y) - step[:, 0] * np.sin(y))
                            for y in (path[:-1, 2], path[1:, 2])))
        limit = d / robot.turning_radius * (1 + self.tolerance)
        tight = turn > limit + STEP_SLACK
        # with a total turn t between two states (arcs and straight pieces, however arranged) the
        # chord leaves the heading at either end by at most t: across it, at most d sin t
        sideways = side > d * (np.sin(np.minimum(turn, np.pi / 2)) + LATERAL_PER_METRE) + STEP_SLACK
        backwards = forward < -POS_TOL if robot.space == "dubins" else np.zeros(n, dtype=bool)
        bad = np.flatnonzero(tight | sideways | backwards)
        if not len(bad):
            return
        k = int(bad[0])
        radius = float(d[k] / turn[k]) if turn[k] > 0 else math.inf
        where = f"between states {k} and {k + 1} at {fmt(path[k])}"
        if tight[k]:
            message = (f"turn of radius {radius:.3f} m {where} is tighter than robot {robot.name}'s "
                       f"turning radius {robot.turning_radius} m")
        elif sideways[k]:
            message = (f"robot {robot.name} moves {side[k]:.3f} m sideways {where}: a car moves "
                       f"along its heading")
        else:
            message = f"dubins robot {robot.name} reverses {where}"
        self.fail("kinematics", message, k / n, state=k, radius=radius, sideways=float(side[k]))

    def samples(self, path: np.ndarray, last: int, sweep: float) -> tuple[np.ndarray, np.ndarray]:
        """Configurations along states 0..last such that no point within `sweep` of the origin
        moves more than `resolution` between two (it moves at most the translation plus `sweep`
        times the turn), and their times."""
        n = max(len(path) - 1, 1)
        qs, ts = [], []
        for k in range(last):
            a, b = path[k], path[k + 1]
            dyaw = float(wrap(b[2] - a[2]))
            m = max(1, math.ceil((math.hypot(*(b[:2] - a[:2])) + abs(dyaw) * sweep) / self.resolution))
            s = np.arange(m) / m
            qs.append(np.stack([a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), a[2] + s * dyaw], 1))
            ts.append((k + s) / n)
        qs.append(path[last:last + 1])
        ts.append(np.array([last / n]))
        return np.concatenate(qs), np.concatenate(ts)

    def on_changes(self, step) -> tuple[dict[str, str], dict[str, str]] | None:
        """The `on` atoms a later step would delete and add ({entity: position} each), read from its
        schema as written (None when the step cannot be read: it is checked when its turn comes)."""
        try:
            schema = self.schemas[step["action"].lower()]
            binding = {v: a.lower() for (v, _), a in zip(schema.params, step["args"])}
            on = lambda lits: {binding.get(l.args[0], l.args[0]): binding.get(l.args[1], l.args[1])
                               for l in lits if l.pred == "on"}
            return on(schema.delete), on(schema.add)
        except (KeyError, TypeError, AttributeError, IndexError):
            return None

    def next_of(self, entity: str):
        """The next step after this one that moves `entity` or puts down what it carries (one
        whose `on` effects change where it is); the other robots' steps and symbolic ones are
        not its. A step that cannot be read stops the look-ahead (it is nobody's put)."""
        for step in self.steps[self.i + 1:]:
            change = self.on_changes(step)
            if change is None or (entity in change[0] and change[1].get(entity) != change[0][entity]):
                return step
        return None

    def put_site(self, step, entity: str) -> str | None:
        """The site where `step` puts down what `entity` carries, if it is that put."""
        change = self.on_changes(step)
        if change is None:
            return None
        gone, came = {e for e, p in change[0].items() if change[1].get(e) != p}, change[1]
        if gone != {entity} or entity not in self.vocab.composed:
            return None
        o = self.vocab.composed[entity][1]
        p = self.vocab.positions.get(came.get(o, ""))
        return p.site if p is not None and p.kind == "placement" else None

    def exempt_sites(self, x: str, p1: Position, p2: Position) -> tuple[str | None, list[str]]:
        """The mover's own history under the collision rule: the site its object was just taken
        from (None unless this is its holder's first motion since, from there), and the sites whose
        lower objects its carried object passes above (that one, and the site its holder's next
        action puts it on, when the motion goes there)."""
        sites = []
        taken = self.taken.get(x) if p1.site and self.taken.get(x) == p1.site else None
        if taken is not None:
            sites.append(p1.site)  # just taken from there (its holder has not moved since)
        then = self.next_of(x) if p2.site else None
        if then is not None and self.put_site(then, x) == p2.site:
            sites.append(p2.site)  # put there by its holder's next action
        return taken, sites

    def below(self, sites: list[str], placed) -> set[str]:
        """The objects of `placed` ({object: placement}) below any of `sites` in its column."""
        out = set()
        for site in sites:
            s = self.scene.placement(site)
            out |= {o for o, at in placed.items() if at.column == s.column and at.level < s.level}
        return out

    def obstacle_parts(self) -> list[tuple[str, None, Part, np.ndarray]]:
        if self._obstacles is None:
            self._obstacles = []
            for ob in self.scene.obstacles:
                self._obstacles += [(f"obstacle {ob.name}", None, p, compose(xyyaw(ob.pose)[None], p.at))
                                    for p in shape_parts(ob.shapes)]
        return self._obstacles

    def object_parts(self, o: str, at: Placement, exempt: bool) -> list[tuple[str, str | None, Part, np.ndarray]]:
        """An object standing on placement `at`: (label, exempt object or None, part, world pose)."""
        obj = self.scene.object(self.name(o))
        return [(f"object {obj.name}", o if exempt else None, p, compose(xyyaw(at.pose)[None], p.at))
                for p in shape_parts(obj.shapes)]

    def entity_parts(self, e: str, q: np.ndarray, load_exempt: bool) -> list[tuple[str, str | None, Part, np.ndarray]]:
        """A robot or composition at configurations q ((1, 3) or (N, 3)); its load exempt or not."""
        load = self.vocab.composed.get(e, (None, None))[1] if load_exempt else None
        return [(label, None if label.endswith(" body") else load, p, compose(q, p.at))
                for label, p in self.parts(e)]

    def others(self, x: str, p1: Position, p2: Position) -> list[tuple[str, str | None, Part, np.ndarray]]:
        """What the mover can hit: (label, exempt object or None, part, world pose (1, 3))."""
        taken, sites = self.exempt_sites(x, p1, p2)
        below = self.below(sites, self.site)
        out = list(self.obstacle_parts())
        for o, at in self.site.items():
            out += self.object_parts(o, at, o in below)
        for e, q in self.config.items():
            if e != x and self.robot_of(e)[0].arm is None:  # an arm: in 3D (check_collisions)
                out += self.entity_parts(e, q[None], self.apart(taken, e))
        return out

    def apart(self, taken: str | None, e: str) -> bool:
        """Whether the mover's object, just taken from site `taken`, and the one `e` carries pass one
        above the other: `e` took it from another level of that column and has not moved since."""
        return self.held_apart(taken, self.taken.get(e))

    def held_apart(self, a: str | None, b: str | None) -> bool:
        """Two objects just taken from sites a and b are held one above the other: one column, two
        levels."""
        if a is None or b is None:
            return False
        a, b = self.scene.placement(a), self.scene.placement(b)
        return a.column == b.column and a.level != b.level

    def first_hit(self, parts, qs: np.ndarray, others, border: bool = True):
        """The earliest sample at which a part of the mover (label, part) at configurations qs
        (N, 3) leaves the workspace or overlaps one of `others`: (label, exempt, part, world pose,
        rows), the pose (1, 3), or one per row of `rows` (sample indices, None for all). Returns
        (sample, mover label, index in others or -1 for the border) or None. The mover's carried
        object is not checked against an exempt other."""
        first = None
        for label, part in parts:
            carried = not label.endswith(" body")
            w = compose(qs, part.at)
            if border:
                mask = outside(part, w, self.scene.workspace)
                if mask.any():
                    k = int(np.argmax(mask))
                    if first is None or k < first[0]:
                        first = (k, label, -1)
            for n, (_, exempt, op, oq, rows) in enumerate(others):
                if carried and exempt:
                    continue
                mask = overlap(part, w if rows is None else w[rows], op, oq)
                if mask.any():
                    k = int(np.argmax(mask))
                    k = k if rows is None else int(rows[k])
                    if first is None or k < first[0]:
                        first = (k, label, n)
        return first

    def check_collisions(self, x: str, p1: Position, p2: Position, path: np.ndarray, last: int) -> None:
        parts = self.parts(x)
        qs, ts = self.samples(path, last, max(p.reach() for _, p in parts))
        self.checked += len(qs)
        others = [o + (None,) for o in self.others(x, p1, p2)]
        first = self.first_hit(parts, qs, others)
        hit3 = arm3d.prism_first_hit(self.prism_parts(x, qs), self.arm_others(x, self.exempt_sites(x, p1, p2)[0]))
        if hit3 is not None and (first is None or hit3[0] < first[0]):
            k, label, other, _ = hit3
            self.fail("collision", f"{label} hits {other} at {ts[k]:.3f} of its path {fmt(qs[k])}", float(ts[k]),
                      part=label, other=other, config=qs[k].tolist())
        if first is not None:
            k, label, n = first
            other = "the workspace border" if n < 0 else others[n][0]
            what = "leaves the workspace" if other == "the workspace border" else f"hits {other}"
            self.fail("collision", f"{label} {what} at {ts[k]:.3f} of its path {fmt(qs[k])}", float(ts[k]),
                      part=label, other=other, config=qs[k].tolist())

    # mobile bases and arms (checker/arm.py, rule 7)
    def prism_parts(self, e: str, qs: np.ndarray, exempt_load: bool = False,
                    present: np.ndarray | None = None) -> list[tuple[arm3d.Placed, bool]]:
        """Mobile base or composition `e` (body and load) at planar configurations qs as prisms."""
        return arm3d.prisms([(label, p, not label.endswith(" body")) for label, p in self.parts(e)], qs,
                            exempt_load, present)

    def base_prisms(self, x: str, taken: str | None) -> list[arm3d.Placed]:
        """Every mobile base where it stands (body and load), as prisms in the way of arm `x`; a
        base's load exempt for x's load as in `arm_others`."""
        out = []
        for e, q in self.config.items():
            if e != x and self.robot_of(e)[0].arm is None:
                out += [p for p, _ in self.prism_parts(e, q[None], self.apart(taken, e))]
        return out

    def check_base_clear(self, e: str, q: np.ndarray, taken: str | None) -> None:
        """A mobile base's take or put: `e` (the composition, body and load) at its grasp q clear of
        every arm (rule 7); `taken`: the site its load was just taken from, if so."""
        solids = self.arm_others(e, taken)
        if not solids:
            return
        self.checked += 1
        first = arm3d.prism_first_hit(self.prism_parts(e, q[None]), solids)
        if first is not None:
            _, label, other, _ = first
            self.fail("collision", f"{label} hits {other} at the grasp {fmt(q)}", part=label, other=other,
                      config=q.tolist())

    def check_at(self, q: np.ndarray, p: Position) -> None:
        """The last configuration of a motion must be one of its goal position's."""
        if p.kind == "pose":
            robot = self.scene.robot(p.robot)
            pose = robot.start if p.pose == "start" else next(r.pose for r in self.scene.poses
                                                              if r.name == p.pose)
            want = xyyaw(pose)
            if np.hypot(*(q[:2] - want[:2])) > POS_TOL or abs(wrap(q[2] - want[2])) > YAW_TOL:
                self.fail("endpoint", f"the path ends at {fmt(q)}, not at {p.name.upper()} "
                                      f"{fmt(want)}", 1.0, config=q.tolist())
            return
        site = self.scene.placement(p.site)
        obj = self.scene.object(p.obj).pddl_name.lower()
        gap = float(np.hypot(*(self.ahead(q, p.robot, obj) - [site.pose.x, site.pose.y])))
        if gap > POS_TOL:
            self.fail("endpoint", f"the path ends at {fmt(q)}, which is not a grasp of {p.name.upper()}:"
                                  f" the point {self.reach(p.robot, obj)} m ahead is {gap:.4f} m from site "
                                  f"{site.name}", 1.0, config=q.tolist(), gap=gap)

    def take(self, rc: str, done: Done | None = None) -> None:
        """The robot must stand at a grasp of the object where the object is now."""
        r, o = self.vocab.composed[rc]
        if self.robot_of(r)[0].arm is not None:
            self.arm_take(rc, done)
            return
        q, site = self.config[r], self.site[o]
        gap = float(np.hypot(*(self.ahead(q, self.name(r), o) - [site.pose.x, site.pose.y])))
        if gap > POS_TOL:
            self.fail("endpoint", f"robot {self.name(r)} at {fmt(q)} does not grasp object "
                                  f"{self.name(o)} at site {site.name}: the grasp point is {gap:.4f} m "
                                  f"away", gap=gap)
        self.check_base_clear(rc, q, site.name)
        if done is not None:
            done.entity, done.obj, done.site, done.config = rc, o, site, q
        self.config[rc] = self.config.pop(r)
        self.taken[rc] = site.name
        del self.site[o]

    def put(self, rc: str, p2: Position | None, done: Done | None = None) -> None:
        """The carried object must be over the site it is put on; it stays there."""
        r, o = self.vocab.composed[rc]
        if p2 is None or p2.kind != "placement":
            self.fail("endpoint", f"object {self.name(o)} is not put on a placement of the scene")
        if self.robot_of(r)[0].arm is not None:
            self.arm_put(rc, p2, done)
            return
        q, site = self.config[rc], self.scene.placement(p2.site)
        held = self.ahead(q, self.name(r), o)
        gap = float(np.hypot(*(held - [site.pose.x, site.pose.y])))
        if gap > POS_TOL:
            self.fail("endpoint", f"object {self.name(o)} is held at (x={held[0]:.4f}, y={held[1]:.4f}), "
                                  f"{gap:.4f} m from site {site.name} where it is put", gap=gap)
        self.check_base_clear(rc, q, self.taken.get(rc))
        if done is not None:
            done.entity, done.obj, done.site, done.config = rc, o, site, q
        self.config[r] = self.config.pop(rc)
        self.taken.pop(rc, None)
        self.site[o] = site

    # arms (checker/arm.py: the 3D conventions, the collision rule, the sampling bound)
    def arm_model(self, robot) -> arm3d.ArmModel:
        return arm3d.arm_model(robot.arm, robot.name)

    def object_pose3(self, o: str) -> np.ndarray:
        """Where object `o` (PDDL) stands in 3D: where an arm put it, else its placement's pose."""
        return self.pose3[o] if o in self.pose3 else arm3d.pose_matrix(self.site[o].pose)

    def arm_statics(self, x: str, p1: Position, p2: Position) -> list[arm3d.Static]:
        """What an arm's motion can hit: the obstacles, and the placed objects (those its load
        passes above exempt for the load, under the held-above rule)."""
        if self._statics3 is None:
            self._statics3 = [s for ob in self.scene.obstacles
                              for s in arm3d.statics(ob.shapes, arm3d.pose_matrix(ob.pose), f"obstacle {ob.name}")]
        _, sites = self.exempt_sites(x, p1, p2)
        below = self.below(sites, self.site)
        out = list(self._statics3)
        for o in self.site:
            obj = self.scene.object(self.name(o))
            out += arm3d.statics(obj.shapes, self.object_pose3(o), f"object {obj.name}", o in below)
        return out

    def arm_motion(self, x: str, p1: Position, p2: Position, motion, done: Done | None = None) -> None:
        robot, o = self.robot_of(x)
        model = self.arm_model(robot)
        self.check_motion_format(x, p2, motion)
        path = np.array(motion["path"], dtype=float)
        if done is not None:
            done.entity, done.path = x, path
            done.taken, done.sites = self.exempt_sites(x, p1, p2)
            done.held = self.taken.get(x)
            done.load3 = self.arm_load(x)
        q0, n = self.config[x], len(path) - 1
        if np.max(np.abs(path[0] - q0)) > arm3d.JOINT_TOL:
            self.fail("continuity", f"the path starts at {arm3d.fmt_q(path[0])} but {x.upper()} is at "
                                    f"{arm3d.fmt_q(q0)}", 0.0, state=0)
        out = (path < model.lower - arm3d.LIMIT_TOL) | (path > model.upper + arm3d.LIMIT_TOL)
        if out.any():
            k, j = (int(v[0]) for v in np.nonzero(out))
            self.fail("kinematics", f"path state {k} puts joint {model.joints[j]} of robot {robot.name} at "
                                    f"{path[k, j]:.6f}, outside its limits [{model.lower[j]:g}, {model.upper[j]:g}]",
                      k / max(n, 1), state=k, joint=model.joints[j], value=float(path[k, j]))
        step = np.abs(np.diff(path, axis=0))
        jumps = np.flatnonzero(step.max(axis=1) > self.max_joint_step) if n else np.array([], dtype=int)
        # collisions first (the gravest), but only up to a jump: its interpolation means nothing
        self.check_arm_collisions(x, p1, p2, path, int(jumps[0]) if len(jumps) else n, model, robot, o)
        if len(jumps):
            k = int(jumps[0])
            j = int(np.argmax(step[k]))
            self.fail("continuity", f"path jumps {step[k, j]:.3f} rad (joint {model.joints[j]}) between states "
                                    f"{k} and {k + 1}, more than {self.max_joint_step} a state", k / n, state=k,
                      joint=model.joints[j], distance=float(step[k, j]))
        self.check_arm_at(model, path[-1], p2)
        self.config[x] = path[-1]
        self.taken.pop(x, None)

    def arm_load(self, e: str) -> list[arm3d.Geom]:
        """What the arm or composition `e` carries, as geometries of its end-effector link (the
        object in the frame its take fixed); [] for an arm alone."""
        robot, o = self.robot_of(e)
        if o is None:
            return []
        obj = self.scene.object(self.name(o))
        return self.arm_model(robot).carried(obj.shapes, self.hold[e], f"object {obj.name} carried by robot {robot.name}")

    def arm_others(self, x: str, taken: str | None) -> list[arm3d.Placed]:
        """The arms other than `x` where they stand, as obstacles of robot `x` (an arm: checker/arm.py,
        rule 5; a mobile base: rule 7): all their geometry and what they carry; a load exempt for x's own load only when the two were
        just taken from two levels of one column (`taken`: the site x's load was just taken from)."""
        out = []
        for e, q in self.config.items():
            robot = self.robot_of(e)[0]
            if e != x and robot.arm is not None:
                out += self.arm_model(robot).placed(q[None], self.arm_load(e), self.apart(taken, e))
        return out

    def check_arm_collisions(self, x: str, p1: Position, p2: Position, path: np.ndarray, last: int,
                             model: arm3d.ArmModel, robot, o: str | None) -> None:
        held = self.arm_load(x)
        qs, ts = model.samples(path, last, self.resolution, held)
        self.checked += len(qs)
        taken = self.exempt_sites(x, p1, p2)[0]
        first = model.first_hit(qs, self.arm_statics(x, p1, p2), held, self.arm_others(x, taken),
                                bases=self.base_prisms(x, taken))
        if first is not None:
            k, label, other, _ = first
            self.fail("collision", f"{label} hits {other} at {ts[k]:.3f} of its path {arm3d.fmt_q(qs[k])}", float(ts[k]),
                      part=label, other=other, config=qs[k].tolist())

    def check_arm_clear(self, e: str, q: np.ndarray) -> None:
        """A take or a put: arm or composition `e` at its grasp q clear of the other arms (rule 5)
        and of the mobile bases (rule 7)."""
        robot = self.robot_of(e)[0]
        others, bases = self.arm_others(e, self.taken.get(e)), self.base_prisms(e, self.taken.get(e))
        if not others and not bases:
            return
        self.checked += 1
        first = self.arm_model(robot).first_hit(q[None], [], self.arm_load(e), others, own=False, bases=bases)
        if first is not None:
            _, label, other, _ = first
            self.fail("collision", f"{label} hits {other} at the grasp {arm3d.fmt_q(q)}", part=label, other=other,
                      config=q.tolist())

    def arm_grasp(self, model: arm3d.ArmModel, q: np.ndarray, robot: str, obj: str, site: Placement):
        """(position gap, tilt, grasp point) of the end-effector at q from a top grasp of `obj`
        (scene name) standing on `site`."""
        T = model.ee_pose(q)
        point = np.array([site.pose.x, site.pose.y, site.pose.z + self.scene.grasp(robot, obj).height])
        return float(np.linalg.norm(T[:3, 3] - point)), arm3d.tilt(T), point

    def grasp_failure(self, gap: float, angle: float, point: np.ndarray) -> str | None:
        if gap <= arm3d.GRASP_POS_TOL and angle <= arm3d.GRASP_ANGLE_TOL:
            return None
        return (f"the end-effector is {gap:.4f} m from the grasp point (x={point[0]:.4f}, y={point[1]:.4f}, "
                f"z={point[2]:.4f}) and its z axis {angle:.4f} rad from straight down (tolerances "
                f"{arm3d.GRASP_POS_TOL} m, {arm3d.GRASP_ANGLE_TOL} rad)")

    def check_arm_at(self, model: arm3d.ArmModel, q: np.ndarray, p: Position) -> None:
        """The last configuration of an arm's motion must be one of its goal position's: the start
        configuration, or a top grasp of the position's object on its site."""
        if p.kind == "pose":
            robot = self.scene.robot(p.robot)
            if p.pose != "start":
                self.fail("endpoint", f"the path ends at pose {p.name.upper()}, but an arm has no named poses "
                                      "(only its start)", 1.0, config=q.tolist())
            want = np.array(robot.start_q, dtype=float)
            if np.max(np.abs(q - want)) > arm3d.JOINT_TOL:
                self.fail("endpoint", f"the path ends at {arm3d.fmt_q(q)}, not at {p.name.upper()} "
                                      f"{arm3d.fmt_q(want)}", 1.0, config=q.tolist())
            return
        site = self.scene.placement(p.site)
        gap, angle, point = self.arm_grasp(model, q, p.robot, p.obj, site)
        why = self.grasp_failure(gap, angle, point)
        if why:
            self.fail("endpoint", f"the path ends at {arm3d.fmt_q(q)}, which is not a grasp of {p.name.upper()}"
                                  f" (object {p.obj} on site {site.name}): {why}", 1.0, config=q.tolist(),
                      gap=gap, angle=angle)

    def _arm_at_grasp(self, rc: str, q, site, failure) -> tuple:
        """(robot, model, object) of a take or a put by an arm at q, which must be at a top grasp of
        the site; `failure(why)` words the violation."""
        r, o = self.vocab.composed[rc]
        robot = self.robot_of(r)[0]
        model = self.arm_model(robot)
        gap, angle, point = self.arm_grasp(model, q, robot.name, self.name(o), site)
        why = self.grasp_failure(gap, angle, point)
        if why:
            self.fail("endpoint", failure(why), gap=gap, angle=angle)
        return robot, model, o

    def arm_take(self, rc: str, done: Done | None = None) -> None:
        """The arm must be at a top grasp of the object where it stands; it then holds the object
        where it is, in its end-effector frame."""
        r, o = self.vocab.composed[rc]
        q, site = self.config[r], self.site[o]
        robot, model, _ = self._arm_at_grasp(rc, q, site, lambda why: (
            f"robot {self.robot_of(r)[0].name} at {arm3d.fmt_q(q)} does not grasp object {self.name(o)} at site "
            f"{site.name}: {why}"))
        self.check_arm_clear(r, q)
        self.hold[rc] = np.linalg.inv(model.ee_pose(q)) @ self.object_pose3(o)
        if done is not None:
            done.entity, done.obj, done.site, done.config = rc, o, site, q
            done.load3 = self.arm_load(rc)
        self.config[rc] = self.config.pop(r)
        self.taken[rc] = site.name
        del self.site[o]
        self.pose3.pop(o, None)

    def arm_put(self, rc: str, p2: Position, done: Done | None = None) -> None:
        """The arm must be at a top grasp of the site the object is put on; the object stays where
        the arm holds it."""
        r, o = self.vocab.composed[rc]
        q, site = self.config[rc], self.scene.placement(p2.site)
        _, model, _ = self._arm_at_grasp(rc, q, site, lambda why: (
            f"object {self.name(o)} is not held over site {site.name} where it is put: {why}"))
        self.check_arm_clear(rc, q)
        self.pose3[o] = model.ee_pose(q) @ self.hold.pop(rc)
        if done is not None:
            done.entity, done.obj, done.site, done.config = rc, o, site, q
            done.pose3 = self.pose3[o]
        self.config[r] = self.config.pop(rc)
        self.taken.pop(rc, None)
        self.site[o] = site



def _show(lit: Literal, binding: dict[str, str]) -> str:
    atom = "(" + " ".join((lit.pred,) + tuple(binding.get(a, a) for a in lit.args)) + ")"
    return atom if lit.positive else f"(not {atom})"
