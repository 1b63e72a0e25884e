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
  in the target frame, ``angle_tolerance`` a cone of angles (zero tolerances are met to
  :data:`POSITION_PRECISION` and :data:`ANGLE_PRECISION`). The residual is the error outside
  an *aimed-at* region inside it: a tolerance up to :data:`PRECISE_POSITION` /
  :data:`PRECISE_ANGLE` (the targets' defaults, a precision) shrinks to
  :attr:`PinocchioKinematics.aim` of itself (a tenth by default), a larger one (a region the
  hand may end anywhere in) loses only ``(1 - aim)`` of those precise values at its boundary.
  An attempt ends as soon as it is a little beyond the aimed-at region (28 % of a precise
  tolerance), or, when it stops, if it is inside the region itself. So a point target comes
  back well inside its tolerance, and a region target near its boundary.
- **Iterations.** Levenberg–Marquardt on the chain's columns of the frame Jacobian, with the
  error's exact derivative (``Jlog3`` for the orientation, the swing's own for a free axis),
  damping ``damping_scale * |residual|^2 + damping_bias`` (after Sugihara, 2011), a cap on the
  step, and the joint limits: the joints a step would push out of a limit they sit on are
  frozen for that step, and every step is clamped into the limits. An attempt stops on
  success, after :attr:`max_iterations`, or when its error has not fallen by 2 % in
  :attr:`patience` iterations.
- **Restarts.** The first attempt starts from ``q_start``; the next ones from uniformly random
  chain configurations within the limits (the base stays where ``q_start`` has it), drawn from
  ``numpy.random.default_rng(seed)``: the same seed gives the same answer (``seed=None``
  means seed 0).
- **Reach.** Before iterating, a target farther from the chain's root than the chain's
  maximal length (the sum of the link lengths from the root joint to the grasp frame, read
  once from the kinematic tree, plus prismatic travel and the position tolerance) is
  reported as ``OUT_OF_REACH`` at once. With the base, the root may be anywhere over the
  base's x, y limits, at its fixed height. Asked to use the base on a robot whose base is
  fixed, the reason says that the base cannot move closer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dposv

from taskmatrix.errors import KinematicsError
from taskmatrix.robot.model import BASE_JOINT, Group, Hand, Robot
from taskmatrix.skills.types import IKResult, IKStatus, PoseTarget
from taskmatrix.world.angles import nearest_equivalent
from taskmatrix.world.pose import FloatArray, Pose
from taskmatrix.world.state import WorldState

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
POSITION_PRECISION = 1e-5  # metres: the least position tolerance (a zero one is this)
ANGLE_PRECISION = 1e-4  # radians: the least angle tolerance
PRECISE_POSITION = 1e-3  # metres: tolerances up to this are precision, larger ones regions
PRECISE_ANGLE = 1e-2  # radians: the same for angles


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
class _Region:
    """A tolerance region about the target: a ball (``box`` None) or a box, and a cone."""

    box: FloatArray | None  # shape (3,), metres: half-widths in the target frame
    radius: float  # metres: the ball's radius (the box's half-diagonal)
    angle: float  # radians

    def shrunk(self, fraction: float) -> _Region:
        """The region less a margin of ``(1 - fraction) x min(tolerance, precise tolerance)``.

        A tolerance up to the precise one (1 mm, 0.01 rad) shrinks to ``fraction`` of itself;
        a larger one, a region the hand may end anywhere in, loses only that margin.
        """

        def less(size: FloatArray | float, precise: float) -> FloatArray:
            size = np.asarray(size, dtype=float)
            return size - (1.0 - fraction) * np.minimum(size, precise)

        box = None if self.box is None else less(self.box, PRECISE_POSITION)
        return _Region(box, float(less(self.radius, PRECISE_POSITION)),
                       float(less(self.angle, PRECISE_ANGLE)))

    def outside(self, e_p: FloatArray, angle: float | None) -> tuple[float, float]:
        """Metres and radians outside the region (0, 0 inside); ``angle`` None: not checked."""
        if self.box is None:
            position = max(math.sqrt(float(e_p @ e_p)) - self.radius, 0.0)
        else:
            beyond = np.maximum(np.abs(e_p) - self.box, 0.0)
            position = math.sqrt(float(beyond @ beyond))
        return position, 0.0 if angle is None else max(angle - self.angle, 0.0)

    def position_residual(self, e_p: FloatArray) -> FloatArray:
        """The part of a position error (target axes, shape (3,)) outside the region."""
        if self.box is None:
            return _shrink(e_p, math.sqrt(float(e_p @ e_p)), self.radius)
        return np.sign(e_p) * np.maximum(np.abs(e_p) - self.box, 0.0)


