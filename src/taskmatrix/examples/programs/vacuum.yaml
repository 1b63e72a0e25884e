# Vacuum the floor (paper Fig. 7): grasp the vacuum cleaner by its handle, then position its
# nozzle over each piece of debris while fixating on it. A piece is taken in when the nozzle
# passes over it (the vacuum's suction in the scene).
#   taskmatrix demo vacuum --robot talos
machine: vacuum
description: grasp the vacuum, then pass its nozzle over each piece of debris while looking at it
params:
  tool: {type: string, default: vacuum}
states:
  reach: {task: reach, args: {target: $tool, use_base: true}}
  grasp: {task: grasp, args: {object: $tool}}
  spot_1: {machine: clean_spot.yaml, args: {tool: $tool, piece: debris_1}}
  spot_2: {machine: clean_spot.yaml, args: {tool: $tool, piece: debris_3}}
  spot_3: {machine: clean_spot.yaml, args: {tool: $tool, piece: debris_2}}
  spot_4: {machine: clean_spot.yaml, args: {tool: $tool, piece: debris_4}}
start: [reach]
transitions:
  - {from: reach, on: task-complete, execute: grasp}
  - {from: grasp, on: task-complete, execute: spot_1}
  - {from: spot_1, on: task-complete, execute: spot_2}
  - {from: spot_2, on: task-complete, execute: spot_3}
  - {from: spot_3, on: task-complete, execute: spot_4}
