"""The scene check: overlaps, floating objects and things out of bounds are refused, one line
each (exit 2 on the command line, a ``SceneLayoutError`` in Python); what the bundled scenes,
the trial generator and ``docs/scenes.md`` do on purpose passes.
"""

from __future__ import annotations

import json
import math
import re
import struct
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml

from taskmatrix.cli import main
from taskmatrix.errors import SceneError, SceneLayoutError
from taskmatrix.skills.pinocchio.scene_check import (
    OVERLAP_TOLERANCE,
    SUPPORT_GAP,
    layout_problems,
    load_checked_scene,
)
from taskmatrix.world.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "examples" / "scenes"
DOC = ROOT / "docs" / "scenes.md"

ROOM = """\
name: room
bounds: {min: [-2.0, -2.0], max: [2.0, 2.0]}
fixtures:
  - name: table
    pose: {xyz: [1.0, 0.0, 0.0]}
    parts:
      - {name: top, box: [0.8, 0.8, 0.04], pose: {xyz: [0.0, 0.0, 0.73]}}
      - {name: leg, box: [0.05, 0.05, 0.71], pose: {xyz: [0.0, 0.0, 0.355]}}
objects:
"""
"""A room with a table whose top surface is 0.75 m high (x 0.6 to 1.4, y -0.4 to 0.4)."""


def scene_file(tmp_path: Path, objects: str, room: str = ROOM, name: str = "room.yaml") -> Path:
    path = tmp_path / name
    path.write_text(room + textwrap.indent(textwrap.dedent(objects).strip("\n") + "\n", "  "))
    return path


def cup(z: float, x: float = 1.0, y: float = 0.0, extra: str = "") -> str:
    """A cup (a cylinder 0.12 m long, 0.035 m in radius) whose centre is at height ``z``."""
    return (f"- name: cup\n  shape: {{cylinder: {{radius: 0.035, length: 0.12}}}}\n"
            f"  pose: {{xyz: [{x}, {y}, {z}]}}\n" + textwrap.indent(extra, "  "))


def problems(path: Path) -> list[str]:
    return [e.message for e in layout_problems(load_scene(path))]


def check_cli(capsys: pytest.CaptureFixture[str], *files: str) -> tuple[int, list[str]]:
    code = main(["check", *files])
    return code, capsys.readouterr().err.splitlines()


def line_of(path: Path, marker: str) -> int:
    return next(i for i, text in enumerate(path.read_text().splitlines(), 1) if marker in text)


# -- the bundled scenes pass ------------------------------------------------------------------


@pytest.mark.parametrize("name", ["living_room", "kitchen"])
def test_the_bundled_scenes_pass(name: str, capsys: pytest.CaptureFixture[str]) -> None:
    path = SCENES / f"{name}.yaml"
    assert layout_problems(load_scene(path)) == []
    assert load_checked_scene(path).name == name
    code, err = check_cli(capsys, name)
    assert code == 0 and err == []


# -- overlaps ---------------------------------------------------------------------------------


