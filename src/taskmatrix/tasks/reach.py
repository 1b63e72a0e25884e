"""``reach(target, hand)``: a collision-free motion to where the hand can grasp (§IV-C 1)."""

from __future__ import annotations

import numpy as np

from taskmatrix.conditions.grasping import Grasping
from taskmatrix.errors import GraspError, SceneError
from taskmatrix.skills.grasp_types import GraspCandidate
from taskmatrix.skills.types import PoseTarget, TimedTrajectory
from taskmatrix.tasks.approach import find_approach
from taskmatrix.tasks.base import Done, Fail, Outcome, Parameter, TaskContext, TaskProgram
from taskmatrix.tasks.motion import Follower, timed
from taskmatrix.world.pose import Pose
from taskmatrix.world.state import WorldState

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
        for n, cand in enumerate(candidates, start=1):
            outcome = self._plan_grasp(ctx, cand)
            if outcome is None:
                self.side = cand.side
                return None
            reasons.append(f"candidate {n} ({cand.side} hand): {outcome.reason}")
        return Fail(f"no collision-free path to a grasp of {target}: " + "; ".join(reasons))

    def _reach_pose(self, ctx: TaskContext, target: dict) -> Outcome:
        side = self.params["hand"]
        pose = Pose.from_xyz_rpy(target.get("xyz", (0, 0, 0)), target.get("rpy", (0, 0, 0)))
        res = ctx.skills.kinematics.solve(side, PoseTarget(pose), ctx.state.q,
                                          use_base=self.params["use_base"])
        if not res.ok:
            return Fail(f"the {side} hand cannot reach that pose: {res.reason}")
        self.side = side
        walk, state = self._walk(ctx, res.q)
        if isinstance(walk, Fail):
            return walk
        group = ctx.body.hands[side].arm_torso
        plan = ctx.skills.planner.plan(state, group, res.q, time_budget=self.params["time_budget"])
        if not plan.ok:
            return Fail(plan.reason)
        self.follower = Follower(ctx, walk + [timed(ctx, plan)])
        return None

    def _walk(self, ctx: TaskContext, q_goal: np.ndarray
              ) -> tuple[list[TimedTrajectory] | Fail, WorldState]:
        """With ``use_base``: the base's path to where ``q_goal`` has it, arms as they are
        (the reach walks first, then moves the arm), and the world as it will be then.
        """
        base = ctx.body.base
        if not self.params["use_base"] or base is None:
            return [], ctx.state
        idx = ctx.body.group_indices(base)
        if float(np.max(np.abs(q_goal[idx] - ctx.state.q[idx]))) < 1e-6:
            return [], ctx.state
        plan = ctx.skills.planner.plan(ctx.state, base, q_goal[idx],
                                       time_budget=self.params["time_budget"])
        if not plan.ok:
            return Fail(f"no path for the base: {plan.reason}"), ctx.state
        after = ctx.state.copy()
        after.q[idx] = q_goal[idx]
        return [timed(ctx, plan)], after

    def _plan_grasp(self, ctx: TaskContext, cand: GraspCandidate) -> Fail | None:
        """Walk (with ``use_base``), a collision-free path to the pre-grasp with the object
        in the check, then the straight approach; None when all is planned.
        """
        walk, state = self._walk(ctx, np.asarray(cand.q))
        if isinstance(walk, Fail):
            return walk
        group = ctx.body.hands[cand.side].arm_torso
        approach = find_approach(ctx, state, group, cand)
        if isinstance(approach, str):
            return Fail(f"no straight approach: {approach}")
        plan = ctx.skills.planner.plan(state, group, approach.q_pregrasp,
                                       time_budget=self.params["time_budget"])
        if not plan.ok:
            return Fail(plan.reason)
        trajectories = walk + [timed(ctx, plan)]
        trajectories.append(ctx.skills.timing.rescale(group, approach.path))
        self.follower = Follower(ctx, trajectories)
        return None

    def on_step(self, ctx: TaskContext) -> Outcome:
        """Follow the path."""
        return Done({"hand": self.side}) if self.follower.step(ctx) else None
