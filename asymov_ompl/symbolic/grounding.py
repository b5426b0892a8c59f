"""Ground action schemas by relaxed reachability, as Fast Downward's translator does.

Starting from the initial atoms, instantiate every schema whose positive preconditions are all
reachable (a backtracking join over an index of atoms), add their add effects, and repeat until
nothing new appears. Semi-naive: after the first round, a round only joins each schema with one of
its precondition literals bound to the atoms the previous round added (every new binding uses at
least one of them), not the whole index again. Static preconditions are checked here and dropped
from the ground actions.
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


def _bindings(schema: ActionSchema, task: LiftedTask, index: _Index, static: set[Atom], fluents: set[str],
              anchor: tuple[Literal, set[Atom]] | None = None):
    """Yield every parameter binding whose positive preconditions are in the index; with an
    anchor (literal, atoms), only those where that literal is one of those atoms."""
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

    if anchor is None:
        order = _join_order(positives, index)
    else:
        rest = list(positives)
        rest.remove(anchor[0])
        order = [anchor[0]] + _join_order(rest, index, {a for a in anchor[0].args if a.startswith("?")})

    def rec(k: int, binding: dict[str, str]):
        if k == len(order):
            free = [v for v, _ in schema.params if v not in binding]
            yield from enumerate_free(free, binding)
            return
        lit = order[k]
        atoms = anchor[1] if anchor is not None and k == 0 else index.candidates(lit, binding)
        for atom in list(atoms):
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


def _join_order(lits: list[Literal], index: _Index, bound: set[str] | None = None) -> list[Literal]:
    """Smallest table first, then always the literal with the most variables already bound
    (`bound`: variables an earlier literal binds)."""
    left, order = list(lits), []
    started = bound is not None
    bound = set(bound or ())
    while left:
        def key(l):
            unbound = sum(1 for a in l.args if a.startswith("?") and a not in bound)
            return (unbound if order or started else 0, len(index.by_pred.get(l.pred, ())))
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
    delta: dict[str, set[Atom]] | None = None  # None: the first round joins everything
    while delta is None or delta:
        new_atoms: dict[str, set[Atom]] = defaultdict(set)
        for schema in task.actions:
            if delta is None:
                runs = [None]
            else:
                runs = [(lit, {a for a in delta[lit.pred] if len(a) == len(lit.args) + 1})
                        for lit in schema.pre if lit.positive and lit.pred != "=" and lit.pred in delta]
            bindings = [b for anchor in runs for b in _bindings(schema, task, index, static, fluents, anchor)]
            for binding in bindings:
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
                        new_atoms[atom[0]].add(atom)
        delta = dict(new_atoms)
    return sorted(found.values(), key=lambda g: (g.name, g.args)), static
