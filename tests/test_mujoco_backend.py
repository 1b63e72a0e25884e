"""The MuJoCo backend under the tasks: physics moves the robot, the state is measured.

All real MuJoCo: the pick-up demo on the Panda and on TALOS, the ball lifted and still held by
friction 2 s after the program ends; a hand that does not oppose (one finger closes, or one
opens) does not hold, and the grasp fails naming the link that touches; a followed trajectory
tracked within the bound, and a stopped one held; the same run twice, the same trace.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

from taskmatrix.backends import BackendError
from taskmatrix.backends.mujoco import MujocoBackend, build
from taskmatrix.backends.mujoco.backend import TRACK_BOUND, _Touch, not_held
from taskmatrix.bundled import find_example
from taskmatrix.failures import FailureKind
from taskmatrix.mdm import load_behaviour, single_program
from taskmatrix.runtime.api import World, make_backend
from taskmatrix.runtime.executor import Executor
from taskmatrix.skills.types import CommandState, PoseTarget
from taskmatrix.tasks.base import TaskStatus
from taskmatrix.tasks.grasp import Grasp
from taskmatrix.world.pose import Pose


def pick_up(robot: str) -> tuple[World, Executor]:
    """Run the bundled pick_up program on ``robot`` in the living room under mujoco."""
    world = World.load(robot, "living_room", backend="mujoco")
    program = single_program(load_behaviour(find_example("programs", "pick_up")), {})
    executor = Executor(world.state, world.skills.body, world.skills,
                        backend=make_backend(world))
    result = executor.run(program, max_time=60.0)
    assert result.ok, result.reason
    return world, executor


def ball_in_simulation(executor: Executor) -> np.ndarray:
    backend = executor.backend
    assert isinstance(backend, MujocoBackend)
    return np.asarray(backend.sim.object_pose(backend.data, "ball").translation)


def check_lifted_and_held(robot: str) -> None:
    world, executor = pick_up(robot)
    table_z = float(world.state.scene.objects["ball"].pose.translation[2])
    lifted = ball_in_simulation(executor)
    assert lifted[2] > table_z + 0.10  # the program lifts it by 15 cm
    for _ in range(200):  # 2 s more
        executor.tick()
    later = ball_in_simulation(executor)
    side = world.state.holder("ball")
    assert side is not None, "the hand no longer holds the ball 2 s later"
    assert later[2] > table_z + 0.10, f"the ball sank to {later[2]:.3f} m"
    assert np.linalg.norm(later - lifted) < 0.02  # it stayed in the fingers
    # the state is the simulation's: the held ball's pose is where MuJoCo has it
    np.testing.assert_allclose(world.state.object_poses["ball"].translation, later, atol=1e-5)
    assert len(world.state.attachments[side].contacts) >= 2


def test_pick_up_on_the_panda_lifts_the_ball_and_still_holds_it_2_s_later():
    check_lifted_and_held("panda")


@pytest.mark.slow
def test_pick_up_on_talos_lifts_the_ball_and_still_holds_it_2_s_later():
    check_lifted_and_held("talos")


PICK_UP_DIGEST = textwrap.dedent("""
    import hashlib, sys
    sys.path[:0] = {paths!r}
    import numpy as np
    from test_mujoco_backend import pick_up
    world, executor = pick_up("panda")
    digest = hashlib.sha256()
    for q, poses in zip(executor.trace.configurations, executor.trace.object_poses):
        digest.update(np.asarray(q).tobytes() + poses["ball"].tobytes())
    print(len(executor.trace.configurations), digest.hexdigest())
