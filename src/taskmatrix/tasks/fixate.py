"""``fixate(target)``: point the head's view at an object or a point, and keep it there."""

from __future__ import annotations

import numpy as np

from taskmatrix.failures import FailureKind
from taskmatrix.skills.interfaces import ConfigurationChecker
from taskmatrix.tasks.base import Done, Fail, Outcome, Parameter, TaskContext, TaskProgram
from taskmatrix.world.pose import FloatArray


def view_error(ctx: TaskContext, point: FloatArray) -> float:
    """Radians between the head's view axis and the direction to ``point``."""
    T = ctx.state.frames["head.view"]
    assert ctx.body.view_axis is not None  # checked when the task starts
    axis = T.rotation @ ctx.body.view_axis
    d = point - T.translation
    n = float(np.linalg.norm(d))
    if n < 1e-9:
        return 0.0
    return float(np.arccos(np.clip(axis @ d / n, -1.0, 1.0)))


def target_point(ctx: TaskContext, target: str | list) -> FloatArray:
    """The world point to look at: an object's bounding-box centre, a task frame of an
    object or an agent (``vacuum.nozzle``, ``visitor.head``), an agent's floor frame, or a
    point ``[x, y, z]``.
    """
    if isinstance(target, list):
        return np.asarray(target, dtype=float)
    name, _, frame = target.partition(".")
    if frame or name not in ctx.state.object_poses:
        return np.asarray(ctx.state.target_pose(target).translation)
    lo, hi = ctx.state.scene.object(name).aabb(ctx.state.pose(name))
    return (np.asarray(lo) + np.asarray(hi)) / 2


TURN_FROM = np.radians(60.0)
"""Radians: a target whose bearing is farther than this from the base's heading makes the
base turn toward it."""
TURN_UNTIL = np.radians(5.0)
"""Radians: once the base turns toward the target, it turns until the target's bearing is
within this of the base's heading (the head back near its middle)."""
LOCKED = np.radians(1.0)
"""Radians: a view error the head alone should close; beyond it, at a joint limit, the base
turns."""
RETURN_RATE = 2.0
"""1/s: how fast the head's redundant joints are drawn back to where they were when the
fixation started (in the null space of the gaze)."""
LOST = np.radians(10.0)
"""Radians: a view error this large with the head at a joint limit and no base to turn
(a fixed base, or ``turn_base: false``) is the target out of the head's reach
(``lost_after``)."""
NEAR = 0.6
"""Metres: objects farther than this from every robot frame the fixation moves (the head's
view, the hands when the head is a waist; with a turning base every frame and the base on
the floor) are left out of fixation's collision check: no link the head or a turn of the
base moves reaches them within a tick."""


