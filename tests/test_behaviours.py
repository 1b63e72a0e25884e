"""The demos as behaviour files, on every bundled robot, judged by the world they leave.

Each demo runs unchanged on each robot, TIAGo included (its one arm rules out only the
second-hand recovery: a test asserts that it fails, and why). The Panda, an arm on a fixed
base with no camera, has the parts for ``pick_up`` only: the other demos look (it has
nothing to look with) or walk (it cannot), and the test asserts that each fails saying
that (:data:`LACKS`). For the demos a robot has the parts for, the test checks the outcome
in the final world state — the ball lifted and held, put back on the table, no debris left,
the person fixated while the arm waved, the ball and cups on the shelf — not only the
status. Then the command line: exit codes, the JSON summary, a recovery from a scripted
disturbance, an uncaught failure, bad input.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from conftest import EXAMPLES, HANG_S
from taskmatrix.mdm import PROGRAMS_DIR, Machine, load_behaviour, single_program
from taskmatrix.runtime.api import World, run

ROBOTS = ["talos", "romeo", "g1", "tiago", "panda", "pr2", "alex", "baxter"]
DEMOS = ["pick_up", "put_down", "vacuum", "greet", "tidy_up"]
NOTHING_TO_LOOK_WITH = ("panda has nothing to look with: its profile names no head (a view "
                        "frame and the joints that aim it)")
LACKS = {
    # (demo, robot): the start of the headline of the failure, for want of a part
    ("put_down", "panda"): f"look: {NOTHING_TO_LOOK_WITH}",
    ("greet", "panda"): f"face: {NOTHING_TO_LOOK_WITH}",
    # the vacuum stands 1.1 m from the Panda's base, the shelf 2.4 m: beyond the arm
    ("vacuum", "panda"): "reach: panda cannot walk (a fixed base); standing: no reachable, "
                         "collision-free grasp of vacuum: out of reach",
    ("tidy_up", "panda"): "move: element 0 (object=ball, place=shelf.slot_1) failed: carry: "
                          "panda cannot walk (a fixed base); standing: target 1 of 1 is out "
                          "of the right hand's reach",
    # Alex is an upper body on a fixed base: the vacuum and the shelf are beyond its arms
    ("vacuum", "alex"): "reach: alex cannot walk (a fixed base); standing: no reachable, "
                        "collision-free grasp of vacuum: out of reach",
    # the visitor paces behind Alex and Baxter (146 to 157 degrees off their heading): their
    # necks turn 90 degrees, their bases not at all; greet's fixate gives up after 2 s
    ("greet", "alex"): "face: visitor.head is 76 deg off the view for 2.0 s, the head 'neck' "
                       "at a joint limit; alex cannot turn to it (a fixed base)",
    ("tidy_up", "alex"): "move: element 0 (object=ball, place=shelf.slot_1) failed: carry: "
                         "alex cannot walk (a fixed base); standing: target 1 of 1 is out of "
                         "the right hand's reach",
    # Baxter's grippers (this URDF's finger slot) open 5.7 cm: the ball is 6.6 cm across
    ("pick_up", "baxter"): "reach: baxter cannot walk (a fixed base); standing: no grasp of "
                           "ball: object 'ball' cannot be held by the hands tried: no "
                           "placement of part 'part0' (6.6 cm across at its narrowest)",
    ("put_down", "baxter"): "pick/reach: baxter cannot walk (a fixed base); standing: no "
                            "grasp of ball: object 'ball' cannot be held by the hands tried",
    ("tidy_up", "baxter"): "move: element 0 (object=ball, place=shelf.slot_1) failed: reach: "
                           "baxter cannot walk (a fixed base); standing: no grasp of ball",
    # it takes the vacuum's handle, but the debris is beyond its arms
    ("vacuum", "baxter"): "clean: element 0 (debris_1) failed: sweep: baxter cannot walk (a "
                          "fixed base); standing: target 1 of 1 is out of the left hand's reach",
    ("greet", "baxter"): "face: visitor.head is 89 deg off the view for 2.0 s, the head "
                         "'head' at a joint limit; baxter cannot turn to it (a fixed base)",
}
"""The demos a robot lacks the parts for, and how each fails (the README's demo table)."""
FIXATED = np.radians(5.0)
"""Radians: the view axis this close to the person's head counts as fixating them."""


def shelf_footprint(state):
    lo, hi = state.scene.object("shelf").aabb(state.object_poses["shelf"])
    return lo, hi


def on_support(state, name, z_top, tol=0.012):
    lo, _ = state.scene.object(name).aabb(state.object_poses[name])
    return abs(float(lo[2]) - z_top) < tol


def check_pick_up(world, result, start):
    state = world.state
    assert state.holder("ball") is not None, "the ball is held"
    rise = state.object_poses["ball"].translation[2] - start["ball"][2]
    # by pick_up's 15 cm, to within position's 5 mm and 2 mm: the 3 cm it is first lifted
    # off the table by is part of them, not added to them
    assert abs(rise - 0.15) <= 0.007, f"the ball was lifted by {rise:.3f} m, not 0.15"


def check_put_down(world, result, start):
    state = world.state
    assert state.holder("ball") is None and not state.attachments
    assert on_support(state, "ball", 0.75), "the ball rests on the table top"


def check_vacuum(world, result, start):
    state = world.state
    left = [f"debris_{i}" for i in range(1, 5) if f"debris_{i}" not in state.removed]
    assert not left, f"debris left on the floor: {left}"
    taken = [m for m in result.messages if m.kind == "taken-in"]
    assert sorted(m.source for m in taken) == [f"debris_{i}" for i in range(1, 5)]
    assert all(m.data["by"] == "vacuum" for m in taken)


def fixation_share(world, result):
    """The share of the waving time during which the view axis was on the person's head."""
    wave = next(m for m in result.messages
                if m.kind == "task-complete" and m.source.endswith("/wave"))
    t0, t1 = wave.data["waving"]
    trace = result.trace
    axis = world.skills.body.view_axis
    agent = world.state.scene.agent("visitor")
    on, n = 0, 0
    for t, frames in zip(trace.times, trace.frames, strict=True):
        if not t0 <= t <= t1:
            continue
        T = frames["head.view"]
        head = (agent.pose_at(t) @ agent.frame("head")).translation
        d = head - T[:3, 3]
        angle = np.arccos(np.clip((T[:3, :3] @ axis) @ d / np.linalg.norm(d), -1, 1))
        on += angle <= FIXATED
        n += 1
    assert n > 50, "the arm waved for more than half a second"
    return on / n


def check_greet(world, result, start):
    share = fixation_share(world, result)
    assert share >= 0.9, f"the person was fixated {share:.0%} of the time the arm waved"


def check_tidy_up(world, result, start):
    state = world.state
    lo, hi = shelf_footprint(state)
    for name in ("ball", "cup_1", "cup_2"):
        assert state.holder(name) is None
        xy = state.object_poses[name].translation[:2]
        assert np.all(xy > lo[:2]) and np.all(xy < hi[:2]), f"{name} is in the shelf"
        assert on_support(state, name, 0.85), f"{name} rests on the middle board"
    let_go = [m.data for m in result.messages
              if m.kind == "task-complete" and m.source.endswith("/let_go")]
    # a hand left on what it put down would start the next reach in collision: each release
    # before another pick draws the hand back (the last one's retreat, cup_2's under the top
    # board, does not always find a free way out on TALOS and TIAGo: a known gap)
    assert len(let_go) == 3 and all(d["retreated"] for d in let_go[:-1]), (
        f"each hand drew back from what it put on the shelf before the next pick: {let_go}")


CHECKS = {"pick_up": check_pick_up, "put_down": check_put_down, "vacuum": check_vacuum,
          "greet": check_greet, "tidy_up": check_tidy_up}


@pytest.fixture(scope="module")
def loaded():
    """One robot model and skill set per robot, a fresh world state per run."""
    from taskmatrix.robot.model import load_robot
    from taskmatrix.skills.pinocchio import make_skills
    from taskmatrix.skills.pinocchio.world import initial_state
    from taskmatrix.world.scene import load_scene

    cache: dict = {}
    scene = load_scene(EXAMPLES / "scenes" / "living_room.yaml")

    def world(robot_name: str) -> World:
        if robot_name not in cache:
            robot = load_robot(robot_name)
            cache[robot_name] = (robot, make_skills(robot, seed=0))
        robot, skills = cache[robot_name]
        return World(initial_state(robot, scene), skills)

    return world


@pytest.mark.slow
@pytest.mark.parametrize("demo, robot", [pytest.param(d, r, id=f"{d}-{r}")
                                         for d in DEMOS for r in ROBOTS])
def test_every_demo_on_every_robot(loaded, demo, robot):
    """Every demo on every robot, TIAGo included (its Hey5 hand takes the cups off the
    table, from above or standing out over a cup's rim). Only ``tidy_up``'s recovery, which
    reaches with the other hand, is beyond TIAGo: see the one-hand test below. A demo a
    robot lacks the parts for (:data:`LACKS`) fails, saying which part."""
    world = loaded(robot)
    start = {n: p.translation.copy() for n, p in world.state.object_poses.items()}
    program = single_program(load_behaviour(PROGRAMS_DIR / f"{demo}.yaml"))
    result = run(program, world, max_time=300.0)
    failures = [f"{m.source} at {m.time:.2f} s: {m.reason}" for m in result.messages
                if m.kind == "task-failed"]  # the first, caught ones too
    if (demo, robot) in LACKS:
        assert not result.ok, f"{demo} on {robot} ran, yet {robot} lacks a part for it"
        assert result.reason.startswith(LACKS[demo, robot]), (
            f"{demo} on {robot}: {result.reason}; {failures}")
        return
    assert result.ok, f"{demo} on {robot}: {result.status}: {result.reason}; {failures}"
    CHECKS[demo](world, result, start)


# -- scene-independent demos: their lists ---------------------------------------------------
SCENES = Path(__file__).parent / "scenes"


@pytest.mark.slow
def test_vacuum_takes_every_piece_tagged_debris_whatever_their_number():
    """In a room of two pieces of debris (and a pebble, not debris), the unchanged vacuum
    demo takes in both pieces, and only them."""
    world = World.load("talos", str(SCENES / "two_crumbs.yaml"))
    program = single_program(load_behaviour(PROGRAMS_DIR / "vacuum.yaml"))
    result = run(program, world, max_time=300.0)
    assert result.ok, f"{result.status}: {result.reason}"
    assert program.params["pieces"] == ["crumb_a", "crumb_b"], "the scene's debris, in order"
    assert world.state.removed == {"crumb_a", "crumb_b"}
    taken = [m.source for m in result.messages if m.kind == "taken-in"]
    assert sorted(taken) == ["crumb_a", "crumb_b"]
    swept = [m.source for m in result.messages
             if m.kind == "task-complete" and re.fullmatch(r"vacuum/clean\[\d\]", m.source)]
    done = next(m for m in result.messages
                if m.kind == "task-complete" and m.source == "vacuum/clean")
    assert swept == [f"vacuum/clean[{i}]" for i in range(2 - len(done.data["skipped"]))], (
        "one clean_spot a piece (the second skipped if the first one's sweep took it in)")


@pytest.mark.slow
def test_tidy_up_puts_what_it_is_given_where_it_is_told(loaded):
    """tidy_up with another list than its default: cup_2 on the shelf's left slot, and
    nothing else moved."""
    world = loaded("talos")
    start = {n: p.translation.copy() for n, p in world.state.object_poses.items()}
    spec = load_behaviour(PROGRAMS_DIR / "tidy_up.yaml")
    program = Machine(spec, moves=[{"object": "cup_2", "place": "shelf.slot_1"}])
    result = run(program, world, max_time=300.0)
    assert result.ok, f"{result.status}: {result.reason}"
    state = world.state
    lo, hi = shelf_footprint(state)
    xy = state.object_poses["cup_2"].translation[:2]
    assert np.all(xy > lo[:2]) and np.all(xy < hi[:2]) and on_support(state, "cup_2", 0.85)
    slot = state.scene.object("shelf").frame("slot_1")
    slot_xy = (state.object_poses["shelf"] @ slot).translation[:2]
    off = float(np.linalg.norm(xy - slot_xy))
    assert off < 0.08, f"cup_2 stands at slot_1, not {off:.3f} m from it (slots 0.22 m apart)"
    for name in ("ball", "cup_1"):
        moved = np.linalg.norm(state.object_poses[name].translation - start[name])
        assert moved < 1e-6, f"{name} was not in the list, yet moved {moved:.3f} m"
    assert [m.source for m in result.messages if m.kind == "task-complete"
            and re.fullmatch(r"tidy_up/move\[\d\]", m.source)] == ["tidy_up/move[0]"]


# -- the command line -------------------------------------------------------------------------
def taskmatrix(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "taskmatrix.cli", *args], capture_output=True,
                          text=True, timeout=HANG_S, cwd=cwd)


