"""Grasping objects at random reachable poses, per robot: candidates, then closing.

For each robot (TALOS, Romeo, G1) and each object (the living room's tennis ball, broom and
vacuum cleaner, the kitchen's cup and bottle), the object is moved to random poses in front of
the robot, upright and turned by a random yaw. The point it is held by (the part's centre; a
point 0.45-1.2 m up the broom's handle; the vacuum's handle, lifted by up to 0.2 m) is drawn
uniformly in a box before the midpoint of the shoulders: 0.30-0.60 arm lengths ahead (0.45-0.80
for the vacuum, whose body and nozzle stand out below its handle), +-0.45 arm lengths aside,
from 0.55 arm lengths below the shoulders to 0.05 above. For the broom and the vacuum the robot
is first turned on its spot to face the open floor rather than the table. A pose where the
object's bounding box comes within 2 cm of a fixture's or another object's, or one of its
parts' within 2 cm of the robot at rest, is drawn again. At each pose the best grasp candidate
of either hand is taken, the robot put at its configuration (kinematically), and the fingers
closed: a success is a closing that holds the object (contacts on opposing sides). Times
(candidates and closing) are wall time (``*_ms``) and this process's CPU time
(``*_cpu_ms``).
Run ``python -m bench.grasping [--quick]`` or ``taskmatrix bench grasping``.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from bench.common import format_table, per_robot, write_result
from taskmatrix.errors import GraspError
from taskmatrix.robot.model import Robot, load_robot
from taskmatrix.skills.pinocchio.collision import PinocchioCollision
from taskmatrix.skills.pinocchio.grasping import PinocchioGrasping
from taskmatrix.skills.pinocchio.kinematics import PinocchioKinematics
from taskmatrix.skills.pinocchio.world import initial_state
from taskmatrix.world.pose import Pose, rotation_about_z
from taskmatrix.world.scene import load_scene
from taskmatrix.world.state import WorldState

SCENES = Path(__file__).resolve().parents[1] / "examples" / "scenes"
ROBOTS = ("talos", "romeo", "g1")


@dataclass(frozen=True)
class Target:
    """An object of the benchmark: its scene, its name there, and how to place it.

    ``hold`` is the point of the object frame that is drawn in the region; ``spread`` metres
    along the object's z axis it may move by (a point anywhere on a long handle), ``lift``
    the range of heights above ``hold``'s (for an object held by a fixed handle), ``ahead``
    the range of distances ahead of the shoulders, in arm lengths, ``turn`` radians the robot
    is turned by on its spot (to face open floor rather than the living room's table).
    """

    label: str
    scene: str
    name: str
    hold: tuple[float, float, float]
    spread: tuple[float, float] = (0.0, 0.0)
    lift: tuple[float, float] | None = None
    ahead: tuple[float, float] = (0.30, 0.60)
    turn: float = 0.0


TARGETS = (
    Target("ball", "living_room", "ball", (0.0, 0.0, 0.0)),
    Target("cup", "kitchen", "cup_1", (0.0, 0.0, 0.0)),
    Target("bottle", "kitchen", "bottle", (0.0, 0.0, 0.14)),
    Target("broom_handle", "living_room", "broom", (0.0, 0.0, 0.0), spread=(0.45, 1.2),
           turn=np.pi),
    Target("vacuum_handle", "living_room", "vacuum", (0.0, 0.0, 1.03), lift=(0.0, 0.2),
           ahead=(0.45, 0.80), turn=np.pi),
)


@dataclass
class _RobotSkills:
    robot: Robot
    kinematics: PinocchioKinematics
    collision: PinocchioCollision
    grasping: PinocchioGrasping


def skills(name: str) -> _RobotSkills:
    """The robot and the skills the benchmark uses."""
    robot = load_robot(name)
    kinematics = PinocchioKinematics(robot)
    collision = PinocchioCollision(robot)
    return _RobotSkills(robot, kinematics, collision,
                        PinocchioGrasping(robot, kinematics, collision))


def _shoulders(s: _RobotSkills, q: np.ndarray) -> tuple[np.ndarray, float]:
    """The midpoint of the arms' first joints (world) and the mean arm length (metres).

    An arm's length: the sum of the link lengths from its first joint to the grasp frame.
    """
    model = s.robot.model
    points, lengths = [], []
    for hand in s.robot.hands.values():
        first = hand.arm.joints[0]
        points.append(s.kinematics.frame_pose(q, first).translation)
        support = [int(j) for j in model.supports[hand.parent_joint]]
        after = support[support.index(model.getJointId(first)) + 1:]
        lengths.append(sum(float(np.linalg.norm(model.jointPlacements[j].translation))
                           for j in after)
                       + float(np.linalg.norm(model.frames[hand.grasp_frame_id]
                                              .placement.translation)))
    return np.mean(points, axis=0), float(np.mean(lengths))


def _overlaps(low: np.ndarray, high: np.ndarray, other: tuple[np.ndarray, np.ndarray],
              gap: float) -> bool:
    return bool(np.all(low - gap < other[1]) and np.all(high + gap > other[0]))


def _robot_points(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Points of the robot's collision geometry at ``q`` (vertices, or bounding corners)."""
    data = robot.model.createData()
    pin.forwardKinematics(robot.model, data, q)
    out = []
    for g in robot.collision_model.geometryObjects:
        M = data.oMi[g.parentJoint] * g.placement
        geometry = g.geometry
        if hasattr(geometry, "vertices"):
            points = np.asarray(geometry.vertices())
        else:
            geometry.computeLocalAABB()
            low, high = np.asarray(geometry.aabb_local.min_), np.asarray(geometry.aabb_local.max_)
            points = np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1])
                               for z in (low[2], high[2])])
        out.append(points @ np.asarray(M.rotation).T + np.asarray(M.translation))
    return np.vstack(out)


