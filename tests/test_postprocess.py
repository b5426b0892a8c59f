"""Post-processing (asymov_ompl/plan/postprocess.py) on GHTP-3 instance (1) plans: never makes a
valid plan invalid or longer, removes redundant motions a person would remove, keeps every
trajectory's ends, and does not depend on OMPL's random-number history.

The plans come from real planner runs (one subprocess per seed, run in parallel; the roadmap cache
is shared by the test modules of a session).
"""
from __future__ import annotations

import copy
import json
import math
import subprocess
import sys

import pytest

from asymov_ompl.plan import postprocess as pp
from asymov_ompl.checker.validate import load_inputs, validate_plan
from asymov_ompl.plan.plan_io import unscheduled
from asymov_ompl.roadmaps.spaces import make_space
from asymov_ompl.scene.loader import load_scene
from asymov_ompl.symbolic.task import load_task

from support import DOMAIN, PROBLEM, ROOT, SCENE1
SEEDS = (1, 2, 3)


def asymov(*args) -> list[str]:
    return [sys.executable, "-m", "asymov_ompl.cli", *map(str, args)]


@pytest.fixture(scope="module")
def plans(tmp_path_factory):
    """{seed: plan document} from `asymov plan ... --json`, as the search found it, as a sequential
    plan (format 1: post-processing works on those; the schedule is made after it)."""
    cache = tmp_path_factory.getbasetemp() / "asymov-roadmaps"
    out = tmp_path_factory.mktemp("plans")
    usage = subprocess.run(asymov("plan", "--help"), cwd=ROOT, capture_output=True, text=True).stdout
    raw = ["--no-postprocess"] if "--no-postprocess" in usage else []
    procs = {s: subprocess.Popen(asymov("plan", DOMAIN, PROBLEM, SCENE1, "--seed", s, "--json", out / f"{s}.json",
                                        "--roadmap-cache", cache, "--quiet", *raw),
                                 cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for s in SEEDS}
    docs = {}
    for s, p in procs.items():
        _, err = p.communicate(timeout=600)
        assert p.returncode == 0, err
        docs[s] = unscheduled(json.loads((out / f"{s}.json").read_text()))
    return docs


@pytest.fixture(scope="module")
def world():
    scene = load_scene(SCENE1)
    return scene, load_task(DOMAIN, PROBLEM, scene)


@pytest.fixture(scope="module")
def processed(plans, world):
    scene, task = world
    return {s: pp.postprocess(doc, task, scene) for s, doc in plans.items()}


def motions(doc):
    return [(i, s) for i, s in enumerate(doc["plan"]) if s["motion"]]


def actions(doc):
    return [(s["action"], s["args"]) for s in doc["plan"]]


@pytest.mark.parametrize("seed", SEEDS)
def test_postprocessing_keeps_the_plan_valid_and_never_longer(plans, processed, world, seed):
    scene, task = world
    before, (after, stats) = plans[seed], processed[seed]
    assert validate_plan(before, load_inputs(DOMAIN, PROBLEM, scene)).valid
    assert validate_plan(after, load_inputs(DOMAIN, PROBLEM, scene)).valid
    assert not stats["fallback"]
    assert stats["plan_length_before"] == len(before["plan"]) and stats["plan_length_after"] == len(after["plan"])
    assert stats["plan_length_after"] <= stats["plan_length_before"]
    assert stats["path_length_before"] == pytest.approx(pp.plan_path_length(before))
    assert stats["path_length_after"] == pytest.approx(pp.plan_path_length(after))
    assert stats["path_length_after"] <= stats["path_length_before"]
    for (_, a), (_, b) in zip(motions(before), motions(after)):  # and no single motion gets longer
        assert pp.path_length(b["motion"]["path"]) <= pp.path_length(a["motion"]["path"]) + 1e-9
    assert after["postprocess"] == stats and after["stats"]["plan_length"] == len(after["plan"])
    assert plans[seed] == before  # the input is not modified


def test_smoothing_shortens_and_keeps_the_ends_and_the_resolution(plans, processed, world):
    scene, _ = world
    total_gain = 0.0
    for seed in SEEDS:
        before, (after, stats) = plans[seed], processed[seed]
        assert actions(after) == actions(before)  # a plan of the planner has nothing redundant
        for (_, a), (_, b) in zip(motions(before), motions(after)):
            pa, pb = a["motion"]["path"], b["motion"]["path"]
            assert pb[0] == pa[0] and pb[-1] == pa[-1]
            step = max(math.hypot(q[0] - p[0], q[1] - p[1]) for p, q in zip(pb, pb[1:]))
            res = (scene.transfer if b["motion"]["roadmap"] == "TA" else scene.transit).resolution
            assert step <= res + 1e-6
        assert stats["smoothed_motions"] > 0
        total_gain += stats["path_length_before"] - stats["path_length_after"]
    assert total_gain > 1.0  # metres over the three plans: the roadmap paths do have detours


def test_a_transit_there_and_back_is_removed(plans, world):
    scene, task = world
    doc = copy.deepcopy(plans[1])
    i, there = next((i, s) for i, s in motions(doc) if s["action"] == "TRANSIT" and i > 0)
    r, p1, p2 = there["args"]
    back = {"action": "TRANSIT", "args": [r, p2, p1],
            "motion": dict(there["motion"], path=there["motion"]["path"][::-1])}
    doc["plan"][i:i] = [copy.deepcopy(there), back]
    assert validate_plan(doc, load_inputs(DOMAIN, PROBLEM, scene)).valid  # a valid plan, two actions too long
    new, stats = pp.postprocess(doc, task, scene)
    assert stats["removed_actions"] == 2 and not stats["fallback"]
    assert actions(new) == actions(plans[1])
    assert validate_plan(new, load_inputs(DOMAIN, PROBLEM, scene)).valid


def test_two_transits_in_a_row_are_merged(plans, world):
    """start -> (grasp of S at stack-3-1) -> (grasp of S at stack-1-3) becomes one TRANSIT."""
    scene, task = world
    doc = copy.deepcopy(plans[1])
    space = make_space(scene.robot("R"), scene.workspace)
    first = doc["plan"][0]
    start, goal = first["motion"]["path"][0], first["motion"]["path"][-1]
    via = [(s["args"][1], s["motion"]["path"][0]) for _, s in motions(doc)[1:] if s["action"] == "TRANSIT"]
    for position, q in via:  # grasp configurations the plan used; the first whose detour is valid
        legs = [space.interpolate_batch(start, q, 0.05).tolist(), space.interpolate_batch(q, goal, 0.05).tolist()]
        legs[0][0], legs[0][-1], legs[1][0], legs[1][-1] = start, q, q, goal
        detour = [{"action": "TRANSIT", "args": ["R", first["args"][1], position],
                   "motion": {"robot": "R", "roadmap": "TI", "path": legs[0]}},
                  {"action": "TRANSIT", "args": ["R", position, first["args"][2]],
                   "motion": {"robot": "R", "roadmap": "TI", "path": legs[1]}}]
        candidate = copy.deepcopy(doc)
        candidate["plan"][0:1] = detour
        if validate_plan(candidate, load_inputs(DOMAIN, PROBLEM, scene)).valid and position != first["args"][2]:
            break
    else:
        pytest.skip("no valid detour through the plan's grasp configurations")
    new, stats = pp.postprocess(candidate, task, scene)
    assert stats["merged_motions"] == 1 and stats["removed_actions"] == 1 and not stats["fallback"]
    assert actions(new) == actions(plans[1])
    path = new["plan"][0]["motion"]["path"]
    assert path[0] == start and path[-1] == goal
    assert pp.path_length(path) <= pp.path_length(legs[0]) + pp.path_length(legs[1])
    assert validate_plan(new, load_inputs(DOMAIN, PROBLEM, scene)).valid


def test_a_smoothed_path_the_validator_rejects_is_reverted(plans, world, monkeypatch):
    scene, task = world
    jump = lambda path, *_: [path[0], path[-1]]  # "shorter", but teleports: the validator says no
    monkeypatch.setattr(pp, "_shorten", jump)
    new, stats = pp.postprocess(plans[1], task, scene)
    assert not stats["fallback"] and stats["smoothed_motions"] == 0
    assert stats["reverted_motions"] == len(motions(plans[1]))
    assert new["plan"] == plans[1]["plan"]


def test_a_plan_that_does_not_replay_comes_back_unchanged(plans, world):
    scene, task = world
    doc = copy.deepcopy(plans[1])
    del doc["plan"][1]  # the TAKE_FROM: the TRANSFER after it is not applicable
    new, stats = pp.postprocess(doc, task, scene)
    assert stats["fallback"] and "symbolic replay" in stats["fallback_reason"]
    assert new["plan"] == doc["plan"]


def test_the_result_does_not_depend_on_the_rng_history(plans, world, processed):
    """In one process, after OMPL's RNG has been used in between: the same plan again."""
    scene, task = world
    from ompl import util as ou

    for _ in range(5):
        ou.RNG().uniform01()
    again, _ = pp.postprocess(plans[2], task, scene)
    assert again["plan"] == processed[2][0]["plan"]


def test_shortening_stops_at_its_budget_and_the_later_motions_keep_their_paths(plans, processed, world):
    """One OMPL call shortens a path and nothing stops it midway; a very small turning radius made
    post-processing run for minutes under any --time-limit. Past its budget, the motions left keep
    the search's paths (counted), and the plan is still validated."""
    scene, task = world
    before = plans[1]
    after, stats = pp.postprocess(before, task, scene, budget_s=0.0)
    n = len(motions(before))
    assert stats["unsmoothed_motions"] == n and stats["smoothed_motions"] == 0 and not stats["fallback"]
    assert [s["motion"]["path"] for _, s in motions(after)] == [s["motion"]["path"] for _, s in motions(before)]
    assert validate_plan(after, load_inputs(DOMAIN, PROBLEM, scene)).valid
    assert processed[1][1]["unsmoothed_motions"] == 0  # the default budget: GHTP-3 is far from it


def test_a_path_of_many_states_is_shortened_from_a_thinned_copy(plans, world, monkeypatch):
    """The simplifier's vertex collapsing costs the square of the states it is given: a path
    longer than MAX_SIMPLIFY_STATES is given every k-th state (ends kept). Shortened so, the plan
    is still valid, its paths no longer, their ends where they were."""
    scene, task = world
    monkeypatch.setattr(pp, "MAX_SIMPLIFY_STATES", 20)
    given = []
    real = pp._thinned
    monkeypatch.setattr(pp, "_thinned", lambda path, most: given.append(len(real(path, most))) or real(path, most))
    before = plans[2]
    after, stats = pp.postprocess(before, task, scene)
    assert given and max(given) <= 20 and stats["smoothed_motions"] > 0
    assert validate_plan(after, load_inputs(DOMAIN, PROBLEM, scene)).valid
    for (_, a), (_, b) in zip(motions(before), motions(after)):
        assert b["motion"]["path"][0] == a["motion"]["path"][0] and b["motion"]["path"][-1] == a["motion"]["path"][-1]
        assert pp.path_length(b["motion"]["path"]) <= pp.path_length(a["motion"]["path"]) + 1e-9


def test_two_motions_of_one_robot_with_the_other_robots_action_between_are_merged(tmp_path):
    """Two fork-lifts (domains/ghtp3-two, seed 1): the first robot's first TRANSIT split in two
    through another of its grasp configurations, with the other robot's next action between the
    halves. The halves are successive motions of one robot, so they are merged (a probe's
    two-robot plan kept such a pointless extra motion), and the plan stays valid; nothing moves
    across when the validator's word is no."""
    g = ROOT / "domains"
    domain, problem, scene_file = g / "ghtp3" / "domain.pddl", g / "ghtp3-two" / "problem.pddl", g / "ghtp3-two" / "scene.yaml"
    out = tmp_path / "plan.json"
    run = subprocess.run(asymov("plan", domain, problem, scene_file, "--seed", 1, "--json", out, "--no-postprocess",
                                "--roadmap-cache", tmp_path / "cache", "--quiet"),
                         cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    doc = unscheduled(json.loads(out.read_text()))
    scene = load_scene(scene_file)
    task, check = load_task(domain, problem, scene), load_inputs(domain, problem, scene)
    plan = doc["plan"]
    first = plan[0]
    robot = first["args"][0]
    assert first["action"] == "TRANSIT" and robot not in plan[1]["args"]  # the other robot acts next
    space = make_space(scene.robot(robot), scene.workspace)
    start, goal = first["motion"]["path"][0], first["motion"]["path"][-1]
    via = [(s["args"][1], s["motion"]["path"][0]) for s in plan[2:]
           if s["action"] == "TRANSIT" and s["args"][0] == robot and s["args"][1] != first["args"][2]]
    for position, q in via:
        legs = [space.interpolate_batch(start, q, 0.05).tolist(), space.interpolate_batch(q, goal, 0.05).tolist()]
        legs[0][0], legs[0][-1], legs[1][0], legs[1][-1] = start, q, q, goal
        halves = [{"action": "TRANSIT", "args": [robot, first["args"][1], position],
                   "motion": {"robot": robot, "roadmap": "TI", "path": legs[0]}},
                  {"action": "TRANSIT", "args": [robot, position, first["args"][2]],
                   "motion": {"robot": robot, "roadmap": "TI", "path": legs[1]}}]
        candidate = dict(doc, plan=[halves[0], plan[1], halves[1], *plan[2:]])
        if validate_plan(candidate, check).valid:
            break
    else:
        pytest.skip("no valid detour through the robot's grasp configurations")
    new, stats = pp.postprocess(candidate, task, scene)
    assert stats["merged_motions"] == 1 and stats["removed_actions"] == 1 and not stats["fallback"]
    assert actions(new) == actions(doc)  # (here the merged motion goes where the first half was)
    path = new["plan"][0]["motion"]["path"]
    assert path[0] == start and path[-1] == goal
    assert validate_plan(new, check).valid
    # without the validator's word (or past the budget), nothing moves across the other's action
    steps, removed, merges = pp._reduce(copy.deepcopy(candidate["plan"]), task, lambda plan: False)
    assert (removed, merges) == (0, 0) and steps == candidate["plan"]
