"""Hard planning problems the project generates: shelves, cages, under a table, narrow passages.

For a robot and a family, :func:`generate` draws scenes around its hand's reach and goals in
them, and writes each scene as a MoveIt ``PlanningScene`` and each problem as a
``MotionPlanRequest`` (a start state and a joint goal of the group) beside it, in the layout
``bench planning --moveit DIR`` reads (:func:`moveit_problems`): one directory a scene,
``scene.yaml`` and ``request_NN.yaml``. A user opens them with ``taskmatrix plan --robot R
--scene DIR/scene.yaml --request DIR/request_00.yaml`` or ``taskmatrix view``.

Nothing is per robot: every size comes from the robot's kinematics and geometry
(:func:`reach_of`):

- the **shoulder**: the world position of the arm group's first joint at rest;
- the **reach**: the 95th percentile of the grasp frame's distance from the shoulder over
  random configurations of the arm (uniform within the limits);
- the **hand's radius**: the farthest point of the hand's collision geometry (every geometry
  on the hand's joint and below it: fingers, palm) from the grasp frame, by their bounding
  balls, with the hands as they are at rest; and its **width**: the diameter of the
  cylinder about the approach axis through the grasp frame that holds that geometry.

A scene is built in a frame ``F`` at a target point ``P`` of the hand: ``P`` is the shoulder
plus ``frac * reach`` along a direction a little to the hand's side and below the
horizontal (the ranges per family: :data:`PLACEMENT`); ``F``'s x axis is the direction the
hand goes in (horizontal, away from the robot; straight down for a cage open on top), its z
axis up (for the top-open cage: horizontal). The families:

- ``shelf``: a shelf unit of 2 x 2 compartments, each ``2 r + gap`` high (``r`` the hand's
  radius, gap 4 to 10 cm) and ``2 r + 6..16 cm`` wide, boards 2 cm thick above and below
  every compartment, sides between them and a back; the front ``f`` (3 to 10 cm) before ``P``.
  Goals in any compartment.
- ``cage``: one box, five sides closed, open towards the robot (three scenes in four) or on
  top; inner size ``2 r + 3..8 cm``. Goals inside it.
- ``under_table``: a table top (4 cm thick, 0.6 to 0.9 m deep, 0.8 to 1.2 m wide) whose
  underside is ``r + 2..8 cm`` above ``P`` and whose near edge is 5 to 20 cm before it, on
  four legs. Goals under it.
- ``narrow_passage``: a wall across the way, 1 m wide, 8 to 20 cm deep, with a horizontal
  slot through it ``w + 2..5 cm`` high (``w`` the hand's width), ending 2 to 10 cm before
  ``P``. Goals past the wall, in line with the slot.

Each goal is a target of the hand's grasp frame (a point of the family's goal region, its
approach axis along ``F``'s x, free to turn about it), solved by the kinematics skill's
inverse kinematics of arm + torso from the rest posture (seeded), kept when it is solved,
within the limits and free of collision by the collision skill's exact check; otherwise it
is **redrawn** (another point), and a scene whose robot collides at rest, or whose goals
cannot be found in :data:`GOAL_ATTEMPTS` draws each, is redrawn whole. The counts are
reported (``goals_redrawn``, ``scenes_redrawn``). A scene has :data:`GOALS_PER_SCENE` goals
and :data:`PROBLEMS_PER_SCENE` problems: from the rest posture to each goal, and from one
goal to another (out of one compartment into the next). The group is ``<side>_arm_torso``,
the hand's arm and the torso (the arm alone on the Panda).

Determinism: the same robot, family, count and seed give the same files, byte for byte.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import yaml

from taskmatrix.errors import InputError
from taskmatrix.robot.model import Robot, load_robot
from taskmatrix.skills.pinocchio.collision import PinocchioCollision
from taskmatrix.skills.pinocchio.kinematics import PinocchioKinematics
from taskmatrix.skills.pinocchio.moveit import (
    allowed_objects,
    apply_state,
    joint_goal,
    moveit_state,
    place_root,
    pose_goal,
)
from taskmatrix.skills.types import IKStatus, PoseTarget
from taskmatrix.world.moveit import (
    MotionRequest,
    is_planning_scene,
    load_motion_request,
    load_planning_scene,
)
from taskmatrix.world.pose import FloatArray, Pose
from taskmatrix.world.state import WorldState

FAMILIES = ("shelf", "cage", "under_table", "narrow_passage")
ROBOTS = ("talos", "g1", "panda")
GOALS_PER_SCENE = 3
PROBLEMS_PER_SCENE = 5
"""Per scene: rest to each of the 3 goals, goal 0 to goal 1, goal 1 to goal 2."""
GOAL_ATTEMPTS = 12
"""Draws of one goal before its scene is redrawn."""
SCENE_ATTEMPTS = 40
"""Draws of one scene before the generator gives up (an InputError naming robot and family)."""
IK_RESTARTS = 8
BOARD = 0.02
"""Metres: the thickness of shelf boards, cage walls and the passage's boards."""
PLACEMENT = {  # (reach fraction, elevation in degrees, side angle in degrees) ranges
    "shelf": ((0.55, 0.8), (-30.0, 10.0), (-5.0, 35.0)),
    "cage": ((0.55, 0.8), (-35.0, 0.0), (-5.0, 35.0)),
    "cage_top": ((0.5, 0.75), (-55.0, -25.0), (0.0, 35.0)),
    "under_table": ((0.55, 0.8), (-60.0, -30.0), (-5.0, 30.0)),
    "narrow_passage": ((0.6, 0.85), (-25.0, 5.0), (-5.0, 30.0)),
}
"""Where the target point ``P`` is drawn: a fraction of the reach from the shoulder, an
elevation below (-) or above the horizontal, and an angle towards the hand's side."""


