"""The validator's arm (checker/arm.py): its own kinematics against pinocchio's, and its 3D replay of
hand-made plans for the Panda of domains/arm-hanoi.

The plans: R reaches S on stack-1-3 from above (start, 8 cm above the grasp, the grasp), takes it,
lifts it 15 cm, carries it 25 cm above stack-2-1, lowers it there and puts it down; every path is
piecewise linear in joint space through configurations found by the planner's IK (a test may use
planner code to make its inputs; the validator may not). The problem is arm-hanoi's with the goal
(on_top stack-2 S), which that plan reaches.

Several arms: the planner's plan of domains/arm-relay (planned once for the module), tampered with:
an arm's motion through the other arm, a take and a put at a grasp the other arm stands at, and
schedules where the two arms move at once apart, meet, or one waits where the other comes.
"""
from __future__ import annotations

import copy
import dataclasses
import json
import math
import re

import numpy as np
import pytest

from asymov_ompl.checker import arm as arm3d
from asymov_ompl.checker.validate import load_inputs, validate_plan
from asymov_ompl.scene.loader import load_scene
from asymov_ompl.scene.model import Pose

from support import ROOT

HANOI = ROOT / "domains" / "arm-hanoi"
GHTP = ROOT / "domains" / "ghtp3"
STEP = 0.05  # rad between path states


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    """(scene, inputs, configurations by name) for the hand-made plans."""
    from asymov_ompl.geometry import ik
    from asymov_ompl.geometry.articulated import load_articulated

    scene = load_scene(HANOI / "scene.yaml")
    robot = scene.robots[0]
    tmp = tmp_path_factory.mktemp("arm")
    domain = HANOI / "domain.pddl" if (HANOI / "domain.pddl").is_file() else GHTP / "domain.pddl"
    if (HANOI / "problem.pddl").is_file():
        text = (HANOI / "problem.pddl").read_text()
    else:
        text = (GHTP / "problem.pddl").read_text().replace("R - robot", f"{robot.pddl_name} - robot")
    text, count = re.subn(r"\(:goal .*\)\)\s*$", "(:goal (and (on_top stack-2 S))))\n", text, flags=re.S)
    assert count == 1
    (tmp / "problem.pddl").write_text(text)
    inputs = load_inputs(domain, tmp / "problem.pddl", scene)

    arm, b = robot.arm, robot.arm.base
    body = load_articulated(arm.robot, joints=arm.joints, fixed=dict(arm.fixed), base=[b.x, b.y, b.z, 0, 0, b.yaw],
                            ee=arm.ee)

    def top(site: str, seed, above: float = 0.0) -> np.ndarray:
        s = scene.placement(site)
        T = np.eye(4)
        T[:3, :3] = np.diag([1.0, -1.0, -1.0])  # z down
        T[:3, 3] = [s.pose.x, s.pose.y, s.pose.z + scene.grasp(robot.name, "S").height + above]
        q = ik.solution(body, ik.Target(T, axis=[0, 0, 1]), np.random.default_rng(0), seed=seed,
                        pos_tol=1e-9, rot_tol=1e-9)
        assert q is not None
        return q

    q = {"start": np.array(robot.start_q)}
    q["grasp1"] = top("stack-1-3", q["start"])
    q["pre1"] = top("stack-1-3", q["grasp1"], 0.08)
    q["up1"] = top("stack-1-3", q["grasp1"], 0.15)
    q["up2"] = top("stack-2-1", q["up1"], 0.25)
    q["grasp2"] = top("stack-2-1", q["up2"])
    q["low2"] = top("stack-2-1", q["grasp2"], -0.016)  # S's bottom 1 mm into the table, the fingers above it
    return scene, inputs, q


def line(*qs) -> list[list[float]]:
    """Straight in joint space through qs, at most STEP rad a joint between states."""
    out = [list(map(float, qs[0]))]
    for a, b in zip(qs, qs[1:]):
        n = max(1, math.ceil(float(np.abs(b - a).max()) / STEP))
        out += [list(map(float, a + (b - a) * k / n)) for k in range(1, n + 1)]
    return out


