"""Writing an SRDF for a URDF that has none, as MoveIt's setup assistant does.

The part that needs computing is the list of link pairs whose self-collision check can be
skipped (``<disable_collisions>``). :func:`disabled_collision_pairs` finds them with the robot's
own collision model (Pinocchio + coal), in three kinds:

``Adjacent``
    the two links are the same rigid body (joined by fixed joints) or neighbouring bodies:
    joined by one joint, or by a path whose every intermediate body has no collision geometry
    (MoveIt's rule: a geometry-less link, e.g. between the three joints of a waist, connects its
    neighbours).
``Default``
    in collision at the default configuration (zero, clamped into the joint limits) and in at
    least 95 % of the random samples: the two links always touch.
``Never``
    never in collision in any of the random configurations, drawn uniformly within the joint
    limits (continuous joints in ``[-pi, pi]``).

Every other pair of links with collision geometry stays checked. Pairs are named by link (the
body frame that carries each collision geometry; a link's geometries count together) and links
without collision geometry give no pairs. "Never" is a sampling result: a pair that collides
in a small corner of the joint space can be missed, so robots with many joints need many more
samples than MoveIt's default 10,000 (the bundled SRDFs record how many they used).

:func:`write_srdf` writes groups, group states and the disabled pairs as a standard SRDF, sorted
so that the same input gives the same bytes. :func:`main` is the command line
(``python -m taskmatrix.robot.srdf_gen URDF --package-dir DIR --samples N --seed S
--groups-from FILE.yaml -o OUT.srdf``, or ``--extend IN.srdf`` to add the pairs to an SRDF
that has none, such as one MoveIt wrote without them); the YAML file is described in
:func:`load_setup`. It can also disable pairs by hand (written with MoveIt's reason ``"User"``)
and name group-state combinations that must be free of self-collision, which the command line
verifies.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from taskmatrix.errors import InputError, RobotDescriptionError
from taskmatrix.yamlio import Node, load_yaml

__all__ = [
    "ALWAYS_FRACTION",
    "CollisionMatrix",
    "DisabledPair",
    "Reason",
    "SelfCollisionModel",
    "Setup",
    "Srdf",
    "collision_matrix",
    "disabled_collision_pairs",
    "extend_srdf",
    "load_setup",
    "main",
    "merge_disabled",
    "read_srdf",
    "write_srdf",
]

Reason = Literal["Adjacent", "Default", "Never", "User", "Always"]
_COMPUTED: tuple[str, ...] = ("Adjacent", "Default", "Never")
_REASONS: tuple[str, ...] = (*_COMPUTED, "User", "Always")

ALWAYS_FRACTION = 0.95
"""A pair in collision at the default configuration is disabled (``Default``) only if it is also
in collision in at least this fraction of the random samples."""

_LIMIT_TOL = 1e-9
_SAMPLE_CHUNK = 1000


@dataclass(frozen=True, order=True)
class DisabledPair:
    """A pair of links whose collision check is skipped, and why.

    Attributes:
        link1: the first link name (``link1 < link2`` in pairs made by this module).
        link2: the second link name.
        reason: ``"Adjacent"``, ``"Default"`` or ``"Never"`` as computed here; ``"User"`` for
            a pair disabled by hand; ``"Always"`` is accepted when reading other SRDFs.
    """

    link1: str
    link2: str
    reason: str

    def __post_init__(self) -> None:
        if self.reason not in _REASONS:
            raise ValueError(
                f"reason must be one of {', '.join(_REASONS)}, got {self.reason!r}"
            )
        if not self.link1 or not self.link2:
            raise ValueError("link names must not be empty")
        if self.link1 == self.link2:
            raise ValueError(f"a link cannot be paired with itself: {self.link1!r}")

    @property
    def links(self) -> tuple[str, str]:
        """The two link names, sorted."""
        return _pair(self.link1, self.link2)


def _pair(a: str, b: str) -> tuple[str, str]:
    return (a, b) if a <= b else (b, a)


# -------------------------------------------------------------------------------------------
# The collision model
# -------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _JointInfo:
    name: str
    index: int  # Pinocchio joint id
    idx_q: int
    nq: int
    kind: str  # "scalar", "unbounded", "spherical", "zyx", "base"
    prismatic: bool
    lower: np.ndarray
    upper: np.ndarray


def _joint_kind(model: Any, j: int) -> tuple[str, bool]:
    short = model.joints[j].shortname()
    nq, nv = model.nqs[j], model.nvs[j]
    prismatic = short.startswith("JointModelP") or "Prismatic" in short or "Translation" in short
    if nq == 1 and nv == 1:
        return "scalar", prismatic
    if nq == 2 and nv == 1:
        return "unbounded", False
    if short == "JointModelSpherical":
        return "spherical", False
    if short == "JointModelSphericalZYX":
        return "zyx", False
    if short in ("JointModelFreeFlyer", "JointModelPlanar") and model.parents[j] == 0:
        return "base", False
    raise RobotDescriptionError(
        f"joint '{model.names[j]}' ({short}) cannot be sampled for self-collision"
    )


class SelfCollisionModel:
    """A robot's kinematic and collision model, for self-collision queries between links.

    Loads the URDF with Pinocchio (fixed base: a floating base does not change self-collision)
    and its collision geometries with coal, and adds every pair of geometries on different
    joints (``addAllCollisionPairs``).

    Args:
        urdf_path: the URDF file.
        package_dirs: directories that ``package://`` mesh paths are resolved against.

    Raises:
        RobotDescriptionError: the URDF is missing or cannot be loaded, or a mesh is missing.
    """

    def __init__(self, urdf_path: str | Path, package_dirs: Sequence[str | Path] = ()) -> None:
        import pinocchio as pin

        path = Path(urdf_path)
        if not path.is_file():
            what = "is a directory, not a file" if path.is_dir() else "no such file"
            raise RobotDescriptionError(what, file=path)
        dirs = [str(d) for d in package_dirs]
        try:
            model = pin.buildModelFromUrdf(str(path))
        except (RuntimeError, ValueError) as exc:
            raise RobotDescriptionError(f"cannot load the URDF: {exc}", file=path) from exc
        try:
            geom = pin.buildGeomFromUrdf(model, str(path), pin.COLLISION, package_dirs=dirs)
        except (RuntimeError, ValueError, OSError) as exc:
            raise RobotDescriptionError(
                f"cannot load the collision geometry: {exc}", file=path
            ) from exc
        geom.addAllCollisionPairs()
        self.pin = pin
        self.urdf_path = path
        self.model = model
        self.geom = geom
        self.data = model.createData()
        self.robot_name: str = str(model.name)

        self.joints: dict[str, _JointInfo] = {}
        for j in range(1, model.njoints):
            kind, prismatic = _joint_kind(model, j)
            iq, nq = model.idx_qs[j], model.nqs[j]
            self.joints[model.names[j]] = _JointInfo(
                name=model.names[j],
                index=j,
                idx_q=iq,
                nq=nq,
                kind=kind,
                prismatic=prismatic,
                lower=np.array(model.lowerPositionLimit[iq : iq + nq], dtype=float),
                upper=np.array(model.upperPositionLimit[iq : iq + nq], dtype=float),
            )
        self.fixed_joint_names: frozenset[str] = frozenset(
            f.name for f in model.frames if f.type == pin.FrameType.FIXED_JOINT
        )

        # links with geometry, and the rigid body (Pinocchio joint) that carries each
        self.geometry_link: list[str] = []
        self.link_body: dict[str, int] = {}
        for g in geom.geometryObjects:
            link = model.frames[g.parentFrame].name
            self.geometry_link.append(link)
            self.link_body[link] = int(g.parentJoint)
        self.links: tuple[str, ...] = tuple(sorted(self.link_body))
        self._bodies_with_geometry = frozenset(self.link_body.values())

        # geometry pairs (indices into geom.collisionPairs) per link pair
        self.pair_geoms: dict[tuple[str, str], list[int]] = {}
        for k, cp in enumerate(geom.collisionPairs):
            a, b = self.geometry_link[cp.first], self.geometry_link[cp.second]
            if a != b:
                self.pair_geoms.setdefault(_pair(a, b), []).append(k)

    # -- structure ----------------------------------------------------------------------------
    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the movable joints, in Pinocchio's order."""
        return tuple(self.joints)

    def has_joint(self, name: str) -> bool:
        """Whether the URDF has a joint of that name (movable or fixed)."""
        return name in self.joints or name in self.fixed_joint_names

    def link_pairs(self) -> list[tuple[str, str]]:
        """Every pair of links that have collision geometry, sorted."""
        links = self.links
        return [(a, b) for i, a in enumerate(links) for b in links[i + 1 :]]

    def _ancestors(self, body: int) -> list[int]:
        out = [body]
        while body != 0:
            body = int(self.model.parents[body])
            out.append(body)
        return out

    def adjacent(self, link1: str, link2: str) -> bool:
        """Whether two links with geometry are the same or neighbouring rigid bodies.

        Neighbouring: joined by one joint, or by a chain of joints whose intermediate bodies
        have no collision geometry.
        """
        b1, b2 = self.link_body[link1], self.link_body[link2]
        if b1 == b2:
            return True
        up1, up2 = self._ancestors(b1), self._ancestors(b2)
        common = set(up2)
        lca = next(b for b in up1 if b in common)
        interior = up1[1 : up1.index(lca) + 1] + up2[1 : up2.index(lca) + 1]
        interior = [b for b in interior if b not in (b1, b2)]
        return not any(b in self._bodies_with_geometry for b in interior)

    # -- configurations -----------------------------------------------------------------------
    def default_configuration(self) -> np.ndarray:
        """The neutral configuration with every 1-dof joint at zero clamped into its limits."""
        q = np.array(self.pin.neutral(self.model), dtype=float)
        for info in self.joints.values():
            if info.kind == "scalar":
                q[info.idx_q] = float(np.clip(0.0, info.lower[0], info.upper[0]))
        return q

    def check_joint_value(self, name: str, value: float) -> str | None:
        """Why ``value`` cannot be given to joint ``name``, or None if it can."""
        info = self.joints.get(name)
        if info is None:
            if name in self.fixed_joint_names:
                return f"joint '{name}' is a fixed joint and takes no value"
            return f"the URDF has no joint '{name}'"
        if info.kind not in ("scalar", "unbounded"):
            return f"joint '{name}' has more than one degree of freedom"
        if not math.isfinite(value):
            return f"joint '{name}': value {value} is not finite"
        if info.kind == "scalar":
            lo, hi = float(info.lower[0]), float(info.upper[0])
            if value < lo - _LIMIT_TOL or value > hi + _LIMIT_TOL:
                return f"joint '{name}': value {value:g} is outside its limits [{lo:g}, {hi:g}]"
        return None

    def configuration(
        self, joint_values: Mapping[str, float] | None = None, base: np.ndarray | None = None
    ) -> np.ndarray:
        """A configuration: ``base`` (default: the default one) with joint values set.

        Only 1-dof and continuous joints take values.

        Raises:
            RobotDescriptionError: an unknown joint, or a value outside the joint's limits.
        """
        q = self.default_configuration() if base is None else np.array(base, dtype=float)
        for name, value in (joint_values or {}).items():
            problem = self.check_joint_value(name, float(value))
            if problem is not None:
                raise RobotDescriptionError(problem, file=self.urdf_path)
            info = self.joints[name]
            if info.kind == "scalar":
                q[info.idx_q] = float(np.clip(value, info.lower[0], info.upper[0]))
            else:
                q[info.idx_q] = math.cos(value)
                q[info.idx_q + 1] = math.sin(value)
        return q

    def _sampled_columns(self, fixed: frozenset[str]) -> list[tuple[_JointInfo, int]]:
        """Joints that are sampled, with the number of uniform numbers each takes."""
        out: list[tuple[_JointInfo, int]] = []
        for info in self.joints.values():
            if info.name in fixed or info.kind == "base":
                continue
            width = {"scalar": 1, "unbounded": 1, "spherical": 3, "zyx": 3}[info.kind]
            if info.kind == "scalar" and info.prismatic and not (
                np.isfinite(info.lower[0]) and np.isfinite(info.upper[0])
            ):
                raise RobotDescriptionError(
                    f"prismatic joint '{info.name}' has no finite limits to sample within",
                    file=self.urdf_path,
                )
            out.append((info, width))
        return out

    def sample_configurations(
        self,
        count: int,
        rng: np.random.Generator,
        base: np.ndarray,
        fixed: frozenset[str] = frozenset(),
    ) -> np.ndarray:
        """``count`` configurations (rows) uniformly within the joint limits.

        Joints in ``fixed`` keep their value from ``base``; continuous joints (and revolute
        joints without finite limits) are drawn in ``[-pi, pi]``. The draw is deterministic
        for the generator's state and row-major, so a longer run extends a shorter one.
        """
        columns = self._sampled_columns(fixed)
        width = sum(w for _, w in columns)
        u = rng.random((count, width))
        q = np.tile(base, (count, 1))
        c = 0
        for info, w in columns:
            cols = u[:, c : c + w]
            c += w
            iq = info.idx_q
            if info.kind == "scalar":
                lo, hi = float(info.lower[0]), float(info.upper[0])
                if not (np.isfinite(lo) and np.isfinite(hi)):
                    lo, hi = -math.pi, math.pi
                q[:, iq] = lo + (hi - lo) * cols[:, 0]
            elif info.kind == "unbounded":
                theta = -math.pi + 2.0 * math.pi * cols[:, 0]
                q[:, iq] = np.cos(theta)
                q[:, iq + 1] = np.sin(theta)
            elif info.kind == "zyx":
                lo_v = np.where(np.isfinite(info.lower), info.lower, -math.pi)
                hi_v = np.where(np.isfinite(info.upper), info.upper, math.pi)
                q[:, iq : iq + 3] = lo_v + (hi_v - lo_v) * cols
            else:  # spherical: uniform unit quaternion (Shoemake), stored x, y, z, w
                u1, u2, u3 = cols[:, 0], 2 * math.pi * cols[:, 1], 2 * math.pi * cols[:, 2]
                a, b = np.sqrt(1 - u1), np.sqrt(u1)
                q[:, iq] = a * np.sin(u2)
                q[:, iq + 1] = a * np.cos(u2)
                q[:, iq + 2] = b * np.sin(u3)
                q[:, iq + 3] = b * np.cos(u3)
        return q

    # -- collision queries --------------------------------------------------------------------
    def new_geometry_data(
        self, active: Iterable[tuple[str, str]] = (), margin: float = 0.0
    ) -> Any:
        """A fresh ``GeometryData`` with only the geometry pairs of ``active`` link pairs on.

        With ``margin`` > 0, two geometries closer than ``margin`` (metres) count as colliding.
        """
        gd = self.pin.GeometryData(self.geom)
        if margin > 0.0:
            n = self.geom.ngeoms
            gd.setSecurityMargins(self.geom, np.full((n, n), float(margin)), True, True)
        gd.deactivateAllCollisionPairs()
        for lp in active:
            for k in self.pair_geoms.get(lp, ()):
                gd.activateCollisionPair(k)
        return gd

    def update(self, q: np.ndarray, *geometry_data: Any) -> None:
        """Forward kinematics at ``q`` and geometry placements in each ``geometry_data``."""
        self.pin.forwardKinematics(self.model, self.data, q)
        for gd in geometry_data:
            self.pin.updateGeometryPlacements(self.model, self.data, self.geom, gd)

    def in_collision(self, gd: Any, pairs: Iterable[tuple[str, str]]) -> list[tuple[str, str]]:
        """Which of ``pairs`` were found in collision by the last collision pass on ``gd``.

        The pairs must be active in ``gd``, after :meth:`update` and ``computeCollisions``.
        """
        results = gd.collisionResults
        return [
            lp for lp in pairs if any(results[k].isCollision() for k in self.pair_geoms[lp])
        ]

    def colliding_pairs(
        self,
        joint_values: Mapping[str, float] | None = None,
        disabled: Iterable[DisabledPair | tuple[str, str]] = (),
        *,
        q: np.ndarray | None = None,
    ) -> list[tuple[str, str]]:
        """Link pairs in collision at a configuration, leaving out the ``disabled`` ones.

        The configuration is ``q`` if given, else the default configuration with
        ``joint_values`` set. Pairs on the same rigid body are never checked.
        """
        off = {p.links if isinstance(p, DisabledPair) else _pair(*p) for p in disabled}
        pairs = [lp for lp in sorted(self.pair_geoms) if lp not in off]
        gd = self.new_geometry_data(pairs)
        q = self.configuration(joint_values) if q is None else q
        self.update(q, gd)
        self.pin.computeCollisions(self.geom, gd, False)
        return self.in_collision(gd, pairs)


