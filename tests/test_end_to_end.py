"""`asymov plan` as a user runs it: GHTP-3 instance (1), reproducibility, the roadmap cache, bad input.

Every run is a fresh process (OMPL's seed only takes effect before its first sampler).
"""
import json
import math
import platform
import re

import pytest

from support import DOMAIN, PROBLEM, SCENE1, asymov


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("roadmaps")


@pytest.fixture(scope="module")
def instance1(cache, tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "out.json"
    r = asymov("plan", DOMAIN, PROBLEM, SCENE1, "--seed", 1, "--json", out, "--roadmap-cache", cache)
    return r, out


def test_instance1_finds_the_optimal_28_action_plan(instance1):
    r, out = instance1
    assert r.returncode == 0, r.stderr
    # PDDL 2.1 temporal plan lines: `start: (ACTION ARGS) [duration] ; robot until end`
    steps = [re.match(r"^(\d+\.\d{3}): \((\S+)[^()]*\) \[(\d+\.\d{3})\] ; (\S+) until (\d+\.\d{3})$", l)
             for l in r.stdout.splitlines() if not l.startswith(";")]
    assert len(steps) == 28 and all(steps), r.stdout
    # for each of the 7 Hanoi moves: transit to a grasp, take, transfer, put
    assert [m.group(2) for m in steps] == ["TRANSIT", "TAKE_FROM", "TRANSFER", "STACK_ON"] * 7
    # one robot: each action starts when the one before it ends
    start, dur, end = ([float(m.group(k)) for m in steps] for k in (1, 3, 5))
    assert start[0] == 0.0 and all(abs(s - e) < 2e-3 for s, e in zip(start[1:], end))
    assert all(abs(s + d - e) < 2e-3 for s, d, e in zip(start, dur, end)) and {m.group(4) for m in steps} == {"R"}
    assert f"; schedule: makespan {end[-1]:.2f} s with 1 robot, {end[-1]:.2f} s one action at a time (x1.00)" in r.stdout
    doc = json.loads(out.read_text())
    assert doc["solved"] is True and len(doc["plan"]) == 28
    for key in ("cpu_time_s", "steps", "connectivities_explored", "plan_length", "heuristic_calls",
                "heuristic_time_s"):
        assert key in doc["stats"]
    assert doc["stats"]["plan_length"] == 28
    assert doc["stats"]["connectivities_explored"] >= 14  # the paper's minimum: one per motion


def test_instance1_motions_chain_and_match_their_actions(instance1):
    _, out = instance1
    doc = json.loads(out.read_text())
    last = {}
    for step in doc["plan"]:
        m = step["motion"]
        if step["action"] in ("TRANSIT", "TRANSFER"):
            assert m is not None and m["roadmap"] == ("TI" if step["action"] == "TRANSIT" else "TA")
            assert m["robot"] == step["args"][0]
            # the base continues from where the previous motion left it (the robot or its composition)
            if "base" in last:
                assert m["path"][0] == pytest.approx(last["base"], abs=1e-9)
            for a, b in zip(m["path"], m["path"][1:]):
                assert math.hypot(b[0] - a[0], b[1] - a[1]) <= 0.06  # dense: the planner's resolution
            last["base"] = m["path"][-1]
        else:
            assert m is None


def test_instance1_plan_passes_the_independent_validator(instance1):
    _, out = instance1
    r = asymov("validate", DOMAIN, PROBLEM, SCENE1, out)
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.startswith("valid")


def test_instance1_reuses_the_roadmap_cache(instance1, cache, tmp_path):
    out = tmp_path / "again.json"
    r = asymov("plan", DOMAIN, PROBLEM, SCENE1, "--seed", 1, "--json", out, "--roadmap-cache", cache)
    assert r.returncode == 0, r.stderr
    doc = json.loads(out.read_text())
    assert doc["stats"]["roadmaps_from_cache"] == ["r-b/ta", "r-m/ta", "r-s/ta", "r/ti"]
    first = json.loads(instance1[1].read_text())
    assert doc["plan"] == first["plan"]  # same seed, same roadmaps: the same plan


def test_a_run_in_process_gives_the_collector_back_as_it_found_it(instance1, cache, monkeypatch):
    """`run_plan` pauses Python's cycle collector while it makes the inputs and the roadmaps, and
    freezes them for the search, which runs with the collector on; a program calling it gets the
    collector back as it was: on with nothing frozen, off if it was off, and with what it had
    frozen itself still frozen (and nothing of the run's added)."""
    import gc

    from asymov_ompl.planning import PlanOptions, run_plan
    from asymov_ompl.roadmaps.roadmap_set import RoadmapSet
    from asymov_ompl.search.planner import HybridSearch

    seen = []
    for cls, name in ((RoadmapSet, "build"), (HybridSearch, "run")):
        def spy(self, *a, _orig=getattr(cls, name), _name=name, **k):
            seen.append((_name, gc.isenabled(), gc.get_freeze_count() > 0))
            return _orig(self, *a, **k)
        monkeypatch.setattr(cls, name, spy)
    opt = PlanOptions(seed=1, roadmap_cache=str(cache))
    assert gc.isenabled() and gc.get_freeze_count() == 0
    assert run_plan(DOMAIN, PROBLEM, SCENE1, opt).solved
    assert seen == [("build", False, False), ("run", True, True)]
    assert gc.isenabled() and gc.get_freeze_count() == 0
    gc.disable()
    try:
        assert run_plan(DOMAIN, PROBLEM, SCENE1, opt).solved
        assert seen[2:] == [("build", False, False), ("run", False, True)]
        assert not gc.isenabled() and gc.get_freeze_count() == 0
    finally:
        gc.enable()
    # objects the caller froze stay frozen, and none of the run's join them
    keep = [[] for _ in range(1000)]
    gc.freeze()
    try:
        frozen = gc.get_freeze_count()
        assert run_plan(DOMAIN, PROBLEM, SCENE1, opt).solved
        assert seen[4:] == [("build", False, True), ("run", True, True)]
        # (frozen objects that die on the way leave the count: a few)
        assert gc.isenabled() and frozen - len(keep) < gc.get_freeze_count() <= frozen
    finally:
        gc.unfreeze()
    del keep


def test_a_partly_cached_run_gives_the_plan_of_a_cold_one(instance1, cache, tmp_path):
    """One of four cached roadmaps is missing (as after a scene edit): the cache is all or nothing,
    since a roadmap built after others draws OMPL's random numbers in sequence."""
    import shutil

    partial = tmp_path / "partial"
    shutil.copytree(cache, partial)
    dropped = sorted(partial.glob("r_ti-*.npz"))
    assert dropped
    for f in dropped:
        f.unlink()
    out = tmp_path / "partial.json"
    r = asymov("plan", DOMAIN, PROBLEM, SCENE1, "--seed", 1, "--json", out, "--roadmap-cache", partial)
    assert r.returncode == 0, r.stderr
    doc = json.loads(out.read_text())
    assert doc["stats"]["roadmaps_from_cache"] == []
    assert doc["plan"] == json.loads(instance1[1].read_text())["plan"]


def test_seed_fixes_every_random_choice(tmp_path):
    runs = []
    for k in range(2):
        out = tmp_path / f"o{k}.json"
        r = asymov("plan", DOMAIN, PROBLEM, SCENE1, "--seed", 3, "--json", out, "--roadmap-cache", "off", "--quiet")
        assert r.returncode == 0, r.stderr
        runs.append(json.loads(out.read_text()))
    assert runs[0]["plan"] == runs[1]["plan"]
    assert runs[0]["stats"]["steps"] == runs[1]["stats"]["steps"]
    assert runs[0]["stats"]["roadmap_nodes"] == runs[1]["stats"]["roadmap_nodes"]


def test_pddl_syntax_error_exits_2_with_file_and_line(tmp_path):
    bad = DOMAIN.read_text().replace("(:action TRANSFER", "(:action TRANSFER )", 1)
    d = tmp_path / "domain.pddl"
    d.write_text(bad)
    r = asymov("plan", d, PROBLEM, SCENE1, "--roadmap-cache", "off")
    assert r.returncode == 2
    line = next(i for i, l in enumerate(bad.splitlines(), 1) if "(:action TRANSFER )" in l)
    assert f"{d}:{line}:" in r.stderr
    assert "Traceback" not in r.stderr


def test_unknown_scene_key_exits_2_naming_the_key_path(tmp_path):
    s = tmp_path / "scene.yaml"
    s.write_text(SCENE1.read_text().replace("    turning_radius: 0.8", "    turning_radius: 0.8\n    wheelbase: 1.2"))
    r = asymov("plan", DOMAIN, PROBLEM, s, "--roadmap-cache", "off")
    assert r.returncode == 2
    assert "robots[0].wheelbase" in r.stderr and "unknown" in r.stderr
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize("scene, start, what", [
    (1, "{x: 0.1, y: 1.2, yaw: 0.0}", "the workspace border"),
    (1, "{x: 1.2, y: 4.0, yaw: 0.0}", "object(s) B"),
    (3, "{x: 6.0, y: 1.2, yaw: 0.0}", "the static obstacle(s) wall-south")])
def test_start_in_collision_is_reported(tmp_path, scene, start, what):
    """The message names what the start collides with, and the line of `start:`."""
    s = tmp_path / "scene.yaml"
    text = (SCENE1.parent / f"scene-{scene}.yaml").read_text()
    line = next(i for i, t in enumerate(text.splitlines(), 1) if t.strip().startswith("start:"))
    s.write_text(re.sub(r"start: \{x: [0-9.]+, y: [0-9.]+, yaw: 0.0,", f"start: {start[:-1]},", text))
    r = asymov("plan", DOMAIN, PROBLEM, s, "--roadmap-cache", "off")
    assert r.returncode == 2, r.stdout + r.stderr
    assert "start configuration of robot R" in r.stderr and what in r.stderr
    assert f"scene.yaml:{line}: robots.R.start" in r.stderr, r.stderr


def test_check_lists_positions_and_facts():
    r = asymov("check", DOMAIN, PROBLEM, SCENE1)
    assert r.returncode == 0, r.stderr
    assert "1836 ground actions, 82 symbolic positions, 3 composed robots" in r.stdout
    assert (f"task planner: auto on Linux {platform.machine()}, Python {platform.python_version()}: "
            "state-space (a classical task of 813 reachable states)") in r.stdout
    assert "P-R-TI-TA-S-STACK-1-3" in r.stdout
    assert "(connection P-R-S-TA-TI-STACK-1-3 P-S-PL-STACK-1-3)" in r.stdout


def test_no_plan_within_the_step_limit_exits_1(cache):
    r = asymov("plan", DOMAIN, PROBLEM, SCENE1, "--seed", 1, "--max-steps", 3, "--roadmap-cache", cache)
    assert r.returncode == 1
    assert "step limit reached (3 steps)" in r.stderr


def test_version_lists_the_platform_and_the_backends(tmp_path):
    import os

    env = dict(os.environ, METRIC_FF=str(tmp_path / "no-such-ff"))
    r = asymov("--version", env=env)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].startswith("asymov 0.1.0 on Linux " + platform.machine())
    assert "  auto (default): state-space for a classical task of at most 1,000,000 reachable states, " \
           "kairos for a numeric or larger one" in lines
    assert "  kairos: kairos-planner 1.0.6 (in process)" in lines
    assert any(l.startswith("  state-space: ") for l in lines)
    assert any(l.startswith("  metric-ff: not usable: metric-ff: METRIC_FF=") for l in lines)
    assert any(l.startswith("  fast-downward: ") for l in lines)


