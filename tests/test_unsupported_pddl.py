"""PDDL the planner does not support is refused at the file and line of the construct itself, with
the same message every run whatever PYTHONHASHSEED (issue 13); the supported numeric PDDL is not."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

from support import DOMAIN, PROBLEM, ROOT, SCENE1, asymov

from asymov_ompl.errors import InputError
from asymov_ompl.symbolic.constructs import check_domain, check_problem
from asymov_ompl.symbolic.pddl_io import parse_domain, parse_problem

DOMAIN_TEXT, PROBLEM_TEXT = DOMAIN.read_text(), PROBLEM.read_text()
TRANSIT_PRE = "                       (not (= ?p1 ?p2)))\n"  # the end of TRANSIT's precondition
TRANSIT_EFF = "    :effect (and (not (on ?r ?p1)) (on ?r ?p2)))\n"
STACK_ON_EFF = "      (not (height ?stack ?h)) (height ?stack ?h_plus))))"
BEFORE_ACTIONS = "  ;; a robot alone moves on its transit roadmap\n"
GOAL = "  (:goal (and (on_top stack-3 S) (height stack-3 h3))))"
INIT_END = "(bigger_than floor-3 B))"
# GHTP-3 with a numeric fluent
NUMERIC_TEXT = DOMAIN_TEXT.replace(":equality)", ":equality :numeric-fluents)").replace(
    "    (minus_height ?h_plus ?h - position_type))\n",
    "    (minus_height ?h_plus ?h - position_type))\n  (:functions (fuel ?r - robot))\n")


def pre(*lines):
    """TRANSIT's precondition with these lines added, each on its own line."""
    return TRANSIT_PRE, "                       (not (= ?p1 ?p2))\n" + "\n".join(lines) + ")\n"


def eff(*lines):
    return TRANSIT_EFF, "    :effect (and (not (on ?r ?p1)) (on ?r ?p2)\n" + "\n".join(lines) + "))\n"


def goal(*lines):
    return GOAL, "  (:goal (and (on_top stack-3 S)\n" + "\n".join(lines) + ")))"


def section(text, before=BEFORE_ACTIONS):
    return before, text + "\n" + before


def variant(tmp_path, source: str, old: str, new: str, name: str) -> Path:
    assert source.count(old) == 1, old
    path = tmp_path / name
    path.write_text(source.replace(old, new))
    return path


def line_of(path: Path, marker: str) -> int:
    lines = [i for i, l in enumerate(path.read_text().splitlines(), 1) if marker in l]
    assert len(lines) == 1, (marker, lines)
    return lines[0]


