"""An articulated body (an arm) from a URDF: pinocchio kinematics, coal collision geometry.

Why: the planner's bodies are planar footprints (collision.py); arms (issue 11) need joint-space
configurations, forward kinematics and 3D checks against the same coal obstacles. This module is
that body, standalone: nothing in the planner uses it yet.

Choices (the tests pin them down):
- A robot is a URDF path or an example-robot-data name (`ROBOTS`: panda, panda_collision, ur3,
  ur5, ur10). Names resolve to the wheel's data files: its 6.0.0 wheel has no Python module.
  Each entry knows its SRDF, end-effector frame and arm joints. The Panda is the reference robot
  of the tests and benchmark (tests/test_articulated.py says why).
- Joints not chosen as moving are locked (`pinocchio.buildReducedModel`). Their values come from
  `fixed`, else the SRDF's "default" posture, else 0 clipped into the limits. A locked mimic joint
  follows its leader. Only 1-dof joints (revolute, prismatic) can move: a configuration is a plain
  vector `q` of `dim` values, in the URDF's tree order (`joint_names`).
- The base pose is baked into the model (the joints, frames and geometry hung on the world), so
  every pose here is a world pose: `ee_pose`, `placed`, the obstacles.
- Self-collision pairs: every pair of collision geometries, minus (a) pairs on one rigid body
  after locking (their relative pose is fixed), (b) pairs of URDF links joined by one joint
  (adjacent), (c) the SRDF's `disable_collisions`. Without an SRDF, (c) is estimated by sampling,
  the way MoveIt's setup assistant does (`sampled_disabled_pairs`): pairs that collide in at least
  95 % of the samples ("always": meshes that overlap at the joint) would make every configuration
  invalid; pairs that collide in none ("never") only cost time. "never" is a statistical claim, so
  pass an SRDF when a miss matters. MoveIt also drops the pairs in collision at the "default"
  posture; without an SRDF nobody chose that posture (0 clipped into the limits folds the Panda's
  hand onto link5), so that rule is not applied.
- Obstacles are static coal objects. The first time `collides` sees a set of obstacles, it builds
  a geometry model that hangs them on the world and pairs them with every moving geometry. After
  that, a check is one pinocchio call over all pairs, self and world. Geometry fixed to the base is
  not checked against obstacles: where the base stands is the scene's business (an arm on a table
  touches the table).
- Meshes stay as the URDF gives them (coal BVH models). `convex=True` turns them into convex
  hulls. In benchmarks/articulated.py the full check is then about 2x faster. A hull is
  conservative, so it rejects some free configurations (the verdict differed on 0.2 % of random
  ones).

One `ArticulatedBody` owns one pinocchio `Data`: use one body per thread.
"""
from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin

from ..errors import InputError
from ..scene.robot_files import read_srdf_disabled, read_urdf_joints, resolve

ALWAYS_FRACTION = 0.95  # a sampled pair colliding at least this often counts as "always"


@dataclass(frozen=True)
class Placed:
    """One collision geometry at a configuration: its name, its link and the coal object."""

    name: str
    link: str
    obj: coal.CollisionObject


def as_transform(pose) -> np.ndarray:
    """A 4x4 rigid transform from None (identity), a 4x4 matrix, or [x, y, z, roll, pitch, yaw]."""
    if pose is None:
        return np.eye(4)
    if isinstance(pose, pin.SE3):
        return pose.homogeneous.copy()
    if isinstance(pose, coal.Transform3s):
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = pose.getRotation(), pose.getTranslation()
        return T
    a = np.asarray(pose, dtype=float)
    if a.shape == (6,):
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = pin.rpy.rpyToMatrix(*a[3:]), a[:3]
        return T
    if a.shape == (4, 4) and np.all(np.isfinite(a)):
        R = a[:3, :3]
        if np.allclose(R.T @ R, np.eye(3), atol=1e-6) and np.linalg.det(R) > 0 and np.allclose(a[3], [0, 0, 0, 1]):
            return a.copy()
    raise InputError(f"a pose was expected as a 4x4 rigid transform or [x, y, z, roll, pitch, yaw], got {pose!r}")


