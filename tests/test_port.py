"""Porting a robot: ``taskmatrix port`` drafts profiles that ``check`` passes, MoveIt SRDFs load.

The inputs are real: the bundled robots' URDFs and the public robots of example-robot-data
(Panda, Baxter, PR2, Alex) with their SRDFs as shipped.
"""

from __future__ import annotations

import json
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from conftest import EXAMPLES
from taskmatrix.cli import main
from taskmatrix.errors import RobotDescriptionError
from taskmatrix.robot.model import BUNDLED_DIR, Robot, load_robot
from taskmatrix.robot.profile import example_robot_data_share, load_profile
from taskmatrix.world.scene import load_scene

ROBOTS = example_robot_data_share() / "example-robot-data" / "robots"
PANDA_URDF = ROBOTS / "panda_description/urdf/panda.urdf"
PANDA_SRDF = ROBOTS / "panda_description/srdf/panda.srdf"
BAXTER_URDF = ROBOTS / "baxter_description/urdf/baxter.urdf"
BAXTER_SRDF = ROBOTS / "baxter_description/srdf/baxter_manipulation.srdf"
PR2_URDF = ROBOTS / "pr2_description/urdf/pr2.urdf"
PR2_SRDF = ROBOTS / "pr2_description/srdf/pr2.srdf"
ALEX_URDF = ROBOTS / "alex_description/urdf/alex_sake_hands.urdf"
ALEX_SRDF = ROBOTS / "alex_description/srdf/alex_sake_hands.srdf"
ALEX_PSYONIC_URDF = ROBOTS / "alex_description/urdf/alex_psyonic_hands.urdf"
ALEX_PSYONIC_SRDF = ROBOTS / "alex_description/srdf/alex_psyonic_hands.srdf"

# each bundled robot's URDF, and the SRDF a user has for it (TIAGo and G1 have none upstream:
# theirs are the bundled ones, made by srdf_gen; porting from the URDF alone is tested on G1)
BUNDLED_INPUTS = {
    "talos": ("talos_data/robots/talos_full_v2.urdf", ROBOTS / "talos_data/srdf/talos.srdf"),
    "romeo": ("romeo_description/urdf/romeo.urdf", ROBOTS / "romeo_description/srdf/romeo.srdf"),
    "tiago": ("tiago_description/robots/tiago.urdf", BUNDLED_DIR / "tiago" / "tiago.srdf"),
    "g1": ("g1_description/urdf/g1_29dof_with_hand_rev_1_0.urdf", BUNDLED_DIR / "g1" / "g1.srdf"),
}


def port(capsys: pytest.CaptureFixture[str], urdf: Path, out: Path, *args: str
         ) -> tuple[int, dict, str]:
    """Run ``taskmatrix port --json``; return the exit code, the JSON object and stderr."""
    code = main(["port", str(urdf), "-o", str(out), "--json", *args])
    captured = capsys.readouterr()
    return code, (json.loads(captured.out) if code == 0 else {}), captured.err


def check(capsys: pytest.CaptureFixture[str], path: Path) -> tuple[int, str]:
    """Run ``taskmatrix check``; return the exit code and stderr."""
    code = main(["check", str(path)])
    return code, capsys.readouterr().err


def read(path: Path) -> dict:
    return yaml.safe_load(path.read_text())


