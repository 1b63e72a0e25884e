"""The executor and the task-program lifecycle, tick by tick (py_trees' test_sequences style).

Most tests run small programs written here on a handmade world and body (no robot model):
they script time and assert every message, its time and its order. The last ones run the
primitives on a bundled robot: parameter validation, and determinism.
"""

from __future__ import annotations

import hashlib
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from conftest import HANG_S
from handmade import Count, kinds, make_executor
from taskmatrix.conditions import Condition, ConditionResult, Near
from taskmatrix.errors import GraspError, PlanningError, ProgramError, SceneError
from taskmatrix.failures import FailureKind
from taskmatrix.runtime.api import World, run
from taskmatrix.runtime.executor import Executor
from taskmatrix.tasks import (
    PRIMITIVES,
    Fixate,
    Grasp,
    Position,
    Posture,
    Reach,
    Release,
    TaskStatus,
    Walk,
)
from taskmatrix.world.scene import load_scene


@pytest.fixture(scope="module")
def scene(living_room_path):
    return load_scene(living_room_path)


@pytest.fixture
def executor(scene) -> Executor:
    return make_executor(scene)


# -- the lifecycle, tick by tick ----------------------------------------------------------------
def test_messages_in_order_with_their_times(executor):
    a = Count(name="a", ticks=3, plans=True)
    executor.start(a)
    assert kinds(executor.heard) == [("planning-started", "a", 0.0)]
    assert a.status is TaskStatus.RUNNING and a.calls == ["start@0.00"]
    for n in range(1, 3):
        executor.tick()
        assert a.running and a.steps == n
        assert len(executor.heard) == 1, "nothing new is said while it runs"
    executor.tick()
    assert kinds(executor.heard) == [("planning-started", "a", 0.0),
                                     ("task-complete", "a", 0.03)]
    assert executor.heard[-1].data == {"steps": 3}
    assert a.status is TaskStatus.COMPLETE and (a.started_at, a.ended_at) == (0.0, 0.03)
    assert a.calls == ["start@0.00", "step@0.01", "step@0.02", "step@0.03", "stop@0.03"]
    assert executor.trace.times == pytest.approx([0.0, 0.01, 0.02, 0.03])
    timing = executor.trace.timings["a"]
    assert (timing.start, timing.end, timing.status) == (0.0, 0.03, "task-complete")
    executor.tick()
    assert a.steps == 3, "an ended program is not stepped"


def test_programs_are_stepped_in_the_order_they_started(executor):
    b, a = Count(name="b", ticks=2), Count(name="a", ticks=1)
    executor.start(b)
    executor.start(a)
    order = []
    b.on_step = lambda ctx, f=b.on_step: order.append("b") or f(ctx)  # type: ignore[method-assign]
    a.on_step = lambda ctx, f=a.on_step: order.append("a") or f(ctx)  # type: ignore[method-assign]
    executor.tick()
    executor.tick()
    assert order == ["b", "a", "b"]
    assert kinds(executor.heard) == [("task-complete", "a", 0.01), ("task-complete", "b", 0.02)]


def test_a_program_done_at_its_start_completes_at_once(executor):
    a = Count(name="a", ticks=0)
    executor.start(a)
    assert a.status is TaskStatus.COMPLETE
    assert kinds(executor.heard) == [("task-complete", "a", 0.0)]
    assert a.calls == ["start@0.00", "stop@0.00"] and executor.running == []


def test_a_failing_step_sends_task_failed_and_releases(executor):
    a = Count(name="a", fail_at=2, claims=["right_arm"])
    executor.start(a)
    assert executor.claims == {"right_arm": a}
    executor.tick()
    executor.tick()
    assert kinds(executor.heard) == [("task-failed", "a", 0.02)]
    assert executor.heard[-1].reason == "it failed at step 2"
    assert a.status is TaskStatus.FAILED and a.reason == "it failed at step 2"
    assert executor.claims == {} and executor.running == []
    assert a.calls[-1] == "stop@0.02"


