"""A robot built from URDF + SRDF + profile: the Pinocchio model tasks never see.

What the loader does, in order:

1. Builds the Pinocchio model from the URDF. A ``planar`` base gets a root joint named
   ``base`` made of x and y translations and a yaw rotation (three configuration entries
   ``base_x``, ``base_y``, ``base_yaw``): walking is abstracted as the paper's kinematic Asimo
   turned on its base. A ``fixed`` base gets a root joint named ``mount`` (x, y and z
   translations and a yaw: ``mount_x``, ``mount_y``, ``mount_z``, ``mount_yaw``) that holds
   where the scene puts it: no group contains it and no task drives it, so one model serves
   every scene. The root link is turned about z under that joint so that the profile's
   ``base.front`` lies along the joint's +x: a yaw (``base_yaw``, ``mount_yaw``, a
   placement's, a walk's) is the heading of the robot's front.
   A continuous joint (Pinocchio's two entries, cos and sin) is built as the revolute joint
   about the same axis, with limits -inf and inf: one entry, its angle
   (:func:`continuous_as_revolute`; docs/architecture.md, "continuous joints").
2. Holds the profile's ``locked`` groups or joints (a humanoid's legs) at the ``standing``
   posture and removes them from the configuration (``pinocchio.buildReducedModel``), then
   raises a planar base so that the ``soles`` touch the floor (z = 0); ``base.height``, when
   given, is the root's height instead (for a fixed base, the mounting height that
   ``mount_z`` starts from).
3. Resolves the SRDF's groups against the kinematic tree, gathers named postures (the SRDF's
   group states, the profile's postures, and ``<side>_hand_open`` / ``<side>_hand_closed`` from
   the finger limits), and builds the rest configuration from the profile's ``rest`` list.
4. Builds the collision model: every pair of geometries, less the SRDF's disabled pairs and
   the pairs that no joint can move relative to each other.

Every frame, joint and group that the profile names must exist; otherwise a
:class:`~taskmatrix.errors.RobotDescriptionError` names the profile field at fault.

SRDFs as MoveIt writes them load as they are:

- a ``virtual_joint`` is the base description when the profile writes no ``base.type``:
  ``planar`` gives a planar base, ``fixed`` a fixed one, and ``floating`` (a humanoid's free
  flyer) a planar base too, since taskmatrix's base moves on the floor or not at all; a
  warning says so. Groups and group states that name the virtual joint load (it is the
  ``base`` joint of a planar base, and nothing on a fixed one).
- Joints (and chain links) that an SRDF group or group state names but the URDF lacks (a
  prefix such as ``baxter/`` the URDF does not use, or joints of another model) are left out,
  with one warning for the whole file that names the groups and the joints and says how to
  fix it. A group the profile *uses* (an arm, the torso, the head, a locked group) must be
  whole: there the same names are an error.
- An SRDF without disabled collision pairs (or no SRDF) gets a warning with the command that
  computes them (:mod:`taskmatrix.robot.srdf_gen`).

Warnings are collected in :attr:`Robot.warnings`; ``taskmatrix check`` prints them.
"""

from __future__ import annotations

import contextlib
import dataclasses
import difflib
import io
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from taskmatrix.errors import RobotDescriptionError
from taskmatrix.robot.profile import FrameSpec, HandSpec, Profile, load_profile
from taskmatrix.robot.srdf import Srdf, read_srdf
from taskmatrix.robot.urdf import read_urdf
from taskmatrix.world.pose import FloatArray, Pose

BASE_JOINT = "base"
BASE_COORDINATES = ("base_x", "base_y", "base_yaw")
MOUNT_JOINT = "mount"
MOUNT_COORDINATES = ("mount_x", "mount_y", "mount_z", "mount_yaw")
"""A fixed base's placement in the scene: configuration entries that no task drives."""
MOUNT_REACH = 1000.0
"""Metres: the mount's position limits (a scene puts it anywhere)."""
FRONT_YAW = {"+x": 0.0, "-x": np.pi, "+y": -np.pi / 2, "-y": np.pi / 2}
"""Radians: the turn about the root's z that brings the profile's ``base.front`` onto +x."""


@dataclass(frozen=True)
class Group:
    """A set of joints moved together: names, configuration and velocity indices."""

    name: str
    joints: tuple[str, ...]
    q_indices: np.ndarray  # shape (k,), int: positions in the configuration vector
    v_indices: np.ndarray  # shape (k,), int: positions in the velocity vector

    @property
    def size(self) -> int:
        """Number of configuration entries."""
        return int(self.q_indices.size)


@dataclass(frozen=True)
class Hand:
    """A hand as tasks know it, resolved against the model."""

    side: str
    arm: Group
    grasp_frame: str
    grasp_frame_id: int
    approach_axis: FloatArray  # shape (3,), unit, in the grasp frame
    fingers: Group
    open: FloatArray  # shape (k,): finger values of the open hand
    closed: FloatArray  # shape (k,): finger values of the closed hand
    parent_joint: int  # Pinocchio joint the grasp frame moves with


@dataclass(frozen=True)
class Head:
    """The head: its group, view frame and view axis (unit, in the view frame)."""

    group: Group
    view_frame: str
    view_frame_id: int
    view_axis: FloatArray


