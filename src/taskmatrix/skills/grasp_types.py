"""Typed results of the grasp skill: grasp candidates, hand placements and finger closures.

Free of Pinocchio, so that task programs can read them. Poses follow the project's
convention (``T_world_grasp``: the pose of a hand's grasp frame in the world); lengths are in
metres, angles in radians, finger values in radians or metres as their joints are.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from taskmatrix.errors import GraspError
from taskmatrix.failures import FailureKind
from taskmatrix.world.pose import FloatArray, Pose


@dataclass(frozen=True)
class FingerContact:
    """One link of the hand touching something at the end of a closing.

    Attributes:
        link: the robot link (a finger segment, or the palm).
        body: the object touched (the grasped object, or an obstacle).
        part: the object's part touched.
        point: shape (3,), metres, the contact point on the object, in the world.
        distance: metres between link and object (0 or a little more: touching).
    """

    link: str
    body: str
    part: str
    point: FloatArray
    distance: float


@dataclass(frozen=True)
class FingerClosure:
    """The end of a simulated finger closing (paper §IV-C 3).

    Attributes:
        side: the hand.
        object: the object closed on.
        joints: the finger joints, one per entry of ``q_fingers``.
        q_fingers: shape (k,), the finger values where the closing ended.
        stopped: per finger joint, why it stopped: ``contact`` (a geometry it moves touched
            something), ``limit`` (it reached its closed value) or ``blocked`` (it touched at
            the start, so it did not move).
        contacts: ``(link, body)`` pairs touching at the end, the object's and obstacles'.
        contact_details: the same contacts with their points and distances.
        opposition: radians, the largest angle between two contact directions on the object
            (seen from its centre, or from its axis for a cylinder or capsule); 0 with fewer
            than two contacts.
        grasped: whether the object is held: contacts on opposing sides (see
            :attr:`reason`, and :meth:`taskmatrix.skills.pinocchio.grasping.PinocchioGrasping.close`
            for the rule).
        reason: why the object is not held (empty when it is).
    """

    side: str
    object: str
    joints: tuple[str, ...]
    q_fingers: FloatArray
    stopped: tuple[str, ...]
    contacts: tuple[tuple[str, str], ...]
    contact_details: tuple[FingerContact, ...] = field(default_factory=tuple)
    opposition: float = 0.0
    grasped: bool = False
    reason: str = ""

    @property
    def links_in_contact(self) -> tuple[str, ...]:
        """The hand's links touching the grasped object (not obstacles), in hand order."""
        return tuple(dict.fromkeys(link for link, body in self.contacts if body == self.object))

    @property
    def kind(self) -> FailureKind:
        """The kind of failure a closing that does not hold is: ``no-grasp`` (a closing that
        holds is none: a ValueError).
        """
        if self.grasped:
            raise ValueError(f"the closing of the {self.side} hand on {self.object} holds it")
        return FailureKind.NO_GRASP


@dataclass(frozen=True)
class HandPlacement:
    """Where a part sits in an open hand for the closing to hold it, found by simulation.

    Attributes:
        side: the hand.
        shape: the part's shape, as a scene file names it (``sphere``, ``cylinder``, …).
        T_grasp_part: the part's pose in the hand's grasp frame.
        family: how the part lies in the hand (``centre`` for a sphere, ``across`` for a
            cylinder or capsule lying across the palm, ``box:<approach>/<closing>`` naming the
            box axes along the approach and the closing axis); ``|rest<direction>`` after it
            for a part taken off a surface it rests on, the hand coming along ``approach``.
        robustness: the fraction, in [0, 1], of the neighbouring placements (± one grid step
            along the approach and the closing axes) where the closing holds the part too.
        opposition: radians, the closing's contact opposition (see :class:`FingerClosure`).
        contacts: the hand's links touching the part after the closing.
        distance: metres from the grasp frame's origin to the part (0 when inside it).
        approach: shape (3,), unit, grasp frame: the direction the hand moves in to take the
            part (for a part resting on a surface, toward the surface); None for the hand's
            approach axis.
        preshape: the fraction of their closing the fingers are at when the hand comes in
            (0: open); a candidate's ``q`` has them there.
    """

    side: str
    shape: str
    T_grasp_part: Pose
    family: str
    robustness: float
    opposition: float
    contacts: tuple[str, ...]
    distance: float = 0.0
    approach: FloatArray | None = None
    preshape: float = 0.0


