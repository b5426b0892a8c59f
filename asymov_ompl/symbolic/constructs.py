"""Refuse the PDDL constructs the planner does not support, at the line where each is written.

Why this module exists: the `pddl` package's AST has no positions, keeps actions in a set (their
order changes with PYTHONHASHSEED), and either rejects these constructs with a syntax or
requirement error that does not name them, or accepts them and lets them be silently dropped
later. So the text is read again here as plain s-expressions that remember their line, and walked
in file order: the FIRST unsupported construct is reported, the same way every run.

Supported (docs/pddl-vocabulary.md): typed STRIPS with negative literals and equality, conjunctive
preconditions, effects and goals, PDDL2.1 numeric comparisons and effects, :metric.

The same reading serves two more purposes: the declarations (a name declared twice, a type used
and not declared: `check_domain_declarations`, `check_problem_declarations`, `check_object_types`),
refused at the second declaration's line; and the lines of atoms (`atom_lines`), so that an error
found later on the AST (schema.py: an arity, an undeclared variable) names the atom's own line.
"""
from __future__ import annotations

import difflib
import functools
import re
from pathlib import Path

from ..errors import InputError

COMPARISONS = {"<", "<=", "=", ">=", ">"}
ASSIGNMENTS = {"assign", "increase", "decrease", "scale-up", "scale-down"}
OPERATORS = {"+", "-", "*", "/"}
_NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)$")

SPLIT = "split the action into one action per case"
DURATIVE = "write it as an :action (the plan is sequential): conditions in :precondition, effects in :effect"
# head of a formula -> (what it is, what to do instead), wherever a condition or an effect stands
FORMULAS = {
    "or": ("disjunctions (or)", SPLIT),
    "imply": ("implications (imply)", SPLIT),
    "exists": ("existential quantifiers (exists)", "make the variable a parameter of the action"),
    "forall": ("universal quantifiers (forall)", "list the formula for each object"),
    "when": ("conditional effects (when)", SPLIT + ", with its condition in the precondition"),
    "oneof": ("non-deterministic effects (oneof)", None),
    "preference": ("preferences (preference, PDDL3)", "drop them or make them hard goals"),
}
GOAL_HINTS = {  # where FORMULAS' hints do not fit a goal
    "or": "add one action per alternative adding a new atom, and make that atom the goal",
    "imply": "add one action per case adding a new atom, and make that atom the goal",
    "exists": "name the object",
}
DOMAIN_SECTIONS = {
    ":durative-action": ("durative actions (PDDL2.1 temporal planning)", DURATIVE),
    ":derived": ("derived predicates", "update the predicate in the effects of the actions"),
    ":constraints": ("state-trajectory constraints (:constraints, PDDL3)", "encode them in the actions"),
    ":process": ("processes (PDDL+)", None),
    ":event": ("events (PDDL+)", None),
    ":axiom": ("axioms (PDDL1.2)", "update the predicate in the effects of the actions"),
    ":timeless": ("timeless facts (:timeless, PDDL1.2)", "write the facts in the problem's :init"),
    ":safety": ("safety constraints (:safety, PDDL1.2)", None),
}
NAMED = (":durative-action", ":derived", ":process", ":event")  # reported with the name they define
PROBLEM_SECTIONS = {
    ":constraints": ("state-trajectory constraints (:constraints, PDDL3)", "encode them in the actions"),
    ":length": ("plan length bounds (:length, PDDL1.2)", None),
}


class Word(str):
    """A token of the text, with its line."""

    line: int


class Group(list):
    """A parenthesised list, with the line of its `(`."""

    line: int

    @property
    def head(self) -> str | None:
        return self[0].lower() if self and isinstance(self[0], Word) else None


class Unreadable(Exception):
    """Unbalanced parentheses: left to the PDDL parser to report."""


MAX_DEPTH = 64  # parentheses deep; real domains stay under 15, and the readers recurse


class TooDeep(Exception):
    def __init__(self, line: int):
        self.line = line


def read(text: str) -> list:
    """The top-level s-expressions of a PDDL text (`;` comments removed)."""
    stack = [Group()]
    line = 1
    for m in re.finditer(r"\(|\)|[^\s()]+|\n", re.sub(r";[^\n]*", "", text)):
        tok = m.group()
        if tok == "\n":
            line += 1
        elif tok == "(":
            g = Group()
            g.line = line
            stack[-1].append(g)
            stack.append(g)
            if len(stack) > MAX_DEPTH + 1:
                raise TooDeep(line)
        elif tok == ")":
            if len(stack) == 1:
                raise Unreadable
            stack.pop()
        else:
            w = Word(tok)
            w.line = line
            stack[-1].append(w)
    if len(stack) != 1:
        raise Unreadable
    return stack[0]


