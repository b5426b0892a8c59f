"""--time-limit bounds the whole planning: roadmap building, the search and a task-planner call in
flight (tests/test_search_core.py checks the last on a scripted planner)."""
import json
import subprocess
import sys
import time

from asymov_ompl.plan.formats import validate_document
from support import ROOT

GHTP = ROOT / "domains" / "ghtp3"


def test_a_time_limit_shorter_than_the_roadmap_building_stops_it(tmp_path):
    scene = tmp_path / "scene.yaml"  # instance (1) with roadmaps far larger than needed
    scene.write_text((GHTP / "scene-1.yaml").read_text()
                     .replace("transit: {milestones: 600}", "transit: {milestones: 150000}"))
    t0 = time.perf_counter()
    out = tmp_path / "out.json"
    run = subprocess.run([sys.executable, "-m", "asymov_ompl.cli", "plan", str(GHTP / "domain.pddl"),
                          str(GHTP / "problem.pddl"), str(scene), "--time-limit", "2", "--roadmap-cache", "off",
                          "--json", str(out)], capture_output=True, text=True, timeout=300)
    assert run.returncode == 1, run.stderr
    assert "time limit reached (2 s) while building the" in run.stderr
    assert time.perf_counter() - t0 < 60  # the 150,000 milestones would take minutes
    doc = json.loads(out.read_text())  # the document says where the time went (it said 0 s)
    validate_document(doc)
    phases = doc["stats"]["phases_s"]
    assert not doc["solved"] and doc["stats"]["roadmap_time_s"] > 0
    assert phases["roadmaps"] == doc["stats"]["roadmap_time_s"]
    assert phases["inputs"] + phases["roadmaps"] >= 1.99  # they ran until the 2 s limit stopped them
    assert doc["stats"]["total_time_s"] >= doc["stats"]["roadmap_time_s"]