# -------------------------------------------------------------------------------------------
# port: the bundled robots, Panda, Baxter, PR2
# -------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", [
    "talos", "romeo", "tiago",
    pytest.param("g1", marks=pytest.mark.slow),  # 25 s: its meshes take 7 s a load
])
def test_port_of_a_bundled_robot_passes_check(capsys, tmp_path: Path, name: str):
    urdf, srdf = BUNDLED_INPUTS[name]
    out = tmp_path / f"{name}.yaml"
    code, result, _ = port(capsys, ROBOTS / urdf, out, "--srdf", str(srdf))
    assert code == 0
    assert result["check"]["ok"], result["check"]["error"]
    assert not result["srdf_written"]  # the given SRDF has disabled pairs
    code, err = check(capsys, out)
    assert code == 0, err
    draft, bundled = read(out), read(BUNDLED_DIR / name / "profile.yaml")
    # what port found as the bundled profile has it
    assert draft["base"]["type"] == bundled["base"]["type"]
    assert draft["hands"].keys() == bundled["hands"].keys()
    robot = Robot(load_profile(out))
    reference = load_robot(name)
    for side in bundled["hands"]:
        assert robot.hand(side).arm.joints == reference.hand(side).arm.joints
        fingers = draft["hands"][side]["fingers"]
        # every finger joint of the bundled profile is a finger of the draft, and opens at
        # the same end (the open values of the bundled profile are at a limit or zero)
        for joint, spec in bundled["hands"][side]["fingers"].items():
            assert joint in fingers
            if abs(spec["open"] - spec["closed"]) < 0.01:
                continue  # G1's thumb_0: "neither end is open", the bundled profile says
            assert (fingers[joint]["open"] - fingers[joint]["closed"]) * (
                spec["open"] - spec["closed"]) > 0, joint
    if "torso" in bundled:
        assert robot.groups[robot.profile.torso].joints == \
            reference.groups[reference.profile.torso].joints
    assert robot.head is not None and reference.head is not None
    assert robot.head.group.joints == reference.head.group.joints
    assert set(robot.locked_values) >= set(reference.locked_values) - {
        j for j in reference.locked_values if j.startswith("hand_")}  # TIAGo's hand: below


def test_port_finds_what_talos_has_by_hand(capsys, tmp_path: Path):
    urdf, srdf = BUNDLED_INPUTS["talos"]
    out = tmp_path / "talos.yaml"
    assert port(capsys, ROBOTS / urdf, out, "--srdf", str(srdf))[0] == 0
    draft, bundled = read(out), read(BUNDLED_DIR / "talos" / "profile.yaml")
    assert draft["base"] == {**bundled["base"], "front": "+x"}
    assert draft["head"] == bundled["head"]
    assert draft["torso"] == bundled["torso"]
    assert draft["rest"] == bundled["rest"]
    for side in ("left", "right"):
        d, b = draft["hands"][side], bundled["hands"][side]
        assert d["arm"] == b["arm"] and d["approach_axis"] == b["approach_axis"]
        assert d["grasp_frame"]["parent"] == b["grasp_frame"]["parent"]
        assert {j: v["open"] for j, v in d["fingers"].items()} == \
            {j: v["open"] for j, v in b["fingers"].items()}


def test_port_of_tiago_locks_wheels_and_hand_motors(capsys, tmp_path: Path):
    urdf, srdf = BUNDLED_INPUTS["tiago"]
    out = tmp_path / "tiago.yaml"
    code, result, _ = port(capsys, ROBOTS / urdf, out, "--srdf", str(srdf))
    assert code == 0 and result["check"]["ok"]
    draft = read(out)
    assert list(draft["hands"]) == ["right"]
    assert draft["hands"]["right"]["grasp_frame"] == "hand_grasping_frame"
    # the wheels (under the planar base) and the three motors that move nothing are locked
    assert set(draft["locked_joints"]) == {"wheel_left_joint", "wheel_right_joint",
                                           "hand_index_joint", "hand_mrl_joint",
                                           "hand_thumb_joint"}
    # the abduction joints would meet when opened outwards: they open at zero
    fingers = draft["hands"]["right"]["fingers"]
    assert fingers["hand_index_abd_joint"]["open"] == 0.0
    assert result["check"]["rest_collisions"] == []


@pytest.mark.slow  # 30 s: the collision pairs of 46 links, sampled
def test_port_of_g1_from_its_urdf_alone(capsys, tmp_path: Path):
    out = tmp_path / "g1.yaml"
    code, result, _ = port(capsys, ROBOTS / BUNDLED_INPUTS["g1"][0], out, "--samples", "1000")
    assert code == 0 and result["check"]["ok"], result["check"]["error"]
    assert result["srdf_written"] and (tmp_path / "g1.srdf").is_file()
    draft = read(out)
    assert draft["srdf"] == "g1.srdf"
    assert draft["base"]["locked"] == ["legs"] and draft["base"]["standing"] == "stand"
    assert "stand" not in draft["rest"]  # it sets only the locked legs
    assert draft["head"]["group"] == "torso"  # no neck: the waist aims the view
    assert check(capsys, out)[0] == 0