def plan(world, transit=None, transfer=None):
    _, inputs, q = world
    r = inputs.scene.robots[0].pddl_name.upper()
    rs = f"{r}-S"
    take = [rs, f"P-{r}-S-TA-TI-STACK-1-3", r, f"P-{r}-TI-TA-S-STACK-1-3", "S", "P-S-PL-STACK-1-3", "stack-1", "M",
            "h3", "h2"]
    put = [rs, f"P-{r}-S-TA-TI-STACK-2-1", r, f"P-{r}-TI-TA-S-STACK-2-1", "S", "P-S-PL-STACK-2-1", "stack-2",
           "floor-2", "h0", "h1"]
    return {"solved": True, "plan": [
        {"action": "TRANSIT", "args": [r, f"P-{r}-TI-START", f"P-{r}-TI-TA-S-STACK-1-3"],
         "motion": {"robot": r, "roadmap": "TI", "path": transit or line(q["start"], q["pre1"], q["grasp1"])}},
        {"action": "TAKE_FROM", "args": take, "motion": None},
        {"action": "TRANSFER", "args": [rs, f"P-{r}-S-TA-TI-STACK-1-3", f"P-{r}-S-TA-TI-STACK-2-1", r, "S",
                                        "P-S-PL-STACK-2-1", "stack-2", "floor-2", "h0", "h1"],
         "motion": {"robot": rs, "roadmap": "TA",
                    "path": transfer or line(q["grasp1"], q["up1"], q["up2"], q["grasp2"])}},
        {"action": "STACK_ON", "args": put, "motion": None},
    ]}


def check(world, doc):
    return validate_plan(doc, world[1])


def first(report):
    assert not report.valid and len(report.violations) == 1, report
    return report.violations[0]


# --- kinematics ------------------------------------------------------------------------------------

def test_forward_kinematics_equals_pinocchios(world):
    import pinocchio as pin

    scene = world[0]
    arm = dataclasses.replace(scene.robots[0].arm, base=Pose(0.1, -0.2, 0.7, 0.3))  # a base off the origin
    model = arm3d.arm_model(arm, "R")
    pm = pin.buildModelFromUrdf(str(arm.urdf))
    data = pm.createData()
    B = arm3d.pose_matrix(arm.base)
    fixed = dict(arm.fixed)
    rng = np.random.default_rng(3)
    frames = [f.name for f in pm.frames if f.type == pin.FrameType.BODY]
    assert {"panda_link0", "panda_link7", "panda_hand", "panda_leftfinger", "panda_hand_tcp"} <= set(frames)
    for q in rng.uniform(model.lower, model.upper, size=(5, len(arm.joints))):
        full = pin.neutral(pm)
        for j in range(1, pm.njoints):
            n = pm.names[j]
            full[pm.idx_qs[j]] = q[arm.joints.index(n)] if n in arm.joints else fixed[n]
        pin.framesForwardKinematics(pm, data, full)
        mine = model.link_poses(q)
        for f in frames:
            want = B @ data.oMf[pm.getFrameId(f)].homogeneous
            assert np.abs(mine[f][0] - want).max() < 1e-9, f
        assert np.abs(model.ee_pose(q) - B @ data.oMf[pm.getFrameId(arm.ee)].homogeneous).max() < 1e-9


def test_sampling_bound_covers_the_motion(world):
    """Between two consecutive samples no vertex of any mesh moves more than the bound
    sum_i R_i |dq_i|, nor more than the resolution: the bound holds on the Panda's real geometry."""
    scene, _, q = world
    model = arm3d.arm_model(scene.robots[0].arm, "R")

    def moves(qs):  # the bound and the largest vertex displacement, per step of qs
        poses = model.link_poses(qs)
        worst = np.zeros(len(qs) - 1)
        for g in model.geoms:
            if hasattr(g.shape, "vertices"):
                v = np.array(g.shape.vertices())
                P = poses[g.link] @ g.local
                w = np.einsum("nij,vj->nvi", P[:, :3, :3], v) + P[:, None, :3, 3]
                worst = np.maximum(worst, np.linalg.norm(np.diff(w, axis=0), axis=2).max(axis=1))
        return np.abs(np.diff(qs, axis=0)) @ model.radius, worst

    path = np.array(line(q["start"], q["up2"], q["grasp1"]))
    qs, _ = model.samples(path, len(path) - 1, 0.01)
    bound, worst = moves(qs)
    assert np.all(worst <= bound + 1e-12) and bound.max() <= 0.01 + 1e-12
    assert worst.max() > 0.001  # the vertices do move
    # the worst case of the triangle inequality: the arm stretched out, turning about joint 1
    stretched = np.clip(np.zeros(7), model.lower, model.upper)
    stretched[1] = math.pi / 2
    bound, worst = moves(np.array([stretched, stretched + [0.25, 0, 0, 0, 0, 0, 0]]))
    assert 0.6 * bound[0] < worst[0] <= bound[0]  # (the slack: joint 1 origin is 0.333 m up its own axis)


