"""A recorded run (``taskmatrix run ... --record DIR``) as an MTM-1 analysis.

Each primitive task program that completed (or that its machine terminated, as a fixation
is) becomes MTM-1 elements, measured on the recorded
frames (never on robot kinematics: this module imports no robot model):

- ``reach`` → ``R<dist><case>``: the travel of the hand's frame relative to the base over the
  task (the walk of a ``use_base`` reach is a ``W<n>P`` of its own, before it); the case
  from the scene (:func:`~taskmatrix.mtm.classify.reach_case`);
- ``grasp`` → ``G1A``/``G1B``/``G1C…`` by the object's size and support at the grasp
  (:func:`~taskmatrix.mtm.classify.grasp_code`);
- ``position`` → one ``M<dist><case>`` per target (a sweep is split where the object's
  frame comes closest to each target in turn), with the weight allowance for the object's
  mass from the scene, per hand (halved when both hands hold it); a target within
  :data:`~taskmatrix.mtm.classify.FIT` adds ``P1<symmetry><handling>``; a walk of the base
  meanwhile (``use_base``, one whole-body motion) is a ``W<n>P`` at the same time;
- ``release`` → ``RL1``;
- ``fixate`` → ``ET<T>/<D>`` (when the view turned by θ at least :data:`EYE_MIN`: D the
  distance from the view frame to the target, T = 2 D tan(θ/2), both in cm) and ``EF``; a turn
  of the base meanwhile (with ``turn_base``) is a ``TBC1`` per 90 degrees or part of it;
- ``walk`` → ``W<n>P`` (``W<n>PO`` carrying more than 2.5 lb in a hand), n paces of the
  length the walk values imply (0.86 m), or, turning on the spot, ``TBC1`` per 90 degrees;
- ``posture`` → ``R<dist>E`` for each hand it moves (to an indefinite location).

Distances in the codes are inches: 3/4 inch or less is written ``0.75``, more is rounded to
the whole inch. Elements whose tasks overlap in time share a line of the form (the
limiting-motion rule of :mod:`taskmatrix.mtm.form`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from taskmatrix.mtm import classify
from taskmatrix.mtm.elements import format_distance, parse_code
from taskmatrix.mtm.errors import MtmError
from taskmatrix.mtm.form import Analysis, Column, Entry, Line
from taskmatrix.mtm.tables import INCH, POUND, load_tables
from taskmatrix.runtime.record import Record, load_record
from taskmatrix.world.pose import Pose, rotation_angle
from taskmatrix.world.scene import Scene, load_scene

MIN_TRAVEL = 0.001
"""Metres: a hand that travels less than this made no reach or move."""
WALK_MIN = 0.10
"""Metres: a base that travels less than this did not walk (it may have turned)."""
TURN_MIN = math.radians(10.0)
"""Radians: a base that turns less than this on the spot did not turn."""
EYE_MIN = math.radians(2.0)
"""Radians: a view that turns less than this made no eye travel."""
HAND_MOVED = 0.01
"""Metres: a posture that moves a hand more than this is a reach to an indefinite location."""


def inches_code(metres: float) -> str:
    """A measured distance as a code writes it: ``0.75`` up to 3/4 inch, else whole inches."""
    inches = metres / INCH
    if inches <= 0.75:
        return "0.75"
    return format_distance(max(1, round(inches)))


@dataclass
class _Run:
    """A record with what the analysis needs from it, by tick."""

    record: Record
    scene: Scene
    base: np.ndarray  # (T, 4, 4) T_world_base (identity without a mobile base)
    base_xy_yaw: np.ndarray  # (T, 3)

    def poses(self, i: int) -> dict[str, Pose]:
        """Object poses at tick ``i`` (removed objects left out)."""
        out = {}
        for j, name in enumerate(self.record.objects):
            m = self.record.object_poses[i, j]
            if np.all(np.isfinite(m)) and name in self.scene.objects:
                out[name] = Pose.from_matrix(m)
        return out

    def held_at(self, i: int) -> dict[str, str]:
        """What each hand holds at tick ``i``."""
        out = {}
        for k, side in enumerate(self.record.hands):
            j = int(self.record.held[i, k])
            if j >= 0:
                out[side] = self.record.objects[j]
        return out

    def relative_path(self, frame: str, i0: int, i1: int) -> float:
        """Metres travelled by ``frame`` relative to the base over ticks [i0, i1]."""
        if i1 <= i0:
            return 0.0
        T = self.record.frame(frame)[i0:i1 + 1]
        B = self.base[i0:i1 + 1]
        rel = np.einsum("tji,tj->ti", B[:, :3, :3], T[:, :3, 3] - B[:, :3, 3])
        rel = rel[np.all(np.isfinite(rel), axis=1)]
        return float(np.sum(np.linalg.norm(np.diff(rel, axis=0), axis=1)))

    def base_travel(self, i0: int, i1: int) -> tuple[float, float]:
        """Metres the base travelled and radians it turned (net) over [i0, i1]."""
        xy = self.base_xy_yaw[i0:i1 + 1, :2]
        yaw = self.base_xy_yaw[i0:i1 + 1, 2]
        travel = float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1))) if len(xy) > 1 \
            else 0.0
        turn = float(yaw[-1] - yaw[0]) if len(yaw) else 0.0
        return travel, math.atan2(math.sin(turn), math.cos(turn))

    def base_still_from(self, i0: int, i1: int) -> int:
        """The first tick in [i0, i1] after which the base no longer moves."""
        q = self.base_xy_yaw[i0:i1 + 1]
        moving = np.nonzero(np.any(np.abs(np.diff(q, axis=0)) > 1e-9, axis=1))[0]
        return i0 + (int(moving[-1]) + 1 if len(moving) else 0)


def _load(directory: str | Path) -> _Run:
    record = load_record(directory)
    scene_file = Path(record.scene)
    if not scene_file.is_file():
        raise MtmError(f"the trace's scene file '{record.scene}' is not there",
                       file=Path(directory) / "trace.json", field="scene")
    scene = load_scene(scene_file)
    names = list(record.meta.get("coordinates", []))
    T = len(record.times)
    xy_yaw = np.zeros((T, 3))
    if {"base_x", "base_y", "base_yaw"} <= set(names):
        for k, n in enumerate(("base_x", "base_y", "base_yaw")):
            xy_yaw[:, k] = record.q[:, names.index(n)]
    base = np.tile(np.eye(4), (T, 1, 1))
    if T:
        base[:, :3, :3] = Rotation.from_euler("z", xy_yaw[:, 2:3]).as_matrix()
    base[:, 0, 3], base[:, 1, 3] = xy_yaw[:, 0], xy_yaw[:, 1]
    return _Run(record, scene, base, xy_yaw)


def analyse_trace(directory: str | Path) -> Analysis:
    """Return the MTM-1 analysis of the run recorded in ``directory``.

    Raises:
        MtmError: the trace's scene is missing; TraceError (an InputError): the trace is.
    """
    run = _load(directory)
    record = run.record
    entries: list[Entry] = []
    notes: list[str] = []
    hands_of = _reach_hands(record)
    for task in record.tasks:
        kind = task.get("task")
        if kind == "machine" or kind is None:
            continue
        stopped = task.get("status") == "force-quit" and \
            str(task.get("reason") or "").startswith("terminated by")  # ended by design
        if not (task.get("status") == "task-complete" or stopped) or task.get("end") is None:
            reason = f": {task['reason']}" if task.get("reason") else ""
            notes.append(f"{task['name']} ({kind}) ended {task.get('status')}{reason}: "
                         f"no element counted")
            continue
        made = _elements(run, task, hands_of)
        if not made:
            notes.append(f"{task['name']} ({kind}) made no MTM-1 element (nothing moved)")
        entries += made
    if record.meta.get("status") not in (None, "complete"):
        notes.append(f"the run ended {record.meta['status']}: "
                     f"{record.meta.get('reason') or 'no reason given'}")
    lines = _lines(entries)
    program = Path(str(record.meta.get("program", "run"))).stem
    robot = record.meta.get("robot_name") or record.robot
    title = f"{program} on {robot} in {run.scene.name}"
    source = {"trace": str(directory), "robot": robot, "scene": record.scene,
              "program": record.meta.get("program"), "status": record.meta.get("status")}
    charged = record.meta.get("planning_time") == "charged"
    return Analysis(title, lines, source=source,
                    robot_total_s=float(record.meta.get("simulated_s") or 0.0), notes=notes,
                    robot_planning_s=float(record.meta.get("planning_s") or 0.0) if charged
                    else None)


def _reach_hands(record: Record) -> dict[str, str]:
    """The hand each task reported in its ``task-complete`` message (``hand: auto``)."""
    out = {}
    for m in record.meta.get("messages", []):
        data = m.get("data") or {}
        if m.get("kind") == "task-complete" and isinstance(data, dict) and "hand" in data:
            out[str(m.get("source"))] = str(data["hand"])
    return out


def _lines(entries: list[Entry]) -> list[Line]:
    """Entries whose times overlap share a line; lines in the order they start."""
    ordered = sorted(entries, key=lambda e: (float(e.start or 0.0), float(e.end or 0.0)))
    lines: list[Line] = []
    line_end = -math.inf
    for e in ordered:
        start, end = float(e.start or 0.0), float(e.end or 0.0)
        if lines and start < line_end - 1e-6:
            lines[-1].entries.append(e)
            line_end = max(line_end, end)
        else:
            lines.append(Line([e]))
            line_end = end
    return lines


def _column(side: str | None) -> Column:
    return "left" if side == "left" else "right"


def _entry(code: str, column: Column, description: str, task: dict[str, Any], start: float,
           end: float, **measured: Any) -> Entry:
    return Entry(parse_code(code), column, description, task["name"], start, end,
                 {k: v for k, v in measured.items() if v is not None})


def _elements(run: _Run, task: dict[str, Any], hands_of: dict[str, str]) -> list[Entry]:
    kind = task["task"]
    start, end = float(task["start"]), float(task["end"])
    i0, i1 = run.record.index_at(start), run.record.index_at(end)
    params = task.get("params") or {}
    handler = {"reach": _reach, "grasp": _grasp, "position": _position, "release": _release,
               "fixate": _fixate, "walk": _walk, "posture": _posture}.get(kind)
    if handler is None:
        return []
    return handler(run, task, params, start, end, i0, i1, hands_of)


def _side(run: _Run, task: dict[str, Any], params: dict[str, Any], hands_of: dict[str, str],
          i0: int, i1: int) -> str:
    side = params.get("hand")
    if side in run.record.hands:
        return str(side)
    if task["name"] in hands_of:
        return hands_of[task["name"]]
    travel = {s: run.relative_path(f"hand.{s}", i0, i1) for s in run.record.hands}
    return max(travel, key=lambda s: travel[s]) if travel else "right"


def _walk_before(run: _Run, task: dict[str, Any], start: float, i0: int, i1: int
                 ) -> tuple[list[Entry], float, int]:
    """A walk inside another task (``use_base``): its element, and where the rest starts."""
    travel, _ = run.base_travel(i0, i1)
    if travel < WALK_MIN:
        return [], start, i0
    still = run.base_still_from(i0, i1)
    t = float(run.record.times[still])
    code, why = _walk_code(run, travel, i0, still)
    return [_entry(code, "body", f"walk {travel:.2f} m", task, start, t,
                   distance_m=round(travel, 4), paces=why)], t, still


def _reach(run: _Run, task: dict[str, Any], params: dict[str, Any], start: float, end: float,
           i0: int, i1: int, hands_of: dict[str, str]) -> list[Entry]:
    side = _side(run, task, params, hands_of, i0, i1)
    out, start, i0 = _walk_before(run, task, start, i0, i1)
    travel = run.relative_path(f"hand.{side}", i0, i1)
    if travel < MIN_TRAVEL:
        return out
    target = params.get("target")
    poses = run.poses(i0)
    held = run.held_at(i0)
    other = next((o for s, o in held.items() if s != side), None)
    name = target if isinstance(target, str) else None
    if name is not None and name.partition(".")[0] not in run.scene.objects:
        name = None
    case, why = classify.reach_case(run.scene, name, poses, other, frozenset(held.values()))
    code = f"R{inches_code(travel)}{case}"
    what = target if isinstance(target, str) else "a pose"
    out.append(_entry(code, _column(side), f"reach {what} {travel:.2f} m", task, start, end,
                      distance_m=round(travel, 4), hand=side, case=why))
    return out


def _grasp(run: _Run, task: dict[str, Any], params: dict[str, Any], start: float, end: float,
           i0: int, i1: int, hands_of: dict[str, str]) -> list[Entry]:
    name = str(params.get("object", ""))
    if name not in run.scene.objects:
        return []
    held_end = run.held_at(i1)
    side = next((s for s, o in held_end.items() if o == name), None) or \
        _side(run, task, params, hands_of, i0, i1)
    held = frozenset(o for s, o in run.held_at(i0).items())
    code, why = classify.grasp_code(run.scene, name, run.poses(i0), held)
    return [_entry(code, _column(side), f"grasp {name}", task, start, end, hand=side,
                   case=why)]


def _weight_suffix(run: _Run, name: str, i: int) -> tuple[str, float]:
    """The code's weight suffix (empty up to 2.5 lb per hand) and the kg per hand."""
    holders = [s for s, o in run.held_at(i).items() if o == name]
    per_hand = run.scene.object(name).mass / max(len(holders), 1)
    weight_rows = load_tables().weight_rows
    if per_hand / POUND <= weight_rows[0][0]:
        return "", per_hand
    return f"/{per_hand:.1f}kg", per_hand


