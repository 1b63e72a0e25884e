"""Drafting a robot profile from a URDF (and an SRDF): what ``taskmatrix port`` does.

A profile names the roles tasks use (arms, hands and fingers, grasp frames, the head and its
view frame, the base). :func:`port` guesses each of them from the kinematic tree and the
collision geometry at the neutral configuration (every joint at zero, clamped into its
limits), writes the profile, and says, guess by guess, what it found and what to check.
The rules, in order:

1. **Hands.** A hand is a body at the end of a chain of at least three joints whose movable
   children all carry small subtrees (under :data:`HAND_EXTENT` metres) and are named like
   fingers (:data:`FINGER_WORDS`; one child alone must be named finger, thumb, jaw or claw):
   its finger joints are every joint of those subtrees, mimic joints too. A finger joint that
   moves no geometry (a motor whose link is a point at its own axis) is locked instead.
2. **Limbs.** With the fingers cut off, every other leaf of the tree ends a limb: an *arm*
   if it is a hand (or, without fingers, a chain of at least five joints), a *leg* if its
   body is more than :data:`LEG_DROP` metres below the root, a *wheel* if it is a continuous
   joint named like a wheel, the *head* if a camera-like frame (:data:`CAMERA_WORDS`) or a
   head-like name is on it. Anything else is left as it is and reported.
3. **Torso, arms, head.** The joints the arms (and the head) share from the root are the
   torso; each arm is the rest of its chain. Arms are ``left`` and ``right`` by the side of
   the root's x-z plane their wrist is on (one arm near the middle is ``right``, as TIAGo's
   bundled profile has it). Groups of the SRDF with exactly the same joints are used by name;
   otherwise the profile writes the groups (``left_arm``, ``right_arm``, ``torso``, ``head``,
   ``legs``).
4. **Fingers open and closed.** Each finger joint alone is moved to each of its limits; the
   limit at which the hand's finger geometry spreads more (its distances to the wrist, and
   between fingers) is *open*, the other *closed*. A joint that hardly changes the spread is
   reported. Then each joint's closed end is judged again with the other fingers closed:
   the end at which that fist is the smaller (:func:`_close_together`).
5. **Grasp frame.** The point between the fingers is the mean of the fingers' geometry
   centres, the fingers half closed. A frame of the URDF on the hand named like a grasp or
   tool frame (:data:`GRASP_WORDS`) near that point is used; otherwise a frame at that point,
   fixed to the link the fingers hang from. The approach axis points from the wrist joint to
   that point, snapped to a frame axis within 25 degrees.
6. **Head.** The head's chain, and as view frame a camera-like frame on its last body (not an
   optical or depth frame when a plain one is there). Without a head chain but with a camera
   on the torso, the torso aims the view (as on G1). The view axis is the frame's optical
   axis (z of an ``*_optical*`` frame, else x), or, if that does not point forward (+x of the
   root, the front by URDF convention) at the neutral posture, the frame axis nearest to it.
7. **Base.** The SRDF's virtual joint if there is one (planar or floating: ``planar``; fixed:
   ``fixed``); else legs give a planar base with the legs locked at a standing posture (an
   SRDF group state that sets them all, or the legs straight at zero), wheels a planar base
   with the wheels locked, a root link named ``base_footprint`` (a mobile base, REP 120) a
   planar base; anything else is ``fixed``.
8. **Rest.** The standing posture when it moves more than the legs, SRDF group states named
   like a rest posture (:data:`REST_WORDS`) that set driven joints, then ``hands_open``.

Joints without a velocity limit get ``velocity_limits`` of 1.5 (rad/s, or 0.1 m/s when
prismatic). If no SRDF is given, or the one given disables no collision pairs, the pairs are
computed by :mod:`taskmatrix.robot.srdf_gen` (``samples`` random configurations) and written
next to the profile. Nothing is written until everything is computed, and each file is
written whole (to a temporary file, then renamed), so a failure leaves no half-written file.
Finally the draft is loaded as ``taskmatrix check`` loads it, and the result (or the one
line that says why it does not load yet) is part of the report.
"""

from __future__ import annotations

import json
import math
import os
import re
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from taskmatrix.errors import RobotDescriptionError
from taskmatrix.robot.srdf import Srdf, read_srdf
from taskmatrix.robot.urdf import Urdf, read_urdf

HAND_EXTENT = 0.25
"""Metres: a finger's subtree reaches less than this far from its first joint."""
PEDESTAL = 0.05
"""Metres: a fixed base whose geometry reaches farther below its root gets a height."""

LEG_DROP = 0.3
"""Metres: a leg ends at least this far below the root at the neutral posture."""

FINGER_WORDS = re.compile(r"finger|thumb|gripper|hand|jaw|claw|index|middle|ring|little|"
                          r"pinky|knuckle|phalan", re.IGNORECASE)
STRONG_FINGER_WORDS = re.compile(r"finger|thumb|jaw|claw|phalan", re.IGNORECASE)
CAMERA_WORDS = re.compile(r"camera|cam(?![a-z])|rgbd|rgb|kinect|xtion|realsense|d4\d\d|stereo|"
                          r"eye|gaze|vision|optical", re.IGNORECASE)
GRASP_WORDS = (r"grasp", r"tcp", r"tool", r"end_?point|end_?effector|eef|ee_link", r"gripper$")
WHEEL_WORDS = re.compile(r"wheel|caster", re.IGNORECASE)
HEAD_WORDS = re.compile(r"head|neck", re.IGNORECASE)
SOLE_WORDS = re.compile(r"sole|foot", re.IGNORECASE)
STAND_WORDS = re.compile(r"half_sitting|stand", re.IGNORECASE)
REST_WORDS = re.compile(r"rest|home|tuck|ready|default|neutral|init|safe", re.IGNORECASE)

DEFAULT_VELOCITY = {"revolute": 1.5, "prismatic": 0.1}


@dataclass(frozen=True)
class Guess:
    """One thing ``port`` guessed: the profile field, the value, why, and what to check."""

    field: str
    value: str
    why: str
    check: str = ""

    def line(self) -> str:
        """One line for a terminal."""
        out = f"{self.field}: {self.value} ({self.why})"
        return out + (f"; check: {self.check}" if self.check else "")

    def to_dict(self) -> dict[str, str]:
        """JSON-friendly."""
        return {"field": self.field, "value": self.value, "why": self.why, "check": self.check}


