r"""MoveIt in: a ``PlanningScene`` and a ``MotionPlanRequest`` read from YAML or JSON.

The files are the messages as ``moveit_msgs`` writes them (``rostopic echo``, ``ros2 topic
echo``, rosbridge's JSON): nested mappings with the messages' field names. Both ROS 1 and
ROS 2 spellings are read (a header's ``stamp`` with ``secs`` or ``sec``, a ``byte`` written
``0`` or ``b'\\x00'``), and every field may be left out, taking the message's default. This
module is pure data (no Pinocchio): it reads and checks every field, naming the file, line
and field of what is wrong (a :class:`~taskmatrix.errors.MoveItError`), and
:func:`to_scene` turns a planning scene into a taskmatrix :class:`~taskmatrix.world.scene.Scene`
once the caller (the robot layer, which knows the robot's links) says where each
``header.frame_id`` is. What each field becomes, and what is refused: ``docs/planning.md``.

Conventions:

- **Frames.** MoveIt's planning frame is taskmatrix's world frame. A ``header.frame_id`` is
  the world (one of :data:`WORLD_FRAMES`), a link of the robot (placed where the robot's
  start state puts it), or a child of ``fixed_frame_transforms``.
- **Shapes** (``shape_msgs/SolidPrimitive``): ``BOX`` ``[x, y, z]`` (full sizes),
  ``SPHERE`` ``[radius]``, ``CYLINDER`` ``[height, radius]`` and ``CONE`` ``[height,
  radius]`` along local z, centred on their bounding box (a cone's base at ``-height/2``,
  its tip at ``+height/2``). A cone, and a ``shape_msgs/Mesh`` given by its vertices and
  triangles, become triangle meshes written once as binary STL files under
  ``$TASKMATRIX_CACHE/moveit`` (default ``~/.cache/taskmatrix/moveit``), named by a hash of
  their content; a cone's base is the polygon of :data:`CONE_SEGMENTS` sides about its
  circle (circumscribed: the mesh holds the whole cone).
- **Poses**: ``position {x, y, z}`` in metres and ``orientation {x, y, z, w}`` (a unit
  quaternion; another length is normalised, a zero one refused). A collision object's
  ``pose`` places it in its header's frame, its ``primitive_poses`` and ``mesh_poses``
  place its shapes in it (a message without ``pose``, before MoveIt 1.1, has them in the
  header's frame: the same with ``pose`` the identity).
- **Operations** apply in file order: ``ADD`` (0) adds or replaces, ``REMOVE`` (1) removes
  (every object when ``id`` is empty), ``APPEND`` (2) adds shapes, ``MOVE`` (3) sets the
  pose of an object already there.
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import struct
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from taskmatrix.errors import MoveItError, SceneError
from taskmatrix.world.pose import FloatArray, Pose
from taskmatrix.world.scene import DEFAULT_COLOR, Bounds, Color, Location, Scene, SceneObject
from taskmatrix.world.shapes import Box, Cylinder, Mesh, Part, Shape, Sphere
from taskmatrix.yamlio import Node, load_yaml

WORLD_FRAMES = ("", "world", "map", "odom", "odom_combined")
"""Frame ids that name MoveIt's planning frame, taskmatrix's world frame."""

PRIMITIVE_TYPES = {1: "BOX", 2: "SPHERE", 3: "CYLINDER", 4: "CONE"}
"""``shape_msgs/SolidPrimitive`` types read (``PRISM``, 5, is not)."""

OPERATIONS = {0: "ADD", 1: "REMOVE", 2: "APPEND", 3: "MOVE"}
"""``moveit_msgs/CollisionObject`` operations."""

CONE_SEGMENTS = 32
"""Sides of the polygon a cone's base becomes."""

SCENE_KEYS = ("name", "robot_state", "robot_model_name", "robot_model_root",
              "fixed_frame_transforms", "allowed_collision_matrix", "link_padding",
              "link_scale", "object_colors", "world", "is_diff")
"""The fields of ``moveit_msgs/PlanningScene``."""

_MOVEIT_ONLY = set(SCENE_KEYS) - {"name"}

_HEADER = ("seq", "stamp", "frame_id")
_POSE = ("position", "orientation")
_OBJECT = ("header", "pose", "id", "type", "primitives", "primitive_poses", "meshes",
           "mesh_poses", "planes", "plane_poses", "subframe_names", "subframe_poses",
           "connected_objects", "frame_names", "named_frames", "operation")
_REQUEST = ("workspace_parameters", "start_state", "goal_constraints", "path_constraints",
            "trajectory_constraints", "reference_trajectories", "pipeline_id", "planner_id",
            "group_name", "num_planning_attempts", "allowed_planning_time",
            "max_velocity_scaling_factor", "max_acceleration_scaling_factor",
            "cartesian_speed_limited_link", "max_cartesian_speed")
_CONSTRAINTS = ("name", "joint_constraints", "position_constraints",
                "orientation_constraints", "visibility_constraints", "path_constraints")
_ROBOT_STATE = ("joint_state", "multi_dof_joint_state", "attached_collision_objects",
                "is_diff")


