"""Conservative sphere sets around collision geometries, for the fast collision check.

A :class:`SphereSet` is a union of balls, in a geometry's own frame, that contains the
geometry: for a mesh every point of every triangle lies in some ball (Pinocchio's mesh check
is a surface check: two meshes collide when their triangles meet, so covering the surface is
enough), for a primitive the whole solid. Checking balls instead of meshes can therefore only
add collisions, never lose one.

How a mesh is covered (:func:`mesh_spheres`):

1. The mesh is voxelized (voxels a third of the tolerance, at most 160 a side): its surface,
   then the interior the surface encloses (a surface with openings is closed by growing and
   shrinking it back; failing that its convex hull stands for the solid). The distance from
   every voxel to that solid is computed; around every voxel, the largest ball whose points
   all lie within ``tolerance`` metres of the solid is found from a second distance
   transform. Balls centred deep inside protrude far less than balls centred on the
   surface, which is why a mesh needs few balls for its size.
2. Triangles are split (longest edge first) into pieces; a ball holds a piece when it holds
   the piece's three vertices (balls are convex).
3. A greedy set cover picks, among candidate centres (interior voxels, coarse lattices
   first, finer ones near the pieces not yet held), the ball holding the most pieces not
   yet held, until every piece is held; pieces nobody holds are split again, and a piece
   too small to split gets a ball of its own. Balls whose pieces others all hold are
   dropped.
4. Every piece goes to the chosen ball that holds it with the most room to spare, and each
   ball's radius is set to the largest distance from its centre to a vertex of its pieces.
   The radii come from the triangles themselves, not from the voxels: coverage holds
   exactly, whatever the voxel resolution; the voxels only steer how tight the balls are.

At 6 mm a TALOS arm link gets 50 to 250 balls, the whole robot about 9,000: the fast check
arranges them in bounding-ball trees (:class:`SphereTree`) so that a configuration only
touches the few near another body.

Primitives are covered directly: a box by slabs along its longest axis, each in its
circumscribed ball; a cylinder or a capsule by slices along its axis; a sphere by itself.
(The collision check uses them only against other primitives: against balls a primitive is
tested exactly.)

Fitting a whole humanoid takes 10 to 20 seconds; results are cached on disk under
``~/.cache/taskmatrix/spheres`` (``$TASKMATRIX_CACHE`` overrides the root), keyed by a hash
of the vertex data and the fitting parameters, and checked on reading (every vertex must be
in a ball). The bounding-ball trees built over them (seconds a robot) are cached beside them
(``spheres/trees``, keyed by a hash of the balls), and checked on reading too: a tree read is
the tree built, bit for bit. A missing, read-only or broken cache only costs time.
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from taskmatrix.skills.pinocchio.fast_kernels import enclosing_ball as _enclosing_ball
from taskmatrix.world.pose import FloatArray
from taskmatrix.world.shapes import Box, Capsule, Cylinder, Mesh, Sphere

ALGORITHM_VERSION = 5
"""Bumped whenever the fitting changes, so that stale cache entries are not reused."""

DEFAULT_TOLERANCE = 0.006
"""Default largest protrusion, metres, of a mesh's balls beyond the mesh."""

_COVER_SLACK = 1e-9
"""Metres added to every radius against rounding."""


@dataclass(frozen=True, eq=False)
class SphereSet:
    """Balls in a geometry's frame: ``centers`` shape (n, 3), ``radii`` shape (n,), metres."""

    centers: FloatArray
    radii: FloatArray

    def __post_init__(self) -> None:
        centers = np.ascontiguousarray(self.centers, dtype=float).reshape(-1, 3)
        radii = np.ascontiguousarray(self.radii, dtype=float).reshape(-1)
        if centers.shape[0] != radii.shape[0]:
            raise ValueError(f"{centers.shape[0]} centres but {radii.shape[0]} radii")
        object.__setattr__(self, "centers", centers)
        object.__setattr__(self, "radii", radii)

    def __len__(self) -> int:
        return int(self.radii.shape[0])

    def contains(self, points: FloatArray, slack: float = 1e-9) -> NDArray[np.bool_]:
        """Whether each point of ``points`` (N, 3) lies in some ball (within ``slack`` m)."""
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        out = np.zeros(len(pts), dtype=bool)
        for start in range(0, len(pts), 4096):
            chunk = pts[start:start + 4096]
            d2 = ((chunk[:, None, :] - self.centers[None, :, :]) ** 2).sum(-1)
            out[start:start + 4096] = np.any(d2 <= (self.radii + slack) ** 2, axis=1)
        return out

    def bounding_sphere(self) -> tuple[FloatArray, float]:
        """A ball (centre (3,), radius) containing every ball of the set."""
        if len(self) == 0:
            return np.zeros(3), 0.0
        lo = (self.centers - self.radii[:, None]).min(0)
        hi = (self.centers + self.radii[:, None]).max(0)
        center = (lo + hi) / 2.0
        radius = float(np.max(np.linalg.norm(self.centers - center, axis=1) + self.radii))
        return center, radius

    def transformed(self, rotation: FloatArray, translation: FloatArray) -> SphereSet:
        """The same balls expressed in a parent frame (``p_parent = R p + t``)."""
        return SphereSet(self.centers @ np.asarray(rotation).T + np.asarray(translation),
                         self.radii.copy())

    @staticmethod
    def concatenate(sets: Sequence[SphereSet]) -> SphereSet:
        """All balls of several sets, in one set."""
        if not sets:
            return SphereSet(np.zeros((0, 3)), np.zeros(0))
        return SphereSet(np.concatenate([s.centers for s in sets]),
                         np.concatenate([s.radii for s in sets]))


