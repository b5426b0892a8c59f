"""The task's whole reachable state space, explored once, and exact plan lengths from it.

The relaxed problems of task-and-motion planning are small as state spaces go (GHTP-3: 813
reachable states, GHTP-4: 4,164, GHTP-5: 19,101, two fork-lifts on GHTP-3: 30,666), while the
search asks the task planner for a plan from many of them, each time its knowledge of blocked
motions grows. So instead of a search per call, this backend enumerates every state reachable from
the initial one (breadth first, states as bit sets), keeps the transitions, and after each change
of the knowledge runs one backward breadth-first sweep from the goal states over the transitions
still allowed: every state's distance to the goal is then known, a "call" is a walk down the
distances (microseconds), every plan is a shortest one, and a state with no allowed path is
proven unsolvable. What the knowledge forbids is asked of the caller (`allows`), for the few
actions it names, so this backend reads the same rule as the PDDL constraints a text backend gets.

It takes classical tasks only (no numeric fluents): a numeric state space is not finite in
general. A task whose reachable states exceed `max_states` is refused (BackendError) rather than
explored for minutes; `asymov plan` then names the backend to use instead.
"""
from __future__ import annotations

import time
from typing import Callable, Iterable

import numpy as np

from ...errors import BackendError
from ..grounding import GroundAction
from ..state import SymbolicState
from .base import Plan, TaskPlanner

MAX_STATES = 200_000  # about 10 s of exploration on a 2-core Xeon; GHTP-5 with walls: 19,101


class StateSpaceTooLarge(BackendError):
    """The task has more reachable states than the backend's bound."""


