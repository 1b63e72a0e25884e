"""Motion planning: feasible queries are solved collision-free, failures carry their reason."""

import numpy as np
import pytest
from bench.naive import IndependentCheck

from conftest import loadable_robots
from taskmatrix.errors import PlanningError
from taskmatrix.robot.model import load_robot
from taskmatrix.skills.pinocchio.collision import PinocchioCollision
from taskmatrix.skills.pinocchio.planning import (
    CheckCosts,
    OmplPlanner,
    _Query,
    bisection_order,
    budget_clock,
    reduce_vertices,
    shortcut_path,
)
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


@pytest.mark.slow
@pytest.mark.parametrize("name", loadable_robots())
def test_200_feasible_queries_are_solved_and_collision_free(name, living_room):
    """200 feasible queries: goals drawn collision-free near the rest posture and shown
    reachable, by the path the planner returns within 1 s or, for a goal it does not reach
    in time, by a long search of :data:`PROOF_BUDGET` (a query that search solves counts as
    one the planner failed). A goal no search reaches is not shown feasible: it is left out
    and another drawn, at most :data:`UNPROVEN_AT_MOST` times.

    "Within 1 s" is the planner's processor time, the clock its budget runs on: the verdict
    does not depend on what else the machine runs (the wall-clock times are printed).
    """
    robot = load_robot(name)
    state = initial_state(robot, living_room)
    group = reach_group(robot)
    g = robot.group(group)
    check = IndependentCheck(robot, state)
    assert not check.hit(state.q), "the robot must stand collision-free"
    planner = OmplPlanner(robot, PinocchioCollision(robot), seed=1)
    rng = np.random.default_rng(2)
    drawn = random_queries(robot, state, group, check, 200 + UNPROVEN_AT_MOST + 1, rng)
    solved, times, walls, collisions, queries = 0, [], [], 0, 0
    unproven: list[int] = []
    for k, goal in enumerate(drawn):
        if queries == 200:
            break
        plan = planner.plan(state, group, goal, time_budget=1.0)
        assert plan.processor_time >= 0.0, "the planner measures its processor time"
        if plan.ok and plan.processor_time <= 1.0:
            solved += 1
            np.testing.assert_allclose(plan.path[0], state.q[g.q_indices], atol=1e-9)
            np.testing.assert_allclose(plan.path[-1], goal, atol=1e-9)
            collisions += check.path_hits(state.q, g, plan.path, step=0.01)
        elif not proven_reachable(robot, state, group, goal, check):
            unproven.append(k)
            continue
        queries += 1
        times.append(plan.processor_time)
        walls.append(plan.planning_time)
    rate = solved / max(queries, 1)
    print(f"{name} {group}: solved {solved}/{queries} ({rate:.3f}), median "
          f"{1000 * np.median(times):.1f} ms, p95 {1000 * np.percentile(times, 95):.1f} ms "
          f"of processor time (wall: median {1000 * np.median(walls):.1f} ms, p95 "
          f"{1000 * np.percentile(walls, 95):.1f} ms), "
          f"collisions on re-check {collisions}, goals not shown reachable {unproven}")
    assert queries == 200
    assert len(unproven) <= UNPROVEN_AT_MOST, f"goals no long search reached: {unproven}"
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
    with pytest.raises(PlanningError, match="checks is 'measured', 'exact' or 'fast'"):
        OmplPlanner(robot, planner.collision, checks="sometimes")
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
planner = OmplPlanner(robot, PinocchioCollision(robot), seed=4, checks={checks!r})
for goal in random_queries(robot, state, "r_arm_torso", check, 5, np.random.default_rng(9), 2.0):
    plan = planner.plan(state, "r_arm_torso", goal, time_budget=5.0)
    print(plan.status.value, np.round(plan.path, 9).tobytes().hex()[:4000])
