"""The last centimetres of a reach: the hand moving straight in along its approach.

A grasp candidate (the grasp skill's) gives the grasp pose of a hand and its pre-grasp pose,
backed off along the approach. The reach plans a collision-free path to the pre-grasp with
the object in the check, then moves the hand straight in: only for that straight line is the
object left out of the check, since the fingers (and a hand's safety envelope) come to touch
it. :func:`find_approach` finds such a line, robot-independently, through the kinematics and
collision skills:

1. backing the hand out of the candidate's grasp configuration along the approach, in steps
   of :data:`STEP` (inverse kinematics from each waypoint to the next), first with the arm
   alone, then with the torso too;
2. failing that, from pre-grasp configurations that inverse kinematics finds from the
   candidate's configuration (the arm alone, then with the torso; :data:`PREGRASP_SEEDS`
   seeds of :data:`PREGRASP_RESTARTS` random restarts each), moving the hand straight in
   from each, the arm alone first;
3. failing that, backing out of other arm configurations with the hand at the grasp pose:
   inverse kinematics from :data:`GRASP_STARTS` arm configurations drawn within the joint
   limits (from one start it converges to one solution; a redundant arm's others put the
   elbow elsewhere: Baxter's, out of the collision spheres about its head that the first
   one's way out passed through).

A line is kept when every waypoint moves no joint by more than :data:`MAX_JOINT_STEP`
(the line is continuous in joint space), the pre-grasp configuration is free of collision
with the object in the check, the whole line (sampled every :data:`RESOLUTION`) is free of
collision with the object left out (the fingers may brush it on the way in), and at the
grasp the robot touches the object with no link other than those that touch it in the
candidate's own configuration (which the grasp skill accepted: the hand there is at the same
pose, but the arm may not be).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from taskmatrix.skills.grasp_types import GraspCandidate
from taskmatrix.skills.interfaces import ConfigurationChecker
from taskmatrix.skills.types import PoseTarget
from taskmatrix.tasks.base import TaskContext
from taskmatrix.world.pose import FloatArray, Pose
from taskmatrix.world.state import WorldState

STEP = 0.01
"""Metres between the hand's waypoints along the straight line."""
MAX_JOINT_STEP = 0.25
"""Radians (or metres): the most a joint may move between two waypoints of the line."""
RESOLUTION = 0.01
"""Radians (or metres), max-norm: how densely the line is checked for collision."""
PREGRASP_SEEDS = 4
"""Seeds of inverse kinematics tried for a pre-grasp configuration."""
PREGRASP_RESTARTS = 10
"""Random restarts of inverse kinematics per seed."""
GRASP_STARTS = 8
"""Arm configurations drawn within the limits to start inverse kinematics at the grasp pose
from, when no line from the candidate's configuration or a pre-grasp is clear."""
GRASP_RESTARTS = 2
"""Random restarts of inverse kinematics per drawn start."""


@dataclass(frozen=True)
class Approach:
    """A straight approach of a hand, in joint space.

    Attributes:
        object: the object approached (left out of the collision check of the line).
        group: the group that moves (the hand's arm with the torso).
        path: shape (N, k), the group's values along the line, pre-grasp first, grasp last
            (radians or metres).
        q_pregrasp: shape (nq,), the full configuration at the pre-grasp.
        q_grasp: shape (nq,), the full configuration at the grasp.
    """

    object: str
    group: str
    path: FloatArray
    q_pregrasp: FloatArray
    q_grasp: FloatArray


