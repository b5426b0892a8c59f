"""The heuristic of paper section 4.1: the task planner's plan length from a state, increased for
each motion of that plan whose positions the roadmaps do not connect yet.

A grounded task planner (state-space: the task's states explored once, symbolic/taskplanners/
state_space.py) answers a state in about 0.1 ms with a shortest plan, so every state asks it and
nothing below applies; it gets the knowledge as a rule (`Knowledge.allows` for the motions
`Knowledge.restricted` names), not as PDDL text.

A call to a searching task planner costs tens of milliseconds or more, so plans are kept: a plan found from
state s gives the remaining length to every state along it, and a successor s' of a state with a
known plan gets the plan repaired by at most one leading action (the common case: a detour
transit). The task planner also knows the motions that geometry has shown impossible in their
context (oracle/knowledge.py): when that knowledge grows, it is prepared again and the kept plans
that use such a motion are dropped; the states of the front then need new values, and each is
first repaired from the few plans the task planner returned last (one of them usually passes
close by), so that one call serves many states. The task planner is called only for states that
no known plan reaches.

A quantity geometry measures (a trajectory's length, known once its motion is validated) is seen
two ways. The search's own applicability test uses a lower bound per motion (the closest nodes of
its two positions), so it never rules out a motion that could be afforded, and every successor
carries the measured value. The task planner sees them as 0: its plans stay optimistic, but
it cannot foresee that long trajectories will need a recharge. (Measured on GHTP-3 with a battery
in metres: Kairos' numeric search takes 2-24 s per call, or times out, with a cost per motion of
the right size, against 0.1 s with none; benchmarks/README.md.)
"""
from __future__ import annotations

import math
from fractions import Fraction
import time
from collections import deque

from ..errors import BackendError
from ..symbolic.effects import Motion
from ..symbolic.grounding import GroundAction
from ..symbolic.numeric import functions_of, quantize_down
from ..symbolic.vocabulary import GEOMETRIC_FUNCTIONS
from ..symbolic.state import SymbolicState
from ..symbolic.task import SymbolicTask
from ..symbolic.taskplanners.base import CachedTaskPlanner, DeadlineReached
from ..symbolic.taskplanners.state_space import StateSpaceTooLarge
from .oracle import GeometryOracle, Knowledge
from .stats import process_cpu_s

State = SymbolicState
REPAIR_DEPTH = 3  # how far into a known plan a one-action repair may rejoin it
RECENT_PLANS = 4  # fresh plans tried as repairs for a state with no valid parent plan
REJOIN_DEPTH = 2  # actions a state may take to reach a state along one of those plans
DISCONNECTED_PENALTY = 1.0  # added per motion of the plan whose positions are not connected yet


