"""The MuJoCo physics model of a robot in its scene (:mod:`.model`), built from the same
URDF, SRDF, profile and scene file as the kinematic model; meshes converted as needed
(:mod:`.meshes`); and the backend that simulates it under the tasks (:mod:`.backend`).
"""

from taskmatrix.backends.mujoco.backend import MujocoBackend
from taskmatrix.backends.mujoco.model import MujocoModel, MujocoModelError, build

__all__ = ["MujocoBackend", "MujocoModel", "MujocoModelError", "build"]
