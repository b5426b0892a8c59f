"""`asymov bench`: suite files, a batch that survives crashes and hangs, statistics, the guard, the
OMPL log read by OMPL's own ompl_benchmark_statistics.py, a Ray cluster, and a real batch.

Most tests point the suite's `command:` at a fake planner (written below) that behaves as its scene
file says, so they take seconds; one test runs the real planner on GHTP-3 instance (1).
"""
from __future__ import annotations

import json
import re
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

import ompl
from asymov_ompl.bench.executors import ExecutorError, run_batch
from asymov_ompl.bench.guard import check, load_baseline
from asymov_ompl.bench.report import _num, summarize, table
from asymov_ompl.bench.runner import make_specs
from asymov_ompl.bench.suite import Tolerances, load_suite
from asymov_ompl.cli.bench import bench
from asymov_ompl.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
STATS_SCRIPT = Path(ompl.__file__).parent / "ompl_benchmark_statistics.py"

FAKE_PLANNER = r'''
import json, os, signal, subprocess, sys, time
args = sys.argv[1:]
opt = lambda name: args[args.index(name) + 1]
conf = dict((k.strip(), v.strip()) for k, v in (l.split(":", 1) for l in open(args[2]) if ":" in l))
seed, mode = int(opt("--seed")), conf["mode"]
if "calls" in conf:
    with open(conf["calls"], "a") as f:
        f.write(f"{seed} {opt('--roadmap-cache')}\n")
def write(doc):
    with open(opt("--json"), "w") as f:
        json.dump(doc, f)
if mode == "hang":
    child = subprocess.Popen(["sleep", "600"])
    open(conf["pidfile"], "w").write(str(child.pid))
    time.sleep(600)
if mode == "crash":
    raise RuntimeError("boom")
if mode == "segv":
    os.kill(os.getpid(), signal.SIGSEGV)
if mode == "bad":
    sys.exit(print("asymov: error: scene.yaml:3: robots: not good", file=sys.stderr) or 2)
stats = {"cpu_time_s": float(conf.get("cpu", 0.2)) * (1 + seed), "steps": 30 + seed,
         "connectivities_explored": 15 + seed, "plan_length": int(conf.get("length", 28)),
         "heuristic_calls": 1, "total_time_s": 0.5}
if mode == "fail":
    write({"solved": False, "plan": [], "stats": stats, "reason": "search exhausted after 5000 steps"})
    sys.exit(1)
write({"solved": True, "plan": [], "stats": stats})
'''


@pytest.fixture
def fake(tmp_path):
    """make(instances={id: scene text}, **suite keys) -> a suite file running the fake planner."""
    script = tmp_path / "fake_planner.py"
    script.write_text(FAKE_PLANNER)
    for name in ("domain.pddl", "problem.pddl"):
        (tmp_path / name).write_text("; not read\n")

    def make(instances: dict[str, str], extra: str = "", per_instance: dict[str, str] | None = None) -> Path:
        lines = ["suite: fake", f"command: [{json.dumps(sys.executable)}, {json.dumps(str(script))}]",
                 "domain: domain.pddl", "problem: problem.pddl", "runs: 2", "time_limit_s: 5",
                 extra, "instances:"]
        for id_, scene in instances.items():
            (tmp_path / f"{id_}.scene").write_text(scene)
            lines += [f"  - id: {id_}", f"    scene: {id_}.scene"]
            lines += [f"    {l}" for l in (per_instance or {}).get(id_, "").splitlines()]
        path = tmp_path / "suite.yaml"
        path.write_text("\n".join(lines) + "\n")
        return path

    return make


# --- suite files -------------------------------------------------------------------------------

def test_ghtp3_suite_lists_the_four_instances_with_the_papers_numbers():
    import yaml

    raw = yaml.safe_load((ROOT / "benchmarks" / "ghtp3.yaml").read_text())
    paper = {str(i["id"]): i["paper"] for i in raw["instances"]}
    assert paper == {
        "1": {"cpu_time_s": 0.266, "steps": 38.5, "connectivities_explored": 17.5, "plan_length": 28},
        "2": {"cpu_time_s": 9.97, "steps": 63.7, "connectivities_explored": 25.4, "plan_length": 28.8},
        "3": {"cpu_time_s": 271.6, "steps": 243.8, "connectivities_explored": 71.2, "plan_length": 44},
        "4": {"cpu_time_s": 298.9, "steps": 213.6, "connectivities_explored": 62.8, "plan_length": 40.16}}
    suite = load_suite(ROOT / "benchmarks" / "ghtp3.yaml", ["1"])
    (one,) = suite.instances
    assert one.warmup and one.time_limit_s == 60 and one.scene == ROOT / "domains" / "ghtp3" / "scene-1.yaml"
    assert suite.tolerances == Tolerances(5, 1.5, 0.10) and suite.runs == 50
    assert "Pentium 4" in suite.paper["machine"]


