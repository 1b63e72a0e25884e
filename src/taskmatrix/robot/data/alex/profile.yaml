name: alex
description: Boardwalk Robotics Alex, an upper body (spine, neck, two 7-joint arms) with PSYONIC Ability hands (alex_psyonic_hands.urdf)
urdf: package://example-robot-data/robots/alex_description/urdf/alex_psyonic_hands.urdf
srdf: alex.srdf
base:
  type: fixed
  height: 0.75
  front: "+x"
torso: spine
head:
  group: neck
  view_frame: Head
  view_axis: [1, 0, 0]
hands:
  left:
    arm: left_arm
    grasp_frame: {name: left_grasp, parent: Left_thumb_base, xyz: [0.013, 0.018, -0.071]}
    approach_axis: [0, 0, -1]
    fingers:
      Left_index_q1: {open: 0.0, closed: 2.094395}
      Left_index_q2: {open: 0.0, closed: 2.6586}
      Left_middle_q1: {open: 0.0, closed: 2.094395}
      Left_middle_q2: {open: 0.0, closed: 2.6586}
      Left_pinky_q1: {open: 0.0, closed: 2.094395}
      Left_pinky_q2: {open: 0.0, closed: 2.6586}
      Left_ring_q1: {open: 0.0, closed: 2.094395}
      Left_ring_q2: {open: 0.0, closed: 2.6586}
      Left_thumb_q1: {open: 0.0, closed: -2.094395}
      Left_thumb_q2: {open: 0.0, closed: 2.094395}
  right:
    arm: right_arm
    grasp_frame: {name: right_grasp, parent: Right_thumb_base, xyz: [-0.013, 0.018, -0.071]}
    approach_axis: [0, 0, -1]
    fingers:
      Right_index_q1: {open: 0.0, closed: 2.094395}
      Right_index_q2: {open: 0.0, closed: 2.6586}
      Right_middle_q1: {open: 0.0, closed: 2.094395}
      Right_middle_q2: {open: 0.0, closed: 2.6586}
      Right_pinky_q1: {open: 0.0, closed: 2.094395}
      Right_pinky_q2: {open: 0.0, closed: 2.6586}
      Right_ring_q1: {open: 0.0, closed: 2.094395}
      Right_ring_q2: {open: 0.0, closed: 2.6586}
      Right_thumb_q1: {open: 0.0, closed: -2.094395}
      Right_thumb_q2: {open: 0.0, closed: 2.094395}
postures:
  arms_ready:
    LeftShoulderPitch: 0.25
    LeftElbowPitch: -1.3
    RightShoulderPitch: 0.25
    RightElbowPitch: -1.3
rest: [default, arms_ready, hands_open]
