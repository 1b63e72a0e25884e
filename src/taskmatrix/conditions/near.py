"""``near``: object x is within a distance of object y (paper §IV-A 2)."""

from __future__ import annotations

import numpy as np

from taskmatrix.conditions.base import Condition, ConditionResult
from taskmatrix.conditions.geometry import box_gap, object_box, reference_point
from taskmatrix.skills.body import Body
from taskmatrix.world.state import WorldState


class Near(Condition):
    """x is within ``distance`` metres of y.

    ``by="box"``: the gap between their world bounding boxes; ``by="point"``: the distance
    between reference points (the object's origin, or a task frame written ``vacuum.nozzle``).
    """

    def __init__(self, x: str, y: str, distance: float, by: str = "box") -> None:
        if by not in ("box", "point"):
            raise ValueError(f"near: 'by' is box or point, not '{by}'")
        self.x, self.y, self.distance, self.by = x, y, distance, by

    @property
    def name(self) -> str:
        """``near(x, y, d)``."""
        return f"near({self.x}, {self.y}, {self.distance:g})"

    def evaluate(self, state: WorldState, body: Body) -> ConditionResult:
        """Measures the gap and compares."""
        if self.by == "point":
            d = float(np.linalg.norm(reference_point(state, self.x)
                                     - reference_point(state, self.y)))
        else:
            d = box_gap(object_box(state, self.x), object_box(state, self.y))
        ok = d <= self.distance
        return ConditionResult(ok, f"{self.x} is {d:.3f} m from {self.y} "
                                   f"({'within' if ok else 'beyond'} {self.distance:g} m)")
