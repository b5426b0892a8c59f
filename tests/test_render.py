"""Pictures of a plan (asymov_ompl/plan/render.py, plan/gantt.py, `asymov render`): sizes from dpi x
inches, panels that show something, an animation with frames, clear errors for what cannot be
written; a plan with a schedule (format asymov-plan/2) animated on its clock, and its Gantt chart."""
from __future__ import annotations

import copy
import json
import math
import shutil
import subprocess

import numpy as np
import pytest
from click.testing import CliRunner
from matplotlib.colors import to_rgb
from PIL import Image

from asymov_ompl.cli.render import render
from asymov_ompl.errors import InputError
from asymov_ompl.plan.formats import validate_document
from asymov_ompl.plan.gantt import NO_ROBOT, gantt_layout, render_gantt
from asymov_ompl.plan.postprocess import advance, world_replay
from asymov_ompl.plan.render import (FRAME_DT, HOLD_FRAMES, OBJECT_COLOURS, Timeline, animation_size, figure_layout,
                                     render_plan)
from asymov_ompl.scene.loader import load_scene
from asymov_ompl.symbolic.effects import Compose, Decompose, Motion
from asymov_ompl.symbolic.task import load_task

from support import DOMAIN, PROBLEM, ROOT, SCENE1

TWO = ROOT / "domains" / "ghtp3-two"
PROBLEM2, SCENE2 = TWO / "problem.pddl", TWO / "scene.yaml"
SPEED, TURN_RATE, ACTION = 0.5, 1.0, 1.0  # the documented default clock (docs/plan-format.md)


def format1(doc: dict) -> dict:
    """The document as format asymov-plan/1: no schedule, no times (what `asymov plan` wrote before)."""
    doc = copy.deepcopy(doc)
    doc["format"] = "asymov-plan/1"
    doc.pop("schedule", None)
    for s in doc["plan"]:
        for k in ("robot", "t_start", "t_end", "after"):
            s.pop(k, None)
        if s["motion"]:
            s["motion"].pop("times", None)
    return doc


def timed(doc: dict, scene, task) -> dict:
    """Format 2 by this test's own clock (the documented one): every action starts when its robot's
    previous action has ended and, takes and puts being barriers, when every earlier take and put
    has ended; so two robots' motions between two takes or puts run at the same time."""
    doc = format1(doc)
    vocab = task.vocabulary
    free: dict[str, float] = {}  # robot -> when its last action ends
    barrier, ends, last = 0.0, [], {}
    for i, step, eff, _, _ in world_replay(doc["plan"], task, scene):
        if isinstance(eff, Motion):
            robot = vocab.entity_of[vocab.composed.get(eff.entity, (eff.entity,))[0]]
        elif isinstance(eff, (Compose, Decompose)):
            robot = vocab.entity_of[eff.robot]
        else:
            robot = None
        t0 = max(free.get(robot, 0.0), barrier)
        if step["motion"]:
            p = np.asarray(step["motion"]["path"], dtype=float)
            turn = np.abs(np.remainder(np.diff(p[:, 2]) + math.pi, 2 * math.pi) - math.pi)
            dt = np.maximum(np.hypot(*np.diff(p[:, :2], axis=0).T) / SPEED, turn / TURN_RATE)
            step["motion"]["times"] = (t0 + np.concatenate([[0.0], np.cumsum(dt)])).tolist()
            t1 = step["motion"]["times"][-1]
        else:
            t1 = t0 + ACTION
        deps = [last[robot]] if robot in last else []
        step.update(robot=robot, t_start=t0, t_end=t1, after=deps)
        free[robot], last[robot] = t1, i
        if isinstance(eff, (Compose, Decompose)):
            barrier = max(barrier, t1)
        ends.append(t1)
    doc["format"] = "asymov-plan/2"
    doc["schedule"] = {"makespan": max(ends), "sequential": sum(s["t_end"] - s["t_start"] for s in doc["plan"]),
                       "timing": {r.name: {"speed": SPEED, "turn_rate": TURN_RATE, "action": ACTION}
                                  for r in scene.robots}}
    validate_document(doc)
    return doc


@pytest.fixture(scope="module")
def world(instance1_json):
    """Instance (1) as format 1, as the renderer has always drawn it."""
    scene = load_scene(SCENE1)
    return format1(json.loads(instance1_json.read_text())), scene, load_task(DOMAIN, PROBLEM, scene)