# -- primitives -----------------------------------------------------------------------------


def sphere_spheres(radius: float) -> SphereSet:
    """A sphere of ``radius`` metres: itself."""
    return SphereSet(np.zeros((1, 3)), np.array([float(radius) + _COVER_SLACK]))


def box_spheres(half_extents: FloatArray, tolerance: float = DEFAULT_TOLERANCE,
                max_spheres: int = 24) -> SphereSet:
    """A solid box (half extents (3,), metres) as slabs along its longest axis.

    Each slab lies in its circumscribed ball. Slabs are added until a slab's ball protrudes
    no more than ``tolerance`` beyond what the box's cross-section itself forces (or until
    ``max_spheres``).
    """
    h = np.abs(np.asarray(half_extents, dtype=float).reshape(3))
    axis = int(np.argmax(h))
    others = np.delete(h, axis)
    cross = float(np.linalg.norm(others))  # half-diagonal of the cross-section
    # the ball of a slab of half-thickness s has radius sqrt(s^2 + cross^2): with
    # s <= sqrt((cross + tol)^2 - cross^2) it stays within tol of the cross-section's ball
    s_max = max(float(np.sqrt((cross + tolerance) ** 2 - cross ** 2)), float(others.max()), 1e-6)
    n = int(np.clip(np.ceil(h[axis] / s_max), 1, max_spheres))
    s = h[axis] / n
    centers = np.zeros((n, 3))
    centers[:, axis] = -h[axis] + s * (2 * np.arange(n) + 1)
    radius = float(np.sqrt(s ** 2 + cross ** 2)) + _COVER_SLACK
    return SphereSet(centers, np.full(n, radius))


def cylinder_spheres(radius: float, length: float, tolerance: float = DEFAULT_TOLERANCE,
                     max_spheres: int = 24) -> SphereSet:
    """A solid cylinder along z, centred (``radius``, full ``length``): slices along z."""
    r, half = float(radius), float(length) / 2.0
    s_max = max(float(np.sqrt((r + tolerance) ** 2 - r ** 2)), 1e-6)
    n = int(np.clip(np.ceil(half / s_max), 1, max_spheres))
    s = half / n
    centers = np.zeros((n, 3))
    centers[:, 2] = -half + s * (2 * np.arange(n) + 1)
    return SphereSet(centers, np.full(n, float(np.hypot(r, s)) + _COVER_SLACK))


def capsule_spheres(radius: float, length: float, tolerance: float = DEFAULT_TOLERANCE,
                    max_spheres: int = 24) -> SphereSet:
    """A capsule along z, centred (``radius``; ``length`` between the hemisphere centres).

    Balls sit on the segment, the two ends included, spaced so that neighbouring balls cover
    the cylinder between them; each end ball holds its hemisphere.
    """
    r, half = float(radius), float(length) / 2.0
    s_max = max(float(np.sqrt((r + tolerance) ** 2 - r ** 2)), 1e-6)
    n = int(np.clip(np.ceil(half / s_max), 1, max_spheres - 1))
    s = half / n  # half the spacing of consecutive centres
    centers = np.zeros((n + 1, 3))
    centers[:, 2] = np.linspace(-half, half, n + 1)
    return SphereSet(centers, np.full(n + 1, float(np.hypot(r, s)) + _COVER_SLACK))


# -- meshes ---------------------------------------------------------------------------------


def _split_long_triangles(tris: FloatArray, max_edge: float, max_rounds: int = 12
                          ) -> FloatArray:
    """Split triangles (T, 3, 3) at the midpoint of their longest edge until edges <= max_edge.

    The pieces tile the original triangle, so covering the pieces covers the triangle.
    """
    out = [np.zeros((0, 3, 3))]
    work = tris
    for _ in range(max_rounds):
        if len(work) == 0:
            break
        e = np.stack([np.linalg.norm(work[:, 1] - work[:, 0], axis=1),
                      np.linalg.norm(work[:, 2] - work[:, 1], axis=1),
                      np.linalg.norm(work[:, 0] - work[:, 2], axis=1)], axis=1)
        longest = e.max(1)
        done = longest <= max_edge
        out.append(work[done])
        work = work[~done]
        if len(work) == 0:
            break
        k = np.argmax(e[~done], axis=1)  # edge k joins vertex k and k+1
        a = work[np.arange(len(work)), k]
        b = work[np.arange(len(work)), (k + 1) % 3]
        c = work[np.arange(len(work)), (k + 2) % 3]
        m = (a + b) / 2.0
        work = np.concatenate([np.stack([a, m, c], axis=1), np.stack([m, b, c], axis=1)])
    out.append(work)
    return np.concatenate(out)