@dataclass
class PortResult:
    """What :func:`port` wrote and found, and whether the draft loads."""

    profile: str
    srdf: str | None
    srdf_written: bool
    guesses: list[Guess]
    loads: bool = False
    error: str | None = None
    warnings: list[str] = field(default_factory=list)
    rest_collisions: list[tuple[str, str]] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly."""
        return {
            "profile": self.profile,
            "srdf": self.srdf,
            "srdf_written": self.srdf_written,
            "guesses": [g.to_dict() for g in self.guesses],
            "check": {"ok": self.loads, "error": self.error, "warnings": self.warnings,
                      "rest_collisions": [list(p) for p in self.rest_collisions]},
        }


# -------------------------------------------------------------------------------------------
# the model, as port sees it
# -------------------------------------------------------------------------------------------


class _Model:
    """A URDF's Pinocchio model (fixed root) and collision geometry, at the neutral posture."""

    def __init__(self, urdf_path: str, package_dirs: Sequence[str]) -> None:
        import pinocchio as pin

        from taskmatrix.robot.model import pinocchio_quiet
        from taskmatrix.robot.srdf_gen import SelfCollisionModel

        self.pin = pin
        self.urdf: Urdf = read_urdf(urdf_path)
        with pinocchio_quiet():  # the meshes are loaded once, for the analysis and sampling
            self.scm = SelfCollisionModel(urdf_path, package_dirs)
        self.model, self.geom = self.scm.model, self.scm.geom
        m = self.model
        self.data = m.createData()
        self.gdata = pin.GeometryData(self.geom)
        self.names = [str(n) for n in m.names]
        self.children: dict[int, list[int]] = {j: [] for j in range(m.njoints)}
        for j in range(1, m.njoints):
            self.children[int(m.parents[j])].append(j)
        self.subtree = {j: [int(k) for k in m.subtrees[j]] for j in range(m.njoints)}
        self.path = {j: [int(k) for k in m.supports[j]][1:] for j in range(m.njoints)}
        for g in self.geom.geometryObjects:
            g.geometry.computeLocalAABB()
        self.geoms_of: dict[int, list[int]] = {j: [] for j in range(m.njoints)}
        for i, g in enumerate(self.geom.geometryObjects):
            self.geoms_of[int(g.parentJoint)].append(i)
        self.q0 = self._neutral()
        self.update(self.q0)
        self.origin0 = np.array([self.data.oMi[j].translation for j in range(m.njoints)])

    def _neutral(self) -> np.ndarray:
        m = self.model
        q = np.array(self.pin.neutral(m), dtype=float)
        for j in range(1, m.njoints):
            if m.nqs[j] == 1:
                iq = m.idx_qs[j]
                q[iq] = float(np.clip(0.0, m.lowerPositionLimit[iq], m.upperPositionLimit[iq]))
        return q

    def update(self, q: np.ndarray) -> None:
        """Forward kinematics, frames and geometry placements at ``q``."""
        self.pin.framesForwardKinematics(self.model, self.data, q)
        self.pin.updateGeometryPlacements(self.model, self.data, self.geom, self.gdata)

    def centres(self, geoms: Iterable[int]) -> np.ndarray:
        """World centres of the geometries' bounding boxes (at the last update), shape (n, 3)."""
        out = []
        for i in geoms:
            M = self.gdata.oMg[i]
            c = np.asarray(self.geom.geometryObjects[i].geometry.aabb_center, dtype=float)
            out.append(np.asarray(M.rotation) @ c + np.asarray(M.translation))
        return np.array(out).reshape(-1, 3)

    def geoms_below(self, j: int) -> list[int]:
        """Geometries moved by joint ``j``."""
        return [i for k in self.subtree[j] for i in self.geoms_of[k]]

    def extent(self, j: int) -> float:
        """Metres: how far joint ``j``'s subtree reaches from its origin (neutral posture)."""
        self.update(self.q0)
        o = self.origin0[j]
        reach = [float(np.linalg.norm(self.origin0[k] - o)) for k in self.subtree[j]]
        for i in self.geoms_below(j):
            c = self.centres([i])[0]
            reach.append(float(np.linalg.norm(c - o))
                         + float(self.geom.geometryObjects[i].geometry.aabb_radius))
        return max(reach)

    def lowest(self, j: int) -> float:
        """The lowest world z of the geometry moved by ``j`` (or its origin), neutral posture."""
        self.update(self.q0)
        zs = [float(self.origin0[j][2])]
        for i in self.geoms_below(j):
            c = self.centres([i])[0]
            zs.append(float(c[2]) - float(self.geom.geometryObjects[i].geometry.aabb_radius))
        return min(zs)

    def urdf_type(self, j: int) -> str:
        """The URDF type of Pinocchio joint ``j`` (``revolute``, ``prismatic``, ...)."""
        uj = self.urdf.joints.get(self.names[j])
        return uj.type if uj is not None else "fixed"

    def limits(self, j: int) -> tuple[float, float] | None:
        """The finite limits of a one-dof joint, else None."""
        m = self.model
        if m.nqs[j] != 1:
            return None
        iq = m.idx_qs[j]
        lo, hi = float(m.lowerPositionLimit[iq]), float(m.upperPositionLimit[iq])
        if not (math.isfinite(lo) and math.isfinite(hi)) or hi - lo < 1e-9:
            return None
        return lo, hi

    def frames_on(self, joints: Iterable[int]) -> list[int]:
        """Frame ids of links and fixed frames that move with one of ``joints``."""
        pin = self.pin
        keep = set(joints)
        return [f for f, fr in enumerate(self.model.frames)
                if int(fr.parentJoint) in keep
                and fr.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME)]

    def frame_name(self, f: int) -> str:
        """Name of frame ``f``."""
        return str(self.model.frames[f].name)

    def link_of_joint_parent(self, j: int) -> str:
        """The URDF parent link of joint ``j``."""
        uj = self.urdf.joints.get(self.names[j])
        return uj.parent if uj is not None else self.urdf.root

    def child_link(self, j: int) -> str:
        """The URDF child link of joint ``j``."""
        uj = self.urdf.joints.get(self.names[j])
        return uj.child if uj is not None else self.urdf.root


# -------------------------------------------------------------------------------------------
# groups of the SRDF, as joint sets, to reuse their names
# -------------------------------------------------------------------------------------------


def _srdf_joint_sets(srdf: Srdf | None, mdl: _Model) -> dict[str, frozenset[str]]:
    """Each SRDF group whose every name is in the URDF, as the set of its movable joints."""
    if srdf is None:
        return {}
    m = mdl.model
    virtual = srdf.virtual_joint_names
    out: dict[str, frozenset[str]] = {}

    def resolve(name: str, seen: frozenset[str]) -> set[str] | None:
        g = srdf.groups.get(name)
        if g is None or name in seen:
            return None
        joints: set[str] = set()
        for j in g.joints:
            if j in virtual:
                continue
            if m.existJointName(j):
                joints.add(j)
            elif not m.existFrame(j):
                return None
        for base, tip in g.chains:
            if not (m.existFrame(base) and m.existFrame(tip)):
                return None
            stop = int(m.frames[m.getFrameId(base)].parentJoint)
            k = int(m.frames[m.getFrameId(tip)].parentJoint)
            while k not in (stop, 0):
                joints.add(mdl.names[k])
                k = int(m.parents[k])
        for sub in g.subgroups:
            inner = resolve(sub, seen | {name})
            if inner is None:
                return None
            joints |= inner
        return joints

    for name in srdf.groups:
        joints = resolve(name, frozenset())
        if joints:
            out[name] = frozenset(joints)
    return out


# -------------------------------------------------------------------------------------------
# the analysis
# -------------------------------------------------------------------------------------------


@dataclass
class _Hand:
    base: int  # Pinocchio joint whose body the fingers hang from
    fingers: list[int]  # finger joints, in model order
    branches: list[list[int]]  # each child branch's joints
    link: str  # the URDF link the fingers hang from
    side: str = ""
    open: dict[int, float] = field(default_factory=dict)
    closed: dict[int, float] = field(default_factory=dict)
    still: list[int] = field(default_factory=list)  # finger joints that move nothing


