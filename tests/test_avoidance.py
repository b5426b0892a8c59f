"""What a moving robot avoids in a context (roadmaps/avoidance.py): the collision rule applied to a
world, the one place the planner's search and post-processing get it from.

On domains/ghtp3-two (two fork-lifts; S on M on B on stack-1; roadmaps not built: the rule needs
the footprints and the placements only), with real collision checks at configurations placed by
hand: the carried object passes above what is stacked below the site it was just taken from and
the site it is put on next, never the robot's body; another robot's load just taken from another
level of the same column passes too, its body does not.
"""
import numpy as np
import pytest

from asymov_ompl.geometry.collision import StaticChecker
from asymov_ompl.roadmaps.avoidance import Holding, Other, avoided, blockers, config_validity
from asymov_ompl.roadmaps.roadmap_set import RoadmapSet
from asymov_ompl.scene.loader import load_scene
from asymov_ompl.symbolic.task import load_task
from support import DOMAIN, ROOT

TWO = ROOT / "domains" / "ghtp3-two"


@pytest.fixture(scope="module")
def rm():
    scene = load_scene(TWO / "scene.yaml")
    task = load_task(DOMAIN, TWO / "problem.pddl", scene)
    return RoadmapSet(scene, task.vocabulary, 0, None)


def by_tag(bodies):
    return {b.tag: b for b in bodies}


def test_the_carried_object_passes_above_the_stack_it_was_just_taken_from(rm):
    placed = {"m": "stack-1-2", "b": "stack-1-1"}
    bodies = avoided(rm, "r-s", placed, {}, Holding(took_from="stack-1-3"))
    assert [b.name for b in bodies] == ["b", "m"]
    assert all(b.held_passes and not b.for_put for b in bodies)
    # ... but the robot's body still avoids them, and nothing passes once it has moved away
    assert all(b.blocks(True, False) for b in bodies)
    assert not any(b.held_passes for b in avoided(rm, "r-s", placed, {}, Holding()))


def test_raised_above_the_stack_it_puts_its_object_on_next_is_marked_as_such(rm):
    placed = {"m": "stack-2-1", "b": "stack-1-1"}
    tags = by_tag(avoided(rm, "r-s", placed, {}, Holding(took_from="stack-1-2", puts_on="stack-2-2")))
    assert tags[("site", "b", "stack-1-1")].held_passes and not tags[("site", "b", "stack-1-1")].for_put
    assert tags[("site", "m", "stack-2-1")].held_passes and tags[("site", "m", "stack-2-1")].for_put
    # an object above the put site, or in another column, is avoided whole
    tags = by_tag(avoided(rm, "r-s", {"m": "stack-2-3", "b": "stack-3-1"}, {}, Holding(puts_on="stack-2-2")))
    assert not any(b.held_passes for b in tags.values())


def test_another_robots_load_just_taken_from_the_same_column_passes_its_body_does_not(rm):
    q = tuple(float(v) for v in rm.scene.robot("R2").start.xyyaw())
    others = {"r2-m": Other("r2-m/ta", q, 7, took_from="stack-1-2")}
    tags = by_tag(avoided(rm, "r-s", {}, others, Holding(took_from="stack-1-3")))
    body, load = tags[("body", "r2-m", "r2-m/ta", 7)], tags[("load", "r2-m", "r2-m/ta", 7, "stack-1-2")]
    assert load.held_passes and not body.held_passes
    assert body.name == load.name == "r2-m"
    # the mover took its own from another column, or has moved since: the load is avoided
    for holding in (Holding(took_from="stack-2-3"), Holding()):
        tags = by_tag(avoided(rm, "r-s", {}, others, holding))
        assert not tags[("load", "r2-m", "r2-m/ta", 7, "stack-1-2")].held_passes
    # a robot that has moved since its take is one body: its whole footprint
    (whole,) = avoided(rm, "r-s", {}, {"r2-m": Other("r2-m/ta", q, 7)}, Holding(took_from="stack-1-3"))
    assert whole.kind == "node" and not whole.held_passes
    assert len(whole.shapes) == len(rm.footprint_shapes("r2-m/ta"))


