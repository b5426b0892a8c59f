"""Scene loader: the shipped example loads, and every bad input is an InputError with key + line."""
from __future__ import annotations

import json
import math
from pathlib import Path

import jsonschema
import pytest

from asymov_ompl.errors import InputError
from asymov_ompl.scene.loader import SCHEMA_PATH, load_scene
from asymov_ompl.scene.model import RoadmapSettings

ROOT = Path(__file__).resolve().parents[1]

# A small valid scene; tests edit it textually so line numbers stay easy to find.
BASE = """\
version: 1
workspace: {x: [0.0, 10.0], y: [0.0, 5.0]}
obstacles:
  - name: wall
    pose: {x: 5.0, y: 2.5}
    shape: {box: {size: [0.2, 2.0, 1.0]}}
robots:
  - name: R
    space: reeds-shepp
    turning_radius: 0.8
    footprint:
      - box: {size: [1.0, 0.6, 0.5], at: [0.3, 0.0]}
    start: {x: 1.0, y: 1.0, yaw: 0.0}
objects:
  - name: S
    shape: {cylinder: {radius: 0.2, height: 0.15}}
    initial: stack-1-1
stacks:
  - name: stack-1
    at: [2.0, 4.0]
    levels: 2
    level_height: 0.15
    level_purposes: [h1, h2]
placements:
  - name: table
    x: 8.0
    y: 4.0
grasps:
  - robot: R
    radial: {reach: 1.6}
poses:
  - name: reload
    robot: R
    x: 9.0
    y: 1.0
    purposes: [reload]
"""


