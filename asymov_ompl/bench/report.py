"""What a batch leaves: the summary (Table 1 columns beside the paper's), JSON, CSV, OMPL logs.

The paper gives means over 50 runs, so the ratio beside each figure is our mean over the paper's;
the median and spread (IQR, min, max) are over the successful runs.
"""
from __future__ import annotations

import csv
import datetime
import json
import os
import platform
import socket
import statistics
from collections import Counter
from pathlib import Path

from .. import __version__
from ..errors import InputError
from ..symbolic.taskplanners import DEFAULT_BACKEND
from .runner import FAILURES
from .suite import METRICS, Instance, Suite

LABELS = {"cpu_time_s": "CPU time (s)", "steps": "steps", "connectivities_explored": "connectivities",
          "plan_length": "plan length", "process_time_s": "process (s)", "makespan_ratio": "makespan/seq"}
EXTRA = ("process_time_s", "makespan_s", "makespan_ratio")  # in the JSON and CSV summaries; the
# printed table adds makespan/seq (the schedule's makespan over the plan run one action at a time)
# when some instance's robots act at the same time
RUN_COLUMNS = ("instance", "seed", "outcome", "solved", "exit_code", *METRICS, "heuristic_calls", "expansions",
               "reinstantiations", "total_time_s", "process_time_s", "process_cpu_s", "memory_mb", "warmup_time_s",
               "makespan_s", "makespan_ratio", "reason")
SUMMARY_COLUMNS = ("instance", "name", "runs", "successes", "success_rate", "metric", "n", "median", "q1",
                   "q3", "min", "max", "mean", "paper", "ratio")


