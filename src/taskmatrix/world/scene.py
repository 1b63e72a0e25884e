"""Scenes: fixtures, objects, moving agents and robot placements, loaded from YAML.

A scene file names a room (``bounds``, ``floor_height``), where each robot stands
(``placements``), its ``fixtures`` (fixed by default), its ``objects`` (movable by default) and
its ``agents`` (other robot models, e.g. example-robot-data's ``human``, usually scripted with a
``motion``). :func:`load_scene` checks every field; every error is a :class:`SceneError`
naming the file, line and field. Whether the things it places overlap, float or stand outside
the room needs exact geometry, and is checked a layer up
(:mod:`taskmatrix.skills.pinocchio.scene_check`). Positions are in metres, angles in
radians, times in seconds, masses in kilograms. The format: ``docs/scenes.md``.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from taskmatrix.errors import SceneError
from taskmatrix.world.pose import FloatArray, Pose, slerp
from taskmatrix.world.shapes import (
    SHAPE_TYPES,
    Box,
    Capsule,
    Cylinder,
    Mesh,
    Part,
    Shape,
    Sphere,
    aabb,
)
from taskmatrix.yamlio import Node, load_yaml

Color = tuple[float, float, float, float]
"""Red, green, blue, alpha, each in [0, 1]."""

DEFAULT_COLOR: Color = (0.7, 0.7, 0.7, 1.0)
MAX_MOUNT_HEIGHT = 3.0
"""Metres: the highest mounting height (``z``) a placement may give."""
DEFAULT_MASS = 1.0
"""Mass in kg of an object whose file gives none."""
DEFAULT_FRICTION = 0.8
"""Coefficient of (Coulomb) friction of an object whose file gives none: about wood, plastic
or rubber on wood. A physics backend uses it (``taskmatrix.backends.mujoco``); the kinematic
one does not."""
MAX_FRICTION = 5.0
"""The highest friction coefficient a scene may give (above it, a typo is likelier)."""

# -- motions ---------------------------------------------------------------------------------


def interpolate_pose(start: Pose, end: Pose, s: float) -> Pose:
    """Return the pose a fraction ``s`` in [0, 1] of the way from ``start`` to ``end``.

    Positions are interpolated linearly; the rotation turns at a constant rate about the axis
    of the relative rotation ``start.rotation.T @ end.rotation`` (the geodesic).
    """
    rotation = slerp(start.rotation, end.rotation, s)
    translation = (1.0 - s) * start.translation + s * end.translation
    return Pose(rotation, translation)


@dataclass(frozen=True, eq=False)
class Motion:
    """A scripted motion: time-stamped poses (``T_world_object`` at ``t`` seconds).

    Attributes:
        waypoints: ``(t, pose)`` pairs, times strictly increasing, at least one.
        loop: after the last waypoint, start again from the first (the motion jumps back to
            the first pose unless the last pose equals it).
    """

    waypoints: tuple[tuple[float, Pose], ...]
    loop: bool = False

    def __post_init__(self) -> None:
        waypoints = tuple((float(t), pose) for t, pose in self.waypoints)
        if not waypoints:
            raise SceneError("a motion needs at least one waypoint")
        times = [t for t, _ in waypoints]
        if any(b <= a for a, b in zip(times, times[1:], strict=False)):
            raise SceneError(f"waypoint times must strictly increase, got {times}")
        object.__setattr__(self, "waypoints", waypoints)

    @property
    def start_time(self) -> float:
        """Return the time in seconds of the first waypoint."""
        return self.waypoints[0][0]

    @property
    def end_time(self) -> float:
        """Return the time in seconds of the last waypoint."""
        return self.waypoints[-1][0]

    def pose_at(self, t: float) -> Pose:
        """Return the pose at time ``t`` seconds.

        Before the first waypoint: the first pose. Between two waypoints: position linear in
        time, rotation at a constant rate about the relative axis. After the last waypoint:
        the last pose, or, when looping, the motion repeated with period
        ``end_time - start_time``.
        """
        first_t, first_pose = self.waypoints[0]
        last_t, last_pose = self.waypoints[-1]
        if t <= first_t:
            return first_pose
        if t >= last_t:
            if not self.loop or last_t == first_t:
                return last_pose
            t = first_t + math.fmod(t - first_t, last_t - first_t)
        times = [w[0] for w in self.waypoints]
        i = int(np.searchsorted(times, t, side="right")) - 1
        t0, pose0 = self.waypoints[i]
        t1, pose1 = self.waypoints[min(i + 1, len(self.waypoints) - 1)]
        if t1 <= t0:
            return pose0
        return interpolate_pose(pose0, pose1, (t - t0) / (t1 - t0))


# -- scene contents -------------------------------------------------------------------------


@dataclass(frozen=True)
class Location:
    """Where something was written in its scene file: 1-based ``line`` (None when unknown)
    and the dotted ``field`` path (``objects[2].pose``), for messages about it.
    """

    line: int | None
    field: str


@dataclass(frozen=True, eq=False)
class SceneObject:
    """A fixture or an object of a scene.

    Attributes:
        name: unique within the scene.
        kind: ``"fixture"`` (listed under ``fixtures:``) or ``"object"``.
        parts: the shapes, each placed in the object's frame; at least one.
        pose: initial ``T_world_object``.
        mass: kilograms.
        friction: coefficient of friction (unitless, positive) of its surfaces, for a
            physics backend; :data:`DEFAULT_FRICTION` when the file gives none.
        color: (r, g, b, a), each in [0, 1].
        fixed: never moves (no motion, cannot be grasped).
        graspable: a hand may grasp it (by one of ``graspable_parts``).
        frames: named task frames, ``T_object_frame`` (e.g. ``handle``, ``nozzle``).
        graspable_parts: names of the parts a hand may hold (empty when not graspable).
        motion: scripted motion, or None.
        tags: free words that rules and behaviours may select objects by (``debris``).
        suction: when held, it takes in objects near one of its frames (a vacuum's
            nozzle), or None.
        floating: meant to hang in the air: a movable object without it must rest on
            something (see the scene check, :mod:`taskmatrix.skills.pinocchio.scene_check`).
        overlaps: names of the fixtures and objects it overlaps on purpose (a ball embedded
            in a block); the scene check does not report those pairs.
        location: where its ``pose`` is written in the scene file, or None.
    """

    name: str
    kind: Literal["fixture", "object"]
    parts: tuple[Part, ...]
    pose: Pose
    mass: float = DEFAULT_MASS
    friction: float = DEFAULT_FRICTION
    color: Color = DEFAULT_COLOR
    fixed: bool = False
    graspable: bool = False
    frames: dict[str, Pose] = field(default_factory=dict)
    graspable_parts: tuple[str, ...] = ()
    motion: Motion | None = None
    tags: tuple[str, ...] = ()
    suction: Suction | None = None
    floating: bool = False
    overlaps: tuple[str, ...] = ()
    location: Location | None = None

    def pose_at(self, t: float) -> Pose:
        """Return the scripted ``T_world_object`` at ``t`` seconds (the initial pose if none)."""
        return self.motion.pose_at(t) if self.motion is not None else self.pose

    def aabb(self, T_world_object: Pose | None = None) -> tuple[FloatArray, FloatArray]:
        """Return the world bounding box (min (3,), max (3,)), metres, at a pose (or ``pose``)."""
        return aabb(self.parts, self.pose if T_world_object is None else T_world_object)

    def part(self, name: str) -> Part:
        """Return the part called ``name``; an unknown name is a SceneError."""
        for part in self.parts:
            if part.name == name:
                return part
        known = ", ".join(p.name for p in self.parts)
        raise SceneError(f"no part '{name}' in object '{self.name}'; known: {known}")

    def frame(self, name: str) -> Pose:
        """Return the task frame ``name`` as ``T_object_frame``; unknown is a SceneError."""
        if name not in self.frames:
            known = ", ".join(self.frames) or "none"
            raise SceneError(f"no frame '{name}' on object '{self.name}'; known: {known}")
        return self.frames[name]


@dataclass(frozen=True)
class Suction:
    """What a held tool takes in: objects tagged ``takes`` that come within ``radius``
    metres of its ``frame``'s origin (their bounding box does) are removed from the world.
    """

    frame: str
    radius: float
    takes: str


@dataclass(frozen=True, eq=False)
class Agent:
    """Another robot model placed in the scene, e.g. example-robot-data's ``human``.

    Attributes:
        name: unique within the scene (shared with objects).
        model: the model's name; the robot layer resolves it.
        pose: initial ``T_world_agent`` of the agent's floor frame (z up, x forward).
        motion: scripted motion of that frame, or None.
        joints: joint values (radians or metres) by joint name; the rest stay at the default.
        frames: named frames in the agent's floor frame (``head``), for tasks to aim at.
        location: where its ``pose`` is written in the scene file, or None.
    """

    name: str
    model: str
    pose: Pose
    motion: Motion | None = None
    joints: dict[str, float] = field(default_factory=dict)
    frames: dict[str, Pose] = field(default_factory=dict)
    location: Location | None = None

    def frame(self, name: str) -> Pose:
        """Return the frame ``name`` as ``T_agent_frame``; unknown is a SceneError."""
        if name not in self.frames:
            known = ", ".join(self.frames) or "none"
            raise SceneError(f"no frame '{name}' on agent '{self.name}'; known: {known}")
        return self.frames[name]

    def pose_at(self, t: float) -> Pose:
        """Return the scripted ``T_world_agent`` at ``t`` seconds (the initial pose if none)."""
        return self.motion.pose_at(t) if self.motion is not None else self.pose


@dataclass(frozen=True, eq=False)
class Bounds:
    """The room's floor extents: ``min`` and ``max``, each shape (2,) (x, y) in metres."""

    min: FloatArray
    max: FloatArray

    def __post_init__(self) -> None:
        for name in ("min", "max"):
            vector = np.asarray(getattr(self, name), dtype=float).reshape(2).copy()
            vector.setflags(write=False)
            object.__setattr__(self, name, vector)

    def contains(self, xy: Sequence[float] | FloatArray, margin: float = 0.0) -> bool:
        """Return whether the point ``xy`` (2,) lies at least ``margin`` metres inside."""
        point = np.asarray(xy, dtype=float)[:2]
        return bool(np.all(point >= self.min + margin) and np.all(point <= self.max - margin))


