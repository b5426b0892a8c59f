"""One benchmark run: the planner's command line in a subprocess of its own, read back from `--json`.

A run is a fresh process (OMPL's seed takes effect only before its first sampler) in a process group
of its own, so a run past its time limit is killed with everything it started. Whatever happens --
crash, hang, non-zero exit -- `run_one` returns a record saying so instead of raising, so a batch
goes on. `run_one` takes and returns plain data: the cluster executors ship it as it is.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from .suite import Suite

# exit code of `asymov plan` (docs/cli.md) -> outcome
OUTCOMES = {0: "solved", 1: "no-plan", 2: "bad-input", 3: "backend", 4: "rejected"}
FAILURES = ("no-plan", "timeout", "crash", "bad-input", "backend", "rejected", "error")


@dataclass(frozen=True)
class RunSpec:
    instance: str
    seed: int
    domain: str
    problem: str
    scene: str
    warmup: bool  # run once to build the seed's roadmaps into a cache, then the measured run
    args: tuple[str, ...]
    time_limit_s: float  # the planner's own search limit (--time-limit)
    kill_after_s: float  # wall-clock limit of one planner process
    command: tuple[str, ...] | None = None  # None: this Python's `-m asymov_ompl.cli plan`


def make_specs(suite: Suite, runs: int) -> list[RunSpec]:
    """Seeds 0..runs-1 for every instance, interleaved so partial results cover every instance."""
    return [RunSpec(i.id, seed, str(i.domain), str(i.problem), str(i.scene), i.warmup, i.args,
                    i.time_limit_s, i.kill_after_s, suite.command)
            for seed in range(runs) for i in suite.instances]


def run_one(spec: RunSpec) -> dict:
    """Warm-up (when asked) and the measured run of one seed: the run's record."""
    record = {"instance": spec.instance, "seed": spec.seed}
    with tempfile.TemporaryDirectory(prefix="asymov-bench-") as tmp:
        cache = str(Path(tmp) / "roadmaps") if spec.warmup else "off"
        warm = None
        if spec.warmup:
            warm = _attempt(spec, Path(tmp), cache)
            if warm["outcome"] not in ("solved", "no-plan"):
                return {**record, **warm, "reason": f"warm-up: {warm['reason']}", "warmup": _brief(warm)}
        run = _attempt(spec, Path(tmp), cache)
    return {**record, **run, "warmup": _brief(warm) if warm else None}


def failed_record(spec: RunSpec, reason: str) -> dict:
    """The record of a run the executor itself could not carry out."""
    return {"instance": spec.instance, "seed": spec.seed, "outcome": "error", "solved": False,
            "exit_code": None, "reason": reason, "process_time_s": None, "process_cpu_s": None,
            "memory_mb": None, "stats": None, "warmup": None}


def _brief(r: dict) -> dict:
    return {k: r[k] for k in ("outcome", "exit_code", "process_time_s")}


def _attempt(spec: RunSpec, tmp: Path, cache: str) -> dict:
    out = tmp / "plan.json"
    out.unlink(missing_ok=True)
    head = list(spec.command) if spec.command else [sys.executable, "-m", "asymov_ompl.cli", "plan"]
    cmd = [*head, spec.domain, spec.problem, spec.scene, "--seed", str(spec.seed),
           "--time-limit", str(spec.time_limit_s), "--json", str(out), "--roadmap-cache", cache, "--quiet",
           *spec.args]
    try:
        code, wall, usage = _execute(cmd, spec.kill_after_s, tmp / "stderr.txt")
    except OSError as e:
        return {**failed_record(spec, f"cannot start {cmd[0]}: {e}"), "process_time_s": 0.0}
    stderr = (tmp / "stderr.txt").read_text(errors="replace")
    doc = _read_json(out)
    outcome, reason = _judge(code, doc, stderr, wall, spec.kill_after_s)
    r = {"outcome": outcome, "solved": outcome == "solved", "exit_code": code, "reason": reason,
         "process_time_s": round(wall, 4),
         "process_cpu_s": round(usage.ru_utime + usage.ru_stime, 4),
         "memory_mb": round(usage.ru_maxrss / 1024, 1),  # Linux: KiB
         "stats": doc.get("stats") if doc else None}
    schedule = (doc or {}).get("schedule") if outcome == "solved" else None
    if isinstance(schedule, dict) and schedule.get("sequential"):
        r["makespan_s"] = schedule["makespan"]
        r["makespan_ratio"] = round(schedule["makespan"] / schedule["sequential"], 4)
    if outcome != "solved":
        r["stderr"] = "\n".join(stderr.splitlines()[-20:])
    return r


def _judge(code: int | None, doc: dict | None, stderr: str, wall: float, limit: float) -> tuple[str, str]:
    """(outcome, reason) from the exit code, cross-checked with the JSON the planner wrote."""
    last = next((l.strip() for l in reversed(stderr.splitlines()) if l.strip()), "")
    if code is None:
        return "timeout", f"killed after {wall:.1f} s (limit {limit:g} s)"
    if code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = str(-code)
        return "crash", f"killed by signal {name}" + (f": {last}" if last else "")
    outcome = OUTCOMES.get(code)
    if outcome == "solved" and not (doc and doc.get("solved")):
        return "crash", "exit 0 but no solved plan in the JSON"
    if outcome in ("no-plan", "rejected") and doc is None:
        return "crash", f"exit {code} without a plan JSON" + (f": {last}" if last else "")
    if outcome is None:
        return "crash", f"exit {code}" + (f": {last}" if last else "")
    if outcome == "no-plan":
        return outcome, str(doc.get("reason") or last)
    if outcome == "rejected":
        return outcome, str((doc.get("rejected") or {}).get("message") or last)
    return outcome, "" if outcome == "solved" else last


def _read_json(path: Path) -> dict | None:
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) else None


# --- processes ---------------------------------------------------------------------------------

_live: set[int] = set()  # process groups running now, so an interrupted batch can end them
_lock = threading.Lock()


def _execute(cmd: list[str], limit: float, stderr_path: Path):
    """Run `cmd` in a new session; kill its group past `limit` s. -> (exit code or None, wall, rusage)."""
    t0 = time.perf_counter()
    with open(stderr_path, "wb") as err:
        proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=err,
                                start_new_session=True)
    with _lock:
        _live.add(proc.pid)
    killed = False
    try:
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)  # wait4: the child's own rusage
            if pid:
                break
            if time.perf_counter() - t0 > limit:
                _kill_group(proc.pid)
                killed = True
                pid, status, usage = os.wait4(proc.pid, 0)
                break
            time.sleep(0.01)
    finally:
        wall = time.perf_counter() - t0
        _kill_group(proc.pid)  # whatever the planner left behind
        with _lock:
            _live.discard(proc.pid)
    proc.returncode = os.waitstatus_to_exitcode(status)  # reaped here: tell Popen
    return (None if killed else proc.returncode), wall, usage


def _kill_group(pgid: int) -> None:
    try:
        os.killpg(pgid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def kill_running() -> None:
    """End the process groups of the runs in progress (the batch was interrupted)."""
    with _lock:
        for pgid in list(_live):
            _kill_group(pgid)
