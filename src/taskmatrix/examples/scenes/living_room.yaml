# A living room, 6 m x 5 m (x from -3 to 3, y from -2.5 to 2.5), walls 2.5 m high.
# The robot stands near the room's centre facing +x, with the table's near edge 0.40 m
# in front of it and a tennis ball on the table close to that edge. A bookshelf stands
# against the north wall (+y), a sofa against the south wall, a broom leans on the east wall,
# a vacuum cleaner stands on the floor and four bits of debris lie in open floor.
# Units: metres, radians, kilograms. Every pose is T_world_object.
name: living_room
description: Living room with a table, bookshelf, sofa, broom, vacuum cleaner and debris.
bounds: {min: [-3.0, -2.5], max: [3.0, 2.5]}
floor_height: 0.0

# A robot stands at the default spot (it would step back to the nearest free spot if that
# put it into the table; it puts none of the bundled robots there), TIAGo at its own.
placements:
  default: {x: 0.0, y: 0.0, yaw: 0.0}      # table edge 0.40 m ahead
  # TIAGo at the default spot is collision-free and passes pick_up, put_down, greet and
  # tidy_up; but the vacuum demo then fails at seed 0 (the sweep's walk with the vacuum
  # held finds no path for base+right_arm_torso within its 4 s RRTConnect budget) and passes
  # at seed 1: the planning of that walk is fragile, not the spot. Kept until it is not.
  tiago: {x: -0.07, y: 0.0, yaw: 0.0}

fixtures:
  - name: wall_north
    shape: {box: [6.2, 0.1, 2.5]}
    pose: {xyz: [0.0, 2.55, 1.25]}
    color: "#e8e2d6"
  - name: wall_south
    shape: {box: [6.2, 0.1, 2.5]}
    pose: {xyz: [0.0, -2.55, 1.25]}
    color: "#e8e2d6"
  - name: wall_east
    shape: {box: [0.1, 5.0, 2.5]}
    pose: {xyz: [3.05, 0.0, 1.25]}
    color: "#e8e2d6"
  - name: wall_west
    shape: {box: [0.1, 5.0, 2.5]}
    pose: {xyz: [-3.05, 0.0, 1.25]}
    color: "#e8e2d6"

  # Dining table, 1.2 m x 0.8 m, top surface at 0.75 m; its near edge is at x = 0.40.
  - name: table
    pose: {xyz: [1.0, 0.0, 0.0]}
    parts:
      - {name: top, box: [1.2, 0.8, 0.04], pose: {xyz: [0.0, 0.0, 0.73]}}
      - {name: leg_front_left, box: [0.05, 0.05, 0.71], pose: {xyz: [-0.55, 0.35, 0.355]}}
      - {name: leg_front_right, box: [0.05, 0.05, 0.71], pose: {xyz: [-0.55, -0.35, 0.355]}}
      - {name: leg_back_left, box: [0.05, 0.05, 0.71], pose: {xyz: [0.55, 0.35, 0.355]}}
      - {name: leg_back_right, box: [0.05, 0.05, 0.71], pose: {xyz: [0.55, -0.35, 0.355]}}
    frames:
      surface: {xyz: [0.0, 0.0, 0.75]}
    mass: 25.0
    color: "#8b5a2b"

  # A low bookshelf against the north wall, 0.8 m wide, 0.3 m deep, 0.86 m high; its open
  # front faces -y. Board top surfaces at 0.40 m (inside) and 0.85 m (its top, open above,
  # where things are put).
  - name: shelf
    pose: {xyz: [1.0, 2.35, 0.0]}
    parts:
      - {name: side_left, box: [0.02, 0.3, 0.84], pose: {xyz: [-0.39, 0.0, 0.42]}}
      - {name: side_right, box: [0.02, 0.3, 0.84], pose: {xyz: [0.39, 0.0, 0.42]}}
      - {name: back, box: [0.76, 0.01, 0.84], pose: {xyz: [0.0, 0.145, 0.42]}}
      - {name: board_bottom, box: [0.76, 0.29, 0.06], pose: {xyz: [0.0, -0.005, 0.03]}}
      - {name: board_low, box: [0.76, 0.29, 0.02], pose: {xyz: [0.0, -0.005, 0.39]}}
      - {name: board_middle, box: [0.8, 0.3, 0.02], pose: {xyz: [0.0, 0.0, 0.84]}}
    frames:
      board_low: {xyz: [0.0, -0.02, 0.40]}
      board_middle: {xyz: [0.0, 0.0, 0.85]}
      # three places on the top, 0.22 m apart, 8 cm in from its front edge
      slot_1: {xyz: [-0.22, -0.07, 0.85]}
      slot_2: {xyz: [0.0, -0.07, 0.85]}
      slot_3: {xyz: [0.22, -0.07, 0.85]}
    mass: 30.0
    color: "#c19a6b"

  # Three-seat sofa against the south wall, facing +y: seat at 0.42 m, backrest to 0.87 m.
  - name: sofa
    pose: {xyz: [-1.0, -2.05, 0.0]}
    parts:
      - {name: base, box: [2.0, 0.9, 0.42], pose: {xyz: [0.0, 0.0, 0.21]}}
      - {name: backrest, box: [2.0, 0.2, 0.45], pose: {xyz: [0.0, -0.35, 0.645]}}
      - {name: armrest_left, box: [0.2, 0.7, 0.2], pose: {xyz: [-0.9, 0.1, 0.52]}}
      - {name: armrest_right, box: [0.2, 0.7, 0.2], pose: {xyz: [0.9, 0.1, 0.52]}}
    mass: 60.0
    color: "#4a5d7a"

