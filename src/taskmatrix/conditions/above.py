"""``above``: x's bounding box is wholly above y's (paper §IV-A 3)."""

from __future__ import annotations

from taskmatrix.conditions.base import Condition, ConditionResult
from taskmatrix.conditions.geometry import object_box
from taskmatrix.skills.body import Body
from taskmatrix.world.state import WorldState


class Above(Condition):
    """The bottom of x's bounding box is above the top of y's (less ``tolerance`` metres).

    As the paper defines it, nothing is said of horizontal overlap: use ``near`` with it to
    say "on".
    """

    def __init__(self, x: str, y: str, tolerance: float = 1e-3) -> None:
        self.x, self.y, self.tolerance = x, y, tolerance

    @property
    def name(self) -> str:
        """``above(x, y)``."""
        return f"above({self.x}, {self.y})"

    def evaluate(self, state: WorldState, body: Body) -> ConditionResult:
        """Compares the bottom of x with the top of y."""
        x_lo, _ = object_box(state, self.x)
        _, y_hi = object_box(state, self.y)
        gap = float(x_lo[2] - y_hi[2])
        ok = gap >= -self.tolerance
        return ConditionResult(ok, f"bottom of {self.x} is {gap:+.3f} m from the top of "
                                   f"{self.y}")
