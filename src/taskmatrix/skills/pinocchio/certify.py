"""Certified collision-free edges: a proof by distance bounds, not a check of samples.

A sampled check (every 0.01 rad) says nothing about what happens between its samples: a thin
obstacle, or a corner the arm sweeps past, can sit between two of them. The certifier proves
that a straight joint-space edge ``q_a -> q_b`` is free, after Schwarzer, Saha and Latombe,
"Adaptive dynamic collision checking for single and multiple articulated robots in complex
environments" (IEEE T-RO 21(3), 2005):

- **Clearance.** For every pair the checker examines as the group moves (its moving pairs:
  the group's links against the scene, against held objects and against the rest of the body,
  less the SRDF's disabled pairs; :meth:`PinocchioChecker.moving_pairs`), a lower bound of the
  distance at a configuration: first the distance of the two geometries' bounding balls, and
  where that is not enough coal's exact distance, less :data:`DISTANCE_SLACK`.
- **Motion.** An upper bound of how far any point of one body of a pair can move relative to
  the other along the edge: for each joint on the kinematic path between them (the joints
  above one body and not the other; those above both move the pair rigidly), ``|dq_j|``
  times the farthest any point of the body it carries can be from the joint's axis for a
  revolute joint, ``|dq_j|`` for a prismatic one. The farthest reach is bounded without the
  configuration: the lengths of the links from the joint down to the body (a prismatic joint
  between them adds the most its coordinate takes along the edge), plus the body's own reach
  from its joint (its vertices, a primitive's corners or ends and radius); for the body's own
  joint, the distance from its axis itself. The planar base's three motions are joints like
  the others; a continuous joint turns by the edge's difference of its values; a locked
  joint is not in the model, a joint outside the group does not move.
- **The proof.** Along an interval ``[s0, s1]`` of the edge, a pair whose clearances at the
  two ends sum to more than its motion over the interval cannot touch inside it (the point
  where it could is at most the motion from each end). A pair not proved on an interval is
  proved on its halves (bisection, both ends, only the pairs still open: a pair proved on an
  interval is proved on every part of it), down to :data:`MIN_STEP`, where the edge is
  reported not provable at the interval's middle; a configuration whose exact distance is not
  positive is a collision.

Where a sampled check and the proof disagree, the proof is right: a certified edge is
collision-free at every configuration along it, for the exact meshes the checker has. The
bounds are the classic ones: no constant of any robot, only its model.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from taskmatrix.skills.pinocchio.collision import PinocchioChecker, _elementaries
from taskmatrix.skills.types import PathValidation
from taskmatrix.world.pose import FloatArray

DISTANCE_SLACK = 1e-5
"""Metres taken off every distance coal computes: its convex solvers (GJK) stop within a
tolerance of the true distance, 1e-6 m by default; this keeps the bound below it."""
MIN_STEP = 1e-4
"""Radians (or metres), max-norm: the shortest interval of an edge the proof splits. A pair
closer than its motion over an interval this short is not proved (a path that grazes an
obstacle within about a tenth of a millimetre is reported not provable, not colliding)."""
MAX_INTERVALS = 20_000
"""Intervals one edge's proof may examine; past that the edge is reported not provable."""


@dataclass(frozen=True)
class EdgeProof:
    """The outcome of proving one edge.

    Attributes:
        proved: no configuration of the edge is in collision.
        s: where along the edge (0..1) the proof stopped, when it did.
        in_collision: the proof found a configuration with no clearance (at ``s``).
        pair: the geometry names of the pair not proved, when one was not.
        clearance: when proved, a lower bound (metres) of every pair's distance along the
            whole edge; else the distance of ``pair`` at ``s`` (at most 0 in collision).
        intervals: intervals examined.
        distances: exact distances computed (coal).
    """

    proved: bool
    s: float | None
    in_collision: bool
    pair: tuple[str, str] | None
    clearance: float
    intervals: int
    distances: int


