"""The collision skill: sphere sets, kinematics, the fast check against the exact one."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from taskmatrix.errors import RobotDescriptionError, SceneError
from taskmatrix.robot.model import Robot, bundled_robots, load_robot
from taskmatrix.skills.pinocchio import spheres as sp
from taskmatrix.skills.pinocchio.collision import (
    BatchKinematics,
    PinocchioChecker,
    PinocchioCollision,
    _say_when_fitting,
    boxes_overlap,
    geometry_tolerance,
    part_distance,
    robot_spheres,
)
from taskmatrix.skills.pinocchio.warm import warm
from taskmatrix.world.pose import Pose
from taskmatrix.world.scene import Scene, load_scene
from taskmatrix.world.state import Attachment, WorldState

SCENES = Path(__file__).resolve().parents[1] / "examples" / "scenes"
ROBOTS = bundled_robots()  # every one: a bundled robot that fails to load fails its tests


@pytest.fixture(scope="module")
def living_room() -> Scene:
    return load_scene(SCENES / "living_room.yaml")


def state_for(robot: Robot, scene: Scene, **kw: object) -> WorldState:
    q = robot.with_base(robot.q_rest, scene.placement_for(robot.name))
    return WorldState(scene, q, tuple(robot.coordinate_names),
                      {n: o.pose for n, o in scene.objects.items()}, **kw)  # type: ignore[arg-type]


def arm_torso(robot: Robot) -> str:
    for name in ("r_arm_torso", "right_arm_torso", "arm_torso"):
        if name in robot.groups:
            return name
    return next(h.arm.name for h in robot.hands.values())


def driven(robot: Robot) -> np.ndarray:
    """Configuration entries of every driven joint: neither the planar base nor a fixed
    base's mount (where the scene put it; no checker moves it, and its limits are 1 km)."""
    start = 3 if robot.profile.base.type == "planar" else robot.nq - robot.dof
    return np.arange(start, robot.nq)


