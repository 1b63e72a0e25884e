"""Compile an MTM-1 motion sequence with bindings into a behaviour file (a machine).

The sequence is one element a line, with the object it acts on and ``->`` its target::

    R16B ball                     # reach:    reach(target: ball, hand: $hand)
    G1A ball                      # grasp:    grasp(object: ball, hand: $hand)
    M6B ball -> up                # move:     position(object: ball, target: 6 in higher)
    W3P -> shelf                  # walk:     walk(x, y, yaw) to stand before the shelf
    M8B ball -> shelf.board_middle   # move:  position(object: ball, target: that frame)
    RL1                           # release:  release(hand: $hand)

Each element becomes a state; each state starts when the one before completes (an uncaught
``task-failed`` fails the machine). The machine has one parameter, ``hand`` (default
``right``, a hand every bundled robot has). What each element compiles to:

- ``R<d><A|B|C|D>`` (also ``mR``/``…m``): ``reach`` the object or ``object.frame``;
- ``G1A`` ``G1B`` ``G1C1``-``3``: ``grasp`` the object (it must be graspable);
- ``M<d><B|C>`` (also ``Bm``): ``position`` the held object, without walking: onto an object
  (its top, where the position task chooses), to a task frame ``object.frame`` (the object's
  bottom 1 cm over the frame's point), to a point ``x,y,z`` (metres), or ``up`` (straight up
  by the element's distance). Case B is the position task's approximate placing (2 cm);
  case C sends a frame as its point, within :data:`EXACT`; a ``P1…`` after the move tightens
  that point to :data:`~taskmatrix.mtm.classify.FIT`;
- ``RL1``: ``release`` the hand;
- ``EF``, ``ET<T>/<D>``: ``fixate`` the object for the element's time (at least 1 s);
- ``W<n>P`` ``W<n>PO`` ``W<n>FT``: ``walk`` to ``x,y[,yaw]`` (metres, radians), or to stand
  before an object: facing the side of its box nearest the robot; a held object is brought
  in line with the next move's target, its centre on that side's plane (into the opening of
  a shelf), or :data:`STANDOFF` in front of the side when no move follows; with nothing held,
  the base stands :data:`EMPTY_STANDOFF` from the side;
- ``TBC1`` ``TBC2``: ``walk`` turning on the spot to face the target.

Positions along the sequence (the base, each object) are tracked from the scene: the robot
starts at the scene's ``default`` placement, a held object keeps its offset from the base.
Elements with no robot counterpart yet (apply pressure, turn, regrasp, …), bad bindings
(an unbound object, a target not in the scene, an object not held) are
errors (:class:`~taskmatrix.mtm.errors.MtmError`) naming the line and the element.
"""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from taskmatrix.bundled import example_names, find_example
from taskmatrix.errors import InputError
from taskmatrix.mtm import classify
from taskmatrix.mtm.errors import MtmError
from taskmatrix.mtm.form import Analysis
from taskmatrix.mtm.sequence import Step, analyse_sequence, parse_sequence
from taskmatrix.mtm.tables import INCH
from taskmatrix.world.pose import Pose
from taskmatrix.world.scene import Scene, load_scene

STANDOFF = 0.05
"""Metres left between a carried object and the side of the object walked up to, when no
move follows the walk."""
EMPTY_STANDOFF = 0.40
"""Metres from the base to the side of the object walked up to, with nothing in hand."""
CLEARANCE = 0.01
"""Metres between an object put at a frame and the frame's point (as ``position`` does)."""
EXACT = 0.01
"""Metres: the tolerance of a move to an exact location (case C)."""
MIN_FIXATE = 1.0
"""Seconds: the shortest fixation compiled (the head needs time to turn)."""

NO_COUNTERPART = {
    "turn": "turn the hand", "apply_pressure": "apply pressure", "disengage": "disengage",
}
"""Element kinds no task program does yet, in words."""
_NUMBERS = re.compile(r"^-?\d+(?:\.\d+)?(?:,-?\d+(?:\.\d+)?){1,2}$")


