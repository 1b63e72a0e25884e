"""The paper's scenarios (Figs. 2-5) and the failure cases, on every bundled humanoid.

Every run is checked tick by tick, independently of the planner, with
``bench.naive.IndependentCheck`` (the robot against itself and the scene, exactly): it does
not know held objects, so a held object is left out, and so is the object a hand is reaching
for or closing on (the fingers touch it). TIAGo has one hand (``right``) and a head; G1's
"head" is its waist, so fixating turns the waist and the base.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
from bench.naive import IndependentCheck

from conftest import EXAMPLES, HANG_S
from taskmatrix.conditions import Graspable, Grasping, Near
from taskmatrix.robot.model import load_robot
from taskmatrix.runtime.api import World, run
from taskmatrix.runtime.executor import Executor, RunResult
from taskmatrix.tasks import Fixate, Grasp, Position, Reach, Release, TaskProgram, Walk
from taskmatrix.tasks.base import Done
from taskmatrix.world.pose import Pose
from taskmatrix.world.scene import Motion
from taskmatrix.world.shapes import Box, Capsule, Cylinder, Sphere

ROBOTS = ["talos", "romeo", "g1", "tiago"]
LEGGED = ["talos", "romeo", "g1"]  # the humanoids whose arms plan quickly
BUDGET = {"tiago": 20.0}  # planning seconds: TIAGo reaches the ball and the vacuum only
# with arm joints at their limits, and the planner needs up to ~15 s to get there
WALK_BUDGET = 30.0  # planning seconds for a walk across the room (the base planner is slow)


def slow_on(*slow: str) -> list:
    """The robots, those in ``slow`` marked slow."""
    return [pytest.param(r, marks=pytest.mark.slow) if r in slow else r for r in ROBOTS]


def world(robot: str) -> World:
    return World.load(robot, "living_room")


def budget(robot: str, walking: bool = False) -> float:
    return max(BUDGET.get(robot, 2.0), WALK_BUDGET if walking else 0.0)


def perform(w: World, program: TaskProgram, limit: float = 60.0) -> RunResult:
    """Run ``program`` to its end; it must complete."""
    result = run(program, w, max_time=w.state.time + limit)
    assert result.ok, f"{program.name} on {w.skills.body.name}: {result.status}: {result.reason}"
    return result


def part_placement(T_world_object: Pose, part) -> pin.SE3:
    """Where ``bench.naive`` puts a part's geometry (a mesh by its bounding box's centre)."""
    T = T_world_object @ part.T_object_part
    if not isinstance(part.shape, Box | Sphere | Cylinder | Capsule):
        lo, hi = part.shape.local_aabb()
        T = T @ Pose(np.eye(3), (np.asarray(lo) + np.asarray(hi)) / 2)
    return pin.SE3(T.rotation, T.translation)


def collisions(robot: str, w: World, result: RunResult, ignore: tuple[str, ...] = ()
               ) -> list[str]:
    """Every tick of ``result`` in collision, by the independent check: time and pairs.

    One check per set of objects present; an object that moves has its geometry moved in
    the check's own model from tick to tick.
    """
    model = load_robot(robot)
    scene = w.state.scene
    checks: dict[tuple[str, ...], tuple[IndependentCheck, dict[str, bytes]]] = {}
    found = []
    trace = result.trace
    for t, q, poses in zip(trace.times, trace.configurations, trace.object_poses, strict=True):
        present = tuple(sorted(n for n in poses if n not in ignore))
        if present not in checks:
            state = w.state.copy()
            state.object_poses = {n: Pose(m[:3, :3], m[:3, 3]) for n, m in poses.items()}
            state.removed = set(scene.objects) - set(poses)
            checks[present] = (IndependentCheck(model, state, ignore=ignore),
                               {n: poses[n].tobytes() for n in present})
        check, placed = checks[present]
        for name in present:
            if placed[name] != poses[name].tobytes():  # it moved: move its geometry
                placed[name] = poses[name].tobytes()
                T = Pose(poses[name][:3, :3], poses[name][:3, 3])
                for part in scene.object(name).parts:
                    index = check.gm.getGeometryId(f"{name}/{part.name}")
                    check.gm.geometryObjects[index].placement = part_placement(T, part)
        if check.hit(q):
            pin.computeCollisions(model.model, check.data, check.gm, check.gd, q, False)
            pairs = [f"{check.gm.geometryObjects[p.first].name} ~ "
                     f"{check.gm.geometryObjects[p.second].name}"
                     for k, p in enumerate(check.gm.collisionPairs)
                     if check.gd.collisionResults[k].isCollision()]
            found.append(f"t={t:.2f}: {', '.join(pairs[:3])}")
    return found


def assert_collision_free(robot: str, w: World, result: RunResult, *ignore: str) -> None:
    hits = collisions(robot, w, result, tuple(ignore))
    assert not hits, f"{robot}: {len(hits)} ticks in collision, first {hits[:3]}"


def view_error_deg(w: World, q: np.ndarray, point: np.ndarray) -> float:
    T = w.skills.kinematics.frame_pose(q, "head.view")
    axis = T.rotation @ w.skills.body.view_axis
    d = point - T.translation
    return float(np.degrees(np.arccos(np.clip(axis @ d / np.linalg.norm(d), -1.0, 1.0))))


def box_centre(w: World, name: str, pose: Pose) -> np.ndarray:
    lo, hi = w.state.scene.object(name).aabb(pose)
    return (np.asarray(lo) + np.asarray(hi)) / 2


# -- Fig. 2: reach ----------------------------------------------------------------------------
@pytest.mark.parametrize("robot", slow_on("tiago", "talos", "g1"))
def test_reach_to_the_broom_is_collision_free(robot):
    w = world(robot)
    reach = Reach(target="broom", use_base=True, time_budget=budget(robot, walking=True))
    result = perform(w, reach)
    side = result.messages[-1].data["hand"]
    assert side in w.skills.body.hands
    hand = w.state.frames[f"hand.{side}"]
    assert np.linalg.norm(hand.translation[:2] - w.state.object_poses["broom"].translation[:2]) \
        < 0.3, "the hand is at the broom's handle"
    touch = w.skills.grasping.finger_reach(side)
    assert Graspable("broom", side, touch)(w.state, w.skills.body)
    assert w.skills.grasping.close(w.state, side, "broom").grasped, "closed there, it holds"
    assert_collision_free(robot, w, result, "broom")


# -- Fig. 3: grasp ----------------------------------------------------------------------------
@pytest.mark.parametrize("robot", slow_on("tiago"))
def test_grasp_the_tennis_ball(robot):
    w = world(robot)
    reached = perform(w, Reach(target="ball", time_budget=budget(robot)))
    side = reached.messages[-1].data["hand"]
    grasped = perform(w, Grasp(object="ball"))
    assert grasped.messages[-1].data["hand"] == side
    assert Grasping("ball", side)(w.state, w.skills.body)
    assert grasped.messages[-1].data["contacts"], "the fingers touch the ball"
    for result in (reached, grasped):
        assert_collision_free(robot, w, result, "ball")
    # held: the ball now moves with the hand
    before = w.state.object_poses["ball"].translation.copy()
    idx = w.skills.body.group_indices(w.skills.body.hands[side].arm)
    w.state.q[idx[0]] += 0.05
    w.skills.kinematics.update(w.state)
    assert np.linalg.norm(w.state.object_poses["ball"].translation - before) > 1e-3


# -- Fig. 4: release --------------------------------------------------------------------------
@pytest.mark.parametrize("robot", slow_on("tiago", "g1"))
def test_release_the_vacuum(robot):
    # the vacuum stands on the floor behind the robot: reach walks there first
    w = world(robot)
    reached = perform(w, Reach(target="vacuum", use_base=True,
                               time_budget=budget(robot, walking=True)))
    side = reached.messages[-1].data["hand"]
    grasped = perform(w, Grasp(object="vacuum", hand=side))
    assert Grasping("vacuum", side)(w.state, w.skills.body)
    released = perform(w, Release(hand=side))
    assert released.messages[-1].data["released"] == "vacuum"
    body = w.skills.body
    hand = body.hands[side]
    assert np.allclose(w.state.q[body.group_indices(hand.fingers)], hand.open, atol=1e-9)
    assert not Grasping("vacuum")(w.state, body)
    lo, _ = w.state.scene.object("vacuum").aabb(w.state.object_poses["vacuum"])
    assert lo[2] == pytest.approx(0.0, abs=1e-6), "it stands on the floor"
    for result in (reached, grasped, released):
        assert_collision_free(robot, w, result, "vacuum")


# -- Fig. 5: fixate ---------------------------------------------------------------------------
@pytest.mark.parametrize("robot", ROBOTS)
def test_fixate_on_the_vacuum_turns_the_base(robot):
    w = world(robot)
    body = w.skills.body
    base = body.group_indices("base")
    # a step back from the table first (and away from the vacuum, for the head to see it
    # without bending down too far): turning on the spot there would sweep a hand
    # through it (fixate does not move into collision, it would stop)
    x, y, yaw = w.state.q[base]
    stepped = perform(w, Walk(x=float(x) - 0.25, y=float(y) - 0.35))
    assert_collision_free(robot, w, stepped)
    x, y, yaw = w.state.q[base]
    vacuum = box_centre(w, "vacuum", w.state.object_poses["vacuum"])
    bearing = np.arctan2(vacuum[1] - y, vacuum[0] - x) - yaw
    assert abs(bearing) > np.pi / 2, "the vacuum is behind the robot"
    result = perform(w, Fixate(target="vacuum", duration=3.0))
    error = view_error_deg(w, w.state.q, vacuum)
    assert error < 2.0, f"{robot}: the view is {error:.2f} degrees off the vacuum"
    assert result.messages[-1].data["error_deg"] == pytest.approx(error, abs=1e-3)
    turned = w.state.q[base[2]] - yaw
    assert abs(turned) > np.pi / 3 and np.sign(turned) == np.sign(bearing)
    assert np.allclose(w.state.q[base[:2]], (x, y)), "it turns on the spot"
    blocked = result.messages[-1].data["blocked"]
    print(f"{robot}: fixate error {error:.3f} deg, base turned {np.degrees(turned):.1f} deg"
          f"{', a step held back from a collision' if blocked else ''}")
    assert_collision_free(robot, w, result)


def rolling_ball(w: World, speed: float = 0.5) -> Motion:
    """The ball rolls across the floor 2.4 m in front of the robot, from right to left."""
    scene = w.state.scene
    start = Pose.from_xyz_rpy((2.4, -1.5, 0.033))
    end = Pose.from_xyz_rpy((2.4, 1.5, 0.033))
    motion = Motion(((0.0, start), (3.0 / speed, end)))
    ball = dataclasses.replace(scene.object("ball"), pose=start, motion=motion)
    w.state.scene = dataclasses.replace(scene, objects={**scene.objects, "ball": ball})
    w.state.object_poses["ball"] = start
    return motion


G1_LOOKS_LEVEL = pytest.mark.xfail(
    strict=True,
    reason="G1 has no neck: its view is the front of its head (level, so that it can look a "
           "standing person in the face, as the greet demo needs), and its waist pitches at "
           "most 30 degrees: a ball on the floor 2.4 m ahead, seen from 1.25 m, is tracked "
           "with up to 18 degrees of lag (its depth camera, 47.6 degrees down, tracked it "
           "within 5 but could not look up at a face)")


@pytest.mark.parametrize("robot", [pytest.param(r, marks=G1_LOOKS_LEVEL) if r == "g1" else r
                                   for r in ROBOTS])
def test_fixate_tracks_a_rolling_ball(robot):
    w = world(robot)
    motion = rolling_ball(w)
    result = perform(w, Fixate(target="ball", duration=motion.end_time))
    settle = 0.5  # seconds
    errors = [view_error_deg(w, q, box_centre(w, "ball", motion.pose_at(t)))
              for t, q in zip(result.trace.times, result.trace.configurations, strict=True)
              if t >= settle - 1e-9]
    assert len(errors) == round((motion.end_time - settle) / 0.01) + 1
    lag = max(errors)
    print(f"{robot}: rolling ball at 0.5 m/s, lag {lag:.3f} deg max, "
          f"{np.mean(errors):.3f} deg mean")
    assert lag < 5.0
    assert_collision_free(robot, w, result)


def test_the_independent_check_sees_a_moving_object():
    """The trace check moves a scripted object's geometry with it."""
    w = world("romeo")
    scene = w.state.scene
    x, y = w.state.q[:2]
    far = Pose.from_xyz_rpy((x + 2.0, y, 1.0))
    through = Pose.from_xyz_rpy((x, y, 1.0))  # through the chest
    motion = Motion(((0.0, far), (0.5, through), (1.0, far)))
    ball = dataclasses.replace(scene.object("ball"), pose=far, motion=motion)
    w.state.scene = dataclasses.replace(scene, objects={**scene.objects, "ball": ball})
    w.state.object_poses["ball"] = far
    result = perform(w, Fixate(target="vacuum", duration=1.0, turn_base=False))
    hits = collisions("romeo", w, result)
    assert hits and all("ball" in h for h in hits)
    times = [float(h.split(":")[0][2:]) for h in hits]
    # entering and leaving the chest (wholly inside its mesh, the ball touches no triangle)
    assert min(times) > 0.3 and max(times) < 0.7
    assert any(t < 0.5 for t in times) and any(t > 0.5 for t in times)


