"""Reading a user's YAML file (a scene, a bench suite) with located errors, shared by their readers.

`read_yaml` parses one document and records where each key path starts (`robots[0].start.yaw`),
refusing what would crash or hang a reader: syntax errors and duplicate keys (at their line), a
file that expands to too many values (a YAML alias bomb: `max_nodes` bounds the values visited,
an alias counting each time it is used), and nesting beyond Python's recursion limit. With
`max_depth`, nesting deeper than that is refused at the line where it gets too deep (without it,
as for scenes, a RecursionError becomes an unlocated "nested too deeply"); with
`name_complex_keys`, a complex key (`? [a, b]`) is refused by its text (without it, YAML's own
"found unhashable key" is the message). `non_finite` finds the YAML `.nan` and `.inf` values;
`unknown_key` words the error for a key a mapping does not take.
"""
from __future__ import annotations

import difflib
import math
import re
from pathlib import Path
from typing import Any

import yaml

from .errors import InputError

MAX_YAML_NODES = 200_000  # values once aliases are expanded (an alias bomb expands to billions)


def read_yaml(path: Path, what: str, *, max_nodes: int = MAX_YAML_NODES, max_depth: int | None = None,
              name_complex_keys: bool = False) -> tuple[Any, dict[str, tuple[int, int]]]:
    """YAML -> (data, {key path: (line, column)}); lines are 1-based. `what` names the file in
    messages ("scene": "cannot read scene file", "the scene file is empty")."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"cannot read {what} file: {e}", file=path) from None
    positions: dict[str, tuple[int, int]] = {}
    loader = _Loader(text)
    loader.max_depth = max_depth
    walk = _Walk(path, what, positions, max_nodes, max_depth, name_complex_keys)
    try:
        node = loader.get_single_node()
        if node is None:
            raise InputError(f"the {what} file is empty", file=path)
        walk(node, "", 0)  # before constructing: merge keys rewrite the nodes
        data = loader.construct_document(node)
    except _TooDeep as e:
        raise InputError(f"the YAML is nested too deeply (more than {max_depth} levels)", file=path,
                         line=e.mark.line + 1) from None
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark or e.context_mark
        message = f"YAML syntax error: {e.problem or e.context}"
        if e.context and e.problem and e.context_mark:
            message += f" ({e.context} started on line {e.context_mark.line + 1})"
        raise InputError(message, file=path, line=mark.line + 1 if mark else None) from None
    except yaml.YAMLError as e:
        raise InputError(f"YAML error: {e}", file=path) from None
    except RecursionError:
        raise InputError("the YAML is nested too deeply", file=path) from None
    finally:
        loader.dispose()
    return data, positions


class _TooDeep(Exception):
    def __init__(self, mark: yaml.Mark):
        super().__init__()
        self.mark = mark


class _Loader(yaml.SafeLoader):
    """The safe loader; composing a node deeper than `max_depth` raises _TooDeep at its start."""

    max_depth: int | None = None
    depth = 0

    def compose_node(self, parent, index):
        if self.max_depth is not None and self.depth >= self.max_depth:
            raise _TooDeep(self.peek_event().start_mark)
        self.depth += 1
        try:
            return super().compose_node(parent, index)
        finally:
            self.depth -= 1


class _Walk:
    """Record where each key path starts; a key's own line wins over its value's. Counts the
    values visited against `max_nodes` (aliases count each time they are used) and, with
    `max_depth`, the depth (a recursive alias `&a [*a]` is infinitely deep)."""

    def __init__(self, path: Path, what: str, out: dict[str, tuple[int, int]], max_nodes: int,
                 max_depth: int | None, name_complex_keys: bool):
        self.path, self.what, self.out = path, what, out
        self.max_nodes, self.max_depth, self.name_complex_keys = max_nodes, max_depth, name_complex_keys
        self.budget = max_nodes

    def __call__(self, node: yaml.Node, key: str, depth: int) -> None:
        self.budget -= 1
        if self.budget < 0:
            raise InputError(f"the {self.what} expands to more than {self.max_nodes} values (YAML aliases used "
                             f"over and over?)", file=self.path, line=node.start_mark.line + 1)
        if self.max_depth is not None and depth >= self.max_depth:
            raise _TooDeep(node.start_mark)
        self.out.setdefault(key, (node.start_mark.line + 1, node.start_mark.column))
        if isinstance(node, yaml.MappingNode):
            seen: set[str] = set()
            for k, v in node.value:
                if not isinstance(k, yaml.ScalarNode):
                    if self.name_complex_keys:
                        raise InputError(f"a key must be a plain name, got {_source(k)}", file=self.path,
                                         key=key or None, line=k.start_mark.line + 1)
                    continue  # a complex key: construction rejects it with its own located error
                sub = join(key, k.value)
                if k.value in seen:
                    raise InputError(f"duplicate key '{k.value}'", file=self.path, key=sub,
                                     line=k.start_mark.line + 1)
                seen.add(k.value)
                self.out.setdefault(sub, (k.start_mark.line + 1, k.start_mark.column))
                self(v, sub, depth + 1)
        elif isinstance(node, yaml.SequenceNode):
            for i, v in enumerate(node.value):
                self(v, f"{key}[{i}]", depth + 1)


def _source(node: yaml.Node, limit: int = 40) -> str:
    """The node's text in the file (shortened), else what kind of value it is."""
    start, end = node.start_mark, node.end_mark
    text = start.buffer[start.pointer:end.pointer] if start.buffer is not None and end is not None else ""
    text = " ".join(text.split())
    if not text:
        return "a mapping" if isinstance(node, yaml.MappingNode) else "a list"
    return text if len(text) <= limit else text[:limit - 3] + "..."


def join(key: str, part: Any) -> str:
    """A key path one step down: `a.b`, or `a[3]` for a list index."""
    if isinstance(part, int) and not isinstance(part, bool):
        return f"{key}[{part}]"
    return f"{key}.{part}" if key else str(part)


def unknown_key(key: str, allowed: list[str]) -> str:
    """The message for a key a mapping does not take: the allowed keys, then the one it is close to
    (a typo), as symbolic/constructs.py suggests a type."""
    close = difflib.get_close_matches(key, allowed, n=1)
    hint = f"; did you mean '{close[0]}'?" if close else ""
    return f"unknown key '{key}'; allowed keys: {', '.join(allowed)}{hint}"


def non_finite(data: Any, key: str = ""):
    """Key paths of the numbers that are not finite (YAML's .nan, .inf)."""
    for k, _ in non_finite_items(data, key):
        yield k


def non_finite_items(data: Any, key: str = ""):
    """(key path, value) of the numbers that are not finite, in the data's order."""
    if isinstance(data, float) and not math.isfinite(data):
        yield key, data
    elif isinstance(data, dict):
        for k, v in data.items():
            yield from non_finite_items(v, join(key, k))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from non_finite_items(v, join(key, i))


def value_at(data: Any, key: str) -> Any:
    """The value at a key path made by `join`."""
    for part in re.findall(r"[^.\[\]]+|\[\d+\]", key):
        data = data[int(part[1:-1])] if part.startswith("[") else data[part]
    return data
