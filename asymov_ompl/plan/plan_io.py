"""A found plan as text (IPC style) and as JSON (docs/plan-format.md)."""
from __future__ import annotations

import json
from pathlib import Path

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
    return name.upper() if name in task.vocabulary.new_objects else task.show(name)


def plan_text(steps: list[dict]) -> str:
    return "".join(f"({' '.join([s['action']] + s['args'])})\n" for s in steps)


def plan_document(solved: bool, steps: list[dict], stats: dict, inputs: dict, extra: dict | None = None) -> dict:
    doc = {"format": "asymov-plan/1", "solved": solved, "inputs": inputs, "plan": steps, "stats": stats}
    if extra:
        doc.update(extra)
    return doc


def write_json(doc: dict, path: str | Path) -> None:
    write_text(path, json.dumps(doc, indent=1) + "\n")
