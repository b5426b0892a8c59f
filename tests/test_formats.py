"""Plan files (asymov_ompl/plan/formats.py): the JSON Schema accepts what the planner writes and
rejects broken documents by key; the IPC plan file round-trips; the CSV has a row per path state
on a monotone nominal clock."""
from __future__ import annotations

import copy
import csv
import json
import math

import jsonschema
import pytest

from asymov_ompl.errors import InputError
from asymov_ompl.plan import formats
from asymov_ompl.plan.postprocess import postprocess
from asymov_ompl.scene.loader import load_scene
from asymov_ompl.symbolic.task import load_task

from support import DOMAIN, PROBLEM, SCENE1


def test_the_schema_is_a_draft_2020_12_schema():
    schema = json.loads(formats.SCHEMA_PATH.read_text())
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    jsonschema.Draft202012Validator.check_schema(schema)


def test_the_planners_documents_validate(instance1_doc):
    formats.validate_document(instance1_doc)
    scene = load_scene(SCENE1)
    processed, _ = postprocess(instance1_doc, load_task(DOMAIN, PROBLEM, scene), scene)
    formats.validate_document(processed)  # with its `postprocess` entry
    unsolved = {k: v for k, v in instance1_doc.items() if k != "plan"} | {
        "solved": False, "plan": [], "reason": "time limit",
        "failures": [{"action": "(TRANSIT R A B)", "reason": "blocked", "count": 3}]}
    formats.validate_document(unsolved)


def _broken(doc, change):
    bad = copy.deepcopy(doc)
    change(bad)
    return bad


BROKEN = {  # what is wrong: (how to break the document, the key the error names)
    "other format": (lambda d: d.update(format="asymov-plan/3"), "format"),
    "a step without its times": (lambda d: d["plan"][2].pop("t_end"), "plan[2]"),
    "a motion without times": (lambda d: d["plan"][0]["motion"].pop("times"), "plan[0].motion"),
    "no schedule": (lambda d: d.pop("schedule"), None),
    "a negative start": (lambda d: d["plan"][3].update(t_start=-1.0), "plan[3].t_start"),
    "no inputs": (lambda d: d.pop("inputs"), None),
    "roadmap PL": (lambda d: d["plan"][0]["motion"].update(roadmap="PL"), "plan[0].motion.roadmap"),
    "a pair": (lambda d: d["plan"][0]["motion"]["path"].__setitem__(2, [1.0, 2.0]), "plan[0].motion.path[2]"),
    "a string": (lambda d: d["plan"][0]["motion"]["path"].__setitem__(2, [1.0, 2.0, "3"]), "plan[0].motion.path[2][2]"),
    "empty path": (lambda d: d["plan"][0]["motion"].update(path=[]), "plan[0].motion.path"),
    "motion 7": (lambda d: d["plan"][1].update(motion=7), "plan[1].motion"),
    "no args": (lambda d: d["plan"][1].pop("args"), "plan[1]"),
    "unknown key": (lambda d: d["plan"][1].update(extra=1), "plan[1]"),
    "negative count": (lambda d: d["stats"].update(steps=-1), "stats.steps"),
    "unsolved with a plan": (lambda d: d.update(solved=False), None),  # needs a reason and an empty plan
    "seed as text": (lambda d: d["inputs"].update(seed="1"), "inputs.seed"),
}


@pytest.mark.parametrize("change, key", BROKEN.values(), ids=BROKEN.keys())
def test_a_broken_document_is_rejected_naming_the_key(instance1_doc, change, key):
    with pytest.raises(InputError) as e:
        formats.validate_document(_broken(instance1_doc, change), "plan.json")
    assert e.value.key == key and e.value.file == "plan.json"
    assert "not an asymov-plan document" in str(e.value)


def test_the_ipc_plan_file_round_trips(instance1_doc, tmp_path):
    path = tmp_path / "plan.txt"
    formats.write_plan_file(instance1_doc, path)
    lines = path.read_text().splitlines()
    assert lines[-1] == f"; cost = {len(instance1_doc['plan'])} (unit cost)"
    assert lines[0].startswith("(TRANSIT R ")
    assert formats.read_plan_file(path) == [(s["action"], s["args"]) for s in instance1_doc["plan"]]
    (tmp_path / "timed.txt").write_text("0.000: (TRANSIT R A B) [1.0]\n; a comment\n1: (TAKE X)\n")
    assert formats.read_plan_file(tmp_path / "timed.txt") == [("TRANSIT", ["R", "A", "B"]), ("TAKE", ["X"])]
    (tmp_path / "bad.txt").write_text("(TRANSIT R A B)\nTRANSIT R\n")
    with pytest.raises(InputError) as e:
        formats.read_plan_file(tmp_path / "bad.txt")
    assert e.value.line == 2


