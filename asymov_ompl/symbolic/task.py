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

from .effects import classify
from .grounding import GroundAction, fluent_functions, ground
from .numeric import Fluent, NumericError, compare, evaluate, expr_text, fluent_text, number_text
from .pddl_io import find_line, parse_domain, parse_problem
from .schema import TOTAL_TIME, Atom, Comparison, LiftedTask, Literal, NumericEffect, check_types, lift
from .state import SymbolicState
from .vocabulary import Vocabulary, derive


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
        self._effects: dict = {}
        self._by_key = {(a.name, a.args): a for a in self.actions}
        self._by_pre: dict[Atom, list[GroundAction]] = defaultdict(list)
        self._no_pre: list[GroundAction] = []
        for a in self.actions:
            if a.pre:
                self._by_pre[min(a.pre)].append(a)
            else:
                self._no_pre.append(a)

    @property
    def numeric(self) -> bool:
        return self.lifted.numeric

    def applicable(self, state: SymbolicState) -> list[GroundAction]:
        out = [a for a in self._no_pre if a.applicable(state)]
        for atom in state.atoms:
            out += [a for a in self._by_pre.get(atom, ()) if a.applicable(state)]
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

    def action(self, name: str, args: tuple[str, ...]) -> GroundAction | None:
        return self._by_key.get((name.lower(), tuple(a.lower() for a in args)))

    # --- PDDL text for the task planners -------------------------------------------------------
    def domain_text(self, constraints: dict[str, list[str]] | None = None, predicates: tuple[str, ...] = ()) -> str:
        """The domain as PDDL; `constraints` adds preconditions (PDDL text) to named actions and
        `predicates` declares the predicates they use.

        The search uses this to hand geometric knowledge to the task planner (oracle/knowledge.py).
        """
        if not constraints and not predicates:
            return self.lifted.domain_text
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
        if lt.functions:
            lines.append("  (:functions")
            for f, params in sorted(lt.functions.items()):
                lines.append(f"    ({f} {' '.join(f'{v} - {t}' for v, t in params)})")
            lines.append("  )")
        for a in lt.actions:
            pre = [_lit(l) for l in a.pre] + [_comparison(c) for c in a.num_pre] + list(constraints.get(a.name, []))
            eff = [_lit(l) for l in a.add] + [_lit(l) for l in a.delete] + [_numeric_effect(e) for e in a.num_eff]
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


def _comparison(c: Comparison) -> str:
    return f"({c.op} {expr_text(c.left)} {expr_text(c.right)})"


def _numeric_effect(e: NumericEffect) -> str:
    return f"({e.op} {expr_text(e.fluent)} {expr_text(e.value)})"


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
    actions, static = ground(lifted, init_all)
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
                         file=problem_file, line=find_line(ptext, g[0]))
    goal_pos = frozenset(g for g in goal_pos if g not in static)
    return SymbolicTask(lifted, vocab, actions, static, fluent, goal_pos, goal_neg, static_values)
