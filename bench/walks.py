"""Base walks: random start and goal poses of a planar base, in three scenes, planned with
the base sampling the scene's box (ours, the default) and its whole joint limits (the
baseline: what the planner did before), the same queries and seeds for both.

Every bundled robot with a planar base; the scenes ``living_room`` and ``kitchen`` (bundled)
and ``bench/scenes/office.yaml`` (two offices joined by a 1.2 m door, written after the
change it measures, to measure it on a scene it was not made on). A query's start and goal
are drawn uniformly within the scene's ``bounds`` (heading too), kept when the robot,
standing as it does in the scene, is free of collision there by the exact check, and at
least :data:`MIN_DISTANCE` apart; the first seed is :data:`SEED`. Each is planned once per
variant with the walk task's budget (:data:`BUDGET`, on processor time) by a fresh planner
of seed :data:`SEED`: the random numbers are the query's own (a digest of the seed and the
query), the same for both variants.

Figures per robot and scene and pooled per robot: solved rate, median and 95th percentile
of the query's processor time (every query: one that fails counts its time), and the ratio
of the baseline's to ours. ``python -m bench walks`` (or ``taskmatrix bench walks``).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from taskmatrix.robot.model import Robot, bundled_robots, load_robot
from taskmatrix.skills.pinocchio.collision import PinocchioCollision
from taskmatrix.skills.pinocchio.planning import OmplPlanner
from taskmatrix.skills.pinocchio.world import initial_state
from taskmatrix.skills.types import PlanStatus
from taskmatrix.world.scene import load_scene
from taskmatrix.world.state import WorldState

BUDGET = 2.0
"""Seconds of processor time a query may take: the ``walk`` task's default budget."""
SEED = 12000
"""The first seed of the queries' draw, and the planners' seed."""
MIN_DISTANCE = 1.5
"""Metres between a query's start and goal, at least."""
SCENES = {
    "living_room": "living_room",
    "kitchen": "kitchen",
    "office": str(Path(__file__).resolve().parent / "scenes" / "office.yaml"),
}
VARIANTS = {"ours": True, "joint_limits": False}
"""The planner's ``floor_box`` per variant."""


def _scene_path(name: str) -> Path:
    path = Path(SCENES[name])
    if path.is_absolute():
        return path
    import taskmatrix

    return Path(taskmatrix.__file__).parent / "examples" / "scenes" / f"{name}.yaml"


