"""The state-space backend (symbolic/taskplanners/state_space.py): its distances and plans are
those of a breadth-first search written here over the task's own successor function (not the
backend's bit sets), with and without a knowledge rule; the bound; the default's choice."""
from __future__ import annotations

import dataclasses
from collections import deque
from pathlib import Path

import pytest

from asymov_ompl.errors import BackendError
from asymov_ompl.scene.loader import load_scene
from asymov_ompl.search.heuristic import PlanLengthHeuristic
from asymov_ompl.symbolic.task import load_task
from asymov_ompl.symbolic.taskplanners import (AUTO, DEFAULT_BACKEND, CachedTaskPlanner, StateSpacePlanner,
                                               StateSpaceTooLarge, make_task_planner, open_task_planner)
from asymov_ompl.symbolic.taskplanners.move_families import move_families

DOMAINS = Path(__file__).parent.parent / "domains"


@pytest.fixture(scope="module")
def task():
    g = DOMAINS / "ghtp3"
    return load_task(g / "domain.pddl", g / "problem.pddl", load_scene(g / "scene-1.yaml"))


def reference_distances(task, allowed=lambda a, s: True) -> dict:
    """Every reachable state's distance to the goal: forward enumeration by task.applicable and
    apply, then a backward sweep, one state at a time."""
    seen, queue, edges = {task.init}, deque([task.init]), []
    while queue:
        s = queue.popleft()
        for a in task.applicable(s):
            t = a.apply(s)
            if allowed(a, s):
                edges.append((s, t))
            if t not in seen:
                seen.add(t)
                queue.append(t)
    into: dict = {}
    for s, t in edges:
        into.setdefault(t, []).append(s)
    dist = {s: 0 for s in seen if task.is_goal(s)}
    queue = deque(dist)
    while queue:
        t = queue.popleft()
        for s in into.get(t, ()):
            if s not in dist:
                dist[s] = dist[t] + 1
                queue.append(s)
    return {s: dist.get(s) for s in seen}


def replay(task, state, plan, allowed=lambda a, s: True):
    for name, *args in plan:
        a = task.action(name, tuple(args))
        assert a is not None and a.applicable(state) and allowed(a, state), (name, args)
        state = a.apply(state)
    return state


def test_every_state_gets_its_shortest_plan(task):
    planner = StateSpacePlanner()
    planner.prepare_task(task)
    reference = reference_distances(task)
    assert planner.states == len(reference) == 813
    for state, d in reference.items():
        assert planner.distance(state) == d
    plan = planner.solve(task.init)
    assert len(plan) == 28  # 7 Hanoi moves of 4 actions (docs: the shortest GHTP-3 plan)
    assert task.is_goal(replay(task, task.init, plan))
    assert planner.solve(task.init) == plan  # deterministic


@pytest.mark.parametrize("rule", ["none", "restricted", "duplicated"])
def test_the_successors_distances_read_at_once_are_those_of_the_successors(task, rule):
    """What the search scores every applicable action by: `distances_after` reads the successors
    from the state's transitions and hub exits; it must give each one's own distance, with a
    knowledge rule that refuses some transits (their hub entries disabled) and with a family
    whose pairs hold two actions each (the second is not in the hub's table)."""
    planner = StateSpacePlanner()
    if rule == "duplicated":
        twins = [dataclasses.replace(a, name="transit-again") for a in task.actions if a.name == "transit"]
        task = dataclasses.replace(task, actions=list(task.actions) + twins)
    if rule == "restricted":
        restricted = [a for a in task.actions if a.args and "stack-2" in a.args[-1] and a.name == "transit"]
        on_s = next(x for x in task.init.atoms if x[0] == "on" and x[1] == "s")
        planner.prepare_task(task, lambda a, s: on_s not in s.atoms, restricted)
    else:
        planner.prepare_task(task)
    reference = reference_distances(task)
    assert len(reference) == 813
    asked, made = 0, []  # made: successors the backend had to make (not read from the graph)
    real = planner.distance
    for state in list(reference)[::3]:
        actions = task.applicable(state)
        planner.distance = lambda s: made.append(s) or real(s)
        got = planner.distances_after(state, actions)
        planner.distance = real
        assert got == [planner.distance(a.apply(state)) for a in actions]
        asked += len(actions)
    assert asked > 3000
    assert bool(made) == (rule == "duplicated")  # only the twins are not in the hubs' table


