name: tiago
description: PAL Robotics TIAGo, mobile base, torso lift, 7-joint arm, pan-tilt head, Hey5 hand
urdf: package://example-robot-data/robots/tiago_description/robots/tiago.urdf
srdf: tiago.srdf
base:
  type: planar          # the differential-drive base, abstracted as x, y, yaw
torso: torso
head:
  group: head
  view_frame: xtion_link
  view_axis: [1, 0, 0]
groups:
  arm_torso: {groups: [torso, arm]}
hands:
  right:
    arm: arm
    grasp_frame: hand_grasping_frame
    approach_axis: [1, 0, 0]
    fingers:
      hand_index_flex_1_joint: {open: 0.0, closed: 0.785}
      hand_index_flex_2_joint: {open: 0.0, closed: 0.785}
      hand_index_flex_3_joint: {open: 0.0, closed: 0.785}
      hand_middle_flex_1_joint: {open: 0.0, closed: 0.785}
      hand_middle_flex_2_joint: {open: 0.0, closed: 0.785}
      hand_middle_flex_3_joint: {open: 0.0, closed: 0.785}
      hand_ring_flex_1_joint: {open: 0.0, closed: 0.785}
      hand_ring_flex_2_joint: {open: 0.0, closed: 0.785}
      hand_ring_flex_3_joint: {open: 0.0, closed: 0.785}
      hand_little_flex_1_joint: {open: 0.0, closed: 0.785}
      hand_little_flex_2_joint: {open: 0.0, closed: 0.785}
      hand_little_flex_3_joint: {open: 0.0, closed: 0.785}
      hand_thumb_flex_1_joint: {open: 0.0, closed: 0.785}
      hand_thumb_flex_2_joint: {open: 0.0, closed: 0.785}
# The wheels are abstracted by the planar base; the Hey5 hand's motor, abduction and
# "virtual" joints are held: its phalanges are driven through the flex joints.
locked_joints:
  wheel_left_joint: 0.0
  wheel_right_joint: 0.0
  hand_index_joint: 0.0
  hand_mrl_joint: 0.0
  hand_thumb_joint: 0.0
  hand_index_abd_joint: 0.0
  hand_little_abd_joint: 0.0
  hand_middle_abd_joint: 0.0
  hand_ring_abd_joint: 0.0
  hand_thumb_abd_joint: 0.0
  hand_index_virtual_1_joint: 0.0
  hand_index_virtual_2_joint: 0.0
  hand_index_virtual_3_joint: 0.0
  hand_little_virtual_1_joint: 0.0
  hand_little_virtual_2_joint: 0.0
  hand_little_virtual_3_joint: 0.0
  hand_middle_virtual_1_joint: 0.0
  hand_middle_virtual_2_joint: 0.0
  hand_middle_virtual_3_joint: 0.0
  hand_ring_virtual_1_joint: 0.0
  hand_ring_virtual_2_joint: 0.0
  hand_ring_virtual_3_joint: 0.0
  hand_thumb_virtual_1_joint: 0.0
  hand_thumb_virtual_2_joint: 0.0
rest: [arm_rest, torso_low, head_forward, hands_open]
