"""The validator's basic vocabulary (checker/vocabulary.py) and the planner's (symbolic/vocabulary.py)
are two implementations of docs/pddl-vocabulary.md: on every shipped domain/problem/scene triple
they derive the same positions, compositions, facts, initial `on` facts and new objects, so a change
to either one alone fails here. Where they part on purpose (bad input only: clashing derived names,
checker/vocabulary.py's docstring) a test below says so.
"""
from __future__ import annotations

from pathlib import Path

import pytest

from asymov_ompl.checker import vocabulary as checker_vocabulary
from asymov_ompl.checker.validate import load_inputs
from asymov_ompl.errors import InputError
from asymov_ompl.scene.loader import load_scene
from asymov_ompl.symbolic import vocabulary as planner_vocabulary
from asymov_ompl.symbolic.pddl_io import parse_domain, parse_problem
from asymov_ompl.symbolic.schema import lift

ROOT = Path(__file__).resolve().parents[1]
D = ROOT / "domains"

# (domain, problem, scene) as the benchmarks (benchmarks/*.yaml) and the READMEs pair them
TRIPLES = {
    "ghtp3-scene-1": ("ghtp3/domain.pddl", "ghtp3/problem.pddl", "ghtp3/scene-1.yaml"),
    "ghtp3-scene-2": ("ghtp3/domain.pddl", "ghtp3/problem.pddl", "ghtp3/scene-2.yaml"),
    "ghtp3-scene-3": ("ghtp3/domain.pddl", "ghtp3/problem.pddl", "ghtp3/scene-3.yaml"),
    "ghtp3-scene-4": ("ghtp3/domain.pddl", "ghtp3/problem.pddl", "ghtp3/scene-4.yaml"),
    "ghtp4": ("ghtp3/domain.pddl", "ghtp4/problem.pddl", "ghtp4/scene.yaml"),
    "ghtp3-two": ("ghtp3/domain.pddl", "ghtp3-two/problem.pddl", "ghtp3-two/scene.yaml"),
    "doorway": ("doorway/domain.pddl", "doorway/problem.pddl", "doorway/scene.yaml"),
    "passing": ("doorway/domain.pddl", "passing/problem.pddl", "passing/scene.yaml"),
    "battery": ("battery/domain.pddl", "battery/problem.pddl", "battery/scene.yaml"),
    "battery-length": ("battery-length/domain.pddl", "battery-length/problem.pddl", "battery/scene.yaml"),
    "relay": ("relay/domain.pddl", "relay/problem.pddl", "relay/scene.yaml"),
    "arm-hanoi": ("arm-hanoi/domain.pddl", "arm-hanoi/problem.pddl", "arm-hanoi/scene.yaml"),
    "ghtp4-open": ("ghtp3/domain.pddl", "ghtp4/problem.pddl", "ghtp4-open/scene.yaml"),
    "ghtp5": ("ghtp3/domain.pddl", "ghtp5/problem.pddl", "ghtp5/scene.yaml"),
    "ghtp5-obstacle": ("ghtp3/domain.pddl", "ghtp5/problem.pddl", "ghtp5-obstacle/scene.yaml"),
    "door-block": ("doorway/domain.pddl", "door-block/problem.pddl", "door-block/scene.yaml"),
}

FIELDS = ("kind", "owner", "roadmap", "robot", "obj", "site", "pose")


def lifted(domain: Path, problem: Path):
    """A fresh lifted task (each derivation gets its own: neither may lean on the other's)."""
    d, dtext = parse_domain(domain)
    p, ptext = parse_problem(problem)
    return lift(d, dtext, domain, p, ptext, problem)


def positions(vocab) -> dict[str, tuple]:
    assert all(name == p.name for name, p in vocab.positions.items())
    return {name: tuple(getattr(p, f) for f in FIELDS) for name, p in vocab.positions.items()}


@pytest.fixture(scope="module")
def scenes():
    cache: dict[str, object] = {}

    def get(path: Path):
        if path not in cache:
            cache[path] = load_scene(path)
        return cache[path]
    return get


def test_two_implementations():
    """The comparison means something only if the validator's derivation is its own."""
    assert checker_vocabulary.derive is not planner_vocabulary.derive
    assert checker_vocabulary.Position is not planner_vocabulary.Position
    assert checker_vocabulary.Vocabulary is not planner_vocabulary.Vocabulary