def test_a_fixation_out_of_the_heads_reach_fails_after_lost_after_if_asked():
    """A point behind the robot, which does not turn its base: the head stops at its yaw
    limit. Without ``lost_after`` fixate tracks as near as it can until its duration ends;
    with it, it fails as out of reach once the target has been beyond the head that long."""
    w = world("talos")
    x, y = w.state.q[:2]
    behind = [float(x) - 3.0, float(y) + 0.5, 1.5]
    result = perform(w, Fixate(target=behind, duration=1.5, turn_base=False))
    done = next(m for m in result.messages if m.kind == "task-complete")
    assert result.ok and done.data["error_deg"] > 10.0
    w = world("talos")
    result = run(Fixate(target=behind, duration=1.5, turn_base=False, lost_after=0.5), w)
    assert result.status == "failed" and result.kind == "unreachable"
    failed = next(m for m in result.messages if m.kind == "task-failed")
    assert 0.45 < failed.time < 1.0, failed.time  # the head's turn, then 0.5 s at its limit
    assert "off the view for 0.5 s, the head 'head' at a joint limit; talos does not turn its " \
           "base (turn_base: false)" in failed.reason, failed.reason


# -- failures -----------------------------------------------------------------------------------
@pytest.mark.parametrize("robot", ROBOTS)
def test_grasp_whose_precondition_fails_names_graspable(robot):
    w = world(robot)
    result = run(Grasp(object="ball"), w)
    assert result.status == "failed"
    failed = [m for m in result.messages if m.kind == "task-failed"]
    assert len(failed) == 1 and failed[0].time == 0.0
    assert failed[0].reason.startswith("precondition graspable(ball")
    assert "grasp frame is" in failed[0].reason
    assert failed[0].failure_kind == result.kind == "precondition"
    assert not Grasping("ball")(w.state, w.skills.body)
    assert len(result.trace.times) == 1, "nothing moved"


