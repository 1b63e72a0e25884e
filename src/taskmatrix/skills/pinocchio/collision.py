"""The collision skill on Pinocchio and coal: an exact mesh check and a fast sphere check.

:class:`PinocchioCollision` implements :class:`~taskmatrix.skills.interfaces.Collision` for
one :class:`~taskmatrix.robot.model.Robot`; its :meth:`~PinocchioCollision.checker` returns a
:class:`PinocchioChecker` (a :class:`~taskmatrix.skills.interfaces.ConfigurationChecker`) for
one world: the scene's objects at their poses in a :class:`~taskmatrix.world.state.WorldState`,
the objects the hands hold, less the objects named in ``ignore``.

Two checks, one answer each:

- **Exact** (:meth:`PinocchioChecker.exact_in_collision`, :meth:`~PinocchioChecker.report`,
  :meth:`~PinocchioChecker.clearance`): Pinocchio's ``computeCollisions`` on a copy of the
  robot's collision model to which the scene's parts are added (fixed to the universe) and
  the held objects' parts (fixed to their hand's joint). Pairs: the robot's active self pairs
  (the SRDF's disabled pairs and same-joint pairs already removed), every robot geometry
  against every scene part, and every held part against the scene and against the robot less
  the holding hand (the links of its finger joints and of the grasp frame's joint). This is
  the final word on any path that is returned.
- **Fast** (:meth:`PinocchioChecker.in_collision`, :meth:`~PinocchioChecker.in_collision_batch`):
  the same pairs, for a whole batch of configurations, in compiled kernels
  (:mod:`.fast_kernels`, numba): forward kinematics of the joints that move, then,
  configuration by configuration, a depth-first descent of bounding-ball trees over
  conservative sphere sets (:mod:`.spheres`) for the pairs whose root balls meet, stopping
  at the first pair that may touch. Primitives (the robot's boxes, cylinders, spheres, the
  held objects' shapes, the scene's parts) are not approximated where they meet balls: ball-to-box,
  ball-to-cylinder, ball-to-capsule and ball-to-sphere distances are exact (a mesh part of
  the scene counts as its bounding box), and two boxes meet the separating-axis test. Pairs
  of robot bodies one or two joints apart are first looked up in a joint-space table
  (:class:`PairTable`) that certifies where they cannot touch. Everything that replaces a
  geometry contains it, so the fast check may report a collision the meshes do not have,
  never miss one they have.

A checker for a ``group`` moves only that group's joints: every other joint is held at
``state.q``. A configuration given in full (shape (nq,)) has its entries outside the group
ignored and taken from ``state.q``; one of the group's size (k,) gives the group's values
only. Pairs the group's motion cannot change (both bodies fixed relative to each other while
the group moves) are checked once, exactly, when the checker is made, and by neither check
afterwards: if any of them is in collision, :attr:`PinocchioChecker.static_contacts` names
them and every configuration is reported in collision (the conservative answer). Pairs that
can never meet (from the joint origins and the lengths of the links: every moving body stays
in a ball) are left out of the fast check, and scene parts out of a body's reach out of both.
A fixed base's mount (the root link, a pedestal: :attr:`Robot.mount_geometries`) is not checked
against fixed objects: neither moves during a run, the mount may rest on the table it stands
on, and where the robot is placed was checked when it was placed
(:mod:`~taskmatrix.skills.pinocchio.placement`). The mount's coordinates never move, with
``group`` None too.

The world is a snapshot: objects at their poses in the state (scripted motions are not
followed), the scene's agents (other robots, e.g. a walking human) are not checked. A
checker keeps buffers between calls: use one per thread.
"""

from __future__ import annotations

import logging
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from taskmatrix.errors import SceneError
from taskmatrix.robot.model import BASE_COORDINATES, BASE_JOINT, MOUNT_JOINT, Robot
from taskmatrix.skills.pinocchio.fast_kernels import chain_kinematics, fast_check
from taskmatrix.skills.pinocchio.spheres import (
    DEFAULT_TOLERANCE,
    SphereSet,
    SphereTree,
    cache_dir,
    cached_files,
    cached_tree,
    geometry_spheres,
    is_mesh,
    mesh_cache_name,
    shape_spheres,
)
from taskmatrix.skills.types import ClearanceReport, CollisionReport, Contact, Ignore
from taskmatrix.world.pose import FloatArray, Pose
from taskmatrix.world.shapes import Box, Capsule, Cylinder, Mesh, Sphere
from taskmatrix.world.state import WorldState

MARGIN = 2e-5
"""Metres added to every sum of radii in the fast check: it runs in single precision, whose
rounding at a few metres from the origin stays well below this."""
LOG = logging.getLogger("taskmatrix")
TREE_ARITY = 4  # children per node of the bounding-ball trees
PARTIAL_MODELS = 16
"""Most exact-check models of the pairs some joints move (:meth:`PinocchioChecker.
exact_in_collision`) a checker keeps; each is made the second time its joints are the ones
that changed."""

_BIG = 1e9
_BOX, _CYLINDER, _CAPSULE = 0, 1, 2

IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]
F32Array = NDArray[np.float32]


# -- kinematics -----------------------------------------------------------------------------


@dataclass(frozen=True)
class _Elementary:
    """One degree of freedom: a fixed placement, then a motion about or along ``axis``."""

    R: FloatArray  # (3, 3) placement rotation, in the previous frame
    t: FloatArray  # (3,) placement translation
    revolute: bool
    axis: FloatArray  # (3,), unit
    q_index: int


def _axis_of(jm: Any) -> tuple[bool, FloatArray]:
    name = jm.shortname()
    unit = {"X": np.array([1.0, 0, 0]), "Y": np.array([0, 1.0, 0]), "Z": np.array([0, 0, 1.0])}
    if name in ("JointModelRX", "JointModelRY", "JointModelRZ"):
        return True, unit[name[-1]]
    if name in ("JointModelPX", "JointModelPY", "JointModelPZ"):
        return False, unit[name[-1]]
    if name == "JointModelRevoluteUnaligned":
        a = np.asarray(jm.extract().axis, dtype=float)
        return True, a / np.linalg.norm(a)
    if name == "JointModelPrismaticUnaligned":
        a = np.asarray(jm.extract().axis, dtype=float)
        return False, a / np.linalg.norm(a)
    raise ValueError(f"joint type {name} is not supported by the fast collision check")


def _elementaries(model: pin.Model, j: int) -> list[_Elementary]:
    """The 1-dof motions making joint ``j``, the first one carrying the joint's placement."""
    jm = model.joints[j]
    placement = model.jointPlacements[j]
    if jm.shortname() == "JointModelComposite":
        comp = jm.extract()
        out = []
        q = jm.idx_q
        for k, (sub, sub_placement) in enumerate(zip(comp.joints, comp.jointPlacements,
                                                     strict=True)):
            P = placement * sub_placement if k == 0 else sub_placement
            revolute, axis = _axis_of(sub)
            out.append(_Elementary(np.array(P.rotation), np.array(P.translation), revolute,
                                   axis, q))
            q += sub.nq
        return out
    revolute, axis = _axis_of(jm)
    return [_Elementary(np.array(placement.rotation), np.array(placement.translation),
                        revolute, axis, int(jm.idx_q))]


def _skew(a: FloatArray) -> FloatArray:
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