@dataclass(frozen=True, eq=False)
class Scene:
    """A loaded scene.

    Attributes:
        name: the scene's name.
        source: the file it was read from, or None.
        objects: fixtures and objects by name, in file order (fixtures first).
        agents: agents by name, in file order.
        placements: where each robot stands, ``T_world_base`` on the floor, by robot name;
            ``default`` is always present. The yaw is the heading of the robot's front.
            Where none is for a robot, or where it is in collision, the robot layer finds
            the nearest free spot (``skills.pinocchio.placement``).
        heights: the mounting heights (``z``, metres above the floor) the placements give,
            by the same names: where a robot with a fixed base is mounted (on a table,
            a pedestal). A robot with a planar base stands on the floor.
        bounds: floor extents, the mobile base's limits.
        floor_height: z of the floor, metres.
        description: free text.
        bounds_given: the file gave ``bounds`` (otherwise they are the objects' floor
            extents, and the scene check has nothing to hold objects to).
        placement_locations: where each placement is written in the file, by robot name
            (the implicit ``default`` has none).
    """

    name: str
    objects: dict[str, SceneObject]
    bounds: Bounds
    placements: dict[str, Pose] = field(default_factory=lambda: {"default": Pose.identity()})
    agents: dict[str, Agent] = field(default_factory=dict)
    heights: dict[str, float] = field(default_factory=dict)
    floor_height: float = 0.0
    source: Path | None = None
    description: str = ""
    bounds_given: bool = True
    placement_locations: dict[str, Location] = field(default_factory=dict)

    def object(self, name: str) -> SceneObject:
        """Return the fixture or object called ``name``; an unknown name is a SceneError."""
        if name not in self.objects:
            raise SceneError(self._unknown("object", name, list(self.objects)))
        return self.objects[name]

    def agent(self, name: str) -> Agent:
        """Return the agent called ``name``; an unknown name is a SceneError."""
        if name not in self.agents:
            raise SceneError(self._unknown("agent", name, list(self.agents)))
        return self.agents[name]

    def placement_for(self, robot_name: str) -> Pose:
        """Return where ``robot_name`` stands (``T_world_base``), else the ``default`` spot."""
        return self.placements.get(robot_name, self.placements["default"])

    def height_for(self, robot_name: str) -> float | None:
        """Return the mounting height (metres above the floor) the placement of
        ``robot_name`` gives (else the ``default`` one's), or None when it gives none.
        """
        name = robot_name if robot_name in self.placements else "default"
        return self.heights.get(name)

    @property
    def fixtures(self) -> tuple[SceneObject, ...]:
        """Return the fixtures (kind ``fixture``), in file order."""
        return tuple(o for o in self.objects.values() if o.kind == "fixture")

    @property
    def movable_objects(self) -> tuple[SceneObject, ...]:
        """Return the objects that are not fixed, in file order."""
        return tuple(o for o in self.objects.values() if not o.fixed)

    def _unknown(self, what: str, name: str, known: list[str]) -> str:
        hint = difflib.get_close_matches(name, known, n=1)
        suggestion = f" (did you mean '{hint[0]}'?)" if hint else ""
        return (f"no {what} '{name}' in scene '{self.name}'; "
                f"known: {', '.join(known) or 'none'}{suggestion}")