@dataclass(frozen=True)
class GraspCandidate:
    """A hand pose to grasp an object from, checked for reach and collision.

    Attributes:
        side: the hand.
        object: the object.
        part: the part of the object held.
        T_world_grasp: the grasp frame's pose to close the fingers at.
        T_world_pregrasp: the pose to come from: ``T_world_grasp`` backed off along the
            approach by :attr:`pregrasp_distance`.
        approach: shape (3,), unit, world: the direction the hand moves in to grasp.
        pregrasp_distance: metres.
        placement: where the part sits in the hand at ``T_world_grasp``.
        q: shape (nq,), the configuration inverse kinematics found for ``T_world_grasp``
            (fingers open), or None when it found none.
        reachable: whether inverse kinematics reached ``T_world_grasp``.
        collision_free: whether the robot at ``q``, hand open, is free of collision with
            itself and the scene (the object left out) and no link but a finger touches the
            object.
        clearance: metres, the smallest distance at ``q`` between the robot and the bodies
            of the scene near the object (the object left out; hull of each link), measured
            up to 0.1 m; ``-inf`` when not collision-free.
        joint_distance: radians (or metres), the joint-space distance from the state's
            configuration to ``q``; ``inf`` when not reachable.
        score: the ranking key (higher is better): see
            :meth:`taskmatrix.skills.pinocchio.grasping.PinocchioGrasping.candidates`.
        reason: why the candidate is not valid (empty when it is).
        liftable: whether the hand, from ``q``, can also rise straight up from
            ``T_world_grasp`` by the grasp skill's lift check (its orientation kept, free
            about the vertical): a valid candidate that cannot ranks after those that can,
            whatever its score (the lift of a pick-up after it would be out of reach); None
            when not checked (an invalid candidate, or the check turned off).
    """

    side: str
    object: str
    part: str
    T_world_grasp: Pose
    T_world_pregrasp: Pose
    approach: FloatArray
    pregrasp_distance: float
    placement: HandPlacement
    q: FloatArray | None = None
    reachable: bool = False
    collision_free: bool = False
    clearance: float = -np.inf
    joint_distance: float = np.inf
    score: float = -np.inf
    reason: str = ""
    liftable: bool | None = None

    @property
    def valid(self) -> bool:
        """Whether the hand can be put there: reachable and collision-free."""
        return self.reachable and self.collision_free


class NoGraspError(GraspError):
    """No hand can take the object where it is, for a reason of its shape there (lying on a
    surface: too wide for the hand's opening, too thin to pinch); the message says which,
    then why the other poses tried failed.
    """


NO_FREE_APPROACH = "no free approach"
"""The cause of a candidate the hand cannot come to: the open hand there, or the robot at its
configuration, touches another body, named in the reason."""
OUT_OF_REACH = "out of reach"
"""The cause of a candidate inverse kinematics does not reach."""
NOT_HELD = "not held there"
"""The cause of a candidate where the fingers, closed, would not hold the object."""


def why_no_grasp(tried: Sequence[GraspCandidate]) -> str:
    """One line on why none of ``tried`` (the invalid candidates of a search) is valid.

    The reasons are grouped by their cause (the words before the first colon:
    :data:`NO_FREE_APPROACH`, :data:`OUT_OF_REACH`, :data:`NOT_HELD`), most frequent first,
    each with its count and its most frequent detail (up to the first parenthesis).
    """
    causes: dict[str, Counter[str]] = {}
    for candidate in tried:
        if candidate.valid or not candidate.reason:
            continue
        cause, _, detail = candidate.reason.partition(": ")
        causes.setdefault(cause, Counter())[detail.split(" (")[0]] += 1
    if not causes:
        return "no hand pose to try"
    parts = []
    for cause, details in sorted(causes.items(), key=lambda kv: -sum(kv[1].values())):
        detail, _ = details.most_common(1)[0]
        count = sum(details.values())
        parts.append(f"{cause} ({count} pose{'s' if count > 1 else ''}"
                     + (f"; {detail}" if detail else "") + ")")
    return ", ".join(parts)
