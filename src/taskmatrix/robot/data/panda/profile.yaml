name: panda
description: Franka Emika Panda, 7-joint arm on a fixed base with its 2-finger parallel gripper (panda.urdf)
urdf: package://example-robot-data/robots/panda_description/urdf/panda.urdf
srdf: package://example-robot-data/robots/panda_description/srdf/panda.srdf
# An arm bolted where it is put, facing +x of panda_link0. No height: its root stands on the
# floor at a scene's spot (a scene whose spot is on a table gives the placement's z); from
# there the living room's table top (0.75 m) is in reach, 0.45 m ahead of the base.
base:
  type: fixed
  front: "+x"
# No head: the URDF has no camera (nor a neck), so the Panda has nothing to look with and
# fixate fails saying so. A Panda with a camera on its hand would name it here, with the
# arm as the head's group (head: {group: arm, view_frame: ..., view_axis: ...}).
hands:
  right:
    arm: arm                 # the SRDF's group: panda_joint1 ... panda_joint7
    grasp_frame: panda_hand_tcp
    approach_axis: [0, 0, 1]
    # the two fingers slide 0 to 0.04 m each (joint2 mimics joint1 in the URDF: both listed)
    fingers:
      panda_finger_joint1: {open: 0.04, closed: 0.0}
      panda_finger_joint2: {open: 0.04, closed: 0.0}
rest: [default, hands_open]  # the SRDF's 'default' (the arm's ready posture), hands open