def hand_line(ctx: TaskContext, side: str, T_world_from: Pose, T_world_to: Pose,
              q_start: FloatArray, *, use_torso: bool) -> list[FloatArray] | None:
    """Full configurations (each (nq,)) moving ``side``'s grasp frame straight from
    ``T_world_from`` (where ``q_start`` has it) to ``T_world_to`` at a constant orientation
    (``T_world_to``'s), one waypoint every :data:`STEP` metres; None when inverse
    kinematics loses the line or a joint jumps.
    """
    start = np.asarray(T_world_from.translation)
    end = np.asarray(T_world_to.translation)
    steps = max(1, int(np.ceil(float(np.linalg.norm(end - start)) / STEP)))
    q = np.array(q_start, dtype=float)
    out = [q]
    for k in range(1, steps + 1):
        point = start + (k / steps) * (end - start)
        res = ctx.skills.kinematics.solve(side, PoseTarget(Pose(T_world_to.rotation, point)),
                                          q, use_torso=use_torso, max_restarts=0)
        if not res.ok or float(np.max(np.abs(res.q - q))) > MAX_JOINT_STEP:
            return None
        q = np.array(res.q, dtype=float)
        out.append(q)
    return out


class _Checks:
    """The collision checks of an approach in one world (the base where it stands)."""

    def __init__(self, ctx: TaskContext, state: WorldState, group: str, obj: str) -> None:
        self.obj = obj
        collision = ctx.skills.collision
        self.full: ConfigurationChecker = collision.checker(state)
        self.without: ConfigurationChecker = collision.checker(state, group=group, ignore=[obj])
        self.indices = ctx.body.group_indices(group)

    def touching(self, q: FloatArray) -> set[tuple[str, str]]:
        """The pairs (robot link, object) in contact at ``q`` (the exact check)."""
        return {(c.first, c.second) for c in self.full.report(q).contacts
                if self.obj in (c.first, c.second)}

    def free(self, q: FloatArray) -> bool:
        """Free of collision with everything, the object included."""
        return not (self.full.in_collision(q) and self.full.exact_in_collision(q))

    def line_problem(self, line: list[FloatArray], allowed: set[tuple[str, str]]) -> str | None:
        """Why the straight line is not clear, or None; ``allowed``: the contacts with the
        object it may make.
        """
        if not self.free(line[0]):
            pairs = ", ".join(f"{c.first} ~ {c.second}"
                              for c in self.full.report(line[0]).contacts[:2])
            return f"the pre-grasp configuration is in collision ({pairs})"
        extra = self.touching(line[-1]) - allowed
        if extra:
            first = sorted(extra)[0]
            return f"at the grasp, {first[0]} touches {first[1]}"
        path = np.array([q[self.indices] for q in line])
        samples = [path[0]]
        for a, b in zip(path[:-1], path[1:], strict=True):
            n = max(1, int(np.ceil(float(np.max(np.abs(b - a))) / RESOLUTION)))
            samples.extend(a + (b - a) * (i / n) for i in range(1, n + 1))
        qs = np.repeat(np.asarray(line[0])[None], len(samples), axis=0)
        qs[:, self.indices] = np.asarray(samples)
        for i in np.flatnonzero(self.without.in_collision_batch(qs)):
            if self.without.exact_in_collision(qs[i]):
                pairs = ", ".join(f"{c.first} ~ {c.second}"
                                  for c in self.without.report(qs[i]).contacts[:2])
                return f"the straight approach collides ({pairs})"
        return None


