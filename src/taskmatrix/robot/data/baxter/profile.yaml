name: baxter
description: Rethink Robotics Baxter, two 7-joint arms on a fixed pedestal, electric parallel grippers, a pan head with a camera (baxter.urdf)
urdf: package://example-robot-data/robots/baxter_description/urdf/baxter.urdf
srdf: package://example-robot-data/robots/baxter_description/srdf/baxter_manipulation.srdf
# Drafted by taskmatrix port from baxter.urdf and baxter_manipulation.srdf; the edits are
# the rest posture and the view axis (see below).
# The SRDF names every joint with the prefix 'baxter/', which the URDF lacks: its groups and
# its 'neutral' state are left out (taskmatrix check warns once), so the groups are written
# here. Its disabled collision pairs name links, and those it has right.
# The pedestal reaches 0.924 m below the root link 'base' (the torso's frame): Baxter stands
# on its pedestal's feet, its shoulders 1.25 m up.
base:
  type: fixed
  height: 0.924
  front: "+x"
head:
  group: head
  view_frame: head_camera_link
  view_axis: [0, 0, 1]          # the camera's z looks forward (its x points sideways)
groups:
  head: [head_pan]
  left_arm: [left_s0, left_s1, left_e0, left_e1, left_w0, left_w1, left_w2]
  right_arm: [right_s0, right_s1, right_e0, right_e1, right_w0, right_w1, right_w2]
# The electric grippers as this URDF has them: each finger slides 0 to 20.8 mm, the fingers
# 57 mm apart at the most (the gripper's narrow finger slot). The living room's ball and cups
# (6.6 and 7 cm across) do not fit: Rethink's wider finger slots would, with a URDF that has
# them.
hands:
  left:
    arm: left_arm
    grasp_frame: left_gripper
    approach_axis: [0, 0, 1]
    fingers:
      l_gripper_l_finger_joint: {open: 0.020833, closed: 0.0}
      l_gripper_r_finger_joint: {open: -0.020833, closed: 0.0}
  right:
    arm: right_arm
    grasp_frame: right_gripper
    approach_axis: [0, 0, 1]
    fingers:
      r_gripper_l_finger_joint: {open: 0.020833, closed: 0.0}
      r_gripper_r_finger_joint: {open: -0.020833, closed: 0.0}
# Every joint at zero (the draft's rest) stretches the arms out sideways, the wrists 0.91 m
# to either side. The rest is Baxter's own untucked posture (baxter_interface's neutral
# pose: s1 -0.55, e1 0.75, w1 1.26, the rest at zero), the grippers pointing down in front.
postures:
  untucked:
    left_s1: -0.55
    left_e1: 0.75
    left_w1: 1.26
    right_s1: -0.55
    right_e1: 0.75
    right_w1: 1.26
rest: [untucked, hands_open]
