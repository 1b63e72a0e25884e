# Face and wave to a moving person at once (paper §V): fixate on the visitor's head while it
# walks through the room (the base turns to face it), and wave meanwhile.
#   taskmatrix demo greet --robot talos
machine: greet
description: face a walking person and wave to them at the same time
params:
  person: {type: string, default: visitor.head, help: "whom to look at: an agent's frame"}
  times: {type: integer, default: 3, help: swings of the hand to each side}
states:
  face: {task: fixate, args: {target: $person}}
  wave: {task: wave, args: {times: $times}}
start: [face, wave]
transitions:
  - {from: wave, on: task-complete, terminate: face}
