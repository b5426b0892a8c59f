"""Ground action schemas by relaxed reachability, as Fast Downward's translator does.

Starting from the initial atoms, instantiate every schema whose positive preconditions are all
reachable (a backtracking join over an index of atoms), add their add effects, and repeat until
nothing new appears. Static preconditions are checked here and dropped from the ground actions.
"""
from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

from .schema import ActionSchema, Atom, LiftedTask, Literal


@dataclass(frozen=True)
class GroundAction:
    name: str
    args: tuple[str, ...]
    pre: frozenset[Atom]  # fluent atoms that must hold
    pre_neg: frozenset[Atom]  # fluent atoms that must not hold
    add: frozenset[Atom]
    delete: frozenset[Atom]

    def applicable(self, state: frozenset[Atom]) -> bool:
        return self.pre <= state and not (self.pre_neg & state)

    def apply(self, state: frozenset[Atom]) -> frozenset[Atom]:
        return (state - self.delete) | self.add

    def text(self, show=lambda n: n) -> str:
        return "(" + " ".join(show(x) for x in (self.name,) + self.args) + ")"


def fluent_predicates(task: LiftedTask) -> set[str]:
    return {lit.pred for a in task.actions for lit in a.add + a.delete}


class _Index:
    """Atoms by predicate, and by (predicate, argument position, value)."""

    def __init__(self):
        self.by_pred: dict[str, set[Atom]] = defaultdict(set)
        self.by_arg: dict[tuple[str, int, str], set[Atom]] = defaultdict(set)
        self.all: set[Atom] = set()

    def add(self, atom: Atom) -> bool:
        if atom in self.all:
            return False
        self.all.add(atom)
        self.by_pred[atom[0]].add(atom)
        for i, v in enumerate(atom[1:]):
            self.by_arg[(atom[0], i, v)].add(atom)
        return True

    def candidates(self, lit: Literal, binding: dict[str, str]) -> set[Atom]:
        best = self.by_pred.get(lit.pred, set())
        for i, a in enumerate(lit.args):
            v = binding.get(a, a if not a.startswith("?") else None)
            if v is not None:
                s = self.by_arg.get((lit.pred, i, v), set())
                if len(s) < len(best):
                    best = s
        return best


def _subst(lit: Literal, binding: dict[str, str]) -> Atom:
    return (lit.pred,) + tuple(binding.get(a, a) for a in lit.args)


def _bindings(schema: ActionSchema, task: LiftedTask, index: _Index, static: set[Atom], fluents: set[str]):
    """Yield every parameter binding whose positive preconditions are in the index."""
    positives = [lit for lit in schema.pre if lit.positive and lit.pred != "="]
    others = [lit for lit in schema.pre if not lit.positive or lit.pred == "="]
    domains = {v: set(task.objects_of(t)) for v, t in schema.params}

    def check_others(binding) -> bool:
        for lit in others:
            if any(a.startswith("?") and a not in binding for a in lit.args):
                continue
            if lit.pred == "=":
                a, b = (binding.get(x, x) for x in lit.args)
                if (a == b) != lit.positive:
                    return False
            elif lit.pred not in fluents and _subst(lit, binding) in static:
                return False  # a static negative precondition that holds
        return True

    order = _join_order(positives, index)

    def rec(k: int, binding: dict[str, str]):
        if k == len(order):
            free = [v for v, _ in schema.params if v not in binding]
            yield from enumerate_free(free, binding)
            return
        lit = order[k]
        for atom in list(index.candidates(lit, binding)):
            new = dict(binding)
            ok = True
            for a, v in zip(lit.args, atom[1:]):
                if a.startswith("?"):
                    if new.setdefault(a, v) != v or v not in domains[a]:
                        ok = False
                        break
                elif a != v:
                    ok = False
                    break
            if ok and check_others(new):
                yield from rec(k + 1, new)

    def enumerate_free(free: list[str], binding):
        if not free:
            if check_others(binding):
                yield binding
            return
        v = free[0]
        for o in sorted(domains[v]):
            yield from enumerate_free(free[1:], {**binding, v: o})

    yield from rec(0, {})


def _join_order(lits: list[Literal], index: _Index) -> list[Literal]:
    """Smallest table first, then always the literal with the most variables already bound."""
    left, bound, order = list(lits), set(), []
    while left:
        def key(l):
            unbound = sum(1 for a in l.args if a.startswith("?") and a not in bound)
            return (unbound if order else 0, len(index.by_pred.get(l.pred, ())))
        lit = min(left, key=key)
        left.remove(lit)
        order.append(lit)
        bound |= {a for a in lit.args if a.startswith("?")}
    return order


def ground(task: LiftedTask, init: set[Atom]) -> tuple[list[GroundAction], set[Atom]]:
    """Ground actions reachable from `init`; returns them and the static atoms (true forever)."""
    fluents = fluent_predicates(task)
    static = {a for a in init if a[0] not in fluents}
    index = _Index()
    for a in init:
        index.add(a)
    found: dict[tuple, GroundAction] = {}
    needs = {s.name: {l.pred for l in s.pre if l.positive and l.pred != "="} for s in task.actions}
    dirty = {s.name for s in task.actions}
    while dirty:
        new_preds: set[str] = set()
        for schema in task.actions:
            if schema.name not in dirty:
                continue
            for binding in list(_bindings(schema, task, index, static, fluents)):
                key = (schema.name,) + tuple(binding[v] for v, _ in schema.params)
                if key in found:
                    continue
                ga = GroundAction(
                    schema.name, key[1:],
                    frozenset(_subst(l, binding) for l in schema.pre if l.positive and l.pred in fluents),
                    frozenset(_subst(l, binding) for l in schema.pre if not l.positive and l.pred in fluents),
                    frozenset(_subst(l, binding) for l in schema.add),
                    frozenset(_subst(l, binding) for l in schema.delete),
                )
                found[key] = ga
                for atom in ga.add:
                    if index.add(atom):
                        new_preds.add(atom[0])
        # semi-naive: only schemas that read a predicate that gained atoms can gain bindings
        dirty = {s.name for s in task.actions if needs[s.name] & new_preds}
    return sorted(found.values(), key=lambda g: (g.name, g.args)), static
