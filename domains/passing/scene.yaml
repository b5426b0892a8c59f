# Passing: two fork-lifts and one door 1.4 m wide (x = 8). R2 carries D (radius 0.5) out of the
# doorway of R's room to stack-c beyond the door; R can then leave and park at the dock, but only
# if R2 does not stand in the door. Dimensions: domains/passing/README.md.
version: 1
workspace: {x: [0.0, 16.0], y: [0.0, 8.0]}
obstacles:
  - name: wall-low
    pose: {x: 8.0, y: 1.65}
    shape: {box: {size: [0.4, 3.3, 0.5]}}
  - name: wall-high
    pose: {x: 8.0, y: 6.35}
    shape: {box: {size: [0.4, 3.3, 0.5]}}
  - name: room-floor
    pose: {x: 1.6, y: 4.9}
    shape: {box: {size: [3.2, 0.2, 0.5]}}
  - name: room-low
    pose: {x: 3.1, y: 5.5}
    shape: {box: {size: [0.2, 1.0, 0.5]}}
  - name: room-high
    pose: {x: 3.1, y: 7.8}
    shape: {box: {size: [0.2, 0.4, 0.5]}}
robots:
  - name: R
    space: reeds-shepp
    turning_radius: 0.8
    footprint:
      - box: {size: [1.0, 0.6, 0.5], at: [0.3, 0.0]}
    start: {x: 1.2, y: 6.5, yaw: 0.0, purposes: [initial]}
  - name: R2
    space: reeds-shepp
    turning_radius: 0.8
    footprint:
      - box: {size: [1.0, 0.6, 0.5], at: [0.3, 0.0]}
    start: {x: 5.0, y: 1.5, yaw: 0.0}
objects:
  - name: D
    shape: {cylinder: {radius: 0.5, height: 0.15}}
    initial: stack-a-1
stacks:
  - name: stack-a
    at: [3.1, 6.8]
    levels: 1
    level_height: 0.15
    purposes: [stack-a]
    level_purposes: [h1]
  - name: stack-c
    at: [9.8, 4.0]
    levels: 1
    level_height: 0.15
    purposes: [stack-c]
    level_purposes: [h1]
poses:
  - name: dock
    robot: R
    x: 13.0
    y: 2.0
    yaw: 0.0
    purposes: [dock]
grasps:
  - robot: R2
    objects: [D]
    radial: {reach: 1.8, samples: 16}
roadmaps:
  transit: {milestones: 600}
  transfer: {milestones: 600}
planner: {precompute: true, expansion: true}
