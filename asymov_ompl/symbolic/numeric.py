"""PDDL2.1 numeric expressions: exact values, evaluation, substitution, PDDL text.

The rule for numbers (no float noise): every value is an exact rational (`fractions.Fraction`),
read from the decimal text the user wrote (`0.1` is 1/10, not the nearest binary float), and the
arithmetic of `+ - * /` and of the effects is exact; so two states with equal atoms and equal values
are the same state, whatever order the effects happened in. A quantity measured in geometry (a
trajectory length) enters as `quantize(x)`: rounded to QUANTUM (1e-6) first.

An expression is a Fraction, a fluent term `("f", name, args)` (args may be ?variables before
grounding), or `(op, operand, ...)` with op in `+ - * /` and `neg`.
"""
from __future__ import annotations

import math
from fractions import Fraction
from typing import Mapping, Union

Fluent = tuple[str, ...]  # (function, arg, ...), lower case
Expr = Union[Fraction, tuple]
COMPARISONS = ("<", "<=", "=", ">=", ">")
ASSIGNMENTS = ("assign", "increase", "decrease", "scale-up", "scale-down")
QUANTUM = Fraction(1, 10**6)


class NumericError(ValueError):
    """An expression that has no value: an undefined fluent, a division by zero."""


def exact(value) -> Fraction:
    """The exact rational of a number as written: floats through their shortest decimal text."""
    if isinstance(value, Fraction):
        return value
    if isinstance(value, float):
        return Fraction(repr(value))
    return Fraction(value)


def quantize(x: float) -> Fraction:
    """A measured quantity as a state value: rounded to QUANTUM, then exact."""
    return Fraction(round(x / float(QUANTUM))) * QUANTUM


def quantize_down(x: float) -> Fraction:
    """A measured lower bound as a value: rounded down to QUANTUM, so that it stays one."""
    return Fraction(math.floor(x / float(QUANTUM))) * QUANTUM


def fluents_of(expr: Expr) -> set[Fluent]:
    if isinstance(expr, Fraction):
        return set()
    if expr[0] == "f":
        return {(expr[1],) + tuple(expr[2])}
    out = set()
    for e in expr[1:]:
        out |= fluents_of(e)
    return out


def functions_of(expr: Expr) -> set[str]:
    return {f[0] for f in fluents_of(expr)}


def replace_functions(expr: Expr, names, value: Fraction) -> Expr:
    """The expression with every term of the functions `names` replaced by `value`."""
    if isinstance(expr, Fraction):
        return expr
    if expr[0] == "f":
        return value if expr[1] in names else expr
    return (expr[0],) + tuple(replace_functions(e, names, value) for e in expr[1:])


def substitute(expr: Expr, binding: Mapping[str, str]) -> Expr:
    """The expression with its ?variables replaced."""
    if isinstance(expr, Fraction):
        return expr
    if expr[0] == "f":
        return ("f", expr[1], tuple(binding.get(a, a) for a in expr[2]))
    return (expr[0],) + tuple(substitute(e, binding) for e in expr[1:])


def fold(expr: Expr, known: Mapping[Fluent, Fraction], keep: set[str]) -> Expr:
    """Replace the fluents of functions not in `keep` (the static ones) by their values, and
    compute what is constant. NumericError if a static fluent has no value (PDDL: the action or
    condition using it never applies)."""
    if isinstance(expr, Fraction):
        return expr
    if expr[0] == "f":
        if expr[1] in keep:
            return expr
        key = (expr[1],) + tuple(expr[2])
        if key not in known:
            raise NumericError(f"({' '.join(key)}) has no value")
        return known[key]
    parts = tuple(fold(e, known, keep) for e in expr[1:])
    if all(isinstance(p, Fraction) for p in parts):
        return _compute(expr[0], parts)
    return (expr[0],) + parts


def evaluate(expr: Expr, values: Mapping[Fluent, Fraction]) -> Fraction:
    """The value of a ground expression; NumericError if a fluent is undefined or a divisor 0."""
    if isinstance(expr, Fraction):
        return expr
    if expr[0] == "f":
        key = (expr[1],) + tuple(expr[2])
        try:
            return values[key]
        except KeyError:
            raise NumericError(f"({' '.join(key)}) has no value") from None
    return _compute(expr[0], tuple(evaluate(e, values) for e in expr[1:]))


def _compute(op: str, xs: tuple[Fraction, ...]) -> Fraction:
    if op == "neg":
        return -xs[0]
    if op == "+":
        return sum(xs, Fraction(0))
    if op == "*":
        out = Fraction(1)
        for x in xs:
            out *= x
        return out
    if op == "-":
        return xs[0] - sum(xs[1:], Fraction(0)) if len(xs) > 1 else -xs[0]
    if op == "/":
        out = xs[0]
        for x in xs[1:]:
            if x == 0:
                raise NumericError("division by zero")
            out /= x
        return out
    raise ValueError(f"unknown numeric operator {op!r}")


def compare(op: str, a: Fraction, b: Fraction) -> bool:
    return {"<": a < b, "<=": a <= b, "=": a == b, ">=": a >= b, ">": a > b}[op]


def update(op: str, old: Fraction | None, value: Fraction) -> Fraction:
    """The new value of a fluent under an effect; NumericError if it reads an undefined one."""
    if op == "assign":
        return value
    if old is None:
        raise NumericError(f"{op} of a fluent that has no value")
    if op == "increase":
        return old + value
    if op == "decrease":
        return old - value
    if op == "scale-up":
        return old * value
    if op == "scale-down":
        if value == 0:
            raise NumericError("scale-down by zero")
        return old / value
    raise ValueError(f"unknown numeric effect {op!r}")


def number_text(x: Fraction) -> str:
    """A decimal for PDDL: exact when the value has a finite decimal expansion, else 12 digits."""
    d = x.denominator
    while d % 2 == 0:
        d //= 2
    while d % 5 == 0:
        d //= 5
    if d == 1:
        digits = 0
        while (x * 10**digits).denominator != 1:
            digits += 1
        if digits == 0:
            return str(x.numerator)
        n = abs(x.numerator) * 10**digits // x.denominator
        whole, frac = divmod(n, 10**digits)
        return f"{'-' if x < 0 else ''}{whole}.{frac:0{digits}d}"
    return f"{float(x):.12g}"


def fluent_text(f: Fluent, show=lambda n: n) -> str:
    return "(" + " ".join(show(x) for x in f) + ")"


def expr_text(expr: Expr, show=lambda n: n) -> str:
    """PDDL prefix notation."""
    if isinstance(expr, Fraction):
        return number_text(expr)
    if expr[0] == "f":
        return fluent_text((expr[1],) + tuple(expr[2]), show)
    if expr[0] == "neg":
        return f"(- {expr_text(expr[1], show)})"
    return "(" + " ".join([expr[0]] + [expr_text(e, show) for e in expr[1:]]) + ")"
