"""Planning that does not stop the world (``planning_time="charged"``).

A task that plans takes the simulated time its planning took: its commands start, and its
later messages are heard, that long after ``planning-started``, while every other task goes
on ticking. Handmade programs burn a known amount of processor time; the scenario runs a real
reach beside a fixation on a rolling ball, with a planner made slow.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
import pytest

from handmade import Count, make_executor
from taskmatrix.failures import FailureKind
from taskmatrix.mdm import MachineBuilder
from taskmatrix.mdm.machine import Machine
from taskmatrix.skills.types import TimedTrajectory
from taskmatrix.tasks import PRIMITIVES, Done, Fail
from taskmatrix.tasks.motion import Follower
from taskmatrix.world.scene import load_scene

THINK = 0.3
"""Processor seconds the handmade planner burns."""


def burn(seconds: float) -> None:
    """Spend ``seconds`` of processor time (a planner at work)."""
    start = time.process_time()
    while time.process_time() - start < seconds:
        pass


class Thinker(Count):
    """Says planning-started, burns :data:`THINK` s of processor time, then moves the arm
    along a 0.2 s ramp (or fails, with ``fail_at=0``)."""

    task_name = "thinker"
    plans = True

    def on_start(self, ctx):
        ctx.planning_started(self)
        burn(THINK)
        if self.params["fail_at"] == 0:
            return Fail(FailureKind.UNREACHABLE, "no plan")
        times = np.arange(0.0, 0.2 + 1e-9, 0.01)
        q = (times / 0.2)[:, None]
        self.follower = Follower(ctx, self, [TimedTrajectory(
            "arm", ("arm",), times, q, np.full_like(q, 5.0), np.zeros_like(q))])
        return None

    def on_step(self, ctx):
        self.steps += 1
        done = self.follower.progress(ctx)
        return done if isinstance(done, Fail) else (Done() if done else None)


@pytest.fixture(scope="module")
def scene(living_room_path):
    return load_scene(living_room_path)


@pytest.fixture(autouse=True)
def tasks(monkeypatch):
    monkeypatch.setitem(PRIMITIVES, "count", Count)
    monkeypatch.setitem(PRIMITIVES, "thinker", Thinker)


def both() -> Machine:
    return Machine(MachineBuilder("both").state("think", "thinker", claims=["right_arm"])
                   .state("watch", "count", ticks=None, claims=["head"])
                   .start("think", "watch")
                   .on("think", "task-complete", terminate="watch").build())


def run_charged(scene, machine: Machine, planning_time: str = "charged"):
    from taskmatrix.runtime.executor import Executor

    handmade = make_executor(scene)
    charged = Executor(handmade.state, handmade.body, handmade.skills,
                       planning_time=planning_time)
    charged.heard = []  # type: ignore[attr-defined]
    charged.listeners.append(lambda m: charged.heard.append(m))  # type: ignore[attr-defined]
    result = charged.run(machine, max_time=5.0)
    return charged, result


def test_while_a_task_plans_the_others_tick_and_its_motion_waits(scene):
    machine = both()
    _, result = run_charged(scene, machine)
    assert result.ok, result.reason
    (start, until), = result.trace.timings["both/think"].planning
    assert start == 0.0 and until >= THINK
    times = np.array(result.trace.times)
    arm = np.array([q[3] for q in result.trace.configurations])
    assert np.all(arm[times < until - 1e-9] == 0.0), "the arm waits for the plan"
    first = float(times[np.argmax(arm > 0.0)])
    assert until <= first < until + 0.02  # then it moves, at once
    watch = result.trace.timings["both/watch"]
    assert watch.status == "force-quit"  # when the 0.2 s motion ended, 20 ticks on
    assert watch.end == pytest.approx(first + 0.19, abs=1e-9)
    # the watcher was stepped on every tick while the thinker thought
    steps_while_thinking = int(np.sum((times > 0) & (times < until - 1e-9)))
    assert steps_while_thinking >= round(THINK / 0.01) - 1


def test_free_planning_moves_the_arm_at_the_next_tick(scene):
    _, result = run_charged(scene, both(), planning_time="free")
    assert result.ok
    assert result.trace.timings["both/think"].planning == []
    assert result.trace.configurations[1][3] > 0.0  # t = 0.01 s


def test_a_plan_that_fails_is_heard_when_the_planning_is_over(scene):
    machine = Machine(MachineBuilder("nope").state("think", "thinker", fail_at=0)
                      .start("think").build())
    executor, result = run_charged(scene, machine)
    assert result.status == "failed" and result.kind is FailureKind.UNREACHABLE
    failed = [m for m in executor.heard if m.kind == "task-failed" and m.source == "nope/think"]
    started = [m for m in executor.heard if m.kind == "planning-started"]
    assert started[0].time == 0.0
    assert failed[0].time >= THINK - 1e-9


def test_a_bad_planning_time_is_a_clear_error(scene):
    from taskmatrix.runtime.executor import Executor

    ex = make_executor(scene)
    with pytest.raises(ValueError, match="planning_time is one of free, charged, got 'later'"):
        Executor(ex.state, ex.body, ex.skills, planning_time="later")


# -- the scenario: a fixation keeps its lock while a reach beside it plans ------------------
class SlowPlanner:
    """The robot's planner, made to take at least ``seconds`` of processor time a query (a
    hard problem)."""

    def __init__(self, planner, seconds: float) -> None:
        self.planner, self.seconds = planner, seconds

    def plan(self, *args, **kwargs):
        burn(self.seconds)
        return self.planner.plan(*args, **kwargs)


@pytest.mark.slow
def test_fixate_keeps_a_rolling_ball_in_view_while_a_reach_beside_it_plans():
    """Issue 19's acceptance: fixate on a ball rolling at 0.5 m/s keeps it within 5 degrees
    on every tick while a reach beside it plans for at least 0.5 s (here: a planner slowed
    to 1 s a query, the error measured from 0.5 s, once the fixation has locked on); the
    trace shows the planning interval, and the reach then runs."""
    from taskmatrix.runtime.api import World, run
    from test_scenarios import box_centre, rolling_ball, view_error_deg

    w = World.load("talos", "living_room")
    w = dataclasses.replace(w, skills=dataclasses.replace(
        w.skills, planner=SlowPlanner(w.skills.planner, 1.0)))
    motion = rolling_ball(w)
    machine = Machine(MachineBuilder("look_and_reach")
                      .state("look", "fixate", target="ball", duration=motion.end_time,
                             turn_base=False)
                      .state("reach", "reach", target="cup_1", hand="right")
                      .start("look", "reach").build())
    result = run(machine, w, max_time=motion.end_time + 1.0, planning_time="charged")
    assert result.ok, result.reason
    timing = result.trace.timings["look_and_reach/reach"]
    assert timing.planning, "the reach planned"
    (start, until), *_ = timing.planning
    assert until - start >= 1.0  # so that at least 0.5 s of it comes after the lock-on
    assert timing.end > until  # it ran after planning
    settle = 0.5  # seconds for the fixation to lock on first, as in test_scenarios
    thinking = [view_error_deg(w, q, box_centre(w, "ball", motion.pose_at(t)))
                for t, q in zip(result.trace.times, result.trace.configurations, strict=True)
                if max(settle, start) - 1e-9 <= t <= until + 1e-9]
    assert len(thinking) >= 50 and len(thinking) >= round((until - settle) / 0.01), \
        "the fixation ticked on every tick while the reach planned"
    assert max(thinking) < 5.0, f"lag {max(thinking):.2f} deg while the reach planned"
    # (once the reach moves TALOS's torso, the head lags more: up to 8 degrees, measured
    # once under load; fixate alone is held to 5 degrees in test_scenarios)


def test_a_charged_run_shows_planning_and_motion_apart_in_its_json_and_its_mtm_analysis(
        tmp_path, capsys):
    import json

    from taskmatrix.cli import main
    from taskmatrix.mtm.trace import analyse_trace

    trace = tmp_path / "trace"
    assert main(["run", "pick_up", "--robot", "panda", "--scene", "living_room",
                 "--planning-time", "charged", "--json", "--record", str(trace)]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["planning_time"] == "charged" and payload["planning_s"] > 0
    reach = next(t for t in payload["tasks"] if t["task"] == "reach")
    assert reach["planning"] and reach["planning"][0][1] > reach["planning"][0][0]
    analysis = analyse_trace(trace)
    assert analysis.robot_planning_s == pytest.approx(payload["planning_s"])
    assert "s planning, " in analysis.to_text() and "s moving)" in analysis.to_text()
    free = tmp_path / "free"
    assert main(["run", "pick_up", "--robot", "panda", "--scene", "living_room",
                 "--planning-time", "free", "--json", "--record", str(free)]) == 0
    capsys.readouterr()
    assert analyse_trace(free).robot_planning_s is None
    assert "(planning not counted)" in analyse_trace(free).to_text()


# -- real time ---------------------------------------------------------------------------------
def test_a_realtime_run_is_paced_to_the_wall_clock_and_reports_its_ticks(scene):
    from taskmatrix.runtime.executor import Executor, tick_report

    handmade = make_executor(scene)
    executor = Executor(handmade.state, handmade.body, handmade.skills, dt=0.02)
    wall = time.perf_counter()
    result = executor.run(Count(name="c", ticks=25), realtime=True)
    wall = time.perf_counter() - wall
    assert result.ok and result.simulated_time == pytest.approx(0.5)
    assert wall >= 0.5 - 0.02, "25 ticks of 20 ms take half a second of wall time"
    report = tick_report(executor.tick_wall, 0.02)
    assert report["ticks"] == 26 and report["rate_hz"] == 50.0  # the start, then 25 ticks
    assert 0 <= report["p50_ms"] <= report["p99_ms"] <= report["max_ms"]
    assert tick_report([0.001, 0.03, 0.002], 0.02)["misses"] == 1


def test_rate_without_realtime_is_a_usage_error(capsys):
    from taskmatrix.cli import main

    assert main(["run", "pick_up", "--robot", "panda", "--scene", "living_room",
                 "--rate", "50"]) == 2
    assert "--rate paces a --realtime run" in capsys.readouterr().err
