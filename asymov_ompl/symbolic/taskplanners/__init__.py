"""Classical and numeric task planners the search calls for its heuristic, chosen by name.

The default, `auto`, chooses by the task: `state-space` (exact plans from the task's explored
state space, pure Python: the same everywhere) for a classical task of at most MAX_STATES
reachable states, Kairos (binary wheels for Linux x86_64 and aarch64, numeric fluents) for a
numeric task or a larger one. The choice and its reason are printed and written in the plan's
JSON (`inputs.task_planner_runs`, `inputs.task_planner_choice`). A backend asked for by name is
that backend or an error: a missing or unsuitable one is a BackendError saying how to get it, so
a run never silently uses a different heuristic than the one asked for.
"""
from __future__ import annotations

import inspect
import platform

from ...errors import BackendError
from .base import (Action, Atom, CachedTaskPlanner, Plan,
                                                    TaskPlanner, init_atoms, problem_with_init)
from .kairos_backend import KairosPlanner
from .state_space import MAX_STATES, StateSpacePlanner, StateSpaceTooLarge

AUTO = "auto"
DEFAULT_BACKEND = AUTO
BACKEND_NAMES = (AUTO, "state-space", "kairos", "fast-downward", "metric-ff")
def auto_text(max_states: int | None = None) -> str:
    """What `auto` runs, with the bound a run uses (None: MAX_STATES)."""
    return (f"state-space for a classical task of at most {max_states or MAX_STATES:,} reachable states, "
            "kairos for a numeric or larger one")


AUTO_TEXT = auto_text()
# The options a run passes to a backend by default. Fast Downward: weighted A* (w=2) on FF finds
# the 28-action GHTP-3 plan where lazy greedy best-first finds 32: plan length is the heuristic,
# so the task planner's own plan quality matters.
RUN_OPTIONS = {"fast-downward": {"search": "eager_wastar([ff()], w=2)"}}

__all__ = ["Action", "Atom", "BACKEND_NAMES", "CachedTaskPlanner", "DEFAULT_BACKEND",
           "KairosPlanner", "MAX_STATES", "Plan", "RUN_OPTIONS", "StateSpacePlanner",
           "StateSpaceTooLarge", "auto_choice", "state_space_bound", "open_task_planner", "TaskPlanner", "available_backends",
           "backend_class", "backend_report", "init_atoms", "make_task_planner",
           "platform_name", "problem_with_init"]


def backend_class(name: str) -> type[TaskPlanner]:
    """The class of a backend by name; its module is imported only when asked for (Fast
    Downward's translator is an optional dependency)."""
    if name == "kairos":
        return KairosPlanner
    if name == "state-space":
        return StateSpacePlanner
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


def make_task_planner(name: str = "kairos", **options) -> TaskPlanner:
    """An unprepared backend; BackendError if the name is unknown or the backend unusable
    (`auto` depends on the task: open_task_planner)."""
    if name == AUTO:
        raise BackendError("auto chooses its backend by the task: open_task_planner(task)")
    cls = backend_class(name)
    try:
        inspect.signature(cls).bind(**options)
    except TypeError as e:
        accepted = ", ".join(inspect.signature(cls).parameters)
        raise BackendError(f"{name}: {e} (options: {accepted})") from None
    return cls(**options)


def open_task_planner(name: str, task, max_states: int | None = None, **options) -> CachedTaskPlanner:
    """The run's task planner for `task`; its `choice` says why it is that one (the JSON and the
    summary). `auto`: state-space for a classical task (switched to Kairos if the task's state
    space turns out larger than state-space's bound: CachedTaskPlanner.switch), Kairos for a
    numeric task. `max_states`: state-space's bound (None: MAX_STATES), for auto and state-space."""
    bound = state_space_bound(name, max_states)
    if name != AUTO:
        backend = make_task_planner(name, **options, **bound)
        if task.numeric and not backend.numeric:
            raise BackendError(f"{name} plans classical PDDL only, and the domain has numeric fluents "
                               "(:functions): use --task-planner auto (the default), kairos or metric-ff")
        return CachedTaskPlanner(backend, choice="asked for")
    if options:
        raise BackendError(f"auto takes no options (it chooses the backend): {', '.join(options)}")
    if task.numeric:
        return CachedTaskPlanner(make_task_planner("kairos"), choice="auto: the task has numeric fluents")
    return CachedTaskPlanner(StateSpacePlanner(**bound), alternative=lambda: make_task_planner("kairos"),
                             choice="auto: a classical task")


def state_space_bound(name: str, max_states: int | None) -> dict:
    """The option that bounds state-space (`--max-states`), for the backend `name`: none when
    not given; refused (BackendError) for a backend other than auto or state-space."""
    if max_states is None:
        return {}
    if name not in (AUTO, "state-space"):
        raise BackendError(f"--max-states bounds the state-space backend (and auto's use of it), not {name}")
    return {"max_states": max_states}


def auto_choice(task, max_states: int | None = None) -> tuple[str, str]:
    """What `auto` runs on `task` and why, found as a run finds it (by exploring the state space,
    up to `max_states`, None: MAX_STATES; for `asymov check`)."""
    if task.numeric:
        return "kairos", "the task has numeric fluents"
    planner = StateSpacePlanner(**state_space_bound(AUTO, max_states))
    try:
        planner.prepare_task(task)
    except StateSpaceTooLarge:
        return "kairos", f"the task has more than {planner.max_states:,} reachable states"
    return "state-space", f"a classical task of {planner.states:,} reachable states"


def available_backends() -> dict[str, str]:
    """Usable backends with what each runs; ask make_task_planner why one is missing."""
    return {name: found for name, (ok, found) in backend_report().items() if ok}


def backend_report() -> dict[str, tuple[bool, str]]:
    """name -> (usable, what it runs or why it cannot), for `asymov --version` and `check`."""
    report = {AUTO: (True, AUTO_TEXT)}
    for name in BACKEND_NAMES[1:]:
        try:
            report[name] = (True, str(make_task_planner(name).binary))
        except BackendError as e:
            report[name] = (False, str(e))
    return report


def platform_name() -> str:
    return f"{platform.system()} {platform.machine()}, Python {platform.python_version()}"
