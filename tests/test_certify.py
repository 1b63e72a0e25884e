"""Certified edges: a proof by distance bounds refuses what a sampled check lets through,
proves clear edges, never proves an edge that collides, and the planner returns only paths
it proved."""

from dataclasses import replace

import numpy as np
import pinocchio as pin
import pytest
from bench.naive import IndependentCheck

from planning_acceptance import random_queries, reach_group
from taskmatrix.errors import PlanningError
from taskmatrix.robot.model import load_robot
from taskmatrix.runtime.api import World, validate_path
from taskmatrix.skills.pinocchio import planning
from taskmatrix.skills.pinocchio.certify import certifier
from taskmatrix.skills.pinocchio.collision import PinocchioCollision
from taskmatrix.skills.pinocchio.planning import CheckCosts, OmplPlanner, _Query
from taskmatrix.skills.pinocchio.world import initial_state
from taskmatrix.skills.types import PlanStatus
from taskmatrix.world.pose import Pose
from taskmatrix.world.scene import load_scene
from taskmatrix.world.shapes import Box, Cylinder, Part
from taskmatrix.world.state import Attachment

STICK = 0.8  # metres: a thin stick held in the right hand, its tip far from every axis
GROUP = "r_arm_torso"


@pytest.fixture(scope="module")
def living_room(living_room_path):
    return load_scene(living_room_path)


def _object(scene, name, part, pose):
    ball = scene.objects["ball"]
    return replace(ball, name=name, parts=(part,), pose=pose, floating=True, graspable=False,
                   graspable_parts=(), motion=None, location=None)


def _with_stick(robot, scene, extra=()):
    """TALOS holding a thin stick (3 mm radius) along its right hand's approach axis."""
    axis = np.asarray(robot.hand("right").approach_axis, dtype=float)
    axis /= np.linalg.norm(axis)
    side = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    side /= np.linalg.norm(side)
    R = np.column_stack([side, np.cross(axis, side), axis])
    stick = _object(scene, "stick", Part(Cylinder(0.003, STICK),
                                         Pose(R, axis * (STICK / 2 + 0.05))),
                    Pose(np.eye(3), np.array([5.0, 5.0, 0.5])))
    objects = {**scene.objects, "stick": stick, **{o.name: o for o in extra}}
    state = initial_state(robot, replace(scene, objects=objects))
    state.attachments["right"] = Attachment("stick", "right", Pose())
    return state, axis


