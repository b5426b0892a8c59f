# GHTP-4 with two fork-lifts and the instance-(3) walls (domains/ghtp4/scene.yaml with R2 and its
# grasps as in domains/ghtp4-two/scene.yaml): empty roadmaps, grown by the search. A known hard
# case: no plan within 600 s on seeds 0 and 1 (2026-12-25; benchmarks/README.md, "Two fork-lifts:
# a goal crowded by the other robot calls for no expansion"). Problem: domains/ghtp4-two/problem.pddl.
version: 1
workspace:
  x:
  - 0.0
  - 12.0
  y:
  - 0.0
  - 8.0
obstacles:
- name: wall-south
  pose:
    x: 6.0
    y: 1.05
  shape:
    box:
      size:
      - 0.8
      - 2.1
      - 1.0
- name: wall-north
  pose:
    x: 6.0
    y: 6.95
  shape:
    box:
      size:
      - 0.8
      - 2.1
      - 1.0
robots:
- name: R
  space: reeds-shepp
  turning_radius: 0.8
  footprint:
  - box:
      size:
      - 1.0
      - 0.6
      - 0.5
      at:
      - 0.3
      - 0.0
  start:
    x: 4.0
    y: 1.2
    yaw: 0.0
    purposes:
    - initial
- name: R2
  space: reeds-shepp
  turning_radius: 0.8
  footprint:
  - box:
      size:
      - 1.0
      - 0.6
      - 0.5
      at:
      - 0.3
      - 0.0
  start:
    x: 9.5
    y: 1.2
    yaw: 3.14159265
    purposes:
    - initial
objects:
- name: S
  shape:
    cylinder:
      radius: 0.2
      height: 0.15
  initial: stack-1-4
- name: M
  shape:
    cylinder:
      radius: 0.3
      height: 0.15
  initial: stack-1-3
- name: L
  shape:
    cylinder:
      radius: 0.45
      height: 0.15
  initial: stack-1-2
- name: B
  shape:
    cylinder:
      radius: 0.9
      height: 0.15
  initial: stack-1-1
stacks:
- name: stack-1
  at:
  - 2.5
  - 4.0
  levels: 4
  level_height: 0.15
  purposes:
  - stack-1
  level_purposes:
  - h1
  - h2
  - h3
  - h4
- name: stack-2
  at:
  - 6.0
  - 4.0
  levels: 4
  level_height: 0.15
  purposes:
  - stack-2
  level_purposes:
  - h1
  - h2
  - h3
  - h4
- name: stack-3
  at:
  - 9.5
  - 4.0
  levels: 4
  level_height: 0.15
  purposes:
  - stack-3
  level_purposes:
  - h1
  - h2
  - h3
  - h4
grasps:
- robot: R
  objects:
  - S
  - M
  - L
  - B
  radial:
    reach: 1.8
    samples: 16
- robot: R2
  objects:
  - S
  - M
  - L
  - B
  radial:
    reach: 1.8
    samples: 16
roadmaps:
  transit:
    milestones: 600
  transfer:
    milestones: 600
planner:
  precompute: false
  expansion: true
