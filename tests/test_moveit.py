"""MoveIt in: PlanningScene and MotionPlanRequest files, planned on TIAGo.

The fixtures in ``tests/moveit/`` are written as ``moveit_msgs`` writes the messages:
``tiago_table_scene.yaml`` as ROS 1's ``rostopic echo`` (a table, a box, a bottle, a shelf
board hanging on the wall, a cone, a mesh wedge), ``table_scene_ros2.json`` as ROS 2's (bytes
as ``b'\\x00'``, stamps with ``sec``/``nanosec``, the base moved by the virtual joint),
``joint_goal_request.yaml`` and ``pose_goal_request.json`` the two kinds of goal.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from taskmatrix.errors import MoveItError, SceneError
from taskmatrix.skills.types import PlanStatus
from taskmatrix.world.moveit import (
    CONE_SEGMENTS,
    PoseGoal,
    cone_mesh,
    is_planning_scene,
    load_motion_request,
    load_planning_scene,
    mesh_file,
    to_scene,
)
from taskmatrix.world.pose import Pose
from taskmatrix.world.shapes import Box, Cylinder, Mesh, Sphere

DATA = Path(__file__).parent / "moveit"
SCENE = DATA / "tiago_table_scene.yaml"
SCENE_ROS2 = DATA / "table_scene_ros2.json"
JOINT_REQUEST = DATA / "joint_goal_request.yaml"
POSE_REQUEST = DATA / "pose_goal_request.json"
JOINT_GOAL = {"torso_lift_joint": 0.3, "arm_1_joint": 1.2, "arm_2_joint": 0.4,
              "arm_3_joint": -1.6, "arm_4_joint": 1.6, "arm_5_joint": 1.57,
              "arm_6_joint": 0.0, "arm_7_joint": 0.0}


def world_frames(frame: str) -> Pose | None:
    """Frames as a robot at the origin would give them: the world and its footprint."""
    return Pose.identity() if frame in ("", "odom", "world", "base_footprint") else None


# -- reading the planning scene (pure data) ---------------------------------------------------


def test_a_ros1_planning_scene_reads_every_shape_with_moveit_s_dimensions():
    moveit = load_planning_scene(SCENE)
    assert list(moveit.objects) == ["table", "box", "bottle", "shelf_board", "lamp_shade",
                                    "wedge"]
    table = moveit.objects["table"]
    top, leg, _ = (p.shape for p in table.parts)
    assert isinstance(top, Box) and np.allclose(top.size, [0.6, 1.0, 0.04])
    # CYLINDER dimensions are [height, radius]
    assert isinstance(leg, Cylinder) and (leg.length, leg.radius) == (0.68, 0.03)
    assert np.allclose(table.parts[1].T_object_part.translation, [0.0, 0.45, 0.34])
    assert table.frame_id == "table_frame" and "top" in table.subframes
    bottle = moveit.objects["bottle"]
    assert isinstance(bottle.parts[1].shape, Sphere) and bottle.parts[1].shape.radius == 0.03
    # a quaternion (x, y, z, w) of 45 degrees about z
    box = moveit.objects["box"]
    assert box.frame_id == "base_footprint"
    assert math.isclose(box.pose.rpy()[2], math.pi / 4, abs_tol=1e-6)
    # a cone and an inline mesh are meshes, their bounding boxes MoveIt's
    cone = moveit.objects["lamp_shade"].parts[0].shape
    assert isinstance(cone, Mesh)
    assert math.isclose(cone.half_extents[2], 0.125) and math.isclose(cone.center[2], 0.0,
                                                                      abs_tol=1e-6)
    wedge = moveit.objects["wedge"].parts[0].shape
    assert isinstance(wedge, Mesh) and np.allclose(wedge.half_extents, [0.15, 0.15, 0.1])
    assert moveit.colors["table"] == (0.55, 0.35, 0.2, 1.0)
    assert [(j.name, j.position) for j in moveit.robot_state.joints][:2] == [
        ("torso_lift_joint", 0.15), ("arm_1_joint", 0.2)]
    assert moveit.robot_state.multi_dof[0].name == "virtual_joint"
    assert moveit.fixed_frames[0].child == "table_frame"
    assert not moveit.collision_matrix.allows("table", "box")


def test_the_scene_puts_objects_where_their_frames_are_and_makes_them_obstacles():
    scene = to_scene(load_planning_scene(SCENE), world_frames)
    table = scene.object("table")
    assert np.allclose(table.pose.translation, [0.85, 0.0, 0.0])  # table_frame's transform
    assert table.frames["top"].translation[2] == pytest.approx(0.72)
    assert all(o.fixed and o.kind == "fixture" for o in scene.objects.values())
    assert set(scene.object("box").overlaps) == set(scene.objects) - {"box"}
    assert not scene.bounds_given


def test_an_unknown_frame_names_the_field():
    with pytest.raises(MoveItError, match=r"tiago_table_scene.yaml:\d+: "
                       r"world.collision_objects\[1\].header.frame_id: unknown frame"):
        to_scene(load_planning_scene(SCENE), lambda f: Pose.identity() if f == "odom" else None)


def test_a_ros2_json_scene_reads_bytes_and_applies_operations_in_order():
    moveit = load_planning_scene(SCENE_ROS2)
    assert list(moveit.objects) == ["table", "box"]
    # ADD (b'\x00') then MOVE (b'\x03'): the box keeps its shape at its new pose
    box = moveit.objects["box"]
    assert np.allclose(box.pose.translation, [1.3, -0.1, 0.8])
    assert isinstance(box.parts[0].shape, Box)
    assert moveit.collision_matrix.allows("box", "arm_1_link")  # a default entry
    assert not moveit.collision_matrix.allows("table", "arm_1_link")
    assert is_planning_scene(SCENE_ROS2) and is_planning_scene(SCENE)


def test_our_own_scenes_are_not_planning_scenes():
    from taskmatrix.runtime.api import scene_path

    assert not is_planning_scene(scene_path("living_room"))


def test_the_cone_mesh_holds_the_cone_and_a_mesh_is_written_once(tmp_path, monkeypatch):
    monkeypatch.setenv("TASKMATRIX_CACHE", str(tmp_path))
    vertices, triangles = cone_mesh(0.4, 0.1)
    rim = vertices[:CONE_SEGMENTS]
    # every edge of the base polygon lies outside the circle: its apothem is the radius
    midpoints = (rim + np.roll(rim, -1, axis=0)) / 2
    assert np.allclose(np.linalg.norm(midpoints[:, :2], axis=1), 0.1)
    assert vertices[:, 2].min() == -0.2 and vertices[:, 2].max() == 0.2
    first = mesh_file(vertices, triangles)
    assert first.parent == tmp_path / "moveit" and first.suffix == ".stl"
    assert mesh_file(vertices, triangles) == first
    loaded = Mesh.load(first)
    assert np.allclose(loaded.half_extents[2], 0.2, atol=1e-6)


def test_operations_remove_append_and_move(tmp_path):
    path = tmp_path / "ops.yaml"
    path.write_text("""\