def test_port_of_panda_with_its_srdf(capsys, tmp_path: Path):
    out = tmp_path / "panda.yaml"
    code, result, err = port(capsys, PANDA_URDF, out, "--srdf", str(PANDA_SRDF))
    assert code == 0 and err == ""  # --json: one object on stdout, nothing on stderr
    assert result["check"] == {"ok": True, "error": None, "warnings": [],
                               "rest_collisions": []}
    draft = read(out)
    assert draft["base"] == {"type": "fixed", "front": "+x"}
    assert "head" not in draft and "torso" not in draft
    hand = draft["hands"]["right"]
    assert hand["arm"] == "arm"  # the SRDF's group
    assert hand["grasp_frame"] == "panda_hand_tcp"
    assert hand["approach_axis"] == [0, 0, 1]
    assert hand["fingers"] == {"panda_finger_joint1": {"open": 0.04, "closed": 0.0},
                               "panda_finger_joint2": {"open": 0.04, "closed": 0.0}}
    assert draft["rest"] == ["default", "hands_open"]
    assert check(capsys, out)[0] == 0


def test_port_of_panda_without_srdf_writes_one_with_disabled_pairs(capsys, tmp_path: Path):
    out = tmp_path / "panda.yaml"
    code, result, _ = port(capsys, PANDA_URDF, out, "--samples", "2000")
    assert code == 0 and result["check"]["ok"]
    srdf = tmp_path / "panda.srdf"
    assert result["srdf_written"] and result["srdf"] == str(srdf)
    text = srdf.read_text()
    assert text.count("<disable_collisions") > 20 and 'reason="Adjacent"' in text
    assert read(out)["srdf"] == "panda.srdf"
    guess = next(g for g in result["guesses"] if g["field"] == "srdf")
    assert "2000 random configurations" in guess["why"] and "--samples" in guess["check"]
    # the same seed gives the same file
    again = tmp_path / "again"
    again.mkdir()
    assert port(capsys, PANDA_URDF, again / "panda.yaml", "--samples", "2000")[0] == 0
    assert (again / "panda.srdf").read_text() == text


PANDA_READY = {"panda_joint2": -0.785, "panda_joint4": -2.356, "panda_joint6": 1.571,
               "panda_joint7": 0.785}
"""Franka's ready posture: what docs/porting.md has a user write as the rest posture when
porting from the URDF alone (the arm at zero is in self-collision)."""


