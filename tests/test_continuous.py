"""Continuous joints: one unbounded angle a joint, the shortest way round everywhere.

A small arm written here (shoulder yaw, shoulder and elbow pitch, a continuous wrist roll, a
finger) checks each piece: loading, the angle helpers, IK, planning on SO(2), timing and the
postural condition. PR2 (example-robot-data), whose forearm and wrist rolls are continuous,
checks the whole on a real robot.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from taskmatrix.conditions.postural import Postural
from taskmatrix.robot.model import Robot, load_robot
from taskmatrix.skills.pinocchio import make_body, make_skills
from taskmatrix.skills.pinocchio.planning import CheckCosts, _Query
from taskmatrix.skills.pinocchio.world import initial_state
from taskmatrix.skills.types import PlanStatus, PoseTarget
from taskmatrix.world.angles import joint_difference, nearest_equivalent, unwrap_path, wrap_angle
from taskmatrix.world.scene import Bounds, Scene

ARM_URDF = """<?xml version="1.0"?>
<robot name="rollarm">
  <link name="base_link">
    <collision><geometry><box size="0.2 0.2 0.1"/></geometry></collision>
  </link>
  <link name="upper"><collision><origin xyz="0 0 0.15"/>
    <geometry><cylinder radius="0.03" length="0.2"/></geometry></collision></link>
  <link name="shoulder"/>
  <link name="fore"><collision><origin xyz="0 0 0.15"/>
    <geometry><cylinder radius="0.03" length="0.2"/></geometry></collision></link>
  <link name="wrist"><collision><origin xyz="0 0 0.02"/>
    <geometry><box size="0.02 0.04 0.04"/></geometry></collision></link>
  <link name="finger"><collision><origin xyz="0 0 0.02"/>
    <geometry><box size="0.01 0.01 0.04"/></geometry></collision></link>
  <link name="tool"/>
  <joint name="yaw" type="revolute"><parent link="base_link"/><child link="shoulder"/>
    <origin xyz="0 0 0.05"/><axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="2"/></joint>
  <joint name="pitch" type="revolute"><parent link="shoulder"/><child link="upper"/>
    <axis xyz="0 1 0"/><limit lower="-1.5" upper="1.5" effort="10" velocity="2"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="2"/></joint>
  <joint name="roll" type="continuous"><parent link="fore"/><child link="wrist"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit effort="5" velocity="3"/></joint>
  <joint name="grip" type="prismatic"><parent link="wrist"/><child link="finger"/>
    <origin xyz="0 0.03 0.06"/><axis xyz="0 1 0"/>
    <limit lower="0" upper="0.02" effort="5" velocity="0.1"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="wrist"/><child link="tool"/>
    <origin xyz="0 0 0.1"/></joint>
</robot>
"""

ARM_PROFILE = """name: rollarm
urdf: {urdf}
base: {{type: fixed}}
groups:
  arm: [yaw, pitch, elbow, roll]
hands:
  right:
    arm: arm
    grasp_frame: tool
    approach_axis: [0, 0, 1]
    fingers:
      grip: {{open: 0.02, closed: 0.0}}
postures:
  bent: {{pitch: 0.5, elbow: 1.0, roll: 3.0}}
  turned: {{roll: -3.0}}
