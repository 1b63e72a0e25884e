"""The skill interfaces (paper §IV-B) as typed Protocols.

Task programs use only these, never a robot model: someone with another robot stack (a real
robot, another simulator) implements the same Protocols and every task program runs unchanged.
Configurations are numpy arrays of shape (nq,) in radians or metres; poses are
:class:`~taskmatrix.world.pose.Pose` in the world frame unless a name says otherwise.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

from taskmatrix.skills.types import ClearanceReport, CollisionReport, IKResult, PoseTarget
from taskmatrix.world.pose import FloatArray, Pose
from taskmatrix.world.state import WorldState


class Kinematics(Protocol):
    """Forward and inverse kinematics of one robot."""

    def frame_pose(self, q: FloatArray, frame: str) -> Pose:
        """``T_world_frame`` of a named frame at configuration ``q``."""
        ...

    def hand_pose(self, q: FloatArray, side: str) -> Pose:
        """``T_world_grasp`` of a hand's grasp frame at ``q``."""
        ...

    def jacobian(self, q: FloatArray, frame: str, group: str | None = None) -> FloatArray:
        """Frame Jacobian, shape (6, k), linear then angular, in world-aligned axes.

        Over the group's k velocity entries (all of them when ``group`` is None).
        """
        ...

    def solve(
        self,
        side: str,
        target: PoseTarget,
        q_start: FloatArray,
        *,
        use_torso: bool = True,
        use_base: bool = False,
        seed: int | None = None,
        max_restarts: int = 20,
    ) -> IKResult:
        """Inverse kinematics for a hand's grasp frame, within the joint limits."""
        ...

    def update(self, state: WorldState) -> None:
        """Recompute ``state.frames`` and held objects' poses for ``state.q`` (in place)."""
        ...


class ConfigurationChecker(Protocol):
    """Collision checking of robot configurations in one world (scene + held objects)."""

    def in_collision(self, q: FloatArray) -> bool:
        """Whether configuration ``q`` is in collision.

        Conservative: it may say yes wrongly, never no wrongly.
        """
        ...

    def in_collision_batch(self, qs: FloatArray) -> FloatArray:
        """Per configuration of ``qs`` (shape (B, nq)), whether it is in collision: (B,) bool."""
        ...

    def report(self, q: FloatArray) -> CollisionReport:
        """The exact check: which pairs are in collision at ``q``."""
        ...

    def clearance(self, q: FloatArray) -> ClearanceReport:
        """The smallest distance between the robot and itself or the scene at ``q``."""
        ...


class Collision(Protocol):
    """The collision skill: a checker for a world, optionally for one moving group."""

    def checker(
        self, state: WorldState, group: str | None = None, ignore: Sequence[str] = ()
    ) -> ConfigurationChecker:
        """A checker for ``state``'s scene and held objects.

        With ``group``, only pairs that the group's motion can change are checked (the rest
        held at ``state.q``); ``ignore`` names objects left out (e.g. the one about to be
        grasped).
        """
        ...