# -- loading --------------------------------------------------------------------------------

_SCENE_FIELDS = ("name", "description", "bounds", "floor_height", "placements", "fixtures",
                 "objects", "agents")
_OBJECT_FIELDS = ("name", "shape", "parts", "pose", "mass", "friction", "color", "fixed",
                  "graspable", "graspable_parts", "frames", "motion", "tags", "suction",
                  "floating", "overlaps")
_AGENT_FIELDS = ("name", "model", "pose", "motion", "joints", "frames")
_PART_FIELDS = ("name", "pose")
_HEX_COLOR = re.compile(r"#([0-9a-fA-F]{6})([0-9a-fA-F]{2})?")


def load_scene(path: str | Path) -> Scene:
    """Read and check the scene file at ``path``.

    The format, in brief (see ``examples/scenes/living_room.yaml``)::

        name: living_room                      # required
        bounds: {min: [x, y], max: [x, y]}     # default: the objects' floor extents
        floor_height: 0.0
        placements: {default: {x, y, yaw}, talos: {x, y, yaw}, ...}   # yaw, z optional
        fixtures: [OBJECT, ...]                # fixed: true by default
        objects: [OBJECT, ...]                 # fixed: false by default
        agents: [{name, model, pose, motion, joints: {joint: value}, frames}, ...]

    An OBJECT has ``name``, ``pose: {xyz, rpy}`` (rpy optional, radians), either ``shape:
    SHAPE`` or ``parts: [{name, pose, SHAPE-KEY: ...}, ...]``, and optionally ``mass`` (kg,
    default 1), ``friction`` (a coefficient, default 0.8, at most 5), ``color`` ([r, g, b],
    [r, g, b, a] in [0, 1], "#rrggbb" or "#rrggbbaa"), ``fixed``, ``graspable`` (default
    false), ``graspable_parts`` (part names or indices; default all parts of a graspable
    object), ``frames: {name: {xyz, rpy, part}}`` (in the object's frame, or in
    ``part``'s) and ``motion: {loop, waypoints: [{t, xyz, rpy}]}`` (a waypoint's missing
    xyz or rpy is the previous one's; the first's, the pose's). A SHAPE is ``{box: [sx, sy,
    sz]}``, ``{cylinder: {radius, length}}``, ``{sphere: {radius}}`` or ``{sphere: r}``,
    ``{capsule: {radius, length}}`` or ``{mesh: {path, scale}}`` (path
    relative to the scene file; STL or OBJ). Unnamed parts are called ``part0``, ``part1``, …
    An object may have ``tags: [word, ...]`` and, for a tool, ``suction: {frame, radius,
    takes}``: held, it takes in the objects tagged ``takes`` that come within ``radius``
    of its ``frame``. ``floating: true`` says that a movable object hangs in the air on
    purpose, ``overlaps: [name, ...]`` names what it overlaps on purpose. The whole format,
    field by field: ``docs/scenes.md``.

    This reads the file and checks every field. Where things stand, whether they overlap,
    float or lie outside the bounds, is the scene check's (exact geometry, on coal):
    :func:`taskmatrix.skills.pinocchio.scene_check.load_checked_scene` does both, and so does
    every load of a scene to run in (``World.load``, the trials) and ``taskmatrix check``.

    Raises:
        SceneError: the file is missing or not YAML, or a field is unknown, missing or wrong;
            the message names the file, line and field.
    """
    source = Path(path)
    root = load_yaml(source, error=SceneError)
    top = root.mapping(allowed=_SCENE_FIELDS)
    name = root.child("name").str()
    description = top["description"].str() if "description" in top else ""
    floor = top["floor_height"].float() if "floor_height" in top else 0.0
    base_dir = source.resolve().parent

    objects: dict[str, SceneObject] = {}
    name_lines: dict[str, tuple[str, int | None]] = {}
    sections: tuple[tuple[Literal["fixture", "object"], str], ...] = (
        ("fixture", "fixtures"), ("object", "objects"))
    overlap_nodes: list[tuple[str, Node]] = []
    for kind, key in sections:
        if key not in top:
            continue
        for node in top[key].list():
            obj = _parse_object(node, kind, base_dir)
            _claim_name(node.child("name"), kind, name_lines)
            objects[obj.name] = obj
            if node.has("overlaps"):
                overlap_nodes.append((obj.name, node.child("overlaps")))
    for obj_name, node in overlap_nodes:
        _check_overlap_names(node, obj_name, objects)
    agents: dict[str, Agent] = {}
    for node in top["agents"].list() if "agents" in top else []:
        agent = _parse_agent(node)
        _claim_name(node.child("name"), "agent", name_lines)
        agents[agent.name] = agent

    bounds = _parse_bounds(top["bounds"]) if "bounds" in top else _bounds_of(objects)
    placements, heights, placement_locations = _parse_placements(top.get("placements"), floor)
    return Scene(name=name, objects=objects, bounds=bounds, placements=placements,
                 agents=agents, floor_height=floor, source=source, description=description,
                 bounds_given="bounds" in top, placement_locations=placement_locations,
                 heights=heights)


