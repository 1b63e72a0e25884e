# Reach for the tennis ball, then close the hand on it (paper Fig. 3): one program after the
# other. Afterwards the ball moves with the hand.
#   taskmatrix run examples/tasks/grasp_ball.yaml --robot romeo --scene living_room
description: reach for the tennis ball and grasp it
sequence:
  - {task: reach, params: {target: ball, hand: auto}}
  - {task: grasp, params: {object: ball, hand: auto}}