DOMAIN_CASES = [  # (source, (old, new), marker on the construct's line, the message from its start)
    (DOMAIN_TEXT, eff("(when (on ?r ?p1) (on ?r ?p1))"), "(when",
     "action TRANSIT effect: conditional effects (when) are not supported; split the action"),
    (DOMAIN_TEXT, eff("(forall (?p - position) (not (on ?r ?p)))"), "(forall",
     "action TRANSIT effect: universal quantifiers (forall) are not supported"),
    (DOMAIN_TEXT, eff("(oneof (on ?r ?p1) (on ?r ?p2))"), "(oneof",
     "action TRANSIT effect: non-deterministic effects (oneof) are not supported"),
    (DOMAIN_TEXT, eff("(at end (on ?r ?p2))"), "(at end",
     "action TRANSIT effect: timed effects (at end ...) of durative actions are not supported"),
    (DOMAIN_TEXT, pre("(forall (?p - position) (connection ?p1 ?p))"), "(forall",
     "action TRANSIT precondition: universal quantifiers (forall) are not supported"),
    (DOMAIN_TEXT, pre("(exists (?p - position) (connection ?p1 ?p))"), "(exists",
     "action TRANSIT precondition: existential quantifiers (exists) are not supported; make the variable a "
     "parameter"),
    (DOMAIN_TEXT, pre("(or (connection ?p1 ?p2) (connection ?p2 ?p1))"), "(or",
     "action TRANSIT precondition: disjunctions (or) are not supported"),
    (DOMAIN_TEXT, pre("(imply (connection ?p1 ?p2) (connection ?p2 ?p1))"), "(imply",
     "action TRANSIT precondition: implications (imply) are not supported"),
    (DOMAIN_TEXT, pre("(not (and (connection ?p1 ?p2) (connection ?p2 ?p1)))"), "(not (and",
     "action TRANSIT precondition: a negated conjunction (not (and ...)) is not supported"),
    (DOMAIN_TEXT, pre("(not (not (connection ?p1 ?p2)))"), "(not (not",
     "action TRANSIT precondition: a double negation (not (not ...)) is not supported; write the literal"),
    (DOMAIN_TEXT, pre("(preference near (connection ?p1 ?p2))"), "(preference",
     "action TRANSIT precondition: preferences (preference, PDDL3) are not supported"),
    (DOMAIN_TEXT, pre("(at start (on ?r ?p1))"), "(at start",
     "action TRANSIT precondition: timed conditions (at start ...) of durative actions are not supported"),
    (DOMAIN_TEXT, ("    robot support - locatable\n", "    robot support - locatable\n    thing - (either robot obj)\n"),
     "(either", ":types: (either ...) types are not supported; declare a common supertype"),
    (DOMAIN_TEXT, ("(connection ?p1 ?p2 - position)", "(connection ?p1 ?p2 - position)\n(near ?x - (either robot obj))"),
     "(either", ":predicates: (either ...) types are not supported"),
    (DOMAIN_TEXT, (":parameters (?r - robot ?p1 ?p2 - position)",
                   ":parameters (?r - robot\n ?p1 ?p2 - (either position obj))"),
     "(either", "action TRANSIT parameters: (either ...) types are not supported"),
    (DOMAIN_TEXT, section("  (:derived (stacked ?d1 - obj ?d2 - support) (on_top ?d1 ?d2))"), "(:derived",
     ":derived (stacked ...): derived predicates are not supported"),
    (DOMAIN_TEXT, section("  (:durative-action WAIT :parameters (?r - robot) :duration (= ?duration 1)\n"
                          "   :condition (at start (on ?r ?r)) :effect (at end (on ?r ?r)))"), "(:durative-action",
     ":durative-action WAIT: durative actions (PDDL2.1 temporal planning) are not supported; write it as an :action"),
    # the package stops at the requirement it does not know, before: the construct is still what is said
    (DOMAIN_TEXT.replace(":equality)", ":equality :durative-actions)"),
     section("  (:durative-action WAIT :parameters (?r - robot) :duration (= ?duration 1)\n"
             "   :condition (at start (on ?r ?r)) :effect (at end (on ?r ?r)))"), "(:durative-action",
     ":durative-action WAIT: durative actions"),
    (DOMAIN_TEXT, section("  (:constraints (always (on_top stack-1 S)))"), "(:constraints",
     "domain: state-trajectory constraints (:constraints, PDDL3) are not supported"),
    (NUMERIC_TEXT, section("  (:process CHARGE :parameters (?r - robot) :precondition (and)\n"
                           "   :effect (increase (fuel ?r) (* #t 1)))"), "(:process",
     ":process CHARGE: processes (PDDL+) are not supported"),
    (NUMERIC_TEXT, section("  (:event EMPTY :parameters (?r - robot) :precondition (<= (fuel ?r) 0)\n"
                           "   :effect (assign (fuel ?r) 0))"), "(:event",
     ":event EMPTY: events (PDDL+) are not supported"),
    (NUMERIC_TEXT, pre("(not (= (fuel ?r) 0))"), "(not (= (fuel",
     "action TRANSIT precondition: a negated numeric equality (not (= ...)) is not supported; write two actions"),
    (NUMERIC_TEXT, pre("(decrease (fuel ?r) 1)"), "(decrease",
     "action TRANSIT precondition: a numeric effect (decrease ...) is not supported; move it to :effect"),
    (NUMERIC_TEXT, eff("(>= (fuel ?r) 1)"), "(>=",
     "action TRANSIT effect: a comparison (>= ...) is not supported; move it to :precondition"),
    (NUMERIC_TEXT, eff("(= (fuel ?r) 1)"), "(= (fuel",
     "action TRANSIT effect: a comparison (= ...) is not supported; to set a value write (assign (f ...) value)"),
    (NUMERIC_TEXT, eff("(increase (fuel ?r)\n (* #t 2))"), "#t",
     "action TRANSIT effect: the continuous time #t (PDDL+) is not supported"),
    (NUMERIC_TEXT, pre("(< (^ (fuel ?r) 2) 9)"), "(^",
     "action TRANSIT precondition: the numeric operator ^ is not supported; use + - * /"),
    (NUMERIC_TEXT, ("(:functions (fuel ?r - robot))", "(:functions (fuel ?r - robot) - number\n"
                                                      "    (place ?r - robot) - position)"), "(place",
     ":functions: functions of type position (object fluents) are not supported"),
]


@pytest.mark.parametrize("source, edit, marker, words", DOMAIN_CASES, ids=[c[2] + " " + c[3].split(":")[0]
                                                                            for c in DOMAIN_CASES])
def test_an_unsupported_domain_construct_is_refused_at_its_line(tmp_path, source, edit, marker, words):
    path = variant(tmp_path, source, *edit, "domain.pddl")
    r = asymov("check", path, PROBLEM, SCENE1, timeout=60)
    assert r.returncode == 2, r.stdout + r.stderr
    assert f"{path}:{line_of(path, marker)}: {words}" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and r.stdout == ""


