"""The MuJoCo model of a robot in its scene, built from the robot's and the scene's files.

:func:`build` turns a loaded :class:`~taskmatrix.robot.model.Robot` (URDF, SRDF and profile,
as the robot layer reads them) and a :class:`~taskmatrix.world.scene.Scene` into a
``mujoco.MjModel`` through ``mujoco.MjSpec``; no MJCF is written by hand for any robot.

What is built from what:

- **Bodies and joints** from the robot's Pinocchio model, the reduced one that taskmatrix
  plans with: one MuJoCo body per Pinocchio joint, placed as Pinocchio places it
  (``jointPlacements``), with one hinge or slide joint about the joint's axis (its motion
  subspace). So the links fixed to a joint ride on its body, the profile's locked joints
  (a humanoid's legs at ``standing``, TIAGo's wheels) are welded at their locked values, and
  the root is turned so that the profile's ``base.front`` lies along +x, exactly as the
  robot layer does. The forward kinematics agree with Pinocchio's to rounding
  (``tests/test_mujoco_model.py``). MuJoCo's own URDF importer
  (``MjSpec.from_string``) is not used: it knows nothing of the profile (the locked joints,
  the front, the base, the mount), and each of those steps would be redone on its output.
- **The base**: a planar base is a root body at the standing height with three joints,
  ``base_x`` and ``base_y`` (slides along the world's x and y) and ``base_yaw`` (a hinge
  about z), the robot layer's composite joint. A fixed base has no joint: its root body is
  welded to the world where the state's ``mount_x``, ``mount_y``, ``mount_z`` and
  ``mount_yaw`` put it (the scene's placement and height). **Balance is not simulated**: a
  humanoid's legs are welded to its planar base, which slides on the floor as the robot
  layer's does (walking abstracted); the root's geoms do not touch the floor.
- **Inertias** from the URDF, through Pinocchio (per joint, the links it carries combined):
  mass, centre of mass and the full inertia tensor; MuJoCo's ``boundmass`` (1e-4 kg) and
  ``boundinertia`` (1e-8 kg m^2) give massless links of a moving body a floor, and
  ``balanceinertia`` mends a tensor that breaks the triangle inequality.
- **The robot's weight is compensated** (``gravcomp = 1`` on every robot body), as the
  ``pd`` and ``computed-torque`` trackers of :mod:`taskmatrix.skills.pinocchio.tracking` add
  ``g(q)``: the actuators carry what the robot holds and touches, not its own links. Gravity
  (-9.81 m/s^2 along z) acts on everything else.
- **Joints and limits**: every configuration entry a task drives is a MuJoCo joint, in the
  same order; position limits from the robot (a continuous joint is unlimited);
  ``armature`` (the profile's ``gains.armature``, 0.05 kg m^2 by default) on every joint.
- **Actuators**: one position actuator per driven entry (the base's three, the arms', the
  head's, every finger joint), named like the entry: ``kp = gains.kp * M_ii`` and
  ``kv = gains.kd * M_ii`` with ``M_ii`` the diagonal of the joint-space inertia at the
  build configuration (armature included), the ``pd`` tracker's law (``gains.kp`` 400 s^-2,
  ``gains.kd`` 40 s^-1 by default: 20 rad/s, critically damped); the control range is the
  joint's limits, the force range the URDF's ``effort`` where it gives one.
- **Collision geometry** from the robot's collision model (the URDF's ``<collision>``, as
  Pinocchio and coal loaded it, scaled): boxes, cylinders, spheres and capsules as MuJoCo
  primitives, a mesh as the STLs of the convex hulls of its pieces, cut until each hull
  stands out of the mesh by at most :data:`MESH_TOLERANCE` (:mod:`.meshes`, cached by
  content; MuJoCo collides a mesh as its hull, and decodes no ``.dae``). Visual geometry is
  left out.
- **Self-collision**: exactly the pairs the robot layer checks (every pair of geometries
  less the SRDF's disabled pairs and those on one joint): two bodies all of whose pairs are
  checked collide through MuJoCo's own detection (its parent-child filter off); two bodies
  with a disabled pair between them are an ``exclude``, and their checked pairs explicit
  ``pair`` s. So the pairs the SRDF disables make no contact.
- **The scene**: a floor plane at ``floor_height``; fixtures (``fixed``) as static geoms of
  the world body; movable objects as free bodies with their scene mass (shared among their
  parts by volume; inertia from the shapes) and their ``friction``; an object with a
  scripted ``motion`` as a mocap body (moved, not simulated). Removed objects are left out;
  agents are not built.
- **Friction**: an object's geoms have its ``friction`` (the scene field, default
  :data:`~taskmatrix.world.scene.DEFAULT_FRICTION`) and priority 1, so a contact of an object
  with a fixture, the floor or the robot uses the object's coefficient; two objects use the
  larger. A fixture's geoms have its own ``friction`` (the same field), robot links and the
  floor the default; a fixture's contact with the robot uses the larger. Objects' contacts
  have ``condim`` 6 (sliding, torsional and rolling friction).
- **Options**: time step :data:`TIMESTEP`, the ``implicitfast`` integrator, gravity.

The map between taskmatrix's configuration ``q`` (``robot.nq`` entries) and MuJoCo's
``qpos``: the robot layer stores a continuous joint as one entry, its angle (not Pinocchio's
cos and sin: :func:`~taskmatrix.robot.model.continuous_as_revolute`), and every driven entry
is a one-degree-of-freedom joint, so the map is one entry to one entry:
``qpos[MujocoModel.qpos_addresses[k]] == q[MujocoModel.q_indices[k]]`` (and the same for the
velocity with ``dof_addresses``), both ways: :meth:`MujocoModel.set_configuration`,
:meth:`MujocoModel.configuration`. A fixed base's four mount entries have no MuJoCo joint:
they are the build's (:attr:`MujocoModel.q_build`). Objects' free joints come after the
robot's joints in ``qpos`` (7 entries: position, then the quaternion w, x, y, z).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import mujoco
import numpy as np
import pinocchio as pin

from taskmatrix.backends.mujoco.meshes import cache_dir, hull_file, hull_files
from taskmatrix.errors import RobotDescriptionError
from taskmatrix.robot.model import BASE_JOINT, MOUNT_JOINT, Robot
from taskmatrix.world.pose import FloatArray, Pose
from taskmatrix.world.scene import DEFAULT_FRICTION, Scene, SceneObject
from taskmatrix.world.shapes import Box, Capsule, Cylinder, Mesh, Shape, Sphere, read_mesh_vertices
from taskmatrix.world.state import WorldState

TIMESTEP = 0.002
"""Seconds per MuJoCo step."""
DEFAULT_GAINS = {"kp": 400.0, "kd": 40.0, "armature": 0.05}
"""The ``pd`` tracker's gains (:mod:`taskmatrix.skills.pinocchio.tracking`), when the
profile's ``gains`` give none: ``kp`` s^-2, ``kd`` s^-1, ``armature`` kg m^2."""
MESH_TOLERANCE = 0.01
"""Metres: a robot's collision mesh whose convex hull stands out of it by more is cut into
pieces until each piece's hull stands out by no more, each collided as its hull
(:func:`~taskmatrix.backends.mujoco.meshes.pieces`)."""
MESH_DEPTH = 3
"""The most cuts in a robot's collision mesh along one branch (up to 8 pieces)."""
TORSIONAL_FRICTION = 0.005
"""Metres: an object's torsional friction (MuJoCo's default)."""
ROLLING_FRICTION = 0.0001
"""Metres: an object's rolling friction (MuJoCo's default)."""

