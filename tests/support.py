"""What many tests share: where the shipped examples are, and `asymov` run as a user runs it."""
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
GHTP = ROOT / "domains" / "ghtp3"
DOMAIN, PROBLEM, SCENE1 = GHTP / "domain.pddl", GHTP / "problem.pddl", GHTP / "scene-1.yaml"


def asymov(*args, cwd=ROOT, timeout=900, env=None) -> subprocess.CompletedProcess:
    """`asymov ARGS...` in a fresh process (OMPL's seed only takes effect before its first sampler)."""
    return subprocess.run([sys.executable, "-m", "asymov_ompl.cli", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd, timeout=timeout, env=env)


def plan_by_backend(backend: str, kairos_json: Path, tmp_path: Path, *files) -> tuple[Path, dict]:
    """(path, document) of the seed-1 plan of `files` (domain, problem, scene) by `backend`:
    'kairos' is the session's kept plan (`kairos_json`), 'auto' a fresh run of the default, which
    runs state-space on these classical tasks."""
    out = kairos_json
    if backend == "auto":
        out = tmp_path / "plan.json"
        r = asymov("plan", *files, "--seed", 1, "--json", out, "--quiet", "--time-limit", 600)  # no time is asserted
        assert r.returncode == 0, r.stdout + r.stderr
    doc = json.loads(out.read_text())
    assert doc["solved"] and doc["inputs"]["task_planner_runs"].startswith(
        "state-space" if backend == "auto" else "kairos")
    return out, doc
