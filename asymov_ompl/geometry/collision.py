"""Planar collision checks with coal: a moving footprint against static obstacles (the roadmaps'
validity checker) and against movable things placed in the current context (lazy edge checks).
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence

import coal
import numpy as np

from .shapes import (Z_BAND, Placer, Solids, coal_geometry, compose, placed_object, shape_radius,
                                         shifted, transform)
from ..scene.model import Obstacle, Pose, Shape, Workspace


class Footprint:
    """Named parts of a moving body, shapes in the body frame: {"body": ...} for a robot alone,
    {"body": ..., "held": ...} for a robot carrying an object, so hits can be told apart."""

    def __init__(self, parts: Mapping[str, Iterable[Shape]]):
        self.parts: dict[str, tuple[Shape, ...]] = {name: tuple(shapes) for name, shapes in parts.items()}
        if not any(self.parts.values()):
            raise ValueError("a footprint needs at least one shape")

    @classmethod
    def holding(cls, body: Iterable[Shape], held: Iterable[Shape], grasp: Pose) -> Footprint:
        """A robot carrying an object whose frame sits at `grasp` in the robot frame
        (radial grasp: Pose(reach, 0))."""
        return cls({"body": body, "held": shifted(held, grasp)})

    def shapes(self) -> list[tuple[str, Shape]]:
        return [(name, sh) for name, shapes in self.parts.items() for sh in shapes]

    def bounding_radius(self) -> float:
        """Radius of a disc about the body origin that holds every part."""
        return max(sh.bounding_radius() for _, sh in self.shapes())

    def inflated(self, margin: float) -> Footprint:
        """Every shape grown by `margin` on all sides (a box by 2*margin per side length, a disc
        by margin in radius): it contains everything within `margin` of the footprint."""
        if margin <= 0:
            return self
        grow = {}
        for name, shapes in self.parts.items():
            grow[name] = [Shape(sh.kind, (sh.size[0] + 2 * margin, sh.size[1] + 2 * margin, sh.size[2]),
                                sh.radius + margin if sh.kind != "box" else sh.radius, sh.height, sh.at)
                          for sh in shapes]
        return Footprint(grow)

    def signature(self) -> dict:
        """What shapes a roadmap of this body (for cache keys)."""
        return {"parts": self.parts}


def border_walls(ws: Workspace) -> list[coal.CollisionObject]:
    """Four boxes just outside the workspace, thick enough that no footprint whose reference
    point is inside the bounds can reach past them."""
    w, h = ws.xmax - ws.xmin, ws.ymax - ws.ymin
    t = max(w, h, 1.0)
    cx, cy = 0.5 * (ws.xmin + ws.xmax), 0.5 * (ws.ymin + ws.ymax)
    walls = [((t, h + 2 * t), (ws.xmin - t / 2, cy)), ((t, h + 2 * t), (ws.xmax + t / 2, cy)),
             ((w + 2 * t, t), (cx, ws.ymin - t / 2)), ((w + 2 * t, t), (cx, ws.ymax + t / 2))]
    return [placed_object(Shape("box", (sx, sy, 1.0)), (x, y, 0.0)) for (sx, sy), (x, y) in walls]


class StaticChecker:
    """Validity of a footprint configuration against static obstacles and the border.

    The fast path of the PRM (called once per sampled state and per edge step). A clearance grid
    answers first: when every shape's bounding disc lies where the distance to the static world
    exceeds its radius, the configuration is free (most of an open scene). Elsewhere coal
    decides, with a DynamicAABBTree broadphase over the static world and one object per shape.
    """

    def __init__(self, workspace: Workspace, obstacles: Sequence[Obstacle], footprint: Footprint,
                 cell: float = 0.05):
        self._world = [placed_object(sh, o.pose.xyyaw()) for o in obstacles for sh in o.shapes]
        self._world += border_walls(workspace)
        self._mgr = coal.DynamicAABBTreeCollisionManager()
        for obj in self._world:
            self._mgr.registerObject(obj)  # registerObjects() rejects Python lists
        self._mgr.setup()
        self._parts = [(sh.at.x, sh.at.y, sh.at.yaw, Placer(coal.CollisionObject(coal_geometry(sh))))
                       for _, sh in footprint.shapes()]
        self._cb = coal.CollisionCallBackDefault()
        # clearance grid: per cell, a lower bound of the distance from any of its points to the
        # static world (the centre's clearance minus the half diagonal), flat, row = x index
        ws = workspace
        cell = max(cell, math.sqrt((ws.xmax - ws.xmin) * (ws.ymax - ws.ymin) / 1e6))  # <= 1M cells
        self._x0, self._y0, self._inv = ws.xmin, ws.ymin, 1.0 / cell
        self._nx = max(1, math.ceil((ws.xmax - ws.xmin) / cell))
        self._ny = max(1, math.ceil((ws.ymax - ws.ymin) / cell))
        gx, gy = np.meshgrid(ws.xmin + cell * (np.arange(self._nx) + 0.5),
                             ws.ymin + cell * (np.arange(self._ny) + 0.5), indexing="ij")
        self._clear = (clearance(gx, gy, workspace, obstacles) - cell * math.sqrt(0.5) - 1e-9).ravel().tolist()
        self._discs = [(sh.at.x, sh.at.y, shape_radius(sh)) for _, sh in footprint.shapes()]

    def is_valid(self, x: float, y: float, yaw: float) -> bool:
        c, s = math.cos(yaw), math.sin(yaw)
        x0, y0, inv, nx, ny, clear = self._x0, self._y0, self._inv, self._nx, self._ny, self._clear
        for ax, ay, r in self._discs:
            i, j = int((x + c * ax - s * ay - x0) * inv), int((y + s * ax + c * ay - y0) * inv)
            if not (0 <= i < nx and 0 <= j < ny and clear[i * ny + j] > r):
                break
        else:
            return True
        cb, mgr = self._cb, self._mgr
        for ax, ay, ayaw, placer in self._parts:
            obj = placer.place(x + c * ax - s * ay, y + s * ax + c * ay, yaw + ayaw)
            cb.data.clear()
            mgr.collide(obj, cb)
            if cb.data.result.isCollision():
                return False
        return True

    def all_valid(self, configs: np.ndarray) -> bool:
        return all(self.is_valid(x, y, yaw) for x, y, yaw in np.asarray(configs, dtype=float).tolist())


def clearance(x: np.ndarray, y: np.ndarray, workspace: Workspace, obstacles: Sequence[Obstacle]) -> np.ndarray:
    """Exact planar distance from points to the border and the obstacles' footprints (0 inside)."""
    ws = workspace
    d = np.minimum(np.minimum(x - ws.xmin, ws.xmax - x), np.minimum(y - ws.ymin, ws.ymax - y))
    return np.maximum(obstacle_distance(x, y, obstacles, d), 0.0)