class BatchKinematics:
    """Batched forward kinematics of some joints of a model, the others held fixed.

    The joints in ``moving`` (model joint ids) move; every other joint keeps its value in
    ``q0``. For a batch of configurations, :meth:`compute` gives the world placement of every
    moving joint in slots ``1..``; slot 0 is the identity (the world, for everything that the
    moving joints do not carry).

    Args:
        model: a Pinocchio model whose joints are 1-dof revolute or prismatic, or composites
            of them (the planar base).
        moving: the joints that move.
        q0: the configuration, shape (nq,), of every other joint.
    """

    def __init__(self, model: pin.Model, moving: Sequence[int], q0: FloatArray) -> None:
        self.model = model
        self.q0 = np.array(q0, dtype=float)
        self.joints = sorted(int(j) for j in set(moving) if j > 0)
        self.slot_of = {j: s + 1 for s, j in enumerate(self.joints)}
        self.n_slots = len(self.joints) + 1
        data = model.createData()
        pin.forwardKinematics(model, data, self.q0)
        self.oMi0 = [pin.SE3(data.oMi[j]) for j in range(model.njoints)]
        self.mover = self._movers()
        # per moving joint: parent slot, constant offset, and its elementary motions
        self._steps: list[tuple[int, list[tuple[FloatArray, FloatArray, bool, FloatArray,
                                                 FloatArray, FloatArray, int]]]] = []
        for j in self.joints:
            pm = self.mover[int(model.parents[j])]
            offset = self.oMi0[pm].inverse() * self.oMi0[int(model.parents[j])]
            elems = _elementaries(model, j)
            R_prev, t_prev = np.array(offset.rotation), np.array(offset.translation)
            chain = []
            for e in elems:
                R = R_prev @ e.R
                t = R_prev @ e.t + t_prev
                a = e.axis
                # R(q) = R @ (c I + s K + (1 - c) a a^T) for a revolute motion
                chain.append((R, t, e.revolute, R @ _skew(a), (R @ a)[:, None] * a[None, :],
                              R @ a, e.q_index))
                R_prev, t_prev = np.eye(3), np.zeros(3)
            self._steps.append((self.slot_of[pm] if pm else 0, chain))
        self._packed = self._pack()

    def _movers(self) -> list[int]:
        """For every joint, the nearest moving joint at or above it (0: none)."""
        moving = set(self.joints)
        out = [0] * self.model.njoints
        for j in range(1, self.model.njoints):
            out[j] = j if j in moving else out[int(self.model.parents[j])]
        return out

    def local(self, joint: int, placement: pin.SE3) -> pin.SE3:
        """A placement given in ``joint``'s frame, expressed in its mover's frame (at q0).

        For a body that no moving joint carries, the result is its world placement.
        """
        mover = self.mover[joint]
        return self.oMi0[mover].inverse() * self.oMi0[joint] * placement

    def compute(self, qs: FloatArray) -> tuple[FloatArray, FloatArray]:
        """World rotations (B, S, 3, 3) and translations (B, S, 3) of the slots, for qs (B, nq).

        ``qs`` must hold the held joints at ``q0``. Computed by a compiled kernel
        (:func:`.fast_kernels.chain_kinematics`) along the chain of elementary motions.
        """
        return chain_kinematics(np.ascontiguousarray(qs, dtype=float), *self._packed)

    def _pack(self) -> tuple[NDArray[Any], ...]:
        """The chain as flat arrays for :func:`.fast_kernels.chain_kinematics`."""
        parent, first = [], [0]
        elems: list[tuple[FloatArray, FloatArray, bool, FloatArray, FloatArray, FloatArray,
                          int]] = []
        for ps, chain in self._steps:
            parent.append(ps)
            elems.extend(chain)
            first.append(len(elems))

        def stack(k: int, shape: tuple[int, ...]) -> FloatArray:
            return np.ascontiguousarray(np.array([e[k] for e in elems], dtype=float)
                                        .reshape((len(elems), *shape)))

        return (np.array(parent, dtype=np.int64), np.array(first, dtype=np.int64),
                stack(0, (3, 3)), stack(1, (3,)),
                np.array([e[2] for e in elems], dtype=bool).reshape(-1),
                stack(3, (3, 3)), stack(4, (3, 3)), stack(5, (3,)),
                np.array([e[6] for e in elems], dtype=np.int64).reshape(-1))


# -- joint-space tables for pairs two joints apart ------------------------------------------

TABLE_VERSION = 3
_TABLE_TOP = 8  # cells per joint at the coarsest level
_TABLE_DEPTH = 6  # halvings: 8 * 2**6 = 512 cells per joint at the finest level
_TABLE_SLACK = 1e-4  # metres added to every certification margin
_TABLE_HOT_BUDGET = 40_000  # most cells in contact refined at one level


@dataclass(frozen=True, eq=False)
class PairTable:
    """Where in the joint space of the joints between two bodies they certainly do not touch.

    The relative placement of two robot bodies separated by one or two joints (the joints on
    the kinematic path between them) depends on those joints only. The joints' ranges are cut
    into cells; a cell is marked free when, at its centre, the bodies' meshes are farther
    apart than the most the cell lets them move (each joint's half-width times the largest
    distance of the moved body from the joint's axis; the half-width itself for a prismatic
    joint): then no configuration in the cell is in collision for this pair. Cells are
    refined (quadtree) only near the boundary of collision.

    Attributes:
        first: geometry index of one body.
        second: geometry index of the other.
        q_indices: configuration entries of the path joints, shape (d,), d = 1 or 2.
        lower: the joints' lower limits, shape (d,).
        upper: the joints' upper limits, shape (d,).
        free: shape (n,) or (n, n): the certified-free cells at the finest level.
    """

    first: int
    second: int
    q_indices: IntArray
    lower: FloatArray
    upper: FloatArray
    free: BoolArray

    def lookup(self, qs: FloatArray) -> BoolArray:
        """Per configuration of ``qs`` (B, nq): certainly free of contact for this pair."""
        if len(qs) == 1:  # one configuration: plain Python is faster than numpy here
            cell = []
            for i, qi in enumerate(self.q_indices):
                v, lo, hi = float(qs[0, qi]), float(self.lower[i]), float(self.upper[i])
                if not lo <= v <= hi:
                    return np.zeros(1, dtype=bool)
                n = self.free.shape[i]
                cell.append(min(int((v - lo) / (hi - lo) * n), n - 1))
            return np.array([bool(self.free[tuple(cell)])])
        x = qs[:, self.q_indices]
        n = np.array(self.free.shape)
        inside = np.all((x >= self.lower) & (x <= self.upper), axis=1)
        cell = np.floor((x - self.lower) / (self.upper - self.lower) * n).astype(np.int64)
        cell = np.clip(cell, 0, n - 1)
        return inside & self.free[tuple(cell.T)]


def _path_joints(model: pin.Model, ja: int, jb: int) -> list[int]:
    def up(j: int) -> set[int]:
        out = set()
        while j:
            out.add(j)
            j = int(model.parents[j])
        return out

    return sorted(up(ja) ^ up(jb))


def _table_key(robot: Robot, a: int, b: int, joints: list[int], spheres: list[SphereSet]
               ) -> str:
    import hashlib

    model, cm = robot.model, robot.collision_model
    h = hashlib.sha256(f"pair-table:{TABLE_VERSION}:{_TABLE_TOP}:{_TABLE_DEPTH}".encode())
    for g in (a, b):
        go = cm.geometryObjects[g]
        h.update(np.asarray(go.placement.homogeneous).tobytes())
        h.update(spheres[g].centers.tobytes())
        h.update(spheres[g].radii.tobytes())
        geom = go.geometry
        if hasattr(geom, "vertices"):
            h.update(np.ascontiguousarray(np.asarray(geom.vertices(), dtype=float)).tobytes())
        h.update(type(geom).__name__.encode())
    kin = BatchKinematics(model, joints, robot.q_neutral)
    rng = np.random.default_rng(7)
    qs = np.repeat(robot.q_neutral[None], 4, axis=0)
    for j in joints:
        qi = int(model.joints[j].idx_q)
        qs[:, qi] = rng.uniform(model.lowerPositionLimit[qi], model.upperPositionLimit[qi], 4)
        h.update(np.array([model.lowerPositionLimit[qi], model.upperPositionLimit[qi]]).tobytes())
    R, t = kin.compute(qs)
    for g in (a, b):
        go = cm.geometryObjects[g]
        local = kin.local(int(go.parentJoint), go.placement)
        s = kin.slot_of.get(kin.mover[int(go.parentJoint)], 0)
        world_t = np.einsum("bij,j->bi", R[:, s], local.translation) + t[:, s]
        h.update(np.round(world_t, 9).tobytes())
    return h.hexdigest()[:32]


