"""The heuristic of paper section 4.1: the task planner's plan length from a state, increased for
each motion of that plan whose positions the roadmaps do not connect yet.

A call to the task planner is ~40 ms, so plans are kept: a plan found from state s gives the
remaining length to every state along it, and a successor s' of a state with a known plan gets the
plan repaired by at most one leading action (the common case: a detour transit). The task planner
is called only for states that no known plan reaches. The task planner also knows the motions that
geometry has shown impossible in their context (search/knowledge.py): when that knowledge grows,
it is prepared again and the kept plans that use such a motion are dropped.
"""
from __future__ import annotations

import math
import time

from ..errors import BackendError
from ..roadmaps.roadmap_set import RoadmapSet
from ..symbolic.effects import Motion
from ..symbolic.grounding import GroundAction
from ..symbolic.task import SymbolicTask
from ..symbolic.taskplanners.base import CachedTaskPlanner
from .knowledge import GeometricKnowledge

State = frozenset
REPAIR_DEPTH = 3  # how far into a known plan a one-action repair may rejoin it
DISCONNECTED_PENALTY = 1.0  # added per motion of the plan whose positions are not connected yet


class PlanLengthHeuristic:
    def __init__(self, task: SymbolicTask, planner: CachedTaskPlanner, roadmaps: RoadmapSet | None = None,
                 knowledge: GeometricKnowledge | None = None):
        self.task, self.planner, self.rm, self.knowledge = task, planner, roadmaps, knowledge
        self.plans: dict[State, tuple[GroundAction, ...] | None] = {}  # None: proven unsolvable
        self._penalty: dict[State, float] = {}
        self._penalty_version = -1
        self.evaluations = 0
        self.repairs = 0
        self.time_s = 0.0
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
        self.plans = {s: p for s, p in self.plans.items() if p is not None and self._valid(s, p)}
        self.epoch += 1

    def roadmaps_changed(self) -> None:
        self.epoch += 1

    # --- values --------------------------------------------------------------------------------
    def value(self, state: State, parent: State | None = None) -> float:
        """Plan length plus connectivity penalty; inf if the task planner proves no plan."""
        self.evaluations += 1
        plan = self.plans.get(state, ())
        if state not in self.plans:
            t0 = time.perf_counter()
            try:
                plan = self._repair(state, self.plans.get(parent)) if parent is not None else None
                if plan is not None:
                    self.repairs += 1
                else:
                    plan = self._call(state)
                self._record(state, plan)
            finally:
                self.time_s += time.perf_counter() - t0
        if plan is None:
            return math.inf
        return len(plan) + self.penalty(state, plan)

    def penalty(self, state: State, plan) -> float:
        if self.rm is None:
            return 0.0
        if self._penalty_version != self.rm.version:
            self._penalty, self._penalty_version = {}, self.rm.version
        p = self._penalty.get(state)
        if p is None:
            p = 0.0
            for a in plan:
                m = self.task.effect(a)
                if isinstance(m, Motion) and not self.rm.connected(m.start, m.goal):
                    p += DISCONNECTED_PENALTY
            self._penalty[state] = p
        return p

    def plan(self, state: State) -> tuple[GroundAction, ...] | None:
        self.value(state)
        return self.plans.get(state)

    # --- plans -----------------------------------------------------------------------------------
    def _call(self, state: State) -> tuple[GroundAction, ...] | None:
        raw = self.planner.solve(self.task.static | state | self._facts)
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
