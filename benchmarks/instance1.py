"""GHTP-3 instance (1) over many seeds: planning time and the paper's Table 1 columns.

Instance (1) is planned on precomputed roadmaps, so each seed is run twice: once to build its
roadmaps into a cache, then the measured run that loads them. Planning time is the search's CPU
time (`stats.cpu_time_s`); the process's start-up, import and input loading are measured apart.

    python benchmarks/instance1.py --seeds 20
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
GHTP = ROOT / "domains" / "ghtp3"
PAPER = {"cpu_time_s": 0.266, "steps": 38.5, "connectivities_explored": 17.5, "plan_length": 28}


def run(seed: int, cache: Path, out: Path) -> tuple[dict, float]:
    cmd = [sys.executable, "-m", "asymov_ompl.cli", "plan", str(GHTP / "domain.pddl"), str(GHTP / "problem.pddl"),
           str(GHTP / "scene-1.yaml"), "--seed", str(seed), "--json", str(out), "--roadmap-cache", str(cache),
           "--quiet"]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise SystemExit(f"seed {seed}: exit {r.returncode}\n{r.stderr}")
    return json.loads(out.read_text())["stats"], wall


def spread(xs: list[float]) -> str:
    q = statistics.quantiles(xs, n=4) if len(xs) > 1 else [xs[0]] * 3
    return f"median {statistics.median(xs):.3f}  IQR [{q[0]:.3f}, {q[2]:.3f}]  min {min(xs):.3f}  max {max(xs):.3f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    args = ap.parse_args()
    stats, walls = [], []
    with tempfile.TemporaryDirectory() as td:
        cache, out = Path(td) / "cache", Path(td) / "out.json"
        for seed in range(args.seeds):
            run(seed, cache, out)  # builds this seed's roadmaps
            st, wall = run(seed, cache, out)
            stats.append(st)
            walls.append(wall)
            print(f"seed {seed:3d}: search {st['cpu_time_s']:.3f} s CPU, {st['steps']} steps, "
                  f"{st['connectivities_explored']} connectivities, length {st['plan_length']}, "
                  f"{st['heuristic_calls']} task-planner calls, process {wall:.2f} s", flush=True)
    print(f"\nGHTP-3 instance (1), {args.seeds} seeds (paper: 50 runs, 3.2 GHz Pentium 4)")
    for key, paper in PAPER.items():
        xs = [float(s[key]) for s in stats]
        print(f"  {key:24s} {spread(xs)}   paper {paper}   ratio {statistics.mean(xs) / paper:.2f}")
    print(f"  {'heuristic_time_s':24s} {spread([s['heuristic_time_s'] for s in stats])}")
    print(f"  {'whole process, wall':24s} {spread(walls)}")
    t = []
    for _ in range(5):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import asymov_ompl.planning"], check=True, cwd=ROOT)
        t.append(time.perf_counter() - t0)
    print(f"  {'start-up + imports':24s} {spread(t)}")
    t = []
    for _ in range(5):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "asymov_ompl.cli", "check", str(GHTP / "domain.pddl"),
                        str(GHTP / "problem.pddl"), str(GHTP / "scene-1.yaml")], check=True, cwd=ROOT,
                       capture_output=True)
        t.append(time.perf_counter() - t0)
    print(f"  {'asymov check (load+ground)':24s} {spread(t)}")


if __name__ == "__main__":
    main()
