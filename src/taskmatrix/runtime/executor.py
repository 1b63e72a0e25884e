"""The executor: a fixed-step clock that runs task programs and records everything.

Each tick, in this order:

1. the clock advances by ``dt``;
2. scripted objects (those with a ``motion`` in the scene, unless a hand holds them) move to
   their pose at the new time;
3. the backend moves the robot for ``dt`` under the commands the programs sent
   (:meth:`~taskmatrix.skills.interfaces.Backend.advance`): the world state is then what it
   measures;
4. every running program is stepped, in the order they started: its inconditions are
   checked first (a false one fails it within this tick), then its ``on_step``;
5. the kinematics skill recomputes the robot's frames and moves held objects; a held tool
   with suction takes in what it passes over (:meth:`WorldState.take_in`), each taking
   said by a ``taken-in`` message from the object (``data: {"by": tool}``);
6. messages sent during the tick are delivered, in the order they were sent: a message from
   a program that a machine started goes to that machine (:meth:`receive`), and every
   message goes first to the observers in :attr:`Executor.listeners`; what a machine starts while
   it handles a message is started at once (so a start failure is said in this tick) and is
   stepped from the next tick on; messages sent while delivering join the end of the queue;
7. the tick is recorded: time, configuration, object poses, the semantic frames (hands,
   head) and what each hand holds.

With ``planning_time="charged"``, a program that says ``planning-started`` takes the
simulated time its planning took before its commands start and its later messages are heard;
it is not stepped meanwhile, the others are (:mod:`taskmatrix.runtime.deliberation`). The
default, ``free``, keeps planning out of the simulated clock.

An exception in a program's hook that is not a ``TaskMatrixError`` (a bug) is a
:class:`TaskCrash` naming the program: :meth:`Executor.run` then force-quits every running
program (their motion stops), records the tick and returns a failed run of kind ``internal``.

Resources are claimed when a program starts: a program that asks for a body part another
running program holds fails at once with ``task-failed`` naming the holder. Runs are
deterministic: nothing depends on the wall clock except the reported wall time (and a
planner that runs into its time budget).
"""

from __future__ import annotations

import time as wallclock
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from taskmatrix.backends.kinematic import KinematicBackend
from taskmatrix.errors import ProgramError
from taskmatrix.failures import FailureKind
from taskmatrix.runtime.deliberation import PLANNING_TIMES, Gate
from taskmatrix.skills.body import Body
from taskmatrix.skills.interfaces import Backend, SkillSet
from taskmatrix.tasks.base import TaskProgram, TaskStatus
from taskmatrix.tasks.messages import PLANNING_STARTED, TAKEN_IN, TASK_FAILED, Message
from taskmatrix.world.state import WorldState


@dataclass
class TaskTiming:
    """When a task instance ran, in simulated seconds, and how it ended (``reason``: the
    headline of its failure; ``causes``: the details; ``kind``: the kind of its failure,
    None unless it failed).
    """

    name: str
    task: str
    start: float
    end: float | None = None
    status: str = "running"
    reason: str = ""
    parent: str | None = None
    params: dict[str, Any] = field(default_factory=dict)
    kind: FailureKind | None = None
    causes: tuple[str, ...] = ()
    planning: list[tuple[float, float]] = field(default_factory=list)
    """When it deliberated with planning charged: (from, to) in simulated seconds."""

    @property
    def duration(self) -> float:
        """Seconds from start to end (to now, while running)."""
        return (self.end if self.end is not None else self.start) - self.start


@dataclass
class Trace:
    """Everything a run did: per tick the time, configuration, object poses, semantic frames
    (``hand.left``, ``hand.right``, ``head.view``) and what each hand holds; the messages;
    when each task instance ran.
    """

    coordinate_names: tuple[str, ...]
    times: list[float] = field(default_factory=list)
    configurations: list[np.ndarray] = field(default_factory=list)
    object_poses: list[dict[str, np.ndarray]] = field(default_factory=list)
    frames: list[dict[str, np.ndarray]] = field(default_factory=list)
    held: list[dict[str, str]] = field(default_factory=list)
    messages: list[Message] = field(default_factory=list)
    timings: dict[str, TaskTiming] = field(default_factory=dict)

    def record(self, state: WorldState) -> None:
        """Append one tick."""
        self.times.append(state.time)
        self.configurations.append(np.array(state.q, dtype=float))
        self.object_poses.append({n: p.matrix() for n, p in state.object_poses.items()
                                  if n not in state.removed})
        self.frames.append({n: p.matrix() for n, p in state.frames.items()})
        self.held.append({side: att.object for side, att in state.attachments.items()})


