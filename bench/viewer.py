"""Viewer benchmark: opening a long run in the live viewer, seeking in it, and the size of its
HTML replay, each beside a naive baseline measured in the same run.

The trace: a synthetic 60 s TALOS run at 100 Hz (6001 ticks; 10 s with ``--quick``) in the
living room, written in the trace format (``taskmatrix.runtime.record``): every arm, torso
and head joint swinging within its limits, the base walking a circle, twelve 5 s tasks with
their messages. (Recording a real 60 s run would cost minutes of planning; what is measured
here does not depend on how the motion was made.)

Figures (seconds, milliseconds, bytes):

- ``open_cold_s``: ``taskmatrix view``'s work in a fresh Python process: imports, reading
  the trace, loading robot and scene, thinning the meshes, starting the server with
  everything sent and tick 0 shown. ``open_warm_s``: the same again in a process that has
  loaded the robot once (its URDF and meshes are cached in memory).
- ``seek_ms``: one move of the slider (median over random times): forward kinematics and
  one pose update per robot joint mesh. ``play_all_s``: every tick of the run in turn.
- ``baseline_*``: Pinocchio's ``ViserVisualizer`` used the plain way, measured the same way
  (cold in a fresh process, warm, seek, play): the URDF's visual model at full resolution
  (one viser mesh per geometry, loaded again from its file by trimesh), then ``display(q)``
  for a tick (forward kinematics, geometry placements, one update per geometry). No scene,
  no panel, no time slider: less than ours shows.
- ``html_bytes``: our replay page (``taskmatrix.viz.replay``): three.js inside it
  (``html_three_bytes``), the robot's meshes thinned to 25 000 triangles, and Pinocchio's
  pose of every robot geometry object at every tick (``html_tracks_bytes``: rounded to 2^-16,
  third differences, varints, deflated). ``html_write_s``: writing it from the trace
  directory, robot in memory; ``html_bake_s``: the part of that spent baking the poses
  (``forwardKinematics`` and ``updateGeometryPlacements`` at each tick, read out as
  quaternions). ``baseline_html_bytes``: the naive bake of the same run into a page:
  full-resolution meshes (float32 vertices, uint32 faces) and a pose per geometry per tick
  (float32 position and quaternion), base64, no three.js (the size is computed, no file
  written).

Without a browser connected (none is, here) messages are queued for nobody; what a browser
then takes to draw depends on its GPU, not on this code.

Run: ``taskmatrix bench viewer [--quick] [--json]`` (writes bench/results/viewer.json).
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from bench.common import format_table, write_result

ROBOT, SCENE = "talos", "living_room"

_COLD = r"""
import json, sys, time
t0 = time.perf_counter()
from taskmatrix.viz.playback import load_playback
from taskmatrix.viz.viewer import Viewer
t1 = time.perf_counter()
pb = load_playback(sys.argv[1])
t2 = time.perf_counter()
viewer = Viewer(pb)
t3 = time.perf_counter()
viewer.stop()
print(json.dumps({"imports_s": t1 - t0, "load_s": t2 - t1, "server_s": t3 - t2,
                  "total_s": t3 - t0}))
