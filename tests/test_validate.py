"""The independent validator accepts a hand-made valid plan and rejects each kind of mistake.

Scene (tests/data/validate-scene.yaml): R grasps S on stack-1 (above B) from the south, then
reverses along one arc of radius 2 about (5, 3.4) by a quarter turn, which brings S over stack-2.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from asymov_ompl.errors import InputError
from asymov_ompl.checker.validate import load_inputs, validate_files, validate_plan

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"
DOMAIN = ROOT / "domains" / "ghtp3" / "domain.pddl"
LOOSE_DOMAIN = DATA / "validate-loose-domain.pddl"
PROBLEM = DATA / "validate-problem.pddl"
SCENE = DATA / "validate-scene.yaml"
STEP = 0.05


def straight(x0, y0, x1, y1, yaw):
    n = max(1, math.ceil(math.hypot(x1 - x0, y1 - y0) / STEP))
    return [[x0 + (x1 - x0) * k / n, y0 + (y1 - y0) * k / n, yaw] for k in range(n + 1)]


def reverse_arc():
    """R reversing on its right-turn circle about (5, 3.4), radius 2: a quarter turn CCW."""
    n = math.ceil(2 * math.pi / 2 / STEP)
    out = []
    for k in range(n + 1):
        t = 0.5 * math.pi * k / n
        out.append([5 - 2 * math.cos(t), 3.4 - 2 * math.sin(t), math.pi / 2 + t])
    return out


def motion(robot, roadmap, path):
    return {"robot": robot, "roadmap": roadmap, "path": path}


def valid_plan():
    take = ["R-S", "P-R-S-TA-TI-STACK-1-2", "R", "P-R-TI-TA-S-STACK-1-2", "S", "P-S-PL-STACK-1-2",
            "stack-1", "B", "h2", "h1"]
    put = ["R-S", "P-R-S-TA-TI-STACK-2-1", "R", "P-R-TI-TA-S-STACK-2-1", "S", "P-S-PL-STACK-2-1",
           "stack-2", "floor-2", "h0", "h1"]
    return {"solved": True, "plan": [
        {"action": "TRANSIT", "args": ["R", "P-R-TI-START", "P-R-TI-TA-S-STACK-1-2"],
         "motion": motion("R", "TI", straight(3.0, 2.6, 3.0, 3.4, math.pi / 2))},
        {"action": "TAKE_FROM", "args": take, "motion": None},
        {"action": "TRANSFER", "args": ["R-S", "P-R-S-TA-TI-STACK-1-2", "P-R-S-TA-TI-STACK-2-1", "R", "S",
                                        "P-S-PL-STACK-2-1", "stack-2", "floor-2", "h0", "h1"],
         "motion": motion("R-S", "TA", reverse_arc())},
        {"action": "STACK_ON", "args": put, "motion": None},
    ], "stats": {}}


def check(plan, scene_path=SCENE, domain=DOMAIN):
    return validate_plan(plan, load_inputs(domain, PROBLEM, scene_path))


def first(report):
    assert not report.valid and len(report.violations) == 1
    return report.violations[0]


def test_valid_plan_is_accepted():
    report = check(valid_plan())
    assert report.valid, report.violations
    assert report.violations == []
    assert report.checked_states > 300  # ~0.01 m steps over 0.8 m + pi m


def test_waypoint_in_obstacle_is_a_collision():
    plan = valid_plan()
    path = plan["plan"][0]["motion"]["path"]
    path[14][0] += 0.15  # sideways towards the pillar, under the jump bound
    v = first(check(plan))
    assert (v.index, v.kind) == (0, "collision")
    assert v.message.startswith("action 0 (TRANSIT R P-R-TI-START P-R-TI-TA-S-STACK-1-2): ")
    assert "robot R body hits obstacle pillar at 0.8" in v.message
    assert v.action == "(TRANSIT R P-R-TI-START P-R-TI-TA-S-STACK-1-2)"
    assert 13 / 16 < v.time < 14 / 16  # on the way from state 13 to the moved state 14


def test_missing_action_is_symbolic():
    plan = valid_plan()
    del plan["plan"][1]  # no TAKE_FROM
    v = first(check(plan))
    assert (v.index, v.kind) == (1, "symbolic")
    assert "precondition (on r-s p-r-s-ta-ti-stack-1-2) is false" in v.message


def test_unreached_goal():
    plan = valid_plan()
    del plan["plan"][3]
    v = first(check(plan))
    assert (v.index, v.kind) == (3, "goal")
    assert "(on_top stack-2 s)" in v.message


def test_jump_is_continuity():
    plan = valid_plan()
    path = plan["plan"][2]["motion"]["path"]
    del path[10:20]
    v = first(check(plan))
    assert (v.index, v.kind) == (2, "continuity")
    assert "path jumps 0.547 m" in v.message and "between states 9 and 10" in v.message


def test_tight_turn_is_kinematics():
    plan = valid_plan()
    plan["plan"][0]["motion"]["path"][8][2] += 0.1  # 0.1 rad over 0.05 m: radius 0.5 < 0.8
    v = first(check(plan))
    assert (v.index, v.kind) == (0, "kinematics")
    assert v.details["radius"] == pytest.approx(0.5)
    assert "tighter than robot R's turning radius 0.8" in v.message
    assert v.time == pytest.approx(7 / 16)


def test_path_not_starting_at_the_robot():
    plan = valid_plan()
    for q in plan["plan"][0]["motion"]["path"]:
        q[0] += 0.01
    v = first(check(plan))
    assert (v.index, v.kind, v.time) == (0, "continuity", 0.0)
    assert "the path starts at (x=3.0100" in v.message and "but R is at (x=3.0000" in v.message


def test_put_away_from_the_site_is_endpoint():
    plan = valid_plan()
    plan["plan"][3]["args"] = ["R-S", "P-R-S-TA-TI-STACK-2-1", "R", "P-R-TI-TA-S-STACK-2-1", "S",
                               "P-S-PL-STACK-3-2", "stack-3", "M", "h1", "h2"]
    assert check(plan, domain=DOMAIN).violations[0].kind == "symbolic"  # no connection to stack-3
    v = first(check(plan, domain=LOOSE_DOMAIN))
    assert (v.index, v.kind) == (3, "endpoint")
    assert "from site stack-3-2 where it is put" in v.message


def test_carried_disk_hits_another_stack_but_not_the_one_below(tmp_path):
    # stack-3 (M) on the sweep of S, out of reach of R's body; B, below S, overlaps S's footprint
    # when the transfer starts and must not count.
    text = SCENE.read_text().replace("at: [7.0, 6.0]", "at: [2.1, 3.4]")
    scene = tmp_path / "scene.yaml"
    scene.write_text(text)
    v = first(check(valid_plan(), scene_path=scene))
    assert (v.index, v.kind) == (2, "collision")
    assert "object S carried by robot R hits object M" in v.message
    assert v.details["other"] == "object M"
    assert 0.2 < v.time < 0.5


def test_motion_presence_is_format():
    plan = valid_plan()
    plan["plan"][0]["motion"] = None
    v = first(check(plan))
    assert (v.index, v.kind) == (0, "format") and "has no motion" in v.message
    plan = valid_plan()
    plan["plan"][1]["motion"] = plan["plan"][0]["motion"]
    assert first(check(plan)).kind == "format"
    plan = valid_plan()
    plan["plan"][0]["args"].pop()
    assert first(check(plan)).kind == "format"


def test_validate_files(tmp_path):
    good = tmp_path / "plan.json"
    good.write_text(json.dumps(valid_plan()))
    assert validate_files(DOMAIN, PROBLEM, SCENE, good).valid
    bad = tmp_path / "bad.json"
    bad.write_text('{"plan": [\n  oops]}')
    with pytest.raises(InputError) as e:
        validate_files(DOMAIN, PROBLEM, SCENE, bad)
    assert e.value.file == str(bad) and e.value.line == 2


def test_sideways_step_is_kinematics():
    plan = valid_plan()
    plan["plan"][2]["motion"]["path"][30][0] += 0.02  # a car cannot slide across its heading
    v = first(check(plan))
    assert (v.index, v.kind) == (2, "kinematics")
    assert "sideways between states 29 and 30" in v.message


def test_planar_primitives():
    import numpy as np

    from asymov_ompl.checker.planar import Part as _Part, overlap as _overlap

    box = _Part("box", (0, 0, 0), half=(0.5, 0.5))
    disc = _Part("disc", (0, 0, 0), radius=0.2)
    q = lambda *p: np.array([p], dtype=float)  # noqa: E731
    # a diamond whose bounding box overlaps the square's but which does not touch it
    assert not _overlap(box, q(0, 0, 0), box, q(1.2, 1.2, math.pi / 4))[0]
    assert _overlap(box, q(0, 0, 0), box, q(1.2, 0, math.pi / 4))[0]
    # disc near a corner: inside the bounding box, outside the rounded distance
    assert not _overlap(box, q(0, 0, 0), disc, q(0.65, 0.65, 0))[0]
    assert _overlap(disc, q(0.65, 0.6, 0), box, q(0, 0, 0))[0]
    assert not _overlap(disc, q(0, 0, 0), disc, q(0.4, 0, 0))[0]  # touching is not colliding


def test_shares_nothing_with_the_planners_checking_path():
    """The validator and the proofs of the examples' claims import none of the planner's
    vocabulary derivation (checker/vocabulary.py is theirs), grounding, task, roadmaps, search or
    geometry modules, nor pinocchio or OMPL; coal only in checker/arm.py, as the narrow-phase
    oracle of its 3D checks (its docstring says why)."""
    import ast
    import subprocess
    import sys

    forbidden = ("asymov_ompl.symbolic.vocabulary", "asymov_ompl.symbolic.grounding", "asymov_ompl.symbolic.task",
                 "asymov_ompl.symbolic.taskplanners", "asymov_ompl.roadmaps", "asymov_ompl.search",
                 "asymov_ompl.geometry", "asymov_ompl.plan", "asymov_ompl.planning")
    code = ("import sys, asymov_ompl.checker.validate, asymov_ompl.checker.clearance; "
            f"print(sorted(m for m in sys.modules if m.split('.')[0] in ('pinocchio', 'ompl') "
            f"or m.startswith({forbidden!r})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    assert out.stdout.strip() == "[]"
    # every checker module, even one the validator does not load, and imports inside functions:
    # none names a forbidden module (relative imports resolved: `from ..symbolic import vocabulary`
    # counts); who imports coal: checker/arm.py alone, and no other checker module names it
    users = set()
    for path in sorted((ROOT / "asymov_ompl" / "checker").glob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            full = names
            if isinstance(node, ast.ImportFrom):  # `from ..m import n` in asymov_ompl.checker: asymov_ompl.m(.n)
                package = ["asymov_ompl", "checker"]
                base = package[:len(package) + 1 - node.level] if node.level else []
                base += node.module.split(".") if node.module else []
                full = [".".join(base)] + [".".join(base + [a.name]) for a in node.names]
            bad = [n for n in full if n.startswith(forbidden)]
            assert not bad, (path.name, bad)
            if any(n.split(".")[0] in ("coal", "pinocchio", "ompl") for n in names):
                assert names[0].split(".")[0] == "coal", (path.name, names)
                users.add(path.name)
            if isinstance(node, ast.Name) and node.id == "coal" or isinstance(node, ast.Attribute) and node.attr == "coal":
                users.add(path.name)
    assert users == {"arm.py"}


def _out_and_back(plan, index, k0, count, dx=0.0, dyaw=0.0):
    """Insert after state k0 of motion `index` a detour of tiny steps: `count` steps of dx across
    the heading (or dyaw of turn on the spot), then as many back; the path then goes on as it was.
    Each step is under any absolute slack; what they add up to is no car motion."""
    import math as m

    path = plan["plan"][index]["motion"]["path"]
    q = path[k0]
    steps = list(range(1, count + 1)) + list(range(count - 1, -1, -1))
    detour = [[q[0] - i * dx * m.sin(q[2]), q[1] + i * dx * m.cos(q[2]), q[2] + i * dyaw] for i in steps]
    path[k0 + 1:k0 + 1] = detour
    return plan


def test_a_slide_made_of_tiny_steps_is_kinematics():
    v = first(check(_out_and_back(valid_plan(), 0, 5, 50, dx=0.001)))  # 5 cm sideways in 1 mm steps
    assert (v.index, v.kind) == (0, "kinematics") and "sideways" in v.message, v.message


def test_a_turn_on_the_spot_made_of_tiny_steps_is_kinematics():
    v = first(check(_out_and_back(valid_plan(), 0, 5, 300, dyaw=0.001)))  # 0.3 rad in 0.001 rad steps
    assert (v.index, v.kind) == (0, "kinematics") and "tighter than" in v.message, v.message


def test_a_drift_across_the_heading_while_driving_is_kinematics():
    import math as m

    plan = valid_plan()
    path = plan["plan"][0]["motion"]["path"]
    n = len(path) - 1
    for i, s in enumerate(path[1:-1], 1):  # 2.5 mm a state (5 %) across the heading, and back by the end
        off = 0.0025 * min(i, n - i)
        s[0] -= m.sin(s[2]) * off
        s[1] += m.cos(s[2]) * off
    v = first(check(plan))
    assert (v.index, v.kind) == (0, "kinematics") and "sideways" in v.message, v.message
