"""Pictures of a plan (asymov_ompl/plan/render.py, `asymov render`): sizes from dpi x inches, panels
that show something, an animation with frames, clear errors for what cannot be written."""
from __future__ import annotations

import json
import shutil
import subprocess

import numpy as np
import pytest
from click.testing import CliRunner
from matplotlib.colors import to_rgb
from PIL import Image

from asymov_ompl.cli.render import render
from asymov_ompl.errors import InputError
from asymov_ompl.plan.render import OBJECT_COLOURS, animation_size, figure_layout, render_plan
from asymov_ompl.scene.loader import load_scene
from asymov_ompl.symbolic.task import load_task

from support import DOMAIN, PROBLEM, SCENE1


@pytest.fixture(scope="module")
def world(instance1_json):
    scene = load_scene(SCENE1)
    return json.loads(instance1_json.read_text()), scene, load_task(DOMAIN, PROBLEM, scene)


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
