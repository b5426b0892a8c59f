# arm-hanoi: GHTP-3 for a fixed Franka Panda arm (example-robot-data) on a table.
# Three stacks within reach, three disks that fit the open gripper (8 cm), top grasps at any
# rotation about the disks' axis. Dimensions and what changed from GHTP-3: README.md.
version: 2
workspace: {x: [-1.0, 1.0], y: [-1.0, 1.0]}
obstacles:
  - name: table
    shape: {box: {size: [1.2, 1.6, 0.05]}}
    pose: {x: 0.3, y: 0.0, z: -0.05}
robots:
  - name: R
    arm:
      example-robot-data: panda
      base: {x: 0.0, y: 0.0, z: 0.0}
    start: {q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785], purposes: [initial]}
    timing: {speed: 1.0, action: 1.0}
objects:
  - name: S
    shape: {cylinder: {radius: 0.012, height: 0.03}}
    initial: stack-1-3
  - name: M
    shape: {cylinder: {radius: 0.018, height: 0.03}}
    initial: stack-1-2
  - name: B
    shape: {cylinder: {radius: 0.025, height: 0.03}}
    initial: stack-1-1
stacks:
  - {name: stack-1, at: [0.45, -0.3, 0.015], levels: 3, level_height: 0.045, purposes: [stack-1], level_purposes: [h1, h2, h3]}
  - {name: stack-2, at: [0.55, 0.0, 0.015], levels: 3, level_height: 0.045, purposes: [stack-2], level_purposes: [h1, h2, h3]}
  - {name: stack-3, at: [0.45, 0.3, 0.015], levels: 3, level_height: 0.045, purposes: [stack-3], level_purposes: [h1, h2, h3]}
grasps:
  - robot: R
    objects: [S, M, B]
    top: {height: 0.015, samples: 4}
roadmaps:
  transit: {milestones: 150, expand_milestones: 30, resolution: 0.02}
  transfer: {milestones: 150, expand_milestones: 30, resolution: 0.02}
# The roadmaps are precomputed and connected in open space; an expansion would rebuild the
# cached graph in OMPL (every edge checked again, about 18 s in 7 joints): off.
planner: {precompute: true, expansion: false}
