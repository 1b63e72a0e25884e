"""Scenes: loading the examples, shapes and bounding boxes, motions, and every input check."""

from __future__ import annotations

import itertools
import math
import struct
import textwrap
from pathlib import Path

import numpy as np
import pytest

from taskmatrix.errors import SceneError
from taskmatrix.world import (
    Box,
    Capsule,
    Cylinder,
    Mesh,
    Motion,
    Part,
    Pose,
    Scene,
    Sphere,
    aabb,
    interpolate_pose,
    load_scene,
)
from taskmatrix.world.pose import rotation_angle, rpy_to_matrix
from taskmatrix.world.scene import DEFAULT_FRICTION

SCENES = Path(__file__).resolve().parents[1] / "examples" / "scenes"
LIVING_ROOM = SCENES / "living_room.yaml"
KITCHEN = SCENES / "kitchen.yaml"
ROBOTS = ("talos", "romeo", "tiago", "g1")
TOLERANCE = 0.002  # metres: "resting on" and "touching"


@pytest.fixture(scope="module")
def living_room() -> Scene:
    return load_scene(LIVING_ROOM)


@pytest.fixture(scope="module")
def kitchen() -> Scene:
    return load_scene(KITCHEN)


# -- the example scenes ---------------------------------------------------------------------


def test_living_room_contents(living_room: Scene) -> None:
    s = living_room
    assert s.name == "living_room"
    assert s.source == LIVING_ROOM
    assert len(s.fixtures) == 7
    assert len(s.objects) == 16
    assert [o.name for o in s.fixtures][:4] == ["wall_north", "wall_south", "wall_east",
                                                "wall_west"]
    assert {o.name for o in s.objects.values() if o.name.startswith("debris")} == {
        "debris_1", "debris_2", "debris_3", "debris_4"}
    np.testing.assert_allclose(s.bounds.min, [-3.0, -2.5])
    np.testing.assert_allclose(s.bounds.max, [3.0, 2.5])
    table = s.object("table")
    assert table.kind == "fixture" and table.fixed and not table.graspable
    assert len(table.parts) == 5
    assert table.aabb()[1][2] == pytest.approx(0.75)
    assert table.color == pytest.approx((0x8B / 255, 0x5A / 255, 0x2B / 255, 1.0))
    broom = s.object("broom")
    assert broom.graspable and not broom.fixed
    assert broom.graspable_parts == ("handle",)
    assert isinstance(broom.part("handle").shape, Cylinder)
    assert 0.012 <= broom.part("handle").shape.radius <= 0.015
    assert 0.03 < broom.pose.rpy()[1] < 0.15  # tilted a few degrees
    handle_height = (broom.pose @ broom.frame("handle")).translation[2]
    assert 0.8 < handle_height < 1.1
    vacuum = s.object("vacuum")
    assert {p.name for p in vacuum.parts} >= {"body", "stick", "handle", "nozzle"}
    assert set(vacuum.frames) == {"handle", "nozzle"}
    assert vacuum.part("handle").shape.radius == pytest.approx(0.015)
    assert vacuum.suction is not None and vacuum.suction.frame == "nozzle"
    assert vacuum.suction.takes == "debris"
    for cup in (s.object("cup_1"), s.object("cup_2")):
        assert cup.graspable and cup.aabb()[0][2] == pytest.approx(0.75)
    for debris in (s.object(f"debris_{i}") for i in range(1, 5)):
        assert not debris.graspable and not debris.fixed and debris.tags == ("debris",)
        size = debris.aabb()[1] - debris.aabb()[0]
        assert np.all(size <= 0.04)
    shelf = s.object("shelf")
    assert 0.8 <= (shelf.pose @ shelf.frame("board_middle")).translation[2] <= 1.0
    assert {f"slot_{i}" for i in range(1, 4)} <= set(shelf.frames)
    visitor = s.agent("visitor")
    assert visitor.model == "human" and visitor.motion is not None and visitor.motion.loop
    assert visitor.frame("head").translation[2] == pytest.approx(1.6)


def test_ball_on_the_table(living_room: Scene) -> None:
    ball = living_room.object("ball")
    assert isinstance(ball.parts[0].shape, Sphere)
    assert ball.parts[0].shape.radius == pytest.approx(0.033)
    assert ball.graspable and ball.graspable_parts == ("part0",)
    assert ball.mass == pytest.approx(0.058)
    low, high = ball.aabb()
    np.testing.assert_allclose(low, [0.417, -0.183, 0.75], atol=1e-9)
    np.testing.assert_allclose(high, [0.483, -0.117, 0.816], atol=1e-9)
    table_low, table_high = living_room.object("table").aabb()
    assert low[2] == pytest.approx(table_high[2])
    assert table_low[0] <= low[0] and high[0] <= table_high[0]