"""

_BASELINE_COLD = r"""
import json, sys, time
t0 = time.perf_counter()
sys.path.insert(0, sys.argv[2])
from bench.viewer import baseline_open
visualizer, server, record = baseline_open(sys.argv[1])
t1 = time.perf_counter()
server.stop()
print(json.dumps({"total_s": t1 - t0}))
"""


def synthetic_trace(directory: Path, seconds: float = 60.0, rate: float = 100.0) -> Path:
    """Write a trace directory of a busy TALOS run of ``seconds`` at ``rate`` Hz."""
    import pinocchio as pin

    from taskmatrix.robot.model import load_robot
    from taskmatrix.runtime.api import scene_path
    from taskmatrix.runtime.record import FORMAT, VERSION
    from taskmatrix.world.scene import load_scene

    robot = load_robot(ROBOT)
    scene_file = scene_path(SCENE)
    scene = load_scene(scene_file)
    model = robot.model
    times = np.arange(int(round(seconds * rate)) + 1) / rate
    rng = np.random.default_rng(0)
    q0 = robot.q_rest.copy()
    low, high = robot.lower, robot.upper
    q = np.repeat(q0[None], len(times), axis=0)
    names = list(robot.coordinate_names)
    for k, name in enumerate(names):
        if name.startswith(("arm_", "torso_", "head_", "gripper_")):
            span = 0.3 * np.minimum(high[k] - q0[k], q0[k] - low[k]).clip(0, 1.0)
            q[:, k] = q0[k] + span * np.sin(2 * np.pi * rng.uniform(0.05, 0.3) * times
                                            + rng.uniform(0, 6.3))
    if "base_x" in names:
        ix, iy, iyaw = names.index("base_x"), names.index("base_y"), names.index("base_yaw")
        phase = 2 * np.pi * times / max(seconds, 1e-9)
        q[:, ix], q[:, iy] = 0.5 * np.sin(phase) - 0.3, 0.5 - 0.5 * np.cos(phase)
        q[:, iyaw] = phase
    data = model.createData()
    frame_names = sorted(f"hand.{s}" for s in robot.hands) + ["head.view"]
    frame_ids = [robot.hands[n.split(".")[1]].grasp_frame_id for n in frame_names[:-1]]
    frame_ids.append(robot.head.view_frame_id)
    frames = np.zeros((len(times), len(frame_names), 4, 4))
    for i in range(len(times)):
        pin.framesForwardKinematics(model, data, q[i])
        for j, fid in enumerate(frame_ids):
            frames[i, j] = data.oMf[fid].homogeneous
    objects = list(scene.objects)
    poses = np.repeat(np.array([scene.objects[n].pose.matrix() for n in objects])[None],
                      len(times), axis=0)
    tasks, messages = [{"name": "busy", "task": "machine", "parent": None, "state": None,
                        "start": 0.0, "end": float(times[-1]), "duration": float(times[-1]),
                        "status": "task-complete", "reason": "", "params": {}}], []
    kinds = ["reach", "grasp", "position", "release", "fixate", "posture"]
    for k, start in enumerate(np.arange(0, seconds, 5.0)):
        end = min(start + 5.0, float(times[-1]))
        task = kinds[k % len(kinds)]
        name = f"busy/{task}_{k}"
        tasks.append({"name": name, "task": task, "parent": "busy", "state": f"{task}_{k}",
                      "start": float(start), "end": end, "duration": end - start,
                      "status": "task-complete", "reason": "",
                      "params": {"target": "ball"} if task == "reach" else {}})
        messages.append({"kind": "task-complete", "source": name, "time": end})
    messages.append({"kind": "task-complete", "source": "busy", "time": float(times[-1])})
    meta = {"format": FORMAT, "version": VERSION, "status": "complete", "robot": ROBOT,
            "robot_name": robot.name, "program": "synthetic busy run", "scene": str(scene_file),
            "seed": 0, "dt": 1 / rate, "reason": "", "simulated_s": float(times[-1]),
            "coordinates": names, "tasks": tasks, "messages": messages, "machine": None,
            "world": {}, "frames": frame_names, "objects": objects,
            "hands": sorted(robot.hands)}
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "trace.json").write_text(json.dumps(meta))
    np.savez_compressed(directory / "trace.npz", times=times, q=q, object_poses=poses,
                        frames=frames, held=np.full((len(times), len(robot.hands)), -1,
                                                    dtype=np.int32))
    return directory


def _open_cold(trace: Path, script: str = _COLD) -> dict[str, float]:
    root = Path(__file__).resolve().parents[1]
    out = subprocess.run([sys.executable, "-c", script, str(trace), str(root)],
                         capture_output=True, text=True, check=True, timeout=600)
    return json.loads(out.stdout.strip().splitlines()[-1])


def baseline_open(trace: Path | str) -> tuple[Any, Any, Any]:
    """Pinocchio's ViserVisualizer on the trace, the plain way: (visualizer, server, record)."""
    import pinocchio as pin
    import viser
    from pinocchio.visualize import ViserVisualizer

    from taskmatrix.robot.model import load_robot, pinocchio_quiet
    from taskmatrix.runtime.record import load_record

    record = load_record(trace)
    robot = load_robot(record.robot)
    with pinocchio_quiet():
        visual = pin.buildGeomFromUrdf(robot.model, str(robot.profile.urdf),
                                       pin.GeometryType.VISUAL,
                                       package_dirs=list(robot.profile.package_dirs))
    visualizer = ViserVisualizer(robot.model, robot.collision_model, visual)
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    visualizer.initViewer(viewer=server, open=False)
    visualizer.loadViewerModel()
    visualizer.display(record.q[0])
    return visualizer, server, record


