# Look at the vacuum cleaner for three seconds (paper Fig. 5): it stands behind the robot's
# left shoulder, so the base turns while the head orients.
#   taskmatrix run examples/tasks/fixate_vacuum.yaml --robot g1 --scene living_room
task: fixate
params: {target: vacuum, duration: 3}
