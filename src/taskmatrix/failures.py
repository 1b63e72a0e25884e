"""What kind of failure ended a task: one small, closed vocabulary, from the skills to ``--json``.

A failure carries a kind beside its reason (the reason says, in words, what failed; the kind
says what sort of thing it was, so that a program can act on it without reading the words).
The skills' typed results name theirs (:attr:`taskmatrix.skills.types.IKStatus.kind`,
:attr:`~taskmatrix.skills.types.PlanStatus.kind`,
:attr:`~taskmatrix.skills.grasp_types.FingerClosure.kind`), so do the errors
(:attr:`taskmatrix.errors.TaskMatrixError.failure_kind`); a task's
:class:`~taskmatrix.tasks.base.Fail` must give one, the ``task-failed`` message carries it, a
machine passes the kind of the failure that made it fail up with the cause, and the run's
result, its trace and ``taskmatrix run --json`` show it as ``"kind"`` beside ``"reason"``.

This module imports nothing of taskmatrix: the skill interfaces, the errors and the tasks all
may import it.
"""

from __future__ import annotations

from enum import StrEnum


class FailureKind(StrEnum):
    """The kind of a failure (its value is what ``--json`` prints).

    - ``unreachable``: a pose or configuration the robot cannot get to: no inverse-kinematics
      solution, beyond the chain's reach, outside the joint limits;
    - ``collision``: where the robot would have to be, or the way there, is in collision;
    - ``no-grasp``: no grasp to try: the grasp skill offers no candidate, the object is too
      wide for the hand, there is no free straight approach, a closing does not hold;
    - ``timeout``: a budget ran out: the planner's time, the run's time, a task's own limit of
      tries;
    - ``precondition``: a precondition was false when the task started, or an incondition
      became false while it ran;
    - ``resource``: a body part the task needs is held by another running task;
    - ``lost-object``: the object is not where the task needs it: it moved away (knocked,
      rolling), was dropped, or no hand holds it;
    - ``bad-input``: a parameter that cannot be used here: an unknown object, a hand, group
      or posture the robot lacks, a state whose program cannot be built;
    - ``internal``: an unexpected error in a task's hook (a skill request that cannot be
      posed): a fault of the task, not of the world.
    """

    UNREACHABLE = "unreachable"
    """No inverse-kinematics solution, out of reach, outside the joint limits."""
    COLLISION = "collision"
    """The goal, or every way to it, is in collision."""
    NO_GRASP = "no-grasp"
    """No grasp candidate, too wide for the hand, no free approach, a closing that slips."""
    TIMEOUT = "timeout"
    """A budget ran out: planning time, the run's time, a task's own limit of tries."""
    PRECONDITION = "precondition"
    """A precondition (at the start) or an incondition (while running) is false."""
    RESOURCE = "resource"
    """A body part the task needs is held by another running task."""
    LOST_OBJECT = "lost-object"
    """The object moved away, was dropped, or is not held."""
    BAD_INPUT = "bad-input"
    """A parameter that cannot be used: an unknown object, a hand the robot lacks."""
    INTERNAL = "internal"
    """An unexpected error in a task's hook."""
