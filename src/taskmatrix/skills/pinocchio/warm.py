"""Fill the collision caches of the bundled robots before anything else needs them.

``python -m taskmatrix.skills.pinocchio.warm [ROBOT ...]`` loads each robot (all bundled ones
by default) into the living room and runs its fast collision check once for the whole robot
and for each arm group, which fits its sphere trees and pair tables and caches them under
``~/.cache/taskmatrix`` (``$TASKMATRIX_CACHE``), and compiles the fast check's kernels and
the finger closing's (:mod:`.fast_kernels`, into numba's cache). Then the test suite's
parallel workers read the caches instead of fitting the same robots, and compiling the same
kernels, side by side. It prints one line per robot.

``--ship`` fits the robots afresh, into the package's shipped copy
(:data:`~taskmatrix.skills.pinocchio.spheres.SHIPPED`), which it replaces: run it after a
change to the fitting, the trees, the pair tables or a bundled robot's meshes
(``tests/test_collision.py`` says when the copy is stale).
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
import time
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from taskmatrix.bundled import examples_dir
from taskmatrix.robot.model import bundled_robots, load_robot
from taskmatrix.skills.pinocchio import make_skills
from taskmatrix.skills.pinocchio.fast_kernels import near_bodies
from taskmatrix.skills.pinocchio.spheres import SHIPPED, read_shipped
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
    near_bodies(np.zeros(3), 0.0, np.zeros((1, 21)), np.zeros(1, dtype=np.int64))


def ship(robots: Sequence[str]) -> None:
    """Fit ``robots`` afresh (ignoring every cache) and make that the shipped copy."""
    saved = os.environ.get("TASKMATRIX_CACHE")
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["TASKMATRIX_CACHE"] = tmp
        read_shipped(False)
        try:
            warm(robots)
        finally:
            read_shipped(True)
            if saved is None:
                del os.environ["TASKMATRIX_CACHE"]
            else:
                os.environ["TASKMATRIX_CACHE"] = saved
        fresh = Path(tmp) / "spheres"
        staged = SHIPPED.with_name(SHIPPED.name + ".new")
        shutil.rmtree(staged, ignore_errors=True)
        for kind in ("*.npz", "trees/*.npz", "pairs/*.npz"):
            for path in fresh.glob(kind):
                target = staged / path.relative_to(fresh)
                target.parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(path, target)
        shutil.rmtree(SHIPPED, ignore_errors=True)
        staged.rename(SHIPPED)
    n = sum(1 for _ in SHIPPED.rglob("*.npz"))
    print(f"{SHIPPED}: {n} files", flush=True)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point: the robots named, or every bundled one; ``--ship`` to write the shipped
    copy (of every bundled robot: it replaces the whole copy).
    """
    warnings.simplefilter("ignore", UserWarning)
    args = list(argv if argv is not None else sys.argv[1:])
    if "--ship" in args:
        if len(args) > 1:
            print("warm: --ship fits every bundled robot; it takes no robot names",
                  file=sys.stderr)
            return 2
        ship(bundled_robots())
        return 0
    warm(args or bundled_robots())
    return 0


if __name__ == "__main__":
    sys.exit(main())
