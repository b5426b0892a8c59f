# GHTP-3 instance (3) with two fork-lifts: instance (3)'s walls and R's start, R2 below stack-3
# facing it; both grasp every disk. Empty roadmaps, grown by the search (as instance (3)).
# Dimensions: domains/ghtp3-two/README.md (the rest as domains/ghtp3/README.md).
version: 1
workspace: {x: [0.0, 12.0], y: [0.0, 8.0]}
obstacles:
  # instance (3)'s walls: a corridor 3.8 wide (y in [2.1, 5.9]) with stack-2 at its centre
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
  - name: R2
    space: reeds-shepp
    turning_radius: 0.8
    footprint:
      - box: {size: [1.0, 0.6, 0.5], at: [0.3, 0.0]}
    start: {x: 9.5, y: 1.2, yaw: 3.14159265, purposes: [initial]}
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
  - robot: R2
    objects: [S, M, B]
    radial: {reach: 1.8, samples: 16}
roadmaps:
  transit: {milestones: 600}
  transfer: {milestones: 600}
planner: {precompute: false, expansion: true}