def _surface_samples(tris: FloatArray, spacing: float) -> FloatArray:
    """Points on every triangle (T, 3, 3), no farther than ``spacing`` from a neighbour."""
    e = np.stack([np.linalg.norm(tris[:, 1] - tris[:, 0], axis=1),
                  np.linalg.norm(tris[:, 2] - tris[:, 1], axis=1),
                  np.linalg.norm(tris[:, 0] - tris[:, 2], axis=1)], axis=1).max(1)
    n = np.clip(np.ceil(e / spacing).astype(int), 1, 96)
    pts = []
    for k in np.unique(n):
        sel = tris[n == k]
        i, j = np.meshgrid(np.arange(k + 1), np.arange(k + 1), indexing="ij")
        keep = (i + j) <= k
        u = (i[keep] / k)[:, None]
        v = (j[keep] / k)[:, None]
        a, b, c = sel[:, 0], sel[:, 1], sel[:, 2]
        p = a[:, None, :] + u[None] * (b - a)[:, None, :] + v[None] * (c - a)[:, None, :]
        pts.append(p.reshape(-1, 3))
    return np.concatenate(pts)


def _ball_of_triangle(tri: FloatArray) -> tuple[FloatArray, float]:
    """A small ball holding a triangle (3, 3): the circumscribed one, or the longest edge's."""
    a, b, c = tri
    for p, q, r in ((a, b, c), (b, c, a), (c, a, b)):
        m = (p + q) / 2.0
        if np.linalg.norm(r - m) <= np.linalg.norm(p - q) / 2.0:
            return m, float(np.linalg.norm(p - q) / 2.0)
    ab, ac = b - a, c - a
    n = np.cross(ab, ac)
    nn = float(n @ n)
    if nn < 1e-30:
        center = tri.mean(0)
    else:
        center = a + (np.cross(n, ab) * (ac @ ac) + np.cross(ac, n) * (ab @ ab)) / (2.0 * nn)
    return center, float(np.max(np.linalg.norm(tri - center, axis=1)))


def _voxel_fields(tris: FloatArray, tolerance: float, max_cells: int
                  ) -> tuple[FloatArray, float, NDArray[np.bool_], FloatArray]:
    """Voxelize: (origin (3,), spacing, solid mask, largest-ball radius at each voxel).

    The solid is the surface's voxels with their enclosed interior (a surface with small
    holes is closed first by a one-voxel dilation, undone afterwards). The largest-ball
    radius of a voxel is its distance to the nearest voxel farther than ``tolerance`` from
    the solid.
    """
    from scipy import ndimage

    lo = tris.reshape(-1, 3).min(0)
    hi = tris.reshape(-1, 3).max(0)
    size = hi - lo
    h = tolerance / 3.0
    h = max(h, float(size.max()) / (max_cells - 8))
    pad = int(np.ceil(tolerance / h)) + 3
    origin = lo - pad * h
    dims = np.ceil(size / h).astype(int) + 2 * pad + 1
    samples = _surface_samples(tris, h / 2.0)
    idx = np.floor((samples - origin) / h).astype(int)
    idx = np.clip(idx, 0, dims - 1)
    shell = np.zeros(tuple(dims), dtype=bool)
    shell[idx[:, 0], idx[:, 1], idx[:, 2]] = True
    filled = _fill(shell, tris, origin, h)
    outside = np.asarray(ndimage.distance_transform_edt(~filled)) * h
    allowed = outside <= max(tolerance - h / 2.0, h / 2.0)
    reach = np.asarray(ndimage.distance_transform_edt(allowed)) * h
    return origin, h, filled, reach


def _hull_volume(points: FloatArray) -> float:
    from scipy.spatial import ConvexHull, QhullError

    try:
        return float(ConvexHull(points).volume)
    except (QhullError, ValueError):
        return 0.0


def _fill(shell: NDArray[np.bool_], tris: FloatArray, origin: FloatArray, h: float
          ) -> NDArray[np.bool_]:
    """The solid enclosed by a surface's voxels.

    A closed surface is filled. A surface with openings (a shell, a bracket) is closed first
    by growing it a few voxels, filling, and shrinking it back; if that still encloses much
    less than the convex hull, the convex hull is the solid. The solid only steers how tight
    the balls are, never whether they cover.
    """
    from scipy import ndimage

    hull = _hull_volume(tris.reshape(-1, 3))
    cell = h ** 3
    filled = np.asarray(ndimage.binary_fill_holes(shell), dtype=bool)
    if hull <= 0 or filled.sum() * cell >= hull / 1.5:
        return filled
    for k in (1, 2, 3, 5):
        grown = ndimage.binary_dilation(shell, iterations=k)
        closed = np.asarray(ndimage.binary_fill_holes(grown), dtype=bool)
        filled = np.asarray(ndimage.binary_erosion(closed, iterations=k), dtype=bool) | shell
        if filled.sum() * cell >= hull / 1.5:
            return filled
    from scipy.spatial import ConvexHull

    eq = ConvexHull(tris.reshape(-1, 3)).equations  # (F, 4): inside when n.x + d <= 0
    eq = np.unique(np.round(eq, 4), axis=0)  # coplanar facets once
    # a convex solid meets each z column in one interval: bound it facet by facet
    nx, ny, nz = shell.shape
    x = origin[0] + (np.arange(nx) + 0.5) * h
    y = origin[1] + (np.arange(ny) + 0.5) * h
    z = origin[2] + (np.arange(nz) + 0.5) * h
    X, Y = np.meshgrid(x, y, indexing="ij")
    xy = np.stack([X.ravel(), Y.ravel()], axis=1)  # (C, 2)
    rhs = -(xy @ eq[:, :2].T + eq[:, 3]) + 1.5 * h  # n_z z <= rhs, (C, F)
    up = eq[:, 2] > 1e-9
    down = eq[:, 2] < -1e-9
    flat = ~(up | down)
    z_hi = np.min(rhs[:, up] / eq[up, 2], axis=1, initial=np.inf)
    z_lo = np.max(rhs[:, down] / eq[down, 2], axis=1, initial=-np.inf)
    ok = np.all(rhs[:, flat] >= 0, axis=1)
    inside = ((z[None, :] >= z_lo[:, None]) & (z[None, :] <= z_hi[:, None]) & ok[:, None])
    return inside.reshape(shell.shape) | shell


