"""Grasp configuration and finger closing on Pinocchio + coal: the default grasp skill.

The paper's grasp (§IV-C 3) moves "each segment of each finger ... independently in
simulation until contact is made". This module does that, and uses the same simulation to
find where an object must sit in a hand before it chooses hand poses in the world.

**The hand, from its files alone** (:meth:`PinocchioGrasping.hand_axes`). The profile gives the
arm, the grasp frame, the approach axis ``a`` and the finger joints with their open and closed
values. The rest is measured by forward kinematics of the robot's own collision model:

- the *finger geometry*: every collision geometry a finger joint moves; the *palm*: the other
  geometries carried by the grasp frame's joint or the joints below it. A palm geometry whose
  bounding box holds most fingertips of the open hand is a safety envelope (TIAGo's
  ``hand_safety_box``), not a palm, and is left out of the hand's own checks;
- the *wrap axis* ``e``: the principal direction of the revolute finger joints' axes, made
  perpendicular to ``a`` (a cylinder lies along it, the fingers curl about it); for a hand of
  prismatic fingers only, the closing axis is their direction of motion instead. The *closing
  axis* is ``c = e x a``, the direction the fingers close across;
- the *opening*: the largest distance, in the open hand, between the centres of two fingertip
  links (the last segments of their fingers) that come nearer each other as the hand closes.
  A part wider than that across ``c`` is not grasped by the hand;
- the *followers*: a revolute finger joint whose closing turns its segment back against the
  closing of the finger joint before it on its finger (parallel axes, opposite senses) keeps
  that segment's orientation as the finger closes: the fingertip of a parallel linkage (PR2's
  and TALOS's grippers, whose URDFs make it a mimic of the finger's joint). It is not a joint
  of its own: it moves with the joint before it, by the same fraction of its range.

**Where a part sits in the hand** (:meth:`PinocchioGrasping.placements`). For a part's shape
and size, positions of the part in the open hand are tried on a grid of
:attr:`~PinocchioGrasping.placement_step` over the plane of ``a`` and ``c`` through the
fingers' centre along ``e``: a sphere (family ``centre``); a cylinder or capsule lying along
``e`` (``across``) and, when it is no longer than :data:`STANDING_RATIO` times its diameter (a
cup), standing along ``a`` too, to be taken from its end (``along``); a box with one axis
along ``a`` and, along ``c``, one no wider than the third (``box:<axis along a>/<axis along
c>``). A part no longer along ``e`` than one and a half times the hand's half-width is also
searched with its centre off the fingers' centre along ``e``, every :data:`SHIFT_STEP` up to
the half-width (family ``<family>@e+<cm>cm``): such a hand stands out past the part's upper
end, and takes a short part off a table without its lower fingers touching the table. A
position where the palm or an open finger penetrates the part, or whose part lies outside the
region the fingers sweep, is skipped (the part may stand out past the fingertips along ``a``
by up to half its length: a cup taken by its rim); at the others the fingers are closed on
the part (the closing below) and the position kept if the closing holds it. Kept positions
rank by their *robustness* (the fraction of their eight grid neighbours
where the closing holds the part too: margin for the inverse kinematics' millimetres), then
by nearness to the grasp frame's origin (whole grid steps from it to the part: the profile's
grasp frame is where it means a held object to be), then the links in contact, then the
opposition; up to
:attr:`~PinocchioGrasping.placements_per_family` of them, none next to another, are returned,
and the held position farthest out along ``a`` (nearest the fingertips: the one that keeps the
fingers highest over a table under a part taken from above) when it is not among them.
The search runs once per hand and shape size, and is cached (shared by the grasp skills of
one robot in a process).

**A part resting on a surface** (:meth:`PinocchioGrasping.rest_placements`): a cylinder or
capsule lying on its side (a tool's handle, a bottle lying down), a box lying on a face (a
phone, a book), or either against a wall. Such a part is taken *toward* the surface, the
surface beyond it: the search puts a slab (:data:`SUPPORT_SIZE`) tangent to the part's far
side along the direction ``d`` the hand comes in along, and keeps the positions where the open
hand (its safety envelope too) clears the slab and the part, where the part, moved out of the
hand along ``d`` (the hand's way in), does not touch the open hand, and where the fingers,
closed with the slab there, hold the part. ``d`` is the approach axis ``a`` (fingers first),
or ``c`` palm first for a hand whose palm faces along it (its centre :data:`PALM_OFFSET` or
more from that of the fingers' sweep along ``c``: Romeo's, G1's and TIAGo's hands, not TALOS's
gripper). A cylinder lies along ``e`` (family ``across|rest<d>``); a box has the axis it rests
on along ``d``, coming along ``a`` its thinner other axis across ``c``, palm first either
other axis along ``a`` (``box:<axis along a>/<axis along c>|rest<d>``). The grid is
:attr:`~PinocchioGrasping.placement_step` across ``d`` and half of it along ``d``, from where
the slab just clears the open hand to where the fingers' sweep ends. A hand with no placement
so is searched again shaped to each of :data:`PRESHAPES` of its closing (the fingers put
there before it comes in: G1's open thumb stands out across its palm), and a placement
records the fraction (``preshape``) and ``d`` (``approach``). Where no placement is found,
:meth:`~PinocchioGrasping.rest_note` says why: too wide for the hand's opening (both widths),
too thin to pinch (most closings met the surface before the part), or no position held it.

**Grasp candidates in the world** (:meth:`PinocchioGrasping.candidates`). Each placement is put
on the part in the world through the part's symmetries: for a sphere, hand orientations over
the half-sphere of approach directions facing away from the arm's shoulder (27 directions, the
horizontal one and straight down among them; four rolls about each); for a cylinder or capsule,
approaches perpendicular to its axis every 30 degrees, either way along the axis, at a few
points along a part much longer than the hand (a task frame of the object on the part's axis
first, then the point nearest a comfortable one before the shoulder, then others 0.1 m apart);
for a box, its four proper symmetries. Approaches from behind the part (as seen from the
shoulder; an approach from above is kept whatever the shoulder's height) or steeply from below
are dropped. The pre-grasp pose is the grasp pose backed off
along the approach by :attr:`~PinocchioGrasping.pregrasp_distance`. Poses are tried in order of
a cheap prior cost (approach away from the shoulder, the part at about half an arm's length,
the hand little turned from its current orientation, a robust placement, the hand's best
placement before its others). A pose whose open hand alone would touch another body of the
scene, or whose palm would penetrate the object, or whose pre-grasp hand would touch anything,
is rejected at once. The others go to inverse kinematics (arm and torso, optionally the base;
fingers open; a few restarts: :attr:`~PinocchioGrasping.ik_restarts`), and are valid when it
reaches the pose, no link of the robot but a finger penetrates the object (coal, exact meshes),
the robot is free of collision with itself and the scene with the object left out (the
collision skill: fast check, then exact), and the fingers closed there (the closing below, on
the object and the bodies near it) hold the object. The search stops at ``limit`` valid
candidates, at :attr:`~PinocchioGrasping.enough` tried with one valid, or at
:attr:`~PinocchioGrasping.max_evaluations` tried. Valid candidates from which the hand can also
rise straight up by :attr:`~PinocchioGrasping.lift_check` (:data:`LIFT_CHECK`, 15 cm; inverse
kinematics from the candidate's configuration, the hand's orientation kept, free about the
vertical: ``liftable``) come first, for a grasp is mostly followed by a lift: a grasp tilted
down at the edge of the arm's reach can hold the object and leave no reach to lift it
(the Panda's). Within each of the two, candidates are ranked by ``score =
robustness - distance / 0.02 m + min(clearance, 0.05 m) / 0.05 m - 0.1 * |q - state.q|``: the
placement's robustness and distance from the grasp frame's origin to the part, the robot's
clearance to the scene's bodies near the object, and how far it moves.

When none of those is valid, the parts that rest on something (within :data:`REST_GAP` of
another body: the direction to it, snapped to a cylinder's cross-section or a box's axis) are
tried by the families of a part resting on a surface: each placement turned about the part
so that the hand comes toward the surface, both ways round (a cylinder's two ends), at the
points along a long part as above, its fingers shaped as the placement says (the
candidate's ``q`` has them so; the reach shapes the hand at the pre-grasp). The upright
families' candidates, where there are any, are thus those they always were. An invalid
candidate's reason starts with its cause (:data:`~taskmatrix.skills.grasp_types.NO_FREE_APPROACH`
naming what the hand or the robot touches, :data:`~taskmatrix.skills.grasp_types.OUT_OF_REACH`,
:data:`~taskmatrix.skills.grasp_types.NOT_HELD`); when no candidate is valid and a hand had no
placement for a resting part, :class:`~taskmatrix.skills.grasp_types.NoGraspError` says why
(the surface, the part, the hands and :meth:`~PinocchioGrasping.rest_note`), then what stood
in the way of the poses tried.

**Closing** (:meth:`PinocchioGrasping.close`). Every finger joint moves from its current value
toward its closed value in steps of ``step`` (radians or metres), all of them in turn, each
independently (a follower with the joint it follows, as one joint): a joint stops when any
geometry it moves (its link and the links distal to it) would touch the object or another
body of the scene near the hand (its last step is bisected to within ``step / 32``); the
joints distal to it go on until they touch too or reach their closed values. (Closed on its
own, a parallel linkage's fingertip would turn its pad outward, off what the finger touched:
PR2's gripper held no ball 7 cm across that way, though its fingertips open 12.6 cm apart.)
A joint that reaches its closed value touching the palm, in a pair the robot's SRDF checks
and apart in the open hand (a finger that missed the object, curled into the palm), is put
back to where it last clears it. A joint that touches at the start
does not move (``blocked``). When the closing so ended
does not hold the object (below), it goes on: a joint that stopped at a contact its distal
joints then took away (a fingertip that touched first and curled on, off
the part) closes on, as an underactuated finger does, up to :data:`RESUMPTIONS` times, and
the end of that is the closing's (a closing that held is left as it was). The upright
families' search in the hand, and the world's check of their candidates, close without it,
as they always did; the resting families' and :meth:`~PinocchioGrasping.close` with it. The
links in contact at the end are those within :data:`CONTACT_TOLERANCE` of a body, palm links
included.
Hand geometry is taken as the convex hull of each collision mesh: fast, and a little
conservative (a finger stops a fraction of a millimetre early at a concave spot). A step's
check asks coal only about the bodies near what the joint moves: those the ball about the
joint's origin that holds its geometries at any values of the joints below
(:attr:`_HandModel.moved_reach`) may meet, then those each geometry's bounding ball (about
the centre of its bounding box) may meet (compiled: :func:`.fast_kernels.near_bodies`).
While that ball, about a joint that has not moved since (nor any joint above it), clears
every body, neither it nor a joint below it can touch one: their steps are taken without
forward kinematics (:data:`SKIP_HELD_STEPS`). The closings are the same, to the bit, as with
every step checked; the searches take 1.5-2.3 times less processor time on the many-jointed
hands (G1, Romeo, TIAGo; 1.5-1.9 on shapes written after the change), 1.2 on Alex's (whose
closings are mostly coal queries near contact), 1.0-1.4 on two-finger grippers
(``taskmatrix bench closing``).

**Held** (``grasped``): at least two of the hand's links touch the object, and two of the
contacts are on opposing sides of it: the angle between their directions from the held part's
centre (for a cylinder or capsule, from its axis, perpendicular to it) exceeds
:attr:`~PinocchioGrasping.opposition_angle`, 100 degrees by default. A touch on one side only,
or fingers closing in the air, is not a grasp.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, NamedTuple

import coal
import numpy as np
import pinocchio as pin

from taskmatrix.errors import GraspError
from taskmatrix.robot.model import Hand, Robot
from taskmatrix.skills.grasp_types import (
    NO_FREE_APPROACH,
    NOT_HELD,
    OUT_OF_REACH,
    FingerClosure,
    FingerContact,
    GraspCandidate,
    HandPlacement,
    NoGraspError,
    why_no_grasp,
)
from taskmatrix.skills.pinocchio.collision import PinocchioCollision
from taskmatrix.skills.pinocchio.fast_kernels import (
    BALL_BODY,
    BOX_BODY,
    SEGMENT_BODY,
    near_bodies,
)
from taskmatrix.skills.pinocchio.kinematics import PinocchioKinematics
from taskmatrix.skills.pinocchio.timing import ToppraTiming
from taskmatrix.skills.types import PoseTarget, TimedTrajectory
from taskmatrix.world.pose import FloatArray, Pose, rotation_about_z
from taskmatrix.world.scene import SceneObject
from taskmatrix.world.shapes import (
    Box,
    Capsule,
    Cylinder,
    Part,
    Shape,
    Sphere,
    point_distance,
    shape_type,
)
from taskmatrix.world.state import WorldState

CONTACT_TOLERANCE = 1e-3
"""Metres: a link this close to a body touches it."""

CLEARANCE_CAP = 0.1
"""Metres: a candidate's clearance is measured up to this distance."""

BISECTIONS = 5
"""Halvings of the step at which a finger joint touched: to within ``step / 32``."""

RESUMPTIONS = 3
"""Times at most that the joints whose contact the distal joints took away close on."""

GRASPABLE_SHAPES = (Sphere, Cylinder, Capsule, Box)

_SHARED: dict[int, tuple[Robot, dict[Any, Any], dict[Any, Any], dict[Any, Any]]] = {}
"""Per robot (by identity, kept alive here): the placement searches' caches."""

STANDING_RATIO = 2.0
"""A cylinder or capsule no longer than this many times its diameter (a cup, a can) may also
stand along the approach, taken from its end (family ``along``)."""

SHIFT_STEP = 0.02
"""Metres between the offsets along ``e`` at which a short part is placed in the hand."""

REST_GAP = 0.003
"""Metres: a part this close to another body rests on it (or against it) there."""

PALM_OFFSET = 0.01
"""Metres: a palm whose centre lies this far or more from the fingers' (along the closing
axis) faces that way: the hand may come palm first to take a part off a surface."""

PRESHAPES = (0.0, 0.25)
"""Fractions of the closing a hand is shaped to before it comes in to take a part off a
surface, tried in turn for each family until one gives placements: a hand opened no wider
than the part needs keeps its fingers clear of the surface (G1's thumb, open, stands out
across its palm)."""

