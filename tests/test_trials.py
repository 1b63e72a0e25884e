"""Randomized trials: the generator, the judging, the isolation, the pool and its backends.

The fast tests need no robot: the generator is a pure function of the key and of the parts
the robot's body has (each kind of infeasible trial has what makes it so, where it must be;
a robot that cannot walk gets trials within reach of where it stands; one without a head gets
its put_down trials as a class of their own), the verdicts follow the rules, a trial that
hangs is killed and one that crashes is reported, the worker speaks its protocol, a run of
part of the trial set writes its own file.
The slow ones run a small suite on every bundled robot (no infeasible trial may complete,
time out or hang, none may raise) and some of its trials again on a local Ray cluster
started here, in other chunks: they must give the same outcomes, fingerprints included.
The slow ones also assert that every infeasible trial they run fails cleanly (in the expected
state, with the expected kind of failure, its reason naming what it must), on a sample of
every kind of infeasible trial of every task on TALOS and G1, and that every failure reason
they meet is a headline: one line of at most 200 characters naming an object, a part of the
robot or a limit. The success rates are what the
benchmark measures (``taskmatrix bench trials``), not what these tests assert.
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import re
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from conftest import HANG_S
from taskmatrix.failures import FailureKind
from taskmatrix.tasks.reasons import MAX_REASON
from taskmatrix.trials import (
    EXPECTED_FAILURES,
    INFEASIBLE_KINDS,
    ROBOTS,
    TASKS,
    TrialKey,
    families,
    generate,
    keys,
    summarize,
)
from taskmatrix.trials.execute import Outcome, judge, run_trial
from taskmatrix.trials.generator import (
    BASE_X,
    BEYOND,
    CABINET_TOP,
    EXPECTED_LACKS,
    SIDE_TABLE,
    SIDE_TABLE_LOW,
    STANDING_DEPTH,
    STANDING_SIDE,
    TABLE_EDGE,
    family_of,
    kind_of,
)
from taskmatrix.trials.pool import chunks, run_trials
from taskmatrix.trials.scenes import WALL
from taskmatrix.trials.spec import (
    BEYOND_REACH,
    ENCLOSED,
    FEASIBLE,
    INSIDE_OBSTACLE,
    LACKING_KINDS,
    LACKS_FINGERS,
    LACKS_HEAD,
    LACKS_UPRIGHT,
    OUT_OF_REACH,
    Parts,
)

ARM_ON_A_TABLE = Parts(walks=False, looks=False)
"""A body with a fixed base and no head (the Panda's: the slow suite checks that its worker
draws its trials for these parts)."""
FIXED_WITH_A_HEAD = Parts(walks=False)
"""A body with a fixed base and a head (Alex's, an upper body; Baxter's, on its pedestal)."""
PARTS = {"panda": ARM_ON_A_TABLE, "alex": FIXED_WITH_A_HEAD, "baxter": FIXED_WITH_A_HEAD}
"""The bundled robots that lack a part a trial may need, and their parts (the others have
every one)."""


def parts_of(robot):
    """The parts of a bundled robot's body, as :data:`PARTS` says."""
    return PARTS.get(robot, Parts())


def drawn_for(outcome):
    """The trial of ``outcome`` as its worker drew it: for the body's parts and the kinds of
    object its hands were measured to take (every kind but those the outcome says were not
    drawn)."""
    from dataclasses import replace

    every = frozenset(k for kinds in families.KINDS.values() for k in kinds)
    parts = replace(parts_of(outcome["robot"]),
                    takes=every - set(outcome.get("extra", {}).get("not_taken", ())))
    return generate(TrialKey(outcome["robot"], outcome["task"], outcome["seed"],
                             outcome["feasible"]), parts)


# -- the generator ----------------------------------------------------------------------------
def by_name(trial, name):
    items = trial.scene["fixtures"] + trial.scene["objects"]
    return next(x for x in items if x["name"] == name)


def box_of(obj):
    """(min, max) of a generated object (its turn about the vertical as the worst case) or
    of a fixture made of box parts, metres.
    """
    from taskmatrix.trials.scenes import bounds

    xyz = np.array(obj["pose"]["xyz"], dtype=float)
    if "shape" in obj or obj.get("graspable"):
        lo, hi = bounds(obj)
        return xyz + lo, xyz + hi
    lows, highs = [], []
    for part in obj["parts"]:
        c = xyz + np.array(part["pose"]["xyz"], dtype=float)
        h = np.array(part["box"], dtype=float) / 2
        lows.append(c - h)
        highs.append(c + h)
    return np.min(lows, axis=0), np.max(highs, axis=0)


def test_a_trial_is_a_function_of_its_key():
    for key in keys(ROBOTS, TASKS, 2, 3):
        assert generate(key).to_dict() == generate(key).to_dict()
    scenes = {json.dumps(generate(TrialKey("talos", "reach", s, True)).scene) for s in range(20)}
    assert len(scenes) == 20, "seeds draw different scenes"
    a, b = generate(TrialKey("talos", "reach", 3, True)), generate(TrialKey("g1", "reach", 3, True))
    assert a.scene["placements"] != b.scene["placements"]


def test_kinds_cycle_with_the_seed_and_every_one_expects_its_kind_of_failure():
    for task in TASKS:
        assert kind_of(TrialKey("g1", task, 0, True)) == FEASIBLE
        seen = [kind_of(TrialKey("g1", task, s, False)) for s in range(len(INFEASIBLE_KINDS[task]))]
        assert seen == list(INFEASIBLE_KINDS[task])
        for kind in INFEASIBLE_KINDS[task]:
            failing, kinds, _ = EXPECTED_FAILURES[(task, kind)]
            assert kinds and all(isinstance(k, FailureKind) for k in kinds)
            expect = generate(TrialKey("g1", task, seen.index(kind), False)).expect
            assert (expect.failing, expect.kinds) == (failing, tuple(kinds))
    place_in = {kind: EXPECTED_FAILURES[("put_down", kind)][1:]
                for kind in INFEASIBLE_KINDS["put_down"]}
    assert place_in == {OUT_OF_REACH: (("unreachable",), ()),
                        ENCLOSED: (("collision",), ("case",)),
                        INSIDE_OBSTACLE: (("collision",), ("block",)),
                        BEYOND_REACH: (("unreachable", "collision"), ())}


def test_every_bundled_robot_is_in_the_trials():
    from taskmatrix.robot.model import bundled_robots

    assert sorted(ROBOTS) == bundled_robots()


def test_feasible_objects_lie_on_the_table_near_its_edge():
    for key in keys(ROBOTS, TASKS, 10, 0):
        trial = generate(key, parts_of(key.robot))
        table = by_name(trial, "table")
        top = max(p["pose"]["xyz"][2] + p["box"][2] / 2 for p in table["parts"])
        edge = table["pose"]["xyz"][0] - table["parts"][0]["box"][0] / 2
        lo, hi = box_of(by_name(trial, "target"))
        assert abs(lo[2] - top) < 1e-3, "resting on the top"
        assert 0.035 <= lo[0] - edge <= 0.15 + 1e-3, "4-14 cm in from the near edge"
        assert abs(edge - TABLE_EDGE) <= 0.03 + 1e-6
        for other in trial.scene["objects"][1:]:
            o_lo, o_hi = box_of(other)
            assert np.hypot(*(((o_lo + o_hi) / 2 - (lo + hi) / 2)[:2])) >= 0.15, "clutter away"
        assert trial.tags["shape"] in families.KINDS[trial.tags["family"]]