class WaitOnTable(TaskProgram):
    """Waits while the ball lies on (near) the table: a program with an incondition."""

    task_name = "wait_on_table"

    def inconditions(self, ctx):
        return [Near("ball", "table", 0.05)]

    def on_step(self, ctx):
        return Done() if ctx.time >= 5.0 else None


@pytest.mark.parametrize("robot", ROBOTS)
def test_incondition_that_becomes_false_fails_within_one_tick(robot):
    w = world(robot)
    scene = w.state.scene
    rest = scene.object("ball").pose
    lifted = Pose(rest.rotation, rest.translation + np.array([0.0, 0.0, 0.8]))
    # it lies still until 0.5 s, then leaves upward at 0.8 m/s
    motion = Motion(((0.5, rest), (1.5, lifted)))
    ball = dataclasses.replace(scene.object("ball"), motion=motion)
    w.state.scene = dataclasses.replace(scene, objects={**scene.objects, "ball": ball})
    # the first tick at which the scripted ball is more than 5 cm from the table
    table = scene.object("table").aabb(w.state.object_poses["table"])
    t = 0.0
    while True:
        t = round(t + 0.01, 9)
        lo, hi = scene.object("ball").aabb(motion.pose_at(t))
        gap = np.linalg.norm(np.maximum(0.0, np.maximum(lo - table[1], table[0] - hi)))
        if gap > 0.05:
            break
    assert 0.56 < t < 0.58
    result = run(WaitOnTable(), w)
    assert result.status == "failed"
    failed = result.messages[-1]
    assert failed.kind == "task-failed" and failed.source == "wait_on_table"
    assert failed.time == pytest.approx(t)
    assert failed.reason.startswith("incondition near(ball, table, 0.05) became false")
    assert failed.failure_kind == "precondition"
    assert result.trace.times[-1] == pytest.approx(t), "it ended in that very tick"