def build_pair_table(robot: Robot, a: int, b: int, spheres: list[SphereSet],
                     use_cache: bool = True) -> PairTable | None:
    """The joint-space table of robot geometries ``a`` and ``b``, or None when not tabulable.

    Tabulable: one or two 1-dof joints (with finite limits) between the bodies.
    """
    import coal

    model, cm = robot.model, robot.collision_model
    ga, gb = cm.geometryObjects[a], cm.geometryObjects[b]
    joints = _path_joints(model, int(ga.parentJoint), int(gb.parentJoint))
    if not 1 <= len(joints) <= 2:
        return None
    for j in joints:
        jm = model.joints[j]
        if jm.nq != 1 or jm.shortname() == "JointModelComposite":
            return None
        qi = int(jm.idx_q)
        if not (np.isfinite(model.lowerPositionLimit[qi])
                and np.isfinite(model.upperPositionLimit[qi])):
            return None
    qidx = np.array([int(model.joints[j].idx_q) for j in joints], dtype=np.int64)
    lower = np.array(model.lowerPositionLimit[qidx], dtype=float)
    upper = np.array(model.upperPositionLimit[qidx], dtype=float)
    if np.any(upper <= lower):
        return None
    name = f"pairs/{_table_key(robot, a, b, joints, spheres)}.npz"
    path = cache_dir() / name
    for found in cached_files(name) if use_cache else []:
        try:
            with np.load(found) as data:
                free = np.asarray(data["free"], dtype=bool)
            if free.shape == (_TABLE_TOP << _TABLE_DEPTH,) * len(joints):
                return PairTable(a, b, qidx, lower, upper, free)
        except (OSError, KeyError, ValueError):
            pass
    kin = BatchKinematics(model, joints, robot.q_neutral)
    # per path joint: how far a unit of its motion can move the body it carries
    rate = []
    for j in joints:
        jm = model.joints[j]
        revolute, _ = _axis_of(jm)
        if not revolute:
            rate.append(1.0)
            continue
        carried = a if j in _ancestors(model, int(ga.parentJoint)) else b
        go = cm.geometryObjects[carried]
        s = spheres[carried]
        # the carried body's balls in joint j's frame bound, via the chain, its reach
        local = kin.local(int(go.parentJoint), go.placement)
        mover = kin.mover[int(go.parentJoint)]
        c = s.centers @ local.rotation.T + local.translation  # in the mover's frame
        reach = float(np.max(np.linalg.norm(c, axis=1) + s.radii))
        k = mover
        while k != j:  # the other path joint lies between j and the body
            parent_mover = kin.mover[int(model.parents[k])]
            offset = kin.oMi0[parent_mover].inverse() * kin.oMi0[k]
            reach += float(np.linalg.norm(offset.translation))
            k = parent_mover
        rate.append(reach)
    rates = np.array(rate)
    d = len(joints)
    top = np.array([_TABLE_TOP] * d)
    fine = _TABLE_TOP << _TABLE_DEPTH
    free = np.zeros((fine,) * d, dtype=bool)
    width = (upper - lower) / top  # cell widths at level 0
    geom_a, geom_b = ga.geometry, gb.geometry
    la = kin.local(int(ga.parentJoint), ga.placement)
    lb = kin.local(int(gb.parentJoint), gb.placement)
    sa = kin.slot_of.get(kin.mover[int(ga.parentJoint)], 0)
    sb = kin.slot_of.get(kin.mover[int(gb.parentJoint)], 0)
    res = coal.CollisionResult()
    req_margin = coal.CollisionRequest()
    req_plain = coal.CollisionRequest()
    cells = np.array(np.meshgrid(*[np.arange(n) for n in top], indexing="ij")).reshape(d, -1).T
    for level in range(_TABLE_DEPTH + 1):
        if len(cells) == 0:
            break
        w = width / (1 << level)
        centre = lower + (cells + 0.5) * w
        qs = np.repeat(robot.q_neutral[None], len(cells), axis=0)
        qs[:, qidx] = centre
        R, t = kin.compute(qs)
        Ra = R[:, sa] @ la.rotation
        ta = np.einsum("bij,j->bi", R[:, sa], la.translation) + t[:, sa]
        Rb = R[:, sb] @ lb.rotation
        tb = np.einsum("bij,j->bi", R[:, sb], lb.translation) + t[:, sb]
        req_margin.security_margin = float(np.sum(rates * w / 2.0)) + _TABLE_SLACK
        block = 1 << (_TABLE_DEPTH - level)
        nxt = []
        hot = []  # cells whose centre is in contact: refined too, within a budget
        for i, cell in enumerate(cells):
            Ta = coal.Transform3s(Ra[i], ta[i])
            Tb = coal.Transform3s(Rb[i], tb[i])
            res.clear()
            if coal.collide(geom_a, Ta, geom_b, Tb, req_plain, res):
                if level < _TABLE_DEPTH:
                    hot.append(cell)
                continue
            res.clear()
            if not coal.collide(geom_a, Ta, geom_b, Tb, req_margin, res):
                sl = tuple(slice(int(c) * block, (int(c) + 1) * block) for c in cell)
                free[sl] = True
            elif level < _TABLE_DEPTH:
                nxt.append(cell)
        if hot:
            nxt.extend(_boundary_cells(np.array(hot), nxt, free, level, d))
        if not nxt:
            break
        base = np.array(nxt) * 2
        offs = np.array(np.meshgrid(*[[0, 1]] * d, indexing="ij")).reshape(d, -1).T
        cells = (base[:, None, :] + offs[None]).reshape(-1, d)
    if use_cache:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(".tmp.npz")
            np.savez_compressed(tmp, free=free)
            tmp.replace(path)
        except OSError:
            pass
    return PairTable(a, b, qidx, lower, upper, free)


def _boundary_cells(hot: IntArray, boundary: list[IntArray], free: BoolArray, level: int,
                    d: int) -> list[IntArray]:
    """The cells in contact at their centre that touch a free or undecided neighbour.

    Cells deep inside the region of contact are not refined: only the boundary of the free
    region matters.
    """
    n = _TABLE_TOP << level
    block = 1 << (_TABLE_DEPTH - level)
    shape = (n, block) * d
    near: BoolArray = np.asarray(free.reshape(shape).any(axis=tuple(range(1, 2 * d, 2))))
    if boundary:
        b = np.array(boundary)
        near[tuple(b.T)] = True
    out = []
    for cell in hot:
        for axis in range(d):
            for step in (-1, 1):
                nb = cell.copy()
                nb[axis] += step
                if 0 <= nb[axis] < n and near[tuple(nb)]:
                    out.append(cell)
                    break
            else:
                continue
            break
    if len(out) * 4 > _TABLE_HOT_BUDGET:
        return []
    return out


def _ancestors(model: pin.Model, j: int) -> set[int]:
    out = set()
    while j:
        out.add(j)
        j = int(model.parents[j])
    return out


# -- scene parts ----------------------------------------------------------------------------


@dataclass(frozen=True)
class _Part:
    """A scene part for the fast check: a box, a cylinder or a capsule (sphere) in the world."""

    object: str
    name: str
    kind: int  # _BOX, _CYLINDER, _CAPSULE
    R: FloatArray  # (3, 3) world rotation of the part's frame
    t: FloatArray  # (3,)
    params: FloatArray  # box: half extents; cylinder: (r, half length, -); capsule: (0, hl, -)
    rounding: float  # capsule or sphere radius
    bound: float  # radius of a ball about t holding the part
    slot: int = 0  # the kinematic slot it moves with (0: fixed in the world)


def _fast_part(obj: str, name: str, shape: Any, T: Pose) -> _Part:
    if isinstance(shape, Box):
        h = shape.half_extents
        return _Part(obj, name, _BOX, T.rotation, T.translation, h, 0.0, float(np.linalg.norm(h)))
    if isinstance(shape, Mesh):  # by its vertices' bounding box
        T = T @ Pose(np.eye(3), shape.center)
        h = shape.half_extents
        return _Part(obj, name, _BOX, T.rotation, T.translation, h, 0.0, float(np.linalg.norm(h)))
    if isinstance(shape, Cylinder):
        hl = shape.length / 2.0
        return _Part(obj, name, _CYLINDER, T.rotation, T.translation,
                     np.array([shape.radius, hl, 0.0]), 0.0, float(np.hypot(shape.radius, hl)))
    if isinstance(shape, Capsule):
        hl = shape.length / 2.0
        return _Part(obj, name, _CAPSULE, T.rotation, T.translation, np.array([0.0, hl, 0.0]),
                     shape.radius, hl + shape.radius)
    if isinstance(shape, Sphere):
        return _Part(obj, name, _CAPSULE, T.rotation, T.translation, np.zeros(3),
                     shape.radius, shape.radius)
    raise TypeError(f"unsupported shape {type(shape).__name__}")


def _half_extents(part: _Part) -> FloatArray:
    """The half extents (3,) of the world-aligned box about ``part.t`` that holds the part."""
    if part.kind == _BOX:
        h = np.abs(part.R) @ part.params
    else:  # a cylinder's or a capsule's axis is its frame's z
        axis = np.abs(part.R[:, 2])
        radius = part.params[0] * np.sqrt(np.clip(1.0 - axis * axis, 0.0, 1.0))
        h = radius + part.params[1] * axis
    return np.asarray(h + part.rounding, dtype=float)


def _coal_part(name: str, label: str, geometry: Any, T: Pose) -> _Part | None:
    """A coal primitive as a part (in the frame ``T`` is given in), or None for a mesh."""
    import coal

    shape: Any
    if isinstance(geometry, coal.Box):
        shape = Box(2.0 * np.asarray(geometry.halfSide))
    elif isinstance(geometry, coal.Capsule):
        shape = Capsule(float(geometry.radius), 2.0 * float(geometry.halfLength))
    elif isinstance(geometry, coal.Cylinder):
        shape = Cylinder(float(geometry.radius), 2.0 * float(geometry.halfLength))
    elif isinstance(geometry, coal.Sphere):
        shape = Sphere(float(geometry.radius))
    else:
        return None
    return _fast_part(name, label, shape, T)


def _coal_geometry(shape: Any) -> Any:
    import coal

    if isinstance(shape, Box):
        return coal.Box(*[float(v) for v in shape.size])
    if isinstance(shape, Cylinder):
        return coal.Cylinder(float(shape.radius), float(shape.length))
    if isinstance(shape, Capsule):
        return coal.Capsule(float(shape.radius), float(shape.length))
    if isinstance(shape, Sphere):
        return coal.Sphere(float(shape.radius))
    if isinstance(shape, Mesh):
        geom = coal.MeshLoader().load(shape.path, np.asarray(shape.scale, dtype=float))
        geom.computeLocalAABB()
        return geom
    raise TypeError(f"unsupported shape {type(shape).__name__}")


def _se3(T: Pose) -> pin.SE3:
    return pin.SE3(np.array(T.rotation), np.array(T.translation))


def boxes_overlap(At: FloatArray, ta: FloatArray, ha: FloatArray, Bt: FloatArray,
                  tb: FloatArray, hb: FloatArray) -> BoolArray:
    """Whether pairs of oriented boxes overlap (the separating-axis test on 15 axes).

    Each box is given by its axes as the rows of ``At`` / ``Bt`` (F, 3, 3), its centre
    ``ta`` / ``tb`` (F, 3) and half extents ``ha`` / ``hb`` (F, 3). Exact up to a 1e-9
    allowance that keeps nearly parallel edges from hiding an overlap.
    """
    Rm = At @ Bt.transpose(0, 2, 1)  # Rm[i, j] = a_i . b_j
    T = np.einsum("fij,fj->fi", At, tb - ta)  # B's centre in A's frame
    Ra = np.abs(Rm) + 1e-9
    apart = np.zeros(len(At), dtype=bool)
    for i in range(3):  # A's axes
        apart |= np.abs(T[:, i]) > ha[:, i] + (hb * Ra[:, i, :]).sum(1)
    for j in range(3):  # B's axes
        apart |= np.abs((T * Rm[:, :, j]).sum(1)) > (ha * Ra[:, :, j]).sum(1) + hb[:, j]
    for i in range(3):  # the edges' cross products
        i1, i2 = (i + 1) % 3, (i + 2) % 3
        for j in range(3):
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            lhs = np.abs(T[:, i2] * Rm[:, i1, j] - T[:, i1] * Rm[:, i2, j])
            rhs = (ha[:, i1] * Ra[:, i2, j] + ha[:, i2] * Ra[:, i1, j]
                   + hb[:, j1] * Ra[:, i, j2] + hb[:, j2] * Ra[:, i, j1])
            apart |= lhs > rhs
    return ~apart


