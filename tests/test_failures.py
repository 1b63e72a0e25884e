"""Kinds of failure, layer by layer: the skills' typed results and the errors name theirs, the
primitives' failures carry the one of the skill result that caused them, and the documents
list every kind. (The lifecycle's kinds are in test_executor, a machine's in test_mdm, the
command line's in test_behaviours, the trials' in test_trials.)
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ROOT
from taskmatrix.errors import (
    GraspError,
    KinematicsError,
    PlanningError,
    ProgramError,
    RobotDescriptionError,
    SceneError,
    TaskMatrixError,
)
from taskmatrix.failures import FailureKind
from taskmatrix.skills.grasp_types import FingerClosure
from taskmatrix.skills.types import IKStatus, PlanStatus


@pytest.mark.parametrize(("status", "kind"), [
    (IKStatus.NOT_CONVERGED, "unreachable"),
    (IKStatus.OUT_OF_REACH, "unreachable"),
    (IKStatus.IN_COLLISION, "collision"),
    (PlanStatus.START_IN_COLLISION, "collision"),
    (PlanStatus.GOAL_IN_COLLISION, "collision"),
    (PlanStatus.NO_IK_SOLUTION, "unreachable"),
    (PlanStatus.TIMEOUT, "timeout"),
    (PlanStatus.NOT_CERTIFIED, "collision"),
])
def test_every_failed_status_of_a_skill_has_its_kind(status, kind):
    assert status.kind is FailureKind(kind)


def test_a_solved_request_is_no_failure():
    every = [*IKStatus, *PlanStatus]
    for status in every:
        if status.value == "solved":
            with pytest.raises(ValueError, match="is not a failure"):
                status.kind  # noqa: B018 - the property raises
        else:
            assert isinstance(status.kind, FailureKind)


def test_a_closing_that_does_not_hold_is_no_grasp():
    def closure(grasped):
        return FingerClosure("left", "ball", ("f",), np.zeros(1), ("limit",), (),
                             grasped=grasped, reason="" if grasped else "one side only")

    assert closure(False).kind is FailureKind.NO_GRASP
    with pytest.raises(ValueError, match="holds it"):
        closure(True).kind  # noqa: B018 - the property raises


def test_every_error_has_a_kind():
    assert GraspError("x").failure_kind is FailureKind.NO_GRASP
    for error in (SceneError("x"), ProgramError("x"), RobotDescriptionError("x")):
        assert error.failure_kind is FailureKind.BAD_INPUT
    for error in (KinematicsError("x"), PlanningError("x"), TaskMatrixError("x")):
        assert error.failure_kind is FailureKind.INTERNAL


@pytest.mark.parametrize("doc", ["docs/behaviours.md", "docs/skills.md"])
def test_the_documents_list_every_kind(doc):
    text = (ROOT / doc).read_text()
    for kind in FailureKind:
        assert f"| `{kind}` |" in text, f"{doc} says what {kind} is"


# -- on a robot: a primitive's failure has the kind of the skill result behind it ------------
@pytest.fixture(scope="module")
def g1():
    from taskmatrix.runtime.api import World

    return World.load("g1", "living_room")


def test_a_pose_beyond_reach_is_unreachable_and_a_walk_onto_the_sofa_is_collision(g1):
    from taskmatrix.runtime.api import run
    from taskmatrix.tasks import Reach, Walk

    far = run(Reach(target={"xyz": [0.3, -0.2, 2.5]}, hand="right"), g1, max_time=5.0)
    assert (far.status, far.kind) == ("failed", "unreachable"), far.reason
    assert far.reason.startswith("the right hand cannot reach that pose")
    sofa = run(Walk(x=-1.0, y=-2.0), g1, max_time=5.0)
    assert (sofa.status, sofa.kind) == ("failed", "collision"), sofa.reason
    assert "goal" in sofa.reason and "collision" in sofa.reason
    assert sofa.trace.timings["walk"].kind is FailureKind.COLLISION
