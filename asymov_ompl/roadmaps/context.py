"""What a placed object blocks on a roadmap: its nodes and edges that touch the object at a site.

The roadmaps are built in the static world; an object placed at a site blocks some of their edges
and nodes. Each is checked lazily, only when a validation's candidate path needs it, and once per
(roadmap, object, site): later validations in any context that has the object there skip the
edges already found blocked. On a one-way space (Dubins) an edge's two directions are different
curves and are checked as two edges.

Most of what a search asks lies far from the object: on a planar roadmap each node gets, once per
(roadmap, object, site) and in one numpy pass, a lower bound b of its distance to the object (the
discs of geometry/collision.py's `clearance_bound`). A node with b > 0 is free, and so is an edge
i -> j with b_i + b_j > its length L (a point of the curve is within s of i and within L - s of j
along it): neither is interpolated nor given to coal.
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
        self._probes: dict[tuple, tuple] = {}  # per key: what `_probe` returns
        self._bounds: dict[tuple, list[float] | None] = {}  # per key: each node's clearance bound (planar)
        self.checks = 0  # checks made (each node or edge once per object and site)
        self.bounded = 0  # ... of which answered by the clearance bound
        self.time_s = 0.0

    def _probe(self, key: str, entity: str, site: str) -> tuple:
        """(edges found touching, nodes found touching, (edges, nodes) checked, the object at the
        site as the checker takes it), made once per (key, entity, site)."""
        ck = (key, entity, site)
        probe = self._probes.get(ck)
        if probe is None:
            obj = self.scene.object(self.rset.vocab.entity_of[entity])
            probe = self._probes[ck] = (self._edges.setdefault(ck, {}), self._nodes.setdefault(ck, {}),
                                        self._checked.setdefault(ck, (set(), set())),
                                        [(entity, obj.shapes, self._sites[site].pose)])
        return probe

    def _bound(self, ck: tuple, others) -> list[float] | None:
        """The nodes' clearance bounds from the object (None on a roadmap that is not planar),
        extended to the nodes a roadmap gained (node ids stay)."""
        rm = self.rset.roadmaps[ck[0]]
        b = self._bounds.get(ck)
        if b is None:
            if ck in self._bounds or not rm.space.planar:
                self._bounds[ck] = None
                return None
            b = self._bounds[ck] = []
        if len(b) < rm.num_nodes:
            b += self.rset.context_checker(ck[0]).clearance_bound(rm.states[len(b):, :2], others).tolist()
        return b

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
            b = self._bound((key, entity, site), others)
            self.checks += 1
            if b is not None and b[e[0]] + b[e[1]] > self.rset.roadmaps[key].edge_length(*e):
                self.bounded += 1
                self.time_s += time.perf_counter() - t0
                return (False, False)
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
            b = self._bound((key, entity, site), others)
            self.checks += 1
            if b is not None and b[n] > 0.0:
                self.bounded += 1
                self.time_s += time.perf_counter() - t0
                return (False, False)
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