def _holds_sparse(centers: FloatArray, radii: FloatArray, pieces: FloatArray
                  ) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Pairs (candidate, piece) where the candidate ball holds the piece's three vertices."""
    from scipy.spatial import cKDTree

    if len(centers) == 0 or len(pieces) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    centroid = pieces.mean(1)
    tree = cKDTree(centroid)
    rows: list[NDArray[np.int64]] = []
    cols: list[NDArray[np.int64]] = []
    step = 512
    for s in range(0, len(centers), step):
        near = tree.query_ball_point(centers[s:s + step], radii[s:s + step])
        counts = np.array([len(n) for n in near], dtype=np.int64)
        if counts.sum() == 0:
            continue
        r = np.repeat(np.arange(s, s + len(near), dtype=np.int64), counts)
        c = np.concatenate([np.asarray(n, dtype=np.int64) for n in near if len(n)])
        d = ((pieces[c] - centers[r][:, None, :]) ** 2).sum(-1).max(1)
        ok = d <= radii[r] ** 2
        rows.append(r[ok])
        cols.append(c[ok])
    if not rows:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    return np.concatenate(rows), np.concatenate(cols)


def _greedy_cover(n_cand: int, n_pieces: int, rows: NDArray[np.int64],
                  cols: NDArray[np.int64]) -> list[int]:
    """Greedy set cover: candidates (by index) that together hold every held piece."""
    from scipy import sparse

    if len(rows) == 0:
        return []
    m = sparse.csr_matrix((np.ones(len(rows), dtype=np.int32), (rows, cols)),
                          shape=(n_cand, n_pieces))
    mc = m.tocsc()
    todo = np.zeros(n_pieces, dtype=bool)
    todo[cols] = True
    counts = np.asarray(m.sum(1)).ravel().astype(np.int64)
    chosen: list[int] = []
    while todo.any():
        i = int(np.argmax(counts))
        mine = m.indices[m.indptr[i]:m.indptr[i + 1]]
        newly = mine[todo[mine]]
        chosen.append(i)
        todo[newly] = False
        hit = np.concatenate([mc.indices[mc.indptr[j]:mc.indptr[j + 1]] for j in newly])
        counts -= np.bincount(hit, minlength=n_cand)
    return chosen


def _candidate_mask(solid: NDArray[np.bool_], reach: FloatArray, stride: int
                    ) -> NDArray[np.bool_]:
    sub = np.zeros_like(solid)
    sub[::stride, ::stride, ::stride] = solid[::stride, ::stride, ::stride]
    return sub & (reach > 0)


