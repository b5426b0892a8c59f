"""Load a scene file (YAML, version 1) into the typed model, with located errors.

Three passes, each failing with an InputError that names file, key path and line:
parse (YAML syntax, duplicate keys), schema (schema.json: structure and types), semantics
(names, references). Key paths read like `robots[0].footprint[0].box.size`.

`Scene.lines` keys: each top-level key (`robots`), and `<section>.<name>` for every named
entity (`robots.R`, `objects.S`, `obstacles.wall`, `stacks.stack-1`, `placements.stack-1-3`,
`poses.reload`), plus `robots.<R>.start` and `grasps.<robot>.<object>`.
"""
from __future__ import annotations

import json
import os
from functools import lru_cache
from pathlib import Path
from typing import Any

from .. import user_cache
from ..errors import InputError
from ..input_files import check_regular
from ..yaml_input import (MAX_YAML_NODES, non_finite as _non_finite, join as _join, read_yaml,
                          unknown_key as _unknown_key, value_at as _at)
from .model import (Arm, GraspFamily, Timing, MovableObject, Obstacle, Placement,
                                     PlannerOptions, Pose, RoadmapSettings, Robot, RobotPose,
                                     Scene, Shape, Workspace, wrap_angle)
from .robot_files import locked_values, read_urdf_joints, resolve

SCHEMA_PATH = Path(__file__).with_name("schema.json")


def load_scene(path: str | Path) -> Scene:
    """Read, validate and convert a scene file; raise InputError on the first problem."""
    path = Path(path)
    data, positions = _parse(path)
    _validate(data, positions, path)
    return _Builder(path, data, positions).build()


# --- parse -------------------------------------------------------------------------------------

MAX_SCENE_BYTES = 10_000_000  # a scene is a page of YAML: this is far beyond any real one


def _parse(path: Path) -> tuple[Any, dict[str, tuple[int, int]]]:
    """YAML -> (data, {key path: (line, column)}); lines are 1-based."""
    check_regular(path, "scene file", MAX_SCENE_BYTES)
    return read_yaml(path, "scene", max_nodes=MAX_YAML_NODES, max_depth=64, name_complex_keys=True)


def _position(positions: dict[str, tuple[int, int]], key: str) -> tuple[int, int]:
    """Position of a key path, or of its nearest recorded ancestor (missing keys, merges)."""
    while key not in positions:
        cut = max(key.rfind("."), key.rfind("["))
        key = key[:cut] if cut > 0 else ""
    return positions[key]


# --- schema ------------------------------------------------------------------------------------

@lru_cache(maxsize=1)
def _validator():
    import jsonschema  # 65 ms of imports, not needed for a scene validated before

    schema = json.loads(SCHEMA_PATH.read_text(encoding="utf-8"))
    return jsonschema.Draft202012Validator(schema)


VALIDATED = "scenes-valid"  # user_cache kind: digests of (schema, scene data) that passed


def _validate(data: Any, positions: dict[str, tuple[int, int]], path: Path) -> None:
    """Raise the schema error that comes first in the file: the one a reader meets first. A
    mapping with an unknown key reports it, not the keys the mapping misses or has too many of:
    a misspelt key is both (`turning_radus`), and its own line is where to look. Data that passed
    this schema in an earlier run (the digest of both in the user's cache) is not checked again;
    only data that passed is remembered."""
    bad = sorted(_non_finite(data), key=lambda k: _position(positions, k))
    if bad:
        raise InputError(f"expected a finite number, got {_show(_at(data, bad[0]))}", file=path, key=bad[0],
                         line=_position(positions, bad[0])[0])
    try:
        key = user_cache.digest(SCHEMA_PATH.read_text(encoding="utf-8"),
                                json.dumps(data, sort_keys=True, default=repr))
    except (TypeError, ValueError):  # keys of several types (not a scene): the schema says why
        key = None
    if key is not None and user_cache.marked(VALIDATED, key):
        return
    errors = list(_validator().iter_errors(data))
    unknown = {tuple(e.absolute_path) for e in errors if e.validator == "additionalProperties"}
    version = data.get("version") if isinstance(data, dict) else None
    located = []
    for err in errors:
        if err.validator != "additionalProperties" and tuple(err.absolute_path) in unknown:
            continue  # about the mapping's keys as a whole (required, oneOf, not): the unknown key says why
        where, message = _explain(err, 2 if version == 2 else 1)
        located.append((_position(positions, where), where, message))
    if located:
        (line, _), where, message = min(located, key=lambda t: t[0])  # min is stable
        raise InputError(message, file=path, key=where or None, line=line)
    if key is not None:
        user_cache.mark(VALIDATED, key)


