"""The search core (search/planner.py, search/heuristic.py) against a scripted geometry oracle.

The task is the doorway's (domains/doorway: take D from stack-a, put it in the doorway, park R
at the dock beyond), grounded for real and scored by the real task planner; the geometry is a
fake: every position has instances 1 and 2, a motion ends at instance 1 (the nearest) unless told
otherwise, and the tests script which motions fail, what blocks them, and which positions the
roadmaps do not connect yet. So each rule of the search is checked on its own, without sampling.
"""
from __future__ import annotations

import math
import random

import pytest

from asymov_ompl.scene.loader import load_scene
from asymov_ompl.search.heuristic import PlanLengthHeuristic
from asymov_ompl.search.oracle import MotionRecord, Outcome
from asymov_ompl.search.planner import HybridSearch, SearchOptions
from asymov_ompl.search.stats import SearchStats
from asymov_ompl.symbolic.effects import Compose, Decompose, Motion
from asymov_ompl.symbolic.task import load_task
from asymov_ompl.symbolic.taskplanners import CachedTaskPlanner, make_task_planner
from support import ROOT

DOORWAY = ROOT / "domains" / "doorway"
PLAN = ["transit", "take_from", "transfer", "stack_on", "transit", "park"]


@pytest.fixture(scope="module")
def task():
    return load_task(DOORWAY / "domain.pddl", DOORWAY / "problem.pddl", load_scene(DOORWAY / "scene.yaml"))


class FakeOracle:
    """Instances are integers; `blocked(geo, motion)` scripts failures: None or (reason, blockers)."""

    def __init__(self, task, blocked=None, unreached=(), refuse_take=None):
        self.task, self.blocked = task, blocked or (lambda geo, m: None)
        self.unreached = set(unreached)  # positions no roadmap path reaches until an expansion
        self.refuse_take = refuse_take or (lambda geo, c: None)  # None or (reason, blockers)
        self.version, self.expanded, self.applied, self.takes, self.parkings = 0, [], [], [], []

    def initial(self):
        geo = {}
        for _, ent, pos in (a for a in self.task.init.atoms if a[0] == "on"):
            p = self.task.vocabulary.positions[pos]
            geo[ent] = ("site", p.site) if p.kind == "placement" else ("node", pos, 1)
        return tuple(sorted(geo.items()))

    def apply(self, geo, sym, action, effect, goal_instances=None):
        g = dict(geo)
        self.applied.append((action.name, goal_instances))
        if isinstance(effect, Motion):
            if effect.goal in self.unreached:
                return Outcome(False, reason="not connected")
            why = self.blocked(g, effect)
            if why is not None:  # (reason, blockers) or (reason, blockers, final)
                return Outcome(False, reason=why[0], blocking=why[1], final=why[2] if len(why) > 2 else False)
            end = min(goal_instances) if goal_instances else 1
            g[effect.entity] = ("node", effect.goal, end)
            return Outcome(True, tuple(sorted(g.items())),
                           motion=MotionRecord(effect.entity, effect.roadmap, effect.entity, (1, end), None))
        if isinstance(effect, Compose):
            self.takes.append(geo)
            why = self.refuse_take(g, effect)
            if why is not None:
                return Outcome(False, reason=why[0], blocking=why[1])
            inst = g.pop(effect.robot)[2]
            g.pop(effect.obj)
            g[effect.composite] = ("node", effect.composite_pos, inst)
        elif isinstance(effect, Decompose):
            inst = g.pop(effect.composite)[2]
            g[effect.robot] = ("node", effect.robot_pos, inst)
            g[effect.obj] = ("site", self.task.vocabulary.positions[effect.obj_pos].site)
        return Outcome(True, tuple(sorted(g.items())))

    def alternative_starts(self, geo, effect):
        g = dict(geo)
        if isinstance(effect, Compose):  # the taker's other instance, if the take passes there
            other = 3 - g[effect.robot][2]
            trial = {**g, effect.robot: ("node", effect.robot_pos, other)}
            return [(float(other),)] if self.refuse_take(trial, effect) is None else []
        other = 3 - g[effect.entity][2]
        trial = {**g, effect.entity: ("node", effect.start, other)}
        return [(float(other),)] if self.blocked(trial, effect) is None else []

    def alternative_parkings(self, geo, effect, blocker, position, wanted):
        """The blocker's other instance (3 - its own), if the action passes with it there; none
        if the action fails even with the blocker gone."""
        g = dict(geo)
        self.parkings.append((blocker, position))
        fails = (lambda t: self.blocked(t, effect) is not None) if isinstance(effect, Motion) else \
            (lambda t: self.refuse_take(t, effect) is not None)
        if fails({k: v for k, v in g.items() if k != blocker}):
            return []
        other = 3 - g[blocker][2]
        return [(float(other),)] if not fails({**g, blocker: ("node", position, other)}) else []

    def goal_instances(self, motion, configs=None):
        return {1, 2} if configs is None else {int(c[0]) for c in configs} & {1, 2}

    def refused(self, geo, effect):
        return ""

    def connected(self, motion):
        return motion.goal not in self.unreached

    def all_connected(self):
        return not self.unreached

    def bridge(self, geo, motion):
        return False  # no path sought in a context: expansions grow the roadmaps (below)

    def expand(self, motions):
        motions = list(motions)
        self.expanded.append([m.goal for m in motions])
        self.unreached -= {m.goal for m in motions}
        self.version += 1

    def sites(self, geo):
        return {e: v[1] for e, v in geo if v[0] == "site"}

    def counters(self):
        return {"connectivities_explored": len(self.applied), "collision_checks": 0, "collision_time_s": 0.0,
                "roadmap_time_s": 0.0}


