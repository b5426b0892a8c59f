"""The scene as plain data: what the YAML file says, checked and typed.

Everything downstream (geometry, roadmaps, symbolic vocabulary, search, validator, pictures) reads
this model and never the YAML. Poses are planar (x, y, yaw) with a z: for mobile bases z only
orders placements within a column (a stack) and collision checking is planar; an arm (version 2)
is checked in 3D, where a shape's z is the height of its base in its parent frame
(docs/scene-format.md, "Collision rule", "Arms").
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class Pose:
    """A planar pose; yaw in radians, normalised to [-pi, pi)."""

    x: float
    y: float
    yaw: float = 0.0
    z: float = 0.0

    def xyyaw(self) -> tuple[float, float, float]:
        return (self.x, self.y, self.yaw)


def wrap_angle(a: float) -> float:
    """Map an angle to [-pi, pi) (OMPL rejects yaw == pi exactly)."""
    a = math.fmod(a + math.pi, 2.0 * math.pi)
    if a < 0.0:
        a += 2.0 * math.pi
    return a - math.pi


@dataclass(frozen=True)
class Shape:
    """A primitive shape placed in its parent's frame.

    kind 'box': size = (length along x, width along y, height); kind 'cylinder' and 'sphere':
    radius (and height for the cylinder). `at` is the shape's pose in the parent frame.
    """

    kind: str  # 'box' | 'cylinder' | 'sphere'
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 0.0
    height: float = 0.0
    at: Pose = Pose(0.0, 0.0, 0.0)

    def bounding_radius(self) -> float:
        """Radius of a disc, centred on the parent's origin, that holds the footprint."""
        if self.kind == "box":
            r = 0.5 * math.hypot(self.size[0], self.size[1])
        else:
            r = self.radius
        return math.hypot(self.at.x, self.at.y) + r


@dataclass(frozen=True)
class Workspace:
    """Axis-aligned bounds of the world; robots' footprints must stay inside."""

    xmin: float
    xmax: float
    ymin: float
    ymax: float


@dataclass(frozen=True)
class Obstacle:
    name: str
    shapes: tuple[Shape, ...]
    pose: Pose


@dataclass(frozen=True)
class RoadmapSettings:
    """How big a roadmap is grown when it is (pre)computed, and how much an expansion adds."""

    milestones: int = 600  # target milestone count for a precomputed roadmap
    expand_milestones: int = 100  # milestones added by one roadmap-expansion action
    max_neighbors: int = 10  # PRM's k nearest neighbours
    resolution: float = 0.1  # largest motion of any footprint point between two collision checks (m)


@dataclass(frozen=True)
class Timing:
    """How fast a robot executes a plan: the clock of the schedule (docs/scene-format.md)."""

    speed: float = 0.5  # m/s of the reference point
    turn_rate: float = 1.0  # rad/s
    action: float = 1.0  # s for an action without a motion (take, put, symbolic)


@dataclass(frozen=True)
class Arm:
    """An arm from a URDF, its files resolved: what moves, where its root stands, what grasps.

    A configuration is one value per moving joint, in the order of `joints`."""

    source: str  # as the scene names it: 'example-robot-data: panda' or the URDF path as written
    robot: str  # a registry name of scene/robot_files.py, or the URDF's absolute path
    urdf: Path
    srdf: Path | None
    package_dirs: tuple[Path, ...]
    base: Pose  # the URDF root's pose in the world (x, y, z, yaw)
    joints: tuple[str, ...]  # the moving joints
    lower: tuple[float, ...]  # their limits, from the URDF
    upper: tuple[float, ...]
    fixed: tuple[tuple[str, float], ...]  # the value of every locked 1-dof joint (robot_files.locked_values)
    ee: str  # end-effector frame (a URDF link or joint name)


@dataclass(frozen=True)
class Robot:
    """A mobile base planned on a 2D car-like or holonomic state space, or (with `arm`) a
    fixed-base arm planned in its joint space."""

    name: str
    pddl_name: str
    space: str  # 'reeds-shepp' | 'dubins' | 'se2' | 'joints' (an arm)
    turning_radius: float
    footprint: tuple[Shape, ...]  # in the robot frame (x forward), origin = reference point; () for an arm
    start: Pose  # a base's start; an arm's base pose
    start_purposes: tuple[str, ...] = ()
    timing: Timing = field(default_factory=Timing)
    arm: Arm | None = None
    start_q: tuple[float, ...] = ()  # an arm's start configuration

    def start_config(self) -> tuple[float, ...]:
        """The start as a configuration of the robot's space: (x, y, yaw) or the joint values."""
        return self.start_q if self.arm is not None else self.start.xyyaw()