class StateSpacePlanner(TaskPlanner):
    """Exact plans of a classical task from its explored state graph, in process."""

    name = "state-space"
    numeric = False
    grounded = True  # prepared from the grounded task (prepare_task), not from PDDL text

    def __init__(self, max_states: int = MAX_STATES):
        if not isinstance(max_states, int) or max_states < 1:
            raise BackendError(f"state-space: max_states must be a positive integer, not {max_states!r}")
        self.max_states = max_states
        self.binary = "asymov-ompl's own breadth-first state-space enumeration (in process)"
        self._task = None
        self.explore_s = 0.0  # wall time spent enumerating states
        self.sweep_s = 0.0  # wall time spent in backward sweeps

    # --- preparation -----------------------------------------------------------------------------
    def prepare(self, domain_text: str, problem_text: str) -> None:
        raise BackendError("state-space plans from the grounded task (prepare_task), not from PDDL text")

    def prepare_task(self, task, allows: Callable[[GroundAction, SymbolicState], bool] | None = None,
                     restricted: Iterable[GroundAction] = ()) -> None:
        """Take the task (its ground actions, initial state and goal) and the knowledge: the
        transitions by an action of `restricted` are kept where `allows(action, state)` holds;
        every other transition is allowed."""
        if task.numeric:
            raise BackendError("state-space plans classical tasks only, and this one has numeric fluents")
        if task is not self._task:
            self._build(task)
        self._restrict(allows, set(restricted))
        self._swept = False  # swept when a plan is asked for: the knowledge may change again first

    def _build(self, task) -> None:
        self._task = task
        atoms = sorted({a for act in task.actions for part in (act.pre, act.pre_neg, act.add, act.delete)
                        for a in part} | set(task.goal_pos) | set(task.goal_neg))
        self._bit = {a: i for i, a in enumerate(atoms)}
        self._atoms = atoms
        mask = self._mask
        self._actions = list(task.actions)
        self._pre = [mask(a.pre) for a in self._actions]
        self._neg = [mask(a.pre_neg) for a in self._actions]
        self._keep = [~mask(a.delete) for a in self._actions]
        self._add = [mask(a.add) for a in self._actions]
        self._goal_pos, self._goal_neg = mask(task.goal_pos), mask(task.goal_neg)
        # successor generation: each action is listed under one precondition atom, the one whose
        # predicate has the most atoms (the least often true: a robot is at one of many places)
        per_pred: dict[str, int] = {}
        for a in atoms:
            per_pred[a[0]] = per_pred.get(a[0], 0) + 1
        self._by_bit: dict[int, list[int]] = {}
        self._free: list[int] = []  # actions without positive preconditions
        for i, a in enumerate(self._actions):
            if a.pre:
                anchor = max(sorted(a.pre), key=lambda x: per_pred[x[0]])
                self._by_bit.setdefault(self._bit[anchor], []).append(i)
            else:
                self._free.append(i)
        self._index: dict[int, int] = {}  # state bits -> state number
        self._symbolic: dict[int, SymbolicState] = {}  # state number -> state, for `allows`
        self._states: list[int] = []
        self._src: list[int] = []
        self._act: list[int] = []
        self._dst: list[int] = []
        self._allowed_fn = None
        self._restricted: set = set()
        self._explore([self._bits(task.init)])

    def _mask(self, atoms) -> int:
        bit = self._bit
        m = 0
        for a in atoms:
            i = bit.get(a)
            if i is not None:  # an atom no action reads or writes and the goal ignores: irrelevant
                m |= 1 << i
        return m

    def _bits(self, state) -> int:
        return self._mask(state.atoms if isinstance(state, SymbolicState) else state)

    def _explore(self, starts: list[int]) -> None:
        """Add every state reachable from `starts` (and its transitions) to the graph."""
        t0 = time.perf_counter()
        index, states = self._index, self._states
        src_append, act_append, dst_append = self._src.append, self._act.append, self._dst.append
        pre, neg, keep, add = self._pre, self._neg, self._keep, self._add
        by_low = {1 << b: found for b, found in self._by_bit.items()}  # bit -> the actions listed under it
        anchors = 0
        for low in by_low:
            anchors |= low
        free = self._free
        lists: dict[int, list[int]] = {}  # the anchor bits a state holds -> its candidate actions, in order
        queue = []
        for s in starts:
            if s not in index:
                index[s] = len(states)
                states.append(s)
                queue.append(s)
        head = 0
        while head < len(queue):
            s = queue[head]
            head += 1
            n = index[s]
            held = s & anchors
            candidates = lists.get(held)
            if candidates is None:
                candidates = list(free)
                x = held
                while x:
                    low = x & -x
                    candidates += by_low[low]
                    x ^= low
                candidates.sort()  # transitions in the task's action order: plans are deterministic
                lists[held] = candidates
            for i in candidates:
                p = pre[i]
                if s & p != p or s & neg[i]:
                    continue
                t = (s & keep[i]) | add[i]
                m = index.get(t)
                if m is None:
                    if len(states) >= self.max_states:
                        raise StateSpaceTooLarge(
                            f"state-space: the task has more than {self.max_states:,} reachable states "
                            f"(explored in {time.perf_counter() - t0:.1f} s); use --task-planner kairos")
                    m = index[t] = len(states)
                    states.append(t)
                    queue.append(t)
                src_append(n)
                act_append(i)
                dst_append(m)
        self.explore_s += time.perf_counter() - t0
        self._arrays()

    def _arrays(self) -> None:
        """The transitions as arrays: sorted by source (forward walks) and by target (sweeps)."""
        # already by source (states are expanded in the order they are numbered), then by action
        self._f_src, self._f_act, self._f_dst = (np.asarray(v, dtype=np.int64) for v in (self._src, self._act, self._dst))
        n = len(self._states)
        self._f_ptr = np.searchsorted(self._f_src, np.arange(n + 1))
        back = np.argsort(self._f_dst, kind="stable")
        self._b_edge = back  # forward transition numbers, grouped by target
        self._b_src = self._f_src[back]  # their sources, in that order
        self._b_ptr = np.searchsorted(self._f_dst[back], np.arange(n + 1))
        goal = np.array([(s & self._goal_pos) == self._goal_pos and not (s & self._goal_neg)
                         for s in self._states], dtype=bool)
        self._goals = np.flatnonzero(goal)
        self._allowed = np.ones(len(self._f_src), dtype=bool)
        self._f_ptr_list = self._f_ptr.tolist()

    def _restrict(self, allows, restricted: set) -> None:
        self._allowed_fn, self._restricted = allows, restricted
        self._allowed[:] = True
        if allows is None or not restricted:
            return
        ids = [i for i, a in enumerate(self._actions) if a in restricted]
        edges = np.flatnonzero(np.isin(self._f_act, ids))
        states, actions = self._symbolic, self._actions
        for e, n, i in zip(edges.tolist(), self._f_src[edges].tolist(), self._f_act[edges].tolist()):
            s = states.get(n)
            if s is None:
                s = states[n] = self._state(n)
            if not allows(actions[i], s):
                self._allowed[e] = False

    def _state(self, n: int) -> SymbolicState:
        """State number n as a SymbolicState (what `allows` reads); kept in `_symbolic`."""
        x, atoms = self._states[n], []
        while x:
            low = x & -x
            atoms.append(self._atoms[low.bit_length() - 1])
            x ^= low
        return SymbolicState(frozenset(atoms))

    def _sweep(self) -> None:
        """Distances to the goal over the allowed transitions: breadth first from the goal
        states, one level of the whole front at a time."""
        t0 = time.perf_counter()
        n = len(self._states)
        dist = np.full(n, -1, dtype=np.int64)
        front = self._goals
        dist[front] = 0
        level = 0
        ptr = self._b_ptr
        allowed_b = self._allowed[self._b_edge]
        while front.size:
            starts, ends = ptr[front], ptr[front + 1]
            sizes = ends - starts
            total = int(sizes.sum())
            if total == 0:
                break
            offsets = np.repeat(starts - np.cumsum(sizes) + sizes, sizes) + np.arange(total)
            prev = self._b_src[offsets[allowed_b[offsets]]]
            prev = prev[dist[prev] < 0]
            level += 1
            dist[prev] = level  # (a state met twice is set twice, to the same level)
            front = np.flatnonzero(dist == level) if prev.size else prev
        self._dist = dist
        self._dist_list = dist.tolist()
        self._suffix: dict[int, tuple[tuple, int]] = {}  # state number -> (a plan, where its own starts)
        self.sweep_s += time.perf_counter() - t0

    # --- plans -----------------------------------------------------------------------------------
    @property
    def states(self) -> int:
        return len(self._states)

    def distance(self, state) -> int | None:
        """The length of a shortest allowed plan from `state`, None if there is none."""
        n = self._number(state)  # first: it may explore, and so renew the distances
        d = self._dist_list[n]
        return None if d < 0 else d

    def _number(self, state) -> int:
        if self._task is None:
            raise RuntimeError("StateSpacePlanner used before prepare_task()")
        s = self._bits(state)
        n = self._index.get(s)
        if n is None:  # not reachable from the initial state: explore from it too
            self._explore([s])
            self._restrict(self._allowed_fn, self._restricted)
            self._swept = False
            n = self._index[s]
        if not self._swept:
            self._sweep()
            self._swept = True
        return n

    def solve(self, state: SymbolicState, timeout_s: float | None = None) -> Plan | None:
        plan = self.solve_grounded(state)
        return None if plan is None else [(a.name, *a.args) for a in plan]

    def solve_grounded(self, state: SymbolicState) -> tuple[GroundAction, ...] | None:
        """The plan as the task's own ground actions (what the heuristic keeps), None if none."""
        n = self._number(state)
        dist = self._dist_list
        if dist[n] < 0:
            return None
        # walk down the distances to a state whose plan is known (this sweep's), then share its tail
        known, actions = self._suffix, self._actions
        head, walked = [], []
        while dist[n] > 0 and n not in known:
            e = self._step(n)
            walked.append(n)
            head.append(actions[int(self._f_act[e])])
            n = int(self._f_dst[e])
        tail = known.get(n)
        plan = tuple(head) + (tail[0][tail[1]:] if tail else ())
        for i, m in enumerate(walked):
            known[m] = (plan, i)  # the plan from m is plan[i:]
        return plan

    def _step(self, n: int) -> int:
        """The first allowed transition from state n, in action order, one step nearer the goal."""
        lo, hi = self._f_ptr_list[n], self._f_ptr_list[n + 1]
        ok = self._allowed[lo:hi] & (self._dist[self._f_dst[lo:hi]] == self._dist_list[n] - 1)
        return lo + int(np.argmax(ok))
