"""Where a robot stands in a scene: the scene's spot, or the nearest collision-free one.

A scene gives a spot per robot (``placements``), or only a ``default`` one. Either may put
a robot into a table: spots are written for one robot's build and stand another, larger one
in the furniture. :func:`stand` checks the spot with the robot's collision model at its rest
posture (the standing posture of its legs, the rest of the arms) against every fixture and
object of the scene, exactly (coal, the same geometry and the same answer as the collision
skill's exact check). A spot in collision is replaced by the nearest collision-free one with
the same heading:

- the search walks rings of growing radius around the spot, :data:`STEP` apart, up to
  :data:`REACH`; on each ring the points are :data:`STEP` apart along it, tried in order of
  their angle from straight behind the robot (left before right at equal angles): stepping
  back from what the robot faces comes first, since the spot faces its work;
- a point must lie inside the scene's ``bounds`` (when the spot itself does: a scene without
  ``bounds`` has its objects' extents as bounds, and a robot standing beside them is not
  kept within them);
- the first free point is the spot. The search is deterministic: no randomness, one order.

A fixed base's mount (the root link, a pedestal, carried by no driven joint) may rest on
what it is mounted on: its contacts with fixed objects count only deeper than
:data:`RESTING` (the collision skill never checks those pairs, since neither moves during a
run). A fixed base is placed at its mounting height: the placement's ``z`` if the scene
gives one, else the profile's ``base.height``, else on the floor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from taskmatrix.errors import SceneError
from taskmatrix.robot.model import Robot
from taskmatrix.skills.pinocchio.collision import _coal_geometry
from taskmatrix.world.pose import Pose
from taskmatrix.world.scene import Scene

STEP = 0.02
"""Metres between the rings of the search, and between the points along a ring."""
REACH = 1.5
"""Metres: the search gives up beyond this distance from the scene's spot."""
RESTING = 0.005
"""Metres: how deep a fixed base's mount may sink into a fixed object it rests on."""
CONTACTS = 64
"""Contacts per pair of geometries measured for the depth of a collision."""


@dataclass(frozen=True)
class Standing:
    """Where a robot stands in a scene, and why there.

    Attributes:
        robot: the robot's name.
        asked: the scene's spot for it (its own placement, else ``default``).
        named: whether the scene has a placement named for this robot.
        spot: where it stands: ``asked`` unless that is in collision.
        height: metres above the floor of a fixed base's root (its mounting height); None
            for a planar base (it stands on the floor).
        obstacle: what the robot at ``asked`` collides with most deeply, or None.
        depth: metres, how deep that collision is (0 when none).
    """

    robot: str
    asked: Pose
    named: bool
    spot: Pose
    height: float | None = None
    obstacle: str | None = None
    depth: float = 0.0

    @property
    def moved(self) -> bool:
        """Whether the robot stands elsewhere than the scene's spot."""
        return self.obstacle is not None

    def note(self) -> str | None:
        """One line saying where the robot stands instead, or None when it was not moved."""
        if not self.moved:
            return None
        (x, y), (x2, y2) = self.asked.translation[:2], self.spot.translation[:2]
        which = "placement" if self.named else "default placement"
        return (f"{self.robot}: {which} ({x:.2f}, {y:.2f}) in collision with "
                f"'{self.obstacle}' ({self.depth * 1000:.0f} mm); standing at "
                f"({x2:.2f}, {y2:.2f}) instead")

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly: the spot asked for and the one taken (x, y, yaw), and why."""
        def xy_yaw(pose: Pose) -> list[float]:
            R = pose.rotation
            return [round(float(pose.translation[0]), 4), round(float(pose.translation[1]), 4),
                    round(float(math.atan2(R[1, 0], R[0, 0])), 4)]

        out: dict[str, Any] = {"asked": xy_yaw(self.asked), "named": self.named,
                               "spot": xy_yaw(self.spot), "moved": self.moved}
        if self.height is not None:
            out["height"] = round(self.height, 4)
        if self.moved:
            out["collision"] = {"with": self.obstacle, "depth_m": round(self.depth, 4)}
            out["note"] = self.note()
        return out


class _SceneGeometry:
    """The scene's fixtures and objects as coal geometries, with world bounding boxes."""

    def __init__(self, scene: Scene) -> None:
        self.parts: list[tuple[str, bool, Any, coal.Transform3s, np.ndarray, np.ndarray]] = []
        for name, obj in scene.objects.items():
            for part in obj.parts:
                T = obj.pose @ part.T_object_part
                low, high = part.world_aabb(obj.pose)
                self.parts.append((name, obj.fixed, _coal_geometry(part.shape),
                                   coal.Transform3s(np.array(T.rotation),
                                                    np.array(T.translation)),
                                   np.asarray(low, dtype=float), np.asarray(high, dtype=float)))
        self.low = np.array([p[4] for p in self.parts]).reshape(-1, 3)  # (P, 3)
        self.high = np.array([p[5] for p in self.parts]).reshape(-1, 3)


class _RobotGeometry:
    """The robot's collision geometries at one configuration with its root at the origin."""

    def __init__(self, robot: Robot, q: np.ndarray) -> None:
        model, gm = robot.model, robot.collision_model
        data, gdata = model.createData(), pin.GeometryData(gm)
        pin.updateGeometryPlacements(model, data, gm, gdata, q)
        self.geometries = [g.geometry for g in gm.geometryObjects]
        self.R = [np.array(gdata.oMg[i].rotation) for i in range(len(self.geometries))]
        self.t = [np.array(gdata.oMg[i].translation) for i in range(len(self.geometries))]
        centres, radii = [], []
        for i, geometry in enumerate(self.geometries):
            geometry.computeLocalAABB()
            centres.append(self.R[i] @ np.asarray(geometry.aabb_center) + self.t[i])
            radii.append(float(geometry.aabb_radius))
        self.centres = np.array(centres).reshape(-1, 3)  # (G, 3): bounding balls
        self.radii = np.array(radii)  # (G,)
        self.mount = robot.mount_geometries


