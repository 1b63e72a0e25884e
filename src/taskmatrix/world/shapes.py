"""Collision and display shapes of scene objects, in plain numpy.

Every shape is centred on its own frame: a :class:`Box` spans ``±size/2``, a :class:`Cylinder`
and a :class:`Capsule` lie along their local z axis, centred. A :class:`Part` places one shape
in its object's frame (``T_object_part``); an object is a compound of parts. Lengths are in
metres. :func:`aabb` gives the world axis-aligned bounding box of a compound.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from taskmatrix.errors import SceneError
from taskmatrix.world.pose import FloatArray, Pose

SHAPE_TYPES = ("box", "cylinder", "sphere", "capsule", "mesh")
"""The shape types a scene file may use, as written there."""

MESH_FORMATS = (".stl", ".obj")
"""File suffixes :func:`read_mesh_vertices` can read."""


def _frozen_vector(values: Iterable[float] | FloatArray, length: int) -> FloatArray:
    vector = np.asarray(values, dtype=float).reshape(length).copy()
    vector.setflags(write=False)
    return vector


def _require_positive(name: str, value: float) -> float:
    if not np.isfinite(value) or value <= 0:
        raise SceneError(f"{name} must be a positive number of metres, got {value}")
    return float(value)


@dataclass(frozen=True, eq=False)
class Box:
    """A rectangular box; ``size`` shape (3,): full extents along local x, y, z, in metres."""

    size: FloatArray

    def __post_init__(self) -> None:
        size = _frozen_vector(self.size, 3)
        for value in size:
            _require_positive("box size", float(value))
        object.__setattr__(self, "size", size)

    @property
    def half_extents(self) -> FloatArray:
        """Return half the size, shape (3,), metres."""
        return self.size / 2.0

    def local_aabb(self) -> tuple[FloatArray, FloatArray]:
        """Return the bounding box (min (3,), max (3,)) in the shape's frame, metres."""
        return -self.half_extents, self.half_extents.copy()

    def world_aabb(self, T_world_shape: Pose) -> tuple[FloatArray, FloatArray]:
        """Return the tight world bounding box (min (3,), max (3,)) of the box at a pose."""
        reach = np.abs(T_world_shape.rotation) @ self.half_extents
        return T_world_shape.translation - reach, T_world_shape.translation + reach


@dataclass(frozen=True, eq=False)
class Cylinder:
    """A solid cylinder along local z, centred: ``radius`` and full ``length`` in metres."""

    radius: float
    length: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _require_positive("cylinder radius", self.radius))
        object.__setattr__(self, "length", _require_positive("cylinder length", self.length))

    def local_aabb(self) -> tuple[FloatArray, FloatArray]:
        """Return the bounding box (min (3,), max (3,)) in the shape's frame, metres."""
        half = np.array([self.radius, self.radius, self.length / 2.0])
        return -half, half

    def world_aabb(self, T_world_shape: Pose) -> tuple[FloatArray, FloatArray]:
        """Return the tight world bounding box (min (3,), max (3,)) of the cylinder at a pose."""
        axis = T_world_shape.rotation[:, 2]
        disc = self.radius * np.sqrt(np.clip(1.0 - axis**2, 0.0, 1.0))
        reach = np.abs(axis) * self.length / 2.0 + disc
        return T_world_shape.translation - reach, T_world_shape.translation + reach


@dataclass(frozen=True, eq=False)
class Sphere:
    """A sphere centred on its frame: ``radius`` in metres."""

    radius: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _require_positive("sphere radius", self.radius))

    def local_aabb(self) -> tuple[FloatArray, FloatArray]:
        """Return the bounding box (min (3,), max (3,)) in the shape's frame, metres."""
        half = np.full(3, self.radius)
        return -half, half

    def world_aabb(self, T_world_shape: Pose) -> tuple[FloatArray, FloatArray]:
        """Return the tight world bounding box (min (3,), max (3,)) of the sphere at a pose."""
        return T_world_shape.translation - self.radius, T_world_shape.translation + self.radius


