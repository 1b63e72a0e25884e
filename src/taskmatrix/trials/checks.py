"""What a feasible trial must leave behind, judged on the final world state.

A program that says ``task-complete`` has not necessarily done its job; each check looks at
the world itself: the hand where its closing holds the object, the object held, lifted, at its
target, resting on its support. A check returns an empty string when the world is as it must
be, else why not. Checks receive the trial's skill set (its ``body``; the reach's check also
simulates a closing with its grasp skill, which changes nothing in the world).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from taskmatrix.conditions.graspable import Graspable
from taskmatrix.world.shapes import aabb
from taskmatrix.world.state import WorldState

RESTING = 0.015
"""Metres: an object whose bottom is this close to a top surface rests on it."""
HOVERING = 0.035
"""Metres: how far over a surface ``position`` may leave a held object put on it (it aims at
1 cm, within 2 cm), and half a centimetre more."""
POINT_SLACK = 0.005
"""Metres allowed beyond a point target's own tolerance."""


def _top(state: WorldState, support: str) -> tuple[np.ndarray, np.ndarray]:
    """The world bounding box (min, max) of a support's top (its part ``top``, or all)."""
    obj = state.scene.object(support)
    pose = state.object_poses[support]
    names = [p.name for p in obj.parts]
    if "top" in names:
        return aabb((obj.part("top"),), pose)
    return obj.aabb(pose)


def _bottom_over(state: WorldState, name: str, support: str, within: float) -> str:
    lo, hi = state.scene.object(name).aabb(state.object_poses[name])
    tlo, thi = _top(state, support)
    gap = float(lo[2] - thi[2])
    centre = (lo[:2] + hi[:2]) / 2
    if not (np.all(centre > tlo[:2]) and np.all(centre < thi[:2])):
        return f"{name} is not over the {support} (centre at {np.round(centre, 3).tolist()})"
    if not -0.005 <= gap <= within:
        return f"{name}'s bottom is {100 * gap:.1f} cm over the {support}'s top"
    return ""


def check_reach(state: WorldState, skills: Any, args: dict[str, Any], start: dict[str, Any]
                ) -> str:
    """A free hand is where its fingers, closed, hold the object: within the fingers' touch
    of it, and the grasp skill's closing from there holds it (a simulated closing: the
    world is left as it is). The grasp task's own test, and its closing, after the reach.
    """
    name = args["object"]
    body, grasping = skills.body, skills.grasping
    why = []
    for side in sorted(s for s, h in body.hands.items() if h.has_fingers):
        if side in state.attachments:
            continue
        near = Graspable(name, side, grasping.finger_reach(side)).evaluate(state, body)
        if not near.value:
            why.append(near.reason)
            continue
        closure = grasping.close(state, side, name)
        if closure.grasped:
            return ""
        why.append(f"the {side} hand, closed there, does not hold {name}: {closure.reason}")
    return f"no hand can grasp {name}: {'; '.join(why) or 'no free hand with fingers'}"


def check_grasp(state: WorldState, skills: Any, args: dict[str, Any], start: dict[str, Any]
                ) -> str:
    """A hand holds the object."""
    return "" if state.holder(args["object"]) else f"no hand holds {args['object']}"


def check_position(state: WorldState, skills: Any, args: dict[str, Any], start: dict[str, Any]
                   ) -> str:
    """The object is still held, at its point target (or over the support it was put on)."""
    name, target = args["object"], args["target"]
    if not state.holder(name):
        return f"no hand holds {name} any more"
    if isinstance(target, str):
        return _bottom_over(state, name, target, HOVERING)
    where = state.object_poses[name].translation
    d = float(np.linalg.norm(where - np.asarray(target["xyz"], dtype=float)))
    limit = float(target.get("tolerance", 0.02)) + POINT_SLACK
    return "" if d <= limit else f"{name} is {100 * d:.1f} cm from its target"


def check_pick_up(state: WorldState, skills: Any, args: dict[str, Any], start: dict[str, Any]
                  ) -> str:
    """The object is held and lifted by at least two thirds of the lift."""
    name = args["object"]
    if not state.holder(name):
        return f"no hand holds {name}"
    rise = float(state.object_poses[name].translation[2] - start[name][2])
    return "" if rise >= 2 * args["lift"] / 3 else f"{name} was lifted by {100 * rise:.1f} cm"


def check_put_down(state: WorldState, skills: Any, args: dict[str, Any], start: dict[str, Any]
                   ) -> str:
    """The object is let go of and rests on its target."""
    name = args["object"]
    if state.holder(name) or state.attachments:
        return f"a hand still holds {state.holder(name) or next(iter(state.attachments))}"
    return _bottom_over(state, name, args["target"], RESTING)


CHECKS: dict[str, Callable[[WorldState, Any, dict[str, Any], dict[str, Any]], str]] = {
    "reach": check_reach, "grasp": check_grasp, "position": check_position,
    "pick_up": check_pick_up, "put_down": check_put_down,
}
"""The check of each feasible trial's task: ``(state, skills, args, start positions) -> why
not``."""
