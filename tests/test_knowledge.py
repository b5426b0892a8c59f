"""What the search tells the task planner about blockers is proven, never a guess of a sparse
roadmap (oracle/knowledge.py, geometry/separation.py). Scene 3's big disk cannot pass a disk on
stack-2, but the medium disk and the robot alone pass beside the big one there (0.2 m to spare):
a fact saying otherwise made earlier versions find 52-action plans instead of 44."""

import numpy as np
import pytest

from asymov_ompl.geometry.separation import SeparationGrid, disc_centres, inscribed_disc
from asymov_ompl.roadmaps.roadmap_set import RoadmapSet
from asymov_ompl.scene.loader import load_scene
from asymov_ompl.scene.model import Pose, Shape
from asymov_ompl.oracle.knowledge import BLOCKED, GeometricKnowledge
from asymov_ompl.symbolic.effects import Motion
from asymov_ompl.symbolic.state import SymbolicState
from asymov_ompl.symbolic.task import load_task
from support import GHTP as GHTP3


@pytest.fixture(scope="module", params=[3, 4], ids=["scene-3", "scene-4"])
def knowledge(request):
    scene = load_scene(GHTP3 / f"scene-{request.param}.yaml")
    task = load_task(GHTP3 / "domain.pddl", GHTP3 / "problem.pddl", scene)
    rset = RoadmapSet(scene, task.vocabulary, 0, None)
    rset.build(precompute=False)  # the positions' nodes only: the proofs need no roadmap
    return request.param, GeometricKnowledge(task, rset)


def learn(k, entity, obj, site):
    start, goal = ("p-r-ti-start", "p-r-ti-start") if entity == "r" else (f"p-{entity}-ta-ti-stack-1-1",) * 2
    k.observe(Motion(entity, start, goal, "ti" if entity == "r" else "ta"), (obj,), {obj: site})
    k.refresh()
    return {f for f in k.facts if f[1] == entity and f[4] == obj}


def test_a_disk_on_stack2_separates_the_big_disks_carry_in_scene3_only(knowledge):
    n, k = knowledge
    facts = learn(k, "r-b", "s", "stack-2-1")
    across = (BLOCKED, "r-b", "p-r-b-ta-ti-stack-1-1", "p-r-b-ta-ti-stack-3-1", "s", "p-s-pl-stack-2-1")
    if n == 3:
        assert across in facts and k.allows(Motion("r-b", across[2], across[3], "ta"), SymbolicState()) is True
        assert not k.allows(Motion("r-b", across[2], across[3], "ta"), SymbolicState({("on", "s", "p-s-pl-stack-2-1")}))
        # brought above S to be put on it, B is held over S (the collision rule): not blocked
        assert facts and all(not f[p].endswith(("stack-2-2", "stack-2-3")) for f in facts for p in (2, 3))
    else:  # scene 4: B passes beside a disk on stack-2 by the tight manoeuvre: no crossing is proven
        assert across not in facts
        assert all("stack-2" in f[2] or "stack-2" in f[3] for f in facts)  # only B put where S stands


@pytest.mark.parametrize("entity", ["r-m", "r-s", "r"])
def test_nothing_is_proven_against_what_passes_beside_B(knowledge, entity):
    _, k = knowledge
    assert learn(k, entity, "b", "stack-2-1") == set()
    ck = (k.rset.key_of(entity), "b", "stack-2-1")
    assert ck in k.candidates and ck not in k.confirmed  # observed and examined, not confirmed


def test_the_grid_proves_a_gap_narrower_than_the_disc_and_nothing_about_a_wider_one():
    scene = load_scene(GHTP3 / "scene-3.yaml")
    # the walls alone: a 3.8 m corridor; a disc of radius 1.85 cannot pass it, one of 1.85 - 2h can
    blocked = SeparationGrid(scene.workspace, scene.obstacles, 1.91, 0.025)
    passing = SeparationGrid(scene.workspace, scene.obstacles, 1.85, 0.025)
    west, east = np.array([[3.0, 4.0]]), np.array([[9.0, 4.0]])
    assert blocked.labels_at(west) and blocked.labels_at(east)
    assert not blocked.labels_at(west) & blocked.labels_at(east)
    assert passing.labels_at(west) == passing.labels_at(east)