def test_a_failure_carries_its_kind_to_the_message_the_timing_and_the_result(executor):
    a = Count(name="a", fail_at=1, fail_kind="collision")
    result = executor.run(a, max_time=1.0)
    failed = executor.heard[-1]
    assert failed.failure_kind is FailureKind.COLLISION and a.failure_kind == "collision"
    assert failed.to_dict() == {"kind": "task-failed", "source": "a", "time": 0.01,
                                "reason": "it failed at step 1", "failure_kind": "collision"}
    assert executor.trace.timings["a"].kind is FailureKind.COLLISION
    assert (result.status, result.kind, result.reason) == ("failed", "collision",
                                                           "it failed at step 1")
    done = Count(name="b", ticks=1)
    result = executor.run(done, max_time=1.0)
    assert result.kind is None and executor.trace.timings["b"].kind is None
    assert "failure_kind" not in executor.heard[-1].to_dict(), "only a failure has a kind"


def test_a_failure_needs_a_kind_of_the_vocabulary():
    from taskmatrix.tasks import Fail

    assert Fail("unreachable", "too far").kind is FailureKind.UNREACHABLE
    with pytest.raises(TypeError):
        Fail("too far")  # type: ignore[call-arg]
    with pytest.raises(ValueError, match="a failure's kind is one of unreachable, collision"):
        Fail("far away", "too far")  # type: ignore[arg-type]


class Flag(Condition):
    """A condition read from a mutable flag."""

    def __init__(self, flag: list[bool]):
        self.flag = flag

    @property
    def name(self) -> str:
        return "flag"

    def evaluate(self, state, body):
        return ConditionResult(self.flag[0], "the flag is " + ("up" if self.flag[0] else "down"))


def test_incondition_fails_the_program_in_the_tick_it_turns_false(executor):
    flag = [True]

    class Guarded(Count):
        def inconditions(self, ctx):
            return [Flag(flag)]

    a = Guarded(name="a", claims=["head"])
    executor.start(a)
    for _ in range(4):
        executor.tick()
    flag[0] = False
    executor.tick()
    assert kinds(executor.heard) == [("task-failed", "a", 0.05)]
    assert executor.heard[-1].reason == "incondition flag became false: the flag is down"
    assert executor.heard[-1].failure_kind is FailureKind.PRECONDITION
    assert a.steps == 4, "on_step does not run in the tick its incondition fails"
    assert executor.claims == {}


def test_precondition_and_world_checks_fail_before_claiming(executor):
    class Needs(Count):
        def preconditions(self, ctx):
            return [Near("ball", "vacuum", 0.1)]

    class Missing(Count):
        def check_world(self, ctx):
            return "there is no object 'unicorn' in the scene"

    a = Needs(name="a", claims=["head"])
    executor.start(a)
    b = Missing(name="b", claims=["head"])
    executor.start(b)
    assert kinds(executor.heard) == [("task-failed", "a", 0.0), ("task-failed", "b", 0.0)]
    assert executor.heard[0].reason.startswith("precondition near(ball, vacuum, 0.1) is false: "
                                               "ball is ")
    assert executor.heard[1].reason == "there is no object 'unicorn' in the scene"
    assert [m.failure_kind for m in executor.heard] == ["precondition", "bad-input"]
    assert a.calls == b.calls == ["stop@0.00"], "on_start never ran"
    assert executor.claims == {}


def test_a_world_check_may_say_its_own_kind(executor):
    from taskmatrix.tasks import Fail

    class Dropped(Count):
        def check_world(self, ctx):
            return Fail(FailureKind.LOST_OBJECT, "no hand holds the ball")

    executor.start(Dropped(name="a"))
    executor.start(Release(name="b", object="ball"))  # the primitive's own check
    assert [(m.source, m.failure_kind, m.reason) for m in executor.heard] == [
        ("a", "lost-object", "no hand holds the ball"), ("b", "lost-object", "no hand holds ball")]


