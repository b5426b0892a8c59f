"""The grounded symbolic task: states, applicable actions, successors, goal test.

A symbolic state (state.py) holds the true fluent atoms and the values of the numeric fluents;
static atoms (the user's fixed facts and the basic vocabulary's) live in `static`, the values of
static functions in `static_values`. `problem_text` writes the whole task back as PDDL for the
task planners, which see every derived object and fact.
"""
from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from ..scene.model import Scene
from fractions import Fraction

from .effects import EffectError, Motion, classify
from .grounding import GroundAction, fluent_functions, ground
from .numeric import (Fluent, NumericError, compare, evaluate, expr_text, fluent_text, fluents_of, functions_of,
                      number_text, quantize, replace_functions)
from .pddl_io import find_line, parse_domain, parse_problem
from .schema import (TOTAL_TIME, Atom, Comparison, LiftedTask, Literal, NumericEffect, action_line, atom_line,
                     check_types, lift)
from .state import SymbolicState
from .vocabulary import GEOMETRIC_FUNCTIONS, TRAJECTORY_LENGTH, Vocabulary, derive


_MISSING = object()


@dataclass
class SymbolicTask:
    lifted: LiftedTask
    vocabulary: Vocabulary
    actions: list[GroundAction]
    static: frozenset[Atom]
    init: SymbolicState  # fluent atoms and values of the initial state
    goal_pos: frozenset[Atom]
    goal_neg: frozenset[Atom]
    static_values: dict[Fluent, Fraction] = None  # values of the functions no action changes

    def __post_init__(self):
        self.static_values = dict(self.static_values or {})
        # values of the fluents geometry measures, until it does (lower bounds, set by whoever
        # knows the roadmaps; 0 before): one dict, shared with the ground actions that read them
        self.estimates: dict[Fluent, Fraction] = {}
        for a in self.actions:
            if a.geometric:
                object.__setattr__(a, "estimates", self.estimates)
                for f in a.geometric:
                    self.estimates.setdefault(f, Fraction(0))
        self._better = _better_directions(self.lifted)
        self._effects: dict = {}
        self._by_key = {(a.name, a.args): a for a in self.actions}
        # successor generation: each action listed under one precondition atom, the one whose
        # predicate has the most atoms (the least often true: a robot is at one of many places)
        per_pred: dict[str, int] = defaultdict(int)
        pres = sorted(set().union(*(a.pre for a in self.actions)))
        for atom in pres:
            per_pred[atom[0]] += 1
        rank = {atom: (per_pred[atom[0]], -i) for i, atom in enumerate(pres)}  # ties: the first atom in order
        self._by_pre: dict[Atom, list[GroundAction]] = defaultdict(list)
        self._no_pre: list[GroundAction] = []
        for a in self.actions:
            if a.pre:
                self._by_pre[max(a.pre, key=rank.__getitem__)].append(a)
            else:
                self._no_pre.append(a)

    @property
    def numeric(self) -> bool:
        return self.lifted.numeric

    def dominates(self, a: SymbolicState, b: SymbolicState) -> bool:
        """Whether state `a` is at least as good as `b` for every plan: the same atoms, and each
        numeric value equal or better in the only direction the domain ever tests it (more charge
        where it is only required to be large enough). Two states that differ only by a battery
        level are otherwise two states, and a search over them never meets a state twice."""
        if a.atoms != b.atoms:
            return False
        if a.values == b.values:
            return True
        av, bv = a.value_map, b.value_map
        if av.keys() != bv.keys():
            return False
        for f, x in av.items():
            y = bv[f]
            if x == y:
                continue
            d = self._better.get(f[0], 0)
            if d == 0 or (x - y) * d < 0:
                return False
        return True

    def measured(self, action: GroundAction, length: float | None) -> dict[Fluent, Fraction] | None:
        """The values geometry gives `action`'s fluents once its trajectory (of `length` m) is
        validated; None for an action that reads none."""
        if not action.geometric or length is None:
            return None
        return {f: quantize(length) for f in action.geometric}

    def applicable(self, state: SymbolicState) -> list[GroundAction]:
        atoms, by_pre = state.atoms, self._by_pre
        out = [a for a in self._no_pre if a.applicable(state)]
        for atom in atoms:
            found = by_pre.get(atom)
            if found:  # (the atom tests inline: a call per candidate showed in profiles)
                out += [a for a in found if a.pre <= atoms and not a.pre_neg & atoms
                        and (not (a.num_pre or a.num_eff) or a.applicable(state))]
        return sorted(out, key=lambda a: (a.name, a.args))

    def effect(self, action: GroundAction):
        """The action's geometric effect (symbolic/effects.py), computed once per action."""
        e = self._effects.get(action, _MISSING)
        if e is _MISSING:
            e = self._effects[action] = classify(action, self.vocabulary)
        return e

    def is_goal(self, state: SymbolicState) -> bool:
        if not self.goal_pos <= state.atoms or self.goal_neg & state.atoms:
            return False
        return not self.lifted.goal_num or self._numeric_goal(state)

    def _numeric_goal(self, state: SymbolicState) -> bool:
        values = {**self.static_values, **state.value_map}
        try:
            return all(compare(c.op, evaluate(c.left, values), evaluate(c.right, values))
                       for c in self.lifted.goal_num)
        except NumericError:
            return False

    def metric_value(self, state: SymbolicState, length: int) -> Fraction | None:
        """The value of the problem's :metric after a plan of `length` actions ending in `state`
        (total-time counts the actions); None without a metric or when it has no value."""
        if self.lifted.metric is None:
            return None
        values = {**self.static_values, **state.value_map, (TOTAL_TIME,): Fraction(length)}
        try:
            return evaluate(self.lifted.metric[1], values)
        except NumericError:
            return None

    def show(self, name: str) -> str:
        return self.lifted.names.show(name)

    def display(self, name: str) -> str:
        """How a plan, a failure or a message prints a name: derived ones (positions,
        compositions) upper-case like the paper's, the others as the files write them."""
        return name.upper() if name in self.vocabulary.new_objects else self.show(name)

    def action(self, name: str, args: tuple[str, ...]) -> GroundAction | None:
        return self._by_key.get((name.lower(), tuple(a.lower() for a in args)))

    # --- PDDL text for the task planners -------------------------------------------------------
    def domain_text(self, constraints: dict[str, list[str]] | None = None, predicates: tuple[str, ...] = (),
                    measured: dict[str, Fraction] | None = None) -> str:
        """The domain as PDDL; `constraints` adds preconditions (PDDL text) to named actions and
        `predicates` declares the predicates they use; `measured` (action name -> value) writes
        the fluents geometry measures as that constant in the action.

        The search uses this to hand geometric knowledge to the task planner (oracle/knowledge.py).
        """
        if not constraints and not predicates and not measured:
            return self.lifted.domain_text
        measured = measured or {}
        constraints = constraints or {}
        lt = self.lifted
        req = set(lt.requirements) | {":typing", ":negative-preconditions", ":equality", ":existential-preconditions"}
        lines = [f"(define (domain {lt.domain_name})", f"  (:requirements {' '.join(sorted(req))})", "  (:types"]
        for t, parent in sorted(lt.types.items()):
            lines.append(f"    {t} - {parent or 'object'}")
        lines.append("  )")
        consts = sorted(lt.constants)
        if consts:
            lines.append("  (:constants " + " ".join(f"{c} - {lt.objects[c]}" for c in consts) + ")")
        lines.append("  (:predicates")
        for p, params in sorted(lt.predicates.items()):
            lines.append(f"    ({p} {' '.join(f'{v} - {t}' for v, t in params)})")
        lines += [f"    {p}" for p in predicates]
        lines.append("  )")
        functions = {f: p for f, p in lt.functions.items() if f not in GEOMETRIC_FUNCTIONS or not measured}
        if functions:
            lines.append("  (:functions")
            for f, params in sorted(functions.items()):
                lines.append(f"    ({f} {' '.join(f'{v} - {t}' for v, t in params)})")
            lines.append("  )")
        for a in lt.actions:
            fix = (lambda e: e) if a.name not in measured else \
                (lambda e, c=measured[a.name]: replace_functions(e, GEOMETRIC_FUNCTIONS, c))
            pre = [_lit(l) for l in a.pre] + [_comparison(c, fix) for c in a.num_pre] + list(constraints.get(a.name, []))
            eff = [_lit(l) for l in a.add] + [_lit(l) for l in a.delete] + [_numeric_effect(e, fix) for e in a.num_eff]
            lines += [f"  (:action {a.name}",
                      f"    :parameters ({' '.join(f'{v} - {t}' for v, t in a.params)})",
                      f"    :precondition (and {' '.join(pre)})",
                      f"    :effect (and {' '.join(eff)}))"]
        return "\n".join(lines) + ")\n"

    def problem_text(self, state: SymbolicState | None = None, extra: frozenset[Atom] = frozenset()) -> str:
        """The task as a PDDL problem from `state`, with `extra` static atoms (learned facts)."""
        state = self.init if state is None else state
        lt = self.lifted
        objs = {o: t for o, t in lt.objects.items() if o not in lt.constants}
        by_type: dict[str, list[str]] = defaultdict(list)
        for o, t in sorted(objs.items()):
            by_type[t].append(o)
        lines = [f"(define (problem {lt.names.show(lt.domain_name)}-task)", f"  (:domain {lt.domain_name})", "  (:objects"]
        lines += [f"    {' '.join(os)} - {t}" for t, os in sorted(by_type.items())]
        lines += ["  )", "  (:init"]
        lines += [f"    ({' '.join(a)})" for a in sorted(self.static | state.atoms | extra)]
        values = {**self.static_values, **state.value_map}
        lines += [f"    (= {fluent_text(f)} {number_text(v)})" for f, v in sorted(values.items())]
        lines += ["  )", "  (:goal (and"]
        lines += [f"    {_lit(l)}" for l in lt.goal] + [f"    {_comparison(c)}" for c in lt.goal_num]
        lines += ["  ))"]
        if lt.metric is not None:
            lines += [f"  (:metric {lt.metric[0]} {expr_text(lt.metric[1])})"]
        lines += [")"]
        return "\n".join(lines) + "\n"