world:
  collision_objects:
    - {id: a, primitives: [{type: 1, dimensions: [0.1, 0.1, 0.1]}],
       primitive_poses: [{position: {x: 1, y: 0, z: 0.5}}]}
    - {id: b, primitives: [{type: 2, dimensions: [0.1]}]}
    - {id: a, operation: 2, primitives: [{type: 2, dimensions: [0.05]}],
       primitive_poses: [{position: {x: 0, y: 0, z: 1}}]}
    - {id: b, operation: 1}
    - {id: a, operation: 3, pose: {position: {x: 0, y: 1, z: 0}}}
""")
    moveit = load_planning_scene(path)
    assert list(moveit.objects) == ["a"]
    a = moveit.objects["a"]
    assert [p.name for p in a.parts] == ["primitive0", "primitive1"]
    assert np.allclose(a.pose.translation, [0, 1, 0])
    assert np.allclose(a.parts[1].T_object_part.translation, [0, 0, 1])


BAD_SCENES = [
    ("world: {collision_objects: [{id: a, primitives: [{type: 7, dimensions: [1]}]}]}",
     r"world.collision_objects\[0\].primitives\[0\].type: unknown primitive type 7"),
    ("world: {collision_objects: [{id: a, primitives: [{type: 5, dimensions: [1]}]}]}",
     r"type: unknown primitive type 5 \(5, PRISM, is not read"),
    ("world: {collision_objects: [{id: a, primitives: [{type: 1, dimensions: [1]}],\n"
     "  primitive_poses: [{orientation: {x: 0, y: 0, z: 0, w: 0}}]}]}",
     r"primitive_poses\[0\].orientation: a quaternion of zero length"),
    ("world: {collision_objects: [{id: a, primitives: [{type: 3, dimensions: [0.5]}]}]}",
     r"primitives\[0\].dimensions: a CYLINDER has dimensions \[height, radius\]"),
    ("world: {collision_objects: [{id: a, primitives: [{type: 1, dimensions: [1, 1, 1]}],\n"
     "  primitive_poses: []}]}",
     r"primitive_poses: 0 pose\(s\) for 1 primitives"),
    ("world: {collision_objects: [{id: a, operation: 3}]}",
     r"collision_objects\[0\].id: MOVE of 'a', which is not in the scene"),
    ("world: {collision_objects: [{id: a, operation: 9}]}",
     r"operation: unknown value 9"),
    ("world: {collision_objects: [{id: a, meshes: [{vertices: [{x: 0}, {x: 1}, {y: 1}],\n"
     "  triangles: [{vertex_indices: [0, 1, 3]}]}]}]}",
     r"meshes\[0\].triangles\[0\].vertex_indices: vertex index 3 beyond"),
    ("world: {octomap: {octomap: {data: [1, 2]}}}", r"world.octomap.octomap.data: octomaps"),
    ("robot_state: {attached_collision_objects: [{link_name: x}]}",
     r"robot_state.attached_collision_objects: attached collision objects are not read"),
    ("link_padding: [{link_name: arm_1_link, padding: 0.02}]",
     r"link_padding\[0\].padding: 0.02 m: a link padding"),
    ("world: {collision_objects: [{id: a, primitivs: []}]}",
     r"world.collision_objects\[0\].primitivs: unknown field 'primitivs' \(did you mean "
     r"'primitives'\?\)"),
]


@pytest.mark.parametrize(("text", "message"), BAD_SCENES)
def test_bad_planning_scenes_name_the_file_line_and_field(tmp_path, text, message):
    path = tmp_path / "bad_scene.yaml"
    path.write_text(text + "\n")
    with pytest.raises(MoveItError, match=r"bad_scene.yaml:\d+: \S*" + message) as caught:
        load_planning_scene(path)
    assert isinstance(caught.value, SceneError) and "\n" not in str(caught.value)


# -- reading the request (pure data) ----------------------------------------------------------


def test_a_joint_goal_request_reads_its_constraints():
    request = load_motion_request(JOINT_REQUEST)
    assert request.group == "arm_torso" and request.planner_id == "RRTConnectkConfigDefault"
    assert request.allowed_planning_time == 5.0
    (goal,) = request.goals
    assert {j.name: j.position for j in goal.joints} == JOINT_GOAL
    assert goal.joints[0].tolerance_above == 1e-4 and goal.pose is None


def test_a_request_inside_a_move_group_goal_is_read_where_it_is(tmp_path):
    import yaml

    request = yaml.safe_load(JOINT_REQUEST.read_text())
    wrapped = {"header": {"seq": 1, "stamp": {"secs": 0, "nsecs": 0}, "frame_id": ""},
               "goal_id": {"stamp": {"secs": 0, "nsecs": 0}, "id": "g"},
               "goal": {"request": request, "planning_options": {"plan_only": True}}}
    path = tmp_path / "move_group_goal.yaml"
    path.write_text(yaml.safe_dump(wrapped))
    read = load_motion_request(path)
    assert read.group == "arm_torso" and len(read.goals[0].joints) == 8
    assert read.group_where.field == "goal.request.group_name"


def test_a_pose_goal_request_reads_its_region_and_orientation():
    request = load_motion_request(POSE_REQUEST)
    (goal,) = request.goals
    pose = goal.pose
    assert pose is not None and pose.link == "arm_tool_link"
    assert pose.frame_id == "base_footprint" and pose.position_tolerance == 0.001
    assert np.allclose(pose.T_frame_target.translation, [0.6, -0.1, 0.95])
    assert np.allclose(pose.T_frame_target.rpy(), [math.pi / 2, 0, 0], atol=1e-6)
    assert np.allclose(pose.angle_tolerances, 0.01)
    assert [(j.name, j.position) for j in request.start_state.joints] == [
        ("torso_lift_joint", 0.2)]


BAD_REQUESTS = [
    ("goal_constraints: [{joint_constraints: [{joint_name: a, position: 0}]}]",
     r"bad_request.yaml:1: group_name: missing: the group to plan for"),
    ("group_name: arm\ngoal_constraints: []", r"goal_constraints: no goal"),
    ("group_name: arm\ngoal_constraints: [{position_constraints: [{link_name: l,\n"
     "  constraint_region: {primitives: [{type: 2, dimensions: [0.01]}],\n"
     "  primitive_poses: [{orientation: {x: 0, y: 0, z: 0, w: 0}}]}}]}]",
     r"primitive_poses\[0\].orientation: a quaternion of zero length"),
    ("group_name: arm\ngoal_constraints: [{orientation_constraints: [{link_name: l}]}]",
     r"orientation_constraints\[0\]: an orientation goal needs a position constraint"),
    ("group_name: arm\ngoal_constraints: [{}]", r"goal_constraints\[0\]: an empty goal set"),
    ("group_name: arm\npath_constraints: {joint_constraints: [{joint_name: a, position: 0}]}\n"
     "goal_constraints: [{joint_constraints: [{joint_name: a, position: 0}]}]",
     r"path_constraints.joint_constraints: path constraints are not read"),
]


@pytest.mark.parametrize(("text", "message"), BAD_REQUESTS)
def test_bad_requests_name_the_file_line_and_field(tmp_path, text, message):
    path = tmp_path / "bad_request.yaml"
    path.write_text(text + "\n")
    with pytest.raises(MoveItError, match=message):
        load_motion_request(path)


# -- any file is a message or its error ---------------------------------------------------------

MOVEIT_WORDS = ["world", "collision_objects", "id", "header", "frame_id", "pose", "position",
                "orientation", "x", "y", "z", "w", "primitives", "primitive_poses", "type",
                "dimensions", "meshes", "mesh_poses", "vertices", "triangles",
                "vertex_indices", "operation", "robot_state", "joint_state", "name",
                "goal_constraints", "joint_constraints", "joint_name", "position_constraints",
                "orientation_constraints", "constraint_region", "link_name", "group_name",
                "b'\\x03'", "odom", "base_footprint"]


@pytest.mark.parametrize(("source", "reader"), [
    (SCENE, load_planning_scene), (JOINT_REQUEST, load_motion_request),
    (POSE_REQUEST, load_motion_request)])
def test_a_mutated_message_is_read_or_refused_with_a_moveit_error(tmp_path, monkeypatch,
                                                                 source, reader):
    import yaml
    from hypothesis import given
    from hypothesis import strategies as st

    from test_properties import FEWER, dump, mutate

    monkeypatch.setenv("TASKMATRIX_CACHE", str(tmp_path))
    original = yaml.safe_load(source.read_text())
    path = tmp_path / "message.yaml"

    @FEWER
    @given(data=st.data(), n=st.integers(1, 4))
    def check(data, n):
        path.write_text(dump(mutate(original, data, MOVEIT_WORDS, n)))
        try:
            reader(path)
        except MoveItError as exc:
            assert str(exc).startswith(str(path)) and "\n" not in str(exc)

    check()


# -- on TIAGo ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def world():
    from taskmatrix.runtime.api import World

    return World.load("tiago", str(SCENE))


def test_the_robot_stands_where_the_state_says_and_frames_follow_the_base():
    from taskmatrix.runtime.api import World

    w = World.load("tiago", str(SCENE_ROS2))
    index = {n: i for i, n in enumerate(w.robot.coordinate_names)}
    assert np.allclose(w.state.q[:3], [0.5, -0.25, 0.0])
    assert w.state.q[index["arm_1_joint"]] == 0.2
    # the table is given in base_footprint, which the virtual joint put at (0.5, -0.25)
    assert np.allclose(w.state.scene.object("table").pose.translation, [1.35, -0.25, 0.35])
    assert w.allowed == ("box",)  # its default entry allows every link
    assert np.allclose(w.standing.spot.translation[:2], [0.5, -0.25]) and not w.standing.moved


def test_a_joint_the_robot_lacks_names_the_field(tmp_path):
    from taskmatrix.runtime.api import World

    path = tmp_path / "scene.yaml"
    path.write_text("robot_state: {joint_state: {name: [arm_1_joint, arm_9_joint], "
                    "position: [0.1, 0.2]}}\nworld: {collision_objects: []}\n")
    with pytest.raises(MoveItError, match=r"scene.yaml:1: robot_state.joint_state.name\[1\]: "
                       r"robot 'tiago' has no joint 'arm_9_joint'"):
        World.load("tiago", str(path))


def test_a_joint_goal_plans_from_the_scene_s_state_to_the_goal(world):
    from taskmatrix.runtime.api import plan

    result = plan(world, "arm_torso", goal=JOINT_GOAL, time_budget=5.0)
    assert result.status is PlanStatus.SOLVED, result.reason
    assert result.joints[0] == "torso_lift_joint"
    index = {n: i for i, n in enumerate(world.robot.coordinate_names)}
    start = [world.state.q[index[j]] for j in result.joints]
    assert np.allclose(result.path[0], start)  # torso 0.15 from the scene's robot_state
    assert np.allclose(result.path[-1], [JOINT_GOAL[j] for j in result.joints])
    assert result.processor_time > 0 and result.length() > 0


def test_a_pose_goal_puts_the_link_at_its_target(world):
    from taskmatrix.runtime.api import plan

    target = Pose.from_xyz_rpy((0.6, -0.1, 0.95), (0.0, 0.0, 0.0))
    result = plan(world, "arm_torso", goal=PoseGoal("arm_tool_link", target))
    assert result.status is PlanStatus.SOLVED, result.reason
    reached = world.skills.kinematics.frame_pose(result.q_goal, "arm_tool_link")
    distance, angle = reached.distance_to(target)
    assert distance <= 1e-3 and angle <= 1e-2


def test_goals_may_be_given_in_a_fixed_frame_or_on_an_object_s_subframe(world, tmp_path):
    from taskmatrix.runtime.api import plan_request

    # table_frame is at x 0.85 (fixed_frame_transforms); table/top 0.72 above it
    for frame, xyz in (("table_frame", (-0.25, -0.1, 0.95)), ("table/top", (-0.25, -0.1, 0.23))):
        path = tmp_path / "request.yaml"
        path.write_text(f"""\