def find_approach(ctx: TaskContext, state: WorldState, group: str, candidate: GraspCandidate,
                  *, use_base: bool = False) -> Approach | str:
    """A clear straight approach to ``candidate``, or why there is none.

    ``group`` is the hand's arm with the torso, the only joints that move along the line.
    Without ``use_base`` the base stays where ``state`` has it; with it, the approach
    stands where the candidate's configuration puts the base, or where inverse kinematics
    (base included) puts it for the pre-grasp: the reach walks there first.
    """
    side = candidate.side
    idx = ctx.body.group_indices(group)
    base = (ctx.body.group_indices(ctx.body.base) if use_base and ctx.body.base is not None
            else np.zeros(0, dtype=int))
    moving = np.concatenate([idx, base]).astype(int)
    q_grasp = np.array(state.q, dtype=float)
    q_grasp[moving] = np.asarray(candidate.q)[moving]
    checks: dict[bytes, _Checks] = {}

    def checks_at(q: FloatArray) -> _Checks:
        """The checks with the base where ``q`` has it (and the rest as in ``state``)."""
        key = np.asarray(q)[base].tobytes()
        if key not in checks:
            there = state.copy()
            there.q = np.array(q, dtype=float)
            checks[key] = _Checks(ctx, there, group, candidate.object)
        return checks[key]

    allowed = checks_at(q_grasp).touching(q_grasp)
    reasons: list[str] = []

    def accept(line: list[FloatArray] | None, how: str) -> Approach | None:
        if line is None:
            reasons.append(f"{how}: inverse kinematics loses the straight line")
            return None
        problem = checks_at(line[0]).line_problem(line, allowed)
        if problem is not None:
            reasons.append(f"{how}: {problem}")
            return None
        path = np.array([q[idx] for q in line])
        return Approach(candidate.object, group, path, line[0], line[-1])

    def back_out(q: FloatArray, how: str, use_torso: bool) -> Approach | None:
        """The hand backed straight out of the grasp from ``q``, as an approach in."""
        back = hand_line(ctx, side, candidate.T_world_grasp, candidate.T_world_pregrasp, q,
                         use_torso=use_torso)
        return accept(back[::-1] if back is not None else None, how)

    for use_torso in (False, True):
        found = back_out(q_grasp, f"backing out{' with the torso' if use_torso else ''}",
                         use_torso)
        if found is not None:
            return found
    target = PoseTarget(candidate.T_world_pregrasp)
    tried: list[FloatArray] = []
    for torso in (False, True):
        for seed in range(PREGRASP_SEEDS):
            how = f"pre-grasp ({'arm and torso' if torso else 'arm'}, seed {seed})"
            res = ctx.skills.kinematics.solve(side, target, q_grasp, use_torso=torso,
                                              use_base=use_base, seed=seed,
                                              max_restarts=PREGRASP_RESTARTS)
            if not res.ok:
                reasons.append(f"{how}: {res.reason}")
                continue
            if any(float(np.max(np.abs(res.q - q))) < 1e-6 for q in tried):
                continue  # the seed changes only the restarts: the same solution again
            tried.append(np.asarray(res.q))
            if not checks_at(res.q).free(res.q):
                reasons.append(f"{how}: in collision")
                continue
            for use_torso in (False, True):
                line = hand_line(ctx, side, candidate.T_world_pregrasp,
                                 candidate.T_world_grasp, res.q, use_torso=use_torso)
                found = accept(line, f"in from a {how}"
                                     f"{', moving the torso' if use_torso else ''}")
                if found is not None:
                    return found
    # other arm configurations at the grasp: inverse kinematics converges to one solution
    # from one start, so a redundant arm's others (its elbow elsewhere: clear of a head
    # that the first one's way out passes through) need starts of their own
    arm = ctx.body.hands[side].arm
    arm_idx = ctx.body.group_indices(arm)
    rng = np.random.default_rng(0)
    grasp_target = PoseTarget(candidate.T_world_grasp)
    others: list[FloatArray] = [q_grasp]
    for k in range(GRASP_STARTS):
        start = ctx.body.drawn(q_grasp, arm_idx, rng)
        res = ctx.skills.kinematics.solve(side, grasp_target, start, use_torso=False,
                                          seed=k, max_restarts=GRASP_RESTARTS)
        if not res.ok:
            continue
        q_other = np.array(q_grasp, dtype=float)
        q_other[arm_idx] = np.asarray(res.q)[arm_idx]
        if any(float(np.max(np.abs(q_other - q))) < 1e-6 for q in others):
            continue  # a solution backed out of already
        others.append(q_other)
        found = back_out(q_other, f"backing out of another arm configuration (start {k})",
                         False)
        if found is not None:
            return found
    return "; ".join(dict.fromkeys(reasons)) or "no straight approach"