def test_side_tables_are_as_high_as_the_robot_can_put_an_object():
    walkers = [r for r in ROBOTS if parts_of(r).walks]
    tops = {robot: [] for robot in walkers}
    for key in keys(walkers, ["put_down"], 50, 0):
        trial = generate(key, parts_of(key.robot))
        if trial.program.args["target"] == "side_table":
            side = by_name(trial, "side_table")
            tops[key.robot].append(side["frames"]["surface"]["xyz"][2])
    for robot, heights in tops.items():
        assert len(heights) >= 15, f"{robot}: side tables are drawn about half the time"
        low = SIDE_TABLE_LOW.get(robot, SIDE_TABLE[0])
        assert all(low - 1e-3 <= h <= SIDE_TABLE[1] + 1e-3 for h in heights), robot
        assert min(heights) < low + 0.05, f"{robot}: the draw covers its range"


SMALLEST_OVER_TOP = 0.05
"""Metres from a table's top up to the hand holding a cup or carton put on it, at the least
(the smallest carton's half height, 4 cm, and the centimetre left under it)."""
LARGEST_OVER_TOP = 0.075
"""The same at the most (the tallest cup's half height, 5.5 cm, the centimetre, and the hand
up to 1 cm over the cup's centre)."""
PLACE_TOLERANCE = 0.02
"""Metres: how far from its place an object put on a table may be let go of (position's)."""


@pytest.mark.slow
def test_romeo_holds_an_object_taken_from_the_side_no_lower_than_its_least_side_table():
    """Why :data:`SIDE_TABLE_LOW` has Romeo: its torso only turns, so its hand, held level as
    the grasp skill takes a cup from the side, has a lowest height; below it a side table's
    top is out of reach, which a feasible trial must not be.
    """
    from taskmatrix.robot.model import load_robot
    from taskmatrix.skills.pinocchio import make_skills
    from taskmatrix.skills.pinocchio.world import initial_state
    from taskmatrix.skills.types import PoseTarget
    from taskmatrix.world.pose import Pose
    from taskmatrix.world.scene import load_scene

    robot = load_robot("romeo")
    skills = make_skills(robot)
    trial = generate(TrialKey("romeo", "put_down", 72, True))
    assert trial.tags["shape"] == "cup" and trial.tags["family"] == families.UPRIGHT
    path = Path(tempfile.mkdtemp()) / "trial.yaml"
    path.write_text(yaml.safe_dump(trial.scene))
    state = initial_state(robot, load_scene(path))
    shutil.rmtree(path.parent)
    best = skills.grasping.candidates(state, "target", use_base=True)[0]
    assert abs(best.approach[2]) < 0.05, "taken from the side"
    R = best.T_world_grasp.rotation
    vertical = R.T @ np.array([0.0, 0.0, 1.0])  # the hand may turn about it (put_down's)
    x0, y0 = state.q[:2]

    def reached(z):
        """The hand's height at a level hand pose this high somewhere before the robot."""
        for x in np.arange(0.0, 0.6, 0.04):
            for y in np.arange(-0.5, 0.5, 0.04):
                target = PoseTarget(Pose(R, np.array([x0 + x, y0 + y, z])),
                                    position_tolerance=0.005, angle_tolerance=0.05,
                                    free_axis=vertical)
                res = skills.kinematics.solve(best.side, target, state.q, max_restarts=8)
                if res.ok:
                    return float(skills.kinematics.hand_pose(res.q, best.side).translation[2])
        return None

    lowest = None
    for z in np.arange(0.80, 0.60, -0.01):
        found = reached(z)
        if found is None:
            break
        lowest = found
    assert lowest is not None and 0.70 < lowest < 0.80, lowest  # measured: 0.754 m
    assert SIDE_TABLE_LOW["romeo"] + SMALLEST_OVER_TOP + PLACE_TOLERANCE >= lowest
    assert SIDE_TABLE[0] + LARGEST_OVER_TOP + PLACE_TOLERANCE < lowest


def test_infeasible_trials_have_what_makes_them_so():
    for key in keys(ROBOTS, TASKS, 0, 6):
        trial = generate(key, parts_of(key.robot))
        if trial.kind in LACKING_KINDS:
            continue  # a trial the robot lacks a part for: see below
        obj = by_name(trial, "target")
        assert trial.tags["shape"] == "ball", "the object would be feasible but for the cause"
        lo, hi = box_of(obj)
        place_kind = key.task in ("position", "put_down")
        if trial.kind == OUT_OF_REACH:
            cabinet = by_name(trial, "cabinet")
            height = 2 * cabinet["pose"]["xyz"][2]
            assert CABINET_TOP[0] <= height <= CABINET_TOP[1]
            if not place_kind:
                assert abs(lo[2] - height) < 1e-3, "the object stands on the cabinet"
        elif trial.kind == ENCLOSED:
            c_lo, c_hi = box_of(by_name(trial, "case"))
            c_lo, c_hi = c_lo + WALL, c_hi - WALL  # the inner space (the table is its floor)
            if place_kind:
                lo = hi = place_point(trial)
            assert np.all(lo[:2] > c_lo[:2]) and np.all(hi < c_hi)
            assert lo[2] >= c_lo[2] - WALL - 1e-3, "on the case's floor (the table) or over it"
        elif trial.kind == BEYOND_REACH:
            counter = by_name(trial, "counter")
            c_lo, c_hi = box_of(counter)
            assert c_lo[1] <= -2.5 + 0.002 and c_hi[1] >= 2.5 - 0.002, "wall to wall"
            assert c_hi[0] >= 3.0 - 0.002 and abs(c_lo[2]) < 1e-3, "to the far wall, solid"
            centre = (lo + hi) / 2 if not place_kind else place_point(trial)
            assert abs(lo[2] - c_hi[2]) < 1e-3, "the object rests on the counter"
            assert BEYOND[0] - 1e-3 <= centre[0] - c_lo[0] <= BEYOND[1] + 1e-3, "far in"
            if place_kind:
                assert 0.035 <= lo[0] - c_lo[0] <= 0.15 + 1e-3, "the object near its front"
        elif trial.kind == INSIDE_OBSTACLE:
            block = by_name(trial, "block")
            b = np.array(block["pose"]["xyz"])
            h = np.array(block["shape"]["box"]) / 2
            point = (lo + hi) / 2 if not place_kind else place_point(trial)
            assert np.all(point >= b - h - 1e-9) and np.all(point <= b + h + 1e-9)
        if place_kind:
            assert len(trial.setup) == (2 if key.task == "position" else 0)


def place_point(trial):
    """The point a place-infeasible trial asks the object to go to."""
    target = trial.program.args["target"]
    if isinstance(target, dict):
        return np.array(target["xyz"])
    name, _, frame = target.partition(".")
    fixture = by_name(trial, name)
    return (np.array(fixture["pose"]["xyz"]) + np.array(fixture["frames"][frame]["xyz"])
            + [0, 0, 0.01 + 0.036])  # the object's centre, 1 cm over the frame


def test_a_robot_that_cannot_walk_gets_trials_within_reach_of_where_it_stands():
    """Its object no more than STANDING_SIDE to either side of it and STANDING_DEPTH in
    from the table's edge, a point target near where the object was, never the side table
    (beside the table: a walk); its descriptions and tags say so. A body that walks draws the
    trials it always drew."""
    fixed = Parts(walks=False)
    for key in keys(["talos", "panda"], TASKS, 12, 6):
        trial = generate(key, fixed)
        assert trial.tags["standing"] is True
        assert "cannot walk" in trial.description
        assert generate(key, Parts()).to_dict() == generate(key).to_dict()
        assert "standing" not in generate(key).tags
        if trial.kind != FEASIBLE:
            continue
        table = by_name(trial, "table")
        edge = table["pose"]["xyz"][0] - table["parts"][0]["box"][0] / 2
        lo, hi = box_of(by_name(trial, "target"))
        robot_y = trial.scene["placements"][key.robot]["y"]
        assert 0.035 <= lo[0] - edge <= STANDING_DEPTH + 1e-3
        assert abs((lo[1] + hi[1]) / 2 - robot_y) <= STANDING_SIDE + 1e-3
        target = trial.program.args.get("target")
        assert target != "side_table", "a side table is beside the table: a walk"
        if key.task == "position" and isinstance(target, dict):
            point = np.array(target["xyz"])
            centre = np.array(by_name(trial, "target")["pose"]["xyz"])  # what position moves
            assert np.all(np.abs(point[:2] - centre[:2]) <= [0.05 + 1e-3, 0.1 + 1e-3])
            assert 0.08 - 1e-3 <= point[2] - centre[2] <= 0.2 + 1e-3
    wider = [abs(by_name(generate(k), "target")["pose"]["xyz"][1]) for k in
             keys(["talos"], ["reach"], 40, 0)]
    assert max(wider) > STANDING_SIDE + 0.05, "a robot that walks: up to 0.3 m to the side"