def draw_walks(robot: Robot, state: WorldState, checker: Any, n: int, seed: int
               ) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` (start, goal) base poses (x, y, yaw), each free, at least MIN_DISTANCE apart."""
    rng = np.random.default_rng(seed)
    bounds = state.scene.bounds
    lo, hi = np.asarray(bounds.min, dtype=float), np.asarray(bounds.max, dtype=float)
    idx = robot.group("base").q_indices

    def free_pose() -> np.ndarray:
        for _ in range(2000):
            x = np.array([*rng.uniform(lo, hi), rng.uniform(-np.pi, np.pi)])
            q = state.q.copy()
            q[idx] = x
            if not checker.exact_in_collision(q):
                return x
        raise RuntimeError(f"no free pose for {robot.name} in {state.scene.name}")

    out = []
    while len(out) < n:
        a, b = free_pose(), free_pose()
        if np.linalg.norm(a[:2] - b[:2]) >= MIN_DISTANCE:
            out.append((a, b))
    return out


def _summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {"queries": len(rows)}
    for variant in VARIANTS:
        times = np.array([r[variant]["cpu_s"] for r in rows])
        solved = [r[variant]["solved"] for r in rows]
        out[f"{variant}_solved_rate"] = round(float(np.mean(solved)), 3) if rows else None
        out[f"{variant}_median_ms"] = round(1e3 * float(np.median(times)), 1) if rows else None
        out[f"{variant}_p95_ms"] = (round(1e3 * float(np.percentile(times, 95)), 1)
                                    if rows else None)
    if rows and out["ours_median_ms"]:
        out["median_ratio"] = round(out["joint_limits_median_ms"] / out["ours_median_ms"], 2)
        out["p95_ratio"] = round(out["joint_limits_p95_ms"] / out["ours_p95_ms"], 2)
    return out


def measure(robot_name: str, n: int, progress: bool = True) -> dict[str, Any]:
    """The walks of one robot in every scene."""
    robot = load_robot(robot_name)
    collision = PinocchioCollision(robot)
    planners = {v: OmplPlanner(robot, collision, seed=SEED, floor_box=box)
                for v, box in VARIANTS.items()}
    idx = robot.group("base").q_indices
    scenes: dict[str, Any] = {}
    pooled: list[dict[str, Any]] = []
    for k, name in enumerate(SCENES):
        state = initial_state(robot, load_scene(_scene_path(name)))
        checker = collision.checker(state, "base")
        rows = []
        for start, goal in draw_walks(robot, state, checker, n, SEED + k):
            st = state.copy()
            st.q[idx] = start
            row: dict[str, Any] = {"start": np.round(start, 4).tolist(),
                                   "goal": np.round(goal, 4).tolist()}
            for variant, planner in planners.items():
                c0 = time.process_time()
                plan = planner.plan(st, "base", goal, time_budget=BUDGET)
                row[variant] = {"solved": plan.status is PlanStatus.SOLVED,
                                "status": plan.status.value,
                                "cpu_s": round(time.process_time() - c0, 4),
                                "waypoints": len(plan.path)}
            rows.append(row)
        scenes[name] = {**_summary(rows), "walks": rows}
        pooled += rows
        if progress:
            print(f"bench walks: {robot_name} in {name}: {scenes[name]['ours_median_ms']} ms "
                  f"median ours, {scenes[name]['joint_limits_median_ms']} ms the baseline",
                  file=sys.stderr, flush=True)
    return {"summary": _summary(pooled), "scenes": scenes}


def run(quick: bool = False, robots: tuple[str, ...] | None = None, walks: int | None = None,
        progress: bool = True) -> dict[str, Any]:
    """The walks of every bundled robot with a planar base (or ``robots``), ``walks`` per
    robot and scene (15; quick: 3)."""
    n = walks if walks is not None else (3 if quick else 15)
    names = [r for r in (robots or bundled_robots())
             if load_robot(r).profile.base.type == "planar"]
    measured = {r: measure(r, n, progress) for r in names}
    return {
        "config": {"quick": quick, "budget_s": BUDGET, "seed": SEED, "walks_per_scene": n,
                   "min_distance_m": MIN_DISTANCE, "scenes": list(SCENES),
                   "clock": "processor time (time.process_time) of the planning process",
                   "baseline": "the same planner sampling the base's whole joint limits "
                               "(floor_box=False)"},
        "robots": {r: m["summary"] for r, m in measured.items()},
        "scenes": {r: {s: {k: v for k, v in f.items()} for s, f in m["scenes"].items()}
                   for r, m in measured.items()},
    }


def format_table(result: dict[str, Any]) -> str:
    """One row a robot and scene: solved rates, medians and 95th percentiles, the ratios."""
    head = ["robot", "scene", "walks", "solved ours", "solved limits", "median ms ours",
            "median ms limits", "p95 ms ours", "p95 ms limits", "median ratio", "p95 ratio"]
    table = [head]
    for robot, scenes in result["scenes"].items():
        for scene, f in [*scenes.items(), ("all", result["robots"][robot])]:
            table.append([robot, scene, str(f["queries"]), f"{f['ours_solved_rate']:.0%}",
                          f"{f['joint_limits_solved_rate']:.0%}", str(f["ours_median_ms"]),
                          str(f["joint_limits_median_ms"]), str(f["ours_p95_ms"]),
                          str(f["joint_limits_p95_ms"]), str(f.get("median_ratio")),
                          str(f.get("p95_ratio"))])
    widths = [max(len(r[i]) for r in table) for i in range(len(head))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True))
                     for r in table)