@dataclass(frozen=True)
class Where:
    """Where a value is written: its ``file``, 1-based ``line`` and dotted ``field``."""

    file: str
    line: int | None
    field: str

    def fail(self, message: str) -> MoveItError:
        """A :class:`MoveItError` naming this place."""
        return MoveItError(message, file=self.file, line=self.line, field=self.field or None)


def _where(node: Node) -> Where:
    return Where(node.file, node.line, node.field)


def _fail(node: Node, message: str) -> MoveItError:
    return MoveItError(message, file=node.file, line=node.line, field=node.field or None)


# -- messages: the small ones --------------------------------------------------------------


def _number(node: Node | None, default: float = 0.0) -> float:
    return default if node is None else node.float()


def _text(node: Node | None) -> str:
    """A string field; empty when absent or written empty."""
    if node is None or node.value is None or node.value == "":
        return ""
    return node.str()


def _list(node: Node | None) -> list[Node]:
    return [] if node is None or node.value is None else node.list()


def _vector(node: Node | None) -> FloatArray:
    if node is None:
        return np.zeros(3)
    m = node.mapping(allowed=("x", "y", "z"))
    return np.array([_number(m.get(k)) for k in ("x", "y", "z")])


def _quaternion(node: Node | None) -> FloatArray:
    """A rotation matrix (3, 3) from ``{x, y, z, w}``; absent: the identity."""
    if node is None:
        return np.eye(3)
    m = node.mapping(allowed=("x", "y", "z", "w"))
    q = np.array([_number(m.get(k)) for k in ("x", "y", "z", "w")])
    norm = float(np.linalg.norm(q))
    if norm < 1e-9:
        raise _fail(node, "a quaternion of zero length is no rotation (the identity is "
                          "{x: 0, y: 0, z: 0, w: 1})")
    return np.asarray(Rotation.from_quat(q / norm).as_matrix())


def _pose(node: Node | None) -> Pose:
    if node is None:
        return Pose.identity()
    m = node.mapping(allowed=_POSE)
    return Pose(_quaternion(m.get("orientation")), _vector(m.get("position")))


def _transform(node: Node) -> Pose:
    """A ``geometry_msgs/Transform``: ``translation`` and ``rotation``."""
    m = node.mapping(allowed=("translation", "rotation"))
    return Pose(_quaternion(m.get("rotation")), _vector(m.get("translation")))


def _frame_id(node: Node | None) -> tuple[str, Where | None]:
    """A header's ``frame_id`` (without a leading ``/``, as tf2 reads it) and where."""
    if node is None:
        return "", None
    node.mapping(allowed=_HEADER)
    frame = node.get("frame_id")
    if frame is None:
        return "", _where(node)
    return _text(frame).lstrip("/"), _where(frame)


_BYTE = re.compile(r"b'\\x([0-9a-fA-F]{2})'")


def _byte(node: Node | None, names: dict[int, str]) -> int:
    r"""A ``byte`` field: a number, ROS 2's ``b'\\x00'``, or one of ``names``' values."""
    if node is None:
        return 0
    value = node.value
    if isinstance(value, str):
        match = _BYTE.fullmatch(value.strip())
        if match is not None:
            value = int(match.group(1), 16)
        else:
            by_name = {v: k for k, v in names.items()}
            if value.upper() in by_name:
                value = by_name[value.upper()]
    if isinstance(value, bool) or not isinstance(value, int):
        raise _fail(node, f"expected a number, got {value!r}")
    if value not in names:
        known = ", ".join(f"{k} ({v})" for k, v in names.items())
        raise _fail(node, f"unknown value {value}; known: {known}")
    return value


# -- shapes ----------------------------------------------------------------------------------


def cache_dir() -> Path:
    """Where the meshes of cones and inline meshes are written (``$TASKMATRIX_CACHE/moveit``)."""
    root = os.environ.get("TASKMATRIX_CACHE")
    base = Path(root) if root else Path.home() / ".cache" / "taskmatrix"
    return base / "moveit"


def mesh_file(vertices: FloatArray, triangles: np.ndarray) -> Path:
    """A binary STL file of the triangles (T, 3) over the vertices (V, 3), metres.

    Written once to :func:`cache_dir`, named by a hash of the content; the same mesh is the
    same file.
    """
    v = np.ascontiguousarray(vertices, dtype="<f4")
    t = np.ascontiguousarray(triangles, dtype="<u4")
    key = hashlib.sha256(v.tobytes() + b"|" + t.tobytes()).hexdigest()[:24]
    path = cache_dir() / f"{key}.stl"
    if path.is_file():
        return path
    corners = v[t]  # (T, 3, 3)
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    lengths = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.where(lengths > 0, normals / np.where(lengths > 0, lengths, 1), 0.0)
    record = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    data = np.zeros(len(t), dtype=record)
    data["normal"] = normals
    data["v"] = corners
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(f".{os.getpid()}.part")
    partial.write_bytes(b"taskmatrix moveit mesh".ljust(80, b" ")
                        + struct.pack("<I", len(t)) + data.tobytes())
    partial.replace(path)  # whole or not at all, even with several processes
    return path


