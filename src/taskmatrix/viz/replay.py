"""The offline replay: one self-contained HTML file that shows a recorded run.

The page opens from disk in a browser (``file://``) with no server and no network: its
renderer (``static/replay.js``, a small WebGL2 program written for this project) and the
run's data are inside it. What the data holds, and how it is kept small:

- the robot's kinematic tree (:func:`~taskmatrix.viz.kinematics.joint_chain`) and its link
  meshes, thinned (25 000 triangles for the whole robot by default), vertices quantised to
  16 bits within each mesh's box; the page computes link poses by forward kinematics;
- the recorded configurations, quantised to 16 bits per coordinate over its recorded range
  (0.1 mrad for a joint that turns through 6 rad), delta-coded along time and deflated;
- scene bodies: a pose for those that never move, position and quaternion per tick (NaN
  while removed) for those that do;
- states (task instances with start, end, status), messages, targets and hand paths.

Binary arrays are deflated and base64-encoded; the page inflates them with the browser's
``DecompressionStream``. A 60 s TALOS run at 100 Hz makes a file of well under 1 MB
(``taskmatrix bench viewer`` measures it).
"""

from __future__ import annotations

import base64
import json
import re
import zlib
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from taskmatrix.viz.geometry import TriMesh
from taskmatrix.viz.kinematics import joint_chain
from taskmatrix.viz.playback import Playback, load_playback
from taskmatrix.viz.viewer import quaternion_wxyz

REPLAY_TRIANGLES = 25000
"""Triangle budget of the robot in the HTML replay."""


def _blob(array: np.ndarray, dtype: str) -> dict[str, str]:
    raw = np.ascontiguousarray(array, dtype=np.dtype(dtype).newbyteorder("<")).tobytes()
    return {"dtype": dtype, "data": base64.b64encode(zlib.compress(raw, 9)).decode("ascii")}


def encode_configurations(q: np.ndarray) -> dict[str, Any]:
    """Configurations (T, nq) as 16-bit steps over each column's range, delta-coded in time.

    The page rebuilds ``q[t, k] = min[k] + scale[k] * (running sum of the steps, mod 2^16)``.
    """
    q = np.asarray(q, dtype=float)
    low, high = q.min(axis=0), q.max(axis=0)
    scale = (high - low) / 65535.0
    safe = np.where(scale > 0, scale, 1.0)
    steps = np.rint((q - low) / safe).astype(np.int64).clip(0, 65535)
    steps[:, scale == 0] = 0
    deltas = np.diff(steps, axis=0, prepend=np.zeros((1, q.shape[1]), dtype=np.int64)) % 65536
    return {"n": int(q.shape[1]), "min": low.tolist(), "scale": scale.tolist(),
            "blob": _blob(deltas.astype(np.uint16), "uint16")}


def decode_configurations(encoded: dict[str, Any]) -> np.ndarray:
    """The inverse of :func:`encode_configurations` (what the page does), shape (T, nq)."""
    data = zlib.decompress(base64.b64decode(encoded["blob"]["data"]))
    deltas = np.frombuffer(data, dtype="<u2").reshape(-1, encoded["n"]).astype(np.int64)
    steps = np.cumsum(deltas, axis=0) % 65536
    return np.asarray(encoded["min"]) + np.asarray(encoded["scale"]) * steps


def _mesh(mesh: TriMesh) -> dict[str, Any]:
    v = mesh.vertices.astype(float)
    low, high = v.min(axis=0), v.max(axis=0)
    span = np.where(high - low > 0, high - low, 1.0)
    quantised = np.rint((v - low) / span * 65535).astype(np.uint16)
    faces_dtype = "uint16" if len(v) < 65536 else "uint32"
    return {"vertices": _blob(quantised, "uint16"), "lo": low.tolist(),
            "hi": (low + span).tolist(), "faces": _blob(mesh.faces, faces_dtype),
            "color": [round(float(c), 4) for c in mesh.color]}


def _track(poses: np.ndarray) -> np.ndarray:
    out = np.full((len(poses), 7), np.nan, dtype=np.float32)
    for i, T in enumerate(poses):
        if not np.isnan(T).any():
            out[i, :3] = T[:3, 3]
            out[i, 3:] = quaternion_wxyz(T[:3, :3])
    return out


