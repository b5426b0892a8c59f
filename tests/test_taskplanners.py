"""Task-planner backends: every installed backend for real (one that is not installed here is
skipped, saying why), Fast Downward's translation reuse, Metric-FF output parsing, the cache,
selection."""
from __future__ import annotations

import stat
import sys
from pathlib import Path

import pytest

from asymov_ompl.errors import BackendError
from asymov_ompl.symbolic.taskplanners import (DEFAULT_BACKEND, CachedTaskPlanner,
                                               KairosPlanner, available_backends, backend_class,
                                               backend_report, init_atoms, make_task_planner,
                                               problem_with_init)
from asymov_ompl.symbolic.taskplanners.base import NoPlanInTime
from asymov_ompl.symbolic.taskplanners.metric_ff import MetricFFPlanner, parse_ff_output

DATA = Path(__file__).parent / "data"
HANOI_DOMAIN = (DATA / "hanoi-domain.pddl").read_text()
HANOI_PROBLEM = (DATA / "hanoi-p3.pddl").read_text()
ONEWAY_DOMAIN = (DATA / "oneway-domain.pddl").read_text()
ONEWAY_PROBLEM = (DATA / "oneway-p.pddl").read_text()
HANOI_INIT = init_atoms(HANOI_PROBLEM)
HANOI_GOAL = {("on", "d3", "p3"), ("on", "d2", "d3"), ("on", "d1", "d2")}


def move(state: frozenset, action: tuple) -> frozenset:
    """The Hanoi domain's only action, to replay plans independently of any planner."""
    name, disc, src, dst = action
    assert name == "move", action
    pre = {("smaller", disc, dst), ("on", disc, src), ("clear", disc), ("clear", dst)}
    assert pre <= state, f"{action} needs {pre - state}"
    return (state - {("on", disc, src), ("clear", dst)}) | {("on", disc, dst), ("clear", src)}


def replay(state: frozenset, plan: list) -> frozenset:
    for action in plan:
        state = move(state, action)
    return state


# --- PDDL :init rewriting ------------------------------------------------------------------------

def test_problem_with_init_replaces_only_the_init():
    problem = """(define (problem p) (:domain d) ; a comment (with a paren
      (:objects a b)
      (:init (at a) ; (at b)
             (= (total-cost) 0))
      (:goal (and (at b))) (:metric minimize (total-cost)))"""
    new = problem_with_init(problem, frozenset({("at", "b"), ("free",)}))
    assert ";" not in new and "(:goal (and (at b)))" in new and "(:metric minimize" in new
    assert init_atoms(new) == {("at", "b"), ("free",)}
    assert "(= (total-cost) 0)" in new
    assert init_atoms(problem) == {("at", "a")}


def test_problem_without_init_is_an_error():
    with pytest.raises(ValueError, match=":init"):
        problem_with_init("(define (problem p) (:domain d) (:goal (a)))", frozenset())


# --- Metric-FF output (formats quoted in shared/notes/pddl-tooling.md) ---------------------------

METRIC_FF_21 = """
ff: parsing domain file
domain 'ROVER' defined
 ... done.
ff: parsing problem file
problem 'P' defined
 ... done.

ff: found legal plan as follows
step    0: TAKE_IMAGE REGION_2
        1: GO_TO REGION_2 REGION_6
        2: TAKE_IMAGE REGION_6
plan cost: 2270.973145

time spent:    0.00 seconds instantiating 12 easy, 0 hard action templates
               0.00 seconds total time
"""

CLASSIC_FF = """Cueing down from goal distance:    2 into depth [1]
                                   1            [1]

ff: found legal plan as follows

step    0: UP F0 F1
        1: BOARD F1 P0

time spent:    0.00 seconds instantiating 4 easy, 0 hard action templates
"""


def test_metric_ff_21_plan_with_cost():
    assert parse_ff_output(METRIC_FF_21) == [
        ("take_image", "region_2"), ("go_to", "region_2", "region_6"), ("take_image", "region_6")]


def test_classic_ff_plan_with_blank_line():
    assert parse_ff_output(CLASSIC_FF) == [("up", "f0", "f1"), ("board", "f1", "p0")]


def test_reach_goal_steps_are_dropped():
    out = ("ff: found legal plan as follows\nstep    0: GO A B\n        1: REACH-GOAL\n"
           "plan cost: 1.000000\n")
    assert parse_ff_output(out) == [("go", "a", "b")]


