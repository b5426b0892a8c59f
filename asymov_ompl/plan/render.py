"""Pictures of a plan (docs/pictures.md): small multiples like the paper's Fig. 5 (one panel per
motion, in the world of its step) and an animation of the whole plan; a plan with a schedule
(format asymov-plan/2) is animated on the schedule's clock, several robots moving at once (its
Gantt chart: plan/gantt.py).

Matplotlib's object API on the Agg canvas (no pyplot, no display): nothing global is touched, so
rendering is safe inside the planner's process and in tests.
"""
from __future__ import annotations

import math
import shutil
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon, Rectangle
from PIL import Image

from ..errors import InputError
from ..geometry.shapes import compose
from ..scene.model import Scene, Shape
from ..symbolic.effects import Compose, Decompose, Motion
from ..symbolic.task import SymbolicTask
from .files import atomic_path
from .plan_io import path_length
from .postprocess import advance, footprint_of, world_replay

PANEL_W = 3.5  # inches per panel of the figure
TITLE_H = 0.32  # inches above each panel for its title
LEGEND_H = 0.45  # inches for the legend row
COLS = 4  # panels per row at most
POSES = 5  # robot footprints drawn along each motion
ANIM_W = 6.4  # inches, width of the animation
ANIM_TITLE_H = 0.35  # inches
FRAME_STEP = 0.2  # m of path between animation frames (longer for a long plan)
MAX_FRAMES = 400  # frames along the motions at most (memory: a GIF is assembled in memory)
HOLD_FRAMES = 4  # frames showing a take or a put
FRAME_DT = 0.4  # s of the schedule between animation frames at most (0.2 m at 0.5 m/s; format 2)
ANIM_LINE_H = 0.16  # inches per further title line (format 2: the clock, then each running action)
FPS = 20
OBJECT_COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf"]
ROBOT = "#222222"
OBSTACLE = "#8c8c8c"


def render_plan(doc: dict, scene: Scene, task: SymbolicTask, out: Path, dpi: int = 100) -> dict:
    """Write `out` (.png: the figure; .gif, .mp4: the animation). Returns what was drawn:
    {"path", "size": (w, h) pixels, "panels": [(x0, y0, x1, y1) pixel boxes, top-left origin]
    and "titles" (one per panel) for a figure, "frames": n for an animation}; the animation of a
    plan with a schedule (format asymov-plan/2) also has "times": each frame's instant, seconds."""
    out = Path(out)
    ext = output_kind(out)
    world = _World(doc, scene, task)
    with atomic_path(out) as tmp:
        drawn = world.figure(tmp, dpi) if ext == ".png" else world.animation(tmp, dpi, ext)
    return {**drawn, "path": out} if isinstance(drawn, dict) and "path" in drawn else drawn


def panel_boxes(fig, axes) -> dict:
    """The saved figure's size in pixels, each panel's box (left, top, right, bottom) and title."""
    size = fig.canvas.get_width_height()
    panels = []
    for ax in axes:
        x0, y0, x1, y1 = ax.get_position().extents
        panels.append((round(x0 * size[0]), round((1 - y1) * size[1]), round(x1 * size[0]), round((1 - y0) * size[1])))
    return {"size": size, "panels": panels, "titles": [ax.get_title(loc="left") for ax in axes]}


def step_title(i: int, step: dict, eff, task: SymbolicTask) -> str:
    """'i: ACTION' and its gist; i is the action's index in the plan JSON (from 0). The pictures'
    panel titles and animation captions, planar or 3D."""
    show, short = task.show, lambda p: short_position(p, task)
    if isinstance(eff, Motion):
        gist = f"{entity_name(eff.entity, task)} {short(eff.start)} \u2192 {short(eff.goal)}"
    elif isinstance(eff, Compose):
        gist = f"{show(eff.robot)} takes {show(eff.obj)} at {short(eff.obj_pos)}"
    elif isinstance(eff, Decompose):
        gist = f"{show(eff.robot)} puts {show(eff.obj)} on {short(eff.obj_pos)}"
    else:
        gist = " ".join(step["args"])
    return f"{i}: {step['action']} {gist}"


