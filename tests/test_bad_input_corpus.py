"""The bad-input corpus of issue 15: 150 cases in one parametrised test, 0 of them xfail(strict=True)
(the 26 misbehaviours it found when it was written are fixed; a new one is kept as a case marked
`bug=`, xfail(strict=True), until it is fixed). Two cases
are skipped where chmod cannot make a file unreadable (root), two where Metric-FF is installed.

One parametrised test runs each case as `asymov ...` in a fresh process (`python -m
asymov_ompl.cli`, from the repository root) and asserts
- the exit code (docs/cli.md, "Exit codes");
- the words the message must hold: the file name and, where there is one, the line
  (`FILE:LINE:`, the line found from a marker in the file the case wrote) or the key path, or
  the option's name;
- no "Traceback" on stderr, and a short stderr (at most MAX_STDERR_LINES lines);
- a wall-clock bound (WALL_S, 60 s, unless a case says less: the harness kills the process group
  and the case fails) and a memory bound (below).

Memory: the harness sets RLIMIT_AS (MEMORY_BYTES, 4 GiB of address space; 1 GiB for the
cases that read an endless device) in the child with `preexec_fn`, and measures the child's
peak resident set with `os.wait4` (reported, and asserted under the bound). The limit is the
bound because it *prevents* a blow-up rather than observing it afterwards: this corpus runs on
shared machines (CI, benchmarks), and a reader that slurps /dev/zero reached 24 GB resident
here before it ended; a peak-RSS check from getrusage(RUSAGE_CHILDREN) would only have
reported that after the damage (and it is a maximum over all children so far, not per case).
The planner reserves far less address space than the limit (about 0.35 GB at most for these
commands), so the limit never fails a well-behaved run.

Cases (`CASES`, each named): scene YAML (syntax, types, unknown and missing keys, references,
duplicates, limits, non-finite numbers, positions outside the workspace, format-2 arms),
PDDL (syntax, unknown predicates, types, objects, arity, requirements, scene/problem
mismatches), plan JSON for `validate` (exit 1 with a `format` violation on stdout, which names
the action; exit 2 for an unreadable file) and for `render` (exit 2, naming the file and the
key), command-line options of `plan`, `check`, `render` and `bench`, bench suite and baseline
files, the file system (missing files, directories, devices, unreadable files: skipped when
chmod cannot make a file unreadable, as for root), and the combination errors the docs name.
A case marked `bug` is a misbehaviour found by the corpus: it is kept, as xfail(strict=True) with
the reason, so the test fails once it is fixed and the mark can go.

Other bad-input tests, not repeated here (with them, 150 + 34 + 47 + 38 + 13 = 282 cases):
tests/test_bad_input.py (34: non-finite scene numbers, option ranges, output paths, signals,
internal errors, overlaps at the start, YAML bombs, PDDL nesting), tests/test_scene.py (47 scene
syntax, schema and semantic errors, through load_scene), tests/test_unsupported_pddl.py (38
unsupported PDDL constructs), tests/test_bench.py (13 suite errors, through load_suite), and
tests/test_fuzz_inputs.py (property-based: scene values, plan documents).

Run alone: `.venv/bin/python -m pytest tests/test_bad_input_corpus.py` (about a minute); the
longest case, the largest memory and the slowest cases are printed at the end of the module.
"""
from __future__ import annotations

import contextlib
import os
import resource
import shutil
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from support import DOMAIN, PROBLEM, ROOT, SCENE1

WALL_S = 60.0
MEMORY_BYTES = 4 << 30
MAX_STDERR_LINES = 8

DATA = ROOT / "tests" / "data"
CORPUS = DATA / "corpus"
PLAN1 = CORPUS / "plan-1.json"  # a hand-made valid format-1 plan for the validator's scene
V_DOMAIN, V_PROBLEM, V_SCENE = DOMAIN, DATA / "validate-problem.pddl", DATA / "validate-scene.yaml"
ARM = ROOT / "domains" / "arm-hanoi"
ARM_DOMAIN, ARM_PROBLEM, ARM_SCENE = ARM / "domain.pddl", ARM / "problem.pddl", ARM / "scene.yaml"
D, P, S = str(DOMAIN), str(PROBLEM), str(SCENE1)
T = "{t}"  # the case's own folder, in arguments and words


# --- what a case is ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Edit:
    """A shipped file with textual replacements (each `old` must be there; the first is replaced)."""

    source: Path
    subs: tuple[tuple[str, str], ...]

    def text(self) -> str:
        text = self.source.read_text()
        for old, new in self.subs:
            assert old in text, (self.source, old)
            text = text.replace(old, new, 1)
        return text


DIR = object()  # a folder instead of a file


@dataclass(frozen=True)
class Case:
    id: str
    argv: tuple[str, ...]  # after `asymov`; {t} is the case's folder
    files: tuple[tuple[str, object], ...] = ()  # name in {t} -> str | bytes | Edit | DIR
    code: int = 2
    words: tuple[str, ...] = ()  # all in the message; {t} expanded
    at: tuple | None = None  # (file, marker or (marker, n) or None): "FILE:LINE:" of its first (n-th) line, or FILE
    stdout: bool = False  # the message is the verdict on stdout (validate's exit 1)
    wall: float = WALL_S
    memory: int = MEMORY_BYTES
    bug: str | None = None  # a misbehaviour: xfail(strict=True, reason=bug)
    unreadable: str | None = None  # chmod 000 this file first; skip the case where that does not stop reads
    skip: str | None = None  # a reason to skip here (a tool the case needs absent, or present)


CASES: list[Case] = []


def case(id, argv, *, files=(), **kw) -> None:
    CASES.append(Case(id, tuple(map(str, argv)), tuple(files), **kw))


