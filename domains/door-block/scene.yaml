# Door-block: a wall at x = 8 with one door 2.2 wide (y in [2.9, 5.1]); the disk D (radius 0.8)
# stands in it (stack-door), leaving 0.3 a side, too little for the robot (0.6 wide). The robot
# starts on the near side (x < 7.8) and must park at the dock on the far side (x > 8.2): it has to
# take D out of the door onto stack-aside first. Dimensions: domains/door-block/README.md.
version: 1
workspace: {x: [0.0, 16.0], y: [0.0, 8.0]}
obstacles:
  - name: wall-low
    pose: {x: 8.0, y: 1.45}
    shape: {box: {size: [0.4, 2.9, 0.5]}}
  - name: wall-high
    pose: {x: 8.0, y: 6.55}
    shape: {box: {size: [0.4, 2.9, 0.5]}}
robots:
  - name: R
    space: reeds-shepp
    turning_radius: 0.8
    footprint:
      - box: {size: [1.0, 0.6, 0.5], at: [0.3, 0.0]}
    start: {x: 2.0, y: 1.5, yaw: 0.0, purposes: [initial]}
objects:
  - name: D
    shape: {cylinder: {radius: 0.8, height: 0.15}}
    initial: stack-door-1
stacks:
  - name: stack-door
    at: [8.0, 4.0]
    levels: 1
    level_height: 0.15
    purposes: [stack-door]
    level_purposes: [h1]
  - name: stack-aside
    at: [3.5, 6.0]
    levels: 1
    level_height: 0.15
    purposes: [stack-aside]
    level_purposes: [h1]
poses:
  - name: dock
    robot: R
    x: 13.0
    y: 4.0
    yaw: 0.0
    purposes: [dock]
grasps:
  - robot: R
    objects: [D]
    radial: {reach: 1.8, samples: 16}
roadmaps:
  transit: {milestones: 600}
  transfer: {milestones: 600}
planner: {precompute: true, expansion: true}