def _target_point(run: _Run, target: Any, i: int) -> np.ndarray | None:
    if isinstance(target, dict) and "xyz" in target:
        return np.asarray(target["xyz"], dtype=float)
    if isinstance(target, str):
        name = target.partition(".")[0]
        if name in run.scene.objects:
            low, high = classify.box_of(run.scene, name, run.poses(i))
            return np.array([(low[0] + high[0]) / 2, (low[1] + high[1]) / 2, high[2]])
    return None


def _split(run: _Run, name: str, frame: str, targets: list[Any], i0: int, i1: int
           ) -> list[int]:
    """Tick indices ending each target's segment: where the object's frame comes closest."""
    if len(targets) == 1:
        return [i1]
    obj = run.scene.object(name)
    T_object_frame = obj.frame(frame).matrix() if frame and frame in obj.frames else np.eye(4)
    poses = run.record.object_pose(name)
    points = np.einsum("tij,jk->tik", poses, T_object_frame)[:, :3, 3]
    ends = []
    lo = i0
    for k, target in enumerate(targets):
        if k == len(targets) - 1:
            ends.append(i1)
            break
        point = _target_point(run, target, lo)
        if point is None:
            ends.append(lo)
            continue
        window = points[lo:i1 + 1]
        d = np.linalg.norm(window - point, axis=1)
        d = np.where(np.isfinite(d), d, np.inf)
        lo = lo + int(np.argmin(d))
        ends.append(lo)
    return ends


