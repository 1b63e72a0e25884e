"""Grasping: the hand measured from its model, grasp candidates (reach, collision, ranking),
finger closing segment by segment (contacts on opposing sides, or the closed limits in the
air), opening trajectories, bad input, and the acceptance test over random reachable poses."""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from taskmatrix.errors import GraspError, RobotDescriptionError, SceneError
from taskmatrix.robot.model import Robot, load_robot
from taskmatrix.skills.pinocchio.collision import PinocchioCollision
from taskmatrix.skills.pinocchio.grasping import (
    CONTACT_TOLERANCE,
    LIFT_CHECK,
    PinocchioGrasping,
)
from taskmatrix.skills.pinocchio.kinematics import PinocchioKinematics
from taskmatrix.skills.pinocchio.world import initial_state
from taskmatrix.skills.types import PoseTarget
from taskmatrix.world.pose import Pose
from taskmatrix.world.scene import Scene, SceneObject, load_scene
from taskmatrix.world.shapes import Box, Capsule, Cylinder, Part, Sphere
from taskmatrix.world.state import Attachment, WorldState

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "examples" / "scenes"


@pytest.fixture(scope="module")
def talos() -> Robot:
    return load_robot("talos")


@pytest.fixture(scope="module")
def grasping(talos: Robot) -> PinocchioGrasping:
    return PinocchioGrasping(talos, PinocchioKinematics(talos), PinocchioCollision(talos))


@pytest.fixture(scope="module")
def living_room() -> Scene:
    return load_scene(SCENES / "living_room.yaml")


@pytest.fixture
def state(talos: Robot, living_room: Scene) -> WorldState:
    return initial_state(talos, living_room)


@pytest.fixture(scope="module")
def ball_candidates(talos: Robot, living_room: Scene, grasping: PinocchioGrasping):
    return grasping.candidates(initial_state(talos, living_room), "ball",
                               include_invalid=True)


# -- the hand, measured ---------------------------------------------------------------------


def test_hand_axes_are_a_right_handed_frame_with_the_profiles_approach(talos, grasping):
    for side, hand in talos.hands.items():
        a, c, e, opening = grasping.hand_axes(side)
        np.testing.assert_allclose(np.column_stack([a, c, e]).T @ np.column_stack([a, c, e]),
                                   np.eye(3), atol=1e-12)
        np.testing.assert_allclose(np.cross(a, c), e, atol=1e-12)
        np.testing.assert_allclose(a, hand.approach_axis, atol=1e-12)
        # TALOS's gripper: joints about the grasp frame's x, fingers closing across its y
        assert abs(e[0]) == pytest.approx(1.0)
        assert abs(c[1]) == pytest.approx(1.0)
        assert 0.09 < opening < 0.15  # fingertip centres 0.118 m apart, open


def test_fingertips_close_along_the_closing_axis(talos, grasping):
    """The closing axis, from the joint axes, is the direction the fingertips move in."""
    kin = grasping.kinematics
    hand = talos.hands["right"]
    a, c, e, _ = grasping.hand_axes("right")
    q_open = np.array(talos.q_rest)
    q_closed = np.array(q_open)
    q_closed[hand.fingers.q_indices] = hand.closed
    for tip in ("gripper_right_fingertip_1_link", "gripper_right_fingertip_3_link"):
        T_grasp_world = kin.hand_pose(q_open, "right").inverse()
        moved = (T_grasp_world @ kin.frame_pose(q_closed, tip)).translation \
            - (T_grasp_world @ kin.frame_pose(q_open, tip)).translation
        assert abs(moved @ c) > 0.05
        assert abs(moved @ e) < 1e-9


