"""`--check BASELINE.json`: compare a summary with a baseline summary, within the suite's tolerances.

A regression is a success rate lower by more than `success_rate_drop` points, or a median search
CPU time above baseline x `median_time_factor`, or a median plan length above baseline x
(1 + `median_plan_length_increase`). Instances absent from either side are reported, not judged.
"""
from __future__ import annotations

import json
from pathlib import Path

from ..errors import InputError
from .suite import Tolerances


def load_baseline(path: str | Path) -> dict:
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise InputError(f"cannot read the baseline: {e}", file=path) from None
    if not isinstance(doc, dict) or doc.get("format") != "asymov-bench-summary/1":
        raise InputError("not a bench summary (summary.json written by `asymov bench`)", file=path)
    return doc


def check(summary: dict, baseline: dict, tol: Tolerances) -> tuple[list[str], list[str]]:
    """-> (regressions, notes); each line names the instance and the amount."""
    regressions, notes = [], []
    for id_, now in summary["instances"].items():
        base = baseline["instances"].get(id_)
        if base is None:
            notes.append(f"({id_}): not in the baseline, not checked")
            continue
        drop = base["success_rate"] - now["success_rate"]
        line = (f"({id_}) success rate {now['success_rate']:.1f}% vs baseline {base['success_rate']:.1f}%: "
                f"{-drop:+.1f} points (tolerance -{tol.success_rate_drop:g})")
        (regressions if drop > tol.success_rate_drop + 1e-9 else notes).append(line)
        for metric, label, limit, show in (
                ("cpu_time_s", "median CPU time", tol.median_time_factor, lambda r: f"x{r:.2f}"),
                ("plan_length", "median plan length", 1 + tol.median_plan_length_increase,
                 lambda r: f"{100 * (r - 1):+.1f}%")):
            a, b = now["metrics"][metric]["median"], base["metrics"][metric]["median"]
            if a is None or not b:
                notes.append(f"({id_}) {label}: no solved runs {'now' if a is None else 'in the baseline'}")
                continue
            allowed = f"x{limit:g}" if metric == "cpu_time_s" else f"+{100 * (limit - 1):g}%"
            line = f"({id_}) {label} {a:g} vs baseline {b:g}: {show(a / b)} (tolerance {allowed})"
            (regressions if a > b * limit + 1e-12 else notes).append(line)
    for id_ in baseline["instances"]:
        if id_ not in summary["instances"]:
            notes.append(f"({id_}): in the baseline, not run now")
    return regressions, notes