group_name: arm_torso
goal_constraints:
  - position_constraints:
      - header: {{frame_id: {frame}}}
        link_name: arm_tool_link
        constraint_region:
          primitives: [{{type: 2, dimensions: [0.002]}}]
          primitive_poses: [{{position: {{x: {xyz[0]}, y: {xyz[1]}, z: {xyz[2]}}}}}]
    orientation_constraints:
      - header: {{frame_id: {frame}}}
        link_name: arm_tool_link
        orientation: {{x: 0, y: 0, z: 0, w: 1}}
        absolute_x_axis_tolerance: 0.02
        absolute_y_axis_tolerance: 0.02
        absolute_z_axis_tolerance: 0.02
""")
        result = plan_request(world, load_motion_request(path))
        assert result.status is PlanStatus.SOLVED, (frame, result.reason)
        reached = world.skills.kinematics.frame_pose(result.q_goal, "arm_tool_link")
        assert np.allclose(reached.translation, [0.6, -0.1, 0.95], atol=2e-3), frame
    path.write_text("group_name: arm_torso\ngoal_constraints: [{position_constraints: [{\n"
                    "  header: {frame_id: shelf}, link_name: arm_tool_link, constraint_region:"
                    " {primitives: [{type: 2, dimensions: [0.01]}], primitive_poses: [{}]}}]}]\n")
    with pytest.raises(MoveItError, match=r"request.yaml:3: goal_constraints\[0\]."
                       r"position_constraints\[0\].header.frame_id: unknown frame 'shelf'"):
        plan_request(world, load_motion_request(path))


def test_a_joint_goal_within_its_tolerance_of_a_limit_is_put_on_it(world):
    from taskmatrix.runtime.api import plan
    from taskmatrix.world.moveit import JointGoal

    goal = [JointGoal("arm_1_joint", -5e-5, tolerance_above=1e-4, tolerance_below=1e-4)]
    result = plan(world, "arm", goal=goal)
    assert result.status is PlanStatus.SOLVED, result.reason
    assert result.path[-1][0] == 0.0  # arm_1_joint's lower limit
    beyond = plan(world, "arm", goal=[JointGoal("arm_1_joint", -2e-4, 1e-4, 1e-4)])
    assert beyond.status is PlanStatus.GOAL_OUT_OF_LIMITS


@pytest.mark.parametrize(("goal", "status", "reason"), [
    ({"arm_1_joint": 3.5}, PlanStatus.GOAL_OUT_OF_LIMITS,
     r"arm_1_joint 3.5000 outside \[0.0000, 2.7489\]"),
    (PoseGoal("arm_tool_link", Pose.from_xyz_rpy((2.5, 0.0, 1.0))), PlanStatus.NO_IK_SOLUTION,
     "beyond the reach"),
    (PoseGoal("arm_tool_link", Pose.from_xyz_rpy((0.85, 0.0, 0.70))),
     PlanStatus.GOAL_IN_COLLISION, "table"),
])
def test_goals_that_cannot_be_reached_are_a_status_not_an_exception(world, goal, status,
                                                                     reason):
    from taskmatrix.runtime.api import plan

    result = plan(world, "arm_torso", goal=goal, time_budget=2.0)
    assert result.status is status
    assert result.path.shape == (0, 8)
    assert pytest.approx(0.0) == result.length()
    import re

    assert re.search(reason, result.reason), result.reason


def test_a_start_outside_the_limits_is_a_status(world):
    from taskmatrix.runtime.api import plan

    result = plan(world, "arm_torso", start={"arm_1_joint": -1.0}, goal=JOINT_GOAL)
    assert result.status is PlanStatus.START_OUT_OF_LIMITS
    assert "arm_1_joint -1.0000" in result.reason


def test_requests_naming_what_the_robot_lacks_are_bad_input(world, tmp_path):
    from taskmatrix.runtime.api import plan, plan_request

    path = tmp_path / "request.yaml"
    path.write_text("group_name: arms\ngoal_constraints: [{joint_constraints: "
                    "[{joint_name: arm_1_joint, position: 0.5}]}]\n")
    with pytest.raises(MoveItError, match=r"request.yaml:1: group_name: robot 'tiago' has no "
                       r"group 'arms' \(did you mean 'arm'\?\)"):
        plan_request(world, load_motion_request(path))
    path.write_text("group_name: arm\ngoal_constraints: [{joint_constraints: "
                    "[{joint_name: torso_lift_joint, position: 0.5}]}]\n")
    with pytest.raises(MoveItError, match=r"joint_constraints\[0\].joint_name: joint "
                       r"'torso_lift_joint' is not in group 'arm'"):
        plan_request(world, load_motion_request(path))
    with pytest.raises(MoveItError, match="has no joint 'arm_8_joint'"):
        plan(world, "arm", goal={"arm_8_joint": 0.1})
    with pytest.raises(MoveItError, match="has no link 'gripper_link'"):
        plan(world, "arm", goal=PoseGoal("gripper_link", Pose.identity()))
    with pytest.raises(MoveItError, match="no hand of 'tiago' moves with link 'head_2_link'"):
        plan(world, "arm_torso", goal=PoseGoal("head_2_link", Pose.identity()))


TALOS_SCENE = """\
name: talos_table
robot_state:
  joint_state: {name: [leg_left_4_joint, arm_left_1_joint], position: [0.3, 0.2]}
  multi_dof_joint_state:
    joint_names: [world_joint]
    transforms: [{translation: {x: 0.1, y: 0.0, z: 1.02}, rotation: {x: 0, y: 0, z: 0, w: 1}}]