def mesh_spheres(vertices: FloatArray, triangles: NDArray[np.integer[Any]],
                 tolerance: float = DEFAULT_TOLERANCE, max_candidates: int = 6000,
                 max_cells: int = 160) -> SphereSet:
    """Balls covering every triangle of a mesh, protruding about ``tolerance`` m at most.

    Args:
        vertices: shape (N, 3), metres, in the mesh's frame.
        triangles: shape (T, 3), vertex indices.
        tolerance: how far, in metres, the balls may reach beyond the mesh (a target: the
            coverage is exact, the protrusion approximate).
        max_candidates: candidate centres considered at each pass of the set cover.
        max_cells: the voxel grid's largest dimension.

    Returns:
        the balls; every point of every triangle lies in one of them.
    """
    from scipy import ndimage

    v = np.asarray(vertices, dtype=float).reshape(-1, 3)
    f = np.asarray(triangles, dtype=int).reshape(-1, 3)
    if len(f) == 0:
        if len(v) == 0:
            return SphereSet(np.zeros((0, 3)), np.zeros(0))
        center = (v.min(0) + v.max(0)) / 2.0
        return SphereSet(center[None], np.array([np.linalg.norm(v - center, axis=1).max()
                                                 + _COVER_SLACK]))
    rng = np.random.default_rng(0)
    tris = v[f]
    # the voxels cannot steer balls finer than about two of them: a large mesh whose grid
    # is capped gets a coarser tolerance rather than a swarm of tiny balls
    spacing = float(np.ptp(tris.reshape(-1, 3), axis=0).max()) / (max_cells - 8)
    if 2.0 * spacing > 1.2 * tolerance:
        tolerance = 2.0 * spacing
    origin, h, solid, reach = _voxel_fields(tris, tolerance, max_cells)
    dims = np.array(solid.shape)
    pieces = _split_long_triangles(tris, 4.0 * tolerance)
    ball_c: list[FloatArray] = []
    ball_r: list[float] = []
    unheld = np.ones(len(pieces), dtype=bool)
    strides = [s for s in (8, 4, 2, 1) if s == 1 or dims.min() > 4 * s]
    rounds = 0
    while unheld.any() and rounds < 12:
        rounds += 1
        stride = strides[min(rounds - 1, len(strides) - 1)]
        if rounds > len(strides):  # finest candidates failed: split what is left
            rest = pieces[unheld]
            edge = np.max(np.linalg.norm(rest - np.roll(rest, 1, axis=1), axis=2), axis=1)
            big = edge > h / 2.0
            if not big.any():
                break
            split = _split_long_triangles(rest[big], float(edge[big].max()) / 1.5)
            pieces = np.concatenate([pieces[~unheld], rest[~big], split])
            unheld = np.concatenate([np.zeros(int((~unheld).sum()), dtype=bool),
                                     np.ones(int((~big).sum()), dtype=bool),
                                     np.ones(len(split), dtype=bool)])
            # rest[~big] are tiny and unholdable: they stay unheld and go lonely below
        todo_idx = np.flatnonzero(unheld)
        todo = pieces[todo_idx]
        # candidates: lattice voxels close enough to some piece still to hold
        # distance to the nearest piece still to hold, on a grid twice as coarse
        half = (dims + 1) // 2
        mark = np.zeros(tuple(int(n) for n in half), dtype=bool)
        ci = np.clip(np.floor((todo.mean(1) - origin) / (2 * h)).astype(int), 0, half - 1)
        mark[ci[:, 0], ci[:, 1], ci[:, 2]] = True
        coarse = np.asarray(ndimage.distance_transform_edt(~mark)) * (2 * h)
        dist = coarse.repeat(2, 0).repeat(2, 1).repeat(2, 2)[: dims[0], : dims[1], : dims[2]]
        mask = _candidate_mask(solid, reach, stride) & (dist <= reach + 4 * h)
        cand = np.argwhere(mask)
        if len(cand) > max_candidates:
            cand = cand[np.sort(rng.choice(len(cand), max_candidates, replace=False))]
        cr = reach[cand[:, 0], cand[:, 1], cand[:, 2]]
        cc = origin + (cand + 0.5) * h
        rows, cols = _holds_sparse(cc, cr, todo)
        for i in _greedy_cover(len(cc), len(todo), rows, cols):
            ball_c.append(cc[i])
            ball_r.append(float(cr[i]))
        unheld[todo_idx[np.unique(cols)]] = False
    centers = np.array(ball_c).reshape(-1, 3)
    caps = np.array(ball_r)
    out_c: list[FloatArray] = []
    out_r: list[float] = []
    held_idx = np.flatnonzero(~unheld)
    if len(centers) and len(held_idx):
        held = pieces[held_idx]
        rows, cols = _holds_sparse(centers, caps, held)
        # drop balls whose pieces the other balls all hold, smallest first
        held_by = np.bincount(cols, minlength=len(held))
        order_rows = np.argsort(rows, kind="stable")
        rows, cols = rows[order_rows], cols[order_rows]
        start = np.searchsorted(rows, np.arange(len(centers) + 1))
        keep = np.ones(len(centers), dtype=bool)
        for i in np.argsort(np.diff(start), kind="stable"):
            mine = cols[start[i]:start[i + 1]]
            if np.all(held_by[mine] >= 2):
                keep[i] = False
                held_by[mine] -= 1
        alive = keep[rows]
        rows, cols = rows[alive], cols[alive]
        # each piece goes to the ball that holds it with the most room to spare
        far = np.sqrt(((held[cols] - centers[rows][:, None, :]) ** 2).sum(-1).max(1))
        score = far - caps[rows]
        order = np.lexsort((score, cols))
        first = np.ones(len(order), dtype=bool)
        first[1:] = cols[order][1:] != cols[order][:-1]
        own = order[first]
        radius = np.zeros(len(centers))
        np.maximum.at(radius, rows[own], far[own])
        used = np.zeros(len(centers), dtype=bool)
        used[rows[own]] = True
        for b in np.flatnonzero(used):
            out_c.append(centers[b])
            out_r.append(float(radius[b]) + _COVER_SLACK)
    for c, r in _surface_cover(pieces[unheld], tolerance):
        out_c.append(c)
        out_r.append(r + _COVER_SLACK)
    return SphereSet(np.array(out_c).reshape(-1, 3), np.array(out_r))


def _surface_cover(pieces: FloatArray, radius: float) -> list[tuple[FloatArray, float]]:
    """Balls for pieces (T, 3, 3) no interior ball could hold, centred on the surface.

    Greedy: a ball of ``radius`` (or the piece's own, if larger) about the first piece left
    takes every piece it holds whole; its radius then shrinks to its pieces' farthest vertex.
    Such a ball protrudes by about its radius, so ``radius`` is the tolerance.
    """
    out: list[tuple[FloatArray, float]] = []
    left = np.ones(len(pieces), dtype=bool)
    while left.any():
        i = int(np.argmax(left))
        c, r = _ball_of_triangle(pieces[i])
        R = max(r, radius)
        far = np.sqrt(((pieces - c) ** 2).sum(-1)).max(1)
        mine = left & (far <= R)
        mine[i] = True
        out.append((c, float(max(far[mine].max(), r))))
        left &= ~mine
    return out


