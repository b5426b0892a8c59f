"""3D pictures of a scene that mixes a fixed arm and a mobile base (plan/render3d.py, `asymov
render`): domains/fetch, where the mobile robot F brings two disks to a handover site and the
Panda P puts them on a shelf behind a low wall. The plan is made once for the module by `asymov
plan` (domains/relay/domain.pddl, seed 1: about 20 s with the roadmap cache beside the scene
warm, domains/fetch/.asymov-cache).

What is checked: the figure has a panel per motion (and the initial and final states) and draws
both robots in every one (the returned record, and the robots' colours among the panel's
pixels); the base's body is drawn at the plan's configuration where it stands, an object it
carries `reach` ahead of it; the animation has the base's solids and a keyframe at every state
of its paths, where the path puts it; a format 1 document of the same plan runs the base on its
own clock (schedule.motion_times)."""
from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from asymov_ompl.cli.render import render
from asymov_ompl.errors import InputError
from asymov_ompl.plan import render3d
from asymov_ompl.plan.render3d import ArmWorld, html_commands, render_arm_plan
from asymov_ompl.plan.schedule import motion_times
from asymov_ompl.scene.loader import load_scene
from asymov_ompl.symbolic.task import load_task

from support import ROOT

FETCH = ROOT / "domains" / "fetch"
DOMAIN = ROOT / "domains" / "relay" / "domain.pddl"
ARM, BASE = "P", "F"


@pytest.fixture(scope="module")
def fetch(fetch_json):
    """(doc, scene, task, plan.json): `asymov plan` on domains/fetch, seed 1 (format 2)."""
    out = fetch_json
    doc = json.loads(out.read_text())
    scene = load_scene(FETCH / "scene.yaml")
    task = load_task(DOMAIN, FETCH / "problem.pddl", scene)
    assert doc["format"] == "asymov-plan/2"
    assert [(r.name, r.arm is not None) for r in scene.robots] == [(ARM, True), (BASE, False)]
    assert {s["robot"] for s in doc["plan"] if s["motion"]} == {ARM, BASE}  # both move
    return doc, scene, task, out


@pytest.fixture(scope="module")
def figure(fetch, tmp_path_factory):
    """(info, image as an array) of the figure at 60 dpi."""
    doc, scene, task, _ = fetch
    out = tmp_path_factory.mktemp("fetch-png") / "fetch.png"
    info = render_arm_plan(doc, scene, task, out, dpi=60)
    return info, np.asarray(Image.open(out).convert("RGB")).astype(float)


@pytest.fixture(scope="module")
def html(fetch, tmp_path_factory):
    """(MeshCat commands, page, info) of the animation."""
    pytest.importorskip("meshcat")
    doc, scene, task, _ = fetch
    out = tmp_path_factory.mktemp("fetch-html") / "fetch.html"
    info = render_arm_plan(doc, scene, task, out)
    page = out.read_text(encoding="utf-8")
    return html_commands(page), page, info


def _motions(doc) -> list[int]:
    return [i for i, s in enumerate(doc["plan"]) if s["motion"]]


def _stands(doc, scene, robot: str, before: int) -> np.ndarray:
    """Where `robot` stands before action `before` in the plan's order, read from the document:
    the last state of its last motion, else its start."""
    qs = [s["motion"]["path"][-1] for s in doc["plan"][:before] if s["motion"] and s["robot"] == robot]
    return np.asarray(qs[-1] if qs else scene.robot(robot).start_config(), dtype=float)


def _carries(doc, robot: str, before: int) -> str | None:
    """The object `robot` holds before action `before`, read from the document's takes and puts
    (a TAKE's args: composite, ..., robot, ..., object, ...; the object is args[4])."""
    held = None
    for s in doc["plan"][:before]:
        if s["robot"] == robot and s["action"] == "TAKE":
            held = s["args"][4]
        elif s["robot"] == robot and s["action"] == "PUT":
            held = None
    return held


def _footprint_box(scene, q) -> tuple[np.ndarray, np.ndarray]:
    """The world bounding box of F's footprint box (size [lx, ly, h], from the floor) at q, by the
    test's own geometry."""
    (box,) = scene.robot(BASE).footprint
    lx, ly, h = box.size
    c, s = math.cos(q[2]), math.sin(q[2])
    corners = np.array([[q[0] + c * u - s * v, q[1] + s * u + c * v, z]
                        for u in (-lx / 2, lx / 2) for v in (-ly / 2, ly / 2) for z in (0.0, h)])
    return corners.min(axis=0), corners.max(axis=0)


