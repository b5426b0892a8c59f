"""The robot files a scene names: example-robot-data's registry, URDF and SRDF reading.

Why here: these are file readers. The scene loader resolves an arm's files with them (so a missing
URDF or an unknown joint is reported at its key), the planner's arm body (geometry/articulated.py)
and the independent validator (checker/) both start from what they resolve, and neither reads the
other's kinematics.
"""
from __future__ import annotations

import os
import sys
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError

ROBOTS_SUBDIR = Path("cmeel.prefix") / "share" / "example-robot-data" / "robots"


@dataclass(frozen=True)
class RobotEntry:
    """An example-robot-data robot: files relative to the robots folder, and the defaults."""

    urdf: str
    srdf: str | None
    ee: str
    joints: tuple[str, ...] | None = None  # moving joints by default (None: every 1-dof joint)
    fixed: tuple[tuple[str, float], ...] = ()  # default values of locked joints


_PANDA_ARM = tuple(f"panda_joint{i}" for i in range(1, 8))
# Fingers open (0.04 m each): the larger gripper volume, so approach motions stay conservative.
_PANDA_FIXED = (("panda_finger_joint1", 0.04),)
ROBOTS: dict[str, RobotEntry] = {
    "panda": RobotEntry("panda_description/urdf/panda.urdf", "panda_description/srdf/panda.srdf",
                        "panda_hand_tcp", _PANDA_ARM, _PANDA_FIXED),
    # same arm, links approximated by spheres and cylinders
    "panda_collision": RobotEntry("panda_description/urdf/panda_collision.urdf",
                                  "panda_description/srdf/panda.srdf", "panda_hand_tcp", _PANDA_ARM, _PANDA_FIXED),
    "ur3": RobotEntry("ur_description/urdf/ur3_robot.urdf", "ur_description/srdf/ur5.srdf", "tool0"),
    "ur5": RobotEntry("ur_description/urdf/ur5_robot.urdf", "ur_description/srdf/ur5.srdf", "tool0"),
    "ur10": RobotEntry("ur_description/urdf/ur10_robot.urdf", "ur_description/srdf/ur5.srdf", "tool0"),
}


