"""Conditions (paper §IV-A): values, reasons, and that they never change the world.

The world states here are made by hand (no robot model): a small two-handed body over the
living room scene, its hands' grasp frames put where each test needs them.
"""

import copy

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from taskmatrix.conditions import (
    Above,
    All,
    Any,
    Condition,
    Graspable,
    Grasping,
    Near,
    Not,
    Postural,
)
from taskmatrix.skills.body import Body, HandInfo
from taskmatrix.world.pose import Pose
from taskmatrix.world.scene import load_scene
from taskmatrix.world.state import Attachment, WorldState

COORDINATES = ("base_x", "base_y", "base_yaw", "shoulder_l", "elbow_l", "shoulder_r",
               "elbow_r", "finger_l", "finger_r", "neck")


@pytest.fixture(scope="module")
def scene(living_room_path):
    return load_scene(living_room_path)


@pytest.fixture
def body() -> Body:
    groups = {"base": np.array([0, 1, 2]), "left_arm": np.array([3, 4]),
              "right_arm": np.array([5, 6]), "left_fingers": np.array([7]),
              "right_fingers": np.array([8]), "head": np.array([9]),
              "arms": np.array([3, 4, 5, 6])}
    hands = {side: HandInfo(side, f"{side}_arm", f"{side}_arm", f"{side}_fingers",
                            np.array([0.0]), np.array([1.0])) for side in ("left", "right")}
    postures = {"arms_rest": (np.array([3, 4, 5, 6]), np.array([0.1, -0.2, 0.1, -0.2])),
                "head_up": (np.array([9]), np.array([0.3]))}
    return Body("handmade", COORDINATES, groups, postures, hands, head="head", torso=None,
                base="base")


@pytest.fixture
def state(scene) -> WorldState:
    q = np.zeros(len(COORDINATES))
    q[3:7] = [0.1, -0.2, 0.1, -0.2]
    return WorldState(
        scene=scene, q=q, coordinate_names=COORDINATES,
        object_poses={name: obj.pose for name, obj in scene.objects.items()},
        frames={"hand.left": Pose.from_xyz_rpy((0.2, 0.3, 0.9)),
                "hand.right": Pose.from_xyz_rpy((0.2, -0.3, 0.9)),
                "head.view": Pose.from_xyz_rpy((0.0, 0.0, 1.5))})


def move(state: WorldState, name: str, xyz) -> None:
    state.object_poses[name] = Pose(state.object_poses[name].rotation, np.asarray(xyz, float))


def snapshot(state: WorldState) -> dict:
    return {
        "q": state.q.copy(),
        "poses": {n: p.matrix().copy() for n, p in state.object_poses.items()},
        "frames": {n: p.matrix().copy() for n, p in state.frames.items()},
        "attachments": dict(state.attachments),
        "removed": set(state.removed),
        "time": state.time,
    }


def same(a: dict, b: dict) -> bool:
    return (np.array_equal(a["q"], b["q"]) and a["poses"].keys() == b["poses"].keys()
            and all(np.array_equal(a["poses"][n], b["poses"][n]) for n in a["poses"])
            and a["frames"].keys() == b["frames"].keys()
            and all(np.array_equal(a["frames"][n], b["frames"][n]) for n in a["frames"])
            and a["attachments"] == b["attachments"] and a["removed"] == b["removed"]
            and a["time"] == b["time"])


# -- postural ---------------------------------------------------------------------------------
def test_postural_holds_at_the_posture_and_names_the_joint_off_it(state, body):
    assert Postural("arms_rest")(state, body)
    state.q[4] += 0.01
    result = Postural("arms_rest").evaluate(state, body)
    assert not result
    assert "elbow_l" in result.reason and "0.0100" in result.reason
    assert Postural("arms_rest", tolerance=0.02)(state, body)


def test_postural_of_one_group_ignores_the_other_joints(state, body):
    state.q[4] += 0.5  # the left elbow
    assert Postural("arms_rest", group="right_arm")(state, body)
    assert not Postural("arms_rest", group="left_arm")(state, body)
    assert Postural("arms_rest", group="right_arm").name == "postural(right_arm, arms_rest)"


