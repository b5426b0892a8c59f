"""The validator's own arm: kinematics from the URDF's XML, 3D collision checks, the sampling bound.

Written from the URDF and the scene, not from the planner's arm (geometry/articulated.py, which
uses pinocchio): nothing here imports it, pinocchio or OMPL (tests/test_validate.py inspects the
imports). coal is used here and nowhere else in checker/, as the narrow-phase oracle only: "do
these two geometries, placed at these two world transforms, intersect?" (`coal.collide`), and to
read mesh files (`coal.MeshLoader`). What makes a check right or wrong is the validator's own: the
URDF tree, the forward kinematics and the composition of poses (numpy), which pairs are checked
(the collision rule below), where the scene's shapes stand (the 3D conventions below), the
bounding-sphere prefilter and the sampling of the motions between path states. A bug in the
planner's use of pinocchio, its pair lists or its resolution does not hide here; a bug inside
coal's primitive-primitive tests would (the planner uses the same library): that is the part
taken on trust.

Kinematics. Every <joint> of the URDF with its <origin xyz rpy> (fixed-axis roll, pitch, yaw:
R = Rz(yaw) Ry(pitch) Rx(roll)) and <axis> (default x). From the root link (the one link that is
no joint's child), placed at `Arm.base` (x, y, z, yaw about the world z), a child link's frame is
parent @ origin @ motion(value): a rotation about the axis (revolute, continuous) or a
translation along it (prismatic); fixed, floating and planar joints are rigid. Values: a moving
joint's from q (in `Arm.joints` order), a locked joint's from `Arm.fixed` (the loader's
locked_values: every locked 1-dof joint, a mimic one at its value there, as the planner locks
it), 0 for a locked joint it does not list (continuous). The end-effector frame `Arm.ee` is a link,
or a joint's child link (a joint's frame is its child's).

Collision geometry: each link's <collision> elements (origin; box, cylinder (URDF: centred, axis
z), sphere, capsule, mesh with scale). Mesh files: `package://pkg/rest` is looked up as
`dir/pkg/rest` (and `dir/rest` when `dir` is named pkg) in the package folders (`Arm.package_dirs`
plus the ones scene/robot_files.resolve adds, the planner's), `file://` and plain paths relative to
the URDF's folder.

3D conventions of the scene (arms; shapes of scene.model.Shape, pose `at` = (x, y, yaw, z) in the
parent frame): a shape's z is the height of its BASE (bottom face). A box of size (lx, ly, h) is
centred at (x, y, z + h/2) rotated by yaw, a cylinder (vertical axis) at (x, y, z + height/2), a
sphere at (x, y, z + radius). An obstacle's parent frame is its pose (x, y, z, yaw); an object's,
the pose (x, y, z, yaw) of the placement it stands on, or the frame it is carried in.

Top grasp (GraspFamily kind 'top', `height`): the end-effector's origin on the object's vertical
axis, `height` above the object frame's origin, its z axis pointing down, any rotation about the
vertical. Checked as |EE position - (site.x, site.y, site.z + height)| <= GRASP_POS_TOL and the
angle between the EE's z axis and world -z <= GRASP_ANGLE_TOL. A take fixes the object in the EE
frame (T_ee_obj = inverse(T_ee(q)) @ T_world_obj); carried, the object is T_ee(q) @ T_ee_obj.

The collision rule (per path state, and at samples between states):
1. joint limits (`Arm.lower/upper`, within LIMIT_TOL) at every path state;
2. self-collision: pairs of collision geometries on links of two different rigid bodies (links
   joined by fixed or locked joints form one body), minus pairs of links adjacent in the URDF
   (parent and child of one joint) and the SRDF's disable_collisions pairs. Without an SRDF
   (`Arm.srdf is None`) there is no self-collision check: the validator has no list of the pairs
   that always touch (the planner estimates one by sampling; an estimate is not a rule);
3. geometry that moves with some moving joint vs the static obstacles and the objects standing on
   their sites. Geometry rigid with the world (the base links) is not checked against the
   obstacles or the placed objects (the scene places the base: an arm on a table touches it); it
   is checked for self-collision (rule 2) and against the carried object (rule 4);
4. the carried object vs the obstacles, the placed objects except those the replay exempts (the
   held-above rule of validate.py), and the arm's links except those on the end-effector's rigid
   body (the hand and the fingers hold it);
5. the other arms (`Placed`, `ArmModel.placed`): the geometry that moves with a moving joint
   and the carried object vs every geometry of every other arm (its links, the base's included)
   and what that arm carries, where they stand (the sequential replay) or where they are at that
   instant (the schedule's replay in time, checker/schedule.py). The held-above exemptions are
   about objects and never apply to an arm: no link passes through another arm or its load. One
   exception, the collision rule's third case: two carried objects just taken from two levels of
   one column are not checked against each other. This arm's geometry rigid with the world is not
   the mover's here (it does not move): another arm's moving links meet it when that arm is the
   mover, and two bases are where the scene puts them (never checked against each other);
6. contact is collision: coal with no security margin and a GJK tolerance of 1e-10 (its default
   1e-6 counts gaps below a micrometre as contact). An arm is not bounded by the workspace
   rectangle (the scene places its base);
7. mobile bases (robots without `arm`, docs/scene-format.md): to an arm, a mobile base and what
   it carries are vertical prisms, each primitive of its footprint (and of its load, at the grasp)
   occupying its planar outline (checker/planar.py `Part`: a box's rectangle, a disc) at every
   height; the arm is its links and its load in 3D. Every geometry of the arm (its base's too) and
   its load vs every prism of every mobile base where it stands (an arm's motion, take and put:
   `first_hit(..., bases=...)`), and every prism of a mobile base vs every geometry of every arm
   and its load where it stands (a base's motion, take and put: `prism_first_hit`). The held-above
   exemption of two objects just taken from two levels of one column holds between an arm's load
   and a base's as between two arms' (rule 5); nothing else is exempt. A prism is a coal.Box(lx,
   ly, PRISM_HEIGHT) or coal.Cylinder(r, PRISM_HEIGHT) centred at z = 0 (`prisms`). That is the
   rule exactly, not an approximation: the tall solid is the infinite prism cut to |z| <= 500 m,
   and a geometry lying within that slab meets the one iff it meets the other. Each geometry is
   within its bounding sphere, and the check refuses (InputError) a sphere that reaches beyond
   |z| = 500 m (an arm's links are within a few metres of the floor). The prefilter of a prism is
   its planar bounding circle against the geometry's sphere in the plane (a sphere meets the
   vertical cylinder over that circle iff their centres are within the sum of the radii in x, y).
A motion (validate.py `_Replay.arm_motion`) is checked in this order, the first failure reported:
path states of len(joints) finite numbers ('format'); path[0] at the arm's configuration within
JOINT_TOL ('continuity'); the limits of every state ('kinematics'); collisions at the samples up
to the first jump ('collision'); a jump of more than MAX_JOINT_STEP in a joint between two states
('continuity'); the last state at the goal position: the start configuration (within JOINT_TOL)
or a top grasp of the position's object on its site ('endpoint'). A take and a put check the top
grasp of the site at the arm's configuration ('endpoint'), then the arm there (unladen for a take,
with its load for a put) against the other arms (rule 5, 'collision').

Sampling bound. Between two path states the configuration is interpolated linearly,
q(s) = a + s (b - a). A point p on the arm (or on the carried object) moves with velocity
sum_i dq_i/ds * (u_i x (p - o_i)) for a revolute joint i (axis u_i through the joint origin o_i)
and dq_i/ds * u_i for a prismatic one, over the moving joints i between the root and p. So along
a sub-step of Delta q it moves at most sum_i R_i |Delta q_i|, where R_i = 1 for a prismatic joint
and, for a revolute one, any upper bound of |p - o_i| over the configurations and over the points
beyond joint i. By the triangle inequality along the chain from joint i to p's link L,
|p - o_i| <= sum_k (|xyz_k| + travel_k) + rho, with k the joints after i on the way to L, xyz_k
their origin offsets, travel_k the largest |value| of a prismatic one (0 otherwise), and rho the
largest distance of a point of the geometry from L's origin (a mesh's farthest vertex; a
primitive's centre offset plus its bounding radius; the carried object's shapes from the EE
link's origin through T_ee_obj). Each step is cut into m = ceil(sum_i R_i |Delta q_i| / resolution)
equal pieces, so no point of any moving geometry or of the load moves more than `resolution`
between two checked samples. The other arms stand still during a motion of the sequential replay,
so this bounds how far any point of one moves relative to any point of another, too (in time,
checker/schedule.py says how both arms' samples are merged).

Prefilter: a pair is handed to coal only where the geometries' bounding spheres overlap (a static
geometry: its sphere against the static's axis-aligned box; a prism: as in rule 7), with a margin
of 1e-9 m: a sphere holds its geometry, so the prefilter never hides a collision.

A mobile base's motion (validate.py) is sampled as the planar replay samples it (no point of its
footprint or load moves more than `resolution` in the plane between two samples); a prism moves
as its outline does, and the arms stand still meanwhile (in time too: no mobile base acts while
an arm moves, checker/schedule.py), so the bound holds for the pair.
"""
from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import coal
import numpy as np

