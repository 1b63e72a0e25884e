"""Triangle meshes for drawing: scene shapes meshed, robot links read and decimated.

Everything drawn by the viewer, the HTML replay and the offscreen renderer is a
:class:`TriMesh` placed in some frame. The robot's visual geometry (the URDF's ``<visual>``
meshes, or its collision model when those cannot be read) is read per geometry object, in the
object's own frame (:func:`robot_geometry_meshes`: the HTML replay places each at Pinocchio's
``oMg``), and grouped per Pinocchio joint and colour with vertices expressed in the joint's
frame (:func:`robot_link_meshes`: the live viewer and the key frames need one pose per joint
for a tick). Meshes are thinned by vertex clustering to a triangle budget: a robot of
200 000 triangles (TALOS) is drawn with a few tens of thousands.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from taskmatrix.world.shapes import Box, Capsule, Cylinder, Mesh, Shape, Sphere, read_mesh_vertices

Rgba = tuple[float, float, float, float]


@dataclass(frozen=True, eq=False)
class TriMesh:
    """An indexed triangle mesh.

    Attributes:
        vertices: shape (V, 3), float32, metres, in the frame the mesh is attached to.
        faces: shape (F, 3), int32 indices into ``vertices``.
        color: (r, g, b, a), each in [0, 1].
    """

    vertices: np.ndarray
    faces: np.ndarray
    color: Rgba = (0.7, 0.7, 0.7, 1.0)

    @property
    def n_triangles(self) -> int:
        """Number of triangles."""
        return int(len(self.faces))

    def transformed(self, T: np.ndarray) -> TriMesh:
        """The same mesh with vertices mapped by the (4, 4) transform ``T``."""
        v = self.vertices.astype(float) @ T[:3, :3].T + T[:3, 3]
        return TriMesh(v.astype(np.float32), self.faces, self.color)


def merge(meshes: Iterable[TriMesh], color: Rgba | None = None) -> TriMesh:
    """One mesh made of several (the colour of the first, unless ``color`` is given)."""
    items = list(meshes)
    if not items:
        return TriMesh(np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32),
                       color or (0.7, 0.7, 0.7, 1.0))
    offsets = np.cumsum([0] + [len(m.vertices) for m in items[:-1]])
    vertices = np.concatenate([m.vertices for m in items]).astype(np.float32)
    faces = np.concatenate([m.faces + o for m, o in zip(items, offsets, strict=True)])
    return TriMesh(vertices, faces.astype(np.int32), color or items[0].color)


# -- primitives ---------------------------------------------------------------------------

def box_mesh(size: np.ndarray, color: Rgba = (0.7, 0.7, 0.7, 1.0)) -> TriMesh:
    """A box of full extents ``size`` (3,), metres, centred."""
    h = np.asarray(size, dtype=float) / 2
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    faces = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                      [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    return TriMesh((corners * h).astype(np.float32), faces.astype(np.int32), color)


def cylinder_mesh(radius: float, length: float, color: Rgba = (0.7, 0.7, 0.7, 1.0),
                  segments: int = 24) -> TriMesh:
    """A closed cylinder along z, centred."""
    a = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring = np.stack([radius * np.cos(a), radius * np.sin(a)], axis=1)
    bottom = np.column_stack([ring, np.full(segments, -length / 2)])
    top = np.column_stack([ring, np.full(segments, length / 2)])
    vertices = np.vstack([bottom, top, [[0, 0, -length / 2]], [[0, 0, length / 2]]])
    i = np.arange(segments)
    j = (i + 1) % segments
    side = np.concatenate([np.stack([i, j, j + segments], 1), np.stack([i, j + segments,
                                                                         i + segments], 1)])
    caps = np.concatenate([np.stack([np.full(segments, 2 * segments), j, i], 1),
                           np.stack([np.full(segments, 2 * segments + 1), i + segments,
                                     j + segments], 1)])
    return TriMesh(vertices.astype(np.float32), np.vstack([side, caps]).astype(np.int32), color)


def _uv_sphere(radius: float, rings: int, segments: int, z_shift: tuple[float, float] = (0, 0)
               ) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and faces of a UV sphere; the upper half is moved by z_shift[1], the lower
    by z_shift[0] (which makes a capsule).
    """
    theta = np.linspace(0, np.pi, rings + 1)
    phi = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    rows = []
    for t in theta:
        z = radius * np.cos(t)
        z += z_shift[1] if t <= np.pi / 2 else z_shift[0]
        rows.append(np.column_stack([radius * np.sin(t) * np.cos(phi),
                                     radius * np.sin(t) * np.sin(phi), np.full(segments, z)]))
        if z_shift != (0, 0) and np.isclose(t, np.pi / 2):
            rows.append(np.column_stack([radius * np.cos(phi), radius * np.sin(phi),
                                         np.full(segments, z_shift[0])]))
    vertices = np.vstack(rows)
    n_rows = len(rows)
    faces = []
    for r in range(n_rows - 1):
        for s in range(segments):
            a, b = r * segments + s, r * segments + (s + 1) % segments
            c, d = a + segments, b + segments
            faces += [[a, c, b], [b, c, d]]
    return vertices, np.array(faces)


