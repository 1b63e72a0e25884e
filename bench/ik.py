"""Inverse kinematics over random reachable hand poses, per bundled robot.

The poses are the forward kinematics of random collision-free configurations of a hand's
arm and torso (both hands in turn); each is solved from the robot's rest configuration with
the default tolerances (1 mm, 0.01 rad), restarts seeded. Errors are measured again by
forward kinematics. Times are wall time (``*_ms``) and this process's CPU time
(``*_cpu_ms``, which waiting for a core on a shared machine does not add to). Every bundled
robot is measured: one that cannot be loaded fails the benchmark (nothing is written), it is
never left out. Run ``python -m bench.ik [--quick]`` or ``taskmatrix bench ik``.
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np

from bench.common import format_table, per_robot, write_result
from taskmatrix.robot.model import bundled_robots, load_robot
from taskmatrix.skills.pinocchio.kinematics import PinocchioKinematics, reachable_hand_poses
from taskmatrix.skills.types import PoseTarget


def bench_robot(name: str, count: int, seed: int = 2024) -> dict[str, Any]:
    """Solve ``count`` random reachable hand poses of robot ``name``; the figures."""
    robot = load_robot(name)
    kin = PinocchioKinematics(robot)
    poses = reachable_hand_poses(robot, count, seed=seed, kinematics=kin)
    kin.solve(poses[0][0], PoseTarget(poses[0][1]), robot.q_rest)  # warm the chain caches
    times, cpu_times, position_errors, angle_errors = [], [], [], []
    solved, iterations, restarts = 0, 0, 0
    for side, target, _ in poses:
        start, start_cpu = time.perf_counter(), time.process_time()
        result = kin.solve(side, PoseTarget(target), robot.q_rest, seed=0)
        cpu_times.append(time.process_time() - start_cpu)
        times.append(time.perf_counter() - start)
        iterations += result.iterations
        restarts += result.restarts
        if result.ok:
            solved += 1
            distance, angle = kin.hand_pose(result.q, side).distance_to(target)
            position_errors.append(distance)
            angle_errors.append(angle)
    ms, cpu_ms = 1000 * np.array(times), 1000 * np.array(cpu_times)
    return {
        "success_rate": solved / count,
        "median_ms": float(np.median(ms)),
        "p95_ms": float(np.percentile(ms, 95)),
        "max_ms": float(np.max(ms)),
        "median_cpu_ms": float(np.median(cpu_ms)),
        "p95_cpu_ms": float(np.percentile(cpu_ms, 95)),
        "position_error_max_mm": 1000 * float(max(position_errors, default=float("nan"))),
        "angle_error_max_rad": float(max(angle_errors, default=float("nan"))),
        "iterations_mean": iterations / count,
        "restarts_mean": restarts / count,
        "solves": count,
    }


def run(quick: bool, *, count: int | None = None,
        robots: tuple[str, ...] | None = None) -> dict[str, Any]:
    """The benchmark: 100 poses per robot when ``quick``, else 1000 (or ``count``), on every
    bundled robot (or ``robots``).
    """
    count = count or (100 if quick else 1000)
    names = tuple(robots or bundled_robots())
    return {"robots": per_robot(names, bench_robot, count), "poses_per_robot": count,
            "config": {"quick": quick, "robots": list(names), "poses_per_robot": count}}


def main() -> None:
    """Run, write ``bench/results/ik.json`` (quick: ``bench/results/quick/``), print a table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="100 poses per robot")
    args = parser.parse_args()
    result = run(quick=args.quick)
    path = write_result("ik", result, quick=args.quick)
    print(format_table(result))
    print(f"written to {path}")


if __name__ == "__main__":
    main()