# --- the replay ----------------------------------------------------------------------------------

def test_reach_take_carry_put_is_valid(world):
    report = check(world, plan(world))
    assert report.valid, report.violations
    assert report.checked_states > 300


def test_state_beyond_a_joint_limit_is_kinematics(world):
    scene, _, q = world
    arm = scene.robots[0].arm
    beyond = q["start"].copy()
    beyond[6] = arm.upper[6] + 0.002  # panda_joint7 just past its upper limit
    doc = plan(world, transit=line(q["start"], beyond))
    v = first(check(world, doc))
    assert (v.index, v.kind) == (0, "kinematics"), v
    assert v.details["joint"] == "panda_joint7" and v.details["state"] == len(doc["plan"][0]["motion"]["path"]) - 1
    inside = beyond.copy()
    inside[6] = arm.upper[6]  # at the limit: only the endpoint is wrong
    assert first(check(world, plan(world, transit=line(q["start"], inside)))).kind == "endpoint"


def test_path_through_the_table_is_a_collision(world):
    scene, _, q = world
    down = q["start"].copy()
    down[1], down[3] = 1.7, -1.5  # leaning forward, elbow open: the hand ends 0.25 m below the table top
    assert arm3d.arm_model(scene.robots[0].arm, "R").ee_pose(down)[2, 3] < -0.2
    v = first(check(world, plan(world, transit=line(q["start"], down))))
    assert (v.index, v.kind) == (0, "collision"), v
    assert v.details["other"] == "obstacle table"
    assert re.search(r"link panda_\w+ of robot R hits obstacle table at 0\.\d+ of its path \(q=\[", v.message), v.message
    assert 0 < v.time < 1


def test_carried_object_is_checked(world):
    _, _, q = world
    v = first(check(world, plan(world, transfer=line(q["grasp1"], q["up1"], q["up2"], q["low2"]))))
    assert (v.index, v.kind) == (2, "collision"), v
    assert (v.details["part"], v.details["other"]) == ("object S carried by robot R", "obstacle table")


def test_self_collision_is_a_collision(world):
    _, _, q = world
    folded = q["start"].copy()
    folded[1], folded[3] = 0.0, -3.07  # upright, elbow folded: the fingers come down onto link1
    v = first(check(world, plan(world, transit=line(q["start"], folded))))
    assert (v.index, v.kind) == (0, "collision"), v
    for label in (v.details["part"], v.details["other"]):  # two links of the arm
        assert re.fullmatch(r"link panda_\w+ of robot R", label), label


def test_path_not_starting_at_the_arm_is_continuity(world):
    doc = plan(world)
    for s in doc["plan"][0]["motion"]["path"]:
        s[0] += 0.001
    v = first(check(world, doc))
    assert (v.index, v.kind, v.time) == (0, "continuity", 0.0)
    assert "the path starts at (q=[0.0010," in v.message and "but R is at (q=[0.0000," in v.message


def test_jump_is_continuity(world):
    doc = plan(world)
    path = doc["plan"][0]["motion"]["path"]
    del path[3:12]
    v = first(check(world, doc))
    assert (v.index, v.kind) == (0, "continuity") and "between states 2 and 3" in v.message, v


def test_end_that_is_not_a_grasp_is_endpoint(world):
    _, _, q = world
    v = first(check(world, plan(world, transit=line(q["start"], q["pre1"]))))  # 8 cm above the grasp
    assert (v.index, v.kind) == (0, "endpoint"), v
    assert "which is not a grasp of P-R-TI-TA-S-STACK-1-3" in v.message
    assert v.details["gap"] == pytest.approx(0.08, abs=1e-6) and v.details["angle"] < 1e-6


def test_put_elsewhere_than_the_grasp_is_endpoint(world):
    _, _, q = world
    doc = plan(world, transfer=line(q["grasp1"], q["up1"], q["up2"]))  # stops 25 cm above stack-2-1
    v = first(check(world, doc))
    assert (v.index, v.kind) == (2, "endpoint"), v  # the transfer does not end at a grasp of stack-2-1


def test_path_state_of_the_wrong_size_is_format(world):
    doc = plan(world)
    doc["plan"][0]["motion"]["path"][2] = [0.0, 0.0, 0.0]
    v = first(check(world, doc))
    assert (v.index, v.kind) == (0, "format") and "is not 7 finite numbers" in v.message


# --- the schedule ----------------------------------------------------------------------------------

