"""``walk(x, y, yaw)``: move the planar base collision-free to a pose on the floor."""

from __future__ import annotations

import numpy as np

from taskmatrix.tasks.base import Done, Fail, Outcome, Parameter, TaskContext, TaskProgram
from taskmatrix.tasks.motion import plan_motion


class Walk(TaskProgram):
    """Move the base to (x, y, yaw): the MTM-1 body motions (walk, turn), abstracted.

    The legs stay at the standing posture; the base slides and turns, as the paper's
    kinematic Asimo did.
    """

    task_name = "walk"
    plans = True
    parameters = {
        "x": Parameter((float,), required=True, help="metres, world"),
        "y": Parameter((float,), required=True, help="metres, world"),
        "yaw": Parameter((float,), default=None, help="radians; keep the heading when absent"),
        "time_budget": Parameter((float,), default=2.0, help="planning seconds"),
    }

    def check_world(self, ctx: TaskContext) -> str | None:
        """The robot must have a mobile base."""
        if ctx.body.base is None:
            return f"{ctx.body.name} has a fixed base: it cannot walk"
        return None

    def resources(self, ctx: TaskContext) -> frozenset[str]:
        """The base."""
        return frozenset({"base"})

    def on_start(self, ctx: TaskContext) -> Outcome:
        """Plan the base."""
        idx = ctx.body.group_indices("base")
        current = ctx.state.q[idx]
        yaw = self.params["yaw"]
        if yaw is None:
            yaw = float(current[2])
        else:  # the turn of least magnitude to that heading
            yaw = float(current[2] + np.arctan2(np.sin(yaw - current[2]),
                                                np.cos(yaw - current[2])))
        goal = np.array([self.params["x"], self.params["y"], yaw])
        if np.max(np.abs(goal - current)) < 1e-6:
            return Done()
        ctx.planning_started(self)
        follower = plan_motion(ctx, self, "base", goal, self.params["time_budget"], "the base")
        if isinstance(follower, Fail):
            return follower
        self.follower = follower
        return None

    def on_step(self, ctx: TaskContext) -> Outcome:
        """Follow the path."""
        done = self.follower.progress(ctx)
        if isinstance(done, Fail):
            return done
        return Done() if done else None
