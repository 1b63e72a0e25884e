"""Motion planning: feasible queries are solved collision-free, failures carry their reason."""

import numpy as np
import pytest
from bench.naive import IndependentCheck

from planning_acceptance import random_queries, reach_group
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


@pytest.fixture(scope="module")
def living_room(living_room_path):
    return load_scene(living_room_path)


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


@pytest.mark.parametrize("name", ["tiago", "talos"])
def test_the_path_recheck_counts_what_a_check_of_every_pair_at_every_sample_counts(
        name, living_room):
    """``path_hits`` checks the pairs the group cannot move once per path: it must count
    the same configurations in collision as :meth:`IndependentCheck.hit` at every sample,
    on paths through collisions too (TIAGo's fingers are such pairs, in near contact)."""
    robot = load_robot(name)
    state = initial_state(robot, living_room)
    g = robot.group(reach_group(robot))
    check = IndependentCheck(robot, state)
    rng = np.random.default_rng(11)
    rest = state.q[g.q_indices]
    lo = robot.model.lowerPositionLimit[g.q_indices]
    hi = robot.model.upperPositionLimit[g.q_indices]
    counted = 0
    for _ in range(4):
        path = np.array([rest, *np.clip(rest + rng.normal(0.0, 0.6, (2, g.size)), lo, hi)])
        every = 0
        q = state.q.copy()
        for a, b in zip(path[:-1], path[1:], strict=True):
            n = max(1, int(np.ceil(np.max(np.abs(b - a)) / 0.05)))
            for s in np.linspace(0.0, 1.0, n + 1):
                q[g.q_indices] = a + s * (b - a)
                every += check.hit(q)
        assert check.path_hits(state.q, g, path, step=0.05) == every
        assert check.path_hits(state.q, g, path, step=0.05, broad_phase=True) == every
        counted += every
    assert counted > 0, "some of the paths collide: the count is tested, not only zero"


def test_a_scene_with_the_same_names_and_poses_but_other_shapes_gets_its_own_checker(
        living_room):
    """The planner keeps a checker per world: two scenes whose objects have the same names
    and poses but other shapes are two worlds. A probe's small sphere, far from the arm, in
    one; in the other the same probe (same name, same pose) has a sphere around the hand at
    the goal: there the goal is in collision, though the first scene's plan reached it."""
    from dataclasses import replace

    from taskmatrix.skills.pinocchio.kinematics import PinocchioKinematics
    from taskmatrix.world.pose import Pose
    from taskmatrix.world.shapes import Part, Sphere

    robot = load_robot("talos")
    state = initial_state(robot, living_room)
    g = robot.group("r_arm")
    goal = random_queries(robot, state, "r_arm", IndependentCheck(robot, state), 1,
                          np.random.default_rng(5))[0]
    at_goal = state.copy()
    at_goal.q[g.q_indices] = goal
    PinocchioKinematics(robot).update(at_goal)
    hand = at_goal.frames["hand.right"].translation
    P = Pose(np.eye(3), np.array([3.0, 3.0, 0.5]))  # the probe's pose, in both scenes
    ball = living_room.objects["ball"]

    def with_probe(part: Part):
        probe = replace(ball, name="probe", parts=(part,), pose=P, floating=True,
                        graspable=False, graspable_parts=(), motion=None, location=None)
        return replace(living_room, objects={**living_room.objects, "probe": probe})

    far = with_probe(Part(Sphere(0.01)))
    around = with_probe(Part(Sphere(0.08), Pose(np.eye(3), hand - P.translation)))
    planner = OmplPlanner(robot, PinocchioCollision(robot), seed=3)
    assert planner.plan(initial_state(robot, far), "r_arm", goal).ok
    blocked = planner.plan(initial_state(robot, around), "r_arm", goal)
    assert blocked.status == PlanStatus.GOAL_IN_COLLISION, blocked.reason
    assert "probe" in blocked.reason