def write(tmp_path: Path, text: str, name: str = "scene.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def line_of(text: str, needle: str | tuple[str, int], nth: int = 1) -> int:
    """1-based line of the nth line containing needle (or needle = (needle, nth))."""
    if isinstance(needle, tuple):
        needle, nth = needle
    hits = [i for i, line in enumerate(text.splitlines(), 1) if needle in line]
    return hits[nth - 1]


def fails(tmp_path: Path, text: str) -> InputError:
    with pytest.raises(InputError) as info:
        load_scene(write(tmp_path, text))
    assert info.value.file == str(tmp_path / "scene.yaml")
    return info.value


def edit(old: str, new: str, text: str = BASE) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


# --- the shipped example ---------------------------------------------------------------------

def test_ghtp3_scene_loads():
    scene = load_scene(ROOT / "domains/ghtp3/scene-1.yaml")
    assert [o.name for o in scene.objects] == ["S", "M", "B"]
    assert [o.initial for o in scene.objects] == ["stack-1-3", "stack-1-2", "stack-1-1"]
    assert scene.object("B").shapes[0].radius == 0.9
    assert len(scene.placements) == 9
    p = scene.placement("stack-2-3")
    assert (p.column, p.level, p.purposes, p.objects) == ("stack-2", 3, ("stack-2", "h3"), None)
    assert p.pose.xyyaw() == (6.0, 4.0, 0.0)
    assert p.pose.z == pytest.approx(0.30)
    r = scene.robot("R")
    assert (r.pddl_name, r.space, r.turning_radius) == ("R", "reeds-shepp", 0.8)
    assert r.footprint[0].kind == "box" and r.footprint[0].size == (1.0, 0.6, 0.5)
    assert r.footprint[0].at.xyyaw() == (0.3, 0.0, 0.0)
    assert r.start.xyyaw() == (6.0, 1.2, 0.0) and r.start_purposes == ("initial",)
    assert (r.timing.speed, r.timing.turn_rate, r.timing.action) == (0.5, 1.0, 1.0)  # the defaults
    g = scene.grasp("R", "M")
    assert (g.kind, g.reach, g.samples, g.objects) == ("radial", 1.8, 16, ("S", "M", "B"))
    assert scene.planner.precompute is True and scene.planner.expansion is False
    assert scene.transit.milestones == 600
    assert scene.transit.expand_milestones == RoadmapSettings().expand_milestones
    assert scene.obstacles == () and scene.poses == ()
    assert scene.lines["robots.R"] == 7 and scene.lines["objects.S"] == 14
    assert scene.lines["placements.stack-2-3"] == 30 and scene.lines["planner"] == 49


def test_named_lookups_follow_the_scene_as_it_is():
    """robot / object / placement by name come from a table made once per field value: the same
    answers as a scan, the first of a name, a new tuple seen, a missing name refused."""
    import dataclasses
    scene = load_scene(ROOT / "domains/ghtp3/scene-1.yaml")
    for field, ask in (("robots", scene.robot), ("objects", scene.object), ("placements", scene.placement)):
        for item in getattr(scene, field):
            assert ask(item.name) is next(x for x in getattr(scene, field) if x.name == item.name)
    first = scene.placements[0]
    twin = dataclasses.replace(scene.placements[1], name=first.name)
    scene.placements = scene.placements + (twin,)
    assert scene.placement(first.name) is first
    scene.placements = (twin,) + scene.placements
    assert scene.placement(first.name) is twin
    with pytest.raises(StopIteration):
        scene.placement("no-such-site")


def test_schema_is_valid_draft_2020_12():
    jsonschema.Draft202012Validator.check_schema(json.loads(SCHEMA_PATH.read_text()))


def test_defaults(tmp_path):
    scene = load_scene(write(tmp_path, BASE))
    assert scene.transit == RoadmapSettings() and scene.transfer == RoadmapSettings()
    assert scene.planner.precompute is False and scene.planner.expansion is True
    g = scene.grasps[0]
    assert g.samples == 16 and g.objects == ("S",)
    table = scene.placement("table")
    assert (table.column, table.level, table.pose.z, table.purposes) == ("table", 1, 0.0, ())
    assert scene.placement("stack-1-1").purposes == ("h1",)
    assert scene.obstacles[0].pose.yaw == 0.0
    assert scene.poses[0].purposes == ("reload",)
    assert scene.lines["placements.table"] == line_of(BASE, "name: table")
    assert scene.lines["robots.R.start"] == line_of(BASE, "start:")


def test_optional_sections_and_se2(tmp_path):
    text = """\
version: 1
workspace: {x: [0, 1], y: [0, 1]}
robots:
  - {name: H, pddl: holo, space: se2, footprint: [{sphere: {radius: 0.1}}],
     start: {x: 0.5, y: 0.5, yaw: 1}}
roadmaps: {transfer: {resolution: 1, milestones: 50}}
"""
    scene = load_scene(write(tmp_path, text))
    r = scene.robots[0]
    assert (r.pddl_name, r.turning_radius, r.start.yaw) == ("holo", 0.0, 1.0)
    assert scene.objects == () and scene.placements == () and scene.grasps == ()
    assert scene.transfer.resolution == 1.0 and isinstance(scene.transfer.resolution, float)
    assert scene.transfer.milestones == 50 and scene.transit == RoadmapSettings()


def test_shapes_list_and_shape_pose(tmp_path):
    text = edit("    shape: {cylinder: {radius: 0.2, height: 0.15}}\n",
                "    shapes:\n"
                "      - {cylinder: {radius: 0.2, height: 0.15, z: 0.1}}\n"
                "      - {box: {size: [0.1, 0.1, 0.1], at: [0.3, 0.0], yaw: 0.5}}\n")
    text = text.replace("grasps:\n  - robot: R\n    radial: {reach: 1.6}\n", "")  # (a radial grasp holds S no more)
    s = load_scene(write(tmp_path, text)).object("S")
    assert [x.kind for x in s.shapes] == ["cylinder", "box"]
    assert s.shapes[0].at.z == 0.1 and s.shapes[1].at.xyyaw() == (0.3, 0.0, 0.5)


@pytest.mark.parametrize("shape, what", [("{box: {size: [0.4, 0.4, 0.2]}}", "a box at (0, 0)"),
                                         ("{cylinder: {radius: 0.2, height: 0.15, at: [0.1, 0.0]}}",
                                          "a cylinder at (0.1, 0)")])
def test_a_radial_grasp_of_an_object_that_would_turn_as_it_is_taken_is_refused(tmp_path, shape, what):
    """A held object turns with the robot (its frame at `reach` ahead, on the robot's axis): an
    object that is not symmetric about its own vertical axis would jump to the robot's heading as
    it is taken. Refused at the grasp's line, as for an arm's top grasp."""
    text = edit("    shape: {cylinder: {radius: 0.2, height: 0.15}}\n", f"    shape: {shape}\n")
    e = fails(tmp_path, text)
    assert (e.key, e.line) == ("grasps[0]", line_of(text, "  - robot: R"))
    assert "symmetric about their vertical axis" in e.message and f"object 'S' has {what}" in e.message


def test_yaw_pi_is_wrapped(tmp_path):
    text = edit("start: {x: 1.0, y: 1.0, yaw: 0.0}", f"start: {{x: 1.0, y: 1.0, yaw: {math.pi!r}}}")
    text = edit("    y: 1.0\n    purposes",
                f"    y: 1.0\n    yaw: {3 * math.pi!r}\n    purposes", text)
    scene = load_scene(write(tmp_path, text))
    assert scene.robot("R").start.yaw == -math.pi
    assert scene.poses[0].pose.yaw == pytest.approx(-math.pi)
    assert -math.pi <= scene.poses[0].pose.yaw < math.pi


# --- syntax and schema errors ----------------------------------------------------------------

def test_yaml_syntax_error_gives_line(tmp_path):
    text = edit("    levels: 2\n", "    levels: [2\n")
    e = fails(tmp_path, text)
    assert "YAML syntax error" in e.message
    assert e.line in (line_of(text, "levels: [2"), line_of(text, "levels: [2") + 1)


def test_yaml_duplicate_key(tmp_path):
    text = edit("    levels: 2\n", "    levels: 2\n    levels: 3\n")
    e = fails(tmp_path, text)
    assert (e.key, e.line) == ("stacks[0].levels", line_of(text, "levels: 3"))
    assert "duplicate key" in e.message


def test_empty_file(tmp_path):
    assert "empty" in fails(tmp_path, "# nothing\n").message


def test_missing_file(tmp_path):
    with pytest.raises(InputError):
        load_scene(tmp_path / "absent.yaml")


@pytest.mark.parametrize("old, new, key, needle", [
    ("version: 1\n", "version: 1\ncolour: red\n", "colour", "colour"),
    ("    space: reeds-shepp\n", "    space: reeds-shepp\n    wheelbase: 2\n",
     "robots[0].wheelbase", "wheelbase"),
    ("{size: [1.0, 0.6, 0.5], at: [0.3, 0.0]}", "{size: [1.0, 0.6, 0.5], at: [0.3, 0.0], rgb: 1}",
     "robots[0].footprint[0].box.rgb", "rgb"),
    ("radial: {reach: 1.6}", "radial: {reach: 1.6, angle: 2}", "grasps[0].radial.angle", "angle"),
    ("{cylinder: {radius: 0.2, height: 0.15}}", "{cube: {size: 1}}",
     "objects[0].shape.cube", "cube"),
    ("    at: [2.0, 4.0]\n", "    at: [2.0, 4.0]\n    yaw: 1\n", "stacks[0].yaw", "yaw: 1"),
])
def test_unknown_key(tmp_path, old, new, key, needle):
    text = edit(old, new)
    e = fails(tmp_path, text)
    assert (e.key, e.line) == (key, line_of(text, needle))
    assert "unknown key" in e.message and "allowed keys:" in e.message


def test_unknown_key_lists_allowed_keys(tmp_path):
    text = edit("    space: reeds-shepp\n", "    space: reeds-shepp\n    wheelbase: 2\n")
    e = fails(tmp_path, text)
    assert e.message == ("unknown key 'wheelbase'; allowed keys: name, pddl, space, "
                         "turning_radius, footprint, timing, start")  # (arm: a version-2 key)
    assert str(e).endswith(":10: robots[0].wheelbase: " + e.message)


@pytest.mark.parametrize("old, new, key, needle, message", [
    ("turning_radius: 0.8", "turning_radius: fast", "robots[0].turning_radius",
     "turning_radius", "expected a number, got 'fast'"),
    ("turning_radius: 0.8", "turning_radius: -1", "robots[0].turning_radius",
     "turning_radius", "must be >= 0.001, got -1"),
    ("[1.0, 0.6, 0.5], at", "[1.0, 0.0, 0.5], at", "robots[0].footprint[0].box.size[1]",
     "0.0, 0.5], at", "must be > 0, got 0.0"),
    ("[1.0, 0.6, 0.5], at", "[1.0, 0.6], at", "robots[0].footprint[0].box.size",
     "- box:", "expected a list of 3 items, got 2"),
    ("    levels: 2\n", "    levels: 1.5\n", "stacks[0].levels", "levels", "expected an integer"),
    ("    levels: 2\n", "    levels: 0\n", "stacks[0].levels", "levels", "must be >= 1"),
    ("space: reeds-shepp", "space: car", "robots[0].space", "space: car",
     "must be one of: reeds-shepp, dubins, se2"),
    ("version: 1", "version: 3", "version", "version", "unsupported scene format version"),
    ("    turning_radius: 0.8\n", "", "robots[0].turning_radius", "name: R",
     "missing required key 'turning_radius'"),
    ("    initial: stack-1-1\n", "", "objects[0].initial", "name: S",
     "missing required key 'initial'"),
    ("    shape: {cylinder: {radius: 0.2, height: 0.15}}\n", "", "objects[0]", "name: S",
     "exactly one of 'shape' or 'shapes'"),
    ("{cylinder: {radius: 0.2, height: 0.15}}", "{cylinder: {radius: 0.2, height: 0.1}, "
     "sphere: {radius: 1}}", "objects[0].shape", "cylinder", "exactly one key"),
    ("  - name: S\n", "  - name: 2S\n", "objects[0].name", "2S", "is not a valid name"),
    ("level_purposes: [h1, h2]", "level_purposes: [h1, 'h 2']", "stacks[0].level_purposes[1]",
     "level_purposes", "is not a valid name"),
    ("radial: {reach: 1.6}", "radial: {reach: 1e-1}", "grasps[0].radial.reach", "reach",
     "write 1.0e-3"),
    ("    space: reeds-shepp\n", "    space: reeds-shepp\n    timing: {speed: 0}\n", "robots[0].timing.speed",
     "timing", "must be > 0, got 0"),
    ("    space: reeds-shepp\n", "    space: reeds-shepp\n    timing: {action: -1}\n", "robots[0].timing.action",
     "timing", "must be >= 0, got -1"),
    ("    space: reeds-shepp\n", "    space: reeds-shepp\n    timing: {rate: 1}\n", "robots[0].timing.rate",
     "timing", "unknown key 'rate'; allowed keys: speed, turn_rate, action"),
])
def test_schema_error_is_located(tmp_path, old, new, key, needle, message):
    text = edit(old, new)
    e = fails(tmp_path, text)
    assert (e.key, e.line) == (key, line_of(text, needle))
    assert message in e.message


def test_robots_must_not_be_empty(tmp_path):
    e = fails(tmp_path, "version: 1\nworkspace: {x: [0, 1], y: [0, 1]}\nrobots: []\n")
    assert (e.key, e.line, e.message) == ("robots", 3, "must not be empty")


def test_first_error_in_file_is_reported(tmp_path):
    text = edit("turning_radius: 0.8", "turning_radius: -1")
    text = edit("    levels: 2\n", "    levels: 0\n", text)
    assert fails(tmp_path, text).key == "robots[0].turning_radius"


def test_top_level_must_be_mapping(tmp_path):
    e = fails(tmp_path, "- 1\n- 2\n")
    assert e.line == 1 and "expected a mapping" in e.message


# --- semantic errors -------------------------------------------------------------------------

@pytest.mark.parametrize("old, new, key, needle, message", [
    ("x: [0.0, 10.0]", "x: [10.0, 0.0]", "workspace.x", "workspace", "min must be < max"),
    ("  - name: S\n", "  - name: R\n", "objects[0].name", ("name: R", 2),
     "already used by robots[0]"),
    ("  - name: S\n", "  - name: wall\n", "objects[0].name", ("name: wall", 2),
     "already used by obstacles[0]"),
    ("  - name: S\n", "  - name: S\n    pddl: r\n", "objects[0].pddl", "pddl: r",
     "already used by robots[0]"),
    ("  - name: table\n", "  - name: stack-1-2\n", "placements[0].name", "stack-1-2",
     "already used by stacks[0]"),
    ("  - name: reload\n", "  - name: table\n", "poses[0].name", ("name: table", 2),
     "already used by placements[0]"),
    ("    initial: stack-1-1\n", "    initial: stack-9-1\n", "objects[0].initial", "initial",
     "unknown placement 'stack-9-1'"),
    ("    level_purposes: [h1, h2]\n", "    level_purposes: [h1, h2]\n    objects: [T]\n",
     "stacks[0].objects[0]", "objects: [T]", "unknown object 'T'"),
    ("  - robot: R\n", "  - robot: Q\n", "grasps[0].robot", "robot: Q", "unknown robot 'Q'"),
    ("    radial: {reach: 1.6}\n", "    objects: [S, T]\n    radial: {reach: 1.6}\n",
     "grasps[0].objects[1]", "objects: [S, T]", "unknown object 'T'"),
    ("    robot: R\n    x: 9.0", "    robot: Q\n    x: 9.0", "poses[0].robot", "robot: Q",
     "unknown robot 'Q'"),
    ("level_purposes: [h1, h2]", "level_purposes: [h1]", "stacks[0].level_purposes",
     "level_purposes", "gives 1 purposes but the stack has 2 levels"),
])
def test_semantic_error_is_located(tmp_path, old, new, key, needle, message):
    text = edit(old, new)
    e = fails(tmp_path, text)
    assert (e.key, e.line) == (key, line_of(text, needle))
    assert message in e.message


def test_object_not_allowed_at_initial_placement(tmp_path):
    text = edit("    level_purposes: [h1, h2]\n", "    level_purposes: [h1, h2]\n    objects: []\n")
    e = fails(tmp_path, text)
    assert (e.key, e.line) == ("objects[0].initial", line_of(text, "initial:"))
    assert "not allowed" in e.message


def test_two_objects_on_one_placement(tmp_path):
    text = edit("    initial: stack-1-1\n", "    initial: stack-1-1\n"
                "  - name: T\n    shape: {sphere: {radius: 0.1}}\n    initial: stack-1-1\n")
    e = fails(tmp_path, text)
    assert (e.key, e.line) == ("objects[1].initial", line_of(text, "initial:", 2))
    assert "already holds object 'S'" in e.message


def test_duplicate_grasp(tmp_path):
    text = edit("    radial: {reach: 1.6}\n",
                "    radial: {reach: 1.6}\n  - robot: R\n    objects: [S]\n    radial: {reach: 1}\n")
    e = fails(tmp_path, text)
    assert (e.key, e.line) == ("grasps[1].objects[0]", line_of(text, "objects: [S]"))
    assert "already has a grasp" in e.message


def test_docs_example_loads(tmp_path):
    doc = (ROOT / "docs/scene-format.md").read_text()
    example = doc.split("```yaml\n", 1)[1].split("```", 1)[0]
    docs = load_scene(write(tmp_path, example))
    shipped = load_scene(ROOT / "domains/ghtp3/scene-1.yaml")
    assert (docs.robots, docs.objects, docs.placements, docs.grasps, docs.planner) == \
        (shipped.robots, shipped.objects, shipped.placements, shipped.grasps, shipped.planner)


# --- the user's cache of validated scenes ---------------------------------------------------------

def test_a_scene_that_passed_the_schema_is_not_checked_again(tmp_path, monkeypatch):
    """Data that passed the schema once is remembered in the user's cache ($ASYMOV_CACHE) and not
    checked again; data that failed is never remembered (the same error every time); an edit is
    checked again; `off` keeps nothing."""
    from asymov_ompl.scene import loader

    monkeypatch.setenv("ASYMOV_CACHE", str(tmp_path / "cache"))
    good = write(tmp_path, BASE)
    calls = []
    real = loader._validator

    def counted():
        calls.append(1)
        return real()

    monkeypatch.setattr(loader, "_validator", counted)
    load_scene(good)
    assert len(calls) == 1 and len(list((tmp_path / "cache" / loader.VALIDATED).iterdir())) == 1
    load_scene(good)
    assert len(calls) == 1  # remembered
    bad = write(tmp_path, BASE.replace("turning_radius: 0.8", "turning_radius: fast"), "bad.yaml")
    for _ in range(2):
        with pytest.raises(InputError, match="turning_radius"):
            load_scene(bad)
    assert len(calls) == 3 and len(list((tmp_path / "cache" / loader.VALIDATED).iterdir())) == 1
    load_scene(write(tmp_path, BASE.replace("turning_radius: 0.8", "turning_radius: 0.9"), "edited.yaml"))
    assert len(calls) == 4
    monkeypatch.setenv("ASYMOV_CACHE", "off")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    load_scene(good)
    load_scene(good)
    assert len(calls) == 6 and not (tmp_path / "xdg").exists()