def _far_vertex(centers: FloatArray, pieces: FloatArray) -> FloatArray:
    """Distance from each centre (C, 3) to the farthest vertex of each piece: (C, T)."""
    far = np.zeros((len(centers), len(pieces)))
    for k in range(3):
        np.maximum(far, np.linalg.norm(centers[:, None, :] - pieces[None, :, k, :], axis=2),
                   out=far)
    return far


# -- coal geometries, with a disk cache -----------------------------------------------------


def cache_dir() -> Path:
    """Where fitted sphere sets are cached (``$TASKMATRIX_CACHE/spheres`` or ~/.cache/...)."""
    root = os.environ.get("TASKMATRIX_CACHE")
    base = Path(root) if root else Path.home() / ".cache" / "taskmatrix"
    return base / "spheres"


SHIPPED = Path(__file__).with_name("fitted")
"""The bundled robots' fitted sphere sets, trees and pair tables, shipped with the package
(laid out as :func:`cache_dir`): fitting them takes 9 s (the Panda) to 97 s (Alex) of
processor time (``taskmatrix bench first_load``), which a user would otherwise wait through
at a bundled robot's first load. Read, never written; a file
is used only when its key (a hash of the mesh, the tolerance and the algorithm's version)
matches, so a changed mesh or algorithm is fitted anew into the user's cache.
``python -m taskmatrix.skills.pinocchio.warm --ship`` writes it afresh."""

_read_shipped = True


def read_shipped(on: bool) -> None:
    """Whether the cache reads :data:`SHIPPED` too (off while it is written afresh)."""
    global _read_shipped
    _read_shipped = on


def cached_files(name: str) -> list[Path]:
    """The existing cached copies of ``name`` (a path under :func:`cache_dir`): the user's,
    then the package's shipped one. A copy that fails its check is passed over for the next;
    a file fitted anew is always written to the user's cache.
    """
    places = [cache_dir()] + ([SHIPPED] if _read_shipped else [])
    return [path for path in (place / name for place in places) if path.exists()]


def _mesh_arrays(geometry: Any) -> tuple[FloatArray, NDArray[np.int64]]:
    v = np.asarray(geometry.vertices(), dtype=float).reshape(-1, 3)
    tris = []
    for k in range(int(geometry.num_tris)):
        t = geometry.tri_indices(k)
        tris.append((t[0], t[1], t[2]))
    return v, np.array(tris, dtype=np.int64).reshape(-1, 3)


def _cache_key(vertices: FloatArray, n_tris: int, tolerance: float) -> str:
    h = hashlib.sha256()
    h.update(f"v{ALGORITHM_VERSION}:{tolerance:.6g}:{n_tris}:".encode())
    h.update(np.ascontiguousarray(vertices, dtype=np.float64).tobytes())
    return h.hexdigest()[:32]


def _load_cached(path: Path, vertices: FloatArray) -> SphereSet | None:
    try:
        with np.load(path) as data:
            s = SphereSet(data["centers"], data["radii"])
    except (OSError, KeyError, ValueError):
        return None
    # a cheap sanity check before trusting the file: every vertex must be held
    if len(vertices) and not np.all(s.contains(vertices, slack=1e-7)):
        return None
    return s


def _store_cached(path: Path, spheres: SphereSet) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
        np.savez(tmp, centers=spheres.centers, radii=spheres.radii)
        os.replace(tmp, path)
    except OSError:
        pass  # a read-only or missing cache directory only costs time


def is_mesh(geometry: Any) -> bool:
    """Whether a coal geometry is a triangle mesh (its balls are fitted, and cached)."""
    return hasattr(geometry, "tri_indices") and hasattr(geometry, "vertices")


def mesh_cache_name(geometry: Any, tolerance: float) -> str:
    """The cache file name of a mesh's balls at ``tolerance``."""
    vertices = np.asarray(geometry.vertices(), dtype=float).reshape(-1, 3)
    return f"{_cache_key(vertices, int(geometry.num_tris), tolerance)}.npz"


def geometry_spheres(geometry: Any, tolerance: float = DEFAULT_TOLERANCE,
                     use_cache: bool = True) -> SphereSet:
    """Balls covering a coal geometry (mesh, box, cylinder, capsule, sphere), in its frame.

    A geometry of any other type is covered through its local bounding box.
    """
    import coal

    if isinstance(geometry, coal.Sphere):
        return sphere_spheres(geometry.radius)
    if isinstance(geometry, coal.Box):
        return box_spheres(np.asarray(geometry.halfSide), tolerance)
    if isinstance(geometry, coal.Capsule):
        return capsule_spheres(geometry.radius, 2.0 * geometry.halfLength, tolerance)
    if isinstance(geometry, coal.Cylinder):
        return cylinder_spheres(geometry.radius, 2.0 * geometry.halfLength, tolerance)
    if is_mesh(geometry):
        vertices = np.asarray(geometry.vertices(), dtype=float).reshape(-1, 3)
        path = cache_dir() / mesh_cache_name(geometry, tolerance)
        for found in cached_files(path.name) if use_cache else []:
            cached = _load_cached(found, vertices)
            if cached is not None:
                return cached
        v, f = _mesh_arrays(geometry)
        spheres = mesh_spheres(v, f, tolerance)
        if use_cache:
            _store_cached(path, spheres)
        return spheres
    geometry.computeLocalAABB()
    box = geometry.aabb_local
    lo, hi = np.asarray(box.min_), np.asarray(box.max_)
    s = box_spheres((hi - lo) / 2.0, tolerance)
    return SphereSet(s.centers + (lo + hi) / 2.0, s.radii)


