"""Exceptions of taskmatrix: one root, one subclass per kind of bad input or failure.

Every error names what is at fault (a file, a field, a robot, an object) so that the command
line can print it as a one-line reason and exit with code 2.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import ClassVar

from taskmatrix.failures import FailureKind


class TaskMatrixError(Exception):
    """Root of every error raised by taskmatrix.

    ``failure_kind`` is the kind of the failure of a task whose hook this error escapes (see
    :meth:`taskmatrix.tasks.base.TaskProgram.start`): ``internal`` unless a subclass says.
    """

    failure_kind: ClassVar[FailureKind] = FailureKind.INTERNAL


class InputError(TaskMatrixError):
    """Bad input from the user: a file, a field or an argument that cannot be used.

    Args:
        message: what is wrong.
        file: the file at fault, if any.
        line: 1-based line in ``file``, if known.
        field: dotted path of the field at fault (``objects[2].shape.size``), if any.
    """

    failure_kind: ClassVar[FailureKind] = FailureKind.BAD_INPUT

    def __init__(
        self,
        message: str,
        *,
        file: str | Path | None = None,
        line: int | None = None,
        field: str | None = None,
    ) -> None:
        self.message = message
        self.file = str(file) if file is not None else None
        self.line = line
        self.field = field
        super().__init__(self._format())

    def _format(self) -> str:
        where = ""
        if self.file is not None:
            where = self.file
            if self.line is not None:
                where += f":{self.line}"
        if self.field:
            where = f"{where}: {self.field}" if where else self.field
        return f"{where}: {self.message}" if where else self.message


class RobotDescriptionError(InputError):
    """A robot profile, URDF or SRDF that cannot be used, or an unknown robot name."""


class SceneError(InputError):
    """A scene file that cannot be used, or an unknown object in a scene."""


class SceneLayoutError(SceneError):
    """A scene whose contents are misplaced at the start: things that overlap, float, or
    stand outside its bounds (the scene check, ``taskmatrix.skills.pinocchio.scene_check``).

    ``problems`` holds one :class:`SceneError` for each, naming its file, line and field;
    ``str()`` gives them one a line. ``message``, ``file``, ``line`` and ``field`` are the
    first one's.
    """

    def __init__(self, problems: Sequence[SceneError]) -> None:
        if not problems:
            raise ValueError("a SceneLayoutError needs at least one problem")
        self.problems = tuple(problems)
        first = self.problems[0]
        super().__init__(first.message, file=first.file, line=first.line, field=first.field)

    def __str__(self) -> str:
        return "\n".join(str(problem) for problem in self.problems)


class MoveItError(SceneError):
    """A MoveIt ``PlanningScene`` or ``MotionPlanRequest`` file (YAML or JSON, as
    ``moveit_msgs`` writes it) that cannot be used: an unknown primitive type, a quaternion
    of zero length, a group or a joint the robot lacks (``taskmatrix.world.moveit``).
    """


class ProgramError(InputError):
    """A task program or behaviour file, or a task parameter, that cannot be used."""


class KinematicsError(TaskMatrixError):
    """A kinematics request that cannot be posed (unknown frame or group, wrong shape)."""


class PlanningError(TaskMatrixError):
    """A motion-planning request that cannot be posed (unknown group, goal out of limits)."""


class GraspError(TaskMatrixError):
    """A grasp request that cannot be posed (object not graspable, unknown hand)."""

    failure_kind: ClassVar[FailureKind] = FailureKind.NO_GRASP