def check_domain(text: str, path: str | Path) -> None:
    """Raise an InputError at the first construct of the domain the planner does not support."""
    _check(text, path, _domain)


def check_problem(text: str, path: str | Path) -> None:
    """Raise an InputError at the first construct of the problem the planner does not support."""
    _check(text, path, _problem)


class _Located(Exception):
    """A message and the line it is about."""

    def __init__(self, message: str, line: int):
        super().__init__(message)
        self.line = line


class _Refused(_Located):
    def __init__(self, where: str, what: str, hint: str | None, line: int):
        verb = "is" if what.split()[0] in ("a", "an", "the") else "are"
        super().__init__(f"{where}: {what} {verb} not supported" + (f"; {hint}" if hint else ""), line)


@functools.lru_cache(maxsize=4)
def _read_once(text: str) -> list:
    """`read`, once per text: the checks and the locating of errors (schema.py) read it again."""
    return read(text)


def _check(text: str, path, walk) -> None:
    try:
        tree = _read_once(text)
    except Unreadable:
        return
    except TooDeep as t:
        raise InputError(f"parentheses nested deeper than {MAX_DEPTH} levels (no PDDL construct the planner "
                         f"supports needs that many)", file=path, line=t.line) from None
    try:
        for top in tree:
            if isinstance(top, Group) and top.head == "define":
                walk(top)
    except _Located as r:
        raise InputError(str(r), file=path, line=r.line) from None


def _refuse(where: str, what: str, hint: str | None, at) -> None:
    raise _Refused(where, what, hint, at.line)


def _domain(define: Group) -> None:
    for section in define[2:]:
        if not isinstance(section, Group):
            continue
        head = section.head
        if head in DOMAIN_SECTIONS:
            name = section[1] if len(section) > 1 and head in NAMED else None
            name = name if isinstance(name, Word) else f"({name.head} ...)" if isinstance(name, Group) else None
            _refuse(f"{section[0]} {name}" if name else "domain", *DOMAIN_SECTIONS[head], section)
        if head in (":types", ":constants", ":predicates"):
            _typed(section, head)
        elif head == ":functions":
            _functions(section)
        elif head == ":action":
            _action(section)


def _action(action: Group) -> None:
    name = str(action[1]) if len(action) > 1 and isinstance(action[1], Word) else "?"
    where = f"action {name}"
    items = action[2:]
    for i, key in enumerate(items):
        value = items[i + 1] if i + 1 < len(items) else None
        if not isinstance(key, Word):
            continue
        k = key.lower()
        if k == ":parameters" and isinstance(value, Group):
            _typed(value, where + " parameters")
        elif k == ":precondition" and isinstance(value, Group):
            _condition(value, where + " precondition")
        elif k == ":effect" and isinstance(value, Group):
            _effect(value, where + " effect")
        elif k in (":duration", ":condition"):
            _refuse(where, f"the {key} of durative actions", DURATIVE, key)


def _typed(group: Group, where: str) -> None:
    """Typed lists (anywhere inside, e.g. the parameters of predicates): no `either`."""
    for x in group:
        if isinstance(x, Group):
            if x.head == "either":
                _refuse(where, "(either ...) types", "declare a common supertype and use it", x)
            _typed(x, where)


def _functions(section: Group) -> None:
    _typed(section, ":functions")
    items = section[1:]
    for i, x in enumerate(items):
        if x == "-" and i + 1 < len(items):
            t = items[i + 1]
            if isinstance(t, Group) or t.lower() != "number":
                _refuse(":functions", f"functions of type {t if isinstance(t, Word) else '(...)'} "
                                      "(object fluents)", "functions are numeric: '- number'", t)


def _numeric(g) -> bool:
    """Whether an operand of `=` is numeric: a function term or a number (a bare name is a term)."""
    return isinstance(g, Group) or bool(_NUMBER.match(g))


def _timed(g: Group) -> bool:
    return len(g) >= 3 and isinstance(g[2], Group) and (
        (g.head == "at" and isinstance(g[1], Word) and g[1].lower() in ("start", "end"))
        or (g.head == "over" and isinstance(g[1], Word) and g[1].lower() == "all"))