@dataclass
class CompiledState:
    """One state of the compiled machine, and the elements it came from."""

    name: str
    task: str
    args: dict[str, Any]
    codes: list[str]
    line: int

    def to_dict(self) -> dict[str, Any]:
        """A JSON-friendly description."""
        return {"state": self.name, "task": self.task, "args": self.args,
                "elements": self.codes, "line": self.line}


@dataclass
class Compiled:
    """A compiled sequence: the machine's states in order, and the sequence's analysis."""

    name: str
    description: str
    states: list[CompiledState]
    analysis: Analysis
    scene: str
    warnings: list[str] = field(default_factory=list)

    def spec(self) -> dict[str, Any]:
        """The behaviour file as a mapping (``machine``, ``params``, ``states`` ...)."""
        names = [s.name for s in self.states]
        return {
            "machine": self.name,
            "description": self.description,
            "params": {"hand": {"type": "string", "default": "right",
                                "help": "the hand that does the work: left or right"}},
            "states": {s.name: {"task": s.task, "args": s.args} for s in self.states},
            "start": [names[0]],
            "transitions": [{"from": a, "on": "task-complete", "execute": b}
                            for a, b in zip(names, names[1:], strict=False)],
        }

    def yaml_text(self) -> str:
        """The behaviour file's text: one state and one transition a line."""
        spec = self.spec()

        def flow(value: Any) -> str:
            text = yaml.safe_dump([value], default_flow_style=True, width=10_000,
                                  sort_keys=False).strip()
            return text[1:-1]  # the value without the list around it

        out = [f"# Compiled by `taskmatrix mtm --compile` from an MTM-1 sequence "
               f"(scene {self.scene}).",
               f"# Human standard time {self.analysis.total_tmu:.1f} TMU = "
               f"{self.analysis.total_seconds:.2f} s.",
               f"machine: {flow(spec['machine'])}",
               f"description: {flow(spec['description'])}",
               "params:"]
        out += [f"  {k}: {flow(v)}" for k, v in spec["params"].items()]
        out.append("states:")
        for s in self.states:
            out.append(f"  {s.name}: {flow({'task': s.task, 'args': s.args})}"
                       f"   # {' '.join(s.codes)}, line {s.line}")
        out.append(f"start: {flow(spec['start'])}")
        out.append("transitions:" if spec["transitions"] else "transitions: []")
        out += [f"  - {flow(t)}" for t in spec["transitions"]]
        return "\n".join(out) + "\n"


@dataclass
class _Tracker:
    """Where things are along the sequence: the base, the objects, what each hand holds."""

    scene: Scene
    base: Pose
    poses: dict[str, Pose]
    held: str | None = None
    offset: Pose | None = None  # T_base_object of the held object

    def carry(self) -> None:
        if self.held is not None and self.offset is not None:
            self.poses[self.held] = self.base @ self.offset

    def grasp(self, name: str) -> None:
        self.held = name
        self.offset = self.base.inverse() @ self.poses[name]

    def move(self, name: str, xyz: np.ndarray) -> None:
        pose = self.poses[name]
        self.poses[name] = Pose(pose.rotation, np.asarray(xyz, dtype=float))
        self.offset = self.base.inverse() @ self.poses[name]


def compile_file(path: str | Path, *, scene: str = "living_room", name: str | None = None
                 ) -> Compiled:
    """Compile the sequence in file ``path`` (or a bundled sequence's name, ``ball_to_shelf``)
    against ``scene`` (a file or example name).
    """
    p = Path(path)
    if not p.is_file():
        bundled = find_example("mtm", str(path))
        if bundled is None:
            raise MtmError(f"no such sequence file (bundled sequences: "
                           f"{', '.join(example_names('mtm'))})", file=p)
        p = bundled
    return compile_sequence(p.read_text(encoding="utf-8"), scene=scene,
                            name=name or re.sub(r"\W", "_", p.stem), file=str(p))