# -------------------------------------------------------------------------------------------
# The collision matrix
# -------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CollisionMatrix:
    """The outcome of sampling a robot's self-collisions.

    Attributes:
        robot_name: the URDF's robot name.
        disabled: the pairs whose check can be skipped, sorted.
        enabled: the pairs that must stay checked (sometimes in collision), sorted.
        default_fraction: for each pair in collision at the default configuration, the
            fraction of the samples checked in which it was in collision (checking a pair stops
            once it can no longer reach :data:`ALWAYS_FRACTION`).
        samples: number of random configurations drawn.
        seed: the random seed.
        seconds: wall-clock time of the sampling.
        counts: number of pairs per reason (``Adjacent``, ``Default``, ``Never``) and of
            pairs that stay checked (``enabled``).
    """

    robot_name: str
    disabled: tuple[DisabledPair, ...]
    enabled: tuple[tuple[str, str], ...]
    default_fraction: Mapping[tuple[str, str], float]
    samples: int
    seed: int
    seconds: float
    counts: Mapping[str, int] = field(default_factory=dict)


def _validate_fixed(
    robot: SelfCollisionModel, fixed_joints: Mapping[str, float] | None
) -> dict[str, float]:
    fixed = dict(fixed_joints or {})
    for name, value in fixed.items():
        problem = robot.check_joint_value(name, float(value))
        if problem is not None:
            raise RobotDescriptionError(f"fixed joint: {problem}", file=robot.urdf_path)
    return fixed


