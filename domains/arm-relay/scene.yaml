# arm-relay: two fixed Franka Panda arms (example-robot-data) hand two disks over a counter.
# A stands at y = -0.55 and reaches the south sites, B at y = +0.55 the north ones; the counter
# between them is the only site both reach, and where their arms meet. Dimensions: README.md.
version: 2
workspace: {x: [-1.2, 1.2], y: [-1.2, 1.2]}
obstacles:
  - name: table
    shape: {box: {size: [1.6, 2.2, 0.05]}}
    pose: {x: 0.0, y: 0.0, z: -0.05}
robots:
  - name: A
    arm:
      example-robot-data: panda
      base: {x: 0.0, y: -0.55, z: 0.0, yaw: 1.5707963}
    start: {q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785], purposes: [initial]}
    timing: {speed: 1.0, action: 1.0}
  - name: B
    arm:
      example-robot-data: panda
      base: {x: 0.0, y: 0.55, z: 0.0, yaw: -1.5707963}
    start: {q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785], purposes: [initial]}
    timing: {speed: 1.0, action: 1.0}
objects:
  - name: D1
    shape: {cylinder: {radius: 0.02, height: 0.03}}
    initial: stack-s1-1
  - name: D2
    shape: {cylinder: {radius: 0.02, height: 0.03}}
    initial: stack-s2-1
stacks:
  - {name: stack-s1, at: [0.4, -0.8, 0.015], levels: 1, level_height: 0.03, purposes: [stack-s1]}
  - {name: stack-s2, at: [-0.4, -0.8, 0.015], levels: 1, level_height: 0.03, purposes: [stack-s2]}
  - {name: counter, at: [0.0, 0.0, 0.015], levels: 1, level_height: 0.03, purposes: [counter]}
  - {name: stack-n1, at: [0.4, 0.8, 0.015], levels: 1, level_height: 0.03, purposes: [stack-n1]}
  - {name: stack-n2, at: [-0.4, 0.8, 0.015], levels: 1, level_height: 0.03, purposes: [stack-n2]}
grasps:
  - robot: A
    objects: [D1, D2]
    top: {height: 0.015, samples: 4}
  - robot: B
    objects: [D1, D2]
    top: {height: 0.015, samples: 4}
roadmaps:
  transit: {milestones: 150, expand_milestones: 30, resolution: 0.02}
  transfer: {milestones: 150, expand_milestones: 30, resolution: 0.02}
planner: {precompute: true, expansion: false}
