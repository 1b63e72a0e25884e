"""Demos run by ``taskmatrix demo NAME``.

``reachability``: load a robot into a scene, check that it stands collision-free, and report
for every graspable object which hand reaches it — with the arm (and torso) alone from where
the robot stands, or by moving the base too (whole-body reach).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from taskmatrix.errors import InputError


class DemoError(InputError):
    """An unknown demo name."""


DEMOS = ("reachability",)


def reachability(robot_name: str, scene_name: str) -> tuple[dict[str, Any], str]:
    """Which hand of ``robot_name`` reaches each graspable object of the scene."""
    from taskmatrix.cli import resolve_scene_path
    from taskmatrix.robot.model import load_robot
    from taskmatrix.skills.pinocchio.collision import PinocchioCollision
    from taskmatrix.skills.pinocchio.kinematics import PinocchioKinematics
    from taskmatrix.skills.pinocchio.world import initial_state
    from taskmatrix.skills.types import PoseTarget
    from taskmatrix.world.scene import load_scene

    t0 = time.perf_counter()
    robot = load_robot(robot_name)
    scene = load_scene(resolve_scene_path(scene_name))
    state = initial_state(robot, scene)
    kin = PinocchioKinematics(robot)
    collision = PinocchioCollision(robot)
    report = collision.checker(state).report(state.q)
    objects: dict[str, Any] = {}
    for name, obj in scene.objects.items():
        if not obj.graspable:
            continue
        target = PoseTarget(state.pose(name), position_only=True, position_tolerance=0.01)
        entry: dict[str, Any] = {}
        for side in robot.hands:
            for mode, use_base in (("standing", False), ("with_base", True)):
                res = kin.solve(side, target, state.q, use_torso=True, use_base=use_base,
                                seed=0, max_restarts=10)
                free = res.ok and not collision.checker(state, ignore=[name]).report(res.q)
                entry[f"{side}_{mode}"] = {
                    "reached": bool(res.ok),
                    "collision_free": bool(free),
                    "position_error_mm": round(1000 * res.position_error, 2),
                    "reason": res.reason,
                }
                if res.ok:
                    break  # reached standing: no need to walk
        objects[name] = entry
    placement = scene.placement_for(robot.name)
    payload: dict[str, Any] = {
        "ok": not report.in_collision,
        "robot": robot.name,
        "scene": scene.name,
        "dof": robot.nq,
        "stands_at": {"x": float(placement.translation[0]), "y": float(placement.translation[1]),
                      "yaw": float(np.arctan2(placement.rotation[1, 0],
                                              placement.rotation[0, 0]))},
        "rest_collision_free": not report.in_collision,
        "contacts": [f"{c.first}~{c.second}" for c in report.contacts],
        "objects": objects,
        "wall_s": round(time.perf_counter() - t0, 3),
    }
    x, y = placement.translation[0], placement.translation[1]
    lines = [f"{robot.name} ({robot.nq} dof) in {scene.name}, standing at "
             f"x={x:.2f} y={y:.2f}: "
             + ("collision-free" if payload["rest_collision_free"] else
                f"IN COLLISION {payload['contacts']}")]
    for name, entry in objects.items():
        parts = []
        for key, r in entry.items():
            side, mode = key.split("_", 1)
            if r["reached"]:
                parts.append(f"{side} hand reaches it {mode.replace('_', ' ')}"
                             + ("" if r["collision_free"] else " (but in collision)"))
            elif mode == "with_base":
                parts.append(f"{side} hand cannot: {r['reason']}")
        lines.append(f"  {name:14s} " + "; ".join(parts))
    lines.append(f"({payload['wall_s']} s)")
    return payload, "\n".join(lines)


def run_demo(name: str, *, robot: str, scene: str) -> tuple[dict[str, Any], str]:
    """Run demo ``name``; returns (JSON payload, text for a terminal)."""
    if name == "reachability":
        return reachability(robot, scene)
    raise DemoError(f"unknown demo '{name}'; demos: {', '.join(DEMOS)}", field="demo")
