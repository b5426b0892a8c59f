# The doorway problem (domains/doorway): re-instantiation is needed in every run.
#   asymov bench benchmarks/doorway.yaml --runs 20 --jobs 2 --out results/doorway
suite: doorway
description: a disk put in a doorway the robot must then pass (needs re-instantiation, paper 4.2)
runs: 20
time_limit_s: 60
kill_after_s: 90
tolerances:
  success_rate_drop: 5
  median_time_factor: 1.5
  median_plan_length_increase: 0.10
domain: ../domains/doorway/domain.pddl
problem: ../domains/doorway/problem.pddl
instances:
  - id: 1
    name: doorway, precomputed roadmaps, expansion on
    scene: ../domains/doorway/scene.yaml
    warmup: true
