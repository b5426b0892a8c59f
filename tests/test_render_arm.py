"""3D pictures of an arm's plan (plan/render3d.py, `asymov render` on a scene with an arm): a PNG
figure that shows something, an HTML animation that is one self-contained file whose keyframes
are the plan's path states on its clock, clear errors for what cannot be written, and (where a
Chromium is installed) the HTML drawn by a real headless browser.

The plan is synthetic, made here for domains/arm-hanoi: a transit from the start to a top grasp
of S on stack-1 (inverse kinematics), the take, a transfer to stack-3 through two poses above the
stacks, the put. Its motions are straight in joint space, not checked for collisions: the
pictures draw what the document says."""
from __future__ import annotations

import copy
import json
import re
import shutil
import subprocess

import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image

from asymov_ompl.cli.render import render
from asymov_ompl.errors import InputError
from asymov_ompl.geometry.articulated import load_articulated
from asymov_ompl.geometry.ik import Target, solution
from asymov_ompl.plan import render3d
from asymov_ompl.plan.formats import validate_document
from asymov_ompl.plan.render3d import ArmWorld, html_commands, pose_matrix, render_arm_plan
from asymov_ompl.scene.loader import load_scene
from asymov_ompl.symbolic.effects import Compose, Decompose, Motion, classify
from asymov_ompl.symbolic.task import load_task

from support import GHTP, ROOT

ARM = ROOT / "domains" / "arm-hanoi"
SCENE = ARM / "scene.yaml"
FLIP = np.diag([1.0, -1.0, -1.0, 1.0])  # a top grasp: the end-effector's z down
STATS = {k: 0 for k in ("cpu_time_s", "wall_time_s", "total_time_s", "steps", "connectivities_explored",
                        "plan_length", "heuristic_calls", "heuristic_time_s", "roadmap_time_s")}
BROWSERS = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable", "chrome")


def _pddl(scene, tmp_path):
    """The arm's domain and problem: domains/arm-hanoi's own, else GHTP-3's with the robot renamed."""
    if (ARM / "domain.pddl").is_file() and (ARM / "problem.pddl").is_file():
        return ARM / "domain.pddl", ARM / "problem.pddl"
    problem = tmp_path / "problem.pddl"
    name = scene.robots[0].pddl_name
    problem.write_text(re.sub(r"^(\s*)R - robot", rf"\1{name} - robot", (GHTP / "problem.pddl").read_text(),
                              flags=re.M))
    return GHTP / "domain.pddl", problem


def _line(*qs, n: int = 5) -> list[list[float]]:
    """States straight in joint space through the given configurations, n per segment with both ends."""
    out = [np.asarray(qs[0], dtype=float)]
    for a, b in zip(qs, qs[1:]):
        out += [a + u * (b - a) for u in np.linspace(0.0, 1.0, n)[1:]]
    return [[float(v) for v in q] for q in out]


@pytest.fixture(scope="module")
def arm(tmp_path_factory):
    """(doc, scene, task, plan.json, domain, problem): a format 1 document of four actions."""
    tmp = tmp_path_factory.mktemp("arm")
    scene = load_scene(SCENE)
    domain, problem = _pddl(scene, tmp)
    task = load_task(domain, problem, scene)
    vocab = task.vocabulary
    robot = scene.robots[0]
    a = robot.arm
    body = load_articulated(a.robot, joints=a.joints, fixed=dict(a.fixed),
                            base=[a.base.x, a.base.y, a.base.z, 0.0, 0.0, a.base.yaw], ee=a.ee)
    rng = np.random.default_rng(0)

    def above(site, lift, seed):
        T = pose_matrix(scene.placement(site).pose) @ FLIP
        T[2, 3] += 0.015 + lift
        q = solution(body, Target(T, axis=[0.0, 0.0, 1.0]), rng, seed=seed)
        assert q is not None, site
        return q

    def pick(state, want):
        return next(x for x in task.applicable(state) if want(classify(x, vocab)))

    def to(site):
        return lambda e: isinstance(e, Motion) and vocab.positions[e.goal].site == site

    q0 = np.asarray(robot.start_config())
    q_up1 = above("stack-1-3", 0.08, q0)
    q_grasp = above("stack-1-3", 0.0, q_up1)
    q_up3 = above("stack-3-1", 0.10, q_up1)
    q_put = above("stack-3-1", 0.0, q_up3)
    state, plan = task.init, []
    for want, motion in [
            (lambda e: to("stack-1-3")(e) and vocab.positions[e.goal].obj == "S" and e.roadmap == "ti",
             {"robot": robot.name, "roadmap": "TI", "path": _line(q0, q_up1, q_grasp)}),
            (lambda e: isinstance(e, Compose), None),
            (to("stack-3-1"), {"robot": robot.name, "roadmap": "TA", "path": _line(q_grasp, q_up1, q_up3, q_put)}),
            (lambda e: isinstance(e, Decompose), None)]:
        action = pick(state, want)
        state = action.apply(state)
        plan.append({"action": action.name.upper(), "args": [x.upper() for x in action.args], "motion": motion})
    doc = {"format": "asymov-plan/1", "solved": True,
           "inputs": {"domain": str(domain), "problem": str(problem), "scene": str(SCENE), "seed": 0,
                      "task_planner": "kairos", "precompute": False, "expansion": False},
           "plan": plan, "stats": STATS}
    validate_document(doc)
    path = tmp / "plan.json"
    path.write_text(json.dumps(doc))
    return doc, scene, task, path