def random_states(s: _RobotSkills, target: Target, count: int, seed: int) -> list[WorldState]:
    """``count`` copies of the target's scene with the object at random poses (module doc)."""
    scene = load_scene(SCENES / f"{target.scene}.yaml")
    base = initial_state(s.robot, scene)
    if target.turn and s.robot.profile.base.type == "planar":
        base.q[2] += target.turn
        s.kinematics.update(base)
    obj = scene.object(target.name)
    rng = np.random.default_rng(seed)
    shoulder, length = _shoulders(s, base.q)
    yaw = float(base.q[2]) if s.robot.profile.base.type == "planar" else 0.0
    R_base = rotation_about_z(yaw)
    others = [(n, scene.object(n).aabb(base.pose(n))) for n in base.present_objects()
              if n != target.name]
    robot_points = _robot_points(s.robot, base.q)
    out: list[WorldState] = []
    tries = 0
    while len(out) < count:
        tries += 1
        if tries > 200 * count:
            raise RuntimeError(f"no free pose for '{target.name}' before robot "
                               f"'{s.robot.name}'")
        local = np.array([rng.uniform(*target.ahead) * length,
                          rng.uniform(-0.45, 0.45) * length,
                          rng.uniform(-0.55, 0.05) * length])
        point = shoulder + R_base @ local
        hold = np.array(target.hold)
        if target.spread != (0.0, 0.0):
            hold = hold + np.array([0.0, 0.0, rng.uniform(*target.spread)])
        if target.lift is not None:
            point[2] = hold[2] + rng.uniform(*target.lift)
        turn = rotation_about_z(rng.uniform(-np.pi, np.pi))
        pose = Pose(turn, point - turn @ hold)
        low, high = obj.aabb(pose)
        if any(_overlaps(low, high, box, 0.02) for _, box in others):
            continue
        if any(np.any(np.all((robot_points > lo - 0.02) & (robot_points < hi + 0.02), axis=1))
               for lo, hi in (part.world_aabb(pose) for part in obj.parts)):
            continue  # the object would cut through the robot at rest
        state = base.copy()
        state.object_poses[target.name] = pose
        out.append(state)
    return out


def grasp_once(s: _RobotSkills, state: WorldState, name: str) -> tuple[bool, str]:
    """The best candidate, the robot put there, the fingers closed: held, and why not."""
    try:
        candidates = s.grasping.candidates(state, name)
    except GraspError as exc:  # no hand can hold it at all
        return False, str(exc)
    if not candidates:
        return False, "no valid candidate"
    best = candidates[0]
    closure = s.grasping.close(state, best.side, name, best.q)
    return closure.grasped, closure.reason


def bench_robot(name: str, count: int, seed: int = 2024,
                targets: tuple[Target, ...] = TARGETS) -> dict[str, Any]:
    """Grasp each target at ``count`` random poses with robot ``name``; the figures."""
    s = skills(name)
    figures: dict[str, Any] = {}
    times: list[float] = []
    cpu_times: list[float] = []
    successes = 0
    failures: dict[str, list[str]] = {}
    for k, target in enumerate(targets):
        states = random_states(s, target, count, seed + k)
        held = 0
        for state in states:
            start, start_cpu = time.perf_counter(), time.process_time()
            ok, why = grasp_once(s, state, target.name)
            cpu_times.append(time.process_time() - start_cpu)
            times.append(time.perf_counter() - start)
            held += ok
            if not ok:
                failures.setdefault(target.label, []).append(why)
        figures[f"{target.label}_success_rate"] = held / count
        successes += held
    ms = 1000 * np.array(times)
    figures["success_rate"] = successes / (count * len(targets))
    figures["median_ms"] = float(np.median(ms))
    figures["p95_ms"] = float(np.percentile(ms, 95))
    figures["median_cpu_ms"] = float(np.median(1000 * np.array(cpu_times)))
    figures["p95_cpu_ms"] = float(np.percentile(1000 * np.array(cpu_times), 95))
    figures["grasps"] = count * len(targets)
    if failures:
        figures["failures"] = failures
    return figures


def run(quick: bool, *, count: int | None = None,
        robots: tuple[str, ...] | None = None) -> dict[str, Any]:
    """The benchmark: 10 poses per robot and object when ``quick``, else 50 (or ``count``),
    on :data:`ROBOTS` (or ``robots``).
    """
    count = count or (10 if quick else 50)
    names = tuple(robots or ROBOTS)
    figures = per_robot(names, bench_robot, count)
    total = sum(f["success_rate"] * f["grasps"] for f in figures.values())
    grasps = sum(f["grasps"] for f in figures.values())
    return {"robots": figures, "poses_per_object": count,
            "success_rate": total / grasps if grasps else 0.0,
            "config": {"quick": quick, "robots": list(names), "poses_per_object": count,
                       "objects": [t.label for t in TARGETS]}}


def main() -> None:
    """Run, write ``bench/results/grasping.json`` (quick: ``bench/results/quick/``), print a
    table.
    """
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="10 poses per robot and object")
    args = parser.parse_args()
    result = run(quick=args.quick)
    path = write_result("grasping", result, quick=args.quick)
    print(format_table(result))
    print(f"overall success rate {result['success_rate']:.3f}; written to {path}")


if __name__ == "__main__":
    main()