def entity_name(e: str, task: SymbolicTask) -> str:
    """A robot as written, a composed robot upper-case (R-S)."""
    return task.show(e).upper() if e in task.vocabulary.composed else task.show(e)


def short_position(position: str, task: SymbolicTask) -> str:
    """start / a pose name / 'S@stack-1-3' (a grasp of S) / 'stack-1-3' (carried there)."""
    p = task.vocabulary.positions[position]
    if p.kind == "pose":
        return p.pose
    if p.kind == "grasp":
        return f"{p.obj}@{p.site}"
    return p.site


def output_kind(out: Path) -> str:
    """The extension of a file render_plan can write, or an InputError saying what it can."""
    ext = Path(out).suffix.lower()
    if ext not in (".png", ".gif", ".mp4"):
        raise InputError(f"cannot render to '{Path(out).suffix or Path(out).name}': use .png (figure), .gif or "
                         ".mp4 (animation)", file=out)
    if ext == ".mp4" and shutil.which("ffmpeg") is None:
        raise InputError("an .mp4 needs the ffmpeg program, which is not on PATH: install it, or write "
                         "a .gif instead", file=out)
    return ext


def figure_layout(n_motions: int, scene: Scene) -> tuple[int, int, float, float]:
    """(rows, cols, width, height in inches) of the figure: the initial state, one panel per motion,
    the final state. Sizes are multiples of 1/4 in, so the PNG is exactly (width x dpi, height x dpi)
    pixels (rounded down) for any dpi."""
    n = n_motions + 2
    cols = min(COLS, n)
    rows = math.ceil(n / cols)
    ws = scene.workspace
    panel_h = PANEL_W * (ws.ymax - ws.ymin) / (ws.xmax - ws.xmin)
    return rows, cols, _quarter(cols * PANEL_W), _quarter(rows * (panel_h + TITLE_H) + LEGEND_H)