def collision_matrix(
    robot: SelfCollisionModel,
    *,
    samples: int = 10000,
    seed: int = 0,
    fixed_joints: Mapping[str, float] | None = None,
    margin: float = 0.0,
) -> CollisionMatrix:
    """Classify every pair of links of ``robot`` (see the module docstring for the rules).

    Args:
        robot: the loaded collision model.
        samples: number of random configurations (at least 1).
        seed: seed of the ``numpy`` generator; the result is deterministic for it.
        fixed_joints: joints held at a value in the default configuration and every sample.
        margin: with a positive margin (metres), a pair that ever comes closer than that is
            not ``Never``; ``Default`` is always decided on contact.
    """
    import pinocchio as pin

    if samples < 1:
        raise ValueError(f"samples must be at least 1, got {samples}")
    fixed = _validate_fixed(robot, fixed_joints)
    start = time.perf_counter()
    q0 = robot.configuration(fixed)

    adjacent: list[tuple[str, str]] = []
    checked: list[tuple[str, str]] = []
    for lp in robot.link_pairs():
        (adjacent if robot.adjacent(*lp) else checked).append(lp)
    missing = [lp for lp in checked if lp not in robot.pair_geoms]
    if missing:  # cannot happen with addAllCollisionPairs; guard against a changed Pinocchio
        raise RobotDescriptionError(
            f"no geometry pair for links {missing[0][0]} and {missing[0][1]}",
            file=robot.urdf_path,
        )

    # in collision at the default configuration
    gd_all = robot.new_geometry_data(checked)
    robot.update(q0, gd_all)
    pin.computeCollisions(robot.geom, gd_all, False)
    at_default = robot.in_collision(gd_all, checked)
    at_default_set = set(at_default)

    # gd_default counts the default pairs in every sample (dropping those that can no longer
    # reach the threshold); gd_never looks for a first collision of every other pair.
    gd_default = robot.new_geometry_data(at_default)
    default_hits = dict.fromkeys(at_default, 0)
    default_misses = dict.fromkeys(at_default, 0)
    max_misses = samples - math.ceil(ALWAYS_FRACTION * samples - 1e-9)
    default_live = list(at_default)

    never_live = [lp for lp in checked if lp not in at_default_set]
    gd_never = robot.new_geometry_data(never_live, margin)
    live_geoms = {k: lp for lp in never_live for k in robot.pair_geoms[lp]}
    sometimes: set[tuple[str, str]] = set()

    rng = np.random.default_rng(seed)
    fixed_names = frozenset(fixed)
    done = 0
    while done < samples:
        n = min(_SAMPLE_CHUNK, samples - done)
        qs = robot.sample_configurations(n, rng, q0, fixed_names)
        done += n
        for q in qs:
            pin.forwardKinematics(robot.model, robot.data, q)
            if default_live:
                pin.updateGeometryPlacements(robot.model, robot.data, robot.geom, gd_default)
                pin.computeCollisions(robot.geom, gd_default, False)
                results = gd_default.collisionResults
                still: list[tuple[str, str]] = []
                for lp in default_live:
                    if any(results[k].isCollision() for k in robot.pair_geoms[lp]):
                        default_hits[lp] += 1
                        still.append(lp)
                        continue
                    default_misses[lp] += 1
                    if default_misses[lp] > max_misses:
                        for k in robot.pair_geoms[lp]:
                            gd_default.deactivateCollisionPair(k)
                    else:
                        still.append(lp)
                default_live = still
            if live_geoms:
                pin.updateGeometryPlacements(robot.model, robot.data, robot.geom, gd_never)
                if pin.computeCollisions(robot.geom, gd_never, False):
                    results = gd_never.collisionResults
                    hit = {lp for k, lp in live_geoms.items() if results[k].isCollision()}
                    for lp in hit:
                        sometimes.add(lp)
                        for k in robot.pair_geoms[lp]:
                            gd_never.deactivateCollisionPair(k)
                            del live_geoms[k]
    seconds = time.perf_counter() - start

    disabled: list[DisabledPair] = [DisabledPair(a, b, "Adjacent") for a, b in adjacent]
    enabled: list[tuple[str, str]] = []
    fraction: dict[tuple[str, str], float] = {}
    for lp in at_default:
        # over the samples it was checked in (a pair is dropped once it cannot reach the bar)
        fraction[lp] = default_hits[lp] / (default_hits[lp] + default_misses[lp])
        if default_misses[lp] <= max_misses:
            disabled.append(DisabledPair(lp[0], lp[1], "Default"))
        else:
            enabled.append(lp)
    for lp in never_live:
        if lp in sometimes:
            enabled.append(lp)
        else:
            disabled.append(DisabledPair(lp[0], lp[1], "Never"))
    disabled.sort()
    counts = {r: sum(1 for p in disabled if p.reason == r) for r in _COMPUTED}
    counts["enabled"] = len(enabled)
    return CollisionMatrix(
        robot_name=robot.robot_name,
        disabled=tuple(disabled),
        enabled=tuple(sorted(enabled)),
        default_fraction=fraction,
        samples=samples,
        seed=seed,
        seconds=seconds,
        counts=counts,
    )


