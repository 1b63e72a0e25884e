"""The task-program base (paper §IV-C): the lifecycle lives here, once.

A task program is a function of time and state with parameters, run for a duration
(possibly unlimited). Authors subclass :class:`TaskProgram` and fill in hooks; the base owns
the lifecycle so that no task can forget a message or a resource (py_trees' ``tick()`` and
BehaviorTree.CPP's ``StatefulActionNode`` are the models):

- :meth:`TaskProgram.start` (final): checks the parameters' values against the world, then
  the preconditions, then claims the resources; any of these failing ends the task with
  ``task-failed`` naming the condition, the parameter or the holder of the resource (of kind
  ``bad-input`` unless :meth:`TaskProgram.check_world` says another, ``precondition``,
  ``resource``). Then
  :meth:`on_start` runs; it may plan (and say so with :meth:`TaskContext.planning_started`).
- :meth:`TaskProgram.step` (final), once a tick while running: checks the inconditions
  (a false one ends the task with ``task-failed`` within that tick), then :meth:`on_step`.
- A hook returns :data:`RUNNING` (``None``), :class:`Done` or :class:`Fail`; the base sends
  ``task-complete`` or ``task-failed``, calls :meth:`on_stop` and releases the resources. A
  :class:`~taskmatrix.errors.TaskMatrixError` that escapes a hook fails the task with the
  error's :attr:`~taskmatrix.errors.TaskMatrixError.failure_kind` (``internal`` for a skill
  request that cannot be posed).
- :meth:`TaskProgram.force_quit` (final): ends a running task from outside (a machine's
  ``terminate``, or an uncaught failure elsewhere) with ``force-quit``; :meth:`on_stop` runs.

Tasks see only the skill interfaces, the world state and the robot-independent
:class:`~taskmatrix.skills.body.Body` through :class:`TaskContext`: never a robot model.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, ClassVar, Protocol

from taskmatrix.conditions.base import Condition
from taskmatrix.errors import ProgramError
from taskmatrix.failures import FailureKind
from taskmatrix.skills.body import Body
from taskmatrix.skills.interfaces import Backend, SkillSet
from taskmatrix.tasks.messages import FORCE_QUIT, TASK_COMPLETE, TASK_FAILED, Message
from taskmatrix.tasks.reasons import MAX_REASON, clip, dedupe, labelled, one_line
from taskmatrix.world.state import WorldState


class TaskStatus(StrEnum):
    """Where a task is in its lifecycle."""

    READY = "ready"
    RUNNING = "running"
    COMPLETE = "complete"
    FAILED = "failed"
    QUIT = "force-quit"


@dataclass(frozen=True)
class Done:
    """A hook's answer: the task has completed."""

    data: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Fail:
    """A hook's answer: the task has failed: the kind of failure
    (:class:`~taskmatrix.failures.FailureKind`, required: derive it from the skill result
    that caused it where there is one), why as a headline, and the details.

    ``reason`` is the headline (:mod:`taskmatrix.tasks.reasons`): one line, at most
    :data:`~taskmatrix.tasks.reasons.MAX_REASON` characters, naming the decisive cause (the
    object or link in collision, the condition or limit that failed, the distance missing).
    ``causes`` are the details, one line each, each once: why each candidate was given up
    (:func:`gather`), or, for a machine, the failures below it. A
    longer reason is clipped here (:func:`~taskmatrix.tasks.reasons.clip`), the one place
    the bound is kept; when there are no causes, the whole text becomes the cause.
    """

    kind: FailureKind
    reason: str
    causes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        headline = clip(self.reason)
        causes = dedupe(self.causes)
        if not causes and len(one_line(self.reason)) > MAX_REASON:
            causes = (one_line(self.reason),)
        object.__setattr__(self, "reason", headline)
        object.__setattr__(self, "causes", causes)
        if not isinstance(self.kind, FailureKind):  # a string of the vocabulary, or an error
            try:
                kind = FailureKind(self.kind)
            except ValueError:
                raise ValueError(f"a failure's kind is one of {', '.join(FailureKind)}; got "
                                 f"{self.kind!r}") from None
            object.__setattr__(self, "kind", kind)


def gather(summary: str, tried: Sequence[tuple[str, Fail]], decisive: int = 0) -> Fail:
    """One failure of several tries ``(label, failure)``: of the kind of the decisive try
    (``tried[decisive]``), its reason that try's reason under ``summary`` (``summary:
    reason``; the reason alone when ``summary`` is empty), its causes the tries' details,
    one line per thing tried, each once (:func:`~taskmatrix.tasks.reasons.labelled`).
    """
    if not tried:
        raise ValueError("gather needs at least one try")
    chosen = tried[decisive][1]
    headline = f"{summary}: {chosen.reason}" if summary and chosen.reason else (
        summary or chosen.reason)
    return Fail(chosen.kind, headline, causes=labelled(tried))


def cannot_walk(robot: str, standing: Fail) -> Fail:
    """``standing``, the failure of a try from where the robot stands, when the task was
    asked to walk (``use_base``) and the robot's base is fixed (an arm on a table): its
    headline starts with what the robot lacks, then says what standing found.
    """
    return Fail(standing.kind, f"{robot} cannot walk (a fixed base); standing: "
                f"{standing.reason}", causes=standing.causes)