def _position(run: _Run, task: dict[str, Any], params: dict[str, Any], start: float,
              end: float, i0: int, i1: int, hands_of: dict[str, str]) -> list[Entry]:
    name, _, frame = str(params.get("object", "")).partition(".")
    if name not in run.scene.objects:
        return []
    holders = [s for s, o in run.held_at(i0).items() if o == name]
    if params.get("hand") in holders or not holders:
        side = _side(run, task, params, hands_of, i0, i1)
    else:  # the holding hand that moved most
        side = max(holders, key=lambda s: run.relative_path(f"hand.{s}", i0, i1))
    raw = params.get("target")
    targets = list(raw) if isinstance(raw, list) else [raw]
    suffix, per_hand = _weight_suffix(run, name, i0)
    # with use_base the base walks while the arm moves (one whole-body plan): a walk at
    # the same time as the move
    out, _, _ = _walk_before(run, task, start, i0, i1)
    lo = i0
    for k, (target, hi) in enumerate(zip(targets, _split(run, name, frame, targets, i0, i1),
                                         strict=True)):
        travel = run.relative_path(f"hand.{side}", lo, hi)
        t0, t1 = float(run.record.times[lo]), float(run.record.times[hi])
        if k == 0:
            t0 = start
        if k == len(targets) - 1:
            t1 = end
        lo = hi
        if travel < MIN_TRAVEL:
            continue
        case, fit, why = classify.move_case(target)
        code = f"M{inches_code(travel)}{case}{suffix}"
        where = target if isinstance(target, str) else \
            "an offset" if isinstance(target, dict) and target.get("relative") else "a point"
        label = f" (target {k + 1} of {len(targets)})" if len(targets) > 1 else ""
        out.append(_entry(code, _column(side), f"move {name} to {where}{label} "
                          f"{travel:.2f} m", task, t0, t1, distance_m=round(travel, 4),
                          weight_kg=round(per_hand, 3), hand=side, case=why))
        if fit:
            out.append(_entry(classify.position_code(run.scene.object(name)), _column(side),
                              f"position {name}: loose fit", task, t1, t1, hand=side))
    return out