def _lit(l: Literal) -> str:
    s = f"({' '.join((l.pred,) + l.args)})"
    return s if l.positive else f"(not {s})"


def _comparison(c: Comparison, fix=lambda e: e) -> str:
    return f"({c.op} {expr_text(fix(c.left))} {expr_text(fix(c.right))})"


def _numeric_effect(e: NumericEffect, fix=lambda e: e) -> str:
    return f"({e.op} {expr_text(e.fluent)} {expr_text(fix(e.value))})"


def load_task(domain_file: str | Path, problem_file: str | Path, scene: Scene) -> SymbolicTask:
    """Parse, derive the basic vocabulary from the scene, ground; all user errors are InputErrors."""
    domain_file, problem_file = Path(domain_file), Path(problem_file)
    domain, dtext = parse_domain(domain_file)
    problem, ptext = parse_problem(problem_file)
    lifted = lift(domain, dtext, domain_file, problem, ptext, problem_file)
    vocab = derive(scene, lifted)  # first: it says which facts it derives itself
    check_types(lifted)
    for name, t in vocab.new_objects.items():
        lifted.objects[name] = t
    init_all = set(lifted.init) | vocab.facts | vocab.initial_on
    measured = frozenset(f for f in GEOMETRIC_FUNCTIONS if f in lifted.functions)
    actions, static = ground(lifted, init_all, measured)
    changing = fluent_functions(lifted)
    static_values = {f: v for f, v in lifted.init_values.items() if f[0] not in changing}
    fluent_values = {f: v for f, v in lifted.init_values.items() if f[0] in changing}
    if not actions:
        raise InputError("no action of the domain is applicable in any reachable state: check the "
                         "preconditions against the derived facts (`asymov check` lists them)",
                         file=domain_file, line=find_line(dtext, ":action"))
    fluent = SymbolicState(frozenset(a for a in init_all if a not in static), fluent_values)
    goal_pos = frozenset((l.pred,) + l.args for l in lifted.goal if l.positive)
    goal_neg = frozenset((l.pred,) + l.args for l in lifted.goal if not l.positive)
    static = frozenset(static)
    unreachable = [g for g in sorted(goal_pos) if g not in static and not any(g in a.add for a in actions)
                   and g not in fluent.atoms]
    if unreachable:
        g = unreachable[0]
        raise InputError(f"goal atom ({' '.join(lifted.names.show(x) for x in g)}) can never become true",
                         file=problem_file, line=atom_line(ptext, (":goal", None), g))
    _check_goal_values(lifted)
    goal_pos = frozenset(g for g in goal_pos if g not in static)
    task = SymbolicTask(lifted, vocab, actions, static, fluent, goal_pos, goal_neg, static_values)
    _check_effects(task)
    _check_measured(task)
    return task


