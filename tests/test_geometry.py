"""Planar collision checks against hand-computed answers."""
import math

import numpy as np
import pytest

from asymov_ompl.geometry.collision import ContextChecker, Footprint, StaticChecker
from asymov_ompl.geometry.shapes import shifted
from asymov_ompl.scene.model import Obstacle, Pose, Shape, Workspace

WS = Workspace(0.0, 12.0, 0.0, 8.0)
BODY = (Shape("box", (1.0, 0.6, 0.5), at=Pose(0.3, 0.0)),)  # the GHTP-3 fork-lift: x in [-0.2, 0.8]
EPS = 0.01


def cylinder(name, x, y, r):
    return Obstacle(name, (Shape("cylinder", radius=r, height=1.0),), Pose(x, y))


def checker(*obstacles, body=BODY):
    return StaticChecker(WS, list(obstacles), Footprint({"body": body}))


def rect_corners(cx, cy, yaw, lx, ly):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([(cx + c * u - s * v, cy + s * u + c * v)
                     for u, v in ((lx / 2, ly / 2), (-lx / 2, ly / 2), (-lx / 2, -ly / 2), (lx / 2, -ly / 2))])


def rect_disc_distance(corners, px, py):
    """Signed-free distance from a point to a convex polygon (0 inside)."""
    inside, d = True, math.inf
    for k in range(4):
        a, b = corners[k], corners[(k + 1) % 4]
        e, w = b - a, np.array([px, py]) - a
        t = min(1.0, max(0.0, float(w @ e) / float(e @ e)))
        d = min(d, float(np.hypot(*(w - t * e))))
        inside &= (e[0] * w[1] - e[1] * w[0]) >= 0
    return 0.0 if inside else d


def rects_overlap(p, q):
    """Separating-axis test of two convex quadrilaterals."""
    for poly in (p, q):
        for k in range(4):
            e = poly[(k + 1) % 4] - poly[k]
            n = np.array([-e[1], e[0]])
            if (p @ n).max() < (q @ n).min() or (q @ n).max() < (p @ n).min():
                return False
    return True


def test_box_against_cylinder_front_side_and_corner():
    chk = checker(cylinder("c", 5.0, 4.0, 0.3))
    front = 5.0 - 0.3 - 0.8  # robot x at which the box front touches the disc
    assert chk.is_valid(front - EPS, 4.0, 0.0)
    assert not chk.is_valid(front + EPS, 4.0, 0.0)
    side = 4.0 - 0.3 - 0.3  # robot y at which the box side touches the disc
    assert chk.is_valid(4.7, side - EPS, 0.0)
    assert not chk.is_valid(4.7, side + EPS, 0.0)
    # corner: the disc's bounding square overlaps the box, the disc itself does not (0.311 > 0.3)
    assert chk.is_valid(5.0 - 0.8 - 0.22, 4.0 - 0.3 - 0.22, 0.0)
    assert not chk.is_valid(5.0 - 0.8 - 0.2, 4.0 - 0.3 - 0.2, 0.0)  # 0.283 < 0.3


def test_border_walls():
    chk = checker()
    assert chk.is_valid(0.2 + EPS, 4.0, 0.0) and not chk.is_valid(0.2 - EPS, 4.0, 0.0)  # rear at x=0
    assert chk.is_valid(11.2 - EPS, 4.0, 0.0) and not chk.is_valid(11.2 + EPS, 4.0, 0.0)  # front at x=12
    assert chk.is_valid(6.0, 7.7 - EPS, 0.0) and not chk.is_valid(6.0, 7.7 + EPS, 0.0)  # side at y=8
    assert chk.is_valid(6.0, 7.2 - EPS, math.pi / 2) and not chk.is_valid(6.0, 7.2 + EPS, math.pi / 2)
    assert chk.is_valid(6.0, 6.0, 1.0)


def test_rotated_box_matches_analytic_answer():
    """Random configurations near a disc and a rotated box obstacle, against exact geometry
    (this also exercises the clearance grid's fast answer far from the obstacles)."""
    disc = cylinder("c", 4.0, 4.0, 0.4)
    box = Obstacle("b", (Shape("box", (1.2, 0.4, 1.0), at=Pose(0.2, 0.0, 0.3)),), Pose(8.0, 4.0, 0.5))
    chk = checker(disc, box)
    box_corners = rect_corners(*[8.0 + math.cos(0.5) * 0.2, 4.0 + math.sin(0.5) * 0.2, 0.8], 1.2, 0.4)
    rng = np.random.default_rng(3)
    n_hit = n_checked = 0
    for x, y, yaw in zip(rng.uniform(1.0, 11.0, 4000), rng.uniform(1.2, 6.8, 4000), rng.uniform(-math.pi, math.pi, 4000)):
        c, s = math.cos(yaw), math.sin(yaw)
        body = rect_corners(x + 0.3 * c, y + 0.3 * s, yaw, 1.0, 0.6)
        d = rect_disc_distance(body, 4.0, 4.0)
        if abs(d - 0.4) < 1e-6:
            continue
        expected = d > 0.4 and not rects_overlap(body, box_corners)
        assert chk.is_valid(x, y, yaw) == expected, (x, y, yaw)
        n_hit += not expected
        n_checked += 1
    assert n_hit > 200 and n_checked > 3900