def cone_mesh(height: float, radius: float, segments: int = CONE_SEGMENTS
              ) -> tuple[FloatArray, np.ndarray]:
    """Vertices (segments + 2, 3) and triangles (2 segments, 3) of a cone along z.

    Centred on its bounding box, tip up; its base is the regular polygon circumscribing
    the circle of ``radius``, so that the mesh holds the cone.
    """
    outer = radius / math.cos(math.pi / segments)
    angles = 2 * math.pi * np.arange(segments) / segments
    rim = np.column_stack([outer * np.cos(angles), outer * np.sin(angles),
                           np.full(segments, -height / 2)])
    vertices = np.vstack([rim, [0.0, 0.0, height / 2], [0.0, 0.0, -height / 2]])
    tip, centre = segments, segments + 1
    k = np.arange(segments)
    nxt = (k + 1) % segments
    sides = np.column_stack([k, nxt, np.full(segments, tip)])
    bottom = np.column_stack([nxt, k, np.full(segments, centre)])
    return vertices, np.vstack([sides, bottom])


def _primitive(node: Node) -> Shape:
    m = node.mapping(allowed=("type", "dimensions", "polygon"))
    type_node = node.child("type")
    kind = type_node.value
    if isinstance(kind, str) and kind.upper() in PRIMITIVE_TYPES.values():
        kind = {v: k for k, v in PRIMITIVE_TYPES.items()}[kind.upper()]
    if isinstance(kind, bool) or not isinstance(kind, int) or kind not in PRIMITIVE_TYPES:
        known = ", ".join(f"{k} ({v})" for k, v in PRIMITIVE_TYPES.items())
        extra = " (5, PRISM, is not read: give a mesh)" if kind == 5 else ""
        raise _fail(type_node, f"unknown primitive type {kind!r}{extra}; known: {known}")
    dims_node = m.get("dimensions")
    if dims_node is None:
        raise _fail(node, f"a {PRIMITIVE_TYPES[kind]} needs its 'dimensions'")
    dims = dims_node.floats(positive=True)
    need = {1: 3, 2: 1, 3: 2, 4: 2}[kind]
    layout = {1: "[x, y, z]", 2: "[radius]", 3: "[height, radius]", 4: "[height, radius]"}
    if len(dims) < need:
        raise _fail(dims_node, f"a {PRIMITIVE_TYPES[kind]} has dimensions {layout[kind]}, "
                               f"got {len(dims)} number(s)")
    if kind == 1:
        return Box(np.array(dims[:3]))
    if kind == 2:
        return Sphere(dims[0])
    if kind == 3:
        return Cylinder(radius=dims[1], length=dims[0])
    vertices, triangles = cone_mesh(dims[0], dims[1])
    return Mesh.load(mesh_file(vertices, triangles))


def _mesh(node: Node) -> Shape:
    m = node.mapping(allowed=("triangles", "vertices"))
    vertices = np.array([_vector(v) for v in _list(m.get("vertices"))]).reshape(-1, 3)
    if len(vertices) < 3:
        raise _fail(m.get("vertices") or node, "a mesh needs at least 3 vertices")
    triangles = []
    for tri in _list(m.get("triangles")):
        indices_node = tri.child("vertex_indices") if tri.is_mapping() else tri
        if tri.is_mapping():
            tri.mapping(allowed=("vertex_indices",))
        items = indices_node.list()
        if len(items) != 3:
            raise _fail(indices_node, f"a triangle has 3 vertex indices, got {len(items)}")
        indices = [item.int(minimum=0) for item in items]
        if max(indices) >= len(vertices):
            raise _fail(indices_node, f"vertex index {max(indices)} beyond the mesh's "
                                      f"{len(vertices)} vertices")
        triangles.append(indices)
    if not triangles:
        raise _fail(m.get("triangles") or node, "a mesh needs at least one triangle")
    return Mesh.load(mesh_file(vertices, np.array(triangles)))


def _shapes(fields: dict[str, Node], shapes_key: str, poses_key: str,
            read: Callable[[Node], Shape], prefix: str, start: int) -> list[Part]:
    shapes = _list(fields.get(shapes_key))
    poses = _list(fields.get(poses_key))
    if poses_key in fields and len(poses) != len(shapes):
        raise _fail(fields[poses_key], f"{len(poses)} pose(s) for {len(shapes)} "
                                       f"{shapes_key}: one pose each")
    parts = []
    for i, shape_node in enumerate(shapes):
        pose = _pose(poses[i]) if poses else Pose.identity()
        parts.append(Part(read(shape_node), pose, f"{prefix}{start + i}"))
    return parts


# -- the planning scene -----------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class MoveItObject:
    """A collision object of the scene's world, after the operations.

    Attributes:
        id: its name.
        frame_id: the frame its ``pose`` is in (see :data:`WORLD_FRAMES`).
        pose: ``T_frame_object``.
        parts: its shapes, in its frame (``primitive0``, ``mesh0``, ...).
        subframes: named frames, ``T_object_subframe``.
        where: where it is written (its ``pose``, else the object).
        frame_where: where its ``frame_id`` is written.
    """

    id: str
    frame_id: str
    pose: Pose
    parts: tuple[Part, ...]
    subframes: dict[str, Pose]
    where: Where
    frame_where: Where