@pytest.mark.parametrize("robot", LEGGED)
def test_two_programs_claiming_the_same_arm(robot):
    w = world(robot)
    executor = Executor(w.state, w.skills.body, w.skills)
    first = Reach(name="first", target="ball", hand="right")
    second = Reach(name="second", target="vacuum", hand="right")
    executor.start(first)
    assert first.running
    executor.start(second)
    failed = [m for m in executor.trace.messages if m.kind == "task-failed"]
    assert [m.source for m in failed] == ["second"]
    assert "held by 'first' (reach)" in failed[0].reason
    assert failed[0].failure_kind == "resource"
    assert failed[0].time == 0.0
    assert first.running
    while first.running:
        executor.tick()
    assert first.status.value == "complete"


class Nudge(TaskProgram):
    """A scripted disturbance: moves one coordinate a little every tick, claiming nothing."""

    task_name = "nudge"

    def __init__(self, joint: int, rate: float):
        super().__init__("nudge")
        self.joint, self.rate = joint, rate

    def on_step(self, ctx):
        ctx.state.q[self.joint] += self.rate * ctx.dt
        return None


def test_position_that_ends_off_its_target_fails_and_never_reports_it_reached():
    """The base drifts (pushed) while the arm moves, and on after each correction:
    ``position`` must fail naming the distance and the tolerance, not complete with the ball
    off its target."""
    w = world("talos")
    perform(w, Reach(target="ball", hand="right"))
    perform(w, Grasp(object="ball", hand="right"))
    start = w.state.object_poses["ball"].translation
    goal = [float(start[0]), float(start[1]), float(start[2]) + 0.15]
    executor = Executor(w.state, w.skills.body, w.skills)
    place = Position(name="place", object="ball", target={"xyz": goal, "tolerance": 0.02})
    base_x = int(w.skills.body.group_indices(w.skills.body.base)[0])
    executor.start(place)
    executor.start(Nudge(base_x, 0.05))
    while place.running and w.state.time < 60.0:
        executor.tick()
    failed = [m for m in executor.trace.messages if m.kind == "task-failed"]
    assert [m.source for m in failed] == ["place"], executor.trace.messages
    assert "cm from it, its tolerance 2.0 cm, after 2 corrections" in failed[0].reason
    assert failed[0].failure_kind == "timeout", "its own limit of corrections ran out"
    off = np.linalg.norm(w.state.object_poses["ball"].translation - np.asarray(goal))
    assert off > 0.02