def _lowest_z(geometry: Any, placement: pin.SE3) -> float:
    """The lowest world z of a coal geometry placed at ``placement``."""
    import coal

    R, t = placement.rotation, placement.translation
    if isinstance(geometry, coal.Sphere):
        return float(t[2] - geometry.radius)
    if isinstance(geometry, coal.Box):
        h = geometry.halfSide
        corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1)
                            for sz in (-1, 1)]) * h
        return float(np.min(corners @ R.T[:, 2] + t[2]))
    if isinstance(geometry, coal.Cylinder | coal.Capsule):
        axis_z = abs(R[2, 2]) * geometry.halfLength
        radial = geometry.radius * float(np.hypot(R[2, 0], R[2, 1]))
        if isinstance(geometry, coal.Capsule):
            radial = geometry.radius
        return float(t[2] - axis_z - radial)
    if hasattr(geometry, "vertices"):
        v = np.asarray(geometry.vertices())
        return float(np.min(v @ R.T[:, 2] + t[2]))
    aabb = geometry.aabb_local
    return float(t[2] - np.linalg.norm(aabb.max_ - aabb.min_) / 2)


def continuous_as_revolute(urdf: str | os.PathLike[str]) -> tuple[str | None, list[str]]:
    """The URDF's text with its continuous joints made revolute, and their names.

    Pinocchio models a continuous joint with two configuration entries (cos, sin) and one
    velocity; taskmatrix keeps one entry per joint, the angle (unbounded: see
    :mod:`taskmatrix.world.angles`), so a continuous joint is loaded as the revolute joint
    about the same axis, whose limits the loader then sets to -inf and inf. The kinematics
    are the same. Without continuous joints, None: the file is loaded as it is.
    """
    import xml.etree.ElementTree as ET

    text = Path(urdf).read_text(encoding="utf-8")
    if "continuous" not in text:
        return None, []
    root = ET.fromstring(text)
    names: list[str] = []
    for joint in root.iter("joint"):
        if joint.get("type") != "continuous":
            continue
        names.append(str(joint.get("name")))
        joint.set("type", "revolute")
        limit = joint.find("limit")
        if limit is None:  # no velocity limit: the profile's velocity_limits must give one
            limit = ET.SubElement(joint, "limit", effort="0", velocity="0")
        limit.set("lower", repr(-np.pi))  # placeholders: the loader makes them infinite
        limit.set("upper", repr(np.pi))
    if not names:
        return None, []
    return ET.tostring(root, encoding="unicode"), names


def pinocchio_quiet() -> contextlib.AbstractContextManager[Any]:
    """Silence the warnings Pinocchio's URDF parser prints on standard output."""
    return contextlib.redirect_stdout(io.StringIO())


