"""The schedule of a plan (docs/plan-format.md, "The schedule"): several robots at once.

Geometric claims here are checked with the validator's own planar kernel (checker/planar.py),
not with the scheduler's code.
"""
import json
import math

import numpy as np
import pytest

from asymov_ompl.checker.planar import compose, overlap, shape_parts
from asymov_ompl.geometry.collision import Footprint
from asymov_ompl.plan.schedule import motion_step, motion_times, timetable
from asymov_ompl.scene.model import Pose, Shape, Timing

BODY = (Shape("box", (1.0, 0.6, 0.5), at=Pose(0.3, 0.0)),)  # the shipped fork-lifts' body
CLOCK = Timing()  # 0.5 m/s, 1 rad/s, 1 s an action


def line(a, b, yaw, n=40):
    """States along a straight drive from a to b, heading yaw."""
    s = np.linspace(0.0, 1.0, n)[:, None]
    xy = np.asarray(a, float) + s * (np.asarray(b, float) - np.asarray(a, float))
    return np.hstack([xy, np.full((n, 1), yaw)]).tolist()


def drive(robot, path):
    return motion_step(robot, set(), set(), Footprint({"body": BODY}), path, CLOCK)


def pose_at(path, times, t):
    p = np.asarray(path)
    return np.array([np.interp(t, times, p[:, k]) for k in range(3)])


def min_gap_in_time(paths, starts, dt=0.01):
    """Whether the two bodies ever overlap when each follows its path from its start on the
    default clock (the validator's planar kernel, every dt seconds)."""
    times = [start + np.asarray(motion_times(p, CLOCK)) for p, start in zip(paths, starts)]
    end = max(t[-1] for t in times)
    parts = [p for p in shape_parts(BODY)]
    for t in np.arange(0.0, end + dt, dt):
        qa, qb = (pose_at(p, ts, t) for p, ts in zip(paths, times))
        if any(overlap(pa, compose(qa[None], pa.at), pb, compose(qb[None], pb.at)).any()
               for pa in parts for pb in parts):
            return True
    return False


def test_the_clock_takes_the_slower_of_driving_and_turning():
    assert motion_times([[0, 0, 0], [2, 0, 0]], Timing(speed=1.0)) == [0.0, 2.0]
    assert motion_times([[0, 0, 0], [0, 0, 1.0]], Timing(turn_rate=0.5)) == [0.0, 2.0]
    # across the +-pi seam a turn is the short way round
    t = motion_times([[0, 0, 3.0], [0.1, 0, -3.0]], Timing(speed=1.0, turn_rate=1.0))
    assert t[1] == pytest.approx(2 * math.pi - 6.0)


def test_two_robots_far_apart_drive_at_the_same_time():
    a, b = line((1, 1), (9, 1), 0.0), line((1, 9), (9, 9), 0.0)
    starts, ends, after = timetable([drive("A", a), drive("B", b)])
    assert starts == [0.0, 0.0] and after == [[], []]
    assert ends[0] == pytest.approx(16.0) and ends[1] == pytest.approx(16.0)


def test_crossing_robots_are_synchronised_one_waits_for_the_other_to_pass():
    a = line((0, 5), (10, 5), 0.0)  # A drives east through (5, 5) at t = 10 s
    b = line((5, 0), (5, 10), math.pi / 2)  # B drives north through the same spot
    assert min_gap_in_time([a, b], [0.0, 0.0])  # started together they would meet (the claim is real)
    starts, ends, after = timetable([drive("A", a), drive("B", b)])
    assert starts[0] == 0.0
    assert 0.0 < starts[1] < ends[0]  # B waits, but not until A has gone: they drive at the same time
    assert not min_gap_in_time([a, b], starts)  # and never touch
    # one action at a time: B after A
    s, e, aft = timetable([drive("A", a), drive("B", b)], parallel=False)
    assert s[1] == pytest.approx(e[0]) and aft == [[], [0]]


def test_a_robot_does_one_thing_at_a_time_and_interfering_actions_stay_ordered():
    a, b = line((1, 1), (9, 1), 0.0), line((1, 9), (9, 9), 0.0)
    same = timetable([drive("A", a), drive("A", line((9, 1), (1, 1), 0.0))])
    assert same[0][1] == pytest.approx(same[1][0]) and same[2] == [[], [0]]
    x, y = drive("A", a), drive("B", b)
    x.writes = frozenset({("clear", "door")})
    y.reads = frozenset({("clear", "door")})
    s, e, aft = timetable([x, y])
    assert s[1] == pytest.approx(e[0]) and aft == [[], [0]]


def test_a_bases_take_where_an_arm_reaches_waits_for_the_arms_motion():
    """To an arm, what a mobile base holds is a prism at every height: a base taking an object
    under the arm's sweep changes what the arm must avoid, though nothing moves (a probe's
    arm-and-base plan got a parallel schedule the validator rejected: the arm's link through the
    object the base had just taken). The take stays ordered with an arm motion whose sweep meets
    the base holding the object where it stands, and only with such a one."""
    from asymov_ompl.plan.schedule import _Step

    def arm_motion():  # one swept sphere, 5 cm across, 10 cm above (0.5, 0)
        return _Step("P", frozenset(), frozenset(), None, None, 2.0, spheres=np.array([[[0.5, 0.0, 0.1, 0.05]]]))

    def take(x):  # the base holding a 0.3 m box where it stands
        fp = Footprint({"body": (Shape("box", (0.3, 0.3, 0.2)),)})
        return _Step("F", frozenset(), frozenset(), None, None, 1.0, prism=(fp, np.array([[x, 0.0, 0.0]])))

    for steps, wait in (([arm_motion(), take(0.5)], True), ([arm_motion(), take(2.0)], False),
                        ([take(0.5), arm_motion()], True)):
        starts, ends, after = timetable(steps)
        assert (after[1] == [0]) == wait, (steps[1].robot, after)
        assert (starts[1] == pytest.approx(ends[0])) if wait else starts[1] == 0.0