@dataclass(frozen=True)
class JointValue:
    """A joint's position (radians or metres) from a ``sensor_msgs/JointState``."""

    name: str
    position: float
    where: Where | None = None

    def fail(self, message: str) -> MoveItError:
        """A :class:`MoveItError` naming where the joint is written, when known."""
        return self.where.fail(message) if self.where is not None else MoveItError(message)


@dataclass(frozen=True, eq=False)
class MultiDofValue:
    """A multi-DOF joint's transform (a virtual joint: the robot's root in its parent)."""

    name: str
    transform: Pose
    where: Where


@dataclass(frozen=True, eq=False)
class RobotStateSpec:
    """A ``moveit_msgs/RobotState``: joint positions and multi-DOF joints' transforms."""

    joints: tuple[JointValue, ...] = ()
    multi_dof: tuple[MultiDofValue, ...] = ()


@dataclass(frozen=True)
class CollisionMatrix:
    """The ``allowed_collision_matrix``: pairs allowed to touch, and defaults by name."""

    allowed: dict[frozenset[str], bool] = field(default_factory=dict)
    defaults: dict[str, bool] = field(default_factory=dict)

    def allows(self, a: str, b: str) -> bool:
        """Whether ``a`` and ``b`` may touch: their entry, else either one's default."""
        pair = frozenset((a, b))
        if pair in self.allowed:
            return self.allowed[pair]
        return self.defaults.get(a, False) or self.defaults.get(b, False)


@dataclass(frozen=True, eq=False)
class FixedFrame:
    """A frame of ``fixed_frame_transforms``: ``child`` at ``T_parent_child``."""

    parent: str
    child: str
    T_parent_child: Pose
    where: Where


@dataclass(frozen=True, eq=False)
class MoveItScene:
    """A ``moveit_msgs/PlanningScene`` as read (:func:`load_planning_scene`)."""

    name: str
    source: Path
    objects: dict[str, MoveItObject]
    robot_state: RobotStateSpec
    collision_matrix: CollisionMatrix
    colors: dict[str, Color]
    fixed_frames: tuple[FixedFrame, ...]
    robot_model_name: str = ""


def is_planning_scene(path: str | Path) -> bool:
    """Whether the file at ``path`` is a MoveIt planning scene rather than a taskmatrix
    scene: a ``.json`` file, or a mapping with a field only ``PlanningScene`` has
    (``world``, ``robot_state``, ``allowed_collision_matrix``, ...). A file that cannot be
    read is not one (its loader says why).
    """
    p = Path(path)
    if p.suffix.lower() == ".json":
        return True
    try:
        root = load_yaml(p, error=SceneError)
    except SceneError:
        return False
    return root.is_mapping() and bool(_MOVEIT_ONLY & set(root.mapping()))


def _robot_state(node: Node | None) -> RobotStateSpec:
    if node is None or node.value is None:
        return RobotStateSpec()
    m = node.mapping(allowed=_ROBOT_STATE)
    joints: list[JointValue] = []
    js = m.get("joint_state")
    if js is not None and js.value is not None:
        jm = js.mapping(allowed=("header", "name", "position", "velocity", "effort"))
        names = _list(jm.get("name"))
        positions = _list(jm.get("position"))
        if names and len(positions) != len(names):
            raise _fail(jm.get("position") or js, f"{len(positions)} position(s) for "
                                                  f"{len(names)} joint name(s)")
        seen: set[str] = set()
        for name_node, value_node in zip(names, positions, strict=False):
            name = name_node.str()
            if name in seen:
                raise _fail(name_node, f"joint '{name}' is named twice")
            seen.add(name)
            joints.append(JointValue(name, value_node.float(), _where(name_node)))
    multi: list[MultiDofValue] = []
    md = m.get("multi_dof_joint_state")
    if md is not None and md.value is not None:
        mm = md.mapping(allowed=("header", "joint_names", "transforms", "twist", "wrench"))
        names = _list(mm.get("joint_names"))
        transforms = _list(mm.get("transforms"))
        if len(transforms) != len(names):
            raise _fail(mm.get("transforms") or md, f"{len(transforms)} transform(s) for "
                                                    f"{len(names)} joint name(s)")
        for name_node, t_node in zip(names, transforms, strict=True):
            multi.append(MultiDofValue(name_node.str(), _transform(t_node), _where(name_node)))
    attached = _list(m.get("attached_collision_objects"))
    if attached:
        raise _fail(m["attached_collision_objects"], "attached collision objects are not "
                    "read: put the object in the world (a hand grasps it with 'grasp')")
    return RobotStateSpec(tuple(joints), tuple(multi))


def _collision_matrix(node: Node | None) -> CollisionMatrix:
    if node is None or node.value is None:
        return CollisionMatrix()
    m = node.mapping(allowed=("entry_names", "entry_values", "default_entry_names",
                              "default_entry_values"))
    names = [n.str() for n in _list(m.get("entry_names"))]
    rows = _list(m.get("entry_values"))
    if len(rows) != len(names):
        raise _fail(m.get("entry_values") or node, f"{len(rows)} row(s) for {len(names)} "
                                                   "entry name(s): one row each")
    allowed: dict[frozenset[str], bool] = {}
    for name, row in zip(names, rows, strict=True):
        row_node = row.child("enabled") if row.is_mapping() else row
        if row.is_mapping():
            row.mapping(allowed=("enabled",))
        values = row_node.list()
        if len(values) != len(names):
            raise _fail(row_node, f"{len(values)} value(s) for {len(names)} entry names")
        for other, value in zip(names, values, strict=True):
            if other != name:
                allowed[frozenset((name, other))] = value.bool()
    default_names = [n.str() for n in _list(m.get("default_entry_names"))]
    default_values = _list(m.get("default_entry_values"))
    if len(default_values) != len(default_names):
        raise _fail(m.get("default_entry_values") or node, f"{len(default_values)} value(s) "
                    f"for {len(default_names)} default entry name(s)")
    defaults = {n: v.bool() for n, v in zip(default_names, default_values, strict=True)}
    return CollisionMatrix(allowed, defaults)


