# Put an object down while looking at it, then let go (paper Fig. 6: fixate + position +
# release). It picks the object up first, so that it runs from the scene as it is.
#   taskmatrix demo put_down --robot talos
machine: put_down
description: pick the object up, then put it down on the target while looking at it, and let go
params:
  object: {type: string, default: ball, help: the object to put down}
  target: {type: string, default: table, help: "what to put it on: an object, or a task frame (shelf.slot_2)"}
states:
  pick: {machine: pick_up.yaml, args: {object: $object}}
  look: {task: fixate, args: {target: $object, turn_base: false}}
  place: {task: position, args: {object: $object, target: $target, use_base: true}}
  let_go: {task: release, args: {object: $object}}
start: [pick]
transitions:
  - {from: pick, on: task-complete, execute: [look, place]}
  - {from: place, on: task-complete, execute: let_go}
  - {from: let_go, on: task-complete, terminate: look}
