name: pr2
description: Willow Garage PR2, omnidirectional base, torso lift, pan-tilt head, two 7-joint arms with parallel grippers (pr2.urdf)
urdf: package://example-robot-data/robots/pr2_description/urdf/pr2.urdf
srdf: package://example-robot-data/robots/pr2_description/srdf/pr2.srdf
# Drafted by taskmatrix port from pr2.urdf and pr2.srdf; the only edit is the rest posture.
# The base is the SRDF's planar virtual joint 'world_joint' (x, y, yaw of base_footprint,
# which is on the floor); the casters are fixed joints in this URDF.
base:
  type: planar
  front: "+x"
torso: torso                 # the SRDF's group: torso_lift_joint
head:
  group: head                # the SRDF's group: head_pan_joint, head_tilt_joint
  view_frame: wide_stereo_link
  view_axis: [1, 0, 0]
# The forearm and wrist rolls are continuous joints, each driven as one unbounded angle
# (docs/architecture.md): both arms have 7 joints, the SRDF's left_arm and right_arm.
# Each gripper's four finger joints (the l/r finger and fingertip joints, three of them
# mimics in the URDF) are listed; the parallel-link joints move no geometry and are locked.
hands:
  left:
    arm: left_arm
    grasp_frame: l_gripper_tool_frame
    approach_axis: [1, 0, 0]
    fingers:
      l_gripper_l_finger_joint: {open: 0.548, closed: 0.0}
      l_gripper_l_finger_tip_joint: {open: 0.548, closed: 0.0}
      l_gripper_r_finger_joint: {open: 0.548, closed: 0.0}
      l_gripper_r_finger_tip_joint: {open: 0.548, closed: 0.0}
  right:
    arm: right_arm
    grasp_frame: r_gripper_tool_frame
    approach_axis: [1, 0, 0]
    fingers:
      r_gripper_l_finger_joint: {open: 0.548, closed: 0.0}
      r_gripper_l_finger_tip_joint: {open: 0.548, closed: 0.0}
      r_gripper_r_finger_joint: {open: 0.548, closed: 0.0}
      r_gripper_r_finger_tip_joint: {open: 0.548, closed: 0.0}
locked_joints:
  l_gripper_l_parallel_root_joint: 0.0
  l_gripper_r_parallel_root_joint: 0.0
  r_gripper_l_parallel_root_joint: 0.0
  r_gripper_r_parallel_root_joint: 0.0
# The SRDF's tuck_right_arm and tuck_left_arm (the draft's rest) fold the arms across the
# body with the forearms touching. The PR2's "untucked" posture (pr2_tuck_arms_action:
# shoulder pans +-0.4, elbows -2.25, the rest at 0) holds the upper arms level, the elbows
# 0.41 m ahead at shoulder height: with the torso down (0.79 m) they are in the living
# room's table and the kitchen's worktop at their default spots, 0.40 m ahead. So the rest
# lowers the upper arms (shoulder lift 1.1 of 1.40; the elbows 0.20 m ahead), the forearms
# raised forward and the grippers bent up (their tool frames 0.31 m ahead of the base), and
# raises the torso (0.3 m of its 0.31, within its soft limit 0.305), as the PR2 works: the
# elbows at 0.73 m, the grippers at 1.18 m; the pairs of links the SRDF checks are 12 cm
# apart at the nearest. (The arms lower still, lift 1.3, bring the elbows near the base,
# where the fast collision check's false positives near rest exceed test_collision's 10 %.)
postures:
  arms_down:
    torso_lift_joint: 0.3
    l_shoulder_pan_joint: 0.5
    l_shoulder_lift_joint: 1.1
    l_upper_arm_roll_joint: 0.0
    l_elbow_flex_joint: -2.1
    l_forearm_roll_joint: 0.0
    l_wrist_flex_joint: -0.8
    l_wrist_roll_joint: 0.0
    r_shoulder_pan_joint: -0.5
    r_shoulder_lift_joint: 1.1
    r_upper_arm_roll_joint: 0.0
    r_elbow_flex_joint: -2.1
    r_forearm_roll_joint: 0.0
    r_wrist_flex_joint: -0.8
    r_wrist_roll_joint: 0.0
rest: [arms_down, hands_open]
