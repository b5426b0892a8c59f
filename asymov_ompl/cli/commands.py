"""`asymov plan`, `asymov check`, `asymov validate`."""
from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from ..errors import EXIT_BACKEND, EXIT_BAD_INPUT, AsymovError, InputError
from ..symbolic.taskplanners import BACKEND_NAMES, DEFAULT_BACKEND, MAX_STATES
from .common import EXIT_REJECTED, MAX_SEED, Seconds, fail as _fail


@click.command()
@click.argument("domain", type=click.Path(dir_okay=False))
@click.argument("problem", type=click.Path(dir_okay=False))
@click.argument("scene", type=click.Path(dir_okay=False))
@click.option("--seed", type=click.IntRange(0, MAX_SEED), default=0, show_default=True,
              help="Fixes every random choice (OMPL's too).")
@click.option("--time-limit", type=Seconds(), default=60.0, show_default=True,
              help="Time limit on planning (roadmap building and search; post-processing and validation come after), seconds.")
@click.option("--max-steps", type=click.IntRange(min=1), default=5000, show_default=True,
              help="Limit on extend-state steps.")
@click.option("--task-planner", type=click.Choice(BACKEND_NAMES), default=DEFAULT_BACKEND,
              show_default=True, help="Task planner giving the heuristic.")
@click.option("--max-states", type=click.IntRange(min=1), default=None,
              help=f"The state-space backend's bound on the task's reachable states (auto's too: above it auto "
                   f"runs Kairos) [default: {MAX_STATES:,}; each million states costs about 10-15 s and "
                   f"0.7-1.4 GB to explore, more for a task of more transitions].")
@click.option("--improve", type=Seconds(zero=True), default=0.0, show_default=True,
              help="After the first plan, search this many seconds more for a shorter one and return the "
                   "best (each better length on stderr); 0 = off. --time-limit and --max-steps still bound it. "
                   "A seconds bound makes the result depend on the machine's speed: for the same plan from "
                   "the same seed on any machine, give --improve and --time-limit values large enough that "
                   "--max-steps stops the search, or it runs out of states that could lead to a shorter plan (the JSON's stats.improve.stopped_by is then 'steps' or 'exhausted').")
@click.option("--json", "json_path", type=click.Path(dir_okay=False), help="Write the plan and statistics as JSON.")
@click.option("--roadmap-cache", default="auto", show_default=True,
              help="Folder for cached roadmaps; 'auto' = .asymov-cache beside the scene; 'off' = none.")
@click.option("--precompute/--no-precompute", default=None,
              help="Grow every roadmap before the search [default: the scene's planner.precompute].")
@click.option("--expansion/--no-expansion", default=None,
              help="Roadmap-expansion actions [default: the scene's planner.expansion].")
@click.option("--no-reinstantiation", is_flag=True, help="Never re-instantiate an earlier position's node "
              "when its instance blocks a later motion (paper 4.2); for comparisons.")
@click.option("--no-postprocess", is_flag=True, help="Keep the plan as the search found it (no removal of "
              "redundant actions, no smoothing).")
@click.option("--plan-file", type=click.Path(dir_okay=False), help="Write the IPC text plan.")
@click.option("--trajectories-csv", type=click.Path(dir_okay=False), help="Write time-stamped trajectories.")
@click.option("--render", "render_path", type=click.Path(dir_okay=False),
              help="Draw the plan: .png (one panel per motion), .gif or .mp4 (animation).")