DISTURBED = """\
# the ball rolls 17 cm to the robot's right while the left hand closes on it
machine: catch_the_ball
states:
  reach: {task: reach, args: {target: ball, hand: left}}
  grasp: {task: grasp, args: {object: ball, hand: left}}
  back_off: {task: release, args: {hand: left}}
  # planning seconds: the test asserts the recovery, not the planner's speed on a busy machine
  reach_other: {task: reach, args: {target: ball, hand: right, use_base: true, time_budget: 6.0}}
  grasp_other: {task: grasp, args: {object: ball, hand: right}}
start: [reach]
transitions:
  - {from: reach, on: task-complete, execute: grasp}
  - {from: grasp, on: task-failed, execute: back_off}
  - {from: back_off, on: task-complete, execute: reach_other}
  - {from: reach_other, on: task-complete, execute: grasp_other}
"""


def disturbed_scene(tmp_path: Path, at: float) -> Path:
    """The living room with the ball scripted to roll away at ``at`` seconds."""
    text = (EXAMPLES / "scenes" / "living_room.yaml").read_text()
    old = "    pose: {xyz: [0.45, -0.15, 0.783]}\n"
    assert old in text
    text = text.replace(old, old + textwrap.indent(textwrap.dedent(f"""\
        motion:
          waypoints:
            - {{t: 0.0, xyz: [0.45, -0.15, 0.783]}}
            - {{t: {at}, xyz: [0.45, -0.15, 0.783]}}
            - {{t: {at + 0.1}, xyz: [0.45, -0.32, 0.783]}}
        """), "    "))
    path = tmp_path / "disturbed_room.yaml"
    path.write_text(text)
    return path


