"""The validator's checks of a schedule (format asymov-plan/2, docs/plan-format.md "The schedule";
checker/schedule.py).

Format 2 documents are made here from plans by giving each action its times on the robots'
clocks (the scene's `timing`, defaults 0.5 m/s, 1 rad/s, 1 s an action), whatever times the
planner gave them: one action after the other (the sequential schedule, always valid when the plan
is), or each action after the ones listed for it. Two plans: domains/passing (planned once for the
module: R2 carries the disk D out of R's doorway and through the door, then R drives through the
door to the dock; kept as planned, tests/data/plans), and a hand-made one in the scene of tests/test_validate.py with a second robot
R2, which takes B from beneath S while R holds S up.
"""
from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
import yaml

from asymov_ompl.checker.planar import compose, overlap, shape_parts
from asymov_ompl.checker.validate import load_inputs, validate_plan
from support import ROOT, asymov
from test_validate import DATA, DOMAIN as GHTP_DOMAIN, motion, straight, valid_plan

PASSING = ROOT / "domains" / "passing"
DOORWAY_DOMAIN = ROOT / "domains" / "doorway" / "domain.pddl"


# --- making format 2 documents ------------------------------------------------------------------

def robot_of(inputs, name: str) -> str:
    """The scene robot of a PDDL robot or composition."""
    vocab = inputs.vocabulary
    return vocab.entity_of[vocab.composed.get(name.lower(), (name.lower(), None))[0]]


def durations(doc, inputs):
    """Each step's robot and its times from its start: a motion's per path state, else its length."""
    out = []
    for step in doc["plan"]:
        robot = robot_of(inputs, step["args"][0])  # the acting robot or composition comes first in these domains
        clock = inputs.scene.robot(robot).timing
        if step.get("motion"):
            p = np.array(step["motion"]["path"], dtype=float)
            d = np.hypot(*np.diff(p[:, :2], axis=0).T)
            turn = np.abs((np.diff(p[:, 2]) + math.pi) % (2 * math.pi) - math.pi)
            rel = [0.0] + np.cumsum(np.maximum(d / clock.speed, turn / clock.turn_rate)).tolist()
        else:
            rel = [clock.action]
        out.append((robot, rel))
    return out


def scheduled(doc, inputs, after=None, starts=None):
    """A format 2 copy of `doc`: action j starts when the last of `after[j]` ends (default: the one
    before it), or at `starts[j]`."""
    doc = copy.deepcopy(doc)
    n = len(doc["plan"])
    after = [[j - 1] if j else [] for j in range(n)] if after is None else after
    ends = []
    for j, (step, (robot, rel)) in enumerate(zip(doc["plan"], durations(doc, inputs))):
        t0 = (starts or {}).get(j, max((ends[i] for i in after[j]), default=0.0))
        step.update(robot=robot, t_start=t0, t_end=t0 + rel[-1], after=sorted(after[j]))
        if step.get("motion"):
            step["motion"]["times"] = [t0 + t for t in rel]
        ends.append(t0 + rel[-1])
    doc["format"] = "asymov-plan/2"
    doc["schedule"] = {"makespan": max(ends, default=0.0),
                       "sequential": sum(rel[-1] for _, rel in durations(doc, inputs)),
                       "timing": {r.name: {"speed": r.timing.speed, "turn_rate": r.timing.turn_rate,
                                           "action": r.timing.action} for r in inputs.scene.robots}}
    return doc


def first(report):
    assert not report.valid and len(report.violations) == 1
    return report.violations[0]


# --- domains/passing, planned once ---------------------------------------------------------------

@pytest.fixture(scope="module")
def passing(passing_kept_json):
    """(the planner's document, inputs): TRANSIT R2, TAKE_FROM R2-D, TRANSFER R2-D, TRANSIT R, PARK R,
    STACK_ON R2-D (domains/passing, seed 0, as planned at 7f60094: these tests give its steps
    known times, whatever the search plans today; tests/test_plan_order.py plans it fresh)."""
    doc = json.loads(passing_kept_json.read_text())
    names = [(s["action"], s["args"][0]) for s in doc["plan"]]
    assert names == [("TRANSIT", "R2"), ("TAKE_FROM", "R2-D"), ("TRANSFER", "R2-D"), ("TRANSIT", "R"),
                     ("PARK", "R"), ("STACK_ON", "R2-D")], names
    return doc, load_inputs(DOORWAY_DOMAIN, PASSING / "problem.pddl", PASSING / "scene.yaml")