def test_the_scenes_drawn_for_a_body_that_lacks_parts_pass_the_scene_check(tmp_path):
    from taskmatrix.skills.pinocchio.scene_check import layout_problems
    from taskmatrix.world.scene import load_scene

    path = tmp_path / "trial.yaml"
    for key in keys(["panda"], TASKS, 3, 3):
        trial = generate(key, ARM_ON_A_TABLE)
        path.write_text(yaml.safe_dump(trial.scene, sort_keys=False))
        assert [e.message for e in layout_problems(load_scene(path))] == [], key.label


def test_a_trial_the_robot_lacks_a_part_for_is_a_class_of_its_own():
    """put_down looks at the object: on a body without a head, every put_down trial, its
    key feasible or not, is lacks_head, drawn as a feasible one, and must fail at the look
    for want of the head. Without a hand with fingers no task can be done: lacks_fingers,
    not run. The other tasks of a headless body are as they were."""
    for key in keys(["panda", "g1"], TASKS, 4, 4):
        trial = generate(key, ARM_ON_A_TABLE)
        if key.task != "put_down":
            assert trial.kind == kind_of(key)
            continue
        assert trial.kind == LACKS_HEAD
        assert "lacks a head" in trial.description and "it must fail saying so" in (
            trial.description)
        failing, kinds, names = EXPECTED_LACKS[("put_down", LACKS_HEAD)]
        assert (trial.expect.failing, trial.expect.kinds, trial.expect.names) == (
            failing, tuple(str(k) for k in kinds), names)
        assert trial.program.args["target"] == "table", "drawn as a feasible one"
        assert trial.tags["family"] == families.UPRIGHT, "drawn as the trials always drew"
        assert not any(f["name"] in ("cabinet", "case", "block")
                       for f in trial.scene["fixtures"])
    fingerless = Parts(grasps=False)
    for key in keys(["g1"], TASKS, 1, 1):
        trial = generate(key, fingerless)
        assert trial.kind == LACKS_FINGERS and not trial.expect.failing
        out = run_trial(trial, None, None)  # never touches a robot
        assert out.status == "not-run" and not out.passed
        assert out.verdict == f"not run: g1 lacks a hand with fingers, which {key.task} needs"


# -- judging ----------------------------------------------------------------------------------
def fake_result(status, failures=()):
    messages = [SimpleNamespace(kind="task-failed", source=s, reason=r, time=0.0,
                                failure_kind=FailureKind(k)) for s, k, r in failures]
    return SimpleNamespace(status=status, reason=failures[0][2] if failures else "",
                           messages=messages)


def verdict(key, status, failures=(), parts=None):
    """The verdict on a run that ended in ``status`` with ``failures`` (state, kind, reason),
    the first first, of the trial of ``key`` for a body with ``parts``.
    """
    trial = generate(key, parts)
    outcome = Outcome.blank(trial)
    if failures:
        outcome.failed_state, outcome.failed_kind, outcome.failed_reason = failures[0]
    judge(trial, outcome, fake_result(status, failures), None, None, {})
    return outcome


def test_verdicts(monkeypatch):
    from taskmatrix.trials.checks import CHECKS

    feasible = TrialKey("g1", "reach", 0, True)
    monkeypatch.setitem(CHECKS, "reach", lambda *a: "")
    assert verdict(feasible, "complete").passed
    monkeypatch.setitem(CHECKS, "reach", lambda *a: "no hand can grasp it")
    out = verdict(feasible, "complete")
    assert not out.passed and out.verdict == "no hand can grasp it"
    assert not verdict(feasible, "failed", [("reach", "timeout", "no path")]).passed
    enclosed = TrialKey("g1", "pick_up", 1, False)
    assert kind_of(enclosed) == ENCLOSED
    right = ("pick_up/reach", "no-grasp",
             "no reachable, collision-free grasp of target; walking: ...")
    out = verdict(enclosed, "failed", [right])
    assert out.passed and out.verdict == "failed cleanly, of the expected kind (no-grasp)"
    out = verdict(enclosed, "complete")
    assert not out.passed and "reported success" in out.verdict
    out = verdict(enclosed, "timeout", [right])
    assert not out.passed and "did not fail cleanly" in out.verdict
    out = verdict(enclosed, "failed", [("pick_up/grasp", "no-grasp",
                                        "the hand does not hold target")])
    assert not out.passed and "first failure" in out.verdict
    out = verdict(enclosed, "failed", [("pick_up/reach", "resource",
                                        "resource 'base' is held, no grasp of target")])
    assert not out.passed and out.verdict.startswith(
        "the wrong kind of failure: resource, not no-grasp")
    out = verdict(enclosed, "failed", [("pick_up/reach", "no-grasp",
                                        "no reachable, collision-free grasp of cup")])
    assert not out.passed and out.verdict.startswith("the reason does not name target")
    inside = TrialKey("g1", "put_down", 2, False)
    assert kind_of(inside) == INSIDE_OBSTACLE
    ok = ("put_down/place", "collision",
          "no collision-free path to target 1: every goal of 'left_arm' is in collision (6 "
          "tried): left_wrist_pitch_link ~ Block")
    assert verdict(inside, "failed", [ok]).passed, "named whatever its case"
    table = ("put_down/place", "collision",
             "target 1 of 1 is out of the left hand's reach, walking or not: in collision "
             "there: body ~ table")
    assert not verdict(inside, "failed", [table]).passed, "the block must be named"
    blocked = ("put_down/place", "collision", "the way is blocked: body ~ table")
    assert not verdict(inside, "failed", [blocked]).passed, "named as a word of its own"
    beyond = ("put_down/place", "unreachable",
              "target 1 of 1 is out of the left hand's reach: the target is 0.1 m beyond the "
              "reach of chain 'left_arm'; in collision there: target ~ block")
    assert not verdict(inside, "failed", [beyond]).passed, "out of reach is not a collision"
    cabinet = TrialKey("g1", "put_down", 0, False)
    assert kind_of(cabinet) == OUT_OF_REACH
    assert verdict(cabinet, "failed", [beyond]).passed
    grasp = TrialKey("g1", "grasp", 0, False)
    away = ("grasp", "precondition", "precondition graspable(target) is false: the left hand's "
                                     "grasp frame is 1.9 m from target")
    assert verdict(grasp, "failed", [away]).passed
    other = ("grasp", "precondition", "precondition hand_free(target) is false: ...")
    assert not verdict(grasp, "failed", [other]).passed, "the graspable condition, named"
    for feasible in (True, False):  # a trial the robot lacks a part for: judged by the lack
        headless = TrialKey("panda", "put_down", 3, feasible)
        look = ("put_down/look", "bad-input", "panda has nothing to look with: its profile "
                "names no head (a view frame and the joints that aim it)")
        out = verdict(headless, "failed", [look], ARM_ON_A_TABLE)
        assert out.passed and out.verdict == "failed cleanly, of the expected kind (bad-input)"
        assert not verdict(headless, "complete", [], ARM_ON_A_TABLE).passed
        place = ("put_down/place", "unreachable", "target 1 of 1 is out of the right hand's "
                 "reach")
        assert not verdict(headless, "failed", [place], ARM_ON_A_TABLE).passed
        pick = ("put_down/pick/reach", "no-grasp", "panda cannot walk (a fixed base); "
                "standing: no reachable, collision-free grasp of target: out of reach")
        out = verdict(headless, "failed", [pick], ARM_ON_A_TABLE)
        assert not out.passed and "first failure" in out.verdict


