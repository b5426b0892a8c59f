"""Anytime improvement (`asymov plan --improve S`, docs/search.md "Anytime improvement"): after the
first plan the search goes on for shorter ones, keeping only states with g + 1 < the best length.

Every run is bounded by steps, not seconds (--improve and --time-limit far above what it takes), so
it gives the same plan on any machine. The search core is checked on a scripted geometry where a
first plan can take a detour; the command line on GHTP-3 (1), whose first plan is already the
shortest (GHTP-3 (4), where the improvement does find shorter plans, takes tens of seconds:
docs/search.md)."""
from __future__ import annotations

import json
import random
import re

import pytest

from asymov_ompl.plan.formats import validate_document
from asymov_ompl.scene.loader import load_scene
from asymov_ompl.search.planner import HybridSearch, SearchOptions
from asymov_ompl.search.heuristic import PlanLengthHeuristic
from asymov_ompl.search.stats import SearchStats
from asymov_ompl.symbolic.task import load_task
from asymov_ompl.symbolic.taskplanners import CachedTaskPlanner, make_task_planner
from support import DOMAIN, PROBLEM, SCENE1, asymov
from test_search_core import DOORWAY, PLAN, FakeOracle, names

IMPROVED = re.compile(r"^; improved: (\d+) -> (\d+) actions at (\d+\.\d\d) s$", re.M)


@pytest.mark.parametrize("value", ["-1", "nan", "inf", "soon"])
def test_a_bad_value_is_bad_input_naming_the_option(value):
    r = asymov("plan", DOMAIN, PROBLEM, SCENE1, "--improve", value)
    assert r.returncode == 2, r.stderr
    assert "--improve" in r.stderr and not r.stdout


# --- the search core, on a scripted geometry (tests/test_search_core.py) ------------------------------
@pytest.fixture(scope="module")
def task():
    return load_task(DOORWAY / "domain.pddl", DOORWAY / "problem.pddl", load_scene(DOORWAY / "scene.yaml"))


class Stubborn(FakeOracle):
    """R's first transit (start -> the grasp of D on stack-a) fails its first 3 tries: a search
    may then take a detour by the dock (7 actions) before an expansion lets the direct one pass."""

    def __init__(self, task):
        self.left = 3

        def blocked(geo, m):
            if m.entity == "r" and m.start.endswith("-start") and m.goal.endswith("-stack-a-1") and self.left:
                self.left -= 1
                return ("every path is blocked (scripted)", ())
            return None

        super().__init__(task, blocked)


WARM = {"temperature": 0.3, "epsilon": 0.05, "state_epsilon": 0.05}  # a choice that takes detours often


def search(task, seed, **options):
    """The search on the stubborn geometry, with a warmer choice than the default (which waits
    for the expansion here and never takes the detour): first plans with detours to improve."""
    oracle = Stubborn(task)
    heuristic = PlanLengthHeuristic(task, CachedTaskPlanner(make_task_planner()), oracle)
    opts = SearchOptions(**{"max_steps": 400, "time_limit_s": 600, "expansion": True, **WARM, **options})
    return HybridSearch(task, oracle, heuristic, opts, random.Random(seed), SearchStats()).run()


def test_the_improvement_finds_the_shortest_plan_the_first_one_missed(task):
    """Seeds whose first plan takes the detour: the improvement goes on to the 6-action plan, and
    its record says how it got there; then no state is left that could lead to a shorter one."""
    detours = 0
    for seed in range(12):
        first = search(task, seed)
        told = []
        best = search(task, seed, improve_s=600, on_improve=lambda old, new, t: told.append((old, new, t)))
        imp = best.stats.improve
        assert best.solved and names(best) == PLAN and imp["stopped_by"] == "exhausted"
        assert imp["first_length"] == len(first.steps) and imp["first_steps"] == first.stats.steps
        assert imp["final_length"] == len(PLAN) and best.stats.plan_length == len(PLAN)
        lengths = [n for n, _ in imp["lengths"]]
        assert lengths == [len(first.steps)] + [new for _, new, _ in told]
        assert [(old, new) for old, new, _ in told] == list(zip(lengths, lengths[1:]))
        if len(first.steps) > len(PLAN):
            detours += 1
            assert [t for _, t in imp["lengths"]] == sorted(t for _, t in imp["lengths"])
    assert detours >= 2  # seeds 0, 6 and 10: the test means something