@dataclass
class _Limb:
    kind: str  # arm, leg, head, wheel, other
    leaf: int
    path: list[int]
    hand: _Hand | None = None


def _find_hands(mdl: _Model) -> list[_Hand]:
    hands: list[_Hand] = []
    taken: set[int] = set()
    for p in range(1, mdl.model.njoints):
        kids = mdl.children[p]
        if not kids or p in taken or len(mdl.path[p]) < 3:
            continue
        own = [mdl.names[k] for k in kids]
        named = (len(kids) >= 2 and any(FINGER_WORDS.search(n) for n in own)) or (
            len(kids) == 1 and STRONG_FINGER_WORDS.search(own[0]) is not None)
        if not named or any(mdl.extent(k) >= HAND_EXTENT for k in kids):
            continue
        branches = [mdl.subtree[k] for k in kids]
        fingers = sorted(k for b in branches for k in b)
        parents = [mdl.link_of_joint_parent(k) for k in kids]
        link = max(set(parents), key=parents.count)
        hands.append(_Hand(base=p, fingers=fingers, branches=branches, link=link))
        taken.update(fingers)
    return hands


def _limbs(mdl: _Model, hands: list[_Hand]) -> list[_Limb]:
    finger = {k for h in hands for k in h.fingers}
    by_base = {h.base: h for h in hands}
    limbs = []
    root_z = float(mdl.origin0[0][2])
    for j in range(1, mdl.model.njoints):
        if j in finger or any(k not in finger for k in mdl.children[j]):
            continue  # a finger, or not a leaf of the body
        path = mdl.path[j]
        name = mdl.names[j]
        camera = any(CAMERA_WORDS.search(mdl.frame_name(f)) for f in mdl.frames_on([j]))
        if j in by_base:
            kind = "arm"
        elif mdl.urdf_type(j) == "continuous" and (
                WHEEL_WORDS.search(name) or WHEEL_WORDS.search(mdl.child_link(j))):
            kind = "wheel"
        elif len(path) >= 3 and mdl.lowest(j) < root_z - LEG_DROP and not camera:
            kind = "leg"
        elif camera or HEAD_WORDS.search(name) or HEAD_WORDS.search(mdl.child_link(j)):
            kind = "head"
        elif len(path) >= 5:
            kind = "arm"
        else:
            kind = "other"
        limbs.append(_Limb(kind=kind, leaf=j, path=path, hand=by_base.get(j)))
    heads = [limb for limb in limbs if limb.kind == "head"]
    if len(heads) > 1:  # the one with a camera, highest
        def score(limb: _Limb) -> tuple[bool, float]:
            cam = any(CAMERA_WORDS.search(mdl.frame_name(f)) for f in mdl.frames_on([limb.leaf]))
            return cam, float(mdl.origin0[limb.leaf][2])
        best = max(heads, key=score)
        for limb in heads:
            if limb is not best:
                limb.kind = "other"
    return limbs


def _common_prefix(paths: list[list[int]]) -> list[int]:
    out: list[int] = []
    for column in zip(*paths, strict=False):
        if all(c == column[0] for c in column):
            out.append(column[0])
        else:
            break
    return out


def _spread(mdl: _Model, hand: _Hand, q: np.ndarray) -> tuple[float, np.ndarray]:
    """How spread the hand is at ``q`` (metres), and the finger geometry centres."""
    mdl.update(q)
    wrist = np.asarray(mdl.data.oMi[hand.base].translation)
    centroids = []
    every = []
    for branch in hand.branches:
        pts = mdl.centres([i for k in branch for i in mdl.geoms_of[k]])
        if len(pts) == 0:
            pts = np.array([mdl.data.oMi[k].translation for k in branch])
        every.append(pts)
        centroids.append(pts.mean(axis=0))
    allpts = np.vstack(every)
    total = float(np.linalg.norm(allpts - wrist, axis=1).sum())
    for a in range(len(centroids)):
        for b in range(a + 1, len(centroids)):
            total += float(np.linalg.norm(centroids[a] - centroids[b]))
    return total, allpts


def _fingers_open_closed(mdl: _Model, hand: _Hand, guesses: list[Guess], field_: str) -> None:
    m = mdl.model
    unclear = []
    for j in hand.fingers:
        lim = mdl.limits(j)
        name = mdl.names[j]
        if lim is None:
            hand.open[j], hand.closed[j] = 0.0, 1.0
            guesses.append(Guess(f"{field_}.{name}", "open 0, closed 1",
                                 "the joint has no finite limits",
                                 "write its open and closed values"))
            continue
        iq = m.idx_qs[j]
        spreads, points = [], []
        for value in lim:
            q = mdl.q0.copy()
            q[iq] = value
            s, pts = _spread(mdl, hand, q)
            spreads.append(s)
            points.append(mdl.centres(mdl.geoms_below(j)))
        moved = float(np.max(np.linalg.norm(points[1] - points[0], axis=1))) if len(
            points[0]) else 0.0
        if moved < 1e-3:
            hand.still.append(j)
            continue
        k = int(np.argmax(spreads))
        hand.open[j], hand.closed[j] = lim[k], lim[1 - k]
        if abs(spreads[1] - spreads[0]) < 2e-3:
            unclear.append(name)
    mdl.update(mdl.q0)
    for j in hand.still:
        hand.fingers.remove(j)
    for b in hand.branches:
        b[:] = [k for k in b if k not in hand.still]
    hand.branches[:] = [b for b in hand.branches if b]
    _close_together(mdl, hand)
    _open_without_collision(mdl, hand, guesses, field_)
    if unclear:
        guesses.append(Guess(field_, f"{', '.join(unclear)}: open at one limit, closed at the "
                             "other", "moving them hardly opens or closes the hand",
                             "their open and closed values (look at the hand)"))


def _fist_size(mdl: _Model, hand: _Hand, values: dict[int, float]) -> float:
    """Metres: the mean distance of the hand's finger geometry centres from their centroid,
    the finger joints at ``values`` (the others at the neutral posture).
    """
    q = mdl.q0.copy()
    for j, v in values.items():
        q[mdl.model.idx_qs[j]] = v
    mdl.update(q)
    pts = mdl.centres([i for b in hand.branches for k in b for i in mdl.geoms_of[k]])
    if len(pts) == 0:
        return 0.0
    return float(np.linalg.norm(pts - pts.mean(axis=0), axis=1).mean())


FIST = 1e-3
"""Metres: a finger joint whose closed end makes the closed hand this much smaller than its
open end would is closed there (:func:`_close_together`)."""


def _close_together(mdl: _Model, hand: _Hand) -> None:
    """Each finger joint's closed end, judged with the other fingers closed: the end at which
    the closed hand is the smaller (:func:`_fist_size`), the guess of each joint alone kept
    where it makes little difference (:data:`FIST`). Alone, a finger of a five-finger hand
    that curls in may move away from the others more than it nears the wrist (a ring or
    little finger, beside an extended index and thumb); with the others closed, it sticks
    out of the fist unless it curls too. A few rounds, until nothing changes.
    """
    for _ in range(3):
        changed = False
        for j in hand.fingers:
            lim = mdl.limits(j)
            if lim is None:
                continue
            sizes = [_fist_size(mdl, hand, {**hand.closed, j: value}) for value in lim]
            if abs(sizes[0] - sizes[1]) < FIST:
                continue
            k = int(np.argmin(sizes))
            if hand.closed[j] != lim[k]:
                hand.open[j], hand.closed[j] = lim[1 - k], lim[k]
                changed = True
        if not changed:
            break
    mdl.update(mdl.q0)


