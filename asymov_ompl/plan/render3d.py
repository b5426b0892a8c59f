"""3D pictures of an arm's plan (docs/pictures.md, "Arms (3D)"): a figure (PNG, matplotlib's
mplot3d, one panel per motion like the planar figure) and an animation of the whole plan in one
self-contained HTML file (MeshCat's static export: the viewer's JavaScript and every mesh are
inline, so the file opens in a browser without network).

Why apart from render.py: that module draws footprints in the plane at (x, y, yaw); an arm's
configuration is a joint vector, and its body, the objects and the obstacles are 3D. What is
shared is the replay of the plan (postprocess.world_replay: which action takes or puts what,
where each object stands) and the schedule's conventions (render.Timeline's, here in joint space).

Conventions (docs/scene-format.md, "Arms"): a shape's `z` is the height of its base in its parent
frame (a box of height h is centred h / 2 above it, a vertical cylinder likewise, a sphere one
radius above); an object's frame is its placement's pose (x, y, z, yaw), or, while carried, the
end-effector's pose times the transform fixed at the take, inv(ee_pose(q_take)) @ T_placement;
an obstacle's shapes hang on its pose. The arm is drawn with its collision geometry as the URDF
gives it (geometry/articulated.py without `convex`: the planner checks the meshes' hulls).

The clock: a document with a schedule (format asymov-plan/2) is animated on its times (a
motion's `times`, every action's t_start and t_end). Without one (format 1), the actions run one
after the other, on the planner's arm clock (plan/schedule.py): a step between two path states
lasts |dq| / speed (the joint-space distance, Euclidean, over the robot's `timing.speed` in rad/s),
an action without motion `timing.action`.
The animation has a keyframe at every instant where a path state is reached or an action ends.

Several arms: each is drawn in every panel and keyframe, in its own colours (ARM_COLOURS, in the
scene's order; one arm keeps ARM_FACE and ROBOT). A figure's motion panel shows the world before
the motion in the plan's order, the moving arm with its poses and end-effector path, the others'
bodies where they stand (holding what they hold), and names the moving arm (and any other that
moves meanwhile on the schedule). The animation replays every arm on the one clock: motions that
overlap in the schedule move their arms at once.

Mobile bases among arms (a planar robot: configurations (x, y, yaw), a footprint of boxes and
cylinders, radial grasps): its footprint's shapes extruded from the floor (z = 0) to their own
heights (a shape without a height, BASE_MIN_HEIGHT), at its pose; an object it carries has its
frame `reach` ahead of the reference point, turned with the base (as the planner's
Footprint.holding), at the height (z) of the placement it was taken from. Its motion panel
traces the reference point's path on the floor; the animation moves it on the one clock (format
1: motion_times, distance over `speed` or turn over `turn_rate`). Every robot, arm or base, has
its own colour in a scene of several.

Matplotlib's object API on the Agg canvas (no pyplot), as render.py; MeshCat is imported only to
write an .html (the `viewer` extra).
"""
from __future__ import annotations

import base64
import contextlib
import html as html_text
import importlib.util
import io
import math
from dataclasses import dataclass
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LightSource, to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from ..errors import AsymovError, InputError
from ..geometry.arm_body import pose_matrix
from ..geometry.articulated import ArticulatedBody, load_articulated
from ..scene.model import Pose, Scene, Shape, wrap_angle
from ..symbolic.effects import Compose, Decompose, Motion
from ..symbolic.task import SymbolicTask
from .files import atomic_path
from .postprocess import world_replay
from .plan_io import path_length
from .render import OBJECT_COLOURS, has_schedule, panel_boxes, step_title
from .schedule import motion_times

OUTPUTS = {".png": "figure", ".html": "MeshCat animation"}
VIEWER_INSTALL = "pip install 'asymov-ompl[viewer]'"
PANEL_W = 3.5  # inches per panel of the figure
PANEL_H = 3.0  # inches of 3D axes per panel
TITLE_H = 0.32  # inches above each panel for its title
LEGEND_H = 0.45  # inches for the legend row
COLS = 4  # panels per row at most
POSES = 5  # stick figures drawn along each motion
EE_SAMPLES = 160  # end-effector positions per motion curve at most
ELEV, AZIM = 28.0, -50.0  # the figure's view (degrees): from the front right, above the table
MARGIN = 0.06  # m around what the figure shows
ROBOT = "#222222"
ARM_FACE = "#c9ccd1"
# Several arms: each its own (body, lines) colours, in the scene's order; pale bodies, so that
# the objects' saturated colours stand out on them. One arm keeps (ARM_FACE, ROBOT).
ARM_COLOURS = [("#d6b8dd", "#6a2f7c"), ("#b9d6a3", "#2f6b1c"), ("#e0d29c", "#6e5c10"), ("#a9bfe0", "#1f4f8f"),
               ("#a9d9d6", "#11605c"), ("#e6b3b3", "#832222")]  # violet, green, sand, blue, teal, rose
OBSTACLE = "#e4e2dc"
STACK = "#999999"
CYLINDER_SIDES = 28
SPHERE_RINGS = 8
CAMERA = (0.95, -0.8, 0.6)  # the HTML's camera, world offset from the centre of the scene (m)
ZOOM_BASES = 1.1  # the figure's zoom with mobile bases (their floor is wide; arms alone: 1.2)
CAMERA_SPAN = 1.5  # m: with mobile bases, a scene wider than this has the camera further away in proportion
BASE_MIN_HEIGHT = 0.01  # m: a base's footprint shape without a height is drawn this high
FLOOR_Z = 0.002  # m: a base's path is traced this far above the floor


def has_arm(scene: Scene) -> bool:
    """Does the scene have an arm (drawn in 3D, by this module)?"""
    return any(r.arm is not None for r in scene.robots)


def output_kind(out: Path) -> str:
    """The extension of a file render_arm_plan can write, or an InputError saying what it can
    (and, for .html, how to install MeshCat when it is missing)."""
    ext = Path(out).suffix.lower()
    if ext not in OUTPUTS:
        raise InputError(f"cannot render a scene with an arm to '{Path(out).suffix or Path(out).name}': use .png "
                         "(figure) or .html (MeshCat animation, one self-contained file)", file=out)
    if ext == ".html" and viewer_missing():
        raise InputError(f"the .html animation of an arm's plan needs the meshcat package, which is not "
                         f"installed: {VIEWER_INSTALL}", file=out)
    return ext


def viewer_missing() -> bool:
    """Is MeshCat (the `viewer` extra) not installed?"""
    return importlib.util.find_spec("meshcat") is None


def render_arm_plan(doc: dict, scene: Scene, task: SymbolicTask, out: Path, dpi: int = 100) -> dict:
    """Write `out` (.png: the figure; .html: the MeshCat animation). Returns what was drawn:
    {"path", "size": (w, h) pixels, "panels", "titles", "arms"} for a figure, "arms" (also
    "robots": the same list) per panel {"moving": the robot whose motion it is or None, "also": the
    other robots moving meanwhile, "drawn": {robot: {"kind": "arm" or "base", "q", "colour",
    "triangles", "sticks" (an arm's stick figures, a base's outlines), "trail" (the mover's path
    points)}, a base's also "extent" ([lo, hi] corners of its drawn body, world), "held" (the object
    it carries or None) and "held_at" (its frame's position, or None)}};
    {"path", "bytes", "frames": keyframes, "times": their instants (s), "duration", "keys"} for an
    animation."""
    out = Path(out)
    ext = output_kind(out)
    world = ArmWorld(doc, scene, task)
    with atomic_path(out) as tmp:
        drawn = world.figure(tmp, dpi) if ext == ".png" else world.html(tmp)
    drawn["path"] = out
    if ext == ".html":
        drawn["bytes"] = out.stat().st_size
    return drawn


