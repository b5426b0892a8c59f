"""Clearance analysis of a planar scene: can a disc, or a robot's footprint, get past the obstacles?

Used to prove the geometric claims of benchmark instances (tests/test_geometric_claims.py), not by
the planner. Everything is exact planar geometry in numpy (the validator's primitives: boxes by
their corners and separating axes, cylinders and spheres as discs), so nothing depends on random
sampling, coal or OMPL. The world is the scene's obstacles plus the objects standing where
`placed` says ({object name: placement name}); the workspace rectangle bounds every shape.

Two kinds of argument:

* Impossibility, conservative and resolution-complete: `disc_free_grid` marks a grid cell of side
  h "possibly free" when a disc of radius r - h*sqrt(2)/2 centred at the cell's centre is free.
  Every free centre p of a disc of radius r lies in a cell whose centre c is within h*sqrt(2)/2
  of p, and then disc(c, r - h*sqrt(2)/2) lies inside disc(p, r), so is free too: every free
  centre is in a possibly-free cell. A continuous path of the centre leaves a cell through an
  edge or a corner, into an 8-neighbour, so a free path stays in one 8-connected component of
  possibly-free cells. If no component touches both sides (`sides_connected` is False), no
  disc of radius r can go from one side to the other, and neither can any body that contains
  such a disc (a robot carrying it).
* Possibility, by a witness: `straight_witness` is a straight drive (a valid Reeds-Shepp and
  Dubins curve) sampled every 0.01 m; `path_hits` / `path_clear` check each sample exactly, with
  every part of the moving footprint optionally grown by a margin (the planner's safety margin:
  a box by `margin` on each side, a disc by `margin` in radius, as `Footprint.inflated`).
  `path_clearance` finds the largest margin at which a path stays clear.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .planar import EPS, Part, compose, outside, overlap, shape_parts
from ..grid_components import components
from ..scene.model import Scene

Placed = Mapping[str, str]  # object name -> name of the placement it stands on
WorldPart = tuple[str, Part, np.ndarray]  # (label, part, its world pose as a (1, 3) array)


# --- the world --------------------------------------------------------------------------------

def world_parts(scene: Scene, placed: Placed) -> list[WorldPart]:
    """Every static shape: the obstacles, and each object of `placed` at its placement."""
    out: list[WorldPart] = []
    for ob in scene.obstacles:
        pose = np.array([ob.pose.xyyaw()])
        out += [(ob.name, p, compose(pose, p.at)) for p in shape_parts(ob.shapes)]
    for name, where in placed.items():
        pose = np.array([scene.placement(where).pose.xyyaw()])
        out += [(name, p, compose(pose, p.at)) for p in shape_parts(scene.object(name).shapes)]
    return out


def point_distance(part: Part, pose: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Euclidean distance from points (N, 2) to a part at world pose (1, 3) or (3,): 0 inside a
    box, negative inside a disc (minus the depth), exact."""
    q = np.asarray(pose, dtype=float).reshape(3)
    dx, dy = pts[:, 0] - q[0], pts[:, 1] - q[1]
    if part.kind == "disc":
        return np.hypot(dx, dy) - part.radius
    c, s = math.cos(q[2]), math.sin(q[2])
    lx, ly = c * dx + s * dy, -s * dx + c * dy
    return np.hypot(np.maximum(np.abs(lx) - part.half[0], 0.0), np.maximum(np.abs(ly) - part.half[1], 0.0))