@pytest.fixture(scope="module")
def two(ghtp3_two_json, tmp_path_factory):
    """GHTP-3 with two fork-lifts (domains/ghtp3-two, seed 1: the planner run conftest shares),
    timed by `timed` rather than by the planner's schedule; and its JSON file."""
    scene = load_scene(SCENE2)
    task = load_task(DOMAIN, PROBLEM2, scene)
    doc = timed(json.loads(ghtp3_two_json.read_text()), scene, task)
    out = tmp_path_factory.mktemp("two") / "plan.json"
    out.write_text(json.dumps(doc))
    return doc, scene, task, out


def colours(img: Image.Image) -> int:
    return len(np.unique(np.asarray(img.convert("RGB")).reshape(-1, 3), axis=0))


@pytest.mark.parametrize("dpi", [40, 72])
def test_the_figure_has_one_panel_per_motion_and_the_size_of_its_inches(world, tmp_path, dpi):
    doc, scene, task = world
    n = sum(1 for s in doc["plan"] if s["motion"])
    rows, cols, w, h = figure_layout(n, scene)
    info = render_plan(doc, scene, task, tmp_path / "plan.png", dpi=dpi)
    img = Image.open(tmp_path / "plan.png")
    assert img.size == info["size"] == (int(w * dpi), int(h * dpi))
    assert len(info["panels"]) == n + 2 <= rows * cols  # the initial state, the motions, the final state
    for x0, y0, x1, y1 in info["panels"]:
        assert 0 <= x0 < x1 <= img.size[0] and 0 <= y0 < y1 <= img.size[1]
        assert colours(img.crop((x0, y0, x1, y1))) > 3  # background, border, disks, robot, path


def test_a_transfer_panel_shows_the_carried_disk_in_its_colour(world, tmp_path):
    """The carried object is on no placement during its transfer: its colour in that panel comes
    from the disk drawn along the path."""
    doc, scene, task = world
    info = render_plan(doc, scene, task, tmp_path / "plan.png", dpi=72)
    img = np.asarray(Image.open(tmp_path / "plan.png").convert("RGB")).astype(int)
    colour = {o.pddl_name.upper(): np.array(to_rgb(OBJECT_COLOURS[k])) * 255 for k, o in enumerate(scene.objects)}
    moves = [s for s in doc["plan"] if s["motion"]]
    for (x0, y0, x1, y1), step in zip(info["panels"][1:], moves):
        held = step["motion"]["robot"].split("-")[-1] if step["motion"]["roadmap"] == "TA" else None
        for name, rgb in colour.items():
            present = np.abs(img[y0:y1, x0:x1] - rgb).sum(axis=2).min() < 12
            if name == held:
                assert present, (step["action"], step["args"][:3])


def test_the_animation_has_frames_of_the_expected_size(world, tmp_path):
    doc, scene, task = world
    short = dict(doc, plan=doc["plan"][:4])  # transit, take, transfer, put: enough, and fast
    info = render_plan(short, scene, task, tmp_path / "plan.gif", dpi=40)
    img = Image.open(tmp_path / "plan.gif")
    w, h = animation_size(scene)
    assert img.size == info["size"] == (int(w * 40), int(h * 40))
    assert img.n_frames > 10 and info["frames"] >= img.n_frames  # Pillow merges identical frames
    img.seek(img.n_frames // 2)
    assert colours(img) > 3


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="no ffmpeg program")
def test_an_mp4_when_ffmpeg_is_there(world, tmp_path):
    doc, scene, task = world
    info = render_plan(dict(doc, plan=doc["plan"][:1]), scene, task, tmp_path / "plan.mp4", dpi=40)
    probe = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-show_entries", "stream=nb_read_frames",
                            "-of", "csv=p=0", str(tmp_path / "plan.mp4")], capture_output=True, text=True)
    assert int(probe.stdout.strip()) == info["frames"] > 1


def test_what_cannot_be_written_is_a_clear_input_error(world, tmp_path):
    doc, scene, task = world
    with pytest.raises(InputError, match=r"\.png .*\.gif .*\.mp4"):
        render_plan(doc, scene, task, tmp_path / "plan.jpg")
    if shutil.which("ffmpeg") is None:
        with pytest.raises(InputError, match="ffmpeg.*\\.gif"):
            render_plan(doc, scene, task, tmp_path / "plan.mp4")