@pytest.mark.slow
def test_a_disturbed_grasp_is_caught_and_the_other_hand_takes_over(tmp_path):
    behaviour = tmp_path / "catch.yaml"
    behaviour.write_text(DISTURBED)
    # the left reach ends at 2.83 s on TALOS, the closing at about 4.1 s: the ball rolls
    # while the fingers close (a ball that rolls during the reach is reached for again)
    out = taskmatrix("run", str(behaviour), "--robot", "talos", "--scene",
                     str(disturbed_scene(tmp_path, 3.2)), "--json")
    assert out.returncode == 0, out.stderr
    payload = json.loads(out.stdout)
    status = {t["name"]: t["status"] for t in payload["tasks"]}
    assert status["catch_the_ball/grasp"] == "task-failed"
    failed = next(t for t in payload["tasks"] if t["name"] == "catch_the_ball/grasp")
    assert "ball moved" in failed["reason"] and failed["kind"] == "lost-object"
    assert status["catch_the_ball/grasp_other"] == "task-complete"
    assert payload["status"] == "complete" and payload["world"]["held"] == {"right": "ball"}
    rolled = payload["world"]["objects"]["ball"]
    assert rolled[1] == pytest.approx(-0.32, abs=0.02), "held where it rolled to"


@pytest.mark.slow
def test_tiago_has_one_hand_so_the_other_hand_recovery_fails_for_want_of_it(tmp_path):
    """A known limit, asserted: TIAGo has one hand, so when its grasp is disturbed,
    pick_and_place's recovery (tidy_up's, for each object) reaches with a left hand it has
    not, and the run fails there, saying so. The ball rolls while the right hand closes: when
    that is, an undisturbed run of the same program says (a planner change moves it)."""
    args = ("--robot", "tiago", "--param", "object=ball", "--param", "place=shelf.slot_1",
            "--json")
    program = str(PROGRAMS_DIR / "pick_and_place.yaml")
    calm = taskmatrix("run", program, "--scene", "living_room", *args)
    assert calm.returncode == 0, calm.stderr
    grasp = next(t for t in json.loads(calm.stdout)["tasks"]
                 if t["name"] == "pick_and_place/grasp")
    closing = round((grasp["start"] + grasp["end"]) / 2, 2)
    out = taskmatrix("run", program, "--scene", str(disturbed_scene(tmp_path, closing)), *args)
    assert out.returncode == 1, out.stderr
    payload = json.loads(out.stdout)
    status = {t["name"]: (t["status"], t["reason"]) for t in payload["tasks"]}
    assert status["pick_and_place/grasp"][0] == "task-failed"
    moved = status["pick_and_place/grasp"][1]
    assert "ball moved" in moved
    assert status["pick_and_place/back_off"][0] == "task-complete"
    # the headline names the first failure (the grasp's), then the one that ended the run
    headline = f"grasp: {moved}; then reach_other: tiago has no left hand"
    assert len(headline) <= 200
    assert out.stderr == f"taskmatrix run: pick_and_place failed [bad-input]: {headline}\n"
    assert payload["failed"] == {"state": "pick_and_place/reach_other",
                                 "first": "pick_and_place/grasp", "kind": "bad-input",
                                 "reason": headline,
                                 "causes": [f"pick_and_place/grasp: {moved}",
                                            "pick_and_place/reach_other: tiago has no left "
                                            "hand"]}
    assert payload["world"]["held"] == {}


