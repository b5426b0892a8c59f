"""Proofs that an object separates two sets of configurations of a moving body (no sampling).

The conservative grid argument: a cell of side h is "possibly free" for the centre of a disc of
radius r when a disc of radius r - h*sqrt(2)/2 at the cell's centre is clear of the obstacles and
inside the workspace. Every free centre lies in a possibly-free cell, and a continuous path of the
centre only steps between 8-neighbouring cells, so a free path stays inside one 8-connected
component of possibly-free cells. A body that contains such a disc (a robot whose box holds it, a
robot carrying a disk) can therefore not move between configurations whose discs lie in different
components: different components are a proof, a shared one proves nothing.

The search uses it to tell the task planner only what is proven (oracle/knowledge.py); the test
suite uses the same argument for the benchmark instances' claims (checker/clearance.py, with
the validator's geometry).
"""
from __future__ import annotations

import functools
import math
from collections.abc import Iterable, Sequence

import numpy as np

from ..scene.model import Obstacle, Pose, Shape, Workspace
from .collision import clearance, obstacle_distance
from ..grid_components import components

MAX_CELLS = 400_000  # the grid is coarsened beyond this many cells (a weaker, still sound, proof)


def inscribed_disc(shapes: Iterable[Shape]) -> tuple[float, float, float]:
    """(radius, x, y) of the largest disc inside one of the shapes, in their parent's frame: a
    cylinder or sphere is its own disc, a box holds one of half its smaller side at its centre."""
    best = (0.0, 0.0, 0.0)
    for sh in shapes:
        r = 0.5 * min(sh.size[0], sh.size[1]) if sh.kind == "box" else sh.radius
        if r > best[0]:
            best = (r, sh.at.x, sh.at.y)
    return best


def disc_centres(configs: np.ndarray, disc: tuple[float, float, float]) -> np.ndarray:
    """World centres (N, 2) of a body-frame disc for configurations (N, 3) = (x, y, yaw)."""
    _, dx, dy = disc
    c, s = np.cos(configs[:, 2]), np.sin(configs[:, 2])
    return np.stack([configs[:, 0] + c * dx - s * dy, configs[:, 1] + s * dx + c * dy], axis=1)


@functools.lru_cache(maxsize=8)
def _cell_clearance(workspace: Workspace, obstacles: tuple[Obstacle, ...], h: float) -> tuple:
    """(cell centres x, y, their clearance among `obstacles`) on the grid of side h: the fixed
    world's part of every grid of a search, computed once."""
    ws = workspace
    nx = math.ceil((ws.xmax - ws.xmin) / h - 1e-9)
    ny = math.ceil((ws.ymax - ws.ymin) / h - 1e-9)
    gx, gy = np.meshgrid(ws.xmin + h * (np.arange(nx) + 0.5), ws.ymin + h * (np.arange(ny) + 0.5))
    return gx, gy, clearance(gx, gy, ws, obstacles)


class SeparationGrid:
    """The 8-connected components of possibly-free cells for a disc of `radius` among `obstacles`
    and the `placed` ones (movable objects where they stand: the obstacles' part is shared by
    the grids of one world)."""

    def __init__(self, workspace: Workspace, obstacles: Sequence[Obstacle], radius: float, h: float,
                 placed: Sequence[Obstacle] = ()):
        ws = workspace
        area = (ws.xmax - ws.xmin) * (ws.ymax - ws.ymin)
        self.h = h = max(h, math.sqrt(area / MAX_CELLS))
        self.ws = ws
        gx, gy, clear = _cell_clearance(ws, tuple(obstacles), h)
        if placed:
            clear = obstacle_distance(gx, gy, placed, clear)
        r = radius - h * math.sqrt(2.0) / 2.0
        # the clearance is the distance to the border and the obstacles: >= r means the shrunk disc fits
        free = clear >= r - 1e-9 if r > 0 else np.ones_like(gx, dtype=bool)
        self.labels = components(free)

    def labels_at(self, points: np.ndarray) -> set[int]:
        """Components of the cells holding the points (points in no possibly-free cell: none)."""
        ix = np.floor((points[:, 0] - self.ws.xmin) / self.h).astype(int)
        iy = np.floor((points[:, 1] - self.ws.ymin) / self.h).astype(int)
        ok = (ix >= 0) & (iy >= 0) & (ix < self.labels.shape[1]) & (iy < self.labels.shape[0])
        lab = self.labels[iy[ok], ix[ok]]
        return {int(v) for v in lab if v >= 0}


def as_obstacle(name: str, shapes: Sequence[Shape], pose: Pose) -> Obstacle:
    """A movable object where it stands, as a fixed obstacle of a separation proof."""
    return Obstacle(name, tuple(shapes), pose)
