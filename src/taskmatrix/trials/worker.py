"""A trial worker process: ``python -m taskmatrix.trials.worker`` runs one robot's trials.

It reads one JSON object on standard input, ``{"robot": NAME, "keys": [[robot, task, seed,
feasible], ...]}``, loads the robot and its skill set once, then runs each trial (drawn for
the :class:`~taskmatrix.trials.spec.Parts` its body has, and the kinds of object its hands
take: :func:`~taskmatrix.trials.families.measure`) in a child
forked from that state (:func:`~taskmatrix.trials.isolation.run_forked`) and writes each
outcome as one JSON line on standard output as soon as it has it. Anything else the libraries
print goes to standard error (standard output is moved there while the worker runs, so that
the answer stays readable). A robot that cannot be loaded gives one outcome per trial, each
``error`` with the reason.

The same worker serves the local pool and the Ray backend (:mod:`taskmatrix.trials.pool`):
the results of a trial do not depend on which ran it.
"""

from __future__ import annotations

import json
import os
import sys
import warnings
from typing import IO, Any

from taskmatrix.trials.execute import Outcome
from taskmatrix.trials.families import measure
from taskmatrix.trials.generator import generate
from taskmatrix.trials.isolation import run_forked
from taskmatrix.trials.spec import Parts, TrialKey


def serve(request: dict[str, Any], out: IO[str]) -> None:
    """Run the request's trials, writing one outcome per line to ``out``."""
    from taskmatrix.errors import TaskMatrixError
    from taskmatrix.robot.model import load_robot
    from taskmatrix.skills.pinocchio import make_skills

    keys = [TrialKey(str(r), str(t), int(s), bool(f)) for r, t, s, f in request["keys"]]
    try:
        robot = load_robot(request["robot"])
        skills = make_skills(robot, seed=0)
    except (TaskMatrixError, OSError) as exc:
        for key in keys:
            outcome = Outcome.blank(generate(key))
            outcome.status = "error"
            outcome.verdict = outcome.reason = f"the robot cannot be loaded: {exc}"
            out.write(json.dumps(outcome.to_dict()) + "\n")
            out.flush()
        return
    # what the body has, and the kinds of object its hands take (measured on them): the
    # trials are drawn for it
    parts = Parts.of(skills.body, takes=measure(skills.grasping))
    for key in keys:
        outcome = run_forked(generate(key, parts), robot, skills)
        out.write(json.dumps(outcome.to_dict()) + "\n")
        out.flush()


def main() -> int:
    """Read the request on standard input, answer on standard output."""
    warnings.simplefilter("ignore")
    answer = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)  # what the libraries print (even from C) goes to standard error
    sys.stdout = sys.stderr
    serve(json.loads(sys.stdin.read()), answer)
    answer.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