def _closest(part: Part, pose: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The point of a part (boundary or interior) closest to point p (2,)."""
    q = np.asarray(pose, dtype=float).reshape(3)
    d = p - q[:2]
    if part.kind == "disc":
        n = float(np.hypot(*d))
        return p.copy() if n <= part.radius else q[:2] + d * (part.radius / n)
    c, s = math.cos(q[2]), math.sin(q[2])
    lx, ly = c * d[0] + s * d[1], -s * d[0] + c * d[1]
    lx, ly = np.clip(lx, -part.half[0], part.half[0]), np.clip(ly, -part.half[1], part.half[1])
    return q[:2] + np.array([c * lx - s * ly, s * lx + c * ly])


def _corners(part: Part, pose: np.ndarray) -> np.ndarray:
    q = np.asarray(pose, dtype=float).reshape(3)
    c, s = math.cos(q[2]), math.sin(q[2])
    hx, hy = part.half
    local = np.array([[hx, hy], [hx, -hy], [-hx, hy], [-hx, -hy]])
    return q[:2] + local @ np.array([[c, s], [-s, c]])


def _part_gap(a: Part, qa: np.ndarray, b: Part, qb: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """(distance, closest point on a, closest point on b) of two disjoint parts (0 if they meet)."""
    if a.kind == "disc" or b.kind == "disc":
        flip = a.kind != "disc"
        (d_, qd), (o, qo) = ((b, qb), (a, qa)) if flip else ((a, qa), (b, qb))
        po = _closest(o, qo, np.asarray(qd, dtype=float).reshape(3)[:2])  # nearest to the disc's centre
        pd = _closest(d_, qd, po)
        pa, pb = (po, pd) if flip else (pd, po)
    else:  # two convex boxes: a closest pair always has a corner of one of them
        pairs = [(v, _closest(b, qb, v)) for v in _corners(a, qa)]
        pairs += [(_closest(a, qa, v), v) for v in _corners(b, qb)]
        pa, pb = min(pairs, key=lambda t: float(np.hypot(*(t[0] - t[1]))))
    if overlap(a, np.asarray(qa).reshape(1, 3), b, np.asarray(qb).reshape(1, 3))[0]:
        return 0.0, pa, pb
    return float(np.hypot(*(pa - pb))), pa, pb


@dataclass(frozen=True)
class Gap:
    """The free space between two named things: its width and the closest points."""

    width: float
    a: np.ndarray  # closest point on the first thing
    b: np.ndarray  # closest point on the second

    @property
    def middle(self) -> np.ndarray:
        return 0.5 * (self.a + self.b)


def gap(scene: Scene, placed: Placed, first: str | Sequence[str], second: str | Sequence[str]) -> Gap:
    """Exact distance between two things, each an obstacle or a placed object, or a list of them
    (e.g. every object on a stack)."""
    names = lambda x: {x} if isinstance(x, str) else set(x)  # noqa: E731
    world = world_parts(scene, placed)
    one = [(p, q) for n, p, q in world if n in names(first)]
    two = [(p, q) for n, p, q in world if n in names(second)]
    if not one or not two:
        raise ValueError(f"nothing named {first!r} or {second!r} in the world")
    best = min((_part_gap(a, qa, b, qb) for a, qa in one for b, qb in two), key=lambda t: t[0])
    return Gap(*best)


def x_extent(scene: Scene, names: Sequence[str] | None = None) -> tuple[float, float]:
    """(xmin, xmax) of the named obstacles (all of them by default): the band a barrier spans."""
    xs = []
    for ob in scene.obstacles:
        if names is None or ob.name in names:
            for p in shape_parts(ob.shapes):
                q = compose(np.array([ob.pose.xyyaw()]), p.at)
                if p.kind == "box":
                    xs += list(_corners(p, q)[:, 0])
                else:
                    xs += [q[0, 0] - p.radius, q[0, 0] + p.radius]
    if not xs:
        raise ValueError("no obstacle to take an extent of")
    return min(xs), max(xs)


# --- impossibility: the conservative grid ------------------------------------------------------

def disc_free_grid(scene: Scene, radius: float, placed: Placed, h: float
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(free, xs, ys): free[iy, ix] says the cell of side h centred at (xs[ix], ys[iy]) is
    possibly free for the centre of a disc of `radius` (see the module's docstring: a superset of
    the free centres). Cells tile the workspace from its lower-left corner; touching is free."""
    ws = scene.workspace
    xs = ws.xmin + h * (np.arange(math.ceil((ws.xmax - ws.xmin) / h - 1e-9)) + 0.5)
    ys = ws.ymin + h * (np.arange(math.ceil((ws.ymax - ws.ymin) / h - 1e-9)) + 0.5)
    r = radius - h * math.sqrt(2.0) / 2.0
    gx, gy = np.meshgrid(xs, ys)
    free = (gx - r >= ws.xmin - EPS) & (gx + r <= ws.xmax + EPS)
    free &= (gy - r >= ws.ymin - EPS) & (gy + r <= ws.ymax + EPS)
    pts = np.stack([gx.ravel(), gy.ravel()], axis=1)
    for _, part, pose in world_parts(scene, placed):
        free &= (point_distance(part, pose, pts) >= r - EPS).reshape(free.shape)
    return free, xs, ys


def sides_connected(free: np.ndarray, xs: np.ndarray, ys: np.ndarray, x_left: float, x_right: float,
                    labels: np.ndarray | None = None) -> bool:
    """Does a component of possibly-free cells hold both a cell reaching x < x_left and one
    reaching x > x_right? (A cell "reaches" a side when any of its points is there, so a centre
    on a side is always in a cell that counts for it.) False proves no disc centre can go from
    one side to the other; True proves nothing (the grid over-approximates the free space)."""
    if labels is None:
        labels = components(free)
    h = float(xs[1] - xs[0]) if len(xs) > 1 else 0.0
    left = labels[:, xs - h / 2 < x_left]
    right = labels[:, xs + h / 2 > x_right]
    common = np.intersect1d(left[left >= 0], right[right >= 0])
    return bool(len(common))


# --- possibility: witness trajectories, checked exactly ------------------------------------------

def composition_parts(scene: Scene, robot: str, carried: str | None = None) -> list[tuple[str, Part]]:
    """(label, part) of a robot's footprint and of the object it carries at its grasp (radial:
    the object's frame `reach` ahead of the reference point), in the robot frame."""
    r = scene.robot(robot)
    out = [(f"{robot} body", p) for p in shape_parts(r.footprint)]
    if carried is not None:
        reach = scene.grasp(robot, carried).reach
        out += [(f"{carried} carried", p) for p in shape_parts(scene.object(carried).shapes, (reach, 0.0, 0.0))]
    return out


def grown(parts: Sequence[tuple[str, Part]], margin: float) -> list[tuple[str, Part]]:
    """Every part grown by `margin`: a box by margin on each side, a disc by margin in radius."""
    return [(label, Part(p.kind, p.at, half=(p.half[0] + margin, p.half[1] + margin) if p.kind == "box"
                          else p.half, radius=p.radius + margin if p.kind == "disc" else p.radius))
            for label, p in parts]


def _x_span(parts: Sequence[tuple[str, Part]]) -> tuple[float, float]:
    """(rearmost, foremost) x of the parts in the robot frame (yaw 0)."""
    lo, hi = math.inf, -math.inf
    for _, p in parts:
        if p.kind == "box":
            xs = _corners(p, np.array(p.at))[:, 0]
            lo, hi = min(lo, xs.min()), max(hi, xs.max())
        else:
            lo, hi = min(lo, p.at[0] - p.radius), max(hi, p.at[0] + p.radius)
    return lo, hi


def straight_witness(parts: Sequence[tuple[str, Part]], y: float, x_left: float, x_right: float,
                     step: float = 0.01) -> np.ndarray:
    """A straight forward drive at heading 0 along the line y, from where every part lies at
    x < x_left to where every part lies at x > x_right, as states (x, y, yaw) `step` apart
    (every point of a body moves exactly `step` between states)."""
    rear, front = _x_span(parts)
    x0, x1 = x_left - front - step, x_right - rear + step
    n = math.ceil((x1 - x0) / step)
    xs = x0 + (x1 - x0) * np.arange(n + 1) / n
    return np.stack([xs, np.full_like(xs, y), np.zeros_like(xs)], axis=1)


def path_hits(scene: Scene, parts: Sequence[tuple[str, Part]], path: np.ndarray, placed: Placed,
              margin: float = 0.0) -> list[str]:
    """What the moving parts (grown by `margin`) hit at some state of `path`, exactly:
    "<part> x <thing> at (x, y, yaw)" for the first state of each pair; [] when clear.
    A carried object is checked against every placed object (stricter than the collision rule's
    exemption for the stack it is taken from or put on)."""
    path = np.asarray(path, dtype=float)
    hits = []
    world = world_parts(scene, placed)
    for label, part in grown(parts, margin):
        w = compose(path, part.at)
        masks = [("the workspace border", outside(part, w, scene.workspace))]
        masks += [(name, overlap(part, w, p, q)) for name, p, q in world]
        for other, mask in masks:
            if mask.any():
                k = int(np.argmax(mask))
                hits.append(f"{label} x {other} at ({path[k, 0]:.3f}, {path[k, 1]:.3f}, {path[k, 2]:.3f})")
    return hits


def path_clear(scene: Scene, parts: Sequence[tuple[str, Part]], path: np.ndarray, placed: Placed,
               margin: float = 0.0) -> bool:
    """Is every state of `path` collision-free with the parts grown by `margin`?"""
    return not path_hits(scene, parts, path, placed, margin)


def path_clearance(scene: Scene, parts: Sequence[tuple[str, Part]], path: np.ndarray, placed: Placed,
                   tol: float = 1e-4) -> float:
    """The largest margin (to `tol`, from below) at which `path` stays clear; -1 if it is not
    clear at all. For boxes grown as boxes this is a lower bound on the true clearance, exact
    when the closest approach is face-to-face or involves a disc."""
    if not path_clear(scene, parts, path, placed):
        return -1.0
    lo, hi = 0.0, 1.0
    while path_clear(scene, parts, path, placed, hi):
        lo, hi = hi, 2 * hi
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if path_clear(scene, parts, path, placed, mid) else (lo, mid)
    return lo