def sphere_mesh(radius: float, color: Rgba = (0.7, 0.7, 0.7, 1.0)) -> TriMesh:
    """A sphere, centred."""
    v, f = _uv_sphere(radius, 12, 20)
    return TriMesh(v.astype(np.float32), f.astype(np.int32), color)


def capsule_mesh(radius: float, length: float, color: Rgba = (0.7, 0.7, 0.7, 1.0)) -> TriMesh:
    """A capsule along z, centred; ``length`` between the hemisphere centres."""
    v, f = _uv_sphere(radius, 12, 20, (-length / 2, length / 2))
    return TriMesh(v.astype(np.float32), f.astype(np.int32), color)


def read_mesh_file(path: str | Path, scale: np.ndarray | None = None, *,
                   weld_vertices: bool = True) -> TriMesh:
    """Triangles of an STL or OBJ file (OBJ polygons are fanned into triangles); STL's
    repeated vertices are merged unless ``weld_vertices`` is false.
    """
    p = Path(path)
    vertices = read_mesh_vertices(p)
    if p.suffix.lower() == ".stl":
        faces = np.arange(len(vertices)).reshape(-1, 3)
    else:
        faces_list: list[list[int]] = []
        for line in p.read_text(errors="replace").splitlines():
            words = line.split()
            if words and words[0] == "f":
                idx = [int(w.split("/")[0]) for w in words[1:]]
                idx = [i - 1 if i > 0 else len(vertices) + i for i in idx]
                faces_list += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
        faces = np.array(faces_list, dtype=int).reshape(-1, 3)
    if scale is not None:
        vertices = vertices * np.asarray(scale, dtype=float)
    mesh = TriMesh(vertices.astype(np.float32), faces.astype(np.int32))
    return weld(mesh) if weld_vertices else mesh


def shape_mesh(shape: Shape, color: Rgba = (0.7, 0.7, 0.7, 1.0)) -> TriMesh:
    """A scene shape (box, cylinder, sphere, capsule, mesh) as triangles, in its own frame."""
    if isinstance(shape, Box):
        return box_mesh(shape.size, color)
    if isinstance(shape, Cylinder):
        return cylinder_mesh(shape.radius, shape.length, color)
    if isinstance(shape, Sphere):
        return sphere_mesh(shape.radius, color)
    if isinstance(shape, Capsule):
        return capsule_mesh(shape.radius, shape.length, color)
    if isinstance(shape, Mesh):
        m = read_mesh_file(shape.path, shape.scale)
        return TriMesh(m.vertices, m.faces, color)
    raise TypeError(f"cannot mesh {type(shape).__name__}")


# -- thinning -----------------------------------------------------------------------------

def weld(mesh: TriMesh, tolerance: float = 1e-6) -> TriMesh:
    """Merge vertices closer than ``tolerance`` metres (STL files repeat every vertex)."""
    return _cluster(mesh, tolerance)


def _cluster(mesh: TriMesh, cell: float) -> TriMesh:
    """Vertices snapped to a grid of ``cell`` metres and merged (their mean); triangles that
    collapse, and repeated ones, dropped.
    """
    if len(mesh.faces) == 0:
        return mesh
    grid = np.floor(mesh.vertices.astype(float) / cell).astype(np.int64)
    grid -= grid.min(axis=0)
    span = grid.max(axis=0) + 1
    keys = (grid[:, 0] * span[1] + grid[:, 1]) * span[2] + grid[:, 2]
    _, inverse = np.unique(keys, return_inverse=True)
    inverse = inverse.reshape(-1)
    counts = np.bincount(inverse)
    vertices = np.stack([np.bincount(inverse, weights=mesh.vertices[:, k].astype(float))
                         for k in range(3)], axis=1) / counts[:, None]
    faces = inverse[mesh.faces]
    keep = ((faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2])
            & (faces[:, 0] != faces[:, 2]))
    faces = faces[keep]
    if len(faces):
        n = len(vertices)
        ordered = np.sort(faces, axis=1)
        face_keys = (ordered[:, 0] * n + ordered[:, 1]) * n + ordered[:, 2]
        _, unique_rows = np.unique(face_keys, return_index=True)
        faces = faces[np.sort(unique_rows)]
    used, faces = np.unique(faces, return_inverse=True)
    return TriMesh(vertices[used].astype(np.float32), faces.reshape(-1, 3).astype(np.int32),
                   mesh.color)


