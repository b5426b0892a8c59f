# GHTP-5 with the instance-(3) obstacle: five disks (S, M, L, X, B) from stack-1 to stack-3; the
# walls leave a corridor 3.8 wide (y in [2.1, 5.9]) with stack-2 at its centre. Empty roadmaps,
# grown by the search (instance-(3) style). Problem: domains/ghtp5/problem.pddl.
# Dimensions: domains/ghtp5-obstacle/README.md.
version: 1
workspace: {x: [0.0, 12.0], y: [0.0, 8.0]}
obstacles:
  # the obstacle in the middle (GHTP-3 instance (3)): two walls that leave a corridor 3.8 wide
  # (y in [2.1, 5.9]) with stack-2 at its centre; beside a disk on stack-2 the big disk
  # (diameter 1.8) cannot pass
  - name: wall-south
    pose: {x: 6.0, y: 1.05}
    shape: {box: {size: [0.8, 2.1, 1.0]}}
  - name: wall-north
    pose: {x: 6.0, y: 6.95}
    shape: {box: {size: [0.8, 2.1, 1.0]}}
robots:
  - name: R
    space: reeds-shepp
    turning_radius: 0.8
    footprint:
      - box: {size: [1.0, 0.6, 0.5], at: [0.3, 0.0]}
    start: {x: 4.0, y: 1.2, yaw: 0.0, purposes: [initial]}
objects:
  - name: S
    shape: {cylinder: {radius: 0.15, height: 0.15}}
    initial: stack-1-5
  - name: M
    shape: {cylinder: {radius: 0.2, height: 0.15}}
    initial: stack-1-4
  - name: L
    shape: {cylinder: {radius: 0.25, height: 0.15}}
    initial: stack-1-3
  - name: X
    shape: {cylinder: {radius: 0.3, height: 0.15}}
    initial: stack-1-2
  - name: B
    shape: {cylinder: {radius: 0.9, height: 0.15}}
    initial: stack-1-1
stacks:
  - name: stack-1
    at: [2.5, 4.0]
    levels: 5
    level_height: 0.15
    purposes: [stack-1]
    level_purposes: [h1, h2, h3, h4, h5]
  - name: stack-2
    at: [6.0, 4.0]
    levels: 5
    level_height: 0.15
    purposes: [stack-2]
    level_purposes: [h1, h2, h3, h4, h5]
  - name: stack-3
    at: [9.5, 4.0]
    levels: 5
    level_height: 0.15
    purposes: [stack-3]
    level_purposes: [h1, h2, h3, h4, h5]
grasps:
  - robot: R
    objects: [S, M, L, X, B]
    radial: {reach: 1.8, samples: 16}
roadmaps:
  transit: {milestones: 600}
  transfer: {milestones: 600}
planner: {precompute: false, expansion: true}