def _open_without_collision(mdl: _Model, hand: _Hand, guesses: list[Guess], field_: str
                            ) -> None:
    """Fingers that collide with other fingers in the open hand open at zero instead.

    Each joint opened alone spreads the hand, but two neighbours opened outwards (the
    abduction joints of a five-finger hand) may meet. A joint on the way to a finger link that
    collides with another finger's, and whose range holds zero strictly inside, opens at zero:
    the neutral hand (pairs already touching there are not counted).
    """
    pin, scm, m = mdl.pin, mdl.scm, mdl.model
    branch_of: dict[str, int] = {}
    for bi, branch in enumerate(hand.branches):
        for k in branch:
            for i in mdl.geoms_of[k]:
                branch_of[scm.geometry_link[i]] = bi
    pairs = [lp for lp in scm.pair_geoms if lp[0] in branch_of and lp[1] in branch_of
             and branch_of[lp[0]] != branch_of[lp[1]]]
    if not pairs:
        return

    def hits(q: np.ndarray) -> set[tuple[str, str]]:
        gd = scm.new_geometry_data(pairs)
        scm.update(q, gd)
        pin.computeCollisions(scm.geom, gd, False)
        return set(scm.in_collision(gd, pairs))

    before = hits(mdl.q0)
    moved: list[str] = []
    for _ in range(4):
        q = mdl.q0.copy()
        for j in hand.fingers:
            q[m.idx_qs[j]] = hand.open[j]
        bad = hits(q) - before
        if not bad:
            break
        fix = set()
        for lp in bad:
            for link in lp:
                k = scm.link_body[link]
                while k not in (hand.base, 0):
                    lim = mdl.limits(k)
                    zero = float(mdl.q0[m.idx_qs[k]])
                    if (k in hand.open and lim is not None and lim[0] < zero < lim[1]
                            and hand.open[k] != zero):
                        fix.add(k)
                    k = int(m.parents[k])
        if not fix:
            listed = ", ".join(f"{a}/{b}" for a, b in sorted(bad))
            guesses.append(Guess(field_, "open hand in collision", f"the open fingers meet: "
                                 f"{listed}", "the open values"))
            break
        for k in sorted(fix):
            hand.open[k] = float(mdl.q0[m.idx_qs[k]])
            moved.append(mdl.names[k])
    mdl.update(mdl.q0)
    if moved:
        guesses.append(Guess(field_, f"{', '.join(moved)}: open at 0", "opened at a limit, "
                             "these fingers met others; zero is inside their range",
                             "their open values"))


def _snap(v: np.ndarray, degrees: float = 25.0) -> np.ndarray:
    """``v`` (unit) snapped to the nearest frame axis within ``degrees``, else rounded."""
    k = int(np.argmax(np.abs(v)))
    if abs(v[k]) >= math.cos(math.radians(degrees)):
        out = np.zeros(3)
        out[k] = math.copysign(1.0, v[k])
        return out
    return np.round(v, 3)


# -------------------------------------------------------------------------------------------
# YAML text
# -------------------------------------------------------------------------------------------

_PLAIN = re.compile(r"[A-Za-z_][A-Za-z0-9_.\-/]*")
_YAML_WORDS = {"y", "n", "yes", "no", "true", "false", "on", "off", "null"}


def _s(text: str) -> str:
    if _PLAIN.fullmatch(text) and text.lower() not in _YAML_WORDS:
        return text
    return json.dumps(text)


def _n(value: float) -> str:
    v = round(float(value), 6)
    if v == 0:
        return "0.0"
    return repr(v)


def _vec(values: Iterable[float]) -> str:
    return "[" + ", ".join(_n(v) if abs(v - round(v)) > 1e-12 else str(int(round(v)))
                           for v in values) + "]"


def _strs(values: Iterable[str]) -> str:
    return "[" + ", ".join(_s(v) for v in values) + "]"


# -------------------------------------------------------------------------------------------
# port
# -------------------------------------------------------------------------------------------


def _profile_path_text(path: str, profile_dir: Path) -> str:
    """``path`` as the profile writes it: into example-robot-data, package://; else relative."""
    from taskmatrix.robot.profile import example_robot_data_share

    p = Path(path).resolve()
    share = example_robot_data_share().resolve()
    try:
        rest = p.relative_to(share)
        return f"package://{rest.as_posix()}"
    except ValueError:
        return os.path.relpath(p, profile_dir.resolve())


def _package_names(urdf_path: str) -> list[str]:
    text = Path(urdf_path).read_text(encoding="utf-8", errors="replace")
    return sorted(set(re.findall(r"package://([^/\"'\s]+)/", text)))


def _find_package_dirs(urdf_path: str, given: Sequence[str], guesses: list[Guess]
                       ) -> list[str]:
    """Package directories: given ones, example-robot-data's, and any found above the URDF."""
    from taskmatrix.robot.profile import example_robot_data_share

    dirs = [str(Path(d).resolve()) for d in given]
    share = str(example_robot_data_share())
    for package in _package_names(urdf_path):
        if any((Path(d) / package).is_dir() for d in [*dirs, share]):
            continue
        for up in Path(urdf_path).resolve().parents:
            if (up / package).is_dir():
                dirs.append(str(up))
                guesses.append(Guess("package_dirs", str(up),
                                     f"package://{package}/ is found there", ""))
                break
        else:
            raise RobotDescriptionError(
                f"the URDF's meshes are in package://{package}/, which is in none of the "
                "package directories; give the directory that holds the folder "
                f"'{package}' with --package-dir", file=urdf_path)
    return dirs


def _name(text: str) -> str:
    out = re.sub(r"[^a-z0-9_]+", "_", text.lower()).strip("_")
    return out or "robot"


