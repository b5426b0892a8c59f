"""Roadmap connectivity in a context: which nodes and edges a placed object blocks, and which
roadmap components remain (the paper's "(CONNECTED robot p1 p2) with object2 on position3").

The roadmaps are built in the static world; an object placed at a site blocks some of their edges.
What it blocks is computed once per (roadmap, object, site) and per edge, so the components of a
roadmap in any context are a union-find over the edges that no object of the context blocks.
"""
from __future__ import annotations

import time

import numpy as np

from ..scene.model import Scene
from .roadmap_set import RoadmapSet


class ContextConnectivity:
    def __init__(self, rset: RoadmapSet, scene: Scene):
        self.rset, self.scene = rset, scene
        self._sites = {p.name: p for p in scene.placements}
        # (key, entity, site) -> {edge: (body_hit, held_hit)} and {node: (body_hit, held_hit)}
        self._edges: dict[tuple, dict[tuple[int, int], tuple[bool, bool]]] = {}
        self._nodes: dict[tuple, dict[int, tuple[bool, bool]]] = {}
        self._comps: dict[tuple, np.ndarray] = {}
        self._checked: dict[tuple, tuple[set, set]] = {}  # edges, nodes already checked per key
        self._edges_of: dict[str, tuple] = {}  # key -> ((nodes, edges), pairs, lengths)
        self.checks = 0  # precise (coal) checks made
        self.time_s = 0.0

    def _object(self, entity: str):
        return self.scene.object(self.rset.vocab.entity_of[entity])

    def _edge_list(self, key: str) -> tuple[np.ndarray, np.ndarray]:
        rm = self.rset.roadmaps[key]
        cached = self._edges_of.get(key)
        if cached is not None and cached[0] == (rm.num_nodes, rm.num_edges):
            return cached[1], cached[2]
        pairs, lengths = [], []
        for i in range(rm.num_nodes):
            for j, w in rm.neighbors(i).items():
                if i < j:
                    pairs.append((i, j))
                    lengths.append(max(w, rm.neighbors(j)[i]))
        out = np.array(pairs, dtype=np.int64).reshape(-1, 2), np.array(lengths, dtype=float)
        self._edges_of[key] = ((rm.num_nodes, rm.num_edges), *out)
        return out

    def blocked(self, key: str, entity: str, site: str) -> tuple[dict, dict]:
        """Edges and nodes of roadmap `key` that object `entity` placed at `site` touches:
        {edge: (body, held)}, {node: (body, held)}, only entries that are touched."""
        t0 = time.perf_counter()
        try:
            return self._blocked(key, entity, site)
        finally:
            self.time_s += time.perf_counter() - t0

    def _blocked(self, key: str, entity: str, site: str) -> tuple[dict, dict]:
        ck = (key, entity, site)
        edges = self._edges.setdefault(ck, {})
        nodes = self._nodes.setdefault(ck, {})
        rm = self.rset.roadmaps[key]
        obj = self._object(entity)
        pose = self._sites[site].pose
        others = [(entity, obj.shapes, pose)]
        reach = self.rset.checked[key].bounding_radius() + obj.radius()
        checker = self.rset.context_checker(key)
        seen_e, seen_n = self._checked.setdefault(ck, (set(), set()))
        # nodes: only those near the object can touch it
        states = rm.states
        near = np.flatnonzero(np.hypot(states[:, 0] - pose.x, states[:, 1] - pose.y) <= reach)
        for n in near.tolist():
            if n in seen_n:
                continue
            seen_n.add(n)
            self.checks += 1
            hits = checker.part_hits(states[n:n + 1], others)
            res = (bool(hits.get("body")), bool(hits.get("held")))
            if any(res):
                nodes[n] = res
        # edges: every point of a local path of length L lies in the ellipse |p-a| + |p-b| <= L
        pairs, lengths = self._edge_list(key)
        if len(pairs):
            a, b = states[pairs[:, 0], :2], states[pairs[:, 1], :2]
            c = np.array([pose.x, pose.y])
            cand = np.linalg.norm(a - c, axis=1) + np.linalg.norm(b - c, axis=1) <= lengths + 2 * reach
            for i, j in pairs[cand].tolist():
                if (i, j) in seen_e:
                    continue
                seen_e.add((i, j))
                self.checks += 1
                hits = checker.part_hits(rm.edge_states(i, j), others)
                res = (bool(hits.get("body")), bool(hits.get("held")))
                if any(res):
                    edges[(i, j)] = res
        return edges, nodes

    def _probe(self, key: str, entity: str, site: str):
        ck = (key, entity, site)
        obj = self._object(entity)
        return (ck, self._edges.setdefault(ck, {}), self._nodes.setdefault(ck, {}),
                self._checked.setdefault(ck, (set(), set())), [(entity, obj.shapes, self._sites[site].pose)])

    def edge_hit(self, key: str, entity: str, site: str, i: int, j: int) -> tuple[bool, bool]:
        """(body, held) contact of one edge (i < j) with the object at the site, checked once."""
        ck, edges, _, (seen_e, _), others = self._probe(key, entity, site)
        if (i, j) not in seen_e:
            t0 = time.perf_counter()
            seen_e.add((i, j))
            self.checks += 1
            hits = self.rset.context_checker(key).part_hits(self.rset.roadmaps[key].edge_states(i, j), others)
            res = (bool(hits.get("body")), bool(hits.get("held")))
            if any(res):
                edges[(i, j)] = res
            self.time_s += time.perf_counter() - t0
        return edges.get((i, j), (False, False))

    def node_hit(self, key: str, entity: str, site: str, n: int) -> tuple[bool, bool]:
        """(body, held) contact of one node with the object at the site, checked once."""
        ck, _, nodes, (_, seen_n), others = self._probe(key, entity, site)
        if n not in seen_n:
            t0 = time.perf_counter()
            seen_n.add(n)
            self.checks += 1
            rm = self.rset.roadmaps[key]
            hits = self.rset.context_checker(key).part_hits(rm.states[n:n + 1], others)
            res = (bool(hits.get("body")), bool(hits.get("held")))
            if any(res):
                nodes[n] = res
            self.time_s += time.perf_counter() - t0
        return nodes.get(n, (False, False))

    def known_edges(self, key: str, entity: str, site: str) -> dict[tuple[int, int], tuple[bool, bool]]:
        """The edges found so far to touch the object at the site (no new checks)."""
        return self._edges.get((key, entity, site), {})

    def components(self, key: str, blockers: tuple[tuple[str, str, bool], ...]) -> np.ndarray:
        """Component label of each node (-1: node blocked) with the given objects placed;
        blockers = ((entity, site, held_counts), ...): held_counts False when the carried object
        is held above that one (the collision rule)."""
        ck = (key, self.rset.version, blockers)
        comp = self._comps.get(ck)
        if comp is not None:
            return comp
        rm = self.rset.roadmaps[key]
        bad_edges, bad_nodes = set(), set()
        for entity, site, held in blockers:
            edges, nodes = self.blocked(key, entity, site)
            bad_edges |= {e for e, (b, h) in edges.items() if b or (h and held)}
            bad_nodes |= {n for n, (b, h) in nodes.items() if b or (h and held)}
        parent = list(range(rm.num_nodes))

        def find(x):
            while parent[x] != x:
                parent[x] = parent[parent[x]]
                x = parent[x]
            return x

        pairs, _ = self._edge_list(key)
        for i, j in pairs.tolist():
            if (i, j) in bad_edges or i in bad_nodes or j in bad_nodes:
                continue
            ri, rj = find(i), find(j)
            if ri != rj:
                parent[ri] = rj
        comp = np.array([find(i) for i in range(rm.num_nodes)], dtype=np.int64)
        if bad_nodes:
            comp[list(bad_nodes)] = -1
        self._comps[ck] = comp
        return comp

    def connected(self, key: str, start: str, goal: str, blockers: tuple[tuple[str, str, bool], ...]) -> bool:
        """Whether some free node of position `start` and some of `goal` share a component."""
        comp = self.components(key, blockers)
        a = {int(comp[n]) for n in self.rset.position_nodes(start)} - {-1}
        b = {int(comp[n]) for n in self.rset.position_nodes(goal)} - {-1}
        return bool(a & b)