def machine() -> dict:
    """Where the numbers were measured (the paper's: a 3.2 GHz Pentium 4 HT)."""
    cpu = platform.processor() or platform.machine()
    try:
        cpu = next(l.split(":", 1)[1].strip() for l in Path("/proc/cpuinfo").read_text().splitlines()
                   if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    try:
        from importlib.metadata import version
        ompl = version("ompl")
    except Exception:
        ompl = "unknown"
    return {"host": socket.gethostname(), "cpu": cpu, "machine": platform.machine(), "cpus": os.cpu_count(),
            "python": platform.python_version(), "asymov": __version__, "ompl": ompl,
            "date": datetime.datetime.now().isoformat(timespec="seconds")}


def spread(xs: list[float]) -> dict:
    """n, median, quartiles (inclusive method: exact on small samples), min, max, mean."""
    if not xs:
        return {"n": 0, "median": None, "q1": None, "q3": None, "min": None, "max": None, "mean": None}
    q1, _, q3 = statistics.quantiles(xs, n=4, method="inclusive") if len(xs) > 1 else (xs[0],) * 3
    return {"n": len(xs), "median": statistics.median(xs), "q1": q1, "q3": q3, "min": min(xs),
            "max": max(xs), "mean": statistics.fmean(xs)}


def value(record: dict, key: str):
    if key in record:
        return record[key]
    return (record.get("stats") or {}).get(key)


def summarize(suite: Suite, records: list[dict], meta: dict) -> dict:
    instances = {}
    for inst in suite.instances:
        rs = [r for r in records if r["instance"] == inst.id]
        ok = [r for r in rs if r["solved"]]
        metrics = {}
        for m in (*METRICS, *EXTRA):
            s = spread([float(v) for v in (value(r, m) for r in ok) if v is not None])
            paper = inst.paper.get(m)
            s.update(paper=paper, ratio=s["mean"] / paper if paper and s["mean"] is not None else None)
            metrics[m] = s
        groups = Counter((r["outcome"], r["reason"]) for r in rs if not r["solved"])
        failures = [{"outcome": o, "reason": why, "count": n,
                     "seeds": [r["seed"] for r in rs if (r["outcome"], r["reason"]) == (o, why)]}
                    for (o, why), n in groups.most_common()]
        instances[inst.id] = {
            "name": inst.name, "runs": len(rs), "successes": len(ok),
            "success_rate": 100.0 * len(ok) / len(rs) if rs else None,
            "outcomes": dict(Counter(r["outcome"] for r in rs)), "failures": failures, "metrics": metrics}
    return {"format": "asymov-bench-summary/1", "suite": suite.name, "suite_file": str(suite.path),
            "paper": suite.paper, "meta": meta, "instances": instances}


def _num(x, count: bool = False) -> str:
    """A table cell: counts (steps, plan lengths) without decimals when whole, times to 3 digits."""
    if x is None:
        return "-"
    if float(x).is_integer() and (count or abs(x) >= 10):
        return str(int(x))
    return f"{x:.3f}" if abs(x) < 1 else f"{x:.2f}" if abs(x) < 10 else f"{x:.1f}"


def _where(meta: dict) -> str:
    """Where the runs ran: on Ray, not on this machine's cores, and without --jobs (`jobs`
    null) as many at a time as the cluster schedules."""
    if meta.get("executor") == "ray":
        at = f"{meta['jobs']} at a time" if meta.get("jobs") else "as many at a time as the cluster schedules"
        return f"on a Ray cluster ({at}), submitted from {meta.get('cpu')}"
    return f"on {meta.get('cpu')} ({meta.get('cpus')} cores, {meta.get('jobs')} at a time)"


def table(summary: dict) -> str:
    """The printed report: one block of Table 1 columns per instance, then why runs failed."""
    meta, paper = summary["meta"], summary.get("paper") or {}
    lines = [f"suite {summary['suite']}: {meta.get('runs')} runs per instance, seeds 0-{meta.get('runs', 1) - 1}, "
             f"{_where(meta)}"]
    if paper:
        lines.append(f"paper: {paper.get('source', '')}; {paper.get('machine', '')}".strip("; "))
    head = ("instance", "solved", "column", "median", "IQR", "min", "max", "mean", "paper", "ratio")
    rows = [head]
    parallel = any((s["metrics"].get("makespan_ratio") or {}).get("min") not in (None, 1.0)
                   for s in summary["instances"].values())
    shown = (*METRICS, "makespan_ratio") if parallel else METRICS
    for id_, s in summary["instances"].items():
        solved = f"{s['successes']}/{s['runs']} {s['success_rate']:.0f}%" if s["runs"] else "0/0"
        for n, m in enumerate(shown):
            x = s["metrics"][m]
            c = not m.endswith(("_s", "_ratio"))  # a count
            iqr = f"{_num(x['q1'], c)}-{_num(x['q3'], c)}" if x["n"] else "-"
            rows.append((f"({id_})" if n == 0 else "", solved if n == 0 else "", LABELS[m], _num(x["median"], c),
                         iqr, _num(x["min"], c), _num(x["max"], c), _num(x["mean"], c), _num(x["paper"], c),
                         f"{x['ratio']:.2f}" if x["ratio"] is not None else "-"))
    widths = [max(len(r[c]) for r in rows) for c in range(len(head))]
    lines += ["  ".join(v.ljust(w) if c < 3 else v.rjust(w) for c, (v, w) in enumerate(zip(r, widths))).rstrip()
              for r in rows]
    lines.append("CPU time: the search's (roadmap precomputation excluded); spread over solved runs; "
                 "ratio = our mean / the paper's figure (a mean)")
    fails = [(id_, f) for id_, s in summary["instances"].items() for f in s["failures"]]
    if fails:
        lines.append("failed runs:")
        for id_, f in fails:
            seeds = ", ".join(map(str, f["seeds"][:8])) + (", ..." if len(f["seeds"]) > 8 else "")
            lines.append(f"  ({id_}) {f['count']} x {f['outcome']}: {f['reason'] or '-'}  (seeds {seeds})")
    return "\n".join(lines) + "\n"


def prepare_out(out: Path) -> None:
    """Make the output folder, or an InputError naming it and --out: before the first run, so a
    batch is not run only to find at its end that its outputs cannot be written."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        where = f": {e.filename}" if e.filename and Path(e.filename) != out else ""
        raise InputError(f"cannot write the outputs: [Errno {e.errno}] {e.strerror}{where} "
                         f"(--out: give a folder that can be made and written)", file=out) from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise InputError("cannot write the outputs: the folder is not writable "
                         "(--out: give a folder that can be made and written)", file=out)


def write_outputs(out: Path, suite: Suite, records: list[dict], summary: dict) -> list[Path]:
    """runs.json/csv, summary.json/csv, table.txt and one OMPL log per instance in `out`."""
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "runs.json", out / "summary.json", out / "runs.csv", out / "summary.csv",
               out / "table.txt"]
    written[0].write_text(json.dumps(records, indent=1) + "\n")
    written[1].write_text(json.dumps(summary, indent=1) + "\n")
    with open(written[2], "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(RUN_COLUMNS)
        for r in records:
            warm = (r.get("warmup") or {}).get("process_time_s")
            w.writerow([warm if c == "warmup_time_s" else value(r, c) for c in RUN_COLUMNS])
    with open(written[3], "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(SUMMARY_COLUMNS)
        for id_, s in summary["instances"].items():
            for m, x in s["metrics"].items():
                w.writerow([id_, s["name"], s["runs"], s["successes"], s["success_rate"], m,
                            *(x[k] for k in SUMMARY_COLUMNS[6:])])
    written[4].write_text(table(summary))
    (out / "ompl").mkdir(exist_ok=True)
    for inst in suite.instances:
        path = out / "ompl" / f"{suite.name}-{inst.id}.log"
        path.write_text(ompl_log(suite, inst, [r for r in records if r["instance"] == inst.id],
                                 summary["meta"]))
        written.append(path)
    return written


# --- OMPL benchmark log ------------------------------------------------------------------------
# The format of ompl::tools::Benchmark::saveResultsToStream, as ompl_benchmark_statistics.py reads
# it: one experiment (= one instance) per file, one planner, one line per run.

OUTCOME_ENUM = ("solved", *FAILURES)
RUN_PROPERTIES = (  # (column, OMPL type, how to get it from a record)
    ("time", "REAL", lambda r: value(r, "cpu_time_s") if r.get("stats") else r["process_time_s"]),
    ("solved", "BOOLEAN", lambda r: int(r["solved"])),
    ("outcome", "ENUM", lambda r: OUTCOME_ENUM.index(r["outcome"])),
    ("seed", "INTEGER", lambda r: r["seed"]),
    *((m, "INTEGER", lambda r, m=m: value(r, m)) for m in METRICS[1:]),  # steps, connectivities, length
    ("heuristic_calls", "INTEGER", lambda r: value(r, "heuristic_calls")),
    ("total_time", "REAL", lambda r: value(r, "total_time_s")),
    ("process_time", "REAL", lambda r: r["process_time_s"]),
    ("memory", "REAL", lambda r: r["memory_mb"]),
)


def ompl_log(suite: Suite, inst: Instance, records: list[dict], meta: dict) -> str:
    """One instance's runs as an OMPL benchmark log (time = search CPU time, or the process's
    wall time for a run that left no statistics)."""
    props = [("instance", "TEXT", inst.id), ("instance_name", "TEXT", inst.name.replace(" = ", " "))]
    props += [(f"paper_{m}", "REAL", inst.paper[m]) for m in METRICS if m in inst.paper]
    props.append(("paper_machine", "TEXT", suite.paper.get("machine", "")))
    props = [p for p in props if str(p[2]).strip()]  # the parser needs `name TYPE = value`
    total = sum((r["process_time_s"] or 0) + ((r.get("warmup") or {}).get("process_time_s") or 0)
                for r in records)
    setup = (f"suite {suite.path}\ninstance ({inst.id}) {inst.name}\ndomain {inst.domain}\n"
             f"problem {inst.problem}\nscene {inst.scene}\nwarm-up {inst.warmup}\n"
             f"command {' '.join(suite.command or ('asymov', 'plan'))} {' '.join(inst.args)}\n")
    cpu = f"{meta.get('cpu')}\n{meta.get('cpus')} cores, Python {meta.get('python')}, OMPL {meta.get('ompl')}\n"
    out = [f"asymov-ompl version {meta.get('asymov', __version__)}",
           f"Experiment {suite.name}-{inst.id}",  # the parser keeps the last word only
           f"{len(props)} experiment properties",
           *(f"{name} {kind} = {v}" for name, kind, v in props),
           f"Running on {meta.get('host', 'UNKNOWN').split()[0]}",
           f"Starting at {meta.get('date')}",
           "<<<|", setup.rstrip("\n"), "|>>>", "<<<|", cpu.rstrip("\n"), "|>>>",
           f"{min((r['seed'] for r in records), default=0)} is the random seed",
           f"{inst.time_limit_s:g} seconds per run",
           "0 MB per run",
           f"{len(records)} runs per planner",
           f"{total:.3f} seconds spent to collect the data",
           "1 enum type",
           "|".join(("outcome", *OUTCOME_ENUM)),
           "1 planners",
           "asymov",
           "3 common properties",
           f"task_planner VARCHAR = {_arg(inst.args, '--task-planner') or DEFAULT_BACKEND}",
           f"time_limit REAL = {inst.time_limit_s:g}",
           f"warmup BOOLEAN = {int(inst.warmup)}",
           f"{len(RUN_PROPERTIES)} properties for each run",
           *(f"{name} {kind}" for name, kind, _ in RUN_PROPERTIES),
           f"{len(records)} runs"]
    for r in records:
        out.append("".join(f"{_cell(get(r))}; " for _, _, get in RUN_PROPERTIES))
    out.append(".")
    return "\n".join(out) + "\n"


def _cell(v) -> str:
    return "" if v is None else str(v)


def _arg(args: tuple[str, ...], name: str) -> str | None:
    for i, a in enumerate(args):
        if a == name and i + 1 < len(args):
            return args[i + 1]
        if a.startswith(name + "="):
            return a.split("=", 1)[1]
    return None