def test_goal_simplified_to_true_is_the_empty_plan():
    assert parse_ff_output("ff: goal can be simplified to TRUE. The empty plan solves it\n") == []
    assert parse_ff_output("ff: found legal plan as follows\nplan cost: 0.000000\n") == []


@pytest.mark.parametrize("message", [
    "ff: goal can be simplified to FALSE. No plan will solve it",
    "Enforced Hill-climbing failed !\nswitching to Best-first Search now.\n\n"
    "best first search space empty! problem proven unsolvable.",
    "ff: goal accesses a fluent that will never have a defined value. Problem unsolvable.",
    "all increasers applied yet goal not fulfilled.",
])
def test_proofs_of_unsolvability(message):
    assert parse_ff_output(f"ff: parsing domain file\n{message}\n") is None


@pytest.mark.parametrize("output", [
    "", "Segmentation fault\n", "increase MAX_PLAN_LENGTH! currently 500\n",
    "Enforced Hill-climbing failed !\nswitching to Best-first Search now.\n",
    "ff: found legal plan as follows\nstep    0: A\n        2: B\n",
    "ff: found legal plan as follows\nsomething else\n",
])
def test_unreadable_output_is_an_error(output):
    with pytest.raises(BackendError, match="metric-ff"):
        parse_ff_output(output)


def test_error_quotes_the_last_lines():
    with pytest.raises(BackendError, match="This is not a linear task!"):
        parse_ff_output("ff: parsing domain file\nThis is not a linear task!\n")


# --- every backend installed here, for real ------------------------------------------------------

def _usable(name: str):
    """The backend, or a pytest skip naming why it is not usable on this machine."""
    try:
        return make_task_planner(name)
    except BackendError as e:
        pytest.skip(f"{name} is not usable here: {e}")


@pytest.fixture(scope="module", params=["kairos", "fast-downward", "metric-ff"])
def hanoi(request):
    planner = _usable(request.param)
    planner.prepare(HANOI_DOMAIN, HANOI_PROBLEM)
    return planner


def test_plan_from_the_initial_state(hanoi):
    plan = hanoi.solve(HANOI_INIT)
    assert HANOI_GOAL <= replay(HANOI_INIT, plan)
    # the optimum is 7; Kairos' default search (novelty) returns 11 here, Fast Downward's 7
    assert 7 <= len(plan) <= 11


def test_plan_from_a_later_state(hanoi):
    state = replay(HANOI_INIT, [("move", "d1", "d2", "p3"), ("move", "d2", "d3", "p2")])
    plan = hanoi.solve(state)
    assert HANOI_GOAL <= replay(state, plan) and len(plan) >= 5


def test_goal_state_gives_the_empty_plan(hanoi):
    goal_state = replay(HANOI_INIT, hanoi.solve(HANOI_INIT))
    assert hanoi.solve(goal_state) == []


def test_a_state_the_initial_one_does_not_reach(hanoi):
    # d2 on d1 is unreachable from the prepared init
    state = (HANOI_INIT - {("on", "d3", "p1"), ("on", "d2", "d3"), ("on", "d1", "d2"),
                           ("clear", "d1"), ("clear", "p3")}) | {
        ("on", "d3", "p3"), ("on", "d1", "p1"), ("on", "d2", "d1"), ("clear", "d2"),
        ("clear", "d3")}
    plan = hanoi.solve(state)
    assert len(plan) == 2 and HANOI_GOAL <= replay(state, plan)


def test_changed_static_fact_proves_unsolvable(hanoi):
    # d3 may no longer go onto p3
    assert hanoi.solve(HANOI_INIT - {("smaller", "d3", "p3")}) is None


@pytest.mark.parametrize("name", ["kairos", "fast-downward"])
def test_search_proves_unsolvable(name):
    planner = _usable(name)
    planner.prepare(ONEWAY_DOMAIN, ONEWAY_PROBLEM)
    init = init_atoms(ONEWAY_PROBLEM)
    assert planner.solve(init) is None  # relaxed-solvable, so the search has to prove it
    at_b = init - {("at", "a")} | {("at", "b")}
    assert planner.solve(at_b) == [("go", "b", "c")]
    assert planner.solve(at_b | {("visited", "b")}) == [("go", "b", "c")]


