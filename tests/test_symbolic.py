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


# --- located errors: at the atom or the declaration that has them, the same whatever PYTHONHASHSEED ---

def _line(text, marker, n=1):
    """The line of the n-th line holding marker."""
    return [i for i, l in enumerate(text.splitlines(), 1) if marker in l][n - 1]


def _refused(tmp_path, domain=None, problem=None):
    """The InputError `load_task` raises for the GHTP-3 files with these replacements (old, new)."""
    d = _write(tmp_path, "d.pddl", DOMAIN.read_text().replace(*domain, 1)) if domain else DOMAIN
    p = _write(tmp_path, "p.pddl", PROBLEM.read_text().replace(*problem, 1)) if problem else PROBLEM
    for path, edit in ((d, domain), (p, problem)):
        assert not edit or edit[1] in path.read_text()
    with pytest.raises(InputError) as e:
        load_task(d, p, load_scene(SCENE))
    return e.value, (d if domain else p).read_text(), str(d if domain else p)


PRE = "(on ?r ?p1) (belongs-to ?p1 ?r TI)"


@pytest.mark.parametrize("which, old, new, marker, words", [
    # the predicate's first occurrence is its declaration (line 17), the wrong atom is in TRANSIT (line 28)
    ("domain", PRE, "(on ?r) (belongs-to ?p1 ?r TI)", "(on ?r) (belongs-to",
     "action TRANSIT: predicate 'on' takes 2 arguments, got 1"),
    ("domain", "(on ?rd ?p3) (not (stacked ?d1 ?d2))", "(on ?rd) (not (stacked ?d1 ?d2))", "(on ?rd) (not",
     "action TAKE_FROM: predicate 'on' takes 2 arguments, got 1"),
    # ?p is a parameter of `has-purpose` in :predicates (line 15), not of TRANSIT
    ("domain", PRE, "(on ?r ?p) (belongs-to ?p1 ?r TI)", "(on ?r ?p) (belongs-to", "action TRANSIT: variable ?p is not"),
    ("problem", "(on_top stack-2 floor-2)", "(on_top stack-2)", "(on_top stack-2)",
     ":init: predicate 'on_top' takes 2 arguments, got 1"),
    ("problem", "(height stack-3 h3))))", "(height stack-3))))", "(:goal", ":goal: predicate 'height' takes 2"),
])
def test_a_wrong_atom_is_reported_at_its_own_line(tmp_path, which, old, new, marker, words):
    err, text, path = _refused(tmp_path, **{which: (old, new)})
    assert err.message.startswith(words) and err.file == path
    assert err.line == _line(text, marker), err


@pytest.mark.parametrize("which, old, new, marker, words", [
    ("domain", "    robot support - locatable\n", "    robot support - locatable\n    robot - obj\n", "robot - obj",
     ":types: duplicate name 'robot' in typed list (already declared on line 8)"),
    ("domain", "(:constants TI TA PL - roadmap_type)", "(:constants TI TA PL\n ta - roadmap_type)", " ta - roadmap",
     ":constants: duplicate name 'ta' in typed list (already declared on line 10 as 'TA': PDDL names ignore case)"),
    ("problem", "    S M B - obj", "    S M B S - obj", "S M B S - obj",
     ":objects: duplicate name 'S' in typed list (already declared on this line)"),
    ("problem", "    S M B - obj\n", "    S M B - obj\n    m - robot\n", "m - robot",
     ":objects: duplicate name 'm' in typed list (already declared on line 7 as 'M': PDDL names ignore case)"),
    ("domain", "(:action TRANSFER", "(:action TRANSIT", ("(:action TRANSIT", 2),
     "action TRANSIT is defined twice (first on line 26)"),
    ("domain", "(:action TRANSFER", "(:action transit", "(:action transit",
     "action transit is defined twice (first on line 26 as 'TRANSIT': PDDL names ignore case)"),
    ("domain", "(:predicates", "(:predicates (on ?x - locatable)", "(on ?x - locatable ?p - position)",
     "predicate 'on' is declared twice (first on line 11)"),
    ("domain", ":parameters (?r - robot ?p1 ?p2 - position)", ":parameters (?r - robot ?p1 ?p1 - position)",
     ":parameters (?r - robot ?p1 ?p1", "action TRANSIT: parameter ?p1 is declared twice (both on this line)"),
    ("problem", "floor-1 floor-2 floor-3 - floor", "floor-1 floor-2 floor-3 - flor", "- flor",
     ":objects: unknown type 'flor' (of floor-1, floor-2, floor-3); did you mean 'floor'?"),
    ("domain", "(bigger_than ?d1 - support ?d2 - obj)", "(bigger_than ?d1 - suport ?d2 - obj)", "suport",
     "predicate bigger_than: types ['suport'] of term Variable(d1) are not in available types; did you mean"),
    ("domain", "(:constants TI TA PL - roadmap_type)", "(:constants TI TA PL - roadmaptype)", "(:constants",
     ":constants: types ['roadmaptype'] of term Constant(TI) are not in available types; did you mean 'roadmap_type'?"),
    ("domain", ":parameters (?r - robot ?p1 ?p2 - position)", ":parameters (?r - robot ?p1 ?p2 - place)", "- place",
     "action TRANSIT parameters: types ['place'] of term Variable(p1) are not in available types ("),
])
def test_a_name_declared_twice_or_an_undeclared_type_is_refused_at_its_line(tmp_path, which, old, new, marker, words):
    err, text, path = _refused(tmp_path, **{which: (old, new)})
    assert err.message.startswith(words) and err.file == path, err
    assert err.line == _line(text, *(marker if isinstance(marker, tuple) else (marker,))), err