def test_second_claim_of_a_resource_fails_naming_the_holder(executor):
    first = Count(name="first", ticks=3, claims=["right_arm", "head"])
    second = Count(name="second", claims=["head"])
    other = Count(name="other", ticks=1, claims=["base"])
    executor.start(first)
    executor.start(second)
    executor.start(other)
    assert kinds(executor.heard) == [("task-failed", "second", 0.0)]
    assert executor.heard[0].reason == "resource 'head' is held by 'first' (count)"
    assert executor.heard[0].failure_kind is FailureKind.RESOURCE
    assert second.calls == ["stop@0.00"] and first.running and other.running
    assert executor.claims == {"right_arm": first, "head": first, "base": other}
    for _ in range(3):
        executor.tick()
    assert not first.running and executor.claims == {}
    third = Count(name="third", claims=["head"])
    executor.start(third)
    assert third.running and executor.claims == {"head": third}


def test_force_quit_ends_a_running_program(executor):
    a = Count(name="a", claims=["head", "base"])
    executor.start(a)
    for _ in range(5):
        executor.tick()
    a.force_quit(executor, "the machine terminated it")
    assert kinds(executor.trace.messages) == [("force-quit", "a", 0.05)]
    assert executor.heard == [], "sent outside a tick: delivered with the next one"
    executor.tick()
    assert kinds(executor.heard) == [("force-quit", "a", 0.05)]
    assert executor.trace.messages[0].reason == "the machine terminated it"
    assert a.status is TaskStatus.QUIT and a.ended_at == 0.05
    assert a.calls[-1] == "stop@0.05" and a.steps == 5
    assert executor.claims == {} and executor.running == []
    a.force_quit(executor, "again")
    assert len(executor.trace.messages) == 1, "quitting an ended program does nothing"
    timing = executor.trace.timings["a"]
    assert (timing.end, timing.status, timing.reason) == (0.05, "force-quit",
                                                          "the machine terminated it")


def test_run_stops_at_the_time_limit_with_force_quit(executor):
    a = Count(name="a")
    result = executor.run(a, max_time=0.1)
    assert result.status == "timeout" and result.kind is FailureKind.TIMEOUT
    assert result.reason == "the run's time limit of 0.1 s was reached"
    assert kinds(result.messages) == [("force-quit", "a", 0.1)]
    assert result.simulated_time == pytest.approx(0.1)


def test_a_skills_error_fails_the_program_and_a_program_error_is_raised(executor):
    class Raises(Count):
        def on_start(self, ctx):
            raise PlanningError("goal 0 is outside the joint limits of arm")

    class Broken(Count):
        def on_start(self, ctx):
            raise ProgramError("bad program")

    a = Raises(name="a", claims=["head"])
    executor.start(a)
    assert executor.heard[-1].reason == "PlanningError: goal 0 is outside the joint limits of arm"
    assert executor.heard[-1].failure_kind is FailureKind.INTERNAL, "a request not posed well"
    assert executor.claims == {}
    for error, kind in ((GraspError("object 'table' cannot be grasped"), "no-grasp"),
                        (SceneError("no object 'unicorn'"), "bad-input")):
        class Raising(Count):
            def on_start(self, ctx, error=error):
                raise error

        executor.start(Raising(name=kind))
        assert executor.heard[-1].failure_kind == kind, type(error).__name__
    with pytest.raises(ProgramError, match="bad program"):
        executor.start(Broken(name="b"))
    with pytest.raises(ProgramError, match="started twice"):
        a.start(executor)


# -- parameters ---------------------------------------------------------------------------------
@pytest.mark.parametrize(("make", "message"), [
    (lambda: Reach(target="ball", colour="red"),
     "reach has no parameter 'colour'; its parameters: target, hand, use_base, time_budget"),
    (lambda: Reach(), "reach needs parameter 'target'"),
    (lambda: Reach(target=3), "reach: parameter 'target' must be a string or a mapping, got 3"),
    (lambda: Reach(target="ball", hand="middle"),
     "reach: parameter 'hand' is one of left, right, auto; got 'middle'"),
    (lambda: Reach(target="ball", use_base="yes"), "parameter 'use_base' must be true/false"),
    (lambda: Fixate(target="vacuum", duration="long"), "parameter 'duration' must be a number"),
    (lambda: Fixate(target="vacuum", duration=True), "parameter 'duration' must be a number"),
    (lambda: Grasp(), "grasp needs parameter 'object'"),
    (lambda: Release(hand="both"), "release: parameter 'hand' is one of left, right, auto"),
    (lambda: Posture(chain="right_arm_torso"), "posture needs parameter 'posture'"),
    (lambda: Walk(x=1.0), "walk needs parameter 'y'"),
    (lambda: Position(object="ball", target=5), "parameter 'target' must be a string or a "
                                                 "mapping or a list"),
])
def test_parameter_errors(make, message):
    with pytest.raises(ProgramError) as info:
        make()
    assert message in str(info.value)


