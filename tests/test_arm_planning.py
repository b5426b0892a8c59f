"""Arms in scenes (issue 11): scene format 2, the arm's roadmap checks, top grasps, arm-hanoi end
to end. The arm body itself (URDF, FK, IK) is tests/test_articulated.py."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from asymov_ompl.errors import InputError
from asymov_ompl.geometry.arm_body import (ArmChecks, ee_object_transform, holding, is_top_grasp, joint_reach,
                                           load_arm, pose_matrix, solid, top_grasps)
from asymov_ompl.roadmaps.spaces import JointSpace, make_space
from asymov_ompl.scene.loader import load_scene
from asymov_ompl.scene.model import Pose, Shape

ROOT = Path(__file__).resolve().parent.parent
ARM = ROOT / "domains" / "arm-hanoi"
SCENE = ARM / "scene.yaml"


@pytest.fixture(scope="module")
def scene():
    return load_scene(SCENE)


@pytest.fixture(scope="module")
def body(scene):
    return load_arm(scene, scene.robots[0])


def _variant(tmp_path: Path, old: str, new: str) -> Path:
    text = SCENE.read_text()
    assert old in text, old
    p = tmp_path / "scene.yaml"
    p.write_text(text.replace(old, new, 1))
    return p


# --- scene format 2 --------------------------------------------------------------------------

def test_the_arm_scene_loads_with_its_files_joints_limits_and_locked_fingers(scene):
    r = scene.robots[0]
    assert r.arm is not None and r.space == "joints" and r.footprint == ()
    assert r.arm.urdf.is_file() and r.arm.srdf is not None and r.arm.srdf.is_file()
    assert r.arm.joints == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert r.arm.lower[3] == pytest.approx(-3.0718) and r.arm.upper[3] == pytest.approx(-0.0698)
    assert dict(r.arm.fixed) == {"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04}
    assert r.start_config() == r.start_q and len(r.start_q) == 7
    assert scene.placement("stack-1-2").pose.z == pytest.approx(0.015 + 0.045)
    assert scene.grasps[0].kind == "top" and scene.grasps[0].height == pytest.approx(0.015)


@pytest.mark.parametrize("old, new, key, words", [
    ("version: 2", "version: 1", "obstacles[0].pose.z", "needs 'version: 2'"),
    ("example-robot-data: panda", "urdf: missing.urdf", "robots[0].arm.urdf", "does not exist"),
    ("base: {x: 0.0, y: 0.0, z: 0.0}", "base: {x: 0.0, y: 0.0, z: 0.0}\n      joints: [panda_joint1, elbow]",
     "robots[0].arm.joints[1]", "unknown joint 'elbow'"),
    ("base: {x: 0.0, y: 0.0, z: 0.0}", "base: {x: 0.0, y: 0.0, z: 0.0}\n      ee: gripper_tip",
     "robots[0].arm.ee", "unknown end-effector frame 'gripper_tip'"),
    ("q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]", "q: [0.0, -0.785, 0.0]", "robots[0].start.q",
     "expected 7 joint values"),
    ("q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]", "q: [0.0, -0.785, 0.0, 0.5, 0.0, 1.571, 0.785]",
     "robots[0].start.q[3]", "outside the limits of joint 'panda_joint4'"),
    ("top: {height: 0.015, samples: 4}", "radial: {reach: 0.5}", "grasps[0].radial", "robot 'R' is an arm"),
    ("example-robot-data: panda", "example-robot-data: panda\n      space: se2", "robots[0].arm.space",
     "unknown key 'space'"),
    # the arm's base, not its start, is where it stands (a probe's message named the start)
    ("base: {x: 0.0, y: 0.0, z: 0.0}", "base: {x: 9.0, y: 0.0, z: 0.0}", "robots.R.arm.base",
     "(9, 0) is outside the workspace"),
    # a named pose is a base's (x, y, yaw): for an arm it crashed as a joint configuration (exit 4)
    ("grasps:", "poses:\n  - {name: park, robot: R, x: 0.0, y: 0.0, purposes: [park]}\ngrasps:", "poses[0].robot",
     "robot 'R' is an arm: a named pose is a mobile base's configuration"),
])
def test_arm_scene_mistakes_are_located_input_errors(tmp_path, old, new, key, words):
    with pytest.raises(InputError) as info:
        load_scene(_variant(tmp_path, old, new))
    e = info.value
    assert e.key == key and words in e.message and e.line is not None, str(e)


# --- the arm's roadmap checks ------------------------------------------------------------------

def test_joint_space_is_bounded_by_the_limits_and_straight(scene):
    space = make_space(scene.robots[0], scene.workspace)
    assert isinstance(space, JointSpace) and space.dim == 7
    lo, hi = np.array(scene.robots[0].arm.lower), np.array(scene.robots[0].arm.upper)
    assert space.satisfies_bounds(tuple(0.5 * (lo + hi))) and not space.satisfies_bounds(space.outside())
    a, b = 0.3 * lo + 0.7 * hi, 0.6 * lo + 0.4 * hi
    pts = space.interpolate_batch(a, b, 0.05)
    assert np.allclose(pts[0], a) and np.allclose(pts[-1], b)
    assert np.linalg.norm(np.diff(pts, axis=0), axis=1).max() <= 0.05 + 1e-12
    assert space.path_length(pts) == pytest.approx(np.linalg.norm(b - a))
    assert space.distance(a, b) == pytest.approx(np.linalg.norm(b - a))


def test_no_point_of_the_arm_moves_more_than_the_resolution_between_two_checks(scene, body):
    """The check step's argument (geometry/arm_body.py), measured: the world positions of every
    frame and of vertices of every collision geometry (the held disk's included) move at most
    `resolution` between two samples `resolution / joint_reach` apart in joint space."""
    held = holding(body, scene.object("B"), scene.grasps[0])
    resolution = 0.02
    step = resolution / joint_reach(held)
    model, geom = held.model, held.geometry
    data, gdata = model.createData(), geom.createData()
    local = []  # (geometry index, (K, 3) local points: its AABB's corners)
    for k, g in enumerate(geom.geometryObjects):
        g.geometry.computeLocalAABB()
        bb = g.geometry.aabb_local
        lo, hi = np.asarray(bb.min_), np.asarray(bb.max_)
        local.append((k, np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])))

    def points(q):
        pin.updateGeometryPlacements(model, data, geom, gdata, q)
        pin.updateFramePlacements(model, data)
        out = [np.asarray(f.translation) for f in data.oMf]
        for k, pts in local:
            M = gdata.oMg[k]
            out += list(pts @ np.asarray(M.rotation).T + np.asarray(M.translation))
        return np.array(out)

    rng = np.random.default_rng(3)
    lo, hi = held.limits
    worst = 0.0
    for _ in range(25):
        a, b = rng.uniform(lo, hi), rng.uniform(lo, hi)
        n = max(1, math.ceil(np.linalg.norm(b - a) / step))
        prev = points(a)
        for t in np.arange(1, n + 1) / n:
            cur = points(a + t * (b - a))
            worst = max(worst, float(np.linalg.norm(cur - prev, axis=1).max()))
            prev = cur
    assert 0.2 * resolution < worst <= resolution


def test_the_margin_rejects_a_configuration_near_the_table_that_the_exact_check_accepts(scene, body):
    table = [solid(sh, pose_matrix(o.pose)) for o in scene.obstacles for sh in o.shapes]
    exact, margin = ArmChecks(body, table, 0.0), ArmChecks(body, table, 0.05)
    rng = np.random.default_rng(0)
    q = np.array(scene.robots[0].start_q)
    target = body.ee_pose(q)
    target[2, 3] = 0.03  # hand 3 cm above the table top (z = 0): free, but closer than 5 cm
    from asymov_ompl.geometry.ik import Target, solution
    near = solution(body, Target(target), rng, seed=q)
    assert near is not None
    assert exact.is_valid(*near) and not margin.is_valid(*near)
    target[2, 3] = -0.05  # into the table
    inside = solution(body, Target(target), rng, seed=q)
    assert inside is not None and not exact.is_valid(*inside)


def test_top_grasps_hold_the_disk_at_its_placement_and_see_the_disks_above(scene, body):
    grasp, rng = scene.grasps[0], np.random.default_rng(1)
    table = [solid(sh, pose_matrix(o.pose)) for o in scene.obstacles for sh in o.shapes]
    checks = ArmChecks(body, table, 0.01)
    for site_name in ("stack-1-1", "stack-2-3"):
        site = scene.placement(site_name)
        qs = top_grasps(body, site, grasp, rng, lambda q: checks.is_valid(*q), seed=scene.robots[0].start_q)
        assert len(qs) == grasp.samples
        for q in qs:
            assert is_top_grasp(body, q, site, grasp)
            obj = body.ee_pose(q) @ ee_object_transform(grasp)  # where the held disk's frame is
            assert np.allclose(obj[:3, 3], [site.pose.x, site.pose.y, site.pose.z], atol=1e-4)
            assert obj[2, 2] == pytest.approx(1.0, abs=1e-6)  # upright
        assert not is_top_grasp(body, qs[0], scene.placement("stack-3-3"), grasp)
    # at the bottom of stack-1 the hand is among the disks stacked above: the context says so
    others = [(o.name, o.shapes, scene.placement(o.initial).pose) for o in scene.objects]
    bottom = top_grasps(body, scene.placement("stack-1-1"), grasp, rng, lambda q: checks.is_valid(*q),
                        seed=scene.robots[0].start_q)
    assert checks.part_hits(bottom[:1], others)["body"] >= {"M"}
    top = top_grasps(body, scene.placement("stack-1-3"), grasp, rng, lambda q: checks.is_valid(*q),
                     seed=scene.robots[0].start_q)
    assert not checks.part_hits(top, [o for o in others if o[0] != "S"])["body"]


# --- arm-hanoi end to end --------------------------------------------------------------------

@pytest.fixture(scope="module")
def arm_plan(tmp_path_factory):
    from asymov_ompl.planning import PlanOptions, run_plan
    import json
    out = tmp_path_factory.mktemp("arm") / "plan.json"
    run = run_plan(ARM / "domain.pddl", ARM / "problem.pddl", SCENE,
                   PlanOptions(seed=1, roadmap_cache=None, time_limit_s=900.0))  # no time is asserted
    out.write_text(json.dumps(run.document))
    return run, out


def test_arm_hanoi_is_solved_optimally_and_the_validator_accepts_it(arm_plan):
    import json
    from asymov_ompl.checker.validate import validate_files
    run, out = arm_plan
    doc = json.loads(out.read_text())
    assert doc["solved"] and len(doc["plan"]) == 28
    motions = [s["motion"] for s in doc["plan"] if s["motion"]]
    assert len(motions) == 14 and all(len(q) == 7 for m in motions for q in m["path"])
    report = validate_files(ARM / "domain.pddl", ARM / "problem.pddl", SCENE, out)
    assert report.valid, report.violations[:1]


@pytest.mark.parametrize("old, new, key, words", [
    ("at: [0.45, -0.3, 0.015]", "at: [0.45, -0.3, 0.005]", "objects.B.initial",
     "closer than 0.01 m (half the transfer resolution"),
    ("q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]", "q: [0.0, 1.7, 0.0, -0.5, 0.0, 1.571, 0.785]",
     "robots.R.start", "start configuration of arm R is in collision"),
])
def test_an_arm_scene_that_cannot_start_is_bad_input_before_any_roadmap(tmp_path, old, new, key, words):
    """Checked before the roadmaps are grown: an object the arm could not put back (too close to
    the table for the margin), an arm folded into the table."""
    from asymov_ompl.roadmaps.roadmap_set import RoadmapSet
    from asymov_ompl.symbolic.task import load_task
    sc = load_scene(_variant(tmp_path, old, new))
    rs = RoadmapSet(sc, load_task(ARM / "domain.pddl", ARM / "problem.pddl", sc).vocabulary, 1, None)
    with pytest.raises(InputError) as info:
        rs.build(precompute=True)
    assert info.value.key == key and words in info.value.message and info.value.line is not None, str(info.value)
    assert not rs.roadmaps  # nothing was grown


@pytest.mark.parametrize("margin", [0.0, 0.01, 0.05])
@pytest.mark.parametrize("extra", [(), ("post", "shelf")])
def test_the_broad_phase_gives_the_pairwise_verdict_margin_included(scene, body, margin, extra):
    """The static check's broad phase (an AABB tree) must not skip a pair closer than the margin,
    with one obstacle (the table) or several: pinocchio's DynamicAABBTreeArrayCollisionManager,
    used before, answered right on its first call only once there were two (252 of 3,000
    configurations called free that collide with a post beside the table; arm-hanoi with that
    post planned a motion through it, which the validator refused)."""
    held = holding(body, scene.object("B"), scene.grasps[0])
    more = {"post": (Shape("box", (0.06, 0.06, 0.4)), Pose(0.45, -0.15, 0.0, 0.2)),
            "shelf": (Shape("box", (0.3, 0.6, 0.02)), Pose(0.5, 0.25, 0.0, 0.35))}
    world = [solid(sh, pose_matrix(o.pose)) for o in scene.obstacles for sh in o.shapes]
    world += [solid(more[name][0], pose_matrix(more[name][1])) for name in extra]
    checks = ArmChecks(held, world, margin)
    qs = held.random_configurations(np.random.default_rng(7), 3000)
    fast = np.array([checks.is_valid(*q) for q in qs])
    slow = np.array([checks.is_valid_pairwise(*q) for q in qs])
    assert 0.3 < fast.mean() < 0.95  # both verdicts occur
    assert (fast == slow).all(), f"{int((fast != slow).sum())} configurations differ"


def test_an_object_no_grasp_reaches_anywhere_is_named_before_the_search(monkeypatch, caplog):
    """A shelf over the stacks left no collision-free top grasp of a disk at any site: the run
    said only that the task planner found no plan (972 motions whose ends nothing joins). Now the
    object and its sites are named as the grasps are made."""
    import logging

    from asymov_ompl.geometry import arm_body
    from asymov_ompl.roadmaps.roadmap_set import RoadmapSet
    from asymov_ompl.symbolic.task import load_task

    sc = load_scene(ARM / "scene.yaml")
    real, calls = arm_body.top_grasps, []
    first = len(sc.placements_for("S"))  # the first object's sites: none of them gives a grasp

    def fewer(*a, **k):
        calls.append(1)
        return [] if len(calls) <= first else real(*a, **k)

    monkeypatch.setattr(arm_body, "top_grasps", fewer)
    rs = RoadmapSet(sc, load_task(ARM / "domain.pddl", ARM / "problem.pddl", sc).vocabulary, 1, None)
    with caplog.at_level(logging.WARNING):
        rs.build(precompute=False)
    named = [r.getMessage() for r in caplog.records if "has no grasp of object" in r.getMessage()]
    assert len(named) == 1 and named[0].startswith("asymov: warning: arm R has no grasp of object "), named
    assert "stack-1-1" in named[0] and "cannot exist" in named[0]


def test_an_object_wider_than_the_gripper_is_named_before_the_search(tmp_path, caplog):
    """A disk of 10 cm for a gripper that opens 8 cm: the top grasps exist, but at each of them
    the fingers overlap the disk where it stands, so no transit reaches one (a probe's run spent
    24 s to say that every grasp node is blocked by the disk). Named as the grasps are made; the
    disks that fit are not."""
    import logging

    from asymov_ompl.roadmaps.roadmap_set import RoadmapSet
    from asymov_ompl.symbolic.task import load_task

    path = _variant(tmp_path, "shape: {cylinder: {radius: 0.025, height: 0.03}}",
                    "shape: {cylinder: {radius: 0.05, height: 0.03}}")  # B
    sc = load_scene(path)
    rs = RoadmapSet(sc, load_task(ARM / "domain.pddl", ARM / "problem.pddl", sc).vocabulary, 1, None)
    with caplog.at_level(logging.WARNING):
        rs.build(precompute=False)
    named = [r.getMessage() for r in caplog.records if "overlaps" in r.getMessage()]
    assert named == ["asymov: warning: arm R: at each of its grasps of object B the arm overlaps B itself (is the "
                     "object wider than the gripper opens?); a plan that moves B cannot exist"], named


def test_an_object_no_arm_reaches_where_it_starts_is_named_before_the_search(tmp_path, caplog):
    """The stack the disks start on moved beyond the arm's reach (the other stacks within it):
    the run ended with the task planner finding no plan and the hint that larger roadmaps might
    join the motions. Each object no arm reaches where it starts is named, at its line."""
    import logging

    from asymov_ompl.roadmaps.roadmap_set import RoadmapSet
    from asymov_ompl.symbolic.task import load_task

    path = _variant(tmp_path, "{name: stack-1, at: [0.45, -0.3, 0.015]", "{name: stack-1, at: [0.9, -0.9, 0.015]")
    sc = load_scene(path)
    rs = RoadmapSet(sc, load_task(ARM / "domain.pddl", ARM / "problem.pddl", sc).vocabulary, 1, None)
    with caplog.at_level(logging.WARNING):
        rs.build(precompute=False)
    named = sorted(r.getMessage() for r in caplog.records if "where it starts" in r.getMessage())
    lines = path.read_text().splitlines()
    assert named == [f"asymov: warning: {path}:{lines.index(f'  - name: {o}') + 1}: no arm that may take object {o} "
                     f"(R) reaches it at stack-1-{k}, where it starts: a plan that moves {o} cannot exist"
                     for o, k in (("S", 3), ("M", 2), ("B", 1))], named
