"""taskmatrix: a robot-independent vocabulary of primitive task programs for humanoid robots.

After Drumwright, Ng-Thow-Hing and Matarić, "Toward a Vocabulary of Primitive Task Programs for
Humanoid Robots" (the Task Matrix). Robots come from URDF + SRDF + a short profile
(:mod:`taskmatrix.robot`), scenes from YAML (:mod:`taskmatrix.world`), and the common skill set
sits behind typed interfaces (:mod:`taskmatrix.skills`).
"""

from taskmatrix.errors import (
    GraspError,
    InputError,
    KinematicsError,
    PlanningError,
    ProgramError,
    RobotDescriptionError,
    SceneError,
    TaskMatrixError,
)

__version__ = "0.1.0"

__all__ = [
    "GraspError",
    "InputError",
    "KinematicsError",
    "PlanningError",
    "ProgramError",
    "RobotDescriptionError",
    "SceneError",
    "TaskMatrixError",
    "__version__",
]
