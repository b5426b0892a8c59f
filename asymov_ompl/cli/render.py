"""`asymov render`: a picture (PNG) or an animation (GIF, MP4) of a plan JSON, and the Gantt chart
of its schedule (PNG; format asymov-plan/2) (docs/pictures.md). A scene with an arm is drawn in 3D
(plan/render3d.py): a PNG figure, or an HTML animation (MeshCat, the `viewer` extra)."""
from __future__ import annotations

from pathlib import Path

import click

from ..errors import AsymovError, InputError
from ..input_files import read_json
from .common import fail

PLANAR_OUTPUTS = (".png", ".gif", ".mp4")


@click.command()
@click.argument("plan_json", type=click.Path(dir_okay=False))
@click.option("--out", type=click.Path(dir_okay=False),
              help="plan.png (one panel per motion), plan.gif or plan.mp4 (animation; mp4 needs ffmpeg); "
                   "for a scene with an arm: plan.png or plan.html (MeshCat animation).")
@click.option("--gantt", "gantt_out", type=click.Path(dir_okay=False),
              help="Also (or only) write the Gantt chart of the plan's schedule, a .png (format asymov-plan/2).")
@click.option("--scene", type=click.Path(dir_okay=False), help="Scene file [default: the plan's inputs.scene].")
@click.option("--domain", type=click.Path(dir_okay=False), help="PDDL domain [default: the plan's inputs.domain].")
@click.option("--problem", type=click.Path(dir_okay=False), help="PDDL problem [default: the plan's inputs.problem].")
@click.option("--dpi", type=click.IntRange(20, 600), default=100, show_default=True, help="Pixels per inch.")
def render(plan_json, out, gantt_out, scene, domain, problem, dpi):
    """Draw a plan: the figure (like the paper's Fig. 5) or an animation of the whole plan; and/or
    the Gantt chart of its schedule. At least one of --out and --gantt."""
    from ..plan.files import check_writable
    from ..plan.formats import validate_document
    from ..plan.gantt import render_gantt
    from ..plan.render import has_schedule, no_schedule, output_kind, render_plan
    from ..plan.render3d import OUTPUTS as ARM_OUTPUTS
    from ..plan.render3d import has_arm, render_arm_plan
    from ..plan.render3d import output_kind as arm_output_kind
    from ..scene.loader import load_scene
    from ..symbolic.task import load_task

    if out is None and gantt_out is None:
        raise click.UsageError("nothing to draw: give --out (figure or animation), --gantt (chart), or both")
    given = {"scene": scene, "domain": domain, "problem": problem}
    try:
        if out is not None and Path(out).suffix.lower() not in PLANAR_OUTPUTS + tuple(ARM_OUTPUTS):
            raise InputError(f"cannot render to '{Path(out).suffix or Path(out).name}': use .png (figure), .gif or "
                             ".mp4 (animation); for a scene with an arm, .png (figure) or .html (MeshCat "
                             "animation)", file=out)
        if gantt_out is not None and Path(gantt_out).suffix.lower() != ".png":
            raise InputError(f"cannot write a Gantt chart to '{Path(gantt_out).suffix or Path(gantt_out).name}': "
                             "use .png", file=gantt_out)
        if out is not None and gantt_out is not None and Path(out).resolve() == Path(gantt_out).resolve():
            raise InputError("--out and --gantt name the same file: give them two", file=out)
        for option, path in (("--out", out), ("--gantt", gantt_out)):
            if path is not None:
                check_writable(path, option)  # before anything is read or drawn
        doc = _read_plan(Path(plan_json))
        validate_document(doc, plan_json)
        if gantt_out is not None and not has_schedule(doc):
            raise no_schedule(doc, plan_json)
        files = {k: v or doc["inputs"][k] for k, v in given.items()}
        for k, f in files.items():
            if not Path(f).is_file():
                hint = "" if given[k] else (f": the plan's inputs.{k} is relative to where `asymov plan` ran; "
                                            f"give --{k}")
                raise InputError(f"{k} file not found{hint}", file=f)
        sc = load_scene(files["scene"])
        arm = has_arm(sc)
        if out is not None:  # which kinds this scene can have (an .mp4 needs ffmpeg, an .html meshcat)
            arm_output_kind(Path(out)) if arm else output_kind(Path(out))
        task = load_task(files["domain"], files["problem"], sc)
        written = []
        if out is not None and arm:
            info = render_arm_plan(doc, sc, task, Path(out), dpi=dpi)
            if "panels" in info:
                written.append((out, _pixels(info["size"]), f"{len(info['panels'])} panels"))
            else:
                written.append((out, f"{info['bytes'] / 1e6:.1f} MB",
                                f"{info['frames']} keyframes, {info['duration']:.1f} s; opens offline"))
        elif out is not None:
            info = render_plan(doc, sc, task, Path(out), dpi=dpi)
            what = f"{len(info['panels'])} panels" if "panels" in info else f"{info['frames']} frames"
            written.append((out, _pixels(info["size"]), what))
        if gantt_out is not None:
            info = render_gantt(doc, sc, task, Path(gantt_out), dpi=dpi, source=plan_json)
            written.append((gantt_out, _pixels(info["size"]), f"{info['bars']} bars in {len(info['rows'])} rows"))
    except AsymovError as exc:
        if isinstance(exc, InputError) and exc.file is None and (exc.key or "").startswith("plan["):
            exc = InputError(exc.message, file=plan_json, key=exc.key)  # a step of the plan file
        fail(exc)
    for path, size, what in written:
        click.echo(f"wrote {path} ({size}, {what})")


def _pixels(size) -> str:
    return f"{size[0]}x{size[1]} px"


def _read_plan(path: Path) -> dict:
    return read_json(path, "plan file")