def _ours(trace: Path, seeks: int) -> dict[str, Any]:
    from taskmatrix.viz.playback import load_playback
    from taskmatrix.viz.viewer import Viewer

    load_playback(trace)  # the robot and its meshes now in memory
    t0 = time.perf_counter()
    viewer = Viewer(load_playback(trace))
    open_warm = time.perf_counter() - t0
    pb = viewer.playback
    rng = np.random.default_rng(1)
    try:
        samples = []
        for t in rng.uniform(0, pb.duration, seeks):
            s = time.perf_counter()
            viewer.set_time(float(t))
            samples.append(time.perf_counter() - s)
        s = time.perf_counter()
        for t in pb.times:
            viewer.set_time(float(t))
        play_all = time.perf_counter() - s
    finally:
        viewer.stop()
    return {"open_warm_s": open_warm, "seek_ms": 1e3 * float(np.median(samples)),
            "play_all_s": play_all, "triangles": sum(link.mesh.n_triangles
                                                     for link in pb.links),
            "ticks": pb.n_ticks}


def _baseline(trace: Path, seeks: int) -> dict[str, Any]:
    baseline_open(trace)[1].stop()  # the robot in memory, as for ours
    t0 = time.perf_counter()
    visualizer, server, record = baseline_open(trace)
    open_warm = time.perf_counter() - t0
    rng = np.random.default_rng(1)
    try:
        samples = []
        for i in rng.integers(0, len(record.q), seeks):
            s = time.perf_counter()
            visualizer.display(record.q[i])
            samples.append(time.perf_counter() - s)
        s = time.perf_counter()
        for qi in record.q:
            visualizer.display(qi)
        play_all = time.perf_counter() - s
    finally:
        server.stop()
    visual = visualizer.visual_model
    triangles = sum(int(getattr(g.geometry, "num_tris", 0)) for g in visual.geometryObjects)
    return {"baseline_open_warm_s": open_warm,
            "baseline_seek_ms": 1e3 * float(np.median(samples)),
            "baseline_play_all_s": play_all, "baseline_triangles": triangles,
            "_visual": visual}


def _naive_html_bytes(visual: Any, ticks: int) -> int:
    vertices = faces = 0
    for g in visual.geometryObjects:
        vertices += int(getattr(g.geometry, "num_vertices", 0))
        faces += int(getattr(g.geometry, "num_tris", 0))
    raw = vertices * 3 * 4 + faces * 3 * 4 + ticks * len(visual.geometryObjects) * 7 * 4
    return int(np.ceil(raw / 3) * 4)  # base64


def _html(trace: Path) -> dict[str, Any]:
    from taskmatrix.viz.playback import load_playback
    from taskmatrix.viz.replay import (
        REPLAY_TRIANGLES,
        replay_data,
        robot_poses,
        three_library,
        write_replay,
    )

    t0 = time.perf_counter()
    path = write_replay(trace)
    write_s = time.perf_counter() - t0
    playback = load_playback(trace, max_triangles=REPLAY_TRIANGLES)
    t0 = time.perf_counter()
    robot = robot_poses(playback)
    bake_s = time.perf_counter() - t0
    tracks = replay_data(playback, robot)["tracks"]
    return {"html_write_s": write_s, "html_bake_s": bake_s, "html_bytes": path.stat().st_size,
            "html_three_bytes": len(three_library()),
            "html_tracks_bytes": len(json.dumps(tracks, separators=(",", ":")))}


def run(quick: bool = False) -> dict[str, Any]:
    """Measure; return the figures."""
    seconds = 10.0 if quick else 60.0
    seeks = 50 if quick else 200
    with tempfile.TemporaryDirectory(prefix="taskmatrix-bench-viewer-") as tmp:
        trace = synthetic_trace(Path(tmp) / "trace", seconds=seconds)
        cold = _open_cold(trace)
        figures: dict[str, Any] = {"simulated_s": seconds, "open_cold_s": cold["total_s"],
                                   "open_cold_imports_s": cold["imports_s"],
                                   "open_cold_load_s": cold["load_s"],
                                   "open_cold_server_s": cold["server_s"]}
        figures |= _ours(trace, seeks)
        figures["baseline_open_cold_s"] = _open_cold(trace, _BASELINE_COLD)["total_s"]
        baseline = _baseline(trace, seeks)
        visual = baseline.pop("_visual")
        figures |= baseline
        figures |= _html(trace)
        figures["baseline_html_bytes"] = _naive_html_bytes(visual, figures["ticks"])
    figures = {k: round(v, 4) if isinstance(v, float) else v for k, v in figures.items()}
    return {"robots": {ROBOT: figures}, "target": {"open_s": 5.0}}


if __name__ == "__main__":
    result = run(quick="--quick" in sys.argv)
    print(f"written to {write_result('viewer', result)}\n{format_table(result)}")