class Fixate(TaskProgram):
    """Point the head's view axis at ``target`` every tick, turning the base when the head
    alone should not (paper §IV-C 5, Fig. 5); a moving target is tracked.

    Each tick, in this order:

    - the base (with ``turn_base``, on a robot with a mobile base) turns toward the target's
      bearing, within its velocity limit, while it is *turning*: it starts when the bearing
      is more than :data:`TURN_FROM` off the base's heading, or when the head is at a joint
      limit with the view more than :data:`LOCKED` off the target; it stops once the
      bearing is within :data:`TURN_UNTIL` of the heading;
    - the head moves by damped least-squares steps (three within the tick, for a tight
      lock) on the view frame's angular Jacobian, less its part about the view axis (a roll
      about it changes nothing seen), each within the head's velocity and joint limits, so
      it makes up for the base's turn in the same tick; a head with more joints than the
      gaze needs has them drawn back, in the gaze's null space, to where they were when the
      fixation started (:data:`RETURN_RATE`);
    - the new configuration is checked for collision (the collision skill, the world as it
      is, less what is farther than :data:`NEAR`): if it collides, the head's step alone is
      taken if it is clear, else the base's turn alone, else nothing (``blocked`` in the
      result). Fixation never moves into collision.

    A head whose joints carry a hand that holds something (G1's waist aims its view and
    carries its arms) does not move while the hand holds it: turning it would swing the
    held object (a vacuum's nozzle through the floor) under the task that moves it, and an
    object held there turns with the view, out of the head's reach. Fixation then claims
    neither head nor base, so that the task moving that arm may use them (``position`` then
    moves G1's waist with the arm), and only reports the view error; once the hand lets go
    and they are free it claims them and aims.

    Runs until terminated, or for ``duration`` seconds, or until the target leaves the world
    (debris taken in by a vacuum: then the result says ``gone``); the result gives the final
    view error in degrees. With ``lost_after``, it fails (``unreachable``) once the target
    has been out of the head's reach that many seconds on end: the head at a joint limit,
    the view more than :data:`LOST` off the target, and no base to turn (a fixed base, or
    ``turn_base: false``); a fixed-base robot with a person behind it cannot face them.
    """

    task_name = "fixate"
    parameters = {
        "target": Parameter((str, list), required=True,
                            help="an object or agent, a task frame of one (vacuum.nozzle, "
                                 "visitor.head), or [x, y, z]"),
        "duration": Parameter((float,), default=None, help="seconds; until terminated if absent"),
        "turn_base": Parameter((bool,), default=True, help="turn the base when needed"),
        "gain": Parameter((float,), default=20.0, help="1/s, how fast the error is closed"),
        "lost_after": Parameter((float,), default=None,
                                help="seconds the target may stay out of the head's reach "
                                     "(no base to turn) before the task fails; absent: never",
                                check=lambda t: None if t >= 0 else "is 0 or more"),
    }

    def check_world(self, ctx: TaskContext) -> str | None:
        """The robot needs a head (whatever its profile names to aim the view: a neck, G1's
        waist), the target must exist. A robot whose profile names none (the Panda: no
        camera in its URDF) has nothing to look with, and the task fails saying so.
        """
        if ctx.body.head is None or ctx.body.view_axis is None:
            return (f"{ctx.body.name} has nothing to look with: its profile names no head "
                    "(a view frame and the joints that aim it)")
        target = self.params["target"]
        if isinstance(target, str):
            name, _, frame = target.partition(".")
            if name in ctx.state.scene.agents and name not in ctx.state.object_poses:
                agent = ctx.state.scene.agents[name]
                if frame and frame not in agent.frames:
                    return (f"agent '{name}' has no frame '{frame}'; its frames: "
                            f"{', '.join(agent.frames) or 'none'}")
                return None
            if name not in ctx.state.object_poses or name in ctx.state.removed:
                return f"there is no object or agent '{name}' in the scene"
        elif len(target) != 3:
            return "a target point is [x, y, z]"
        return None

    def resources(self, ctx: TaskContext) -> frozenset[str]:
        """The head, and the base when it may turn; nothing while the head carries what a
        hand holds (:meth:`_carries`): then the task moving that hand may use them.
        """
        self.aiming = not self._carries(ctx)
        return self._claims(ctx) if self.aiming else frozenset()

    def _claims(self, ctx: TaskContext) -> frozenset[str]:
        out = {"head"}
        if self.params["turn_base"] and ctx.body.base:
            out.add("base")
        return frozenset(out)

    def _carries(self, ctx: TaskContext) -> bool:
        """Whether the head's joints carry a hand that holds an object (G1's waist aims its
        view and carries its arms): turning them would swing what the hand holds (a vacuum's
        nozzle, a metre off, through the floor), and could not bring an object held there
        into view (the view and the object turn together).
        """
        moved = self._moved_frames(ctx)
        return any(f"hand.{side}" in moved for side in ctx.state.attachments)

    def _moved_frames(self, ctx: TaskContext) -> list[str]:
        """The robot's frames the head moves (the view; the hands too, when the head is a
        waist): what the head's motion can bring near an object, or swing. Found once, by
        the head's Jacobian of each frame.
        """
        if not hasattr(self, "moved_frames"):
            assert ctx.body.head is not None  # checked by check_world
            self.moved_frames = [name for name in ctx.state.frames
                                 if float(np.max(np.abs(ctx.skills.kinematics.jacobian(
                                     ctx.state.q, name, ctx.body.head)))) > 1e-9]
        return self.moved_frames

    def on_start(self, ctx: TaskContext) -> Outcome:
        """Nothing to plan: fixation is reactive."""
        assert ctx.body.head is not None  # checked by check_world
        self.head = ctx.body.group_indices(ctx.body.head)
        self.home = ctx.state.q[self.head].copy()
        self.elapsed = 0.0
        self.turning = False
        self.at_limit = False  # the head at a joint limit after the last look
        self.error = 0.0  # radians, the view error after the last look
        self.blocked = False  # a step was not taken: it would have collided
        self.lost = 0.0  # seconds on end the target has been out of the head's reach
        self._checkers: dict[bool, tuple[tuple, ConfigurationChecker]] = {}
        self._moved_frames(ctx)  # found when the resources were claimed
        return self._look(ctx)

    def on_step(self, ctx: TaskContext) -> Outcome:
        """One step of gaze control."""
        self.elapsed += ctx.dt
        outcome = self._look(ctx)
        if outcome is None and self.params["duration"] is not None \
                and self.elapsed >= self.params["duration"] - 1e-9:
            return Done({"error_deg": round(float(np.degrees(self.error)), 3),
                         "blocked": self.blocked})
        return outcome

    # -- one tick ---------------------------------------------------------------------------
    def _look(self, ctx: TaskContext) -> Outcome:
        target = self.params["target"]
        if isinstance(target, str) and target.partition(".")[0] in ctx.state.removed:
            return Done({"error_deg": round(float(np.degrees(self.error)), 3),
                         "blocked": self.blocked, "gone": target})
        point = target_point(ctx, target)
        if not self.aiming:  # the head carries what a hand holds
            if self._carries(ctx) or ctx.claim(self, self._claims(ctx)) is not None:
                self.error = view_error(ctx, point)
                return None
            self.aiming = True  # let go of, and the head free: aim from here
            self.home = ctx.state.q[self.head].copy()
        q0 = ctx.state.q.copy()
        turn = self._base_turn(ctx, q0, point)
        q_turned = q0.copy()
        if turn:
            q_turned[self._yaw(ctx)] += turn
        head, at_limit = self._head_step(ctx, q_turned, point)
        tries = [(turn, head, at_limit)]
        if turn:
            alone, alone_limit = self._head_step(ctx, q0, point)
            tries += [(0.0, alone, alone_limit), (turn, q0[self.head], False)]
        q, limit, taken = q0, False, -1
        for k, (turn_k, head_k, limit_k) in enumerate(tries):
            q_k = q0.copy()
            if turn_k:
                q_k[self._yaw(ctx)] += turn_k
            q_k[self.head] = head_k
            if not self._collides(ctx, q_k, turning=bool(turn_k)):
                q, limit, taken = q_k, limit_k, k
                break
        self.blocked = self.blocked or taken != 0
        assert ctx.body.head is not None  # checked by check_world
        if taken >= 0:
            ctx.backend.stream(self.name, ctx.body.head, q[self.head])
        if taken >= 0 and tries[taken][0]:
            assert ctx.body.base is not None
            base = ctx.body.group_indices(ctx.body.base)
            ctx.backend.stream(self.name, ctx.body.base, q[base])
        ctx.skills.kinematics.update(ctx.state)
        self.at_limit = limit
        self.error = view_error(ctx, point)
        return self._out_of_reach(ctx)

    def _out_of_reach(self, ctx: TaskContext) -> Outcome:
        """The failure once the target has been out of the head's reach ``lost_after``
        seconds on end (see the class docstring), else None.
        """
        after = self.params["lost_after"]
        turns = self.params["turn_base"] and ctx.body.base is not None
        if after is None or turns or not (self.at_limit and self.error > LOST):
            self.lost = 0.0
            return None
        self.lost += ctx.dt
        if self.lost < after - 1e-9:
            return None
        cannot = ("cannot turn to it (a fixed base)" if ctx.body.base is None
                  else "does not turn its base (turn_base: false)")
        return Fail(FailureKind.UNREACHABLE,
                    f"{self.params['target']} is {np.degrees(self.error):.0f} deg off the view "
                    f"for {self.lost:.1f} s, the head '{ctx.body.head}' at a joint limit; "
                    f"{ctx.body.name} {cannot}")

    def _yaw(self, ctx: TaskContext) -> int:
        assert ctx.body.base is not None
        return int(ctx.body.group_indices(ctx.body.base)[2])

    def _base_turn(self, ctx: TaskContext, q: FloatArray, point: FloatArray) -> float:
        """This tick's turn of the base, radians (see the class docstring)."""
        body = ctx.body
        if not self.params["turn_base"] or body.base is None:
            return 0.0
        x, y, yaw = q[body.group_indices(body.base)]
        bearing = float(np.arctan2(point[1] - y, point[0] - x) - yaw)
        bearing = float(np.arctan2(np.sin(bearing), np.cos(bearing)))
        if not self.turning and (abs(bearing) > TURN_FROM
                                 or (self.at_limit and self.error > LOCKED)):
            self.turning = True
        if self.turning and abs(bearing) <= TURN_UNTIL:
            self.turning = False
        if not self.turning:
            return 0.0
        rate = body.velocity_limits[self._yaw(ctx)] if body.velocity_limits is not None \
            else 1.0
        return float(np.clip(bearing, -rate * ctx.dt, rate * ctx.dt))

    def _head_step(self, ctx: TaskContext, q_start: FloatArray, point: FloatArray
                   ) -> tuple[FloatArray, bool]:
        """The head's values after this tick's gaze steps from ``q_start``, and whether a
        joint limit stopped one of them.
        """
        body = ctx.body
        head = self.head
        q = q_start.copy()
        kin = ctx.skills.kinematics
        fraction = float(np.clip(self.params["gain"] * ctx.dt, 0.0, 1.0))
        vmax = body.velocity_limits[head] if body.velocity_limits is not None else None
        lower = body.lower[head] if body.lower is not None else None
        upper = body.upper[head] if body.upper is not None else None
        at_limit = False
        assert body.view_axis is not None  # a head (checked by check_world)
        for _ in range(3):  # a few iterations within the tick, for a tight lock
            T = kin.frame_pose(q, "head.view")
            axis = T.rotation @ body.view_axis
            d = point - T.translation
            d = d / max(float(np.linalg.norm(d)), 1e-9)
            e = np.cross(axis, d)
            across = np.eye(3) - np.outer(axis, axis)  # a roll about the view axis is free
            J = across @ kin.jacobian(q, "head.view", body.head)[3:]
            J_pinv = J.T @ np.linalg.inv(J @ J.T + 1e-4 * np.eye(3))
            back = (RETURN_RATE * ctx.dt / 3.0) * (self.home - q[head])
            dq = fraction * (J_pinv @ e) + (np.eye(len(head)) - J_pinv @ J) @ back
            if vmax is not None:
                dq = np.clip(dq, -vmax * ctx.dt, vmax * ctx.dt)
            wanted = q[head] + dq
            if lower is not None and upper is not None:
                clipped = np.clip(wanted, lower, upper)
                at_limit = at_limit or bool(np.any(np.abs(clipped - wanted) > 1e-12))
                wanted = clipped
            q[head] = wanted
        return q[head], at_limit

    # -- collision ----------------------------------------------------------------------------
    def _checker(self, ctx: TaskContext, turning: bool) -> ConfigurationChecker:
        """The collision skill's checker of the world as it is now, less the objects farther
        than :data:`NEAR` from what moves (every joint moves in it, so the robot's
        configuration does not matter); made again when what it holds changes. What moves:
        the frames the head carries, and, when the base turns (``turning``), every frame and
        the base. An object rolling past a hand, out of the head's way, does not remake it
        each tick while only the head moves; one rolling near what moves is moved in the
        checker kept (``move_objects``), which is made again only when that cannot be.
        """
        state = ctx.state
        turning_base = turning and ctx.body.base is not None
        points = [np.asarray(p.translation) for name, p in state.frames.items()
                  if turning_base or name in self.moved_frames]
        if turning_base:
            assert ctx.body.base is not None
            x, y, _ = state.q[ctx.body.group_indices(ctx.body.base)]
            points.append(np.array([x, y, state.scene.floor_height]))
        near: list[str] = []
        far: list[str] = []
        for name in state.present_objects():
            if state.holder(name) is not None:
                continue
            lo, hi = state.scene.object(name).aabb(state.object_poses[name])
            gaps = [float(np.linalg.norm(np.maximum(0.0, np.maximum(lo - p, p - hi))))
                    for p in points]
            (near if not points or min(gaps) <= NEAR else far).append(name)
        key = (id(state.scene), tuple(sorted(state.removed)), tuple(far),
               tuple(sorted((s, a.object, a.T_hand_object.matrix().tobytes())
                            for s, a in state.attachments.items())),
               tuple((n, state.object_poses[n].matrix().tobytes()) for n in near))
        kept = self._checkers.get(turning)
        if kept is not None and kept[0] != key and kept[0][:4] == key[:4]:
            # the same objects, some of them moved: move them in the checker if it can
            was = dict(kept[0][4])
            moved = {n: state.object_poses[n] for n, pose in key[4] if was.get(n) != pose}
            if kept[1].move_objects(moved):
                kept = (key, kept[1])
                self._checkers[turning] = kept
        if kept is None or kept[0] != key:
            kept = (key, ctx.skills.collision.checker(state, ignore=far))
            self._checkers[turning] = kept  # one with the base turning, one without
        return kept[1]

    def _collides(self, ctx: TaskContext, q: FloatArray, turning: bool) -> bool:
        checker = self._checker(ctx, turning)
        return bool(checker.in_collision(q) and checker.exact_in_collision(q))
