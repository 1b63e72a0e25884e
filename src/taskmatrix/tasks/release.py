"""``release(hand)``: open the fingers back to the rest posture (§IV-C 4, MTM-1 RL1)."""

from __future__ import annotations

import numpy as np

from taskmatrix.failures import FailureKind
from taskmatrix.skills.types import PoseTarget, TimedTrajectory
from taskmatrix.tasks.base import Done, Fail, Outcome, Parameter, TaskContext, TaskProgram
from taskmatrix.tasks.motion import Follower, timed_path
from taskmatrix.world.pose import Pose
from taskmatrix.world.state import WorldState


class Release(TaskProgram):
    """Open ``hand``'s fingers to their rest (open) posture along a joint-space trajectory.

    The hand is named, or found: ``object`` names what to let go of (the hand holding it),
    and with neither, the one hand that holds something. The object it held stays where it
    was put, resting on the support beneath it (as the backend puts it down: the kinematic
    one drops it straight onto that support). Then, with ``retreat``
    (metres, the default 10 cm), the open hand is drawn straight away, the arm alone, so
    that it is clear of what it let go of and of the support before anything else moves (a
    hand whose grasp failed backs off so too): up, or else back the way it came in (see
    :meth:`_retreat`); when every such move would collide, the hand stays (the result says
    ``retreated: false``). Releasing an empty, open hand completes at once.
    """

    task_name = "release"
    parameters = {
        "hand": Parameter((str,), default="auto", choices=("left", "right", "auto"),
                          help="the hand to open; auto: the one holding 'object'"),
        "object": Parameter((str,), default=None, help="the object to let go of"),
        "retreat": Parameter((float,), default=0.10, help="metres to draw the hand up after",
                             check=lambda v: None if 0.0 <= v <= 0.5 else "is 0 to 0.5 m"),
    }

    def check_world(self, ctx: TaskContext) -> str | Fail | None:
        """The hand must exist; with ``object``, hold it (else ``lost-object``)."""
        hand, name = self.params["hand"], self.params["object"]
        if hand != "auto" and hand not in ctx.body.hands:
            return f"{ctx.body.name} has no {hand} hand"
        if name is not None:
            holder = ctx.state.holder(name)
            if holder is None:
                return Fail(FailureKind.LOST_OBJECT, f"no hand holds {name}")
            if hand not in ("auto", holder):
                return f"{name} is in the {holder} hand, not the {hand}"
            self.side = holder
        elif hand != "auto":
            self.side = hand
        else:
            holding = sorted(ctx.state.attachments)
            if len(holding) != 1:
                return ("name the hand or the object: " + (
                    "no hand holds anything" if not holding
                    else f"both hands hold something ({', '.join(holding)})"))
            self.side = holding[0]
        return None

    def resources(self, ctx: TaskContext) -> frozenset[str]:
        """The fingers, and the arm when the hand retreats."""
        out = {f"{self.side}_hand"}
        if self.params["retreat"] > 0:
            out |= ctx.body.resources_of(ctx.body.hands[self.side].arm)
        return frozenset(out)

    def on_start(self, ctx: TaskContext) -> Outcome:
        """Let go of the object; plan the opening."""
        side = self.side
        held = ctx.state.attachments.get(side)
        height = float(ctx.state.object_poses[held.object].translation[2]) if held else 0.0
        self.released = ctx.backend.let_go(self.name, side)
        self.drop = height - float(ctx.state.object_poses[self.released].translation[2]) \
            if self.released else 0.0
        hand = ctx.body.hands[side]
        idx = ctx.body.group_indices(hand.fingers)
        self.retreated = False
        if idx.size == 0 or np.max(np.abs(ctx.state.q[idx] - hand.open)) < 1e-6:
            # open already, or a hand without fingers (a flange, a fixed hand): nothing opens
            return Done(self._data())
        traj = ctx.skills.grasping.open_trajectory(ctx.state, side)
        trajectories = [traj]
        if self.params["retreat"] > 0:  # also a hand whose grasp failed: it backs off
            opened = ctx.state.copy()
            opened.q[idx] = hand.open
            ctx.skills.kinematics.update(opened)
            up = self._retreat(ctx, opened)
            if up is not None:
                trajectories.append(up)
                self.retreated = True
        self.follower = Follower(ctx, self, trajectories)
        return None

    def _retreat(self, ctx: TaskContext, opened: WorldState) -> TimedTrajectory | None:
        """The open hand drawn straight by ``retreat``, the arm alone, checked; or None.

        The ways tried, in turn: straight up; back against the hand's approach axis (the way
        it came in, as MoveIt's post-place retreat goes); the two together (up and back, at
        45 degrees); and horizontally away from what it let go of. The first the arm can
        follow without a collision is taken: a hand under a shelf's board cannot go up, but
        it can draw back out of the shelf.
        """
        T = opened.frames[f"hand.{self.side}"]
        arm = ctx.body.hands[self.side].arm
        idx = ctx.body.group_indices(arm)
        for way in self._retreat_ways(ctx, opened):
            goal = PoseTarget(Pose(T.rotation, T.translation + self.params["retreat"] * way),
                              position_tolerance=0.02, angle_tolerance=0.2)
            res = ctx.skills.kinematics.solve(self.side, goal, opened.q, use_torso=False,
                                              max_restarts=2)
            if not res.ok:
                continue
            path = np.array([opened.q[idx], np.asarray(res.q)[idx]])
            # what it let go of may still touch the open hand at the start: left out of the
            # check
            up = timed_path(ctx, arm, path, state=opened,
                            ignore=[self.released] if self.released else [])
            if not isinstance(up, Fail):
                return up
        return None

    def _retreat_ways(self, ctx: TaskContext, opened: WorldState) -> list[np.ndarray]:
        """The unit directions (world) a retreat tries, in order, each once."""
        T = opened.frames[f"hand.{self.side}"]
        up = np.array([0.0, 0.0, 1.0])
        ways = [up]
        axis = ctx.body.hands[self.side].approach_axis
        if axis is not None:
            back = -(T.rotation @ np.asarray(axis, dtype=float))
            ways += [back, up + back]
        if self.released:
            away = T.translation - opened.object_poses[self.released].translation
            away[2] = 0.0
            ways.append(away)
        out: list[np.ndarray] = []
        for w in ways:
            n = float(np.linalg.norm(w))
            if n < 1e-6:
                continue
            w = w / n
            if all(float(w @ o) < 0.999 for o in out):
                out.append(w)
        return out

    def _data(self) -> dict:
        if not self.released:
            return {"hand": self.side, "retreated": self.retreated}
        return {"hand": self.side, "released": self.released, "drop": round(self.drop, 4),
                "retreated": self.retreated}

    def on_step(self, ctx: TaskContext) -> Outcome:
        """Open."""
        done = self.follower.progress(ctx)
        if isinstance(done, Fail):
            return done
        return Done(self._data()) if done else None