def test_the_plan_records_the_backend_and_the_platform(instance1):
    r, out = instance1
    inputs = json.loads(out.read_text())["inputs"]
    assert inputs["task_planner"] == "auto"
    assert inputs["task_planner_runs"].startswith("state-space: ")
    assert inputs["task_planner_choice"] == "auto: a classical task of 813 reachable states"
    assert inputs["platform"].startswith(f"Linux {platform.machine()}, Python ")
    st = json.loads(out.read_text())["stats"]
    assert st["heuristic_calls"] >= 1 and 0 < st["task_planner_time_s"] <= st["heuristic_time_s"]
    assert 0 < st["heuristic_cpu_s"] <= st["cpu_time_s"]
    phases = st["phases_s"]  # where the run's time went, every phase of it
    assert list(phases) == ["inputs", "roadmaps", "search", "validator_inputs", "postprocess", "schedule", "validation"]
    assert all(v > 0 for v in phases.values()) and sum(phases.values()) <= st["total_time_s"]
    assert phases["search"] >= st["wall_time_s"] * 0.99


def test_check_of_a_missing_backend_exits_3(tmp_path):
    import os

    env = dict(os.environ, METRIC_FF=str(tmp_path / "no-such-ff"))
    r = asymov("check", DOMAIN, PROBLEM, SCENE1, "--task-planner", "metric-ff", env=env)
    assert r.returncode == 3, r.stdout + r.stderr
    assert "NOT USABLE" in r.stdout and "METRIC_FF=" in r.stderr and "Traceback" not in r.stderr


