"""Re-instantiation (paper 4.2) on the doorway problem (domains/doorway): the disk must go into a
door that it then closes, and the robot must end beyond it. The nearest instance of the disk's
target (a grasp from the near side) traps the robot; only giving the transfer another node of
the same position (a grasp from the far side) lets the last motion pass. The symbolic plan is the
same either way. Each run is a fresh process (OMPL's seed only takes effect before its first sampler).
"""
import json

import numpy as np
import pytest

from asymov_ompl.checker import clearance as C
from asymov_ompl.scene.loader import load_scene
from support import ROOT, asymov

DOORWAY = ROOT / "domains" / "doorway"
DOMAIN, PROBLEM, SCENE = DOORWAY / "domain.pddl", DOORWAY / "problem.pddl", DOORWAY / "scene.yaml"
PASSING = ROOT / "domains" / "passing"  # two robots, the doorway's domain
SYMBOLIC_PLAN = ["TRANSIT", "TAKE_FROM", "TRANSFER", "STACK_ON", "TRANSIT", "PARK"]


def plan(out, *extra, problem=PROBLEM, scene=SCENE):
    return asymov("plan", DOMAIN, problem, scene, "--json", out, "--roadmap-cache", "off", "--quiet", *extra,
                  timeout=600)


def validate(out, problem=PROBLEM, scene=SCENE):
    return asymov("validate", DOMAIN, problem, scene, out, timeout=300)


def door_sides(scene):
    return C.x_extent(scene, ("wall-low", "wall-high"))


def test_the_disk_in_the_door_separates_the_robot_from_the_far_side():
    """Proof without sampling: with D in the door no disc of the robot's half width (0.3, inside
    its 1.0 x 0.6 box) can go from one side of the wall to the other; with the door empty the
    robot drives straight through."""
    scene = load_scene(SCENE)
    robot_half_width = 0.5 * scene.robot("R").footprint[0].size[1]
    free, xs, ys = C.disc_free_grid(scene, robot_half_width, {"D": "stack-b-1"}, 0.02)
    assert not C.sides_connected(free, xs, ys, *door_sides(scene))
    free, xs, ys = C.disc_free_grid(scene, robot_half_width, {"D": "stack-a-1"}, 0.02)
    assert C.sides_connected(free, xs, ys, *door_sides(scene))
    parts = C.composition_parts(scene, "R")
    path = C.straight_witness(C.grown(parts, 0.5 * scene.transit.resolution), 4.0, *door_sides(scene), step=0.01)
    assert C.path_hits(scene, parts, path, {"D": "stack-a-1"}, 0.5 * scene.transit.resolution) == []


def test_without_reinstantiation_the_robot_stays_trapped(tmp_path):
    out = tmp_path / "out.json"
    r = plan(out, "--seed", 0, "--no-reinstantiation", "--max-steps", 40)
    assert r.returncode == 1, r.stderr
    doc = json.loads(out.read_text())
    assert not doc["solved"] and doc["inputs"]["reinstantiation"] is False
    assert doc["stats"]["reinstantiations"] == 0
    top = doc["failures"][0]
    assert "P-R-TI-DOCK" in top["reason"] and top["reason"].endswith("blocked by D"), top


def test_reinstantiation_changes_the_grasp_and_keeps_the_symbolic_plan(tmp_path):
    out = tmp_path / "out.json"
    r = plan(out, "--seed", 0, "--no-postprocess")
    assert r.returncode == 0, r.stderr
    doc = json.loads(out.read_text())
    assert [s["action"] for s in doc["plan"]] == SYMBOLIC_PLAN
    st = doc["stats"]
    assert st["reinstantiations"] >= 1 and st["reinstantiation_attempts"] >= st["reinstantiations"]
    scene = load_scene(SCENE)
    x_left, x_right = door_sides(scene)
    transfer = np.array(doc["plan"][2]["motion"]["path"])
    assert transfer[-1][0] > x_right  # the disk is put from the far side of the door ...
    assert np.array(doc["plan"][0]["motion"]["path"])[-1][0] < x_left  # ... it was fetched on the near side
    v = validate(out)
    assert v.returncode == 0, v.stdout


def test_a_robot_parked_in_the_door_is_given_another_node_of_its_position(tmp_path):
    """domains/passing: R2's nearest grasp at stack-c leaves it in the door R must then pass.
    Re-instantiating R2's transfer keeps the 6-action plan; without it R2 has to drive away again."""
    where = dict(problem=PASSING / "problem.pddl", scene=PASSING / "scene.yaml")
    out = tmp_path / "out.json"
    r = plan(out, "--seed", 0, "--no-postprocess", **where)
    assert r.returncode == 0, r.stderr
    doc = json.loads(out.read_text())
    steps = [(s["action"], s["args"][0]) for s in doc["plan"]]
    # R2's four actions in order; R's transit and park after R2 has carried D out of the doorway
    # (R may pass while R2 still holds D beyond the door: the task planner may order them so)
    assert [x for x in steps if x[1] != "R"] == [("TRANSIT", "R2"), ("TAKE_FROM", "R2-D"),
                                                 ("TRANSFER", "R2-D"), ("STACK_ON", "R2-D")]
    assert [x for x in steps if x[1] == "R"] == [("TRANSIT", "R"), ("PARK", "R")]
    assert steps.index(("TRANSIT", "R")) > steps.index(("TRANSFER", "R2-D"))
    assert doc["stats"]["reinstantiations"] >= 1
    assert validate(out, **where).returncode == 0
    r = plan(out, "--seed", 0, "--no-reinstantiation", "--max-steps", 300, **where)
    doc = json.loads(out.read_text())
    assert doc["stats"]["reinstantiations"] == 0
    if r.returncode == 0:  # R2 must move out of the door again: a longer plan
        assert len(doc["plan"]) > 6
        assert [s["args"][0] for s in doc["plan"]].count("R2") >= 2  # R2 drives to D, and away again
    else:
        assert r.returncode == 1, r.stderr


