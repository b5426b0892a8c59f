"""Ground action schemas by relaxed reachability, as Fast Downward's translator does.

Starting from the initial atoms, instantiate every schema whose positive preconditions are all
reachable (a join over an index of atoms), add their add effects, and repeat until nothing new
appears. Semi-naive: after the first round, a round only joins each schema with one of its
precondition literals bound to the atoms the previous round added (every new binding uses at
least one of them), not the whole index again. Static preconditions are checked here and dropped
from the ground actions. The result is a set, returned sorted by name and arguments: how it is
found (join order, rounds) changes nothing in it.

What makes it fast (GHTP-4: 0.5 s with the backtracking search this replaced, 65 ms now;
benchmarks/grounding.py):
- each schema's join is compiled once per anchor literal: an order chosen by selectivity (static
  literals that prune before fluent ones that multiply, never a cross product while a literal
  joins), and for each step a hash table of the atoms keyed by the arguments already bound, kept
  up to date as atoms arrive (`_Shape`, `_Index`, `_Join`);
- bindings are tuples extended breadth first, ground atoms are made by one itemgetter each
  (`_Instances`);
- the cyclic garbage collector is paused while grounding (it would only walk the new tuples).
"""
from __future__ import annotations

import gc
from collections import ChainMap, defaultdict
from contextlib import contextmanager
from dataclasses import dataclass, field
from fractions import Fraction
from math import prod
from operator import itemgetter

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

    def __hash__(self) -> int:
        """The hash of the compared fields, computed once: actions key many dicts (plans, effects,
        the knowledge), and hashing their atom sets anew each time showed in profiles."""
        try:
            return self.__dict__["_hash"]
        except KeyError:
            h = hash((self.name, self.args, self.pre, self.pre_neg, self.add, self.delete, self.num_pre,
                      self.num_eff, self.geometric))
            object.__setattr__(self, "_hash", h)
            return h

    def __getstate__(self) -> dict:
        """Pickled without the cached hash: string hashes differ between processes."""
        state = dict(self.__dict__)
        state.pop("_hash", None)
        return state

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


def fluent_functions(task: LiftedTask) -> set[str]:
    """Functions some action changes; the others are static (their :init values are constants)."""
    return {e.fluent[1] for a in task.actions for e in a.num_eff}


# --- the index: atoms in hash tables shaped by the joins ---------------------------------------

def _getter(positions: tuple[int, ...]):
    """What a hash table is keyed by: the values at `positions` of an atom or of a binding (one
    value alone, several as a tuple, () for none); tables and lookups both use this function."""
    return itemgetter(*positions) if positions else (lambda _: ())


def _tuple_getter(positions: tuple[int, ...]):
    """The values at `positions` as a tuple, whatever their number (one C call from two on)."""
    if len(positions) == 1:
        i = positions[0]
        return lambda x: (x[i],)
    return _getter(positions)


@dataclass(frozen=True)
class _Shape:
    """How one join step reads a predicate: the argument positions whose values are known when it
    runs (constants, variables an earlier step bound) make the key; the positions of the variables
    it binds make the row. An atom enters the step's table only if each new value has its
    variable's type and a variable repeated in the literal (`same`) has one value, so the join
    itself never tests a row."""

    pred: str
    arity: int
    key: tuple[int, ...]  # positions in the atom (atom[0] is the predicate)
    new: tuple[int, ...]
    same: tuple[tuple[int, int], ...]  # (later position, first position) of one new variable
    types: tuple[frozenset[str], ...]  # the objects each new position may hold
    key_of: object = field(default=None, compare=False, hash=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "key_of", _getter(self.key))

    def insert(self, table: dict, atom: Atom) -> None:
        if len(atom) != self.arity + 1 or any(atom[i] != atom[j] for i, j in self.same):
            return
        row = tuple(atom[i] for i in self.new)
        if all(v in t for v, t in zip(row, self.types)):
            table.setdefault(self.key_of(atom), []).append(row)

    def table(self, atoms) -> dict:
        out: dict = {}
        for atom in atoms:
            self.insert(out, atom)
        return out


