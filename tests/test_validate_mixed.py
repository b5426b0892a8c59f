"""The validator with a fixed arm and a mobile base in one scene (domains/fetch): to the arm, the base
and its load are vertical prisms (checker/arm.py, rule 7); the arm is its links and its load in 3D.

A plan of domains/fetch as the planner made it (seed 1; kept in tests/data/plans, so that a change
of the search does not move the steps these tests edit): F brings D2 to the handover
site (actions 0-3), P puts it on shelf-2 (4-7), F brings D1 (8-11), P puts it on shelf-1 (12-15).
F stands at its grasp of the handover site, 2.5 cm from P's hand, while P takes from there. Tampered
with: F drives into P's hand, P reaches into F, F puts a disk into P's hand, and schedules where F and
P move at once (apart, or meeting), or F drives into P's hand at an instant the plan's order never
shows.
"""
from __future__ import annotations

import copy
import json
import math
import re

import numpy as np
import pytest

from asymov_ompl.checker.validate import _Fail, _Replay, load_inputs, validate_plan

from support import ROOT, asymov

FETCH = ROOT / "domains" / "fetch"
DOMAIN = ROOT / "domains" / "relay" / "domain.pddl"
PLAN = [("TRANSIT", "F"), ("TAKE", "F-D2"), ("TRANSFER", "F-D2"), ("PUT", "F-D2"),
        ("TRANSIT", "P"), ("TAKE", "P-D2"), ("TRANSFER", "P-D2"), ("PUT", "P-D2"),
        ("TRANSIT", "F"), ("TAKE", "F-D1"), ("TRANSFER", "F-D1"), ("PUT", "F-D1"),
        ("TRANSIT", "P"), ("TAKE", "P-D1"), ("TRANSFER", "P-D1"), ("PUT", "P-D1")]
LINK_OF_P = r"link panda_\w+ of robot P"


@pytest.fixture(scope="module")
def fetch(fetch_kept_json):
    """(the plan JSON's path, its document, inputs): the kept plan of domains/fetch, seed 1."""
    out = fetch_kept_json
    doc = json.loads(out.read_text())
    names = [(s["action"], s["args"][0]) for s in doc["plan"]]
    assert names == PLAN, names
    assert "HANDOVER" in doc["plan"][3]["args"][1] and doc["plan"][8]["args"][1] == "P-F-TI-TA-D2-HANDOVER-1"
    return out, doc, load_inputs(DOMAIN, FETCH / "problem.pddl", FETCH / "scene.yaml")


def duration(step, inputs) -> tuple[float, list[float] | None]:
    """(duration, relative times of the path states or None) of a step on its robot's clock."""
    robot = inputs.scene.robot(step["robot"])
    if not step.get("motion"):
        return robot.timing.action, None
    p = np.array(step["motion"]["path"])
    d = np.diff(p, axis=0)
    if robot.arm is not None:
        dt = np.linalg.norm(d, axis=1) / robot.timing.speed
    else:
        turn = np.abs((d[:, 2] + np.pi) % (2 * np.pi) - np.pi)
        dt = np.maximum(np.hypot(d[:, 0], d[:, 1]) / robot.timing.speed, turn / robot.timing.turn_rate)
    rel = np.concatenate([[0.0], np.cumsum(dt)])
    return float(rel[-1]), rel.tolist()


def timed(doc, inputs, order=None, starts=None):
    """A format 2 copy of `doc`: the actions one after another in the time order `order` (default:
    the plan's), or action j at `starts[j]`; each path step on its robot's clock."""
    doc = copy.deepcopy(doc)
    t = 0.0
    for j in order or range(len(doc["plan"])):
        step = doc["plan"][j]
        t0 = (starts or {}).get(j, t)
        length, rel = duration(step, inputs)
        if rel is not None:
            step["motion"]["times"] = [t0 + r for r in rel]
        step.update(t_start=t0, t_end=t0 + length, after=[])
        t = max(t, t0 + length)
    doc["format"] = "asymov-plan/2"
    doc["schedule"] = {"makespan": max(s["t_end"] for s in doc["plan"])}
    return doc


def first(report):
    assert not report.valid and len(report.violations) == 1, report
    return report.violations[0]


def forward_and_back(q, distance: float, step: float = 0.02) -> list[list[float]]:
    """Planar states from q `distance` ahead along its heading and back to q (an SE(2) robot)."""
    n = math.ceil(distance / step)
    u = np.array([math.cos(q[2]), math.sin(q[2]), 0.0]) * distance
    out = [list(map(float, np.asarray(q) + u * k / n)) for k in range(n + 1)]
    return out + out[-2::-1]


def into_the_hand(doc):
    """F's transit from the handover site (action 8) starts with a 10 cm drive towards the site and
    back: towards P's hand when P is at its grasp there."""
    doc = copy.deepcopy(doc)
    path = doc["plan"][8]["motion"]["path"]
    doc["plan"][8]["motion"]["path"] = forward_and_back(path[0], 0.10) + path[1:]
    return doc


