"""The planner's acceptance, 200 feasible queries on one robot, and the helpers the planning
tests share. ``python tests/planning_acceptance.py ROBOT [SEED]`` runs the acceptance (its
goals drawn with ``SEED``, 2 by default: the test's) and prints its figures as one JSON
line. It runs in a process of its own, so that OMPL's one seed a process starts it from the
same random state, whatever ran before it (a test in a worker that ran other planning tests
first would draw other paths).
"""

import json
import sys
from pathlib import Path

import numpy as np

if __name__ == "__main__":  # run as a script: the project's root and tests on the path
    sys.path[:0] = [str(Path(__file__).parent), str(Path(__file__).parents[1])]

from bench.naive import IndependentCheck

from taskmatrix.bundled import examples_dir
from taskmatrix.robot.model import load_robot
from taskmatrix.skills.pinocchio.collision import PinocchioCollision
from taskmatrix.skills.pinocchio.planning import OmplPlanner
from taskmatrix.skills.pinocchio.world import initial_state
from taskmatrix.world.angles import joint_difference
from taskmatrix.world.scene import load_scene

QUERIES = 200
BUDGET = 1.0
"""Processor seconds a query of the acceptance has (the planner's budget clock)."""


def reach_group(robot) -> str:
    """The group a reach plans: the right (or only) arm with the torso."""
    side = "right" if "right" in robot.hands else next(iter(robot.hands))
    arm = robot.hands[side].arm.name
    for name in (f"{arm}_torso", "arm_torso"):
        if name in robot.groups:
            return name
    return arm


def random_queries(robot, state, group, check, n, rng, spread=1.2):
    """Feasible queries: collision-free goals near the rest posture, starts chained."""
    g = robot.group(group)
    lo, hi = robot.lower[g.q_indices], robot.upper[g.q_indices]
    rest = state.q[g.q_indices]
    goals = []
    while len(goals) < n:
        x = np.clip(rest + rng.uniform(-spread, spread, g.size), lo, hi)
        q = state.q.copy()
        q[g.q_indices] = x
        if not check.hit(q):
            goals.append(x)
    return goals


PROOF_BUDGET = 15.0
"""Seconds a long search (RRTConnect, then BKPIECE1, each with this budget and another seed)
may take to show that a goal the timed query did not reach is reachable at all."""
UNPROVEN_AT_MOST = 2
"""Goals no long search reached, left out as not shown feasible, at most (1 %): more would
say the generator, not the goals, is wrong."""


def proven_reachable(robot, state, group, goal, check) -> bool:
    """Whether a long search finds a path to ``goal`` that the independent check passes."""
    g = robot.group(group)
    prover = OmplPlanner(robot, PinocchioCollision(robot), seed=7)
    for algorithm in ("RRTConnect", "BKPIECE1"):
        plan = prover.plan(state, group, goal, planner=algorithm, time_budget=PROOF_BUDGET)
        if plan.ok and check.path_hits(state.q, g, plan.path, step=0.01) == 0:
            return True
    return False


def acceptance(name: str, seed: int = 2) -> dict:
    """200 feasible queries on robot ``name`` in the living room: goals drawn collision-free
    near the rest posture and shown reachable, by the path the planner returns within
    :data:`BUDGET` or, for a goal it does not reach in time, by a long search of
    :data:`PROOF_BUDGET` (a query that search solves counts as one the planner failed). A goal
    no search reaches is not shown feasible: it is left out and another drawn, at most
    :data:`UNPROVEN_AT_MOST` times. The figures, as a dict.
    """
    robot = load_robot(name)
    state = initial_state(robot, load_scene(examples_dir("scenes") / "living_room.yaml"))
    group = reach_group(robot)
    g = robot.group(group)
    continuous = robot.continuous[g.q_indices]
    check = IndependentCheck(robot, state)
    planner = OmplPlanner(robot, PinocchioCollision(robot), seed=1)
    rng = np.random.default_rng(seed)
    drawn = random_queries(robot, state, group, check, QUERIES + UNPROVEN_AT_MOST + 1, rng)
    solved, times, walls, collisions, queries = 0, [], [], 0, 0
    unproven: list[int] = []
    ends_ok = True
    for k, goal in enumerate(drawn):
        if queries == QUERIES:
            break
        plan = planner.plan(state, group, goal, time_budget=BUDGET)
        if plan.ok and plan.processor_time <= BUDGET:
            solved += 1
            # a continuous joint's path ends at the goal's angle modulo 2 pi (its angles
            # step the short way from the start's)
            ends_ok &= bool(np.allclose(plan.path[0], state.q[g.q_indices], atol=1e-9)
                            and np.allclose(joint_difference(plan.path[-1], goal, continuous),
                                            0.0, atol=1e-9))
            collisions += check.path_hits(state.q, g, plan.path, step=0.01)
        elif not proven_reachable(robot, state, group, goal, check):
            unproven.append(k)
            continue
        queries += 1
        times.append(plan.processor_time)
        walls.append(plan.planning_time)
    return {"robot": name, "group": group, "seed": seed, "queries": queries, "solved": solved,
            "ends_ok": ends_ok, "collisions": collisions, "unproven": unproven,
            "measured": bool(np.all(np.asarray(times) >= 0.0)),
            "median_ms": 1000 * float(np.median(times)),
            "p95_ms": 1000 * float(np.percentile(times, 95)),
            "wall_median_ms": 1000 * float(np.median(walls)),
            "wall_p95_ms": 1000 * float(np.percentile(walls, 95))}


if __name__ == "__main__":
    import warnings

    warnings.simplefilter("ignore", UserWarning)
    print(json.dumps(acceptance(sys.argv[1], *(int(a) for a in sys.argv[2:3]))))
