"""A recorded run made ready to draw: geometry, per-tick poses, states, targets and paths.

:func:`load_playback` reads a trace directory (:func:`~taskmatrix.runtime.record.load_record`),
loads the robot and the scene it was recorded with, and gathers what every view needs:

- the robot's link meshes, grouped per joint (:func:`~taskmatrix.viz.geometry.robot_link_meshes`)
  and placed at a tick by forward kinematics of the recorded configuration;
- scene objects and fixtures with their recorded poses (hidden while removed), and agents
  (people) as stand-in figures on their scripted paths;
- the task instances as time intervals (:class:`StateSpan`), so that a view can say which
  states run at a given time;
- targets (the objects or poses that tasks were given) and hand paths (where each hand went
  during each task that moved it: in kinematic simulation, the planned path as tracked).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from taskmatrix.errors import InputError
from taskmatrix.runtime.record import Record, TraceError, load_record
from taskmatrix.viz.camera import View, choose_view
from taskmatrix.viz.geometry import LinkMesh, Rgba, TriMesh, agent_mesh, object_meshes

PATH_MIN_LENGTH = 0.05
"""A hand that moved less than this (metres) during a task, or less than 30 % of the hand
that moved most, draws no path."""


@dataclass(frozen=True)
class StateSpan:
    """A task instance as an interval: ``start`` to ``end`` seconds (the run's end if open)."""

    name: str
    task: str
    parent: str | None
    depth: int
    start: float
    end: float
    status: str
    reason: str

    @property
    def label(self) -> str:
        """The state's own name (the last part of ``name``), with its task."""
        return f"{self.name.rsplit('/', 1)[-1]} ({self.task})"

    def running(self, t: float) -> bool:
        """Whether the task runs at time ``t`` (the end tick counts)."""
        return self.start <= t <= self.end + 1e-9


@dataclass(frozen=True)
class Target:
    """Where a task was sent: ``position`` (3,) metres, shown from ``start`` to ``end``."""

    label: str
    task: str
    position: np.ndarray
    start: float
    end: float


@dataclass(frozen=True)
class HandPath:
    """Where a hand (or the base, ``side == "base"``) went during a task: ``points`` (N, 3)."""

    task: str
    side: str
    points: np.ndarray
    start: float
    end: float


@dataclass
class Body:
    """Something drawn that is not the robot: its mesh in its own frame, and its poses.

    ``poses`` has shape (T, 4, 4) (NaN while removed), or (1, 4, 4) for a body that never
    moves.
    """

    name: str
    kind: str  # "fixture", "object" or "agent"
    mesh: TriMesh
    poses: np.ndarray

    @property
    def moves(self) -> bool:
        """Whether the body has a pose per tick."""
        return len(self.poses) > 1

    def pose(self, tick: int) -> np.ndarray | None:
        """The (4, 4) pose at ``tick``, or None while the body is removed."""
        T = self.poses[tick if self.moves else 0]
        return None if np.isnan(T).any() else T


@dataclass
class Playback:
    """Everything a view of a recorded run needs; build it with :func:`load_playback`."""

    record: Record
    robot: Any  # taskmatrix.robot.model.Robot
    links: list[LinkMesh]
    geometry_source: str
    bodies: list[Body]
    states: list[StateSpan]
    targets: list[Target]
    paths: list[HandPath]
    _data: Any = field(default=None, repr=False)

    @property
    def times(self) -> np.ndarray:
        """Tick times, shape (T,), seconds."""
        return self.record.times

    @property
    def duration(self) -> float:
        """The time of the last tick, seconds."""
        return float(self.times[-1]) if len(self.times) else 0.0

    @property
    def n_ticks(self) -> int:
        """Number of ticks."""
        return len(self.times)

    def tick(self, t: float) -> int:
        """The tick at or just before time ``t``."""
        return self.record.index_at(t)

    def joint_poses(self, tick: int) -> np.ndarray:
        """World poses of every Pinocchio joint at ``tick``, shape (njoints, 4, 4)."""
        import pinocchio as pin

        model = self.robot.model
        if self._data is None:
            self._data = model.createData()
        pin.forwardKinematics(model, self._data, self.record.q[tick])
        return np.array([self._data.oMi[j].homogeneous for j in range(model.njoints)])

    def link_poses(self, tick: int) -> list[np.ndarray]:
        """One (4, 4) world pose per entry of ``links`` at ``tick``."""
        joints = self.joint_poses(tick)
        return [joints[link.joint] for link in self.links]

    def running(self, t: float) -> list[StateSpan]:
        """The task instances running at time ``t``, outermost first."""
        return [s for s in self.states if s.running(t)]

    def fixture_boxes(self) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """World bounding boxes (name, min (3,), max (3,)) of the fixtures, metres."""
        return self.boxes(0, kinds=("fixture",))

    def boxes(self, tick: int, kinds: tuple[str, ...] = ("fixture", "agent")
              ) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """World bounding boxes (name, min (3,), max (3,)), metres, of the bodies of the given
        kinds at ``tick``.
        """
        out = []
        for body in self.bodies:
            T = body.pose(tick)
            if body.kind not in kinds or T is None or not len(body.mesh.vertices):
                continue
            v = body.mesh.vertices.astype(float) @ T[:3, :3].T + T[:3, 3]
            out.append((body.name, v.min(axis=0), v.max(axis=0)))
        return out

    def view(self, tick: int = 0) -> View:
        """A camera on the robot at ``tick``, from its front left, clear of walls if it can."""
        base = self.joint_poses(tick)[1] if self.robot.model.njoints > 1 else np.eye(4)
        heading = float(np.arctan2(base[1, 0], base[0, 0]))
        return choose_view(self.robot_center(tick), heading, self.fixture_boxes())

    def robot_center(self, tick: int = 0) -> np.ndarray:
        """A point to look at: the middle of the robot's joints at ``tick`` (3,), metres."""
        points = self.joint_poses(tick)[1:, :3, 3]
        low, high = points.min(axis=0), points.max(axis=0)
        center = (low + high) / 2
        center[2] = max(center[2], 0.3)
        return center


def _task_depth(name: str) -> int:
    return name.count("/")


def state_spans(record: Record) -> list[StateSpan]:
    """The record's task instances as intervals, in the order they started."""
    end_of_run = float(record.times[-1]) if len(record.times) else 0.0
    return [StateSpan(str(t["name"]), str(t["task"]), t.get("parent"), _task_depth(t["name"]),
                      float(t["start"]),
                      end_of_run if t.get("end") is None else float(t["end"]),
                      str(t.get("status") or "running"), str(t.get("reason") or ""))
            for t in record.tasks]


def _targets(record: Record, bodies: dict[str, Body], scene: Any) -> list[Target]:
    out = []
    for span, task in zip(state_spans(record), record.tasks, strict=True):
        if span.task == "machine":
            continue
        tick = record.index_at(span.start)
        for key, value in (task.get("params") or {}).items():
            position = None
            if isinstance(value, str):
                name, _, frame = value.partition(".")
                body = bodies.get(name)
                T = body.pose(tick) if body is not None else None
                if T is not None:
                    if frame and name in scene.objects and frame in scene.objects[name].frames:
                        T = T @ scene.objects[name].frames[frame].matrix()
                    position = T[:3, 3]
            elif isinstance(value, dict) and isinstance(value.get("xyz"), list | tuple):
                try:
                    position = np.asarray(value["xyz"], dtype=float).reshape(3)
                except ValueError:
                    position = None
            if position is not None:
                what = value if isinstance(value, str) else "pose"
                label = f"{span.name.rsplit('/', 1)[-1]}: {key} {what}"
                out.append(Target(label, span.name, np.array(position, dtype=float),
                                  span.start, span.end))
    return out


def _subsample(points: np.ndarray, at_most: int = 200) -> np.ndarray:
    if len(points) <= at_most:
        return points
    idx = np.unique(np.linspace(0, len(points) - 1, at_most).round().astype(int))
    return points[idx]


def _driven_hands(record: Record) -> dict[str, str]:
    """The hand each task instance drove, by instance name, where it says: its ``hand``
    parameter, or the ``hand`` its ending message names (a reach that chose one).
    """
    out: dict[str, str] = {}
    for task in record.tasks:
        hand = (task.get("params") or {}).get("hand")
        if hand in ("left", "right"):
            out[str(task["name"])] = hand
    for m in record.meta.get("messages", []):
        data = m.get("data")
        hand = data.get("hand") if isinstance(data, dict) else None
        if m.get("kind") in ("task-complete", "task-failed") and hand in ("left", "right"):
            out[str(m["source"])] = hand
    return out


def _paths(record: Record, robot: Any) -> list[HandPath]:
    """Where the hands (and a mobile base) went in each task instance: the hand the task
    drove, where it says which; otherwise each hand that went far enough (a hand the torso
    carried along is not the task's).
    """
    out = []
    coordinates = list(record.meta["coordinates"])
    driven = _driven_hands(record)
    for span in state_spans(record):
        if span.task == "machine":
            continue
        i0, i1 = record.index_at(span.start), record.index_at(span.end)
        if i1 <= i0:
            continue
        tracks: list[tuple[str, np.ndarray]] = []
        for name in record.frame_names:
            side = name.split(".", 1)[1] if name.startswith("hand.") else None
            if side is not None and driven.get(span.name, side) == side:
                tracks.append((side, record.frame(name)[i0:i1 + 1, :3, 3]))
        if "base_x" in coordinates and "base_y" in coordinates:
            xy = record.q[i0:i1 + 1][:, [coordinates.index("base_x"), coordinates.index("base_y")]]
            tracks.append(("base", np.column_stack([xy, np.full(len(xy), 0.01)])))
        candidates: list[tuple[float, HandPath]] = []
        for side, points in tracks:
            points = points[np.isfinite(points).all(axis=1)]
            if len(points) < 2:
                continue
            length = float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())
            candidates.append((length, HandPath(span.name, side, _subsample(points),
                                                span.start, span.end)))
        longest = max((length for length, _ in candidates), default=0.0)
        out += [path for length, path in candidates
                if length >= max(PATH_MIN_LENGTH, 0.3 * longest)]
    return out