def _clock(doc, scene) -> list[float]:
    """The instants of a format 1 animation, by this test's own reading of the documented clock:
    one action after the other; a motion's states |dq| / speed apart; an action without motion
    lasts `action` seconds. Every path state and every action's end is a keyframe."""
    timing = scene.robots[0].timing
    t, out = 0.0, {0.0}
    for s in doc["plan"]:
        if s["motion"]:
            p = np.asarray(s["motion"]["path"])
            times = t + np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))]) / timing.speed
            out |= set(np.round(times, 6).tolist())
            t = float(times[-1])
        else:
            t += timing.action
        out.add(round(t, 6))
    return sorted(out)


def _key_times(cmds) -> list[float]:
    anim = next(c for c in cmds if c["type"] == "set_animation")
    return sorted({round(k["time"], 6) for a in anim["animations"] for tr in a["clip"]["tracks"] for k in tr["keys"]})


def _track(cmds, node: str) -> list[dict]:
    anim = next(c for c in cmds if c["type"] == "set_animation")
    clip = next(a["clip"] for a in anim["animations"] if a["path"].endswith(node))
    return next(tr["keys"] for tr in clip["tracks"] if tr["name"] == ".position")


def _not_blank(img: Image.Image) -> None:
    a = np.asarray(img.convert("RGB"), dtype=float)
    assert a.std() > 10.0
    assert len(np.unique(a.reshape(-1, 3), axis=0)) > 50  # shading, objects, lines: many colours


def _orange(img: Image.Image) -> int:
    """Pixels of object M's colour (#ff7f0e, however lit): M stays on stack-1 all along."""
    a = np.asarray(img.convert("RGB")).astype(int)
    r, g, b = a[..., 0], a[..., 1], a[..., 2]
    return int(((r > 120) & (r - g > 50) & (g - b > 30) & (g > 40)).sum())


def test_the_figure_through_the_command_shows_the_plan(arm, tmp_path):
    doc, scene, task, path = arm
    out = tmp_path / "plan.png"
    r = CliRunner().invoke(render, [str(path), "--out", str(out), "--dpi", "50"])
    assert r.exit_code == 0, r.output
    assert "4 panels" in r.output  # the initial state, two motions, the final state
    img = Image.open(out)
    assert img.size == (700, 200)  # 4 panels of 3.5 in; 3.0 + 0.32 + 0.45 in rounded up to 4 in; at 50 dpi
    _not_blank(img)
    assert _orange(img) > 20


def test_the_figure_is_deterministic_and_titles_its_motions(arm, tmp_path):
    doc, scene, task, _ = arm
    a = render_arm_plan(doc, scene, task, tmp_path / "a.png", dpi=40)
    b = render_arm_plan(doc, scene, task, tmp_path / "b.png", dpi=40)
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
    assert a["titles"][0] == "initial state" and a["titles"][-1] == "final state"
    assert a["titles"][1].startswith("0: TRANSIT") and a["titles"][2].startswith("2: TRANSFER")
    for x0, y0, x1, y1 in a["panels"]:
        assert 0 <= x0 < x1 <= a["size"][0] and 0 <= y0 < y1 <= a["size"][1]
    assert b["size"] == a["size"]


def test_the_world_follows_takes_and_puts(arm):
    """The carried object moves with the end-effector, transform fixed at the take; it ends on
    the site of the put."""
    doc, scene, task, _ = arm
    w = ArmWorld(doc, scene, task)
    start = pose_matrix(scene.placement("stack-1-3").pose)
    end = pose_matrix(scene.placement("stack-3-1").pose)
    assert np.allclose(w.at(0.0).objects["S"], start)
    t0, t1 = w.span[2]  # the transfer
    mid = w.at(0.5 * (t0 + t1))
    assert mid.held == {scene.robots[0].name: "S"}
    T_ee = w.ee_pose(scene.robots[0].name, mid.q[scene.robots[0].name])
    assert np.allclose(np.linalg.inv(T_ee) @ mid.objects["S"], w.grip[1], atol=1e-9)
    assert not np.allclose(mid.objects["S"][:3, 3], start[:3, 3], atol=0.02)
    last = w.at(w.makespan)
    assert last.held == {} and np.allclose(last.objects["S"][:3, 3], end[:3, 3], atol=1e-4)
    assert np.allclose(last.objects["M"], pose_matrix(scene.placement("stack-1-2").pose))


