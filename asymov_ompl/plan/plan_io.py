"""A found plan as text (IPC style) and as JSON (docs/plan-format.md)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..symbolic.numeric import expr_text, fluent_text
from ..symbolic.task import SymbolicTask
from .files import write_text


def plan_steps(result, task: SymbolicTask) -> list[dict]:
    """The plan's actions with their motions, names spelled as in the input files."""
    steps = []
    for action, outcome in result.steps:
        motion = None
        if outcome is not None and outcome.motion is not None:
            m = outcome.motion
            motion = {"robot": show_arg(task, m.entity),
                      "roadmap": m.roadmap.upper(),
                      "path": [[round(float(v), 9) for v in q] for q in m.path]}
        steps.append({"action": task.show(action.name), "args": [show_arg(task, a) for a in action.args],
                      "motion": motion})
    return steps


def show_arg(task: SymbolicTask, name: str) -> str:
    """Derived names (positions, compositions) print upper-case like the paper's; others as written."""
    return task.display(name)


def plan_text(steps: list[dict]) -> str:
    """One action a line; a scheduled one as in PDDL 2.1 temporal plans, `start: (ACTION ...)
    [duration]`, with its robot and end time after `;`."""
    out = []
    for s in steps:
        act = f"({' '.join([s['action']] + s['args'])})"
        if "t_start" in s:
            act = (f"{s['t_start']:.3f}: {act} [{s['t_end'] - s['t_start']:.3f}] ; "
                   f"{s['robot'] or '-'} until {s['t_end']:.3f}")
        out.append(act + "\n")
    return "".join(out)


def schedule_text(doc: dict) -> str:
    """The summary line of a schedule: its makespan against the plan run one action at a time."""
    s = doc["schedule"]
    robots = len({step["robot"] for step in doc["plan"] if step.get("robot")})
    ratio = s["makespan"] / s["sequential"] if s["sequential"] > 0 else 1.0
    how = "" if s["parallel"] else " (sequential: " + s.get("note", "not parallel") + ")"
    return (f"; schedule: makespan {s['makespan']:.2f} s with {robots} robot{'s' * (robots != 1)}, "
            f"{s['sequential']:.2f} s one action at a time (x{ratio:.2f}){how}")


def path_length(path, joints: bool = False) -> float:
    """Length of a trajectory (what (trajectory-length from to) reads): the xy length of a base's
    reference point in metres, or with `joints` (an arm) its joint-space length (Euclidean)."""
    if joints:
        p = np.asarray(path, dtype=float)
        return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0
    p = np.asarray(path, dtype=float).reshape(-1, 3)
    return float(np.hypot(*np.diff(p[:, :2], axis=0).T).sum()) if len(p) > 1 else 0.0


def annotate_numeric(doc: dict, task: SymbolicTask, joints: bool = False) -> None:
    """Write the numeric fluents' values after each step, the initial ones and the metric's value
    into a solved plan document (docs/plan-format.md); nothing for a task without numbers. The
    values are the task's semantics replayed on the document's own trajectories (post-processing
    may have shortened them); the validator checks them independently. `joints`: the motions are
    an arm's (joint-space lengths)."""
    if not (task.numeric or task.lifted.metric):
        return
    show = lambda n: show_arg(task, n)
    values = lambda st: {fluent_text(f, show): json_number(v) for f, v in st.values}
    state = task.init
    numeric = {"initial": values(state)}
    for step in doc["plan"]:
        action = task.action(step["action"], tuple(step["args"]))
        if action is None:
            raise ValueError(f"plan step {step['action']} {step['args']} is not a ground action")  # a bug
        motion = step.get("motion")
        state = action.apply(state, task.measured(action, path_length(motion["path"], joints) if motion else None))
        step["values"] = values(state)
    if task.lifted.metric is not None:
        value = task.metric_value(state, len(doc["plan"]))
        numeric["metric"] = {"optimization": task.lifted.metric[0],
                             "expression": expr_text(task.lifted.metric[1], task.show),
                             "value": None if value is None else json_number(value)}
    doc["numeric"] = numeric


def json_number(x) -> int | float:
    """An exact value as a JSON number: an integer when it is one."""
    return int(x) if x.denominator == 1 else float(x)


def plan_document(solved: bool, steps: list[dict], stats: dict, inputs: dict, extra: dict | None = None) -> dict:
    doc = {"format": "asymov-plan/1", "solved": solved, "inputs": inputs, "plan": steps, "stats": stats}
    if extra:
        doc.update(extra)
    return doc


SCHEDULE_KEYS = ("robot", "t_start", "t_end", "after")


def unscheduled(doc: dict) -> dict:
    """A copy of a plan document as the sequential plan it also is (format 1): without the
    schedule, which changed paths or actions would make wrong (plan/schedule.py makes it again)."""
    out = {k: v for k, v in doc.items() if k != "schedule"}
    out["format"] = "asymov-plan/1"
    out["plan"] = []
    for step in doc["plan"]:
        step = {k: v for k, v in step.items() if k not in SCHEDULE_KEYS}
        if step.get("motion"):
            step["motion"] = {k: v for k, v in step["motion"].items() if k != "times"}
        out["plan"].append(step)
    return out


def write_json(doc: dict, path: str | Path) -> None:
    write_text(path, json.dumps(doc, indent=1) + "\n")
