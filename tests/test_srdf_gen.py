"""SRDF generator: collision-pair classification, the SRDF writer, the bundled G1/TIAGo SRDFs."""

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import taskmatrix
from taskmatrix.errors import RobotDescriptionError
from taskmatrix.robot.srdf_gen import (
    DisabledPair,
    SelfCollisionModel,
    collision_matrix,
    disabled_collision_pairs,
    load_setup,
    main,
    merge_disabled,
    read_srdf,
    write_srdf,
)

SHARE = Path(pin.__file__).resolve()
while not (SHARE / "share" / "example-robot-data").is_dir():
    SHARE = SHARE.parent
SHARE = SHARE / "share"
ROBOTS = SHARE / "example-robot-data" / "robots"
G1_URDF = ROBOTS / "g1_description" / "urdf" / "g1_29dof_with_hand_rev_1_0.urdf"
TIAGO_URDF = ROBOTS / "tiago_description" / "robots" / "tiago.urdf"
DATA = Path(taskmatrix.__file__).resolve().parent / "robot" / "data"

BUNDLED = {
    "g1": (G1_URDF, DATA / "g1" / "g1.srdf", DATA / "g1" / "g1_setup.yaml"),
    "tiago": (TIAGO_URDF, DATA / "tiago" / "tiago.srdf", DATA / "tiago" / "tiago_setup.yaml"),
}
REST = {
    "g1": [["stand", "arms_rest", "hands_open"], ["arms_rest", "hands_open"]],
    "tiago": [
        ["arm_rest", "torso_low", "head_forward", "hand_open"],
        ["arm_rest", "torso_high", "head_forward", "hand_open"],
    ],
}


@pytest.fixture(scope="module")
def models():
    cache: dict[str, SelfCollisionModel] = {}

    def get(name: str) -> SelfCollisionModel:
        if name not in cache:
            cache[name] = SelfCollisionModel(BUNDLED[name][0], [SHARE])
        return cache[name]

    return get


@pytest.fixture(scope="module")
def tiago_matrix(models):
    return collision_matrix(models("tiago"), samples=300, seed=7)


# -- classification --------------------------------------------------------------------------


def test_pairs_are_deterministic_for_a_seed(models, tiago_matrix):
    again = disabled_collision_pairs(str(TIAGO_URDF), [str(SHARE)], samples=300, seed=7)
    assert again == list(tiago_matrix.disabled)
    assert again == sorted(again)
    other = collision_matrix(models("tiago"), samples=300, seed=8)
    # a different seed draws different configurations; the structural pairs do not change
    adjacent = {p for p in again if p.reason == "Adjacent"}
    assert adjacent == {p for p in other.disabled if p.reason == "Adjacent"}


def test_every_pair_is_classified_once(models, tiago_matrix):
    robot = models("tiago")
    disabled = [p.links for p in tiago_matrix.disabled]
    assert len(disabled) == len(set(disabled))
    assert set(disabled).isdisjoint(tiago_matrix.enabled)
    assert len(disabled) + len(tiago_matrix.enabled) == len(robot.link_pairs())
    for p in tiago_matrix.disabled:
        assert p.link1 < p.link2
        assert p.reason in ("Adjacent", "Default", "Never")


def test_adjacent_pairs(models, tiago_matrix):
    adjacent = {p.links for p in tiago_matrix.disabled if p.reason == "Adjacent"}
    assert ("arm_1_link", "arm_2_link") in adjacent  # parent and child
    assert ("arm_tool_link", "hand_palm_link") in adjacent  # one rigid body (fixed joints)
    assert ("arm_1_link", "arm_3_link") not in adjacent
    g1 = models("g1")
    assert g1.adjacent("left_knee_link", "left_ankle_pitch_link")
    assert g1.adjacent("torso_link", "head_link")  # head_link is fixed to the torso
    # waist_yaw_link and waist_roll_link have no collision geometry: MoveIt's rule makes the
    # pelvis contour and the torso neighbours
    assert g1.adjacent("pelvis_contour_link", "torso_link")
    assert not g1.adjacent("left_hip_roll_link", "left_knee_link")
    assert "waist_yaw_link" not in g1.links  # links without geometry give no pairs


