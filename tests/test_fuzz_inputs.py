"""Property: whatever values a scene file holds, reading it either gives a scene or a located
InputError (exit 2), never another exception. Hypothesis edits up to three values of the GHTP-3
scene (numbers of any size, nan, inf, text, lists, mappings, nothing) a few hundred times."""
import copy

import pytest
import yaml

from asymov_ompl.errors import InputError
from asymov_ompl.scene.loader import load_scene
from support import SCENE1

hypothesis = pytest.importorskip("hypothesis")
st = hypothesis.strategies

BASE = yaml.safe_load(SCENE1.read_text())


def _leaves(d, path=()):
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _leaves(v, path + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield from _leaves(v, path + (i,))
    else:
        yield path


LEAVES = list(_leaves(BASE))
VALUES = st.one_of(st.integers(-10**20, 10**20), st.floats(allow_nan=True, allow_infinity=True),
                   st.text(max_size=5), st.booleans(), st.none(), st.lists(st.integers(-3, 3), max_size=4),
                   st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))


@hypothesis.settings(max_examples=300, deadline=None, derandomize=True,
                     suppress_health_check=list(hypothesis.HealthCheck))
@hypothesis.given(edits=st.lists(st.tuples(st.sampled_from(LEAVES), VALUES), min_size=1, max_size=3))
def test_any_scene_values_give_a_scene_or_a_located_error(tmp_path_factory, edits):
    data = copy.deepcopy(BASE)
    for path, value in edits:
        node = data
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = value
    path = tmp_path_factory.mktemp("fuzz") / "scene.yaml"
    path.write_text(yaml.safe_dump(data))
    try:
        load_scene(path)
    except InputError as e:
        assert e.file == str(path) and str(e)


# --- plan documents: the validator's input ----------------------------------------------------------
DOORWAY = SCENE1.parent.parent / "doorway"


@pytest.fixture(scope="module")
def doorway_plan(tmp_path_factory):
    import json
    import subprocess
    import sys

    out = tmp_path_factory.mktemp("doorway") / "plan.json"
    run = subprocess.run([sys.executable, "-m", "asymov_ompl.cli", "plan", str(DOORWAY / "domain.pddl"),
                          str(DOORWAY / "problem.pddl"), str(DOORWAY / "scene.yaml"), "--seed", "0",
                          "--json", str(out), "--roadmap-cache", "off"], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    from asymov_ompl.checker.validate import load_inputs

    return json.loads(out.read_text()), load_inputs(DOORWAY / "domain.pddl", DOORWAY / "problem.pddl",
                                                   DOORWAY / "scene.yaml")


PLAN_VALUES = st.one_of(VALUES, st.just([]), st.just([[0.0, 0.0]]), st.just({"path": None}),
                        st.just("TRANSIT"), st.floats(-100, 100))


@hypothesis.settings(max_examples=300, deadline=None, derandomize=True,
                     suppress_health_check=list(hypothesis.HealthCheck))
@hypothesis.given(data=st.data())
def test_any_plan_document_is_judged_never_a_crash(doorway_plan, data):
    """Whatever a plan JSON holds (values replaced anywhere: names, paths, numbers, structure), the
    validator answers valid or a violation, or refuses the document as bad input."""
    from asymov_ompl.checker.validate import validate_plan

    doc, inputs = doorway_plan
    doc = copy.deepcopy(doc)
    leaves = list(_leaves(doc)) + [("plan", i) for i in range(len(doc["plan"]))] + [("plan",)]
    for _ in range(data.draw(st.integers(1, 3))):
        path = data.draw(st.sampled_from(leaves))
        node = doc
        try:
            for k in path[:-1]:
                node = node[k]
            node[path[-1]] = data.draw(PLAN_VALUES)
        except (KeyError, IndexError, TypeError):
            continue  # an earlier edit removed this place
    try:
        report = validate_plan(doc, inputs)
    except InputError as e:
        assert str(e)
    else:
        assert report.valid in (True, False) and (report.valid or report.violations[0].message)