@dataclass(frozen=True)
class MovableObject:
    name: str
    pddl_name: str
    shapes: tuple[Shape, ...]  # in the object frame
    initial: str  # name of the placement it starts at

    def radius(self) -> float:
        return max(s.bounding_radius() for s in self.shapes)

    def turning_shape(self) -> Shape | None:
        """The first of its shapes that is not symmetric about the object's vertical axis (a
        cylinder or a sphere centred on it): such an object looks different from each approach
        angle, and would turn as a holder takes it. None for an object round about its axis."""
        return next((s for s in self.shapes if s.kind not in ("cylinder", "sphere")
                     or abs(s.at.x) > 1e-12 or abs(s.at.y) > 1e-12), None)


@dataclass(frozen=True)
class Placement:
    """A named stable pose of an object; `column` groups placements stacked above each other."""

    name: str
    pose: Pose
    column: str
    level: int  # 1 = lowest in its column
    purposes: tuple[str, ...] = ()
    objects: tuple[str, ...] | None = None  # object names allowed here; None = all


@dataclass(frozen=True)
class GraspFamily:
    """How a robot holds objects.

    kind 'radial': the continuous family of the paper. The robot faces the object's axis from any
    approach angle; the object's centre is `reach` ahead of the robot's reference point.
    `samples` approach angles (evenly spaced, random phase) instantiate each placement's grasp set;
    a roadmap expansion adds more.
    kind 'top' (arms): the end-effector frame on the object's vertical axis, `height` above the
    object frame's origin, its z axis pointing down, at any rotation about the axis; `samples`
    rotations per placement, up to `solutions` arm postures (inverse kinematics) per rotation.
    """

    robot: str
    objects: tuple[str, ...]
    kind: str  # 'radial' | 'top'
    reach: float = 0.0
    samples: int = 16
    height: float = 0.0
    solutions: int = 1


@dataclass(frozen=True)
class RobotPose:
    """A named robot pose with a symbolic meaning (a PDDL purpose), e.g. a reload station."""

    name: str
    robot: str
    pose: Pose
    purposes: tuple[str, ...]


@dataclass(frozen=True)
class PlannerOptions:
    """Per-scene planner defaults; command-line options override them."""

    precompute: bool = False  # grow every roadmap to `milestones` before the search
    expansion: bool = True  # offer roadmap-expansion actions during the search


@dataclass
class Scene:
    path: Path
    workspace: Workspace
    obstacles: tuple[Obstacle, ...]
    robots: tuple[Robot, ...]
    objects: tuple[MovableObject, ...]
    placements: tuple[Placement, ...]
    grasps: tuple[GraspFamily, ...]
    poses: tuple[RobotPose, ...] = ()
    transit: RoadmapSettings = field(default_factory=RoadmapSettings)
    transfer: RoadmapSettings = field(default_factory=RoadmapSettings)
    planner: PlannerOptions = field(default_factory=PlannerOptions)
    # line numbers of top-level entries, for located errors raised after loading
    lines: dict[str, int] = field(default_factory=dict)

    def robot(self, name: str) -> Robot:
        return self._named("robots", name)

    def object(self, name: str) -> MovableObject:
        return self._named("objects", name)

    def placement(self, name: str) -> Placement:
        return self._named("placements", name)

    def _named(self, field_name: str, name: str):
        """The item of that field with that name, by a table made once per field value (the
        search asks tens of thousands of times); StopIteration when there is none, as a scan."""
        items = getattr(self, field_name)
        cache = self.__dict__.setdefault("_by_name", {})
        known = cache.get(field_name)
        if known is None or known[0] is not items:
            known = cache[field_name] = (items, {x.name: x for x in reversed(items)})  # the first of a name wins
        found = known[1].get(name)
        if found is None:
            raise StopIteration(f"no {field_name[:-1]} named {name!r}")
        return found

    def grasp(self, robot: str, obj: str) -> GraspFamily | None:
        for g in self.grasps:
            if g.robot == robot and obj in g.objects:
                return g
        return None

    def placements_for(self, obj: str) -> list[Placement]:
        return [p for p in self.placements if p.objects is None or obj in p.objects]