@dataclass(frozen=True)
class Reach:
    """What the scenes are sized and placed by (see the module's docstring)."""

    side: str
    group: str
    shoulder: FloatArray
    reach: float
    hand_radius: float
    hand_width: float
    approach: FloatArray  # the hand's approach axis, in the grasp frame


@dataclass(frozen=True)
class Problem:
    """A generated problem: its scene and request files, the start and the goal (group)."""

    robot: str
    family: str
    scene: Path
    request: Path
    start_kind: str  # "rest" or "goal"
    start: FloatArray
    goal: FloatArray


@dataclass
class HardSet:
    """One robot's problems of one family, and how many draws were redrawn."""

    robot: str
    family: str
    group: str
    problems: list[Problem] = field(default_factory=list)
    scenes: int = 0
    scenes_redrawn: int = 0
    goals_redrawn: int = 0


def q_at_origin(robot: Robot) -> FloatArray:
    """The rest configuration with the root at the world's origin, as a MoveIt scene with no
    ``robot_state`` puts it."""
    return place_root(robot, robot.q_rest, 0.0, 0.0, 0.0)


def _hand_joints(robot: Robot, parent: int) -> set[int]:
    model = robot.model
    out = {parent}
    for j in range(1, model.njoints):
        k = j
        while k > 0:
            if k == parent:
                out.add(j)
                break
            k = int(model.parents[k])
    return out