def outcome(robot, task, feasible, passed, status, plan=0.0, wall=0.0, kind=FEASIBLE,
            shape="ball", extra=None):
    return {"label": f"{robot}/{task}/{plan}", "robot": robot, "task": task,
            "feasible": feasible, "passed": passed, "status": status, "plan_ms": plan,
            "wall_ms": wall, "total_ms": wall, "exec_s": 1.0, "kind": kind, "verdict": "",
            "description": "", "extra": extra or {"shape": shape}}


def test_summary_figures():
    items = [outcome("g1", "grasp", True, True, "complete", plan=p) for p in (10, 20, 30, 40)]
    items += [outcome("g1", "grasp", True, False, "failed", plan=99, shape="cup"),
              outcome("g1", "grasp", True, False, "setup-failed"),
              outcome("g1", "grasp", False, True, "failed", wall=5, kind=ENCLOSED),
              outcome("g1", "grasp", False, False, "complete", wall=7, kind=OUT_OF_REACH)]
    s = summarize(items)
    c = s["trials"]["g1"]["grasp"]
    assert c["feasible_trials"] == 6 and c["feasible_setup_failed"] == 1
    assert c["feasible_success_rate"] == pytest.approx(4 / 5)
    assert c["plan_p50_ms"] == pytest.approx(25.0)
    assert c["infeasible_clean_failure_rate"] == pytest.approx(0.5)
    assert c["fail_max_ms"] == 7
    assert c["feasible_by_shape"] == {"ball": {"trials": 4, "passed": 4},
                                      "cup": {"trials": 1, "passed": 0}}
    assert c["infeasible_by_kind"][ENCLOSED] == {"trials": 1, "clean": 1}
    assert len(s["failures"]) == 3
    assert c["feasible_by_family"] == {"upright": {"trials": 5, "passed": 4}}, "of old runs"
    assert c["lacking_trials"] == 0 and c["lacking_clean_failure_rate"] is None


def test_summary_figures_per_family():
    """Per family over every robot and task, and per robot and per task within it."""
    def of(robot, task, passed, family, shape, status="complete"):
        return outcome(robot, task, True, passed, status, extra={"family": family,
                                                                  "shape": shape})

    items = [of("g1", "reach", True, "tool", "hammer"), of("g1", "grasp", False, "tool",
                                                           "screwdriver", "failed"),
             of("talos", "reach", True, "tool", "hammer"), of("talos", "reach", True, "flat",
                                                              "phone"),
             of("talos", "grasp", False, "flat", "phone", "setup-failed"),
             outcome("talos", "reach", False, True, "failed", kind=ENCLOSED)]
    s = summarize(items)
    tool, flat = s["families"]["tool"], s["families"]["flat"]
    assert (tool["trials"], tool["passed"]) == (3, 2)
    assert tool["feasible_success_rate"] == pytest.approx(2 / 3)
    assert tool["robots"]["g1"] == {"trials": 2, "passed": 1, "feasible_success_rate": 0.5}
    assert tool["tasks"]["reach"]["feasible_success_rate"] == 1.0
    assert tool["kinds"] == {"hammer": 2, "screwdriver": 1}
    assert (flat["trials"], flat["passed"]) == (1, 1), "a set-up that failed tested nothing"
    assert set(s["families"]) == {"tool", "flat"}, "infeasible trials have no family"
    assert s["trials"]["talos"]["reach"]["feasible_by_family"] == {
        "tool": {"trials": 1, "passed": 1}, "flat": {"trials": 1, "passed": 1}}


def test_trials_the_robot_lacks_a_part_for_count_apart():
    """Neither a success nor a failure of the feasible or the infeasible figures: their own."""
    items = [outcome("panda", "put_down", True, True, "failed", kind=LACKS_HEAD),
             outcome("panda", "put_down", False, True, "failed", kind=LACKS_HEAD),
             outcome("panda", "put_down", True, False, "complete", kind=LACKS_HEAD),
             outcome("panda", "put_down", True, False, "not-run", kind=LACKS_FINGERS),
             outcome("panda", "put_down", True, True, "complete"),
             outcome("panda", "put_down", False, True, "failed", kind=ENCLOSED)]
    items[4]["extra"]["standing"] = True
    s = summarize(items)
    c = s["trials"]["panda"]["put_down"]
    assert c["feasible_trials"] == 1 and c["feasible_success_rate"] == 1.0
    assert c["infeasible_trials"] == 1 and c["infeasible_clean_failure_rate"] == 1.0
    assert c["lacking_trials"] == 4 and c["lacking_not_run"] == 1
    assert c["lacking_clean_failure_rate"] == pytest.approx(2 / 3)
    assert c["lacking_by_part"] == {LACKS_HEAD: {"trials": 3, "not_run": 0, "clean": 2},
                                    LACKS_FINGERS: {"trials": 1, "not_run": 1, "clean": 0}}
    assert c["standing_trials"] == 1
    assert [f["status"] for f in s["failures"]] == ["complete"], "not-run is no failure"


# -- isolation, the worker, the pool ----------------------------------------------------------
def test_chunks_share_out_the_keys_by_robot():
    ks = keys(ROBOTS, TASKS, 3, 2)
    for workers in (1, 2, 3, 8, 16):
        parts = chunks(ks, workers)
        flat = [k for _, chunk in parts for k in chunk]
        assert sorted(flat) == sorted(ks)
        assert all({k.robot for k in chunk} == {robot} for robot, chunk in parts)
        assert len(parts) >= min(workers, len(ks))


def test_a_hanging_trial_is_killed_within_its_budget(monkeypatch):
    """A trial that hangs without spending processor time (it would sleep ``HANG_S``) is
    killed by the wall-clock backstop, :data:`WALL_FACTOR` times its processor budget; the
    test holds no bound that a busy machine could break: the trial is killed, not waited
    for, and not before the backstop.
    """
    import taskmatrix.trials.isolation as isolation

    def hang(trial, robot, skills):
        time.sleep(HANG_S)

    monkeypatch.setattr(isolation, "run_trial", hang)
    trial = generate(TrialKey("g1", "reach", 0, False))
    t0 = time.monotonic()
    out = isolation.run_forked(trial, None, None, budget=0.5)
    waited = time.monotonic() - t0
    assert out.status == "killed" and not out.passed, out.verdict
    assert f"{isolation.WALL_FACTOR * 0.5:g} s by the wall clock" in out.verdict
    assert isolation.WALL_FACTOR * 0.5 <= waited < HANG_S, f"waited {waited:.1f} s"


def test_a_trial_that_spends_its_processor_budget_is_killed(monkeypatch):
    """The budget is processor seconds, the child's own (``RLIMIT_CPU``): a trial that
    computes past it is ended by the kernel, whatever the machine's load, and the verdict
    says which budget it spent."""
    import taskmatrix.trials.isolation as isolation

    def spin(trial, robot, skills):
        t0 = time.monotonic()
        while time.monotonic() - t0 < HANG_S:
            pass

    monkeypatch.setattr(isolation, "run_trial", spin)
    trial = generate(TrialKey("g1", "reach", 0, False))
    t0 = time.monotonic()
    out = isolation.run_forked(trial, None, None, budget=1.0)
    waited = time.monotonic() - t0
    assert out.status == "killed" and not out.passed, out.verdict
    assert out.verdict == "spent its processor budget of 1 s: killed"
    assert waited < HANG_S, f"waited {waited:.1f} s for a 1 s budget"


