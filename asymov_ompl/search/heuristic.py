"""The task planner's plan length as the search heuristic (paper section 4.1), with plans reused.

A call to the task planner is ~40 ms, so plans are kept: a plan found from state s gives the
remaining length to every state along it, and a successor s' of a state with a known plan gets the
bound of that plan repaired by at most one leading action (the common case: a detour transit).
The task planner is called only for states that no known plan reaches.
"""
from __future__ import annotations

import math
import time

from ..errors import BackendError
from ..symbolic.grounding import GroundAction
from ..symbolic.task import SymbolicTask
from ..symbolic.taskplanners.base import CachedTaskPlanner

State = frozenset
REPAIR_DEPTH = 3  # how far into a known plan a one-action repair may rejoin it


class PlanLengthHeuristic:
    def __init__(self, task: SymbolicTask, planner: CachedTaskPlanner):
        self.task = task
        self.planner = planner
        self.plans: dict[State, tuple[GroundAction, ...] | None] = {}  # None: proven unsolvable
        self.evaluations = 0
        self.repairs = 0
        self.time_s = 0.0

    def value(self, state: State, parent: State | None = None) -> float:
        """Length of a known (or newly planned) relaxed-geometry plan from `state`; inf if none."""
        self.evaluations += 1
        if state in self.plans:
            plan = self.plans[state]
            return math.inf if plan is None else len(plan)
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
        return math.inf if plan is None else len(plan)

    def plan(self, state: State) -> tuple[GroundAction, ...] | None:
        self.value(state)
        return self.plans[state]

    def _call(self, state: State) -> tuple[GroundAction, ...] | None:
        raw = self.planner.solve(self.task.static | state)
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
            raise BackendError(f"task planner {self.planner.name} returned a plan that does not reach the goal")
        return tuple(plan)

    def _record(self, state: State, plan: tuple[GroundAction, ...] | None) -> None:
        """Store the plan for `state` and its suffixes for the states along it (keep shorter ones)."""
        if plan is None:
            self.plans[state] = None
            return
        s = state
        for i in range(len(plan) + 1):
            known = self.plans.get(s, ())
            if known is None:  # cannot happen with a valid plan; keep the planner's verdict out
                break
            if s not in self.plans or len(known) > len(plan) - i:
                self.plans[s] = plan[i:]
            if i < len(plan):
                s = plan[i].apply(s)

    def _valid(self, state: State, plan) -> bool:
        for a in plan:
            if not a.applicable(state):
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
                nxt = b.apply(state)
                if first is not None and not first.applicable(nxt):
                    continue
                if self._valid(nxt, rest):
                    best = (b,) + tuple(rest)
                    break
        return best