def test_postural_unknown_posture_or_no_joint_in_the_group_is_false(state, body):
    result = Postural("t_pose").evaluate(state, body)
    assert not result and "no posture 't_pose'" in result.reason
    result = Postural("head_up", group="left_arm").evaluate(state, body)
    assert not result and "has no joint in 'left_arm'" in result.reason


# -- near -----------------------------------------------------------------------------------
def test_near_by_box_is_the_gap_between_bounding_boxes(state, body):
    # the ball rests on the table top: its box touches the table's
    assert Near("ball", "table", 0.001)(state, body)
    move(state, "ball", (0.45, -0.15, 0.783 + 0.10))
    result = Near("ball", "table", 0.05).evaluate(state, body)
    assert not result
    assert result.reason == "ball is 0.100 m from table (beyond 0.05 m)"
    assert Near("ball", "table", 0.1001)(state, body)
    assert Near("ball", "table", 0.05).name == "near(ball, table, 0.05)"


def test_near_by_point_uses_origins_and_task_frames(state, body):
    # the ball (0.45, -0.15, 0.783) and the table's surface frame (1.0, 0.0, 0.75)
    expected = float(np.linalg.norm(np.array([0.45, -0.15, 0.783]) - [1.0, 0.0, 0.75]))
    result = Near("ball", "table.surface", expected + 1e-3, by="point").evaluate(state, body)
    assert result and f"{expected:.3f} m" in result.reason
    assert not Near("ball", "table.surface", expected - 1e-3, by="point")(state, body)
    # by box, the same two are touching
    assert Near("ball", "table", 0.0)(state, body)


def test_near_by_something_else_is_an_error():
    with pytest.raises(ValueError, match="box or point"):
        Near("ball", "table", 0.1, by="centre")


# -- above ----------------------------------------------------------------------------------
def test_above_compares_bottom_of_x_with_top_of_y(state, body):
    assert Above("ball", "table")(state, body)  # resting on it: gap 0
    assert not Above("table", "ball")(state, body)
    move(state, "ball", (0.45, -0.15, 0.5))  # under the table top
    result = Above("ball", "table").evaluate(state, body)
    assert not result and "-0.283 m" in result.reason
    # the paper's above says nothing of horizontal overlap
    move(state, "ball", (-2.0, 2.0, 1.0))
    assert Above("ball", "table")(state, body)


# -- graspable, grasping ----------------------------------------------------------------------
def test_graspable_when_a_free_hands_grasp_frame_is_at_the_object(state, body):
    assert not Graspable("ball")(state, body)
    state.frames["hand.right"] = Pose.from_xyz_rpy((0.45, -0.15, 0.783))  # inside the ball
    result = Graspable("ball").evaluate(state, body)
    assert result and "right hand's grasp frame is 0.000 m" in result.reason
    assert Graspable("ball", "right")(state, body)
    assert not Graspable("ball", "left")(state, body)
    # 1.5 cm off the surface: within the 2 cm default, not within 1 cm
    state.frames["hand.right"] = Pose.from_xyz_rpy((0.45, -0.15, 0.783 + 0.033 + 0.015))
    assert Graspable("ball", "right")(state, body)
    assert not Graspable("ball", "right", tolerance=0.01)(state, body)


def test_graspable_only_by_a_graspable_part_of_a_graspable_object(state, body):
    # the broom is held by its handle, not its head
    head = state.object_poses["broom"] @ Pose.from_xyz_rpy((0.0, 0.14, 0.04))  # its end
    state.frames["hand.left"] = head
    result = Graspable("broom", "left").evaluate(state, body)
    assert not result and "from broom" in result.reason
    handle = state.object_poses["broom"] @ state.scene.object("broom").frame("handle")
    state.frames["hand.left"] = handle
    assert Graspable("broom", "left")(state, body)
    result = Graspable("table").evaluate(state, body)
    assert not result and result.reason == "table is not graspable"
    assert not Graspable("unicorn")(state, body)


def test_graspable_needs_a_free_hand(state, body):
    state.frames["hand.right"] = Pose.from_xyz_rpy((0.45, -0.15, 0.783))
    state.attachments["right"] = Attachment("vacuum", "right", Pose())
    result = Graspable("ball", "right").evaluate(state, body)
    assert not result and result.reason == "no free hand"


