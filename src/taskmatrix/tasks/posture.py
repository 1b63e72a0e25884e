"""``posture(chain, posture)``: go to a named posture, collision-free."""

from __future__ import annotations

import numpy as np

from taskmatrix.failures import FailureKind
from taskmatrix.tasks.base import Done, Fail, Outcome, Parameter, TaskContext, TaskProgram
from taskmatrix.tasks.motion import plan_motion


class Posture(TaskProgram):
    """Move ``chain`` (a group) to the values the named ``posture`` gives its joints.

    The values live with the robot (SRDF group states, the profile's postures), so the same
    call works on any robot that names the posture. Completes at once when already there.
    (The parameter is ``posture``, not ``name``: ``name`` is every program's instance name.)
    """

    task_name = "posture"
    plans = True
    parameters = {
        "chain": Parameter((str,), required=True, help="the group to move, e.g. right_arm_torso"),
        "posture": Parameter((str,), required=True, help="the posture, e.g. arms_rest"),
        "time_budget": Parameter((float,), default=2.0, help="planning seconds"),
    }

    def check_world(self, ctx: TaskContext) -> str | None:
        """The chain and posture must exist on this robot."""
        body = ctx.body
        if self.params["chain"] not in body.groups:
            return (f"{body.name} has no group '{self.params['chain']}'; known: "
                    f"{', '.join(sorted(body.groups))}")
        if self.params["posture"] not in body.postures:
            return (f"{body.name} has no posture '{self.params['posture']}'; known: "
                    f"{', '.join(sorted(body.postures))}")
        return None

    def resources(self, ctx: TaskContext) -> frozenset[str]:
        """The body parts of the chain."""
        return ctx.body.resources_of(self.params["chain"])

    def on_start(self, ctx: TaskContext) -> Outcome:
        """Plan to the posture."""
        chain = self.params["chain"]
        idx = ctx.body.group_indices(chain)
        p_idx, p_val = ctx.body.postures[self.params["posture"]]
        goal = ctx.state.q[idx].copy()
        where = {int(i): k for k, i in enumerate(idx)}
        touched = 0
        for i, v in zip(p_idx, p_val, strict=True):
            if int(i) in where:
                goal[where[int(i)]] = v
                touched += 1
        # a continuous joint goes to the posture's angle the shortest way round
        goal = ctx.state.q[idx] + ctx.body.difference(ctx.state.q[idx], goal, idx)
        if touched == 0:
            return Fail(FailureKind.BAD_INPUT,
                        f"posture '{self.params['posture']}' sets no joint of '{chain}'")
        if np.max(np.abs(ctx.body.difference(ctx.state.q[idx], goal, idx))) < 1e-6:
            return Done()
        ctx.planning_started(self)
        follower = plan_motion(ctx, self, chain, goal, self.params["time_budget"],
                               f"'{self.params['posture']}'")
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