class PlanLengthHeuristic:
    def __init__(self, task: SymbolicTask, planner: CachedTaskPlanner, geometry: GeometryOracle | None = None,
                 knowledge: Knowledge | None = None):
        self.task, self.planner, self.geometry, self.knowledge = task, planner, geometry, knowledge
        self.plans: dict[State, tuple[GroundAction, ...] | None] = {}  # None: proven unsolvable
        # the last fresh plans with the states they start from, and the states along them -> rest
        self.recent: deque[tuple[State, tuple[GroundAction, ...]]] = deque(maxlen=RECENT_PLANS)
        self._along: dict[State, tuple[GroundAction, ...]] | None = None
        self._penalty: dict[State, float] = {}
        self._penalty_version = -1
        self._connected: dict = {}
        self.evaluations = 0
        self.repairs = 0
        self.time_s = 0.0
        self.cpu_s = 0.0  # task planner's CPU included, wherever it runs
        self.epoch = 0  # bumped whenever values may have changed (roadmaps grew, knowledge grew)
        self.deadline: float | None = None  # perf_counter time past which no call may run
        # fluents geometry measures (trajectory lengths): the task planner sees lower bounds
        self._measured = {f: task.effect(a) for a in task.actions for f in a.geometric}
        # fluents whose changes the task planner does not see (they spend measured quantities):
        # states that differ only by them have one plan (each trajectory gives a new value)
        self._unseen = {e.fluent[1] for a in task.lifted.actions for e in a.num_eff
                        if functions_of(e.value) & set(GEOMETRIC_FUNCTIONS)}
        self._by_view: dict[SymbolicState, tuple[GroundAction, ...]] = {}
        self._lengths: dict[SymbolicState, int | None] = {}
        self._refresh_estimates()
        self._prepared = False  # prepared at the first value asked for: the search's time counts it

    def prepare(self) -> None:
        t0, c0 = time.perf_counter(), process_cpu_s()
        try:
            self._prepare()
        except DeadlineReached:
            self._prepared = False  # (stopped half-way: prepared again if asked again)
            raise
        finally:
            self.time_s += time.perf_counter() - t0
            self.cpu_s += process_cpu_s() - c0

    def _prepare(self) -> None:
        self._prepared = True
        self._lengths.clear()  # a grounded backend's distances, under the rule prepared last
        k = self.knowledge
        facts = k.facts if k else frozenset()
        self._facts = facts
        if self.planner.grounded:  # the knowledge's own rule, for the motions it restricts
            keys = k.restricted() if k and facts else set()
            restricted = [a for a in self.task.actions if self._motion_key(a) in keys] if keys else []
            try:
                self.planner.prepare_task(self.task, self._allows if restricted else None, restricted,
                                          self._depends if hasattr(k, "depends") else None,
                                          deadline=self.deadline)
                return
            except StateSpaceTooLarge as e:
                if not self.planner.switch(e.reason):
                    raise
        measured = self._constants()
        if k and facts:
            domain = self.task.domain_text(k.constraints(), k.predicates(), measured=measured)
        else:
            domain = self.task.domain_text(measured=measured)
        self.planner.prepare(domain, self.task.problem_text(extra=facts))

    def _motion_key(self, action: GroundAction):
        m = self.task.effect(action)
        return (m.entity, m.start, m.goal) if isinstance(m, Motion) else None

    def _allows(self, action: GroundAction, state: State) -> bool:
        return self.knowledge.allows(self.task.effect(action), state)

    def _depends(self, action: GroundAction):
        return self.knowledge.depends(self.task.effect(action))

    # --- measured quantities ---------------------------------------------------------------------
    def _constants(self) -> dict:
        """Action schema -> the value the task planner sees for its measured fluents: 0, a bound
        that holds for any trajectory. (Any other constant makes every charge level a new
        state for Kairos' numeric search: 0.004 m a motion on a 60 m battery times it out.)"""
        return {a.name: Fraction(0) for a in self.task.actions if a.geometric}

    def knowledge_changed(self) -> None:
        """Prepare the task planner again and drop the kept plans that are no longer allowed."""
        self.prepare()
        # more knowledge only removes plans: a state proven unsolvable stays so (a grounded
        # backend gives any other state its new shortest plan at once: no kept plan to check)
        self.plans = {s: p for s, p in self.plans.items()
                      if p is None or (not self.planner.grounded and self._valid(s, p))}
        self._by_view.clear()
        self.recent.clear()
        self._along = None
        self.epoch += 1

    def roadmaps_changed(self) -> None:
        self.epoch += 1
        if self._refresh_estimates():  # new nodes may lower a bound: what was unsolvable may not be
            self.prepare()
            self.plans = {s: p for s, p in self.plans.items() if p is not None}
            self.recent.clear()
            self._along = None

    def _refresh_estimates(self) -> bool:
        """Set the lower bounds of the measured fluents from the roadmaps; whether one changed."""
        if not self._measured or self.geometry is None:
            return False
        new = {f: quantize_down(self.geometry.length_bound(m)) for f, m in self._measured.items()}
        changed = new != self.task.estimates
        self.task.estimates.update(new)
        return changed

    # --- values --------------------------------------------------------------------------------
    def value(self, state: State, parent: State | None = None) -> float:
        """Plan length plus connectivity penalty; inf if the task planner proves no plan."""
        self.evaluations += 1
        if not self._prepared:
            self.prepare()
        plan = self.plans.get(state, ())
        if state not in self.plans:
            t0, c0 = time.perf_counter(), process_cpu_s()
            try:
                if self.planner.grounded:  # a call costs microseconds and its plan is a shortest one
                    if self._length_alone():
                        d = self._distance(state)
                        return math.inf if d is None else float(d)
                    plan = self.plans[state] = self._call(state)
                    return math.inf if plan is None else len(plan) + self.penalty(state, plan)
                sources = [self.plans.get(parent)] if parent is not None else []
                if self._unseen:
                    sources.insert(0, self._by_view.get(self._view(state)))
                if parent is None or parent not in self.plans:
                    sources += [p for _, p in self.recent]
                plan = next(filter(None, (self._repair(state, p) for p in sources)), None)
                if plan is None and self.recent:
                    plan = self._rejoin(state)
                if plan is not None:
                    self.repairs += 1
                else:
                    plan = self._call(state)
                    if plan:
                        self.recent.appendleft((state, plan))
                        self._along = None
                self._record(state, plan)
            finally:
                self.time_s += time.perf_counter() - t0
                self.cpu_s += process_cpu_s() - c0
        if plan is None:
            return math.inf
        return len(plan) + self.penalty(state, plan)

    def values_after(self, state: State, actions) -> list[float]:
        """`value` of each action's successor of `state` (each applicable there). A grounded
        backend with no penalty to add reads them all from the state's transitions at once."""
        if not (self.planner.grounded and self._length_alone()):
            return [self.value(a.apply(state), parent=state) for a in actions]
        self.evaluations += len(actions)
        t0, c0 = time.perf_counter(), process_cpu_s()
        try:
            if not self._prepared:
                self.prepare()
            self._check_deadline()
            return [math.inf if d is None else float(d) for d in self.planner.distances_after(state, actions)]
        finally:
            self.time_s += time.perf_counter() - t0
            self.cpu_s += process_cpu_s() - c0

    def _length_alone(self) -> bool:
        """Whether no plan can get a penalty (every motion connected): h is the plan's length."""
        return self.geometry is None or self.geometry.all_connected()

    def penalty(self, state: State, plan) -> float:
        if self.geometry is None:
            return 0.0
        if self._penalty_version != self.geometry.version:
            self._penalty, self._connected, self._penalty_version = {}, {}, self.geometry.version
        p = self._penalty.get(state)
        if p is None:
            p = 0.0
            connected = self._connected  # per action, this version of the roadmaps
            for a in plan:
                ok = connected.get(a)
                if ok is None:
                    m = self.task.effect(a)
                    ok = connected[a] = not isinstance(m, Motion) or self.geometry.connected(m)
                if not ok:
                    p += DISCONNECTED_PENALTY
            self._penalty[state] = p
        return p

    def plan(self, state: State) -> tuple[GroundAction, ...] | None:
        if self.planner.grounded and state not in self.plans:  # (its value may not have needed it)
            if not self._prepared:
                self.prepare()
            self.plans[state] = self._call(state)
        self.value(state)
        return self.plans.get(state)

    def lower_bound(self, state: State) -> float:
        """A length that no plan from `state` undercuts, under the knowledge the heuristic holds
        (sound only while that knowledge is proven: the search asks during its improvement phase):
        a grounded backend's plan is a shortest one of the relaxed problem, so its length (inf when
        there is none); 0 for a backend whose plans are not the shortest."""
        if not self.planner.grounded:
            return 0.0
        if not self._prepared:
            self.prepare()
        d = self._distance(state)  # (no evaluation counted: its children were scored already)
        return math.inf if d is None else float(d)

    # --- plans -----------------------------------------------------------------------------------
    def _distance(self, state: State) -> int | None:
        """A grounded backend's shortest plan length (no plan walked), once per state and preparation."""
        d = self._lengths.get(state, -1)
        if d == -1:
            self._check_deadline()
            d = self._lengths[state] = self.planner.distance(state)
        return d

    def _check_deadline(self) -> None:
        if self.deadline is not None and self.deadline <= time.perf_counter():
            raise DeadlineReached()

    def _call(self, state: State) -> tuple[GroundAction, ...] | None:
        left = None if self.deadline is None else self.deadline - time.perf_counter()
        if left is not None and left <= 0:
            raise DeadlineReached()
        if self.planner.grounded:  # the task's own actions, shortest under the knowledge's own rule
            return self.planner.solve_grounded(state)  # (tests/test_state_space.py checks them)
        raw = self.planner.solve(SymbolicState(self.task.static | state.atoms | self._facts, state.values), left)
        if raw is None:
            return None
        plan = []
        for name, *args in raw:
            a = self.task.action(name, tuple(args))
            if a is None:
                raise BackendError(f"task planner {self.planner.name} returned ({name} {' '.join(args)}), "
                                   f"which is not a ground action of the task")
            plan.append(a)
        if not self._valid(state, plan) and not self._measured:  # (measured: the planner's costs are estimates)
            raise BackendError(f"task planner {self.planner.name} returned a plan that does not reach the goal "
                               f"or uses a motion known to be blocked")
        return tuple(plan)

    def _record(self, state: State, plan: tuple[GroundAction, ...] | None) -> None:
        """Store the plan for `state` and its suffixes for the states along it (keep shorter ones)."""
        if plan is None:
            self.plans[state] = None
            return
        s = state
        for i in range(len(plan) + 1):
            known = self.plans.get(s, ())
            if known is None:
                break
            if s not in self.plans or len(known) > len(plan) - i:
                self.plans[s] = plan[i:]
            if self._unseen:
                v = self._view(s)
                if v not in self._by_view or len(self._by_view[v]) > len(plan) - i:
                    self._by_view[v] = plan[i:]
            if i < len(plan):
                s = plan[i].apply(s)

    def _view(self, state: State) -> State:
        """The state as the task planner tells it apart: without the unseen fluents' values."""
        return SymbolicState(state.atoms, [(f, v) for f, v in state.values if f[0] not in self._unseen])

    def _valid(self, state: State, plan) -> bool:
        """Symbolically valid, reaches the goal, and uses no motion known to be blocked."""
        k = self.knowledge if self.knowledge and self.knowledge.facts else None
        for a in plan:
            if not a.applicable(state):
                return False
            if k is not None:
                m = self.task.effect(a)
                if isinstance(m, Motion) and not k.allows(m, state):
                    return False
            state = a.apply(state)
        return self.task.is_goal(state)

    def _rejoin(self, state: State) -> tuple[GroundAction, ...] | None:
        """The shortest plan that reaches, within REJOIN_DEPTH actions, a state along one of the
        recent plans and follows that plan from there."""
        if self._along is None:
            self._along = {}
            for start, plan in self.recent:
                s = start
                for i in range(len(plan) + 1):
                    known = self._along.get(s)
                    if known is None or len(known) > len(plan) - i:
                        self._along[s] = plan[i:]
                    if i < len(plan):
                        s = plan[i].apply(s)
        best = None
        level = [((), state)]
        for depth in range(REJOIN_DEPTH + 1):
            nxt = []
            for prefix, s in level:
                rest = self._along.get(s)
                if rest is not None and (best is None or len(prefix) + len(rest) < len(best)):
                    candidate = prefix + rest
                    if self._valid(state, candidate):
                        best = candidate
                if depth < REJOIN_DEPTH:
                    nxt += [(prefix + (a,), a.apply(s)) for a in self.task.applicable(s)]
            if best is not None and len(best) <= depth + 1:
                break
            level = nxt
        return best

    def _repair(self, state: State, plan) -> tuple[GroundAction, ...] | None:
        """The parent's plan from some step k <= REPAIR_DEPTH, directly or after one inserted action."""
        if not plan:
            return None
        best = None
        for k in range(min(REPAIR_DEPTH, len(plan)) + 1):
            rest = plan[k:]
            if best is not None and len(best) <= len(rest):
                break
            if self._valid(state, rest):
                best = rest
                break
            first = rest[0] if rest else None
            for b in self.task.applicable(state):
                if first is not None and not first.applicable(b.apply(state)):
                    continue
                if self._valid(state, (b,) + tuple(rest)):
                    best = (b,) + tuple(rest)
                    break
        return best