def _geometry_points(geometry: Any) -> tuple[FloatArray, float]:
    """Points (n, 3) and a radius such that the geometry lies within their convex hull grown
    by the radius, in the geometry's frame: a box's corners, a sphere's centre, a capsule's
    or a cylinder's two end centres (a cylinder lies in the capsule over them), a mesh's
    vertices, anything else its bounding box's corners.
    """
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    if isinstance(geometry, coal.Box):
        return corners * np.asarray(geometry.halfSide, dtype=float), 0.0
    if isinstance(geometry, coal.Sphere):
        return np.zeros((1, 3)), float(geometry.radius)
    if isinstance(geometry, coal.Capsule | coal.Cylinder):
        h = float(geometry.halfLength)
        return np.array([[0.0, 0.0, -h], [0.0, 0.0, h]]), float(geometry.radius)
    vertices = getattr(geometry, "vertices", None)
    if callable(vertices):
        v = np.asarray(vertices(), dtype=float).reshape(-1, 3)
        if len(v):
            return v, 0.0
    geometry.computeLocalAABB()
    lo = np.asarray(geometry.aabb_local.min_, dtype=float)
    hi = np.asarray(geometry.aabb_local.max_, dtype=float)
    return (lo + hi) / 2 + corners * (hi - lo) / 2, 0.0


@dataclass(frozen=True)
class _Step:
    """One degree of freedom of the model (a joint, or one motion of a composite joint)."""

    joint: int
    q_index: int
    revolute: bool
    axis: FloatArray  # unit, in the frame after its motion (the joint's, for a joint's last)
    offset: float  # length of its placement's translation from the previous frame's origin
    last: bool  # the last motion of its joint: its frame is the joint's frame


def _shape_of(geometry: Any) -> tuple[FloatArray, float, Any]:
    """:func:`_geometry_points` of a geometry, and for a mesh its convex hull (None for a
    primitive): the hull holds the mesh, so their distance bounds the meshes' from below,
    at a hundredth of the cost.
    """
    pts, pad = _geometry_points(geometry)
    hull = None
    if isinstance(geometry, coal.BVHModelBase) and geometry.num_vertices >= 4:
        copy = geometry.clone()
        copy.buildConvexHull(False, "Qt")
        hull = copy.convex
    return pts, pad, hull


_GEOMETRY_CACHE: weakref.WeakKeyDictionary[Any, list[tuple[FloatArray, float, Any]]] = (
    weakref.WeakKeyDictionary())


