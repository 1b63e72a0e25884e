"""Angles of continuous joints: one unbounded angle a joint, compared modulo 2*pi.

A continuous joint (a revolute joint without limits, as a forearm roll or a wheel) is one
configuration entry, its angle in radians, like any revolute joint; the angle is not
wrapped, so a motion that turns it twice round ends 4*pi further. Two configurations are
compared by :func:`joint_difference`, which takes the shortest way round for the entries
marked continuous, and a path is made continuous (each step the shortest way round) by
:func:`unwrap_path`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from taskmatrix.world.pose import FloatArray

BoolArray = NDArray[np.bool_]


def wrap_angle(x: FloatArray) -> FloatArray:
    """``x`` (radians, any shape) wrapped into [-pi, pi)."""
    return np.asarray((np.asarray(x, dtype=float) + np.pi) % (2 * np.pi) - np.pi)


def joint_difference(a: FloatArray, b: FloatArray, continuous: BoolArray | None) -> FloatArray:
    """``b - a`` per entry; for the entries where ``continuous`` is True, wrapped into
    [-pi, pi) (the shortest way round). ``continuous`` None: no entry is continuous.
    """
    d = np.asarray(b, dtype=float) - np.asarray(a, dtype=float)
    if continuous is None or not np.any(continuous):
        return d
    return np.where(continuous, wrap_angle(d), d)


def nearest_equivalent(x: FloatArray, reference: FloatArray, continuous: BoolArray | None
                       ) -> FloatArray:
    """``x`` with its continuous entries moved by whole turns to within pi of ``reference``
    (the other entries as they are).
    """
    x = np.asarray(x, dtype=float)
    if continuous is None or not np.any(continuous):
        return x
    ref = np.asarray(reference, dtype=float)
    return np.where(continuous, ref + wrap_angle(x - ref), x)


def unwrap_path(path: FloatArray, continuous: BoolArray | None) -> FloatArray:
    """A path (N, k) whose continuous entries step the shortest way round from its first
    row on: each row is the nearest equivalent of itself to the row before.
    """
    out = np.array(path, dtype=float)
    if continuous is None or not np.any(continuous) or len(out) < 2:
        return out
    mask = np.asarray(continuous, dtype=bool)
    steps = wrap_angle(np.diff(out[:, mask], axis=0))
    out[1:, mask] = out[0, mask] + np.cumsum(steps, axis=0)
    return out