class _World:
    """The plan replayed once: for every step, the world before it (who is where)."""

    def __init__(self, doc: dict, scene: Scene, task: SymbolicTask):
        self.scene, self.task, self.vocab = scene, task, task.vocabulary
        self.steps = list(world_replay(doc["plan"], task, scene))
        self.rejected = (doc.get("rejected") or {}).get("index")  # the action the validator rejected
        self.colour = {o.pddl_name.lower(): OBJECT_COLOURS[i % len(OBJECT_COLOURS)]
                       for i, o in enumerate(scene.objects)}
        radius = max((o.radius() for o in scene.objects), default=0.0)
        self.label_gap = radius + 0.35  # stack labels below the largest disk
        self.timeline = Timeline(doc, scene, task, self.steps) if has_schedule(doc) else None

    # --- drawing primitives ---------------------------------------------------------------
    def shape_patch(self, sh: Shape, parent, **style):
        x, y, yaw = compose(tuple(parent), sh.at.xyyaw())
        if sh.kind == "box":
            hx, hy = 0.5 * sh.size[0], 0.5 * sh.size[1]
            c, s = math.cos(yaw), math.sin(yaw)
            corners = [(x + c * u - s * v, y + s * u + c * v) for u, v in ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy))]
            return Polygon(corners, closed=True, **style)
        return Circle((x, y), sh.radius, **style)

    def background(self, ax):
        ws = self.scene.workspace
        ax.set_xlim(ws.xmin - 0.15, ws.xmax + 0.15)
        ax.set_ylim(ws.ymin - 0.15, ws.ymax + 0.15)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        for side in ax.spines.values():
            side.set_visible(False)
        ax.add_patch(Rectangle((ws.xmin, ws.ymin), ws.xmax - ws.xmin, ws.ymax - ws.ymin, facecolor="#fbfbf8",
                               edgecolor="black", linewidth=1.2, zorder=0))
        for o in self.scene.obstacles:
            for sh in o.shapes:
                ax.add_patch(self.shape_patch(sh, o.pose.xyyaw(), facecolor=OBSTACLE, edgecolor="#555555",
                                              linewidth=0.6, zorder=1))
        columns: dict[str, tuple[float, float]] = {}
        for p in self.scene.placements:
            columns.setdefault(p.column, (p.pose.x, p.pose.y))
        for name, (x, y) in columns.items():
            ax.plot([x], [y], marker="+", color="#999999", markersize=5, zorder=1)
            ax.text(x, y - self.label_gap, name, ha="center", va="top", fontsize=6.5, color="#555555", zorder=1)

    def objects(self, ax, site: dict):
        """The placed objects, lower levels first so that a smaller disk on top stays visible."""
        placed = sorted(site.items(), key=lambda kv: self.scene.placement(kv[1]).level)
        for o, s in placed:
            obj = self.scene.object(self.vocab.entity_of[o])
            for sh in obj.shapes:
                ax.add_patch(self.shape_patch(sh, self.scene.placement(s).pose.xyyaw(), facecolor=self.colour[o],
                                              edgecolor="black", linewidth=0.5, zorder=2))

    def body(self, ax, entity: str, q, alpha: float = 1.0, zorder: int = 4, solid: bool = True):
        """A robot's footprint (outline, heading tick, light fill when solid) and the object it
        carries (filled when solid, a faint disc otherwise)."""
        robot, fp = footprint_of(entity, self.task, self.scene)
        held = self.vocab.composed.get(entity, (None, None))[1]
        for part, sh in fp.shapes():
            if part == "held":
                face = to_rgba(self.colour[held], 1.0 if solid else 0.12 * alpha + 0.05)
                edge = to_rgba("black", 0.8) if solid else to_rgba(self.colour[held], alpha)
                ax.add_patch(self.shape_patch(sh, q, facecolor=face, edgecolor=edge, linewidth=0.6,
                                              zorder=zorder + 1))
            else:
                face = to_rgba("#d9d9d9", 0.9) if solid else "none"
                ax.add_patch(self.shape_patch(sh, q, facecolor=face, edgecolor=to_rgba(ROBOT, alpha),
                                              linewidth=1.0, zorder=zorder + 2))
        front = max(sh.at.x + (0.5 * sh.size[0] if sh.kind == "box" else sh.radius) for sh in robot.footprint)
        if held is not None:  # the fork: from the reference point to the held object's centre
            front = self.scene.grasp(robot.name, self.vocab.entity_of[held]).reach
        c, s = math.cos(q[2]), math.sin(q[2])
        ax.plot([q[0], q[0] + front * c], [q[1], q[1] + front * s], color=to_rgba(ROBOT, alpha), linewidth=1.0,
                zorder=zorder + 2)

    def trajectory(self, ax, path: np.ndarray, colour: str):
        """The path of the reference point; the reversing stretches dashed."""
        step = np.diff(path[:, :2], axis=0)
        fwd = step[:, 0] * np.cos(path[:-1, 2]) + step[:, 1] * np.sin(path[:-1, 2]) >= 0
        start = 0
        for k in range(1, len(fwd) + 1):
            if k == len(fwd) or fwd[k] != fwd[start]:
                seg = path[start:k + 1]
                ax.plot(seg[:, 0], seg[:, 1], color=colour, linewidth=1.3, zorder=3,
                        linestyle="-" if fwd[start] else (0, (2.5, 1.5)))
                start = k
        ax.plot(*path[0, :2], marker="o", color=colour, markersize=3, zorder=3)

    def others(self, ax, config: dict, mover: str | None):
        for e, q in config.items():
            if e != mover:
                self.body(ax, e, q, alpha=1.0)

    def title(self, i: int, step: dict, eff) -> str:
        return step_title(i, step, eff, self.task)

    def short_entity(self, e: str) -> str:
        return entity_name(e, self.task)

    def path_colour(self, entity: str) -> str:
        held = self.vocab.composed.get(entity, (None, None))[1]
        return self.colour[held] if held else ROBOT

    # --- the figure -----------------------------------------------------------------------
    def figure(self, out: Path, dpi: int) -> dict:
        motions = [(i, step, eff, config, site) for i, step, eff, config, site in self.steps
                   if isinstance(eff, Motion)]
        rows, cols, w, h = figure_layout(len(motions), self.scene)
        fig = Figure(figsize=(w, h), dpi=dpi)
        FigureCanvasAgg(fig)
        legend_h = LEGEND_H / h
        panel_h = (1.0 - legend_h) / rows
        title_frac = TITLE_H / h
        axes = []
        for k in range(len(motions) + 2):
            r, c = divmod(k, cols)
            box = [c / cols + 0.004, 1.0 - (r + 1) * panel_h + 0.004, 1.0 / cols - 0.008, panel_h - title_frac - 0.004]
            axes.append(fig.add_axes(box))
        ax = axes[0]
        self.background(ax)
        self.objects(ax, self.initial_site())
        self.others(ax, self.initial_config(), None)
        ax.set_title("initial state", fontsize=8, loc="left")
        for ax, (i, step, eff, config, site) in zip(axes[1:-1], motions):
            self.background(ax)
            self.objects(ax, site)
            self.others(ax, config, eff.entity)
            path = np.asarray(step["motion"]["path"], dtype=float)
            colour = self.path_colour(eff.entity)
            self.trajectory(ax, path, colour)
            for j, q in enumerate(_along(path, POSES)):
                self.body(ax, eff.entity, q, alpha=0.3 + 0.7 * j / (POSES - 1), solid=j == POSES - 1)
            bad = i == self.rejected
            when = f"  [{step['t_start']:.1f}\u2013{step['t_end']:.1f} s]" if self.timeline else ""
            ax.set_title(self.title(i, step, eff) + when + (" (rejected)" if bad else ""), fontsize=7.5,
                         loc="left", color="#c00000" if bad else "black")
            ax.text(0.975, 0.035, f"{path_length(path):.1f} m", transform=ax.transAxes, ha="right", va="bottom",
                    fontsize=6.5, color="#444444", zorder=8)
        ax = axes[-1]
        self.background(ax)
        config, site = self.final()
        self.objects(ax, site)
        self.others(ax, config, None)
        end = f" (t = {self.timeline.makespan:.1f} s)" if self.timeline else ""
        ax.set_title("final state" + end, fontsize=8, loc="left")
        handles = [Circle((0, 0), 1, facecolor=self.colour[o.pddl_name.lower()], edgecolor="black", linewidth=0.5)
                   for o in self.scene.objects]
        labels = [f"object {o.name}" for o in self.scene.objects]
        handles += [Line2D([], [], color=ROBOT, linewidth=1.3), Line2D([], [], color=ROBOT, linewidth=1.3,
                                                                      linestyle=(0, (2.5, 1.5)))]
        labels += ["path (transit; a transfer in its object's colour)", "reversing"]
        fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=7, frameon=False,
                   bbox_to_anchor=(0.5, 0.0), handlelength=2.2)
        fig.savefig(out, dpi=dpi, format="png")
        return {"path": out, **panel_boxes(fig, axes)}

    def final(self) -> tuple[dict, dict]:
        """(config, site) after the last step."""
        if not self.steps:
            return self.initial_config(), self.initial_site()
        _, step, eff, config, site = self.steps[-1]
        config, site = dict(config), dict(site)
        advance(step, eff, config, site, self.task)
        return config, site

    def initial_config(self) -> dict:
        return {r.pddl_name.lower(): tuple(r.start.xyyaw()) for r in self.scene.robots}

    def initial_site(self) -> dict:
        return {o.pddl_name.lower(): o.initial for o in self.scene.objects}

    # --- the animation --------------------------------------------------------------------
    def frames(self, spacing: float):
        """(title, config, site, mover, trail) per frame: about `spacing` metres apart along every
        motion, holding a while at each take and put, and at the end."""
        config, site = self.initial_config(), self.initial_site()
        yield "initial state", config, site, None, None
        for i, step, eff, config, site in self.steps:
            title = self.title(i, step, eff)
            if isinstance(eff, Motion):
                path = np.asarray(step["motion"]["path"], dtype=float)
                for k in _frame_indices(path, spacing):
                    yield title, {**config, eff.entity: tuple(path[k])}, site, eff.entity, path[:k + 1]
            elif isinstance(eff, (Compose, Decompose)):
                for _ in range(HOLD_FRAMES):
                    yield title, config, site, None, None
        config, site = self.final()
        for _ in range(2 * HOLD_FRAMES):
            yield "final state", config, site, None, None

    def animation(self, out: Path, dpi: int, ext: str) -> dict:
        """Blitted frames: the static world is drawn once, each frame redraws only what moves
        (a full redraw is ~10x slower)."""
        if self.timeline is not None:
            instants = self.timeline.frames()
            lines = 1 + max(1, max(len(f.running) for f in instants))
            scenes = [(self.clock_title(f), f.config, f.site, f.trails) for f in instants]
        else:
            lines = 1
            total = sum(path_length(s["motion"]["path"]) for _, s, eff, _, _ in self.steps
                        if isinstance(eff, Motion))
            spacing = max(FRAME_STEP, total / MAX_FRAMES)
            scenes = ((text, config, site, {} if trail is None else {mover: trail})
                      for text, config, site, mover, trail in self.frames(spacing))
        w, h = animation_size(self.scene, lines)
        fig = Figure(figsize=(w, h), dpi=dpi)
        canvas = FigureCanvasAgg(fig)
        ax = fig.add_axes([0.01, 0.01, 0.98, 1.0 - (ANIM_TITLE_H + ANIM_LINE_H * (lines - 1)) / h])
        self.background(ax)
        title = ax.set_title(" ", fontsize=9 if lines == 1 else 8.5, loc="left")
        canvas.draw()
        clean = canvas.copy_from_bbox(fig.bbox)

        def frames():
            for text, config, site, trails in scenes:
                canvas.restore_region(clean)
                before = set(ax.get_children())
                self.objects(ax, site)
                for mover, trail in trails.items():
                    self.trajectory(ax, trail, self.path_colour(mover))
                self.others(ax, config, None)
                drawn = sorted((a for a in ax.get_children() if a not in before), key=lambda a: a.get_zorder())
                title.set_text(text)
                for a in drawn + [title]:
                    ax.draw_artist(a)
                yield np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
                for a in drawn:
                    a.remove()

        count = _write_video(frames(), out, ext)
        info = {"path": out, "size": canvas.get_width_height(), "frames": count}
        if self.timeline is not None:
            info["times"] = [f.t for f in instants][:count]
        return info

    def clock_title(self, f: "Instant") -> str:
        """'t = 12.3 s', then one line per action running at that instant (by index)."""
        lines = [f"t = {f.t:.1f} s"]
        lines += [self.title(i, self.steps[i][1], self.steps[i][2]) for i in f.running]
        if f.t >= self.timeline.makespan and not f.running:
            lines.append("final state")
        return "\n".join(lines)


