# Two offices, 7 m x 4 m in all (x from -3.5 to 3.5, y from -2 to 2), walls 2.5 m high,
# joined by a 1.2 m door in the wall between them (x = 0, the door from y = 0.3 to 1.5).
# West office: a desk against the north wall, a filing cabinet, a chair's box. East office:
# a meeting table in the middle and a pillar. Written for `bench walks`: base walks that
# need the door, around furniture the robot did not see while the planner was tuned.
# Units: metres, radians, kilograms. Every pose is T_world_object.
name: office
description: Two offices joined by a door, with desks, a table and a pillar.
bounds: {min: [-3.5, -2.0], max: [3.5, 2.0]}

placements:
  default: {x: -2.0, y: -1.0, yaw: 0.0}

fixtures:
  - name: wall_north
    shape: {box: [7.2, 0.1, 2.5]}
    pose: {xyz: [0.0, 2.05, 1.25]}
  - name: wall_south
    shape: {box: [7.2, 0.1, 2.5]}
    pose: {xyz: [0.0, -2.05, 1.25]}
  - name: wall_east
    shape: {box: [0.1, 4.0, 2.5]}
    pose: {xyz: [3.55, 0.0, 1.25]}
  - name: wall_west
    shape: {box: [0.1, 4.0, 2.5]}
    pose: {xyz: [-3.55, 0.0, 1.25]}
  # the wall between the offices, in two pieces either side of the door
  - name: partition
    pose: {xyz: [0.0, 0.0, 0.0]}
    parts:
      - {name: south, box: [0.12, 2.3, 2.5], pose: {xyz: [0.0, -0.85, 1.25]}}
      - {name: north, box: [0.12, 0.5, 2.5], pose: {xyz: [0.0, 1.75, 1.25]}}
      - {name: lintel, box: [0.12, 1.2, 0.4], pose: {xyz: [0.0, 0.9, 2.3]}}
  - name: desk
    pose: {xyz: [-2.0, 1.6, 0.0]}
    parts:
      - {name: top, box: [1.6, 0.8, 0.04], pose: {xyz: [0.0, 0.0, 0.74]}}
      - {name: leg_w, box: [0.04, 0.76, 0.72], pose: {xyz: [-0.76, 0.0, 0.36]}}
      - {name: leg_e, box: [0.04, 0.76, 0.72], pose: {xyz: [0.76, 0.0, 0.36]}}
  - name: cabinet
    shape: {box: [0.5, 0.6, 1.3]}
    pose: {xyz: [-3.2, -1.6, 0.65]}
  - name: chair
    shape: {box: [0.5, 0.5, 0.9]}
    pose: {xyz: [-1.2, 0.6, 0.45], rpy: [0.0, 0.0, 0.5]}
  - name: meeting_table
    shape: {cylinder: {radius: 0.6, length: 0.75}}
    pose: {xyz: [1.8, -0.5, 0.375]}
  - name: pillar
    shape: {cylinder: {radius: 0.2, length: 2.5}}
    pose: {xyz: [2.4, 1.3, 1.25]}
