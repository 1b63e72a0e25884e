"""``reach(target, hand)``: a collision-free motion to where the hand can grasp (§IV-C 1)."""

from __future__ import annotations

import numpy as np

from taskmatrix.conditions.grasping import Grasping
from taskmatrix.errors import GraspError, SceneError
from taskmatrix.skills.types import PoseTarget
from taskmatrix.tasks.base import Done, Fail, Outcome, Parameter, TaskContext, TaskProgram
from taskmatrix.tasks.motion import Follower, timed
from taskmatrix.world.pose import Pose

HANDS = ("left", "right", "auto")


class Reach(TaskProgram):
    """Drive the robot from where it is to a configuration from which ``hand`` can grasp
    ``target`` (an object), or to a pose (``{xyz: [...], rpy: [...]}``) of the hand.

    The grasp skill proposes hand poses (with ``hand: auto``, for both hands, the best
    first); the planner finds a collision-free path of the arm and torso to the pre-grasp
    pose, and the hand then moves straight in along its approach, the object left out of
    the collision check only for those last centimetres. Returns at once when
    ``grasping(target)`` holds. Covers the MTM-1 reach cases A, B and D (a fixed, a
    varying or a small object); not C (search and select) nor E (an indefinite location).
    """

    task_name = "reach"
    parameters = {
        "target": Parameter((str, dict), required=True,
                            help="an object name, or a hand pose {xyz, rpy}"),
        "hand": Parameter((str,), default="auto", choices=HANDS, help="left, right or auto"),
        "use_base": Parameter((bool,), default=False, help="let the base move too"),
        "time_budget": Parameter((float,), default=2.0, help="planning seconds"),
    }

    def check_world(self, ctx: TaskContext) -> str | None:
        """The object must exist, the hand too."""
        target, hand = self.params["target"], self.params["hand"]
        if isinstance(target, str) and (target not in ctx.state.object_poses
                                        or target in ctx.state.removed):
            return f"there is no object '{target}' in the scene"
        if hand != "auto" and hand not in ctx.body.hands:
            return f"{ctx.body.name} has no {hand} hand"
        if isinstance(target, dict) and hand == "auto":
            return "reaching to a pose needs a hand: left or right"
        return None

    def _sides(self, ctx: TaskContext) -> list[str]:
        hand = self.params["hand"]
        return sorted(ctx.body.hands) if hand == "auto" else [hand]

    def resources(self, ctx: TaskContext) -> frozenset[str]:
        """The arm(s) and torso that may move (both arms' for ``auto``, until one is
        chosen), the base with ``use_base``.
        """
        out: set[str] = set()
        for side in self._sides(ctx):
            out |= ctx.body.resources_of(ctx.body.hands[side].arm_torso)
        if self.params["use_base"] and ctx.body.base:
            out.add("base")
        return frozenset(out)

    def on_start(self, ctx: TaskContext) -> Outcome:
        """Choose the grasp, plan the reach."""
        target = self.params["target"]
        if isinstance(target, str) and Grasping(target).evaluate(ctx.state, ctx.body):
            return Done({"already": "grasping"})
        ctx.planning_started(self)
        if isinstance(target, dict):
            return self._reach_pose(ctx, target)
        try:
            candidates = ctx.skills.grasping.candidates(
                ctx.state, target, None if self.params["hand"] == "auto" else self.params["hand"],
                use_base=self.params["use_base"])
        except (GraspError, SceneError) as exc:
            return Fail(f"no grasp of {target}: {exc}")
        if not candidates:
            return Fail(f"no reachable, collision-free grasp of {target}")
        reasons = []
        for cand in candidates:
            outcome = self._plan_to(ctx, cand.side, cand.q, cand.T_world_pregrasp, target)
            if outcome is None:
                self.side = cand.side
                return None
            reasons.append(outcome.reason if isinstance(outcome, Fail) else "")
        return Fail(f"no collision-free path to a grasp of {target}: {reasons[0]}")

    def _reach_pose(self, ctx: TaskContext, target: dict) -> Outcome:
        side = self.params["hand"]
        pose = Pose.from_xyz_rpy(target.get("xyz", (0, 0, 0)), target.get("rpy", (0, 0, 0)))
        res = ctx.skills.kinematics.solve(side, PoseTarget(pose), ctx.state.q,
                                          use_base=self.params["use_base"])
        if not res.ok:
            return Fail(f"the {side} hand cannot reach that pose: {res.reason}")
        self.side = side
        return self._plan_to(ctx, side, res.q, None, None)

    def _plan_to(self, ctx: TaskContext, side: str, q_goal: np.ndarray, pregrasp: Pose | None,
                 obj: str | None) -> Outcome:
        group = ctx.body.hands[side].arm_torso
        if self.params["use_base"] and ctx.body.base:
            group_list: list[str] | str = [ctx.body.base, group]
        else:
            group_list = group
        budget = self.params["time_budget"]
        q_pre = q_goal
        if pregrasp is not None:
            res = ctx.skills.kinematics.solve(side, PoseTarget(pregrasp), q_goal,
                                              use_base=False, max_restarts=2)
            if res.ok:
                q_pre = res.q
        plan = ctx.skills.planner.plan(ctx.state, group_list, q_pre, time_budget=budget)
        if not plan.ok:
            return Fail(plan.reason)
        trajectories = [timed(ctx, plan)]
        if q_pre is not q_goal:
            after = ctx.state.copy()
            after.q = plan.q_goal if plan.q_goal is not None else q_pre
            approach = ctx.skills.planner.plan(after, group_list, q_goal, time_budget=budget,
                                               ignore=[obj] if obj else ())
            if not approach.ok:
                return Fail(f"cannot approach from the pre-grasp: {approach.reason}")
            trajectories.append(timed(ctx, approach))
        self.follower = Follower(ctx, trajectories)
        return None

    def on_step(self, ctx: TaskContext) -> Outcome:
        """Follow the path."""
        return Done({"hand": self.side}) if self.follower.step(ctx) else None