def test_a_trial_that_computes_slowly_is_killed_by_its_budget_not_the_wall_clock(monkeypatch):
    """On a loaded machine a trial computes slowly: here it gets a fifth of a core (it
    computes 50 ms, then waits 200 ms), so its 1 s of processor time takes 5 s, past the
    wall-clock backstop's 4 s. It is killed for its budget, as on a quiet machine: the
    backstop is for a child whose processor time stands still."""
    import taskmatrix.trials.isolation as isolation

    def starved(trial, robot, skills):
        t0 = time.monotonic()
        while time.monotonic() - t0 < HANG_S:
            start = time.process_time()
            while time.process_time() - start < 0.05:
                pass
            time.sleep(0.2)

    monkeypatch.setattr(isolation, "run_trial", starved)
    trial = generate(TrialKey("g1", "reach", 0, False))
    out = isolation.run_forked(trial, None, None, budget=1.0)
    assert out.status == "killed", out.verdict
    assert out.verdict == "spent its processor budget of 1 s: killed"


def test_a_trial_reads_its_processor_clock_finely(monkeypatch):
    """The planner's budget and its check-cost measurements run on the processor clock: in
    the trial's child it ticks finely. (Under ``RLIMIT_CPU``, the kernel's processor-time
    limit, a process reads it in scheduler ticks: 2-4 ms here, where a collision check takes
    0.1 ms, and a cost measured as 0 divided by zero.)"""
    import taskmatrix.trials.isolation as isolation

    def tick(trial, robot, skills):
        a = time.process_time()
        while (b := time.process_time()) == a:
            pass
        out = Outcome.blank(trial)
        out.status, out.passed, out.verdict = "complete", True, repr(b - a)
        return out

    monkeypatch.setattr(isolation, "run_trial", tick)
    out = isolation.run_forked(generate(TrialKey("g1", "reach", 0, True)), None, None)
    assert out.status == "complete", out.verdict
    assert float(out.verdict) < 1e-4, f"the child's processor clock ticks by {out.verdict} s"


def test_a_crashing_trial_is_reported(monkeypatch):
    import taskmatrix.trials.isolation as isolation

    monkeypatch.setattr(isolation, "run_trial", lambda *a: os._exit(3))  # as a crash in C would
    out = isolation.run_forked(generate(TrialKey("g1", "reach", 0, True)), None, None,
                               budget=10.0)
    assert out.status == "crashed" and "exit code 3" in out.verdict and not out.passed


def test_the_child_answers_with_the_outcome(monkeypatch):
    import taskmatrix.trials.isolation as isolation

    def fine(trial, robot, skills):
        out = Outcome.blank(trial)
        out.status, out.passed, out.verdict = "complete", True, "x" * 200_000  # > a pipe
        return out

    monkeypatch.setattr(isolation, "run_trial", fine)
    out = isolation.run_forked(generate(TrialKey("g1", "reach", 0, True)), None, None)
    assert out.passed and len(out.verdict) == 200_000


def test_the_worker_reports_a_robot_that_cannot_be_loaded():
    request = {"robot": "asimo",
               "keys": [["asimo", "reach", 0, True], ["asimo", "grasp", 1, False]]}
    proc = subprocess.run([sys.executable, "-m", "taskmatrix.trials.worker"],
                          input=json.dumps(request), capture_output=True, text=True,
                          timeout=HANG_S)
    assert proc.returncode == 0, proc.stderr
    lines = [json.loads(x) for x in proc.stdout.splitlines()]
    assert [o["label"] for o in lines] == ["asimo/reach/0/feasible", "asimo/grasp/1/infeasible"]
    assert all(o["status"] == "error" and "asimo" in o["verdict"] for o in lines)


def test_unknown_trial_tasks_are_refused():
    with pytest.raises(ValueError, match="unknown trial task"):
        generate(TrialKey("g1", "juggle", 0, True))


# -- on the robots ----------------------------------------------------------------------------
SUITE = keys(ROBOTS, TASKS, 1, 1)
"""One feasible and one infeasible trial (out of reach: the first kind) per robot and task
(on the Panda, whose body has no head, both of put_down's are lacks_head)."""
EXTRA = [TrialKey("g1", "position", 1, False), TrialKey("g1", "put_down", 2, False)]
"""And an enclosed and an inside-obstacle one."""
DISTRIBUTED = [TrialKey("panda", "reach", 0, True), TrialKey("panda", "position", 0, False),
               TrialKey("panda", "pick_up", 0, True)]
"""Run on Ray too, in two chunks (locally, in one): the Panda's, whose worker starts in
seconds (a G1 worker measures its hands for over a minute first, in each chunk)."""
MENDED = {
    TrialKey("g1", "put_down", 0, True): "fixate chased the ball in G1's hand with the waist",
    TrialKey("tiago", "put_down", 44, True): "the nearest lift put the elbow in the clutter",
    TrialKey("romeo", "put_down", 28, True): "the walk to the grasp, arms as they were, ended "
                                             "with the reaching arm in the table",
    TrialKey("talos", "put_down", 18, True): "bent over the side table, the other gripper "
                                             "in the leg, at every place to stand",
}
"""Feasible trials that failed at an earlier commit, and why (each mended since). Each is of
the upright family, drawn as it was then (the test checks it). G1's put_down 13, TIAGo's 6 and
Romeo's 46 were here too; since there are families of object their seeds draw other families
(each a carton by a board), not the trials that failed."""

MENDED_TOOLS = {
    TrialKey("baxter", "put_down", 17001, True): "the straight way out of the grasp put the "
                                                 "elbow in the spheres about the head",
    TrialKey("baxter", "pick_up", 17007, True): "the same, the other arm",
}
"""Feasible trials of the tool family that failed at an earlier commit (``7a52289``), and
why: an approach now also backs out of other arm configurations at the grasp
(``tasks/approach.py``)."""


LIMIT = re.compile(r"\d+(\.\d+)?\s*(m|cm|mm|s|rad|deg|°|%)\b|\blimits?\b")
"""A limit named in a reason: a figure with its unit (the distance missing, the time
budget), or the word itself (a joint limit)."""


@functools.cache
def body_names(robot: str) -> frozenset[str]:
    """The names a reason may give of the robot's body: its frames (links, joints), its
    collision geometries, its planning groups, its hands and chains' names."""
    from taskmatrix.robot.model import load_robot

    r = load_robot(robot)
    names = {str(f.name) for f in r.model.frames}
    names |= {str(g.name) for g in r.collision_model.geometryObjects}
    names |= {str(g.name).rsplit("_", 1)[0] for g in r.collision_model.geometryObjects}
    return frozenset(names | set(r.groups) | set(r.hands))


def unnamed_cause(outcome) -> str | None:
    """Why ``outcome``'s failure reasons break the headline contract (None when they keep
    it): each is one line of at most 200 characters that names an object of the trial's
    scene, a part of the robot's body (a link, a joint, a group, a hand) or a limit — or, in
    a trial the robot lacks a part for, that part (the head it has not).
    """
    if outcome["status"] not in ("failed", "timeout"):
        return None
    trial = drawn_for(outcome)
    objects = {x["name"] for x in trial.scene["fixtures"] + trial.scene["objects"]}
    known = objects | body_names(outcome["robot"])
    if trial.kind in LACKING_KINDS:
        known |= set(trial.expect.names)
    for reason in (outcome["reason"], outcome["failed_reason"]):
        if len(reason) > MAX_REASON or "\n" in reason:
            return f"{len(reason)} characters: {reason}"
        words = set(re.findall(r"[\w.\-+]+", reason)) | set(re.findall(r"'([^']+)'", reason))
        if not (words & known or LIMIT.search(reason) or re.search(r"\b(left|right) hand\b",
                                                                     reason)):
            return f"names no object, link or limit: {reason}"
    return None


INFEASIBLE_SAMPLE = [TrialKey(robot, task, seed, False) for robot in ("talos", "g1")
                     for task in TASKS for seed in range(len(INFEASIBLE_KINDS[task]))]
