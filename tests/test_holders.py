"""Each robot's hold is its own (issue 12): what one fork-lift holds, and above which stack, stays
true while the other acts (docs/scene-format.md, "Collision rule").

The unit tests drive the geometric layer (oracle/layer.py) on domains/ghtp3-two (GHTP-3 instance
(1) with a second fork-lift R2) action by action, as the search would, on roadmaps of 200
milestones instead of 600 (the same world, built in a few seconds). R takes S off stack-1 and
keeps it there while R2 acts: S stays held above M and B (its first motion is not checked against
them), and R2 can take M from beneath it (two objects just taken from one column are held one
above the other). The contrasts drop R's mark, as the single marker of earlier versions did
whenever another robot moved: then both are collisions. The end-to-end test plans the instance as
a user does (seed 1: 21 actions, domains/ghtp3-two/README.md) and checks the plan with the
independent validator, which implements the rule on its own (checker/validate.py).
"""
import json

import pytest

from asymov_ompl.oracle.layer import PICKED, RAISED, GeometricLayer, mark
from asymov_ompl.roadmaps.context import ObjectContacts
from asymov_ompl.roadmaps.roadmap import set_seed
from asymov_ompl.roadmaps.roadmap_set import RoadmapSet
from asymov_ompl.scene.collision_rule import held_apart
from asymov_ompl.scene.loader import load_scene
from asymov_ompl.symbolic.task import load_task
from support import DOMAIN, ROOT, asymov

TWO = ROOT / "domains" / "ghtp3-two"
PROBLEM, SCENE = TWO / "problem.pddl", TWO / "scene.yaml"


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    path = tmp_path_factory.mktemp("ghtp3-two") / "scene.yaml"
    path.write_text(SCENE.read_text().replace("milestones: 600", "milestones: 200"))
    set_seed(1)
    scene = load_scene(path)
    task = load_task(DOMAIN, PROBLEM, scene)
    roadmaps = RoadmapSet(scene, task.vocabulary, 0, None)
    roadmaps.build(precompute=True)
    return task, GeometricLayer(scene, task, roadmaps, ObjectContacts(roadmaps, scene))


def act(world, state, name, *args):
    """Validate the applicable action `name` whose arguments include `args` in state (sym, geo);
    returns its outcome and the next state (None when it failed)."""
    task, layer = world
    sym, geo = state
    actions = [a for a in task.applicable(sym) if a.name == name and all(x in a.args for x in args)]
    assert len(actions) == 1, (name, args, [a.args for a in actions])
    a = actions[0]
    out = layer.apply(geo, sym, a, task.effect(a))
    return out, ((a.apply(sym), out.geo) if out.ok else None)


def marks(state) -> dict:
    return {e: v for e, v in state[1] if e.startswith("~")}


def without(state, key):
    """The state with one mark dropped (what the single marker did when another robot moved)."""
    return state[0], tuple(kv for kv in state[1] if kv[0] != key)


@pytest.fixture(scope="module")
def r_holds_s(world):
    """R took S off the top of stack-1 (over M and B), then R2 drove to a grasp of M."""
    task, layer = world
    state = (task.init, layer.initial())
    for name, args in (("transit", ("r", "p-r-ti-ta-s-stack-1-3")), ("take_from", ("r-s", "p-s-pl-stack-1-3")),
                       ("transit", ("r2", "p-r2-ti-ta-m-stack-1-2"))):
        out, state = act(world, state, name, *args)
        assert out.ok, (name, out.reason)
    return state


def test_the_hold_of_one_robot_survives_the_others_motion(world, r_holds_s):
    assert marks(r_holds_s) == {mark(PICKED, "r-s"): ("picked", "stack-1-3")}
    out, _ = act(world, r_holds_s, "transfer", "r-s", "p-r-s-ta-ti-stack-3-1")
    assert out.ok, out.reason  # S's first motion: held above M and B, though R2 moved since the take
    out, _ = act(world, without(r_holds_s, mark(PICKED, "r-s")), "transfer", "r-s", "p-r-s-ta-ti-stack-3-1")
    assert not out.ok and {"m", "b"} <= set(out.blocking), out.reason


def test_a_disk_is_taken_from_beneath_one_held_above_it(world, r_holds_s):
    out, after = act(world, r_holds_s, "take_from", "r2-m", "p-m-pl-stack-1-2")
    assert out.ok, out.reason
    assert marks(after) == {mark(PICKED, "r-s"): ("picked", "stack-1-3"), mark(PICKED, "r2-m"): ("picked", "stack-1-2")}
    out, _ = act(world, without(r_holds_s, mark(PICKED, "r-s")), "take_from", "r2-m", "p-m-pl-stack-1-2")
    assert not out.ok and out.blocking == ("r-s",), out.reason
    # either first motion passes the other load (one above the other), and clears its own mark only
    out, moved = act(world, after, "transfer", "r2-m", "p-r2-m-ta-ti-stack-2-1")
    assert out.ok, out.reason
    assert marks(moved) == {mark(PICKED, "r-s"): ("picked", "stack-1-3")}
    out, _ = act(world, after, "transfer", "r-s", "p-r-s-ta-ti-stack-3-1")
    assert out.ok, out.reason