def _location(node: Node) -> Location:
    return Location(node.line, node.field)


def _check_overlap_names(node: Node, name: str, objects: dict[str, SceneObject]) -> None:
    for item in node.list():
        other = item.str()
        if other == name:
            raise item.fail(f"'{name}' cannot overlap itself (its parts may overlap anyway)")
        if other not in objects:
            hint = difflib.get_close_matches(other, list(objects), n=1)
            suggestion = f" (did you mean '{hint[0]}'?)" if hint else ""
            raise item.fail(f"no fixture or object '{other}' in this scene for '{name}' to "
                            f"overlap{suggestion}")


def _claim_name(node: Node, kind: str, seen: dict[str, tuple[str, int | None]]) -> None:
    name = node.str()
    if name in seen:
        other_kind, other_line = seen[name]
        where = f" at line {other_line}" if other_line is not None else ""
        raise node.fail(f"duplicate name '{name}': already used by the {other_kind}{where}")
    seen[name] = (kind, node.line)


def _check_radians(node: Node, value: float) -> float:
    if abs(value) > 2.0 * math.pi + 1e-9:
        raise node.fail(f"angles are in radians; {value} is more than 2π (degrees?)")
    return value


def _parse_vector3(node: Node) -> FloatArray:
    return np.array(node.floats(3))