def test_kitchen_contents(kitchen: Scene) -> None:
    assert kitchen.name == "kitchen"
    names = set(kitchen.objects)
    assert {"counter", "upper_cupboards", "lower_cupboards", "plate", "bottle"} <= names
    cups = [o for o in kitchen.objects.values() if o.name.startswith("cup")]
    assert len(cups) == 3
    for cup in cups:
        shape = cup.parts[0].shape
        assert isinstance(shape, Cylinder) and cup.graspable
        assert shape.radius == pytest.approx(0.04) and shape.length == pytest.approx(0.10)
    assert kitchen.object("counter").aabb()[1][2] == pytest.approx(0.90)
    plate = kitchen.object("plate").parts[0].shape
    assert isinstance(plate, Cylinder) and plate.radius == pytest.approx(0.12)
    bottle = kitchen.object("bottle")
    assert [p.name for p in bottle.parts] == ["body", "neck"]
    assert bottle.graspable_parts == ("body",)
    # a frame given relative to a part is stored in the object's frame
    np.testing.assert_allclose(bottle.frame("grip").translation, [0.0, 0.0, 0.14])
    assert bottle.color[3] == pytest.approx(0.8)
    assert kitchen.agents == {}


def test_placements_fall_back_to_default(tmp_path: Path, living_room: Scene) -> None:
    default = living_room.placement_for("default")
    assert living_room.placement_for("atlas") is default
    assert living_room.placement_for("talos") is default
    assert default.translation == pytest.approx([0.0, 0.0, 0.0])
    tiago = living_room.placement_for("tiago")
    assert tiago.translation[0] == pytest.approx(-0.07)
    path = write(tmp_path, """
        name: tiny
        placements:
          talos: {x: 1.0, y: 2.0, yaw: 1.5}
    """)
    scene = load_scene(path)
    assert scene.placement_for("romeo").translation == pytest.approx([0, 0, 0])
    talos = scene.placement_for("talos")
    assert talos.translation == pytest.approx([1.0, 2.0, 0.0])
    assert talos.rpy()[2] == pytest.approx(1.5)


@pytest.mark.parametrize("path", [LIVING_ROOM, KITCHEN], ids=["living_room", "kitchen"])
def test_placements_are_in_open_floor_facing_the_work(path: Path) -> None:
    # the robots stand at the default spot; only TIAGo has its own, in the living room (why:
    # the scene's comment). Where a spot is in collision the robot finds a free one
    # (tests/test_bases.py); these are in open floor for every bundled robot.
    scene = load_scene(path)
    assert set(scene.placements) == ({"default", "tiago"} if scene.name == "living_room"
                                     else {"default"})
    target = scene.object("ball" if scene.name == "living_room" else "cup_1")
    for robot in ("default", *ROBOTS):
        spot = scene.placement_for(robot)
        centre = spot.translation[:2]
        clearance = 0.35
        assert scene.bounds.contains(centre, margin=clearance)
        for obj in scene.objects.values():
            for part in obj.parts:
                low, high = part.world_aabb(obj.pose)
                nearest = np.clip(centre, low[:2], high[:2])
                gap = float(np.linalg.norm(centre - nearest))
                assert gap >= clearance - 1e-9, f"{robot} is {gap:.3f} m from {obj.name}"
        ahead = spot.inverse().apply(target.pose.translation)
        assert ahead[0] > 0 and abs(ahead[1]) < ahead[0]  # in front, within 45 degrees
        assert math.hypot(ahead[0], ahead[1]) < (0.6 if robot == "tiago" else 0.52)


def _resting_support(scene: Scene, name: str) -> str | None:
    obj = scene.object(name)
    low, high = obj.aabb()
    if abs(low[2] - scene.floor_height) <= TOLERANCE:
        return "floor"
    for other in scene.objects.values():
        if other.name == name:
            continue
        for part in other.parts:
            p_low, p_high = part.world_aabb(other.pose)
            overlap_xy = np.minimum(high[:2], p_high[:2]) - np.maximum(low[:2], p_low[:2])
            if abs(p_high[2] - low[2]) <= TOLERANCE and np.all(overlap_xy > 0):
                return f"{other.name}.{part.name}"
    return None


@pytest.mark.parametrize("path", [LIVING_ROOM, KITCHEN], ids=["living_room", "kitchen"])
def test_movable_objects_rest_on_something(path: Path) -> None:
    scene = load_scene(path)
    assert scene.movable_objects
    for obj in scene.movable_objects:
        assert _resting_support(scene, obj.name) is not None, f"{obj.name} floats"
    if scene.name == "living_room":
        assert _resting_support(scene, "ball") == "table.top"
        for i in range(1, 5):
            assert _resting_support(scene, f"debris_{i}") == "floor"
    else:
        assert _resting_support(scene, "cup_1") == "counter.part0"


@pytest.mark.parametrize("path", [LIVING_ROOM, KITCHEN], ids=["living_room", "kitchen"])
def test_nothing_interpenetrates(path: Path) -> None:
    scene = load_scene(path)
    boxes = [
        (obj.name, part.name, *part.world_aabb(obj.pose))
        for obj in scene.objects.values()
        for part in obj.parts
    ]
    for (a, pa, a_low, a_high), (b, pb, b_low, b_high) in itertools.combinations(boxes, 2):
        if a == b or (a.startswith("wall") and b.startswith("wall")):
            continue  # parts of one compound, and walls meeting at corners
        depth = np.minimum(a_high, b_high) - np.maximum(a_low, b_low)
        assert not np.all(depth > TOLERANCE), f"{a}.{pa} overlaps {b}.{pb} by {depth}"
    for obj in scene.objects.values():
        assert obj.aabb()[0][2] >= scene.floor_height - TOLERANCE, f"{obj.name} under floor"