_TYPE_NAMES = {"number": "a number", "integer": "an integer", "string": "a string",
               "boolean": "true or false", "array": "a list", "object": "a mapping"}


def _explain(err, version: int) -> tuple[str, str]:
    """(key path, human message) for one schema error in a scene of format `version`: the allowed
    keys offered are that version's (a key marked `sinceVersion: 2` in the schema is not offered
    to a version-1 file)."""
    key = ""
    for part in err.absolute_path:
        key = _join(key, part)
    v, value, schema = err.validator, err.instance, err.schema
    custom = schema.get("errorMessage", {}).get(v)
    if v == "additionalProperties":
        properties = schema.get("properties", {})
        unknown = str(next(k for k in value if k not in properties))
        allowed = [k for k, s in properties.items() if s.get("sinceVersion", 1) <= version]
        return _join(key, unknown), _unknown_key(unknown, allowed)
    if v == "required":
        missing = next(k for k in err.validator_value if k not in value)
        return _join(key, missing), custom or f"missing required key '{missing}'"
    if custom:
        if v == "pattern":
            return key, f"{value!r} {custom}"
        return key, custom if isinstance(value, (dict, list)) else f"{custom}, got {_show(value)}"
    if v == "type":
        types = err.validator_value
        types = types if isinstance(types, list) else [types]
        expected = " or ".join(_TYPE_NAMES.get(t, t) for t in types)
        hint = ""
        if isinstance(value, str) and "number" in types and _is_float(value):
            hint = (" (YAML 1.1 reads a number with an exponent as text unless it has a '.' and the exponent a "
                    "sign: write 1.0e-3, not 1e-3, and 1.0e+308, not 1.0e308)")
        return key, f"expected {expected}, got {_show(value)}{hint}"
    if v == "exclusiveMinimum":
        return key, f"must be > {err.validator_value}, got {_show(value)}"
    if v == "minimum":
        return key, f"must be >= {err.validator_value}, got {_show(value)}"
    if v == "maximum":
        return key, f"must be <= {err.validator_value} (a documented limit), got {_show(value)}"
    if v == "enum":
        choices = ", ".join(map(str, err.validator_value))
        return key, f"must be one of: {choices}; got {_show(value)}"
    if v in ("minItems", "maxItems"):
        lo, hi = schema.get("minItems"), schema.get("maxItems")
        if lo == hi:
            return key, f"expected a list of {lo} items, got {len(value)}"
        return key, "must not be empty" if v == "minItems" and lo == 1 else err.message
    return key, err.message