def test_grasping_reads_the_attachments(state, body):
    assert not Grasping("ball")(state, body)
    state.attachments["left"] = Attachment("ball", "left", Pose())
    assert Grasping("ball")(state, body)
    assert Grasping("ball", "left")(state, body)
    result = Grasping("ball", "right").evaluate(state, body)
    assert not result and result.reason == "ball is in the left hand, not the right"
    assert Grasping("ball", "right").name == "grasping(ball, right)"


# -- combinations -----------------------------------------------------------------------------
def test_all_any_not(state, body):
    yes, no = Near("ball", "table", 0.01), Grasping("ball")
    assert All(yes, yes)(state, body)
    result = All(yes, no, yes).evaluate(state, body)
    assert not result and result.reason.startswith("grasping(ball) is false: no hand holds")
    result = Any(no, yes).evaluate(state, body)
    assert result and result.reason.startswith("near(ball, table, 0.01) holds")
    result = Any(no, Not(yes)).evaluate(state, body)
    assert not result and result.reason.startswith("none holds (grasping(ball): ")
    assert Not(no)(state, body) and not Not(yes)(state, body)
    assert Not(no).evaluate(state, body).reason == no.evaluate(state, body).reason
    assert All(yes, Not(no)).name == "all(near(ball, table, 0.01), not(grasping(ball)))"
    assert Any().evaluate(state, body).value is False
    assert All().evaluate(state, body).value is True


def test_all_stops_at_the_first_false_condition(state, body):
    calls = []

    class Counting(Condition):
        @property
        def name(self) -> str:
            return "counting"

        def evaluate(self, state, body):
            calls.append(1)
            return Grasping("ball").evaluate(state, body)

    All(Grasping("ball"), Counting())(state, body)
    Any(Near("ball", "table", 0.01), Counting())(state, body)
    assert calls == []


# -- purity -----------------------------------------------------------------------------------
def every_condition() -> list[Condition]:
    basic = [Postural("arms_rest"), Postural("arms_rest", "left_arm"), Postural("nope"),
             Near("ball", "table", 0.05), Near("ball", "vacuum.handle", 1.0, by="point"),
             Above("ball", "table"), Above("vacuum", "ball"), Graspable("ball"),
             Graspable("ball", "right", 0.5), Graspable("table"), Grasping("ball"),
             Grasping("vacuum", "left")]
    return basic + [All(*basic), Any(*basic), Not(basic[0]), Not(All(basic[3], basic[7]))]


@pytest.mark.parametrize("held", [False, True])
def test_conditions_never_change_the_state(state, body, held):
    if held:
        state.attachments["left"] = Attachment("vacuum", "left", Pose.from_xyz_rpy((0, 0, 0.1)))
        state.removed.add("debris_1")
    before = snapshot(state)
    body_before = copy.deepcopy(body)
    for condition in every_condition():
        first = condition.evaluate(state, body)
        again = condition(state, body)
        assert (first.value, first.reason) == (again.value, again.reason), condition.name
        assert same(before, snapshot(state)), condition.name
    assert body.postures.keys() == body_before.postures.keys()
    for name, (idx, values) in body.postures.items():
        assert np.array_equal(idx, body_before.postures[name][0])
        assert np.array_equal(values, body_before.postures[name][1])


@settings(max_examples=60, deadline=None)
@given(x=st.floats(-2.5, 2.5), y=st.floats(-2.0, 2.0), z=st.floats(0.03, 2.0),
       d=st.floats(0.0, 1.0))
def test_near_by_box_is_symmetric_and_pure(scene, x, y, z, d):
    state = WorldState(scene=scene, q=np.zeros(1), coordinate_names=("x",),
                       object_poses={n: o.pose for n, o in scene.objects.items()})
    move(state, "ball", (x, y, z))
    before = snapshot(state)
    body = Body("none", ("x",), {}, {}, {}, None, None, None)
    forward = Near("ball", "vacuum", d)(state, body)
    backward = Near("vacuum", "ball", d)(state, body)
    assert forward.value == backward.value
    # above and below cannot both hold of two boxes with height
    assert not (Above("ball", "vacuum")(state, body) and Above("vacuum", "ball")(state, body))
    assert same(before, snapshot(state))