@pytest.mark.slow
def test_a_ball_that_rolls_during_the_reach_is_reached_for_where_it_went(tmp_path):
    behaviour = tmp_path / "take.yaml"
    behaviour.write_text(textwrap.dedent("""\
        machine: take
        states:
          reach: {task: reach, args: {target: ball, hand: left}}
          grasp: {task: grasp, args: {object: ball, hand: left}}
        start: [reach]
        transitions:
          - {from: reach, on: task-complete, execute: grasp}
        """))
    out = taskmatrix("run", str(behaviour), "--robot", "talos", "--scene",
                     str(disturbed_scene(tmp_path, 1.5)), "--json")
    assert out.returncode == 0, out.stderr
    payload = json.loads(out.stdout)
    assert payload["world"]["held"] == {"left": "ball"}
    assert payload["world"]["objects"]["ball"][1] == pytest.approx(-0.32, abs=0.02)
    planned = [m for m in payload["messages"]
               if m["kind"] == "planning-started" and m["source"] == "take/reach"]
    assert len(planned) == 2, "planned where the ball was, then where it rolled to"


def test_an_uncaught_failure_exits_1_naming_the_state_and_reason(tmp_path):
    behaviour = tmp_path / "drop.yaml"
    behaviour.write_text(textwrap.dedent("""\
        machine: drop
        states:
          look: {task: fixate, args: {target: ball}}
          let_go: {task: release, args: {object: ball}}
        start: [look, let_go]
        """))
    out = taskmatrix("run", str(behaviour), "--robot", "talos", "--scene", "living_room",
                     "--json")
    assert out.returncode == 1
    assert out.stderr == "taskmatrix run: drop failed [lost-object]: let_go: no hand holds ball\n"
    payload = json.loads(out.stdout)
    assert payload["status"] == "failed"
    assert payload["failed"] == {"state": "drop/let_go", "first": "drop/let_go",
                                 "reason": "let_go: no hand holds ball", "kind": "lost-object",
                                 "causes": ["drop/let_go: no hand holds ball"]}
    causes = {t["name"]: t["causes"] for t in payload["tasks"]}
    assert causes == {"drop": ["drop/let_go: no hand holds ball"], "drop/let_go": [],
                      "drop/look": []}
    tasks = {t["name"]: (t["status"], t["kind"]) for t in payload["tasks"]}
    assert tasks == {"drop": ("task-failed", "lost-object"),
                     "drop/let_go": ("task-failed", "lost-object"),
                     "drop/look": ("force-quit", None)}
    failures = [m for m in payload["messages"] if m["kind"] == "task-failed"]
    assert [m["failure_kind"] for m in failures] == ["lost-object", "lost-object"]
    kinds = [(m["kind"], m["source"]) for m in payload["messages"]]
    assert ("force-quit", "drop/look") in kinds, "the running state was stopped"