rest: [bent]
"""


@pytest.fixture(scope="module")
def arm(tmp_path_factory) -> Robot:
    here: Path = tmp_path_factory.mktemp("rollarm")
    (here / "rollarm.urdf").write_text(ARM_URDF)
    profile = here / "rollarm.yaml"
    profile.write_text(ARM_PROFILE.format(urdf=here / "rollarm.urdf"))
    return load_robot(profile, cache=False)


def empty_scene() -> Scene:
    return Scene(name="empty", objects={}, bounds=Bounds(np.array([-2.0, -2.0]),
                                                         np.array([2.0, 2.0])))


def roll_of(robot: Robot, q: np.ndarray) -> float:
    return float(q[robot.model.joints[robot.model.getJointId("roll")].idx_q])


# -------------------------------------------------------------------------------------------
# the angle helpers
def test_wrap_and_difference_take_the_shortest_way():
    assert wrap_angle(np.array([math.pi + 0.1]))[0] == pytest.approx(-math.pi + 0.1)
    assert wrap_angle(np.array([-7.0]))[0] == pytest.approx(-7.0 + 2 * math.pi)
    mask = np.array([False, True])
    d = joint_difference(np.array([3.0, 3.0]), np.array([-3.0, -3.0]), mask)
    assert d == pytest.approx([-6.0, 2 * math.pi - 6.0])
    # no continuous entry: exactly b - a, bit for bit
    a, b = np.array([0.1, 0.7]), np.array([0.3, -0.2])
    assert np.array_equal(joint_difference(a, b, np.zeros(2, bool)), b - a)
    assert np.array_equal(nearest_equivalent(b, a, None), b)
    assert nearest_equivalent(np.array([0.0, -3.0]), np.array([0.0, 3.0]), mask)[1] == \
        pytest.approx(2 * math.pi - 3.0)


def test_unwrap_path_steps_the_short_way_and_leaves_other_entries_alone():
    path = np.array([[0.123, 3.0], [0.456, -3.0], [0.789, -2.0]])
    out = unwrap_path(path, np.array([False, True]))
    assert np.array_equal(out[:, 0], path[:, 0])
    assert out[:, 1] == pytest.approx([3.0, 2 * math.pi - 3.0, 2 * math.pi - 2.0])


# -------------------------------------------------------------------------------------------
# the pieces, on the small arm
def test_the_arm_loads_with_one_angle_for_its_continuous_joint(arm):
    assert arm.continuous_joints == ("roll",)
    # the arm's own five joints, after the fixed base's mount (docs/porting.md)
    from taskmatrix.robot.model import MOUNT_COORDINATES
    assert tuple(arm.coordinate_names[:4]) == MOUNT_COORDINATES
    assert arm.nq == arm.model.nv == 4 + 5
    i = arm.coordinate_names.index("roll")
    assert arm.continuous.tolist() == [n == "roll" for n in arm.coordinate_names]
    assert arm.lower[i] == -np.inf and arm.upper[i] == np.inf
    assert (arm.sample_lower[i], arm.sample_upper[i]) == (-math.pi, math.pi)
    assert arm.group("arm").size == 4
    assert roll_of(arm, arm.q_rest) == 3.0
    assert arm.within_limits(arm.q_rest + 10.0 * arm.continuous)
    # the same kinematics as Pinocchio's continuous joint (cos, sin)
    import pinocchio as pin

    from taskmatrix.robot.model import pinocchio_quiet
    with pinocchio_quiet():
        original = pin.buildModelFromXML(ARM_URDF)
    jm = original.joints[original.getJointId("roll")]
    assert (jm.nq, jm.nv) == (2, 1)
    for angle in (0.0, 3.0, 4.0, -10.0):
        q = arm.q_rest.copy()
        q[i] = angle
        q2 = np.concatenate([q[4:i], [math.cos(angle), math.sin(angle)], q[i + 1:]])
        d1, d2 = arm.model.createData(), original.createData()
        pin.framesForwardKinematics(arm.model, d1, q)
        pin.framesForwardKinematics(original, d2, q2)
        f1, f2 = arm.model.getFrameId("tool"), original.getFrameId("tool")
        root = arm.model.getFrameId(original.frames[1].name)  # the URDF's root link
        assert np.allclose((d1.oMf[root].inverse() * d1.oMf[f1]).homogeneous,
                           d2.oMf[f2].homogeneous, atol=1e-12)


def test_ik_turns_the_roll_past_pi_the_short_way(arm):
    kin = make_skills(arm).kinematics
    q_start = arm.q_rest.copy()  # roll at 3.0
    q_goal = q_start.copy()
    i = arm.coordinate_names.index("roll")
    q_goal[i] = -3.0  # the same as 2 pi - 3 = 3.28: 0.28 rad on, past pi
    target = PoseTarget(kin.hand_pose(q_goal, "right"))
    result = kin.solve("right", target, q_start, use_torso=False)
    assert result.ok
    assert result.q[i] == pytest.approx(2 * math.pi - 3.0, abs=2e-2)  # not -3.0, not clamped
    assert np.allclose(kin.hand_pose(result.q, "right").translation,
                       target.T_world_target.translation, atol=2e-3)


def test_a_plan_goes_the_short_way_round_across_pi(arm):
    skills = make_skills(arm, seed=3)
    state = initial_state(arm, empty_scene())
    i = arm.coordinate_names.index("roll")
    goal = state.q.copy()
    goal[i] = -3.0
    plan = skills.planner.plan(state, "arm", goal, time_budget=5.0)
    assert plan.status is PlanStatus.SOLVED, plan.reason
    k = list(plan.joints).index("roll")
    rolls = plan.path[:, k]
    assert rolls[0] == 3.0
    assert rolls[-1] == pytest.approx(2 * math.pi - 3.0)  # 0.28 rad the short way, not 6
    assert np.all(np.diff(rolls) >= -1e-12)
    trajectory = skills.timing.rescale("arm", plan.path)
    samples = trajectory.positions[:, k]
    assert samples.min() >= 3.0 - 1e-6 and samples.max() <= 2 * math.pi - 3.0 + 1e-6
    # 0.28 rad at under 3 rad/s: well under a second (6 rad the long way would take 2 s+)
    assert trajectory.times[-1] < 1.0


def test_the_search_plans_on_so2(arm):
    """OMPL's own search (not the direct edge) with the roll on SO(2): its path is made
    continuous from the start, each edge the short way, and every edge is collision-free.
    """
    skills = make_skills(arm, seed=5)
    state = initial_state(arm, empty_scene())
    g = arm.group("arm")
    checker = skills.collision.checker(state, group="arm")
    query = _Query(arm, g, state.q, checker, CheckCosts(0.0, 1.0, 1.0), 0.02)
    assert query.angles.tolist() == [3]
    space = query.make_space(arm.lower[g.q_indices], arm.upper[g.q_indices])
    assert space.getSubspaceCount() == 2
    start = state.q[g.q_indices].copy()
    start[3] = 3.0 + 4 * math.pi  # two turns on: the path starts where the joint is
    goal = start.copy()
    goal[[0, 3]] = [-1.0, -3.0]
    found = skills.planner._search(query, start, [goal], "RRTConnect",
                                   float("inf"), 0.02)
    assert found is not None
    assert np.array_equal(found[0], start)
    assert np.max(np.abs(np.diff(found[:, 3]))) <= math.pi
    assert found[-1, 3] == pytest.approx(2 * math.pi - 3.0 + 4 * math.pi)
    assert all(query.edge_free(a, b) for a, b in zip(found[:-1], found[1:], strict=True))


def test_edge_samples_go_the_short_way(arm):
    skills = make_skills(arm)
    state = initial_state(arm, empty_scene())
    g = arm.group("arm")
    checker = skills.collision.checker(state, group="arm")
    query = _Query(arm, g, state.q, checker, CheckCosts(0.0, 1.0, 1.0), 0.01)
    a = state.q[g.q_indices].copy()
    b = a.copy()
    b[3] = -3.0
    samples = query.edge_samples(a, b)
    assert len(samples) == 29  # 0.283 rad in steps of at most 0.01
    assert samples[-1, 3] == pytest.approx(2 * math.pi - 3.0)


def test_postural_compares_modulo_two_pi(arm):
    body = make_body(arm)
    state = initial_state(arm, empty_scene())
    i = arm.coordinate_names.index("roll")
    state.q[i] = -3.0 + 2 * math.pi  # 'turned' is roll -3.0: the same angle
    assert Postural("turned").evaluate(state, body).value
    state.q[i] = -3.0 + 2 * math.pi + 0.1
    result = Postural("turned").evaluate(state, body)
    assert not result.value and "roll is 0.1000" in result.reason


def test_starts_drawn_for_inverse_kinematics_keep_within_the_limits(arm):
    """``Body.drawn``: the entries asked for drawn within their limits, a continuous joint's
    in [-pi, pi); the others as they were; the same generator state, the same draw."""
    body = make_body(arm)
    idx = body.group_indices(body.hands["right"].arm)
    q = np.full(arm.nq, 0.123)
    draws = np.array([body.drawn(q, idx, np.random.default_rng(s)) for s in range(200)])
    rest = np.setdiff1d(np.arange(arm.nq), idx)
    assert np.all(draws[:, rest] == 0.123)
    lower, upper = body.lower[idx], body.upper[idx]
    bounded = np.isfinite(lower)
    assert np.all(draws[:, idx][:, bounded] >= lower[bounded])
    assert np.all(draws[:, idx][:, bounded] <= upper[bounded])
    assert (~bounded).any(), "the arm's roll is continuous"
    free = draws[:, idx][:, ~bounded]
    assert np.all((free >= -math.pi) & (free < math.pi)) and free.std() > 1.0
    np.testing.assert_array_equal(body.drawn(q, idx, np.random.default_rng(7)), draws[7])


# -------------------------------------------------------------------------------------------
# PR2
@pytest.fixture(scope="module")
def pr2(tmp_path_factory) -> Robot:
    from example_robot_data import getModelPath

    from taskmatrix.cli import main

    root = Path(getModelPath("pr2_description/urdf/pr2.urdf")) / "pr2_description"
    out = tmp_path_factory.mktemp("pr2") / "pr2.yaml"
    code = main(["port", str(root / "urdf" / "pr2.urdf"), "--srdf", str(root / "srdf" / "pr2.srdf"),
                      "-o", str(out)])
    assert code == 0
    return load_robot(out, cache=False)


def test_pr2_has_seven_joint_arms(pr2):
    assert set(pr2.continuous_joints) == {"r_forearm_roll_joint", "r_wrist_roll_joint",
                                          "l_forearm_roll_joint", "l_wrist_roll_joint"}
    assert pr2.hands["right"].arm.size == 7
    assert pr2.nq == pr2.model.nv


def test_pr2_wrist_roll_past_pi_and_a_plan_across_it(pr2):
    skills = make_skills(pr2, seed=1)
    state = initial_state(pr2, empty_scene())
    arm = pr2.hands["right"].arm
    i = pr2.coordinate_names.index("r_wrist_roll_joint")
    q_start = pr2.q_neutral.copy()  # its drafted rest posture has the forearms touching
    for joint, value in (("r_elbow_flex_joint", -1.0), ("r_wrist_flex_joint", -1.0)):
        q_start[pr2.coordinate_names.index(joint)] = value  # the rolls' axes apart
    q_start[i] = 3.0
    state.q[:] = q_start
    q_goal = q_start.copy()
    q_goal[i] = -2.9  # 0.38 rad on past pi
    target = PoseTarget(skills.kinematics.hand_pose(q_goal, "right"))
    result = skills.kinematics.solve("right", target, q_start, use_torso=False)
    assert result.ok, result.reason
    assert result.q[i] > math.pi  # turned on past pi, not back round
    plan = skills.planner.plan(state, arm.name, result.q, time_budget=5.0)
    assert plan.status is PlanStatus.SOLVED, plan.reason
    k = list(plan.joints).index("r_wrist_roll_joint")
    rolls = plan.path[:, k]
    assert rolls[0] == 3.0 and rolls[-1] == pytest.approx(result.q[i])
    assert np.all(np.abs(rolls - 3.2) < 0.5)  # never the long way round through 0