def edit(source, *subs) -> Edit:
    return Edit(Path(source), tuple(subs))


def first_line(text: str) -> str:
    return next(l.strip() for l in text.splitlines() if l.strip())


# --- scene YAML: `asymov check` reads it (first error in the file, FILE:LINE: KEY: message) -----

SCENE_AT = f"{T}/scene.yaml"


PLAN_QUICK = ["--roadmap-cache", "off", "--time-limit", "5"]  # refused before any roadmap is built


def scene(id, old, new, key, words, marker=None, *, more=(), source=SCENE1, domain=D, problem=P, cmd="check", **kw):
    """A scene case: `source` with the replacement (and `more` of them), read by `cmd` with the
    GHTP-3 PDDL (or the given files); the message names the key and the marker's line."""
    marker = marker if marker is not None else first_line(new)
    argv = [cmd, domain, problem, SCENE_AT] + (PLAN_QUICK if cmd == "plan" else [])
    case(f"scene-{id}", argv, files=[("scene.yaml", edit(source, (old, new), *more))],
         words=tuple(w for w in (key, words) if w), at=("scene.yaml", marker), **kw)


def arm(id, old, new, key, words, marker=None, **kw):
    scene(f"arm-{id}", old, new, key, words, marker, source=ARM_SCENE, domain=ARM_DOMAIN, problem=ARM_PROBLEM, **kw)


WS = "workspace: {x: [0.0, 12.0], y: [0.0, 8.0]}"
START = "    start: {x: 6.0, y: 1.2, yaw: 0.0, purposes: [initial]}"
FOOT = "    footprint:\n      - box: {size: [1.0, 0.6, 0.5], at: [0.3, 0.0]}\n"
GRASP = "    radial: {reach: 1.8, samples: 16}"
PLANNER = "planner: {precompute: true, expansion: false}"
TRANSIT = "transit: {milestones: 600}"
OBSTACLES = "obstacles: []"
WALL = "obstacles:\n  - name: wall\n    pose: {x: 1.0, y: 1.0}\n    shape: {box: {size: [0.2, 0.2, 0.5]}}"

# syntax
scene("flow-not-closed", WS, "workspace: {x: [0.0, 12.0, y: [0.0, 8.0]}", "", "YAML syntax error", "workspace:")
scene("tab-indent", "    space: reeds-shepp", "\tspace: reeds-shepp", "", "YAML syntax error", "space: reeds-shepp")
scene("duplicate-top-key", OBSTACLES, "obstacles: []\nobstacles: [ ]", "obstacles", "duplicate key 'obstacles'",
      "obstacles: [ ]")
scene("complex-key", "version: 1", "? [a, b]\n: 1\nversion: 1", "", "a key must be a plain name, got [a, b]", "? [a, b]")
case("scene-null-document", ["check", D, P, SCENE_AT], files=[("scene.yaml", "~\n")],
     words=("expected a mapping",), at=("scene.yaml", "~"))
# wrong types
scene("workspace-string", WS, "workspace: big", "workspace", "expected a mapping, got 'big'")
scene("yaw-text", START, "    start: {x: 6.0, y: 1.2, yaw: north}", "robots[0].start.yaw",
      "expected a number, got 'north'")
scene("precompute-text", PLANNER, "planner: {precompute: yes please, expansion: false}", "planner.precompute",
      "expected true or false, got 'yes please'")
# unknown keys
scene("unknown-planner-key", PLANNER, "planner: {precompute: true, expansion: false, seed: 3}", "planner.seed",
      "unknown key 'seed'; allowed keys: precompute, expansion")
scene("unknown-obstacle-key", OBSTACLES, WALL + "\n    colour: red", "obstacles[0].colour", "unknown key 'colour'",
      "colour: red")
scene("unknown-start-key", START, "    start: {x: 6.0, y: 1.2, z: 0.5, yaw: 0.0}", "robots[0].start.z",
      "unknown key 'z'")
# missing keys (reported at the mapping that lacks them)
scene("missing-workspace", WS + "\n", "", "workspace", "missing required key 'workspace'", "version: 1")
scene("missing-start", START + "\n", "", "robots[0].start", "missing required key 'start'", "- name: R")
scene("missing-footprint", FOOT, "", "robots[0].footprint", "missing required key 'footprint'", "- name: R")
# references and names
scene("placement-unknown-object", OBSTACLES,
      "placements:\n  - name: table\n    x: 1.0\n    y: 1.0\n    objects: [S, Q]\n" + OBSTACLES,
      "placements[0].objects[1]", "unknown object 'Q'", "objects: [S, Q]")
scene("robot-not-in-problem", "  - name: R\n", "  - name: Q\n", "robots.Q",
      "scene robot 'Q' is linked to PDDL object 'Q', which problem.pddl does not declare", "- name: Q",
      more=[("  - robot: R", "  - robot: Q")])
scene("duplicate-stack", "  - name: stack-2\n", "  - name: stack-1\n", "stacks[1].name",
      "name 'stack-1' is already used by stacks[0] on line 24", ("- name: stack-1", 2))
scene("names-differ-by-case", "  - name: M\n", "  - name: s\n", "objects[1].name",
      "(as 'S': PDDL names ignore case)", "- name: s")
scene("two-grasp-kinds", GRASP, GRASP + "\n    top: {height: 0.1}", "grasps[0]",
      "give exactly one grasp kind: 'radial' or 'top'", "- robot: R")
scene("shape-and-shapes", OBSTACLES, WALL + "\n    shapes: [{box: {size: [0.1, 0.1, 0.1]}}]", "obstacles[0]",
      "give exactly one of 'shape' or 'shapes'", "- name: wall")