def surface_area(mesh: TriMesh) -> float:
    """Total area of the triangles, square metres."""
    v = mesh.vertices.astype(float)[mesh.faces]
    return float(np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1).sum()
                 / 2)


def decimate(mesh: TriMesh, max_triangles: int) -> TriMesh:
    """At most about ``max_triangles`` triangles, by vertex clustering.

    The grid cell starts where a surface of the mesh's area would give the budget (two
    triangles a cell) and grows by 1.3 until the budget is met; small parts keep their
    outline, flat regions lose their inner vertices.
    """
    if mesh.n_triangles <= max_triangles or mesh.n_triangles == 0:
        return mesh
    cell = max(np.sqrt(2 * surface_area(mesh) / max(max_triangles, 1)) * 0.8, 1e-5)
    out = mesh
    for _ in range(30):
        out = _cluster(mesh, cell)
        if out.n_triangles <= max_triangles:
            break
        cell *= 1.3
    return out


# -- robots -------------------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class LinkMesh:
    """Geometry that moves with one Pinocchio joint: ``mesh`` in the joint's frame."""

    joint: int
    mesh: TriMesh
    names: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class GeometryMesh:
    """One geometry object of the robot's visual (or collision) model, thinned for drawing.

    Attributes:
        index: the object's index in the geometry model (``GeometryData.oMg[index]`` is its
            world placement).
        name: the object's name in the model.
        joint: the Pinocchio joint that carries it.
        placement: (4, 4), the object's pose in that joint's frame (``T_joint_object``).
        mesh: its triangles in the object's own frame (the frame ``oMg`` places).
    """

    index: int
    name: str
    joint: int
    placement: np.ndarray
    mesh: TriMesh


def _coal_triangles(geometry: Any) -> tuple[np.ndarray, np.ndarray] | None:
    """Vertices (V, 3) and faces (F, 3) of a coal geometry, when it is a mesh."""
    if hasattr(geometry, "vertices") and hasattr(geometry, "num_tris"):
        vertices = np.asarray(geometry.vertices(), dtype=float)
        n = int(geometry.num_tris)
        faces = np.array([[t[0], t[1], t[2]] for t in
                          (geometry.tri_indices(i) for i in range(n))], dtype=np.int64)
        return vertices, faces.reshape(-1, 3)
    return None


def geometry_mesh(geometry_object: Any, color: Rgba) -> TriMesh | None:
    """A Pinocchio GeometryObject's shape as triangles in its own frame (None if unknown)."""
    import coal

    g = geometry_object.geometry
    scale = np.asarray(getattr(geometry_object, "meshScale", np.ones(3)), dtype=float)
    if isinstance(g, coal.Box):
        return box_mesh(2 * np.asarray(g.halfSide), color)
    if isinstance(g, coal.Cylinder):
        return cylinder_mesh(g.radius, 2 * g.halfLength, color)
    if isinstance(g, coal.Capsule):
        return capsule_mesh(g.radius, 2 * g.halfLength, color)
    if isinstance(g, coal.Sphere):
        return sphere_mesh(g.radius, color)
    path = str(getattr(geometry_object, "meshPath", ""))
    if Path(path).suffix.lower() == ".stl" and Path(path).is_file():
        m = read_mesh_file(path, scale, weld_vertices=False)  # cheaper than coal's accessors
        return TriMesh(m.vertices, m.faces, color)
    tri = _coal_triangles(g)
    if tri is None:
        return None
    vertices, faces = tri  # coal has applied meshScale already
    return TriMesh(vertices.astype(np.float32), faces.astype(np.int32), color)


def visual_model(robot: Any) -> tuple[Any, str]:
    """The robot's visual geometry model (from the URDF's ``<visual>`` elements), and
    ``"visual"``; its collision model and ``"collision"`` when the visual one cannot be read.

    Kept on the robot object: the meshes and the poses drawn come from the same model.
    """
    cached: tuple[Any, str] | None = robot.__dict__.get("_viz_visual_model")
    if cached is None:
        cached = _visual_model(robot)
        robot.__dict__["_viz_visual_model"] = cached
    return cached


