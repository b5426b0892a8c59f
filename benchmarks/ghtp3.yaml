# GHTP-3, the paper's Table 1 (Cambon, Gravot, Alami, ECAI 2004, section 5): docs/bench.md.
#   asymov bench benchmarks/ghtp3.yaml --runs 50 --jobs 2 --out results/
suite: ghtp3
description: Geometric Hanoi Tower, 3 disks, one fork-lift; the four instances of Table 1
paper:
  source: Cambon, Gravot, Alami, ECAI 2004, Table 1 (means of 50 runs)
  machine: 3.2 GHz Pentium 4 HT
  runs: 50
runs: 50
time_limit_s: 60          # the planner's search limit (--time-limit)
kill_after_s: 90          # a run's process is killed past this wall-clock time
tolerances:               # for --check BASELINE.json
  success_rate_drop: 5              # percentage points
  median_time_factor: 1.5           # median search CPU time at most baseline x 1.5
  median_plan_length_increase: 0.10 # median plan length at most baseline + 10%
domain: ../domains/ghtp3/domain.pddl
problem: ../domains/ghtp3/problem.pddl
instances:
  - id: 1
    name: no obstacle, precomputed roadmaps, expansion off
    scene: ../domains/ghtp3/scene-1.yaml
    warmup: true            # the first run of a seed builds its roadmaps into the cache
    paper: {cpu_time_s: 0.266, steps: 38.5, connectivities_explored: 17.5, plan_length: 28}
  - id: 2
    name: no obstacle, empty roadmaps
    scene: ../domains/ghtp3/scene-2.yaml
    paper: {cpu_time_s: 9.97, steps: 63.7, connectivities_explored: 25.4, plan_length: 28.8}
  - id: 3
    name: obstacle, the big disk cannot pass stack-2 while it holds a disk
    scene: ../domains/ghtp3/scene-3.yaml
    paper: {cpu_time_s: 271.6, steps: 243.8, connectivities_explored: 71.2, plan_length: 44}
  - id: 4
    name: difficult obstacle, the carry is possible only by a tight manoeuvre
    scene: ../domains/ghtp3/scene-4.yaml
    paper: {cpu_time_s: 298.9, steps: 213.6, connectivities_explored: 62.8, plan_length: 40.16}
