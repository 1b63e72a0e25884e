# Pick an object up, lift it, and put it at a place, with recovery: when the grasp fails, open
# that hand and draw it back, then reach again with the other hand and grasp with that one.
machine: pick_and_place
description: pick up an object (trying the other hand when a grasp fails) and put it on a place
params:
  object: {type: string, required: true}
  place: {type: string, required: true, help: "an object or a task frame (shelf.slot_1)"}
  first: {type: string, default: right, help: the hand to try first}
  second: {type: string, default: left, help: the hand to try when that one fails}
states:
  reach: {task: reach, args: {target: $object, hand: $first, use_base: true}}
  grasp: {task: grasp, args: {object: $object, hand: $first}}
  back_off: {task: release, args: {hand: $first}}
  reach_other: {task: reach, args: {target: $object, hand: $second, use_base: true}}
  grasp_other: {task: grasp, args: {object: $object, hand: $second}}
  lift: {task: position, args: {object: $object, target: {xyz: [0.0, 0.0, 0.15], relative: true}}}
  carry: {task: position, args: {object: $object, target: $place, use_base: true}}
  let_go: {task: release, args: {object: $object}}
start: [reach]
transitions:
  - {from: reach, on: task-complete, execute: grasp}
  - {from: reach, on: task-failed, execute: reach_other}
  - {from: grasp, on: task-complete, execute: lift}
  - {from: grasp, on: task-failed, execute: back_off}
  - {from: back_off, on: task-complete, execute: reach_other}
  - {from: reach_other, on: task-complete, execute: grasp_other}
  - {from: grasp_other, on: task-complete, execute: lift}
  - {from: lift, on: task-complete, execute: carry}
  - {from: carry, on: task-complete, execute: let_go}