def _object(node: Node, objects: dict[str, MoveItObject]) -> None:
    """Apply one ``CollisionObject`` (its operation) to ``objects``."""
    fields = node.mapping(allowed=_OBJECT)
    operation = _byte(fields.get("operation"), OPERATIONS)
    id_node = fields.get("id")
    name = _text(id_node)
    if operation == 1:  # REMOVE
        if not name:
            objects.clear()
        elif name not in objects:
            raise _fail(id_node or node, f"REMOVE of '{name}', which is not in the scene")
        else:
            del objects[name]
        return
    if not name:
        raise _fail(id_node or node, "a collision object needs its 'id'")
    frame, frame_where = _frame_id(fields.get("header"))
    pose_node = fields.get("pose")
    pose = _pose(pose_node)
    where = _where(pose_node if pose_node is not None else node)
    if _list(fields.get("planes")):
        raise _fail(fields["planes"], "planes (half-spaces) are not read: give a box")
    existing = objects.get(name)
    if operation == 3:  # MOVE
        if existing is None:
            raise _fail(id_node or node, f"MOVE of '{name}', which is not in the scene")
        if _list(fields.get("primitives")) or _list(fields.get("meshes")):
            raise _fail(fields.get("primitives") or fields["meshes"],
                        "a MOVE gives the new pose only: its shape lists stay empty")
        objects[name] = MoveItObject(name, frame, pose, existing.parts, existing.subframes,
                                     where, frame_where or where)
        return
    base = existing.parts if operation == 2 and existing is not None else ()
    parts = list(base)
    n_prim = sum(1 for p in base if p.name.startswith("primitive"))
    parts += _shapes(fields, "primitives", "primitive_poses", _primitive, "primitive", n_prim)
    n_mesh = sum(1 for p in base if p.name.startswith("mesh"))
    parts += _shapes(fields, "meshes", "mesh_poses", _mesh, "mesh", n_mesh)
    if not parts:
        raise _fail(node, f"collision object '{name}' has no shape (primitives or meshes)")
    subframes = dict(existing.subframes) if operation == 2 and existing is not None else {}
    for names_key, poses_key in (("subframe_names", "subframe_poses"),
                                 ("frame_names", "named_frames")):
        names = _list(fields.get(names_key))
        poses = _list(fields.get(poses_key))
        if len(names) != len(poses):
            raise _fail(fields.get(poses_key) or fields[names_key],
                        f"{len(poses)} pose(s) for {len(names)} frame name(s)")
        for n, p in zip(names, poses, strict=True):
            subframes[n.str()] = _pose(p)
    if operation == 2 and existing is not None:
        # APPEND: the new shapes are in this message's frame; keep the object's pose
        T_new = existing.pose.inverse() @ pose if frame == existing.frame_id else None
        if T_new is None:
            raise _fail(fields.get("header") or node, f"APPEND to '{name}' in frame "
                        f"'{frame}', but the object is in '{existing.frame_id}'")
        added = [Part(p.shape, T_new @ p.T_object_part, p.name) for p in parts[len(base):]]
        parts = list(base) + added
        pose, where, frame_where = existing.pose, existing.where, existing.frame_where
    objects[name] = MoveItObject(name, frame, pose, tuple(parts), subframes, where,
                                 frame_where or where)