class TaskCrash(Exception):
    """A task program's hook (or a machine's handling of a message) raised an exception that
    is not a :class:`~taskmatrix.errors.TaskMatrixError`: a bug, not a failed behaviour.
    :meth:`Executor.run` ends the run on it (every task force-quit, all motion stopped, the
    trace kept); a caller that ticks by hand gets it raised, naming the task.
    """

    def __init__(self, task: str, error: Exception) -> None:
        super().__init__(f"task '{task}' raised {type(error).__name__}: {error}")
        self.task = task
        self.error = error


@dataclass
class RunResult:
    """How a run ended: status (``complete``, ``failed``, ``timeout``), why, and its trace.

    ``kind`` is the kind of the failure (:class:`~taskmatrix.failures.FailureKind`): the
    program's (for a machine, that of the failure below that made it fail), ``timeout``
    when the run's time limit stopped it; None when it completed. ``error`` is the
    :class:`TaskCrash` that ended a run whose task raised an unexpected exception (the run's
    status is then ``failed``, of kind ``internal``), with the original exception and its
    traceback.
    """

    status: str
    reason: str
    trace: Trace
    state: WorldState
    simulated_time: float
    wall_time: float
    kind: FailureKind | None = None
    error: TaskCrash | None = None

    @property
    def ok(self) -> bool:
        """Whether the program completed."""
        return self.status == "complete"

    @property
    def messages(self) -> list[Message]:
        """Every message of the run, in order."""
        return self.trace.messages

    def durations(self) -> dict[str, float]:
        """Simulated seconds per task instance."""
        return {n: t.duration for n, t in self.trace.timings.items()}