PROBLEM_CASES = [
    ((INIT_END, "(bigger_than floor-3 B)\n    (at 10 (on_top stack-2 S)))"), "(at 10",
     ":init: timed initial literals (at NUMBER ...) are not supported; list only what holds at the start"),
    ((INIT_END, "(bigger_than floor-3 B)\n    (not (on_top stack-2 S)))"), "(not",
     ":init: negative facts (not ...) are not supported; leave the fact out"),
    ((INIT_END, "(bigger_than floor-3 B)\n    (= (holder stack-1) S))"), "(= (holder",
     ":init: object-valued functions (= ... S) are not supported"),
    (goal("    (or (height stack-3 h3) (height stack-2 h3))"), "(or",
     "goal: disjunctions (or) are not supported; add one action per alternative"),
    (goal("    (forall (?d - obj) (stacked ?d floor-3))"), "(forall",
     "goal: universal quantifiers (forall) are not supported"),
    (goal("    (exists (?d - obj) (stacked ?d floor-3))"), "(exists",
     "goal: existential quantifiers (exists) are not supported; name the object"),
    (goal("    (preference tall (height stack-3 h3))"), "(preference",
     "goal: preferences (preference, PDDL3) are not supported"),
    ((GOAL, GOAL[:-1] + "\n  (:constraints (always (on_top stack-1 S))))"), "(:constraints",
     "problem: state-trajectory constraints (:constraints, PDDL3) are not supported"),
    ((GOAL, GOAL[:-1] + "\n  (:metric minimize\n    (is-violated tall)))"), "(is-violated",
     ":metric: preferences (is-violated, PDDL3) are not supported"),
    (("    R - robot\n", "    R - (either robot obj)\n"), "(either",
     ":objects: (either ...) types are not supported"),
]


@pytest.mark.parametrize("edit, marker, words", PROBLEM_CASES, ids=[c[1] for c in PROBLEM_CASES])
def test_an_unsupported_problem_construct_is_refused_at_its_line(tmp_path, edit, marker, words):
    path = variant(tmp_path, PROBLEM_TEXT, *edit, "problem.pddl")
    r = asymov("check", DOMAIN, path, SCENE1, timeout=60)
    assert r.returncode == 2, r.stdout + r.stderr
    assert f"{path}:{line_of(path, marker)}: {words}" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and r.stdout == ""


def _runs(args, seeds=(0, 1, 2, 3, 4)):
    out = []
    for seed in seeds:
        env = dict(os.environ, PYTHONHASHSEED=str(seed))
        out.append(asymov("check", *args, timeout=60, env=env))
    return out


def test_the_first_construct_in_file_order_is_reported_whatever_the_hash_seed(tmp_path):
    """Two actions with unsupported effects: the one written first is named, every run (the package
    keeps the actions in a set)."""
    text = DOMAIN_TEXT.replace(STACK_ON_EFF, STACK_ON_EFF[:-1] + "\n      (when (on ?r ?p1) (on ?d1 ?p2)))")
    path = variant(tmp_path, text, *eff("(forall (?p - position) (not (on ?r ?p)))"), "domain.pddl")
    runs = _runs([path, PROBLEM, SCENE1])
    assert all(r.returncode == 2 for r in runs)
    assert len({r.stderr for r in runs}) == 1, [r.stderr for r in runs]
    assert f"{path}:{line_of(path, '(forall')}: action TRANSIT effect: universal quantifiers" in runs[0].stderr


def test_the_problem_message_does_not_depend_on_the_hash_seed(tmp_path):
    path = variant(tmp_path, PROBLEM_TEXT, *goal("    (or (height stack-3 h3) (height stack-2 h3))"), "problem.pddl")
    text = path.read_text().replace(INIT_END, "(bigger_than floor-3 B)\n    (at 10 (on_top stack-2 S)))")
    path.write_text(text)
    runs = _runs([DOMAIN, path, SCENE1])
    assert all(r.returncode == 2 for r in runs)
    assert len({r.stderr for r in runs}) == 1, [r.stderr for r in runs]
    assert f"{path}:{line_of(path, '(at 10')}: :init: timed initial literals" in runs[0].stderr


def test_the_installed_command_says_the_same(tmp_path):
    exe = Path(sys.executable).parent / "asymov"
    if not exe.exists():
        pytest.skip("no asymov script next to the interpreter")
    path = variant(tmp_path, DOMAIN_TEXT, *eff("(when (on ?r ?p1) (on ?r ?p1))"), "domain.pddl")
    r = subprocess.run([exe, "check", path, PROBLEM, SCENE1], capture_output=True, text=True, cwd=ROOT,
                       timeout=60)
    assert r.returncode == 2
    assert f"{path}:{line_of(path, '(when')}: action TRANSIT effect: conditional effects (when)" in r.stderr