def test_placements_in_the_hand_hold_the_ball(grasping):
    placements = grasping.placements("right", Sphere(0.033))
    assert placements and placements[0].family == "centre"
    best = placements[0]
    assert best.opposition > grasping.opposition_angle
    assert len(best.contacts) >= 2
    h = grasping.placement_step
    ranks = [(p.robustness, -round(p.distance / h), len(p.contacts), p.opposition)
             for p in placements]
    assert ranks == sorted(ranks, reverse=True)
    for p in placements:  # the distance from the grasp frame's origin to the ball
        assert p.distance == pytest.approx(max(0.0, np.linalg.norm(
            p.T_grasp_part.translation) - 0.033))
    assert grasping.placements("right", Sphere(0.033)) is placements  # cached


def test_a_box_is_held_across_its_thinner_extent(grasping):
    box = Box([0.05, 0.07, 0.12])
    placements = grasping.placements("right", box)
    assert placements
    a, c, e, _ = grasping.hand_axes("right")
    for p in placements:
        assert p.family.startswith("box:")
        R = p.T_grasp_part.rotation  # box axes in the grasp frame
        across = box.size @ np.abs(R.T @ c)  # the box's extent along the closing axis
        wrap = box.size @ np.abs(R.T @ e)
        assert across <= wrap + 1e-9
        assert across < grasping.hand_axes("right")[3]


def test_a_cylinder_or_capsule_lies_along_the_wrap_axis(grasping):
    _, _, e, _ = grasping.hand_axes("right")
    for shape in (Cylinder(0.015, 0.3), Capsule(0.015, 0.3)):
        placements = grasping.placements("right", shape)
        assert placements and all(p.family == "across" for p in placements)
        for p in placements:
            assert abs(p.T_grasp_part.rotation[:, 2] @ e) == pytest.approx(1.0)


def test_a_short_cylinder_may_stand_along_the_approach_a_long_one_not(grasping):
    a, _, e, _ = grasping.hand_axes("right")
    cup = grasping.placements("right", Cylinder(0.038, 0.10))
    along = [p for p in cup if p.family.split("@")[0] == "along"]
    assert along, [p.family for p in cup]
    for p in along:  # the cup's axis along a, and it stands out past the fingertips
        assert abs(p.T_grasp_part.rotation[:, 2] @ a) == pytest.approx(1.0)
    assert max(p.T_grasp_part.translation @ a for p in along) > 0.03
    stick = grasping.placements("right", Cylinder(0.015, 0.3))
    assert stick and not [p for p in stick if p.family.startswith("along")]


def test_a_short_part_is_also_held_off_the_fingers_centre_along_e(grasping):
    _, _, e, _ = grasping.hand_axes("right")
    hand = grasping._hand_model("right")
    shifted = [p for p in grasping.placements("right", Box([0.05, 0.055, 0.09]))
               if "@e+" in p.family]
    assert shifted
    for p in shifted:
        wanted = float(p.family.split("@e+")[1].removesuffix("cm")) / 100
        assert p.T_grasp_part.translation @ e - hand.centre_e == pytest.approx(wanted,
                                                                                abs=1e-9)


def test_contacts_on_opposite_faces_of_a_box_held_by_its_end_oppose(grasping):
    """A box held by one end: the contacts' directions from its centre point the same way,
    their faces' normals oppose; a contact on an edge may push along either face's normal."""
    from taskmatrix.skills.grasp_types import FingerContact
    box = Part(Box([0.05, 0.05, 0.20]), Pose.identity(), "part0")

    def contact(link, xyz):
        return FingerContact(link=link, body="box", part="part0", point=np.array(xyz),
                             distance=0.0)

    opposite = [contact("a", [0.025, 0.0, 0.09]), contact("b", [-0.025, 0.0, 0.09])]
    assert math.degrees(grasping._opposition(opposite, box, Pose.identity())) == \
        pytest.approx(180.0)
    adjacent = [contact("a", [0.025, 0.0, 0.05]), contact("b", [0.0, 0.025, 0.05])]
    assert math.degrees(grasping._opposition(adjacent, box, Pose.identity())) == \
        pytest.approx(90.0)
    edge = [contact("a", [0.025, 0.0, 0.1]), contact("b", [0.0, 0.0, 0.1]),
            contact("c", [-0.025, 0.01, 0.03])]
    assert math.degrees(grasping._opposition(edge, box, Pose.identity())) == \
        pytest.approx(180.0)