@dataclass(frozen=True, eq=False)
class Capsule:
    """A capsule along local z, centred: ``radius`` and ``length`` in metres.

    ``length`` is the distance between the centres of the two hemispheres, so the capsule's
    overall length is ``length + 2 * radius``.
    """

    radius: float
    length: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _require_positive("capsule radius", self.radius))
        object.__setattr__(self, "length", _require_positive("capsule length", self.length))

    def local_aabb(self) -> tuple[FloatArray, FloatArray]:
        """Return the bounding box (min (3,), max (3,)) in the shape's frame, metres."""
        half = np.array([self.radius, self.radius, self.length / 2.0 + self.radius])
        return -half, half

    def world_aabb(self, T_world_shape: Pose) -> tuple[FloatArray, FloatArray]:
        """Return the tight world bounding box (min (3,), max (3,)) of the capsule at a pose."""
        axis = T_world_shape.rotation[:, 2]
        reach = np.abs(axis) * self.length / 2.0 + self.radius
        return T_world_shape.translation - reach, T_world_shape.translation + reach


@dataclass(frozen=True, eq=False)
class Mesh:
    """A triangle mesh read from a file, scaled per axis.

    Attributes:
        path: absolute path of the mesh file (STL or OBJ).
        scale: shape (3,), factors applied to the file's vertex coordinates (unitless).
        center: shape (3,), centre of the scaled vertices' bounding box, metres, mesh frame.
        half_extents: shape (3,), half size of that bounding box, metres.

    Build one with :meth:`Mesh.load`, which reads the file to compute the bounds.
    """

    path: str
    scale: FloatArray
    center: FloatArray
    half_extents: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", str(self.path))
        scale = _frozen_vector(self.scale, 3)
        for value in scale:
            if not np.isfinite(value) or value <= 0:
                raise SceneError(f"mesh scale must be positive, got {value}")
        object.__setattr__(self, "scale", scale)
        object.__setattr__(self, "center", _frozen_vector(self.center, 3))
        object.__setattr__(self, "half_extents", _frozen_vector(self.half_extents, 3))

    @staticmethod
    def load(path: str | Path, scale: Iterable[float] | FloatArray = (1.0, 1.0, 1.0)) -> Mesh:
        """Read the mesh file at ``path`` and return a mesh with its vertex bounds.

        Raises:
            SceneError: the file is missing, unreadable, of another format, or has no vertex.
        """
        absolute = Path(path).expanduser().resolve()
        scale_vector = _frozen_vector(scale, 3)
        vertices = read_mesh_vertices(absolute) * scale_vector
        low, high = vertices.min(axis=0), vertices.max(axis=0)
        return Mesh(str(absolute), scale_vector, (low + high) / 2.0, (high - low) / 2.0)

    def local_aabb(self) -> tuple[FloatArray, FloatArray]:
        """Return the bounding box (min (3,), max (3,)) in the shape's frame, metres."""
        return self.center - self.half_extents, self.center + self.half_extents

    def world_aabb(self, T_world_shape: Pose) -> tuple[FloatArray, FloatArray]:
        """Return a world bounding box (min (3,), max (3,)) enclosing the mesh's vertex box."""
        centre = T_world_shape.apply(self.center)
        reach = np.abs(T_world_shape.rotation) @ self.half_extents
        return centre - reach, centre + reach


Shape = Box | Cylinder | Sphere | Capsule | Mesh
"""Any one shape."""


def shape_type(shape: Shape) -> str:
    """Return the scene-file name of a shape's type: ``box``, ``cylinder``, … (see SHAPE_TYPES)."""
    return type(shape).__name__.lower()


@dataclass(frozen=True, eq=False)
class Part:
    """One shape of an object, placed in the object's frame.

    Attributes:
        shape: the geometry.
        T_object_part: pose of the shape's frame in the object's frame.
        name: the part's name, unique within its object (``handle``, ``head``, ``part0``).
    """

    shape: Shape
    T_object_part: Pose = field(default_factory=Pose.identity)
    name: str = "part0"

    def world_aabb(self, T_world_object: Pose) -> tuple[FloatArray, FloatArray]:
        """Return the world bounding box (min (3,), max (3,)), metres, of this part."""
        return self.shape.world_aabb(T_world_object @ self.T_object_part)


def aabb(parts: Iterable[Part], T_world_object: Pose) -> tuple[FloatArray, FloatArray]:
    """Return the world axis-aligned bounding box (min (3,), max (3,)), metres, of a compound.

    Args:
        parts: the object's parts (at least one).
        T_world_object: the object's pose in the world.

    Boxes, cylinders, spheres and capsules give tight bounds; a mesh gives the bounds of its
    rotated vertex box.
    """
    boxes = [part.world_aabb(T_world_object) for part in parts]
    if not boxes:
        raise ValueError("aabb of an empty compound")
    lows = np.array([low for low, _ in boxes])
    highs = np.array([high for _, high in boxes])
    return lows.min(axis=0), highs.max(axis=0)


