# Tidy up the living room: put the ball and the cups on the bookshelf's middle board, one
# after the other. Each is picked with the right hand, or, when that grasp fails, with the
# left (pick_and_place.yaml).
#   taskmatrix demo tidy_up --robot talos
machine: tidy_up
description: put the ball and the cups on the shelf
states:
  ball: {machine: pick_and_place.yaml, args: {object: ball, place: shelf.slot_1}}
  cup_1: {machine: pick_and_place.yaml, args: {object: cup_1, place: shelf.slot_2}}
  cup_2: {machine: pick_and_place.yaml, args: {object: cup_2, place: shelf.slot_3}}
start: [ball]
transitions:
  - {from: ball, on: task-complete, execute: cup_1}
  - {from: cup_1, on: task-complete, execute: cup_2}
