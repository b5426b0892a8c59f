"""3D pictures of an arm's plan (plan/render3d.py, `asymov render` on a scene with an arm): a PNG
figure that shows something, an HTML animation that is one self-contained file whose keyframes
are the plan's path states on its clock, clear errors for what cannot be written, and (where a
Chromium is installed) the HTML drawn by a real headless browser.

The plan is synthetic, made here for domains/arm-hanoi: a transit from the start to a top grasp
of S on stack-1 (inverse kinematics), the take, a transfer to stack-3 through two poses above the
stacks, the put. Its motions are straight in joint space, not checked for collisions: the
pictures draw what the document says.

Two arms: domains/arm-relay's plan, made once for the module by `asymov plan` (seed 1, about
20 s with the roadmap cache beside the scene warm, domains/arm-relay/.asymov-cache); every arm
in every panel and keyframe, an idle arm where its last motion left it, and (the plan made to
overlap here) two arms moving at once."""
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
RELAY = ROOT / "domains" / "arm-relay"
RELAY_DOMAIN = ROOT / "domains" / "relay" / "domain.pddl"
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
    name = scene.robots[0].name  # one arm: drawn in every panel, in the one-arm colours as before
    assert [x["moving"] for x in a["arms"]] == [None, name, name, None]
    assert all(set(x["drawn"]) == {name} and x["drawn"][name]["colour"] == render3d.ARM_FACE for x in a["arms"])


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


# --- several arms: domains/arm-relay -------------------------------------------------------------
@pytest.fixture(scope="module")
def relay(arm_relay_json):
    """(doc, scene, task): `asymov plan` on arm-relay, seed 1 (format 2: a schedule)."""
    doc = json.loads(arm_relay_json.read_text())
    scene = load_scene(RELAY / "scene.yaml")
    task = load_task(RELAY_DOMAIN, RELAY / "problem.pddl", scene)
    assert doc["format"] == "asymov-plan/2" and [r.name for r in scene.robots] == ["A", "B"]
    return doc, scene, task


@pytest.fixture(scope="module")
def relay_html(relay, tmp_path_factory):
    """The MeshCat commands of arm-relay's animation, and the page."""
    pytest.importorskip("meshcat")
    doc, scene, task = relay
    out = tmp_path_factory.mktemp("arm-relay-html") / "plan.html"
    render_arm_plan(doc, scene, task, out)
    page = out.read_text(encoding="utf-8")
    return html_commands(page), page


def _motions(doc) -> list[int]:
    return [i for i, s in enumerate(doc["plan"]) if s["motion"]]


def _last_q(doc, scene, robot: str, before: int) -> np.ndarray:
    """Where `robot` stands before action `before` in the plan's order, read from the document:
    the last state of its last motion, else its start."""
    qs = [s["motion"]["path"][-1] for s in doc["plan"][:before] if s["motion"] and s["robot"] == robot]
    return np.asarray(qs[-1] if qs else scene.robot(robot).start_config(), dtype=float)


def _idle(doc, robot: str) -> list[tuple[int, float, float, list[int]]]:
    """(k, t0, t1, others): `robot` rests from the end of its motion k to t1 (its next motion's
    start, else the end), while the other robots' motions `others` run entirely in [t0, t1]."""
    mine = [i for i in _motions(doc) if doc["plan"][i]["robot"] == robot]
    out = []
    for k, nxt in zip(mine, mine[1:] + [None]):
        t0 = doc["plan"][k]["t_end"]
        t1 = doc["plan"][nxt]["t_start"] if nxt is not None else doc["schedule"]["makespan"]
        others = [j for j in _motions(doc) if doc["plan"][j]["robot"] != robot
                  and t0 - 1e-9 <= doc["plan"][j]["t_start"] and doc["plan"][j]["t_end"] <= t1 + 1e-9]
        if others:
            out.append((k, t0, t1, others))
    return out