def test_the_sequential_schedule_is_valid(passing):
    doc, inputs = passing
    report = validate_plan(scheduled(doc, inputs), inputs)
    assert report.valid, report.violations
    report = validate_plan(doc, inputs)  # and the planner's own document, whichever format it has
    assert report.valid, report.violations


def waiting(doc, inputs, j, k, wait):
    """Motion j waits `wait` seconds at its path state k (what follows is later by that much)."""
    step = doc["plan"][j]
    times = step["motion"]["times"]
    step["motion"]["times"] = times[:k + 1] + [t + wait for t in times[k + 1:]]
    step["t_end"] += wait
    for later in doc["plan"][j + 1:]:  # (the plan's later actions of the same robot and after it)
        if later["robot"] == step["robot"]:
            later["t_start"] += wait
            later["t_end"] += wait


def test_two_robots_meeting_in_the_door_collide(passing):
    """R2 stops on its way through the door with D, where its path comes nearest to R's, and stays
    there while R drives through to the dock: R meets it. (Started at the same time as R2's
    transfer, R passes: R2 is through the door first; that is the planner's own schedule.)"""
    doc, inputs = passing
    r2 = np.array(doc["plan"][2]["motion"]["path"])
    r = np.array(doc["plan"][3]["motion"]["path"])
    gap = np.hypot(*(r2[:, None, :2] - r[None, :, :2]).transpose(2, 0, 1))
    k = int(np.argmin(gap.min(axis=1)))
    # the scenario is real: R2's body stopped at state k overlaps R's body somewhere along R's path
    body = shape_parts(inputs.scene.robot("R").footprint)
    assert any(overlap(a, compose(r2[k:k + 1], a.at), b, compose(r[m:m + 1], b.at)).any()
               for m in range(len(r)) for a in body for b in body)
    d = scheduled(doc, inputs, after=[[], [0], [1], [1], [3], [2]])
    t_k = d["plan"][2]["motion"]["times"][k]  # R2 reaches state k, R sets off
    rel = [t - d["plan"][3]["t_start"] for t in d["plan"][3]["motion"]["times"]]
    d["plan"][3].update(t_start=t_k, t_end=t_k + rel[-1])
    d["plan"][3]["motion"]["times"] = [t_k + t for t in rel]
    d["plan"][4].update(t_start=t_k + rel[-1], t_end=t_k + rel[-1] + 1.0)
    waiting(d, inputs, 2, k, rel[-1] + 1.0)
    d["schedule"]["makespan"] = max(s["t_end"] for s in d["plan"])
    v = first(validate_plan(d, inputs))
    assert v.kind == "collision" and v.index == 3, v.message
    assert v.message.startswith("action 3 (TRANSIT R P-R-TI-START P-R-TI-DOCK) and action 2 (TRANSFER R2-D "), v.message
    assert "robot R body hits " in v.message and "robot R2" in v.details["other"], v.message
    assert f"at t={v.details['t']:.3f} s, R at " in v.message
    assert t_k < v.details["t"] < t_k + rel[-1]
    # the same with R2 going on at once: R passes behind it
    d = scheduled(doc, inputs, after=[[], [0], [1], [1], [3], [2]])
    d["plan"][3].update(t_start=t_k, t_end=t_k + rel[-1])
    d["plan"][3]["motion"]["times"] = [t_k + t for t in rel]
    d["plan"][4].update(t_start=t_k + rel[-1], t_end=t_k + rel[-1] + 1.0)
    d["schedule"]["makespan"] = max(s["t_end"] for s in d["plan"])
    report = validate_plan(d, inputs)
    assert report.valid, report.violations


def test_an_action_before_the_one_that_clears_its_way_collides(passing):
    """R leaves at once: D still stands in its doorway (R2 takes it only later); the message names
    that take, the action R should have waited for."""
    doc, inputs = passing
    v = first(validate_plan(scheduled(doc, inputs, after=[[], [0], [1], [], [3], [2]]), inputs))
    assert v.kind == "collision" and v.index == 3, v.message
    assert " and action 1 (TAKE_FROM R2-D " in v.message and "robot R body hits object D on site stack-a-1" in v.message


def test_a_put_while_the_other_robot_drives_by_is_valid(passing):
    """R2 puts D down on stack-c while R drives past it to the dock: one robot moves, the other
    stands where it stood in the sequential plan."""
    doc, inputs = passing
    d = scheduled(doc, inputs, after=[[], [0], [1], [2], [3], [2]])
    assert d["plan"][5]["t_end"] < d["plan"][3]["t_end"]
    report = validate_plan(d, inputs)
    assert report.valid, report.violations


