"""Conditions (paper §IV-A): pure Boolean functions of world state, robot-independent."""

from taskmatrix.conditions.above import Above
from taskmatrix.conditions.base import All, Any, Condition, ConditionResult, Not
from taskmatrix.conditions.graspable import Graspable
from taskmatrix.conditions.grasping import Grasping
from taskmatrix.conditions.near import Near
from taskmatrix.conditions.postural import Postural

__all__ = ["Above", "All", "Any", "Condition", "ConditionResult", "Graspable", "Grasping",
           "Near", "Not", "Postural"]