@pytest.mark.parametrize("name", ["kairos", "fast-downward"])
def test_unreadable_domain_is_a_backend_error(name):
    planner = _usable(name)
    stdout, argv = sys.stdout, list(sys.argv)
    with pytest.raises(BackendError, match=name):
        planner.prepare("(define (domain broken) (:action", HANOI_PROBLEM)
    assert sys.stdout is stdout and sys.argv == argv


def test_cache_counts_calls_and_hits(hanoi):
    cached = CachedTaskPlanner(hanoi)
    first = cached.solve(HANOI_INIT)
    length = len(first)
    first.clear()  # callers get copies
    assert len(cached.solve(HANOI_INIT)) == length
    assert (cached.calls, cached.cache_hits) == (1, 1) and cached.time_s > 0
    cached.solve(HANOI_INIT - {("smaller", "d3", "p3")})  # None is cached too
    cached.solve(HANOI_INIT - {("smaller", "d3", "p3")})
    assert (cached.calls, cached.cache_hits) == (2, 2)


# --- Kairos -------------------------------------------------------------------------------------

def test_kairos_without_a_proof_is_an_error_not_no_plan():
    """Out of its time per call, Kairos has neither a plan nor a proof: not "no plan" (which
    would prune the state), but a limit reached (NoPlanInTime), in our words, not its own options'."""
    planner = KairosPlanner(timeout_s=1e-6)
    planner.prepare(HANOI_DOMAIN, HANOI_PROBLEM)
    with pytest.raises(NoPlanInTime, match="kairos found no plan from a state within its 1e-06 s per call, nor a proof"):
        planner.solve(HANOI_INIT)


def test_kairos_unknown_search_names_the_choices():
    with pytest.raises(BackendError, match="unknown search 'bogus': choose one of .*novelty"):
        KairosPlanner(search="bogus")


# --- Fast Downward: one translation for many states ----------------------------------------------

@pytest.fixture(scope="module")
def fd_hanoi():
    planner = _usable("fast-downward")
    planner.prepare(HANOI_DOMAIN, HANOI_PROBLEM)
    return planner


def test_fd_later_state_reuses_the_translation(fd_hanoi):
    state = replay(HANOI_INIT, fd_hanoi.solve(HANOI_INIT)[:2])
    before = fd_hanoi.retranslations
    fd_hanoi.solve(state)
    assert fd_hanoi.retranslations == before


def test_fd_unreachable_state_is_retranslated(fd_hanoi):
    state = (HANOI_INIT - {("on", "d3", "p1"), ("on", "d2", "d3"), ("on", "d1", "d2"),
                           ("clear", "d1"), ("clear", "p3")}) | {
        ("on", "d3", "p3"), ("on", "d1", "p1"), ("on", "d2", "d1"), ("clear", "d2"),
        ("clear", "d3")}
    before = fd_hanoi.retranslations
    fd_hanoi.solve(state)
    assert fd_hanoi.retranslations == before + 1


def test_fd_mutex_breaking_state_is_retranslated():
    planner = _usable("fast-downward")
    planner.prepare(ONEWAY_DOMAIN, ONEWAY_PROBLEM)
    at_b = init_atoms(ONEWAY_PROBLEM) - {("at", "a")} | {("at", "b")}
    planner.solve(at_b)
    assert planner.retranslations == 0
    # The translator proved {fuel, visited b, visited c} mutex from the prepared init; a state
    # breaking it cannot use the prepared task.
    planner.solve(at_b | {("visited", "b")})
    assert planner.retranslations == 1


def test_fd_search_failure_and_timeout_are_errors():
    cls = type(_usable("fast-downward"))
    bad = cls(search="no_such_search()")
    bad.prepare(HANOI_DOMAIN, HANOI_PROBLEM)
    with pytest.raises(BackendError, match="exited with code"):
        bad.solve(HANOI_INIT)
    slow = cls(timeout_s=1e-4)
    slow.prepare(HANOI_DOMAIN, HANOI_PROBLEM)
    with pytest.raises(NoPlanInTime, match="found no plan from a state within its 0.0001 s per call"):
        slow.solve(HANOI_INIT)  # (a limit reached, not an unusable backend: the run ends with exit 1)


# --- choosing a backend ------------------------------------------------------------------------

