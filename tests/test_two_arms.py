"""Several arms in one scene: each arm's motions avoid the others where they stand (the arm as a
body placed by its kinematics, roadmaps/avoidance.py), starts that touch are refused, and a plan
of domains/arm-relay (two Pandas hand two disks over a counter) is found and validated.
"""

import numpy as np
import pinocchio as pin
import pytest

from asymov_ompl.errors import InputError
from asymov_ompl.roadmaps.avoidance import Other, avoided
from asymov_ompl.roadmaps.roadmap_set import RoadmapSet
from asymov_ompl.scene.loader import load_scene
from asymov_ompl.symbolic.task import load_task
from support import ROOT, asymov, plan_by_backend

RELAY = ROOT / "domains" / "arm-relay"
DOMAIN, PROBLEM, SCENE = ROOT / "domains" / "relay" / "domain.pddl", RELAY / "problem.pddl", RELAY / "scene.yaml"


@pytest.fixture(scope="module")
def rm():
    scene = load_scene(SCENE)
    return RoadmapSet(scene, load_task(DOMAIN, PROBLEM, scene).vocabulary, 1, None)


def counter_grasp(rm, robot):
    return rm._grasps[(robot, "D1", "counter-1")][0]


def test_the_counter_is_the_only_site_both_arms_reach(rm):
    """The scene's premise, from inverse kinematics: A has top grasps at the south sites and the
    counter, B at the north ones and the counter, neither at the other's."""
    reach = {r: {s for (rr, o, s), qs in rm._grasps.items() if rr == r and o == "D1" and qs} for r in "AB"}
    assert reach["A"] == {"stack-s1-1", "stack-s2-1", "counter-1"}
    assert reach["B"] == {"stack-n1-1", "stack-n2-1", "counter-1"}


def test_two_arms_cannot_both_reach_into_the_counter(rm):
    """The counter is the one site both reach: an arm at its grasp there collides with the other
    one at its own (so a plan has them take turns); the other at its start is clear of it."""
    a, b = counter_grasp(rm, "A"), counter_grasp(rm, "B")
    checker = rm.context_checker("a/ti")
    others = avoided(rm, "a", {}, {"b": Other("b/ti", b, "grasp")})
    assert [o.name for o in others] == ["b"] and others[0].pose is None  # placed by its kinematics
    assert checker.part_hits([a], [(o.name, o.shapes, o.pose) for o in others])["body"] == {"b"}
    start = tuple(rm.scene.robot("B").start_q)
    clear = avoided(rm, "a", {}, {"b": Other("b/ti", start, "start")})
    assert checker.part_hits([a], [(o.name, o.shapes, o.pose) for o in clear])["body"] == set()


def test_the_context_broad_phase_gives_the_verdicts_of_every_pair(rm):
    """ArmChecks decides a context's pairs after a sphere broad phase over runs of configurations;
    on configurations around the counter (where the arms meet) and random ones, its verdicts are
    those of pinocchio checking every pair at every configuration."""
    rng = np.random.default_rng(3)
    checker = rm.context_checker("a-d1/ta")
    lo, hi = (np.array(v) for v in rm._arms["a-d1/ta"].limits)
    a0, b0 = np.array(counter_grasp(rm, "A")), np.array(counter_grasp(rm, "B"))
    met = apart = 0
    for k in range(60):
        if k % 2:
            qa = np.clip(a0 + rng.normal(0, 0.15, 7), lo, hi)
            qb = np.clip(b0 + rng.normal(0, 0.15, 7), lo, hi)
        else:
            qa, qb = rng.uniform(lo, hi), rng.uniform(lo, hi)
        path = qa + np.linspace(0, 1, 11)[:, None] * (rng.normal(0, 0.05, 7))  # a short run of configurations
        path = np.clip(path, lo, hi)
        others = [("b", rm.solids("b/ti", qb), None)]
        got = checker.part_hits(path, others)
        gm, gd, pairs, _, _ = checker._context(others)
        want = {"body": set(), "held": set()}
        for q in path:
            pin.computeCollisions(checker.model, checker._data, gm, gd, q, False)
            for i, (part, name) in enumerate(pairs):
                if gd.collisionResults[i].isCollision():
                    want[part].add(name)
        assert got == want, k
        met += bool(want["body"] or want["held"])
        apart += not (want["body"] or want["held"])
    assert met >= 10 and apart >= 10  # both verdicts were tried


def test_arms_touching_at_their_starts_are_refused(tmp_path):
    text = SCENE.read_text().replace("base: {x: 0.0, y: 0.55, z: 0.0, yaw: -1.5707963}",
                                     "base: {x: 0.0, y: -0.45, z: 0.0, yaw: -1.5707963}")
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    scene = load_scene(path)
    rs = RoadmapSet(scene, load_task(DOMAIN, PROBLEM, scene).vocabulary, 1, None)
    with pytest.raises(InputError) as info:
        rs.check_start()
    assert info.value.key == "robots.A.start" and "robot(s) B" in info.value.message


@pytest.mark.parametrize("backend", ["auto", "kairos"])
def test_arm_relay_is_planned_with_both_arms_and_validated(arm_relay_json, backend, tmp_path):
    out, doc = plan_by_backend(backend, arm_relay_json, tmp_path, DOMAIN, PROBLEM, SCENE)
    movers = {s["robot"] for s in doc["plan"] if s.get("motion")}
    assert movers == {"A", "B"}
    # the arms move at the same time where what they sweep is apart (and the validator replayed it)
    assert doc["schedule"]["parallel"] and doc["schedule"]["makespan"] < doc["schedule"]["sequential"]
    motions = [s for s in doc["plan"] if s.get("motion")]
    assert any(a["robot"] != b["robot"] and a["t_start"] < b["t_end"] and b["t_start"] < a["t_end"]
               for a in motions for b in motions)
    v = asymov("validate", DOMAIN, PROBLEM, SCENE, out)
    assert v.returncode == 0 and v.stdout.startswith("valid"), v.stdout + v.stderr


def test_the_grasps_inverse_kinematics_is_cached_with_the_roadmaps(tmp_path, monkeypatch):
    """A second RoadmapSet on the same cache finds every grasp, approach and the random
    generator's state as the first computed them, without running the inverse kinematics; a
    change of what it reads (the seed) computes them again."""
    import asymov_ompl.geometry.arm_body as arm_body  # what roadmap_set calls for an arm

    scene = load_scene(SCENE)
    vocab = load_task(DOMAIN, PROBLEM, scene).vocabulary
    first = RoadmapSet(scene, vocab, 1, tmp_path)

    def no_ik(*args, **kwargs):
        raise AssertionError("inverse kinematics run despite the cache")

    monkeypatch.setattr(arm_body, "top_grasps", no_ik)
    monkeypatch.setattr(arm_body, "approach", no_ik)
    second = RoadmapSet(scene, vocab, 1, tmp_path)
    assert second._grasps == first._grasps and second._extra == first._extra
    assert any(second._grasps.values())
    with pytest.raises(AssertionError, match="inverse kinematics"):
        RoadmapSet(scene, vocab, 2, tmp_path)