@pytest.fixture(scope="module")
def thin_plate(living_room):
    """An edge whose samples at 0.01 rad are all clear, and a 1 mm plate its held stick
    passes through between two of them: the stick's tip moves 4-5 cm a sample (every joint
    of the arm and torso turned the way that lifts it), the plate stands across its way
    half-way between two samples."""
    robot = load_robot("talos")
    g = robot.group(GROUP)
    state, axis = _with_stick(robot, living_room)
    model, data = robot.model, robot.model.createData()
    frame = robot.hand("right").grasp_frame_id
    a = state.q[g.q_indices].copy()

    def tip(x):
        q = state.q.copy()
        q[g.q_indices] = x
        pin.forwardKinematics(model, data, q)
        return pin.updateFramePlacement(model, data, frame).act(axis * (STICK + 0.04))

    J = np.array([(tip(a + 1e-6 * e) - tip(a)) / 1e-6 for e in np.eye(g.size)]).T
    b = np.clip(a + 0.1 * np.sign(J[2]), robot.lower[g.q_indices], robot.upper[g.q_indices])
    n = int(np.ceil(np.max(np.abs(b - a)) / 0.01))
    s0, s1 = (n // 2) / n, (n // 2 + 1) / n
    p0, p1 = tip(a + s0 * (b - a)), tip(a + s1 * (b - a))
    z = (p1 - p0) / np.linalg.norm(p1 - p0)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    plate = _object(living_room, "plate", Part(Box(np.array([0.02, 0.02, 0.001]))),
                    Pose(np.column_stack([x, np.cross(z, x), z]),
                         tip(a + (s0 + s1) / 2 * (b - a))))
    blocked, _ = _with_stick(robot, living_room, [plate])
    return robot, state, blocked, a, b, (s0 + s1) / 2


def test_an_edge_through_a_thin_obstacle_between_its_samples_is_refused(thin_plate):
    robot, _, blocked, a, b, s_mid = thin_plate
    checker = PinocchioCollision(robot).checker(blocked, group=GROUP)
    query = _Query(robot, robot.group(GROUP), blocked.q, checker, CheckCosts(0.0, 1.0, 1.0),
                   0.01)
    assert query.edge_free(a, b), "the check at 0.01 rad finds every sample clear"
    assert checker.exact_in_collision(checker.full(a + s_mid * (b - a))), \
        "between two samples the stick is in the plate"
    proof = certifier(checker).prove(a, b)
    assert not proof.proved
    assert proof.in_collision and set(proof.pair) == {"stick", "plate"}
    result = validate_path(checker, GROUP, np.array([a, b]))
    assert not result.certified and result.edge == 0 and result.in_collision
    assert checker.exact_in_collision(result.configuration)
    assert "stick ~ plate" in result.reason


def test_a_clear_edge_is_certified(thin_plate):
    robot, clear, _, a, b, _ = thin_plate
    checker = PinocchioCollision(robot).checker(clear, group=GROUP)
    result = validate_path(checker, GROUP, np.array([a, b]))
    assert result.certified, result.reason
    assert result.edge is None and result.configuration is None
    assert result.min_clearance > 0.0
    # one waypoint: the configuration itself
    assert validate_path(checker, GROUP, a[None]).certified


def test_the_planner_goes_round_what_it_cannot_prove(thin_plate, monkeypatch):
    """The direct edge passes the check at 0.01 rad; the planner's proof refuses it and
    finds a detour that it proves, and that 0.001 rad samples find clear. Allowed no detour,
    it fails as not certified rather than return the edge."""
    robot, _, blocked, a, b, _ = thin_plate
    g = robot.group(GROUP)
    state = blocked.copy()
    state.q[g.q_indices] = a
    planner = OmplPlanner(robot, PinocchioCollision(robot), seed=4, certify=True)
    plan = planner.plan(state, GROUP, b, time_budget=5.0)
    assert plan.ok, plan.reason
    assert len(plan.path) > 2, "not the direct edge"
    checker = PinocchioCollision(robot).checker(state, group=GROUP)
    assert validate_path(checker, GROUP, plan.path).certified
    for u, v in zip(plan.path[:-1], plan.path[1:], strict=True):
        n = max(1, int(np.ceil(np.max(np.abs(v - u)) / 0.001)))
        samples = u + np.linspace(0.0, 1.0, n + 1)[:, None] * (v - u)
        assert not checker.exact_in_collision_batch(samples).any()
    monkeypatch.setattr(planning, "REPAIR_DEPTH", 0)
    refused = OmplPlanner(robot, PinocchioCollision(robot), seed=4, certify=True).plan(
        state, GROUP, b)
    assert refused.status is PlanStatus.NOT_CERTIFIED
    assert refused.status.kind.value == "collision"
    assert "stick ~ plate" in refused.reason and len(refused.path) == 0


@pytest.mark.parametrize("name", ["talos", "tiago"])
def test_a_certified_edge_is_clear_at_every_thousandth_of_a_radian(name, living_room):
    """The bound is conservative: on random edges near the rest posture, some through
    obstacles, every edge the proof certifies is clear under the exact check at 0.001 rad
    samples; and the proof refuses every edge a sample of which collides."""
    robot = load_robot(name)
    state = initial_state(robot, living_room)
    group = reach_group(robot)
    g = robot.group(group)
    checker = PinocchioCollision(robot).checker(state, group=group)
    cert = certifier(checker)
    rng = np.random.default_rng(5)
    lo, hi = robot.lower[g.q_indices], robot.upper[g.q_indices]
    starts = random_queries(robot, state, group, IndependentCheck(robot, state), 10, rng)
    proved = refused = 0
    for a in starts:
        b = np.clip(a + rng.uniform(-0.3, 0.3, g.size), lo, hi)
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / 0.001)))
        samples = a + np.linspace(0.0, 1.0, n + 1)[:, None] * (b - a)
        hits = checker.exact_in_collision_batch(samples)
        proof = cert.prove(a, b)
        if proof.proved:
            proved += 1
            assert not hits.any(), f"a certified edge collides at {np.flatnonzero(hits)[0]}"
        else:
            refused += 1
        if hits.any():
            assert not proof.proved
    assert proved >= 3, "most of the short edges are proved"
    assert refused >= 1, "some edges run into something: the refusal is tested too"


def test_the_planners_paths_on_a_bundled_scene_all_certify():
    world = World.load("tiago", "living_room")
    group = "arm_torso"
    goals = random_queries(world.robot, world.state, group,
                           IndependentCheck(world.robot, world.state), 6,
                           np.random.default_rng(8))
    planner = OmplPlanner(world.robot, world.skills.collision, seed=8, certify=True)
    solved = 0
    for goal in goals:
        plan = planner.plan(world.state, group, goal, time_budget=2.0)
        if not plan.ok:
            continue
        solved += 1
        result = validate_path(world, group, plan.path)
        assert result.certified, result.reason
        full = np.repeat(world.state.q[None], len(plan.path), axis=0)
        full[:, world.robot.group(group).q_indices] = plan.path
        assert validate_path(world, group, full).certified  # full configurations too
    assert solved >= 5


def test_validate_path_refuses_what_it_cannot_read():
    world = World.load("tiago", "living_room")
    with pytest.raises(PlanningError, match=r"has shape \(N, 8\) or \(N, 27\)"):
        validate_path(world, "arm_torso", np.zeros((3, 2)))
    with pytest.raises(PlanningError, match="no group 'tentacle'"):
        validate_path(world, "tentacle", np.zeros((3, 2)))
    with pytest.raises(PlanningError, match="holds torso_lift_joint of group 'arm_torso'"):
        validate_path(world.skills.collision.checker(world.state, group="arm"), "arm_torso",
                      np.zeros((2, 8)))
    with pytest.raises(PlanningError, match="not str"):
        validate_path("tiago", "arm", np.zeros((2, 7)))


def test_the_example_of_the_skills_guide_runs(monkeypatch):
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    text = (root / "docs" / "skills.md").read_text()
    section = text[text.index("## Certified paths"):]
    (code,) = re.findall(r"```python\n(.*?)```", section, re.DOTALL)
    monkeypatch.chdir(root)
    namespace: dict = {}
    exec(compile(code, "docs/skills.md", "exec"), namespace)  # noqa: S102
    assert namespace["result"].ok, namespace["result"].reason
    assert namespace["check"].certified, namespace["check"].reason
