"""Robot meshes for MuJoCo: the convex hull of each collision mesh, as an STL file in a cache.

MuJoCo decodes STL, OBJ and MSH files only; Romeo's and TIAGo's collision meshes are COLLADA
(``.dae``). The robot layer has already loaded every collision mesh (coal, through Pinocchio's
``GeometryModel``, with the URDF's ``scale`` applied), so the vertices are taken from there,
whatever the file's format, and nothing decodes a mesh file twice.

MuJoCo collides a mesh geom as its convex hull, which fills in a concave mesh's hollows (TIAGo's
torso, in front of which its hand rests, is 3.5 cm from the hand and its hull touches it). So
a mesh whose hull stands out of it by more than a tolerance is cut into pieces until each
piece's hull does not (:func:`pieces`, a few cuts at most), and the hulls are what is written:
a warm build computes none again. The files are binary STLs under
:func:`cache_dir`, named by a hash of the vertices (float64 bytes): the same mesh gives the
same files, whichever robot or link it comes from; a changed mesh, new files. They are
written atomically (a temporary name, then a rename), so parallel builds may share the cache.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import struct
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from taskmatrix.world.pose import FloatArray


def cache_dir() -> Path:
    """Where hull meshes are written: ``$TASKMATRIX_CACHE/mujoco`` (``~/.cache/taskmatrix``)."""
    root = os.environ.get("TASKMATRIX_CACHE")
    base = Path(root) if root else Path.home() / ".cache" / "taskmatrix"
    return base / "mujoco"


THIN = 1e-3
"""Metres: points that span less than this across (a flat piece of a mesh: Baxter's) are
hulled as a slab this thick, half on either side: MuJoCo refuses a mesh of coplanar
vertices, and a hull joggled to 1e-11 of a width is one."""


def thickened(points: FloatArray, least: float = THIN) -> FloatArray:
    """``points`` (N, 3), with copies moved ``least / 2`` either way along each of their
    principal axes across which they span less than ``least`` (none when they span a
    volume: the points themselves).
    """
    centred = points - points.mean(axis=0)
    _, _, axes = np.linalg.svd(centred, full_matrices=False)
    spans = np.ptp(centred @ axes.T, axis=0)
    out = points
    for axis, span in zip(axes, spans, strict=True):
        if span < least:
            out = np.vstack([out + 0.5 * least * axis, out - 0.5 * least * axis])
    return out


def hull(vertices: FloatArray) -> tuple[FloatArray, np.ndarray]:
    """The convex hull of points (N, 3): its vertices (V, 3) and outward triangles (T, 3).

    Points that span less than :data:`THIN` across are hulled as a slab that thick
    (:func:`thickened`); points qhull still finds degenerate are hulled after a joggle of
    about 1e-11 relative (qhull's ``QJ``).
    """
    points = thickened(np.asarray(vertices, dtype=float).reshape(-1, 3))
    try:
        h = ConvexHull(points)
    except QhullError:
        h = ConvexHull(points, qhull_options="QJ")
    used = np.unique(h.simplices)
    renumber = np.full(len(points), -1, dtype=np.int64)
    renumber[used] = np.arange(len(used))
    out_vertices = points[used]
    triangles = renumber[h.simplices]
    a, b, c = (out_vertices[triangles[:, k]] for k in range(3))
    inward = np.einsum("ij,ij->i", np.cross(b - a, c - a), h.equations[:, :3]) < 0
    triangles[inward] = triangles[inward][:, [0, 2, 1]]
    return out_vertices, triangles


def write_stl(path: Path, vertices: FloatArray, triangles: np.ndarray) -> None:
    """Write a binary STL of ``triangles`` (T, 3) over ``vertices`` (V, 3), atomically."""
    v = np.asarray(vertices, dtype="<f4")
    t = np.asarray(triangles, dtype=np.int64)
    a, b, c = v[t[:, 0]], v[t[:, 1]], v[t[:, 2]]
    normals = np.cross(b - a, c - a)
    lengths = np.linalg.norm(normals, axis=1, keepdims=True)
    normals = np.where(lengths > 0, normals / np.maximum(lengths, 1e-30), 0.0).astype("<f4")
    record = np.dtype([("normal", "<f4", 3), ("v", "<f4", (3, 3)), ("attr", "<u2")])
    rows = np.zeros(len(t), dtype=record)
    rows["normal"] = normals
    rows["v"] = np.stack([a, b, c], axis=1)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".", suffix=".stl")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(b"taskmatrix convex hull".ljust(80, b" "))
            f.write(struct.pack("<I", len(t)))
            f.write(rows.tobytes())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


SAMPLES = 256
"""Points of a hull's surface measured against the mesh: the centroids of its largest faces."""


def hull_excess(hull_vertices: FloatArray, hull_triangles: np.ndarray,
                distance: Callable[[FloatArray], FloatArray]) -> float:
    """Metres: how far a hull stands out of the mesh it wraps, the largest ``distance`` (to
    the mesh's surface) of the centroids of its :data:`SAMPLES` largest faces. A hull's
    vertices are the mesh's; its faces span the mesh's hollows, so their centroids tell.
    """
    a, b, c = (hull_vertices[hull_triangles[:, k]] for k in range(3))
    area = np.linalg.norm(np.cross(b - a, c - a), axis=1)
    largest = np.argsort(area)[::-1][:SAMPLES]
    centroids = (a[largest] + b[largest] + c[largest]) / 3.0
    return float(np.max(distance(centroids))) if len(centroids) else 0.0


def pieces(vertices: FloatArray, triangles: np.ndarray,
           distance: Callable[[FloatArray], FloatArray], tolerance: float, depth: int
           ) -> list[tuple[FloatArray, np.ndarray]]:
    """Convex pieces of a mesh whose hulls stand out of it by at most ``tolerance`` metres
    (:func:`hull_excess`), cutting at most ``depth`` times: their hulls (vertices, triangles).

    A piece whose hull stands out more is cut in two: its triangles halved at the median of
    their centroids along its longest extent. Every triangle lies in one piece, so the hulls
    together cover the mesh's surface; a piece with fewer than 8 triangles is not cut.
    ``distance`` gives the distance (N,) of points (N, 3) to the whole mesh's surface.
    """
    v = np.asarray(vertices, dtype=float).reshape(-1, 3)
    t = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    points = v[np.unique(t)] if len(t) else v
    hull_vertices, hull_triangles = hull(points)
    if depth <= 0 or len(t) < 8 or hull_excess(hull_vertices, hull_triangles,
                                               distance) <= tolerance:
        return [(hull_vertices, hull_triangles)]
    axis = int(np.argmax(np.ptp(points, axis=0)))
    centroid = v[t].mean(axis=1)[:, axis]
    cut = float(np.median(centroid))
    low, high = t[centroid <= cut], t[centroid > cut]
    if not len(low) or not len(high):
        return [(hull_vertices, hull_triangles)]
    return (pieces(v, low, distance, tolerance, depth - 1)
            + pieces(v, high, distance, tolerance, depth - 1))


def hull_files(vertices: FloatArray, triangles: Callable[[], np.ndarray],
               distance: Callable[[FloatArray], FloatArray], tolerance: float, depth: int,
               directory: Path | None = None) -> tuple[list[Path], int]:
    """The cached STLs of the hulls of a mesh's convex :func:`pieces`, and how many were
    written now (0: the cache had them).

    The mesh is keyed by its vertices (float64 bytes), ``tolerance``, ``depth`` and
    :data:`THIN`;
    ``triangles`` (a function giving the (T, 3) indices, slow to read from coal) is called
    only when the cache lacks the mesh. Its pieces are the files ``piece_<i>.stl`` of one
    directory, which appears whole (written under a temporary name, then renamed).
    """
    points = np.ascontiguousarray(vertices, dtype="<f8").reshape(-1, 3)
    key = hashlib.sha256(points.tobytes() + f"/{tolerance!r}/{depth}/{THIN!r}".encode()
                         ).hexdigest()
    root = directory or cache_dir()
    folder = root / f"mesh_{key[:32]}"
    written = 0
    if not folder.is_dir():
        root.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=root, prefix=".mesh_"))
        try:
            found = pieces(points, triangles(), distance, tolerance, depth)
            for i, (hull_vertices, hull_triangles) in enumerate(found):
                write_stl(tmp / f"piece_{i}.stl", hull_vertices, hull_triangles)
            try:
                os.rename(tmp, folder)
                written = len(found)
            except OSError:  # another build wrote it meanwhile
                if not folder.is_dir():
                    raise
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)
    paths = sorted(folder.glob("piece_*.stl"), key=lambda p: int(p.stem.split("_")[1]))
    return paths, written


def hull_file(vertices: FloatArray, directory: Path | None = None) -> tuple[Path, bool]:
    """The cached STL of the convex hull of ``vertices`` (N, 3), metres, and whether it was
    written now (False: it was in the cache already).
    """
    points = np.ascontiguousarray(vertices, dtype="<f8").reshape(-1, 3)
    key = hashlib.sha256(points.tobytes() + f"/{THIN!r}".encode()).hexdigest()[:32]
    path = (directory or cache_dir()) / f"hull_{key}.stl"
    if path.exists():
        return path, False
    hull_vertices, triangles = hull(points)
    write_stl(path, hull_vertices, triangles)
    return path, True
