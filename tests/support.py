"""What many tests share: where the shipped examples are, and `asymov` run as a user runs it."""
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
