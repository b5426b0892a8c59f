# Several robots at once (issue 12): GHTP-3 (1) and GHTP-4 with two fork-lifts, and a relay across a wall.
#   asymov bench benchmarks/robots.yaml --runs 20 --jobs 1 --out results/
# Beside the Table 1 columns the table gives makespan/seq: the schedule's makespan over the same
# plan run one action at a time (docs/plan-format.md, "The schedule").
suite: robots
description: two fork-lifts; the schedule overlaps their work
runs: 20
time_limit_s: 60
kill_after_s: 120
instances:
  - id: ghtp3-two
    name: GHTP-3 instance (1) with a second fork-lift
    domain: ../domains/ghtp3/domain.pddl
    problem: ../domains/ghtp3-two/problem.pddl
    scene: ../domains/ghtp3-two/scene.yaml
    warmup: true
  - id: ghtp4-two
    name: GHTP-4 on the open floor with a second fork-lift (276,783 symbolic states)
    domain: ../domains/ghtp3/domain.pddl
    problem: ../domains/ghtp4-two/problem.pddl
    scene: ../domains/ghtp4-two/scene.yaml
    warmup: true
  - id: relay
    name: two fork-lifts, one on each side of a wall; the disks cross on a counter
    domain: ../domains/relay/domain.pddl
    problem: ../domains/relay/problem.pddl
    scene: ../domains/relay/scene.yaml
    warmup: true