# limits
scene("expand-milestones-limit", TRANSIT, "transit: {milestones: 600, expand_milestones: 100001}",
      "roadmaps.transit.expand_milestones", "must be <= 100000 (a documented limit), got 100001")
scene("speed-limit", START + "\n", START + "\n    timing: {speed: 1001}\n", "robots[0].timing.speed",
      "must be <= 1000 (a documented limit), got 1001", "timing:")
case("scene-larger-than-10-mb", ["check", D, P, SCENE_AT],
     files=[("scene.yaml", SCENE1.read_text() + ("#" + "x" * 99 + "\n") * 101_000)],
     words=("the scene file is larger than 10 MB",), at=("scene.yaml", None))
# non-finite numbers
scene("obstacle-nan", OBSTACLES, WALL.replace("y: 1.0", "y: .nan"), "obstacles[0].pose.y",
      "expected a finite number, got nan", "pose:")
scene("stack-at-minus-inf", "at: [9.5, 4.0]", "at: [-.inf, 4.0]", "stacks[2].at[0]", "expected a finite number")
# outside the workspace
scene("placement-outside", OBSTACLES, "placements:\n  - name: table\n    x: 100.0\n    y: 1.0\n" + OBSTACLES,
      "placements.table", "(100, 1) is outside the workspace", "- name: table")
# found while the search starts (so `plan`, with a short time limit; refused in under a second)
scene("start-in-collision-plan", OBSTACLES, WALL.replace("x: 1.0, y: 1.0", "x: 6.0, y: 1.2"), "robots.R.start",
      "the start configuration of robot R (6, 1.2, 0) is in collision with the static obstacle(s) wall",
      "start: {x: 6.0", cmd="plan")
scene("start-in-collision-check", OBSTACLES, WALL.replace("x: 1.0, y: 1.0", "x: 6.0, y: 1.2"), "robots.R.start",
      "is in collision with the static obstacle(s) wall", "start: {x: 6.0")
# the messages' hints
scene("exponent-without-sign", "reach: 1.8", "reach: 1.0e308", "grasps[0].radial.reach", "1.0e+308")
scene("base-start-with-q", START, "    start: {x: 6.0, y: 1.2, yaw: 0.0, q: [1.0], purposes: [initial]}",
      "robots[0].start.q", "")

# format 2: arms, heights, top grasps
ARM_BASE = "      base: {x: 0.0, y: 0.0, z: 0.0}"
ARM_Q = "q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]"
ARM_TOP = "    top: {height: 0.015, samples: 4}"
JOINTS7 = "panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6"
arm("unknown-robot-name", "example-robot-data: panda", "example-robot-data: kuka", "robots[0].arm.example-robot-data",
    "must be one of: panda, panda_collision, ur3, ur5, ur10; got 'kuka'")
arm("missing-urdf", "example-robot-data: panda", "urdf: missing.urdf", "robots[0].arm.urdf",
    f"the URDF file was expected here and does not exist ({T}/missing.urdf)")
case("scene-arm-urdf-not-xml", ["check", ARM_DOMAIN, ARM_PROBLEM, SCENE_AT],
     files=[("scene.yaml", edit(ARM_SCENE, ("example-robot-data: panda", "urdf: bad.urdf"))),
            ("bad.urdf", "not xml\n")],
     words=("robots[0].arm.urdf", "a URDF (XML) file was expected", f"{T}/bad.urdf"), at=("scene.yaml", "urdf: bad.urdf"))
arm("missing-srdf", ARM_BASE, ARM_BASE + "\n      srdf: none.srdf", "robots[0].arm.srdf",
    "the SRDF file was expected here and does not exist", "srdf:")
arm("unknown-joint", ARM_BASE, ARM_BASE + "\n      joints: [panda_joint1, panda_joint9]", "robots[0].arm.joints[1]",
    "unknown joint 'panda_joint9'", "joints:")
arm("fixed-joint-moves", ARM_BASE, ARM_BASE + f"\n      joints: [{JOINTS7}, panda_hand_joint]",
    "robots[0].arm.joints[6]", "joint 'panda_hand_joint' is fixed: a moving joint must be revolute or prismatic",
    "joints:")
arm("moves-and-fixed", ARM_BASE, ARM_BASE + "\n      fixed: {panda_joint1: 0.0}", "robots[0].arm.fixed.panda_joint1",
    "joint 'panda_joint1' both moves and is fixed", "fixed:")
arm("unknown-ee", ARM_BASE, ARM_BASE + "\n      ee: panda_nose", "robots[0].arm.ee",
    "unknown end-effector frame 'panda_nose'", "ee:")
arm("start-q-length", ARM_Q, "q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571]", "robots[0].start.q",
    "expected 7 joint values", "start:")
arm("start-q-limits", ARM_Q, "q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 9.0]", "robots[0].start.q[6]",
    "9 is outside the limits of joint 'panda_joint7' [-2.8973, 2.8973]", "start:")
arm("radial-grasp-on-arm", ARM_TOP, "    radial: {reach: 0.5}", "grasps[0].radial",
    "a radial grasp is for a mobile base; robot 'R' is an arm (use top)")
arm("space-key", "    arm:\n", "    space: se2\n    arm:\n", "robots[0]",
    "an arm has no 'space', 'footprint' or 'turning_radius'", "- name: R")
arm("erd-and-urdf", "      example-robot-data: panda", "      example-robot-data: panda\n      urdf: x.urdf",
    "robots[0].arm", "give exactly one of 'example-robot-data' or 'urdf'", "arm:")
arm("in-version-1", "version: 2", "version: 1", "robots[0].arm",
    "an arm needs 'version: 2' at the top of the scene file", "arm:", more=[(", z: -0.05}", "}")])