def test_a_plan_does_not_depend_on_the_states_asked_before(task):
    # plans share the tails of plans found earlier in the same sweep: asked in any order, every
    # state gets the same shortest plan (the one a fresh planner gives it)
    reference = [s for s, d in reference_distances(task).items() if d is not None]
    forward, backward = StateSpacePlanner(), StateSpacePlanner()
    forward.prepare_task(task)
    backward.prepare_task(task)
    plans = {s: forward.solve(s) for s in reference}
    for s in reversed(reference):
        assert backward.solve(s) == plans[s]
    for s in reference[::97]:
        fresh = StateSpacePlanner()
        fresh.prepare_task(task)
        assert fresh.solve(s) == plans[s]
        assert len(plans[s]) == fresh.distance(s) and task.is_goal(replay(task, s, plans[s]))


def test_plans_obey_the_knowledge_rule_and_a_rule_that_cuts_every_path_proves_none(task):
    # forbid every motion into a position of stack 2 while disk S stands on stack 1's base
    # (a rule of the knowledge's shape: a set of motions, refused in the states where an atom holds)
    restricted = [a for a in task.actions if a.args and "stack-2" in a.args[-1] and a.name == "transit"]
    assert restricted
    on_s = next(x for x in task.init.atoms if x[0] == "on" and x[1] == "s")

    def allows(a, s):
        return on_s not in s.atoms

    rule = set(restricted)
    reference = reference_distances(task, lambda a, s: a not in rule or allows(a, s))
    planner = StateSpacePlanner()
    planner.prepare_task(task, allows, restricted)
    for state, d in reference.items():
        assert planner.distance(state) == d
    plan = planner.solve(task.init)
    assert len(plan) == reference[task.init]
    assert task.is_goal(replay(task, task.init, plan, lambda a, s: a not in rule or allows(a, s)))

    every = [a for a in task.actions if a.name == "transit"]
    planner.prepare_task(task, lambda a, s: False, every)
    assert planner.solve(task.init) is None and planner.distance(task.init) is None
    planner.prepare_task(task)  # knowledge dropped: the plan is back
    assert len(planner.solve(task.init)) == 28


def test_a_restriction_whose_knowledge_is_unchanged_is_not_worked_out_again(task):
    """`depends(action)` says what the rule reads of the knowledge for that action: the refusals
    of an action (and of a move family's entries) are asked of `allows` again only when it
    changed. The distances are those of a planner that asks everything each time (before
    2026-12-25 every change of the knowledge asked all of them again: two fork-lifts on GHTP-4
    with the instance-(3) walls spent 34 s of 89 in a profiled run doing so)."""
    transits = [a for a in task.actions if a.name == "transit"]
    into_2 = [a for a in transits if "stack-2" in a.args[-1]]
    into_3 = [a for a in transits if "stack-3" in a.args[-1]]
    on_s = next(x for x in task.init.atoms if x[0] == "on" and x[1] == "s")
    on_m = next(x for x in task.init.atoms if x[0] == "on" and x[1] == "m")
    blockers = {}  # the knowledge: stack -> the atom while which motions into it are refused
    asked = []

    def allows(a, s):
        asked.append(a)
        b = next((atom for stack, atom in blockers.items() if stack in a.args[-1]), None)
        return b is None or b not in s.atoms

    def depends(a):
        return next((atom for stack, atom in blockers.items() if stack in a.args[-1]), None)

    cached, fresh = StateSpacePlanner(), StateSpacePlanner()
    blockers["stack-2"] = on_s
    cached.prepare_task(task, allows, into_2, depends)
    assert asked and all(a in into_2 for a in asked)
    asked.clear()
    cached.prepare_task(task, allows, into_2, depends)  # nothing new: nothing asked
    assert asked == []
    blockers["stack-3"] = on_m  # a new blocker: only the motions it concerns are asked
    cached.prepare_task(task, allows, into_2 + into_3, depends)
    assert asked and all(a in into_3 for a in asked)
    blockers["stack-2"] = on_m  # a blocker changed for stack 2: those asked again, stack 3's not
    asked.clear()
    cached.prepare_task(task, allows, into_2 + into_3, depends)
    assert asked and all(a in into_2 for a in asked)
    fresh.prepare_task(task, allows, into_2 + into_3)
    rule = set(into_2 + into_3)
    reference = reference_distances(task, lambda a, s: a not in rule or allows(a, s))
    for state, d in reference.items():
        assert cached.distance(state) == fresh.distance(state) == d
    assert cached.solve(task.init) == fresh.solve(task.init)