def _check_goal_values(lt: LiftedTask) -> None:
    """A fluent the goal reads that has no :init value and that no action assigns stays without
    a value (an increase of no value is none): the goal can never hold. Said here, at the goal,
    rather than as a search that finds no plan."""
    assigned = {e.fluent[1] for a in lt.actions for e in a.num_eff if e.op == "assign"}
    for c in lt.goal_num:
        for f in sorted(fluents_of(c.left) | fluents_of(c.right)):
            if f not in lt.init_values and f[0] not in assigned and f[0] != TOTAL_TIME:
                shown = fluent_text(f, lt.names.show)
                raise InputError(f"the goal reads {shown}, which has no :init value and which no action "
                                 f"assigns, so the goal can never hold: give it one in :init, e.g. "
                                 f"(= {shown} 0)", file=lt.problem_file, line=find_line(lt.problem_text, ":goal"))


def _better_directions(lt: LiftedTask) -> dict[str, int]:
    """Function -> +1 if a larger value can only help (every test has it alone on the large side
    of > or >=, no other fluent's effect and no metric reads it), -1 for the mirror case; absent:
    no direction (states must agree on it)."""
    sides: dict[str, set[int]] = {}
    unusable: set[str] = set()
    for c in [c for a in lt.actions for c in a.num_pre] + list(lt.goal_num):
        for side, sign in ((c.left, 1), (c.right, -1)):
            if c.op in ("<", "<="):
                sign = -sign
            if c.op == "=" or not (isinstance(side, tuple) and side[0] == "f"):
                unusable |= functions_of(side)
            else:
                sides.setdefault(side[1], set()).add(sign)
    for a in lt.actions:
        for e in a.num_eff:  # what an effect reads has no direction; a scaled fluent neither
            unusable |= functions_of(e.value) | ({e.fluent[1]} if e.op.startswith("scale") else set())
    if lt.metric is not None:
        unusable |= functions_of(lt.metric[1])
    return {f: s.pop() for f, s in sides.items() if len(s) == 1 and f not in unusable}