GOOD = """\
suite: s
runs: 3
domain: d.pddl
problem: p.pddl
instances:
  - id: 1
    scene: one.yaml
    paper: {cpu_time_s: 0.3}
  - id: 2
    scene: two.yaml
"""


@pytest.mark.parametrize("old, new, key, line, words", [
    ("runs: 3", "runs: 0", "runs", 2, "must be >= 1"),
    ("runs: 3", "runs: 3\nrun: 4", "run", 3, "unknown key 'run'; allowed keys: "),
    ("runs: 3", "runs: 3\nrnus: 4", "rnus", 3, "did you mean 'runs'?"),
    ("    scene: two.yaml", "    scene: two.yaml\n    warmup: yes please", "instances[1].warmup", 11,
     "true or false"),
    ("  - id: 2", "  - id: 1", "instances[1].id", 9, "duplicate instance id '1' (first on line 6)"),
    ("    scene: two.yaml\n", "", "instances[1]", 9, "missing required key 'scene'"),
    ("    paper: {cpu_time_s: 0.3}", "    paper: {cpu: 0.3}", "instances[0].paper.cpu", 8, "unknown key 'cpu'"),
    ("    paper: {cpu_time_s: 0.3}", "    paper: {cpu_time_s: fast}", "instances[0].paper.cpu_time_s", 8,
     "expected a number"),
    ("scene: two.yaml", "scene: three.yaml", "instances[1].scene", 10,
     "instance (2): scene file not found"),
    ("problem: p.pddl", "problem: q.pddl", "problem", 4, "instance (1): problem file not found"),
    ("runs: 3", "runs: [3", None, 3, "YAML syntax error"),
    ("suite: s\n", "", "suite", None, "missing required key 'suite'"),
    ("suite: s\n", "suite: my suite\n", "suite", 1, "expected a name of letters"),
])
def test_suite_errors_name_the_key_and_the_line(tmp_path, old, new, key, line, words):
    for name in ("d.pddl", "p.pddl", "one.yaml", "two.yaml"):
        (tmp_path / name).write_text("")
    path = tmp_path / "suite.yaml"
    path.write_text(GOOD.replace(old, new))
    with pytest.raises(InputError) as e:
        load_suite(path)
    assert e.value.file == str(path) and e.value.key == key and words in e.value.message
    if line is not None:
        assert e.value.line == line


def test_missing_scene_is_an_error_unless_the_instance_is_left_out(tmp_path):
    for name in ("d.pddl", "p.pddl", "one.yaml"):
        (tmp_path / name).write_text("")
    path = tmp_path / "suite.yaml"
    path.write_text(GOOD)
    with pytest.raises(InputError, match=r"instance \(2\): scene file not found.*--instances 1"):
        load_suite(path)
    assert [i.id for i in load_suite(path, ["1"]).instances] == ["1"]
    with pytest.raises(InputError, match="no instance 7 in this suite; its instances: 1, 2"):
        load_suite(path, ["7"])
    r = CliRunner().invoke(bench, [str(path), "--out", str(tmp_path / "out")])
    assert r.exit_code == 2 and "scene file not found" in r.stderr and "Traceback" not in r.output


_BOMB = "\n".join(["a0: &a0 [1, 2, 3, 4, 5, 6, 7, 8, 9]"]
                  + [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 10)])


