"""Message-Driven Machines at run time (paper §IV-D): a machine is itself a task program.

A :class:`Machine` runs the states of its :class:`~taskmatrix.mdm.spec.MachineSpec`. Its
states are task programs (primitives or other machines) started through the executor, so
they are stepped every tick like any program and claim their own resources; the machine
claims none. Every message a state sends comes to :meth:`Machine.receive`, at the end of the
tick in which it was sent, in the order sent. The rules, each with a tick-by-tick test in
``tests/test_mdm.py``:

1. **Start.** When the machine starts, the states of ``start`` are executed, in order.
2. **Execute.** Executing a state makes a new instance of its task program, named
   ``<machine>/<state>`` (``<machine>/<state>#2`` the second time, and so on) and starts it
   at once: a start failure is a ``task-failed`` message handled in the same tick; a started
   state is stepped from the next tick on. Executing a state that is **already running does
   nothing**: the running instance goes on (no restart, no second instance, no message).
3. **Transitions.** When a message arrives from a state, every transition ``(from that
   state, on that message)`` fires, in the order written; each takes its actions in the
   order terminate, execute, send.
4. **Terminate.** Terminating a running state force-quits it now: its ``on_stop`` runs, it
   releases its resources and it sends ``force-quit`` (handled like any message, so a
   transition ``on: force-quit`` from it fires). Terminating a state that is not running
   does nothing and sends nothing.
5. **Uncaught failure.** A ``task-failed`` from a state that no transition catches
   force-quits every running state (each sends ``force-quit``) and fails the machine with
   ``task-failed``. Its reason is a headline (:mod:`taskmatrix.tasks.reasons`, at most 200
   characters) that names the first failure in the machine, at any depth, caught or not,
   and, when another ended the machine, that one too: ``reach: no path to a grasp of cup:
   ...; then reach_other: tiago has no left hand`` (instances named under the machine, the
   primitives' reasons; ``let_go: no hand holds ball`` when the first failure is the one
   that ended it). Its ``causes`` hold the first failure and its details, then the chain of
   failures below it, outermost first, each once. Its kind is the kind of the failure that
   ended it (so the kind of the primitive's failure comes up through every level). A state
   that cannot be built fails the machine with kind ``bad-input``.
6. **Completion.** A state is *live* from when it is executed until the machine has heard
   its last message (``task-complete``, ``task-failed`` or ``force-quit``). The machine
   completes — ``task-complete``, in that very tick — as soon as, after handling a message,
   none of its states is live. A state that ended but whose message is still queued keeps
   the machine alive until that message is handled.
7. **From outside.** A machine force-quit from outside (by its parent's ``terminate``, or
   an uncaught failure there) force-quits its running states first.
8. **User messages.** ``send: M`` sends the user message ``M`` from the machine to its
   parent, where a transition ``(from this machine's state, on M)`` catches it.
9. **Lists.** When the machine starts, before its start states, a list parameter given as a
   selector (``{tagged: debris}``) becomes the list of the objects it selects
   (:func:`~taskmatrix.mdm.spec.resolve_selector`); a tag that no object has fails the
   machine with kind ``bad-input``. A ``foreach`` state runs as a
   :class:`~taskmatrix.mdm.foreach.ForEach` over its list, the loop variable bound to each
   element in turn.
10. **Claims started together.** When a machine starts, or a transition executes, several
   states whose tasks claim a common resource (both the right arm), none of those states
   starts: each fails at once with kind ``resource``, naming the resource and both states,
   whatever their order in the list. A state whose resource a state started earlier holds
   fails alone, naming the holder (the executor's rule for any claim).
"""

from __future__ import annotations

from typing import Any

from taskmatrix.errors import ProgramError
from taskmatrix.failures import FailureKind
from taskmatrix.mdm.foreach import ForEach
from taskmatrix.mdm.spec import MachineSpec, StateSpec, bind, is_selector, resolve_selector
from taskmatrix.tasks import PRIMITIVES
from taskmatrix.tasks.base import RUNNING, Done, Fail, Outcome, TaskContext, TaskProgram
from taskmatrix.tasks.messages import FORCE_QUIT, TASK_COMPLETE, TASK_FAILED, Message
from taskmatrix.tasks.reasons import fit