def reach_of(robot: Robot, kinematics: PinocchioKinematics, seed: int = 0) -> Reach:
    """The robot's shoulder, reach and hand sizes (the module's docstring says how)."""
    side = "right" if "right" in robot.hands else next(iter(robot.hands))
    hand = robot.hand(side)
    q = q_at_origin(robot)
    model, data = robot.model, robot.model.createData()
    pin.forwardKinematics(model, data, q)
    arm = robot.group(hand.arm.name)
    first = int(model.getJointId(arm.joints[0]))
    shoulder = np.array(data.oMi[first].translation)
    rng = np.random.default_rng(seed)
    dist = []
    for _ in range(400):
        x = np.array(q)
        x[arm.q_indices] = rng.uniform(robot.sample_lower[arm.q_indices],
                                       robot.sample_upper[arm.q_indices])
        dist.append(np.linalg.norm(kinematics.hand_pose(x, side).translation - shoulder))
    T_grasp = kinematics.hand_pose(q, side)
    joints = _hand_joints(robot, hand.parent_joint)
    gd = pin.GeometryData(robot.collision_model)
    pin.updateGeometryPlacements(model, data, robot.collision_model, gd, q)
    axis = T_grasp.rotation @ np.asarray(hand.approach_axis, dtype=float)
    radius = width = 0.0
    for i, go in enumerate(robot.collision_model.geometryObjects):
        if int(go.parentJoint) not in joints:
            continue
        geom = go.geometry
        geom.computeLocalAABB()
        centre = gd.oMg[i].act(np.asarray(geom.aabb_center)) - T_grasp.translation
        r = float(geom.aabb_radius)
        radius = max(radius, float(np.linalg.norm(centre)) + r)
        across = centre - axis * float(centre @ axis)
        width = max(width, 2 * (float(np.linalg.norm(across)) + r))
    return Reach(side, f"{side}_arm_torso", shoulder, float(np.percentile(dist, 95)), radius,
                 width, np.asarray(hand.approach_axis, dtype=float))


# -- geometry -----------------------------------------------------------------------------------

BoxSpec = tuple[str, FloatArray, FloatArray]
"""A box: its name, full sizes (3,) and centre (3,), in the scene's frame F."""


def _frame(reach: Reach, family: str, rng: np.random.Generator) -> tuple[str, FloatArray,
                                                                           FloatArray]:
    """The variant (``cage_top`` for a cage open on top), the frame's rotation R (columns:
    F's axes in the world) and the target point P."""
    variant = family
    if family == "cage" and rng.uniform() < 0.25:
        variant = "cage_top"
    (f0, f1), (e0, e1), (s0, s1) = PLACEMENT[variant]
    frac, elev, side = rng.uniform(f0, f1), rng.uniform(e0, e1), rng.uniform(s0, s1)
    sign = -1.0 if reach.side == "right" else 1.0
    azimuth = math.radians(sign * side)
    e = math.radians(elev)
    d = np.array([math.cos(e) * math.cos(azimuth), math.cos(e) * math.sin(azimuth), math.sin(e)])
    P = reach.shoulder + frac * reach.reach * d
    heading = np.array([math.cos(azimuth), math.sin(azimuth), 0.0])
    lateral = np.array([-heading[1], heading[0], 0.0])
    up = np.array([0.0, 0.0, 1.0])
    if variant == "cage_top":  # into the box: down; F's z: the heading
        R = np.column_stack([-up, lateral, np.cross(-up, lateral)])
    else:
        R = np.column_stack([heading, lateral, up])
    return variant, R, P


def _shelf(r: float, w: float, rng: np.random.Generator
           ) -> tuple[list[BoxSpec], list[FloatArray]]:
    H = w + rng.uniform(0.03, 0.08)
    W = w + rng.uniform(0.05, 0.14)
    f = rng.uniform(0.03, 0.10)
    D = f + 1.5 * r + rng.uniform(0.03, 0.10)
    t = BOARD
    ys = sorted([0.0, rng.choice([-1.0, 1.0]) * (W + t)])
    zs = sorted([0.0, rng.choice([-1.0, 1.0]) * (H + t)])
    x = -f + D / 2
    width, height = 2 * W + 3 * t, 2 * H + 3 * t
    yc, zc = float(np.mean(ys)), float(np.mean(zs))
    boxes: list[BoxSpec] = []
    for k, z in enumerate([zs[0] - (H + t) / 2, zs[0] + (H + t) / 2, zs[1] + (H + t) / 2]):
        boxes.append((f"board_{k}", np.array([D, width, t]), np.array([x, yc, z])))
    for k, y in enumerate([ys[0] - (W + t) / 2, ys[0] + (W + t) / 2, ys[1] + (W + t) / 2]):
        boxes.append((f"side_{k}", np.array([D, t, height]), np.array([x, y, zc])))
    boxes.append(("back", np.array([t, width, height]), np.array([-f + D + t / 2, yc, zc])))
    room_y, room_z = max(0.0, W - w) * 0.25, max(0.0, H - w) * 0.25
    centres = [np.array([0.0, y, z]) for y in ys for z in zs]
    return boxes, [c + np.array([0.0, rng.uniform(-room_y, room_y), rng.uniform(-room_z, room_z)])
                   for c in centres for _ in range(GOAL_ATTEMPTS)]


