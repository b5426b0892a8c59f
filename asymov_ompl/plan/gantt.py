"""The Gantt chart of a plan's schedule (format asymov-plan/2; docs/pictures.md, "The Gantt chart"):
one row per robot, a bar per action from its t_start to its t_end, coloured by kind.

Matplotlib's object API on the Agg canvas, as plan/render.py (no pyplot, no display).
"""
from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle

from ..errors import InputError
from ..scene.model import Scene
from ..symbolic.effects import Compose, Decompose, Motion
from ..symbolic.task import SymbolicTask
from .files import atomic_path
from .postprocess import world_replay
from .render import _quarter, has_schedule, no_schedule

KINDS = {  # kind -> (legend label, bar colour)
    "transit": ("transit", "#9ecae1"),
    "transfer": ("transfer (carrying)", "#fdae6b"),
    "take-put": ("take / put", "#74c476"),
    "symbolic": ("symbolic", "#bcbddc"),
}
NO_ROBOT = "(no robot)"  # the row of the actions no robot performs
ROW_H = 0.42  # inches per row
LEFT = 0.85  # inches for the row labels
RIGHT = 0.25
TOP = 0.45  # inches for the title
BOTTOM = 0.7  # inches for the time axis and the legend
INCH_PER_S = 0.1  # the time axis, between MIN_W and MAX_W inches wide in all
MIN_W, MAX_W = 6.0, 16.0
BAR = 0.7  # bar height, in rows
LABEL_PT, SMALL_PT = 7.0, 5.5  # font sizes: a label across its bar; an index set upright in a narrow bar


def kind_of(step: dict, eff) -> str:
    """transit / transfer (a motion of a composed robot, or on a TA roadmap) / take-put / symbolic."""
    if isinstance(eff, Motion):
        return "transfer" if eff.roadmap == "ta" or (step.get("motion") or {}).get("roadmap") == "TA" else "transit"
    if isinstance(eff, (Compose, Decompose)):
        return "take-put"
    return "symbolic"


def gantt_rows(doc: dict, scene: Scene) -> list[str]:
    """The chart's rows, top to bottom: the scene's robots, then NO_ROBOT if an action has none
    (a robot named in the plan but not in the scene gets its row too)."""
    rows = [r.name for r in scene.robots]
    for s in doc["plan"]:
        r = s.get("robot")
        if r is not None and r not in rows:
            rows.append(r)
    if any(s.get("robot") is None for s in doc["plan"]):
        rows.append(NO_ROBOT)
    return rows


def gantt_layout(doc: dict, scene: Scene) -> tuple[float, float]:
    """(width, height) of the chart in inches, multiples of 1/4 in (exact pixel sizes for any dpi):
    INCH_PER_S of time axis per second of the makespan (within MIN_W..MAX_W in all), ROW_H a row."""
    span = _span(doc)
    w = min(MAX_W, max(MIN_W, LEFT + RIGHT + INCH_PER_S * span))
    return _quarter(w), _quarter(TOP + BOTTOM + ROW_H * len(gantt_rows(doc, scene)))


