"""The Python API: put a robot in a scene, run a task program on it, plan a motion."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from taskmatrix.backends import BackendError, check_backend
from taskmatrix.bundled import example_names, file_or_example
from taskmatrix.errors import SceneError
from taskmatrix.runtime.executor import Executor, RunResult
from taskmatrix.skills.interfaces import Backend, SkillSet
from taskmatrix.skills.types import Ignore, PathValidation, Plan
from taskmatrix.tasks.base import TaskProgram
from taskmatrix.world.moveit import GoalSet, JointGoal, MotionRequest, PoseGoal, RobotStateSpec
from taskmatrix.world.state import WorldState


def scene_path(name_or_path: str) -> Path:
    """A scene file from a path, or the name of a bundled example scene (``living_room``)."""
    found = file_or_example("scenes", name_or_path)
    if found is not None:
        return found
    known = ", ".join(example_names("scenes"))
    raise SceneError(f"no scene file '{name_or_path}'; example scenes: {known}")


@dataclass
class World:
    """A robot in a scene: the world state, the robot's skill set, and where it stands.

    ``standing`` (from :meth:`load`) is a
    :class:`~taskmatrix.skills.pinocchio.placement.Standing`: the scene's spot for the
    robot and the one it took (the nearest collision-free one, when the scene's was in
    collision), or None for a world put together by hand.
    """

    state: WorldState
    skills: SkillSet
    standing: Any = None
    robot: Any = None  # the Robot, when loaded by World.load
    allowed: tuple[Ignore, ...] = ()
    """What a MoveIt scene's allowed collision matrix lets touch the robot: objects allowed
    to touch every link (left out of the checks) and (object, link) pairs."""
    frames: dict[str, Any] = field(default_factory=dict)
    """A MoveIt scene's ``fixed_frame_transforms``: ``T_world_frame`` by name, for goals."""
    backend: str = "kinematic"
    """What moves the robot under the tasks (:data:`~taskmatrix.backends.BACKENDS`):
    :func:`make_backend` makes it."""

    @staticmethod
    def load(robot: str, scene: str, *, seed: int = 0, backend: str = "kinematic") -> World:
        """Load a bundled robot (or a profile path) into a scene file (or example name).

        ``backend`` is what will move the robot when a program runs in the world
        (``kinematic``, the default, or ``mujoco``; see ``docs/backends.md``); an unknown
        name is a :class:`~taskmatrix.backends.BackendError` naming the choices, raised
        before anything loads.

        The scene is checked as ``taskmatrix check`` checks it: a field that is wrong, or
        things that overlap, float or stand outside its bounds, are a ``SceneError``. A
        MoveIt ``PlanningScene`` (YAML or JSON, see ``docs/planning.md``) is read too: the
        robot then stands where its ``robot_state`` says (``standing``), never moved to a
        free spot.
        """
        from taskmatrix.robot.model import load_robot
        from taskmatrix.skills.pinocchio import make_skills
        from taskmatrix.skills.pinocchio.scene_check import load_checked_scene
        from taskmatrix.skills.pinocchio.world import place
        from taskmatrix.world.moveit import is_planning_scene, load_planning_scene

        check_backend(backend)
        r = load_robot(robot)
        path = scene_path(scene)
        if is_planning_scene(path):
            from taskmatrix.skills.pinocchio.moveit import (
                allowed_objects,
                moveit_standing,
                moveit_state,
            )

            moveit = load_planning_scene(path)
            state, frames = moveit_state(r, moveit)
            return World(state, make_skills(r, seed=seed), moveit_standing(r, moveit, state),
                         r, allowed_objects(r, moveit), frames, backend)
        state, standing = place(r, load_checked_scene(path))
        return World(state, make_skills(r, seed=seed), standing, r, backend=backend)


def make_backend(world: World) -> Backend:
    """The backend named by ``world.backend``, on the world's state (changed in place).

    ``kinematic``: :class:`~taskmatrix.backends.kinematic.KinematicBackend`; ``mujoco``:
    :class:`~taskmatrix.backends.mujoco.MujocoBackend` on the MuJoCo model of the world's
    robot and scene (:func:`~taskmatrix.backends.mujoco.build`), which needs a world from
    :meth:`World.load` (it knows its robot).

    Raises:
        BackendError: an unknown backend name (naming the choices), or ``mujoco`` for a
            world without its robot.
    """
    from taskmatrix.backends.kinematic import KinematicBackend

    check_backend(world.backend)
    skills = world.skills
    if world.backend == "kinematic":
        return KinematicBackend(world.state, skills.body, skills.kinematics)
    if world.robot is None:
        raise BackendError("the mujoco backend needs a world from World.load (it builds "
                           "the robot's model)")
    from taskmatrix.backends.mujoco import MujocoBackend, build

    return MujocoBackend(world.state, skills.body, skills.kinematics,
                         build(world.robot, world.state))


