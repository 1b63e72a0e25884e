# Pass a held tool's task frame over a spot while looking at the spot (one step of the
# vacuum demo: paper Fig. 7). The tool's suction takes the debris in as it passes.
machine: clean_spot
description: position the tool's nozzle over a piece of debris, looking at it
params:
  tool: {type: string, default: vacuum, help: the held tool}
  piece: {type: string, required: true, help: the piece of debris}
states:
  look: {task: fixate, args: {target: $piece, turn_base: false}}
  sweep: {task: position, args: {object: "${tool}.nozzle", target: $piece, use_base: true}}
start: [look, sweep]
transitions:
  - {from: sweep, on: task-complete, terminate: look}