def disabled_collision_pairs(
    urdf_path: str,
    package_dirs: list[str],
    *,
    samples: int = 10000,
    seed: int = 0,
    fixed_joints: dict[str, float] | None = None,
) -> list[DisabledPair]:
    """The link pairs of a URDF whose self-collision check can be skipped, sorted.

    Each pair is ``Adjacent`` (same or neighbouring rigid bodies), ``Default`` (in collision
    at the default configuration and in at least 95 % of the samples) or ``Never`` (in
    collision in none of ``samples`` random configurations within the joint limits).

    Args:
        urdf_path: the URDF file.
        package_dirs: directories that ``package://`` mesh paths are resolved against.
        samples: number of random configurations (at least 1).
        seed: seed of the ``numpy`` generator; the result is deterministic for it.
        fixed_joints: joints held at a value (radians or metres) in every configuration.

    Raises:
        RobotDescriptionError: the URDF or a mesh cannot be loaded, or a fixed joint is
            unknown or given a value outside its limits.
    """
    robot = SelfCollisionModel(urdf_path, package_dirs)
    result = collision_matrix(robot, samples=samples, seed=seed, fixed_joints=fixed_joints)
    return list(result.disabled)


# -------------------------------------------------------------------------------------------
# SRDF
# -------------------------------------------------------------------------------------------