def _cage(r: float, w: float, rng: np.random.Generator
          ) -> tuple[list[BoxSpec], list[FloatArray]]:
    inner = w + rng.uniform(0.03, 0.07)
    f = rng.uniform(0.03, 0.08)
    D = f + 1.5 * r + rng.uniform(0.02, 0.08)
    t = BOARD
    x = -f + D / 2
    outer = inner + 2 * t
    boxes: list[BoxSpec] = [
        ("top", np.array([D, outer, t]), np.array([x, 0.0, (inner + t) / 2])),
        ("bottom", np.array([D, outer, t]), np.array([x, 0.0, -(inner + t) / 2])),
        ("left", np.array([D, t, inner]), np.array([x, (inner + t) / 2, 0.0])),
        ("right", np.array([D, t, inner]), np.array([x, -(inner + t) / 2, 0.0])),
        ("back", np.array([t, outer, outer]), np.array([-f + D + t / 2, 0.0, 0.0])),
    ]
    room = max(0.0, inner - w) * 0.25
    return boxes, [np.array([rng.uniform(0.0, 0.02), rng.uniform(-room, room),
                             rng.uniform(-room, room)]) for _ in range(3 * GOAL_ATTEMPTS)]


def _under_table(w: float, P_z: float, rng: np.random.Generator
                 ) -> tuple[list[BoxSpec], list[FloatArray]]:
    depth, width = rng.uniform(0.6, 0.9), rng.uniform(0.8, 1.2)
    under = w / 2 + rng.uniform(0.02, 0.08)
    f = rng.uniform(0.05, 0.20)
    x = -f + depth / 2
    y = rng.uniform(-0.2, 0.2)
    boxes: list[BoxSpec] = [("top", np.array([depth, width, 0.04]),
                             np.array([x, y, under + 0.02]))]
    floor = -P_z
    leg = under - floor
    if leg > 0.05:
        for k, (dx, dy) in enumerate([(-1, -1), (-1, 1), (1, -1), (1, 1)]):
            boxes.append((f"leg_{k}", np.array([0.05, 0.05, leg]),
                          np.array([x + dx * (depth / 2 - 0.03), y + dy * (width / 2 - 0.03),
                                    floor + leg / 2])))
    return boxes, [np.array([rng.uniform(0.0, 0.15), rng.uniform(-0.25, 0.25),
                             rng.uniform(-0.10, 0.0)]) for _ in range(3 * GOAL_ATTEMPTS)]


def _passage(w: float, rng: np.random.Generator) -> tuple[list[BoxSpec], list[FloatArray]]:
    slot = w + rng.uniform(0.02, 0.05)
    depth = rng.uniform(0.08, 0.20)
    f = rng.uniform(0.02, 0.10)
    x = -f - depth / 2
    span = 0.6
    boxes: list[BoxSpec] = [
        ("board_low", np.array([depth, 1.0, span]), np.array([x, 0.0, -slot / 2 - span / 2])),
        ("board_high", np.array([depth, 1.0, span]), np.array([x, 0.0, slot / 2 + span / 2])),
    ]
    return boxes, [np.array([rng.uniform(0.0, 0.06), rng.uniform(-0.15, 0.15),
                             rng.uniform(-0.01, 0.01)]) for _ in range(3 * GOAL_ATTEMPTS)]


