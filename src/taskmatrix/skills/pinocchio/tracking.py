"""Trajectory tracking: kinematic, and on rigid-body dynamics under PD or computed torque.

The paper claims that task programs work about the same whether the controller is PD or
computed-torque; :class:`DynamicTracking` lets that claim be tested. The dynamics are
Pinocchio's for the group alone, every other joint and the base held fixed
(``buildReducedModel``), integrated with ABA by semi-implicit Euler at ``dt`` seconds.

Controllers (gains from the profile's ``gains``: ``kp`` 1/s^2, ``kd`` 1/s, ``armature``):

- ``pd``: ``tau = M_d (kp e + kd de) + g(q)``: a PD law per joint with gravity compensation,
  its gains scaled per joint by the diagonal of the joint-space inertia at the start
  (``M_d``), as a joint servo is tuned to its own load; no model of the coupling between
  joints.
- ``computed-torque``: ``tau = M(q) (qdd_d + kp e + kd de) + C(q, dq) dq + g(q)`` through
  RNEA, the full model of the arm.

``armature`` (kg m^2, reflected rotor inertia) is added to every joint of the group, as the
geared joints of these robots have; it also keeps the light wrist links from making the
integration stiff.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from taskmatrix.errors import PlanningError
from taskmatrix.robot.model import Group, Robot
from taskmatrix.skills.types import TimedTrajectory, TrackingResult
from taskmatrix.world.pose import FloatArray

CONTROLLERS = ("kinematic", "pd", "computed-torque")
DEFAULT_GAINS = {"kp": 400.0, "kd": 40.0, "armature": 0.05}


class KinematicTracking:
    """The configuration follows the timed trajectory exactly."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot

    def track(self, trajectory: TimedTrajectory, q_start: FloatArray, *,
              dt: float = 0.01, frame: str | None = None) -> TrackingResult:
        """Configurations of the group along ``trajectory`` every ``dt`` seconds."""
        times = np.append(np.arange(0.0, trajectory.duration, dt), trajectory.duration)
        positions = np.array([trajectory.sample(t)[0] for t in times])
        return TrackingResult("kinematic", times, positions, 0.0, 0.0, 0.0)


class DynamicTracking:
    """Tracking on the group's rigid-body dynamics, base and other joints fixed."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        gains = dict(DEFAULT_GAINS)
        gains.update(robot.profile.gains)
        self.gains = gains

    def _group_model(self, group: Group, q_full: FloatArray) -> tuple[pin.Model, list[int]]:
        robot = self.robot
        keep = set(group.joints)
        if keep & {"base_x", "base_y", "base_yaw"}:
            raise PlanningError("dynamic tracking holds the base fixed: plan the base "
                                "separately, or track a group without it")
        lock = [j for j in range(1, robot.model.njoints)
                if str(robot.model.names[j]) not in keep]
        model = pin.buildReducedModel(robot.model, lock, q_full)
        # columns of the group in the reduced model's order
        order = [model.joints[model.getJointId(name)].idx_q for name in group.joints]
        model.armature[:] = self.gains["armature"]
        return model, order

    def track(
        self,
        trajectory: TimedTrajectory,
        q_start: FloatArray,
        *,
        controller: str = "computed-torque",
        dt: float = 1e-3,
        settle: float = 0.5,
        frame: str | None = None,
        record_dt: float = 0.01,
    ) -> TrackingResult:
        """Follow ``trajectory`` from the full configuration ``q_start`` (shape (nq,)).

        Runs for the trajectory's duration plus ``settle`` seconds holding the last point.
        With ``frame``, the final error is also measured at that frame, in metres.
        """
        if controller not in ("pd", "computed-torque"):
            raise PlanningError(f"unknown controller '{controller}'; known: "
                                f"{', '.join(CONTROLLERS)}")
        robot = self.robot
        group = robot.group(trajectory.group) if trajectory.group in robot.groups else None
        if group is None:
            group = robot.combine(trajectory.group, [])  # pragma: no cover - defensive
        q_full = np.array(q_start, dtype=float)
        q_full[group.q_indices] = trajectory.positions[0]
        model, order = self._group_model(group, q_full)
        data = model.createData()
        kp, kd = self.gains["kp"], self.gains["kd"]
        q = np.zeros(model.nq)
        q[order] = trajectory.positions[0]
        v = np.zeros(model.nv)
        inertia_diag = np.diag(pin.crba(model, data, q)).copy()
        steps = int(np.ceil((trajectory.duration + settle) / dt))
        record_every = max(1, int(round(record_dt / dt)))
        times, positions = [], []
        max_err = 0.0
        for k in range(steps + 1):
            t = k * dt
            qd_g, vd_g, ad_g = trajectory.sample(t)
            qd, vd, ad = np.zeros(model.nq), np.zeros(model.nv), np.zeros(model.nv)
            qd[order], vd[order], ad[order] = qd_g, vd_g, ad_g
            e, de = qd - q, vd - v
            max_err = max(max_err, float(np.max(np.abs(e))))
            if k % record_every == 0:
                times.append(t)
                positions.append(q[order].copy())
            if k == steps:
                break
            if controller == "pd":
                tau = inertia_diag * (kp * e + kd * de) + pin.computeGeneralizedGravity(
                    model, data, q)
            else:
                tau = pin.rnea(model, data, q, v, ad + kp * e + kd * de)
            a = pin.aba(model, data, q, v, tau)
            v = v + dt * a
            q = q + dt * v
        final = float(np.max(np.abs(trajectory.positions[-1] - q[order])))
        frame_err = 0.0
        if frame is not None:
            fid = robot.frame_id(frame)
            full_data = robot.model.createData()
            q_goal = q_full.copy()
            q_goal[group.q_indices] = trajectory.positions[-1]
            q_end = q_full.copy()
            q_end[group.q_indices] = q[order]
            pin.framesForwardKinematics(robot.model, full_data, q_goal)
            p_goal = full_data.oMf[fid].translation.copy()
            pin.framesForwardKinematics(robot.model, full_data, q_end)
            frame_err = float(np.linalg.norm(full_data.oMf[fid].translation - p_goal))
        return TrackingResult(controller, np.array(times), np.array(positions), max_err, final,
                              frame_err)