def search(task, oracle, seed=0, **options):
    heuristic = PlanLengthHeuristic(task, CachedTaskPlanner(make_task_planner()), oracle)
    opts = SearchOptions(**{"max_steps": 200, "time_limit_s": 60, "expansion": False, **options})
    return HybridSearch(task, oracle, heuristic, opts, random.Random(seed), SearchStats()).run()


def names(result):
    return [a.name for a, _ in result.steps]


GREEDY = {"epsilon": 0.0, "state_epsilon": 0.0, "temperature": 1e-6}  # always the best-scored choice


def test_with_nothing_in_the_way_each_step_validates_the_plans_next_action(task):
    result = search(task, FakeOracle(task), **GREEDY)
    assert result.solved and names(result) == PLAN
    assert result.stats.steps == len(PLAN)  # one extend-state step per action of the plan
    for seed in range(5):  # with its random choices, the search still returns the shortest plan
        assert names(search(task, FakeOracle(task), seed)) == PLAN


def park_blocked_near_side(geo, m):
    """R's last transit passes only from the far side (instance 2) of its position beyond the door."""
    if m.entity == "r" and m.goal.endswith("dock") and geo["r"][2] == 1:
        return ("every path to P-R-TI-DOCK is blocked by D", ("d",))
    return None


def test_a_blocked_motion_is_reinstantiated_from_an_earlier_target(task):
    oracle = FakeOracle(task, park_blocked_near_side)
    result = search(task, oracle, **GREEDY)
    assert result.solved and names(result) == PLAN
    assert result.stats.reinstantiations >= 1
    # the transfer was validated again, told to end at the other instance, and the replay passed
    assert ("transfer", frozenset({2})) in oracle.applied
    assert dict(result.steps[2][1].geo)["r-d"] == ("node", result.steps[2][0].args[2], 2)


def test_without_reinstantiation_the_failure_is_explained(task):
    result = search(task, FakeOracle(task, park_blocked_near_side), reinstantiation=False, max_steps=30)
    assert not result.solved and result.reason == "step limit reached (30 steps)"
    top = result.failures[0]
    assert top["action"].startswith("(TRANSIT R") and top["reason"].endswith("blocked by D")
    assert top["count"] >= 2


def test_expansion_grows_the_roadmap_of_the_plans_unconnected_motion(task):
    """The grasp of D on stack-a is in no component of R's start yet: the heuristic's plan needs
    it, so the expansion grows that motion's roadmap, and the failed transit is tried again."""
    grasp = next(p for p in task.vocabulary.positions if p.startswith("p-r-ti-ta-d-stack-a"))
    oracle = FakeOracle(task, unreached={grasp})
    result = search(task, oracle, expansion=True, **GREEDY)
    assert result.solved and names(result) == PLAN
    assert result.stats.expansions == 1 and oracle.expanded == [[grasp]]
    assert not search(task, FakeOracle(task, unreached={grasp}), expansion=False, max_steps=50).solved