def test_unknown_object_names_the_known_ones(living_room: Scene) -> None:
    with pytest.raises(SceneError, match=r"no object 'bal' in scene 'living_room'") as info:
        living_room.object("bal")
    assert "did you mean 'ball'" in str(info.value) and "known: wall_north" in str(info.value)
    with pytest.raises(SceneError, match="no agent 'robot'"):
        living_room.agent("robot")
    with pytest.raises(SceneError, match="no frame 'tip' on object 'broom'; known: handle"):
        living_room.object("broom").frame("tip")
    with pytest.raises(SceneError, match="no part 'x'"):
        living_room.object("broom").part("x")


# -- shapes and bounding boxes --------------------------------------------------------------


def test_local_aabbs() -> None:
    low, high = Box([0.2, 0.4, 0.6]).local_aabb()
    np.testing.assert_allclose(low, [-0.1, -0.2, -0.3])
    np.testing.assert_allclose(high, [0.1, 0.2, 0.3])
    np.testing.assert_allclose(Cylinder(0.1, 1.0).local_aabb()[1], [0.1, 0.1, 0.5])
    np.testing.assert_allclose(Capsule(0.1, 1.0).local_aabb()[1], [0.1, 0.1, 0.6])
    np.testing.assert_allclose(Sphere(0.3).local_aabb()[0], [-0.3, -0.3, -0.3])
    with pytest.raises(SceneError, match="positive"):
        Box([0.1, 0.0, 0.1])
    with pytest.raises(SceneError, match="positive"):
        Sphere(-1.0)


def test_aabb_of_a_rotated_compound() -> None:
    lying = Pose.from_xyz_rpy([0.0, 0.0, 0.0], [0.0, math.pi / 2, 0.0])  # z axis along x
    parts = [
        Part(Cylinder(0.1, 1.0), lying, "rod"),
        Part(Sphere(0.2), Pose.from_xyz_rpy([0.0, 0.0, 1.0]), "knob"),
    ]
    low, high = aabb(parts, Pose.from_xyz_rpy([1.0, 2.0, 3.0]))
    np.testing.assert_allclose(low, [0.5, 1.8, 2.9], atol=1e-12)
    np.testing.assert_allclose(high, [1.5, 2.2, 4.2], atol=1e-12)
    # a box turned 45 degrees about z spans its diagonal
    turned = Pose.from_xyz_rpy([0, 0, 0], [0, 0, math.pi / 4])
    low, high = aabb([Part(Box([1.0, 1.0, 1.0]))], turned)
    np.testing.assert_allclose(high, [math.sqrt(0.5), math.sqrt(0.5), 0.5])
    # a tilted capsule: the hemispheres add the radius along every axis
    tilted = Pose.from_xyz_rpy([0, 0, 0], [0.3, 0, 0])
    low, high = aabb([Part(Capsule(0.05, 0.4))], tilted)
    assert high[2] == pytest.approx(0.2 * math.cos(0.3) + 0.05)
    with pytest.raises(ValueError):
        aabb([], Pose())


def _binary_stl(path: Path, triangles: np.ndarray) -> None:
    data = b"solid binary-but-says-solid".ljust(80, b" ") + struct.pack("<I", len(triangles))
    for triangle in triangles:
        data += struct.pack("<12fH", 0.0, 0.0, 1.0, *triangle.reshape(9), 0)
    path.write_bytes(data)


TETRA = np.array([[[0, 0, 0], [1, 0, 0], [0, 2, 0]], [[0, 0, 0], [1, 0, 0], [0, 0, 3]]],
                 dtype=float)


def test_mesh_files(tmp_path: Path) -> None:
    _binary_stl(tmp_path / "a.stl", TETRA)
    mesh = Mesh.load(tmp_path / "a.stl", scale=[2.0, 1.0, 0.5])
    np.testing.assert_allclose(mesh.center, [1.0, 1.0, 0.75])
    np.testing.assert_allclose(mesh.half_extents, [1.0, 1.0, 0.75])
    np.testing.assert_allclose(mesh.local_aabb()[1], [2.0, 2.0, 1.5])
    assert Path(mesh.path).is_absolute()
    ascii_stl = "solid t\n facet normal 0 0 1\n  outer loop\n" + "".join(
        f"   vertex {x} {y} {z}\n" for x, y, z in TETRA.reshape(-1, 3)
    ) + "  endloop\n endfacet\nendsolid t\n"
    (tmp_path / "b.STL").write_text(ascii_stl)
    np.testing.assert_allclose(Mesh.load(tmp_path / "b.STL").half_extents, [0.5, 1.0, 1.5])
    (tmp_path / "c.obj").write_text("# cube corner\nv -1 -1 -1\nv 1 2 3\nvn 0 0 1\nf 1 2 1\n")
    np.testing.assert_allclose(Mesh.load(tmp_path / "c.obj").center, [0.0, 0.5, 1.0])
    (tmp_path / "d.dae").write_text("<COLLADA/>")
    with pytest.raises(SceneError, match=r"unsupported mesh format '\.dae'; supported: \.stl"):
        Mesh.load(tmp_path / "d.dae")
    (tmp_path / "e.obj").write_text("# nothing\n")
    with pytest.raises(SceneError, match="no vertices"):
        Mesh.load(tmp_path / "e.obj")