def _parse_rpy(node: Node) -> FloatArray:
    items = node.list()
    if len(items) != 3:
        raise node.fail(f"expected a list of 3 angles (roll, pitch, yaw), got {len(items)} items")
    return np.array([_check_radians(item, item.float()) for item in items])


def _parse_pose(node: Node, *, extra: Sequence[str] = (), xyz_required: bool = True) -> Pose:
    fields = node.mapping(allowed=("xyz", "rpy", *extra))
    if "xyz" in fields:
        xyz = _parse_vector3(fields["xyz"])
    elif xyz_required:
        raise node.fail("missing required field 'xyz'")
    else:
        xyz = np.zeros(3)
    rpy = _parse_rpy(fields["rpy"]) if "rpy" in fields else np.zeros(3)
    return Pose.from_xyz_rpy(xyz, rpy)


def _parse_color(node: Node) -> Color:
    if isinstance(node.value, str):
        match = _HEX_COLOR.fullmatch(node.value.strip())
        if match is None:
            raise node.fail(f"expected a colour '#rrggbb', got '{node.value}'")
        digits = match.group(1) + (match.group(2) or "ff")
        r, g, b, a = (int(digits[i:i + 2], 16) / 255.0 for i in range(0, 8, 2))
        return (r, g, b, a)
    items = node.list() if node.is_list() else None
    if items is None or len(items) not in (3, 4):
        raise node.fail("expected a colour [r, g, b], [r, g, b, a] (each in [0, 1]) or '#rrggbb'")
    values = []
    for item in items:
        value = item.float()
        if not 0.0 <= value <= 1.0:
            raise item.fail(f"colour components must be in [0, 1], got {value}")
        values.append(value)
    if len(values) == 3:
        values.append(1.0)
    return (values[0], values[1], values[2], values[3])


