"""Two versions of the planner on the same runs, alternated: A then B on one (instance, seed),
B then A on the next, one process at a time. This machine's speed drifts by 1.5x between hours
and by 10-20 % within one bench, so a bench of each version one after the other can show a
change that is only the hour; pairs run seconds apart see the same machine.

Each version is a source tree (a checkout or `git archive REV | tar -x -C DIR`), run as
`python -m asymov_ompl.cli plan` with that tree as the working directory, so its own package is
the one imported. The instances and seeds come from a bench suite (benchmarks/*.yaml); roadmaps
are cached in one directory shared by both versions (as a bench's warm-up would build them).

    python benchmarks/paired.py /tmp/new /tmp/old --suite benchmarks/scale.yaml --seeds 5
    python benchmarks/paired.py /tmp/new /tmp/old --suite benchmarks/ghtp3.yaml --only 3,4 --seeds 10

Prints per run the search CPU, task-planner and collision time and steps of both, and per
instance the median of the ratios A / B. With `--whole`, the whole process instead: the runs
post-process and validate as `asymov plan` does, each (instance, seed) is run once first so both
find its roadmaps cached, and the medians are of the run's total time and of each of its phases
(stats.phases_s: inputs, roadmaps, search, post-processing, ...).

    python benchmarks/paired.py /tmp/new /tmp/old --suite benchmarks/scale.yaml --only ghtp5-open --seeds 6 --whole
"""
from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

STATS = ("cpu_time_s", "task_planner_time_s", "collision_time_s", "steps")


def instances(suite: Path) -> list[dict]:
    """The suite's instances with their files resolved (as `asymov bench` reads them)."""
    doc = yaml.safe_load(suite.read_text())
    out = []
    for inst in doc["instances"]:
        files = {k: (suite.parent / inst.get(k, doc.get(k))).resolve() for k in ("domain", "problem", "scene")}
        out.append({"id": str(inst["id"]), **files, "time_limit": inst.get("time_limit_s", doc.get("time_limit_s", 300))})
    return out


def run(tree: Path, inst: dict, seed: int, cache: Path, out: Path, whole: bool = False) -> dict | None:
    cmd = [sys.executable, "-m", "asymov_ompl.cli", "plan", str(inst["domain"]), str(inst["problem"]),
           str(inst["scene"]), "--seed", str(seed), "--time-limit", str(inst["time_limit"]),
           "--roadmap-cache", str(cache), "--json", str(out), "--quiet"] + ([] if whole else ["--no-postprocess"])
    r = subprocess.run(cmd, cwd=tree, capture_output=True, text=True)
    if r.returncode != 0 or not out.exists():
        print(f"  {tree}: exit {r.returncode}: {r.stderr.strip().splitlines()[-1:] or ''}")
        return None
    return json.loads(out.read_text())["stats"]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a", type=Path, help="source tree A (e.g. the change)")
    ap.add_argument("b", type=Path, help="source tree B (e.g. main before it)")
    ap.add_argument("--suite", type=Path, required=True, help="a bench suite YAML (its instances)")
    ap.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 (default 5)")
    ap.add_argument("--only", default="", help="comma-separated instance ids (default: all)")
    ap.add_argument("--cache", type=Path, default=None, help="roadmap cache shared by both (default: a temporary one)")
    ap.add_argument("--whole", action="store_true",
                    help="the whole process (post-processing and validation included) per phase, roadmaps cached first")
    args = ap.parse_args()
    for tree in (args.a, args.b):
        if not (tree / "asymov_ompl" / "cli").is_dir():
            ap.error(f"{tree}: not a source tree of asymov-ompl (no asymov_ompl/cli)")
    chosen = [i for i in instances(args.suite) if not args.only or i["id"] in args.only.split(",")]
    if not chosen:
        ap.error(f"--only {args.only}: no such instance in {args.suite}")
    ratios: dict[str, list[float]] = {}
    phases: dict[str, dict[str, list[float]]] = {}  # --whole: instance -> phase -> ratios A / B
    with tempfile.TemporaryDirectory() as tmp:
        cache = args.cache or Path(tmp) / "roadmaps"
        for seed in range(args.seeds):
            for inst in chosen:
                if args.whole:  # the roadmaps of this seed built (and cached) outside the pair
                    run(args.a, inst, seed, cache, Path(tmp) / "warm.json", True)
                order = [("A", args.a), ("B", args.b)] if seed % 2 == 0 else [("B", args.b), ("A", args.a)]
                got = {tag: run(tree, inst, seed, cache, Path(tmp) / f"{tag}.json", args.whole) for tag, tree in order}
                if got["A"] is None or got["B"] is None:
                    continue
                if args.whole:
                    a, b = ({"total": st["total_time_s"], **st["phases_s"]} for st in (got["A"], got["B"]))
                    print(f"{inst['id']:16s} seed {seed}: A {a['total']:.3f} s  B {b['total']:.3f} s  "
                          + "  ".join(f"{k} {a[k]:.3f}/{b[k]:.3f}" for k in a if k != "total" and b.get(k)), flush=True)
                    for k in a:
                        if b.get(k):
                            phases.setdefault(inst["id"], {}).setdefault(k, []).append(a[k] / b[k])
                    continue
                a, b = ([st.get(k) or 0 for k in STATS] for st in (got["A"], got["B"]))
                print(f"{inst['id']:16s} seed {seed}: A {a[0]:.3f} s (tp {a[1]:.3f}, collision {a[2]:.3f}, {a[3]} steps)"
                      f"  B {b[0]:.3f} s (tp {b[1]:.3f}, collision {b[2]:.3f}, {b[3]} steps)  A/B {a[0] / b[0]:.2f}",
                      flush=True)
                ratios.setdefault(inst["id"], []).append(a[0] / b[0])
    for name, r in ratios.items():
        print(f"{name}: median A/B of search CPU {statistics.median(r):.3f} over {len(r)} seeds")
    for name, per in phases.items():
        print(f"{name}: median A/B over {len(per['total'])} seeds: "
              + ", ".join(f"{k} {statistics.median(r):.3f}" for k, r in per.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
