"""Fast Downward from the up-fast-downward wheel: translate once in process, search per state.

Translation is most of the cost of a Fast Downward call, and every call of one search shares the
domain, objects and goal, so `prepare` translates once and `solve` only rewrites the initial-state
section of the SAS task. The translation depends on its initial state (reachability pruning,
invariants checked on it), so a state the prepared task cannot stand for is re-translated instead.
"""
from __future__ import annotations

import contextlib
import importlib.util
import io
import os
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from fast_downward.translate import fact_groups, normalize, options, pddl, variable_order
from fast_downward.translate.main import pddl_to_sas
from fast_downward.translate.pddl_parser import ParseError, lisp_parser, parsing_functions

from ...errors import BackendError
from .base import DeadlineReached, NoPlanInTime, as_state, Atom, Plan, ProblemTemplate, TaskPlanner, capped

_UNSOLVABLE_EXIT_CODES = (11, 12)  # SEARCH_UNSOLVABLE, SEARCH_UNSOLVED_INCOMPLETE (see below)
_VALUE = re.compile(r"(?:Atom|NegatedAtom) (\S+?)\((.*)\)$")
_NO_VALUE = "<none of those>"


def downward_binary() -> Path:
    """The wheel's search binary, found without importing up_fast_downward (which needs
    unified_planning)."""
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or spec.origin is None:
        raise BackendError("fast-downward: the up-fast-downward package is not installed: "
                           "pip install up-fast-downward==1.0.0")
    path = Path(spec.origin).parent / "downward" / "builds" / "release" / "bin" / "downward"
    if not (path.is_file() and os.access(path, os.X_OK)):
        raise BackendError(f"fast-downward: no executable search binary at {path}: "
                           "reinstall up-fast-downward")
    return path


def _atom_of(value_name: str) -> Atom | None:
    """("on", "d1", "d2") for "Atom on(d1, d2)" or "NegatedAtom on(d1, d2)"; None otherwise."""
    match = _VALUE.match(value_name)
    if match is None:
        return None
    args = match.group(2)
    return (match.group(1), *(args.split(", ") if args else ()))


def _tail(text: str, lines: int = 15) -> str:
    return "\n".join(text.strip().splitlines()[-lines:])


@dataclass
class _Translation:
    """A translated task, and what it takes for another initial state to reuse it."""

    head: str  # SAS text before the initial-state section
    tail: str  # SAS text after it
    init_values: list[int]  # the translator's own initial state
    trivial: bool | None  # the translator already decided: True solvable by [], False unsolvable
    index: dict[Atom, tuple[int, int]]  # atom -> (variable, value) of the task
    defaults: list[int | None]  # per variable: the value meaning "none of its atoms", if any
    free: frozenset[Atom]  # atoms whose truth the task leaves free (variables, dropped ones)
    fixed: frozenset[Atom]  # the true atoms the task took as given (statics, constants)
    mutexes: list[frozenset[Atom]]  # groups proven to hold at most one true atom

    def state_for(self, init: frozenset[Atom]) -> list[int] | None:
        """The initial-state values for `init`, or None when this task cannot stand for it."""
        if init - self.free != self.fixed:
            return None
        if self.trivial is not None:
            return self.init_values
        if any(len(group & init) > 1 for group in self.mutexes):
            return None
        values = list(self.defaults)
        seen = [False] * len(values)
        for atom in init:
            where = self.index.get(atom)
            if where is None:
                continue  # in a variable dropped as irrelevant to the goal
            var, val = where
            if seen[var]:
                return None
            seen[var], values[var] = True, val
        if any(v is None for v in values):
            return None  # an exactly-one group with none of its atoms true
        return values

    def sas_text(self, values: list[int]) -> str:
        return f"{self.head}begin_state\n" + "".join(f"{v}\n" for v in values) + \
            f"end_state\n{self.tail}"


@contextlib.contextmanager
def _translator_context():
    """The translator prints progress (and warnings to stderr) and reads global options: capture
    the one and set the other, and put sys.stdout/stderr/argv and the options back whatever
    happens."""
    saved = sys.stdout, sys.stderr, sys.argv, options.options
    log = io.StringIO()
    try:
        sys.stdout = sys.stderr = log
        sys.argv = ["translate", "domain.pddl", "problem.pddl"]
        # Reordering and filtering run afterwards by hand, to see which atoms filtering drops.
        options.set_options(["domain.pddl", "problem.pddl", "--keep-unimportant-variables",
                             "--skip-variable-reordering"])
        yield log
    finally:
        sys.stdout, sys.stderr, sys.argv, options.options = saved


def _parse(kind: str, text: str) -> list:
    try:
        return lisp_parser.parse_nested_list(text.splitlines())
    except ParseError as e:
        raise ParseError(f"cannot parse the {kind}: {e}") from None