def test_a_robots_transits_are_one_move_family_and_cost_far_fewer_edges(task):
    # GHTP-3's transits (the robot alone, from any of its positions to any other) form one
    # complete family; the graph keeps a hub per arrangement of the disks instead of a clique
    transits = [a for a in task.actions if a.name == "transit"]
    families = move_families(task.actions)
    biggest = max(families, key=lambda g: len(g.pairs))
    members = {i for ids in biggest.pairs.values() for i in ids}
    assert {task.actions[i] for i in members} == set(transits)
    positions = {x for x, _ in biggest.pairs}
    assert len(biggest.pairs) == len(positions) * (len(positions) - 1) == len(transits)
    every = [i for g in families for ids in g.pairs.values() for i in ids]
    assert len(every) == len(set(every))  # an action in one family at most
    planner = StateSpacePlanner()
    planner.prepare_task(task)
    edges = sum(1 for s in reference_distances(task) for a in task.applicable(s))  # what a clique costs
    kept = len(planner._f_src) + len(planner._i_src) + len(planner._o_dst)
    assert kept * 5 < edges


def _variant(task, change):
    """The task with its transits changed by `change(action) -> action or None (dropped)`."""
    actions = [b for a in task.actions for b in ([change(a)] if a.name == "transit" else [a]) if b is not None]
    return dataclasses.replace(task, actions=actions)


@pytest.mark.parametrize("variant", ["one transit missing", "transits with a side effect"])
def test_an_incomplete_or_impure_family_falls_back_to_plain_transitions(task, variant):
    if variant == "one transit missing":  # not a complete product any more: no hub may offer it
        gone = next(a for a in task.actions if a.name == "transit")
        odd = _variant(task, lambda a: None if a == gone else a)
    else:  # each transit also marks the robot as having moved: a hub's way back to x is not the state itself
        mark = ("on", "r", "moved")
        odd = _variant(task, lambda a: dataclasses.replace(a, add=a.add | {mark}))
    assert not any({odd.actions[i].name for ids in g.pairs.values() for i in ids} == {"transit"}
                   and len(g.pairs) > 100 for g in move_families(odd.actions))
    planner = StateSpacePlanner()
    planner.prepare_task(odd)
    reference = reference_distances(odd)
    assert planner.states == len(reference)
    for state, d in reference.items():
        assert planner.distance(state) == d
    plan = planner.solve(odd.init)
    assert odd.is_goal(replay(odd, odd.init, plan))

def test_a_state_the_initial_one_does_not_reach_is_explored_then(task):
    planner = StateSpacePlanner()
    planner.prepare_task(task)
    before = planner.states
    # not reachable from the initial state: stack 2 at two heights at once
    odd = task.init.with_atoms(task.init.atoms | {("height", "stack-2", "h1")})
    expected = reference_distances(dataclasses.replace(task, init=odd))[odd]
    assert planner.distance(odd) == expected
    assert planner.states > before
    plan = planner.solve(odd)
    assert (plan is None) == (expected is None)
    if plan is not None:
        assert len(plan) == expected and task.is_goal(replay(task, odd, plan))


