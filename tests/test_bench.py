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