class _Drafter:
    """Builds the profile's content and the guesses, from the model and the SRDF."""

    def __init__(self, mdl: _Model, srdf: Srdf | None) -> None:
        self.mdl = mdl
        self.srdf = srdf
        self.guesses: list[Guess] = []
        self.sets = _srdf_joint_sets(srdf, mdl)
        self.groups: dict[str, list[str]] = {}  # groups the profile writes
        self.postures: dict[str, dict[str, float]] = {}  # postures the profile writes
        self.locked: dict[str, float] = {}  # locked_joints
        self.standing_only_legs = True  # the standing posture moves the legs only
        self.comments: dict[str, list[str]] = {}

    def say(self, field_: str, value: str, why: str, check: str = "") -> None:
        self.guesses.append(Guess(field_, value, why, check))
        self.comments.setdefault(field_.split(".")[0], []).append(
            f"{field_}: {why}" + (f"; check: {check}" if check else ""))

    def group(self, wanted: str, joints: list[int], field_: str, what: str) -> str:
        """The SRDF group with exactly these joints, or a profile group named ``wanted``."""
        names = [self.mdl.names[j] for j in joints]
        listed = (f"{len(names)} joints, {names[0]} ... {names[-1]}" if len(names) > 1
                  else names[0])
        for gname, gset in self.sets.items():
            if gset == frozenset(names):
                self.say(field_, gname, f"{what}: the SRDF's group '{gname}' ({listed})")
                return gname
        name = wanted
        if self.srdf is not None and name in self.srdf.groups:
            name = f"{wanted}_chain"
        self.groups[name] = names
        self.say(field_, name, f"{what}: {listed}")
        return name

    # -- the parts -------------------------------------------------------------------------
    def draft(self) -> dict[str, Any]:
        mdl = self.mdl
        hands = _find_hands(mdl)
        limbs = _limbs(mdl, hands)
        arms = [limb for limb in limbs if limb.kind == "arm"]
        legs = [limb for limb in limbs if limb.kind == "leg"]
        wheels = [limb for limb in limbs if limb.kind == "wheel"]
        head = next((limb for limb in limbs if limb.kind == "head"), None)
        others = [limb for limb in limbs if limb.kind == "other"]
        if not arms:
            raise RobotDescriptionError(
                "found no arm (a chain of joints ending in fingers, or of five joints or "
                "more): write the profile by hand, as docs/porting.md shows",
                file=mdl.urdf.path)
        out: dict[str, Any] = {}
        # torso: what the arms and the head share
        shared = [limb.path for limb in arms] + ([head.path] if head else [])
        torso_joints = _common_prefix(shared) if len(shared) >= 2 else []
        for limb in arms + ([head] if head else []):
            if len(limb.path) <= len(torso_joints):  # a limb that is all torso
                torso_joints = torso_joints[:len(limb.path) - 1]
        torso = None
        if torso_joints:
            torso = self.group("torso", torso_joints, "torso",
                               "the joints the arms" + (" and the head" if head else "")
                               + " share")
        out["torso"] = torso
        out["base"] = self.base(legs, wheels)
        out["head"] = self.head(head, torso, torso_joints)
        if out["head"] is None:
            self.say("base.front", "+x", f"+x of {mdl.urdf.root}, the URDF convention (REP "
                     "103); no camera tells otherwise", "which way the robot faces")
        out["hands"] = self.hands(arms, torso_joints)
        for limb in others:
            self.say("unused", mdl.names[limb.leaf],
                     "a chain that is no arm, leg, wheel or head: it stays at zero", "")
        return out

    def base(self, legs: list[_Limb], wheels: list[_Limb]) -> dict[str, Any]:
        mdl = self.mdl
        base: dict[str, Any] = {}
        virtual = self.srdf.virtual_joints[0] if self.srdf and self.srdf.virtual_joints else None
        if virtual is not None:
            base["type"] = "fixed" if virtual.type == "fixed" else "planar"
            self.say("base.type", base["type"], f"the SRDF's virtual joint '{virtual.name}' is "
                     f"{virtual.type}" + (": taskmatrix's base is planar or fixed, so planar "
                                          "(walking abstracted)" if virtual.type == "floating"
                                          else ""))
        elif legs:
            base["type"] = "planar"
            self.say("base.type", "planar", f"{len(legs)} legs: the root floats, walking is "
                     "abstracted as a planar base (x, y, yaw) with the legs held")
        elif wheels:
            base["type"] = "planar"
            listed = ", ".join(mdl.names[w.leaf] for w in wheels)
            self.say("base.type", "planar", f"wheels ({listed}): a mobile base, abstracted "
                     "as planar (x, y, yaw)")
        elif mdl.urdf.root == "base_footprint":
            base["type"] = "planar"
            self.say("base.type", "planar", "the root link is base_footprint (a mobile base)")
        else:
            base["type"] = "fixed"
            self.say("base.type", "fixed", f"no legs, no wheels, root link "
                     f"'{mdl.urdf.root}': the robot stands where it is put",
                     "planar if it moves about")
        if base["type"] == "fixed":  # placed by its root: a pedestal below it stands on the floor
            from taskmatrix.robot.model import _lowest_z

            mdl.update(mdl.q0)
            objects = mdl.geom.geometryObjects
            if len(objects):
                low, i = min((_lowest_z(g.geometry, mdl.gdata.oMg[i]), i)
                             for i, g in enumerate(objects))
                root_z = float(mdl.origin0[0][2])
                if low < root_z - PEDESTAL:
                    base["height"] = round(root_z - low, 3)
                    self.say("base.height", f"{base['height']:g}",
                             f"the geometry reaches {base['height']:.2f} m below the root, "
                             f"at link '{mdl.frame_name(int(objects[i].parentFrame))}' (a "
                             "pedestal?): the robot stands with that point on the floor",
                             "the mounting height (a scene's placement may give its own z)")
        for w in wheels:
            self.locked[mdl.names[w.leaf]] = 0.0
        if wheels:
            self.say("locked_joints", ", ".join(mdl.names[w.leaf] for w in wheels),
                     "wheels, under the planar base")
        if legs and base["type"] == "planar":
            base["locked"] = self.leg_groups(legs)
            base["standing"] = self.standing(legs)
            soles = self.soles(legs)
            if soles:
                base["soles"] = soles
        return base

    def leg_groups(self, legs: list[_Limb]) -> list[str]:
        joints = sorted(j for leg in legs for j in leg.path)
        every = frozenset(self.mdl.names[j] for j in joints)
        per_leg = []
        for leg in legs:
            names = frozenset(self.mdl.names[j] for j in leg.path)
            match = next((g for g, s in self.sets.items() if s == names), None)
            per_leg.append(match)
        if all(per_leg):
            groups = [g for g in per_leg if g]
            self.say("base.locked", _strs(groups), "the legs: the SRDF's groups")
            return groups
        match = next((g for g, s in self.sets.items() if s == every), None)
        if match:
            self.say("base.locked", f"[{match}]", "the legs: the SRDF's group")
            return [match]
        name = "legs" if not (self.srdf and "legs" in self.srdf.groups) else "legs_chain"
        self.groups[name] = [self.mdl.names[j] for j in joints]
        self.say("base.locked", f"[{name}]", f"the legs: {len(joints)} joints from the root to "
                 f"{', '.join(self.mdl.names[leg.leaf] for leg in legs)}")
        return [name]

    def standing(self, legs: list[_Limb]) -> str:
        leg_names = {self.mdl.names[j] for leg in legs for j in leg.path}
        self.standing_only_legs = True
        if self.srdf is not None:
            covering = [s for s in self.srdf.states.values() if leg_names <= set(s.values)]
            covering.sort(key=lambda s: (STAND_WORDS.search(s.name) is None, s.name))
            if covering:
                state = covering[0]
                self.standing_only_legs = set(state.values) <= leg_names | \
                    self.srdf.virtual_joint_names
                self.say("base.standing", state.name, "the SRDF's group state that sets every "
                         "leg joint")
                return state.name
        m = self.mdl.model
        posture = {}
        for name in sorted(leg_names, key=lambda n: m.getJointId(n)):
            iq = m.idx_qs[m.getJointId(name)]
            posture[name] = float(self.mdl.q0[iq])
        self.postures["stand"] = posture
        self.say("base.standing", "stand", "the legs straight, at zero (clamped into their "
                 "limits): no SRDF posture sets them", "a standing posture of your robot "
                 "(knees slightly bent?) in postures.stand")
        return "stand"

    def soles(self, legs: list[_Limb]) -> list[str]:
        mdl = self.mdl
        soles = []
        for leg in legs:
            frames = [f for f in mdl.frames_on([leg.leaf]) if SOLE_WORDS.search(mdl.frame_name(f))]
            if not frames:
                self.say("base.soles", "(none)", "no sole or foot frame on every leg: the "
                         "lowest collision geometry is put on the floor")
                return []
            soles.append(min(frames, key=lambda f: float(mdl.data.oMf[f].translation[2])))
        names = [mdl.frame_name(f) for f in soles]
        self.say("base.soles", _strs(names), "frames named sole or foot at the end of the legs")
        return names

    def head(self, head: _Limb | None, torso: str | None, torso_joints: list[int]
             ) -> dict[str, Any] | None:
        mdl = self.mdl
        if head is not None:
            joints = head.path[len(torso_joints):]
            group = self.group("head", joints, "head.group", "the head's chain")
            bodies = [head.leaf]
        elif torso is not None:
            bodies = [torso_joints[-1]]
            cams = [f for f in mdl.frames_on(bodies) if CAMERA_WORDS.search(mdl.frame_name(f))]
            if not cams:
                self.say("head", "(none)", "no head chain and no camera on the torso")
                return None
            group = torso
            self.say("head.group", torso, "no head joints, but a camera on the torso: the "
                     "torso aims the view (as on G1)")
        else:
            self.say("head", "(none)", "no head chain")
            return None
        cams = [f for f in mdl.frames_on(bodies)
                if CAMERA_WORDS.search(mdl.frame_name(f)) and "gazebo" not in mdl.frame_name(f)]

        def rank(f: int) -> tuple[bool, bool, int, str]:
            n = mdl.frame_name(f).lower()
            return "optical" in n, "depth" in n or "_ir" in n, len(n), n

        if cams:
            frame = min(cams, key=rank)
            why = "a camera-like frame on the head"
        else:
            frame = mdl.model.getFrameId(mdl.child_link(bodies[0]))
            why = "no camera-like frame on the head: its last link"
        name = mdl.frame_name(frame)
        optical = "optical" in name.lower()
        preferred = np.array([0.0, 0.0, 1.0]) if optical else np.array([1.0, 0.0, 0.0])
        mdl.update(mdl.q0)
        R = np.asarray(mdl.data.oMf[frame].rotation)
        front = np.array([1.0, 0.0, 0.0])
        axis, check = preferred, ""
        axis_why = "the optical axis (z)" if optical else "x, forward by convention"
        if float(front @ (R @ preferred)) < 0.5:
            candidates = [s * e for e in np.eye(3) for s in (1.0, -1.0)]
            axis = max(candidates, key=lambda a: float(front @ (R @ a)))
            axis_why = (f"its {'z' if optical else 'x'} axis does not look forward (+x) at "
                        "the neutral posture: the frame axis nearest to forward")
            check = "which way the camera looks"
        world = R @ axis
        below = math.degrees(math.asin(max(-1.0, min(1.0, -float(world[2])))))
        if abs(below) > 20 and not check:
            check = (f"it looks {abs(below):.0f} degrees {'below' if below > 0 else 'above'} "
                     "the horizon at the neutral posture")
        self.say("head.view_frame", name, why)
        self.say("head.view_axis", _vec(axis), axis_why, check)
        ahead = float(front @ world) > 0.5
        self.say("base.front", "+x", f"+x of {mdl.urdf.root}, the URDF convention (REP 103); "
                 "the view axis " + ("points that way" if ahead else "does not: the camera "
                                     f"looks along {_vec(np.round(world, 2))} of the root"),
                 "" if ahead else "which way the robot faces: write the root's axis it faces "
                 "along (-x, +y, -y) in base.front")
        return {"group": group, "view_frame": name, "view_axis": axis}

    def hands(self, arms: list[_Limb], torso_joints: list[int]) -> dict[str, Any]:
        mdl = self.mdl
        mdl.update(mdl.q0)
        ys = {id(a): float(mdl.origin0[a.leaf][1]) for a in arms}
        if len(arms) == 1:
            a = arms[0]
            a_side = "left" if ys[id(a)] > 0.05 else "right"
            sides = [(a_side, a)]
            self.say(f"hands.{a_side}", a_side, f"one arm, its wrist at y = {ys[id(a)]:+.2f} m"
                     + (" (one arm near the middle is 'right')" if abs(ys[id(a)]) <= 0.05
                        else ""))
        else:
            ordered = sorted(arms, key=lambda a: ys[id(a)], reverse=True)
            if len(arms) > 2:
                for extra in ordered[1:-1]:
                    self.say("unused", mdl.names[extra.leaf], "a third arm: taskmatrix "
                             "has a left and a right hand", "")
            sides = [("left", ordered[0]), ("right", ordered[-1])]
            self.say("hands", "left, right", f"two arms, wrists at y = {ys[id(ordered[0])]:+.2f}"
                     f" and {ys[id(ordered[-1])]:+.2f} m")
        out: dict[str, Any] = {}
        for side, arm in sides:
            out[side] = self.hand(side, arm, torso_joints)
        return out

    def hand(self, side: str, arm: _Limb, torso_joints: list[int]) -> dict[str, Any]:
        mdl = self.mdl
        f = f"hands.{side}"
        joints = arm.path[len(torso_joints):]
        group = self.group(f"{side}_arm", joints, f"{f}.arm", "the chain to the wrist")
        spec: dict[str, Any] = {"arm": group}
        hand = arm.hand
        wrist = np.asarray(mdl.origin0[arm.leaf])
        if hand is None:
            self.say(f"{f}.fingers", "{}", "no finger joints on this arm: a hand without "
                     "fingers (a flange, a fixed hand) reaches, positions and fixates, and "
                     "cannot grasp", "that it has none")
            link = mdl.child_link(arm.leaf)
            mdl.update(mdl.q0)
            pts = mdl.centres(mdl.geoms_of[arm.leaf])
            point = pts.mean(axis=0) if len(pts) else wrist
            spec["fingers"] = {}
        else:
            hand.side = side
            _fingers_open_closed(mdl, hand, self.guesses, f"{f}.fingers")
            for j in hand.still:
                iq = mdl.model.idx_qs[j]
                self.locked[mdl.names[j]] = float(mdl.q0[iq])
            if hand.still:
                self.say("locked_joints", ", ".join(mdl.names[j] for j in hand.still),
                         f"joints of the {side} hand that move no geometry (motors of "
                         "coupled fingers?)", "")
            link = hand.link
            q = mdl.q0.copy()
            for j in hand.fingers:
                q[mdl.model.idx_qs[j]] = 0.5 * (hand.open[j] + hand.closed[j])
            _spread(mdl, hand, q)
            branch_centres = []
            for b in hand.branches:
                pts = mdl.centres([i for k in b for i in mdl.geoms_of[k]])
                if len(pts):
                    branch_centres.append(pts.mean(axis=0))
            point = np.mean(branch_centres, axis=0) if branch_centres else wrist
            mimic = [mdl.names[j] for j in hand.fingers
                     if (uj := mdl.urdf.joints.get(mdl.names[j])) and uj.mimic]
            spec["fingers"] = {mdl.names[j]: (hand.open[j], hand.closed[j])
                               for j in hand.fingers}
            self.say(f"{f}.fingers", f"{len(hand.fingers)} joints under {hand.link}",
                     "open at the limit where the fingers spread more, closed at the other"
                     + (f"; {len(mimic)} mimic joint{'s' if len(mimic) > 1 else ''} listed "
                        "as independent" if mimic else ""),
                     "open and closed (look at the hand at hands_open and hands_closed)")
        mdl.update(mdl.q0)
        spec["grasp_frame"], frame_id = self.grasp_frame(side, arm, hand, link, point)
        R = np.asarray(mdl.data.oMf[frame_id].rotation)
        direction = point - wrist
        if float(np.linalg.norm(direction)) < 1e-6:
            direction = point - np.asarray(mdl.origin0[int(mdl.model.parents[arm.leaf])])
        local = R.T @ (direction / max(float(np.linalg.norm(direction)), 1e-9))
        spec["approach_axis"] = _snap(local)
        self.say(f"{f}.approach_axis", _vec(spec["approach_axis"]),
                 "from the wrist joint towards the point between the fingers",
                 "" if np.count_nonzero(spec["approach_axis"]) == 1 else
                 "it is no frame axis: the hand's approach direction")
        return spec

    def grasp_frame(self, side: str, arm: _Limb, hand: _Hand | None, link: str,
                    point: np.ndarray) -> tuple[Any, int]:
        mdl = self.mdl
        m = mdl.model
        f = f"hands.{side}.grasp_frame"
        candidates = []
        if hand is not None:
            size = max(0.05, 0.6 * max(float(np.linalg.norm(point - mdl.origin0[hand.base])),
                                       1e-3))
            for fid in mdl.frames_on([arm.leaf]):
                name = mdl.frame_name(fid)
                rank = next((i for i, w in enumerate(GRASP_WORDS)
                             if re.search(w, name, re.IGNORECASE)), None)
                if rank is None:
                    continue
                d = float(np.linalg.norm(np.asarray(mdl.data.oMf[fid].translation) - point))
                if d < size:
                    candidates.append((rank, d, fid))
        if candidates:
            _, d, fid = min(candidates)
            self.say(f, mdl.frame_name(fid), f"a frame of the URDF {1000 * d:.0f} mm from the "
                     "point between the fingers")
            return mdl.frame_name(fid), fid
        pid = m.getFrameId(link)
        M = mdl.data.oMf[pid]
        local = np.asarray(M.rotation).T @ (point - np.asarray(M.translation))
        xyz = np.round(local, 3)
        name = f"{side}_grasp"
        while m.existFrame(name):
            name += "_"
        self.say(f, f"{name} on {link} at {_vec(xyz)}",
                 "the point between the fingers, half closed" if hand is not None else
                 "the centre of the last link's geometry", "")
        return {"name": name, "parent": link, "xyz": xyz}, pid