@click.option("--quiet", is_flag=True, help="Print only the plan.")
@click.option("--verbose", is_flag=True, help="Show search progress on stderr.")
def plan(domain, problem, scene, seed, time_limit, max_steps, task_planner, max_states, improve, json_path, roadmap_cache,
         precompute, expansion, no_reinstantiation, no_postprocess, plan_file, trajectories_csv, render_path, quiet,
         verbose):
    """Plan: print the plan (one action a line) and a summary; exit 0 if found, 1 if not."""
    from ..planning import PlanOptions, run_plan
    from ..plan.files import check_writable
    from ..plan.plan_io import plan_text, schedule_text

    opt = PlanOptions(seed=seed, time_limit_s=time_limit, max_steps=max_steps, task_planner=task_planner,
                      max_states=max_states,
                      roadmap_cache=None if roadmap_cache == "off" else roadmap_cache,
                      precompute=precompute, expansion=expansion, verbose=verbose,
                      postprocess=not no_postprocess, reinstantiation=not no_reinstantiation,
                      improve_s=improve, on_improve=None if quiet else _report_improvement)
    outputs = {"--json": json_path, "--plan-file": plan_file, "--trajectories-csv": trajectories_csv,
               "--render": render_path}
    try:
        for option, path in outputs.items():  # a finished plan must not be lost to a bad path
            if path:
                check_writable(path, option)
        if roadmap_cache not in ("auto", "off") and Path(roadmap_cache).exists() and not Path(roadmap_cache).is_dir():
            raise InputError(f"{roadmap_cache} is a file, not a folder for the roadmap cache", key="--roadmap-cache")
        if render_path:  # a wrong extension fails before planning; matplotlib: imported only to draw
            from ..plan.render3d import has_arm
            from ..scene.loader import load_scene

            if has_arm(load_scene(scene)):
                from ..plan.render3d import output_kind
            else:
                from ..plan.render import output_kind
            output_kind(Path(render_path))
        run = run_plan(domain, problem, scene, opt)
    except AsymovError as exc:
        _fail(exc)
    doc = run.document
    st = doc["stats"]
    if run.solved and run.validation is not None and not run.validation.valid:
        v = run.validation.violations[0]
        doc["solved"] = False
        doc["rejected"] = {"index": v.index, "kind": v.kind, "message": v.message}
        _write_outputs(doc, run, {"--json": json_path})
        click.echo(f"asymov: internal error: the plan found was rejected by the validator: {v.kind}: "
                   f"{v.message}", err=True)
        sys.exit(EXIT_REJECTED)
    failed = _write_outputs(doc, run, outputs if run.solved else {"--json": json_path})
    if run.solved:
        click.echo(plan_text(doc["plan"]), nl=False)
        if not quiet:
            click.echo(f"; plan length {st['plan_length']}, {st['steps']} steps, "
                       f"{st['connectivities_explored']} connectivities explored, "
                       f"{st['heuristic_calls']} task-planner calls ({doc['inputs']['task_planner_runs'].split(':')[0]}, "
                       f"{st['task_planner_time_s']:.2f} s), {st['expansions']} roadmap expansions, "
                       f"{st['reinstantiations']} re-instantiations")
            grown = st.get("roadmap_growth_s", 0.0)  # (inside the search's wall time: not counted twice)
            click.echo(f"; search {st['cpu_time_s']:.3f} s CPU"
                       + (f" ({st['wall_time_s']:.2f} s wall, of which growing roadmaps {grown:.2f} s)"
                          if grown >= 0.005 else "")
                       + f", roadmaps {st['roadmap_time_s'] - grown:.2f} s "
                       f"({'cache' if st['roadmaps_from_cache'] else 'built'}), total {st['total_time_s']:.2f} s; "
                       f"validated")
            metric = (doc.get("numeric") or {}).get("metric")
            if metric:
                click.echo(_metric_text(metric))
            if st.get("improve"):
                click.echo(_improvement_text(st["improve"]))
            if "schedule" in doc:
                click.echo(schedule_text(doc))
        if doc.get("schedule", {}).get("note"):  # a scheduler bug, worked around: say so
            click.echo(f"asymov: warning: {doc['schedule']['note']}; the plan runs one action at a time "
                       f"(please report it)", err=True)
        if failed:
            sys.exit(EXIT_BAD_INPUT)
        return
    click.echo(f"asymov: no plan: {run.reason}", err=True)
    for f in run.failures:
        click.echo(f"  {f['count']} x {f['action']}: {f['reason']}", err=True)
    sys.exit(1)


def _metric_text(metric: dict) -> str:
    """The problem's :metric and its value for the plan (it does not steer the search)."""
    value = metric.get("value")
    shown = "undefined (a fluent it reads has no value)" if value is None else f"{value:g}"
    return f"; metric: {metric['optimization']} {metric['expression']} = {shown}"


def _report_improvement(old: int, new: int, t: float) -> None:
    click.echo(f"; improved: {old} -> {new} actions at {t:.2f} s", err=True)


def _improvement_text(imp: dict) -> str:
    """The summary line of --improve: first and final length, and whether the machine's speed
    decided where it stopped."""
    clock = imp["stopped_by"] in ("seconds", "time-limit")
    return (f"; improvement: the search's first plan {imp['first_length']} actions at {imp['first_time_s']:.2f} s, "
            f"its best {imp['final_length']} at {imp['final_time_s']:.2f} s; stopped by {imp['stopped_by']}"
            + (" (a clock bound: the result depends on the machine's speed)" if clock else ""))


def _write_outputs(doc: dict, run, outputs: dict) -> list[str]:
    """Write each requested output (whole or not at all); report on stderr each one that could
    not be written, and go on with the others. Returns the options that failed."""
    from ..plan.formats import write_plan_file, write_trajectories_csv
    from ..plan.plan_io import write_json

    def render(d, path):
        from ..plan.render import render_plan
        from ..plan.render3d import has_arm, render_arm_plan

        (render_arm_plan if has_arm(run.scene) else render_plan)(d, run.scene, run.task, Path(path))

    def trajectories(d, path):
        arm_robots = {r.pddl_name.lower() for r in run.scene.robots if r.arm is not None}
        arms = arm_robots | {c for c, (r, _) in run.task.vocabulary.composed.items() if r in arm_robots}
        write_trajectories_csv(d, path, arms)

    writers = {"--json": write_json, "--plan-file": write_plan_file,
               "--trajectories-csv": trajectories, "--render": render}
    failed = []
    for option, path in outputs.items():
        if not path:
            continue
        try:
            writers[option](doc, path)
        except (OSError, AsymovError) as exc:
            failed.append(option)
            click.echo(f"asymov: error: {option}: could not write {path}: {exc}", err=True)
    return failed


