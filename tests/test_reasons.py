"""A failure's reason is a headline of at most 200 characters naming the decisive cause; the
details are its causes, one line per thing tried, each once (taskmatrix.tasks.reasons). How a
machine's headline names the first failure and the last is in test_mdm; the command line's
and the trials' in test_behaviours and test_trials.
"""

from __future__ import annotations

import pytest

from taskmatrix.failures import FailureKind
from taskmatrix.tasks.base import Fail, gather
from taskmatrix.tasks.reach import gather_tries
from taskmatrix.tasks.reasons import MAX_REASON, clip, fit, joined, labelled

PAIRS = ", ".join(f"gripper_right_fingertip_{n}_link ~ case" for n in range(1, 9))
PLANNER = f"every goal of 'right_arm_torso' is in collision (12 tried): {PAIRS}"


def test_a_short_reason_is_kept_on_one_line():
    assert clip("no hand holds ball") == "no hand holds ball"
    assert clip("two\n  lines") == "two lines"


def test_a_long_reason_is_cut_at_a_clause_and_keeps_what_it_names():
    text = "no collision-free path to target 1: " + PLANNER
    cut = clip(text)
    assert len(text) > MAX_REASON and len(cut) <= MAX_REASON
    assert cut.startswith("no collision-free path to target 1: every goal of 'right_arm_torso'")
    assert "gripper_right_fingertip_1_link ~ case" in cut and cut.endswith("…")
    assert not cut.endswith(", …"), "cut at a boundary, the separator dropped"


def test_a_collision_pair_cut_off_is_added_back():
    text = "no path to a grasp of cup_2: " + "x" * 300 + "; in collision: hand_safety_box ~ cup_1"
    cut = clip(text)
    assert len(cut) <= MAX_REASON
    assert cut.startswith("no path to a grasp of cup_2")
    assert cut.endswith("(hand_safety_box ~ cup_1)")


@pytest.mark.parametrize("limit", [10, 20, 60, 200])
def test_clip_never_exceeds_its_limit(limit):
    for text in ("a" * 500, "word " * 100, PLANNER * 3, "a ~ b; " * 80, "x" * 300 + PAIRS):
        assert len(clip(text, limit)) <= limit


def test_a_long_reason_of_a_fail_is_clipped_and_kept_whole_in_its_causes():
    text = "target 1 of 1 is out of the right hand's reach: " + PLANNER
    failed = Fail(FailureKind.COLLISION, text)
    assert len(failed.reason) <= MAX_REASON
    assert failed.causes == (text,)
    kept = Fail(FailureKind.COLLISION, text, causes=("a", "b", "a"))
    assert kept.causes == ("a", "b"), "given causes are kept, each once"


def test_fit_keeps_both_parts_shortening_the_first():
    first, then = "reach: " + "no path " * 40, "reach_other: tiago has no left hand"
    both = fit(first, then)
    assert len(both) <= MAX_REASON and both.startswith("reach: no path")
    assert both.endswith("; then reach_other: tiago has no left hand")
    assert fit("a: x", "b: y") == "a: x; then b: y"
    assert len(fit("a" * 300, "b" * 300)) <= MAX_REASON


def test_gathered_tries_say_each_detail_once_with_their_labels():
    start = Fail(FailureKind.COLLISION, "no path for the base: the start configuration of "
                                        "'base' is in collision: hand_safety_box ~ cup_1")
    tried = [("candidate 1 (right hand)", Fail(FailureKind.NO_GRASP, "no straight approach")),
             ("candidate 2 (right hand)", start), ("candidate 3 (right hand)", start)]
    failed = gather_tries("no collision-free path to a grasp of cup_2", tried)
    assert failed.kind is FailureKind.COLLISION, "the first try beyond the grasp skill decides"
    assert failed.reason == ("no collision-free path to a grasp of cup_2: no path for the base: "
                             "the start configuration of 'base' is in collision: "
                             "hand_safety_box ~ cup_1")
    assert failed.causes == ("candidate 1 (right hand): no straight approach",
                             f"candidates 2, 3 (right hand): {start.reason}")
    nested = gather_tries("", [("standing", failed), ("walking", failed)])
    assert nested.reason == failed.reason
    assert nested.causes == tuple(f"standing, walking: {c}" for c in failed.causes)


def test_no_grasp_anywhere_is_said_once():
    none = Fail(FailureKind.NO_GRASP, "no reachable, collision-free grasp of target")
    failed = gather_tries("", [("standing", none), ("walking", none), ("walking nearer", none)])
    assert (failed.kind, failed.reason) == (FailureKind.NO_GRASP, none.reason)
    assert failed.causes == (f"standing, walking, walking nearer: {none.reason}",)


def test_gather_needs_a_try_and_labelled_keeps_unlabelled_details():
    with pytest.raises(ValueError):
        gather("x", [])
    assert labelled([("", Fail(FailureKind.INTERNAL, "why"))]) == ("why",)


def test_numbered_labels_of_a_kind_are_said_once():
    assert joined(["candidate 1 (right hand)", "candidate 2 (left hand)",
                   "candidate 3 (right hand)", "standing"]) == (
        "candidates 1, 3 (right hand), candidate 2 (left hand), standing")
    assert joined(["walking", "walking nearer"]) == "walking, walking nearer"