def obstacle_distance(x: np.ndarray, y: np.ndarray, obstacles: Sequence[Obstacle],
                      d: np.ndarray | None = None) -> np.ndarray:
    """Exact planar distance from points to the obstacles' footprints (0 inside; inf without
    obstacles), or its minimum with `d`."""
    d = np.full(np.shape(x), np.inf) if d is None else d
    for o in obstacles:
        for sh in o.shapes:
            cx, cy, yaw = compose(o.pose.xyyaw(), sh.at.xyyaw())
            if sh.kind == "box":
                c, s = math.cos(yaw), math.sin(yaw)
                u, v = c * (x - cx) + s * (y - cy), -s * (x - cx) + c * (y - cy)
                di = np.hypot(np.maximum(np.abs(u) - 0.5 * sh.size[0], 0.0),
                              np.maximum(np.abs(v) - 0.5 * sh.size[1], 0.0))
            else:
                di = np.maximum(np.hypot(x - cx, y - cy) - sh.radius, 0.0)
            d = np.minimum(d, di)
    return d


class ContextChecker:
    """Which parts of a footprint touch which movable things (objects, other robots) along a set
    of configurations. Bounding discs reject far-away pairs in numpy before any coal call; the
    coal geometry of a context is built once and reused while the same context is asked again."""

    def __init__(self, footprint: Footprint):
        shapes = footprint.shapes()
        self._part = [name for name, _ in shapes]
        self._geom = [coal_geometry(sh) for _, sh in shapes]
        self._local = [sh.at.xyyaw() for _, sh in shapes]
        self._radius = [shape_radius(sh) for _, sh in shapes]
        self._reach = footprint.bounding_radius()
        self._tf = coal.Transform3s()
        self._r, self._p = np.eye(3), np.zeros(3)
        self._req, self._res = coal.CollisionRequest(), coal.CollisionResult()
        self._contexts: dict[tuple, tuple] = {}

    def part_hits(self, configs: np.ndarray,
                  others: Sequence[tuple[str, Sequence[Shape], Pose]]) -> dict[str, set[str]]:
        """{part: names of the others it touches at any of the configs}, every part present."""
        return self._scan(configs, others, first_only=False)

    def any_hit(self, configs: np.ndarray, others: Sequence[tuple[str, Sequence[Shape], Pose]]) -> bool:
        """True as soon as one part touches one of the others (a lazy edge check)."""
        return any(self._scan(configs, others, first_only=True).values())

    def pair_table(self, others: Sequence[tuple[str, Sequence[Shape], Pose]]) -> list[tuple]:
        """Every part with the shapes of the others, for checking one configuration at a time in
        plain Python (numpy's overhead dominates for one): per part (its index, name, offset x, y,
        yaw, and per shape of another: its disc centre x, y, (part radius + disc radius) squared,
        the other's name, its coal geometry and transform); `touches` then asks coal about a pair."""
        names, geoms, tfs, centres, radii, _ = self._context(others)
        return [(k, self._part[k], ax, ay, ayaw,
                 [(float(centres[m, 0]), float(centres[m, 1]), (self._radius[k] + float(radii[m])) ** 2,
                   names[m], geoms[m], tfs[m]) for m in range(len(names))])
                for k, (ax, ay, ayaw) in enumerate(self._local)]

    def clearance_bound(self, xy: np.ndarray, others: Sequence[tuple[str, Sequence[Shape], Pose]]) -> np.ndarray:
        """Per reference point (N, 2): a lower bound of the distance between the footprint there
        (at any heading) and the others, from the disc about the reference point that holds every
        part and the disc about each shape of the others; > 0: they cannot touch. A point that
        moves at most L from where the bound is b can touch nothing within b - L (the edge test
        of roadmaps/context.py)."""
        _, _, _, centres, radii, _ = self._context(others)
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        if not len(radii):
            return np.full(len(xy), np.inf)
        d = np.hypot(xy[:, None, 0] - centres[None, :, 0], xy[:, None, 1] - centres[None, :, 1])
        return (d - radii[None, :]).min(axis=1) - self._reach

    def touches(self, k: int, x: float, y: float, yaw: float, geom, tf) -> bool:
        """Whether part k, its reference at (x, y, yaw), touches `geom` at `tf` (a pair_table entry)."""
        return self._collide(k, x, y, yaw, geom, tf)

    def _context(self, others) -> tuple:
        """names, coal geometries, transforms, disc centres (M, 2) and radii (M,) of the others, and
        the same discs as a list of ((x, y), radius) for plain-Python loops."""
        try:
            key = tuple((name, shapes if isinstance(shapes, Solids) else tuple(shapes), pose) for name, shapes, pose in others)
            ctx = self._contexts.get(key)
        except TypeError:  # unhashable shapes: build without caching
            key, ctx = None, None
        if ctx is None:
            names, geoms, tfs, centres, radii = [], [], [], [], []
            for name, shapes, pose in others:
                if isinstance(shapes, Solids):  # an arm: each geometry by the disc under its bounding sphere
                    for x, y, r in shapes.discs():
                        names.append(name)
                        geoms.append(coal.Cylinder(r, Z_BAND))
                        tfs.append(transform(x, y, 0.0))
                        centres.append((x, y))
                        radii.append(r)
                    continue
                for sh in shapes:
                    x, y, yaw = compose(pose.xyyaw(), sh.at.xyyaw())
                    names.append(name)
                    geoms.append(coal_geometry(sh))
                    tfs.append(transform(x, y, yaw))
                    centres.append((x, y))
                    radii.append(shape_radius(sh))
            ctx = (names, geoms, tfs, np.array(centres, dtype=float).reshape(-1, 2), np.array(radii, dtype=float),
                   [((float(x), float(y)), float(r)) for (x, y), r in zip(centres, radii)])
            if key is not None:
                if len(self._contexts) >= 256:
                    self._contexts.clear()
                self._contexts[key] = ctx
        return ctx

    def _scan(self, configs, others, first_only: bool) -> dict[str, set[str]]:
        hits: dict[str, set[str]] = {name: set() for name in self._part}
        q = np.asarray(configs, dtype=float).reshape(-1, 3)
        if not len(q) or not others:
            return hits
        context = self._context(others)
        if len(q) <= 2:  # one node, or a node and a goal: numpy's overhead would dominate
            return self._scan_few(q.tolist(), context, hits, first_only)
        names, geoms, tfs, centres, radii, _ = context
        # whole-set rejection: the others' discs against the configs' bounding box, grown by the reach
        lo, hi = q.min(axis=0)[:2] - self._reach, q.max(axis=0)[:2] + self._reach
        near_box = (np.abs(centres - 0.5 * (lo + hi)) < 0.5 * (hi - lo) + radii[:, None]).all(axis=1).nonzero()[0]
        if not len(near_box):
            return hits
        c, s = np.cos(q[:, 2]), np.sin(q[:, 2])
        cm, rm = centres[near_box], radii[near_box]
        for k, (ax, ay, ayaw) in enumerate(self._local):
            part = self._part[k]
            wx, wy = q[:, 0] + c * ax - s * ay, q[:, 1] + s * ax + c * ay  # (N,)
            d2 = (wx[:, None] - cm[None, :, 0]) ** 2 + (wy[:, None] - cm[None, :, 1]) ** 2
            near = d2 < (self._radius[k] + rm[None, :]) ** 2  # (N, M')
            for col in near.any(axis=0).nonzero()[0].tolist():
                m = int(near_box[col])
                if names[m] in hits[part]:
                    continue
                for n in near[:, col].nonzero()[0].tolist():
                    if self._collide(k, wx[n], wy[n], q[n, 2] + ayaw, geoms[m], tfs[m]):
                        hits[part].add(names[m])
                        if first_only:
                            return hits
                        break
        return hits

    def _scan_few(self, configs: list, context: tuple, hits: dict[str, set[str]],
                  first_only: bool) -> dict[str, set[str]]:
        """`_scan` for a handful of configurations, in plain Python: the same discs first, then coal."""
        names, geoms, tfs, _, _, discs = context
        for x, y, yaw in configs:
            c, s = math.cos(yaw), math.sin(yaw)
            for k, (ax, ay, ayaw) in enumerate(self._local):
                part, rk = self._part[k], self._radius[k]
                wx, wy = x + c * ax - s * ay, y + s * ax + c * ay
                for m, ((mx, my), rad) in enumerate(discs):
                    if (wx - mx) ** 2 + (wy - my) ** 2 < (rk + rad) ** 2 and names[m] not in hits[part] \
                            and self._collide(k, wx, wy, yaw + ayaw, geoms[m], tfs[m]):
                        hits[part].add(names[m])
                        if first_only:
                            return hits
        return hits

    def _collide(self, k: int, x: float, y: float, yaw: float, geom, tf) -> bool:
        cy, sy = math.cos(yaw), math.sin(yaw)
        r, p = self._r, self._p
        r[0, 0] = cy; r[0, 1] = -sy; r[1, 0] = sy; r[1, 1] = cy  # noqa: E702
        p[0] = x; p[1] = y  # noqa: E702
        self._tf.setRotation(r)
        self._tf.setTranslation(p)
        self._res.clear()
        return coal.collide(self._geom[k], self._tf, geom, tf, self._req, self._res) > 0
