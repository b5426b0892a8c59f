"""Benchmark suite files (YAML, docs/bench.md): load and check them, every error located.

Paths are relative to the suite file. Input files are checked only for the instances selected,
so a suite can list instances whose scenes do not exist yet and still run the others.
"""
from __future__ import annotations

import math
import re
import shlex
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import InputError
from ..input_files import check_regular
from ..yaml_input import non_finite_items, read_yaml, unknown_key

METRICS = ("cpu_time_s", "steps", "connectivities_explored", "plan_length")  # the paper's Table 1

SUITE_KEYS = {"suite", "description", "paper", "runs", "time_limit_s", "kill_after_s", "tolerances",
              "command", "args", "domain", "problem", "instances"}
INSTANCE_KEYS = {"id", "name", "domain", "problem", "scene", "warmup", "args", "time_limit_s",
                 "kill_after_s", "paper"}
PAPER_KEYS = {"source", "machine", "runs"}
WORD = re.compile(r"[A-Za-z0-9_.-]+")
KILL_MARGIN_S = 30.0  # default kill_after_s = time_limit_s + this: start-up, roadmaps, validation
MAX_SUITE_BYTES = 10_000_000  # a suite is a page of YAML
MAX_SUITE_DEPTH = 64  # nesting levels; a suite needs 4 (instances[0].paper.cpu_time_s)


@dataclass(frozen=True)
class Tolerances:
    """What `--check` allows. Steps, connectivities and plan length do not depend on the
    machine's speed; the CPU time does, so judge it only against a baseline made on the same
    machine (`median_time_factor: null` turns that judgement off, as CI's suite does)."""

    success_rate_drop: float = 5.0  # percentage points
    median_time_factor: float | None = 1.5  # current median CPU time at most baseline x this
    median_plan_length_increase: float = 0.10  # fraction of the baseline median
    median_steps_factor: float | None = 1.5  # median extend-state steps at most baseline x this
    median_connectivities_factor: float | None = 1.5  # the same for connectivities explored


@dataclass(frozen=True)
class Instance:
    id: str
    name: str
    domain: Path
    problem: Path
    scene: Path
    warmup: bool
    args: tuple[str, ...]
    time_limit_s: float
    kill_after_s: float
    paper: dict[str, float]  # Table 1 column -> the paper's figure (a mean over its runs)


@dataclass(frozen=True)
class Suite:
    path: Path
    name: str
    description: str
    runs: int
    tolerances: Tolerances
    command: tuple[str, ...] | None  # None: this Python's `-m asymov_ompl.cli plan`
    instances: tuple[Instance, ...]
    paper: dict[str, Any] = field(default_factory=dict)


def load_suite(path: str | Path, select: list[str] | None = None) -> Suite:
    """Read and check a suite; keep only the `select`ed instance ids (all when None)."""
    path = Path(path)
    data, lines = _parse(path)
    c = _Checker(path, lines)
    c.keys(data, "", SUITE_KEYS, required=("suite", "instances"))
    name = c.word(data, "suite", "suite")
    runs = c.number(data, "runs", 50, integer=True, minimum=1)
    limit = c.number(data, "time_limit_s", 60.0)
    kill = c.number(data, "kill_after_s", None)
    tol = c.mapping(data, "tolerances")
    c.keys(tol, "tolerances", set(Tolerances.__dataclass_fields__))
    tolerances = Tolerances(**{k: c.number(tol, k, getattr(Tolerances, k), key=f"tolerances.{k}", minimum=0)
                               for k in tol})
    if tolerances.success_rate_drop is None or tolerances.median_plan_length_increase is None:
        raise c.error("success_rate_drop and median_plan_length_increase must be numbers (only the "
                      "factors may be null: not judged)", "tolerances")
    paper = c.mapping(data, "paper")
    c.keys(paper, "paper", PAPER_KEYS)
    command = data.get("command")
    if command is not None:
        command = tuple(shlex.split(command) if isinstance(command, str) else c.strings(data, "command"))
        if not command:
            raise c.error("must not be empty", "command")
    args = c.strings(data, "args")
    items = data.get("instances")
    if not isinstance(items, list) or not items:
        raise c.error("expected a non-empty list of instances", "instances")
    instances, seen = [], {}
    for n, e in enumerate(items):
        key = f"instances[{n}]"
        if not isinstance(e, dict):
            raise c.error("expected a mapping", key)
        c.keys(e, key, INSTANCE_KEYS, required=("id", "scene"))
        id_ = c.word(e, "id", f"{key}.id")
        if id_ in seen:
            raise c.error(f"duplicate instance id '{id_}' (first on line {seen[id_]})", f"{key}.id")
        seen[id_] = c.line(key)
        p = c.mapping(e, "paper", key=f"{key}.paper")
        c.keys(p, f"{key}.paper", set(METRICS))
        ilimit = c.number(e, "time_limit_s", limit, key=f"{key}.time_limit_s")
        ikill = c.number(e, "kill_after_s", kill, key=f"{key}.kill_after_s")
        instances.append(Instance(
            id=id_, name=c.text(e, "name", key=f"{key}.name", default=""),
            domain=c.file(e, data, "domain", key), problem=c.file(e, data, "problem", key),
            scene=c.file(e, {}, "scene", key),
            warmup=c.flag(e, "warmup", f"{key}.warmup"), args=args + c.strings(e, "args", f"{key}.args"),
            time_limit_s=ilimit, kill_after_s=ikill if ikill is not None else ilimit + KILL_MARGIN_S,
            paper={m: c.number(p, m, None, key=f"{key}.paper.{m}") for m in METRICS if m in p}))
    if select is not None:
        unknown = [s for s in select if s not in seen]
        if unknown:
            raise InputError(f"no instance {', '.join(unknown)} in this suite; its instances: "
                             f"{', '.join(seen)}", file=path, key="instances", line=c.line("instances"))
        instances = [i for i in instances if i.id in select]
    missing = [(inst, what) for inst in instances for what in ("domain", "problem", "scene")
               if not getattr(inst, what).is_file()]
    if missing:
        inst, what = missing[0]
        n = list(seen).index(inst.id)
        ready = [i.id for i in instances if all(m[0] is not i for m in missing)]
        hint = f"; run the others with --instances {','.join(ready)}" if ready else ""
        raise c.error(f"instance ({inst.id}): {what} file not found: {getattr(inst, what)}{hint}",
                      f"instances[{n}].{what}" if what in items[n] else what)
    return Suite(path=path, name=name, description=c.text(data, "description", default=""), runs=runs,
                 tolerances=tolerances, command=command, instances=tuple(instances), paper=paper)