def test_a_load_raised_to_be_put_waits_for_its_own_put_only(world, r_holds_s):
    """R2 moves M from beneath S to stack-2 and drives on; S, still just taken, is brought above M
    to be put on it: R2 may act meanwhile, R-S can do nothing but that put."""
    state = r_holds_s
    for name, args in (("take_from", ("r2-m", "p-m-pl-stack-1-2")), ("transfer", ("r2-m", "p-r2-m-ta-ti-stack-2-1")),
                       ("stack_on", ("r2-m", "p-m-pl-stack-2-1")), ("transit", ("r2", "p-r2-ti-ta-b-stack-1-1")),
                       ("transfer", ("r-s", "p-r-s-ta-ti-stack-2-2"))):
        out, state = act(world, state, name, *args)
        assert out.ok, (name, out.reason)
    assert marks(state) == {mark(RAISED, "r-s"): ("raised", "stack-2-2")}
    out, state = act(world, state, "take_from", "r2-b", "p-b-pl-stack-1-1")
    assert out.ok, out.reason
    out, _ = act(world, state, "transfer", "r-s", "p-r-s-ta-ti-stack-3-1")
    assert not out.ok and "only putting it there" in out.reason
    out, state = act(world, state, "stack_on", "r-s", "p-s-pl-stack-2-2")
    assert out.ok, out.reason
    assert marks(state) == {mark(PICKED, "r2-b"): ("picked", "stack-1-1")}


def test_what_a_motion_finds_touching_a_parked_robot_the_next_motion_past_it_knows(world, r_holds_s, monkeypatch):
    """A robot parked where it stands blocks the same roadmap edges for every motion past it, as a
    placed object does: the edges one validation found touching it are skipped by the next one's
    searches from the start (before 2026-12-25 each validation found them again, one candidate
    path at a time: 12.6 A* searches a motion on two fork-lifts with the instance-(3) walls).
    The answers are the same, with fewer searches."""
    from asymov_ompl.roadmaps.roadmap import Roadmap

    task, layer = world
    sym, geo = r_holds_s
    motions = [(a, task.effect(a)) for a in task.applicable(sym) if a.name in ("transit", "transfer")]
    searches = []
    astar = Roadmap._astar
    monkeypatch.setattr(Roadmap, "_astar", lambda self, *a, **k: searches.append(1) or astar(self, *a, **k))

    def validate_all(fresh: GeometricLayer):
        searches.clear()
        out = [fresh.apply(geo, sym, a, m) for a, m in motions]
        return [(o.ok, o.motion.nodes if o.ok else o.reason) for o in out], len(searches)

    def new_layer():
        return GeometricLayer(layer.scene, task, layer.rm, ObjectContacts(layer.rm, layer.scene))

    warm = new_layer()
    first, cold_searches = validate_all(warm)
    touching = {key: found for key, found in warm._moving_known.items() if found[0]}
    assert touching  # a parked robot (R-S, just after its take) is in the way of some of R2's paths
    again, warm_searches = validate_all(warm)
    assert again == first  # the same paths and the same failures
    assert warm_searches < cold_searches
    # a motion on that roadmap starts with the edges found touching the parked robot, named by it
    (key, tag), (edges, _) = next(iter(touching.items()))
    a, m = next((a, m) for a, m in motions if layer.rm.key_of(m.entity) == key)
    mc = warm._setup(dict(geo), m)
    body = next(b for b in mc.bodies if b.tag == tag)
    expected = {e for e, hits in edges.items() if body.blocks(*hits)}
    assert expected and {e for e, names in mc.avoid_by.items() if body.name in names} == expected
    # ... and a fresh layer (nothing known) gives the same answers
    assert validate_all(new_layer())[0] == first


def test_held_apart_is_one_column_two_levels(world):
    task, layer = world
    site = {p.name: p for p in layer.scene.placements}
    assert held_apart(site["stack-1-3"], site["stack-1-2"]) and held_apart(site["stack-1-1"], site["stack-1-3"])
    assert not held_apart(site["stack-1-2"], site["stack-1-2"]) and not held_apart(site["stack-1-3"], site["stack-2-2"])


def test_two_fork_lifts_solve_ghtp3_and_the_validator_agrees(ghtp3_two_json):
    out = ghtp3_two_json
    doc = json.loads(out.read_text())
    assert doc["solved"]
    movers = {s["motion"]["robot"].split("-")[0] for s in doc["plan"] if s.get("motion")}
    assert movers == {"R", "R2"}, movers  # both fork-lifts drive
    # one robot keeps a disk it took from a column while the other takes a disk from beneath it:
    # the plan relies on the per-holder rule (TAKE_FROM / STACK_ON args: composition, ..., column at 6)
    holding, beneath = {}, []
    for s in doc["plan"]:
        robot, column = s["args"][2], s["args"][6] if len(s["args"]) > 6 else None
        if s["action"] == "TAKE_FROM":
            beneath += [(robot, other) for other, col in holding.items() if other != robot and col == column]
            holding[robot] = column
        elif s["action"] == "STACK_ON":
            holding.pop(robot, None)
    assert beneath, [(s["action"], s["args"][:3]) for s in doc["plan"]]
    v = asymov("validate", DOMAIN, PROBLEM, SCENE, out, timeout=300)
    assert v.returncode == 0, v.stdout + v.stderr
