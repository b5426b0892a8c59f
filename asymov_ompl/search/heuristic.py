"""The heuristic of paper section 4.1: the task planner's plan length from a state, increased for
each motion of that plan whose positions the roadmaps do not connect yet.

A call to the task planner costs tens of milliseconds or more, so plans are kept: a plan found from
state s gives the remaining length to every state along it, and a successor s' of a state with a
known plan gets the plan repaired by at most one leading action (the common case: a detour
transit). The task planner also knows the motions that geometry has shown impossible in their
context (oracle/knowledge.py): when that knowledge grows, it is prepared again and the kept plans
that use such a motion are dropped; the states of the front then need new values, and each is
first repaired from the few plans the task planner returned last (one of them usually passes
close by), so that one call serves many states. The task planner is called only for states that
no known plan reaches.
"""
from __future__ import annotations

import math
import time
from collections import deque

from ..errors import BackendError
from ..symbolic.effects import Motion
from ..symbolic.grounding import GroundAction
from ..symbolic.state import SymbolicState
from ..symbolic.task import SymbolicTask
from ..symbolic.taskplanners.base import CachedTaskPlanner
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
        self.evaluations = 0
        self.repairs = 0
        self.time_s = 0.0
        self.cpu_s = 0.0  # task planner's CPU included, wherever it runs
        self.epoch = 0  # bumped whenever values may have changed (roadmaps grew, knowledge grew)
        self.prepare()

    def prepare(self) -> None:
        k = self.knowledge
        facts = k.facts if k else frozenset()
        if k and facts:
            domain = self.task.domain_text(k.constraints(), (k.predicate(),))
        else:
            domain = self.task.domain_text()
        self.planner.prepare(domain, self.task.problem_text(extra=facts))
        self._facts = facts

    def knowledge_changed(self) -> None:
        """Prepare the task planner again and drop the kept plans that are no longer allowed."""
        self.prepare()
        # more knowledge only removes plans: a state proven unsolvable stays so
        self.plans = {s: p for s, p in self.plans.items() if p is None or self._valid(s, p)}
        self.recent.clear()
        self._along = None
        self.epoch += 1

    def roadmaps_changed(self) -> None:
        self.epoch += 1

    # --- values --------------------------------------------------------------------------------
    def value(self, state: State, parent: State | None = None) -> float:
        """Plan length plus connectivity penalty; inf if the task planner proves no plan."""
        self.evaluations += 1
        plan = self.plans.get(state, ())
        if state not in self.plans:
            t0, c0 = time.perf_counter(), process_cpu_s()
            try:
                sources = [self.plans.get(parent)] if parent is not None else []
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

    def penalty(self, state: State, plan) -> float:
        if self.geometry is None:
            return 0.0
        if self._penalty_version != self.geometry.version:
            self._penalty, self._penalty_version = {}, self.geometry.version
        p = self._penalty.get(state)
        if p is None:
            p = 0.0
            for a in plan:
                m = self.task.effect(a)
                if isinstance(m, Motion) and not self.geometry.connected(m):
                    p += DISCONNECTED_PENALTY
            self._penalty[state] = p
        return p

    def plan(self, state: State) -> tuple[GroundAction, ...] | None:
        self.value(state)
        return self.plans.get(state)

    # --- plans -----------------------------------------------------------------------------------
    def _call(self, state: State) -> tuple[GroundAction, ...] | None:
        raw = self.planner.solve(SymbolicState(self.task.static | state.atoms | self._facts, state.values))
        if raw is None:
            return None
        plan = []
        for name, *args in raw:
            a = self.task.action(name, tuple(args))
            if a is None:
                raise BackendError(f"task planner {self.planner.name} returned ({name} {' '.join(args)}), "
                                   f"which is not a ground action of the task")
            plan.append(a)
        if not self._valid(state, plan):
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
            if i < len(plan):
                s = plan[i].apply(s)

    def _valid(self, state: State, plan) -> bool:
        """Symbolically valid, reaches the goal, and uses no motion known to be blocked."""
        k = self.knowledge if self.knowledge and self.knowledge.blocked else None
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
