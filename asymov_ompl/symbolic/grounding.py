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
from collections import ChainMap
from dataclasses import dataclass, field
from fractions import Fraction

from .numeric import Expr, Fluent, NumericError, compare, evaluate, fluents_of, fold, substitute, update
from .schema import ActionSchema, Atom, LiftedTask, Literal
from .state import SymbolicState


@dataclass(frozen=True)
class GroundAction:
    name: str
    args: tuple[str, ...]
    pre: frozenset[Atom]  # fluent atoms that must hold
    pre_neg: frozenset[Atom]  # fluent atoms that must not hold
    add: frozenset[Atom]
    delete: frozenset[Atom]
    num_pre: tuple[tuple[str, Expr, Expr], ...] = ()  # (op, left, right), static functions folded in
    num_eff: tuple[tuple[str, Fluent, Expr], ...] = ()  # (op, fluent, value)
    geometric: tuple[Fluent, ...] = ()  # fluents measured by geometry that its numeric parts read
    # their values until measured: one dict shared by the task's actions (SymbolicTask.estimates)
    estimates: dict | None = field(default=None, compare=False, hash=False, repr=False)

    def applicable(self, state: SymbolicState, measured: dict | None = None) -> bool:
        """Whether the action applies; `measured` gives the values geometry measured for this
        step (its trajectory's length), else the estimates stand for them."""
        atoms = state.atoms
        if not self.pre <= atoms or self.pre_neg & atoms:
            return False
        return self._numeric_ok(self._values(state, measured)) if self.num_pre or self.num_eff else True

    def _values(self, state: SymbolicState, measured: dict | None):
        if not self.geometric:
            return state.value_map
        return ChainMap(measured or {}, state.value_map, self.estimates or {})

    def _numeric_ok(self, values) -> bool:
        """Numeric preconditions hold, and every effect has a value (PDDL 2.1: an action whose
        effect reads an undefined fluent does not apply)."""
        try:
            if not all(compare(op, evaluate(l, values), evaluate(r, values)) for op, l, r in self.num_pre):
                return False
            self._new_values(values)
        except NumericError:
            return False
        return True

    def _new_values(self, values) -> dict[Fluent, Fraction]:
        new = {}
        for op, f, e in self.num_eff:  # every right-hand side reads the state before the action
            new[f] = update(op, new.get(f, values.get(f)), evaluate(e, values))
        return new

    def apply(self, state: SymbolicState, measured: dict | None = None) -> SymbolicState:
        atoms = (state.atoms - self.delete) | self.add
        if not self.num_eff:
            return state.with_atoms(atoms)
        values = dict(state.value_map)
        values.update(self._new_values(self._values(state, measured)))
        return SymbolicState(atoms, values)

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


def fluent_functions(task: LiftedTask) -> set[str]:
    """Functions some action changes; the others are static (their :init values are constants)."""
    return {e.fluent[1] for a in task.actions for e in a.num_eff}


def _numeric_parts(schema: ActionSchema, binding: dict[str, str], task: LiftedTask, keep: set[str]):
    """The ground numeric conditions and effects, static functions folded in; None when the
    action can never apply (a static fluent without value, a constant condition that is false)."""
    try:
        pre = []
        for c in schema.num_pre:
            l, r = (fold(substitute(e, binding), task.init_values, keep) for e in (c.left, c.right))
            if isinstance(l, Fraction) and isinstance(r, Fraction):
                if not compare(c.op, l, r):
                    return None
                continue
            pre.append((c.op, l, r))
        eff = []
        for e in schema.num_eff:
            f = substitute(e.fluent, binding)
            eff.append((e.op, (f[1],) + tuple(f[2]), fold(substitute(e.value, binding), task.init_values, keep)))
        return tuple(pre), tuple(eff)
    except NumericError:
        return None


def _read_fluents(numeric) -> set[Fluent]:
    pre, eff = numeric
    out = set()
    for _, l, r in pre:
        out |= fluents_of(l) | fluents_of(r)
    for _, _, e in eff:
        out |= fluents_of(e)
    return out


def ground(task: LiftedTask, init: set[Atom], measured: frozenset[str] = frozenset()
           ) -> tuple[list[GroundAction], set[Atom]]:
    """Ground actions reachable from `init` (numeric conditions are relaxed away for reachability,
    then folded into the actions); returns them and the static atoms (true forever). Functions in
    `measured` have no :init values: geometry gives them (they stay unfolded)."""
    keep = fluent_functions(task) | set(measured)
    fluents = fluent_predicates(task)
    static = {a for a in init if a[0] not in fluents}
    index = _Index()
    for a in init:
        index.add(a)
    found: dict[tuple, GroundAction] = {}
    never: set[tuple] = set()  # bindings whose numeric part can never hold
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
                if key in found or key in never:
                    continue
                numeric = _numeric_parts(schema, binding, task, keep) if schema.num_pre or schema.num_eff else ((), ())
                if numeric is None:
                    never.add(key)
                    continue
                geo = tuple(sorted({f for f in _read_fluents(numeric) if f[0] in measured}))
                ga = GroundAction(
                    schema.name, key[1:],
                    frozenset(_subst(l, binding) for l in schema.pre if l.positive and l.pred in fluents),
                    frozenset(_subst(l, binding) for l in schema.pre if not l.positive and l.pred in fluents),
                    frozenset(_subst(l, binding) for l in schema.add),
                    frozenset(_subst(l, binding) for l in schema.delete),
                    *numeric, geo,
                )
                found[key] = ga
                for atom in ga.add:
                    if index.add(atom):
                        new_atoms[atom[0]].add(atom)
        delta = dict(new_atoms)
    return sorted(found.values(), key=lambda g: (g.name, g.args)), static
