"""Input loading and grounding time per shipped domain, in process.

`load_task(domain, problem, load_scene(scene))` is what `asymov plan` does before any roadmap or
search; grounding (symbolic/grounding.py) is most of it. For each domain this times, in one
process, the whole `load_task` (the scene is loaded once, outside the timing) and `ground` alone on
the same lifted task, and prints the medians over `--runs` runs, the number of ground actions, and
a digest of them (sha256 of the sorted texts: equal digests, equal grounding).

    python benchmarks/grounding.py --runs 7
    python benchmarks/grounding.py --profile ghtp3-3     # cProfile of load_task, top 25 by own time
"""
from __future__ import annotations

import argparse
import cProfile
import gc
import hashlib
import pstats
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from asymov_ompl.scene.loader import load_scene  # noqa: E402
from asymov_ompl.symbolic.grounding import ground  # noqa: E402
from asymov_ompl.symbolic.task import load_task  # noqa: E402
from asymov_ompl.symbolic.vocabulary import GEOMETRIC_FUNCTIONS  # noqa: E402

D = ROOT / "domains"
GHTP = D / "ghtp3" / "domain.pddl"
# name -> (domain, problem, scene)
CASES = {
    "ghtp3-1": (GHTP, D / "ghtp3/problem.pddl", D / "ghtp3/scene-1.yaml"),
    "ghtp3-3": (GHTP, D / "ghtp3/problem.pddl", D / "ghtp3/scene-3.yaml"),
    "ghtp4": (GHTP, D / "ghtp4/problem.pddl", D / "ghtp4/scene.yaml"),
    "ghtp3-two": (GHTP, D / "ghtp3-two/problem.pddl", D / "ghtp3-two/scene.yaml"),
    "relay": (D / "relay/domain.pddl", D / "relay/problem.pddl", D / "relay/scene.yaml"),
    "battery": (D / "battery/domain.pddl", D / "battery/problem.pddl", D / "battery/scene.yaml"),
    "battery-length": (D / "battery-length/domain.pddl", D / "battery-length/problem.pddl", D / "battery/scene.yaml"),
    "passing": (D / "doorway/domain.pddl", D / "passing/problem.pddl", D / "passing/scene.yaml"),
}


def digest(actions) -> str:
    """sha256 of the ground actions' full texts (name, arguments, every part), sorted."""
    lines = sorted(repr((a.name, a.args, sorted(a.pre), sorted(a.pre_neg), sorted(a.add), sorted(a.delete),
                         a.num_pre, a.num_eff, a.geometric)) for a in actions)
    return hashlib.sha256("\n".join(lines).encode()).hexdigest()


def timed(f) -> float:
    gc.collect()
    t0 = time.perf_counter()
    f()
    return time.perf_counter() - t0


def measure(name: str, runs: int) -> dict:
    domain, problem, scene_file = CASES[name]
    scene = load_scene(scene_file)
    task = load_task(domain, problem, scene)
    init = set(task.init.atoms) | set(task.static)
    measured = frozenset(f for f in GEOMETRIC_FUNCTIONS if f in task.lifted.functions)  # as load_task
    loads = [timed(lambda: load_task(domain, problem, scene)) for _ in range(runs)]
    grounds = [timed(lambda: ground(task.lifted, init, measured)) for _ in range(runs)]
    return {"name": name, "actions": len(task.actions), "load_ms": 1e3 * statistics.median(loads),
            "ground_ms": 1e3 * statistics.median(grounds), "digest": digest(task.actions)[:16]}


def profile(name: str) -> None:
    domain, problem, scene_file = CASES[name]
    scene = load_scene(scene_file)
    load_task(domain, problem, scene)
    p = cProfile.Profile()
    p.runcall(load_task, domain, problem, scene)
    pstats.Stats(p).sort_stats("tottime").print_stats(25)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--only", nargs="*", choices=sorted(CASES), help="these domains only")
    ap.add_argument("--profile", choices=sorted(CASES), help="profile load_task on this domain instead")
    args = ap.parse_args()
    if args.profile:
        return profile(args.profile)
    print(f"{'domain':15s} {'actions':>8s} {'load_task ms':>13s} {'ground ms':>10s}  digest (sha256, 16)")
    for name in args.only or CASES:
        r = measure(name, args.runs)
        print(f"{r['name']:15s} {r['actions']:8d} {r['load_ms']:13.1f} {r['ground_ms']:10.1f}  {r['digest']}",
              flush=True)


if __name__ == "__main__":
    main()
