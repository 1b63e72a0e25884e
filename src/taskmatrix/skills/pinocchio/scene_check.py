"""The scene check: at the start, nothing overlaps, nothing floats, nothing is out of bounds.

:func:`layout_problems` looks at a loaded :class:`~taskmatrix.world.scene.Scene` as it stands
at time 0 and returns one :class:`~taskmatrix.errors.SceneError` for each thing misplaced,
naming the file, the line of its ``pose`` and the field; :func:`check_layout` raises them
together as a :class:`~taskmatrix.errors.SceneLayoutError`; :func:`load_checked_scene` reads a
scene file and checks it (``World.load``, the trial runner and ``taskmatrix check`` call it).
The rules (``docs/scenes.md``, "What the check refuses", says the same):

- **Overlaps.** No two fixtures or objects may overlap by more than
  :data:`OVERLAP_TOLERANCE` (1 mm), unless one of them names the other in ``overlaps`` (on
  purpose: a ball embedded in a block). The parts of one object may overlap each other. The
  depth of an overlap is the penetration depth, the least translation that puts the two
  apart, over every pair of their parts, with coal's exact geometry for boxes, cylinders,
  spheres and capsules (GJK and EPA). A mesh is its triangles, as in the collision skill: a
  part wholly inside a closed mesh touches none of them and is not seen, and the depth of an
  overlap with a mesh is the least of the six translations along the world axes that put
  the two apart. A movable object may not sink into the floor (``floor_height``) by more
  than the tolerance either; fixtures may (a post set into the ground).
- **Floating.** Every movable object (``fixed: false``) must rest on something: the floor,
  or a fixture or another object *beneath* it, within :data:`SUPPORT_GAP` (1 cm). Beneath
  means: lowered straight down by at most that much, the object comes to touch it where the
  surface of the one below faces upward (its normal within 60 degrees of up), as a table's
  top, a shelf's board, a ball's upper half; a wall beside it, or touching it side-on, holds
  nothing up. An object held up by another object is supported, whatever holds that one.
  Exempt: objects that say ``floating: true``, objects with a scripted ``motion`` (their
  script, not gravity, moves them), objects set into another on purpose (``overlaps``: held
  by it, either way round), objects already reported as overlapping something, and
  everything fixed (fixtures are fixed unless they say ``fixed: false``, so a picture on a
  wall or a cupboard on it need say nothing).
- **Bounds.** When the file gives ``bounds``, every movable object lies within them on x and
  y (give or take :data:`BOUNDS_TOLERANCE`), and so does each placement written in the file
  and each agent's start. Fixtures may stand on or beyond the edge: walls do. Without
  ``bounds`` the room is the objects' own extent, and nothing is checked against it.

Scripted objects and agents are checked where they start (an object's ``pose``, an agent's
``pose``); agents have no geometry in the scene (their model's is the robot layer's), so
they are checked against the bounds only.

The geometry is the collision skill's (the same coal shapes, meshes loaded by the same
call, :mod:`taskmatrix.skills.pinocchio.collision`), so a scene that passes is one whose
fixtures and objects the exact collision check also sees apart. That is why the check sits
here, beside the implementation on coal, and not in :mod:`taskmatrix.world`, which stays
free of it: ``load_scene`` reads and checks the fields, this checks the layout.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import coal
import numpy as np

from taskmatrix.errors import SceneError, SceneLayoutError
from taskmatrix.skills.pinocchio.collision import _coal_geometry
from taskmatrix.world.pose import FloatArray, Pose
from taskmatrix.world.scene import Location, Scene, SceneObject, load_scene
from taskmatrix.world.shapes import Mesh, Part, read_mesh_vertices

OVERLAP_TOLERANCE = 0.001
"""Metres: the deepest overlap (penetration) between two things that is not reported."""
SUPPORT_GAP = 0.01
"""Metres: how far above what holds it up a movable object may be."""
BOUNDS_TOLERANCE = 0.001
"""Metres: how far past the bounds a movable object may reach."""
UPWARD = 0.5
"""The least upward component of the normal of a surface that holds an object up (the
cosine of 60 degrees)."""

_CONTACT = 1e-4  # metres: two parts this close touch
_MAX_STEPS = 400  # of a descent
_BISECTIONS = 14  # of a separating translation


@dataclass(frozen=True, eq=False)
class _Piece:
    """One part of a fixture or object, placed in the world."""

    owner: SceneObject
    part: Part
    geometry: Any  # a coal collision geometry
    pose: Pose  # T_world_part
    low: FloatArray  # (3,) exact world bounding box (a mesh's, of its vertices)
    high: FloatArray
    mesh: bool

    def transform(self, dz: float = 0.0) -> coal.Transform3s:
        """The coal transform of the part, raised by ``dz`` metres (lowered if negative)."""
        return coal.Transform3s(np.array(self.pose.rotation),
                                self.pose.translation + np.array([0.0, 0.0, dz]))

    def label(self) -> str:
        """``object 'cup'``, or ``fixture 'table' (part 'top')`` for a compound."""
        name = f"{self.owner.kind} '{self.owner.name}'"
        return name + (f" (part '{self.part.name}')" if len(self.owner.parts) > 1 else "")


def load_checked_scene(path: str | Path) -> Scene:
    """Read the scene file at ``path`` and check it (:func:`load_scene`, then the layout).

    Raises:
        SceneError: a field is wrong (:func:`~taskmatrix.world.scene.load_scene`'s errors), or,
            as a :class:`~taskmatrix.errors.SceneLayoutError`, things overlap, float or stand
            outside the bounds.
    """
    scene = load_scene(path)
    check_layout(scene)
    return scene


def check_layout(scene: Scene) -> None:
    """Raise a :class:`~taskmatrix.errors.SceneLayoutError` listing every problem of
    :func:`layout_problems`, if there is any.
    """
    problems = layout_problems(scene)
    if problems:
        raise SceneLayoutError(problems)


def layout_problems(scene: Scene) -> list[SceneError]:
    """Every overlap, floating object and thing out of bounds of ``scene`` at time 0, one
    error each (see the module's docstring for the rules), in the order of the file.
    """
    pieces = _pieces(scene)
    found: list[tuple[int, SceneError]] = []

    def report(obj_location: Location | None, message: str) -> None:
        line = obj_location.line if obj_location is not None else None
        field = obj_location.field if obj_location is not None else None
        found.append((line if line is not None else 1 << 30,
                      SceneError(message, file=scene.source, line=line, field=field)))

    overlapping = _overlaps(scene, pieces, report)
    set_into = {name for obj in scene.objects.values() if obj.overlaps
                for name in (obj.name, *obj.overlaps)}
    for obj in scene.objects.values():
        if obj.fixed:
            continue
        _check_floor(scene, obj, pieces[obj.name], report)
        # exempt: meant to float, moved by its script, held by what it is set into, or
        # already reported as overlapping (its support is moot until that is mended)
        if not (obj.floating or obj.motion is not None or obj.name in set_into
                or obj.name in overlapping):
            _check_support(scene, obj, pieces, report)
    if scene.bounds_given:
        _check_bounds(scene, pieces, report)
    found.sort(key=lambda item: item[0])
    return [error for _, error in found]


# -- geometry -------------------------------------------------------------------------------


def _pieces(scene: Scene) -> dict[str, list[_Piece]]:
    geometries: dict[tuple[Any, ...], Any] = {}
    out: dict[str, list[_Piece]] = {}
    for obj in scene.objects.values():
        out[obj.name] = []
        for part in obj.parts:
            shape = part.shape
            key = ((shape.path, tuple(shape.scale)) if isinstance(shape, Mesh)
                   else (id(shape),))
            if key not in geometries:
                geometries[key] = _coal_geometry(shape)
            pose = obj.pose @ part.T_object_part
            if isinstance(shape, Mesh):
                vertices = pose.apply(read_mesh_vertices(shape.path) * shape.scale)
                low, high = vertices.min(axis=0), vertices.max(axis=0)
            else:
                low, high = shape.world_aabb(pose)
            out[obj.name].append(_Piece(obj, part, geometries[key], pose, low, high,
                                        isinstance(shape, Mesh)))
    return out


def _distance(a: _Piece, b: _Piece, dz: float = 0.0) -> tuple[float, FloatArray]:
    """Signed distance in metres between two pieces (``a`` raised by ``dz``), negative when
    they overlap (only its sign is meaningful for a mesh), and the unit vector from ``b``'s
    nearest point to ``a``'s (zero when they touch).
    """
    request = coal.DistanceRequest()
    result = coal.DistanceResult()
    d = float(coal.distance(a.geometry, a.transform(dz), b.geometry, b.transform(),
                            request, result))
    gap = np.asarray(result.getNearestPoint1()) - np.asarray(result.getNearestPoint2())
    norm = float(np.linalg.norm(gap))
    return d, (gap / norm if d > 0 and norm > 1e-12 else np.zeros(3))


def _collide(a: _Piece, b: _Piece, offset: FloatArray) -> bool:
    """Whether ``a``, moved by ``offset`` (3,) metres, and ``b`` intersect."""
    moved = coal.Transform3s(np.array(a.pose.rotation), a.pose.translation + offset)
    return bool(coal.collide(a.geometry, moved, b.geometry, b.transform(),
                             coal.CollisionRequest(), coal.CollisionResult()))


def _overlap_depth(a: _Piece, b: _Piece) -> float:
    """How deep ``a`` and ``b`` overlap, metres (0 when apart or touching).

    Primitives: the exact penetration depth. With a mesh (its triangles): the least of the six
    translations along the world axes that put the two apart, each found by bisection up to
    the overlap of their bounding boxes on that axis (which always does).
    """
    if not (a.mesh or b.mesh):
        return max(0.0, -_distance(a, b)[0])
    if not _collide(a, b, np.zeros(3)):
        return 0.0
    best = float("inf")
    for axis, sign in itertools.product(range(3), (1.0, -1.0)):
        reach = (b.high[axis] - a.low[axis]) if sign > 0 else (a.high[axis] - b.low[axis])
        low, high = 0.0, float(reach) + 1e-6
        for _ in range(_BISECTIONS):
            middle = (low + high) / 2
            offset = np.zeros(3)
            offset[axis] = sign * middle
            if _collide(a, b, offset):
                low = middle
            else:
                high = middle
        best = min(best, high)
    return best


def _boxes_meet(a: _Piece, b: _Piece, margin: float) -> bool:
    """Whether the bounding boxes of two pieces overlap by more than ``margin`` on every
    axis (the depth of an overlap is never more than the least of those).
    """
    return bool(np.all(np.minimum(a.high, b.high) - np.maximum(a.low, b.low) > margin))


def _drop(a: _Piece, b: _Piece, limit: float) -> float | None:
    """How far ``a`` can be lowered before it rests on ``b``, metres (0 when it does now),
    or None when it does not come to rest on ``b`` within ``limit``.

    Rests on: touches ``b`` where ``b``'s surface faces up (the direction from ``b`` to
    ``a`` at the touch within 60 degrees of up). A piece already touching or overlapping
    ``b`` is first raised until it is clear (at most its own height and 2 mm more; one that
    cannot be raised clear is beside ``b`` or through it, not on it), then lowered again.
    The descent is conservative advancement: each step lowers ``a`` by its distance to ``b``
    (less half the touching distance), which never passes through ``b``.
    """
    raised = 0.0
    d, direction = _distance(a, b)
    most = float(a.high[2] - a.low[2]) + 0.002
    while d <= _CONTACT:
        if raised >= most:
            return None
        raised = min(most, max(2.0 * raised, 0.001))
        d, direction = _distance(a, b, raised)
    s = -raised  # how far a has been lowered from where it stands
    for _ in range(_MAX_STEPS):
        if d <= _CONTACT:
            if direction[2] >= UPWARD:
                return max(s + max(d, 0.0), 0.0)
            s += 0.001  # side by side: slide on down (a mesh's hollow may hold it lower)
        else:
            s += d - _CONTACT / 2
        if s > limit:
            return None
        d, new_direction = _distance(a, b, -s)
        if d > 0:
            direction = new_direction
    return None


# -- the rules ------------------------------------------------------------------------------


def _overlaps(scene: Scene, pieces: dict[str, list[_Piece]],
              report: Callable[[Location | None, str], None]) -> set[str]:
    """Report every pair of things that overlap; return the names of those that do."""
    names = list(scene.objects)
    overlapping: set[str] = set()
    for i, j in itertools.combinations(range(len(names)), 2):
        first, second = scene.objects[names[i]], scene.objects[names[j]]
        if second.name in first.overlaps or first.name in second.overlaps:
            continue
        worst: tuple[float, _Piece, _Piece] | None = None
        for a in pieces[first.name]:
            for b in pieces[second.name]:
                if _boxes_meet(a, b, OVERLAP_TOLERANCE):
                    depth = _overlap_depth(a, b)
                    if worst is None or depth > worst[0]:
                        worst = (depth, a, b)
        if worst is None or worst[0] <= OVERLAP_TOLERANCE:
            continue
        depth, a, b = worst
        # name first what is likelier misplaced: a movable thing before a fixed one, else
        # the later in the file (put into the earlier)
        if first.fixed or not second.fixed:
            a, b = b, a
        overlapping |= {first.name, second.name}
        report(a.owner.location, f"{a.label()} overlaps {b.label()} by {_mm(depth)}")
    return overlapping


def _check_floor(scene: Scene, obj: SceneObject, own: list[_Piece],
                 report: Callable[[Location | None, str], None]) -> None:
    lowest = min(float(p.low[2]) for p in own)
    sunk = scene.floor_height - lowest
    if sunk > OVERLAP_TOLERANCE:
        report(obj.location, f"{obj.kind} '{obj.name}' sinks {_mm(sunk)} into the floor "
                             f"(floor_height {scene.floor_height:g} m)")


def _check_support(scene: Scene, obj: SceneObject, pieces: dict[str, list[_Piece]],
                   report: Callable[[Location | None, str], None]) -> None:
    own = pieces[obj.name]
    above_floor = min(float(p.low[2]) for p in own) - scene.floor_height
    if above_floor <= SUPPORT_GAP:
        return
    if _nearest_beneath(obj, own, pieces, SUPPORT_GAP) is not None:
        return
    nearest = _nearest_beneath(obj, own, pieces, above_floor)
    if nearest is not None and nearest[0] < above_floor:
        gap, below = nearest
        where = f"{_mm(gap)} above {below.label()}"
    else:
        where = f"{_mm(above_floor)} above the floor, with nothing beneath it"
    report(obj.location, f"{obj.kind} '{obj.name}' floats {where}: a movable object must rest "
                         f"on something (within {_mm(SUPPORT_GAP)}); lower it, or say "
                         "'floating: true'")


def _nearest_beneath(obj: SceneObject, own: list[_Piece], pieces: dict[str, list[_Piece]],
                     limit: float) -> tuple[float, _Piece] | None:
    """The least drop (metres) within ``limit`` onto a piece of something else, and that
    piece; None when ``obj`` comes to rest on nothing within ``limit``.
    """
    best: tuple[float, _Piece] | None = None
    for other, theirs in pieces.items():
        if other == obj.name:
            continue
        for a in own:
            for b in theirs:
                apart_xy = np.maximum(a.low[:2], b.low[:2]) - np.minimum(a.high[:2], b.high[:2])
                if np.any(apart_xy > _CONTACT) or b.high[2] < a.low[2] - limit - _CONTACT:
                    continue
                if b.low[2] >= a.high[2]:
                    continue
                gap = _drop(a, b, limit if best is None else min(limit, best[0]))
                if gap is not None and (best is None or gap < best[0]):
                    best = (gap, b)
                    if gap == 0.0:
                        return best
    return best


def _check_bounds(scene: Scene, pieces: dict[str, list[_Piece]],
                  report: Callable[[Location | None, str], None]) -> None:
    bounds = scene.bounds
    room = (f"x {bounds.min[0]:g} to {bounds.max[0]:g} m, "
            f"y {bounds.min[1]:g} to {bounds.max[1]:g} m")

    def beyond(low: FloatArray, high: FloatArray) -> float:
        return float(np.max(np.concatenate([bounds.min - low[:2], high[:2] - bounds.max,
                                            [0.0]])))

    for obj in scene.objects.values():
        if obj.fixed:
            continue
        low = np.min([p.low for p in pieces[obj.name]], axis=0)
        high = np.max([p.high for p in pieces[obj.name]], axis=0)
        out = beyond(low, high)
        if out > BOUNDS_TOLERANCE:
            report(obj.location, f"{obj.kind} '{obj.name}' reaches {_mm(out)} outside the "
                                 f"scene's bounds ({room})")
    starts: list[tuple[str, Location | None, FloatArray]] = [
        (f"agent '{agent.name}' starts", agent.location, agent.pose.translation)
        for agent in scene.agents.values()]
    starts += [(f"placement '{robot}' is", location, scene.placements[robot].translation)
               for robot, location in scene.placement_locations.items()]
    for what, location, point in starts:
        out = beyond(point, point)
        if out > BOUNDS_TOLERANCE:
            report(location, f"{what} {_mm(out)} outside the scene's bounds ({room}), at "
                             f"x {point[0]:g}, y {point[1]:g}")


def _mm(metres: float) -> str:
    """A length for a message: ``12.0 mm`` under a metre, else ``1.25 m``."""
    return f"{1000 * metres:.1f} mm" if metres < 1.0 else f"{metres:.2f} m"
