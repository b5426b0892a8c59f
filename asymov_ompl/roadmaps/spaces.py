"""Configuration spaces: an OMPL state space plus the few conversions the roadmap code needs.

The roadmap code sees configurations only as float tuples / numpy rows of length `dim` and goes
through a ConfigSpace for everything space-specific, so another robot type (e.g. an arm on a
RealVectorStateSpace) only needs another ConfigSpace subclass.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from ompl import base as ob

from ..scene.model import Robot, Workspace, wrap_angle

Config = tuple[float, ...]
CUSP_TOL = 1e-8  # m of path: how precisely Reeds-Shepp cusps are located


class ConfigSpace:
    """Base: subclasses set `space`, `dim` and implement the conversions."""

    space: ob.StateSpace
    dim: int
    kind: str
    # whether a local path's length (the roadmap's edge weight) bounds how far the reference
    # point travels in the plane, so that an edge far from an object cannot touch it
    planar: bool = False

    def __init__(self):
        self.symmetric = self.space.hasSymmetricDistance() and self.space.hasSymmetricInterpolate()
        self._a, self._b, self._out = self.space.allocState(), self.space.allocState(), self.space.allocState()

    def edge_key(self, i: int, j: int) -> tuple[int, int]:
        """How an edge i -> j is named wherever edges are remembered: one name for both directions
        on a symmetric space, one per direction on a one-way one (Dubins)."""
        return (i, j) if (i < j or not self.symmetric) else (j, i)

    def same_curve_both_ways(self, a: Sequence[float], b: Sequence[float], probes=(0.25, 0.5, 0.75),
                             tol: float = 1e-9) -> bool:
        """Whether the local path b -> a is a -> b driven backwards, probed at a few fractions:
        on Reeds-Shepp it is, except where two curves tie for the shortest and OMPL picks
        another one each way. (Two different curves of the family meet at all the probes only on
        a set of measure zero.)"""
        sa, sb, out = self.to_state(a, self._a), self.to_state(b, self._b), self._out
        for f in probes:
            self.space.interpolate(sa, sb, f, out)
            p = self.from_state(out)
            self.space.interpolate(sb, sa, 1.0 - f, out)
            q = self.from_state(out)
            if any(abs(x - y) > tol for x, y in zip(p, q)):
                return False
        return True

    def space_information(self, valid: Callable[..., bool], resolution: float) -> ob.SpaceInformation:
        """OMPL's SpaceInformation checking `valid(*q)` every `resolution` of motion."""
        si = ob.SpaceInformation(self.space)
        si.setStateValidityChecker(self.state_checker(valid))
        si.setStateValidityCheckingResolution(min(1.0, resolution / self.space.getMaximumExtent()))
        return si

    # --- conversions (space-specific) ---
    def to_state(self, q: Sequence[float], state=None):
        raise NotImplementedError

    def from_state(self, s) -> Config:
        raise NotImplementedError

    def state_checker(self, valid: Callable[..., bool]) -> Callable[[ob.State], bool]:
        """The OMPL validity callback for `valid(*q)`, as thin as possible (it is the hot path)."""
        raise NotImplementedError

    def outside(self) -> Config:
        """A configuration outside the bounds (OMPL rejects it without calling the checker)."""
        raise NotImplementedError

    def lower_bound(self, states: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """For each state, a lower bound of the distance to the nearest goal (what is near)."""
        raise NotImplementedError

    def path_bound(self, states: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """For each state, a lower bound of the length of any path to the nearest goal, consistent
        (no edge is shorter than the bound drops along it): the A* heuristic. `lower_bound` unless
        the space knows better."""
        return self.lower_bound(states, goals)

    def signature(self) -> dict:
        """What shaped this space, for cache keys."""
        raise NotImplementedError

    def path_length(self, path) -> float:
        """The length (trajectory-length) of a path of states: the xy length of a base's reference
        point (metres), an arm's joint-space length."""
        raise NotImplementedError

    # --- generic ---
    def normalize(self, q: Sequence[float]) -> Config:
        """The configuration exactly as OMPL stores it (used as node identity)."""
        return self.from_state(self.to_state(q, self._out))

    def satisfies_bounds(self, q: Sequence[float]) -> bool:
        return self.space.satisfiesBounds(self.to_state(q, self._out))

    def distance(self, a: Sequence[float], b: Sequence[float]) -> float:
        return self.space.distance(self.to_state(a, self._a), self.to_state(b, self._b))

    def steps(self, a: Sequence[float], b: Sequence[float], step: float) -> int:
        """How many steps `interpolate_batch(a, b, step)` samples the local path in (before cusps)."""
        return max(1, math.ceil(self.distance(a, b) / step))

    def coarse_to_fine(self, a: Sequence[float], b: Sequence[float], step: float):
        """The plain samples of `interpolate_batch(a, b, step)` (the same floats; not its cusps),
        every 2^m-th first, then the halves between: a check that stops at its first invalid
        state finds a curve that leaves the free space after a few of them, however long."""
        k = self.steps(a, b, step)
        sa, sb = self.to_state(a), self.to_state(b)
        out = self.space.allocState()
        stride = 1 << (k.bit_length() - 1)
        order = [range(0, k + 1, stride)] + [range(s // 2, k + 1, s) for s in (stride >> j for j in range(
            stride.bit_length() - 1))]
        for indices in order:
            for i in indices:
                if i == 0:
                    yield self.from_state(sa)
                elif i == k:
                    yield self.from_state(sb)
                else:
                    self.space.interpolate(sa, sb, i / k, out)
                    yield self.from_state(out)

    def interpolate_batch(self, a: Sequence[float], b: Sequence[float], step: float) -> np.ndarray:
        """The local path a -> b (e.g. a Reeds-Shepp curve) sampled every <= step of path length,
        both ends included: shape (K, dim), K >= 2."""
        sa, sb, out = self.to_state(a, self._a), self.to_state(b, self._b), self._out
        k = max(1, math.ceil(self.space.distance(sa, sb) / step))
        rows = [self.from_state(sa)]
        for i in range(1, k):
            self.space.interpolate(sa, sb, i / k, out)
            rows.append(self.from_state(out))
        rows.append(self.from_state(sb))
        return np.array(rows, dtype=float)


class SE2Space(ConfigSpace):
    """(x, y, yaw) on a Reeds-Shepp, Dubins or holonomic SE(2) space; yaw in [-pi, pi)."""

    dim = 3
    planar = True  # Reeds-Shepp, Dubins: the distance is the path's length; SE(2): straight in xy plus the turn

    def __init__(self, kind: str, workspace: Workspace, turning_radius: float = 1.0):
        if kind == "reeds-shepp":
            self.space = ob.ReedsSheppStateSpace(turning_radius)
        elif kind == "dubins":
            self.space = ob.DubinsStateSpace(turning_radius)
        elif kind == "se2":
            self.space = ob.SE2StateSpace()
        else:
            raise ValueError(f"unknown space {kind!r}")
        self.kind, self.turning_radius, self.workspace = kind, float(turning_radius), workspace
        b = ob.RealVectorBounds(2)
        b.setLow(0, workspace.xmin); b.setHigh(0, workspace.xmax)  # noqa: E702
        b.setLow(1, workspace.ymin); b.setHigh(1, workspace.ymax)  # noqa: E702
        self.space.setBounds(b)
        super().__init__()

    def to_state(self, q, state=None):
        s = self.space.allocState() if state is None else state
        s.setXY(float(q[0]), float(q[1]))
        s.setYaw(wrap_angle(float(q[2])))  # yaw == pi fails OMPL's bounds check
        return s

    def from_state(self, s) -> Config:
        return (s.getX(), s.getY(), s.getYaw())

    def state_checker(self, valid):
        return lambda s: valid(s.getX(), s.getY(), s.getYaw())

    def interpolate_batch(self, a, b, step):
        """Reeds-Shepp samples also include every cusp (where the robot stops and reverses):
        a sample step across a cusp has a chord much shorter than its arc, which would look like
        a turn far tighter than the turning radius to anyone reading the trajectory."""
        q = super().interpolate_batch(a, b, step)
        if self.kind != "reeds-shepp" or len(q) < 2:
            return q
        k = len(q) - 1
        self._len = self.space.distance(self._a, self._b)  # super() left a, b in _a, _b
        ds = self._len / k  # arc length of one step
        theta = ds / self.turning_radius
        chord = np.hypot(*np.diff(q[:, :2], axis=0).T)
        deficit = 1.0 - chord / ds if ds > 0 else np.zeros(k)  # ~theta^2/24 on an arc, O(1) at a cusp
        rows, last = [], 0
        for i in np.flatnonzero(deficit > theta * theta / 12 + 1e-4).tolist():
            ts = self._cusps(i / k, (i + 1) / k)
            if ts:
                rows += [q[last:i + 1], np.array([self._at(t) for t in ts])]
                last = i + 1
        return np.concatenate(rows + [q[last:]]) if rows else q

    def _at(self, t: float) -> Config:
        self.space.interpolate(self._a, self._b, t, self._out)
        return self.from_state(self._out)

    def _forward(self, t: float) -> bool:
        """Whether the robot moves forward just after t (over ~CUSP_TOL of path)."""
        x, y, yaw = self._at(t)
        x2, y2, _ = self._at(t + CUSP_TOL / self._len)
        return (x2 - x) * math.cos(yaw) + (y2 - y) * math.sin(yaw) > 0.0

    def _cusps(self, t0: float, t1: float) -> list[float]:
        """The t in (t0, t1) where the motion along the local path _a -> _b reverses (a
        Reeds-Shepp path has at most two; a short middle segment can put both in one step)."""
        for m in (2, 16, 128):
            ts = [t0 + (t1 - CUSP_TOL / self._len - t0) * j / m for j in range(m + 1)]
            fw = [self._forward(t) for t in ts]
            flips = [j for j in range(m) if fw[j] != fw[j + 1]]
            if flips:
                return [self._bisect(ts[j], ts[j + 1], fw[j]) for j in flips]
        return []

    def _bisect(self, lo: float, hi: float, f_lo: bool) -> float:
        """The cusp between lo and hi (the robot moves forward just after lo iff f_lo, the other
        way just after hi). Bisection narrows the bracket to ~1e-3 turning radii; then, since the
        robot moves at unit speed along its heading (+-), and the heading turns by at most
        width / radius inside the bracket, the displacement lo -> hi projected on the heading at lo
        is (cusp - lo) - (hi - cusp) up to width^3 / (2 radius^2) (< CUSP_TOL / 10): the cusp
        follows from it, for two interpolations instead of ~40."""
        width = 1e-3 * self.turning_radius
        while (hi - lo) * self._len > width:
            mid = 0.5 * (lo + hi)
            if self._forward(mid) == f_lo:
                lo = mid
            else:
                hi = mid
        x0, y0, yaw0 = self._at(lo)
        x1, y1, _ = self._at(hi)
        span = (hi - lo) * self._len
        along = (x1 - x0) * math.cos(yaw0) + (y1 - y0) * math.sin(yaw0)
        s = 0.5 * (span + (along if f_lo else -along))  # path length lo -> cusp
        return lo + min(max(s, 0.0), span) / self._len

    def outside(self) -> Config:
        return (self.workspace.xmin - 1.0, self.workspace.ymin - 1.0, 0.0)

    def lower_bound(self, states, goals):
        # every local path is at least as long as the straight line between its ends
        d = np.hypot(states[:, None, 0] - goals[None, :, 0], states[:, None, 1] - goals[None, :, 1])
        return d.min(axis=1)

    def path_bound(self, states, goals):
        """The straight line, and on Reeds-Shepp and Dubins the turn: the heading changes only
        along arcs of the turning radius r, so a path that turns by dyaw (wrapped) is at least
        r |dyaw| long; on SE(2) the distance is the xy length plus half the turn. Each is
        consistent (an edge's length bounds both between its ends), and so is their maximum."""
        d = np.hypot(states[:, None, 0] - goals[None, :, 0], states[:, None, 1] - goals[None, :, 1])
        turn = np.abs(np.mod(states[:, None, 2] - goals[None, :, 2] + math.pi, 2 * math.pi) - math.pi)
        if self.kind == "se2":
            return (d + 0.5 * turn).min(axis=1)
        return np.maximum(d, self.turning_radius * turn).min(axis=1)

    def path_length(self, path) -> float:
        p = np.asarray(path, dtype=float).reshape(-1, 3)
        return float(np.hypot(*np.diff(p[:, :2], axis=0).T).sum()) if len(p) > 1 else 0.0

    def signature(self) -> dict:
        w = self.workspace
        return {"space": self.kind, "turning_radius": self.turning_radius if self.kind != "se2" else None,
                "bounds": [w.xmin, w.xmax, w.ymin, w.ymax]}


class JointSpace(ConfigSpace):
    """An arm's joint values on OMPL's RealVectorStateSpace, bounded by the joint limits; local
    paths are straight segments in joint space (the distance is their Euclidean length)."""

    kind = "joints"

    def __init__(self, lower, upper):
        self.dim = len(lower)
        self.space = ob.RealVectorStateSpace(self.dim)
        b = ob.RealVectorBounds(self.dim)
        for i, (lo, hi) in enumerate(zip(lower, upper)):
            b.setLow(i, float(lo))
            b.setHigh(i, float(hi))
        self.space.setBounds(b)
        self.lower, self.upper = tuple(map(float, lower)), tuple(map(float, upper))
        super().__init__()

    def to_state(self, q, state=None):
        s = self.space.allocState() if state is None else state
        for i in range(self.dim):
            s[i] = float(q[i])
        return s

    def from_state(self, s) -> Config:
        return tuple(s[i] for i in range(self.dim))

    def state_checker(self, valid):
        r = range(self.dim)
        return lambda s: valid(*[s[i] for i in r])

    def interpolate_batch(self, a, b, step):
        """The straight segment a -> b every <= step of joint-space distance, both ends included."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        k = max(1, math.ceil(float(np.linalg.norm(b - a)) / step))
        return a + (b - a) * (np.arange(k + 1) / k)[:, None]

    def outside(self) -> Config:
        return tuple(lo - 1.0 for lo in self.lower)

    def lower_bound(self, states, goals):
        d = np.linalg.norm(states[:, None, :] - goals[None, :, :], axis=2)
        return d.min(axis=1)

    def path_length(self, path) -> float:
        p = np.asarray(path, dtype=float).reshape(-1, self.dim)
        return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0

    def signature(self) -> dict:
        return {"space": self.kind, "lower": list(self.lower), "upper": list(self.upper)}


def make_space(robot: Robot, workspace: Workspace) -> ConfigSpace:
    """The configuration space of a mobile base, bounded by the workspace, or of an arm, bounded
    by its joint limits."""
    if robot.arm is not None:
        return JointSpace(robot.arm.lower, robot.arm.upper)
    return SE2Space(robot.space, workspace, robot.turning_radius)