class _Index:
    """The atoms reached so far, by predicate, and the hash tables the joins read them through
    (one per _Shape: key -> rows). A table is built on first use and kept up to date as atoms
    arrive, so a join never scans atoms that cannot match."""

    def __init__(self):
        self.all: set[Atom] = set()
        self.by_pred: dict[str, list[Atom]] = defaultdict(list)
        self._tables: dict[_Shape, dict] = {}
        self._shapes_of: dict[str, list[_Shape]] = defaultdict(list)

    def add(self, atom: Atom) -> bool:
        if atom in self.all:
            return False
        self.all.add(atom)
        self.by_pred[atom[0]].append(atom)
        for shape in self._shapes_of.get(atom[0], ()):
            shape.insert(self._tables[shape], atom)
        return True

    def table(self, shape: _Shape) -> dict:
        t = self._tables.get(shape)
        if t is None:
            t = self._tables[shape] = shape.table(self.by_pred.get(shape.pred, ()))
            self._shapes_of[shape.pred].append(shape)
        return t


def _fan_out(table: dict) -> float:
    """Rows per key: how many bindings one binding becomes through this table (0: it prunes all)."""
    return sum(map(len, table.values())) / len(table) if table else 0.0


# --- the join: one schema's bindings -----------------------------------------------------------

def _domains(schema: ActionSchema, task: LiftedTask) -> dict[str, frozenset[str]]:
    return {v: frozenset(task.objects_of(t)) for v, t in schema.params}