# --- geometry as triangles -------------------------------------------------------------------
def shape_frame(sh: Shape) -> np.ndarray:
    """The pose of a scene shape's centre in its parent frame (its `z` is the height of its base)."""
    up = {"box": 0.5 * sh.size[2], "cylinder": 0.5 * sh.height, "sphere": sh.radius}[sh.kind]
    return pose_matrix(Pose(sh.at.x, sh.at.y, sh.at.yaw, sh.at.z + up))


def outward(polys: np.ndarray) -> np.ndarray:
    """Polygons of a convex shape centred on the origin, each turned to face away from it (the
    figure's shading reads the normal from the vertex order)."""
    polys = np.array(polys, dtype=float)
    n = np.cross(polys[:, 1] - polys[:, 0], polys[:, 2] - polys[:, 0])
    inward = np.einsum("ij,ij->i", n, polys.mean(axis=1)) < 0
    polys[inward] = polys[inward][:, ::-1]
    return polys


def box_triangles(half) -> np.ndarray:
    quads = np.array(box_faces(half))
    return np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])


def cylinder_triangles(radius: float, half_length: float, n: int = CYLINDER_SIDES) -> np.ndarray:
    a = np.linspace(0.0, 2 * math.pi, n + 1)
    ring = np.stack([radius * np.cos(a), radius * np.sin(a)], axis=1)
    tris = []
    for k in range(n):
        (x0, y0), (x1, y1) = ring[k], ring[k + 1]
        lo0, lo1 = [x0, y0, -half_length], [x1, y1, -half_length]
        hi0, hi1 = [x0, y0, half_length], [x1, y1, half_length]
        tris += [[lo0, lo1, hi1], [lo0, hi1, hi0], [[0, 0, half_length], hi0, hi1], [[0, 0, -half_length], lo1, lo0]]
    return outward(tris)


def sphere_triangles(radius: float, rings: int = SPHERE_RINGS) -> np.ndarray:
    th = np.linspace(0.0, math.pi, rings + 1)
    ph = np.linspace(0.0, 2 * math.pi, 2 * rings + 1)
    P = radius * np.stack([np.sin(th)[:, None] * np.cos(ph), np.sin(th)[:, None] * np.sin(ph),
                           np.cos(th)[:, None] * np.ones_like(ph)], axis=-1)
    tris = []
    for i in range(rings):
        for j in range(2 * rings):
            a, b, c, d = P[i, j], P[i + 1, j], P[i + 1, j + 1], P[i, j + 1]
            tris += [[a, b, c], [a, c, d]]
    tris = np.array(tris, dtype=float)
    keep = np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1) > 1e-12 * radius ** 2
    return outward(tris[keep])  # (the poles' degenerate triangles dropped)


def shape_triangles(sh: Shape) -> np.ndarray:
    """(n, 3, 3) triangles of a scene shape in its parent frame."""
    if sh.kind == "box":
        local = box_triangles(0.5 * np.asarray(sh.size, dtype=float))
    elif sh.kind == "cylinder":
        local = cylinder_triangles(sh.radius, 0.5 * sh.height)
    else:
        local = sphere_triangles(sh.radius)
    return transform(local, shape_frame(sh))


def geometry_triangles(geom: coal.CollisionGeometry) -> np.ndarray:
    """(n, 3, 3) triangles of a coal geometry in its own frame (its AABB when of another kind)."""
    if isinstance(geom, coal.Box):
        return box_triangles(geom.halfSide)
    if isinstance(geom, coal.Cylinder):
        return cylinder_triangles(geom.radius, geom.halfLength)
    if isinstance(geom, coal.Capsule):
        up, down = sphere_triangles(geom.radius), sphere_triangles(geom.radius)
        up[..., 2] += geom.halfLength
        down[..., 2] -= geom.halfLength
        return np.concatenate([cylinder_triangles(geom.radius, geom.halfLength), up, down])
    if isinstance(geom, coal.Sphere):
        return sphere_triangles(geom.radius)
    if isinstance(geom, coal.BVHModelBase) and geom.num_tris > 0:
        v = np.asarray(geom.vertices(), dtype=float)
        f = np.array([[t[0], t[1], t[2]] for t in (geom.tri_indices(k) for k in range(geom.num_tris))])
        return v[f]
    if isinstance(geom, coal.ConvexBase) and geom.num_polygons > 0:
        v = np.asarray(geom.points(), dtype=float)
        f = np.array([[t[0], t[1], t[2]] for t in (geom.polygons(k) for k in range(geom.num_polygons))])
        return v[f]
    geom.computeLocalAABB()
    box = geom.aabb_local
    lo, hi = np.asarray(box.min_), np.asarray(box.max_)
    return box_triangles(0.5 * (hi - lo)) + 0.5 * (hi + lo)


def _solid(sh: Shape) -> Shape:
    """A base's footprint shape as drawn: extruded from its z (the floor) to its height, a box of
    two sizes or a shape without a height BASE_MIN_HEIGHT high."""
    if sh.kind == "box":
        h = sh.size[2] if len(sh.size) > 2 else 0.0
        return Shape("box", size=(sh.size[0], sh.size[1], h if h > 0 else BASE_MIN_HEIGHT), at=sh.at)
    if sh.kind == "cylinder":
        return Shape("cylinder", radius=sh.radius, height=sh.height if sh.height > 0 else BASE_MIN_HEIGHT, at=sh.at)
    return sh


def _top(sh: Shape) -> float:
    """The height of a shape's top in its parent frame."""
    return sh.at.z + {"box": lambda: sh.size[2], "cylinder": lambda: sh.height, "sphere": lambda: 2 * sh.radius}[
        sh.kind]()


def transform(tris: np.ndarray, T: np.ndarray) -> np.ndarray:
    return tris @ T[:3, :3].T + T[:3, 3]


