# Take an object out from under a board and put it down elsewhere: the bundled put_down
# (reach, grasp, carry while looking at it, let go) without pick_up's lift, which goes 15 cm
# straight up, into a board 6 cm over a mug. The carry lifts the object off what it stands
# on by 3 cm first (the position task does), then finds its own way out from under.
machine: take_out_and_put_down
description: take an object, then put it down on the target while looking at it
params:
  object: {type: string, required: true, help: the object to take out}
  target: {type: string, required: true, help: "what to put it on: an object, or a task frame"}
states:
  reach: {task: reach, args: {target: $object, use_base: true}}
  grasp: {task: grasp, args: {object: $object}}
  look: {task: fixate, args: {target: $object, turn_base: false}}
  place: {task: position, args: {object: $object, target: $target, use_base: true}}
  let_go: {task: release, args: {object: $object}}
start: [reach]
transitions:
  - {from: reach, on: task-complete, execute: grasp}
  - {from: grasp, on: task-complete, execute: [look, place]}
  - {from: place, on: task-complete, execute: let_go}
  - {from: let_go, on: task-complete, terminate: look}