@dataclass(frozen=True)
class _Goal:
    """A :class:`PoseTarget` checked and prepared for the iterations.

    ``region`` is the target's tolerance region, ``aimed`` the one the residual is taken
    to, ``accepted`` the one that ends an attempt early (between the two).
    """

    R_world_target: FloatArray  # shape (3, 3)
    p_world_target: FloatArray  # shape (3,)
    region: _Region
    aimed: _Region
    accepted: _Region
    position_only: bool
    free_axis: FloatArray | None  # shape (3,), unit, target frame


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """``a x b`` of two (3,) vectors (``numpy.cross`` is slow on small vectors)."""
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _projector_perpendicular(axis: FloatArray) -> FloatArray:
    """``I - a a^T``, shape (3, 3): the projection onto the plane perpendicular to ``axis``."""
    return np.eye(3) - np.outer(axis, axis)


def swing(R_target_frame: FloatArray, axis: FloatArray) -> tuple[FloatArray, float, FloatArray]:
    """The swing part of a rotation, with the twist about a free axis discarded.

    ``R_target_frame = swing @ twist`` with ``twist`` a rotation about ``axis`` (unit, shape
    (3,)) and ``swing`` the shortest rotation taking ``axis`` to the frame's axis
    ``u = R_target_frame @ axis``.

    Returns:
        The swing's rotation vector, shape (3,), perpendicular to ``axis``; its angle in
        radians (the angle between ``axis`` and ``u``, the geodesic distance from
        ``R_target_frame`` to the rotations about ``axis``); and the matrix, shape (3, 3),
        mapping an angular velocity of the frame in target axes to the rate of change of
        the rotation vector. In the orthonormal basis ``n`` (the swing's axis),
        ``w = u x n``, ``u``: ``n`` gives ``n``, ``w`` gives ``(angle / sin angle) (axis x n)``,
        and ``u`` (a turn of the frame about its own axis) gives nothing.
    """
    u = R_target_frame @ axis
    cross = _cross(axis, u)
    sine = math.sqrt(float(cross @ cross))
    cosine = float(axis @ u)
    angle = math.atan2(sine, cosine)
    if sine < 1e-9:
        if cosine > 0.0:
            return np.zeros(3), 0.0, _projector_perpendicular(axis)
        # upside down: any axis perpendicular to ``axis`` gives a shortest swing
        n = _cross(axis, np.eye(3)[int(np.argmin(np.abs(axis)))])
        n /= math.sqrt(float(n @ n))
        return math.pi * n, math.pi, _projector_perpendicular(axis)
    n = cross / sine
    derivative = np.outer(n, n) + (angle / sine) * np.outer(_cross(axis, n), _cross(u, n))
    return angle * n, angle, derivative


def _solve_positive(matrix: FloatArray, vector: FloatArray) -> FloatArray:
    """``matrix^-1 @ vector`` for a symmetric positive-definite (k, k) matrix (Cholesky)."""
    _, solution, info = dposv(matrix, vector)
    if info != 0:  # not positive definite after all (non-finite entries): least squares
        return np.asarray(np.linalg.lstsq(matrix, vector, rcond=None)[0])
    return np.asarray(solution)