objects:
  # A tennis ball on the table, 5 cm from its near edge, to the robot's right.
  - name: ball
    shape: {sphere: 0.033}
    pose: {xyz: [0.45, -0.15, 0.783]}
    graspable: true
    mass: 0.058
    color: "#d4e84a"

  # Two tall cups on the table, to the robot's left of the ball (0.07 m across, 0.12 m high).
  - name: cup_1
    shape: {cylinder: {radius: 0.035, length: 0.12}}
    pose: {xyz: [0.47, 0.05, 0.81]}
    graspable: true
    mass: 0.25
    color: "#f4f4f0"
  - name: cup_2
    shape: {cylinder: {radius: 0.035, length: 0.12}}
    pose: {xyz: [0.49, 0.22, 0.81]}
    graspable: true
    mass: 0.25
    color: "#4a90c0"

  # A broom leaning on the east wall, tilted 0.10 rad (5.7 degrees) toward it: the front
  # edge of its head on the floor, the top of its handle touching the wall. The object frame
  # is at the bottom centre of the head, z along the handle.
  - name: broom
    pose: {xyz: [2.8572, 1.5, 0.0030], rpy: [0.0, 0.10, 0.0]}
    parts:
      - {name: head, box: [0.06, 0.30, 0.08], pose: {xyz: [0.0, 0.0, 0.04]}}
      - {name: handle, cylinder: {radius: 0.013, length: 1.25}, pose: {xyz: [0.0, 0.0, 0.675]}}
    graspable: true
    graspable_parts: [handle]
    frames:
      handle: {xyz: [0.0, 0.0, 0.95]}     # where a hand holds it, about 0.95 m up
      head: {xyz: [0.0, 0.0, 0.0]}
    mass: 0.6
    color: [0.55, 0.27, 0.07]

  # An upright stick vacuum cleaner standing on the floor. The object frame is on the floor
  # below the stick; the nozzle (floor head) sticks out toward +x.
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
      nozzle: {xyz: [0.05, 0.0, 0.0], rpy: [3.141593, 0.0, 0.0]}   # z out of the opening
    suction: {frame: nozzle, radius: 0.06, takes: debris}   # held, it takes in debris
    mass: 3.2
    color: "#c0392b"

  # Debris on the floor, in open space between the vacuum and the sofa.
  - name: debris_1
    tags: [debris]
    shape: {box: [0.03, 0.02, 0.015]}
    pose: {xyz: [-1.0, -0.5, 0.0075], rpy: [0.0, 0.0, 0.4]}
    mass: 0.004
    color: "#6b5b45"
  - name: debris_2
    tags: [debris]
    shape: {sphere: {radius: 0.012}}
    pose: {xyz: [-1.25, -0.7, 0.012]}
    mass: 0.006
    color: "#7a7a70"
  - name: debris_3
    tags: [debris]
    shape: {box: [0.025, 0.025, 0.02]}
    pose: {xyz: [-0.85, -0.85, 0.01], rpy: [0.0, 0.0, 0.6]}
    mass: 0.005
    color: "#5c4a32"
  - name: debris_4
    tags: [debris]
    shape: {sphere: {radius: 0.01}}
    pose: {xyz: [-1.4, -0.35, 0.01]}
    mass: 0.003
    color: "#8c8c80"

agents:
  # A person pacing along the west wall, 0.5 m/s, turning on the spot at each end.
  - name: visitor
    model: human
    pose: {xyz: [-2.4, 1.6, 0.0], rpy: [0.0, 0.0, -1.5708]}
    frames:
      head: {xyz: [0.0, 0.0, 1.6]}
    motion:
      loop: true
      waypoints:
        - {t: 0.0, xyz: [-2.4, 1.6, 0.0], rpy: [0.0, 0.0, -1.5708]}
        - {t: 5.2, xyz: [-2.4, -1.0, 0.0]}
        - {t: 6.2, rpy: [0.0, 0.0, 1.5708]}
        - {t: 11.4, xyz: [-2.4, 1.6, 0.0]}
        - {t: 12.4, rpy: [0.0, 0.0, -1.5708]}
