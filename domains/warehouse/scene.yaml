# Warehouse: west room (shelves) and east room (dock), wall at x = 10 (0.4 thick) with one door
# y in [4.0, 6.5] (2.5 wide). A dead-end alcove x in [0, 4.5], y in [8.4, 10] (1.6 wide) holds
# DRUM-B deep inside; DRUM-A stands in its mouth leaving 0.5 a side (robot is 0.8 wide).
# A pillar (r 0.5) stands in the west room.
version: 1
workspace: {x: [0.0, 20.0], y: [0.0, 10.0]}
obstacles:
  - name: wall-s
    pose: {x: 10.0, y: 2.0}
    shape: {box: {size: [0.4, 4.0, 2.0]}}
  - name: wall-n
    pose: {x: 10.0, y: 8.25}
    shape: {box: {size: [0.4, 3.5, 2.0]}}
  - name: alcove-wall
    pose: {x: 2.25, y: 8.3}
    shape: {box: {size: [4.5, 0.2, 2.0]}}
  - name: pillar
    pose: {x: 6.5, y: 5.5}
    shape: {cylinder: {radius: 0.5, height: 3.0}}
robots:
  - name: F1
    space: reeds-shepp
    turning_radius: 0.8
    footprint:
      - box: {size: [1.2, 0.8, 1.0], at: [0.2, 0.0]}
    timing: {speed: 1.0, turn_rate: 0.8, action: 3.0}
    start: {x: 14.0, y: 5.0, yaw: 3.14159265, purposes: [initial]}
objects:
  - name: DRUM-A
    shape: {cylinder: {radius: 0.3, height: 0.6}}
    initial: shelf-a
  - name: DRUM-B
    shape: {cylinder: {radius: 0.3, height: 0.6}}
    initial: shelf-b
  - name: DRUM-C
    shape: {cylinder: {radius: 0.3, height: 0.6}}
    initial: shelf-c
placements:
  - {name: shelf-a, x: 3.9, y: 9.2, purposes: [shelf-a, storage]}
  - {name: shelf-b, x: 0.8, y: 9.2, purposes: [shelf-b, storage]}
  - {name: shelf-c, x: 3.0, y: 3.0, purposes: [shelf-c, storage]}
  - {name: staging, x: 6.0, y: 1.5, purposes: [staging, storage]}
  - {name: dock-1, x: 16.5, y: 3.5, purposes: [dock-1, dock]}
  - {name: dock-2, x: 16.5, y: 6.5, purposes: [dock-2, dock]}
grasps:
  - robot: F1
    radial: {reach: 1.4, samples: 16}
roadmaps:
  transit: {milestones: 800}
  transfer: {milestones: 800}
planner: {precompute: true, expansion: true}
