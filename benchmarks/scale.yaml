# The scale suite (issue 14, part 6): GHTP with 3, 4 and 5 disks, on the open floor (instance (1)
# style: precomputed roadmaps, no expansion) and with the instance-(3) walls around stack-2
# (empty roadmaps grown by the search), and a door blocked by a movable disk.
#   asymov bench benchmarks/scale.yaml --runs 5 --jobs 1 --out results/scale
# Shortest plans (actions): 28 / 60 / 124 on the open floor (7 / 15 / 31 Hanoi moves), 44 / 108 /
# 188 with the walls (11 / 27 / 47 moves; domains/ghtp5-obstacle/README.md), 6 for door-block.
# Targets (issue 14): on the open floor, search CPU from 3 to 5 disks grows no faster than the
# moves (x4.4 from 7 to 31); door-block <= 2 s.
suite: scale
description: GHTP-3/4/5 open and with the instance-(3) obstacle, and a door blocked by a disk
runs: 5
time_limit_s: 300         # the planner's search limit (--time-limit); per instance below
kill_after_s: 400
tolerances:
  success_rate_drop: 5
  median_time_factor: 1.5
  median_plan_length_increase: 0.10
domain: ../domains/ghtp3/domain.pddl
instances:
  - id: ghtp3-open
    name: GHTP-3 instance (1), no obstacle, precomputed roadmaps, expansion off (7 moves)
    problem: ../domains/ghtp3/problem.pddl
    scene: ../domains/ghtp3/scene-1.yaml
    warmup: true
    time_limit_s: 60
    kill_after_s: 120
  - id: ghtp3-obstacle
    name: GHTP-3 instance (3), the walls around stack-2, empty roadmaps (11 moves)
    problem: ../domains/ghtp3/problem.pddl
    scene: ../domains/ghtp3/scene-3.yaml
    time_limit_s: 60
    kill_after_s: 120
  - id: ghtp4-open
    name: GHTP-4, no obstacle, precomputed roadmaps, expansion off (15 moves)
    problem: ../domains/ghtp4/problem.pddl
    scene: ../domains/ghtp4-open/scene.yaml
    warmup: true
    time_limit_s: 120
    kill_after_s: 200
  - id: ghtp4-obstacle
    name: GHTP-4, the instance-(3) walls, empty roadmaps (27 moves with its L)
    problem: ../domains/ghtp4/problem.pddl
    scene: ../domains/ghtp4/scene.yaml
  - id: ghtp5-open
    name: GHTP-5, no obstacle, precomputed roadmaps, expansion off (31 moves)
    problem: ../domains/ghtp5/problem.pddl
    scene: ../domains/ghtp5/scene.yaml
    warmup: true
  - id: ghtp5-obstacle
    name: GHTP-5, the instance-(3) walls, empty roadmaps (47 moves)
    problem: ../domains/ghtp5/problem.pddl
    scene: ../domains/ghtp5-obstacle/scene.yaml
    time_limit_s: 900
    kill_after_s: 1000
  - id: door-block
    name: a disk in the only door; the robot must move it, then park beyond (6 actions)
    domain: ../domains/doorway/domain.pddl
    problem: ../domains/door-block/problem.pddl
    scene: ../domains/door-block/scene.yaml
    warmup: true
    time_limit_s: 120
    kill_after_s: 200