def sequential(doc, scene, speed_factor: float = 1.0):
    """A format 2 copy of `doc`: one action after the other, each path step timed by its length
    in joint space over the arm's speed (times speed_factor)."""
    doc = copy.deepcopy(doc)
    robot = scene.robots[0]
    t = 0.0
    for j, step in enumerate(doc["plan"]):
        t0 = t
        if step.get("motion"):
            p = np.array(step["motion"]["path"])
            rel = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1) / robot.timing.speed)])
            rel *= speed_factor
            step["motion"]["times"] = (t0 + rel).tolist()
            t = t0 + float(rel[-1])
        else:
            t = t0 + robot.timing.action
        step.update(robot=robot.name, t_start=t0, t_end=t, after=[j - 1] if j else [])
    doc["format"] = "asymov-plan/2"
    doc["schedule"] = {"makespan": t}
    return doc


def test_sequential_schedule_of_an_arm_is_valid_and_too_fast_is_not(world):
    scene = world[0]
    report = check(world, sequential(plan(world), scene))
    assert report.valid, report.violations
    v = first(check(world, sequential(plan(world), scene, 0.5)))
    assert (v.index, v.kind) == (0, "schedule") and "its speed 1.0 rad/s needs" in v.message, v


# --- several arms: domains/arm-relay (A south, B north, the counter between them) --------------------

RELAY = ROOT / "domains" / "arm-relay"
RELAY_DOMAIN = ROOT / "domains" / "relay" / "domain.pddl"
# the planner's plan, seed 1, kept in tests/data/plans (a change of the search does not move the steps
# these tests edit): A brings D2 to the counter and goes back to its start (0-4), B fetches it
# from there (5-7), then A brings D1 (8-12), B puts D2 down and fetches D1 (13-17)
RELAY_PLAN = [("TRANSIT", "A"), ("TAKE", "A-D2"), ("TRANSFER", "A-D2"), ("PUT", "A-D2"), ("TRANSIT", "A"),
              ("TRANSIT", "B"), ("TAKE", "B-D2"), ("TRANSFER", "B-D2"), ("TRANSIT", "A")]


@pytest.fixture(scope="module")
def relay(arm_relay_kept_json):
    """(the plan JSON's path, its document, inputs): the kept plan of arm-relay, seed 1."""
    out = arm_relay_kept_json
    doc = json.loads(out.read_text())
    names = [(s["action"], s["args"][0]) for s in doc["plan"]]
    assert names[:len(RELAY_PLAN)] == RELAY_PLAN, names
    assert "COUNTER" in doc["plan"][4]["args"][1] and "COUNTER" in doc["plan"][5]["args"][2]
    return out, doc, load_inputs(RELAY_DOMAIN, RELAY / "problem.pddl", RELAY / "scene.yaml")


def timed(doc, inputs, starts=None):
    """A format 2 copy of `doc`: each action when the one before it in the plan ends, or at
    `starts[j]`; each path step timed on its arm's clock (joint-space length over `speed`)."""
    doc = copy.deepcopy(doc)
    end = 0.0
    for j, step in enumerate(doc["plan"]):
        robot = inputs.scene.robot(step["robot"])
        t0 = (starts or {}).get(j, end)
        if step.get("motion"):
            p = np.array(step["motion"]["path"])
            rel = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1) / robot.timing.speed)])
            step["motion"]["times"] = (t0 + rel).tolist()
            end = t0 + float(rel[-1])
        else:
            end = t0 + robot.timing.action
        step.update(t_start=t0, t_end=end, after=[])
    doc["format"] = "asymov-plan/2"
    doc["schedule"] = {"makespan": max(s["t_end"] for s in doc["plan"])}
    return doc


def test_the_kept_two_arm_plan_is_valid(relay):
    """The plan these tests tamper with is valid as it is (the planner's plan of today:
    tests/test_two_arms.py)."""
    from support import asymov

    path, doc, inputs = relay
    r = asymov("validate", RELAY_DOMAIN, RELAY / "problem.pddl", RELAY / "scene.yaml", path, timeout=120)
    assert r.returncode == 0 and r.stdout.startswith("valid: "), r.stdout + r.stderr
    report = validate_plan(timed(doc, inputs), inputs)  # and one action at a time
    assert report.valid, report.violations