def uniform(robot: Robot, q0: np.ndarray, idx: np.ndarray, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    qs = np.repeat(q0[None], n, axis=0)
    lo, hi = robot.sample_lower[idx], robot.sample_upper[idx]  # a continuous joint: [-pi, pi)
    qs[:, idx] = rng.uniform(lo, hi, size=(n, len(idx)))
    return qs


def near_rest(robot: Robot, q0: np.ndarray, idx: np.ndarray, n: int, seed: int,
              sigma: float = 0.2) -> np.ndarray:
    rng = np.random.default_rng(seed)
    qs = np.repeat(q0[None], n, axis=0)
    qs[:, idx] += rng.normal(0.0, sigma, size=(n, len(idx)))
    return np.clip(qs, robot.lower, robot.upper)


def check_conservative(checker: PinocchioChecker, qs: np.ndarray, label: str) -> float:
    """Zero missed collisions against Pinocchio's full computeCollisions; the FP rate."""
    fast = np.concatenate([checker.in_collision_batch(qs[i:i + 64])
                           for i in range(0, len(qs), 64)])
    # the reference: computeCollisions over every pair, no broad phase
    exact = np.array([checker.exact_in_collision_all_pairs(q, True) for q in qs])
    missed = np.flatnonzero(exact & ~fast)
    fp = float(np.mean(fast & ~exact))
    print(f"\n{label}: {len(qs)} configurations, {exact.mean():.1%} in collision, "
          f"false positives {fp:.2%} of configurations "
          f"({np.sum(fast & ~exact) / max(np.sum(~exact), 1):.2%} of the free ones)")
    assert not len(missed), (f"{label}: {len(missed)} missed collisions, e.g. "
                             f"{checker.report(qs[missed[0]]).contacts}")
    return fp


# -- sphere sets ---------------------------------------------------------------------------


def test_primitive_spheres_cover_the_solid() -> None:
    rng = np.random.default_rng(0)
    h = np.array([0.3, 0.05, 0.02])
    pts = rng.uniform(-h, h, size=(20000, 3))
    assert sp.box_spheres(h).contains(pts).all()
    r, length = 0.04, 0.5
    p = rng.uniform([-r, -r, -length / 2], [r, r, length / 2], size=(20000, 3))
    p = p[np.hypot(p[:, 0], p[:, 1]) <= r]
    assert sp.cylinder_spheres(r, length).contains(p).all()
    # capsule: segment plus radius
    seg = rng.uniform(-length / 2, length / 2, size=len(p))
    cap = np.column_stack([p[:, 0], p[:, 1], seg])
    cap = np.vstack([cap, [0, 0, length / 2 + r * 0.999], [0, 0, -length / 2 - r * 0.999]])
    assert sp.capsule_spheres(r, length).contains(cap).all()
    assert sp.sphere_spheres(0.1).contains(np.array([[0.0, 0.0, 0.0999]])).all()


def _cube() -> tuple[np.ndarray, np.ndarray]:
    v = np.array([[x, y, z] for x in (0, 0.2) for y in (0, 0.1) for z in (0, 0.05)])
    f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    return v, f


def test_mesh_spheres_cover_every_triangle_of_small_meshes() -> None:
    v, f = _cube()
    s = sp.mesh_spheres(v, f, tolerance=0.005)
    pts = sp.triangle_points(v, f, 2000)
    assert s.contains(np.vstack([v, pts])).all()
    assert len(s) < 600  # a box is the worst case for balls: its edges and corners
    # an open surface (one long thin triangle) and a lone triangle far from the rest
    tri = np.array([[0.0, 0, 0], [1.0, 0, 0], [0.0, 0.01, 0]])
    s = sp.mesh_spheres(tri, np.array([[0, 1, 2]]), tolerance=0.005)
    assert s.contains(np.vstack([tri, sp.triangle_points(tri, np.array([[0, 1, 2]]), 5000)])).all()


@pytest.mark.parametrize("name", ["talos", "romeo"])
def test_robot_spheres_cover_every_vertex_and_triangle(name: str) -> None:
    robot = load_robot(name)
    skill = PinocchioCollision(robot)
    for i, go in enumerate(robot.collision_model.geometryObjects):
        geom = go.geometry
        s = skill.spheres[i]
        if hasattr(geom, "tri_indices"):
            v, f = sp._mesh_arrays(geom)
            pts = np.vstack([v, sp.triangle_points(v, f, 6, seed=i)])
        else:
            pts = _primitive_points(geom, i)
        inside = s.contains(pts)
        assert inside.all(), (f"{name} {robot.geometry_links[i]}: {np.sum(~inside)} points "
                              f"outside the spheres")


def _primitive_points(geom: object, seed: int) -> np.ndarray:
    import coal

    rng = np.random.default_rng(seed)
    if isinstance(geom, coal.Box):
        h = np.asarray(geom.halfSide)
        return rng.uniform(-h, h, size=(5000, 3))
    if isinstance(geom, coal.Cylinder):
        r, hl = geom.radius, geom.halfLength
        p = rng.uniform([-r, -r, -hl], [r, r, hl], size=(5000, 3))
        return p[np.hypot(p[:, 0], p[:, 1]) <= r]
    if isinstance(geom, coal.Sphere):
        p = rng.uniform(-geom.radius, geom.radius, size=(5000, 3))
        return p[np.linalg.norm(p, axis=1) <= geom.radius]
    raise AssertionError(f"unexpected geometry {type(geom).__name__}")


def test_sphere_tree_nodes_contain_their_leaves() -> None:
    v, f = _cube()
    s = sp.mesh_spheres(v, f, tolerance=0.003)
    tree = sp.SphereTree.build(s, 4)
    assert int(tree.leaf.sum()) == len(s)

    def leaves_under(i: int) -> list[int]:
        if tree.leaf[i]:
            return [i]
        return [j for c in tree.children[i] if c >= 0 for j in leaves_under(int(c))]

    for i in range(len(tree)):
        for j in leaves_under(i):
            gap = np.linalg.norm(tree.centers[i] - tree.centers[j]) + tree.radii[j]
            assert gap <= tree.radii[i] + 1e-12


def test_sphere_cache_tolerates_a_read_only_or_broken_directory(tmp_path: Path,
                                                                monkeypatch: pytest.MonkeyPatch
                                                                ) -> None:
    import coal

    v, f = _cube()
    mesh = coal.BVHModelOBBRSS()
    mesh.beginModel(len(f), len(v))
    mesh.addVertices(v)
    mesh.addTriangles(f)
    mesh.endModel()
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    monkeypatch.setenv("TASKMATRIX_CACHE", str(locked / "inside"))
    s = sp.geometry_spheres(mesh, 0.005)
    assert s.contains(v).all()
    monkeypatch.setenv("TASKMATRIX_CACHE", str(tmp_path / "cache"))
    first = sp.geometry_spheres(mesh, 0.005)
    files = list((tmp_path / "cache" / "spheres").glob("*.npz"))
    assert len(files) == 1
    files[0].write_bytes(b"not a numpy file")  # a broken entry is refitted
    again = sp.geometry_spheres(mesh, 0.005)
    assert np.allclose(again.radii, first.radii)


def test_a_cached_tree_is_the_tree_built_bit_for_bit_and_a_bad_entry_is_rebuilt(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The trees a robot's fast check uses are read from the disk cache when they are
    there: what is read is exactly what :meth:`SphereTree.build` gives (the fast check's
    answers, and so the traces, do not depend on the cache), and an entry that is broken,
    or holds another set's tree, is never used."""
    robot = load_robot("panda")
    sets = [s for s in robot_spheres(robot) if len(s) > 8][:3]
    monkeypatch.setenv("TASKMATRIX_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(sp, "_read_shipped", False)  # the panda's trees are shipped
    folder = tmp_path / "cache" / "spheres" / "trees"

    def same(a: sp.SphereTree, b: sp.SphereTree) -> bool:
        return all(getattr(a, f).dtype == getattr(b, f).dtype
                   and getattr(a, f).tobytes() == getattr(b, f).tobytes()
                   for f in ("centers", "radii", "children", "leaf"))

    built = [sp.SphereTree.build(s, 4) for s in sets]
    assert all(same(sp.cached_tree(s, 4), b) for s, b in zip(sets, built, strict=True))
    files = sorted(folder.glob("*.npz"))
    assert len(files) == len(sets)
    stamps = [f.stat().st_mtime_ns for f in files]
    assert all(same(sp.cached_tree(s, 4), b) for s, b in zip(sets, built, strict=True))
    assert [f.stat().st_mtime_ns for f in files] == stamps, "read, not built again"
    key = folder / f"{sp._tree_key(sets[0], 4)}.npz"
    other = folder / f"{sp._tree_key(sets[1], 4)}.npz"
    with np.load(key) as data:
        arrays = dict(data)
    # inner balls that no longer hold the leaves under them
    bad = {**arrays, "radii": np.where(arrays["leaf"], arrays["radii"], arrays["radii"] * 0.5)}
    for content in (b"not a numpy file", other.read_bytes()):
        key.write_bytes(content)
        assert same(sp.cached_tree(sets[0], 4), built[0])
    np.savez(key, **bad)
    assert same(sp.cached_tree(sets[0], 4), built[0])
    with np.load(key) as data:
        assert np.array_equal(data["radii"], built[0].radii), "the bad entry is replaced"
    assert same(sp.cached_tree(sets[0], 4, use_cache=False), built[0])


def test_a_bundled_robot_loads_with_nothing_fitted_anew(tmp_path: Path,
                                                        monkeypatch: pytest.MonkeyPatch
                                                        ) -> None:
    """Every bundled robot's sphere sets, trees and pair tables (those the living room's
    checks use) come from the package's shipped copy: a new user's first load fits nothing.

    When this fails, the fitting or a bundled robot's meshes changed since the copy was
    written: ``python -m taskmatrix.skills.pinocchio.warm --ship`` writes it afresh.
    """
    monkeypatch.setenv("TASKMATRIX_CACHE", str(tmp_path))
    assert sp.SHIPPED.is_dir(), f"no shipped copy at {sp.SHIPPED}"
    for name in bundled_robots():
        fresh = load_robot(name, cache=False)  # no fit held in memory from an earlier test
        monkeypatch.setattr("taskmatrix.skills.pinocchio.warm.load_robot",
                            lambda _name, fresh=fresh: fresh)
        warm([name])
        fitted = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*.npz"))
        assert not fitted, (f"{name}: {len(fitted)} files fitted anew (the shipped copy is "
                            f"stale; run python -m taskmatrix.skills.pinocchio.warm --ship): "
                            f"{fitted[:3]}")


def test_a_robot_whose_meshes_are_not_fitted_yet_says_it_will_fit_them(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    """The once-only wait of a new robot's first load is announced (the command line shows
    the ``taskmatrix`` logger's notes on standard error); a robot already fitted says
    nothing."""
    robot = load_robot("panda")
    each = [(g.geometry, geometry_tolerance(g.geometry, sp.DEFAULT_TOLERANCE))
            for g in robot.collision_model.geometryObjects]
    caplog.set_level("INFO", logger="taskmatrix")
    monkeypatch.setenv("TASKMATRIX_CACHE", str(tmp_path))
    _say_when_fitting("panda", each)  # the shipped fits are there
    assert not caplog.records
    monkeypatch.setattr(sp, "_read_shipped", False)
    _say_when_fitting("panda", each)
    (record,) = caplog.records
    meshes = sum(sp.is_mesh(g.geometry) for g in robot.collision_model.geometryObjects)
    assert record.getMessage().startswith(
        f"panda: fitting collision balls to {meshes} of its {meshes} meshes")
    assert str(tmp_path) in record.getMessage()


def test_the_exact_check_near_a_free_configuration_gives_every_pairs_answer(
        living_room: Scene) -> None:
    """The exact check of a configuration that changed from the last free one only in some
    joints (the head, one arm, a wrist, all of them), free or in collision, answers as the
    check of every pair does; and it did check only the pairs those joints move, at least
    once (else this would test nothing new)."""
    robot = load_robot("talos")
    state = state_for(robot, living_room)
    checker = PinocchioCollision(robot).checker(state)
    names = [str(n) for n in robot.model.names]
    head = [robot.model.idx_qs[names.index(n)] for n in names if n.startswith("head")]
    arm = [robot.model.idx_qs[names.index(n)] for n in names if n.startswith("arm_left")]
    wrist = arm[-2:]
    rng = np.random.default_rng(5)
    q = state.q.copy()
    hits = 0
    for step in range(240):
        which = [head, arm, wrist, list(driven(robot))][step % 4 if step % 12 else 3]
        idx = np.array(which)
        moved = q.copy()
        if rng.random() < 0.6:  # a small step from where it is, or anywhere in the limits
            moved[idx] = np.clip(moved[idx] + rng.normal(scale=0.08, size=len(idx)),
                                 robot.sample_lower[idx], robot.sample_upper[idx])
        else:
            moved[idx] = rng.uniform(robot.sample_lower[idx], robot.sample_upper[idx])
        answer = checker.exact_in_collision(moved)
        assert answer == checker.exact_in_collision_all_pairs(moved, True), (step, which)
        hits += answer
        if not answer:
            q = moved
    assert 0 < hits < 240
    assert checker._partial, "no check was limited to the pairs the change moved"
    # the same configuration again, and the free one it came from
    assert checker.exact_in_collision(q) is False
    assert checker.exact_in_collision(q) == checker.exact_in_collision_all_pairs(q, True)


# -- kinematics ----------------------------------------------------------------------------


@pytest.mark.parametrize("name", ROBOTS)
def test_batch_kinematics_matches_pinocchio(name: str) -> None:
    robot = load_robot(name)
    model = robot.model
    data = model.createData()
    rng = np.random.default_rng(1)
    lo = np.maximum(robot.lower, -3.0)
    hi = np.minimum(robot.upper, 3.0)
    qs = rng.uniform(lo, hi, size=(25, model.nq))
    kin = BatchKinematics(model, range(1, model.njoints), robot.q_rest)
    for batch in (qs[:1], qs[:2], qs):
        R, t = kin.compute(batch)
        for b, q in enumerate(batch):
            pin.forwardKinematics(model, data, q)
            for j in range(1, model.njoints):
                s = kin.slot_of[j]
                assert np.abs(R[b, s] - data.oMi[j].rotation).max() < 1e-9
                assert np.abs(t[b, s] - data.oMi[j].translation).max() < 1e-9
    # a group: the other joints held at q0
    group = robot.group(arm_torso(robot))
    joints = [model.getJointId(j) for j in group.joints]
    q0 = qs[0]
    kin = BatchKinematics(model, joints, q0)
    full = np.repeat(q0[None], 10, axis=0)
    full[:, group.q_indices] = qs[1:11, group.q_indices]
    R, t = kin.compute(full)
    for b, q in enumerate(full):
        pin.forwardKinematics(model, data, q)
        for j in joints:
            s = kin.slot_of[j]
            assert np.abs(R[b, s] - data.oMi[j].rotation).max() < 1e-9
            assert np.abs(t[b, s] - data.oMi[j].translation).max() < 1e-9


def test_part_distance_is_exact_for_each_shape() -> None:
    R = np.eye(3)[None].repeat(4, 0)
    t = np.zeros((4, 3))
    kind = np.array([0, 1, 2, 2])
    params = np.array([[0.1, 0.2, 0.3], [0.1, 0.5, 0], [0, 0.5, 0], [0, 0, 0]])
    rounding = np.array([0.0, 0.0, 0.1, 0.2])
    pts = np.array([[0.4, 0, 0], [0, 0.3, 0], [0, 0, 0.8], [0, 0.5, 0]])
    d = part_distance(pts, kind, R, t, params, rounding)
    assert np.allclose(d, [0.3, 0.2, 0.2, 0.3])
    inside = part_distance(np.zeros((1, 3)), kind[:1], R[:1], t[:1], params[:1], rounding[:1])
    assert np.isclose(inside[0], -0.1)


def test_boxes_overlap_agrees_with_coal() -> None:
    import coal

    rng = np.random.default_rng(8)
    n = 3000
    ha = rng.uniform(0.01, 0.3, (n, 3))
    hb = rng.uniform(0.01, 0.3, (n, 3))
    Ra = np.array([pin.exp3(rng.normal(size=3)) for _ in range(n)])
    Rb = np.array([pin.exp3(rng.normal(size=3)) for _ in range(n)])
    ta = np.zeros((n, 3))
    tb = rng.uniform(-0.45, 0.45, (n, 3))
    fast = boxes_overlap(Ra.transpose(0, 2, 1), ta, ha, Rb.transpose(0, 2, 1), tb, hb)
    req, res = coal.CollisionRequest(), coal.CollisionResult()
    exact = []
    for i in range(n):
        res.clear()
        exact.append(coal.collide(coal.Box(*(2 * ha[i])), coal.Transform3s(Ra[i], ta[i]),
                                  coal.Box(*(2 * hb[i])), coal.Transform3s(Rb[i], tb[i]),
                                  req, res))
    exact_arr = np.array(exact, dtype=bool)
    assert 0.2 < exact_arr.mean() < 0.8
    assert not np.any(exact_arr & ~fast)  # never misses
    assert np.mean(fast != exact_arr) < 0.005  # and is exact but for grazing contacts


# -- the checker ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def talos() -> Robot:
    return load_robot("talos")


@pytest.fixture(scope="module")
def talos_skill(talos: Robot) -> PinocchioCollision:
    return PinocchioCollision(talos)


def test_unknown_group_is_a_clear_error(talos_skill: PinocchioCollision, talos: Robot,
                                        living_room: Scene) -> None:
    with pytest.raises(RobotDescriptionError, match="no group 'tentacle'.*r_arm_torso"):
        talos_skill.checker(state_for(talos, living_room), group="tentacle")
    with pytest.raises(SceneError, match="cannot ignore 'unicorn'"):
        talos_skill.checker(state_for(talos, living_room), ignore=["unicorn"])


def test_rest_is_free_and_reports_names(talos_skill: PinocchioCollision, talos: Robot,
                                        living_room: Scene) -> None:
    state = state_for(talos, living_room)
    checker = talos_skill.checker(state)
    assert not checker.report(state.q).in_collision
    assert not checker.exact_in_collision(state.q)
    c = checker.clearance(state.q)
    links = set(talos.geometry_links)
    assert 0.0 < c.distance < 0.1
    assert c.first in links | set(living_room.objects)
    assert c.second in links | set(living_room.objects)
    assert np.linalg.norm(c.witness_first - c.witness_second) == pytest.approx(c.distance,
                                                                               abs=1e-6)
    # the right arm swung about: contacts by link name, no clearance
    qs = near_rest(talos, state.q, talos.group("r_arm").q_indices, 400, seed=3, sigma=0.5)
    hits = [x for x in qs if checker.exact_in_collision(x)]
    assert hits
    report = checker.report(hits[0])
    assert report.in_collision and report.contacts
    for contact in report.contacts:
        assert contact.kind in ("self", "scene", "attached")
        assert {contact.first, contact.second} <= links | set(living_room.objects)
    assert checker.clearance(hits[0]).distance <= 1e-9
    assert checker.in_collision(hits[0])


def test_group_checker_takes_full_or_group_configurations(talos_skill: PinocchioCollision,
                                                          talos: Robot,
                                                          living_room: Scene) -> None:
    state = state_for(talos, living_room)
    checker = talos_skill.checker(state, "r_arm_torso")
    g = talos.group("r_arm_torso")
    qs = near_rest(talos, state.q, g.q_indices, 128, seed=4, sigma=0.4)
    full = checker.in_collision_batch(qs)
    assert np.array_equal(full, checker.in_collision_batch(qs[:, g.q_indices]))
    # entries outside the group are ignored: taken from the state
    noisy = qs.copy()
    other = np.setdiff1d(np.arange(3, talos.nq), g.q_indices)
    noisy[:, other] += 0.3
    assert np.array_equal(full, checker.in_collision_batch(noisy))
    # one at a time (the small-batch path) gives the same answers as batches
    single = np.array([checker.in_collision(q) for q in qs])
    assert np.array_equal(single, full)
    with pytest.raises(ValueError, match="entries"):
        checker.in_collision(np.zeros(5))


def test_static_contacts_make_every_configuration_a_collision(talos_skill: PinocchioCollision,
                                                              talos: Robot,
                                                              living_room: Scene) -> None:
    state = state_for(talos, living_room)
    # the left arm (held fixed by a right-arm checker) folded into the torso
    rng = np.random.default_rng(5)
    left = talos.group("l_arm").q_indices
    full = talos_skill.checker(state)
    for _ in range(500):
        q = state.q.copy()
        q[left] = rng.uniform(talos.lower[left], talos.upper[left])
        report = full.report(q)
        if any("left" in c.first or "left" in c.second for c in report.contacts):
            break
    else:
        pytest.fail("no left-arm self-collision found")
    bent = WorldState(state.scene, q, state.coordinate_names, state.object_poses)
    checker = talos_skill.checker(bent, "r_arm")
    assert checker.static_contacts
    assert checker.in_collision(bent.q)
    assert checker.in_collision_batch(np.repeat(bent.q[None], 3, axis=0)).all()


def test_held_ball_collides_with_the_table_not_with_its_hand(talos_skill: PinocchioCollision,
                                                             talos: Robot,
                                                             living_room: Scene) -> None:
    # a ball pressed into the right hand: as a loose object it touches the hand's links...
    state = state_for(talos, living_room)
    model, data = talos.model, talos.model.createData()
    pin.framesForwardKinematics(model, data, state.q)
    grasp = data.oMf[talos.hand("right").grasp_frame_id]
    depth = next(d for d in np.linspace(0.0, 0.12, 25) if talos_skill.checker(
        WorldState(state.scene, state.q, state.coordinate_names,
                   dict(state.object_poses, ball=Pose(np.eye(3), grasp.translation
                                                      + d * grasp.rotation[:, 2])))
    ).report(state.q).in_collision)
    # ...held there, it is part of the hand: no contact with the hand is reported
    T_hand_ball = Pose(np.eye(3), np.array([0.0, 0.0, depth]))
    held = state_for(talos, living_room,
                     attachments={"right": Attachment("ball", "right", T_hand_ball)})
    checker = talos_skill.checker(held, "r_arm_torso")
    assert "ball" in checker.held_objects
    report = checker.report(held.q)
    assert not any("ball" in (c.first, c.second) for c in report.contacts)
    assert not report.in_collision
    # lower the hand until the ball is in the table top (found by sampling the group)
    frame = talos.hand("right").grasp_frame_id
    idx = checker.q_indices
    rng = np.random.default_rng(0)
    table = living_room.object("table")
    low, high = table.aabb()
    found = None
    for _ in range(40000):
        q = held.q.copy()
        q[idx] = rng.uniform(talos.lower[idx], talos.upper[idx])
        pin.framesForwardKinematics(model, data, q)
        p = data.oMf[frame].act(T_hand_ball.translation)  # the ball's centre
        if (low[0] + 0.05 < p[0] < high[0] - 0.05 and low[1] + 0.05 < p[1] < high[1] - 0.05
                and 0.72 < p[2] < 0.75):
            found = q
            break
    assert found is not None
    contacts = checker.report(found).contacts
    assert any({c.first, c.second} == {"ball", "table"} and c.kind == "attached"
               for c in contacts)
    assert checker.in_collision(found)
    # the ball's own pose on the table is no obstacle once it is held
    assert "ball" not in checker.obstacles and "table" in checker.obstacles


def test_ignore_leaves_an_object_out(talos_skill: PinocchioCollision, talos: Robot,
                                     living_room: Scene) -> None:
    # move the ball into the right hand at rest: a contact with the ball, unless ignored
    state = state_for(talos, living_room)
    model, data = talos.model, talos.model.createData()
    pin.framesForwardKinematics(model, data, state.q)
    hand = data.oMf[talos.hand("right").grasp_frame_id]
    for depth in np.linspace(0.0, 0.12, 25):  # slide it from the grasp point to the palm
        poses = dict(state.object_poses)
        poses["ball"] = Pose(np.eye(3), hand.translation + depth * hand.rotation[:, 2])
        touching = WorldState(state.scene, state.q, state.coordinate_names, poses)
        checker = talos_skill.checker(touching)
        contacts = checker.report(touching.q).contacts
        if any("ball" in (c.first, c.second) for c in contacts):
            break
    else:
        pytest.fail("the ball never touches the hand")
    assert checker.in_collision(touching.q)
    ignoring = talos_skill.checker(touching, ignore=["ball"])
    assert not ignoring.report(touching.q).in_collision
    assert not any("ball" in (c.first, c.second)
                   for c in ignoring.report(touching.q).contacts)


@pytest.mark.parametrize("group", [None, "right_arm_torso"])
def test_moving_objects_in_a_checker_gives_a_fresh_checkers_answers(
        talos_skill: PinocchioCollision, talos: Robot, living_room: Scene,
        group: str | None) -> None:
    """The ball moved to the right hand of random arm postures (and a cup about the table)
    by ``move_objects``: the fast and the exact check answer as a checker made for the moved
    world does, on configurations about that posture, many touching the ball; or the move
    is refused (a part would come within reach of a body it was not paired with, or of one
    the group does not move) and changes nothing."""
    state = state_for(talos, living_room)
    state.object_poses["ball"] = Pose(np.eye(3), [0.45, -0.3, 1.0])  # before the right hand
    moved = talos_skill.checker(state, group)
    model, data = talos.model, talos.model.createData()
    arm = talos.group("right_arm_torso").q_indices
    hand = talos.hand("right").grasp_frame_id
    rng = np.random.default_rng(17)
    compared = ball_contacts = refused = 0
    for _ in range(10):
        posture = state.q.copy()
        posture[arm] += rng.normal(0.0, 0.5, len(arm))
        posture = np.clip(posture, talos.lower, talos.upper)
        pin.framesForwardKinematics(model, data, posture)
        at = data.oMf[hand].translation + rng.uniform(-0.06, 0.06, 3)
        poses = {"ball": Pose(np.eye(3), at)}
        if group is None:  # a cup too, near the left hand (which the group does not move)
            poses["cup_1"] = Pose.from_xyz_rpy(
                np.add(state.object_poses["cup_1"].translation, [rng.uniform(-0.3, 0.1), 0, 0]),
                (0.0, 0.0, rng.uniform(-3, 3)))
        world = state.copy()
        world.object_poses.update(poses)
        before = [moved.in_collision(posture), moved.exact_in_collision(posture)]
        if not moved.move_objects(poses):
            refused += 1
            assert [moved.in_collision(posture), moved.exact_in_collision(posture)] == before
            continue
        fresh = talos_skill.checker(world, group)
        qs = np.repeat(posture[None], 20, axis=0)
        qs[:, arm] += rng.normal(0.0, 0.15, (len(qs), len(arm)))
        qs = np.clip(qs, talos.lower, talos.upper)
        np.testing.assert_array_equal(moved.in_collision_batch(qs), fresh.in_collision_batch(qs))
        for q in qs:
            assert moved.in_collision(q) == fresh.in_collision(q)
            exact = fresh.exact_in_collision_all_pairs(q)
            assert moved.exact_in_collision(q) == exact
            if exact:
                ball_contacts += any("ball" in (c.first, c.second)
                                     for c in fresh.report(q).contacts)
            compared += 1
    assert compared >= 100 and ball_contacts >= 10, (compared, ball_contacts, refused)


def test_a_move_that_would_change_the_pairs_is_refused(talos_skill: PinocchioCollision,
                                                       talos: Robot, living_room: Scene) -> None:
    """The head alone cannot reach the table's cups: a cup put by its face would need a
    pair the checker never made, so the move is refused and the checker is as it was; an
    unknown object is a SceneError."""
    state = state_for(talos, living_room)
    checker = talos_skill.checker(state, "head")
    model, data = talos.model, talos.model.createData()
    pin.framesForwardKinematics(model, data, state.q)
    face = data.oMf[model.getFrameId(talos.profile.head.view_frame.name)].translation
    near = {"cup_1": Pose(np.eye(3), face + [0.12, 0.0, 0.0])}
    world = state.copy()
    world.object_poses.update(near)
    assert not checker.move_objects(near)
    assert checker.move_objects({"cup_1": state.object_poses["cup_1"]})  # where it was: fine
    with pytest.raises(SceneError, match="no object 'teapot'"):
        checker.move_objects({"teapot": Pose.identity()})


def test_an_allowed_pair_touches_and_every_other_pair_is_checked(
        talos_skill: PinocchioCollision, talos: Robot, living_room: Scene) -> None:
    """``ignore=[("hand.right", "ball")]``: the ball in the right hand is no contact, but
    the same ball at the right forearm is; a link named alone allows only that link; a name
    that is neither an object, a link nor a hand is a SceneError naming it."""
    state = state_for(talos, living_room)
    model, data = talos.model, talos.model.createData()
    pin.framesForwardKinematics(model, data, state.q)

    def ball_at(xyz: np.ndarray) -> WorldState:
        poses = dict(state.object_poses)
        poses["ball"] = Pose(np.eye(3), xyz)
        return WorldState(state.scene, state.q, state.coordinate_names, poses)

    hand = data.oMf[talos.hand("right").grasp_frame_id]
    in_hand = ball_at(hand.translation + 0.05 * hand.rotation[:, 2])
    touched = {c.first for c in talos_skill.checker(in_hand).report(state.q).contacts
               if c.second == "ball"} | {c.second for c in talos_skill.checker(
                   in_hand).report(state.q).contacts if c.first == "ball"}
    assert touched  # the hand's links touch it
    allowed = talos_skill.checker(in_hand, ignore=[("hand.right", "ball")])
    assert not any("ball" in (c.first, c.second) for c in allowed.report(state.q).contacts)
    assert allowed.exact_in_collision(state.q) == allowed.report(state.q).in_collision
    one = sorted(touched)[0]
    partly = talos_skill.checker(in_hand, ignore=[(one, "ball")])
    assert {c.first if c.second == "ball" else c.second
            for c in partly.report(state.q).contacts if "ball" in (c.first, c.second)} == (
        touched - {one})
    elbow = talos.model.getJointId("arm_right_4_joint")
    at_elbow = ball_at(np.asarray(data.oMi[elbow].translation))
    still = talos_skill.checker(at_elbow, ignore=[("hand.right", "ball")])
    assert still.exact_in_collision(state.q) and still.in_collision(state.q)
    with pytest.raises(SceneError, match="'teapot'"):
        talos_skill.checker(state, ignore=[("hand.right", "teapot")])
    with pytest.raises(SceneError, match="'hand.middle'"):
        talos_skill.checker(state, ignore=[("hand.middle", "ball")])


def test_pair_tables_only_certify_free_configurations(talos_skill: PinocchioCollision,
                                                      talos: Robot) -> None:
    assert talos_skill.tables, "TALOS has pairs two joints apart"
    model, cm = talos.model, talos.collision_model
    data, gd = model.createData(), pin.GeometryData(cm)
    index = {(int(p.first), int(p.second)): k for k, p in enumerate(cm.collisionPairs)}
    rng = np.random.default_rng(6)
    for (a, b), table in talos_skill.tables.items():
        qs = np.repeat(talos.q_rest[None], 400, axis=0)
        qs[:, table.q_indices] = rng.uniform(table.lower, table.upper, (400, len(table.lower)))
        free = table.lookup(qs)
        for q in qs[free][:150]:
            pin.updateGeometryPlacements(model, data, cm, gd, q)
            assert not pin.computeCollision(cm, gd, index[(a, b)])



@pytest.mark.parametrize("name", ROBOTS)
def test_group_exact_check_skips_only_static_pairs(name: str, living_room: Scene) -> None:
    """A group's exact check leaves out the pairs it cannot move, and answers as all pairs.

    The pairs it cannot move are found here by their geometries' relative pose, unchanged
    over the sampled configurations: TALOS's arm leaves its legs' pairs alone, while the
    Panda's arm moves every link but the root, whose pairs with the arm all move: it has
    none.
    """
    robot = load_robot(name)
    skill = PinocchioCollision(robot)
    state = state_for(robot, living_room)
    group = skill.checker(state, arm_torso(robot))
    qs = np.vstack([near_rest(robot, group.q0, group.q_indices, 150, 30, sigma=0.4),
                    uniform(robot, group.q0, group.q_indices, 150, 31)])
    gm, data = group.exact_model, robot.model.createData()
    gdata = pin.GeometryData(gm)
    relative = []
    for q in np.vstack([group.q0[None], qs[::15]]):
        pin.updateGeometryPlacements(robot.model, data, gm, gdata, q)
        relative.append([(gdata.oMg[int(p.first)].inverse()
                          * gdata.oMg[int(p.second)]).homogeneous for p in gm.collisionPairs])
    rel = np.array(relative)
    unmoved = int(np.sum(np.all(np.abs(rel - rel[0]) < 1e-9, axis=(0, 2, 3))))
    assert group.n_moving_exact_pairs == len(gm.collisionPairs) - unmoved
    exact = group.exact_in_collision_batch(qs)
    assert 0.05 < exact.mean() < 0.95
    reference = np.array([group.exact_in_collision_all_pairs(q, True) for q in qs])
    assert np.array_equal(exact, reference)
    assert np.array_equal(exact, [group.exact_in_collision(q) for q in qs])
    # an empty batch is an empty answer
    assert group.in_collision_batch(qs[:0]).shape == (0,)

# -- conservativeness: ≥ 10,000 configurations per robot ------------------------------------


def _robot_checkers(name: str, scene: Scene) -> tuple[Robot, PinocchioChecker, PinocchioChecker]:
    robot = load_robot(name)
    skill = PinocchioCollision(robot)
    state = state_for(robot, scene)
    return robot, skill.checker(state), skill.checker(state, arm_torso(robot))


@pytest.mark.parametrize("name", ROBOTS)
def test_fast_check_is_conservative_quick(name: str, living_room: Scene) -> None:
    robot, full, group = _robot_checkers(name, living_room)
    q0 = full.q0
    check_conservative(full, uniform(robot, q0, driven(robot), 150, 10), f"{name} uniform")
    check_conservative(full, near_rest(robot, q0, driven(robot), 150, 11), f"{name} rest")
    check_conservative(group, near_rest(robot, q0, group.q_indices, 150, 12),
                       f"{name} {group.group} rest")


@pytest.mark.slow
@pytest.mark.parametrize("name", ROBOTS)
def test_fast_check_is_conservative_uniform(name: str, living_room: Scene) -> None:
    robot, full, _ = _robot_checkers(name, living_room)
    check_conservative(full, uniform(robot, full.q0, driven(robot), 4000, 20),
                       f"{name} uniform in the limits")


@pytest.mark.slow
@pytest.mark.parametrize("name", ROBOTS)
def test_fast_check_is_conservative_near_rest(name: str, living_room: Scene) -> None:
    robot, full, _ = _robot_checkers(name, living_room)
    check_conservative(full, near_rest(robot, full.q0, driven(robot), 4000, 21),
                       f"{name} near rest")


@pytest.mark.slow
@pytest.mark.parametrize("name", ROBOTS)
def test_fast_check_is_conservative_for_the_arm_torso_group(name: str,
                                                            living_room: Scene) -> None:
    robot, _, group = _robot_checkers(name, living_room)
    idx = group.q_indices
    check_conservative(group, uniform(robot, group.q0, idx, 1000, 22),
                       f"{name} {group.group} uniform")
    fp = check_conservative(group, near_rest(robot, group.q0, idx, 1000, 23),
                            f"{name} {group.group} near rest")
    assert fp < 0.10  # a check that calls everything a collision is useless to a planner


# -- the compiled kernels against the numpy descent they replaced ---------------------------


def _verdicts(check, qs: np.ndarray, batch: int = 32) -> np.ndarray:
    return np.concatenate([check(qs[i:i + batch]) for i in range(0, len(qs), batch)])


@pytest.mark.parametrize("name", ["talos", "tiago"])
def test_kernels_give_the_numpy_descents_verdicts(name: str, living_room: Scene) -> None:
    """TALOS (pair tables, cylinders, meshes) and TIAGo (box pairs, capsules, many tables):
    the same verdict as the numpy descent (batched, single precision) on 2,000 random
    configurations per checker, whole robot and arm + torso, uniform in the limits and near
    rest; a configuration checked alone gets its batch's verdict."""
    from fast_check_numpy import NumpyFastCheck
    from taskmatrix.skills.pinocchio import collision, fast_kernels

    assert (fast_kernels.BOX, fast_kernels.CYLINDER, fast_kernels.CAPSULE) == (
        collision._BOX, collision._CYLINDER, collision._CAPSULE)
    robot, full, group = _robot_checkers(name, living_room)
    for checker, idx, seed in ((full, driven(robot), 40), (group, group.q_indices, 42)):
        qs = np.concatenate([uniform(robot, checker.q0, idx, 1000, seed),
                             near_rest(robot, checker.q0, idx, 1000, seed + 1)])
        ours = _verdicts(checker.in_collision_batch, qs)
        numpy_ = _verdicts(NumpyFastCheck(checker).in_collision_batch, qs)
        if checker is group or name == "talos":  # TIAGo's whole body: always "collision"
            assert 0.05 < ours.mean() < 0.95, ours.mean()  # both verdicts are exercised
        differ = np.flatnonzero(ours != numpy_)
        assert not len(differ), (f"{name} {checker.group}: {len(differ)} verdicts differ, "
                                 f"e.g. configuration {differ[0]}: ours {ours[differ[0]]}")
        alone = np.array([checker.in_collision(q) for q in qs[::10]])
        assert np.array_equal(alone, ours[::10])


def test_kernels_give_the_numpy_descents_verdicts_holding_a_ball(
        talos_skill: PinocchioCollision, talos: Robot, living_room: Scene) -> None:
    """A held object: its part moves with the hand (a primitive placed per configuration)
    and meets the scene and the robot's other links."""
    from fast_check_numpy import NumpyFastCheck

    held = state_for(talos, living_room, attachments={
        "right": Attachment("ball", "right", Pose(np.eye(3), np.array([0.0, 0.0, 0.1])))})
    checker = talos_skill.checker(held, "r_arm_torso")
    assert (checker.part_slot > 0).any()
    qs = np.concatenate([uniform(talos, checker.q0, checker.q_indices, 1000, 44),
                         near_rest(talos, checker.q0, checker.q_indices, 500, 45, 0.5)])
    ours = _verdicts(checker.in_collision_batch, qs)
    assert 0.05 < ours.mean() < 0.95, ours.mean()
    assert np.array_equal(ours, _verdicts(NumpyFastCheck(checker).in_collision_batch, qs))