def replay_data(playback: Playback) -> dict[str, Any]:
    """The JSON document the page reads (see the module's docstring)."""
    pb = playback
    record = pb.record
    meshes: list[dict[str, Any]] = []
    for link in pb.links:
        meshes.append({**_mesh(link.mesh), "joint": link.joint})
    bodies = []
    for k, body in enumerate(pb.bodies):
        entry: dict[str, Any] = {"name": body.name, "kind": body.kind}
        T0 = body.pose(0)
        if body.moves:
            entry["track"] = _blob(_track(body.poses), "float32")
        elif T0 is not None:
            entry["pose"] = T0.reshape(-1).tolist()
        if T0 is not None and len(body.mesh.vertices):
            v = body.mesh.vertices.astype(float) @ T0[:3, :3].T + T0[:3, 3]
            entry["lo"], entry["hi"] = v.min(axis=0).tolist(), v.max(axis=0).tolist()
        bodies.append(entry)
        if len(body.mesh.faces):
            meshes.append({**_mesh(body.mesh), "body": k})
    boxes = pb.fixture_boxes()
    if boxes:
        low = np.min([b[1] for b in boxes], axis=0)[:2]
        high = np.max([b[2] for b in boxes], axis=0)[:2]
    else:
        low, high = np.array([-3.0, -3.0]), np.array([3.0, 3.0])
    view = pb.view(0)
    return {
        "format": "taskmatrix-replay", "version": 1,
        "times": _blob(record.times, "float32"),
        "q": encode_configurations(record.q),
        "joints": joint_chain(pb.robot.model),
        "meshes": meshes,
        "bodies": bodies,
        "floor": [low.tolist(), high.tolist()],
        "states": [{"name": s.name, "label": s.label, "task": s.task, "depth": s.depth,
                    "start": s.start, "end": s.end, "status": s.status, "reason": s.reason}
                   for s in pb.states],
        "messages": [{k: m.get(k) for k in ("kind", "source", "time", "reason") if k in m}
                     for m in record.meta.get("messages", [])],
        "targets": [{"label": t.label, "task": t.task, "position": t.position.tolist(),
                     "start": t.start, "end": t.end} for t in pb.targets],
        "paths": [{"task": p.task, "side": p.side, "start": p.start, "end": p.end,
                   "points": np.round(p.points, 4).tolist()} for p in pb.paths],
        "view": {"eye": view.eye.tolist(), "target": view.target.tolist(),
                 "fov": view.fov_deg},
    }


def _static(name: str) -> str:
    return resources.files("taskmatrix.viz").joinpath("static", name).read_text(encoding="utf-8")


def _escape(text: str) -> str:
    return (text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            .replace('"', "&quot;"))


def render_html(playback: Playback) -> str:
    """The replay page of ``playback``, as text."""
    meta = playback.record.meta
    data = json.dumps(replay_data(playback), separators=(",", ":")).replace("</", "<\\/")
    script = _static("replay.js")
    if re.search(r"</script", script, re.IGNORECASE):
        raise ValueError("replay.js must not contain a closing script tag")
    status = str(meta.get("status", ""))
    reason = str(meta.get("reason") or "")
    values = {
        "TITLE": _escape(f"taskmatrix replay: {Path(str(meta.get('program', ''))).stem}"),
        "PROGRAM": _escape(str(meta.get("program", ""))),
        "ROBOT": _escape(playback.robot.name),
        "SCENE": _escape(Path(str(meta.get("scene", ""))).stem),
        "STATUS": _escape(status),
        "REASON": _escape(f"({reason})" if reason else ""),
        "DATA": data,
        "SCRIPT": script,
    }
    return re.sub(r"__([A-Z]+)__", lambda m: values.get(m.group(1), m.group(0)),
                  _static("replay.html"))


def write_html(playback: Playback, path: str | Path) -> Path:
    """Write the replay page of ``playback`` to ``path`` (written whole, then renamed)."""
    target = Path(path)
    tmp = target.with_name(f".{target.name}.tmp")
    tmp.write_text(render_html(playback), encoding="utf-8")
    tmp.replace(target)
    return target


def write_replay(record_dir: str | Path, path: str | Path | None = None) -> Path:
    """Write ``replay.html`` into the trace directory (or to ``path``); return its path.

    Raises:
        TraceError: the directory is missing or corrupt, or its robot or scene cannot be
            loaded.
    """
    playback = load_playback(record_dir, max_triangles=REPLAY_TRIANGLES)
    return write_html(playback, Path(record_dir) / "replay.html" if path is None else path)