def load_planning_scene(path: str | Path) -> MoveItScene:
    """Read and check a ``moveit_msgs/PlanningScene`` file (YAML or JSON).

    Raises:
        MoveItError: a field is unknown, missing or wrong, naming the file, line and field;
            also what is not read: planes, an octomap, attached objects, link padding other
            than 0 or scale other than 1.
    """
    source = Path(path)
    root = load_yaml(source, error=MoveItError)
    top = root.mapping(allowed=SCENE_KEYS)
    name = _text(top.get("name")) or source.stem
    for key, attribute, neutral, unit in (("link_padding", "padding", 0.0, " m"),
                                          ("link_scale", "scale", 1.0, "")):
        for entry in _list(top.get(key)):
            value_node = entry.mapping(allowed=("link_name", attribute)).get(attribute)
            value = _number(value_node, neutral)
            if abs(value - neutral) > 1e-12:
                raise _fail(value_node or entry, f"{value}{unit}: a link {attribute} other "
                            f"than {neutral:g} is not applied by taskmatrix's collision "
                            "check")
    colors: dict[str, Color] = {}
    for entry in _list(top.get("object_colors")):
        em = entry.mapping(allowed=("id", "color"))
        cm = entry.child("color").mapping(allowed=("r", "g", "b", "a"))
        rgba = [_number(cm.get(k), 1.0 if k == "a" else 0.0) for k in ("r", "g", "b", "a")]
        if not all(0.0 <= c <= 1.0 for c in rgba):
            raise _fail(entry.child("color"), f"colour components are in [0, 1], got {rgba}")
        colors[_text(em.get("id"))] = (rgba[0], rgba[1], rgba[2], rgba[3])
    fixed: list[FixedFrame] = []
    for entry in _list(top.get("fixed_frame_transforms")):
        em = entry.mapping(allowed=("header", "child_frame_id", "transform"))
        parent, _ = _frame_id(em.get("header"))
        child = entry.child("child_frame_id").str().lstrip("/")
        fixed.append(FixedFrame(parent, child, _transform(entry.child("transform")),
                                _where(entry.child("child_frame_id"))))
    objects: dict[str, MoveItObject] = {}
    world = top.get("world")
    if world is not None and world.value is not None:
        wm = world.mapping(allowed=("collision_objects", "octomap"))
        for node in _list(wm.get("collision_objects")):
            _object(node, objects)
        _check_octomap(wm.get("octomap"))
    return MoveItScene(name=name, source=source, objects=objects,
                       robot_state=_robot_state(top.get("robot_state")),
                       collision_matrix=_collision_matrix(top.get("allowed_collision_matrix")),
                       colors=colors, fixed_frames=tuple(fixed),
                       robot_model_name=_text(top.get("robot_model_name")))


def _check_octomap(node: Node | None) -> None:
    """An octomap with data is refused; an empty one (what MoveIt writes) is fine."""
    if node is None or not node.is_mapping():
        return
    inner = node.mapping().get("octomap")
    if inner is not None and inner.is_mapping() and _list(inner.mapping().get("data")):
        raise _fail(inner.child("data"), "octomaps are not read: give the obstacles as "
                                         "collision objects")


def _resolve(frames: dict[str, Pose], frame_pose: Callable[[str], Pose | None], frame: str,
             where: Where | None, source: Path) -> Pose:
    if frame in frames:
        return frames[frame]
    found = frame_pose(frame)
    if found is None:
        raise unknown_frame(frame, where, list(frames), source)
    return found


def unknown_frame(frame: str, where: Where | None, others: Sequence[str] = (),
                  source: Path | None = None) -> MoveItError:
    """The error of a ``frame_id`` that names nothing, listing what a frame may be."""
    known = ", ".join(f"'{f}'" for f in WORLD_FRAMES if f)
    extra = f", or {', '.join(others)}" if others else ""
    message = (f"unknown frame '{frame}': a frame is the world ({known} or empty), a link "
               f"of the robot, or a frame of fixed_frame_transforms{extra}")
    return where.fail(message) if where is not None else MoveItError(message, file=source)


def fixed_frames(moveit: MoveItScene, frame_pose: Callable[[str], Pose | None]
                 ) -> dict[str, Pose]:
    """``T_world_child`` of each ``fixed_frame_transforms`` child, in order (a parent may be
    an earlier child, or what ``frame_pose`` knows).
    """
    frames: dict[str, Pose] = {}
    for fixed in moveit.fixed_frames:
        frames[fixed.child] = _resolve(frames, frame_pose, fixed.parent, fixed.where,
                                       moveit.source) @ fixed.T_parent_child
    return frames


def to_scene(moveit: MoveItScene, frame_pose: Callable[[str], Pose | None]) -> Scene:
    """The taskmatrix scene of a planning scene: every collision object a fixture.

    ``frame_pose(frame_id)`` is ``T_world_frame`` of a frame the robot knows (the world's
    names of :data:`WORLD_FRAMES`, its links at the start state), or None. The children of
    ``fixed_frame_transforms`` are resolved here, in order. MoveIt's objects are obstacles:
    each is a fixed fixture (so none needs support: a shelf's boards may hang between its
    sides), and they may overlap one another (each names the others in ``overlaps``). The
    room's bounds are the objects' floor extents (none given: nothing is held to them).

    Raises:
        MoveItError: a ``frame_id`` that is none of these, naming where it is written.
    """
    frames = fixed_frames(moveit, frame_pose)
    names = list(moveit.objects)
    objects: dict[str, SceneObject] = {}
    for obj in moveit.objects.values():
        T_world_object = _resolve(frames, frame_pose, obj.frame_id, obj.frame_where,
                                  moveit.source) @ obj.pose
        objects[obj.id] = SceneObject(
            name=obj.id, kind="fixture", parts=obj.parts, pose=T_world_object,
            color=moveit.colors.get(obj.id, DEFAULT_COLOR), fixed=True,
            frames=dict(obj.subframes), overlaps=tuple(n for n in names if n != obj.id),
            location=Location(obj.where.line, obj.where.field))
    if objects:
        boxes = [o.aabb() for o in objects.values()]
        bounds = Bounds(np.min([b[0][:2] for b in boxes], axis=0),
                        np.max([b[1][:2] for b in boxes], axis=0))
    else:
        bounds = Bounds(np.array([-5.0, -5.0]), np.array([5.0, 5.0]))
    return Scene(name=moveit.name, objects=objects, bounds=bounds, source=moveit.source,
                 description=f"MoveIt planning scene {moveit.source.name}",
                 bounds_given=False)