@pytest.mark.parametrize("name", list(TRIPLES))
def test_both_derivations_agree(name, scenes):
    domain, problem, scene_file = (D / f for f in TRIPLES[name])
    scene = scenes(scene_file)
    ours = checker_vocabulary.derive(scene, lifted(domain, problem))
    theirs = planner_vocabulary.derive(scene, lifted(domain, problem))
    assert isinstance(ours, checker_vocabulary.Vocabulary)
    assert ours.positions and ours.composed and ours.facts  # every shipped instance has all three

    assert positions(ours) == positions(theirs)
    assert ours.composed == theirs.composed
    assert ours.facts == theirs.facts
    assert ours.initial_on == theirs.initial_on
    assert ours.new_objects == theirs.new_objects
    # entity names: the planner also labels each composition (its own convention, 'R+O'); the
    # validator names only robots and objects, which is all it looks up
    assert ours.entity_of == {k: v for k, v in theirs.entity_of.items() if k not in theirs.composed}
    assert set(theirs.entity_of) - set(ours.entity_of) == set(theirs.composed)

    # and the validator checks plans against its own derivation
    inputs = load_inputs(domain, problem, scene)
    assert isinstance(inputs.vocabulary, checker_vocabulary.Vocabulary)
    task = lifted(domain, problem)
    assert inputs.init == frozenset(task.init | theirs.facts | theirs.initial_on)
    assert {k: inputs.lifted.objects[k] for k in theirs.new_objects} == theirs.new_objects


def test_the_kinds_of_position(scenes):
    """Spot checks of one instance against the documentation's table, independent of both codes
    (tests/data/validate-scene.yaml: robot R, objects S B M, stacks of two levels)."""
    data = ROOT / "tests" / "data"
    scene = scenes(data / "validate-scene.yaml")
    v = checker_vocabulary.derive(scene, lifted(D / "ghtp3" / "domain.pddl", data / "validate-problem.pddl"))
    p = v.positions
    assert p["p-r-ti-start"] == checker_vocabulary.Position("p-r-ti-start", "pose", "r", "ti", robot="R", pose="start")
    assert p["p-s-pl-stack-2-1"].owner == "s" and p["p-s-pl-stack-2-1"].roadmap == "pl"
    assert (p["p-r-ti-ta-s-stack-1-2"].kind, p["p-r-ti-ta-s-stack-1-2"].owner) == ("grasp", "r")
    assert (p["p-r-s-ta-ti-stack-1-2"].kind, p["p-r-s-ta-ti-stack-1-2"].owner) == ("transfer", "r-s")
    assert len(p) == 1 + 3 * 6 + 2 * 3 * 6  # start; 3 objects x 6 sites; a grasp and a transfer each
    assert v.composed == {"r-s": ("r", "s"), "r-b": ("r", "b"), "r-m": ("r", "m")}
    assert {("connection", "p-r-ti-ta-s-stack-1-2", "p-r-s-ta-ti-stack-1-2"),
            ("connection", "p-r-s-ta-ti-stack-1-2", "p-r-ti-ta-s-stack-1-2"),
            ("connection", "p-r-s-ta-ti-stack-1-2", "p-s-pl-stack-1-2"),
            ("connection", "p-s-pl-stack-1-2", "p-r-s-ta-ti-stack-1-2")} <= v.facts
    assert {("has-purpose", "p-s-pl-stack-1-2", "h2"), ("has-purpose", "p-r-ti-start", "initial")} <= v.facts
    assert not any(f[0] == "has-purpose" and p[f[1]].kind in ("grasp", "transfer") for f in v.facts)
    assert v.initial_on == {("on", "r", "p-r-ti-start"), ("on", "s", "p-s-pl-stack-1-2"),
                            ("on", "b", "p-b-pl-stack-1-1"), ("on", "m", "p-m-pl-stack-3-1")}
    assert set(v.new_objects.values()) == {"position", "robot"}
    assert v.entity_of == {"r": "R", "s": "S", "b": "B", "m": "M"}


def test_a_derived_name_given_twice_is_bad_input(tmp_path, scenes):
    """A pose of R named `ta-s-stack-1-2` would be the grasp position of S at stack-1-2: both
    derivations refuse the scene (the planner used to merge the two positions silently)."""
    data = ROOT / "tests" / "data"
    text = (data / "validate-scene.yaml").read_text(encoding="utf-8")
    text += "poses:\n  - {name: ta-s-stack-1-2, robot: R, x: 1.0, y: 1.0, purposes: [h1]}\n"
    path = tmp_path / "scene.yaml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as e:
        checker_vocabulary.derive(load_scene(path), lifted(D / "ghtp3" / "domain.pddl", data / "validate-problem.pddl"))
    assert "'P-R-TI-TA-S-STACK-1-2' is derived twice from the scene" in e.value.message
    assert e.value.file == str(path)
    with pytest.raises(InputError) as e:
        planner_vocabulary.derive(load_scene(path), lifted(D / "ghtp3" / "domain.pddl", data / "validate-problem.pddl"))
    assert "'P-R-TI-TA-S-STACK-1-2' comes from both poses.ta-s-stack-1-2 and grasps.R.S" in e.value.message


