"""Inverse kinematics of an ArticulatedBody's end-effector: configurations that reach a pose.

Why: grasps and placements are end-effector poses, and the roadmaps live in joint space. Several
distinct solutions are kept, because the planner needs a choice when one of them is blocked.

Method: damped least squares on the SE(3) error. The error is e = log6(oMf^-1 oMd) in the frame
(pinocchio's log6). Its Jacobian is Jlog6 times the frame Jacobian in the LOCAL frame. A step is
dq = J^T (J J^T + lambda I)^-1 e, scaled down to at most `max_step` rad per joint. Lambda grows
with |e|^2, so steps far from the target are damped.

Limits: each iterate is projected onto the joint limits (clipped), so the limits always hold. A
joint at a limit that the step would push outwards is left out of the solve (its column is
zeroed), and the other joints take up the motion. This does not make more descents succeed, but
a successful descent converges faster: on 30 random Panda targets, 90 % of them converged within
16 iterations instead of 110.

Restarts: a descent starts from a seed; restarts start from configurations drawn uniformly within
the limits by the caller's `numpy.random.Generator`, so a generator in the same state gives the
same solutions. A descent stops when the error stops shrinking, so an unreachable target costs a
few milliseconds per attempt. An empty list means no solution was found in `attempts` descents;
it does not prove there is none.

A grasp family (`Target` with an `axis`) is any rotation of the pose about a world line, for
example a top grasp of a vertical cylinder at any angle about its axis. The angle is one more
unknown of the least squares (its column: the target's twist through Jlog6). It starts at the
member nearest the seed's pose, found in closed form (`Target.nearest_angle`). A first version
aimed at the nearest member at every iteration instead. It converged only linearly: in
benchmarks/articulated.py it took 12.2 ms per solution instead of 1.9 ms, and found 194 of 200
solutions instead of 200.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import InputError
from .articulated import ArticulatedBody, as_transform, se3


def _skew(u: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -u[2], u[1]], [u[2], 0.0, -u[0]], [-u[1], u[0], 0.0]])


def axis_rotation(axis, angle: float) -> np.ndarray:
    """3x3 rotation by `angle` about the unit vector `axis` (Rodrigues)."""
    u = np.asarray(axis, dtype=float)
    K = _skew(u)
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


@dataclass(frozen=True, eq=False)
class Target:
    """An end-effector pose (4x4, world), or, with `axis`, the family of that pose rotated about
    the world line through `point` (default: the pose's origin) along `axis`."""

    pose: np.ndarray
    axis: np.ndarray | None = None
    point: np.ndarray | None = None

    def __post_init__(self):
        object.__setattr__(self, "pose", as_transform(self.pose))
        if self.axis is not None:
            u = np.asarray(self.axis, dtype=float).reshape(3)
            if not np.linalg.norm(u) > 1e-12:
                raise InputError(f"a non-zero axis was expected for a grasp family, got {self.axis!r}")
            object.__setattr__(self, "axis", u / np.linalg.norm(u))
            p = self.pose[:3, 3] if self.point is None else np.asarray(self.point, dtype=float).reshape(3)
            object.__setattr__(self, "point", p.copy())

    def member(self, angle: float) -> np.ndarray:
        """The family's pose rotated by `angle` (the pose itself without an axis)."""
        if self.axis is None:
            return self.pose.copy()
        Rz = axis_rotation(self.axis, angle)
        T = np.eye(4)
        T[:3, :3] = Rz @ self.pose[:3, :3]
        T[:3, 3] = self.point + Rz @ (self.pose[:3, 3] - self.point)
        return T

    def nearest_angle(self, T: np.ndarray) -> float:
        """The angle of the member closest to pose T (rotation Frobenius distance plus squared
        position distance in metres): it maximises tr(Rot(axis, angle) M), in closed form."""
        if self.axis is None:
            return 0.0
        u, a = self.axis, self.point
        M = self.pose[:3, :3] @ T[:3, :3].T + np.outer(self.pose[:3, 3] - a, T[:3, 3] - a)
        return math.atan2(float(np.trace(_skew(u) @ M)), float(np.trace(M) - u @ M @ u))

    def nearest(self, T: np.ndarray) -> np.ndarray:
        """The member closest to pose T (the pose itself without an axis)."""
        return self.member(self.nearest_angle(T))


def pose_error(body: ArticulatedBody, q, target: Target | np.ndarray) -> tuple[float, float]:
    """(position error in m, rotation error in rad) of the end-effector at q from the target
    (from its nearest member for a family)."""
    target = target if isinstance(target, Target) else Target(target)
    T = body.ee_pose(q)
    goal = target.nearest(T)
    R = goal[:3, :3].T @ T[:3, :3]
    angle = math.acos(max(-1.0, min(1.0, 0.5 * (np.trace(R) - 1.0))))
    return float(np.linalg.norm(T[:3, 3] - goal[:3, 3])), angle


def descend(body: ArticulatedBody, q0, target: Target, *, pos_tol: float = 1e-5, rot_tol: float = 1e-4,
            max_iters: int = 200, damping: float = 1e-6, max_step: float = 0.5,
            patience: int = 10) -> np.ndarray | None:
    """One damped-least-squares descent from q0; the configuration, or None if it did not
    converge (stalled, or out of iterations). For a family, the angle about its axis is one more
    unknown of the solve, starting at the member nearest the pose at q0."""
    model, fid = body.model, body.ee_frame_id
    data = model.createData()
    lo, hi = body.limits
    q = np.clip(np.asarray(q0, dtype=float), lo, hi)
    n = len(q)
    family = target.axis is not None
    if family:
        pin.framesForwardKinematics(model, data, q)
        theta = target.nearest_angle(data.oMf[fid].homogeneous)
        xi = pin.Motion(np.cross(target.point, target.axis), target.axis)  # world twist of the free rotation
    oMd = se3(target.pose)
    best, since = math.inf, 0
    eye6 = np.eye(6)
    for _ in range(max_iters):
        pin.computeJointJacobians(model, data, q)  # also the joint placements
        oMf = pin.updateFramePlacement(model, data, fid)
        if family:
            oMd = se3(target.member(theta))
        iMd = oMf.actInv(oMd)
        err = pin.log6(iMd).vector
        pos = float(np.linalg.norm(oMd.translation - oMf.translation))
        rot = float(np.linalg.norm(err[3:]))  # the angular part of log6 is the rotation angle
        if pos <= pos_tol and rot <= rot_tol:
            return q
        size = pos + rot
        if size < best * (1.0 - 1e-3):
            best, since = size, 0
        else:
            since += 1
            if since >= patience:
                return None
        # solve A x = err: the joints' columns, and for a family the angle's (the target moving)
        A = pin.Jlog6(iMd.inverse()) @ pin.getFrameJacobian(model, data, fid, pin.LOCAL)
        if family:
            A = np.column_stack([A, -pin.Jlog6(iMd) @ oMd.actInv(xi).vector])
        lam = (damping + 1e-3 * float(err @ err)) * eye6  # more damping far from the target
        free = np.ones(A.shape[1], dtype=bool)
        for _ in range(3):  # joints at a limit that the step pushes outwards leave the solve
            Af = A * free
            dx = Af.T @ np.linalg.solve(Af @ Af.T + lam, err)
            dq = dx[:n]
            out = free[:n] & (((q <= lo) & (dq < 0)) | ((q >= hi) & (dq > 0)))
            if not out.any():
                break
            free[:n] &= ~out
        peak = float(np.max(np.abs(dx)))
        if peak > max_step:
            dx *= max_step / peak
        q = np.clip(q + dx[:n], lo, hi)
        if family:
            theta += float(dx[n])
    return None


def solutions(body: ArticulatedBody, target, rng: np.random.Generator, *, n: int = 4, attempts: int = 30,
              seed=None, valid: Callable[[np.ndarray], bool] | None = None, min_distance: float = 0.1,
              **descent) -> list[np.ndarray]:
    """Up to `n` IK solutions of `target` (a 4x4 pose, [x, y, z, roll, pitch, yaw], or a Target)
    found in at most `attempts` descents, pairwise farther apart than `min_distance` (Euclidean, in
    joint space), within the limits, accepted by `valid` (e.g. collision-free) when given. The first
    descent starts at `seed` when given (for a solution near a current configuration); the others
    start from rng draws. `descent` passes tolerances and step settings to `descend`."""
    target = target if isinstance(target, Target) else Target(target)
    found: list[np.ndarray] = []
    for k in range(attempts):
        if k == 0 and seed is not None:
            start = np.asarray(seed, dtype=float)
        else:
            start = body.random_configurations(rng, 1)[0]
        q = descend(body, start, target, **descent)
        if q is None or not body.within_limits(q):
            continue
        if any(np.linalg.norm(q - other) <= min_distance for other in found):
            continue
        if valid is not None and not valid(q):
            continue
        found.append(q)
        if len(found) >= n:
            break
    return found


def solution(body: ArticulatedBody, target, rng: np.random.Generator, **kw) -> np.ndarray | None:
    """One IK solution, or None (see `solutions`)."""
    found = solutions(body, target, rng, n=1, **kw)
    return found[0] if found else None