@pytest.mark.slow
@pytest.mark.parametrize("name, seeds", [("talos", (7, 21, 28)), ("tiago", (0, 14, 21))])
def test_a_cup_and_a_carton_low_on_a_table_have_valid_candidates(name, seeds, tmp_path):
    """Before the hand stood out past a short part's end and took cups from above, neither
    TALOS's gripper nor TIAGo's Hey5 hand found a grasp of a cup or a carton on a table
    whose open hand cleared the table (trials 1, 16 and 19 of TALOS's reach, 1, 4 and 19 of
    TIAGo's among them; since trials draw families of object, those seeds draw other
    families, and these are seeds of the upright family, its cups and cartons drawn as they
    always were)."""
    import yaml

    from taskmatrix.skills.pinocchio import make_skills
    from taskmatrix.trials import TrialKey, generate

    robot = load_robot(name)
    skills = make_skills(robot)
    for seed in seeds:
        trial = generate(TrialKey(name, "reach", seed, feasible=True))
        path = tmp_path / f"scene_{seed}.yaml"
        path.write_text(yaml.safe_dump(trial.scene, sort_keys=False))
        state = initial_state(robot, load_scene(path))
        assert trial.tags["shape"] in ("cup", "carton") and trial.tags["family"] == "upright"
        found = skills.grasping.candidates(state, "target", use_base=True)
        assert found and all(c.valid for c in found), (seed, trial.description)
        closure = skills.grasping.close(_at(state, found[0]), found[0].side, "target")
        assert closure.grasped, (seed, closure.reason)


def _at(state, candidate):
    there = state.copy()
    there.q[:] = candidate.q
    return there


def test_a_safety_box_around_the_fingers_is_not_a_palm():
    tiago = load_robot("tiago")
    grasping = PinocchioGrasping(tiago, PinocchioKinematics(tiago), PinocchioCollision(tiago))
    # TIAGo's hand_safety_box encloses the Hey5 hand: taken as a palm, every object inside
    # the hand would penetrate it and no placement would be found
    assert grasping.placements("right", Sphere(0.033))


def test_a_parallel_linkage_fingertip_moves_with_its_finger(talos, grasping):
    """PR2's and TALOS's fingertip joints turn back against the finger joint before them
    (mimics of it in their URDFs), keeping the pads' orientation: each moves with that
    joint, by the same fraction of its range, not on its own. Closed alone, PR2's fingertips
    turned their pads outward, off the ball, and the hand held no ball 7 cm across though
    its fingertips open 12.6 cm apart: it holds an 8 cm ball now, pads parallel."""
    def follows(robot, g, side):
        joints = robot.hands[side].fingers.joints
        return {joints[k]: joints[j] for k, j in enumerate(g._hand_model(side).leader)
                if j != k}

    assert follows(talos, grasping, "right") == {
        "gripper_right_fingertip_1_joint": "gripper_right_inner_double_joint",
        "gripper_right_fingertip_2_joint": "gripper_right_inner_double_joint",
        "gripper_right_fingertip_3_joint": "gripper_right_inner_single_joint"}
    pr2 = load_robot("pr2")
    g = PinocchioGrasping(pr2, PinocchioKinematics(pr2), PinocchioCollision(pr2))
    assert follows(pr2, g, "left") == {"l_gripper_l_finger_tip_joint": "l_gripper_l_finger_joint",
                                       "l_gripper_r_finger_tip_joint": "l_gripper_r_finger_joint"}
    ball = Sphere(0.04)
    placements = g.placements("left", ball)
    assert placements and placements[0].family == "centre"
    # closed at the best placement: each fingertip where its finger is (open and closed
    # values are equal on PR2), both pads on the ball
    hand = pr2.hands["left"]
    living_room = load_scene(SCENES / "living_room.yaml")
    wide = dataclasses.replace(living_room.objects["ball"],
                               parts=(Part(ball, Pose.identity(), "part0"),))
    state = initial_state(pr2, dataclasses.replace(living_room,
                                                   objects={**living_room.objects, "ball": wide}))
    state.q[hand.fingers.q_indices] = hand.open
    state.object_poses["ball"] = (g.kinematics.hand_pose(state.q, "left")
                                  @ placements[0].T_grasp_part)
    closure = g.close(state, "left", "ball")
    assert closure.grasped, closure.reason
    q = dict(zip(closure.joints, closure.q_fingers, strict=True))
    assert q["l_gripper_l_finger_tip_joint"] == pytest.approx(q["l_gripper_l_finger_joint"])
    assert q["l_gripper_r_finger_tip_joint"] == pytest.approx(q["l_gripper_r_finger_joint"])
    assert 0.0 < q["l_gripper_l_finger_joint"] < hand.open[0]
    assert {"l_gripper_l_finger_tip_link", "l_gripper_r_finger_tip_link"} <= set(
        closure.links_in_contact)
    assert closure.stopped == ("contact",) * 4