def run(program: TaskProgram, world: World, *, dt: float = 0.01, max_time: float = 120.0,
        record: bool = True, planning_time: str = "free") -> RunResult:
    """Run ``program`` in ``world`` (its state changes in place) until it ends.

    ``planning_time``: ``free`` (planning takes no simulated time: a seed gives one trace)
    or ``charged`` (it takes the processor time it took, and the world goes on meanwhile:
    :mod:`taskmatrix.runtime.deliberation`). Returns a
    :class:`~taskmatrix.runtime.executor.RunResult`: status, reason, the kind of the failure,
    the messages, the trace and per-task durations.
    """
    executor = Executor(world.state, world.skills.body, world.skills, dt=dt, record=record,
                        planning_time=planning_time, backend=make_backend(world))
    return executor.run(program, max_time=max_time)


Goal = Mapping[str, float] | Sequence[float] | np.ndarray | JointGoal | PoseGoal
"""A goal of :func:`plan`: joint values by name, the group's joint values in order (or a
full configuration), :class:`~taskmatrix.world.moveit.JointGoal` s, or a
:class:`~taskmatrix.world.moveit.PoseGoal` on a link."""


def _goal_set(world: World, group: str, goal: Any) -> GoalSet:
    if isinstance(goal, PoseGoal):
        return GoalSet((), goal, None)
    if isinstance(goal, JointGoal):
        return GoalSet((goal,), None, None)
    if isinstance(goal, Mapping):
        return GoalSet(tuple(JointGoal(str(k), float(v)) for k, v in goal.items()), None, None)
    items = list(goal)
    if items and all(isinstance(x, JointGoal) for x in items):
        return GoalSet(tuple(items), None, None)
    values = np.asarray(items, dtype=float)
    g = world.robot.group(group)
    if values.shape == (world.robot.nq,):
        values = values[g.q_indices]
    if values.shape != (g.size,):
        from taskmatrix.errors import PlanningError

        raise PlanningError(f"a joint goal of group '{group}' has {g.size} values (or "
                            f"{world.robot.nq}, a full configuration); got {values.shape}")
    return GoalSet(tuple(JointGoal(n, float(v)) for n, v in zip(g.joints, values, strict=True)),
                   None, None)


def plan(world: World, group: str, start: Mapping[str, float] | np.ndarray | None = None,
         goal: Goal | Sequence[Goal] = (), *, time_budget: float = 5.0,
         planner: str = "RRTConnect", seed: int = 0) -> Plan:
    """A collision-free path of ``group`` from ``start`` to ``goal`` in ``world``.

    Args:
        world: a world from :meth:`World.load` (a taskmatrix scene or a MoveIt one).
        group: the group to move (``arm_torso``, ``r_arm``, ...).
        start: joint values by name, or a full configuration (nq,); None: the world's.
        goal: a joint goal (a mapping, the group's values, ``JointGoal`` s) or a
            ``PoseGoal`` on a link; a list of goals ``[goal, goal]`` is any of them.
        time_budget: processor seconds for the planner.
        planner: an OMPL planner (``RRTConnect``, ``RRTstar``, ...).
        seed: seeds the inverse kinematics' random starts of a pose goal.

    Returns:
        A :class:`~taskmatrix.skills.types.Plan`: ``solved`` with the path, or why not as
        its status (``start-out-of-limits``, ``goal-out-of-limits``, ``no-ik-solution``,
        ``start-in-collision``, ``goal-in-collision``, ``time-budget-exhausted``,
        ``path-not-certified``) and reason. Every edge of a solved path is proved
        collision-free (:func:`validate_path` passes it).
        The world's state is not changed.

    Raises:
        MoveItError: a group, joint or link the robot lacks (bad input, not a failure).
    """
    from dataclasses import replace as replace_state

    from taskmatrix.skills.pinocchio.moveit import apply_state, plan_goals

    if world.robot is None:
        from taskmatrix.errors import PlanningError

        raise PlanningError("plan needs a world from World.load (it knows its robot)")
    state = world.state
    if start is not None:
        if isinstance(start, Mapping):
            from taskmatrix.world.moveit import JointValue

            spec = RobotStateSpec(tuple(JointValue(str(k), float(v)) for k, v in start.items()))
            q = apply_state(world.robot, state.q, spec)
        else:
            q = np.asarray(start, dtype=float).reshape(world.robot.nq)
        state = replace_state(state, q=q)
    goals: list[Any]
    if isinstance(goal, PoseGoal | JointGoal | Mapping | np.ndarray):
        goals = [goal]
    else:
        items = list(goal)
        one = not items or all(isinstance(x, int | float | JointGoal) for x in items)
        goals = [items] if one else items
    sets = [_goal_set(world, group, g) for g in goals]
    if not sets:
        from taskmatrix.errors import PlanningError

        raise PlanningError("plan needs a goal")
    return plan_goals(world.robot, world.skills, state, group, sets, planner=planner,
                      time_budget=time_budget, ignore=world.allowed, frames=world.frames,
                      seed=seed)


