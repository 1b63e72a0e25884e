"""The benchmarks' bookkeeping: what a result file records, and where a quick run writes.

The figures themselves are the benchmarks' (``taskmatrix bench``), not these tests': here
the cheapest benchmark (``ik``, TALOS, two poses) runs into a temporary results directory
(``TASKMATRIX_BENCH_RESULTS``), and the tests check the provenance block it writes against
what the machine, git and the interpreter say, and that a quick run leaves a full run's files
(and the committed ones under ``bench/``) as they were.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import shlex
import subprocess
import sys
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # the benchmarks live beside the package, in bench/
    sys.path.insert(0, str(ROOT))

from bench import common, runner  # noqa: E402

TINY = {"ik": {"count": 2, "robots": ("talos",)}}
"""The benchmark the tests run, at a size of seconds."""


def _digests(paths: list[Path]) -> dict[Path, tuple[str, int]]:
    return {p: (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
            for p in paths if p.is_file()}


def _committed() -> dict[Path, tuple[str, int]]:
    """The full runs' files under bench/ as they are now (bytes and modification time)."""
    return _digests([*sorted((ROOT / "bench" / "results").glob("*.json")),
                     ROOT / "bench" / "REPORT.md"])


def _git(*args: str) -> str:
    return subprocess.run(["git", *args], cwd=ROOT, text=True, capture_output=True,
                          check=True).stdout.strip()


def _cpu_model() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor()


@pytest.fixture
def results(tmp_path, monkeypatch):
    """A results directory of the test's own, as ``TASKMATRIX_BENCH_RESULTS`` names it."""
    directory = tmp_path / "results"
    monkeypatch.setenv(common.RESULTS_ENV, str(directory))
    return directory


def check_provenance(block: dict, *, quick: bool) -> None:
    """Every field of the provenance block is there and says what git, the machine and the
    interpreter say.
    """
    assert block["commit"] == _git("rev-parse", "HEAD")
    assert block["commit_date"] == _git("show", "-s", "--format=%cI", "HEAD")
    assert isinstance(block["dirty"], bool)
    assert block["dirty"] == bool(block["dirty_paths"])
    assert not any(p.startswith(common.OUTPUTS) for p in block["dirty_paths"])
    written = datetime.strptime(block["date"], "%Y-%m-%dT%H:%M:%SZ").replace(tzinfo=UTC)
    assert abs((datetime.now(UTC) - written).total_seconds()) < 600
    assert block["started"] <= block["date"]
    assert block["command"] == shlex.join(sys.orig_argv)
    assert block["quick"] is quick
    m = block["machine"]
    assert m["cpu"] == _cpu_model() and m["cpu"]
    assert m["logical_cores"] == os.cpu_count()
    assert isinstance(m["memory_gib"], float) and m["memory_gib"] > 0
    assert platform.release() in m["os"]
    assert m["python"].startswith(platform.python_version())
    assert len(m["load_average_1_5_15_min"]) == 3
    for name in ("pin", "coal", "numpy", "ompl", "toppra"):
        assert block["libraries"][name] == metadata.version(name)
    assert block["options"] == {"count": 2, "robots": ["talos"]}


def test_a_bench_records_its_provenance_and_a_quick_run_leaves_the_full_results(results):
    committed = _committed()
    runner.run(["ik"], options=TINY)
    full = results / "ik.json"
    written = json.loads(full.read_text())
    check_provenance(written["provenance"], quick=False)
    assert written["robots"]["talos"]["solves"] == 2
    report = (results / "REPORT.md").read_text()
    assert written["provenance"]["commit"][:7] in report and "`bench ik`" in report
    before = _digests([full, results / "REPORT.md"])

    runner.run(["ik"], quick=True, options=TINY)
    quick = json.loads((results / "quick" / "ik.json").read_text())
    check_provenance(quick["provenance"], quick=True)
    assert "(quick)" in (results / "quick" / "REPORT.md").read_text()
    assert _digests([full, results / "REPORT.md"]) == before
    assert sorted(p.name for p in results.iterdir()) == ["REPORT.md", "ik.json", "plots",
                                                         "quick"]
    assert _committed() == committed


def test_a_result_that_says_it_is_quick_goes_to_the_quick_directory(results):
    path = common.write_result("mtm_demos", {"demos": {}, "config": {"quick": True}})
    assert path == results / "quick" / "mtm_demos.json"
    assert json.loads(path.read_text())["provenance"]["quick"] is True
    assert not (results / "mtm_demos.json").exists()
    path = common.write_result("mtm_demos", {"demos": {}, "config": {"quick": False}})
    assert path == results / "mtm_demos.json"


def test_the_report_reads_the_full_results_only(results):
    common.write_result("ik", {"robots": {"talos": {"median_ms": 1.0}}}, quick=False)
    common.write_result("collision", {"robots": {"talos": {"full_us": 9.0}}}, quick=True)
    text = runner.write_report().read_text()
    assert "## `bench ik`" in text and "bench collision" not in text
    assert runner.write_report() == results / "REPORT.md"