def test_the_first_error_in_the_file_is_reported_whatever_the_hash_seed(tmp_path):
    """The package keeps predicates, objects and :init in sets; the error is the same every run."""
    import os
    import subprocess
    import sys

    d = _write(tmp_path, "d.pddl", DOMAIN.read_text().replace("(:predicates", "(:predicates (on ?x - locatable)"))
    p = _write(tmp_path, "p.pddl", PROBLEM.read_text().replace("S M B - obj", "S M B - ob"))
    # two :init atoms of a wrong type: the first written (line 12), not the first of a set
    p2 = _write(tmp_path, "p2.pddl", PROBLEM.read_text().replace("(on_top stack-2 floor-2)", "(on_top stack-2 h1)")
                .replace("(bigger_than floor-3 B))", "(bigger_than floor-3 B) (bigger_than h2 S))"))
    root = GHTP.parent.parent
    for files, words in (([d, PROBLEM], f"{d}:17: predicate 'on' is declared twice"),
                         ([DOMAIN, p], f"{p}:7: :objects: unknown type 'ob' (of S, M, B)"),
                         ([DOMAIN, p2], f"{p2}:12: :init: (on_top stack-2 h1): argument 2 of 'on_top' must be")):
        errs = {subprocess.run([sys.executable, "-m", "asymov_ompl.cli", "check", *map(str, files), str(SCENE)],
                               cwd=root, capture_output=True, text=True, timeout=120,
                               env=dict(os.environ, PYTHONHASHSEED=str(seed))).stderr for seed in (0, 1, 2, 3)}
        assert len(errs) == 1 and words in errs.pop()


def test_the_package_s_sets_are_printed_sorted():
    from asymov_ompl.symbolic.pddl_io import _line_of_message, _sorted_sets

    assert _sorted_sets("not in available types {'robot', 'obj', 'entity'}; also {'b', 'a'}") == \
        "not in available types {'entity', 'obj', 'robot'}; also {'a', 'b'}"
    text = DOMAIN.read_text()
    # the quoted name, not the first of the token list
    assert _line_of_message(text, "error while parsing tokens ['locatable', 'robot']: duplicate name 'obj' in "
                                  "typed list") == _line(text, "obj floor - support")
    assert _line_of_message(text.replace(" :typing", ""), "Missing PDDL requirement, :typing not found.") == 5


def test_two_values_of_one_fluent_are_reported_at_the_second(tmp_path):
    from asymov_ompl.symbolic.pddl_io import parse_domain, parse_problem
    from asymov_ompl.symbolic.schema import lift

    dom = DOMAIN.read_text().replace(":equality)", ":equality :numeric-fluents)").replace(
        "(:action TRANSIT", "(:functions (fuel ?r - robot))\n  (:action TRANSIT", 1)
    prob = PROBLEM.read_text().replace("(:init", "(:init (= (fuel R) 3)\n    (on_top stack-3 floor-3) (= (fuel r) 4)")
    d, p = _write(tmp_path, "d.pddl", dom), _write(tmp_path, "p.pddl", prob)
    (da, dt), (pa, pt) = parse_domain(d), parse_problem(p)
    with pytest.raises(InputError, match=r":init gives \(fuel R\) two values") as e:
        lift(da, dt, d, pa, pt, p)
    assert e.value.line == _line(prob, "(= (fuel r) 4)")


def test_the_parser_tables_are_cached_and_a_broken_cache_file_is_rebuilt(tmp_path, monkeypatch):
    """The parsers' LALR tables are kept between processes (the user's cache, ASYMOV_CACHE or its
    former name ASYMOV_PARSER_CACHE); a file there that cannot be read is rebuilt, and "off" keeps
    nothing: the cache is never an error."""
    from pddl.parser.domain import DomainParser

    from asymov_ompl.symbolic import pddl_io

    text = (GHTP / "domain.pddl").read_text()
    monkeypatch.delenv("ASYMOV_CACHE", raising=False)
    monkeypatch.setenv("ASYMOV_PARSER_CACHE", str(tmp_path / "tables"))
    _, parser = pddl_io._lark(DomainParser)
    (cached,) = (tmp_path / "tables").iterdir()
    expected = str(parser.parse(text))
    cached.write_bytes(b"not a pickle\n\x00\x01")
    _, parser = pddl_io._lark(DomainParser)
    assert str(parser.parse(text)) == expected
    assert cached.read_bytes().startswith(b"not a pickle") is False  # written again, whole
    _, parser = pddl_io._lark(DomainParser)  # and loaded from it
    assert str(parser.parse(text)) == expected
    monkeypatch.setenv("ASYMOV_CACHE", "off")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    pddl_io._lark(DomainParser)
    assert not (tmp_path / "xdg").exists()
