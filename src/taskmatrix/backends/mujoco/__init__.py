"""The MuJoCo physics model of a robot in its scene (:mod:`.model`), built from the same
URDF, SRDF, profile and scene file as the kinematic model; meshes converted as needed
(:mod:`.meshes`).
"""

from taskmatrix.backends.mujoco.model import MujocoModel, MujocoModelError, build

__all__ = ["MujocoModel", "MujocoModelError", "build"]
