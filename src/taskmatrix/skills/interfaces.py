"""The skill interfaces (paper §IV-B) as typed Protocols.

Task programs use only these, never a robot model: someone with another robot stack (a real
robot, another simulator) implements the same Protocols and every task program runs unchanged.
Configurations are numpy arrays of shape (nq,) in radians or metres; poses are
:class:`~taskmatrix.world.pose.Pose` in the world frame unless a name says otherwise.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from taskmatrix.skills.body import Body
from taskmatrix.skills.grasp_types import FingerClosure, GraspCandidate
from taskmatrix.skills.types import (
    ClearanceReport,
    CollisionReport,
    CommandStatus,
    Ignore,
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

    def exact_in_collision(self, q: FloatArray) -> bool:
        """The exact check of ``q``: whether any pair is in collision (the fast check's
        "maybe" settled). Exact: neither a wrong yes nor a wrong no.
        """
        ...

    def report(self, q: FloatArray) -> CollisionReport:
        """The exact check: which pairs are in collision at ``q``."""
        ...

    def clearance(self, q: FloatArray) -> ClearanceReport:
        """The smallest distance between the robot and itself or the scene at ``q``."""
        ...

    def move_objects(self, poses: Mapping[str, Pose]) -> bool:
        """Move scene objects to ``poses`` (``T_world_object`` by name) in this checker, as
        a new checker of the moved world would have them, at a fraction of its cost.

        False, with nothing changed, when the move would change which pairs it checks (then
        make a new checker); an object the checker leaves out (ignored, held) is passed over.
        """
        ...


class Collision(Protocol):
    """The collision skill: a checker for a world, optionally for one moving group."""

    def checker(
        self, state: WorldState, group: str | None = None, ignore: Sequence[Ignore] = ()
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
        ignore: Sequence[Ignore] = (),
        shortcut: bool = True,
        attempt: int = 0,
    ) -> Plan:
        """A path of ``group`` from ``state.q`` to one of ``goals``, or why there is none.

        The same query (the world, its time, the group, the goals) plans the same path; a
        later ``attempt`` of it another (the one before would not do: its timed form
        collided, say).
        """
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


class Backend(Protocol):
    """What moves the robot, in one world: commands in, measured state out.

    Tasks never write the configuration or what a hand holds: they send commands here and
    read the world state, which is what the backend measures. Each tick the executor calls
    :meth:`advance` first (the robot moves for ``dt`` and the state is measured), then steps
    the tasks, which read the state and the status of their commands and send new ones; a
    command sent in a tick is carried out from the next tick on. When a task ends, the
    executor calls :meth:`stop` with its name: what it commanded stops where it is.

    ``owner`` is the name of the task instance that sends a command. A command on joints
    that another command (of any owner) is moving takes over from it: that one is
    ``stopped``, as a trajectory controller drops its goal for a newer one. See
    ``docs/backends.md``.
    """

    def follow(self, owner: str, trajectories: Sequence[TimedTrajectory]) -> int:
        """Play ``trajectories`` one after the other, each on its group's joints; the
        command's id (for :meth:`status`).
        """
        ...

    def stream(self, owner: str, group: str, values: FloatArray) -> None:
        """A joint target for ``group`` (its k values), for a task that tracks something
        tick by tick (``fixate``): the newest target counts. A kinematic backend is there
        at once; a physical one tracks it.
        """
        ...

    def close(self, owner: str, side: str, object_name: str, trajectory: TimedTrajectory,
              contacts: Sequence[str]) -> int:
        """Close the fingers of ``side`` along ``trajectory`` (found by the grasping skill,
        to ``contacts``, the links that touch) on ``object_name``; the command is ``done``
        when the hand holds the object, ``failed`` (why) when it does not.
        """
        ...

    def let_go(self, owner: str, side: str) -> str | None:
        """The hand of ``side`` lets go of what it holds (the fingers are then opened by a
        :meth:`follow`); the name of what it held, or None.
        """
        ...

    def status(self, command: int) -> CommandStatus:
        """Where command ``command`` stands."""
        ...

    def advance(self, dt: float) -> None:
        """The executor's: the robot moves for ``dt`` seconds under the commands, and the
        world state is measured.
        """
        ...

    def stop(self, owner: str) -> None:
        """The executor's: every running command of ``owner`` stops where it is."""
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