def test_a_part_wider_than_the_hand_has_no_placement(grasping):
    assert grasping.placements("right", Sphere(0.2)) == []
    assert grasping.placements("right", Cylinder(0.2, 0.3)) == []


# -- candidates -----------------------------------------------------------------------------


def test_ball_on_the_table_has_reachable_ranked_candidates(talos, grasping, ball_candidates,
                                                           state):
    valid = [c for c in ball_candidates if c.valid]
    assert valid, [c.reason for c in ball_candidates]
    assert ball_candidates[: len(valid)] == valid  # valid ones first
    # those the hand can lift from first, each group by score
    assert all(c.liftable is not None for c in valid)
    ranks = [(c.liftable, c.score) for c in valid]
    assert ranks == sorted(ranks, reverse=True)
    kin = grasping.kinematics
    ball = state.pose("ball").translation
    for c in valid:
        assert c.reachable and c.q is not None and c.clearance >= 0.0
        assert np.linalg.norm(c.approach) == pytest.approx(1.0)
        # the IK configuration puts the grasp frame at the candidate's pose
        distance, angle = kin.hand_pose(c.q, c.side).distance_to(c.T_world_grasp)
        assert distance < 2e-3 and angle < 2e-2
        # fingers open; the part sits in the hand as its placement says
        np.testing.assert_allclose(c.q[talos.hands[c.side].fingers.q_indices],
                                   talos.hands[c.side].open)
        np.testing.assert_allclose((c.T_world_grasp @ c.placement.T_grasp_part).translation,
                                   ball, atol=1e-9)
        # the pre-grasp pose: backed off along the approach, same orientation
        np.testing.assert_allclose(c.T_world_pregrasp.translation,
                                   c.T_world_grasp.translation
                                   - c.pregrasp_distance * c.approach, atol=1e-12)
        np.testing.assert_allclose(c.T_world_pregrasp.rotation, c.T_world_grasp.rotation)
    invalid = [c for c in ball_candidates if not c.valid]
    assert all(c.reason for c in invalid)


def test_a_candidate_the_hand_cannot_lift_from_ranks_after_those_it_can(talos, grasping,
                                                                         ball_candidates, state):
    """The lift check is an inverse kinematics that can fail: TALOS lifts the ball 15 cm
    from its best candidates, not 1.5 m from any; with the check off, nothing is checked and
    the ranking is the score's."""
    valid = [c for c in ball_candidates if c.valid]
    assert valid[0].liftable
    kin = grasping.kinematics
    for c in valid:  # liftable means that the raised pose is reached from the candidate
        T = c.T_world_grasp
        up = Pose(T.rotation, T.translation + np.array([0.0, 0.0, grasping.lift_check]))
        res = kin.solve(c.side, PoseTarget(up, position_tolerance=0.005, angle_tolerance=0.05,
                                           free_axis=T.rotation.T @ np.array([0.0, 0.0, 1.0])),
                        c.q, max_restarts=grasping.ik_restarts)
        assert res.ok == c.liftable
    try:
        grasping.lift_check = 1.5
        far = [c for c in grasping.candidates(state, "ball") if c.valid]
        assert far and all(c.liftable is False for c in far)
        assert [c.score for c in far] == sorted((c.score for c in far), reverse=True)
        grasping.lift_check = 0.0
        unchecked = grasping.candidates(state, "ball")
        assert unchecked and all(c.liftable is None for c in unchecked)
    finally:
        grasping.lift_check = LIFT_CHECK