SAME_SEED_SCRIPT = """
import sys, numpy as np
sys.path.insert(0, {tests!r})
sys.path.insert(0, {root!r})
from bench.naive import IndependentCheck
from bench.planning import blocked_pairs
from planning_acceptance import random_queries
from taskmatrix.robot.model import load_robot
from taskmatrix.skills.pinocchio.collision import PinocchioCollision
from taskmatrix.skills.pinocchio.planning import OmplPlanner, _Query
from taskmatrix.skills.pinocchio.world import initial_state
from taskmatrix.world.scene import load_scene
robot = load_robot("talos")
state = initial_state(robot, load_scene({scene!r}))
check = IndependentCheck(robot, state)
planner = OmplPlanner(robot, PinocchioCollision(robot), seed=4, checks={checks!r})
for goal in random_queries(robot, state, "r_arm_torso", check, 5, np.random.default_rng(9), 2.0):
    plan = planner.plan(state, "r_arm_torso", goal, time_budget=5.0)
    print(plan.status.value, len(plan.path), np.round(plan.path, 9).tobytes().hex()[:4000])
# then queries whose straight edge is blocked: the search and the simplifier both run
g = robot.group("r_arm_torso")
query = _Query(robot, g, state.q, *planner._checker(state, g, True, ()), 0.01)
collision = PinocchioCollision(robot)
for start, goal in blocked_pairs(robot, query, state, collision.checker(state), 3, seed=8):
    st = state.copy()
    st.q[g.q_indices] = start
    plan = planner.plan(st, "r_arm_torso", goal, time_budget=5.0)
    print(plan.status.value, len(plan.path), np.round(plan.path, 9).tobytes().hex()[:4000])
"""


def test_same_seed_same_paths_in_a_fresh_process(living_room_path):
    """OMPL takes one seed per process: a run with the same seed plans the same paths,
    those of free queries and of queries whose straight edge is blocked (there the
    simplifier draws from OMPL's seeded generator too).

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
    lines = runs[0].splitlines()
    assert len(lines) == 8 and all(line.startswith("solved") for line in lines)
    assert all(int(line.split()[1]) > 2 for line in lines[5:])  # searched: not the direct edge


def test_a_query_plans_the_same_path_whatever_ran_before_it(living_room):
    """Each query draws its own random numbers (a digest of the seed and the query): other
    queries in between, in this process, change nothing; another seed does."""
    robot = load_robot("talos")
    state = initial_state(robot, living_room)
    goal = np.array([0.85, 1.75, np.pi / 2])  # past the table's corner: a search
    planner = OmplPlanner(robot, PinocchioCollision(robot), seed=2)
    first = planner.plan(state, "base", goal, time_budget=5.0)
    assert first.status is PlanStatus.SOLVED and len(first.path) > 2
    for other in ([-1.5, 1.5, 0.0], [2.0, -1.0, 1.0]):  # random numbers drawn in between
        planner.plan(state, "base", np.array(other), time_budget=5.0)
    again = planner.plan(state, "base", goal, time_budget=5.0)
    np.testing.assert_array_equal(again.path, first.path)
    # another attempt, or the same query later in a run, draws other numbers
    others = {planner.plan(state, "base", goal, time_budget=5.0, attempt=a).path.tobytes()
              for a in (1, 2)}
    later = state.copy()
    later.time += 0.5
    others.add(planner.plan(later, "base", goal, time_budget=5.0).path.tobytes())
    assert len(others | {first.path.tobytes()}) >= 3  # at most one of them repeats a path
    paths = {OmplPlanner(robot, PinocchioCollision(robot), seed=s).plan(
        state, "base", goal, time_budget=5.0).path.tobytes() for s in (3, 4, 5)}
    assert len(paths | {first.path.tobytes()}) > 1  # the seed does matter


def test_the_base_searches_within_the_scene_and_loses_no_path(living_room):
    """A planar base samples the scene's box grown by the robot's reach, not its 10 m
    limits; outside that box the robot touches nothing whatever its arm does (so a path
    clamped to the box stays free): checked on random arm postures, and on the box's edge."""
    from taskmatrix.skills.pinocchio.planning import _sampling_box

    robot = load_robot("talos")
    state = initial_state(robot, living_room)
    g = robot.combine("base+right_arm_torso", ["base", "right_arm_torso"])
    checker = PinocchioCollision(robot).checker(state)  # a combined group's: all joints move
    floor = checker.floor_bounds()
    assert floor is not None
    low, high = floor
    # the room's walls are within it, by the robot's reach and no more than 2 m
    assert np.all(low < [-3.05, -2.55]) and np.all(high > [3.05, 2.55])
    assert np.all(low > [-5.05, -4.55]) and np.all(high < [5.05, 4.55])
    box_lo, box_hi = _sampling_box(g, checker, robot.lower[g.q_indices],
                                   robot.upper[g.q_indices], [state.q[g.q_indices]])
    ix = [list(g.joints).index("base_x"), list(g.joints).index("base_y")]
    np.testing.assert_allclose(box_lo[ix], low)
    np.testing.assert_allclose(box_hi[ix], high)
    rng = np.random.default_rng(4)
    lo, hi = robot.lower[g.q_indices], robot.upper[g.q_indices]
    free_q = []
    for _ in range(200):
        x = rng.uniform(np.maximum(lo, -50), np.minimum(hi, 50))
        q = state.q.copy()
        q[g.q_indices] = x
        if checker.in_collision(q) or checker.exact_in_collision_all_pairs(q):
            continue  # a self-contact of the arm (or the spheres'): not the box's business
        free_q.append(q)
    assert len(free_q) > 20
    edge = 0
    for q in free_q:  # on the box's edge, at every heading
        q = q.copy()
        side = rng.integers(4)
        q[ix[side % 2]] = (low if side < 2 else high)[side % 2]
        q[ix[1 - side % 2]] = rng.uniform(low[1 - side % 2], high[1 - side % 2])
        assert not checker.in_collision(q) and not checker.exact_in_collision_all_pairs(q)
        edge += 1
    assert edge == len(free_q)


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


