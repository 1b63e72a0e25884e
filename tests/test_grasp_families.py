"""Grasp families by shape and pose: parts lying on a surface (a tool's handle, a bottle on its
side, a phone or a book lying flat), a cup under a shelf board, a carton by a wall, on every
bundled robot; the grasp skill's candidates, the ``pick_up`` behaviour judged by the world
(held, above where it was), ``put_down`` to a free place on the same top (resting there, let
go), and the reasons given, with the failure's kind ``no-grasp``, where a hand cannot take an
object.

The scenes are ``tests/scenes/garage.yaml`` (a workbench) and ``tests/scenes/office.yaml``
(a desk with a hutch), laid out as the bundled living room is (the near edge 0.35-0.47 m in
front of each robot).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from taskmatrix.failures import FailureKind
from taskmatrix.mdm import load_behaviour, single_program
from taskmatrix.robot.model import load_robot
from taskmatrix.runtime.api import World, run
from taskmatrix.skills.grasp_types import (
    NO_FREE_APPROACH,
    NOT_HELD,
    OUT_OF_REACH,
    GraspCandidate,
    HandPlacement,
    NoGraspError,
    why_no_grasp,
)
from taskmatrix.skills.pinocchio import make_skills
from taskmatrix.skills.pinocchio.world import initial_state
from taskmatrix.world.pose import Pose
from taskmatrix.world.scene import load_scene
from taskmatrix.world.shapes import Box, Cylinder

ROOT = Path(__file__).resolve().parents[1]
SCENES = Path(__file__).resolve().parent / "scenes"
PICK_UP = ROOT / "examples" / "programs" / "pick_up.yaml"
ROBOTS = ("talos", "romeo", "g1", "tiago")

LIFT = 0.15
"""Metres ``pick_up`` lifts by (its default)."""

TAKEN = "taken"
NO_HOLD = r"no position in the hand holds it with the surface there \(\d+ closings tried\)"


def too_wide(width_cm: float, opening_cm: float) -> str:
    """The reason of a part wider, as it lies, than the hand's opening: both widths."""
    return re.escape(f"too wide for the hand's opening: {width_cm:.1f} cm across as it lies, "
                     f"the opening {opening_cm:.1f} cm")


# (scene, object) -> robot -> TAKEN, or a pattern the reach's failure must match. The
# reasons are what these hands cannot do in the grasp skill's rigid closing: TALOS's gripper
# and Romeo's hand open 13.6 and 12.6 cm, less than the book is wide; Romeo's, G1's and
# TIAGo's fingers, closing on a flat phone or book lying on the desk, meet the desk or miss
# it at every position searched; TIAGo's Hey5 hand holds a 3 cm handle lying on the bench
# nowhere (its safety box stands 5.5 cm out in front of its palm, and the closing must clear
# the bench), and the one hold it has of the screwdriver's handle is blocked.
EXPECTED: dict[tuple[str, str], dict[str, str]] = {
    ("garage", "hammer"): {"talos": TAKEN, "romeo": TAKEN, "g1": TAKEN,
                           "tiago": r"resting on 'bench', part 'handle' of 'hammer' is, for "
                                    r"hand 'right', " + NO_HOLD},
    ("garage", "screwdriver"): {"talos": TAKEN, "romeo": TAKEN, "g1": TAKEN,
                                "tiago": NO_FREE_APPROACH + r" \(\d+ poses; "},
    ("garage", "bottle"): {"talos": TAKEN, "romeo": TAKEN, "g1": TAKEN, "tiago": TAKEN},
    ("office", "phone"): {"talos": TAKEN,
                          "romeo": r"resting on 'desk', 'phone' is, for hands 'left', "
                                   r"'right', " + NO_HOLD,
                          "g1": r"resting on 'desk', 'phone' is, for hands 'left', 'right', "
                                + NO_HOLD,
                          "tiago": r"resting on 'desk', 'phone' is, for hand 'right', "
                                   + NO_HOLD},
    ("office", "book"): {"talos": too_wide(14.0, 13.6), "romeo": too_wide(14.0, 12.6),
                         "g1": r"resting on 'desk', 'book' is, for hands 'left', 'right', "
                               + NO_HOLD,
                         "tiago": r"resting on 'desk', 'book' is, for hand 'right', " + NO_HOLD},
}


