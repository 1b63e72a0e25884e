"""Executor benchmark: overhead per tick and per message, and a long fixate's speed.

Per bundled robot, in the living room, at 100 Hz (``dt`` 0.01 s):

- ``tick_us``: wall microseconds per tick of the executor running one task program that does
  nothing each tick (planning excluded: there is none). This is the executor's own cost:
  scripted objects, stepping, the kinematics update, the trace.
- ``message_us``: wall microseconds per message for programs that complete at once (each
  one start, its checks, one ``task-complete`` routed to a listener).
- ``fixate_realtime_factor``: simulated seconds per wall second of a fixate on the tennis
  ball rolling to and fro along the table's edge (0.5 m either way, a period of 8 pi s), for
  ``fixate_seconds`` simulated seconds: half a period in a full run (4 pi s, the ball out
  0.5 m to the robot's left and back), 5 s in a quick one. 1 is real time; below 1
  the fixation runs slower than real time (its per-tick collision check of the head's
  step). ``fixate_status`` and ``fixate_error_deg`` (the view error at the end) say whether
  it tracked, ``fixate_blocked`` whether a step was not taken because it would collide.

- ``pick_up_*``: the ``pick_up`` demo under each backend (``kinematic``, ``mujoco``; planning
  free): ``pick_up_<backend>_status``, its simulated seconds, and two real-time factors on
  CPU time: of the whole run (``pick_up_<backend>_rtf_cpu``: planning, inverse kinematics and
  grasp search included, which take no simulated time) and of the backend's own work
  (``pick_up_<backend>_backend_rtf_cpu``: simulated seconds per CPU second inside
  ``Backend.advance``: what a physics simulation costs per simulated second). Issue 18's
  target for ``mujoco`` is 5 (five times real time).

Each time is also given on CPU time (``tick_cpu_us``, ``message_cpu_us``, ``fixate_cpu_s``,
``fixate_realtime_factor_cpu``): the process's own, which waiting for a core on a shared
machine does not add to.

Every bundled robot is measured; one that cannot be loaded fails the benchmark. Run:
``taskmatrix bench executor [--quick]`` (writes bench/results/executor.json; quick:
bench/results/quick/).
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from typing import Any

import numpy as np

from bench.common import format_table, per_robot, write_result
from taskmatrix.robot.model import bundled_robots
from taskmatrix.runtime.api import World
from taskmatrix.runtime.executor import Executor
from taskmatrix.tasks.base import Done, Outcome, TaskContext, TaskProgram
from taskmatrix.tasks.fixate import Fixate
from taskmatrix.world.pose import Pose
from taskmatrix.world.scene import Motion
from taskmatrix.world.state import WorldState


class Idle(TaskProgram):
    """Does nothing for ``ticks`` ticks, then completes."""

    task_name = "idle"

    def __init__(self, ticks: int, name: str = "idle") -> None:
        super().__init__(name=name)
        self.ticks = ticks
        self.count = 0

    def on_step(self, ctx: TaskContext) -> Outcome:
        """Count the ticks."""
        self.count += 1
        return Done() if self.count >= self.ticks else None


class Instant(TaskProgram):
    """Completes as soon as it starts."""

    task_name = "instant"

    def on_start(self, ctx: TaskContext) -> Outcome:
        """Done at once."""
        return Done()


ROLL_PERIOD = 8 * np.pi
"""Seconds: the ball's roll, ``0.5 sin(t / 4)`` m along y, repeats after this."""


def rolling_ball(state: WorldState, seconds: float) -> WorldState:
    """A copy of ``state`` whose ball rolls to and fro along y for ``seconds``."""
    state = state.copy()
    start = state.object_poses["ball"].translation
    rolling = Motion(waypoints=tuple(
        (t, Pose(np.eye(3), start + np.array([0.0, 0.5 * np.sin(t / 4), 0.0])))
        for t in np.arange(0.0, seconds + 0.5, 0.25)))
    ball = replace(state.scene.objects["ball"], motion=rolling)
    state.scene = replace(state.scene, objects={**state.scene.objects, "ball": ball})
    return state