def plan_request(world: World, request: MotionRequest, *, seed: int = 0) -> Plan:
    """Plan a MoveIt ``MotionPlanRequest`` (:func:`~taskmatrix.world.moveit.load_motion_request`)
    in ``world``: its start state over the world's, any of its goal sets, its planner and
    ``allowed_planning_time`` (processor seconds; MoveIt's 5 s when 0).

    Raises:
        MoveItError: a group, joint, link, frame or planner the robot or taskmatrix lacks,
            naming the request's file, line and field.
    """
    from dataclasses import replace as replace_state

    from taskmatrix.skills.pinocchio.moveit import (
        DEFAULT_PLANNING_TIME,
        apply_state,
        plan_goals,
        resolve_planner,
    )

    robot = world.robot
    if request.group not in robot.groups:
        from taskmatrix.skills.pinocchio.moveit import _close

        raise request.group_where.fail(
            f"robot '{robot.name}' has no group '{request.group}'"
            f"{_close(request.group, list(robot.groups))}; known: "
            f"{', '.join(sorted(robot.groups))}")
    planner = resolve_planner(request.planner_id, request.planner_where)
    q = apply_state(robot, world.state.q, request.start_state)
    state = replace_state(world.state, q=q)
    budget = request.allowed_planning_time or DEFAULT_PLANNING_TIME
    return plan_goals(robot, world.skills, state, request.group, request.goals,
                      planner=planner, time_budget=budget, ignore=world.allowed,
                      frames=world.frames, seed=seed)


def validate_path(world_or_checker: Any, group: str, path: Any) -> PathValidation:
    """Whether every edge of ``path`` is proved collision-free, not only sampled.

    Each edge, the straight line in joint space between two waypoints as given, is proved
    free by distance bounds (:mod:`taskmatrix.skills.pinocchio.certify`): the clearance of
    every pair the collision check examines (the group's links against the scene, held
    objects and the rest of the body, less the SRDF's disabled pairs) against how far any
    point of the pair can move along the edge, the edge bisected where that is not enough.
    No resolution of sampling can find a collision on a certified path.

    Args:
        world_or_checker: a :class:`World` (its state, what the hands hold, less the
            objects a MoveIt scene allows to touch the robot), or a checker of the collision
            skill (``world.skills.collision.checker(state, group=...)``), whose world it is.
        group: the group the path moves (its joints are the path's columns).
        path: waypoints (N, k) of the group's joints in order, or full configurations
            (N, nq); the other joints stay at the world's state.

    Returns:
        A :class:`~taskmatrix.skills.types.PathValidation`: ``certified``, else the first
        edge not proved, the configuration there, whether it is in collision, the pair.

    Raises:
        PlanningError: the group is unknown, or the path's shape fits neither the group nor
            the robot.
    """
    from taskmatrix.errors import PlanningError
    from taskmatrix.skills.pinocchio.certify import validate_checked
    from taskmatrix.skills.pinocchio.collision import PinocchioChecker

    if isinstance(world_or_checker, PinocchioChecker):
        checker = world_or_checker
        robot = checker.robot
    elif isinstance(world_or_checker, World) and world_or_checker.robot is not None:
        robot = world_or_checker.robot
        if group not in robot.groups:
            raise PlanningError(f"robot '{robot.name}' has no group '{group}'; known: "
                                f"{', '.join(sorted(robot.groups))}")
        made = world_or_checker.skills.collision.checker(
            world_or_checker.state, group=group, ignore=list(world_or_checker.allowed))
        if not isinstance(made, PinocchioChecker):
            raise PlanningError("validate_path certifies with the Pinocchio collision skill's "
                                f"checker, not {type(made).__name__}")
        checker = made
    else:
        raise PlanningError("validate_path takes a World from World.load or a collision "
                            f"checker, not {type(world_or_checker).__name__}")
    if group not in robot.groups:
        raise PlanningError(f"robot '{robot.name}' has no group '{group}'; known: "
                            f"{', '.join(sorted(robot.groups))}")
    g = robot.group(group)
    waypoints = np.asarray(path, dtype=float)
    if waypoints.ndim != 2 or waypoints.shape[1] not in (g.size, robot.nq) or not len(
            waypoints):
        raise PlanningError(f"a path of group '{group}' has shape (N, {g.size}) or (N, "
                            f"{robot.nq}), N >= 1; got {waypoints.shape}")
    if waypoints.shape[1] == robot.nq:
        waypoints = waypoints[:, g.q_indices]
    held = sorted(set(np.asarray(g.q_indices).tolist()) - set(checker.q_indices.tolist()))
    if held:
        names = [robot.coordinate_names[i] for i in held]
        raise PlanningError(f"the checker holds {', '.join(names)} of group '{group}' fixed "
                            f"(it was made for group '{checker.group}'): make it for "
                            f"'{group}', or pass the world")
    return validate_checked(checker, waypoints, np.asarray(g.q_indices))
