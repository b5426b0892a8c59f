# Numeric fluents (issue 13): GHTP-3 instance (1) with a battery, next to the plain instance.
#   asymov bench benchmarks/battery.yaml --runs 20 --jobs 1 --out results/
suite: battery
description: GHTP-3 instance (1) with a battery (unit cost per motion, then per metre of trajectory) and plain
runs: 20
time_limit_s: 60
kill_after_s: 120
instances:
  - id: plain
    name: GHTP-3 instance (1), no numbers (the classical reference)
    domain: ../domains/ghtp3/domain.pddl
    problem: ../domains/ghtp3/problem.pddl
    scene: ../domains/ghtp3/scene-1.yaml
    warmup: true
  - id: battery
    name: battery of 10 motions, RELOAD at a charger pose
    domain: ../domains/battery/domain.pddl
    problem: ../domains/battery/problem.pddl
    scene: ../domains/battery/scene.yaml
    warmup: true
  - id: battery-length
    name: battery of 60 m, each motion spends its trajectory's length
    domain: ../domains/battery-length/domain.pddl
    problem: ../domains/battery-length/problem.pddl
    scene: ../domains/battery/scene.yaml
