# A small suite for CI (about a minute on 2 cores with --jobs 2): GHTP-3 instance (1), 10 seeds.
#   asymov bench benchmarks/ci.yaml --jobs 2 --out results/ci --check benchmarks/ci-baseline.json
# Refresh the baseline after an intended change: run without --check, copy results/ci/summary.json.
# CI runs on whichever machine submits, and machines differ 2x and more in speed: CPU times are
# reported, not judged (median_time_factor: null). What is judged does not depend on speed:
# success, plan length, and the steps and connectivities of these fixed seeds.
suite: ci
description: GHTP-3 instance (1) over a few seeds, guarded against benchmarks/ci-baseline.json
paper:
  source: Cambon, Gravot, Alami, ECAI 2004, Table 1 (means of 50 runs)
  machine: 3.2 GHz Pentium 4 HT
runs: 10
time_limit_s: 60
kill_after_s: 90
tolerances:
  success_rate_drop: 5
  median_time_factor: null          # not judged: see above
  median_plan_length_increase: 0.10
  median_steps_factor: 1.25
  median_connectivities_factor: 1.25
instances:
  - id: 1
    name: no obstacle, precomputed roadmaps, expansion off
    domain: ../domains/ghtp3/domain.pddl
    problem: ../domains/ghtp3/problem.pddl
    scene: ../domains/ghtp3/scene-1.yaml
    warmup: true
    paper: {cpu_time_s: 0.266, steps: 38.5, connectivities_explored: 17.5, plan_length: 28}
