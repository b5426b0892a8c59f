"""Bad input and hostile conditions, as a user meets them: each case gets its documented exit code
and a located one-line message, never a traceback; a finished plan is never lost to an output
path; Ctrl-C and SIGTERM stop cleanly. (A start of the corpus issue 15 asks for.)"""
import json
import os
import signal
import subprocess
import sys

import pytest

from support import DOMAIN, PROBLEM, ROOT, SCENE1, asymov

SCENE_TEXT = SCENE1.read_text()


def scene(tmp_path, old, new):
    assert old in SCENE_TEXT
    path = tmp_path / "scene.yaml"
    path.write_text(SCENE_TEXT.replace(old, new, 1))
    return path


SCENE_CASES = [  # (replace, by, key in the message, words)
    ("turning_radius: 0.8", "turning_radius: .nan", "robots[0].turning_radius", "expected a finite number, got nan"),
    ("turning_radius: 0.8", "turning_radius: .inf", "robots[0].turning_radius", "expected a finite number, got inf"),
    ("x: [0.0, 12.0]", "x: [0.0, .inf]", "workspace.x[1]", "expected a finite number"),
    ("reach: 1.8", "reach: -.inf", "grasps[0].radial.reach", "expected a finite number"),
    ("start: {x: 6.0,", "start: {x: 60.0,", "robots.R.start", "(60, 1.2) is outside the workspace"),
    ("start: {x: 6.0, y: 1.2, yaw: 0.0", "start: {x: 6.0, y: 1.2, yaw: .nan", "robots[0].start.yaw",
     "expected a finite number"),
    ("transit: {milestones: 600}", "transit: {milestones: 600, resolution: 1.0e-300}",
     "roadmaps.transit.resolution", "must be >= 0.001, got 1e-300"),
    ("turning_radius: 0.8", "turning_radius: 1.0e-300", "robots[0].turning_radius", "must be >= 0.001"),
]


