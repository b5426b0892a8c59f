"""The geometric claims of the GHTP-3 instances, proved from the scene files (issue 3, part 5).

Impossibility claims use the conservative grid of asymov_ompl.geometry.clearance: a cell of side h
is possibly free when a disc of radius r - h*sqrt(2)/2 at its centre is free, so every free centre
of a disc of radius r is in a possibly-free cell and every continuous free motion of the centre
stays in one 8-connected component of them. No component reaching both sides of the walls means no
motion of the disc, hence of any body containing it (the fork-lift carrying B), gets across.
Possibility claims use a witness: a straight drive (a Reeds-Shepp curve) checked exactly every
0.01 m, also with every footprint part grown by the planner's safety margin.

"The stack-1 side" is x < the walls' west face, "the stack-3 side" x > their east face, both read
from scene-3.yaml (scene 1 has no walls and is the same world without them).
"""
from __future__ import annotations

import math

import coal
import numpy as np
import pytest

from asymov_ompl.checker import clearance as C
from asymov_ompl.geometry.shapes import placed_object
from asymov_ompl.roadmaps.spaces import make_space
from asymov_ompl.scene.loader import load_scene
from support import GHTP as GHTP3

SCENE1, SCENE3, SCENE4 = (load_scene(GHTP3 / f"scene-{k}.yaml") for k in (1, 3, 4))
H = 0.02  # m: grid resolution of the impossibility arguments (scene 3: 600 x 400 cells)
H_TIGHT = 0.01  # m: scene 4's grown-disc argument needs h*sqrt(2)/2 < 0.09 - 0.08 (1200 x 800 cells)
GROWN = 0.09  # m: more than the 0.08 m scene 4 leaves on each side of B beside M
WALLS = ("wall-south", "wall-north")
ON_STACK2 = {  # what stack-2 holds in scene 3's impossibility claim
    "S alone": {"S": "stack-2-1"},
    "M alone": {"M": "stack-2-1"},
    "M and S": {"M": "stack-2-1", "S": "stack-2-2"},
}
PLAN28 = {"M": "stack-2-1", "S": "stack-2-2"}  # scene 4: when the 28-action plan carries B across


def sides(scene=SCENE3):
    return C.x_extent(scene, WALLS)


def radius(scene, obj):
    return scene.object(obj).radius()


def margin(scene):
    """The planner's safety margin for transfer motions: half the roadmap resolution."""
    return 0.5 * scene.transfer.resolution


def coal_gap(scene, placed, obstacle, obj):
    """The same distance by coal (GJK), independent of clearance.gap."""
    ob = next(o for o in scene.obstacles if o.name == obstacle)
    a = placed_object(ob.shapes[0], ob.pose.xyyaw())
    b = placed_object(scene.object(obj).shapes[0], scene.placement(placed[obj]).pose.xyyaw())
    res = coal.DistanceResult()
    coal.distance(a, b, coal.DistanceRequest(), res)
    return res.min_distance


def assert_witness(scene, robot, carried, placed, y):
    """A straight drive at heading 0 along y from the stack-1 side to the stack-3 side of the
    walls is collision-free, exactly and with the planner's margin, and is what the planner's
    Reeds-Shepp steering gives between its ends. Returns (path, exact clearance)."""
    parts = C.composition_parts(scene, robot, carried)
    x_left, x_right = sides()
    path = C.straight_witness(C.grown(parts, margin(scene)), y, x_left, x_right, step=0.01)
    assert np.all(np.diff(path[:, 0]) <= 0.01 + 1e-12)
    assert C.path_hits(scene, parts, path, placed) == []
    assert C.path_hits(scene, parts, path, placed, margin(scene)) == []
    space = make_space(scene.robot(robot), scene.workspace)
    a, b = path[0], path[-1]
    assert space.distance(a, b) == pytest.approx(b[0] - a[0], abs=1e-9)  # the straight line is the RS path
    steered = space.interpolate_batch(a, b, 0.05)
    assert np.allclose(steered[:, 1], y) and np.allclose(steered[:, 2], 0.0)
    return path, C.path_clearance(scene, parts, path, placed)


# --- the machinery ---------------------------------------------------------------------------

def test_components_are_8_connected_and_sides_read_from_cells():
    free = np.array([[1, 0, 0, 0, 0],
                     [0, 1, 0, 0, 1],
                     [0, 0, 1, 1, 0],
                     [1, 0, 0, 0, 0]], dtype=bool)
    labels = C.components(free)
    assert labels[0, 0] == labels[1, 1] == labels[2, 2] == labels[2, 3] == labels[1, 4]  # diagonals join
    assert labels[3, 0] != labels[0, 0]
    assert (labels == -1).sum() == (~free).sum() and labels.max() == 1
    xs, ys = np.arange(5) + 0.5, np.arange(4) + 0.5  # h = 1
    assert C.sides_connected(free, xs, ys, 0.9, 4.1)  # column 0 reaches x < 0.9, column 4 x > 4.1
    assert not C.sides_connected(free, xs, ys, 0.9, 5.0)  # no cell reaches x > 5
    free[2, 3] = False  # (2, 2) and (1, 4) are two columns apart
    assert not C.sides_connected(free, xs, ys, 0.9, 4.1)