def test_without_improvement_the_search_is_unchanged(task):
    """--improve 0 (the default): the first plan, the same steps, no `improve` record."""
    for seed in (0, 1, 6):
        a, b = search(task, seed), search(task, seed, improve_s=0.0)
        assert names(a) == names(b) and a.stats.steps == b.stats.steps
        assert [o.geo for _, o in a.steps] == [o.geo for _, o in b.steps]
        assert b.stats.improve is None and "improve" not in b.stats.as_dict()


def test_max_steps_ends_the_improvement(task):
    first = search(task, 0)
    assert len(first.steps) > len(PLAN)
    r = search(task, 0, improve_s=600, max_steps=first.stats.steps + 1)
    assert r.solved and r.stats.steps == first.stats.steps + 1 and r.stats.improve["stopped_by"] == "steps"
    assert names(r) == names(first)  # one step more found nothing shorter: the first plan is returned


def test_the_seconds_bound_ends_the_improvement(task):
    first = search(task, 0)
    r = search(task, 0, improve_s=1e-9)  # over before the next step
    assert r.solved and r.stats.steps == first.stats.steps and r.stats.improve["stopped_by"] == "seconds"
    imp = r.stats.improve
    assert names(r) == names(first) and imp["lengths"] == [[len(first.steps), imp["first_time_s"]]]


# --- the command line, a fresh process per run ------------------------------------------------------
SEED, STEPS = 1, 300
STEP_BOUNDED = ("--improve", 600, "--time-limit", 600, "--max-steps", STEPS)  # steps end it, not the clock


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """GHTP-3 (1), seed 1, without --improve and twice with it (bounded by --max-steps)."""
    cache = tmp_path_factory.getbasetemp() / "asymov-roadmaps"
    out = tmp_path_factory.mktemp("improve")
    docs = {}
    for name, extra in (("off", ()), ("on", STEP_BOUNDED), ("again", STEP_BOUNDED)):
        path = out / f"{name}.json"
        r = asymov("plan", DOMAIN, PROBLEM, SCENE1, "--seed", SEED, "--json", path, "--roadmap-cache", cache,
                   *extra, timeout=600)
        assert r.returncode == 0, r.stdout + r.stderr
        docs[name] = (json.loads(path.read_text()), r, path)
    return docs


def test_the_improved_plan_is_never_longer(runs):
    off, on = runs["off"][0]["stats"], runs["on"][0]["stats"]
    assert on["improve"]["first_length"] == off["plan_length_before"]  # the same first plan
    assert on["plan_length_before"] <= off["plan_length_before"]
    assert on["plan_length"] <= off["plan_length"]
    assert "improve" not in off


def test_the_improvement_record_is_consistent(runs):
    doc, r, _ = runs["on"]
    validate_document(doc)
    st = doc["stats"]
    imp = st["improve"]
    lengths = [n for n, _ in imp["lengths"]]
    times = [t for _, t in imp["lengths"]]
    assert lengths and lengths == sorted(set(lengths), reverse=True)  # strictly decreasing
    assert times == sorted(times) and 0 <= times[0] <= st["wall_time_s"]
    assert (imp["first_length"], imp["first_time_s"]) == tuple(imp["lengths"][0])
    assert (imp["final_length"], imp["final_time_s"]) == tuple(imp["lengths"][-1])
    assert imp["final_length"] == st["plan_length_before"]  # post-processing runs on the best plan
    assert imp["seconds"] == 600 and imp["first_steps"] <= st["steps"] <= STEPS
    assert imp["stopped_by"] in ("steps", "exhausted")
    told = [(int(a), int(b)) for a, b, _ in IMPROVED.findall(r.stderr)]
    assert told == list(zip(lengths, lengths[1:]))  # each shorter plan on stderr as it came


def test_bounded_by_steps_the_improvement_gives_the_same_plan(runs):
    (a, ra, _), (b, rb, _) = runs["on"], runs["again"]
    # a bound of the search, not the clock (with state-space's bound instance (1) is exhausted)
    assert a["stats"]["improve"]["stopped_by"] in ("steps", "exhausted")
    def plan_lines(out):
        return [line for line in out.splitlines() if not line.startswith(";")]  # not the summary's times

    assert plan_lines(ra.stdout) == plan_lines(rb.stdout)
    assert a["plan"] == b["plan"]


def test_the_improved_plan_passes_the_validator(runs):
    r = asymov("validate", DOMAIN, PROBLEM, SCENE1, runs["on"][2])
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.startswith("valid")
