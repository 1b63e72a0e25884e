"""The offline replay: one self-contained HTML file that shows a recorded run.

The page opens from disk in a browser (``file://``) with no server and no network. It draws
with three.js (vendored in ``static/``, version :data:`THREE_VERSION`, MIT licence; see
``static/README.md``), which is inside the page, deflated, with the run's data and the page's
own player (``static/replay.js``). The JavaScript does no kinematics: every pose it draws was
computed here, by Pinocchio.

What the data holds, and how it is kept small:

- the robot's geometry objects (its visual model, or its collision model when the URDF's
  visual meshes cannot be read: :func:`~taskmatrix.viz.geometry.visual_model`), one mesh each
  in the object's own frame, thinned (25 000 triangles for the whole robot by default),
  vertices quantised to 16 bits within each mesh's box;
- one pose track per robot geometry object: Pinocchio's ``oMg`` at every recorded tick
  (``forwardKinematics`` then ``updateGeometryPlacements`` on the recorded configuration,
  :func:`bake_robot_poses`), and one per scene body that moves (held objects, agents);
- scene bodies that never move, with one pose;
- states (task instances with start, end, status), messages, targets and hand paths (their
  points float32).

A pose is a position and a unit quaternion, ``(x, y, z, qx, qy, qz, qw)`` (three.js's and
Pinocchio's order). Tracks are coded by :func:`encode_tracks`: every number rounded to a
multiple of :data:`POSE_STEP` (2^-16, about 15 micrometres: an error of 8 micrometres, or 8e-6
of a quaternion component, at most), repeated series of those integers stored once, third
differences along time, zigzag variable-length bytes, series by series, deflated: a still
robot costs a byte per number and tick before deflate, and next to nothing after. Binary
arrays are base64 in the page; the page inflates them with the browser's
``DecompressionStream``. The vacuum demo on TALOS (10 s) makes about 600 kB, 250 kB of it
three.js; ``taskmatrix bench viewer`` measures a busy 60 s TALOS run (``html_bytes``) and the
time Pinocchio takes to bake its poses.
"""

from __future__ import annotations

import base64
import functools
import json
import re
import zlib
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from taskmatrix.errors import TaskMatrixError
from taskmatrix.viz.geometry import GeometryMesh, TriMesh, robot_geometry_meshes
from taskmatrix.viz.playback import Playback, load_playback

REPLAY_TRIANGLES = 25000
"""Triangle budget of the robot in the HTML replay."""

POSE_STEP = 2.0 ** -16
"""Every number of a pose track is a multiple of this (metres, or quaternion units)."""

TRACK_ORDER = 3
"""Pose tracks are stored as differences of this order over time: planned motions have
piecewise-constant accelerations, so their third differences are mostly rounding noise."""

THREE_VERSION = "0.185.1"
"""The vendored three.js (npm ``three``; ``static/three.core.min.js`` and
``static/three.module.min.js``): the newest release that ships minified builds."""

_THREE_FILES = ("three.core.min.js", "three.module.min.js")


class ReplayDataError(TaskMatrixError):
    """A replay page's data that cannot be decoded (not written by this module)."""


def _blob(array: np.ndarray, dtype: str) -> dict[str, str]:
    raw = np.ascontiguousarray(array, dtype=np.dtype(dtype).newbyteorder("<")).tobytes()
    return {"dtype": dtype, "data": _deflate64(raw)}


def _deflate64(raw: bytes, level: int = 9) -> str:
    return base64.b64encode(zlib.compress(raw, level)).decode("ascii")


# -- poses ----------------------------------------------------------------------------------

