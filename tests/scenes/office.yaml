# An office, 5 m x 4 m (x from -2.5 to 2.5, y from -2 to 2): a desk 0.75 m high, its near
# edge 0.40 m in front of the robot, a monitor at its back, and a hutch on its left (+y): a
# board 16 cm over the desk on two sides. A phone (1 cm thick) and a book lie flat on the
# desk; a mug stands under the hutch's board, a juice carton 1 cm from its side.
# Units: metres, radians, kilograms. Every pose is T_world_object.
name: office
description: Desk with a phone and a book lying on it, a mug under a hutch, a carton by it.
bounds: {min: [-2.5, -2.0], max: [2.5, 2.0]}

placements:
  default: {x: 0.0, y: 0.0, yaw: 0.0}      # desk edge 0.40 m ahead
  talos: {x: 0.0, y: 0.0, yaw: 0.0}
  romeo: {x: 0.03, y: 0.0, yaw: 0.0}
  g1: {x: 0.045, y: 0.0, yaw: 0.0}
  tiago: {x: -0.07, y: 0.0, yaw: 0.0}

fixtures:
  # Desk, 0.8 m x 1.4 m, a 3 cm top at 0.75 m, a drawer block on the right, a panel on the
  # left; near edge at x = 0.40.
  - name: desk
    pose: {xyz: [0.8, 0.0, 0.0]}
    parts:
      - {name: top, box: [0.8, 1.4, 0.03], pose: {xyz: [0.0, 0.0, 0.735]}}
      - {name: drawers, box: [0.7, 0.4, 0.70], pose: {xyz: [0.0, -0.45, 0.35]}}
      - {name: panel, box: [0.7, 0.03, 0.72], pose: {xyz: [0.0, 0.66, 0.36]}}
    frames:
      surface: {xyz: [0.0, 0.0, 0.75]}
      spot: {xyz: [-0.25, -0.45, 0.75]}   # a free place on the top, to put a thing down
    mass: 30.0
    color: "#b08d62"

  - name: monitor
    pose: {xyz: [1.05, 0.0, 0.75]}
    parts:
      - {name: foot, box: [0.2, 0.2, 0.02], pose: {xyz: [0.0, 0.0, 0.01]}}
      - {name: screen, box: [0.05, 0.6, 0.36], pose: {xyz: [0.0, 0.0, 0.30]}}
    mass: 5.0
    color: "#2b2b2b"

  # A hutch on the desk's left: a 2 cm board 16 cm over the desk (its underside at 0.91 m),
  # 0.30 m deep from 5 cm behind the desk's edge, on two side boards 0.30 m apart.
  - name: hutch
    pose: {xyz: [0.60, 0.45, 0.75]}
    parts:
      - {name: board, box: [0.30, 0.32, 0.02], pose: {xyz: [0.0, 0.0, 0.17]}}
      - {name: side_right, box: [0.30, 0.02, 0.16], pose: {xyz: [0.0, -0.15, 0.08]}}
      - {name: side_left, box: [0.30, 0.02, 0.16], pose: {xyz: [0.0, 0.15, 0.08]}}
    mass: 6.0
    color: "#c8b08a"

objects:
  # A phone lying flat, 15 cm x 7.5 cm x 1 cm.
  - name: phone
    shape: {box: [0.15, 0.075, 0.01]}
    pose: {xyz: [0.52, -0.18, 0.755], rpy: [0.0, 0.0, 0.3]}
    graspable: true
    mass: 0.18
    color: "#1f1f24"

  # A book lying flat, 20 cm x 14 cm x 2 cm.
  - name: book
    shape: {box: [0.20, 0.14, 0.02]}
    pose: {xyz: [0.55, 0.08, 0.76], rpy: [0.0, 0.0, -0.2]}
    graspable: true
    mass: 0.35
    color: "#7d2e2e"

  # A mug under the hutch's board: 8 cm across, 10 cm high, 6 cm under the board.
  - name: mug
    shape: {cylinder: {radius: 0.04, length: 0.10}}
    pose: {xyz: [0.58, 0.45, 0.80]}
    graspable: true
    mass: 0.3
    color: "#e8e4da"

  # A juice carton standing 1 cm from the hutch's right side board, outside it.
  - name: carton
    shape: {box: [0.07, 0.07, 0.20]}
    pose: {xyz: [0.55, 0.245, 0.85]}
    graspable: true
    mass: 1.0
    color: "#f0a030"
