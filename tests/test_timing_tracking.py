"""Trajectory rescaling (TOPP-RA) and tracking (kinematic, PD, computed torque)."""

import numpy as np
import pytest

from conftest import loadable_robots
from taskmatrix.errors import PlanningError
from taskmatrix.robot.model import load_robot
from taskmatrix.skills.pinocchio.timing import ToppraTiming
from taskmatrix.skills.pinocchio.tracking import DynamicTracking, KinematicTracking


def _random_path(robot, group, rng, n=4, spread=0.8):
    lo, hi = robot.lower[group.q_indices], robot.upper[group.q_indices]
    pts = [robot.q_rest[group.q_indices]]
    for _ in range(n - 1):
        pts.append(np.clip(pts[-1] + rng.uniform(-spread, spread, group.size), lo, hi))
    return np.array(pts)


@pytest.mark.parametrize("name", loadable_robots())
def test_toppra_respects_limits_within_one_percent(name):
    robot = load_robot(name)
    timing = ToppraTiming(robot)
    rng = np.random.default_rng(7)
    for side, hand in robot.hands.items():
        for _ in range(5):
            path = _random_path(robot, hand.arm, rng)
            traj = timing.rescale(hand.arm, path)
            vel, acc = timing.limits(hand.arm)
            assert np.max(np.abs(traj.velocities) / vel) <= 1.01, side
            assert np.max(np.abs(traj.accelerations) / acc) <= 1.01, side
            np.testing.assert_allclose(traj.positions[0], path[0], atol=1e-9)
            np.testing.assert_allclose(traj.positions[-1], path[-1], atol=1e-9)
            assert np.all(np.diff(traj.times) > 0)
            lo, hi = robot.lower[hand.arm.q_indices], robot.upper[hand.arm.q_indices]
            assert np.all(traj.positions >= lo - 1e-6) and np.all(traj.positions <= hi + 1e-6)


def test_speed_factor_slows_the_trajectory():
    robot = load_robot("talos")
    group = robot.group("r_arm")
    path = _random_path(robot, group, np.random.default_rng(1))
    fast = ToppraTiming(robot).rescale(group, path, speed_factor=1.0)
    slow = ToppraTiming(robot).rescale(group, path, speed_factor=0.25)
    assert slow.duration > 2.0 * fast.duration


def test_degenerate_and_bad_paths():
    robot = load_robot("talos")
    group = robot.group("r_arm")
    still = ToppraTiming(robot).rescale(group, np.array([robot.q_rest[group.q_indices]] * 3))
    assert still.duration == 0.0
    with pytest.raises(PlanningError, match=r"shape \(N, 7\)"):
        ToppraTiming(robot).rescale(group, np.zeros((3, 5)))
    with pytest.raises(PlanningError, match="speed factor"):
        ToppraTiming(robot).rescale(group, np.zeros((3, 7)), speed_factor=2.0)


def test_kinematic_tracking_follows_exactly():
    robot = load_robot("talos")
    group = robot.group("l_arm")
    traj = ToppraTiming(robot).rescale(group, _random_path(robot, group,
                                                            np.random.default_rng(3)))
    result = KinematicTracking(robot).track(traj, robot.q_rest)
    np.testing.assert_allclose(result.positions[-1], traj.positions[-1])
    assert result.max_joint_error == 0.0


@pytest.mark.parametrize("name", ["talos", "romeo", "g1"])
def test_pd_and_computed_torque_both_reach_the_target(name):
    """The paper's claim: tasks work about the same under PD and computed torque."""
    robot = load_robot(name)
    side = "right"
    hand = robot.hands[side]
    traj = ToppraTiming(robot).rescale(hand.arm, _random_path(robot, hand.arm,
                                                               np.random.default_rng(11)))
    tracker = DynamicTracking(robot)
    errors = {}
    for controller in ("pd", "computed-torque"):
        res = tracker.track(traj, robot.q_rest, controller=controller, frame=hand.grasp_frame)
        errors[controller] = res
        print(f"{name} {controller}: max joint error {res.max_joint_error:.4f} rad, "
              f"final hand error {1000 * res.final_frame_error:.3f} mm")
        assert res.final_frame_error < 0.01, controller
    # about the same: both end at the target; computed torque tracks tighter on the way
    assert errors["computed-torque"].max_joint_error <= errors["pd"].max_joint_error + 1e-9


def test_dynamic_tracking_rejects_the_base_and_unknown_controllers():
    robot = load_robot("talos")
    base = robot.group("base")
    traj = ToppraTiming(robot).rescale(base, np.array([[0, 0, 0], [0.5, 0, 0]]))
    with pytest.raises(PlanningError, match="holds the base fixed"):
        DynamicTracking(robot).track(traj, robot.q_rest, controller="pd")
    arm = robot.group("r_arm")
    traj = ToppraTiming(robot).rescale(arm, _random_path(robot, arm, np.random.default_rng(0)))
    with pytest.raises(PlanningError, match="unknown controller 'lqr'"):
        DynamicTracking(robot).track(traj, robot.q_rest, controller="lqr")