def test_inscribed_disc_and_its_centres():
    box = Shape("box", (1.0, 0.6, 0.5), at=Pose(0.3, 0.0))
    disk = Shape("cylinder", radius=0.9, height=0.15, at=Pose(1.8, 0.0))
    assert inscribed_disc([box]) == (0.3, 0.3, 0.0)
    assert inscribed_disc([box, disk]) == (0.9, 1.8, 0.0)
    c = disc_centres(np.array([[1.0, 2.0, np.pi / 2]]), (0.9, 1.8, 0.0))
    assert np.allclose(c, [[1.0, 3.8]])


def test_a_passage_narrower_than_the_resolution_is_told_only_after_the_roadmap_grew(knowledge):
    """Scene 4's gap beside M leaves B 0.08 m a side (0.03 beyond the 0.05 margin): possible, so
    not proven blocked, but narrower than the 0.1 m resolution: admitted after two expansions.
    Scene 3's medium disk beside B (0.15 beyond the margin) is never admitted."""
    n, k = knowledge
    if n == 4:
        across = (BLOCKED, "r-b", "p-r-b-ta-ti-stack-1-1", "p-r-b-ta-ti-stack-3-1", "m", "p-m-pl-stack-2-1")
        assert across not in learn(k, "r-b", "m", "stack-2-1")
        key = k.rset.key_of("r-b")
        k.rset.expand([key])
        k.refresh()
        assert across not in k.facts
        k.rset.expand([key])
        k.refresh()
        assert across in k.facts
    else:
        key = k.rset.key_of("r-m")
        assert learn(k, "r-m", "b", "stack-2-1") == set()
        k.rset.expand([key])
        k.rset.expand([key])
        k.refresh()
        assert not {f for f in k.facts if f[1] == "r-m" and f[4] == "b"}


@pytest.fixture(scope="module")
def two_robots():
    two = GHTP3.parent / "ghtp3-two"
    scene = load_scene(two / "scene.yaml")
    task = load_task(GHTP3 / "domain.pddl", two / "problem.pddl", scene)
    rset = RoadmapSet(scene, task.vocabulary, 0, None)
    rset.build(precompute=False)
    return GeometricKnowledge(task, rset)


def test_another_robots_load_held_over_a_stack_is_learned_its_body_is_not(two_robots):
    """R holds S over stack-3-2: wherever R stands at that grasp, S is there, so R2 cannot bring B
    to stack-3-1 beneath it (S is not just taken from that column by R2's load). R's body alone
    differs from node to node: nothing is learned from it."""
    k = two_robots
    held = SymbolicState({("on", "r-s", "p-r-s-ta-ti-stack-3-2"), ("on", "r", "p-r-ti-start")})
    goal = "p-r2-b-ta-ti-stack-3-1"
    move = Motion("r2-b", "p-r2-b-ta-ti-stack-1-1", goal, "ta")
    k.observe(move, ("r-s",), {}, held)
    k.refresh()
    fact = (BLOCKED, "r2-b", "p-r2-b-ta-ti-stack-1-1", goal, "r-s", "p-r-s-ta-ti-stack-3-2")
    assert fact in k.facts
    assert not k.allows(move, held) and k.allows(move, SymbolicState({("on", "r-s", "p-r-s-ta-ti-stack-1-1")}))
    # from stack-3 itself B may have been just taken there: the two loads pass one above the other
    assert not any(f[1] == "r2-b" and f[2].endswith(("stack-3-1", "stack-3-2", "stack-3-3")) and f[4] == "r-s"
                   for f in k.facts)
    before = set(k.candidates)
    k.observe(Motion("r2", "p-r2-ti-start", "p-r2-ti-ta-b-stack-1-1", "ti"), ("r",), {}, held)
    assert set(k.candidates) == before  # a robot's body: no candidate