def part_distance(points: FloatArray, kind: IntArray, R: FloatArray, t: FloatArray,
                  params: FloatArray, rounding: FloatArray) -> FloatArray:
    """Signed distances (F,) from points (F, 3) to parts given per point (exact, metres).

    ``kind``, ``R`` (F, 3, 3), ``t`` (F, 3), ``params`` (F, 3) and ``rounding`` (F,) describe
    each point's part: a box (half extents), a cylinder along z (radius, half length) or a
    capsule along z (half length; ``rounding`` its radius; a sphere has half length 0).
    Negative inside.
    """
    d = points - t
    p = np.einsum("fji,fj->fi", R, d)  # R^T (point - t)
    ax = np.abs(p)
    box = kind == _BOX
    radial = np.sqrt(p[:, 0] ** 2 + p[:, 1] ** 2)
    q0 = np.where(box, ax[:, 0], radial) - params[:, 0]
    q1 = np.where(box, ax[:, 1], ax[:, 2]) - params[:, 1]
    q2 = np.where(box, ax[:, 2] - params[:, 2], -_BIG)
    outside = np.sqrt(np.maximum(q0, 0) ** 2 + np.maximum(q1, 0) ** 2 + np.maximum(q2, 0) ** 2)
    inside = np.minimum(np.maximum(np.maximum(q0, q1), q2), 0.0)
    return outside + inside - rounding


# -- bodies ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class _Body:
    """A rigid body of the fast check: a robot geometry or a held object's part."""

    name: str  # robot link or object name, as reported
    label: str  # unique label (geometry name, or object/part)
    joint: int  # the model joint it moves with
    placement: pin.SE3  # T_joint_body
    spheres: SphereSet  # in the body's frame
    tree: SphereTree  # over the spheres, in the body's frame
    held: str | None  # the held object's name, for a held part
    geometry: int  # index in the exact model


_FIT_CACHE: weakref.WeakKeyDictionary[Robot, dict[float, list[SphereSet]]] = (
    weakref.WeakKeyDictionary())


def robot_spheres(robot: Robot, tolerance: float = DEFAULT_TOLERANCE,
                  use_cache: bool = True) -> list[SphereSet]:
    """The sphere set of every geometry of ``robot.collision_model``, in geometry frames."""
    per_robot = _FIT_CACHE.setdefault(robot, {})
    if tolerance not in per_robot:
        each = [(g.geometry, geometry_tolerance(g.geometry, tolerance))
                for g in robot.collision_model.geometryObjects]
        if use_cache:
            _say_when_fitting(robot.name, each)
        per_robot[tolerance] = [geometry_spheres(g, tol, use_cache) for g, tol in each]
    return per_robot[tolerance]


def _say_when_fitting(robot: str, each: Sequence[tuple[Any, float]]) -> None:
    """Log (``taskmatrix`` logger, INFO: the command line shows it) that ``robot``'s meshes
    (of ``each`` geometry and its tolerance) are about to be fitted: the once-only wait a
    robot's first load costs (seconds to minutes), which would otherwise pass in silence.
    """
    meshes = [(g, tol) for g, tol in each if is_mesh(g)]
    todo = sum(1 for g, tol in meshes if not cached_files(mesh_cache_name(g, tol)))
    if todo:
        LOG.info("%s: fitting collision balls to %d of its %d meshes, and tabulating its "
                 "closest pairs: once, a minute or two (cached in %s)", robot, todo,
                 len(meshes), cache_dir())


SMALL_FRACTION = 0.1
"""A small geometry's balls may protrude by at most this fraction of its bounding radius."""
SMALLEST_TOLERANCE = 0.002
"""Metres: the tightest tolerance a small geometry gets."""


def geometry_tolerance(geometry: Any, tolerance: float) -> float:
    """The tolerance for one geometry: ``tolerance``, tighter for small ones (fingers).

    Small links sit close to each other (the phalanges of a hand): they get balls that
    protrude at most :data:`SMALL_FRACTION` of their size, down to
    :data:`SMALLEST_TOLERANCE`.
    """
    geometry.computeLocalAABB()
    radius = float(geometry.aabb_radius)
    return float(min(tolerance, max(SMALLEST_TOLERANCE, SMALL_FRACTION * radius)))


_TREE_CACHE: weakref.WeakKeyDictionary[Robot, dict[float, list[SphereTree]]] = (
    weakref.WeakKeyDictionary())


def robot_trees(robot: Robot, tolerance: float = DEFAULT_TOLERANCE,
                use_cache: bool = True) -> list[SphereTree]:
    """A bounding-ball tree over each geometry's sphere set, in geometry frames."""
    per_robot = _TREE_CACHE.setdefault(robot, {})
    if tolerance not in per_robot:
        per_robot[tolerance] = [_tree(s, use_cache)
                                for s in robot_spheres(robot, tolerance, use_cache)]
    return per_robot[tolerance]


def _tree(spheres: SphereSet, use_cache: bool = False) -> SphereTree:
    """The tree of a sphere set; an empty set (a geometry without triangles) gets a point.
    With ``use_cache``, read from (or stored in) the disk cache: a robot's trees, the same
    in every process that loads it.
    """
    if len(spheres) == 0:
        spheres = SphereSet(np.zeros((1, 3)), np.zeros(1))
    return cached_tree(spheres, TREE_ARITY, use_cache)


_TABLE_CACHE: weakref.WeakKeyDictionary[Robot, dict[float, dict[tuple[int, int], PairTable]]] = (
    weakref.WeakKeyDictionary())


def robot_tables(robot: Robot, spheres: list[SphereSet], tolerance: float,
                 use_cache: bool = True) -> dict[tuple[int, int], PairTable]:
    """Joint-space tables of the robot's active pairs that one or two joints separate."""
    per_robot = _TABLE_CACHE.setdefault(robot, {})
    if tolerance not in per_robot:
        cm = robot.collision_model
        tables = {}
        for p in cm.collisionPairs:
            a, b = int(p.first), int(p.second)
            table = build_pair_table(robot, a, b, spheres, use_cache)
            if table is not None:
                tables[(a, b)] = table
        per_robot[tolerance] = tables
    return per_robot[tolerance]


class PinocchioCollision:
    """The collision skill for one robot: makes checkers for worlds and groups.

    Args:
        robot: the robot.
        tolerance: how far, in metres, the fast check's balls may reach beyond a mesh (fewer
            balls when larger; more false positives too).
        use_cache: read and write fitted sphere sets and pair tables under
            ``~/.cache/taskmatrix``.
        tables: use joint-space tables (:class:`PairTable`) for the pairs one or two joints
            apart (they spare the fast check its closest, costliest pairs).
    """

    def __init__(self, robot: Robot, *, tolerance: float = DEFAULT_TOLERANCE,
                 use_cache: bool = True, tables: bool = True) -> None:
        self.robot = robot
        self.tolerance = tolerance
        self.spheres = robot_spheres(robot, tolerance, use_cache)
        self.trees = robot_trees(robot, tolerance, use_cache)
        self.tables = robot_tables(robot, self.spheres, tolerance, use_cache) if tables else {}

    def checker(self, state: WorldState, group: str | None = None,
                ignore: Sequence[Ignore] = ()) -> PinocchioChecker:
        """A checker for ``state``'s world; with ``group``, only that group's joints move.

        Raises:
            RobotDescriptionError: ``group`` is not a group of the robot.
            SceneError: a name in ``ignore`` is not an object of the scene.
        """
        return PinocchioChecker(self, state, group, ignore)


