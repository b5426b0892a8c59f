# An arm beside a mobile base: a small robot brings two disks to a Panda, which shelves them (domains/fetch).
#   asymov bench benchmarks/fetch.yaml --runs 10 --jobs 2 --out results/fetch
# With `warmup` each seed's roadmaps (the base's SE(2) ones, the arm's joint-space ones) and the
# arm's grasps are built once; the measured run loads them: "CPU time" is the search's.
suite: fetch
description: a mobile robot and a Panda arm relay two disks
runs: 10
time_limit_s: 300
kill_after_s: 600
instances:
  - id: fetch
    name: two disks, five sites, a mobile robot and a Panda behind a low wall
    domain: ../domains/relay/domain.pddl
    problem: ../domains/fetch/problem.pddl
    scene: ../domains/fetch/scene.yaml
    warmup: true
