"""PRM roadmaps: growth, determinism, stable ids, lazy queries, sampled curves, cache."""
import json
import logging
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from ompl import base as ob

from asymov_ompl.geometry.collision import Footprint, StaticChecker
from asymov_ompl.roadmaps import cache
from asymov_ompl.roadmaps.roadmap import Roadmap, restart_seeds
from asymov_ompl.roadmaps.spaces import make_space
from asymov_ompl.scene.model import Obstacle, Pose, RoadmapSettings, Robot, Shape, Workspace

ROOT = Path(__file__).resolve().parents[1]
WS = Workspace(0.0, 12.0, 0.0, 8.0)
SETTINGS = RoadmapSettings()


def forklift(space="reeds-shepp", radius=0.8):
    return Robot("R", "r", space, radius, (Shape("box", (1.0, 0.6, 0.5), at=Pose(0.3, 0.0)),), Pose(6.0, 1.2))


def make_roadmap(robot=None, obstacles=(), settings=SETTINGS, name="R-transit"):
    robot = robot or forklift()
    chk = StaticChecker(WS, list(obstacles), Footprint({"body": robot.footprint}))
    return Roadmap(name, make_space(robot, WS), chk.is_valid, settings), chk


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def test_make_space_kinds():
    for kind, cls in (("reeds-shepp", ob.ReedsSheppStateSpace), ("dubins", ob.DubinsStateSpace),
                      ("se2", ob.SE2StateSpace)):
        sp = make_space(forklift(kind), WS)
        assert isinstance(sp.space, cls) and sp.dim == 3
        assert sp.normalize((1.0, 2.0, math.pi)) == (1.0, 2.0, -math.pi)  # yaw in [-pi, pi)
    rs = make_space(forklift(), WS)
    a, b = (1.0, 1.0, 0.0), (4.0, 2.0, 1.0)
    curve = rs.interpolate_batch(a, b, 0.05)
    assert tuple(curve[0]) == a and np.allclose(curve[-1], b)
    assert len(curve) == math.ceil(rs.distance(a, b) / 0.05) + 1


def test_grow_to_and_by_reach_the_milestone_counts():
    rm, _ = make_roadmap()
    assert rm.grow_to(200) == 200 and rm.milestone_count == 200
    assert rm.grow_by(50) == 50 and rm.milestone_count == 250
    assert 0 < rm.num_nodes <= 250 and rm.num_edges > rm.num_nodes
    assert rm.expand_by(20) >= 20
    assert rm.states.shape == (rm.num_nodes, 3)
    assert len(set(rm.components.tolist())) < rm.num_nodes / 2


_SCRIPT = """
import json, sys
from asymov_ompl.roadmaps.roadmap import set_seed
set_seed(int(sys.argv[1]))
sys.path.insert(0, sys.argv[2])
from test_roadmaps import make_roadmap
def main():
    rm, _ = make_roadmap()
    rm.grow_to(120)
    rm.add_configurations([(3.0, 3.0, 0.5)])
    rm.expand_by(10)
    a = rm.to_arrays()
    print(json.dumps({k: v.tolist() for k, v in a.items()}))
main()
"""


