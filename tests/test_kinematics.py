"""Kinematics: forward kinematics and Jacobians against Pinocchio and finite differences,
inverse kinematics on every kind of target, world-state updates, input checks, and the
acceptance test over random reachable hand poses."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from taskmatrix.errors import KinematicsError
from taskmatrix.robot.model import Robot, bundled_robots, load_robot
from taskmatrix.skills.interfaces import Kinematics
from taskmatrix.skills.pinocchio.kinematics import (
    PinocchioKinematics,
    reachable_hand_poses,
    swing,
)
from taskmatrix.skills.types import IKStatus, PoseTarget
from taskmatrix.world.pose import Pose
from taskmatrix.world.scene import Bounds, Scene
from taskmatrix.world.state import Attachment, WorldState


@pytest.fixture(params=bundled_robots())
def robot(request: pytest.FixtureRequest) -> Robot:
    """Every bundled robot: one that fails to load fails the test."""
    return load_robot(request.param)


@pytest.fixture
def kin(robot: Robot) -> PinocchioKinematics:
    return PinocchioKinematics(robot)


def test_implements_the_kinematics_interface(talos: Robot) -> None:
    kinematics: Kinematics = PinocchioKinematics(talos)  # checked by mypy, structurally
    for name in ("frame_pose", "hand_pose", "jacobian", "solve", "update"):
        assert callable(getattr(kinematics, name))


@pytest.fixture(scope="module")
def talos() -> Robot:
    return load_robot("talos")


def random_configuration(robot: Robot, rng: np.random.Generator) -> np.ndarray:
    """Uniform within the limits (a continuous joint's angle in [-pi, pi)); the base within
    2 m of the origin."""
    lower, upper = robot.sample_lower.copy(), robot.sample_upper.copy()
    if "base" in robot.groups:
        base = robot.groups["base"].q_indices
        lower[base], upper[base] = np.maximum(lower[base], -2.0), np.minimum(upper[base], 2.0)
    return rng.uniform(lower, upper)


def reachable(robot: Robot, kin: PinocchioKinematics, side: str, seed: int
              ) -> tuple[Pose, np.ndarray]:
    """A pose hand ``side`` reaches (arm and torso), and the configuration that reaches it."""
    chain = kin.chain(side)
    rng = np.random.default_rng(seed)
    q = np.array(robot.q_rest)
    q[chain.q_indices] = rng.uniform(robot.sample_lower[chain.q_indices],
                                     robot.sample_upper[chain.q_indices])
    return kin.hand_pose(q, side), q


def check_chain_only(robot: Robot, kin: PinocchioKinematics, side: str, q_start: np.ndarray,
                     q: np.ndarray, **chain_args: bool) -> None:
    """Joints outside the chain exactly at ``q_start``; all within the limits."""
    others = np.setdiff1d(np.arange(robot.nq), kin.chain(side, **chain_args).q_indices)
    np.testing.assert_array_equal(q[others], q_start[others])
    assert robot.within_limits(q)


# ---------------------------------------------------------------------------------------------
# forward kinematics and Jacobians


def test_frame_poses_match_pinocchio(robot: Robot, kin: PinocchioKinematics) -> None:
    rng = np.random.default_rng(1)
    data = robot.model.createData()
    names = [str(f.name) for f in robot.model.frames]
    picked = [names[i] for i in rng.choice(len(names), size=min(10, len(names)), replace=False)]
    for _ in range(5):
        q = random_configuration(robot, rng)
        pin.framesForwardKinematics(robot.model, data, q)
        for frame in picked:
            expected = data.oMf[robot.model.getFrameId(frame)]
            pose = kin.frame_pose(q, frame)
            np.testing.assert_allclose(pose.rotation, expected.rotation, atol=1e-12)
            np.testing.assert_allclose(pose.translation, expected.translation, atol=1e-12)
        for side, hand in robot.hands.items():
            expected = data.oMf[hand.grasp_frame_id]
            for pose in (kin.hand_pose(q, side), kin.frame_pose(q, f"hand.{side}"),
                         kin.frame_pose(q, hand.grasp_frame)):
                np.testing.assert_allclose(pose.matrix(), expected.homogeneous, atol=1e-12)
        if robot.head is not None:
            expected = data.oMf[robot.head.view_frame_id]
            np.testing.assert_allclose(kin.frame_pose(q, "head.view").matrix(),
                                       expected.homogeneous, atol=1e-12)


def finite_difference_jacobian(robot: Robot, kin: PinocchioKinematics, q: np.ndarray,
                               frame: str, v_indices: np.ndarray, h: float = 1e-6
                               ) -> np.ndarray:
    """Central differences: linear velocity of the origin, angular velocity, world axes."""
    J = np.zeros((6, v_indices.size))
    for column, v in enumerate(v_indices):
        dv = np.zeros(robot.model.nv)
        dv[v] = h
        plus = kin.frame_pose(pin.integrate(robot.model, q, dv), frame)
        minus = kin.frame_pose(pin.integrate(robot.model, q, -dv), frame)
        J[:3, column] = (plus.translation - minus.translation) / (2 * h)
        J[3:, column] = pin.log3(plus.rotation @ minus.rotation.T) / (2 * h)
    return J


def test_jacobians_match_finite_differences(robot: Robot, kin: PinocchioKinematics) -> None:
    rng = np.random.default_rng(2)
    for side in robot.hands:
        group = kin.chain(side, use_torso=True, use_base=True)  # arm + torso + base
        for _ in range(4):
            q = random_configuration(robot, rng)
            J = kin.jacobian(q, f"hand.{side}", group.name)
            assert J.shape == (6, group.size)
            expected = finite_difference_jacobian(robot, kin, q, f"hand.{side}",
                                                  group.v_indices)
            np.testing.assert_allclose(J, expected, atol=1e-6)


def test_jacobian_groups_and_columns(talos: Robot) -> None:
    kin = PinocchioKinematics(talos)
    q = random_configuration(talos, np.random.default_rng(3))
    full = kin.jacobian(q, "hand.right")
    assert full.shape == (6, talos.model.nv)
    arm = talos.hands["right"].arm
    np.testing.assert_array_equal(kin.jacobian(q, "hand.right", arm.name),
                                  full[:, arm.v_indices])
    joined = kin.jacobian(q, "hand.right", f"base+torso+{arm.name}")
    combined = talos.combine("x", ["base", "torso", arm.name])
    np.testing.assert_array_equal(joined, full[:, combined.v_indices])
    left_arm = talos.hands["left"].arm  # another chain: no effect on the right hand
    np.testing.assert_array_equal(kin.jacobian(q, "hand.right", left_arm.name), 0.0)


def test_swing_derivative_matches_finite_differences() -> None:
    rng = np.random.default_rng(4)
    h = 1e-6
    for _ in range(20):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R = pin.exp3(rng.normal(size=3))
        vector, angle, derivative = swing(R, axis)
        u = R @ axis
        assert angle == pytest.approx(np.arccos(np.clip(axis @ u, -1, 1)), abs=1e-9)
        assert abs(vector @ axis) < 1e-9
        # the swing tilts ``axis`` onto ``u``; what is left is a twist about ``axis``
        twist = pin.exp3(vector).T @ R
        np.testing.assert_allclose(twist @ axis, axis, atol=1e-9)
        expected = np.zeros((3, 3))
        for i in range(3):  # angular velocity in target axes: R' = [w] R
            w = np.zeros(3)
            w[i] = h
            expected[:, i] = (swing(pin.exp3(w) @ R, axis)[0]
                              - swing(pin.exp3(-w) @ R, axis)[0]) / (2 * h)
        np.testing.assert_allclose(derivative, expected, atol=1e-6)


# ---------------------------------------------------------------------------------------------
# inverse kinematics


def test_full_pose(robot: Robot, kin: PinocchioKinematics) -> None:
    for i, side in enumerate(robot.hands):
        target, _ = reachable(robot, kin, side, seed=10 + i)
        result = kin.solve(side, PoseTarget(target), robot.q_rest, seed=0)
        assert result.ok, result.reason
        assert result.status is IKStatus.SOLVED and result.reason == ""
        distance, angle = kin.hand_pose(result.q, side).distance_to(target)
        assert distance < 1e-3 and angle < 1e-2
        assert result.position_error == pytest.approx(distance, abs=1e-12)
        assert result.angle_error == pytest.approx(angle, abs=1e-9)
        check_chain_only(robot, kin, side, robot.q_rest, result.q)


def test_position_only(robot: Robot, kin: PinocchioKinematics) -> None:
    for i, side in enumerate(robot.hands):
        reached, _ = reachable(robot, kin, side, seed=20 + i)
        # an orientation no hand could take: position_only ignores it
        target = Pose(pin.exp3(np.array([2.0, -1.0, 0.5])), reached.translation)
        result = kin.solve(side, PoseTarget(target, position_only=True), robot.q_rest)
        assert result.ok, result.reason
        distance, _ = kin.hand_pose(result.q, side).distance_to(target)
        assert distance < 1e-3
        check_chain_only(robot, kin, side, robot.q_rest, result.q)


def test_box_tolerance_region(robot: Robot, kin: PinocchioKinematics) -> None:
    """A box of half-widths in the target frame: anywhere in a flat 10 x 10 cm square."""
    side = next(iter(robot.hands))
    reached, _ = reachable(robot, kin, side, seed=30)
    box = np.array([0.05, 0.05, 0.0])
    T_world_target = reached @ Pose.from_xyz_rpy([0.04, -0.03, 0.0])  # off centre, inside
    result = kin.solve(side, PoseTarget(T_world_target, position_only=True,
                                        position_tolerance=box), robot.q_rest)
    assert result.ok, result.reason
    offset = T_world_target.inverse().apply(kin.hand_pose(result.q, side).translation)
    assert np.all(np.abs(offset) <= box + 1e-5)


def test_ball_tolerance_and_angle_tolerance(robot: Robot, kin: PinocchioKinematics) -> None:
    side = next(iter(robot.hands))
    reached, _ = reachable(robot, kin, side, seed=31)
    T_world_target = reached @ Pose.from_xyz_rpy([0.03, 0.0, 0.02], [0.1, 0.0, 0.0])
    target = PoseTarget(T_world_target, position_tolerance=0.05, angle_tolerance=0.2)
    result = kin.solve(side, target, robot.q_rest)
    assert result.ok, result.reason
    distance, angle = kin.hand_pose(result.q, side).distance_to(T_world_target)
    assert distance <= 0.05 + 1e-9 and angle <= 0.2 + 1e-9
    # a tolerance region is not a point: the answer is not dragged to the centre
    assert distance > 1e-3 or angle > 1e-2


def test_free_axis(robot: Robot, kin: PinocchioKinematics) -> None:
    """Rotation about the free axis is free: only the axis itself must line up."""
    for i, side in enumerate(robot.hands):
        reached, _ = reachable(robot, kin, side, seed=40 + i)
        axis = robot.hands[side].approach_axis
        # the same axis, turned about it by 2 rad: reachable only thanks to the free axis
        T_world_target = reached @ Pose(pin.exp3(2.0 * axis), np.zeros(3))
        target = PoseTarget(T_world_target, free_axis=axis)
        result = kin.solve(side, target, robot.q_rest)
        assert result.ok, result.reason
        pose = kin.hand_pose(result.q, side)
        tilt = np.arccos(np.clip((pose.rotation @ axis) @ (T_world_target.rotation @ axis),
                                 -1.0, 1.0))
        assert tilt < 1e-2
        assert result.angle_error == pytest.approx(tilt, abs=1e-6)
        assert np.linalg.norm(pose.translation - T_world_target.translation) < 1e-3


def test_free_axis_is_not_ignored(talos: Robot) -> None:
    """Tilting the axis away by 0.3 rad is not free, unlike turning about it: the hand tilts."""
    kin = PinocchioKinematics(talos)
    reached, q_reached = reachable(talos, kin, "right", seed=42)
    axis = talos.hands["right"].approach_axis
    tilt_axis = np.cross(axis, [1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0, 1, 0.])
    tilt_axis /= np.linalg.norm(tilt_axis)
    tilted = reached @ Pose(pin.exp3(0.3 * tilt_axis), np.zeros(3))
    result = kin.solve("right", PoseTarget(tilted, free_axis=axis), q_reached)
    assert result.ok, result.reason
    pose = kin.hand_pose(result.q, "right")
    tilt = np.arccos(np.clip((pose.rotation @ axis) @ (tilted.rotation @ axis), -1.0, 1.0))
    assert tilt < 1e-2
    assert result.angle_error == pytest.approx(tilt, abs=1e-6)


def test_use_base_reaches_a_target_1_5_m_away(robot: Robot, kin: PinocchioKinematics) -> None:
    """A planar base walks the hand there; a fixed one (the Panda's) cannot, and says so."""
    assert ("base" in robot.groups) == (robot.profile.base.type == "planar")
    for side in robot.hands:
        rest = kin.hand_pose(robot.q_rest, side)
        target = Pose(rest.rotation, rest.translation + [1.5, 0.0, 0.0])
        standing = kin.solve(side, PoseTarget(target), robot.q_rest)
        assert not standing.ok
        assert "base is fixed" not in standing.reason  # it was not asked to walk
        if "base" not in robot.groups:
            fixed = kin.solve(side, PoseTarget(target), robot.q_rest, use_base=True)
            assert fixed.status is IKStatus.OUT_OF_REACH
            assert fixed.reason.endswith(f"{robot.name}'s base is fixed: it cannot move closer")
            continue
        result = kin.solve(side, PoseTarget(target), robot.q_rest, use_base=True)
        assert result.ok, result.reason
        distance, angle = kin.hand_pose(result.q, side).distance_to(target)
        assert distance < 1e-3 and angle < 1e-2
        assert result.q[0] > 0.5  # the base walked forward
        check_chain_only(robot, kin, side, robot.q_rest, result.q, use_base=True)


def test_unreachable_target_is_out_of_reach_at_once(robot: Robot,
                                                     kin: PinocchioKinematics) -> None:
    for side in robot.hands:
        rest = kin.hand_pose(robot.q_rest, side)
        far = PoseTarget(Pose(rest.rotation, rest.translation + [10.0, 0.0, 0.0]))
        result = kin.solve(side, far, robot.q_rest)
        assert result.status is IKStatus.OUT_OF_REACH
        assert result.iterations == 0 and result.restarts == 0
        assert "beyond the reach" in result.reason
        assert result.position_error == pytest.approx(10.0, abs=1e-9)
        np.testing.assert_array_equal(result.q, robot.q_rest)
        if "base" in robot.groups:  # walking does not lift the hand 10 m
            up = PoseTarget(Pose(rest.rotation, rest.translation + [0.0, 0.0, 10.0]))
            lifted = kin.solve(side, up, robot.q_rest, use_base=True)
            assert lifted.status is IKStatus.OUT_OF_REACH and lifted.iterations == 0


def test_not_converged_reports_the_best(talos: Robot) -> None:
    """Within the chain's length but beyond what the joints allow: the best try, a reason."""
    kin = PinocchioKinematics(talos)
    rest = kin.hand_pose(talos.q_rest, "right")
    # below the hanging hand, within the chain's length from the torso joint
    below = Pose(rest.rotation, rest.translation + [0.0, 0.0, -0.5])
    result = kin.solve("right", PoseTarget(below), talos.q_rest, max_restarts=3)
    assert result.status is IKStatus.NOT_CONVERGED
    assert result.restarts == 3 and result.iterations > 0
    assert "best position error" in result.reason
    distance, angle = kin.hand_pose(result.q, "right").distance_to(below)
    assert result.position_error == pytest.approx(distance, abs=1e-9)
    assert result.angle_error == pytest.approx(angle, abs=1e-9)
    check_chain_only(talos, kin, "right", talos.q_rest, result.q)


def test_deterministic_for_a_seed(talos: Robot) -> None:
    rest = PinocchioKinematics(talos).hand_pose(talos.q_rest, "left")
    hard = PoseTarget(Pose(rest.rotation, rest.translation + [0.0, 0.0, -0.5]))  # unreachable
    targets = [hard] + [PoseTarget(reachable(talos, PinocchioKinematics(talos), "left", s)[0])
                        for s in range(50, 55)]
    for target in targets:
        first = PinocchioKinematics(talos).solve("left", target, talos.q_rest, seed=7,
                                                 max_restarts=4)
        again = PinocchioKinematics(talos).solve("left", target, talos.q_rest, seed=7,
                                                 max_restarts=4)
        np.testing.assert_array_equal(first.q, again.q)
        assert (first.status, first.iterations, first.restarts) == (
            again.status, again.iterations, again.restarts)


def test_without_torso_only_the_arm_moves(talos: Robot) -> None:
    kin = PinocchioKinematics(talos)
    target, q = reachable(talos, kin, "right", seed=60)
    torso = talos.group("torso").q_indices
    q_start = np.array(talos.q_rest)
    q_start[torso] = q[torso]  # the torso where the target needs it
    result = kin.solve("right", PoseTarget(target), q_start, use_torso=False)
    assert result.ok, result.reason
    assert kin.chain("right", use_torso=False).name == talos.hands["right"].arm.name
    check_chain_only(talos, kin, "right", q_start, result.q, use_torso=False)


def test_starts_outside_the_limits_are_clamped(talos: Robot) -> None:
    kin = PinocchioKinematics(talos)
    target, _ = reachable(talos, kin, "right", seed=61)
    q_start = np.array(talos.q_rest)
    arm = talos.hands["right"].arm.q_indices
    q_start[arm] = talos.upper[arm] + 1.0
    result = kin.solve("right", PoseTarget(target), q_start)
    assert result.ok, result.reason
    assert talos.within_limits(result.q)


# ---------------------------------------------------------------------------------------------
# world state


def empty_state(robot: Robot) -> WorldState:
    scene = Scene(name="empty", objects={}, bounds=Bounds(np.array([-5.0, -5.0]),
                                                           np.array([5.0, 5.0])))
    return WorldState(scene=scene, q=np.array(robot.q_rest),
                      coordinate_names=tuple(robot.coordinate_names),
                      object_poses={"cup": Pose.from_xyz_rpy([0.5, 0.0, 0.8]),
                                    "table": Pose.from_xyz_rpy([1.0, 0.0, 0.0])})


def test_update_moves_held_objects_with_the_hand(robot: Robot, kin: PinocchioKinematics) -> None:
    state = empty_state(robot)
    kin.update(state)
    expected = {f"hand.{s}" for s in robot.hands} | ({"head.view"} if robot.head else set())
    assert set(state.frames) == expected
    side = next(iter(robot.hands))
    T_world_hand = state.frames[f"hand.{side}"]
    T_hand_cup = T_world_hand.inverse() @ state.object_poses["cup"]
    state.attachments[side] = Attachment(object="cup", hand=side, T_hand_object=T_hand_cup)
    table = state.object_poses["table"]
    target, q = reachable(robot, kin, side, seed=70)
    state.q = q
    kin.update(state)
    np.testing.assert_allclose(state.frames[f"hand.{side}"].matrix(), target.matrix(),
                               atol=1e-12)
    np.testing.assert_allclose(state.object_poses["cup"].matrix(),
                               (target @ T_hand_cup).matrix(), atol=1e-12)
    assert state.object_poses["table"] is table  # not held: untouched
    if robot.head is not None:
        np.testing.assert_allclose(state.frames["head.view"].matrix(),
                                   kin.frame_pose(q, "head.view").matrix(), atol=1e-12)


def test_update_rejects_a_hand_the_robot_lacks(talos: Robot) -> None:
    kin = PinocchioKinematics(talos)
    state = empty_state(talos)
    state.attachments["third"] = Attachment(object="cup", hand="third",
                                            T_hand_object=Pose.identity())
    with pytest.raises(KinematicsError, match="third"):
        kin.update(state)


# ---------------------------------------------------------------------------------------------
# input checks


def test_bad_requests_name_what_is_wrong(talos: Robot) -> None:
    kin = PinocchioKinematics(talos)
    q = talos.q_rest
    target = PoseTarget(kin.hand_pose(q, "left"))
    with pytest.raises(KinematicsError, match="'middle'"):
        kin.solve("middle", target, q)
    with pytest.raises(KinematicsError, match="'middle'"):
        kin.hand_pose(q, "middle")
    with pytest.raises(KinematicsError, match="'nose_tip'"):
        kin.frame_pose(q, "nose_tip")
    with pytest.raises(KinematicsError, match="'nose_tip'"):
        kin.jacobian(q, "nose_tip")
    with pytest.raises(KinematicsError, match="'tail'"):
        kin.jacobian(q, "hand.left", "tail")
    with pytest.raises(KinematicsError, match="'tail'"):
        kin.jacobian(q, "hand.left", "torso+tail")
    for bad in (q[:-1], np.zeros((2, talos.nq)), np.append(q, 0.0)):
        with pytest.raises(KinematicsError, match="shape"):
            kin.frame_pose(bad, "hand.left")
        with pytest.raises(KinematicsError, match="shape"):
            kin.solve("left", target, bad)
    with pytest.raises(KinematicsError, match="finite"):
        kin.hand_pose(np.full(talos.nq, np.nan), "left")
    with pytest.raises(KinematicsError, match="free_axis"):
        kin.solve("left", PoseTarget(target.T_world_target, free_axis=np.zeros(3)), q)
    with pytest.raises(KinematicsError, match="position_tolerance"):
        kin.solve("left", PoseTarget(target.T_world_target,
                                     position_tolerance=np.ones(2)), q)
    with pytest.raises(KinematicsError, match="position_tolerance"):
        kin.solve("left", PoseTarget(target.T_world_target, position_tolerance=-1.0), q)
    with pytest.raises(KinematicsError, match="max_restarts"):
        kin.solve("left", target, q, max_restarts=-1)


# ---------------------------------------------------------------------------------------------
# acceptance


@pytest.mark.slow
@pytest.mark.parametrize("name", bundled_robots())
def test_acceptance_random_reachable_poses(name: str) -> None:
    """IK: 1000 random reachable hand poses per robot (made by FK of random collision-free
    configurations): success >= 99 %, position error < 1 mm, orientation error < 0.01 rad."""
    robot = load_robot(name)
    kin = PinocchioKinematics(robot)
    poses = reachable_hand_poses(robot, 1000, seed=2024, kinematics=kin)
    solved, worst_position, worst_angle = 0, 0.0, 0.0
    for side, target, _ in poses:
        result = kin.solve(side, PoseTarget(target), robot.q_rest, seed=0)
        if not result.ok:
            continue
        solved += 1
        distance, angle = kin.hand_pose(result.q, side).distance_to(target)
        worst_position, worst_angle = max(worst_position, distance), max(worst_angle, angle)
    rate = solved / len(poses)
    print(f"\n{name}: {solved}/{len(poses)} solved ({100 * rate:.1f} %), worst position error "
          f"{1000 * worst_position:.3f} mm, worst angle error {worst_angle:.4f} rad")
    assert rate >= 0.99
    assert worst_position < 1e-3
    assert worst_angle < 1e-2


def test_reachable_hand_poses_are_collision_free_and_alternate(talos: Robot) -> None:
    poses = reachable_hand_poses(talos, 6, seed=1)
    assert [side for side, _, _ in poses] == ["left", "right"] * 3
    data = talos.model.createData()
    geometry_data = pin.GeometryData(talos.collision_model)
    kin = PinocchioKinematics(talos)
    for side, pose, q in poses:
        assert not pin.computeCollisions(talos.model, data, talos.collision_model,
                                         geometry_data, q, True)
        np.testing.assert_allclose(kin.hand_pose(q, side).matrix(), pose.matrix(), atol=1e-12)
        check_chain_only(talos, kin, side, talos.q_rest, q)