def test_the_default_backend_resolves_on_this_platform():
    # auto: state-space (pure Python) or Kairos by the task (tests/test_state_space.py); both here
    assert DEFAULT_BACKEND == "auto"
    assert isinstance(make_task_planner(), KairosPlanner)
    assert {"auto", "state-space", "kairos"} <= set(available_backends())
    ok, what = backend_report()["kairos"]
    assert ok and "kairos-planner 1.0.6" in what
    with pytest.raises(BackendError, match="by the task"):
        make_task_planner("auto")


def test_a_missing_backend_is_reported_with_the_fix(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_kairos(name, *args, **kwargs):
        if name == "kairos":
            raise ImportError("No module named 'kairos'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_kairos)
    with pytest.raises(BackendError, match=r"pip install kairos-planner==1\.0\.6"):
        make_task_planner("kairos")
    ok, why = backend_report()["kairos"]
    assert not ok and "not installed" in why


def test_unknown_backend_and_option():
    with pytest.raises(BackendError, match="choose one of auto, state-space, kairos, fast-downward, metric-ff"):
        make_task_planner("lama")
    with pytest.raises(BackendError, match="options: search, timeout_s"):
        make_task_planner("kairos", serach="ff")
    with pytest.raises(BackendError, match="choose one of"):
        backend_class("lama")


def test_metric_ff_without_binary_says_how_to_fix(monkeypatch, tmp_path):
    monkeypatch.delenv("METRIC_FF", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(BackendError, match=r"set METRIC_FF=/path/to/ff or put `ff` on PATH"):
        make_task_planner("metric-ff")
    assert "metric-ff" not in available_backends()
    monkeypatch.setenv("METRIC_FF", str(tmp_path / "missing-ff"))
    with pytest.raises(BackendError, match="METRIC_FF="):
        make_task_planner("metric-ff")


def fake_ff(tmp_path: Path, output: str, extra: str = "") -> Path:
    """A stand-in `ff` that records its arguments and problem, prints `output`, exits 1."""
    (tmp_path / "out.txt").write_text(output)
    script = tmp_path / "ff"
    script.write_text(f"""#!/bin/sh
{extra}
printf '%s\\n' "$@" > '{tmp_path}/args'
cp p.pddl '{tmp_path}/seen-problem.pddl'
cat '{tmp_path}/out.txt'
exit 1
""")
    script.chmod(script.stat().st_mode | stat.S_IXUSR)
    return script


def test_metric_ff_subprocess_path(monkeypatch, tmp_path):
    monkeypatch.setenv("METRIC_FF", str(fake_ff(tmp_path, CLASSIC_FF)))
    planner = make_task_planner("metric-ff")
    planner.prepare(HANOI_DOMAIN, HANOI_PROBLEM)
    state = HANOI_INIT - {("clear", "p3")}
    assert planner.solve(state) == [("up", "f0", "f1"), ("board", "f1", "p0")]
    assert (tmp_path / "args").read_text().split() == ["-o", "d.pddl", "-f", "p.pddl", "-s", "0"]
    seen = (tmp_path / "seen-problem.pddl").read_text()
    assert init_atoms(seen) == state and "(:goal (and (on d3 p3)" in seen


def test_metric_ff_unreadable_output_and_timeout(tmp_path):
    planner = MetricFFPlanner(binary=str(fake_ff(tmp_path, "Segmentation fault\n")))
    planner.prepare(HANOI_DOMAIN, HANOI_PROBLEM)
    with pytest.raises(BackendError, match="Segmentation fault"):
        planner.solve(HANOI_INIT)
    slow = MetricFFPlanner(binary=str(fake_ff(tmp_path, CLASSIC_FF, "exec sleep 5")), timeout_s=0.3)
    slow.prepare(HANOI_DOMAIN, HANOI_PROBLEM)
    with pytest.raises(NoPlanInTime, match="found no plan from a state within its 0.3 s per call"):
        slow.solve(HANOI_INIT)


# --- what a run's CPU figure includes ----------------------------------------------------------------

def test_process_cpu_includes_a_finished_subprocess():
    """A task planner run as a subprocess (Fast Downward, Metric-FF) spends its CPU outside this
    process: the search's CPU figure must count it (the children's resource usage)."""
    import subprocess

    from asymov_ompl.search.stats import process_cpu_s

    burn = "import time\nt = time.process_time()\nwhile time.process_time() - t < 0.3: pass"
    before = process_cpu_s()
    subprocess.run([sys.executable, "-c", burn], check=True)
    assert process_cpu_s() - before >= 0.3
