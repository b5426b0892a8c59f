"""Read PDDL2.1 domain and problem files with the `pddl` package, with located errors.

The parsers are built once per process, from LALR tables kept in a cache directory between
processes (building them costs ~170 ms a parser, loading them ~10 ms, reusing a parser ~3 ms). Syntax errors
carry the file and line. Names declared twice and undeclared types are checked on the text first
(constructs.py: at their own line, in file order); the package's other semantic errors carry the
file, and the line of the first occurrence of the name they mention when it can be found, with the
sets they print sorted (they would be in no order: PYTHONHASHSEED).
"""
from __future__ import annotations

import functools
import re
from pathlib import Path

import lark
from pddl.core import Domain, Problem

from .. import user_cache
from ..errors import InputError
from ..input_files import check_regular
from .constructs import check_domain, check_domain_declarations, check_problem, check_problem_declarations


def _lark(parser_cls):
    """The package's Lark parser for `parser_cls` (its grammar, start symbol and transformer),
    with Lark's own cache of the LALR tables in the user's cache directory (user_cache.py;
    building them costs ~170 ms a parser, loading them a few ms). Lark checks the file against
    the grammar and options, and rebuilds it when it cannot be read (absent, truncated, another
    version); one it cannot write is skipped. Both are silent: the cache is never an error."""
    from pddl.parser import GRAMMAR_FILE, PARSERS_DIRECTORY

    transformer = parser_cls.transformer_cls()  # one per parser, as the package's own classes do
    folder = user_cache.subdir()
    cache: str | bool = False
    if folder is not None:
        cache = str(folder / f"pddl-{parser_cls.start_symbol}-lark{lark.__version__}.cache")
    parser = lark.Lark(GRAMMAR_FILE.read_text(), parser="lalr", import_paths=[PARSERS_DIRECTORY],
                       start=parser_cls.start_symbol, transformer=transformer, cache=cache)
    return transformer, parser


def _parser(parser_cls):
    """`text -> AST` with the package's parser class's grammar and transformer (what an instance
    of the class does, with its Lark parser from `_lark`)."""
    _, parser = _lark(parser_cls)
    return parser.parse


@functools.cache
def _domain_parser():
    from pddl.parser.domain import DomainParser

    return _parser(DomainParser)


@functools.cache
def _problem_parser():
    from pddl.parser.problem import ProblemParser

    return _parser(ProblemParser)


def strip_comments(text: str) -> str:
    """Remove `;` comments, keeping line breaks so line numbers stay right."""
    return re.sub(r";[^\n]*", "", text)


def find_line(text: str, needle: str) -> int | None:
    """Line (1-based) of the first whole-word, case-insensitive occurrence of needle outside comments."""
    pattern = re.compile(r"(?<![\w\-?])" + re.escape(needle) + r"(?![\w\-])", re.IGNORECASE)
    stripped = strip_comments(text)
    m = pattern.search(stripped)
    return stripped.count("\n", 0, m.start()) + 1 if m else None


def _read(path: Path) -> str:
    check_regular(path, "PDDL file")
    try:
        return path.read_text()
    except FileNotFoundError:
        raise InputError("file not found", file=path) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read: {exc}", file=path) from None


class _SyntaxError(InputError):
    """The package could not read the text (not a semantic error)."""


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
        raise _SyntaxError(f"PDDL syntax error: {what}", file=path, line=line) from None
    except lark.exceptions.VisitError as exc:
        make_parser.cache_clear()
        message = _sorted_sets(str(exc.orig_exc))
        raise InputError(f"PDDL error: {message}", file=path, line=_line_of_message(text, message)) from None
    except Exception as exc:  # the pddl package raises plain exceptions for semantic errors
        make_parser.cache_clear()  # a failed parse leaves the parser "in an unexpected state"
        message = _sorted_sets(str(exc))
        clash = _name_clash(text, message)
        if clash is not None:
            raise InputError(clash[0], file=path, line=clash[1]) from None
        raise InputError(f"PDDL error: {message}", file=path, line=_line_of_message(text, message)) from None


