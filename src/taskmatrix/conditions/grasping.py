"""``grasping``: a hand holds the object (paper §IV-A 5)."""

from __future__ import annotations

from taskmatrix.conditions.base import Condition, ConditionResult
from taskmatrix.skills.body import Body
from taskmatrix.world.state import WorldState


class Grasping(Condition):
    """``hand`` (or any hand, when None) holds ``object``."""

    def __init__(self, object: str, hand: str | None = None) -> None:
        self.object, self.hand = object, hand

    @property
    def name(self) -> str:
        """``grasping(object[, hand])``."""
        return f"grasping({self.object}{', ' + self.hand if self.hand else ''})"

    def evaluate(self, state: WorldState, body: Body) -> ConditionResult:
        """Looks up the attachments."""
        holder = state.holder(self.object)
        if holder is None:
            return ConditionResult(False, f"no hand holds {self.object}")
        if self.hand is not None and holder != self.hand:
            return ConditionResult(False, f"{self.object} is in the {holder} hand, not the "
                                          f"{self.hand}")
        return ConditionResult(True, f"the {holder} hand holds {self.object}")