def test_holding_footprint_and_bounding_radius():
    held = (Shape("cylinder", radius=0.7, height=0.15),)
    fp = Footprint.holding(BODY, held, Pose(1.6, 0.0))
    assert fp.parts["held"][0].at == Pose(1.6, 0.0)
    assert fp.bounding_radius() == pytest.approx(2.3)
    assert Footprint({"body": BODY}).bounding_radius() == pytest.approx(0.3 + math.hypot(0.5, 0.3))
    turned = shifted((Shape("box", (1.0, 0.2, 0.1), at=Pose(1.0, 0.0, 0.0)),), Pose(1.0, 1.0, math.pi / 2))
    assert (turned[0].at.x, turned[0].at.y, turned[0].at.yaw) == pytest.approx((1.0, 2.0, math.pi / 2))
    # the carried disc collides with the static world too: 0.7 m disc 1.6 m ahead, wall at x = 12
    chk = StaticChecker(WS, [], fp)
    assert chk.is_valid(12.0 - 2.3 - EPS, 4.0, 0.0) and not chk.is_valid(12.0 - 2.3 + EPS, 4.0, 0.0)


def test_context_checker_separates_body_and_held():
    fp = Footprint.holding(BODY, (Shape("cylinder", radius=0.3, height=0.15),), Pose(1.6, 0.0))
    cc = ContextChecker(fp)
    # robot at (6, 4, 0): body x in [5.8, 6.8], |y - 4| <= 0.3; held disc centred (7.6, 4), r 0.3
    small = ("S", (Shape("cylinder", radius=0.2),), Pose(7.6 + 0.5 - EPS, 4.0))  # touches held only
    big = ("B", (Shape("cylinder", radius=0.7),), Pose(6.3, 4.0 + 0.3 + 0.7 - EPS))  # touches body only
    far = ("F", (Shape("box", (0.5, 0.5, 0.5)),), Pose(1.0, 1.0))
    q = np.array([[6.0, 4.0, 0.0]])
    assert cc.part_hits(q, [small, big, far]) == {"body": {"B"}, "held": {"S"}}
    assert cc.any_hit(q, [small])
    assert not cc.any_hit(q, [far])
    # moving the robot back 2 cm separates the held disc from S; several configs = union
    q_back = np.array([[6.0 - 2 * EPS, 4.0, 0.0]])
    assert cc.part_hits(q_back, [small, big]) == {"body": {"B"}, "held": set()}
    assert cc.part_hits(np.vstack([q_back, q]), [small, big]) == {"body": {"B"}, "held": {"S"}}
    # turned by 90 degrees at y 3.1: the held disc is at (6, 4.7), B reaches it, not the body
    assert cc.part_hits(np.array([[6.0, 4.0 - 0.9, math.pi / 2]]), [big]) == {"body": set(), "held": {"B"}}
    assert cc.part_hits(np.zeros((0, 3)), [big]) == {"body": set(), "held": set()}


def test_context_checker_few_and_many_configs_agree():
    """One or two configurations are checked in plain Python, more in numpy: both give the same
    hits for random bodies and configurations (each config alone = the union's members)."""
    fp = Footprint.holding(BODY, (Shape("cylinder", radius=0.3, height=0.15),), Pose(1.6, 0.0))
    cc = ContextChecker(fp)
    rng = np.random.default_rng(3)
    others = [("C", (Shape("cylinder", radius=0.4),), Pose(6.0, 4.0)),
              ("X", (Shape("box", (0.8, 0.3, 0.5)),), Pose(7.0, 5.0, 0.7)),
              ("Y", (Shape("box", (0.3, 0.3, 0.5), at=Pose(0.4, 0.0)), Shape("cylinder", radius=0.2)), Pose(4.5, 3.0))]
    seen = set()
    for _ in range(300):
        q = np.column_stack([rng.uniform(3.5, 8.5, 3), rng.uniform(2.0, 6.0, 3), rng.uniform(-math.pi, math.pi, 3)])
        alone = [cc.part_hits(q[i:i + 1], others) for i in range(3)]
        union = {p: set().union(*(h[p] for h in alone)) for p in ("body", "held")}
        assert cc.part_hits(np.vstack([q, q]), others) == union  # 6 configs: the numpy path
        assert cc.part_hits(q[:2], others) == {p: alone[0][p] | alone[1][p] for p in union}
        assert cc.any_hit(q[:1], others) == bool(alone[0]["body"] or alone[0]["held"])
        seen |= {(p, n) for p in union for n in union[p]}
    assert len(seen) == 6  # every body hit by each part in some configuration: the test has teeth


def test_clearance_bound_is_positive_only_where_nothing_touches():
    """The bound that lets far roadmap nodes and edges skip coal: wherever some part touches some
    other body the bound is <= 0, and it is the distance to the nearest disc less the reach."""
    fp = Footprint.holding(BODY, (Shape("cylinder", radius=0.3, height=0.15),), Pose(1.6, 0.0))
    cc = ContextChecker(fp)
    others = [("C", (Shape("cylinder", radius=0.4),), Pose(6.0, 4.0)),
              ("X", (Shape("box", (0.8, 0.3, 0.5)),), Pose(7.0, 5.0, 0.7))]
    rng = np.random.default_rng(5)
    q = np.column_stack([rng.uniform(2.0, 11.0, 400), rng.uniform(1.0, 7.0, 400), rng.uniform(-math.pi, math.pi, 400)])
    b = cc.clearance_bound(q[:, :2], others)
    touching = np.array([any(cc.part_hits(q[i:i + 1], others).values()) for i in range(len(q))])
    assert touching.sum() > 20 and (b > 0).sum() > 100  # both kinds present: the test has teeth
    assert (b[touching] <= 0).all()
    reach = fp.bounding_radius()
    assert b[0] == pytest.approx(min(math.hypot(q[0, 0] - 6.0, q[0, 1] - 4.0) - 0.4,
                                     math.hypot(q[0, 0] - 7.0, q[0, 1] - 5.0) - math.hypot(0.4, 0.15)) - reach)
    assert (cc.clearance_bound(q[:3, :2], []) == np.inf).all()