def se3(T: np.ndarray) -> pin.SE3:
    """A pinocchio SE3 from a 4x4 transform."""
    return pin.SE3(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


class ArticulatedBody:
    """A fixed-base arm: moving joints, limits, an end-effector frame, collision geometry.

    Build it with `load_articulated`; `with_grasped` gives the same arm holding an object.
    Attributes: `model` (pinocchio, reduced to the moving joints, base baked in), `geometry`
    (pinocchio GeometryModel, its collision pairs = the self-collision pairs), `joint_names`,
    `ee_frame`, `base` (4x4), `neutral` (reference configuration), `self_pairs_source`
    ("srdf" or "sampled"), `urdf`, `srdf`.
    """

    def __init__(self, *, name: str, model: pin.Model, geometry: pin.GeometryModel, ee_frame: str,
                 neutral: np.ndarray, base: np.ndarray, urdf: Path, srdf: Path | None, self_pairs_source: str,
                 grasped: tuple[str, ...] = ()):
        self.name, self.model, self.geometry, self.ee_frame = name, model, geometry, ee_frame
        self.joint_names = tuple(model.names[j] for j in range(1, model.njoints))
        self.dim = model.nq
        self.neutral = np.array(neutral, dtype=float)
        self.base = np.array(base, dtype=float)
        self.urdf, self.srdf, self.self_pairs_source, self.grasped = urdf, srdf, self_pairs_source, grasped
        self._low = np.array(model.lowerPositionLimit, dtype=float)
        self._high = np.array(model.upperPositionLimit, dtype=float)
        self._fid = model.getFrameId(ee_frame)
        self._data = model.createData()
        self._gdata = geometry.createData()
        self._envs: dict[tuple[int, ...], tuple] = {}

    # -- configurations -------------------------------------------------------------------------
    @property
    def limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) joint limits, copies."""
        return self._low.copy(), self._high.copy()

    @property
    def ee_frame_id(self) -> int:
        return self._fid

    def within_limits(self, q, tol: float = 1e-9) -> bool:
        q = self._q(q)
        return bool(np.all(q >= self._low - tol) and np.all(q <= self._high + tol))

    def random_configurations(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """(n, dim) configurations uniform within the limits."""
        return rng.uniform(self._low, self._high, size=(n, self.dim))

    def _q(self, q) -> np.ndarray:
        a = np.asarray(q, dtype=float)
        if a.shape != (self.dim,):
            raise ValueError(f"a configuration of {self.dim} values was expected, got shape {a.shape}")
        return a

    # -- kinematics -----------------------------------------------------------------------------
    def ee_pose(self, q) -> np.ndarray:
        """World pose (4x4) of the end-effector frame at q."""
        pin.forwardKinematics(self.model, self._data, self._q(q))
        return pin.updateFramePlacement(self.model, self._data, self._fid).homogeneous.copy()

    def frame_pose(self, q, frame: str) -> np.ndarray:
        """World pose (4x4) of any frame (link) at q."""
        if not self.model.existFrame(frame):
            raise InputError(f"a frame of {self.name} was expected, got {frame!r}")
        pin.forwardKinematics(self.model, self._data, self._q(q))
        return pin.updateFramePlacement(self.model, self._data, self.model.getFrameId(frame)).homogeneous.copy()

    def placed(self, q) -> list[Placed]:
        """Every collision geometry at q as a fresh coal object with its world transform
        (for other checkers and pictures; the checks below do not go through this)."""
        pin.updateGeometryPlacements(self.model, self._data, self.geometry, self._gdata, self._q(q))
        out = []
        for g, M in zip(self.geometry.geometryObjects, self._gdata.oMg):
            tf = coal.Transform3s(np.array(M.rotation), np.array(M.translation))
            obj = coal.CollisionObject(g.geometry, tf)
            obj.computeAABB()
            out.append(Placed(g.name, self.model.frames[g.parentFrame].name, obj))
        return out

    # -- collisions -----------------------------------------------------------------------------
    @property
    def self_pairs(self) -> list[tuple[str, str]]:
        """The geometry pairs checked for self-collision, by name."""
        gos = self.geometry.geometryObjects
        return [(gos[p.first].name, gos[p.second].name) for p in self.geometry.collisionPairs]

    def self_collides(self, q) -> bool:
        return pin.computeCollisions(self.model, self._data, self.geometry, self._gdata, self._q(q), True)

    def collides(self, q, obstacles: Sequence = ()) -> bool:
        """Self-collision, or a moving geometry touching one of the static obstacles
        (coal.CollisionObject, or (coal geometry, 4x4 / Transform3s) pairs)."""
        if not obstacles:
            return self.self_collides(q)
        gm, gd = self._environment(obstacles)
        return pin.computeCollisions(self.model, self._data, gm, gd, self._q(q), True)

    def collisions(self, q, obstacles: Sequence = ()) -> list[tuple[str, str]]:
        """Every colliding pair at q, by name (obstacle i is "obstacle_i"): to say what blocks."""
        if obstacles:
            gm, gd = self._environment(obstacles)
        else:
            gm, gd = self.geometry, self._gdata
        pin.computeCollisions(self.model, self._data, gm, gd, self._q(q), False)
        gos = gm.geometryObjects
        return [(gos[p.first].name, gos[p.second].name)
                for k, p in enumerate(gm.collisionPairs) if gd.collisionResults[k].isCollision()]

    def _environment(self, obstacles: Sequence) -> tuple[pin.GeometryModel, pin.GeometryData]:
        """The geometry model with these obstacles hung on the world, built once per set of
        objects (by identity: obstacles are static; pass new objects to move them)."""
        key = tuple(id(o) for o in obstacles)
        hit = self._envs.get(key)
        if hit is not None and all(a is b for a, b in zip(hit[0], obstacles)):
            return hit[1], hit[2]
        gm = self.geometry.copy()
        self_pairs = [(p.first, p.second) for p in gm.collisionPairs]  # copies: the vector is emptied next
        gm.removeAllCollisionPairs()
        moving = [k for k, g in enumerate(self.geometry.geometryObjects) if g.parentJoint != 0]
        for i, o in enumerate(obstacles):
            geom, T = _obstacle(o, i)
            gid = gm.addGeometryObject(pin.GeometryObject(f"obstacle_{i}", 0, se3(T), geom))
            for k in moving:  # world pairs first: in a scene they are the usual first hit
                gm.addCollisionPair(pin.CollisionPair(k, gid))
        for i, j in self_pairs:
            gm.addCollisionPair(pin.CollisionPair(i, j))
        gd = gm.createData()
        if len(self._envs) >= 16:
            self._envs.pop(next(iter(self._envs)))
        self._envs[key] = (tuple(obstacles), gm, gd)
        return gm, gd

    # -- grasping -------------------------------------------------------------------------------
    def with_grasped(self, shape: coal.CollisionGeometry, T_ee_object, *, name: str = "grasped",
                     touch_links: Sequence[str] = ()) -> ArticulatedBody:
        """The same arm holding `shape` rigidly at `T_ee_object` (object frame in the end-effector
        frame), for transfer motions. The object is checked against the obstacles and against every
        link except those on the end-effector's own rigid body (hand, fingers: they hold it) and
        `touch_links`."""
        if not isinstance(shape, coal.CollisionGeometry):
            raise InputError("a coal geometry (coal.Box, coal.Cylinder, ...) was expected for the grasped "
                             f"object, got {shape!r}")
        if self.geometry.existGeometryName(name):
            raise InputError(f"a new geometry name was expected for the grasped object, {name!r} is taken")
        for link in touch_links:
            if not self.model.existFrame(link):
                raise InputError(f"a link of {self.name} was expected in touch_links, got {link!r}")
        frame = self.model.frames[self._fid]
        placement = frame.placement * se3(as_transform(T_ee_object))
        gm = self.geometry.copy()
        gid = gm.addGeometryObject(pin.GeometryObject(name, frame.parentJoint, self._fid, placement, shape))
        for k in range(gid):
            g = gm.geometryObjects[k]
            if g.parentJoint != frame.parentJoint and self.model.frames[g.parentFrame].name not in touch_links:
                gm.addCollisionPair(pin.CollisionPair(k, gid))
        return ArticulatedBody(name=self.name, model=self.model, geometry=gm, ee_frame=self.ee_frame,
                               neutral=self.neutral, base=self.base, urdf=self.urdf, srdf=self.srdf,
                               self_pairs_source=self.self_pairs_source, grasped=self.grasped + (name,))


def _obstacle(o, i: int) -> tuple[coal.CollisionGeometry, np.ndarray]:
    if isinstance(o, coal.CollisionObject):
        return o.collisionGeometry(), as_transform(o.getTransform())
    if isinstance(o, tuple) and len(o) == 2 and isinstance(o[0], coal.CollisionGeometry):
        return o[0], as_transform(o[1])
    raise InputError(f"obstacle {i}: a coal.CollisionObject or a (coal geometry, transform) pair was expected, "
                     f"got {o!r}")


def _link(model: pin.Model, g: pin.GeometryObject) -> str:
    return model.frames[g.parentFrame].name


def candidate_pairs(model: pin.Model, geometry: pin.GeometryModel,
                    adjacent: set[frozenset[str]]) -> list[tuple[int, int]]:
    """Geometry pairs that can change relative pose and are not adjacent URDF links."""
    gos = geometry.geometryObjects
    out = []
    for i in range(len(gos)):
        for j in range(i + 1, len(gos)):
            if gos[i].parentJoint == gos[j].parentJoint:
                continue  # one rigid body after locking
            if frozenset((_link(model, gos[i]), _link(model, gos[j]))) in adjacent:
                continue
            out.append((i, j))
    return out


def sampled_disabled_pairs(model: pin.Model, geometry: pin.GeometryModel, pairs: Sequence[tuple[int, int]],
                           rng: np.random.Generator, samples: int) -> dict[tuple[int, int], str]:
    """Pairs to skip when there is no SRDF, found like MoveIt's setup assistant: "always" (in
    collision in >= ALWAYS_FRACTION of uniform samples within the limits), "never" (in none)."""
    gm = geometry.copy()
    gm.removeAllCollisionPairs()
    for i, j in pairs:
        gm.addCollisionPair(pin.CollisionPair(i, j))
    data, gd = model.createData(), gm.createData()

    def hits(q) -> np.ndarray:
        pin.computeCollisions(model, data, gm, gd, q, False)
        return np.fromiter((r.isCollision() for r in gd.collisionResults), dtype=bool, count=len(pairs))

    out: dict[tuple[int, int], str] = {}
    count = np.zeros(len(pairs), dtype=int)
    for q in rng.uniform(model.lowerPositionLimit, model.upperPositionLimit, size=(samples, model.nq)):
        count += hits(q)
    for p, c in zip(pairs, count.tolist()):
        if c == 0:
            out[p] = "never"
        elif c >= ALWAYS_FRACTION * samples:
            out[p] = "always"
    return out


def load_articulated(robot: str | os.PathLike, *, joints: Sequence[str] | None = None, ee: str | None = None,
                     fixed: Mapping[str, float] | None = None, base=None, srdf: str | os.PathLike | None = "auto",
                     package_dirs: Sequence[str | os.PathLike] = (), convex: bool = False,
                     samples: int = 10000, seed: int = 0) -> ArticulatedBody:
    """An arm from an example-robot-data name ("panda", "ur5", ...) or a URDF path.

    joints: the moving joints (default: the robot's arm, or every 1-dof joint of a URDF);
    ee: the end-effector frame (default: the robot's tool frame; required for a URDF path);
    fixed: values of locked joints; base: the base pose in the world (4x4 or xyz+rpy);
    srdf: "auto" (the robot's SRDF, none for a URDF path), a path, or None (sample the disabled
    pairs: `samples` configurations drawn with `seed`)."""
    name, urdf, srdf_path, entry, dirs = resolve(robot, srdf, package_dirs)
    urdf_joints = read_urdf_joints(urdf)
    try:
        full = pin.buildModelFromUrdf(os.fspath(urdf))
        geom = pin.buildGeomFromUrdf(full, os.fspath(urdf), pin.COLLISION, package_dirs=dirs)
    except ValueError as e:  # pinocchio: missing mesh, malformed URDF
        raise InputError(f"a loadable URDF with its collision meshes was expected (package folders: "
                         f"{', '.join(dirs)}): {str(e).strip()}", file=urdf) from None
    if geom.ngeoms == 0:
        raise InputError("a URDF with <collision> elements was expected; this one has none", file=urdf)
    one_dof = [full.names[j] for j in range(1, full.njoints) if full.nqs[j] == 1 and full.nvs[j] == 1]

    # moving joints
    if joints is None:
        joints = entry.joints if entry and entry.joints else [n for n in one_dof if not
                                                                (urdf_joints.get(n) and urdf_joints[n].mimic)]
    joints = list(joints)
    for n in joints:
        if not full.existJointName(n):
            raise InputError(f"a joint of {name} was expected, got {n!r} (its joints: {', '.join(full.names[1:])})")
        if n not in one_dof:
            kind = full.joints[full.getJointId(n)].shortname()
            raise InputError(f"a 1-dof (revolute or prismatic) moving joint was expected; {n!r} is {kind}")
        if urdf_joints.get(n) and urdf_joints[n].mimic:
            raise InputError(f"{n!r} mimics {urdf_joints[n].mimic[0]!r}: a joint that is not a mimic was expected")
    if len(set(joints)) != len(joints):
        raise InputError(f"distinct moving joints were expected, got {joints}")

    # reference configuration and locked values
    q_ref = pin.neutral(full)
    if srdf_path is not None:
        pin.loadReferenceConfigurations(full, os.fspath(srdf_path))
        if "default" in full.referenceConfigurations:
            q_ref = np.array(full.referenceConfigurations["default"], dtype=float)
    lo, hi = np.array(full.lowerPositionLimit), np.array(full.upperPositionLimit)
    finite = np.isfinite(lo) & np.isfinite(hi)
    q_ref = np.where(finite, np.clip(q_ref, lo, hi), q_ref)
    values = dict(entry.fixed) if entry else {}
    values.update(fixed or {})
    for n, v in values.items():
        if not full.existJointName(n) or n not in one_dof:
            raise InputError(f"a 1-dof joint of {name} was expected in fixed, got {n!r}")
        if n in joints:
            if fixed and n in fixed:
                raise InputError(f"{n!r} is both moving and fixed: a locked joint was expected in fixed")
            continue
        q_ref[full.idx_qs[full.getJointId(n)]] = float(v)
    for n, j in urdf_joints.items():  # locked mimic joints follow their leader
        if j.mimic and full.existJointName(n) and n not in values and full.existJointName(j.mimic[0]):
            lead = q_ref[full.idx_qs[full.getJointId(j.mimic[0])]]
            q_ref[full.idx_qs[full.getJointId(n)]] = j.mimic[1] * lead + j.mimic[2]

    # base pose, baked into whatever hangs on the world
    B = se3(as_transform(base))
    for j in range(1, full.njoints):
        if full.parents[j] == 0:
            full.jointPlacements[j] = B * full.jointPlacements[j]
    for f in range(1, len(full.frames)):
        if full.frames[f].parentJoint == 0:
            full.frames[f].placement = B * full.frames[f].placement
    for g in geom.geometryObjects:
        if g.parentJoint == 0:
            g.placement = B * g.placement

    lock = [full.getJointId(n) for n in full.names[1:] if n not in joints]
    if lock:
        model, geometry = pin.buildReducedModel(full, geom, lock, q_ref)
    else:
        model, geometry = full, geom
    ee = ee or (entry.ee if entry else None)
    if ee is None:
        raise InputError("an end-effector frame name (ee=...) was expected for a URDF path", file=urdf)
    if not model.existFrame(ee):
        links = sorted({f.name for f in model.frames if f.type == pin.FrameType.BODY})
        raise InputError(f"an end-effector frame of {name} was expected, got {ee!r} (its links: {', '.join(links)})")
    if convex:
        _to_convex_hulls(geometry)

    # self-collision pairs
    adjacent = {frozenset((j.parent, j.child)) for j in urdf_joints.values()}
    pairs = candidate_pairs(model, geometry, adjacent)
    q_model = np.array([q_ref[full.idx_qs[full.getJointId(n)]] for n in model.names[1:]])
    if srdf_path is not None:
        disabled = read_srdf_disabled(srdf_path)
        gos = geometry.geometryObjects
        pairs = [(i, j) for i, j in pairs
                 if frozenset((_link(model, gos[i]), _link(model, gos[j]))) not in disabled]
        source = "srdf"
    else:
        skip = sampled_disabled_pairs(model, geometry, pairs, np.random.default_rng(seed), samples)
        pairs = [p for p in pairs if p not in skip]
        source = "sampled"
    geometry.removeAllCollisionPairs()
    for i, j in pairs:
        geometry.addCollisionPair(pin.CollisionPair(i, j))

    return ArticulatedBody(name=name, model=model, geometry=geometry, ee_frame=ee, neutral=q_model,
                           base=B.homogeneous, urdf=urdf, srdf=srdf_path, self_pairs_source=source)


def _to_convex_hulls(geometry: pin.GeometryModel) -> None:
    for g in geometry.geometryObjects:
        mesh = g.geometry
        if isinstance(mesh, coal.BVHModelBase):
            mesh.buildConvexHull(True, "Qt")
            g.geometry = mesh.convex