def test_the_kept_mixed_plan_is_valid(fetch):
    """The plan these tests tamper with is valid as it is, on the command line and one action at a
    time (the planner's plan of today: tests/test_mixed.py)."""
    path, doc, inputs = fetch
    r = asymov("validate", DOMAIN, FETCH / "problem.pddl", FETCH / "scene.yaml", path, timeout=120)
    assert r.returncode == 0 and r.stdout.startswith("valid: "), r.stdout + r.stderr
    report = validate_plan(timed(doc, inputs), inputs)  # and one action at a time
    assert report.valid, report.violations


def test_the_base_driving_into_the_arms_hand_is_a_collision(fetch):
    """F's transit away from the handover site (8), moved to just after P's take of D2 there (5) and
    starting with a drive towards the site: F's body meets P's hand (its prism at every height)."""
    _, doc, inputs = fetch
    doc = into_the_hand(doc)
    assert validate_plan(doc, inputs, schedule=False).valid  # in the plan's order, P is at shelf-2 then
    doc["plan"].insert(6, doc["plan"].pop(8))
    v = first(validate_plan(doc, inputs, schedule=False))
    assert (v.index, v.kind) == (6, "collision"), v
    assert v.message.startswith("action 6 (TRANSIT F P-F-TI-TA-D2-HANDOVER-1 P-F-TI-TA-D1-FAR-1-1): "), v.message
    assert re.search(rf": robot F body hits {LINK_OF_P} at 0\.\d{{3}} of its path \(x=", v.message), v.message
    assert v.details["part"] == "robot F body" and v.details["other"].endswith(" of robot P")
    assert 0 < v.time < 0.2  # on the way in


def replay_until(inputs, doc, index, **config):
    """A replay of doc's actions before `index`, then the robots of `config` moved there."""
    replay = _Replay(inputs, 0.01, 0.05, 0.25, 0.5)
    replay.steps = doc["plan"]
    for i in range(index):
        replay.i = i
        replay.step(doc["plan"][i])
    for entity, q in config.items():
        replay.config[entity] = np.array(q, dtype=float)
    replay.i = index
    return replay


def ahead(q, distance: float) -> list[float]:
    return [q[0] + distance * math.cos(q[2]), q[1] + distance * math.sin(q[2]), q[2]]


@pytest.mark.parametrize("index, where", [(4, r"at 0\.\d{3} of its path \(q=\["), (5, r"at the grasp \(q=\[")])
def test_the_arm_reaching_into_the_standing_base_is_a_collision(fetch, index, where):
    """F stands 5 cm nearer the handover site than its grasp there (after its put, action 3): P's
    transit to its grasp of D2 there (4), or its take at that grasp (5), reaches into F's prism."""
    _, doc, inputs = fetch
    f = doc["plan"][2]["motion"]["path"][-1]
    replay = replay_until(inputs, doc, index, f=ahead(f, 0.05))
    with pytest.raises(_Fail) as failure:
        replay.step(doc["plan"][index])
    v = failure.value.violation
    assert (v.index, v.kind) == (index, "collision"), v
    assert re.search(rf": {LINK_OF_P} hits robot F body {where}", v.message), v.message
    # where F stands in the plan, 2.5 cm from the hand, the same step is clear
    replay = replay_until(inputs, doc, index, f=f)
    replay.step(doc["plan"][index])


def test_the_base_putting_into_the_arms_hand_is_a_collision(fetch):
    """P already at its grasp of D2 on the handover site (the end of action 4) when F puts D2 there
    (3): the disk's prism is between P's fingers."""
    _, doc, inputs = fetch
    replay = replay_until(inputs, doc, 3, p=doc["plan"][4]["motion"]["path"][-1])
    with pytest.raises(_Fail) as failure:
        replay.step(doc["plan"][3])
    v = failure.value.violation
    assert (v.index, v.kind) == (3, "collision"), v
    assert re.search(rf": object D2 carried by robot F hits {LINK_OF_P} at the grasp \(x=", v.message), v.message


def test_the_base_and_the_arm_moving_at_once_apart_is_valid(fetch):
    """F's transit to far-1 (8) starts with P's take of D2 on the handover site (5), and P's transfer
    of D2 to shelf-2 (6) starts at the take's end, while F is still on its way: the two motions
    overlap for two seconds, F driving away from P, and are checked against each other in time."""
    _, doc, inputs = fetch
    seq = timed(doc, inputs)
    order = [0, 1, 2, 3, 4, 5, 8, 6, 7] + list(range(9, len(doc["plan"])))
    d = timed(doc, inputs, order, starts={8: seq["plan"][5]["t_start"], 6: seq["plan"][5]["t_end"]})
    transit, transfer = d["plan"][8], d["plan"][6]
    assert transfer["t_start"] + 1 < transit["t_end"] and transit["t_start"] < transfer["t_start"]  # both move
    report = validate_plan(d, inputs)
    assert report.valid, report.violations