def _load_scene(scene: str) -> tuple[Scene, str]:
    """A scene from a file or a bundled example's name, as ``taskmatrix run --scene`` reads
    it (not imported from the runtime, whose loader pulls in the robot layer).
    """
    path = Path(scene) if Path(scene).is_file() else find_example("scenes", scene)
    if path is None:
        known = ", ".join(example_names("scenes"))
        raise MtmError(f"no scene file '{scene}'; example scenes: {known}", field="--scene")
    try:
        return load_scene(path), str(path)
    except InputError as exc:
        raise MtmError(str(exc), field="--scene") from exc


def compile_sequence(text: str, *, scene: str = "living_room", name: str = "mtm_sequence",
                     file: str | None = None) -> Compiled:
    """Compile a sequence with bindings (see the module) into a machine.

    Raises:
        MtmError: a bad code or binding, an element with no robot counterpart, a target not
            in the scene, an object not held.
    """
    lines = parse_sequence(text, file=file)
    world, _ = _load_scene(scene)
    analysis = analyse_sequence(text, file=file)
    steps: list[Step] = []
    for line in lines:
        if len(line) > 1:
            raise MtmError("elements at the same time (a two-hand line) do not compile yet: "
                           "write one element a line", file=file, line=line[0].line,
                           field=line[0].where)
        steps.append(line[0])
    _check_counterparts(steps, file)
    tracker = _Tracker(world, world.placement_for("default"),
                       {n: o.pose for n, o in world.objects.items()})
    states: list[CompiledState] = []
    warnings: list[str] = []
    used: set[str] = set()
    for i, step in enumerate(steps):
        nxt = steps[i + 1] if i + 1 < len(steps) else None
        compiled = _compile_step(step, nxt, tracker, states, warnings, file)
        if compiled is None:
            continue
        base = compiled.name
        k = 2
        while compiled.name in used:
            compiled.name = f"{base}_{k}"
            k += 1
        used.add(compiled.name)
        states.append(compiled)
    if not states:
        raise MtmError("the sequence compiles to no state", file=file, field="sequence")
    codes = " ".join(s.element.code for s in steps)
    return Compiled(name, f"MTM-1 sequence {codes}", states, analysis, scene, warnings)


def _check_counterparts(steps: list[Step], file: str | None) -> None:
    """Every element must have a task program; name all those that do not, at once."""
    missing = []
    for s in steps:
        reason = _no_counterpart(s)
        if reason:
            missing.append(f"line {s.line} '{s.element.code}' ({reason})")
    if missing:
        raise MtmError("no robot counterpart yet for " + ", ".join(missing), file=file,
                       line=None, field="element")


def _no_counterpart(step: Step) -> str | None:
    e = step.element
    if e.kind in NO_COUNTERPART:
        return NO_COUNTERPART[e.kind]
    if e.kind == "reach" and e.case is not None and e.case.strip("m") == "E":
        return "reach to an indefinite location"
    if e.kind == "move" and e.case == "A":
        return "move against a stop or to the other hand"
    if e.kind == "grasp" and not e.code.startswith("G1"):
        return {"G2": "regrasp", "G3": "transfer grasp", "G5": "contact grasp"}.get(
            e.code, "grasp among jumbled objects")
    if e.kind == "position" and not e.code.startswith("P1"):
        return "position with pressure (close or exact fit)"
    if e.kind == "release" and e.code != "RL1":
        return "contact release"
    if e.kind == "body" and not (e.code.startswith("W") or e.code.startswith("TBC")):
        return e.meaning or "body motion"
    return None


def _fail(step: Step, message: str, file: str | None, what: str = "") -> MtmError:
    return MtmError(f"{step.where}: {message}", file=file, line=step.line,
                    field=f"{step.where}{' ' + what if what else ''}")