def test_a_state_the_task_planner_proves_dead_is_never_extended(task):
    """With D unable to move at all (every transfer fails), the search ends exhausted, not stuck."""
    oracle = FakeOracle(task, lambda geo, m: ("no path", ()) if m.roadmap == "ta" else None)
    result = search(task, oracle, max_steps=2000)
    assert not result.solved and "exhausted" in result.reason
    assert all(f["action"].startswith("(TRANSFER") for f in result.failures)


class NoPlanAnywhere:
    """A heuristic whose task planner finds no plan from any state (the goal cut off by motions
    known impossible, as with expansion off and a roadmap that joins nothing)."""
    epoch, deadline, knowledge = 0, None, None

    def value(self, state, parent=None):
        return math.inf

    def values_after(self, state, actions):
        return [math.inf for _ in actions]


def test_a_search_with_nothing_worth_trying_says_the_task_planner_found_no_plan(task):
    """Nothing validated, nothing failed: the reason is the task planner's (it read "no
    applicable action can be validated", and no failure was listed to say why)."""
    class Apart:  # what a knowledge of fixed roadmaps holds: two motions whose ends no roadmap joins
        apart = frozenset({("r", "p-r-ti-start", "p-r-ti-dock"), ("r", "p-r-ti-dock", "p-r-ti-start")})

        def proven_impossible(self, motion, state):
            return (motion.entity, motion.start, motion.goal) in self.apart

        def separated_here(self, motion, geo):
            return False

        def bet_side(self, motion, geo):
            return False

    for knowledge, words in ((None, ""), (Apart(), " with the 2 motions whose ends no roadmap component joins left "
                                                   "out (roadmap expansion is off")):
        oracle = FakeOracle(task)
        result = HybridSearch(task, oracle, NoPlanAnywhere(), SearchOptions(expansion=False), random.Random(0),
                              SearchStats(), knowledge).run()
        assert not result.solved and result.stats.validations == 0 and oracle.applied == []
        assert result.reason.startswith("the search space is exhausted: the task planner finds no plan from the "
                                        "initial state" + words), result.reason
        assert ("roadmap" in result.reason) == bool(words)


def test_a_take_that_failed_is_not_tried_again_and_calls_for_no_expansion(task):
    """A take is checked at the configurations its state holds, so its answer depends on that
    state alone: no roadmap expansion can change it. It is tried once per state, and its failure
    does not make the expansion action the state's best choice (before 2026-12-25 it did: two
    fork-lifts on GHTP-3 (3), seed 2, alternated a failed take and an expansion of 0.2-0.4 s
    about 100 times)."""
    oracle = FakeOracle(task, refuse_take=lambda geo, c: ("taking D collides with R2", ()))
    result = search(task, oracle, expansion=True, max_steps=3000, **GREEDY)
    assert not result.solved and "exhausted" in result.reason
    assert result.stats.expansions == 0 and oracle.expanded == []
    assert oracle.takes and len(oracle.takes) == len(set(oracle.takes))  # once per state
    assert result.failures[0]["reason"] == "taking D collides with R2"


def test_a_motion_whose_every_goal_node_is_blocked_calls_for_no_expansion(task):
    """Every node of the grasp position is blocked by what stands around it: expansion adds no
    node to a position, so no expansion can change that answer. The motion is tried once per
    state and calls for no expansion (before 2026-12-25 it did, as any failed motion: two
    fork-lifts on GHTP-4 with the instance-(3) walls spent 600 s and 603 expansions, 286 s of
    roadmap growth, on a put beside the other robot's load)."""
    tries = []

    def crowded(geo, m):
        if m.goal.startswith("p-r-ti-ta-d-stack-a"):
            tries.append((tuple(sorted(geo.items())), m.goal))
            return ("every node of the grasp is blocked by R2", ("r2",), True)
        return None

    oracle = FakeOracle(task, crowded)
    result = search(task, oracle, expansion=True, reinstantiation=False, max_steps=3000, **GREEDY)
    assert not result.solved and "exhausted" in result.reason
    assert result.stats.expansions == 0 and oracle.expanded == []
    assert tries and result.stats.validations_failed == len(tries)  # each a validation of its own state
    assert result.failures[0]["reason"] == "every node of the grasp is blocked by R2"
    # the same failure, not final, keeps calling for expansions (and retrying) until the step limit
    result = search(task, FakeOracle(task, lambda geo, m: (crowded(geo, m) or (None, None))[:2] if
                                     m.goal.startswith("p-r-ti-ta-d-stack-a") else None),
                    expansion=True, reinstantiation=False, max_steps=300, **GREEDY)
    assert not result.solved and result.stats.expansions > 0