@pytest.mark.parametrize("old, new, key, line, words", [
    ("runs: 3", "? [a, b]\n: 1\nruns: 3", None, 2, "a key must be a plain name, got [a, b]"),
    ("suite: s", "suite: s\ntags: " + "[" * 100_000 + "]" * 100_000, None, 2,
     "the YAML is nested too deeply (more than 64 levels)"),
    ("    scene: two.yaml", "    scene: two.yaml\n    args: &a [*a]", None, 11, "nested too deeply"),
    ("runs: 3", "runs: 3\n" + _BOMB, None, 3, "the suite expands to more than 200000 values"),
    ("runs: 3", "runs: 3\nkill_after_s: .nan", "kill_after_s", 3, "expected a finite number, got nan"),
    ("runs: 3", "runs: 3\ntime_limit_s: .inf", "time_limit_s", 3, "expected a finite number, got inf"),
    ("    scene: two.yaml", "    scene: two.yaml\n    time_limit_s: -.inf", "instances[1].time_limit_s", 11,
     "expected a finite number, got -inf"),
    ("    paper: {cpu_time_s: 0.3}", "    paper: {steps: 3, cpu_time_s: .NaN}", "instances[0].paper.cpu_time_s", 8,
     "expected a finite number, got nan"),
    ("    scene: two.yaml", "    scene: two.yaml\n    args: [--x, .inf]", "instances[1].args[1]", 11,
     "expected a finite number, got inf"),
])
def test_suites_that_would_crash_or_hang_the_reader_are_refused_at_their_line(tmp_path, old, new, key, line, words):
    """Complex keys, nesting, alias bombs and non-finite numbers: refused as scene files are,
    at once and located (they crashed, hung, or ran a batch with a NaN deadline)."""
    for name in ("d.pddl", "p.pddl", "one.yaml", "two.yaml"):
        (tmp_path / name).write_text("")
    path = tmp_path / "suite.yaml"
    assert old in GOOD
    path.write_text(GOOD.replace(old, new, 1))
    t0 = time.perf_counter()
    with pytest.raises(InputError) as e:
        load_suite(path)
    assert time.perf_counter() - t0 < 10
    assert (e.value.file, e.value.key, e.value.line) == (str(path), key, line) and words in e.value.message


@pytest.mark.parametrize("doc, key, words", [
    ({}, "instances", "missing required key 'instances'"),
    ({"instances": []}, "instances", "expected a mapping, got a list"),
    ({"instances": {"1": {"metrics": {"plan_length": {"median": 3}}}}}, "instances.1.success_rate",
     "missing required key 'success_rate'"),
    ({"instances": {"1": {"success_rate": "all", "metrics": {"plan_length": {"median": 3}}}}},
     "instances.1.success_rate", "expected a finite number, got \"all\""),
    ({"instances": {"1": {"success_rate": 100.0}}}, "instances.1.metrics", "missing required key 'metrics'"),
    ({"instances": {"1": {"success_rate": 100.0, "metrics": {}}}}, "instances.1.metrics.plan_length",
     "missing required key 'plan_length'"),
    ({"instances": {"1": {"success_rate": 100.0, "metrics": {"plan_length": {"median": float("nan")}}}}},
     "instances.1.metrics.plan_length.median", "expected a finite number or null, got NaN"),
    ({"meta": [], "instances": {}}, "meta", "expected a mapping"),
    ({"instances": {}}, "suite", "missing required key 'suite'"),
])
def test_a_baseline_without_what_the_guard_reads_is_refused_before_any_run(fake, tmp_path, doc, key, words):
    calls = tmp_path / "calls"
    path = fake({"a": f"mode: ok\ncalls: {calls}"})
    base = tmp_path / "base.json"
    base.write_text(json.dumps({"format": "asymov-bench-summary/1", **doc}))
    with pytest.raises(InputError) as e:
        load_baseline(base)
    assert (e.value.file, e.value.key) == (str(base), key) and words in e.value.message
    r = CliRunner().invoke(bench, [str(path), "--out", str(tmp_path / "out"), "--check", str(base), "--quiet"])
    assert r.exit_code == 2 and f"{base}: {key}: {words}" in r.stderr and "Traceback" not in r.output
    assert not calls.exists() and not (tmp_path / "out").exists()  # nothing ran, nothing written


def test_a_baseline_of_another_suite_is_refused_before_any_run(fake, tmp_path):
    """The same instance id in another suite is another instance: comparing them said "ok"."""
    calls = tmp_path / "calls"
    path = fake({"1": f"mode: ok\ncalls: {calls}"})
    base = ROOT / "benchmarks" / "ci-baseline.json"
    r = CliRunner().invoke(bench, [str(path), "--runs", "1", "--out", str(tmp_path / "out"), "--check", str(base),
                                   "--quiet"])
    assert r.exit_code == 2 and "Traceback" not in r.output
    assert f"{base}: suite: a baseline of suite 'ci', not of 'fake' (the suite run)" in r.stderr
    assert not calls.exists() and not (tmp_path / "out").exists()