LIFT_CHECK = 0.15
"""Metres: a valid candidate is checked for a rise of the hand by this much after the grasp
(:attr:`~taskmatrix.skills.grasp_types.GraspCandidate.liftable`): a grasp is mostly followed
by a lift (``pick_up`` lifts by 15 cm), and a grasp pose at the edge of the arm's reach, or
tilted so that the wrist is near its limits, can hold the object and not lift it."""

LIFT_POSITION_TOLERANCE = 0.005
"""Metres: the lift check's position tolerance (a ``position`` target's default)."""

LIFT_ANGLE_TOLERANCE = 0.05
"""Radians: the lift check's orientation tolerance (``position``'s, keeping a held object's
orientation)."""

SKIP_HELD_STEPS = True
"""Whether the closing takes a finger joint's steps without forward kinematics while a ball
that holds what it moves clears every body (:meth:`PinocchioGrasping._run_joints`). The
closings are the same either way (``tests/test_grasping.py``); off, ``bench closing``
measures what it saves."""

SUPPORT_SIZE = (0.6, 0.6, 0.05)
"""Metres: the slab that stands for the surface a part rests on in the placement search."""


# -------------------------------------------------------------------------------------------
# coal helpers


def _transform(placement: pin.SE3 | Pose) -> coal.Transform3s:
    return coal.Transform3s(np.asarray(placement.rotation), np.asarray(placement.translation))


def _hull(points: FloatArray) -> Any:
    vector = coal.StdVec_Vec3s()
    for p in points:
        vector.append(np.asarray(p, dtype=float))
    return coal.Convex.convexHull(vector, False, None)


def _local_points(geometry: Any) -> FloatArray:
    """Points whose convex hull bounds a coal geometry, shape (N, 3), in its own frame."""
    if hasattr(geometry, "vertices"):
        return np.asarray(geometry.vertices(), dtype=float)
    if hasattr(geometry, "points"):
        return np.asarray(geometry.points(), dtype=float)
    geometry.computeLocalAABB()
    low, high = np.asarray(geometry.aabb_local.min_), np.asarray(geometry.aabb_local.max_)
    return np.array([[x, y, z] for x in (low[0], high[0]) for y in (low[1], high[1])
                     for z in (low[2], high[2])])


def _shape_geometry(shape: Shape) -> Any:
    """The coal geometry of a scene shape (every shape is centred on its frame)."""
    if isinstance(shape, Sphere):
        return coal.Sphere(shape.radius)
    if isinstance(shape, Box):
        return coal.Box(*(float(v) for v in shape.size))
    if isinstance(shape, Cylinder):
        return coal.Cylinder(shape.radius, shape.length)
    if isinstance(shape, Capsule):
        return coal.Capsule(shape.radius, shape.length)
    mesh = coal.MeshLoader().load(shape.path, np.asarray(shape.scale, dtype=float))
    return mesh


def _shape_radius(shape: Shape) -> float:
    """Metres: the radius of a sphere about the shape's frame origin that holds it."""
    if isinstance(shape, Sphere):
        return shape.radius
    if isinstance(shape, Box):
        return float(np.linalg.norm(shape.half_extents))
    if isinstance(shape, Cylinder):
        return math.hypot(shape.radius, shape.length / 2.0)
    if isinstance(shape, Capsule):
        return shape.radius + shape.length / 2.0
    return float(np.linalg.norm(shape.center) + np.linalg.norm(shape.half_extents))


def _shape_key(shape: Shape) -> tuple[Any, ...]:
    """A hashable key of a shape's type and size (tenths of millimetres)."""
    def mm(v: float) -> int:
        return int(round(v * 1e4))

    if isinstance(shape, Sphere):
        return ("sphere", mm(shape.radius))
    if isinstance(shape, Box):
        return ("box", *(mm(float(v)) for v in shape.size))
    if isinstance(shape, Cylinder | Capsule):
        return (type(shape).__name__.lower(), mm(shape.radius), mm(shape.length))
    return ("mesh", shape.path, *(mm(float(v)) for v in shape.scale))


@dataclass
class _Body:
    """One part of a scene object, placed in the world, as coal sees it."""

    object: str
    part: str
    geometry: Any
    transform: coal.Transform3s
    centre: FloatArray  # shape (3,): its frame's origin in the world
    radius: float  # metres: every point of it is this close to ``centre`` (or the segment)
    axis: FloatArray | None = None  # shape (3,): a cylinder's or capsule's axis, world
    half_length: float = 0.0  # metres: the segment ``centre +- half_length * axis``
    box: tuple[FloatArray, FloatArray] | None = None  # a box's rotation (3, 3), half size (3,)
    fixed: bool = False  # a part of a fixed object (a fixed base's mount may rest on it)
    _centre: tuple[float, ...] = field(init=False, repr=False)
    _axis: tuple[float, ...] | None = field(init=False, repr=False)
    _box: tuple[tuple[float, ...], ...] | None = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._centre = tuple(float(v) for v in self.centre)
        self._axis = None if self.axis is None else tuple(float(v) for v in self.axis)
        self._box = None if self.box is None else (
            *(tuple(float(v) for v in column) for column in np.asarray(self.box[0]).T),
            tuple(float(v) for v in self.box[1]))

    def sphere_gap(self, point: FloatArray, radius: float) -> float:
        """A lower bound of the distance from a ball to the body's bounding sphere (or
        capsule, about a cylinder's axis).
        """
        cx, cy, cz = self._centre
        dx, dy, dz = float(point[0]) - cx, float(point[1]) - cy, float(point[2]) - cz
        if self._axis is not None:
            ux, uy, uz = self._axis
            along = max(-self.half_length, min(self.half_length, dx * ux + dy * uy + dz * uz))
            dx, dy, dz = dx - along * ux, dy - along * uy, dz - along * uz
        return math.sqrt(dx * dx + dy * dy + dz * dz) - radius - self.radius

    def gap(self, point: FloatArray, radius: float) -> float:
        """A lower bound of the distance from a ball (``point``, ``radius``) to the body: to
        a box itself, to the others' bounding sphere or capsule.
        """
        if self._box is None:
            return self.sphere_gap(point, radius)
        cx, cy, cz = self._centre
        dx, dy, dz = float(point[0]) - cx, float(point[1]) - cy, float(point[2]) - cz
        out = 0.0
        for (ux, uy, uz), half in zip(self._box[:3], self._box[3], strict=True):
            excess = abs(dx * ux + dy * uy + dz * uz) - half
            if excess > 0.0:
                out += excess * excess
        return math.sqrt(out) - radius


class _BodySet(tuple[_Body, ...]):
    """The bodies a closing runs among, fixed for its length, with their rows for the
    compiled gap (:func:`.fast_kernels.near_bodies`): a closing asks, at every step, which
    bodies the ball about a finger joint may meet.
    """

    rows: FloatArray  # shape (N, 21)
    hits: np.ndarray  # shape (N,), int64: the kernel's answer

    def __new__(cls, bodies: Sequence[_Body]) -> _BodySet:
        self = super().__new__(cls, bodies)
        rows = np.zeros((len(self), 21))
        for row, body in zip(rows, self, strict=True):
            row[1:4] = body._centre
            row[4] = body.radius
            row[0] = BALL_BODY
            if body._box is not None:
                row[0] = BOX_BODY
                row[9:18] = [v for column in body._box[:3] for v in column]
                row[18:21] = body._box[3]
            elif body._axis is not None:
                row[0] = SEGMENT_BODY
                row[5:8] = body._axis
                row[8] = body.half_length
        self.rows = rows
        self.hits = np.zeros(len(self), dtype=np.int64)
        return self

    def near(self, point: FloatArray, radius: float) -> _BodySet:
        """The bodies a ball may meet: those whose :meth:`_Body.gap` is not positive."""
        n = near_bodies(point, radius, self.rows, self.hits)
        if n == len(self):
            return self
        kept = self.hits[:n].copy()
        out = tuple.__new__(_BodySet, [self[int(i)] for i in kept])
        out.rows = self.rows[kept]
        out.hits = np.zeros(n, dtype=np.int64)
        return out


def _make_body(name: str, part: str, shape: Shape, geometry: Any, T_world_part: Pose) -> _Body:
    """A body for a part of ``shape`` placed at ``T_world_part``."""
    centre = np.array(T_world_part.translation)
    if isinstance(shape, Cylinder | Capsule):
        return _Body(name, part, geometry, _transform(T_world_part), centre, shape.radius,
                     np.array(T_world_part.rotation[:, 2]), shape.length / 2.0)
    box = ((np.array(T_world_part.rotation), np.array(shape.half_extents))
           if isinstance(shape, Box) else None)
    return _Body(name, part, geometry, _transform(T_world_part), centre, _shape_radius(shape),
                 box=box)


# -------------------------------------------------------------------------------------------
# the hand


@dataclass
class _HandModel:
    """A hand measured from the robot's model (see the module's docstring)."""

    side: str
    hand: Hand
    joint_ids: list[int]  # Pinocchio joints of the fingers, profile order
    moved: list[list[int]]  # per finger joint: the geometry indices it moves
    finger_geometries: list[int]
    palm_geometries: list[int]
    envelopes: list[int]  # geometries around the fingers (a safety box): left out
    axes: FloatArray  # shape (3, 3): columns a, c, e in the grasp frame
    opening: float  # metres, along c
    centre_e: float  # metres: the fingers' centre along e, grasp frame
    extent_a: tuple[float, float]  # the hand's extent along a at open (grasp frame)
    extent_c: tuple[float, float]
    sweep_low: FloatArray  # shape (3,): finger sweep bounding box, grasp frame
    sweep_high: FloatArray
    half_width_e: float  # metres: half the fingers' extent along e
    reach: float  # metres: radius about the grasp frame that holds the hand at any closing
    finger_reach: float  # metres: the farthest a finger point comes from the grasp frame
    T_grasp_geometry: dict[int, pin.SE3]  # finger and palm geometries of the open hand
    arm_length: float  # metres: from the arm's first joint to the grasp frame, stretched
    moved_reach: list[float]  # per finger joint: metres from it that its geometries stay in
    swept_points: FloatArray  # shape (M, 3): the fingers' geometry over the closing, grasp
    palm_c: float  # metres: the mean of the palm's geometry along c, grasp frame
    followers: list[list[tuple[int, float]]] = field(default_factory=list)
    # per finger joint: the finger joints that move with it (a parallel linkage's
    # fingertip), each with its ratio (its change per unit change of this one); empty for a
    # joint that follows another or has none
    leader: list[int] = field(default_factory=list)  # per finger joint: the one it moves with
    carried: list[list[int]] = field(default_factory=list)
    # per finger joint: the finger joints whose origins move when it moves (with the joints
    # that follow it)
    holders: list[list[int]] = field(default_factory=list)
    # per finger joint: itself and the finger joints above it (each moves what it moves)
    self_pairs: list[list[tuple[int, int]]] = field(default_factory=list)
    # per finger joint: the robot's checked pairs (a geometry it moves, one of the palm's)
    # apart in the open hand: a finger that curls into the palm stops there