def _parse_shape(key: str, node: Node, base_dir: Path) -> Shape:
    if key == "box":
        return Box(np.array(node.floats(3, positive=True)))
    if key == "sphere":
        if node.is_mapping():
            node.mapping(allowed=("radius",))
            return Sphere(node.child("radius").float(positive=True))
        return Sphere(node.float(positive=True))
    if key in ("cylinder", "capsule"):
        node.mapping(allowed=("radius", "length"))
        radius = node.child("radius").float(positive=True)
        length = node.child("length").float(positive=True)
        return Cylinder(radius, length) if key == "cylinder" else Capsule(radius, length)
    fields = node.mapping(allowed=("path", "scale"))  # mesh
    path_node = node.child("path")
    if "scale" not in fields:
        scale = np.ones(3)
    elif fields["scale"].is_list():
        scale = np.array(fields["scale"].floats(3, positive=True))
    else:
        scale = np.full(3, fields["scale"].float(positive=True))
    try:
        return Mesh.load(base_dir / path_node.str(), scale)
    except SceneError as exc:
        raise path_node.fail(f"{exc.message}: {exc.file}") from exc


def _split_shape(node: Node, others: Sequence[str]) -> tuple[str, Node]:
    """Return the one shape key of a mapping and its value; other keys must be in ``others``."""
    shape_keys = []
    for key, child in node.mapping().items():
        if key in SHAPE_TYPES:
            shape_keys.append((key, child))
        elif key not in others:
            hint = difflib.get_close_matches(key, [*SHAPE_TYPES, *others], n=1)
            suggestion = f" (did you mean '{hint[0]}'?)" if hint else ""
            extra = f"; other fields: {', '.join(others)}" if others else ""
            raise child.fail(f"unknown shape type '{key}'{suggestion}; known shapes: "
                             f"{', '.join(SHAPE_TYPES)}{extra}")
    if not shape_keys:
        raise node.fail(f"missing the shape: one of {', '.join(SHAPE_TYPES)}")
    if len(shape_keys) > 1:
        raise shape_keys[1][1].fail(
            f"one shape per part, got {' and '.join(k for k, _ in shape_keys)}; "
            "use 'parts' for a compound")
    return shape_keys[0]


def _parse_parts(fields: dict[str, Node], node: Node, base_dir: Path) -> tuple[Part, ...]:
    if "shape" in fields and "parts" in fields:
        raise fields["parts"].fail("give either 'shape' or 'parts', not both")
    if "shape" in fields:
        key, value = _split_shape(fields["shape"], ())
        return (Part(_parse_shape(key, value, base_dir), Pose.identity(), "part0"),)
    if "parts" not in fields:
        raise node.fail("missing required field 'shape' (or 'parts')")
    part_nodes = fields["parts"].list()
    if not part_nodes:
        raise fields["parts"].fail("an object needs at least one part")
    parts: list[Part] = []
    for i, part_node in enumerate(part_nodes):
        key, value = _split_shape(part_node, _PART_FIELDS)
        sub = part_node.mapping()
        name = sub["name"].str() if "name" in sub else f"part{i}"
        if any(p.name == name for p in parts):
            raise (sub.get("name") or part_node).fail(f"duplicate part name '{name}'")
        pose = _parse_pose(sub["pose"]) if "pose" in sub else Pose.identity()
        parts.append(Part(_parse_shape(key, value, base_dir), pose, name))
    return tuple(parts)