@pytest.mark.parametrize("with_srdf", [True, False], ids=["with-srdf", "urdf-alone"])
def test_a_ported_panda_passes_check_and_picks_the_ball_up(capsys, tmp_path: Path,
                                                           with_srdf: bool):
    """The Panda as a newcomer ports it (docs/porting.md): ``port`` in a fresh directory,
    the edits the guide says (none with its MoveIt SRDF; from the URDF alone, a rest
    posture), ``check``, then ``taskmatrix demo pick_up`` on the draft, judged as
    tests/test_behaviours.py judges it: the ball held and lifted."""
    out = tmp_path / "panda.yaml"
    args = ("--srdf", str(PANDA_SRDF)) if with_srdf else ("--samples", "2000")
    code, result, _ = port(capsys, PANDA_URDF, out, *args)
    assert code == 0 and result["check"]["ok"], result["check"]["error"]
    collisions = result["check"]["rest_collisions"]
    if with_srdf:
        assert collisions == []
    else:  # the guide's table: the arm at zero hits itself; write a rest posture
        assert ["panda_link5", "panda_link7"] in collisions, collisions
        draft = read(out)
        draft["postures"] = {"ready": PANDA_READY}
        draft["rest"] = ["ready", "hands_open"]
        out.write_text(yaml.safe_dump(draft, sort_keys=False))
    code, err = check(capsys, out)
    assert code == 0, err
    code = main(["demo", "pick_up", "--robot", str(out), "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    payload = json.loads(captured.out)
    assert payload["status"] == "complete" and payload["world"]["held"] == {"right": "ball"}
    assert payload["placement"]["spot"] == [0.0, 0.0, 0.0], "the default spot, not moved"
    ball = load_scene(EXAMPLES / "scenes" / "living_room.yaml").objects["ball"]
    rise = payload["world"]["objects"]["ball"][2] - float(ball.pose.translation[2])
    assert rise > 0.12, f"the ball was lifted ({rise:.3f} m)"
    bundled = read(BUNDLED_DIR / "panda" / "profile.yaml")
    if with_srdf:  # the bundled profile is the draft, as drafted
        draft = read(out)
        assert {k: v for k, v in draft.items() if k not in ("name", "description")} == {
            k: v for k, v in bundled.items() if k not in ("name", "description")}


def test_port_of_baxter_warns_once_about_the_prefixed_srdf(capsys, tmp_path: Path):
    out = tmp_path / "baxter.yaml"
    code, result, _ = port(capsys, BAXTER_URDF, out, "--srdf", str(BAXTER_SRDF))
    assert code == 0 and result["check"]["ok"], result["check"]["error"]
    draft = read(out)
    # placed by its root: the pedestal, 0.92 m below it, on the floor
    assert draft["base"] == {"type": "fixed", "front": "+x", "height": pytest.approx(0.924)}
    assert draft["head"]["group"] == "head" and draft["groups"]["head"] == ["head_pan"]
    assert draft["head"]["view_frame"] == "head_camera_link"
    assert draft["groups"]["left_arm"] == ["left_s0", "left_s1", "left_e0", "left_e1",
                                           "left_w0", "left_w1", "left_w2"]
    assert draft["hands"]["left"]["grasp_frame"] == "left_gripper"
    assert draft["hands"]["left"]["fingers"]["l_gripper_l_finger_joint"]["open"] > 0
    code, err = check(capsys, out)
    assert code == 0
    lines = [line for line in err.splitlines() if "baxter/" in line]
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith(f"taskmatrix check: warning: {BAXTER_SRDF}:")
    for part in ("group 'whole_body'", "group state 'neutral'", "baxter/left_s0",
                 "baxter/r_gripper_r_finger_joint", "without the prefix 'baxter/'"):
        assert part in line


def bundled_edits(name: str) -> dict:
    """What docs/porting.md has a user change in ``port``'s draft of a bundled robot: the
    bundled profile's fields that are not the draft's (the rest posture and what it names,
    the mounting height, fingers drafted the wrong way round)."""
    bundled = read(BUNDLED_DIR / name / "profile.yaml")
    return {k: bundled[k] for k in ("base", "postures", "rest", "hands", "head")
            if k in bundled}


def ported(capsys, tmp_path: Path, name: str, urdf: Path, srdf: Path) -> tuple[dict, Path]:
    """``port``'s draft of a bundled robot in a fresh directory, and the profile a user makes
    of it with the guide's edits (:func:`bundled_edits`), which ``check`` passes."""
    out = tmp_path / f"{name}.yaml"
    code, result, _ = port(capsys, urdf, out, "--srdf", str(srdf))
    assert code == 0 and result["check"]["ok"], result["check"]["error"]
    draft = read(out)
    edited = {**draft, **bundled_edits(name)}
    out.write_text(yaml.safe_dump(edited, sort_keys=False))
    code, err = check(capsys, out)
    assert code == 0, err
    return draft, out


def picks_the_ball_up(capsys, profile: Path) -> None:
    """``taskmatrix demo pick_up`` on ``profile`` completes with the ball held, lifted."""
    code = main(["demo", "pick_up", "--robot", str(profile), "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    payload = json.loads(captured.out)
    assert payload["status"] == "complete" and "ball" in payload["world"]["held"].values()
    ball = load_scene(EXAMPLES / "scenes" / "living_room.yaml").objects["ball"]
    rise = payload["world"]["objects"]["ball"][2] - float(ball.pose.translation[2])
    assert rise > 0.12, f"the ball was lifted ({rise:.3f} m)"


@pytest.mark.slow
def test_a_ported_alex_with_psyonic_hands_picks_the_ball_up(capsys, tmp_path: Path):
    """Alex as a newcomer ports it: the draft's arms, hands, head, torso and base as the
    bundled profile has them, its ten finger joints a hand closing as they do; the edits
    docs/porting.md lists (a rest posture clear of the body, the mounting height of an upper
    body); then ``pick_up``, judged by the world."""
    draft, out = ported(capsys, tmp_path, "alex", ALEX_PSYONIC_URDF, ALEX_PSYONIC_SRDF)
    bundled = read(BUNDLED_DIR / "alex" / "profile.yaml")
    assert draft["base"]["type"] == "fixed" and draft["torso"] == bundled["torso"] == "spine"
    assert draft["head"]["group"] == "neck"
    for side in ("left", "right"):
        got, want = draft["hands"][side], bundled["hands"][side]
        assert got["arm"] == want["arm"] and got["grasp_frame"] == want["grasp_frame"]
        # every finger closes as the bundled profile has it, the ring and little fingers too
        # (alone, curling them moves them from the others more than it nears the wrist)
        assert got["fingers"] == want["fingers"]
    picks_the_ball_up(capsys, out)


@pytest.mark.slow
def test_a_ported_pr2_picks_the_ball_up(capsys, tmp_path: Path):
    """The PR2 as a newcomer ports it (its MoveIt SRDF), with the guide's one edit, a rest
    posture clear of the table (docs/porting.md's table); then ``pick_up``, judged by the
    world."""
    draft, out = ported(capsys, tmp_path, "pr2", PR2_URDF, PR2_SRDF)
    bundled = read(BUNDLED_DIR / "pr2" / "profile.yaml")
    assert draft["hands"] == bundled["hands"] and draft["base"] == bundled["base"]
    picks_the_ball_up(capsys, out)


def test_a_ported_baxter_says_its_grippers_are_too_narrow_for_the_ball(capsys,
                                                                       tmp_path: Path):
    """Baxter as a newcomer ports it (its MoveIt SRDF, prefixed names and all) with the
    guide's one edit, the untucked rest posture; ``pick_up`` then fails, as Baxter's
    bundled profile does, for want of a hand that opens wide enough, saying both widths."""
    draft, out = ported(capsys, tmp_path, "baxter", BAXTER_URDF, BAXTER_SRDF)
    bundled = read(BUNDLED_DIR / "baxter" / "profile.yaml")
    assert {k: v for k, v in draft.items() if k not in (
        "name", "description", "postures", "rest", "srdf", "urdf")} == {
        k: v for k, v in bundled.items() if k not in (
            "name", "description", "postures", "rest", "srdf", "urdf")}
    code = main(["demo", "pick_up", "--robot", str(out), "--json"])
    captured = capsys.readouterr()
    assert code == 1
    payload = json.loads(captured.out)
    assert payload["failed"]["kind"] == "no-grasp"
    assert "(6.6 cm across at its narrowest)" in payload["failed"]["reason"]


def test_pr2_draft_loads_with_its_continuous_joints_driven(capsys, tmp_path: Path):
    out = tmp_path / "pr2.yaml"
    code, result, _ = port(capsys, PR2_URDF, out, "--srdf", str(PR2_SRDF))
    assert code == 0
    assert result["check"]["ok"]  # the forearm and wrist rolls are continuous: driven
    draft = read(out)
    assert draft["base"]["type"] == "planar"  # the SRDF's virtual joint
    assert draft["hands"]["left"]["arm"] == "left_arm"
    assert draft["hands"]["left"]["grasp_frame"] == "l_gripper_tool_frame"
    assert "l_forearm_roll_joint" not in draft.get("locked_joints", {})
    code, _ = check(capsys, out)
    assert code == 0


def test_a_fingerless_hand_is_drafted_and_passes_check(capsys, tmp_path: Path):
    urdf = ROBOTS / "alex_description/urdf/alex_nub_hands.urdf"
    srdf = ROBOTS / "alex_description/srdf/alex_nub_hands.srdf"
    out = tmp_path / "alex.yaml"
    code, result, _ = port(capsys, urdf, out, "--srdf", str(srdf), "--samples", "300")
    assert code == 0 and result["check"]["ok"], result["check"]
    assert read(out)["hands"]["left"]["fingers"] == {}
    guess = next(g for g in result["guesses"] if g["field"] == "hands.left.fingers")
    assert "cannot grasp" in guess["why"]
    code, err = check(capsys, out)
    assert code == 0, err


def test_port_prints_one_line_per_guess_to_stderr(capsys, tmp_path: Path):
    out = tmp_path / "panda.yaml"
    code = main(["port", str(PANDA_URDF), "--srdf", str(PANDA_SRDF), "-o", str(out)])
    captured = capsys.readouterr()
    assert code == 0
    assert captured.out.strip() == f"wrote {out}; it loads (taskmatrix check {out})"
    lines = captured.err.strip().splitlines()
    assert all(line.startswith("taskmatrix port: guess: ") for line in lines)
    fields = [line.split(": ")[2] for line in lines]
    for expected in ("base.type", "hands.right.arm", "hands.right.fingers",
                     "hands.right.grasp_frame", "hands.right.approach_axis", "rest"):
        assert expected in fields
    assert any("; check: " in line for line in lines)
    # the profile carries the same notes as comments
    assert "# hands.right.grasp_frame: a frame of the URDF" in out.read_text()


# -------------------------------------------------------------------------------------------
# MoveIt SRDFs as shipped
# -------------------------------------------------------------------------------------------


def _pr2_profile(tmp_path: Path, capsys, srdf: Path = PR2_SRDF) -> Path:
    """PR2's draft, its continuous joints locked and no base type written."""
    out = tmp_path / "pr2.yaml"
    assert port(capsys, PR2_URDF, out, "--srdf", str(srdf))[0] == 0
    text = out.read_text().replace("  type: planar\n", "  xy_limit: 10.0\n")
    assert "\nlocked_joints:\n" in text  # the gripper joints that move nothing
    text = text.replace("\nlocked_joints:\n", "\nlocked_joints:\n" + "".join(
        f"  {s}_{j}_roll_joint: 0.0\n" for s in "lr" for j in ("forearm", "wrist")))
    out.write_text(text)
    return out


def test_a_planar_virtual_joint_is_the_base_and_groups_naming_it_load(capsys, tmp_path: Path):
    robot = Robot(load_profile(_pr2_profile(tmp_path, capsys)))
    assert not robot.profile.base.type_given
    assert robot.profile.base.type == "planar"  # from <virtual_joint type="planar">
    assert robot.coordinate_names[:3] == ["base_x", "base_y", "base_yaw"]
    # the SRDF's "base" group is <joint name="world_joint"/>; whole_body contains it
    assert "torso_lift_joint" in robot.groups["whole_body"].joints
    assert robot.groups["left_arm"].size == 5  # its two continuous joints are locked
    assert not any("world_joint" in w for w in robot.warnings), robot.warnings


def _with_virtual_joint(tmp_path: Path, source: Path, element: str, group: str = "") -> Path:
    text = source.read_text()
    text = text.replace("</robot>", f"  {element}\n{group}</robot>")
    out = tmp_path / source.name
    out.write_text(text)
    return out


def test_a_floating_virtual_joint_is_read_as_a_planar_base_and_said_so(tmp_path: Path):
    srdf = _with_virtual_joint(
        tmp_path, ROBOTS / "talos_data/srdf/talos.srdf",
        '<virtual_joint name="root_joint" type="floating" parent_frame="world" '
        'child_link="base_link"/>', '  <group name="root"><joint name="root_joint"/></group>\n')
    text = (BUNDLED_DIR / "talos" / "profile.yaml").read_text()
    text = text.replace("  type: planar\n", "").replace(
        "srdf: package://example-robot-data/robots/talos_data/srdf/talos.srdf", f"srdf: {srdf}")
    profile = tmp_path / "talos.yaml"
    profile.write_text(text)
    robot = Robot(load_profile(profile))
    assert robot.profile.base.type == "planar"
    assert "root" not in robot.groups  # the base alone: no driven joint of its own
    floating = [w for w in robot.warnings if "root_joint" in w]
    assert len(floating) == 1
    assert f"{srdf}: virtual joint 'root_joint' (floating): read as a planar base" in floating[0]


def test_a_fixed_virtual_joint_is_a_fixed_base(capsys, tmp_path: Path):
    srdf = _with_virtual_joint(tmp_path, PANDA_SRDF, '<virtual_joint name="world_joint" '
                               'type="fixed" parent_frame="world" child_link="panda_link0"/>')
    out = tmp_path / "panda.yaml"
    assert port(capsys, PANDA_URDF, out, "--srdf", str(srdf))[0] == 0
    assert read(out)["base"] == {"type": "fixed", "front": "+x"}
    text = re.sub(r"base:\n  type: fixed\n  front: .*\n", "", out.read_text())
    out.write_text(text)
    robot = Robot(load_profile(out))
    assert robot.profile.base.type == "fixed" and robot.dof == 9


def test_an_srdf_group_the_profile_uses_must_name_urdf_joints(capsys, tmp_path: Path):
    # Baxter's joints with the SRDF's prefix, in the group the left arm uses
    joints = "".join(f'<joint name="baxter/left_{j}"/>' for j in
                     ("s0", "s1", "e0", "e1", "w0", "w1", "w2"))
    srdf = _with_virtual_joint(tmp_path, BAXTER_SRDF, f'<group name="left_arm">{joints}</group>')
    out = tmp_path / "baxter.yaml"
    assert port(capsys, BAXTER_URDF, out, "--srdf", str(srdf))[0] == 0
    text = out.read_text()
    # the SRDF's group cannot be used, so port wrote the arm under another name: use the SRDF's
    assert "arm: left_arm_chain" in text
    out.write_text(text.replace("arm: left_arm_chain", "arm: left_arm"))
    code, err = check(capsys, out)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"taskmatrix check: {srdf}: group[left_arm]: group 'left_arm' "
                               "names baxter/left_s0, ")
    assert "the profile's hands.left.arm uses it; the URDF names them without the prefix " \
        "'baxter/': remove it from the SRDF" in lines[0]


def test_an_srdf_without_disabled_pairs_warns_with_the_command_that_computes_them(
        capsys, tmp_path: Path):
    out = tmp_path / "alex.yaml"
    code, result, _ = port(capsys, ALEX_URDF, out, "--srdf", str(ALEX_SRDF), "--samples", "300")
    assert code == 0 and result["check"]["ok"]
    # port computed the pairs into a copy of the SRDF, groups and states kept
    copy = tmp_path / "alex.srdf"
    assert result["srdf_written"] and result["srdf"] == str(copy)
    assert '<group name="left_arm">' in copy.read_text()
    assert "<disable_collisions" in copy.read_text()
    # the SRDF as shipped: a warning with the command
    text = out.read_text().replace("srdf: alex.srdf", f"srdf: {ALEX_SRDF}")
    out.write_text(text)
    code, err = check(capsys, out)
    assert code == 0
    (line,) = [line for line in err.splitlines() if "disabled collision pairs" in line]
    assert line.startswith(f"taskmatrix check: warning: {ALEX_SRDF} has no disabled collision "
                           "pairs: ")
    command = line.split("Compute the pairs to disable: ")[1].split(" and name that file")[0]
    argv = shlex.split(command.replace("--samples 100000", "--samples 300"))
    assert argv[:3] == ["python", "-m", "taskmatrix.robot.srdf_gen"]
    done = subprocess.run([sys.executable, *argv[1:]], capture_output=True, text=True,
                          check=False)
    assert done.returncode == 0, done.stderr
    made = Path(argv[argv.index("-o") + 1])
    assert made == tmp_path / "alex_sake_hands_collisions.srdf"
    out.write_text(text.replace(f"srdf: {ALEX_SRDF}", f"srdf: {made.name}"))
    code, err = check(capsys, out)
    assert code == 0 and "disabled collision pairs" not in err


# -------------------------------------------------------------------------------------------
# bad input: one line each, exit 2, nothing written
# -------------------------------------------------------------------------------------------


def _bad_urdf(tmp_path: Path) -> Path:
    text = PANDA_URDF.read_text().replace('name="panda_joint4" type="revolute"',
                                          'name="panda_joint4" type="ball"')
    path = tmp_path / "ball.urdf"
    path.write_text(text)
    return path


def test_port_of_a_urdf_with_an_unsupported_joint_type(capsys, tmp_path: Path):
    urdf = _bad_urdf(tmp_path)
    out = tmp_path / "ball.yaml"
    code = main(["port", str(urdf), "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert re.fullmatch(rf"taskmatrix port: {re.escape(str(urdf))}:\d+: "
                        r"joint\[panda_joint4\]\.type: type 'ball', which is not a URDF joint "
                        r"type .*: write one of those, or fixed", lines[0])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ball.urdf"]


def test_check_of_a_profile_whose_urdf_has_an_unsupported_joint_type(capsys, tmp_path: Path):
    urdf = _bad_urdf(tmp_path)
    out = tmp_path / "panda.yaml"
    assert port(capsys, PANDA_URDF, out, "--srdf", str(PANDA_SRDF))[0] == 0
    out.write_text(re.sub(r"urdf: .*", f"urdf: {urdf.name}", out.read_text(), count=1))
    code, err = check(capsys, out)
    assert code == 2
    assert len(err.strip().splitlines()) == 1
    assert f"{urdf}:" in err and "joint[panda_joint4].type: type 'ball'" in err


def test_check_of_a_profile_naming_a_missing_frame(capsys, tmp_path: Path):
    out = tmp_path / "panda.yaml"
    assert port(capsys, PANDA_URDF, out, "--srdf", str(PANDA_SRDF))[0] == 0
    out.write_text(out.read_text().replace("grasp_frame: panda_hand_tcp",
                                           "grasp_frame: panda_hand_tpc"))
    code, err = check(capsys, out)
    assert code == 2
    assert err.strip() == (
        f"taskmatrix check: {out}: hands.right.grasp_frame: frame 'panda_hand_tpc' is not in "
        f"the URDF ({PANDA_URDF}); did you mean 'panda_hand_tcp'?")


def test_a_rest_posture_over_locked_joints_only_says_so(tmp_path: Path):
    text = (BUNDLED_DIR / "g1" / "profile.yaml").read_text().replace(
        "rest: [arms_rest, hands_open]", "rest: [stand, arms_rest, hands_open]")
    text = text.replace("srdf: g1.srdf", f"srdf: {BUNDLED_DIR / 'g1' / 'g1.srdf'}")
    path = tmp_path / "g1.yaml"
    path.write_text(text)
    with pytest.raises(RobotDescriptionError, match=r"rest: posture 'stand' sets only joints "
                       r"the base holds still .*leave it out of 'rest'"):
        Robot(load_profile(path))


@pytest.mark.parametrize(("args", "message"), [
    (["-o", "{tmp}/panda.txt"], r"-o: '.*panda\.txt' is not a \.yaml file"),
    (["-o", "{tmp}/none/panda.yaml"], r"-o: directory '.*none' does not exist"),
    (["-o", "{tmp}/panda.yaml", "--srdf", "{tmp}/no.srdf"], r"no\.srdf: no such SRDF file"),
    (["-o", "{tmp}/panda.yaml", "--samples", "0"], r"--samples: must be at least 1, got 0"),
])
def test_port_arguments_that_cannot_be_used(capsys, tmp_path: Path, args: list[str],
                                            message: str):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in args]
    code = main(["port", str(PANDA_URDF), *argv])
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and re.search(message, err), err
    assert list(tmp_path.iterdir()) == []


def test_port_does_not_replace_a_file_unless_forced(capsys, tmp_path: Path):
    out = tmp_path / "panda.yaml"
    out.write_text("mine\n")
    code = main(["port", str(PANDA_URDF), "--srdf", str(PANDA_SRDF), "-o", str(out)])
    assert code == 2 and "exists; pass --force to replace it" in capsys.readouterr().err
    assert out.read_text() == "mine\n"
    assert main(["port", str(PANDA_URDF), "--srdf", str(PANDA_SRDF), "-o", str(out),
                 "--force", "--json"]) == 0
    assert out.read_text().startswith("# Drafted by taskmatrix port")


def test_port_leaves_nothing_half_written_when_writing_fails(capsys, tmp_path: Path):
    out = tmp_path / "panda.yaml"
    out.mkdir()  # the profile cannot be written over a directory: after the SRDF was
    code = main(["port", str(PANDA_URDF), "-o", str(out), "--samples", "200", "--force"])
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and f"{out}: cannot be written" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["panda.yaml"]  # the directory only
    assert list(out.iterdir()) == []


def test_port_finds_the_meshes_package_above_the_urdf_or_says_which_is_missing(
        capsys, tmp_path: Path):
    # a user's description package: my_panda/{urdf,meshes}, meshes named package://my_panda/
    package = tmp_path / "ws" / "my_panda"
    (package / "urdf").mkdir(parents=True)
    (package / "meshes").symlink_to(PANDA_URDF.parent.parent / "meshes")
    urdf = package / "urdf" / "panda.urdf"
    urdf.write_text(PANDA_URDF.read_text().replace(
        "package://example-robot-data/robots/panda_description/", "package://my_panda/"))
    out = tmp_path / "panda.yaml"
    code, result, _ = port(capsys, urdf, out, "--srdf", str(PANDA_SRDF))
    assert code == 0 and result["check"]["ok"], result["check"]["error"]
    assert read(out)["package_dirs"] == ["ws"]  # relative to the profile
    assert read(out)["urdf"] == "ws/my_panda/urdf/panda.urdf"
    # elsewhere, without the package: one line naming it and the option
    lone = tmp_path / "lone.urdf"
    lone.write_text(urdf.read_text())
    code = main(["port", str(lone), "-o", str(tmp_path / "lone.yaml")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1
    assert "package://my_panda/, which is in none of the package directories; give the " \
        "directory that holds the folder 'my_panda' with --package-dir" in err
    assert not (tmp_path / "lone.yaml").exists()