def clip_polygon(poly: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray | None:
    """A convex polygon clipped to the box [lo, hi] (Sutherland-Hodgman), None when nothing is left."""
    pts = [np.asarray(p, dtype=float) for p in poly]
    for axis in range(3):
        for bound, inside in ((lo[axis], lambda p, a=axis, b=lo[axis]: p[a] >= b - 1e-12),
                              (hi[axis], lambda p, a=axis, b=hi[axis]: p[a] <= b + 1e-12)):
            if not pts:
                return None
            out = []
            for k, cur in enumerate(pts):
                prev = pts[k - 1]
                if inside(cur):
                    if not inside(prev):
                        out.append(_cut(prev, cur, axis, bound))
                    out.append(cur)
                elif inside(prev):
                    out.append(_cut(prev, cur, axis, bound))
            pts = out
    return np.array(pts) if len(pts) >= 3 else None


def _cut(a: np.ndarray, b: np.ndarray, axis: int, bound: float) -> np.ndarray:
    u = (bound - a[axis]) / (b[axis] - a[axis])
    return a + u * (b - a)


def box_faces(half) -> list[np.ndarray]:
    """The six quads of a box centred on the origin, facing out (for clipping: fewer, larger
    polygons than triangles)."""
    hx, hy, hz = (float(v) for v in half)
    v = np.array([[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return list(outward([v[list(q)] for q in ((0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2),
                                               (1, 3, 7, 5))]))


# --- the plan replayed in 3D -----------------------------------------------------------------
@dataclass
class State:
    """The world at an instant: each robot's configuration, each object's frame (4x4, world)."""

    q: dict  # scene robot name -> joint vector (an arm), (x, y, yaw) (a base)
    objects: dict  # scene object name -> 4x4
    held: dict  # scene robot name -> scene object name it carries
    grips: dict  # scene object name carried -> its frame in the end-effector (a base's) frame, fixed at the take

    def copy(self) -> State:
        return State(dict(self.q), dict(self.objects), dict(self.held), dict(self.grips))


class ArmWorld:
    """A plan of a scene with arms, replayed: the clock, the grasps fixed at the takes, the world
    at any instant, and the two pictures."""

    def __init__(self, doc: dict, scene: Scene, task: SymbolicTask):
        self.scene, self.task, self.vocab = scene, task, task.vocabulary
        self.bodies: dict[str, ArticulatedBody] = {}  # the arms
        self.bases: dict[str, tuple[Shape, ...]] = {}  # the mobile bases: their footprints as solids
        for r in scene.robots:
            if r.arm is None:
                self.bases[r.name] = tuple(_solid(sh) for sh in r.footprint)
                continue
            a, b = r.arm, r.arm.base
            self.bodies[r.name] = load_articulated(
                a.robot, joints=a.joints, fixed=dict(a.fixed), base=[b.x, b.y, b.z, 0.0, 0.0, b.yaw], ee=a.ee,
                srdf=str(a.srdf) if a.srdf is not None else None, package_dirs=[str(d) for d in a.package_dirs],
                samples=16)  # without an SRDF: its self-collision pairs are sampled, and pictures check none
        self._data = {n: (b.model.createData(), b.geometry.createData()) for n, b in self.bodies.items()}
        self.several = len(scene.robots) > 1
        self.arm_colour: dict[str, tuple[str, str]] = (  # robot (arm or base) -> (body, lines)
            {r.name: ARM_COLOURS[k % len(ARM_COLOURS)] for k, r in enumerate(scene.robots)} if self.several
            else {r.name: (ARM_FACE, ROBOT) for r in scene.robots})
        self._drawn: dict | None = None  # what the figure's current panel draws of the arms (figure())
        self._local = {n: [geometry_triangles(g.geometry) for g in b.geometry.geometryObjects]
                       for n, b in self.bodies.items()}  # each collision geometry's triangles, in its frame
        self.steps = list(world_replay(doc["plan"], task, scene))
        self.rejected = (doc.get("rejected") or {}).get("index")
        self.colour = {o.name: OBJECT_COLOURS[i % len(OBJECT_COLOURS)] for i, o in enumerate(scene.objects)}
        self.timed = has_schedule(doc)
        self.paths: dict[int, np.ndarray] = {}
        for i, step, eff, _, _ in self.steps:
            if isinstance(eff, Motion):
                robot = self.robot_of(eff.entity)
                base = robot in self.bases
                dim = 3 if base else len(scene.robot(robot).arm.joints)
                try:
                    path = np.asarray(step["motion"]["path"], dtype=float)
                except ValueError:
                    path = None
                if path is None or path.ndim != 2 or path.shape[1] != dim or not np.all(np.isfinite(path)):
                    what = (f"(x, y, yaw) states of 3 values (robot {robot}: a mobile base)" if base else
                            f"joint vectors of {dim} values (robot {robot}: "
                            f"{', '.join(scene.robot(robot).arm.joints)})")
                    raise InputError(f"a path of {what} was expected", key=f"plan[{i}].motion.path")
                self.paths[i] = path
        self._clock(doc)
        self._grips()

    # -- who is who -------------------------------------------------------------------------------
    def robot_of(self, entity: str) -> str:
        """The scene robot of a PDDL robot or composed robot."""
        return self.vocab.entity_of[self.vocab.composed.get(entity, (entity, None))[0]]

    def object_of(self, pddl: str) -> str:
        return self.vocab.entity_of[pddl]

    def _action_robot(self, eff) -> str | None:
        if isinstance(eff, Motion):
            return self.robot_of(eff.entity)
        if isinstance(eff, (Compose, Decompose)):
            return self.vocab.entity_of[eff.robot]
        return None

    # -- the clock ------------------------------------------------------------------------------
    def _clock(self, doc: dict) -> None:
        """self.span[i] = (t_start, t_end) of every step; self.times[i] = when each path state is
        reached (format 2: the document's; format 1: one action after the other)."""
        self.span: list[tuple[float, float]] = []
        self.times: dict[int, np.ndarray] = {}
        t = 0.0
        for i, step, eff, _, _ in self.steps:
            robot = self._action_robot(eff)
            timing = self.scene.robot(robot).timing if robot is not None else None
            if self.timed:
                t0, t1 = float(step["t_start"]), float(step["t_end"])
                if i in self.paths:
                    times = (step.get("motion") or {}).get("times")
                    n = len(self.paths[i])
                    self.times[i] = (np.asarray(times, dtype=float) if times is not None and len(times) == n
                                     else np.linspace(t0, t1, n))  # not as documented: even steps in time
            elif i in self.paths and robot in self.bases:
                self.times[i] = t + np.asarray(motion_times(self.paths[i], timing))  # the planner's clock
                t0, t1 = t, float(self.times[i][-1])
            elif i in self.paths:
                dq = np.linalg.norm(np.diff(self.paths[i], axis=0), axis=1)  # as schedule.arm_motion_times
                self.times[i] = t + np.concatenate([[0.0], np.cumsum(dq / timing.speed)])
                t0, t1 = t, float(self.times[i][-1])
            else:
                t0, t1 = t, t + (timing.action if timing is not None else 1.0)
            self.span.append((t0, t1))
            t = t1
        ends = [t1 for _, t1 in self.span]
        self.makespan = max([float((doc.get("schedule") or {}).get("makespan", 0.0)) if self.timed else 0.0] + ends)

    def instants(self) -> np.ndarray:
        """The animation's keyframes: 0, every path state's time, every action's start and end."""
        ts = [0.0, self.makespan] + [t for span in self.span for t in span]
        for times in self.times.values():
            ts.extend(times.tolist())
        return np.unique(np.round(np.asarray(ts, dtype=float), 9))

    # -- kinematics -------------------------------------------------------------------------------
    def ee_pose(self, robot: str, q) -> np.ndarray:
        return self.bodies[robot].ee_pose(np.asarray(q, dtype=float))

    def base_pose(self, q) -> np.ndarray:
        """A mobile base's frame (4x4) at (x, y, yaw), on the floor."""
        return pose_matrix(Pose(float(q[0]), float(q[1]), float(q[2]), 0.0))

    def holder_pose(self, robot: str, q) -> np.ndarray:
        """The frame a carried object is fixed to: an arm's end-effector, a base's own frame."""
        return self.base_pose(q) if robot in self.bases else self.ee_pose(robot, q)

    def base_triangles(self, robot: str, q) -> np.ndarray:
        """(n, 3, 3) triangles of a base's footprint solids at q (world)."""
        T = self.base_pose(q)
        return np.concatenate([transform(shape_triangles(sh), T) for sh in self.bases[robot]])

    def base_rims(self, robot: str, q, floor: bool = False) -> list[np.ndarray]:
        """The top outline of each of a base's footprint solids at q (world, (k, 3) closed
        polylines); with `floor`, the outline on the floor (FLOOR_Z)."""
        T = self.base_pose(q)
        out = []
        for sh in self.bases[robot]:
            if sh.kind == "box":
                hx, hy = 0.5 * sh.size[0], 0.5 * sh.size[1]
                ring = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy], [hx, hy]])
            else:
                a = np.linspace(0.0, 2 * math.pi, 25)
                ring = sh.radius * np.stack([np.cos(a), np.sin(a)], axis=1)
            c, s = math.cos(sh.at.yaw), math.sin(sh.at.yaw)
            local = np.stack([sh.at.x + c * ring[:, 0] - s * ring[:, 1], sh.at.y + s * ring[:, 0] + c * ring[:, 1],
                              np.full(len(ring), FLOOR_Z if floor else _top(sh))], axis=1)
            out.append(transform(local, T))
        return out

    def base_heading(self, robot: str, q, held: str | None, floor: bool = False) -> np.ndarray:
        """A base's heading mark: from its reference point forward to the front of its footprint
        (to the held object's centre when it carries one), on its top or the floor ((2, 3), world)."""
        shapes = self.bases[robot]
        front = max(sh.at.x + (0.5 * sh.size[0] if sh.kind == "box" else sh.radius) for sh in shapes)
        if held is not None:
            front = self.scene.grasp(robot, held).reach
        top = FLOOR_Z if floor else max(_top(sh) for sh in shapes) + 1e-3
        c, s = math.cos(q[2]), math.sin(q[2])
        return np.array([[q[0], q[1], top], [q[0] + front * c, q[1] + front * s, top]])

    def placements(self, robot: str, q) -> list[np.ndarray]:
        """World pose (4x4) of each of the arm's collision geometries at q."""
        body = self.bodies[robot]
        data, gdata = self._data[robot]
        pin.updateGeometryPlacements(body.model, data, body.geometry, gdata, np.asarray(q, dtype=float))
        return [M.homogeneous for M in gdata.oMg]

    def joints(self, robot: str, q) -> np.ndarray:
        """The stick figure: the base, every joint's origin, the end-effector (k, 3)."""
        body = self.bodies[robot]
        data, _ = self._data[robot]
        pin.forwardKinematics(body.model, data, np.asarray(q, dtype=float))
        pts = [body.base[:3, 3]] + [np.asarray(data.oMi[j].translation) for j in range(1, body.model.njoints)]
        pts.append(self.ee_pose(robot, q)[:3, 3])
        return np.array(pts)

    def _grips(self) -> None:
        """self.grip[i]: the object's frame in the end-effector frame (a base's frame), fixed at take i."""
        self.grip: dict[int, np.ndarray] = {}
        self.before: list[State] = []
        state = self.initial()
        for i, step, eff, _, site in self.steps:
            self.before.append(state.copy())
            if isinstance(eff, Motion):
                state.q[self.robot_of(eff.entity)] = self.paths[i][-1]
            elif isinstance(eff, Compose):
                robot, obj = self.vocab.entity_of[eff.robot], self.object_of(eff.obj)
                place = self.scene.placement(site[eff.obj]).pose
                if robot in self.bases:  # `reach` ahead, turned with the base, at the placement's height
                    self.grip[i] = _translation([self.scene.grasp(robot, obj).reach, 0.0, place.z])
                else:
                    self.grip[i] = np.linalg.inv(self.ee_pose(robot, state.q[robot])) @ pose_matrix(place)
                state.held[robot], state.grips[obj] = obj, self.grip[i]
            elif isinstance(eff, Decompose):
                robot = self.vocab.entity_of[eff.robot]
                state.held.pop(robot, None)
                state.grips.pop(self.object_of(eff.obj), None)
                state.objects[self.object_of(eff.obj)] = pose_matrix(
                    self.scene.placement(self.vocab.positions[eff.obj_pos].site).pose)
            self._carry(state)
        self.after = state

    def initial(self) -> State:
        q = {r.name: np.asarray(r.start_config(), dtype=float) for r in self.scene.robots}
        objects = {o.name: pose_matrix(self.scene.placement(o.initial).pose) for o in self.scene.objects}
        return State(q, objects, {}, {})

    def _carry(self, state: State) -> None:
        """Move each carried object with its robot's end-effector (a base: its frame)."""
        for robot, obj in state.held.items():
            state.objects[obj] = self.holder_pose(robot, state.q[robot]) @ state.grips[obj]

    def at(self, t: float) -> State:
        """The world at time t: a motion moves its arm linearly in joint space between the path
        states at their times (a base: in x, y and yaw, the turn the shorter way); an object taken
        leaves its site at the take's end, one put is on its site from the put's start (as
        render.Timeline)."""
        state = self.initial()
        for i, step, eff, _, _ in self.steps:
            t0, t1 = self.span[i]
            if isinstance(eff, Motion):
                robot = self.robot_of(eff.entity)
                if t >= t1:
                    state.q[robot] = self.paths[i][-1]
                elif t >= t0:
                    state.q[robot] = self._moving(i, t)
            elif isinstance(eff, Compose) and t >= t1:
                robot, obj = self.vocab.entity_of[eff.robot], self.object_of(eff.obj)
                state.held[robot], state.grips[obj] = obj, self.grip[i]
            elif isinstance(eff, Decompose) and t >= t0:
                robot, obj = self.vocab.entity_of[eff.robot], self.object_of(eff.obj)
                state.held.pop(robot, None)
                state.grips.pop(obj, None)
                state.objects[obj] = pose_matrix(self.scene.placement(self.vocab.positions[eff.obj_pos].site).pose)
        self._carry(state)
        return state

    def _moving(self, i: int, t: float) -> np.ndarray:
        times, path = self.times[i], self.paths[i]
        if len(path) == 1:
            return path[0]
        k = int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(path) - 2))
        dt = times[k + 1] - times[k]
        u = min(1.0, max(0.0, (t - times[k]) / dt)) if dt > 0 else 1.0
        step = path[k + 1] - path[k]
        if self.robot_of(self.steps[i][2].entity) in self.bases:
            step[2] = wrap_angle(step[2])
        return path[k] + u * step

    def trace(self, i: int) -> np.ndarray:
        """What motion i's picture traces (k, 3): an arm's end-effector (ee_curve), a base's
        reference point on the floor."""
        if self.robot_of(self.steps[i][2].entity) in self.bases:
            path = self.paths[i]
            return np.column_stack([path[:, 0], path[:, 1], np.full(len(path), FLOOR_Z)])
        return self.ee_curve(i)

    def ee_curve(self, i: int) -> np.ndarray:
        """End-effector positions along motion i (the joint-space segments subdivided)."""
        path = self.paths[i]
        robot = self.robot_of(self.steps[i][2].entity)
        if len(path) == 1:
            return self.ee_pose(robot, path[0])[:3, 3][None]
        sub = max(1, EE_SAMPLES // (len(path) - 1))
        qs = [path[k] + u * (path[k + 1] - path[k]) for k in range(len(path) - 1)
              for u in np.linspace(0.0, 1.0, sub, endpoint=False)] + [path[-1]]
        return np.array([self.ee_pose(robot, q)[:3, 3] for q in qs])

    def title(self, i: int, step: dict, eff) -> str:
        return step_title(i, step, eff, self.task)

    def concurrent(self, i: int) -> list[str]:
        """The other arms that move while motion i runs on the schedule (their motions' spans
        overlap its own); none without a schedule (one action after the other)."""
        if not self.timed:
            return []
        t0, t1 = self.span[i]
        robot = self.robot_of(self.steps[i][2].entity)
        out = []
        for j in self.paths:
            other = self.robot_of(self.steps[j][2].entity)
            a, b = self.span[j]
            if other != robot and other not in out and max(t0, a) < min(t1, b) - 1e-9:
                out.append(other)
        return out

    def when(self, i: int) -> str:
        t0, t1 = self.span[i]
        return f"[{t0:.1f}\u2013{t1:.1f} s]"

    # -- what the figure shows ------------------------------------------------------------------
    def view_box(self) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi) corners of what the figure shows: the arms along every path (the bases' bodies
        and what they carry), the objects at every placement they use, the columns; obstacles are
        clipped to it."""
        pts = []
        for r in self.scene.robots:
            if r.name in self.bases:
                pts.append(self.base_triangles(r.name, r.start_config()).reshape(-1, 3))
            else:
                pts.append(self.joints(r.name, r.start_config()))
        for i, path in self.paths.items():
            robot = self.robot_of(self.steps[i][2].entity)
            if robot in self.bases:
                carried = self.before[i].held.get(robot)
                grip = self.before[i].grips.get(carried)
                for q in path[:: max(1, len(path) // 24)].tolist() + [path[-1]]:
                    pts.append(self.base_triangles(robot, q).reshape(-1, 3))
                    if carried:
                        pts.append(self._object_triangles(carried, self.base_pose(q) @ grip).reshape(-1, 3))
                continue
            for q in path[:: max(1, len(path) // 12)].tolist() + [path[-1]]:
                pts.append(self.joints(robot, q))
            pts.append(self.ee_curve(i))
        for p in self.scene.placements:
            pts.append(np.array([[p.pose.x, p.pose.y, p.pose.z]]))
        for s in self.before + [self.after]:
            for name, T in s.objects.items():
                pts.append(self._object_triangles(name, T).reshape(-1, 3))
        pts = np.concatenate(pts)
        lo, hi = pts.min(axis=0) - MARGIN, pts.max(axis=0) + MARGIN
        lo[2] = min(lo[2], -0.02)  # the table top (z = 0) and a little below
        return lo, hi

    def _object_triangles(self, name: str, T: np.ndarray) -> np.ndarray:
        return np.concatenate([transform(shape_triangles(sh), T) for sh in self.scene.object(name).shapes])

    def _arm_triangles(self, robot: str, q) -> np.ndarray:
        return np.concatenate([transform(tri, M) for tri, M in zip(self._local[robot], self.placements(robot, q))])

    # --- the figure ------------------------------------------------------------------------------
    def figure(self, out: Path, dpi: int) -> dict:
        motions = [(i, step, eff) for i, step, eff, _, _ in self.steps if isinstance(eff, Motion)]
        n = len(motions) + 2
        cols = min(COLS, n)
        rows = math.ceil(n / cols)
        w, h = _quarter(cols * PANEL_W), _quarter(rows * (PANEL_H + TITLE_H) + LEGEND_H)
        fig = Figure(figsize=(w, h), dpi=dpi)
        FigureCanvasAgg(fig)
        lo, hi = self.view_box()
        static = self._static_polygons(lo, hi)
        legend_h = LEGEND_H / h
        panel_h = (1.0 - legend_h) / rows
        title_frac = TITLE_H / h
        axes = []
        for k in range(n):
            r, c = divmod(k, cols)
            box = [c / cols, 1.0 - (r + 1) * panel_h, 1.0 / cols, panel_h - title_frac]
            ax = fig.add_axes(box, projection="3d")
            self._frame(ax, lo, hi)
            for polys, style in static:
                ax.add_collection3d(_polys(polys, **style))
            axes.append(ax)
        ls = LightSource(azdeg=AZIM + 180.0 - 40.0, altdeg=55.0)
        arms = []  # per panel: which arm moves, which arms are drawn (and how)
        self._drawn = {}
        self._still(axes[0], self.initial_with_carry(), ls)
        arms.append({"moving": None, "also": [], "drawn": self._drawn})
        axes[0].set_title("initial state", fontsize=8, loc="left")
        for ax, (i, step, eff) in zip(axes[1:-1], motions):
            self._drawn = {}
            self._motion(ax, i, eff, ls)
            arms.append({"moving": self.robot_of(eff.entity), "also": self.concurrent(i), "drawn": self._drawn})
            bad = i == self.rejected
            when = f"  {self.when(i)}" if self.timed else ""
            ax.set_title(self.title(i, step, eff) + when + (" (rejected)" if bad else ""), fontsize=7.5, loc="left",
                         color="#c00000" if bad else "black")
        self._drawn = {}
        self._still(axes[-1], self.after, ls)
        arms.append({"moving": None, "also": [], "drawn": self._drawn})
        self._drawn = None
        end = f" (t = {self.makespan:.1f} s)" if self.timed else ""
        axes[-1].set_title("final state" + end, fontsize=8, loc="left")
        handles = [Line2D([], [], linestyle="none", marker="o", markersize=7, markerfacecolor=self.colour[o.name],
                          markeredgecolor="black", markeredgewidth=0.5) for o in self.scene.objects]
        labels = [f"object {o.name}" for o in self.scene.objects]
        if self.bases:  # arms and bases: one key for the paths, one for the poses
            handles += [Line2D([], [], color=ROBOT, linewidth=1.6),
                        Line2D([], [], color=ROBOT, linewidth=0.9, marker=".", markersize=4, alpha=0.6)]
            labels += ["path: end-effector (arm), reference point on the floor (base, dashed reversing); "
                       "transit in the robot's colour, transfer in its object's", f"moving robot at {POSES} poses"]
            for robot, (face, line) in self.arm_colour.items():
                handles.append(Patch(facecolor=face, edgecolor=line, linewidth=0.8))
                labels.append(f"{'base' if robot in self.bases else 'arm'} {robot}")
        elif len(self.bodies) == 1:
            handles += [Line2D([], [], color=ROBOT, linewidth=1.6),
                        Line2D([], [], color=ROBOT, linewidth=0.9, marker=".", markersize=4, alpha=0.6),
                        Patch(facecolor=ARM_FACE, edgecolor="#777777", linewidth=0.5)]
            labels += ["end-effector path (transit; a transfer in its object's colour)",
                       f"arm: joints at {POSES} poses", "arm at the end (collision geometry)"]
        else:
            handles += [Line2D([], [], color=ROBOT, linewidth=1.6),
                        Line2D([], [], color=ROBOT, linewidth=0.9, marker=".", markersize=4, alpha=0.6)]
            labels += ["end-effector path of the moving arm (transit in its colour; a transfer in its object's)",
                       f"moving arm: joints at {POSES} poses"]
            for robot, (face, line) in self.arm_colour.items():
                handles.append(Patch(facecolor=face, edgecolor=line, linewidth=0.8))
                labels.append(f"arm {robot}")
        fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=6.5, frameon=False,
                   bbox_to_anchor=(0.5, 0.0), handlelength=2.0, columnspacing=1.2)
        fig.savefig(out, dpi=dpi, format="png")
        drawn = panel_boxes(fig, axes)
        drawn["arms"] = drawn["robots"] = arms
        return drawn

    def initial_with_carry(self) -> State:
        return self.before[0] if self.before else self.initial()

    def _frame(self, ax, lo, hi) -> None:
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_box_aspect(tuple(hi - lo), zoom=ZOOM_BASES if self.bases else 1.2)  # bases: a wider box
        ax.view_init(elev=ELEV, azim=AZIM)
        ax.set_proj_type("persp", focal_length=0.4)
        ax.set_axis_off()
        ax.computed_zorder = False  # drawn in the order given: table, objects, arm, lines

    def _static_polygons(self, lo, hi) -> list:
        """The obstacles (clipped to the view) and the columns' marks, as (polygons, style)."""
        polys = []
        for o in self.scene.obstacles:
            T = pose_matrix(o.pose)
            for sh in o.shapes:
                F = T @ shape_frame(sh)
                if sh.kind == "box":
                    faces = [transform(f, F) for f in box_faces(0.5 * np.asarray(sh.size, dtype=float))]
                else:
                    faces = list(transform(shape_triangles(Shape(sh.kind, sh.size, sh.radius, sh.height)), F))
                polys += [p for p in (clip_polygon(f, lo, hi) for f in faces) if p is not None]
        out = [(polys, dict(facecolor=OBSTACLE, edgecolor="#8f8f8f", linewidth=0.4, zorder=1, shade=True,
                            lightsource=LightSource(azdeg=AZIM + 140.0, altdeg=55.0)))]
        marks = []
        columns: dict[str, Pose] = {}
        for p in sorted(self.scene.placements, key=lambda p: p.level):
            columns.setdefault(p.column, p.pose)
        for pose in columns.values():
            a = np.linspace(0, 2 * math.pi, 25)
            ring = np.stack([pose.x + 0.035 * np.cos(a), pose.y + 0.035 * np.sin(a), np.full_like(a, pose.z - 1e-3)], 1)
            marks.append(ring)
        out.append((marks, dict(facecolor="none", edgecolor=STACK, linewidth=0.6, zorder=2)))
        return out

    def _labels(self, ax) -> None:
        columns: dict[str, Pose] = {}
        for p in sorted(self.scene.placements, key=lambda p: p.level):
            columns.setdefault(p.column, p.pose)
        for name, pose in columns.items():
            ax.text(pose.x + 0.06, pose.y, pose.z - 0.01, name, fontsize=5.5, color="#555555", zorder=2)

    def _objects(self, ax, state: State, skip=()) -> None:
        for name, T in state.objects.items():
            if name in skip:
                continue
            ax.add_collection3d(_polys(list(self._object_triangles(name, T)), facecolor=to_rgba(self.colour[name]),
                                       edgecolor="none", zorder=3, shade=True))

    def _arm(self, ax, robot: str, q, ls) -> None:
        tris = self._arm_triangles(robot, q)
        face = self.arm_colour[robot][0]
        ax.add_collection3d(_polys(list(tris), facecolor=face, edgecolor="none", zorder=4, shade=True, lightsource=ls))
        if self._drawn is not None:
            self._drawn[robot] = {"kind": "arm", "q": [float(v) for v in q], "colour": face, "triangles": len(tris),
                                  "sticks": 0}

    def _base(self, ax, robot: str, q, ls, state: State) -> None:
        """A base's body (its footprint's solids, shaded), the top outline and heading mark; what
        it carries is among the state's objects (drawn by _objects)."""
        tris = self.base_triangles(robot, q)
        face = self.arm_colour[robot][0]
        ax.add_collection3d(_polys(list(tris), facecolor=face, edgecolor="none", zorder=4, shade=True, lightsource=ls))
        held = state.held.get(robot)
        self._outline(ax, robot, q, held, 0.9)
        if self._drawn is not None:
            pts = tris.reshape(-1, 3)
            self._drawn[robot] = {"kind": "base", "q": [float(v) for v in q], "colour": face, "triangles": len(tris),
                                  "extent": [pts.min(axis=0).tolist(), pts.max(axis=0).tolist()], "sticks": 0,
                                  "held": held,
                                  "held_at": [float(v) for v in state.objects[held][:3, 3]] if held else None}

    def _outline(self, ax, robot: str, q, held: str | None, alpha: float, floor: bool = False) -> None:
        """A base's footprint at q drawn as lines: the outline of each solid (its top, or on the
        floor), the heading mark."""
        colour = to_rgba(self.arm_colour[robot][1], alpha)
        for rim in self.base_rims(robot, q, floor):
            ax.plot(rim[:, 0], rim[:, 1], rim[:, 2], color=colour, linewidth=0.8, zorder=6)
        h = self.base_heading(robot, q, held, floor)
        ax.plot(h[:, 0], h[:, 1], h[:, 2], color=colour, linewidth=1.0, zorder=6)

    def _robot(self, ax, robot: str, q, ls, state: State) -> None:
        if robot in self.bases:
            self._base(ax, robot, q, ls, state)
        else:
            self._arm(ax, robot, q, ls)

    def _stick(self, ax, robot: str, q, alpha: float) -> None:
        p = self.joints(robot, q)
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color=to_rgba(self.arm_colour[robot][1], alpha), linewidth=0.9, marker=".",
                markersize=3.0, zorder=6)
        if self._drawn is not None and robot in self._drawn:
            self._drawn[robot]["sticks"] += 1

    def _still(self, ax, state: State, ls) -> None:
        self._labels(ax)
        self._objects(ax, state)
        for robot, q in state.q.items():
            if robot in self.bases:
                self._base(ax, robot, q, ls, state)
                continue
            self._arm(ax, robot, q, ls)
            self._stick(ax, robot, q, 0.9)

    def _motion(self, ax, i: int, eff: Motion, ls) -> None:
        """The world before the motion, the arm at POSES poses along it (joints as a stick
        figure, faint to solid), its body at the end, the carried object at each pose, the
        end-effector's path."""
        self._labels(ax)
        state = self.before[i]
        robot = self.robot_of(eff.entity)
        carried = state.held.get(robot)
        self._objects(ax, state, skip=(carried,) if carried else ())
        for other, q in state.q.items():
            if other != robot:
                self._robot(ax, other, q, ls, state)
        if robot in self.bases:
            self._base_motion(ax, i, robot, state, ls)
            return
        path = self.paths[i]
        poses = _along(path, POSES)
        grip = state.grips.get(carried)
        for j, q in enumerate(poses):
            last = j == len(poses) - 1
            if carried:
                T = self.ee_pose(robot, q) @ grip
                ax.add_collection3d(_polys(list(self._object_triangles(carried, T)), zorder=3 if last else 5,
                                           facecolor=to_rgba(self.colour[carried], 1.0 if last else 0.25),
                                           edgecolor="none", shade=last))
            if last:
                self._arm(ax, robot, q, ls)
        for j, q in enumerate(poses):
            self._stick(ax, robot, q, 0.25 + 0.7 * j / max(1, len(poses) - 1))
        curve = self.ee_curve(i)
        colour = self.colour[carried] if carried else self.arm_colour[robot][1]
        ax.plot(curve[:, 0], curve[:, 1], curve[:, 2], color=colour, linewidth=1.6, zorder=7)
        ax.plot([curve[0, 0]], [curve[0, 1]], [curve[0, 2]], marker="o", color=colour, markersize=3, zorder=7)
        if self._drawn is not None:
            self._drawn[robot]["trail"] = len(curve)
        self._mover(ax, i, robot)
        moved = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())  # joint-space length
        ee = float(np.linalg.norm(np.diff(curve, axis=0), axis=1).sum()) if len(curve) > 1 else 0.0
        ax.text2D(0.98, 0.98, f"end-effector {ee:.2f} m\njoints {moved:.2f} rad", transform=ax.transAxes,
                  ha="right", va="top",
                  fontsize=6.5, color="#444444")

    def _mover(self, ax, i: int, robot: str) -> None:
        """Which robot moves, in its colour; any other moving at the same time (several robots)."""
        if not self.several:
            return
        kind = "base" if robot in self.bases else "arm"
        ax.text2D(0.02, 0.98, f"{kind} {robot} moves", transform=ax.transAxes, ha="left", va="top", fontsize=7,
                  fontweight="bold", color=self.arm_colour[robot][1])
        also = self.concurrent(i)
        if also:
            ax.text2D(0.02, 0.90, f"{', '.join(also)} moves too (shown as in plan order)",
                      transform=ax.transAxes, ha="left", va="top", fontsize=6,
                      color=self.arm_colour[also[0]][1])

    def _base_motion(self, ax, i: int, robot: str, state: State, ls) -> None:
        """A base's motion: its footprint's outline on the floor at POSES poses evenly spaced
        along the path (faint to solid), its body at the end, the carried object at each pose (faint, solid at
        the end), the reference point's path on the floor (dashed where it reverses, a dot at its
        start)."""
        path = self.paths[i]
        carried = state.held.get(robot)
        grip = state.grips.get(carried)
        poses = _along_xy(path, POSES)
        end = state.copy()
        end.q[robot] = path[-1]
        self._carry(end)
        for j, q in enumerate(poses):
            last = j == len(poses) - 1
            if carried:
                T = self.base_pose(q) @ grip
                ax.add_collection3d(_polys(list(self._object_triangles(carried, T)), zorder=3 if last else 5,
                                           facecolor=to_rgba(self.colour[carried], 1.0 if last else 0.25),
                                           edgecolor="none", shade=last))
            if last:
                self._base(ax, robot, q, ls, end)
        for j, q in enumerate(poses[:-1]):
            self._outline(ax, robot, q, carried, 0.25 + 0.7 * j / max(1, len(poses) - 1), floor=True)
        curve = self.trace(i)
        colour = self.colour[carried] if carried else self.arm_colour[robot][1]
        step = np.diff(path[:, :2], axis=0)
        fwd = step[:, 0] * np.cos(path[:-1, 2]) + step[:, 1] * np.sin(path[:-1, 2]) >= 0
        start = 0
        for k in range(1, len(fwd) + 1):
            if k == len(fwd) or fwd[k] != fwd[start]:
                seg = curve[start:k + 1]
                ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color=colour, linewidth=1.6, zorder=7,
                        linestyle="-" if fwd[start] else (0, (2.5, 1.5)))
                start = k
        ax.plot([curve[0, 0]], [curve[0, 1]], [curve[0, 2]], marker="o", color=colour, markersize=3, zorder=7)
        if self._drawn is not None:
            self._drawn[robot].update(sticks=len(poses), trail=len(curve))
        self._mover(ax, i, robot)
        ax.text2D(0.98, 0.98, f"path {path_length(path):.2f} m", transform=ax.transAxes, ha="right", va="top",
                  fontsize=6.5, color="#444444")

    # --- the animation (MeshCat) -----------------------------------------------------------------
    def html(self, out: Path) -> dict:
        """One HTML file: MeshCat's viewer with the scene and an animation of the whole plan,
        written by MeshCat's own static export (Visualizer.static_html, which asks the local
        server MeshCat starts for the scene; the server is stopped when done)."""
        try:
            import meshcat
            import meshcat.geometry as mg
            import zmq
            from meshcat.animation import Animation
        except ImportError as e:
            raise InputError(f"the .html animation of an arm's plan needs the meshcat package ({e}): {VIEWER_INSTALL}",
                             file=out) from None
        try:
            with contextlib.redirect_stdout(io.StringIO()):  # it prints the server's URL
                vis = meshcat.Visualizer()
        except Exception as e:  # noqa: BLE001 - the server could not start: say so, not a traceback
            raise AsymovError(f"MeshCat's local server could not start: {e}") from None
        window = vis.window
        try:
            window.zmq_socket.setsockopt(zmq.RCVTIMEO, 120_000)
            window.zmq_socket.setsockopt(zmq.SNDTIMEO, 120_000)
            lo, hi = self.view_box()
            centre = 0.5 * (lo + hi)
            instants = self.instants()
            self._scene_html(vis, mg, centre, hi - lo)
            anim = Animation(default_framerate=1)  # keyframe times in seconds
            keys = self._animate(vis, anim, instants)
            vis.set_animation(anim, play=True, repetitions=1)
            page = vis.static_html()
        except zmq.Again:
            raise AsymovError("MeshCat's local server did not answer within 120 s") from None
        finally:
            window.zmq_socket.close(linger=0)
            if window.server_proc is not None:
                window.server_proc.kill()
                window.server_proc.wait()
        page = page.replace("<title>MeshCat</title>",
                            f"<title>{html_text.escape(self.scene_name())}: plan (MeshCat)</title>", 1)
        page = page.replace("</body>", self._timeline_html() + "</body>", 1)
        Path(out).write_text(page, encoding="utf-8")
        return {"frames": len(instants), "times": instants.tolist(), "duration": float(instants[-1]), "keys": keys}

    def _scene_html(self, vis, mg, centre: np.ndarray, extent: np.ndarray) -> None:
        vis["/Grid"].set_property("visible", False)  # at z = 0 of the viewer: through the recentred scene
        vis["/Axes"].set_property("visible", False)
        far = max(1.0, float(max(extent[:2])) / CAMERA_SPAN) if self.bases else 1.0  # bases: a wider floor
        x, y, z = (far * c for c in CAMERA)
        vis["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])  # that node is y-up
        root = vis["plan"]
        root.set_transform(_translation(-centre))  # the camera orbits the scene's centre
        for o in self.scene.obstacles:
            for k, sh in enumerate(o.shapes):
                node = root["obstacles"][o.name][str(k)]
                node.set_transform(pose_matrix(o.pose) @ shape_frame(sh))
                _shape_object(node, mg, sh, _hex(OBSTACLE), opacity=0.85)
        for o in self.scene.objects:
            for k, sh in enumerate(o.shapes):
                node = root["objects"][o.name][str(k)]
                node.set_transform(shape_frame(sh))
                _shape_object(node, mg, sh, _hex(self.colour[o.name]))
        for robot, body in self.bodies.items():
            for g in body.geometry.geometryObjects:
                _geometry_object(root["robots"][robot][g.name]["shape"], mg, g, _hex(self.arm_colour[robot][0]))
        for robot, solids in self.bases.items():  # its node moves (_animate); its solids hang on it
            for k, sh in enumerate(solids):
                node = root["robots"][robot][str(k)]
                node.set_transform(shape_frame(sh))
                _shape_object(node, mg, sh, _hex(self.arm_colour[robot][0]))
            nose = self.base_heading(robot, (0.0, 0.0, 0.0), None).T.astype(np.float32)
            root["robots"][robot]["heading"].set_object(
                mg.Line(mg.PointsGeometry(nose), mg.LineBasicMaterial(color=_hex(self.arm_colour[robot][1]))))
        for i, _, eff, _, _ in self.steps:
            if isinstance(eff, Motion):
                carried = self.before[i].held.get(self.robot_of(eff.entity))
                colour = _hex(self.colour[carried]) if carried else _hex(self.arm_colour[self.robot_of(eff.entity)][1])
                pts = self.trace(i).T.astype(np.float32)
                root["paths"][str(i)].set_object(mg.Line(mg.PointsGeometry(pts), mg.LineBasicMaterial(color=colour)))

    def _animate(self, vis, anim, instants: np.ndarray) -> int:
        """Keyframes of every moving geometry, base and object: their world poses at the instants,
        a key dropped where the pose equals both neighbours' (it stands still there). Returns the
        number of keys."""
        tracks: dict[str, list[np.ndarray]] = {}
        for t in instants:
            s = self.at(float(t))
            for robot, q in s.q.items():
                if robot in self.bases:
                    tracks.setdefault(f"plan/robots/{robot}", []).append(self.base_pose(q))
                    continue
                for g, M in zip(self.bodies[robot].geometry.geometryObjects, self.placements(robot, q)):
                    tracks.setdefault(f"plan/robots/{robot}/{g.name}", []).append(M)
            for name, T in s.objects.items():
                tracks.setdefault(f"plan/objects/{name}", []).append(T)
        count = 0
        for path, poses in tracks.items():
            vis[path].set_transform(poses[0])
            same = [np.allclose(poses[k], poses[k + 1], atol=1e-9) for k in range(len(poses) - 1)]
            if all(same):
                continue  # never moves: its transform above is all
            for k, T in enumerate(poses):
                if 0 < k < len(poses) - 1 and same[k - 1] and same[k]:
                    continue
                anim.at_frame(vis, float(instants[k]))[path].set_transform(T)
                count += 1
        return count

    def _arm_chip(self, robot: str) -> str:
        """'■ A' in the arm's colour (the timeline of several arms)."""
        face, line = self.arm_colour[robot]
        return (f'<span style="color:{face};-webkit-text-stroke:0.5px {line}">\u25a0</span> '
                f'<b style="color:{line}">{html_text.escape(robot)}</b>')

    def scene_name(self) -> str:
        """'arm-hanoi/scene.yaml': the scene file and its folder."""
        return f"{self.scene.path.parent.name}/{self.scene.path.name}" if self.scene.path.parent.name else \
            self.scene.path.name

    def _timeline_html(self) -> str:
        """The actions and their times, in a corner: the viewer's time slider is in seconds."""
        rows = []
        several = self.several
        for i, step, eff, _, _ in self.steps:
            t0, t1 = self.span[i]
            what = html_text.escape(self.title(i, step, eff))
            robot = self._action_robot(eff) if several else None
            who = f"<td>{self._arm_chip(robot)}</td>" if robot is not None else "<td></td>" if several else ""
            rows.append(f"<tr><td>{t0:.1f}\u2013{t1:.1f} s</td>{who}<td>{what}</td></tr>")
        clock = "the plan's schedule" if self.timed else "one action after the other"
        who = "robots" if self.bases else "arms"
        arms = (f"; {who} " + ", ".join(self._arm_chip(r.name) for r in self.scene.robots)) if several else ""
        return ('<details id="asymov-plan" style="position:fixed;left:8px;bottom:8px;max-height:40vh;overflow:auto;'
                'background:rgba(255,255,255,0.85);font:11px sans-serif;padding:4px 6px;border-radius:3px">'
                f"<summary><b>{html_text.escape(self.scene_name())}</b>: {len(self.steps)} actions, "
                f"{self.makespan:.1f} s ({clock}); Open Controls &gt; Animations &gt; default &gt; time (s) "
                f"scrubs{arms}</summary><table>{''.join(rows)}</table></details>")


# --- helpers -------------------------------------------------------------------------------------
def _polys(polys, **style):
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    if not style.get("shade"):
        return Poly3DCollection(polys, **style)
    edge = style.pop("edgecolor", "none")  # shading needs facecolors; it would shade a 'none' edge too
    style["facecolors"] = style.pop("facecolor")
    coll = Poly3DCollection(polys, **style)
    coll.set_edgecolor(edge)
    return coll


def _along(path: np.ndarray, k: int) -> list[np.ndarray]:
    """k configurations evenly spaced by joint-space arc length along the path, both ends included."""
    if len(path) == 1:
        return [path[0]]
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    idx = np.searchsorted(s, np.linspace(0.0, s[-1], k)).clip(0, len(path) - 1)
    return [path[i] for i in sorted(set(idx.tolist()))]


def _along_xy(path: np.ndarray, k: int) -> list[np.ndarray]:
    """k (x, y, yaw) states evenly spaced by the reference point's arc length, both ends included
    (by the turn when it does not move)."""
    if len(path) == 1:
        return [path[0]]
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path[:, :2], axis=0).T))])
    if s[-1] <= 1e-9:
        return _along(path, k)
    idx = np.searchsorted(s, np.linspace(0.0, s[-1], k)).clip(0, len(path) - 1)
    return [path[i] for i in sorted(set(idx.tolist()))]


