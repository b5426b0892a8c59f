"""Numeric fluents (PDDL 2.1): reading, grounding, exact states, the numeric task planner, the
battery example end to end and the validator's numeric replay."""
import json
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest

from asymov_ompl.symbolic import grounding as G
from asymov_ompl.symbolic.numeric import exact, number_text, quantize
from asymov_ompl.symbolic.pddl_io import parse_domain, parse_problem
from asymov_ompl.symbolic.schema import Comparison, lift
from asymov_ompl.symbolic.state import SymbolicState
from asymov_ompl.symbolic.taskplanners import make_task_planner
from asymov_ompl.symbolic.taskplanners.base import ProblemTemplate

ROOT = Path(__file__).resolve().parent.parent
BATTERY = ROOT / "domains" / "battery"

DOMAIN = """(define (domain rover) (:requirements :strips :typing :fluents)
 (:types loc rob)
 (:predicates (at ?r - rob ?l - loc) (charger ?l - loc) (link ?a ?b - loc))
 (:functions (battery ?r - rob) (cap ?r - rob) (dist ?a ?b - loc) (moves) (scale ?r - rob))
 (:action move :parameters (?r - rob ?a ?b - loc)
  :precondition (and (at ?r ?a) (link ?a ?b) (>= (battery ?r) (dist ?a ?b)) (not (> (dist ?a ?b) 2)))
  :effect (and (not (at ?r ?a)) (at ?r ?b) (decrease (battery ?r) (dist ?a ?b)) (increase (moves) 1)))
 (:action reload :parameters (?r - rob ?a - loc) :precondition (and (at ?r ?a) (charger ?a))
  :effect (and (assign (battery ?r) (cap ?r)) (scale-up (scale ?r) 2) (scale-down (cap ?r) 2))))
"""
PROBLEM = """(define (problem p) (:domain rover) (:objects r - rob a b c d - loc)
 (:init (at r a) (link a b) (link b c) (link c d) (link b a) (link a d) (charger b)
  (= (battery r) 2.5) (= (cap r) 3) (= (moves) 0) (= (scale r) 1)
  (= (dist a b) 1.25) (= (dist b a) 1.25) (= (dist b c) 0.1) (= (dist c d) 1.5))
 (:goal (and (at r d) (<= (moves) 5))) (:metric minimize (total-time)))
"""


def lifted(tmp_path, domain=DOMAIN, problem=PROBLEM):
    d, p = tmp_path / "d.pddl", tmp_path / "p.pddl"
    d.write_text(domain)
    p.write_text(problem)
    (dd, dt), (pp, pt) = parse_domain(d), parse_problem(p)
    return lift(dd, dt, d, pp, pt, p)


def test_every_numeric_construct_is_read(tmp_path):
    t = lifted(tmp_path)
    move, reload = t.actions
    assert move.name == "move" and reload.name == "reload"  # file order, not the parser's set order
    assert Comparison(">=", ("f", "battery", ("?r",)), ("f", "dist", ("?a", "?b"))) in move.num_pre
    # a negated comparison is its complement
    assert Comparison("<=", ("f", "dist", ("?a", "?b")), Fraction(2)) in move.num_pre
    assert [e.op for e in move.num_eff + reload.num_eff] == ["decrease", "increase", "assign", "scale-up",
                                                             "scale-down"]
    assert t.init_values[("battery", "r")] == Fraction(5, 2)
    assert t.init_values[("dist", "b", "c")] == Fraction(1, 10)  # exact, not the binary float
    assert t.goal_num == (Comparison("<=", ("f", "moves", ()), Fraction(5)),)
    assert t.metric == ("minimize", ("f", "total-time", ()))
    assert t.numeric


def test_grounding_folds_static_functions_and_drops_what_can_never_apply(tmp_path):
    t = lifted(tmp_path)
    actions, static = G.ground(t, set(t.init))
    moves = {a.args: a for a in actions if a.name == "move"}
    # (dist c d) = 1.5 is folded in; (dist a d) has no value: that move can never apply
    assert ("r", "a", "d") not in moves
    m = moves[("r", "c", "d")]
    assert m.num_pre == ((">=", ("f", "battery", ("r",)), Fraction(3, 2)),)
    assert ("decrease", ("battery", "r"), Fraction(3, 2)) in m.num_eff


