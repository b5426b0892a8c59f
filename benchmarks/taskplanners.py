"""The task-planner backends side by side on GHTP-3 instances (1)-(4) and GHTP-4: cost per call,
calls per run, their share of the search's CPU, and what the search then returns.

Each (backend, instance, seed) is one `run_plan` in a process of its own (OMPL's seed can be set
once per process), on roadmaps cached per seed (the first configuration builds them, the others
load the same ones), so the configurations see the same geometry and differ only in their
heuristic.

    python benchmarks/taskplanners.py --seeds 10 --configs kairos:novelty,kairos:ff,fast-downward
    python benchmarks/taskplanners.py --seeds 3 --instances ghtp4,two-3 --time-limit 300
"""
from __future__ import annotations

import argparse
import json
import platform
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from asymov_ompl.planning import PlanOptions, run_plan
from asymov_ompl.symbolic.taskplanners import RUN_OPTIONS

ROOT = Path(__file__).resolve().parent.parent
GHTP = ROOT / "domains" / "ghtp3"


def instance_files(inst: str) -> tuple[Path, Path, Path]:
    """'1'..'4': GHTP-3 scene-N; 'ghtp4': domains/ghtp4 (GHTP-3's domain); 'two-3': two fork-lifts
    on instance (3) (domains/ghtp3-two/scene-3.yaml)."""
    if inst == "ghtp4":
        return GHTP / "domain.pddl", ROOT / "domains" / "ghtp4" / "problem.pddl", ROOT / "domains" / "ghtp4" / "scene.yaml"
    if inst == "two-3":
        two = ROOT / "domains" / "ghtp3-two"
        return GHTP / "domain.pddl", two / "problem.pddl", two / "scene-3.yaml"
    return GHTP / "domain.pddl", GHTP / "problem.pddl", GHTP / f"scene-{inst}.yaml"


def config_options(config: str) -> tuple[str, dict]:
    """'kairos:ff' -> ('kairos', {'search': 'ff'}); 'fast-downward' -> its run options."""
    name, _, search = config.partition(":")
    return name, ({"search": search} if search else dict(RUN_OPTIONS.get(name, {})))


def one_run(inst: str, config: str, seed: int, cache: str, limit: float) -> tuple[bool, dict]:
    """One run in a fresh process; (solved, stats)."""
    r = subprocess.run([sys.executable, __file__, "--one", json.dumps([inst, config, seed, cache, limit])],
                       capture_output=True, text=True, check=True)
    solved, stats = json.loads(r.stdout.strip().splitlines()[-1])
    return solved, stats


def _one(spec: str) -> None:
    inst, config, seed, cache, limit = json.loads(spec)
    name, options = config_options(config)
    run = run_plan(*instance_files(inst),
                   PlanOptions(seed=seed, task_planner=name, task_planner_options=options, time_limit_s=limit,
                               roadmap_cache=cache, postprocess=False, validate=False))
    print(json.dumps([run.solved, run.document["stats"]]))


def med(xs):
    return statistics.median(xs) if xs else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--instances", default="1,2,3,4")
    ap.add_argument("--configs", default="kairos:novelty,fast-downward")
    ap.add_argument("--cache", default=None, help="roadmap cache folder (default: a temporary one)")
    ap.add_argument("--time-limit", type=float, default=60.0, help="per run, seconds")
    ap.add_argument("--one", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        return _one(args.one)
    print(f"# {platform.machine()}, {platform.python_version()}, seeds 0-{args.seeds - 1}")
    print(f"{'config':22} {'inst':>5} {'solved':>7} {'length':>8} {'steps':>6} {'calls':>6} "
          f"{'ms/call':>8} {'tp CPU share':>12} {'search CPU':>10} {'tp s/run':>8}")
    with tempfile.TemporaryDirectory() as td:
        cache = args.cache or td
        for inst in args.instances.split(","):
            for config in args.configs.split(","):
                rows = [one_run(inst, config, seed, cache, args.time_limit) for seed in range(args.seeds)]
                st = [s for _, s in rows]
                per_call = [1000 * s["task_planner_time_s"] / s["heuristic_calls"] for s in st if s["heuristic_calls"]]
                share = [s["heuristic_cpu_s"] / s["cpu_time_s"] for s in st if s["cpu_time_s"] > 0]
                lengths = sorted({s["plan_length"] for ok, s in rows if ok})
                print(f"{config:22} {inst:>5} {sum(ok for ok, _ in rows):>3}/{len(rows):<3} "
                      f"{'/'.join(map(str, lengths)):>8} {med([s['steps'] for s in st]):>6.1f} "
                      f"{med([s['heuristic_calls'] for s in st]):>6.1f} {med(per_call):>8.1f} "
                      f"{100 * med(share):>11.0f}% {med([s['cpu_time_s'] for s in st]):>10.3f} "
                      f"{med([s['task_planner_time_s'] for s in st]):>8.2f}", flush=True)


if __name__ == "__main__":
    main()