def _meanwhile(doc, i: int) -> list[str]:
    """The other robots with a motion that overlaps motion i in the schedule."""
    s = doc["plan"][i]
    out = []
    for j in _motions(doc):
        o = doc["plan"][j]
        if o["robot"] != s["robot"] and o["robot"] not in out and \
                max(s["t_start"], o["t_start"]) < min(s["t_end"], o["t_end"]) - 1e-9:
            out.append(o["robot"])
    return out


def _links(scene, robot: str, q) -> dict[str, np.ndarray]:
    """Each collision geometry's world position at q, by the test's own kinematics."""
    import pinocchio as pin

    a = scene.robot(robot).arm
    body = load_articulated(a.robot, joints=a.joints, fixed=dict(a.fixed),
                            base=[a.base.x, a.base.y, a.base.z, 0.0, 0.0, a.base.yaw], ee=a.ee)
    data, gdata = body.model.createData(), body.geometry.createData()
    pin.updateGeometryPlacements(body.model, data, body.geometry, gdata, np.asarray(q, dtype=float))
    return {g.name: np.asarray(M.translation) for g, M in zip(body.geometry.geometryObjects, gdata.oMg)}


def _tracks(cmds) -> dict[str, list[dict]]:
    """Node path (after /meshcat/) -> its position keys."""
    anim = next(c for c in cmds if c["type"] == "set_animation")
    return {a["path"].removeprefix("/meshcat/"):
            next(tr["keys"] for tr in a["clip"]["tracks"] if tr["name"] == ".position") for a in anim["animations"]}


def _value(keys: list[dict], t: float) -> np.ndarray:
    """A track's position at t, interpolated linearly between its keys as three.js does."""
    ts = np.array([k["time"] for k in keys])
    vs = np.array([k["value"] for k in keys], dtype=float)
    if t <= ts[0]:
        return vs[0]
    if t >= ts[-1]:
        return vs[-1]
    k = int(np.searchsorted(ts, t, side="right")) - 1
    return vs[k] + (t - ts[k]) / (ts[k + 1] - ts[k]) * (vs[k + 1] - vs[k])


def _hue_pixels(img: np.ndarray, colour: str) -> int:
    """Pixels of `colour`'s hue, however lit (not the grey table, white background)."""
    from matplotlib.colors import rgb_to_hsv, to_rgb

    hsv = rgb_to_hsv(img / 255.0)
    h = rgb_to_hsv(np.array(to_rgb(colour)))[0]
    d = np.abs(hsv[..., 0] - h)
    return int(((np.minimum(d, 1.0 - d) < 0.04) & (hsv[..., 1] > 0.08)).sum())


def test_the_figure_of_two_arms_draws_both_in_every_panel(relay, tmp_path):
    doc, scene, task = relay
    info = render_arm_plan(doc, scene, task, tmp_path / "relay.png", dpi=40)
    motions = _motions(doc)
    assert len(info["panels"]) == len(info["arms"]) == len(motions) + 2  # initial, one per motion, final
    assert [x["moving"] for x in info["arms"]] == [None] + [doc["plan"][i]["robot"] for i in motions] + [None]
    assert {doc["plan"][i]["robot"] for i in motions} == {"A", "B"}
    colours = {r: info["arms"][0]["drawn"][r]["colour"] for r in ("A", "B")}
    assert colours["A"] != colours["B"] and render3d.ARM_FACE not in colours.values()
    img = np.asarray(Image.open(tmp_path / "relay.png").convert("RGB")).astype(float)
    for k, (panel, (x0, y0, x1, y1)) in enumerate(zip(info["arms"], info["panels"])):
        assert set(panel["drawn"]) == {"A", "B"}, info["titles"][k]
        for robot, d in panel["drawn"].items():
            assert d["triangles"] > 1000 and d["colour"] == colours[robot]
            assert _hue_pixels(img[y0:y1, x0:x1], colours[robot]) > 150, (info["titles"][k], robot)  # really there
            if panel["moving"] is None:
                continue
            i = motions[k - 1]
            if robot == panel["moving"]:  # the mover: its trail, its poses, its body at the end
                assert d["trail"] > 1 and d["sticks"] == render3d.POSES
                assert np.allclose(d["q"], doc["plan"][i]["motion"]["path"][-1])
            else:  # the other: no trail, where its last motion left it
                assert "trail" not in d and d["sticks"] == 0
                assert np.allclose(d["q"], _last_q(doc, scene, robot, i)), (info["titles"][k], robot)
        if panel["moving"] is not None:
            assert info["titles"][k].startswith(f"{motions[k - 1]}: ")
    assert [x["also"] for x in info["arms"]] == [[]] + [_meanwhile(doc, i) for i in motions] + [[]]


