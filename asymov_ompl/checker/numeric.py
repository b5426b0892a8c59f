"""The validator's own numeric replay (PDDL 2.1 level 2), written from the standard, not from the
planner's code: the values of every function along the plan, numeric preconditions, effects and
goals, and the values a plan document reports.

Values are exact rationals (the lifted task reads numbers as written, `0.1` is 1/10); an
expression that reads a function without a value, or divides by zero, makes the condition (or the
action) fail, as in PDDL 2.1.
"""
from __future__ import annotations

import math
from fractions import Fraction

from ..symbolic.schema import ActionSchema, Comparison, LiftedTask, TOTAL_TIME

REPORT_TOLERANCE = 1e-9  # relative: a reported value is a JSON float
# docs/pddl-vocabulary.md: (trajectory-length from to), read by the motion from `from` to `to`, is
# the xy length of that step's path (metres; an arm's: its joint-space length) rounded to 1e-6
TRAJECTORY_LENGTH = "trajectory-length"
MICROMETRE = Fraction(1, 10**6)


class Undefined(Exception):
    pass


class NumericState:
    """Every function's value (static and changing), replayed action by action."""

    def __init__(self, lifted: LiftedTask, show_name=None):
        self.lifted = lifted
        self.show_name = show_name or lifted.names.show  # how a plan document spells a name
        self.values: dict[tuple[str, ...], Fraction] = dict(lifted.init_values)
        self.steps = 0
        self.measured: dict[tuple[str, ...], Fraction] = {}  # this step's trajectory length

    def measure(self, start: str | None = None, goal: str | None = None, motion=None, joints: bool = False) -> None:
        """The current step's measured values: its path's length, if it moves from start to goal
        (`joints`: an arm's, the joint-space length)."""
        self.measured = {}
        if start is None or not isinstance(motion, dict) or TRAJECTORY_LENGTH not in self.lifted.functions:
            return
        try:
            pts = [tuple(float(v) for v in (q if joints else q[:2])) for q in motion["path"]]
        except (KeyError, TypeError, ValueError, IndexError):
            return  # the geometric replay reports the malformed path
        length = sum(math.dist(a, b) for a, b in zip(pts, pts[1:]))
        if not math.isfinite(length):
            return  # the geometric replay reports the path
        self.measured[(TRAJECTORY_LENGTH, start, goal)] = Fraction(round(length * 10**6)) * MICROMETRE

    # --- expressions -------------------------------------------------------------------------
    def value(self, expr, binding: dict[str, str]) -> Fraction:
        if isinstance(expr, Fraction):
            return expr
        head = expr[0]
        if head == "f":
            key = (expr[1],) + tuple(binding.get(a, a) for a in expr[2])
            if key == (TOTAL_TIME,):
                return Fraction(self.steps)
            if key[0] == TRAJECTORY_LENGTH and key not in self.values:
                if key not in self.measured:
                    raise Undefined(f"{self.show(key)} is measured only in the motion from "
                                    f"{self.show_name(key[1])} to {self.show_name(key[2])}")
                return self.measured[key]
            if key not in self.values:
                raise Undefined(self.show(key) + " has no value")
            return self.values[key]
        xs = [self.value(e, binding) for e in expr[1:]]
        if head == "neg":
            return -xs[0]
        if head == "+":
            return sum(xs, Fraction(0))
        if head == "-":
            return xs[0] - sum(xs[1:], Fraction(0)) if len(xs) > 1 else -xs[0]
        if head == "*":
            return math.prod(xs, start=Fraction(1))
        if head == "/":
            out = xs[0]
            for x in xs[1:]:
                if x == 0:
                    raise Undefined("division by zero")
                out = out / x
            return out
        raise ValueError(f"unknown numeric operator {head!r}")

    def show(self, key: tuple[str, ...]) -> str:
        return "(" + " ".join(self.show_name(k) for k in key) + ")"

    def holds(self, c: Comparison, binding: dict[str, str]) -> tuple[bool, str]:
        """Whether the comparison holds, and a message saying the values it compared."""
        try:
            a, b = self.value(c.left, binding), self.value(c.right, binding)
        except Undefined as e:
            return False, str(e)
        ok = {"<": a < b, "<=": a <= b, "=": a == b, ">=": a >= b, ">": a > b}[c.op]
        return ok, f"{_fmt(a)} {c.op} {_fmt(b)}"

    # --- actions -------------------------------------------------------------------------------
    def text(self, expr, binding: dict[str, str]) -> str:
        if isinstance(expr, Fraction):
            return _fmt(expr)
        if expr[0] == "f":
            return self.show((expr[1],) + tuple(binding.get(a, a) for a in expr[2]))
        op = "-" if expr[0] == "neg" else expr[0]
        return "(" + " ".join([op] + [self.text(e, binding) for e in expr[1:]]) + ")"

    def comparison_text(self, c: Comparison, binding: dict[str, str]) -> str:
        return f"({c.op} {self.text(c.left, binding)} {self.text(c.right, binding)})"

    def failed_precondition(self, schema: ActionSchema, binding: dict[str, str]) -> str | None:
        for c in schema.num_pre:
            ok, why = self.holds(c, binding)
            if not ok:
                return f"numeric precondition {self.comparison_text(c, binding)} is false ({why})"
        return None

    def apply(self, schema: ActionSchema, binding: dict[str, str]) -> str | None:
        """Apply the numeric effects (every right-hand side reads the values before the action);
        a message if one cannot be computed."""
        new = {}
        try:
            for e in schema.num_eff:
                key = (e.fluent[1],) + tuple(binding.get(a, a) for a in e.fluent[2])
                rhs = self.value(e.value, binding)
                old = new.get(key, self.values.get(key))
                if e.op == "assign":
                    new[key] = rhs
                    continue
                if old is None:
                    raise Undefined(f"{e.op} of {self.show(key)}, which has no value")
                if e.op == "increase":
                    new[key] = old + rhs
                elif e.op == "decrease":
                    new[key] = old - rhs
                elif e.op == "scale-up":
                    new[key] = old * rhs
                elif e.op == "scale-down":
                    if rhs == 0:
                        raise Undefined("scale-down by zero")
                    new[key] = old / rhs
        except Undefined as e:
            return str(e)
        self.values.update(new)
        self.steps += 1
        return None

    def wrong_metric(self, reported) -> str | None:
        """A message if the plan's reported metric value is not the replay's."""
        try:
            mine = self.value(self.lifted.metric[1], {})
        except Undefined as e:
            return f"the plan reports the metric = {reported}, but it has no value: {e}"
        return None if _close(mine, reported) else f"the plan reports the metric = {reported}, the replay gives {_fmt(mine)}"

    def failed_goal(self) -> str | None:
        for c in self.lifted.goal_num:
            ok, why = self.holds(c, {})
            if not ok:
                return f"numeric goal {self.comparison_text(c, {})} is false ({why})"
        return None

    def wrong_report(self, reported) -> str | None:
        """The first value a plan step reports that the replay does not give."""
        if not isinstance(reported, dict):
            return "'values' must be a mapping of function terms to numbers"
        mine = {self.show(k): v for k, v in self.values.items()}
        for name, v in sorted(reported.items()):
            if name not in mine:
                return f"the plan reports {name} = {v}, which has no value in the replay"
            if not _close(mine[name], v):
                return f"the plan reports {name} = {v}, the replay gives {_fmt(mine[name])}"
        return None


def _close(mine: Fraction, v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) \
        and abs(float(mine) - v) <= REPORT_TOLERANCE * max(1.0, abs(v))


def _fmt(x: Fraction) -> str:
    return str(x.numerator) if x.denominator == 1 else f"{float(x):.9g}"
