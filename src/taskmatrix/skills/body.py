"""What task programs may know of a body, without knowing the robot.

A :class:`Body` names the robot's parts by role (hands ``left``/``right``, ``head``, ``base``,
``torso``), the groups that move them, the resources a task claims to drive them, and the
named postures as values per configuration entry. The robot layer builds it from a profile
(:func:`taskmatrix.skills.pinocchio.make_skills`); another robot stack builds its own.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from taskmatrix.world.angles import joint_difference
from taskmatrix.world.pose import FloatArray


@dataclass(frozen=True)
class HandInfo:
    """A hand by role: the groups of its arm (with torso, when the robot has one) and fingers;
    ``approach_axis`` (unit, in the hand's frame ``hand.<side>``), the way the hand moves in to
    grasp, when it is known (a hand backs off the other way).

    A hand without finger joints (a tool flange, a suction cup, a fixed hand) has an empty
    ``fingers`` group: it reaches, positions and fixates, and cannot grasp.
    """

    side: str
    arm: str
    arm_torso: str
    fingers: str
    open: FloatArray
    closed: FloatArray
    approach_axis: FloatArray | None = None

    @property
    def has_fingers(self) -> bool:
        """Whether the hand has finger joints to grasp with."""
        return bool(np.asarray(self.open).size)


@dataclass(frozen=True)
class Body:
    """The robot as task programs see it.

    Attributes:
        name: the robot's name (for messages only: tasks never branch on it).
        coordinates: one name per configuration entry.
        groups: group name -> indices into the configuration.
        postures: posture name -> (indices, values).
        hands: by side.
        head: the group that aims the view, or None.
        torso: the torso group, or None.
        base: the base group (``base``), or None for a fixed base.
        resources: resource name -> the configuration indices it covers. A task claims
            resources; two running tasks may not claim the same one.
        view_axis: the axis the head looks along, in its view frame (``head.view``).
        velocity_limits: per configuration entry, radians or metres per second.
        continuous: per configuration entry, whether it is a continuous joint's angle
            (unbounded, its limits infinite; compared modulo 2*pi: :meth:`difference`).
        root: the configuration entries of where the robot stands, shape (3,): x, y and the
            heading (the yaw of its front). A planar base's, or a fixed base's placement
            (entries no task drives); None when unknown.
    """

    name: str
    coordinates: tuple[str, ...]
    groups: dict[str, np.ndarray]
    postures: dict[str, tuple[np.ndarray, FloatArray]]
    hands: dict[str, HandInfo]
    head: str | None
    torso: str | None
    base: str | None
    resources: dict[str, np.ndarray] = field(default_factory=dict)
    lower: FloatArray | None = None  # (nq,), joint lower limits
    upper: FloatArray | None = None  # (nq,), joint upper limits
    view_axis: FloatArray | None = None  # (3,), unit, in the head's view frame
    velocity_limits: FloatArray | None = None  # (nq,), per second
    continuous: np.ndarray | None = None  # (nq,), bool: a continuous joint's angle
    root: np.ndarray | None = None  # (3,): x, y, heading entries of the configuration

    def difference(self, a: FloatArray, b: FloatArray, indices: np.ndarray | None = None
                   ) -> FloatArray:
        """``b - a`` for configuration values at ``indices`` (all entries when None), the
        shortest way round for continuous joints.
        """
        mask = self.continuous
        if mask is not None and indices is not None:
            mask = mask[indices]
        return joint_difference(a, b, mask)

    def drawn(self, q: FloatArray, indices: np.ndarray, rng: np.random.Generator
              ) -> FloatArray:
        """A copy of ``q`` with the entries ``indices`` drawn uniformly within the joint
        limits (a continuous joint's in [-pi, pi)): a start for inverse kinematics, which
        from one start converges to one solution (a redundant arm's others need others).
        ``q`` unchanged when the limits are unknown.
        """
        out = np.array(q, dtype=float)
        if self.lower is None or self.upper is None:
            return out
        low, high = self.lower[indices], self.upper[indices]
        out[indices] = rng.uniform(np.where(np.isinf(low), -np.pi, low),
                                   np.where(np.isinf(high), np.pi, high))
        return out

    def heading(self, q: FloatArray) -> float:
        """Radians: the yaw of the robot's front at ``q`` (0 when :attr:`root` is None)."""
        return 0.0 if self.root is None else float(np.asarray(q)[self.root[2]])

    def group_indices(self, group: str) -> np.ndarray:
        """Indices of ``group`` in the configuration (several groups joined by ``+``, as the
        planner names a plan of several: their indices in that order, each once); KeyError
        names the known groups.
        """
        if "+" in group:
            parts = [self.group_indices(g) for g in group.split("+")]
            return np.array(list(dict.fromkeys(int(i) for part in parts for i in part)),
                            dtype=int)
        if group not in self.groups:
            raise KeyError(f"no group '{group}' on {self.name}; known: "
                           f"{', '.join(sorted(self.groups))}")
        return self.groups[group]

    def resources_of(self, group: str) -> frozenset[str]:
        """The resources a motion of ``group`` needs."""
        idx = set(self.group_indices(group).tolist())
        return frozenset(r for r, cover in self.resources.items() if idx & set(cover.tolist()))
