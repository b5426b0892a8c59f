# fetch: a small mobile robot F brings two disks to a site by a fixed Panda arm P, which puts them away behind a low wall (README.md).
version: 2
workspace: {x: [-1.0, 3.0], y: [-1.5, 1.5]}
obstacles:
  - name: wall
    shape: {box: {size: [0.05, 3.0, 0.04]}}
    pose: {x: 0.3, y: 0.0, z: 0.0}
robots:
  - name: P
    arm:
      example-robot-data: panda
      base: {x: 0.0, y: 0.0, z: 0.0}
    start: {q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785], purposes: [initial]}
    timing: {speed: 1.0, action: 1.0}
  - name: F
    space: se2
    footprint:
      - box: {size: [0.3, 0.2, 0.15]}
    start: {x: 1.5, y: 0.0, yaw: 3.14159, purposes: [initial]}
objects:
  - name: D1
    shape: {cylinder: {radius: 0.02, height: 0.03}}
    initial: far-1-1
  - name: D2
    shape: {cylinder: {radius: 0.02, height: 0.03}}
    initial: far-2-1
stacks:
  - {name: far-1, at: [2.2, 0.6, 0.0], levels: 1, level_height: 0.03, purposes: [far-1]}
  - {name: far-2, at: [2.2, -0.6, 0.0], levels: 1, level_height: 0.03, purposes: [far-2]}
  - {name: handover, at: [0.5, 0.0, 0.0], levels: 1, level_height: 0.03, purposes: [handover]}
  - {name: shelf-1, at: [-0.45, 0.3, 0.0], levels: 1, level_height: 0.03, purposes: [shelf-1]}
  - {name: shelf-2, at: [-0.45, -0.3, 0.0], levels: 1, level_height: 0.03, purposes: [shelf-2]}
grasps:
  - robot: P
    objects: [D1, D2]
    top: {height: 0.015, samples: 4}
  - robot: F
    objects: [D1, D2]
    radial: {reach: 0.25, samples: 8}
roadmaps:
  transit: {milestones: 150, expand_milestones: 30, resolution: 0.02}
  transfer: {milestones: 150, expand_milestones: 30, resolution: 0.02}
planner: {precompute: true, expansion: false}
