"""``fixate(target)``: point the head's view at an object or a point, and keep it there."""

from __future__ import annotations

import numpy as np

from taskmatrix.tasks.base import Done, Outcome, Parameter, TaskContext, TaskProgram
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
    """The world point to look at: an object's bounding-box centre, its task frame
    (``vacuum.nozzle``), or a point ``[x, y, z]``.
    """
    if isinstance(target, list):
        return np.asarray(target, dtype=float)
    name, _, frame = target.partition(".")
    pose = ctx.state.pose(name)
    if frame:
        return np.asarray((pose @ ctx.state.scene.object(name).frame(frame)).translation)
    lo, hi = ctx.state.scene.object(name).aabb(pose)
    return (np.asarray(lo) + np.asarray(hi)) / 2


class Fixate(TaskProgram):
    """Point the head's view axis at ``target`` every tick, turning the base when the head
    alone cannot (paper §IV-C 5, Fig. 5); a moving target is tracked.

    Each tick the head moves by a damped least-squares step on the view frame's angular
    Jacobian, within the head's velocity limits; when the target lies beyond what the head
    can turn to, the base turns toward it too (with ``turn_base``). Runs until terminated,
    or for ``duration`` seconds.
    """

    task_name = "fixate"
    parameters = {
        "target": Parameter((str, list), required=True,
                            help="an object, an object's task frame (vacuum.nozzle), or [x,y,z]"),
        "duration": Parameter((float,), default=None, help="seconds; until terminated if absent"),
        "turn_base": Parameter((bool,), default=True, help="turn the base when needed"),
        "gain": Parameter((float,), default=20.0, help="1/s, how fast the error is closed"),
    }

    def check_world(self, ctx: TaskContext) -> str | None:
        """The robot needs a head, the target must exist."""
        if ctx.body.head is None or ctx.body.view_axis is None:
            return f"{ctx.body.name} has no head to fixate with"
        target = self.params["target"]
        if isinstance(target, str):
            name = target.partition(".")[0]
            if name not in ctx.state.object_poses or name in ctx.state.removed:
                return f"there is no object '{name}' in the scene"
        elif len(target) != 3:
            return "a target point is [x, y, z]"
        return None

    def resources(self, ctx: TaskContext) -> frozenset[str]:
        """The head, and the base when it may turn."""
        out = {"head"}
        if self.params["turn_base"] and ctx.body.base:
            out.add("base")
        return frozenset(out)

    def on_start(self, ctx: TaskContext) -> Outcome:
        """Nothing to plan: fixation is reactive."""
        self.elapsed = 0.0
        return self._look(ctx)

    def on_step(self, ctx: TaskContext) -> Outcome:
        """One step of gaze control."""
        self.elapsed += ctx.dt
        outcome = self._look(ctx)
        if outcome is None and self.params["duration"] is not None \
                and self.elapsed >= self.params["duration"] - 1e-9:
            return Done({"error_deg": round(float(np.degrees(self.error)), 3)})
        return outcome

    def _look(self, ctx: TaskContext) -> Outcome:
        body = ctx.body
        head = body.group_indices(body.head or "")
        point = target_point(ctx, self.params["target"])
        q = ctx.state.q
        kin = ctx.skills.kinematics
        gain = self.params["gain"]
        vmax = body.velocity_limits[head] if body.velocity_limits is not None else None
        lower = body.lower[head] if body.lower is not None else None
        upper = body.upper[head] if body.upper is not None else None
        at_limit = False
        for _ in range(3):  # a few iterations within the tick, for a tight lock
            T = kin.frame_pose(q, "head.view")
            axis = T.rotation @ body.view_axis
            d = point - T.translation
            d = d / max(float(np.linalg.norm(d)), 1e-9)
            e = np.cross(axis, d)
            J = kin.jacobian(q, "head.view", body.head)[3:]
            dq = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(3), e)
            step = np.clip(gain * ctx.dt, 0.0, 1.0) * dq
            if vmax is not None:
                step = np.clip(step, -vmax * ctx.dt, vmax * ctx.dt)
            wanted = q[head] + step
            if lower is not None and upper is not None:
                clipped = np.clip(wanted, lower, upper)
                at_limit = at_limit or bool(np.any(np.abs(clipped - wanted) > 1e-12))
                wanted = clipped
            q[head] = wanted
        kin.update(ctx.state)
        self.error = view_error(ctx, point)
        if (self.params["turn_base"] and body.base is not None and at_limit
                and self.error > np.radians(1.0)):
            # the head alone cannot: the base turns toward the target's bearing
            base = body.group_indices(body.base)
            bearing = np.arctan2(point[1] - q[base[1]], point[0] - q[base[0]])
            turn = float(np.arctan2(np.sin(bearing - q[base[2]]), np.cos(bearing - q[base[2]])))
            limit = (body.velocity_limits[base[2]] if body.velocity_limits is not None
                     else 1.0) * ctx.dt
            q[base[2]] += float(np.clip(turn, -limit, limit))
            kin.update(ctx.state)
            self.error = view_error(ctx, point)
        return None
