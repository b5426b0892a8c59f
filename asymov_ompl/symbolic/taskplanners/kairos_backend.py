"""Kairos (PlanSys2's planner, the `kairos-planner` wheel) in process: the default backend.

Kairos installs as a binary wheel on Linux x86_64 and aarch64 (CPython 3.10+), plans PDDL 2.1
with numeric fluents (what Metric-FF did for the paper), and runs in this process: no subprocess,
no temporary file per state. `prepare` parses the domain once and splits the problem around its
:init; `solve` joins the state's atoms in and plans. Grounding is Kairos' own (about 4 ms on
GHTP-3), so a call costs its search.

Status mapping: SOLVED is a plan; UNSOLVABLE (the search exhausted its space) is None; a search
that gave up without a proof (NO_PLAN_FOUND, TIMEOUT, ...) is a BackendError, never read as "no
plan", so a state is pruned only on a proof.
"""
from __future__ import annotations

from ...errors import BackendError
from ..state import SymbolicState
from .base import DeadlineReached, NoPlanInTime, Plan, ProblemTemplate, TaskPlanner, capped

# Chosen on measurements (benchmarks/taskplanners.py): on GHTP-3 `novelty` returns the plan
# lengths of Fast Downward's weighted A* (28 from the start) where `ff` and `goals` return 32.
DEFAULT_SEARCH = "novelty"


def _kairos():
    try:
        import kairos
    except ImportError as e:
        raise BackendError("kairos: the kairos-planner package is not installed (or does not load "
                           f"on this platform: {e}): pip install kairos-planner==1.0.6") from None
    return kairos


def kairos_version() -> str:
    import importlib.metadata  # here: 25 ms of start-up that a run on another backend need not pay

    _kairos()
    return importlib.metadata.version("kairos-planner")


class KairosPlanner(TaskPlanner):
    """Kairos' search on the problem from each state, in process."""

    name = "kairos"
    numeric = True

    def __init__(self, search: str = DEFAULT_SEARCH, timeout_s: float = 30.0):
        self._k = _kairos()
        if search not in self._k.search_presets():
            raise BackendError(f"kairos: unknown search {search!r}: choose one of "
                               f"{', '.join(self._k.search_presets())}")
        self.search, self.timeout_s = search, timeout_s
        self.binary = f"kairos-planner {kairos_version()} (in process)"
        self._domain = None
        self._template: ProblemTemplate | None = None
        self._planner = self._k.Planner()

    def prepare(self, domain_text: str, problem_text: str) -> None:
        try:
            self._domain = self._k.parse_domain(domain_text)
        except self._k.PddlError as e:
            raise BackendError(f"kairos: cannot read the domain it was given: {e}") from None
        self._template = ProblemTemplate(problem_text)
        self._problem_for(frozenset())  # fail now on a problem Kairos cannot read

    def _problem_for(self, state):
        try:
            return self._k.parse_problem(self._template.with_init(state), self._domain)
        except self._k.PddlError as e:
            raise BackendError(f"kairos: cannot read the problem it was given: {e}") from None

    def solve(self, state: SymbolicState, timeout_s: float | None = None) -> Plan | None:
        if self._template is None:
            raise RuntimeError("KairosPlanner.solve() called before prepare()")
        k = self._k
        limit, by_caller = capped(self.timeout_s, timeout_s)
        result = self._planner.solve(self._problem_for(state), anytime=False,
                                     search=self.search, threads=1, timeout=limit,
                                     log_level="ERROR")
        if result.status == k.Status.SOLVED:
            return [(step.name.lower(), *(a.lower() for a in step.args)) for step in result.plan.steps]
        if result.status == k.Status.UNSOLVABLE:
            return None
        if by_caller and result.status == k.Status.TIMEOUT:
            raise DeadlineReached()
        if result.status == k.Status.TIMEOUT:  # (its diagnostics advise Kairos' own options: not ours)
            raise NoPlanInTime(f"kairos found no plan from a state within its {self.timeout_s:g} s per call, "
                               f"nor a proof that there is none (search {self.search!r})")
        detail = "; ".join(str(d) for d in result.diagnostics)
        raise BackendError(f"kairos: no plan and no proof that none exists ({result.status.name}, "
                           f"{result.stop_reason.name}, search {self.search!r}, timeout "
                           f"{self.timeout_s} s){': ' + detail if detail else ''}")
