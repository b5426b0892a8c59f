"""The search where geometry changes the plan: GHTP-3 instances (2) and (3), and a problem with no
plan (issue 3). Each run is a fresh process (OMPL's seed only takes effect before its first sampler).
"""
import json

import pytest

from asymov_ompl.scene.loader import load_scene
from asymov_ompl.symbolic.task import load_task
from support import DOMAIN, GHTP, PROBLEM, asymov


def plan(scene, seed, out, *extra):
    return asymov("plan", DOMAIN, PROBLEM, scene, "--seed", seed, "--json", out, "--roadmap-cache", "off", "--quiet",
                  *extra)


def carries_of_b_past_occupied_stack2(doc, scene_path):
    """(index, action) of every transfer of the big disk between a stack-1 and a stack-3 position
    made while stack-2 holds a disk, found by replaying the plan symbolically."""
    scene = load_scene(scene_path)
    task = load_task(DOMAIN, PROBLEM, scene)
    state = task.init
    bad = []
    for i, step in enumerate(doc["plan"]):
        a = task.action(step["action"], tuple(step["args"]))
        assert a is not None and a.applicable(state), step
        if a.name == "transfer" and a.args[0] == "r-b":
            ends = {task.vocabulary.positions[p].site.rsplit("-", 1)[0] for p in a.args[1:3]}
            occupied = any(atom[0] == "on" and atom[2].startswith("p-") and "-pl-stack-2-" in atom[2]
                           for atom in state.atoms)
            if ends == {"stack-1", "stack-3"} and occupied:
                bad.append((i, step["args"][:3]))
        state = a.apply(state)
    assert task.is_goal(state)
    return bad


@pytest.mark.parametrize("seed", [0, 1])
def test_instance3_plans_around_the_obstacle(seed, tmp_path):
    scene = GHTP / "scene-3.yaml"
    out = tmp_path / "out.json"
    r = plan(scene, seed, out)
    assert r.returncode == 0, r.stderr
    doc = json.loads(out.read_text())
    assert doc["solved"] and len(doc["plan"]) == 44, [s["action"] for s in doc["plan"]]
    assert carries_of_b_past_occupied_stack2(doc, scene) == []
    st = doc["stats"]
    assert st["expansions"] >= 1 and st["validations_failed"] >= 1  # geometry did change the plan
    v = asymov("validate", DOMAIN, PROBLEM, scene, out, timeout=300)
    assert v.returncode == 0, v.stdout


def test_instance2_empty_roadmaps_give_the_28_action_plan(tmp_path):
    out = tmp_path / "out.json"
    r = plan(GHTP / "scene-2.yaml", 2, out)
    assert r.returncode == 0, r.stderr
    doc = json.loads(out.read_text())
    assert len(doc["plan"]) == 28
    assert doc["stats"]["expansions"] >= 1 and doc["inputs"]["precompute"] is False


def test_no_plan_ends_with_exit_1_and_an_explanation(tmp_path):
    # close the corridor of instance (3): no disk can reach stack-3 any more
    s = (GHTP / "scene-3.yaml").read_text()
    s = s.replace("pose: {x: 6.0, y: 1.05}\n    shape: {box: {size: [0.8, 2.1, 1.0]}}",
                  "pose: {x: 6.0, y: 2.0}\n    shape: {box: {size: [0.8, 4.0, 1.0]}}")
    s = s.replace("pose: {x: 6.0, y: 6.95}\n    shape: {box: {size: [0.8, 2.1, 1.0]}}",
                  "pose: {x: 6.0, y: 6.0}\n    shape: {box: {size: [0.8, 4.0, 1.0]}}")
    scene = tmp_path / "closed.yaml"
    scene.write_text(s)
    out = tmp_path / "out.json"
    r = plan(scene, 0, out, "--max-steps", 120)
    assert r.returncode == 1, r.stdout + r.stderr
    # stack-2 is in the wall: its grasp positions have no node, so the motions there are apart
    # from the start, and the corridor's closure is proven; no plan is left to validate (the run
    # ended at its step limit when the task planner still routed through stack-2)
    why = ("the search space is exhausted: the task planner finds no plan from the initial state with the "
           "126 motions the static world provably rules out left out (their ends separated, or an end with no "
           "configuration free of it)")
    assert f"asymov: no plan: {why}" in r.stderr
    doc = json.loads(out.read_text())
    assert doc["solved"] is False and doc["plan"] == [] and doc["reason"] == why
    assert doc["stats"]["steps"] <= 5 and doc["stats"]["expansions"] == 0


def test_a_carry_the_static_world_forbids_ends_the_search_without_growing_roadmaps(tmp_path):
    """GHTP-3 (1) with a wall between stack-1 and the others whose gap (1.5 m) the big disk
    (1.8 m) cannot pass, roadmap expansion on: no plan exists. The search proves the carries
    apart before growing anything and ends exhausted; it ran to its 5,000-step limit before (and
    to the time limit when the proof was made but a state without a plan still called for
    expansions)."""
    from test_knowledge import WALL_GAP

    scene = tmp_path / "gap.yaml"
    scene.write_text((GHTP / "scene-1.yaml").read_text().replace("obstacles: []", WALL_GAP))
    out = tmp_path / "out.json"
    r = plan(scene, 0, out, "--expansion", "--time-limit", 120)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "no plan: the search space is exhausted" in r.stderr
    doc = json.loads(out.read_text())
    assert doc["stats"]["expansions"] == 0 and doc["stats"]["steps"] < 200, doc["stats"]
    assert doc["inputs"]["expansion"] is True