def _parse_motion(node: Node, initial: Pose) -> Motion:
    fields = node.mapping(allowed=("loop", "waypoints"))
    loop = fields["loop"].bool() if "loop" in fields else False
    waypoint_nodes = node.child("waypoints").list()
    if not waypoint_nodes:
        raise fields["waypoints"].fail("a motion needs at least one waypoint")
    waypoints: list[tuple[float, Pose]] = []
    xyz, rotation = initial.translation, initial.rotation
    for wp in waypoint_nodes:
        wp_fields = wp.mapping(allowed=("t", "xyz", "rpy"))
        t_node = wp.child("t")
        t = t_node.float(nonnegative=True)
        if waypoints and t <= waypoints[-1][0]:
            raise t_node.fail(f"waypoint times must strictly increase: t={t} comes after "
                              f"t={waypoints[-1][0]}")
        if "xyz" in wp_fields:
            xyz = _parse_vector3(wp_fields["xyz"])
        if "rpy" in wp_fields:
            rotation = Pose.from_xyz_rpy((0, 0, 0), _parse_rpy(wp_fields["rpy"])).rotation
        waypoints.append((t, Pose(rotation, xyz)))
    return Motion(tuple(waypoints), loop)


def _parse_frames(node: Node, parts: tuple[Part, ...], object_name: str) -> dict[str, Pose]:
    frames: dict[str, Pose] = {}
    for frame_name, frame_node in node.items():
        T_reference_frame = _parse_pose(frame_node, extra=("part",), xyz_required=False)
        if frame_node.has("part"):
            part_node = frame_node.child("part")
            part_name = part_node.str()
            match = [p for p in parts if p.name == part_name]
            if not match:
                known = ", ".join(p.name for p in parts)
                raise part_node.fail(f"no part '{part_name}' in object '{object_name}' for "
                                     f"frame '{frame_name}'; known parts: {known}")
            T_reference_frame = match[0].T_object_part @ T_reference_frame
        frames[frame_name] = T_reference_frame
    return frames


def _parse_graspable_parts(node: Node, parts: tuple[Part, ...], object_name: str
                           ) -> tuple[str, ...]:
    names = [p.name for p in parts]
    chosen: list[str] = []
    items = node.list()
    if not items:
        raise node.fail("name at least one part (or leave the field out: all parts)")
    for item in items:
        if isinstance(item.value, int) and not isinstance(item.value, bool):
            if not 0 <= item.value < len(parts):
                raise item.fail(f"no part {item.value} in object '{object_name}', which has "
                                f"{len(parts)} part(s)")
            chosen.append(names[item.value])
            continue
        name = item.str()
        if name not in names:
            hint = difflib.get_close_matches(name, names, n=1)
            suggestion = f" (did you mean '{hint[0]}'?)" if hint else ""
            raise item.fail(f"no part '{name}' in object '{object_name}'{suggestion}; "
                            f"known parts: {', '.join(names)}")
        chosen.append(name)
    return tuple(dict.fromkeys(chosen))


def _parse_object(node: Node, kind: Literal["fixture", "object"], base_dir: Path
                  ) -> SceneObject:
    fields = node.mapping(allowed=_OBJECT_FIELDS)
    name = node.child("name").str()
    parts = _parse_parts(fields, node, base_dir)
    pose = _parse_pose(node.child("pose"))
    mass = fields["mass"].float(positive=True) if "mass" in fields else DEFAULT_MASS
    friction = DEFAULT_FRICTION
    if "friction" in fields:
        friction = fields["friction"].float(positive=True)
        if friction > MAX_FRICTION:
            raise fields["friction"].fail(
                f"friction {friction} is a coefficient (about 0.2 to 1.5), at most "
                f"{MAX_FRICTION:g}")
    color = _parse_color(fields["color"]) if "color" in fields else DEFAULT_COLOR
    fixed = fields["fixed"].bool() if "fixed" in fields else kind == "fixture"
    graspable = fields["graspable"].bool() if "graspable" in fields else False
    if fixed and graspable:
        at = fields.get("graspable") or fields.get("fixed") or node
        raise at.fail(f"'{name}' cannot be both fixed and graspable"
                      + (" (fixtures are fixed unless 'fixed: false')" if kind == "fixture"
                         else ""))
    graspable_parts: tuple[str, ...] = ()
    if "graspable_parts" in fields:
        if not graspable:
            raise fields["graspable_parts"].fail(
                f"'{name}' is not graspable; set 'graspable: true' or remove this field")
        graspable_parts = _parse_graspable_parts(fields["graspable_parts"], parts, name)
    elif graspable:
        graspable_parts = tuple(p.name for p in parts)
    frames = _parse_frames(fields["frames"], parts, name) if "frames" in fields else {}
    motion = None
    if "motion" in fields:
        if fixed:
            raise fields["motion"].fail(f"'{name}' is fixed and cannot have a motion; "
                                        "set 'fixed: false'")
        motion = _parse_motion(fields["motion"], pose)
    tags = tuple(fields["tags"].strs()) if "tags" in fields else ()
    suction = None
    if "suction" in fields:
        fields["suction"].mapping(allowed=("frame", "radius", "takes"))
        frame_node = fields["suction"].child("frame")
        if frame_node.str() not in frames:
            raise frame_node.fail(f"'{name}' has no frame '{frame_node.str()}'; its frames: "
                                  f"{', '.join(frames) or 'none'}")
        suction = Suction(frame_node.str(), fields["suction"].child("radius").float(
            positive=True), fields["suction"].child("takes").str())
    floating = fields["floating"].bool() if "floating" in fields else False
    overlaps = tuple(dict.fromkeys(fields["overlaps"].strs())) if "overlaps" in fields else ()
    return SceneObject(name=name, kind=kind, parts=parts, pose=pose, mass=mass,
                       friction=friction, color=color, fixed=fixed, graspable=graspable,
                       frames=frames, graspable_parts=graspable_parts, motion=motion, tags=tags,
                       suction=suction, floating=floating, overlaps=overlaps,
                       location=_location(node.child("pose")))


