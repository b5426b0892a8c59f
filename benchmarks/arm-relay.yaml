# Several arms: two Franka Pandas hand two disks over a counter (domains/arm-relay).
#   asymov bench benchmarks/arm-relay.yaml --runs 10 --jobs 1 --out results/arm-relay
# With `warmup` each seed's joint-space roadmaps (two arms: a transit and two transfers each) are
# built once, and the measured run loads them: "CPU time" is the search's (docs/bench.md).
suite: arm-relay
description: two Panda arms relay two disks over a counter
runs: 10
time_limit_s: 300
kill_after_s: 600
instances:
  - id: arm-relay
    name: two disks, five sites, two Panda arms facing each other (top grasps)
    domain: ../domains/relay/domain.pddl
    problem: ../domains/arm-relay/problem.pddl
    scene: ../domains/arm-relay/scene.yaml
    warmup: true
