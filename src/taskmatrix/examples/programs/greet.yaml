# Face and wave to a moving person at once (paper §V): fixate on the visitor's head while it
# walks through the room (the base turns to face it), and wave meanwhile.
#   taskmatrix demo greet --robot talos
machine: greet
description: face a walking person and wave to them at the same time
params:
  person: {type: string, default: visitor.head, help: "whom to look at: an agent's frame"}
  times: {type: integer, default: 3, help: swings of the hand to each side}
states:
  # a robot that cannot turn to the person (a fixed base, the person behind it) fails
  # after 2 s out of its head's reach, rather than wave while looking away
  face: {task: fixate, args: {target: $person, lost_after: 2.0}}
  wave: {task: wave, args: {times: $times}}
start: [face, wave]
transitions:
  - {from: wave, on: task-complete, terminate: face}