def _object(step: Step, tracker: _Tracker, file: str | None, *, frame_ok: bool = True
            ) -> tuple[str, str]:
    """The bound object (name, frame); unbound or unknown ones are errors."""
    if not step.object:
        raise _fail(step, f"unbound object: write the object it acts on, e.g. "
                    f"'{step.element.code} ball'", file, "object")
    name, _, frame = step.object.partition(".")
    _known(step, name, tracker.scene, file, "object")
    if frame:
        if not frame_ok:
            raise _fail(step, f"'{step.object}': name the object, not a frame", file, "object")
        obj = tracker.scene.object(name)
        if frame not in obj.frames:
            raise _fail(step, f"object '{name}' has no frame '{frame}'; its frames: "
                        f"{', '.join(obj.frames) or 'none'}", file, "object")
    return name, frame


def _known(step: Step, name: str, scene: Scene, file: str | None, what: str) -> None:
    if name not in scene.objects:
        hint = difflib.get_close_matches(name, list(scene.objects), n=1)
        raise _fail(step, f"{what} '{name}' does not exist in scene '{scene.name}'"
                    + (f" (did you mean '{hint[0]}'?)" if hint else "")
                    + f"; objects: {', '.join(scene.objects)}", file, what)


def _slug(*parts: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]+", "_", "_".join(p for p in parts if p)).strip("_")


def _compile_step(step: Step, nxt: Step | None, tracker: _Tracker,
                  states: list[CompiledState], warnings: list[str], file: str | None
                  ) -> CompiledState | None:
    e = step.element
    scene = tracker.scene
    if e.kind == "reach":
        name, frame = _object(step, tracker, file)
        case, why = classify.reach_case(scene, step.object, tracker.poses)
        written = (e.case or "").strip("m")
        if written != case and not (written in "CD" and case in "CD"):
            warnings.append(f"line {step.line} {e.code}: the analysis of a run will read "
                            f"case {case} ({why})")
        return CompiledState(_slug("reach", name, frame), "reach",
                             {"target": step.object, "hand": "$hand"}, [e.code], step.line)
    if e.kind == "grasp":
        name, frame = _object(step, tracker, file, frame_ok=False)
        if not scene.object(name).graspable:
            raise _fail(step, f"'{name}' is not graspable in scene '{scene.name}'", file,
                        "object")
        code, why = classify.grasp_code(scene, name, tracker.poses)
        if code != e.code:
            warnings.append(f"line {step.line} {e.code}: the analysis of a run will read "
                            f"{code} ({why})")
        tracker.grasp(name)
        return CompiledState(_slug("grasp", name), "grasp", {"object": name, "hand": "$hand"},
                             [e.code], step.line)
    if e.kind == "move":
        return _move(step, tracker, warnings, file)
    if e.kind == "position":
        if not states or states[-1].task != "position":
            raise _fail(step, "a position follows the move (M…) that brings the object "
                        "there", file)
        target = states[-1].args["target"]
        if isinstance(target, dict):
            target["tolerance"] = classify.FIT
        else:
            warnings.append(f"line {step.line} {e.code}: a move onto an object is to an "
                            f"approximate location; the position adds no precision")
        states[-1].codes.append(e.code)
        return None
    if e.kind == "release":
        if step.object:
            name, _ = _object(step, tracker, file, frame_ok=False)
            if name != tracker.held:
                raise _fail(step, f"'{name}' is not held: "
                            f"{'nothing is' if tracker.held is None else tracker.held + ' is'}",
                            file, "object")
        tracker.held, tracker.offset = None, None
        return CompiledState("release", "release", {"hand": "$hand"}, [e.code], step.line)
    if e.kind == "eye":
        name, frame = _object(step, tracker, file)
        seconds = max(e.tmu * 0.036, MIN_FIXATE)
        return CompiledState(_slug("look", name, frame), "fixate",
                             {"target": step.object, "duration": round(seconds, 2)},
                             [e.code], step.line)
    return _walk(step, nxt, tracker, file)


