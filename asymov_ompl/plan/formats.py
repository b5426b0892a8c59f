"""Plan files for other tools (docs/plan-format.md): the JSON Schema of the plan document, the IPC
text plan that plan validators such as VAL read, and the trajectories as CSV with nominal times.
"""
from __future__ import annotations

import csv
import json
import math
import re
from functools import lru_cache
from pathlib import Path

from ..errors import InputError
from .files import atomic_path, write_text

SCHEMA_PATH = Path(__file__).with_name("plan.schema.json")
NOMINAL_SPEED = 0.5  # m/s along a path (xy length of the reference point): the CSV's clock
ACTION_DURATION = 1.0  # s for an action without motion (take, put, symbolic)
CSV_COLUMNS = ["action_index", "action", "robot", "roadmap", "t", "x", "y", "yaw"]


@lru_cache(maxsize=1)
def _validator():
    import jsonschema  # 65 ms of imports: only where a document is read

    return jsonschema.Draft202012Validator(json.loads(SCHEMA_PATH.read_text(encoding="utf-8")))


def validate_document(doc, source: str | Path | None = None) -> None:
    """Raise an InputError naming the first offending key (e.g. `plan[3].motion.roadmap`) unless
    `doc` is a plan document (format asymov-plan/1 or /2)."""
    from jsonschema.exceptions import best_match

    err = best_match(_validator().iter_errors(doc))
    if err is None:
        dims: dict = {}  # per robot (format 2 names it; format 1: the document's), the first state's length
        for i, step in enumerate(doc["plan"]):
            path = (step.get("motion") or {}).get("path") or []
            robot = step.get("robot")
            for k, q in enumerate(path):
                if not all(math.isfinite(v) for v in q):
                    raise InputError(f"not an asymov-plan document: a state with a value that is not a finite "
                                     f"number: {q}", file=source, key=f"plan[{i}].motion.path[{k}]")
                want = dims.setdefault(robot, len(q))
                if len(q) != want:
                    whose = f"robot {robot}'s" if robot is not None else "the plan's"
                    raise InputError(f"not an asymov-plan document: a state of {len(q)} values where {whose} "
                                     f"states have {want}", file=source, key=f"plan[{i}].motion.path[{k}]")
        return
    key = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in err.absolute_path).lstrip(".")
    raise InputError(f"not an asymov-plan document: {err.message}", file=source, key=key or None)


def write_plan_file(doc: dict, path: str | Path) -> None:
    """IPC plan: one `(ACTION ARG ...)` a line, then the unit cost (the number of actions)."""
    lines = [f"({' '.join([s['action']] + s['args'])})" for s in doc["plan"]]
    write_text(path, "\n".join(lines + [f"; cost = {len(lines)} (unit cost)"]) + "\n")


_STEP = re.compile(r"^\s*(?:\d+(?:\.\d+)?\s*:\s*)?\(([^()]*)\)")


def read_plan_file(path: str | Path) -> list[tuple[str, list[str]]]:
    """(action, args) of an IPC plan file; `;` comments and `0: (...)` time stamps allowed."""
    out = []
    for n, line in enumerate(Path(path).read_text().splitlines(), 1):
        text = line.split(";", 1)[0].strip()
        if not text:
            continue
        m = _STEP.match(text)
        if m is None or not m.group(1).split():
            raise InputError(f"not a plan step: {line.strip()!r}", file=path, line=n)
        name, *args = m.group(1).split()
        out.append((name, args))
    return out


def write_trajectories_csv(doc: dict, path: str | Path, arms: set[str] | None = None) -> int:
    """One row per path state of every motion, t in seconds: the schedule's (a format-2
    document's motion `times`), else a nominal clock for a format-1 one (NOMINAL_SPEED along the
    paths, ACTION_DURATION per action without motion, one action after the other). A mobile
    base's state goes in x, y, yaw, an arm's in q1..qN; a plan with both has both groups, each
    row filling its own. `arms`: the motions' entities (lower case) that are arms or what arms
    carry; None: a state of 3 values is a base's. Returns the number of rows."""
    motions = [s["motion"] for s in doc["plan"] if s.get("motion")]

    def is_arm(m) -> bool:
        return m["robot"].lower() in arms if arms is not None else len(m["path"][0]) != 3

    n_q = max((len(m["path"][0]) for m in motions if is_arm(m)), default=0)
    bases = any(not is_arm(m) for m in motions) or not motions
    columns = CSV_COLUMNS[:-3] + (CSV_COLUMNS[-3:] if bases else []) + [f"q{k + 1}" for k in range(n_q)]
    rows, t = 0, 0.0
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for i, step in enumerate(doc["plan"]):
            m = step.get("motion")
            if not m:
                t += ACTION_DURATION
                continue
            joints = is_arm(m)
            prev = m["path"][0]
            for k, q in enumerate(m["path"]):
                t += (math.dist(q, prev) if joints else math.hypot(q[0] - prev[0], q[1] - prev[1])) / NOMINAL_SPEED
                prev = q
                stamp = m["times"][k] if "times" in m else t
                values = [repr(float(v)) for v in q]
                state = (([""] * 3 if bases else []) + values + [""] * (n_q - len(values)) if joints
                         else values + [""] * n_q)
                w.writerow([i, step["action"], m["robot"], m["roadmap"], f"{stamp:.6f}", *state])
                rows += 1
    return rows
