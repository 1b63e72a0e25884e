"""Robots of any build stand where they should: fixed bases at their placement and mounting
height, the front on any axis of the root, hands without fingers, and a place to stand found
when the scene's spot is in collision.

Panda (example-robot-data's ``panda_description``, its MoveIt SRDF) is the arm on a bench;
a copy of its URDF under a root turned half a turn is the robot whose root faces -x.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from conftest import EXAMPLES
from taskmatrix.errors import RobotDescriptionError, SceneError
from taskmatrix.mdm import load_behaviour, single_program
from taskmatrix.robot.model import Robot, load_robot
from taskmatrix.robot.profile import example_robot_data_share, load_profile
from taskmatrix.runtime.api import World, run
from taskmatrix.skills.pinocchio import make_skills
from taskmatrix.skills.pinocchio.placement import STEP, stand
from taskmatrix.skills.pinocchio.world import place
from taskmatrix.world.pose import Pose
from taskmatrix.world.scene import load_scene
from taskmatrix.world.state import Attachment

PANDA = example_robot_data_share() / "example-robot-data/robots/panda_description"
FINGERS = """\
    fingers:
      panda_finger_joint1: {open: 0.04, closed: 0.0}
      panda_finger_joint2: {open: 0.04, closed: 0.0}
"""


def panda_profile(tmp_path: Path, *, base: str = "{type: fixed, height: 0.75}",
                  urdf: str | None = None, fingers: bool = True, name: str = "panda") -> Path:
    """A Panda profile: the MoveIt SRDF's arm, its hand with or without finger joints."""
    hand = FINGERS if fingers else ""
    locked = "" if fingers else "locked_joints: {panda_finger_joint1: 0.0, " \
                                "panda_finger_joint2: 0.0}\n"
    text = textwrap.dedent(f"""\
        name: {name}
        urdf: {urdf or 'package://example-robot-data/robots/panda_description/urdf/panda.urdf'}
        srdf: package://example-robot-data/robots/panda_description/srdf/panda.srdf
        base: {base}
        hands:
          right:
            arm: arm
            grasp_frame: panda_hand_tcp
            approach_axis: [0, 0, 1]
        """) + hand + locked + f"rest: [default{', hands_open' if fingers else ''}]\n"
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return path


def turned_panda_urdf(tmp_path: Path, yaw: float = math.pi, z: float = 0.0) -> Path:
    """Panda's URDF under a new root link, turned by ``yaw`` (half a turn: that root faces
    -x) and ``z`` metres above it."""
    text = (PANDA / "urdf/panda.urdf").read_text()
    head, sep, rest = text.partition('    <link name="panda_link0">')
    assert sep
    turned = ('    <link name="turned_root"/>\n'
              '    <joint name="turned_root_joint" type="fixed">\n'
              '        <parent link="turned_root"/>\n        <child link="panda_link0"/>\n'
              f'        <origin xyz="0 0 {z}" rpy="0 0 {yaw}"/>\n    </joint>\n')
    path = tmp_path / "panda_turned.urdf"
    path.write_text(head + turned + sep + rest)
    return path


BENCH = """\
name: workbench
bounds: {min: [-2, -2], max: [2, 2]}
placements:
  default: {x: -0.3, y: 0.0, yaw: 0.0}
fixtures:
  - name: bench
    pose: {xyz: [0.0, 0.0, 0.0]}
    parts:
      - {name: top, box: [1.2, 0.8, 0.04], pose: {xyz: [0.0, 0.0, 0.73]}}
      - {name: leg, box: [0.1, 0.1, 0.71], pose: {xyz: [0.0, 0.0, 0.355]}}
objects:
  - name: cube
    shape: {box: [0.05, 0.05, 0.05]}
    pose: {xyz: [0.2, 0.1, 0.775]}
    graspable: true
    mass: 0.1
"""


def bench(tmp_path: Path, placements: str = "") -> Path:
    """The work bench (top at 0.75 m), the Panda's spot on it, extra placements."""
    text = BENCH.replace("placements:\n", "placements:\n" + placements)
    path = tmp_path / "bench.yaml"
    path.write_text(text)
    return path


