"""The seam beneath the tasks: tasks command, the backend moves the robot.

The kinematic backend on a handmade body (no robot model): trajectories played exactly and
stopped when their owner ends or a newer command takes their joints; a closing hand that holds
its object only if it is still there; a hand that lets go puts it down. And the rule the seam
rests on, checked in the source: no task or condition writes the configuration or what a hand
holds.
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from handmade import make_executor
from taskmatrix.backends.kinematic import HOLD_DISTANCE, KinematicBackend
from taskmatrix.failures import FailureKind
from taskmatrix.skills.types import CommandState, TimedTrajectory
from taskmatrix.tasks import Done, TaskProgram
from taskmatrix.tasks.motion import Follower
from taskmatrix.world.pose import Pose
from taskmatrix.world.scene import load_scene
from taskmatrix.world.state import Attachment

SRC = Path(__file__).resolve().parents[1] / "src" / "taskmatrix"


@pytest.fixture(scope="module")
def scene(living_room_path):
    return load_scene(living_room_path)


def ramp(group: str, start: float, end: float, seconds: float, dt: float = 0.01
         ) -> TimedTrajectory:
    """A one-joint trajectory from ``start`` to ``end`` at constant speed."""
    times = np.arange(0.0, seconds + 1e-9, dt)
    q = start + (end - start) * times[:, None] / seconds
    v = np.full_like(q, (end - start) / seconds)
    return TimedTrajectory(group, ("j",), times, q, v, np.zeros_like(q))


def test_a_followed_trajectory_is_played_exactly_from_the_next_tick_and_ends_done(scene):
    ex = make_executor(scene)
    backend = ex.backend
    command = backend.follow("mover", [ramp("arm", 0.0, 1.0, 0.5)])
    assert ex.state.q[3] == 0.0  # sent, not yet carried out
    seen = []
    while backend.status(command).running:
        ex.tick()
        seen.append(float(ex.state.q[3]))
    assert backend.status(command).state is CommandState.DONE
    assert len(seen) == 50  # 0.5 s at 0.01 s: the last point is met at the 50th tick
    np.testing.assert_allclose(seen, np.arange(1, 51) / 50, atol=1e-12)


def test_trajectories_in_turn_each_start_at_the_tick_after_the_last_one_ended(scene):
    ex = make_executor(scene)
    command = ex.backend.follow("mover", [ramp("arm", 0.0, 1.0, 0.1),
                                          ramp("head", 0.0, -1.0, 0.1)])
    ticks = 0
    while ex.backend.status(command).running:
        ex.tick()
        ticks += 1
    assert ticks == 20
    assert (ex.state.q[3], ex.state.q[4]) == (1.0, -1.0)


def test_a_newer_command_on_the_same_joints_stops_the_older_one(scene):
    ex = make_executor(scene)
    older = ex.backend.follow("a", [ramp("arm", 0.0, 1.0, 1.0)])
    ex.tick()
    newer = ex.backend.follow("b", [ramp("arm", float(ex.state.q[3]), -1.0, 0.2)])
    ex.tick()
    status = ex.backend.status(older)
    assert status.state is CommandState.STOPPED and status.kind is FailureKind.RESOURCE
    assert "newer command" in status.reason
    assert ex.backend.status(newer).running
    other = ex.backend.follow("c", [ramp("head", 0.0, 1.0, 0.2)])  # other joints: both run
    ex.tick()
    assert ex.backend.status(newer).running and ex.backend.status(other).running


def test_an_unknown_command_is_a_clear_error(scene):
    ex = make_executor(scene)
    with pytest.raises(ValueError, match="no command 7"):
        ex.backend.status(7)


class Mover(TaskProgram):
    """Moves the arm along a 1 s ramp; completes when the backend says it is done."""

    task_name = "mover"

    def on_start(self, ctx):
        self.follower = Follower(ctx, self, [ramp("arm", 0.0, 1.0, 1.0)])
        return None

    def on_step(self, ctx):
        done = self.follower.progress(ctx)
        return done if not isinstance(done, bool) else (Done() if done else None)


def test_a_task_that_ends_mid_motion_leaves_the_robot_where_it_is(scene):
    ex = make_executor(scene)
    mover = Mover()
    ex.start(mover)
    for _ in range(30):
        ex.tick()
    mover.force_quit(ex, "stopped by the test")
    ex.tick()
    where = float(ex.state.q[3])
    assert 0.25 < where < 0.35
    for _ in range(20):
        ex.tick()
    assert float(ex.state.q[3]) == where
    assert ex.backend.status(mover.follower.command).state is CommandState.STOPPED


def test_a_task_whose_motion_is_taken_over_fails_saying_so(scene):
    ex = make_executor(scene)
    mover = Mover()
    ex.start(mover)
    ex.tick()
    ex.backend.follow("someone-else", [ramp("arm", 0.0, 0.0, 0.1)])
    ex.tick()
    assert mover.failure_kind is FailureKind.RESOURCE
    assert "the motion of 'arm' did not end" in mover.reason and "took over" in mover.reason


def closing_world(scene):
    ex = make_executor(scene)
    obj = next(n for n, o in scene.objects.items() if not o.fixed)
    ex.state.frames["hand.right"] = Pose(np.eye(3), np.array([0.0, 0.0, 1.0]))
    return ex, obj


def test_a_closing_hand_holds_its_object_when_the_fingers_have_closed(scene):
    ex, obj = closing_world(scene)
    command = ex.backend.close("grasp", "right", obj, ramp("arm", 0.0, 0.5, 0.1), ["finger"])
    ex.tick()
    assert "right" not in ex.state.attachments  # not yet: the fingers are closing
    while ex.backend.status(command).running:
        ex.tick()
    assert ex.backend.status(command).state is CommandState.DONE
    held = ex.state.attachments["right"]
    assert held.object == obj and held.contacts == ("finger",)


def test_an_object_that_moves_while_the_fingers_close_is_not_held(scene):
    ex, obj = closing_world(scene)
    command = ex.backend.close("grasp", "right", obj, ramp("arm", 0.0, 0.5, 0.1), ["finger"])
    ex.tick()
    T = ex.state.object_poses[obj]
    ex.state.object_poses[obj] = Pose(T.rotation, T.translation
                                      + np.array([2 * HOLD_DISTANCE, 0.0, 0.0]))
    ex.tick()
    status = ex.backend.status(command)
    assert status.state is CommandState.FAILED and status.kind is FailureKind.LOST_OBJECT
    assert f"{obj} moved 1.0 cm while the right hand closed on it" == status.reason
    assert "right" not in ex.state.attachments


def test_a_hand_that_lets_go_puts_its_object_down_on_the_support_beneath(scene):
    ex, obj = closing_world(scene)
    T = ex.state.object_poses[obj]
    ex.state.object_poses[obj] = Pose(T.rotation, T.translation + np.array([0.0, 0.0, 0.3]))
    ex.state.attachments["right"] = Attachment(obj, "right", Pose.identity())
    backend = KinematicBackend(ex.state, ex.body, ex.skills.kinematics)
    assert backend.let_go("release", "left") is None  # holds nothing
    assert backend.let_go("release", "right") == obj
    assert "right" not in ex.state.attachments
    np.testing.assert_allclose(ex.state.object_poses[obj].translation, T.translation,
                               atol=1e-9)  # back on the table it stood on


# -- the rule the seam rests on ----------------------------------------------------------
def _writes_to_the_measured_state(path: Path, root: Path = SRC) -> list[str]:
    """Assignments (plain or augmented) to ``*.state.q``, ``*.state.q[...]``,
    ``*.state.attachments[...]`` or ``*.state.object_poses[...]`` in a source file, and
    calls of their mutating methods: ``file:line``.
    """
    found = []
    written = {"q", "attachments", "object_poses"}

    def measured(node: ast.AST) -> bool:
        while isinstance(node, ast.Subscript):
            node = node.value
        return (isinstance(node, ast.Attribute) and node.attr in written
                and isinstance(node.value, ast.Attribute) and node.value.attr == "state")

    for node in ast.walk(ast.parse(path.read_text())):
        targets = []
        if isinstance(node, ast.Assign):
            targets = node.targets
        elif isinstance(node, ast.AugAssign | ast.AnnAssign):
            targets = [node.target]
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) \
                and node.func.attr in ("pop", "update", "clear", "setdefault", "fill"):
            targets = [node.func.value]
        if any(measured(t) for t in targets):
            found.append(f"{path.relative_to(root)}:{node.lineno}")
    return found


def test_no_task_or_condition_writes_the_configuration_or_what_a_hand_holds():
    files = sorted((SRC / "tasks").glob("*.py")) + sorted((SRC / "conditions").glob("*.py"))
    writes = [w for f in files for w in _writes_to_the_measured_state(f)]
    assert writes == [], f"tasks write the measured state instead of commanding: {writes}"


def test_the_rule_check_finds_such_a_write(tmp_path):
    # the check above must be able to fail: the old Follower's line, and a grasp's attach
    sample = tmp_path / "sample_write.py"
    sample.write_text("def f(ctx, idx, q, a):\n    ctx.state.q[idx] = q\n"
                      "    ctx.state.attachments['left'] = a\n"
                      "    held = ctx.state.attachments.pop('left')\n"
                      "    copy = ctx.state.copy()\n    copy.q[idx] = q\n")
    assert _writes_to_the_measured_state(sample, tmp_path) == [
        "sample_write.py:2", "sample_write.py:3", "sample_write.py:4"]


def test_a_positioned_object_that_leaves_the_hand_fails_the_position_as_lost():
    """Under a physics backend a held object may slip; the task then fails, of kind
    lost-object, naming it (it used to raise a KeyError)."""
    from taskmatrix.runtime.api import World
    from taskmatrix.runtime.executor import Executor
    from taskmatrix.tasks import Position

    w = World.load("panda", "living_room")
    side = next(iter(w.skills.body.hands))
    w.skills.kinematics.update(w.state)
    T_hand = w.state.frames[f"hand.{side}"]
    w.state.attachments[side] = Attachment("ball", side, Pose.identity())
    w.state.object_poses["ball"] = T_hand
    ex = Executor(w.state, w.skills.body, w.skills)
    up = (np.asarray(T_hand.translation) + [0.0, 0.0, 0.05]).tolist()
    task = Position(object="ball", target={"xyz": up, "tolerance": 0.02})
    ex.start(task)
    assert task.running, task.reason
    ex.tick()
    del w.state.attachments[side]  # it slipped out
    ex.tick()
    assert task.failure_kind is FailureKind.LOST_OBJECT, task.reason
    assert task.reason.startswith(f"ball left the {side} hand while it was being positioned")
