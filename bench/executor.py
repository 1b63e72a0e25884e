"""Executor benchmark: overhead per tick and per message, and a long fixate's speed.

- ``tick_us``: wall microseconds per tick of the executor running one task program that does
  nothing each tick (planning excluded: there is none), TALOS in the living room. This is
  the executor's own cost: scripted objects, stepping, the kinematics update, the trace.
- ``message_us``: wall microseconds per message for programs that complete at once (each
  one start, its checks, one ``task-complete`` routed to a listener).
- ``fixate_realtime_factor``: simulated seconds per wall second of a fixate on a ball that
  rolls across the room (TALOS, 100 Hz), for ``fixate_seconds`` simulated seconds.

Run: ``taskmatrix bench executor [--quick] [--json]`` (writes bench/results/executor.json).
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from bench.common import format_table, write_result
from taskmatrix.runtime.api import World
from taskmatrix.runtime.executor import Executor
from taskmatrix.tasks.base import Done, Outcome, TaskContext, TaskProgram
from taskmatrix.tasks.fixate import Fixate
from taskmatrix.world.pose import Pose
from taskmatrix.world.scene import Motion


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


def run(quick: bool = False) -> dict[str, Any]:
    """Measure; return the figures."""
    world = World.load("talos", "living_room")
    ticks = 500 if quick else 3000
    ex = Executor(world.state.copy(), world.skills.body, world.skills, dt=0.01)
    t0 = time.perf_counter()
    ex.run(Idle(ticks), max_time=ticks * 0.01 + 1)
    tick_us = (time.perf_counter() - t0) / ticks * 1e6

    n_msg = 500 if quick else 5000
    ex = Executor(world.state.copy(), world.skills.body, world.skills, dt=0.01, record=False)
    received: list[Any] = []
    ex.listeners.append(received.append)
    t0 = time.perf_counter()
    for i in range(n_msg):
        ex.start(Instant(name=f"instant{i}"))
    message_us = (time.perf_counter() - t0) / n_msg * 1e6
    assert len(received) == n_msg

    seconds = 10.0 if quick else 60.0
    state = world.state.copy()
    start = state.object_poses["ball"].translation
    rolling = Motion(waypoints=tuple(
        (t, Pose(np.eye(3), start + np.array([0.0, 0.5 * np.sin(t / 4), 0.0])))
        for t in np.arange(0.0, seconds + 0.5, 0.25)))
    ball = replace(state.scene.objects["ball"], motion=rolling)
    state.scene = replace(state.scene, objects={**state.scene.objects, "ball": ball})
    ex = Executor(state, world.skills.body, world.skills, dt=0.01)
    t0 = time.perf_counter()
    ex.run(Fixate(target="ball", duration=seconds), max_time=seconds + 1)
    wall = time.perf_counter() - t0
    return {"robots": {"talos": {
        "tick_us": tick_us,
        "message_us": message_us,
        "fixate_seconds": seconds,
        "fixate_wall_s": wall,
        "fixate_realtime_factor": seconds / wall,
    }}}


def main() -> None:
    """Run the full benchmark and write bench/results/executor.json."""
    result = run(quick=False)
    print(f"written to {write_result('executor', result)}")
    print(format_table(result))


if __name__ == "__main__":
    main()
