# Vacuum the floor (paper Fig. 7): grasp the vacuum cleaner by its handle, then position its
# nozzle over each piece of debris while fixating on it. A piece is taken in when the nozzle
# passes over it (the vacuum's suction in the scene). Which pieces: every object of the scene
# tagged debris, whatever their number, in the scene file's order (or --param pieces=[...]).
#   taskmatrix demo vacuum --robot talos
machine: vacuum
description: grasp the vacuum, then pass its nozzle over each piece of debris while looking at it
params:
  tool: {type: string, default: vacuum, help: the vacuum cleaner}
  pieces:
    type: list
    items: string
    default: {tagged: debris}
    help: the pieces to take in, in order (default every object tagged debris)
states:
  reach: {task: reach, args: {target: $tool, use_base: true}}
  grasp: {task: grasp, args: {object: $tool}}
  clean: {foreach: $pieces, as: piece, machine: clean_spot.yaml, args: {tool: $tool, piece: $piece}}
start: [reach]
transitions:
  - {from: reach, on: task-complete, execute: grasp}
  - {from: grasp, on: task-complete, execute: clean}