# contype / conaffinity bits: two geoms touch when one's contype meets the other's conaffinity
_SCENE_BIT, _ROBOT_BIT, _FLOOR_BIT = 1, 2, 4
FLOOR = "floor"
"""The name of the floor plane's geom."""
SCENE_PREFIX = "scene/"
"""Bodies and geoms of the scene are named ``scene/<object>`` and ``scene/<object>/<part>``."""


class MujocoModelError(RobotDescriptionError):
    """The MuJoCo model of a robot or a scene cannot be built (MuJoCo's compiler refused)."""


@dataclass(frozen=True, eq=False)
class MujocoModel:
    """A compiled MuJoCo model of a robot in a scene, and how it maps onto taskmatrix's names.

    Attributes:
        model: the compiled ``mujoco.MjModel``.
        robot: the robot's name.
        coordinate_names: the robot's configuration entries (``robot.coordinate_names``).
        q_indices: shape (k,), int: the entries of ``q`` that are MuJoCo joints, increasing.
        qpos_addresses: shape (k,): where each of those is in ``qpos``.
        dof_addresses: shape (k,): where each of those is in ``qvel``.
        actuators: shape (k,): the position actuator of each (its id).
        q_build: shape (nq,): the configuration the model was built at (a fixed base's
            mount entries, which MuJoCo does not carry, are these).
        robot_bodies: ids of the robot's bodies (one per Pinocchio joint), by link name.
        objects: ids of the movable objects' bodies (free or mocap), by object name.
        object_qpos: ``qpos`` address of each free object's joint (7 entries), by name.
        mocap: mocap index of each object with a scripted motion, by name.
        sites: ids of the robot's frames: every link (URDF name), the profile's frames,
            and ``hand.<side>`` and ``head.view`` by role.
        geom_owner: for each geom id, what it belongs to: ``robot:<link>`` (the URDF link
            whose collision geometry it is), ``scene:<name>`` or ``floor``.
        meshes_written: hull files written by this build (0 when the cache had them all).
        build_seconds: wall-clock seconds the build took.
    """

    model: mujoco.MjModel
    robot: str
    coordinate_names: tuple[str, ...]
    q_indices: np.ndarray
    qpos_addresses: np.ndarray
    dof_addresses: np.ndarray
    actuators: np.ndarray
    q_build: FloatArray
    robot_bodies: dict[str, int]
    objects: dict[str, int]
    object_qpos: dict[str, int]
    mocap: dict[str, int]
    sites: dict[str, int]
    geom_owner: tuple[str, ...]
    meshes_written: int = 0
    build_seconds: float = 0.0
    _robot_body_set: frozenset[int] = field(default=frozenset(), repr=False)

    # -- configuration -------------------------------------------------------------------
    def set_configuration(self, data: mujoco.MjData, q: FloatArray) -> None:
        """Write the robot's configuration ``q`` (nq,) into ``data.qpos``."""
        values = np.asarray(q, dtype=float).reshape(len(self.coordinate_names))
        data.qpos[self.qpos_addresses] = values[self.q_indices]

    def configuration(self, data: mujoco.MjData) -> FloatArray:
        """The robot's configuration ``q`` (nq,) that ``data.qpos`` holds."""
        q = np.array(self.q_build, dtype=float)
        q[self.q_indices] = data.qpos[self.qpos_addresses]
        return q

    def velocity(self, data: mujoco.MjData) -> FloatArray:
        """The robot's joint velocities (nq,; 0 for a fixed base's mount) in ``data.qvel``."""
        v = np.zeros(len(self.coordinate_names))
        v[self.q_indices] = data.qvel[self.dof_addresses]
        return v

    def set_targets(self, data: mujoco.MjData, q: FloatArray) -> None:
        """Set every position actuator's target to the configuration ``q`` (nq,)."""
        values = np.asarray(q, dtype=float).reshape(len(self.coordinate_names))
        data.ctrl[self.actuators] = values[self.q_indices]

    # -- objects ----------------------------------------------------------------------------
    def object_pose(self, data: mujoco.MjData, name: str) -> Pose:
        """``T_world_object`` of a movable object (after ``mj_kinematics`` or a step)."""
        body = self._object(name)
        return Pose(np.array(data.xmat[body]).reshape(3, 3), np.array(data.xpos[body]))

    def set_object_pose(self, data: mujoco.MjData, name: str, pose: Pose) -> None:
        """Put a movable object at ``pose`` (its free joint's ``qpos``, or its mocap pose)."""
        self._object(name)
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, np.asarray(pose.rotation, dtype=float).reshape(9))
        if name in self.mocap:
            data.mocap_pos[self.mocap[name]] = pose.translation
            data.mocap_quat[self.mocap[name]] = quat
            return
        adr = self.object_qpos[name]
        data.qpos[adr:adr + 3] = pose.translation
        data.qpos[adr + 3:adr + 7] = quat

    def object_speed(self, data: mujoco.MjData, name: str) -> float:
        """Metres per second: the speed of a free object's origin."""
        body = self._object(name)
        jnt = int(self.model.body_jntadr[body])
        if jnt < 0:
            return 0.0
        dof = int(self.model.jnt_dofadr[jnt])
        return float(np.linalg.norm(data.qvel[dof:dof + 3]))

    def _object(self, name: str) -> int:
        if name not in self.objects:
            raise KeyError(f"no movable object '{name}' in the MuJoCo model; known: "
                           f"{', '.join(self.objects) or 'none'}")
        return self.objects[name]

    # -- data --------------------------------------------------------------------------------
    def make_data(self, state: WorldState | None = None) -> mujoco.MjData:
        """A ``MjData`` at the build configuration (or ``state``'s robot configuration and
        object poses), the actuators holding it, kinematics computed.
        """
        data = mujoco.MjData(self.model)
        q = self.q_build if state is None else state.q
        self.set_configuration(data, q)
        self.set_targets(data, q)
        if state is not None:
            for name in self.objects:
                if name in state.object_poses:
                    self.set_object_pose(data, name, state.object_poses[name])
        mujoco.mj_forward(self.model, data)
        return data

    def is_robot_geom(self, geom: int) -> bool:
        """Whether geom ``geom`` is one of the robot's."""
        return int(self.model.geom_bodyid[geom]) in self._robot_body_set

    def contacts(self, data: mujoco.MjData) -> list[tuple[str, str, float]]:
        """The contacts in ``data``: (owner of one geom, owner of the other, distance in
        metres, negative when they interpenetrate); owners as :attr:`geom_owner` names them.
        """
        out = []
        for k in range(int(data.ncon)):
            c = data.contact[k]
            out.append((self.geom_owner[int(c.geom1)], self.geom_owner[int(c.geom2)],
                        float(c.dist)))
        return out


