"""The symbolic layer: parsing with located errors, the derived basic vocabulary, grounding."""
from pathlib import Path

import pytest

from asymov_ompl.errors import InputError
from asymov_ompl.scene.loader import load_scene
from asymov_ompl.symbolic.effects import Compose, Decompose, Motion, classify
from asymov_ompl.symbolic.task import load_task

GHTP = Path(__file__).resolve().parent.parent / "domains" / "ghtp3"
DOMAIN, PROBLEM, SCENE = GHTP / "domain.pddl", GHTP / "problem.pddl", GHTP / "scene-1.yaml"


@pytest.fixture(scope="module")
def task():
    return load_task(DOMAIN, PROBLEM, load_scene(SCENE))


def test_positions_are_derived_per_object_and_site(task):
    v = task.vocabulary
    # 3 objects x 9 sites for each of PL, grasp (TI) and transfer (TA), plus the robot's start
    kinds = [p.kind for p in v.positions.values()]
    assert kinds.count("placement") == 27
    assert kinds.count("grasp") == 27
    assert kinds.count("transfer") == 27
    assert kinds.count("pose") == 1
    g = v.positions["p-r-ti-ta-s-stack-1-3"]
    assert (g.owner, g.roadmap, g.obj, g.site) == ("r", "ti", "S", "stack-1-3")
    assert v.composed == {"r-s": ("r", "s"), "r-m": ("r", "m"), "r-b": ("r", "b")}


def test_fixed_facts_come_from_the_scene(task):
    f = task.vocabulary.facts
    assert ("composed", "r-b", "r", "b") in f
    assert ("belongs-to", "p-r-ti-ta-s-stack-1-3", "r", "ti") in f
    assert ("belongs-to", "p-r-s-ta-ti-stack-1-3", "r-s", "ta") in f
    assert ("belongs-to", "p-b-pl-stack-3-1", "b", "pl") in f
    for a, b in (("p-r-ti-ta-m-stack-2-2", "p-r-m-ta-ti-stack-2-2"), ("p-r-m-ta-ti-stack-2-2", "p-m-pl-stack-2-2")):
        assert ("connection", a, b) in f and ("connection", b, a) in f
    assert ("has-purpose", "p-m-pl-stack-2-3", "stack-2") in f
    assert ("has-purpose", "p-m-pl-stack-2-3", "h3") in f
    assert ("has-purpose", "p-r-ti-start", "initial") in f
    assert task.vocabulary.initial_on == {("on", "r", "p-r-ti-start"), ("on", "s", "p-s-pl-stack-1-3"),
                                          ("on", "m", "p-m-pl-stack-1-2"), ("on", "b", "p-b-pl-stack-1-1")}


def test_applicable_actions_and_successors(task):
    app = task.applicable(task.init)
    # from the start the robot can only drive: to each of the 27 grasp positions
    assert {a.name for a in app} == {"transit"} and len(app) == 27
    to_s = next(a for a in app if a.args == ("r", "p-r-ti-start", "p-r-ti-ta-s-stack-1-3"))
    s1 = to_s.apply(task.init)
    takes = [a for a in task.applicable(s1) if a.name == "take_from"]
    assert len(takes) == 1 and takes[0].args[4] == "s"  # only the top disk can be taken
    s2 = takes[0].apply(s1)
    assert ("on", "r-s", "p-r-s-ta-ti-stack-1-3") in s2 and ("on", "s", "p-s-pl-stack-1-3") not in s2
    assert not task.is_goal(s2)


def test_geometric_effects_are_read_from_on(task):
    by_name = {}
    for a in task.actions:
        by_name.setdefault(a.name, a)
    assert isinstance(classify(by_name["transit"], task.vocabulary), Motion)
    m = classify(by_name["transfer"], task.vocabulary)
    assert isinstance(m, Motion) and m.roadmap == "ta"
    assert isinstance(classify(by_name["take_from"], task.vocabulary), Compose)
    assert isinstance(classify(by_name["stack_on"], task.vocabulary), Decompose)


def test_problem_text_round_trips_through_the_parser(task, tmp_path):
    from asymov_ompl.symbolic.pddl_io import parse_problem

    p = tmp_path / "p.pddl"
    p.write_text(task.problem_text())
    prob, _ = parse_problem(p)
    assert len(prob.objects) == len(task.lifted.objects) - len(task.lifted.constants)


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_syntax_error_names_file_and_line(tmp_path):
    bad = DOMAIN.read_text().replace("(:action TRANSFER", "(:action TRANSFER )", 1)
    d = _write(tmp_path, "d.pddl", bad)
    with pytest.raises(InputError) as e:
        load_task(d, PROBLEM, load_scene(SCENE))
    assert e.value.file == str(d)
    line = next(i for i, l in enumerate(bad.splitlines(), 1) if "(:action TRANSFER )" in l)
    assert e.value.line == line


def test_undeclared_predicate_is_located(tmp_path):
    bad = DOMAIN.read_text().replace("(on_top ?stack ?d1) (stacked ?d1 ?d2)", "(on_top ?stack ?d1) (stackd ?d1 ?d2)")
    d = _write(tmp_path, "d.pddl", bad)
    with pytest.raises(InputError, match="stackd.*not declared") as e:
        load_task(d, PROBLEM, load_scene(SCENE))
    assert e.value.line == next(i for i, l in enumerate(bad.splitlines(), 1) if "stackd" in l)


def test_basic_facts_in_the_problem_are_rejected(tmp_path):
    text = PROBLEM.read_text().replace("(:init", "(:init\n    (on R initial)")
    p = _write(tmp_path, "p.pddl", text)
    with pytest.raises(InputError, match="derives all 'on' facts") as e:
        load_task(DOMAIN, p, load_scene(SCENE))
    assert e.value.line == next(i for i, l in enumerate(text.splitlines(), 1) if "(on R initial)" in l)


def test_unknown_purpose_names_the_scene_key(tmp_path):
    text = PROBLEM.read_text().replace(" initial - position_type", " - position_type")
    p = _write(tmp_path, "p.pddl", text)
    with pytest.raises(InputError, match="purpose 'initial' is not a PDDL object") as e:
        load_task(DOMAIN, p, load_scene(SCENE))
    assert e.value.key == "robots.R"


def test_missing_basic_predicate(tmp_path):
    text = DOMAIN.read_text().replace("(connection ?p1 ?p2 - position)", "")
    text = text.replace("(connection ?p1 ?p3) (connection ?p3 ?p2)", "").replace(
        "(connection ?p3 ?p1) (connection ?p3 ?p2)", "").replace("(connection ?p2 ?place)", "")
    d = _write(tmp_path, "d.pddl", text)
    with pytest.raises(InputError, match="basic predicate \\(connection"):
        load_task(d, PROBLEM, load_scene(SCENE))


def test_unlinked_scene_object(tmp_path):
    text = PROBLEM.read_text().replace("S M B - obj", "S M - obj")
    text = text.replace("(bigger_than B S) (bigger_than B M)", "").replace("(stacked M B) (stacked B floor-1)", "")
    text = text.replace("(bigger_than floor-1 B)", "").replace("(bigger_than floor-2 B)", "").replace(
        "(bigger_than floor-3 B)", "")
    p = _write(tmp_path, "p.pddl", text)
    with pytest.raises(InputError, match="'B'.*does not declare") as e:
        load_task(DOMAIN, p, load_scene(SCENE))
    assert e.value.key == "objects.B"
