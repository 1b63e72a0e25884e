"""Forward and inverse kinematics on Pinocchio: the default :class:`Kinematics` skill.

Forward kinematics and Jacobians are Pinocchio's (``forwardKinematics`` +
``updateFramePlacement``, ``computeFrameJacobian`` in ``LOCAL_WORLD_ALIGNED``: linear
velocity of the frame's origin, then angular velocity, both in world axes).

Inverse kinematics moves one hand's grasp frame to a :class:`PoseTarget`:

- **Chain.** The hand's arm group, plus the torso group (``use_torso``, when the robot has
  one), plus the planar ``base`` group (``use_base``, when the robot has one: whole-body
  reach). Every other joint stays exactly at ``q_start``.
- **Error, in the target frame.** Position: ``R_world_target.T @ (p_frame - p_target)``.
  Orientation: ``log3(R_target_frame)``, the rotational part of ``log6(T_target_frame)``.
  Position and orientation are kept apart (rather than ``log6``'s coupled linear part) so
  that a box or ball tolerance applies to the frame's origin exactly. With a ``free_axis``
  ``a`` (unit, target frame) the orientation error is the *swing* that tilts the frame's
  axis onto the target's: ``R_target_frame = swing @ twist`` with the twist about ``a``
  discarded. Its angle is the angle between the two axes, the geodesic distance from the
  frame's orientation to the set of allowed ones; its vector is perpendicular to ``a``.
- **Tolerance region.** ``position_tolerance`` is a ball radius or a (3,) box of half-widths
  in the target frame, ``angle_tolerance`` a cone of angles. The iterations aim at the region
  shrunk by :attr:`PinocchioKinematics.aim` (so an answer does not sit on the boundary);
  success is being inside the region itself.
- **Iterations.** Levenberg–Marquardt (damping = error energy + a bias, after Sugihara,
  2011) on the chain's columns of the frame Jacobian, with the error's exact derivative
  (``Jlog3`` for the orientation), a cap on the step and the joints clamped to their limits
  at every step. An attempt stops on success, after :attr:`max_iterations`, or when its error
  has stopped falling.
- **Restarts.** The first attempt starts from ``q_start``; the next ones from uniformly random
  chain configurations within the limits (the base stays where ``q_start`` has it), drawn from
  ``numpy.random.default_rng(seed)``: the same seed gives the same answer (``seed=None``
  means seed 0).
- **Reach.** Before iterating, a target farther from the chain's root than the chain's
  maximal length (the sum of the link lengths from the root joint to the grasp frame, read
  once from the kinematic tree, plus prismatic travel and the position tolerance) is
  reported as ``OUT_OF_REACH`` at once. With the base, the root may be anywhere over the
  base's x, y limits, at its fixed height.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from taskmatrix.errors import KinematicsError
from taskmatrix.robot.model import BASE_JOINT, Group, Hand, Robot
from taskmatrix.skills.types import IKResult, IKStatus, PoseTarget
from taskmatrix.world.pose import FloatArray, Pose, rotation_angle
from taskmatrix.world.state import WorldState

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class _Chain:
    """The joints one IK request moves, and what the reach check needs of them."""

    group: Group
    q_indices: np.ndarray  # shape (k,), int
    v_indices: np.ndarray  # shape (k,), int
    lower: FloatArray  # shape (k,)
    upper: FloatArray  # shape (k,)
    base_mask: np.ndarray  # shape (k,), bool: entries of the planar base
    root_joint: int  # first non-base chain joint on the path to the grasp frame (0: none)
    length: float  # metres: maximal distance from the root joint's origin to the grasp frame


@dataclass(frozen=True)
class _Goal:
    """A :class:`PoseTarget` checked and prepared for the iterations."""

    R_world_target: FloatArray  # shape (3, 3)
    p_world_target: FloatArray  # shape (3,)
    box: FloatArray | None  # shape (3,), metres: half-widths, or None for a ball
    radius: float  # metres (ball), or the box's half-diagonal
    angle_tolerance: float  # radians
    position_only: bool
    free_axis: FloatArray | None  # shape (3,), unit, target frame


def _projector_perpendicular(axis: FloatArray) -> FloatArray:
    """``I - a a^T``, shape (3, 3): the projection onto the plane perpendicular to ``axis``."""
    return np.eye(3) - np.outer(axis, axis)


def _swing(R_target_frame: FloatArray, axis: FloatArray) -> tuple[FloatArray, float, FloatArray]:
    """The swing part of a rotation about a free axis, and its derivative.

    Returns the swing's rotation vector (shape (3,), perpendicular to ``axis``), its angle in
    radians (the angle between ``axis`` and the frame's axis ``u = R_target_frame @ axis``) and
    the matrix, shape (3, 3), that maps an angular velocity of the frame in target axes to the
    rate of change of that vector. In the orthonormal basis ``n`` (swing axis), ``w = u x n``,
    ``u``: ``n`` gives ``n``, ``w`` gives ``(angle / sin angle) (axis x n)``, ``u`` (a twist
    about the frame's own axis) gives nothing.
    """
    u = R_target_frame @ axis
    cross = np.cross(axis, u)
    sine = float(np.linalg.norm(cross))
    cosine = float(axis @ u)
    angle = float(np.arctan2(sine, cosine))
    if sine < 1e-9:
        if cosine > 0.0:
            return np.zeros(3), 0.0, _projector_perpendicular(axis)
        # upside down: any axis perpendicular to ``axis`` is a shortest swing
        helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
        n = np.cross(axis, helper)
        n /= np.linalg.norm(n)
        return np.pi * n, np.pi, _projector_perpendicular(axis)
    n = cross / sine
    w = np.cross(u, n)
    derivative = np.outer(n, n) + (angle / sine) * np.outer(np.cross(axis, n), w)
    return angle * n, angle, derivative


def _shrink(error: FloatArray, bound: float) -> FloatArray:
    """The part of ``error`` (shape (3,)) outside a ball of radius ``bound``."""
    norm = float(np.linalg.norm(error))
    if norm <= bound:
        return np.zeros(3)
    return error * (1.0 - bound / norm)


class PinocchioKinematics:
    """Forward and inverse kinematics of one :class:`~taskmatrix.robot.model.Robot`.

    Frames are named as in the URDF, or by their role: ``hand.<side>`` (a hand's grasp frame)
    and ``head.view`` (the head's view frame). Groups are the robot's groups, or several of
    them joined by ``+`` (``base+torso+r_arm``).

    Args:
        robot: the robot.
        max_iterations: iterations of one attempt (the first, or a restart).
        rotation_weight: metres per radian: how an orientation error weighs against a
            position error in the least-squares problem.
        aim: the fraction of the tolerance region the iterations aim at (0 < aim <= 1).

    Not thread-safe: it keeps one Pinocchio ``Data``.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        max_iterations: int = 100,
        rotation_weight: float = 0.3,
        aim: float = 0.5,
    ) -> None:
        if max_iterations < 1:
            raise KinematicsError(f"max_iterations must be at least 1, not {max_iterations}")
        if not 0.0 < aim <= 1.0:
            raise KinematicsError(f"aim must be in (0, 1], not {aim}")
        self.robot = robot
        self.model: pin.Model = robot.model
        self.data: pin.Data = robot.model.createData()
        self.max_iterations = max_iterations
        self.rotation_weight = rotation_weight
        self.aim = aim
        self.damping_bias = 1e-4
        self.max_step = 0.4  # radians or metres per iteration, per joint
        self._chains: dict[tuple[str, bool, bool], _Chain] = {}
        self._groups: dict[str, Group] = {}

    # ---------------------------------------------------------------------------------------
    # inputs
    def _configuration(self, q: FloatArray, name: str = "q") -> FloatArray:
        arr = np.asarray(q, dtype=float)
        if arr.shape != (self.model.nq,):
            raise KinematicsError(
                f"{name} has shape {arr.shape}; robot '{self.robot.name}' needs "
                f"({self.model.nq},)")
        if not np.all(np.isfinite(arr)):
            raise KinematicsError(f"{name} has entries that are not finite numbers")
        return arr

    def _frame_id(self, frame: str) -> int:
        if frame.startswith("hand."):
            return self._hand(frame[len("hand."):]).grasp_frame_id
        if frame == "head.view":
            if self.robot.head is None:
                raise KinematicsError(f"robot '{self.robot.name}' has no head: no frame "
                                      "'head.view'")
            return self.robot.head.view_frame_id
        if not self.model.existFrame(frame):
            raise KinematicsError(f"robot '{self.robot.name}' has no frame '{frame}'")
        return int(self.model.getFrameId(frame))

    def _hand(self, side: str) -> Hand:
        if side not in self.robot.hands:
            raise KinematicsError(f"robot '{self.robot.name}' has no hand '{side}'; hands: "
                                  f"{', '.join(self.robot.hands) or 'none'}")
        return self.robot.hands[side]

    def _group(self, name: str) -> Group:
        if name in self._groups:
            return self._groups[name]
        parts = [p.strip() for p in name.split("+")]
        for part in parts:
            if part not in self.robot.groups:
                raise KinematicsError(
                    f"robot '{self.robot.name}' has no group '{part}'; known: "
                    f"{', '.join(sorted(self.robot.groups))}")
        group = self.robot.groups[name] if len(parts) == 1 else self.robot.combine(name, parts)
        self._groups[name] = group
        return group

    # ---------------------------------------------------------------------------------------
    # forward kinematics
    def _placement(self, q: FloatArray, frame_id: int) -> pin.SE3:
        pin.forwardKinematics(self.model, self.data, q)
        return pin.updateFramePlacement(self.model, self.data, frame_id)

    @staticmethod
    def _pose(placement: pin.SE3) -> Pose:
        return Pose(np.array(placement.rotation), np.array(placement.translation))

    def frame_pose(self, q: FloatArray, frame: str) -> Pose:
        """``T_world_frame`` of a named frame (or ``hand.<side>``, ``head.view``) at ``q``.

        Args:
            q: configuration, shape (nq,), radians or metres.
            frame: a frame of the model, or a role name.
        """
        frame_id = self._frame_id(frame)
        return self._pose(self._placement(self._configuration(q), frame_id))

    def hand_pose(self, q: FloatArray, side: str) -> Pose:
        """``T_world_grasp`` of hand ``side``'s grasp frame at ``q`` (shape (nq,))."""
        frame_id = self._hand(side).grasp_frame_id
        return self._pose(self._placement(self._configuration(q), frame_id))

    def jacobian(self, q: FloatArray, frame: str, group: str | None = None) -> FloatArray:
        """Frame Jacobian, shape (6, k): linear then angular velocity in world-aligned axes.

        Args:
            q: configuration, shape (nq,).
            frame: a frame of the model, or a role name.
            group: the columns: a group's k velocity entries (``+`` joins groups); all nv
                when None.
        """
        frame_id = self._frame_id(frame)
        columns = None if group is None else self._group(group).v_indices
        J = pin.computeFrameJacobian(self.model, self.data, self._configuration(q), frame_id,
                                     _LWA)
        return np.array(J if columns is None else J[:, columns])

    def update(self, state: WorldState) -> None:
        """Recompute ``state.frames`` and the poses of held objects for ``state.q``, in place.

        Sets ``hand.<side>`` (each hand's grasp frame) and ``head.view`` (the head's view
        frame) in ``state.frames``, and ``object_poses[name] = T_world_hand @ T_hand_object``
        for every attachment.
        """
        q = self._configuration(state.q, "state.q")
        pin.forwardKinematics(self.model, self.data, q)
        for side, hand in self.robot.hands.items():
            placement = pin.updateFramePlacement(self.model, self.data, hand.grasp_frame_id)
            state.frames[f"hand.{side}"] = self._pose(placement)
        if self.robot.head is not None:
            placement = pin.updateFramePlacement(self.model, self.data,
                                                 self.robot.head.view_frame_id)
            state.frames["head.view"] = self._pose(placement)
        for key, attachment in state.attachments.items():
            frame = f"hand.{attachment.hand}"
            if frame not in state.frames:
                raise KinematicsError(
                    f"attachment '{key}' holds '{attachment.object}' in hand "
                    f"'{attachment.hand}', which robot '{self.robot.name}' does not have")
            state.object_poses[attachment.object] = (state.frames[frame]
                                                     @ attachment.T_hand_object)

    # ---------------------------------------------------------------------------------------
    # inverse kinematics: set-up
    def chain(self, side: str, *, use_torso: bool = True, use_base: bool = False) -> Group:
        """The group an IK request for hand ``side`` moves (arm, then torso and base if used)."""
        return self._chain(side, use_torso, use_base).group

    def _chain(self, side: str, use_torso: bool, use_base: bool) -> _Chain:
        torso = self.robot.profile.torso
        use_torso = bool(use_torso and torso is not None and torso in self.robot.groups)
        use_base = bool(use_base and BASE_JOINT in self.robot.groups)
        key = (side, use_torso, use_base)
        if key in self._chains:
            return self._chains[key]
        hand = self._hand(side)
        names = [hand.arm.name]
        if use_torso:
            assert torso is not None
            names.append(torso)
        if use_base:
            names.append(BASE_JOINT)
        combined = self.robot.combine("+".join(names), names)
        order = np.argsort(combined.v_indices, kind="stable")
        group = Group(combined.name, tuple(combined.joints[i] for i in order),
                      combined.q_indices[order], combined.v_indices[order])
        model = self.model
        base_v = set()
        if use_base:
            base_v = {int(v) for v in self.robot.groups[BASE_JOINT].v_indices}
        chain_v = {int(v) for v in group.v_indices}
        support = [int(j) for j in model.supports[hand.parent_joint]][1:]  # universe left out
        on_path = [j for j in support if model.joints[j].idx_v in chain_v
                   and model.joints[j].idx_v not in base_v]
        root = on_path[0] if on_path else 0
        length = 0.0
        if root:
            after_root = support[support.index(root) + 1:]
            length += sum(float(np.linalg.norm(model.jointPlacements[j].translation))
                          for j in after_root)
            for j in support[support.index(root):]:
                joint = model.joints[j]
                if joint.shortname().startswith("JointModelP"):  # PX, PY, PZ, PrismaticUnaligned
                    i = joint.idx_q
                    length += float(max(abs(model.lowerPositionLimit[i]),
                                        abs(model.upperPositionLimit[i])))
        frame = model.frames[hand.grasp_frame_id]
        length += float(np.linalg.norm(frame.placement.translation))
        chain = _Chain(
            group=group,
            q_indices=group.q_indices,
            v_indices=group.v_indices,
            lower=np.array(model.lowerPositionLimit[group.q_indices]),
            upper=np.array(model.upperPositionLimit[group.q_indices]),
            base_mask=np.array([int(v) in base_v for v in group.v_indices], dtype=bool),
            root_joint=root,
            length=length,
        )
        self._chains[key] = chain
        return chain

    @staticmethod
    def _goal(target: PoseTarget) -> _Goal:
        if not isinstance(target, PoseTarget):
            raise KinematicsError(f"the IK target must be a PoseTarget, not {type(target)}")
        tolerance = np.asarray(target.position_tolerance, dtype=float)
        box: FloatArray | None = None
        if tolerance.shape == (3,):
            box = tolerance
            radius = float(np.linalg.norm(tolerance))
        elif tolerance.size == 1:
            radius = float(tolerance.reshape(()))
        else:
            raise KinematicsError(
                f"position_tolerance must be a radius or (3,) half-widths, not shape "
                f"{tolerance.shape}")
        if not np.all(np.isfinite(tolerance)) or np.any(tolerance < 0):
            raise KinematicsError(f"position_tolerance must be finite and >= 0: {tolerance}")
        if not np.isfinite(target.angle_tolerance) or target.angle_tolerance < 0:
            raise KinematicsError(
                f"angle_tolerance must be finite and >= 0: {target.angle_tolerance}")
        axis: FloatArray | None = None
        if target.free_axis is not None and not target.position_only:
            axis = np.asarray(target.free_axis, dtype=float)
            norm = float(np.linalg.norm(axis)) if axis.shape == (3,) else 0.0
            if not norm > 1e-9 or not np.isfinite(norm):
                raise KinematicsError(f"free_axis must be a non-zero (3,) vector: "
                                      f"{target.free_axis}")
            axis = axis / norm
        T = target.T_world_target
        return _Goal(np.array(T.rotation), np.array(T.translation), box, radius,
                     float(target.angle_tolerance), bool(target.position_only), axis)

    def _reach_gap(self, chain: _Chain, goal: _Goal, q: FloatArray) -> float:
        """Metres by which the target lies beyond the chain's reach (<= 0: maybe reachable)."""
        if not chain.root_joint:
            return 0.0
        model, data = self.model, self.data
        root = chain.root_joint
        pin.forwardKinematics(model, data, q)
        parent = model.parents[root]
        origin = np.array((data.oMi[parent] * model.jointPlacements[root]).translation)
        offset = goal.p_world_target - origin
        if chain.base_mask.any():
            base_q = self.robot.groups[BASE_JOINT].q_indices
            lower, upper = self.model.lowerPositionLimit, self.model.upperPositionLimit
            base_xy = q[base_q[:2]]
            rho = float(np.linalg.norm(origin[:2] - base_xy))
            # the root's x, y can be anywhere over the base's limits (widened by its offset)
            low = lower[base_q[:2]] - rho
            high = upper[base_q[:2]] + rho
            xy = goal.p_world_target[:2]
            offset = np.array([*(xy - np.clip(xy, low, high)), offset[2]])
        return float(np.linalg.norm(offset)) - chain.length - goal.radius

    # ---------------------------------------------------------------------------------------
    # inverse kinematics: iterations
    def _errors(self, R_f: FloatArray, p_f: FloatArray, goal: _Goal
                ) -> tuple[FloatArray, FloatArray | None, float]:
        """Position error (target axes, shape (3,)), orientation error vector or None, angle."""
        e_p = goal.R_world_target.T @ (p_f - goal.p_world_target)
        R_tf = goal.R_world_target.T @ R_f
        if goal.position_only:
            return e_p, None, rotation_angle(R_tf)
        if goal.free_axis is not None:
            e_r, angle, _ = _swing(R_tf, goal.free_axis)
            return e_p, e_r, angle
        e_r = pin.log3(R_tf)
        return e_p, e_r, float(np.linalg.norm(e_r))

    def _inside(self, e_p: FloatArray, angle: float, goal: _Goal) -> bool:
        if goal.box is not None:
            inside = bool(np.all(np.abs(e_p) <= goal.box))
        else:
            inside = float(np.linalg.norm(e_p)) <= goal.radius
        return inside and (goal.position_only or angle <= goal.angle_tolerance)

    def _excess(self, e_p: FloatArray, angle: float, goal: _Goal) -> float:
        """How far outside the tolerance region: metres, radians weighted as metres."""
        if goal.box is not None:
            out_p = float(np.linalg.norm(np.maximum(np.abs(e_p) - goal.box, 0.0)))
        else:
            out_p = max(float(np.linalg.norm(e_p)) - goal.radius, 0.0)
        out_r = 0.0 if goal.position_only else max(angle - goal.angle_tolerance, 0.0)
        return float(np.hypot(out_p, self.rotation_weight * out_r))

    def _descend(self, q: FloatArray, chain: _Chain, frame_id: int, goal: _Goal
                 ) -> tuple[bool, int, float]:
        """One attempt from ``q`` (changed in place): (solved, iterations, excess)."""
        model, data = self.model, self.data
        q_idx, v_idx = chain.q_indices, chain.v_indices
        lower, upper = chain.lower, chain.upper
        R_t = goal.R_world_target
        R_tT = R_t.T
        p_t = goal.p_world_target
        aim = self.aim
        w = self.rotation_weight
        rows = 3 if goal.position_only else 6
        k = q_idx.size
        identity_k = np.eye(k)
        residual = np.empty(rows)
        J_err = np.empty((rows, k))
        box = None if goal.box is None else aim * goal.box
        radius = aim * goal.radius
        angle_aim = aim * goal.angle_tolerance
        best = np.inf
        best_q = q[q_idx].copy()
        stalled = 0
        iterations = 0
        solved = False
        while True:
            J = pin.computeFrameJacobian(model, data, q, frame_id, _LWA)[:, v_idx]
            placement = data.oMf[frame_id]
            R_f = placement.rotation
            e_p = R_tT @ (placement.translation - p_t)
            R_tf = R_tT @ R_f
            angle = 0.0
            if goal.position_only:
                pass
            elif goal.free_axis is not None:
                e_r, angle, d_swing = _swing(R_tf, goal.free_axis)
                J_err[3:] = w * (d_swing @ (R_tT @ J[3:]))
                residual[3:] = w * _shrink(e_r, angle_aim)
            else:
                e_r = pin.log3(R_tf)
                angle = float(np.linalg.norm(e_r))
                J_err[3:] = w * (pin.Jlog3(R_tf) @ (R_f.T @ J[3:]))
                residual[3:] = w * _shrink(e_r, angle_aim)
            if self._inside(e_p, angle, goal):
                solved = True
                best = 0.0
                best_q = q[q_idx].copy()
                break
            excess = self._excess(e_p, angle, goal)
            if excess < 0.98 * best:
                best, best_q, stalled = excess, q[q_idx].copy(), 0
            else:
                stalled += 1
            if iterations >= self.max_iterations or stalled >= 8:
                break
            J_err[:3] = R_tT @ J[:3]
            if box is None:
                residual[:3] = _shrink(e_p, radius)
            else:
                residual[:3] = np.sign(e_p) * np.maximum(np.abs(e_p) - box, 0.0)
            energy = float(residual @ residual)
            H = J_err.T @ J_err + (energy + self.damping_bias) * identity_k
            step = np.linalg.solve(H, -(J_err.T @ residual))
            largest = float(np.max(np.abs(step)))
            if largest > self.max_step:
                step *= self.max_step / largest
            q[q_idx] = np.clip(q[q_idx] + step, lower, upper)
            iterations += 1
        q[q_idx] = best_q
        return solved, iterations, best

    def solve(
        self,
        side: str,
        target: PoseTarget,
        q_start: FloatArray,
        *,
        use_torso: bool = True,
        use_base: bool = False,
        seed: int | None = None,
        max_restarts: int = 20,
    ) -> IKResult:
        """Inverse kinematics for hand ``side``'s grasp frame, within the joint limits.

        Args:
            side: the hand (``left``, ``right``).
            target: where the grasp frame should go (see the module's docstring).
            q_start: configuration to start from, shape (nq,); joints outside the chain keep
                their values exactly.
            use_torso: move the torso group too (when the robot has one).
            use_base: move the planar base too (when the robot has one): whole-body reach.
            seed: seed of the random restarts (None: 0).
            max_restarts: attempts from random configurations after the first one.

        Returns:
            ``SOLVED`` with the configuration; ``OUT_OF_REACH`` (no iterations) when the
            target is beyond the chain's maximal length; ``NOT_CONVERGED`` with the best
            configuration found otherwise. ``position_error`` is the distance in metres from
            the grasp frame's origin to the target's; ``angle_error`` the angle in radians to
            the target orientation (with a free axis: between the two axes).
        """
        hand = self._hand(side)
        q0 = self._configuration(q_start, "q_start")
        if max_restarts < 0:
            raise KinematicsError(f"max_restarts must be >= 0, not {max_restarts}")
        goal = self._goal(target)
        chain = self._chain(side, use_torso, use_base)
        frame_id = hand.grasp_frame_id
        q = np.array(q0)
        q[chain.q_indices] = np.clip(q0[chain.q_indices], chain.lower, chain.upper)
        gap = self._reach_gap(chain, goal, q)
        if gap > 0.0:
            e_p, _, angle = self._result_errors(q, frame_id, goal)
            return IKResult(
                IKStatus.OUT_OF_REACH, q, e_p, angle,
                reason=f"the target is {gap:.3f} m beyond the reach of chain "
                       f"'{chain.group.name}' ({chain.length:.3f} m from joint "
                       f"'{self.model.names[chain.root_joint]}')")
        rng = np.random.default_rng(0 if seed is None else seed)
        random_mask = ~chain.base_mask
        best_q, best_excess = np.array(q), np.inf
        total = 0
        for attempt in range(max_restarts + 1):
            if attempt:
                q[chain.q_indices[random_mask]] = rng.uniform(chain.lower[random_mask],
                                                              chain.upper[random_mask])
                q[chain.q_indices[chain.base_mask]] = q0[chain.q_indices[chain.base_mask]]
            solved, iterations, excess = self._descend(q, chain, frame_id, goal)
            total += iterations
            if solved:
                distance, _, angle = self._result_errors(q, frame_id, goal)
                return IKResult(IKStatus.SOLVED, q, distance, angle, iterations=total,
                                restarts=attempt)
            if excess < best_excess:
                best_q, best_excess = np.array(q), excess
        distance, _, angle = self._result_errors(best_q, frame_id, goal)
        return IKResult(
            IKStatus.NOT_CONVERGED, best_q, distance, angle, iterations=total,
            restarts=max_restarts,
            reason=f"no attempt of {max_restarts + 1} reached the tolerance with chain "
                   f"'{chain.group.name}': best position error {1000 * distance:.1f} mm, "
                   f"angle error {angle:.3f} rad")

    def _result_errors(self, q: FloatArray, frame_id: int, goal: _Goal
                       ) -> tuple[float, FloatArray | None, float]:
        placement = self._placement(q, frame_id)
        e_p, e_r, angle = self._errors(np.array(placement.rotation),
                                       np.array(placement.translation), goal)
        return float(np.linalg.norm(e_p)), e_r, angle