@click.command()
@click.argument("domain", type=click.Path(dir_okay=False))
@click.argument("problem", type=click.Path(dir_okay=False))
@click.argument("scene", type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="Print the derived vocabulary as JSON.")
@click.option("--task-planner", type=click.Choice(BACKEND_NAMES), default=DEFAULT_BACKEND,
              show_default=True, help="The backend whose availability to report.")
@click.option("--max-states", type=click.IntRange(min=1), default=None,
              help=f"The bound auto explores the state space up to, as `plan --max-states` [default: {MAX_STATES:,}].")
def check(domain, problem, scene, as_json, task_planner, max_states):
    """Lint the three files together; list the derived symbolic positions and facts."""
    from ..scene.loader import load_scene
    from ..symbolic.task import load_task
    from ..symbolic.taskplanners import (AUTO, auto_choice, auto_text, backend_report, platform_name,
                                         state_space_bound)

    try:
        state_space_bound(task_planner, max_states)  # as `plan` refuses it for another backend
        sc = load_scene(scene)
        task = load_task(domain, problem, sc)
        from ..roadmaps.roadmap_set import RoadmapSet

        RoadmapSet(sc, task.vocabulary, 0, None).check_start()  # what `plan` refuses before its roadmaps
    except AsymovError as exc:
        _fail(exc)
    v = task.vocabulary
    show = task.display
    usable, what = backend_report()[task_planner]
    backend = {"name": task_planner, "usable": usable, ("runs" if usable else "problem"): what,
               "platform": platform_name()}
    if task_planner == AUTO:
        chosen, why = auto_choice(task, max_states)
        what = auto_text(max_states)  # (with the bound given)
        backend["runs"] = what
        backend["chooses"] = {"name": chosen, "because": why}
        what = f"{chosen} ({why}); auto: {what}"
    if as_json:
        click.echo(json.dumps({
            "positions": {p.upper(): {"kind": pos.kind, "owner": show(pos.owner), "roadmap": pos.roadmap.upper(),
                                      "object": pos.obj, "site": pos.site} for p, pos in sorted(v.positions.items())},
            "composed": {rc.upper(): [show(r), show(o)] for rc, (r, o) in sorted(v.composed.items())},
            "facts": sorted(" ".join(a) for a in v.facts | v.initial_on),
            "ground_actions": len(task.actions), "task_planner": backend}, indent=1))
    else:
        click.echo(f"{Path(domain).name} + {Path(problem).name} + {Path(scene).name}: "
                   f"{len(task.actions)} ground actions, {len(v.positions)} symbolic positions, "
                   f"{len(v.composed)} composed robots")
        click.echo(f"task planner: {task_planner} on {backend['platform']}: "
                   f"{what if usable else 'NOT USABLE: ' + what}")
        click.echo("symbolic positions:")
        for p, pos in sorted(v.positions.items()):
            extra = ", ".join(x for x in (pos.obj and f"object {pos.obj}", pos.site and f"site {pos.site}") if x)
            click.echo(f"  {p.upper():32s} {pos.kind:9s} roadmap {pos.roadmap.upper()} of {show(pos.owner)}"
                       + (f" ({extra})" if extra else ""))
        click.echo("derived facts:")
        for a in sorted(v.facts | v.initial_on):
            click.echo(f"  ({' '.join(show(x) for x in a)})")
    if not usable:
        click.echo(f"asymov: error: {what}", err=True)
        sys.exit(EXIT_BACKEND)


@click.command()
@click.argument("domain", type=click.Path(dir_okay=False))
@click.argument("problem", type=click.Path(dir_okay=False))
@click.argument("scene", type=click.Path(dir_okay=False))
@click.argument("plan_json", type=click.Path(dir_okay=False))
def validate(domain, problem, scene, plan_json):
    """Replay a JSON plan symbolically and geometrically; exit 0 if valid, 1 if not."""
    from ..checker.validate import validate_files

    try:
        report = validate_files(domain, problem, scene, plan_json)
    except AsymovError as exc:
        _fail(exc)
    if report.valid:
        click.echo(f"valid: {report.checked_states} states checked")
        return
    v = report.violations[0]
    click.echo(f"invalid: {v.kind}: {v.message}")
    sys.exit(1)

