"""The collision skill's fast sphere check against Pinocchio's exact mesh check, per robot.

Every robot stands at its placement in ``examples/scenes/living_room.yaml``. The
configurations are the robot's rest posture with the group's joints perturbed (normal, 0.2 rad
standard deviation, clipped to the limits): where a planner works, near the body. On the same
configurations it measures, as medians per configuration:

- ``full_us``: the exact check as the reference states it: Pinocchio's ``computeCollisions``
  over the whole model and the scene (every robot pair, every robot geometry against every
  scene part), no broad phase, no early stop;
- ``full_self_us``: the same over the robot's own pairs only (no scene);
- ``exact_broadphase_us``: the checker's exact check (``exact_in_collision``: the same pairs
  behind coal's broad phase, stopping at the first contact), for the whole model;
- ``fast_single_us`` / ``fast_batched_us``: the fast check of the whole model, one
  configuration a call / batches of 64;
- ``group_single_us`` / ``group_batched_us``: the fast check of the group's checker (the rest
  of the robot held at rest), and ``group_exact_us`` its exact check;
- the group's fast check's speed-ups, side by side, against both baselines: the plain full
  mesh check (``speedup_group_batched``, ``speedup_group_single``: over ``full_us``) and
  Pinocchio's broad phase (``speedup_group_batched_vs_broadphase``,
  ``speedup_group_single_vs_broadphase``: over ``exact_broadphase_us``); below 1 the fast
  check is the slower;
- each time also as ``*_cpu_us``, the median CPU time (the process's own, which waiting for
  a core on a loaded machine does not add to), and each speed-up also on CPU time
  (``*_cpu``): on a shared machine a batch of 64 is interrupted more often than a single
  exact check, so the wall-time speed-ups of the batched check come out lower there;
- ``false_positive_rate``: configurations the group's fast check calls a collision and the
  exact check does not, over all configurations (``full_false_positive_rate`` for the whole
  model's fast check); ``missed``: configurations in collision the fast checks call free
  (must be 0).

Every bundled robot is measured; one that cannot be loaded fails the benchmark. Run
``python -m bench.collision [--quick] [--json]`` or ``taskmatrix bench collision``.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from bench.common import per_robot, write_result
from taskmatrix.robot.model import Robot, bundled_robots, load_robot
from taskmatrix.skills.pinocchio.collision import PinocchioChecker, PinocchioCollision
from taskmatrix.world.scene import load_scene
from taskmatrix.world.state import WorldState

SCENE = Path(__file__).resolve().parents[1] / "examples" / "scenes" / "living_room.yaml"
BATCH = 64
SIGMA = 0.2  # radians: the near-rest perturbation's standard deviation


def arm_torso_group(robot: Robot) -> str:
    """The robot's right arm + torso group (``r_arm_torso`` or its equivalent)."""
    for name in ("r_arm_torso", "right_arm_torso", "arm_torso", "arm_right_torso"):
        if name in robot.groups:
            return name
    hand = robot.hands.get("right") or next(iter(robot.hands.values()), None)
    if hand is None:
        return "all"
    return hand.arm.name


def world_state(robot: Robot) -> WorldState:
    """The robot at rest at its placement in the living room."""
    scene = load_scene(SCENE)
    q = robot.with_base(robot.q_rest, scene.placement_for(robot.name))
    return WorldState(scene, q, tuple(robot.coordinate_names),
                      {name: obj.pose for name, obj in scene.objects.items()})


def near_rest(robot: Robot, state: WorldState, q_indices: np.ndarray, count: int,
              seed: int = 7) -> np.ndarray:
    """``count`` configurations (count, nq): rest with the given entries perturbed, but for
    the planar base and a fixed base's mount (no checker moves the mount: the scene put it).
    """
    rng = np.random.default_rng(seed)
    qs = np.repeat(state.q[None], count, axis=0)
    first = 3 if robot.profile.base.type == "planar" else robot.nq - robot.dof
    idx = q_indices[q_indices >= first]
    qs[:, idx] += rng.normal(0.0, SIGMA, size=(count, len(idx)))
    return np.clip(qs, robot.lower, robot.upper)


def _per_call(fn: Callable[[np.ndarray], object], qs: np.ndarray) -> tuple[float, float]:
    """``fn(q)`` over the configurations: the median µs a call in wall time, and in this
    process's CPU time (which waiting for a core on a shared machine does not add to).
    """
    fn(qs[0])
    wall, cpu = [], []
    for q in qs:
        start, start_cpu = time.perf_counter(), time.process_time()
        fn(q)
        cpu.append(time.process_time() - start_cpu)
        wall.append(time.perf_counter() - start)
    return 1e6 * float(np.median(wall)), 1e6 * float(np.median(cpu))


def _per_config_batched(checker: PinocchioChecker, qs: np.ndarray) -> tuple[float, float]:
    """``in_collision_batch`` over batches of BATCH: the median µs per configuration, in
    wall time and in CPU time.
    """
    checker.in_collision_batch(qs[:BATCH])
    wall, cpu = [], []
    for i in range(0, len(qs) - BATCH + 1, BATCH):
        start, start_cpu = time.perf_counter(), time.process_time()
        checker.in_collision_batch(qs[i:i + BATCH])
        cpu.append((time.process_time() - start_cpu) / BATCH)
        wall.append((time.perf_counter() - start) / BATCH)
    return 1e6 * float(np.median(wall)), 1e6 * float(np.median(cpu))