def _conjunction(g: Group, where: str, visit) -> bool:
    """Visit the parts of an `(and ...)` (an empty `()` has none); whether `g` was one."""
    if g and g.head != "and":
        return False
    for x in g[1:]:
        if isinstance(x, Group):
            visit(x, where)
    return True


def _condition(g: Group, where: str) -> None:
    """A precondition or a goal: a conjunction of literals and numeric comparisons."""
    if _conjunction(g, where, _condition):
        return
    head = g.head
    if head == "not":
        inner = g[1] if len(g) > 1 else None
        if isinstance(inner, Group):
            ih = inner.head
            if ih == "=" and any(_numeric(x) for x in inner[1:]):
                _refuse(where, "a negated numeric equality (not (= ...))",
                        "write two actions, one with (< ...) and one with (> ...)", g)
            if ih == "and":
                _refuse(where, "a negated conjunction (not (and ...))",
                        "it is a disjunction: split the action into one action per negated literal", g)
            if ih == "not":
                _refuse(where, "a double negation (not (not ...))", "write the literal", g)
            if ih in FORMULAS or ih in ASSIGNMENTS or _timed(inner):
                _refuse(where, f"a negated ({ih} ...)", "only a literal or a comparison can be negated", g)
            _condition(inner, where)
        return
    _formula(g, where, "condition")
    if head in ASSIGNMENTS:
        _refuse(where, f"a numeric effect ({head} ...)",
                "move it to :effect" if "precondition" in where else None, g)
    if head in COMPARISONS and (head != "=" or any(_numeric(x) for x in g[1:])):
        for x in g[1:]:
            _expression(x, where)
        return
    _atom(g, where)


def _effect(g: Group, where: str) -> None:
    """An effect: a conjunction of literals and numeric effects."""
    if _conjunction(g, where, _effect):
        return
    head = g.head
    if head == "not":
        inner = g[1] if len(g) > 1 else None
        if isinstance(inner, Group):
            if inner.head in COMPARISONS or inner.head in ("and", "not") or inner.head in FORMULAS \
                    or inner.head in ASSIGNMENTS:
                _refuse(where, f"a negated ({inner.head} ...)", "only an atom can be deleted", g)
            _atom(inner, where)
        return
    _formula(g, where, "effect")
    if head in ASSIGNMENTS:
        if len(g) > 1 and isinstance(g[1], Group):
            _atom(g[1], where)
        for x in g[2:]:
            _expression(x, where)
        return
    if head in COMPARISONS:
        if head == "=" and any(_numeric(x) for x in g[1:]):
            _refuse(where, "a comparison (= ...)",
                    "to set a value write (assign (f ...) value), to test it move it to :precondition", g)
        what = "an equality" if head == "=" else "a comparison"
        _refuse(where, f"{what} ({head} ...)", "move it to :precondition", g)
    _atom(g, where)


def _formula(g: Group, where: str, kind: str) -> None:
    """The connectives and quantifiers refused wherever they stand."""
    if g.head in FORMULAS:
        what, hint = FORMULAS[g.head]
        _refuse(where, what, GOAL_HINTS.get(g.head, hint) if where == "goal" else hint, g)
    if _timed(g):
        what = "timed conditions" if kind == "condition" else "timed effects"
        _refuse(where, f"{what} ({g[0]} {g[1]} ...) of durative actions", DURATIVE, g)


def _atom(g: Group, where: str) -> None:
    for x in g[1:]:
        if isinstance(x, Group):
            _refuse(where, f"a function term as an argument of ({g[0]} ...)", "arguments are objects or variables",
                    x)


def _expression(x, where: str) -> None:
    """A numeric expression: numbers, function terms `(f ?x c)`, `+ - * /`."""
    if isinstance(x, Word):
        if x.lower() == "#t":
            _refuse(where, "the continuous time #t (PDDL+)", None, x)
        if x.lower() == "?duration":
            _refuse(where, "the ?duration of durative actions", DURATIVE, x)
        return
    head = x.head
    if head in OPERATORS:
        for y in x[1:]:
            _expression(y, where)
    elif head == "is-violated":
        _refuse(where, "preferences (is-violated, PDDL3)", None, x)
    elif head is None or not head[0].isalpha():
        _refuse(where, f"the numeric operator {head or '(...)'}", "use + - * /", x)
    else:
        _atom(x, where)


