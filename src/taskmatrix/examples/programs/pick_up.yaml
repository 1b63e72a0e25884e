# Pick an object up: reach for it, close the hand on it, lift it (paper Fig. 3).
#   taskmatrix demo pick_up --robot talos
#   taskmatrix run examples/programs/pick_up.yaml --robot romeo --scene living_room --param object=cup_1
machine: pick_up
description: reach for an object, grasp it and lift it
params:
  object: {type: string, default: ball, help: the object to pick up}
  hand: {type: string, default: auto, help: "left, right, or auto (the grasp skill chooses)"}
  height: {type: number, default: 0.15, help: metres to lift it by}
states:
  reach: {task: reach, args: {target: $object, hand: $hand, use_base: true}}
  grasp: {task: grasp, args: {object: $object, hand: $hand}}
  lift: {task: position, args: {object: $object, target: {xyz: [0.0, 0.0, $height], relative: true}}}
start: [reach]
transitions:
  - {from: reach, on: task-complete, execute: grasp}
  - {from: grasp, on: task-complete, execute: lift}