def quaternions_xyzw(R: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(x, y, z, w)`` of rotation matrices ``R`` (..., 3, 3): SciPy's order."""
    m = np.asarray(R, dtype=float)
    flat = Rotation.from_matrix(m.reshape(-1, 3, 3), assume_valid=True).as_quat()
    return flat.reshape(*m.shape[:-2], 4)


def poses_of_matrices(T: np.ndarray) -> np.ndarray:
    """Poses ``(x, y, z, qx, qy, qz, qw)`` of homogeneous matrices ``T`` (..., 4, 4)."""
    T = np.asarray(T, dtype=float)
    return np.concatenate([T[..., :3, 3], quaternions_xyzw(T[..., :3, :3])], axis=-1)


def bake_robot_poses(robot: Any, geometry_model: Any, indices: list[int],
                     q: np.ndarray) -> np.ndarray:
    """Pinocchio's world placements ``oMg`` of some geometry objects at every configuration.

    Args:
        robot: the robot (its Pinocchio ``model``).
        geometry_model: the geometry model the objects belong to.
        indices: the objects' indices in ``geometry_model``.
        q: configurations, shape (T, nq).

    Returns:
        Poses ``(x, y, z, qx, qy, qz, qw)``, shape (len(indices), T, 7).
    """
    import pinocchio as pin

    model = robot.model
    data, geometry_data = model.createData(), geometry_model.createData()
    q = np.asarray(q, dtype=float)
    out = np.empty((len(q), geometry_model.ngeoms, 4, 4))
    for t in range(len(q)):
        pin.forwardKinematics(model, data, q[t])
        pin.updateGeometryPlacements(model, data, geometry_model, geometry_data)
        out[t] = [placement.homogeneous for placement in geometry_data.oMg]
    return poses_of_matrices(out[:, list(indices)]).transpose(1, 0, 2)


def robot_poses(playback: Playback, max_triangles: int = REPLAY_TRIANGLES
                ) -> tuple[list[GeometryMesh], np.ndarray, str]:
    """The robot's meshes as the page draws them, their poses at every tick (G, T, 7), and
    the geometry model they come from (``"visual"`` or ``"collision"``).
    """
    geometry_model, meshes, kind = robot_geometry_meshes(playback.robot, max_triangles)
    poses = bake_robot_poses(playback.robot, geometry_model, [g.index for g in meshes],
                             playback.record.q)
    return meshes, poses, kind


def _zigzag_varint(values: np.ndarray) -> bytes:
    """Signed integers as zigzag LEB128 bytes (7 bits a byte, high bit: more follow)."""
    v = np.asarray(values, dtype=np.int64).reshape(-1)
    z = ((v << 1) ^ (v >> 63)).view(np.uint64)
    n_bytes = np.ones(len(z), dtype=np.int64)
    rest = z >> np.uint64(7)
    while rest.any():
        n_bytes += rest > 0
        rest >>= np.uint64(7)
    width = int(n_bytes.max(initial=1))
    place = np.arange(width)
    digits = ((z[:, None] >> (np.uint64(7) * place.astype(np.uint64))) & np.uint64(127)
              ).astype(np.uint8)
    digits[place[None, :] < n_bytes[:, None] - 1] |= 128
    return digits[place[None, :] < n_bytes[:, None]].tobytes()


def _zigzag_unvarint(data: bytes) -> np.ndarray:
    b = np.frombuffer(data, dtype=np.uint8)
    if len(b) and b[-1] >= 128:
        raise ReplayDataError("pose track data ends in the middle of a number")
    ends = np.flatnonzero(b < 128)
    starts = np.concatenate([[0], ends[:-1] + 1]).astype(np.int64)
    if not len(ends):
        return np.zeros(0, dtype=np.int64)
    owner = np.repeat(np.arange(len(ends)), ends - starts + 1)
    place = (np.arange(len(b)) - starts[owner]).astype(np.uint64)
    z = np.bitwise_or.reduceat((b & 127).astype(np.uint64) << (np.uint64(7) * place), starts)
    return (z >> np.uint64(1)).astype(np.int64) ^ -(z & np.uint64(1)).astype(np.int64)


def encode_tracks(poses: np.ndarray) -> dict[str, Any]:
    """Pose tracks (K, T, 7) as the page reads them (see the module's docstring).

    Quaternions are first given the sign that keeps each track continuous (q and -q are the
    same rotation). Each of the K x 7 columns (one number of one track over time) becomes the
    integers ``n[t] = round(pose[t] / step)``; a column equal to an earlier one is stored once
    (``columns[7 k + c]`` is the stored column of number ``c`` of track ``k``: objects on one
    joint often turn together). A stored column is its :data:`TRACK_ORDER`-th differences over
    time, and the page rebuilds it by as many running sums.
    """
    p = np.array(poses, dtype=float)
    if p.ndim != 3 or p.shape[2] != 7 or not np.isfinite(p).all():
        raise ValueError(f"pose tracks must be finite, shape (K, T, 7), not {p.shape}")
    quat = p[:, :, 3:]
    same_side = np.ones(quat.shape[:2])
    same_side[:, 1:] = np.where((quat[:, 1:] * quat[:, :-1]).sum(axis=2) < 0, -1.0, 1.0)
    quat *= np.cumprod(same_side, axis=1)[:, :, None]
    n = np.rint(p / POSE_STEP).astype(np.int64).transpose(0, 2, 1).reshape(-1, p.shape[1])
    stored: dict[bytes, int] = {}  # a column's integers -> its place among the stored ones
    firsts: list[int] = []
    columns: list[int] = []
    for i, column in enumerate(n):
        key = column.tobytes()
        if key not in stored:
            stored[key] = len(firsts)
            firsts.append(i)
        columns.append(stored[key])
    differences = n[firsts]
    for _ in range(TRACK_ORDER):
        differences = np.diff(differences, axis=1, prepend=0)
    return {"n": int(p.shape[0]), "ticks": int(p.shape[1]), "step": POSE_STEP,
            "order": TRACK_ORDER, "columns": columns,
            "data": _deflate64(_zigzag_varint(differences), 6)}  # 9: 9 % less, 7 x the time


def decode_tracks(encoded: dict[str, Any]) -> np.ndarray:
    """The inverse of :func:`encode_tracks` (what the page does), shape (K, T, 7)."""
    k, t = int(encoded["n"]), int(encoded["ticks"])
    columns = np.asarray(encoded["columns"], dtype=np.int64)
    n_stored = int(columns.max(initial=-1)) + 1
    try:
        differences = _zigzag_unvarint(zlib.decompress(base64.b64decode(encoded["data"])))
    except (ValueError, zlib.error) as exc:
        raise ReplayDataError(f"pose tracks cannot be decoded: {exc}") from exc
    if len(columns) != 7 * k or len(differences) != n_stored * t:
        raise ReplayDataError(f"pose tracks hold {len(differences)} numbers in "
                              f"{len(columns)} columns, not {k} tracks x 7 x {t} ticks")
    n = differences.reshape(n_stored, t)
    for _ in range(int(encoded["order"])):
        n = np.cumsum(n, axis=1)
    return (n[columns] * float(encoded["step"])).reshape(k, 7, t).transpose(0, 2, 1)


def _body_track(poses: np.ndarray) -> tuple[np.ndarray, list[list[int]]]:
    """Poses (T, 7) of a body's matrices (T, 4, 4), and the tick ranges ``[first, last]``
    where it is removed (NaN): there it keeps the nearest pose it had, to code cheaply.
    """
    missing = np.isnan(poses).any(axis=(1, 2))
    out = np.zeros((len(poses), 7))
    out[:, 6] = 1.0
    if (~missing).any():
        good = np.flatnonzero(~missing)
        nearest = good[np.clip(np.searchsorted(good, np.arange(len(poses))), 0, len(good) - 1)]
        out = poses_of_matrices(poses[nearest])
    hidden: list[list[int]] = []
    edges = np.flatnonzero(np.diff(np.concatenate([[0], missing.astype(np.int8), [0]])))
    for first, end in zip(edges[::2], edges[1::2], strict=True):
        hidden.append([int(first), int(end) - 1])
    return out, hidden


# -- the page's data ------------------------------------------------------------------------

def _mesh(mesh: TriMesh) -> dict[str, Any]:
    v = mesh.vertices.astype(float)
    low, high = v.min(axis=0), v.max(axis=0)
    span = np.where(high - low > 0, high - low, 1.0)
    quantised = np.rint((v - low) / span * 65535).astype(np.uint16)
    faces_dtype = "uint16" if len(v) < 65536 else "uint32"
    return {"vertices": _blob(quantised, "uint16"), "lo": low.tolist(),
            "hi": (low + span).tolist(), "faces": _blob(mesh.faces, faces_dtype),
            "color": [round(float(c), 4) for c in mesh.color]}


def _pose_list(pose: np.ndarray) -> list[float]:
    return [round(float(x), 9) for x in pose]


def replay_data(playback: Playback, robot: tuple[list[GeometryMesh], np.ndarray, str] | None
                = None) -> dict[str, Any]:
    """The JSON document the page reads (see the module's docstring).

    ``robot`` is :func:`robot_poses` of the playback, computed here when not given.
    """
    pb = playback
    record = pb.record
    meshes, robot_tracks, source = robot_poses(pb) if robot is None else robot
    tracks = [robot_tracks]
    geometries = [{"name": g.name, "joint": g.joint, "track": k, "mesh": _mesh(g.mesh)}
                  for k, g in enumerate(meshes)]
    bodies = []
    for body in pb.bodies:
        entry: dict[str, Any] = {"name": body.name, "kind": body.kind,
                                 "mesh": _mesh(body.mesh) if len(body.mesh.faces) else None}
        T0 = body.pose(0)
        if body.moves:
            track, hidden = _body_track(body.poses)
            entry["track"] = len(meshes) + len(tracks) - 1
            entry["hidden"] = hidden
            tracks.append(track[None])
        elif T0 is not None:
            entry["pose"] = _pose_list(poses_of_matrices(T0))
        if T0 is not None and len(body.mesh.vertices):
            v = body.mesh.vertices.astype(float) @ T0[:3, :3].T + T0[:3, 3]
            entry["lo"], entry["hi"] = v.min(axis=0).tolist(), v.max(axis=0).tolist()
        bodies.append(entry)
    boxes = pb.fixture_boxes()
    if boxes:
        low = np.min([b[1] for b in boxes], axis=0)[:2]
        high = np.max([b[2] for b in boxes], axis=0)[:2]
    else:
        low, high = np.array([-3.0, -3.0]), np.array([3.0, 3.0])
    view = pb.view(0)
    return {
        "format": "taskmatrix-replay", "version": 2,
        "times": _blob(record.times, "float32"),
        "tracks": encode_tracks(np.concatenate(tracks, axis=0)),
        "robot": {"source": source, "geometries": geometries},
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
                   "points": _blob(p.points, "float32")} for p in pb.paths],
        "view": {"eye": view.eye.tolist(), "target": view.target.tolist(),
                 "fov": view.fov_deg},
    }