def _self_only(robot: Robot) -> Callable[[np.ndarray], object]:
    model, gm = robot.model, robot.collision_model
    data, gd = model.createData(), pin.GeometryData(gm)
    return lambda q: pin.computeCollisions(model, data, gm, gd, q, False)


def bench_robot(name: str, count: int) -> dict[str, Any]:
    """The figures of robot ``name`` on ``count`` near-rest configurations."""
    robot = load_robot(name)
    start = time.perf_counter()
    skill = PinocchioCollision(robot)
    setup_s = time.perf_counter() - start
    state = world_state(robot)
    group = arm_torso_group(robot)
    full = skill.checker(state)
    checker = skill.checker(state, group)
    qs = near_rest(robot, state, checker.q_indices, count)
    timed = qs[: min(len(qs), 1000 if count > 1000 else count)]
    exact = np.array([full.exact_in_collision_all_pairs(q, True) for q in qs])
    fast_full = np.concatenate([full.in_collision_batch(qs[i:i + BATCH])
                                for i in range(0, len(qs), BATCH)])
    fast_group = np.concatenate([checker.in_collision_batch(qs[i:i + BATCH])
                                 for i in range(0, len(qs), BATCH)])
    timings = {
        "full": _per_call(lambda q: full.exact_in_collision_all_pairs(q, False), timed),
        "full_self": _per_call(_self_only(robot), timed),
        "exact_broadphase": _per_call(full.exact_in_collision, timed),
        "fast_single": _per_call(full.in_collision, timed[:300]),
        "fast_batched": _per_config_batched(full, qs),
        "group_exact": _per_call(checker.exact_in_collision, timed),
        "group_single": _per_call(checker.in_collision, timed[:300]),
        "group_batched": _per_config_batched(checker, qs),
    }
    figures: dict[str, Any] = {"group": group}
    for key, (wall, cpu) in timings.items():
        figures[f"{key}_us"] = wall
        figures[f"{key}_cpu_us"] = cpu
    for clock, k in (("", 0), ("_cpu", 1)):
        full_t, broad = timings["full"][k], timings["exact_broadphase"][k]
        batched, single = timings["group_batched"][k], timings["group_single"][k]
        figures[f"speedup_group_batched{clock}"] = full_t / batched
        figures[f"speedup_group_single{clock}"] = full_t / single
        figures[f"speedup_group_batched_vs_broadphase{clock}"] = broad / batched
        figures[f"speedup_group_single_vs_broadphase{clock}"] = broad / single
    return {
        **figures,
        "false_positive_rate": float(np.mean(fast_group & ~exact)),
        "full_false_positive_rate": float(np.mean(fast_full & ~exact)),
        "collision_rate": float(np.mean(exact)),
        "missed": int(np.sum(exact & ~fast_group) + np.sum(exact & ~fast_full)),
        "configs": int(len(qs)),
        "leaf_spheres": full.n_leaves,
        "setup_s": setup_s,
    }


def run(quick: bool = False, *, count: int | None = None,
        robots: tuple[str, ...] | None = None) -> dict[str, Any]:
    """The benchmark: 512 configurations per robot when ``quick``, else 4096 (or ``count``),
    on every bundled robot (or ``robots``).
    """
    count = count or (512 if quick else 4096)
    names = tuple(robots or bundled_robots())
    return {
        "benchmark": "collision",
        "scene": SCENE.name,
        "perturbation_rad": SIGMA,
        "batch": BATCH,
        "robots": per_robot(names, bench_robot, count),
        "config": {"quick": quick, "robots": list(names), "configs_per_robot": count},
    }


COLUMNS = (("group", "group", "{}"), ("full mesh us", "full_cpu_us", "{:.0f}"),
           ("broad phase us", "exact_broadphase_cpu_us", "{:.0f}"),
           ("fast batched us", "group_batched_cpu_us", "{:.0f}"),
           ("fast single us", "group_single_cpu_us", "{:.0f}"),
           ("batched/full", "speedup_group_batched_cpu", "{:.2f}x"),
           ("batched/broad", "speedup_group_batched_vs_broadphase_cpu", "{:.2f}x"),
           ("single/full", "speedup_group_single_cpu", "{:.2f}x"),
           ("single/broad", "speedup_group_single_vs_broadphase_cpu", "{:.2f}x"),
           ("batched/broad wall", "speedup_group_batched_vs_broadphase", "{:.2f}x"),
           ("false pos", "false_positive_rate", "{:.3f}"), ("missed", "missed", "{}"))
"""The table's columns: heading, figure, format. Times and speed-ups on CPU time, but the
last speed-up's, on wall time."""


def format_table(result: dict[str, Any]) -> str:
    """One row a robot: the baselines' and the fast check's CPU times, and the speed-ups of
    the fast check against the full mesh check and against the broad phase, side by side.
    """
    rows = [["robot", *(head for head, _, _ in COLUMNS)]]
    for robot, f in result["robots"].items():
        rows.append([robot, *(form.format(f[key]) if key in f else "-"
                              for _, key, form in COLUMNS)])
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True))
                     for r in rows)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark, write ``bench/results/collision.json`` (quick:
    ``bench/results/quick/``) and print a table.
    """
    parser = argparse.ArgumentParser(prog="python -m bench.collision", description=__doc__)
    parser.add_argument("--quick", action="store_true", help="512 configurations a robot")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    args = parser.parse_args(argv)
    result = run(args.quick)
    path = write_result("collision", result, quick=args.quick)
    if args.json:
        print(json.dumps(result))
    else:
        print(format_table(result))
        print(f"written to {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