"""


def test_same_seed_same_paths_in_a_fresh_process(living_room_path):
    """OMPL takes one seed per process: a run with the same seed plans the same paths.

    Whichever check is asked first (measured, exact or fast), the answers are the exact
    check's: the paths are the same too.
    """
    import subprocess
    import sys
    from pathlib import Path

    def run(checks):
        script = SAME_SEED_SCRIPT.format(tests=str(Path(__file__).parent),
                                         root=str(Path(__file__).parents[1]),
                                         scene=str(living_room_path), checks=checks)
        return subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                              check=True).stdout

    runs = [run("measured"), run("measured"), run("exact"), run("fast")]
    assert runs[0] == runs[1] == runs[2] == runs[3]
    assert runs[0].count("solved") == 5


def test_bisection_order_visits_every_sample_once_the_end_first():
    for n in (1, 2, 3, 7, 64, 101):
        order = bisection_order(n)
        assert sorted(order) == list(range(n))
        assert order[0] == n - 1
    assert bisection_order(8)[:4] == (7, 3, 1, 5)


def test_edges_get_the_exact_checks_answer_whichever_check_goes_first(living_room):
    robot = load_robot("talos")
    state = initial_state(robot, living_room)
    g = robot.group("r_arm_torso")
    checker = PinocchioCollision(robot).checker(state, "r_arm_torso")
    queries = [_Query(robot, g, state.q, checker, costs, 0.01)
               for costs in (CheckCosts(0.0, 1.0, 1.0), CheckCosts(1.0, 0.0, 0.0))]
    rng = np.random.default_rng(11)
    rest = state.q[g.q_indices]
    lo, hi = robot.lower[g.q_indices], robot.upper[g.q_indices]
    answers = []
    for _ in range(30):
        a = np.clip(rest + rng.uniform(-0.3, 0.3, g.size), lo, hi)
        b = np.clip(a + rng.uniform(-0.6, 0.6, g.size), lo, hi)
        qs = queries[0].fulls(queries[0].edge_samples(a, b))
        reference = not checker.exact_in_collision_batch(qs).any()
        assert queries[0].edge_free(a, b) == queries[1].edge_free(a, b) == reference
        assert queries[0].state_free(b) == queries[1].state_free(b) == (
            not checker.exact_in_collision(queries[0].full(b)))
        answers.append(reference)
    assert 0 < sum(answers) < len(answers)  # both kinds of edge were tried


def test_shortcutting_stops_at_its_deadline():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [2.0, 1.0]])
    calls = []

    def edge_free(a, b):
        calls.append((a, b))
        return True

    rng = np.random.default_rng(0)
    kept = shortcut_path(path, edge_free, rng, deadline=0.0)  # already past
    assert not calls
    np.testing.assert_array_equal(kept, path)
    assert len(shortcut_path(path, edge_free, rng)) == 2  # no deadline: a straight line


def test_an_edge_that_fails_its_check_gets_a_checked_detour(living_room):
    """The search's edges are checked coarsely; one that fails at the resolution is
    replaced by a detour, every edge of which is free at the resolution."""
    robot = load_robot("talos")
    state = initial_state(robot, living_room)
    g = robot.group("r_arm")
    planner = OmplPlanner(robot, PinocchioCollision(robot), seed=5)
    checker, costs = planner._checker(state, g, True, ())
    query = _Query(robot, g, state.q, checker, costs, 0.01)
    check = IndependentCheck(robot, state)
    rng = np.random.default_rng(12)
    a = state.q[g.q_indices]
    for b in random_queries(robot, state, "r_arm", check, 60, rng, spread=1.5):
        if not query.edge_free(a, b):
            break
    else:
        pytest.fail("no blocked edge from the rest posture")
    # the deadline is on the clock the planner's budgets run on (processor time)
    detour = planner._checked(query, np.array([a, b]), np.zeros(1, dtype=bool),
                              "RRTConnect", budget_clock() + 5.0)
    assert detour is not None and len(detour) > 2
    np.testing.assert_array_equal(detour[0], a)
    np.testing.assert_array_equal(detour[-1], b)
    assert check.path_hits(state.q, g, detour) == 0
    # an edge marked checked is kept as it is
    kept = planner._checked(query, np.array([a, b]), np.ones(1, dtype=bool), "RRTConnect",
                            budget_clock() + 5.0)
    assert kept is not None and len(kept) == 2


def test_vertex_reduction_says_which_edges_it_made():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [2.0, 1.0], [2.0, 2.0]])

    def edge_free(a, b):  # from left of x = 1 nothing above y = 0.5 is in sight
        return not (a[0] < 1.0 and b[1] > 0.5)

    reduced, made = reduce_vertices(path, edge_free)
    np.testing.assert_array_equal(reduced, path[[0, 1, 4]])
    assert made.tolist() == [False, True]