def _is_float(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def _show(value: Any) -> str:
    if value is None:
        return "nothing"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return repr(value)


# --- build and semantic checks -----------------------------------------------------------------

class _Builder:
    """Turns schema-valid data into the model, checking what a schema cannot (names, references)."""

    def __init__(self, path: Path, data: dict, positions: dict[str, tuple[int, int]]):
        self.path, self.data, self.positions = path, data, positions
        self.lines: dict[str, int] = {k: self.line(k) for k in data}
        self.symbols: dict[str, tuple[str, str]] = {}  # lower-cased name -> (name, owner key)

    def line(self, key: str) -> int:
        return _position(self.positions, key)[0]

    def error(self, message: str, key: str) -> InputError:
        return InputError(message, file=self.path, key=key, line=self.line(key))

    def claim(self, name: str, key: str, owner: str) -> None:
        """Names share one namespace (they become PDDL symbols, which ignore case)."""
        used, other = self.symbols.get(name.lower(), (name, owner))
        if other != owner:
            case = "" if used == name else f" (as '{used}': PDDL names ignore case)"
            raise self.error(f"name '{name}' is already used by {other} "
                             f"on line {self.line(other)}{case}", key)
        self.symbols[name.lower()] = (name, owner)

    def entries(self, section: str):
        return [(f"{section}[{i}]", e) for i, e in enumerate(self.data.get(section, []))]

    def build(self) -> Scene:
        d = self.data
        workspace = self.workspace(d["workspace"])
        obstacles = tuple(self.obstacle(k, e) for k, e in self.entries("obstacles"))
        robots = tuple(self.robot(k, e) for k, e in self.entries("robots"))
        self.robots_built = robots
        objects = tuple(self.movable(k, e) for k, e in self.entries("objects"))
        object_names = tuple(o.name for o in objects)
        placements: list[Placement] = []
        for k, e in self.entries("stacks"):
            placements += self.stack(k, e, object_names)
        placements += [self.placement(k, e, object_names) for k, e in self.entries("placements")]
        self.check_initial({p.name: p for p in placements})
        robot_names = {r.name for r in robots}
        grasps = tuple(self.grasp(k, e, robot_names, objects)
                       for k, e in self.entries("grasps"))
        poses = tuple(self.pose(k, e, robot_names) for k, e in self.entries("poses"))
        for where, what in ([(f"robots.{r.name}.arm.base" if r.arm is not None else f"robots.{r.name}.start", r.start)
                             for r in robots]
                            + [(f"placements.{p.name}", p.pose) for p in placements]
                            + [(f"poses.{p.name}", p.pose) for p in poses]):
            if not (workspace.xmin <= what.x <= workspace.xmax and workspace.ymin <= what.y <= workspace.ymax):
                raise InputError(f"({what.x:g}, {what.y:g}) is outside the workspace x in [{workspace.xmin:g}, "
                                 f"{workspace.xmax:g}], y in [{workspace.ymin:g}, {workspace.ymax:g}]",
                                 file=self.path, key=where, line=self.lines.get(where))
        roadmaps = d.get("roadmaps", {})
        return Scene(path=self.path, workspace=workspace, obstacles=obstacles, robots=robots,
                     objects=objects, placements=tuple(placements), grasps=grasps, poses=poses,
                     transit=_roadmap(roadmaps.get("transit", {})),
                     transfer=_roadmap(roadmaps.get("transfer", {})),
                     planner=PlannerOptions(**d.get("planner", {})), lines=self.lines)

    def named(self, section: str, key: str, e: dict) -> str:
        """Register an entity's name (and PDDL name) and its line; return the name."""
        name = e["name"]
        self.claim(name, f"{key}.name", key)
        if "pddl" in e:
            self.claim(e["pddl"], f"{key}.pddl", key)
        self.lines[f"{section}.{name}"] = self.line(key)
        return name

    def workspace(self, w: dict) -> Workspace:
        for axis in ("x", "y"):
            lo, hi = w[axis]
            if not lo < hi:
                raise self.error(f"min must be < max, got [{lo}, {hi}]", f"workspace.{axis}")
        return Workspace(float(w["x"][0]), float(w["x"][1]), float(w["y"][0]), float(w["y"][1]))

    def obstacle(self, key: str, e: dict) -> Obstacle:
        p = e["pose"]
        if "z" in p:
            self.version2("an obstacle's height (pose z)", f"{key}.pose.z")
        return Obstacle(name=self.named("obstacles", key, e), shapes=_shapes(e),
                        pose=_pose(p["x"], p["y"], p.get("yaw", 0.0), p.get("z", 0.0)))

    def version2(self, what: str, key: str) -> None:
        """Arms and 3D poses are scene format 2: a version-1 file that uses them says so."""
        if self.data.get("version") != 2:
            raise self.error(f"{what} needs 'version: 2' at the top of the scene file", key)

    def robot(self, key: str, e: dict) -> Robot:
        name = self.named("robots", key, e)
        s = e["start"]
        self.lines[f"robots.{name}.start"] = self.line(f"{key}.start")
        wrong = [k for k in (("x", "y", "yaw") if "arm" in e else ("q",)) if k in s]
        if wrong:
            what = ("an arm's start is its joint values q (x, y, yaw place a mobile base)" if "arm" in e
                    else "a mobile base's start is x, y, yaw (q is an arm's joint values)")
            raise self.error(f"unexpected key '{wrong[0]}': {what}", f"{key}.start.{wrong[0]}")
        if "arm" in e:
            return self.arm_robot(key, e, name)
        return Robot(name=name, pddl_name=e.get("pddl", name), space=e["space"],
                     turning_radius=float(e.get("turning_radius", 0.0)),
                     footprint=tuple(_shape(s_) for s_ in e["footprint"]),
                     start=_pose(s["x"], s["y"], s["yaw"]),
                     start_purposes=tuple(s.get("purposes", ())),
                     timing=Timing(**{k: float(v) for k, v in e.get("timing", {}).items()}))

    def arm_robot(self, key: str, e: dict, name: str) -> Robot:
        """An arm: its URDF resolved, the moving joints and the end-effector frame found in it,
        the start within the joint limits."""
        self.version2("an arm", f"{key}.arm")
        a, here = e["arm"], self.path.parent
        where = f"{key}.arm.example-robot-data" if "example-robot-data" in a else f"{key}.arm.urdf"
        robot = a["example-robot-data"] if "example-robot-data" in a else os.fspath((here / a["urdf"]).resolve())
        srdf = os.fspath((here / a["srdf"]).resolve()) if "srdf" in a else ("auto" if "example-robot-data" in a else None)
        dirs = [(here / d).resolve() for d in a.get("package_dirs", [])]
        try:
            _, urdf, srdf_path, entry, _ = resolve(robot, srdf, dirs)
            joints_xml = read_urdf_joints(urdf)
        except InputError as err:
            raise self.error(f"{err.message} ({err.file})" if err.file else err.message,
                             f"{key}.arm.srdf" if "SRDF" in err.message and "srdf" in a else where) from None
        links = {j.parent for j in joints_xml.values()} | {j.child for j in joints_xml.values()}
        if "joints" in a:
            joints = tuple(a["joints"])
        elif entry is not None and entry.joints:
            joints = entry.joints
        else:
            joints = tuple(n for n, j in joints_xml.items() if j.kind in ("revolute", "prismatic") and not j.mimic)
        limits = []
        for i, n in enumerate(joints):
            jk = f"{key}.arm.joints[{i}]" if "joints" in a else where
            j = joints_xml.get(n)
            if j is None:
                raise self.error(f"unknown joint '{n}' (the URDF's joints: {', '.join(joints_xml)})", jk)
            if j.kind not in ("revolute", "prismatic") or j.mimic:
                raise self.error(f"joint '{n}' is {'a mimic' if j.mimic else j.kind or 'untyped'}: a moving joint "
                                 f"must be revolute or prismatic and not a mimic", jk)
            if j.limits is None:
                raise self.error(f"joint '{n}' has no <limit lower upper> in the URDF: a moving joint needs them", jk)
            limits.append(j.limits)
        if len(set(joints)) != len(joints):
            raise self.error("a joint is listed twice", f"{key}.arm.joints")
        given = {n: float(v) for n, v in a.get("fixed", {}).items()}
        for n in given:
            if n not in joints_xml:
                raise self.error(f"unknown joint '{n}' (the URDF's joints: {', '.join(joints_xml)})", f"{key}.arm.fixed.{n}")
            if n in joints:
                raise self.error(f"joint '{n}' both moves and is fixed", f"{key}.arm.fixed.{n}")
        try:
            fixed = tuple(sorted(locked_values(joints_xml, joints, given, srdf_path, entry).items()))
        except InputError as err:
            raise self.error(f"{err.message} ({err.file})", f"{key}.arm") from None
        ee = a.get("ee") or (entry.ee if entry is not None else None)
        if ee is None:
            raise self.error("missing required key 'ee' (the end-effector frame: a URDF link or joint)", f"{key}.arm")
        if ee not in links and ee not in joints_xml:
            raise self.error(f"unknown end-effector frame '{ee}': a link or joint of the URDF was expected",
                             f"{key}.arm.ee" if "ee" in a else where)
        q = tuple(float(v) for v in e["start"]["q"])
        if len(q) != len(joints):
            raise self.error(f"expected {len(joints)} joint values ({', '.join(joints)}), got {len(q)}",
                             f"{key}.start.q")
        for i, (v, (lo, hi), n) in enumerate(zip(q, limits, joints)):
            if not lo - 1e-9 <= v <= hi + 1e-9:
                raise self.error(f"{v:g} is outside the limits of joint '{n}' [{lo:g}, {hi:g}]", f"{key}.start.q[{i}]")
        b = a.get("base", {})
        base = _pose(b.get("x", 0.0), b.get("y", 0.0), b.get("yaw", 0.0), b.get("z", 0.0))
        self.lines[f"robots.{name}.arm.base"] = self.line(f"{key}.arm.base" if "base" in a else f"{key}.arm")
        source = f"example-robot-data: {robot}" if "example-robot-data" in a else a["urdf"]
        arm = Arm(source=source, robot=robot, urdf=Path(urdf), srdf=srdf_path, package_dirs=tuple(dirs), base=base,
                  joints=joints, lower=tuple(lo for lo, _ in limits), upper=tuple(hi for _, hi in limits),
                  fixed=fixed, ee=ee)
        return Robot(name=name, pddl_name=e.get("pddl", name), space="joints", turning_radius=0.0, footprint=(),
                     start=base, start_purposes=tuple(e["start"].get("purposes", ())),
                     timing=Timing(**{k: float(v) for k, v in e.get("timing", {}).items()}), arm=arm, start_q=q)

    def movable(self, key: str, e: dict) -> MovableObject:
        name = self.named("objects", key, e)
        return MovableObject(name=name, pddl_name=e.get("pddl", name), shapes=_shapes(e),
                             initial=e["initial"])

    def allowed(self, key: str, e: dict, objects: tuple[str, ...]) -> tuple[str, ...] | None:
        if "objects" not in e:
            return None
        for i, o in enumerate(e["objects"]):
            if o not in objects:
                raise self.error(f"unknown object '{o}'", f"{key}.objects[{i}]")
        return tuple(e["objects"])

    def stack(self, key: str, e: dict, objects: tuple[str, ...]) -> list[Placement]:
        name, levels, h = e["name"], int(e["levels"]), float(e["level_height"])
        self.claim(name, f"{key}.name", key)
        self.lines[f"stacks.{name}"] = self.line(key)
        per_level = e.get("level_purposes")
        if per_level is not None and len(per_level) != levels:
            raise self.error(f"gives {len(per_level)} purposes but the stack has {levels} levels",
                             f"{key}.level_purposes")
        allowed = self.allowed(key, e, objects)
        base = 0.0
        if len(e["at"]) == 3:
            self.version2("a stack's height (a third coordinate of 'at')", f"{key}.at")
            base = float(e["at"][2])
        out = []
        for k in range(1, levels + 1):
            pname = f"{name}-{k}"
            self.claim(pname, f"{key}.name", key)
            self.lines[f"placements.{pname}"] = self.line(key)
            purposes = tuple(e.get("purposes", ())) + ((per_level[k - 1],) if per_level else ())
            out.append(Placement(name=pname, pose=_pose(e["at"][0], e["at"][1], 0.0, base + (k - 1) * h),
                                 column=name, level=k, purposes=purposes, objects=allowed))
        return out

    def placement(self, key: str, e: dict, objects: tuple[str, ...]) -> Placement:
        name = self.named("placements", key, e)
        return Placement(name=name, pose=_pose(e["x"], e["y"], e.get("yaw", 0.0), e.get("z", 0.0)),
                         column=name, level=1, purposes=tuple(e.get("purposes", ())),
                         objects=self.allowed(key, e, objects))

    def check_initial(self, places: dict[str, Placement]) -> None:
        taken: dict[str, str] = {}
        for key, e in self.entries("objects"):
            where, k = e["initial"], f"{key}.initial"
            if where not in places:
                raise self.error(f"unknown placement '{where}'", k)
            allowed = places[where].objects
            if allowed is not None and e["name"] not in allowed:
                raise self.error(f"object '{e['name']}' is not allowed at placement '{where}'", k)
            if where in taken:
                raise self.error(f"placement '{where}' already holds object '{taken[where]}'", k)
            taken[where] = e["name"]

    def grasp(self, key: str, e: dict, robots: set[str], movable: tuple[MovableObject, ...]) -> GraspFamily:
        robot = e["robot"]
        if robot not in robots:
            raise self.error(f"unknown robot '{robot}'", f"{key}.robot")
        objects = tuple(o.name for o in movable)
        held = tuple(e.get("objects", objects))
        for i, o in enumerate(held):
            k = f"{key}.objects[{i}]" if "objects" in e else key
            if o not in objects:
                raise self.error(f"unknown object '{o}'", k)
            if f"grasps.{robot}.{o}" in self.lines:
                raise self.error(f"robot '{robot}' already has a grasp for object '{o}'", k)
            self.lines[f"grasps.{robot}.{o}"] = self.line(key)
        arm = any(r.name == robot and r.arm is not None for r in self.robots_built)
        if "top" in e:
            self.version2("a top grasp", f"{key}.top")
            if not arm:
                raise self.error(f"a top grasp is for an arm; robot '{robot}' is a mobile base (use radial)", f"{key}.top")
            top = e["top"]
            return GraspFamily(robot=robot, objects=held, kind="top", height=float(top["height"]),
                               samples=int(top.get("samples", 8)), solutions=int(top.get("solutions", 1)))
        if arm:
            raise self.error(f"a radial grasp is for a mobile base; robot '{robot}' is an arm (use top)", f"{key}.radial")
        radial = e["radial"]
        for i, o in enumerate(held):  # (as a top grasp: geometry/arm_body.py `holding`)
            sh = next(m for m in movable if m.name == o).turning_shape()
            if sh is not None:
                raise self.error(f"a radial grasp holds objects symmetric about their vertical axis (cylinders "
                                 f"and spheres centred on it): a held object turns with the robot, so one of "
                                 f"another shape would turn as it is taken and put down; object '{o}' has a "
                                 f"{sh.kind} at ({sh.at.x:g}, {sh.at.y:g})",
                                 f"{key}.objects[{i}]" if "objects" in e else key)
        return GraspFamily(robot=robot, objects=held, kind="radial", reach=float(radial["reach"]),
                           samples=int(radial.get("samples", 16)))

    def pose(self, key: str, e: dict, robots: set[str]) -> RobotPose:
        name = self.named("poses", key, e)
        if e["robot"] not in robots:
            raise self.error(f"unknown robot '{e['robot']}'", f"{key}.robot")
        if any(r.name == e["robot"] and r.arm is not None for r in self.robots_built):
            raise self.error(f"robot '{e['robot']}' is an arm: a named pose is a mobile base's configuration "
                             f"(x, y, yaw), and an arm's are joint values; named poses of arms are not supported",
                             f"{key}.robot")
        return RobotPose(name=name, robot=e["robot"], pose=_pose(e["x"], e["y"], e.get("yaw", 0.0)),
                         purposes=tuple(e["purposes"]))


def _roadmap(given: dict) -> RoadmapSettings:
    """Unset keys keep RoadmapSettings' defaults; each value takes its default's type (1 -> 1.0)."""
    defaults = RoadmapSettings()
    return RoadmapSettings(**{k: type(getattr(defaults, k))(v) for k, v in given.items()})


def _pose(x: float, y: float, yaw: float = 0.0, z: float = 0.0) -> Pose:
    return Pose(float(x), float(y), wrap_angle(float(yaw)), float(z))


def _shapes(e: dict) -> tuple[Shape, ...]:
    return (_shape(e["shape"]),) if "shape" in e else tuple(_shape(s) for s in e["shapes"])


def _shape(s: dict) -> Shape:
    (kind, p), = s.items()
    at = p.get("at", (0.0, 0.0))
    pose = _pose(at[0], at[1], p.get("yaw", 0.0), p.get("z", 0.0))
    if kind == "box":
        return Shape("box", size=tuple(float(v) for v in p["size"]), at=pose)
    return Shape(kind, radius=float(p["radius"]), height=float(p.get("height", 0.0)), at=pose)