def _ahead(scene, q, obj: str) -> np.ndarray:
    """Where an object F carries has its frame: the grasp's reach ahead of q, on the floor (every
    site of domains/fetch is at z = 0)."""
    reach = next(g.reach for g in scene.grasps if g.robot == BASE and obj in g.objects)
    return np.array([q[0] + reach * math.cos(q[2]), q[1] + reach * math.sin(q[2]), 0.0])


def _hue_pixels(img: np.ndarray, colour: str) -> int:
    """Pixels of `colour`'s hue, however lit (not the grey wall, the white background)."""
    from matplotlib.colors import rgb_to_hsv, to_rgb

    hsv = rgb_to_hsv(img / 255.0)
    h = rgb_to_hsv(np.array(to_rgb(colour)))[0]
    d = np.abs(hsv[..., 0] - h)
    return int(((np.minimum(d, 1.0 - d) < 0.04) & (hsv[..., 1] > 0.08)).sum())


def test_the_command_draws_the_mixed_scene(fetch, tmp_path):
    """`asymov render` on the plan: the 3D figure, no longer the refusal of mixed scenes."""
    doc, _, _, path = fetch
    out = tmp_path / "fetch.png"
    r = CliRunner().invoke(render, [str(path), "--out", str(out), "--dpi", "30", "--scene",
                                    str(FETCH / "scene.yaml"), "--domain", str(DOMAIN), "--problem",
                                    str(FETCH / "problem.pddl")])
    assert r.exit_code == 0, r.output
    assert f"{len(_motions(doc)) + 2} panels" in r.output
    assert Image.open(out).size[0] == 30 * 4 * 3.5  # four panels a row, 3.5 in each: the 3D figure's layout


def test_the_figure_has_a_panel_per_motion_and_both_robots_in_each(fetch, figure):
    doc, scene, task, _ = fetch
    info, img = figure
    motions = _motions(doc)
    assert len(info["panels"]) == len(info["robots"]) == len(motions) + 2  # initial, one per motion, final
    assert info["titles"][0] == "initial state" and info["titles"][-1].startswith("final state")
    assert [info["titles"][1 + k].split(":")[0] for k in range(len(motions))] == [str(i) for i in motions]
    assert [x["moving"] for x in info["robots"]] == [None] + [doc["plan"][i]["robot"] for i in motions] + [None]
    colours = {r: info["robots"][0]["drawn"][r]["colour"] for r in (ARM, BASE)}
    assert colours[ARM] != colours[BASE]
    for k, (panel, (x0, y0, x1, y1)) in enumerate(zip(info["robots"], info["panels"])):
        assert set(panel["drawn"]) == {ARM, BASE}, info["titles"][k]
        assert panel["drawn"][ARM]["kind"] == "arm" and panel["drawn"][BASE]["kind"] == "base"
        assert panel["drawn"][ARM]["triangles"] > 1000
        assert panel["drawn"][BASE]["triangles"] == 12  # one box
        for robot, colour in colours.items():
            assert panel["drawn"][robot]["colour"] == colour
            assert _hue_pixels(img[y0:y1, x0:x1], colour) > 150, (info["titles"][k], robot)  # really there
        if panel["moving"] == BASE:  # its path on the floor, its footprint at five poses
            i = motions[k - 1]
            assert panel["drawn"][BASE]["trail"] == len(doc["plan"][i]["motion"]["path"])
            assert panel["drawn"][BASE]["sticks"] == render3d.POSES
            assert "trail" not in panel["drawn"][ARM] and panel["drawn"][ARM]["sticks"] == 0
        elif panel["moving"] == ARM:
            assert "trail" not in panel["drawn"][BASE] and panel["drawn"][BASE]["sticks"] == 0