def grasp_config(rm, robot, obj, site):
    """A configuration of the robot holding the object at the site (the first grasp sampled)."""
    return rm._grasps[(robot, obj, site)][0]


def test_checks_count_the_body_always_and_the_carried_object_as_the_rule_says(rm):
    """At R's grasp of S on stack-1-3, the held S overlaps M and B below it (its body touches
    neither): that configuration is blocked unless S was just taken from stack-1-3."""
    q = np.array([grasp_config(rm, "R", "S", "stack-1-3")], dtype=float)
    checker = rm.context_checker("r-s/ta")
    placed = {"m": "stack-1-2", "b": "stack-1-1"}
    hits = checker.part_hits(q, [(b.name, b.shapes, b.pose) for b in avoided(rm, "r-s", placed, {})])
    assert hits["held"] == {"m", "b"} and not hits["body"]  # the geometry: held part over the stack
    assert blockers(checker, q, avoided(rm, "r-s", placed, {})) == ["b", "m"]
    assert blockers(checker, q, avoided(rm, "r-s", placed, {}, Holding(took_from="stack-1-3"))) == []
    static = StaticChecker(rm.scene.workspace, rm.scene.obstacles, rm.checked["r-s/ta"])
    assert config_validity(rm, "r-s/ta", static, avoided(rm, "r-s", placed, {}, Holding("stack-1-3")))(*q[0])
    assert not config_validity(rm, "r-s/ta", static, avoided(rm, "r-s", placed, {}))(*q[0])


def test_one_configurations_verdict_is_the_rules_on_every_pair_near_a_stack(rm):
    """`config_validity` (post-processing's and the bridges' check of one configuration, which
    asks coal only about the pairs whose contact would block) gives the verdict of `blockers`
    (every part against every body, then the rule) at configurations around R's grasps of S and M,
    with the carried object passing above the stack or not, and with another robot's body and just
    taken load beside it."""
    rng = np.random.default_rng(7)
    q2 = tuple(float(v) for v in rm.scene.robot("R2").start.xyyaw())
    worlds = [({"m": "stack-1-2", "b": "stack-1-1"}, {}, Holding(took_from="stack-1-3")),
              ({"m": "stack-1-2", "b": "stack-1-1"}, {}, Holding()),
              ({"b": "stack-1-1"}, {"r2-m": Other("r2-m/ta", q2, 7, took_from="stack-1-2")}, Holding(took_from="stack-1-3")),
              ({"m": "stack-2-1", "b": "stack-1-1"}, {}, Holding(took_from="stack-1-2", puts_on="stack-2-2"))]
    centres = [grasp_config(rm, "R", "S", "stack-1-3"), grasp_config(rm, "R", "S", "stack-2-2"),
               grasp_config(rm, "R", "M", "stack-1-2")]
    configs = [(c[0] + dx, c[1] + dy, c[2] + dyaw) for c in centres
               for dx, dy, dyaw in rng.uniform([-0.6, -0.6, -0.8], [0.6, 0.6, 0.8], (120, 3))]
    checker = rm.context_checker("r-s/ta")
    static = StaticChecker(rm.scene.workspace, rm.scene.obstacles, rm.checked["r-s/ta"])
    verdicts = set()
    for placed, others, holding in worlds:
        bodies = avoided(rm, "r-s", placed, others, holding)
        valid = config_validity(rm, "r-s/ta", static, bodies)
        for q in configs:
            expected = static.is_valid(*q) and not blockers(checker, np.array([q], dtype=float), bodies)
            assert valid(*q) == expected, (placed, holding, q)
            verdicts.add((expected, bool(checker.part_hits(np.array([q]), [(b.name, b.shapes, b.pose) for b in bodies])["held"])))
    assert {(True, True), (False, True), (True, False), (False, False)} <= verdicts  # held contacts that pass and that block