def test_empty_instances_is_an_error_not_every_instance(fake, tmp_path):
    calls = tmp_path / "calls"
    path = fake({"a": f"mode: ok\ncalls: {calls}"})
    for value in ("", " , "):
        r = CliRunner().invoke(bench, [str(path), "--instances", value, "--out", str(tmp_path / "out"), "--quiet"])
        assert r.exit_code == 2 and "asymov: error: --instances: expected instance ids such as 1,2" in r.stderr
    assert not calls.exists()


def test_an_out_folder_that_cannot_be_made_is_refused_before_any_run(fake, tmp_path):
    calls = tmp_path / "calls"
    path = fake({"a": f"mode: ok\ncalls: {calls}"})
    (tmp_path / "afile").write_text("x\n")
    out = tmp_path / "afile" / "out"
    r = CliRunner().invoke(bench, [str(path), "--out", str(out), "--quiet"])
    assert r.exit_code == 2 and "Traceback" not in r.output
    assert f"{out}: cannot write the outputs: [Errno 20] Not a directory (--out: " in r.stderr
    assert not calls.exists()  # refused before the first run


# --- the batch: failures are records ------------------------------------------------------------

def test_crash_hang_and_failure_are_recorded_and_the_batch_goes_on(fake, tmp_path):
    pidfile = tmp_path / "child.pid"
    suite = load_suite(fake({"ok": "mode: ok", "crash": "mode: crash", "segv": "mode: segv",
                             "hang": f"mode: hang\npidfile: {pidfile}", "fail": "mode: fail",
                             "bad": "mode: bad"},
                            per_instance={"hang": "kill_after_s: 1.0"}))
    t0 = time.perf_counter()
    records = run_batch(make_specs(suite, 2), jobs=2)
    assert time.perf_counter() - t0 < 20
    got = {(r["instance"], r["seed"]): r for r in records}
    assert len(got) == 12
    for seed in (0, 1):
        assert got["ok", seed]["outcome"] == "solved" and got["ok", seed]["stats"]["steps"] == 30 + seed
        crash = got["crash", seed]
        assert crash["outcome"] == "crash" and "RuntimeError: boom" in crash["reason"]
        assert "Traceback" in crash["stderr"]
        assert got["segv", seed]["outcome"] == "crash" and "SIGSEGV" in got["segv", seed]["reason"]
        hang = got["hang", seed]
        assert hang["outcome"] == "timeout" and "limit 1 s" in hang["reason"]
        assert 1.0 <= hang["process_time_s"] < 5
        assert got["fail", seed]["outcome"] == "no-plan"
        assert got["fail", seed]["reason"] == "search exhausted after 5000 steps"
        assert got["bad", seed]["outcome"] == "bad-input" and "robots: not good" in got["bad", seed]["reason"]
    child = int(pidfile.read_text())  # the hung planner's own child died with its process group
    for _ in range(100):
        state = Path(f"/proc/{child}/stat")
        if not state.exists() or state.read_text().split(")")[-1].split()[0] == "Z":
            break
        time.sleep(0.05)
    else:
        pytest.fail(f"process {child} of the killed run survived")


def test_warmup_runs_each_seed_twice_on_one_cache(fake, tmp_path):
    calls = tmp_path / "calls.txt"
    suite = load_suite(fake({"w": f"mode: ok\ncalls: {calls}", "cold": f"mode: ok\ncalls: {tmp_path / 'c2'}"},
                            per_instance={"w": "warmup: true"}))
    records = run_batch(make_specs(suite, 2), jobs=2)
    assert all(r["solved"] for r in records)
    lines = sorted(calls.read_text().splitlines())
    assert len(lines) == 4 and lines[0] == lines[1] and lines[2] == lines[3] and lines[1] != lines[2]
    assert all(l.split()[1] != "off" for l in lines)
    assert all(l.split()[1] == "off" for l in (tmp_path / "c2").read_text().splitlines())
    assert all(r["warmup"]["outcome"] == "solved" for r in records if r["instance"] == "w")


# --- statistics and the report -------------------------------------------------------------------

def _record(instance, seed, cpu=None, steps=None, length=None, outcome="solved", reason=""):
    stats = None if cpu is None else {"cpu_time_s": cpu, "steps": steps, "connectivities_explored": steps,
                                      "plan_length": length}
    return {"instance": instance, "seed": seed, "outcome": outcome, "solved": outcome == "solved",
            "exit_code": 0, "reason": reason, "process_time_s": 1.0, "process_cpu_s": 1.0, "memory_mb": 100.0,
            "stats": stats, "warmup": None}


