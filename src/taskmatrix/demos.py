"""Demos run by ``taskmatrix demo NAME``.

``reachability``: load a robot into a scene, check that it stands collision-free, and report
for every graspable object which hand can grasp it — a reachable, collision-free grasp from
the grasp skill, with the arm and torso from where the robot stands, or else moving the base
too (whole-body reach).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from taskmatrix.errors import GraspError, InputError
from taskmatrix.failures import FailureKind


class DemoError(InputError):
    """An unknown demo name."""


DEMOS = ("reachability",)


def reachability(robot_name: str, scene_name: str) -> tuple[dict[str, Any], str]:
    """Which hand of ``robot_name`` can grasp each graspable object of the scene."""
    from taskmatrix.runtime.api import World  # loads Pinocchio: only this demo needs it

    t0 = time.perf_counter()
    world = World.load(robot_name, scene_name)
    state, skills = world.state, world.skills
    report = skills.collision.checker(state).report(state.q)
    objects: dict[str, Any] = {}
    for name, obj in state.scene.objects.items():
        if not obj.graspable:
            continue
        entry: dict[str, Any] = {}
        for side in sorted(skills.body.hands):
            for mode, use_base in (("standing", False), ("with_base", True)):
                kind: str | None = None
                try:
                    found = skills.grasping.candidates(state, name, side, limit=1,
                                                       use_base=use_base)
                    reason = "" if found else "no reachable, collision-free grasp"
                    kind = None if found else FailureKind.NO_GRASP
                except GraspError as exc:
                    found, reason, kind = [], str(exc), exc.failure_kind
                entry[side] = {"reaches": bool(found), "how": mode if found else None,
                               "reason": reason, "kind": kind}
                if found:
                    best = found[0]
                    entry[side]["part"] = best.part
                    entry[side]["clearance_m"] = round(float(best.clearance), 4)
                    break
        objects[name] = entry
    # where the robot stands: the scene's spot, or the nearest free one (the note says so)
    placement = world.standing.spot
    x, y = float(placement.translation[0]), float(placement.translation[1])
    stands_at = {"x": x, "y": y, "yaw": float(np.arctan2(placement.rotation[1, 0],
                                                         placement.rotation[0, 0]))}
    if world.standing.height is not None:
        stands_at["height"] = world.standing.height
    payload: dict[str, Any] = {
        "ok": not report.in_collision,
        "robot": skills.body.name,
        "scene": state.scene.name,
        "dof": world.robot.dof if world.robot is not None else len(skills.body.coordinates),
        "stands_at": stands_at,
        "placement": world.standing.to_dict(),
        "rest_collision_free": not report.in_collision,
        "contacts": [f"{c.first}~{c.second}" for c in report.contacts],
        "objects": objects,
        "wall_s": round(time.perf_counter() - t0, 3),
    }
    mounted = f" z={world.standing.height:.2f}" if world.standing.height is not None else ""
    lines = [f"{payload['robot']} ({payload['dof']} dof) in {payload['scene']}, standing at "
             f"x={x:.2f} y={y:.2f}{mounted}: "
             + ("collision-free" if payload["rest_collision_free"] else
                f"IN COLLISION {payload['contacts']}")]
    for name, entry in objects.items():
        parts = []
        for side, r in entry.items():
            if r["reaches"]:
                how = "from where it stands" if r["how"] == "standing" else "moving its base"
                what = "it" if r["part"].startswith("part") else f"its {r['part']}"
                parts.append(f"{side} hand grasps {what} {how}")
            else:
                parts.append(f"{side} hand cannot ({r['reason']})")
        lines.append(f"  {name:10s} " + "; ".join(parts))
    lines.append(f"({payload['wall_s']} s)")
    return payload, "\n".join(lines)


def run_demo(name: str, *, robot: str, scene: str) -> tuple[dict[str, Any], str]:
    """Run demo ``name``; returns (JSON payload, text for a terminal)."""
    if name == "reachability":
        return reachability(robot, scene)
    raise DemoError(f"unknown demo '{name}'; demos: {', '.join(DEMOS)}", field="demo")