def test_another_robots_body_in_the_way_is_a_bet_that_the_proven_view_leaves_out(two_robots):
    """R's body at its start blocks R2's transit: no proof (a body differs from node to node), but
    a bet (the search makes it at once): the task planner is told, so its plans move R first (domains/ghtp3-two/scene-3.yaml
    found no plan in 120 s without it); objects get no bet (their proofs are above); the
    improvement phase's view of proven facts leaves it out, and the search may still try it."""
    k = GeometricKnowledge(two_robots.task, two_robots.rset)
    here = SymbolicState({("on", "r", "p-r-ti-start"), ("on", "r2", "p-r2-ti-start"),
                          ("on", "s", "p-s-pl-stack-1-3")})
    away = SymbolicState({("on", "r", "p-r-ti-ta-s-stack-1-3"), ("on", "r2", "p-r2-ti-start")})
    move = Motion("r2", "p-r2-ti-start", "p-r2-ti-ta-b-stack-1-1", "ti")
    bet = (BLOCKED, "r2", "p-r2-ti-start", "p-r2-ti-ta-b-stack-1-1", "r", "p-r-ti-start")
    k.observe(move, ("r",), {}, here)
    assert not k.refresh() and bet not in k.facts and k.allows(move, here)  # observed: nothing
    assert not k.bet(move, ("s",), here) and not k.facts  # an object: no bet
    assert k.bet(move, ("r",), here) and bet in k.facts
    assert not k.bet(move, ("r",), here)  # once
    assert not k.allows(move, here) and k.allows(move, away)
    assert bet not in k.proven_only().facts and k.proven_only().allows(move, here)
    assert not k.proven_impossible(move, here)


def test_a_position_split_by_a_wall_is_reachable_only_on_the_robots_side():
    """domains/relay: the counter's grasps lie on both sides of the wall, so position by position
    R1's carry from the counter to an east stack looks possible; R1 can only ever be in the west
    components, so it is apart (and told so when the roadmaps are fixed), while R2's is not."""
    relay = GHTP3.parent / "relay"
    scene = load_scene(relay / "scene.yaml")
    task = load_task(relay / "domain.pddl", relay / "problem.pddl", scene)
    rset = RoadmapSet(scene, task.vocabulary, 1, None)
    rset.build(precompute=True)
    counter_east = [("r1-d1", "p-r1-d1-ta-ti-counter-1", "p-r1-d1-ta-ti-stack-e1-1"),
                    ("r2-d1", "p-r2-d1-ta-ti-counter-1", "p-r2-d1-ta-ti-stack-e1-1")]
    (e1, c1, s1), (e2, c2, s2) = counter_east
    assert rset.position_components(c1) & rset.position_components(s1)  # per position: "connected"
    assert not rset.connected(c1, s1) and rset.connected(c2, s2)
    assert rset.connected("p-r1-d1-ta-ti-stack-w1-1", c1)  # R1 does bring D1 to the counter
    fixed = GeometricKnowledge(task, rset, fixed_roadmaps=True)
    assert (e1, c1, s1) in fixed.apart and (e2, c2, s2) not in fixed.apart
    m = Motion(e1, c1, s1, "ta")
    assert fixed.proven_impossible(m, SymbolicState()) and not fixed.allows(m, SymbolicState())
    assert ("asymov-apart", e1, c1, s1) in fixed.facts and "asymov-apart" in fixed.predicates()[1]
    assert GeometricKnowledge(task, rset).apart == frozenset()  # roadmaps that may grow: not told
    assert not rset.all_connected()  # the quick test for "every motion connected" (the heuristic's)


def test_all_connected_holds_only_where_every_motion_is_connected(knowledge):
    """The heuristic skips the per-motion connectivity penalty when `all_connected` says so: then
    every motion of the task must be connected (relay, above: it is not, and all_connected says
    False)."""
    _, k = knowledge
    rset, task = k.rset, k.task
    motions = [m for m in map(task.effect, task.actions) if isinstance(m, Motion)]
    assert rset.all_connected()
    assert all(rset.connected(m.start, m.goal) for m in motions)


DOOR_GRASP = "p-r-ti-ta-d-stack-door-1"  # domains/door-block: R's grasp of D in the door


