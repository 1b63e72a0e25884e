"""The skill interfaces (paper §IV-B) as typed Protocols.

Task programs use only these, never a robot model: someone with another robot stack (a real
robot, another simulator) implements the same Protocols and every task program runs unchanged.
Configurations are numpy arrays of shape (nq,) in radians or metres; poses are
:class:`~taskmatrix.world.pose.Pose` in the world frame unless a name says otherwise.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from taskmatrix.skills.body import Body
from taskmatrix.skills.grasp_types import FingerClosure, GraspCandidate
from taskmatrix.skills.types import (
    ClearanceReport,
    CollisionReport,
    IKResult,
    Plan,
    PoseTarget,
    TimedTrajectory,
    TrackingResult,
)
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

    def in_collision_batch(self, qs: FloatArray) -> NDArray[np.bool_]:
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


class MotionPlanner(Protocol):
    """Collision-free joint-space paths for a group of the robot."""

    def plan(
        self,
        state: WorldState,
        group: str | Sequence[str],
        goals: FloatArray | Sequence[FloatArray],
        *,
        planner: str = "RRTConnect",
        time_budget: float = 1.0,
        resolution: float = 0.01,
        ignore: Sequence[str] = (),
        shortcut: bool = True,
    ) -> Plan:
        """A path of ``group`` from ``state.q`` to one of ``goals``, or why there is none."""
        ...


class Timing(Protocol):
    """Trajectory rescaling to the robot's velocity and acceleration limits."""

    def rescale(self, group: str, path: FloatArray, *, speed_factor: float | None = None,
                dt: float = 0.01) -> TimedTrajectory:
        """A timed trajectory of the group named ``group`` through ``path`` (shape (N, k))."""
        ...


class Tracking(Protocol):
    """Following a timed trajectory with the robot's controller."""

    def track(self, trajectory: TimedTrajectory, q_start: FloatArray) -> TrackingResult:
        """Follow ``trajectory`` from the full configuration ``q_start``."""
        ...


class Grasping(Protocol):
    """Grasp configuration, finger closing and opening for the robot's hands."""

    def candidates(self, state: WorldState, object_name: str, side: str | None = None, *,
                   limit: int = 4, use_base: bool = False, seed: int = 0,
                   include_invalid: bool = False) -> list[GraspCandidate]:
        """Hand poses that grasp ``object_name``, best first (reachable, clear)."""
        ...

    def close(self, state: WorldState, side: str, object_name: str) -> FingerClosure:
        """Close the fingers of ``side`` on ``object_name``, segment by segment, to contact."""
        ...

    def open_trajectory(self, state: WorldState, side: str) -> TimedTrajectory:
        """A joint-space trajectory of the fingers of ``side`` back to the open posture."""
        ...

    def finger_reach(self, side: str) -> float:
        """Metres: the farthest any point of the fingers of ``side`` comes from its grasp
        frame as they close; a part farther than this from the grasp frame is out of the
        fingers' touch.
        """
        ...


@dataclass(frozen=True)
class SkillSet:
    """The common skill set of one robot, as task programs receive it."""

    body: Body
    kinematics: Kinematics
    collision: Collision
    planner: MotionPlanner
    timing: Timing
    tracking: Tracking
    grasping: Grasping