SUPPORTED_DOMAIN = """; numeric PDDL2.1 the planner supports; (when ...) in a comment is not a construct
(define (domain fuel)
  (:requirements :strips :typing :negative-preconditions :equality :numeric-fluents :action-costs
                 :durative-actions)  ; the check ignores requirements
  (:types robot place - object)
  (:constants depot - place)
  (:predicates (at ?r - robot ?p - place) (road ?a ?b - place))
  (:functions (fuel ?r - robot) (distance ?a ?b - place) - number (total-cost))
  (:action drive
    :parameters (?r - robot ?a ?b - place)
    :precondition (and (at ?r ?a) (road ?a ?b) (not (= ?a ?b)) (= ?a ?a)
                       (>= (fuel ?r) (* 2 (distance ?a ?b))) (not (< (fuel ?r) 0)) (not (<= (fuel ?r) (- 1.5)))
                       (and (> (- (fuel ?r)) (- 100)) (= (fuel ?r) (fuel ?r))) (< (/ (fuel ?r) 2) (+ 1 2 3)))
    :effect (and (not (at ?r ?a)) (at ?r ?b) (decrease (fuel ?r) (distance ?a ?b))
                 (increase (total-cost) (- (distance ?a ?b) 0.5))))
  (:action refuel
    :parameters (?r - robot)
    :precondition (at ?r depot)
    :effect (and (assign (fuel ?r) 100) (scale-up (fuel ?r) 1) (scale-down (fuel ?r) 1)))
  (:action rest :parameters (?r - robot) :precondition () :effect ()))
"""
SUPPORTED_PROBLEM = """(define (problem fuel-1)
  (:domain fuel)
  (:requirements :numeric-fluents)
  (:objects R1 - robot a b - place)
  (:init (at R1 a) (road a b) (= (fuel R1) 10) (= (distance a b) 2.5) (= (total-cost) 0))
  (:goal (and (at R1 b) (not (at R1 a)) (>= (fuel R1) 1) (not (> (fuel R1) 100))))
  (:metric minimize (+ (total-time) (* 2 (total-cost)))))
"""


def test_the_supported_numeric_pddl_is_not_refused(tmp_path):
    check_domain(SUPPORTED_DOMAIN, "domain.pddl")
    check_problem(SUPPORTED_PROBLEM, "problem.pddl")
    check_problem(SUPPORTED_PROBLEM.replace("(+ (total-time) (* 2 (total-cost)))", "(total-time)"), "problem.pddl")
    check_problem(SUPPORTED_PROBLEM.replace("minimize (+ (total-time) (* 2 (total-cost)))", "maximize (fuel R1)"),
                  "problem.pddl")
    for path in (DOMAIN, NUMERIC_TEXT, ROOT / "domains/doorway/domain.pddl"):
        check_domain(path if isinstance(path, str) else path.read_text(), "domain.pddl")
    for path in (PROBLEM, ROOT / "domains/ghtp4/problem.pddl", ROOT / "domains/doorway/problem.pddl"):
        check_problem(path.read_text(), "problem.pddl")
    # and both pass the package's parser and the check (the package does not know :durative-actions)
    d, p = tmp_path / "domain.pddl", tmp_path / "problem.pddl"
    d.write_text(SUPPORTED_DOMAIN.replace(" :durative-actions", ""))
    p.write_text(SUPPORTED_PROBLEM)
    parse_domain(d)
    parse_problem(p)
    d.write_text(NUMERIC_TEXT.replace(TRANSIT_EFF, "    :effect (and (not (on ?r ?p1)) (on ?r ?p2)\n"
                                                   "      (decrease (fuel ?r) 1)))\n"))
    parse_domain(d)


def test_the_checker_reads_the_first_construct_and_ignores_comments():
    text = SUPPORTED_DOMAIN.replace("(:action rest", "; (:derived (x) (y))\n  (:action rest").replace(
        ":effect ()))", ":effect (when (at ?r depot)\n (at ?r depot))))")
    with pytest.raises(InputError) as e:
        check_domain(text, "d.pddl")
    assert str(e.value) == ("d.pddl:21: action rest effect: conditional effects (when) are not supported; split "
                            "the action into one action per case, with its condition in the precondition")
    assert e.value.line == 21 and e.value.file == "d.pddl"


def test_syntax_errors_are_still_the_parser_s(tmp_path):
    path = tmp_path / "problem.pddl"
    path.write_text(PROBLEM_TEXT.replace("(:objects", "(:objects (", 1))
    with pytest.raises(InputError) as e:
        parse_problem(path)
    assert "PDDL syntax error" in e.value.message
    check_problem(path.read_text(), path)  # unbalanced: the checker leaves it to the parser