def _cases():
    for (scene, name), outcomes in EXPECTED.items():
        for robot in ROBOTS:
            yield pytest.param(scene, name, robot, outcomes[robot], id=f"{name}-{robot}")


# -- the hand, searched with a surface --------------------------------------------------------


@pytest.fixture(scope="module")
def skills():
    """The skill sets of the bundled robots, made once."""
    return {name: make_skills(load_robot(name)) for name in ROBOTS}


def test_palm_first_only_for_a_hand_whose_palm_faces_across_its_fingers(skills):
    """A bottle lying down: TALOS's gripper comes fingers first only; Romeo, G1 and TIAGo
    (palms facing across their fingers, G1's the other way) may come palm first."""
    expected = {"talos": set(), "romeo": {"+c"}, "g1": {"-c"}, "tiago": {"+c"}}
    for name, palm_first in expected.items():
        grasping = skills[name].grasping
        side = sorted(grasping.robot.hands)[0]
        found = grasping.rest_placements(side, Cylinder(0.035, 0.28), np.array([1.0, 0, 0]))
        assert found, name
        directions = {p.family.rsplit("|rest", 1)[1] for p in found}
        assert directions <= {"+a"} | palm_first, (name, directions)
        a, c, _, _ = grasping.hand_axes(side)
        for p in found:
            assert p.approach is not None
            expected_axis = {"+a": a, "+c": c, "-c": -c}[p.family.rsplit("|rest", 1)[1]]
            assert np.allclose(p.approach, expected_axis, atol=1e-9), (name, p.family)


def test_a_part_lying_on_a_surface_is_held_clear_of_it(skills):
    """TALOS's placements of a 3 cm handle lying down: along the wrap axis, and the hand (as
    shaped) wholly on the near side of the surface tangent to the handle's far side."""
    grasping = skills["talos"].grasping
    handle = Cylinder(0.015, 0.30)
    found = grasping.rest_placements("left", handle, np.array([1.0, 0.0, 0.0]))
    assert found
    _, _, e, _ = grasping.hand_axes("left")
    hand = grasping._hand_model("left")
    for p in found:
        R = np.asarray(p.T_grasp_part.rotation)
        assert abs(float(R[:, 2] @ e)) > 1 - 1e-9  # the handle along e
        d = np.asarray(p.approach)
        far_side = float(np.asarray(p.T_grasp_part.translation) @ d) + handle.radius
        points = grasping._preshape(hand, p.preshape)[2]
        assert float(np.max(points @ d)) <= far_side + 1e-9


def test_a_flat_box_wider_than_the_opening_says_both_widths(skills):
    """A 22 cm x 30 cm atlas lying flat: no hand of TALOS takes it, and the note says how wide
    it is as it lies and how far the hand opens."""
    grasping = skills["talos"].grasping
    atlas = Box([0.30, 0.22, 0.03])
    rest = np.array([0.0, 0.0, -1.0])
    assert grasping.rest_placements("left", atlas, rest) == []
    _, _, _, opening = grasping.hand_axes("left")
    assert grasping.rest_note("left", atlas, rest) == (
        f"too wide for the hand's opening: 22.0 cm across as it lies, the opening "
        f"{opening * 100:.1f} cm")


def test_g1_shapes_its_hand_before_it_takes_a_handle_off_a_bench(skills):
    """G1's open thumb stands out across its palm: its hold of a handle lying down is found
    with the hand a quarter closed."""
    grasping = skills["g1"].grasping
    found = grasping.rest_placements("left", Cylinder(0.015, 0.30), np.array([1.0, 0.0, 0.0]))
    assert found and all(p.preshape == pytest.approx(0.25) for p in found)


def test_reasons_are_grouped_by_cause():
    placement = HandPlacement("left", "box", Pose.identity(), "box:z/y", 1.0, 3.0, ())

    def tried(reason: str) -> GraspCandidate:
        return GraspCandidate("left", "phone", "part0", Pose.identity(), Pose.identity(),
                              np.array([0.0, 0.0, -1.0]), 0.1, placement, reason=reason)

    out = why_no_grasp([
        tried(f"{NO_FREE_APPROACH}: the open hand at the grasp pose touches 'desk' (link 'a')"),
        tried(f"{NO_FREE_APPROACH}: the open hand at the grasp pose touches 'desk' (link 'b')"),
        tried(f"{NO_FREE_APPROACH}: the robot there touches 'lamp' (arm ~ lamp)"),
        tried(f"{OUT_OF_REACH}: inverse kinematics: no attempt reached it"),
        tried(f"{NOT_HELD}: only link 'thumb' touches 'phone'"),
    ])
    assert out == ("no free approach (3 poses; the open hand at the grasp pose touches "
                   "'desk'), out of reach (1 pose; inverse kinematics: no attempt reached "
                   "it), not held there (1 pose; only link 'thumb' touches 'phone')")
    assert why_no_grasp([]) == "no hand pose to try"


