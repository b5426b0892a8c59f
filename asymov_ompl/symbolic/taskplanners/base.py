"""The interface between the search and a task planner, plus PDDL :init rewriting.

The search asks for a plan from many symbolic states of one problem (same domain, objects and
goal), so a backend is prepared once and then solved from a state: its true atoms (statics
included) and the values of its numeric fluents (the static functions' values stay those of the
prepared problem).
"""
from __future__ import annotations

import abc
import re
import time

from ...errors import BackendError
from ..numeric import fluent_text, number_text
from ..state import SymbolicState

Atom = tuple[str, ...]  # lower-case predicate then arguments: ("on", "r", "p-r-ti-start")
Action = tuple[str, ...]  # lower-case action name then arguments: ("transit", "r", "p1", "p2")
Plan = list[Action]


class DeadlineReached(Exception):
    """A solve stopped at the caller's `timeout_s` (the run's time limit), not at its own."""


class NoPlanInTime(BackendError):
    """A solve ran out of the backend's own time per call with neither a plan nor a proof that
    there is none: a limit reached (the run ends without a plan, exit 1), not a backend that
    cannot be used."""


def capped(own_s: float, timeout_s: float | None) -> tuple[float, bool]:
    """The time a call may take and whether the caller's limit, not the backend's, sets it."""
    if timeout_s is None or timeout_s >= own_s:
        return own_s, False
    return max(timeout_s, 0.001), True


class TaskPlanner(abc.ABC):
    """One classical planner backend."""

    name: str = "?"
    numeric: bool = False  # plans with numeric fluents (PDDL 2.1 level 2)
    # a grounded backend is prepared from the grounded task and the knowledge's rule
    # (`prepare_task(task, allows, restricted)`, see state_space.py), not from PDDL text
    grounded: bool = False

    @abc.abstractmethod
    def prepare(self, domain_text: str, problem_text: str) -> None:
        """Take the domain and a full problem (every object and static fact); called once."""

    @abc.abstractmethod
    def solve(self, state: SymbolicState, timeout_s: float | None = None) -> Plan | None:
        """A plan from `state` (its atoms include the statics), or None when the planner proves
        there is none. Raises BackendError when it cannot tell, DeadlineReached when it stopped
        at `timeout_s` (shorter than its own time-out: what is left of the run's time limit)."""

    def close(self) -> None:
        """Release what the backend holds (nothing by default)."""

    def __enter__(self) -> TaskPlanner:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


class CachedTaskPlanner(TaskPlanner):
    """Memoises `solve` by state: the search revisits states, and a backend call costs a process."""

    def __init__(self, backend: TaskPlanner, alternative=None, choice: str = ""):
        """`alternative`: makes the text backend a run may switch to when `backend` (grounded)
        refuses the task as too large (`auto`); None: no switch, the refusal stands."""
        self.backend = backend
        self.alternative = alternative
        self.choice = choice  # why this backend (open_task_planner)
        self.switched: str | None = None  # why the run switched to the alternative
        self.name = backend.name
        self.numeric = backend.numeric
        self.grounded = getattr(backend, "grounded", False)
        self.calls = 0  # real backend calls
        self.cache_hits = 0
        self.time_s = 0.0  # wall time spent in backend calls
        self.prepare_s = 0.0  # wall time a grounded backend spent preparing (its state space)
        self._cache: dict[SymbolicState, tuple[Action, ...] | None] = {}

    def prepare(self, domain_text: str, problem_text: str) -> None:
        self._cache.clear()
        start = time.perf_counter()
        try:
            self.backend.prepare(domain_text, problem_text)
        except BackendError as e:
            raise self._after_switch(e) from e
        finally:
            self.prepare_s += time.perf_counter() - start

    def _after_switch(self, error: BackendError) -> BackendError:
        """The alternative backend's error, saying why it runs instead of the one chosen."""
        if self.switched is None:
            return error
        return type(error)(f"{error} (the run switched to {self.name} because {self.switched})")

    def prepare_task(self, task, allows=None, restricted=(), depends=None, deadline=None) -> None:
        self._cache.clear()
        start = time.perf_counter()
        try:
            self.backend.prepare_task(task, allows, restricted, depends, deadline=deadline)
        finally:
            self.prepare_s += time.perf_counter() - start

    def _counted(self, ask, *args):
        """A grounded backend's answer, counted as a call (not memoised: the heuristic keeps what
        it needs)."""
        start = time.perf_counter()
        try:
            return ask(*args)
        finally:
            self.calls += 1
            self.time_s += time.perf_counter() - start

    def solve_grounded(self, state: SymbolicState):
        """A grounded backend's plan as ground actions."""
        return self._counted(self.backend.solve_grounded, state)

    def distance(self, state: SymbolicState) -> int | None:
        """A grounded backend's shortest plan length from `state` (None: no plan), without the plan."""
        return self._counted(self.backend.distance, state)

    def distances_after(self, state: SymbolicState, actions) -> list[int | None]:
        """`distance` of each action's successor of `state`, in one call."""
        return self._counted(self.backend.distances_after, state, actions)

    def switch(self, reason: str) -> bool:
        """Replace the backend by the alternative (once); whether there was one."""
        if self.alternative is None or self.switched is not None:
            return False
        self.backend.close()
        self.backend = self.alternative()
        self.name, self.numeric, self.grounded = self.backend.name, self.backend.numeric, self.backend.grounded
        self.switched = reason
        self._cache.clear()
        return True

    def solve(self, state: SymbolicState, timeout_s: float | None = None) -> Plan | None:
        key = as_state(state)
        if key in self._cache:
            self.cache_hits += 1
        else:
            start = time.perf_counter()
            try:
                plan = self.backend.solve(key, timeout_s)
            except BackendError as e:
                raise self._after_switch(e) from e
            finally:
                self.calls += 1
                self.time_s += time.perf_counter() - start
            self._cache[key] = None if plan is None else tuple(plan)
        plan = self._cache[key]
        return None if plan is None else list(plan)  # a copy: callers may edit it

    def close(self) -> None:
        self.backend.close()