def test_the_base_is_drawn_where_the_plan_has_it(fetch, figure):
    """In every panel: the base's configuration is the plan's (the end of its motion in its own
    panel, else where its last motion left it), its body drawn there (the footprint box from the
    floor to its height), the object it carries reach ahead; the arm likewise where it stands."""
    doc, scene, task, _ = fetch
    info, _ = figure
    motions = _motions(doc)
    ends = len(doc["plan"])
    carried = 0
    for k, panel in enumerate(info["robots"]):
        i = None if k in (0, len(motions) + 1) else motions[k - 1]
        before = 0 if k == 0 else ends if i is None else i
        for robot in (ARM, BASE):
            if panel["moving"] == robot:
                want = np.asarray(doc["plan"][i]["motion"]["path"][-1])
            else:
                want = _stands(doc, scene, robot, before)
            assert np.allclose(panel["drawn"][robot]["q"], want, atol=1e-12), (info["titles"][k], robot)
        d = panel["drawn"][BASE]
        lo, hi = _footprint_box(scene, d["q"])
        assert np.allclose(d["extent"], [lo, hi], atol=1e-9), info["titles"][k]
        held = _carries(doc, BASE, before if panel["moving"] != BASE else i)
        assert d["held"] == held, info["titles"][k]
        if held:
            assert np.allclose(d["held_at"], _ahead(scene, d["q"], held), atol=1e-9)
            carried += 1
    assert carried == 2  # the two transfers of F: D2, then D1


def test_the_world_moves_the_base_on_the_schedule(fetch):
    """ArmWorld.at: at each path state's time the base is at that state; between two, linearly;
    what it carries reach ahead of it; at rest where its last motion left it."""
    doc, scene, task, _ = fetch
    w = ArmWorld(doc, scene, task)
    transfers = 0
    for i in _motions(doc):
        s = doc["plan"][i]
        if s["robot"] != BASE:
            mid = 0.5 * (s["t_start"] + s["t_end"])
            assert np.allclose(w.at(mid).q[BASE], _stands(doc, scene, BASE, i))  # F rests meanwhile
            continue
        path, times = np.asarray(s["motion"]["path"]), np.asarray(s["motion"]["times"])
        for k in range(0, len(path), 7):
            assert np.allclose(w.at(times[k]).q[BASE], path[k], atol=1e-9), (i, k)
        k = len(path) // 2
        t = 0.5 * (times[k] + times[k + 1])
        now = w.at(t)
        dyaw = (path[k + 1, 2] - path[k, 2] + math.pi) % (2 * math.pi) - math.pi
        assert np.allclose(now.q[BASE][:2], 0.5 * (path[k, :2] + path[k + 1, :2]), atol=1e-9)
        assert math.isclose(now.q[BASE][2], path[k, 2] + 0.5 * dyaw, abs_tol=1e-9)
        held = _carries(doc, BASE, i)
        assert now.held.get(BASE) == held
        if held:
            assert np.allclose(now.objects[held][:3, 3], _ahead(scene, now.q[BASE], held), atol=1e-9)
            transfers += 1
    assert transfers == 2


def test_a_turn_across_pi_goes_the_short_way(fetch):
    """Between yaw 3.0 and -3.0 (0.28 rad apart across pi) the base turns through pi, not 0."""
    doc, scene, task, _ = fetch
    turn = copy.deepcopy(doc)
    i = next(i for i in _motions(doc) if doc["plan"][i]["robot"] == BASE)
    s = turn["plan"][i]
    x, y, _ = s["motion"]["path"][0]
    s["motion"]["path"] = [[x, y, 3.0], [x, y, -3.0]]
    s["motion"]["times"] = [s["t_start"], s["t_end"]]
    w = ArmWorld(turn, scene, task)
    yaw = w.at(0.5 * (s["t_start"] + s["t_end"])).q[BASE][2]
    assert math.isclose(math.cos(yaw), -1.0, abs_tol=1e-9)


