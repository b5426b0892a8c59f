"""Expansion where a failed motion needs it (roadmaps/bridge.py): a path sought in the motion's own
context, added to the roadmap; found through a narrow gap, refused when the context closes it,
the same for the same seed."""
import json

import numpy as np

from asymov_ompl.geometry.collision import Footprint, StaticChecker
from asymov_ompl.roadmaps.bridge import bridge
from asymov_ompl.roadmaps.roadmap import Roadmap, restart_seeds
from asymov_ompl.roadmaps.spaces import make_space
from asymov_ompl.scene.model import Obstacle, Pose, RoadmapSettings, Robot, Shape, Workspace

WS = Workspace(0.0, 12.0, 0.0, 8.0)
ROBOT = Robot("R", "r", "reeds-shepp", 0.8, (Shape("box", (1.0, 0.6, 0.5), at=Pose(0.3, 0.0)),), Pose(2.0, 4.0))
# a wall across the floor at x = 6 with one gap 1.0 wide around y = 4 (the robot is 0.6 wide)
WALL = [Obstacle("south", (Shape("box", (0.2, 3.5, 1.0)),), Pose(6.0, 1.75)),
        Obstacle("north", (Shape("box", (0.2, 3.5, 1.0)),), Pose(6.0, 6.25))]
START, GOAL = (2.0, 6.5, 0.0), (10.0, 1.5, 1.5)  # on either side, away from the gap


def roadmap(milestones=0):
    chk = StaticChecker(WS, WALL, Footprint({"body": ROBOT.footprint}))
    rm = Roadmap("R-transit", make_space(ROBOT, WS), chk.is_valid, RoadmapSettings(resolution=0.05))
    rm.grow_to(milestones)
    return rm, chk


def test_a_bridge_through_a_narrow_gap_joins_start_and_goal_in_the_roadmap():
    restart_seeds(3)
    rm, chk = roadmap()
    s, g = rm.add_configurations([START, GOAL])
    assert rm.shortest_path(s, {g}) is None  # a sparse roadmap: no path through the gap yet
    before = rm.num_nodes
    ids = bridge(rm, chk.is_valid, START, GOAL, 2000)
    assert ids is not None and ids[0] == s and ids[-1] == g and rm.num_nodes > before
    path = rm.shortest_path(s, {g})
    assert path is not None and path[0] == s and path[-1] == g
    states = rm.path_states(path)
    assert all(chk.is_valid(*q) for q in states.tolist())  # every checked step of it is free
    assert np.abs(states[:, 0] - 6.0).min() < 0.2  # ... and it goes through the gap


def test_no_bridge_where_the_context_closes_the_gap():
    """A body in the gap (a disk of radius 0.5 at (6, 4), the motion's context) leaves no path:
    none is added, the roadmap is as it was."""
    restart_seeds(3)
    rm, chk = roadmap()
    rm.add_configurations([START, GOAL])
    nodes, edges = rm.num_nodes, rm.num_edges
    disk = StaticChecker(WS, WALL + [Obstacle("disk", (Shape("cylinder", radius=0.5, height=0.5),), Pose(6.0, 4.0))],
                         Footprint({"body": ROBOT.footprint}))
    assert bridge(rm, disk.is_valid, START, GOAL, 2000) is None
    assert (rm.num_nodes, rm.num_edges) == (nodes, edges)


def test_a_bridge_is_the_same_for_the_same_seed():
    found = []
    for _ in range(2):
        restart_seeds(11)
        rm, chk = roadmap()
        rm.add_configurations([START, GOAL])
        ids = bridge(rm, chk.is_valid, START, GOAL, 2000)
        found.append((ids, rm.states[ids].tolist()))
    assert found[0] == found[1]


def test_instance_4_finds_the_chicane_by_a_bridge(tmp_path):
    """GHTP-3 instance (4): the 28-action plan needs B carried through a gap that a car-like robot
    reaches only by reversing (tests/test_geometric_claims.py proves the gap); the roadmaps grown
    everywhere found it in none of 20 first plans (benchmarks/README.md); a path sought for the
    failed carry in its own world does, here on seed 0, and the plan passes the validator."""
    from support import DOMAIN, PROBLEM, asymov

    out = tmp_path / "plan.json"
    r = asymov("plan", DOMAIN, PROBLEM, DOMAIN.parent / "scene-4.yaml", "--seed", 0, "--json", out,
               "--roadmap-cache", tmp_path / "cache", "--quiet", timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    stats = json.loads(out.read_text())["stats"]
    assert stats["plan_length"] == 28 and stats["bridges_found"] >= 1 and stats["bridges"] >= stats["bridges_found"]
