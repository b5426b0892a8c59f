"""An arm and a mobile base in one scene (domains/fetch): to an arm, a mobile base and what it
carries are vertical prisms of their footprints; to a mobile base, an arm is the floor's shadow of
its geometry (each link's bounding sphere as a disc: conservative). The scene's premises, the two
views of each other, and a plan found, scheduled with both robots at once, and validated.
"""

import numpy as np
import pytest

from asymov_ompl.roadmaps.avoidance import Other, avoided
from asymov_ompl.roadmaps.roadmap_set import RoadmapSet
from asymov_ompl.scene.loader import load_scene
from asymov_ompl.symbolic.task import load_task
from support import ROOT, asymov, plan_by_backend

FETCH = ROOT / "domains" / "fetch"
DOMAIN, PROBLEM, SCENE = ROOT / "domains" / "relay" / "domain.pddl", FETCH / "problem.pddl", FETCH / "scene.yaml"


@pytest.fixture(scope="module")
def rm():
    scene = load_scene(SCENE)
    return RoadmapSet(scene, load_task(DOMAIN, PROBLEM, scene).vocabulary, 1, None)


def entries(bodies):
    return [(b.name, b.shapes, b.pose) for b in bodies]


def test_the_arm_reaches_the_handover_and_the_shelves_only(rm):
    reach = {s for (r, o, s), qs in rm._grasps.items() if r == "P" and o == "D1" and qs}
    assert reach == {"handover-1", "shelf-1-1", "shelf-2-1"}


def test_the_wall_keeps_the_mobile_base_from_the_shelves(rm):
    """F's grasps of the shelves exist in the plane, but the wall cuts them off from its start:
    its transit roadmap (precomputed) puts them in other components."""
    rm.build(precompute=True)
    rmap, start = rm.roadmaps["f/ti"], min(rm.position_nodes("p-f-ti-start"))
    handover = rm.position_nodes("p-f-ti-ta-d1-handover-1")
    shelf = rm.position_nodes("p-f-ti-ta-d1-shelf-1-1")
    assert any(rmap.same_component(start, n) for n in handover)
    assert not any(rmap.same_component(start, n) for n in shelf)


def test_to_the_arm_a_mobile_base_is_a_prism_at_every_height(rm):
    """F (15 cm tall) standing under the arm's hand, reaching down to the handover site from its
    start posture, blocks the arm whatever the hand's height; F further away does not."""
    hand = rm._arms["p/ti"].ee_pose(rm.scene.robot("P").start_q)[:3, 3]
    assert hand[2] > 0.3  # the hand is well above F's top
    checker = rm.context_checker("p/ti")
    q = [tuple(rm.scene.robot("P").start_q)]
    under = avoided(rm, "p", {}, {"f": Other("f/ti", (float(hand[0]), float(hand[1]), 0.0), "under")})
    assert checker.part_hits(q, entries(under))["body"] == {"f"}
    away = avoided(rm, "p", {}, {"f": Other("f/ti", (1.5, 0.0, 3.14159), "start")})
    assert checker.part_hits(q, entries(away))["body"] == set()


def test_to_the_mobile_base_an_arm_is_the_shadow_of_its_geometry(rm):
    """F on the arm's base collides with it; F at its start does not; the arm reaching for the
    handover casts its shadow on F's grasp of it (so F waits, or P does)."""
    checker = rm.context_checker("f/ti")
    arm_start = avoided(rm, "f", {}, {"p": Other("p/ti", tuple(rm.scene.robot("P").start_q), "start")})
    assert checker.part_hits(np.array([[0.0, 0.0, 0.0]]), entries(arm_start))["body"] == {"p"}
    assert checker.part_hits(np.array([[1.5, 0.0, 3.14159]]), entries(arm_start))["body"] == set()
    f_at_handover = rm._grasps[("F", "D1", "handover-1")]
    p_at_handover = rm._grasps[("P", "D1", "handover-1")][0]
    reaching = avoided(rm, "f", {}, {"p": Other("p/ti", p_at_handover, "grasp")})
    assert any(checker.part_hits(np.array([q]), entries(reaching))["body"] for q in f_at_handover)


@pytest.mark.parametrize("backend", ["auto", "kairos"])
def test_fetch_is_planned_with_both_robots_at_once_and_validated(fetch_json, backend, tmp_path):
    out, doc = plan_by_backend(backend, fetch_json, tmp_path, DOMAIN, PROBLEM, SCENE)
    assert {s["robot"] for s in doc["plan"] if s.get("motion")} == {"F", "P"}
    dims = {s["robot"]: len(s["motion"]["path"][0]) for s in doc["plan"] if s.get("motion")}
    assert dims == {"F": 3, "P": 7}
    # the base and the arm act at the same time where what they sweep is apart (validated in time)
    assert doc["schedule"]["parallel"] and doc["schedule"]["makespan"] < doc["schedule"]["sequential"]
    steps = [s for s in doc["plan"] if s.get("robot")]
    assert any(a["robot"] != b["robot"] and a["t_start"] < b["t_end"] and b["t_start"] < a["t_end"]
               for a in steps for b in steps)
    v = asymov("validate", DOMAIN, PROBLEM, SCENE, out)
    assert v.returncode == 0 and v.stdout.startswith("valid"), v.stdout + v.stderr