def _fmt(value: float) -> str:
    """The shortest text that reads back as the same float (so limits stay exact)."""
    value = float(value)
    if value == 0.0:
        return "0"
    if value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return repr(value)


def write_srdf(
    path: str | Path,
    robot_name: str,
    groups: Mapping[str, Sequence[str]],
    group_states: Mapping[str, tuple[str, Mapping[str, float]]],
    disabled: Iterable[DisabledPair],
    *,
    comment: str | None = None,
) -> None:
    """Write an SRDF file: groups of joints, named group states and disabled collision pairs.

    Groups and states are sorted by name, a group's joints keep their order, a state's joints
    follow its group's order, and disabled pairs are sorted by link names: the same input
    always gives the same file.

    Args:
        path: the file to write.
        robot_name: the ``<robot name>``; it should match the URDF's.
        groups: group name -> joint names.
        group_states: state name -> (group name, joint name -> value).
        disabled: the pairs to write as ``<disable_collisions>``.
        comment: an optional comment written after the root element opens.

    Raises:
        ValueError: a state names an unknown group or a joint outside its group, a group is
            empty, or a pair of links is listed twice.
    """
    root = ET.Element("robot", {"name": robot_name})
    if comment:
        root.append(ET.Comment(f" {comment.replace('--', '- -')} "))
    for name in sorted(groups):
        joints = list(groups[name])
        if not joints:
            raise ValueError(f"group '{name}' has no joints")
        if len(set(joints)) != len(joints):
            raise ValueError(f"group '{name}' lists a joint twice")
        el = ET.SubElement(root, "group", {"name": name})
        for joint in joints:
            ET.SubElement(el, "joint", {"name": joint})
    for name in sorted(group_states):
        group, values = group_states[name]
        if group not in groups:
            raise ValueError(f"group state '{name}' names an unknown group '{group}'")
        order = list(groups[group])
        outside = sorted(set(values) - set(order))
        if outside:
            raise ValueError(
                f"group state '{name}': joint '{outside[0]}' is not in group '{group}'"
            )
        el = ET.SubElement(root, "group_state", {"name": name, "group": group})
        for joint in order:
            if joint in values:
                ET.SubElement(el, "joint", {"name": joint, "value": _fmt(values[joint])})
    seen: dict[tuple[str, str], str] = {}
    for p in disabled:
        lp = p.links
        if lp in seen:
            raise ValueError(f"links {lp[0]} and {lp[1]} are listed twice")
        seen[lp] = p.reason
    for (a, b), reason in sorted(seen.items()):
        ET.SubElement(root, "disable_collisions", {"link1": a, "link2": b, "reason": reason})
    ET.indent(root, space="  ")
    text = '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, encoding="unicode")
    Path(path).write_text(text + "\n", encoding="utf-8")