def translate(domain_text: str, problem_text: str) -> _Translation:
    """Translate PDDL text to SAS in process, recording what the result assumed."""
    groups: list = []
    compute_groups = fact_groups.compute_groups

    def spy(*args, **kwargs):  # the mutex groups are not kept in the SAS task
        result = compute_groups(*args, **kwargs)
        groups.extend(result[1])
        return result

    with _translator_context() as log:
        try:
            task = parsing_functions.parse_task(_parse("domain", domain_text),
                                                _parse("problem", problem_text))
            init = frozenset((a.predicate, *a.args) for a in task.init
                             if isinstance(a, pddl.Atom) and a.predicate != "=")
            normalize.normalize(task)
            fact_groups.compute_groups = spy
            try:
                sas = pddl_to_sas(task)
            finally:
                fact_groups.compute_groups = compute_groups
            names = sas.variables.value_names
            if names == [["Atom dummy(val1)", "Atom dummy(val2)"]] and not sas.operators:
                trivial = sas.goal.pairs == [(0, sas.init.values[0])]
            else:
                trivial = None
            before = frozenset(_atom_of(n) for values in names for n in values) - {None}
            variable_order.find_and_apply_variable_order(sas, True, True)
        except (Exception, SystemExit) as e:  # the translator exits on some input errors
            message = f"fast-downward: the translator failed: {str(e).strip()}"
            raise BackendError("\n".join(filter(None, [message, _tail(log.getvalue())]))) from e

    index, defaults = {}, []
    for var, (values, layer) in enumerate(zip(sas.variables.value_names,
                                              sas.variables.axiom_layers)):
        if layer != -1:  # derived: the search computes it, the init holds its default
            defaults.append(sas.init.values[var])
            continue
        default = None
        for val, name in enumerate(values):
            if name == _NO_VALUE or name.startswith("NegatedAtom "):
                if default is not None:
                    raise BackendError(f"fast-downward: cannot read SAS variable {values}")
                default = val
            else:
                index[_atom_of(name)] = (var, val)
        defaults.append(default)
    text = io.StringIO()
    sas.output(text)
    head, _, rest = text.getvalue().partition("begin_state\n")
    _, _, tail = rest.partition("end_state\n")
    return _Translation(
        head=head, tail=tail, init_values=list(sas.init.values), trivial=trivial, index=index,
        defaults=defaults, free=before, fixed=init - before,
        mutexes=[g for g in (frozenset((a.predicate, *a.args) for a in group) for group in groups)
                 if len(g) > 1])


def read_plan_file(path: str | Path) -> Plan:
    """Actions of a Fast Downward plan file: `(name args)` lines, `;` lines are comments."""
    plan = []
    for line in Path(path).read_text().splitlines():
        line = line.strip()
        if not line or line.startswith(";"):
            continue
        if not (line.startswith("(") and line.endswith(")")):
            raise BackendError(f"fast-downward: unreadable plan line {line!r} in {path}")
        plan.append(tuple(line[1:-1].lower().split()))
    return plan


class FastDownwardPlanner(TaskPlanner):
    """Fast Downward's search binary fed SAS text on stdin, one subprocess per state.

    Exit code 11 is a proof of unsolvability (the default search exhausting its space gives 11).
    Exit code 12 means an incomplete search gave up; it is read as "no plan" too, which is only
    sound for complete searches: keep `search` complete.
    """

    name = "fast-downward"

    def __init__(self, search: str = "lazy_greedy([ff()], preferred=[ff()])",
                 timeout_s: float = 30):
        self.binary = downward_binary()
        self.search = search
        self.timeout_s = timeout_s
        self.retranslations = 0  # solves whose state the prepared task could not stand for
        self._domain = ""
        self._template: ProblemTemplate | None = None
        self._task: _Translation | None = None

    def prepare(self, domain_text: str, problem_text: str) -> None:
        self._template = ProblemTemplate(problem_text)  # fails now on a problem we cannot rewrite
        self._domain = domain_text
        self._task = translate(domain_text, problem_text)

    def solve(self, state, timeout_s: float | None = None) -> Plan | None:
        if self._task is None:
            raise RuntimeError("FastDownwardPlanner.solve() called before prepare()")
        state = as_state(state)
        if state.values:
            raise BackendError("fast-downward plans classical PDDL only, and this state has numeric "
                               "fluents: use --task-planner kairos (or metric-ff)")
        init = state.atoms
        task = self._task
        values = task.state_for(init)
        if values is None:
            self.retranslations += 1
            task = translate(self._domain, self._template.with_init(init))
            values = task.init_values
        if task.trivial is not None:
            return [] if task.trivial else None
        return self._search(task.sas_text(values), timeout_s)

    def _search(self, sas_text: str, timeout_s: float | None = None) -> Plan | None:
        limit, by_caller = capped(self.timeout_s, timeout_s)
        with tempfile.TemporaryDirectory(prefix="asymov-fd-") as tmp:
            plan_file = os.path.join(tmp, "plan")
            command = [str(self.binary), "--search", self.search, "--internal-plan-file", plan_file]
            try:
                run = subprocess.run(command, input=sas_text, capture_output=True, text=True,
                                     cwd=tmp, timeout=limit)
            except subprocess.TimeoutExpired:
                if by_caller:
                    raise DeadlineReached() from None
                raise NoPlanInTime(f"fast-downward found no plan from a state within its {self.timeout_s:g} s "
                                   f"per call (search {self.search!r})") from None
            except OSError as e:
                raise BackendError(f"fast-downward: cannot run {self.binary}: {e}") from e
            if run.returncode in _UNSOLVABLE_EXIT_CODES:
                return None
            if run.returncode != 0:
                raise BackendError(f"fast-downward: the search exited with code {run.returncode}:"
                                   f"\n{_tail(run.stderr + run.stdout)}")
            if not os.path.exists(plan_file):
                raise BackendError(f"fast-downward: the search succeeded but wrote no plan file:"
                                   f"\n{_tail(run.stdout)}")
            return read_plan_file(plan_file)