def draw_scene(reach: Reach, family: str, rng: np.random.Generator
               ) -> tuple[str, list[BoxSpec], list[tuple[FloatArray, FloatArray]], FloatArray]:
    """One scene of ``family``: its variant, boxes in the world (name, sizes, centre) with
    the rotation they share (F's), and the goal targets to try in order (point, rotation)."""
    variant, R, P = _frame(reach, family, rng)
    if family == "shelf":
        boxes, points = _shelf(reach.hand_radius, reach.hand_width, rng)
    elif family == "cage":
        boxes, points = _cage(reach.hand_radius, reach.hand_width, rng)
    elif family == "under_table":
        boxes, points = _under_table(reach.hand_width, float(P[2]), rng)
    elif family == "narrow_passage":
        boxes, points = _passage(reach.hand_width, rng)
    else:
        raise InputError(f"unknown family '{family}'; known: {', '.join(FAMILIES)}")
    order = rng.permutation(len(points))
    world = [(name, size, P + R @ centre) for name, size, centre in boxes]
    # the grasp frame's rotation: its approach axis along F's x (free to turn about it)
    a, x = reach.approach / np.linalg.norm(reach.approach), R[:, 0]
    R_target = _align(a, x)
    targets = [(P + R @ points[i], R_target) for i in order]
    return variant, world, targets, R


def _align(a: FloatArray, b: FloatArray) -> FloatArray:
    """A rotation taking unit vector ``a`` onto unit vector ``b``."""
    v, c = np.cross(a, b), float(a @ b)
    if c < -1 + 1e-9:  # opposite: half a turn about any axis perpendicular to a
        p = np.cross(a, [1.0, 0.0, 0.0])
        if np.linalg.norm(p) < 1e-6:
            p = np.cross(a, [0.0, 1.0, 0.0])
        p /= np.linalg.norm(p)
        return 2 * np.outer(p, p) - np.eye(3)
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + K + K @ K / (1 + c)


# -- files ---------------------------------------------------------------------------------------


def _pose_msg(centre: FloatArray, R: FloatArray) -> dict[str, Any]:
    from scipy.spatial.transform import Rotation

    x, y, z, w = (float(v) for v in Rotation.from_matrix(R).as_quat())
    return {"position": {"x": float(centre[0]), "y": float(centre[1]), "z": float(centre[2])},
            "orientation": {"x": x, "y": y, "z": z, "w": w}}


def scene_message(name: str, robot: str, boxes: list[BoxSpec], R: FloatArray) -> dict[str, Any]:
    """A ``moveit_msgs/PlanningScene`` (as a mapping) of the boxes, the robot at rest at the
    world's origin (no ``robot_state``: every joint at the rest posture)."""
    objects = [{"id": box, "header": {"frame_id": "world"}, "pose": _pose_msg(centre, R),
                "primitives": [{"type": 1, "dimensions": [float(v) for v in size]}],
                "primitive_poses": [_pose_msg(np.zeros(3), np.eye(3))], "operation": 0}
               for box, size, centre in boxes]
    return {"name": name, "robot_model_name": robot, "is_diff": False,
            "world": {"collision_objects": objects}}


def request_message(group: str, joints: tuple[str, ...], start: FloatArray, goal: FloatArray,
                    budget: float) -> dict[str, Any]:
    """A ``moveit_msgs/MotionPlanRequest`` (as a mapping): the group from ``start`` to the
    joint goal ``goal``."""
    return {
        "group_name": group, "planner_id": "RRTConnect", "allowed_planning_time": budget,
        "start_state": {"joint_state": {"name": list(joints),
                                        "position": [float(v) for v in start]}},
        "goal_constraints": [{"joint_constraints": [
            {"joint_name": n, "position": float(v), "tolerance_above": 1e-4,
             "tolerance_below": 1e-4, "weight": 1.0} for n, v in zip(joints, goal, strict=True)]}],
    }


def _write(path: Path, message: dict[str, Any], comment: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"# {comment}\n" + yaml.safe_dump(message, sort_keys=False))


# -- generation ---------------------------------------------------------------------------------


