"""The finger closing's cost: the placement searches' closings, with steps taken without
forward kinematics where a ball that holds what a joint moves clears every body, and with
every step checked.

Per bundled robot, for its first hand, three placement searches of the trials' object
families (:mod:`taskmatrix.trials.families`): the smallest bottle standing
(:meth:`~taskmatrix.skills.pinocchio.grasping.PinocchioGrasping.placements`), and the
smallest hammer handle and phone lying on a surface (``rest_placements``). Each runs on a
robot loaded afresh (no cached search), two ways:

- ``skipped`` (ours, the default): a step of a finger joint that such a ball holds is taken
  without forward kinematics or a collision query
  (:data:`~taskmatrix.skills.pinocchio.grasping.SKIP_HELD_STEPS`);
- ``checked`` (the baseline): every step is checked, as the closing did before.

It reports each way's processor seconds, and whether every closing came out the same to the
bit (a fingerprint of each closing's finger values, stops, contacts and opposition): the
skip is only a saving when it is. ``--quick``: the Panda and TIAGo. ``taskmatrix bench
closing`` (by name only).
"""

from __future__ import annotations

import hashlib
import time
from typing import Any

import taskmatrix.skills.pinocchio.grasping as grasping_module
from bench.common import per_robot
from taskmatrix.robot.model import bundled_robots, load_robot
from taskmatrix.skills.pinocchio.collision import PinocchioCollision
from taskmatrix.skills.pinocchio.grasping import PinocchioGrasping
from taskmatrix.skills.pinocchio.kinematics import PinocchioKinematics
from taskmatrix.trials import families

QUICK_ROBOTS = ("panda", "tiago")
VARIANTS = ("skipped", "checked")
SEARCHES = (("bottle", "placements"), ("hammer", "rest_placements"),
            ("phone", "rest_placements"))


def search_once(robot_name: str, variant: str) -> dict[str, Any]:
    """Processor seconds of the searches on a fresh ``robot_name``, its closings' count and
    fingerprint."""
    saved = grasping_module.SKIP_HELD_STEPS
    grasping_module.SKIP_HELD_STEPS = variant == "skipped"
    digest, count = hashlib.sha256(), [0]
    closure = PinocchioGrasping._closure

    def recorded(self: PinocchioGrasping, *args: Any, **kwargs: Any) -> Any:
        out = closure(self, *args, **kwargs)
        digest.update(out.q_fingers.tobytes())
        digest.update(repr((out.stopped, out.contacts, out.opposition)).encode())
        count[0] += 1
        return out

    PinocchioGrasping._closure = recorded  # type: ignore[method-assign]
    try:
        robot = load_robot(robot_name, cache=False)
        grasping = PinocchioGrasping(robot, PinocchioKinematics(robot),
                                     PinocchioCollision(robot))
        side = sorted(robot.hands)[0]
        grasping.hand_axes(side)  # the hand measured outside the timing
        t0 = time.process_time()
        for kind, search in SEARCHES:
            shape, down = families.probes(kind)[0]
            if down is None:
                getattr(grasping, search)(side, shape)
            else:
                getattr(grasping, search)(side, shape, down)
        cpu = time.process_time() - t0
    finally:
        PinocchioGrasping._closure = closure  # type: ignore[method-assign]
        grasping_module.SKIP_HELD_STEPS = saved
    return {"cpu_s": cpu, "closings": count[0], "fingerprint": digest.hexdigest()[:16]}


def bench_robot(robot: str) -> dict[str, Any]:
    """Both variants' figures for one robot, and the baseline's over ours."""
    out: dict[str, Any] = {}
    for variant in VARIANTS:
        figures = search_once(robot, variant)
        out[f"{variant}_cpu_s"] = figures["cpu_s"]
        out[f"{variant}_closings"] = figures["closings"]
        out[f"{variant}_fingerprint"] = figures["fingerprint"]
    out["same_closings"] = out["skipped_fingerprint"] == out["checked_fingerprint"]
    out["checked/skipped_cpu"] = out["checked_cpu_s"] / max(out["skipped_cpu_s"], 1e-9)
    return out


def run(quick: bool = False, robots: tuple[str, ...] | None = None) -> dict[str, Any]:
    """The benchmark on ``robots`` (every bundled robot; the Panda and TIAGo when quick)."""
    names = tuple(robots or (QUICK_ROBOTS if quick else bundled_robots()))
    return {"robots": per_robot(names, bench_robot),
            "config": {"quick": quick, "robots": list(names), "variants": list(VARIANTS),
                       "searches": [f"{kind} ({search})" for kind, search in SEARCHES]}}
