# A kitchen, 4 m x 3.5 m (x from -2 to 2, y from -1.75 to 1.75), walls 2.5 m high.
# A 2.4 m run of lower cupboards against the east wall (+x) carries a worktop 0.90 m high,
# with upper cupboards above it from 1.45 m. Three cups, a plate and a bottle stand on the
# worktop near its front edge (x = 1.38). The robot stands in front of it, facing +x.
# Units: metres, radians, kilograms. Every pose is T_world_object.
name: kitchen
description: Kitchen counter with upper and lower cupboards, cups, a plate and a bottle.
bounds: {min: [-2.0, -1.75], max: [2.0, 1.75]}

# Every robot stands at the default spot (or the nearest free one, were it in collision).
placements:
  default: {x: 0.98, y: 0.0, yaw: 0.0}     # worktop edge 0.40 m ahead

fixtures:
  - name: wall_north
    shape: {box: [4.2, 0.1, 2.5]}
    pose: {xyz: [0.0, 1.80, 1.25]}
    color: "#f2efe8"
  - name: wall_south
    shape: {box: [4.2, 0.1, 2.5]}
    pose: {xyz: [0.0, -1.80, 1.25]}
    color: "#f2efe8"
  - name: wall_east
    shape: {box: [0.1, 3.5, 2.5]}
    pose: {xyz: [2.05, 0.0, 1.25]}
    color: "#f2efe8"
  - name: wall_west
    shape: {box: [0.1, 3.5, 2.5]}
    pose: {xyz: [-2.05, 0.0, 1.25]}
    color: "#f2efe8"

  # Lower cupboards: a 0.10 m recessed plinth, the carcass up to 0.86 m, four door handles.
  - name: lower_cupboards
    pose: {xyz: [1.72, 0.0, 0.0]}
    parts:
      - {name: plinth, box: [0.50, 2.4, 0.10], pose: {xyz: [0.03, 0.0, 0.05]}}
      - {name: carcass, box: [0.56, 2.4, 0.76], pose: {xyz: [0.0, 0.0, 0.48]}}
      - {name: handle_1, box: [0.02, 0.12, 0.02], pose: {xyz: [-0.29, -0.9, 0.78]}}
      - {name: handle_2, box: [0.02, 0.12, 0.02], pose: {xyz: [-0.29, -0.3, 0.78]}}
      - {name: handle_3, box: [0.02, 0.12, 0.02], pose: {xyz: [-0.29, 0.3, 0.78]}}
      - {name: handle_4, box: [0.02, 0.12, 0.02], pose: {xyz: [-0.29, 0.9, 0.78]}}
    mass: 80.0
    color: "#dcd6c8"

  # Worktop, 0.62 m deep with a 0.04 m overhang at the front; surface at 0.90 m.
  - name: counter
    shape: {box: [0.62, 2.44, 0.04]}
    pose: {xyz: [1.69, 0.0, 0.88]}
    frames:
      surface: {xyz: [-0.1, 0.0, 0.02]}
    mass: 40.0
    color: "#3d3d3d"

  # Upper cupboards, 0.35 m deep, from 1.45 m to 2.15 m.
  - name: upper_cupboards
    shape: {box: [0.35, 2.4, 0.70]}
    pose: {xyz: [1.825, 0.0, 1.80]}
    mass: 35.0
    color: "#dcd6c8"

objects:
  # Cups, 8 cm across and 10 cm tall; the frame at the cup's centre.
  - name: cup_1
    shape: {cylinder: {radius: 0.04, length: 0.10}}
    pose: {xyz: [1.46, -0.15, 0.95]}
    graspable: true
    mass: 0.25
    color: "#b03a2e"
  - name: cup_2
    shape: {cylinder: {radius: 0.04, length: 0.10}}
    pose: {xyz: [1.46, -0.30, 0.95]}
    graspable: true
    mass: 0.25
    color: "#f4f1ea"
  - name: cup_3
    shape: {cylinder: {radius: 0.04, length: 0.10}}
    pose: {xyz: [1.58, -0.42, 0.95]}
    graspable: true
    mass: 0.25
    color: "#2e86c1"

  # A dinner plate, 24 cm across, 2 cm thick.
  - name: plate
    shape: {cylinder: {radius: 0.12, length: 0.02}}
    pose: {xyz: [1.58, 0.12, 0.91]}
    graspable: true
    mass: 0.5
    color: "#fbfbf8"

  # A one-litre bottle: a 0.28 m body and a neck; the frame at the bottom centre.
  - name: bottle
    pose: {xyz: [1.50, 0.42, 0.90]}
    parts:
      - {name: body, cylinder: {radius: 0.035, length: 0.28}, pose: {xyz: [0.0, 0.0, 0.14]}}
      - {name: neck, cylinder: {radius: 0.013, length: 0.07}, pose: {xyz: [0.0, 0.0, 0.315]}}
    graspable: true
    graspable_parts: [body]
    frames:
      grip: {part: body, xyz: [0.0, 0.0, 0.0]}
      mouth: {xyz: [0.0, 0.0, 0.35]}
    mass: 1.1
    color: [0.2, 0.55, 0.3, 0.8]