def test_summary_statistics_on_known_numbers(fake):
    suite = load_suite(fake({"a": "mode: ok", "b": "mode: ok"},
                            per_instance={"a": "paper: {cpu_time_s: 0.5, steps: 40}"}))
    records = [_record("a", s, cpu, steps, 28) for s, (cpu, steps) in enumerate(
        [(0.1, 10), (0.2, 20), (0.3, 30), (0.4, 40), (1.0, 100)])]
    records += [_record("a", 5, outcome="timeout", reason="killed after 91.0 s (limit 90 s)"),
                _record("b", 0, outcome="crash", reason="killed by signal SIGSEGV")]
    summary = summarize(suite, records, {"runs": 6, "jobs": 1})
    a = summary["instances"]["a"]
    assert (a["runs"], a["successes"]) == (6, 5) and a["success_rate"] == pytest.approx(500 / 6)
    cpu = a["metrics"]["cpu_time_s"]
    assert (cpu["n"], cpu["median"], cpu["min"], cpu["max"]) == (5, 0.3, 0.1, 1.0)
    assert (cpu["q1"], cpu["q3"]) == (pytest.approx(0.2), pytest.approx(0.4))
    assert cpu["mean"] == pytest.approx(0.4) and cpu["ratio"] == pytest.approx(0.8)
    assert a["metrics"]["steps"]["ratio"] == pytest.approx(1.0) and a["metrics"]["plan_length"]["ratio"] is None
    assert a["failures"] == [{"outcome": "timeout", "reason": "killed after 91.0 s (limit 90 s)", "count": 1,
                              "seeds": [5]}]
    b = summary["instances"]["b"]
    assert b["success_rate"] == 0 and b["metrics"]["cpu_time_s"]["median"] is None
    text = table(summary)
    rows = [line.split() for line in text.splitlines()]
    assert ["(a)", "5/6", "83%", "CPU", "time", "(s)", "0.300", "0.200-0.400", "0.100", "1.00", "0.400", "0.500",
            "0.80"] in rows
    assert ["(b)", "0/1", "0%", "CPU", "time", "(s)", "-", "-", "-", "-", "-", "-", "-"] in rows
    assert "(b) 1 x crash: killed by signal SIGSEGV  (seeds 0)" in text


def test_the_table_adds_the_schedules_makespan_when_robots_act_at_once(fake):
    suite = load_suite(fake({"a": "mode: ok", "b": "mode: ok"}))
    one = [dict(_record("a", s, 0.1, 10, 28), makespan_s=100.0, makespan_ratio=1.0) for s in range(3)]
    assert "makespan/seq" not in table(summarize(suite, one, {"runs": 3, "jobs": 1}))  # one robot: nothing to say
    two = [dict(_record("b", s, 0.1, 10, 20), makespan_s=80.0, makespan_ratio=r) for s, r in enumerate((0.7, 0.8, 0.9))]
    summary = summarize(suite, one + two, {"runs": 3, "jobs": 1})
    assert summary["instances"]["b"]["metrics"]["makespan_ratio"]["median"] == pytest.approx(0.8)
    rows = [line.split() for line in table(summary).splitlines()]
    assert ["makespan/seq", "0.800", "0.750-0.850", "0.700", "0.900", "0.800", "-", "-"] in rows
    assert ["makespan/seq", "1.00", "1.00-1.00", "1.00", "1.00", "1.00", "-", "-"] in rows  # (a), for comparison


def test_the_header_of_a_ray_batch_says_the_cluster_schedules_the_runs(fake):
    """On Ray without --jobs, `jobs` is null (as many as the cluster schedules), and this machine's
    cores are not where the runs ran."""
    suite = load_suite(fake({"a": "mode: ok"}))
    records = [_record("a", 0, 0.1, 10, 28)]
    meta = {"runs": 1, "jobs": None, "executor": "ray", "cpu": "cpu-x", "cpus": 2}
    head = table(summarize(suite, records, meta)).splitlines()[0]
    assert head == ("suite fake: 1 runs per instance, seeds 0-0, on a Ray cluster (as many at a time as the "
                    "cluster schedules), submitted from cpu-x")
    head = table(summarize(suite, records, {**meta, "jobs": 3})).splitlines()[0]
    assert head.endswith("on a Ray cluster (3 at a time), submitted from cpu-x")
    head = table(summarize(suite, records, {**meta, "jobs": 2, "executor": "local"})).splitlines()[0]
    assert head.endswith("on cpu-x (2 cores, 2 at a time)")


