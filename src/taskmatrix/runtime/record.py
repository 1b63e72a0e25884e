"""Trace directories: a run written to disk (``taskmatrix run ... --record DIR``) and read back.

A trace directory holds two files:

- ``trace.json``: ``format`` (``taskmatrix-trace``), ``version``, ``robot`` (the name or
  profile path it was loaded from), ``scene`` (the scene file's path), ``program``,
  ``seed``, ``dt``, ``status``, ``reason``, ``kind`` (the kind of the run's failure, null
  when it completed), ``simulated_s``, ``wall_s``, ``coordinates``, ``tasks`` (one per
  task instance: ``name``, ``task``, ``parent``, ``state``, ``start``, ``end``,
  ``status``, ``reason``, ``kind``, ``params``), ``messages``, ``machine`` (the machine's
  description, or null), ``world`` (the final summary), ``frames``, ``objects``, ``hands``;
- ``trace.npz``: ``times`` (T,), ``q`` (T, nq), ``object_poses`` (T, n_objects, 4, 4; NaN
  while an object is removed), ``frames`` (T, n_frames, 4, 4), ``held`` (T, n_hands: the
  index of the held object in ``objects``, or -1).

The directory is written to a temporary sibling and renamed into place, so an interrupted
write leaves nothing half-written. Reading checks both files and raises
:class:`TraceError` naming the file and what is wrong.
"""

from __future__ import annotations

import json
import shutil
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from taskmatrix.errors import InputError
from taskmatrix.runtime.executor import Trace

FORMAT = "taskmatrix-trace"
VERSION = 1
ARRAYS = ("times", "q", "object_poses", "frames", "held")


class TraceError(InputError):
    """A trace directory that is missing, incomplete or corrupt."""


@dataclass
class Record:
    """A trace directory read back: ``meta`` (trace.json) and the per-tick arrays."""

    path: Path
    meta: dict[str, Any]
    times: np.ndarray
    q: np.ndarray
    object_poses: np.ndarray
    frames: np.ndarray
    held: np.ndarray

    @property
    def objects(self) -> list[str]:
        """Object names, in the order of ``object_poses``'s second axis."""
        return list(self.meta["objects"])

    @property
    def frame_names(self) -> list[str]:
        """Frame names (``hand.left``, ``hand.right``, ``head.view``), as in ``frames``."""
        return list(self.meta["frames"])

    @property
    def hands(self) -> list[str]:
        """Hand sides, in the order of ``held``'s second axis."""
        return list(self.meta["hands"])

    @property
    def tasks(self) -> list[dict[str, Any]]:
        """One entry per task instance, in the order they started."""
        return list(self.meta["tasks"])

    @property
    def robot(self) -> str:
        """The robot's name or profile path, as given to the run."""
        return str(self.meta["robot"])

    @property
    def scene(self) -> str:
        """The scene file's path."""
        return str(self.meta["scene"])

    def frame(self, name: str) -> np.ndarray:
        """(T, 4, 4) poses of frame ``name``; a TraceError names the known frames."""
        if name not in self.meta["frames"]:
            raise TraceError(f"the trace has no frame '{name}'; its frames: "
                             f"{', '.join(self.meta['frames'])}", file=self.path / "trace.json")
        return self.frames[:, self.frame_names.index(name)]

    def object_pose(self, name: str) -> np.ndarray:
        """(T, 4, 4) poses of object ``name`` (NaN while removed)."""
        if name not in self.meta["objects"]:
            raise TraceError(f"the trace has no object '{name}'", file=self.path / "trace.json")
        return self.object_poses[:, self.objects.index(name)]

    def index_at(self, t: float) -> int:
        """The tick at or just before simulated time ``t``."""
        return int(np.clip(np.searchsorted(self.times, t + 1e-9) - 1, 0, len(self.times) - 1))


def trace_arrays(trace: Trace, objects: list[str], hands: list[str]) -> dict[str, np.ndarray]:
    """The per-tick arrays of a trace, in the layout of ``trace.npz``."""
    frame_names = sorted({n for f in trace.frames for n in f})
    T = len(trace.times)
    poses = np.full((T, len(objects), 4, 4), np.nan)
    for i, tick in enumerate(trace.object_poses):
        for j, name in enumerate(objects):
            if name in tick:
                poses[i, j] = tick[name]
    frames = np.full((T, len(frame_names), 4, 4), np.nan)
    for i, frame_tick in enumerate(trace.frames):
        for j, name in enumerate(frame_names):
            if name in frame_tick:
                frames[i, j] = frame_tick[name]
    held = np.full((T, len(hands)), -1, dtype=np.int32)
    index = {n: j for j, n in enumerate(objects)}
    for i, held_tick in enumerate(trace.held):
        for k, side in enumerate(hands):
            if side in held_tick:
                held[i, k] = index.get(held_tick[side], -1)
    return {"times": np.asarray(trace.times, dtype=float),
            "q": np.asarray(trace.configurations, dtype=float).reshape(T, -1),
            "object_poses": poses, "frames": frames, "held": held,
            "frame_names": np.asarray(frame_names)}