def animation_size(scene: Scene, lines: int = 1) -> tuple[float, float]:
    """(width, height) of the animation in inches (multiples of 1/4 in: exact pixel sizes) with
    `lines` lines of title (1 for a plan without schedule; with one: the clock, then as many
    lines as the most actions running at once, at least one)."""
    ws = scene.workspace
    return ANIM_W, _quarter(ANIM_W * (ws.ymax - ws.ymin) / (ws.xmax - ws.xmin) + ANIM_TITLE_H
                            + ANIM_LINE_H * (lines - 1))


def has_schedule(doc: dict) -> bool:
    """Does the document carry a schedule (format asymov-plan/2, solved: every step timed)?"""
    return (doc.get("format") == "asymov-plan/2" and isinstance(doc.get("schedule"), dict)
            and all("t_start" in s and "t_end" in s for s in doc.get("plan") or []))


def no_schedule(doc: dict, source=None) -> InputError:
    """The error for a document without a schedule where one is needed."""
    what = doc.get("format", "unknown")
    if what == "asymov-plan/2" and not doc.get("solved", True):
        what += ", not solved"
    return InputError(f"has no schedule (format {what}): only a plan document of format asymov-plan/2, as "
                      f"`asymov plan` writes it, has one", file=source)


@dataclass
class Instant:
    """The world at time t of a plan's schedule (format 2)."""

    t: float
    config: dict  # PDDL robot or composed robot -> (x, y, yaw), as in world_replay
    site: dict  # PDDL object -> placement name (objects carried or being taken/put are handled below)
    running: list[int]  # indices of the actions with t_start <= t < t_end
    trails: dict = field(default_factory=dict)  # moving entity -> the path it travelled in its motion so far
    robots: dict = field(default_factory=dict)  # scene robot name -> (x, y, yaw)
    carrying: dict = field(default_factory=dict)  # scene robot name -> scene object name it holds