def test_the_grid_is_conservative_at_a_touching_disc():
    """A disc of radius exactly the gap's half-width fits (touching is free): its centre's
    cell must be possibly free, while a disc just wider than the gap cannot pass."""
    g = C.gap(SCENE3, ON_STACK2["S alone"], "wall-south", "S")
    free, xs, ys = C.disc_free_grid(SCENE3, g.width / 2, ON_STACK2["S alone"], H)
    ix, iy = np.argmin(abs(xs - g.middle[0])), np.argmin(abs(ys - g.middle[1]))
    assert free[iy, ix]
    assert C.sides_connected(free, xs, ys, *sides())
    free, xs, ys = C.disc_free_grid(SCENE3, g.width / 2 + H, ON_STACK2["S alone"], H)
    assert not C.sides_connected(free, xs, ys, *sides())


# --- instance (3) ---------------------------------------------------------------------------

@pytest.mark.parametrize("what", list(ON_STACK2))
def test_scene3_gap_beside_a_disk_on_stack2_is_narrower_than_B(what):
    placed = ON_STACK2[what]
    for wall in WALLS:
        g = C.gap(SCENE3, placed, wall, list(placed))
        widest = max(placed, key=lambda o: radius(SCENE3, o))
        assert g.width == pytest.approx(coal_gap(SCENE3, placed, wall, widest), abs=1e-4)
        assert g.width < 2 * radius(SCENE3, "B"), (wall, g.width)


@pytest.mark.parametrize("what", list(ON_STACK2))
def test_scene3_B_cannot_cross_while_stack2_holds_a_disk(what):
    free, xs, ys = C.disc_free_grid(SCENE3, radius(SCENE3, "B"), ON_STACK2[what], H)
    assert free.shape == (400, 600)
    labels = C.components(free)
    assert labels.max() >= 1  # a side each
    assert not C.sides_connected(free, xs, ys, *sides(), labels=labels)


def test_scene3_B_crosses_with_stack2_empty():
    # the walls alone leave a corridor wider than B: the grid's other answer ...
    free, xs, ys = C.disc_free_grid(SCENE3, radius(SCENE3, "B"), {"M": "stack-3-1", "S": "stack-3-2"}, H)
    assert C.sides_connected(free, xs, ys, *sides())
    # ... and a witness along the corridor's centre line (S and M off the corridor)
    g = C.gap(SCENE3, {}, "wall-south", "wall-north")
    assert g.width == pytest.approx(3.8)
    _, clear = assert_witness(SCENE3, "R", "B", {}, g.middle[1])
    assert clear == pytest.approx(g.width / 2 - radius(SCENE3, "B"), abs=1e-3)


@pytest.mark.parametrize("carried, placed", [
    ("S", {"B": "stack-2-1", "M": "stack-3-1"}),
    ("M", {"B": "stack-2-1", "S": "stack-1-1"}),
    (None, {"B": "stack-2-1", "S": "stack-1-1", "M": "stack-3-1"}),
], ids=["S", "M", "robot-alone"])
def test_scene3_small_and_medium_disks_and_the_robot_pass_beside_B_on_stack2(carried, placed):
    g = C.gap(SCENE3, placed, "wall-south", "B")
    assert g.width == pytest.approx(1.0)
    _, clear = assert_witness(SCENE3, "R", carried, placed, g.middle[1])
    assert clear >= margin(SCENE3)


# --- instance (4) ---------------------------------------------------------------------------

def test_scene4_gap_beside_M_leaves_B_008_a_side():
    for wall in WALLS:
        g = C.gap(SCENE4, PLAN28, wall, list(PLAN28))
        assert g.width == pytest.approx(coal_gap(SCENE4, PLAN28, wall, "M"), abs=1e-4)
        spare = g.width - 2 * radius(SCENE4, "B")
        assert 0.1 < spare < 0.2, (wall, g.width)
        assert spare / 2 < GROWN


def test_scene4_B_crosses_beside_M_through_the_tight_gap():
    g = C.gap(SCENE4, PLAN28, "wall-south", list(PLAN28))
    _, clear = assert_witness(SCENE4, "R", "B", PLAN28, g.middle[1])
    assert clear == pytest.approx(g.width / 2 - radius(SCENE4, "B"), abs=1e-3)  # 0.08
    assert margin(SCENE4) < clear < GROWN


def test_scene4_B_crosses_only_through_the_tight_gap():
    """B grown by 0.09 m cannot cross: every crossing passes within 0.09 m of a wall or M."""
    assert H_TIGHT * math.sqrt(2) / 2 < GROWN - (C.gap(SCENE4, PLAN28, "wall-south", "M").width / 2
                                                 - radius(SCENE4, "B"))
    free, xs, ys = C.disc_free_grid(SCENE4, radius(SCENE4, "B") + GROWN, PLAN28, H_TIGHT)
    assert free.shape == (800, 1200)
    assert not C.sides_connected(free, xs, ys, *sides(SCENE4))
    # the same grid with B's own radius connects the sides (the witness above is real)
    free, xs, ys = C.disc_free_grid(SCENE4, radius(SCENE4, "B"), PLAN28, H_TIGHT)
    assert C.sides_connected(free, xs, ys, *sides(SCENE4))


# --- instances (1) and (2): no obstacle -------------------------------------------------------

def test_scene1_B_crosses_even_with_M_and_S_on_stack2():
    assert SCENE1.obstacles == ()
    free, xs, ys = C.disc_free_grid(SCENE1, radius(SCENE1, "B"), PLAN28, H)
    assert C.sides_connected(free, xs, ys, *sides())
    y = SCENE1.placement("stack-2-1").pose.y - radius(SCENE1, "M") - radius(SCENE1, "B") - 0.1
    _, clear = assert_witness(SCENE1, "R", "B", PLAN28, y)
    assert clear > margin(SCENE1)
