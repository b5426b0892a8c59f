# Arms (issue 11): GHTP-3 for a fixed Franka Panda (domains/arm-hanoi).
#   asymov bench benchmarks/arm-hanoi.yaml --runs 20 --jobs 1 --out results/arm-hanoi
# A cold run builds the four joint-space roadmaps (transit, and one transfer per disk) and the
# top grasps' inverse kinematics; with `warmup` the roadmaps of each seed are built once and the
# measured run loads them from the cache, so "CPU time" is the search's (docs/bench.md).
suite: arm-hanoi
description: GHTP-3 for a Panda arm; 28 actions at best
runs: 20
time_limit_s: 300
kill_after_s: 600
instances:
  - id: arm-hanoi
    name: three disks, three stacks on a table, a Panda arm (top grasps)
    domain: ../domains/arm-hanoi/domain.pddl
    problem: ../domains/arm-hanoi/problem.pddl
    scene: ../domains/arm-hanoi/scene.yaml
    warmup: true