def test_parameter_errors_name_the_field():
    with pytest.raises(ProgramError) as info:
        Walk(x=0.0, y=0.0, speed=2.0)
    assert info.value.field == "speed"
    with pytest.raises(ProgramError) as info:
        Reach()
    assert info.value.field == "target"


def test_parameters_get_defaults_and_whole_numbers_become_floats():
    walk = Walk(x=1, y=2)
    assert walk.params == {"x": 1.0, "y": 2.0, "yaw": None, "time_budget": 2.0}
    assert isinstance(walk.params["x"], float)
    assert Reach(target="ball").params["hand"] == "auto"
    assert Fixate(target=[1, 2, 3]).describe() == {
        "name": "fixate", "task": "fixate", "status": "ready",
        "params": {"target": [1, 2, 3], "turn_base": True, "gain": 20.0}}


@pytest.mark.parametrize("task", sorted(PRIMITIVES))
def test_every_primitive_names_its_required_parameters(task):
    cls = PRIMITIVES[task]
    sample = {str: "right", float: 0.0, dict: {}, list: [], bool: False, int: 0}
    required = {k: sample[spec.types[0]] for k, spec in cls.parameters.items() if spec.required}
    cls(**required)
    for key, spec in cls.parameters.items():
        assert spec.help, f"{task}.{key} says what it is"
        if spec.required:
            with pytest.raises(ProgramError, match=f"needs parameter '{key}'"):
                cls(**{k: v for k, v in required.items() if k != key})


# -- on a robot: determinism ----------------------------------------------------------------------
def trace_digest(result) -> str:
    digest = hashlib.sha256()
    for t, q, poses in zip(result.trace.times, result.trace.configurations,
                           result.trace.object_poses, strict=True):
        digest.update(np.float64(t).tobytes() + np.asarray(q).tobytes())
        for name in sorted(poses):
            digest.update(name.encode() + poses[name].tobytes())
    for m in result.messages:
        digest.update(repr(m.to_dict()).encode())
    return digest.hexdigest()


def test_the_same_programs_on_fresh_worlds_give_identical_traces():
    """Programs that plan without a search (a walk along a clear straight line) and
    reactive ones, in one process."""
    digests = []
    for _ in range(2):
        w = World.load("romeo", "living_room")
        parts = [run(Walk(x=-0.2, y=-0.3), w), run(Fixate(target="vacuum", duration=1.0), w),
                 run(Posture(chain="right_arm_torso", posture="half_sitting"), w)]
        assert all(r.ok for r in parts), [r.reason for r in parts]
        digests.append([trace_digest(r) for r in parts])
    assert digests[0] == digests[1]


DETERMINISM_SCRIPT = textwrap.dedent("""
    import sys
    sys.path[:0] = {paths!r}
    from test_executor import trace_digest
    from taskmatrix.runtime.api import World, run
    from taskmatrix.tasks import Grasp, Reach
    w = World.load("romeo", "living_room", seed=3)
    print(trace_digest(run(Reach(target="ball"), w)), trace_digest(run(Grasp(object="ball"), w)))
""")