def test_a_task_beyond_the_bound_is_refused_with_the_alternative_named(task):
    with pytest.raises(StateSpaceTooLarge, match=r"more than 100 reachable states.*--task-planner kairos"):
        StateSpacePlanner(max_states=100).prepare_task(task)
    with pytest.raises(BackendError, match="positive integer"):
        StateSpacePlanner(max_states=0)


def test_auto_switches_to_kairos_on_a_task_beyond_the_bound(task):
    planner = CachedTaskPlanner(StateSpacePlanner(max_states=100), alternative=lambda: make_task_planner("kairos"),
                                choice="auto: a classical task")
    h = PlanLengthHeuristic(task, planner)
    assert h.value(task.init) == 28
    assert planner.name == "kairos" and not planner.grounded
    assert "more than 100" in planner.switched
    # asked for by name, the refusal stands
    named = CachedTaskPlanner(StateSpacePlanner(max_states=100))
    with pytest.raises(StateSpaceTooLarge):
        PlanLengthHeuristic(task, named).value(task.init)


class FailingPlanner:
    """A text backend that gives up on every call (as Kairos does at its own timeout)."""

    name, numeric, grounded, binary = "failing", True, False, "failing"

    def prepare(self, domain, problem):
        pass

    def solve(self, state, timeout_s=None):
        raise BackendError("failing: no plan within 30 s")

    def close(self):
        pass


def test_the_alternatives_failure_says_why_it_ran(task):
    """A user who left the choice to `auto` learns that state-space refused the task, and why,
    when the backend it switched to fails in turn (before 2026-12-25 only Kairos' own message:
    GHTP-4 with two fork-lifts, 276,783 states, above the bound of 200,000 then)."""
    planner = CachedTaskPlanner(StateSpacePlanner(max_states=100), alternative=FailingPlanner,
                                choice="auto: a classical task")
    with pytest.raises(BackendError, match=r"^failing: no plan within 30 s \(the run switched to failing because "
                                           r"state-space: the task has more than 100 reachable states "
                                           r"\(explored in [0-9.]+ s\) \(a larger --max-states keeps state-space\)\)$"):
        PlanLengthHeuristic(task, planner).value(task.init)
    with pytest.raises(BackendError, match=r"^failing: no plan within 30 s$"):  # chosen by name: as it is
        CachedTaskPlanner(FailingPlanner()).solve(task.init)


def test_the_bound_is_the_users_to_set(task, tmp_path):
    """--max-states bounds state-space (and auto's use of it): a smaller one sends auto to Kairos
    and says so (check and the plan's JSON), a bound given to another backend is refused (exit 3)."""
    import json

    from support import ROOT, asymov

    g = ROOT / "domains" / "ghtp3"
    files = [str(g / "domain.pddl"), str(g / "problem.pddl"), str(g / "scene-1.yaml")]
    r = asymov("check", *files, "--max-states", "500")
    assert r.returncode == 0, r.stderr
    assert "kairos (the task has more than 500 reachable states)" in r.stdout
    assert "state-space (a classical task of 813 reachable states)" in asymov("check", *files).stdout
    r = asymov("plan", *files, "--max-states", "10", "--task-planner", "kairos")
    assert r.returncode == 3 and "--max-states bounds the state-space backend" in r.stderr
    r = asymov("check", *files, "--max-states", "10", "--task-planner", "kairos")  # check refuses it alike
    assert r.returncode == 3 and "--max-states bounds the state-space backend" in r.stderr
    assert open_task_planner(AUTO, task, 500).backend.max_states == 500
    assert open_task_planner("state-space", task, 900).backend.max_states == 900
    out = tmp_path / "plan.json"
    r = asymov("plan", *files, "--seed", "1", "--max-states", "500", "--max-steps", "3", "--roadmap-cache",
               str(tmp_path / "cache"), "--json", str(out))
    doc = json.loads(out.read_text())
    assert doc["inputs"]["max_states"] == 500
    assert doc["inputs"]["task_planner_choice"].startswith("auto: a classical task; switched: state-space: the task "
                                                           "has more than 500 reachable states")