def _release(run: _Run, task: dict[str, Any], params: dict[str, Any], start: float,
             end: float, i0: int, i1: int, hands_of: dict[str, str]) -> list[Entry]:
    before = run.held_at(max(i0 - 1, 0))  # the tick before: release lets go at once
    side = params.get("hand")
    if side not in run.record.hands:
        obj = params.get("object")
        side = next((s for s, o in before.items() if o == obj), None) or \
            hands_of.get(task["name"]) or next(iter(before), None)
    held = before.get(str(side))
    if held is None:
        return []  # an empty hand: nothing released
    return [_entry("RL1", _column(str(side)), f"release {held}", task, start, end, hand=side)]


def _fixate(run: _Run, task: dict[str, Any], params: dict[str, Any], start: float, end: float,
            i0: int, i1: int, hands_of: dict[str, str]) -> list[Entry]:
    view = run.record.frame("head.view")
    target = params.get("target")
    out: list[Entry] = []
    a, b = view[i0], view[i1]
    if np.all(np.isfinite(a)) and np.all(np.isfinite(b)):
        theta = rotation_angle(a[:3, :3].T @ b[:3, :3])
        point = _fixate_point(run, target, i1)
        if theta >= EYE_MIN and point is not None:
            away = float(np.linalg.norm(point - b[:3, 3]))
            travel = 2.0 * away * math.tan(min(theta, math.radians(170.0)) / 2.0)
            code = f"ET{max(round(travel * 100), 0)}/{max(round(away * 100), 1)}"
            out.append(_entry(code, "eyes", f"to {target} {math.degrees(theta):.0f} deg",
                              task, start, end, angle_deg=round(math.degrees(theta), 1),
                              distance_m=round(away, 4)))
    out.append(_entry("EF", "eyes", f"focus on {target}", task, start, end))
    _, turn = run.base_travel(i0, i1)
    if params.get("turn_base", True) and abs(turn) >= TURN_MIN:  # else another task turned it
        for _ in range(max(1, math.ceil(abs(turn) / (math.pi / 2) - 1e-9))):
            out.append(_entry("TBC1", "body", f"turn body {math.degrees(turn):.0f} deg", task,
                              start, end, angle_deg=round(math.degrees(turn), 1)))
    return out


