"""The articulated body (geometry/articulated.py) and its IK (geometry/ik.py), on the Panda.

Why the Panda rather than the UR5:
- It has 7 joints, so a pose has a continuum of IK solutions. "Several distinct solutions" and a
  validity filter then mean something beyond the UR5's eight analytic branches.
- Its SRDF (from MoveIt's setup assistant) is complete: 35 disabled pairs (adjacent, never,
  default) and a "default" posture. The UR5's lists 10 pairs and no posture.
- Its gripper has a TCP frame between the fingers to hang a grasped object on, and locked finger
  joints (one a mimic) that exercise the locking.
The UR5 is loaded once, to show the other family of robots works too.
"""
import itertools
import os

import coal
import numpy as np
import pinocchio as pin
import pytest

from asymov_ompl.errors import InputError
from asymov_ompl.geometry import ik
from asymov_ompl.geometry.articulated import as_transform, load_articulated
from asymov_ompl.scene.robot_files import ROBOTS, robots_dir

# The neutral posture leaned fully forward at the shoulder (joint 2 at its upper limit) folds
# the wrist and the hand into the base.
FOLDED_INTO_BASE = np.array([0.0, 1.7628, 0.0, -2.35619, 0.0, 1.5707, 0.785398])


def box(size, at):
    return coal.CollisionObject(coal.Box(*size), coal.Transform3s(np.eye(3), np.asarray(at, dtype=float)))


def translation(x, y, z):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


@pytest.fixture(scope="module")
def panda():
    return load_articulated("panda")


# -- the body ----------------------------------------------------------------------------------