def test_one_robot_does_one_action_at_a_time(passing):
    doc, inputs = passing
    v = first(validate_plan(scheduled(doc, inputs, after=[[], [], [1], [2], [3], [4]]), inputs))
    assert v.kind == "schedule" and v.index == 1
    assert "robot R2 performs it (t=0.000-1.000 s) and action 0 (TRANSIT R2 " in v.message
    assert "at once: a robot does one action at a time" in v.message
    # nor its actions in another order than the plan's, even one after the other
    after = [[j - 1] if j else [] for j in range(6)]
    after[4] = []
    v = first(validate_plan(scheduled(doc, inputs, after=after, starts={4: 0.0}), inputs))
    assert v.kind == "schedule" and v.index == 4 and "which comes first in the plan" in v.message


def test_an_action_overlapping_one_it_depends_on_is_rejected(passing):
    """PARK, a symbolic step whose robot may be null, started with the drive that brings R to the
    dock: it requires what that drive achieves."""
    doc, inputs = passing
    d = scheduled(doc, inputs, after=[[], [0], [1], [2], [], [2]])
    d["plan"][4]["robot"] = None
    v = first(validate_plan(d, inputs))
    assert v.kind == "schedule" and v.index == 4
    assert v.message == (f"action 4 (PARK R P-R-TI-DOCK dock): it starts at t=0.000 s, before action 3 (TRANSIT R "
                         f"P-R-TI-START P-R-TI-DOCK) ends at t={d['plan'][3]['t_end']:.3f} s, but they are not "
                         "independent: action 3 adds (on R P-R-TI-DOCK), a precondition of action 4")


def test_validate_prints_a_schedule_collision(passing, tmp_path):
    doc, inputs = passing
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(scheduled(doc, inputs, after=[[], [0], [1], [], [3], [2]])))
    r = asymov("validate", DOORWAY_DOMAIN, PASSING / "problem.pddl", PASSING / "scene.yaml", path, timeout=120)
    assert r.returncode == 1, r.stdout + r.stderr
    assert r.stdout.startswith("invalid: collision: action 3 (TRANSIT R ") and " and action 1 (TAKE_FROM R2-D " in r.stdout
    assert "robot R body hits object D on site stack-a-1 at t=" in r.stdout


# --- two robots by hand: R moves S from stack-1 to stack-2, R2 takes B from beneath it ----------

@pytest.fixture(scope="module")
def two(tmp_path_factory):
    """tests/test_validate.py's scene and plan with R2 beside stack-1 (east of it, facing west): R
    takes S off B; R2 drives 0.8 m west to a grasp of B and takes it from beneath S (held above
    it); R reverses S onto stack-2. 0-1 R, 2-3 R2, 4-5 R."""
    folder = tmp_path_factory.mktemp("two-robots")
    scene = yaml.safe_load((DATA / "validate-scene.yaml").read_text())
    scene["robots"].append(dict(scene["robots"][0], name="R2", start={"x": 5.4, "y": 5.0, "yaw": math.pi}))
    scene["grasps"].append({"robot": "R2", "objects": ["B"], "radial": {"reach": 1.6, "samples": 16}})
    (folder / "scene.yaml").write_text(yaml.safe_dump(scene))
    (folder / "problem.pddl").write_text((DATA / "validate-problem.pddl").read_text().replace("R - robot", "R R2 - robot"))
    inputs = load_inputs(GHTP_DOMAIN, folder / "problem.pddl", folder / "scene.yaml")
    plan = valid_plan()
    take_b = ["R2-B", "P-R2-B-TA-TI-STACK-1-1", "R2", "P-R2-TI-TA-B-STACK-1-1", "B", "P-B-PL-STACK-1-1", "stack-1",
              "floor-1", "h1", "h0"]
    plan["plan"][2:2] = [
        {"action": "TRANSIT", "args": ["R2", "P-R2-TI-START", "P-R2-TI-TA-B-STACK-1-1"],
         "motion": motion("R2", "TI", straight(5.4, 5.0, 4.6, 5.0, math.pi))},
        {"action": "TAKE_FROM", "args": take_b, "motion": None}]
    assert validate_plan(plan, inputs).valid
    return plan, inputs


PARALLEL = [[], [0], [], [1, 2], [1], [4]]  # R2 drives with R; R reverses S while R2 takes B