@pytest.mark.parametrize("robot", ["g1", "talos"])
def test_fixation_leaves_a_head_that_carries_a_held_object_alone(robot):
    """G1's waist carries its view and its arms: turning it would swing the ball in its hand
    and cannot bring it into view, so fixation claims nothing (the waist stays where it is,
    and the ``position`` beside it moves the waist with the arm) until the ball is let go
    of, then aims. TALOS's neck does not carry the hand: it claims the head and turns the
    view toward the ball while the arm lifts it. (Neither view reaches a ball this close to
    the chest: both robots' heads stop at their limits, tens of degrees off.)"""
    w = world(robot)
    perform(w, Reach(target="ball", hand="right"))
    perform(w, Grasp(object="ball", hand="right"))
    body = w.skills.body
    head = body.group_indices(body.head)
    executor = Executor(w.state, body, w.skills)
    look = Fixate(name="look", target="ball", turn_base=False)
    lift = Position(name="lift", object="ball", target={"xyz": [0.0, 0.0, 0.12],
                                                       "relative": True, "tolerance": 0.02})
    executor.start(look)
    waist = w.state.q[head].copy()
    executor.start(lift)
    carried = robot == "g1"
    assert (executor.holder("head") == "look") != carried
    assert lift.group == body.hands["right"].arm_torso, "the torso is free to move with the arm"
    errors = []
    while lift.running and w.state.time < 60.0:
        executor.tick()
        errors.append(view_error_deg(w, w.state.q, box_centre(
            w, "ball", w.state.object_poses["ball"])))
        if carried:
            assert executor.holder("head") in (None, "lift")
    assert lift.status.value == "complete", executor.trace.messages
    if carried:  # the waist moved with the arm only, never spun after the ball
        moved = np.abs(w.state.q[head] - waist)
        assert float(np.max(moved)) < 0.5, moved
    else:  # the neck turns the view down toward it, as far as it goes
        assert errors[-1] < errors[0] - 20.0, np.round(errors[::10], 1)
    executor.start(Release(name="let_go", object="ball"))
    before = errors[-1]
    for _ in range(300):
        executor.tick()
    assert w.state.holder("ball") is None
    assert executor.holder("head") == "look", "once let go of, the ball is aimed at"
    error = view_error_deg(w, w.state.q, box_centre(w, "ball", w.state.object_poses["ball"]))
    print(f"{robot}: {before:.1f} degrees off the ball when let go of, {error:.1f} after")
    if carried:  # it aims now (TALOS's neck was at its limit all along)
        assert error < before - 5.0, "the view turned toward the ball let go of"
    assert_collision_free(robot, w, SimpleNamespace(trace=executor.trace))


