"""The fast (sphere) check's cost per call, on the hard sets' worlds: processor time.

``python -m bench.fast_check [N]`` generates ``N`` problems (default 10: two scenes) of every
robot and family of ``bench planning`` (seed :data:`bench.planning.SEED`, into a temporary
directory), makes each world's checker for the problem's group as the planner does, and
times :meth:`PinocchioChecker.in_collision_batch` on batches of 1, 2, 8 and 32
configurations: the samples of the straight edges from each problem's start to its goals
(most of them run into the scene) and of random edges about the start (most free), as an
edge check asks them. It prints, per robot and batch size, the microseconds a call and a
configuration (the median over the worlds of each world's mean) and the share the check
calls in collision; ``--json`` prints the figures as JSON. The first call of each checker
is not timed (it is the set-up's).

``python -m bench.fast_check --first-call`` measures instead what the compiled kernels cost
a fresh process (processor time): importing numba (numpy and scipy already imported), and
the first fast check of a checker (TALOS's arm and torso in the living room), twice, in two
fresh processes sharing an empty numba cache directory: the first compiles the kernels and
writes the cache, the second loads them from it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from bench.hard_problems import FAMILIES, ROBOTS, generate, moveit_problems
from bench.planning import SEED, _Bench

SIZES = (1, 2, 8, 32)
"""Batch sizes timed: a single state, the dense path's largest, an edge's rest."""
EDGES = 24
"""Edges a world, each cut into batches of every size."""
REPEAT = 3
"""Passes over a world's batches; the best pass is kept (a busy machine slows all)."""


def _edges(problem: Any, rng: np.random.Generator) -> list[np.ndarray]:
    """Group configurations (n, k) along straight edges: start to goals, and random ones."""
    g = problem.robot.group(problem.group)
    idx = np.asarray(g.q_indices)
    start = problem.state.q[idx]
    lo, hi = problem.robot.lower[idx], problem.robot.upper[idx]
    ends = [np.asarray(goal, dtype=float) for goal in problem.goals]
    while len(ends) < EDGES:
        ends.append(np.clip(start + rng.uniform(-0.6, 0.6, len(idx)), lo, hi))
    s = np.linspace(0.0, 1.0, max(SIZES) + 1)[1:, None]
    return [start[None] + s * (end - start)[None] for end in ends[:EDGES]]


def measure_world(checker: Any, edges: list[np.ndarray]) -> dict[int, dict[str, float]]:
    """Per batch size: microseconds a call and a configuration, share in collision."""
    out: dict[int, dict[str, float]] = {}
    for size in SIZES:
        batches = [e[i:i + size] for e in edges for i in range(0, len(e), size)]
        best = np.inf
        hits = 0
        for _ in range(REPEAT):
            t = time.process_time()
            verdicts = [checker.in_collision_batch(b) for b in batches]
            best = min(best, time.process_time() - t)
            hits = int(sum(v.sum() for v in verdicts))
        n = sum(len(b) for b in batches)
        out[size] = {"us_per_call": 1e6 * best / len(batches), "us_per_config": 1e6 * best / n,
                     "in_collision": hits / n}
    return out


def run(problems: int = 10) -> dict[str, Any]:
    """Every robot's figures over the worlds of ``problems`` problems of each family."""
    result: dict[str, Any] = {"config": {"problems_per_family": problems, "sizes": list(SIZES),
                                         "edges_per_world": EDGES, "seed": SEED}}
    rng = np.random.default_rng(SEED)
    bench = _Bench()
    robots: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for robot_name in ROBOTS:
            worlds: list[dict[int, dict[str, float]]] = []
            for family in FAMILIES:
                directory = Path(tmp) / robot_name / family
                generate(robot_name, family, problems, SEED, directory)
                loaded = moveit_problems(directory, robots, lambda r: None)
                planner = bench.planner(loaded[0].robot)
                seen: set[int] = set()
                for p in loaded:
                    checker = planner._checker(p.state, p.robot.group(p.group), True,
                                               p.ignore)[0]
                    if id(checker) in seen:
                        continue
                    seen.add(id(checker))
                    edges = _edges(p, rng)
                    checker.in_collision_batch(edges[0][:2])  # not timed
                    worlds.append(measure_world(checker, edges))
            result[robot_name] = {
                str(size): {key: round(float(np.median([w[size][key] for w in worlds])), 3)
                            for key in ("us_per_call", "us_per_config", "in_collision")}
                for size in SIZES}
            result[robot_name]["worlds"] = len(worlds)
            print(f"bench fast_check: {robot_name} done ({len(worlds)} worlds)",
                  file=sys.stderr, flush=True)
    return result


FIRST_CALL = """
import json, time
import numpy, scipy.spatial  # noqa: F401  (imported before numba by taskmatrix anyway)
c0 = time.process_time()
import numba  # noqa: F401
c1 = time.process_time()
from taskmatrix.skills.pinocchio import fast_kernels  # noqa: F401
from taskmatrix.robot.model import load_robot
from taskmatrix.skills.pinocchio.collision import PinocchioCollision
from taskmatrix.skills.pinocchio.world import initial_state
from taskmatrix.world.scene import load_scene
import taskmatrix, pathlib
scene = pathlib.Path(taskmatrix.__file__).parent / "examples" / "scenes" / "living_room.yaml"
robot = load_robot("talos")
checker = PinocchioCollision(robot).checker(initial_state(robot, load_scene(scene)),
                                            "r_arm_torso")
c2 = time.process_time()
checker.in_collision(checker.q0)
c3 = time.process_time()
checker.in_collision(checker.q0)
c4 = time.process_time()
print(json.dumps({"import_numba_s": round(c1 - c0, 3), "first_call_s": round(c3 - c2, 3),
                  "second_call_ms": round(1e3 * (c4 - c3), 3)}))
"""


def first_call() -> dict[str, Any]:
    """The first fast check in a fresh process, without and then with the on-disk cache."""
    out: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("no_cache", "cache"):
            done = subprocess.run([sys.executable, "-c", FIRST_CALL], env=env, check=True,
                                  capture_output=True, text=True)
            out[label] = json.loads(done.stdout.strip().splitlines()[-1])
    return out


def format_table(result: dict[str, Any]) -> str:
    """The figures as a text table."""
    lines = ["robot   batch  us/call  us/config  in collision"]
    for robot_name in ROBOTS:
        for size in SIZES:
            f = result[robot_name][str(size)]
            lines.append(f"{robot_name:7s} {size:5d} {f['us_per_call']:8.1f} "
                         f"{f['us_per_config']:10.1f} {f['in_collision']:12.1%}")
    return "\n".join(lines)


def main(argv: list[str]) -> None:
    """``python -m bench.fast_check [N] [--json]`` or ``--first-call``."""
    as_json = "--json" in argv
    args = [a for a in argv if a not in ("--json", "--first-call")]
    if "--first-call" in argv:
        print(json.dumps(first_call(), indent=1))
        return
    result = run(int(args[0]) if args else 10)
    print(json.dumps(result, indent=1) if as_json else format_table(result))


if __name__ == "__main__":
    main(sys.argv[1:])