def _collisions(robot: _RobotGeometry, scene: _SceneGeometry, x: float, y: float, yaw: float,
                first: bool) -> list[tuple[str, float]]:
    """The scene objects the robot, turned by ``yaw`` and moved by (x, y), is in collision
    with, and how deep (metres); with ``first``, the first one found (its depth not
    measured: 0).
    """
    c, s = math.cos(yaw), math.sin(yaw)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    shift = np.array([x, y, 0.0])
    centres = robot.centres @ Rz.T + shift  # (G, 3)
    r = robot.radii[:, None]
    # geometry i's bounding ball meets part k's bounding box: (G, P)
    near = np.all((centres[:, None, :] + r[..., None] >= scene.low[None])
                  & (centres[:, None, :] - r[..., None] <= scene.high[None]), axis=2)
    request = coal.CollisionRequest()
    measure = coal.CollisionRequest()  # the contacts' depths, the deepest of them
    measure.enable_contact = True
    measure.num_max_contacts = CONTACTS
    if not first:
        request = measure
    out: list[tuple[str, float]] = []
    for i, k in zip(*np.nonzero(near), strict=True):
        name, fixed, part, T_part = scene.parts[k][:4]
        resting = fixed and int(i) in robot.mount
        if first and out:
            break
        transform = coal.Transform3s(Rz @ robot.R[i], Rz @ robot.t[i] + shift)
        result = coal.CollisionResult()
        if resting:  # the mount on what it is mounted on: only deeper than RESTING counts
            if coal.collide(robot.geometries[i], transform, part, T_part, measure, result):
                depth = _depth(result)
                if depth > RESTING:
                    out.append((name, depth))
            continue
        if coal.collide(robot.geometries[i], transform, part, T_part, request, result):
            out.append((name, 0.0 if first else _depth(result)))
    return out


def _depth(result: coal.CollisionResult) -> float:
    """Metres: the deepest penetration among a collision's contacts."""
    return max([0.0] + [-float(c.penetration_depth) for c in result.getContacts()])


def _ring(radius: float, heading: float) -> list[tuple[float, float]]:
    """Offsets (dx, dy) on a ring, :data:`STEP` apart, from straight behind ``heading``
    outwards (left of behind before right at equal angles).
    """
    n = max(8, int(math.ceil(2 * math.pi * radius / STEP)))
    behind = heading + math.pi
    angles = [behind]
    for k in range(1, n // 2 + 1):
        a = 2 * math.pi * k / n
        angles.append(behind - a)  # turning left of behind, as seen by the robot
        if 2 * k != n:
            angles.append(behind + a)
    return [(radius * math.cos(a), radius * math.sin(a)) for a in angles]


def stand(robot: Robot, scene: Scene, q: np.ndarray | None = None) -> Standing:
    """Where ``robot`` stands in ``scene``: its spot, or the nearest free one (see module).

    ``q`` is the configuration to check (the rest posture by default; its root entries are
    ignored).

    Raises:
        SceneError: a planar robot's placement gives a height, or no spot within
            :data:`REACH` of the scene's is free; the message names the scene's file and
            the placement.
    """
    name = robot.name
    named = name in scene.placements
    asked = scene.placement_for(name)
    field = f"placements.{name if named else 'default'}"
    given = scene.height_for(name)
    fixed = robot.profile.base.type == "fixed"
    if given is not None and not fixed and named:
        raise SceneError(f"z ({given:g} m) is a mounting height, for a robot with a fixed "
                         f"base; {name} has a planar base and stands on the floor: remove z",
                         file=scene.source, field=f"{field}.z")
    height = (given if given is not None else robot.standing_height) if fixed else None
    R = asked.rotation
    yaw = float(math.atan2(R[1, 0], R[0, 0]))
    x0, y0 = float(asked.translation[0]), float(asked.translation[1])
    q_rest = np.array(robot.q_rest if q is None else q, dtype=float)
    q_origin = robot.with_base(q_rest, Pose.planar(0.0, 0.0, 0.0, scene.floor_height), height)
    body = _RobotGeometry(robot, q_origin)
    world = _SceneGeometry(scene)
    hits = _collisions(body, world, x0, y0, yaw, first=False)
    if not hits:
        return Standing(name, asked, named, asked, height)
    hit = max(hits, key=lambda h: h[1])
    bounded = scene.bounds.contains((x0, y0))
    for k in range(1, int(round(REACH / STEP)) + 1):
        for dx, dy in _ring(k * STEP, yaw):
            x, y = x0 + dx, y0 + dy
            if bounded and not scene.bounds.contains((x, y)):
                continue
            if not _collisions(body, world, x, y, yaw, first=True):
                spot = Pose.planar(x, y, yaw, float(asked.translation[2]))
                return Standing(name, asked, named, spot, height, hit[0], hit[1])
    raise SceneError(
        f"{name} at ({x0:.2f}, {y0:.2f}) is in collision with '{hit[0]}' "
        f"({hit[1] * 1000:.0f} mm), and no collision-free spot with the same heading is "
        f"within {REACH:g} m of it inside the scene's bounds: give {name} a placement "
        "in open floor", file=scene.source, field=field)