def generate(robot_name: str, family: str, count: int, seed: int, out_dir: Path, *,
             budget: float = 1.0, collision: PinocchioCollision | None = None) -> HardSet:
    """At least ``count`` problems of ``family`` for ``robot_name``, written under
    ``out_dir/ROBOT/FAMILY_NN/`` (see the module's docstring), with the redraw counts."""
    if family not in FAMILIES:
        raise InputError(f"unknown family '{family}'; known: {', '.join(FAMILIES)}")
    robot = load_robot(robot_name)
    kinematics = PinocchioKinematics(robot)
    collision = collision or PinocchioCollision(robot)
    reach = reach_of(robot, kinematics, seed)
    g = robot.group(reach.group)
    rng = np.random.default_rng([seed, ROBOTS.index(robot_name) if robot_name in ROBOTS
                                 else len(ROBOTS), FAMILIES.index(family)])
    out = HardSet(robot_name, family, reach.group)
    for stale in sorted((out_dir / robot_name).glob(f"{family}_*/*.yaml")):
        stale.unlink()  # a set written before, of another size: its files would be read too
    scenes_needed = math.ceil(count / PROBLEMS_PER_SCENE)
    attempts = 0
    while out.scenes < scenes_needed:
        attempts += 1
        if attempts > SCENE_ATTEMPTS + scenes_needed:
            raise InputError(f"{robot_name} {family}: {out.scenes_redrawn} scenes redrawn, no "
                             f"more than {out.scenes} of {scenes_needed} found")
        variant, boxes, targets, R = draw_scene(reach, family, rng)
        directory = out_dir / robot_name / f"{family}_{out.scenes:02d}"
        name = f"{robot_name}_{family}_{out.scenes:02d}"
        scene_path = directory / "scene.yaml"
        _write(scene_path, scene_message(name, robot_name, boxes, R),
               f"bench.hard_problems: {robot_name}, {variant}, seed {seed}")
        state, _ = moveit_state(robot, load_planning_scene(scene_path))
        checker = collision.checker(state, group=reach.group)
        if checker.exact_in_collision(state.q):
            out.scenes_redrawn += 1
            scene_path.unlink()
            continue
        goals: list[FloatArray] = []
        tried = 0
        for point, R_target in targets:
            if len(goals) == GOALS_PER_SCENE or tried >= GOAL_ATTEMPTS * GOALS_PER_SCENE:
                break
            tried += 1
            target = PoseTarget(Pose(R_target, point), position_tolerance=2e-3,
                                angle_tolerance=0.05, free_axis=reach.approach)
            ik = kinematics.solve(reach.side, target, state.q, use_torso=True,
                                  seed=int(rng.integers(2**31)), max_restarts=IK_RESTARTS)
            x = ik.q[g.q_indices]
            inside = bool(np.all(x >= robot.lower[g.q_indices])
                          and np.all(x <= robot.upper[g.q_indices]))
            if ik.status != IKStatus.SOLVED or not inside or checker.exact_in_collision(ik.q):
                out.goals_redrawn += 1
                continue
            goals.append(x)
        if len(goals) < GOALS_PER_SCENE:
            out.scenes_redrawn += 1
            for stale in directory.glob("*.yaml"):
                stale.unlink()
            continue
        rest = state.q[g.q_indices]
        pairs = [("rest", rest, goals[0]), ("rest", rest, goals[1]), ("rest", rest, goals[2]),
                 ("goal", goals[0], goals[1]), ("goal", goals[1], goals[2])]
        for k, (kind, start, goal) in enumerate(pairs[:PROBLEMS_PER_SCENE]):
            if len(out.problems) >= count:
                break
            request = directory / f"request_{k:02d}.yaml"
            _write(request, request_message(reach.group, tuple(g.joints), start, goal, budget),
                   f"bench.hard_problems: {robot_name} {family}, from {kind}")
            out.problems.append(Problem(robot_name, family, scene_path, request, kind, start,
                                        goal))
        out.scenes += 1
    return out


