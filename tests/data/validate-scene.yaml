# Scene for tests/test_validate.py: move S from stack-1 (on top of B) to stack-2. The robot grasps
# S from the south, then reverses along one arc of radius 2 about (5, 3.4) by a quarter turn, which
# brings S exactly over stack-2 (the grasp point circles the same centre). stack-3 (M) is out of
# the way; the tests move it onto the carried disk's sweep. The pillar stands 0.1 m beside the
# transit.
version: 1
workspace: {x: [0.0, 8.0], y: [0.0, 7.0]}
obstacles:
  - name: pillar
    pose: {x: 3.5, y: 4.0}
    shape: {box: {size: [0.2, 0.2, 1.0]}}
robots:
  - name: R
    space: reeds-shepp
    turning_radius: 0.8
    footprint:
      - box: {size: [1.0, 0.6, 0.5], at: [0.3, 0.0]}
    start: {x: 3.0, y: 2.6, yaw: 1.5707963267948966, purposes: [initial]}
objects:
  - name: S
    shape: {cylinder: {radius: 0.2, height: 0.15}}
    initial: stack-1-2
  - name: B
    shape: {cylinder: {radius: 0.5, height: 0.15}}
    initial: stack-1-1
  - name: M
    shape: {cylinder: {radius: 0.3, height: 0.15}}
    initial: stack-3-1
stacks:
  - name: stack-1
    at: [3.0, 5.0]
    levels: 2
    level_height: 0.15
    purposes: [stack-1]
    level_purposes: [h1, h2]
  - name: stack-2
    at: [3.4, 1.4]
    levels: 2
    level_height: 0.15
    purposes: [stack-2]
    level_purposes: [h1, h2]
  - name: stack-3
    at: [7.0, 6.0]
    levels: 2
    level_height: 0.15
    purposes: [stack-3]
    level_purposes: [h1, h2]
grasps:
  - robot: R
    objects: [S, B, M]
    radial: {reach: 1.6, samples: 16}