def test_two_robots_moving_apart_at_once_are_valid(two):
    """R drives to S while R2 drives to B; then R reverses S away while R2 takes B from beneath
    it: S is held above B whether B stands on its site (during the take) or is R2's load (after
    it), since both were just taken from stack-1 (one column, two levels)."""
    plan, inputs = two
    assert validate_plan(scheduled(plan, inputs), inputs).valid
    d = scheduled(plan, inputs, after=PARALLEL)
    steps = d["plan"]
    assert steps[2]["t_start"] == steps[0]["t_start"] == 0.0  # both drive at once
    assert steps[4]["t_start"] < steps[3]["t_end"] and steps[3]["t_start"] < steps[4]["t_end"]
    report = validate_plan(d, inputs)
    assert report.valid, report.violations
    assert report.checked_states > validate_plan(plan, inputs).checked_states


def test_a_take_before_the_take_it_needs_is_rejected(two):
    """R2 takes B while R is still taking S off it: R's take makes B the top of stack-1."""
    plan, inputs = two
    v = first(validate_plan(scheduled(plan, inputs, after=[[], [0], [], [2], [1, 3], [4]]), inputs))
    assert v.kind == "schedule" and v.index == 3
    assert "before action 1 (TAKE_FROM R-S " in v.message
    assert "not independent: action 1 adds (height stack-1 h1), a precondition of action 3" in v.message


def set_motion_times(step, times):
    step["motion"]["times"] = times
    step["t_start"], step["t_end"] = times[0], times[-1]


@pytest.mark.parametrize("change, kind, text", [
    (lambda d: d["plan"][2].update(t_end=d["plan"][2]["t_start"] - 1), "schedule", "before it starts"),
    (lambda d: d["plan"][1].update(t_start=-1.0), "schedule", "before the plan's start"),
    (lambda d: d["plan"][1].pop("t_end"), "format", "'t_start' and 't_end'"),
    (lambda d: d["plan"][1].update(t_end=math.inf), "format", "finite numbers"),
    (lambda d: d["plan"][2]["motion"].pop("times"), "format", "needs 'times'"),
    (lambda d: d["plan"][2]["motion"]["times"].pop(), "schedule", "times for"),
    (lambda d: d["plan"][2]["motion"]["times"].__setitem__(3, 0.0), "schedule", "times decrease"),
    (lambda d: d["plan"][4]["motion"]["times"].__setitem__(0, d["plan"][4]["t_start"] - 0.5), "schedule",
     "first time is"),
    (lambda d: d["plan"][2].update(t_end=d["plan"][2]["t_end"] + 1e-3), "schedule", "last time is"),
    # R2 at twice its speed (the scene's default timing: 0.5 m/s)
    (lambda d: set_motion_times(d["plan"][2], [t / 2 for t in d["plan"][2]["motion"]["times"]]), "schedule",
     "its speed 0.5 m/s and turn rate 1.0 rad/s need"),
    (lambda d: d["plan"][2].update(robot="R"), "schedule", "but it is performed by robot R2, whose motion it is"),
    (lambda d: d["plan"][3].update(robot=None), "schedule", "robot R2, whose composition it makes"),
    (lambda d: d["plan"][5].pop("robot"), "format", "needs 'robot'"),
    (lambda d: d["plan"][3].update(after=[4]), "schedule", "not an earlier action"),
    (lambda d: d["plan"][4].update(after=[1, 3]), "schedule", "before action 3 (TAKE_FROM R2-B"),
    (lambda d: d["plan"][3].update(after="1"), "format", "a list of action indices"),
    (lambda d: d["schedule"].update(makespan=1.0), "schedule", "schedule.makespan"),
    (lambda d: d["schedule"]["timing"]["R2"].update(speed=1.0), "schedule", "schedule.timing gives robot R2"),
    (lambda d: d.pop("schedule"), "format", "needs a 'schedule'"),
])
def test_malformed_schedules(two, change, kind, text):
    plan, inputs = two
    d = scheduled(plan, inputs, after=PARALLEL)
    change(d)
    v = first(validate_plan(d, inputs))
    assert v.kind == kind and text in v.message, v.message


def test_format_1_ignores_times(two):
    """A format 1 document is a sequential plan: whatever times it carries are not read."""
    plan, inputs = two
    d = scheduled(plan, inputs, after=[[]] * 6)  # everything at once: wrong in every way
    assert not validate_plan(d, inputs).valid
    d["format"] = "asymov-plan/1"
    assert validate_plan(d, inputs).valid


def test_the_plan_list_alone_on_request(two):
    """schedule=False replays a format 2 document's plan list only (a schedule not made yet)."""
    plan, inputs = two
    d = scheduled(plan, inputs, after=[[]] * 6)
    assert not validate_plan(d, inputs).valid
    assert validate_plan(d, inputs, schedule=False).valid
    del d["schedule"]
    assert validate_plan(d, inputs, schedule=False).valid
