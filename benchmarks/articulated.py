"""Cost of the articulated body's checks and IK on the Panda, medians per call.

What an arm roadmap pays per sampled state: FK of the end-effector, self-collision, the full check
(self + a table scene of boxes and cylinders), with the URDF's meshes and with their convex hulls;
and what a grasp costs: IK per solution (random reachable targets, and a top-grasp family).

    python benchmarks/articulated.py --configs 2000 --targets 50
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from importlib.metadata import version

import coal
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from asymov_ompl.geometry import ik  # noqa: E402
from asymov_ompl.geometry.articulated import load_articulated  # noqa: E402


def scene() -> list[coal.CollisionObject]:
    """A table under the arm's base, two boxes and a bottle on it, a shelf board beside it."""
    def obj(geom, at):
        return coal.CollisionObject(geom, coal.Transform3s(np.eye(3), np.array(at, dtype=float)))
    return [obj(coal.Box(1.2, 1.2, 0.02), (0.3, 0.0, -0.011)),
            obj(coal.Box(0.1, 0.1, 0.1), (0.5, 0.3, 0.05)),
            obj(coal.Box(0.2, 0.1, 0.15), (0.45, -0.05, 0.075)),
            obj(coal.Cylinder(0.04, 0.3), (0.5, -0.3, 0.15)),
            obj(coal.Box(0.3, 0.8, 0.02), (0.0, 0.6, 0.5))]


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            return next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        return platform.processor() or platform.machine()


def median_us(fn, items) -> float:
    times = []
    for x in items:
        t = time.perf_counter_ns()
        fn(x)
        times.append(time.perf_counter_ns() - t)
    return statistics.median(times) / 1e3


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", type=int, default=2000, help="random configurations for the checks")
    ap.add_argument("--targets", type=int, default=50, help="random reachable targets for IK")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    print(f"machine: {platform.platform()}, {cpu_model()}, {os.cpu_count()} cpus, "
          f"python {platform.python_version()}; pin {version('pin')}, coal {version('coal')}, "
          f"example-robot-data {version('example-robot-data')}, numpy {np.__version__}")
    obstacles = scene()
    t = time.perf_counter()
    panda = load_articulated("panda")
    print(f"load panda: {(time.perf_counter() - t) * 1e3:.0f} ms, {panda.dim} joints, "
          f"{len(panda.self_pairs)} self pairs, {len(obstacles)} obstacles")
    t = time.perf_counter()
    hulls = load_articulated("panda", convex=True)
    print(f"load panda with convex hulls: {(time.perf_counter() - t) * 1e3:.0f} ms")
    Q = panda.random_configurations(np.random.default_rng(args.seed), args.configs)
    panda.collides(Q[0], obstacles), hulls.collides(Q[0], obstacles)  # builds the scene's geometry model once
    print(f"\nper configuration, median of {len(Q)} uniform random configurations (us):")
    rows = [("FK (ee_pose)", panda.ee_pose),
            ("self-collision (stop at first)", panda.self_collides),
            ("FK + full check, self + scene", lambda q: panda.collides(q, obstacles)),
            ("same, convex hulls", lambda q: hulls.collides(q, obstacles)),
            ("every colliding pair (collisions)", lambda q: panda.collisions(q, obstacles)),
            ("placed (fresh coal objects)", panda.placed)]
    for label, fn in rows:
        print(f"  {label:36s} {median_us(fn, Q):8.1f}")
    free = np.mean([not panda.collides(q, obstacles) for q in Q])
    agree = np.mean([panda.collides(q, obstacles) == hulls.collides(q, obstacles) for q in Q])
    print(f"  free share {free:.2f}; hull verdict = mesh verdict on {agree:.3f} of them")

    rng = np.random.default_rng(args.seed + 1)
    targets = [panda.ee_pose(q) for q in panda.random_configurations(rng, args.targets)]
    for label, make in [("exact pose", ik.Target),
                        ("top-grasp family (free yaw)", lambda T: ik.Target(T, axis=[0.0, 0.0, 1.0]))]:
        per, found, tried = [], 0, 0
        for T in targets:
            t = time.perf_counter_ns()
            sols = ik.solutions(panda, make(T), rng, n=4)
            per.append((time.perf_counter_ns() - t) / 1e3 / max(len(sols), 1))
            found += len(sols)
            tried += 1
        print(f"\nIK, {label}: {found} solutions for {tried} targets (n=4 each), "
              f"median {statistics.median(per) / 1e3:.2f} ms per solution")
        if label == "exact pose":
            one = median_us(lambda T: ik.solution(panda, T, rng), targets)
            print(f"  first solution only: median {one / 1e3:.2f} ms")
    far = np.eye(4)
    far[:3, 3] = (3.0, 0.0, 0.5)
    t = time.perf_counter()
    none = ik.solutions(panda, far, rng)
    print(f"  unreachable target (3 m away): {len(none)} solutions, {(time.perf_counter() - t) * 1e3:.0f} ms "
          f"for the default 30 attempts")
    free_ik = median_us(lambda T: ik.solution(panda, T, rng, valid=lambda q: not panda.collides(q, obstacles)),
                        targets)
    print(f"  collision-free first solution (valid=...): median {free_ik / 1e3:.2f} ms")


if __name__ == "__main__":
    main()