def render_gantt(doc: dict, scene: Scene, task: SymbolicTask, out: Path, dpi: int = 100,
                 source: str | Path | None = None) -> dict:
    """Write the Gantt chart of the document's schedule to `out` (.png). Returns {"path", "size":
    (w, h) pixels, "bars": one per action, "rows": the row names top to bottom, "labels": the text
    of each bar (by action index)}. A document without a schedule (format 1) is an InputError
    naming `source`."""
    out = Path(out)
    if out.suffix.lower() != ".png":
        raise InputError(f"cannot write a Gantt chart to '{out.suffix or out.name}': use .png", file=out)
    if not has_schedule(doc):
        raise no_schedule(doc, source)
    steps = list(world_replay(doc["plan"], task, scene))
    rows = gantt_rows(doc, scene)
    w, h = gantt_layout(doc, scene)
    span = _span(doc)
    fig = Figure(figsize=(w, h), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes([LEFT / w, BOTTOM / h, 1.0 - (LEFT + RIGHT) / w, 1.0 - (TOP + BOTTOM) / h])
    xmax = span * 1.02 if span > 0 else 1.0
    ax.set_xlim(0.0, xmax)
    ax.set_ylim(len(rows) - 0.5, -0.5)  # the first row on top
    ax.set_yticks(range(len(rows)), rows, fontsize=8)
    ax.tick_params(axis="x", labelsize=7)
    ax.set_xlabel("time (s)", fontsize=8)
    ax.grid(axis="x", color="#e3e3e3", linewidth=0.6, zorder=0)
    ax.set_axisbelow(True)
    for y in range(len(rows) - 1):
        ax.axhline(y + 0.5, color="#d0d0d0", linewidth=0.6, zorder=0)
    sched = doc["schedule"]
    makespan = float(sched.get("makespan", span))
    ax.axvline(makespan, color="#c00000", linewidth=0.9, linestyle=(0, (3, 2)), zorder=1)
    title = f"schedule of {len(steps)} actions: makespan {makespan:.1f} s"
    if "sequential" in sched:
        seq = float(sched["sequential"])
        title += f", sequential {seq:.1f} s"
        if makespan > 0:
            title += f" (speed-up {seq / makespan:.2f}\u00d7)"
    fig.text(LEFT / w, 1.0 - 0.12 / h, title, ha="left", va="top", fontsize=9)
    canvas.draw()  # a renderer, to measure the labels
    renderer = canvas.get_renderer()
    px_per_s = ax.bbox.width / xmax
    row_px = ax.bbox.height / len(rows) * BAR
    labels = []
    rejected = (doc.get("rejected") or {}).get("index")
    for i, step, eff, _, _ in steps:
        y = rows.index(step["robot"] if step.get("robot") is not None else NO_ROBOT)
        t0, t1 = float(step["t_start"]), float(step["t_end"])
        face = KINDS[kind_of(step, eff)][1]
        edge = "#c00000" if i == rejected else "#333333"
        ax.add_patch(Rectangle((t0, y - BAR / 2), max(t1 - t0, 0.0), BAR, facecolor=face, edgecolor=edge,
                               linewidth=1.2 if i == rejected else 0.5, zorder=2))
        labels.append(_label(ax, renderer, i, step["action"], t0, t1, y, px_per_s, row_px))
    present = {kind_of(step, eff) for _, step, eff, _, _ in steps}
    kinds = [k for k in KINDS if k in present]
    handles = [Patch(facecolor=KINDS[k][1], edgecolor="#333333", linewidth=0.5) for k in kinds]
    handles.append(Line2D([], [], color="#c00000", linewidth=0.9, linestyle=(0, (3, 2))))
    names = [KINDS[k][0] for k in kinds] + ["makespan"]
    fig.legend(handles, names, loc="lower center", ncol=len(names), fontsize=7, frameon=False,
               bbox_to_anchor=(0.5, 0.0), handlelength=1.6)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    return {"path": out, "size": canvas.get_width_height(), "bars": len(steps), "rows": rows, "labels": labels}


def _span(doc: dict) -> float:
    ends = [float(s["t_end"]) for s in doc["plan"] if "t_end" in s]
    return max([float((doc.get("schedule") or {}).get("makespan", 0.0))] + ends)


def _label(ax, renderer, i: int, action: str, t0: float, t1: float, y: float, px_per_s: float,
           row_px: float) -> str:
    """'i ACTION' across the bar where it fits, else 'i'; in a bar too narrow for that, 'i' set
    upright in a smaller font. Returns the text written."""
    mid, width = 0.5 * (t0 + t1), (t1 - t0) * px_per_s - 4.0
    for text in (f"{i} {action}", f"{i}"):
        t = ax.text(mid, y, text, ha="center", va="center", fontsize=LABEL_PT, zorder=3, clip_on=True)
        if t.get_window_extent(renderer).width <= width:
            return text
        t.remove()
    ax.text(mid, y, f"{i}", ha="center", va="center", fontsize=SMALL_PT, rotation=90, zorder=3,
            clip_on=True)
    return f"{i}"