def test_the_render_command(instance1_json, tmp_path):
    runner = CliRunner()
    r = runner.invoke(render, [str(instance1_json), "--out", str(tmp_path / "p.png"), "--dpi", "30",
                               "--scene", str(SCENE1), "--domain", str(DOMAIN), "--problem", str(PROBLEM)])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "p.png").stat().st_size > 1000 and "panels" in r.output
    r = runner.invoke(render, [str(instance1_json), "--out", str(tmp_path / "p.bmp")])
    assert r.exit_code == 2 and "cannot render to '.bmp'" in r.output
    r = runner.invoke(render, [str(instance1_json), "--out", str(tmp_path / "p.png"), "--scene", "missing.yaml"])
    assert r.exit_code == 2 and "missing.yaml" in r.output


def _both_moving(doc) -> list[tuple[int, int]]:
    """Pairs of motions of two robots that overlap in time."""
    m = [(i, s) for i, s in enumerate(doc["plan"]) if s["motion"]]
    return [(i, j) for i, a in m for j, b in m if i < j and a["robot"] != b["robot"]
            and max(a["t_start"], b["t_start"]) < min(a["t_end"], b["t_end"])]


def test_the_animation_of_a_schedule_is_on_its_clock_with_robots_moving_at_once(two, tmp_path):
    doc, scene, task, _ = two
    assert _both_moving(doc), "the test's clock should make two robots move at once"
    info = render_plan(doc, scene, task, tmp_path / "two.gif", dpi=30)
    line = Timeline(doc, scene, task)
    times = line.frame_times()
    makespan = doc["schedule"]["makespan"]
    # frames evenly spaced from 0 to the makespan, at most FRAME_DT apart; the final state held
    assert times[0] == 0.0 and times[-1] == pytest.approx(makespan)
    assert np.allclose(np.diff(times), times[1]) and times[1] <= FRAME_DT + 1e-9
    assert info["times"] == pytest.approx(list(times) + [makespan] * (2 * HOLD_FRAMES))
    assert info["frames"] == len(info["times"]) >= Image.open(tmp_path / "two.gif").n_frames > 10
    w, h = animation_size(scene, 1 + 2)  # the clock and two running actions at most
    assert info["size"] == (int(w * 30), int(h * 30))
    # where the schedule has two robots move, each is drawn somewhere else than in the frame before
    frames = [line.at(float(t)) for t in times]
    both = [k for k in range(1, len(frames)) if sum(1 for i in frames[k].running if doc["plan"][i]["motion"]
                                                    and doc["plan"][i]["t_start"] <= times[k - 1]) >= 2]
    assert both
    for k in both:
        moved = [r for r in frames[k].robots if frames[k].robots[r] != frames[k - 1].robots[r]]
        assert sorted(moved) == ["R", "R2"], (times[k], frames[k].running)
    # at rest where its last motion ended; the final state is the sequential replay's
    i = max(k for k, s in enumerate(doc["plan"]) if s["motion"] and s["robot"] == "R")
    at_end = line.at(makespan)
    assert at_end.robots["R"] == pytest.approx(doc["plan"][i]["motion"]["path"][-1]) and not at_end.running
    _, step, eff, config, site = list(world_replay(doc["plan"], task, scene))[-1]
    advance(step, eff, config, site, task)
    assert at_end.site == site and at_end.config.keys() == config.keys()
    assert all(at_end.config[e] == pytest.approx(q) for e, q in config.items())


def test_takes_and_puts_change_the_sites_at_their_documented_instants(two):
    """A take's object leaves its site at the take's t_end; a put's arrives at its t_start."""
    doc, scene, task, _ = two
    line = Timeline(doc, scene, task)
    for i, step, eff, _, site in world_replay(doc["plan"], task, scene):
        t0, t1 = step["t_start"], step["t_end"]
        mid = 0.5 * (t0 + t1)
        robot = step["robot"]
        if isinstance(eff, Compose):
            obj = task.vocabulary.entity_of[eff.obj]
            assert line.at(mid).site[eff.obj] == site[eff.obj] and robot not in line.at(mid).carrying
            assert eff.obj not in line.at(t1).site and line.at(t1).carrying[robot] == obj
            assert i in line.at(mid).running and i not in line.at(t1).running
        elif isinstance(eff, Decompose):
            assert line.at(t0).site[eff.obj] == task.vocabulary.positions[eff.obj_pos].site
            assert robot not in line.at(t0).carrying
            assert eff.obj not in line.at(t0 - 1e-6).site