class PinocchioChecker:
    """Collision checking of configurations in one world; see the module's documentation.

    Attributes:
        group: the moving group's name, or None (every joint moves).
        q_indices: the configuration entries that move, shape (k,).
        static_contacts: contacts, found once at construction, between bodies the group
            cannot move relative to each other; when not empty every configuration is in
            collision.
        obstacles: the scene's objects the robot is checked against (not the held, ignored
            or removed ones).
        held_objects: the held objects, by name, with the hand side holding each.
        n_self_pairs: robot (and held-object) pairs the fast check examines.
        n_part_pairs: those of them where one body is a primitive, checked exactly against
            the other's balls (or, two boxes, against each other).
        n_scene_pairs: body-to-scene-part pairs the fast check examines.
        n_leaves: leaf balls of all the bodies' trees.
        n_moving_exact_pairs: pairs the exact check examines per configuration (the
            others are static: checked once).
    """

    def __init__(self, skill: PinocchioCollision, state: WorldState, group: str | None,
                 ignore: Sequence[Ignore]) -> None:
        robot = skill.robot
        self.robot = robot
        self.model: pin.Model = robot.model
        self.state = state
        self.group = group
        if group is None:  # every joint but a fixed base's mount (where the scene put it)
            moving = [j for j in range(1, self.model.njoints)
                      if str(self.model.names[j]) != MOUNT_JOINT]
            self.q_indices = np.arange(self.model.nq)
        else:
            g = robot.group(group)
            names = [BASE_JOINT if n in BASE_COORDINATES else n for n in g.joints]
            moving = sorted({int(self.model.getJointId(n)) for n in names})
            self.q_indices = np.array(g.q_indices, dtype=np.int64)
        self.q0 = np.array(state.q, dtype=float)
        if self.q0.shape != (self.model.nq,):
            raise ValueError(f"state.q has shape {self.q0.shape}, expected ({self.model.nq},)")
        self.ignore = {e for e in ignore if isinstance(e, str)}
        known = set(state.object_poses) | set(state.scene.objects)
        unknown = sorted(self.ignore - known)
        if unknown:
            raise SceneError(f"cannot ignore {', '.join(repr(u) for u in unknown)}: not in "
                             f"scene '{state.scene.name}'; known: {', '.join(sorted(known))}")
        self.kin = BatchKinematics(self.model, moving, self.q0)
        self._allowed = self._allowed_pairs([e for e in ignore if not isinstance(e, str)], known)
        self.objects_moved = 0  # times move_objects moved objects (a certifier's key)
        self._build_world(skill)
        self._build_exact()
        self._build_fast(skill.tables)
        self._check_static()

    def _allowed_pairs(self, pairs: Sequence[Ignore], known: set[str]
                       ) -> set[frozenset[str]]:
        """The pairs of names (robot links, objects) allowed to touch, from ``ignore``'s
        pairs: each end an object, a link with geometry, or ``hand.<side>`` (its links).
        """
        robot = self.robot
        links = set(robot.geometry_links)
        allowed: set[frozenset[str]] = set()
        for pair in pairs:
            if len(pair) != 2:
                raise SceneError(f"an allowed contact is a pair of names, not {pair!r}")
            ends = []
            for name in pair:
                if name in known or name in links:
                    ends.append({name})
                elif name.startswith("hand.") and name[5:] in robot.hands:
                    ends.append(self._hand_links(name[5:]))
                else:
                    raise SceneError(
                        f"cannot allow a contact of {name!r}: neither an object of scene "
                        f"'{self.state.scene.name}', a link of {robot.name} with geometry, nor "
                        f"one of {', '.join('hand.' + s for s in robot.hands)}")
            allowed |= {frozenset((a, b)) for a in ends[0] for b in ends[1]}
        return allowed

    def _hand_links(self, side: str) -> set[str]:
        """The links with geometry of hand ``side``: on its finger joints and below them, and
        on the joint it grasps with.
        """
        joints = self._hand_joints(side)
        return {self.robot.geometry_links[i]
                for i, go in enumerate(self.robot.collision_model.geometryObjects)
                if int(go.parentJoint) in joints}

    def _hand_joints(self, side: str) -> set[int]:
        """Hand ``side``'s joints: its finger joints and those below them, and the joint it
        grasps with.
        """
        hand = self.robot.hand(side)
        roots = {int(self.model.getJointId(n)) for n in hand.fingers.joints}
        joints = {hand.parent_joint}
        for j in range(1, self.model.njoints):
            k = j
            while k > 0:
                if k in roots:
                    joints.add(j)
                    break
                k = int(self.model.parents[k])
        return joints

    def _allows(self, a: str, b: str) -> bool:
        """Whether names ``a`` and ``b`` (links, objects) are allowed to touch."""
        return bool(self._allowed) and frozenset((a, b)) in self._allowed

    # ---------------------------------------------------------------------------------------
    # the world: bodies, scene parts, pairs
    def _build_world(self, skill: PinocchioCollision) -> None:
        robot, state = self.robot, self.state
        cm = robot.collision_model
        bodies: list[_Body] = []
        for i, go in enumerate(cm.geometryObjects):
            bodies.append(_Body(robot.geometry_links[i], str(go.name), int(go.parentJoint),
                                pin.SE3(go.placement), skill.spheres[i], skill.trees[i], None,
                                i))
        self.n_robot = len(bodies)
        held_objects: dict[str, str] = {}  # object -> hand side
        self._held_parts: list[tuple[str, Any, pin.SE3, int]] = []
        for side, att in state.attachments.items():
            if att.object in self.ignore or att.object in state.removed:
                continue
            hand = robot.hand(att.hand if att.hand in robot.hands else side)
            obj = state.scene.object(att.object)
            frame = self.model.frames[hand.grasp_frame_id]
            T_joint_object = pin.SE3(frame.placement) * _se3(att.T_hand_object)
            held_objects[att.object] = hand.side
            for part in obj.parts:
                T = T_joint_object * _se3(part.T_object_part)
                spheres = shape_spheres(part.shape, skill.tolerance)
                bodies.append(_Body(att.object, f"{att.object}/{part.name}", hand.parent_joint,
                                    T, spheres, _tree(spheres), att.object, len(bodies)))
                self._held_parts.append((att.object, part.shape, T, hand.parent_joint))
        self.bodies = bodies
        self.held_objects = held_objects
        # the hand links a held object may touch: finger joints and below, the grasp joint
        hand_joints = {held_name: self._hand_joints(side)
                       for held_name, side in held_objects.items()}
        # scene parts
        parts: list[tuple[str, str, Any, Pose]] = []
        for name in state.present_objects():
            if name in self.ignore or name in held_objects:
                continue
            scene_object = state.scene.object(name)
            T_world_object = state.object_poses[name]
            for part in scene_object.parts:
                parts.append((name, part.name, part.shape, T_world_object @ part.T_object_part))
        self._scene_parts = parts
        self.obstacles = tuple(dict.fromkeys(obj for obj, _, _, _ in parts))
        # pairs between bodies: (a, b) indices into bodies, with a kind
        pairs: list[tuple[int, int, str]] = []
        for p in cm.collisionPairs:
            pairs.append((int(p.first), int(p.second), "self"))
        for a in range(self.n_robot, len(bodies)):
            holder = bodies[a].held
            assert holder is not None
            for b in range(self.n_robot):
                if (bodies[b].joint not in hand_joints[holder]
                        and not self._allows(bodies[b].name, holder)):
                    pairs.append((b, a, "attached"))
            for b in range(self.n_robot, a):
                if bodies[b].held != holder and not self._allows(bodies[b].name, holder):
                    pairs.append((b, a, "attached"))
        self._body_pairs = pairs

    # ---------------------------------------------------------------------------------------
    def _reach(self) -> tuple[FloatArray, FloatArray]:
        """Per body, a world ball (centre (n, 3), radius (n,)) it never leaves; inf: unknown.

        Sets :attr:`base_reach` too: a bound on how far from the planar base's origin any
        body gets, whatever the group's joints (0 when the group does not move the base).
        """
        model, kin = self.model, self.kin
        n = len(self.bodies)
        centre = np.zeros((n, 3))
        radius = np.zeros(n)
        self.base_reach = 0.0
        for i, body in enumerate(self.bodies):
            s = body.spheres
            local = kin.local(body.joint, body.placement)
            if len(s) == 0:
                continue
            c_body, r_body = s.bounding_sphere()
            c_local = local.rotation @ c_body + local.translation
            mover = kin.mover[body.joint]
            if mover == 0:
                centre[i], radius[i] = c_local, r_body
                continue
            # walk up the movers: the body stays within ext of the mover's origin, the mover's
            # origin within |offset| (+ travel) of its parent mover's origin, ...
            ext = float(np.linalg.norm(c_local)) + r_body
            j = mover
            top = j
            while j:
                jm = model.joints[j]
                if jm.shortname() == "JointModelComposite":  # the planar base: anywhere
                    self.base_reach = max(self.base_reach, ext)
                    ext = np.inf
                    break
                revolute, _ = _axis_of(jm)
                if not revolute:  # its origin slides: by at most the joint's range
                    qi = int(jm.idx_q)
                    ext += float(model.upperPositionLimit[qi] - model.lowerPositionLimit[qi])
                top = j
                pm = kin.mover[int(model.parents[j])]
                if pm == 0:
                    break
                offset = kin.oMi0[pm].inverse() * kin.oMi0[j]
                ext += float(np.linalg.norm(offset.translation))
                j = pm
            centre[i] = kin.oMi0[top].translation
            radius[i] = ext
        return centre, radius

    def floor_bounds(self) -> tuple[FloatArray, FloatArray] | None:
        """Where the planar base's origin need go: the (x, y) box (low (2,), high (2,)) of
        the scene parts grown by :attr:`base_reach`, or None when the group does not move
        the base or the scene has no part.

        Outside the box no body is within reach of a part, whatever the group's other
        joints; a free path that leaves it stays free with its (x, y) clamped to the box
        (what moves it clear of the parts changes no self-contact), so a search within the
        box loses no path. It can only be faster: a base's joint limits (``xy_limit``,
        10 m by default) make a space about a room's size many times over.
        """
        if not self.base_reach or not self._fast_parts:
            return None
        centres = np.array([p.t[:2] for p in self._fast_parts])
        half = np.array([_half_extents(p)[:2] for p in self._fast_parts])
        grow = self.base_reach + MARGIN
        return (centres - half).min(0) - grow, (centres + half).max(0) + grow

    def move_objects(self, poses: Mapping[str, Pose]) -> bool:
        """Move scene objects of this checker to ``poses`` (``T_world_object`` by name), in
        place: what a rebuild of the checker would give, at a fraction of its cost (a few
        array rows and geometry placements against the whole set-up).

        Only the objects' poses change: an object the checker leaves out (ignored, held,
        removed) is no business of it and is passed over. False, with nothing changed, when
        a move would change what the checker checks rather than where: a part that comes
        within reach of a body it was not paired with (a group that cannot reach it), or one
        paired with a body the group does not move (a static pair, checked once); then make
        a new checker. An unknown name is a SceneError.
        """
        moved: dict[int, Pose] = {}
        for name, T_world_object in poses.items():
            if name not in self.state.scene.objects:
                raise SceneError(f"no object '{name}' in scene '{self.state.scene.name}'")
            for k, (obj, pname, _, _) in enumerate(self._scene_parts):
                if obj == name:
                    scene_part = self.state.scene.object(name).part(pname)
                    moved[k] = T_world_object @ scene_part.T_object_part
        if not moved:
            return True
        static = {k for _, k in self._static_scene}
        if static & set(moved):
            return False
        new_parts = {k: replace(_fast_part(*self._scene_parts[k][:3], T), slot=0)
                     for k, T in moved.items()}
        finite = np.isfinite(self._reach_r)
        for k, part in new_parts.items():
            dist = self._point_part(self._reach_c, part)
            for i in np.flatnonzero(finite & (dist <= self._reach_r + 1e-6)):
                if k not in self._parts_of_body[i]:
                    return False  # it comes within reach of a body it was not paired with
        f32 = np.float32
        for k, part in new_parts.items():
            obj, pname, shape, _ = self._scene_parts[k]
            self._scene_parts[k] = (obj, pname, shape, moved[k])
            self._fast_parts[k] = part
            self._part_R[k], self._part_t[k] = part.R, part.t
            self._part_R9[k] = part.R.T.reshape(9).astype(f32)
            self._part_T3[k] = part.t.astype(f32)
            placement = _se3(moved[k])
            g = self._scene_geoms[k]
            self.exact_model.geometryObjects[g].placement = placement
            self._bp_geometry.geometryObjects[g].placement = placement
            for gm, _, _ in self._partial.values():
                gm.geometryObjects[g].placement = placement
            self._moved_geoms[g] = True  # its pairs are checked again, near a free one too
            self._any_moved = True
        self.objects_moved += 1
        return True

    def _build_exact(self) -> None:
        robot = self.robot
        gm: pin.GeometryModel = robot.collision_model.copy()
        gm.removeAllCollisionPairs()
        names = [b.name for b in self.bodies[: self.n_robot]]
        held_index: list[int] = []
        for obj, shape, T, joint in self._held_parts:
            go = pin.GeometryObject(f"held:{obj}:{len(held_index)}", int(joint), pin.SE3(T),
                                    _coal_geometry(shape))
            held_index.append(gm.addGeometryObject(go))
            names.append(obj)
        scene_index: list[int] = []
        reach_c, reach_r = self._reach()
        self._reach_c, self._reach_r = reach_c, reach_r
        self._fast_parts: list[_Part] = []
        for k, (obj, pname, shape, T) in enumerate(self._scene_parts):
            go = pin.GeometryObject(f"scene:{obj}:{pname}:{k}", 0, _se3(T), _coal_geometry(shape))
            scene_index.append(gm.addGeometryObject(go))
            names.append(obj)
            self._fast_parts.append(_fast_part(obj, pname, shape, T))
        # body index -> exact geometry index
        geom_of = list(range(self.n_robot)) + held_index
        pair_list: list[tuple[int, int, str]] = []
        for a, b, kind in self._body_pairs:
            pair_list.append((geom_of[a], geom_of[b], kind))
        # bodies against scene parts, unless the part is out of the body's reach, or a fixed
        # base's mount against a fixed object: neither moves in a run, and the mount may
        # rest on it (the robot's placement was checked when it was placed)
        parts_of_body: list[list[int]] = [[] for _ in self.bodies]
        mount = robot.mount_geometries
        for k, part in enumerate(self._fast_parts):
            dist = self._point_part(reach_c, part)
            fixed = self.state.scene.object(self._scene_parts[k][0]).fixed
            for i, body in enumerate(self.bodies):
                if np.isfinite(reach_r[i]) and dist[i] > reach_r[i] + 1e-6:
                    continue  # the body can never reach this part
                if self._allows(body.name, part.object):
                    continue  # allowed to touch
                if fixed and i < self.n_robot and i in mount:
                    continue
                parts_of_body[i].append(k)
                pair_list.append((geom_of[i], scene_index[k],
                                  "scene" if body.held is None else "attached"))
        self._parts_of_body = parts_of_body
        for a, b, _ in pair_list:
            gm.addCollisionPair(pin.CollisionPair(min(a, b), max(a, b)))
        self._exact_kinds = {(min(a, b), max(a, b)): kind for a, b, kind in pair_list}
        self.exact_model = gm
        self.exact_data = pin.GeometryData(gm)
        self.data = self.model.createData()
        self._geom_names = names
        self._geom_of_body = geom_of
        self._scene_geoms = scene_index

    @staticmethod
    def _point_part(points: FloatArray, part: _Part) -> FloatArray:
        n = len(points)
        return part_distance(points, np.full(n, part.kind), np.broadcast_to(part.R, (n, 3, 3)),
                             np.broadcast_to(part.t, (n, 3)), np.broadcast_to(part.params,
                                                                               (n, 3)),
                             np.full(n, part.rounding))

    # ---------------------------------------------------------------------------------------
    # the fast check's arrays
    def _build_fast(self, tables: dict[tuple[int, int], PairTable]) -> None:
        kin = self.kin
        slot_of_body = []
        for body in self.bodies:
            mover = kin.mover[body.joint]
            slot_of_body.append(kin.slot_of[mover] if mover else 0)
        # nodes grouped by slot (static first), each body's tree contiguous
        order = sorted(range(len(self.bodies)), key=lambda i: (slot_of_body[i], i))
        trees: list[SphereTree] = []
        offsets = [0] * len(self.bodies)
        tree_slots: list[int] = []
        n = 0
        for i in order:
            body = self.bodies[i]
            local = kin.local(body.joint, body.placement)
            tree = body.tree.transformed(local.rotation, local.translation)
            trees.append(tree)
            offsets[i] = n
            tree_slots.append(slot_of_body[i])
            n += len(tree)
        tree_offsets = [offsets[i] for i in order]
        K = max(t.children.shape[1] for t in trees) if trees else 4
        self.node_c = np.concatenate([t.centers for t in trees]) if trees else np.zeros((0, 3))
        self.node_r = np.concatenate([t.radii for t in trees]) if trees else np.zeros(0)
        kids = []
        for t, off in zip(trees, tree_offsets, strict=True):
            kid = np.full((len(t), K), -1, dtype=np.int64)
            kid[:, :t.children.shape[1]] = np.where(t.children >= 0, t.children + off, -1)
            kids.append(kid)
        self.node_children = np.concatenate(kids) if kids else np.zeros((0, K), dtype=np.int64)
        f32 = np.float32
        self.node_leaf = (np.concatenate([t.leaf for t in trees]) if trees
                          else np.zeros(0, dtype=bool))
        self.node_slot = np.concatenate([np.full(len(t), sl, dtype=np.int64)
                                         for t, sl in zip(trees, tree_slots, strict=True)])
        self.body_root = np.array(offsets, dtype=np.int64)
        self.body_slot = np.array(slot_of_body, dtype=np.int64)

        self.n_leaves = int(self.node_leaf.sum())
        # a descent's stack: at most (K - 1) waiting siblings a level of the two trees, + 1
        depth, level = 0, self.body_root
        while len(level):
            below = self.node_children[level].ravel()
            level = below[below >= 0]
            depth += len(level) > 0
        self._stack_size = 2 * depth * K + 1
        # dynamic pairs: bodies that move relative to each other
        dyn_a, dyn_b = [], []
        self._static_pairs: list[tuple[int, int]] = []
        rc, rr = self._reach_c, self._reach_r
        for a, b, _ in self._body_pairs:
            if self.body_slot[a] == self.body_slot[b]:
                self._static_pairs.append((a, b))
            elif np.linalg.norm(rc[a] - rc[b]) <= rr[a] + rr[b] + 1e-6 or not (
                    np.isfinite(rr[a]) and np.isfinite(rr[b])):
                dyn_a.append(a)
                dyn_b.append(b)
            # else: the two can never meet (each stays in a ball apart from the other's)
        sa, sp = [], []
        self._static_scene: list[tuple[int, int]] = []
        for i, plist in enumerate(self._parts_of_body):
            for k in plist:
                if int(self.body_slot[i]) == 0:
                    self._static_scene.append((i, k))
                else:
                    sa.append(i)
                    sp.append(k)
        # primitives of the robot and of held objects are checked exactly against balls
        body_part = np.full(len(self.bodies), -1, dtype=np.int64)
        for i, body in enumerate(self.bodies):
            local = kin.local(body.joint, body.placement)
            T = Pose(np.array(local.rotation), np.array(local.translation))
            if body.held is None:
                geometry = self.robot.collision_model.geometryObjects[i].geometry
                part = _coal_part(body.name, body.label, geometry, T)
            else:
                shape = self._held_parts[i - self.n_robot][1]
                part = _fast_part(body.name, body.label, shape, T)
            if part is not None:
                body_part[i] = len(self._fast_parts)
                self._fast_parts.append(replace(part, slot=int(self.body_slot[i])))
        tt_a, tt_b, tp_body, tp_part, bb_a, bb_b = [], [], [], [], [], []
        for a, b in zip(dyn_a, dyn_b, strict=True):
            pa_, pb_ = body_part[a], body_part[b]
            if pa_ < 0 and pb_ < 0:
                tt_a.append(a)
                tt_b.append(b)
                continue
            if (pa_ >= 0 and pb_ >= 0 and self._fast_parts[pa_].kind == _BOX
                    and self._fast_parts[pb_].kind == _BOX):
                bb_a.append(int(pa_))  # two boxes: the separating-axis test, exactly
                bb_b.append(int(pb_))
                continue
            # one side exact: the primitive (the larger one when both are)
            exact_b = pb_ >= 0 and (pa_ < 0 or self._fast_parts[pb_].bound
                                    >= self._fast_parts[pa_].bound)
            tp_body.append(a if exact_b else b)
            tp_part.append(int(pb_ if exact_b else pa_))
        self.pair_a = np.array(tt_a, dtype=np.int64)
        self.pair_b = np.array(tt_b, dtype=np.int64)
        self.n_self_pairs = len(tt_a) + len(tp_body) + len(bb_a)
        self.n_part_pairs = len(tp_body) + len(bb_a)
        self._bb_a = np.array(bb_a, dtype=np.int64)
        self._bb_b = np.array(bb_b, dtype=np.int64)
        self.scene_body = np.array(sa + tp_body, dtype=np.int64)
        self.scene_part = np.array(sp + tp_part, dtype=np.int64)
        self.n_scene_pairs = len(sa)
        parts = self._fast_parts
        self.part_kind = np.array([p.kind for p in parts], dtype=np.int64)
        self.part_params = np.array([p.params for p in parts], dtype=float).reshape(-1, 3)
        self.part_rounding = np.array([p.rounding for p in parts], dtype=float)
        self.part_slot = np.array([p.slot for p in parts], dtype=np.int64)
        bound = np.array([p.bound for p in parts], dtype=float)
        self._part_pair_thresh = (self.node_r[self.body_root[self.scene_body]]
                                  + bound[self.scene_part] + MARGIN) ** 2
        self._part_R = np.array([p.R for p in parts], dtype=float).reshape(-1, 3, 3)
        self._part_t = np.array([p.t for p in parts], dtype=float).reshape(-1, 3)
        # R^T rows (9) and translations of every part; moving ones are overwritten per batch
        self._part_R9 = self._part_R.transpose(0, 2, 1).reshape(-1, 9).astype(f32)
        self._part_T3 = self._part_t.astype(f32)
        self._moving_bodies = np.flatnonzero(self.body_slot > 0)
        # root test thresholds, and the joint-space table of each pair (-1: none)
        ra = self.node_r[self.body_root[self.pair_a]]
        rb = self.node_r[self.body_root[self.pair_b]]
        self.pair_thresh = (ra + rb + MARGIN) ** 2
        self._tables: list[PairTable] = []
        tid = np.full(len(tt_a), -1, dtype=np.int64)
        for k, (a, b) in enumerate(zip(tt_a, tt_b, strict=True)):
            key = (min(a, b), max(a, b))
            if a < self.n_robot and b < self.n_robot and key in tables:
                tid[k] = len(self._tables)
                self._tables.append(tables[key])
        self.pair_tid = tid
        self._pack_tables()

    def _pack_tables(self) -> None:
        """The pair tables as flat arrays for the kernel (:func:`.fast_kernels.fast_check`).

        Per table: its configuration entries (-1 past a one-joint table's one), limits and
        cells per joint, and where its cells start in one flat array of every table's.
        """
        n = len(self._tables)
        self._tab_q = np.full((n, 2), -1, dtype=np.int64)
        self._tab_lo = np.zeros((n, 2))
        self._tab_hi = np.ones((n, 2))
        self._tab_n = np.ones((n, 2), dtype=np.int64)
        self._tab_off = np.zeros(n, dtype=np.int64)
        flat: list[BoolArray] = []
        offset = 0
        for k, table in enumerate(self._tables):
            d = len(table.q_indices)
            self._tab_q[k, :d] = table.q_indices
            self._tab_lo[k, :d] = table.lower
            self._tab_hi[k, :d] = table.upper
            self._tab_n[k, :d] = table.free.shape
            self._tab_off[k] = offset
            flat.append(np.ascontiguousarray(table.free, dtype=bool).ravel())
            offset += table.free.size
        self._tab_free = np.concatenate(flat) if flat else np.zeros(0, dtype=bool)

    def _check_static(self) -> None:
        """Check once, exactly, the pairs that the moving joints cannot change."""
        self.static_contacts: tuple[Contact, ...] = ()
        q = self.q0
        pin.updateGeometryPlacements(self.model, self.data, self.exact_model, self.exact_data, q)
        index = {(int(p.first), int(p.second)): k
                 for k, p in enumerate(self.exact_model.collisionPairs)}
        contacts = []
        geom_of = self._geom_of_body
        pairs = [(geom_of[a], geom_of[b]) for a, b in self._static_pairs]
        pairs += [(geom_of[i], self._scene_geoms[k]) for i, k in self._static_scene]
        for a, b in pairs:
            key = (min(a, b), max(a, b))
            if pin.computeCollision(self.exact_model, self.exact_data, index[key]):
                contacts.append(self._contact(*key))
        self.static_contacts = tuple(contacts)
        self._static_collision = bool(contacts)
        self._build_broadphase({(min(a, b), max(a, b)) for a, b in pairs})

    def _build_broadphase(self, static: set[tuple[int, int]]) -> None:
        """The exact check's model for configurations: the pairs the group's motion changes.

        The static pairs were checked once (:meth:`_check_static`); checking them again for
        every configuration would give the same answer at the same cost (on TIAGo the Hey5
        phalanges, micrometres apart, cost 5 of the 6 ms of an exact check of every pair).
        The remaining pairs sit behind a broad phase (coal's dynamic AABB tree), which only
        skips pairs whose bounding boxes are apart.
        """
        gm = self.exact_model.copy()
        gm.removeAllCollisionPairs()
        kept = []
        for p in self.exact_model.collisionPairs:
            pair = (int(p.first), int(p.second))
            if pair not in static:
                gm.addCollisionPair(pin.CollisionPair(*pair))
                kept.append(pair)
        self.n_moving_exact_pairs = len(gm.collisionPairs)
        self._bp_geometry = gm
        self._bp_data = pin.GeometryData(gm)
        self._bp_model_data = self.model.createData()
        self._broadphase = pin.BroadPhaseManager_DynamicAABBTreeCollisionManager(
            self.model, gm, self._bp_data)
        self._bp_pairs = np.array(kept, dtype=np.int64).reshape(-1, 2)
        self._moves_of_q: BoolArray | None = None  # made at the first check near a free one
        self._free_q: FloatArray | None = None
        # geometries moved (move_objects) since the last configuration found free
        self._moved_geoms = np.zeros(len(gm.geometryObjects), dtype=bool)
        self._any_moved = False  # whether any is (the exact check's hot path skips them)
        self._partial: dict[bytes, Any] = {}
        self._partial_seen: set[bytes] = set()

    # ---------------------------------------------------------------------------------------
    # configurations
    def full(self, qs: FloatArray) -> FloatArray:
        """Full configurations (B, nq) for configurations given in full or for the group."""
        q = np.asarray(qs, dtype=float)
        single = q.ndim == 1
        q2 = q[None] if single else q
        if q2.ndim != 2:
            raise ValueError(f"configurations must have shape (nq,) or (B, nq), got {q.shape}")
        nq, k = self.model.nq, len(self.q_indices)
        if q2.shape[1] == nq:
            if k == nq:
                out = np.array(q2, dtype=float)
            else:
                out = np.repeat(self.q0[None], len(q2), axis=0)
                out[:, self.q_indices] = q2[:, self.q_indices]
        elif q2.shape[1] == k:
            out = np.repeat(self.q0[None], len(q2), axis=0)
            out[:, self.q_indices] = q2
        else:
            raise ValueError(f"a configuration has {nq} entries (or {k} for group "
                             f"'{self.group}'), got {q2.shape[1]}")
        return out[0] if single else out

    # ---------------------------------------------------------------------------------------
    # fast check
    def in_collision(self, q: FloatArray) -> bool:
        """The fast check (conservative) of one configuration."""
        return bool(self.in_collision_batch(np.asarray(q, dtype=float)[None])[0])

    def in_collision_batch(self, qs: FloatArray) -> BoolArray:
        """The fast check (conservative) of configurations ``qs`` (B, nq) or (B, k): (B,) bool.

        The batch's kinematics (:class:`BatchKinematics`), then one compiled kernel
        (:func:`.fast_kernels.fast_check`) that goes configuration by configuration and stops
        at the first pair that may touch: pairs of boxes, body pairs (root balls, joint-space
        tables, tree descents), bodies against parts. The scene parts' poses are read from
        ``_part_R9`` / ``_part_T3`` at every call; the robot's and the held objects'
        primitives are placed from their slot.
        """
        q = self.full(np.atleast_2d(np.asarray(qs, dtype=float)))
        B = q.shape[0]
        if self._static_collision:
            return np.ones(B, dtype=bool)
        hit = np.zeros(B, dtype=bool)
        if B == 0:
            return hit
        R, t = self.kin.compute(q)
        fast_check(R, t, q, self.node_c, self.node_r, self.node_children, self.node_leaf,
                   self.node_slot, self.body_root, self.pair_a, self.pair_b, self.pair_thresh,
                   self.pair_tid, self._tab_q, self._tab_lo, self._tab_hi, self._tab_n,
                   self._tab_off, self._tab_free, self.scene_body, self.scene_part,
                   self._part_pair_thresh, self.part_kind, self.part_params,
                   self.part_rounding, self.part_slot, self._part_R, self._part_t,
                   self._part_R9, self._part_T3, self._bb_a, self._bb_b, MARGIN,
                   self._stack_size, hit)
        return hit

    # ---------------------------------------------------------------------------------------
    # exact check
    def _contact(self, a: int, b: int) -> Contact:
        kind = self._exact_kinds.get((min(a, b), max(a, b)), "self")
        return Contact(self._geom_names[a], self._geom_names[b], kind)

    def exact_in_collision(self, q: FloatArray) -> bool:
        """The exact mesh check of one configuration, every pair.

        The static pairs' answer was found when the checker was made (they are the same for
        every configuration of the group); the others are Pinocchio's ``computeCollisions``
        behind coal's broad phase (which only skips pairs whose bounding boxes are apart).
        The same answer as :meth:`exact_in_collision_all_pairs`.

        Near the last configuration found free, only the pairs the change moves relative to
        each other are checked: a pair no changed joint lies between (neither geometry moved,
        or both on the same side of every changed joint, carried together) is where it was
        relative to itself, as the static pairs are, and was free. That is fixate's case:
        the head turns while an arm waves, and the pairs within the hand (TIAGo's Hey5
        phalanges, micrometres apart, most of a whole-body check) are not checked again at
        every step. The answer is the one every pair's check gives; the greet and vacuum
        demos on TIAGo give the same runs with it as without.
        """
        if self._static_collision:
            return True
        qf = self.full(np.asarray(q, dtype=float))
        manager = self._broadphase
        if self._free_q is not None:
            changed = qf != self._free_q
            any_changed = bool(changed.any())
            if not any_changed and not self._any_moved:
                return False
            first, second = self._bp_pairs[:, 0], self._bp_pairs[:, 1]
            affected = np.zeros(len(first), dtype=bool)
            if self._any_moved:  # a pair with a geometry move_objects moved is checked again
                affected |= self._moved_geoms[first] | self._moved_geoms[second]
            if any_changed:
                moves = self._geometries_moved_by()[changed]  # (changed entries, geometries)
                # a pair moves when a changed entry moves one of its geometries, not the other
                affected |= (moves[:, first] != moves[:, second]).any(0)
            if not affected.all():
                manager = self._partial_manager(affected) or manager
        hit = bool(pin.computeCollisions(self.model, self._bp_model_data, manager, qf, True))
        if not hit:
            self._free_q = qf.copy()
            if self._any_moved:
                self._moved_geoms[:] = False
                self._any_moved = False
        return hit

    def _geometries_moved_by(self) -> BoolArray:
        """(nq, geometries) bool: which geometries of the exact check each configuration
        entry moves (those on the joints of the subtree of the entry's joint).
        """
        if self._moves_of_q is None:
            model = self.model
            geom_joint = np.array([int(g.parentJoint) for g in self._bp_geometry.geometryObjects],
                                  dtype=np.int64)
            moves = np.zeros((model.njoints, len(geom_joint)), dtype=bool)
            joint_of_q = np.zeros(model.nq, dtype=np.int64)
            for j in range(1, model.njoints):
                moves[j] = np.isin(geom_joint, np.array(list(model.subtrees[j]), dtype=np.int64))
                joint_of_q[model.idx_qs[j]: model.idx_qs[j] + model.nqs[j]] = j
            self._moves_of_q = moves[joint_of_q]
        return self._moves_of_q

    def _partial_manager(self, affected: BoolArray) -> Any | None:
        """A broad phase over the ``affected`` moving pairs (None the first time these are
        the affected ones, or past :data:`PARTIAL_MODELS`).
        """
        key = np.packbits(affected).tobytes()
        found = self._partial.get(key)
        if found is not None:
            return found[2]
        if key not in self._partial_seen or len(self._partial) >= PARTIAL_MODELS:
            self._partial_seen.add(key)
            return None
        gm = self._bp_geometry.copy()
        gm.removeAllCollisionPairs()
        for a, b in self._bp_pairs[affected]:
            gm.addCollisionPair(pin.CollisionPair(int(a), int(b)))
        gd = pin.GeometryData(gm)
        manager = pin.BroadPhaseManager_DynamicAABBTreeCollisionManager(self.model, gm, gd)
        self._partial[key] = (gm, gd, manager)  # the manager refers to the model and data
        return manager

    def moving_pairs(self) -> pin.GeometryModel:
        """The exact check's geometry model of the pairs the group's motion changes (every
        geometry, the scene's and the held objects' too, and only those pairs): what the
        exact check examines per configuration, and what a proof of an edge must cover
        (:mod:`~taskmatrix.skills.pinocchio.certify`). The other pairs are static: checked
        once (:attr:`static_contacts`). Shared: do not change it.
        """
        return self._bp_geometry

    @property
    def static_collision(self) -> bool:
        """Whether a static pair is in contact (then every configuration is in collision)."""
        return self._static_collision

    def exact_in_collision_batch(self, qs: FloatArray) -> BoolArray:
        """The exact mesh check of configurations (B, nq) or (B, k): (B,) bool."""
        q = self.full(np.atleast_2d(np.asarray(qs, dtype=float)))
        if self._static_collision:
            return np.ones(len(q), dtype=bool)
        return np.array([pin.computeCollisions(self.model, self._bp_model_data,
                                               self._broadphase, qi, True) for qi in q],
                        dtype=bool)

    def exact_in_collision_all_pairs(self, q: FloatArray, stop_at_first: bool = False) -> bool:
        """The exact check without broad phase: ``computeCollisions`` over every pair."""
        qf = self.full(np.asarray(q, dtype=float))
        return bool(pin.computeCollisions(self.model, self.data, self.exact_model,
                                          self.exact_data, qf, stop_at_first))

    def report(self, q: FloatArray) -> CollisionReport:
        """The exact check of ``q``: every pair in collision, by link or object name."""
        qf = self.full(np.asarray(q, dtype=float))
        pin.computeCollisions(self.model, self.data, self.exact_model, self.exact_data, qf,
                              False)
        contacts = []
        for k, res in enumerate(self.exact_data.collisionResults):
            if res.isCollision():
                p = self.exact_model.collisionPairs[k]
                contacts.append(self._contact(int(p.first), int(p.second)))
        return CollisionReport(bool(contacts), tuple(contacts))

    def clearance(self, q: FloatArray) -> ClearanceReport:
        """The smallest exact distance between the robot and itself, held objects or scene.

        Pairs are examined in increasing order of a lower bound (their bounding balls'
        distance); the search stops when the bound exceeds the best distance found.
        """
        qf = self.full(np.asarray(q, dtype=float))
        gm, gd = self.exact_model, self.exact_data
        pin.updateGeometryPlacements(self.model, self.data, gm, gd, qf)
        n_pairs = len(gm.collisionPairs)
        if n_pairs == 0:
            return ClearanceReport(float("inf"), "", "")
        centres = np.zeros((len(gm.geometryObjects), 3))
        radii = np.zeros(len(gm.geometryObjects))
        for i, go in enumerate(gm.geometryObjects):
            geom = go.geometry
            M = gd.oMg[i]
            geom.computeLocalAABB()
            centres[i] = M.act(np.asarray(geom.aabb_center))
            radii[i] = float(geom.aabb_radius)
        first = np.array([p.first for p in gm.collisionPairs])
        second = np.array([p.second for p in gm.collisionPairs])
        bound = (np.linalg.norm(centres[first] - centres[second], axis=1)
                 - radii[first] - radii[second])
        best, best_k, best_res = np.inf, -1, None
        for k in np.argsort(bound, kind="stable"):
            if bound[k] > best:
                break
            res = pin.computeDistance(gm, gd, int(k))
            if res.min_distance < best:
                best, best_k, best_res = float(res.min_distance), int(k), res
        assert best_res is not None
        p = gm.collisionPairs[best_k]
        a, b = int(p.first), int(p.second)
        return ClearanceReport(best, self._geom_names[a], self._geom_names[b],
                               np.array(best_res.getNearestPoint1()),
                               np.array(best_res.getNearestPoint2()))

    # ---------------------------------------------------------------------------------------
    def describe(self) -> dict[str, Any]:
        """Sizes of the check: bodies, leaf balls, pairs, parts (JSON-friendly)."""
        return {
            "group": self.group,
            "bodies": len(self.bodies),
            "moving_bodies": int(len(self._moving_bodies)),
            "leaf_spheres": self.n_leaves,
            "self_pairs": self.n_self_pairs,
            "scene_pairs": self.n_scene_pairs,
            "primitive_pairs": self.n_part_pairs,
            "scene_parts": len(self._fast_parts),
            "exact_pairs": len(self.exact_model.collisionPairs),
            "moving_exact_pairs": self.n_moving_exact_pairs,
            "static_contacts": [(c.first, c.second) for c in self.static_contacts],
        }