def _quarter(inches: float) -> float:
    return math.ceil(inches * 4.0 - 1e-9) / 4.0


def _translation(v) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = v
    return T


def _hex(colour: str) -> int:
    r, g, b, _ = to_rgba(colour)
    return (round(r * 255) << 16) | (round(g * 255) << 8) | round(b * 255)


_Y_TO_Z = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


def _shape_object(node, mg, sh: Shape, colour: int, opacity: float = 1.0) -> None:
    """A scene shape at `node` (whose transform is the shape's centre); MeshCat's cylinder is
    along y, turned to z by a child transform."""
    material = mg.MeshLambertMaterial(color=colour, opacity=opacity, transparent=opacity < 1.0)
    if sh.kind == "box":
        node.set_object(mg.Box(list(sh.size)), material)
    elif sh.kind == "cylinder":
        node["axis"].set_transform(_Y_TO_Z)
        node["axis"].set_object(mg.Cylinder(sh.height, sh.radius), material)
    else:
        node.set_object(mg.Sphere(sh.radius), material)


def _geometry_object(node, mg, g: pin.GeometryObject, colour: int) -> None:
    """An arm's collision geometry at `node` (in its geometry frame), in `colour`: its mesh file
    as the URDF names it, else the coal primitive, else its triangles."""
    material = mg.MeshPhongMaterial(color=colour)
    geom, path = g.geometry, Path(g.meshPath) if g.meshPath else None
    loaders = {".stl": mg.StlMeshGeometry, ".obj": mg.ObjMeshGeometry, ".dae": mg.DaeMeshGeometry}
    if isinstance(geom, coal.BVHModelBase) and path is not None and path.suffix.lower() in loaders and path.is_file():
        node.set_transform(np.diag(list(np.asarray(g.meshScale, dtype=float)) + [1.0]))
        node.set_object(loaders[path.suffix.lower()].from_file(str(path)), material)
    elif isinstance(geom, coal.Box):
        node.set_object(mg.Box(list(2.0 * np.asarray(geom.halfSide))), material)
    elif isinstance(geom, coal.Sphere):
        node.set_object(mg.Sphere(geom.radius), material)
    elif isinstance(geom, coal.Cylinder):
        node.set_transform(_Y_TO_Z)
        node.set_object(mg.Cylinder(2.0 * geom.halfLength, geom.radius), material)
    else:
        tris = geometry_triangles(geom)
        verts = tris.reshape(-1, 3).astype(np.float32)
        faces = np.arange(len(verts), dtype=np.uint32).reshape(-1, 3)
        node.set_object(mg.TriangularMeshGeometry(verts, faces), material)


def html_commands(page: str) -> list[dict]:
    """The MeshCat commands a static HTML page replays (decoded msgpack), for tests and tools."""
    import re

    import umsgpack

    return [umsgpack.unpackb(base64.b64decode(m))
            for m in re.findall(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]*)"\)', page)]