def test_default_pairs_always_touch(models, tiago_matrix):
    default = {p.links for p in tiago_matrix.disabled if p.reason == "Default"}
    # the Hey5 motors' child links are 1 mm spheres at the palm's origin
    assert ("hand_index_link", "hand_mrl_link") in default
    robot = models("tiago")
    assert set(robot.colliding_pairs({})) >= default
    # touching at the default configuration, but only while the torso is low
    assert ("arm_1_link", "torso_fixed_column_link") in tiago_matrix.enabled
    assert tiago_matrix.default_fraction[("arm_1_link", "torso_fixed_column_link")] < 0.95


def test_fixed_joints(models):
    robot = models("tiago")
    # with the torso held high, arm_1_link never reaches the torso column
    held = collision_matrix(robot, samples=50, seed=0, fixed_joints={"torso_lift_joint": 0.3})
    assert DisabledPair("arm_1_link", "torso_fixed_column_link", "Never") in held.disabled
    with pytest.raises(RobotDescriptionError, match="no joint 'no_such_joint'"):
        collision_matrix(robot, samples=10, fixed_joints={"no_such_joint": 0.0})
    with pytest.raises(RobotDescriptionError, match="outside its limits"):
        collision_matrix(robot, samples=10, fixed_joints={"torso_lift_joint": 1.0})


def test_samples_respect_limits_and_continuous_joints(models):
    robot = models("tiago")
    rng = np.random.default_rng(0)
    qs = robot.sample_configurations(200, rng, robot.default_configuration())
    lo, hi = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    wheel = robot.joints["wheel_left_joint"]
    assert wheel.kind == "unbounded"
    c, s = qs[:, wheel.idx_q], qs[:, wheel.idx_q + 1]
    np.testing.assert_allclose(c**2 + s**2, 1.0)
    for info in robot.joints.values():
        if info.kind == "scalar":
            col = qs[:, info.idx_q]
            assert (col >= lo[info.idx_q]).all() and (col <= hi[info.idx_q]).all()
    # row-major draws: a longer run starts with the shorter one's samples
    base = robot.default_configuration()
    longer = robot.sample_configurations(300, np.random.default_rng(0), base)
    shorter = robot.sample_configurations(100, np.random.default_rng(0), base)
    np.testing.assert_array_equal(longer[:100], shorter)


# -- SRDF writing and reading -----------------------------------------------------------------


def test_write_srdf_round_trips(tmp_path):
    groups = {"arm": ["j1", "j2", "j3"], "hand": ["f1", "f2"]}
    states = {
        "rest": ("arm", {"j3": 0.5, "j1": -1.25, "j2": 0.0}),
        "open": ("hand", {"f1": 0.0, "f2": 1e-12}),
    }
    pairs = [
        DisabledPair("b", "c", "Never"),
        DisabledPair("a", "b", "Adjacent"),
        DisabledPair("a", "c", "Default"),
    ]
    out = tmp_path / "r.srdf"
    write_srdf(out, "robo", groups, states, pairs)
    root = ET.parse(out).getroot()
    assert root.tag == "robot" and root.get("name") == "robo"
    assert [g.get("name") for g in root.findall("group")] == ["arm", "hand"]
    assert [len(g.findall("joint")) for g in root.findall("group")] == [3, 2]
    assert [s.get("name") for s in root.findall("group_state")] == ["open", "rest"]
    rest = root.find("group_state[@name='rest']")
    assert rest is not None and rest.get("group") == "arm"
    # a state's joints follow its group's order
    assert [(j.get("name"), j.get("value")) for j in rest.findall("joint")] == [
        ("j1", "-1.25"), ("j2", "0"), ("j3", "0.5")
    ]
    dc = root.findall("disable_collisions")
    assert [(d.get("link1"), d.get("link2"), d.get("reason")) for d in dc] == [
        ("a", "b", "Adjacent"), ("a", "c", "Default"), ("b", "c", "Never")
    ]
    back = read_srdf(out)
    assert back.robot_name == "robo"
    assert back.groups == groups
    assert back.group_states["rest"] == ("arm", {"j1": -1.25, "j2": 0.0, "j3": 0.5})
    assert sorted(back.disabled) == sorted(pairs)
    # stable: the same input in another order gives the same bytes
    again = tmp_path / "r2.srdf"
    write_srdf(again, "robo", dict(reversed(groups.items())), states, list(reversed(pairs)))
    assert again.read_bytes() == out.read_bytes()