# -- building -----------------------------------------------------------------------------------


def _quat(rotation: FloatArray) -> FloatArray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rotation, dtype=float).reshape(9))
    return quat


def _place(element: mujoco.MjsBody | mujoco.MjsGeom | mujoco.MjsSite, pose: pin.SE3 | Pose
           ) -> None:
    element.pos = np.asarray(pose.translation, dtype=float)
    element.quat = _quat(pose.rotation)


def _link_names(model: pin.Model) -> dict[int, str]:
    """A unique name for each Pinocchio joint's body: its first link (BODY frame)."""
    names: dict[int, str] = {}
    taken: set[str] = set()
    for frame in model.frames:
        j = int(frame.parentJoint)
        if j == 0 or j in names or frame.type != pin.FrameType.BODY:
            continue
        name = str(frame.name)
        if name not in taken:
            names[j] = name
            taken.add(name)
    for j in range(1, model.njoints):
        if j not in names:
            names[j] = f"joint:{model.names[j]}"
    return names


def _set_inertia(body: mujoco.MjsBody, inertia: pin.Inertia) -> None:
    body.explicitinertial = True
    body.mass = max(float(inertia.mass), 0.0)
    body.ipos = np.asarray(inertia.lever, dtype=float)
    body.iquat = np.array([1.0, 0.0, 0.0, 0.0])
    tensor = np.asarray(inertia.inertia, dtype=float)  # about the centre of mass
    body.fullinertia = np.array([tensor[0, 0], tensor[1, 1], tensor[2, 2], tensor[0, 1],
                                 tensor[0, 2], tensor[1, 2]])


