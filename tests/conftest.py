import os
import warnings
from pathlib import Path

import pytest

warnings.filterwarnings("ignore", message=".*package dir.*", category=UserWarning)

pytest_plugins = ("pytester", "skips_in_ci")  # under CI, a skipped test fails the run

# The command line charges planning to the simulated clock by default (its processor time, so
# a run's outcome could depend on the machine's load): the tests' runs, in this process and
# in the subprocesses they start, plan for free. The tests of charged planning ask for it.
os.environ["TASKMATRIX_PLANNING_TIME"] = "free"

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"

HANG_S = 600.0
"""Seconds a test waits for something outside its own process (a subprocess, a server, a
thread) before it calls it hung: a bound for a hang, never for speed (what takes seconds on
a quiet machine takes many times that on a busy one)."""


@pytest.fixture(scope="session")
def living_room_path() -> Path:
    return EXAMPLES / "scenes" / "living_room.yaml"


def loadable_robots() -> list[str]:
    """Bundled robots (all of them: a bundled robot that fails to load fails the test)."""
    from taskmatrix.robot.model import bundled_robots

    return bundled_robots()