def bench_robot(name: str, ticks: int, messages: int, seconds: float) -> dict[str, Any]:
    """The figures of robot ``name``: ``ticks`` idle ticks, ``messages`` instant programs,
    a fixate of ``seconds`` simulated seconds on the rolling ball.
    """
    world = World.load(name, "living_room")
    ex = Executor(world.state.copy(), world.skills.body, world.skills, dt=0.01)
    t0, c0 = time.perf_counter(), time.process_time()
    ex.run(Idle(ticks), max_time=ticks * 0.01 + 1)
    tick_us = (time.perf_counter() - t0) / ticks * 1e6
    tick_cpu_us = (time.process_time() - c0) / ticks * 1e6

    ex = Executor(world.state.copy(), world.skills.body, world.skills, dt=0.01, record=False)
    received: list[Any] = []
    ex.listeners.append(received.append)
    t0, c0 = time.perf_counter(), time.process_time()
    for i in range(messages):
        ex.start(Instant(name=f"instant{i}"))
    message_us = (time.perf_counter() - t0) / messages * 1e6
    message_cpu_us = (time.process_time() - c0) / messages * 1e6
    if len(received) != messages:
        raise RuntimeError(f"{name}: {len(received)} of {messages} messages arrived")

    ex = Executor(rolling_ball(world.state, seconds), world.skills.body, world.skills, dt=0.01)
    t0, c0 = time.perf_counter(), time.process_time()
    fixated = ex.run(Fixate(target="ball", duration=seconds), max_time=seconds + 1)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    done = [m for m in fixated.messages if m.source == "fixate" and m.kind == "task-complete"]
    data = done[-1].data if done else {}
    return {
        "tick_us": tick_us,
        "tick_cpu_us": tick_cpu_us,
        "ticks": ticks,
        "message_us": message_us,
        "message_cpu_us": message_cpu_us,
        "messages": messages,
        "fixate_seconds": fixated.simulated_time,
        "fixate_wall_s": wall,
        "fixate_cpu_s": cpu,
        "fixate_realtime_factor": fixated.simulated_time / wall,
        "fixate_realtime_factor_cpu": fixated.simulated_time / cpu,
        "fixate_status": fixated.status,
        "fixate_error_deg": data.get("error_deg"),
        "fixate_blocked": data.get("blocked"),
    } | pick_up_under(name, "kinematic") | pick_up_under(name, "mujoco")


def pick_up_under(name: str, backend: str) -> dict[str, Any]:
    """The ``pick_up`` demo on robot ``name`` under ``backend``: status, simulated seconds,
    and the real-time factors (CPU) of the whole run and of the backend's own work.
    """
    from taskmatrix.mdm import PROGRAMS_DIR, load_behaviour, single_program
    from taskmatrix.runtime.api import make_backend

    world = World.load(name, "living_room", backend=backend)
    ex = Executor(world.state, world.skills.body, world.skills, dt=0.01,
                  backend=make_backend(world))
    inside = [0.0]
    advance = ex.backend.advance

    def timed(dt: float) -> None:
        c0 = time.process_time()
        advance(dt)
        inside[0] += time.process_time() - c0

    ex.backend.advance = timed  # type: ignore[method-assign]
    program = single_program(load_behaviour(PROGRAMS_DIR / "pick_up.yaml"))
    c0 = time.process_time()
    result = ex.run(program, max_time=120.0)
    cpu = time.process_time() - c0
    key = f"pick_up_{backend}"
    return {f"{key}_status": result.status,
            f"{key}_simulated_s": round(result.simulated_time, 3),
            f"{key}_rtf_cpu": round(result.simulated_time / cpu, 3) if cpu else None,
            f"{key}_backend_rtf_cpu": round(result.simulated_time / inside[0], 3)
            if inside[0] else None}


def run(quick: bool = False, *, robots: tuple[str, ...] | None = None,
        seconds: float | None = None) -> dict[str, Any]:
    """Measure every bundled robot (or ``robots``); the fixate runs ``seconds`` simulated
    seconds (half the ball's period: out 0.5 m and back; 5 s when ``quick``).
    """
    ticks, messages = (500, 500) if quick else (3000, 5000)
    seconds = seconds or (5.0 if quick else round(ROLL_PERIOD / 2, 2))
    names = tuple(robots or bundled_robots())
    return {"robots": per_robot(names, bench_robot, ticks, messages, seconds),
            "config": {"quick": quick, "robots": list(names), "dt": 0.01, "ticks": ticks,
                       "messages": messages, "fixate_seconds": seconds,
                       "scene": "living_room"}}


def main() -> None:
    """Run, write bench/results/executor.json (quick: bench/results/quick/), print a table."""
    quick = "--quick" in sys.argv[1:]
    result = run(quick=quick)
    print(f"written to {write_result('executor', result, quick=quick)}")
    print(format_table(result))


if __name__ == "__main__":
    main()
