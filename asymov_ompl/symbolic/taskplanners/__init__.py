"""Classical and numeric task planners the search calls for its heuristic, chosen by name.

There is no fallback from one backend to another: a missing backend is a BackendError saying how
to get it, so a run never silently uses a different heuristic than the one asked for. The default
is the same on every platform (Kairos: binary wheels for Linux x86_64 and aarch64), so a seed gives
the same search wherever it runs.
"""
from __future__ import annotations

import inspect
import platform

from ...errors import BackendError
from .base import (Action, Atom, CachedTaskPlanner, Plan,
                                                    TaskPlanner, init_atoms, problem_with_init)
from .kairos_backend import KairosPlanner

DEFAULT_BACKEND = "kairos"
BACKEND_NAMES = ("kairos", "fast-downward", "metric-ff")
# The options a run passes to a backend by default. Fast Downward: weighted A* (w=2) on FF finds
# the 28-action GHTP-3 plan where lazy greedy best-first finds 32: plan length is the heuristic,
# so the task planner's own plan quality matters.
RUN_OPTIONS = {"fast-downward": {"search": "eager_wastar([ff()], w=2)"}}

__all__ = ["Action", "Atom", "BACKEND_NAMES", "CachedTaskPlanner", "DEFAULT_BACKEND",
           "KairosPlanner", "Plan", "RUN_OPTIONS", "TaskPlanner", "available_backends",
           "backend_class", "backend_report", "init_atoms", "make_task_planner",
           "platform_name", "problem_with_init"]


def backend_class(name: str) -> type[TaskPlanner]:
    """The class of a backend by name; its module is imported only when asked for (Fast
    Downward's translator is an optional dependency)."""
    if name == "kairos":
        return KairosPlanner
    if name == "fast-downward":
        try:
            from .fast_downward import FastDownwardPlanner
        except ImportError as e:
            raise BackendError(f"fast-downward: not installed ({e}); on Linux x86_64, macOS or "
                               "Windows: pip install 'asymov-ompl[fast-downward]' (the wheel has no "
                               "Linux aarch64 build)") from None
        return FastDownwardPlanner
    if name == "metric-ff":
        from .metric_ff import MetricFFPlanner
        return MetricFFPlanner
    raise BackendError(f"unknown task planner {name!r}: choose one of {', '.join(BACKEND_NAMES)}")


def make_task_planner(name: str = DEFAULT_BACKEND, **options) -> TaskPlanner:
    """An unprepared backend; BackendError if the name is unknown or the backend unusable."""
    cls = backend_class(name)
    try:
        inspect.signature(cls).bind(**options)
    except TypeError as e:
        accepted = ", ".join(inspect.signature(cls).parameters)
        raise BackendError(f"{name}: {e} (options: {accepted})") from None
    return cls(**options)


def available_backends() -> dict[str, str]:
    """Usable backends with what each runs; ask make_task_planner why one is missing."""
    return {name: found for name, (ok, found) in backend_report().items() if ok}


def backend_report() -> dict[str, tuple[bool, str]]:
    """name -> (usable, what it runs or why it cannot), for `asymov --version` and `check`."""
    report = {}
    for name in BACKEND_NAMES:
        try:
            report[name] = (True, str(make_task_planner(name).binary))
        except BackendError as e:
            report[name] = (False, str(e))
    return report


def platform_name() -> str:
    return f"{platform.system()} {platform.machine()}, Python {platform.python_version()}"