def test_a_take_that_collides_is_reinstantiated_at_another_grasp(task):
    """The take of D collides at the grasp instance R's transit chose (1) and not at the other
    (2): the transit is validated again, told to end at instance 2, and the take passes (paper
    4.2's re-instantiation, for a take: another approach to the object)."""
    oracle = FakeOracle(task, refuse_take=lambda geo, c: ("taking D collides with the wall", ())
                        if geo[c.robot][2] == 1 else None)
    result = search(task, oracle, **GREEDY)
    assert result.solved and names(result) == PLAN and result.stats.reinstantiations == 1
    assert ("transit", frozenset({2})) in oracle.applied
    assert dict(result.steps[1][1].geo)["r-d"][2] == 2  # R holds D from the other grasp
    assert result.stats.validations_failed == 1
    # without re-instantiation only a detour gives R the other instance: no plan of 6 actions
    result = search(task, FakeOracle(task, refuse_take=oracle.refuse_take), reinstantiation=False,
                    max_steps=100, **GREEDY)
    assert not result.solved or len(result.steps) > len(PLAN)


PASSING = ROOT / "domains" / "passing"


@pytest.fixture(scope="module")
def passing():
    """Two robots: R2 carries D out of the door to stack-c, then R passes the door to the dock."""
    return load_task(DOORWAY / "domain.pddl", PASSING / "problem.pddl", load_scene(PASSING / "scene.yaml"))


def r2_at_stack_c(instances):
    """R's motions are blocked by D in the door (at stack-a, or held there by R2), and by R2
    (with D or without) while it stands at one of `instances` of a stack-c position."""
    def blocked(geo, m):
        if m.entity != "r":
            return None
        if geo.get("d", ("", ""))[1].startswith("stack-a"):
            return ("every path to the dock is blocked by D", ("d",))
        for k in ("r2-d", "r2"):
            v = geo.get(k)
            if v is not None and ("stack-a" in v[1] or ("stack-c" in v[1] and v[2] in instances)):
                return (f"every path to the dock is blocked by {k.upper()}", (k,))
        return None
    return blocked


def test_a_robot_in_the_way_is_moved_to_where_the_motion_passes(passing):
    """R2 puts D at stack-c from instance 1 of its grasp, where it stands in R's way, and not
    from instance 2: asked where else R2 could stand, the layer answers instance 2; R2's transfer
    is validated again, told to end there, and R passes (paper 4.2, for a robot in the way)."""
    oracle = FakeOracle(passing, r2_at_stack_c({1}))
    result = search(passing, oracle, **GREEDY)
    assert result.solved and len(result.steps) == 6 and result.stats.reinstantiations == 1
    assert oracle.parkings
    assert ("transfer", frozenset({2})) in oracle.applied  # the only motion told where to end
    assert [goals for _, goals in oracle.applied if goals] == [frozenset({2})]
    assert result.stats.reinstantiation_attempts == 1


def test_a_robot_in_the_way_wherever_it_stands_there_is_not_reinstantiated(passing):
    """With R2 in R's way at every instance of its position, no other node of it can help: the
    search asks where else R2 could stand, hears nowhere, and replays none of R2's motions
    (before 2026-12-25 it re-validated R2's transfer to each other instance and the actions
    after it, each time to fail again: on two fork-lifts in GHTP-3 (3), 2,854 attempts over 16
    seeds for 106 re-instantiations)."""
    oracle = FakeOracle(passing, r2_at_stack_c({1, 2}))
    result = search(passing, oracle, max_steps=60, **GREEDY)
    assert oracle.parkings
    assert result.stats.reinstantiation_attempts == 0 and result.stats.reinstantiations == 0
    assert not any(goals for _, goals in oracle.applied)  # no motion told where to end


