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

Most transitions of such a task are a robot's free transits: from any of its positions to any
other, whatever the rest of the state (GHTP-5: 1.385 M of 1.387 M transitions). Ground actions
that move one atom x to another y with everything else equal, for every x and y of the group (a
"move family", found from the actions, see `move_families`), are kept as hubs instead: a state
enters the hub "this state without x" by one step, and the hub leads to "with y" for every y at
no cost; states differing only in x share the hub. A clique of n positions then costs 2n edges
instead of n^2, and the distances and plans are those of the actions themselves (a plan's step
through a hub is the family's action for that x and y; ties are still broken by action order).

It takes classical tasks only (no numeric fluents): a numeric state space is not finite in
general. A task whose reachable states exceed `max_states` is refused (BackendError) rather than
explored for minutes; `asymov plan` then names the backend to use instead.
"""
from __future__ import annotations

import time
from typing import Callable, Hashable, Iterable

import numpy as np

from ...errors import BackendError
from ..grounding import GroundAction
from ..state import SymbolicState
from .base import DeadlineReached, Plan, TaskPlanner
from .move_families import move_families

# about 10 s of exploration and 650 MB on a 2-core Xeon (2026-12-25: GHTP-4 with two fork-lifts,
# 276,783 states, 2.5 s and 400 MB for the whole run; GHTP-5 with two, refused after 9.6 s at 650 MB)
MAX_STATES = 1_000_000


class StateSpaceTooLarge(BackendError):
    """The task has more reachable states than the backend's bound. `reason` is what a run that
    switches to Kairos by itself reports: the fact and how to keep state-space, without the
    advice to name Kairos."""

    def __init__(self, fact: str):
        super().__init__(f"{fact}; use --task-planner kairos, or a larger --max-states")
        self.reason = f"{fact} (a larger --max-states keeps state-space)"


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
        self._deadline: float | None = None  # the run's time limit, while exploring (prepare_task)
        self.explore_s = 0.0  # wall time spent enumerating states
        self.sweep_s = 0.0  # wall time spent in backward sweeps

    # --- preparation -----------------------------------------------------------------------------
    def prepare(self, domain_text: str, problem_text: str) -> None:
        raise BackendError("state-space plans from the grounded task (prepare_task), not from PDDL text")

    def prepare_task(self, task, allows: Callable[[GroundAction, SymbolicState], bool] | None = None,
                     restricted: Iterable[GroundAction] = (),
                     depends: Callable[[GroundAction], Hashable] | None = None,
                     deadline: float | None = None) -> None:
        """Take the task (its ground actions, initial state and goal) and the knowledge: the
        transitions by an action of `restricted` are kept where `allows(action, state)` holds;
        every other transition is allowed. `depends(action)`, if given, is what `allows` reads
        of the knowledge for that action (equal values: equal answers in every state): an
        action's refusals are then worked out again only when it changed since the last call.
        Past `deadline` (perf_counter time: the run's limit), the exploration stops with
        DeadlineReached, and the next call explores again."""
        if task.numeric:
            raise BackendError("state-space plans classical tasks only, and this one has numeric fluents")
        if task is not self._task:
            self._deadline = deadline
            try:
                self._build(task)
            except BaseException:
                self._task = None  # half-explored: not kept
                raise
        self._depends = depends
        self._restrict(allows, set(restricted))
        self._swept = False  # swept when a plan is asked for: the knowledge may change again first

    def _past_deadline(self) -> None:
        if self._deadline is not None and time.perf_counter() > self._deadline:
            raise DeadlineReached()

    def _build(self, task) -> None:
        self._past_deadline()
        self._task = task
        atoms = sorted(set(task.goal_pos).union(task.goal_neg, *(part for act in task.actions for part in (
            act.pre, act.pre_neg, act.add, act.delete))))
        self._bit = {a: i for i, a in enumerate(atoms)}
        self._atoms = atoms
        mask = self._mask
        self._actions = list(task.actions)
        self._ids_of: dict[tuple, list[int]] = {}  # (name, args) -> ids (a ground action may repeat)
        for i, a in enumerate(self._actions):
            self._ids_of.setdefault((a.name, a.args), []).append(i)
        # the actions' masks in one loop (every atom has a bit; a call per set showed in profiles)
        one = {a: 1 << i for i, a in enumerate(atoms)}
        self._pre, self._neg, self._keep, self._add = [], [], [], []
        for act in self._actions:
            for part, out in ((act.pre, self._pre), (act.pre_neg, self._neg), (act.delete, self._keep),
                              (act.add, self._add)):
                m = 0
                for a in part:
                    m |= one[a]
                out.append(m)
        self._keep = [~m for m in self._keep]
        self._goal_pos, self._goal_neg = mask(task.goal_pos), mask(task.goal_neg)
        in_family = self._families()
        # successor generation: each action (and entry) is listed under one precondition atom, the
        # one whose predicate has the most atoms (the least often true: a robot is at one of many
        # places); an entry under its x. Entries are numbered after the actions.
        per_pred: dict[str, int] = {}
        for a in atoms:
            per_pred[a[0]] = per_pred.get(a[0], 0) + 1
        rank = {a: (per_pred[a[0]], -i) for i, a in enumerate(atoms)}  # ties: the first atom in order
        self._by_bit: dict[int, list[int]] = {}
        self._free: list[int] = []  # actions without positive preconditions
        for i, a in enumerate(self._actions):
            if i in in_family:
                continue
            if a.pre:
                anchor = max(a.pre, key=rank.__getitem__)
                self._by_bit.setdefault(self._bit[anchor], []).append(i)
            else:
                self._free.append(i)
        n_act = len(self._actions)
        for e, bx in enumerate(self._ent_xbit):
            self._by_bit.setdefault(bx.bit_length() - 1, []).append(n_act + e)
        self._index: dict[int, int] = {}  # state bits -> state number
        self._symbolic: dict[int, SymbolicState] = {}  # state number -> state, for `allows`
        self._states: list[int] = []
        self._src: list[int] = []  # transitions by an action outside the families
        self._act: list[int] = []
        self._dst: list[int] = []
        self._hubs: dict[tuple[int, int], int] = {}  # (family, hub state bits) -> hub number
        self._in_src: list[int] = []  # a state entering a hub
        self._in_hub: list[int] = []
        self._in_ent: list[int] = []
        self._out_hub: list[int] = []  # a hub leading to a state (its y index)
        self._out_y: list[int] = []
        self._out_dst: list[int] = []
        self._allowed_fn = None
        self._restricted: set = set()
        self._depends = None
        self._past_deadline()  # (the masks and the families of a large task take a while)
        self._explore([self._bits(task.init)])

    def _families(self) -> set[int]:
        """The task's move families as tables (see `move_families`); returns the actions they hold.
        Per family: its y bits, {(x index, y index): action ids}, and the first of those ids in a
        flat table (`_fam_act[row of x + y]`, -1 where there is none: y == x). Per entry (a family
        and one of its x): what a state needs (x and the rest of the precondition), and what the
        hub keeps and adds."""
        self._fam_y: list[list[int]] = []
        self._fam_members: list[dict[tuple[int, int], tuple[int, ...]]] = []
        self._member_of: dict[int, tuple[int, int, int]] = {}  # action -> (family, x index, y index)
        self._ent_pre, self._ent_neg, self._ent_keep, self._ent_add = [], [], [], []
        self._ent_fam, self._ent_xbit, rows = [], [], []
        self._ent_of: dict[tuple[int, int], int] = {}  # (family, x index) -> entry
        table: list[int] = []
        for f, (rest_pre, rest_neg, rest_del, rest_add, pairs) in enumerate(move_families(
                self._actions, self._atoms, list(zip(self._pre, self._neg, [~k for k in self._keep], self._add)))):
            xs = sorted({x for x, _ in pairs}, key=self._bit.get)
            ys = sorted({y for _, y in pairs}, key=self._bit.get)
            xi, yi = {x: k for k, x in enumerate(xs)}, {y: k for k, y in enumerate(ys)}
            base = len(table)
            table += [-1] * (len(xs) * len(ys))
            members = {}
            for (x, y), ids in pairs.items():
                members[(xi[x], yi[y])] = tuple(ids)
                table[base + xi[x] * len(ys) + yi[y]] = ids[0]
                for i in ids:
                    self._member_of[i] = (f, xi[x], yi[y])
            self._fam_y.append([1 << self._bit[y] for y in ys])
            self._fam_members.append(members)
            for k, x in enumerate(xs):
                bx = 1 << self._bit[x]
                self._ent_of[(f, k)] = len(self._ent_fam)
                self._ent_pre.append(rest_pre | bx)
                self._ent_neg.append(rest_neg)
                self._ent_keep.append(~(rest_del | bx))
                self._ent_add.append(rest_add)
                self._ent_fam.append(f)
                self._ent_xbit.append(bx)
                rows.append(base + k * len(ys))
        self._fam_act = np.asarray(table, dtype=np.int64)
        self._ent_row = np.asarray(rows, dtype=np.int64)  # per entry: where its x's row of the table starts
        return set(self._member_of)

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
        """Add every state reachable from `starts` (and its transitions and hubs) to the graph."""
        t0 = time.perf_counter()
        index, states = self._index, self._states
        src_append, act_append, dst_append = self._src.append, self._act.append, self._dst.append
        pre, neg, keep, add = self._pre, self._neg, self._keep, self._add
        epre, eneg, ekeep, eadd, efam = self._ent_pre, self._ent_neg, self._ent_keep, self._ent_add, self._ent_fam
        hubs, fam_y = self._hubs, self._fam_y
        n_act = len(self._actions)
        by_low = {1 << b: found for b, found in self._by_bit.items()}  # bit -> the actions listed under it
        anchors = 0
        for low in by_low:
            anchors |= low
        free = self._free
        lists: dict[int, list[int]] = {}  # the anchor bits a state holds -> its candidate actions, in order
        queue = []

        def number(t: int) -> int:
            m = index.get(t)
            if m is None:
                if len(states) >= self.max_states:
                    raise StateSpaceTooLarge(
                        f"state-space: the task has more than {self.max_states:,} reachable states "
                        f"(explored in {time.perf_counter() - t0:.1f} s)")
                m = index[t] = len(states)
                states.append(t)
                queue.append(t)
            return m

        for s in starts:
            number(s)
        head = 0
        deadline = self._deadline
        while head < len(queue):
            s = queue[head]
            head += 1
            if not head & 1023 and deadline is not None and time.perf_counter() > deadline:
                raise DeadlineReached()  # (a million states take about 10 s)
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
                if i < n_act:
                    p = pre[i]
                    if s & p != p or s & neg[i]:
                        continue
                    t = (s & keep[i]) | add[i]
                    m = index.get(t)
                    if m is None:
                        m = number(t)
                    src_append(n)
                    act_append(i)
                    dst_append(m)
                    continue
                e = i - n_act
                p = epre[e]
                if s & p != p or s & eneg[e]:
                    continue
                f = efam[e]
                v = (s & ekeep[e]) | eadd[e]
                h = hubs.get((f, v))
                if h is None:  # a new hub: its exits, one per y
                    h = hubs[(f, v)] = len(hubs)
                    for k, y in enumerate(fam_y[f]):
                        self._out_hub.append(h)
                        self._out_y.append(k)
                        self._out_dst.append(number(v | y))
                self._in_src.append(n)
                self._in_hub.append(h)
                self._in_ent.append(e)
        self.explore_s += time.perf_counter() - t0
        self._arrays()

    def _arrays(self) -> None:
        """The transitions, hub entries and exits as arrays: by source (forward walks) and by
        target (sweeps)."""
        n = len(self._states)
        i64 = np.int64
        # already by source (states are expanded in the order they are numbered), then by action
        self._f_src, self._f_act, self._f_dst = (np.asarray(v, dtype=i64) for v in (self._src, self._act, self._dst))
        self._f_ptr = np.searchsorted(self._f_src, np.arange(n + 1))
        back = np.argsort(self._f_dst, kind="stable")
        self._b_edge = back  # forward transition numbers, grouped by target
        self._b_src = self._f_src[back]  # their sources, in that order
        self._b_ptr = np.searchsorted(self._f_dst[back], np.arange(n + 1))
        # hub entries: by source as found; by hub for sweeps; by entry (family, x) for restrictions
        h = len(self._hubs)
        self._i_src, self._i_hub, self._i_ent = (np.asarray(v, dtype=i64) for v in (self._in_src, self._in_hub, self._in_ent))
        self._i_ptr = np.searchsorted(self._i_src, np.arange(n + 1)).tolist()
        back = np.argsort(self._i_hub, kind="stable")
        self._ib_edge, self._ib_src = back, self._i_src[back]
        self._ib_ptr = np.searchsorted(self._i_hub[back], np.arange(h + 1))
        by_ent = np.argsort(self._i_ent, kind="stable")
        self._ie_edge = by_ent
        self._ie_ptr = np.searchsorted(self._i_ent[by_ent], np.arange(len(self._ent_fam) + 1)).tolist()
        # hub exits: by hub as made; by target for sweeps
        self._o_hub, self._o_y, self._o_dst = (np.asarray(v, dtype=i64) for v in (self._out_hub, self._out_y, self._out_dst))
        self._o_ptr = np.searchsorted(self._o_hub, np.arange(h + 1)).tolist()
        back = np.argsort(self._o_dst, kind="stable")
        self._ob_hub = self._o_hub[back]
        self._ob_ptr = np.searchsorted(self._o_dst[back], np.arange(n + 1))
        self._i_hub_list, self._i_ent_list = self._i_hub.tolist(), self._i_ent.tolist()
        goal = np.array([(s & self._goal_pos) == self._goal_pos and not (s & self._goal_neg)
                         for s in self._states], dtype=bool)
        self._goals = np.flatnonzero(goal)
        self._allowed = np.ones(len(self._f_src), dtype=bool)
        self._i_allowed = np.ones(len(self._i_src), dtype=bool)
        by_act = np.argsort(self._f_act, kind="stable")  # forward transitions by action, for restrictions
        self._a_edge = by_act
        self._a_ptr = np.searchsorted(self._f_act[by_act], np.arange(len(self._actions) + 1)).tolist()
        self._refusals: dict[tuple, tuple] = {}  # restrictions worked out, by action or (family, x, y): see _restrict
        self._extra_arrays()
        self._f_ptr_list = self._f_ptr.tolist()

    def _restrict(self, allows, restricted: set) -> None:
        """Transitions by a restricted action are kept where `allows` holds. A hub entry whose
        family has a restricted action from its x is kept where all of them are allowed; where
        one is not, the state reaches the hub's targets by direct transitions instead, each by its
        first allowed action."""
        self._allowed_fn, self._restricted = allows, restricted
        self._allowed[:] = True
        self._i_allowed[:] = True
        if allows is None or not restricted:
            self._extra_arrays()
            return
        states, actions = self._symbolic, self._actions

        def state(n: int) -> SymbolicState:
            s = states.get(n)
            if s is None:
                s = states[n] = self._state(n)
            return s

        ids = {i for a in restricted for i in self._ids_of.get((a.name, a.args), ()) if actions[i] == a}
        depends, known = self._depends, self._refusals

        def refusals(key: tuple, of: tuple[int, ...], work: Callable[[], object]):
            """What `work` finds for the actions `of`, kept while what the rule reads of the
            knowledge for them stays the same (without `depends`: worked out each time)."""
            if depends is None:
                return work()
            sig = tuple(depends(actions[j]) if j in ids else None for j in of)
            hit = known.get(key)
            if hit is None or hit[0] != sig:
                hit = known[key] = (sig, work())
            return hit[1]

        def refused_by(i: int) -> list[int]:
            edges = self._a_edge[self._a_ptr[i]:self._a_ptr[i + 1]].tolist()
            return [e for e, n in zip(edges, self._f_src[edges].tolist()) if not allows(actions[i], state(n))]

        for i in sorted(ids):  # transitions refused, per action
            self._allowed[refusals(("a", i), (i,), lambda: refused_by(i))] = False
        touched: dict[tuple[int, int], dict[int, tuple[int, ...]]] = {}  # (family, x) -> {y: ids}
        for i in sorted(ids):
            m = self._member_of.get(i)
            if m is not None:
                f, k, y = m
                touched.setdefault((f, k), {})[y] = self._fam_members[f][(k, y)]
        disabled: list[int] = []  # hub entries refused somewhere
        amend: list[tuple[int, int, int]] = []  # (which of them, y, the action instead or -1)
        for fk, pairs in touched.items():
            e = self._ent_of[fk]
            entries: list[tuple[int, SymbolicState]] = []  # the hub's entries and their states, once asked

            def entry_refusals(m_ids: tuple[int, ...]) -> dict[int, int]:
                """{entry refused for the pair: the pair's first allowed other action, or -1}."""
                if not entries:
                    entries.extend((edge, state(int(self._i_src[edge])))
                                   for edge in self._ie_edge[self._ie_ptr[e]:self._ie_ptr[e + 1]].tolist())
                return {edge: next((i for i in m_ids[1:] if i not in ids or allows(actions[i], st)), -1)
                        for edge, st in entries if not allows(actions[m_ids[0]], st)}

            per_y = []  # (y, {entry refused: the action instead or -1})
            for y, m_ids in sorted(pairs.items()):
                if m_ids[0] not in ids:
                    continue  # the hub's own choice (the first action of the pair) is allowed
                found = refusals(("h", fk, y), m_ids, lambda: entry_refusals(m_ids))
                if found:
                    per_y.append((y, found))
            for edge in sorted(set().union(*(found for _, found in per_y))):  # (the entries' order)
                for y, found in per_y:
                    if edge in found:
                        amend.append((len(disabled), y, found[edge]))
                disabled.append(edge)
        self._i_allowed[disabled] = False
        self._extra_arrays(disabled, amend)

    def _extra_arrays(self, disabled: list[int] = (), amend: list[tuple[int, int, int]] = ()) -> None:
        """The hub entries `disabled` refused, their sources given direct transitions to the
        hubs' targets instead, by the family's first action for (x, y) or as `amend` says; by
        source (walks) and by target (sweeps)."""
        n = len(self._states)
        edges = np.asarray(disabled, dtype=np.int64)
        hubs = self._i_hub[edges]
        o_ptr = np.asarray(self._o_ptr, dtype=np.int64)
        starts, sizes = o_ptr[hubs], o_ptr[hubs + 1] - o_ptr[hubs]
        offsets, first = _spans(starts, sizes)  # first: where each refused entry's exits start
        src = np.repeat(self._i_src[edges], sizes)
        dst = self._o_dst[offsets]
        act = self._fam_act[np.repeat(self._ent_row[self._i_ent[edges]], sizes) + self._o_y[offsets]]
        for k, y, alt in amend:
            act[first[k] + y] = alt  # a hub's exits are one per y, in order
        keep = act >= 0
        src, act, dst = src[keep], act[keep], dst[keep]
        order = np.argsort(src, kind="stable")
        self._x_act, self._x_dst = act[order], dst[order]
        self._x_ptr = np.searchsorted(src[order], np.arange(n + 1)).tolist()
        back = np.argsort(dst, kind="stable")
        self._eb_src = src[back]
        self._eb_ptr = np.searchsorted(dst[back], np.arange(n + 1))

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
        states, one level of the whole front at a time; a hub is as far as its nearest target
        (no cost), a state one more than its nearest successor or hub."""
        t0 = time.perf_counter()
        n = len(self._states)
        dist = np.full(n, -1, dtype=np.int64)
        hub_dist = np.full(len(self._hubs), -1, dtype=np.int64)
        front = self._goals
        dist[front] = 0
        level = 0
        allowed_b = self._allowed[self._b_edge]
        allowed_ib = self._i_allowed[self._ib_edge]
        while front.size:
            hubs = _gather(self._ob_ptr, self._ob_hub, front)
            if hubs.size:
                hubs = hubs[hub_dist[hubs] < 0]
                hub_dist[hubs] = level
                hubs = np.flatnonzero(hub_dist == level) if hubs.size else hubs  # each once
            parts = [_gather(self._b_ptr, self._b_src, front, allowed_b)]
            if self._eb_src.size:
                parts.append(_gather(self._eb_ptr, self._eb_src, front))
            if hubs.size:
                parts.append(_gather(self._ib_ptr, self._ib_src, hubs, allowed_ib))
            prev = np.concatenate(parts) if len(parts) > 1 else parts[0]
            prev = prev[dist[prev] < 0]
            level += 1
            dist[prev] = level  # (a state met twice is set twice, to the same level)
            front = np.flatnonzero(dist == level) if prev.size else prev
        self._dist = dist
        self._dist_list = dist.tolist()
        self._hub_dist_list = hub_dist.tolist()
        self._suffix: dict[int, tuple[tuple, int]] = {}  # state number -> (a plan, where its own starts)
        self.sweep_s += time.perf_counter() - t0

    # --- plans -----------------------------------------------------------------------------------
    @property
    def states(self) -> int:
        return len(self._states)

    @property
    def explored(self) -> int | None:
        """The task's reachable states once explored whole; None before (or half-way)."""
        return len(self._states) if self._task is not None else None

    def distance(self, state) -> int | None:
        """The length of a shortest allowed plan from `state`, None if there is none."""
        n = self._number(state)  # first: it may explore, and so renew the distances
        d = self._dist_list[n]
        return None if d < 0 else d

    def distances_after(self, state, actions: Iterable[GroundAction]) -> list[int | None]:
        """`distance` of each action's successor of `state` (each applicable there), read from
        the state's transitions and hub exits: no successor state is made (a search scores every
        applicable action of each state it extends)."""
        n = self._number(state)
        succ = self._successors(n)
        dist, ids_of, acts = self._dist_list, self._ids_of, self._actions
        out = []
        for a in actions:
            ids = ids_of.get((a.name, a.args), ())
            m = next((succ[i] for i in ids if i in succ and (acts[i] is a or acts[i] == a)), None)
            d = dist[m] if m is not None else self.distance(a.apply(state))  # (a family's second action of one pair)
            out.append(None if d is None or d < 0 else d)
        return out

    def _successors(self, n: int) -> dict[int, int]:
        """Action id -> the state it leads to from state n, over every transition and hub exit
        (allowed or not: a successor's distance does not depend on how it was reached)."""
        lo, hi = self._f_ptr_list[n], self._f_ptr_list[n + 1]
        succ = dict(zip(self._f_act[lo:hi].tolist(), self._f_dst[lo:hi].tolist()))
        o_ptr = self._o_ptr
        for k in range(self._i_ptr[n], self._i_ptr[n + 1]):
            h = self._i_hub_list[k]
            lo, hi = o_ptr[h], o_ptr[h + 1]
            act = self._fam_act[self._ent_row[self._i_ent_list[k]] + self._o_y[lo:hi]].tolist()
            for i, t in zip(act, self._o_dst[lo:hi].tolist()):
                if i >= 0:
                    succ.setdefault(i, t)
        return succ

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
            a, t = self._step(n)
            walked.append(n)
            head.append(actions[a])
            n = t
        tail = known.get(n)
        plan = tuple(head) + (tail[0][tail[1]:] if tail else ())
        for i, m in enumerate(walked):
            known[m] = (plan, i)  # the plan from m is plan[i:]
        return plan

    def _step(self, n: int) -> tuple[int, int]:
        """(action, next state): of the allowed transitions from state n one step nearer the goal
        (direct, through a hub, or the restriction's), the first in action order."""
        d1 = self._dist_list[n] - 1
        best = None
        lo, hi = self._f_ptr_list[n], self._f_ptr_list[n + 1]
        if hi > lo:
            ok = self._allowed[lo:hi] & (self._dist[self._f_dst[lo:hi]] == d1)
            if ok.any():
                k = lo + int(np.argmax(ok))
                best = (int(self._f_act[k]), int(self._f_dst[k]))
        lo, hi = self._x_ptr[n], self._x_ptr[n + 1]
        if hi > lo:
            ok = self._dist[self._x_dst[lo:hi]] == d1
            if ok.any():
                k = int(np.argmin(np.where(ok, self._x_act[lo:hi], np.iinfo(np.int64).max)))
                if best is None or self._x_act[lo + k] < best[0]:
                    best = (int(self._x_act[lo + k]), int(self._x_dst[lo + k]))
        hub_dist, o_ptr = self._hub_dist_list, self._o_ptr
        for k in range(self._i_ptr[n], self._i_ptr[n + 1]):
            h = self._i_hub_list[k]
            if hub_dist[h] != d1 or not self._i_allowed[k]:
                continue
            lo, hi = o_ptr[h], o_ptr[h + 1]
            act = self._fam_act[self._ent_row[self._i_ent_list[k]] + self._o_y[lo:hi]]
            ok = (self._dist[self._o_dst[lo:hi]] == d1) & (act >= 0)
            if ok.any():
                j = int(np.argmin(np.where(ok, act, np.iinfo(np.int64).max)))
                if best is None or act[j] < best[0]:
                    best = (int(act[j]), int(self._o_dst[lo + j]))
        return best


def _gather(ptr: np.ndarray, values: np.ndarray, keys: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
    """values[ptr[k]:ptr[k + 1]] for every k of keys, concatenated (where mask holds)."""
    starts = ptr[keys]
    offsets, _ = _spans(starts, ptr[keys + 1] - starts)
    return values[offsets[mask[offsets]]] if mask is not None else values[offsets]


def _spans(starts: np.ndarray, sizes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The positions starts[k] .. starts[k] + sizes[k] - 1 for every k, concatenated, and where
    each k's run begins in them."""
    first = np.cumsum(sizes) - sizes
    return np.repeat(starts - first, sizes) + np.arange(int(sizes.sum())), first