def _parse_agent(node: Node) -> Agent:
    fields = node.mapping(allowed=_AGENT_FIELDS)
    name = node.child("name").str()
    model = node.child("model").str()
    pose = _parse_pose(node.child("pose"))
    motion = _parse_motion(fields["motion"], pose) if "motion" in fields else None
    joints = ({joint: value.float() for joint, value in fields["joints"].items()}
              if "joints" in fields else {})
    frames = _parse_frames(fields["frames"], (), name) if "frames" in fields else {}
    return Agent(name=name, model=model, pose=pose, motion=motion, joints=joints,
                 frames=frames, location=_location(node.child("pose")))


def _parse_placements(node: Node | None, floor: float
                      ) -> tuple[dict[str, Pose], dict[str, float], dict[str, Location]]:
    """The placements (x, y, the yaw of the robot's front), the mounting heights given, and
    where each placement is written (the scene check refuses one outside the bounds).
    """
    placements = {"default": Pose.planar(0.0, 0.0, 0.0, floor)}
    heights: dict[str, float] = {}
    locations: dict[str, Location] = {}
    if node is None:
        return placements, heights, locations
    for robot, entry in node.items():
        entry.mapping(allowed=("x", "y", "yaw", "z"))
        x = entry.child("x").float()
        y = entry.child("y").float()
        yaw_node = entry.get("yaw")
        yaw = _check_radians(yaw_node, yaw_node.float()) if yaw_node is not None else 0.0
        z_node = entry.get("z")
        if z_node is not None:
            z = z_node.float()
            if not 0.0 <= z <= MAX_MOUNT_HEIGHT:
                raise z_node.fail(f"{z} m: z is the mounting height of a fixed base, metres "
                                  f"above the floor, from 0 to {MAX_MOUNT_HEIGHT:g} (a table "
                                  "top is about 0.75)")
            heights[robot] = z
        placements[robot] = Pose.planar(x, y, yaw, floor)
        locations[robot] = _location(entry)
    return placements, heights, locations


def _parse_bounds(node: Node) -> Bounds:
    node.mapping(allowed=("min", "max"))
    low: FloatArray = np.array(node.child("min").floats(2), dtype=float)
    high_node = node.child("max")
    high: FloatArray = np.array(high_node.floats(2), dtype=float)
    if np.any(high <= low):
        raise high_node.fail(f"max {high.tolist()} must exceed min {low.tolist()} on x and y")
    return Bounds(low, high)


def _bounds_of(objects: dict[str, SceneObject]) -> Bounds:
    """Return the floor extents of all objects, or ±5 m for an empty scene."""
    if not objects:
        return Bounds(np.array([-5.0, -5.0]), np.array([5.0, 5.0]))
    boxes = [o.aabb() for o in objects.values()]
    low = np.min([b[0][:2] for b in boxes], axis=0)
    high = np.max([b[1][:2] for b in boxes], axis=0)
    return Bounds(low, high)