def test_states_with_equal_atoms_and_values_are_equal_whatever_the_arithmetic(tmp_path):
    t = lifted(tmp_path)
    actions, _ = G.ground(t, set(t.init))
    by = {(a.name,) + a.args: a for a in actions}
    at_b = frozenset({("at", "r", "b")})
    s = SymbolicState(at_b, {("battery", "r"): exact(0.3), ("moves",): Fraction(0), ("cap", "r"): Fraction(3),
                             ("scale", "r"): Fraction(1)})
    start = s
    for _ in range(3):  # three moves of 0.1 from 0.3: exactly 0 (binary floats leave 5.5e-17)
        s = SymbolicState(at_b, by[("move", "r", "b", "c")].apply(s).values)
    assert s.value(("battery", "r")) == 0
    assert not by[("move", "r", "b", "c")].applicable(s)
    same = SymbolicState(at_b, {("battery", "r"): Fraction(0), ("moves",): Fraction(3), ("cap", "r"): Fraction(3),
                                ("scale", "r"): Fraction(1)})
    assert s == same and hash(s) == hash(same)
    # every right-hand side reads the values before the action
    r = by[("reload", "r", "b")].apply(start)
    assert (r.value(("battery", "r")), r.value(("cap", "r")), r.value(("scale", "r"))) == (3, Fraction(3, 2), 2)


def test_numbers_are_written_exactly_for_the_task_planner():
    assert [number_text(x) for x in (Fraction(1, 10), Fraction(-5, 4), Fraction(7), exact(2.5))] == \
        ["0.1", "-1.25", "7", "2.5"]
    assert quantize(0.1 + 0.2) == Fraction(3, 10)
    template = ProblemTemplate(PROBLEM)
    text = template.with_init(SymbolicState({("at", "r", "b")}, {("battery", "r"): Fraction(1, 4)}))
    assert "(= (battery r) 0.25)" in text and "(= (battery r) 2.5)" not in text
    assert "(= (dist b c) 0.1)" in text  # static values stay


def test_kairos_plans_from_a_state_with_values(tmp_path):
    planner = make_task_planner("kairos")
    planner.prepare(DOMAIN, PROBLEM)
    atoms = frozenset({("at", "r", "b"), ("link", "a", "b"), ("link", "b", "c"), ("link", "c", "d"),
                       ("link", "b", "a"), ("link", "a", "d"), ("charger", "b")})
    full = {("battery", "r"): Fraction(3), ("moves",): Fraction(0), ("scale", "r"): Fraction(1), ("cap", "r"): Fraction(3)}
    assert planner.solve(SymbolicState(atoms, full)) == [("move", "r", "b", "c"), ("move", "r", "c", "d")]
    low = {**full, ("battery", "r"): Fraction(1, 2)}  # 0.1 + 1.5 needed: reload first
    assert planner.solve(SymbolicState(atoms, low))[0] == ("reload", "r", "b")