def _target_xyz(step: Step, tracker: _Tracker, obj: str, file: str | None
                ) -> tuple[Any, np.ndarray]:
    """The target object or ``object.frame`` of ``-> target`` (None for ``up`` and points),
    and where the object's frame ends.
    """
    scene = tracker.scene
    target = step.target
    assert target is not None
    pose = tracker.poses[obj]
    low, high = classify.box_of(scene, obj, tracker.poses)
    lift = float(pose.translation[2] - low[2])  # the object's frame over its bottom
    if target == "up":
        rise = (step.element.distance_in or 0.0) * INCH
        return None, pose.translation + np.array([0.0, 0.0, rise])
    if _NUMBERS.match(target):
        values = [float(v) for v in target.split(",")]
        if len(values) != 3:
            raise _fail(step, f"a target point is x,y,z in metres, got '{target}'", file,
                        "target")
        return None, np.array(values)
    name, _, frame = target.partition(".")
    _known(step, name, scene, file, "target")
    if name == obj:
        raise _fail(step, f"'{obj}' cannot be moved onto itself", file, "target")
    t_obj = scene.object(name)
    if frame:
        if frame not in t_obj.frames:
            raise _fail(step, f"target '{name}' has no frame '{frame}'; its frames: "
                        f"{', '.join(t_obj.frames) or 'none'}", file, "target")
        point = (tracker.poses[name] @ t_obj.frame(frame)).translation
        return target, point + np.array([0.0, 0.0, lift + CLEARANCE])
    t_low, t_high = classify.box_of(scene, name, tracker.poses)
    top = np.array([(t_low[0] + t_high[0]) / 2, (t_low[1] + t_high[1]) / 2,
                    t_high[2] + lift + CLEARANCE])
    return name, top


def _move(step: Step, tracker: _Tracker, warnings: list[str], file: str | None
          ) -> CompiledState:
    name, frame = _object(step, tracker, file)
    if tracker.held != name:
        raise _fail(step, f"'{name}' is not held: grasp it first"
                    + (f" ({tracker.held} is held)" if tracker.held else ""), file, "object")
    if not step.target:
        raise _fail(step, f"unbound target: write where it goes, e.g. "
                    f"'{step.element.code} {step.object} -> shelf'", file, "target")
    if frame:
        raise _fail(step, "moving an object's frame to a target does not compile yet; move "
                    "the object", file, "object")
    onto, xyz = _target_xyz(step, tracker, name, file)
    approximate = step.element.case in ("B", "Bm")
    tolerance = classify.APPROXIMATE if approximate else EXACT
    args: dict[str, Any] = {"object": name}
    if step.target == "up":
        rise = float(xyz[2] - tracker.poses[name].translation[2])
        args["target"] = {"xyz": [0.0, 0.0, round(rise, 4)], "relative": True,
                          "tolerance": tolerance}
    elif onto is not None and (approximate or "." not in onto):
        args["target"] = onto  # the position task puts it on the object or at the frame
        if not approximate:
            warnings.append(f"line {step.line} {step.element.code}: a move onto an object "
                            f"is to an approximate location (case B); name a task frame or "
                            f"a point for case C")
    else:
        args["target"] = {"xyz": [round(float(v), 4) for v in xyz], "tolerance": tolerance}
    args["hand"] = "$hand"
    tracker.move(name, xyz)
    if step.target == "up":
        label = _slug("lift", name)
    else:
        where = "point" if _NUMBERS.match(step.target) else step.target.split(".")[0]
        label = _slug("move", name, "to", where)
    return CompiledState(label, "position", args, [step.element.code], step.line)


