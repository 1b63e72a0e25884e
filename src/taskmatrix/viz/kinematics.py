"""The robot's kinematic tree as plain data, for forward kinematics outside Pinocchio.

The HTML replay computes link poses in the browser from the recorded configurations, which
are far smaller than per-tick poses. :func:`joint_chain` writes the tree as a list of joints
(parent, placement, and elementary motions: a rotation about or a translation along an axis,
by one configuration entry); :func:`forward` is the reference implementation of what the
page's JavaScript does, checked against Pinocchio by the tests.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from taskmatrix.errors import RobotDescriptionError

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


def _motions(joint: Any) -> list[dict[str, Any]]:
    """Elementary motions of a Pinocchio joint model: kind ``R`` or ``P``, axis, q index."""
    name = joint.shortname()
    q = int(joint.idx_q)
    if name == "JointModelComposite":
        composite = joint.extract()
        out = []
        for sub, placement in zip(composite.joints, composite.jointPlacements, strict=True):
            for m in _motions(sub):
                m["q"] = q + (m["q"] - int(sub.idx_q))
                if not np.allclose(placement.homogeneous, np.eye(4)):
                    m["placement"] = placement.homogeneous.reshape(-1).tolist()
                out.append(m)
                q += 1
        return out
    for prefix, kind in (("JointModelR", "R"), ("JointModelP", "P")):
        if name.startswith(prefix) and name[len(prefix):] in _AXES:
            return [{"kind": kind, "axis": list(_AXES[name[len(prefix):]]), "q": q}]
    if name in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        axis = np.asarray(joint.extract().axis, dtype=float).reshape(3)
        return [{"kind": "R" if "Revolute" in name else "P", "axis": axis.tolist(), "q": q}]
    raise RobotDescriptionError(f"joint type {name} cannot be drawn in the HTML replay")


def joint_chain(model: Any) -> list[dict[str, Any]]:
    """One entry per Pinocchio joint (index 0, the universe, included): ``parent``,
    ``placement`` (16 numbers, row-major ``T_parent_joint``) and ``motions``.
    """
    chain: list[dict[str, Any]] = [{"parent": -1, "placement": np.eye(4).reshape(-1).tolist(),
                                    "motions": []}]
    for j in range(1, model.njoints):
        chain.append({"parent": int(model.parents[j]),
                      "placement": model.jointPlacements[j].homogeneous.reshape(-1).tolist(),
                      "motions": _motions(model.joints[j])})
    return chain


def _motion_matrix(kind: str, axis: np.ndarray, value: float) -> np.ndarray:
    T = np.eye(4)
    if kind == "P":
        T[:3, 3] = axis * value
        return T
    x, y, z = axis / np.linalg.norm(axis)
    c, s = np.cos(value), np.sin(value)
    C = 1 - c
    T[:3, :3] = [[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
                 [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
                 [z * x * C - y * s, z * y * C + x * s, c + z * z * C]]
    return T


def forward(chain: list[dict[str, Any]], q: np.ndarray) -> np.ndarray:
    """World poses of every joint, shape (njoints, 4, 4), for configuration ``q`` (nq,)."""
    out = np.zeros((len(chain), 4, 4))
    out[0] = np.eye(4)
    for j in range(1, len(chain)):
        joint = chain[j]
        M = out[joint["parent"]] @ np.asarray(joint["placement"]).reshape(4, 4)
        for m in joint["motions"]:
            if "placement" in m:
                M = M @ np.asarray(m["placement"]).reshape(4, 4)
            M = M @ _motion_matrix(m["kind"], np.asarray(m["axis"], dtype=float),
                                   float(q[m["q"]]))
        out[j] = M
    return out
