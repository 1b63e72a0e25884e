# Input of taskmatrix.robot.srdf_gen for the Unitree G1 with Dex3 hands (no SRDF upstream):
#   python -m taskmatrix.robot.srdf_gen \
#     .../example-robot-data/robots/g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf \
#     --package-dir .../cmeel.prefix/share --samples 1000000 --seed 0 \
#     --groups-from src/taskmatrix/robot/data/g1/g1_setup.yaml \
#     -o src/taskmatrix/robot/data/g1/g1.srdf
#
# G1 has no neck (its head_link is fixed to the torso), hence no head group.
#
# Hands (checked by forward kinematics of the fingertips in the palm frame):
# - index_0/1 and middle_0/1 flex about the palm's z axis; 0 is the straight, open finger and
#   the other limit (-1.571/-1.745 on the left, +1.571/+1.745 on the right) curls it towards
#   the thumb: closed.
# - thumb_1 and thumb_2 flex the thumb: on the left -0.611 swings thumb_1 away from the fingers
#   (open) and +1.047 towards them (closed); thumb_2 is straight at 0 (open) and curled at
#   +1.745 (closed). The right hand mirrors the signs.
# - thumb_0 (axis y, symmetric +-1.047) turns the thumb about its own length so that it
#   opposes the index (one end) or the middle finger (the other end); neither end is an "open"
#   or a "closed" end, and the fingertips are farthest apart with it at 0, so it is 0 in both
#   hand states.
# Fingertip distances, thumb to index / to middle: open 0.236 / 0.238 m, closed 0.077 /
# 0.080 m (index to middle 0.057 m in both: they flex in parallel planes).
# At hands_closed the thumb, at its closed limits, just touches the palm (thumb_1 and thumb_2
# against hand_palm_link, under 0.3 mm): the fist's own contact. thumb_1 <= 0.70 would clear it.

groups:
  left_arm: [left_shoulder_pitch_joint, left_shoulder_roll_joint, left_shoulder_yaw_joint,
             left_elbow_joint, left_wrist_roll_joint, left_wrist_pitch_joint,
             left_wrist_yaw_joint]
  right_arm: [right_shoulder_pitch_joint, right_shoulder_roll_joint, right_shoulder_yaw_joint,
              right_elbow_joint, right_wrist_roll_joint, right_wrist_pitch_joint,
              right_wrist_yaw_joint]
  arms: [left_shoulder_pitch_joint, left_shoulder_roll_joint, left_shoulder_yaw_joint,
         left_elbow_joint, left_wrist_roll_joint, left_wrist_pitch_joint, left_wrist_yaw_joint,
         right_shoulder_pitch_joint, right_shoulder_roll_joint, right_shoulder_yaw_joint,
         right_elbow_joint, right_wrist_roll_joint, right_wrist_pitch_joint,
         right_wrist_yaw_joint]
  left_hand: [left_hand_thumb_0_joint, left_hand_thumb_1_joint, left_hand_thumb_2_joint,
              left_hand_index_0_joint, left_hand_index_1_joint, left_hand_middle_0_joint,
              left_hand_middle_1_joint]
  right_hand: [right_hand_thumb_0_joint, right_hand_thumb_1_joint, right_hand_thumb_2_joint,
               right_hand_index_0_joint, right_hand_index_1_joint, right_hand_middle_0_joint,
               right_hand_middle_1_joint]
  hands: [left_hand_thumb_0_joint, left_hand_thumb_1_joint, left_hand_thumb_2_joint,
          left_hand_index_0_joint, left_hand_index_1_joint, left_hand_middle_0_joint,
          left_hand_middle_1_joint, right_hand_thumb_0_joint, right_hand_thumb_1_joint,
          right_hand_thumb_2_joint, right_hand_index_0_joint, right_hand_index_1_joint,
          right_hand_middle_0_joint, right_hand_middle_1_joint]
  left_leg: [left_hip_pitch_joint, left_hip_roll_joint, left_hip_yaw_joint, left_knee_joint,
             left_ankle_pitch_joint, left_ankle_roll_joint]
  right_leg: [right_hip_pitch_joint, right_hip_roll_joint, right_hip_yaw_joint,
              right_knee_joint, right_ankle_pitch_joint, right_ankle_roll_joint]
  legs: [left_hip_pitch_joint, left_hip_roll_joint, left_hip_yaw_joint, left_knee_joint,
         left_ankle_pitch_joint, left_ankle_roll_joint, right_hip_pitch_joint,
         right_hip_roll_joint, right_hip_yaw_joint, right_knee_joint, right_ankle_pitch_joint,
         right_ankle_roll_joint]
  torso: [waist_yaw_joint, waist_roll_joint, waist_pitch_joint]

