"""Grounding by relaxed reachability: the semi-naive rounds find exactly what joining everything
again each round finds."""
from asymov_ompl.scene.loader import load_scene
from asymov_ompl.symbolic import grounding as G
from asymov_ompl.symbolic.task import load_task
from support import DOMAIN, PROBLEM, ROOT


def naive(task, init):
    """Every schema joined against the whole index, round after round, until nothing is new."""
    index = G._Index()
    for a in init:
        index.add(a)
    fluents = G.fluent_predicates(task)
    static = {a for a in init if a[0] not in fluents}
    found = set()
    while True:
        new = set()
        for schema in task.actions:
            for b in list(G._bindings(schema, task, index, static, fluents)):
                key = (schema.name,) + tuple(b[v] for v, _ in schema.params)
                if key not in found:
                    new.add(key)
                    for lit in schema.add:
                        index.add(G._subst(lit, b))
        if not new:
            return found
        found |= new


def test_semi_naive_rounds_find_every_reachable_action():
    for problem, scene in ((PROBLEM, ROOT / "domains/ghtp3/scene-3.yaml"),
                           (ROOT / "domains/passing/problem.pddl", ROOT / "domains/passing/scene.yaml")):
        domain = DOMAIN if scene.parent.name == "ghtp3" else ROOT / "domains/doorway/domain.pddl"
        task = load_task(domain, problem, load_scene(scene))
        init = set(task.init.atoms) | set(task.static)
        actions, _ = G.ground(task.lifted, init)
        assert {(a.name,) + a.args for a in actions} == naive(task.lifted, init)
        assert len(actions) == len(task.actions) > 0