class Executor:
    """Runs task programs on a world state with a skill set; is their :class:`TaskContext`."""

    def __init__(self, state: WorldState, body: Body, skills: SkillSet, *, dt: float = 0.01,
                 record: bool = True, backend: Backend | None = None,
                 planning_time: str = "free") -> None:
        if dt <= 0:
            raise ValueError(f"the time step must be positive, got {dt}")
        if planning_time not in PLANNING_TIMES:
            raise ValueError(f"planning_time is one of {', '.join(PLANNING_TIMES)}, got "
                             f"{planning_time!r}")
        self.state = state
        self.body = body
        self.skills = skills
        self.planning_time = planning_time
        moves: Backend = backend if backend is not None else KinematicBackend(
            state, body, skills.kinematics)
        self._gate = Gate(moves, lambda: self.state.time) if planning_time == "charged" \
            else None
        self.backend: Backend = self._gate if self._gate is not None else moves
        self._thinking: dict[str, float] = {}  # task -> when its charged planning is over
        self._planning_from: dict[str, float] = {}  # task -> processor time at planning-started
        self._later: list[Message] = []  # messages of a deliberating task, heard at their time
        self.dt = dt
        self.running: list[TaskProgram] = []
        self.claims: dict[str, TaskProgram] = {}
        self.listeners: list[Callable[[Message], None]] = []
        self.parents: dict[str, TaskProgram] = {}  # instance name -> the machine that started it
        self.on_start: list[Callable[[str, str, float], None]] = []  # (name, task, time)
        self.trace = Trace(tuple(state.coordinate_names))
        self.tick_wall: list[float] = []  # wall seconds of each tick's work (run)
        self._queue: list[Message] = []
        self._delivering = False
        self._starting = 0
        self._record = record
        if record:
            self.trace.record(state)

    # -- TaskContext ------------------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated seconds since the start."""
        return self.state.time

    def planning_started(self, task: TaskProgram) -> None:
        """Send ``planning-started`` for ``task`` (one whose class says it plans)."""
        if not task.plans:
            raise ProgramError(f"task '{task.name}' ({task.task_name}) sent planning-started, "
                               "but its class does not say it plans (plans = True)")
        self.send(Message(PLANNING_STARTED, task.name, self.time))
        if self._gate is not None:
            self._planning_from[task.name] = wallclock.process_time()

    def send(self, message: Message) -> None:
        """Queue a message for delivery at the end of the tick (and record it); one of a
        task whose charged planning is not over is heard when it is.
        """
        if message.source in self._planning_from and message.kind != PLANNING_STARTED:
            self._later.append(message)
            return
        self.trace.messages.append(message)
        timing = self.trace.timings.get(message.source)
        if timing is not None and message.kind in ("task-complete", "task-failed",
                                                   "force-quit"):
            timing.end = message.time
            timing.status = message.kind
            timing.reason = message.reason
            timing.kind = message.failure_kind
            timing.causes = message.causes
        self._queue.append(message)

    def claim(self, task: TaskProgram, resources: frozenset[str]) -> str | None:
        """Claim ``resources`` for ``task``, all or none."""
        for r in sorted(resources):
            holder = self.claims.get(r)
            if holder is not None and holder is not task:
                return f"resource '{r}' is held by '{holder.name}' ({holder.task_name})"
        for r in resources:
            self.claims[r] = task
        return None

    def holder(self, resource: str) -> str | None:
        """The name of the running task that holds ``resource``, or None."""
        task = self.claims.get(resource)
        return task.name if task is not None else None

    def release(self, task: TaskProgram) -> None:
        """Release every resource ``task`` holds; it stops being stepped, and what it
        commanded the backend stops.
        """
        self.backend.stop(task.name)
        for r in [r for r, t in self.claims.items() if t is task]:
            del self.claims[r]
        if task in self.running:
            self.running.remove(task)

    # -- running ----------------------------------------------------------------------------
    def start(self, task: TaskProgram, parent: TaskProgram | None = None) -> None:
        """Start ``task`` now; it is stepped from the next tick on.

        With ``parent`` (a machine), the task's messages go to ``parent.receive``. Instance
        names are unique within a run: starting a second program under a name already used
        is a ProgramError.
        """
        if task.name in self.trace.timings:
            raise ProgramError(f"a task instance named '{task.name}' already ran in this run")
        self.trace.timings[task.name] = TaskTiming(
            task.name, task.task_name, self.time, parent=None if parent is None else parent.name,
            params=task.describe().get("params", {}))
        if parent is not None:
            self.parents[task.name] = parent
        for observer in self.on_start:
            observer(task.name, task.task_name, self.time)
        self.running.append(task)
        self._starting += 1
        try:
            _guarded(task.name, self._hook, task, task.start)
        finally:
            self._starting -= 1
        if task.status is not TaskStatus.RUNNING and task in self.running:
            self.running.remove(task)
        if not self._delivering and not self._starting:
            self._deliver()  # what a start said is heard once the outermost start is done

    def tick(self) -> None:
        """Advance the clock one step (see the module's docstring for the order)."""
        state = self.state
        state.time = round(state.time + self.dt, 9)
        for name, obj in state.scene.objects.items():
            if obj.motion is not None and state.holder(name) is None \
                    and name not in state.removed:
                state.object_poses[name] = obj.motion.pose_at(state.time)
        self.backend.advance(self.dt)
        if self._later:
            self._hear_later()
        for task in list(self.running):
            if self._thinking and self._thinking.get(task.name, -1.0) > state.time + 1e-9:
                continue  # deliberating: it is not stepped until its planning is over
            _guarded(task.name, self._hook, task, task.step)
        self.skills.kinematics.update(state)
        for name, tool in state.take_in():
            self.send(Message(TAKEN_IN, name, state.time, data={"by": tool}))
        self._deliver()
        if self._record:
            self.trace.record(state)

    def _hook(self, task: TaskProgram, hook: Callable[[Executor], None]) -> None:
        """Run ``task``'s start or step. With planning charged, a planning task's commands
        wait while the hook runs; if it said ``planning-started``, the processor time from
        then to the end of the hook is the simulated time the world goes on before its
        commands start and its later messages are heard (``runtime/deliberation.py``).
        """
        if self._gate is None or not task.plans:
            hook(self)
            return
        self._gate.holding = task.name
        try:
            hook(self)
        finally:
            self._gate.holding = None
            began = self._planning_from.pop(task.name, None)
            if began is None:
                self._gate.release(task.name, None)
            else:
                took = wallclock.process_time() - began
                until = self.time + took
                self._thinking[task.name] = until
                self._gate.release(task.name, until)
                self.trace.timings[task.name].planning.append((self.time, until))
                self._later = [m if m.source != task.name else replace(m, time=until)
                               for m in self._later]

    def _hear_later(self) -> None:
        """Send the held messages whose time has come (at this tick's time)."""
        due = [m for m in self._later if m.time <= self.time + 1e-9]
        self._later = [m for m in self._later if m.time > self.time + 1e-9]
        for message in due:
            self.send(replace(message, time=self.time))

    def _deliver(self) -> None:
        self._delivering = True
        try:
            while self._queue:
                message = self._queue.pop(0)
                for listener in list(self.listeners):
                    listener(message)
                parent = self.parents.get(message.source)
                if parent is not None:
                    receive = getattr(parent, "receive", None)
                    if receive is not None:
                        _guarded(parent.name, receive, self, message)
        finally:
            self._delivering = False

    def _crashed(self, program: TaskProgram, crash: TaskCrash) -> None:
        """End a run on ``crash``: force-quit the program and every task still running
        (what they commanded stops), say it, and record the tick. A hook that raises again
        while its task is stopped does not stop the others from being stopped.
        """
        self._queue.clear()  # what was to be heard in the crashed tick is not
        reason = f"stopped: {crash}"
        for task in [program, *reversed(self.running)]:
            if task.status is TaskStatus.RUNNING:
                try:
                    task.force_quit(self, reason)
                except Exception:  # noqa: BLE001 - the run is ending on the first error
                    self.release(task)
        program.reason = str(crash)
        for message in self._queue:  # heard by the listeners (a progress line), no machine
            for listener in list(self.listeners):
                listener(message)
        self._queue.clear()
        if self._record:
            self.trace.record(self.state)

    def run(self, program: TaskProgram, *, max_time: float = 120.0,
            realtime: bool = False) -> RunResult:
        """Start ``program`` and tick until it ends or ``max_time`` simulated seconds pass.

        With ``realtime``, the ticks are paced to the wall clock, one every ``dt`` seconds
        (a tick that ends early waits; one that ends late is a deadline miss, and the next
        starts at once, the schedule kept). Every run measures each tick's work in wall
        seconds (:attr:`tick_wall`; :func:`tick_report`).
        """
        t0 = wallclock.perf_counter()
        self.tick_wall = []
        try:
            start = wallclock.perf_counter()
            self.start(program)
            self.tick_wall.append(wallclock.perf_counter() - start)
            due = start + self.dt
            while program.status is TaskStatus.RUNNING and self.time < max_time - 1e-9:
                if realtime:
                    wait = due - wallclock.perf_counter()
                    if wait > 0:
                        wallclock.sleep(wait)
                    due += self.dt
                began = wallclock.perf_counter()
                self.tick()
                self.tick_wall.append(wallclock.perf_counter() - began)
        except TaskCrash as crash:
            self._crashed(program, crash)
            return RunResult("failed", str(crash), self.trace, self.state, self.time,
                             wallclock.perf_counter() - t0, FailureKind.INTERNAL, crash)
        if program.status is TaskStatus.RUNNING:
            program.force_quit(self, f"the run's time limit of {max_time:g} s was reached")
            self._deliver()
            status, reason, kind = "timeout", program.reason, FailureKind.TIMEOUT
        elif program.status is TaskStatus.COMPLETE:
            status, reason, kind = "complete", "", None
        else:
            status, reason, kind = "failed", program.reason, program.failure_kind
        failed = [m for m in self.trace.messages if m.kind == TASK_FAILED]
        if status == "failed" and not reason and failed:
            reason = failed[-1].reason
        if status == "failed" and kind is None:
            kind = failed[-1].failure_kind if failed else FailureKind.INTERNAL
        return RunResult(status, reason, self.trace, self.state, self.time,
                         wallclock.perf_counter() - t0, kind)