def _rest(drafter: _Drafter, profile: dict[str, Any], locked_names: set[str]) -> list[str]:
    rest: list[str] = []
    base = profile["base"]
    srdf = drafter.srdf
    if base.get("standing") and not drafter.standing_only_legs:
        rest.append(base["standing"])
    if srdf is not None:
        m = drafter.mdl.model
        for state in srdf.states.values():
            if state.name in rest or not REST_WORDS.search(state.name):
                continue
            driven = [j for j in state.values if m.existJointName(j) and j not in locked_names]
            if driven:
                rest.append(state.name)
    if rest:
        drafter.say("rest", _strs([*rest, "hands_open"]), "postures named like a rest "
                    "posture, then the hands open", "that it is your robot's rest posture")
    else:
        drafter.say("rest", "[hands_open]", "every joint at zero (clamped), the hands open",
                    "a rest posture with the arms clear of the body, in postures")
    return [*rest, "hands_open"]


def _profile_text(name: str, urdf_text: str, srdf_text: str | None, package_dirs: list[str],
                  content: dict[str, Any], drafter: _Drafter, header: str) -> str:
    lines = [f"# {header}", "# Lines marked 'check' are guesses to look at; "
             "docs/porting.md says how to choose each value.", f"name: {_s(name)}",
             f"description: {_s(content['description'])}", f"urdf: {_s(urdf_text)}"]
    if srdf_text:
        lines.append(f"srdf: {_s(srdf_text)}")
    if package_dirs:
        lines.append(f"package_dirs: {_strs(package_dirs)}")

    def comments(key: str) -> None:
        for c in drafter.comments.get(key, []):
            lines.append(f"# {c}")

    comments("base")
    base = content["base"]
    lines.append("base:")
    lines.append(f"  type: {base['type']}")
    if "locked" in base:
        lines.append(f"  locked: {_strs(base['locked'])}")
        lines.append(f"  standing: {_s(base['standing'])}")
    if "soles" in base:
        lines.append(f"  soles: {_strs(base['soles'])}")
    if "height" in base:
        lines.append(f"  height: {base['height']:g}")
    lines.append('  front: "+x"                       # the root\'s axis the robot faces along')
    if content["torso"]:
        comments("torso")
        lines.append(f"torso: {_s(content['torso'])}")
    if content["head"]:
        comments("head")
        h = content["head"]
        lines += ["head:", f"  group: {_s(h['group'])}", f"  view_frame: {_s(h['view_frame'])}",
                  f"  view_axis: {_vec(h['view_axis'])}"]
    if drafter.groups:
        lines.append("groups:")
        for gname, joints in drafter.groups.items():
            lines.append(f"  {_s(gname)}: {_strs(joints)}")
    comments("hands")
    lines.append("hands:")
    for side, spec in content["hands"].items():
        lines.append(f"  {side}:")
        lines.append(f"    arm: {_s(spec['arm'])}")
        g = spec["grasp_frame"]
        if isinstance(g, str):
            lines.append(f"    grasp_frame: {_s(g)}")
        else:
            lines.append(f"    grasp_frame: {{name: {_s(g['name'])}, parent: {_s(g['parent'])}, "
                         f"xyz: {_vec(g['xyz'])}}}")
        lines.append(f"    approach_axis: {_vec(spec['approach_axis'])}")
        if spec["fingers"]:
            lines.append("    fingers:")
            for joint, (o, c) in spec["fingers"].items():
                lines.append(f"      {_s(joint)}: {{open: {_n(o)}, closed: {_n(c)}}}")
        else:
            lines.append("    fingers: {}")
    if drafter.postures:
        lines.append("postures:")
        for pname, values in drafter.postures.items():
            lines.append(f"  {_s(pname)}:")
            for joint, v in values.items():
                lines.append(f"    {_s(joint)}: {_n(v)}")
    comments("rest")
    lines.append(f"rest: {_strs(content['rest'])}")
    if drafter.locked:
        comments("locked_joints")
        lines.append("locked_joints:")
        for joint, v in drafter.locked.items():
            lines.append(f"  {_s(joint)}: {_n(v)}")
    if content["velocity_limits"]:
        comments("velocity_limits")
        lines.append("velocity_limits:")
        for joint, v in content["velocity_limits"].items():
            lines.append(f"  {_s(joint)}: {_n(v)}")
    return "\n".join(lines) + "\n"