def _robot_geoms(spec: mujoco.MjSpec, body: mujoco.MjsBody,
                 geometry_object: pin.GeometryObject, root: bool, written: list[int]
                 ) -> list[str]:
    """The MuJoCo geoms of one collision geometry (a mesh: one per piece); their names."""
    import coal

    g = geometry_object.geometry
    name = str(geometry_object.name)
    geoms: list[mujoco.MjsGeom] = []
    if isinstance(g, coal.Box | coal.Sphere | coal.Cylinder | coal.Capsule):
        geom = body.add_geom(name=name)
        if isinstance(g, coal.Box):
            geom.type = mujoco.mjtGeom.mjGEOM_BOX
            geom.size = np.asarray(g.halfSide, dtype=float)
        elif isinstance(g, coal.Sphere):
            geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
            geom.size = np.array([g.radius, 0.0, 0.0])
        else:
            geom.type = (mujoco.mjtGeom.mjGEOM_CYLINDER if isinstance(g, coal.Cylinder)
                         else mujoco.mjtGeom.mjGEOM_CAPSULE)
            geom.size = np.array([g.radius, g.halfLength, 0.0])
        geoms.append(geom)
    elif hasattr(g, "vertices") and hasattr(g, "tri_indices"):
        vertices = np.asarray(g.vertices(), dtype=float).reshape(-1, 3)

        def triangles() -> np.ndarray:
            return np.array([(t[0], t[1], t[2]) for t in
                             (g.tri_indices(k) for k in range(int(g.num_tris)))],
                            dtype=np.int64).reshape(-1, 3)

        def distance(points: FloatArray) -> FloatArray:  # to the mesh's surface
            dot = coal.Sphere(1e-9)
            request = coal.DistanceRequest()
            return np.array([coal.distance(g, coal.Transform3s(), dot,
                                           coal.Transform3s(np.eye(3), p), request,
                                           coal.DistanceResult()) for p in points])

        paths, new = hull_files(vertices, triangles, distance, MESH_TOLERANCE, MESH_DEPTH)
        written[0] += new
        for k, path in enumerate(paths):
            mesh_name = f"mesh/{path.parent.name}/{path.stem}"
            if spec.mesh(mesh_name) is None:
                spec.add_mesh(name=mesh_name, file=str(path))
            piece = body.add_geom(name=name if k == 0 else f"{name}#{k}")
            piece.type = mujoco.mjtGeom.mjGEOM_MESH
            piece.meshname = mesh_name
            geoms.append(piece)
    else:
        raise MujocoModelError(f"collision geometry '{name}' is a {type(g).__name__}, which "
                               "has no MuJoCo counterpart")
    for geom in geoms:
        _place(geom, geometry_object.placement)
        geom.contype = _ROBOT_BIT
        geom.conaffinity = _SCENE_BIT | _ROBOT_BIT | (0 if root else _FLOOR_BIT)
        geom.friction = np.array([DEFAULT_FRICTION, TORSIONAL_FRICTION, ROLLING_FRICTION])
        geom.rgba = np.array([0.6, 0.6, 0.65, 1.0])
    return [str(geom.name) for geom in geoms]


