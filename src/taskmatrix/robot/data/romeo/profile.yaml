name: romeo
description: Aldebaran Romeo, 1.4 m humanoid with 12-joint hands (romeo.urdf)
urdf: package://example-robot-data/robots/romeo_description/urdf/romeo.urdf
srdf: package://example-robot-data/robots/romeo_description/srdf/romeo.srdf
base:
  type: planar
  locked: [l_leg, r_leg]
  standing: half_sitting
  soles: [l_sole, r_sole]
# Romeo's SRDF has its arm groups commented out: they are written here.
groups:
  torso: [TrunkYaw]
  l_arm: {chain: [torso, l_gripper]}
  r_arm: {chain: [torso, r_gripper]}
  l_arm_torso: {groups: [torso, l_arm]}
  r_arm_torso: {groups: [torso, r_arm]}
  head: [NeckYaw, NeckPitch, HeadPitch, HeadRoll]
torso: torso
head:
  group: head
  view_frame: gaze
  view_axis: [1, 0, 0]
# Romeo's fingers are curled at zero and straight at their upper limit (measured by FK:
# fingertip to wrist 0.118 m at zero, 0.152 m at the upper limit).
hands:
  left:
    arm: l_arm
    grasp_frame: {name: left_grasp, parent: l_gripper, xyz: [0.02, 0.025, 0.0]}
    approach_axis: [1, 0, 0]
    fingers:
      LHand: {open: 1.0, closed: 0.0}
      LFinger12: {open: 1.06, closed: 0.0}
      LFinger13: {open: 1.06, closed: 0.0}
      LFinger21: {open: 1.06, closed: 0.0}
      LFinger22: {open: 1.06, closed: 0.0}
      LFinger23: {open: 1.06, closed: 0.0}
      LFinger31: {open: 1.06, closed: 0.0}
      LFinger32: {open: 1.06, closed: 0.0}
      LFinger33: {open: 1.06, closed: 0.0}
      LThumb1: {open: -0.5, closed: 0.0}
      LThumb2: {open: 1.06, closed: 0.0}
      LThumb3: {open: 1.06, closed: 0.0}
  right:
    arm: r_arm
    grasp_frame: {name: right_grasp, parent: r_gripper, xyz: [0.02, 0.025, 0.0]}
    approach_axis: [1, 0, 0]
    fingers:
      RHand: {open: 1.0, closed: 0.0}
      RFinger12: {open: 1.06, closed: 0.0}
      RFinger13: {open: 1.06, closed: 0.0}
      RFinger21: {open: 1.06, closed: 0.0}
      RFinger22: {open: 1.06, closed: 0.0}
      RFinger23: {open: 1.06, closed: 0.0}
      RFinger31: {open: 1.06, closed: 0.0}
      RFinger32: {open: 1.06, closed: 0.0}
      RFinger33: {open: 1.06, closed: 0.0}
      RThumb1: {open: -0.5, closed: 0.0}
      RThumb2: {open: 1.06, closed: 0.0}
      RThumb3: {open: 1.06, closed: 0.0}
# The URDF gives the hand joints no velocity limit.
velocity_limits:
  LHand: 1.5
  LFinger12: 1.5
  LFinger13: 1.5
  LFinger21: 1.5
  LFinger22: 1.5
  LFinger23: 1.5
  LFinger31: 1.5
  LFinger32: 1.5
  LFinger33: 1.5
  LThumb1: 1.5
  LThumb2: 1.5
  LThumb3: 1.5
  RHand: 1.5
  RFinger12: 1.5
  RFinger13: 1.5
  RFinger21: 1.5
  RFinger22: 1.5
  RFinger23: 1.5
  RFinger31: 1.5
  RFinger32: 1.5
  RFinger33: 1.5
  RThumb1: 1.5
  RThumb2: 1.5
  RThumb3: 1.5
rest: [half_sitting, hands_open]
