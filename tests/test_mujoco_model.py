"""The MuJoCo model of each bundled robot in the living room, on the real mujoco.

Built from the same files as the kinematic model: it compiles, actuates every driven joint,
agrees with Pinocchio's forward kinematics, holds the rest posture without touching itself or
the scene, and lets a ball and a cup dropped onto the table settle there.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from taskmatrix.backends.mujoco import MujocoModel, build
from taskmatrix.backends.mujoco.model import FLOOR
from taskmatrix.robot.model import MOUNT_COORDINATES, Robot, bundled_robots, load_robot
from taskmatrix.runtime.api import scene_path
from taskmatrix.skills.pinocchio.world import place
from taskmatrix.world.pose import Pose
from taskmatrix.world.scene import Scene, load_scene
from taskmatrix.world.state import WorldState

ROBOTS = tuple(bundled_robots())  # every one: a bundled robot that fails to build fails
TABLE_TOP = 0.75  # metres: the living room's table surface


@pytest.fixture(scope="module")
def living_room() -> Scene:
    return load_scene(scene_path("living_room"))


@pytest.fixture(scope="module", params=ROBOTS)
def built(request: pytest.FixtureRequest, living_room: Scene
          ) -> tuple[Robot, WorldState, MujocoModel]:
    robot = load_robot(request.param)
    state, _ = place(robot, living_room)
    return robot, state, build(robot, state)


def frame_of_site(robot: Robot, site: str) -> int:
    """The Pinocchio frame a site of the model stands for."""
    if site.startswith("hand."):
        return robot.hand(site[len("hand."):]).grasp_frame_id
    if site == "head.view":
        assert robot.head is not None
        return robot.head.view_frame_id
    return robot.frame_id(site)


def test_compiles_with_an_actuator_for_every_driven_joint(built) -> None:
    robot, _, m = built
    mount = robot.profile.base.type == "fixed"
    driven = [n for n in robot.coordinate_names if not (mount and n in MOUNT_COORDINATES)]
    assert len(driven) == robot.dof
    assert m.model.nu == len(driven)
    names = [mujoco.mj_id2name(m.model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in m.actuators]
    assert names == driven
    for a in m.actuators:  # each drives the joint of its name, as a position servo
        joint = mujoco.mj_id2name(m.model, mujoco.mjtObj.mjOBJ_JOINT,
                                  int(m.model.actuator_trnid[a, 0]))
        assert joint == mujoco.mj_id2name(m.model, mujoco.mjtObj.mjOBJ_ACTUATOR, a)
        assert m.model.actuator_gainprm[a, 0] > 0
        assert m.model.actuator_biasprm[a, 1] == -m.model.actuator_gainprm[a, 0]
    fingers = {j for hand in robot.hands.values() for j in hand.fingers.joints}
    assert fingers and fingers <= set(names)
    # the joints' limits are the robot's, in radians (not MuJoCo's default degrees)
    for k, iq in enumerate(m.q_indices):
        jid = mujoco.mj_name2id(m.model, mujoco.mjtObj.mjOBJ_JOINT, robot.coordinate_names[iq])
        assert int(m.model.jnt_qposadr[jid]) == m.qpos_addresses[k]
        if robot.continuous[iq]:
            assert not m.model.jnt_limited[jid]
        else:
            assert np.allclose(m.model.jnt_range[jid], [robot.lower[iq], robot.upper[iq]])


def test_the_gains_are_the_pd_trackers() -> None:
    from taskmatrix.backends.mujoco import model
    from taskmatrix.skills.pinocchio import tracking

    assert model.DEFAULT_GAINS == tracking.DEFAULT_GAINS  # a copy: the layers are siblings


def test_inertias_and_masses(built, living_room: Scene) -> None:
    robot, _, m = built
    # the robot's mass is the URDF's, its locked legs and fixed links included
    urdf_mass = sum(float(i.mass) for i in robot.model.inertias[1:])
    robot_mass = sum(float(m.model.body_mass[b]) for b in m.robot_bodies.values())
    assert robot_mass == pytest.approx(urdf_mass, rel=1e-3)
    # every movable object is a free body with the scene's mass and friction
    for obj in living_room.movable_objects:
        body = m.objects[obj.name]
        assert m.model.body_jntnum[body] == 1
        assert m.model.jnt_type[m.model.body_jntadr[body]] == mujoco.mjtJoint.mjJNT_FREE
        assert float(m.model.body_mass[body]) == pytest.approx(obj.mass, rel=1e-6)
        geoms = range(m.model.body_geomadr[body],
                      m.model.body_geomadr[body] + m.model.body_geomnum[body])
        assert [float(m.model.geom_friction[g, 0]) for g in geoms] == \
            [obj.friction] * len(obj.parts)
    assert m.model.opt.gravity[2] == pytest.approx(-9.81)


def test_forward_kinematics_agree_with_pinocchio(built) -> None:
    robot, state, m = built
    data = mujoco.MjData(m.model)
    pdata = robot.model.createData()
    rng = np.random.default_rng(7)
    driven = np.zeros(robot.nq, dtype=bool)
    driven[m.q_indices] = True
    sites = dict(m.sites)
    assert {f"hand.{s}" for s in robot.hands} <= set(sites)
    links = {str(f.name) for f in robot.model.frames if f.type == pin.FrameType.BODY
             and f.parentJoint > 0}
    assert links <= set(sites)  # every link of the URDF, the locked and the fixed ones too
    worst_position = worst_rotation = 0.0
    for _ in range(20):
        q = rng.uniform(robot.sample_lower, robot.sample_upper)
        if robot.profile.base.type == "planar":  # within the room, not the base's limits
            q[:2] = rng.uniform(-2.0, 2.0, 2)
        q[~driven] = state.q[~driven]  # a fixed base's mount is the build's
        m.set_configuration(data, q)
        assert np.array_equal(m.configuration(data), q)  # the map, both ways
        mujoco.mj_kinematics(m.model, data)
        pin.framesForwardKinematics(robot.model, pdata, q)
        for site, sid in sites.items():
            expected = pdata.oMf[frame_of_site(robot, site)]
            worst_position = max(worst_position, float(np.linalg.norm(
                data.site_xpos[sid] - expected.translation)))
            worst_rotation = max(worst_rotation, float(np.max(np.abs(
                data.site_xmat[sid].reshape(3, 3) - expected.rotation))))
    assert worst_position < 1e-6
    assert worst_rotation < 1e-6


def test_rest_is_held_without_contact(built) -> None:
    robot, state, m = built
    data = m.make_data(state)
    touching: set[tuple[str, str]] = set()
    worst = 0.0
    while data.time < 1.0:
        mujoco.mj_step(m.model, data)
        for a, b, _ in m.contacts(data):
            if a.startswith("robot:") or b.startswith("robot:"):
                touching.add((a, b))
        worst = max(worst, float(np.max(np.abs(m.configuration(data) - state.q))))
    assert not touching, f"{robot.name} at rest touches: {sorted(touching)[:5]}"
    assert worst < 1e-2


def test_a_dropped_ball_and_cup_settle_on_the_table(built, living_room: Scene) -> None:
    robot, state, m = built
    data = m.make_data(state)
    drop = 0.05
    heights = {"ball": 0.033, "cup_1": 0.06}  # the sphere's radius, the cup's half length
    for name, half in heights.items():
        xy = living_room.object(name).pose.translation[:2]
        m.set_object_pose(data, name, Pose(np.eye(3), np.array([*xy, TABLE_TOP + half + drop])))
    mujoco.mj_forward(m.model, data)
    assert all(m.object_pose(data, n).translation[2] > TABLE_TOP + h + 0.04
               for n, h in heights.items())
    while data.time < 2.0:
        mujoco.mj_step(m.model, data)
    for name, half in heights.items():
        pose = m.object_pose(data, name)
        assert m.object_speed(data, name) < 1e-3, name
        assert pose.translation[2] == pytest.approx(TABLE_TOP + half, abs=1e-3), name
        assert np.linalg.norm(pose.translation[:2] - living_room.object(name).pose
                              .translation[:2]) < 2e-3, name
        assert pose.rotation[2, 2] > np.cos(np.radians(1.0)), name  # upright
    on_table = {(a, b) for a, b, _ in m.contacts(data)}
    assert ("scene:table", "scene:ball") in on_table or ("scene:ball", "scene:table") in on_table


def test_self_collision_pairs_are_the_robot_layers(built) -> None:
    robot, _, m = built
    model = m.model
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_FILTERPARENT
    excluded = set()
    for signature in model.exclude_signature:
        excluded.add(frozenset((int(signature) >> 16, int(signature) & 0xFFFF)))
    explicit = {frozenset((int(model.pair_geom1[p]), int(model.pair_geom2[p])))
                for p in range(model.npair)}
    robot_geoms = [g for g in range(model.ngeom) if m.is_robot_geom(g)]
    touching = set()  # the links whose geoms MuJoCo lets touch
    for k, a in enumerate(robot_geoms):
        for b in robot_geoms[k + 1:]:
            ba, bb = int(model.geom_bodyid[a]), int(model.geom_bodyid[b])
            if ba == bb:
                continue
            dynamic = frozenset((ba, bb)) not in excluded and bool(
                model.geom_contype[a] & model.geom_conaffinity[b]
                or model.geom_contype[b] & model.geom_conaffinity[a])
            if dynamic or frozenset((a, b)) in explicit:
                touching.add(frozenset((m.geom_owner[a], m.geom_owner[b])))
    checked = {frozenset((f"robot:{robot.geometry_links[p.first]}",
                          f"robot:{robot.geometry_links[p.second]}"))
               for p in robot.collision_model.collisionPairs}
    assert touching == checked  # exactly the pairs the robot layer checks ...
    assert robot.srdf is not None
    disabled = {frozenset((f"robot:{a}", f"robot:{b}"))
                for a, b, _ in robot.srdf.disabled_pairs}
    assert disabled and not touching & disabled  # ... so none the SRDF disables
    # the floor touches no geom of the root (a planar base slides on it; balance is not
    # simulated), and every other robot geom
    floor = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, FLOOR)
    root = m.robot_bodies[next(iter(m.robot_bodies))]
    for g in robot_geoms:
        meets = bool(model.geom_contype[floor] & model.geom_conaffinity[g]
                     or model.geom_contype[g] & model.geom_conaffinity[floor])
        assert meets == (int(model.geom_bodyid[g]) != root)


def test_a_fixed_base_is_welded_where_the_state_mounts_it(living_room: Scene) -> None:
    robot = load_robot("panda")
    state, _ = place(robot, living_room)
    state.q = robot.with_base(state.q, Pose.planar(0.3, -0.4, 0.7, 0.0), height=0.75)
    m = build(robot, state)
    data = m.make_data(state)
    pdata = robot.model.createData()
    pin.framesForwardKinematics(robot.model, pdata, state.q)
    root = robot.model.frames[robot.frame_id("panda_link0")]
    assert root.parentJoint == robot.root_joint
    sid = m.sites["panda_link0"]
    assert np.allclose(data.site_xpos[sid], pdata.oMf[robot.frame_id("panda_link0")]
                       .translation, atol=1e-9)
    assert data.site_xpos[sid][2] == pytest.approx(0.75)
    assert np.allclose(m.configuration(data)[:4], state.q[:4])  # the mount, as built
    body = m.robot_bodies[next(iter(m.robot_bodies))]
    assert m.model.body_weldid[body] == 0  # welded to the world: no joint


def test_dae_meshes_are_converted_once_into_a_cache_keyed_by_content(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, living_room: Scene) -> None:
    monkeypatch.setenv("TASKMATRIX_CACHE", str(tmp_path))
    robot = load_robot("tiago")  # COLLADA collision meshes
    assert any(str(g.meshPath).endswith(".dae") for g in robot.collision_model.geometryObjects)
    state, _ = place(robot, living_room)
    cold = build(robot, state)
    files = sorted((tmp_path / "mujoco").rglob("*.stl"))
    assert cold.meshes_written == len(files) > 0
    warm = build(robot, state)
    assert warm.meshes_written == 0
    assert sorted((tmp_path / "mujoco").rglob("*.stl")) == files
    meshes = int(np.sum(warm.model.geom_type == mujoco.mjtGeom.mjGEOM_MESH))
    assert meshes >= sum(1 for g in robot.collision_model.geometryObjects
                         if str(g.meshPath).endswith(".dae"))


CUBE_OBJ = "\n".join(
    [f"v {x} {y} {z}" for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    + ["f 1 3 4 2", "f 5 6 8 7", "f 1 2 6 5", "f 3 7 8 4", "f 1 5 7 3", "f 2 4 8 6"]) + "\n"

SCENE = """\
name: bits
bounds: {min: [-3, -3], max: [3, 3]}
fixtures:
  - name: bench
    shape: {box: [0.6, 0.4, 0.5]}
    pose: {xyz: [1.5, 1.5, 0.25]}