@pytest.fixture(scope="module")
def two(ghtp3_two_json):
    return json.loads(ghtp3_two_json.read_text())


def test_two_fork_lifts_work_at_the_same_time_on_ghtp3(two):
    """GHTP-3 (1) with two fork-lifts: the schedule overlaps their work, and respects its order."""
    plan, sched = two["plan"], two["schedule"]
    assert two["format"] == "asymov-plan/2" and sched["parallel"]
    assert sched["sequential"] == pytest.approx(sum(s["t_end"] - s["t_start"] for s in plan), abs=1e-6)
    assert sched["makespan"] == pytest.approx(max(s["t_end"] for s in plan), abs=1e-9)
    assert sched["makespan"] < 0.9 * sched["sequential"]
    overlapping = [(i, j) for i, a in enumerate(plan) for j, b in enumerate(plan[i + 1:], i + 1)
                   if a["robot"] != b["robot"] and b["t_start"] < a["t_end"] and a["t_start"] < b["t_end"]]
    assert overlapping  # the two robots act at the same time
    for j, s in enumerate(plan):
        assert all(i < j and plan[i]["t_end"] <= s["t_start"] + 1e-9 for i in s["after"])
        for i in range(j):  # one robot, one action at a time
            if plan[i]["robot"] == s["robot"]:
                assert plan[i]["t_end"] <= s["t_start"] + 1e-9
        m = s["motion"]
        if m:
            assert m["robot"].split("-")[0] == s["robot"]
            assert (m["times"][0], m["times"][-1]) == (s["t_start"], s["t_end"])
            p, ts = np.asarray(m["path"]), np.asarray(m["times"])
            d = np.hypot(*np.diff(p[:, :2], axis=0).T)
            assert (d <= 0.5 * np.diff(ts) + 1e-6).all()  # the scene's default speed
        else:
            assert s["t_end"] - s["t_start"] == pytest.approx(1.0)


def test_a_schedule_the_validator_rejects_falls_back_to_one_action_at_a_time(monkeypatch, tmp_path):
    """Whatever goes wrong in the scheduler, the plan printed is valid: a parallel schedule the
    validator rejects is replaced by the plan run one action at a time, and the document says why."""
    from asymov_ompl import planning
    from asymov_ompl.plan import schedule
    from support import DOMAIN, PROBLEM, SCENE1

    real = schedule.schedule_plan

    def broken(doc, task, scene, parallel=True):  # a scheduler bug: everything at once
        out = real(doc, task, scene, parallel)
        if parallel:
            for step in doc["plan"]:
                shift = step["t_start"]
                step["t_start"], step["t_end"] = 0.0, step["t_end"] - shift
                if step["motion"]:
                    step["motion"]["times"] = [t - shift for t in step["motion"]["times"]]
        return out

    monkeypatch.setattr(planning, "schedule_plan", broken)
    run = planning.run_plan(DOMAIN, PROBLEM, SCENE1, planning.PlanOptions(seed=1, roadmap_cache=str(tmp_path)))
    assert run.solved and run.validation.valid
    sched = run.document["schedule"]
    assert sched["parallel"] is False and "the parallel schedule failed validation" in sched["note"]
    assert sched["makespan"] == pytest.approx(sched["sequential"])


def test_the_relay_hands_each_disk_over_the_counter_and_both_robots_work_at_once(tmp_path):
    """domains/relay: neither robot can do it alone (domains/relay/README.md); every disk is put
    on the counter by R1 and taken from it by R2, the two robots' work overlaps, the validator
    (replaying the schedule in time) accepts."""
    from support import ROOT, asymov

    relay = ROOT / "domains" / "relay"
    files = [relay / "domain.pddl", relay / "problem.pddl", relay / "scene.yaml"]
    out = tmp_path / "relay.json"
    r = asymov("plan", *files, "--seed", 1, "--json", out, "--roadmap-cache", tmp_path / "cache", timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    doc = json.loads(out.read_text())
    plan = doc["plan"]
    assert {s["robot"] for s in plan} == {"R1", "R2"}
    for disk in ("D1", "D2"):
        touch = [(s["action"], s["robot"], s["args"][-1]) for s in plan
                 if s["action"] in ("TAKE", "PUT") and disk in s["args"]]
        assert ("PUT", "R1", "counter") in touch and ("TAKE", "R2", "counter") in touch
        assert touch.index(("PUT", "R1", "counter")) < touch.index(("TAKE", "R2", "counter"))
    sched = doc["schedule"]
    assert sched["parallel"] and sched["makespan"] < 0.8 * sched["sequential"]
    assert "; schedule: makespan" in r.stdout and "with 2 robots" in r.stdout
    v = asymov("validate", *files, out, timeout=300)
    assert v.returncode == 0 and v.stdout.startswith("valid"), v.stdout + v.stderr
