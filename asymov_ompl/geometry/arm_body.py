"""An arm as the roadmaps see it: a URDF body of the scene, its checks with a safety margin, and
its top grasps.

Why: the roadmaps need, per roadmap (the arm alone, or the arm holding one object), a static
validity test for OMPL, the contacts of configurations with the movable things of a context, and
the grasp configurations of each placement. The mobile bases get these from collision.py; an arm
gets them here, from `articulated.py` (pinocchio kinematics, coal geometry) and `ik.py`.

The argument that no collision hides between two checks (docs/scene-format.md, "Arms"): on a
straight joint-space segment, a point of the body beyond joint i moves at most R_i |dq_i| for that
joint's motion (R_i: an upper bound of its distance to joint i's axis; 1 for a prismatic joint),
so at most sum_i R_i |dq_i| <= sqrt(sum_i R_i^2) |dq| in all (Cauchy-Schwarz). Checking every
`resolution / sqrt(sum R_i^2)` of joint-space distance moves no point more than `resolution`
between two checks; every point in between is then within half of it from a checked position,
so checks with a security margin of half the resolution (coal's `security_margin`: a pair closer
than that counts as touching) cover the whole motion, as the grown footprints do in the plane.

3D shapes of the scene: a shape's `z` is the height of its base in its parent frame (a box of
height h is centred h / 2 above it, a vertical cylinder likewise, a sphere one radius above).
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import coal
import numpy as np
import pinocchio as pin

from ..errors import InputError
from ..scene.model import GraspFamily, MovableObject, Placement, Pose, Robot, Scene, Shape
from .articulated import ArticulatedBody, load_articulated, se3
from .shapes import PRISM_HEIGHT, Extruded, Solids, compose
from .ik import Target, solutions

GRASP_POS_TOL = 1e-5  # m: an end-effector this close to a top grasp holds the object
GRASP_ROT_TOL = 1e-4  # rad


def pose_matrix(p: Pose) -> np.ndarray:
    """4x4 of a scene pose (x, y, z, yaw about the vertical)."""
    c, s = math.cos(p.yaw), math.sin(p.yaw)
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:3, 3] = (p.x, p.y, p.z)
    return T


def solid(shape: Shape, parent: np.ndarray) -> tuple[coal.CollisionGeometry, np.ndarray]:
    """The coal geometry of a scene shape and its world pose (4x4), its parent frame at `parent`."""
    if shape.kind == "box":
        geom, up = coal.Box(*(float(v) for v in shape.size)), 0.5 * shape.size[2]
    elif shape.kind == "cylinder":
        geom, up = coal.Cylinder(float(shape.radius), float(shape.height)), 0.5 * shape.height
    elif shape.kind == "sphere":
        geom, up = coal.Sphere(float(shape.radius)), float(shape.radius)
    else:
        raise ValueError(f"unknown shape kind {shape.kind!r}")
    local = pose_matrix(Pose(shape.at.x, shape.at.y, shape.at.yaw, shape.at.z + up))
    return geom, parent @ local


def arm_solids(body: ArticulatedBody, q, key, part: str | None = None) -> Solids:
    """The arm `body` at configuration q as Solids: all its geometry, or only its `part`
    ("held": the grasped object's, "body": the rest)."""
    keep = (lambda p: True) if part is None else \
        (lambda p: (p.name in body.grasped) == (part == "held"))
    return Solids(key, [(p.obj.collisionGeometry(), _matrix(p.obj.getTransform())) for p in body.placed(q) if keep(p)])


def _matrix(tf: coal.Transform3s) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = tf.getRotation(), tf.getTranslation()
    return T


def placed_solids(shapes, pose: Pose | None) -> list[tuple[coal.CollisionGeometry, np.ndarray]]:
    """(coal geometry, world 4x4) of a context entry: scene shapes at a pose (an object: in 3D),
    a mobile base's Extruded shapes (vertical prisms, PRISM_HEIGHT tall about z = 0), or Solids
    as they are."""
    if isinstance(shapes, Solids):
        return list(shapes.items)
    if isinstance(shapes, Extruded):
        out = []
        for sh in shapes:
            x, y, yaw = compose(pose.xyyaw(), sh.at.xyyaw())
            geom = coal.Box(float(sh.size[0]), float(sh.size[1]), PRISM_HEIGHT) if sh.kind == "box" else \
                coal.Cylinder(float(sh.radius), PRISM_HEIGHT)
            out.append((geom, pose_matrix(Pose(x, y, yaw, 0.0))))
        return out
    parent = pose_matrix(pose)
    return [solid(sh, parent) for sh in shapes]


def load_arm(scene: Scene, robot: Robot) -> ArticulatedBody:
    """The planner's body of a scene arm; a problem with its files is reported at its key."""
    arm = robot.arm
    b = arm.base
    try:
        return load_articulated(arm.robot, joints=arm.joints, ee=arm.ee, fixed=dict(arm.fixed),
                                base=[b.x, b.y, b.z, 0.0, 0.0, b.yaw],
                                srdf=str(arm.srdf) if arm.srdf is not None else None,
                                package_dirs=[str(d) for d in arm.package_dirs], convex=True)
    except InputError as e:
        raise InputError(e.message, file=scene.path, key=f"robots.{robot.name}.arm",
                         line=scene.lines.get(f"robots.{robot.name}")) from None


def ee_object_transform(grasp: GraspFamily) -> np.ndarray:
    """The object's frame in the end-effector frame for a top grasp: `height` along the
    end-effector's z (which points down), the object upright (a half turn about x)."""
    T = np.diag([1.0, -1.0, -1.0, 1.0])
    T[2, 3] = grasp.height
    return T


def grasp_target(site: Placement, grasp: GraspFamily) -> Target:
    """The top-grasp family at a placement: any rotation about the vertical through the object."""
    T = pose_matrix(site.pose) @ np.linalg.inv(ee_object_transform(grasp))
    return Target(T, axis=(0.0, 0.0, 1.0), point=T[:3, 3])


def holding(body: ArticulatedBody, obj: MovableObject, grasp: GraspFamily) -> ArticulatedBody:
    """The arm carrying the object in its top grasp (transfer roadmaps)."""
    sh = obj.turning_shape()
    if sh is not None:
        raise InputError(f"a top grasp holds objects symmetric about their vertical axis (cylinders and "
                         f"spheres centred on it); object {obj.name} has a {sh.kind} at "
                         f"({sh.at.x:g}, {sh.at.y:g})")
    T_eo = ee_object_transform(grasp)
    for k, sh in enumerate(obj.shapes):
        geom, T = solid(sh, T_eo)
        body = body.with_grasped(geom, T, name=f"held_{obj.name}_{k}")
    return body


def joint_reach(body: ArticulatedBody) -> float:
    """sqrt(sum_i R_i^2) of the module's argument: the most any point of the body (and what it
    holds) moves per unit of joint-space distance on a straight segment."""
    model, geoms = body.model, body.geometry.geometryObjects
    sq = 0.0
    for j in range(1, model.njoints):
        if "Prismatic" in model.joints[j].shortname() or "P" == model.joints[j].shortname()[-1:]:
            sq += 1.0
            continue
        best = 0.0
        for g in geoms:
            chain, k = [], g.parentJoint
            while k > j:
                chain.append(k)
                k = model.parents[k]
            if k != j:
                continue  # not beyond joint j
            g.geometry.computeLocalAABB()
            offset = sum(float(np.linalg.norm(model.jointPlacements[c].translation)) for c in chain)
            local = g.placement.translation + g.placement.rotation @ np.asarray(g.geometry.aabb_center)
            best = max(best, offset + float(np.linalg.norm(local)) + float(g.geometry.aabb_radius))
        sq += best * best
    return math.sqrt(sq)


SPHERE_TOL = 1e-9  # m: rounding room of the context checks' broad phase
CHUNK = 8  # consecutive configurations the context checks' broad phase takes at once


def _sphere(geom: coal.CollisionGeometry) -> tuple[np.ndarray, float]:
    """Centre (in the geometry's frame) and radius of a sphere holding the geometry."""
    geom.computeLocalAABB()
    return np.asarray(geom.aabb_center, dtype=float), float(geom.aabb_radius)


def _world_sphere(g: pin.GeometryObject) -> tuple[np.ndarray, float]:
    """A sphere holding a geometry fixed in the world (its placement is its world pose)."""
    c, r = _sphere(g.geometry)
    return g.placement.rotation @ c + g.placement.translation, r


class ArmChecks:
    """Static validity (self and static obstacles) and contacts with a context's movable things,
    both with a security margin; the same interface as collision.StaticChecker (`is_valid`) and
    collision.ContextChecker (`part_hits`, `any_hit`). Parts: 'held' for the carried object's
    geometry, 'body' for the arm's. One pinocchio Data each: one instance per thread."""

    def __init__(self, body: ArticulatedBody, obstacles: Sequence[tuple[coal.CollisionGeometry, np.ndarray]],
                 margin: float):
        self.body, self.margin = body, float(margin)
        self.model = body.model
        self._data = self.model.createData()
        gos = body.geometry.geometryObjects
        self._moving = [k for k, g in enumerate(gos) if g.parentJoint != 0]
        self._part = {k: ("held" if gos[k].name in body.grasped else "body") for k in self._moving}
        gm = body.geometry.copy()
        self_pairs = [(p.first, p.second) for p in gm.collisionPairs]
        gm.removeAllCollisionPairs()
        for i, (geom, T) in enumerate(obstacles):
            gid = gm.addGeometryObject(pin.GeometryObject(f"obstacle_{i}", 0, se3(T), geom))
            for k in self._moving:
                gm.addCollisionPair(pin.CollisionPair(k, gid))
        for i, j in self_pairs:
            gm.addCollisionPair(pin.CollisionPair(i, j))
        self._static = (gm, self._data_of(gm))
        # pinocchio's broad phase (a dynamic AABB tree over the geometries) decides the static
        # check about 2x faster than pair by pair; it honours the security margin (same verdicts
        # on every configuration tried: tests/test_arm_planning.py). Not the tree's "Array"
        # variant: with two obstacles or more it answers right on its first call only (pinocchio
        # 4.1.0: 70 of 1,500 configurations beside a post called free)
        self._broad = pin.BroadPhaseManager_DynamicAABBTreeCollisionManager(self.model, *self._static)
        self._contexts: dict[tuple, tuple] = {}
        # a sphere about each moving geometry's frame origin holding it (the context checks' broad phase)
        self._joint_reach = joint_reach(body)
        self._reach = np.array([_sphere(gos[k].geometry)[1] + float(np.linalg.norm(_sphere(gos[k].geometry)[0]))
                                for k in self._moving])

    def _data_of(self, gm: pin.GeometryModel) -> pin.GeometryData:
        gd = gm.createData()
        for req in gd.collisionRequests:
            req.security_margin = self.margin
        return gd

    def is_valid(self, *q) -> bool:
        return not pin.computeCollisions(self.model, self._data, self._broad, np.array(q, dtype=float), True)

    def is_valid_pairwise(self, *q) -> bool:
        """`is_valid` pair by pair, without the broad phase (the reference it is tested against)."""
        gm, gd = self._static
        return not pin.computeCollisions(self.model, self._data, gm, gd, np.array(q, dtype=float), True)

    def all_valid(self, configs) -> bool:
        return all(self.is_valid(*q) for q in np.asarray(configs, dtype=float).tolist())

    def _context(self, others) -> tuple:
        """Others: (name, scene shapes, pose), or (name, Solids, None) for another arm."""
        key = tuple((name, shapes if isinstance(shapes, Solids) else tuple(shapes), pose)
                    for name, shapes, pose in others)
        ctx = self._contexts.get(key)
        if ctx is None:
            gm = pin.GeometryModel()
            gos = self.body.geometry.geometryObjects
            for k in self._moving:
                gm.addGeometryObject(pin.GeometryObject(gos[k]))
            names, owners = [], []
            for name, shapes, pose in others:
                for geom, T in placed_solids(shapes, pose):
                    gid = gm.addGeometryObject(pin.GeometryObject(f"other_{len(names)}", 0, se3(T), geom))
                    names.append(name)
                    owners.append(gid)
            pairs = []
            for a in range(len(self._moving)):
                for n, gid in enumerate(owners):
                    gm.addCollisionPair(pin.CollisionPair(a, gid))
                    pairs.append((self._part[self._moving[a]], names[n]))
            spheres = [_world_sphere(gm.geometryObjects[gid]) for gid in owners]
            centres = np.array([c for c, _ in spheres], dtype=float).reshape(-1, 3)
            radii = np.array([r for _, r in spheres], dtype=float)
            ctx = (gm, self._data_of(gm), pairs, centres, radii)
            if len(self._contexts) >= 256:
                self._contexts.clear()
            self._contexts[key] = ctx
        return ctx

    def _scan(self, configs, others, first_only: bool) -> dict[str, set[str]]:
        hits: dict[str, set[str]] = {"body": set(), "held": set()} if self.body.grasped else {"body": set()}
        q = np.asarray(configs, dtype=float).reshape(-1, self.model.nq)
        if not len(q) or not others:
            return hits
        gm, gd, pairs, centres, radii = self._context(others)
        n_other, n_moving = len(radii), len(self._moving)
        reach = (self._reach[:, None] + radii[None, :] + self.margin + SPHERE_TOL)  # (moving, others)
        reach2 = reach * reach
        for c0 in range(0, len(q), CHUNK):
            chunk = q[c0:c0 + CHUNK]
            # broad phase, per run of consecutive configurations: the pairs whose bounding spheres
            # (the others' about their centres, each moving geometry's about its frame origin at
            # the run's first configuration, grown by how far any point can move within the run:
            # the joint-space bound of the module docstring) come within the margin; coal then
            # decides those pairs only, configuration by configuration: the verdicts of checking
            # every pair everywhere, with far fewer calls
            pin.updateGeometryPlacements(self.model, self._data, gm, gd, chunk[0])
            oMg = gd.oMg
            origins = np.array([oMg[a].translation for a in range(n_moving)])
            d = origins[:, None, :] - centres[None, :, :]
            if len(chunk) > 1:
                r = reach + self._joint_reach * math.sqrt(float(((chunk - chunk[0]) ** 2).sum(axis=1).max()))
                close = np.einsum("ijk,ijk->ij", d, d) <= r * r
            else:
                close = np.einsum("ijk,ijk->ij", d, d) <= reach2
            if not close.any():
                continue
            candidates = [int(a) * n_other + int(n) for a, n in zip(*np.nonzero(close))]
            for i, row in enumerate(chunk):
                if i:
                    pin.updateGeometryPlacements(self.model, self._data, gm, gd, row)
                for k in candidates:
                    part, name = pairs[k]
                    if name in hits[part]:
                        continue
                    if pin.computeCollision(gm, gd, k):
                        hits[part].add(name)
                        if first_only:
                            return hits
        return hits

    def part_hits(self, configs, others) -> dict[str, set[str]]:
        """{part: names of the others (name, shapes, pose) it touches at any of the configs}."""
        return self._scan(configs, others, first_only=False)

    def any_hit(self, configs, others) -> bool:
        return any(self._scan(configs, others, first_only=True).values())


def top_grasps(body: ArticulatedBody, site: Placement, grasp: GraspFamily, rng: np.random.Generator,
               valid, seed=None) -> list[tuple[float, ...]]:
    """Configurations holding an object at the site: `grasp.samples` rotations about the vertical
    (evenly spaced, random phase), up to `grasp.solutions` postures each, every one accepted by
    `valid(q)` (free for the arm alone and for the arm holding the object). The first descent of
    each starts at `seed` (the arm's start: postures like it), the others at random."""
    family = grasp_target(site, grasp)
    phase = rng.uniform(0.0, 2.0 * math.pi)
    out = []
    for k in range(grasp.samples):
        target = Target(family.member(phase + 2.0 * math.pi * k / grasp.samples))
        for q in solutions(body, target, rng, n=grasp.solutions, valid=valid, seed=seed):
            out.append(tuple(float(v) for v in q))
    return out


def approach(body: ArticulatedBody, q, lift: float, rng: np.random.Generator, valid) -> tuple[float, ...] | None:
    """A configuration near q with the end-effector `lift` higher, same orientation: a node from
    which a grasp is reached by a short, nearly vertical motion (None when none is found)."""
    T = body.ee_pose(q)
    T[2, 3] += lift
    found = solutions(body, Target(T), rng, n=1, attempts=3, seed=q, valid=valid)
    return tuple(float(v) for v in found[0]) if found else None


def is_top_grasp(body: ArticulatedBody, q, site: Placement, grasp: GraspFamily) -> bool:
    """Whether the end-effector at q is in the top-grasp family of the site."""
    T = body.ee_pose(q)
    want = grasp_target(site, grasp)
    W = want.nearest(T)
    if np.linalg.norm(T[:3, 3] - W[:3, 3]) > GRASP_POS_TOL * 10:
        return False
    c = (np.trace(W[:3, :3].T @ T[:3, :3]) - 1.0) / 2.0
    return math.acos(max(-1.0, min(1.0, c))) <= GRASP_ROT_TOL * 10
