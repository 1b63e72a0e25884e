"""Messages between task programs and the machines that run them (paper §IV-D)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from taskmatrix.failures import FailureKind

TASK_COMPLETE = "task-complete"
TASK_FAILED = "task-failed"
PLANNING_STARTED = "planning-started"
FORCE_QUIT = "force-quit"
SYSTEM_MESSAGES = (TASK_COMPLETE, TASK_FAILED, PLANNING_STARTED, FORCE_QUIT)
TAKEN_IN = "taken-in"
"""Said by the world, not a task: an object was taken in by a held tool (suction)."""


@dataclass(frozen=True)
class Message:
    """A message: its kind, the task instance that sent it, when, and why.

    Attributes:
        kind: ``task-complete``, ``task-failed``, ``planning-started``, ``force-quit`` or a
            user message.
        source: the name of the task instance (a machine state's name, or the program's).
        time: simulated seconds.
        reason: for ``task-failed``: what failed (a condition, a skill result, a conflict).
        causes: for a machine's ``task-failed``: the chain of failures below it, outermost
            first.
        data: anything else, JSON-friendly.
        failure_kind: for ``task-failed``: the kind of the failure
            (:class:`~taskmatrix.failures.FailureKind`; a machine's is the kind of the
            failure below it that made it fail); None for other messages.
    """

    kind: str
    source: str
    time: float
    reason: str = ""
    causes: tuple[str, ...] = ()
    data: dict[str, Any] = field(default_factory=dict)
    failure_kind: FailureKind | None = None

    def to_dict(self) -> dict[str, Any]:
        """A JSON-friendly form."""
        out: dict[str, Any] = {"kind": self.kind, "source": self.source,
                               "time": round(self.time, 6)}
        if self.reason:
            out["reason"] = self.reason
        if self.failure_kind is not None:
            out["failure_kind"] = str(self.failure_kind)
        if self.causes:
            out["causes"] = list(self.causes)
        if self.data:
            out["data"] = self.data
        return out