def test_the_trajectories_csv_has_a_row_per_state_on_a_monotone_clock(instance1_doc, tmp_path):
    path = tmp_path / "traj.csv"
    n = formats.write_trajectories_csv(instance1_doc, path)
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == formats.CSV_COLUMNS
    motions = [(i, s) for i, s in enumerate(instance1_doc["plan"]) if s["motion"]]
    assert n == len(rows) == sum(len(s["motion"]["path"]) for _, s in motions)
    t = [float(r["t"]) for r in rows]
    assert all(b >= a for a, b in zip(t, t[1:]))
    assert t[0] == 0.0  # the plan starts with a motion
    k = 0
    for i, s in motions:  # rows in plan order, state by state
        for q in s["motion"]["path"]:
            r = rows[k]
            assert int(r["action_index"]) == i and r["action"] == s["action"]
            assert (r["robot"], r["roadmap"]) == (s["motion"]["robot"], s["motion"]["roadmap"])
            assert [float(r["x"]), float(r["y"]), float(r["yaw"])] == q
            k += 1
    length = sum(math.hypot(b[0] - a[0], b[1] - a[1]) for _, s in motions
                 for a, b in zip(s["motion"]["path"], s["motion"]["path"][1:]))
    # the schedule's clock: each state's time as the document gives it
    assert t == [pytest.approx(v, abs=1e-6) for _, s in motions for v in s["motion"]["times"]]
    assert t[-1] == pytest.approx(instance1_doc["schedule"]["makespan"] - 1.0, abs=1e-6)  # then the last put
    # a format-1 document (no times): the nominal clock, one action after the other
    v1 = copy.deepcopy(instance1_doc)
    for s in v1["plan"]:
        if s["motion"]:
            s["motion"].pop("times")
    formats.write_trajectories_csv(v1, path)
    with open(path, newline="") as f:
        t1 = [float(r["t"]) for r in csv.DictReader(f)]
    pauses = sum(1 for s in instance1_doc["plan"][:motions[-1][0]] if not s["motion"])  # takes and puts before the last motion
    assert t1[-1] == pytest.approx(length / formats.NOMINAL_SPEED + pauses * formats.ACTION_DURATION, abs=1e-4)


def test_a_plan_of_bases_and_arms_puts_each_state_in_its_own_columns(tmp_path):
    """A base's state in x, y, yaw, an arm's in q1..qN, every row as long as the header (a mixed
    plan gave rows of 8, 11 and 12 fields under a header of q1..q7). An arm of three joints is
    told by name, not by its number of values."""
    def motion(robot, *path):
        return {"action": "TRANSIT", "args": [], "motion": {"robot": robot, "roadmap": "TI", "path": [list(q) for q in path]}}

    doc = {"plan": [motion("F", (0, 0, 0), (1, 0, 0)), motion("P", (0.1,) * 7, (0.2,) * 7),
                    motion("P-D1", (0.3,) * 7), motion("T", (1, 2, 3))]}
    path = tmp_path / "traj.csv"
    assert formats.write_trajectories_csv(doc, path, arms={"p", "p-d1", "t"}) == 6
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head = rows[0]
    assert head == formats.CSV_COLUMNS + [f"q{k}" for k in range(1, 8)]
    assert all(len(r) == len(head) for r in rows)
    by = [dict(zip(head, r)) for r in rows[1:]]
    assert (by[1]["x"], by[1]["yaw"], by[1]["q1"]) == ("1.0", "0.0", "")  # the base
    assert (by[2]["x"], by[2]["q7"]) == ("", "0.1")  # the arm
    assert (by[5]["x"], by[5]["q1"], by[5]["q3"], by[5]["q4"]) == ("", "1.0", "3.0", "")  # a 3-joint arm
    # without the names, three values are a base's
    formats.write_trajectories_csv(doc, path)
    with open(path, newline="") as f:
        last = list(csv.DictReader(f))[-1]
    assert (last["x"], last["yaw"], last["q1"]) == ("1.0", "3.0", "")
