# A small bare room, 4 m x 4 m, for the vacuum demo with another number of debris pieces than
# the living room's four: the same vacuum cleaner, two pieces tagged debris elsewhere on the
# floor, and a pebble that is not debris (the vacuum's suction leaves it; the demo's list of
# every object tagged debris does not name it). The robot stands at the centre facing +x.
# Units: metres, radians, kilograms. Every pose is T_world_object.
name: two_crumbs
description: A bare room with a vacuum cleaner, two pieces of debris and a pebble.
bounds: {min: [-2.0, -2.0], max: [2.0, 2.0]}
floor_height: 0.0
placements:
  default: {x: 0.0, y: 0.0, yaw: 0.0}

fixtures:
  - name: wall_north
    shape: {box: [4.2, 0.1, 2.5]}
    pose: {xyz: [0.0, 2.05, 1.25]}
  - name: wall_south
    shape: {box: [4.2, 0.1, 2.5]}
    pose: {xyz: [0.0, -2.05, 1.25]}
  - name: wall_east
    shape: {box: [0.1, 4.0, 2.5]}
    pose: {xyz: [2.05, 0.0, 1.25]}
  - name: wall_west
    shape: {box: [0.1, 4.0, 2.5]}
    pose: {xyz: [-2.05, 0.0, 1.25]}

objects:
  # The living room's stick vacuum cleaner, where it stands there.
  - name: vacuum
    pose: {xyz: [-0.8, 0.8, 0.0]}
    parts:
      - {name: nozzle, box: [0.14, 0.28, 0.06], pose: {xyz: [0.05, 0.0, 0.03]}}
      - {name: body, cylinder: {radius: 0.07, length: 0.30}, pose: {xyz: [0.0, 0.0, 0.21]}}
      - {name: stick, cylinder: {radius: 0.012, length: 0.60}, pose: {xyz: [0.0, 0.0, 0.66]}}
      - {name: handle, cylinder: {radius: 0.015, length: 0.14}, pose: {xyz: [0.0, 0.0, 1.03]}}
    graspable: true
    graspable_parts: [handle]
    frames:
      handle: {xyz: [0.0, 0.0, 1.03]}
      nozzle: {xyz: [0.05, 0.0, 0.0], rpy: [3.141593, 0.0, 0.0]}
    suction: {frame: nozzle, radius: 0.06, takes: debris}
    mass: 3.2
    color: "#c0392b"

  - name: crumb_a
    tags: [debris]
    shape: {box: [0.03, 0.02, 0.015]}
    pose: {xyz: [-1.1, -0.2, 0.0075], rpy: [0.0, 0.0, 0.3]}
    mass: 0.004
    color: "#6b5b45"
  - name: crumb_b
    tags: [debris]
    shape: {sphere: {radius: 0.012}}
    pose: {xyz: [-0.6, -0.9, 0.012]}
    mass: 0.006
    color: "#7a7a70"
  - name: pebble
    tags: [stone]
    shape: {sphere: {radius: 0.015}}
    pose: {xyz: [1.2, -1.2, 0.015]}
    mass: 0.01
    color: "#9a9a90"
