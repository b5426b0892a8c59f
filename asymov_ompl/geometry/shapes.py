"""coal geometry for model Shapes, by their planar footprint.

Collision checking is planar: every shape is extruded to the same z band (a box to a coal.Box of
height Z_BAND, a cylinder or a sphere to a coal.Cylinder of that height, all centred on z = 0), so
coal's 3D verdict is the verdict of the footprints' overlap in the plane.
"""
from __future__ import annotations

import math
from collections.abc import Iterable

import coal
import numpy as np

from ..scene.model import Pose, Shape, wrap_angle

Z_BAND = 1.0  # height of every extruded shape; any common value gives the same planar verdict
PRISM_HEIGHT = 1000.0  # m: a mobile base's shape as an arm sees it, centred on z = 0 (every height)


class Solids:
    """Collision geometry placed in the world: what an arm is at one configuration, as (coal
    geometry, 4x4 world transform) pairs. `key` names it for the checkers' caches (two Solids with
    one key are the same geometry at the same place)."""

    __slots__ = ("key", "items")

    def __init__(self, key, items):
        self.key, self.items = key, tuple(items)

    def __hash__(self) -> int:
        return hash(self.key)

    def __eq__(self, other) -> bool:
        return isinstance(other, Solids) and self.key == other.key

    def discs(self) -> list[tuple[float, float, float]]:
        """(x, y, r): for each geometry, the disc under the sphere about its bounding box's centre
        that holds it: its shadow on the floor, grown to a disc (what a mobile base avoids)."""
        out = []
        for geom, T in self.items:
            geom.computeLocalAABB()
            c = T[:3, :3] @ np.asarray(geom.aabb_center, dtype=float) + T[:3, 3]
            out.append((float(c[0]), float(c[1]), float(geom.aabb_radius)))
        return out


class Extruded(tuple):
    """The shapes of a mobile base (and what it carries) as a context entry: planar footprints,
    which to an arm are vertical prisms at every height (docs/scene-format.md, "Arms and mobile
    bases"). A tuple of Shapes, so that the planar checks read it as they always did."""


def coal_geometry(shape: Shape) -> coal.ShapeBase:
    """The extruded footprint of `shape` (in its own frame, not placed at `shape.at`)."""
    if shape.kind == "box":
        return coal.Box(float(shape.size[0]), float(shape.size[1]), Z_BAND)
    if shape.kind in ("cylinder", "sphere"):
        return coal.Cylinder(float(shape.radius), Z_BAND)
    raise ValueError(f"unknown shape kind {shape.kind!r}")


def shape_radius(shape: Shape) -> float:
    """Radius of the footprint's bounding disc about the shape's own centre."""
    if shape.kind == "box":
        return 0.5 * math.hypot(shape.size[0], shape.size[1])
    return float(shape.radius)


def compose(a: tuple[float, float, float], b: tuple[float, float, float]) -> tuple[float, float, float]:
    """Planar pose a * b: b given in a's frame, returned in a's parent frame."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2])


def shifted(shapes: Iterable[Shape], pose: Pose) -> tuple[Shape, ...]:
    """The shapes re-expressed in a parent frame where their own frame sits at `pose`
    (e.g. an object's shapes in the robot frame, given the grasp)."""
    out = []
    for sh in shapes:
        x, y, yaw = compose(pose.xyyaw(), sh.at.xyyaw())
        out.append(Shape(sh.kind, sh.size, sh.radius, sh.height, Pose(x, y, wrap_angle(yaw), sh.at.z)))
    return tuple(out)


class Placer:
    """Moves one coal object in the plane with preallocated buffers (numpy->coal costs ~1 us
    this way, ~3.6 us when a Transform3s is built from fresh arrays)."""

    __slots__ = ("obj", "_r", "_p")

    def __init__(self, obj: coal.CollisionObject):
        self.obj = obj
        self._r = np.eye(3)
        self._p = np.zeros(3)

    def place(self, x: float, y: float, yaw: float) -> coal.CollisionObject:
        c, s = math.cos(yaw), math.sin(yaw)
        r, p = self._r, self._p
        r[0, 0] = c; r[0, 1] = -s; r[1, 0] = s; r[1, 1] = c  # noqa: E702
        p[0] = x; p[1] = y  # noqa: E702
        self.obj.setRotation(r)
        self.obj.setTranslation(p)
        self.obj.computeAABB()  # broadphase managers read the AABB, not the transform
        return self.obj


def transform(x: float, y: float, yaw: float) -> coal.Transform3s:
    """A fresh planar Transform3s (for things placed once, like obstacles)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return coal.Transform3s(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), np.array([x, y, 0.0]))


def placed_object(shape: Shape, parent: tuple[float, float, float]) -> coal.CollisionObject:
    """A coal object for `shape` of a body whose frame is at `parent` in the world."""
    obj = coal.CollisionObject(coal_geometry(shape), transform(*compose(parent, shape.at.xyyaw())))
    obj.computeAABB()
    return obj