def _cell(free, xs, ys, labels, x, y):
    return labels[int(np.argmin(abs(ys - y))), int(np.argmin(abs(xs - x)))]


def test_passing_claims_the_disk_shuts_the_room_and_a_robot_in_the_door_closes_it():
    """Proofs without sampling (conservative grid, disc of R's half width 0.3): with D in the room's
    doorway R cannot reach the dock; with D at stack-c it can, unless R2 stands in the door on its
    centre line (the grasp of stack-c from the door side: 0.4 m a side)."""
    import dataclasses

    from asymov_ompl.scene.model import Obstacle, Pose

    scene = load_scene(PASSING / "scene.yaml")
    r = 0.5 * scene.robot("R").footprint[0].size[1]
    start, dock = scene.robot("R").start, next(p.pose for p in scene.poses if p.name == "dock")

    def connected(sc, placed):
        free, xs, ys = C.disc_free_grid(sc, r, placed, 0.02)
        labels = C.components(free)
        a, b = _cell(free, xs, ys, labels, start.x + 0.3, start.y), _cell(free, xs, ys, labels, dock.x + 0.3, dock.y)
        assert a >= 0 and b >= 0  # both discs (at the body's centre) are free
        return a == b

    assert not connected(scene, {"D": "stack-a-1"})
    assert connected(scene, {"D": "stack-c-1"})
    reach = scene.grasp("R2", "D").reach
    site = scene.placement("stack-c-1").pose
    r2 = Obstacle("R2", scene.robot("R2").footprint, Pose(site.x - reach, site.y, 0.0))
    assert not connected(dataclasses.replace(scene, obstacles=scene.obstacles + (r2,)), {"D": "stack-c-1"})


@pytest.fixture(scope="module")
def passing_world():
    """domains/passing's layer on its own roadmaps (seed 1), as the search drives it."""
    from asymov_ompl.oracle.layer import GeometricLayer
    from asymov_ompl.roadmaps.context import ObjectContacts
    from asymov_ompl.roadmaps.roadmap import set_seed
    from asymov_ompl.roadmaps.roadmap_set import RoadmapSet
    from asymov_ompl.symbolic.task import load_task

    set_seed(1)
    scene = load_scene(PASSING / "scene.yaml")
    task = load_task(DOMAIN, PASSING / "problem.pddl", scene)
    roadmaps = RoadmapSet(scene, task.vocabulary, 0, None)
    roadmaps.build(precompute=True)
    return task, GeometricLayer(scene, task, roadmaps, ObjectContacts(roadmaps, scene))


def _act(world, state, name, *args):
    task, layer = world
    sym, geo = state
    a = next(a for a in task.applicable(sym) if a.name == name and all(x in a.args for x in args))
    out = layer.apply(geo, sym, a, task.effect(a))
    assert out.ok, (name, out.reason)
    return a.apply(sym), out.geo


def _r_to_dock(world, state):
    task, layer = world
    a = next(a for a in task.applicable(state[0]) if a.name == "transit" and a.args[0] == "r")
    return a, task.effect(a), layer.apply(state[1], state[0], a, task.effect(a))


def test_where_a_robot_in_the_way_could_stand_instead(passing_world):
    """R2 has put D at stack-c from its nearest grasp, in the door: R's transit to the dock fails
    with R2 in the way. The layer names other nodes of R2's position from which R passes (each
    checked here by validating the transit with R2 there), the nearest first; with D still in
    the door no node of R2's can help, and it names none (re-instantiation then replays nothing)."""
    task, layer = passing_world
    state = (task.init, layer.initial())
    state = _act(passing_world, state, "transit", "r2", "p-r2-ti-ta-d-stack-a-1")
    a, m, out = _r_to_dock(passing_world, state)
    assert not out.ok and "d" in out.blocking
    assert layer.alternative_parkings(state[1], m, "r2", "p-r2-ti-ta-d-stack-a-1", 3) == []  # D shuts R in
    for name, args in (("take_from", ("r2-d", "p-d-pl-stack-a-1")), ("transfer", ("r2-d", "p-r2-d-ta-ti-stack-c-1")),
                       ("stack_on", ("r2-d", "p-d-pl-stack-c-1"))):
        state = _act(passing_world, state, name, *args)
    sym, geo = state
    a, m, out = _r_to_dock(passing_world, state)
    assert not out.ok and "r2" in out.blocking, out.reason
    position = "p-r2-ti-ta-d-stack-c-1"
    parkings = layer.alternative_parkings(geo, m, "r2", position, 3)
    assert 1 <= len(parkings) <= 3
    key, here = dict(geo)["r2"][1:]
    nodes = [layer.rm.node_of(key, q) for q in parkings]
    assert here not in nodes and set(nodes) <= layer.rm.position_nodes(position)
    roadmap = layer.rm.roadmaps[key]
    far = [roadmap.space.distance(roadmap.states[here], roadmap.states[n]) for n in nodes]
    assert far == sorted(far)
    for n in nodes:  # R passes with R2 at each of them, all else as it is
        moved = tuple(sorted({**dict(geo), "r2": ("node", key, n)}.items()))
        assert layer.apply(moved, sym, a, m).ok