@pytest.mark.parametrize("args, message", [
    (["run", "nowhere.yaml", "--robot", "talos", "--scene", "living_room"],
     "nowhere.yaml: no such file"),
    (["run", str(PROGRAMS_DIR / "pick_up.yaml"), "--robot", "talos", "--scene",
      "living_room", "--param", "colour=red"], "machine 'pick_up' has no parameter 'colour'"),
    (["run", str(PROGRAMS_DIR / "pick_up.yaml"), "--robot", "talos", "--scene",
      "living_room", "--param", "height=high"], "parameter 'height' is a number"),
    (["run", str(PROGRAMS_DIR / "pick_up.yaml"), "--robot", "talos", "--scene",
      "living_room", "--param", "height"], "a parameter is written key=value"),
    (["run", str(PROGRAMS_DIR / "pick_up.yaml"), "--robot", "asimo", "--scene",
      "living_room"], "asimo"),
    (["run", str(PROGRAMS_DIR / "pick_up.yaml"), "--robot", "talos", "--scene", "garage"],
     "--scene: no scene file 'garage'"),
    (["demo", "juggle"], "unknown demo 'juggle'"),
    (["run", "tidy_up", "--robot", "talos", "--scene", "living_room", "--param",
      "moves=[{object: ball}]"],
     "parameter 'moves' is a list of {object: string, place: string}, got [{'object': 'ball'}]"),
    (["run", "vacuum", "--robot", "talos", "--scene", "living_room", "--param",
      "pieces={tagged: [debris]}"], "parameter 'pieces' is a list of string"),
])
def test_bad_input_exits_2_with_one_line(args, message, tmp_path):
    out = taskmatrix(*args, "--record", str(tmp_path / "rec"))
    assert out.returncode == 2, out.stderr
    assert message in out.stderr and out.stderr.count("\n") == 1
    assert out.stdout == ""
    assert not (tmp_path / "rec").exists(), "nothing half-written"


