"""``graspable``: a hand is where it can grasp the object (paper §IV-A 4)."""

from __future__ import annotations

from taskmatrix.conditions.base import Condition, ConditionResult
from taskmatrix.skills.body import Body
from taskmatrix.world.shapes import point_distance
from taskmatrix.world.state import WorldState


class Graspable(Condition):
    """A free hand's grasp frame lies within ``tolerance`` metres of a graspable part.

    ``hand`` (or any hand, when None); closing the fingers there takes hold of ``object``.

    The grasp frame of every hand sits where the centre of a held object would be, so a
    hand placed for a grasp has its grasp frame inside the part.
    """

    def __init__(self, object: str, hand: str | None = None, tolerance: float = 0.02) -> None:
        self.object, self.hand, self.tolerance = object, hand, tolerance

    @property
    def name(self) -> str:
        """``graspable(object[, hand])``."""
        return f"graspable({self.object}{', ' + self.hand if self.hand else ''})"

    def evaluate(self, state: WorldState, body: Body) -> ConditionResult:
        """Distance from each free hand's grasp frame to the object's graspable parts."""
        if self.object not in state.scene.objects or self.object in state.removed:
            return ConditionResult(False, f"there is no object {self.object}")
        obj = state.scene.objects[self.object]
        if not obj.graspable:
            return ConditionResult(False, f"{self.object} is not graspable")
        sides = [self.hand] if self.hand else sorted(body.hands)
        T = state.object_poses[self.object]
        parts = [p for p in obj.parts if p.name in obj.graspable_parts] or list(obj.parts)
        best = None
        for side in sides:
            if side in state.attachments:
                continue
            frame = state.frames.get(f"hand.{side}")
            if frame is None:
                continue
            d = min(point_distance(p.shape, T @ p.T_object_part, frame.translation)
                    for p in parts)
            if best is None or d < best[0]:
                best = (d, side)
        if best is None:
            return ConditionResult(False, "no free hand")
        d, side = best
        ok = d <= self.tolerance
        return ConditionResult(ok, f"the {side} hand's grasp frame is {d:.3f} m from "
                                   f"{self.object}")