# -- mesh files -----------------------------------------------------------------------------


def read_mesh_vertices(path: str | Path) -> FloatArray:
    """Return the vertices, shape (N, 3), in file units, of an STL (binary or ASCII) or OBJ file.

    Raises:
        SceneError: the file is missing or unreadable, its format is not STL or OBJ, or it
            holds no vertex.
    """
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix not in MESH_FORMATS:
        raise SceneError(
            f"unsupported mesh format '{suffix or p.name}'; supported: {', '.join(MESH_FORMATS)}",
            file=p,
        )
    try:
        data = p.read_bytes()
    except FileNotFoundError as exc:
        raise SceneError("no such mesh file", file=p) from exc
    except OSError as exc:
        raise SceneError(f"mesh file cannot be read: {exc.strerror}", file=p) from exc
    vertices = _read_stl(data, p) if suffix == ".stl" else _read_obj(data, p)
    if vertices.size == 0:
        raise SceneError("mesh file has no vertices", file=p)
    if not np.all(np.isfinite(vertices)):
        raise SceneError("mesh file has non-finite vertex coordinates", file=p)
    return vertices


def _read_stl(data: bytes, path: Path) -> FloatArray:
    if len(data) >= 84:
        (count,) = struct.unpack_from("<I", data, 80)
        if len(data) == 84 + 50 * count:  # binary STL, even when its header starts "solid"
            record = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
            triangles = np.frombuffer(data, dtype=record, count=count, offset=84)
            return triangles["v"].reshape(-1, 3).astype(float)
    text = data.decode("ascii", errors="replace")
    if not text.lstrip().lower().startswith("solid"):
        raise SceneError("not an STL file (neither binary nor ASCII STL)", file=path)
    rows = []
    for number, line in enumerate(text.splitlines(), start=1):
        words = line.split()
        if words and words[0].lower() == "vertex":
            try:
                rows.append([float(w) for w in words[1:4]])
            except ValueError as exc:
                raise SceneError(f"bad STL vertex: {line.strip()}", file=path,
                                 line=number) from exc
            if len(rows[-1]) != 3:
                raise SceneError(f"STL vertex needs 3 coordinates: {line.strip()}", file=path,
                                 line=number)
    return np.array(rows, dtype=float).reshape(-1, 3)


def _read_obj(data: bytes, path: Path) -> FloatArray:
    rows = []
    for number, line in enumerate(data.decode("utf-8", errors="replace").splitlines(), 1):
        words = line.split()
        if words and words[0] == "v":
            try:
                rows.append([float(w) for w in words[1:4]])
            except ValueError as exc:
                raise SceneError(f"bad OBJ vertex: {line.strip()}", file=path,
                                 line=number) from exc
            if len(rows[-1]) != 3:
                raise SceneError(f"OBJ vertex needs 3 coordinates: {line.strip()}", file=path,
                                 line=number)
    return np.array(rows, dtype=float).reshape(-1, 3)


def point_distance(shape: Shape, T_world_shape: Pose, point: FloatArray) -> float:
    """Distance in metres from a world point (3,) to a solid shape; 0 inside it.

    A mesh counts as its bounding box (an upper bound of its volume).
    """
    p = T_world_shape.inverse().apply(np.asarray(point, dtype=float))
    if isinstance(shape, Sphere):
        return max(0.0, float(np.linalg.norm(p)) - shape.radius)
    if isinstance(shape, Cylinder):
        radial = max(0.0, float(np.hypot(p[0], p[1])) - shape.radius)
        axial = max(0.0, abs(float(p[2])) - shape.length / 2)
        return float(np.hypot(radial, axial))
    if isinstance(shape, Capsule):
        z = float(np.clip(p[2], -shape.length / 2, shape.length / 2))
        return max(0.0, float(np.linalg.norm(p - np.array([0.0, 0.0, z]))) - shape.radius)
    lo, hi = shape.local_aabb()
    return float(np.linalg.norm(np.maximum(0.0, np.maximum(lo - p, p - hi))))
