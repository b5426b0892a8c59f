"""Classical task planners the search calls for its heuristic, chosen by name.

There is no fallback from one backend to another: a missing backend is a BackendError saying how
to get it, so a run never silently uses a different heuristic than the one asked for.
"""
from __future__ import annotations

import inspect

from asymov_ompl.errors import BackendError
from asymov_ompl.symbolic.taskplanners.base import (Action, Atom, CachedTaskPlanner, Plan,
                                                    TaskPlanner, init_atoms, problem_with_init)
from asymov_ompl.symbolic.taskplanners.fast_downward import FastDownwardPlanner
from asymov_ompl.symbolic.taskplanners.metric_ff import MetricFFPlanner, parse_ff_output

DEFAULT_BACKEND = "fast-downward"
_BACKENDS: dict[str, type[TaskPlanner]] = {
    "fast-downward": FastDownwardPlanner,
    "metric-ff": MetricFFPlanner,
}

__all__ = ["Action", "Atom", "CachedTaskPlanner", "DEFAULT_BACKEND", "FastDownwardPlanner",
           "MetricFFPlanner", "Plan", "TaskPlanner", "available_backends", "init_atoms",
           "make_task_planner", "parse_ff_output", "problem_with_init"]


def make_task_planner(name: str = DEFAULT_BACKEND, **options) -> TaskPlanner:
    """An unprepared backend; BackendError if the name is unknown or the backend unusable."""
    cls = _BACKENDS.get(name)
    if cls is None:
        raise BackendError(f"unknown task planner {name!r}: choose one of {', '.join(_BACKENDS)}")
    try:
        inspect.signature(cls).bind(**options)
    except TypeError as e:
        accepted = ", ".join(inspect.signature(cls).parameters)
        raise BackendError(f"{name}: {e} (options: {accepted})") from None
    return cls(**options)


def available_backends() -> dict[str, str]:
    """Usable backends with the binary each runs; ask make_task_planner why one is missing."""
    found = {}
    for name, cls in _BACKENDS.items():
        try:
            found[name] = str(cls().binary)
        except BackendError:
            pass
    return found
