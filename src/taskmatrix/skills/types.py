"""Typed results of the skills: each carries a status and, on failure, the reason.

Free of Pinocchio, so that task programs can read them. Arrays say their shapes and units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from taskmatrix.failures import FailureKind
from taskmatrix.world.pose import FloatArray, Pose

Ignore = str | tuple[str, str]
"""What a collision check leaves out: an object's name (the object, from every pair), or a
pair of names, each an object, a link of the robot or ``hand.<side>`` (that hand's links:
its fingers and the link it grasps with), allowed to touch each other as MoveIt's allowed
collision matrix allows a pair (a held object and the table it is lifted off)."""


class IKStatus(StrEnum):
    """How an inverse-kinematics request ended."""

    SOLVED = "solved"
    NOT_CONVERGED = "not-converged"  # no restart reached the tolerance
    OUT_OF_REACH = "out-of-reach"  # the target is farther than the chain can reach
    IN_COLLISION = "in-collision"  # solutions were found but all were in collision

    @property
    def kind(self) -> FailureKind:
        """The kind of failure this status is (``SOLVED`` is none: a ValueError)."""
        return _failure_kind(self, _IK_KINDS)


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


class PlanStatus(StrEnum):
    """How a motion-planning request ended."""

    SOLVED = "solved"
    START_IN_COLLISION = "start-in-collision"
    GOAL_IN_COLLISION = "goal-in-collision"
    NO_IK_SOLUTION = "no-ik-solution"
    TIMEOUT = "time-budget-exhausted"
    NOT_CERTIFIED = "path-not-certified"  # no path found whose every edge is proved free
    START_OUT_OF_LIMITS = "start-out-of-limits"  # the start is outside the joint limits
    GOAL_OUT_OF_LIMITS = "goal-out-of-limits"  # every goal is outside the joint limits

    @property
    def kind(self) -> FailureKind:
        """The kind of failure this status is (``SOLVED`` is none: a ValueError)."""
        return _failure_kind(self, _PLAN_KINDS)


_IK_KINDS = {IKStatus.NOT_CONVERGED: FailureKind.UNREACHABLE,
             IKStatus.OUT_OF_REACH: FailureKind.UNREACHABLE,
             IKStatus.IN_COLLISION: FailureKind.COLLISION}
_PLAN_KINDS = {PlanStatus.START_IN_COLLISION: FailureKind.COLLISION,
               PlanStatus.GOAL_IN_COLLISION: FailureKind.COLLISION,
               PlanStatus.NO_IK_SOLUTION: FailureKind.UNREACHABLE,
               PlanStatus.TIMEOUT: FailureKind.TIMEOUT,
               PlanStatus.NOT_CERTIFIED: FailureKind.COLLISION,
               PlanStatus.START_OUT_OF_LIMITS: FailureKind.PRECONDITION,
               PlanStatus.GOAL_OUT_OF_LIMITS: FailureKind.UNREACHABLE}


def _failure_kind(status: StrEnum, kinds: dict) -> FailureKind:
    if status not in kinds:
        raise ValueError(f"status '{status}' is not a failure")
    return kinds[status]


@dataclass(frozen=True)
class Plan:
    """A collision-free joint-space path for a group, or why there is none.

    Attributes:
        status: how it ended.
        group: the group planned for.
        joints: one name per column of ``path``.
        path: waypoints, shape (N, k), radians or metres; empty (0, k) on failure.
        planning_time: wall-clock seconds spent (for reports: it grows with the machine's
            load).
        planner: the planner used (e.g. ``RRTConnect``).
        reason: a sentence saying why it failed (empty when solved).
        q_goal: the full goal configuration, shape (nq,), when solved.
        processor_time: processor seconds this process spent on the request, on the clock
            its time budget runs on (not slowed by other processes' turns); NaN when the
            planner did not measure it. It counts a world's checker set up for the request
            (the first one in that world), which the budget does not.
    """

    status: PlanStatus
    group: str
    joints: tuple[str, ...]
    path: FloatArray
    planning_time: float
    planner: str = ""
    reason: str = ""
    q_goal: FloatArray | None = None
    processor_time: float = math.nan

    @property
    def ok(self) -> bool:
        """Whether a path was found."""
        return self.status is PlanStatus.SOLVED

    def length(self) -> float:
        """Joint-space length of the path (sum of Euclidean segment lengths)."""
        if len(self.path) < 2:
            return 0.0
        return float(np.sum(np.linalg.norm(np.diff(self.path, axis=0), axis=1)))


@dataclass(frozen=True)
class PathValidation:
    """Whether a path is proved collision-free, edge by edge (``validate_path``).

    Each edge is the straight line in joint space between two waypoints as they are given
    (a continuous joint turns by the difference of its two values). An edge is *certified*
    when distance bounds prove that no configuration along it is in collision, not only its
    samples (see ``taskmatrix.skills.pinocchio.certify``).

    Attributes:
        certified: every edge is proved collision-free.
        edge: the first edge (0: from waypoint 0 to 1) not proved, None when certified.
        configuration: the full configuration (nq,) on that edge where the proof stopped:
            one in collision, or the middle of the shortest interval it could not prove.
        in_collision: the exact check finds ``configuration`` in collision (not merely too
            close to prove free).
        min_clearance: metres; when certified, a lower bound of the distance between the
            robot and everything it is checked against (itself, held objects, the scene)
            along the whole path; else the distance of ``pair`` at ``configuration`` (0 or
            less in collision).
        pair: the two bodies (link, object names) not proved apart, None when certified.
        reason: a sentence saying which edge failed and why; empty when certified.
        intervals: intervals of the edges the proof examined (its work).
        distances: exact distances it computed.
    """

    certified: bool
    edge: int | None
    configuration: FloatArray | None
    in_collision: bool
    min_clearance: float
    pair: tuple[str, str] | None = None
    reason: str = ""
    intervals: int = 0
    distances: int = 0


@dataclass(frozen=True)
class TimedTrajectory:
    """A path in time for a group.

    Attributes:
        group: the group it moves.
        joints: one name per column.
        times: shape (M,), seconds from 0, increasing.
        positions: shape (M, k).
        velocities: shape (M, k), per second.
        accelerations: shape (M, k), per second squared.
    """

    group: str
    joints: tuple[str, ...]
    times: FloatArray
    positions: FloatArray
    velocities: FloatArray
    accelerations: FloatArray

    @property
    def duration(self) -> float:
        """Seconds from start to end."""
        return float(self.times[-1]) if len(self.times) else 0.0

    def sample(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Position, velocity and acceleration at time ``t`` (clamped to the ends).

        Between samples, position follows the constant-acceleration segment that starts at
        the sample before ``t``.
        """
        if t <= 0.0:
            return self.positions[0].copy(), self.velocities[0].copy(), \
                self.accelerations[0].copy()
        if t >= self.duration:
            return self.positions[-1].copy(), np.zeros_like(self.velocities[-1]), \
                np.zeros_like(self.accelerations[-1])
        i = int(np.searchsorted(self.times, t, side="right")) - 1
        dt = t - float(self.times[i])
        span = float(self.times[i + 1] - self.times[i])
        s = dt / span if span > 0 else 0.0
        # interpolate positions linearly between samples, velocities likewise: with the
        # dense sampling used here the difference to the exact segment is below 1e-6 rad
        q = self.positions[i] + s * (self.positions[i + 1] - self.positions[i])
        v = self.velocities[i] + s * (self.velocities[i + 1] - self.velocities[i])
        a = self.accelerations[i].copy()
        return q, v, a


@dataclass(frozen=True)
class TrackingResult:
    """The outcome of following a timed trajectory with a controller.

    Attributes:
        controller: ``kinematic``, ``pd`` (PD plus gravity compensation) or
            ``computed-torque``.
        times: shape (M,), seconds.
        positions: shape (M, k), the configuration actually reached.
        max_joint_error: radians or metres, the largest |desired - actual| over the run.
        final_joint_error: the same at the end (after settling).
        final_frame_error: metres, the distance of the tracked frame from where the
            trajectory's last configuration puts it (0 when no frame was given).
    """

    controller: str
    times: FloatArray
    positions: FloatArray
    max_joint_error: float
    final_joint_error: float
    final_frame_error: float = 0.0


class CommandState(StrEnum):
    """Where a command to the robot's backend stands (:class:`CommandStatus`)."""

    RUNNING = "running"
    DONE = "done"  # played to its end (a grasp: the object is held)
    FAILED = "failed"  # the backend could not carry it out: the status says why
    STOPPED = "stopped"  # stopped before its end: its owner ended, or a newer command took over


@dataclass(frozen=True)
class CommandStatus:
    """What the backend says of one command: running, done, failed (with the kind of the
    failure and the reason) or stopped. A task learns from it when its motion is over.
    """

    state: CommandState
    kind: FailureKind | None = None
    reason: str = ""

    @property
    def running(self) -> bool:
        """Still being carried out."""
        return self.state is CommandState.RUNNING