def _add_robot(spec: mujoco.MjSpec, robot: Robot, q: FloatArray, written: list[int]
               ) -> tuple[dict[int, str], list[list[str]]]:
    """The robot's bodies, joints, geoms and sites: the body names by Pinocchio joint, and
    the MuJoCo geoms of each collision geometry.
    """
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    names = _link_names(model)
    gains = dict(DEFAULT_GAINS)
    gains.update(robot.profile.gains)
    fixed = robot.profile.base.type == "fixed"
    bodies: dict[int, mujoco.MjsBody] = {}
    for j in range(1, model.njoints):
        parent = spec.worldbody if model.parents[j] == 0 else bodies[int(model.parents[j])]
        body = parent.add_body(name=names[j])
        _place(body, data.oMi[1] if (j == 1 and fixed) else model.jointPlacements[j])
        _set_inertia(body, model.inertias[j])
        body.gravcomp = 1.0
        bodies[j] = body
        jname = str(model.names[j])
        if jname == MOUNT_JOINT:
            continue  # welded to the world where the state's mount entries put it
        axes: list[tuple[str, mujoco.mjtJoint, FloatArray]]
        if jname == BASE_JOINT:
            axes = [("base_x", mujoco.mjtJoint.mjJNT_SLIDE, np.array([1.0, 0.0, 0.0])),
                    ("base_y", mujoco.mjtJoint.mjJNT_SLIDE, np.array([0.0, 1.0, 0.0])),
                    ("base_yaw", mujoco.mjtJoint.mjJNT_HINGE, np.array([0.0, 0.0, 1.0]))]
        else:  # one degree of freedom: its motion subspace (linear; angular) in its frame
            S = np.asarray(data.joints[j].S, dtype=float).reshape(6)
            linear, angular = S[:3], S[3:]
            hinge = bool(np.linalg.norm(angular) > 0.5)
            axis = angular if hinge else linear
            axes = [(jname, mujoco.mjtJoint.mjJNT_HINGE if hinge else mujoco.mjtJoint.mjJNT_SLIDE,
                     axis / np.linalg.norm(axis))]
        for name, kind, axis in axes:
            iq = robot.coordinate_names.index(name)
            joint = body.add_joint(name=name, type=kind, axis=axis)
            joint.armature = float(gains["armature"])
            lo, hi = float(robot.lower[iq]), float(robot.upper[iq])
            if np.isfinite(lo) and np.isfinite(hi):
                joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
                joint.range = np.array([lo, hi])
            else:
                joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
    geoms = [_robot_geoms(spec, bodies[int(g.parentJoint)], g, int(g.parentJoint) == 1,
                          written) for g in robot.collision_model.geometryObjects]
    sites: dict[str, tuple[int, pin.SE3]] = {}
    for frame in model.frames:
        if frame.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME) and frame.parentJoint:
            sites.setdefault(str(frame.name), (int(frame.parentJoint), frame.placement))
    for side, hand in robot.hands.items():
        f = model.frames[hand.grasp_frame_id]
        sites[f"hand.{side}"] = (int(f.parentJoint), f.placement)
    if robot.head is not None:
        f = model.frames[robot.head.view_frame_id]
        sites["head.view"] = (int(f.parentJoint), f.placement)
    for name, (j, placement) in sites.items():
        site = bodies[j].add_site(name=name)
        _place(site, placement)
        site.group = 4
    return names, geoms


