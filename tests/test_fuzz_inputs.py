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
