"""Deliberation that takes simulated time (``planning_time="charged"``).

A task that plans says ``planning-started`` and then plans inside its hook, which takes no
simulated time by itself: the world would stand still while it thinks. When planning is
charged, the executor measures the processor time from ``planning-started`` to the end of
the hook (``T``) and lets the world go on for ``T`` simulated seconds before the plan takes
effect, as if the planner had run beside the clock:

- the commands the task sent to the backend in that hook wait in a :class:`Gate` and start
  moving at the first tick ``T`` after ``planning-started`` (until then their status is
  ``running``, and the parts the task holds stay still);
- the messages it sent after ``planning-started`` in that hook (its ``task-complete``, or a
  ``task-failed`` when no plan was found) are heard then too;
- the task is not stepped meanwhile; every other task is, tick by tick.

The plan was made from the world as it was when planning started, as a planner running
beside the clock would make it. ``T`` is measured processor time, so a charged run is not
reproducible to the tick: runs that compare traces (the tests, the trials) use ``free``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from taskmatrix.failures import FailureKind
from taskmatrix.skills.interfaces import Backend
from taskmatrix.skills.types import CommandState, CommandStatus, TimedTrajectory
from taskmatrix.world.pose import FloatArray

PLANNING_TIMES = ("free", "charged")
"""``free``: planning takes no simulated time (a seed gives one trace); ``charged``: it takes
the processor time it took (see the module's docstring)."""

_WAITING = CommandStatus(CommandState.RUNNING)


@dataclass
class _Held:
    owner: str
    send: Callable[[], int]  # sends it to the backend: its id there
    gate_id: int
    release: float | None = None  # simulated time it may start; None: the hook is running


class Gate:
    """The backend as tasks see it when planning is charged: a deliberating task's commands
    wait here until the world has caught up with its thinking. Everything else passes
    through to ``backend`` at once. ``clock`` gives the simulated time.
    """

    def __init__(self, backend: Backend, clock: Callable[[], float]) -> None:
        self.backend = backend
        self.clock = clock
        self.holding: str | None = None  # the owner whose commands are held (in its hook)
        self._ids: list[int | None] = []  # gate id -> backend id, None while held
        self._stopped: set[int] = set()
        self._held: list[_Held] = []

    # -- the protocol, as tasks use it ------------------------------------------------------
    def follow(self, owner: str, trajectories: Sequence[TimedTrajectory]) -> int:
        """Send (or hold) a ``follow``."""
        return self._command(owner, lambda: self.backend.follow(owner, trajectories))

    def close(self, owner: str, side: str, object_name: str, trajectory: TimedTrajectory,
              contacts: Sequence[str]) -> int:
        """Send (or hold) a ``close``."""
        return self._command(owner, lambda: self.backend.close(owner, side, object_name,
                                                               trajectory, contacts))

    def stream(self, owner: str, group: str, values: FloatArray) -> None:
        """Pass a ``stream`` through (tracking tasks do not plan)."""
        self.backend.stream(owner, group, values)

    def let_go(self, owner: str, side: str) -> str | None:
        """Pass a ``let_go`` through."""
        return self.backend.let_go(owner, side)

    def status(self, command: int) -> CommandStatus:
        """A held command is ``running`` (waiting to start); a dropped one ``stopped``."""
        if not 0 <= command < len(self._ids):
            raise ValueError(f"no command {command}: the backend has sent {len(self._ids)}")
        if command in self._stopped:
            return CommandStatus(CommandState.STOPPED, FailureKind.INTERNAL,
                                 "stopped before it started: its task ended")
        real = self._ids[command]
        return _WAITING if real is None else self.backend.status(real)

    def advance(self, dt: float) -> None:
        """Start the held commands whose time has come, then move the robot."""
        now = self.clock()
        due = [h for h in self._held if h.release is not None and h.release <= now + 1e-9]
        for held in due:
            self._held.remove(held)
            self._ids[held.gate_id] = held.send()
        self.backend.advance(dt)

    def stop(self, owner: str) -> None:
        """Drop ``owner``'s held commands; stop its running ones."""
        for held in [h for h in self._held if h.owner == owner]:
            self._held.remove(held)
            self._stopped.add(held.gate_id)
        self.backend.stop(owner)

    # -- the executor's -------------------------------------------------------------------
    def release(self, owner: str, at: float | None) -> None:
        """The hook of ``owner`` is over: its held commands start at ``at`` (simulated
        time), or now when ``at`` is None (it did not plan).
        """
        for held in [h for h in self._held if h.owner == owner and h.release is None]:
            if at is None:
                self._held.remove(held)
                self._ids[held.gate_id] = held.send()
            else:
                held.release = at

    def _command(self, owner: str, send: Callable[[], int]) -> int:
        gate_id = len(self._ids)
        if owner == self.holding:
            self._ids.append(None)
            self._held.append(_Held(owner, send, gate_id))
        else:
            self._ids.append(send())
        return gate_id

