"""The viewer, the HTML replay and the pictures of a run (no browser here: see
test_browser.py)."""

from __future__ import annotations

import json
import re
import socket
import struct
import time
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from conftest import HANG_S
from skips_in_ci import under_ci
from taskmatrix.runtime.record import TraceError
from test_viz_support import grasp_playback_fixture, grasp_trace_fixture, viz_main  # noqa: F401


# -- geometry and mathematics ---------------------------------------------------------------
def _rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q @ np.diag(np.sign(np.diag(r)))
    return q if np.linalg.det(q) > 0 else -q


def test_box_mesh_is_closed_and_sized() -> None:
    from taskmatrix.viz.geometry import box_mesh, surface_area

    mesh = box_mesh(np.array([1.0, 2.0, 3.0]))
    assert mesh.n_triangles == 12
    assert np.allclose(mesh.vertices.min(axis=0), [-0.5, -1, -1.5])
    assert surface_area(mesh) == pytest.approx(2 * (2 + 3 + 6))
    edges = np.sort(np.concatenate([mesh.faces[:, [0, 1]], mesh.faces[:, [1, 2]],
                                    mesh.faces[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert (counts == 2).all()  # every edge shared by two triangles: closed


def test_decimate_meets_the_budget_and_keeps_the_outline() -> None:
    from taskmatrix.viz.geometry import decimate, sphere_mesh

    sphere = sphere_mesh(0.5)
    assert sphere.n_triangles > 300
    thin = decimate(sphere, 100)
    assert 10 < thin.n_triangles <= 100
    assert np.allclose(thin.vertices.max(axis=0), sphere.vertices.max(axis=0), atol=0.12)
    assert thin.faces.max() < len(thin.vertices)


def test_stl_triangles_are_welded(tmp_path: Path) -> None:
    from taskmatrix.viz.geometry import read_mesh_file

    triangles = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[1, 0, 0], [1, 1, 0], [0, 1, 0]]],
                         dtype=np.float32)
    data = b"\0" * 80 + struct.pack("<I", 2)
    for tri in triangles:
        data += struct.pack("<3f", 0, 0, 1) + tri.tobytes() + b"\0\0"
    (tmp_path / "quad.stl").write_bytes(data)
    mesh = read_mesh_file(tmp_path / "quad.stl")
    assert mesh.n_triangles == 2 and len(mesh.vertices) == 4


def test_quaternion_of_a_rotation() -> None:
    from taskmatrix.viz.viewer import quaternion_wxyz

    rng = np.random.default_rng(1)
    for _ in range(50):
        R = _rotation(rng)
        w, x, y, z = quaternion_wxyz(R)
        back = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        assert np.allclose(back, R, atol=1e-9)


def test_quaternions_of_rotations_are_pinocchios() -> None:
    import pinocchio as pin

    from taskmatrix.viz.replay import poses_of_matrices, quaternions_xyzw

    rng = np.random.default_rng(3)
    rotations = [_rotation(rng) for _ in range(200)]
    for axis in np.eye(3):  # half turns: the trace is -1, the w-first formula would divide by 0
        rotations.append(pin.AngleAxis(np.pi, axis).matrix())
        rotations.append(pin.AngleAxis(np.pi - 1e-7, axis).matrix())
    rotations.append(np.eye(3))
    q = quaternions_xyzw(np.array(rotations))
    assert np.allclose(np.linalg.norm(q, axis=1), 1)
    for R, quat in zip(rotations, q, strict=True):
        assert np.allclose(pin.Quaternion(quat[3], *quat[:3]).matrix(), R, atol=1e-12)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rotations[0], (1.0, -2.0, 3.5)
    assert np.allclose(poses_of_matrices(T), [1.0, -2.0, 3.5, *q[0]])


def test_pose_tracks_survive_encoding() -> None:
    from taskmatrix.viz.replay import POSE_STEP, decode_tracks, encode_tracks

    rng = np.random.default_rng(2)
    t = np.linspace(0, 60, 6001)
    tracks = np.zeros((4, len(t), 7))
    for k in range(3):
        angle = np.sin(t * rng.uniform(0.1, 2)) * rng.uniform(0.1, 3)
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        quat = np.column_stack([np.sin(angle / 2)[:, None] * axis, np.cos(angle / 2)])
        quat[::7] *= -1  # the same rotations, the other sign
        tracks[k, :, :3] = rng.uniform(-3, 3, size=3) + np.column_stack(
            [np.sin(t), np.cos(2 * t), t / 60])
        tracks[k, :, 3:] = quat
    tracks[3] = tracks[0]
    tracks[3, :, :3] += 0.1  # turns with track 0: its quaternion is stored once
    tracks[2, 3000:] = tracks[2, 3000]  # stands still for the second half
    encoded = json.loads(json.dumps(encode_tracks(tracks)))
    assert encoded["columns"][21 + 3:28] == encoded["columns"][3:7]
    back = decode_tracks(encoded)
    assert back.shape == tracks.shape
    assert np.abs(back[:, :, :3] - tracks[:, :, :3]).max() <= POSE_STEP / 2 + 1e-12
    sign = np.sign((back[:, :, 3:] * tracks[:, :, 3:]).sum(axis=2, keepdims=True))
    assert np.abs(back[:, :, 3:] - sign * tracks[:, :, 3:]).max() <= POSE_STEP / 2 + 1e-12
    assert (back[:, 1:, 3:] * back[:, :-1, 3:]).sum(axis=2).min() > 0  # continuous
    with pytest.raises(ValueError):
        encode_tracks(np.full((1, 3, 7), np.nan))


def test_replay_meshes_at_pinocchios_placements_are_the_viewers(grasp_playback) -> None:
    """The replay's per-object meshes, placed at the baked oMg, lie where the viewer's per-joint
    meshes lie at Pinocchio's joint placements."""
    import pinocchio as pin

    from taskmatrix.viz.geometry import robot_geometry_meshes, robot_link_meshes
    from taskmatrix.viz.replay import REPLAY_TRIANGLES, bake_robot_poses

    pb = grasp_playback
    robot = pb.robot
    geometry_model, meshes, kind = robot_geometry_meshes(robot, REPLAY_TRIANGLES)
    assert kind == "visual" and len(meshes) == len(geometry_model.geometryObjects)
    ticks = [0, pb.n_ticks // 2, pb.n_ticks - 1]
    poses = bake_robot_poses(robot, geometry_model, [g.index for g in meshes], pb.record.q[ticks])
    links, _ = robot_link_meshes(robot, REPLAY_TRIANGLES)
    data = robot.model.createData()
    for i, tick in enumerate(ticks):
        pin.forwardKinematics(robot.model, data, pb.record.q[tick])
        for link in links:
            M = data.oMi[link.joint].homogeneous
            expected = link.mesh.vertices.astype(float) @ M[:3, :3].T + M[:3, 3]
            parts = []
            for k, g in enumerate(meshes):
                if g.name in link.names:
                    x, y, z, qx, qy, qz, qw = poses[k, i]
                    R = pin.Quaternion(qw, qx, qy, qz).matrix()
                    parts.append(g.mesh.vertices.astype(float) @ R.T + (x, y, z))
            assert np.abs(np.concatenate(parts) - expected).max() < 1e-5


def test_raster_draws_the_nearer_box_over_the_farther() -> None:
    from taskmatrix.viz.camera import View
    from taskmatrix.viz.geometry import box_mesh
    from taskmatrix.viz.raster import render

    near = box_mesh(np.array([0.5, 0.5, 0.5]), (1.0, 0.0, 0.0, 1.0))
    far = box_mesh(np.array([2.0, 2.0, 2.0]), (0.0, 0.0, 1.0, 1.0))
    T_far = np.eye(4)
    T_far[:3, 3] = (-3.0, 0.0, 0.0)
    view = View(np.array([3.0, 0.0, 0.0]), np.zeros(3), fov_deg=45)
    image = render([(far, T_far), (near, np.eye(4))], view, 80, 60, supersample=1)
    centre = image[30, 40].astype(int)
    assert centre[0] > 100 and centre[2] < 30  # red: the near box
    beside = image[30, 40 + 10].astype(int)
    assert beside[2] > 100 and beside[0] < 30  # blue: the far box around it
    corner = image[1, 1].astype(int)
    assert (corner > 230).all()  # background


def test_raster_clips_what_is_behind_the_camera() -> None:
    from taskmatrix.viz.camera import View
    from taskmatrix.viz.keyframes import floor_mesh
    from taskmatrix.viz.raster import render

    floor = floor_mesh(np.array([-10.0, -10.0]), np.array([10.0, 10.0]), tile=20.0)
    view = View(np.array([0.0, 0.0, 1.0]), np.array([5.0, 0.0, 0.0]))
    image = render([(m, np.eye(4)) for m in floor], view, 60, 40, supersample=1)
    assert (image[-2].astype(int) < 240).all()  # the floor fills the bottom row
    assert (image[1] > 240).all()  # the sky is empty


def test_the_view_looks_past_walls() -> None:
    from taskmatrix.viz.camera import choose_view, occluders

    walls = [("wall_east", np.array([2.0, -3, 0]), np.array([2.1, 3, 2.5])),
             ("wall_north", np.array([-3.0, 2.0, 0]), np.array([3, 2.1, 2.5]))]
    view = choose_view(np.array([0.0, 0.0, 1.0]), 0.0, walls, distance=3.2)
    assert occluders(view.eye, view.target, walls) == []
    assert occluders(np.array([5.0, 0, 1]), np.zeros(3), walls) == ["wall_east"]


# -- bad input ------------------------------------------------------------------------------
def _one_line_error(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    code = viz_main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and err.startswith("taskmatrix")
    return err


@pytest.mark.parametrize("command", ["view", "report"])
def test_a_missing_trace_directory_is_a_clear_error(command: str, tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    err = _one_line_error(capsys, [command, str(tmp_path / "nowhere")])
    assert "nowhere" in err and "no such trace directory" in err


@pytest.mark.parametrize("command", ["view", "report"])
def test_a_corrupt_trace_directory_is_a_clear_error(command: str, tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "trace.json").write_text("{not json")
    (tmp_path / "trace.npz").write_bytes(b"garbage")
    err = _one_line_error(capsys, [command, str(tmp_path)])
    assert "trace.json" in err and "not valid JSON" in err
    (tmp_path / "trace.npz").unlink()
    err = _one_line_error(capsys, [command, str(tmp_path)])
    assert "no trace.npz" in err


def test_a_bad_port_is_a_clear_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    err = _one_line_error(capsys, ["view", str(tmp_path), "--port", "70000"])
    assert "--port" in err and "65535" in err


def test_a_trace_of_another_robot_build_is_refused(grasp_trace: Path, tmp_path: Path) -> None:
    import shutil

    from taskmatrix.viz.playback import load_playback

    bad = tmp_path / "other"
    shutil.copytree(grasp_trace, bad)
    meta = json.loads((bad / "trace.json").read_text())
    meta["coordinates"] = list(reversed(meta["coordinates"]))
    (bad / "trace.json").write_text(json.dumps(meta))
    with pytest.raises(TraceError, match="coordinates differ"):
        load_playback(bad)
    meta["robot"] = "no_such_robot"
    (bad / "trace.json").write_text(json.dumps(meta))
    with pytest.raises(TraceError, match="robot cannot be loaded"):
        load_playback(bad)


# -- a recorded run -------------------------------------------------------------------------
def test_playback_knows_states_targets_and_paths(grasp_playback) -> None:
    pb = grasp_playback
    names = [s.name for s in pb.states]
    assert names == ["grasp_ball", "grasp_ball/reach_1", "grasp_ball/grasp_2"]
    reach = pb.states[1]
    assert [s.name for s in pb.running(reach.start + 0.1)] == names[:2]
    assert [s.name for s in pb.running(pb.duration)] == [names[0], names[2]]
    ball = next(b for b in pb.bodies if b.name == "ball")
    assert any(np.allclose(t.position, ball.poses[0][:3, 3]) for t in pb.targets)
    hand = pb.record.meta["messages"][1]["data"]["hand"]
    assert [(p.task, p.side) for p in pb.paths] == [(reach.name, hand)]
    path = pb.paths[0]
    frame = pb.record.frame(f"hand.{hand}")
    assert np.allclose(path.points[-1], frame[pb.tick(reach.end), :3, 3], atol=1e-6)
    assert pb.record.held[-1].max() == pb.record.objects.index("ball")  # held at the end


def _page_json(text: str, element: str) -> dict:
    found = re.search(rf'<script type="application/json" id="{element}">(.*?)</script>', text,
                      re.S)
    assert found, element
    return json.loads(found.group(1).replace("<\\/", "</"))


def test_replay_html_is_self_contained_and_small(grasp_trace: Path,
                                                 grasp_playback) -> None:
    import base64
    import zlib

    import pinocchio as pin

    from taskmatrix.viz.cli import write_replay
    from taskmatrix.viz.geometry import visual_model
    from taskmatrix.viz.replay import THREE_VERSION, decode_tracks

    path = write_replay(grasp_trace)
    assert path == grasp_trace / "replay.html"
    text = path.read_text()
    assert len(text) < 1_000_000
    assert not re.search(r"https?://", text)  # no address at all: nothing can be fetched
    assert "fetch(" not in text
    library = _page_json(text, "three-js")
    assert library["version"] == THREE_VERSION
    core = zlib.decompress(base64.b64decode(library["core"]))
    assert core.startswith(b"/**\n * @license") and b"SPDX-License-Identifier: MIT" in core
    assert b'"./three.core.min.js"' in zlib.decompress(base64.b64decode(library["module"]))
    data = _page_json(text, "taskmatrix-data")
    assert data["version"] == 2
    pb = grasp_playback
    tracks = decode_tracks(data["tracks"])
    assert tracks.shape[1] == pb.n_ticks
    # the robot's tracks are Pinocchio's oMg of the visual model's objects
    model, gdata_model = pb.robot.model, visual_model(pb.robot)[0]
    data_, gdata = model.createData(), gdata_model.createData()
    tick = pb.n_ticks // 2
    pin.forwardKinematics(model, data_, pb.record.q[tick])
    pin.updateGeometryPlacements(model, data_, gdata_model, gdata)
    geometries = data["robot"]["geometries"]
    assert {g["name"] for g in geometries} == {g.name for g in gdata_model.geometryObjects}
    for g in geometries:
        x, y, z, qx, qy, qz, qw = tracks[g["track"], tick]
        oMg = gdata.oMg[gdata_model.getGeometryId(g["name"])]
        assert np.abs(np.array([x, y, z]) - oMg.translation).max() < 1e-5
        assert np.abs(pin.Quaternion(qw, qx, qy, qz).matrix() - oMg.rotation).max() < 1e-4
    # bodies at their recorded poses (moving ones: test_every_demo_replays)
    for body in pb.bodies:
        entry = next(b for b in data["bodies"] if b["name"] == body.name)
        pose = tracks[entry["track"], tick] if body.moves else np.array(entry["pose"])
        assert np.abs(pose[:3] - body.poses[tick if body.moves else 0][:3, 3]).max() < 1e-5
    assert all("pose" in b for b in data["bodies"] if b["kind"] == "fixture")
    assert [s["name"] for s in data["states"]] == [s.name for s in pb.states]


def test_viewer_serves_moves_and_stops(grasp_playback) -> None:
    from taskmatrix.viz.viewer import Viewer

    pb = grasp_playback
    viewer = Viewer(pb, shadows=False)
    try:
        assert viewer.url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(viewer.url, timeout=HANG_S) as response:
            assert response.status == 200
        assert len(viewer.link_handles) == len(pb.links)
        start = [np.array(h.position) for h in viewer.link_handles]
        assert "reach_1 (reach)" in viewer.running_text.content
        viewer.set_time(pb.duration)
        assert viewer.tick == pb.n_ticks - 1
        assert viewer.slider.value == pytest.approx(pb.duration)
        end = [np.array(h.position) for h in viewer.link_handles]
        assert max(np.linalg.norm(a - b) for a, b in zip(start, end, strict=True)) > 0.05
        assert "grasp_2 (grasp)" in viewer.running_text.content
        assert "reach_1" not in viewer.running_text.content
        viewer.slider.value = 0.5  # as the browser does
        assert viewer.tick == pb.tick(0.5)
        viewer.play()
        assert viewer.playing
        # playing moves the time on, however long this machine takes to let the loop run
        deadline = time.monotonic() + HANG_S
        while viewer.time <= 0.6:
            assert time.monotonic() < deadline, f"the time stayed at {viewer.time} s playing"
            time.sleep(0.05)
        viewer.pause()
        paused = viewer.time
        time.sleep(0.3)  # ten steps of the play loop: none moves a paused run
        assert not viewer.playing and viewer.time == paused
    finally:
        viewer.stop()
    with pytest.raises(OSError), socket.create_connection(("127.0.0.1", viewer.port),
                                                          timeout=2):
        pass


@pytest.mark.slow
def test_report_writes_every_picture(grasp_trace: Path, tmp_path: Path,
                                     capsys: pytest.CaptureFixture[str]) -> None:
    import shutil

    code = viz_main(["report", str(grasp_trace), "--out", str(tmp_path), "--keyframes", "3",
                     "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0
    names = {Path(f).name for f in out["files"]}
    expected = {"timeline.png", "timeline.svg", "joints.png", "joints.svg", "machine.dot",
                "machine.mmd", "keyframes.png"}
    if shutil.which("dot"):
        expected |= {"machine.svg", "machine.png"}
    else:
        assert not under_ci(), "CI installs Graphviz (scripts/ensure_chromium.sh): no dot"
    assert expected <= names
    for name in names:
        path = tmp_path / name
        assert path.stat().st_size > 200
        if name.endswith(".png"):
            assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        if name.endswith(".svg"):
            assert "<svg" in path.read_text()[:2000]
    from PIL import Image

    strip = np.asarray(Image.open(tmp_path / "keyframes.png").convert("RGB"))
    thirds = np.array_split(strip[strip.shape[0] // 4: -strip.shape[0] // 8], 3, axis=1)
    assert all(part.std() > 20 for part in thirds)  # three pictures, none blank
    assert "grasp_2" in (tmp_path / "timeline.svg").read_text()


@pytest.mark.slow
def test_view_command_serves_until_terminated(grasp_trace: Path) -> None:
    import signal
    import subprocess
    import sys

    process = subprocess.Popen([sys.executable, "-m", "taskmatrix.cli", "view", str(grasp_trace)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert process.stdout is not None
        url = process.stdout.readline().strip()
        assert url.startswith("http://127.0.0.1:")
        with urllib.request.urlopen(url, timeout=HANG_S) as response:
            assert response.status == 200
        process.send_signal(signal.SIGTERM)
        assert process.wait(timeout=HANG_S) == 0
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()


@pytest.mark.slow
def test_every_demo_replays(tmp_path: Path) -> None:
    """Every demo (a program of examples/programs that needs no parameter) runs on TALOS, and
    its replay page holds the run."""
    from taskmatrix.mdm import PROGRAMS_DIR, load_behaviour
    from taskmatrix.viz.cli import write_replay
    from taskmatrix.viz.replay import decode_tracks
    from test_viz_support import record_run

    demos = sorted(p.stem for p in PROGRAMS_DIR.glob("*.yaml")
                   if not any(param.required for param in load_behaviour(p).params.values()))
    assert demos, f"no demo programs in {PROGRAMS_DIR}"
    carried = 0
    for name in demos:
        trace = record_run(name, tmp_path / name, demo=True)
        page = write_replay(trace)
        text = page.read_text()
        data = json.loads(re.search(r'id="taskmatrix-data">(.*?)</script>', text, re.S)
                          .group(1).replace("<\\/", "</"))
        meta = json.loads((trace / "trace.json").read_text())
        npz = np.load(trace / "trace.npz")
        tracks = decode_tracks(data["tracks"])
        assert tracks.shape[1] == len(npz["q"]), name
        for body in data["bodies"]:  # moving objects (carried, removed) where they were
            if "track" not in body or body["name"] not in meta["objects"]:
                continue
            recorded = npz["object_poses"][:, meta["objects"].index(body["name"])]
            removed = np.isnan(recorded).any(axis=(1, 2))
            hidden = np.zeros(len(removed), dtype=bool)
            for first, last in body["hidden"]:
                hidden[first:last + 1] = True
            assert (hidden == removed).all(), (name, body["name"])
            moved = tracks[body["track"], ~removed, :3]
            assert np.abs(moved - recorded[~removed, :3, 3]).max() < 1e-5, (name, body["name"])
            carried += 1
        assert [s["name"] for s in data["states"]] == [t["name"] for t in meta["tasks"]], name
        assert len(text) < 2_000_000, f"{name}: {len(text)} bytes"
    assert carried, "no demo moved an object: the moving bodies' tracks went unchecked"
