# Reach for the tennis ball on the living room's table: a collision-free motion to where a
# hand can grasp it (paper §IV-C 1). `hand: auto` lets the grasp skill choose the hand.
#   taskmatrix run examples/tasks/reach_ball.yaml --robot talos --scene living_room
task: reach
params: {target: ball, hand: auto}
