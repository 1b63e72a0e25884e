"""``postural``: a chain of the robot is at a named posture (paper §IV-A 1)."""

from __future__ import annotations

import numpy as np

from taskmatrix.conditions.base import Condition, ConditionResult
from taskmatrix.skills.body import Body
from taskmatrix.world.state import WorldState


class Postural(Condition):
    """Every joint of ``posture`` (only those of ``group``, when given) is at its value.

    Within ``tolerance`` (radians or metres). The values are stored with the robot, not
    here, so porting needs no change.
    """

    def __init__(self, posture: str, group: str | None = None, tolerance: float = 1e-3) -> None:
        self.posture = posture
        self.group = group
        self.tolerance = tolerance

    @property
    def name(self) -> str:
        """``postural(group, posture)``."""
        return f"postural({self.group or 'all'}, {self.posture})"

    def evaluate(self, state: WorldState, body: Body) -> ConditionResult:
        """Compares the configuration with the posture's values."""
        if self.posture not in body.postures:
            return ConditionResult(False, f"{body.name} has no posture '{self.posture}'")
        idx, values = body.postures[self.posture]
        if self.group is not None:
            keep = np.isin(idx, body.group_indices(self.group))
            idx, values = idx[keep], values[keep]
        if idx.size == 0:
            return ConditionResult(False, f"posture '{self.posture}' has no joint in "
                                          f"'{self.group}'")
        err = np.abs(body.difference(state.q[idx], values, idx))  # modulo 2*pi: continuous
        worst = int(np.argmax(err))
        if err[worst] <= self.tolerance:
            return ConditionResult(True, f"at '{self.posture}' within {self.tolerance}")
        return ConditionResult(False, f"{body.coordinates[idx[worst]]} is {err[worst]:.4f} "
                                      f"from '{self.posture}'")
