"""The finger closing's cost: the placement searches' closings, with steps taken without
forward kinematics where a ball that holds what a joint moves clears every body, and with
every step checked.

Per bundled robot, two sets of three placement searches, each on a robot loaded afresh (no
cached search):

- ``families``: for its first hand, the trials' object families
  (:mod:`taskmatrix.trials.families`), the cases the change was profiled on: the smallest
  bottle standing (:meth:`~taskmatrix.skills.pinocchio.grasping.PinocchioGrasping.placements`),
  and the smallest hammer handle and phone lying on a surface (``rest_placements``);
- ``fresh`` (figures ``fresh_*``): for its last hand, shapes written after the change: a can
  standing, a marker (a capsule) and a remote control lying.

Each set runs two ways:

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

import numpy as np

import taskmatrix.skills.pinocchio.grasping as grasping_module
from bench.common import per_robot, per_variant
from taskmatrix.robot.model import bundled_robots, load_robot
from taskmatrix.skills.pinocchio.collision import PinocchioCollision
from taskmatrix.skills.pinocchio.grasping import PinocchioGrasping
from taskmatrix.skills.pinocchio.kinematics import PinocchioKinematics
from taskmatrix.trials import families
from taskmatrix.world.pose import FloatArray
from taskmatrix.world.shapes import Box, Capsule, Cylinder, Shape

QUICK_ROBOTS = ("panda", "tiago")
VARIANTS = ("skipped", "checked")
SEARCHES = (("bottle", "placements"), ("hammer", "rest_placements"),
            ("phone", "rest_placements"))
FRESH: tuple[tuple[str, Shape, FloatArray | None], ...] = (
    ("can", Cylinder(0.033, 0.115), None),
    ("marker", Capsule(0.009, 0.12), np.array([1.0, 0.0, 0.0])),
    ("remote", Box(np.array([0.18, 0.045, 0.022])), np.array([0.0, 0.0, -1.0])))
"""Shapes written after the change (name, shape, the direction to the surface it rests on,
None standing)."""


def family_probes() -> list[tuple[Shape, FloatArray | None]]:
    """The ``families`` set's shapes, each with its direction to the surface."""
    return [families.probes(kind)[0] for kind, _ in SEARCHES]


def search_once(robot_name: str, variant: str, fresh: bool = False) -> dict[str, Any]:
    """Processor seconds of a set's searches on a fresh ``robot_name`` (the ``fresh`` set's
    or the ``families`` set's), its closings' count and fingerprint."""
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
        side = sorted(robot.hands)[-1 if fresh else 0]
        grasping.hand_axes(side)  # the hand measured outside the timing
        probes = [(shape, down) for _, shape, down in FRESH] if fresh else family_probes()
        t0 = time.process_time()
        for shape, down in probes:
            if down is None:
                grasping.placements(side, shape)
            else:
                grasping.rest_placements(side, shape, down)
        cpu = time.process_time() - t0
    finally:
        PinocchioGrasping._closure = closure  # type: ignore[method-assign]
        grasping_module.SKIP_HELD_STEPS = saved
    return {"cpu_s": cpu, "closings": count[0], "fingerprint": digest.hexdigest()[:16]}


def bench_robot(robot: str) -> dict[str, Any]:
    """Both sets' figures for one robot, each variant's, and the baseline's over ours."""
    out: dict[str, Any] = {}
    for prefix, fresh in (("", False), ("fresh_", True)):
        figures = per_variant(VARIANTS, lambda variant, fresh=fresh: search_once(robot, variant,
                                                                             fresh))
        figures["same_closings"] = (figures["skipped_fingerprint"]
                                    == figures["checked_fingerprint"])
        figures["checked/skipped_cpu"] = (figures["checked_cpu_s"]
                                          / max(figures["skipped_cpu_s"], 1e-9))
        out.update({prefix + key: value for key, value in figures.items()})
    return out


def run(quick: bool = False, robots: tuple[str, ...] | None = None) -> dict[str, Any]:
    """The benchmark on ``robots`` (every bundled robot; the Panda and TIAGo when quick)."""
    names = tuple(robots or (QUICK_ROBOTS if quick else bundled_robots()))
    return {"robots": per_robot(names, bench_robot),
            "config": {"quick": quick, "robots": list(names), "variants": list(VARIANTS),
                       "searches": [f"{kind} ({search})" for kind, search in SEARCHES],
                       "fresh_searches": [name for name, _, _ in FRESH]}}
