# GHTP-3, instance (4): a "difficult" obstacle: beside a disk on stack-2 the big disk passes with
# 0.08 m to spare on each side, a tight manoeuvre the roadmaps rarely find; plans of 28 (through
# the gap) or 44 actions (around it) are both valid. Empty roadmaps, grown by the search.
# Dimensions are documented in domains/ghtp3/README.md.
version: 1
workspace: {x: [0.0, 12.0], y: [0.0, 8.0]}
obstacles:
  # two walls that leave a corridor 4.52 wide (y in [1.74, 6.26]) with stack-2 at its centre:
  # beside the medium disk (radius 0.3) on stack-2 the gap is 1.96 for the big disk's 1.8
  - name: wall-south
    pose: {x: 6.0, y: 0.87}
    shape: {box: {size: [0.8, 1.74, 1.0]}}
  - name: wall-north
    pose: {x: 6.0, y: 7.13}
    shape: {box: {size: [0.8, 1.74, 1.0]}}
robots:
  - name: R
    space: reeds-shepp
    turning_radius: 0.8
    footprint:
      - box: {size: [1.0, 0.6, 0.5], at: [0.3, 0.0]}
    start: {x: 4.0, y: 1.2, yaw: 0.0, purposes: [initial]}
objects:
  - name: S
    shape: {cylinder: {radius: 0.2, height: 0.15}}
    initial: stack-1-3
  - name: M
    shape: {cylinder: {radius: 0.3, height: 0.15}}
    initial: stack-1-2
  - name: B
    shape: {cylinder: {radius: 0.9, height: 0.15}}
    initial: stack-1-1
stacks:
  - name: stack-1
    at: [2.5, 4.0]
    levels: 3
    level_height: 0.15
    purposes: [stack-1]
    level_purposes: [h1, h2, h3]
  - name: stack-2
    at: [6.0, 4.0]
    levels: 3
    level_height: 0.15
    purposes: [stack-2]
    level_purposes: [h1, h2, h3]
  - name: stack-3
    at: [9.5, 4.0]
    levels: 3
    level_height: 0.15
    purposes: [stack-3]
    level_purposes: [h1, h2, h3]
grasps:
  - robot: R
    objects: [S, M, B]
    radial: {reach: 1.8, samples: 16}
roadmaps:
  transit: {milestones: 600}
  transfer: {milestones: 600}
planner: {precompute: false, expansion: true}
