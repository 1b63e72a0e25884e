# Input of taskmatrix.robot.srdf_gen for TIAGo with the Hey5 hand (tiago.urdf, no SRDF in
# example-robot-data):
#   python -m taskmatrix.robot.srdf_gen \
#     .../example-robot-data/robots/tiago_description/robots/tiago.urdf \
#     --package-dir .../cmeel.prefix/share --samples 1000000 --seed 0 \
#     --groups-from src/taskmatrix/robot/data/tiago/tiago_setup.yaml \
#     -o src/taskmatrix/robot/data/tiago/tiago.srdf
#
# The wheels are continuous joints (sampled in [-pi, pi]); the casters are fixed joints.
#
# The Hey5 hand has three motors: hand_index_joint, hand_mrl_joint (middle, ring, little) and
# hand_thumb_joint. Their child links are 1 mm spheres at the palm's origin and move nothing.
# The phalanges hang on 33 more joints (per finger: abd, then virtual_i / flex_i pairs) that
# the URDF has no <mimic> for: each is coupled to its motor through a "Hey5Reducer"
# <transmission> (joint = reduction * (motor - deadBandUpper), clamped to its saturation
# limits), and PAL's own MoveIt setup lists them as passive joints. Pinocchio loads all 36 as
# ordinary joints, so the hand group has them all and the hand states set every one of them
# from the motor values through those transmissions. virtual_i and flex_i always get the same
# angle.
# - hand_open: motors at 0 (PAL's "open" motion ends there; anything below 0 leaves the
#   phalanges at their saturation 0 too): every phalanx straight.
# - hand_closed: motors at their upper limits; the flexors reach pi/5 (40 degrees for the
#   thumb) per joint, the abductors saturate. Fingertips (in the palm frame): sum of the ten
#   tip-to-tip distances 1.112 m open, 0.291 m closed; thumb to index tip 90 mm open, 32 mm
#   closed. At these limits the fist touches itself: the proximal phalanges of index, ring and
#   little and the thumb's distal phalanx meet hand_palm_link, the thumb's distal phalanx meets
#   the index and middle tips, and thumb_flex_1 meets thumb_abd (those pairs stay checked:
#   they are apart when the hand is open).

groups:
  arm: [arm_1_joint, arm_2_joint, arm_3_joint, arm_4_joint, arm_5_joint, arm_6_joint,
        arm_7_joint]
  torso: [torso_lift_joint]
  head: [head_1_joint, head_2_joint]
  hand: [hand_index_joint, hand_mrl_joint, hand_thumb_joint,
         hand_thumb_abd_joint, hand_thumb_virtual_1_joint, hand_thumb_flex_1_joint,
         hand_thumb_virtual_2_joint, hand_thumb_flex_2_joint,
         hand_index_abd_joint, hand_index_virtual_1_joint, hand_index_flex_1_joint,
         hand_index_virtual_2_joint, hand_index_flex_2_joint, hand_index_virtual_3_joint,
         hand_index_flex_3_joint,
         hand_middle_abd_joint, hand_middle_virtual_1_joint, hand_middle_flex_1_joint,
         hand_middle_virtual_2_joint, hand_middle_flex_2_joint, hand_middle_virtual_3_joint,
         hand_middle_flex_3_joint,
         hand_ring_abd_joint, hand_ring_virtual_1_joint, hand_ring_flex_1_joint,
         hand_ring_virtual_2_joint, hand_ring_flex_2_joint, hand_ring_virtual_3_joint,
         hand_ring_flex_3_joint,
         hand_little_abd_joint, hand_little_virtual_1_joint, hand_little_flex_1_joint,
         hand_little_virtual_2_joint, hand_little_flex_2_joint, hand_little_virtual_3_joint,
         hand_little_flex_3_joint]

