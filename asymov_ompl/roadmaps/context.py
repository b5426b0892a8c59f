"""What a placed object blocks on a roadmap: its nodes and edges that touch the object at a site.

The roadmaps are built in the static world; an object placed at a site blocks some of their edges
and nodes. Each is checked lazily, only when a validation's candidate path needs it, and once per
(roadmap, object, site): later validations in any context that has the object there skip the
edges already found blocked. On a one-way space (Dubins) an edge's two directions are different
curves and are checked as two edges.
"""
from __future__ import annotations

import time

from ..scene.model import Scene
from .roadmap_set import RoadmapSet


class ObjectContacts:
    """The lazily checked contacts of roadmap nodes and edges with objects at their sites."""

    def __init__(self, rset: RoadmapSet, scene: Scene):
        self.rset, self.scene = rset, scene
        self._sites = {p.name: p for p in scene.placements}
        # (key, entity, site) -> {edge: (body_hit, held_hit)} and {node: (body_hit, held_hit)}
        self._edges: dict[tuple, dict[tuple[int, int], tuple[bool, bool]]] = {}
        self._nodes: dict[tuple, dict[int, tuple[bool, bool]]] = {}
        self._checked: dict[tuple, tuple[set, set]] = {}  # edges, nodes already checked per key
        self.checks = 0  # precise (coal) checks made
        self.time_s = 0.0

    def _probe(self, key: str, entity: str, site: str):
        ck = (key, entity, site)
        obj = self.scene.object(self.rset.vocab.entity_of[entity])
        return (self._edges.setdefault(ck, {}), self._nodes.setdefault(ck, {}),
                self._checked.setdefault(ck, (set(), set())), [(entity, obj.shapes, self._sites[site].pose)])

    def edge_key(self, key: str, i: int, j: int) -> tuple[int, int]:
        """How an edge is named: (low, high) on a two-way space, (from, to) on a one-way one."""
        return self.rset.roadmaps[key].space.edge_key(i, j)

    def edge_hit(self, key: str, entity: str, site: str, i: int, j: int) -> tuple[bool, bool]:
        """(body, held) contact of the edge i -> j with the object at the site, checked once."""
        e = self.edge_key(key, i, j)
        edges, _, (seen_e, _), others = self._probe(key, entity, site)
        if e not in seen_e:
            t0 = time.perf_counter()
            seen_e.add(e)
            self.checks += 1
            hits = self.rset.context_checker(key).part_hits(self.rset.roadmaps[key].edge_states(*e), others)
            res = (bool(hits.get("body")), bool(hits.get("held")))
            if any(res):
                edges[e] = res
            self.time_s += time.perf_counter() - t0
        return edges.get(e, (False, False))

    def node_hit(self, key: str, entity: str, site: str, n: int) -> tuple[bool, bool]:
        """(body, held) contact of one node with the object at the site, checked once."""
        _, nodes, (_, seen_n), others = self._probe(key, entity, site)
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
        """The edges found so far to touch the object at the site (no new checks), named by `edge_key`."""
        return self._edges.get((key, entity, site), {})

    def known_nodes(self, key: str, entity: str, site: str) -> dict[int, tuple[bool, bool]]:
        """The nodes found so far to touch the object at the site (no new checks)."""
        return self._nodes.get((key, entity, site), {})