class PinocchioGrasping:
    """The grasp skill of one robot: placements, candidates, closing, opening.

    Args:
        robot: the robot.
        kinematics: its kinematics skill (for inverse kinematics).
        collision: its collision skill (``checker(state, group, ignore)``); by default the
            Pinocchio collision skill of ``robot``.

    Attributes:
        step: radians or metres, a finger joint's closing step.
        placement_step: metres, the grid step of the placement search.
        opposition_angle: radians, how far apart two contact directions must be for a grasp.
        pregrasp_distance: metres from the pre-grasp to the grasp pose, along the approach.
        max_evaluations: candidates given to inverse kinematics at most, per call.
        enough: candidates given to inverse kinematics, per call, after which one valid
            candidate is enough (the search goes on to :attr:`max_evaluations` while none is).
        placements_per_family: placements kept per family by the placement search.
        ik_restarts: random restarts of each candidate's inverse kinematics.
        lift_check: metres the hand of a valid candidate must also be able to rise by, to
            rank first (:data:`LIFT_CHECK`; 0 turns the check off).
    """

    def __init__(self, robot: Robot, kinematics: PinocchioKinematics,
                 collision: Any | None = None) -> None:
        self.robot = robot
        self.kinematics = kinematics
        self.collision = PinocchioCollision(robot) if collision is None else collision
        self.model: pin.Model = robot.model
        self.data: pin.Data = robot.model.createData()
        self.geometry_model: pin.GeometryModel = robot.collision_model
        self.step = 0.02
        self.placement_step = 0.01
        self.opposition_angle = math.radians(100.0)
        self.pregrasp_distance = 0.10
        self.max_evaluations = 48
        self.enough = 24
        self.placements_per_family = 3
        self.ik_restarts = 2
        self.lift_check = LIFT_CHECK
        self._hands: dict[str, _HandModel] = {}
        self._query_geometry: dict[int, Any] = {}  # robot geometry index -> coal geometry
        self._query_radius: dict[int, float] = {}  # about the geometry's frame origin
        self._query_ball: dict[int, tuple[FloatArray, float]] = {}  # a tighter one: centre
        # (its frame) and radius about it
        # the placement searches' results, shared by the grasp skills of one robot in a
        # process (they depend on the robot, the shape and the search's settings only)
        shared = _SHARED.setdefault(id(robot), (robot, {}, {}, {}))
        self._placements: dict[tuple[Any, ...], list[HandPlacement]] = shared[1]
        self._shape_geometries: dict[int, tuple[Shape, Any]] = {}
        self._checkers: list[tuple[Any, Any, Any]] = []  # (key, checker, scene kept alive)
        self._frames: tuple[list[int], list[pin.SE3]] | None = None
        self._rest_placements: dict[tuple[Any, ...], list[HandPlacement]] = shared[2]
        self._rest_notes: dict[tuple[Any, ...], tuple[str, float, int]] = shared[3]
        self._preshapes: dict[tuple[str, float], tuple[FloatArray, dict[int, pin.SE3],
                                                       FloatArray]] = {}

    # ---------------------------------------------------------------------------------------
    # the hand, measured
    def _hand_model(self, side: str) -> _HandModel:
        if side in self._hands:
            return self._hands[side]
        hand = self.robot.hand(side)
        if hand.fingers.size == 0:
            raise GraspError(no_fingers(self.robot.name, side))
        model, geometry_model = self.model, self.geometry_model
        objects = geometry_model.geometryObjects
        joint_ids = [int(model.getJointId(j)) for j in hand.fingers.joints]
        moved = []
        for j in joint_ids:
            subtree = {int(k) for k in model.subtrees[j]}
            moved.append([i for i, g in enumerate(objects) if int(g.parentJoint) in subtree])
        finger = sorted({i for m in moved for i in m})
        hand_joints = {int(k) for k in model.subtrees[hand.parent_joint]}
        palm = [i for i, g in enumerate(objects)
                if int(g.parentJoint) in hand_joints and i not in finger]
        tips = self._fingertips(joint_ids, moved)

        q_open = np.array(self.robot.q_rest)
        q_open[hand.fingers.q_indices] = hand.open
        pin.forwardKinematics(model, self.data, q_open)
        T_world_grasp = pin.updateFramePlacement(model, self.data, hand.grasp_frame_id)
        axes = self._measure_axes(hand, joint_ids, q_open, T_world_grasp)

        def points_in_grasp(q: FloatArray, indices: Iterable[int]) -> FloatArray:
            pin.forwardKinematics(model, self.data, q)
            T_grasp_world = pin.updateFramePlacement(model, self.data,
                                                     hand.grasp_frame_id).inverse()
            out = []
            for i in indices:
                g = objects[i]
                M = T_grasp_world * self.data.oMi[g.parentJoint] * g.placement
                pts = _local_points(self._geometry(i))
                out.append(pts @ np.asarray(M.rotation).T + np.asarray(M.translation))
            return np.vstack(out) if out else np.zeros((0, 3))

        sweep = []
        for s in np.linspace(0.0, 1.0, 6):
            q = np.array(q_open)
            q[hand.fingers.q_indices] = hand.open + s * (hand.closed - hand.open)
            sweep.append(points_in_grasp(q, finger))
        swept = np.vstack(sweep)
        along_c = swept @ axes[:, 1]
        open_fingers = sweep[0]
        open_all = np.vstack([open_fingers, points_in_grasp(q_open, palm)])
        along_e = open_fingers @ axes[:, 2]
        envelopes = self._envelopes(palm, tips, q_open)
        palm = [i for i in palm if i not in envelopes]
        opening = self._opening(hand, tips, q_open, points_in_grasp)
        if opening is None:
            opening = float(along_c.max() - along_c.min())
        model_hand = _HandModel(
            side=side, hand=hand, joint_ids=joint_ids, moved=moved,
            finger_geometries=finger, palm_geometries=palm, envelopes=envelopes,
            axes=axes,
            opening=opening,
            centre_e=float((along_e.max() + along_e.min()) / 2.0),
            extent_a=(float((open_all @ axes[:, 0]).min()), float((open_all @ axes[:, 0]).max())),
            extent_c=(float((open_all @ axes[:, 1]).min()), float((open_all @ axes[:, 1]).max())),
            sweep_low=swept.min(axis=0), sweep_high=swept.max(axis=0),
            half_width_e=float((along_e.max() - along_e.min()) / 2.0),
            reach=float(np.max(np.linalg.norm(np.vstack([swept, open_all]), axis=1))),
            finger_reach=float(np.max(np.linalg.norm(swept, axis=1))),
            T_grasp_geometry=self._open_placements(hand, finger + palm, q_open),
            arm_length=self._arm_length(hand),
            swept_points=swept,
            palm_c=float((points_in_grasp(q_open, palm) @ axes[:, 1]).mean()) if palm else 0.0,
            moved_reach=[self._moved_reach(j, m) for j, m in zip(joint_ids, moved, strict=True)],
        )
        model_hand.leader = self._leaders(hand, joint_ids, q_open)
        model_hand.followers = [
            [(f, float((hand.closed[f] - hand.open[f]) / (hand.closed[k] - hand.open[k])))
             for f in range(len(joint_ids)) if f != k and model_hand.leader[f] == k]
            for k in range(len(joint_ids))]
        model_hand.carried, model_hand.holders = self._carried(joint_ids, model_hand.followers)
        model_hand.self_pairs = self._self_pairs(moved, palm, q_open)
        self._hands[side] = model_hand
        return model_hand

    def _carried(self, joint_ids: list[int], followers: list[list[tuple[int, float]]]
                 ) -> tuple[list[list[int]], list[list[int]]]:
        """Per finger joint, the finger joints below it or below a joint that follows it on
        the kinematic tree (those whose origins it moves), and itself with the finger joints
        above it (those that move what it moves).
        """
        def above(m: int) -> set[int]:
            out, j = set(), int(self.model.parents[joint_ids[m]])
            while j > 0:
                out.add(j)
                j = int(self.model.parents[j])
            return out

        chains = [above(m) for m in range(len(joint_ids))]
        out = []
        for k in range(len(joint_ids)):
            moving = {joint_ids[k], *(joint_ids[f] for f, _ in followers[k])}
            out.append([m for m in range(len(joint_ids)) if moving & chains[m]])
        holders = [[m, *(a for a in range(len(joint_ids)) if joint_ids[a] in chains[m])]
                   for m in range(len(joint_ids))]
        return out, holders

    def _self_pairs(self, moved: list[list[int]], palm: list[int],
                    q_open: FloatArray) -> list[list[tuple[int, int]]]:
        """Per finger joint, the pairs of the robot's collision model (those its SRDF leaves
        checked) between a geometry the joint moves and one of the palm's, apart in the open
        hand (pairs touching there are not counted, as ever). Pairs of finger links are left
        out: the links of one finger mechanism (TALOS's gripper linkage) may pass through
        each other in their meshes as they close, which an SRDF that keeps them checked does
        not say.
        """
        checked = {(int(p.first), int(p.second)) for p in self.geometry_model.collisionPairs}
        checked |= {(b, a) for a, b in checked}
        request = coal.CollisionRequest()
        pin.forwardKinematics(self.model, self.data, q_open)
        parents, placements = self._geometry_frames()

        def touching(a: int, b: int) -> bool:
            ta = _transform(self.data.oMi[parents[a]] * placements[a])
            tb = _transform(self.data.oMi[parents[b]] * placements[b])
            return bool(coal.collide(self._geometry(a), ta, self._geometry(b), tb, request,
                                     coal.CollisionResult()))

        out = []
        for mine in moved:
            others = [b for b in palm if b not in mine]
            out.append([(a, b) for a in mine for b in others
                        if (a, b) in checked and not touching(a, b)])
        return out

    def _moved_reach(self, joint: int, geometries: list[int]) -> float:
        """Metres: a radius about joint ``joint``'s origin that holds the geometries it moves
        at any value of the joints between (the lengths along the chain: revolute joints);
        infinite when a prismatic joint is on the way.
        """
        model = self.model
        objects = self.geometry_model.geometryObjects
        out = 0.0
        for i in geometries:
            self._geometry(i)
            j = int(objects[i].parentJoint)
            length = float(np.linalg.norm(objects[i].placement.translation))
            length += self._query_radius[i]
            while j != joint:
                if "Prismatic" in model.joints[j].shortname() or j == 0:
                    return math.inf
                length += float(np.linalg.norm(model.jointPlacements[j].translation))
                j = int(model.parents[j])
            out = max(out, length)
        return out

    def _leaders(self, hand: Hand, joint_ids: list[int], q_open: FloatArray) -> list[int]:
        """Per finger joint, the finger joint it moves with (itself when it moves alone).

        A revolute finger joint whose closing turns its segment back against the closing of
        the finger joint before it on its finger (the nearest finger joint it hangs from:
        axes parallel, senses opposite, both with a range) keeps that segment's orientation
        as the finger closes: a parallel linkage's fingertip (PR2's, TALOS's), whose URDF
        joint is a mimic of the finger's, not a joint of its own. Closed alone it would turn
        the fingertip's pad outward, off what the finger touched; it moves with the joint
        before it (and with that one's leader), by the same fraction of its range.
        """
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q_open)
        span = np.asarray(hand.closed, dtype=float) - np.asarray(hand.open, dtype=float)
        turns: list[FloatArray | None] = []
        for k, j in enumerate(joint_ids):
            column = pin.getJointJacobian(model, data, j, pin.ReferenceFrame.WORLD)[
                :, model.joints[j].idx_v]
            w = np.asarray(column[3:], dtype=float) * math.copysign(1.0, float(span[k]))
            n = float(np.linalg.norm(w))
            turns.append(w / n if n > 1e-9 and abs(span[k]) > 1e-9 else None)
        leader = list(range(len(joint_ids)))
        for k, j in enumerate(joint_ids):  # profile order; a leader is resolved below
            support = [int(i) for i in model.supports[j]][:-1]  # root first, j itself last
            before = [joint_ids.index(i) for i in support if i in joint_ids]
            if not before:
                continue
            p = before[-1]
            own, prior = turns[k], turns[p]
            if own is not None and prior is not None and float(own @ prior) < -0.99:
                leader[k] = p  # parallel axes, opposite senses
        for k in range(len(leader)):  # a follower of a follower moves with the first
            while leader[leader[k]] != leader[k]:
                leader[k] = leader[leader[k]]
        return leader

    def _arm_length(self, hand: Hand) -> float:
        """Metres: the sum of the link lengths from the arm's first joint to the grasp frame."""
        model = self.model
        first = int(model.getJointId(hand.arm.joints[0]))
        support = [int(j) for j in model.supports[hand.parent_joint]]
        after = support[support.index(first) + 1:] if first in support else support[1:]
        length = sum(float(np.linalg.norm(model.jointPlacements[j].translation)) for j in after)
        return length + float(np.linalg.norm(model.frames[hand.grasp_frame_id].placement
                                             .translation))

    def _open_placements(self, hand: Hand, indices: list[int], q_open: FloatArray
                         ) -> dict[int, pin.SE3]:
        pin.forwardKinematics(self.model, self.data, q_open)
        T_grasp_world = pin.updateFramePlacement(self.model, self.data,
                                                 hand.grasp_frame_id).inverse()
        objects = self.geometry_model.geometryObjects
        return {i: T_grasp_world * self.data.oMi[objects[i].parentJoint] * objects[i].placement
                for i in indices}

    def _hand_blocked(self, hand: _HandModel, T_world_grasp: Pose, obstacles: list[_Body],
                      target: list[_Body], label: str, preshape: float = 0.0) -> str:
        """Why the open hand alone at ``T_world_grasp`` cannot be there ('' if it can).

        The hand must not touch an obstacle, and its palm must not penetrate the object;
        ``preshape``: the fraction of the closing its fingers are at (:data:`PRESHAPES`).
        """
        T = pin.SE3(np.asarray(T_world_grasp.rotation), np.asarray(T_world_grasp.translation))
        request = coal.CollisionRequest()
        palm = set(hand.palm_geometries)
        placements = (hand.T_grasp_geometry if not preshape
                      else self._preshape(hand, preshape)[1])
        for i, T_grasp_geometry in placements.items():
            M = T * T_grasp_geometry
            origin = np.asarray(M.translation)
            geometry = self._geometry(i)
            radius = self._query_radius[i]
            tf = None
            for body in obstacles + (target if i in palm else []):
                if body.gap(origin, radius) > 0.0:
                    continue
                if tf is None:
                    tf = _transform(M)
                if coal.collide(geometry, tf, body.geometry, body.transform, request,
                                coal.CollisionResult()):
                    return (f"{NO_FREE_APPROACH}: the open hand at the {label} pose touches "
                            f"'{body.object}' (link '{self.robot.geometry_links[i]}')")
        return ""

    def _preshape(self, hand: _HandModel, fraction: float
                  ) -> tuple[FloatArray, dict[int, pin.SE3], FloatArray]:
        """The hand shaped to ``fraction`` of its closing: the finger values (k,), the
        placements of its finger and palm geometries in the grasp frame, and the points of
        those and of its envelopes (N, 3), grasp frame.
        """
        key = (hand.side, fraction)
        if key not in self._preshapes:
            fingers = hand.hand.fingers.q_indices
            q = np.array(self.robot.q_rest)
            q[fingers] = hand.hand.open + fraction * (hand.hand.closed - hand.hand.open)
            indices = hand.finger_geometries + hand.palm_geometries
            placements = self._open_placements(hand.hand, indices + hand.envelopes, q)
            points = np.vstack([
                _local_points(self._geometry(i)) @ np.asarray(M.rotation).T
                + np.asarray(M.translation) for i, M in placements.items()])
            self._preshapes[key] = (q[fingers].copy(), {i: placements[i] for i in indices},
                                    points)
        return self._preshapes[key]

    def _fingertips(self, joint_ids: list[int], moved: list[list[int]]) -> list[list[int]]:
        """The geometries of each finger's last segment (a finger joint with none below)."""
        model = self.model
        objects = self.geometry_model.geometryObjects
        tips = []
        for k, j in enumerate(joint_ids):
            subtree = {int(i) for i in model.subtrees[j]}
            if any(other in subtree for other in joint_ids if other != j):
                continue  # not the last segment of its finger
            own = [i for i in moved[k] if int(objects[i].parentJoint) == j]
            if own:
                tips.append(own)
        return tips

    def _envelopes(self, palm: list[int], tips: list[list[int]], q_open: FloatArray
                   ) -> list[int]:
        """Palm geometries whose bounding box holds most fingertips of the open hand.

        Such a geometry is a safety envelope around the hand (TIAGo's ``hand_safety_box``),
        not a palm: the object must be inside it to be grasped, so it is left out of the
        hand's checks (the collision skill still checks it against the scene).
        """
        pin.forwardKinematics(self.model, self.data, q_open)
        objects = self.geometry_model.geometryObjects

        def placed(i: int) -> pin.SE3:
            return self.data.oMi[objects[i].parentJoint] * objects[i].placement

        centres = [np.mean([placed(i).act(np.asarray(_local_points(self._geometry(i))).mean(
            axis=0)) for i in tip], axis=0) for tip in tips]
        out = []
        for i in palm:
            geometry = objects[i].geometry
            geometry.computeLocalAABB()
            low, high = np.asarray(geometry.aabb_local.min_), np.asarray(geometry.aabb_local.max_)
            M = placed(i)
            inside = [bool(np.all((M.actInv(c) > low) & (M.actInv(c) < high))) for c in centres]
            if centres and sum(inside) > len(inside) / 2:
                out.append(i)
        return out

    def _opening(self, hand: Hand, tips: list[list[int]], q_open: FloatArray, points: Any
                 ) -> float | None:
        """Metres: the opening of the hand, or None when no two fingertips close together.

        The largest distance, in the open hand, between the centres of two fingertip links
        (the last segments of their fingers) that come nearer each other when the hand closes.
        """
        q_closed = np.array(q_open)
        q_closed[hand.fingers.q_indices] = hand.closed
        open_centres = [points(q_open, t).mean(axis=0) for t in tips]
        closed_centres = [points(q_closed, t).mean(axis=0) for t in tips]
        best = None
        for m, n in itertools.combinations(range(len(tips)), 2):
            before = float(np.linalg.norm(open_centres[m] - open_centres[n]))
            after = float(np.linalg.norm(closed_centres[m] - closed_centres[n]))
            if after < before - 1e-3:
                best = before if best is None else max(best, before)
        return best

    def _measure_axes(self, hand: Hand, joint_ids: list[int], q: FloatArray,
                      T_world_grasp: pin.SE3) -> FloatArray:
        """Columns a, c, e (grasp frame) from the finger joints' axes (module docstring)."""
        model, data = self.model, self.data
        a = np.asarray(hand.approach_axis, dtype=float)
        a = a / np.linalg.norm(a)
        project = np.eye(3) - np.outer(a, a)
        pin.computeJointJacobians(model, data, q)
        R_grasp_world = np.asarray(T_world_grasp.rotation).T
        revolute = np.zeros((3, 3))
        prismatic = np.zeros((3, 3))
        for j in joint_ids:
            column = pin.getJointJacobian(model, data, j, pin.ReferenceFrame.WORLD)[
                :, model.joints[j].idx_v]
            angular, linear = R_grasp_world @ column[3:], R_grasp_world @ column[:3]
            if np.linalg.norm(column[3:]) > 1e-9:
                u = project @ angular
                revolute += np.outer(u, u)
            else:
                u = project @ linear
                prismatic += np.outer(u, u)

        def principal(matrix: FloatArray) -> FloatArray | None:
            values, vectors = np.linalg.eigh(matrix)
            if values[-1] < 1e-12:
                return None
            v = vectors[:, -1]
            return v if v[int(np.argmax(np.abs(v)))] > 0 else -v

        wrap = principal(revolute)
        if wrap is not None:
            e = project @ wrap
            e /= np.linalg.norm(e)
            c = np.cross(e, a)
        else:
            motion = principal(prismatic)
            if motion is None:  # no finger moves: any axis perpendicular to a
                motion = np.eye(3)[int(np.argmin(np.abs(a)))]
            c = project @ motion
            c /= np.linalg.norm(c)
            e = np.cross(a, c)
        return np.column_stack([a, c, e])

    def hand_axes(self, side: str) -> tuple[FloatArray, FloatArray, FloatArray, float]:
        """The approach, closing and wrap axes of a hand (grasp frame) and its opening.

        Returns:
            ``a``, ``c``, ``e``, each shape (3,), unit, in the grasp frame (``a x c = e``),
            and the opening in metres along ``c`` (see the module's docstring).
        """
        h = self._hand_model(side)
        return h.axes[:, 0].copy(), h.axes[:, 1].copy(), h.axes[:, 2].copy(), h.opening

    def _geometry(self, index: int) -> Any:
        """The coal geometry queried for robot geometry ``index``: a mesh's convex hull."""
        if index not in self._query_geometry:
            geometry = self.geometry_model.geometryObjects[index].geometry
            if hasattr(geometry, "vertices") or isinstance(geometry, coal.ConvexBase):
                points = _local_points(geometry)
                query = _hull(points) if len(points) >= 4 else geometry
            else:
                query = geometry
                points = _local_points(geometry)
            self._query_geometry[index] = query
            self._query_radius[index] = float(np.max(np.linalg.norm(points, axis=1)))
            centre = (points.max(axis=0) + points.min(axis=0)) / 2.0
            self._query_ball[index] = (centre, float(np.max(np.linalg.norm(points - centre,
                                                                           axis=1))))
        return self._query_geometry[index]

    # ---------------------------------------------------------------------------------------
    # the world's bodies
    def _part_geometry(self, shape: Shape) -> Any:
        key = id(shape)
        if key not in self._shape_geometries:
            self._shape_geometries[key] = (shape, _shape_geometry(shape))
        return self._shape_geometries[key][1]

    def _bodies(self, state: WorldState, name: str) -> list[_Body]:
        """The parts of object ``name`` where ``state`` has it."""
        obj = state.scene.object(name)
        T = state.pose(name)
        out = []
        for part in obj.parts:
            T_world_part = T @ part.T_object_part
            body = _make_body(name, part.name, part.shape, self._part_geometry(part.shape),
                              T_world_part)
            body.fixed = obj.fixed
            out.append(body)
        return out

    def _obstacles(self, state: WorldState, target: str, centre: FloatArray, radius: float
                   ) -> list[_Body]:
        """Parts of the other objects within ``radius`` of ``centre`` (bounding spheres)."""
        out = []
        for name in state.present_objects():
            if name == target:
                continue
            for body in self._bodies(state, name):
                if body.sphere_gap(centre, radius) <= 0.0:
                    out.append(body)
        return out

    @staticmethod
    def _graspable(state: WorldState, name: str) -> SceneObject:
        obj = state.scene.object(name)  # SceneError when unknown
        state.pose(name)  # SceneError when removed
        if not obj.graspable:
            why = "it is fixed" if obj.fixed else "it is not marked graspable"
            raise GraspError(f"object '{name}' cannot be grasped: {why} in scene "
                             f"'{state.scene.name}'")
        return obj

    # ---------------------------------------------------------------------------------------
    # closing
    def _hand_transforms(self, hand: _HandModel, q: FloatArray
                       ) -> list[tuple[int, coal.Transform3s, FloatArray]]:
        """Forward kinematics at ``q``; placements of the hand's geometries (index, tf, origin)."""
        pin.forwardKinematics(self.model, self.data, q)
        objects = self.geometry_model.geometryObjects
        out = []
        for i in hand.finger_geometries + hand.palm_geometries:
            g = objects[i]
            M = self.data.oMi[g.parentJoint] * g.placement
            out.append((i, _transform(M), np.asarray(M.translation)))
        return out

    def _touches(self, indices: Sequence[int], bodies: Sequence[_Body],
                 request: coal.CollisionRequest) -> bool:
        """Whether any of the geometries ``indices`` (placed by the last FK) touches a body."""
        if not isinstance(bodies, _BodySet):
            bodies = _BodySet(bodies)
        if not bodies:
            return False
        oMi = self.data.oMi
        parents, placements = self._geometry_frames()
        rows, hits = bodies.rows, bodies.hits
        for i in indices:
            M = oMi[parents[i]] * placements[i]
            geometry = self._geometry(i)
            centre, radius = self._query_ball[i]
            n = near_bodies(np.asarray(M.act(centre), dtype=float), radius, rows, hits)
            if n == 0:
                continue
            tf = _transform(M)
            for h in hits[:n]:
                body = bodies[int(h)]
                result = coal.CollisionResult()
                if coal.collide(geometry, tf, body.geometry, body.transform, request, result):
                    return True
        return False

    def _moved_touches(self, hand: _HandModel, k: int, bodies: Sequence[_Body],
                       request: coal.CollisionRequest, clear: list[bool] | None = None
                       ) -> bool:
        """Whether a geometry finger joint ``k`` moves touches a body (placed by the last
        FK). The bodies that the ball about the joint's origin which holds them
        (:attr:`_HandModel.moved_reach`) clears are left out; ``clear[k]`` is set to whether
        it clears them all.
        """
        if not isinstance(bodies, _BodySet):
            bodies = _BodySet(bodies)
        origin = np.asarray(self.data.oMi[hand.joint_ids[k]].translation, dtype=float)
        near = bodies.near(origin, hand.moved_reach[k])
        if clear is not None:
            clear[k] = not near
        return bool(near) and self._touches(hand.moved[k], near, request)

    def _self_touches(self, hand: _HandModel, k: int, request: coal.CollisionRequest) -> bool:
        """Whether a geometry finger joint ``k`` moves touches another part of the hand, in
        a pair the robot checks (placed by the last FK; :attr:`_HandModel.self_pairs`).
        """
        if not hand.self_pairs or not hand.self_pairs[k]:
            return False
        oMi = self.data.oMi
        parents, placements = self._geometry_frames()
        radius = self._query_radius
        for a, b in hand.self_pairs[k]:
            Ma = oMi[parents[a]] * placements[a]
            Mb = oMi[parents[b]] * placements[b]
            if np.linalg.norm(Ma.translation - Mb.translation) > radius[a] + radius[b]:
                continue  # bounding spheres about their origins apart
            if coal.collide(self._geometry(a), _transform(Ma), self._geometry(b),
                            _transform(Mb), request, coal.CollisionResult()):
                return True
        return False

    def _geometry_frames(self) -> tuple[list[int], list[pin.SE3]]:
        """Per robot geometry: its parent joint and its placement on it (read once)."""
        if self._frames is None:
            objects = self.geometry_model.geometryObjects
            self._frames = ([int(g.parentJoint) for g in objects],
                            [pin.SE3(g.placement) for g in objects])
        return self._frames

    def _close_fingers(self, hand: _HandModel, q: FloatArray, bodies: Sequence[_Body],
                       step: float) -> tuple[FloatArray, list[str]]:
        """The closing of the module's docstring, from ``q`` (without resumption).

        Returns:
            The configuration where it ended, and why each finger joint stopped.
        """
        q = np.array(q, dtype=float)
        q_idx = hand.hand.fingers.q_indices
        closed = hand.hand.closed
        request = coal.CollisionRequest()
        stopped = [""] * len(q_idx)
        pin.forwardKinematics(self.model, self.data, q)
        active = []
        for k in range(len(q_idx)):
            if hand.leader and hand.leader[k] != k:
                continue  # it moves with its leader
            if q[q_idx[k]] == closed[k]:
                stopped[k] = "limit"
            elif self._moved_touches(hand, k, bodies, request):
                stopped[k] = "blocked"
            else:
                active.append(k)
        self._run_joints(hand, q, active, stopped, bodies, step, request)
        return q, self._followed(hand, stopped)

    @staticmethod
    def _followed(hand: _HandModel, stopped: list[str]) -> list[str]:
        """``stopped`` with each follower's stop its leader's."""
        return [stopped[hand.leader[k]] if hand.leader else why for k, why in enumerate(stopped)]

    @staticmethod
    def _set_joint(hand: _HandModel, q: FloatArray, k: int, value: float,
                   base: FloatArray) -> None:
        """Put finger joint ``k`` at ``value`` in ``q`` (in place), the joints that follow it
        moved by their ratios from where they are in ``base`` (never past their closed
        values).
        """
        q_idx = hand.hand.fingers.q_indices
        i = int(q_idx[k])
        q[i] = value
        for f, ratio in (hand.followers[k] if hand.followers else ()):
            j = int(q_idx[f])
            v = float(base[j] + ratio * (value - base[i]))
            low, high = sorted((float(hand.hand.open[f]), float(hand.hand.closed[f])))
            q[j] = min(max(v, low), high) if low <= base[j] <= high else v

    def _close_on(self, hand: _HandModel, q: FloatArray, stopped: list[str],
                  bodies: Sequence[_Body], step: float) -> tuple[FloatArray, list[str], bool]:
        """The resumption of the module's docstring, from where a closing ended.

        Returns:
            The configuration and the stops after it, and whether any joint closed on.
        """
        q = np.array(q, dtype=float)
        stopped = list(stopped)
        request = coal.CollisionRequest()
        moved = False
        for _ in range(RESUMPTIONS):
            active = self._loose_joints(hand, q, stopped, bodies, step, request)
            if not active:
                break
            moved = True
            for k in active:
                stopped[k] = ""
            self._run_joints(hand, q, active, stopped, bodies, step, request)
        return q, self._followed(hand, stopped), moved

    def _run_joints(self, hand: _HandModel, q: FloatArray, active: list[int],
                    stopped: list[str], bodies: Sequence[_Body], step: float,
                    request: coal.CollisionRequest) -> None:
        """Step the ``active`` finger joints in turn (each with the joints that follow it)
        until each touches or reaches its closed value; ``q`` and ``stopped`` are updated in
        place.
        """
        model = self.model
        q_idx = hand.hand.fingers.q_indices
        closed = hand.hand.closed
        active = list(active)
        begun = {k: float(q[int(q_idx[k])]) for k in active}
        # clear[k]: the ball that holds what joint k moves, about its origin, clears every
        # body, and none of the joints that carry that origin has moved since: what k moves
        # (the joints below it too) touches nothing until one does. A step of a joint that
        # such a joint or one above it holds is taken without forward kinematics.
        clear = [False] * len(q_idx)
        while active:
            for k in list(active):
                i = int(q_idx[k])
                base = q.copy()
                current = q[i]
                target = float(closed[k])
                nxt = current + min(max(target - current, -step), step)
                self._set_joint(hand, q, k, nxt, base)
                for m in hand.carried[k]:
                    clear[m] = False
                held = SKIP_HELD_STEPS and any(clear[a] for a in hand.holders[k])
                if held:
                    touched = False
                else:
                    pin.forwardKinematics(model, self.data, q)
                    touched = self._moved_touches(hand, k, bodies, request, clear)
                if touched:
                    free, hit = current, nxt
                    for _ in range(BISECTIONS):
                        middle = 0.5 * (free + hit)
                        self._set_joint(hand, q, k, middle, base)
                        pin.forwardKinematics(model, self.data, q)
                        if self._moved_touches(hand, k, bodies, request):
                            hit = middle
                        else:
                            free = middle
                    self._set_joint(hand, q, k, free, base)
                    stopped[k] = "contact"
                    active.remove(k)
                elif nxt == target:
                    if held:
                        pin.forwardKinematics(model, self.data, q)
                    if self._self_touches(hand, k, request):
                        self._back_off(hand, q, k, begun[k], request)
                        stopped[k] = "contact"
                    else:
                        stopped[k] = "limit"
                    active.remove(k)

    def _back_off(self, hand: _HandModel, q: FloatArray, k: int, begun: float,
                  request: coal.CollisionRequest) -> None:
        """Finger joint ``k``, at its closed value and touching another part of the hand
        there (a finger that missed the object, curled into the palm), put back to where it
        last clears it between ``begun`` (where its closing began) and there (bisection;
        ``q`` in place). Checked at the end of the closing only: the touch comes as the
        finger ends its curl, and checking every step would cost the search its speed.
        """
        i = int(hand.hand.fingers.q_indices[k])
        base = q.copy()
        free, hit = begun, float(q[i])
        for _ in range(BISECTIONS):
            middle = 0.5 * (free + hit)
            self._set_joint(hand, q, k, middle, base)
            pin.forwardKinematics(self.model, self.data, q)
            if self._self_touches(hand, k, request):
                hit = middle
            else:
                free = middle
        self._set_joint(hand, q, k, free, base)
        pin.forwardKinematics(self.model, self.data, q)

    def _loose_joints(self, hand: _HandModel, q: FloatArray, stopped: list[str],
                      bodies: Sequence[_Body], step: float, request: coal.CollisionRequest
                      ) -> list[int]:
        """The finger joints stopped at a contact that one more bisection step no longer
        makes: the geometries they move have come away from what they touched.
        """
        q_idx = hand.hand.fingers.q_indices
        closed = hand.hand.closed
        nudge = step / 2**BISECTIONS * 1.01
        out = []
        for k, why in enumerate(stopped):
            if why != "contact" or (hand.leader and hand.leader[k] != k):
                continue
            i = int(q_idx[k])
            base = q.copy()
            current = q[i]
            self._set_joint(hand, q, k, current + min(max(float(closed[k]) - current, -nudge),
                                                      nudge), base)
            pin.forwardKinematics(self.model, self.data, q)
            if not self._moved_touches(hand, k, bodies, request):
                out.append(k)
            q[:] = base
        return out

    def _contacts(self, hand: _HandModel, q: FloatArray, bodies: Sequence[_Body]
                  ) -> list[FingerContact]:
        """The hand's links within :data:`CONTACT_TOLERANCE` of a body at ``q``."""
        request = coal.DistanceRequest()
        out: dict[tuple[str, str], FingerContact] = {}
        for i, tf, origin in self._hand_transforms(hand, q):
            geometry = self._geometry(i)
            radius = self._query_radius[i]
            link = self.robot.geometry_links[i]
            for body in bodies:
                if body.gap(origin, radius) > CONTACT_TOLERANCE:
                    continue
                result = coal.DistanceResult()
                distance = coal.distance(geometry, tf, body.geometry, body.transform, request,
                                         result)
                if distance > CONTACT_TOLERANCE:
                    continue
                key = (link, body.object)
                contact = FingerContact(link, body.object, body.part,
                                        np.array(result.getNearestPoint2()), float(distance))
                if key not in out or contact.distance < out[key].distance:
                    out[key] = contact
        return list(out.values())

    def _opposition(self, contacts: Sequence[FingerContact], part: Part,
                    T_world_part: Pose) -> float:
        """Radians: the largest angle between contact directions on the held part.

        A contact's direction is from the part's centre (a sphere), from its axis (a cylinder
        or capsule), or the outward normal of the face it is on (a box: one held by one end,
        away from its centre, is still held between two opposite faces); a contact on a box's
        edge or corner may push along the normal of any face it is on.
        """
        centre = np.asarray(T_world_part.translation)
        R = np.asarray(T_world_part.rotation)
        axis = None
        if isinstance(part.shape, Cylinder | Capsule):
            axis = R[:, 2]
        directions: list[tuple[str, list[FloatArray]]] = []
        for c in contacts:
            d = c.point - centre
            if isinstance(part.shape, Box):  # the faces the point is on (two or three at an
                local = R.T @ d  # edge or a corner)
                depth = part.shape.half_extents - np.abs(local)
                on = [k for k in range(3) if depth[k] <= CONTACT_TOLERANCE] or [
                    int(np.argmin(depth))]
                directions.append((c.link, [R[:, k] * math.copysign(1.0, float(local[k]))
                                            for k in on]))
                continue
            if axis is not None:
                d = d - float(d @ axis) * axis
            n = float(np.linalg.norm(d))
            if n > 1e-6:
                directions.append((c.link, [d / n]))
        best = 0.0
        for (link_a, us), (link_b, vs) in itertools.combinations(directions, 2):
            if link_a != link_b:
                best = max([best] + [math.acos(float(np.clip(u @ v, -1.0, 1.0)))
                                     for u in us for v in vs])
        return best

    @staticmethod
    def _held_part(obj: SceneObject, contacts: Sequence[FingerContact]) -> Part:
        """The graspable part most of the contacts are on (the first graspable one if none)."""
        names = [c.part for c in contacts if c.body == obj.name]
        graspable = [p for p in obj.parts if p.name in obj.graspable_parts] or list(obj.parts)
        if names:
            best = max(graspable, key=lambda p: names.count(p.name))
            if names.count(best.name):
                return best
        return graspable[0]

    def _placement_setup(self, hand: _HandModel, q_fingers: FloatArray, shape: Shape
                         ) -> tuple[FloatArray, Pose, SceneObject, Any]:
        """What a search for placements of ``shape`` in ``hand`` starts from: the rest
        configuration with the fingers at ``q_fingers``, the grasp frame's pose there, the
        one-part stand-in object, and its collision geometry.
        """
        q_ref = np.array(self.robot.q_rest)
        q_ref[hand.hand.fingers.q_indices] = q_fingers
        pin.forwardKinematics(self.model, self.data, q_ref)
        T = pin.updateFramePlacement(self.model, self.data, hand.hand.grasp_frame_id)
        T_world_grasp = Pose(np.array(T.rotation), np.array(T.translation))
        part = Part(shape, Pose.identity(), "part0")
        obj = SceneObject(name="__placement__", kind="object", parts=(part,),
                          pose=Pose.identity(), graspable=True, graspable_parts=("part0",))
        return q_ref, T_world_grasp, obj, self._part_geometry(shape)

    def _closure(self, hand: _HandModel, obj: SceneObject, T_world_object: Pose,
                 q_start: FloatArray, bodies: Sequence[_Body], step: float,
                 part: Part | None = None, resume: bool = True) -> FingerClosure:
        """The closing from ``q_start`` on the object among ``bodies``, judged; ``resume``:
        a closing that does not hold goes on as the module's docstring says (the upright
        families' search does without, as it always did).
        """
        bodies = _BodySet(bodies)
        q, stopped = self._close_fingers(hand, q_start, bodies, step)
        given_part = part
        for attempt in range(2):
            contacts = self._contacts(hand, q, bodies)
            on_object = [c for c in contacts if c.body == obj.name]
            part = self._held_part(obj, on_object) if given_part is None else given_part
            opposition = self._opposition(on_object, part, T_world_object @ part.T_object_part)
            links = {c.link for c in on_object}
            if (attempt or not resume
                    or (len(links) >= 2 and opposition > self.opposition_angle)):
                break
            q, stopped, moved = self._close_on(hand, q, stopped, bodies, step)
            if not moved:
                break
        reason = ""
        if not on_object:
            reason = f"no link of hand '{hand.side}' touches '{obj.name}'"
        elif len(links) < 2:
            reason = f"only link '{next(iter(links))}' touches '{obj.name}'"
        elif opposition <= self.opposition_angle:
            reason = (f"the contacts on '{obj.name}' are on one side: their directions span "
                      f"{math.degrees(opposition):.0f} degrees, not more than "
                      f"{math.degrees(self.opposition_angle):.0f}")
        return FingerClosure(
            side=hand.side, object=obj.name, joints=hand.hand.fingers.joints,
            q_fingers=q[hand.hand.fingers.q_indices].copy(), stopped=tuple(stopped),
            contacts=tuple((c.link, c.body) for c in contacts),
            contact_details=tuple(contacts), opposition=opposition, grasped=not reason,
            reason=reason)

    def close(self, state: WorldState, side: str, object_name: str,
              q: FloatArray | None = None, *, step: float | None = None) -> FingerClosure:
        """Close hand ``side``'s fingers on an object, segment by segment, until contact.

        Args:
            state: the world (the object's pose and the scene's other bodies).
            side: the hand.
            object_name: the object to close on.
            q: the configuration to close from, shape (nq,); ``state.q`` by default.
            step: radians or metres, the closing step (:attr:`step` by default).

        Returns:
            The finger values where each joint stopped, why, the links in contact, and
            whether the object is held (see the module's docstring for both rules).

        Raises:
            SceneError: no such object, or it was removed.
            GraspError: the object is not graspable.
            RobotDescriptionError: the robot has no hand ``side``.
        """
        hand = self._hand_model(side)
        obj = self._graspable(state, object_name)
        q0 = np.array(state.q if q is None else q, dtype=float)
        if q0.shape != (self.robot.nq,):
            raise GraspError(f"q has shape {q0.shape}; robot '{self.robot.name}' needs "
                             f"({self.robot.nq},)")
        step = self.step if step is None else float(step)
        if not step > 0.0:
            raise GraspError(f"the closing step must be positive, not {step}")
        pin.forwardKinematics(self.model, self.data, q0)
        grasp = pin.updateFramePlacement(self.model, self.data, hand.hand.grasp_frame_id)
        centre = np.asarray(grasp.translation)
        bodies = self._bodies(state, object_name)
        bodies += self._obstacles(state, object_name, centre, hand.reach + CONTACT_TOLERANCE)
        return self._closure(hand, obj, state.pose(object_name), q0, bodies, step)

    def finger_reach(self, side: str) -> float:
        """Metres: the farthest a point of hand ``side``'s fingers comes from its grasp frame
        over the closing (from open to closed); a part farther from the grasp frame than
        this cannot be touched by the closing.

        Raises:
            GraspError: the hand has no fingers.
        """
        return self._hand_model(side).finger_reach  # measured once, with the hand

    # ---------------------------------------------------------------------------------------
    # opening
    def open_trajectory(self, state: WorldState, side: str) -> TimedTrajectory:
        """A joint-space trajectory of hand ``side``'s fingers from ``state.q`` to open.

        Timed by TOPP-RA to the fingers' velocity and acceleration limits; of zero duration
        when the hand is open already.
        """
        hand = self.robot.hand(side)
        start = np.asarray(state.q, dtype=float)[hand.fingers.q_indices]
        path = np.array([start, hand.open])
        return ToppraTiming(self.robot).rescale(hand.fingers, path)

    # ---------------------------------------------------------------------------------------
    # placements in the hand
    def _families(self, hand: _HandModel, shape: Shape
                  ) -> list[tuple[str, FloatArray, float]]:
        """How a shape may lie in the hand: (family, R_grasp_part, width across c)."""
        A = hand.axes
        if isinstance(shape, Sphere):
            return [("centre", np.eye(3), 2.0 * shape.radius)]
        if isinstance(shape, Cylinder | Capsule):
            out = [("across", A.copy(), 2.0 * shape.radius)]
            if shape.length <= STANDING_RATIO * 2.0 * shape.radius:
                # standing along a, taken from its end: part z -> a, x -> c, y -> e
                out.append(("along", A[:, [1, 2, 0]].copy(), 2.0 * shape.radius))
            return out
        if isinstance(shape, Box):
            out = []
            size = np.asarray(shape.size)
            names = "xyz"
            for j, i in itertools.permutations(range(3), 2):  # j along a, i along c
                k = 3 - i - j
                # R maps box axes to hand axes: box j -> a, box i -> c, box k -> +-e
                R = np.zeros((3, 3))
                R[:, j], R[:, i] = A[:, 0], A[:, 1]
                R[:, k] = A[:, 2]
                if np.linalg.det(R) < 0:
                    R[:, k] = -A[:, 2]
                if size[i] > size[k] + 1e-9:  # close across the thinner of the two others
                    continue
                out.append((f"box:{names[j]}/{names[i]}", R, float(size[i])))
            return out
        return []

    def placements(self, side: str, shape: Shape) -> list[HandPlacement]:
        """Where a part of this shape and size sits in hand ``side`` to be held, best first.

        Up to :attr:`placements_per_family` placements per family, none next to another on
        the grid (see the module's docstring); an empty list when the part is too wide for
        the hand or no placement lets the closing hold it.
        """
        key = (side, *_shape_key(shape), *self._settings())
        if key in self._placements:
            return self._placements[key]
        hand = self._hand_model(side)
        out = []
        for family, R, width in self._families(hand, shape):
            if width >= hand.opening:
                continue
            for shift in self._shifts(hand, shape, R):
                name = family if shift == 0.0 else f"{family}@e{shift * 100:+.0f}cm"
                out.extend(self._search(hand, shape, name, R, shift))
        h = self.placement_step
        out.sort(key=lambda p: (-p.robustness, round(p.distance / h), -len(p.contacts),
                                -p.opposition))
        self._placements[key] = out
        return out

    def _settings(self) -> tuple[float, ...]:
        """The attributes the placement searches depend on (their caches' keys)."""
        return (self.step, self.placement_step, self.opposition_angle,
                self.placements_per_family)

    def _shifts(self, hand: _HandModel, shape: Shape, R_grasp_part: FloatArray
                ) -> list[float]:
        """Offsets along ``e`` of the part from the fingers' centre to search at (metres).

        0, and for a part no longer along ``e`` than one and a half times the hand's
        half-width, every :data:`SHIFT_STEP` up to that half-width: the hand then stands out
        past one end of the part (the part's symmetries put that end either way in the
        world), so that it can hold a short part low on a table by its upper half.
        """
        if isinstance(shape, Sphere):
            return [0.0]
        if self._extent(hand, shape, R_grasp_part)[2] > 1.5 * hand.half_width_e:
            return [0.0]
        count = int(math.floor(hand.half_width_e / SHIFT_STEP + 1e-9))
        return [0.0] + [SHIFT_STEP * k for k in range(1, count + 1)]

    @staticmethod
    def _extent(hand: _HandModel, shape: Shape, R_grasp_part: FloatArray) -> FloatArray:
        """Half the part's extents along the hand's axes a, c, e, shape (3,), metres."""
        if isinstance(shape, Sphere):
            return np.full(3, shape.radius)
        half = shape.local_aabb()[1]  # the graspable shapes are centred on their frame
        # row i of A^T R: hand axis i in the part's frame
        return np.abs(hand.axes.T @ R_grasp_part) @ half

    def _search(self, hand: _HandModel, shape: Shape, family: str, R_grasp_part: FloatArray,
                shift: float = 0.0) -> list[HandPlacement]:
        """The grid search of the module's docstring for one family and offset along e."""
        h = self.placement_step
        a, c, e = hand.axes[:, 0], hand.axes[:, 1], hand.axes[:, 2]
        half_a = float(self._extent(hand, shape, R_grasp_part)[0])
        # multiples of the step: the grasp frame's own origin is on the grid; the part may
        # stand out past the fingertips along a by up to half its length
        ts = h * np.arange(math.ceil(hand.extent_a[0] / h),
                           math.floor((hand.extent_a[1] + half_a) / h) + 1)
        ss = h * np.arange(math.ceil(hand.extent_c[0] / h), math.floor(hand.extent_c[1] / h) + 1)
        # how far (grasp frame) the part's centre may be outside the finger sweep
        slack = half_a * np.abs(a) + abs(shift) * np.abs(e)
        q_ref, T_world_grasp, obj, geometry = self._placement_setup(hand, hand.hand.open,
                                                                    shape)
        request = coal.CollisionRequest()
        margin = 0.5 * h
        grid: dict[tuple[int, int], FingerClosure | None] = {}
        for (it, t), (js, s) in itertools.product(enumerate(ts), enumerate(ss)):
            p = t * a + s * c + (hand.centre_e + shift) * e
            if (np.any(p < hand.sweep_low - margin - slack)
                    or np.any(p > hand.sweep_high + margin + slack)):
                grid[it, js] = None
                continue
            T_grasp_part = Pose(R_grasp_part, p)
            T_world_part = T_world_grasp @ T_grasp_part
            body = _make_body("__placement__", "part0", shape, geometry, T_world_part)
            pin.forwardKinematics(self.model, self.data, q_ref)
            alone = _BodySet([body])
            if (self._touches(hand.palm_geometries, alone, request)
                    or self._touches(hand.finger_geometries, alone, request)):
                grid[it, js] = None
                continue
            grid[it, js] = self._closure(hand, obj, T_world_part, q_ref, [body], self.step,
                                         obj.parts[0], resume=False)
        ranked: list[tuple[tuple[float, int, int, float], tuple[int, int], HandPlacement]] = []
        for (it, js), closure in grid.items():
            if closure is None or not closure.grasped:
                continue
            neighbours = [grid.get((it + di, js + dj)) for di in (-1, 0, 1) for dj in (-1, 0, 1)
                          if (di, dj) != (0, 0)]
            robustness = sum(1 for n in neighbours if n is not None and n.grasped) / 8.0
            links = closure.links_in_contact
            p = ts[it] * a + ss[js] * c + (hand.centre_e + shift) * e
            # whole grid steps from the grasp frame's origin to the part (0: inside it)
            distance = point_distance(shape, Pose(R_grasp_part, p), np.zeros(3))
            rank = (robustness, -round(distance / h), len(links), closure.opposition)
            ranked.append((rank, (it, js), HandPlacement(
                side=hand.side, shape=type(shape).__name__.lower(),
                T_grasp_part=Pose(R_grasp_part, p), family=family, robustness=robustness,
                opposition=closure.opposition, contacts=links, distance=distance)))
        ranked.sort(key=lambda r: r[0], reverse=True)
        chosen: list[tuple[tuple[int, int], HandPlacement]] = []
        for _, cell, placement in ranked:  # the best, then others not next to a chosen one
            if all(max(abs(cell[0] - o[0]), abs(cell[1] - o[1])) > 1 for o, _ in chosen):
                chosen.append((cell, placement))
            if len(chosen) >= self.placements_per_family:
                break
        if ranked:  # and the hold nearest the fingertips: for a part low on a support
            _, cell, placement = max(ranked, key=lambda r: (r[1][0], r[0]))
            if all(cell != o for o, _ in chosen):
                chosen.append((cell, placement))
        return [placement for _, placement in chosen]

    # ---------------------------------------------------------------------------------------
    # placements of a part resting on a surface
    def rest_placements(self, side: str, shape: Shape, rest: FloatArray) -> list[HandPlacement]:
        """Where a part of this shape, resting on a surface, sits in hand ``side`` to be
        taken off it, best first (see the module's docstring: *resting on a surface*).

        Args:
            side: the hand.
            shape: the part's shape (a cylinder, a capsule or a box; others have none).
            rest: shape (3,), unit, the part's frame: the direction from the part to the
                surface (for a cylinder or capsule, perpendicular to its axis; for a box,
                along one of its axes).

        Returns:
            Up to :attr:`placements_per_family` placements per approach direction; empty
            when none lets the closing hold the part with the surface there
            (:meth:`rest_note` says why).
        """
        hand = self._hand_model(side)
        out: list[HandPlacement] = []
        for family, R, d, width in self._rest_families(hand, shape, rest):
            key = (side, *_shape_key(shape), family, *self._settings())
            if key not in self._rest_placements:
                found, tried, surface_first = self._rest_family(hand, shape, family, R, d,
                                                                width)
                self._rest_placements[key] = found
                if width >= hand.opening:
                    self._rest_notes[key] = ("wide", width, 0)
                else:
                    # the fingers met the surface first in most closings: too thin to pinch
                    thin = tried > 0 and surface_first * 2 >= tried
                    self._rest_notes[key] = ("thin" if thin else "none",
                                             float(2.0 * self._extent(hand, shape, R) @ np.abs(
                                                 hand.axes.T @ d)), tried)
            out.extend(self._rest_placements[key])
        h = self.placement_step
        out.sort(key=lambda p: (-p.robustness, round(p.distance / h), -len(p.contacts),
                                -p.opposition))
        return out

    def holds_resting(self, side: str, shape: Shape, rest: FloatArray) -> bool:
        """Whether :meth:`rest_placements` has a placement for these arguments, found with
        less of its search: the first closing that holds the part ends it (the trials'
        measure of what a hand takes asks only this).
        """
        hand = self._hand_model(side)
        for family, R, d, width in self._rest_families(hand, shape, rest):
            key = (side, *_shape_key(shape), family, *self._settings())
            found = (self._rest_placements[key] if key in self._rest_placements
                     else self._rest_family(hand, shape, family, R, d, width, first=True)[0])
            if found:
                return True
        return False

    def _rest_family(self, hand: _HandModel, shape: Shape, family: str, R: FloatArray,
                     d: FloatArray, width: float, first: bool = False
                     ) -> tuple[list[HandPlacement], int, int]:
        """One approach family's search (:meth:`_rest_search`), preshape by preshape
        (:data:`PRESHAPES`) until one finds placements: (placements, closings tried, closings
        in which the fingers met the surface first); none when the part is too wide.
        """
        found: list[HandPlacement] = []
        tried = surface_first = 0
        if width >= hand.opening:
            return found, tried, surface_first
        for fraction in PRESHAPES:
            found, n, m = self._rest_search(hand, shape, family, R, d, fraction, first)
            tried, surface_first = tried + n, surface_first + m
            if found:
                break
        return found, tried, surface_first

    def rest_note(self, side: str, shape: Shape, rest: FloatArray) -> str:
        """Why :meth:`rest_placements` found nothing for these arguments ('' when it found
        placements): too wide for the hand's opening (every approach direction), too thin to
        pinch (the fingers, closing, touched the surface first at most positions of a
        direction), or no position held it.
        """
        if self.rest_placements(side, shape, rest):
            return ""
        hand = self._hand_model(side)
        notes = [self._rest_notes[(side, *_shape_key(shape), family, *self._settings())]
                 for family, _, _, _ in self._rest_families(hand, shape, rest)]
        if not notes:
            return f"no family of hand '{side}' takes a {shape_type(shape)} off a surface"
        if all(kind == "wide" for kind, _, _ in notes):
            width = min(value for _, value, _ in notes)
            return (f"too wide for the hand's opening: {width * 100:.1f} cm across as it "
                    f"lies, the opening {hand.opening * 100:.1f} cm")
        thin = [value for kind, value, _ in notes if kind == "thin"]
        if thin:
            return (f"too thin to pinch: {min(thin) * 100:.1f} cm thick, the fingers touch "
                    f"the surface before they hold it")
        tried = sum(count for kind, _, count in notes if kind == "none")
        return (f"no position in the hand holds it with the surface there ({tried} "
                f"closings tried)")

    def _rest_approaches(self, hand: _HandModel) -> dict[str, FloatArray]:
        """The directions (grasp frame) a hand may come in along to take a part off a
        surface: its approach axis (fingers first, ``+a``), and palm first along the closing
        axis (``+c`` or ``-c``) when its palm faces that way: when the palm's centre and the
        centre of the fingers' sweep are :data:`PALM_OFFSET` or more apart along ``c`` (the
        fingers curl toward the side the palm faces). A gripper whose fingers close from
        both sides of its palm has no palm-first direction.
        """
        A = hand.axes
        out = {"+a": A[:, 0]}
        offset = float((hand.swept_points @ A[:, 1]).mean()) - hand.palm_c
        if abs(offset) >= PALM_OFFSET:
            out["+c" if offset > 0 else "-c"] = math.copysign(1.0, offset) * A[:, 1]
        return out

    def _rest_families(self, hand: _HandModel, shape: Shape, rest: FloatArray
                       ) -> list[tuple[str, FloatArray, FloatArray, float]]:
        """(family, R_grasp_part, approach d in the grasp frame, width across the closing)
        for a part resting along ``rest`` (part frame), per direction of
        :meth:`_rest_approaches`.
        """
        A = hand.axes
        directions = self._rest_approaches(hand)
        out = []
        if isinstance(shape, Cylinder | Capsule):
            # lying across the palm (part z along e), the surface beyond it along d
            for name in directions:
                out.append((f"across|rest{name}", A.copy(), directions[name],
                            2.0 * shape.radius))
            return out
        if not isinstance(shape, Box):
            return []
        size = np.asarray(shape.size)
        names = "xyz"
        k = int(np.argmax(np.abs(np.asarray(rest, dtype=float))))  # the box axis on the surface
        others = [i for i in range(3) if i != k]
        for name in directions:
            d = directions[name]
            # the box axis k along d; of the two others, one across the fingers' way (c when
            # the hand comes along a, a when it comes along c), the other along e: coming
            # along a, the thinner across (the closing); coming palm first, either
            across = A[:, 1] if name == "+a" else A[:, 0]
            pairs = [sorted(others, key=lambda i: (size[i], i))]
            if name != "+a":
                pairs.append(pairs[0][::-1])
            for side_on, end_on in pairs:
                R = np.zeros((3, 3))
                R[:, k], R[:, side_on], R[:, end_on] = d, across, A[:, 2]
                if np.linalg.det(R) < 0:
                    R[:, end_on] = -A[:, 2]
                along_a, along_c = (k, side_on) if name == "+a" else (side_on, k)
                out.append((f"box:{names[along_a]}/{names[along_c]}|rest{name}", R, d,
                            float(size[side_on])))
        return out

    def _rest_search(self, hand: _HandModel, shape: Shape, family: str,
                     R_grasp_part: FloatArray, d: FloatArray, preshape: float = 0.0,
                     first: bool = False) -> tuple[list[HandPlacement], int, int]:
        """The search for a part resting on a surface beyond it along ``d`` (grasp frame),
        the hand shaped to ``preshape`` of its closing.

        The part's positions are on a grid of :attr:`placement_step` across ``d`` and half
        of it along ``d``, from where the surface (a slab tangent to the part's far side)
        just clears the open hand to where the closing fingers no longer reach the part.
        A position is skipped where the open hand touches the part or the surface, or where
        the part, moved along ``d`` out of the hand (the hand's way in, seen from the
        hand), touches the open hand; at the others the fingers are closed on the part with
        the surface there. With ``first``, the search ends at the first closing that holds
        the part (the placements then rank it alone: a test of whether there is one).
        """
        h = self.placement_step
        a, e = hand.axes[:, 0], hand.axes[:, 2]
        along = 0 if abs(float(d @ a)) > 0.5 else 1  # the hand axis d is on (a or c)
        sign = float(np.sign(d @ hand.axes[:, along]))
        across = 1 - along
        u_along, u_across = hand.axes[:, along], hand.axes[:, across]
        half = self._extent(hand, shape, R_grasp_part)
        half_d = float(half[along])
        q_fingers, _, shaped_points = self._preshape(hand, preshape)
        open_far = float(np.max(shaped_points @ d))
        swept_far = max(open_far, float(np.max(hand.swept_points @ d)))
        hd = h / 2.0
        # positions of the part's centre along d (signed by d), then across it
        lows = [hand.extent_a[0], hand.extent_c[0]]
        highs = [hand.extent_a[1], hand.extent_c[1]]
        ks = range(math.ceil((open_far - half_d) / hd - 1e-9),
                   math.floor((swept_far + half_d) / hd + 1e-9) + 1)
        js = range(math.ceil((lows[across] - half[across]) / h),
                   math.floor((highs[across] + half[across]) / h) + 1)
        q_ref, T_world_grasp, obj, geometry = self._placement_setup(hand, q_fingers, shape)
        slab_shape = Box(np.array(SUPPORT_SIZE))
        slab_geometry = self._part_geometry(slab_shape)
        R_slab = np.column_stack([np.cross(d, e), e, d])  # its z along d
        request = coal.CollisionRequest()
        open_hand = hand.finger_geometries + hand.palm_geometries
        grid: dict[tuple[int, int], FingerClosure | None] = {}
        surface_first = tried = 0
        for k, j in itertools.product(ks, js):
            p = (k * hd * sign) * u_along + (j * h) * u_across + hand.centre_e * e
            T_world_part = T_world_grasp @ Pose(R_grasp_part, p)
            body = _make_body("__placement__", "part0", shape, geometry, T_world_part)
            T_world_slab = T_world_grasp @ Pose(R_slab, p + (half_d + SUPPORT_SIZE[2] / 2) * d)
            slab = _make_body("__surface__", "top", slab_shape, slab_geometry, T_world_slab)
            pin.forwardKinematics(self.model, self.data, q_ref)
            grid[k, j] = None
            # a safety envelope round the fingers holds the part, but clears the surface
            if (self._touches(open_hand, [body, slab], request)
                    or self._touches(hand.envelopes, [slab], request)):
                continue
            # the way in: the part from beyond the open hand along d to here
            way = max(0.0, open_far - (float(p @ d) - half_d))
            steps = int(math.ceil(way / hd))
            if any(self._touches(open_hand, [_make_body(
                    "__placement__", "part0", shape, geometry,
                    T_world_grasp @ Pose(R_grasp_part, p + (n * hd) * d))], request)
                   for n in range(1, steps + 1)):
                continue
            held = self._closure(hand, obj, T_world_part, q_ref, [body, slab], self.step,
                                 obj.parts[0])
            grid[k, j] = held
            tried += 1
            if not held.grasped and any(b == "__surface__" for _, b in held.contacts):
                surface_first += 1
            if first and held.grasped:
                break
        ranked: list[tuple[tuple[float, int, int, float], tuple[int, int], HandPlacement]] = []
        for (k, j), closure in grid.items():
            if closure is None or not closure.grasped:
                continue
            neighbours = [grid.get((k + dk, j + dj)) for dk in (-1, 0, 1) for dj in (-1, 0, 1)
                          if (dk, dj) != (0, 0)]
            robustness = sum(1 for n in neighbours if n is not None and n.grasped) / 8.0
            p = (k * hd * sign) * u_along + (j * h) * u_across + hand.centre_e * e
            distance = point_distance(shape, Pose(R_grasp_part, p), np.zeros(3))
            links = closure.links_in_contact
            rank = (robustness, -round(distance / h), len(links), closure.opposition)
            ranked.append((rank, (k, j), HandPlacement(
                side=hand.side, shape=type(shape).__name__.lower(),
                T_grasp_part=Pose(R_grasp_part, p), family=family, robustness=robustness,
                opposition=closure.opposition, contacts=links, distance=distance,
                approach=np.array(d), preshape=preshape)))
        ranked.sort(key=lambda r: r[0], reverse=True)
        chosen: list[tuple[tuple[int, int], HandPlacement]] = []
        for _, cell, placement in ranked:  # the best, then others not next to a chosen one
            if all(max(abs(cell[0] - o[0]), abs(cell[1] - o[1])) > 1 for o, _ in chosen):
                chosen.append((cell, placement))
            if len(chosen) >= self.placements_per_family:
                break
        return [placement for _, placement in chosen], tried, surface_first

    # ---------------------------------------------------------------------------------------
    # candidates in the world
    def candidates(
        self,
        state: WorldState,
        object_name: str,
        side: str | None = None,
        *,
        limit: int = 4,
        use_base: bool = False,
        seed: int = 0,
        include_invalid: bool = False,
    ) -> list[GraspCandidate]:
        """Hand poses to grasp an object from, reachable and collision-free, best first.

        Args:
            state: the world; the robot starts from ``state.q``.
            object_name: the object to grasp (by one of its graspable parts).
            side: the hand (``left``, ``right``), or None for any.
            limit: stop once this many valid candidates are found, and return at most this
                many (with ``include_invalid``, the invalid ones tried come after).
            use_base: let the inverse kinematics move the planar base too.
            seed: seed of the inverse kinematics' restarts.
            include_invalid: also return the candidates that were tried and failed, with
                their reasons.

        Returns:
            The candidates, valid ones first: the liftable ones
            (:attr:`GraspCandidate.liftable`), then the others, each ranked by
            :attr:`GraspCandidate.score` (see the module's docstring); empty when none of
            those tried is valid.

        Raises:
            SceneError: no such object, or it was removed.
            GraspError: the object is not graspable, is held already, or no graspable part
                fits in any of the hands considered.
            NoGraspError: no candidate is valid, and a hand has no placement for a part as
                it rests on a surface (see the module's docstring).
            RobotDescriptionError: the robot has no hand ``side``.
        """
        obj = self._graspable(state, object_name)
        holder = state.holder(object_name)
        if holder is not None:
            raise GraspError(f"object '{object_name}' is held by hand '{holder}' already")
        sides = [side] if side is not None else [s for s, h in self.robot.hands.items()
                                                  if h.fingers.size]
        if not sides:
            raise GraspError(f"robot '{self.robot.name}' has no hand with fingers: it cannot "
                             "grasp (its hands reach poses, position what they hold, fixate)")
        for s in sides:
            self.robot.hand(s)
        if limit < 1:
            raise GraspError(f"limit must be at least 1, not {limit}")
        T_world_object = state.pose(object_name)
        parts = [p for p in obj.parts if p.name in obj.graspable_parts]
        unsupported = [p.name for p in parts if not isinstance(p.shape, GRASPABLE_SHAPES)]
        parts = [p for p in parts if isinstance(p.shape, GRASPABLE_SHAPES)]
        if not parts:
            raise GraspError(
                f"object '{object_name}' has no graspable part of a shape the grasp skill "
                f"handles (box, cylinder, sphere, capsule): {', '.join(unsupported)}")
        q0 = np.array(state.q, dtype=float)
        for s in sides:
            hand = self.robot.hands[s]
            q0[hand.fingers.q_indices] = hand.open
        poses: list[_Pose] = []
        widths = []  # the parts no hand has a placement for
        for s in sides:
            hand_model = self._hand_model(s)
            for part in parts:
                found = self.placements(s, part.shape)
                if not found:
                    narrowest = min((w for _, _, w in self._families(hand_model, part.shape)),
                                    default=math.inf)
                    widths.append(f"part '{part.name}' ({narrowest * 100:.1f} cm across at its "
                                  f"narrowest) in hand '{s}' (opening "
                                  f"{hand_model.opening * 100:.1f} cm)")
                for rank, placement in enumerate(found):
                    poses.extend(self._poses(state, obj, T_world_object, part, s, placement,
                                             q0, rank))
        # a part with placements whose poses all face away from the arm gives no candidate,
        # but the object can be held: that is no candidate (below), not a GraspError
        if len(widths) == len(sides) * len(parts):
            raise GraspError(
                f"object '{object_name}' cannot be held by the hands tried: no placement of "
                f"{'; '.join(widths)} lets the fingers close on it")
        poses.sort(key=lambda x: x.cost)
        checker = self._checker(state, object_name)
        bodies = self._bodies(state, object_name)
        lows, highs = obj.aabb(T_world_object)
        middle = (lows + highs) / 2.0
        reach = max(h.reach for h in self._hands.values()) + self.pregrasp_distance
        obstacles = self._obstacles(state, object_name, middle,
                                    reach + float(np.linalg.norm(highs - lows)) / 2.0)
        valid, invalid = self._evaluate(obj, poses, state, q0, checker, bodies, obstacles,
                                        use_base, seed, limit, include_invalid)
        if not valid:
            # a part resting on a surface (lying on a table, against a wall): taken off it
            rest_poses: list[_Pose] = []
            notes: list[str] = []
            for part in parts:
                T_world_part = T_world_object @ part.T_object_part
                for rest, support in self._rests(part, T_world_part, obstacles):
                    why: dict[str, list[str]] = {}
                    for s in sides:
                        rest_poses += self._rest_poses(obj, T_world_object, part, s, rest, q0)
                        note = self.rest_note(s, part.shape, rest)
                        if note:
                            why.setdefault(note, []).append(s)
                    notes += [f"resting on '{support}', {_part_label(obj, part)} is, for hand"
                              f"{'s' if len(hands) > 1 else ''} "
                              f"{', '.join(repr(h) for h in hands)}, {note}"
                              for note, hands in why.items()]
            rest_poses.sort(key=lambda x: x.cost)
            valid, more = self._evaluate(obj, rest_poses, state, q0, checker, bodies,
                                         obstacles, use_base, seed, limit, True)
            invalid += more
            if not valid and notes:  # say what the surface does, then what else was tried
                tried = "; of the poses tried: " + why_no_grasp(invalid) if invalid else ""
                raise NoGraspError("; ".join(notes) + tried)
            if not include_invalid:
                invalid = []
        valid = [self._lift_checked(c, seed) for c in valid]
        valid.sort(key=lambda c: (c.liftable is False, -c.score))
        out = valid[:limit]
        if include_invalid:
            out += invalid
        return out

    def _checker(self, state: WorldState, ignore: str) -> Any:
        """The collision skill's checker of ``state`` less the object ``ignore``.

        The last one is reused while the rest of the world (the other objects' poses, what
        the hands hold, what was removed, the time the scene's agents move with) is the same;
        it checks every joint, so the robot's configuration does not matter.
        """
        key = (id(state.scene), ignore, state.time, tuple(sorted(state.removed)),
               tuple(sorted((side, a.object, a.T_hand_object.matrix().tobytes())
                            for side, a in state.attachments.items())),
               tuple((name, pose.matrix().tobytes()) for name, pose in
                     sorted(state.object_poses.items()) if name != ignore))
        if self._checkers and self._checkers[0][0] == key:
            return self._checkers[0][1]
        checker = self.collision.checker(state, ignore=[ignore])
        self._checkers = [(key, checker, state.scene)]
        return checker

    def _shoulder(self, side: str, q: FloatArray) -> FloatArray:
        """The world position of the first joint of the hand's arm at ``q``."""
        hand = self.robot.hands[side]
        first = self.model.getJointId(hand.arm.joints[0])
        pin.forwardKinematics(self.model, self.data, q)
        return np.array(self.data.oMi[first].translation)

    def _poses(self, state: WorldState, obj: SceneObject, T_world_object: Pose, part: Part,
               side: str, placement: HandPlacement, q0: FloatArray, rank: int
               ) -> list[_Pose]:
        """Candidate grasp poses of one placement on one part, with their prior costs.

        ``rank`` is the placement's rank among the hand's placements for the part's shape.
        """
        hand = self._hand_model(side)
        A_h = hand.axes
        R_P = np.asarray(placement.T_grasp_part.rotation)
        T_world_part = T_world_object @ part.T_object_part
        R_part = np.asarray(T_world_part.rotation)
        centre = np.asarray(T_world_part.translation)
        shoulder = self._shoulder(side, q0)
        current = self.kinematics.hand_pose(q0, side).rotation
        shape = part.shape
        toward = centre - shoulder
        toward /= max(float(np.linalg.norm(toward)), 1e-9)
        # A_w: the hand's axes a, c, e in the world, shape (N, 3, 3); x_w: where the part's
        # centre goes, shape (N, 3)
        if isinstance(shape, Sphere):
            level = np.array([toward[0], toward[1], 0.0])
            level /= max(float(np.linalg.norm(level)), 1e-9)
            extra = np.array([_frame_from_axis(a, roll * math.pi / 2.0)
                              for a in (level, np.array([0.0, 0.0, -1.0])) for roll in range(4)])
            A_w = np.concatenate([_frame_from_axis(toward, 0.0) @ _SPHERE_FRAMES, extra])
            x_w = np.broadcast_to(centre, (len(A_w), 3))
        elif isinstance(shape, Cylinder | Capsule):
            slides = np.array(self._slides(obj, part, T_world_part, hand, shoulder))
            A_w = np.broadcast_to(R_part @ _CYLINDER_TURNS @ R_P.T @ A_h,
                                  (len(slides), len(_CYLINDER_TURNS), 3, 3)).reshape(-1, 3, 3)
            x_w = np.repeat(centre + slides[:, None] * R_part[:, 2], len(_CYLINDER_TURNS),
                            axis=0)
        elif isinstance(shape, Box):
            A_w = R_part @ _BOX_SYMMETRIES @ R_P.T @ A_h
            x_w = np.broadcast_to(centre, (len(A_w), 3))
        else:
            return []
        return self._costed(hand, side, part.name, placement, rank, A_w @ A_h.T, x_w,
                            A_w[:, :, 0], toward, shoulder, current)

    def _costed(self, hand: _HandModel, side: str, part_name: str, placement: HandPlacement,
                rank: int, R: FloatArray, x_w: FloatArray, approach: FloatArray,
                toward: FloatArray, shoulder: FloatArray, current: FloatArray) -> list[_Pose]:
        """The poses ``R`` (N, 3, 3), the part's centre at ``x_w`` (N, 3), the hand moving
        along ``approach`` (N, 3), less those from behind or below, with their prior costs.
        """
        facing = approach @ toward
        # not from behind (but from above, whatever the shoulder's height), nor steeply from
        # below
        keep = ((facing >= 0.0) | (approach[:, 2] <= -0.7)) & (approach[:, 2] <= 0.5)
        R, x_w, approach, facing = R[keep], x_w[keep], approach[keep], facing[keep]
        p = x_w - R @ np.asarray(placement.T_grasp_part.translation)
        stretch = np.abs(np.linalg.norm(x_w - shoulder, axis=1) - 0.55 * hand.arm_length)
        turn = np.arccos(np.clip((np.einsum("ij,nij->n", current, R) - 1.0) / 2.0, -1.0, 1.0))
        cost = ((1.0 - facing) + stretch / hand.arm_length + 0.25 * turn / math.pi
                + 0.5 * (1.0 - placement.robustness) + 0.25 * rank)
        return [_Pose(float(cost[n]), side, part_name, placement, R[n], p[n], approach[n])
                for n in range(len(cost))]

    def _rests(self, part: Part, T_world_part: Pose, obstacles: Sequence[_Body]
               ) -> list[tuple[FloatArray, str]]:
        """Where a part rests on (or against) other bodies: per surface, the direction from
        the part to it (unit, the part's frame; for a cylinder or capsule perpendicular to
        its axis, for a box along one of its axes) and the body's object.

        A part rests on a body within :data:`REST_GAP` of it; a cylinder or capsule standing
        on its end, or a sphere, rests on nothing here (the other families take it).
        """
        shape = part.shape
        if not isinstance(shape, Cylinder | Capsule | Box):
            return []
        geometry = self._part_geometry(shape)
        tf = _transform(T_world_part)
        centre = np.asarray(T_world_part.translation)
        R = np.asarray(T_world_part.rotation)
        radius = _shape_radius(shape)
        request = coal.DistanceRequest()
        request.enable_signed_distance = True
        out: list[tuple[FloatArray, str]] = []
        for body in obstacles:
            if body.gap(centre, radius) > REST_GAP:
                continue
            result = coal.DistanceResult()
            if coal.distance(geometry, tf, body.geometry, body.transform, request,
                             result) > REST_GAP:
                continue
            n = R.T @ np.asarray(result.normal, dtype=float)  # from the part to the body
            if isinstance(shape, Box):
                k = int(np.argmax(np.abs(n)))
                n = np.eye(3)[k] * math.copysign(1.0, float(n[k]))
            else:
                n = np.array([n[0], n[1], 0.0])
                if float(np.linalg.norm(n)) < 0.7:  # on its end
                    continue
                n /= np.linalg.norm(n)
            if all(float(n @ m) < 0.999 for m, _ in out):
                out.append((n, body.object))
        return out

    def _rest_poses(self, obj: SceneObject, T_world_object: Pose, part: Part, side: str,
                    rest: FloatArray, q0: FloatArray) -> list[_Pose]:
        """Candidate poses to take a part off the surface it rests on along ``rest`` (the
        part's frame), from :meth:`rest_placements`: each placement turned about the part by
        its symmetries so that the hand comes toward the surface (both ways round), and for
        a cylinder or capsule at the points along it :meth:`_slides` gives.
        """
        hand = self._hand_model(side)
        T_world_part = T_world_object @ part.T_object_part
        R_part = np.asarray(T_world_part.rotation)
        centre = np.asarray(T_world_part.translation)
        shoulder = self._shoulder(side, q0)
        current = self.kinematics.hand_pose(q0, side).rotation
        toward = centre - shoulder
        toward /= max(float(np.linalg.norm(toward)), 1e-9)
        shape = part.shape
        out: list[_Pose] = []
        for rank, placement in enumerate(self.rest_placements(side, shape, rest)):
            R_P = np.asarray(placement.T_grasp_part.rotation)
            assert placement.approach is not None
            u = R_P.T @ placement.approach  # the approach, in the part's frame
            if isinstance(shape, Cylinder | Capsule):
                turns = []
                for flip in (np.eye(3), _FLIP):  # the hand either way round along the axis
                    w = flip @ u
                    turns.append(rotation_about_z(math.atan2(w[0] * rest[1] - w[1] * rest[0],
                                                             float(w @ rest))) @ flip)
                slides = np.array(self._slides(obj, part, T_world_part, hand, shoulder))
            else:
                turns = [S for S in _BOX_SYMMETRIES if float((S @ u) @ rest) > 0.999]
                slides = np.zeros(1)
            R = np.array([R_part @ S @ R_P.T for S in turns])
            R = np.broadcast_to(R, (len(slides), len(turns), 3, 3)).reshape(-1, 3, 3)
            x_w = np.repeat(centre + slides[:, None] * R_part[:, 2], len(turns), axis=0)
            out += self._costed(hand, side, part.name, placement, rank, R, x_w,
                                R @ placement.approach, toward, shoulder, current)
        return out

    def _evaluate(self, obj: SceneObject, poses: Sequence[_Pose], state: WorldState,
                  q0: FloatArray, checker: Any, bodies: list[_Body], obstacles: list[_Body],
                  use_base: bool, seed: int, limit: int, explain: bool
                  ) -> tuple[list[GraspCandidate], list[GraspCandidate]]:
        """The valid and (with ``explain``) the invalid candidates of ``poses``, cheapest
        first, tried until the limits of :meth:`candidates`.
        """
        valid: list[GraspCandidate] = []
        invalid: list[GraspCandidate] = []
        evaluated = 0
        for pose in poses:
            if evaluated >= self.max_evaluations or (valid and evaluated >= self.enough):
                break
            candidate = self._candidate(obj, pose)
            hand_model = self._hands[candidate.side]
            preshape = candidate.placement.preshape
            why = (self._hand_blocked(hand_model, candidate.T_world_grasp, obstacles, bodies,
                                      "grasp", preshape)
                   or self._hand_blocked(hand_model, candidate.T_world_pregrasp,
                                         obstacles + bodies, [], "pre-grasp", preshape))
            if why:
                if explain:
                    invalid.append(_replace(candidate, reason=why))
                continue
            evaluated += 1
            checked = self._check(candidate, state, q0, checker, bodies, obstacles, use_base,
                                  seed, explain)
            if checked.valid:
                valid.append(checked)
            elif explain:
                invalid.append(checked)
            if len(valid) >= limit:
                break
        return valid, invalid

    def _candidate(self, obj: SceneObject, pose: _Pose) -> GraspCandidate:
        """The unchecked candidate of a pose."""
        return GraspCandidate(
            side=pose.side, object=obj.name, part=pose.part,
            T_world_grasp=Pose(pose.R, pose.p),
            T_world_pregrasp=Pose(pose.R, pose.p - self.pregrasp_distance * pose.approach),
            approach=np.array(pose.approach), pregrasp_distance=self.pregrasp_distance,
            placement=pose.placement)

    def _slides(self, obj: SceneObject, part: Part, T_world_part: Pose, hand: _HandModel,
                shoulder: FloatArray) -> list[float]:
        """Positions along a cylinder's axis to hold it at (metres from its centre)."""
        shape = part.shape
        assert isinstance(shape, Cylinder | Capsule)
        usable = shape.length / 2.0 - hand.half_width_e - 0.005
        if usable <= 0.02:
            return [0.0]
        u = np.asarray(T_world_part.rotation)[:, 2]
        centre = np.asarray(T_world_part.translation)
        wanted = []
        T_part_object = part.T_object_part.inverse()
        for T_object_frame in obj.frames.values():
            local = (T_part_object @ T_object_frame).translation
            if math.hypot(local[0], local[1]) <= shape.radius + 1e-6 and abs(local[2]) <= usable:
                wanted.append(float(local[2]))
        ahead = centre - shoulder
        ahead[2] = 0.0
        ahead /= max(float(np.linalg.norm(ahead)), 1e-9)
        comfortable = shoulder + hand.arm_length * (0.5 * ahead - np.array([0.0, 0.0, 0.3]))
        nearest = float(np.clip((comfortable - centre) @ u, -usable, usable))
        step = 0.1
        wanted += [nearest, nearest - step, nearest + step, nearest - 2 * step,
                   nearest + 2 * step]
        out: list[float] = []
        for sigma in wanted:
            sigma = float(np.clip(sigma, -usable, usable))
            if all(abs(sigma - s) > 0.03 for s in out):
                out.append(sigma)
        return out

    def _check(self, candidate: GraspCandidate, state: WorldState, q0: FloatArray,
               checker: Any, bodies: Sequence[_Body], obstacles: Sequence[_Body],
               use_base: bool, seed: int, explain: bool) -> GraspCandidate:
        """Inverse kinematics and the collision checks of one candidate."""
        side = candidate.side
        result = self.kinematics.solve(side, PoseTarget(candidate.T_world_grasp), q0,
                                       use_torso=True, use_base=use_base, seed=seed,
                                       max_restarts=self.ik_restarts)
        if not result.ok:
            return _replace(candidate, reason=f"{OUT_OF_REACH}: inverse kinematics: "
                            f"{result.reason}")
        q = np.array(result.q)
        if candidate.placement.preshape:  # the fingers shaped before the hand comes in
            hand = self._hands[side]
            q[hand.hand.fingers.q_indices] = self._preshape(hand, candidate.placement.preshape)[0]
        joint_distance = float(np.linalg.norm(q - q0))
        base = dict(q=q, reachable=True, joint_distance=joint_distance)
        hit = self._penetrating_link(q, bodies)
        if hit is not None:
            return _replace(candidate, **base, reason=f"{NO_FREE_APPROACH}: link '{hit}' "
                            f"would go through '{candidate.object}'")
        # the fast check is conservative: the exact one decides
        if checker.in_collision(q) and checker.exact_in_collision(q):
            what, pairs = "something", "the exact check"
            if explain:
                contacts = checker.report(q).contacts
                pairs = ", ".join(f"{c.first} ~ {c.second}" for c in contacts[:3])
                what = ", ".join(dict.fromkeys(
                    "itself" if c.kind == "self" else f"'{c.second}'" for c in contacts))
            return _replace(candidate, **base, reason=f"{NO_FREE_APPROACH}: the robot there "
                            f"touches {what} ({pairs})")
        # the closing there, as the grasp will do it: the placement was found for the part
        # alone in the hand, and the inverse kinematics reaches the pose to within millimetres
        # (an upright family's, found without the resumption, is judged without it too)
        closure = self._closure(self._hands[side], self._graspable(state, candidate.object),
                                state.pose(candidate.object), q,
                                [*bodies, *obstacles], self.step,
                                resume=candidate.placement.approach is not None)
        if not closure.grasped:
            return _replace(candidate, **base, reason=f"{NOT_HELD}: {closure.reason}")
        clearance = self._clearance(q, obstacles)
        score = (candidate.placement.robustness - candidate.placement.distance / 0.02
                 + min(clearance, 0.05) / 0.05 - 0.1 * joint_distance)
        return _replace(candidate, **base, collision_free=True, clearance=clearance,
                        score=score)

    def _lift_checked(self, candidate: GraspCandidate, seed: int) -> GraspCandidate:
        """The valid ``candidate`` with :attr:`GraspCandidate.liftable` measured: inverse
        kinematics (arm and torso, the base where the candidate has it) from its ``q`` to its
        grasp pose raised by :attr:`lift_check`, the orientation kept to within
        :data:`LIFT_ANGLE_TOLERANCE`, free about the vertical, the position to within
        :data:`LIFT_POSITION_TOLERANCE` (unchanged when the check is off).
        """
        if not self.lift_check > 0.0 or candidate.q is None:
            return candidate
        T = candidate.T_world_grasp
        R = np.asarray(T.rotation)
        up = Pose(R, np.asarray(T.translation) + np.array([0.0, 0.0, self.lift_check]))
        target = PoseTarget(up, position_tolerance=LIFT_POSITION_TOLERANCE,
                            angle_tolerance=LIFT_ANGLE_TOLERANCE,
                            free_axis=R.T @ np.array([0.0, 0.0, 1.0]))
        result = self.kinematics.solve(candidate.side, target, candidate.q, use_torso=True,
                                       seed=seed, max_restarts=self.ik_restarts)
        return _replace(candidate, liftable=bool(result.ok))

    def _clearance(self, q: FloatArray, obstacles: Sequence[_Body]) -> float:
        """Metres: the robot's smallest distance at ``q`` to the bodies near the object.

        :data:`CLEARANCE_CAP` when none is nearer than that.
        """
        pin.forwardKinematics(self.model, self.data, q)
        objects = self.geometry_model.geometryObjects
        request = coal.DistanceRequest()
        best = CLEARANCE_CAP
        mount = self.robot.mount_geometries  # it rests on what it is mounted on: not counted
        for i, g in enumerate(objects):
            M = self.data.oMi[g.parentJoint] * g.placement
            origin = np.asarray(M.translation)
            geometry = self._geometry(i)
            radius = self._query_radius[i]
            tf = None
            for body in obstacles:
                if body.fixed and i in mount:
                    continue
                if body.gap(origin, radius) >= best:
                    continue
                if tf is None:
                    tf = _transform(M)
                distance = coal.distance(geometry, tf, body.geometry, body.transform, request,
                                         coal.DistanceResult())
                best = min(best, float(distance))
        return best

    def _penetrating_link(self, q: FloatArray, bodies: Sequence[_Body]) -> str | None:
        """A robot link that is not a finger and penetrates the object at ``q``, or None."""
        finger: set[int] = set()
        for hand in self.robot.hands:
            if self.robot.hands[hand].fingers.size == 0:
                continue
            finger.update(self._hand_model(hand).finger_geometries)
            finger.update(self._hand_model(hand).envelopes)
        pin.forwardKinematics(self.model, self.data, q)
        objects = self.geometry_model.geometryObjects
        request = coal.CollisionRequest()
        for i, g in enumerate(objects):
            if i in finger:
                continue
            M = self.data.oMi[g.parentJoint] * g.placement
            origin = np.asarray(M.translation)
            self._geometry(i)
            radius = self._query_radius[i]
            for body in bodies:
                if body.gap(origin, radius) > 0.0:
                    continue
                result = coal.CollisionResult()
                if coal.collide(g.geometry, _transform(M), body.geometry, body.transform,
                                request, result):
                    return self.robot.geometry_links[i]
        return None