class Timeline:
    """A plan document with a schedule (format asymov-plan/2) on the schedule's clock: where
    everything is at any instant (docs/pictures.md, "The animation"). A motion moves its robot
    linearly in x, y and yaw between the path states at the motion's `times`; before it, the robot
    stands where its last motion ended. An object taken leaves its site at the take's t_end (until
    then the robot, empty, stands at it); one put arrives on its site at the put's t_start (the
    robot is empty from then). The steps are applied in the order of the plan list: actions of one
    robot, and any two actions that touch one object, are ordered in time as in the list."""

    def __init__(self, doc: dict, scene: Scene, task: SymbolicTask, steps: list | None = None):
        if not has_schedule(doc):
            raise no_schedule(doc)
        self.scene, self.task, self.vocab = scene, task, task.vocabulary
        self.steps = steps if steps is not None else list(world_replay(doc["plan"], task, scene))
        self.span = [(float(s["t_start"]), float(s["t_end"])) for _, s, _, _, _ in self.steps]
        self.makespan = max([float(doc["schedule"].get("makespan", 0.0))] + [t1 for _, t1 in self.span])
        self.motions = {}  # step index -> (times, path with yaw unwrapped)
        for i, step, eff, _, _ in self.steps:
            if isinstance(eff, Motion):
                path = np.asarray(step["motion"]["path"], dtype=float).reshape(-1, 3).copy()
                times = step["motion"].get("times")
                t0, t1 = self.span[i]
                if times is None or len(times) != len(path):  # not as documented: even steps in time
                    times = np.linspace(t0, t1, len(path))
                path[:, 2] = path[0, 2] + np.concatenate(
                    [[0.0], np.cumsum(np.remainder(np.diff(path[:, 2]) + math.pi, 2 * math.pi) - math.pi)])
                self.motions[i] = (np.asarray(times, dtype=float), path)

    def frame_times(self) -> np.ndarray:
        """The animation's instants: 0 to the makespan evenly, at most FRAME_DT apart (and at most
        MAX_FRAMES intervals: further apart for a plan longer than MAX_FRAMES x FRAME_DT s)."""
        if self.makespan <= 0.0:
            return np.zeros(1)
        n = max(1, math.ceil(self.makespan / max(FRAME_DT, self.makespan / MAX_FRAMES) - 1e-9))
        return np.linspace(0.0, self.makespan, n + 1)

    def frames(self) -> list[Instant]:
        """The world at each frame time, the final state held a little longer at the end."""
        out = [self.at(float(t)) for t in self.frame_times()]
        return out + [out[-1]] * (2 * HOLD_FRAMES)

    def at(self, t: float) -> Instant:
        config = {r.pddl_name.lower(): tuple(r.start.xyyaw()) for r in self.scene.robots}
        site = {o.pddl_name.lower(): o.initial for o in self.scene.objects}
        running, trails = [], {}
        for i, step, eff, _, _ in self.steps:
            t0, t1 = self.span[i]
            if t0 <= t < t1:
                running.append(i)
            if isinstance(eff, Motion) and eff.entity in config:  # (not: a schedule out of order)
                if t >= t1:
                    config[eff.entity] = tuple(self.motions[i][1][-1])
                elif t >= t0:
                    q, trail = self._moving(i, t)
                    config[eff.entity] = q
                    trails[eff.entity] = trail
            elif isinstance(eff, Compose) and t >= t1 and eff.robot in config:
                config[eff.composite] = config.pop(eff.robot)
                site.pop(eff.obj, None)
            elif isinstance(eff, Decompose) and t >= t0 and eff.composite in config:
                config[eff.robot] = config.pop(eff.composite)
                site[eff.obj] = self.vocab.positions[eff.obj_pos].site
        robots, carrying = {}, {}
        for e, q in config.items():
            rp, op = self.vocab.composed.get(e, (e, None))
            robots[self.vocab.entity_of[rp]] = q
            if op is not None:
                carrying[self.vocab.entity_of[rp]] = self.vocab.entity_of[op]
        return Instant(t, config, site, running, trails, robots, carrying)

    def _moving(self, i: int, t: float) -> tuple[tuple, np.ndarray]:
        """(pose at t, the path travelled so far) of motion i, t within its span."""
        times, path = self.motions[i]
        if len(path) == 1:
            return tuple(path[0]), path[:1]
        k = int(np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(path) - 2))
        dt = times[k + 1] - times[k]
        u = min(1.0, max(0.0, (t - times[k]) / dt)) if dt > 0 else 1.0
        q = path[k] + u * (path[k + 1] - path[k])
        return (float(q[0]), float(q[1]), float(q[2])), np.vstack([path[:k + 1], q])