def _self_collision(spec: mujoco.MjSpec, robot: Robot, names: dict[int, str],
                    geoms: list[list[str]]) -> None:
    """Let the robot's geoms touch each other exactly where the robot layer checks them.

    Two bodies (Pinocchio joints) all of whose geometry pairs the robot layer checks collide
    as MuJoCo finds them (MuJoCo's parent-child filter is off: a checked pair of neighbours
    is checked). Two bodies some or all of whose pairs it does not check (the SRDF
    disables them) are an ``exclude``, and each pair it does check between them is an
    explicit ``pair``. So a pair the SRDF disables never touches, and the explicit pairs,
    which MuJoCo tests one by one every step, are few.
    """
    cm = robot.collision_model
    checked = {frozenset((p.first, p.second)) for p in cm.collisionPairs}
    by_body: dict[int, list[int]] = {}
    for i, g in enumerate(cm.geometryObjects):
        by_body.setdefault(int(g.parentJoint), []).append(i)
    bodies = sorted(by_body)
    for k, a in enumerate(bodies):
        for b in bodies[k + 1:]:
            pairs = [frozenset((i, j)) for i in by_body[a] for j in by_body[b]]
            keep = [p for p in pairs if p in checked]
            if len(keep) == len(pairs):
                continue  # every pair checked: MuJoCo's own collision detection finds them
            spec.add_exclude(bodyname1=names[a], bodyname2=names[b])
            for pair in keep:
                i, j = sorted(pair)
                for ga in geoms[i]:
                    for gb in geoms[j]:
                        spec.add_pair(geomname1=ga, geomname2=gb)