def extend_srdf(
    source: str | Path,
    path: str | Path,
    disabled: Iterable[DisabledPair],
    *,
    comment: str | None = None,
) -> None:
    """Write ``path``: the SRDF ``source`` as it is, with the ``disabled`` pairs added.

    Everything ``source`` has (groups of any kind, group states, virtual joints, end
    effectors, comments, its own disabled pairs) is kept; a pair ``source`` already disables
    is not written twice.

    Raises:
        RobotDescriptionError: ``source`` is missing, not XML, or not an SRDF.
    """
    src = Path(source)
    try:
        tree = ET.parse(src, parser=ET.XMLParser(target=ET.TreeBuilder(insert_comments=True)))
    except FileNotFoundError as exc:
        raise RobotDescriptionError("no such file", file=src) from exc
    except ET.ParseError as exc:
        raise RobotDescriptionError(f"not valid XML: {exc}", file=src) from exc
    root = tree.getroot()
    if root.tag != "robot":
        raise RobotDescriptionError(f"the root element is <{root.tag}>, not <robot>", file=src)
    for el in root.iter():  # the indentation is made anew
        el.tail = None
        if el.text is not None and not el.text.strip():
            el.text = None
    have = {_pair(d.get("link1", ""), d.get("link2", ""))
            for d in root.findall("disable_collisions")}
    if comment:
        root.append(ET.Comment(f" {comment.replace('--', '- -')} "))
    for p in sorted(disabled):
        if p.links in have:
            continue
        have.add(p.links)
        ET.SubElement(root, "disable_collisions",
                      {"link1": p.links[0], "link2": p.links[1], "reason": p.reason})
    ET.indent(root, space="  ")
    text = '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, encoding="unicode")
    Path(path).write_text(text + "\n", encoding="utf-8")


@dataclass(frozen=True)
class Srdf:
    """What an SRDF file holds, as read by :func:`read_srdf`.

    Attributes:
        robot_name: the ``<robot name>``.
        groups: group name -> joint names (in file order).
        group_states: state name -> (group name, joint name -> value).
        disabled: the ``<disable_collisions>`` pairs, in file order.
    """

    robot_name: str
    groups: dict[str, list[str]]
    group_states: dict[str, tuple[str, dict[str, float]]]
    disabled: list[DisabledPair]


def read_srdf(path: str | Path) -> Srdf:
    """Read the groups (of joints), group states and disabled pairs of an SRDF file.

    Groups given by links, chains or subgroups are read as their ``<joint>`` children only;
    a ``<disable_collisions>`` without a reason is read as ``"User"``.

    Raises:
        RobotDescriptionError: the file is missing, not XML, or not an SRDF.
    """
    p = Path(path)
    try:
        root = ET.parse(p).getroot()
    except FileNotFoundError as exc:
        raise RobotDescriptionError("no such file", file=p) from exc
    except ET.ParseError as exc:
        raise RobotDescriptionError(f"not valid XML: {exc}", file=p) from exc
    if root.tag != "robot":
        raise RobotDescriptionError(f"the root element is <{root.tag}>, not <robot>", file=p)
    groups = {
        g.get("name", ""): [j.get("name", "") for j in g.findall("joint")]
        for g in root.findall("group")
    }
    states: dict[str, tuple[str, dict[str, float]]] = {}
    for s in root.findall("group_state"):
        try:
            values = {j.get("name", ""): float(j.get("value", "")) for j in s.findall("joint")}
        except ValueError as exc:
            raise RobotDescriptionError(
                f"group state '{s.get('name')}' has a joint value that is not a number",
                file=p,
            ) from exc
        states[s.get("name", "")] = (s.get("group", ""), values)
    disabled = []
    for d in root.findall("disable_collisions"):
        try:
            disabled.append(
                DisabledPair(d.get("link1", ""), d.get("link2", ""), d.get("reason", "User"))
            )
        except ValueError as exc:
            raise RobotDescriptionError(f"<disable_collisions>: {exc}", file=p) from exc
    return Srdf(root.get("name", ""), groups, states, disabled)


# -------------------------------------------------------------------------------------------
# The setup file (groups, group states, checks) and the command line
# -------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Setup:
    """What a setup YAML file gives the SRDF besides the computed pairs (see :func:`load_setup`).

    Attributes:
        robot_name: the name to give the SRDF's ``<robot>``, or None for the URDF's.
        groups: group name -> joint names.
        group_states: state name -> (group name, joint name -> value).
        user_disabled: pairs disabled by hand (reason ``"User"``), each with why.
        collision_free: check name -> group states that, applied together on the default
            configuration, must be free of self-collision once the pairs are disabled.
    """

    robot_name: str | None
    groups: dict[str, list[str]]
    group_states: dict[str, tuple[str, dict[str, float]]]
    user_disabled: dict[tuple[str, str], str] = field(default_factory=dict)
    collision_free: dict[str, list[str]] = field(default_factory=dict)

    def combined_values(self, states: Iterable[str]) -> dict[str, float]:
        """The joint values of several group states together (later states win)."""
        values: dict[str, float] = {}
        for state in states:
            values.update(self.group_states[state][1])
        return values