def _yaw_to(base: Pose, xy: np.ndarray) -> float:
    d = np.asarray(xy[:2]) - base.translation[:2]
    return float(math.atan2(d[1], d[0]))


def _walk(step: Step, nxt: Step | None, tracker: _Tracker, file: str | None
          ) -> CompiledState:
    e = step.element
    scene = tracker.scene
    target = step.target or step.object
    if not target:
        raise _fail(step, f"unbound target: write where to go, e.g. '{e.code} -> shelf' or "
                    f"'{e.code} -> 1.0,1.5,1.57'", file, "target")
    base = tracker.base
    yaw0 = float(base.rpy()[2])
    if _NUMBERS.match(target):
        values = [float(v) for v in target.split(",")]
        x, y = values[0], values[1]
        yaw = values[2] if len(values) == 3 else yaw0
        if e.code.startswith("TBC"):
            raise _fail(step, "a body turn faces an object: write '-> object'", file, "target")
    else:
        name = target.partition(".")[0]
        _known(step, name, scene, file, "target")
        low, high = classify.box_of(scene, name, tracker.poses)
        centre = (low + high) / 2
        if e.code.startswith("TBC"):
            x, y = float(base.translation[0]), float(base.translation[1])
            yaw = _yaw_to(base, centre)
        else:
            x, y, yaw = _stance(tracker, low, high, nxt)
    tracker.base = Pose.planar(x, y, yaw)
    tracker.carry()
    args = {"x": round(x, 4), "y": round(y, 4), "yaw": round(yaw, 4)}
    label = "turn" if e.code.startswith("TBC") else "walk"
    return CompiledState(_slug(label, "to", target.split(".")[0] if not _NUMBERS.match(target)
                               else "point"), "walk", args, [e.code], step.line)


def _stance(tracker: _Tracker, low: np.ndarray, high: np.ndarray, nxt: Step | None
            ) -> tuple[float, float, float]:
    """Where to stand before a box: facing its side nearest the base, the held object (or
    the base, with nothing held) a standoff in front of it, in line with the next target.
    """
    base_xy = tracker.base.translation[:2]
    centre = (low[:2] + high[:2]) / 2
    # the side whose outward normal points most toward the robot
    sides = [(np.array([-1.0, 0.0]), low[0]), (np.array([1.0, 0.0]), high[0]),
             (np.array([0.0, -1.0]), low[1]), (np.array([0.0, 1.0]), high[1])]
    to_robot = base_xy - centre
    normal, plane = max(sides, key=lambda s: float(s[0] @ to_robot))
    yaw = float(math.atan2(-normal[1], -normal[0]))  # face the side
    aim = centre.copy()
    aimed = False
    if nxt is not None and nxt.element.kind == "move" and nxt.target:
        name, _, frame = nxt.target.partition(".")
        if name in tracker.scene.objects:
            obj = tracker.scene.object(name)
            point = (tracker.poses[name] @ obj.frame(frame)).translation[:2] \
                if frame and frame in obj.frames else centre
            aim = np.asarray(point, dtype=float)
            aimed = True
    axis = 0 if normal[0] != 0 else 1
    face = np.array(aim, dtype=float)
    face[axis] = plane
    if tracker.held is not None and tracker.offset is not None:
        if aimed:  # in line with the next target, its centre on the side's plane
            goal = face
        else:
            lo, hi = tracker.scene.object(tracker.held).aabb(tracker.offset)
            half = float(np.max(hi[:2] - lo[:2])) / 2
            goal = face + normal * (STANDOFF + half)  # where the held object should be
        forward = np.array([math.cos(yaw), math.sin(yaw)])
        left = np.array([-math.sin(yaw), math.cos(yaw)])
        offset = tracker.offset.translation[:2]  # in the base frame: forward, left
        xy = goal - forward * offset[0] - left * offset[1]
    else:
        xy = face + normal * EMPTY_STANDOFF
    return float(xy[0]), float(xy[1]), yaw