def shape_spheres(shape: Any, tolerance: float = DEFAULT_TOLERANCE) -> SphereSet:
    """Balls covering a scene shape (:mod:`taskmatrix.world.shapes`), in the shape's frame.

    A mesh shape is covered through its vertices' bounding box (it lies inside).
    """
    if isinstance(shape, Sphere):
        return sphere_spheres(shape.radius)
    if isinstance(shape, Box):
        return box_spheres(shape.half_extents, tolerance)
    if isinstance(shape, Capsule):
        return capsule_spheres(shape.radius, shape.length, tolerance)
    if isinstance(shape, Cylinder):
        return cylinder_spheres(shape.radius, shape.length, tolerance)
    if isinstance(shape, Mesh):
        s = box_spheres(shape.half_extents, tolerance)
        return SphereSet(s.centers + shape.center, s.radii)
    raise TypeError(f"no sphere cover for shape {type(shape).__name__}")


def triangle_points(vertices: FloatArray, triangles: NDArray[np.integer[Any]], per_triangle: int,
                    seed: int = 0) -> FloatArray:
    """Random points on every triangle (uniform), shape (T * per_triangle, 3): for tests."""
    rng = np.random.default_rng(seed)
    v = np.asarray(vertices, dtype=float)[np.asarray(triangles, dtype=int)]  # (T, 3, 3)
    u = rng.random((len(v), per_triangle, 2))
    flip = u.sum(-1) > 1.0
    u[flip] = 1.0 - u[flip]
    a, b, c = v[:, 0], v[:, 1], v[:, 2]
    p = (a[:, None] + u[..., :1] * (b - a)[:, None] + u[..., 1:] * (c - a)[:, None])
    return p.reshape(-1, 3)


# -- sphere trees ---------------------------------------------------------------------------


def enclosing_ball(centers: FloatArray, radii: FloatArray, iterations: int = 64
                   ) -> tuple[FloatArray, float]:
    """A small ball (centre (3,), radius) containing the balls ``centers`` (n, 3), ``radii``.

    Starts from the centre of their bounding box and moves towards the ball reaching
    farthest, in shrinking steps (Badoiu-Clarkson); the radius returned contains every ball
    exactly, whatever the centre found. Compiled (:func:`.fast_kernels.enclosing_ball`): a
    tree's inner nodes are thousands of these.
    """
    c, r = _enclosing_ball(np.ascontiguousarray(centers, dtype=np.float64).reshape(-1, 3),
                           np.ascontiguousarray(radii, dtype=np.float64).reshape(-1),
                           int(iterations))
    return c, float(r)


@dataclass(frozen=True, eq=False)
class SphereTree:
    """A bounding-ball hierarchy over a sphere set, in the same frame.

    Node 0 is the root. Every node's ball contains the balls of all the leaves below it, so
    a node that misses something has no leaf that touches it.

    Attributes:
        centers: shape (N, 3), metres.
        radii: shape (N,), metres.
        children: shape (N, K), node indices, -1 where a node has fewer than K children (a
            leaf has none).
        leaf: shape (N,), bool.
    """

    centers: FloatArray
    radii: FloatArray
    children: NDArray[np.int64]
    leaf: NDArray[np.bool_]

    def __len__(self) -> int:
        return int(self.radii.shape[0])

    @staticmethod
    def build(spheres: SphereSet, arity: int = 4) -> SphereTree:
        """A tree over ``spheres`` (at least one ball), splitting along principal axes."""
        if len(spheres) == 0:
            raise ValueError("a sphere tree needs at least one ball")
        c_leaf, r_leaf = spheres.centers, spheres.radii
        centers: list[FloatArray] = []
        radii: list[float] = []
        children: list[list[int]] = []
        leaf: list[bool] = []

        def bound(idx: NDArray[np.int64]) -> tuple[FloatArray, float]:
            return enclosing_ball(c_leaf[idx], r_leaf[idx])

        def split(idx: NDArray[np.int64], parts: int) -> list[NDArray[np.int64]]:
            if parts <= 1 or len(idx) <= 1:
                return [idx]
            if len(idx) <= parts:
                return [idx[i:i + 1] for i in range(len(idx))]
            # k-means on the balls' centres, seeded by farthest points (deterministic)
            pts = c_leaf[idx]
            seeds = [int(np.argmax(np.linalg.norm(pts - pts.mean(0), axis=1)))]
            for _ in range(parts - 1):
                d = np.min(np.linalg.norm(pts[:, None] - pts[seeds][None], axis=2), axis=1)
                seeds.append(int(np.argmax(d)))
            centres = pts[seeds]
            label = np.zeros(len(pts), dtype=int)
            for _ in range(12):
                label = np.argmin(np.linalg.norm(pts[:, None] - centres[None], axis=2), axis=1)
                new = np.array([pts[label == k].mean(0) if np.any(label == k) else centres[k]
                                for k in range(parts)])
                if np.allclose(new, centres):
                    break
                centres = new
            groups = [idx[label == k] for k in range(parts) if np.any(label == k)]
            if len(groups) == 1:  # all at one point: halve
                half = len(idx) // 2
                return [idx[:half], idx[half:]]
            return groups

        def make(idx: NDArray[np.int64]) -> int:
            me = len(centers)
            if len(idx) == 1:
                centers.append(c_leaf[idx[0]])
                radii.append(float(r_leaf[idx[0]]))
                children.append([])
                leaf.append(True)
                return me
            c, r = bound(idx)
            centers.append(c)
            radii.append(r)
            children.append([])
            leaf.append(False)
            groups = [g for g in split(idx, arity) if len(g)]
            children[me] = [make(g) for g in groups]
            return me

        make(np.arange(len(spheres), dtype=np.int64))
        kids = np.full((len(centers), arity), -1, dtype=np.int64)
        for i, ch in enumerate(children):
            kids[i, :len(ch)] = ch
        return SphereTree(np.array(centers).reshape(-1, 3), np.array(radii), kids,
                          np.array(leaf, dtype=bool))

    def transformed(self, rotation: FloatArray, translation: FloatArray) -> SphereTree:
        """The same tree expressed in a parent frame (``p_parent = R p + t``)."""
        return SphereTree(self.centers @ np.asarray(rotation).T + np.asarray(translation),
                          self.radii, self.children, self.leaf)

    def leaves(self) -> SphereSet:
        """The leaf balls."""
        return SphereSet(self.centers[self.leaf], self.radii[self.leaf])


