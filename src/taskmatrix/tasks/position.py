"""``position(object, target, hand)``: move a held object (or its task frame) to a target."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from taskmatrix.conditions.geometry import box_gap, object_box
from taskmatrix.failures import FailureKind
from taskmatrix.skills.interfaces import ConfigurationChecker
from taskmatrix.skills.types import Contact, Ignore, PoseTarget, TimedTrajectory
from taskmatrix.tasks.base import (
    Done,
    Fail,
    Outcome,
    Parameter,
    TaskContext,
    TaskProgram,
    cannot_walk,
)
from taskmatrix.tasks.motion import (
    STAND_BEARINGS,
    AtState,
    Follower,
    plan_timed,
    stand_spots,
    timed,
    timed_path,
    walk_to,
)
from taskmatrix.world.pose import Pose, rotation_about_z

ABOVE_CLEARANCE = 0.01  # metres left under an object put on a surface, before release
EDGE_MARGIN = 0.03  # metres kept between an object put on a top and the top's edges
LIFT = 0.03  # metres a held object is lifted off what it rests on before it moves
IK_STARTS = 4  # collision-free inverse-kinematics solutions wanted per target
IK_TRIES = 12  # inverse-kinematics attempts per target, at most
TUCK = 0.15  # metres a held object is drawn in and up before a walk that needs it
STRAIGHT_UP_TO = 0.3  # metres: a move this short is tried as a straight line of the hand first
STRAIGHT_STEP = 0.01  # metres between the poses solved along that line
OFF_TARGET = 0.002  # metres: a frame farther than this beyond its tolerance when the motion
CORRECTIONS = 2  # ends is corrected at most this many times (another task moved the body
# meanwhile, or the inverse kinematics stopped at the region's edge), then the task fails
BACK_OFF = 0.4  # metres short of its place the base stops before the arm moves too
WHOLE_BODY_TRIES = 16  # whole-body IK attempts (seeds), for up to IK_STARTS clear solutions
NEAR_HAND = 0.05  # metres: a frame this close to the hand turns about the hand
DRIVEN_WALKS = 2  # walks per target before the arm moves, when other tasks drive its torso
SETTLE_TICKS = 3  # ticks the joints an arm-only motion hangs from must be still first
SETTLE_MAX = 3.0  # seconds waited for them at most
STILL = 1e-4  # radians a tick: still
YAWS = (0.0, 0.4, -0.4, 0.8, -0.8, 1.2, -1.2, 1.6, -1.6, 2.4, -2.4, np.pi)
"""Radians: turns about the vertical tried, in order, for a task frame far from the hand."""


class Position(TaskProgram):
    """Move the object held in ``hand`` so that it — or its task frame, written
    ``vacuum.nozzle`` — reaches ``target``, collision-free (paper §IV-C 2: MTM-1 move and
    position in one program, the object as the end-effector).

    ``target`` is one of:

    - an object or fixture to put the held object on: the spot of the target's top nearest
      to where the object is, at least :data:`EDGE_MARGIN` plus the object's half width
      inside its edges, the object's bottom ``1 cm`` over it (within 2 cm); a task frame
      (``vacuum.nozzle``) goes itself over that spot, as high over the top as it is over
      its object's bottom, plus ``1 cm``;
    - a task frame of one, ``shelf.slot_1``: the object's bottom ``1 cm`` over the frame's
      origin, within 2 cm of it;
    - a point ``{xyz: [x, y, z]}`` with an optional ``tolerance`` (metres: a region) and
      ``rpy``; with ``relative: true`` the point is an offset, in world axes, from where the
      object's frame is when the target's turn comes (``{xyz: [0, 0, 0.15], relative:
      true}`` lifts it 15 cm: the 3 cm lift off a support, or a walk, on the way to a target
      is part of its motion, not a new start);
    - a list of these for a sweeping motion, visited in order.

    Without ``rpy`` the object keeps its orientation, free to turn about the vertical. The
    held object moves with the hand and is checked for collision as part of the robot. An
    object that rests on something (a ball on the table) is first lifted straight up by
    3 cm, what it rests on left out of the collision check for that lift only. With
    ``use_base``, a target the arm cannot reach from where the robot stands is reached by
    walking first (whole-body inverse kinematics picks where to stand); on a robot whose
    base is fixed (an arm on a table) the failure says first that it cannot walk.

    A target is reached when the frame ends within its tolerance (plus 2 mm). One that ends
    farther (another task moved the body meanwhile) is moved to again, at most
    :data:`CORRECTIONS` times; then the task fails, saying how far off it is: it never
    reports a target reached that was not. When another task drives the joints the arm hangs
    from (a ``fixate`` turning G1's waist), the arm moves alone, each of its motions planned
    once those joints are still, and a walk comes first, on its own.

    A target out of reach fails with kind ``unreachable``, or ``collision`` when the places
    to stand reach it only in collision; a target reached only in collision, or with no
    path there, with the planner's kind; a frame still off its target after the corrections
    with ``timeout``; an object no hand holds with ``lost-object`` (at the start, or when it
    leaves the hand on the way: a backend with physics may let it slip).
    """

    task_name = "position"
    plans = True
    parameters = {
        "object": Parameter((str,), required=True,
                            help="the held object, or its task frame (vacuum.nozzle)"),
        "target": Parameter((str, dict, list), required=True,
                            help="an object to put it on, {xyz, rpy, tolerance}, or a list"),
        "hand": Parameter((str,), default="auto", choices=("left", "right", "auto"),
                          help="the hand that holds it"),
        "use_base": Parameter((bool,), default=False,
                              help="walk when a target is out of the arm's reach"),
        "time_budget": Parameter((float,), default=2.0, help="planning seconds per target"),
    }

    def _names(self) -> tuple[str, str]:
        name, _, frame = self.params["object"].partition(".")
        return name, frame

    def check_world(self, ctx: TaskContext) -> str | Fail | None:
        """The object must be held (by ``hand``), targets must exist."""
        name, frame = self._names()
        holder = ctx.state.holder(name)
        if holder is None:
            return Fail(FailureKind.LOST_OBJECT, f"no hand holds {name}: grasp it first")
        if self.params["hand"] != "auto" and holder != self.params["hand"]:
            return f"{name} is in the {holder} hand, not the {self.params['hand']}"
        if frame:
            obj = ctx.state.scene.object(name)
            if frame not in obj.frames:
                return (f"{name} has no task frame '{frame}'; its frames: "
                        f"{', '.join(obj.frames) or 'none'}")
        targets = self.params["target"]
        for t in targets if isinstance(targets, list) else [targets]:
            if isinstance(t, str):
                t_name, _, t_frame = t.partition(".")
                if t_name not in ctx.state.object_poses or t_name in ctx.state.removed:
                    return f"there is no target object '{t_name}' in the scene"
                if t_frame and t_frame not in ctx.state.scene.object(t_name).frames:
                    return (f"{t_name} has no task frame '{t_frame}'; its frames: "
                            f"{', '.join(ctx.state.scene.object(t_name).frames) or 'none'}")
            elif not isinstance(t, dict) or "xyz" not in t:
                return "a target point needs 'xyz'"
            elif len(t["xyz"]) != 3:
                return "a target point's 'xyz' is [x, y, z]"
        self.side = holder
        return None

    def resources(self, ctx: TaskContext) -> frozenset[str]:
        """The holding arm, and the torso unless another running task drives it (a
        ``fixate`` whose head is the robot's waist): then the arm moves alone.
        """
        hand = ctx.body.hands[self.side]
        arm = ctx.body.resources_of(hand.arm)
        torso = ctx.body.resources_of(hand.arm_torso) - arm
        busy = any(ctx.holder(r) not in (None, self.name) for r in torso)
        self.group = hand.arm if busy else hand.arm_torso
        return ctx.body.resources_of(self.group)

    def on_start(self, ctx: TaskContext) -> Outcome:
        """Plan to the first target."""
        targets = self.params["target"]
        self.targets: list[Any] = list(targets) if isinstance(targets, list) else [targets]
        self.reached = 0
        self.turn_from = self._frame_pose(ctx)[0].translation.copy()  # a relative target's origin
        self.corrections = 0
        self.preliminary = False  # following a lift or a walk: the target's motion is next
        self.walks = 0  # walks before the arm's motion, for the current target
        self.pending: Callable[[], Outcome] | None = None
        ctx.planning_started(self)
        return self._when_still(ctx, lambda: self._begin(ctx))

    def _begin(self, ctx: TaskContext) -> Outcome:
        supports = self._touching(ctx)
        if supports:
            return self._lift(ctx, supports)
        return self._next(ctx)

    def _driven(self, ctx: TaskContext) -> np.ndarray | None:
        """The joints the arm hangs from that another task drives (G1's waist, turned by a
        ``fixate``: then :meth:`resources` left them out of the group), or None.
        """
        hand = ctx.body.hands[self.side]
        if self.group != hand.arm:
            return None
        arm = set(int(i) for i in ctx.body.group_indices(hand.arm))
        idx = sorted(set(int(i) for i in ctx.body.group_indices(hand.arm_torso)) - arm)
        return np.array(idx, dtype=int) if idx else None

    def _when_still(self, ctx: TaskContext, action: Callable[[], Outcome]) -> Outcome:
        """``action`` (a motion to plan) now, or, when another task drives the joints the arm
        hangs from, once they have been still for :data:`SETTLE_TICKS` ticks (at most
        :data:`SETTLE_MAX` seconds from now): an arm motion planned while they turn would
        end elsewhere, or in collision.
        """
        idx = self._driven(ctx)
        if idx is None:
            return action()
        self.pending = action
        self.still = 0
        self.watched_idx = idx
        self.watched = ctx.state.q[idx].copy()
        self.wait_until = ctx.time + SETTLE_MAX
        return None

    def _settling(self, ctx: TaskContext) -> bool:
        """One tick of waiting for :meth:`_when_still`; False once it is time to act."""
        q = ctx.state.q[self.watched_idx]
        moved = float(np.max(np.abs(q - self.watched)))
        self.still = self.still + 1 if moved <= STILL else 0
        self.watched = q.copy()
        return self.still < SETTLE_TICKS and ctx.time < self.wait_until

    def _touching(self, ctx: TaskContext) -> list[str]:
        """Objects the held object rests on or touches (bounding boxes within 2 mm)."""
        name, _ = self._names()
        box = object_box(ctx.state, name)
        return [o for o in ctx.state.present_objects()
                if o != name and ctx.state.holder(o) is None
                and box_gap(box, object_box(ctx.state, o)) < 0.002]

    def _lift(self, ctx: TaskContext, supports: list[str]) -> Outcome:
        """Lift the held object straight up off what it rests on (MTM-1: disengage).

        The object and the hand holding it may touch what it rests on (it starts there);
        the rest of the robot may not: an elbow is checked against the table as ever.
        """
        T_hand = ctx.state.frames[f"hand.{self.side}"]
        up = Pose(T_hand.rotation, T_hand.translation + np.array([0.0, 0.0, LIFT]))
        held = self._names()[0]
        allowed: list[Ignore] = [pair for support in supports
                                 for pair in ((held, support), (f"hand.{self.side}", support))]
        # straight up, the hand on a line, when the arm can follow it: a lift is a short move,
        # not a motion to wherever an inverse kinematics solution from a random start is
        straight = self._straight(ctx, self.group, PoseTarget(up, angle_tolerance=0.02), up,
                                  ignore=allowed)
        if straight is not None:
            self.preliminary = True
            self.follower = Follower(ctx, self, [straight])
            return None
        checker = ctx.skills.collision.checker(ctx.state, ignore=allowed)
        # the nearest solution first; others (an elbow clear of the clutter) when it collides
        clear, colliding, first = self._solutions(
            ctx, PoseTarget(up, angle_tolerance=0.02), self.group, checker, wanted=1)
        if not clear and not colliding:
            return Fail(_kind(first), f"cannot lift {self._names()[0]} off "
                        f"{', '.join(supports)}: {_reason(first)}")
        group = self.group
        plan = ctx.skills.planner.plan(ctx.state, group, clear or colliding[:1], ignore=allowed,
                                       time_budget=self.params["time_budget"])
        if not plan.ok:
            return Fail(plan.status.kind, f"cannot lift {self._names()[0]} off "
                        f"{', '.join(supports)}: {plan.reason}")
        trajectory = timed(ctx, plan, ignore=allowed)
        if isinstance(trajectory, Fail):
            return trajectory
        self.preliminary = True
        self.follower = Follower(ctx, self, [trajectory])
        return None

    def _frame_pose(self, ctx: TaskContext) -> tuple[Pose, Pose]:
        """``T_world_frame`` now, and ``T_hand_frame``."""
        name, frame = self._names()
        T_object_frame = ctx.state.scene.object(name).frame(frame) if frame else Pose()
        T_hand_frame = ctx.state.attachments[self.side].T_hand_object @ T_object_frame
        return ctx.state.object_poses[name] @ T_object_frame, T_hand_frame

    def _goal(self, ctx: TaskContext, target: Any) -> tuple[Pose, float, bool]:
        """``T_world_frame`` wanted, its position tolerance, and whether yaw is free."""
        T_world_frame, _ = self._frame_pose(ctx)
        if isinstance(target, str):
            name, _ = self._names()
            o_lo, o_hi = ctx.state.scene.object(name).aabb(ctx.state.object_poses[name])
            lift = float(T_world_frame.translation[2] - o_lo[2])  # frame height over bottom
            t_name, _, t_frame = target.partition(".")
            if t_frame:
                spot = (ctx.state.object_poses[t_name]
                        @ ctx.state.scene.object(t_name).frame(t_frame)).translation
                xyz = np.array([spot[0], spot[1], spot[2] + lift + ABOVE_CLEARANCE])
                return Pose(T_world_frame.rotation, xyz), 0.02, True
            lo, hi = ctx.state.scene.object(t_name).aabb(ctx.state.object_poses[t_name])
            # an object goes with its footprint over the spot, a task frame itself (a
            # nozzle over the debris): the frame's offset from the footprint's centre
            centre = (o_lo[:2] + o_hi[:2]) / 2
            offset = (T_world_frame.translation[:2] - centre if not self._names()[1]
                      else np.zeros(2))
            half = np.maximum((hi[:2] - lo[:2]) / 2 - (o_hi[:2] - o_lo[:2]) / 2 - EDGE_MARGIN,
                              0.005)
            middle = (lo[:2] + hi[:2]) / 2 + offset
            spot = np.clip(T_world_frame.translation[:2], middle - half, middle + half)
            xyz = np.array([spot[0], spot[1], hi[2] + lift + ABOVE_CLEARANCE])
            return Pose(T_world_frame.rotation, xyz), 0.02, True
        xyz = np.asarray(target["xyz"], dtype=float)
        if target.get("relative", False):
            xyz = self.turn_from + xyz
        tol = float(target.get("tolerance", 0.005))
        if "rpy" in target:
            return Pose.from_xyz_rpy(xyz, target["rpy"]), tol, False
        return Pose(T_world_frame.rotation, xyz), tol, True

    def _next(self, ctx: TaskContext, goal: tuple[Pose, float] | None = None) -> Outcome:
        """Plan the motion to the current target (to ``goal``, when correcting)."""
        target = self.targets[self.reached]
        T_world_goal, tol, free_yaw = self._goal(ctx, target)
        if goal is not None:  # a relative target is relative to where the motion started
            T_world_goal, tol = Pose(T_world_goal.rotation, goal[0].translation), goal[1]
        self.goal = (T_world_goal, tol)
        _, T_hand_frame = self._frame_pose(ctx)
        goals = self._hand_goals(T_world_goal, T_hand_frame, tol, free_yaw)
        group = self.group
        clear: list[np.ndarray] = []
        colliding: list[np.ndarray] = []
        first: Fail | None = None
        checker = ctx.skills.collision.checker(ctx.state)  # one for every goal of this target
        for hand_goal in goals:
            clear_here, colliding_here, why = self._solutions(ctx, hand_goal, group, checker)
            clear += clear_here
            colliding += colliding_here
            first = first or why
            if len(clear) >= IK_STARTS:
                break
        walking = self.params["use_base"] and ctx.body.base is not None
        straight = self._straight(ctx, group, goals[0], T_world_goal)
        if straight is not None:
            self.follower = Follower(ctx, self, [straight])
            return None
        plan = None
        if clear:
            plan = ctx.skills.planner.plan(ctx.state, group, clear,
                                           time_budget=self.params["time_budget"])
        if (plan is None or not plan.ok) and walking:
            # out of reach, or reached only in collision, or no path from here: stand elsewhere
            whole_body, elsewhere = self._standing_solutions(ctx, goals, group, T_world_goal,
                                                             checker)
            if whole_body:
                return self._walk_and_place(ctx, group, whole_body, checker)
            if not clear and not colliding:  # the kind and the headline of what walking found
                return Fail(elsewhere.kind, f"target {self.reached + 1} of "
                            f"{len(self.targets)} is out of the {self.side} hand's reach, "
                            f"walking or not: {elsewhere.reason}",
                            causes=(f"standing: {_reason(first)}",
                                    f"walking: {elsewhere.reason}"))
        # asked to walk, a robot whose base is fixed says so first
        fixed = self.params["use_base"] and ctx.body.base is None
        if plan is None:
            if not colliding:
                out = Fail(_kind(first), f"target {self.reached + 1} of {len(self.targets)} "
                           f"is out of the {self.side} hand's reach: {_reason(first)}")
                return cannot_walk(ctx.body.name, out) if fixed else out
            plan = ctx.skills.planner.plan(ctx.state, group, colliding,  # names the pair
                                           time_budget=self.params["time_budget"])
        if not plan.ok:
            out = Fail(plan.status.kind, f"no collision-free path to target "
                       f"{self.reached + 1}: {plan.reason}")
            return cannot_walk(ctx.body.name, out) if fixed else out
        trajectory = timed(ctx, plan)
        if isinstance(trajectory, Fail):
            return trajectory
        self.follower = Follower(ctx, self, [trajectory])
        return None

    def _straight(self, ctx: TaskContext, group: str, goal: PoseTarget,
                  T_world_goal: Pose, ignore: list[Ignore] | None = None
                  ) -> TimedTrajectory | None:
        """A short move (a lift) as a straight line of the hand, when it is clear: the hand
        pose interpolated in steps of :data:`STRAIGHT_STEP`, each solved from the one
        before, the whole checked (less ``ignore``: what a lift takes the object off); None
        when the move is longer than :data:`STRAIGHT_UP_TO` or the line cannot be followed.
        """
        T_hand = ctx.state.frames[f"hand.{self.side}"]
        T_goal = goal.T_world_target
        length = float(np.linalg.norm(T_goal.translation - T_hand.translation))
        if length > STRAIGHT_UP_TO or length < 1e-6:
            return None
        idx = ctx.body.group_indices(group)
        arm_only = group == ctx.body.hands[self.side].arm
        steps = max(2, int(np.ceil(length / STRAIGHT_STEP)))
        q = np.array(ctx.state.q, dtype=float)
        path = [q[idx].copy()]
        for k in range(1, steps + 1):
            xyz = T_hand.translation + (T_goal.translation - T_hand.translation) * k / steps
            last = k == steps
            target = PoseTarget(Pose(T_goal.rotation if last else T_hand.rotation, xyz),
                                position_tolerance=goal.position_tolerance if last else 0.003,
                                angle_tolerance=0.05, free_axis=goal.free_axis)
            res = ctx.skills.kinematics.solve(self.side, target, q, use_torso=not arm_only,
                                              max_restarts=0)
            if not res.ok or float(np.max(np.abs(np.asarray(res.q)[idx] - q[idx]))) > 0.3:
                return None  # lost the line (a jump of the arm is not a straight move)
            q = np.asarray(res.q, dtype=float)
            path.append(q[idx].copy())
        move = timed_path(ctx, group, np.asarray(path), state=ctx.state, ignore=ignore or [])
        return None if isinstance(move, Fail) else move

    def _standing_solutions(self, ctx: TaskContext, goals: list[PoseTarget], group: str,
                            T_world_goal: Pose, checker: ConfigurationChecker
                            ) -> tuple[list[np.ndarray], Fail]:
        """Collision-free configurations, standing somewhere else, that reach the goal.

        Places to stand are tried around the goal, facing it
        (:func:`~taskmatrix.tasks.motion.stand_spots`); at each, inverse kinematics of the
        arm (and torso), and when that has the robot against itself only, other postures
        there (:meth:`_solutions`); then whole-body inverse kinematics from here.
        Up to :data:`IK_STARTS` solutions; else why none was found: a collision (kind
        ``collision``) when some place reached the goal only in collision (the held object's
        own collision first, the pair met most often else: what is at the goal, not what the
        robot bumped into somewhere), the first inverse kinematics failure (its kind) when
        none reached it.
        """
        assert ctx.body.base is not None
        base_idx = ctx.body.group_indices(ctx.body.base)
        found: list[np.ndarray] = []
        unreached: Fail | None = None
        held = self._names()[0]
        hits: dict[tuple[str, str], int] = {}  # pairs in collision, how often

        def contacts(q: np.ndarray) -> list[Contact] | None:
            """The contacts at ``q`` when it is in collision, None when it is free."""
            if checker.in_collision(q) and checker.exact_in_collision(q):
                return list(checker.report(q).contacts)
            return None

        def keep(q: np.ndarray, touching: list[Contact] | None) -> bool:
            if touching is not None:
                for c in touching:
                    hits[c.first, c.second] = hits.get((c.first, c.second), 0) + 1
                return False
            found.append(np.asarray(q))
            return len(found) >= IK_STARTS

        def why() -> Fail:
            if not hits:
                return unreached or Fail(FailureKind.UNREACHABLE, "")
            pairs = [p for p in hits if held in p] or list(hits)
            first, second = max(pairs, key=lambda p: hits[p])
            return Fail(FailureKind.COLLISION, f"in collision there: {first} ~ {second}")

        arm_only = group == ctx.body.hands[self.side].arm
        spots = stand_spots(ctx, T_world_goal.translation[:2], self.side)
        per_bearing = len(spots) // max(1, len(STAND_BEARINGS))
        for k, base in enumerate(spots):
            q0 = ctx.state.q.copy()
            q0[base_idx] = base
            for goal in goals[:3]:
                res = ctx.skills.kinematics.solve(self.side, goal, q0, max_restarts=3,
                                                  use_torso=not arm_only)
                if res.ok:
                    q = np.asarray(res.q)
                    touching = contacts(q)
                    if touching is not None and all(c.kind == "self" for c in touching):
                        # the robot against itself only (a torso bent over a low table
                        # swinging the other hand into a leg): another posture there
                        there = ctx.state.copy()
                        there.q = q0
                        other, _, _ = self._solutions(AtState(ctx, there), goal, group,
                                                      checker, wanted=1)
                        if other:  # found collision-free
                            q, touching = other[0], None
                    if keep(q, touching):
                        return found, why()
                    break
                unreached = unreached or Fail(res.status.kind, res.reason)
            if found and per_bearing and (k + 1) % per_bearing == 0:
                return found, why()  # the best bearing with a solution
        if found:
            return found, why()
        for seed in range(WHOLE_BODY_TRIES):
            res = ctx.skills.kinematics.solve(self.side, goals[seed % len(goals)], ctx.state.q,
                                              use_base=True, seed=seed, max_restarts=4)
            if not res.ok:
                unreached = unreached or Fail(res.status.kind, res.reason)
            elif keep(np.asarray(res.q), contacts(np.asarray(res.q))):
                break
        return found, why()

    def _walk_and_place(self, ctx: TaskContext, group: str, whole_body: list[np.ndarray],
                        checker: ConfigurationChecker) -> Outcome:
        """Walk to where the robot can place the object, then place it.

        The base walks alone, the arm as it is, to :data:`BACK_OFF` short of where the first
        whole-body solution stands (when the arm as it is is clear there); the last stretch
        and the arm are one whole-body plan to the solutions, a short one. Without a clear
        stopping point, the whole way is one whole-body plan.
        """
        assert ctx.body.base is not None
        base_idx = ctx.body.group_indices(ctx.body.base)
        budget = self.params["time_budget"]
        if self._driven(ctx) is not None and self.walks < DRIVEN_WALKS:
            # the arm hangs from joints another task turns as the base moves (a fixation
            # turning G1's waist): walk, the arm as it is; let them settle; plan from there
            unwalked: Fail | None = None
            for q_goal in whole_body:
                found = walk_to(ctx, [np.asarray(q_goal)[base_idx]], budget)
                if isinstance(found, Fail):
                    unwalked = unwalked or found
                    continue
                self.walks += 1
                self.preliminary = True
                self.follower = Follower(ctx, self, found[1])
                return None
            assert unwalked is not None  # whole_body is not empty
            return Fail(unwalked.kind, f"cannot walk to reach target {self.reached + 1}: "
                        f"{unwalked.reason}")
        walk: list[TimedTrajectory] = []
        state = ctx.state
        tucked: list[tuple[TimedTrajectory, Any]] | None = None  # the arm drawn in, from here
        x, y, yaw = np.asarray(whole_body[0])[base_idx]
        here = ctx.state.q[base_idx]
        if float(np.hypot(x - here[0], y - here[1])) > 2 * BACK_OFF:
            stop = np.array([x - BACK_OFF * np.cos(yaw), y - BACK_OFF * np.sin(yaw), yaw])
            tucked = self._tuck(ctx)
            for before in ([], tucked):
                start = before[-1][1] if before else ctx.state
                q_stop = start.q.copy()
                q_stop[base_idx] = stop
                if checker.in_collision(q_stop) and checker.exact_in_collision(q_stop):
                    continue
                found = walk_to(AtState(ctx, start), [stop], budget)
                if not isinstance(found, Fail):
                    _, steps, state = found
                    walk = [t for t, _ in before] + steps
                    break
        plan, trajectory = plan_timed(ctx, state, [ctx.body.base, group], whole_body,
                                      2 * budget)
        if plan.ok:
            if isinstance(trajectory, Fail):
                return trajectory
            self.follower = Follower(ctx, self, [*walk, trajectory])
            return None
        # else the base all the way, the arm as it is (then drawn in, when it would hit
        # something there), then the arm alone
        reason = ""
        for tuck in (False, True):
            if not tuck:
                before = []
            elif tucked is not None and state is ctx.state:  # drawn in already, no walk since
                before = tucked
            else:
                before = self._tuck(AtState(ctx, state))
            if tuck and not before:
                break
            start = before[-1][1] if before else state
            for q_goal in whole_body:
                found = walk_to(AtState(ctx, start), [np.asarray(q_goal)[base_idx]], budget)
                if isinstance(found, Fail):
                    reason = reason or found.reason
                    continue
                _, steps, there = found
                arm_plan = ctx.skills.planner.plan(there, group, q_goal, time_budget=budget)
                if not arm_plan.ok:
                    reason = reason or arm_plan.reason
                    continue
                arm_move = timed(ctx, arm_plan, state=there)
                if isinstance(arm_move, Fail):
                    continue
                self.follower = Follower(ctx, self, [*walk, *(t for t, _ in before), *steps,
                                                     arm_move])
                return None
        return Fail(plan.status.kind, f"cannot walk to reach target {self.reached + 1}: "
                    f"{plan.reason}" + (f"; walking first: {reason}" if reason else ""))

    def _tuck(self, ctx: TaskContext) -> list[tuple[TimedTrajectory, Any]]:
        """The held object drawn in toward the body and up by :data:`TUCK` (arm only), for
        a walk: the trajectory and the world after it, or nothing when it cannot be done.
        """
        assert ctx.body.base is not None
        yaw = float(ctx.state.q[ctx.body.group_indices(ctx.body.base)[2]])
        T_hand = ctx.state.frames[f"hand.{self.side}"]
        toward = -np.array([np.cos(yaw), np.sin(yaw), 0.0])
        xyz = T_hand.translation + TUCK * toward + np.array([0.0, 0.0, TUCK])
        arm = ctx.body.hands[self.side].arm
        res = ctx.skills.kinematics.solve(self.side, PoseTarget(Pose(T_hand.rotation, xyz),
                                          position_tolerance=0.05, angle_tolerance=0.3),
                                          ctx.state.q, use_torso=False, max_restarts=3)
        if not res.ok:
            return []
        plan = ctx.skills.planner.plan(ctx.state, arm, res.q,
                                       time_budget=self.params["time_budget"])
        if not plan.ok:
            return []
        trajectory = timed(ctx, plan)
        if isinstance(trajectory, Fail):
            return []
        after = ctx.state.copy()
        after.q[:] = res.q
        ctx.skills.kinematics.update(after)
        return [(trajectory, after)]

    @staticmethod
    def _hand_goals(T_world_goal: Pose, T_hand_frame: Pose, tol: float,
                    free_yaw: bool) -> list[PoseTarget]:
        """The hand poses that put the frame at its goal. With the yaw free, a frame at the
        hand turns about the vertical through the hand (a free axis); a frame farther off
        (a vacuum's nozzle, a metre from the hand) is turned about the vertical through
        itself, at :data:`YAWS`, so that it stays on its spot.
        """
        if not free_yaw or float(np.linalg.norm(T_hand_frame.translation)) <= NEAR_HAND:
            T_world_hand = T_world_goal @ T_hand_frame.inverse()
            free_axis = (T_world_hand.rotation.T @ np.array([0.0, 0.0, 1.0]) if free_yaw
                         else None)
            return [PoseTarget(T_world_hand, position_tolerance=tol, angle_tolerance=0.05,
                               free_axis=free_axis)]
        goals = []
        for yaw in YAWS:
            turned = Pose(rotation_about_z(yaw) @ T_world_goal.rotation,
                          T_world_goal.translation)
            goals.append(PoseTarget(turned @ T_hand_frame.inverse(), position_tolerance=tol,
                                    angle_tolerance=0.05))
        return goals

    def _solutions(self, ctx: TaskContext, goal: PoseTarget, group: str,
                   checker: ConfigurationChecker, wanted: int = IK_STARTS
                   ) -> tuple[list[np.ndarray], list[np.ndarray], Fail | None]:
        """Inverse kinematics from here, then from random configurations of the arm, until
        ``wanted`` collision-free solutions or :data:`IK_TRIES` attempts (the solver
        does not check collisions; the planner connects to whichever solution is clear);
        the clear solutions, the colliding ones, and the first failure of the inverse
        kinematics (None when none failed).
        """
        idx = ctx.body.group_indices(group)
        rng = np.random.default_rng(self.reached)
        clear: list[np.ndarray] = []
        colliding: list[np.ndarray] = []
        first: Fail | None = None
        arm_only = group == ctx.body.hands[self.side].arm
        for attempt in range(IK_TRIES):
            if len(clear) >= wanted or (attempt >= IK_STARTS and not clear
                                           and not colliding):
                break
            q_start = (ctx.body.drawn(ctx.state.q, idx, rng) if attempt
                       else np.array(ctx.state.q, dtype=float))
            # the arm alone first (a torso that moves moves the other arm too), then with it
            res = ctx.skills.kinematics.solve(self.side, goal, q_start,
                                              use_torso=not arm_only and attempt % 2 == 1)
            if not res.ok:
                first = first or Fail(res.status.kind, res.reason)
                continue
            q = np.asarray(res.q)
            if any(float(np.max(np.abs(q - other))) <= 1e-6 for other in clear + colliding):
                continue
            if checker.in_collision(q) and checker.exact_in_collision(q):
                colliding.append(q)
            else:
                clear.append(q)
        return clear, colliding, first

    def on_step(self, ctx: TaskContext) -> Outcome:
        """Follow; check the frame is within its tolerance of the target (correct it, at
        most :data:`CORRECTIONS` times, when it is not: another task moved the body it hangs
        from meanwhile, e.g. a fixation turning G1's waist); fail when it still is not, never
        report a target reached that was not; then the next target.
        """
        name, _ = self._names()
        if ctx.state.holder(name) != self.side:  # it slipped, or was dropped (a physics backend)
            return Fail(FailureKind.LOST_OBJECT, f"{name} left the {self.side} hand while "
                        f"it was being positioned (target {self.reached + 1} of "
                        f"{len(self.targets)})")
        if self.pending is not None:
            if self._settling(ctx):
                return None
            action, self.pending = self.pending, None
            return action()
        done = self.follower.progress(ctx)
        if isinstance(done, Fail):
            return done
        if not done:
            return None
        ctx.skills.kinematics.update(ctx.state)
        if self.preliminary:
            self.preliminary = False
            return self._when_still(ctx, lambda: self._next(ctx))
        T_world_frame, _ = self._frame_pose(ctx)
        goal, tol = self.goal  # as it was when this target's motion was planned
        off = float(np.linalg.norm(T_world_frame.translation - goal.translation))
        if off > tol + OFF_TARGET:
            if self.corrections < CORRECTIONS:
                self.corrections += 1
                return self._when_still(ctx, lambda: self._next(ctx, goal=self.goal))
            return Fail(FailureKind.TIMEOUT, f"target {self.reached + 1} of "
                        f"{len(self.targets)}: the frame ended "
                        f"{100 * off:.1f} cm from it, its tolerance {100 * tol:.1f} cm, after "
                        f"{CORRECTIONS} corrections")
        self.reached += 1
        self.turn_from = T_world_frame.translation.copy()
        self.walks = 0
        if self.reached == len(self.targets):
            T_world_frame, _ = self._frame_pose(ctx)
            return Done({"targets": self.reached,
                         "frame_xyz": [round(float(v), 4) for v in T_world_frame.translation]})
        return self._when_still(ctx, lambda: self._next(ctx))


def _kind(failed: Fail | None) -> FailureKind:
    """The kind of an inverse-kinematics failure (``unreachable`` when none is known)."""
    return failed.kind if failed is not None else FailureKind.UNREACHABLE


def _reason(failed: Fail | None) -> str:
    """The reason of a failure, empty when there is none."""
    return failed.reason if failed is not None else ""