GHTP3 = D / "ghtp3"
LENGTH = D / "battery-length"
_STRIP_B = (("S M B - obj", "S M - obj"), ("(bigger_than B S) (bigger_than B M)", ""),
            ("(stacked M B) (stacked B floor-1)", ""), ("(bigger_than floor-1 B)", ""),
            ("(bigger_than floor-2 B)", ""), ("(bigger_than floor-3 B)", ""))
_ROADMAP_PL = (("TI TA PL - roadmap_type", "TI TA PL2 - roadmap_type"), (" PL)", " PL2)"))
# bad input: (instance, edits of the domain, edits of the problem, what the message says)
BAD = {
    "basic fact": (GHTP3, (), (("(:init", "(:init\n    (on R initial)"),), "derives all 'on' facts"),
    "purpose": (GHTP3, (), ((" initial - position_type", " - position_type"),), "purpose 'initial' is not"),
    "unlinked object": (GHTP3, (), _STRIP_B, "which p.pddl does not declare"),
    "robot type": (GHTP3, (), (("R - robot", "R - floor"),), "a scene robot needs type 'robot'"),
    "object type": (GHTP3, (), (("S M B - obj", "M B - obj\n    S - floor"),), "a scene object needs type 'obj'"),
    "constant": (GHTP3, _ROADMAP_PL, (), "roadmap-type constant PL"),
    "position name": (GHTP3, (), (("initial - position_type", "initial P-R-TI-START - position_type"),),
                      "'p-r-ti-start' is a position name derived from the scene"),
    "composition name": (GHTP3, (), (("initial - position_type", "initial R-S - position_type"),),
                         "'r-s' names the composition of R and S"),
    "measured init": (LENGTH, (), (("(= (battery R) 60)", "(= (battery R) 60) (= (trajectory-length initial h0) 3)"),),
                      "remove its value from :init"),
    "measured effect": (LENGTH, (("(decrease (battery ?r) (trajectory-length ?p1 ?p2))))",
                                  "(decrease (battery ?r) (trajectory-length ?p1 ?p2))"
                                  " (increase (trajectory-length ?p1 ?p2) 1)))"),),
                        (), "an effect cannot change it"),
}


def _edited(source: Path, edits, target: Path) -> Path:
    text = source.read_text(encoding="utf-8")
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new)
    target.write_text(text, encoding="utf-8")
    return target


@pytest.mark.parametrize("case", list(BAD))
def test_both_refuse_bad_input_alike(case, tmp_path, scenes):
    """The same bad input gets the same error (file, line, key, message) from both derivations."""
    where, domain_edits, problem_edits, says = BAD[case]
    domain = _edited(where / "domain.pddl", domain_edits, tmp_path / "d.pddl")
    problem = _edited(where / "problem.pddl", problem_edits, tmp_path / "p.pddl")
    scene = scenes(GHTP3 / "scene-1.yaml" if where == GHTP3 else D / "battery" / "scene.yaml")
    errors = []
    for module in (checker_vocabulary, planner_vocabulary):
        with pytest.raises(InputError) as e:
            module.derive(scene, lifted(domain, problem))
        errors.append(str(e.value))
    assert says in errors[0]
    assert errors[0] == errors[1]


def test_a_robot_has_the_type_of_composeds_second_argument(tmp_path, scenes):
    """docs/pddl-vocabulary.md's `(composed ?rc - robot ?r - robot ?o - obj)`: the robot R stands
    in `(composed R-O R O)` as ?r, so its PDDL object needs ?r's type; the composition gets ?rc's.
    (The planner, today, checks R against ?rc's type: with these types it refuses the task.)"""
    edits = (("robot support - locatable", "robot support - locatable\n    carrier - robot"),
             ("(composed ?rc - robot", "(composed ?rc - carrier"))
    domain = _edited(GHTP3 / "domain.pddl", edits, tmp_path / "d.pddl")
    v = checker_vocabulary.derive(scenes(GHTP3 / "scene-1.yaml"), lifted(domain, GHTP3 / "problem.pddl"))
    assert {v.new_objects[rc] for rc in v.composed} == {"carrier"}
