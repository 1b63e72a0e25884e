"""A robot's first load on a new machine: with the package's fitted collision models, and
without them.

Per bundled robot, in a fresh process with an empty user cache (``$TASKMATRIX_CACHE`` a new
temporary directory), the wall and processor seconds of ``python -m
taskmatrix.skills.pinocchio.warm ROBOT`` (load the robot, make its skills, check the living
room once for the whole robot and for each arm group: what a first demo does before it
moves), two ways:

- ``shipped`` (ours): the fits shipped in the package are read;
- ``fitted`` (the baseline): they are not, so every mesh is fitted and every close pair
  tabulated: the first load before the fits shipped, and a robot of the user's own today.

Both include starting Python and importing the libraries (about 3 s). ``--quick``: the Panda
and Baxter. ``taskmatrix bench first_load`` (by name only: a full run fits every robot, about
8 min).
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time
from typing import Any

from bench.common import per_robot, per_variant
from taskmatrix.robot.model import bundled_robots

QUICK_ROBOTS = ("panda", "baxter")
CHILD = ("import sys; from taskmatrix.skills.pinocchio import spheres, warm; "
         "spheres.read_shipped(sys.argv[2] == 'shipped'); warm.main([sys.argv[1]])")
VARIANTS = ("shipped", "fitted")


def load_once(robot: str, variant: str) -> dict[str, float]:
    """Wall and processor seconds of one first load of ``robot`` in a fresh process."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "TASKMATRIX_CACHE": cache}
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        done = subprocess.run([sys.executable, "-c", CHILD, robot, variant], env=env,
                              capture_output=True, text=True)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if done.returncode != 0:
            raise RuntimeError(f"first load of {robot} ({variant}) failed: "
                               f"{done.stderr.strip()[-500:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"wall_s": wall, "cpu_s": cpu}


def bench_robot(robot: str) -> dict[str, Any]:
    """Both variants' figures for one robot, and the baseline's over ours (processor time)."""
    out = per_variant(VARIANTS, lambda variant: load_once(robot, variant))
    out["fitted/shipped_cpu"] = out["fitted_cpu_s"] / out["shipped_cpu_s"]
    return out


def run(quick: bool = False, robots: tuple[str, ...] | None = None) -> dict[str, Any]:
    """The benchmark on ``robots`` (every bundled robot; the Panda and Baxter when quick)."""
    names = tuple(robots or (QUICK_ROBOTS if quick else bundled_robots()))
    return {"robots": per_robot(names, bench_robot),
            "config": {"quick": quick, "robots": list(names), "variants": list(VARIANTS)}}
