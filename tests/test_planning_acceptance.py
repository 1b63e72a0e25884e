"""The planner's acceptance: on every bundled robot, at least 99 % of 200 feasible queries are
solved within 1 s of processor time, collision-free (see
:func:`planning_acceptance.acceptance`).

Each robot's queries run in a fresh process: OMPL takes one seed a process, so a run in a
test worker would draw from wherever the tests before it left OMPL's generator, and its
outcome would depend on which files that worker happened to run first. "Within 1 s" is the
planner's processor time, the clock its budget runs on: the verdict does not depend on what
else the machine runs (the wall-clock times are printed).
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import HANG_S, loadable_robots
from planning_acceptance import QUERIES, UNPROVEN_AT_MOST

SCRIPT = Path(__file__).parent / "planning_acceptance.py"


@pytest.mark.slow
@pytest.mark.parametrize("name", loadable_robots())
def test_200_feasible_queries_are_solved_and_collision_free(name):
    run = subprocess.run([sys.executable, str(SCRIPT), name], capture_output=True, text=True,
                         timeout=HANG_S)
    assert run.returncode == 0, run.stderr[-3000:]
    out = json.loads(run.stdout.strip().splitlines()[-1])
    rate = out["solved"] / max(out["queries"], 1)
    print(f"{name} {out['group']}: solved {out['solved']}/{out['queries']} ({rate:.3f}), "
          f"median {out['median_ms']:.1f} ms, p95 {out['p95_ms']:.1f} ms of processor time "
          f"(wall: median {out['wall_median_ms']:.1f} ms, p95 {out['wall_p95_ms']:.1f} ms), "
          f"collisions on re-check {out['collisions']}, goals not shown reachable "
          f"{out['unproven']}")
    assert out["measured"], "the planner measures its processor time"
    assert out["ends_ok"], "a path starts at the start and ends at its goal"
    assert out["queries"] == QUERIES
    assert len(out["unproven"]) <= UNPROVEN_AT_MOST, f"goals no long search reached: " \
        f"{out['unproven']}"
    assert out["collisions"] == 0
    assert rate >= 0.99