def door_block_knowledge():
    """domains/door-block's knowledge once D in the door was seen blocking R's way from its grasp
    to the dock; R's roadmap, and the nodes of that grasp on the near and the far side."""
    root = GHTP3.parent / "door-block"
    scene = load_scene(root / "scene.yaml")
    task = load_task(GHTP3.parent / "doorway" / "domain.pddl", root / "problem.pddl", scene)
    rset = RoadmapSet(scene, task.vocabulary, 0, None)
    rset.build(precompute=False)
    k = GeometricKnowledge(task, rset)
    k.observe(Motion("r", DOOR_GRASP, "p-r-ti-dock", "ti"), ("d",), {"d": "stack-door-1"})
    k.refresh()
    key = rset.key_of("r")
    nodes = sorted(rset.position_nodes(DOOR_GRASP))
    xs = rset.roadmaps[key].states[nodes, 0]
    near, far = [n for n, x in zip(nodes, xs) if x < 7.8], [n for n, x in zip(nodes, xs) if x > 8.2]
    assert near and far
    return k, key, near, far


def test_a_mover_beside_the_disk_in_the_door_is_separated_from_the_dock_the_far_side_is_not():
    """domains/door-block: the grasp position of D in the door has nodes on both sides of the wall,
    so D separates no pair of positions as a whole; the side the robot stands on is proven cut
    from the dock (issue 14 part 1), the far side is not, and D elsewhere cuts nothing."""
    k, key, near, far = door_block_knowledge()
    m = Motion("r", DOOR_GRASP, "p-r-ti-dock", "ti")
    door = SymbolicState({("on", "d", "p-d-pl-stack-door-1")})
    assert not k.proven_impossible(m, door)  # the position as a whole is not separated
    at = lambda n, site: (("d", ("site", site)), ("r", ("node", key, n)))  # noqa: E731
    assert all(k.separated_here(m, at(n, "stack-door-1")) for n in near)
    assert not any(k.separated_here(m, at(n, "stack-door-1")) for n in far)
    assert not any(k.separated_here(m, at(n, "stack-aside-1")) for n in near)


def test_a_mover_cut_off_where_it_stands_is_bet_cut_off_from_every_position_while_the_object_stays():
    """domains/door-block, as above: R beside D in the door, on the near side, is cut off from
    the dock. Knowing only that the grasp position of D (nodes on both sides) is not cut off as a
    whole, the task planner would send R there and on to the dock. The bet (`bet_side`): while D
    stands in the door, R reaches the dock from none of its positions, the grasp position of D
    included; a bet, told to the task planner (`allows`) but not to the improvement phase
    (ProvenView), nor the search's proof (`proven_impossible`). From the far side nothing is bet."""
    k, key, near, far = door_block_knowledge()
    near, far, split = near[0], far[0], DOOR_GRASP
    m = Motion("r", "p-r-ti-start", "p-r-ti-dock", "ti")
    at = lambda n: (("d", ("site", "stack-door-1")), ("r", ("node", key, n)))  # noqa: E731
    door = SymbolicState({("on", "d", "p-d-pl-stack-door-1")})
    aside = SymbolicState({("on", "d", "p-d-pl-stack-aside-1")})
    onward = Motion("r", split, "p-r-ti-dock", "ti")
    assert k.allows(onward, door)  # before: the grasp position of D joins the dock
    assert not k.bet_side(Motion("r", split, "p-r-ti-dock", "ti"), at(far))  # the far side: not cut off
    assert k.bet_side(Motion("r", split, "p-r-ti-dock", "ti"), at(near))
    assert not k.allows(onward, door) and not k.allows(m, door)  # from every position, D in the door
    assert k.allows(onward, aside) and k.allows(m, aside)  # D elsewhere: nothing bet
    assert not k.proven_impossible(onward, door)  # not a proof: the search still may try it
    assert k.proven_only().allows(onward, door)  # the improvement phase's view leaves it out
    assert not k.bet_side(Motion("r", split, "p-r-ti-dock", "ti"), at(near))  # once: nothing new