# -------------------------------------------------------------------------------------------
# small geometry


def _part_label(obj: SceneObject, part: Part) -> str:
    """How a failure names a part: the object's only part is the object."""
    return f"'{obj.name}'" if len(obj.parts) == 1 else f"part '{part.name}' of '{obj.name}'"


def no_fingers(robot: str, side: str) -> str:
    """Why hand ``side`` of ``robot`` cannot grasp: it has no finger joints."""
    return (f"the {side} hand of {robot} has no fingers (no finger joints in its profile): "
            "it cannot grasp; it can reach a pose, position what it holds and fixate")


def _replace(candidate: GraspCandidate, **changes: Any) -> GraspCandidate:
    return replace(candidate, **changes)


class _Pose(NamedTuple):
    """A grasp pose to try: its prior cost, the hand, the part and placement, the pose."""

    cost: float
    side: str
    part: str
    placement: HandPlacement
    R: FloatArray  # shape (3, 3): R_world_grasp
    p: FloatArray  # shape (3,): the grasp frame's origin, world
    approach: FloatArray  # shape (3,), unit, world


def _frame_from_axis(a_w: FloatArray, roll: float) -> FloatArray:
    """Columns a_w, c_w, e_w: a right-handed frame with first axis ``a_w``, rolled about it."""
    helper = np.array([0.0, 0.0, 1.0]) if abs(a_w[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    c0 = np.cross(helper, a_w)
    c0 /= np.linalg.norm(c0)
    e0 = np.cross(a_w, c0)
    c_w = math.cos(roll) * c0 + math.sin(roll) * e0
    e_w = np.cross(a_w, c_w)
    return np.column_stack([a_w, c_w, e_w])


def _half_sphere(toward: FloatArray, count: int = 24) -> list[FloatArray]:
    """About ``count`` unit directions over the half-sphere around ``toward``, nearest first."""
    out = []
    golden = math.pi * (3.0 - math.sqrt(5.0))
    frame = _frame_from_axis(toward, 0.0)
    for i in range(count):
        z = 1.0 - (i + 0.5) / count  # cos of the angle from ``toward``, in (0, 1)
        r = math.sqrt(max(0.0, 1.0 - z * z))
        phi = i * golden
        local = np.array([z, r * math.cos(phi), r * math.sin(phi)])
        out.append(frame @ local)
    return out


_FLIP = np.diag([1.0, -1.0, -1.0])  # a half turn about x: z to -z
_CYLINDER_TURNS = np.array([rotation_about_z(k * math.pi / 6.0) @ flip for k in range(12)
                            for flip in (np.eye(3), _FLIP)])
"""Rotations of a cylinder or capsule onto itself about its centre: every 30 degrees about
its axis, either way up."""

_BOX_SYMMETRIES = np.array([np.eye(3), _FLIP, np.diag([-1.0, 1.0, -1.0]),
                            np.diag([-1.0, -1.0, 1.0])])
"""The proper rotations of a box onto itself."""

_SPHERE_FRAMES = np.array([_frame_from_axis(d, roll * math.pi / 2.0)
                           for d in [np.array([1.0, 0.0, 0.0]),
                                     *_half_sphere(np.array([1.0, 0.0, 0.0]))]
                           for roll in range(4)])
"""Hand axes over the half-sphere about x, four rolls each: turned onto the robot's side."""