def _scene_file(record: Record) -> Path:
    path = Path(record.scene)
    if not path.is_file():
        from taskmatrix.runtime.api import scene_path

        try:
            return scene_path(record.scene)
        except InputError as exc:
            raise TraceError(f"the trace's scene file '{record.scene}' cannot be found",
                             file=record.path / "trace.json", field="scene") from exc
    return path


def load_playback(directory: str | Path | Record, *, max_triangles: int = 40000) -> Playback:
    """Read a trace directory and everything needed to draw it.

    Raises:
        TraceError: the directory is missing or corrupt, or its robot or scene cannot be
            loaded, or the robot's coordinates differ from the recorded ones.
    """
    from taskmatrix.robot.model import load_robot
    from taskmatrix.viz.geometry import robot_link_meshes
    from taskmatrix.world.scene import load_scene

    record = directory if isinstance(directory, Record) else load_record(directory)
    trace_json = record.path / "trace.json"
    if len(record.times) == 0:
        raise TraceError("the trace has no tick", file=record.path / "trace.npz")
    try:
        robot = load_robot(record.robot)
    except InputError as exc:
        raise TraceError(f"the trace's robot cannot be loaded: {exc}", file=trace_json,
                         field="robot") from exc
    if list(robot.coordinate_names) != list(record.meta["coordinates"]):
        raise TraceError(f"the trace's coordinates differ from robot '{robot.name}''s: was it "
                         "recorded with another version of the robot?", file=trace_json,
                         field="coordinates")
    scene_file = _scene_file(record)
    try:
        scene = load_scene(scene_file)
    except InputError as exc:
        raise TraceError(f"the trace's scene cannot be loaded: {exc}", file=trace_json,
                         field="scene") from exc
    links, source = robot_link_meshes(robot, max_triangles=max_triangles)
    bodies: dict[str, Body] = {}
    for name in record.objects:
        if name not in scene.objects:
            continue
        obj = scene.objects[name]
        poses = record.object_pose(name)
        finite = poses[np.isfinite(poses).all(axis=(1, 2))]
        still = (len(finite) == len(poses)
                 and np.allclose(poses, poses[0], atol=1e-7))
        bodies[name] = Body(name, obj.kind, object_meshes(obj), poses[:1] if still else poses)
    for name, obj in scene.objects.items():  # fixtures the trace does not list
        if name not in bodies:
            bodies[name] = Body(name, obj.kind, object_meshes(obj), obj.pose.matrix()[None])
    for name, agent in scene.agents.items():
        poses = np.array([agent.pose_at(float(t)).matrix() for t in record.times])
        still = np.allclose(poses, poses[0], atol=1e-7)
        bodies[name] = Body(name, "agent", agent_mesh(), poses[:1] if still else poses)
    return Playback(record, robot, links, source, list(bodies.values()), state_spans(record),
                    _targets(record, bodies, scene), _paths(record, robot))


def color_of_status(status: str) -> Rgba:
    """The colour a state's bar has for its end status."""
    return {"task-complete": (0.30, 0.62, 0.35, 1.0), "task-failed": (0.80, 0.25, 0.22, 1.0),
            "force-quit": (0.85, 0.60, 0.20, 1.0)}.get(status, (0.35, 0.50, 0.80, 1.0))