def test_a_robot_that_does_not_load_fails_the_ik_bench(results, tmp_path):
    profile = tmp_path / "broken" / "profile.yaml"
    profile.parent.mkdir()
    bundled = ROOT / "src" / "taskmatrix" / "robot" / "data" / "g1" / "profile.yaml"
    profile.write_text(bundled.read_text())  # without g1.srdf beside it: what ik once skipped
    from taskmatrix.errors import RobotDescriptionError

    with pytest.raises(RobotDescriptionError, match="g1.srdf"):
        runner.run(["ik"], options={"ik": {"count": 2, "robots": ("talos", str(profile))}})
    assert not results.exists() or not list(results.rglob("*.json"))


# -- the trials' first seed -------------------------------------------------------------------
def test_the_trial_set_starts_at_the_seed_given_and_the_default_is_unchanged():
    from bench import trials

    robots, tasks = ("talos", "g1"), ("reach",)
    quick = trials.trial_set(True, robots=robots, tasks=tasks)
    assert [(k.robot, k.seed, k.feasible) for k in quick] == [
        ("talos", 0, True), ("talos", 0, False), ("g1", 0, True), ("g1", 1, False)]
    moved = trials.trial_set(True, robots=robots, tasks=tasks, seed=40)
    assert [k.seed for k in moved] == [40, 40, 40, 41]
    full = trials.trial_set(robots=("talos",), tasks=tasks, counts=(3, 2), seed=7)
    assert [(k.seed, k.feasible) for k in full] == [(7, True), (8, True), (9, True),
                                                   (7, False), (8, False)]
    assert [k.seed for k in trials.trial_set(robots=("talos",), tasks=tasks,
                                              counts=(2, 1))] == [0, 1, 0]
    from taskmatrix.errors import InputError

    with pytest.raises(InputError, match="--seed"):
        trials.trial_set(seed=-1)


def test_a_trials_run_with_a_seed_records_it_and_the_report_states_it(results):
    """Two trials of TALOS's reach from seed 7: the keys, the config, the provenance and the
    report all say 7."""
    runner.run(["trials"], seed=7, options={"trials": {
        "robots": ("talos",), "tasks": ("reach",), "counts": (1, 1), "workers": 1,
        "progress": False}})
    written = json.loads((results / "trials.json").read_text())
    assert written["config"]["first_seed"] == 7
    assert written["provenance"]["options"]["seed"] == 7
    assert sorted(o["label"] for o in written["outcomes"]) == [
        "talos/reach/7/feasible", "talos/reach/7/infeasible"]
    assert "seeds from 7," in (results / "REPORT.md").read_text()


def test_a_seed_for_a_benchmark_that_takes_none_or_below_0_is_bad_input(results, capsys):
    from taskmatrix.cli import main
    from taskmatrix.errors import InputError

    with pytest.raises(InputError, match="--seed.* ik takes none"):
        runner.run(["ik"], seed=3, options=TINY)
    assert not results.exists()
    assert main(["bench", "trials", "--seed=-2"]) == 2
    err = capsys.readouterr().err
    assert "--seed" in err and "-2" in err and len(err.strip().splitlines()) == 1


# -- the planning benchmark's hard sets -----------------------------------------------------------
def test_the_hard_sets_are_the_same_for_a_seed_and_their_goals_are_free_and_within_limits(
        tmp_path):
    """The Panda's cages and narrow passages, one scene each (5 problems), generated twice
    from one seed: the same files byte for byte and the same problems; every goal within the
    joint limits and free of collision by the independent exact check (not the collision
    skill the generator asked); read back as ``bench planning --moveit`` reads a directory,
    the requests give the same starts and goals. Another seed gives other scenes."""
    import numpy as np
    from bench.hard_problems import generate, moveit_problems
    from bench.naive import IndependentCheck

    def files(root):
        return {p.relative_to(root): p.read_bytes() for p in sorted(root.rglob("*.yaml"))}

    for family in ("cage", "narrow_passage"):
        first = generate("panda", family, 5, 7, tmp_path / "a")
        again = generate("panda", family, 5, 7, tmp_path / "b")
        assert len(first.problems) == 5 and first.scenes == 1
        assert [(p.start_kind, p.start.tobytes(), p.goal.tobytes()) for p in first.problems] \
            == [(p.start_kind, p.start.tobytes(), p.goal.tobytes()) for p in again.problems]
        other = generate("panda", family, 5, 8, tmp_path / "c")
        assert other.problems[0].goal.tobytes() != first.problems[0].goal.tobytes()
    assert files(tmp_path / "a") == files(tmp_path / "b") and files(tmp_path / "a")

    loaded = moveit_problems(tmp_path / "a", {}, lambda robot: None)
    assert len(loaded) == 10
    robot = loaded[0].robot
    by_request = {p.request: p for p in loaded}
    for family in ("cage", "narrow_passage"):
        for p in generate("panda", family, 5, 7, tmp_path / "a").problems:
            read = by_request[p.request]
            g = robot.group(read.group)
            assert np.array_equal(read.state.q[g.q_indices], p.start)
            assert len(read.goals) == 1 and np.array_equal(read.goals[0], p.goal)
            assert np.all(p.goal >= robot.lower[g.q_indices])
            assert np.all(p.goal <= robot.upper[g.q_indices])
            independent = IndependentCheck(robot, read.state)
            q = read.state.q.copy()
            q[g.q_indices] = p.goal
            assert not independent.hit(q), p.request
            assert len(read.state.scene.objects) >= 2  # the boxes are there to collide with