arm("start-with-x-y-yaw", "start: {q:", "start: {x: 0.0, y: 0.0, yaw: 0.0, q:", "robots[0].start.x", "", "start:")
FETCH = ROOT / "domains" / "fetch"
for cmd in ("plan", "check"):  # a mobile base on an arm's base: the arm's start check finds it (a base is a prism to an arm)
    case(f"scene-mobile-base-under-an-arm-{cmd}",
         [cmd, ROOT / "domains" / "relay" / "domain.pddl", FETCH / "problem.pddl", SCENE_AT]
         + (PLAN_QUICK if cmd == "plan" else []),
         files=[("scene.yaml", edit(FETCH / "scene.yaml", ("start: {x: 1.5, y: 0.0, yaw: 3.14159,",
                                                           "start: {x: 0.0, y: 0.0, yaw: 3.14159,")))],
         words=("robots.P.start", "in collision with robot(s) F at their starts"),
         at=("scene.yaml", "start: {q:"))  # (the arm P is what the check is about)
scene("top-grasp-on-base", "version: 1", "version: 2", "grasps[0].top",
      "a top grasp is for an arm; robot 'R' is a mobile base (use radial)", "top:",
      more=[(GRASP, "    top: {height: 0.1}")])
scene("top-grasp-in-version-1", GRASP, "    top: {height: 0.1}", "grasps[0].top",
      "a top grasp needs 'version: 2' at the top of the scene file")
scene("stack-xyz-in-version-1", "at: [2.5, 4.0]", "at: [2.5, 4.0, 0.1]", "stacks[0].at",
      "a stack's height (a third coordinate of 'at') needs 'version: 2'")

# --- PDDL: `asymov check` ----------------------------------------------------------------------

def pddl(id, which, old, new, words, marker=None, **kw):
    name = f"{which}.pddl"
    source = DOMAIN if which == "domain" else PROBLEM
    argv = ["check", f"{T}/domain.pddl" if which == "domain" else D,
            f"{T}/problem.pddl" if which == "problem" else P, S]
    case(f"{which}-{id}", argv, files=[(name, edit(source, (old, new)))], words=(words,),
         at=(name, marker if marker is not None else first_line(new)), **kw)


PRE = "(on ?r ?p1) (belongs-to ?p1 ?r TI)"
PRE_LINE = ":precondition (and (on ?r ?p1)"
pddl("unbalanced", "domain", "(not (= ?p1 ?p2)))", "(not (= ?p1 ?p2))", "PDDL syntax error: unexpected ':effect'",
     ":effect (and (not (on ?r ?p1)) (on ?r ?p2)))")
pddl("unsupported-requirement", "domain", ":equality)", ":equality :timed-initial-literals)", "PDDL syntax error",
     ":requirements")
pddl("undeclared-predicate", "domain", PRE, "(onn ?r ?p1) (belongs-to ?p1 ?r TI)",
     "action TRANSIT: predicate 'onn' is not declared in :predicates", ":precondition")
pddl("unknown-variable", "domain", PRE, "(on ?q ?p1) (belongs-to ?p1 ?r TI)", "action TRANSIT: variable ?q is not a parameter",
     ":precondition")
pddl("arity", "domain", PRE, "(on ?r) (belongs-to ?p1 ?r TI)", "action TRANSIT: predicate 'on' takes 2 arguments, got 1",
     PRE_LINE.replace("(on ?r ?p1)", "(on ?r)"))
pddl("unknown-type", "domain", "(bigger_than ?d1 - support ?d2 - obj)", "(bigger_than ?d1 - suport ?d2 - obj)",
     "types ['suport'] of term Variable(d1) are not in available types")
  # (TA) or (PL): a set's order, PYTHONHASHSEED
pddl("type-declared-twice", "domain", "    robot support - locatable\n", "    robot support - locatable\n    robot - obj\n",
     "duplicate name 'robot' in typed list", "robot - obj")
pddl("duplicate-action", "domain", "(:action TRANSFER", "(:action TRANSIT", "TRANSIT", ("(:action TRANSIT", 2))
pddl("duplicate-predicate", "domain", "(:predicates", "(:predicates (on ?x - locatable)", "'on' is declared twice",
     "(on ?x - locatable ?p - position)")
pddl("unknown-object-init", "problem", "(on_top stack-2 floor-2)", "(on_top stack-2 floor-9)",
     ":init: 'floor-9' is neither a constant nor an object")
pddl("undeclared-predicate-init", "problem", "(on_top stack-2 floor-2)", "(on_top_of stack-2 floor-2)",
     ":init: predicate 'on_top_of' is not declared in :predicates")
pddl("arity-init", "problem", "(on_top stack-2 floor-2)", "(on_top stack-2)",
     ":init: predicate 'on_top' takes 2 arguments, got 1", "(on_top stack-2)")
pddl("unknown-object-goal", "problem", "(:goal (and (on_top stack-3 S)", "(:goal (and (on_top stack-3 Q)",
     ":goal: 'Q' is neither a constant nor an object")
pddl("object-of-unknown-type", "problem", "floor-1 floor-2 floor-3 - floor", "floor-1 floor-2 floor-3 - flor",
     "unknown type 'flor'")
pddl("other-domain", "problem", "(:domain ghtp)", "(:domain hanoi)",
     "problem is for domain 'hanoi', but the domain file defines 'ghtp'")
pddl("duplicate-object", "problem", "    S M B - obj", "    S M B S - obj", "duplicate name 'S'")
pddl("object-clashes-with-derived-name", "problem", "    S M B - obj", "    S M B P-R-TI-START - obj",
     "'p-r-ti-start' is a position name derived from the scene; rename that PDDL object")
