# Relay: two fork-lifts, each shut in its half of the workspace by a wall at x = 8 (0.1 thick)
# with a gap 0.5 wide, narrower than either body (0.6). The counter, a site of one level in the
# gap, is within reach of both. D1 and D2 go from the west stacks (R1's half) to the east stacks
# (R2's half): R1 brings each to the counter, R2 takes it on. Any disk may rest on any site.
# Dimensions and why no single robot can do it: domains/relay/README.md.
version: 1
workspace: {x: [0.0, 16.0], y: [0.0, 6.0]}
obstacles:
  - name: wall-low
    pose: {x: 8.0, y: 1.375}
    shape: {box: {size: [0.1, 2.75, 0.5]}}
  - name: wall-high
    pose: {x: 8.0, y: 4.625}
    shape: {box: {size: [0.1, 2.75, 0.5]}}
robots:
  - name: R1
    space: reeds-shepp
    turning_radius: 0.8
    footprint:
      - box: {size: [1.0, 0.6, 0.5], at: [0.3, 0.0]}
    start: {x: 2.0, y: 3.0, yaw: 0.0, purposes: [initial]}
  - name: R2
    space: reeds-shepp
    turning_radius: 0.8
    footprint:
      - box: {size: [1.0, 0.6, 0.5], at: [0.3, 0.0]}
    start: {x: 14.0, y: 3.0, yaw: 3.14159265, purposes: [initial]}
objects:
  - name: D1
    shape: {cylinder: {radius: 0.12, height: 0.15}}
    initial: stack-w1-1
  - name: D2
    shape: {cylinder: {radius: 0.1, height: 0.15}}
    initial: stack-w2-1
stacks:
  - name: stack-w1
    at: [4.5, 1.5]
    levels: 1
    level_height: 0.15
    purposes: [stack-w1]
  - name: stack-w2
    at: [4.5, 4.5]
    levels: 1
    level_height: 0.15
    purposes: [stack-w2]
  - name: counter
    at: [8.0, 3.0]
    levels: 1
    level_height: 0.15
    purposes: [counter]
  - name: stack-e1
    at: [11.5, 1.5]
    levels: 1
    level_height: 0.15
    purposes: [stack-e1]
  - name: stack-e2
    at: [11.5, 4.5]
    levels: 1
    level_height: 0.15
    purposes: [stack-e2]
grasps:
  - robot: R1
    objects: [D1, D2]
    radial: {reach: 1.8, samples: 16}
  - robot: R2
    objects: [D1, D2]
    radial: {reach: 1.8, samples: 16}
roadmaps:
  transit: {milestones: 600}
  transfer: {milestones: 600}
planner: {precompute: true, expansion: false}