def room(tmp_path: Path, placements: str) -> Path:
    """The living room with ``placements`` (YAML lines) in place of its own."""
    lines = (EXAMPLES / "scenes" / "living_room.yaml").read_text().splitlines()
    start = lines.index("placements:")
    end = next(i for i in range(start + 1, len(lines)) if not lines[i].startswith("  "))
    path = tmp_path / "room.yaml"
    path.write_text("\n".join([*lines[:start + 1], *placements.strip("\n").splitlines(),
                               *lines[end:]]) + "\n")
    return path


def frame_pose(robot: Robot, q: np.ndarray, name: str) -> pin.SE3:
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return data.oMf[robot.model.getFrameId(name)]


def yaw_of(R: np.ndarray) -> float:
    return float(math.atan2(R[1, 0], R[0, 0]))


# -- fixed bases: the placement (x, y, yaw) and the mounting height ---------------------------
def test_a_fixed_base_stands_at_its_placement_and_mounting_height(tmp_path: Path):
    robot = Robot(load_profile(panda_profile(tmp_path)))
    assert robot.coordinate_names[:4] == ["mount_x", "mount_y", "mount_z", "mount_yaw"]
    assert robot.dof == 9 and "mount" not in " ".join(robot.groups["all"].joints)
    scene = load_scene(bench(tmp_path, "  panda: {x: -0.2, y: 0.1, yaw: 1.5708}\n"))
    state, standing = place(robot, scene)
    root = frame_pose(robot, state.q, "panda_link0")
    np.testing.assert_allclose(root.translation, [-0.2, 0.1, 0.75], atol=1e-9)
    assert yaw_of(root.rotation) == pytest.approx(1.5708)
    assert not standing.moved and standing.height == pytest.approx(0.75)
    # the hand at rest is in front of the root: along +y here
    hand = state.frames["hand.right"].translation
    assert hand[1] - 0.1 > 0.25 and abs(hand[0] + 0.2) < 0.01
    # a scene's z is the mounting height instead of the profile's
    scene = load_scene(bench(tmp_path, "  panda: {x: -0.3, y: 0.0, z: 0.9}\n"))
    state, standing = place(robot, scene)
    assert frame_pose(robot, state.q, "panda_link0").translation[2] == pytest.approx(0.9)
    assert standing.height == pytest.approx(0.9)


def test_a_mounted_base_rests_on_its_bench_and_the_checks_leave_it_be(tmp_path: Path):
    robot = Robot(load_profile(panda_profile(tmp_path)))
    state, standing = place(robot, load_scene(bench(tmp_path)))
    assert not standing.moved
    checker = make_skills(robot).collision.checker(state)
    # the root link touches the bench top it stands on: neither the placement nor the checks
    # count it; the arm against the bench still counts
    assert checker.static_contacts == ()
    assert not checker.report(state.q).in_collision
    arm = robot.groups["arm"].q_indices
    rng = np.random.default_rng(1)
    for _ in range(200):  # a configuration with the hand down in the bench top
        q = state.q.copy()
        q[arm] = rng.uniform(robot.lower[arm], robot.upper[arm])
        hand = frame_pose(robot, q, "panda_hand_tcp").translation
        if hand[2] < 0.70 and abs(hand[0]) < 0.5 and abs(hand[1]) < 0.35:
            break
    else:
        raise AssertionError("no configuration with the hand in the bench")
    assert "bench" in {c.second for c in checker.report(q).contacts if c.kind == "scene"}


def test_check_warns_of_a_robot_reaching_under_the_floor(tmp_path: Path):
    # the arm hangs 0.3 m below its root, as a pedestal would: placed by its root on the
    # floor, it is under it
    urdf = turned_panda_urdf(tmp_path, yaw=0.0, z=-0.3)
    low = Robot(load_profile(panda_profile(tmp_path, base="{type: fixed}", urdf=str(urdf),
                                           name="hanging")))
    warning = next(w for w in low.warnings if "under the floor" in w)
    assert "reaches 0.30 m under the floor (panda_link0) with its root 0.00 m above it" in warning
    assert "give base.height" in warning and "(0.30 puts the lowest point on it)" in warning
    mounted = Robot(load_profile(panda_profile(tmp_path, base="{type: fixed, height: 0.3}",
                                               urdf=str(urdf), name="hanging")))
    assert not [w for w in mounted.warnings if "under the floor" in w]