def _guarded(name: str, call: Callable[..., object], *args: Any) -> None:
    """Run ``call(*args)``, the code of program ``name``: an exception that is not a program error
    (bad input, raised as it is) becomes a :class:`TaskCrash` naming the program.
    """
    try:
        call(*args)
    except (ProgramError, TaskCrash):
        raise
    except Exception as exc:
        raise TaskCrash(name, exc) from exc


def tick_report(tick_wall: list[float], dt: float) -> dict[str, Any]:
    """The wall time of a run's ticks against their period ``dt``: how many, p50, p99 and
    max in milliseconds, and the deadline misses (ticks whose work took longer than ``dt``).
    The first entry is the program's start (planning at the start included).
    """
    if not tick_wall:
        return {"ticks": 0, "p50_ms": 0.0, "p99_ms": 0.0, "max_ms": 0.0, "misses": 0,
                "rate_hz": round(1.0 / dt, 3)}
    ms = np.asarray(tick_wall) * 1e3
    return {"ticks": len(ms), "p50_ms": round(float(np.percentile(ms, 50)), 3),
            "p99_ms": round(float(np.percentile(ms, 99)), 3),
            "max_ms": round(float(ms.max()), 3),
            "misses": int(np.sum(ms > dt * 1e3)), "rate_hz": round(1.0 / dt, 3)}