case("problem-empty", ["check", D, f"{T}/problem.pddl", S], files=[("problem.pddl", "")],
     words=("PDDL syntax error",), at=("problem.pddl", None))
case("domain-is-a-scene", ["check", S, P, S], words=(f"{S}:1: PDDL syntax error",))
case("scene-is-a-domain", ["check", D, P, D], words=(f"{D}:2: YAML syntax error",))
case("problem-and-domain-swapped", ["check", P, D, S], words=(f"{P}:3: PDDL syntax error: unexpected 'problem'",))
case("domain-not-utf8", ["check", f"{T}/domain.pddl", P, S], files=[("domain.pddl", b"\xff\xfe(define")],
     words=(f"{T}/domain.pddl: cannot read: 'utf-8' codec can't decode",))
case("scene-not-utf8", ["check", D, P, SCENE_AT], files=[("scene.yaml", b"version: 1\n\xff\xfe")],
     words=(f"{T}/scene.yaml: cannot read scene file: 'utf-8' codec can't decode",))

# --- plan JSON: `asymov validate` (a document that is not a plan: exit 1, `format`, on stdout) ---

VALIDATE = ["validate", V_DOMAIN, V_PROBLEM, V_SCENE, f"{T}/plan.json"]
STATE0 = "[3.0, 2.6, 1.5707963267948966]"
TRANSIT0 = '"args": ["R", "P-R-TI-START", "P-R-TI-TA-S-STACK-1-2"]'
STEP0 = "action 0 (TRANSIT R P-R-TI-START P-R-TI-TA-S-STACK-1-2): "


def plan_json(id, old, new, words, code=1, *, marker=None, cmd=VALIDATE, **kw):
    """PLAN1 with a replacement, given to `validate` (exit 1: the verdict names the action on
    stdout) or `render`; exit 2 names {t}/plan.json (at the marker's line), unless marker is False."""
    case(f"{cmd[0]}-{id}", cmd, files=[("plan.json", edit(PLAN1, (old, new)))], code=code, words=tuple(words),
         stdout=code == 1, at=("plan.json", marker) if code == 2 and marker is not False else None, **kw)


plan_json("not-json", '"plan": [', '"plan": {', ["invalid JSON: Expecting property name"], 2,
          marker='{"action": "TRANSIT"')
case("validate-empty-file", VALIDATE, files=[("plan.json", "")], words=("invalid JSON: Expecting value",),
     at=("plan.json", None))
case("validate-top-level-list", VALIDATE, files=[("plan.json", "[1, 2]\n")], code=1, stdout=True,
     words=("invalid: format: the plan document must be a mapping with a 'plan' list",))
plan_json("solved-false", '"solved": true', '"solved": false', ["invalid: format: the plan document says solved: false"])
plan_json("solved-a-string", '"solved": true', '"solved": "yes"', ["invalid: format: 'solved' must be true or false, got 'yes'"])
plan_json("format-2-without-schedule", "asymov-plan/1", "asymov-plan/2",
          ["invalid: format: a asymov-plan/2 document needs a 'schedule' mapping"])
plan_json("unknown-format", "asymov-plan/1", "asymov-plan/9", ["format", "asymov-plan/9"], 2, marker=None)
plan_json("unknown-action", '"TRANSIT"', '"FLY"',
          ["invalid: format: action 0 (FLY R P-R-TI-START P-R-TI-TA-S-STACK-1-2): 'FLY' is not an action of the domain"])
plan_json("argument-count", TRANSIT0, '"args": ["R"]', ["invalid: format: action 0 (TRANSIT R): transit takes 3 arguments, got 1"])
plan_json("unknown-object", TRANSIT0, '"args": ["R", "P-R-TI-START", "P-R-TI-NOWHERE"]',
          ["invalid: symbolic: action 0 (TRANSIT R P-R-TI-START P-R-TI-NOWHERE): 'p-r-ti-nowhere' is not an object"])
plan_json("state-too-short", STATE0, "[3.0, 2.6]", ["invalid: format: " + STEP0 + "path state 0 is not 3 finite numbers: [3.0, 2.6]"])
plan_json("state-nan", STATE0, "[3.0, 2.6, NaN]", ["invalid: format: " + STEP0 + "path state 0 is not 3 finite numbers: [3.0, 2.6, nan]"])
case("validate-nested-too-deep", VALIDATE, files=[("plan.json", "[" * 100_000 + "]" * 100_000 + "\n")],
     words=("nested too deeply",), at=("plan.json", None))
case("validate-plan-is-a-directory", VALIDATE, files=[("plan.json", DIR)],
     words=("Invalid value for 'PLAN_JSON'", f"{T}/plan.json' is a directory"))
case("validate-plan-missing", VALIDATE, words=(f"{T}/plan.json: cannot read plan file: [Errno 2] No such file",))

# --- plan JSON: `asymov render` (every problem exit 2, naming the file and the key) ---------------

RENDER = ["render", f"{T}/plan.json", "--out", f"{T}/plan.png"]
R_PLAN = f"{T}/plan.json: "
plan_json("not-json", '"plan": [', '"plan": {', ["invalid JSON: Expecting property name"], 2,
          marker='{"action": "TRANSIT"', cmd=RENDER)
plan_json("unknown-format", "asymov-plan/1", "asymov-plan/9",
          [R_PLAN + "format: not an asymov-plan document: 'asymov-plan/9' is not one of"], 2, cmd=RENDER)
plan_json("state-nan", STATE0, "[3.0, 2.6, NaN]",
          [R_PLAN + "plan[0].motion.path[0]: not an asymov-plan document: a state with a value that is not a finite number"],
          2, cmd=RENDER, marker=False)