def test_the_html_is_one_offline_file_with_a_keyframe_per_path_state(arm, tmp_path):
    pytest.importorskip("meshcat")
    doc, scene, task, path = arm
    out = tmp_path / "plan.html"
    r = CliRunner().invoke(render, [str(path), "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert [p.name for p in tmp_path.iterdir()] == ["plan.html"]  # one file, no temporary left
    page = out.read_text(encoding="utf-8")
    assert "MeshCat.Viewer" in page and len(page) > 500_000  # the viewer's script inline
    assert not re.search(r"<(script|link|img|iframe)[^>]*\b(src|href)=", page)
    assert set(re.findall(r"https?://[^\s\"')]+", page)) <= {"http://www.w3.org/1999/xhtml"}  # a namespace
    cmds = html_commands(page)
    states = sum(len(s["motion"]["path"]) for s in doc["plan"] if s["motion"])
    times = _key_times(cmds)
    assert len(times) == states + 1 == len(_clock(doc, scene))  # + the put's end
    assert np.allclose(times, _clock(doc, scene), atol=1e-6)
    assert f"{len(times)} keyframes" in r.output
    s = _track(cmds, "objects/S")  # S: on stack-1, carried, on stack-3
    p1, p3 = scene.placement("stack-1-3").pose, scene.placement("stack-3-1").pose
    assert np.allclose(s[0]["value"], [p1.x, p1.y, p1.z], atol=1e-6)
    assert np.allclose(s[-1]["value"], [p3.x, p3.y, p3.z], atol=1e-4)
    assert not any(a["path"].endswith("objects/M") for c in cmds if c["type"] == "set_animation"
                   for a in c["animations"])  # M never moves: no track


def test_the_html_of_a_schedule_is_on_its_times(arm, tmp_path):
    pytest.importorskip("meshcat")
    doc, scene, task, _ = arm
    doc = copy.deepcopy(doc)
    t, ends = 0.0, []
    for s in doc["plan"]:
        s.update(robot=scene.robots[0].name, t_start=t, after=[len(ends) - 1] if ends else [])
        if s["motion"]:
            n = len(s["motion"]["path"])
            s["motion"]["times"] = (t + 0.5 * np.arange(n)).tolist()  # slower than the clock: waiting is fine
            t = s["motion"]["times"][-1]
        else:
            t += 2.0
        s["t_end"] = t
        ends.append(t)
    doc["format"] = "asymov-plan/2"
    doc["schedule"] = {"makespan": t, "sequential": t,
                       "timing": {scene.robots[0].name: {"speed": 1.0, "turn_rate": 1.0, "action": 2.0}}}
    validate_document(doc)
    info = render_arm_plan(doc, scene, task, tmp_path / "plan.html")
    want = sorted({0.0, t} | {x for s in doc["plan"] for x in (s["t_start"], s["t_end"])}
                  | {x for s in doc["plan"] if s["motion"] for x in s["motion"]["times"]})
    assert np.allclose(info["times"], want) and info["duration"] == pytest.approx(t)
    assert np.allclose(_key_times(html_commands((tmp_path / "plan.html").read_text())), want)


def test_what_cannot_be_written_is_a_clear_input_error(arm, tmp_path, monkeypatch):
    doc, scene, task, path = arm
    runner = CliRunner()
    for name in ("plan.gif", "plan.mp4"):
        r = runner.invoke(render, [str(path), "--out", str(tmp_path / name)])
        assert r.exit_code == 2 and "scene with an arm" in r.output and ".png" in r.output and ".html" in r.output
    r = runner.invoke(render, [str(path), "--out", str(tmp_path / "plan.bmp")])
    assert r.exit_code == 2 and "cannot render to '.bmp'" in r.output and ".html" in r.output
    monkeypatch.setattr(render3d, "viewer_missing", lambda: True)
    r = runner.invoke(render, [str(path), "--out", str(tmp_path / "plan.html")])
    assert r.exit_code == 2 and "pip install 'asymov-ompl[viewer]'" in r.output
    assert list(tmp_path.iterdir()) == []  # nothing written
    bad = copy.deepcopy(doc)
    bad["plan"][0]["motion"]["path"] = [q[:6] for q in bad["plan"][0]["motion"]["path"]]
    with pytest.raises(InputError, match=r"plan\[0\]\.motion\.path.*7 values"):
        render_arm_plan(bad, scene, task, tmp_path / "bad.png")


def _browser():
    return next((b for b in map(shutil.which, BROWSERS) if b), None)


@pytest.mark.skipif(_browser() is None, reason="no chromium/chrome on PATH (Debian: apt-get install chromium)")
def test_a_headless_browser_draws_the_html(arm, tmp_path):
    """The file opened from disk by headless Chromium, offline (no network flags), after the
    animation has played: a screenshot with the scene in it, M's colour among its pixels."""
    pytest.importorskip("meshcat")
    doc, scene, task, _ = arm
    render_arm_plan(doc, scene, task, tmp_path / "plan.html")
    shot = tmp_path / "shot.png"
    cmd = [_browser(), "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
           "--use-angle=swiftshader", "--disable-quic", "--no-first-run", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", f"--user-data-dir={tmp_path / 'profile'}",
           "--window-size=800,600", "--virtual-time-budget=10000", f"--screenshot={shot}",
           (tmp_path / "plan.html").as_uri()]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=180)
    assert shot.is_file(), r.stderr[-2000:]
    img = Image.open(shot)
    assert img.size == (800, 600)
    _not_blank(img)
    assert _orange(img) > 20
