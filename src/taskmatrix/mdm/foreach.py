"""A ``foreach`` state at run time: one task program per element of a list, one after the other.

A state written ``{foreach: $pieces, as: piece, machine: clean_spot.yaml, args: {piece:
$piece}}`` runs as a :class:`ForEach` (the loop of BehaviorTree.CPP's ``LoopNode`` over a
queue, or SMACH's ``Iterator``). Its rules, each with a test in ``tests/test_mdm.py``:

1. **In order.** The program of element ``i`` (named ``<state>[i]``, from 0) starts when the
   ``ForEach`` starts (``i`` = 0) or in the tick in which element ``i - 1`` completed, as a
   transition's ``execute`` would start it.
2. **Completion.** The ``ForEach`` completes (``task-complete``) when the last element's
   program has; over an empty list, at its start.
3. **Gone.** An element that names an object no longer in the world when its turn comes
   (removed: a tool took it in while an earlier element ran) is skipped; the completion's
   data lists the skipped elements (``skipped``). A list of the scene's debris stays right
   when sweeping one piece takes in the next.
4. **Failure.** An element's ``task-failed`` fails the ``ForEach`` at once: its reason names
   the element, its ``causes`` hold the failure's chain, its kind is the element's. The
   elements after it do not run (a machine's transition on the state's ``task-failed``
   decides what comes next). An element's program that cannot be built fails it with kind
   ``bad-input``.
5. **From outside.** Force-quit, it force-quits the running element first.
6. **User messages.** A user message the running element sends is passed on to the machine,
   as if the ``foreach`` state had sent it.

Like a machine, it claims no resources; its task name is ``machine`` (a program made of
other programs: the viewer and the MTM trace look through it to the tasks inside).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from taskmatrix.errors import ProgramError
from taskmatrix.failures import FailureKind
from taskmatrix.tasks.base import RUNNING, Done, Fail, Outcome, TaskContext, TaskProgram
from taskmatrix.tasks.messages import (
    FORCE_QUIT,
    SYSTEM_MESSAGES,
    TASK_COMPLETE,
    TASK_FAILED,
    Message,
)

ElementProgram = Callable[[str, Any], TaskProgram]
"""Makes the program of one element: ``(instance name, element) -> program``; a
ProgramError when it cannot be built."""


class ForEach(TaskProgram):
    """The programs of a list's elements, one after the other (the module's rules)."""

    task_name = "machine"

    def __init__(self, name: str, items: Sequence[Any], make: ElementProgram) -> None:
        super().__init__(name)
        self.items = list(items)
        self.make = make
        self.index = -1  # the element running, or the last one started
        self.current: TaskProgram | None = None
        self.skipped: list[Any] = []

    def describe(self) -> dict[str, Any]:
        """Name, status and the elements, JSON-friendly."""
        return super().describe() | {"foreach": list(self.items)}

    def on_start(self, ctx: TaskContext) -> Outcome:
        """Start the first element's program (rules 1 to 3)."""
        return self._next(ctx)

    def on_step(self, ctx: TaskContext) -> Outcome:
        """Nothing: the element's program is stepped by the executor."""
        return RUNNING

    def on_stop(self, ctx: TaskContext) -> None:
        """Force-quit the running element (rule 5)."""
        if self.current is not None and self.current.running:
            self.current.force_quit(ctx, f"'{self.name}' stopped")

    def receive(self, ctx: TaskContext, message: Message) -> None:
        """Handle a message from the running element's program (rules 1, 4, 6)."""
        if self.current is None or message.source != self.current.name or not self.running:
            return
        if message.kind == TASK_COMPLETE:
            outcome = self._next(ctx)
            if outcome is not None:
                self.finish(ctx, outcome)
        elif message.kind == TASK_FAILED:
            item = self.items[self.index]
            self.finish(ctx, Fail(message.failure_kind or FailureKind.INTERNAL,
                                  f"element {self.index} ({_text(item)}) failed: "
                                  f"{message.reason}",
                                  causes=(f"{message.source}: {message.reason}",)
                                  + message.causes))
        elif message.kind == FORCE_QUIT:
            self.finish(ctx, Fail(FailureKind.INTERNAL, f"element {self.index} "
                                  f"({_text(self.items[self.index])}) was stopped from "
                                  f"outside: {message.reason}"))
        elif message.kind not in SYSTEM_MESSAGES:
            ctx.send(Message(message.kind, self.name, ctx.time, data=dict(message.data)))

    def _next(self, ctx: TaskContext) -> Done | Fail | None:
        """Start the next element's program (skipping those gone), or complete after the
        last.
        """
        self.index += 1
        while self.index < len(self.items) and _gone(self.items[self.index], ctx):
            self.skipped.append(self.items[self.index])
            self.index += 1
        if self.index >= len(self.items):
            return Done({"elements": len(self.items), "skipped": list(self.skipped)})
        item = self.items[self.index]
        try:
            task = self.make(f"{self.name}[{self.index}]", item)
        except ProgramError as exc:
            return Fail(FailureKind.BAD_INPUT,
                        f"element {self.index} ({_text(item)}) cannot start: {exc.message}")
        self.current = task
        ctx.start(task, parent=self)
        return None


def _gone(item: Any, ctx: TaskContext) -> bool:
    """Whether ``item`` names an object that has been removed from the world."""
    return isinstance(item, str) and item in ctx.state.removed


def _text(item: Any) -> str:
    if isinstance(item, dict):
        return ", ".join(f"{k}={v}" for k, v in item.items())
    return str(item)