def task_entries(trace: Trace) -> list[dict[str, Any]]:
    """One JSON-friendly entry per task instance, in the order they started."""
    out = []
    for t in trace.timings.values():
        state = t.name.rsplit("/", 1)[-1].split("#")[0] if t.parent else None
        out.append({"name": t.name, "task": t.task, "parent": t.parent, "state": state,
                    "start": round(t.start, 6),
                    "end": None if t.end is None else round(t.end, 6),
                    "duration": round(t.duration, 6), "status": t.status,
                    "reason": t.reason, "kind": None if t.kind is None else str(t.kind),
                    "causes": list(t.causes),
                    "planning": [[round(a, 6), round(b, 6)] for a, b in t.planning],
                    "params": _plain(t.params)})
    return out


def _plain(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def save_record(directory: str | Path, trace: Trace, meta: dict[str, Any], *,
                objects: list[str], hands: list[str]) -> Path:
    """Write ``trace`` and ``meta`` (the run's description: robot, scene, status, …) as a
    trace directory; an existing directory is replaced only once the new one is complete.
    """
    target = Path(directory)
    arrays = trace_arrays(trace, objects, hands)
    frame_names = [str(x) for x in arrays.pop("frame_names")]
    payload = {"format": FORMAT, "version": VERSION, **_plain(meta),
               "coordinates": list(trace.coordinate_names),
               "tasks": task_entries(trace),
               "messages": [m.to_dict() for m in trace.messages],
               "frames": frame_names, "objects": list(objects), "hands": list(hands)}
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.", dir=target.parent))
    try:
        (tmp / "trace.json").write_text(json.dumps(payload, indent=1) + "\n")
        np.savez_compressed(tmp / "trace.npz", **arrays)  # type: ignore[arg-type]
        if target.exists():
            if not (target / "trace.json").exists() and any(target.iterdir()):
                raise TraceError("exists and is not a trace directory: not replaced",
                                 file=target)
            shutil.rmtree(target)
        tmp.chmod(0o755)
        tmp.rename(target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return target


def load_record(directory: str | Path) -> Record:
    """Read a trace directory; a missing or corrupt one is a TraceError naming the file."""
    d = Path(directory)
    if not d.exists():
        raise TraceError("no such trace directory", file=d)
    if not d.is_dir():
        raise TraceError("is not a directory (a trace is a directory with trace.json and "
                         "trace.npz)", file=d)
    meta_path, arrays_path = d / "trace.json", d / "trace.npz"
    for p in (meta_path, arrays_path):
        if not p.is_file():
            raise TraceError(f"the trace directory has no {p.name}", file=d)
    try:
        meta = json.loads(meta_path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise TraceError(f"not valid JSON: {exc}", file=meta_path) from exc
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise TraceError(f"not a taskmatrix trace (no \"format\": \"{FORMAT}\")",
                         file=meta_path)
    if meta.get("version") != VERSION:
        raise TraceError(f"trace version {meta.get('version')!r}; this taskmatrix reads "
                         f"version {VERSION}", file=meta_path)
    for key in ("robot", "scene", "coordinates", "tasks", "messages", "frames", "objects",
                "hands"):
        if key not in meta:
            raise TraceError(f"missing field '{key}'", file=meta_path, field=key)
    try:
        with np.load(arrays_path, allow_pickle=False) as npz:
            arrays = {k: npz[k] for k in ARRAYS}
    except KeyError as exc:
        raise TraceError(f"missing array {exc}", file=arrays_path) from exc
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as exc:
        raise TraceError(f"not a readable numpy archive: {exc}", file=arrays_path) from exc
    T = len(arrays["times"])
    expected = {"q": (T, len(meta["coordinates"])),
                "object_poses": (T, len(meta["objects"]), 4, 4),
                "frames": (T, len(meta["frames"]), 4, 4), "held": (T, len(meta["hands"]))}
    for key, shape in expected.items():
        if arrays[key].shape != shape:
            raise TraceError(f"array '{key}' has shape {arrays[key].shape}, expected {shape}",
                             file=arrays_path, field=key)
    return Record(d, meta, **arrays)
