"""A PRM roadmap in the static environment, with a graph of our own for lazy queries.

OMPL's PRM grows the roadmap (samples, k-nearest connections, static edge checks). After each
change the graph is re-exported from PlannerData into our own arrays, where node ids are stable
(matched by exact state, new nodes appended) and where queries run: A* with edge checks against
the current context done lazily, only on candidate paths (OMPL 2.0.1's Python has no LazyPRM).

Determinism: OMPL seeds every sampler from one global seed, so call `set_seed` once before any
OMPL planner or sampler is created, and grow roadmaps in the same order. Growth stops on milestone
counts, never on time (a time budget only guards against a space with no valid sample).
"""
from __future__ import annotations

import heapq
import logging
import math
import time
from collections.abc import Callable, Iterable, Sequence

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from .spaces import Config, ConfigSpace
from ..scene.model import RoadmapSettings

log = logging.getLogger(__name__)
LONG_CURVE_STEPS = 64  # a local curve of more check steps is scanned coarse to fine first (curve_free)


def set_seed(seed: int) -> None:
    """Seed OMPL's RNG; only effective before the first OMPL sampler/planner of the process."""
    ou.RNG.setSeed(int(seed))


def restart_seeds(seed: int) -> None:
    """Restart OMPL's sequence of seeds: every sampler made from now on gets the seeds it would
    get in a fresh process seeded with `seed`, whatever was drawn before (building roadmaps draws,
    loading them from the cache does not). OMPL warns that sampling has started: that is the
    point, so its message is kept quiet."""
    ou.noOutputHandler()
    try:
        ou.RNG.setSeed(int(seed))
    finally:
        ou.restorePreviousOutputHandler()