class EdgeCertifier:
    """Proves edges free for one checker (one world, one moving group); see the module.

    Everything that does not depend on the edge is computed here once: per pair, the motion
    bound's weight of every joint's difference (and the coordinates of prismatic joints
    between a revolute one and the body, whose extension lengthens its lever), the
    geometries' bounding balls, and which joints must be placed to place them.
    """

    def __init__(self, checker: PinocchioChecker) -> None:
        self.checker = checker
        model: pin.Model = checker.model
        self.model = model
        self.data = model.createData()
        gm = checker.moving_pairs()
        self.gm = gm
        self.gd = pin.GeometryData(gm)
        self.static_collision = checker.static_collision
        steps: list[_Step] = []
        chain_of_joint: list[list[int]] = [[] for _ in range(model.njoints)]
        for j in range(1, model.njoints):
            elems = _elementaries(model, j)
            own = []
            for n, e in enumerate(elems):
                own.append(len(steps))
                steps.append(_Step(j, e.q_index, e.revolute, np.asarray(e.axis, dtype=float),
                                   float(np.linalg.norm(e.t)), n == len(elems) - 1))
            chain_of_joint[j] = chain_of_joint[int(model.parents[j])] + own
        self.steps = steps
        objects = list(gm.geometryObjects)
        n_robot = len(checker.robot.collision_model.geometryObjects)
        cached = _GEOMETRY_CACHE.get(checker.robot)
        if cached is None:  # the robot's own geometries: once a robot model
            cached = [_shape_of(go.geometry)
                      for go in checker.robot.collision_model.geometryObjects]
            _GEOMETRY_CACHE[checker.robot] = cached
        shapes = cached + [_shape_of(go.geometry) for go in objects[n_robot:]]
        points = [(p, pad) for p, pad, _ in shapes]
        self._geometry = [go.geometry for go in objects]
        self._hull = [hull if hull is not None else go.geometry
                      for (_, _, hull), go in zip(shapes, objects, strict=True)]
        self._is_mesh = [hull is not None for _, _, hull in shapes]
        # placements: each geometry rides on its nearest moving joint (the checker's
        # kinematics: the joints the group moves), fixed in that joint's frame
        kin = checker.kin
        local = [kin.local(int(go.parentJoint), go.placement) for go in objects]
        self._kin = kin
        self._slot = np.array([kin.slot_of.get(kin.mover[int(go.parentJoint)], 0)
                               for go in objects], dtype=np.int64)
        self._local_R = np.array([np.asarray(m.rotation) for m in local])
        self._local_t = np.array([np.asarray(m.translation) for m in local])
        self._request = coal.DistanceRequest()
        self._result = coal.DistanceResult()
        # per geometry: its bounding ball in its own frame; its points in its joint's frame
        self._local_centre = np.zeros((len(objects), 3))
        self._radius = np.zeros(len(objects))
        reach = np.zeros(len(objects))
        local_points = []
        for i, go in enumerate(objects):
            P = go.placement
            pts, pad = points[i]
            centre = (pts.min(axis=0) + pts.max(axis=0)) / 2
            self._local_centre[i] = centre
            self._radius[i] = float(np.max(np.linalg.norm(pts - centre, axis=1))) + pad
            p = pts @ np.asarray(P.rotation).T + np.asarray(P.translation)
            local_points.append((p, pad))
            reach[i] = float(np.max(np.linalg.norm(p, axis=1))) + pad
        nq = model.nq
        pairs = [(int(p.first), int(p.second)) for p in gm.collisionPairs]
        weights = np.zeros((len(pairs), nq))
        extension: list[tuple[int, int, int]] = []  # (pair, lever's q, prismatic q)
        for k, (a, b) in enumerate(pairs):
            ca = chain_of_joint[int(objects[a].parentJoint)]
            cb = chain_of_joint[int(objects[b].parentJoint)]
            common = set(ca) & set(cb)
            for g, chain in ((a, ca), (b, cb)):
                for n, si in enumerate(chain):
                    if si in common:
                        continue
                    step = steps[si]
                    if not step.revolute:
                        weights[k, step.q_index] += 1.0
                        continue
                    below = chain[n + 1:]
                    if not below:  # the body's own joint: the distance from its axis
                        p, pad = local_points[g]
                        radial = p - np.outer(p @ step.axis, step.axis)
                        lever = float(np.max(np.linalg.norm(radial, axis=1))) + pad
                    else:
                        lever = sum(steps[x].offset for x in below) + reach[g]
                        extension.extend((k, step.q_index, steps[x].q_index) for x in below
                                         if not steps[x].revolute)
                    weights[k, step.q_index] += lever
        self.pairs = pairs
        self._names = [self._name(go) for go in objects]
        moving = np.flatnonzero(np.any(weights > 0, axis=1))
        self._active = moving  # pairs the edge's motion can change (the others: static)
        self.weights = weights
        self._ext = np.array(extension, dtype=np.int64).reshape(-1, 3)
        self._first = np.array([a for a, _ in pairs], dtype=np.int64)
        self._second = np.array([b for _, b in pairs], dtype=np.int64)
        self._reach_ab = self._radius[self._first] + self._radius[self._second]

    def _distance(self, a: Any, Ta: Any, b: Any, Tb: Any) -> float:
        """Coal's distance of two geometries at their placements (negative: penetration)."""
        self._result.clear()
        return float(coal.distance(a, Ta, b, Tb, self._request, self._result))

    def _name(self, go: Any) -> str:
        name = str(go.name)
        if name.startswith(("scene:", "held:")):
            return name.split(":")[1]
        return name

    # -------------------------------------------------------------------------------------
    def _place(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Every geometry placed at ``q``: world rotations (G, 3, 3) and translations (G, 3)."""
        R, t = self._kin.compute(q[None])
        sl = self._slot
        Rg = R[0, sl]
        return Rg @ self._local_R, np.einsum("gij,gj->gi", Rg, self._local_t) + t[0, sl]

    def motion(self, d: FloatArray, q_a: FloatArray, q_b: FloatArray) -> FloatArray:
        """Per pair, the most any point of one of its bodies moves relative to the other
        along the edge from ``q_a`` to ``q_b`` (full configurations), ``d`` = their
        difference (metres).
        """
        lam = self.weights @ np.abs(d)
        if len(self._ext):
            k, lever, prismatic = self._ext.T
            reach = np.maximum(np.abs(q_a[prismatic]), np.abs(q_b[prismatic]))
            np.add.at(lam, k, np.abs(d[lever]) * reach)
        return lam

    def prove(self, q_a: FloatArray, q_b: FloatArray) -> EdgeProof:
        """Prove the edge from ``q_a`` to ``q_b`` (full configurations, or the group's)
        collision-free; see the module.
        """
        qa = self.checker.full(np.asarray(q_a, dtype=float))
        qb = self.checker.full(np.asarray(q_b, dtype=float))
        if self.static_collision:
            names = self.checker.static_contacts[0]
            return EdgeProof(False, 0.0, True, (names.first, names.second), 0.0, 0, 0)
        d = qb - qa
        span = float(np.max(np.abs(d))) if len(d) else 0.0
        lam = self.motion(d, qa, qb)
        nodes: dict[float, _Node] = {}

        def node(s: float) -> _Node:
            found = nodes.get(s)
            if found is None:
                found = nodes[s] = _Node(self, qa + s * d)
            return found

        def failed(s: float, pair: int, in_collision: bool, intervals: int) -> EdgeProof:
            a, b = self.pairs[pair]
            dist = node(s).mesh(pair) + DISTANCE_SLACK
            return EdgeProof(False, s, in_collision, (self._names[a], self._names[b]),
                             min(dist, 0.0) if in_collision else dist, intervals,
                             sum(n.computed for n in nodes.values()))

        stack = [(0.0, 1.0, self._active)]
        clearance = np.inf
        intervals = 0
        while stack:
            s0, s1, open_ = stack.pop()
            intervals += 1
            length = s1 - s0
            need = lam[open_] * length
            n0, n1 = node(s0), node(s1)
            b0, b1 = n0.balls(open_), n1.balls(open_)
            gap = b0 + b1 - need
            proved = gap > 0
            if proved.any():
                clearance = min(clearance, float(np.min(gap[proved])) / 2)
            open_, need = open_[~proved], need[~proved]
            b0, b1 = b0[~proved], b1[~proved]
            # the pairs whose hulls could prove the interval (their distance is at most the
            # balls' plus the two radii, at each end); the others are split on the balls
            hopeful = need < np.maximum(b0 + b1, 0.0) + HOPE * self._reach_ab[open_]
            later = open_[~hopeful].tolist()
            pairs, need = open_[hopeful], need[hopeful]
            e0, e1 = n0.hulls(pairs), n1.hulls(pairs)
            for i in np.flatnonzero(e0 + e1 <= need).tolist():
                pair = int(pairs[i])
                # the meshes themselves where a hull was close (it may hold the other body)
                if e0[i] <= MESH_BELOW:
                    e0[i] = n0.mesh(pair)
                if e1[i] <= MESH_BELOW:
                    e1[i] = n1.mesh(pair)
                for e, s in ((e0[i], s0), (e1[i], s1)):
                    if e + DISTANCE_SLACK <= 0.0 and self._exact_hit(n0 if s == s0 else n1,
                                                                     pair):
                        return failed(s, pair, True, intervals)
            gap = e0 + e1 - need
            proved = gap > 0
            if proved.any():
                clearance = min(clearance, float(np.min(gap[proved])) / 2)
            still = later + pairs[~proved].tolist()
            if not still:
                continue
            mid = (s0 + s1) / 2
            if length * span <= MIN_STEP or intervals >= MAX_INTERVALS:
                return failed(mid, still[0], False, intervals)
            rest = np.array(sorted(still), dtype=np.int64)
            stack.append((mid, s1, rest))
            stack.append((s0, mid, rest))
        return EdgeProof(True, None, False, None, float(clearance), intervals,
                         sum(n.computed for n in nodes.values()))

    def _exact_hit(self, node: _Node, pair: int) -> bool:
        """Whether ``pair``'s geometries collide at ``node`` (coal's collision check, the
        exact check's test): a distance of 0 or less where they only touch is no collision.
        """
        a, b = self.pairs[pair]
        result = coal.CollisionResult()
        return bool(coal.collide(self._geometry[a], node.transform(a), self._geometry[b],
                                 node.transform(b), coal.CollisionRequest(), result))


HOPE = 2.0
"""An interval's hulls are measured for a pair only when its motion over the interval is
below the balls' distances (both ends, 0 where they overlap) plus this many times the two
balls' radii (2: the most hulls about the balls' centres can add); farther, the interval is
split on the balls alone. A choice of cost only: the proof is the same."""
MESH_BELOW = 1e-3
"""Metres: where the convex hulls of a pair are closer than this (or overlap) and that does
not prove an interval, the meshes' own distance is computed (a hundred times the cost: a
mesh's hull may hold the other body, while the meshes are apart); farther, the interval is
split instead."""


class _Node:
    """One configuration of an edge's proof: its geometries' placements and the bounds of
    its pairs' distances found so far (each computed once).
    """

    def __init__(self, cert: EdgeCertifier, q: FloatArray) -> None:
        self.cert = cert
        self.q = q
        self.R, self.t = cert._place(q)
        self._balls: FloatArray | None = None  # the geometries' ball centres, once
        self._hull: dict[int, float] = {}
        self._mesh: dict[int, float] = {}
        self._tf: dict[int, Any] = {}
        self.computed = 0

    def balls(self, pairs: np.ndarray) -> FloatArray:
        """Per pair of ``pairs``: the distance of the geometries' bounding balls (a lower
        bound of theirs).
        """
        c = self.cert
        if self._balls is None:
            self._balls = np.einsum("gij,gj->gi", self.R, c._local_centre) + self.t
        centres = self._balls
        a, b = c._first[pairs], c._second[pairs]
        d = centres[a] - centres[b]
        return np.sqrt(np.einsum("pi,pi->p", d, d)) - c._reach_ab[pairs]

    def transform(self, g: int) -> Any:
        """Geometry ``g``'s placement, as coal takes it."""
        tf = self._tf.get(g)
        if tf is None:
            tf = self._tf[g] = coal.Transform3s(self.R[g], self.t[g])
        return tf

    def hulls(self, pairs: np.ndarray) -> FloatArray:
        """Per pair of ``pairs``: its convex hulls' distance less :data:`DISTANCE_SLACK` (a
        primitive is its own hull), each computed once a node.
        """
        c = self.cert
        out = np.empty(len(pairs))
        known = self._hull
        for i, pair in enumerate(pairs.tolist()):
            value = known.get(pair)
            if value is None:
                a, b = c.pairs[pair]
                value = known[pair] = c._distance(c._hull[a], self.transform(a), c._hull[b],
                                                  self.transform(b)) - DISTANCE_SLACK
                self.computed += 1
            out[i] = value
        return out

    def mesh(self, pair: int) -> float:
        """``pair``'s distance less :data:`DISTANCE_SLACK`, of the meshes themselves (at
        least their hulls').
        """
        c = self.cert
        hull = float(self.hulls(np.array([pair]))[0])
        a, b = c.pairs[pair]
        if not (c._is_mesh[a] or c._is_mesh[b]):
            return hull
        exact = self._mesh.get(pair)
        if exact is None:
            exact = self._mesh[pair] = max(hull, c._distance(
                c._geometry[a], self.transform(a), c._geometry[b],
                self.transform(b)) - DISTANCE_SLACK)
            self.computed += 1
        return exact


