"""The Python API: put a robot in a scene, run a task program on it."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from taskmatrix.bundled import example_names, file_or_example
from taskmatrix.errors import SceneError
from taskmatrix.runtime.executor import Executor, RunResult
from taskmatrix.tasks.base import TaskProgram
from taskmatrix.world.state import WorldState


def scene_path(name_or_path: str) -> Path:
    """A scene file from a path, or the name of a bundled example scene (``living_room``)."""
    found = file_or_example("scenes", name_or_path)
    if found is not None:
        return found
    known = ", ".join(example_names("scenes"))
    raise SceneError(f"no scene file '{name_or_path}'; example scenes: {known}")


@dataclass
class World:
    """A robot in a scene: the world state, the robot's skill set, and where it stands.

    ``standing`` (from :meth:`load`) is a
    :class:`~taskmatrix.skills.pinocchio.placement.Standing`: the scene's spot for the
    robot and the one it took (the nearest collision-free one, when the scene's was in
    collision), or None for a world put together by hand.
    """

    state: WorldState
    skills: Any  # a SkillSet
    standing: Any = None

    @staticmethod
    def load(robot: str, scene: str, *, seed: int = 0) -> World:
        """Load a bundled robot (or a profile path) into a scene file (or example name).

        The scene is checked as ``taskmatrix check`` checks it: a field that is wrong, or
        things that overlap, float or stand outside its bounds, are a ``SceneError``.
        """
        from taskmatrix.robot.model import load_robot
        from taskmatrix.skills.pinocchio import make_skills
        from taskmatrix.skills.pinocchio.scene_check import load_checked_scene
        from taskmatrix.skills.pinocchio.world import place

        r = load_robot(robot)
        state, standing = place(r, load_checked_scene(scene_path(scene)))
        return World(state, make_skills(r, seed=seed), standing)


def run(program: TaskProgram, world: World, *, dt: float = 0.01, max_time: float = 120.0,
        record: bool = True) -> RunResult:
    """Run ``program`` in ``world`` (its state changes in place) until it ends.

    Returns a :class:`~taskmatrix.runtime.executor.RunResult`: status, reason, the kind of
    the failure, the messages, the trace and per-task durations.
    """
    executor = Executor(world.state, world.skills.body, world.skills, dt=dt, record=record)
    return executor.run(program, max_time=max_time)