plan_json("state-size", STATE0, "[3.0, 2.6]",
          [R_PLAN + "plan[0].motion.path[1]: not an asymov-plan document: a state of 3 values where the plan's states have 2"],
          2, cmd=RENDER)
plan_json("unknown-action", '"TRANSIT"', '"FLY"', [R_PLAN, "plan[0]", "FLY"], 2, cmd=RENDER)
plan_json("scene-not-found", '"scene": "tests/data/validate-scene.yaml"', '"scene": "gone.yaml"',
          ["gone.yaml: scene file not found: the plan's inputs.scene is relative to where `asymov plan` ran; give --scene"],
          2, cmd=RENDER, marker=False)
case("render-nested-too-deep", RENDER, files=[("plan.json", "[" * 100_000 + "]" * 100_000 + "\n")],
     words=("nested too deeply",), at=("plan.json", None))
case("render-nothing-to-draw", ["render", PLAN1], words=("nothing to draw: give --out",))
case("render-gantt-of-format-1", ["render", PLAN1, "--gantt", f"{T}/g.png"],
     words=(f"{PLAN1}: has no schedule (format asymov-plan/1)",))
case("render-out-and-gantt-same-file", ["render", PLAN1, "--out", f"{T}/x.png", "--gantt", f"{T}/x.png"],
     words=(f"{T}/x.png: --out and --gantt name the same file",))
for where, path in (("missing-folder", f"{T}/nodir/x.png"), ("under-a-file", f"{T}/afile/x.png")):
    case(f"render-out-{where}", ["render", PLAN1, "--out", path], files=[("afile", "x\n")],
         words=(path, "--out"))

# --- command-line options ----------------------------------------------------------------------

PLAN = ["plan", D, P, S, "--roadmap-cache", "off"]
for opt, value, words in [
    ("--seed", "abc", "Invalid value for '--seed': 'abc' is not a valid integer range"),
    ("--seed", "2147483647", "Invalid value for '--seed': 2147483647 is not in the range 0<=x<=2147483646"),
    ("--time-limit", "0", "Invalid value for '--time-limit': expected a finite number of seconds > 0, got 0"),
    ("--improve", "-1", "Invalid value for '--improve': expected a finite number of seconds >= 0, got -1"),
    ("--max-steps", "-3", "Invalid value for '--max-steps': -3 is not in the range x>=1"),
    ("--task-planner", "nope", "Invalid value for '--task-planner': 'nope' is not one of 'auto', 'state-space', 'kairos', 'fast-downward', 'metric-ff'"),
]:
    case(f"plan-option{opt}-{value}", PLAN + [opt, value], words=(words,))
for id, opt, path, words in [
    ("json-under-a-file", "--json", f"{T}/afile/out.json",
     f"--json: cannot write {T}/afile/out.json: the directory {T}/afile is not a directory"),
    ("json-is-a-folder", "--json", T, f"Invalid value for '--json': File '{T}' is a directory"),
    ("plan-file-missing-folder", "--plan-file", f"{T}/nodir/plan.txt",
     f"--plan-file: cannot write {T}/nodir/plan.txt: the directory {T}/nodir does not exist"),
    ("trajectories-under-a-file", "--trajectories-csv", f"{T}/afile/t.csv",
     f"--trajectories-csv: cannot write {T}/afile/t.csv: the directory {T}/afile is not"),
    ("render-txt", "--render", f"{T}/plan.txt", f"{T}/plan.txt: cannot render to '.txt'"),
    ("render-html-planar", "--render", f"{T}/plan.html", f"{T}/plan.html: cannot render to '.html'"),
]:
    case(f"plan-output-{id}", PLAN + [opt, path], files=[("afile", "x\n")], words=(words,))
case("plan-unknown-option", PLAN + ["--foo"], words=("No such option '--foo'",))
case("plan-option-without-value", PLAN + ["--json"], words=("Option '--json' requires an argument",))
case("plan-missing-argument", ["plan", D, P], words=("Missing argument 'SCENE'",))
case("plan-extra-argument", ["plan", D, P, S, "extra"], words=("Got unexpected extra argument (extra)",))
case("unknown-command", ["plna"], words=("No such command 'plna'. Did you mean 'plan'?",))
case("check-task-planner-unknown", ["check", D, P, S, "--task-planner", "nope"],
     words=("Invalid value for '--task-planner': 'nope' is not one of",))
_FF = os.environ.get("METRIC_FF") or shutil.which("ff")
for cmd in ("plan", "check"):
    case(f"{cmd}-task-planner-missing-backend", [cmd, D, P, S, "--task-planner", "metric-ff"]
         + (PLAN_QUICK if cmd == "plan" else []), code=3,
         words=("asymov: error: metric-ff: no binary: set METRIC_FF=/path/to/ff or put `ff` on PATH",),
         skip=f"Metric-FF is installed here ({_FF})" if _FF else None)

# --- bench: suites, baselines, options ------------------------------------------------------------

SUITE = f"""\
suite: s
runs: 1
domain: d.pddl
problem: p.pddl
command: [{sys.executable}, -c, "pass"]
instances:
  - id: 1
    scene: one.yaml
"""
SUITE_FILES = [("d.pddl", ""), ("p.pddl", ""), ("one.yaml", "")]
SUITE_AT = f"{T}/suite.yaml"


def bench(id, argv=(), suite=SUITE, words=(), marker=None, *, more=(), code=2, **kw):
    """`asymov bench SUITE --out {t}/out ARGV`; the suite's runs are a Python doing nothing.
    `marker`: the suite line the message names (None: only the file; False: not the suite)."""
    at = ("suite.yaml", marker) if marker is not False else None
    files = SUITE_FILES + ([("suite.yaml", suite)] if suite is not None else []) + list(more)
    case(f"bench-{id}", ["bench", SUITE_AT, "--out", f"{T}/out", *argv], files=files, code=code, words=tuple(words),
         at=at, **kw)


