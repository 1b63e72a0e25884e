"""Collision-free motion planning with OMPL, for a group of the robot.

A query plans the joints of one group (an arm, arm + torso, the head, base + arm); every
other joint stays where the world state has it. The goal is a configuration of the group or a
goal set (several, e.g. IK solutions: the planner connects to whichever it can). Validity is
the collision skill's fast conservative check for the group (spheres); where it says
"collision", the exact mesh check decides, so the fast check only ever accepts quickly.
Every edge is checked by sampling it at ``resolution`` (radians or metres, max-norm) in one
batched call, and every edge of the returned path has been checked whole (shortcutting
checks the pieces it cuts too), so a check at the same resolution samples exactly the
configurations the planner checked. After planning, the path
is shortcut and each of its waypoints checked once more by the exact mesh check, the final
word. A failure is a :class:`~taskmatrix.skills.types.Plan` with its status and reason:
start in collision, goal in collision, no IK solution, time budget exhausted.

Determinism: OMPL takes one random seed per process, before it draws its first number (the
planner's ``seed``, set when the first planner is made); a process that makes the same
queries in the same order with the same seed plans the same paths. A query that runs into
its time budget is the exception: what it finds depends on the machine's speed.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from taskmatrix.errors import PlanningError
from taskmatrix.robot.model import Group, Robot
from taskmatrix.skills.types import Plan, PlanStatus
from taskmatrix.world.pose import FloatArray
from taskmatrix.world.state import WorldState

PLANNERS = {
    "RRTConnect": og.RRTConnect,
    "RRT": og.RRT,
    "PRM": og.PRM,
    "KPIECE1": og.KPIECE1,
    "BKPIECE1": og.BKPIECE1,
    "LBKPIECE1": og.LBKPIECE1,
    "BITstar": og.BITstar,
    "RRTstar": og.RRTstar,
}

ou.setLogLevel(ou.LOG_WARN)
_SEEDED: list[int] = []


def _seed_ompl(seed: int) -> None:
    """OMPL takes one global seed per process, before its first random number."""
    if not _SEEDED:
        ou.RNG.setSeed(seed + 1)  # OMPL refuses seed 0
        _SEEDED.append(seed)


class _EdgeValidator(ob.MotionValidator):
    """Checks a whole edge in one batched call of the fast collision check."""

    def __init__(self, si: ob.SpaceInformation, planner: _Query) -> None:
        super().__init__(si)
        self.query = planner

    def checkMotion(self, s1: ob.State, s2: ob.State, *args: object) -> bool:  # noqa: N802
        a = self.query.to_array(s1)
        b = self.query.to_array(s2)
        return self.query.edge_free(a, b)


class _Query:
    """One planning problem: the group, the fixed joints, the checker."""

    def __init__(self, robot: Robot, group: Group, q_base: FloatArray, checker: object,
                 resolution: float) -> None:
        self.robot = robot
        self.group = group
        self.q_base = np.array(q_base, dtype=float)
        self.checker = checker
        self.resolution = resolution
        self.k = group.size

    def to_array(self, s: ob.State) -> FloatArray:
        return np.array([s[i] for i in range(self.k)])

    def full(self, x: FloatArray) -> FloatArray:
        q = self.q_base.copy()
        q[self.group.q_indices] = x
        return q

    def fulls(self, xs: FloatArray) -> FloatArray:
        qs = np.repeat(self.q_base[None, :], len(xs), axis=0)
        qs[:, self.group.q_indices] = xs
        return qs

    def state_free(self, x: FloatArray) -> bool:
        q = self.full(x)
        if not self.checker.in_collision(q):  # type: ignore[attr-defined]
            return True
        return not self.checker.exact_in_collision(q)  # type: ignore[attr-defined]

    def endpoint_free(self, x: FloatArray) -> bool:
        """A start or goal: the exact check is the final word."""
        q = self.full(x)
        if not self.checker.in_collision(q):  # type: ignore[attr-defined]
            return True
        return not self.checker.exact_in_collision(q)  # type: ignore[attr-defined]

    def edge_samples(self, a: FloatArray, b: FloatArray) -> FloatArray:
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / self.resolution)))
        s = np.linspace(0.0, 1.0, n + 1)[1:, None]
        return a[None, :] + s * (b - a)[None, :]

    def edge_free(self, a: FloatArray, b: FloatArray) -> bool:
        xs = self.edge_samples(a, b)
        qs = self.fulls(xs)
        hits = self.checker.in_collision_batch(qs)  # type: ignore[attr-defined]
        for i in np.flatnonzero(hits):  # the exact check decides where the spheres doubt
            if self.checker.exact_in_collision(qs[i]):  # type: ignore[attr-defined]
                return False
        return True



def shortcut_path(waypoints: FloatArray, edge_free: Callable[[FloatArray, FloatArray], bool],
                  rng: np.random.Generator, iterations: int = 30) -> FloatArray:
    """Shorten a path (N, k): greedy vertex reduction, then random shortcuts.

    Every edge kept or made is checked by ``edge_free``; the ends never move.
    """
    path = [np.asarray(w) for w in waypoints]
    # greedy: from each kept vertex, jump to the farthest vertex it sees
    reduced = [path[0]]
    i = 0
    while i < len(path) - 1:
        j = len(path) - 1
        while j > i + 1 and not edge_free(path[i], path[j]):
            j -= 1
        reduced.append(path[j])
        i = j
    path = reduced
    # random shortcuts between points on two different segments
    for _ in range(iterations):
        if len(path) < 3:
            break
        a, b = sorted(rng.choice(len(path) - 1, size=2, replace=False))
        if b - a < 1:
            continue
        sa, sb = rng.uniform(), rng.uniform()
        pa = path[a] + sa * (path[a + 1] - path[a])
        pb = path[b] + sb * (path[b + 1] - path[b])
        # the two cut segments are checked too: every edge of the result is sampled at
        # exactly the points a check at the same resolution samples
        if edge_free(pa, pb) and edge_free(path[a], pa) and edge_free(pb, path[b + 1]):
            path = path[: a + 1] + [pa, pb] + path[b + 1 :]
    # drop vertices that sit on a straight line already
    out = [path[0]]
    for k in range(1, len(path) - 1):
        if np.linalg.norm(path[k] - out[-1]) > 1e-9:
            out.append(path[k])
    out.append(path[-1])
    return np.array(out)


class OmplPlanner:
    """Motion planning for a robot's groups with OMPL over the collision skill."""

    def __init__(self, robot: Robot, collision: object, *, seed: int = 0) -> None:
        self.robot = robot
        self.collision = collision
        self.rng = np.random.default_rng(seed)
        self._checkers: dict[tuple[object, ...], object] = {}
        _seed_ompl(seed)

    def _group(self, group: str | Sequence[str]) -> Group:
        if isinstance(group, str):
            return self.robot.group(group)
        return self.robot.combine("+".join(group), group)

    def plan(
        self,
        state: WorldState,
        group: str | Sequence[str],
        goals: FloatArray | Sequence[FloatArray],
        *,
        planner: str = "RRTConnect",
        time_budget: float = 1.0,
        resolution: float = 0.01,
        ignore: Sequence[str] = (),
        shortcut: bool = True,
    ) -> Plan:
        """A collision-free path of ``group`` from ``state.q`` to one of ``goals``.

        ``goals`` are configurations of the group (shape (k,) or several of them) or full
        configurations (shape (nq,)), whose group entries are used.
        """
        t0 = time.perf_counter()
        g = self._group(group)
        if planner not in PLANNERS:
            raise PlanningError(f"unknown planner '{planner}'; known: {', '.join(PLANNERS)}")
        goal_list = self._goal_list(g, goals)
        lower, upper = self.robot.lower[g.q_indices], self.robot.upper[g.q_indices]
        for i, x in enumerate(goal_list):
            if np.any(x < lower - 1e-9) or np.any(x > upper + 1e-9):
                bad = [g.joints[j] for j in np.flatnonzero((x < lower - 1e-9)
                                                           | (x > upper + 1e-9))]
                raise PlanningError(f"goal {i} is outside the joint limits of "
                                    f"{', '.join(bad)} (group '{g.name}')")
        checker = self._checker(state, g, isinstance(group, str), ignore)
        query = _Query(self.robot, g, state.q, checker, resolution)
        start = np.clip(state.q[g.q_indices], lower, upper)

        def failed(status: PlanStatus, reason: str) -> Plan:
            return Plan(status, g.name, g.joints, np.zeros((0, g.size)),
                        time.perf_counter() - t0, planner, reason)

        if not query.endpoint_free(start):
            return failed(PlanStatus.START_IN_COLLISION,
                          f"the start configuration of '{g.name}' is in collision: "
                          f"{self._contacts(checker, query.full(start))}")
        free_goals = [x for x in goal_list if query.endpoint_free(x)]
        if not free_goals:
            return failed(PlanStatus.GOAL_IN_COLLISION,
                          f"every goal of '{g.name}' is in collision ({len(goal_list)} "
                          f"tried): {self._contacts(checker, query.full(goal_list[0]))}")
        # a direct edge first: many queries need no search
        for x in free_goals:
            if query.edge_free(start, x):
                return self._finish(g, np.array([start, x]), t0, planner, checker, query)

        space = ob.RealVectorStateSpace(g.size)
        bounds = ob.RealVectorBounds(g.size)
        for i in range(g.size):
            bounds.setLow(i, float(lower[i]))
            bounds.setHigh(i, float(upper[i]))
        space.setBounds(bounds)
        si = ob.SpaceInformation(space)
        si.setStateValidityChecker(lambda s: query.state_free(query.to_array(s)))
        validator = _EdgeValidator(si, query)
        si.setMotionValidator(validator)
        si.setup()
        pdef = ob.ProblemDefinition(si)
        s_start = si.allocState()
        for i in range(g.size):
            s_start[i] = float(start[i])
        pdef.addStartState(s_start)
        goal_states = ob.GoalStates(si)
        for x in free_goals:
            s = si.allocState()
            for i in range(g.size):
                s[i] = float(x[i])
            goal_states.addState(s)
        pdef.setGoal(goal_states)
        algo = PLANNERS[planner](si)
        algo.setProblemDefinition(pdef)
        algo.setup()
        remaining = max(1e-3, time_budget - (time.perf_counter() - t0))
        status = algo.solve(remaining)
        if not pdef.hasExactSolution():
            return failed(PlanStatus.TIMEOUT,
                          f"no path for '{g.name}' within the {time_budget:.2f} s budget "
                          f"({planner}, {str(status)})")
        path = pdef.getSolutionPath()
        waypoints = np.array([query.to_array(path.getState(i))
                              for i in range(path.getStateCount())])
        if shortcut:
            waypoints = shortcut_path(waypoints, query.edge_free, self.rng)
        return self._finish(g, waypoints, t0, planner, checker, query)

    def _finish(self, g: Group, waypoints: FloatArray, t0: float, planner: str,
                checker: object, query: _Query) -> Plan:
        for x in waypoints:
            if self._exact_hit(checker, query.full(x)):  # pragma: no cover - conservative
                return Plan(PlanStatus.TIMEOUT, g.name, g.joints, np.zeros((0, g.size)),
                            time.perf_counter() - t0, planner,
                            "the exact check rejected a waypoint the fast check accepted")
        return Plan(PlanStatus.SOLVED, g.name, g.joints, waypoints, time.perf_counter() - t0,
                    planner, "", query.full(waypoints[-1]))

    def _checker(self, state: WorldState, g: Group, named: bool, ignore: Sequence[str]
                 ) -> object:
        """The collision checker for this world and group, reused while the world is the same.

        A checker precomputes everything the group's motion cannot change, which costs far
        more than a plan; it is kept for the same joints outside the group, the same object
        poses, attachments and ignored objects.
        """
        outside = np.delete(state.q, g.q_indices)
        key = (
            g.name, tuple(sorted(ignore)), outside.tobytes(),
            tuple((n, p.translation.tobytes(), p.rotation.tobytes())
                  for n, p in sorted(state.object_poses.items())),
            tuple(sorted((s, a.object, a.T_hand_object.matrix().tobytes())
                         for s, a in state.attachments.items())),
            tuple(sorted(state.removed)),
        )
        cached = self._checkers.get(key)
        if cached is None:
            cached = self.collision.checker(  # type: ignore[attr-defined]
                state, group=g.name if named else None, ignore=list(ignore))
            if len(self._checkers) >= 8:
                self._checkers.pop(next(iter(self._checkers)))
            self._checkers[key] = cached
        return cached

    def _goal_list(self, g: Group, goals: FloatArray | Sequence[FloatArray]) -> list[FloatArray]:
        arr = [np.asarray(x, dtype=float) for x in
               (goals if isinstance(goals, list | tuple) else np.atleast_2d(goals))]
        if not arr:
            raise PlanningError(f"no goal given for group '{g.name}'")
        out = []
        for x in arr:
            if x.shape == (self.robot.nq,):
                out.append(x[g.q_indices])
            elif x.shape == (g.size,):
                out.append(x)
            else:
                raise PlanningError(f"a goal for group '{g.name}' has shape ({g.size},) or "
                                    f"({self.robot.nq},); got {x.shape}")
        return out

    @staticmethod
    def _exact_hit(checker: object, q: FloatArray) -> bool:
        return bool(checker.exact_in_collision(q))  # type: ignore[attr-defined]

    @staticmethod
    def _contacts(checker: object, q: FloatArray) -> str:
        report = checker.report(q)  # type: ignore[attr-defined]
        pairs = [f"{c.first} ~ {c.second}" for c in report.contacts[:3]]
        return ", ".join(pairs) if pairs else "no exact contact (conservative check)"