"""Every kind of infeasible trial of every task, once, on TALOS and on G1."""


@pytest.fixture(scope="module")
def trial_outcomes():
    """The outcomes of the suite, the extra, the mended and the infeasible sample's trials,
    by label, from one pool: each robot is loaded once (a key in two lists runs once: a
    trial is a function of its key)."""
    ran = list(dict.fromkeys([*SUITE, *EXTRA, *MENDED, *MENDED_TOOLS, *INFEASIBLE_SAMPLE]))
    return {o["label"]: o for o in run_trials(ran, workers=2)}


@pytest.fixture(scope="module")
def suite_outcomes(trial_outcomes):
    return {k.label: trial_outcomes[k.label] for k in [*SUITE, *EXTRA]}


@pytest.mark.slow
def test_every_trial_ends_and_no_infeasible_one_reports_success(suite_outcomes):
    assert len(suite_outcomes) == len(SUITE) + len(EXTRA)
    for label, o in suite_outcomes.items():
        assert o["status"] not in ("error", "crashed", "killed"), f"{label}: {o['verdict']}"
        assert unnamed_cause(o) is None, f"{label}: {unnamed_cause(o)}"
        drawn = drawn_for(o)  # the worker drew it for the body's parts and hands
        assert (o["kind"], o["description"]) == (drawn.kind, drawn.description), label
        if o["kind"] in LACKING_KINDS and not drawn.expect.failing:  # not run, by design
            assert o["status"] == "not-run" and not o["passed"], f"{label}: {o['verdict']}"
        elif o["kind"] in LACKING_KINDS:
            assert o["status"] == "failed" and o["passed"], f"{label}: {o['verdict']}"
        elif not o["feasible"]:
            # (one past its processor budget is 'killed', refused above)
            assert o["status"] == "failed", f"{label} must end in task-failed: {o['verdict']}"
            assert o["passed"], f"{label} ({o['kind']}) must fail cleanly: {o['verdict']}"
        else:
            assert o["status"] in ("complete", "failed", "setup-failed")
    figures = summarize(suite_outcomes.values())["trials"]
    assert set(figures) == set(ROBOTS) and all(set(v) == set(TASKS) for v in figures.values())


@pytest.mark.slow
def test_infeasible_trials_fail_with_the_kind_of_failure_they_expect(trial_outcomes):
    outcomes = [trial_outcomes[k.label] for k in INFEASIBLE_SAMPLE]
    for o in outcomes:
        failing, kinds, _ = EXPECTED_FAILURES[(o["task"], o["kind"])]
        assert o["passed"], f"{o['label']} ({o['kind']}): {o['verdict']}"
        assert o["failed_state"].endswith(failing) and o["failed_kind"] in kinds
        assert unnamed_cause(o) is None, f"{o['label']}: {unnamed_cause(o)}"
    covered = {(o["robot"], o["task"], o["kind"]) for o in outcomes}
    assert covered == {(robot, task, kind) for robot in ("talos", "g1")
                       for task, kind in EXPECTED_FAILURES}


@pytest.mark.slow
@pytest.mark.parametrize("mended, family", [(MENDED, families.UPRIGHT),
                                            (MENDED_TOOLS, families.TOOL)])
def test_trials_that_failed_for_a_mended_cause_pass(trial_outcomes, mended, family):
    for key, cause in mended.items():
        o = trial_outcomes[f"{key.robot}/{key.task}/{key.seed}/feasible"]
        assert o["extra"]["family"] == family, "the trial that failed, drawn again"
        assert o["passed"], f"{o['label']} (once: {cause}): {o['verdict']}"
        assert unnamed_cause(o) is None, f"{o['label']}: {unnamed_cause(o)}"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.slow