@pytest.mark.slow
def test_a_reach_planned_in_two_fresh_processes_gives_identical_traces():
    """OMPL draws from one random stream per process (seeded once), so a planning search
    repeats exactly in a fresh process with the same seed."""
    from conftest import ROOT

    script = DETERMINISM_SCRIPT.format(paths=[str(ROOT / "tests"), str(ROOT)])
    outs = [subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                           timeout=HANG_S) for _ in range(2)]
    for out in outs:
        assert out.returncode == 0, out.stderr[-2000:]
    assert outs[0].stdout.split() == outs[1].stdout.split()
    assert len(outs[0].stdout.split()) == 2


# -- a bug in a task's hook ------------------------------------------------------------------
class Boom(Count):
    """Raises RuntimeError at its third step (a bug, not a failed behaviour)."""

    task_name = "boom"

    def on_step(self, ctx):
        if self.steps == 2:
            raise RuntimeError("the hook fell over")
        return super().on_step(ctx)


class Mover(Count):
    """Moves the arm along a long ramp while it counts."""

    def on_start(self, ctx):
        from taskmatrix.skills.types import TimedTrajectory

        times = np.arange(0.0, 5.0 + 1e-9, 0.01)
        q = (times / 5.0)[:, None]
        self.command = ctx.backend.follow(self.name, [TimedTrajectory(
            "arm", ("arm",), times, q, np.full_like(q, 0.2), np.zeros_like(q))])
        return super().on_start(ctx)


def test_an_exception_in_a_hook_ends_the_run_stopping_every_task_and_keeps_the_trace(
        executor, monkeypatch):
    from taskmatrix.mdm import MachineBuilder
    from taskmatrix.mdm.machine import Machine
    from taskmatrix.skills.types import CommandState
    from taskmatrix.tasks import PRIMITIVES

    monkeypatch.setitem(PRIMITIVES, "count", Mover)
    monkeypatch.setitem(PRIMITIVES, "boom", Boom)
    machine = Machine(MachineBuilder("both").state("watch", "count", ticks=None,
                                                   claims=["right_arm"])
                      .state("buggy", "boom", ticks=None).start("watch", "buggy").build())
    result = executor.run(machine, max_time=10.0)
    assert (result.status, result.kind) == ("failed", FailureKind.INTERNAL)
    assert result.reason == "task 'both/buggy' raised RuntimeError: the hook fell over"
    assert isinstance(result.error.error, RuntimeError) and result.error.task == "both/buggy"
    assert executor.running == [] and executor.claims == {}
    timings = result.trace.timings
    assert (timings["both/watch"].status, timings["both"].status) == ("force-quit", "force-quit")
    assert "the hook fell over" in timings["both"].reason
    assert timings["both/watch"].reason == "machine 'both' stopped"
    assert result.trace.times[-1] == pytest.approx(0.03)  # the crashed tick is recorded
    # the mover's motion stopped where it was: the robot does not go on after the run
    assert executor.backend.status(0).state is CommandState.STOPPED
    arm = float(executor.state.q[3])
    executor.backend.advance(0.5)
    assert float(executor.state.q[3]) == arm


def test_a_tick_by_hand_raises_the_crash_naming_the_task(executor):
    from taskmatrix.runtime.executor import TaskCrash

    executor.start(Boom(name="b", ticks=None))
    executor.tick()
    executor.tick()
    with pytest.raises(TaskCrash, match="task 'b' raised RuntimeError: the hook fell over"):
        executor.tick()


def test_the_command_line_says_a_crash_in_one_line_and_its_traceback_with_debug(
        tmp_path, monkeypatch, capsys):
    from taskmatrix.cli import main
    from taskmatrix.tasks import PRIMITIVES

    monkeypatch.setitem(PRIMITIVES, "boom", Boom)
    program = tmp_path / "buggy.yaml"
    program.write_text("task: boom\nparams: {ticks: 10}\n")
    assert main(["run", str(program), "--robot", "panda", "--scene", "living_room"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == ("taskmatrix run: boom failed [internal]: task 'boom' raised "
                       "RuntimeError: the hook fell over"), err
    assert not any("Traceback" in line for line in err)
    assert main(["run", str(program), "--robot", "panda", "--scene", "living_room",
                 "--debug"]) == 1
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and "RuntimeError: the hook fell over" \
        in err