def _parse(path: Path) -> tuple[Any, dict[str, int]]:
    """YAML -> (data, {key path: line}); key paths read like `instances[2].scene`. Read as scene
    files are (yaml_input), and more strictly: a complex key is refused by its text, nesting at
    the line where it passes MAX_SUITE_DEPTH, and a number that is not finite anywhere."""
    check_regular(path, "suite file", MAX_SUITE_BYTES)
    data, positions = read_yaml(path, "suite", max_depth=MAX_SUITE_DEPTH, name_complex_keys=True)
    if not isinstance(data, dict):
        raise InputError("expected a mapping of suite keys", file=path, line=1)
    lines = {k: line for k, (line, _) in positions.items()}
    bad = list(non_finite_items(data))
    if bad:
        c = _Checker(path, lines)
        key, value = min(bad, key=lambda kv: c.line(kv[0]) or 0)  # min is stable: the first on its line
        raise c.error(f"expected a finite number, got {value!r}", key)
    return data, lines


class _Checker:
    """Typed reads of suite values; each failure is an InputError at the key's line."""

    def __init__(self, path: Path, lines: dict[str, int]):
        self.path, self.lines = path, lines

    def line(self, key: str) -> int | None:
        while key and key not in self.lines:
            key = key[:max(key.rfind("."), key.rfind("["), 0)]
        return self.lines.get(key)

    def error(self, message: str, key: str) -> InputError:
        return InputError(message, file=self.path, key=key, line=self.line(key))

    def keys(self, d: dict, key: str, allowed: set[str], required: tuple[str, ...] = ()) -> None:
        for k in d:
            if k not in allowed:
                raise self.error(unknown_key(str(k), sorted(allowed)), f"{key}.{k}" if key else str(k))
        for k in required:
            if k not in d:
                raise self.error(f"missing required key '{k}'", key or k)

    def mapping(self, d: dict, name: str, key: str | None = None) -> dict:
        v = d.get(name, {})
        if not isinstance(v, dict):
            raise self.error("expected a mapping", key or name)
        return v

    def text(self, d: dict, name: str, key: str | None = None, default: str | None = None) -> str:
        v = d.get(name, default)
        if not isinstance(v, str):
            raise self.error(f"expected a string, got {v!r}", key or name)
        return v

    def number(self, d: dict, name: str, default, key: str | None = None, integer: bool = False,
               minimum: float | None = None):
        v = d.get(name, default)
        if v is None:
            return None
        kind = int if integer else (int, float)
        if isinstance(v, bool) or not isinstance(v, kind):
            raise self.error(f"expected {'an integer' if integer else 'a number'}, got {v!r}", key or name)
        if isinstance(v, float) and not math.isfinite(v):  # _parse refuses them already
            raise self.error(f"expected a finite number, got {v!r}", key or name)
        if (minimum is None and v <= 0) or (minimum is not None and v < minimum):
            raise self.error(f"must be {'> 0' if minimum is None else f'>= {minimum}'}, got {v!r}", key or name)
        return v

    def word(self, d: dict, name: str, key: str) -> str:
        """A name that goes into file names and OMPL's one-word experiment names."""
        v = d.get(name)
        if isinstance(v, bool) or not isinstance(v, (str, int)) or not WORD.fullmatch(str(v)):
            raise self.error(f"expected a name of letters, digits, '.', '_', '-', got {v!r}", key)
        return str(v)

    def flag(self, d: dict, name: str, key: str) -> bool:
        v = d.get(name, False)
        if not isinstance(v, bool):
            raise self.error(f"expected true or false, got {v!r}", key)
        return v

    def strings(self, d: dict, name: str, key: str | None = None) -> tuple[str, ...]:
        v = d.get(name, [])
        if not isinstance(v, list) or not all(isinstance(s, (str, int, float)) for s in v):
            raise self.error("expected a list of strings", key or name)
        return tuple(str(s) for s in v)

    def file(self, e: dict, defaults: dict, name: str, key: str) -> Path:
        """An instance's file, else the suite-level default; relative to the suite file."""
        where = f"{key}.{name}" if name in e else name
        v = e.get(name, defaults.get(name))
        if v is None:
            raise self.error(f"missing required key '{name}' (here or at the top of the suite)", key)
        if not isinstance(v, str):
            raise self.error(f"expected a path, got {v!r}", where)
        return (self.path.parent / v).resolve()