def test_the_html_has_the_base_and_keyframes_along_its_path(fetch, html):
    doc, scene, task, _ = fetch
    cmds, page, info = html
    objects = {c["path"].removeprefix("/meshcat/"): c["object"] for c in cmds if c["type"] == "set_object"}
    solids = {p: o for p, o in objects.items() if p.startswith(f"plan/robots/{BASE}/")}
    boxes = [g for o in solids.values() for g in o["geometries"] if g["type"] == "BoxGeometry"]
    (box,) = scene.robot(BASE).footprint
    assert [[g["width"], g["height"], g["depth"]] for g in boxes] == [list(box.size)]  # the footprint, its height
    w = ArmWorld(doc, scene, task)
    face = render3d._hex(w.arm_colour[BASE][0])
    assert face in {m["color"] for p, o in solids.items() for m in o.get("materials", [])}
    assert any(p.startswith(f"plan/robots/{ARM}/") for p in objects)  # the arm too
    anim = next(c for c in cmds if c["type"] == "set_animation")
    clips = {a["path"].removeprefix("/meshcat/"): {tr["name"]: tr["keys"] for tr in a["clip"]["tracks"]}
             for a in anim["animations"]}
    track = clips[f"plan/robots/{BASE}"]
    pos = {round(x["time"], 6): np.asarray(x["value"]) for x in track[".position"]}
    quat = {round(x["time"], 6): np.asarray(x["value"]) for x in track[".quaternion"]}
    states = 0
    for i in _motions(doc):
        s = doc["plan"][i]
        if s["robot"] != BASE:
            continue
        for q, t in zip(s["motion"]["path"], s["motion"]["times"]):
            t = round(t, 6)
            if t not in pos:  # dropped only where the base stands still on both sides
                continue
            assert np.allclose(pos[t], [q[0], q[1], 0.0], atol=1e-6), (i, t)
            x, y, z, qw = quat[t]  # three.js order: x, y, z, w; a turn about z
            assert np.allclose([x, y], 0.0, atol=1e-6)
            assert math.isclose(math.cos(2 * math.atan2(z, qw) - q[2]), 1.0, abs_tol=1e-9), (i, t)
            states += 1
    assert states >= 0.9 * sum(len(s["motion"]["path"]) for s in doc["plan"] if s["motion"] and s["robot"] == BASE)
    d2 = {round(x["time"], 6): np.asarray(x["value"]) for x in clips["plan/objects/D2"][".position"]}
    first = next(i for i in _motions(doc) if doc["plan"][i]["robot"] == BASE and _carries(doc, BASE, i) == "D2")
    s = doc["plan"][first]
    inside = [(q, round(t, 6)) for q, t in zip(s["motion"]["path"], s["motion"]["times"]) if round(t, 6) in d2]
    assert len(inside) > 10
    for q, t in inside:  # D2 rides reach ahead of F
        assert np.allclose(d2[t], _ahead(scene, q, "D2"), atol=1e-6), t
    assert info["duration"] == pytest.approx(doc["schedule"]["makespan"])
    assert f'<b style="color:{w.arm_colour[BASE][1]}">{BASE}</b>' in page  # the timeline's key


def test_a_format_1_document_runs_the_base_on_its_own_clock(fetch):
    doc, scene, task, _ = fetch
    one = copy.deepcopy(doc)
    one["format"] = "asymov-plan/1"
    one.pop("schedule")
    for s in one["plan"]:
        for k in ("robot", "t_start", "t_end", "after"):
            s.pop(k, None)
        if s["motion"]:
            s["motion"].pop("times", None)
    w = ArmWorld(one, scene, task)
    t = 0.0
    for i, s in enumerate(doc["plan"]):
        robot = scene.robot(s["robot"])
        if s["motion"] and robot.arm is None:
            dt = motion_times(s["motion"]["path"], robot.timing)[-1]
        elif s["motion"]:
            dt = float(np.linalg.norm(np.diff(np.asarray(s["motion"]["path"]), axis=0), axis=1).sum()) / \
                robot.timing.speed
        else:
            dt = robot.timing.action
        assert w.span[i] == pytest.approx((t, t + dt)), i
        t += dt


def test_a_base_path_of_joint_vectors_is_an_input_error(fetch, tmp_path):
    doc, scene, task, _ = fetch
    bad = copy.deepcopy(doc)
    i = next(i for i in _motions(doc) if doc["plan"][i]["robot"] == BASE)
    bad["plan"][i]["motion"]["path"] = [q + [0.0] for q in bad["plan"][i]["motion"]["path"]]
    with pytest.raises(InputError, match=rf"plan\[{i}\]\.motion\.path.*\(x, y, yaw\)"):
        render_arm_plan(bad, scene, task, tmp_path / "bad.png")