# -- the motion plan request ------------------------------------------------------------------


@dataclass(frozen=True)
class JointGoal:
    """A joint goal: ``position`` (radians or metres) within ``-tolerance_below``,
    ``+tolerance_above``; ``where`` it is written (None when made in Python).
    """

    name: str
    position: float
    tolerance_above: float = 0.0
    tolerance_below: float = 0.0
    where: Where | None = None


@dataclass(frozen=True, eq=False)
class PoseGoal:
    """A pose goal on a link, from a position and an orientation constraint.

    Attributes:
        link: the robot link (``link_name``).
        frame_id: the frame of the target (the position constraint's header).
        T_frame_target: the target pose of the link's point ``offset`` (its rotation the
            orientation constraint's; the identity when ``orientation`` is False).
        offset: ``target_point_offset``, (3,) metres in the link's frame.
        position_tolerance: a ball radius (a sphere region) or (3,) half sizes of a box
            region, metres, in the target's axes.
        orientation: whether an orientation constraint is given.
        angle_tolerances: (3,) the absolute x, y, z axis tolerances, radians.
        where: the constraint set; ``link_where``, ``frame_where``: where ``link_name``
            and the header's ``frame_id`` are written (None when made in Python).

    In Python, ``PoseGoal("arm_tool_link", Pose.from_xyz_rpy(...))`` is a pose goal in the
    world frame with 1 mm and 0.01 rad tolerances.
    """

    link: str
    T_frame_target: Pose
    frame_id: str = ""
    offset: FloatArray = field(default_factory=lambda: np.zeros(3))
    position_tolerance: float | FloatArray = 1e-3
    orientation: bool = True
    angle_tolerances: FloatArray = field(default_factory=lambda: np.full(3, 1e-2))
    where: Where | None = None
    link_where: Where | None = None
    frame_where: Where | None = None


@dataclass(frozen=True, eq=False)
class GoalSet:
    """One ``goal_constraints`` entry: joint goals, or one pose goal."""

    joints: tuple[JointGoal, ...]
    pose: PoseGoal | None
    where: Where | None = None


@dataclass(frozen=True, eq=False)
class MotionRequest:
    """A ``moveit_msgs/MotionPlanRequest`` as read (:func:`load_motion_request`).

    Attributes:
        group: ``group_name``, and where it is written.
        start_state: the start (joints not given: the scene's state).
        goals: the goal sets; reaching any one is success.
        planner_id: the planner asked for ('' for the default).
        allowed_planning_time: seconds (0: the default).
        source: the file.
    """

    group: str
    group_where: Where
    start_state: RobotStateSpec
    goals: tuple[GoalSet, ...]
    planner_id: str
    planner_where: Where | None
    allowed_planning_time: float
    source: Path


def _region(node: Node) -> tuple[FloatArray, float | FloatArray, FloatArray]:
    """A ``BoundingVolume``: the centre, the tolerance (ball or box), the region's rotation."""
    m = node.mapping(allowed=("primitives", "primitive_poses", "meshes", "mesh_poses"))
    if _list(m.get("meshes")):
        raise _fail(m["meshes"], "a mesh region is not read: give a sphere or a box")
    primitives = _list(m.get("primitives"))
    poses = _list(m.get("primitive_poses"))
    if len(primitives) != 1 or len(poses) != 1:
        raise _fail(m.get("primitives") or node, "a position goal's region is one primitive "
                    f"with its pose, got {len(primitives)} and {len(poses)} pose(s)")
    shape = _primitive(primitives[0])
    pose = _pose(poses[0])
    if isinstance(shape, Sphere):
        return pose.translation, shape.radius, pose.rotation
    if isinstance(shape, Box):
        return pose.translation, shape.size / 2, pose.rotation
    raise _fail(primitives[0], "a position goal's region is a SPHERE or a BOX")


def _goal_set(node: Node) -> GoalSet:
    m = node.mapping(allowed=_CONSTRAINTS)
    for key in ("visibility_constraints", "path_constraints"):
        if _list(m.get(key)):
            raise _fail(m[key], f"{key} in a goal are not read")
    joints = []
    for jc in _list(m.get("joint_constraints")):
        jm = jc.mapping(allowed=("joint_name", "position", "tolerance_above",
                                 "tolerance_below", "weight"))
        name_node = jc.child("joint_name")
        joints.append(JointGoal(name_node.str(), jc.child("position").float(),
                                _number(jm.get("tolerance_above")),
                                _number(jm.get("tolerance_below")), _where(name_node)))
        if joints[-1].tolerance_above < 0 or joints[-1].tolerance_below < 0:
            raise _fail(jc, "joint tolerances are not negative")
    positions = _list(m.get("position_constraints"))
    orientations = _list(m.get("orientation_constraints"))
    if len(positions) > 1 or len(orientations) > 1:
        raise _fail(node, "a goal set holds one position and one orientation constraint "
                          "(one link); give more links' goals as separate goal sets")
    if orientations and not positions:
        raise _fail(orientations[0], "an orientation goal needs a position constraint on "
                                     "the same link")
    pose = _pose_goal(positions[0], orientations[0] if orientations else None) \
        if positions else None
    if pose is not None and joints:
        raise _fail(node, "a goal set is joint constraints or a pose goal, not both")
    if pose is None and not joints:
        raise _fail(node, "an empty goal set: give joint_constraints or a "
                          "position_constraint")
    return GoalSet(tuple(joints), pose, _where(node))