def robots_dir() -> Path:
    """example-robot-data's robots folder (the 6.0.0 wheel has data and no Python module)."""
    roots = [sys.prefix, *sys.path]
    for root in roots:
        for sub in (Path("lib") / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages", Path()):
            d = Path(root) / sub / ROBOTS_SUBDIR
            if d.is_dir():
                return d
    raise InputError(f"example-robot-data's robot files were expected in {ROBOTS_SUBDIR} under sys.prefix "
                     f"or a sys.path entry, and are not there (is example-robot-data installed?)")


@dataclass(frozen=True)
class UrdfJoint:
    kind: str
    parent: str
    child: str
    mimic: tuple[str, float, float] | None  # leader, multiplier, offset
    limits: tuple[float, float] | None = None  # <limit lower upper>, when both are given


def _xml_root(path: Path, kind: str) -> ET.Element:
    """The root element of a robot's XML file (URDF, SRDF), or an InputError naming the file."""
    try:
        return ET.parse(path).getroot()
    except (ET.ParseError, OSError) as e:
        article = "an" if kind == "SRDF" else "a"
        raise InputError(f"{article} {kind} (XML) file was expected: {e}", file=path) from None


def read_urdf_joints(urdf: Path) -> dict[str, UrdfJoint]:
    """The joints of a URDF as written (pinocchio drops fixed joints and ignores mimic tags)."""
    root = _xml_root(urdf, "URDF")
    joints = {}
    for j in root.iter("joint"):
        parent, child, mimic = j.find("parent"), j.find("child"), j.find("mimic")
        if parent is None or child is None or j.get("name") is None:
            continue  # transmissions also hold <joint> tags
        m = None
        if mimic is not None:
            m = (mimic.get("joint"), float(mimic.get("multiplier", 1.0)), float(mimic.get("offset", 0.0)))
        lim, limits = j.find("limit"), None
        if lim is not None and lim.get("lower") is not None and lim.get("upper") is not None:
            try:
                limits = (float(lim.get("lower")), float(lim.get("upper")))
            except ValueError:
                raise InputError(f"joint {j.get('name')!r}: numbers were expected in <limit lower upper>",
                                 file=urdf) from None
        joints[j.get("name")] = UrdfJoint(j.get("type", ""), parent.get("link"), child.get("link"), m, limits)
    return joints


def read_srdf_disabled(srdf: Path) -> set[frozenset[str]]:
    """The SRDF's disable_collisions link pairs."""
    root = _xml_root(srdf, "SRDF")
    return {frozenset((d.get("link1"), d.get("link2"))) for d in root.iter("disable_collisions")}


def resolve(robot: str | os.PathLike, srdf, package_dirs: Sequence
             ) -> tuple[str, Path, Path | None, RobotEntry | None, list[str]]:
    """name, URDF, SRDF (or None), registry entry (or None) and the package folders for meshes."""
    share = None
    try:
        rdir = robots_dir()
        share = rdir.parent.parent  # resolves package://example-robot-data/robots/...
    except InputError:
        rdir = None
    entry = None
    text = os.fspath(robot)
    if text in ROBOTS:
        if rdir is None:
            robots_dir()  # raises the message naming the missing folder
        entry = ROBOTS[text]
        urdf, name = rdir / entry.urdf, text
        default_srdf = rdir / entry.srdf if entry.srdf else None
    elif text.endswith(".urdf") or os.sep in text or Path(text).exists():
        urdf, name, default_srdf = Path(text), Path(text).stem, None
    else:
        raise InputError(f"a robot name ({', '.join(sorted(ROBOTS))}) or a path to a .urdf file was expected, "
                         f"got {text!r}")
    if not urdf.is_file():
        raise InputError("the URDF file was expected here and does not exist", file=urdf)
    if srdf == "auto":
        srdf_path = default_srdf
    elif srdf is None:
        srdf_path = None
    else:
        srdf_path = Path(srdf)
    if srdf_path is not None and not srdf_path.is_file():
        raise InputError("the SRDF file was expected here and does not exist", file=srdf_path)
    dirs = [os.fspath(d) for d in package_dirs]
    dirs += [os.fspath(p) for p in list(urdf.resolve().parents)[:3]]
    if share is not None:
        dirs.append(os.fspath(share))
    return name, urdf, srdf_path, entry, dirs


def read_srdf_default(srdf: Path) -> dict[str, float]:
    """Joint values of the SRDF's group_state named "default" (every group), {} without one."""
    root = _xml_root(srdf, "SRDF")
    out = {}
    for gs in root.iter("group_state"):
        if gs.get("name") != "default":
            continue
        for j in gs.iter("joint"):
            try:
                out[j.get("name")] = float(j.get("value"))
            except (TypeError, ValueError):
                raise InputError(f"group_state default: a number was expected for joint {j.get('name')!r}",
                                 file=srdf) from None
    return out


def locked_values(joints: dict[str, UrdfJoint], moving: Sequence[str], given: dict[str, float],
                  srdf: Path | None, entry: RobotEntry | None) -> dict[str, float]:
    """The value of every locked 1-dof joint (revolute, prismatic), one rule for the planner and
    the validator: the scene's `fixed`, else the registry's default (example-robot-data), else
    the SRDF's "default" posture, else 0; clipped into the joint's limits; a mimic joint not given
    follows its leader (value = multiplier * leader + offset)."""
    default = read_srdf_default(srdf) if srdf is not None else {}
    preset = dict(entry.fixed) if entry is not None else {}
    out: dict[str, float] = {}
    for n, j in joints.items():
        if n in moving or j.kind not in ("revolute", "prismatic"):
            continue
        v = given.get(n, preset.get(n, default.get(n, 0.0)))
        if j.limits is not None:
            v = min(max(v, j.limits[0]), j.limits[1])
        out[n] = float(v)
    for n, j in joints.items():
        if n in out and j.mimic and n not in given and n not in preset:
            lead, mult, off = j.mimic
            if lead in out or lead in moving:
                out[n] = mult * out.get(lead, 0.0) + off
    return out