group_states:
  arm_rest:         # arm tucked, as PAL's "home"
    group: arm
    joints:
      arm_1_joint: 0.2
      arm_2_joint: -1.34
      arm_3_joint: -0.2
      arm_4_joint: 1.94
      arm_5_joint: -1.57
      arm_6_joint: 1.37
      arm_7_joint: 0.0
  torso_low:
    group: torso
    joints: {torso_lift_joint: 0.0}
  torso_high:
    group: torso
    joints: {torso_lift_joint: 0.35}
  head_forward:
    group: head
    joints: {head_1_joint: 0.0, head_2_joint: 0.0}
  hand_open:
    group: hand
    joints:
      hand_index_joint: 0.0
      hand_mrl_joint: 0.0
      hand_thumb_joint: 0.0
      hand_thumb_abd_joint: 0.0
      hand_thumb_virtual_1_joint: 0.0
      hand_thumb_flex_1_joint: 0.0
      hand_thumb_virtual_2_joint: 0.0
      hand_thumb_flex_2_joint: 0.0
      hand_index_abd_joint: 0.0
      hand_index_virtual_1_joint: 0.0
      hand_index_flex_1_joint: 0.0
      hand_index_virtual_2_joint: 0.0
      hand_index_flex_2_joint: 0.0
      hand_index_virtual_3_joint: 0.0
      hand_index_flex_3_joint: 0.0
      hand_middle_abd_joint: 0.0
      hand_middle_virtual_1_joint: 0.0
      hand_middle_flex_1_joint: 0.0
      hand_middle_virtual_2_joint: 0.0
      hand_middle_flex_2_joint: 0.0
      hand_middle_virtual_3_joint: 0.0
      hand_middle_flex_3_joint: 0.0
      hand_ring_abd_joint: 0.0
      hand_ring_virtual_1_joint: 0.0
      hand_ring_flex_1_joint: 0.0
      hand_ring_virtual_2_joint: 0.0
      hand_ring_flex_2_joint: 0.0
      hand_ring_virtual_3_joint: 0.0
      hand_ring_flex_3_joint: 0.0
      hand_little_abd_joint: 0.0
      hand_little_virtual_1_joint: 0.0
      hand_little_flex_1_joint: 0.0
      hand_little_virtual_2_joint: 0.0
      hand_little_flex_2_joint: 0.0
      hand_little_virtual_3_joint: 0.0
      hand_little_flex_3_joint: 0.0
  hand_closed:
    group: hand
    joints:
      hand_index_joint: 6.80678408278
      hand_mrl_joint: 9.25024503557
      hand_thumb_joint: 6.28318530718
      hand_thumb_abd_joint: 1.57079632679
      hand_thumb_virtual_1_joint: 0.6981317008
      hand_thumb_flex_1_joint: 0.6981317008
      hand_thumb_virtual_2_joint: 0.6981317008
      hand_thumb_flex_2_joint: 0.6981317008
      hand_index_abd_joint: 0.523598775598
      hand_index_virtual_1_joint: 0.6283185307
      hand_index_flex_1_joint: 0.6283185307
      hand_index_virtual_2_joint: 0.6283185307
      hand_index_flex_2_joint: 0.6283185307
      hand_index_virtual_3_joint: 0.6283185307
      hand_index_flex_3_joint: 0.6283185307
      hand_middle_abd_joint: 0.0
      hand_middle_virtual_1_joint: 0.6283185307
      hand_middle_flex_1_joint: 0.6283185307
      hand_middle_virtual_2_joint: 0.6283185307
      hand_middle_flex_2_joint: 0.6283185307
      hand_middle_virtual_3_joint: 0.6283185307
      hand_middle_flex_3_joint: 0.6283185307
      hand_ring_abd_joint: -0.261799387799
      hand_ring_virtual_1_joint: 0.6283185307
      hand_ring_flex_1_joint: 0.6283185307
      hand_ring_virtual_2_joint: 0.6283185307
      hand_ring_flex_2_joint: 0.6283185307
      hand_ring_virtual_3_joint: 0.6283185307
      hand_ring_flex_3_joint: 0.6283185307
      hand_little_abd_joint: -0.523598775598
      hand_little_virtual_1_joint: 0.6283185307
      hand_little_flex_1_joint: 0.6283185307
      hand_little_virtual_2_joint: 0.6283185307
      hand_little_flex_2_joint: 0.6283185307
      hand_little_virtual_3_joint: 0.6283185307
      hand_little_flex_3_joint: 0.6283185307

disable_collisions:
  - links: [arm_1_link, torso_fixed_column_link]
    why: >-
      The column's collision box (0.23 x 0.23 x 0.55 m) overlaps arm_1_link's mesh by 3 to
      10 mm, whatever arm_1's angle, whenever the torso is below about 0.11 m (so also at the
      default configuration), yet the shoulder sits on the lift and cannot reach the column.
      Left checked, torso_low (0.0, TIAGo's usual transport height) would always be in
      self-collision. Sampling finds it in collision at the default configuration but in only
      about a third of the samples, so it is neither Default nor Never.

collision_free:
  rest_low: [arm_rest, torso_low, head_forward, hand_open]
  rest_high: [arm_rest, torso_high, head_forward, hand_open]
