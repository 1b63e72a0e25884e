"""Robots: every bundled robot loads offline, names only what exists, and stands collision-free."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from conftest import loadable_robots
from taskmatrix.errors import RobotDescriptionError
from taskmatrix.robot.model import BUNDLED_DIR, bundled_robots, load_robot

EXPECTED = {"talos", "romeo", "tiago", "g1", "panda", "pr2"}


def test_the_six_robots_are_bundled():
    assert EXPECTED <= set(bundled_robots())


@pytest.mark.parametrize("name", loadable_robots())
def test_robot_loads_with_hands_and_postures(name):
    robot = load_robot(name)
    assert robot.nq == len(robot.coordinate_names)
    assert robot.hands, "a bundled robot has at least one hand"
    for side, hand in robot.hands.items():
        assert hand.arm.size >= 6, f"{side} arm has {hand.arm.size} joints"
        assert hand.fingers.size >= 1
        assert robot.model.existFrame(hand.grasp_frame)
        assert f"{side}_hand_open" in robot.postures
        assert abs(np.linalg.norm(hand.approach_axis) - 1) < 1e-9
    assert robot.within_limits(robot.q_rest)
    # the rest posture opens the hands
    for hand in robot.hands.values():
        np.testing.assert_allclose(robot.q_rest[hand.fingers.q_indices], hand.open)
    if robot.profile.base.type == "planar":
        assert robot.coordinate_names[:3] == ["base_x", "base_y", "base_yaw"]


@pytest.mark.parametrize("name", loadable_robots())
def test_rest_posture_is_collision_free_and_standing(name):
    robot = load_robot(name)
    data = robot.model.createData()
    gdata = pin.GeometryData(robot.collision_model)
    hit = pin.computeCollisions(robot.model, data, robot.collision_model, gdata,
                                robot.q_rest, False)
    pairs = [
        (robot.geometry_links[p.first], robot.geometry_links[p.second])
        for p, r in zip(robot.collision_model.collisionPairs, gdata.collisionResults,
                        strict=True)
        if r.isCollision()
    ]
    assert not hit, f"{name} rest posture self-collides: {pairs}"
    # feet (or wheels) on the floor: the lowest collision geometry point is at z = 0
    pin.updateGeometryPlacements(robot.model, data, robot.collision_model, gdata, robot.q_rest)
    lowest = min(float(gdata.oMg[i].translation[2]) for i in range(len(gdata.oMg)))
    assert lowest > -0.2


@pytest.mark.parametrize("name", loadable_robots())
def test_every_named_frame_and_joint_exists(name):
    robot = load_robot(name)
    prof = robot.profile
    for side, hand in prof.hands.items():
        for f in hand.fingers:
            assert robot.model.existJointName(f.joint), f"{side} finger {f.joint}"
    if prof.head is not None:
        assert robot.model.existFrame(prof.head.view_frame.name)
        assert robot.head is not None and robot.head.group.size >= 1
    for sole in prof.base.soles:
        assert robot.model.existFrame(sole)
    if prof.torso is not None:
        assert prof.torso in robot.groups


def test_talos_legs_are_held_and_base_is_planar():
    robot = load_robot("talos")
    assert not robot.model.existJointName("leg_left_1_joint")
    assert "leg_left_4_joint" in robot.locked_values
    assert robot.locked_values["leg_left_4_joint"] == pytest.approx(0.859395)
    assert robot.standing_height == pytest.approx(1.019, abs=0.01)
    # yaw of the base turns the whole robot: the grasp frame moves on a circle
    data = robot.model.createData()
    q = robot.q_rest.copy()
    pin.framesForwardKinematics(robot.model, data, q)
    p0 = data.oMf[robot.hands["left"].grasp_frame_id].translation.copy()
    q[2] = np.pi / 2
    pin.framesForwardKinematics(robot.model, data, q)
    p1 = data.oMf[robot.hands["left"].grasp_frame_id].translation.copy()
    np.testing.assert_allclose(p1[:2], [-p0[1], p0[0]], atol=1e-9)
    assert p1[2] == pytest.approx(p0[2])


def test_unknown_robot_name_is_a_clear_error():
    with pytest.raises(RobotDescriptionError, match="unknown robot 'asimo'.*talos"):
        load_robot("asimo")


def test_robot_loads_from_a_profile_path(tmp_path: Path):
    text = (BUNDLED_DIR / "talos" / "profile.yaml").read_text().replace("name: talos",
                                                                         "name: my_talos")
    path = tmp_path / "my_talos.yaml"
    path.write_text(text)
    robot = load_robot(str(path), cache=False)
    assert robot.name == "my_talos"
    assert robot.nq == load_robot("talos").nq


def _profile_with(tmp_path: Path, old: str, new: str) -> Path:
    text = (BUNDLED_DIR / "talos" / "profile.yaml").read_text()
    assert old in text
    path = tmp_path / "bad.yaml"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ("parent: gripper_left_base_link", "parent: no_such_link",
         r"hands\.left\.grasp_frame\.parent: frame 'no_such_link' is not in the URDF"),
        ("gripper_left_joint: {open", "gripper_left_jiont: {open",
         r"hands\.left\.fingers\.gripper_left_jiont: joint 'gripper_left_jiont' is not in"),
        ("view_frame: rgbd_link", "view_frame: eye_link",
         r"head\.view_frame: frame 'eye_link' is not in the URDF"),
        ("arm: l_arm", "arm: left_arm", r"hands\.left\.arm: no group 'left_arm'"),
        ("locked: [l_leg, r_leg]", "locked: [l_leg, legs]", r"base\.locked: no group 'legs'"),
        ("type: planar", "type: walking", r"base\.type: unknown base type 'walking'"),
        ("soles: [left_sole_link, right_sole_link]", "soles: [left_foot]",
         r"base\.soles: frame 'left_foot' is not in the URDF"),
        ("rest: [half_sitting, hands_open]", "rest: [half_sitting, arms_up]",
         r"rest: no posture 'arms_up'"),
        ("srdf: package://example-robot-data/robots/talos_data/srdf/talos.srdf",
         "srdf: missing.srdf", r"srdf: no such file"),
        ("approach_axis: [0, 0, -1]", "approach_axis: [0, 0, 0]",
         r"approach_axis: the axis must not be zero"),
        ("hands:", "handz:", r"unknown field 'handz' \(did you mean 'hands'\?\)"),
    ],
)
def test_bad_profiles_name_the_field(tmp_path: Path, old: str, new: str, message: str):
    path = _profile_with(tmp_path, old, new)
    with pytest.raises(RobotDescriptionError, match=message) as info:
        load_robot(str(path), cache=False)
    assert str(path) in str(info.value)


def test_profile_that_is_not_yaml(tmp_path: Path):
    path = tmp_path / "broken.yaml"
    path.write_text("name: [talos\n")
    with pytest.raises(RobotDescriptionError, match=r"broken.yaml:2: not valid YAML"):
        load_robot(str(path), cache=False)


def test_missing_urdf_field(tmp_path: Path):
    path = _profile_with(tmp_path, "urdf: package://", "urdx: package://")
    with pytest.raises(RobotDescriptionError, match="unknown field 'urdx'"):
        load_robot(str(path), cache=False)