from ..errors import InputError
from ..scene.model import Arm, Pose, Shape
from .planar import Part, compose
from ..scene.robot_files import read_srdf_disabled, resolve

LIMIT_TOL = 1e-9  # rad or m: joint limits
JOINT_TOL = 1e-6  # rad or m: a path starts at (or ends at) a configuration
GRASP_POS_TOL = 1e-4  # m: the end-effector on the grasp point
GRASP_ANGLE_TOL = 1e-3  # rad: its z axis from straight down
MAX_JOINT_STEP = 0.25  # rad (or m) per joint between consecutive path states
PREFILTER_MARGIN = 1e-9  # m
GJK_TOLERANCE = 1e-10
PRISM_HEIGHT = 1000.0  # m: a mobile base's prism, centred at z = 0 (rule 7)


# --- poses -------------------------------------------------------------------------------------

def rpy_matrix(r: float, p: float, y: float) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw: Rz(y) Ry(p) Rx(r)."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def transform(R: np.ndarray | None = None, t=(0.0, 0.0, 0.0)) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    T[:3, 3] = t
    return T


def pose_matrix(p: Pose, dz: float = 0.0) -> np.ndarray:
    """A scene pose (x, y, z, yaw about z) as a 4x4, raised by dz."""
    c, s = math.cos(p.yaw), math.sin(p.yaw)
    return transform(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), (p.x, p.y, p.z + dz))