def test_bench_planning_on_a_directory_without_a_moveit_scene_is_bad_input(tmp_path, capsys):
    from taskmatrix.cli import main

    (tmp_path / "request.yaml").write_text("group_name: arm\n")
    assert main(["bench", "planning", "--moveit", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "--moveit" in err and "no MoveIt planning scene" in err
    assert len(err.strip().splitlines()) == 1
    assert main(["bench", "ik", "--moveit", str(tmp_path)]) == 2


def test_bench_planning_on_a_moveit_directory_plans_every_request_with_the_three_planners(
        results, tmp_path):
    """The Panda's cage (one scene, 5 requests) as ``bench planning --moveit DIR`` runs it:
    every request planned by ours, the strong and the naive baseline, every path re-checked,
    written as planning_moveit.json (the benchmark's own planning.json is not written)."""
    from bench.hard_problems import generate

    generate("panda", "cage", 5, 3, tmp_path / "problems")
    runner.run(["planning"], options={"planning": {"moveit": str(tmp_path / "problems")}},
               report=False)
    assert not (results / "planning.json").exists()
    written = json.loads((results / "planning_moveit.json").read_text())
    assert written["provenance"]["options"] == {"moveit": str(tmp_path / "problems")}
    s = written["sets"]["moveit/panda"]
    assert s["problems"] == 5 and s["refused"] == 0
    for name in ("ours", "strong", "naive"):
        f = s["planners"][name]
        assert f["queries"] == 5 and 0 <= f["solved"] <= 5
        assert f["recheck"]["paths"] == sum(r[name]["found"] for r in written["queries"]
                                            ["moveit/panda"])
        assert f["median_ms"] > 0
    assert written["hard"]["problems"] == 5 and "targets" in written


def test_bench_walks_plans_each_walk_with_both_boxes_and_reports_both(results):
    """``bench walks`` on one robot, one walk a scene: both variants plan the same walks (a
    start and goal free, apart), the result holds both figures and the table has a row a
    scene and one for the robot in all."""
    from bench import walks

    runner.run(["walks"], robots=["g1"], options={"walks": {"walks": 1}}, report=False)
    written = json.loads((results / "filtered" / "walks-g1.json").read_text())
    assert list(written["scenes"]["g1"]) == list(walks.SCENES)
    for scene in written["scenes"]["g1"].values():
        (walk,) = scene["walks"]
        assert np.linalg.norm(np.subtract(walk["start"][:2], walk["goal"][:2])) >= 1.5
        for variant in walks.VARIANTS:
            assert walk[variant]["cpu_s"] > 0 and walk[variant]["status"]
    assert written["robots"]["g1"]["queries"] == 3
    table = walks.format_table(written)
    assert len(table.splitlines()) == 1 + len(walks.SCENES) + 1


def test_bench_first_load_times_both_variants_in_fresh_processes(results):
    """``bench first_load`` on the Panda: each variant's first load ran (in its own process,
    an empty cache) and is timed; the result names the robots and the variants."""
    from bench import first_load

    runner.run(["first_load"], robots=["panda"], report=False)
    written = json.loads((results / "filtered" / "first_load-panda.json").read_text())
    assert written["config"]["variants"] == list(first_load.VARIANTS)
    figures = written["robots"]["panda"]
    for variant in first_load.VARIANTS:
        assert figures[f"{variant}_cpu_s"] > 0 and figures[f"{variant}_wall_s"] > 0
    with pytest.raises(RuntimeError, match="first load of no_such_robot"):
        first_load.load_once("no_such_robot", "shipped")


def test_bench_closing_times_both_variants_and_compares_their_closings(results):
    """``bench closing`` on the Panda: both variants ran the searches on a fresh robot, and
    their closings are the same to the bit; the skip is back on afterwards."""
    from bench import closing

    import taskmatrix.skills.pinocchio.grasping as grasping_module

    runner.run(["closing"], robots=["panda"], report=False)
    written = json.loads((results / "filtered" / "closing-panda.json").read_text())
    assert written["config"]["variants"] == list(closing.VARIANTS)
    figures = written["robots"]["panda"]
    for variant in closing.VARIANTS:
        assert figures[f"{variant}_cpu_s"] > 0 and figures[f"{variant}_closings"] > 0
    assert figures["same_closings"] is True
    assert grasping_module.SKIP_HELD_STEPS is True