def test_write_srdf_rejects_inconsistent_input(tmp_path):
    with pytest.raises(ValueError, match="unknown group"):
        write_srdf(tmp_path / "x.srdf", "r", {"a": ["j"]}, {"s": ("b", {"j": 0.0})}, [])
    with pytest.raises(ValueError, match="not in group"):
        write_srdf(tmp_path / "x.srdf", "r", {"a": ["j"]}, {"s": ("a", {"k": 0.0})}, [])
    with pytest.raises(ValueError, match="listed twice"):
        write_srdf(
            tmp_path / "x.srdf", "r", {}, {},
            [DisabledPair("a", "b", "Never"), DisabledPair("b", "a", "Adjacent")],
        )
    with pytest.raises(ValueError, match="reason"):
        DisabledPair("a", "b", "Sometimes")


def test_merge_keeps_computed_reasons():
    computed = [DisabledPair("a", "b", "Never")]
    merged = merge_disabled(computed, {("a", "b"): "dup", ("c", "d"): "why"})
    assert merged == [DisabledPair("a", "b", "Never"), DisabledPair("c", "d", "User")]


# -- the command line --------------------------------------------------------------------------


def test_cli_missing_urdf_exits_2(tmp_path, capsys):
    code = main([str(tmp_path / "nope.urdf"), "-o", str(tmp_path / "out.srdf")])
    assert code == 2
    err = capsys.readouterr().err
    assert "nope.urdf" in err and "no such file" in err
    assert not (tmp_path / "out.srdf").exists()


