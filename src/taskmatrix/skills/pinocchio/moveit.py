"""MoveIt in, on the robot: a planning scene's world state, and goals planned to.

:mod:`taskmatrix.world.moveit` reads the files; this places them on a
:class:`~taskmatrix.robot.model.Robot`: the start state's joints (a name the robot lacks is a
:class:`~taskmatrix.errors.MoveItError`), the base from the multi-DOF joint, the frames the
objects are given in, and the goals: a joint goal becomes the group's configuration, a pose
goal on a link the inverse kinematics of the hand that link moves with (the kinematics
skill's ``solve``), and the planner (``OmplPlanner.plan``) plans to whichever goal it can.
A goal outside the joint limits, unreachable or in collision is a :class:`Plan` with its
status, never an exception. ``docs/planning.md`` has the conventions.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from taskmatrix.errors import MoveItError
from taskmatrix.robot.model import Robot
from taskmatrix.skills.interfaces import SkillSet
from taskmatrix.skills.pinocchio.kinematics import PinocchioKinematics
from taskmatrix.skills.pinocchio.placement import Standing
from taskmatrix.skills.pinocchio.planning import PLANNERS
from taskmatrix.skills.pinocchio.scene_check import check_layout
from taskmatrix.skills.types import Ignore, Plan, PlanStatus, PoseTarget
from taskmatrix.world.moveit import (
    WORLD_FRAMES,
    GoalSet,
    JointGoal,
    MoveItScene,
    PoseGoal,
    RobotStateSpec,
    fixed_frames,
    to_scene,
    unknown_frame,
)
from taskmatrix.world.pose import FloatArray, Pose
from taskmatrix.world.state import WorldState

DEFAULT_PLANNING_TIME = 5.0
"""Seconds (processor time) when a request gives no ``allowed_planning_time`` (MoveIt's
default)."""
IK_STARTS = 6
"""Inverse-kinematics solutions sought for a pose goal (the first from the start, the
others from random configurations of the chain): the planner connects to any free one."""
LIMIT_SLACK = 1e-6
"""Radians or metres: a start or a joint goal this far outside a limit counts as on it
(rounding in a file); a goal is then put on the limit."""


def root_link(robot: Robot) -> str:
    """The robot's root link: the child of the virtual joint in MoveIt's terms."""
    model = robot.model
    for frame in model.frames:
        if frame.parentJoint == robot.root_joint and str(frame.type).endswith("BODY"):
            return str(frame.name)
    return str(model.frames[1].name)  # pragma: no cover - every robot has a root body


def _index(robot: Robot) -> dict[str, int]:
    return {name: i for i, name in enumerate(robot.coordinate_names)}


def apply_state(robot: Robot, q: FloatArray, spec: RobotStateSpec) -> FloatArray:
    """``q`` with the joints and the root that ``spec`` gives; the rest as in ``q``.

    A joint the robot's model holds fixed (``Robot.locked_values``: a humanoid's legs at the
    standing posture) keeps the value it is held at, whatever ``spec`` says.

    A multi-DOF joint (MoveIt's virtual joint, of any name) places the root link at its
    transform's x, y and yaw; its roll and pitch must be 0 and its z is the robot's own
    (the base stands on the floor, a fixed base at its mounting height).

    Raises:
        MoveItError: a joint the robot lacks, or a multi-DOF joint it cannot take.
    """
    out = np.array(q, dtype=float)
    index = _index(robot)
    for joint in spec.joints:
        if joint.name in robot.locked_values:
            continue  # a joint the model holds (a humanoid's legs): it keeps its value
        if joint.name not in index or index[joint.name] in robot.root_indices:
            hint = _close(joint.name, [n for n in index if not n.startswith(("base_",
                                                                               "mount_"))])
            raise joint.fail(f"robot '{robot.name}' has no joint '{joint.name}'{hint}")
        out[index[joint.name]] = joint.position
    if len(spec.multi_dof) > 1:
        raise spec.multi_dof[1].where.fail(f"robot '{robot.name}' has one multi-DOF joint, "
                                           "its root; this is a second")
    for virtual in spec.multi_dof:
        T = virtual.transform
        roll, pitch, yaw = T.rpy()
        if abs(roll) > 1e-6 or abs(pitch) > 1e-6:
            raise virtual.where.fail(f"the root of '{robot.name}' stays level: roll {roll:.4f} "
                                   f"and pitch {pitch:.4f} rad must be 0")
        out = place_root(robot, out, float(T.translation[0]), float(T.translation[1]), yaw)
    return out


def place_root(robot: Robot, q: FloatArray, x: float, y: float, yaw: float) -> FloatArray:
    """``q`` with the root link at ``x``, ``y`` (metres) and heading ``yaw`` (radians)."""
    kinematics = PinocchioKinematics(robot)
    link = root_link(robot)
    at_zero = robot.with_base(q, Pose.identity())
    T0 = kinematics.frame_pose(at_zero, link)  # the root link when the base is at 0
    x0, y0 = float(T0.translation[0]), float(T0.translation[1])
    yaw0 = float(np.arctan2(T0.rotation[1, 0], T0.rotation[0, 0]))
    # T_world_root = Planar(b) @ T0: solve for the base's planar pose b
    b_yaw = yaw - yaw0
    c, s = math.cos(b_yaw), math.sin(b_yaw)
    bx, by = x - (c * x0 - s * y0), y - (s * x0 + c * y0)
    return robot.with_base(q, Pose.planar(bx, by, b_yaw))


def _close(name: str, known: Sequence[str]) -> str:
    import difflib

    hint = difflib.get_close_matches(name, list(known), n=1)
    return f" (did you mean '{hint[0]}'?)" if hint else ""


def frame_resolver(robot: Robot, q: FloatArray) -> Callable[[str], Pose | None]:
    """``frame_id -> T_world_frame``: the world's names, the robot's links at ``q``."""
    kinematics = PinocchioKinematics(robot)

    def frame_pose(frame: str) -> Pose | None:
        if frame in WORLD_FRAMES:
            return Pose.identity()
        if robot.model.existFrame(frame):
            return kinematics.frame_pose(q, frame)
        return None

    return frame_pose


def moveit_state(robot: Robot, moveit: MoveItScene) -> tuple[WorldState, dict[str, Pose]]:
    """The world at time 0 of a planning scene, and its ``fixed_frame_transforms`` frames
    (``T_world_frame`` by name).

    The robot is where its ``robot_state`` puts it (the rest configuration, the root at the
    world's origin, for what it leaves out); the collision objects are fixtures, checked as
    a scene is (``check_layout``).
    """
    q = apply_state(robot, place_root(robot, robot.q_rest, 0.0, 0.0, 0.0), moveit.robot_state)
    resolver = frame_resolver(robot, q)
    scene = to_scene(moveit, resolver)
    check_layout(scene)
    state = WorldState(scene=scene, q=q, coordinate_names=tuple(robot.coordinate_names),
                       object_poses={name: obj.pose for name, obj in scene.objects.items()})
    PinocchioKinematics(robot).update(state)
    return state, fixed_frames(moveit, resolver)


def moveit_standing(robot: Robot, moveit: MoveItScene, state: WorldState) -> Standing:
    """Where the robot of a planning scene stands: where its state put the root, never
    moved (a start in collision is the planner's to report).
    """
    x, y, yaw = (float(state.q[i]) for i in robot.root_indices)
    spot = Pose.planar(x, y, yaw, state.scene.floor_height)
    floor = state.scene.floor_height
    height = None if robot.profile.base.type == "planar" else float(state.q[2]) - floor
    return Standing(robot.name, spot, bool(moveit.robot_state.multi_dof), spot, height)


def goal_frames(robot: Robot, state: WorldState, fixed: dict[str, Pose] | None = None
                ) -> Callable[[str], Pose | None]:
    """``frame_id -> T_world_frame`` for a request's goals: a frame of the scene's
    ``fixed_frame_transforms``, an object (``id``) or its subframe (``id/name``), the world,
    or a link of the robot at ``state.q`` (the request's start).
    """
    links = frame_resolver(robot, state.q)
    frames = dict(fixed or {})

    def frame_pose(frame: str) -> Pose | None:
        if frame in frames:
            return frames[frame]
        name, _, sub = frame.partition("/")
        if name in state.object_poses and (not sub or sub in state.scene.object(name).frames):
            T = state.object_poses[name]
            return T @ state.scene.object(name).frames[sub] if sub else T
        return links(frame)

    return frame_pose


def allowed_objects(robot: Robot, moveit: MoveItScene) -> tuple[Ignore, ...]:
    """What the ``allowed_collision_matrix`` lets touch the robot, as the collision
    skill's ``ignore``: an object allowed to touch every link of the robot that has
    geometry by its name (the planner leaves it out), and an allowance for some links only
    as the pairs (object, link) (the object is checked against the other links).
    """
    links = sorted(set(robot.geometry_links))
    acm = moveit.collision_matrix
    out: list[Ignore] = []
    for name in moveit.objects:
        touching = [link for link in links if acm.allows(name, link)]
        if links and len(touching) == len(links):
            out.append(name)
        else:
            out += [(name, link) for link in touching]
    return tuple(out)


# -- goals -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Refused:
    """A goal set that gives no configuration, and why."""

    status: PlanStatus
    reason: str


def _group_joints(robot: Robot, group: str) -> tuple[str, ...]:
    return tuple(robot.group(group).joints)


def joint_goal(robot: Robot, group: str, q_start: FloatArray, goals: Sequence[JointGoal]
               ) -> FloatArray | _Refused:
    """The full configuration of a joint goal: the group's joints it names, the others at
    the start. A position outside the limits but within its tolerances is clamped in.

    Raises:
        MoveItError: a joint the robot lacks, or one outside the group.
    """
    index = _index(robot)
    joints = _group_joints(robot, group)
    q = np.array(q_start, dtype=float)
    outside = []
    for goal in goals:
        if goal.name in robot.locked_values:
            raise _where_fail(goal, f"joint '{goal.name}' is held at "
                                    f"{robot.locked_values[goal.name]:.4f} by the model of "
                                    f"'{robot.name}': no group moves it")
        if goal.name not in index:
            raise _where_fail(goal, f"robot '{robot.name}' has no joint '{goal.name}'"
                                    f"{_close(goal.name, list(index))}")
        if goal.name not in joints:
            raise _where_fail(goal, f"joint '{goal.name}' is not in group '{group}' "
                                    f"({', '.join(joints)})")
        i = index[goal.name]
        lower, upper = robot.lower[i], robot.upper[i]
        value = goal.position
        if value < lower and value + max(goal.tolerance_above, LIMIT_SLACK) >= lower:
            value = float(lower)
        if value > upper and value - max(goal.tolerance_below, LIMIT_SLACK) <= upper:
            value = float(upper)
        if not lower <= value <= upper:
            outside.append(f"{goal.name} {goal.position:.4f} outside "
                           f"[{lower:.4f}, {upper:.4f}]")
        q[i] = value
    if outside:
        return _Refused(PlanStatus.GOAL_OUT_OF_LIMITS,
                        f"the joint goal is outside the joint limits: {'; '.join(outside)}")
    return q


def _where_fail(goal: JointGoal | PoseGoal, message: str) -> MoveItError:
    where = goal.where if isinstance(goal, JointGoal) else goal.link_where
    return where.fail(message) if where is not None else MoveItError(message)


def _hand_for(robot: Robot, group: str, link: str) -> tuple[str, bool, bool]:
    """The hand whose grasp frame ``link`` moves rigidly with while ``group`` moves, and
    the inverse-kinematics chain (torso, base) inside the group: ``(side, torso, base)``.
    """
    model = robot.model
    group_joints = set(_group_joints(robot, group))
    link_joint = model.frames[robot.frame_id(link)].parentJoint
    kinematics = PinocchioKinematics(robot)
    for side, hand in robot.hands.items():
        between = (set(model.supports[link_joint]) ^ set(model.supports[hand.parent_joint]))
        if any(model.names[j] in group_joints for j in between):
            continue  # the group moves the link relative to the hand's grasp frame
        for torso, base in ((True, True), (True, False), (False, True), (False, False)):
            chain = kinematics.chain(side, use_torso=torso, use_base=base)
            if set(chain.joints) <= group_joints:
                return side, torso, base
    hands = ", ".join(f"{s} ({h.arm.name})" for s, h in robot.hands.items())
    raise MoveItError(f"no hand of '{robot.name}' moves with link '{link}' while group "
                      f"'{group}' moves, its arm inside the group; hands: {hands}")


def pose_goal(robot: Robot, skills: SkillSet, group: str, q_start: FloatArray,
              goal: PoseGoal, frame_pose: Pose, *, seed: int = 0
              ) -> list[FloatArray] | _Refused:
    """Full configurations that put ``goal.link`` at its target (``frame_pose`` is
    ``T_world_frame`` of the goal's frame): inverse kinematics of the hand the link moves
    with, from the start and from :data:`IK_STARTS` - 1 random starts of the chain.

    Raises:
        MoveItError: a link the robot lacks, or that no hand of the group moves with.
    """
    if not robot.model.existFrame(goal.link):
        raise _where_fail(goal, f"robot '{robot.name}' has no link '{goal.link}'")
    try:
        side, torso, base = _hand_for(robot, group, goal.link)
    except MoveItError as exc:
        raise _where_fail(goal, exc.message) from None
    kinematics = skills.kinematics
    grasp = f"hand.{side}"
    T_link_grasp = kinematics.frame_pose(q_start, goal.link).inverse() \
        @ kinematics.frame_pose(q_start, grasp)
    T_world_target = frame_pose @ goal.T_frame_target
    R = T_world_target.rotation
    T_world_link = Pose(R, T_world_target.translation - R @ goal.offset)
    T_world_grasp = T_world_link @ T_link_grasp
    tolerances = np.asarray(goal.angle_tolerances, dtype=float)
    free = tolerances >= math.pi - 1e-6
    position_only = not goal.orientation or bool(free.all())
    if position_only and np.linalg.norm(T_link_grasp.translation - goal.offset) > 1e-6:
        raise _where_fail(goal, f"a goal with a free orientation on '{goal.link}' is read "
                          f"for the point of hand '{side}''s grasp frame only (give "
                          f"target_point_offset {np.round(T_link_grasp.translation, 4).tolist()}"
                          " or an orientation)")
    # the grasp frame's tolerances, so that the link's point meets the goal's: an angle
    # error a moves that point by up to a * lever from where the grasp frame puts it
    lever_vector = T_link_grasp.translation - goal.offset  # link frame
    lever = float(np.linalg.norm(lever_vector))
    position_tolerance: float | FloatArray = goal.position_tolerance
    if not isinstance(position_tolerance, float) and not np.allclose(
            T_link_grasp.rotation, np.eye(3), atol=1e-9):
        position_tolerance = float(np.min(position_tolerance))  # the ball inside the box
    radius = float(np.min(position_tolerance))
    free_axis = None
    if not position_only and free.sum() == 1:
        axis = np.eye(3)[int(np.flatnonzero(free)[0])]
        off_axis = lever_vector - float(lever_vector @ axis) * axis
        if np.linalg.norm(off_axis) <= 1e-6:  # turning about it leaves the point where it is
            free_axis = T_link_grasp.rotation.T @ axis
        angle = float(np.min(tolerances[~free]))
    else:
        angle = float(np.min(tolerances))
    if lever > 1e-9 and not position_only:
        position_tolerance = (position_tolerance / 2.0 if isinstance(position_tolerance, float)
                              else np.asarray(position_tolerance) / 2.0)
        angle = min(angle, radius / (2.0 * lever))
    target = PoseTarget(T_world_grasp, position_only=position_only,
                        position_tolerance=position_tolerance,
                        angle_tolerance=max(angle, 1e-5), free_axis=free_axis)
    chain = kinematics.chain(side, use_torso=torso, use_base=base)  # type: ignore[attr-defined]
    indices = [_index(robot)[j] for j in chain.joints]
    rng = np.random.default_rng(seed)
    solutions: list[FloatArray] = []
    last_reason = ""
    for attempt in range(IK_STARTS):
        q0 = np.array(q_start, dtype=float)
        if attempt:
            moving = [i for i in indices if i not in robot.root_indices]
            q0[moving] = rng.uniform(robot.sample_lower[moving], robot.sample_upper[moving])
        result = kinematics.solve(side, target, q0, use_torso=torso, use_base=base,
                                  seed=seed + attempt, max_restarts=4)
        if result.ok and _meets(kinematics, result.q, goal, T_world_target, free_axis):
            if not any(np.allclose(result.q, s, atol=1e-3) for s in solutions):
                solutions.append(result.q)
        elif result.ok:
            last_reason = (f"a solution for hand '{side}' left '{goal.link}' outside the "
                           "goal's tolerances")
        else:
            last_reason = result.reason
            if attempt == 0 and result.status.value == "out-of-reach":
                break
    if not solutions:
        return _Refused(PlanStatus.NO_IK_SOLUTION, f"no inverse-kinematics solution puts "
                        f"'{goal.link}' at its goal: {last_reason}")
    return solutions


def _meets(kinematics: object, q: FloatArray, goal: PoseGoal, T_world_target: Pose,
           free_axis: FloatArray | None) -> bool:
    """Whether ``goal.link``'s point is in the goal's region at ``q``, and, unless the
    rotation is partly free, its orientation within each axis's tolerance (as a rotation
    vector in the target's axes, MoveIt's ``ROTATION_VECTOR``).
    """
    T = kinematics.frame_pose(q, goal.link)  # type: ignore[attr-defined]
    error = T_world_target.rotation.T @ (T.apply(goal.offset) - T_world_target.translation)
    tolerance = goal.position_tolerance
    if isinstance(tolerance, float):
        if float(np.linalg.norm(error)) > tolerance + 1e-9:
            return False
    elif np.any(np.abs(error) > np.asarray(tolerance) + 1e-9):
        return False
    if not goal.orientation or free_axis is not None:
        return True
    from scipy.spatial.transform import Rotation

    rotvec = Rotation.from_matrix(T_world_target.rotation.T @ T.rotation).as_rotvec()
    tolerances = np.asarray(goal.angle_tolerances, dtype=float)
    return bool(np.all(np.abs(rotvec) <= tolerances + 1e-9))


def resolve_planner(name: str, where: object = None) -> str:
    """Our planner for a MoveIt ``planner_id`` (``RRTConnect``, ``RRTConnectkConfigDefault``,
    ``geometric::RRTConnect``); empty: ``RRTConnect``.
    """
    if not name:
        return "RRTConnect"
    plain = name.split("::")[-1].removesuffix("kConfigDefault")
    if plain not in PLANNERS:
        message = f"unknown planner '{name}'; known: {', '.join(PLANNERS)}"
        fail = getattr(where, "fail", None)
        raise fail(message) if fail is not None else MoveItError(message)
    return plain


def plan_goals(robot: Robot, skills: SkillSet, state: WorldState, group: str,
               goal_sets: Sequence[GoalSet], *, planner: str = "RRTConnect",
               time_budget: float = DEFAULT_PLANNING_TIME, ignore: Sequence[Ignore] = (),
               frames: dict[str, Pose] | None = None, seed: int = 0) -> Plan:
    """A path of ``group`` from ``state.q`` to any of the goal sets.

    A start outside the joint limits, goals outside them, unreachable or in collision come
    back as a :class:`Plan` with that status; the goals that can be reached go to the
    planner together (a goal set: it connects to any).

    Raises:
        MoveItError: a goal that names a joint or link the robot (or the group) lacks.
    """
    t0, b0 = time.perf_counter(), time.process_time()
    if group not in robot.groups:
        raise MoveItError(f"robot '{robot.name}' has no group '{group}'; known: "
                          f"{', '.join(sorted(robot.groups))}{_close(group, list(robot.groups))}")
    g = robot.group(group)
    resolve = goal_frames(robot, state, frames)

    def refused(status: PlanStatus, reason: str) -> Plan:
        return Plan(status, g.name, g.joints, np.zeros((0, g.size)), time.perf_counter() - t0,
                    planner, reason, processor_time=time.process_time() - b0)

    q = state.q
    bad = [f"{g.joints[j]} {q[i]:.4f} outside [{robot.lower[i]:.4f}, {robot.upper[i]:.4f}]"
           for j, i in enumerate(g.q_indices)
           if not robot.lower[i] - LIMIT_SLACK <= q[i] <= robot.upper[i] + LIMIT_SLACK]
    if bad:
        return refused(PlanStatus.START_OUT_OF_LIMITS,
                       f"the start is outside the joint limits: {'; '.join(bad)}")
    goals: list[FloatArray] = []
    refusals: list[_Refused] = []
    for i, goal_set in enumerate(goal_sets):
        found: FloatArray | list[FloatArray] | _Refused
        if goal_set.pose is not None:
            frame = resolve(goal_set.pose.frame_id)
            if frame is None:
                raise unknown_frame(goal_set.pose.frame_id, goal_set.pose.frame_where,
                                    ["an object of the scene ('id' or 'id/subframe')"])
            found = pose_goal(robot, skills, group, q, goal_set.pose, frame, seed=seed + i)
        else:
            found = joint_goal(robot, group, q, goal_set.joints)
        if isinstance(found, _Refused):
            refusals.append(found)
        elif isinstance(found, list):
            goals.extend(found)
        else:
            goals.append(found)
    if not goals:
        return refused(refusals[0].status, "; ".join(r.reason for r in refusals))
    plan = skills.planner.plan(state, group, goals, planner=planner, time_budget=time_budget,
                               ignore=ignore)
    # the times of the whole request: the inverse kinematics of pose goals too
    return replace(plan, planning_time=time.perf_counter() - t0,
                   processor_time=time.process_time() - b0)


__all__ = ["DEFAULT_PLANNING_TIME", "IK_STARTS", "allowed_objects", "apply_state",
           "frame_resolver", "goal_frames", "joint_goal", "moveit_standing", "moveit_state",
           "place_root", "plan_goals", "pose_goal", "resolve_planner", "root_link"]