RUNNING = None
Outcome = Done | Fail | None


class TaskContext(Protocol):
    """What a task program may use: the world, the body, the skills, the backend, the clock.

    ``state`` is the world as the backend measures it: a task reads it and never writes the
    configuration or what a hand holds; it moves the robot by commands to ``backend``.
    """

    state: WorldState
    body: Body
    skills: SkillSet
    backend: Backend
    dt: float

    @property
    def time(self) -> float:
        """Simulated seconds since the start."""
        ...

    def planning_started(self, task: TaskProgram) -> None:
        """Send ``planning-started`` for ``task``."""
        ...

    def send(self, message: Message) -> None:
        """Send a message (a user message, or one of the system messages)."""
        ...

    def claim(self, task: TaskProgram, resources: frozenset[str]) -> str | None:
        """Claim resources for ``task``; the holder's name when one is taken, else None."""
        ...

    def release(self, task: TaskProgram) -> None:
        """Release every resource ``task`` holds."""
        ...

    def holder(self, resource: str) -> str | None:
        """The name of the running task that holds ``resource``, or None."""
        ...

    def start(self, task: TaskProgram, parent: TaskProgram | None = None) -> None:
        """Start another program now (a machine starts its states so); its messages go to
        ``parent``.
        """
        ...


@dataclass(frozen=True)
class Parameter:
    """A task parameter: its type(s), whether it is required, its default, its meaning."""

    types: tuple[type, ...]
    required: bool = False
    default: Any = None
    help: str = ""
    choices: tuple[Any, ...] = ()
    check: Callable[[Any], str | None] | None = None  # a message when the value is wrong


def _type_names(types: tuple[type, ...]) -> str:
    names = {bool: "true/false", int: "a whole number", float: "a number", str: "a string",
             list: "a list", dict: "a mapping", type(None): "nothing"}
    return " or ".join(names.get(t, t.__name__) for t in types)


