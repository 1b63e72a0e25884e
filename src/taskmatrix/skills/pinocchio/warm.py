"""Fill the collision caches of the bundled robots before anything else needs them.

``python -m taskmatrix.skills.pinocchio.warm [ROBOT ...]`` loads each robot (all bundled ones
by default) into the living room and runs its fast collision check once for the whole robot
and for each arm group, which fits its sphere trees and pair tables and caches them under
``~/.cache/taskmatrix`` (``$TASKMATRIX_CACHE``), and compiles the fast check's kernels
(:mod:`.fast_kernels`, into numba's cache). Then the test suite's parallel workers read the
caches instead of fitting the same robots, and compiling the same kernels, side by side. It
prints one line per robot.
"""

from __future__ import annotations

import sys
import time
import warnings
from collections.abc import Sequence

from taskmatrix.bundled import examples_dir
from taskmatrix.robot.model import bundled_robots, load_robot
from taskmatrix.skills.pinocchio import make_skills
from taskmatrix.skills.pinocchio.world import initial_state
from taskmatrix.world.scene import load_scene

LIVING_ROOM = examples_dir("scenes") / "living_room.yaml"


def warm(robots: Sequence[str]) -> None:
    """Fit and cache the collision models of ``robots``."""
    scene = load_scene(LIVING_ROOM)
    for name in robots:
        t0 = time.perf_counter()
        robot = load_robot(name)
        skills = make_skills(robot)
        state = initial_state(robot, scene)
        groups = [None, *(h.arm_torso for h in skills.body.hands.values())]
        for group in groups:
            skills.collision.checker(state, group=group).in_collision(state.q)
        print(f"{name}: collision caches ready in {time.perf_counter() - t0:.1f} s",
              flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: the robots named, or every bundled one."""
    warnings.simplefilter("ignore", UserWarning)
    names = list(argv if argv is not None else sys.argv[1:]) or bundled_robots()
    warm(names)
    return 0


if __name__ == "__main__":
    sys.exit(main())