# -- OMPL's path simplifier ---------------------------------------------------------------------
class _SlabChecker:
    """A toy checker for a 2-dof group: contact inside thin slabs |x - c| < w (any y) and
    inside axis-aligned boxes; exact check only (the fast one would never be asked)."""

    def __init__(self, slabs=(), boxes=()):
        self.slabs, self.boxes = list(slabs), list(boxes)

    def exact_in_collision(self, q):
        x, y = q[0], q[1]
        return (any(abs(x - c) < w for c, w in self.slabs)
                or any(lo[0] < x < hi[0] and lo[1] < y < hi[1] for lo, hi in self.boxes))

    in_collision = exact_in_collision

    def in_collision_batch(self, qs):
        return np.array([self.exact_in_collision(q) for q in qs])


def _toy_query(checker, resolution=0.01):
    from types import SimpleNamespace

    robot = SimpleNamespace(lower=np.array([-2.0, -2.0]), upper=np.array([2.0, 2.0]),
                            continuous=np.array([False, False]))
    group = SimpleNamespace(name="toy", size=2, q_indices=np.array([0, 1]))
    return _Query(robot, group, np.zeros(2), checker, CheckCosts(0.0, 1.0, 1.0), resolution)


def test_the_pieces_ompl_leaves_unchecked_are_checked():
    """OMPL takes the pieces of a free edge to be free; at a resolution they are sampled
    elsewhere than the whole edge was. A slab between two samples of the whole edge, on a
    sample of a half: the whole edge passes, the path cut in halves does not."""
    from taskmatrix.skills.pinocchio.planning import ompl_simplified

    query = _toy_query(_SlabChecker(slabs=[(0.2475, 0.0003)]))
    path = np.array([[0.0, 0.0], [0.99, 0.0], [0.99, 0.5]])
    assert query.edge_free(path[0], path[1]) and query.edge_free(path[1], path[2])
    assert not query.edge_free(path[0], (path[0] + path[1]) / 2)  # the first half's samples
    halved, free = ompl_simplified(query, path, lambda simplifier, p: p.subdivide())
    assert len(halved) == 5 and not free
    same, free = ompl_simplified(query, path, lambda simplifier, p: None)
    np.testing.assert_array_equal(same, path)
    assert free  # the edges given are taken as checked


def test_ompl_shortcuts_keep_the_ends_and_every_edge_free():
    """Around a box, through thin slabs: whatever OMPL makes, the path returned has the same
    ends, is no longer, and every edge of it passes the check at the resolution."""
    from taskmatrix.skills.pinocchio.planning import _reseed_ompl, ompl_shortcuts

    # called alone, the simplifier draws from OMPL's generator as seeded here; enough
    # paths that the claim holds for any seed (13-16 of 48 shortened over OMPL seeds 0, 1,
    # 2, 5; 12 paths gave 1-3)
    _reseed_ompl(1)
    rng = np.random.default_rng(3)
    shortened = 0
    for _ in range(48):
        slabs = [(float(c), 0.0004) for c in rng.uniform(-1.0, 1.0, 6)]
        query = _toy_query(_SlabChecker(slabs, boxes=[((-0.3, -0.3), (0.3, 0.3))]))
        # a detour around the box, its vertices jittered, every edge checked free
        corners = np.array([[-1.0, -1.0], [-1.0, 0.6], [0.0, 0.8], [1.0, 0.6], [1.0, 1.0]])
        path = corners + rng.uniform(-0.05, 0.05, corners.shape)
        if not all(query.edge_free(a, b) for a, b in zip(path[:-1], path[1:], strict=True)):
            continue
        out = ompl_shortcuts(query, path)
        np.testing.assert_array_equal(out[0], path[0])
        np.testing.assert_array_equal(out[-1], path[-1])
        assert all(query.edge_free(a, b) for a, b in zip(out[:-1], out[1:], strict=True))
        length = lambda p: np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))  # noqa: E731
        assert length(out) <= length(path) + 1e-12
        shortened += length(out) < length(path) - 1e-6
    assert shortened >= 3  # it did shorten paths, not only hand them back