def _quarter(inches: float) -> float:
    return math.ceil(inches * 4.0 - 1e-9) / 4.0


def _write_video(frames, out: Path, ext: str) -> int:
    """GIF with Pillow (one palette, from the first frame: no per-frame quantisation); MP4 by
    piping raw RGB to ffmpeg."""
    count = 0
    if ext == ".gif":
        first = Image.fromarray(next(frames))
        palette = first.quantize(colors=128, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
        rest = []
        for f in frames:
            rest.append(Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE))
        palette.save(out, save_all=True, append_images=rest, duration=round(1000 / FPS), loop=0)
        return 1 + len(rest)
    proc = None
    for f in frames:
        if proc is None:
            h, w = f.shape[:2]
            proc = subprocess.Popen(["ffmpeg", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24",
                                     "-s", f"{w}x{h}", "-r", str(FPS), "-i", "-", "-vf",
                                     "pad=ceil(iw/2)*2:ceil(ih/2)*2:color=white", "-pix_fmt", "yuv420p", str(out)],
                                    stdin=subprocess.PIPE, stderr=subprocess.PIPE)
        try:
            proc.stdin.write(f.tobytes())
        except BrokenPipeError:  # ffmpeg stopped: its message follows
            break
        count += 1
    _, err = proc.communicate()
    if proc.returncode != 0:
        raise InputError(f"ffmpeg could not write the video: {err.decode(errors='replace').strip()}", file=out)
    return count


def _along(path: np.ndarray, k: int) -> list:
    """k configurations evenly spaced by arc length along the path, both ends included."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path[:, :2], axis=0).T))])
    idx = np.searchsorted(s, np.linspace(0.0, s[-1], k)).clip(0, len(path) - 1)
    return [path[i] for i in idx]


def _frame_indices(path: np.ndarray, step: float) -> list[int]:
    """Indices of the path states about `step` metres apart, the last one included."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path[:, :2], axis=0).T))])
    n = max(1, math.ceil(s[-1] / step))
    idx = sorted(set(np.searchsorted(s, np.linspace(0.0, s[-1], n + 1)).clip(0, len(path) - 1).tolist()))
    return idx
