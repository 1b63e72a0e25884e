"""Where our planner's time goes on a hard family: cProfile of a few of its queries.

``python -m bench.profile_planning [ROBOT] [FAMILY] [N]`` (default ``talos shelf 5``)
generates the family's problems as ``bench planning`` does (seed
:data:`bench.planning.SEED`, into a temporary directory), sets up the world's checker as a
task's first plan would (not profiled), and profiles :class:`OmplPlanner.plan` on the first
``N`` of them; it prints each query's processor milliseconds and the functions by their own
time and by cumulative time. The profiler slows the Python parts more than the compiled
ones, and a query can run out of its 1 s budget under it that does not without it.
"""

from __future__ import annotations

import cProfile
import io
import pstats
import sys
import tempfile
import time
from pathlib import Path

from bench.hard_problems import generate, moveit_problems
from bench.planning import BUDGET, SEED, _Bench


def main(argv: list[str]) -> None:
    """Profile ``N`` queries of ``ROBOT``'s ``FAMILY`` (see the module's docstring)."""
    robot, family, n = (argv + ["talos", "shelf", "5"][len(argv):])[:3]
    with tempfile.TemporaryDirectory() as tmp:
        generate(robot, family, int(n), SEED, Path(tmp))
        problems = moveit_problems(Path(tmp), {}, lambda r: None)[: int(n)]
        bench = _Bench()
        planner = bench.planner(problems[0].robot)
        for p in problems:
            planner._checker(p.state, p.robot.group(p.group), True, p.ignore)
        profile = cProfile.Profile(time.process_time)
        profile.enable()
        plans = [planner.plan(p.state, p.group, p.goals, time_budget=BUDGET, ignore=p.ignore)
                 for p in problems]
        profile.disable()
    print(f"{robot} {family}: {len(plans)} queries, processor ms "
          f"{[round(1000 * x.processor_time) for x in plans]}, solved {[x.ok for x in plans]}")
    for order in ("tottime", "cumtime"):
        out = io.StringIO()
        pstats.Stats(profile, stream=out).sort_stats(order).print_stats(20)
        print(out.getvalue())


if __name__ == "__main__":
    main(sys.argv[1:])