def test_a_panda_on_a_bench_picks_up_a_cube(tmp_path: Path):
    behaviour = tmp_path / "pick.yaml"
    behaviour.write_text(textwrap.dedent("""\
        machine: pick
        states:
          reach: {task: reach, args: {target: cube}}
          grasp: {task: grasp, args: {object: cube}}
          lift: {task: position, args: {object: cube, target: {xyz: [0, 0, 0.1],
                                                                relative: true}}}
        start: [reach]
        transitions:
          - {from: reach, on: task-complete, execute: grasp}
          - {from: grasp, on: task-complete, execute: lift}
        """))
    world = World.load(str(panda_profile(tmp_path)), str(bench(tmp_path)))
    result = run(single_program(load_behaviour(behaviour)), world, max_time=60.0)
    assert result.ok, result.reason
    assert world.state.holder("cube") == "right"
    assert world.state.object_poses["cube"].translation[2] > 0.775 + 0.08


# -- the front: +x, -x, +y or -y of the root ---------------------------------------------------
@pytest.mark.parametrize("base_type", ["fixed", "planar"])
def test_a_root_facing_minus_x_with_front_minus_x_is_the_same_robot(tmp_path: Path,
                                                                      base_type: str):
    plain = Robot(load_profile(panda_profile(tmp_path, base=f"{{type: {base_type}}}")))
    turned = Robot(load_profile(panda_profile(
        tmp_path, base=f"{{type: {base_type}, front: -x}}",
        urdf=str(turned_panda_urdf(tmp_path)), name="turned")))
    assert turned.profile.base.front == "-x"
    rng = np.random.default_rng(0)
    for _ in range(5):  # the same configuration puts every frame at the same pose
        q = rng.uniform(np.maximum(plain.lower, -3), np.minimum(plain.upper, 3))
        for name in ("panda_hand_tcp", "panda_link4", "panda_link0"):
            a, b = frame_pose(plain, q, name), frame_pose(turned, q, name)
            np.testing.assert_allclose(b.homogeneous, a.homogeneous, atol=1e-9)
    # and the geometry with it
    for robot in (plain, turned):
        data = robot.model.createData()
        gdata = pin.GeometryData(robot.collision_model)
        pin.updateGeometryPlacements(robot.model, data, robot.collision_model, gdata,
                                     robot.q_rest)
        robot.__dict__["_test_geoms"] = {g.name: gdata.oMg[i].homogeneous.copy() for i, g in
                                         enumerate(robot.collision_model.geometryObjects)}
    for name, M in plain.__dict__["_test_geoms"].items():
        np.testing.assert_allclose(turned.__dict__["_test_geoms"][name], M, atol=1e-9)


def test_without_front_a_root_facing_minus_x_stands_backwards(tmp_path: Path):
    turned = Robot(load_profile(panda_profile(tmp_path, urdf=str(turned_panda_urdf(tmp_path)),
                                              name="turned")))
    hand = frame_pose(turned, turned.q_rest, "panda_hand_tcp").translation
    assert hand[0] < -0.25  # the hand at rest behind, at -x: why 'front' exists


def test_a_turned_robot_waves_and_walks_toward_its_front(tmp_path: Path):
    profile = panda_profile(tmp_path, base="{type: fixed, front: -x}",
                            urdf=str(turned_panda_urdf(tmp_path)), name="turned")
    scene = bench(tmp_path, "  turned: {x: 0.0, y: 0.0, yaw: 3.1416, z: 0.75}\n")
    world = World.load(str(profile), str(scene))
    start = world.state.frames["hand.right"].translation.copy()
    assert start[0] < -0.25  # facing -x, as placed
    from taskmatrix.tasks.wave import Wave

    result = run(Wave(hand="right", times=1), world, max_time=30.0)
    assert result.ok, result.reason
    xs = [frames["hand.right"][0, 3] for frames in result.trace.frames]
    assert min(xs) < start[0] - 0.08, "the hand went forward (to -x), where the robot faces"
    # walking: a planar turned robot walks to a pose and faces its yaw there
    planar = panda_profile(tmp_path, base="{type: planar, height: 0.75, front: -x}",
                           urdf=str(turned_panda_urdf(tmp_path)), name="rover")
    world = World.load(str(planar), str(bench(tmp_path, "  rover: {x: -1.2, y: -0.8}\n")))
    from taskmatrix.tasks.walk import Walk

    result = run(Walk(x=-1.2, y=-1.4, yaw=-1.5708), world, max_time=30.0)
    assert result.ok, result.reason
    hand = world.state.frames["hand.right"].translation
    assert hand[1] < -1.4 - 0.25 and abs(hand[0] + 1.2) < 0.01  # in front: toward -y