# -- the page -------------------------------------------------------------------------------

def _static_bytes(name: str) -> bytes:
    return resources.files("taskmatrix.viz").joinpath("static", name).read_bytes()


def _static(name: str) -> str:
    return _static_bytes(name).decode("utf-8")


@functools.cache
def three_library() -> str:
    """The vendored three.js as the page carries it: JSON of its version and its two module
    files, each deflated and base64-encoded (the page imports them from blob URLs).
    """
    files = {name: _static_bytes(name) for name in _THREE_FILES}
    revision = THREE_VERSION.split(".")[1]
    if f'="{revision}"'.encode() not in files["three.core.min.js"][:400]:
        raise ValueError(f"static/three.core.min.js is not three.js {THREE_VERSION}")
    return json.dumps({"version": THREE_VERSION,
                       "core": _deflate64(files["three.core.min.js"]),
                       "module": _deflate64(files["three.module.min.js"])})


def _escape(text: str) -> str:
    return (text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            .replace('"', "&quot;"))


def render_html(playback: Playback,
                robot: tuple[list[GeometryMesh], np.ndarray, str] | None = None) -> str:
    """The replay page of ``playback``, as text (``robot``: see :func:`replay_data`)."""
    meta = playback.record.meta
    data = json.dumps(replay_data(playback, robot), separators=(",", ":")).replace("</", "<\\/")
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
        "THREE": three_library(),
        "SCRIPT": script,
    }
    return re.sub(r"__([A-Z]+)__", lambda m: values.get(m.group(1), m.group(0)),
                  _static("replay.html"))


def write_html(playback: Playback, path: str | Path,
               robot: tuple[list[GeometryMesh], np.ndarray, str] | None = None) -> Path:
    """Write the replay page of ``playback`` to ``path`` (written whole, then renamed)."""
    target = Path(path)
    tmp = target.with_name(f".{target.name}.tmp")
    tmp.write_text(render_html(playback, robot), encoding="utf-8")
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
