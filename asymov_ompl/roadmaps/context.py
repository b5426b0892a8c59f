"""Roadmap connectivity in a context: which nodes and edges a placed object blocks, and which
roadmap components remain (the paper's "(CONNECTED robot p1 p2) with object2 on position3").

The roadmaps are built in the static world; an object placed at a site blocks some of their edges.
What it blocks is computed once per (roadmap, object, site) and per edge, so the components of a
roadmap in any context are a union-find over the edges that no object of the context blocks.
"""
from __future__ import annotations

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

    def _object(self, entity: str):
        return self.scene.object(self.rset.vocab.entity_of[entity])

    def _edge_list(self, key: str) -> tuple[np.ndarray, np.ndarray]:
        rm = self.rset.roadmaps[key]
        pairs, lengths = [], []
        for i in range(rm.num_nodes):
            for j, w in rm.neighbors(i).items():
                if i < j:
                    pairs.append((i, j))
                    lengths.append(max(w, rm.neighbors(j)[i]))
        return np.array(pairs, dtype=np.int64).reshape(-1, 2), np.array(lengths, dtype=float)

    def blocked(self, key: str, entity: str, site: str) -> tuple[dict, dict]:
        """Edges and nodes of roadmap `key` that object `entity` placed at `site` touches:
        {edge: (body, held)}, {node: (body, held)}, only entries that are touched."""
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
                hits = checker.part_hits(rm.edge_states(i, j), others)
                res = (bool(hits.get("body")), bool(hits.get("held")))
                if any(res):
                    edges[(i, j)] = res
        return edges, nodes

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