def _load_groups(root: Node, robot: SelfCollisionModel | None) -> dict[str, list[str]]:
    groups: dict[str, list[str]] = {}
    for name, node in root.child("groups").items():
        items = node.list()
        joints = node.strs()
        if not joints:
            raise node.fail(f"group '{name}' has no joints")
        for i, joint in enumerate(joints):
            if joint in joints[:i]:
                raise items[i].fail(f"joint '{joint}' is listed twice")
            if robot is not None and not robot.has_joint(joint):
                raise items[i].fail(f"the URDF has no joint '{joint}'")
        groups[name] = joints
    return groups


def _load_states(
    root: Node, groups: dict[str, list[str]], robot: SelfCollisionModel | None
) -> dict[str, tuple[str, dict[str, float]]]:
    states: dict[str, tuple[str, dict[str, float]]] = {}
    states_node = root.get("group_states")
    if states_node is None:
        return states
    for name, node in states_node.items():
        fields = node.mapping(["group", "joints"])
        group = node.child("group").str()
        if group not in groups:
            raise fields["group"].fail(f"unknown group '{group}'")
        values: dict[str, float] = {}
        for joint, value_node in node.child("joints").items():
            value = value_node.float()
            if joint not in groups[group]:
                raise value_node.fail(f"joint '{joint}' is not in group '{group}'")
            if robot is not None:
                problem = robot.check_joint_value(joint, value)
                if problem is not None:
                    raise value_node.fail(problem)
            values[joint] = value
        if not values:
            raise node.child("joints").fail(f"group state '{name}' sets no joint")
        states[name] = (group, values)
    return states


def _load_user_pairs(root: Node, robot: SelfCollisionModel | None) -> dict[tuple[str, str], str]:
    pairs: dict[tuple[str, str], str] = {}
    node = root.get("disable_collisions")
    if node is None:
        return pairs
    for item in node.list():
        item.mapping(["links", "why"])
        links_node = item.child("links")
        links = links_node.strs()
        if len(links) != 2 or links[0] == links[1]:
            raise links_node.fail("expected a list of two different link names")
        if robot is not None:
            for link in links:
                if link not in robot.link_body:
                    raise links_node.fail(f"the URDF has no link '{link}' with collision geometry")
        lp = _pair(links[0], links[1])
        if lp in pairs:
            raise links_node.fail(f"links {lp[0]} and {lp[1]} are listed twice")
        pairs[lp] = item.child("why").str()
    return pairs


def _load_checks(
    root: Node, states: dict[str, tuple[str, dict[str, float]]]
) -> dict[str, list[str]]:
    checks: dict[str, list[str]] = {}
    node = root.get("collision_free")
    if node is None:
        return checks
    for name, check in node.items():
        items = check.list()
        names = check.strs()
        if not names:
            raise check.fail(f"check '{name}' names no group state")
        for i, state in enumerate(names):
            if state not in states:
                raise items[i].fail(f"unknown group state '{state}'")
        checks[name] = names
    return checks


def load_setup(path: str | Path, robot: SelfCollisionModel | None = None) -> Setup:
    """Read a setup YAML file; with ``robot``, check every joint and link name against it.

    The file is a mapping with:

    - ``groups``: group name -> list of joint names;
    - ``group_states`` (optional): state name -> ``{group: G, joints: {joint: value}}``, the
      joints belonging to group ``G`` and the values within their limits;
    - ``disable_collisions`` (optional): pairs to disable by hand, each
      ``{links: [link1, link2], why: text}``; they are written with reason ``"User"``;
    - ``collision_free`` (optional): check name -> list of group states that, applied
      together on the default configuration, must be free of self-collision;
    - ``robot_name`` (optional): the SRDF's robot name.

    Raises:
        RobotDescriptionError: naming the file, line and field at fault.
    """
    root = load_yaml(path, error=RobotDescriptionError)
    top = root.mapping(
        ["robot_name", "groups", "group_states", "disable_collisions", "collision_free"]
    )
    robot_name = top["robot_name"].str() if "robot_name" in top else None
    groups = _load_groups(root, robot)
    states = _load_states(root, groups, robot)
    return Setup(
        robot_name=robot_name,
        groups=groups,
        group_states=states,
        user_disabled=_load_user_pairs(root, robot),
        collision_free=_load_checks(root, states),
    )


def merge_disabled(
    computed: Iterable[DisabledPair], user: Mapping[tuple[str, str], str]
) -> list[DisabledPair]:
    """Computed pairs plus the pairs disabled by hand (reason ``"User"``), sorted.

    A pair both computed and given by hand keeps its computed reason.
    """
    out = {p.links: p for p in computed}
    for lp in user:
        out.setdefault(lp, DisabledPair(lp[0], lp[1], "User"))
    return sorted(out.values())


def _parse_fixed(items: Sequence[str]) -> dict[str, float]:
    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            if not sep or not name:
                raise ValueError
            out[name] = float(value)
        except ValueError as exc:
            raise InputError(f"--fix expects JOINT=VALUE, got '{item}'") from exc
    return out