# -- reading: a directory of MoveIt scenes and requests --------------------------------------


@dataclass
class LoadedProblem:
    """A request ready to plan: the world state at its start, the group, the goals (the group's
    values; a pose goal's IK solutions) and the objects the scene lets touch the robot."""

    label: str
    robot: Robot
    state: WorldState
    group: str
    goals: list[FloatArray]
    ignore: tuple[str, ...]
    scene: Path
    request: Path
    refused: str = ""  # why no goal: a goal out of limits, no IK solution


def moveit_problems(directory: Path, robots: dict[str, Robot], skills_of: Any
                    ) -> list[LoadedProblem]:
    """Every request under ``directory``: each planning scene (a ``.yaml`` or ``.json`` file
    :func:`~taskmatrix.world.moveit.is_planning_scene` takes for one) with the other ``.yaml``
    and ``.json`` files of its directory as its requests, in name order. The robot is the
    scene's ``robot_model_name`` (a bundled robot or a profile path); ``robots`` caches them,
    ``skills_of(robot)`` gives a robot's skill set (the IK of pose goals).

    Raises:
        InputError: no scene under ``directory``, a scene without requests, or one that does
            not name its robot (a MoveItError: a bad file).
    """
    root = Path(directory)
    if not root.is_dir():
        raise InputError(f"--moveit {root}: not a directory", field="--moveit")
    files = sorted(p for p in root.rglob("*") if p.suffix in (".yaml", ".yml", ".json")
                   and p.is_file())
    scenes = [p for p in files if is_planning_scene(p)]
    if not scenes:
        raise InputError(f"--moveit {root}: no MoveIt planning scene under it", field="--moveit")
    out: list[LoadedProblem] = []
    for scene_path in scenes:
        requests = [p for p in files if p.parent == scene_path.parent and p not in scenes]
        if not requests:
            raise InputError(f"{scene_path}: a planning scene with no request beside it")
        moveit = load_planning_scene(scene_path)
        name = moveit.robot_model_name
        if not name:
            raise InputError(f"{scene_path}: robot_model_name is empty: the benchmark plans for "
                             "the robot it names", field="robot_model_name")
        if name not in robots:
            robots[name] = load_robot(name)
        robot = robots[name]
        state, frames = moveit_state(robot, moveit)
        ignore = allowed_objects(robot, moveit)
        for request_path in requests:
            request = load_motion_request(request_path)
            out.append(_loaded(robot, state, frames, ignore, request, scene_path,
                               request_path, skills_of(robot), root))
    return out


def _loaded(robot: Robot, state: WorldState, frames: dict[str, Pose], ignore: tuple[str, ...],
            request: MotionRequest, scene: Path, path: Path, skills: Any, root: Path
            ) -> LoadedProblem:
    from dataclasses import replace

    from taskmatrix.skills.pinocchio.moveit import goal_frames

    if request.group not in robot.groups:
        raise request.group_where.fail(f"robot '{robot.name}' has no group '{request.group}'")
    q = apply_state(robot, state.q, request.start_state)
    start_state = replace(state, q=q)
    g = robot.group(request.group)
    goals: list[FloatArray] = []
    refused: list[str] = []
    resolve = goal_frames(robot, start_state, frames)
    for i, goal_set in enumerate(request.goals):
        if goal_set.pose is not None:
            frame = resolve(goal_set.pose.frame_id)
            if frame is None:
                refused.append(f"unknown frame {goal_set.pose.frame_id}")
                continue
            found: Any = pose_goal(robot, skills, request.group, q, goal_set.pose, frame,
                                   seed=i)
        else:
            found = joint_goal(robot, request.group, q, goal_set.joints)
        if hasattr(found, "status"):
            refused.append(found.reason)
        elif isinstance(found, list):
            goals.extend(x[g.q_indices] for x in found)
        else:
            goals.append(found[g.q_indices])
    label = str(path.relative_to(root))
    return LoadedProblem(label, robot, start_state, request.group, goals, ignore, scene, path,
                         "; ".join(refused))