world:
  collision_objects:
    - header: {frame_id: odom}
      id: table
      primitives: [{type: 1, dimensions: [0.6, 1.2, 0.05]}]
      primitive_poses: [{position: {x: 0.75, y: 0.0, z: 0.8}}]
    - header: {frame_id: base_link}
      id: can
      primitives: [{type: 3, dimensions: [0.12, 0.035]}]
      primitive_poses: [{position: {x: 0.55, y: 0.1, z: -0.12}}]
"""


def test_talos_s_left_arm_reaches_over_a_table_given_in_its_root_frame(tmp_path):
    from taskmatrix.runtime.api import World, plan

    path = tmp_path / "talos_table.yaml"
    path.write_text(TALOS_SCENE)
    w = World.load("talos", str(path))
    index = {n: i for i, n in enumerate(w.robot.coordinate_names)}
    assert w.state.q[index["arm_left_1_joint"]] == 0.2
    assert "leg_left_4_joint" in w.robot.locked_values  # held standing: it keeps its value
    root = w.skills.kinematics.frame_pose(w.state.q, "base_link")
    assert np.allclose(root.translation[:2], [0.1, 0.0])  # the virtual joint's x and y
    can = w.state.scene.object("can")
    assert np.allclose(can.pose.translation, root.translation)  # given in base_link
    target = Pose.from_xyz_rpy((0.5, 0.3, 1.1), (0.0, -math.pi / 2, 0.0))
    result = plan(w, "l_arm_torso",
                  goal=PoseGoal("gripper_left_base_link", target,
                                angle_tolerances=np.full(3, 0.05)))
    assert result.status is PlanStatus.SOLVED, result.reason
    reached = w.skills.kinematics.frame_pose(result.q_goal, "gripper_left_base_link")
    distance, angle = reached.distance_to(target)
    assert distance <= 1e-3 and angle <= 0.05
    assert plan(w, "l_arm", goal={"arm_left_4_joint": -1.0}).status \
        is PlanStatus.GOAL_IN_COLLISION  # the fingers in the table top
    with pytest.raises(MoveItError, match="joint 'leg_left_4_joint' is held at"):
        plan(w, "l_arm", goal={"leg_left_4_joint": 0.3})


# -- the command line -------------------------------------------------------------------------


def taskmatrix(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "taskmatrix.cli", *args], capture_output=True,
                          text=True, timeout=600)


def test_a_bad_request_exits_2_with_one_line(tmp_path):
    path = tmp_path / "request.yaml"
    path.write_text("group_name: arm_torso\ngoal_constraints: [{position_constraints: "
                    "[{link_name: arm_tool_link, constraint_region: {primitives: "
                    "[{type: 9, dimensions: [0.01]}], primitive_poses: [{}]}}]}]\n")
    out = taskmatrix("plan", "--robot", "tiago", "--scene", str(SCENE), "--request", str(path))
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "request.yaml:2: goal_constraints[0].position_constraints[0]." \
        "constraint_region.primitives[0].type: unknown primitive type 9" in lines[0]
    assert out.stdout == ""


@pytest.mark.slow
def test_taskmatrix_plan_plans_both_requests_end_to_end():
    out = taskmatrix("plan", "--robot", "tiago", "--scene", str(SCENE), "--request",
                     str(JOINT_REQUEST), "--json")
    assert out.returncode == 0, out.stderr
    payload = json.loads(out.stdout)
    assert payload["status"] == "solved" and payload["planner"] == "RRTConnect"
    assert payload["joints"] == list(JOINT_GOAL)
    waypoints = np.array(payload["waypoints"])
    assert np.allclose(waypoints[0], [0.15, 0.2, -1.34, -0.2, 1.94, -1.57, 1.37, 0.0])
    assert np.allclose(waypoints[-1], list(JOINT_GOAL.values()))
    length = float(np.sum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1)))
    assert payload["path_length"] == pytest.approx(length, abs=1e-4)
    assert payload["time"] > 0

    out = taskmatrix("plan", "--robot", "tiago", "--scene", str(SCENE_ROS2), "--request",
                     str(POSE_REQUEST))
    assert out.returncode == 0, out.stderr
    first = out.stdout.splitlines()[0]
    assert first.startswith("solved: group arm_torso, RRTConnect, ") and "path length" in first
    assert out.stdout.splitlines()[1].startswith("joints: torso_lift_joint arm_1_joint")

    out = taskmatrix("check", str(SCENE), str(SCENE_ROS2))
    assert out.returncode == 0 and out.stdout.count("MoveIt planning scene") == 2


# -- docs/planning.md -------------------------------------------------------------------------

ROOT = Path(__file__).parent.parent
DOC = ROOT / "docs" / "planning.md"


def test_the_planning_guide_names_every_field_the_readers_read():
    from taskmatrix.world import moveit

    doc = DOC.read_text()
    fields = {*moveit.SCENE_KEYS, *moveit._OBJECT, *moveit._REQUEST, *moveit._CONSTRAINTS,
              "pose", "primitive_poses", "mesh_poses", "subframe_names", "operation"}
    missing = sorted(f for f in fields if f"`{f}`" not in doc)
    assert not missing, f"docs/planning.md does not name: {missing}"
    for status in PlanStatus:
        assert f"`{status}`" in doc, f"docs/planning.md says when {status} comes back"


def test_the_python_example_of_the_planning_guide_runs(monkeypatch):
    import re

    (code,) = re.findall(r"```python\n(.*?)```", DOC.read_text(), re.DOTALL)
    monkeypatch.chdir(ROOT)
    namespace: dict = {}
    exec(compile(code, "docs/planning.md", "exec"), namespace)  # noqa: S102
    assert namespace["result"].status is PlanStatus.SOLVED, namespace["result"].reason


def test_an_allowance_for_some_links_lets_only_those_touch(tmp_path):
    """The matrix allows the box to touch TIAGo's palm and index finger, not the rest: the
    world's ``allowed`` holds those two pairs, a check with it takes the box at the palm as
    free and the box at the elbow as a contact."""
    import pinocchio as pin

    from taskmatrix.runtime.api import World
    from taskmatrix.world.pose import Pose

    rows = ["[False, False, False, False, False]", "[False, False, False, True, True]",
            "[False, False, False, False, False]", "[False, True, False, False, False]",
            "[False, True, False, False, False]"]
    matrix = ("allowed_collision_matrix:\n"
              "  entry_names: [table, box, bottle, hand_palm_link, hand_index_link]\n"
              "  entry_values:\n" + "".join(f"    - {{enabled: {r}}}\n" for r in rows))
    original = SCENE.read_text()
    start = original.index("allowed_collision_matrix:")
    end = original.index("  default_entry_names:")
    text = original[:start] + matrix + original[end:]
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    w = World.load("tiago", str(path))
    assert set(w.allowed) == {("box", "hand_palm_link"), ("box", "hand_index_link")}
    model, data = w.robot.model, w.robot.model.createData()
    pin.framesForwardKinematics(model, data, w.state.q)

    def box_at(frame: str, ignore: tuple) -> set[str]:
        """The links the box touches, put at ``frame``."""
        state = w.state.copy()
        state.object_poses["box"] = Pose(np.eye(3), data.oMf[model.getFrameId(frame)].translation)
        checker = w.skills.collision.checker(state, ignore=list(ignore))
        return {c.first if c.second == "box" else c.second
                for c in checker.report(state.q).contacts if "box" in (c.first, c.second)}

    everything = box_at("hand_palm_link", ())
    assert "hand_palm_link" in everything
    assert box_at("hand_palm_link", w.allowed) == everything - {"hand_palm_link",
                                                                "hand_index_link"}
    assert box_at("arm_4_link", w.allowed)