def test_unusable_task_planner_is_a_clear_error(tmp_path):
    import os

    env = dict(os.environ, METRIC_FF=str(tmp_path / "no-such-ff"), PATH="/usr/bin:/bin")
    r = asymov("plan", DOMAIN, PROBLEM, SCENE1, "--task-planner", "metric-ff", "--roadmap-cache", "off", env=env,
               timeout=300)
    assert r.returncode == 3
    assert "metric-ff" in r.stderr.lower() and "Traceback" not in r.stderr


def test_the_cache_does_not_change_the_plan_of_a_scene_that_grows_its_roadmaps(tmp_path):
    """domains/passing grows its roadmaps during the search: a run that builds them, one that
    loads them from the cache and one without a cache sample the same expansions (OMPL's seeds
    restart after the roadmaps are made), so the same seed gives the same plan."""
    from support import ROOT

    where = (ROOT / "domains/doorway/domain.pddl", ROOT / "domains/passing/problem.pddl",
             ROOT / "domains/passing/scene.yaml")
    docs = []
    for i, cache in enumerate([tmp_path / "cache", tmp_path / "cache", "off"]):
        out = tmp_path / f"out{i}.json"
        quiet = ("--quiet",) if i < 2 else ()
        r = asymov("plan", *where, "--seed", 1, "--json", out, "--roadmap-cache", cache, *quiet, timeout=300)
        assert r.returncode == 0, r.stderr
        docs.append(json.loads(out.read_text()))
    # the summary counts the growth during the search once: in the search's time, not the roadmaps'
    st = docs[2]["stats"]
    # (the growth is wall time: it is shown beside the search's wall time, which holds it)
    summary = re.search(r"; search ([0-9.]+) s CPU \(([0-9.]+) s wall, of which growing roadmaps ([0-9.]+) s\), "
                        r"roadmaps ([0-9.]+) s \(built\)", r.stdout)
    assert summary, r.stdout
    wall, grown, built = float(summary[2]), float(summary[3]), float(summary[4])
    assert wall == pytest.approx(st["wall_time_s"], abs=0.01) and grown <= wall + 0.01
    assert 0 < st["roadmap_growth_s"] < st["roadmap_time_s"]
    assert grown == pytest.approx(st["roadmap_growth_s"], abs=0.01)
    assert built + grown == pytest.approx(st["roadmap_time_s"], abs=0.02)
    assert [bool(d["stats"]["roadmaps_from_cache"]) for d in docs] == [False, True, False]
    assert all(d["stats"]["expansions"] >= 1 for d in docs)
    assert docs[0]["plan"] == docs[1]["plan"] == docs[2]["plan"]
    assert len({d["stats"]["steps"] for d in docs}) == 1