def test_the_figure_of_a_schedule_gives_each_motion_its_times(two, tmp_path):
    doc, scene, task, _ = two
    info = render_plan(doc, scene, task, tmp_path / "two.png", dpi=30)
    motions = [(i, s) for i, s in enumerate(doc["plan"]) if s["motion"]]
    assert len(info["titles"]) == len(motions) + 2
    for title, (i, s) in zip(info["titles"][1:-1], motions):
        assert title.startswith(f"{i}: {s['action']} ")
        assert title.endswith(f"[{s['t_start']:.1f}\u2013{s['t_end']:.1f} s]")
    assert info["titles"][-1] == f"final state (t = {doc['schedule']['makespan']:.1f} s)"


def test_the_gantt_chart_has_a_bar_per_action_in_its_robots_row(two, tmp_path):
    doc, scene, task, _ = two
    info = render_gantt(doc, scene, task, tmp_path / "gantt.png", dpi=50)
    w, h = gantt_layout(doc, scene)
    assert Image.open(tmp_path / "gantt.png").size == info["size"] == (int(w * 50), int(h * 50))
    assert info["bars"] == len(doc["plan"]) == len(info["labels"]) and info["rows"] == ["R", "R2"]
    assert all(label.split()[0] == str(i) for i, label in enumerate(info["labels"]))
    assert any(len(label.split()) == 2 for label in info["labels"])  # an action name where it fits
    # an action no robot performs has its own row
    none = copy.deepcopy(doc)
    none["plan"][1]["robot"] = None
    info = render_gantt(none, scene, task, tmp_path / "gantt-none.png", dpi=30)
    assert info["rows"] == ["R", "R2", NO_ROBOT] and info["bars"] == len(doc["plan"])


def test_a_gantt_chart_needs_a_schedule(world, tmp_path):
    doc, scene, task = world
    with pytest.raises(InputError, match=r"plan\.json: has no schedule \(format asymov-plan/1\)"):
        render_gantt(doc, scene, task, tmp_path / "g.png", source="plan.json")
    with pytest.raises(InputError, match="use .png"):
        render_gantt(doc, scene, task, tmp_path / "g.svg")


def test_the_render_command_draws_a_gantt_chart(two, world, tmp_path):
    doc, _, _, path = two
    runner = CliRunner()
    r = runner.invoke(render, [str(path), "--out", str(tmp_path / "p.png"), "--gantt", str(tmp_path / "g.png"),
                               "--dpi", "30", "--scene", str(SCENE2), "--domain", str(DOMAIN), "--problem",
                               str(PROBLEM2)])
    assert r.exit_code == 0, r.output
    assert f"{len(doc['plan'])} bars in 2 rows" in r.output and (tmp_path / "g.png").stat().st_size > 1000
    r = runner.invoke(render, [str(path), "--gantt", str(tmp_path / "g2.png"), "--dpi", "30", "--scene",
                               str(SCENE2), "--domain", str(DOMAIN), "--problem", str(PROBLEM2)])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "g2.png").is_file() and "bars" in r.output and "panels" not in r.output
    v1 = tmp_path / "v1.json"
    v1.write_text(json.dumps(world[0]))
    r = runner.invoke(render, [str(v1), "--gantt", str(tmp_path / "g3.png"), "--scene", str(SCENE1)])
    assert r.exit_code == 2 and f"{v1}: has no schedule (format asymov-plan/1)" in r.output
    assert not (tmp_path / "g3.png").exists()
    r = runner.invoke(render, [str(path)])
    assert r.exit_code == 2 and "--gantt" in r.output


def test_the_planners_own_schedule_is_drawn(ghtp3_two_json, two, tmp_path):
    """What `asymov plan` writes (its schedule, not this file's clock) draws as well."""
    doc = json.loads(ghtp3_two_json.read_text())
    if doc["format"] != "asymov-plan/2":
        pytest.skip("the planner writes format 1")
    _, scene, task, _ = two
    info = render_gantt(doc, scene, task, tmp_path / "gantt.png", dpi=30)
    assert info["bars"] == len(doc["plan"]) and info["rows"] == ["R", "R2"]
    _, step, eff, config, site = list(world_replay(doc["plan"], task, scene))[-1]
    advance(step, eff, config, site, task)
    end = Timeline(doc, scene, task).at(doc["schedule"]["makespan"])
    assert end.site == site and not end.running
