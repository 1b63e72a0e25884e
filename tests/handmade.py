"""A handmade world for tick-by-tick tests: a five-coordinate body, no robot model, and
``count``, a program that completes after N ticks (or fails at step K, with a kind of failure)
and records its hooks.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from taskmatrix.failures import FailureKind
from taskmatrix.runtime.executor import Executor
from taskmatrix.skills.body import Body
from taskmatrix.tasks import Done, Fail, Parameter, TaskProgram
from taskmatrix.world.state import WorldState


class Count(TaskProgram):
    """Completes after ``ticks`` steps (never, when None); records its hooks."""

    task_name = "count"
    plans = True  # with ``plans``, it says planning-started
    parameters = {
        "ticks": Parameter((int, type(None)), default=None, help="steps to take"),
        "claims": Parameter((list,), default=[], help="resources"),
        "plans": Parameter((bool,), default=False, help="send planning-started"),
        "fail_at": Parameter((int,), default=-1, help="fail at this step"),
        "fail_kind": Parameter((str,), default="internal", choices=tuple(FailureKind),
                               help="the kind of that failure"),
    }

    def __init__(self, name=None, **params):
        super().__init__(name, **params)
        self.calls: list[str] = []
        self.steps = 0

    def resources(self, ctx):
        return frozenset(self.params["claims"])

    def on_start(self, ctx):
        self.calls.append(f"start@{ctx.time:.2f}")
        if self.params["plans"]:
            ctx.planning_started(self)
        return Done({"steps": 0}) if self.params["ticks"] == 0 else None

    def on_step(self, ctx):
        self.steps += 1
        self.calls.append(f"step@{ctx.time:.2f}")
        if self.steps == self.params["fail_at"]:
            return Fail(self.params["fail_kind"], f"it failed at step {self.steps}")
        if self.params["ticks"] is not None and self.steps >= self.params["ticks"]:
            return Done({"steps": self.steps})
        return None

    def on_stop(self, ctx):
        self.calls.append(f"stop@{ctx.time:.2f}")


def make_executor(scene) -> Executor:
    """An executor on a handmade body; ``executor.heard`` collects every message."""
    coordinates = ("base_x", "base_y", "base_yaw", "arm", "neck")
    body = Body("handmade", coordinates, {"base": np.array([0, 1, 2]), "arm": np.array([3]),
                                          "head": np.array([4])},
                {}, {}, head="head", torso=None, base="base",
                resources={"base": np.array([0, 1, 2]), "right_arm": np.array([3]),
                           "head": np.array([4])})
    state = WorldState(scene=scene, q=np.zeros(len(coordinates)), coordinate_names=coordinates,
                       object_poses={n: o.pose for n, o in scene.objects.items()})
    skills = SimpleNamespace(kinematics=SimpleNamespace(update=lambda state: None))
    ex = Executor(state, body, skills, dt=0.01)
    ex.heard = []  # type: ignore[attr-defined]
    ex.listeners.append(lambda m: ex.heard.append(m))  # type: ignore[attr-defined]
    return ex


def kinds(messages) -> list[tuple[str, str, float]]:
    """(kind, source, time) of each message."""
    return [(m.kind, m.source, round(m.time, 6)) for m in messages]