def _name_clash(text: str, message: str) -> tuple[str, int | None] | None:
    """The package's "Term X has inconsistent type tags" when a variable ?x and a constant X meet
    in one action (it compares names without the '?' and case): what to do, at the variable's
    first line (None if the message is another one)."""
    m = re.match(r"Term (\S+) has inconsistent type tags: previous type tags \[(.*?)\], new type tags \[(.*?)\]",
                 message)
    if m is None:
        return None
    name, before, after = m[1], m[2].replace("'", ""), m[3].replace("'", "")
    line = next((i for i, t in enumerate(text.splitlines(), 1)
                 if re.search(rf"\?{re.escape(name)}(?![\w-])", t.split(";")[0], re.IGNORECASE)), None)
    why = (f"PDDL error: the name {name} is typed both {before} and {after} in one action: a variable "
           f"?{name.lower()} and the constant {name} count as one name for the PDDL parser (it compares "
           f"names without the '?' and ignores case); rename the variable")
    return why, line if line is not None else _line_of_message(text, message)


def _sorted_sets(message: str) -> str:
    """The package prints sets of names as they iterate ({'b', 'a'}): sorted, the message is the
    same every run."""
    def one(m: re.Match) -> str:
        return "{" + ", ".join(sorted(re.findall(r"'[^']*'", m.group()))) + "}"

    return re.sub(r"\{'[^']*'(?:, '[^']*')*\}", one, message)


def _line_of_message(text: str, message: str) -> int | None:
    """Best effort: the line of the first quoted, else the first named term of a semantic error
    message (after the token list the package may start it with)."""
    message = re.sub(r"^error while parsing tokens \[.*?\]: ", "", message)
    for name in re.findall(r"'([A-Za-z][\w\-]*)'", message):
        line = find_line(text, name)
        if line is not None:
            return line
    for name in re.findall(r"[A-Za-z][\w\-]*", message):
        if name.lower() in {"types", "type", "of", "term", "variable", "constant", "are", "not", "in",
                            "available", "error", "the", "is", "predicate", "object", "name"}:
            continue
        line = find_line(text, name)
        if line is not None:
            return line
    return find_line(text, ":requirements") if "requirement" in message.lower() else None


def _parse_supported(path: Path, text: str, make_parser, check, declarations):
    """Parse, then refuse the constructs the planner does not support at their own line
    (constructs.py). When the package fails, an unsupported construct is what to report: its error
    for one (a syntax or a requirement error) does not name it. Then the declarations (names
    declared twice, undeclared types), unless the text could not be read: the package's error for
    those (or its silence) does not say where they are."""
    try:
        ast = _parse(path, text, make_parser)
    except _SyntaxError:
        check(text, path)
        raise
    except InputError:
        check(text, path)
        declarations(text, path)
        raise
    check(text, path)
    declarations(text, path)
    return ast


_PARSED: dict[tuple[str, str], object] = {}  # (kind, text) -> AST of a text read without error
_MAX_PARSED = 16


def _parsed(kind: str, path: Path, text: str, make_parser, check, declarations):
    """The AST of a text, parsed once per process: the planner and the independent validator
    read the same files (the package's ASTs are not changed by their readers); a text that fails
    is parsed, and fails, every time."""
    ast = _PARSED.get((kind, text))
    if ast is None:
        ast = _parse_supported(path, text, make_parser, check, declarations)
        if len(_PARSED) >= _MAX_PARSED:
            _PARSED.clear()
        _PARSED[(kind, text)] = ast
    return ast


def parse_domain(path: str | Path) -> tuple[Domain, str]:
    """Parse a domain file; returns the AST and the text (kept for locating later errors)."""
    path = Path(path)
    text = _read(path)
    return _parsed("domain", path, text, _domain_parser, check_domain, check_domain_declarations), text


def parse_problem(path: str | Path) -> tuple[Problem, str]:
    path = Path(path)
    text = _read(path)
    return _parsed("problem", path, text, _problem_parser, check_problem, check_problem_declarations), text
