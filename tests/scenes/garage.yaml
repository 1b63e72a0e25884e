# A garage, 5 m x 4 m (x from -2.5 to 2.5, y from -2 to 2), a workbench against the east
# wall (+x). Tools lie flat on the bench top, 0.80 m high, its near edge 0.40 m in front of
# the robot (the living room's distances): a claw hammer and a screwdriver, each held by its
# handle, and a one-litre bottle lying on its side. The robot stands facing +x.
# Units: metres, radians, kilograms. Every pose is T_world_object.
name: garage
description: Workbench with a hammer, a screwdriver and a bottle lying on it.
bounds: {min: [-2.5, -2.0], max: [2.5, 2.0]}

placements:
  default: {x: 0.0, y: 0.0, yaw: 0.0}      # bench edge 0.40 m ahead
  talos: {x: 0.0, y: 0.0, yaw: 0.0}        # 0.40 m
  romeo: {x: 0.03, y: 0.0, yaw: 0.0}       # 0.37 m
  g1: {x: 0.045, y: 0.0, yaw: 0.0}         # 0.355 m
  tiago: {x: -0.07, y: 0.0, yaw: 0.0}      # 0.47 m

fixtures:
  - name: wall_east
    shape: {box: [0.1, 4.0, 2.5]}
    pose: {xyz: [1.25, 0.0, 1.25]}
    color: "#d8d4cc"

  # Workbench, 1.6 m x 0.7 m, a 5 cm top at 0.80 m on four legs; near edge at x = 0.40.
  - name: bench
    pose: {xyz: [0.75, 0.0, 0.0]}
    parts:
      - {name: top, box: [0.7, 1.6, 0.05], pose: {xyz: [0.0, 0.0, 0.775]}}
      - {name: leg_front_left, box: [0.06, 0.06, 0.75], pose: {xyz: [-0.31, 0.75, 0.375]}}
      - {name: leg_front_right, box: [0.06, 0.06, 0.75], pose: {xyz: [-0.31, -0.75, 0.375]}}
      - {name: leg_back_left, box: [0.06, 0.06, 0.75], pose: {xyz: [0.31, 0.75, 0.375]}}
      - {name: leg_back_right, box: [0.06, 0.06, 0.75], pose: {xyz: [0.31, -0.75, 0.375]}}
    frames:
      surface: {xyz: [0.0, 0.0, 0.80]}
      spot: {xyz: [-0.20, -0.50, 0.80]}   # a free place on the top, to put a tool down
    mass: 40.0
    color: "#9c7a54"

objects:
  # A claw hammer lying flat: a 0.30 m handle 3 cm thick along the object's x, the head
  # (11 cm across, 3 cm square) at its end; both rest on the bench. The frame is on the
  # bench below the handle's middle.
  - name: hammer
    pose: {xyz: [0.55, -0.20, 0.80], rpy: [0.0, 0.0, 0.5]}
    parts:
      - {name: handle, cylinder: {radius: 0.015, length: 0.30}, pose: {xyz: [0.0, 0.0, 0.015], rpy: [0.0, 1.5708, 0.0]}}
      - {name: head, box: [0.03, 0.11, 0.03], pose: {xyz: [0.165, 0.0, 0.015]}}
    graspable: true
    graspable_parts: [handle]
    mass: 0.6
    color: "#8b4513"

  # A screwdriver on its side: a 10 cm handle, 3.2 cm thick, rests on the bench; the 12 cm
  # shaft stands clear of it, along the object's x.
  - name: screwdriver
    pose: {xyz: [0.52, 0.05, 0.80], rpy: [0.0, 0.0, -0.3]}
    parts:
      - {name: handle, cylinder: {radius: 0.016, length: 0.10}, pose: {xyz: [0.0, 0.0, 0.016], rpy: [0.0, 1.5708, 0.0]}}
      - {name: shaft, cylinder: {radius: 0.003, length: 0.12}, pose: {xyz: [0.11, 0.0, 0.016], rpy: [0.0, 1.5708, 0.0]}}
    graspable: true
    graspable_parts: [handle]
    mass: 0.15
    color: "#d4a017"

  # The kitchen's one-litre bottle lying on its side, its neck toward -y (turned 0.2 rad).
  - name: bottle
    pose: {xyz: [0.55, 0.30, 0.80], rpy: [0.0, 0.0, 0.2]}
    parts:
      - {name: body, cylinder: {radius: 0.035, length: 0.28}, pose: {xyz: [0.0, 0.0, 0.035], rpy: [1.5708, 0.0, 0.0]}}
      - {name: neck, cylinder: {radius: 0.013, length: 0.07}, pose: {xyz: [0.0, -0.175, 0.035], rpy: [1.5708, 0.0, 0.0]}}
    graspable: true
    graspable_parts: [body]
    mass: 1.1
    color: [0.2, 0.55, 0.3, 0.8]