def _shrink(error: FloatArray, norm: float, bound: float) -> FloatArray:
    """The part of ``error`` (shape (3,), of length ``norm``) outside a ball of radius ``bound``."""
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
        aim: the fraction of a precise tolerance (up to 1 mm, 0.01 rad) the iterations aim
            at (0 < aim <= 1); see the module's docstring.

    Not thread-safe: it keeps one Pinocchio ``Data``.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        max_iterations: int = 100,
        rotation_weight: float = 0.5,
        aim: float = 0.1,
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
        self.damping_scale = 0.1  # damping = scale * squared residual + bias (Sugihara)
        self.damping_bias = 1e-4
        self.max_step = 0.8  # radians or metres per iteration, per joint
        self.patience = 8  # iterations without a 2 % fall of the error before giving up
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
        group = self._group("+".join(names))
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
    def _goal(target: PoseTarget, aim: float) -> _Goal:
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
        # a zero tolerance ("exactly in this plane") is met to the solver's precision
        if box is not None:
            box = np.maximum(box, POSITION_PRECISION)
            radius = float(np.linalg.norm(box))
        region = _Region(box, max(radius, POSITION_PRECISION),
                         max(float(target.angle_tolerance), ANGLE_PRECISION))
        return _Goal(np.array(T.rotation), np.array(T.translation), region,
                     region.shrunk(aim), region.shrunk(aim + 0.2 * (1.0 - aim)),
                     bool(target.position_only), axis)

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
        return float(np.linalg.norm(offset)) - chain.length - goal.region.radius

    # ---------------------------------------------------------------------------------------
    # inverse kinematics: iterations
    def _errors(self, q: FloatArray, frame_id: int, goal: _Goal) -> tuple[FloatArray, float]:
        """Position error (target axes, shape (3,), metres) and angle error (radians) at ``q``.

        The angle is the one the target constrains: to the target orientation, or with a free
        axis between the two axes; for a position-only target, to the target orientation.
        """
        placement = self._placement(q, frame_id)
        R_t = goal.R_world_target
        e_p = R_t.T @ (np.array(placement.translation) - goal.p_world_target)
        R_tf = R_t.T @ np.array(placement.rotation)
        if goal.free_axis is not None:
            return e_p, swing(R_tf, goal.free_axis)[1]
        return e_p, float(np.linalg.norm(pin.log3(R_tf)))

    def _descend(self, q: FloatArray, chain: _Chain, frame_id: int, goal: _Goal
                 ) -> tuple[bool, int, float]:
        """One attempt from ``q`` (left at its best, in place): (solved, iterations, excess).

        The residual is the error outside the aimed-at region; the attempt is solved once
        inside the accepted region, or, when it ends (iterations spent, or the error no longer
        falling), if its best configuration is inside the target's region. ``excess``: how far
        outside the target's region the best configuration is (metres, radians weighted).
        """
        model, data = self.model, self.data
        q_idx, v_idx = chain.q_indices, chain.v_indices
        lower, upper = chain.lower, chain.upper
        R_tT = goal.R_world_target.T
        p_t = goal.p_world_target
        axis = goal.free_axis
        weight = self.rotation_weight
        region, aimed, accepted = goal.region, goal.aimed, goal.accepted
        checked_angle = not goal.position_only
        rows = 6 if checked_angle else 3
        identity = np.eye(q_idx.size)
        residual = np.zeros(rows)
        J_error = np.zeros((rows, q_idx.size))
        best, best_q, best_inside, stalled = math.inf, q[q_idx].copy(), False, 0
        iterations = 0
        while True:
            J = pin.computeFrameJacobian(model, data, q, frame_id, _LWA)
            placement = data.oMf[frame_id]
            e_p = R_tT @ (placement.translation - p_t)
            angle: float | None = None
            if checked_angle:
                R_f = placement.rotation
                R_tf = R_tT @ R_f
                if axis is not None:
                    e_r, angle, d_error = swing(R_tf, axis)
                    d_error = d_error @ R_tT
                else:
                    e_r = pin.log3(R_tf)
                    angle = math.sqrt(float(e_r @ e_r))
                    d_error = pin.Jlog3(R_tf) @ R_f.T
            if accepted.outside(e_p, angle) == (0.0, 0.0):
                return True, iterations, 0.0
            position_out, angle_out = aimed.outside(e_p, angle)
            excess = math.hypot(position_out, weight * angle_out)
            if excess < 0.98 * best:
                best, best_q, stalled = excess, q[q_idx].copy(), 0
                best_inside = region.outside(e_p, angle) == (0.0, 0.0)
            else:
                stalled += 1
            if iterations >= self.max_iterations or stalled >= self.patience:
                break
            J = J[:, v_idx]
            J_error[:3] = R_tT @ J[:3]
            residual[:3] = aimed.position_residual(e_p)
            if angle is not None:
                J_error[3:] = weight * (d_error @ J[3:])
                residual[3:] = weight * _shrink(e_r, angle, aimed.angle)
            damping = (self.damping_scale * float(residual @ residual)
                       + self.damping_bias) * identity
            x = q[q_idx]
            step = _solve_positive(J_error.T @ J_error + damping, -(J_error.T @ residual))
            at_lower, at_upper = x <= lower + 1e-10, x >= upper - 1e-10
            if at_lower.any() or at_upper.any():
                # joints at a limit that the step pushes out of it are frozen, and the step
                # solved again for the others
                J_free = J_error
                for _ in range(3):
                    blocked = (at_lower & (step < 0.0)) | (at_upper & (step > 0.0))
                    if not blocked.any():
                        break
                    J_free = J_free * ~blocked
                    step = _solve_positive(J_free.T @ J_free + damping,
                                           -(J_free.T @ residual))
            largest = max(float(step.max()), -float(step.min()))
            if largest > self.max_step:
                step *= self.max_step / largest
            q[q_idx] = np.clip(x + step, lower, upper)
            iterations += 1
        q[q_idx] = best_q
        if best_inside:
            return True, iterations, 0.0
        e_p, angle_error = self._errors(q, frame_id, goal)
        position_out, angle_out = region.outside(e_p, None if goal.position_only else angle_error)
        return False, iterations, math.hypot(position_out, weight * angle_out)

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
        goal = self._goal(target, self.aim)
        chain = self._chain(side, use_torso, use_base)
        frame_id = hand.grasp_frame_id
        q = np.array(q0)
        q[chain.q_indices] = np.clip(q0[chain.q_indices], chain.lower, chain.upper)
        gap = self._reach_gap(chain, goal, q)
        if gap > 0.0:
            e_p, angle = self._errors(q, frame_id, goal)
            # asked to walk, a robot with a fixed base (an arm on a table) cannot: say so
            fixed = (f", and {self.robot.name}'s base is fixed: it cannot move closer"
                     if use_base and BASE_JOINT not in self.robot.groups else "")
            return IKResult(
                IKStatus.OUT_OF_REACH, q, float(np.linalg.norm(e_p)), angle,
                reason=f"the target is {gap:.3f} m beyond the reach of chain "
                       f"'{chain.group.name}' ({chain.length:.3f} m from joint "
                       f"'{self.model.names[chain.root_joint]}'){fixed}")
        rng = np.random.default_rng(0 if seed is None else seed)
        moving = chain.q_indices[~chain.base_mask]  # restarts leave the base where it starts
        # restarts draw within the limits, a continuous joint's angle in [-pi, pi)
        low = self.robot.sample_lower[moving]
        high = self.robot.sample_upper[moving]
        q_initial = np.array(q)
        best_q, best_excess = np.array(q), math.inf
        total = 0
        for attempt in range(max_restarts + 1):
            if attempt:
                q = np.array(q_initial)
                q[moving] = rng.uniform(low, high)
            solved, iterations, excess = self._descend(q, chain, frame_id, goal)
            total += iterations
            if solved:
                # a continuous joint: the same pose at the angle nearest where it starts
                q = nearest_equivalent(q, q0, self.robot.continuous)
                e_p, angle = self._errors(q, frame_id, goal)
                return IKResult(IKStatus.SOLVED, q, float(np.linalg.norm(e_p)), angle,
                                iterations=total, restarts=attempt)
            if excess < best_excess:
                best_q, best_excess = np.array(q), excess
        best_q = nearest_equivalent(best_q, q0, self.robot.continuous)
        e_p, angle = self._errors(best_q, frame_id, goal)
        distance = float(np.linalg.norm(e_p))
        return IKResult(
            IKStatus.NOT_CONVERGED, best_q, distance, angle, iterations=total,
            restarts=max_restarts,
            reason=f"no attempt of {max_restarts + 1} reached the tolerance with chain "
                   f"'{chain.group.name}': best position error {1000 * distance:.1f} mm, "
                   f"angle error {angle:.3f} rad")