def _argument_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m taskmatrix.robot.srdf_gen",
        description="Write an SRDF for a URDF: groups, group states and the disabled "
        "collision pairs found by sampling (as MoveIt's setup assistant does).",
    )
    parser.add_argument("urdf", help="the URDF file")
    parser.add_argument(
        "--package-dir",
        action="append",
        default=[],
        metavar="DIR",
        help="directory that package:// paths are resolved against (repeatable)",
    )
    parser.add_argument("--samples", type=int, default=10000, help="random configurations")
    parser.add_argument("--seed", type=int, default=0, help="random seed")
    parser.add_argument(
        "--groups-from",
        metavar="FILE.yaml",
        help="groups, group states, pairs disabled by hand and checks (YAML)",
    )
    parser.add_argument(
        "--fix",
        action="append",
        default=[],
        metavar="JOINT=VALUE",
        help="hold a joint at a value while sampling (repeatable)",
    )
    parser.add_argument(
        "--margin",
        type=float,
        default=0.0,
        metavar="METRES",
        help="a pair that ever comes closer than this is not 'Never' (default 0: touching)",
    )
    parser.add_argument("--robot-name", help="the SRDF's robot name (default: the URDF's)")
    parser.add_argument(
        "--extend",
        metavar="IN.srdf",
        help="write this SRDF as it is (groups, states, virtual joints...) with the computed "
        "pairs added, instead of groups from --groups-from",
    )
    parser.add_argument("-o", "--output", required=True, metavar="OUT.srdf")
    return parser


def _say(message: str) -> None:
    print(f"srdf_gen: {message}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: write an SRDF for a URDF; 0 on success, 2 on bad input.

    A group state combination listed under ``collision_free`` in the setup file that is in
    self-collision is bad input too: nothing is written then.
    """
    args = _argument_parser().parse_args(argv)
    try:
        if args.samples < 1:
            raise InputError(f"--samples must be at least 1, got {args.samples}")
        if not (math.isfinite(args.margin) and args.margin >= 0.0):
            raise InputError(f"--margin must be a non-negative number, got {args.margin}")
        fixed = _parse_fixed(args.fix)
        robot = SelfCollisionModel(args.urdf, args.package_dir)
        setup = load_setup(args.groups_from, robot) if args.groups_from else Setup(None, {}, {})
        result = collision_matrix(
            robot, samples=args.samples, seed=args.seed, fixed_joints=fixed, margin=args.margin
        )
        disabled = merge_disabled(result.disabled, setup.user_disabled)
        c = result.counts
        _say(
            f"{Path(args.urdf).name}: {len(robot.links)} links with geometry, "
            f"{len(robot.link_pairs())} pairs: {c['Adjacent']} Adjacent, {c['Default']} Default, "
            f"{c['Never']} Never, {c['enabled']} checked; {args.samples} samples "
            f"in {result.seconds:.1f} s"
        )
        for (a, b), frac in sorted(result.default_fraction.items()):
            if frac < ALWAYS_FRACTION:
                _say(f"  touching at the default configuration but in only {100 * frac:.1f} % "
                     f"of the samples checked, so kept checked: {a}/{b}")
        user_only = len(disabled) - len(result.disabled)
        if setup.user_disabled:
            _say(f"  {user_only} pair(s) disabled by hand (User), "
                 f"{len(setup.user_disabled) - user_only} already disabled")
        for state, (_, values) in sorted(setup.group_states.items()):
            hits = robot.colliding_pairs(values, disabled)
            if hits:
                listed = ", ".join(f"{a}/{b}" for a, b in hits)
                _say(f"  note: group state '{state}' alone is in self-collision: {listed}")
        failed = []
        for check, states in sorted(setup.collision_free.items()):
            hits = robot.colliding_pairs(setup.combined_values(states), disabled)
            listed = ", ".join(f"{a}/{b}" for a, b in hits)
            _say(f"  check '{check}' ({' + '.join(states)}): "
                 + (f"IN COLLISION: {listed}" if hits else "collision-free"))
            if hits:
                failed.append(check)
        if failed:
            raise InputError(
                f"{args.groups_from}: collision_free: in self-collision: {', '.join(failed)}"
            )
        if args.extend:
            if args.groups_from:
                raise InputError("--extend and --groups-from cannot be given together")
            extend_srdf(args.extend, args.output, disabled, comment=(
                f"Disabled pairs added by taskmatrix.robot.srdf_gen from {Path(args.urdf).name}: "
                f"{args.samples} samples, seed {args.seed}: {c['Adjacent']} Adjacent, "
                f"{c['Default']} Default, {c['Never']} Never."))
            _say(f"wrote {args.output}")
            return 0
        name = args.robot_name or setup.robot_name or robot.robot_name
        comment = (
            f"Generated by taskmatrix.robot.srdf_gen from {Path(args.urdf).name}: "
            f"{args.samples} samples, seed {args.seed}"
            + (f", margin {_fmt(args.margin)} m" if args.margin > 0 else "")
            + (
                f", fixed {', '.join(f'{k}={_fmt(v)}' for k, v in sorted(fixed.items()))}"
                if fixed
                else ""
            )
            + f". Disabled pairs: {c['Adjacent']} Adjacent, {c['Default']} Default, "
            f"{c['Never']} Never, {user_only} User; {c['enabled'] - user_only} pairs stay checked."
        )
        write_srdf(
            args.output, name, setup.groups, setup.group_states, disabled, comment=comment
        )
    except InputError as exc:
        _say(str(exc))
        return 2
    except OSError as exc:
        _say(f"{args.output}: cannot be written: {exc.strerror}")
        return 2
    except ValueError as exc:
        _say(str(exc))
        return 2
    _say(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
