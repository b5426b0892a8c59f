"""`asymov render`: a picture (PNG) or an animation (GIF, MP4) of a plan JSON (docs/pictures.md)."""
from __future__ import annotations

import json
from pathlib import Path

import click

from ..errors import AsymovError, InputError
from .common import fail


@click.command()
@click.argument("plan_json", type=click.Path(dir_okay=False))
@click.option("--out", required=True, type=click.Path(dir_okay=False),
              help="plan.png (one panel per motion), plan.gif or plan.mp4 (animation; mp4 needs ffmpeg).")
@click.option("--scene", type=click.Path(dir_okay=False), help="Scene file [default: the plan's inputs.scene].")
@click.option("--domain", type=click.Path(dir_okay=False), help="PDDL domain [default: the plan's inputs.domain].")
@click.option("--problem", type=click.Path(dir_okay=False), help="PDDL problem [default: the plan's inputs.problem].")
@click.option("--dpi", type=click.IntRange(20, 600), default=100, show_default=True, help="Pixels per inch.")
def render(plan_json, out, scene, domain, problem, dpi):
    """Draw a plan: the figure (like the paper's Fig. 5) or an animation of the whole plan."""
    from ..plan.formats import validate_document
    from ..plan.render import output_kind, render_plan
    from ..scene.loader import load_scene
    from ..symbolic.task import load_task

    given = {"scene": scene, "domain": domain, "problem": problem}
    try:
        output_kind(Path(out))
        doc = _read_plan(Path(plan_json))
        validate_document(doc, plan_json)
        files = {k: v or doc["inputs"][k] for k, v in given.items()}
        for k, f in files.items():
            if not Path(f).is_file():
                hint = "" if given[k] else (f": the plan's inputs.{k} is relative to where `asymov plan` ran; "
                                            f"give --{k}")
                raise InputError(f"{k} file not found{hint}", file=f)
        sc = load_scene(files["scene"])
        task = load_task(files["domain"], files["problem"], sc)
        info = render_plan(doc, sc, task, Path(out), dpi=dpi)
    except AsymovError as exc:
        fail(exc)
    w, h = info["size"]
    what = f"{len(info['panels'])} panels" if "panels" in info else f"{info['frames']} frames"
    click.echo(f"wrote {out} ({w}x{h} px, {what})")


def _read_plan(path: Path) -> dict:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(f"cannot read plan file: {e}", file=path) from None
    except json.JSONDecodeError as e:
        raise InputError(f"invalid JSON: {e.msg} (column {e.colno})", file=path, line=e.lineno) from None