class TaskProgram:
    """Base of every task program.

    Subclasses set ``task_name`` and ``parameters`` and fill in the hooks; they never
    override :meth:`start`, :meth:`step` or :meth:`force_quit`.
    """

    task_name: ClassVar[str] = ""
    parameters: ClassVar[dict[str, Parameter]] = {}
    plans: ClassVar[bool] = False
    """Whether the task deliberates and says so (``planning-started``): a machine may wait
    for that message only from a state whose task plans, and a task that does not plan may
    not send it."""

    def __init__(self, name: str | None = None, **params: Any) -> None:
        self.name = name or self.task_name
        self.params = self.validate(params)
        self.status = TaskStatus.READY
        self.started_at: float | None = None
        self.ended_at: float | None = None
        self.reason = ""
        self.failure_kind: FailureKind | None = None  # when it failed
        self._refused = ""  # why it may not claim its resources (see refuse)

    # -- parameters -------------------------------------------------------------------------
    @classmethod
    def validate(cls, params: dict[str, Any]) -> dict[str, Any]:
        """Parameters checked against :attr:`parameters`: unknown, missing, wrong type."""
        out: dict[str, Any] = {}
        for key in params:
            if key not in cls.parameters:
                known = ", ".join(cls.parameters) or "none"
                raise ProgramError(f"{cls.task_name} has no parameter '{key}'; its "
                                   f"parameters: {known}", field=key)
        for key, spec in cls.parameters.items():
            if key not in params or params[key] is None:
                if spec.required:
                    raise ProgramError(f"{cls.task_name} needs parameter '{key}' "
                                       f"({spec.help})", field=key)
                out[key] = spec.default
                continue
            out[key] = cls.check_value(key, params[key])
        return out

    @classmethod
    def check_value(cls, key: str, value: Any) -> Any:
        """``value`` checked as parameter ``key`` (type, choices, check); an int given for a
        number becomes a float. Raises ProgramError naming the parameter.
        """
        spec = cls.parameters[key]
        if float in spec.types and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, spec.types) or (isinstance(value, bool)
                                                 and bool not in spec.types):
            raise ProgramError(f"{cls.task_name}: parameter '{key}' must be "
                               f"{_type_names(spec.types)}, got {value!r}", field=key)
        if spec.choices and value not in spec.choices:
            raise ProgramError(f"{cls.task_name}: parameter '{key}' is one of "
                               f"{', '.join(map(str, spec.choices))}; got {value!r}",
                               field=key)
        if spec.check is not None:
            problem = spec.check(value)
            if problem:
                raise ProgramError(f"{cls.task_name}: parameter '{key}' {problem}",
                                   field=key)
        return value

    # -- hooks for authors ------------------------------------------------------------------
    def preconditions(self, ctx: TaskContext) -> list[Condition]:
        """Conditions that must hold for the task to start."""
        return []

    def inconditions(self, ctx: TaskContext) -> list[Condition]:
        """Conditions that must hold on every tick while the task runs."""
        return []

    def resources(self, ctx: TaskContext) -> frozenset[str]:
        """The body parts the task drives (``right_arm``, ``head``, ``base``, ...)."""
        return frozenset()

    def check_world(self, ctx: TaskContext) -> str | Fail | None:
        """A message when a parameter names something the world lacks (checked first): a
        failure of kind ``bad-input``, or a :class:`Fail` of another kind (an object that
        should be held and is not: ``lost-object``).
        """
        return None

    def on_start(self, ctx: TaskContext) -> Outcome:
        """Called once when the task starts, after the checks; may plan."""
        return RUNNING

    def on_step(self, ctx: TaskContext) -> Outcome:
        """Called once a tick while the task runs."""
        return Done()

    def on_stop(self, ctx: TaskContext) -> None:
        """Called once when the task ends, however it ends."""
        return None

    # -- the lifecycle (final) --------------------------------------------------------------
    @property
    def running(self) -> bool:
        """Whether the task is running."""
        return self.status is TaskStatus.RUNNING

    def start(self, ctx: TaskContext) -> None:
        """Start the task: checks, preconditions, resources, then :meth:`on_start`."""
        if self.status is not TaskStatus.READY:
            raise ProgramError(f"task '{self.name}' was started twice")
        self.status = TaskStatus.RUNNING
        self.started_at = ctx.time
        problem = self.check_world(ctx)
        if problem:
            self._end(ctx, problem if isinstance(problem, Fail)
                      else Fail(FailureKind.BAD_INPUT, problem))
            return
        for condition in self.preconditions(ctx):
            result = condition.evaluate(ctx.state, ctx.body)
            if not result:
                self._end(ctx, Fail(FailureKind.PRECONDITION, f"precondition {condition.name} "
                                    f"is false: {result.reason}"))
                return
        if self._refused:
            self._end(ctx, Fail(FailureKind.RESOURCE, self._refused))
            return
        holder = ctx.claim(self, self.resources(ctx))
        if holder is not None:
            self._end(ctx, Fail(FailureKind.RESOURCE, holder))
            return
        self._settle(ctx, self._guard(ctx, self.on_start))

    def step(self, ctx: TaskContext) -> None:
        """One tick: inconditions, then :meth:`on_step`."""
        if self.status is not TaskStatus.RUNNING:
            return
        for condition in self.inconditions(ctx):
            result = condition.evaluate(ctx.state, ctx.body)
            if not result:
                self._end(ctx, Fail(FailureKind.PRECONDITION, f"incondition {condition.name} "
                                    f"became false: {result.reason}"))
                return
        self._settle(ctx, self._guard(ctx, self.on_step))

    def refuse(self, reason: str) -> None:
        """Before it starts: the task will fail at its start, of kind ``resource``, for
        ``reason``, instead of claiming its resources (a machine starting two states that
        claim the same body part).
        """
        self._refused = reason

    def force_quit(self, ctx: TaskContext, reason: str = "") -> None:
        """End a running task from outside: ``force-quit``."""
        if self.status is not TaskStatus.RUNNING:
            return
        self.status = TaskStatus.QUIT
        self.reason = reason
        self.ended_at = ctx.time
        self._stop(ctx)
        ctx.send(Message(FORCE_QUIT, self.name, ctx.time, reason))

    def finish(self, ctx: TaskContext, outcome: Done | Fail) -> None:
        """End a running task on an event other than its own tick (a machine hearing from
        its states): ``task-complete`` or ``task-failed``, as a hook's answer would.
        """
        self._settle(ctx, outcome)

    def _guard(self, ctx: TaskContext, hook: Callable[[TaskContext], Outcome]) -> Outcome:
        """Run a hook; a skill's typed error becomes a failure naming it, of the error's
        kind.
        """
        from taskmatrix.errors import TaskMatrixError

        try:
            return hook(ctx)
        except ProgramError:
            raise
        except TaskMatrixError as exc:
            return Fail(exc.failure_kind, f"{type(exc).__name__}: {exc}")

    def _settle(self, ctx: TaskContext, outcome: Outcome) -> None:
        if outcome is not None and self.status is TaskStatus.RUNNING:
            self._end(ctx, outcome)

    def _end(self, ctx: TaskContext, outcome: Done | Fail) -> None:
        self.ended_at = ctx.time
        if isinstance(outcome, Fail):
            self.status = TaskStatus.FAILED
            self.reason = outcome.reason
            self.failure_kind = outcome.kind
        else:
            self.status = TaskStatus.COMPLETE
        self._stop(ctx)
        if isinstance(outcome, Fail):
            ctx.send(Message(TASK_FAILED, self.name, ctx.time, outcome.reason,
                             causes=outcome.causes, failure_kind=outcome.kind))
        else:
            ctx.send(Message(TASK_COMPLETE, self.name, ctx.time, data=outcome.data))

    def _stop(self, ctx: TaskContext) -> None:
        try:
            self.on_stop(ctx)
        finally:
            ctx.release(self)

    def describe(self) -> dict[str, Any]:
        """Name, task, parameters and status, JSON-friendly."""
        return {"name": self.name, "task": self.task_name, "status": self.status.value,
                "params": {k: v for k, v in self.params.items() if v is not None}}