def test_growth_is_deterministic_for_a_seed():
    """OMPL's seed must be set before any sampler exists, hence fresh processes."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))

    def run(seed):
        out = subprocess.run([sys.executable, "-c", _SCRIPT, str(seed), str(ROOT / "tests")], env=env,
                             capture_output=True, text=True, check=True, timeout=120)
        return json.loads(out.stdout.strip().splitlines()[-1])

    a, b, c = run(7), run(7), run(8)
    assert a == b
    assert a["states"] != c["states"]


def test_add_configurations_ids_stay_stable():
    rm, chk = make_roadmap()
    lone = (3.0, 3.0, 0.5)
    (i,) = rm.add_configurations([lone])  # empty roadmap: an isolated milestone OMPL does not export
    assert i == 0 and rm.num_nodes == 1 and rm.neighbors(0) == {}
    rm.grow_to(150)
    configs = [(2.0, 2.0, 0.0), (9.0, 6.0, 3.0), (-1.0, 2.0, 0.0), (6.0, 7.9, 0.0), (2.0, 2.0, 0.0)]
    ids = rm.add_configurations(configs)
    assert ids[2] is None and ids[3] is None  # out of bounds / through the wall
    assert ids[0] == ids[4] is not None and ids[1] is not None
    before = rm.states.copy()
    rm.grow_by(150)
    rm.expand_by(20)
    assert np.array_equal(rm.states[: len(before)], before)
    assert rm.node_id(configs[0]) == ids[0] and rm.node_id(configs[1]) == ids[1] and rm.node_id(lone) == 0
    assert rm.neighbors(0)  # growth reached the lone configuration
    assert rm.add_configurations([configs[1]]) == [ids[1]]  # no duplicate milestone


def _free_query(rm):
    rm.grow_to(300)
    a, b = rm.add_configurations([(1.5, 1.5, 0.0), (10.0, 6.0, 2.0)])
    return a, b


def test_shortest_path_and_lazy_edge_rejection():
    rm, _ = make_roadmap()
    a, b = _free_query(rm)
    path = rm.shortest_path(a, {b})
    assert path[0] == a and path[-1] == b
    assert all(v in rm.neighbors(u) for u, v in zip(path, path[1:]))
    bad = {path[1], path[2]} if len(path) > 2 else {path[0], path[1]}
    calls = []

    def edge_ok(i, j):
        calls.append((i, j))
        return {i, j} != bad

    other = rm.shortest_path(a, {b}, edge_ok)
    assert other is not None and other[0] == a and other[-1] == b
    assert all({u, v} != bad for u, v in zip(other, other[1:]))
    assert rm.path_length(other) >= rm.path_length(path) - 1e-9
    assert len(calls) < 4 * len(other)  # only candidate paths were checked
    assert rm.shortest_path(a, {b}, lambda i, j: False) is None
    assert rm.shortest_path(a, {a, b}) == [a]
    assert rm.same_component(a, b)


def test_a_node_that_fails_blocks_its_edges_and_the_shortest_valid_path_is_kept():
    """A candidate path's inner nodes are checked first (one configuration each): a node that
    fails closes all of its edges at once, none of them is checked, and the path found is as short
    as the one found by checking the edges alone (every edge at that node would fail too)."""
    rm, _ = make_roadmap()
    a, b = _free_query(rm)
    path = rm.shortest_path(a, {b})
    assert len(path) > 3
    m = path[len(path) // 2]  # a node in the middle of the shortest path: say an object covers it
    edges, nodes = [], []

    def edge_ok(i, j):
        edges.append((i, j))
        return m not in (i, j)

    def node_ok(n):
        nodes.append(n)
        return n != m

    by_edges = rm.shortest_path(a, {b}, edge_ok)
    checked_by_edges = len(edges)
    edges.clear()
    by_nodes = rm.shortest_path(a, {b}, edge_ok, node_ok=node_ok)
    assert m not in by_nodes and by_nodes[0] == a and by_nodes[-1] == b
    assert abs(rm.path_length(by_nodes) - rm.path_length(by_edges)) < 1e-9
    assert not any(m in e for e in edges) and len(edges) <= checked_by_edges
    assert a not in nodes and b not in nodes  # the ends are the caller's (its start, free goals)
    known = rm.shortest_path(a, {b}, edge_ok, avoid_nodes={m, a, b})  # known blocked: never entered
    assert m not in known and known[0] == a and known[-1] == b  # (the ends are not avoided)
    assert abs(rm.path_length(known) - rm.path_length(by_edges)) < 1e-9
    assert rm.shortest_path(a, {b}, node_ok=lambda n: False) in (None, [a, b])


def _has_cusp(e):
    d = np.diff(e[:, :2], axis=0)
    fwd = d[:, 0] * np.cos(e[:-1, 2]) + d[:, 1] * np.sin(e[:-1, 2])
    return bool((fwd > 0).any() and (fwd < 0).any())


def test_path_states_are_dense_and_respect_the_turning_radius():
    rm, chk = make_roadmap()
    a, b = _free_query(rm)
    path = rm.shortest_path(a, {b})
    q = rm.path_states(path)
    assert np.array_equal(q[0], rm.states[a]) and np.allclose(q[-1], rm.states[b])
    step = np.hypot(*np.diff(q[:, :2], axis=0).T)
    assert step.max() <= rm.resolution + 1e-6
    assert chk.all_valid(q)
    # Reeds-Shepp: the heading turns by at most chord / r per step, on this path and on many
    # edges, cusps included (they are samples: a step across one has a short chord for a long arc)
    curves = [q] + [rm.edge_states(u, v) for u, v in rm.to_arrays()["edges"][:300].tolist()]
    assert sum(_has_cusp(e) for e in curves) > 20
    sharpest = 0.0
    for e in curves:
        chord = np.hypot(*np.diff(e[:, :2], axis=0).T)
        assert (chord > 1e-12).all()
        turn = np.abs(wrap(np.diff(e[:, 2])))
        assert (turn <= chord / 0.8 * 1.01 + 1e-6).all()
        sharpest = max(sharpest, (turn / chord).max())
    assert sharpest > 0.99 / 0.8  # the optimal curves do turn at the minimum radius
    e = rm.edge_states(path[1], path[0])
    assert np.array_equal(e, rm.edge_states(path[0], path[1])[::-1])


def test_reeds_shepp_samples_include_cusps():
    """Short random local paths, one with two cusps inside one sample step: no sample step
    turns tighter than the turning radius (chord-based, as a trajectory reader sees it)."""
    rs = make_space(forklift(), WS)
    rng = np.random.default_rng(0)
    pairs = [((8.696123012994452, 3.1125253632968266, 1.2037174178469554),
              (8.62710287097808, 2.979432019727726, 0.9839929658233313))]
    for _ in range(500):
        a = (rng.uniform(3, 9), rng.uniform(2, 6), rng.uniform(-math.pi, math.pi))
        pairs.append((a, (a[0] + rng.normal(0, 0.6), a[1] + rng.normal(0, 0.6), rng.uniform(-math.pi, math.pi))))
    for a, b in pairs:
        e = rs.interpolate_batch(a, b, 0.05)
        chord = np.hypot(*np.diff(e[:, :2], axis=0).T)
        assert (np.abs(wrap(np.diff(e[:, 2]))) <= chord / 0.8 * 1.01 + 1e-6).all(), (a, b)
        assert chord.max() <= 0.05 + 1e-9
    assert len(rs.interpolate_batch(*pairs[0], 0.05)) == 5 + 2  # both cusps added


def test_reeds_shepp_cusps_are_where_the_motion_reverses():
    """Each cusp found is within 5e-8 m of path of the true one: just before it and just after it
    (OMPL's own interpolation, 5e-8 m of path either side) the robot stands on the same side of
    it along its heading, which holds only near the point where the motion reverses."""
    rs = make_space(forklift(), WS)
    rng = np.random.default_rng(5)
    found = 0
    a_s, b_s, out = rs.space.allocState(), rs.space.allocState(), rs.space.allocState()
    for _ in range(300):
        a = (rng.uniform(3, 9), rng.uniform(2, 6), rng.uniform(-math.pi, math.pi))
        b = (a[0] + rng.normal(0, 0.8), a[1] + rng.normal(0, 0.8), rng.uniform(-math.pi, math.pi))
        rs.to_state(a, a_s), rs.to_state(b, b_s)
        length = rs.space.distance(a_s, b_s)
        rs.interpolate_batch(a, b, 0.05)  # leaves a, b as the space's current local path
        for t in rs._cusps(0.0, 1.0 - 1e-9):
            found += 1
            pts = []
            for dt in (-5e-8, 0.0, 5e-8):
                rs.space.interpolate(a_s, b_s, t + dt / length, out)
                pts.append(rs.from_state(out))
            (x0, y0, _), (xc, yc, yaw), (x1, y1, _) = pts
            h = (math.cos(yaw), math.sin(yaw))
            before, after = (x0 - xc) * h[0] + (y0 - yc) * h[1], (x1 - xc) * h[0] + (y1 - yc) * h[1]
            assert before * after > 0, (a, b, t, before, after)
    assert found > 100

def test_cache_round_trip_and_digest(tmp_path, caplog):
    rm, chk = make_roadmap()
    a, b = _free_query(rm)
    robot, obstacle = forklift(), Obstacle("o", (Shape("cylinder", radius=0.5),), Pose(6.0, 4.0))
    key = cache.digest(robot.footprint, [obstacle], WS, "reeds-shepp", 0.8, SETTINGS, 7)
    assert key != cache.digest(robot.footprint, [obstacle], WS, "reeds-shepp", 0.9, SETTINGS, 7)
    assert key != cache.digest(robot.footprint, [obstacle], WS, "reeds-shepp", 0.8, SETTINGS, 8)
    moved = Obstacle("o", (Shape("cylinder", radius=0.5),), Pose(6.0, 4.1))
    assert key != cache.digest(robot.footprint, [moved], WS, "reeds-shepp", 0.8, SETTINGS, 7)
    assert key == cache.digest(robot.footprint, (obstacle,), WS, "reeds-shepp", 0.8, SETTINGS, 7)
    fp, space = Footprint({"body": robot.footprint}), make_space(robot, WS)
    assert cache.digest(fp, space, SETTINGS) == cache.digest(Footprint({"body": list(robot.footprint)}),
                                                             make_space(forklift(), WS), SETTINGS)
    assert cache.digest(fp, space, SETTINGS) != cache.digest(fp, make_space(forklift(radius=1.0), WS), SETTINGS)
    assert cache.digest(fp, space, SETTINGS) != cache.digest(fp, space, RoadmapSettings(max_neighbors=12))

    path = cache.save(rm, tmp_path, key)
    assert path.name == f"R-transit-{key[:16]}.npz"
    back = cache.load(tmp_path, "R-transit", key, space, chk.is_valid, SETTINGS)
    orig, got = rm.to_arrays(), back.to_arrays()
    assert all(np.array_equal(orig[k], got[k]) for k in orig)
    assert back.shortest_path(a, {b}) == rm.shortest_path(a, {b})
    assert np.array_equal(back.path_states(rm.shortest_path(a, {b})), rm.path_states(rm.shortest_path(a, {b})))

    # growth after a reload: cached nodes become milestones again, ids unchanged
    n = back.num_nodes
    back.grow_by(50)
    assert back.milestone_count >= n + 50 and np.array_equal(back.states[:n], orig["states"])
    assert back.num_edges >= len(orig["edges"])

    # another key, a corrupt file, a file of another digest: ignored with a warning
    assert cache.load(tmp_path, "R-transit", "0" * 64, space, chk.is_valid, SETTINGS) is None
    path.write_bytes(b"not an npz")
    with caplog.at_level(logging.WARNING):
        assert cache.load(tmp_path, "R-transit", key, space, chk.is_valid, SETTINGS) is None
    assert "ignoring roadmap cache" in caplog.text
    other = cache.save(rm, tmp_path, "f" * 64)
    other.rename(path)
    assert cache.load(tmp_path, "R-transit", key, space, chk.is_valid, SETTINGS) is None
    arrays = rm.to_arrays()
    arrays["edges"][0, 1] = len(arrays["states"])  # right key, an edge to a node that does not exist
    np.savez(path, digest=np.array(key), name=np.array("R-transit"), format=np.array(cache.FORMAT), **arrays)
    assert cache.load(tmp_path, "R-transit", key, space, chk.is_valid, SETTINGS) is None
    assert caplog.text.count("ignoring roadmap cache") == 3
    arrays = rm.to_arrays()
    arrays["states"][-1] = arrays["states"][len(arrays["states"]) // 2]  # right key, one node twice
    np.savez(path, digest=np.array(key), name=np.array("R-transit"), format=np.array(cache.FORMAT), **arrays)
    assert cache.load(tmp_path, "R-transit", key, space, chk.is_valid, SETTINGS) is None
    assert "duplicate states" in caplog.text


@pytest.mark.parametrize("grasps", [[[], []], [[(0.1, 0.2), (0.3, 0.4)], []]])
def test_an_arms_grasps_round_trip_the_cache_even_when_none_was_found(tmp_path, grasps):
    """An object no grasp reaches at any site (a shelf over the stacks) is cached as such; it
    crashed the run ("cannot reshape array of size 0") before."""
    approaches = [[None] * len(qs) for qs in grasps]
    cache.save_grasps(tmp_path, "arm/grasps-b", "k1", ["s1", "s2"], grasps, approaches, {"seed": 1})
    got = cache.load_grasps(tmp_path, "arm/grasps-b", "k1", ["s1", "s2"])
    assert got == ([list(qs) for qs in grasps], approaches, {"seed": 1})


@pytest.mark.parametrize("kind", ["reeds-shepp", "dubins", "se2"])
def test_the_a_star_bound_is_a_consistent_lower_bound_of_the_distance(kind):
    """A* keeps its first path to a node: the bound must never exceed OMPL's distance (the edge
    weights) and drop by no more than an edge's length along it. With the turn counted it is
    above the straight line for most pairs of nearby states: the bound the search gains."""
    space = make_space(forklift(kind), WS)
    rng = np.random.default_rng(4)
    n = 400
    q = np.column_stack([rng.uniform(1, 11, n), rng.uniform(1, 7, n), rng.uniform(-math.pi, math.pi, n)])
    g = q[rng.choice(n, 5, replace=False)]
    h = space.path_bound(q, g)
    to_goal = np.array([[space.distance(a, b) for b in g] for a in q.tolist()]).min(axis=1)
    assert (h <= to_goal + 1e-9).all()
    for u, v in rng.integers(0, n, (2000, 2)).tolist():
        assert h[u] <= space.distance(q[u], q[v]) + h[v] + 1e-9
    moved = q + rng.uniform(-0.3, 0.3, (n, 3)) * (1, 1, 10)  # a short step, a large turn
    gain = [space.path_bound(moved[i:i + 1], q[i:i + 1])[0] - space.lower_bound(moved[i:i + 1], q[i:i + 1])[0]
            for i in range(n)]
    assert np.mean(np.array(gain) > 1e-6) > 0.5


@pytest.mark.parametrize("kind", ["dubins", "se2"])
def test_other_spaces_answer_queries(kind):
    rm, chk = make_roadmap(forklift(kind))
    a, b = _free_query(rm)
    path = rm.shortest_path(a, {b})
    assert path and path[0] == a and path[-1] == b
    assert chk.all_valid(rm.path_states(path))


def test_a_one_way_robots_edges_are_checked_against_objects_in_the_direction_driven(tmp_path):
    """Dubins curves i -> j and j -> i are different paths: the context check of a motion along
    j -> i must look at the j -> i curve, and the two directions are two cached edges."""
    from asymov_ompl.roadmaps.context import ObjectContacts
    from asymov_ompl.roadmaps.roadmap_set import RoadmapSet
    from asymov_ompl.scene.loader import load_scene
    from asymov_ompl.symbolic.task import load_task

    from support import GHTP as ghtp
    text = (ghtp / "scene-2.yaml").read_text().replace("space: reeds-shepp", "space: dubins")
    (tmp_path / "scene.yaml").write_text(text)
    scene = load_scene(tmp_path / "scene.yaml")
    task = load_task(ghtp / "domain.pddl", ghtp / "problem.pddl", scene)
    rset = RoadmapSet(scene, task.vocabulary, 0, None)
    rset.build(precompute=False)
    key = rset.key_of("r")
    rm = rset.roadmaps[key]
    ctx = ObjectContacts(rset, scene)
    site = scene.placement("stack-1-1").pose
    # an edge driven from the higher id to the lower, near the object (a far one is not interpolated)
    near = sorted(range(rm.num_nodes), key=lambda n: math.hypot(*(rm.states[n, :2] - (site.x, site.y))))
    i = next(n for n in near if any(m < n for m in rm.neighbors(n)))
    j = min(m for m in rm.neighbors(i) if m < i)
    fwd, back = rm.edge_states(i, j), rm.edge_states(j, i)
    assert fwd.shape != back.shape or not np.allclose(fwd[::-1], back)  # really two curves
    assert ctx.edge_key(key, i, j) == (i, j) and ctx.edge_key(key, j, i) == (j, i)
    seen = []
    checker = rset.context_checker(key)
    real = checker.part_hits
    checker.part_hits = lambda states, others: seen.append(states) or real(states, others)
    ctx.edge_hit(key, "b", "stack-1-1", i, j)
    ctx.edge_hit(key, "b", "stack-1-1", j, i)
    ctx.edge_hit(key, "b", "stack-1-1", i, j)  # cached
    assert len(seen) == 2
    assert np.array_equal(seen[0], rm.edge_states(i, j)) and np.array_equal(seen[1], rm.edge_states(j, i))


def test_far_nodes_and_edges_skip_the_exact_check_and_keep_its_answers():
    """A node or edge whose clearance bound from an object is positive is free without coal or
    interpolation: on a Reeds-Shepp and a Dubins roadmap, against a disk at a site of each stack,
    every node and edge gets the answer of the exact check, and many skip it (over 40 % on
    GHTP-3's small floor, where most of the floor is near some stack)."""
    from asymov_ompl.roadmaps.context import ObjectContacts
    from asymov_ompl.roadmaps.roadmap_set import RoadmapSet
    from asymov_ompl.scene.loader import load_scene
    from asymov_ompl.symbolic.task import load_task

    from support import GHTP as ghtp
    import tempfile
    for space in ("reeds-shepp", "dubins"):
        with tempfile.TemporaryDirectory() as tmp:
            scene_file = Path(tmp) / "scene.yaml"
            scene_file.write_text((ghtp / "scene-2.yaml").read_text().replace("space: reeds-shepp", f"space: {space}"))
            scene = load_scene(scene_file)
        task = load_task(ghtp / "domain.pddl", ghtp / "problem.pddl", scene)
        rset = RoadmapSet(scene, task.vocabulary, 0, None)
        rset.build(precompute=False)
        bounded, exact = ObjectContacts(rset, scene), ObjectContacts(rset, scene)
        exact._bound = lambda ck, others: None  # every question to coal
        hits = 0
        for key in (rset.key_of("r"), rset.key_of("r-b")):
            rm = rset.roadmaps[key]
            for grown in (False, True):  # the bounds extend to the nodes a roadmap gains
                if grown:
                    rset.expand([key])
                edges = [(a, b) for a in range(rm.num_nodes) for b in rm.neighbors(a)]
                for disk, site in (("b", "stack-1-1"), ("s", "stack-2-1"), ("m", "stack-3-1")):
                    if key.startswith("r-b") and disk == "b":
                        continue
                    for n in range(rm.num_nodes):
                        assert bounded.node_hit(key, disk, site, n) == exact.node_hit(key, disk, site, n)
                    for a, b in edges:
                        got = bounded.edge_hit(key, disk, site, a, b)
                        assert got == exact.edge_hit(key, disk, site, a, b), (space, key, disk, a, b)
                        hits += any(got)
        assert hits > 20  # objects in the way of some edges: the comparison has teeth
        assert bounded.checks == exact.checks and exact.bounded == 0
        assert bounded.bounded > 0.25 * bounded.checks, (space, bounded.bounded, bounded.checks)


# Two configurations between which two Reeds-Shepp curves tie for the shortest: OMPL drives one
# from A to B and the other from B to A (their midpoints are 0.6 m apart).
TIE_A = (6.257867453165344, 5.161134427881295, 2.9143835369661293)
TIE_B = (5.412742511845532, 5.350468256701745, -0.345644141839319)


def test_reeds_shepp_ties_are_found_and_the_curve_driven_is_checked():
    """PRM checks an edge in the direction it makes it; where the curve back is another one (a
    tie), the curve the robot will drive is checked against the static world before it is used."""
    import numpy as np

    from asymov_ompl.roadmaps.roadmap import Roadmap
    from asymov_ompl.roadmaps.spaces import SE2Space
    from asymov_ompl.scene.model import RoadmapSettings, Workspace

    space = SE2Space("reeds-shepp", Workspace(0, 10, 0, 10), 0.8)
    assert not space.same_curve_both_ways(TIE_A, TIE_B)
    assert space.same_curve_both_ways((2.0, 2.0, 0.0), (5.0, 2.0, 0.0))  # a straight drive
    driven = space.interpolate_batch(TIE_A, TIE_B, 0.1)
    back = space.interpolate_batch(TIE_B, TIE_A, 0.1)
    mid = driven[len(driven) // 2, :2]
    assert np.hypot(*(back[:, :2] - mid).T).min() > 0.3  # the other curve stays away from it

    def valid_except_near(point):
        return lambda x, y, yaw: np.hypot(x - point[0], y - point[1]) > 0.1

    for where, expected in ((mid, False), ((0.5, 0.5), True)):
        rm = Roadmap.from_arrays("tie", space, valid_except_near(where), RoadmapSettings(),
                                 np.array([TIE_A, TIE_B]), np.array([[0, 1]]), np.array([[2.4, 2.4]]))
        # an obstacle on the curve driven 0 -> 1 only (not on the one OMPL would drive back)
        assert (rm.shortest_path(0, {1}) == [0, 1]) is expected
        assert (rm.shortest_path(1, {0}) == [1, 0]) is expected


def test_every_edge_of_a_shipped_scenes_roadmaps_is_free_in_the_direction_it_is_driven():
    """GHTP-3 scene 3, seed 1 (where a driven curve once differed from the one OMPL checked, issue
    15): every edge the roadmaps would use, in both directions, is free of the static world along
    the curve a plan drives (edge_states' curve), for the exact footprint (not grown by the
    margin), sampled twice as finely as the roadmap checks it (each curve once)."""
    from asymov_ompl.geometry.collision import StaticChecker
    from asymov_ompl.roadmaps.roadmap_set import RoadmapSet
    from asymov_ompl.scene.loader import load_scene
    from asymov_ompl.symbolic.task import load_task
    from support import GHTP

    scene = load_scene(GHTP / "scene-3.yaml")
    rset = RoadmapSet(scene, load_task(GHTP / "domain.pddl", GHTP / "problem.pddl", scene).vocabulary, 1, None)
    rset.build(precompute=True)
    checked = 0
    for key, rm in sorted(rset.roadmaps.items()):
        valid = StaticChecker(scene.workspace, scene.obstacles, rset.footprints[key]).is_valid
        curves = {rm.space.edge_key(a, b) for a in range(rm.num_nodes) for b in rm.neighbors(a)
                  if rm._statically_ok(a, b)}  # what a query may use, in either direction
        for lo, hi in sorted(curves):  # edge_states drives the curve lo -> hi, or it reversed
            fine = rm.space.interpolate_batch(rm.states[lo], rm.states[hi], rm.resolution / 2)
            assert all(valid(*q) for q in fine.tolist()), (key, lo, hi)
            checked += 1
    assert checked > 5000


def _ring(cx, cy, reach, phases, angles=16):
    """Configurations facing (cx, cy) at `reach` from every angle, one set per phase: the grasps
    of one site for several objects (each object's angles start at its own phase)."""
    return [(cx - reach * math.cos(a), cy - reach * math.sin(a), wrap(a))
            for ph in phases for a in (ph + 2 * math.pi * k / angles for k in range(angles))]


@pytest.mark.parametrize("join", [True, False])
def test_grasps_inserted_together_are_joined_to_the_roadmap_around_them(monkeypatch, join):
    """The grasps of one site for five objects (16 angles each, 1.8 m from the site, where a disk
    of radius 0.9 stands that the static roadmap does not see) are each other's nearest
    neighbours: PRM joins some of them only to the ring and to nodes whose curves pass through
    the disk, so that a robot at such a grasp could not leave while the disk is there
    (join=False shows it, on one of three seeds). Each inserted node is also joined to its
    nearest nodes of the roadmap as it was, by statically free edges: every grasp can leave."""
    if not join:
        monkeypatch.setattr(Roadmap, "_join_outward", lambda self, ids, before: None)
    disk = StaticChecker(WS, [Obstacle("disk", (Shape("cylinder", radius=0.9, height=0.15),), Pose(6.0, 4.0))],
                         Footprint({"body": forklift().footprint}))
    stuck = 0
    for seed in (1, 2, 3):
        restart_seeds(seed)
        rm, chk = make_roadmap()
        rm.grow_to(600)
        before = rm.num_nodes
        ids = rm.add_configurations(_ring(6.0, 4.0, 1.8, (0.0, 0.07, 0.15, 0.23, 0.31)))
        assert None not in ids and all(disk.is_valid(*rm.states[i]) for i in ids)  # free grasps
        far = {j for j in range(before) if math.hypot(rm.states[j][0] - 6.0, rm.states[j][1] - 4.0) > 3.5}
        free = lambda a, b: all(disk.is_valid(*q) for q in rm.edge_states(a, b).tolist())  # noqa: E731
        stuck += sum(1 for i in ids if rm.shortest_path(i, far, free) is None)
        for i in ids:  # every edge to the roadmap as it was is free of the static world
            for j in rm.neighbors(i):
                if j < before:
                    assert all(chk.is_valid(*q) for q in rm.edge_states(i, j).tolist())
    assert (stuck == 0) if join else (stuck > 0)


def test_a_long_curve_is_refused_after_a_few_checks_with_the_whole_curves_verdict():
    """A turning radius far larger than the workspace makes most local curves kilometres long
    and mostly outside it. The coarse-to-fine scan must give exactly the verdict of checking the
    whole sampled curve (cusps included), and refuse such a curve after a few checks, without
    sampling it whole."""
    box = Obstacle("box", (Shape("box", (1.0, 1.0, 1.0)),), Pose(6.0, 4.0))
    for radius in (1000.0, 0.8):
        rm, chk = make_roadmap(forklift(radius=radius), [box])
        calls, sampled = [], []
        rm._valid = lambda *q: calls.append(q) or chk.is_valid(*q)  # noqa: E731
        whole_curve = rm.space.interpolate_batch
        rng = np.random.default_rng(1)
        long_refused = 0
        for _ in range(150):
            a = (rng.uniform(1, 11), rng.uniform(1, 7), rng.uniform(-math.pi, math.pi))
            b = (rng.uniform(1, 11), rng.uniform(1, 7), rng.uniform(-math.pi, math.pi))
            a, b = rm.space.normalize(a), rm.space.normalize(b)
            whole = all(chk.is_valid(*q) for q in whole_curve(a, b, rm.resolution).tolist())
            calls.clear(), sampled.clear()
            rm.space.interpolate_batch = lambda *args: sampled.append(args) or whole_curve(*args)  # noqa: E731
            assert rm.curve_free(a, b) == whole, (radius, a, b)
            del rm.space.interpolate_batch
            if not whole and rm.space.steps(a, b, rm.resolution) > 10_000:
                assert not sampled and len(calls) <= 1000, (radius, a, b, len(calls))
                long_refused += 1
        if radius == 1000.0:
            assert long_refused >= 50