def test_check_validates_behaviour_files_and_warns():
    out = taskmatrix("check", *map(str, sorted(PROGRAMS_DIR.glob("*.yaml"))))
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("(behaviour:") == len(list(PROGRAMS_DIR.glob("*.yaml")))


def test_every_bundled_program_matches_the_json_schema():
    import jsonschema

    from taskmatrix.errors import ProgramError
    from taskmatrix.yamlio import load_yaml

    schema = json.loads((Path(__file__).parents[1] / "src" / "taskmatrix" / "mdm"
                         / "behaviour.schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    files = [*PROGRAMS_DIR.glob("*.yaml"), *(EXAMPLES / "tasks").glob("*.yaml")]
    for path in files:
        # read as taskmatrix reads it (YAML 1.2: a key 'on' is the word, not true)
        errors = list(validator.iter_errors(load_yaml(path, error=ProgramError).plain()))
        assert not errors, f"{path.name}: {errors[0].message}"
    bad = {"machine": "m", "states": {"a": {"task": "reach", "colour": 1}}, "start": ["a"]}
    assert list(validator.iter_errors(bad)), "an unknown field is flagged"


def test_the_lists_of_the_tutorial_are_the_bundled_demos(tmp_path):
    """docs/behaviours.md section 10: its two files load, pass the checks, and are vacuum.yaml
    and tidy_up.yaml (but for their comments, descriptions and help)."""
    doc = (Path(__file__).parents[1] / "docs" / "behaviours.md").read_text()
    section = doc.split("## 10. Lists: the same behaviour in any scene")[1]
    blocks = [b.split("```")[0] for b in section.split("```yaml")[1:]]
    assert len(blocks) == 2
    for block in blocks:
        name = block.split("machine: ", 1)[1].split("\n", 1)[0]
        path = tmp_path / f"{name}.yaml"
        path.write_text(block)
        written, bundled = load_behaviour(path), load_behaviour(PROGRAMS_DIR / path.name)
        assert written.check() == []
        assert ({k: v for k, v in written.describe().items() if k not in ("description", "path")}
                == {k: v for k, v in bundled.describe().items()
                    if k not in ("description", "path")}), name


def test_the_python_builder_of_the_tutorial_runs():
    """docs/behaviours.md section 6, as written there."""
    doc = (Path(__file__).parents[1] / "docs" / "behaviours.md").read_text()
    code = doc.split("## 6. The same in Python")[1].split("```python")[1].split("```")[0]
    namespace: dict = {}
    exec(compile(code, "docs/behaviours.md", "exec"), namespace)  # noqa: S102
    assert namespace["result"].ok and namespace["world"].state.holder("ball") is not None