@pytest.mark.parametrize("old, new, key, words", SCENE_CASES)
def test_scene_numbers_that_mean_nothing_are_bad_input(tmp_path, old, new, key, words):
    r = asymov("plan", DOMAIN, PROBLEM, scene(tmp_path, old, new), "--roadmap-cache", "off", timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "Traceback" not in r.stderr and key in r.stderr and words in r.stderr
    assert "scene.yaml:" in r.stderr  # the file and its line


OPTION_CASES = [  # (options, words)
    (["--seed", "-1"], "'--seed': -1 is not in the range 0<=x<=2147483646"),
    (["--seed", "18446744073709551616"], "is not in the range"),
    (["--time-limit", "nan"], "'--time-limit': expected a finite number of seconds > 0, got nan"),
    (["--time-limit", "-5"], "expected a finite number of seconds > 0, got -5"),
    (["--time-limit", "inf"], "expected a finite number of seconds > 0"),
    (["--max-steps", "0"], "'--max-steps': 0 is not in the range x>=1"),
    (["--json", "/nonexistent-dir/out.json"], "--json: cannot write /nonexistent-dir/out.json: the directory "
                                              "/nonexistent-dir does not exist"),
    (["--plan-file", str(SCENE1 / "plan.txt")], f"--plan-file: cannot write {SCENE1}/plan.txt: the directory "
                                                f"{SCENE1} is not a directory"),
    (["--render", "/nonexistent-dir/plan.png"], "--render: cannot write /nonexistent-dir/plan.png"),
    (["--trajectories-csv", "/tmp"], "'--trajectories-csv': File '/tmp' is a directory"),
]


@pytest.mark.parametrize("options, words", OPTION_CASES)
def test_bad_options_and_output_paths_fail_before_the_search(options, words):
    r = asymov("plan", DOMAIN, PROBLEM, SCENE1, "--roadmap-cache", "off", *options, timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert words in r.stderr and "Traceback" not in r.stderr
    assert r.stdout == ""  # nothing planned: the problem was said before any search


def test_an_output_that_fails_after_the_search_loses_neither_the_plan_nor_the_others(tmp_path, capsys):
    """The directory of --plan-file vanishes during the search: the JSON is still written, the
    plan is reported, and the failure named."""
    from asymov_ompl.cli.commands import _write_outputs

    doc = {"format": "asymov-plan/1", "solved": True, "inputs": {}, "plan": [], "stats": {}}
    out = tmp_path / "out.json"
    failed = _write_outputs(doc, None, {"--plan-file": str(tmp_path / "gone" / "plan.txt"), "--json": str(out)})
    assert failed == ["--plan-file"]
    assert json.loads(out.read_text()) == doc
    err = capsys.readouterr().err
    assert f"asymov: error: --plan-file: could not write {tmp_path}/gone/plan.txt" in err
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]  # no temporary file left behind


@pytest.mark.parametrize("signum, code, word", [(signal.SIGINT, 130, "interrupted"),
                                                (signal.SIGTERM, 143, "terminated")])
def test_a_signal_stops_the_run_with_one_line_and_its_code(tmp_path, signum, code, word):
    env = dict(os.environ, TMPDIR=str(tmp_path))
    p = subprocess.Popen([sys.executable, "-m", "asymov_ompl.cli", "plan", DOMAIN, ROOT / "domains/ghtp4/problem.pddl",
                          ROOT / "domains/ghtp4/scene.yaml", "--roadmap-cache", "off", "--json", tmp_path / "out.json",
                          "--verbose"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT, env=env)
    seen = []
    for line in p.stderr:  # the search reports every 10 steps: send the signal in the middle of it
        seen.append(line)
        if line.startswith("step "):
            break
    p.send_signal(signum)
    out, err = p.communicate(timeout=120)
    err = "".join(seen) + err
    assert p.returncode == code, err
    assert f"asymov: {word}: stopped before the end; nothing was written" in err
    assert "Traceback" not in err and out == ""
    assert list(tmp_path.iterdir()) == []  # no JSON, no temporary files


def test_an_unexpected_exception_is_an_internal_error_not_no_plan():
    code = ("import sys, asymov_ompl.planning as P\n"
            "def boom(*a, **k): raise RuntimeError('injected')\n"
            "P.run_plan = boom\n"
            "from asymov_ompl.cli import entry\n"
            f"sys.argv = ['asymov', 'plan', {str(DOMAIN)!r}, {str(PROBLEM)!r}, {str(SCENE1)!r}]\n"
            "entry()\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 4, r.stderr
    assert r.stderr.startswith("asymov: internal error: RuntimeError: injected (a bug: please report it")


def test_an_atom_of_the_wrong_type_in_the_problem_is_located(tmp_path):
    problem = tmp_path / "problem.pddl"
    text = PROBLEM.read_text()
    assert "(bigger_than M S)" in text
    problem.write_text(text.replace("(bigger_than M S)", "(bigger_than stack-1 S)"))
    line = next(i for i, l in enumerate(problem.read_text().splitlines(), 1) if "(bigger_than stack-1 S)" in l)
    r = asymov("plan", DOMAIN, problem, SCENE1, "--roadmap-cache", "off", timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert f"problem.pddl:{line}: :init: (bigger_than stack-1 S): argument 1 of 'bigger_than' must be of " \
           f"type 'support', but 'stack-1' is 'position_type'" in r.stderr


@pytest.mark.parametrize("edits, words", [
    ([("at: [6.0, 4.0]", "at: [3.2, 4.0]"), ("    initial: stack-1-2", "    initial: stack-2-1")],
     "objects.M.initial: object M at stack-2-1 overlaps object(s) B at their initial placements"),
    ([("at: [2.5, 4.0]", "at: [0.5, 4.0]")], "object B at stack-1-1 reaches outside the workspace"),
])
def test_objects_overlapping_at_the_start_are_bad_input(tmp_path, edits, words):
    text = SCENE_TEXT
    for old, new in edits:
        assert old in text
        text = text.replace(old, new, 1)
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    r = asymov("plan", DOMAIN, PROBLEM, path, "--roadmap-cache", "off", timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert words in r.stderr and "Traceback" not in r.stderr


def test_an_object_overlapping_a_wall_at_the_start_is_bad_input(tmp_path):
    text = (ROOT / "domains/ghtp3/scene-3.yaml").read_text()
    old = "stack-2\n    at: [6.0, 4.0]"
    assert old in text
    path = tmp_path / "scene.yaml"
    path.write_text(text.replace(old, "stack-2\n    at: [6.0, 2.5]").replace("    initial: stack-1-1", "    initial: stack-2-1"))
    r = asymov("plan", DOMAIN, PROBLEM, path, "--roadmap-cache", "off", timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert "object B at stack-2-1 overlaps the obstacle(s) wall-south" in r.stderr


def _bomb(levels: int = 9) -> str:
    lines = ["a0: &a0 [1, 2, 3, 4, 5, 6, 7, 8, 9]"]
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, levels + 1)]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("text, words", [
    (_bomb(), "the scene expands to more than 200000 values (YAML aliases used over and over?)"),
    ("version: 1\nworkspace: " + "[" * 100000 + "]" * 100000 + "\n", "the YAML is nested too deeply"),
    (SCENE_TEXT.replace("levels: 3", "levels: 50000000", 1), "stacks[0].levels: must be <= 1000"),
    (SCENE_TEXT.replace("samples: 16", "samples: 100000000", 1), "grasps[0].radial.samples: must be <= 3600"),
    (SCENE_TEXT.replace("milestones: 600", "milestones: 1000000000", 1), "must be <= 200000"),
])
def test_scenes_that_would_exhaust_memory_or_time_are_refused_at_once(tmp_path, text, words):
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    r = asymov("check", DOMAIN, PROBLEM, path, timeout=60)
    assert r.returncode == 2, r.stdout + r.stderr
    assert words in r.stderr and "Traceback" not in r.stderr


def test_a_cache_that_cannot_be_written_is_a_warning_and_a_cache_that_is_a_file_an_error(tmp_path):
    scene = tmp_path / "scene-1.yaml"
    scene.write_text(SCENE_TEXT)
    (tmp_path / ".asymov-cache").write_text("not a folder")
    r = asymov("plan", DOMAIN, PROBLEM, scene, "--seed", 1, "--quiet", timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stderr.count("cannot write the roadmap cache") == 1 and "planning without it" in r.stderr
    r = asymov("plan", DOMAIN, PROBLEM, SCENE1, "--roadmap-cache", tmp_path / ".asymov-cache", timeout=60)
    assert r.returncode == 2 and "--roadmap-cache:" in r.stderr and "is a file" in r.stderr


@pytest.mark.parametrize("which", ["domain", "problem"])
def test_pddl_nested_too_deep_is_bad_input_at_its_line(tmp_path, which):
    """100 000 nested (and ...: the readers recurse; refused at the line where the nesting gets too
    deep, not a RecursionError (exit 4) nor a task-planner failure (exit 3)."""
    n = 100_000
    domain, problem = DOMAIN.read_text(), PROBLEM.read_text()
    if which == "domain":
        domain = domain.replace(":precondition (and (on ?r ?p1)", ":precondition (and " + "(and " * n
                                + "(on ?r ?p1)" + ")" * n, 1)
    else:
        problem = problem.replace("(:goal (and (on_top stack-3 S)", "(:goal (and " + "(and " * n
                                  + "(on_top stack-3 S)" + ")" * n, 1)
    d, p = tmp_path / "domain.pddl", tmp_path / "problem.pddl"
    d.write_text(domain)
    p.write_text(problem)
    r = asymov("check", d, p, SCENE1)
    assert r.returncode == 2, r.stderr
    bad = d if which == "domain" else p
    line = next(i for i, l in enumerate(bad.read_text().splitlines(), 1) if "(and (and (and" in l)
    assert f"{bad}:{line}: parentheses nested deeper than 64 levels" in r.stderr


def test_a_variable_named_as_a_constant_is_explained_at_its_line(tmp_path):
    """The PDDL parser takes ?pl and the constant PL for one name typed twice; the message says
    so, and what to do, at the line of the variable (it named the first quoted type's line)."""
    root = ROOT / "domains" / "warehouse"
    text = (root / "domain.pddl").read_text()
    old = "?b - drum ?spot - position\n                 ?slot - position_type)\n    :precondition (and (composed ?rb ?r ?b)\n                       (on ?r ?p) (on ?b ?spot)"
    assert old in text
    bad = tmp_path / "domain.pddl"
    bad.write_text(text.replace(old, old.replace("?spot", "?pl")).replace(
        "(belongs-to ?spot ?b PL) (belongs-to ?g ?rb TA)", "(belongs-to ?pl ?b PL) (belongs-to ?g ?rb TA)", 1))
    line = next(i for i, t in enumerate(bad.read_text().splitlines(), 1) if "?pl - position" in t)
    r = asymov("check", bad, root / "problem.pddl", root / "scene.yaml")
    assert r.returncode == 2, r.stdout + r.stderr
    assert f"domain.pddl:{line}: " in r.stderr and "?pl and the constant PL" in r.stderr
    assert "rename the variable" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize("old, new, key, close", [
    ("turning_radius: 0.8", "turning_radus: 0.8", "robots[0].turning_radus", "turning_radius"),  # a required key
    ("size: [1.0, 0.6, 0.5]", "sise: [1.0, 0.6, 0.5]", "robots[0].footprint[0].box.sise", "size"),
    ("yaw: 0.0, purposes", "yw: 0.0, purposes", "robots[0].start.yw", "yaw"),  # a mobile base's start needs yaw
    ("shape: {cylinder: {radius: 0.2,", "shap: {cylinder: {radius: 0.2,", "objects[0].shap", "shape"),  # shape or shapes
    ("radial: {reach", "radail: {reach", "grasps[0].radail", "radial"),  # one grasp kind
    ("version: 1", "verison: 1", "verison", "version"),
])
def test_a_misspelt_key_is_named_at_its_own_line_with_the_key_it_is_close_to(tmp_path, old, new, key, close):
    """A misspelt key also leaves its mapping without the key it meant: the message names the
    typo where it stands and what it is close to, not the mapping's missing key at its first line."""
    path = scene(tmp_path, old, new)
    line = next(i for i, t in enumerate(path.read_text().splitlines(), 1) if new in t)
    typo = new.split(":")[0]
    for command in (["check"], ["plan", "--roadmap-cache", "off"]):
        r = asymov(*command, DOMAIN, PROBLEM, path, timeout=60)
        assert r.returncode == 2, r.stdout + r.stderr
        assert f"scene.yaml:{line}: {key}: unknown key '{typo}'; allowed keys: " in r.stderr
        assert r.stderr.endswith(f"; did you mean '{close}'?\n"), r.stderr
        assert "missing" not in r.stderr and "exactly one" not in r.stderr


@pytest.mark.parametrize("version_2, old, new, unknown, allowed", [
    (False, "    space: reeds-shepp\n", "    space: reeds-shepp\n    wheelbase: 2\n", "wheelbase",
     "name, pddl, space, turning_radius, footprint, timing, start"),
    (False, "start: {x: 6.0,", "start: {z: 0.0, x: 6.0,", "z", "x, y, yaw, purposes"),
    (False, "  - robot: R\n", "  - robot: R\n    hand: left\n", "hand", "robot, objects, radial"),
    (False, "obstacles: []", "obstacles: [{name: w, pose: {x: 1, y: 1, h: 0}, shape: {sphere: {radius: 0.1}}}]",
     "h", "x, y, yaw"),
    (True, "    timing:", "    wheelbase: 2\n    timing:", "wheelbase",
     "name, pddl, space, turning_radius, footprint, timing, start, arm"),
    (True, "  - robot: R\n", "  - robot: R\n    hand: left\n", "hand", "robot, objects, radial, top"),
])
def test_the_allowed_keys_offered_are_those_of_the_files_version(tmp_path, version_2, old, new, unknown, allowed):
    """Arms, top grasps, an arm's start q and an obstacle's height are scene format 2: a version-1
    file is not offered them (it would then be told they need 'version: 2')."""
    if version_2:
        root = ROOT / "domains" / "arm-hanoi"
        text, domain, problem = (root / "scene.yaml").read_text(), root / "domain.pddl", root / "problem.pddl"
        assert old in text
        path = tmp_path / "scene.yaml"
        path.write_text(text.replace(old, new, 1))
    else:
        path, domain, problem = scene(tmp_path, old, new), DOMAIN, PROBLEM
    r = asymov("check", domain, problem, path, timeout=60)
    assert r.returncode == 2, r.stdout + r.stderr
    assert r.stderr.endswith(f": unknown key '{unknown}'; allowed keys: {allowed}\n"), r.stderr


def test_a_placement_no_object_fits_is_warned_about(tmp_path):
    """Stack-2 moved into wall-south, with nothing on it at the start: not an error (no object
    starts there), but every level is unusable and the run says so, at the stack's line."""
    text = (ROOT / "domains/ghtp3/scene-3.yaml").read_text()
    old = "stack-2\n    at: [6.0, 4.0]"
    assert old in text
    path = tmp_path / "scene.yaml"
    path.write_text(text.replace(old, "stack-2\n    at: [6.0, 2.2]"))
    line = text.splitlines().index("  - name: stack-2") + 1
    r = asymov("check", DOMAIN, PROBLEM, path, timeout=120)
    assert r.returncode == 0, r.stdout + r.stderr
    for level in (1, 2, 3):
        assert (f"asymov: warning: {path}:{line}: placement stack-2-{level}: every object that may be put there "
                f"(B, M, S) overlaps the obstacle(s) wall-south, so it can never be used") in r.stderr
    fine = asymov("check", DOMAIN, PROBLEM, ROOT / "domains/ghtp3/scene-3.yaml", timeout=120)
    assert fine.returncode == 0 and "warning" not in fine.stderr


def test_two_robots_starting_on_top_of_each_other_is_bad_input(tmp_path):
    """GHTP-3 with two fork-lifts, R2 started 0.4 m behind R: a run searched its whole time limit
    and said only that R2 blocked R's motions. Now the later robot's start is named, exit 2."""
    text = (ROOT / "domains/ghtp3-two/scene.yaml").read_text()
    old = "start: {x: 9.5, y: 1.2, yaw: 3.14159265"
    assert old in text
    path = tmp_path / "scene.yaml"
    path.write_text(text.replace(old, "start: {x: 6.4, y: 1.2, yaw: 3.14159265"))
    line = next(i for i, s in enumerate(path.read_text().splitlines(), 1) if "x: 6.4" in s)
    r = asymov("check", DOMAIN, ROOT / "domains/ghtp3-two/problem.pddl", path, timeout=120)
    assert r.returncode == 2, r.stdout + r.stderr
    assert (f"{path}:{line}: robots.R2.start: the start configuration of robot R2 is in collision with robot(s) R "
            f"at their starts") in r.stderr
