"""`--check BASELINE.json`: compare a summary with a baseline summary, within the suite's tolerances.

A regression is a success rate lower by more than `success_rate_drop` points, a median plan length
above baseline x (1 + `median_plan_length_increase`), a median of steps or connectivities above
baseline x its factor, or a median search CPU time above baseline x `median_time_factor`. Time is
the one figure that depends on the machine: a baseline from another machine is said so in a note,
and a suite whose `median_time_factor` is null (CI's) reports times without judging them.
Instances absent from either side are reported, not judged; so is a baseline of another number of
runs. A baseline of another suite is refused: its instance ids name other instances.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from ..errors import InputError
from .suite import Tolerances


def load_baseline(path: str | Path, suite: str | None = None) -> dict:
    """A baseline summary, its structure checked (before any run: `check` reads these keys), of
    the suite named `suite` when given."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise InputError(f"cannot read the baseline: {e}", file=path) from None
    except RecursionError:
        raise InputError("cannot read the baseline: the JSON is nested too deeply", file=path) from None
    if not isinstance(doc, dict) or doc.get("format") != "asymov-bench-summary/1":
        raise InputError("not a bench summary (summary.json written by `asymov bench`)", file=path)
    _check_structure(doc, path)
    if suite is not None and doc["suite"] != suite:
        raise InputError(f"a baseline of suite '{doc['suite']}', not of '{suite}' (the suite run): an "
                         f"instance id names an instance of its own suite; give a summary.json of '{suite}'",
                         file=path, key="suite")
    return doc


def _check_structure(doc: dict, path: Path) -> None:
    """What `check` reads: instances -> {id: {success_rate, metrics: {plan_length: {median}, ...}}},
    the suite's name, and meta a mapping; an InputError naming the file and the key path otherwise."""
    def fail(message: str, key: str):
        raise InputError(f"{message} (a summary.json written by `asymov bench` has it)", file=path, key=key)

    def mapping(parent: dict, name: str, key: str, required: bool = True) -> dict:
        if name not in parent:
            if required:
                fail(f"missing required key '{name}'", key)
            return {}
        if not isinstance(parent[name], dict):
            fail(f"expected a mapping, got {_kind(parent[name])}", key)
        return parent[name]

    def number(x, key: str, none: bool = False) -> None:
        if x is None and none:
            return
        if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
            fail(f"expected a finite number{' or null' if none else ''}, got {_kind(x)}", key)

    mapping(doc, "meta", "meta", required=False)
    for id_, s in mapping(doc, "instances", "instances").items():
        key = f"instances.{id_}"
        if not isinstance(s, dict):
            fail(f"expected a mapping, got {_kind(s)}", key)
        if "success_rate" not in s:
            fail("missing required key 'success_rate'", f"{key}.success_rate")
        number(s["success_rate"], f"{key}.success_rate")
        metrics = mapping(s, "metrics", f"{key}.metrics")
        if "plan_length" not in metrics:
            fail("missing required key 'plan_length'", f"{key}.metrics.plan_length")
        for m in metrics:
            x = mapping(metrics, m, f"{key}.metrics.{m}")
            if m == "plan_length" and "median" not in x:
                fail("missing required key 'median'", f"{key}.metrics.{m}.median")
            number(x.get("median"), f"{key}.metrics.{m}.median", none=True)
    if "suite" not in doc:
        fail("missing required key 'suite'", "suite")
    if not isinstance(doc["suite"], str):
        fail(f"expected the suite's name, got {_kind(doc['suite'])}", "suite")


def _kind(x) -> str:
    if x is None:
        return "null"
    if isinstance(x, (dict, list)):
        return "a mapping" if isinstance(x, dict) else "a list"
    return json.dumps(x) if isinstance(x, (bool, int, float, str)) and len(str(x)) < 40 else type(x).__name__


def check(summary: dict, baseline: dict, tol: Tolerances) -> list[tuple[str, str]]:
    """-> [(verdict, line)], verdict 'REGRESSION', 'ok' or 'note'; each line names the instance
    and the amount."""
    out = []
    for id_, now in summary["instances"].items():
        base = baseline["instances"].get(id_)
        if base is None:
            out.append(("note", f"({id_}) not in the baseline: not checked"))
            continue
        change = now["success_rate"] - base["success_rate"]
        out.append((_verdict(-change > tol.success_rate_drop),
                    f"({id_}) success rate {now['success_rate']:.1f}% vs baseline {base['success_rate']:.1f}%: "
                    f"{change:+.1f} points (tolerance -{tol.success_rate_drop:g})"))
        times = _medians(now, base, "cpu_time_s")
        if times and tol.median_time_factor is None:
            out.append(("note", f"({id_}) median CPU time {times[0]:.3f} s vs baseline {times[1]:.3f} s: "
                                f"x{times[0] / times[1]:.2f} (not judged: median_time_factor is null)"))
        elif times:
            out.append(_factor(id_, "median CPU time", times, tol.median_time_factor, "{:.3f} s"))
        for metric, label, factor in (("steps", "median steps", tol.median_steps_factor),
                                      ("connectivities_explored", "median connectivities",
                                       tol.median_connectivities_factor)):
            pair = _medians(now, base, metric)
            if pair and factor is not None:
                out.append(_factor(id_, label, pair, factor, "{:g}"))
        a, b = (s["metrics"]["plan_length"]["median"] for s in (now, base))
        if a is not None and b:
            out.append((_verdict(a > b * (1 + tol.median_plan_length_increase)),
                        f"({id_}) median plan length {a:g} vs baseline {b:g}: {100 * (a / b - 1):+.1f}% "
                        f"(tolerance +{100 * tol.median_plan_length_increase:g}%)"))
        if a is None or not b:
            out.append(("note", f"({id_}) no solved run {'now' if a is None else 'in the baseline'}: "
                                f"medians not compared"))
    out += [("note", f"({id_}) in the baseline, not run now") for id_ in baseline["instances"]
            if id_ not in summary["instances"]]
    runs, base_runs = (s.get("meta", {}).get("runs") for s in (summary, baseline))
    if runs != base_runs:
        same = f" (--runs {base_runs} for that)" if base_runs is not None else ""
        out.append(("note", f"the baseline has {base_runs if base_runs is not None else 'an unknown number of'} "
                            f"runs per instance, this batch {runs}: rates and medians over other seeds "
                            f"compare as estimates, not run for run{same}"))
    here, there = _machine(summary), _machine(baseline)
    if here != there:
        why = ("not judged: median_time_factor is null" if tol.median_time_factor is None
               else "make a baseline here, docs/bench.md")
        out.append(("note", f"the baseline was measured on another machine ({there or 'unknown'}; this "
                            f"one: {here}): its CPU times say little about this one's ({why})"))
    return out


def _medians(now: dict, base: dict, metric: str) -> tuple[float, float] | None:
    a, b = (s["metrics"].get(metric, {}).get("median") for s in (now, base))
    return (a, b) if a is not None and b else None


def _factor(id_: str, label: str, pair: tuple[float, float], factor: float, fmt: str) -> tuple[str, str]:
    a, b = pair
    return (_verdict(a > b * factor), f"({id_}) {label} {fmt.format(a)} vs baseline {fmt.format(b)}: "
                                      f"x{a / b:.2f} (tolerance x{factor:g})")


def _machine(summary: dict) -> str:
    meta = summary.get("meta", {})
    return ", ".join(str(meta[k]) for k in ("host", "cpu", "machine") if meta.get(k))


def _verdict(regressed: bool) -> str:
    return "REGRESSION" if regressed else "ok"
