"""A user-built Metric-FF (not installable from any registry), run as a subprocess per state.

Metric-FF's exit code means nothing (1 for the empty plan, 0 for "proven unsolvable"), so the
answer is read from stdout only, and output we do not recognise is an error, never a guess.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

from ...errors import BackendError
from .base import DeadlineReached, NoPlanInTime, Plan, ProblemTemplate, TaskPlanner, capped

_FOUND = "found legal plan as follows"
_EMPTY_PLAN = "goal can be simplified to true"
_UNSOLVABLE = ("goal can be simplified to false", "problem proven unsolvable",
               "will never have a defined value", "all increasers applied yet goal not fulfilled")
_STEP = re.compile(r"\s*(?:step\s+)?(\d+):\s*(\S.*?)\s*$", re.IGNORECASE)
_AFTER_PLAN = ("plan cost", "time spent")
_HOW_TO_FIX = "set METRIC_FF=/path/to/ff or put `ff` on PATH (build Metric-FF from source)"


def _tail(text: str, lines: int = 10) -> str:
    return "\n".join(text.strip().splitlines()[-lines:]) or "(no output)"


def parse_ff_output(stdout: str) -> Plan | None:
    """The plan in (Metric-)FF's stdout, [] when the goal holds, None when proven unsolvable."""
    lines = stdout.splitlines()
    found = [i for i, line in enumerate(lines) if _FOUND in line.lower()]
    if found:
        plan = []
        for line in lines[found[-1] + 1:]:
            match = _STEP.match(line)
            if match is None:
                if not plan and not line.strip():
                    continue  # classic FF's blank line after the header
                if not plan and not line.strip().lower().startswith(_AFTER_PLAN):
                    raise BackendError(f"metric-ff: unreadable plan line {line.strip()!r}")
                break  # the blank line, "plan cost:" or "time spent:" after the steps
            if int(match.group(1)) != len(plan):
                raise BackendError(f"metric-ff: plan steps out of order at {line.strip()!r}")
            plan.append(tuple(match.group(2).lower().split()))
        return [step for step in plan if step[0] != "reach-goal"]  # disjunctive-goal pseudo-steps
    text = stdout.lower()
    if _EMPTY_PLAN in text:
        return []
    if any(marker in text for marker in _UNSOLVABLE):
        return None
    raise BackendError(f"metric-ff: no plan and no proof of unsolvability in its output:\n"
                       f"{_tail(stdout)}")


def ff_binary(binary: str | None = None) -> str:
    """The binary from the argument, else $METRIC_FF, else `ff` on PATH; no quiet fallback from
    a given one that does not work."""
    if binary is None and os.environ.get("METRIC_FF"):
        binary, origin = os.environ["METRIC_FF"], "METRIC_FF"
    elif binary is not None:
        origin = "binary"
    else:
        found = shutil.which("ff")
        if found is None:
            raise BackendError(f"metric-ff: no binary: {_HOW_TO_FIX}")
        return found
    path = shutil.which(binary) if os.sep not in binary else binary
    if path is None or not (Path(path).is_file() and os.access(path, os.X_OK)):
        raise BackendError(f"metric-ff: {origin}={binary!r} is not an executable file: "
                           f"{_HOW_TO_FIX}")
    return path


class MetricFFPlanner(TaskPlanner):
    """Metric-FF run on the domain and a problem rewritten with each state's :init."""

    name = "metric-ff"
    numeric = True

    def __init__(self, binary: str | None = None, timeout_s: float = 30,
                 options: tuple[str, ...] = ("-s", "0")):
        self.binary = ff_binary(binary)
        self.timeout_s = timeout_s
        self.options = tuple(options)
        self._domain: str | None = None
        self._template: ProblemTemplate | None = None

    def prepare(self, domain_text: str, problem_text: str) -> None:
        self._template = ProblemTemplate(problem_text)  # fails now on a problem we cannot rewrite
        self._domain = domain_text

    def solve(self, state, timeout_s: float | None = None) -> Plan | None:
        if self._domain is None:
            raise RuntimeError("MetricFFPlanner.solve() called before prepare()")
        limit, by_caller = capped(self.timeout_s, timeout_s)
        # Short relative names in the working directory: FF copies file names into 256 bytes.
        with tempfile.TemporaryDirectory(prefix="ff") as tmp:
            Path(tmp, "d.pddl").write_text(self._domain)
            Path(tmp, "p.pddl").write_text(self._template.with_init(state))
            command = [self.binary, "-o", "d.pddl", "-f", "p.pddl", *self.options]
            try:
                run = subprocess.run(command, cwd=tmp, capture_output=True, text=True,
                                     errors="replace", timeout=limit)
            except subprocess.TimeoutExpired:
                if by_caller:
                    raise DeadlineReached() from None
                raise NoPlanInTime(f"metric-ff found no plan from a state within its {self.timeout_s:g} s per call") from None
            except OSError as e:
                raise BackendError(f"metric-ff: cannot run {self.binary}: {e}") from e
        try:
            return parse_ff_output(run.stdout)
        except BackendError as e:
            raise BackendError(f"{e}\n(exit code {run.returncode}; stderr: {_tail(run.stderr, 5)})"
                               ) from None
