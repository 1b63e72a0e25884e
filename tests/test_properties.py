"""Property-based tests of the loaders: any input gives a valid object or a typed error.

Three readers take text from users: the scene loader (``load_scene`` over ``parse_yaml``),
the behaviour loader (``load_behaviour``) and the MTM sequence parser (``parse_sequence``,
``parse_code``, and the compiler over them). For each, hypothesis feeds arbitrary text,
arbitrary YAML trees, and the bundled files with random mutations (a field dropped, a value
replaced by one of another type or out of range, an unknown field added); the reader must
return a well-formed object or raise a :class:`~taskmatrix.errors.TaskMatrixError` subclass
that names where the fault is, never anything else.

The rotation helpers (``taskmatrix.world.pose``, the live viewer's quaternions) are SciPy's
conversions under the project's conventions; on random rotations
(gimbal lock and half turns among them) they are checked against Pinocchio's, an independent
implementation, and against the conventions written in their docstrings.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from conftest import EXAMPLES
from taskmatrix.errors import InputError, ProgramError, SceneError, TaskMatrixError
from taskmatrix.yamlio import parse_yaml

SETTINGS = settings(max_examples=150, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow])
FEWER = settings(SETTINGS, max_examples=40)
"""For inputs that take a while to read (a whole scene: every scalar is parsed on its own)."""

# -- strategies -------------------------------------------------------------------------------
SCENE_WORDS = ["name", "description", "bounds", "floor_height", "placements", "fixtures",
               "objects", "agents", "shape", "parts", "pose", "xyz", "rpy", "mass", "color",
               "fixed", "graspable", "graspable_parts", "frames", "motion", "tags", "suction",
               "box", "cylinder", "sphere", "capsule", "mesh", "radius", "length", "path",
               "scale", "min", "max", "x", "y", "yaw", "loop", "waypoints", "t", "model",
               "joints", "frame", "takes", "part", "default", "talos", "floating", "overlaps"]
BEHAVIOUR_WORDS = ["machine", "sequence", "task", "params", "states", "start", "transitions",
                   "from", "on", "execute", "terminate", "args", "type", "default", "help",
                   "required", "description", "reach", "grasp", "position", "release",
                   "fixate", "posture", "walk", "wave", "target", "object", "hand",
                   "use_base", "task-complete", "task-failed", "planning-started",
                   "pick_up.yaml", "$object", "string", "number", "boolean", "left", "right"]

numbers = st.one_of(st.integers(-10**6, 10**6),
                    st.floats(allow_nan=True, allow_infinity=True),
                    st.floats(-10.0, 10.0), st.sampled_from([0, 1, -1, 0.5, 1e300, -0.0]))


def scalars(words: list[str]) -> st.SearchStrategy[Any]:
    return st.one_of(st.none(), st.booleans(), numbers, st.sampled_from(words),
                     st.text(max_size=12), st.sampled_from(["#ff0000", "#12345678", "#xyz",
                                                            "-", "", "2024-01-01"]))


def trees(words: list[str]) -> st.SearchStrategy[Any]:
    keys = st.one_of(st.sampled_from(words), st.text(max_size=8))
    return st.recursive(
        scalars(words),
        lambda children: st.one_of(st.lists(children, max_size=5),
                                   st.dictionaries(keys, children, max_size=6)),
        max_leaves=40)


def paths_of(value: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path into a plain tree (dict keys and list indices)."""
    out = [prefix]
    if isinstance(value, dict):
        for k, v in value.items():
            out += paths_of(v, (*prefix, k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out += paths_of(v, (*prefix, i))
    return out


def mutate(value: Any, data: st.DataObject, words: list[str], n: int) -> Any:
    """``value`` with ``n`` random mutations: a node replaced, removed, or a field added."""
    import copy

    value = copy.deepcopy(value)
    for _ in range(n):
        paths = paths_of(value)
        path = data.draw(st.sampled_from(paths))
        if not path:
            continue
        parent = value
        for p in path[:-1]:
            parent = parent[p]
        last = path[-1]
        action = data.draw(st.sampled_from(["replace", "remove", "add", "wrap"]))
        if action == "replace":
            parent[last] = data.draw(trees(words))
        elif action == "remove":
            del parent[last]
        elif action == "add" and isinstance(parent[last], dict):
            parent[last][data.draw(st.sampled_from(words))] = data.draw(scalars(words))
        elif action == "wrap":
            parent[last] = [parent[last]]
    return value


def dump(value: Any) -> str:
    return yaml.safe_dump(value, sort_keys=False, allow_unicode=True)


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


# -- what a valid object is -------------------------------------------------------------------
def check_scene(scene: Any) -> None:
    from taskmatrix.world.scene import Scene

    assert isinstance(scene, Scene) and scene.name
    assert "default" in scene.placements
    assert np.all(np.isfinite(scene.bounds.min)) and np.all(scene.bounds.max > scene.bounds.min)
    for name, obj in scene.objects.items():
        assert obj.name == name and obj.parts
        assert np.all(np.isfinite(obj.pose.matrix()))
        assert math.isfinite(obj.mass)
        assert all(0.0 <= c <= 1.0 for c in obj.color)
        assert set(obj.graspable_parts) <= {p.name for p in obj.parts}
        lo, hi = obj.aabb()
        assert np.all(np.isfinite(lo)) and np.all(hi >= lo)


def check_error(exc: TaskMatrixError, kind: type[InputError] | tuple[type[InputError], ...],
                path: Path | None) -> None:
    assert isinstance(exc, kind), f"{type(exc).__name__} is not a {kind}: {exc}"
    assert str(exc), "an error says what is wrong"
    if path is not None and isinstance(exc, InputError) and exc.file is not None:
        assert Path(exc.file).name.endswith(".yaml")


# -- the scene loader -------------------------------------------------------------------------
@SETTINGS
@given(text=st.text(max_size=400))
def test_parse_yaml_gives_a_tree_or_a_scene_error(text):
    try:
        node = parse_yaml(text, file="scene.yaml", error=SceneError)
    except TaskMatrixError as exc:
        check_error(exc, SceneError, None)
        return
    node.plain()  # a tree of plain values


@SETTINGS
@given(text=st.text(alphabet=st.sampled_from(list("abc:{}[]-,\n #&*!|>'\"?%@`0.9\t")),
                    max_size=200))
def test_parse_yaml_of_yaml_punctuation(text):
    try:
        parse_yaml(text, file="scene.yaml", error=SceneError).plain()
    except TaskMatrixError as exc:
        check_error(exc, SceneError, None)


def load_scene_text(tmp_path: Path, text: str) -> None:
    from taskmatrix.world.scene import load_scene

    path = write(tmp_path, "scene.yaml", text)
    try:
        scene = load_scene(path)
    except TaskMatrixError as exc:
        check_error(exc, SceneError, path)
        return
    check_scene(scene)


@SETTINGS
@given(tree=trees(SCENE_WORDS))
def test_any_yaml_tree_is_a_scene_or_a_scene_error(tmp_path, tree):
    load_scene_text(tmp_path, dump(tree))


LIVING_ROOM = yaml.safe_load((EXAMPLES / "scenes" / "living_room.yaml").read_text())


@FEWER
@given(data=st.data(), n=st.integers(1, 4))
def test_a_mutated_scene_is_a_scene_or_a_scene_error(tmp_path, data, n):
    load_scene_text(tmp_path, dump(mutate(LIVING_ROOM, data, SCENE_WORDS, n)))


@FEWER
@given(seed=st.integers(0, 10**6), robot=st.sampled_from(["talos", "romeo", "g1", "tiago"]),
       task=st.sampled_from(["reach", "grasp", "position", "put_down", "pick_up"]),
       feasible=st.booleans())
def test_every_generated_trial_scene_loads(tmp_path, seed, robot, task, feasible):
    from taskmatrix.trials import TrialKey, generate
    from taskmatrix.world.scene import load_scene

    trial = generate(TrialKey(robot, task, seed, feasible))
    check_scene(load_scene(write(tmp_path, "trial.yaml", dump(trial.scene))))


# -- the behaviour loader ---------------------------------------------------------------------
def load_behaviour_text(tmp_path: Path, text: str) -> None:
    from taskmatrix.mdm import load_behaviour
    from taskmatrix.mdm.spec import MachineSpec

    path = write(tmp_path, "behaviour.yaml", text)
    try:
        spec = load_behaviour(path)
    except TaskMatrixError as exc:
        check_error(exc, ProgramError, path)
        return
    assert isinstance(spec, MachineSpec) and spec.states
    assert all(s in spec.states for s in spec.start)
    spec.check()  # warnings, never an exception


@SETTINGS
@given(text=st.text(max_size=300))
def test_any_text_is_a_behaviour_or_a_program_error(tmp_path, text):
    load_behaviour_text(tmp_path, text)


@SETTINGS
@given(tree=trees(BEHAVIOUR_WORDS))
def test_any_yaml_tree_is_a_behaviour_or_a_program_error(tmp_path, tree):
    load_behaviour_text(tmp_path, dump(tree))


BEHAVIOURS = {p.name: yaml.safe_load(p.read_text())
              for p in sorted((EXAMPLES / "programs").glob("*.yaml"))}


@FEWER
@given(data=st.data(), name=st.sampled_from(sorted(BEHAVIOURS)), n=st.integers(1, 3))
def test_a_mutated_behaviour_is_a_behaviour_or_a_program_error(tmp_path, data, name, n):
    load_behaviour_text(tmp_path, dump(mutate(BEHAVIOURS[name], data, BEHAVIOUR_WORDS, n)))


@FEWER
@given(data=st.data(), name=st.sampled_from(sorted(BEHAVIOURS)),
       params=st.dictionaries(st.sampled_from(["object", "target", "hand", "height", "place",
                                               "colour"]),
                              scalars(BEHAVIOUR_WORDS), max_size=3))
def test_a_behaviour_with_any_parameters_instantiates_or_says_why(tmp_path, data, name, params):
    from taskmatrix.mdm import load_behaviour, single_program
    from taskmatrix.tasks.base import TaskProgram

    spec = load_behaviour(EXAMPLES / "programs" / name)
    try:
        program = single_program(spec, params)
    except TaskMatrixError as exc:
        check_error(exc, ProgramError, None)
        return
    assert isinstance(program, TaskProgram)


# -- the MTM sequence parser ------------------------------------------------------------------
MTM_TOKENS = ["R20B", "R10A", "R4C", "R30E", "mR12B", "G1A", "G1B", "G2", "G3", "G4A", "G5",
              "M30B", "M20C", "M10A", "P1SE", "P2NS", "P3SSD", "RL1", "RL2", "EF", "ET12/8",
              "W4P", "W20FT", "TBC1", "SS-C1", "B", "AB", "S", "KOK", "T45S", "T90M", "AP1",
              "ball", "shelf.slot_1", "->", "|", ";", "#", "\n", "R", "M", "G", "R0B", "R-3A",
              "R1.5B", "M30Z", "G9", "P9SE", "x", "vacuum.handle", "table", "R20B2"]


@SETTINGS
@given(tokens=st.lists(st.sampled_from(MTM_TOKENS), max_size=14))
def test_any_sequence_of_codes_parses_or_raises_an_mtm_error(tokens):
    from taskmatrix.mtm import MtmError, parse_sequence
    from taskmatrix.mtm.sequence import Step

    text = " ".join(tokens)
    try:
        lines = parse_sequence(text, file="seq.mtm")
    except TaskMatrixError as exc:
        check_error(exc, MtmError, None)
        return
    assert lines and all(lines)
    assert all(isinstance(s, Step) and s.element.code for line in lines for s in line)


@SETTINGS
@given(text=st.text(max_size=120))
def test_any_text_parses_or_raises_an_mtm_error(text):
    from taskmatrix.mtm import MtmError, analyse_sequence

    try:
        analysis = analyse_sequence(text)
    except TaskMatrixError as exc:
        check_error(exc, MtmError, None)
        return
    assert analysis.lines and all(line.entries for line in analysis.lines)


@SETTINGS
@given(code=st.one_of(st.sampled_from(MTM_TOKENS),
                      st.from_regex(r"\Am?[A-Z]{1,4}[0-9]{0,3}(\.[0-9])?[A-Z]{0,3}\Z"),
                      st.text(max_size=8)))
def test_any_code_is_an_element_or_an_mtm_error(code):
    from taskmatrix.mtm import Element, MtmError, parse_code

    try:
        element = parse_code(code)
    except TaskMatrixError as exc:
        check_error(exc, MtmError, None)
        return
    assert isinstance(element, Element) and element.code


@FEWER
@given(tokens=st.lists(st.sampled_from(MTM_TOKENS), min_size=1, max_size=10))
def test_any_sequence_compiles_or_raises_an_mtm_error(tmp_path, tokens):
    from taskmatrix.mdm import load_behaviour
    from taskmatrix.mtm import MtmError
    from taskmatrix.mtm.compiler import compile_sequence

    text = " ".join(tokens)
    assume(any(t[:1].isupper() for t in tokens))
    try:
        compiled = compile_sequence(text)
    except TaskMatrixError as exc:
        check_error(exc, (MtmError, ProgramError), None)
        return
    assert compiled.states
    # what it compiles to is a behaviour file the loader takes
    assert load_behaviour(write(tmp_path, "compiled.yaml", dump(compiled.spec()))).states


@pytest.mark.parametrize("path", sorted((EXAMPLES / "mtm").glob("*.mtm")), ids=lambda p: p.name)
def test_the_example_sequences_parse(path):
    from taskmatrix.mtm import parse_sequence

    assert parse_sequence(path.read_text(), file=str(path))


# -- rotations: the project's conventions, against Pinocchio's --------------------------------
UNIT = st.floats(-1.0, 1.0, allow_nan=False)
ANGLES = st.floats(-math.pi, math.pi, allow_nan=False)
TIGHT = 1e-9


@st.composite
def rotations(draw: st.DrawFn) -> np.ndarray:
    """A rotation matrix: from a random unit quaternion, at gimbal lock, or a half turn."""
    import pinocchio as pin

    from taskmatrix.world.pose import rpy_to_matrix

    kind = draw(st.sampled_from(["any", "any", "gimbal", "half-turn"]))
    if kind == "gimbal":
        return rpy_to_matrix([draw(ANGLES), draw(st.sampled_from([-1, 1])) * math.pi / 2,
                              draw(ANGLES)])
    v = np.array([draw(UNIT) for _ in range(4)])
    assume(np.linalg.norm(v) > 0.1)
    if kind == "half-turn":
        axis = v[:3]
        assume(np.linalg.norm(axis) > 0.1)
        return np.asarray(pin.exp3(math.pi * axis / np.linalg.norm(axis)))
    return np.asarray(pin.Quaternion(v / np.linalg.norm(v)).toRotationMatrix())


def same_angle(a: float, b: float) -> bool:
    """Two angles equal up to a whole turn."""
    return abs(math.remainder(a - b, 2 * math.pi)) < TIGHT


@SETTINGS
@given(roll=ANGLES, pitch=ANGLES, yaw=ANGLES)
def test_rpy_to_matrix_is_pinocchios(roll, pitch, yaw):
    import pinocchio as pin

    from taskmatrix.world.pose import Pose, rotation_about_z, rpy_to_matrix

    expected = pin.rpy.rpyToMatrix(roll, pitch, yaw)  # R_z(yaw) R_y(pitch) R_x(roll)
    np.testing.assert_allclose(rpy_to_matrix([roll, pitch, yaw]), expected, atol=TIGHT)
    np.testing.assert_allclose(Pose.from_xyz_rpy((0, 0, 0), (roll, pitch, yaw)).rotation,
                               expected, atol=TIGHT)
    np.testing.assert_allclose(rotation_about_z(yaw), pin.rpy.rpyToMatrix(0.0, 0.0, yaw),
                               atol=TIGHT)


@SETTINGS
@given(R=rotations())
def test_matrix_to_rpy_gives_the_rotation_back_in_pinocchios_angles(R):
    import pinocchio as pin

    from taskmatrix.world.pose import Pose, matrix_to_rpy, rpy_to_matrix

    roll, pitch, yaw = matrix_to_rpy(R)
    near_lock = abs(math.cos(pitch)) < 1e-6  # within 1e-7 of it, taken as at it
    np.testing.assert_allclose(rpy_to_matrix([roll, pitch, yaw]), R,
                               atol=2e-7 if near_lock else TIGHT)
    assert -math.pi / 2 <= pitch <= math.pi / 2
    assert -math.pi <= roll <= math.pi and -math.pi <= yaw <= math.pi
    if not near_lock:  # away from gimbal lock the angles are unique
        expected = pin.rpy.matrixToRpy(R)
        assert all(same_angle(a, b) for a, b in zip((roll, pitch, yaw), expected, strict=True))
    elif abs(math.cos(pitch)) < 1e-12:  # at gimbal lock: roll 0, the turn all in yaw
        assert roll == 0.0
    np.testing.assert_array_equal(Pose(R).rpy(), [roll, pitch, yaw])


@SETTINGS
@given(R=rotations())
def test_rotation_angle_is_the_norm_of_pinocchios_log(R):
    import pinocchio as pin

    from taskmatrix.world.pose import Pose, rotation_angle

    expected = float(np.linalg.norm(pin.log3(R)))
    assert rotation_angle(R) == pytest.approx(expected, abs=TIGHT)
    assert 0.0 <= rotation_angle(R) <= math.pi
    assert Pose().distance_to(Pose(R)) == pytest.approx((0.0, expected), abs=TIGHT)


@SETTINGS
@given(start=rotations(), end=rotations(), s=st.floats(0.0, 1.0))
def test_slerp_turns_along_pinocchios_geodesic(start, end, s):
    import pinocchio as pin

    from taskmatrix.world.pose import Pose, rotation_angle, slerp
    from taskmatrix.world.scene import interpolate_pose

    relative = pin.log3(start.T @ end)
    total = float(np.linalg.norm(relative))
    mid = slerp(start, end, s)
    np.testing.assert_allclose(mid.T @ mid, np.eye(3), atol=TIGHT)
    assert rotation_angle(start.T @ mid) == pytest.approx(s * total, abs=1e-8)
    assert rotation_angle(mid.T @ end) == pytest.approx((1 - s) * total, abs=1e-8)
    if total < math.pi - 1e-6:  # one geodesic (a half turn has two, either way round)
        np.testing.assert_allclose(mid, start @ pin.exp3(s * relative), atol=1e-8)
    np.testing.assert_allclose(slerp(start, end, 0.0), start, atol=TIGHT)
    np.testing.assert_allclose(slerp(start, end, 1.0), end, atol=TIGHT)
    pose = interpolate_pose(Pose(start, np.zeros(3)), Pose(end, np.ones(3)), s)
    np.testing.assert_allclose(pose.rotation, mid, atol=TIGHT)
    np.testing.assert_allclose(pose.translation, np.full(3, s), atol=TIGHT)


@SETTINGS
@given(R=rotations())
def test_viewer_quaternions_are_pinocchios_scalar_first(R):
    import pinocchio as pin

    from taskmatrix.viz.viewer import quaternion_wxyz

    x, y, z, w = pin.Quaternion(R).coeffs()
    q = quaternion_wxyz(R)
    assert q.shape == (4,) and np.linalg.norm(q) == pytest.approx(1.0, abs=TIGHT)
    assert np.allclose(q, [w, x, y, z], atol=TIGHT) or np.allclose(q, [-w, -x, -y, -z],
                                                                    atol=TIGHT)
    stacked = quaternion_wxyz(np.stack([R, R.T]))
    np.testing.assert_allclose(stacked[0], q, atol=TIGHT)
    assert stacked.shape == (2, 4)
