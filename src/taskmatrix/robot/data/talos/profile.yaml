name: talos
description: PAL Robotics TALOS, full model with its 7-joint grippers (talos_full_v2)
urdf: package://example-robot-data/robots/talos_data/robots/talos_full_v2.urdf
srdf: package://example-robot-data/robots/talos_data/srdf/talos.srdf
base:
  type: planar
  locked: [l_leg, r_leg]
  standing: half_sitting
  soles: [left_sole_link, right_sole_link]
torso: torso
head:
  group: head
  view_frame: rgbd_link
  view_axis: [1, 0, 0]
hands:
  left:
    arm: l_arm
    grasp_frame: {name: left_grasp, parent: gripper_left_base_link, xyz: [0, 0, -0.12]}
    approach_axis: [0, 0, -1]
    fingers:
      gripper_left_joint: {open: 0.0, closed: -0.96}
      gripper_left_inner_double_joint: {open: 0.0, closed: -1.0}
      gripper_left_fingertip_1_joint: {open: 0.0, closed: 1.0}
      gripper_left_fingertip_2_joint: {open: 0.0, closed: 1.0}
      gripper_left_inner_single_joint: {open: 0.0, closed: 1.0}
      gripper_left_fingertip_3_joint: {open: 0.0, closed: 1.0}
      gripper_left_motor_single_joint: {open: 0.0, closed: 1.0}
  right:
    arm: r_arm
    grasp_frame: {name: right_grasp, parent: gripper_right_base_link, xyz: [0, 0, -0.12]}
    approach_axis: [0, 0, -1]
    fingers:
      gripper_right_joint: {open: 0.0, closed: -0.96}
      gripper_right_inner_double_joint: {open: 0.0, closed: -1.0}
      gripper_right_fingertip_1_joint: {open: 0.0, closed: 1.0}
      gripper_right_fingertip_2_joint: {open: 0.0, closed: 1.0}
      gripper_right_inner_single_joint: {open: 0.0, closed: 1.0}
      gripper_right_fingertip_3_joint: {open: 0.0, closed: 1.0}
      gripper_right_motor_single_joint: {open: 0.0, closed: 1.0}
rest: [half_sitting, hands_open]