class Roadmap:
    """Roadmap of one (possibly composed) robot; nodes are configurations of `space`.

    `valid(*q) -> bool` is the static validity check (e.g. StaticChecker.is_valid). The edge
    check step is `settings.resolution` in path length (metres for SE(2) spaces).
    """

    def __init__(self, name: str, space: ConfigSpace, valid: Callable[..., bool],
                 settings: RoadmapSettings = RoadmapSettings()):
        self.name, self.space, self.settings = name, space, settings
        self.resolution = float(settings.resolution)
        self._valid = valid
        self._si = space.space_information(valid, self.resolution)
        self._si.setup()
        self._pdef = ob.ProblemDefinition(self._si)
        self._prm = og.PRM(self._si)
        self._prm.setMaxNearestNeighbors(int(settings.max_neighbors))
        self._prm.setProblemDefinition(self._pdef)
        self._prm.setup()
        self._ids: dict[Config, int] = {}
        self._states: list[Config] = []
        self._adj: list[dict[int, float]] = []  # node -> {neighbour: length of the edge node -> neighbour}
        self._array: np.ndarray | None = None
        self._comp: np.ndarray | None = None
        self._curves: dict[tuple[int, int], np.ndarray] = {}
        self._static_ok: dict[tuple[int, int], bool] = {}
        self._pending: list[int] = []  # loaded nodes not yet milestones of the PRM

    # ------------------------------------------------------------------ graph
    @property
    def num_nodes(self) -> int:
        return len(self._states)

    @property
    def num_edges(self) -> int:
        return sum(len(a) for a in self._adj) // 2

    @property
    def milestone_count(self) -> int:
        """OMPL's milestone count (isolated samples included), or the node count before the
        reinsertion of a loaded graph."""
        return len(self._states) if self._pending else self._prm.milestoneCount()

    @property
    def states(self) -> np.ndarray:
        """(N, dim) configurations, row = node id."""
        if self._array is None or len(self._array) != len(self._states):
            self._array = np.array(self._states, dtype=float).reshape(-1, self.space.dim)
        return self._array

    def edge_length(self, i: int, j: int) -> float:
        """The length of the local path i -> j (the space's distance)."""
        return self._adj[i][j]

    def neighbors(self, i: int) -> dict[int, float]:
        return self._adj[i]

    def node_id(self, q: Sequence[float]) -> int | None:
        return self._ids.get(self.space.normalize(q))

    @property
    def components(self) -> np.ndarray:
        """Connected component of each node, named by its smallest node id."""
        if self._comp is None or len(self._comp) != len(self._states):
            comp = np.full(len(self._states), -1, dtype=np.int64)
            for root in range(len(self._states)):
                if comp[root] >= 0:
                    continue
                comp[root], todo = root, [root]
                while todo:
                    for j in self._adj[todo.pop()]:
                        if comp[j] < 0:
                            comp[j] = root
                            todo.append(j)
            self._comp = comp
        return self._comp

    def same_component(self, i: int, j: int) -> bool:
        c = self.components
        return bool(c[i] == c[j])

    def _node(self, q: Config) -> int:
        i = self._ids.get(q)
        if i is None:
            i = self._ids[q] = len(self._states)
            self._states.append(q)
            self._adj.append({})
        return i

    def _add_edge(self, a: int, b: int, ab: float, ba: float) -> None:
        if a != b:
            self._adj[a][b], self._adj[b][a] = ab, ba
            self._comp = None

    def _export(self) -> None:
        """Merge OMPL's current graph into ours (edges are only ever added)."""
        pd = ob.PlannerData(self._si)
        self._prm.getPlannerData(pd)
        vs = [pd.getVertex(i).getState() for i in range(pd.numVertices())]
        ids = [self._node(self.space.from_state(s)) for s in vs]
        dist = self.space.space.distance
        for i, a in enumerate(ids):
            for j in pd.getEdges(i):
                b = ids[j]
                if b not in self._adj[a]:
                    ab = dist(vs[i], vs[j])
                    self._add_edge(a, b, ab, ab if self.space.symmetric else dist(vs[j], vs[i]))

    # ----------------------------------------------------------------- growth
    def _ptc(self, target: int, max_seconds: float | None):
        prm, end = self._prm, None if max_seconds is None else time.monotonic() + max_seconds
        return ob.PlannerTerminationCondition(
            lambda: prm.milestoneCount() >= target or (end is not None and time.monotonic() > end))

    def grow_to(self, n_milestones: int, max_seconds: float | None = 300.0) -> int:
        """Sample until OMPL holds `n_milestones` milestones; returns how many were added."""
        self._reinsert()
        n0 = self._prm.milestoneCount()
        if n0 < n_milestones:
            self._prm.growRoadmapPtc(self._ptc(n_milestones, max_seconds))
            self._export()
            if self._prm.milestoneCount() < n_milestones:
                log.warning("roadmap %s: time budget hit at %d of %d milestones",
                            self.name, self._prm.milestoneCount(), n_milestones)
        return self._prm.milestoneCount() - n0

    def grow_by(self, k: int, max_seconds: float | None = 300.0) -> int:
        self._reinsert()
        return self.grow_to(self._prm.milestoneCount() + k, max_seconds)

    def expand_by(self, k: int, max_seconds: float | None = 300.0) -> int:
        """PRM expansion (random bounces from poorly connected milestones) adding >= k milestones
        (a bounce adds a chain, so it may overshoot)."""
        self._reinsert()
        n0 = self._prm.milestoneCount()
        if n0 == 0:  # expansion picks a random existing milestone
            return self.grow_by(k, max_seconds)
        self._prm.expandRoadmapPtc(self._ptc(n0 + k, max_seconds))
        self._export()
        return self._prm.milestoneCount() - n0

    def add_configurations(self, configs: Iterable[Sequence[float]]) -> list[int | None]:
        """Insert configurations (grasps, placements, starts) as permanent milestones connected to
        the roadmap; returns their node ids, None for an invalid one. They stay nodes even when
        no edge reaches them yet (OMPL does not export isolated milestones)."""
        self._reinsert()
        before = self.num_nodes
        out: list[int | None] = []
        new: list[Config] = []
        for q in configs:
            q = self.space.normalize(q)
            if not (self.space.satisfies_bounds(q) and self._valid(*q)):
                out.append(None)
                continue
            if q not in self._ids:
                new.append(q)
            out.append(self._node(q))
        self._insert(new)
        self._join_outward([self._ids[q] for q in new], before)
        return out

    def _join_outward(self, ids: Sequence[int], before: int) -> None:
        """Join each of the nodes `ids` to its k nearest nodes of the roadmap as it was before
        they came (ids < `before`), by edges checked here in the static world. PRM joins a new
        milestone to its k nearest overall, and configurations inserted together are often each
        other's nearest (the grasps of one site: every object, every angle), so that a cluster of
        grasps would be joined only to itself, and leaving it through the stack's objects."""
        if not ids or before == 0:
            return
        k = int(self.settings.max_neighbors)
        old = self.states[:before]
        for i in ids:
            q = self._states[i]
            near = np.argsort(self.space.lower_bound(old, np.asarray([q])), kind="stable")[:2 * k].tolist()
            near.sort(key=lambda j: (self.space.distance(q, self._states[j]), j))
            joined = 0
            for j in near:
                if joined >= k:
                    break
                if j in self._adj[i] or self._states[j] == q:
                    joined += j in self._adj[i]
                    continue
                if self._free_edge(i, j):
                    self._add_edge(i, j, self.space.distance(q, self._states[j]),
                                   self.space.distance(self._states[j], q))
                    joined += 1

    def _free_edge(self, a: int, b: int) -> bool:
        """Whether the edge a - b is free of the static world in the directions a path may use
        it: a -> b, and b -> a where that is another curve (a one-way space: checked when used,
        `_statically_ok`). Recorded as `_statically_ok` reads it."""
        qa, qb = self._states[a], self._states[b]
        ok = self.curve_free(qa, qb)
        if ok and self.space.symmetric and not self.space.same_curve_both_ways(qa, qb):
            ok = self.curve_free(qb, qa)
        self._static_ok[self.space.edge_key(a, b)] = ok
        return ok

    def curve_free(self, qa: Config, qb: Config) -> bool:
        """Whether the local curve qa -> qb, sampled at the resolution, is valid in the static world."""
        return self.free_curve(qa, qb) is not None

    def free_curve(self, qa: Config, qb: Config) -> np.ndarray | None:
        """The local curve qa -> qb sampled at the resolution, (K, dim), if it is valid in the
        static world; else None. A long curve is scanned coarse to fine first, so that one
        leaving the free space fails after a few checks instead of being sampled whole (a turning
        radius of 1000 m in a 12 m workspace: curves kilometres long, 51 s to join one roadmap's
        grasps); the verdict is the same, every state of the sampled curve being checked once
        either way."""
        seen: set[Config] = set()
        if self.space.steps(qa, qb, self.resolution) > LONG_CURVE_STEPS:
            for q in self.space.coarse_to_fine(qa, qb, self.resolution):
                if not self._valid(*q):
                    return None
                seen.add(q)
        curve = self.space.interpolate_batch(qa, qb, self.resolution)
        ok = all(self._valid(*q) for q in curve.tolist() if not seen or tuple(q) not in seen)
        return curve if ok else None

    def add_path(self, configs: Sequence[Sequence[float]]) -> list[int] | None:
        """Insert a path found by another planner (consecutive configurations joined by the
        space's local curves, each valid in the static world) into the graph: its new nodes, an
        edge between each consecutive pair. They become PRM milestones when the roadmap next
        grows (as a loaded graph's nodes do): nothing here waits for the PRM to connect them.
        Returns the path's node ids, or None (nothing added) when a configuration is invalid."""
        configs = [self.space.normalize(q) for q in configs]
        if not all(self.space.satisfies_bounds(q) and self._valid(*q) for q in configs):
            return None
        fresh = [q for q in dict.fromkeys(configs) if q not in self._ids]
        ids = [self._node(q) for q in configs]
        self._pending += [self._ids[q] for q in fresh]
        for a, b in zip(ids, ids[1:]):
            if a != b and b not in self._adj[a]:
                qa, qb = self._states[a], self._states[b]
                self._add_edge(a, b, self.space.distance(qa, qb), self.space.distance(qb, qa))
                if not self.space.symmetric:  # the planner checked a -> b (b -> a: when used)
                    self._static_ok[(a, b)] = True
        return ids

    def _insert(self, configs: Sequence[Config]) -> None:
        """Make `configs` PRM milestones: solve() adds every start state as a milestone (connected
        by the PRM's strategy). The goal is out of bounds, so solve returns INVALID_GOAL right
        after the starts are in, before it starts its solution thread or grows anything (a
        Python termination condition in that thread deadlocks on the GIL)."""
        if not configs:
            return
        for q in configs:
            self._pdef.addStartState(self.space.to_state(q))
        self._pdef.setGoalState(self.space.to_state(self.space.outside()))
        level = ou.getLogLevel()
        ou.setLogLevel(ou.LOG_NONE)  # "invalid goal" is the expected outcome
        try:
            self._prm.solve(ob.plannerAlwaysTerminatingCondition())
        finally:
            ou.setLogLevel(level)
            self._prm.clearQuery()
            self._pdef.clearStartStates()
            self._pdef.clearSolutionPaths()
        self._export()

    def _reinsert(self) -> None:
        """Before a loaded graph grows, its nodes become PRM milestones again; the PRM then
        reconnects them itself (its edges may differ from the cached ones, which are kept)."""
        if self._pending:
            pending, self._pending = self._pending, []
            self._insert([self._states[i] for i in pending])

    # ---------------------------------------------------------------- queries
    def edge_states(self, i: int, j: int) -> np.ndarray:
        """The local path i -> j sampled at the resolution, (K, dim), both ends included."""
        key = self.space.edge_key(i, j)
        curve = self._curves.get(key)
        if curve is None:
            curve = self._curves[key] = self.space.interpolate_batch(
                self._states[key[0]], self._states[key[1]], self.resolution)
        return curve if key == (i, j) else curve[::-1]

    def path_states(self, nodes: Sequence[int]) -> np.ndarray:
        """The trajectory along `nodes`, densely sampled (shared ends kept once)."""
        if len(nodes) == 1:
            return self.states[nodes[0]][None, :].copy()
        parts = [self.edge_states(a, b)[(1 if k else 0):] for k, (a, b) in enumerate(zip(nodes, nodes[1:]))]
        return np.concatenate(parts)

    def path_length(self, nodes: Sequence[int]) -> float:
        return sum(self._adj[a][b] for a, b in zip(nodes, nodes[1:]))

    def shortest_path(self, start: int, goals: Iterable[int],
                      edge_ok: Callable[[int, int], bool] | None = None,
                      avoid: Iterable[tuple[int, int]] = (),
                      node_ok: Callable[[int], bool] | None = None,
                      avoid_nodes: Iterable[int] = ()) -> list[int] | None:
        """Shortest node path from start to any goal whose edges pass `edge_ok(i, j)` and whose
        nodes between its ends pass `node_ok(n)` (a node that fails blocks each of its edges: an
        edge's checked states include its ends).

        Lazy: a found candidate path is checked, its inner nodes first (one configuration each),
        then, if they all pass, all of its edges; what fails is dropped for this query and the
        search runs again. Returns None when no goal is reachable.
        """
        comp = self.components
        goals = {g for g in goals if comp[g] == comp[start]}
        if not goals:
            return None
        if start in goals:
            return [start]
        h = self.space.path_bound(self.states, self.states[sorted(goals)]).tolist()
        blocked: set[tuple[int, int]] = set(avoid)  # edges known to be blocked: skipped by the search
        bad: set[int] = set(avoid_nodes) - goals - {start}  # nodes known to be blocked: never entered
        passed: set[tuple[int, int]] = set()
        free: set[int] = set()
        while True:
            path = self._astar(start, goals, h, blocked, bad)
            if path is None:
                return None
            if node_ok is not None:
                inner = [n for n in path[1:-1] if n not in free]
                failed = [n for n in inner if not node_ok(n)]
                if failed:
                    bad.update(failed)
                    continue
                free.update(inner)
            ok = True
            for a, b in zip(path, path[1:]):  # check the whole candidate: fewer searches
                key = self.space.edge_key(a, b)
                if key in passed:
                    continue
                if self._statically_ok(a, b) and (edge_ok is None or edge_ok(a, b)):
                    passed.add(key)
                else:
                    blocked.add(key)
                    ok = False
            if ok:
                return path

    def reachable(self, sources: Iterable[int], blocked: set[tuple[int, int]], reverse: bool = False,
                  bad: Iterable[int] = ()) -> set[int]:
        """Nodes reachable from any source without the blocked edges (keyed as in
        `shortest_path`), through no bad node, and, on a one-way space, only along directions
        valid in the static world; with `reverse`, the nodes from which a source is reachable."""
        sym = self.space.symmetric
        seen = set(sources)
        todo = list(seen)
        closed = set(bad) - seen
        while todo:
            u = todo.pop()
            for v in self._adj[u]:
                a, b = (v, u) if reverse else (u, v)
                if v in seen or v in closed or self.space.edge_key(a, b) in blocked:
                    continue
                if sym or self._statically_ok(a, b):
                    seen.add(v)
                    todo.append(v)
        return seen

    def _statically_ok(self, a: int, b: int) -> bool:
        """Whether the curve driven from a to b is free of the static world. PRM checked each edge
        in the direction it made it. On a one-way space (Dubins) the other direction is another
        curve: it is checked here. On a symmetric one (Reeds-Shepp) it is the same curve reversed,
        except where two curves tie for the shortest and OMPL picks another one each way: then the
        curve driven is checked here too. Once per edge."""
        key = self.space.edge_key(a, b)
        ok = self._static_ok.get(key)
        if ok is None:
            if self.space.symmetric and self.space.same_curve_both_ways(self._states[key[0]], self._states[key[1]]):
                ok = True
            else:
                ok = all(self._valid(*q) for q in self.edge_states(a, b).tolist())
            self._static_ok[key] = ok
        return ok

    def _astar(self, start: int, goals: set[int], h: list[float], blocked: set[tuple[int, int]],
               bad: Iterable[int] = ()):
        """A* from start to the nearest goal, skipping the blocked edges (named by edge_key) and
        the bad nodes. Per-node lists and the blocked edges in both directions: the search's
        innermost loop."""
        cut = set(blocked)
        if self.space.symmetric:
            cut.update((b, a) for a, b in blocked)
        adj = self._adj
        n = len(adj)
        g = [math.inf] * n
        parent = [-1] * n
        done = [False] * n
        for b in bad:  # (closed before the search starts: never entered)
            done[b] = True
        g[start] = 0.0
        heap = [(h[start], start)]
        push, pop = heapq.heappush, heapq.heappop
        while heap:
            _, u = pop(heap)
            if done[u]:
                continue
            if u in goals:
                path = [u]
                while parent[path[-1]] >= 0:
                    path.append(parent[path[-1]])
                return path[::-1]
            done[u] = True
            gu = g[u]
            for v, w in adj[u].items():
                if done[v]:
                    continue
                gv = gu + w
                if gv < g[v] and not (cut and (u, v) in cut):
                    g[v], parent[v] = gv, u
                    push(heap, (gv + h[v], v))
        return None

    # ------------------------------------------------------------ persistence
    def to_arrays(self) -> dict[str, np.ndarray]:
        """states (N, dim), edges (E, 2) with i < j, lengths (E, 2) = (i -> j, j -> i)."""
        edges = [(a, b) for a in range(len(self._adj)) for b in self._adj[a] if a < b]
        return {"states": self.states.copy(),
                "edges": np.array(edges, dtype=np.int64).reshape(-1, 2),
                "lengths": np.array([(self._adj[a][b], self._adj[b][a]) for a, b in edges],
                                    dtype=float).reshape(-1, 2)}

    @classmethod
    def from_arrays(cls, name: str, space: ConfigSpace, valid: Callable[..., bool],
                    settings: RoadmapSettings, states: np.ndarray, edges: np.ndarray,
                    lengths: np.ndarray) -> Roadmap:
        """A roadmap queried as-is from a cached graph (OMPL 2.0.1's PRM cannot be built from
        PlannerData); its nodes are re-inserted into the PRM only when it has to grow."""
        rm = cls(name, space, valid, settings)
        rm._states = [tuple(q) for q in np.asarray(states, dtype=float).tolist()]
        rm._ids = {q: i for i, q in enumerate(rm._states)}
        if len(rm._ids) != len(rm._states):
            raise ValueError("duplicate states")
        # the adjacency in one pass: each node's neighbours in the order of the edges that name
        # them, as adding the edges one by one gives (A*'s ties are broken in that order)
        n = len(rm._states)
        edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
        lengths = np.asarray(lengths, dtype=float).reshape(-1, 2)
        keep = edges[:, 0] != edges[:, 1]
        edges, lengths = edges[keep], lengths[keep]
        src, dst = edges.ravel(), edges[:, ::-1].ravel()  # (a -> b, b -> a) of each edge, in edge order
        order = np.argsort(src, kind="stable")
        ptr = np.searchsorted(src[order], np.arange(n + 1)).tolist()
        dst, length = dst[order].tolist(), lengths.ravel()[order].tolist()
        rm._adj = [dict(zip(dst[ptr[i]:ptr[i + 1]], length[ptr[i]:ptr[i + 1]])) for i in range(n)]
        rm._pending = list(range(n))
        return rm
