# Tidy up the living room: put each object in its place, one after the other (by default the
# ball and the cups on the bookshelf's middle board). Each is picked with the right hand, or,
# when that grasp fails, with the left (pick_and_place.yaml).
#   taskmatrix demo tidy_up --robot talos
#   taskmatrix run tidy_up --robot talos --scene living_room \
#     --param 'moves=[{object: cup_2, place: shelf.slot_1}]'
machine: tidy_up
description: put each object in its place (the ball and the cups on the shelf)
params:
  moves:
    type: list
    items: {object: string, place: string}
    default:
      - {object: ball, place: shelf.slot_1}
      - {object: cup_1, place: shelf.slot_2}
      - {object: cup_2, place: shelf.slot_3}
    help: what to put where, in order
states:
  move:
    foreach: $moves
    as: move
    machine: pick_and_place.yaml
    args: {object: $move.object, place: $move.place}
start: [move]
