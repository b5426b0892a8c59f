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
        a, b = (s["metrics"]["cpu_time_s"]["median"] for s in (now, base))
        if a is not None and b:
            out.append((_verdict(a > b * tol.median_time_factor),
                        f"({id_}) median CPU time {a:.3f} s vs baseline {b:.3f} s: x{a / b:.2f} "
                        f"(tolerance x{tol.median_time_factor:g})"))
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
    return out


def _verdict(regressed: bool) -> str:
    return "REGRESSION" if regressed else "ok"
