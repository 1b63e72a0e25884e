"""``reach(target, hand)``: a collision-free motion to where the hand can grasp (§IV-C 1)."""

from __future__ import annotations

import numpy as np

from taskmatrix.conditions.grasping import Grasping
from taskmatrix.errors import GraspError, SceneError
from taskmatrix.failures import FailureKind
from taskmatrix.skills.grasp_types import GraspCandidate, NoGraspError, why_no_grasp
from taskmatrix.skills.types import PoseTarget, TimedTrajectory
from taskmatrix.tasks.approach import Approach, find_approach
from taskmatrix.tasks.base import (
    Done,
    Fail,
    Outcome,
    Parameter,
    TaskContext,
    TaskProgram,
    cannot_walk,
    gather,
)
from taskmatrix.tasks.motion import (
    AtState,
    Follower,
    plan_timed,
    stand_spots,
    timed,
    timed_path,
    walk_to,
)
from taskmatrix.world.pose import Pose
from taskmatrix.world.state import WorldState

HANDS = ("left", "right", "auto")


MOVED = 0.01
"""Metres an object may move while the hand reaches for it before the reach is planned
again from where the hand is (:data:`REPLANS` times at most)."""
REPLANS = 2
NEARER_TRIES = 3
"""Places to stand near a far object that a reach walks to and tries, at most."""
NEARER_DISTANCES = (0.5, 0.8, 1.1)
"""Metres from a far object of the places to stand a reach walks to (from there it reaches
standing, or with a step more)."""


def shaped(ctx: TaskContext, state: WorldState, candidate: GraspCandidate) -> WorldState:
    """``state`` with the candidate's hand's fingers as its configuration has them (a grasp
    skill may shape a hand before it comes in: for a part lying on a surface); ``state``
    itself when they are so already.
    """
    idx = ctx.body.group_indices(ctx.body.hands[candidate.side].fingers)
    if candidate.q is None or np.allclose(state.q[idx], np.asarray(candidate.q)[idx],
                                          atol=1e-9):
        return state
    out = state.copy()
    out.q[idx] = np.asarray(candidate.q)[idx]
    return out


def beyond_grasp(failures: list[Fail]) -> FailureKind:
    """The kind of a failure made of several tries: that of the first try that got beyond
    the grasp skill (its kind is not ``no-grasp``), in the order tried; ``no-grasp`` when
    none did.
    """
    return failures[decisive(failures)].kind if failures else FailureKind.NO_GRASP


def decisive(failures: list[Fail]) -> int:
    """Which of several tries decides a reach's failure (its headline and its kind): the
    first that got beyond the grasp skill (its kind is not ``no-grasp``), else the first.
    """
    for n, failed in enumerate(failures):
        if failed.kind is not FailureKind.NO_GRASP:
            return n
    return 0


def gather_tries(summary: str, tried: list[tuple[str, Fail]]) -> Fail:
    """The failure of a reach of several tries ``(label, failure)``: the decisive try's
    reason under ``summary`` (:func:`decisive`), every try's details in the causes.
    """
    return gather(summary, tried, decisive([f for _, f in tried]))