class _Join:
    """A schema's positive preconditions as hash-join steps in an order fixed once, then its
    parameters no precondition binds, each over its type. A binding is a tuple: the constants the
    literals use, then each variable's value in the order the steps bind it. Equalities and
    static negative preconditions (negative fluent ones are relaxed away) are tested at the first
    step that binds all their variables. With `anchor` (a position in schema.pre), that literal
    comes first and its atoms are given to `run`: the atoms a round added."""

    def __init__(self, schema: ActionSchema, domains: dict[str, frozenset[str]], index: _Index,
                 static: set[Atom], fluents: set[str], anchor: int | None = None):
        self.schema, self.static = schema, static
        positives = [(i, l) for i, l in enumerate(schema.pre) if l.positive and l.pred != "="]
        tests = [l for l in schema.pre if l.pred == "=" or (not l.positive and l.pred not in fluents)]
        self.prefix = tuple(sorted({a for l in [l for _, l in positives] + tests for a in l.args
                                    if not a.startswith("?")}))
        slot = {c: i for i, c in enumerate(self.prefix)}
        self.steps: list[tuple[_Shape | None, object, dict | None]] = []  # (shape, key getter, table)
        if anchor is not None:
            self._add_step(schema.pre[anchor], slot, domains, None)
        left = [l for i, l in positives if i != anchor]
        costs: dict[tuple, tuple] = {}  # a literal's cost changes only when one of its variables is bound

        def cost(lit: Literal) -> tuple:
            known = (len(slot) > len(self.prefix), lit) + tuple(a in slot for a in lit.args)
            if known not in costs:
                costs[known] = self._cost(lit, slot, domains, index, fluents, anchor is not None)
            return costs[known]

        while left:
            lit = min(left, key=cost)
            left.remove(lit)
            self._add_step(lit, slot, domains, index)
        for v, _ in schema.params:
            if v not in slot:  # bound by no precondition: every object of its type
                self.steps.append((None, _getter(()), {(): [(o,) for o in sorted(domains[v])]}))
                slot[v] = len(slot)
        self.checks: list[list] = [[] for _ in self.steps]
        self.impossible = False
        for lit in tests:
            self._add_check(lit, slot)
        self.key = _tuple_getter(tuple(slot[v] for v, _ in schema.params))  # the values in parameter order

    def _shape(self, lit: Literal, slot: dict[str, int], domains) -> tuple[_Shape, tuple[int, ...], list[str]]:
        """The literal's shape given what is bound, the binding slots of its key, and the
        variables it binds."""
        key, new, same, types, first = [], [], [], [], {}
        for pos, a in enumerate(lit.args, 1):
            if a in slot:
                key.append(pos)
            elif a in first:
                same.append((pos, first[a]))
            else:
                first[a] = pos
                new.append(pos)
                types.append(domains[a])
        shape = _Shape(lit.pred, len(lit.args), tuple(key), tuple(new), tuple(same), tuple(types))
        return shape, tuple(slot[lit.args[p - 1]] for p in key), list(first)

    def _cost(self, lit: Literal, slot: dict[str, int], domains, index: _Index, fluents: set[str],
              rerun: bool) -> tuple:
        """Which literal to join next, by selectivity: the fewest rows per binding through its
        table (a literal whose arguments are all known tests, it does not multiply), static before
        fluent on a tie. Never a cross product while a literal shares a bound variable: a small
        table joined apart looks cheap, but it multiplies every binding. A join run again each
        round (`rerun`) counts a fluent literal as if every object of its types were there: its
        table keeps growing, and the static literals that prune are better done first."""
        shape = self._shape(lit, slot, domains)[0]
        apart = bool(shape.new) and len(slot) > len(self.prefix) and not any(
            a in slot for a in lit.args if a.startswith("?"))
        fluent = lit.pred in fluents
        rows = float(prod(map(len, shape.types))) if rerun and fluent else _fan_out(index.table(shape))
        return apart, rows, fluent

    def _add_step(self, lit, slot, domains, index) -> None:
        shape, key_slots, bound = self._shape(lit, slot, domains)
        self.steps.append((shape, _getter(key_slots), None if index is None else index.table(shape)))
        for v in bound:
            slot[v] = len(slot)

    def _add_check(self, lit: Literal, slot: dict[str, int]) -> None:
        """Test `lit` after the step that binds its last variable (a variable no step binds: never
        tested, as before; no variable at all: decided now)."""
        if any(a not in slot for a in lit.args):
            return
        slots = tuple(slot[a] for a in lit.args)
        check = ("=", slots[0], slots[1], lit.positive) if lit.pred == "=" else (lit.pred, slots)
        if max(slots, default=-1) < len(self.prefix):
            self.impossible |= not self._passes(self.prefix, [check])
            return
        filled = len(self.prefix)
        for k, (shape, _, _) in enumerate(self.steps):
            filled += len(shape.new) if shape is not None else 1
            if filled > max(slots):
                self.checks[k].append(check)
                return

    def _passes(self, b: tuple, checks) -> bool:
        for c in checks:
            if c[0] == "=":
                if (b[c[1]] == b[c[2]]) != c[3]:
                    return False
            elif (c[0],) + tuple(b[s] for s in c[1]) in self.static:
                return False  # a static negative precondition that holds
        return True

    def run(self, anchor_atoms=None) -> list[tuple]:
        """Every binding, breadth first: each step extends all the bindings of the one before."""
        if self.impossible:
            return []
        level = [self.prefix]
        for (shape, key, table), checks in zip(self.steps, self.checks):
            get = (table if table is not None else shape.table(anchor_atoms)).get
            level = [b + row for b in level for row in get(key(b), ())]
            if checks:
                level = [b for b in level if self._passes(b, checks)]
            if not level:
                break
        return level

    def binding(self, b: tuple) -> dict[str, str]:
        return dict(zip((v for v, _ in self.schema.params), self.key(b)))


def _bindings(schema: ActionSchema, task: LiftedTask, index: _Index, static: set[Atom], fluents: set[str],
              anchor: tuple[Literal, set[Atom]] | None = None):
    """Yield every parameter binding (a dict) whose positive preconditions are in the index; with
    an anchor (literal, atoms), only those where that literal is one of those atoms (one join run
    on its own: tests/test_grounding.py's naive rounds)."""
    join = _Join(schema, _domains(schema, task), index, static, fluents,
                 None if anchor is None else schema.pre.index(anchor[0]))
    for b in join.run(None if anchor is None else anchor[1]):
        yield join.binding(b)


# --- the ground actions ------------------------------------------------------------------------

def _subst(lit: Literal, binding: dict[str, str]) -> Atom:
    return (lit.pred,) + tuple(binding.get(a, a) for a in lit.args)