# -- hands without finger joints ---------------------------------------------------------------
def test_a_hand_without_fingers_passes_check(tmp_path: Path):
    profile = panda_profile(tmp_path, fingers=False)
    out = subprocess.run([sys.executable, "-m", "taskmatrix.cli", "check", str(profile)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "hands right" in out.stdout
    robot = Robot(load_profile(profile))
    assert robot.hands["right"].fingers.size == 0
    assert robot.postures["right_hand_open"] == {}


def test_a_hand_without_fingers_reaches_and_positions_but_cannot_grasp(tmp_path: Path):
    world = World.load(str(panda_profile(tmp_path, fingers=False)), str(bench(tmp_path)))
    from taskmatrix.tasks.grasp import Grasp
    from taskmatrix.tasks.position import Position
    from taskmatrix.tasks.reach import Reach
    from taskmatrix.tasks.release import Release

    result = run(Grasp(object="cube", hand="right"), world, max_time=5.0)
    assert not result.ok and "has no fingers" in result.reason
    result = run(Grasp(object="cube"), world, max_time=5.0)
    assert not result.ok and "no hand with fingers" in result.reason
    result = run(Reach(target="cube"), world, max_time=5.0)
    assert not result.ok and "no hand with fingers" in result.reason
    result = run(Reach(target="cube", hand="right"), world, max_time=5.0)
    assert not result.ok and "the right hand of panda has no fingers" in result.reason
    # a pose: the flange 10 cm lower and 5 cm to the left
    T = world.state.frames["hand.right"]
    goal = T.translation + np.array([0.0, 0.05, -0.10])
    rpy = [float(v) for v in T.rpy()]
    result = run(Reach(target={"xyz": goal.tolist(), "rpy": rpy}, hand="right"), world,
                 max_time=30.0)
    assert result.ok, result.reason
    np.testing.assert_allclose(world.state.frames["hand.right"].translation, goal, atol=0.02)
    # a tool fixed to the flange (held without fingers) is positioned, and let go of
    world.state.attachments["right"] = Attachment(
        "cube", "right", Pose.from_xyz_rpy([0.0, 0.0, 0.03], [0.0, 0.0, 0.0]))
    world.skills.kinematics.update(world.state)
    target = world.state.object_poses["cube"].translation + np.array([0.1, -0.05, 0.05])
    result = run(Position(object="cube", target={"xyz": target.tolist(), "tolerance": 0.02}),
                 world, max_time=30.0)
    assert result.ok, result.reason
    assert np.linalg.norm(world.state.object_poses["cube"].translation - target) < 0.025
    result = run(Release(hand="right", retreat=0.0), world, max_time=5.0)
    assert result.ok, result.reason
    assert not world.state.attachments


def test_a_head_fixates_with_hands_without_fingers(tmp_path: Path):
    # TALOS with its grippers' joints taken out of its hands: flanges that move nothing
    profile = yaml.safe_load(Path(load_robot("talos").profile.path).read_text())
    for hand in profile["hands"].values():
        del hand["fingers"]
    profile["name"] = "talos_flanges"
    path = tmp_path / "talos_flanges.yaml"
    path.write_text(yaml.safe_dump(profile))
    robot = Robot(load_profile(path))
    assert all(h.fingers.size == 0 for h in robot.hands.values())
    world = World(place(robot, load_scene(EXAMPLES / "scenes" / "living_room.yaml"))[0],
                  make_skills(robot))
    from taskmatrix.tasks.fixate import Fixate

    result = run(Fixate(target=[2.0, 0.8, 1.3], duration=1.0), world, max_time=5.0)
    assert result.ok, result.reason
    done = next(m for m in result.messages if m.kind == "task-complete")
    assert done.data["error_deg"] < 5.0


# -- a place to stand, found by the robot -----------------------------------------------------
def test_a_spot_in_collision_is_moved_to_the_nearest_free_one(tmp_path: Path):
    path = room(tmp_path, "  default: {x: 0.0, y: 0.0}\n  talos: {x: 0.3, y: -0.1}")
    robot = load_robot("talos")
    scene = load_scene(path)
    standing = stand(robot, scene)
    assert standing.moved and standing.obstacle == "table" and standing.depth > 0.005
    x, y = standing.spot.translation[:2]
    assert yaw_of(standing.spot.rotation) == pytest.approx(0.0)
    step_back = math.hypot(x - 0.3, y + 0.1)
    assert x < 0.3 and step_back <= 0.2
    assert standing.note() == (f"talos: placement (0.30, -0.10) in collision with 'table' "
                               f"({standing.depth * 1000:.0f} mm); standing at ({x:.2f}, "
                               f"{y:.2f}) instead")
    # the nearest: a ring nearer has no free point, and the collision skill agrees
    skills = make_skills(robot)
    state = place(robot, scene)[0]
    checker = skills.collision.checker(state)
    assert not [c for c in checker.report(state.q).contacts if c.kind == "scene"]
    nearer = state.q.copy()
    nearer[:2] = [x + STEP * (0.3 - x) / step_back, y + STEP * (-0.1 - y) / step_back]
    assert [c for c in checker.report(nearer).contacts if c.kind == "scene"]
    assert stand(robot, scene).to_dict() == standing.to_dict()  # deterministic


@pytest.mark.parametrize("scene_name", ["living_room", "kitchen"])
def test_the_bundled_scenes_stand_every_bundled_robot_in_free_floor(scene_name: str):
    from taskmatrix.robot.model import bundled_robots

    scene = load_scene(EXAMPLES / "scenes" / f"{scene_name}.yaml")
    for name in bundled_robots():
        standing = stand(load_robot(name), scene)
        assert not standing.moved, standing.note()


def test_the_run_says_where_the_robot_stands_instead(tmp_path: Path):
    path = room(tmp_path, "  default: {x: 0.3, y: -0.1, yaw: 0.0}")
    task = tmp_path / "look.yaml"
    task.write_text("task: fixate\nparams: {target: ball, duration: 0.2}\n")
    out = subprocess.run([sys.executable, "-m", "taskmatrix.cli", "run", str(task), "--robot",
                          "talos", "--scene", str(path), "--json"], capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    payload = json.loads(out.stdout)
    placement = payload["placement"]
    assert placement["moved"] and not placement["named"]
    assert placement["collision"]["with"] == "table"
    notes = [line for line in out.stderr.splitlines() if "instead" in line]
    assert notes == [placement["note"]]
    assert notes[0].startswith("talos: default placement (0.30, -0.10) in collision with "
                               "'table' (")


def test_no_free_spot_is_one_line_naming_the_placement(tmp_path: Path):
    path = tmp_path / "closet.yaml"
    path.write_text(textwrap.dedent("""\
        name: closet
        bounds: {min: [-0.3, -0.3], max: [0.3, 0.3]}
        placements:
          talos: {x: 0.0, y: 0.0}
        fixtures:
          - {name: crate, shape: {box: [0.6, 0.6, 0.5]}, pose: {xyz: [0.0, 0.0, 0.25]}}
        """))
    with pytest.raises(SceneError) as info:
        stand(load_robot("talos"), load_scene(path))
    message = str(info.value)
    assert message.startswith(f"{path}: placements.talos: talos at (0.00, 0.00) is in "
                              "collision with 'crate'")
    assert "give talos a placement in open floor" in message


# -- bad input ----------------------------------------------------------------------------------
@pytest.mark.parametrize("base, field, words", [
    ("{type: fixed, front: x}", "base.front", "'x' is not an axis of the root link"),
    ("{type: fixed, front: up}", "base.front", "one of +x, -x, +y, -y"),
    ("{type: fixed, height: -0.2}", "base.height", "-0.2 m: the height is the root link's"),
    ("{type: fixed, height: 40}", "base.height", "from 0 to 3"),
])
def test_bad_bases_are_one_line_naming_the_field(tmp_path: Path, base: str, field: str,
                                                 words: str):
    profile = panda_profile(tmp_path, base=base)
    with pytest.raises(RobotDescriptionError) as info:
        load_profile(profile)
    assert info.value.field == field and words in str(info.value)
    out = subprocess.run([sys.executable, "-m", "taskmatrix.cli", "check", str(profile)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and f"{profile}:" in lines[0] and field in lines[0], out.stderr


def test_a_height_for_a_planar_robot_is_named(tmp_path: Path):
    path = room(tmp_path, "  talos: {x: 0.0, y: 0.0, yaw: 0.0, z: 0.4}")
    with pytest.raises(SceneError) as info:
        stand(load_robot("talos"), load_scene(path))
    assert info.value.field == "placements.talos.z"
    assert "talos has a planar base and stands on the floor: remove z" in str(info.value)
