"""Lifted PDDL in plain tuples: what the grounder and the validator read instead of the AST.

All names are lower case (PDDL is case-insensitive); `Names` keeps the spelling the user wrote so
plans print the way the files read.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from pddl.core import Domain, Problem
from pddl.logic.base import And, Not
from pddl.logic.predicates import EqualTo, Predicate

from ..errors import InputError
from .pddl_io import find_atom_line, find_line

Atom = tuple[str, ...]  # (predicate, arg, ...)

ROOT_TYPE = "object"


@dataclass(frozen=True)
class Literal:
    """A precondition or effect item: `(pred ?x c)`, or `(= ?x ?y)` when pred is '='."""

    pred: str
    args: tuple[str, ...]
    positive: bool = True


@dataclass(frozen=True)
class ActionSchema:
    name: str
    params: tuple[tuple[str, str], ...]  # (?var, type)
    pre: tuple[Literal, ...]
    add: tuple[Literal, ...]
    delete: tuple[Literal, ...]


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


def _literals(formula, where: str, names: Names) -> list[Literal]:
    """Flatten a conjunction of literals; anything else is named as unsupported."""
    if isinstance(formula, And):
        out = []
        for op in formula.operands:
            out += _literals(op, where, names)
        return out
    positive = True
    if isinstance(formula, Not):
        positive, formula = False, formula.argument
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
    preds = {}
    actions = []
    try:
        for p in domain.predicates:
            preds[names.add(p.name)] = tuple((names.add("?" + t.name), _type_of(t.type_tags, names)) for t in p.terms)
        for a in domain.actions:
            where = f"action {a.name}"
            params = tuple((names.add("?" + v.name), _type_of(v.type_tags, names)) for v in a.parameters)
            pre = tuple(_literals(a.precondition, where + " precondition", names)) if a.precondition else ()
            eff = _literals(a.effect, where + " effect", names) if a.effect else []
            actions.append(ActionSchema(names.add(a.name), params, pre,
                                        tuple(e for e in eff if e.positive), tuple(e for e in eff if not e.positive)))
        objects = {}
        for c in domain.constants:
            objects[names.add(c.name)] = _type_of(c.type_tags, names)
        constants = frozenset(objects)
        for o in problem.objects:
            objects[names.add(o.name)] = _type_of(o.type_tags, names)
    except ValueError as exc:
        word = str(exc).split(":")[0].split()[-1]
        raise InputError(str(exc), file=domain_file, line=find_line(domain_text, word)) from None
    init = set()
    for f in problem.init:
        if not isinstance(f, Predicate):
            raise InputError(f"only ground atoms are supported in :init, got {f}", file=problem_file,
                             line=find_line(problem_text, ":init"))
        init.add((names.add(f.name),) + tuple(names.add(str(t)) for t in f.terms))
    try:
        goal = tuple(_literals(problem.goal, "goal", names))
    except ValueError as exc:
        raise InputError(str(exc), file=problem_file, line=find_line(problem_text, ":goal")) from None
    task = LiftedTask(names.add(domain.name), tuple(sorted(str(r) for r in domain.requirements)), types, preds,
                      tuple(actions), objects, constants, init, goal, names, domain_file, problem_file,
                      domain_text, problem_text)
    _check_names(task)
    return task


def _check_names(task: LiftedTask) -> None:
    """Every predicate used is declared with the right arity; every constant exists."""

    def check(lit: Literal, file: Path, text: str, where: str, variables: set[str]):
        if lit.pred == "=":
            return
        if lit.pred not in task.predicates:
            raise InputError(f"{where}: predicate '{task.names.show(lit.pred)}' is not declared in :predicates",
                             file=file, line=find_line(text, lit.pred))
        if len(lit.args) != len(task.predicates[lit.pred]):
            raise InputError(f"{where}: predicate '{task.names.show(lit.pred)}' takes "
                             f"{len(task.predicates[lit.pred])} arguments, got {len(lit.args)}",
                             file=file, line=find_line(text, lit.pred))
        for a in lit.args:
            if a.startswith("?"):
                if a not in variables:
                    raise InputError(f"{where}: variable {a} is not a parameter", file=file, line=find_line(text, a))
            elif a not in task.objects:
                raise InputError(f"{where}: '{task.names.show(a)}' is neither a constant nor an object",
                                 file=file, line=find_line(text, a))

    for a in task.actions:
        variables = {v for v, _ in a.params}
        for lit in a.pre + a.add + a.delete:
            check(lit, task.domain_file, task.domain_text, f"action {task.names.show(a.name)}", variables)
    for atom in task.init:
        check(Literal(atom[0], atom[1:]), task.problem_file, task.problem_text, ":init", set())
    for lit in task.goal:
        check(lit, task.problem_file, task.problem_text, ":goal", set())


def check_types(task: LiftedTask) -> None:
    """The objects of every ground atom of :init and :goal have the types its predicate declares
    (the task planners would refuse it, or worse, the atom would silently match no action)."""
    for atom in task.init:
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
                             line=find_atom_line(task.problem_text, tuple(show(x) for x in atom)))