bench("suite-missing", suite=None, words=["cannot read suite file"])
bench("suite-empty", suite="# nothing\n", words=["the suite file is empty"])
bench("suite-unknown-key", suite=SUITE.replace("runs: 1", "runs: 1\ntimeout: 5"),
      words=["timeout: unknown key 'timeout'; allowed keys:"], marker="timeout: 5")
bench("suite-no-instances", suite="suite: s\ninstances: []\n", words=["instances: expected a non-empty list of instances"],
      marker="instances: []")
bench("suite-empty-command", suite=SUITE.replace(f'[{sys.executable}, -c, "pass"]', "[]"), words=["command: must not be empty"],
      marker="command: []")
bench("suite-time-limit-zero", suite=SUITE.replace("runs: 1", "runs: 1\ntime_limit_s: 0"),
      words=["time_limit_s: must be > 0, got 0"], marker="time_limit_s")
bench("suite-kill-after-nan", suite=SUITE.replace("runs: 1", "runs: 1\nkill_after_s: .nan"),
      words=["kill_after_s", "finite"], marker="kill_after_s")
bench("suite-complex-key", suite=SUITE.replace("runs: 1", "? [a, b]\n: 1\nruns: 1"), words=["[a, b]"], marker="? [a, b]")
bench("suite-nested-too-deep", suite="suite: s\ninstances: " + "[" * 100_000 + "]" * 100_000 + "\n",
      words=["nested too deeply"], marker="instances:")
_BOMB = "\n".join(["a0: &a0 [1, 2, 3, 4, 5, 6, 7, 8, 9]"]
                  + [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 10)])
bench("suite-alias-bomb", suite=SUITE + _BOMB + "\n", words=["aliases"], marker=None, wall=15.0)  # a hang guard (it once ran 60 s and more): refused in about 1 s
bench("unknown-instance", ["--instances", "7"], words=["instances: no instance 7 in this suite; its instances: 1"],
      marker="instances:")
bench("instances-empty", ["--instances", ","], words=["--instances: expected instance ids such as 1,2"], marker=False)
bench("runs-zero", ["--runs", "0"], words=["Invalid value for '--runs': 0 is not in the range x>=1"], marker=False)
bench("executor-unknown", ["--executor", "slurm"], words=["Invalid value for '--executor': 'slurm' is not one of"],
      marker=False)
bench("address-without-ray", ["--address", "127.0.0.1:1"], words=["--address needs --executor ray"], marker=False)
bench("baseline-missing", ["--check", f"{T}/nobase.json"], words=[f"{T}/nobase.json: cannot read the baseline"],
      marker=False)
for id, text, words in [("baseline-wrong-format", '{"format": "x"}\n', f"{T}/base.json: not a bench summary"),
                        ("baseline-without-instances", '{"format": "asymov-bench-summary/1"}\n',
                         f"{T}/base.json: instances")]:
    bench(id, ["--check", f"{T}/base.json"], words=[words], marker=False, more=[("base.json", text)],
          )
bench("out-is-a-file", ["--out", f"{T}/afile"], words=[f"Invalid value for '--out': Directory '{T}/afile' is a file"],
      marker=False, more=[("afile", "x\n")])
bench("out-under-a-file", ["--out", f"{T}/afile/out"],
      words=[f"{T}/afile/out: cannot write the outputs: [Errno 20] Not a directory"], marker=False,
      more=[("afile", "x\n")])
case("bench-suite-is-a-directory", ["bench", T], words=(f"Invalid value for 'SUITE': File '{T}' is a directory",))

# --- the file system ---------------------------------------------------------------------------

case("fs-domain-missing", ["check", f"{T}/none.pddl", P, S], words=(f"{T}/none.pddl: file not found",))
case("fs-scene-missing", ["check", D, P, f"{T}/none.yaml"],
     words=(f"{T}/none.yaml: cannot read scene file: [Errno 2] No such file or directory",))
case("fs-scene-is-a-directory", ["check", D, P, SCENE_AT], files=[("scene.yaml", DIR)],
     words=(f"Invalid value for 'SCENE': File '{T}/scene.yaml' is a directory",))
case("fs-scene-dev-null", ["check", D, P, "/dev/null"], words=("/dev/null: a scene file was expected, and this is not a regular file",))
for what, argv in (("scene", ["check", D, P, "/dev/zero"]), ("domain", ["check", "/dev/zero", P, S]),
                   ("plan-json", ["validate", V_DOMAIN, V_PROBLEM, V_SCENE, "/dev/zero"])):
    case(f"fs-{what}-dev-zero", argv, words=("/dev/zero",), memory=1 << 30, wall=20.0)
for what, argv in (("scene", ["check", D, P, SCENE_AT]), ("domain", ["check", f"{T}/domain.pddl", P, S])):
    name = "scene.yaml" if what == "scene" else "domain.pddl"
    case(f"fs-{what}-unreadable", argv, files=[(name, edit(SCENE1 if what == "scene" else DOMAIN))],
         words=(f"Invalid value for '{what.upper()}': File '{T}/{name}' is not readable",), unreadable=name)

N_BUGS = sum(c.bug is not None for c in CASES)
assert len(CASES) >= 100 and len({c.id for c in CASES}) == len(CASES), [c.id for c in CASES]
assert f"{len(CASES)} cases" in __doc__ and f"{N_BUGS} of them xfail" in __doc__, f"update the docstring's counts: {len(CASES)} cases, {N_BUGS} of them xfail"


# --- the harness -------------------------------------------------------------------------------

