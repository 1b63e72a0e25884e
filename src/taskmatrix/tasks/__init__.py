"""Primitive task programs (paper §IV-C), robot-independent.

They use only the skill interfaces, the world state and the robot-independent body: the
import rule of ``docs/architecture.md`` ("The layers"), checked by the import contracts of
``pyproject.toml`` (``lint-imports``, run by ``tests/test_layers.py``).
"""

from taskmatrix.tasks.base import Done, Fail, Parameter, TaskContext, TaskProgram, TaskStatus
from taskmatrix.tasks.fixate import Fixate
from taskmatrix.tasks.grasp import Grasp
from taskmatrix.tasks.position import Position
from taskmatrix.tasks.posture import Posture
from taskmatrix.tasks.reach import Reach
from taskmatrix.tasks.release import Release
from taskmatrix.tasks.walk import Walk
from taskmatrix.tasks.wave import Wave

PRIMITIVES: dict[str, type[TaskProgram]] = {
    t.task_name: t for t in (Reach, Grasp, Position, Release, Fixate, Posture, Walk, Wave)
}
"""The task programs that behaviour files and machines may name, by task name."""


def register_task(cls: type[TaskProgram]) -> type[TaskProgram]:
    """Make a task program of your own available to behaviour files (usable as a class
    decorator); a name already taken by another class is a ValueError.
    """
    if not cls.task_name:
        raise ValueError(f"{cls.__name__} has no task_name")
    if PRIMITIVES.get(cls.task_name, cls) is not cls:
        raise ValueError(f"a task named '{cls.task_name}' is already registered")
    PRIMITIVES[cls.task_name] = cls
    return cls


__all__ = ["PRIMITIVES", "Done", "Fail", "Fixate", "Grasp", "Parameter", "Position", "Posture",
           "Reach", "Release", "TaskContext", "TaskProgram", "TaskStatus", "Walk", "Wave",
           "register_task"]