class Robot:
    """A robot loaded from its profile: model, collision model, groups, postures, hands, head.

    Use :func:`load_robot` (a bundled name or a profile path) rather than the constructor.
    """

    def __init__(self, profile: Profile) -> None:
        self.name = profile.name
        self.warnings: list[str] = []
        self.srdf: Srdf | None = read_srdf(profile.srdf) if profile.srdf else None
        # what SRDF groups and group states name that the URDF lacks: (kind, name) -> names
        self._missing: dict[tuple[str, str], list[str]] = {}
        self._profile_groups = set(profile.groups)
        if profile.groups:  # groups written in the profile add to (or replace) the SRDF's
            if self.srdf is None:
                self.srdf = Srdf(path=profile.path, robot_name=profile.name)
            self.srdf.groups.update(profile.groups)
        self.profile = profile = self._base_from_srdf(profile)
        full, full_collision = self._build_full_model()
        self._full_joint_names = [str(n) for n in full.names]
        postures_full = self._gather_postures(full)
        locked_ids, q_ref = self._locked_joints(full, postures_full)
        if profile.base.type == "planar":
            height = self._standing_height(full, q_ref, full_collision)
            full.jointPlacements[1] = pin.SE3(np.eye(3), np.array([0.0, 0.0, height]))
            self.standing_height = height
        else:  # the mounting height: mount_z's value where a scene gives none
            self.standing_height = profile.base.height or 0.0
        self.locked_values = {
            self._full_joint_names[j]: float(q_ref[full.joints[j].idx_q]) for j in locked_ids
        }
        if locked_ids:
            model, geoms = pin.buildReducedModel(full, [full_collision], locked_ids, q_ref)
            collision = geoms[0]
        else:
            model, collision = full, full_collision
        self.model: pin.Model = model
        self.collision_model: pin.GeometryModel = collision
        self._check_joints()
        self._set_velocity_limits()
        self._set_base_limits()
        self.acceleration_limits = self._acceleration_limits()
        self.coordinate_names = self._coordinate_names()
        self.continuous = np.array([n in self.continuous_joints for n in self.coordinate_names],
                                   dtype=bool)
        """Per configuration entry (nq,): whether it is a continuous joint's angle."""
        self._add_profile_frames()
        self.groups = self._resolve_groups()
        for name in profile.groups:  # the profile's own groups are whole, or an error
            self._require_whole(name, f"groups.{name}")
        self.hands = {side: self._hand(spec) for side, spec in profile.hands.items()}
        self._add_role_groups()
        self.head = self._head()
        self.postures = self._postures(postures_full)
        self.q_rest = self.configuration(*profile.rest) if profile.rest else self.q_neutral
        self._setup_collision_pairs()
        self._warn_missing()
        self._warn_no_disabled_pairs()
        self._warn_below_floor()

    # ---------------------------------------------------------------------------------------
    # construction
    def _base_from_srdf(self, profile: Profile) -> Profile:
        """The profile, with its base type from the SRDF's virtual joint if it writes none."""
        if self.srdf is None or not self.srdf.virtual_joints:
            return profile
        joint = self.srdf.virtual_joints[0]
        where = f"{self.srdf.path}: virtual joint '{joint.name}' ({joint.type})"
        reading = "fixed" if joint.type == "fixed" else "planar"
        if profile.base.type_given:
            if profile.base.type != reading:
                self.warnings.append(f"{where}: the profile's base type "
                                     f"'{profile.base.type}' is used instead")
            return profile
        if joint.type == "floating":
            self.warnings.append(
                f"{where}: read as a planar base (x, y and yaw on the floor, walking "
                "abstracted), as taskmatrix's base is planar or fixed; write base.type in "
                "the profile to choose")
        return dataclasses.replace(profile, base=dataclasses.replace(profile.base,
                                                                      type=reading))

    def _build_full_model(self) -> tuple[pin.Model, pin.GeometryModel]:
        urdf = self.profile.urdf
        read_urdf(urdf)  # a clear line for what Pinocchio's parser would only call invalid
        try:
            with pinocchio_quiet():
                xml, continuous = continuous_as_revolute(urdf)
                root = pin.JointModelComposite()
                root.addJoint(pin.JointModelPX())
                root.addJoint(pin.JointModelPY())
                if self.profile.base.type == "planar":
                    root.addJoint(pin.JointModelRZ())
                    model = (pin.buildModelFromUrdf(urdf, root, BASE_JOINT) if xml is None
                             else pin.buildModelFromXML(xml, root, BASE_JOINT))
                else:
                    root.addJoint(pin.JointModelPZ())
                    root.addJoint(pin.JointModelRZ())
                    model = (pin.buildModelFromUrdf(urdf, root, MOUNT_JOINT) if xml is None
                             else pin.buildModelFromXML(xml, root, MOUNT_JOINT))
                self._face_front(model)
                collision = pin.buildGeomFromUrdf(
                    model, urdf, pin.GeometryType.COLLISION,
                    package_dirs=list(self.profile.package_dirs),
                )
        except (ValueError, RuntimeError) as exc:
            raise RobotDescriptionError(f"the URDF cannot be loaded: {exc}", file=urdf) from exc
        for name in continuous:  # revolute joints without limits
            if model.existJointName(name):
                iq = model.joints[model.getJointId(name)].idx_q
                model.lowerPositionLimit[iq] = -np.inf
                model.upperPositionLimit[iq] = np.inf
        self.continuous_joints: tuple[str, ...] = tuple(continuous)
        return model, collision

    def _face_front(self, model: pin.Model) -> None:
        """Turn the root link about z under the root joint, its ``base.front`` onto +x.

        Everything the root joint carries directly (its child joints, the frames on it, its
        inertia) is turned; the geometry, built afterwards from the frames, follows.
        """
        yaw = FRONT_YAW[self.profile.base.front]
        if yaw == 0.0:
            return
        c, s = float(np.cos(yaw)), float(np.sin(yaw))
        turn = pin.SE3(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), np.zeros(3))
        for j in range(2, model.njoints):
            if model.parents[j] == 1:
                model.jointPlacements[j] = turn * model.jointPlacements[j]
        root = str(model.names[1])
        for frame in model.frames:  # not the root joint's own frame: its +x is the heading
            if frame.parentJoint == 1 and not (frame.type == pin.FrameType.JOINT
                                               and frame.name == root):
                frame.placement = turn * frame.placement
        model.inertias[1] = model.inertias[1].se3Action(turn)

    def _fail(self, field: str, message: str) -> RobotDescriptionError:
        return RobotDescriptionError(message, file=self.profile.path, field=field)

    def _no_frame(self, field: str, name: str, model: pin.Model | None = None
                  ) -> RobotDescriptionError:
        """A profile field names a frame the URDF lacks: say so, with the nearest names."""
        frames = [str(f.name) for f in (model or self.model).frames
                  if f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME)]
        close = difflib.get_close_matches(name, frames, n=1)
        hint = f"did you mean '{close[0]}'?" if close else "name a link or a frame of the URDF"
        return self._fail(field, f"frame '{name}' is not in the URDF ({self.profile.urdf}); "
                                 f"{hint}")

    def _gather_postures(self, full: pin.Model) -> dict[str, dict[str, float]]:
        """Named postures over the full model's joints: SRDF states, then the profile's."""
        out: dict[str, dict[str, float]] = {}
        names = set(self._full_joint_names)
        if self.srdf is not None:
            virtual = self.srdf.virtual_joint_names
            for state in self.srdf.states.values():
                values: dict[str, float] = {}
                for joint, vals in state.values.items():
                    if joint not in names:
                        # SRDFs in the wild name joints their URDF lacks (Romeo's names toe
                        # joints, Baxter's a prefix), and a root pose (the virtual joint's,
                        # or a free flyer's 7 values) is not used: noted, left out.
                        if joint not in virtual and len(vals) != 7:
                            self._note_missing("group state", state.name, joint)
                        continue
                    if len(vals) == 1:
                        values[joint] = vals[0]
                out[state.name] = values
        for pname, values in self.profile.postures.items():
            for joint in values:
                if joint not in names:
                    raise self._fail(f"postures.{pname}.{joint}",
                                     f"joint '{joint}' is not in the URDF")
            out[pname] = dict(values)
        for side, hand in self.profile.hands.items():
            for f in hand.fingers:
                if f.joint not in names:
                    raise self._fail(f"hands.{side}.fingers.{f.joint}",
                                     f"joint '{f.joint}' is not in the URDF")
            out[f"{side}_hand_open"] = {f.joint: f.open for f in hand.fingers}
            out[f"{side}_hand_closed"] = {f.joint: f.closed for f in hand.fingers}
        if self.profile.hands:
            out["hands_open"] = {k: v for s in self.profile.hands
                                 for k, v in out[f"{s}_hand_open"].items()}
            out["hands_closed"] = {k: v for s in self.profile.hands
                                   for k, v in out[f"{s}_hand_closed"].items()}
        return out

    def _group_joint_names(self, model: pin.Model, group: str, field: str,
                           seen: frozenset[str] = frozenset()) -> list[str]:
        """The joints of an SRDF group, in model order, against ``model``."""
        if self.srdf is None or group not in self.srdf.groups:
            known = ", ".join(sorted(self.srdf.groups)) if self.srdf else "none (no SRDF)"
            raise self._fail(field, f"no group '{group}' in the SRDF; known groups: {known}")
        if group in seen:
            raise RobotDescriptionError(f"group '{group}' contains itself",
                                        file=self.srdf.path)
        g = self.srdf.groups[group]
        names: list[str] = []
        model_names = [str(n) for n in model.names]
        virtual = self.srdf.virtual_joint_names
        for j in g.joints:
            if j in virtual:  # the base: the planar base's joint, nothing on a fixed base
                if model.existJointName(BASE_JOINT):
                    names.append(BASE_JOINT)
            elif model.existJointName(j):
                names.append(j)
            elif not model.existFrame(j):  # fixed joints are frames in Pinocchio
                self._note_missing("group", group, j)
        for base_link, tip_link in g.chains:
            missing = [link for link in (base_link, tip_link) if not model.existFrame(link)]
            for link in missing:
                self._note_missing("group", group, link)
            if missing:
                continue
            base_joint = model.frames[model.getFrameId(base_link)].parentJoint
            j = model.frames[model.getFrameId(tip_link)].parentJoint
            chain = []
            while j != base_joint and j != 0:
                chain.append(model_names[j])
                j = model.parents[j]
            names.extend(reversed(chain))
        for sub in g.subgroups:
            names.extend(self._group_joint_names(model, sub, field, seen | {group}))
        order = {n: i for i, n in enumerate(model_names)}
        return sorted(set(names), key=lambda n: order[n])

    def _note_missing(self, kind: str, name: str, joint: str) -> None:
        names = self._missing.setdefault((kind, name), [])
        if joint not in names:
            names.append(joint)

    def _group_closure(self, group: str) -> list[str]:
        """``group`` and the groups it contains, each once."""
        out: list[str] = []
        todo = [group]
        while todo:
            g = todo.pop()
            if g in out or self.srdf is None or g not in self.srdf.groups:
                continue
            out.append(g)
            todo.extend(self.srdf.groups[g].subgroups)
        return out

    def _missing_fix(self, names: Sequence[str]) -> str:
        """How to mend names the URDF lacks: drop a prefix they share, or drop them."""
        known = {n for n in self._full_joint_names[1:] if n != BASE_JOINT}
        prefixes = {next((n[:i] for i in range(1, len(n)) if n[i:] in known), None)
                    for n in names}
        if len(prefixes) == 1 and None not in prefixes:
            return (f"the URDF names them without the prefix '{prefixes.pop()}': remove it "
                    "from the SRDF, or write the groups in the profile's 'groups'")
        return ("remove them from the SRDF (it may be for another model of the robot), or "
                "write the groups and postures needed in the profile's 'groups' and 'postures'")

    def _require_whole(self, group: str, field: str) -> None:
        """A group the profile uses must not name joints or links the URDF lacks."""
        for g in self._group_closure(group):
            missing = self._missing.get(("group", g), [])
            if not missing:
                continue
            if g in self._profile_groups:
                raise self._fail(f"groups.{g}", f"names {', '.join(missing)}, which the URDF "
                                 "lacks; write the URDF's joint and link names")
            assert self.srdf is not None
            raise RobotDescriptionError(
                f"group '{g}' names {', '.join(missing)}, which the URDF lacks, and the "
                f"profile's {field} uses it; {self._missing_fix(missing)}",
                file=self.srdf.path, field=f"group[{g}]")

    def _warn_missing(self) -> None:
        """One warning for all the names the SRDF's groups and states have and the URDF lacks."""
        if not self._missing or self.srdf is None:
            return
        by_names: dict[tuple[str, ...], list[str]] = {}
        for (kind, name), joints in self._missing.items():
            if kind == "group" and name in self._profile_groups:
                continue
            by_names.setdefault(tuple(joints), []).append(f"{kind} '{name}'")
        if not by_names:
            return
        parts = [f"{' and '.join(owners)} name{'s' if len(owners) == 1 else ''} "
                 f"{', '.join(names)}" for names, owners in by_names.items()]
        every = [n for names in by_names for n in names]
        self.warnings.append(
            f"{self.srdf.path}: {'; '.join(parts)}, which the URDF lacks: left out. "
            f"To fix: {self._missing_fix(list(dict.fromkeys(every)))}")

    BELOW_FLOOR = 0.05
    """Metres: geometry this far under the floor at rest gets a warning (a pedestal)."""

    def _warn_below_floor(self) -> None:
        """A warning when the robot at rest, its root at its height, reaches under the floor
        (a pedestal robot placed by its root, with no mounting height given).
        """
        q = self.with_base(self.q_rest, Pose.identity())
        data, gdata = self.model.createData(), pin.GeometryData(self.collision_model)
        pin.updateGeometryPlacements(self.model, data, self.collision_model, gdata, q)
        objects = self.collision_model.geometryObjects
        if not len(objects):
            return
        lowest, i = min((_lowest_z(g.geometry, gdata.oMg[i]), i) for i, g in enumerate(objects))
        if lowest >= -self.BELOW_FLOOR:
            return
        link = self.geometry_links[i]
        up = self.standing_height
        if self.profile.base.type == "fixed":
            how = (f"give base.height, the root's height above the floor ({up - lowest:.2f} "
                   "puts the lowest point on it), or a placement's z")
        else:
            how = "name the soles (base.soles) or give base.height"
        self.warnings.append(
            f"{self.profile.path}: base: at rest the robot reaches {-lowest:.2f} m under the "
            f"floor ({link}) with its root {up:.2f} m above it: {how}")

    def _warn_no_disabled_pairs(self) -> None:
        """A warning, with the command that computes them, when no pair is disabled."""
        profile = self.profile
        if profile.srdf is not None and self.srdf is not None and self.srdf.disabled_pairs:
            return
        here = Path(profile.path).parent
        dirs = " ".join(f"--package-dir {d}" for d in dict.fromkeys(profile.package_dirs))
        if profile.srdf is None:
            what, extend = "the profile names no SRDF", ""
            out = here / f"{Path(profile.path).stem}.srdf"
        else:
            what, extend = f"{profile.srdf} has no disabled collision pairs", \
                f" --extend {profile.srdf}"
            out = here / f"{Path(profile.srdf).stem}_collisions.srdf"
        self.warnings.append(
            f"{what}: every pair of links is checked for collision, touching neighbours "
            f"too. Compute the pairs to disable: python -m taskmatrix.robot.srdf_gen "
            f"{profile.urdf} {dirs}{extend} --samples 100000 -o {out} and name that file in "
            f"the profile's 'srdf'")

    def _locked_joints(self, full: pin.Model, postures: dict[str, dict[str, float]]
                       ) -> tuple[list[int], np.ndarray]:
        spec = self.profile.base
        q_ref = pin.neutral(full)
        locked: set[str] = set()
        for entry in spec.locked:
            if full.existJointName(entry):
                locked.add(entry)
            else:
                locked.update(self._group_joint_names(full, entry, "base.locked"))
                self._require_whole(entry, "base.locked")
        for joint in self.profile.locked_joints:
            if not full.existJointName(joint):
                raise self._fail(f"locked_joints.{joint}", f"joint '{joint}' is not in the URDF")
            locked.add(joint)
        if spec.standing is not None:
            if spec.standing not in postures:
                raise self._fail("base.standing", f"no posture '{spec.standing}'; known: "
                                 f"{', '.join(sorted(postures))}")
            self._apply(full, q_ref, postures[spec.standing])
        self._apply(full, q_ref, self.profile.locked_joints)
        locked.discard(BASE_JOINT)
        locked.discard(MOUNT_JOINT)
        ids = sorted(full.getJointId(n) for n in locked)
        return ids, q_ref

    @staticmethod
    def _apply(model: pin.Model, q: np.ndarray, values: dict[str, float]) -> None:
        for joint, value in values.items():
            if model.existJointName(joint):
                jm = model.joints[model.getJointId(joint)]
                if jm.nq == 1:
                    q[jm.idx_q] = value

    def _standing_height(self, full: pin.Model, q_ref: np.ndarray,
                         collision: pin.GeometryModel) -> float:
        """Base height that puts the soles on the floor (z = 0).

        With ``soles`` frames named, their lowest origin; without, and with locked joints,
        the lowest point of the collision geometry (the feet); else 0 (the URDF's root is on
        the floor already, as a mobile base's ``base_footprint`` is).
        """
        spec = self.profile.base
        if spec.height is not None:
            return spec.height
        data = full.createData()
        pin.framesForwardKinematics(full, data, q_ref)
        if not spec.soles:
            if not spec.locked:
                return 0.0
            gdata = pin.GeometryData(collision)
            pin.updateGeometryPlacements(full, data, collision, gdata, q_ref)
            return -min(_lowest_z(g.geometry, gdata.oMg[i])
                        for i, g in enumerate(collision.geometryObjects))
        zs = []
        for sole in spec.soles:
            if not full.existFrame(sole):
                raise self._no_frame("base.soles", sole, full)
            zs.append(float(data.oMf[full.getFrameId(sole)].translation[2]))
        return -min(zs)

    def _check_joints(self) -> None:
        for j in range(1, self.model.njoints):
            name = str(self.model.names[j])
            jm = self.model.joints[j]
            if name in (BASE_JOINT, MOUNT_JOINT):
                continue
            if jm.nq != 1 or jm.nv != 1:
                raise self._fail(
                    "locked_joints",
                    f"joint '{name}' ({jm.shortname()}) has {jm.nq} configuration entries; "
                    "only one-degree-of-freedom joints are driven: lock it in 'locked_joints'",
                )

    def _set_velocity_limits(self) -> None:
        for joint, limit in self.profile.velocity_limits.items():
            if not self.model.existJointName(joint):
                raise self._fail(f"velocity_limits.{joint}",
                                 f"joint '{joint}' is not a driven joint of the model")
            self.model.velocityLimit[self.model.joints[self.model.getJointId(joint)].idx_v] = limit
        for j in range(1, self.model.njoints):
            jm = self.model.joints[j]
            vel = self.model.velocityLimit[jm.idx_v : jm.idx_v + jm.nv]
            if np.any(vel <= 0):
                raise self._fail(
                    "velocity_limits",
                    f"joint '{self.model.names[j]}' has no velocity limit in the URDF; "
                    "give one in 'velocity_limits'",
                )

    DEFAULT_ACCELERATION = 4.0  # rad/s^2 or m/s^2, when neither URDF nor profile gives one

    def _acceleration_limits(self) -> np.ndarray:
        """Acceleration limits, shape (nv,): the profile's per joint, else its ``default``."""
        limits = self.profile.acceleration_limits
        default = limits.get("default", self.DEFAULT_ACCELERATION)
        out = np.full(self.model.nv, default)
        for joint, value in limits.items():
            if joint == "default":
                continue
            if not self.model.existJointName(joint):
                raise self._fail(f"acceleration_limits.{joint}",
                                 f"joint '{joint}' is not a driven joint of the model")
            out[self.model.joints[self.model.getJointId(joint)].idx_v] = value
        return out

    def _set_base_limits(self) -> None:
        if self.profile.base.type != "planar":  # the mount: anywhere a scene puts it
            self.model.lowerPositionLimit[:4] = [-MOUNT_REACH, -MOUNT_REACH, -MOUNT_REACH,
                                                 -2 * np.pi]
            self.model.upperPositionLimit[:4] = [MOUNT_REACH, MOUNT_REACH, MOUNT_REACH,
                                                 2 * np.pi]
            self.model.velocityLimit[:4] = 0.0
            return
        lim = self.profile.base.xy_limit
        self.model.lowerPositionLimit[:3] = [-lim, -lim, -2 * np.pi]
        self.model.upperPositionLimit[:3] = [lim, lim, 2 * np.pi]
        self.model.velocityLimit[:3] = [1.0, 1.0, 1.5]

    def _coordinate_names(self) -> list[str]:
        names: list[str] = []
        for j in range(1, self.model.njoints):
            name = str(self.model.names[j])
            names.extend(BASE_COORDINATES if name == BASE_JOINT
                         else MOUNT_COORDINATES if name == MOUNT_JOINT else [name])
        return names

    def _add_profile_frames(self) -> None:
        specs: list[tuple[str, FrameSpec]] = [
            (f"hands.{s}.grasp_frame", h.grasp_frame) for s, h in self.profile.hands.items()
        ]
        if self.profile.head is not None:
            specs.append(("head.view_frame", self.profile.head.view_frame))
        for field, spec in specs:
            if spec.parent is None:
                if not self.model.existFrame(spec.name):
                    raise self._no_frame(field, spec.name)
                continue
            if not self.model.existFrame(spec.parent):
                raise self._no_frame(f"{field}.parent", spec.parent)
            if self.model.existFrame(spec.name):
                raise self._fail(f"{field}.name", f"frame '{spec.name}' already exists")
            parent_id = self.model.getFrameId(spec.parent)
            parent = self.model.frames[parent_id]
            T = parent.placement * pin.SE3(spec.T_parent_frame.rotation,
                                           spec.T_parent_frame.translation)
            self.model.addFrame(pin.Frame(spec.name, parent.parentJoint, parent_id, T,
                                          pin.FrameType.OP_FRAME))

    def _make_group(self, name: str, joints: Sequence[str]) -> Group:
        q_idx: list[int] = []
        v_idx: list[int] = []
        names: list[str] = []
        for j in joints:
            jm = self.model.joints[self.model.getJointId(j)]
            q_idx.extend(range(jm.idx_q, jm.idx_q + jm.nq))
            v_idx.extend(range(jm.idx_v, jm.idx_v + jm.nv))
            names.extend(BASE_COORDINATES if j == BASE_JOINT else [j])
        return Group(name, tuple(names), np.array(q_idx, dtype=int), np.array(v_idx, dtype=int))

    def _resolve_groups(self) -> dict[str, Group]:
        groups: dict[str, Group] = {}
        if self.srdf is not None:
            for gname in self.srdf.groups:
                joints = [j for j in self._group_joint_names(self.model, gname, "srdf")
                          if j != BASE_JOINT]
                if joints:
                    groups[gname] = self._make_group(gname, joints)
        if self.profile.base.type == "planar":
            groups["base"] = self._make_group("base", [BASE_JOINT])
        driven = [str(n) for n in self.model.names[1:] if n != MOUNT_JOINT]
        groups["all"] = self._make_group("all", driven)
        return groups

    def group(self, name: str) -> Group:
        """The group ``name``; an unknown name raises RobotDescriptionError listing the known."""
        if name not in self.groups:
            raise RobotDescriptionError(
                f"robot '{self.name}' has no group '{name}'; known: "
                f"{', '.join(sorted(self.groups))}")
        return self.groups[name]

    def combine(self, name: str, groups: Iterable[str]) -> Group:
        """A group made of several groups (e.g. ``base`` + ``torso`` + ``r_arm``)."""
        joints: list[str] = []
        for g in groups:
            for j in self.group(g).joints:
                jn = BASE_JOINT if j in BASE_COORDINATES else j
                if jn not in joints:
                    joints.append(jn)
        return self._make_group(name, joints)

    def _hand(self, spec: HandSpec) -> Hand:
        field = f"hands.{spec.side}"
        self._require_whole(spec.arm, f"{field}.arm")
        if spec.arm not in self.groups:
            raise self._fail(f"{field}.arm", f"no group '{spec.arm}' with driven joints; known: "
                             f"{', '.join(sorted(self.groups))}")
        finger_joints = []
        for f in spec.fingers:
            if not self.model.existJointName(f.joint):
                raise self._fail(f"{field}.fingers.{f.joint}",
                                 f"joint '{f.joint}' is locked or not driven")
            finger_joints.append(f.joint)
        frame_id = self.model.getFrameId(spec.grasp_frame.name)
        return Hand(
            side=spec.side,
            arm=self.groups[spec.arm],
            grasp_frame=spec.grasp_frame.name,
            grasp_frame_id=frame_id,
            approach_axis=spec.approach_axis,
            fingers=self._make_group(f"{spec.side}_fingers", finger_joints),
            open=np.array([f.open for f in spec.fingers]),
            closed=np.array([f.closed for f in spec.fingers]),
            parent_joint=int(self.model.frames[frame_id].parentJoint),
        )

    def _add_role_groups(self) -> None:
        """Groups by role, the same names on every robot.

        ``<side>_arm_torso`` (the arm, with the torso when the profile names one) and
        ``<side>_fingers``.
        """
        torso = self.profile.torso
        if torso is not None:
            self._require_whole(torso, "torso")
        if torso is not None and torso not in self.groups:
            raise self._fail("torso", f"no group '{torso}' with driven joints; known: "
                             f"{', '.join(sorted(self.groups))}")
        for side, hand in self.hands.items():
            parts = ([torso] if torso else []) + [hand.arm.name]
            self.groups[f"{side}_arm_torso"] = self.combine(f"{side}_arm_torso", parts)
            self.groups[hand.fingers.name] = hand.fingers

    def _head(self) -> Head | None:
        spec = self.profile.head
        if spec is None:
            return None
        self._require_whole(spec.group, "head.group")
        if spec.group not in self.groups:
            raise self._fail("head.group", f"no group '{spec.group}' with driven joints; known: "
                             f"{', '.join(sorted(self.groups))}")
        return Head(self.groups[spec.group], spec.view_frame.name,
                    self.model.getFrameId(spec.view_frame.name), spec.view_axis)

    def _postures(self, full_postures: dict[str, dict[str, float]]) -> dict[str, dict[str, float]]:
        out = {}
        hand_postures = {f"{s}_hand_{w}" for s in self.hands for w in ("open", "closed")}
        hand_postures |= {"hands_open", "hands_closed"} if self.hands else set()
        for name, values in full_postures.items():
            kept = {j: v for j, v in values.items() if self.model.existJointName(j)}
            if kept or name in hand_postures:  # a hand without fingers: its postures set none
                out[name] = kept
        for name in self.profile.rest:
            if name in full_postures and name not in out:
                raise self._fail("rest", f"posture '{name}' sets only joints the base holds "
                                 "still (base.locked, locked_joints): they are at it already; "
                                 "leave it out of 'rest'")
            if name not in out:
                raise self._fail("rest", f"no posture '{name}'; known: {', '.join(sorted(out))}")
        return out

    def _setup_collision_pairs(self) -> None:
        cm = self.collision_model
        cm.addAllCollisionPairs()
        link_of = [str(self.model.frames[g.parentFrame].name) for g in cm.geometryObjects]
        disabled: set[frozenset[str]] = set()
        if self.srdf is not None:
            disabled = {frozenset((a, b)) for a, b, _ in self.srdf.disabled_pairs}
        keep = []
        for pair in cm.collisionPairs:
            a, b = pair.first, pair.second
            ga, gb = cm.geometryObjects[a], cm.geometryObjects[b]
            if ga.parentJoint == gb.parentJoint:
                continue
            if frozenset((link_of[a], link_of[b])) in disabled:
                continue
            keep.append((a, b))
        cm.removeAllCollisionPairs()
        for a, b in keep:
            cm.addCollisionPair(pin.CollisionPair(a, b))
        self.geometry_links = link_of

    # ---------------------------------------------------------------------------------------
    # queries
    @cached_property
    def q_neutral(self) -> np.ndarray:
        """The neutral configuration (zeros, clamped into the joint limits), shape (nq,)."""
        return np.clip(pin.neutral(self.model), self.model.lowerPositionLimit,
                       self.model.upperPositionLimit)

    @property
    def nq(self) -> int:
        """Number of configuration entries (base x, y, yaw included for a planar base)."""
        return int(self.model.nq)

    @property
    def dof(self) -> int:
        """Degrees of freedom tasks drive: ``nq`` less a fixed base's mount."""
        return self.nq - (len(MOUNT_COORDINATES) if self.profile.base.type == "fixed" else 0)

    @property
    def lower(self) -> np.ndarray:
        """Lower joint limits, shape (nq,)."""
        return np.asarray(self.model.lowerPositionLimit)

    @property
    def upper(self) -> np.ndarray:
        """Upper joint limits, shape (nq,)."""
        return np.asarray(self.model.upperPositionLimit)

    @property
    def sample_lower(self) -> np.ndarray:
        """Lower bounds to draw configurations within, shape (nq,): the joint limits, and
        -pi for a continuous joint (whose limits are infinite).
        """
        return np.where(self.continuous, -np.pi, self.lower)

    @property
    def sample_upper(self) -> np.ndarray:
        """Upper bounds to draw configurations within, shape (nq,): the joint limits, and
        pi for a continuous joint.
        """
        return np.where(self.continuous, np.pi, self.upper)

    def configuration(self, *postures: str, q: np.ndarray | None = None) -> np.ndarray:
        """A configuration with the named postures applied in order, on ``q`` or the neutral."""
        out = np.array(self.q_neutral if q is None else q, dtype=float)
        for name in postures:
            if name not in self.postures:
                raise RobotDescriptionError(
                    f"robot '{self.name}' has no posture '{name}'; known: "
                    f"{', '.join(sorted(self.postures))}")
            self._apply(self.model, out, self.postures[name])
        return out

    @property
    def root_joint(self) -> int:
        """The Pinocchio joint that places the root: the planar ``base``, or the ``mount``."""
        return 1

    @property
    def root_indices(self) -> np.ndarray:
        """Configuration entries of the root's x, y and heading (the front's yaw), shape (3,).

        The planar base's ``base_x``, ``base_y``, ``base_yaw``; a fixed base's ``mount_x``,
        ``mount_y``, ``mount_yaw``.
        """
        return np.array([0, 1, 2] if self.profile.base.type == "planar" else [0, 1, 3])

    @cached_property
    def mount_geometries(self) -> frozenset[int]:
        """Collision geometries a fixed base's mount alone carries (its root link, a
        pedestal): they never move in a run, and may rest on what the robot is mounted on.
        Empty for a planar base.
        """
        if self.profile.base.type == "planar":
            return frozenset()
        return frozenset(i for i, g in enumerate(self.collision_model.geometryObjects)
                         if int(g.parentJoint) == self.root_joint)

    def with_base(self, q: np.ndarray, placement: Pose, height: float | None = None
                  ) -> np.ndarray:
        """``q`` with the root placed at a floor pose: x, y and the yaw about z (the
        heading of the front).

        A planar base stands on the floor (its standing height is in the model). A fixed
        base's ``mount_z`` is ``placement``'s z plus ``height`` (metres above it; the
        profile's ``base.height`` when None).
        """
        out = np.array(q, dtype=float)
        R = placement.rotation
        x, y, z = (float(v) for v in placement.translation)
        yaw = float(np.arctan2(R[1, 0], R[0, 0]))
        if self.profile.base.type == "planar":
            out[0], out[1], out[2] = x, y, yaw
        else:
            up = self.standing_height if height is None else height
            out[0], out[1], out[2], out[3] = x, y, z + up, yaw
        return out

    def frame_id(self, name: str) -> int:
        """The Pinocchio id of frame ``name``; an unknown frame raises RobotDescriptionError."""
        if not self.model.existFrame(name):
            raise RobotDescriptionError(f"robot '{self.name}' has no frame '{name}'")
        return int(self.model.getFrameId(name))

    def hand(self, side: str) -> Hand:
        """The hand ``side``; an unknown side raises RobotDescriptionError."""
        if side not in self.hands:
            raise RobotDescriptionError(
                f"robot '{self.name}' has no hand '{side}'; hands: {', '.join(self.hands)}")
        return self.hands[side]

    def within_limits(self, q: np.ndarray, tol: float = 1e-9) -> bool:
        """Whether ``q`` lies within the joint limits."""
        return bool(np.all(q >= self.lower - tol) and np.all(q <= self.upper + tol))

    def describe(self) -> dict[str, Any]:
        """A JSON-friendly summary: degrees of freedom, hands, head, base."""
        return {
            "name": self.name,
            "description": self.profile.description,
            "profile": self.profile.path,
            "urdf": self.profile.urdf,
            "dof": self.dof,
            "driven_joints": self.dof,
            "base": self.profile.base.type,
            "front": self.profile.base.front,
            "standing_height_m": round(self.standing_height, 4),
            "locked_joints": len(self.locked_values),
            "hands": {
                side: {"arm": h.arm.name, "arm_dof": h.arm.size, "fingers": h.fingers.size,
                       "grasp_frame": h.grasp_frame}
                for side, h in self.hands.items()
            },
            "head": None if self.head is None else {
                "group": self.head.group.name, "dof": self.head.group.size,
                "view_frame": self.head.view_frame},
            "torso": self.profile.torso,
            "groups": sorted(self.groups),
            "postures": sorted(self.postures),
            "collision_geometries": len(self.collision_model.geometryObjects),
            "collision_pairs": len(self.collision_model.collisionPairs),
        }


BUNDLED_DIR = Path(__file__).parent / "data"


def bundled_robots() -> list[str]:
    """Names of the robots shipped with taskmatrix."""
    return sorted(p.parent.name for p in BUNDLED_DIR.glob("*/profile.yaml"))


_CACHE: dict[str, Robot] = {}


def load_robot(name_or_path: str | os.PathLike[str], *, cache: bool = True) -> Robot:
    """Load a bundled robot by name (``talos``) or any robot from its profile path.

    Loading is cached per resolved profile path; pass ``cache=False`` for a fresh copy.
    """
    text = str(name_or_path)
    path = Path(text)
    if text in bundled_robots():
        path = BUNDLED_DIR / text / "profile.yaml"
    elif not (path.suffix in (".yaml", ".yml") or path.exists()):
        raise RobotDescriptionError(
            f"unknown robot '{text}'; bundled robots: {', '.join(bundled_robots())}, "
            "or give the path of a profile file")
    key = str(path.resolve())
    if cache and key in _CACHE:
        return _CACHE[key]
    robot = Robot(load_profile(path))
    if cache:
        _CACHE[key] = robot
    return robot