def test_the_base_and_the_arm_meeting_while_both_move_is_a_collision(fetch):
    """F's transit with the drive towards the handover site (8) starts 0.4 s before P's transit to its
    grasp of D2 there (4) ends: F's body meets P's arm coming in, both moving, at an instant of the
    union of both motions' instants. Valid in the plan's order (P at shelf-2 then)."""
    _, doc, inputs = fetch
    doc = into_the_hand(doc)
    seq = timed(doc, inputs)
    order = [0, 1, 2, 3, 4, 8, 5, 6, 7] + list(range(9, len(doc["plan"])))
    d = timed(doc, inputs, order, starts={8: seq["plan"][4]["t_end"] - 0.4})
    assert validate_plan(d, inputs, schedule=False).valid
    v = first(validate_plan(d, inputs))
    assert (v.index, v.kind) == (8, "collision"), v
    assert v.message.startswith("action 8 (TRANSIT F P-F-TI-TA-D2-HANDOVER-1 P-F-TI-TA-D1-FAR-1-1) and action 4 "
                                "(TRANSIT P P-P-TI-START P-P-TI-TA-D2-HANDOVER-1): "), v.message
    assert re.search(rf": robot F body hits {LINK_OF_P} at t=\d+\.\d{{3}} s, F at \(x=", v.message), v.message
    assert v.details["other_action"] == 4
    both = max(d["plan"][8]["t_start"], d["plan"][4]["t_start"]), min(d["plan"][8]["t_end"], d["plan"][4]["t_end"])
    assert both[0] < v.details["t"] < both[1]  # both moving


def test_the_base_driving_into_the_arms_hand_in_time_is_a_collision(fetch):
    """F's transit with the drive towards the handover site (8) runs while P takes D2 there (5), then
    P's actions 6-7: in the plan's order P is at shelf-2 and nothing collides; in time, F's body meets
    P's hand standing at the take. The other action named is P's transfer (6), which the plan has
    before F's transit and the schedule after it (the replay's convention: the late one)."""
    _, doc, inputs = fetch
    doc = into_the_hand(doc)
    seq = timed(doc, inputs)
    order = [0, 1, 2, 3, 4, 5, 8, 6, 7] + list(range(9, len(doc["plan"])))
    d = timed(doc, inputs, order, starts={8: seq["plan"][5]["t_start"]})
    assert validate_plan(d, inputs, schedule=False).valid
    v = first(validate_plan(d, inputs))
    assert (v.index, v.kind) == (8, "collision"), v
    assert v.message.startswith("action 8 (TRANSIT F P-F-TI-TA-D2-HANDOVER-1 P-F-TI-TA-D1-FAR-1-1) and action 6 "
                                "(TRANSFER P-D2 P-P-D2-TA-TI-HANDOVER-1 "), v.message
    assert re.search(rf": robot F body hits {LINK_OF_P} at t=\d+\.\d{{3}} s, F at \(x=", v.message), v.message
    assert d["plan"][5]["t_start"] <= v.details["t"] <= d["plan"][5]["t_end"]  # P standing at its take
    assert v.details["other_action"] == 6
    # without the drive towards the site the same schedule is valid, replayed in time against P
    d = timed(fetch[1], inputs, order, starts={8: seq["plan"][5]["t_start"]})
    report = validate_plan(d, inputs)
    assert report.valid, report.violations


def test_the_arm_reaching_into_the_waiting_base_in_time_is_a_collision(fetch):
    """P's transit to its grasp of D1 on the handover site (12) runs before F's actions 8-11 in time:
    F still waits at its grasp of D2 there (the end of action 2), where the plan's order had it gone
    (its grasp of D1 is another), and P's hand reaches into F's prism (P's motion replayed in time)."""
    _, doc, inputs = fetch
    order = list(range(8)) + [12, 8, 9, 10, 11, 13, 14, 15]
    d = timed(doc, inputs, order)
    assert validate_plan(d, inputs, schedule=False).valid
    v = first(validate_plan(d, inputs))
    assert (v.index, v.kind) == (12, "collision"), v
    assert v.message.startswith("action 12 (TRANSIT P P-P-TI-TA-D2-SHELF-2-1 P-P-TI-TA-D1-HANDOVER-1) and action 8 "
                                "(TRANSIT F P-F-TI-TA-D2-HANDOVER-1 "), v.message
    assert re.search(rf": {LINK_OF_P} hits robot F body at t=\d+\.\d{{3}} s, P at \(q=\[", v.message), v.message
    assert d["plan"][12]["t_start"] < v.details["t"] <= d["plan"][12]["t_end"] <= d["plan"][8]["t_start"]
    assert v.details["other_action"] == 8