def test_mesh_in_a_scene(tmp_path: Path) -> None:
    (tmp_path / "meshes").mkdir()
    _binary_stl(tmp_path / "meshes" / "part.stl", TETRA)
    path = write(tmp_path, """
        name: meshes
        objects:
          - name: bracket
            shape: {mesh: {path: meshes/part.stl, scale: 0.1}}
            pose: {xyz: [0, 0, 0]}
    """)
    shape = load_scene(path).object("bracket").parts[0].shape
    assert isinstance(shape, Mesh)
    assert shape.path == str((tmp_path / "meshes" / "part.stl").resolve())
    np.testing.assert_allclose(shape.half_extents, [0.05, 0.1, 0.15])


# -- motions --------------------------------------------------------------------------------


def test_motion_pose_at() -> None:
    a = Pose.from_xyz_rpy([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    b = Pose.from_xyz_rpy([1.0, 0.0, 0.0], [0.0, 0.0, 1.0])
    c = Pose.from_xyz_rpy([1.0, 2.0, 0.0], [0.0, 0.0, 1.0])
    motion = Motion(((1.0, a), (2.0, b), (4.0, c)))
    assert motion.pose_at(0.0) is a and motion.pose_at(1.0) is a  # before and at the first
    assert motion.pose_at(2.0).distance_to(b) == pytest.approx((0.0, 0.0), abs=1e-12)
    half = motion.pose_at(1.5)
    np.testing.assert_allclose(half.translation, [0.5, 0.0, 0.0])
    assert half.rpy()[2] == pytest.approx(0.5)
    np.testing.assert_allclose(motion.pose_at(3.0).translation, [1.0, 1.0, 0.0])
    assert motion.pose_at(4.0) is c and motion.pose_at(100.0) is c  # after the last


def test_motion_loops() -> None:
    a = Pose.from_xyz_rpy([0.0, 0.0, 0.0])
    b = Pose.from_xyz_rpy([2.0, 0.0, 0.0])
    motion = Motion(((0.0, a), (2.0, b)), loop=True)
    np.testing.assert_allclose(motion.pose_at(0.5).translation, [0.5, 0, 0])
    np.testing.assert_allclose(motion.pose_at(2.5).translation, [0.5, 0, 0])
    np.testing.assert_allclose(motion.pose_at(7.0).translation, [1.0, 0, 0])
    assert motion.pose_at(-1.0) is a
    still = Motion(((3.0, b),), loop=True)
    assert still.pose_at(10.0) is b


def test_rotation_interpolation_follows_the_geodesic() -> None:
    start = Pose(rpy_to_matrix([0.3, -0.4, 1.0]))
    end = Pose(rpy_to_matrix([-1.2, 0.5, 2.8]))
    total = rotation_angle(start.rotation.T @ end.rotation)
    for s in (0.0, 0.25, 0.5, 0.9, 1.0):
        mid = interpolate_pose(start, end, s).rotation
        assert rotation_angle(start.rotation.T @ mid) == pytest.approx(s * total, abs=1e-9)
        assert rotation_angle(mid.T @ end.rotation) == pytest.approx((1 - s) * total, abs=1e-9)
    half_turn = Pose(rpy_to_matrix([0.0, 0.0, math.pi]))
    mid = interpolate_pose(Pose(), half_turn, 0.5).rotation
    assert rotation_angle(mid) == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(np.abs(mid @ [1.0, 0.0, 0.0]), [0.0, 1.0, 0.0], atol=1e-9)


def test_motion_from_a_file(tmp_path: Path) -> None:
    path = write(tmp_path, """
        name: rolling
        objects:
          - name: ball
            shape: {sphere: 0.033}
            pose: {xyz: [0, 0, 0.033], rpy: [0, 0, 0.5]}
            motion:
              loop: false
              waypoints:
                - {t: 0, xyz: [0, 0, 0.033]}
                - {t: 2, xyz: [1, 0, 0.033], rpy: [0, 0, 1.5]}
    """)
    ball = load_scene(path).object("ball")
    assert ball.motion is not None and not ball.motion.loop
    assert ball.pose_at(0.0).rpy()[2] == pytest.approx(0.5)  # rpy carried from the pose
    assert ball.pose_at(1.0).translation == pytest.approx([0.5, 0.0, 0.033])
    assert ball.pose_at(1.0).rpy()[2] == pytest.approx(1.0)
    assert ball.pose_at(5.0).translation == pytest.approx([1.0, 0.0, 0.033])


# -- bad input: every error names the file, the line and the field ---------------------------

VALID_OBJECT = """
name: test
objects:
  - name: cube
    shape: {box: [0.1, 0.1, 0.1]}
    pose: {xyz: [0, 0, 0.05]}
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "scene.yaml"
    path.write_text(textwrap.dedent(text).lstrip("\n"))
    return path


def line_of(path: Path, marker: str, nth: int = 1) -> int:
    lines = [i for i, text in enumerate(path.read_text().splitlines(), 1) if marker in text]
    return lines[nth - 1]


def expect_error(path: Path, field: str | None, line: int | None, *words: str) -> SceneError:
    with pytest.raises(SceneError) as info:
        load_scene(path)
    error = info.value
    message = str(error)
    assert error.file == str(path)
    assert message.startswith(str(path))
    assert error.line == line, message
    if line is not None:
        assert f"{path}:{line}" in message
    if field is not None:
        assert error.field == field, message
        assert field in message
    for word in words:
        assert word in message, message
    return error


def test_not_yaml(tmp_path: Path) -> None:
    path = write(tmp_path, "name: test\nobjects: [unclosed\n  - x: {\n")
    expect_error(path, None, 3, "not valid YAML")


def test_empty_file(tmp_path: Path) -> None:
    path = write(tmp_path, "# only a comment\n")
    expect_error(path, None, None, "empty")
    with pytest.raises(SceneError, match="no such file"):
        load_scene(tmp_path / "missing.yaml")


def test_unknown_top_level_field(tmp_path: Path) -> None:
    path = write(tmp_path, VALID_OBJECT + "fixturess: []\n")
    expect_error(path, "fixturess", line_of(path, "fixturess"), "unknown field 'fixturess'",
                 "did you mean 'fixtures'?")


def test_unknown_object_field(tmp_path: Path) -> None:
    path = write(tmp_path, VALID_OBJECT + "    colour: '#ffffff'\n")
    expect_error(path, "objects[0].colour", line_of(path, "colour"),
                 "did you mean 'color'?")


def test_unknown_shape_type(tmp_path: Path) -> None:
    path = write(tmp_path, VALID_OBJECT.replace("box: [0.1, 0.1, 0.1]", "cone: [0.1, 0.2]"))
    expect_error(path, "objects[0].shape.cone", line_of(path, "cone"),
                 "unknown shape type 'cone'", "box, cylinder, sphere, capsule, mesh")
    path = write(tmp_path, """
        name: test
        objects:
          - name: thing
            parts:
              - {name: a, sphere: 0.1}
              - {name: b, cube: [0.1, 0.1, 0.1]}
            pose: {xyz: [0, 0, 0]}
    """)
    expect_error(path, "objects[0].parts[1].cube", line_of(path, "cube"),
                 "unknown shape type 'cube'", "known shapes: box")


def test_two_shapes_in_one_part(tmp_path: Path) -> None:
    path = write(tmp_path, VALID_OBJECT.replace("{box: [0.1, 0.1, 0.1]}",
                                                "{box: [0.1, 0.1, 0.1], sphere: 0.1}"))
    expect_error(path, "objects[0].shape.sphere", line_of(path, "sphere"), "one shape")


@pytest.mark.parametrize(
    ("shape", "field", "word"),
    [
        ("{box: [0.1, 0.0, 0.1]}", "objects[0].shape.box[1]", "positive"),
        ("{box: [0.1, 0.1]}", "objects[0].shape.box", "3 numbers"),
        ("{sphere: -0.2}", "objects[0].shape.sphere", "positive"),
        ("{sphere: {radius: 0}}", "objects[0].shape.sphere.radius", "positive"),
        ("{cylinder: {radius: 0, length: 1}}", "objects[0].shape.cylinder.radius", "positive"),
        ("{cylinder: {radius: 0.1, length: -1}}", "objects[0].shape.cylinder.length",
         "positive"),
        ("{capsule: {radius: 0.1}}", "objects[0].shape.capsule", "'length'"),
        ("{capsule: {radius: 0.1, lenght: 2}}", "objects[0].shape.capsule.lenght",
         "did you mean 'length'"),
    ],
)
def test_bad_sizes(tmp_path: Path, shape: str, field: str, word: str) -> None:
    path = write(tmp_path, VALID_OBJECT.replace("{box: [0.1, 0.1, 0.1]}", shape))
    expect_error(path, field, line_of(path, "shape:"), word)


def test_bad_mass(tmp_path: Path) -> None:
    for mass in ("0", "-1.5"):
        path = write(tmp_path, VALID_OBJECT + f"    mass: {mass}\n")
        expect_error(path, "objects[0].mass", line_of(path, "mass"), "must be positive")


def test_friction(tmp_path: Path, living_room: Scene) -> None:
    # the field is optional: the default where the file gives none, the value where it does
    assert {o.friction for o in living_room.objects.values()} == {DEFAULT_FRICTION}
    path = write(tmp_path, VALID_OBJECT + "    friction: 0.35\n")
    assert load_scene(path).object("cube").friction == 0.35


def test_bad_friction(tmp_path: Path) -> None:
    for friction, word in (("0", "must be positive"), ("-0.2", "must be positive"),
                           ("7", "at most 5"), ("rough", "number")):
        path = write(tmp_path, VALID_OBJECT + f"    friction: {friction}\n")
        expect_error(path, "objects[0].friction", line_of(path, "friction"), word)


def test_bad_mesh(tmp_path: Path) -> None:
    (tmp_path / "model.dae").write_text("<COLLADA/>")
    for mesh, words in (("model.dae", ("unsupported mesh format", ".stl, .obj")),
                        ("nowhere.stl", ("no such mesh file", "nowhere.stl"))):
        path = write(tmp_path, VALID_OBJECT.replace("{box: [0.1, 0.1, 0.1]}",
                                                    f"{{mesh: {{path: {mesh}}}}}"))
        expect_error(path, "objects[0].shape.mesh.path", line_of(path, "mesh"), *words)


@pytest.mark.parametrize(
    ("remove", "field", "word"),
    [
        ("  - name: cube\n", "objects[0]", "missing required field 'name'"),
        ("    shape: {box: [0.1, 0.1, 0.1]}\n", "objects[0]", "'shape' (or 'parts')"),
        ("    pose: {xyz: [0, 0, 0.05]}\n", "objects[0]", "missing required field 'pose'"),
    ],
)
def test_missing_required_fields(tmp_path: Path, remove: str, field: str, word: str) -> None:
    text = VALID_OBJECT.replace(remove, "")
    if remove.startswith("  - name"):
        text = text.replace("    shape:", "  - shape:")
    path = write(tmp_path, text)
    expect_error(path, field, line_of(path, "  - "), word)


def test_missing_scene_name_and_pose_xyz(tmp_path: Path) -> None:
    path = write(tmp_path, VALID_OBJECT.replace("name: test\n", ""))
    expect_error(path, None, 1, "missing required field 'name'")
    path = write(tmp_path, VALID_OBJECT.replace("{xyz: [0, 0, 0.05]}", "{rpy: [0, 0, 0]}"))
    expect_error(path, "objects[0].pose", line_of(path, "pose"), "'xyz'")


def test_shape_and_parts_together(tmp_path: Path) -> None:
    path = write(tmp_path, VALID_OBJECT + "    parts: [{sphere: 0.1}]\n")
    expect_error(path, "objects[0].parts", line_of(path, "parts"), "not both")


def test_degrees_are_refused(tmp_path: Path) -> None:
    path = write(tmp_path, VALID_OBJECT.replace("{xyz: [0, 0, 0.05]}",
                                                "{xyz: [0, 0, 0.05], rpy: [0, 0, 90]}"))
    expect_error(path, "objects[0].pose.rpy[2]", line_of(path, "rpy"), "radians")


def test_duplicate_names(tmp_path: Path) -> None:
    path = write(tmp_path, """
        name: test
        fixtures:
          - name: table
            shape: {box: [1, 1, 0.04]}
            pose: {xyz: [1, 0, 0.73]}
        objects:
          - name: table
            shape: {sphere: 0.03}
            pose: {xyz: [1, 0, 0.78]}
    """)
    first, second = line_of(path, "name: table"), line_of(path, "name: table", 2)
    expect_error(path, "objects[0].name", second, "duplicate name 'table'",
                 f"fixture at line {first}")
    path = write(tmp_path, VALID_OBJECT + """
agents:
  - name: cube
    model: human
    pose: {xyz: [2, 0, 0]}
""")
    expect_error(path, "agents[0].name", line_of(path, "name: cube", 2),
                 "duplicate name 'cube'", f"object at line {line_of(path, 'name: cube')}")
    path = write(tmp_path, """
        name: test
        objects:
          - name: thing
            parts:
              - {name: a, sphere: 0.1}
              - {name: a, sphere: 0.2}
            pose: {xyz: [0, 0, 0]}
    """)
    expect_error(path, "objects[0].parts[1].name", line_of(path, "sphere: 0.2"),
                 "duplicate part name 'a'")


BROOM = """
name: test
objects:
  - name: broom
    parts:
      - {name: handle, cylinder: {radius: 0.012, length: 1.2}, pose: {xyz: [0, 0, 0.6]}}
      - {name: head, box: [0.3, 0.06, 0.08], pose: {xyz: [0, 0, 0.04]}}
    pose: {xyz: [0, 0, 0]}
    graspable: true
"""


def test_graspable_parts(tmp_path: Path) -> None:
    path = write(tmp_path, BROOM)
    assert load_scene(path).object("broom").graspable_parts == ("handle", "head")
    path = write(tmp_path, BROOM + "    graspable_parts: [1]\n")
    assert load_scene(path).object("broom").graspable_parts == ("head",)
    path = write(tmp_path, BROOM + "    graspable_parts: [handel]\n")
    expect_error(path, "objects[0].graspable_parts[0]", line_of(path, "graspable_parts"),
                 "no part 'handel'", "did you mean 'handle'?", "known parts: handle, head")
    path = write(tmp_path, BROOM + "    graspable_parts: [2]\n")
    expect_error(path, "objects[0].graspable_parts[0]", line_of(path, "graspable_parts"),
                 "no part 2")
    path = write(tmp_path, BROOM.replace("graspable: true", "graspable: false")
                 + "    graspable_parts: [handle]\n")
    expect_error(path, "objects[0].graspable_parts", line_of(path, "graspable_parts"),
                 "not graspable")


def test_frames(tmp_path: Path) -> None:
    path = write(tmp_path, BROOM + "    frames: {grip: {part: handle, xyz: [0, 0, 0.3]}}\n")
    np.testing.assert_allclose(load_scene(path).object("broom").frame("grip").translation,
                               [0, 0, 0.9])
    path = write(tmp_path, BROOM + "    frames: {grip: {part: stick, xyz: [0, 0, 0.3]}}\n")
    expect_error(path, "objects[0].frames.grip.part", line_of(path, "frames"),
                 "no part 'stick'", "frame 'grip'", "known parts: handle, head")
    path = write(tmp_path, BROOM + "    frames: {grip: {xyz: [0, 0, 0.3], rpy: [0, 0]}}\n")
    expect_error(path, "objects[0].frames.grip.rpy", line_of(path, "frames"), "3 angles")


def test_waypoint_times_must_increase(tmp_path: Path) -> None:
    path = write(tmp_path, VALID_OBJECT + """\
    motion:
      waypoints:
        - {t: 0, xyz: [0, 0, 0.05]}
        - {t: 2, xyz: [1, 0, 0.05]}
        - {t: 2, xyz: [2, 0, 0.05]}
""")
    expect_error(path, "objects[0].motion.waypoints[2].t", line_of(path, "t: 2", 2),
                 "strictly increase")
    path = write(tmp_path, VALID_OBJECT + "    motion: {waypoints: []}\n")
    expect_error(path, "objects[0].motion.waypoints", line_of(path, "motion"),
                 "at least one waypoint")
    path = write(tmp_path, VALID_OBJECT + "    motion: {waypoints: [{xyz: [0, 0, 0]}]}\n")
    expect_error(path, "objects[0].motion.waypoints[0]", line_of(path, "motion"),
                 "missing required field 't'")
    with pytest.raises(SceneError, match="strictly increase"):
        Motion(((1.0, Pose()), (0.5, Pose())))


@pytest.mark.parametrize(
    ("color", "field", "word"),
    [
        ("[1.0, 2.0, 0.0]", "objects[0].color[1]", "in [0, 1], got 2.0"),
        ("[0.5, 0.5, 0.5, -0.1]", "objects[0].color[3]", "in [0, 1]"),
        ("[0.5, 0.5]", "objects[0].color", "[r, g, b]"),
        ("'#12345'", "objects[0].color", "'#rrggbb'"),
        ("'#gg0000'", "objects[0].color", "'#rrggbb'"),
    ],
)
def test_bad_colors(tmp_path: Path, color: str, field: str, word: str) -> None:
    path = write(tmp_path, VALID_OBJECT + f"    color: {color}\n")
    expect_error(path, field, line_of(path, "color"), word)


def test_good_colors(tmp_path: Path) -> None:
    for text, rgba in (("[0.1, 0.2, 0.3]", (0.1, 0.2, 0.3, 1.0)),
                       ("[0, 1, 0, 0.5]", (0.0, 1.0, 0.0, 0.5)),
                       ("'#ff8000'", (1.0, 128 / 255, 0.0, 1.0))):
        path = write(tmp_path, VALID_OBJECT + f"    color: {text}\n")
        assert load_scene(path).object("cube").color == pytest.approx(rgba)


AGENT = """
name: test
agents:
  - name: visitor
    model: human
    pose: {xyz: [2, 1, 0], rpy: [0, 0, 3.14]}
"""


def test_agents(tmp_path: Path) -> None:
    path = write(tmp_path, AGENT + "    joints: {neck: 0.2}\n")
    visitor = load_scene(path).agent("visitor")
    assert visitor.model == "human" and visitor.joints == {"neck": 0.2}
    assert visitor.pose_at(3.0) is visitor.pose
    path = write(tmp_path, AGENT.replace("model: human", "model: robodog"))
    assert load_scene(path).agent("visitor").model == "robodog"  # the robot layer checks it
    path = write(tmp_path, AGENT.replace("model: human", "model: ''"))
    expect_error(path, "agents[0].model", line_of(path, "model"), "non-empty string")
    path = write(tmp_path, AGENT.replace("    model: human\n", ""))
    expect_error(path, "agents[0]", line_of(path, "  - name"), "missing required field 'model'")
    path = write(tmp_path, AGENT + "    speed: 1.0\n")
    expect_error(path, "agents[0].speed", line_of(path, "speed"), "unknown field 'speed'")


def test_placement_needs_x_and_y(tmp_path: Path) -> None:
    for entry, missing in (("{y: 0.0, yaw: 0.0}", "x"), ("{x: 0.0}", "y")):
        path = write(tmp_path, f"name: test\nplacements:\n  talos: {entry}\n")
        expect_error(path, "placements.talos", 3, f"missing required field '{missing}'")
    path = write(tmp_path, "name: test\nplacements:\n  talos: {x: 0, y: 0, height: 1}\n")
    expect_error(path, "placements.talos.height", 3, "unknown field 'height'")


def test_a_placement_gives_a_mounting_height(tmp_path: Path) -> None:
    path = write(tmp_path, """
        name: test
        bounds: {min: [-1, -1], max: [2, 1]}
        placements:
          default: {x: 0, y: 0}
          panda: {x: 1.0, y: 0.5, yaw: 3.14, z: 0.75}
    """)
    scene = load_scene(path)
    assert scene.height_for("panda") == pytest.approx(0.75)
    assert scene.height_for("talos") is None  # the default gives none
    assert scene.placement_for("panda").translation == pytest.approx([1.0, 0.5, 0.0])
    for z, why in (("-0.2", "-0.2 m"), ("12", "12.0 m")):
        path = write(tmp_path, f"name: test\nplacements:\n  panda: {{x: 0, y: 0, z: {z}}}\n")
        expect_error(path, "placements.panda.z", 3, why, "mounting height", "from 0 to 3")
    # a placement off the floor is the scene check's (tests/test_scene_check.py)


def test_bad_bounds(tmp_path: Path) -> None:
    path = write(tmp_path, "name: test\nbounds: {min: [0, 0], max: [1, -1]}\n")
    expect_error(path, "bounds.max", 2, "must exceed min")
    path = write(tmp_path, "name: test\nbounds: {min: [0, 0]}\n")
    expect_error(path, "bounds", 2, "missing required field 'max'")


def test_fixed_and_graspable(tmp_path: Path) -> None:
    path = write(tmp_path, VALID_OBJECT + "    fixed: true\n    graspable: true\n")
    expect_error(path, "objects[0].graspable", line_of(path, "graspable"),
                 "both fixed and graspable")
    fixture = VALID_OBJECT.replace("objects:", "fixtures:") + "    graspable: true\n"
    path = write(tmp_path, fixture)
    expect_error(path, "fixtures[0].graspable", line_of(path, "graspable"),
                 "both fixed and graspable", "fixed: false")
    path = write(tmp_path, fixture + "    fixed: false\n")
    cube = load_scene(path).object("cube")
    assert cube.kind == "fixture" and cube.graspable and not cube.fixed


def test_fixed_objects_do_not_move(tmp_path: Path) -> None:
    path = write(tmp_path, VALID_OBJECT.replace("objects:", "fixtures:")
                 + "    motion: {waypoints: [{t: 0}]}\n")
    expect_error(path, "fixtures[0].motion", line_of(path, "motion"), "fixed")


def test_defaults(tmp_path: Path) -> None:
    scene = load_scene(write(tmp_path, VALID_OBJECT))
    cube = scene.object("cube")
    assert cube.kind == "object" and not cube.fixed and not cube.graspable
    assert cube.graspable_parts == () and cube.frames == {} and cube.motion is None
    assert cube.mass == pytest.approx(1.0) and cube.color == (0.7, 0.7, 0.7, 1.0)
    assert not cube.floating and cube.overlaps == ()
    assert cube.location is not None and cube.location.field == "objects[0].pose"
    assert scene.floor_height == 0.0
    np.testing.assert_allclose(scene.bounds.min, [-0.05, -0.05])  # from the objects
    assert not scene.bounds_given and scene.placement_locations == {}
    assert scene.placement_for("talos").translation == pytest.approx([0, 0, 0])


def test_tags_suction_and_agent_frames(tmp_path: Path) -> None:
    path = write(tmp_path, VALID_OBJECT + """\
    tags: [debris, small]
  - name: tool
    shape: {box: [0.1, 0.1, 0.1]}
    pose: {xyz: [1, 0, 0.05]}
    frames: {mouth: {xyz: [0, 0, -0.05]}}
    suction: {frame: mouth, radius: 0.05, takes: debris}
agents:
  - name: person
    model: human
    pose: {xyz: [2, 0, 0]}
    frames: {head: {xyz: [0, 0, 1.7]}}
""")
    scene = load_scene(path)
    assert scene.object("cube").tags == ("debris", "small")
    tool = scene.object("tool")
    assert tool.suction is not None and (tool.suction.frame, tool.suction.radius,
                                         tool.suction.takes) == ("mouth", 0.05, "debris")
    assert scene.agent("person").frame("head").translation[2] == pytest.approx(1.7)
    with pytest.raises(SceneError, match="no frame 'ear' on agent 'person'"):
        scene.agent("person").frame("ear")


@pytest.mark.parametrize(("suction", "field", "word"), [
    ("{frame: nose, radius: 0.05, takes: debris}", "objects[0].suction.frame",
     "has no frame 'nose'"),
    ("{frame: mouth, radius: 0, takes: debris}", "objects[0].suction.radius", "positive"),
    ("{frame: mouth, radius: 0.05}", "objects[0].suction", "'takes'"),
    ("{frame: mouth, radius: 0.05, takes: debris, power: 9}", "objects[0].suction.power",
     "unknown field 'power'"),
])
def test_bad_suction(tmp_path: Path, suction: str, field: str, word: str) -> None:
    path = write(tmp_path, VALID_OBJECT + "    frames: {mouth: {xyz: [0, 0, 0]}}\n"
                 f"    suction: {suction}\n")
    expect_error(path, field, line_of(path, "suction"), word)


def test_a_held_vacuum_takes_in_the_debris_it_passes_over(living_room: Scene) -> None:
    from taskmatrix.world.pose import Pose
    from taskmatrix.world.state import Attachment, WorldState

    state = WorldState(scene=living_room, q=np.zeros(3), coordinate_names=("x", "y", "yaw"),
                       object_poses={n: o.pose for n, o in living_room.objects.items()})
    assert state.take_in() == [], "a vacuum standing on the floor takes nothing in"
    nozzle = living_room.object("vacuum").frame("nozzle").translation
    debris = living_room.object("debris_1").pose.translation
    # held, its nozzle 3 cm over debris_1 (within the 6 cm suction radius of its box)
    state.attachments["left"] = Attachment("vacuum", "left", Pose())
    state.object_poses["vacuum"] = Pose(np.eye(3), debris - nozzle + [0, 0, 0.03])
    assert state.take_in() == [("debris_1", "vacuum")]
    assert "debris_1" in state.removed and state.take_in() == []
    state.object_poses["vacuum"] = Pose(np.eye(3), debris - nozzle + [0, 0, 0.2])
    assert state.take_in() == [], "20 cm over the floor it takes nothing in"
