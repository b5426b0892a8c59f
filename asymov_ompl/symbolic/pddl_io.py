"""Read PDDL2.1 domain and problem files with the `pddl` package, with located errors.

The parsers are built once per process (building one costs ~170 ms, reusing it ~3 ms). Syntax errors
carry the file and line; semantic errors from the package carry the file, and the line of the first
occurrence of the name they mention when it can be found.
"""
from __future__ import annotations

import functools
import re
from pathlib import Path

import lark
from pddl.core import Domain, Problem

from ..errors import InputError
from .constructs import check_domain, check_problem


@functools.cache
def _domain_parser():
    from pddl.parser.domain import DomainParser

    return DomainParser()


@functools.cache
def _problem_parser():
    from pddl.parser.problem import ProblemParser

    return ProblemParser()


def strip_comments(text: str) -> str:
    """Remove `;` comments, keeping line breaks so line numbers stay right."""
    return re.sub(r";[^\n]*", "", text)


def find_line(text: str, needle: str) -> int | None:
    """Line (1-based) of the first whole-word, case-insensitive occurrence of needle outside comments."""
    pattern = re.compile(r"(?<![\w\-?])" + re.escape(needle) + r"(?![\w\-])", re.IGNORECASE)
    stripped = strip_comments(text)
    m = pattern.search(stripped)
    return stripped.count("\n", 0, m.start()) + 1 if m else None


def find_atom_line(text: str, parts: tuple[str, ...]) -> int | None:
    """Line (1-based) of the first `(pred arg ...)` written with these parts (case-insensitive,
    any spacing, outside comments); else the line of the predicate's first occurrence."""
    pattern = re.compile(r"\(\s*" + r"\s+".join(re.escape(p) for p in parts) + r"\s*\)", re.IGNORECASE)
    stripped = strip_comments(text)
    m = pattern.search(stripped)
    return stripped.count("\n", 0, m.start()) + 1 if m else find_line(text, parts[0])


def _read(path: Path) -> str:
    try:
        return path.read_text()
    except FileNotFoundError:
        raise InputError("file not found", file=path) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read: {exc}", file=path) from None


def _parse(path: Path, text: str, make_parser):
    try:
        return make_parser()(text)
    except lark.exceptions.UnexpectedInput as exc:
        make_parser.cache_clear()
        line = getattr(exc, "line", None)
        token = getattr(exc, "token", None)
        expected = sorted(getattr(exc, "expected", None) or getattr(exc, "allowed", None) or [])
        what = f"unexpected {str(token)!r}" if token is not None else "syntax error"
        if expected:
            what += " (expected " + ", ".join(expected[:6]) + ")"
        raise InputError(f"PDDL syntax error: {what}", file=path, line=line) from None
    except lark.exceptions.VisitError as exc:
        make_parser.cache_clear()
        orig = exc.orig_exc
        raise InputError(f"PDDL error: {orig}", file=path, line=_line_of_message(text, str(orig))) from None
    except Exception as exc:  # the pddl package raises plain exceptions for semantic errors
        make_parser.cache_clear()  # a failed parse leaves the parser "in an unexpected state"
        raise InputError(f"PDDL error: {exc}", file=path, line=_line_of_message(text, str(exc))) from None


def _line_of_message(text: str, message: str) -> int | None:
    """Best effort: the line of the first quoted or named term in a semantic error message."""
    for name in re.findall(r"[A-Za-z][\w\-]*", message):
        if name.lower() in {"types", "type", "of", "term", "variable", "constant", "are", "not", "in",
                            "available", "error", "the", "is", "predicate", "object", "name"}:
            continue
        line = find_line(text, name)
        if line is not None:
            return line
    return None


def _parse_supported(path: Path, text: str, make_parser, check):
    """Parse, then refuse the constructs the planner does not support at their own line
    (constructs.py). When the package fails, an unsupported construct is what to report: its error
    for one (a syntax or a requirement error) does not name it."""
    try:
        ast = _parse(path, text, make_parser)
    except InputError as exc:
        failed = exc
    else:
        check(text, path)
        return ast
    check(text, path)
    raise failed


def parse_domain(path: str | Path) -> tuple[Domain, str]:
    """Parse a domain file; returns the AST and the text (kept for locating later errors)."""
    path = Path(path)
    text = _read(path)
    return _parse_supported(path, text, _domain_parser, check_domain), text


def parse_problem(path: str | Path) -> tuple[Problem, str]:
    path = Path(path)
    text = _read(path)
    return _parse_supported(path, text, _problem_parser, check_problem), text