# -- examples from the command line -------------------------------------------------------------
def taskmatrix_command() -> str:
    """The installed ``taskmatrix`` command: beside this Python, else on the PATH."""
    exe = Path(sys.executable).with_name("taskmatrix")
    found = str(exe) if exe.exists() else shutil.which("taskmatrix")
    assert found, f"no `taskmatrix` command beside {sys.executable} nor on the PATH " \
                  "(pip install -e . installs it)"
    return found


EXAMPLE_TASKS = sorted((EXAMPLES / "tasks").glob("*.yaml"))
CLI_ROBOT = {"reach_ball.yaml": "romeo", "grasp_ball.yaml": "romeo",
             "fixate_vacuum.yaml": "tiago"}


def run_cli(path: Path, robot: str, seed: int = 0) -> dict:
    out = subprocess.run([taskmatrix_command(), "run", str(path), "--robot", robot, "--scene",
                          "living_room", "--json", "--seed", str(seed)],
                         capture_output=True, text=True, timeout=HANG_S)
    assert out.returncode == 0, f"{path.name}: exit {out.returncode}: {out.stderr[-2000:]}"
    return json.loads(out.stdout)


def test_every_example_task_file_is_run_here():
    assert {p.name for p in EXAMPLE_TASKS} == set(CLI_ROBOT)


@pytest.mark.slow
@pytest.mark.parametrize("path", EXAMPLE_TASKS, ids=lambda p: p.name)
def test_example_task_runs_from_the_command_line(path):
    payload = run_cli(path, CLI_ROBOT[path.name])
    assert payload["status"] == "complete"
    assert payload["robot"] == CLI_ROBOT[path.name]
    assert payload["tasks"] and all(t["status"] == "task-complete" for t in payload["tasks"])
    kinds = [m["kind"] for m in payload["messages"]]
    assert kinds[-1] == "task-complete"
    if path.name == "grasp_ball.yaml":
        # a sequence runs as a machine whose states run one after the other
        assert [t["task"] for t in payload["tasks"]] == ["machine", "reach", "grasp"]
        assert "ball" in payload["world"]["held"].values()
    if path.name == "fixate_vacuum.yaml":
        assert payload["simulated_s"] == pytest.approx(3.0)
        assert payload["messages"][-1]["data"]["error_deg"] < 2.0