def test_every_action_keeps_a_floor_of_probability():
    """epsilon / n for each of n finite choices, however bad its score."""
    s = HybridSearch.__new__(HybridSearch)
    s.opt, s.rng = SearchOptions(), random.Random(7)
    picks = [s._choose([0.0, 50.0, float("inf")]) for _ in range(20000)]
    assert 2 not in picks  # an infinite score is never chosen
    floor = s.opt.epsilon / 2
    assert picks.count(1) / len(picks) >= 0.8 * floor
    assert s._choose([float("inf")]) is None


class SlowPlanner:
    """A task planner that would think for a minute (unless told to stop earlier, as the real
    backends do when `timeout_s` is given)."""

    name, numeric, binary = "slow", True, "slow"

    def __init__(self, task):
        self.real = make_task_planner()
        self.calls, self.limits = 0, []

    def prepare(self, domain, problem):
        self.real.prepare(domain, problem)

    def solve(self, state, timeout_s=None):
        import time

        from asymov_ompl.symbolic.taskplanners.base import DeadlineReached

        self.calls += 1
        self.limits.append(timeout_s)
        time.sleep(min(60.0, timeout_s if timeout_s is not None else 60.0))
        if timeout_s is not None and timeout_s < 60.0:
            raise DeadlineReached()
        return self.real.solve(state)

    def close(self):
        pass


def test_the_time_limit_stops_a_task_planner_call_in_flight(task):
    import time

    slow = SlowPlanner(task)
    heuristic = PlanLengthHeuristic(task, CachedTaskPlanner(slow), FakeOracle(task))
    opts = SearchOptions(max_steps=200, time_limit_s=2.0, expansion=False)
    t0 = time.perf_counter()
    result = HybridSearch(task, heuristic.geometry, heuristic, opts, random.Random(0), SearchStats()).run()
    assert not result.solved and result.reason == "time limit reached (2 s)"
    assert slow.limits and all(x is not None and x <= 2.0 for x in slow.limits)
    assert time.perf_counter() - t0 < 30  # not the minute the call would have taken


def test_a_task_planner_out_of_its_time_per_call_ends_the_run_without_a_plan(task):
    """Kairos out of its 30 s per call with neither a plan nor a proof (GHTP with 8 disks) ended
    the run as an unusable backend (exit 3, no JSON). It is a limit reached: the search ends with
    no plan and says why (the command line's exit 1)."""
    from asymov_ompl.symbolic.taskplanners.base import NoPlanInTime

    class GivesUp(SlowPlanner):
        def solve(self, state, timeout_s=None):
            self.calls += 1
            raise NoPlanInTime("kairos found no plan from a state within its 30 s per call, nor a proof "
                               "that there is none (search 'novelty')")

    heuristic = PlanLengthHeuristic(task, CachedTaskPlanner(GivesUp(task)), FakeOracle(task))
    opts = SearchOptions(max_steps=200, time_limit_s=60.0, expansion=False)
    result = HybridSearch(task, heuristic.geometry, heuristic, opts, random.Random(0), SearchStats()).run()
    assert not result.solved
    assert result.reason == ("the task planner gave up: kairos found no plan from a state within its 30 s per "
                             "call, nor a proof that there is none (search 'novelty')")


def test_a_state_without_a_plan_calls_for_no_expansion_when_the_task_planner_knows_proofs_only(task):
    """No growth can give a plan to a state the task planner finds none from while each fact it
    knows is a proof: the state leaves the front. With a bet among the facts (`settled` false),
    growth may take it back, and the expansion is called for as before."""
    class Known:
        def __init__(self, settled):
            self.settled, self.apart = settled, frozenset()

        def proven_impossible(self, motion, state):
            return False

        def separated_here(self, motion, geo):
            return False

        def bet_side(self, motion, geo):
            return False

        def prove_apart(self, motions):
            return False

        def observe(self, *a):
            pass

        def refresh(self):
            return False

    for settled in (True, False):
        heuristic = NoPlanAnywhere()
        heuristic.knowledge = Known(settled)
        heuristic.plan = lambda state: None
        heuristic.roadmaps_changed = heuristic.knowledge_changed = lambda: None
        oracle = FakeOracle(task)
        result = HybridSearch(task, oracle, heuristic, SearchOptions(expansion=True, max_steps=20),
                              random.Random(0), SearchStats(), heuristic.knowledge).run()
        assert not result.solved
        if settled:
            assert result.stats.expansions == 0 and "exhausted" in result.reason, result.reason
        else:
            assert result.stats.expansions >= 1 and "step limit" in result.reason, result.reason
