"""The validator's own planar geometry: exact tests in numpy, no coal, no OMPL, no planner code.

Boxes by their corners and separating axes, boxes and discs by the closest point, discs by their
centres' distance; cylinders and spheres are discs in the plane. Touching is not colliding (EPS).
Shared by the validator and by the proofs of the benchmark instances' claims (checker/clearance.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..scene.model import Pose, Shape

EPS = 1e-9  # touching is not colliding


@dataclass(frozen=True)
class Part:
    """One footprint primitive: a box (half extents) or a disc (radius), posed in its parent."""

    kind: str  # 'box' | 'disc'
    at: tuple[float, float, float]
    half: tuple[float, float] = (0.0, 0.0)
    radius: float = 0.0

    def reach(self) -> float:
        """Farthest point from the parent's origin (bounds how far a rotation moves it)."""
        r = math.hypot(*self.half) if self.kind == "box" else self.radius
        return math.hypot(self.at[0], self.at[1]) + r


def shape_parts(shapes: tuple[Shape, ...], offset=(0.0, 0.0, 0.0)) -> list[Part]:
    out = []
    for s in shapes:
        at = tuple(compose(np.array([offset]), s.at.xyyaw())[0])
        if s.kind == "box":
            out.append(Part("box", at, half=(0.5 * s.size[0], 0.5 * s.size[1])))
        else:  # cylinders and spheres are discs in the plane
            out.append(Part("disc", at, radius=s.radius))
    return out


def wrap(a):
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def compose(q: np.ndarray, local) -> np.ndarray:
    """Poses q (N, 3) composed with one local pose (x, y, yaw)."""
    lx, ly, lyaw = local
    c, s = np.cos(q[:, 2]), np.sin(q[:, 2])
    return np.stack([q[:, 0] + c * lx - s * ly, q[:, 1] + s * lx + c * ly, q[:, 2] + lyaw], axis=1)


def overlap(a: Part, qa: np.ndarray, b: Part, qb: np.ndarray) -> np.ndarray:
    """Do the parts overlap at world poses qa (N, 3) and qb (1, 3)? Boolean (N,)."""
    if a.kind == "disc" and b.kind == "disc":
        d = np.hypot(qa[:, 0] - qb[:, 0], qa[:, 1] - qb[:, 1])
        return d < a.radius + b.radius - EPS
    if a.kind == "disc":
        return _box_disc(b, qb, a, qa)
    if b.kind == "disc":
        return _box_disc(a, qa, b, qb)
    return _box_box(a, qa, b, qb)


def _box_disc(box: Part, qb: np.ndarray, disc: Part, qd: np.ndarray) -> np.ndarray:
    dx, dy = qd[:, 0] - qb[:, 0], qd[:, 1] - qb[:, 1]
    c, s = np.cos(qb[:, 2]), np.sin(qb[:, 2])
    lx, ly = c * dx + s * dy, -s * dx + c * dy  # disc centre in the box frame
    ex = lx - np.clip(lx, -box.half[0], box.half[0])
    ey = ly - np.clip(ly, -box.half[1], box.half[1])
    return np.hypot(ex, ey) < disc.radius - EPS


def _box_box(a: Part, qa: np.ndarray, b: Part, qb: np.ndarray) -> np.ndarray:
    d = qb[:, :2] - qa[:, :2]
    ya, yb = np.broadcast_arrays(qa[:, 2], qb[:, 2])
    frames = [(np.cos(ya), np.sin(ya)), (-np.sin(ya), np.cos(ya)),
              (np.cos(yb), np.sin(yb)), (-np.sin(yb), np.cos(yb))]
    apart = np.zeros(np.broadcast_shapes(qa.shape[:1], qb.shape[:1]), dtype=bool)
    for ux, uy in frames:  # separating-axis test on the four edge normals
        ra = sum(h * np.abs(ux * vx + uy * vy) for h, (vx, vy) in zip(a.half, frames[:2]))
        rb = sum(h * np.abs(ux * vx + uy * vy) for h, (vx, vy) in zip(b.half, frames[2:]))
        apart |= np.abs(ux * d[:, 0] + uy * d[:, 1]) >= ra + rb - EPS
    return ~apart


def outside(p: Part, q: np.ndarray, ws) -> np.ndarray:
    """Does the part leave the workspace rectangle at poses q (N, 3)? Boolean (N,)."""
    if p.kind == "disc":
        xs, ys, r = q[:, :1], q[:, 1:2], p.radius
    else:
        c, s = np.cos(q[:, 2:3]), np.sin(q[:, 2:3])
        hx, hy = np.array([[1, 1, -1, -1]]) * p.half[0], np.array([[1, -1, 1, -1]]) * p.half[1]
        xs, ys, r = q[:, :1] + c * hx - s * hy, q[:, 1:2] + s * hx + c * hy, 0.0
    out = (xs - r < ws.xmin - EPS) | (xs + r > ws.xmax + EPS)
    out |= (ys - r < ws.ymin - EPS) | (ys + r > ws.ymax + EPS)
    return out.any(axis=1)


def xyyaw(p: Pose) -> np.ndarray:
    return np.array([p.x, p.y, p.yaw])


def fmt(q) -> str:
    return f"(x={q[0]:.4f}, y={q[1]:.4f}, yaw={q[2]:.4f})"