def _visual_model(robot: Any) -> tuple[Any, str]:
    import pinocchio as pin

    from taskmatrix.robot.model import pinocchio_quiet

    try:
        with pinocchio_quiet():
            model = pin.buildGeomFromUrdf(robot.model, str(robot.profile.urdf),
                                          pin.GeometryType.VISUAL,
                                          package_dirs=list(robot.profile.package_dirs))
        if len(model.geometryObjects):
            return model, "visual"
    except (ValueError, RuntimeError):
        pass
    return robot.collision_model, "collision"


ROBOT_COLOR: Rgba = (0.78, 0.80, 0.84, 1.0)


def robot_geometry_meshes(robot: Any, max_triangles: int = 40000
                          ) -> tuple[Any, list[GeometryMesh], str]:
    """The robot's geometry objects as meshes, thinned to ``max_triangles`` in all.

    Returns the geometry model they come from (:func:`visual_model`), one entry per object
    that has triangles, and ``"visual"`` or ``"collision"``. Each object gets a share of the
    budget in proportion to its own triangles (60 at least). Kept on the robot object per
    budget.
    """
    cache: dict[int, tuple[Any, list[GeometryMesh], str]] = robot.__dict__.setdefault(
        "_viz_geometry_meshes", {})
    if max_triangles not in cache:
        cache[max_triangles] = _robot_geometry_meshes(robot, max_triangles)
    return cache[max_triangles]


def _robot_geometry_meshes(robot: Any, max_triangles: int
                           ) -> tuple[Any, list[GeometryMesh], str]:
    geometry_model, kind = visual_model(robot)
    items: list[tuple[int, Any, TriMesh]] = []
    for index, g in enumerate(geometry_model.geometryObjects):
        color = tuple(float(c) for c in np.asarray(g.meshColor).reshape(4))
        if kind == "collision" or np.allclose(color[:3], color[0]) and color[0] > 0.85:
            color = ROBOT_COLOR  # the URDF's default grey: a softer one
        mesh = geometry_mesh(g, color)  # type: ignore[arg-type]
        if mesh is None or mesh.n_triangles == 0:
            continue
        items.append((index, g, mesh))
    total = sum(m.n_triangles for _, _, m in items) or 1
    out = [GeometryMesh(index, str(g.name), int(g.parentJoint),
                        np.array(g.placement.homogeneous),
                        decimate(mesh, max(60, int(max_triangles * mesh.n_triangles / total))))
           for index, g, mesh in items]
    return geometry_model, out, kind


def robot_link_meshes(robot: Any, max_triangles: int = 40000) -> tuple[list[LinkMesh], str]:
    """The robot's geometry grouped per joint and colour, thinned to ``max_triangles`` in all.

    Returns the groups (the meshes of :func:`robot_geometry_meshes`, moved into their joint's
    frame and merged) and which model they came from (``"visual"`` or ``"collision"``).
    Kept on the robot object per budget: a second view of the same robot is quick.
    """
    cache: dict[int, tuple[list[LinkMesh], str]] = robot.__dict__.setdefault(
        "_viz_link_meshes", {})
    if max_triangles not in cache:
        _, meshes, kind = robot_geometry_meshes(robot, max_triangles)
        groups: dict[tuple[int, Rgba], list[GeometryMesh]] = {}
        for g in meshes:
            groups.setdefault((g.joint, g.mesh.color), []).append(g)
        cache[max_triangles] = (
            [LinkMesh(joint, merge([g.mesh.transformed(g.placement) for g in parts], color),
                      tuple(g.name for g in parts))
             for (joint, color), parts in groups.items()], kind)
    return cache[max_triangles]


def object_meshes(scene_object: Any) -> TriMesh:
    """A scene object's parts as one mesh in the object's frame."""
    parts = [shape_mesh(p.shape, scene_object.color).transformed(p.T_object_part.matrix())
             for p in scene_object.parts]
    return merge(parts, scene_object.color)


def agent_mesh(color: Rgba = (0.55, 0.6, 0.75, 1.0), height: float = 1.75) -> TriMesh:
    """A stand-in figure for an agent (a person): a body capsule and a head, on the floor."""
    body = capsule_mesh(0.18, height - 0.6, color).transformed(_translation(0, 0, (height
                                                                                   - 0.25) / 2))
    head = sphere_mesh(0.12, color).transformed(_translation(0, 0, height - 0.12))
    return merge([body, head], color)


def _translation(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T