# -- in the world: candidates, then pick_up --------------------------------------------------


def _standing_or_walking(grasping, state, name):
    """The reach's two tries: the candidates standing where the robot is, else walking."""
    found = grasping.candidates(state, name, include_invalid=True)
    if not any(c.valid for c in found):
        found = grasping.candidates(state, name, use_base=True, include_invalid=True)
    return [c for c in found if c.valid], found


def _pick_up(robot: str, scene: str, name: str) -> tuple[World, object, np.ndarray]:
    world = World.load(robot, str(SCENES / f"{scene}.yaml"))
    start = world.state.pose(name).translation.copy()
    result = run(single_program(load_behaviour(PICK_UP), {"object": name}), world,
                 max_time=120.0)
    return world, result, start


@pytest.mark.slow
@pytest.mark.parametrize("scene, name, robot, outcome", list(_cases()))
def test_objects_lying_down_are_taken_or_the_limit_is_named(skills, scene, name, robot,
                                                            outcome):
    state = initial_state(skills[robot].grasping.robot, load_scene(SCENES / f"{scene}.yaml"))
    if outcome == TAKEN:
        valid, tried = _standing_or_walking(skills[robot].grasping, state, name)
        assert valid, why_no_grasp(tried)
        world, result, start = _pick_up(robot, scene, name)
        failures = [f"{m.source}: {m.reason}" for m in result.messages
                    if m.kind == "task-failed"]
        assert result.ok, (result.status, result.reason, failures)
        holder = world.state.holder(name)
        assert holder is not None, "not held"
        assert world.state.attachments[holder].object == name
        risen = float(world.state.pose(name).translation[2] - start[2])
        assert risen > LIFT - 0.02, f"{name} rose {risen:.3f} m"
        return
    # the skill says why (a limit of the hand as the part lies), and so does the reach
    if not outcome.startswith(NO_FREE_APPROACH):
        with pytest.raises(NoGraspError, match=outcome):
            skills[robot].grasping.candidates(state, name)
    world, result, _ = _pick_up(robot, scene, name)
    assert not result.ok and world.state.holder(name) is None
    reach = [m for m in result.messages
             if m.kind == "task-failed" and m.source.endswith("/reach")]
    assert reach and reach[0].reason.startswith(f"no reachable, collision-free grasp of {name}: ")
    assert re.search(outcome, reach[0].reason), reach[0].reason
    assert reach[0].failure_kind is FailureKind.NO_GRASP, reach[0].failure_kind


@pytest.mark.slow
@pytest.mark.parametrize("robot", ROBOTS)
def test_a_mug_under_a_shelf_board_is_taken_from_the_side(skills, robot):
    """The hutch's board is 6 cm over the mug: no hand comes from above, every candidate
    comes in under the board, level, and the hand closed there holds the mug. TIAGo's hand,
    its safety box 18 cm tall, does not fit under the board: the reason names the desk."""
    grasping = skills[robot].grasping
    state = initial_state(grasping.robot, load_scene(SCENES / "office.yaml"))
    valid, tried = _standing_or_walking(grasping, state, "mug")
    if robot == "tiago":
        assert not valid
        assert why_no_grasp(tried).startswith(
            f"{NO_FREE_APPROACH} ({len(tried)} poses; the open hand at the grasp pose touches "
            f"'desk')")
        return
    assert valid
    for candidate in valid:
        assert abs(float(candidate.approach[2])) < 1e-6, candidate.approach
    there = state.copy()
    there.q[:] = valid[0].q
    assert grasping.close(there, valid[0].side, "mug").grasped


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["talos", "g1", "tiago"])
def test_a_carton_by_a_wall_is_taken_from_its_open_sides(skills, robot):
    """The carton stands 1 cm from the hutch's side board (at +y): every candidate comes from
    its open sides (none moving toward -y, from the board's side), and holds it. (Romeo's
    hand holds no 7 cm box at all.)"""
    grasping = skills[robot].grasping
    state = initial_state(grasping.robot, load_scene(SCENES / "office.yaml"))
    valid, _ = _standing_or_walking(grasping, state, "carton")
    assert valid
    for candidate in valid:
        assert float(candidate.approach[1]) > -0.5, candidate.approach
    there = state.copy()
    there.q[:] = valid[0].q
    assert grasping.close(there, valid[0].side, "carton").grasped