""")


@pytest.mark.slow
def test_pick_up_on_the_panda_in_two_fresh_processes_gives_the_same_trace():
    """OMPL draws from one random stream per process (seeded once), so the plans, and the
    simulation under them, repeat exactly in a fresh process with the same seed."""
    from conftest import ROOT

    script = PICK_UP_DIGEST.format(paths=[str(ROOT / "tests"), str(ROOT / "src"), str(ROOT)])
    outs = [subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                           timeout=300) for _ in range(2)]
    for out in outs:
        assert out.returncode == 0, out.stderr[-2000:]
    assert outs[0].stdout.split() == outs[1].stdout.split()
    assert len(outs[0].stdout.split()) == 2


def test_opening_one_finger_drops_the_ball_and_the_hand_no_longer_holds_it():
    world, executor = pick_up("panda")
    side = world.state.holder("ball")
    assert side is not None
    hand = world.skills.body.hands[side]
    idx = world.skills.body.group_indices(hand.fingers)
    now = world.state.q[idx]
    one_open = np.array([now[0], hand.open[1]])  # the second finger opens, the first stays
    trajectory = world.skills.timing.rescale(hand.fingers, np.array([now, one_open]))
    executor.backend.follow("opener", [trajectory])
    z_held = ball_in_simulation(executor)[2]
    for _ in range(150):
        executor.tick()
    assert world.state.holder("ball") is None
    table_z = float(world.state.scene.objects["ball"].pose.translation[2])
    z = ball_in_simulation(executor)[2]
    assert z < z_held - 0.10 and z < table_z + 0.02, f"the ball is at {z:.3f} m"


def close_from(world: World, raise_by: float) -> tuple[MujocoBackend, int, Executor]:
    """The Panda's right hand at the grasp skill's best pose on the ball, raised by
    ``raise_by`` metres, closing to its closed posture under mujoco.
    """
    state, skills = world.state, world.skills
    candidate = skills.grasping.candidates(state, "ball", "right", limit=1)[0]
    T = candidate.T_world_grasp
    raised = Pose(T.rotation, T.translation + np.array([0.0, 0.0, raise_by]))
    ik = skills.kinematics.solve("right", PoseTarget(raised), np.asarray(candidate.q),
                                 use_torso=False)
    assert ik.ok
    state.q = np.array(ik.q, dtype=float)
    skills.kinematics.update(state)
    backend = MujocoBackend(state, skills.body, skills.kinematics, build(world.robot, state))
    executor = Executor(state, skills.body, skills, backend=backend)
    hand = skills.body.hands["right"]
    idx = skills.body.group_indices(hand.fingers)
    closing = skills.timing.rescale(hand.fingers, np.array([state.q[idx], hand.closed]))
    return backend, backend.close("grasp", "right", "ball", closing, ()), executor


def test_fingers_that_close_above_the_ball_do_not_hold_it_and_the_closing_fails_so():
    world = World.load("panda", "living_room", backend="mujoco")
    start = world.state.object_poses["ball"].translation.copy()
    backend, command, executor = close_from(world, 0.03)  # the pads touch its top half
    while backend.status(command).running and executor.time < 3.0:
        executor.tick()
    status = backend.status(command)
    assert status.state is CommandState.FAILED
    assert status.kind is FailureKind.NO_GRASP
    # both fingers press on its top half, from one side: it is not held
    assert status.reason.startswith("panda_leftfinger, panda_rightfinger touch ball on one "
                                    "side (their pushes span ")
    assert status.reason.endswith("not more than 100): it is not held")
    assert world.state.holder("ball") is None
    ball = backend.sim.object_pose(backend.data, "ball").translation
    assert abs(ball[2] - start[2]) < 0.005  # squeezed out, still on the table


def test_a_grasp_whose_links_do_not_oppose_is_judged_not_held():
    push = np.array([0.0, 1.0, 0.0])
    one = [_Touch("finger_a", push), _Touch("finger_a", -push)]
    assert not_held("right", "ball", one) == "only finger_a touches ball: it is not held"
    side = [_Touch("finger_a", push), _Touch("finger_b", np.array([0.0, 0.0, 1.0]))]
    assert "touch ball on one side (their pushes span 90 degrees, not more than 100)" in \
        not_held("right", "ball", side)
    opposed = [_Touch("finger_a", push), _Touch("palm", np.array([0.0, -0.9, 0.436]))]
    assert not_held("right", "ball", opposed) == ""
    assert not_held("left", "cup", []) == "no link of the left hand touches cup: it is not held"


def test_the_grasp_task_fails_with_the_backends_reason_when_its_object_goes_away():
    world = World.load("panda", "living_room", backend="mujoco")
    close_from(world, 0.0)  # only to put the hand where the grasp skill said
    state, skills = world.state, world.skills
    executor = Executor(state, skills.body, skills, backend=make_backend(world))
    grasp = Grasp("grasp", object="ball", hand="right")
    executor.start(grasp)
    executor.tick()
    state.removed.add("ball")  # taken away while the fingers close
    while grasp.status is TaskStatus.RUNNING and executor.time < 3.0:
        executor.tick()
    assert grasp.status is TaskStatus.FAILED
    assert grasp.failure_kind is FailureKind.LOST_OBJECT
    assert grasp.reason == "ball was taken away while the right hand closed on it"


def follow_and_stop() -> tuple[World, list[np.ndarray]]:
    """A Panda arm's motion followed to its end, then a second one stopped halfway."""
    world = World.load("panda", "living_room", backend="mujoco")
    state, skills = world.state, world.skills
    executor = Executor(state, skills.body, skills, backend=make_backend(world))
    backend = executor.backend
    arm = skills.body.hands["right"].arm
    idx = skills.body.group_indices(arm)
    start = state.q[idx].copy()
    goal = start + np.array([0.4, -0.3, 0.3, 0.3, -0.3, 0.3, 0.3])[:len(idx)]
    trajectory = skills.timing.rescale(arm, np.array([start, goal]))
    command = backend.follow("mover", [trajectory])
    errors = []
    while backend.status(command).running:
        executor.tick()
        t = min(state.time, trajectory.duration)
        errors.append(float(np.abs(state.q[idx] - trajectory.sample(t)[0]).max()))
    assert backend.status(command).state is CommandState.DONE
    assert state.time <= trajectory.duration + 0.5
    assert np.abs(state.q[idx] - goal).max() <= TRACK_BOUND
    assert max(errors) < 0.05  # radians: the pd law, velocity fed forward
    # a second motion, stopped halfway: the arm holds where it was
    back = skills.timing.rescale(arm, np.array([state.q[idx].copy(), start]))
    command = backend.follow("mover", [back])
    while state.time < trajectory.duration + back.duration / 2:
        executor.tick()
    backend.stop("mover")
    assert backend.status(command).state is CommandState.STOPPED
    held = state.q[idx].copy()  # where it was when stopped
    for _ in range(100):
        executor.tick()
    assert np.abs(state.q[idx] - held).max() < 2e-3  # back where it stopped, after the
    assert isinstance(backend, MujocoBackend)  # overshoot of its speed then
    assert np.abs(backend.sim.velocity(backend.data)[idx]).max() < 1e-2
    assert np.abs(state.q[idx] - start).max() > 0.1  # it did not go on to the end
    return world, executor.trace.configurations


def test_a_followed_trajectory_is_tracked_within_the_bound_and_a_stopped_one_holds():
    follow_and_stop()


def test_the_simulation_repeats_exactly():
    _, first = follow_and_stop()
    _, second = follow_and_stop()
    assert len(first) == len(second)
    for a, b in zip(first, second, strict=True):
        np.testing.assert_array_equal(a, b)


def test_an_unknown_backend_is_a_typed_error_naming_the_choices():
    with pytest.raises(BackendError, match="unknown backend 'physx'; backends: kinematic, "
                                           "mujoco"):
        World.load("panda", "living_room", backend="physx")