# --- the guard -----------------------------------------------------------------------------------

def _summary(rate, time_s, length, steps=None, host="vm", runs=10):
    m = lambda x: {"median": x}
    metrics = {"cpu_time_s": m(time_s), "plan_length": m(length)}
    if steps is not None:
        metrics["steps"] = metrics["connectivities_explored"] = m(steps)
    return {"meta": {"host": host, "cpu": "cpu-x", "machine": "x86_64", "runs": runs},
            "instances": {"1": {"success_rate": rate, "metrics": metrics}}}


def test_guard_flags_each_regression_with_instance_and_amount():
    tol, base = Tolerances(5, 1.5, 0.10), _summary(100.0, 0.2, 28)
    assert all(v == "ok" for v, _ in check(base, base, tol))
    assert all(v == "ok" for v, _ in check(_summary(95.0, 0.3, 30.8), base, tol))  # at the tolerances
    found = check(_summary(90.0, 0.4, 32), base, tol)
    bad = [line for v, line in found if v == "REGRESSION"]
    assert bad == ["(1) success rate 90.0% vs baseline 100.0%: -10.0 points (tolerance -5)",
                   "(1) median CPU time 0.400 s vs baseline 0.200 s: x2.00 (tolerance x1.5)",
                   "(1) median plan length 32 vs baseline 28: +14.3% (tolerance +10%)"]


def test_guard_judges_steps_and_connectivities_and_leaves_time_to_one_machine():
    """Steps and connectivities do not depend on the machine's speed: judged. A null time factor
    reports times without judging them; a baseline from another machine is said to be one."""
    tol = Tolerances(5, None, 0.10, 1.25, 1.25)
    base = _summary(100.0, 0.2, 28, steps=36)
    found = check(_summary(100.0, 0.8, 28, steps=46), base, tol)
    assert [line for v, line in found if v == "REGRESSION"] == [
        "(1) median steps 46 vs baseline 36: x1.28 (tolerance x1.25)",
        "(1) median connectivities 46 vs baseline 36: x1.28 (tolerance x1.25)"]
    assert ("note", "(1) median CPU time 0.800 s vs baseline 0.200 s: x4.00 (not judged: "
                    "median_time_factor is null)") in found
    assert not any("another machine" in line for _, line in found)
    timed = check(_summary(100.0, 0.2, 28, steps=36, host="elsewhere"), base, Tolerances(5, 1.5, 0.10))
    assert [v for v, _ in timed if v == "REGRESSION"] == []
    assert any(v == "note" and "baseline was measured on another machine (vm, cpu-x, x86_64; this one: "
               "elsewhere, cpu-x, x86_64)" in line for v, line in timed)


def test_guard_notes_another_machine_even_when_times_are_not_judged():
    """CI's suite (median_time_factor null) against a baseline from another CPU: said, not judged."""
    base, tol = _summary(100.0, 0.2, 28), Tolerances(5, None, 0.10)
    found = check(_summary(100.0, 0.2, 28, host="elsewhere"), base, tol)
    assert ("note", "the baseline was measured on another machine (vm, cpu-x, x86_64; this one: elsewhere, "
                    "cpu-x, x86_64): its CPU times say little about this one's (not judged: median_time_factor "
                    "is null)") in found
    assert not any("another machine" in line for _, line in check(base, base, tol))


def test_guard_notes_a_baseline_of_another_number_of_runs():
    """Medians over seeds 0-0 against medians over seeds 0-9 are not the same runs: said in a note,
    still judged (a shorter batch is a legitimate quick check)."""
    base, tol = _summary(100.0, 0.2, 28), Tolerances(5, 1.5, 0.10)
    found = check(_summary(0.0, 0.2, 28, runs=1), base, tol)
    assert ("note", "the baseline has 10 runs per instance, this batch 1: rates and medians over other seeds "
                    "compare as estimates, not run for run (--runs 10 for that)") in found
    assert any(v == "REGRESSION" and "success rate 0.0%" in line for v, line in found)
    assert not any("runs per instance" in line for _, line in check(base, base, tol))


def test_ci_suite_judges_no_time():
    """CI runs on whichever machine submits: its suite must never fail on a time."""
    suite = load_suite(ROOT / "benchmarks" / "ci.yaml")
    assert suite.tolerances.median_time_factor is None
    assert suite.tolerances.median_steps_factor and suite.tolerances.median_connectivities_factor