_CERTIFIERS: weakref.WeakKeyDictionary[PinocchioChecker, tuple[int, EdgeCertifier]] = (
    weakref.WeakKeyDictionary())


def certifier(checker: PinocchioChecker) -> EdgeCertifier:
    """The certifier of ``checker``, made once a checker (and again once its objects have
    moved: :meth:`PinocchioChecker.move_objects`).
    """
    made = _CERTIFIERS.get(checker)
    if made is None or made[0] != checker.objects_moved:
        made = _CERTIFIERS[checker] = (checker.objects_moved, EdgeCertifier(checker))
    return made[1]


def validate_checked(checker: PinocchioChecker, path: FloatArray,
                     indices: np.ndarray | None = None) -> PathValidation:
    """:func:`~taskmatrix.runtime.api.validate_path` on a checker: ``path`` (N, nq) full
    configurations, or (N, k) the values of the coordinates ``indices`` (the checker's own
    group when None), the others at the checker's state.
    """
    cert = certifier(checker)
    waypoints = np.atleast_2d(np.asarray(path, dtype=float))
    if indices is not None and waypoints.shape[1] != checker.model.nq:
        full = np.repeat(checker.q0[None], len(waypoints), axis=0)
        full[:, indices] = waypoints
        waypoints = full
    qs = checker.full(waypoints)
    clearance = np.inf
    intervals = distances = 0
    if len(qs) == 1:
        qs = np.vstack([qs, qs])
    for k, (a, b) in enumerate(zip(qs[:-1], qs[1:], strict=True)):
        proof = cert.prove(a, b)
        intervals += proof.intervals
        distances += proof.distances
        if not proof.proved:
            assert proof.s is not None
            q = a + proof.s * (b - a)
            colliding = proof.in_collision or bool(checker.exact_in_collision(q))
            pair = proof.pair or ("", "")
            what = "in collision" if colliding else "not proved collision-free"
            reason = (f"edge {k} is {what} at {proof.s:.4f} of its length: {pair[0]} ~ "
                      f"{pair[1]} ({1000 * proof.clearance:.3f} mm apart)")
            return PathValidation(False, k, q, colliding, proof.clearance, pair, reason,
                                  intervals, distances)
        clearance = min(clearance, proof.clearance)
    return PathValidation(True, None, None, False, float(clearance), None, "", intervals,
                          distances)