def _axis_motion(kind: str, axis: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(N, 4, 4) motions of a joint for values v (N,)."""
    n = len(v)
    M = np.zeros((n, 4, 4))
    M[:, 3, 3] = 1.0
    if kind in ("revolute", "continuous"):
        x, y, z = axis
        K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
        s, c = np.sin(v)[:, None, None], np.cos(v)[:, None, None]
        M[:, :3, :3] = np.eye(3) + s * K + (1.0 - c) * (K @ K)
    elif kind == "prismatic":
        M[:, :3, :3] = np.eye(3)
        M[:, :3, 3] = v[:, None] * axis
    else:
        M[:, :3, :3] = np.eye(3)
    return M


def tilt(T: np.ndarray) -> float:
    """Angle (rad) between a frame's z axis and world -z."""
    return math.atan2(math.hypot(T[0, 2], T[1, 2]), -T[2, 2])


def fmt_q(q) -> str:
    return "(q=[" + ", ".join(f"{v:.4f}" for v in q) + "])"


# --- the URDF ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Joint:
    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray  # 4x4, in the parent link's frame
    axis: np.ndarray  # unit, in the joint frame


@dataclass
class Geom:
    """One collision geometry: its link, its pose in the link frame, the coal shape, a bounding
    sphere (centre in the geometry's frame, radius) and rho, the farthest any of its points is
    from the link's origin."""

    label: str
    link: str
    local: np.ndarray
    shape: object
    center: np.ndarray
    radius: float
    rho: float


def _floats(e, attr: str, n: int | None, default, urdf: Path, what: str) -> tuple[float, ...]:
    text = e.get(attr) if e is not None else None
    if text is None:
        if default is None:
            raise InputError(f"{what}: attribute '{attr}' was expected", file=urdf)
        return tuple(default)
    try:
        v = tuple(float(t) for t in text.split())
    except ValueError:
        raise InputError(f"{what}: numbers were expected in '{attr}', got {text!r}", file=urdf) from None
    if n is not None and len(v) != n:
        raise InputError(f"{what}: {n} numbers were expected in '{attr}', got {text!r}", file=urdf)
    return v


def _origin(e, urdf: Path, what: str) -> np.ndarray:
    o = e.find("origin") if e is not None else None
    xyz = _floats(o, "xyz", 3, (0.0, 0.0, 0.0), urdf, what)
    rpy = _floats(o, "rpy", 3, (0.0, 0.0, 0.0), urdf, what)
    return transform(rpy_matrix(*rpy), xyz)


def _mesh_path(filename: str, urdf: Path, dirs) -> Path:
    if filename.startswith("package://"):
        rest = filename[len("package://"):]
        pkg, _, tail = rest.partition("/")
        for d in dirs:
            for p in (Path(d) / rest, Path(d) / tail if Path(d).name == pkg else None):
                if p is not None and p.is_file():
                    return p
        raise InputError(f"mesh {filename!r} was expected in one of the package folders "
                         f"{', '.join(map(os.fspath, dirs))}", file=urdf)
    if filename.startswith("file://"):
        filename = filename[len("file://"):]
    p = Path(filename)
    p = p if p.is_absolute() else urdf.parent / p
    if not p.is_file():
        raise InputError(f"mesh {filename!r} was expected at {p}", file=urdf)
    return p


def _urdf_geometry(link: str, c, urdf: Path, dirs) -> Geom | None:
    what = f"link {link!r} <collision>"
    local = _origin(c, urdf, what)
    g = c.find("geometry")
    if g is None or len(g) == 0:
        raise InputError(f"{what}: a <geometry> was expected", file=urdf)
    e = g[0]
    center = np.zeros(3)
    if e.tag == "box":
        size = _floats(e, "size", 3, None, urdf, what)
        shape, radius = coal.Box(*size), 0.5 * math.hypot(*size)
    elif e.tag == "cylinder":
        r, length = _floats(e, "radius", 1, None, urdf, what)[0], _floats(e, "length", 1, None, urdf, what)[0]
        shape, radius = coal.Cylinder(r, length), math.hypot(r, 0.5 * length)
    elif e.tag == "sphere":
        r = _floats(e, "radius", 1, None, urdf, what)[0]
        shape, radius = coal.Sphere(r), r
    elif e.tag == "capsule":
        r, length = _floats(e, "radius", 1, None, urdf, what)[0], _floats(e, "length", 1, None, urdf, what)[0]
        shape, radius = coal.Capsule(r, length), r + 0.5 * length
    elif e.tag == "mesh":
        scale = _floats(e, "scale", None, (1.0, 1.0, 1.0), urdf, what)
        scale = scale * 3 if len(scale) == 1 else scale
        if len(scale) != 3:
            raise InputError(f"{what}: one or three numbers were expected in 'scale'", file=urdf)
        path = _mesh_path(e.get("filename", ""), urdf, dirs)
        try:
            shape = coal.MeshLoader().load(os.fspath(path), np.array(scale, dtype=float))
        except Exception as err:  # coal: unreadable mesh
            raise InputError(f"{what}: the mesh {path} could not be read: {err}", file=urdf) from None
        v = np.array(shape.vertices(), dtype=float)
        if not len(v):
            return None
        center = 0.5 * (v.min(axis=0) + v.max(axis=0))
        radius = float(np.linalg.norm(v - center, axis=1).max())
        rho = float(np.linalg.norm(v @ local[:3, :3].T + local[:3, 3], axis=1).max())
        return Geom(f"link {link}", link, local, shape, center, radius, rho)
    else:
        raise InputError(f"{what}: box, cylinder, sphere, capsule or mesh was expected, got <{e.tag}>", file=urdf)
    rho = float(np.linalg.norm(local[:3, 3])) + radius
    return Geom(f"link {link}", link, local, shape, center, radius, rho)


def scene_geoms(shapes: tuple[Shape, ...], parent: np.ndarray, label: str) -> list[Geom]:
    """A scene entity's shapes as geometries in the frame `parent` (4x4) is given in: `local` is
    the shape's centre pose in that frame (the 3D conventions above)."""
    out = []
    for s in shapes:
        if s.kind == "box":
            shape, half, radius = coal.Box(*s.size), 0.5 * s.size[2], 0.5 * math.hypot(*s.size)
        elif s.kind == "cylinder":
            shape, half = coal.Cylinder(s.radius, s.height), 0.5 * s.height
            radius = math.hypot(s.radius, half)
        else:
            shape, half, radius = coal.Sphere(s.radius), s.radius, s.radius
        local = parent @ pose_matrix(s.at, half)
        out.append(Geom(label, "", local, shape, np.zeros(3), radius, float(np.linalg.norm(local[:3, 3])) + radius))
    return out


@dataclass
class Static:
    """A geometry at rest in the world: label, whether the carried object is exempt from it, the
    coal shape, its pose (4x4) and axis-aligned bounds."""

    label: str
    exempt: bool
    shape: object
    T: np.ndarray
    lo: np.ndarray
    hi: np.ndarray


def statics(shapes: tuple[Shape, ...], parent: np.ndarray, label: str, exempt: bool = False) -> list[Static]:
    """A scene entity's shapes standing in the world at `parent` (4x4: a scene pose, or where an
    arm put an object down, which may lean by the grasp tolerance)."""
    out = []
    for g, s in zip(scene_geoms(shapes, parent, label), shapes):
        R = g.local[:3, :3]
        if s.kind == "box":
            ext = np.abs(R) @ (0.5 * np.array(s.size))
        elif s.kind == "cylinder":  # axis a: its caps' discs and ends
            a = R[:, 2]
            ext = s.radius * np.sqrt(np.maximum(0.0, 1.0 - a * a)) + 0.5 * s.height * np.abs(a)
        else:
            ext = np.full(3, s.radius)
        c = g.local[:3, 3]
        out.append(Static(label, exempt, g.shape, g.local, c - ext, c + ext))
    return out


@dataclass
class Placed:
    """Geometry of another body at each of the N checked samples (another arm's link or load, an
    object on its site in the schedule's replay): label, whether the mover's carried object is
    exempt from it, the coal shape, its world poses P (N or 1, 4, 4), its bounding sphere's world
    centres c (N or 1, 3) and radius, and `present` (N,) bool: the samples at which it is there
    (None: all of them). A `prism` (a mobile base's, rule 7) is bounded by the vertical cylinder
    of that radius about its axis (x, y of c), not by a sphere."""

    label: str
    exempt: bool
    shape: object
    P: np.ndarray
    c: np.ndarray
    radius: float
    present: np.ndarray | None = None
    prism: bool = False


def prisms(parts: list[tuple[str, Part, bool]], qs: np.ndarray, exempt_load: bool = False,
           present: np.ndarray | None = None) -> list[tuple[Placed, bool]]:
    """A mobile base's footprint and load as vertical prisms (rule 7) at its planar configurations
    qs (N or 1, 3): for each (label, planar part in the robot frame, whether it is the load), the
    prism as `Placed` (its load exempt for the mover's load when `exempt_load`) and that flag."""
    qs = np.atleast_2d(np.asarray(qs, dtype=float))
    out = []
    for label, part, load in parts:
        w = compose(qs, part.at)
        if part.kind == "box":
            hx, hy = part.half
            shape, radius = coal.Box(2.0 * hx, 2.0 * hy, PRISM_HEIGHT), math.hypot(hx, hy)
        else:
            shape, radius = coal.Cylinder(part.radius, PRISM_HEIGHT), part.radius
        c, s = np.cos(w[:, 2]), np.sin(w[:, 2])
        P = np.zeros((len(w), 4, 4))
        P[:, 0, 0], P[:, 0, 1], P[:, 1, 0], P[:, 1, 1] = c, -s, s, c
        P[:, 2, 2] = P[:, 3, 3] = 1.0
        P[:, 0, 3], P[:, 1, 3] = w[:, 0], w[:, 1]
        out.append((Placed(label, load and exempt_load, shape, P, P[:, :3, 3].copy(), radius, present, True), load))
    return out


def _near_prism(prism: Placed, c: np.ndarray, radius: float, label: str, n: int) -> np.ndarray:
    """(n,) bool: where a geometry's bounding sphere (centres c (n or 1, 3), radius) meets the
    vertical cylinder about `prism` in the plane; refused where the sphere reaches beyond the
    prism's height (then the tall solid would not be the prism: rule 7)."""
    pc = prism.c if len(prism.c) == n else np.broadcast_to(prism.c, (n, 3))
    c = c if len(c) == n else np.broadcast_to(c, (n, 3))
    near = np.hypot(c[:, 0] - pc[:, 0], c[:, 1] - pc[:, 1]) <= radius + prism.radius + PREFILTER_MARGIN
    if prism.present is not None:
        near &= prism.present
    if near.any() and float(np.max(np.abs(c[near, 2]))) + radius >= 0.5 * PRISM_HEIGHT:
        raise InputError(f"{label} reaches beyond {0.5 * PRISM_HEIGHT:g} m from z = 0, where the validator's "
                         f"prism of a mobile base ends ({prism.label})")
    return near


def prism_first_hit(movers: list[tuple[Placed, bool]], solids: list[Placed]):
    """A mobile base's prisms (`prisms`, at its N samples) against the arms' geometries (`Placed`:
    every link, the loads, at N samples or standing): the earliest sample at which a prism touches
    one, (sample, prism label, other label, the other), or None. The mover's load is not checked
    against an exempt geometry (the held-above rule)."""
    if not movers or not solids:
        return None
    n = len(movers[0][0].P)
    best, found = n, None
    for prism, load in movers:
        for other in solids:
            if load and other.exempt:
                continue
            near = _near_prism(prism, other.c, other.radius, other.label, n)
            if other.present is not None:
                near &= other.present
            Q = other.P if len(other.P) == n else np.broadcast_to(other.P, (n, 4, 4))
            for k in np.flatnonzero(near[:best]):
                if intersect(prism.shape, prism.P[int(k)], other.shape, Q[int(k)]):
                    best, found = int(k), (int(k), prism.label, other.label, other)
                    break
    return found


def placed_shapes(shapes: tuple[Shape, ...], parent: np.ndarray, label: str, exempt: bool = False,
                  present: np.ndarray | None = None) -> list[Placed]:
    """A scene entity's shapes standing in the world at `parent` (4x4), as `Placed` (the schedule's
    replay: an object on its site at some of the samples)."""
    return [Placed(label, exempt, g.shape, g.local[None], g.local[None, :3, 3], g.radius, present)
            for g in scene_geoms(shapes, parent, label)]


def _tf(T: np.ndarray):
    return coal.Transform3s(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


_REQUEST = coal.CollisionRequest()
_REQUEST.security_margin = 0.0
_REQUEST.gjk_tolerance = GJK_TOLERANCE


def intersect(a, Ta: np.ndarray, b, Tb: np.ndarray) -> bool:
    """coal's verdict: do shapes a and b at world poses Ta and Tb touch or overlap?"""
    return bool(coal.collide(a, _tf(Ta), b, _tf(Tb), _REQUEST, coal.CollisionResult()))


class ArmModel:
    """One arm of the scene as the validator sees it (build with `arm_model`).

    Attributes: `joints` (moving, in q order), `lower`, `upper`, `ee_link`, `geoms` (every
    collision geometry), `moving` (indices of those that move with a moving joint), `self_pairs`
    (geometry index pairs of rule 2), `ee_body` (the end-effector's rigid body), `radius` (R_i of
    the sampling bound, per moving joint, without a load)."""

    def __init__(self, arm: Arm, name: str):
        self.arm, self.name = arm, name
        urdf = Path(arm.urdf)
        try:
            root = ET.parse(urdf).getroot()
        except (ET.ParseError, OSError) as e:
            raise InputError(f"a URDF (XML) file was expected: {e}", file=urdf) from None
        dirs = resolve(arm.robot, None, arm.package_dirs)[-1]
        links = [e.get("name") for e in root.findall("link")]
        joints: dict[str, Joint] = {}
        for j in root.findall("joint"):
            p, c = j.find("parent"), j.find("child")
            if p is None or c is None:
                raise InputError(f"joint {j.get('name')!r}: <parent> and <child> were expected", file=urdf)
            axis = np.array(_floats(j.find("axis"), "xyz", 3, (1.0, 0.0, 0.0), urdf, f"joint {j.get('name')!r}"))
            if np.linalg.norm(axis) > 0:
                axis = axis / np.linalg.norm(axis)
            joints[j.get("name")] = Joint(j.get("name"), j.get("type", ""), p.get("link"), c.get("link"),
                                          _origin(j, urdf, f"joint {j.get('name')!r}"), axis)
        children = {j.child for j in joints.values()}
        roots = [n for n in links if n not in children]
        if len(roots) != 1:
            raise InputError(f"a URDF tree with one root link was expected, got roots {roots}", file=urdf)
        self.root = roots[0]
        by_parent: dict[str, list[Joint]] = {}
        for j in joints.values():
            by_parent.setdefault(j.parent, []).append(j)
        self.order: list[Joint] = []  # parents before children
        stack = [self.root]
        while stack:
            link = stack.pop()
            for j in by_parent.get(link, []):
                self.order.append(j)
                stack.append(j.child)
        self.urdf_joints = joints
        self.joints = tuple(arm.joints)
        self.index = {n: i for i, n in enumerate(self.joints)}
        self.lower, self.upper = np.array(arm.lower, dtype=float), np.array(arm.upper, dtype=float)
        self.fixed = dict(arm.fixed)
        self.base = pose_matrix(arm.base)
        # constant transforms of the rigid joints (fixed, locked)
        self.const = {j.name: j.origin @ _axis_motion(j.kind, j.axis, np.array([self.fixed.get(j.name, 0.0)]))[0]
                      for j in self.order if j.name not in self.index}
        self.ee_link = arm.ee if arm.ee in links else joints[arm.ee].child
        # rigid bodies: each link's nearest moving joint towards the root (None: the world's)
        up = {j.child: j for j in joints.values()}
        self.body: dict[str, str | None] = {}
        self.chain: dict[str, list[Joint]] = {}  # joints from the root to each link
        for link in links:
            path, at = [], link
            while at in up:
                path.append(up[at])
                at = up[at].parent
            path.reverse()
            self.chain[link] = path
            moving = [j.name for j in path if j.name in self.index]
            self.body[link] = moving[-1] if moving else None
        self.ee_body = self.body[self.ee_link]
        # geometry
        self.geoms: list[Geom] = []
        for le in root.findall("link"):
            for c in le.findall("collision"):
                g = _urdf_geometry(le.get("name"), c, urdf, dirs)
                if g is not None:
                    self.geoms.append(g)
        self.moving = [k for k, g in enumerate(self.geoms) if self.body[g.link] is not None]
        self.self_pairs: list[tuple[int, int]] = []
        if arm.srdf is not None:
            disabled = read_srdf_disabled(Path(arm.srdf))
            adjacent = {frozenset((j.parent, j.child)) for j in joints.values()}
            for a in range(len(self.geoms)):
                for b in range(a + 1, len(self.geoms)):
                    la, lb = self.geoms[a].link, self.geoms[b].link
                    pair = frozenset((la, lb))
                    if self.body[la] != self.body[lb] and pair not in adjacent and pair not in disabled:
                        self.self_pairs.append((a, b))
        self.radius = self.sweep_radii([(g.link, g.rho) for g in self.geoms])

    # -- kinematics -------------------------------------------------------------------------------
    def link_poses(self, qs) -> dict[str, np.ndarray]:
        """World poses (N, 4, 4) of every link at configurations qs (N, len(joints))."""
        qs = np.atleast_2d(np.asarray(qs, dtype=float))
        n = len(qs)
        T = {self.root: np.broadcast_to(self.base, (n, 4, 4))}
        for j in self.order:
            i = self.index.get(j.name)
            M = j.origin @ _axis_motion(j.kind, j.axis, qs[:, i]) if i is not None else self.const[j.name]
            T[j.child] = T[j.parent] @ M
        return T

    def ee_pose(self, q) -> np.ndarray:
        """World pose (4x4) of the end-effector frame at q."""
        return self.link_poses(q)[self.ee_link][0].copy()

    def frame_pose(self, q, frame: str) -> np.ndarray:
        """World pose (4x4) of a link, or of a joint (its child link's frame), at q."""
        link = frame if frame in self.chain else self.urdf_joints[frame].child
        return self.link_poses(q)[link][0].copy()

    # -- the sampling bound -----------------------------------------------------------------------
    def sweep_radii(self, points: list[tuple[str, float]]) -> np.ndarray:
        """R_i per moving joint for geometry at (link, rho) (see the module docstring)."""
        R = np.zeros(len(self.joints))
        for link, rho in points:
            chain = self.chain[link]
            for k, j in enumerate(chain):
                i = self.index.get(j.name)
                if i is None:
                    continue
                if j.kind == "prismatic":
                    R[i] = max(R[i], 1.0)
                    continue
                reach = rho
                for later in chain[k + 1:]:
                    reach += float(np.linalg.norm(later.origin[:3, 3]))
                    if later.kind == "prismatic":
                        li = self.index.get(later.name)
                        reach += (max(abs(self.lower[li]), abs(self.upper[li])) if li is not None
                                  else abs(self.fixed.get(later.name, 0.0)))
                R[i] = max(R[i], reach)
        return R

    def held_radii(self, held: list[Geom]) -> np.ndarray:
        return self.sweep_radii([(self.ee_link, g.rho) for g in held])

    def samples(self, path: np.ndarray, last: int, resolution: float,
                held: list[Geom] = ()) -> tuple[np.ndarray, np.ndarray]:
        """Configurations along states 0..last such that no point of the arm or its load moves more
        than `resolution` between two, and their times (state i of n at i / n)."""
        R = np.maximum(self.radius, self.held_radii(list(held))) if held else self.radius
        n = max(len(path) - 1, 1)
        qs, ts = [], []
        for k in range(last):
            a, b = path[k], path[k + 1]
            m = max(1, math.ceil(float(R @ np.abs(b - a)) / resolution))
            s = np.arange(m) / m
            qs.append(a + s[:, None] * (b - a))
            ts.append((k + s) / n)
        qs.append(path[last:last + 1])
        ts.append(np.array([last / n]))
        return np.concatenate(qs), np.concatenate(ts)

    # -- collisions -------------------------------------------------------------------------------
    def placed(self, qs, held: list[Geom] = (), exempt_load: bool = False,
               present: np.ndarray | None = None, poses: dict | None = None) -> list[Placed]:
        """This arm at configurations qs (N, dim) as another arm's obstacle: every collision
        geometry (the base's too), labelled "link L of robot NAME", and the geometries it holds
        (`held`, from `carried`), those exempt for the mover's load when `exempt_load` (two objects
        held one above the other); `present` as in `Placed`; `poses`: link_poses(qs) if known."""
        poses = self.link_poses(qs) if poses is None else poses
        out = []
        for g in self.geoms:
            P = poses[g.link] @ g.local
            out.append(Placed(f"{g.label} of robot {self.name}", False, g.shape, P,
                              P[:, :3, :3] @ g.center + P[:, :3, 3], g.radius, present))
        for g in held:
            P = poses[self.ee_link] @ g.local
            out.append(Placed(g.label, exempt_load, g.shape, P, P[:, :3, :3] @ g.center + P[:, :3, 3],
                              g.radius, present))
        return out

    def carried(self, shapes: tuple[Shape, ...], T_ee_obj: np.ndarray, label: str) -> list[Geom]:
        """An object's shapes held at T_ee_obj (4x4, object frame in the EE frame), as geometries
        of the end-effector link."""
        return [Geom(g.label, self.ee_link, g.local, g.shape, g.center, g.radius, g.rho)
                for g in scene_geoms(shapes, T_ee_obj, label)]

    def first_hit(self, qs: np.ndarray, world: list[Static], held: list[Geom] = (),
                  others: list[Placed] = (), own: bool = True, bases: list[Placed] = ()):
        """The earliest sample of qs (N, dim) at which the collision rule fails: (sample, part
        label, other label, the other: a Static, a Placed or this arm's (key, Geom, label)), or
        None. At one sample, the first failing pair in the order: arm vs world, load vs world, arm
        vs others (rule 5), load vs others, arm vs bases (rule 7: every geometry of the arm, the
        mobile bases' prisms from `prisms`), load vs bases, load vs arm, self-collision; without
        `own`, the last two are left out (checked already at these configurations)."""
        n = len(qs)
        poses = self.link_poses(qs)
        W = {}  # geometry key -> (N, 4, 4), world centres (N, 3)

        def placed(key, g: Geom):
            if key not in W:
                P = poses[g.link] @ g.local
                W[key] = (P, P[:, :3, :3] @ g.center + P[:, :3, 3])
            return W[key]

        arm = [(("arm", k), g, f"{g.label} of robot {self.name}") for k, g in enumerate(self.geoms)]
        load = [(("load", k), g, g.label) for k, g in enumerate(held)]
        pairs = []  # (mover, other): each (key, geom, label) or a Static
        for k in self.moving:
            pairs += [(arm[k], s) for s in world]
        for h in load:
            pairs += [(h, s) for s in world if not s.exempt]
        for k in self.moving:
            pairs += [(arm[k], o) for o in others]
        for h in load:
            pairs += [(h, o) for o in others if not o.exempt]
        for a in arm:
            pairs += [(a, b) for b in bases]
        for h in load:
            pairs += [(h, b) for b in bases if not b.exempt]
        if own:
            for h in load:
                pairs += [(h, a) for a in arm if self.body[a[1].link] != self.ee_body]
            pairs += [(arm[a], arm[b]) for a, b in self.self_pairs]
        best, found = n, None
        for (key, g, label), other in pairs:
            P, c = placed(key, g)
            if isinstance(other, Static):
                gap = np.maximum(0.0, np.maximum(other.lo - c, c - other.hi))
                near = np.einsum("ij,ij->i", gap, gap) <= (g.radius + PREFILTER_MARGIN) ** 2
                check = lambda k: intersect(g.shape, P[k], other.shape, other.T)
                name = other.label
            elif isinstance(other, Placed):
                Q, oc = other.P, other.c
                if len(Q) != n:  # standing still: one pose for every sample
                    Q, oc = np.broadcast_to(Q, (n, 4, 4)), np.broadcast_to(oc, (n, 3))
                if other.prism:
                    near = _near_prism(other, c, g.radius, label, n)
                else:
                    near = np.linalg.norm(c - oc, axis=1) <= g.radius + other.radius + PREFILTER_MARGIN
                    if other.present is not None:
                        near &= other.present
                check = lambda k: intersect(g.shape, P[k], other.shape, Q[k])
                name = other.label
            else:
                okey, og, name = other
                Q, oc = placed(okey, og)
                near = np.linalg.norm(c - oc, axis=1) <= g.radius + og.radius + PREFILTER_MARGIN
                check = lambda k: intersect(g.shape, P[k], og.shape, Q[k])
            for k in np.flatnonzero(near[:best]):
                if check(int(k)):
                    best, found = int(k), (int(k), label, name, other)
                    break
        return found


@lru_cache(maxsize=8)
def arm_model(arm: Arm, name: str) -> ArmModel:
    """The validator's model of robot `name`'s arm (built once per arm)."""
    return ArmModel(arm, name)