def _pose_goal(position: Node, orientation: Node | None) -> PoseGoal:
    pm = position.mapping(allowed=("header", "link_name", "target_point_offset",
                                   "constraint_region", "weight"))
    link_node = position.child("link_name")
    frame, frame_where = _frame_id(pm.get("header"))
    centre, tolerance, region_rotation = _region(position.child("constraint_region"))
    rotation = np.eye(3)
    tolerances = np.full(3, math.pi)
    if orientation is not None:
        om = orientation.mapping(allowed=("header", "orientation", "link_name",
                                          "absolute_x_axis_tolerance",
                                          "absolute_y_axis_tolerance",
                                          "absolute_z_axis_tolerance", "parameterization",
                                          "weight"))
        o_link = orientation.child("link_name")
        if o_link.str() != link_node.str():
            raise _fail(o_link, f"the orientation goal is on '{o_link.str()}', the position "
                                f"goal on '{link_node.str()}': one link")
        o_frame, o_where = _frame_id(om.get("header"))
        if o_frame != frame:
            raise _fail(om.get("header") or orientation, f"the orientation goal is in frame "
                        f"'{o_frame}', the position goal in '{frame}': one frame")
        rotation = _quaternion(orientation.child("orientation"))
        tolerances = np.array([_number(om.get(f"absolute_{a}_axis_tolerance"))
                               for a in "xyz"])
        if np.any(tolerances < 0):
            raise _fail(orientation, "orientation tolerances are not negative")
        _byte(om.get("parameterization"), {0: "XYZ_EULER_ANGLES", 1: "ROTATION_VECTOR"})
    if not isinstance(tolerance, float):
        # a box region: its half sizes in the target's axes (else the ball inside it)
        if not np.allclose(region_rotation, rotation, atol=1e-6):
            tolerance = float(np.min(tolerance))
    return PoseGoal(link=link_node.str(), frame_id=frame, T_frame_target=Pose(rotation, centre),
                    offset=_vector(pm.get("target_point_offset")),
                    position_tolerance=tolerance, orientation=orientation is not None,
                    angle_tolerances=tolerances, where=_where(position),
                    link_where=_where(link_node), frame_where=frame_where)


def _sub(node: Node, key: str) -> str:
    return f"{node.field}.{key}" if node.field else key


def _unwrap_request(root: Node) -> Node:
    """The ``MotionPlanRequest`` inside a ``MoveGroup`` action goal (``goal.request``, as
    ``rostopic echo /move_group/goal`` writes it), a ``MoveGroupGoal`` or a
    ``GetMotionPlan`` request (``request`` beside ``planning_options``, or alone).
    """
    node = root
    if node.is_mapping() and "goal" in node.mapping() and set(node.mapping()) <= {
            "header", "goal_id", "goal"}:
        node = node.child("goal")
    if node.is_mapping() and "request" in node.mapping() and set(node.mapping()) <= {
            "request", "planning_options"}:
        node = node.child("request")
    return node


def load_motion_request(path: str | Path) -> MotionRequest:
    """Read and check a ``moveit_msgs/MotionPlanRequest`` file (YAML or JSON); also the
    request inside a ``MoveGroup`` action goal or a ``GetMotionPlan`` request.

    Raises:
        MoveItError: a field is unknown, missing or wrong (no ``group_name``, no goal),
            naming the file, line and field; also what is not read: path and trajectory
            constraints.
    """
    source = Path(path)
    root = _unwrap_request(load_yaml(source, error=MoveItError))
    top = root.mapping(allowed=_REQUEST)
    group_node = top.get("group_name")
    if group_node is None or not _text(group_node):
        raise MoveItError("missing: the group to plan for (a group of the robot: "
                          "taskmatrix robots --json lists them)", file=root.file,
                          line=(group_node or root).line, field=_sub(root, "group_name"))
    path_constraints = top.get("path_constraints")
    if path_constraints is not None and path_constraints.value is not None:
        pc = path_constraints.mapping(allowed=_CONSTRAINTS)
        for key, value in pc.items():
            if key != "name" and _list(value):
                raise _fail(value, "path constraints are not read: taskmatrix plans "
                                   "unconstrained paths")
    goals = [_goal_set(n) for n in _list(top.get("goal_constraints"))]
    if not goals:
        raise _fail(top.get("goal_constraints") or root,
                    "no goal: give at least one entry of goal_constraints")
    planner = top.get("planner_id")
    time_node = top.get("allowed_planning_time")
    allowed = time_node.float(nonnegative=True) if time_node is not None else 0.0
    return MotionRequest(group=group_node.str(), group_where=_where(group_node),
                         start_state=_robot_state(top.get("start_state")), goals=tuple(goals),
                         planner_id=_text(planner),
                         planner_where=_where(planner) if planner is not None else None,
                         allowed_planning_time=allowed, source=source)