_ENDINGS = (TASK_COMPLETE, TASK_FAILED, FORCE_QUIT)
Failure = tuple[str, str, tuple[str, ...]]
"""A failure as a machine remembers it: the instance that failed, its reason, its causes."""


class Machine(TaskProgram):
    """A running Message-Driven Machine (the rules are in the module's docstring)."""

    task_name = "machine"

    def __init__(self, spec: MachineSpec, name: str | None = None, **params: Any) -> None:
        super().__init__(name or spec.name)
        self.spec = spec
        self.params = spec.bind_params(params)
        self.live: dict[str, str] = {}  # instance name -> state, until its last message
        self.current: dict[str, TaskProgram] = {}  # state -> its latest instance
        self.runs: dict[str, int] = {}  # state -> how many instances were started
        self.ignored: list[tuple[float, str]] = []  # (time, state): executed while running
        # the first failure in this machine, at any depth (caught or not), and the one that
        # ended it: (instance, reason, causes) of the primitive (or the failure to start)
        self.first: Failure | None = None
        self.last: Failure | None = None

    def describe(self) -> dict[str, Any]:
        """Name, machine, parameters and status, JSON-friendly."""
        return super().describe() | {"machine": self.spec.name}

    # -- lifecycle hooks ------------------------------------------------------------------
    def on_start(self, ctx: TaskContext) -> Outcome:
        """Resolve the selectors (rule 9), execute the start states (rule 1)."""
        for key, value in self.params.items():
            if self.spec.params[key].type == "list" and is_selector(value):
                try:
                    self.params[key] = resolve_selector(value, ctx.state)
                except ProgramError as exc:
                    return Fail(FailureKind.BAD_INPUT, f"parameter '{key}': {exc.message}")
        return self._execute(ctx, self.spec.start) or RUNNING

    def on_step(self, ctx: TaskContext) -> Outcome:
        """Nothing: the states are stepped by the executor; messages drive the machine."""
        return RUNNING

    def on_stop(self, ctx: TaskContext) -> None:
        """Force-quit the running states (rules 5 and 7)."""
        for task in list(self.current.values()):
            if task.running:
                task.force_quit(ctx, f"machine '{self.name}' stopped")

    # -- messages -------------------------------------------------------------------------
    def receive(self, ctx: TaskContext, message: Message) -> None:
        """Handle a message from one of this machine's states (rules 3–6, 8)."""
        state = self.live.get(message.source)
        if state is None:
            return  # not ours, or already done with
        if message.kind in _ENDINGS:
            del self.live[message.source]
        if not self.running:
            return  # the machine ended: what its states say now changes nothing
        fired = [t for t in self.spec.transitions
                 if t.source == state and t.on == message.kind]
        if message.kind == TASK_FAILED:
            ended = self._origin(state, message)
            if self.first is None:
                self.first = ended[0]
            if not fired:
                self.last = ended[1]
                self.finish(ctx, self._failure(message))
                return
        for t in fired:
            for s in t.terminate:
                task = self.current.get(s)
                if task is not None and task.running:
                    task.force_quit(ctx, f"terminated by machine '{self.name}' on "
                                         f"{message.kind} from '{state}'")
            outcome = self._execute(ctx, t.execute)
            if outcome is not None:
                self.finish(ctx, outcome)
                return
            for m in t.send:
                ctx.send(Message(m, self.name, ctx.time, data={"state": state}))
        if self.running and not self.live:
            self.finish(ctx, Done({"states": dict(self.runs)}))

    def _origin(self, state: str, message: Message) -> tuple[Failure, Failure]:
        """The first failure below a state's ``task-failed`` and the one that ended it: the
        message's own for a primitive, the state's for a machine.
        """
        own = (message.source, message.reason, message.causes)
        task = self.current.get(state)
        if isinstance(task, Machine) and task.name == message.source \
                and task.first is not None and task.last is not None:
            return task.first, task.last
        return own, own

    def _failure(self, message: Message) -> Fail:
        """The machine's failure on ``message``, a ``task-failed`` no transition catches
        (rule 5): the headline names the first failure in the machine (at any depth) and,
        when another ended it, that one (``a/b: why; then c: why``, the states' names under
        this machine's); the causes are the first failure's, then the chain of the one that
        ended it, outermost first; the kind is that of the failure that ended it.
        """
        assert self.first is not None and self.last is not None
        first, last = self.first, self.last
        prefix = f"{self.name}/"

        def said(failure: Failure) -> str:
            source = failure[0].removeprefix(prefix)
            return f"{source}: {failure[1]}" if failure[1] else source

        headline = said(last) if first[0] == last[0] else fit(said(first), said(last))
        causes: list[str] = []
        if first[0] != last[0]:
            causes += [f"{first[0]}: {first[1]}", *first[2]]
        causes += [f"{message.source}: {message.reason}", *message.causes]
        return Fail(message.failure_kind or FailureKind.INTERNAL, headline,
                    causes=tuple(causes))

    # -- executing a state ----------------------------------------------------------------
    def _execute(self, ctx: TaskContext, states: tuple[str, ...] | list[str]) -> Fail | None:
        """Start new instances of ``states``, in order (rule 2); a failure to build one fails
        us. States of the list that claim a common resource all fail to start (rule 10).
        """
        built: list[tuple[str, TaskProgram]] = []
        for state in states:
            outcome = self._prepare(ctx, state)
            if isinstance(outcome, Fail):
                return outcome
            if outcome is not None:
                built.append((state, outcome))
        for task, reason in self._conflicts(ctx, [t for _, t in built]).items():
            task.refuse(reason)
        for state, task in built:
            self.current[state] = task
            self.live[task.name] = state
            ctx.start(task, parent=self)
        return None

    def _prepare(self, ctx: TaskContext, state: str) -> TaskProgram | Fail | None:
        """A new instance of ``state``, or None when it is running already (rule 2)."""
        running = self.current.get(state)
        if running is not None and running.running:
            self.ignored.append((ctx.time, state))
            return None
        spec = self.spec.states[state]
        n = self.runs.get(state, 0) + 1
        name = f"{self.name}/{state}" + (f"#{n}" if n > 1 else "")
        try:
            task: TaskProgram
            if spec.foreach is not None:
                assert spec.loop is not None
                loop = spec.loop
                items = self.params[self.spec.foreach_list(spec).name] or []
                task = ForEach(name, items, lambda element_name, item: self._build(
                    spec, element_name, self.params | {loop: item}))
            else:
                task = self._build(spec, name, self.params)
        except ProgramError as exc:
            return Fail(FailureKind.BAD_INPUT, f"state '{state}' cannot start: {exc.message}")
        self.runs[state] = n
        return task

    @staticmethod
    def _conflicts(ctx: TaskContext, tasks: list[TaskProgram]) -> dict[TaskProgram, str]:
        """The tasks started together that claim a resource another of them claims, each
        with the reason it does not start: the same whatever their order in the list.
        """
        if len(tasks) < 2:
            return {}
        claims: dict[str, list[TaskProgram]] = {}
        for task in tasks:
            if isinstance(task, Machine | ForEach):
                continue  # they claim nothing themselves: their states do, when they start
            try:
                wanted = task.resources(ctx)
            except Exception:  # noqa: BLE001 - its own start will say what is wrong
                continue
            for resource in wanted:
                claims.setdefault(resource, []).append(task)
        out: dict[TaskProgram, str] = {}
        for resource in sorted(claims):
            both = claims[resource]
            if len(both) > 1:
                names = " and ".join(f"'{t.name}'" for t in sorted(both, key=lambda t: t.name))
                for task in both:
                    out.setdefault(task, f"resource '{resource}' is claimed by both {names}, "
                                         "started together: neither starts")
        return out

    @staticmethod
    def _build(spec: StateSpec, name: str, params: dict[str, Any]) -> TaskProgram:
        """The program of a state (of one element of a ``foreach``), its arguments bound."""
        args = bind(spec.args, params)
        args = {k: v for k, v in args.items() if v is not None}
        if spec.machine is not None:
            return Machine(spec.machine, name=name, **args)
        assert spec.task is not None
        return PRIMITIVES[spec.task](name=name, **args)
