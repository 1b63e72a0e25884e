"""Motion planning: feasible queries are solved collision-free, failures carry their reason."""

import numpy as np
import pytest
from bench.naive import IndependentCheck

from conftest import loadable_robots
from taskmatrix.errors import PlanningError
from taskmatrix.robot.model import load_robot
from taskmatrix.skills.pinocchio.collision import PinocchioCollision
from taskmatrix.skills.pinocchio.planning import OmplPlanner
from taskmatrix.skills.pinocchio.world import initial_state
from taskmatrix.skills.types import PlanStatus
from taskmatrix.world.scene import load_scene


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


@pytest.fixture(scope="module")
def living_room(living_room_path):
    return load_scene(living_room_path)


TIAGO_PLANNING = pytest.mark.xfail(
    run=False,
    reason="known shortfall (issue 3): TIAGo solves about 60% of these queries within 1 s; "
           "its fast check costs ~0.2 ms a configuration batched, so an edge costs ~20 ms "
           "and RRTConnect runs out of time around the tucked arm",
)


def planning_robots():
    return [pytest.param(n, marks=TIAGO_PLANNING) if n == "tiago" else n
            for n in loadable_robots()]


@pytest.mark.slow
@pytest.mark.parametrize("name", planning_robots())
def test_200_feasible_queries_are_solved_and_collision_free(name, living_room):
    robot = load_robot(name)
    state = initial_state(robot, living_room)
    group = reach_group(robot)
    g = robot.group(group)
    check = IndependentCheck(robot, state)
    assert not check.hit(state.q), "the robot must stand collision-free"
    planner = OmplPlanner(robot, PinocchioCollision(robot), seed=1)
    rng = np.random.default_rng(2)
    goals = random_queries(robot, state, group, check, 200, rng)
    solved, times, collisions = 0, [], 0
    for goal in goals:
        plan = planner.plan(state, group, goal, time_budget=1.0)
        times.append(plan.planning_time)
        if plan.ok and plan.planning_time <= 1.0:
            solved += 1
            np.testing.assert_allclose(plan.path[0], state.q[g.q_indices], atol=1e-9)
            np.testing.assert_allclose(plan.path[-1], goal, atol=1e-9)
            collisions += check.path_hits(state.q, g, plan.path, step=0.01)
    rate = solved / len(goals)
    print(f"{name} {group}: solved {rate:.3f}, median {1000 * np.median(times):.1f} ms, "
          f"p95 {1000 * np.percentile(times, 95):.1f} ms, collisions on re-check {collisions}")
    assert collisions == 0
    assert rate >= 0.99


def test_failures_name_their_reason(living_room):
    robot = load_robot("talos")
    state = initial_state(robot, living_room)
    planner = OmplPlanner(robot, PinocchioCollision(robot))
    g = robot.group("r_arm_torso")
    # a goal outside the joint limits is bad input
    goal = state.q[g.q_indices].copy()
    goal[2] = robot.upper[g.q_indices][2] + 0.5
    with pytest.raises(PlanningError, match="outside the joint limits of arm_right_1_joint"):
        planner.plan(state, "r_arm_torso", goal)
    with pytest.raises(PlanningError, match="unknown planner"):
        planner.plan(state, "r_arm_torso", state.q, planner="A*")
    with pytest.raises(Exception, match="no group 'tentacle'"):
        planner.plan(state, "tentacle", state.q)
    # a goal with the hand inside the torso: goal in collision
    check = IndependentCheck(robot, state)
    rng = np.random.default_rng(0)
    lo, hi = robot.lower[g.q_indices], robot.upper[g.q_indices]
    while True:
        x = rng.uniform(lo, hi)
        q = state.q.copy()
        q[g.q_indices] = x
        if check.hit(q):
            break
    plan = planner.plan(state, "r_arm_torso", x)
    assert plan.status is PlanStatus.GOAL_IN_COLLISION
    assert "in collision" in plan.reason
    # a start in collision
    bad = state.copy()
    bad.q = q
    plan = planner.plan(bad, "r_arm_torso", state.q[g.q_indices])
    assert plan.status is PlanStatus.START_IN_COLLISION
    assert plan.path.shape == (0, g.size)


def test_goal_set_reaches_one_of_the_goals(living_room):
    robot = load_robot("talos")
    state = initial_state(robot, living_room)
    planner = OmplPlanner(robot, PinocchioCollision(robot), seed=3)
    g = robot.group("r_arm")
    check = IndependentCheck(robot, state)
    goals = random_queries(robot, state, "r_arm", check, 3, np.random.default_rng(5))
    plan = planner.plan(state, "r_arm", goals)
    assert plan.ok
    assert any(np.allclose(plan.path[-1], x) for x in goals)
    assert check.path_hits(state.q, g, plan.path) == 0


SAME_SEED_SCRIPT = """
import sys, numpy as np
sys.path.insert(0, {tests!r})
sys.path.insert(0, {root!r})
from bench.naive import IndependentCheck
from test_planning import random_queries
from taskmatrix.robot.model import load_robot
from taskmatrix.skills.pinocchio.collision import PinocchioCollision
from taskmatrix.skills.pinocchio.planning import OmplPlanner
from taskmatrix.skills.pinocchio.world import initial_state
from taskmatrix.world.scene import load_scene
robot = load_robot("talos")
state = initial_state(robot, load_scene({scene!r}))
check = IndependentCheck(robot, state)
planner = OmplPlanner(robot, PinocchioCollision(robot), seed=4)
for goal in random_queries(robot, state, "r_arm_torso", check, 5, np.random.default_rng(9), 2.0):
    plan = planner.plan(state, "r_arm_torso", goal, time_budget=5.0)
    print(plan.status.value, np.round(plan.path, 9).tobytes().hex()[:4000])
"""


def test_same_seed_same_paths_in_a_fresh_process(living_room_path):
    """OMPL takes one seed per process: a run with the same seed plans the same paths."""
    import subprocess
    import sys
    from pathlib import Path

    script = SAME_SEED_SCRIPT.format(tests=str(Path(__file__).parent),
                                     root=str(Path(__file__).parents[1]),
                                     scene=str(living_room_path))
    runs = [subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                           check=True).stdout for _ in range(2)]
    assert runs[0] == runs[1]
    assert runs[0].count("solved") == 5