def _add_actuators(spec: mujoco.MjSpec, robot: Robot, q: FloatArray) -> None:
    gains = dict(DEFAULT_GAINS)
    gains.update(robot.profile.gains)
    model = robot.model
    data = model.createData()
    M = pin.crba(model, data, q)
    effort = np.asarray(model.effortLimit, dtype=float)
    for joint in spec.joints:
        name = str(joint.name)
        iq = robot.coordinate_names.index(name)
        inertia = float(M[iq, iq]) + float(gains["armature"])  # nq == nv: one entry each
        actuator = spec.add_actuator(name=name, target=name,
                                     trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_position(kp=gains["kp"] * inertia, kv=gains["kd"] * inertia)
        if joint.limited == mujoco.mjtLimited.mjLIMITED_TRUE:
            actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            actuator.ctrlrange = np.array(joint.range)
        else:
            actuator.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        limit = effort[iq]
        if np.isfinite(limit) and 0.0 < limit < 1e30:
            actuator.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
            actuator.forcerange = np.array([-limit, limit])


def shape_volume(shape: Shape) -> float:
    """Cubic metres: a shape's volume (a mesh's: its convex hull's)."""
    from scipy.spatial import ConvexHull

    if isinstance(shape, Box):
        return float(np.prod(shape.size))
    if isinstance(shape, Sphere):
        return float(4.0 / 3.0 * np.pi * shape.radius ** 3)
    if isinstance(shape, Cylinder):
        return float(np.pi * shape.radius ** 2 * shape.length)
    if isinstance(shape, Capsule):
        return float(np.pi * shape.radius ** 2 * shape.length
                     + 4.0 / 3.0 * np.pi * shape.radius ** 3)
    vertices = read_mesh_vertices(shape.path) * shape.scale
    return float(ConvexHull(vertices, qhull_options="QJ").volume)


def _scene_geom(spec: mujoco.MjSpec, body: mujoco.MjsBody, obj: SceneObject, index: int,
                T_body_part: Pose, written: list[int]) -> mujoco.MjsGeom:
    part = obj.parts[index]
    shape = part.shape
    geom = body.add_geom(name=f"{SCENE_PREFIX}{obj.name}/{part.name}")
    if isinstance(shape, Box):
        geom.type = mujoco.mjtGeom.mjGEOM_BOX
        geom.size = shape.size / 2.0
    elif isinstance(shape, Sphere):
        geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
        geom.size = np.array([shape.radius, 0.0, 0.0])
    elif isinstance(shape, Cylinder):
        geom.type = mujoco.mjtGeom.mjGEOM_CYLINDER
        geom.size = np.array([shape.radius, shape.length / 2.0, 0.0])
    elif isinstance(shape, Capsule):
        geom.type = mujoco.mjtGeom.mjGEOM_CAPSULE
        geom.size = np.array([shape.radius, shape.length / 2.0, 0.0])
    else:
        assert isinstance(shape, Mesh)
        path, new = hull_file(read_mesh_vertices(shape.path) * shape.scale)
        written[0] += int(new)
        mesh_name = f"mesh/{path.stem}"
        if spec.mesh(mesh_name) is None:
            spec.add_mesh(name=mesh_name, file=str(path))
        geom.type = mujoco.mjtGeom.mjGEOM_MESH
        geom.meshname = mesh_name
    _place(geom, T_body_part)
    geom.rgba = np.asarray(obj.color, dtype=float)
    geom.contype = _SCENE_BIT
    geom.conaffinity = _SCENE_BIT | _ROBOT_BIT
    geom.friction = np.array([obj.friction, TORSIONAL_FRICTION, ROLLING_FRICTION])
    if not obj.fixed:  # its contacts take its friction, with torsion and rolling
        geom.priority = 1
        geom.condim = 6
    return geom


def _add_scene(spec: mujoco.MjSpec, scene: Scene, poses: dict[str, Pose],
               removed: set[str], written: list[int]) -> None:
    floor = spec.worldbody.add_geom(name=FLOOR, type=mujoco.mjtGeom.mjGEOM_PLANE,
                                    size=np.array([0.0, 0.0, 1.0]))
    floor.pos = np.array([0.0, 0.0, scene.floor_height])
    floor.contype = _FLOOR_BIT
    floor.conaffinity = _SCENE_BIT
    floor.friction = np.array([DEFAULT_FRICTION, TORSIONAL_FRICTION, ROLLING_FRICTION])
    for name, obj in scene.objects.items():
        if name in removed:
            continue
        pose = poses.get(name, obj.pose)
        if obj.fixed:
            for i, part in enumerate(obj.parts):
                _scene_geom(spec, spec.worldbody, obj, i, pose @ part.T_object_part, written)
            continue
        body = spec.worldbody.add_body(name=f"{SCENE_PREFIX}{name}")
        _place(body, pose)
        if obj.motion is not None:
            body.mocap = True
        else:
            body.add_freejoint(name=f"{SCENE_PREFIX}{name}")
        volumes = np.array([shape_volume(p.shape) for p in obj.parts])
        for i, part in enumerate(obj.parts):
            geom = _scene_geom(spec, body, obj, i, part.T_object_part, written)
            geom.mass = float(obj.mass * volumes[i] / volumes.sum())


def build(robot: Robot, state: WorldState | None = None, scene: Scene | None = None
          ) -> MujocoModel:
    """The MuJoCo model of ``robot`` in ``scene`` (default: ``state``'s), compiled.

    The robot stands where ``state.q`` puts it (a fixed base is welded there; a planar
    base's and every joint's starting values are :meth:`MujocoModel.make_data`'s), objects
    where ``state.object_poses`` puts them; without a state, the robot at rest at the
    origin and the objects where the scene file puts them. Without a scene either, the robot
    alone on a floor at z = 0. What is built from what: the module's docstring.

    Raises:
        MujocoModelError: MuJoCo's compiler refuses the model (the message says why).
    """
    start = time.perf_counter()
    if scene is None and state is not None:
        scene = state.scene
    q = (np.array(state.q, dtype=float) if state is not None
         else robot.with_base(robot.q_rest, Pose.identity()))
    spec = mujoco.MjSpec()
    spec.modelname = f"{robot.name}" + (f" in {scene.name}" if scene is not None else "")
    spec.compiler.autolimits = False
    spec.compiler.degree = False  # ranges in radians
    spec.compiler.boundmass = 1e-4
    spec.compiler.boundinertia = 1e-8
    spec.compiler.balanceinertia = True
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.gravity = np.array([0.0, 0.0, -9.81])
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_FILTERPARENT  # _self_collision
    written = [0]
    names, geoms = _add_robot(spec, robot, q, written)
    _add_actuators(spec, robot, q)
    _self_collision(spec, robot, names, geoms)
    if scene is not None:
        poses = state.object_poses if state is not None else {}
        removed = state.removed if state is not None else set()
        _add_scene(spec, scene, poses, removed, written)
    else:
        floor = spec.worldbody.add_geom(name=FLOOR, type=mujoco.mjtGeom.mjGEOM_PLANE,
                                        size=np.array([0.0, 0.0, 1.0]))
        floor.contype, floor.conaffinity = _FLOOR_BIT, _SCENE_BIT
    try:
        model = spec.compile()
    except ValueError as exc:
        raise MujocoModelError(f"the MuJoCo model of robot '{robot.name}' does not compile: "
                               f"{exc}", file=robot.profile.path) from exc
    return _wrap(model, robot, q, names, geoms, written[0], time.perf_counter() - start)


def _wrap(model: mujoco.MjModel, robot: Robot, q: FloatArray, names: dict[int, str],
          geoms: list[list[str]], written: int, seconds: float) -> MujocoModel:
    coordinates = tuple(robot.coordinate_names)
    q_indices, qpos, dofs, actuators = [], [], [], []
    for iq, name in enumerate(coordinates):
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if jid < 0:
            continue
        q_indices.append(iq)
        qpos.append(int(model.jnt_qposadr[jid]))
        dofs.append(int(model.jnt_dofadr[jid]))
        actuators.append(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name))
    robot_bodies = {n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n)
                    for n in names.values()}
    objects: dict[str, int] = {}
    object_qpos: dict[str, int] = {}
    mocap: dict[str, int] = {}
    for b in range(model.nbody):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or ""
        if not name.startswith(SCENE_PREFIX):
            continue
        obj = name[len(SCENE_PREFIX):]
        objects[obj] = b
        if model.body_mocapid[b] >= 0:
            mocap[obj] = int(model.body_mocapid[b])
        elif model.body_jntadr[b] >= 0:
            object_qpos[obj] = int(model.jnt_qposadr[model.body_jntadr[b]])
    sites = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, s) or str(s): s
             for s in range(model.nsite)}
    robot_set = frozenset(robot_bodies.values())
    link_of = {name: link for names, link in zip(geoms, robot.geometry_links, strict=True)
               for name in names}
    owners = []
    for g in range(model.ngeom):
        b = int(model.geom_bodyid[g])
        gname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        if b in robot_set:
            owners.append(f"robot:{link_of.get(gname, gname)}")
        elif gname == FLOOR:
            owners.append(FLOOR)
        else:
            owners.append("scene:" + gname[len(SCENE_PREFIX):].split("/")[0])
    return MujocoModel(
        model=model, robot=robot.name, coordinate_names=coordinates,
        q_indices=np.array(q_indices, dtype=int), qpos_addresses=np.array(qpos, dtype=int),
        dof_addresses=np.array(dofs, dtype=int), actuators=np.array(actuators, dtype=int),
        q_build=np.array(q, dtype=float), robot_bodies=robot_bodies, objects=objects,
        object_qpos=object_qpos, mocap=mocap, sites=sites, geom_owner=tuple(owners),
        meshes_written=written, build_seconds=seconds, _robot_body_set=robot_set)


__all__ = ["MujocoModel", "MujocoModelError", "build", "cache_dir", "shape_volume"]