@dataclass
class Run:
    code: int | None
    stdout: str
    stderr: str
    seconds: float
    peak_rss: int  # bytes
    killed: bool


def run_bounded(argv: list[str], wall: float, memory: int) -> Run:
    """`asymov ARGV` in its own session with RLIMIT_AS = memory; killed (the whole group) after
    `wall` seconds; its peak RSS from wait4."""

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (memory, memory))

    t0 = time.monotonic()
    p = subprocess.Popen([sys.executable, "-m", "asymov_ompl.cli", *argv], cwd=ROOT, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, preexec_fn=limit, start_new_session=True)
    killed = threading.Event()

    def kill():
        killed.set()
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass

    timer = threading.Timer(wall, kill)
    timer.start()
    chunks: dict[str, bytes] = {}
    readers = [threading.Thread(target=lambda n=n, f=f: chunks.__setitem__(n, f.read()))
               for n, f in (("out", p.stdout), ("err", p.stderr))]
    for r in readers:
        r.start()
    for r in readers:
        r.join()
    _, status, usage = os.wait4(p.pid, 0)
    timer.cancel()
    p.returncode = os.waitstatus_to_exitcode(status)  # reaped here: Popen must not wait again
    p.stdout.close()
    p.stderr.close()
    return Run(None if killed.is_set() else p.returncode, chunks["out"].decode(errors="replace"),
               chunks["err"].decode(errors="replace"), time.monotonic() - t0, usage.ru_maxrss * 1024, killed.is_set())


def materialise(c: Case, folder: Path) -> None:
    for name, content in c.files:
        path = folder / name
        if content is DIR:
            path.mkdir()
        elif isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content.text() if isinstance(content, Edit) else content)


def line_of(path: Path, marker: str | tuple[str, int]) -> int:
    """The line of the marker's first (or n-th) occurrence."""
    text, n = marker if isinstance(marker, tuple) else (marker, 1)
    for i, line in enumerate(path.read_text().splitlines(), 1):
        if text in line:
            n -= 1
            if n == 0:
                return i
    raise AssertionError(f"marker {marker!r} not in {path}")


MEASURED: dict[str, tuple[float, int]] = {}


@pytest.fixture(scope="module", autouse=True)
def _summary(request):
    yield
    if not MEASURED:
        return
    bugs = {c.id for c in CASES if c.bug}
    lines = [f"bad-input corpus: {len(MEASURED)} cases run of {len(CASES)} ({N_BUGS} marked as bugs); "
             f"{sum(s for s, _ in MEASURED.values()):.1f} s in the children"]
    for label, ids in (("all cases", set(MEASURED)), ("cases not marked as bugs", set(MEASURED) - bugs)):
        got = {k: v for k, v in MEASURED.items() if k in ids}
        if got:
            slow = sorted(got.items(), key=lambda kv: -kv[1][0])
            big = max(got.items(), key=lambda kv: kv[1][1])
            lines.append(f"  {label}: longest {slow[0][0]} {slow[0][1][0]:.2f} s (then "
                         + ", ".join(f"{k} {s:.2f} s" for k, (s, _) in slow[1:4])
                         + f"); largest peak RSS {big[0]} {big[1][1] / 2**20:.0f} MiB")
    reporter = request.config.pluginmanager.get_plugin("terminalreporter")
    capture = request.config.pluginmanager.get_plugin("capturemanager")
    with capture.global_and_fixture_disabled() if capture is not None else contextlib.nullcontext():
        for line in lines:
            if reporter is not None:
                reporter.write_line(line)
            else:
                print(line, file=sys.__stderr__)


def _param(c: Case):
    marks = [pytest.mark.xfail(strict=True, reason=c.bug)] if c.bug else []
    if c.skip:
        marks.append(pytest.mark.skip(reason=c.skip))
    return pytest.param(c, id=c.id, marks=marks)


@pytest.mark.parametrize("c", [_param(c) for c in CASES])
def test_bad_input_is_refused_with_its_code_and_a_located_message(c: Case, tmp_path):
    folder = tmp_path / "case"  # a fixed name: the messages of a case are the same every run
    folder.mkdir()
    materialise(c, folder)
    if c.unreadable:
        target = folder / c.unreadable
        target.chmod(0)
        try:
            target.open("rb").close()
            pytest.skip("chmod 000 does not stop this user from reading the file (root)")
        except PermissionError:
            pass
    t = str(folder)
    argv = [a.replace(T, t) for a in c.argv]
    r = run_bounded(argv, c.wall, c.memory)
    MEASURED[c.id] = (r.seconds, r.peak_rss)
    shown = f"$ asymov {' '.join(argv)}\n-> exit {r.code} in {r.seconds:.2f} s\n--- stdout\n{r.stdout[-2000:]}\n--- stderr\n{r.stderr[-3000:]}"
    assert not r.killed, f"still running after {c.wall:g} s\n{shown}"
    assert r.peak_rss < c.memory, shown
    assert "Traceback" not in r.stderr, shown
    assert r.code == c.code, shown
    assert len(r.stderr.splitlines()) <= MAX_STDERR_LINES, shown
    message = r.stdout if c.stdout else r.stderr
    for w in c.words:
        assert w.replace(T, t) in message, f"missing {w.replace(T, t)!r}\n{shown}"
    if c.at is not None:
        name, marker = c.at
        path = folder / name
        where = f"{path}:{line_of(path, marker)}:" if marker is not None else str(path)
        assert where in message, f"missing the location {where!r}\n{shown}"
    if c.code in (2, 3):  # the error line itself, as docs/cli.md writes it (click's own for usage errors)
        assert any(l.startswith(("asymov: error:", "Error:")) for l in r.stderr.splitlines()), shown