def test_the_html_of_two_arms_has_both_arms_links_and_keyframes(relay, relay_html):
    doc, scene, task = relay
    cmds, page = relay_html
    objects = {c["path"].removeprefix("/meshcat/"): c["object"] for c in cmds if c["type"] == "set_object"}
    tracks = _tracks(cmds)
    colour = {}
    for robot in ("A", "B"):
        links = _links(scene, robot, scene.robot(robot).start_config())
        assert {p.split("/")[3] for p in objects if p.startswith(f"plan/robots/{robot}/")} == set(links)
        colour[robot] = {m["color"] for p, o in objects.items() if p.startswith(f"plan/robots/{robot}/")
                         for m in o["materials"]}
        moving = [p for p in tracks if p.startswith(f"plan/robots/{robot}/")]
        assert len(moving) >= 7, robot  # the seven links past the base, the hand, the fingers
        times = {round(k["time"], 6) for p in moving for k in tracks[p]}
        for i in _motions(doc):  # a key at each path state of its motions
            if doc["plan"][i]["robot"] == robot:
                assert {round(t, 6) for t in doc["plan"][i]["motion"]["times"]} <= times
    assert len(colour["A"]) == len(colour["B"]) == 1 and colour["A"] != colour["B"]
    w = ArmWorld(doc, scene, task)
    assert all(f'<b style="color:{w.arm_colour[r][1]}">{r}</b>' in page for r in ("A", "B"))  # the timeline's key


def test_an_idle_arm_stays_where_its_last_motion_left_it(relay, relay_html):
    """At every keyframe and instant where an arm rests while the other moves, its links are
    where its last configuration puts them, and the object it holds stays with it."""
    doc, scene, task = relay
    cmds, _ = relay_html
    tracks = _tracks(cmds)
    w = ArmWorld(doc, scene, task)
    checked = 0
    for robot in ("A", "B"):
        for k, t0, t1, others in _idle(doc, robot):
            q = np.asarray(doc["plan"][k]["motion"]["path"][-1])
            want = _links(scene, robot, q)
            mids = [0.5 * (doc["plan"][j]["t_start"] + doc["plan"][j]["t_end"]) for j in others]
            for t in mids:
                assert np.allclose(w.at(t).q[robot], q)
            for name, pos in want.items():
                keys = tracks.get(f"plan/robots/{robot}/{name}")
                if keys is None:
                    continue  # the base: never moves
                inside = [x for x in keys if t0 - 1e-6 <= x["time"] <= t1 + 1e-6]
                assert inside, (robot, name, t0, t1)  # keyframes while it rests...
                for x in inside:  # ...all where it stopped
                    assert np.allclose(x["value"], pos, atol=1e-6), (robot, name, x["time"])
                for t in mids:
                    assert np.allclose(_value(keys, t), pos, atol=1e-6), (robot, name, t)
            held = w.at(mids[0]).held.get(robot)
            if held:  # it rests holding an object: the object rests with it
                first = _value(tracks[f"plan/objects/{held}"], t0)
                for t in mids:
                    assert np.allclose(_value(tracks[f"plan/objects/{held}"], t), first, atol=1e-6)
            checked += len(mids)
    assert checked >= 2  # (the schedule overlaps the arms where it can: few stretches have one at rest)
    assert any(w.at(0.5 * (t0 + t1)).held for r in ("A", "B") for _, t0, t1, _ in _idle(doc, r))  # B holds D2 a while


