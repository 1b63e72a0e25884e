"""Conditions (paper §IV-A): pure Boolean functions of the world state, with a reason.

A condition never changes the world and never runs for long (BehaviorTree.CPP's condition
nodes are the model). It is used as a *precondition* (checked when a task starts) and as an
*incondition* (checked every tick while it runs); a false one ends the task with
``task-failed``, naming the condition and its reason.

Conditions see the world through :class:`~taskmatrix.world.state.WorldState` and the
robot-independent :class:`~taskmatrix.skills.body.Body`; never a robot model.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

from taskmatrix.skills.body import Body
from taskmatrix.world.state import WorldState


@dataclass(frozen=True)
class ConditionResult:
    """The value of a condition and why."""

    value: bool
    reason: str

    def __bool__(self) -> bool:
        return self.value


class Condition(ABC):
    """A Boolean function of world state. Subclasses implement :meth:`evaluate`."""

    @property
    @abstractmethod
    def name(self) -> str:
        """How messages name this condition, e.g. ``near(ball, shelf, 0.1)``."""

    @abstractmethod
    def evaluate(self, state: WorldState, body: Body) -> ConditionResult:
        """The condition's value in ``state``; must not change ``state``."""

    def __call__(self, state: WorldState, body: Body) -> ConditionResult:
        """Same as :meth:`evaluate`."""
        return self.evaluate(state, body)

    def __repr__(self) -> str:
        return self.name


class All(Condition):
    """True when every condition is true; the reason names the first false one."""

    def __init__(self, *conditions: Condition) -> None:
        self.conditions = conditions

    @property
    def name(self) -> str:
        """``all(a, b, ...)``."""
        return f"all({', '.join(c.name for c in self.conditions)})"

    def evaluate(self, state: WorldState, body: Body) -> ConditionResult:
        """Short-circuits on the first false condition."""
        for c in self.conditions:
            r = c.evaluate(state, body)
            if not r:
                return ConditionResult(False, f"{c.name} is false: {r.reason}")
        return ConditionResult(True, "all hold")


class Any(Condition):
    """True when at least one condition is true."""

    def __init__(self, *conditions: Condition) -> None:
        self.conditions = conditions

    @property
    def name(self) -> str:
        """``any(a, b, ...)``."""
        return f"any({', '.join(c.name for c in self.conditions)})"

    def evaluate(self, state: WorldState, body: Body) -> ConditionResult:
        """Short-circuits on the first true condition."""
        reasons = []
        for c in self.conditions:
            r = c.evaluate(state, body)
            if r:
                return ConditionResult(True, f"{c.name} holds: {r.reason}")
            reasons.append(f"{c.name}: {r.reason}")
        return ConditionResult(False, "none holds (" + "; ".join(reasons) + ")")


class Not(Condition):
    """The negation of a condition."""

    def __init__(self, condition: Condition) -> None:
        self.condition = condition

    @property
    def name(self) -> str:
        """``not(a)``."""
        return f"not({self.condition.name})"

    def evaluate(self, state: WorldState, body: Body) -> ConditionResult:
        """The opposite value, the same reason."""
        r = self.condition.evaluate(state, body)
        return ConditionResult(not r.value, r.reason)