def test_ghtp4_with_two_fork_lifts_is_within_the_bound():
    """domains/ghtp4-two: 276,783 reachable states, above the bound of 200,000 that held until
    2026-12-25; then auto ran Kairos, which found no plan in 30 s a call. It is explored here
    (about 3 s), and its shortest relaxed plan is the 24 actions the planner returns."""
    g = DOMAINS / "ghtp4-two"
    task = load_task(DOMAINS / "ghtp3" / "domain.pddl", g / "problem.pddl", load_scene(g / "scene.yaml"))
    planner = open_task_planner(AUTO, task)
    assert PlanLengthHeuristic(task, planner).value(task.init) == 24
    assert planner.name == "state-space" and planner.switched is None
    assert planner.backend.states == 276_783


def test_the_default_chooses_by_the_task(task):
    assert DEFAULT_BACKEND == AUTO
    classical = open_task_planner(AUTO, task)
    assert classical.name == "state-space" and classical.grounded and "classical" in classical.choice
    b = DOMAINS / "battery"
    numeric_task = load_task(b / "domain.pddl", b / "problem.pddl", load_scene(b / "scene.yaml"))
    numeric = open_task_planner(AUTO, numeric_task)
    assert numeric.name == "kairos" and "numeric" in numeric.choice
    with pytest.raises(BackendError, match="numeric fluents"):
        open_task_planner("state-space", numeric_task)
    with pytest.raises(BackendError, match="no options"):
        open_task_planner(AUTO, task, search="ff")
    assert open_task_planner("kairos", task).choice == "asked for"


def test_check_says_what_auto_would_run():
    import json

    from support import asymov

    g, b = DOMAINS / "ghtp3", DOMAINS / "battery"
    r = asymov("check", g / "domain.pddl", g / "problem.pddl", g / "scene-1.yaml", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["task_planner"]["chooses"] == {
        "name": "state-space", "because": "a classical task of 813 reachable states"}
    r = asymov("check", b / "domain.pddl", b / "problem.pddl", b / "scene.yaml")
    assert r.returncode == 0, r.stderr
    assert "kairos (the task has numeric fluents)" in r.stdout
    # the bound a run would use is the one said (it said 1,000,000 whatever --max-states gave)
    r = asymov("check", g / "domain.pddl", g / "problem.pddl", g / "scene-1.yaml", "--max-states", 5000000, "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["task_planner"]["runs"].startswith(
        "state-space for a classical task of at most 5,000,000 reachable states")


def test_the_exploration_stops_at_the_runs_deadline_and_starts_again_after(monkeypatch):
    """A large task's exploration takes seconds: it must stop at the run's time limit (it ran on
    to its end, 2-4 s past a limit of 1 s), and a half-explored graph must not be kept. A fake
    clock stands for the time: one tick per look at it, the deadline a few ticks away."""
    from asymov_ompl.symbolic.taskplanners import state_space
    from asymov_ompl.symbolic.taskplanners.base import DeadlineReached

    g = DOMAINS / "ghtp4"
    task4 = load_task(DOMAINS / "ghtp3" / "domain.pddl", g / "problem.pddl", load_scene(g / "scene.yaml"))
    ticks = iter(range(10**6))
    monkeypatch.setattr(state_space.time, "perf_counter", lambda: float(next(ticks)))
    planner = StateSpacePlanner()
    with pytest.raises(DeadlineReached):
        planner.prepare_task(task4, deadline=3.0)
    assert 0 < planner.states < 4164  # stopped inside the exploration, not before or after it
    planner.prepare_task(task4, deadline=None)
    assert planner.states == 4164 and planner.distance(task4.init) == 60