def test_bench_check_exits_1_on_a_regression_and_0_on_an_equal_result(fake, tmp_path):
    path = fake({"a": "mode: ok\ncpu: 0.2"}, extra="tolerances: {median_time_factor: 1.5}")
    base = tmp_path / "base"
    r = CliRunner().invoke(bench, [str(path), "--out", str(base), "--quiet"])
    assert r.exit_code == 0, r.output
    r = CliRunner().invoke(bench, [str(path), "--out", str(tmp_path / "same"), "--check",
                                   str(base / "summary.json"), "--quiet"])
    assert r.exit_code == 0 and "check against" in r.stdout and "REGRESSION" not in r.stdout
    (tmp_path / "a.scene").write_text("mode: ok\ncpu: 0.4")
    r = CliRunner().invoke(bench, [str(path), "--out", str(tmp_path / "slow"), "--check",
                                   str(base / "summary.json"), "--quiet"])
    assert r.exit_code == 1
    assert "REGRESSION (a) median CPU time 0.600 s vs baseline 0.300 s: x2.00 (tolerance x1.5)" in r.stdout


# --- the OMPL log, read by OMPL's own script ----------------------------------------------------

def ompl_database(log_dir: Path, db: Path) -> sqlite3.Connection:
    logs = sorted(map(str, log_dir.glob("*.log")))
    r = subprocess.run([sys.executable, str(STATS_SCRIPT), "-d", str(db), *logs], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return sqlite3.connect(db)


def test_ompl_log_round_trips_through_ompl_benchmark_statistics(fake, tmp_path):
    path = fake({"ok": "mode: ok", "crash": "mode: crash"},
                per_instance={"ok": "paper: {cpu_time_s: 0.266, plan_length: 28}"})
    r = CliRunner().invoke(bench, [str(path), "--out", str(tmp_path / "out"), "--runs", "3", "--quiet"])
    assert r.exit_code == 0, r.output
    db = ompl_database(tmp_path / "out" / "ompl", tmp_path / "bench.db")
    exps = dict(db.execute("SELECT name, runcount FROM experiments"))
    assert exps == {"fake-ok": 3, "fake-crash": 3}
    assert db.execute("SELECT paper_cpu_time_s, paper_plan_length, timelimit FROM experiments "
                      "WHERE name='fake-ok'").fetchone() == (0.266, 28.0, 5.0)
    rows = db.execute("SELECT e.name, r.seed, r.solved, r.time, r.steps, r.plan_length, en.description "
                      "FROM runs r JOIN experiments e ON r.experimentid = e.id "
                      "JOIN enums en ON en.name = 'outcome' AND en.value = r.outcome "
                      "ORDER BY e.name, r.seed").fetchall()
    assert [(name, seed, solved, steps, length, outcome) for name, seed, solved, _, steps, length, outcome
            in rows[:3]] == [("fake-crash", s, 0, None, None, "crash") for s in range(3)]
    assert all(row[3] > 0 for row in rows[:3])  # a crashed run's time: its process's wall time
    assert rows[3:] == [("fake-ok", s, 1, pytest.approx(0.2 * (1 + s)), 30 + s, 28, "solved") for s in range(3)]
    assert db.execute("SELECT name FROM plannerConfigs").fetchall() == [("asymov",)]
    best = db.execute("SELECT avg_solved FROM bestPlannerConfigsPerExperiment ORDER BY avg_solved").fetchall()
    assert best == [(0.0,), (1.0,)]


# --- executors -----------------------------------------------------------------------------------

def test_ray_missing_is_a_clear_error(fake, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    specs = make_specs(load_suite(fake({"a": "mode: ok"})), 1)
    with pytest.raises(ExecutorError, match="needs the 'ray' package: pip install ray"):
        run_batch(specs, executor="ray")


def test_ray_executor_on_a_local_cluster(fake, tmp_path, monkeypatch):
    monkeypatch.setenv("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")  # loopback only, here and in the driver
    ray = pytest.importorskip("ray")
    monkeypatch.setattr(ray._private.ray_constants, "ENABLE_RAY_CLUSTER", False)  # read at import
    path = fake({"ok": "mode: ok", "crash": "mode: crash"})
    ctx = ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        address = ctx.address_info["gcs_address"]
        assert address.startswith("127.0.0.1:")
        r = subprocess.run(asymov_bench(path, "--executor", "ray", "--address", address, "--jobs", 2,
                                        "--out", tmp_path / "out"), capture_output=True, text=True, timeout=300)
    finally:
        ray.shutdown()
    assert r.returncode == 0, r.stderr
    records = json.loads((tmp_path / "out" / "runs.json").read_text())
    assert sorted((x["instance"], x["seed"], x["outcome"]) for x in records) == [
        ("crash", 0, "crash"), ("crash", 1, "crash"), ("ok", 0, "solved"), ("ok", 1, "solved")]
    assert "ray" == json.loads((tmp_path / "out" / "summary.json").read_text())["meta"]["executor"]


def asymov_bench(*args) -> list[str]:
    """The `asymov bench` command line; through its own module until it is registered in the group."""
    from asymov_ompl.cli import main

    if "bench" in main.commands:
        return [sys.executable, "-m", "asymov_ompl.cli", "bench", *map(str, args)]
    return [sys.executable, "-m", "asymov_ompl.cli.bench", *map(str, args)]


# --- the real planner ----------------------------------------------------------------------------

def test_ci_suite_passes_the_regression_guard(tmp_path):
    """What CI keeps: the small suite of benchmarks/ci.yaml, for real, checked against the shipped
    baseline (a regression in success rate, median time or plan length fails this test)."""
    out = tmp_path / "out"
    r = subprocess.run(asymov_bench(ROOT / "benchmarks" / "ci.yaml", "--jobs", 2, "--out", out,
                                    "--check", ROOT / "benchmarks" / "ci-baseline.json"),
                       capture_output=True, text=True, timeout=900, cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "[10/10] (1) seed" in r.stderr and "CPU time (s)" in r.stdout and "10/10 100%" in r.stdout
    records = json.loads((out / "runs.json").read_text())
    assert sorted(x["seed"] for x in records) == list(range(10))
    assert all(x["outcome"] == "solved" and x["stats"]["plan_length"] == 28 for x in records)
    assert all(x["warmup"]["outcome"] == "solved" and x["stats"]["roadmaps_from_cache"] for x in records)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["instances"]["1"]["metrics"]["plan_length"]["ratio"] == 1.0
    assert (out / "runs.csv").read_text().count("\n") == 11
    db = ompl_database(out / "ompl", tmp_path / "real.db")
    assert db.execute("SELECT COUNT(*), SUM(solved), MIN(plan_length) FROM runs").fetchone() == (10, 10, 28)


def test_table_cells_show_counts_as_counts_and_times_with_digits():
    assert (_num(6.0, count=True), _num(6.75, count=True), _num(44.0, count=True)) == ("6", "6.75", "44")
    assert (_num(6.0), _num(0.5), _num(12.34)) == ("6.00", "0.500", "12.3")  # seconds keep their digits
    assert _num(None) == "-"


def test_paired_runs_two_trees_on_the_same_runs(tmp_path):
    """benchmarks/paired.py: the same tree as A and B gives the same steps on each seed (the runs
    are the same runs), a line per seed and a median per instance; a folder that is not a source
    tree is refused by name."""
    script = ROOT / "benchmarks" / "paired.py"
    r = subprocess.run([sys.executable, script, ROOT, ROOT, "--suite", ROOT / "benchmarks" / "ci.yaml",
                        "--seeds", "2", "--cache", tmp_path / "rc"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    pairs = re.findall(r"seed (\d): A [^()]*\([^)]*, (\d+) steps\)  B [^()]*\([^)]*, (\d+) steps\)", r.stdout)
    assert [p[0] for p in pairs] == ["0", "1"], r.stdout
    assert all(a == b and int(a) >= 28 for _, a, b in pairs)  # the same runs: the same searches
    assert "1: median A/B of search CPU" in r.stdout
    whole = subprocess.run([sys.executable, script, ROOT, ROOT, "--suite", ROOT / "benchmarks" / "ci.yaml",
                            "--seeds", "1", "--cache", tmp_path / "rc", "--whole"], capture_output=True, text=True,
                           timeout=600)
    assert whole.returncode == 0, whole.stdout + whole.stderr
    line = re.search(r"^1: median A/B over 1 seeds: (.*)$", whole.stdout, re.M)
    assert line, whole.stdout
    medians = dict(part.split() for part in line.group(1).split(", "))
    assert {"total", "inputs", "roadmaps", "search", "postprocess", "validation"} <= set(medians)
    assert all(float(v) > 0 for v in medians.values())
    bad = subprocess.run([sys.executable, script, ROOT, tmp_path, "--suite", ROOT / "benchmarks" / "ci.yaml"],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and f"{tmp_path}: not a source tree" in bad.stderr