def run_cli(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "asymov_ompl.cli", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


PRINTED: dict[tuple[str, int], str] = {}  # (example, seed) -> what `asymov plan` printed


def planned(tmp_path_factory, folder: Path, seed: int) -> dict:
    """The plan JSON of `asymov plan` on a numeric example (its domain and problem; the battery scene)."""
    out = tmp_path_factory.mktemp(folder.name) / "plan.json"
    run = run_cli("plan", folder / "domain.pddl", folder / "problem.pddl", BATTERY / "scene.yaml",
                  "--seed", str(seed), "--json", out)
    assert run.returncode == 0, run.stderr
    PRINTED[(folder.name, seed)] = run.stdout
    return json.loads(out.read_text())


@pytest.fixture(scope="module")
def battery_plan(tmp_path_factory):
    return planned(tmp_path_factory, BATTERY, 1)


def test_battery_plan_reloads_once_and_never_runs_the_battery_below_zero(battery_plan):
    plan = battery_plan["plan"]
    # 14 motions of the 28-action plan, a battery of 10: one reload and a detour to the charger
    assert len(plan) == 30
    assert [s["action"].lower() for s in plan].count("reload") == 1
    charges = [s["values"]["(battery R)"] for s in plan]
    assert min(charges) >= 0
    assert battery_plan["numeric"]["initial"] == {"(battery R)": 10}
    assert battery_plan["numeric"]["metric"] == {"optimization": "minimize", "expression": "(total-time)",
                                                 "value": 30}
    # the metric is printed after the plan too (docs/pddl-vocabulary.md)
    assert "\n; metric: minimize (total-time) = 30\n" in PRINTED[("battery", 1)]
    at_reload = [s["action"].lower() for s in plan].index("reload")
    assert charges[-1] == 10 - sum(1 for s in plan[at_reload:] if s["motion"] is not None)


def test_validator_replays_the_values(battery_plan, tmp_path):
    good = tmp_path / "good.json"
    good.write_text(json.dumps(battery_plan))
    args = [BATTERY / "domain.pddl", BATTERY / "problem.pddl", BATTERY / "scene.yaml"]
    assert run_cli("validate", *args, good).returncode == 0
    # the same plan with a battery of 5: the sixth motion has no charge left
    weak = tmp_path / "p5.pddl"
    weak.write_text((BATTERY / "problem.pddl").read_text().replace("(= (battery R) 10)", "(= (battery R) 5)"))
    doc = dict(battery_plan)
    doc["plan"] = [{k: v for k, v in s.items() if k != "values"} for s in battery_plan["plan"]]
    doc.pop("numeric")
    plain = tmp_path / "plain.json"
    plain.write_text(json.dumps(doc))
    run = run_cli("validate", args[0], weak, args[2], plain)
    assert run.returncode == 1
    assert "numeric precondition (>= (battery R) 1) is false (0 >= 1)" in run.stdout + run.stderr
    # a reported value the replay does not give
    lied = json.loads(json.dumps(battery_plan))
    lied["plan"][0]["values"]["(battery R)"] = 10
    bad = tmp_path / "lied.json"
    bad.write_text(json.dumps(lied))
    run = run_cli("validate", *args, bad)
    assert run.returncode == 1 and "reports (battery R) = 10, the replay gives 9" in run.stdout + run.stderr


def test_a_classical_backend_is_refused_for_a_numeric_domain(tmp_path):
    pytest.importorskip("fast_downward")
    run = run_cli("plan", BATTERY / "domain.pddl", BATTERY / "problem.pddl", BATTERY / "scene.yaml",
                  "--task-planner", "fast-downward", "--time-limit", "5")
    assert run.returncode == 3
    assert "fast-downward plans classical PDDL only" in run.stderr and "kairos" in run.stderr


# --- a quantity measured by geometry: (trajectory-length ?p1 ?p2) ----------------------------------
LENGTH = ROOT / "domains" / "battery-length"


@pytest.fixture(scope="module")
def length_plan(tmp_path_factory):
    return planned(tmp_path_factory, LENGTH, 2)


def xy_length(path) -> float:
    return sum(((b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2) ** 0.5 for a, b in zip(path, path[1:]))


def test_each_motion_spends_its_own_trajectory_length(length_plan):
    charge = length_plan["numeric"]["initial"]["(battery R)"]
    for step in length_plan["plan"]:
        if step["action"].lower() == "reload":
            charge = 60
        elif step["motion"] is not None:
            charge -= xy_length(step["motion"]["path"])
        assert step["values"]["(battery R)"] == pytest.approx(charge, abs=1e-5)
        assert step["values"]["(battery R)"] >= 0


def test_validator_measures_the_trajectories_itself(length_plan, tmp_path):
    args = [LENGTH / "domain.pddl", LENGTH / "problem.pddl", BATTERY / "scene.yaml"]
    good = tmp_path / "good.json"
    good.write_text(json.dumps(length_plan))
    assert run_cli("validate", *args, good).returncode == 0
    # a battery that holds 30 m less: some motion of the same plan cannot be paid for
    spent = sum(xy_length(s["motion"]["path"]) for s in length_plan["plan"] if s["motion"])
    weak = tmp_path / "weak.pddl"
    weak.write_text(args[1].read_text().replace("(= (battery R) 60)", f"(= (battery R) {spent - 30:.3f})"))
    doc = json.loads(json.dumps(length_plan))
    for s in doc["plan"]:
        s.pop("values")
    doc.pop("numeric")
    plain = tmp_path / "plain.json"
    plain.write_text(json.dumps(doc))
    run = run_cli("validate", args[0], weak, args[2], plain)
    assert run.returncode == 1
    assert "numeric precondition (>= (battery R) (trajectory-length P-R-" in run.stdout


@pytest.mark.parametrize("change, message", [
    (("(trajectory-length ?p1 ?p2 - position))", "(trajectory-length ?p1 - position))"),
     "'trajectory-length' takes 1 arguments, got 2"),
    (("(decrease (battery ?r) (trajectory-length ?p1 ?p2))))\n\n  ;; a robot carrying",
      "(decrease (battery ?r) (trajectory-length ?p2 ?p1))))\n\n  ;; a robot carrying"),
     "is the length of a trajectory, and this motion goes from P-R-TI-"),  # (its own ends, upper case)
    (("(assign (battery ?r) (capacity ?r))", "(assign (battery ?r) (trajectory-length ?p ?p))"),
     "is the length of a trajectory, and this action is not a motion"),
    (("(assign (battery ?r) (capacity ?r))", "(and (assign (battery ?r) (capacity ?r)) "
                                             "(assign (trajectory-length ?p ?p) 0))"),
     "an effect cannot change it"),
])
def test_a_measured_function_used_wrongly_is_bad_input(tmp_path, change, message):
    text = (LENGTH / "domain.pddl").read_text()
    assert change[0] in text
    domain = tmp_path / "domain.pddl"
    domain.write_text(text.replace(change[0], change[1], 1))
    run = run_cli("check", domain, LENGTH / "problem.pddl", BATTERY / "scene.yaml")
    assert run.returncode == 2 and message in run.stderr, run.stderr
    assert f"{domain}:" in run.stderr


def test_a_measured_function_given_an_init_value_is_bad_input_at_its_line(tmp_path):
    """Its positions are the scene's (derived), not objects of the problem: the message must say
    that geometry measures it, not that a position is no object."""
    text = (LENGTH / "problem.pddl").read_text()
    old = "(= (capacity R) 60))"
    assert old in text
    problem = tmp_path / "problem.pddl"
    problem.write_text(text.replace(old, "(= (capacity R) 60)\n    (= (trajectory-length P-R-TI-START P-R-TI-CHARGER) 3))"))
    run = run_cli("check", LENGTH / "domain.pddl", problem, BATTERY / "scene.yaml")
    line = next(i for i, s in enumerate(problem.read_text().splitlines(), 1) if "(= (trajectory-length" in s)
    assert run.returncode == 2, run.stderr
    assert (f"{problem}:{line}: (trajectory-length P-R-TI-START P-R-TI-CHARGER) is measured by geometry"
            in run.stderr), run.stderr


def test_more_charge_dominates_and_other_values_must_agree():
    from asymov_ompl.scene.loader import load_scene
    from asymov_ompl.symbolic.task import load_task

    task = load_task(BATTERY / "domain.pddl", BATTERY / "problem.pddl", load_scene(BATTERY / "scene.yaml"))
    atoms = task.init.atoms
    more, less = (SymbolicState(atoms, {("battery", "r"): Fraction(v)}) for v in (7, 3))
    assert task.dominates(more, less) and not task.dominates(less, more)
    other = SymbolicState(atoms - {next(iter(atoms))}, more.values)
    assert not task.dominates(more, other)


def test_a_goal_reading_a_fluent_that_never_gets_a_value_is_refused_at_the_goal(tmp_path):
    """A fluent without an :init value that no action assigns stays without one (an increase of
    no value is none), so a goal that reads it can never hold: said at the goal's line (exit 2),
    not found out as a search that ends without a plan. A fluent some action assigns (the
    battery, by RELOAD) may get its value on the way: no error."""
    from asymov_ompl.errors import InputError
    from asymov_ompl.scene.loader import load_scene
    from asymov_ompl.symbolic.task import load_task

    scene = load_scene(BATTERY / "scene.yaml")
    text = (BATTERY / "problem.pddl").read_text()
    goal = "(:goal (and (on_top stack-3 S) (height stack-3 h3)))"
    bad = tmp_path / "capacity.pddl"
    bad.write_text(text.replace("(= (capacity R) 10)", "").replace(
        goal, "(:goal (and (on_top stack-3 S) (height stack-3 h3) (>= (capacity R) 5)))"))
    with pytest.raises(InputError) as e:
        load_task(BATTERY / "domain.pddl", bad, scene)
    line = next(i for i, s in enumerate(bad.read_text().splitlines(), 1) if ":goal" in s)
    assert e.value.line == line and "(capacity R), which has no :init value" in e.value.message
    assert "(= (capacity R) 0)" in e.value.message
    fine = tmp_path / "battery.pddl"
    fine.write_text(text.replace("(= (battery R) 10)", "").replace(
        goal, "(:goal (and (on_top stack-3 S) (height stack-3 h3) (>= (battery R) 5)))"))
    assert load_task(BATTERY / "domain.pddl", fine, scene).numeric


def test_a_battery_below_what_the_roadmap_paths_drive_is_enough(tmp_path):
    """GHTP-3 with 50 m of battery and no need to reload: the plan's 14 motions along roadmap
    paths drive about 55 m, after shortening about 48 m. The search measures a motion that pays
    for its length on its path with the detours cut (oracle/layer.py `_shortcut`), so it finds
    the plan; it ended at the time limit when it paid for the roadmap paths."""
    problem = tmp_path / "problem.pddl"
    text = (LENGTH / "problem.pddl").read_text()
    assert "(= (battery R) 60) (= (capacity R) 60)" in text
    problem.write_text(text.replace("(= (battery R) 60) (= (capacity R) 60)", "(= (battery R) 50) (= (capacity R) 50)"))
    out = tmp_path / "plan.json"
    run = run_cli("plan", LENGTH / "domain.pddl", problem, BATTERY / "scene.yaml", "--seed", 0,
                  "--time-limit", 120, "--json", out, "--no-postprocess")
    assert run.returncode == 0, run.stderr
    doc = json.loads(out.read_text())
    assert len(doc["plan"]) == 28 and not any(s["action"].lower() == "reload" for s in doc["plan"])
    assert sum(xy_length(s["motion"]["path"]) for s in doc["plan"] if s["motion"]) <= 50