# -- put down elsewhere -----------------------------------------------------------------------


PUT_DOWN = ROOT / "examples" / "programs" / "put_down.yaml"
TAKE_OUT = Path(__file__).resolve().parent / "programs" / "take_out_and_put_down.yaml"
"""put_down without pick_up's 15 cm lift straight up, for a mug under a board 6 cm over it
(TALOS's and Romeo's lift finds no way up there: the board)."""
SPOTS = {"garage": ("bench", "spot"), "office": ("desk", "spot")}
"""Where each scene's things are put down: a free place on the same top (a task frame)."""
ON_THE_TOP = 0.012
"""Metres: an object whose bottom is this close to the top's height rests on it (as
test_behaviours has it)."""
AT_THE_SPOT = 0.022
"""Metres: the object's frame this close to the spot, on x and y (``position``'s tolerance
for a task frame, 2 cm, and its 2 mm)."""
LEVEL = 0.02 + 0.05 + 0.05
"""Radians: the object's vertical axis this close to where it pointed. ``position`` keeps the
object's orientation, free to turn about the vertical, to within its angle tolerance: 0.02
for the 3 cm it first lifts a resting object by, 0.05 for each move after (put_down's lift
and carry); the world does not settle what is put down, so that is the tilt it may end
with."""


def _put_down_cases():
    for (scene, name), outcomes in EXPECTED.items():
        for robot in ROBOTS:
            if outcomes[robot] == TAKEN:
                yield pytest.param(scene, name, robot, PUT_DOWN, id=f"{name}-{robot}")
    for robot in ("talos", "romeo", "g1"):  # TIAGo's hand does not fit under the board
        yield pytest.param("office", "mug", robot, TAKE_OUT, id=f"mug-{robot}")
    for robot in ("talos", "g1", "tiago"):  # Romeo's hand holds no 7 cm box
        yield pytest.param("office", "carton", robot, PUT_DOWN, id=f"carton-{robot}")


@pytest.mark.slow
@pytest.mark.parametrize("scene, name, robot, program", list(_put_down_cases()))
def test_what_is_taken_is_put_down_elsewhere(scene, name, robot, program):
    """The bundled ``put_down`` behaviour (pick up, carry while looking at it, let go; for the
    mug under the board, without the lift) takes each object a hand can take, and puts it
    down at a free place on the same top: it ends there, resting on the top, as level as it
    was to within what ``position`` allows, and no hand holds it."""
    world = World.load(robot, str(SCENES / f"{scene}.yaml"))
    table, frame = SPOTS[scene]
    start = world.state.pose(name)
    result = run(single_program(load_behaviour(program),
                                {"object": name, "target": f"{table}.{frame}"}),
                 world, max_time=200.0)
    failures = [f"{m.source}: {m.reason}" for m in result.messages if m.kind == "task-failed"]
    assert result.ok, (result.status, result.reason, failures)
    state = world.state
    assert state.holder(name) is None and not state.attachments
    spot = (state.pose(table) @ state.scene.object(table).frame(frame)).translation
    now = state.pose(name)
    off = float(np.linalg.norm(now.translation[:2] - spot[:2]))
    assert off <= AT_THE_SPOT, f"{name} is {off:.3f} m from the spot"
    moved = float(np.linalg.norm(now.translation[:2] - start.translation[:2]))
    assert moved > 0.2, f"{name} moved {moved:.3f} m"
    bottom = float(state.scene.object(name).aabb(now)[0][2])
    assert abs(bottom - float(spot[2])) < ON_THE_TOP, f"{name}'s bottom is at {bottom:.3f} m"
    tilt = float(np.arccos(np.clip(now.rotation[:, 2] @ start.rotation[:, 2], -1.0, 1.0)))
    assert tilt < LEVEL, f"{name} tilted {np.degrees(tilt):.1f} degrees"