def test_candidates_are_limited_and_can_be_for_one_hand(talos, grasping, state):
    right = grasping.candidates(state, "ball", "right", limit=1)
    assert len(right) == 1 and right[0].side == "right" and right[0].valid


def test_the_open_hand_does_not_go_through_the_table(ball_candidates):
    """The ball lies 33 mm above the table: only near-vertical approaches clear it."""
    for c in ball_candidates:
        if c.valid:
            assert c.approach[2] < -0.9


# -- closing --------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def closed_on_ball(talos, living_room, grasping, ball_candidates):
    best = next(c for c in ball_candidates if c.valid)
    state = initial_state(talos, living_room)
    state.q = best.q
    grasping.kinematics.update(state)
    return best, state, grasping.close(state, best.side, "ball")


def test_closing_around_the_ball_holds_it_from_opposing_sides(talos, grasping,
                                                              closed_on_ball):
    best, state, closure = closed_on_ball
    assert closure.grasped, closure.reason
    assert closure.side == best.side and closure.object == "ball"
    on_ball = [d for d in closure.contact_details if d.body == "ball"]
    assert len({d.link for d in on_ball}) >= 2
    assert set(closure.links_in_contact) == {d.link for d in on_ball}
    centre = state.pose("ball").translation
    directions = [(d.point - centre) / np.linalg.norm(d.point - centre) for d in on_ball]
    widest = max(math.acos(np.clip(u @ v, -1, 1)) for u in directions for v in directions)
    assert widest == pytest.approx(closure.opposition)
    assert widest > math.radians(100)
    for d in on_ball:  # the contact points are on the ball's surface
        assert np.linalg.norm(d.point - centre) == pytest.approx(0.033, abs=1e-6)
        assert d.distance <= CONTACT_TOLERANCE


def test_each_finger_joint_stops_at_contact_or_at_its_closed_value(talos, closed_on_ball):
    best, _, closure = closed_on_ball
    hand = talos.hands[best.side]
    assert closure.joints == hand.fingers.joints
    assert len(closure.stopped) == hand.fingers.size
    for value, why, open_, closed in zip(closure.q_fingers, closure.stopped, hand.open,
                                         hand.closed, strict=True):
        low, high = sorted((open_, closed))
        assert low - 1e-12 <= value <= high + 1e-12
        if why == "limit":
            assert value == closed
        else:
            assert why == "contact" and value != closed
    assert "contact" in closure.stopped


def test_a_joint_that_stopped_would_touch_with_one_more_step(talos, grasping, closed_on_ball):
    """Stopped at contact: one more step toward closed makes that joint's links touch (a
    joint with the fingertips that follow it, which stop where it does)."""
    best, state, closure = closed_on_ball
    hand = talos.hands[best.side]
    model = grasping._hand_model(best.side)
    q = np.array(best.q)
    q[hand.fingers.q_indices] = closure.q_fingers
    for k, why in enumerate(closure.stopped):
        if model.leader[k] != k:
            assert why == closure.stopped[model.leader[k]]
            continue
        if why != "contact":
            continue
        pushed = np.array(q)
        i = hand.fingers.q_indices[k]
        step = np.sign(hand.closed[k] - pushed[i]) * grasping.step
        pushed[i] += step
        for f, ratio in model.followers[k]:
            pushed[hand.fingers.q_indices[f]] += ratio * step
        again = grasping.close(state, best.side, "ball", pushed)
        assert again.stopped[k] == "blocked"


