"""``wave(hand, times)``: raise a hand beside the head and wave it (paper §V's greeting)."""

from __future__ import annotations

import numpy as np

from taskmatrix.failures import FailureKind
from taskmatrix.skills.types import PoseTarget, TimedTrajectory
from taskmatrix.tasks.base import Done, Fail, Outcome, Parameter, TaskContext, TaskProgram
from taskmatrix.tasks.motion import PLAN_TRIES, Follower, timed, timed_path
from taskmatrix.world.pose import FloatArray, Pose

RAISE = (0.15, 0.25, 0.0)
"""Metres: where the raised hand goes, from the head's view frame, in the robot's heading
frame (forward, outward to the hand's side, up)."""
SWING = 0.10
"""Metres: how far the hand swings to each side of the raised spot."""
REGION = 0.08
"""Metres: the raised spot is a ball of this radius (arms differ in length)."""
SOLVE_TRIES = 8
"""Inverse kinematics tries for a collision-free configuration at each spot."""


class Wave(TaskProgram):
    """Raise ``hand`` beside the head, swing it side to side ``times`` times, then bring the
    arm back the way it came.

    Spots are relative to the head and the robot's heading, so the same call works on any
    robot with a head (without one, from the hand's own start). Only the arm moves (no
    torso): a ``fixate`` may turn the base and the head at the same time. Every motion is
    planned or checked collision-free; orientation is left free.
    """

    task_name = "wave"
    plans = True
    parameters = {
        "hand": Parameter((str,), default="auto", choices=("left", "right", "auto"),
                          help="the waving hand; auto: right if there is one"),
        "times": Parameter((int,), default=3, help="swings to each side",
                           check=lambda n: None if n >= 1 else "is at least 1"),
        "time_budget": Parameter((float,), default=2.0, help="planning seconds"),
    }

    def check_world(self, ctx: TaskContext) -> str | None:
        """The hand must exist."""
        hand = self.params["hand"]
        if hand == "auto":
            hand = "right" if "right" in ctx.body.hands else next(iter(ctx.body.hands), None)
            if hand is None:
                return f"{ctx.body.name} has no hand to wave"
        if hand not in ctx.body.hands:
            return f"{ctx.body.name} has no {hand} hand"
        self.side = hand
        return None

    def resources(self, ctx: TaskContext) -> frozenset[str]:
        """The arm (not the torso)."""
        return ctx.body.resources_of(ctx.body.hands[self.side].arm)

    def _spot(self, ctx: TaskContext, swing: float) -> Pose:
        state = ctx.state
        if ctx.body.root is not None:  # the heading of the front, fixed base or planar
            yaw = ctx.body.heading(state.q)
        else:
            x_axis = state.frames[f"hand.{self.side}"].rotation[:, 0]
            yaw = float(np.arctan2(x_axis[1], x_axis[0]))
        forward = np.array([np.cos(yaw), np.sin(yaw), 0.0])
        left = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
        outward = left if self.side == "left" else -left
        origin = (state.frames["head.view"].translation if "head.view" in state.frames
                  else state.frames[f"hand.{self.side}"].translation + np.array([0, 0, 0.4]))
        xyz = (origin + RAISE[0] * forward + (RAISE[1] + swing) * outward
               + RAISE[2] * np.array([0.0, 0.0, 1.0]))
        return Pose(np.eye(3), xyz)

    def _solve(self, ctx: TaskContext, q: FloatArray, swing: float, radius: float,
               starts: tuple[FloatArray, ...] = ()) -> FloatArray | Fail:
        """A collision-free arm configuration with the hand at the spot ``swing`` metres to
        the side of the raised one (within ``radius``): inverse kinematics from ``q``, then
        from each of ``starts``, then from arm configurations drawn within the joint limits
        (:data:`SOLVE_TRIES` in all; seeded by the spot, so a run repeats). Inverse
        kinematics alone knows nothing of collisions: near the body an arm's solution may
        put its upper arm into the torso (as on Alex), and a swing there would be refused
        only once timed; from one start it converges to one solution, so other solutions
        need other starts (Baxter's arm, beside the collision spheres about its head).
        """
        target = PoseTarget(self._spot(ctx, swing), position_only=True,
                            position_tolerance=radius)
        arm = ctx.body.hands[self.side].arm
        checker = ctx.skills.collision.checker(ctx.state, group=arm)
        idx = ctx.body.group_indices(arm)
        rng = np.random.default_rng(len(self.spots))
        froms = [q, *starts]
        first: Fail | None = None
        touching: list[str] = []
        for k in range(SOLVE_TRIES):
            start = froms[k] if k < len(froms) else ctx.body.drawn(q, idx, rng)
            res = ctx.skills.kinematics.solve(self.side, target, start, use_torso=False,
                                              seed=len(self.spots) + k)
            if not res.ok:
                first = first or Fail(res.status.kind, res.reason)
                continue
            found = np.asarray(res.q)
            if not (checker.in_collision(found) and checker.exact_in_collision(found)):
                return found
            touching.extend(f"{c.first} ~ {c.second}" for c in checker.report(found).contacts)
        if touching:
            pair = max(set(touching), key=touching.count)
            return Fail(FailureKind.COLLISION, f"the hand reaches the spot only in collision "
                        f"({pair}, {SOLVE_TRIES} tries)")
        assert first is not None
        return first

    def on_start(self, ctx: TaskContext) -> Outcome:
        """Plan the raise, the swings and the way back."""
        ctx.planning_started(self)
        hand = ctx.body.hands[self.side]
        idx = ctx.body.group_indices(hand.arm)
        self.spots: list[FloatArray] = []
        raised = self._solve(ctx, ctx.state.q, 0.0, REGION)
        if isinstance(raised, Fail):
            return Fail(raised.kind, f"the {self.side} hand cannot be raised beside the head: "
                        f"{raised.reason}")
        self.spots.append(raised)
        after = ctx.state.copy()
        after.q[:] = raised
        for _ in range(PLAN_TRIES):  # a path whose timed (spline) form collides: plan anew
            plan = ctx.skills.planner.plan(ctx.state, hand.arm, raised,
                                           time_budget=self.params["time_budget"])
            if not plan.ok:
                return Fail(plan.status.kind, f"no path to raise the {self.side} hand: "
                            f"{plan.reason}")
            up = timed(ctx, plan)
            down = (timed_path(ctx, hand.arm, np.asarray(plan.path)[::-1], state=after)
                    if not isinstance(up, Fail) else up)
            if not isinstance(down, Fail):
                break
        if isinstance(up, Fail):
            return up
        if isinstance(down, Fail):
            return down
        trajectories: list[TimedTrajectory] = [up]
        # swings: small moves about the raised spot, each from the one before (precise)
        path = [raised[idx]]
        q = raised
        for k in range(2 * self.params["times"]):
            sign = 1.0 if k % 2 == 0 else -1.0
            found = self._solve(ctx, q, sign * SWING, 0.01, starts=(raised,))
            if isinstance(found, Fail):
                return Fail(found.kind, f"the {self.side} hand cannot swing: {found.reason}")
            self.spots.append(found)
            path.append(found[idx])
            q = found
        path.append(raised[idx])
        swings = timed_path(ctx, hand.arm, np.asarray(path), state=after)
        if isinstance(swings, Fail):
            return swings
        trajectories.append(swings)
        trajectories.append(down)
        self.follower = Follower(ctx, self, trajectories)
        self.wave_start = ctx.time + up.duration
        self.wave_end = self.wave_start + swings.duration
        return None

    def on_step(self, ctx: TaskContext) -> Outcome:
        """Follow."""
        done = self.follower.progress(ctx)
        if isinstance(done, Fail):
            return done
        if not done:
            return None
        return Done({"hand": self.side, "swings": 2 * self.params["times"],
                     "waving": [round(self.wave_start, 4), round(self.wave_end, 4)]})
