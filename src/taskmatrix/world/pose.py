"""Rigid transforms in plain numpy, so that world state and tasks need no Pinocchio.

Convention (used everywhere in taskmatrix): ``T_a_b`` is the pose of frame ``b`` expressed in
frame ``a``; ``T_world_hand @ T_hand_object == T_world_object``. Positions are in metres,
angles in radians, rotations are 3x3 matrices, ``rpy`` is roll-pitch-yaw with
``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)`` (the URDF convention).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def rpy_to_matrix(rpy: Sequence[float] | FloatArray) -> FloatArray:
    """Rotation matrix, shape (3, 3), from roll, pitch, yaw in radians (URDF convention)."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_to_rpy(rotation: FloatArray) -> FloatArray:
    """Roll, pitch, yaw in radians, shape (3,), of a rotation matrix of shape (3, 3)."""
    pitch = float(np.arcsin(np.clip(-rotation[2, 0], -1.0, 1.0)))
    if abs(np.cos(pitch)) > 1e-9:
        roll = float(np.arctan2(rotation[2, 1], rotation[2, 2]))
        yaw = float(np.arctan2(rotation[1, 0], rotation[0, 0]))
    else:  # gimbal lock: put everything in yaw
        roll = 0.0
        yaw = float(np.arctan2(-rotation[0, 1], rotation[1, 1]))
    return np.array([roll, pitch, yaw])


def rotation_angle(rotation: FloatArray) -> float:
    """Angle in radians of a rotation matrix (the geodesic distance to the identity)."""
    cos = (float(np.trace(rotation)) - 1.0) / 2.0
    return float(np.arccos(np.clip(cos, -1.0, 1.0)))


def rotation_about_z(yaw: float) -> FloatArray:
    """Rotation matrix, shape (3, 3), of ``yaw`` radians about the z axis."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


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