def _write_whole(path: Path, write: Any) -> None:
    """Write ``path`` through a temporary file in its directory, renamed when complete."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(Path(tmp))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def port(urdf: str | Path, output: str | Path, *, srdf: str | Path | None = None,
         package_dirs: Sequence[str] = (), name: str | None = None, samples: int = 10000,
         seed: int = 0, force: bool = False) -> PortResult:
    """Draft a profile for the robot of ``urdf`` at ``output`` (see the module docstring).

    Raises:
        RobotDescriptionError: the URDF, the SRDF or an argument cannot be used; nothing is
            written then.
    """
    from taskmatrix.robot import srdf_gen
    from taskmatrix.robot.profile import example_robot_data_share

    urdf_path = str(Path(urdf).resolve())
    out = Path(output)
    if out.suffix not in (".yaml", ".yml"):
        raise RobotDescriptionError(f"'{out}' is not a .yaml file: the profile is YAML",
                                    field="-o")
    if not out.parent.resolve().is_dir():
        raise RobotDescriptionError(f"directory '{out.parent}' does not exist", field="-o")
    if samples < 1:
        raise RobotDescriptionError(f"must be at least 1, got {samples}", field="--samples")
    out = out.resolve()
    guesses: list[Guess] = []
    read_urdf(urdf_path)  # the URDF's own problems first, as one line each
    dirs = _find_package_dirs(urdf_path, package_dirs, guesses)
    all_dirs = [str(out.parent), *dirs, str(example_robot_data_share())]
    mdl = _Model(urdf_path, all_dirs)
    given = read_srdf(str(Path(srdf).resolve())) if srdf is not None else None
    write_srdf_path: Path | None = None
    if given is None or not given.disabled_pairs:
        write_srdf_path = out.with_suffix(".srdf")
        if given is not None and Path(given.path).resolve() == write_srdf_path:
            write_srdf_path = out.with_name(f"{out.stem}_collisions.srdf")
    for target in [out, write_srdf_path]:
        if target is not None and target.exists() and not force:
            raise RobotDescriptionError(f"'{target}' exists; pass --force to replace it",
                                        field="-o")

    drafter = _Drafter(mdl, given)
    drafter.guesses = guesses
    content = drafter.draft()
    locked_names = set(drafter.locked)
    for g in content["base"].get("locked", []):
        locked_names |= set(drafter.groups.get(g, drafter.sets.get(g, frozenset())))
    content["rest"] = _rest(drafter, content, locked_names)
    velocity: dict[str, float] = {}
    m = mdl.model
    for j in range(1, m.njoints):
        jname = mdl.names[j]
        if jname in locked_names or m.nvs[j] != 1:
            continue
        if float(m.velocityLimit[m.idx_vs[j]]) <= 0:
            velocity[jname] = DEFAULT_VELOCITY["prismatic" if mdl.urdf_type(j) == "prismatic"
                                               else "revolute"]
    if velocity:
        drafter.say("velocity_limits", f"{len(velocity)} joints at "
                    f"{', '.join(sorted({_n(v) for v in velocity.values()}))}",
                    "the URDF gives them no velocity limit", "their real limits")
    content["velocity_limits"] = velocity
    robot_name = name or _name(mdl.urdf.robot_name or Path(urdf_path).stem)
    content["description"] = f"{mdl.urdf.robot_name or robot_name}, drafted by taskmatrix " \
        f"port from {Path(urdf_path).name}"

    # the SRDF: given, or computed (whole, before anything is written)
    srdf_for_profile: str | None = None
    srdf_written = False
    pending: list[tuple[Path, Any]] = []
    if write_srdf_path is not None:
        matrix = srdf_gen.collision_matrix(mdl.scm, samples=samples, seed=seed)
        c = matrix.counts
        comment = (f"Disabled pairs generated by taskmatrix port (srdf_gen) from "
                   f"{Path(urdf_path).name}: {samples} samples, seed {seed}. Disabled pairs: "
                   f"{c['Adjacent']} Adjacent, {c['Default']} Default, {c['Never']} Never; "
                   f"{c['enabled']} pairs stay checked.")
        target_srdf = write_srdf_path
        if given is not None:
            source = given.path

            def write(p: Path) -> None:
                srdf_gen.extend_srdf(source, p, matrix.disabled, comment=comment)
            why = f"{Path(given.path).name} disables no collision pairs: a copy with them"
        else:
            def write(p: Path) -> None:
                srdf_gen.write_srdf(p, mdl.urdf.robot_name or robot_name, {}, {},
                                    matrix.disabled, comment=comment)
            why = "no SRDF given: the disabled collision pairs only"
        pending.append((target_srdf, write))
        srdf_for_profile = target_srdf.name
        srdf_written = True
        guesses.append(Guess("srdf", str(target_srdf), f"{why}, from {samples} random "
                             f"configurations ({c['Never']} pairs never in collision, "
                             f"{c['enabled']} kept checked, {matrix.seconds:.1f} s)",
                             "more samples make fewer wrong 'Never' pairs: python -m "
                             "taskmatrix.robot.srdf_gen ... --samples 1000000"))
    elif given is not None:
        srdf_for_profile = _profile_path_text(given.path, out.parent)

    header = (f"Drafted by taskmatrix port from {Path(urdf_path).name}"
              + (f" and {Path(given.path).name}" if given is not None else "") + ".")
    text = _profile_text(robot_name, _profile_path_text(urdf_path, out.parent),
                         srdf_for_profile, [os.path.relpath(d, out.parent) for d in dirs],
                         content, drafter, header)
    pending.append((out, lambda p: p.write_text(text, encoding="utf-8")))

    written: list[Path] = []
    try:
        for target, write in pending:
            try:
                _write_whole(target, write)
            except OSError as exc:
                raise RobotDescriptionError(f"cannot be written: {exc.strerror or exc}",
                                            file=target) from exc
            written.append(target)
    except BaseException:  # nothing half done: the files written before go too
        for target in written:
            target.unlink(missing_ok=True)
        raise
    result = PortResult(profile=str(out), srdf=str(write_srdf_path) if srdf_written else
                        (given.path if given else None), srdf_written=srdf_written,
                        guesses=guesses)
    _check_draft(result)
    return result


def _check_draft(result: PortResult) -> None:
    """Load the draft as ``taskmatrix check`` does; note the outcome and rest collisions."""
    import pinocchio as pin

    from taskmatrix.errors import InputError
    from taskmatrix.robot.model import Robot
    from taskmatrix.robot.profile import load_profile

    try:
        robot = Robot(load_profile(result.profile))
    except InputError as exc:
        result.loads, result.error = False, str(exc)
        return
    result.loads = True
    result.warnings = list(robot.warnings)
    data = robot.model.createData()
    gdata = pin.GeometryData(robot.collision_model)
    pin.computeCollisions(robot.model, data, robot.collision_model, gdata, robot.q_rest, False)
    pairs = []
    for p, r in zip(robot.collision_model.collisionPairs, gdata.collisionResults, strict=True):
        if r.isCollision():
            pair = (robot.geometry_links[p.first], robot.geometry_links[p.second])
            if pair not in pairs:
                pairs.append(pair)
    result.rest_collisions = pairs
