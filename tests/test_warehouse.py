"""domains/warehouse, a problem written from the docs alone: DRUM-B lies deep in an alcove whose
mouth DRUM-A fills, and the grasp positions at DRUM-A's shelf have nodes on both sides of it. The
fork-lift must take DRUM-A out of the way first, and the search must not wander the positions that
share those nodes (`GeometricKnowledge.bet_side`): before the bet, seed 0 took 1,361 steps for
this 12-action plan (its state space has 2,640 states), most of them motions between the grasp
positions of the three drums at shelf-a, which the task planner took for a way into the alcove.

Every run is a fresh process (OMPL's seed only takes effect before its first sampler).
"""
import json

import pytest

from support import ROOT, asymov

WAREHOUSE = ROOT / "domains" / "warehouse"


@pytest.fixture(scope="module")
def plan(tmp_path_factory):
    out = tmp_path_factory.mktemp("warehouse") / "out.json"
    r = asymov("plan", WAREHOUSE / "domain.pddl", WAREHOUSE / "problem.pddl", WAREHOUSE / "scene.yaml",
               "--seed", 0, "--json", out, "--roadmap-cache", "off")
    return r, json.loads(out.read_text()) if out.exists() else None


def test_the_drum_in_the_alcoves_mouth_is_moved_before_the_drum_behind_it_is_taken(plan):
    r, doc = plan
    assert r.returncode == 0, r.stderr
    assert "validated" in r.stdout
    picks = [s["args"][4] for s in doc["plan"] if s["action"] == "PICK"]
    assert "DRUM-A" in picks and picks.index("DRUM-A") < picks.index("DRUM-B")
    assert {s["args"][4] for s in doc["plan"] if s["action"] == "UNLOAD"} == {"DRUM-B", "DRUM-C"}


def test_the_search_goes_straight_once_it_knows_the_drum_cuts_the_alcove_off(plan):
    """A few dozen steps, not the thousand it took when the heuristic sent the robot from one
    grasp position at shelf-a to another (steps are the same on every machine for a seed)."""
    _, doc = plan
    assert doc["stats"]["plan_length"] == 12
    assert doc["stats"]["steps"] <= 100, doc["stats"]["steps"]