def test_panda_loads_seven_arm_joints_with_the_urdf_limits(panda):
    assert panda.dim == 7
    assert panda.joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    low, high = panda.limits
    np.testing.assert_allclose(low, [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
    np.testing.assert_allclose(high, [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
    assert panda.ee_frame == "panda_hand_tcp" and panda.self_pairs_source == "srdf"
    np.testing.assert_allclose(panda.neutral, [0, -0.785398, 0, -2.35619, 0, 1.5707, 0.785398])  # SRDF "default"
    assert panda.within_limits(panda.neutral)


def test_fk_of_the_neutral_configuration_is_pinocchios_own_on_the_full_model(panda):
    """Locking the fingers (open, the mimic one following) and reducing the model change nothing
    of the end-effector; a base pose moves it rigidly."""
    urdf = str(robots_dir() / ROBOTS["panda"].urdf)
    full = pin.buildModelFromUrdf(urdf)
    data = full.createData()
    q = np.concatenate([panda.neutral, [0.04, 0.04]])
    pin.framesForwardKinematics(full, data, q)
    expected = data.oMf[full.getFrameId("panda_hand_tcp")].homogeneous
    np.testing.assert_allclose(panda.ee_pose(panda.neutral), expected, atol=1e-12)

    base = [0.4, -0.3, 0.75, 0.1, -0.2, 1.2]
    moved = load_articulated("panda", base=base)
    np.testing.assert_allclose(moved.ee_pose(moved.neutral), as_transform(base) @ expected, atol=1e-12)
    link0 = next(p for p in moved.placed(moved.neutral) if p.link == "panda_link0")
    np.testing.assert_allclose(link0.obj.getTranslation(), base[:3], atol=1e-12)


def test_joints_left_out_are_locked_at_the_given_values(panda):
    six = load_articulated("panda", joints=[f"panda_joint{i}" for i in range(1, 7)],
                           fixed={"panda_joint7": 0.3, "panda_finger_joint1": 0.01})
    assert six.dim == 6 and six.joint_names[-1] == "panda_joint6"
    q7 = np.append(panda.neutral[:6], 0.3)
    np.testing.assert_allclose(six.ee_pose(panda.neutral[:6]), panda.ee_pose(q7), atol=1e-12)
    finger = next(p for p in six.placed(six.neutral) if p.name == "panda_leftfinger_3")
    hand = six.frame_pose(six.neutral, "panda_hand")
    # the mimic finger follows: both fingers 0.01 m from the hand's axis (tips at +-7.58 mm more)
    np.testing.assert_allclose(np.linalg.inv(hand)[:3, :3] @ (finger.obj.getTranslation() - hand[:3, 3]),
                               [0.0, 0.01 + 7.58e-3, 0.0584 + 45.25e-3], atol=1e-9)
    right = next(p for p in six.placed(six.neutral) if p.name == "panda_rightfinger_3")
    np.testing.assert_allclose(np.linalg.inv(hand)[:3, :3] @ (right.obj.getTranslation() - hand[:3, 3]),
                               [0.0, -0.01 - 7.58e-3, 0.0584 + 45.25e-3], atol=1e-9)


def test_placed_gives_every_link_geometry_at_its_world_pose(panda):
    q = panda.random_configurations(np.random.default_rng(3), 1)[0]
    placed = panda.placed(q)
    assert {p.link for p in placed} >= {f"panda_link{i}" for i in range(8)} | {"panda_hand", "panda_leftfinger"}
    hand = next(p for p in placed if p.link == "panda_hand")
    np.testing.assert_allclose(hand.obj.getTranslation(), panda.frame_pose(q, "panda_hand")[:3, 3], atol=1e-12)


def test_self_collision_pairs_leave_out_adjacent_rigid_and_srdf_disabled_links(panda):
    links = {g.name: panda.model.frames[g.parentFrame].name for g in panda.geometry.geometryObjects}
    pairs = {frozenset((links[a], links[b])) for a, b in panda.self_pairs}
    for i in range(7):
        assert frozenset((f"panda_link{i}", f"panda_link{i + 1}")) not in pairs  # adjacent
    assert frozenset(("panda_hand", "panda_leftfinger")) not in pairs  # one rigid body, fingers locked
    assert frozenset(("panda_link3", "panda_link5")) not in pairs  # SRDF "Never"
    assert frozenset(("panda_link0", "panda_hand")) in pairs and frozenset(("panda_link1", "panda_link6")) in pairs


def test_a_configuration_folded_into_the_base_self_collides_and_the_neutral_one_does_not(panda):
    assert not panda.self_collides(panda.neutral)
    assert panda.self_collides(FOLDED_INTO_BASE)
    assert ("panda_link0_0", "panda_hand_0") in panda.collisions(FOLDED_INTO_BASE)


def test_without_an_srdf_the_disabled_pairs_are_sampled_and_give_the_same_verdicts(panda):
    sampled = load_articulated("panda", srdf=None, samples=1000)
    assert sampled.self_pairs_source == "sampled" and sampled.srdf is None
    assert 0 < len(sampled.self_pairs) < 91  # of all 17*16/2 - rigid pairs
    links = {g.name: sampled.model.frames[g.parentFrame].name for g in sampled.geometry.geometryObjects}
    pairs = {frozenset((links[a], links[b])) for a, b in sampled.self_pairs}
    assert not any(frozenset((f"panda_link{i}", f"panda_link{i + 1}")) in pairs for i in range(7))
    assert not sampled.self_collides(panda.neutral)
    assert sampled.self_collides(FOLDED_INTO_BASE)
    # without an SRDF the reference posture is 0 clipped into the limits, and there the hand is
    # folded onto link5: MoveIt's "default" rule would have disabled a real collision
    zero = sampled.neutral
    np.testing.assert_allclose(zero, np.zeros(7).clip(*sampled.limits))
    assert sampled.self_collides(zero) and panda.self_collides(zero)
    assert any("link5" in a and "finger" in b for a, b in sampled.collisions(zero))


def test_a_box_around_the_end_effector_collides_and_moved_away_does_not(panda):
    q = panda.neutral
    at = panda.ee_pose(q)[:3, 3]
    assert panda.collides(q, [box((0.1, 0.1, 0.1), at)])
    assert not panda.collides(q, [box((0.1, 0.1, 0.1), at + [1.2, 0.5, 0.0])])
    # the (geometry, transform) form, and what is hit
    hits = panda.collisions(q, [(coal.Box(0.1, 0.1, 0.1), translation(*at))])
    assert hits and all(b == "obstacle_0" for _, b in hits)
    assert {a.split("_")[1] for a, _ in hits} <= {"leftfinger", "rightfinger", "hand"}


def test_a_grasped_cylinder_moves_with_the_end_effector_and_hits_what_the_bare_arm_misses(panda):
    # top grasp: the cylinder's axis along the gripper's z (down at neutral), 16 cm below the TCP
    T_ee_obj = translation(0.0, 0.0, 0.06)
    holding = panda.with_grasped(coal.Cylinder(0.03, 0.2), T_ee_obj)
    assert holding.grasped == ("grasped",) and panda.grasped == ()
    rng = np.random.default_rng(0)
    for q in [holding.neutral, *holding.random_configurations(rng, 3)]:
        obj = next(p for p in holding.placed(q) if p.name == "grasped")
        T = holding.ee_pose(q) @ T_ee_obj
        np.testing.assert_allclose(obj.obj.getTranslation(), T[:3, 3], atol=1e-12)
        np.testing.assert_allclose(obj.obj.getRotation(), T[:3, :3], atol=1e-12)
    q = holding.neutral
    below = holding.ee_pose(q)[:3, 3] - [0.0, 0.0, 0.14]  # under the fingertips, above the cylinder's end
    plate = [box((0.1, 0.1, 0.02), below)]
    assert not panda.collides(q, plate)
    assert holding.collides(q, plate)
    assert holding.collisions(q, plate) == [("grasped", "obstacle_0")]
    assert not holding.self_collides(q)  # the hand holding it is not a collision


def test_ur5_loads_too():
    ur5 = load_articulated("ur5")
    assert ur5.dim == 6 and ur5.ee_frame == "tool0" and ur5.self_pairs_source == "srdf"
    assert not ur5.self_collides(ur5.neutral)


# -- inverse kinematics ------------------------------------------------------------------------

@pytest.fixture(scope="module")
def reachable(panda):
    """End-effector poses of random configurations: reachable by construction."""
    return [panda.ee_pose(q) for q in panda.random_configurations(np.random.default_rng(42), 5)]


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_ik_reaches_reachable_targets_within_tolerance_and_limits(panda, reachable, seed):
    rng = np.random.default_rng(seed)
    for T in reachable:
        q = ik.solution(panda, T, rng)
        assert q is not None
        pos, rot = ik.pose_error(panda, q, T)
        assert pos < 1e-4 and rot < 1e-3
        assert panda.within_limits(q)


def test_ik_gives_several_distinct_solutions_reproducibly(panda, reachable):
    sols = ik.solutions(panda, reachable[0], np.random.default_rng(7), n=4, min_distance=0.1)
    assert len(sols) == 4
    for a, b in itertools.combinations(sols, 2):
        assert np.linalg.norm(a - b) > 0.1
    for q in sols:
        assert panda.within_limits(q) and max(ik.pose_error(panda, q, reachable[0])) < 1e-4
    again = ik.solutions(panda, reachable[0], np.random.default_rng(7), n=4, min_distance=0.1)
    assert all(np.array_equal(a, b) for a, b in zip(sols, again)) and len(again) == len(sols)


def test_ik_returns_nothing_for_a_target_3_m_away(panda):
    far = translation(3.0, 0.0, 0.5)
    assert ik.solutions(panda, far, np.random.default_rng(0), n=2, attempts=10) == []
    assert ik.solution(panda, far, np.random.default_rng(0), attempts=5) is None


def test_ik_of_a_top_grasp_family_picks_any_angle_about_the_vertical(panda):
    """Gripper pointing down over a point, free to turn about the vertical: solutions reach the
    point with z down at different angles, and a validity filter keeps only free ones."""
    down = np.diag([1.0, -1.0, -1.0, 1.0])
    down[:3, 3] = (0.5, 0.2, 0.3)
    family = ik.Target(down, axis=[0.0, 0.0, 1.0])
    table = [box((0.6, 0.6, 0.02), (0.5, 0.2, 0.18))]
    sols = ik.solutions(panda, family, np.random.default_rng(1), n=3,
                        valid=lambda q: not panda.collides(q, table))
    assert len(sols) == 3
    yaws = []
    for q in sols:
        T = panda.ee_pose(q)
        np.testing.assert_allclose(T[:3, 3], down[:3, 3], atol=1e-4)
        np.testing.assert_allclose(T[:3, 2], [0.0, 0.0, -1.0], atol=1e-3)
        assert not panda.collides(q, table)
        yaws.append(np.arctan2(T[1, 0], T[0, 0]))
    assert max(yaws) - min(yaws) > 1e-2  # not all the family's base pose
    # the exact pose is also reachable, and nearest() of a member is itself
    member = family.member(0.7)
    np.testing.assert_allclose(family.nearest(member), member, atol=1e-12)


# -- bad inputs --------------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, named", [
    (dict(robot="pandaa"), ["'pandaa'", "panda", "ur5", ".urdf"]),
    (dict(robot="panda", joints=["panda_joint1", "panda_joint9"]), ["'panda_joint9'", "panda_joint7"]),
    (dict(robot="panda", ee="gripper_tip"), ["'gripper_tip'", "panda_hand_tcp"]),
    (dict(robot="panda", joints=["panda_finger_joint2"]), ["mimics", "panda_finger_joint1"]),
    (dict(robot="panda", fixed={"elbow": 0.0}), ["'elbow'"]),
    (dict(robot="panda", srdf="/nonexistent/panda.srdf"), ["/nonexistent/panda.srdf", "SRDF"]),
    (dict(robot="/nonexistent/arm.urdf"), ["/nonexistent/arm.urdf", "URDF"]),
    (dict(robot="panda", base=[1.0, 2.0]), ["4x4", "roll"]),
])
def test_bad_inputs_are_input_errors_naming_what_was_expected(kwargs, named):
    robot = kwargs.pop("robot")
    with pytest.raises(InputError) as e:
        load_articulated(robot, **kwargs)
    for word in named:
        assert word in str(e.value)
    assert "expected" in str(e.value)


def test_a_missing_mesh_is_an_input_error_naming_it(tmp_path):
    urdf = robots_dir() / ROBOTS["panda"].urdf
    broken = tmp_path / "panda.urdf"
    broken.write_text(urdf.read_text().replace("collision/link3.stl", "collision/link3_gone.stl"))
    with pytest.raises(InputError) as e:
        load_articulated(broken, ee="panda_hand_tcp")
    assert "link3_gone.stl" in str(e.value) and str(broken) in str(e.value)


def test_an_unknown_frame_after_loading_and_a_bad_grasp_are_input_errors(panda):
    with pytest.raises(InputError, match="'nowhere'"):
        panda.frame_pose(panda.neutral, "nowhere")
    with pytest.raises(InputError, match="coal geometry"):
        panda.with_grasped("cylinder", np.eye(4))
    with pytest.raises(InputError, match="'panda_link99'"):
        panda.with_grasped(coal.Sphere(0.02), np.eye(4), touch_links=["panda_link99"])
    assert os.fspath(panda.urdf).endswith("panda.urdf")