def test_an_object_sunk_into_a_table_is_refused_naming_both_and_the_depth(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = scene_file(tmp_path, cup(0.81 - 0.012))  # 12 mm into the top
    line = line_of(path, "pose: {xyz: [1.0, 0.0, 0.798]}")
    with pytest.raises(SceneLayoutError) as info:
        load_checked_scene(path)
    error = info.value
    assert isinstance(error, SceneError)
    assert (error.file, error.line, error.field) == (str(path), line, "objects[0].pose")
    assert error.message == "object 'cup' overlaps fixture 'table' (part 'top') by 12.0 mm"
    assert str(error) == f"{path}:{line}: objects[0].pose: {error.message}"
    code, err = check_cli(capsys, str(path))
    assert code == 2
    assert err == [f"taskmatrix check: {path}:{line}: objects[0].pose: {error.message}"]


def test_touching_and_overlaps_within_the_tolerance_pass(tmp_path: Path) -> None:
    for z in (0.81, 0.81 - 0.9 * OVERLAP_TOLERANCE):
        assert problems(scene_file(tmp_path, cup(z))) == []
    assert problems(scene_file(tmp_path, cup(0.81 - 1.5 * OVERLAP_TOLERANCE))) == [
        "object 'cup' overlaps fixture 'table' (part 'top') by 1.5 mm"]


def test_two_objects_inside_each_other_are_refused(tmp_path: Path) -> None:
    path = scene_file(tmp_path, cup(0.81) + textwrap.dedent("""\
        - name: ball
          shape: {sphere: 0.03}
          pose: {xyz: [1.05, 0.0, 0.78]}
        """))
    # the ball's centre 15 mm outside the cup's side: 15 mm deep (sideways, the least way out)
    assert problems(path) == ["object 'ball' overlaps object 'cup' by 15.0 mm"]


@pytest.mark.parametrize(("shape", "pose", "depth"), [
    # a box turned 45 degrees about x, its lower edge 20 mm into the top
    ("{box: [0.1, 0.1, 0.1]}", f"{{xyz: [1.0, 0.0, {0.75 + 0.05 * math.sqrt(2) - 0.02}], "
                               "rpy: [0.7853982, 0.0, 0.0]}", 20.0),
    # a capsule lying along x (a quarter turn about y), 8 mm into the top
    ("{capsule: {radius: 0.02, length: 0.1}}",
     "{xyz: [1.0, 0.0, 0.762], rpy: [0.0, 1.5707963, 0.0]}", 8.0),
    # a cylinder on its side, 3 mm into the top
    ("{cylinder: {radius: 0.05, length: 0.2}}",
     "{xyz: [1.0, 0.0, 0.797], rpy: [1.5707963, 0.0, 0.0]}", 3.0),
    ("{sphere: 0.04}", "{xyz: [1.0, 0.0, 0.784]}", 6.0),
])
def test_the_depth_is_exact_for_every_primitive(tmp_path: Path, shape: str, pose: str,
                                                depth: float) -> None:
    path = scene_file(tmp_path, f"- name: thing\n  shape: {shape}\n  pose: {pose}\n")
    assert problems(path) == [f"object 'thing' overlaps fixture 'table' (part 'top') by "
                              f"{depth:.1f} mm"]


def test_fixtures_that_overlap_each_other_are_refused(tmp_path: Path) -> None:
    room = ROOM.replace("objects:\n", """\
  - name: cabinet
    shape: {box: [0.4, 0.4, 1.0]}
    pose: {xyz: [1.58, 0.0, 0.5]}
""")
    # the cabinet's side 2 cm into the table top and the top's edge into it: named the later
    assert problems(scene_file(tmp_path, "", room)) == [
        "fixture 'cabinet' overlaps fixture 'table' (part 'top') by 20.0 mm"]


def test_an_overlap_on_purpose_passes_and_a_wrong_name_is_refused(tmp_path: Path) -> None:
    block = textwrap.dedent("""\
        - name: block
          shape: {box: [0.2, 0.2, 0.2]}
          pose: {xyz: [1.0, 0.0, 0.85]}
        - name: marble
          shape: {sphere: 0.02}
          pose: {xyz: [1.0, 0.0, 0.85]}
        """)
    path = scene_file(tmp_path, block)
    assert problems(path) == ["object 'marble' overlaps object 'block' by 120.0 mm"]
    path = scene_file(tmp_path, block + "  overlaps: [block]\n")
    assert problems(path) == []
    marble = load_scene(path).object("marble")
    assert marble.overlaps == ("block",)
    path = scene_file(tmp_path, block + "  overlaps: [blok]\n")
    with pytest.raises(SceneError) as info:
        load_scene(path)
    assert info.value.field == "objects[1].overlaps[0]"
    assert info.value.line == line_of(path, "overlaps:")
    assert "no fixture or object 'blok'" in info.value.message
    assert "did you mean 'block'?" in info.value.message
    with pytest.raises(SceneError, match="cannot overlap itself"):
        load_scene(scene_file(tmp_path, block + "  overlaps: [marble]\n"))


def test_a_movable_object_may_not_sink_into_the_floor(tmp_path: Path) -> None:
    path = scene_file(tmp_path, cup(0.055, x=-1.0))
    assert problems(path) == ["object 'cup' sinks 5.0 mm into the floor (floor_height 0 m)"]
    room = ROOM.replace("objects:\n", """\
  - name: post
    shape: {box: [0.1, 0.1, 1.0]}
    pose: {xyz: [-1.0, -1.0, 0.4]}
objects:
""")
    assert problems(scene_file(tmp_path, cup(0.06, x=-1.0), room)) == [], \
        "a fixture may go into the floor"


# -- floating ---------------------------------------------------------------------------------


def test_a_floating_object_is_refused_saying_what_is_beneath(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = scene_file(tmp_path, cup(0.83))  # 20 mm over the top
    assert problems(path) == [
        "object 'cup' floats 20.0 mm above fixture 'table' (part 'top'): a movable object "
        "must rest on something (within 10.0 mm); lower it, or say 'floating: true'"]
    path = scene_file(tmp_path, cup(1.0, x=-1.0))
    assert problems(path) == [
        "object 'cup' floats 940.0 mm above the floor, with nothing beneath it: a movable "
        "object must rest on something (within 10.0 mm); lower it, or say 'floating: true'"]
    code, err = check_cli(capsys, str(path))
    assert code == 2 and len(err) == 1 and "floats 940.0 mm" in err[0]


def test_within_the_gap_an_object_rests(tmp_path: Path) -> None:
    assert problems(scene_file(tmp_path, cup(0.81 + 0.9 * SUPPORT_GAP))) == []
    assert problems(scene_file(tmp_path, cup(0.06 + 0.9 * SUPPORT_GAP, x=-1.0))) == []
    assert len(problems(scene_file(tmp_path, cup(0.81 + 1.1 * SUPPORT_GAP)))) == 1


def test_floating_true_is_accepted(tmp_path: Path) -> None:
    path = scene_file(tmp_path, cup(1.5, extra="floating: true\n"))
    assert problems(path) == []
    assert load_scene(path).object("cup").floating
    assert not load_scene(scene_file(tmp_path, cup(0.81))).object("cup").floating
    with pytest.raises(SceneError, match="expected true or false"):
        load_scene(scene_file(tmp_path, cup(1.5, extra="floating: yes please\n")))


def test_an_object_on_another_object_is_supported(tmp_path: Path) -> None:
    plate = """\
        - name: plate
          shape: {cylinder: {radius: 0.1, length: 0.02}}
          pose: {xyz: [1.0, 0.0, 0.76]}
        - name: apple
          shape: {sphere: 0.04}
          pose: {xyz: [1.0, 0.0, 0.81]}
        - name: grape
          shape: {sphere: 0.01}
          pose: {xyz: [1.0, 0.0, 0.86]}
        """
    assert problems(scene_file(tmp_path, plate)) == [], "apple on plate, grape on apple"


def test_a_wall_beside_holds_nothing_up(tmp_path: Path) -> None:
    room = ROOM.replace("objects:\n", """\
  - name: wall
    shape: {box: [0.1, 4.0, 2.5]}
    pose: {xyz: [-1.5, 0.0, 1.25]}
objects:
""")
    for x in (-1.45 + 0.035, -1.45 + 0.035 - 0.0005):  # touching the wall, or 0.5 mm into it
        assert problems(scene_file(tmp_path, cup(1.2, x=x), room)) == [
            "object 'cup' floats 1.14 m above the floor, with nothing beneath it: a movable "
            "object must rest on something (within 10.0 mm); lower it, or say "
            "'floating: true'"]


def test_a_steep_surface_holds_nothing_up_a_gentle_one_does(tmp_path: Path) -> None:
    def on_slope(angle: float) -> str:
        # a ramp: a box turned about y; a small ball resting on its upper face, at its middle
        normal = np.array([math.sin(angle), 0.0, math.cos(angle)])
        centre = np.array([-1.0, 0.0, 0.5])
        ball = centre + (0.05 + 0.02) * normal
        return f"""\
            - name: ball
              shape: {{sphere: 0.02}}
              pose: {{xyz: [{ball[0]:.6f}, 0.0, {ball[2]:.6f}]}}
            """, f"""\
  - name: ramp
    shape: {{box: [0.6, 0.6, 0.1]}}
    pose: {{xyz: [-1.0, 0.0, 0.5], rpy: [0.0, {angle}, 0.0]}}
objects:
"""
    for angle, rests in ((0.5, True), (1.2, False)):  # 29 and 69 degrees
        objects, ramp = on_slope(angle)
        found = problems(scene_file(tmp_path, objects, ROOM.replace("objects:\n", ramp)))
        assert (found == []) == rests, (angle, found)


def test_scripted_objects_and_fixtures_need_no_support(tmp_path: Path) -> None:
    path = scene_file(tmp_path, cup(1.5, x=-1.0, extra="motion: {waypoints: [{t: 0.0}, "
                                                      "{t: 2.0, xyz: [-1.0, 1.0, 1.5]}]}\n"))
    assert problems(path) == []
    room = ROOM.replace("objects:\n", """\
  - name: cupboard
    shape: {box: [0.3, 0.6, 0.6]}
    pose: {xyz: [-1.0, 1.5, 1.8]}
objects:
""")
    assert problems(scene_file(tmp_path, cup(0.81), room)) == [], "a fixture may hang"
    # a fixture that is not fixed is movable, and must rest on something
    loose = room.replace("pose: {xyz: [-1.0, 1.5, 1.8]}", "pose: {xyz: [-1.0, 1.5, 1.8]}\n"
                                                          "    fixed: false")
    assert [m.split(":")[0] for m in problems(scene_file(tmp_path, cup(0.81), loose))] == [
        "fixture 'cupboard' floats 1.50 m above the floor, with nothing beneath it"]


# -- bounds -----------------------------------------------------------------------------------


def test_things_out_of_bounds_are_refused(tmp_path: Path) -> None:
    path = scene_file(tmp_path, cup(0.06, x=1.98))
    assert problems(path) == ["object 'cup' reaches 15.0 mm outside the scene's bounds "
                              "(x -2 to 2 m, y -2 to 2 m)"]
    room = ROOM.replace("objects:\n", "placements:\n  talos: {x: 0.0, y: -2.2}\n"
                        "agents:\n  - {name: visitor, model: human, pose: {xyz: [2.5, 0, 0]}}\n"
                        "objects:\n")
    path = scene_file(tmp_path, cup(0.81), room)
    assert problems(path) == [
        "placement 'talos' is 200.0 mm outside the scene's bounds (x -2 to 2 m, y -2 to 2 m),"
        " at x 0, y -2.2",
        "agent 'visitor' starts 500.0 mm outside the scene's bounds (x -2 to 2 m, y -2 to 2 m),"
        " at x 2.5, y 0"]


def test_fixtures_may_stand_beyond_the_bounds_and_without_bounds_nothing_is_checked(
        tmp_path: Path) -> None:
    room = ROOM.replace("objects:\n", """\
  - name: wall
    shape: {box: [0.1, 4.0, 2.5]}
    pose: {xyz: [2.05, 0.0, 1.25]}
objects:
""")
    assert problems(scene_file(tmp_path, cup(0.81), room)) == []
    unbounded = ROOM.replace("bounds: {min: [-2.0, -2.0], max: [2.0, 2.0]}\n",
                             "placements:\n  talos: {x: 9.0, y: 0.0}\n")
    scene = load_scene(scene_file(tmp_path, cup(0.81), unbounded))
    assert not scene.bounds_given and layout_problems(scene) == []


# -- several problems -------------------------------------------------------------------------


def test_several_problems_one_line_each_in_file_order(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = scene_file(tmp_path, """\
        - name: high
          shape: {sphere: 0.03}
          pose: {xyz: [-1.0, -1.0, 0.5]}
        - name: far
          shape: {sphere: 0.03}
          pose: {xyz: [5.0, 0.0, 0.03]}
        - name: sunk
          shape: {sphere: 0.03}
          pose: {xyz: [1.0, 0.2, 0.77]}
        """)
    with pytest.raises(SceneLayoutError) as info:
        load_checked_scene(path)
    assert [(p.line, p.field) for p in info.value.problems] == [
        (line_of(path, "[-1.0, -1.0, 0.5]"), "objects[0].pose"),
        (line_of(path, "[5.0, 0.0, 0.03]"), "objects[1].pose"),
        (line_of(path, "[1.0, 0.2, 0.77]"), "objects[2].pose")]
    assert info.value.line == info.value.problems[0].line
    code, err = check_cli(capsys, str(path), "living_room")
    assert code == 2 and len(err) == 3
    assert all(e.startswith(f"taskmatrix check: {path}:") for e in err)
    assert ["floats 470.0 mm" in err[0], "reaches 3.03 m outside" in err[1],
            "overlaps fixture 'table' (part 'top') by 10.0 mm" in err[2]] == [True] * 3
    assert main(["check", str(path), "--json"]) == 2
    payload = json.loads(capsys.readouterr().out)
    assert payload["files"][0]["errors"] == [e.removeprefix("taskmatrix check: ") for e in err]


def test_run_refuses_a_scene_that_fails_the_check(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = scene_file(tmp_path, cup(0.798) + textwrap.dedent("""\
        - name: ball
          shape: {sphere: 0.03}
          pose: {xyz: [-1.0, -1.0, 0.5]}
        """))
    code = main(["run", "pick_up", "--robot", "g1", "--scene", str(path)])
    err = capsys.readouterr().err.splitlines()
    assert code == 2
    assert err == [f"taskmatrix run: {e}" for e in str(
        pytest.raises(SceneLayoutError, load_checked_scene, path).value).splitlines()]
    assert len(err) == 2


# -- meshes -----------------------------------------------------------------------------------


def write_stl(path: Path, boxes: list[tuple[tuple[float, ...], tuple[float, ...]]]) -> None:
    """A binary STL of the surfaces of axis-aligned boxes, each (low corner, high corner)."""
    triangles = []
    for low, high in boxes:
        corner = [[(low, high)[i][0], (low, high)[j][1], (low, high)[k][2]]
                  for i in (0, 1) for j in (0, 1) for k in (0, 1)]
        for a, b, c, d in ((0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6),
                           (0, 2, 6, 4), (1, 5, 7, 3)):
            triangles += [(corner[a], corner[b], corner[c]), (corner[a], corner[c], corner[d])]
    data = bytearray(80) + struct.pack("<I", len(triangles))
    for triangle in triangles:
        data += struct.pack("<12fH", 0.0, 0.0, 0.0, *np.ravel(triangle), 0)
    path.write_bytes(bytes(data))


def test_meshes_by_their_triangles(tmp_path: Path) -> None:
    # a tray: a bottom 1 cm thick and four walls 8 cm high, one mesh; a cup stands in it
    write_stl(tmp_path / "tray.stl", [
        ((-0.15, -0.15, 0.0), (0.15, 0.15, 0.01)),
        ((-0.15, -0.15, 0.0), (-0.14, 0.15, 0.08)), ((0.14, -0.15, 0.0), (0.15, 0.15, 0.08)),
        ((-0.14, -0.15, 0.0), (0.14, -0.14, 0.08)), ((-0.14, 0.14, 0.0), (0.14, 0.15, 0.08))])
    write_stl(tmp_path / "brick.stl", [((-0.05, -0.05, -0.03), (0.05, 0.05, 0.03))])
    tray = textwrap.dedent("""\
        - name: tray
          shape: {mesh: {path: tray.stl}}
          pose: {xyz: [1.0, 0.0, 0.75]}
        """)
    assert problems(scene_file(tmp_path, tray + cup(0.82))) == [], "in the tray's hollow"
    assert problems(scene_file(tmp_path, tray + cup(0.815))) == [
        "object 'cup' overlaps object 'tray' by 5.0 mm"]
    assert problems(scene_file(tmp_path, tray + cup(0.84))) == [
        "object 'cup' floats 20.0 mm above object 'tray': a movable object must rest on "
        "something (within 10.0 mm); lower it, or say 'floating: true'"]
    brick = "- name: brick\n  shape: {mesh: {path: brick.stl}}\n  pose: {xyz: [1.1, 0.0, %s]}\n"
    assert problems(scene_file(tmp_path, tray + brick % 0.86)) == [], "on the tray's wall"
    assert problems(scene_file(tmp_path, tray + brick % 0.854)) == [
        "object 'brick' overlaps object 'tray' by 6.0 mm"], "two meshes"


# -- the trial generator's scenes -------------------------------------------------------------


def test_the_trial_generators_scenes_pass(tmp_path: Path) -> None:
    from taskmatrix.trials import ROBOTS, TASKS, TrialKey, generate, keys

    crates_once_overlapped = [TrialKey("talos", "reach", 10, True),
                              TrialKey("tiago", "position", 16, True)]
    # every robot's feasible scenes, and every infeasible kind (they cycle with the seed)
    every_kind = [*keys(ROBOTS, TASKS, 1, 0), *keys(("g1",), TASKS, 0, 4)]
    path = tmp_path / "trial.yaml"
    for key in [*every_kind, *crates_once_overlapped]:
        trial = generate(key)
        path.write_text(yaml.safe_dump(trial.scene, sort_keys=False))
        assert problems(path) == [], key.label


# -- docs/scenes.md ---------------------------------------------------------------------------

FENCE = re.compile(r"```(\w+)\n(.*?)```", re.DOTALL)


def doc_blocks() -> list[tuple[str, str]]:
    return [(m.group(1), m.group(2)) for m in FENCE.finditer(DOC.read_text())]


def test_the_scene_files_of_the_tutorial_check_as_it_says(
        tmp_path: Path, capsys: pytest.CaptureFixture[str],
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    blocks = doc_blocks()
    files = {}
    for kind, text in blocks:
        named = re.match(r"# ([\w-]+\.yaml)\b", text)
        if kind == "yaml" and named:
            name = named.group(1)
            (tmp_path / name).write_text(text)
            files[name] = text
    assert {"study.yaml", "refused.yaml"} <= set(files)
    sessions = [text for kind, text in blocks if kind == "console"
                and text.startswith("$ taskmatrix check ")]
    assert sessions, "the tutorial shows what check says"
    for session in sessions:
        command, *said = session.rstrip("\n").splitlines()
        code = main(command.split()[2:])  # "$ taskmatrix check FILE"
        out = capsys.readouterr()
        assert out.err.splitlines() + out.out.splitlines() == said, command
        assert code == (2 if any(line.startswith("taskmatrix check:") for line in said) else 0)
    scene = load_checked_scene(tmp_path / "study.yaml")
    assert scene.object("balloon").floating and scene.object("toy_car").motion is not None
    python = [text for kind, text in blocks if kind == "python"]
    assert len(python) == 1
    namespace: dict = {}
    exec(compile(python[0], "docs/scenes.md", "exec"), namespace)  # noqa: S102
    assert [p.line for p in namespace["problems"]] == [11, 14, 17]


def test_the_tutorial_names_every_field_the_loader_reads() -> None:
    from taskmatrix.world import scene as scene_module
    from taskmatrix.world.shapes import SHAPE_TYPES

    doc = DOC.read_text()
    fields = {*scene_module._SCENE_FIELDS, *scene_module._OBJECT_FIELDS,
              *scene_module._AGENT_FIELDS, *scene_module._PART_FIELDS, *SHAPE_TYPES,
              "xyz", "rpy", "min", "max", "x", "y", "yaw", "radius", "length", "path", "scale",
              "loop", "waypoints", "t", "part", "frame", "takes", "default"}
    missing = sorted(f for f in fields if f"`{f}`" not in doc)
    assert not missing, f"docs/scenes.md does not name: {missing}"