def _overlapped(doc) -> tuple[dict, int, int]:
    """(doc, a, b): motions a and b of two arms that overlap by more than 0.5 s; the plan's own
    when its schedule has such, else the document with every action from the second arm's first
    motion on moved earlier, to start with the first arm's motion before it."""
    doc = copy.deepcopy(doc)
    motions = _motions(doc)
    for a in motions:
        for b in motions:
            sa, sb = doc["plan"][a], doc["plan"][b]
            if a < b and sa["robot"] != sb["robot"] and \
                    min(sa["t_end"], sb["t_end"]) - max(sa["t_start"], sb["t_start"]) > 0.5:
                return doc, a, b
    first = doc["plan"][motions[0]]["robot"]
    k = next(i for i in motions if doc["plan"][i]["robot"] != first)
    prev = max(i for i in motions if i < k and doc["plan"][i]["robot"] == first)
    shift = doc["plan"][k]["t_start"] - doc["plan"][prev]["t_start"]
    assert shift > 0
    for s in doc["plan"][k:]:
        s["t_start"] -= shift
        s["t_end"] -= shift
        if s["motion"]:
            s["motion"]["times"] = [t - shift for t in s["motion"]["times"]]
    doc["schedule"]["makespan"] = max(s["t_end"] for s in doc["plan"])
    for robot in ("A", "B"):  # still one action at a time per arm
        spans = [(s["t_start"], s["t_end"]) for s in doc["plan"] if s["robot"] == robot]
        assert all(a1 <= b0 + 1e-9 for (_, a1), (b0, _) in zip(spans, spans[1:])), robot
    return doc, prev, k


def test_motions_that_overlap_on_the_schedule_move_both_arms_at_once(relay, tmp_path):
    pytest.importorskip("meshcat")
    doc, scene, task = relay
    doc, a, b = _overlapped(doc)
    ra, rb = doc["plan"][a]["robot"], doc["plan"][b]["robot"]
    lo = max(doc["plan"][a]["t_start"], doc["plan"][b]["t_start"])
    hi = min(doc["plan"][a]["t_end"], doc["plan"][b]["t_end"])
    assert hi - lo > 0.5
    w = ArmWorld(doc, scene, task)
    assert rb in w.concurrent(a) and ra in w.concurrent(b)
    now = w.at(0.5 * (lo + hi))
    for i, r in ((a, ra), (b, rb)):  # both between their motions' ends
        path = np.asarray(doc["plan"][i]["motion"]["path"])
        assert not np.allclose(now.q[r], path[0]) and not np.allclose(now.q[r], path[-1])
    info = render_arm_plan(doc, scene, task, tmp_path / "overlap.html")
    assert info["duration"] == pytest.approx(doc["schedule"]["makespan"])
    tracks = _tracks(html_commands((tmp_path / "overlap.html").read_text(encoding="utf-8")))
    for r in (ra, rb):  # each arm's hand: keys inside the overlap, moving
        keys = [x for x in tracks[f"plan/robots/{r}/panda_hand_0"] if lo < x["time"] < hi]
        assert len(keys) > 10, r
        assert np.ptp(np.array([x["value"] for x in keys]), axis=0).max() > 0.05, r
    fig = render_arm_plan(doc, scene, task, tmp_path / "overlap.png", dpi=30)
    for i, r, other in ((a, ra, rb), (b, rb, ra)):  # each panel names the other arm as moving too
        panel = fig["arms"][1 + _motions(doc).index(i)]
        assert panel["moving"] == r and other in panel["also"]
