"""Lifted PDDL in plain tuples: what the grounder and the validator read instead of the AST.

All names are lower case (PDDL is case-insensitive); `Names` keeps the spelling the user wrote so
plans print the way the files read.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

from pddl.core import Domain, Problem
from pddl.logic import functions as nf
from pddl.logic.base import And, Not
from pddl.logic.predicates import EqualTo, Predicate

from ..errors import InputError
from .numeric import Expr, Fluent, exact, fluents_of
from .constructs import atom_lines, check_object_types, section, section_line
from .pddl_io import find_line, strip_comments

Atom = tuple[str, ...]  # (predicate, arg, ...)

ROOT_TYPE = "object"


@dataclass(frozen=True)
class Literal:
    """A precondition or effect item: `(pred ?x c)`, or `(= ?x ?y)` when pred is '='."""

    pred: str
    args: tuple[str, ...]
    positive: bool = True


@dataclass(frozen=True)
class Comparison:
    """A numeric condition `(op left right)`, op one of numeric.COMPARISONS."""

    op: str
    left: Expr
    right: Expr


@dataclass(frozen=True)
class NumericEffect:
    """`(op (f args) value)`, op one of numeric.ASSIGNMENTS."""

    op: str
    fluent: tuple  # ("f", name, args)
    value: Expr


@dataclass(frozen=True)
class ActionSchema:
    name: str
    params: tuple[tuple[str, str], ...]  # (?var, type)
    pre: tuple[Literal, ...]
    add: tuple[Literal, ...]
    delete: tuple[Literal, ...]
    num_pre: tuple[Comparison, ...] = ()
    num_eff: tuple[NumericEffect, ...] = ()


@dataclass
class Names:
    """Lower-case name -> the spelling used in the files."""

    spelling: dict[str, str] = field(default_factory=dict)

    def add(self, name: str) -> str:
        low = name.lower()
        self.spelling.setdefault(low, name)
        return low

    def show(self, name: str) -> str:
        return self.spelling.get(name, name)


@dataclass
class LiftedTask:
    """Domain + problem, lower-cased, with the type hierarchy resolved."""

    domain_name: str
    requirements: tuple[str, ...]
    types: dict[str, str | None]  # type -> parent
    predicates: dict[str, tuple[tuple[str, str], ...]]  # name -> ((?var, type), ...)
    actions: tuple[ActionSchema, ...]
    objects: dict[str, str]  # object or constant -> type
    constants: frozenset[str]
    init: set[Atom]
    goal: tuple[Literal, ...]
    names: Names
    domain_file: Path
    problem_file: Path
    domain_text: str
    problem_text: str
    functions: dict[str, tuple[tuple[str, str], ...]] = field(default_factory=dict)  # name -> params
    init_values: dict[Fluent, Fraction] = field(default_factory=dict)  # (= (f ...) v) of :init
    goal_num: tuple[Comparison, ...] = ()
    metric: tuple[str, Expr] | None = None  # ('minimize' | 'maximize', expression)

    @property
    def numeric(self) -> bool:
        """Whether the task has numeric fluents (functions some action changes or tests)."""
        return bool(self.functions)

    def is_subtype(self, t: str, ancestor: str) -> bool:
        while t is not None:
            if t == ancestor or ancestor == ROOT_TYPE:
                return True
            t = self.types.get(t)
        return False

    def objects_of(self, t: str) -> list[str]:
        return sorted(o for o, ot in self.objects.items() if self.is_subtype(ot, t))


def _type_of(tags, names: Names) -> str:
    tags = sorted(tags)
    if len(tags) > 1:
        raise ValueError("'either' types are not supported")
    return names.add(tags[0]) if tags else ROOT_TYPE


_COMPARISON = {nf.LesserThan: "<", nf.LesserEqualThan: "<=", nf.EqualTo: "=", nf.GreaterEqualThan: ">=",
               nf.GreaterThan: ">"}
_NEGATED = {"<": ">=", "<=": ">", ">=": "<", ">": "<="}
_ASSIGNMENT = {nf.Assign: "assign", nf.Increase: "increase", nf.Decrease: "decrease", nf.ScaleUp: "scale-up",
               nf.ScaleDown: "scale-down"}
_OPERATOR = {nf.Plus: "+", nf.Minus: "-", nf.Times: "*", nf.Divide: "/"}


def _expr(node, where: str, names: Names) -> Expr:
    if isinstance(node, nf.NumericValue):
        return exact(node.value)
    if isinstance(node, nf.NumericFunction):
        return ("f", names.add(node.name), tuple(names.add(str(t)) for t in node.terms))
    if isinstance(node, nf.UnaryMinus):
        return ("neg", _expr(node.argument, where, names))
    op = _OPERATOR.get(type(node))
    if op is not None:
        return (op,) + tuple(_expr(e, where, names) for e in node.operands)
    raise ValueError(f"{where}: {type(node).__name__} numeric expressions are not supported")


def _items(formula, where: str, names: Names) -> list:
    """Flatten a conjunction into literals, numeric comparisons and numeric effects; anything
    else is named as unsupported."""
    if isinstance(formula, And):
        out = []
        for op in formula.operands:
            out += _items(op, where, names)
        return out
    positive = True
    if isinstance(formula, Not):
        positive, formula = False, formula.argument
    op = _COMPARISON.get(type(formula))
    if op is not None:
        left, right = (_expr(e, where, names) for e in formula.operands)
        if not positive:
            if op == "=":
                raise ValueError(f"{where}: a negated numeric equality is not supported (write < or >)")
            op = _NEGATED[op]
        return [Comparison(op, left, right)]
    op = _ASSIGNMENT.get(type(formula))
    if op is not None and positive:
        fluent, value = formula.operands
        if not isinstance(fluent, nf.NumericFunction):
            raise ValueError(f"{where}: {op} needs a function term as its first argument")
        return [NumericEffect(op, _expr(fluent, where, names), _expr(value, where, names))]
    return _literal(formula, positive, where, names)


def _literals(formula, where: str, names: Names) -> list[Literal]:
    """The literals of a conjunction (no numeric part allowed)."""
    out = _items(formula, where, names)
    bad = [x for x in out if not isinstance(x, Literal)]
    if bad:
        raise ValueError(f"{where}: numeric {'conditions' if isinstance(bad[0], Comparison) else 'effects'} "
                         f"are not supported here")
    return out


def _literal(formula, positive: bool, where: str, names: Names) -> list[Literal]:
    if isinstance(formula, EqualTo):
        return [Literal("=", (names.add(str(formula.left)), names.add(str(formula.right))), positive)]
    if isinstance(formula, Predicate):
        args = tuple(names.add(str(t)) for t in formula.terms)
        return [Literal(names.add(formula.name), args, positive)]
    kind = type(formula).__name__
    raise ValueError(f"{where}: {kind} formulas are not supported (use a conjunction of literals)")


def lift(domain: Domain, domain_text: str, domain_file: Path, problem: Problem, problem_text: str,
         problem_file: Path) -> LiftedTask:
    names = Names()
    if problem.domain_name and problem.domain_name.lower() != domain.name.lower():
        raise InputError(f"problem is for domain '{problem.domain_name}', but the domain file defines "
                         f"'{domain.name}'", file=problem_file, line=find_line(problem_text, ":domain"))
    types: dict[str, str | None] = {}
    for t, parent in domain.types.items():
        types[names.add(str(t))] = names.add(str(parent)) if parent else None
    check_object_types(problem_text, problem_file, {ROOT_TYPE} | set(types) | {p for p in types.values() if p})
    preds = {}
    functions = {}
    actions = []
    try:
        for p in domain.predicates:
            preds[names.add(p.name)] = tuple((names.add("?" + t.name), _type_of(t.type_tags, names)) for t in p.terms)
        for f in domain.functions:
            functions[names.add(f.name)] = tuple((names.add("?" + t.name), _type_of(t.type_tags, names))
                                                 for t in f.terms)
        for a in sorted(domain.actions, key=lambda a: (_action_offset(domain_text, a.name), a.name)):
            where = f"action {a.name}"
            params = tuple((names.add("?" + v.name), _type_of(v.type_tags, names)) for v in a.parameters)
            pre = _items(a.precondition, where + " precondition", names) if a.precondition else []
            eff = _items(a.effect, where + " effect", names) if a.effect else []
            if any(isinstance(x, NumericEffect) for x in pre) or any(isinstance(x, Comparison) for x in eff):
                raise ValueError(f"{where}: a numeric effect in a precondition or a comparison in an effect")
            lits = [e for e in eff if isinstance(e, Literal)]
            actions.append(ActionSchema(names.add(a.name), params, tuple(x for x in pre if isinstance(x, Literal)),
                                        tuple(e for e in lits if e.positive), tuple(e for e in lits if not e.positive),
                                        tuple(x for x in pre if isinstance(x, Comparison)),
                                        tuple(e for e in eff if isinstance(e, NumericEffect))))
        objects = {}
        for c in domain.constants:
            objects[names.add(c.name)] = _type_of(c.type_tags, names)
        constants = frozenset(objects)
        for o in problem.objects:
            objects[names.add(o.name)] = _type_of(o.type_tags, names)
    except ValueError as exc:
        where = str(exc).split(":")[0].split()
        line = action_line(domain_text, where[1]) if where[:1] == ["action"] and len(where) > 1 else \
            find_line(domain_text, where[-1]) if where else None
        raise InputError(str(exc), file=domain_file, line=line) from None
    init = set()
    values = {}
    for f in sorted(problem.init, key=str):
        if isinstance(f, nf.EqualTo) and isinstance(f.operands[0], nf.NumericFunction) \
                and isinstance(f.operands[1], nf.NumericValue):
            fn = f.operands[0]
            key = (names.add(fn.name),) + tuple(names.add(str(t)) for t in fn.terms)
            if key in values:
                raise InputError(f":init gives ({' '.join(names.show(x) for x in key)}) two values",
                                 file=problem_file, line=_second_value_line(problem_text, key))
            values[key] = exact(f.operands[1].value)
            continue
        if not isinstance(f, Predicate):
            raise InputError(f"only ground atoms and (= (function ...) number) are supported in :init, got {f}",
                             file=problem_file, line=find_line(problem_text, ":init"))
        init.add((names.add(f.name),) + tuple(names.add(str(t)) for t in f.terms))
    try:
        items = _items(problem.goal, "goal", names)
        if any(isinstance(x, NumericEffect) for x in items):
            raise ValueError("goal: numeric effects are not allowed in a goal")
        goal = tuple(x for x in items if isinstance(x, Literal))
        goal_num = tuple(x for x in items if isinstance(x, Comparison))
        metric = None
        if problem.metric is not None:
            metric = (str(problem.metric.optimization).lower(), _metric_expr(problem.metric.expression, names))
    except ValueError as exc:
        raise InputError(str(exc), file=problem_file, line=find_line(problem_text, ":goal")) from None
    task = LiftedTask(names.add(domain.name), tuple(sorted(str(r) for r in domain.requirements)), types, preds,
                      tuple(actions), objects, constants, init, goal, names, domain_file, problem_file,
                      domain_text, problem_text, functions, values, goal_num, metric)
    _check_names(task)
    return task


def _second_value_line(text: str, key: tuple[str, ...]) -> int | None:
    """The line of the second `(= (f args) value)` of :init for this fluent."""
    lines = [g.line for g in (section(text, ":init") or [])[1:]
             if getattr(g, "head", None) == "=" and len(g) == 3 and _key(g[1]) == key]
    return lines[1] if len(lines) > 1 else section_line(text, ":init")


def _key(g) -> tuple[str, ...] | None:
    """(name, arg, ...) of a `(name arg ...)` written with names only, in lower case."""
    if isinstance(g, list) and g and all(isinstance(x, str) for x in g):
        return tuple(x.lower() for x in g)
    return None


TRAJECTORY_LENGTH = "trajectory-length"  # measured by geometry (vocabulary.GEOMETRIC_FUNCTIONS): no :init value
TOTAL_TIME = "total-time"  # in a metric: the number of actions of the (sequential) plan


def _metric_expr(node, names: Names) -> Expr:
    if isinstance(node, nf.NumericFunction) and node.name.lower() == TOTAL_TIME and not node.terms:
        return ("f", TOTAL_TIME, ())
    return _expr(node, ":metric", names)


def action_line(text: str, name: str) -> int | None:
    """Line (1-based) of `(:action name` in the domain text."""
    at = _action_offset(text, name)
    return strip_comments(text).count("\n", 0, at) + 1 if at < len(text) else None


def _action_offset(text: str, name: str) -> int:
    """Where `(:action name` stands in the domain text: actions are kept in file order."""
    import re

    m = re.search(r"\(\s*:action\s+" + re.escape(name) + r"(?![\w\-])", strip_comments(text), re.IGNORECASE)
    return m.start() if m else len(text)


def atom_line(text: str, scope: tuple[str, str | None], atom: tuple[str, ...]) -> int | None:
    """The line of `(pred arg ...)` (lower case) in a scope of the text: (":action", name), (":init",
    None), (":goal", None) or (":metric", None); else the scope's line, else the predicate's first."""
    return (atom_lines(text, *scope).get(tuple(x.lower() for x in atom)) or section_line(text, *scope)
            or find_line(text, atom[0]))


def _check_names(task: LiftedTask) -> None:
    """Every predicate used is declared with the right arity; every constant exists. Each error is
    reported at the atom that has it (in its action, :init, :goal or :metric)."""

    def check(lit: Literal, file: Path, text: str, where: str, variables: set[str], scope):
        if lit.pred == "=":
            return
        if lit.pred in task.predicates and len(lit.args) == len(task.predicates[lit.pred]) and all(
                a in variables if a.startswith("?") else a in task.objects for a in lit.args):
            return
        line = atom_line(text, scope, (lit.pred,) + lit.args)
        if lit.pred not in task.predicates:
            raise InputError(f"{where}: predicate '{task.names.show(lit.pred)}' is not declared in :predicates",
                             file=file, line=line)
        if len(lit.args) != len(task.predicates[lit.pred]):
            raise InputError(f"{where}: predicate '{task.names.show(lit.pred)}' takes "
                             f"{len(task.predicates[lit.pred])} arguments, got {len(lit.args)}",
                             file=file, line=line)
        check_args(lit.args, file, where, variables, line)

    def check_args(args, file: Path, where: str, variables: set[str], line: int | None):
        for a in args:
            if a.startswith("?"):
                if a not in variables:
                    raise InputError(f"{where}: variable {a} is not a parameter", file=file, line=line)
            elif a not in task.objects:
                raise InputError(f"{where}: '{task.names.show(a)}' is neither a constant nor an object",
                                 file=file, line=line)

    def check_fluent(f: tuple, file: Path, text: str, where: str, variables: set[str], scope):
        name, args = f[0], f[1:]
        if name == TOTAL_TIME and where == ":metric":
            return
        line = atom_line(text, scope, f)
        if name not in task.functions:
            raise InputError(f"{where}: function '{task.names.show(name)}' is not declared in :functions",
                             file=file, line=line)
        if len(args) != len(task.functions[name]):
            raise InputError(f"{where}: function '{task.names.show(name)}' takes {len(task.functions[name])} "
                             f"arguments, got {len(args)}", file=file, line=line)
        check_args(args, file, where, variables, line)

    def numeric_fluents(items) -> list:
        out = []
        for x in items:
            exprs = (x.left, x.right) if isinstance(x, Comparison) else (x.fluent, x.value)
            for e in exprs:
                out += sorted(fluents_of(e))
        return out

    dfile, dtext, pfile, ptext = task.domain_file, task.domain_text, task.problem_file, task.problem_text
    for a in task.actions:
        variables = {v for v, _ in a.params}
        where = f"action {task.names.show(a.name)}"
        scope = (":action", a.name)
        for lit in sorted(a.pre + a.add + a.delete,
                          key=lambda l: atom_line(dtext, scope, (l.pred,) + l.args) or 0):
            check(lit, dfile, dtext, where, variables, scope)
        for f in numeric_fluents(a.num_pre + a.num_eff):
            check_fluent(f, dfile, dtext, where, variables, scope)
    init = (":init", None)
    for atom in init_in_file_order(task):
        check(Literal(atom[0], atom[1:]), pfile, ptext, ":init", set(), init)
    for f in sorted(task.init_values, key=lambda f: (atom_line(ptext, init, f) or 0, f)):
        if f[0] == TRAJECTORY_LENGTH:  # (its positions are the scene's, not objects of the problem)
            raise InputError(f"({' '.join(task.names.show(a) for a in f)}) is measured by geometry "
                             f"(docs/pddl-vocabulary.md); remove its value from :init", file=pfile,
                             line=atom_line(ptext, init, f) or find_line(ptext, TRAJECTORY_LENGTH))
        check_fluent(f, pfile, ptext, ":init", set(), init)
    for lit in task.goal:
        check(lit, pfile, ptext, ":goal", set(), (":goal", None))
    for f in numeric_fluents(task.goal_num):
        check_fluent(f, pfile, ptext, ":goal", set(), (":goal", None))
    if task.metric is not None:
        for f in sorted(fluents_of(task.metric[1])):
            check_fluent(f, pfile, ptext, ":metric", set(), (":metric", None))


def init_in_file_order(task: LiftedTask) -> list[Atom]:
    """The atoms of :init in the order they are written (the first error is the first in the file)."""
    lines = atom_lines(task.problem_text, ":init")
    return sorted(task.init, key=lambda a: (lines.get(tuple(x.lower() for x in a), 0), a))


def check_types(task: LiftedTask) -> None:
    """The objects of every ground atom of :init and :goal have the types its predicate declares
    (the task planners would refuse it, or worse, the atom would silently match no action)."""
    for atom in init_in_file_order(task):
        _check_types(task, atom, ":init")
    for lit in task.goal:
        _check_types(task, (lit.pred,) + lit.args, ":goal")


def _check_types(task: LiftedTask, atom: tuple[str, ...], where: str) -> None:
    if atom[0] == "=":
        return
    for i, (arg, (_, want)) in enumerate(zip(atom[1:], task.predicates[atom[0]])):
        have = task.objects.get(arg)
        if have is not None and not task.is_subtype(have, want):
            show = task.names.show
            raise InputError(f"{where}: ({' '.join(show(x) for x in atom)}): argument {i + 1} of "
                             f"'{show(atom[0])}' must be of type '{want}', but '{show(arg)}' is '{have}'",
                             file=task.problem_file,
                             line=atom_line(task.problem_text, (where, None), atom))