WALL_GAP = """obstacles:
  - name: wall-lo
    pose: {x: 4.25, y: 1.625}
    shape: {box: {size: [0.2, 3.25, 1.0]}}
  - name: wall-hi
    pose: {x: 4.25, y: 6.375}
    shape: {box: {size: [0.2, 3.25, 1.0]}}"""  # a wall between stack-1 and the others, a gap of 1.5 m


def test_ends_the_static_world_separates_are_apart_for_good_and_only_those(tmp_path):
    """GHTP-3 (1) with a wall whose gap (1.5 m) the big disk (1.8 m) cannot pass: its carry from
    stack-1 to stack-3 is proven impossible whatever the roadmaps become (issue 14 part 2); the
    robot alone and the small disk pass, so nothing is said of them. Each motion is tried once."""
    scene_file = tmp_path / "scene.yaml"
    scene_file.write_text((GHTP3 / "scene-1.yaml").read_text().replace("obstacles: []", WALL_GAP))
    scene = load_scene(scene_file)
    task = load_task(GHTP3 / "domain.pddl", GHTP3 / "problem.pddl", scene)
    rset = RoadmapSet(scene, task.vocabulary, 0, None)
    rset.build(precompute=False)
    k = GeometricKnowledge(task, rset)
    big = Motion("r-b", "p-r-b-ta-ti-stack-1-1", "p-r-b-ta-ti-stack-3-1", "ta")
    small = Motion("r-s", "p-r-s-ta-ti-stack-1-3", "p-r-s-ta-ti-stack-3-1", "ta")
    alone = Motion("r", "p-r-ti-ta-b-stack-1-1", "p-r-ti-ta-b-stack-3-1", "ti")
    assert k.settled and k.allows(big, task.init)
    assert k.prove_apart([small, alone, big])
    assert k.apart == {("r-b", big.start, big.goal)}
    assert not k.allows(big, task.init) and k.proven_impossible(big, task.init)
    assert k.allows(small, task.init) and k.allows(alone, task.init)
    assert k.settled and k.proven_only().settled
    assert not k.prove_apart([small, alone, big])  # nothing new


def test_motions_to_a_position_without_a_node_are_apart_from_the_start(tmp_path):
    """GHTP-3 (1) with a box over stack-3's surroundings: no grasp configuration at stack-3 is free
    of the static world, so those positions have no node, and positions gain none later. With
    expansion on the task planner used to be told nothing of it (a probe's run kept routing a load
    through such a site until its time limit); the motions to and from them are apart from the
    start, and the search ends exhausted."""
    text = (GHTP3 / "scene-1.yaml").read_text().replace(
        "obstacles: []", "obstacles:\n  - name: pen\n    pose: {x: 9.5, y: 4.0}\n    shape: {box: {size: [3.0, 3.0, 0.5]}}")
    text = text.replace("expansion: false", "expansion: true")
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    scene = load_scene(path)
    task = load_task(GHTP3 / "domain.pddl", GHTP3 / "problem.pddl", scene)
    rset = RoadmapSet(scene, task.vocabulary, 0, None)
    rset.build(precompute=False)
    nodeless = {p for p in task.vocabulary.positions if "stack-3" in p and not rset.position_nodes(p)
                and task.vocabulary.positions[p].roadmap != "pl"}
    assert nodeless and all("stack-3" in p for p in task.vocabulary.positions if not rset.position_nodes(p)
                            and task.vocabulary.positions[p].roadmap != "pl")
    k = GeometricKnowledge(task, rset)  # (roadmaps that grow: fixed_roadmaps False)
    assert k.apart and all(p1 in nodeless or p2 in nodeless for _, p1, p2 in k.apart)
    assert {m for m in k.apart if m[2] in nodeless} == {
        (e, p1, p2) for a in task.actions if isinstance(m := task.effect(a), Motion) and m.goal in nodeless
        for e, p1, p2 in [(m.entity, m.start, m.goal)]}
    from support import asymov
    r = asymov("plan", GHTP3 / "domain.pddl", GHTP3 / "problem.pddl", path, "--time-limit", 120, "--roadmap-cache",
               tmp_path / "cache", timeout=300)
    assert r.returncode == 1 and "the search space is exhausted" in r.stderr, r.stderr