def test_ray_gives_the_same_outcomes_as_local_workers(suite_outcomes, monkeypatch):
    missing = ""
    try:
        import ray
    except ImportError:
        missing = "Ray is an optional extra: pip install 'taskmatrix[ray]' (make test does)"
    ray_bin = shutil.which("ray", path=str(Path(sys.executable).parent)) or shutil.which("ray")
    if not missing and ray_bin is None:
        missing = "the ray command is not installed"
    if missing:
        if os.environ.get("CI"):  # CI installs the extra: there, a missing Ray fails
            pytest.fail(missing)
        pytest.skip(missing)
    assert ray_bin is not None
    # Ray enables token authentication by default: the head and this driver (and the
    # workers the head starts) share a fresh token, for this cluster only
    monkeypatch.setenv("RAY_AUTH_TOKEN", secrets.token_hex(32))
    port = free_port()
    head_log = tempfile.TemporaryFile("w+")
    head = subprocess.Popen([ray_bin, "start", "--head", "--port", str(port), "--num-cpus", "2",
                             "--include-dashboard=false", "--disable-usage-stats", "--block",
                             "--object-store-memory", str(100 * 1024 * 1024)],
                            stdout=head_log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        deadline = time.monotonic() + HANG_S  # a bound for a hang: it starts in seconds
        last_error = "none tried"
        while not ray.is_initialized():
            if head.poll() is not None:
                head_log.seek(0)
                pytest.fail(f"`ray start --head --port {port}` exited with code "
                            f"{head.returncode} before accepting a connection: "
                            f"{head_log.read()[-2000:]}")
            if time.monotonic() > deadline:
                pytest.fail(f"waited {HANG_S:g} s for the local Ray head "
                            f"(`ray start --head --port {port}`, still running) to accept "
                            f"ray.init(address='127.0.0.1:{port}'); last error: {last_error}")
            try:
                ray.init(address=f"127.0.0.1:{port}", log_to_driver=False)
            except Exception as exc:  # noqa: BLE001 - not up yet
                last_error = f"{type(exc).__name__}: {exc}"
                time.sleep(1.0)
        # the pool uses the connection made here (and leaves it open)
        on_ray = run_trials(DISTRIBUTED, workers=2, ray_address=f"127.0.0.1:{port}")
    finally:
        if ray.is_initialized():
            ray.shutdown()
        with contextlib.suppress(ProcessLookupError):  # none left when the head failed
            os.killpg(head.pid, signal.SIGTERM)  # the head's session: only what it started
        try:
            head.wait(timeout=5)  # cleaning up, not judged: what does not stop is killed
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(head.pid, signal.SIGKILL)
            head.wait()
        head_log.close()
    assert [o["label"] for o in on_ray] == [k.label for k in DISTRIBUTED]
    for o in on_ray:
        local = suite_outcomes[o["label"]]
        same = ("status", "passed", "verdict", "failed_state", "failed_reason", "exec_s",
                "fingerprint")
        assert {k: o[k] for k in same} == {k: local[k] for k in same}, o["label"]


# -- the benchmark and its report -------------------------------------------------------------
def test_the_report_is_written_from_the_result_files(tmp_path):
    from bench import runner

    items = [outcome("g1", "grasp", True, True, "complete", plan=p, wall=p) for p in (10, 20)]
    items += [outcome("g1", "grasp", False, True, "failed", wall=5, kind=ENCLOSED)]
    s = summarize(items)
    trials = {"trials": s["trials"], "overall": s["overall"], "failures": s["failures"],
              "outcomes": items, "config": {"trials": 3, "quick": True}}
    demos = {"demos": {"g1": {"pick_up": {"available": True, "robot_s": 5.0, "human_s": 2.0,
                                          "tmu": 55.6, "ratio": 2.5, "elements": 3,
                                          "codes": "R20B G1A M7B"},
                              "put_down": {"available": False, "reason": "the run failed"}}}}
    runner.write("trials", trials, tmp_path)
    runner.write("mtm_demos", demos, tmp_path)
    report = runner.write_report(tmp_path, tmp_path / "REPORT.md", tmp_path / "plots")
    text = report.read_text()
    assert "| g1 | grasp | 2/2 | 100.0 % | ball 2/2 |" in text
    assert "| g1 | pick_up | 5.00 | 2.00 | 2.5 | `R20B G1A M7B` |" in text
    assert "not available: the run failed" in text
    assert (tmp_path / "plots" / "trials_success.png").stat().st_size > 1000
    assert "![Success per robot and task](plots/trials_success.png)" in text


def test_an_unknown_benchmark_is_bad_input():
    from bench import runner

    from taskmatrix.errors import InputError

    for name in ("juggling", "common", "../etc"):
        with pytest.raises(InputError, match="unknown benchmark"):
            runner.run([name], report=None)


@pytest.mark.parametrize("value", ["x,1", "3", "-1,2", "0,0", "1,2,3"])
def test_bad_trial_counts_on_the_command_line_exit_2_naming_the_option(value, capsys):
    from taskmatrix.cli import main

    assert main(["bench", "trials", f"--trials={value}"]) == 2
    err = capsys.readouterr().err
    assert "--trials" in err and value in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("args", [["trials", "--robot", "asimo"],
                                  ["trials", "--robot", "panda,asimo"],
                                  ["trials", "--task", "juggle"],
                                  ["ik", "--task", "reach"],
                                  ["planning", "--robot", "panda"]])
def test_an_unknown_robot_or_task_to_filter_by_exits_2_naming_the_option(args, capsys):
    from taskmatrix.cli import main

    assert main(["bench", *args]) == 2
    err = capsys.readouterr().err
    option = args[1]
    assert option in err and len(err.strip().splitlines()) == 1, err
    assert args[2].split(",")[-1] in err or "takes none" in err


def test_a_run_of_part_of_the_trials_writes_its_own_file(tmp_path, monkeypatch, capsys):
    """``bench trials --robot panda --task grasp``: its figures go to
    ``filtered/trials-panda-grasp.json``; the whole run's file (here a stand-in) and the
    report written from it are left as they were."""
    from taskmatrix.cli import main

    monkeypatch.setenv("TASKMATRIX_BENCH_RESULTS", str(tmp_path))
    whole = tmp_path / "trials.json"
    whole.write_text('{"trials": {}, "config": {"trials": 0}}\n')
    assert main(["bench", "trials", "--robot", "panda", "--task", "grasp", "--trials", "0,1",
                 "--workers", "1", "--json"]) == 0
    part = json.loads((tmp_path / "filtered" / "trials-panda-grasp.json").read_text())
    assert whole.read_text() == '{"trials": {}, "config": {"trials": 0}}\n'
    assert part["config"]["filter"] == "panda-grasp" and part["config"]["trials"] == 1
    assert part["provenance"]["options"]["robots"] == ["panda"]
    (o,) = part["outcomes"]
    assert o["label"] == "panda/grasp/0/infeasible" and o["passed"], o["verdict"]
    assert o["extra"]["standing"] is True, "drawn for the Panda's body: it cannot walk"
    assert json.loads(capsys.readouterr().out)["config"]["filter"] == "panda-grasp"


# -- families of object -----------------------------------------------------------------------
def test_families_cycle_with_the_seed():
    """A feasible trial's family is the seed's turn through the families drawn for the task:
    every family in as many seeds as there are; under a shelf only for reach and grasp."""
    for task in TASKS:
        drawn = families.drawable(None, task)
        assert (families.UNDER_SHELF in drawn) == (task in ("reach", "grasp"))
        assert len(drawn) == len(families.FAMILIES) - (task not in ("reach", "grasp"))
        for robot in ROBOTS:
            if parts_of(robot).lacking(task):
                continue  # a trial the robot lacks a part for is upright: see below
            seen = [generate(TrialKey(robot, task, s, True), parts_of(robot)).tags["family"]
                    for s in range(100, 100 + len(drawn))]
            assert sorted(seen) == sorted(drawn), (robot, task)
            assert seen == [family_of(TrialKey(robot, task, s, True)) for s in
                            range(100, 100 + len(drawn))]
        for s in range(5):  # an infeasible trial's object is a ball, upright
            trial = generate(TrialKey("talos", task, s, False))
            assert trial.tags["family"] == families.UPRIGHT and trial.tags["shape"] == "ball"


def test_upright_trials_are_drawn_as_they_always_were():
    """The upright family uses the draw the trials always had: a seed whose turn is the
    upright family draws the scene it drew before there were families (a digest of seed 0's
    and seed 42's scenes for TALOS's reach, as drawn at main's 51e8ed6)."""
    import hashlib

    for seed, digest in ((0, "462ab4b1e6b265bf"), (42, "ebe04f1b3bbea40e")):
        trial = generate(TrialKey("talos", "reach", seed, True))
        assert trial.tags["family"] == families.UPRIGHT
        text = json.dumps(trial.scene, sort_keys=True)
        assert hashlib.sha256(text.encode()).hexdigest()[:16] == digest, seed


def test_every_family_is_drawn_as_it_says_and_passes_the_scene_check(tmp_path):
    """Every family, on every bundled robot and task: the scene passes the scene check
    (nothing overlaps, nothing floats, all inside the bounds), the object rests on the top of
    its table, 4 cm to 14 cm in from its edge, its kind of its family, and what the family
    adds is there: a board 1 cm to 3 cm from the object, a shelf's board 5 cm to 8 cm over
    it, a table of another height and depth."""
    from taskmatrix.skills.pinocchio.scene_check import layout_problems
    from taskmatrix.trials.generator import (
        PANEL_CLEARANCE,
        SHELF_CLEARANCE,
        TABLE_DEPTHS,
        TABLE_HEIGHTS,
        WALL_GAP,
    )
    from taskmatrix.world.scene import load_scene

    path = tmp_path / "trial.yaml"
    seen = set()
    for key in keys(ROBOTS, TASKS, len(families.FAMILIES), 0, first_seed=700):
        trial = generate(key, parts_of(key.robot))
        family = trial.tags["family"]
        seen.add(family)
        path.write_text(yaml.safe_dump(trial.scene, sort_keys=False))
        assert [e.message for e in layout_problems(load_scene(path))] == [], key.label
        table = by_name(trial, "table")
        t_lo, t_hi = box_of(table)
        lo, hi = box_of(by_name(trial, "target"))
        assert abs(lo[2] - t_hi[2]) < 1e-3, (key.label, "resting on the top")
        assert 0.035 <= lo[0] - t_lo[0] <= 0.15 + 1e-3, key.label
        assert trial.tags["shape"] in families.KINDS[family]
        depth, height = t_hi[0] - t_lo[0], t_hi[2]
        if family == families.TABLES:
            assert TABLE_DEPTHS[0] - 1e-3 <= depth <= TABLE_DEPTHS[1] + 1e-3
            assert TABLE_HEIGHTS[0] - 1e-3 <= height <= TABLE_HEIGHTS[1] + 1e-3
        else:
            assert 0.7 - 1e-3 <= depth <= 0.9 + 1e-3 and 0.73 - 1e-3 <= height <= 0.77 + 1e-3
        if family == families.BY_WALL:
            board = by_name(trial, "panel")  # a box, not turned
            p_lo = np.array(board["pose"]["xyz"]) - np.array(board["shape"]["box"]) / 2
            p_hi = np.array(board["pose"]["xyz"]) + np.array(board["shape"]["box"]) / 2
            gap = max(p_lo[0] - hi[0], p_lo[1] - hi[1], lo[1] - p_hi[1])
            assert WALL_GAP[0] - 1e-3 <= gap <= WALL_GAP[1] + 1e-3, key.label
            target = trial.program.args.get("target")
            if key.task == "position" and isinstance(target, dict):  # moved clear of it
                at = np.array(target["xyz"]) - np.array(by_name(trial, "target")["pose"]["xyz"])
                t_lo, t_hi = lo + at, hi + at
                assert np.any(t_hi <= p_lo - PANEL_CLEARANCE + 1e-6) or np.any(
                    t_lo >= p_hi + PANEL_CLEARANCE - 1e-6), key.label
        if family == families.UNDER_SHELF:
            s_lo, s_hi = box_of(by_name(trial, "shelf"))
            board = s_hi[2] - 0.02
            assert SHELF_CLEARANCE[0] - 1e-3 <= board - hi[2] <= SHELF_CLEARANCE[1] + 1e-3
            assert s_lo[0] <= lo[0] and hi[0] <= s_hi[0], "the board is over it all"
        if family == families.TOOL:
            target = by_name(trial, "target")
            assert target["graspable_parts"] == ["handle"]
    assert seen == set(families.FAMILIES)


def test_a_kind_no_hand_takes_is_not_drawn():
    """A body whose hands were measured not to take a phone or a book draws no flat
    family; one that takes phones and not books draws phones only; the trials say which
    kinds were not drawn, and the summary lists them per family."""
    every = frozenset(k for kinds in families.KINDS.values() for k in kinds)
    no_flat = Parts(takes=every - {"phone", "book"})
    no_book = Parts(takes=every - {"book"})
    assert families.FLAT not in families.drawable(no_flat.takes, "reach")
    outcomes = []
    for key in keys(["g1"], TASKS, 14, 0):
        trial = generate(key, no_flat)
        assert trial.tags["family"] != families.FLAT
        assert trial.tags["not_taken"] == ["book", "phone"]
        phones = generate(key, no_book)
        if phones.tags["family"] == families.FLAT:
            assert phones.tags["shape"] == "phone"
            outcomes.append(outcome("g1", key.task, True, True, "complete",
                                    extra={"family": "flat", "shape": "phone",
                                           "not_taken": ["book"]}))
    assert outcomes
    assert summarize(outcomes)["families"]["flat"]["not_drawn_for"] == {"g1": ["book"]}


class _Hand:
    """A grasp skill's placements, as :func:`families.measure` asks for them: none for a box
    lying flat (a hand whose fingers meet the table first) nor for a thick handle."""

    robot = SimpleNamespace(hands={"left": None, "right": None})

    def rest_placements(self, side, shape, rest):
        from taskmatrix.world.shapes import Box

        if isinstance(shape, Box):
            return []
        return ["placement"] if side == "left" and shape.radius < 0.016 else []

    def placements(self, side, shape):
        return ["placement"]


def test_what_a_hand_takes_is_measured_at_both_ends_of_the_sizes():
    taken = families.measure(_Hand())
    assert "phone" not in taken and "book" not in taken
    assert "hammer" not in taken and "screwdriver" not in taken, "its largest handle"
    assert {"bottle", "ball", "cup", "carton"} <= taken
    assert families.measure(SimpleNamespace()) >= taken, "a skill that cannot say: all"


def test_beyond_reach_is_beyond_every_bundled_robot_by_construction():
    """The object of a beyond_reach trial (its nearest point) is farther from the counter's
    front than any part of any bundled robot reaches from its base's origin across the floor:
    the joints' distances along each chain added up (the root's children by their horizontal
    offset), and each collision geometry's farthest corner from its joint. The counter
    runs wall to wall, so the base's origin stays behind its front; a fixed base stays where
    it is stood (Baxter's arms reach 1.69 m by this bound, from 0.34 m behind the front)."""
    import pinocchio as pin

    from taskmatrix.robot.model import load_robot

    ball = 0.036  # the largest ball's radius
    for name in ROBOTS:
        robot = load_robot(name)
        model = robot.model
        length = np.zeros(model.njoints)
        for j in range(2, model.njoints):
            offset = np.asarray(model.jointPlacements[j].translation)
            parent = model.parents[j]
            length[j] = length[parent] + float(np.linalg.norm(offset if parent > 1
                                                               else offset[:2]))
        farthest = 0.0
        for g in robot.collision_model.geometryObjects:
            g.geometry.computeLocalAABB()
            box = g.geometry.aabb_local
            corners = np.array([[x, y, z] for x in (box.min_[0], box.max_[0])
                                for y in (box.min_[1], box.max_[1])
                                for z in (box.min_[2], box.max_[2])])
            placed = corners @ np.asarray(g.placement.rotation).T + np.asarray(
                g.placement.translation)
            farthest = max(farthest, length[g.parentJoint]
                           + float(np.max(np.linalg.norm(placed, axis=1))))
        assert isinstance(model.joints[1], pin.JointModelComposite) or model.njoints > 1
        # a robot that cannot walk stands where the generator stands it: behind the front
        # by the table's least distance less the most its spot is drawn forward
        behind = 0.0 if parts_of(name).walks else (TABLE_EDGE - 0.03) - (
            BASE_X.get(name, 0.0) + 0.03)
        assert farthest < BEYOND[0] - ball + behind, (name, farthest, behind)


@pytest.mark.slow
def test_talos_hands_are_measured_to_take_phones_and_tools_not_books():
    """The measurement on a real hand: TALOS's gripper takes a phone lying flat and a handle
    lying on a surface at both ends of their sizes; a book's largest, 17 cm wide, is wider
    than the gripper opens, and the grasp skill says so."""
    from taskmatrix.robot.model import load_robot
    from taskmatrix.skills.pinocchio import make_skills

    grasping = make_skills(load_robot("talos")).grasping
    taken = families.measure(grasping)
    assert {"phone", "hammer", "screwdriver", "bottle"} <= taken and "book" not in taken
    shape, down = families.probes("book")[1]
    assert grasping.rest_note("left", shape, down).startswith(
        "too wide for the hand's opening: 17.0 cm across as it lies")


def test_the_bench_table_states_the_first_seed_and_the_figures_per_family():
    from bench.trials import format_table

    items = [outcome("g1", "reach", True, True, "complete",
                     extra={"family": "tool", "shape": "hammer", "not_taken": ["phone"]}),
             outcome("g1", "reach", True, False, "failed",
                     extra={"family": "flat", "shape": "book", "not_taken": ["phone"]})]
    s = summarize(items)
    text = format_table({"trials": s["trials"], "families": s["families"],
                         "config": {"first_seed": 12000}})
    lines = text.splitlines()
    assert lines[0] == "first seed 12000"
    tool = next(line for line in lines if line.startswith("tool "))
    flat = next(line for line in lines if line.startswith("flat "))
    assert "100% (1/1)" in tool and "1/1" in tool
    assert "0% (0/1)" in flat and "g1: phone" in flat, "the kinds not drawn, per robot"


def test_hands_that_take_no_upright_kind_get_trials_of_what_they_take():
    """Baxter's grippers open 5.7 cm: no ball, cup or carton of the trials' sizes fits (its
    opening is measured, never its name). Its feasible trials draw the tools it takes, and
    its infeasible ones the first kind it takes, so that each would be feasible but for what
    makes it not; a body that takes every upright kind draws as the trials always drew."""
    from taskmatrix.trials.families import KINDS, UPRIGHT_SIZES, upright_width

    assert [upright_width(k) for k in UPRIGHT_SIZES] == pytest.approx([0.072, 0.084, 0.06])
    tools = Parts(walks=False, takes=frozenset({"hammer", "screwdriver"}))
    drawn = {generate(key, tools).tags["shape"] for key in keys(("baxter",), TASKS, 8, 0)}
    assert drawn == {"hammer", "screwdriver"}, drawn
    # an infeasible trial is built about a ball (a case, a block, a cabinet for it): with no
    # upright kind to take, it is of a class of its own, not run
    for key in keys(("baxter",), TASKS, 0, 4):
        trial = generate(key, tools)
        assert trial.kind == LACKS_UPRIGHT and not trial.expect.failing, key
        assert run_trial(trial, None, None).status == "not-run"
    every = frozenset(k for kinds in KINDS.values() for k in kinds)
    for key in keys(("alex",), TASKS, 6, 6):
        assert generate(key, Parts(walks=False)).to_dict() == generate(
            key, Parts(walks=False, takes=every)).to_dict()