def _check_effects(task: SymbolicTask) -> None:
    """Every ground action's `on` effects have a geometric meaning (symbolic/effects.py)."""
    for a in task.actions:
        try:
            task.effect(a)
        except EffectError as exc:
            lt = task.lifted
            raise InputError(f"action {task.show(a.name)}: {exc}", file=lt.domain_file,
                             line=action_line(lt.domain_text, a.name)) from None


def _check_measured(task: SymbolicTask) -> None:
    """A measured fluent may be read only by the motion it measures: (trajectory-length p1 p2) in
    an action that moves something from p1 to p2."""
    for a in task.actions:
        if not a.geometric:
            continue
        m = task.effect(a)
        for f in a.geometric:
            if not isinstance(m, Motion) or f[1:] != (m.start, m.goal):
                lt, show = task.lifted, task.display
                if isinstance(m, Motion):
                    why = (f"this motion goes from {show(m.start)} to {show(m.goal)}: it may read "
                           f"({TRAJECTORY_LENGTH} {show(m.start)} {show(m.goal)}) only")
                else:
                    why = "this action is not a motion: only a motion may read the length of its own trajectory"
                raise InputError(f"{a.text(show)}: ({' '.join(show(x) for x in f)}) is the length of a "
                                 f"trajectory, and {why}", file=lt.domain_file,
                                 line=action_line(lt.domain_text, a.name))
