"""Following a timed trajectory tick by tick: the motion part that most primitives share."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from taskmatrix.failures import FailureKind
from taskmatrix.skills.types import CommandState, Ignore, Plan, TimedTrajectory
from taskmatrix.tasks.base import Fail, TaskContext, TaskProgram
from taskmatrix.world.pose import FloatArray
from taskmatrix.world.state import WorldState


class Follower:
    """Timed trajectories of a group of the robot, played one after the other by the backend.

    Made, it sends them (:meth:`~taskmatrix.skills.interfaces.Backend.follow`) for
    ``owner``, the task that moves; the backend moves the robot from the next tick on, and
    :meth:`progress` says how far it is. The kinematic backend follows them exactly, as the
    paper's kinematic simulation does.
    """

    def __init__(self, ctx: TaskContext, owner: TaskProgram,
                 trajectories: Sequence[TimedTrajectory]) -> None:
        self.trajectories = list(trajectories)
        self.owner = owner.name
        self.command = ctx.backend.follow(self.owner, self.trajectories)

    @property
    def duration(self) -> float:
        """Seconds of motion in all."""
        return float(sum(t.duration for t in self.trajectories))

    def progress(self, ctx: TaskContext) -> bool | Fail:
        """True once every trajectory has been played to its end, False while they play; a
        failure (its kind and the backend's reason) when the backend could not play them.
        """
        status = ctx.backend.status(self.command)
        if status.running:
            return False
        if status.state is CommandState.DONE:
            return True
        groups = ", ".join(dict.fromkeys(t.group for t in self.trajectories))
        return Fail(status.kind or FailureKind.INTERNAL,
                    f"the motion of '{groups}' did not end: {status.reason}")


DENSE_STEP = 0.02
"""Radians (or metres), max-norm: the step a path is cut into when its first timing leaves
the checked path (the spline through a few far waypoints may cut a corner)."""


def timed(ctx: TaskContext, plan: Plan, *, state: WorldState | None = None,
          ignore: Sequence[Ignore] = (), speed_factor: float | None = None
          ) -> TimedTrajectory | Fail:
    """The planned path of ``plan`` in time, at the robot's limits, checked for collision
    (see :func:`timed_path`); ``state`` is the world it starts in (``ctx.state`` if None).
    """
    return timed_path(ctx, plan.group, plan.path, state=state or ctx.state, ignore=ignore,
                      speed_factor=speed_factor)


def timed_path(ctx: TaskContext, group: str, path: FloatArray, *, state: WorldState,
               ignore: Sequence[Ignore] = (), speed_factor: float | None = None
               ) -> TimedTrajectory | Fail:
    """A joint-space path (shape (N, k)) of ``group`` in time, checked for collision.

    The timing skill interpolates the waypoints by a spline, which need not stay on the
    straight segments the planner checked; so every sample of the timed trajectory is
    checked in ``state``'s world (``ignore``: objects left out) with the collision skill
    (the fast check, the exact one where it doubts). When a sample collides, the path is
    cut into steps of :data:`DENSE_STEP` and timed again, which keeps the spline on the
    segments; a failure (of kind ``collision``) names the pair when that collides too.
    """
    waypoints = np.asarray(path, dtype=float)
    problem = ""
    for attempt in range(2):
        if attempt:
            waypoints = densify(waypoints, DENSE_STEP)
        trajectory = ctx.skills.timing.rescale(group, waypoints, speed_factor=speed_factor)
        found = collision_of(ctx, state, trajectory, ignore)
        if found is None:
            return trajectory
        problem = found
    return Fail(FailureKind.COLLISION, f"the timed trajectory of '{group}' collides: {problem}")


def densify(waypoints: FloatArray, max_step: float) -> FloatArray:
    """The polyline through ``waypoints`` (N, k), cut into steps of at most ``max_step``."""
    out = [waypoints[0]]
    for a, b in zip(waypoints[:-1], waypoints[1:], strict=True):
        n = max(1, int(np.ceil(float(np.max(np.abs(b - a))) / max_step)))
        out.extend(a + (b - a) * (i / n) for i in range(1, n + 1))
    return np.asarray(out)


def collision_of(ctx: TaskContext, state: WorldState, trajectory: TimedTrajectory,
                 ignore: Sequence[Ignore] = ()) -> str | None:
    """The first pair in collision along ``trajectory``'s samples at time ``t``, or None."""
    group = None if "+" in trajectory.group else trajectory.group  # several: check all
    checker = ctx.skills.collision.checker(state, group=group, ignore=list(ignore))
    idx = ctx.body.group_indices(trajectory.group)
    qs = np.repeat(np.asarray(state.q, dtype=float)[None], len(trajectory.positions), axis=0)
    qs[:, idx] = trajectory.positions
    for i in np.flatnonzero(checker.in_collision_batch(qs)):
        if checker.exact_in_collision(qs[i]):
            contacts = checker.report(qs[i]).contacts[:2]
            pairs = ", ".join(f"{c.first} ~ {c.second}" for c in contacts)
            return f"{pairs} at {float(trajectory.times[i]):.2f} s"
    return None


PLAN_TRIES = 3
"""Plans of one motion at most, when the timed form of one collides: its spline leaves the
segments the planner checked, and densifying it did not help (a path grazing a table)."""


def plan_timed(ctx: TaskContext, state: WorldState, group: str | Sequence[str], goals: Any,
               budget: float) -> tuple[Plan, TimedTrajectory | Fail]:
    """Plan ``group`` from ``state`` to one of ``goals`` and time it (:func:`timed`); when
    the timed form collides, plan again, up to :data:`PLAN_TRIES` plans. The last plan (not
    ``ok`` when no path was found) and its trajectory, or why it could not be timed.
    """
    for attempt in range(PLAN_TRIES):
        plan = ctx.skills.planner.plan(state, group, goals, time_budget=budget, attempt=attempt)
        if not plan.ok:
            return plan, Fail(plan.status.kind, plan.reason)
        trajectory = timed(ctx, plan, state=state)
        if not isinstance(trajectory, Fail):
            break
    return plan, trajectory


def plan_motion(ctx: TaskContext, owner: TaskProgram, group: str, goal: FloatArray,
                budget: float, what: str) -> Follower | Fail:
    """Plan ``group`` from where it is to ``goal``, time it, and send it for ``owner``: its
    follower.

    ``what`` names the goal in the failure (``"the base"``, ``"'arms_rest'"``).
    """
    plan, trajectory = plan_timed(ctx, ctx.state, group, goal, budget)
    if not plan.ok:
        return Fail(plan.status.kind, f"no path for {what}: {plan.reason}")
    if isinstance(trajectory, Fail):
        return trajectory
    return Follower(ctx, owner, [trajectory])


def walk_to(ctx: TaskContext, bases: list[FloatArray], budget: float
            ) -> tuple[FloatArray, list[TimedTrajectory], WorldState] | Fail:
    """The base's path to one of ``bases`` (x, y, yaw each), the arms as they are (a held
    object goes along, checked as part of the robot): where it ends, the trajectories, and
    the world as it will be then.

    When no path is found from where the robot stands (a hand over a table, the robot in a
    corner), it first steps straight back by :data:`STEP_BACK` — a short move, checked — and
    plans from there, as a person steps back from a table before turning away.
    """
    assert ctx.body.base is not None
    idx = ctx.body.group_indices(ctx.body.base)
    plan, trajectory = plan_timed(ctx, ctx.state, ctx.body.base, bases, budget)
    steps: list[TimedTrajectory] = []
    if not plan.ok:
        x, y, yaw = ctx.state.q[idx]
        back = np.array([x - STEP_BACK * np.cos(yaw), y - STEP_BACK * np.sin(yaw), yaw])
        step = timed_path(ctx, ctx.body.base, np.array([ctx.state.q[idx], back]),
                          state=ctx.state)
        if not isinstance(step, Fail):
            start = ctx.state.copy()
            start.q[idx] = back
            again, timed_again = plan_timed(ctx, start, ctx.body.base, bases, budget)
            if again.ok:
                plan, trajectory, steps = again, timed_again, [step]
    if not plan.ok:
        return Fail(plan.status.kind, f"no path for the base: {plan.reason}")
    if plan.q_goal is None:
        return Fail(FailureKind.INTERNAL, "the base's plan has no goal configuration")
    if isinstance(trajectory, Fail):
        return trajectory
    reached = np.asarray(plan.q_goal)[idx]
    after = ctx.state.copy()
    after.q[idx] = reached
    return reached, [*steps, trajectory], after


STEP_BACK = 0.3
"""Metres the base steps straight back before a walk that cannot be planned from where it
stands."""


class AtState:
    """A task context seen from another world state (where a walk will end): planning,
    timing and checks through it start there. Everything else is the context's own.
    """

    def __init__(self, ctx: TaskContext, state: WorldState) -> None:
        self._ctx = ctx
        self.state = state

    def __getattr__(self, name: str) -> Any:
        return getattr(self._ctx, name)


STAND_DISTANCES = (0.45, 0.55, 0.35, 0.65)
"""Metres from a spot where the robot may stand to work at it, tried in order."""
STAND_BEARINGS = (0.0, 0.5, -0.5, 1.0, -1.0, 1.5, -1.5)
"""Radians off the way from the spot back to the robot, tried in order."""
STAND_SIDE = 0.15
"""Metres the body stands aside, so that the working hand's shoulder faces the spot."""


def stand_spots(ctx: TaskContext, spot: FloatArray, side: str,
                distances: Sequence[float] = ()) -> list[FloatArray]:
    """Base poses (x, y, yaw) from which the ``side`` hand may work at ``spot`` (x, y),
    facing it, nearest to the way back to the robot first; inside the room's bounds; at
    :data:`STAND_DISTANCES` (or ``distances``).
    """
    assert ctx.body.base is not None
    here = ctx.state.q[ctx.body.group_indices(ctx.body.base)]
    back = float(np.arctan2(here[1] - spot[1], here[0] - spot[0]))
    sign = 1.0 if side == "left" else -1.0
    out = []
    for bearing in STAND_BEARINGS:
        for distance in distances or STAND_DISTANCES:
            angle = back + bearing
            yaw = angle + np.pi
            x = spot[0] + distance * np.cos(angle) - sign * STAND_SIDE * np.cos(yaw + np.pi / 2)
            y = spot[1] + distance * np.sin(angle) - sign * STAND_SIDE * np.sin(yaw + np.pi / 2)
            if ctx.state.scene.bounds.contains((x, y), margin=0.2):
                out.append(np.array([x, y, float(np.arctan2(np.sin(yaw), np.cos(yaw)))]))
    return out