def test_an_arm_reaching_into_the_other_is_a_collision(relay):
    """B goes to the counter (action 5) before A has left it (action 4): B's hand runs into A's arm."""
    _, doc, inputs = relay
    doc = copy.deepcopy(doc)
    doc["plan"][4], doc["plan"][5] = doc["plan"][5], doc["plan"][4]
    v = first(validate_plan(doc, inputs, schedule=False))
    assert (v.index, v.kind) == (4, "collision"), v
    assert v.message.startswith("action 4 (TRANSIT B P-B-TI-START P-B-TI-TA-D2-COUNTER-1): ")
    assert re.search(r": link panda_\w+ of robot B hits link panda_\w+ of robot A at 0\.\d{3} of its path \(q=\[", v.message), v
    assert 0 < v.time < 1


@pytest.mark.parametrize("index, other, at", [(3, "b", 5), (6, "a", 2)])
def test_a_take_or_a_put_touching_another_arm_is_a_collision(relay, index, other, at):
    """The replay stopped before A's put of D2 on the counter (action 3), or B's take of it from there
    (6), and the other arm moved in its replayed state to its own grasp of D2 there (the end of
    action `at`): the put (A holding D2) or the take is a collision with that arm."""
    from asymov_ompl.checker.validate import _Fail, _Replay

    _, doc, inputs = relay
    replay = _Replay(inputs, 0.01, 0.05, 0.25, 0.5)
    replay.steps = doc["plan"]
    for i in range(index):
        replay.i = i
        replay.step(doc["plan"][i])
    replay.config[other] = np.array(doc["plan"][at]["motion"]["path"][-1])
    replay.i = index
    with pytest.raises(_Fail) as failure:
        replay.step(doc["plan"][index])
    v = failure.value.violation
    me, you = ("A", "B") if other == "b" else ("B", "A")
    assert (v.index, v.kind) == (index, "collision"), v
    assert re.search(rf": link panda_\w+ of robot {me} hits link panda_\w+ of robot {you} at the grasp \(q=\[",
                     v.message), v.message


def test_two_arms_moving_at_once_far_apart_are_valid(relay):
    """A leaves its start for D1 (action 8) while B carries D2 from the counter to stack-n2 (7)."""
    _, doc, inputs = relay
    seq = timed(doc, inputs)
    both = timed(doc, inputs, {8: seq["plan"][7]["t_start"]})
    assert both["plan"][8]["t_start"] < both["plan"][7]["t_end"]  # they overlap
    report = validate_plan(both, inputs)
    assert report.valid, report.violations
    assert report.checked_states > validate_plan(seq, inputs).checked_states  # replayed in time


def test_two_arms_meeting_at_the_counter_collide(relay):
    """B leaves for the counter (action 5) half a second after A starts putting D2 down there (3):
    its hand meets A's arm while A is on its way back (4)."""
    _, doc, inputs = relay
    seq = timed(doc, inputs)
    a = seq["plan"][4]
    t5 = seq["plan"][3]["t_start"] + 0.5
    d = timed(doc, inputs, {5: t5, 6: t5 + seq["plan"][5]["t_end"] - seq["plan"][5]["t_start"]})
    v = first(validate_plan(d, inputs))
    assert (v.index, v.kind) == (5, "collision"), v
    assert v.message.startswith("action 5 (TRANSIT B P-B-TI-START P-B-TI-TA-D2-COUNTER-1) and action 4 (TRANSIT A "
                                "P-A-TI-TA-D2-COUNTER-1 P-A-TI-START): "), v.message
    assert re.search(r": link panda_\w+ of robot B hits link panda_\w+ of robot A at t=\d+\.\d{3} s, B at \(q=\[",
                     v.message), v.message
    assert a["t_start"] < v.details["t"] < a["t_end"]  # both moving
    assert v.details["other_action"] == 4


def test_an_arm_waiting_where_the_other_comes_later_collides(relay):
    """B goes to the counter first (action 5 from t=0, before A's actions 0-4 in time, none of them
    overlapping it) and waits there: A's transfer of D2 to the counter (2) runs into it. In the plan's
    order nothing collides; in time, A meets B where the sequential replay never saw it."""
    _, doc, inputs = relay
    seq = timed(doc, inputs)
    d = timed(doc, inputs, {0: seq["plan"][5]["t_end"] - seq["plan"][5]["t_start"], 5: 0.0,
                            6: seq["plan"][6]["t_start"]})
    assert d["plan"][5]["t_end"] <= d["plan"][0]["t_start"]
    v = first(validate_plan(d, inputs))
    assert (v.index, v.kind) == (2, "collision"), v
    assert v.message.startswith("action 2 (TRANSFER A-D2 ") and " and action 5 (TRANSIT B " in v.message, v.message
    assert re.search(r": (link panda_\w+ of robot A|object D2 carried by robot A) hits link panda_\w+ of robot B at t=",
                     v.message), v.message