def reachable_hand_poses(
    robot: Robot, count: int, *, seed: int = 0, use_torso: bool = True,
    kinematics: PinocchioKinematics | None = None,
) -> list[tuple[str, Pose, FloatArray]]:
    """Hand poses the robot can reach, for benchmarks and acceptance tests.

    Each is the forward kinematics of a random configuration of one hand's arm (and torso)
    chain, uniform within the joint limits, the other joints at ``robot.q_rest``, kept only
    if free of self-collision (the robot's own collision model). The hands take turns.

    Returns:
        ``count`` triples: the hand side, ``T_world_grasp``, and the configuration (nq,).
    """
    kin = kinematics if kinematics is not None else PinocchioKinematics(robot)
    rng = np.random.default_rng(seed)
    data = robot.model.createData()
    geometry_data = pin.GeometryData(robot.collision_model)
    sides = list(robot.hands)
    if not sides:
        raise KinematicsError(f"robot '{robot.name}' has no hands")
    out: list[tuple[str, Pose, FloatArray]] = []
    tries = 0
    while len(out) < count:
        tries += 1
        if tries > 100 * count + 1000:
            raise KinematicsError(f"robot '{robot.name}': almost every random arm "
                                  "configuration is in self-collision")
        side = sides[len(out) % len(sides)]
        chain = kin.chain(side, use_torso=use_torso)
        q = np.array(robot.q_rest)
        q[chain.q_indices] = rng.uniform(robot.sample_lower[chain.q_indices],
                                         robot.sample_upper[chain.q_indices])
        if pin.computeCollisions(robot.model, data, robot.collision_model, geometry_data, q,
                                 True):
            continue
        out.append((side, kin.hand_pose(q, side), q))
    return out