def _fixate_point(run: _Run, target: Any, i: int) -> np.ndarray | None:
    if isinstance(target, list) and len(target) == 3:
        return np.asarray(target, dtype=float)
    if isinstance(target, str):
        name, _, frame = target.partition(".")
        poses = run.poses(i)
        if name not in poses:
            return None
        obj = run.scene.object(name)
        if frame and frame in obj.frames:
            return np.asarray((poses[name] @ obj.frame(frame)).translation)
        low, high = obj.aabb(poses[name])
        return (np.asarray(low) + np.asarray(high)) / 2
    return None


def _walk_code(run: _Run, travel: float, i0: int, i1: int) -> tuple[str, str]:
    pace = load_tables().pace_length_m
    paces = max(1, math.ceil(travel / pace - 1e-9))
    heavy = any(run.scene.object(o).mass / POUND > load_tables().weight_rows[0][0]
                for o in run.held_at(i0).values() if o in run.scene.objects)
    return f"W{paces}P{'O' if heavy else ''}", \
        f"{paces} pace{'s' if paces > 1 else ''} of {pace:.2f} m" + (
            ", with weight" if heavy else "")


def _walk(run: _Run, task: dict[str, Any], params: dict[str, Any], start: float, end: float,
          i0: int, i1: int, hands_of: dict[str, str]) -> list[Entry]:
    travel, turn = run.base_travel(i0, i1)
    if travel >= WALK_MIN:
        code, why = _walk_code(run, travel, i0, i1)
        return [_entry(code, "body", f"walk {travel:.2f} m", task, start, end,
                       distance_m=round(travel, 4), turn_deg=round(math.degrees(turn), 1),
                       paces=why)]
    if abs(turn) >= TURN_MIN:
        n = max(1, math.ceil(abs(turn) / (math.pi / 2) - 1e-9))
        return [_entry("TBC1", "body", f"turn body {math.degrees(turn):.0f} deg", task, start,
                       end, turn_deg=round(math.degrees(turn), 1)) for _ in range(n)]
    return []


def _posture(run: _Run, task: dict[str, Any], params: dict[str, Any], start: float,
             end: float, i0: int, i1: int, hands_of: dict[str, str]) -> list[Entry]:
    out = []
    for side in run.record.hands:
        travel = run.relative_path(f"hand.{side}", i0, i1)
        if travel > HAND_MOVED:
            out.append(_entry(f"R{inches_code(travel)}E", _column(side),
                              f"hand out of the way ({params.get('posture')}) "
                              f"{travel:.2f} m", task, start, end, distance_m=round(travel, 4),
                              hand=side))
    return out