class Reach(TaskProgram):
    """Drive the robot from where it is to a configuration from which ``hand`` can grasp
    ``target`` (an object), or to a pose (``{xyz: [...], rpy: [...]}``) of the hand.

    The grasp skill proposes hand poses (with ``hand: auto``, for both hands), best first.
    Each is tried in turn until one can be planned:

    - the grasp skill's closing, simulated there, must hold the object (so that ``grasp``
      will succeed where the reach ends);
    - a straight approach must be clear (:func:`~taskmatrix.tasks.approach.find_approach`):
      the hand moves straight in from the pre-grasp, the object left out of the collision
      check for those last centimetres only;
    - with ``use_base``, when no candidate can be reached from where the robot stands, the
      base walks first (one walk, planned to all the approaches' base poses at once), the
      arms as they are; where the arms as they are would hit something (a place to stand
      close to a table), the base and the reaching arm move at once, straight to the
      pre-grasp, as a person raises the arm while stepping in; when the grasp skill finds
      no candidate that far, the robot walks to a place facing the object and reaches
      from there; a robot whose base is fixed (an arm on a table) reaches from where it
      stands, and its failure says first that it cannot walk;
    - the planner finds a collision-free path of the arm and torso to the pre-grasp, the
      object in the check;
    - an object that moves while the hand reaches for it (knocked, rolling) is reached for
      again from where the hand is, twice at most; then the reach fails;
    - every timed trajectory is checked for collision again, sample by sample
      (:func:`~taskmatrix.tasks.motion.timed_path`).

    A failure's reason is a headline: the decisive try's reason (the first of the tries,
    standing, walking, walking nearer, candidate by candidate, that got beyond the grasp
    skill, else the first); its causes say, candidate by candidate, why each was given up,
    each once (:func:`~taskmatrix.tasks.base.gather`); when the grasp skill has no valid
    candidate, what stood in the way of the poses it tried, by cause (no free approach,
    naming what the hand or arm touches; out of reach; not held there). Its kind is that of
    the first of those failures that got beyond the grasp skill (a path in collision, a goal
    out of reach, a planner out of time), ``no-grasp`` when every way tried ended with no
    grasp to go to (no candidate, no valid one, a shape no hand can take where it rests, a
    closing that would not hold, no straight approach); an object that keeps moving away is
    ``lost-object``. Returns at once when ``grasping(target)`` holds. Covers the MTM-1 reach
    cases A, B and D (a fixed, a varying or a small object); not C (search and select) nor E
    (an indefinite location).
    """

    task_name = "reach"
    plans = True
    parameters = {
        "target": Parameter((str, dict), required=True,
                            help="an object name, or a hand pose {xyz, rpy}"),
        "hand": Parameter((str,), default="auto", choices=HANDS, help="left, right or auto"),
        "use_base": Parameter((bool,), default=False,
                              help="walk first to where the hand can grasp"),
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
        chosen) and their fingers (shaped for a grasp on the way in), the base with
        ``use_base``.
        """
        out: set[str] = set()
        for side in self._sides(ctx):
            out |= ctx.body.resources_of(ctx.body.hands[side].arm_torso)
            out |= ctx.body.resources_of(ctx.body.hands[side].fingers)
        if self.params["use_base"] and ctx.body.base:
            out.add("base")
        return frozenset(out)

    def on_start(self, ctx: TaskContext) -> Outcome:
        """Choose the grasp, plan the reach."""
        self.replans = 0
        return self._plan(ctx)

    def _plan(self, ctx: TaskContext) -> Outcome:
        target = self.params["target"]
        if isinstance(target, str) and Grasping(target).evaluate(ctx.state, ctx.body):
            return Done({"already": "grasping"})
        if isinstance(target, str):
            self.planned_at = ctx.state.pose(target).translation.copy()
        ctx.planning_started(self)
        if isinstance(target, dict):
            return self._reach_pose(ctx, target)
        use_base = bool(self.params["use_base"]) and ctx.body.base is not None
        self.prefix: list[TimedTrajectory] = []
        standing = self._try(ctx, target, False)
        if standing is not None and self.params["use_base"] and ctx.body.base is None:
            return cannot_walk(ctx.body.name, standing)  # a fixed base: say what it lacks
        if standing is None or not use_base:
            return standing
        walking = self._try(ctx, target, True)
        if walking is None:
            return None
        nearer = self._walk_nearer(ctx, target)
        if nearer is None:
            return None
        return gather_tries("", [("standing", standing), ("walking", walking),
                                 ("walking nearer", nearer)])

    def _walk_nearer(self, ctx: TaskContext, target: str) -> Fail | None:
        """Walk to a place facing the object (the arms as they are), then reach standing
        there: for an object far away, where the grasp skill's whole-body candidates give
        out. The first :data:`NEARER_TRIES` places the base can walk to are tried.
        """
        assert ctx.body.base is not None
        lo, hi = ctx.state.scene.object(target).aabb(ctx.state.pose(target))
        spot = (np.asarray(lo[:2]) + np.asarray(hi[:2])) / 2
        sides = ([self.params["hand"]] if self.params["hand"] != "auto"
                 else sorted(ctx.body.hands))
        checker = ctx.skills.collision.checker(ctx.state)
        base_idx = ctx.body.group_indices(ctx.body.base)
        tried = 0
        last = Fail(FailureKind.UNREACHABLE, "no place to stand near it")
        for side in sides:
            for base in stand_spots(ctx, spot, side, NEARER_DISTANCES):
                q = ctx.state.q.copy()
                q[base_idx] = base
                if checker.in_collision(q) and checker.exact_in_collision(q):
                    last = Fail(FailureKind.COLLISION, f"every place to stand near {target} "
                                                       "is in collision") if not tried else last
                    continue
                found = walk_to(ctx, [base], self.params["time_budget"])
                tried += 1
                if isinstance(found, Fail):
                    last = found
                else:
                    _, walk, after = found
                    self.prefix = walk
                    there = AtState(ctx, after)
                    failed = self._try(there, target, False)
                    if failed is not None:  # a step more from there, the grasp skill's way
                        failed = self._try(there, target, True)
                    if failed is None:
                        return None
                    self.prefix = []
                    last = failed
                if tried >= NEARER_TRIES:
                    return last
        return last

    def _try(self, ctx: TaskContext, target: str, use_base: bool) -> Fail | None:
        """Plan a reach of ``target`` standing where the robot is, or walking."""
        try:
            tried = ctx.skills.grasping.candidates(
                ctx.state, target, None if self.params["hand"] == "auto" else self.params["hand"],
                use_base=use_base, include_invalid=True)
        except NoGraspError as exc:
            return Fail(exc.failure_kind, f"no reachable, collision-free grasp of {target}: {exc}")
        except (GraspError, SceneError) as exc:
            return Fail(exc.failure_kind, f"no grasp of {target}: {exc}")
        candidates = [c for c in tried if c.valid]
        if not candidates:
            return Fail(FailureKind.NO_GRASP, f"no reachable, collision-free grasp of {target}: "
                        f"{why_no_grasp(tried)}")
        return self._plan_candidates(ctx, candidates, use_base)

    def _plan_candidates(self, ctx: TaskContext, candidates: list[GraspCandidate],
                         use_base: bool) -> Fail | None:
        """The first candidate, best first, with a clear straight approach and a
        collision-free path to its pre-grasp (after a walk, with ``use_base``).
        """
        reasons: list[tuple[str, Fail]] = []  # why each candidate was given up
        options: list[tuple[int, GraspCandidate, Approach]] = []
        for n, cand in enumerate(candidates, start=1):
            group = ctx.body.hands[cand.side].arm_torso
            label = f"candidate {n} ({cand.side} hand)"
            loose = self._loose(ctx, cand, use_base)
            if loose is not None:
                reasons.append((label, Fail(loose.kind, f"closing the fingers there would "
                                            f"not hold {cand.object}: {loose.reason}")))
                continue
            approach = find_approach(ctx, shaped(ctx, ctx.state, cand), group, cand,
                                     use_base=use_base)
            if isinstance(approach, str):
                reasons.append((label, Fail(FailureKind.NO_GRASP,
                                            f"no straight approach: {approach}")))
                continue
            if use_base:
                options.append((n, cand, approach))
                continue
            failed = self._plan_arm(ctx, ctx.state, [], cand.side, approach)
            if failed is None:
                return None
            reasons.append((label, failed))
        if options and self._walk_then_plan(ctx, options, reasons) is None:
            return None
        return gather_tries(f"no collision-free path to a grasp of {self.params['target']}",
                            reasons)

    @staticmethod
    def _loose(ctx: TaskContext, cand: GraspCandidate, use_base: bool) -> Fail | None:
        """Why the grasp skill's closing, simulated at the candidate's configuration, would
        not hold the object (None when it would): the reach goes only where ``grasp``
        will succeed.
        """
        hand = ctx.body.hands[cand.side]
        moving = [*ctx.body.group_indices(hand.arm_torso), *ctx.body.group_indices(hand.fingers)]
        if use_base and ctx.body.base is not None:
            moving += list(ctx.body.group_indices(ctx.body.base))
        there = ctx.state.copy()
        there.q[moving] = np.asarray(cand.q)[moving]
        ctx.skills.kinematics.update(there)
        closure = ctx.skills.grasping.close(there, cand.side, cand.object)
        if closure.grasped:
            return None
        return Fail(closure.kind, closure.reason or "it does not hold")

    def _walk_then_plan(self, ctx: TaskContext, options: list[tuple[int, GraspCandidate,
                                                                     Approach]],
                        reasons: list[tuple[str, Fail]]) -> Fail | None:
        """With ``use_base``: one walk, planned to all the approaches' base poses at once (a
        goal set: the planner connects to whichever it can), then the arm; the approaches
        that stand where the walk ends are tried first, the others each with its own walk.
        Why each was given up is added to ``reasons``; a failure when none is left.
        """
        assert ctx.body.base is not None
        idx = ctx.body.group_indices(ctx.body.base)
        here = ctx.state.q[idx]
        bases = [np.asarray(a.q_pregrasp)[idx] for _, _, a in options]
        away = [b for b in bases if float(np.max(np.abs(b - here))) >= 1e-6]
        walks: list[tuple[np.ndarray, list[TimedTrajectory], WorldState]] = [
            (here, [], ctx.state)]
        unwalked: Fail | None = None  # why the walk to all of them failed
        if away:
            found = walk_to(ctx, away, self.params["time_budget"])
            if isinstance(found, Fail):
                unwalked = found
            else:
                walks.append(found)

        def walk_for(base: np.ndarray) -> tuple[list[TimedTrajectory], WorldState] | Fail:
            for reached, walk, after in walks:
                if np.allclose(base, reached, atol=1e-9):
                    return walk, after
            if unwalked is not None:
                return unwalked
            found = walk_to(ctx, [base], self.params["time_budget"])
            if isinstance(found, Fail):
                return found
            walks.append(found)
            return found[1], found[2]

        known = [reached for reached, _, _ in walks]
        order = sorted(range(len(options)), key=lambda k: not any(
            np.allclose(bases[k], r, atol=1e-9) for r in known))
        for k in order:
            n, cand, approach = options[k]
            label = f"candidate {n} ({cand.side} hand)"
            walked = walk_for(bases[k])
            if isinstance(walked, Fail):
                raising = self._walk_reaching(ctx, approach)
                if isinstance(raising, Fail):  # the walk's reason heads, both are details
                    reasons.append((label, Fail(walked.kind, walked.reason, causes=(
                        f"{walked.reason}; {raising.reason}",))))
                    continue
                walked = raising
            walk, after = walked
            failed = self._plan_arm(ctx, after, walk, cand.side, approach)
            if failed is None:
                return None
            reasons.append((label, failed))
        return Fail(beyond_grasp([f for _, f in reasons]), "no candidate left")

    def _walk_reaching(self, ctx: TaskContext, approach: Approach
                       ) -> tuple[list[TimedTrajectory], WorldState] | Fail:
        """The base and the arm and torso planned at once, from where they are to the
        approach's pre-grasp (the object in the check): the walk, and the world after it.
        """
        assert ctx.body.base is not None
        group = [ctx.body.base, approach.group]
        plan, trajectory = plan_timed(ctx, ctx.state, group, [approach.q_pregrasp],
                                      2 * self.params["time_budget"])
        if not plan.ok:
            return Fail(plan.status.kind, f"walking with the arm raised: {plan.reason}")
        if isinstance(trajectory, Fail):
            return Fail(trajectory.kind, f"walking with the arm raised: {trajectory.reason}")
        after = ctx.state.copy()
        idx = np.concatenate([ctx.body.group_indices(g) for g in group])
        after.q[idx] = np.asarray(approach.q_pregrasp)[idx]
        ctx.skills.kinematics.update(after)
        return [trajectory], after

    def _plan_arm(self, ctx: TaskContext, state: WorldState, walk: list[TimedTrajectory],
                  side: str, approach: Approach) -> Fail | None:
        """A collision-free path of the arm and torso from ``state`` to the pre-grasp, the
        object in the check (none when the walk brought them there), then the straight
        approach; None when all is planned.
        """
        idx = ctx.body.group_indices(approach.group)
        to_pregrasp: list[TimedTrajectory] = []
        if not np.allclose(state.q[idx], np.asarray(approach.q_pregrasp)[idx], atol=1e-9):
            plan = ctx.skills.planner.plan(state, approach.group, approach.q_pregrasp,
                                           time_budget=self.params["time_budget"])
            if not plan.ok:
                return Fail(plan.status.kind, plan.reason)
            timed_plan = timed(ctx, plan, state=state)
            if isinstance(timed_plan, Fail):
                return timed_plan
            to_pregrasp.append(timed_plan)
        # at the pre-grasp, the fingers shaped as the grasp skill's candidate has them
        fingers = ctx.body.hands[side].fingers
        f_idx = ctx.body.group_indices(fingers)
        at_pregrasp = state.copy()
        at_pregrasp.q[idx] = np.asarray(approach.q_pregrasp)[idx]
        if not np.allclose(state.q[f_idx], np.asarray(approach.q_grasp)[f_idx], atol=1e-9):
            shaping = timed_path(ctx, fingers, np.array([state.q[f_idx],
                                                         np.asarray(approach.q_grasp)[f_idx]]),
                                 state=at_pregrasp)
            if isinstance(shaping, Fail):
                return shaping
            to_pregrasp.append(shaping)
            at_pregrasp.q[f_idx] = np.asarray(approach.q_grasp)[f_idx]
        straight_in = timed_path(ctx, approach.group, approach.path, state=at_pregrasp,
                                 ignore=[approach.object])
        if isinstance(straight_in, Fail):
            return straight_in
        trajectories = [*self.prefix, *walk, *to_pregrasp, straight_in]
        self.side = side
        self.follower = Follower(ctx, self, trajectories)
        return None

    def _reach_pose(self, ctx: TaskContext, target: dict) -> Outcome:
        side = self.params["hand"]
        pose = Pose.from_xyz_rpy(target.get("xyz", (0, 0, 0)), target.get("rpy", (0, 0, 0)))
        use_base = bool(self.params["use_base"]) and ctx.body.base is not None
        res = ctx.skills.kinematics.solve(side, PoseTarget(pose), ctx.state.q,
                                          use_base=use_base)
        if not res.ok:
            return Fail(res.status.kind, f"the {side} hand cannot reach that pose: {res.reason}")
        walk: list[TimedTrajectory] = []
        state = ctx.state
        if use_base:
            assert ctx.body.base is not None
            base = np.asarray(res.q)[ctx.body.group_indices(ctx.body.base)]
            if float(np.max(np.abs(base - state.q[ctx.body.group_indices(ctx.body.base)]))) \
                    >= 1e-6:
                found = walk_to(ctx, [base], self.params["time_budget"])
                if isinstance(found, Fail):
                    return found
                _, walk, state = found
        group = ctx.body.hands[side].arm_torso
        plan = ctx.skills.planner.plan(state, group, res.q, time_budget=self.params["time_budget"])
        if not plan.ok:
            return Fail(plan.status.kind, plan.reason)
        trajectory = timed(ctx, plan, state=state)
        if isinstance(trajectory, Fail):
            return trajectory
        self.side = side
        self.follower = Follower(ctx, self, [*walk, trajectory])
        return None

    def on_step(self, ctx: TaskContext) -> Outcome:
        """Follow the path. An object that moved more than :data:`MOVED` since the reach
        was planned (knocked, rolling) is reached for again from here, at most
        :data:`REPLANS` times; then the reach fails: it never ends where the object was.
        """
        done = self.follower.progress(ctx)
        if isinstance(done, Fail):
            return done
        if not done:
            return None
        target = self.params["target"]
        if isinstance(target, str):
            moved = float(np.linalg.norm(ctx.state.pose(target).translation
                                         - self.planned_at))
            if moved > MOVED:
                if self.replans >= REPLANS:
                    return Fail(FailureKind.LOST_OBJECT, f"{target} moved {100 * moved:.1f} cm "
                                f"while the {self.side} hand reached for it, {REPLANS} times")
                self.replans += 1
                return self._plan(ctx)
        return Done({"hand": self.side})