def as_state(state) -> SymbolicState:
    """A SymbolicState from a state or a plain set of atoms (no numeric values)."""
    return state if isinstance(state, SymbolicState) else SymbolicState(frozenset(state))


# --- PDDL text helpers ---------------------------------------------------------------------------

_INIT_START = re.compile(r"\(\s*:init\b", re.IGNORECASE)


def _strip_comments(text: str) -> str:
    """PDDL comments run from ';' to the end of the line (PDDL has no strings to protect)."""
    return re.sub(r";[^\n]*", "", text)


def _closing_paren(text: str, start: int) -> int:
    """Index just past the parenthesis that closes the one at `start`."""
    depth = 0
    for i in range(start, len(text)):
        if text[i] == "(":
            depth += 1
        elif text[i] == ")":
            depth -= 1
            if depth == 0:
                return i + 1
    raise ValueError("unbalanced parentheses in the PDDL problem")


def _init_block(text: str) -> tuple[int, int]:
    """(start, end) of the `(:init ...)` block of comment-free problem text."""
    match = _INIT_START.search(text)
    if match is None:
        raise ValueError("the PDDL problem has no (:init ...) block")
    return match.start(), _closing_paren(text, match.start())


def _parse_sexps(text: str) -> list:
    """Nested lists of lower-case tokens for a run of s-expressions."""
    stack: list[list] = [[]]
    for token in re.findall(r"[()]|[^\s()]+", text):
        if token == "(":
            stack.append([])
        elif token == ")":
            if len(stack) == 1:
                raise ValueError("unbalanced parentheses in the PDDL problem")
            done = stack.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(token.lower())
    if len(stack) != 1:
        raise ValueError("unbalanced parentheses in the PDDL problem")
    return stack[0]


def _render(sexp) -> str:
    return "(" + " ".join(_render(x) if isinstance(x, list) else x for x in sexp) + ")"


def _init_entries(problem_text: str) -> list:
    text = _strip_comments(problem_text)
    start, end = _init_block(text)
    (block,) = _parse_sexps(text[start:end])
    return block[1:]  # drop ":init"


def init_atoms(problem_text: str) -> frozenset[Atom]:
    """The true ground atoms of a problem's :init (numeric assignments left out)."""
    return frozenset(tuple(e) for e in _init_entries(problem_text)
                     if e and e[0] not in ("=", "not") and all(isinstance(x, str) for x in e))


class ProblemTemplate:
    """A problem's text split around its :init, so that each state's problem is one join.

    The numeric assignments `(= (f ...) v)` of the original :init are kept, except those of the
    fluents the state gives a value: the static functions' values (and action costs) stay.
    """

    def __init__(self, problem_text: str):
        text = _strip_comments(problem_text)
        start, end = _init_block(text)
        (block,) = _parse_sexps(text[start:end])
        self.head, self.tail = text[:start], text[end:]
        self.numeric = {}  # fluent text -> its `(= ...)` line
        for e in block[1:]:
            if e and e[0] == "=" and len(e) == 3 and isinstance(e[1], list):
                self.numeric[_render(e[1])] = _render(e)

    def with_init(self, state) -> str:
        state = as_state(state)
        given = {fluent_text(f): f"(= {fluent_text(f)} {number_text(v)})" for f, v in state.values}
        lines = ["(" + " ".join(atom) + ")" for atom in sorted(state.atoms)]
        lines += [line for f, line in self.numeric.items() if f not in given] + [given[f] for f in sorted(given)]
        block = "(:init\n    " + "\n    ".join(lines) + ")" if lines else "(:init)"
        return self.head + block + self.tail


def problem_with_init(problem_text: str, init) -> str:
    """The problem with its :init replaced by `init`, comments stripped (see ProblemTemplate)."""
    return ProblemTemplate(problem_text).with_init(init)