def _problem(define: Group) -> None:
    for section in define[2:]:
        if not isinstance(section, Group):
            continue
        head = section.head
        if head in PROBLEM_SECTIONS:
            _refuse("problem", *PROBLEM_SECTIONS[head], section)
        if head == ":objects":
            _typed(section, ":objects")
        elif head == ":init":
            for fact in section[1:]:
                if isinstance(fact, Group):
                    _fact(fact)
        elif head == ":goal":
            for g in section[1:]:
                if isinstance(g, Group):
                    _condition(g, "goal")
        elif head == ":metric":
            for x in section[2:]:
                _expression(x, ":metric")


def _fact(g: Group) -> None:
    """A fact of :init: a ground atom, or `(= (f ...) number)`."""
    head = g.head
    if head == "at" and len(g) >= 3 and isinstance(g[1], Word) and _NUMBER.match(g[1]):
        _refuse(":init", "timed initial literals (at NUMBER ...)", "list only what holds at the start", g)
    if head == "not":
        _refuse(":init", "negative facts (not ...)", "leave the fact out: what :init does not list is false", g)
    if head == "=":
        if len(g) == 3 and isinstance(g[2], Word) and not _NUMBER.match(g[2]):
            _refuse(":init", f"object-valued functions (= ... {g[2]})", "functions take numbers", g)
        if len(g) == 3 and isinstance(g[2], Group):
            _refuse(":init", "computed values (= (f ...) (...))", "write the number", g[2])
        if len(g) == 3 and isinstance(g[1], Group):
            _atom(g[1], ":init")
        return
    if head in FORMULAS or head == "and" or head in COMPARISONS or head in ASSIGNMENTS:
        _refuse(":init", f"({head} ...) facts", "list ground atoms and (= (function ...) number)", g)
    _atom(g, ":init")


# --- declarations: names declared twice, types not declared ------------------------------------
# The package keeps actions, predicates and objects in sets: an action or a predicate declared
# twice is kept twice (which one counts then depends on PYTHONHASHSEED), a name declared twice in
# a typed list is refused with the package's token list, and no error says where. Checked here on
# the text, in file order, at the line of the second declaration (PDDL names ignore case).


def check_domain_declarations(text: str, path: str | Path) -> None:
    """Raise an InputError at the first name the domain declares twice, or the first type it uses
    without declaring it."""
    _check(text, path, _domain_declarations)


def check_problem_declarations(text: str, path: str | Path) -> None:
    """Raise an InputError at the first object the problem declares twice."""
    _check(text, path, _problem_declarations)


def check_object_types(text: str, path: str | Path, types: set[str]) -> None:
    """Raise an InputError at the first object of a type not in `types` (the domain's, lower case:
    the package reads a problem without its domain, so it does not check them)."""

    def walk(define: Group) -> None:
        for s in define[2:]:
            if isinstance(s, Group) and s.head == ":objects":
                items = typed_list(s[1:])
                for _, t in items:
                    if t is not None and t.lower() not in types:
                        names = ", ".join(n for n, u in items if u is t)
                        raise _Located(f":objects: unknown type '{t}' (of {names}){_suggest(t, types)}", t.line)

    _check(text, path, walk)


def typed_list(items) -> list[tuple[Word, Word | None]]:
    """The (name, type) pairs of a typed list `a b - t c`: the type's Word (with its line), or None
    where there is none or it is an (either ...)."""
    out: list[tuple[Word, Word | None]] = []
    pending: list[Word] = []
    i = 0
    while i < len(items):
        x = items[i]
        if isinstance(x, Word) and x == "-":
            t = items[i + 1] if i + 1 < len(items) else None
            out += [(n, t if isinstance(t, Word) else None) for n in pending]
            pending = []
            i += 2
            continue
        if isinstance(x, Word):
            pending.append(x)
        i += 1
    return out + [(n, None) for n in pending]


def _again(first: Word, name: Word) -> str:
    """Where `first` was declared, seen from `name`'s declaration."""
    where = "this line" if first.line == name.line else f"line {first.line}"
    return where if first == name else f"{where} as '{first}': PDDL names ignore case"


def _twice(first: Word, name: Word) -> str:
    """`(first on line 8)`, for a name declared twice."""
    return "(both on this line)" if first.line == name.line and first == name else f"(first on {_again(first, name)})"


def _once(seen: dict[str, Word], name: Word, message) -> None:
    """Remember `name`; when it was seen before, raise `message(first)` at this line."""
    first = seen.setdefault(name.lower(), name)
    if first is not name:
        raise _Located(message(first), name.line)


