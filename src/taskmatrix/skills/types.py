"""Typed results of the skills: each carries a status and, on failure, the reason.

Free of Pinocchio, so that task programs can read them. Arrays say their shapes and units.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from taskmatrix.world.pose import FloatArray, Pose


class IKStatus(StrEnum):
    """How an inverse-kinematics request ended."""

    SOLVED = "solved"
    NOT_CONVERGED = "not-converged"  # no restart reached the tolerance
    OUT_OF_REACH = "out-of-reach"  # the target is farther than the chain can reach
    IN_COLLISION = "in-collision"  # solutions were found but all were in collision


@dataclass(frozen=True)
class PoseTarget:
    """Where a frame should go: a pose, a position only, or a tolerance region.

    Attributes:
        T_world_target: the target pose of the frame in the world.
        position_only: ignore orientation.
        position_tolerance: metres; the solved frame must be this close (per axis
            half-widths of a box when a (3,) array is given, a radius when a float).
        angle_tolerance: radians; the geodesic angle between frame and target orientations.
        free_axis: shape (3,) or None; a unit axis of the target frame about which rotation
            is free (a cylinder can be grasped from any side about its axis).
    """

    T_world_target: Pose
    position_only: bool = False
    position_tolerance: float | FloatArray = 1e-3
    angle_tolerance: float = 1e-2
    free_axis: FloatArray | None = None


@dataclass(frozen=True)
class IKResult:
    """The result of an inverse-kinematics request.

    Attributes:
        status: how it ended.
        q: the full configuration, shape (nq,), when solved; the best found otherwise.
        position_error: metres, of the best configuration.
        angle_error: radians, of the best configuration.
        iterations: total iterations over all restarts.
        restarts: restarts used.
        reason: a sentence saying why it failed (empty when solved).
    """

    status: IKStatus
    q: FloatArray
    position_error: float
    angle_error: float
    iterations: int = 0
    restarts: int = 0
    reason: str = ""

    @property
    def ok(self) -> bool:
        """Whether the request was solved."""
        return self.status is IKStatus.SOLVED


@dataclass(frozen=True)
class Contact:
    """A pair in collision: the two bodies (robot link or object name) and what they are."""

    first: str
    second: str
    kind: str  # "self", "scene", "attached"


@dataclass(frozen=True)
class CollisionReport:
    """Whether a configuration is in collision, and which pairs are."""

    in_collision: bool
    contacts: tuple[Contact, ...] = field(default_factory=tuple)

    def __bool__(self) -> bool:
        return self.in_collision


@dataclass(frozen=True)
class ClearanceReport:
    """The smallest distance in metres between the robot and anything else (negative: depth)."""

    distance: float
    first: str
    second: str
    witness_first: FloatArray = field(default_factory=lambda: np.zeros(3))
    witness_second: FloatArray = field(default_factory=lambda: np.zeros(3))
