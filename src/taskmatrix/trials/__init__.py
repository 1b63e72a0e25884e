"""Randomized trials of the primitives and demos on every bundled robot (issue 8).

A trial is a pure function of its key ``(robot, task, seed, feasible)`` and of the
:class:`Parts` its robot's body has (a base that walks, a head, a hand with fingers):
:func:`generate` draws its scene (object, clutter, start posture) from the key alone, within
reach of where the robot stands when it cannot walk, and makes a trial whose task needs a
part the robot lacks one of :data:`LACKING_KINDS`, counted apart;
:func:`run_trials` runs many in parallel, in local worker processes or on a Ray cluster,
each from the state of a process that has just loaded its robot, so that the same keys give
the same outcomes either way; :func:`summarize` turns the outcomes into the figures the
benchmark reports. See ``docs/robustness.md``.
"""

from taskmatrix.trials.execute import Outcome, run_trial
from taskmatrix.trials.generator import EXPECTED_FAILURES, EXPECTED_LACKS, generate, keys
from taskmatrix.trials.pool import TrialPoolError, run_trials
from taskmatrix.trials.spec import (
           INFEASIBLE_KINDS,
           LACKING_KINDS,
           ROBOTS,
           TASKS,
           Expectation,
           Parts,
           Step,
           Trial,
           TrialKey,
)
from taskmatrix.trials.summary import summarize

__all__ = ["EXPECTED_FAILURES", "EXPECTED_LACKS", "INFEASIBLE_KINDS", "LACKING_KINDS", "ROBOTS",
           "TASKS", "Expectation", "Outcome", "Parts", "Step", "Trial", "TrialKey",
           "TrialPoolError", "generate", "keys", "run_trial", "run_trials", "summarize"]
