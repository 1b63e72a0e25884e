"""Rigid transforms in numpy and SciPy, so that world state and tasks need no Pinocchio.

Convention (used everywhere in taskmatrix): ``T_a_b`` is the pose of frame ``b`` expressed in
frame ``a``; ``T_world_hand @ T_hand_object == T_world_object``. Positions are in metres,
angles in radians, rotations are 3x3 matrices, ``rpy`` is roll-pitch-yaw with
``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (the URDF convention). The conversions are SciPy's
(``scipy.spatial.transform.Rotation``); the functions here only fix the conventions.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

FloatArray = NDArray[np.float64]


def _rotation(rotation: FloatArray) -> Rotation:
    """SciPy's rotation of a matrix (3, 3), taken to be a rotation (orthonormal, determinant
    1, to rounding: what products of rotations are) as everywhere in taskmatrix; SciPy's
    projection onto the nearest rotation would cost five times the conversion.
    """
    return Rotation.from_matrix(np.asarray(rotation, dtype=float), assume_valid=True)


def rpy_to_matrix(rpy: Sequence[float] | FloatArray) -> FloatArray:
    """Rotation matrix, shape (3, 3), from roll, pitch, yaw in radians (URDF convention).

    ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``: SciPy's extrinsic ``"xyz"`` Euler angles.
    """
    r, p, y = (float(v) for v in rpy)
    return np.asarray(Rotation.from_euler("xyz", [r, p, y]).as_matrix())


def matrix_to_rpy(rotation: FloatArray) -> FloatArray:
    """Roll, pitch, yaw in radians, shape (3,), of a rotation matrix of shape (3, 3).

    Pitch is in [-pi/2, pi/2], roll and yaw in [-pi, pi]. At gimbal lock (pitch +-pi/2, or
    within about 1e-7 rad of it) roll is 0 and yaw takes the whole turn about the vertical.
    SciPy's intrinsic ``"ZYX"`` angles (yaw, pitch, roll: the same rotation as the extrinsic
    ``"xyz"``), whose gimbal-lock convention (the third angle, roll, set to 0) is this one;
    its warning is silenced.
    """
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Gimbal lock detected", category=UserWarning)
        yaw, pitch, roll = _rotation(rotation).as_euler("ZYX")
    return np.array([roll, pitch, yaw])


def rotation_angle(rotation: FloatArray) -> float:
    """Angle in radians, in [0, pi], of a rotation matrix (the geodesic distance to the
    identity): SciPy's magnitude, accurate near 0 and near a half turn alike.
    """
    return float(_rotation(rotation).magnitude())


def rotation_about_z(yaw: float) -> FloatArray:
    """Rotation matrix, shape (3, 3), of ``yaw`` radians about the z axis."""
    return np.asarray(Rotation.from_rotvec([0.0, 0.0, float(yaw)]).as_matrix())


def slerp(start: FloatArray, end: FloatArray, s: float) -> FloatArray:
    """The rotation matrix (3, 3) a fraction ``s`` in [0, 1] of the way from ``start`` to
    ``end`` (both (3, 3)) along the geodesic: turning at a constant rate about the axis of
    ``start.T @ end``, ``start @ exp(s log(start.T @ end))`` with SciPy's log and exp maps
    (``as_rotvec``, ``from_rotvec``; what its ``Slerp`` does, at a fifth of the cost for one
    pair). Either way round for exactly a half turn.
    """
    start = np.asarray(start, dtype=float)
    log = _rotation(start.T @ np.asarray(end, dtype=float)).as_rotvec()
    return np.asarray(start @ Rotation.from_rotvec(float(s) * log).as_matrix())


@dataclass(frozen=True, eq=False)
class Pose:
    """A rigid transform: ``rotation`` shape (3, 3), ``translation`` shape (3,) in metres."""

    rotation: FloatArray = field(default_factory=lambda: np.eye(3))
    translation: FloatArray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self) -> None:
        rotation = np.asarray(self.rotation, dtype=float).reshape(3, 3)
        translation = np.asarray(self.translation, dtype=float).reshape(3)
        rotation.setflags(write=False)
        translation.setflags(write=False)
        object.__setattr__(self, "rotation", rotation)
        object.__setattr__(self, "translation", translation)

    @staticmethod
    def identity() -> Pose:
        """The identity transform."""
        return Pose()

    @staticmethod
    def from_xyz_rpy(
        xyz: Sequence[float] | FloatArray = (0.0, 0.0, 0.0),
        rpy: Sequence[float] | FloatArray = (0.0, 0.0, 0.0),
    ) -> Pose:
        """A pose from a position in metres and roll-pitch-yaw angles in radians."""
        return Pose(rpy_to_matrix(rpy), np.asarray(xyz, dtype=float))

    @staticmethod
    def from_matrix(matrix: FloatArray) -> Pose:
        """A pose from a homogeneous matrix of shape (4, 4)."""
        m = np.asarray(matrix, dtype=float)
        return Pose(m[:3, :3], m[:3, 3])

    @staticmethod
    def planar(x: float, y: float, yaw: float, z: float = 0.0) -> Pose:
        """A pose on the floor plane: position (x, y, z) and heading ``yaw`` about z."""
        return Pose(rotation_about_z(yaw), np.array([x, y, z]))

    def matrix(self) -> FloatArray:
        """Homogeneous matrix, shape (4, 4)."""
        m = np.eye(4)
        m[:3, :3] = self.rotation
        m[:3, 3] = self.translation
        return m

    def __matmul__(self, other: Pose) -> Pose:
        return Pose(self.rotation @ other.rotation, self.rotation @ other.translation
                    + self.translation)

    def inverse(self) -> Pose:
        """The inverse transform: ``T_b_a`` from ``T_a_b``."""
        rt = self.rotation.T
        return Pose(rt, -rt @ self.translation)

    def apply(self, points: FloatArray) -> FloatArray:
        """Transform points of shape (3,) or (N, 3) from this pose's frame to its parent."""
        pts = np.asarray(points, dtype=float)
        return pts @ self.rotation.T + self.translation

    def rpy(self) -> FloatArray:
        """Roll, pitch, yaw in radians, shape (3,)."""
        return matrix_to_rpy(self.rotation)

    def distance_to(self, other: Pose) -> tuple[float, float]:
        """Position distance in metres and rotation angle in radians to ``other``."""
        return (
            float(np.linalg.norm(self.translation - other.translation)),
            rotation_angle(self.rotation.T @ other.rotation),
        )

    def to_dict(self) -> dict[str, list[float]]:
        """A JSON-friendly ``{"xyz": [...], "rpy": [...]}``."""
        return {
            "xyz": [round(float(v), 6) for v in self.translation],
            "rpy": [round(float(v), 6) for v in self.rpy()],
        }

    def __repr__(self) -> str:
        x, y, z = self.translation
        r, p, yw = self.rpy()
        return f"Pose(xyz=({x:.4f}, {y:.4f}, {z:.4f}), rpy=({r:.4f}, {p:.4f}, {yw:.4f}))"