group_states:
  stand:            # knees slightly bent, feet flat (hip + knee + ankle pitch = 0)
    group: legs
    joints:
      left_hip_pitch_joint: -0.1
      left_hip_roll_joint: 0.0
      left_hip_yaw_joint: 0.0
      left_knee_joint: 0.2
      left_ankle_pitch_joint: -0.1
      left_ankle_roll_joint: 0.0
      right_hip_pitch_joint: -0.1
      right_hip_roll_joint: 0.0
      right_hip_yaw_joint: 0.0
      right_knee_joint: 0.2
      right_ankle_pitch_joint: -0.1
      right_ankle_roll_joint: 0.0
  # Arms down by the sides. At elbow 0 the G1 forearm points forward; 1.571 is straight, so
  # 1.3 bends the elbow by about 15 degrees. Shoulder roll 0.35 (about 20 degrees outwards)
  # keeps the hands clear of the hips: with stand and either hand state the nearest arm-to-body
  # distance is 28 mm (shoulder_roll_link to torso_link).
  arms_rest:
    group: arms
    joints:
      left_shoulder_pitch_joint: 0.0
      left_shoulder_roll_joint: 0.35
      left_shoulder_yaw_joint: 0.0
      left_elbow_joint: 1.3
      left_wrist_roll_joint: 0.0
      left_wrist_pitch_joint: 0.0
      left_wrist_yaw_joint: 0.0
      right_shoulder_pitch_joint: 0.0
      right_shoulder_roll_joint: -0.35
      right_shoulder_yaw_joint: 0.0
      right_elbow_joint: 1.3
      right_wrist_roll_joint: 0.0
      right_wrist_pitch_joint: 0.0
      right_wrist_yaw_joint: 0.0
  hands_open:
    group: hands
    joints:
      left_hand_thumb_0_joint: 0.0
      left_hand_thumb_1_joint: -0.61086523
      left_hand_thumb_2_joint: 0.0
      left_hand_index_0_joint: 0.0
      left_hand_index_1_joint: 0.0
      left_hand_middle_0_joint: 0.0
      left_hand_middle_1_joint: 0.0
      right_hand_thumb_0_joint: 0.0
      right_hand_thumb_1_joint: 0.61086523
      right_hand_thumb_2_joint: 0.0
      right_hand_index_0_joint: 0.0
      right_hand_index_1_joint: 0.0
      right_hand_middle_0_joint: 0.0
      right_hand_middle_1_joint: 0.0
  hands_closed:
    group: hands
    joints:
      left_hand_thumb_0_joint: 0.0
      left_hand_thumb_1_joint: 1.04719755
      left_hand_thumb_2_joint: 1.74532925
      left_hand_index_0_joint: -1.57079632
      left_hand_index_1_joint: -1.74532925
      left_hand_middle_0_joint: -1.57079632
      left_hand_middle_1_joint: -1.74532925
      right_hand_thumb_0_joint: 0.0
      right_hand_thumb_1_joint: -1.04719755
      right_hand_thumb_2_joint: -1.74532925
      right_hand_index_0_joint: 1.57079632
      right_hand_index_1_joint: 1.74532925
      right_hand_middle_0_joint: 1.57079632
      right_hand_middle_1_joint: 1.74532925

# Verified by the generator once the pairs are disabled (it refuses to write the SRDF if not).
collision_free:
  rest: [stand, arms_rest, hands_open]
  arms_rest_legs_straight: [arms_rest, hands_open]