class _Instances:
    """A schema's ground atoms for the values of its parameters (in their order), each literal
    one itemgetter over (values, then every other name its literals use: constants, predicates),
    compiled once: the same atoms `_subst` gives, without a dictionary per action."""

    def __init__(self, schema: ActionSchema, fluents: set[str]):
        self.schema = schema
        self.params = tuple(v for v, _ in schema.params)
        groups = ([l for l in schema.pre if l.positive and l.pred in fluents],
                  [l for l in schema.pre if not l.positive and l.pred in fluents], schema.add, schema.delete)
        pos = {v: i for i, v in enumerate(self.params)}
        for l in (l for g in groups for l in g):
            for name in (l.pred,) + l.args:
                pos.setdefault(name, len(pos))
        self.extra = tuple(list(pos)[len(self.params):])
        self.groups = [[self._atom(l, pos) for l in g] for g in groups]

    @staticmethod
    def _atom(lit: Literal, pos: dict[str, int]):
        if not lit.args:
            return lambda _, atom=(lit.pred,): atom
        return itemgetter(pos[lit.pred], *(pos[a] for a in lit.args))

    def action(self, args: tuple[str, ...], task: LiftedTask, keep: set[str],
               measured: frozenset[str]) -> GroundAction | None:
        """The ground action; None when its numeric part can never hold."""
        schema = self.schema
        numeric = ((), ())
        if schema.num_pre or schema.num_eff:
            numeric = _numeric_parts(schema, dict(zip(self.params, args)), task, keep)
            if numeric is None:
                return None
        geo = tuple(sorted({f for f in _read_fluents(numeric) if f[0] in measured})) if measured else ()
        values = args + self.extra
        pre, pre_neg, add, delete = (frozenset([g(values) for g in group]) for group in self.groups)
        return GroundAction(schema.name, args, pre, pre_neg, add, delete, *numeric, geo)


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
    then folded into the actions); returns them, sorted by name and arguments, and the static
    atoms (true forever). Functions in `measured` have no :init values: geometry gives them (they
    stay unfolded)."""
    with _collector_paused():
        return _ground(task, init, measured)


@contextmanager
def _collector_paused():
    """Grounding allocates a few hundred thousand small tuples and lists and makes no reference
    cycle: the cyclic garbage collector's passes over them would free nothing and cost a third of
    the time (GHTP-4, in a fresh `asymov plan` process: 90 ms with them, 65 without)."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def _ground(task: LiftedTask, init: set[Atom], measured: frozenset[str]) -> tuple[list[GroundAction], set[Atom]]:
    keep = fluent_functions(task) | set(measured)
    fluents = fluent_predicates(task)
    static = {a for a in init if a[0] not in fluents}
    index = _Index()
    for a in init:
        index.add(a)
    domains = [_domains(schema, task) for schema in task.actions]
    instances = [_Instances(schema, fluents) for schema in task.actions]
    joins: dict[tuple[int, int | None], _Join] = {}  # (schema, anchor) -> its join, built once

    def join(s: int, anchor: int | None) -> _Join:
        j = joins.get((s, anchor))
        if j is None:
            j = joins[(s, anchor)] = _Join(task.actions[s], domains[s], index, static, fluents, anchor)
        return j

    found: dict[tuple, GroundAction] = {}
    never: set[tuple] = set()  # bindings whose numeric part can never hold
    delta: dict[str, set[Atom]] | None = None  # None: the first round joins everything
    while delta is None or delta:
        new_atoms: dict[str, set[Atom]] = defaultdict(set)
        for s, schema in enumerate(task.actions):
            if delta is None:
                runs = [(join(s, None), None)]
            else:
                runs = [(join(s, i), delta[lit.pred]) for i, lit in enumerate(schema.pre)
                        if lit.positive and lit.pred != "=" and lit.pred in delta]
            results = [(j, j.run(atoms)) for j, atoms in runs]  # all before the index grows
            for j, bindings in results:
                for b in bindings:
                    args = j.key(b)
                    key = (schema.name,) + args
                    if key in found or key in never:
                        continue
                    ga = instances[s].action(args, task, keep, measured)
                    if ga is None:
                        never.add(key)
                        continue
                    found[key] = ga
                    for atom in ga.add:
                        if index.add(atom):
                            new_atoms[atom[0]].add(atom)
        delta = dict(new_atoms)
    return sorted(found.values(), key=lambda g: (g.name, g.args)), static