objects:
  - name: brick
    shape: {mesh: {path: cube.obj, scale: [0.05, 0.03, 0.02]}}
    pose: {xyz: [1.5, -1.5, 0.06]}
    mass: 0.4
    friction: 0.3
  - name: drone
    shape: {sphere: 0.05}
    pose: {xyz: [-1.5, 1.5, 1.0]}
    floating: true
    motion: {waypoints: [{t: 0, xyz: [-1.5, 1.5, 1.0]}, {t: 2, xyz: [-1.5, 1.0, 1.0]}]}
  - name: crumb
    shape: {sphere: 0.01}
    pose: {xyz: [-1.5, -1.5, 0.01]}
"""


def test_meshes_scripted_and_removed_objects(tmp_path: Path) -> None:
    (tmp_path / "cube.obj").write_text(CUBE_OBJ)
    (tmp_path / "bits.yaml").write_text(SCENE)
    scene = load_scene(tmp_path / "bits.yaml")
    robot = load_robot("pr2")
    state, _ = place(robot, scene)
    state.removed.add("crumb")
    m = build(robot, state)
    assert "crumb" not in m.objects and "bench" not in m.objects  # removed; a fixture
    assert set(m.objects) == {"brick", "drone"} and set(m.mocap) == {"drone"}
    brick = m.objects["brick"]
    assert float(m.model.body_mass[brick]) == pytest.approx(0.4)
    geom = int(m.model.body_geomadr[brick])
    assert m.model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_MESH
    assert float(m.model.geom_friction[geom, 0]) == 0.3 and m.model.geom_priority[geom] == 1
    data = m.make_data(state)
    while data.time < 1.0:  # the brick, 4 cm above the floor, drops onto it and stays
        mujoco.mj_step(m.model, data)
    pose = m.object_pose(data, "brick")
    assert pose.translation[2] == pytest.approx(0.02, abs=1e-3)
    assert m.object_speed(data, "brick") < 1e-3
    on_floor = [data.contact[k] for k in range(data.ncon)
                if {m.geom_owner[data.contact[k].geom1], m.geom_owner[data.contact[k].geom2]}
                == {"floor", "scene:brick"}]
    assert on_floor and all(c.friction[0] == pytest.approx(0.3) for c in on_floor)
    # a scripted object is moved, not simulated: it hangs where it is put
    assert np.allclose(m.object_pose(data, "drone").translation, [-1.5, 1.5, 1.0])
    m.set_object_pose(data, "drone", scene.object("drone").pose_at(2.0))
    mujoco.mj_forward(m.model, data)
    assert np.allclose(m.object_pose(data, "drone").translation, [-1.5, 1.0, 1.0])


def test_a_flat_piece_of_mesh_is_hulled_as_a_thin_slab_mujoco_compiles(tmp_path: Path
                                                                       ) -> None:
    """A mesh piece whose vertices are coplanar (one of Baxter's, cut from its gripper's
    mesh) has no volume: MuJoCo refuses it. It is hulled as a slab THIN thick instead."""
    from taskmatrix.backends.mujoco.meshes import THIN, hull_file

    square = np.array([[0, 0, 0], [0.05, 0, 0], [0.05, 0.03, 0], [0, 0.03, 0],
                       [0.02, 0.01, 0]], dtype=float)
    path, written = hull_file(square, tmp_path)
    assert written
    spec = mujoco.MjSpec()
    spec.add_mesh(name="flat", file=str(path))
    geom = spec.worldbody.add_geom(name="flat")
    geom.type = mujoco.mjtGeom.mjGEOM_MESH
    geom.meshname = "flat"
    model = spec.compile()
    vertices = model.mesh_vert[model.mesh_vertadr[0]:model.mesh_vertadr[0]
                               + model.mesh_vertnum[0]]
    # (MuJoCo turns a mesh to its principal axes: its extents, in any order)
    assert sorted(np.ptp(vertices, axis=0)) == pytest.approx([THIN, 0.03, 0.05], rel=1e-5)
