"""Trajectory rescaling: TOPP-RA to the robot's velocity and acceleration limits.

The velocity limits come from the URDF (or the profile's ``velocity_limits``), the
acceleration limits from the profile (``acceleration_limits``, with a ``default``); both are
scaled by a speed factor, the profile's ``speed_factor`` unless the call gives one.
"""

from __future__ import annotations

import numpy as np
import toppra
import toppra.algorithm
import toppra.constraint

from taskmatrix.errors import PlanningError
from taskmatrix.robot.model import Group, Robot
from taskmatrix.skills.types import TimedTrajectory
from taskmatrix.world.angles import unwrap_path
from taskmatrix.world.pose import FloatArray

toppra.setup_logging("WARNING")

LIMIT_MARGIN = 0.995


def densify(waypoints: FloatArray, max_step: float) -> FloatArray:
    """The polyline through ``waypoints`` (N, k), cut into steps of at most ``max_step``."""
    out = [waypoints[0]]
    for a, b in zip(waypoints[:-1], waypoints[1:], strict=True):
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / max_step)))
        for i in range(1, n + 1):
            out.append(a + (b - a) * (i / n))
    return np.asarray(out)


STILL = 1e-4
"""Radians or metres: a path none of whose waypoints is farther than this from its last one
(on any joint) is no motion: a trajectory of zero duration at its last point. TOPP-RA cannot
condition a path that short (a physics backend's measured fingers 5e-5 rad off their open
posture, shaped to it)."""


class ToppraTiming:
    """Time-optimal parameterization of joint-space paths (TOPP-RA) for one robot."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot

    def limits(self, group: Group, speed_factor: float | None = None
               ) -> tuple[FloatArray, FloatArray]:
        """Velocity and acceleration limits of ``group``, shape (k,) each, scaled."""
        factor = self.robot.profile.speed_factor if speed_factor is None else speed_factor
        if not 0.0 < factor <= 1.0:
            raise PlanningError(f"speed factor must be in (0, 1], got {factor}")
        vel = np.asarray(self.robot.model.velocityLimit)[group.v_indices] * factor
        acc = self.robot.acceleration_limits[group.v_indices] * factor
        return vel, acc

    def rescale(
        self,
        group: Group | str,
        path: FloatArray,
        *,
        speed_factor: float | None = None,
        dt: float = 0.01,
        grid_points: int | None = None,
        max_step: float = 0.1,
    ) -> TimedTrajectory:
        """A timed trajectory through the waypoints of ``path`` (shape (N, k)).

        The path is interpolated by a cubic spline through the waypoints parameterized by
        cumulative joint-space distance, then parameterized by TOPP-RA, and sampled every
        ``dt`` seconds. A path of one point (or of identical points) gives a trajectory of
        zero duration; so does one within :data:`STILL` of its last point (at that point).
        Segments are first cut into steps of at most ``max_step`` (radians or metres), so
        that the spline keeps close to the straight segments that a planner checked; the
        returned trajectory should still be checked by the exact collision check, as every
        returned path is.
        """
        if isinstance(group, str):  # a group, or several joined by "+" (base+right_arm)
            group = (self.robot.combine(group, group.split("+")) if "+" in group
                     else self.robot.group(group))
        vel, acc = self.limits(group, speed_factor)
        waypoints = np.asarray(path, dtype=float)
        if waypoints.ndim != 2 or waypoints.shape[1] != group.size:
            raise PlanningError(
                f"a path for group '{group.name}' has shape (N, {group.size}); got "
                f"{waypoints.shape}")
        # a continuous joint's angle goes the shortest way round from waypoint to waypoint,
        # as the planner checked its edges; TOPP-RA then times the (unbounded) angle
        waypoints = unwrap_path(waypoints, self.robot.continuous[group.q_indices])
        # drop repeated waypoints: the spline needs strictly increasing path parameters
        keep = [0]
        for i in range(1, len(waypoints)):
            if np.linalg.norm(waypoints[i] - waypoints[keep[-1]]) > 1e-9:
                keep.append(i)
        waypoints = waypoints[keep]
        if len(waypoints) >= 2 and np.max(np.abs(waypoints - waypoints[-1])) < STILL:
            waypoints = waypoints[-1:]  # a measured start a hair off the goal: already there
        if len(waypoints) < 2:
            q = waypoints[:1]
            z = np.zeros_like(q)
            return TimedTrajectory(group.name, group.joints, np.zeros(1), q.copy(), z, z.copy())
        # Within the limits, not at them: the sampled trajectory stays under them.
        vel, acc = vel * LIMIT_MARGIN, acc * LIMIT_MARGIN
        lower = self.robot.lower[group.q_indices]
        upper = self.robot.upper[group.q_indices]
        # A spline through waypoints that lie on a joint limit bulges past it: halve the
        # step until it does not (a residual below 1e-4 is clipped).
        for _ in range(4):
            result = self._parameterize(group, densify(waypoints, max_step), vel, acc, dt,
                                        grid_points)
            over = max(float(np.max(lower - result.positions)),
                       float(np.max(result.positions - upper)))
            if over <= 1e-4:
                break
            max_step /= 2.0
        np.clip(result.positions, lower, upper, out=result.positions)
        return result

    def _parameterize(self, group: Group, waypoints: FloatArray, vel: FloatArray,
                      acc: FloatArray, dt: float, grid_points: int | None
                      ) -> TimedTrajectory:
        seg = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
        ss = np.concatenate([[0.0], np.cumsum(seg)])
        ss /= ss[-1]
        if len(waypoints) == 2:  # a straight line: a spline through two points is one
            mid = (waypoints[0] + waypoints[1]) / 2
            waypoints = np.vstack([waypoints[0], mid, waypoints[1]])
            ss = np.array([0.0, 0.5, 1.0])
        spline = toppra.SplineInterpolator(ss, waypoints)
        constraints = [
            toppra.constraint.JointVelocityConstraint(np.stack([-vel, vel], axis=1)),
            toppra.constraint.JointAccelerationConstraint(np.stack([-acc, acc], axis=1)),
        ]
        n_grid = grid_points or int(np.clip(4 * len(waypoints), 100, 400))
        instance = toppra.algorithm.TOPPRA(
            constraints, spline, gridpoints=np.linspace(0.0, 1.0, n_grid + 1),
            parametrizer="ParametrizeConstAccel",
        )
        trajectory = instance.compute_trajectory()
        if trajectory is None:
            raise PlanningError(
                f"TOPP-RA found no parameterization for group '{group.name}' (the path "
                "is infeasible under the limits)")
        # TOPP-RA enforces the limits at its grid points; between them the spline may go a
        # little over. Sample, then stretch time uniformly (velocity / c, acceleration / c^2)
        # so that every sample is within the limits.
        duration = float(trajectory.duration)
        fine = np.linspace(0.0, duration, max(2, int(np.ceil(duration / dt)) * 4 + 1))
        v_ratio = float(np.max(np.abs(np.asarray(trajectory(fine, 1))) / vel))
        a_ratio = float(np.max(np.abs(np.asarray(trajectory(fine, 2))) / acc))
        c = max(1.0, v_ratio, float(np.sqrt(a_ratio)))
        times = np.append(np.arange(0.0, duration * c, dt), duration * c)
        base = np.minimum(times / c, duration)
        return TimedTrajectory(
            group=group.name,
            joints=group.joints,
            times=times,
            positions=np.asarray(trajectory(base)),
            velocities=np.asarray(trajectory(base, 1)) / c,
            accelerations=np.asarray(trajectory(base, 2)) / c**2,
        )