@pytest.mark.parametrize("name", ["tiago", "g1", "romeo"])
def test_steps_taken_without_kinematics_change_no_closing(name, monkeypatch):
    """The closing takes a joint's steps without forward kinematics while a ball that holds
    what it moves clears every body (``SKIP_HELD_STEPS``): every closing of a ball placement
    search is the same to the bit as with each step checked, and fewer kinematics are run.
    Hands with joints below joints (TIAGo's five fingers, G1's, Romeo's)."""
    import taskmatrix.skills.pinocchio.grasping as grasping_module

    def closings(skip: bool) -> tuple[list[tuple], int]:
        monkeypatch.setattr(grasping_module, "SKIP_HELD_STEPS", skip)
        robot = load_robot(name, cache=False)  # its own placement caches (per robot)
        grasping = PinocchioGrasping(robot, PinocchioKinematics(robot),
                                     PinocchioCollision(robot))
        seen: list[tuple] = []
        closure, kinematics = PinocchioGrasping._closure, grasping_module.pin.forwardKinematics
        calls = [0]

        def recorded(self, *args, **kwargs):
            out = closure(self, *args, **kwargs)
            seen.append((out.q_fingers.tobytes(), out.stopped, out.contacts, out.opposition))
            return out

        def counted(*args):
            calls[0] += 1
            return kinematics(*args)

        monkeypatch.setattr(PinocchioGrasping, "_closure", recorded)
        monkeypatch.setattr(grasping_module.pin, "forwardKinematics", counted)
        try:
            for side in sorted(robot.hands):
                grasping.placements(side, Sphere(0.035))
        finally:
            monkeypatch.setattr(PinocchioGrasping, "_closure", closure)
            monkeypatch.setattr(grasping_module.pin, "forwardKinematics", kinematics)
        return seen, calls[0]

    checked, checked_calls = closings(False)
    skipped, skipped_calls = closings(True)
    assert len(checked) >= 20 and any(contacts for _, _, contacts, _ in checked)
    assert skipped == checked
    assert skipped_calls < 0.8 * checked_calls, (skipped_calls, checked_calls)


def test_closing_in_the_air_reaches_the_closed_values(talos, grasping, state):
    closure = grasping.close(state, "right", "ball")  # the ball is on the table, far away
    hand = talos.hands["right"]
    np.testing.assert_allclose(closure.q_fingers, hand.closed)
    assert closure.stopped == ("limit",) * hand.fingers.size
    assert not closure.grasped and "touches" in closure.reason
    assert closure.links_in_contact == ()


def test_a_touch_on_one_side_is_not_a_grasp(grasping, state):
    """The ball beside the gripper (along its wrap axis): one finger side alone reaches it
    (two of its links: the fingertips, moving with their inner links, turn away)."""
    a, c, e, _ = grasping.hand_axes("right")
    T = grasping.kinematics.hand_pose(state.q, "right")
    state.object_poses["ball"] = Pose(np.eye(3), T.translation + T.rotation @ (0.055 * e))
    closure = grasping.close(state, "right", "ball")
    assert len(closure.links_in_contact) >= 2
    assert not closure.grasped and "one side" in closure.reason
    assert closure.opposition < math.radians(30)


# -- opening --------------------------------------------------------------------------------


def test_open_trajectory_ends_at_the_open_values(talos, grasping, closed_on_ball):
    best, state, closure = closed_on_ball
    hand = talos.hands[best.side]
    holding = state.copy()
    holding.q = np.array(best.q)
    holding.q[hand.fingers.q_indices] = closure.q_fingers
    trajectory = grasping.open_trajectory(holding, best.side)
    assert trajectory.joints == hand.fingers.joints
    np.testing.assert_allclose(trajectory.positions[0], closure.q_fingers, atol=1e-9)
    np.testing.assert_allclose(trajectory.positions[-1], hand.open, atol=1e-9)
    assert trajectory.duration > 0.0
    assert np.all(np.diff(trajectory.times) > 0)
    np.testing.assert_allclose(trajectory.velocities[-1], 0.0, atol=1e-6)