def _unique(items, where: str) -> None:
    seen: dict[str, Word] = {}
    for name, _ in items:
        _once(seen, name, lambda first, n=name: f"{where}: duplicate name '{n}' in typed list (already declared "
                                                f"on {_again(first, n)})")


def _suggest(t: str, types) -> str:
    close = difflib.get_close_matches(t.lower(), sorted(types), n=1)
    return f"; did you mean '{close[0]}'?" if close else f" ({', '.join(sorted(types))})"


def _known(items, types: set[str], where: str, kind: str) -> None:
    """Every type of a typed list is declared (the wording is the package's, which checks this too,
    but in the order of its sets and naming its set of types in no order)."""
    for name, t in items:
        if t is not None and t.lower() not in types:
            raise _Located(f"{where}: types ['{t}'] of term {kind}({name.lstrip('?')}) are not in available "
                           f"types{_suggest(t, types)}", t.line)


def _value(group: Group, key: str):
    """What follows the keyword `key` in `(:action NAME :key value ...)`."""
    for i, x in enumerate(group[:-1]):
        if isinstance(x, Word) and x.lower() == key:
            return group[i + 1]
    return None


def _domain_declarations(define: Group) -> None:
    sections = [s for s in define[2:] if isinstance(s, Group)]
    types = {"object"}
    for s in sections:
        if s.head == ":types":
            _unique(typed_list(s[1:]), ":types")
            types |= {w.lower() for w in s[1:] if isinstance(w, Word) and w != "-"}
    predicates: dict[str, Word] = {}
    functions: dict[str, Word] = {}
    actions: dict[str, Word] = {}
    for s in sections:
        head = s.head
        if head == ":constants":
            items = typed_list(s[1:])
            _unique(items, ":constants")
            _known(items, types, ":constants", "Constant")
        elif head in (":predicates", ":functions"):
            kind = "predicate" if head == ":predicates" else "function"
            for p in s[1:]:
                if isinstance(p, Group) and p.head is not None:
                    name = p[0]
                    _once(predicates if kind == "predicate" else functions, name,
                          lambda first, n=name: f"{kind} '{n}' is declared twice {_twice(first, n)}")
                    _known(typed_list(p[1:]), types, f"{kind} {name}", "Variable")
        elif head == ":action" and len(s) > 1 and isinstance(s[1], Word):
            name = s[1]
            _once(actions, name, lambda first, n=name: f"action {n} is defined twice {_twice(first, n)}")
            params = _value(s, ":parameters")
            if isinstance(params, Group):
                items = typed_list(params)
                seen: dict[str, Word] = {}
                for v, _ in items:
                    _once(seen, v, lambda first, v=v: f"action {name}: parameter {v} is declared twice "
                                                      f"{_twice(first, v)}")
                _known(items, types, f"action {name} parameters", "Variable")


def _problem_declarations(define: Group) -> None:
    for s in define[2:]:
        if isinstance(s, Group) and s.head == ":objects":
            _unique(typed_list(s[1:]), ":objects")


# --- where an atom is written ----------------------------------------------------------------


def _tree(text: str) -> list:
    try:
        return _read_once(text)
    except (Unreadable, TooDeep):
        return []


def section(text: str, head: str, name: str | None = None) -> Group | None:
    """The first `(head ...)` of the text's `(define ...)`, with `name` after the head (any case) if
    given: `section(text, ":action", "transit")`, `section(text, ":init")`."""
    for top in _tree(text):
        if isinstance(top, Group) and top.head == "define":
            for s in top[2:]:
                if isinstance(s, Group) and s.head == head and (
                        name is None or (len(s) > 1 and isinstance(s[1], Word) and s[1].lower() == name.lower())):
                    return s
    return None


@functools.lru_cache(maxsize=64)
def atom_lines(text: str, head: str, name: str | None = None) -> dict[tuple[str, ...], int]:
    """(pred, arg, ...) in lower case -> the line of its first `(pred arg ...)` in that section (at
    any depth: function terms of numeric formulas too)."""
    out: dict[tuple[str, ...], int] = {}
    s = section(text, head, name)
    stack = [s] if s is not None else []
    found = []
    while stack:
        g = stack.pop()
        found.append(g)
        stack += [x for x in reversed(g) if isinstance(x, Group)]
    for g in found[1:]:
        if g and all(isinstance(x, Word) for x in g):
            out.setdefault(tuple(x.lower() for x in g), g.line)
    return out


def section_line(text: str, head: str, name: str | None = None) -> int | None:
    s = section(text, head, name)
    return s.line if s is not None else None
