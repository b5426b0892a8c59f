"""The search must not depend on which of several equally short plans the task planner returns.

domains/passing: R's TRANSIT to the dock and PARK can come first or last in a 6-action plan; first,
that transit runs into D, which provably shuts R in (tests/test_reinstantiation.py proves it).
On Linux aarch64 a Fast Downward build that returned the R-first order made the search try that
transit 188 times until its time ran out. Here the task planner's plans are reordered to put R's
actions first wherever that stays a valid plan, and the search must still succeed, trying the
proven-impossible transit only until the proof exists (once).
"""
import json
import subprocess
import sys

import pytest

from support import ROOT

SCRIPT = """
import json, sys
from asymov_ompl.search import heuristic as H
from asymov_ompl.planning import PlanOptions, run_plan

call = H.PlanLengthHeuristic._call

def robot_r_first(self, state):
    plan = call(self, state)
    if plan is None:
        return plan
    first = tuple(a for a in plan if a.args[0] == "r") + tuple(a for a in plan if a.args[0] != "r")
    return first if self._valid(state, first) else plan

H.PlanLengthHeuristic._call = robot_r_first
run = run_plan("domains/doorway/domain.pddl", "domains/passing/problem.pddl", "domains/passing/scene.yaml",
               PlanOptions(seed=int(sys.argv[1]), roadmap_cache=None, postprocess=False, time_limit_s=60,
                           max_steps=200))
print(json.dumps({"solved": run.solved, "reason": run.reason, "steps": run.document["stats"]["steps"],
                  "valid": run.validation is not None and run.validation.valid,
                  "plan": [s["action"] for s in run.document["plan"]],
                  "failures": run.failures}))
"""


@pytest.mark.parametrize("seed", [0, 1])
def test_passing_succeeds_when_the_task_planner_moves_the_shut_in_robot_first(seed):
    r = subprocess.run([sys.executable, "-c", SCRIPT, str(seed)], capture_output=True, text=True,
                       cwd=ROOT, timeout=300)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert out["solved"] and out["valid"], out
    assert len(out["plan"]) == 6
    blocked = sum(f["count"] for f in out["failures"]
                  if f["action"] == "(TRANSIT R p-r-ti-start p-r-ti-dock)" and f["reason"].endswith("blocked by D"))
    assert blocked <= 1, out["failures"]