def test_cli_bad_yaml_exits_2(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("groups: [unclosed\n")
    code = main([str(TIAGO_URDF), "--package-dir", str(SHARE), "--samples", "5",
                 "--groups-from", str(bad), "-o", str(tmp_path / "out.srdf")])
    assert code == 2
    assert "bad.yaml" in capsys.readouterr().err


def test_cli_unknown_joint_exits_2(tmp_path, capsys):
    setup = tmp_path / "setup.yaml"
    setup.write_text("groups:\n  arm: [arm_1_joint, arm_9_joint]\n")
    code = main([str(TIAGO_URDF), "--package-dir", str(SHARE), "--samples", "5",
                 "--groups-from", str(setup), "-o", str(tmp_path / "out.srdf")])
    assert code == 2
    err = capsys.readouterr().err
    assert "setup.yaml:2" in err and "arm_9_joint" in err
    assert not (tmp_path / "out.srdf").exists()


def test_cli_refuses_a_rest_posture_in_collision(tmp_path, capsys):
    setup = tmp_path / "setup.yaml"
    setup.write_text(
        "groups:\n  torso: [torso_lift_joint]\n"
        "group_states:\n  low: {group: torso, joints: {torso_lift_joint: 0.0}}\n"
        "collision_free:\n  rest: [low]\n"
    )
    code = main([str(TIAGO_URDF), "--package-dir", str(SHARE), "--samples", "20",
                 "--groups-from", str(setup), "-o", str(tmp_path / "out.srdf")])
    assert code == 2  # arm_1_link touches the torso column at the lowest torso height
    assert "arm_1_link/torso_fixed_column_link" in capsys.readouterr().err
    assert not (tmp_path / "out.srdf").exists()


def test_cli_writes_an_srdf(tmp_path):
    out = tmp_path / "tiago.srdf"
    setup = BUNDLED["tiago"][2]
    code = main([str(TIAGO_URDF), "--package-dir", str(SHARE), "--samples", "100",
                 "--groups-from", str(setup), "-o", str(out)])
    assert code == 0
    srdf = read_srdf(out)
    assert srdf.robot_name == "tiago"
    assert ("arm_1_link", "torso_fixed_column_link", "User") in {
        (p.link1, p.link2, p.reason) for p in srdf.disabled
    }


# -- the bundled SRDFs ------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(BUNDLED))
def test_bundled_srdf_names_only_what_exists(name, models):
    robot = models(name)
    srdf = read_srdf(BUNDLED[name][1])
    assert srdf.robot_name == robot.robot_name
    for p in srdf.disabled:
        assert p.link1 in robot.links and p.link2 in robot.links, p
    for group, joints in srdf.groups.items():
        for joint in joints:
            assert robot.has_joint(joint), (group, joint)
    for state, (group, values) in srdf.group_states.items():
        assert group in srdf.groups, state
        for joint, value in values.items():
            assert joint in srdf.groups[group], (state, joint)
            assert robot.check_joint_value(joint, value) is None, (state, joint, value)


@pytest.mark.parametrize("name", sorted(BUNDLED))
def test_bundled_srdf_matches_its_setup_file(name, models):
    robot = models(name)
    srdf = read_srdf(BUNDLED[name][1])
    setup = load_setup(BUNDLED[name][2], robot)
    assert srdf.groups == setup.groups
    assert srdf.group_states == setup.group_states
    reasons = {p.links: p.reason for p in srdf.disabled}
    for lp in setup.user_disabled:
        assert lp in reasons
    # generated with far more samples than MoveIt's default
    comment = BUNDLED[name][1].read_text().split("-->")[0]
    samples = int(comment.split(" samples")[0].split()[-1])
    assert samples >= 10000
    # every structural pair is there
    for a, b in robot.link_pairs():
        if robot.adjacent(a, b):
            assert reasons.get((a, b)) == "Adjacent", (a, b)


@pytest.mark.parametrize("name", sorted(BUNDLED))
def test_bundled_rest_postures_are_collision_free(name, models):
    robot = models(name)
    srdf_path = BUNDLED[name][1]
    srdf = read_srdf(srdf_path)
    setup = load_setup(BUNDLED[name][2], robot)
    for states in REST[name]:
        values = setup.combined_values(states)
        assert robot.colliding_pairs(values, srdf.disabled) == [], states
        # and with Pinocchio's own SRDF reader
        geom = robot.geom.copy()
        pin.removeCollisionPairs(robot.model, geom, str(srdf_path))
        data, gdata = robot.model.createData(), pin.GeometryData(geom)
        q = robot.configuration(values)
        assert not pin.computeCollisions(robot.model, data, geom, gdata, q, False), states


def _fingertip_spread(robot, values, tips):
    """Sum of the distances between fingertips (the distal meshes' farthest vertices)."""
    gd = robot.new_geometry_data()
    robot.update(robot.configuration(values), gd)
    points = []
    for link in tips:
        gid = robot.geometry_link.index(link)
        vertices = np.asarray(robot.geom.geometryObjects[gid].geometry.vertices())
        tip = vertices[np.argmax(np.linalg.norm(vertices, axis=1))]
        points.append(gd.oMg[gid].act(tip))
    return sum(
        float(np.linalg.norm(points[i] - points[j]))
        for i in range(len(points)) for j in range(i + 1, len(points))
    )


@pytest.mark.parametrize(
    ("name", "opened", "closed", "tips"),
    [
        ("g1", "hands_open", "hands_closed",
         ["left_hand_thumb_2_link", "left_hand_index_1_link", "left_hand_middle_1_link"]),
        ("g1", "hands_open", "hands_closed",
         ["right_hand_thumb_2_link", "right_hand_index_1_link", "right_hand_middle_1_link"]),
        ("tiago", "hand_open", "hand_closed",
         ["hand_thumb_flex_2_link", "hand_index_flex_3_link", "hand_middle_flex_3_link",
          "hand_ring_flex_3_link", "hand_little_flex_3_link"]),
    ],
)
def test_bundled_hands_open_wider_than_closed(name, opened, closed, tips, models):
    robot = models(name)
    states = load_setup(BUNDLED[name][2], robot).group_states
    wide = _fingertip_spread(robot, states[opened][1], tips)
    narrow = _fingertip_spread(robot, states[closed][1], tips)
    assert wide > 1.5 * narrow
