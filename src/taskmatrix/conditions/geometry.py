"""World-state geometry the conditions share: bounding boxes and reference points."""

from __future__ import annotations

import numpy as np

from taskmatrix.errors import SceneError
from taskmatrix.world.pose import FloatArray
from taskmatrix.world.state import WorldState


def object_box(state: WorldState, name: str) -> tuple[FloatArray, FloatArray]:
    """World bounding box (min (3,), max (3,)) of object ``name`` at its current pose."""
    obj = state.scene.object(name)
    return obj.aabb(state.pose(name))


def reference_point(state: WorldState, ref: str) -> FloatArray:
    """A world point: an object's origin (``ball``) or a task frame (``vacuum.nozzle``)."""
    name, _, frame = ref.partition(".")
    T = state.pose(name)
    if frame:
        T = T @ state.scene.object(name).frame(frame)
    return np.asarray(T.translation)


def box_gap(a: tuple[FloatArray, FloatArray], b: tuple[FloatArray, FloatArray]) -> float:
    """The distance between two axis-aligned boxes (0 when they overlap)."""
    gap = np.maximum(0.0, np.maximum(a[0] - b[1], b[0] - a[1]))
    return float(np.linalg.norm(gap))


def unknown(name: str) -> SceneError:
    """The error for a condition naming an object the scene lacks."""
    return SceneError(f"a condition names object '{name}', which is not in the scene")
