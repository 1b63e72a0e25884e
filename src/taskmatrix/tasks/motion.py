"""Following a timed trajectory tick by tick: the motion part that most primitives share."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from taskmatrix.skills.types import Plan, TimedTrajectory
from taskmatrix.tasks.base import TaskContext


class Follower:
    """Moves a group of the configuration along timed trajectories, one tick at a time.

    Several trajectories play one after the other. Tracking is kinematic (the configuration
    follows exactly), as in the paper's kinematic simulation; the tracking skill's dynamic
    controllers are for checking that the same motions can be tracked on the dynamics.
    """

    def __init__(self, ctx: TaskContext, trajectories: Sequence[TimedTrajectory]) -> None:
        self.parts = [(np.asarray(ctx.body.group_indices(t.group)), t) for t in trajectories]
        self.index = 0
        self.local = 0.0

    @property
    def duration(self) -> float:
        """Seconds of motion in all."""
        return float(sum(t.duration for _, t in self.parts))

    def step(self, ctx: TaskContext) -> bool:
        """Advance one tick; True once every trajectory has been played to its end."""
        while self.index < len(self.parts):
            idx, traj = self.parts[self.index]
            self.local += ctx.dt
            q, _, _ = traj.sample(self.local)
            ctx.state.q[idx] = q
            if self.local >= traj.duration - 1e-9:
                self.index += 1
                self.local = 0.0
                ctx.state.q[idx] = traj.positions[-1]
            return self.index >= len(self.parts)
        return True


def timed(ctx: TaskContext, plan: Plan, speed_factor: float | None = None) -> TimedTrajectory:
    """The planned path of ``plan`` in time, at the robot's limits."""
    return ctx.skills.timing.rescale(plan.group, plan.path, speed_factor=speed_factor)