TREE_VERSION = 1
"""Bumped whenever :meth:`SphereTree.build` changes, so that stale cached trees are not
reused."""


def _tree_key(spheres: SphereSet, arity: int) -> str:
    h = hashlib.sha256()
    h.update(f"tree{TREE_VERSION}:{arity}:{len(spheres)}:".encode())
    h.update(np.ascontiguousarray(spheres.centers, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(spheres.radii, dtype=np.float64).tobytes())
    return h.hexdigest()[:32]


def _load_tree(path: Path, spheres: SphereSet, arity: int) -> SphereTree | None:
    """A cached tree, or None when the file is missing, broken or not a tree of
    ``spheres``: its leaves must be the balls themselves, every node but the root the child
    of one node, and every leaf's ball held by the balls of all the nodes above it.
    """
    try:
        with np.load(path) as data:
            tree = SphereTree(data["centers"], data["radii"], data["children"], data["leaf"])
    except (OSError, KeyError, ValueError, EOFError):
        return None
    n = len(tree.radii)
    if (tree.centers.shape != (n, 3) or tree.children.shape != (n, arity)
            or tree.leaf.shape != (n,) or tree.centers.dtype != np.float64
            or tree.radii.dtype != np.float64 or tree.children.dtype != np.int64
            or tree.leaf.dtype != np.bool_ or n == 0
            or tree.children.min() < -1 or tree.children.max() >= n):
        return None
    if int(tree.leaf.sum()) != len(spheres) or np.any(tree.children[tree.leaf] != -1):
        return None
    # the leaves, in any order, are exactly the balls of the set
    def rows(c: FloatArray, r: FloatArray) -> FloatArray:
        a = np.column_stack([c, r])
        return a[np.lexsort(a.T[::-1])]

    if not np.array_equal(rows(tree.centers[tree.leaf], tree.radii[tree.leaf]),
                          rows(spheres.centers, spheres.radii)):
        return None
    parent, slot = np.nonzero(tree.children >= 0)
    child = tree.children[parent, slot]
    parent_of = np.full(n, -1, dtype=np.int64)
    parent_of[child] = parent
    if (len(child) != n - 1 or len(np.unique(child)) != n - 1 or parent_of[0] != -1
            or np.any(child == 0)):
        return None
    leaves = np.flatnonzero(tree.leaf)
    above = parent_of[leaves]
    for _ in range(n):  # up from every leaf to the root, a level at a time
        on = above >= 0
        if not on.any():
            return tree
        lv, up = leaves[on], above[on]
        reach = np.linalg.norm(tree.centers[lv] - tree.centers[up], axis=1) + tree.radii[lv]
        if np.any(reach > tree.radii[up] + 1e-9):
            return None
        above = np.where(on, parent_of[np.maximum(above, 0)], -1)
    return None  # a cycle


def cached_tree(spheres: SphereSet, arity: int, use_cache: bool = True) -> SphereTree:
    """:meth:`SphereTree.build` of ``spheres``, read from the disk cache (next to the fitted
    sphere sets, keyed by a hash of the balls and ``arity``) when it holds it, else built and
    stored there. The tree read is the one built, bit for bit: a robot's trees take seconds
    to build (most of loading a robot whose balls are cached), and every process that loads
    it would build them again.
    """
    if not use_cache:
        return SphereTree.build(spheres, arity)
    name = f"trees/{_tree_key(spheres, arity)}.npz"
    path = cache_dir() / name
    for found in cached_files(name):
        cached = _load_tree(found, spheres, arity)
        if cached is not None:
            return cached
    tree = SphereTree.build(spheres, arity)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp.npz")
        np.savez(tmp, centers=tree.centers, radii=tree.radii, children=tree.children,
                 leaf=tree.leaf)
        os.replace(tmp, path)
    except OSError:
        pass  # a read-only or missing cache directory only costs time
    return tree