def test_open_trajectory_of_an_open_hand_takes_no_time(grasping, state):
    trajectory = grasping.open_trajectory(state, "left")
    assert trajectory.duration == 0.0


# -- bad input ------------------------------------------------------------------------------


def test_the_table_is_not_graspable(grasping, state):
    with pytest.raises(GraspError, match="'table'"):
        grasping.candidates(state, "table")
    with pytest.raises(GraspError, match="'table'"):
        grasping.close(state, "right", "table")


def test_an_unknown_object_is_a_scene_error(grasping, state):
    with pytest.raises(SceneError, match="teapot"):
        grasping.candidates(state, "teapot")
    with pytest.raises(SceneError, match="teapot"):
        grasping.close(state, "right", "teapot")


def test_a_removed_object_is_a_scene_error(grasping, state):
    state.removed.add("ball")
    with pytest.raises(SceneError, match="removed"):
        grasping.candidates(state, "ball")


def test_an_unknown_hand_is_a_robot_description_error(grasping, state):
    with pytest.raises(RobotDescriptionError, match="middle"):
        grasping.candidates(state, "ball", "middle")
    with pytest.raises(RobotDescriptionError, match="middle"):
        grasping.close(state, "middle", "ball")
    with pytest.raises(RobotDescriptionError, match="middle"):
        grasping.open_trajectory(state, "middle")


def test_an_object_too_big_for_the_hands_is_a_grasp_error(talos, grasping, living_room):
    crate = SceneObject(name="crate", kind="object", parts=(Part(Box([0.4, 0.4, 0.4])),),
                        pose=Pose.from_xyz_rpy([0.3, 0.0, 1.0]), graspable=True,
                        graspable_parts=("part0",))
    scene = dataclasses.replace(living_room, objects={**living_room.objects, "crate": crate})
    with pytest.raises(GraspError, match="crate"):
        grasping.candidates(initial_state(talos, scene), "crate")


def test_an_object_held_already_is_a_grasp_error(grasping, state):
    state.attachments["left"] = Attachment("ball", "left", Pose.identity())
    with pytest.raises(GraspError, match="held"):
        grasping.candidates(state, "ball")


# -- acceptance -----------------------------------------------------------------------------


def _bench():
    if str(ROOT) not in sys.path:  # the benchmarks live beside the package, in bench/
        sys.path.insert(0, str(ROOT))
    import bench.grasping

    return bench.grasping


ACCEPTANCE: dict[str, dict] = {}


def _acceptance(name: str) -> dict:
    """The grasp benchmark's figures for ``name``, measured once a session (a robot that
    fails to load fails the test)."""
    if name not in ACCEPTANCE:
        ACCEPTANCE[name] = _bench().bench_robot(name, 50)
    return ACCEPTANCE[name]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["talos", "romeo", "g1"])
def test_grasp_acceptance_per_robot(name):
    """Tennis ball, cup, bottle, broom and vacuum handles, 50 random reachable poses each."""
    figures = _acceptance(name)
    rates = {k: v for k, v in figures.items() if k.endswith("success_rate")}
    print(f"\n{name}: " + ", ".join(f"{k} {v:.2f}" for k, v in rates.items())
          + f"; median {figures['median_ms']:.0f} ms per grasp")
    assert figures["success_rate"] >= 0.90, (rates, figures.get("failures"))


@pytest.mark.slow
def test_grasp_acceptance_overall():
    results = {n: _acceptance(n) for n in ("talos", "romeo", "g1")}
    grasps = sum(f["grasps"] for f in results.values())
    held = sum(f["success_rate"] * f["grasps"] for f in results.values())
    print(f"\noverall: {held / grasps:.3f} of {grasps} grasps over {', '.join(results)}")
    assert held / grasps >= 0.95
