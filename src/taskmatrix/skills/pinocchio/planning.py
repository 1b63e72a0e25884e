"""Collision-free motion planning with OMPL, for a group of the robot.

A query plans the joints of one group (an arm, arm + torso, the head, base + arm); every
other joint stays where the world state has it. The goal is a configuration of the group or a
goal set (several, e.g. IK solutions: the planner connects to whichever it can). A failure is
a :class:`~taskmatrix.skills.types.Plan` with its status and reason: start in collision, goal
in collision, no IK solution, time budget exhausted.

Validity is the collision skill's exact mesh check, and only it: a configuration is valid
when the exact check finds no contact, and an edge when every one of its samples at
``resolution`` (radians or metres, max-norm: n equal steps, the end included) is. The fast
conservative check (spheres) only ever spares exact checks: where it says "free" the exact
check would too, so a sample it clears is not checked again; where it says "collision" the
exact check decides. Which check is asked first is a matter of cost (:class:`CheckCosts`,
measured on collision-free edge samples, once a group): on TIAGo, whose exact check of an
arm motion costs less than the fast check even batched, edges are checked by the exact check
alone. Either way the answers, and so the paths, are the same. The samples of an edge are
visited in bisection order (the end first, then the middle, the quarters, ...): an edge that
runs into an obstacle is usually refuted in a few checks.

A query, step by step:

1. The start and the goals are checked; a direct edge to a goal is tried first.
2. OMPL searches, checking its edges at :data:`SEARCH_COARSENESS` times the resolution
   (lazily: most edges a search checks are not on the path it finds). It samples within
   the joint limits, but a planar base only where the scene is (its parts' box grown by
   how far the robot reaches from the base: ``PinocchioChecker.floor_bounds``), which loses
   no path and spares the samples a base's 10 m limits would spend outside the walls.
3. Greedy vertex reduction, its shortcuts checked at the resolution; then every edge of the
   path that is still the search's is checked at the resolution, and one that fails is
   replaced by a detour searched at the resolution.
4. OMPL's ``PathSimplifier`` (:func:`ompl_shortcuts`: vertex reduction, then rope
   shortcuts), each shortcut checked at the resolution, at most :data:`SHORTCUT_EFFORT`
   times the path's samples in all, and then the pieces of the edges it cut (if one is not
   free, the path of step 3 is kept); the waypoints are checked once more by the exact check,
   the final word. (``bench planning`` compares it with
   :func:`shortcut_path`, our own random shortcuts, which this step used to be: its paths
   are as short, in about half the processor time.)

5. With ``certify`` (off by default: see :class:`OmplPlanner`), every edge of the path is
   *proved* collision-free, not sampled
   (:mod:`~taskmatrix.skills.pinocchio.certify`: distance bounds against how far any point
   can move along the edge, the edge bisected where they do not suffice). An edge the proof
   refuses (it clips an obstacle between the samples, or passes closer than the proof
   resolves) is replaced by a detour searched at the resolution and proved in turn, at most
   :data:`REPAIR_DEPTH` deep; failing that the query fails as ``path-not-certified``.

So every edge of a returned path has been checked whole at the resolution, by the samples a
check at the same resolution takes (a detour's edges in the direction the search made them),
and, with ``certify``, proved free between its samples too. The proof draws no random
number: a query whose path it proves plans the same path as without it; only a detour draws
from OMPL's seed.

Time: the budget covers the whole query once the world's checker is ready (it is set up once
a world and a group: building it and measuring its checks' costs, which a plan's
``processor_time`` counts but its budget does not, as MoveIt's planning time leaves out the
planning scene's update). The search (a detour's too) and shortcutting stop at
:data:`FINISH_SHARE` of it (a shortcut's check gives up there, and the path is kept as it
is); the checks of step 3 are never skipped.

Determinism: each query reseeds OMPL's generator of seeds from a digest of the planner's
``seed`` and the query (:func:`query_seed`: the group, the planner, the start and the goals);
the search, a detour and the simplifier draw from it. The same query in the same world plans
the same path, whatever ran before it in the process: another query, another test, another
run. The shortcuts are bounded by work (:data:`SHORTCUT_EFFORT`), not by the
clock, so where they stop does not depend on the machine. A query that runs into its time
budget is the exception: what it finds depends on the machine's speed.
"""

from __future__ import annotations

import hashlib
import time
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from taskmatrix.errors import PlanningError
from taskmatrix.robot.model import Group, Robot
from taskmatrix.skills.pinocchio.certify import certifier
from taskmatrix.skills.types import Ignore, Plan, PlanStatus
from taskmatrix.world.angles import joint_difference, unwrap_path, wrap_angle
from taskmatrix.world.pose import FloatArray
from taskmatrix.world.state import WorldState

BoolArray = NDArray[np.bool_]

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

SEARCH_COARSENESS = 4.0
"""The search checks its edges at this many times the query's resolution (lazily: the path
it finds is checked at the resolution, and an edge of it that fails is searched again, at
the resolution). Most edges a search checks are not on the path it returns."""
budget_clock = time.process_time
"""The clock a query's time budget runs on: this process's processor time, not the wall
clock, so that other processes' turns on a shared, busy machine do not eat into the budget
(a query given 2 s searches as long under load as on an idle machine; it only takes longer
by the wall clock). A plan reports both: ``planning_time`` by the wall clock, for reports,
and ``processor_time`` by this one, what its budget is judged against."""
FINISH_SHARE = 0.98
"""The share of a query's time budget the search and the shortcuts may take; the rest is for
the final check of the waypoints."""
ROPE_STEP = 0.5
"""Radians (joint-space Euclidean): OMPL's rope shortcutting puts states this far apart along
the path's edges and shortcuts between them. On ``bench planning``'s 40 blocked queries the
paths come out as short as our 30 random shortcuts make them (median ratio 1.00) in about
half the processor time; at OMPL's default step, 1, about 6 % longer in a third of it."""

SHORTCUT_EFFORT = 20.0
"""The shortcuts' edge checks take at most this many times as many samples as the path they
shorten has at the query's resolution. A bound in work, not time: where it stops does not
depend on the machine, so neither does the path (a deadline that cut the shortcuts short
would make it depend on the processor's speed), and the shortcuts' cost grows with the path,
not with how many of them the obstacles refuse."""

REPAIR_DEPTH = 2
"""Detours within detours the planner searches, at most, for an edge of its path that the
certifier does not prove free (:meth:`OmplPlanner._certified`)."""

ou.setLogLevel(ou.LOG_WARN)


def query_seed(seed: int, group: str, planner: str, start: FloatArray,
               goals: Sequence[FloatArray], when: float = 0.0, attempt: int = 0) -> int:
    """The seed of one query's random numbers: a digest of the planner's ``seed`` and the
    query (group, planner, start and goals, to the bit, the world's time ``when`` and the
    ``attempt``), in [1, 2**31). A query asked again later in a run (a recovery that tries
    again from where it failed) or as another attempt draws other numbers; the same query
    at the same time, in this process or another, the same ones.
    """
    h = hashlib.blake2b(digest_size=8)
    h.update(f"{seed}|{group}|{planner}|{when!r}|{attempt}|".encode())
    for x in (start, *goals):
        h.update(np.ascontiguousarray(x, dtype=np.float64).tobytes())
    return 1 + int.from_bytes(h.digest(), "little") % (2**31 - 1)


def _reseed_ompl(seed: int) -> None:
    """Seed OMPL's generator of seeds: every generator OMPL makes from now on (a planner's
    sampler, a simplifier's) draws from it. OMPL logs an error when random numbers were
    drawn before (the sequence is then not the one a fresh process would draw); the
    sequence from here on is what matters, so the log is silenced for the call.
    """
    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        ou.RNG.setSeed(seed)
    finally:
        ou.setLogLevel(level)


@dataclass(frozen=True)
class CheckCosts:
    """Seconds per configuration of a checker's checks, measured on edge-like samples.

    Attributes:
        exact: the exact check, one configuration a call.
        fast_single: the fast check, one configuration a call.
        fast_batched: the fast check, a whole edge's samples a call.
    """

    exact: float
    fast_single: float
    fast_batched: float

    @property
    def exact_for_edges(self) -> bool:
        """Edges are checked by the exact check alone unless the fast one, batched, costs
        clearly less (:data:`FAST_EDGE_SHARE`): the exact check alone refutes an edge into
        an obstacle sooner, and its cost does not depend on the edge's length.
        """
        return self.fast_batched > FAST_EDGE_SHARE * self.exact

    @property
    def exact_for_states(self) -> bool:
        """Single states are cheaper checked by the exact check alone."""
        return self.exact <= self.fast_single


FAST_EDGE_SHARE = 0.75
"""The fast check goes first on edges when, batched, it costs at most this share of the
exact check per configuration."""
DEADLINE_EVERY = 16  # exact checks between two looks at the clock, for a check with a deadline
EXACT_PROBES = 4
"""Samples of an edge the exact check visits first (in bisection order) when the fast check
is the cheaper one for the rest: they refute most edges that run into an obstacle."""
COST_EDGES, COST_SAMPLES = 4, 32  # edges, and samples an edge, the costs are measured on
COST_SPREAD = 0.5  # radians (or metres) from the start to the ends of those edges
COST_CLEAR = 2.0
"""A second round of measurement is taken only when a first round's figures are within this
factor of a choice's threshold: a clear choice is not measured twice."""


def measure_costs(checker: object, q_base: FloatArray, q_indices: Sequence[int] | np.ndarray,
                  lower: FloatArray, upper: FloatArray) -> CheckCosts:
    """The checks' costs for ``checker`` on collision-free samples of edges from ``q_base``.

    Free samples are what a search's edges cost most on (an edge into an obstacle is refuted
    in a few checks). The edges end at random group values within :data:`COST_SPREAD` of
    ``q_base``; the configurations come from their own random generator, so measuring
    never changes what the planner draws. Each figure is processor time: the first round
    (which also finds the free samples) and, when it leaves a choice unclear
    (:data:`COST_CLEAR`), the better of it and a second. The whole-robot exact check of a
    base-and-arm motion costs milliseconds: measuring is a checker's setup, once a group.
    """
    rng = np.random.default_rng(0)
    idx = np.asarray(q_indices)
    a = q_base[idx]
    s = np.linspace(0.0, 1.0, COST_SAMPLES + 1)[1:, None]
    qs = np.repeat(q_base[None], COST_EDGES * COST_SAMPLES, axis=0)
    for e in range(COST_EDGES):
        b = np.clip(a + rng.uniform(-COST_SPREAD, COST_SPREAD, len(a)), lower, upper)
        qs[e * COST_SAMPLES:(e + 1) * COST_SAMPLES, idx] = a + s * (b - a)
    exact = checker.exact_in_collision  # type: ignore[attr-defined]
    fast = checker.in_collision_batch  # type: ignore[attr-defined]
    single = checker.in_collision  # type: ignore[attr-defined]
    clock = time.process_time  # not the wall clock: other processes' turns do not count
    exact(q_base), single(q_base), fast(qs[:COST_SAMPLES])  # warm-up
    # first round: the exact check of every sample (it finds the free ones), timed one by one
    free, spent_exact = np.zeros(len(qs), dtype=bool), np.zeros(len(qs))
    for i, q in enumerate(qs):
        t = clock()
        free[i] = not exact(q)
        spent_exact[i] = clock() - t
    use = free if free.sum() >= COST_SAMPLES // 2 else np.ones(len(qs), dtype=bool)
    edges = [qs[k:k + COST_SAMPLES][use[k:k + COST_SAMPLES]]
             for k in range(0, len(qs), COST_SAMPLES)]
    edges = [e for e in edges if len(e)]
    best = [float(spent_exact[use].mean()), np.inf, np.inf]
    for round_ in range(2):  # the checks interleaved, edge by edge: a busy machine slows all
        spent = [0.0, 0.0, 0.0]
        for edge in edges:
            if round_:
                t = clock()
                for q in edge:
                    exact(q)
                spent[0] += clock() - t
            t = clock()
            single(edge[0])
            spent[1] += clock() - t
            t = clock()
            fast(edge)
            spent[2] += clock() - t
        n = sum(len(e) for e in edges)
        for i, per in enumerate((n, len(edges), n)):
            if round_ or i:
                best[i] = min(best[i], spent[i] / per)
        if (_clear(best[2], FAST_EDGE_SHARE * best[0])  # the edges' choice
                and _clear(best[0], best[1])):  # the single states'
            break
    return CheckCosts(best[0], best[1], best[2])


def _clear(x: float, y: float) -> bool:
    """Whether one of two costs is more than :data:`COST_CLEAR` times the other (never when
    both measured nothing: a clock too coarse for a check takes the second round).
    """
    return x > COST_CLEAR * y or y > COST_CLEAR * x


@lru_cache(maxsize=512)
def bisection_order(n: int) -> tuple[int, ...]:
    """Indices 0..n-1 of an edge's samples (n-1 the end), the end first, then by halving.

    After the end, the middle of the edge, then the middles of its halves, of their halves,
    ... (breadth first): the samples checked early are spread along the whole edge.
    """
    if n <= 0:
        return ()
    out = [n - 1]
    intervals = deque([(-1, n - 1)])  # open intervals of unvisited samples (-1: the start)
    while intervals:
        lo, hi = intervals.popleft()
        mid = (lo + hi) // 2
        if lo < mid < hi:
            out.append(mid)
            intervals.append((lo, mid))
            intervals.append((mid, hi))
    return tuple(out)


EdgeKey = tuple[bytes, bytes]
"""An edge, directed, by the bytes of its two ends."""


def _edge_key(a: FloatArray, b: FloatArray) -> EdgeKey:
    return (np.asarray(a, dtype=float).tobytes(), np.asarray(b, dtype=float).tobytes())


class _EdgeValidator(ob.MotionValidator):
    """Checks a whole edge at ``resolution`` (see :meth:`_Query.edge_free`); past
    ``deadline`` (a ``budget_clock()`` value) it answers False, and so it does for an edge
    whose samples would take the samples it has checked past ``allowance``. The edges it
    passes are added to ``passed`` when one is given.
    """

    def __init__(self, si: ob.SpaceInformation, query: _Query, resolution: float,
                 deadline: float = float("inf"), passed: set[EdgeKey] | None = None,
                 allowance: float = float("inf")) -> None:
        super().__init__(si)
        self.query = query
        self.resolution = resolution
        self.deadline = deadline
        self.passed = passed
        self.allowance = allowance
        self.spent = 0

    def checkMotion(self, s1: ob.State, s2: ob.State, *args: object) -> bool:  # noqa: N802
        a = self.query.to_array(s1)
        b = self.query.to_array(s2)
        if self.allowance < float("inf"):  # the search's validator counts nothing
            n = self.query.edge_size(a, b, self.resolution)
            if self.spent + n > self.allowance:
                return False
            self.spent += n
        free = self.query.edge_free(a, b, self.resolution, self.deadline)
        if free and self.passed is not None:
            self.passed.add(_edge_key(a, b))
        return free


def _space_information(query: _Query, resolution: float, deadline: float = float("inf"),
                       passed: set[EdgeKey] | None = None,
                       allowance: float = float("inf")) -> ob.SpaceInformation:
    """OMPL's space of the query's group within its box (:attr:`_Query.lower` and
    :attr:`_Query.upper`: the joint limits, or less for a base), states checked by
    :meth:`_Query.state_free` and edges by :meth:`_Query.edge_free` at ``resolution`` (see
    :class:`_EdgeValidator` for ``deadline``, ``passed`` and ``allowance``).
    """
    space = query.make_space(query.lower, query.upper)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(lambda s: query.state_free(query.to_array(s)))
    si.setMotionValidator(_EdgeValidator(si, query, resolution, deadline, passed, allowance))
    si.setup()
    return si


def _state(query: _Query, si: ob.SpaceInformation, x: FloatArray) -> ob.State:
    s = si.allocState()
    query.set_state(s, x)
    return s


class _Query:
    """One planning problem: the group, the fixed joints, the checker and its costs."""

    def __init__(self, robot: Robot, group: Group, q_base: FloatArray, checker: object,
                 costs: CheckCosts, resolution: float) -> None:
        self.robot = robot
        self.group = group
        # the box the search samples: the joint limits, narrowed by OmplPlanner.plan
        self.lower = robot.lower[group.q_indices].copy()
        self.upper = robot.upper[group.q_indices].copy()
        self.q_base = np.array(q_base, dtype=float)
        self.checker = checker
        self.costs = costs
        self.resolution = resolution
        self.k = group.size
        self._exact = checker.exact_in_collision  # type: ignore[attr-defined]
        self._fast = checker.in_collision  # type: ignore[attr-defined]
        self._fast_batch = checker.in_collision_batch  # type: ignore[attr-defined]
        # continuous joints (one unbounded angle each) are planned on SO(2): see make_space
        self.continuous = np.asarray(robot.continuous[group.q_indices], dtype=bool)
        self.angles = np.flatnonzero(self.continuous)
        self.bounded = np.flatnonzero(~self.continuous)

    def make_space(self, lower: FloatArray, upper: FloatArray) -> ob.StateSpace:
        """The group's OMPL state space: a real vector space within the joint limits; with
        continuous joints, a compound of that space (the other joints, when there are any)
        and one ``SO2StateSpace`` a continuous joint, whose distance and interpolation go
        the shortest way round (the angles in [-pi, pi)).
        """
        def vector(indices: np.ndarray) -> ob.RealVectorStateSpace:
            space = ob.RealVectorStateSpace(len(indices))
            bounds = ob.RealVectorBounds(len(indices))
            for n, i in enumerate(indices):
                bounds.setLow(n, float(lower[i]))
                bounds.setHigh(n, float(upper[i]))
            space.setBounds(bounds)
            return space

        if not self.angles.size:
            return vector(np.arange(self.k))
        compound = ob.CompoundStateSpace()
        if self.bounded.size:
            compound.addSubspace(vector(self.bounded), 1.0)
        for _ in self.angles:
            compound.addSubspace(ob.SO2StateSpace(), 1.0)
        return compound

    def to_array(self, s: ob.State) -> FloatArray:
        """The group's values (k,) of a state of :meth:`make_space`'s space."""
        if not self.angles.size:
            return np.array([s[i] for i in range(self.k)])
        x = np.empty(self.k)
        first = 0
        if self.bounded.size:
            vector = s[0]
            for n, i in enumerate(self.bounded):
                x[i] = vector[n]
            first = 1
        for n, i in enumerate(self.angles):
            x[i] = s[first + n].value
        return x

    def set_state(self, s: ob.State, x: FloatArray) -> None:
        """Set a state of :meth:`make_space`'s space to the group's values ``x`` (k,)."""
        if not self.angles.size:
            for i in range(self.k):
                s[i] = float(x[i])
            return
        first = 0
        if self.bounded.size:
            vector = s[0]
            for n, j in enumerate(self.bounded.tolist()):
                vector[n] = float(x[j])
            first = 1
        for n, j in enumerate(self.angles.tolist()):
            s[first + n].value = float(wrap_angle(x[j]))

    def unwrapped(self, path: FloatArray, start: FloatArray | None = None) -> FloatArray:
        """``path`` (N, k) with its continuous joints' angles stepping the shortest way
        round from ``start`` (its first row when None): every edge is then the one checked.
        """
        if not self.angles.size:
            return path
        out = np.array(path, dtype=float)
        if start is not None:
            out[0] = start
        return unwrap_path(out, self.continuous)

    def full(self, x: FloatArray) -> FloatArray:
        q = self.q_base.copy()
        q[self.group.q_indices] = x
        return q

    def fulls(self, xs: FloatArray) -> FloatArray:
        qs = np.repeat(self.q_base[None, :], len(xs), axis=0)
        qs[:, self.group.q_indices] = xs
        return qs

    def state_free(self, x: FloatArray) -> bool:
        """No exact contact at ``x`` (the fast check first where it is the cheaper)."""
        q = self.full(x)
        if not self.costs.exact_for_states and not self._fast(q):
            return True
        return not self._exact(q)

    def _steps(self, d: FloatArray, resolution: float | None) -> int:
        step = self.resolution if resolution is None else resolution
        return max(1, int(np.ceil(np.max(np.abs(d)) / step)))

    def edge_size(self, a: FloatArray, b: FloatArray, resolution: float | None = None) -> int:
        """How many samples :meth:`edge_samples` takes of the edge from ``a`` to ``b``."""
        return self._steps(joint_difference(a, b, self.continuous), resolution)

    def edge_samples(self, a: FloatArray, b: FloatArray, resolution: float | None = None
                     ) -> FloatArray:
        """The samples (n, k) of the edge from ``a`` to ``b``, ``a`` excluded, ``b`` included:
        n equal steps of at most ``resolution`` (the query's by default), max-norm.
        """
        d = joint_difference(a, b, self.continuous)  # continuous joints: the shortest way
        n = self._steps(d, resolution)
        s = np.linspace(0.0, 1.0, n + 1)[1:, None]
        return a[None, :] + s * d[None, :]

    def edge_free(self, a: FloatArray, b: FloatArray, resolution: float | None = None,
                  deadline: float = float("inf")) -> bool:
        """No exact contact at any sample of the edge from ``a`` to ``b`` (``a`` excluded).

        Samples in bisection order; where the fast check is the cheaper, the exact check
        visits the first :data:`EXACT_PROBES` of them, the fast check the others in one
        batch, and the exact check decides where it doubts. Past ``deadline`` (a
        ``budget_clock()`` value) the check gives up and answers False (for the edges
        that only shorten a path).
        """
        qs = self.fulls(self.edge_samples(a, b, resolution))
        order = bisection_order(len(qs))
        exact = self._exact
        late = deadline < float("inf")
        if self.costs.exact_for_edges:
            for n, i in enumerate(order):
                if late and n % DEADLINE_EVERY == 0 and budget_clock() > deadline:
                    return False
                if exact(qs[i]):
                    return False
            return True
        if any(exact(qs[i]) for i in order[:EXACT_PROBES]):
            return False
        rest = np.array(order[EXACT_PROBES:], dtype=np.int64)
        if not len(rest):
            return True
        if late and budget_clock() > deadline:
            return False
        doubtful = rest[self._fast_batch(qs[rest])]
        return not any(exact(qs[i]) for i in doubtful)


def reduce_vertices(waypoints: FloatArray,
                    edge_free: Callable[[FloatArray, FloatArray], bool],
                    deadline: float = float("inf")) -> tuple[FloatArray, BoolArray]:
    """Greedy vertex reduction of a path (N, k): from each kept vertex, jump to the farthest
    vertex that ``edge_free`` lets it reach.

    Returns the path (M, k) and, per edge (M - 1,), whether it was made and checked here (a
    shortcut) rather than kept from the given path unchecked. From ``deadline`` (a
    ``budget_clock()`` value) on, no shortcut is tried.
    """
    path = [np.asarray(w) for w in waypoints]
    reduced = [path[0]]
    made: list[bool] = []
    i = 0
    while i < len(path) - 1:
        j = len(path) - 1
        while j > i + 1 and not (budget_clock() <= deadline
                                 and edge_free(path[i], path[j])):
            j -= 1
        reduced.append(path[j])
        made.append(j > i + 1)
        i = j
    return np.array(reduced), np.array(made, dtype=bool)


def random_shortcuts(waypoints: FloatArray,
                     edge_free: Callable[[FloatArray, FloatArray], bool],
                     rng: np.random.Generator, iterations: int = 30,
                     deadline: float = float("inf")) -> FloatArray:
    """Shortcuts between random points of two different edges of a path (N, k).

    A shortcut is taken when ``edge_free`` passes it and the two pieces of the edges it cuts
    (every edge of the result is then sampled at exactly the points a check at the same
    resolution samples); the ends never move. From ``deadline`` on, none is tried.
    """
    path = [np.asarray(w) for w in waypoints]
    for _ in range(iterations):
        if len(path) < 3 or budget_clock() > deadline:
            break
        a, b = sorted(rng.choice(len(path) - 1, size=2, replace=False))
        sa, sb = rng.uniform(), rng.uniform()
        pa = path[a] + sa * (path[a + 1] - path[a])
        pb = path[b] + sb * (path[b + 1] - path[b])
        if edge_free(pa, pb) and edge_free(path[a], pa) and edge_free(pb, path[b + 1]):
            path = path[: a + 1] + [pa, pb] + path[b + 1 :]
    # drop repeated vertices
    out = [path[0]]
    for k in range(1, len(path) - 1):
        if np.linalg.norm(path[k] - out[-1]) > 1e-9:
            out.append(path[k])
    out.append(path[-1])
    return np.array(out)


def shortcut_path(waypoints: FloatArray, edge_free: Callable[[FloatArray, FloatArray], bool],
                  rng: np.random.Generator, iterations: int = 30,
                  deadline: float = float("inf")) -> FloatArray:
    """Shorten a path (N, k): greedy vertex reduction, then random shortcuts.

    Every edge made is checked by ``edge_free``; the ends never move. From ``deadline`` (a
    ``budget_clock()`` value) on, no new edge is tried: it keeps the path it has.
    """
    reduced, _ = reduce_vertices(waypoints, edge_free, deadline)
    return random_shortcuts(reduced, edge_free, rng, iterations, deadline)


def ompl_shortcuts(query: _Query, waypoints: FloatArray,
                   deadline: float = float("inf")) -> FloatArray:
    """Shorten a path (N, k) whose every edge is free at the query's resolution, by OMPL's
    ``PathSimplifier``: ``reduceVertices``, then ``ropeShortcutPath`` at :data:`ROPE_STEP`.

    OMPL checks every shortcut it makes by the query's edge check at the resolution. The
    pieces of the edges it cuts it takes to be free, as parts of free edges; the samples a
    check at the resolution takes of a piece are not those it took of the whole edge, so the
    pieces are checked here, by the same check, and if one is not free (or ``deadline``, a
    ``budget_clock()`` value, passes first) the path is returned as it was given. The ends
    never move. OMPL's random numbers (``reduceVertices`` draws the vertices it tries to
    join) come from OMPL's generator as :func:`_reseed_ompl` last seeded it (in a plan: the
    query's own seed, as the search's do).
    """
    shortened, free = ompl_simplified(query, waypoints, _rope, deadline, SHORTCUT_EFFORT)
    return shortened if free else np.asarray(waypoints, dtype=float)


def _rope(simplifier: og.PathSimplifier, path: og.PathGeometric) -> None:
    simplifier.reduceVertices(path)
    simplifier.ropeShortcutPath(path, ROPE_STEP)


def ompl_simplified(query: _Query, waypoints: FloatArray,
                    simplify: Callable[[og.PathSimplifier, og.PathGeometric], object],
                    deadline: float = float("inf"), effort: float = float("inf")
                    ) -> tuple[FloatArray, bool]:
    """The path (M, k) ``simplify(simplifier, path)`` makes of ``waypoints`` (N, k), a path
    whose every edge is free at the query's resolution, with OMPL's ``PathSimplifier`` over
    the query's checks; and whether every edge of it is free at the resolution: each edge
    OMPL's motion check did not pass (the pieces of the edges it cut) is checked here, until
    one is not free or ``deadline`` passes (then False). The simplifier's edge checks take at
    most ``effort`` times as many samples as ``waypoints`` has at the resolution (an edge
    past that is refused unchecked, whatever the clock says: see :data:`SHORTCUT_EFFORT`).
    """
    path_in = np.asarray(waypoints, dtype=float)
    if len(path_in) < 3:
        return path_in, True
    passed = {_edge_key(a, b) for a, b in zip(path_in[:-1], path_in[1:], strict=True)}
    length = sum(query.edge_size(a, b) for a, b in zip(path_in[:-1], path_in[1:], strict=True))
    si = _space_information(query, query.resolution, deadline, passed, effort * length)
    path = og.PathGeometric(si)
    for x in path_in:
        path.append(_state(query, si, x))
    simplify(og.PathSimplifier(si), path)
    out = query.unwrapped(np.array([query.to_array(path.getState(i))
                                    for i in range(path.getStateCount())]), path_in[0])
    free = all(_edge_key(a, b) in passed or query.edge_free(a, b, deadline=deadline)
               for a, b in zip(out[:-1], out[1:], strict=True))
    return out, free


def _sampling_box(g: Group, checker: object, lower: FloatArray, upper: FloatArray,
                  points: Sequence[FloatArray]) -> tuple[FloatArray, FloatArray]:
    """The box (low (k,), high (k,)) the search of group ``g`` samples: the joint limits
    ``lower`` and ``upper``, with a planar base's x and y narrowed to where the base need go
    (:meth:`PinocchioChecker.floor_bounds`, holding ``points`` too: the start and goals).
    """
    names = list(g.joints)
    if "base_x" not in names or "base_y" not in names:
        return lower, upper
    floor = checker.floor_bounds()  # type: ignore[attr-defined]
    if floor is None:
        return lower, upper
    ix = [names.index("base_x"), names.index("base_y")]
    xy = np.array(points)[:, ix]
    low, high = lower.copy(), upper.copy()
    low[ix] = np.maximum(lower[ix], np.minimum(floor[0], xy.min(0)))
    high[ix] = np.minimum(upper[ix], np.maximum(floor[1], xy.max(0)))
    return low, high


class OmplPlanner:
    """Motion planning for a robot's groups with OMPL over the collision skill.

    Args:
        robot: the robot.
        collision: the collision skill (a checker per world and group).
        seed: the random seed: each query's random numbers (the search's and the
            simplifier's) are drawn from a digest of it and the query (:func:`query_seed`).
        checks: which check is asked first: ``"measured"`` (the cheaper one, measured on a
            group's first checker), ``"exact"`` or ``"fast"``. The answers, and so the
            paths, are the same; only the time differs.
        certify: prove every edge of a returned path collision-free (step 5 of the
            module's docstring). Off by default, for now: it costs about four times the
            median query (TALOS 5 to 24 ms, TIAGo 15 to 67-91 ms of processor time), and on
            G1's hardest reach goals (the waist-corner pocket) it leaves 196 of 200 solved
            within the budget where 199 were. Without it, an edge is checked at the
            resolution, not proved between its samples; :func:`taskmatrix.runtime.api.validate_path`
            proves a path after the fact.
        floor_box: a planar base samples only where the scene is (step 2 of the module's
            docstring); False samples the whole of its joint limits (``bench walks``
            compares the two).
    """

    def __init__(self, robot: Robot, collision: object, *, seed: int = 0,
                 checks: str = "measured", certify: bool = False,
                 floor_box: bool = True) -> None:
        if checks not in ("measured", "exact", "fast"):
            raise PlanningError(f"checks is 'measured', 'exact' or 'fast', not '{checks}'")
        self.robot = robot
        self.collision = collision
        self.checks = checks
        self.certify = bool(certify)
        self.floor_box = bool(floor_box)
        self._checkers: dict[tuple[object, ...], tuple[object, CheckCosts, object]] = {}
        self._group_costs: dict[tuple[str, bool], CheckCosts] = {}
        self.seed = int(seed)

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
        ignore: Sequence[Ignore] = (),
        shortcut: bool = True,
        attempt: int = 0,
    ) -> Plan:
        """A collision-free path of ``group`` from ``state.q`` to one of ``goals``.

        ``goals`` are configurations of the group (shape (k,) or several of them) or full
        configurations (shape (nq,)), whose group entries are used. The random numbers are
        the query's own (:func:`query_seed`: the seed, the group, the start and goals, the
        world's time and ``attempt``): a later attempt of a query plans another path.
        """
        t0 = time.perf_counter()
        b0 = budget_clock()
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
        checker, costs = self._checker(state, g, isinstance(group, str), ignore)
        query = _Query(self.robot, g, state.q, checker, costs, resolution)
        start = np.clip(state.q[g.q_indices], lower, upper)
        # the budget runs from here: a world's checker is set up once, at a cost that
        # depends on what this process has cached, not on the query (processor_time has it)
        until = budget_clock() + FINISH_SHARE * time_budget  # the rest: the final check

        def failed(status: PlanStatus, reason: str) -> Plan:
            return Plan(status, g.name, g.joints, np.zeros((0, g.size)),
                        time.perf_counter() - t0, planner, reason,
                        processor_time=budget_clock() - b0)

        if not query.state_free(start):
            return failed(PlanStatus.START_IN_COLLISION,
                          f"the start configuration of '{g.name}' is in collision: "
                          f"{self._contacts(checker, query.full(start))}")
        free_goals = [x for x in goal_list if query.state_free(x)]
        if not free_goals:
            return failed(PlanStatus.GOAL_IN_COLLISION,
                          f"every goal of '{g.name}' is in collision ({len(goal_list)} "
                          f"tried): {self._contacts(checker, query.full(goal_list[0]))}")
        # the random numbers from here on are the query's own: what ran before in this
        # process (another query, another test) changes nothing
        _reseed_ompl(query_seed(self.seed, g.name, planner, start, goal_list,
                                when=float(state.time), attempt=attempt))
        if self.floor_box:
            query.lower, query.upper = _sampling_box(g, checker, query.lower, query.upper,
                                                     [start, *free_goals])
        # a direct edge first: many queries need no search
        for x in free_goals:
            if query.edge_free(start, x):
                return self._finish(g, np.array([start, x]), (t0, b0), planner, checker,
                                    query, until)

        # the search checks its edges coarsely; the path it finds is checked at the resolution
        found = self._search(query, start, free_goals, planner, until,
                             SEARCH_COARSENESS * resolution)
        if found is None:
            return failed(PlanStatus.TIMEOUT,
                          f"no path for '{g.name}' within the {time_budget:.2f} s budget "
                          f"({planner})")
        # shortcuts are tried until the search's share of the budget is spent, each check
        # giving up there: the final check of the waypoints has the rest
        def shortcut_free(a: FloatArray, b: FloatArray) -> bool:
            return query.edge_free(a, b, deadline=until)

        # vertex reduction first: the edges it replaces need no check at the resolution
        if shortcut:
            found, made = reduce_vertices(found, shortcut_free, until)
        else:
            made = np.zeros(len(found) - 1, dtype=bool)
        waypoints = self._checked(query, found, made, planner, until)
        if waypoints is None:
            return failed(PlanStatus.TIMEOUT,
                          f"no path for '{g.name}' within the {time_budget:.2f} s budget "
                          f"({planner}: the path found did not pass the check at "
                          f"{resolution:g} and could not be repaired in time)")
        if shortcut:
            waypoints = ompl_shortcuts(query, waypoints, deadline=until)
        return self._finish(g, waypoints, (t0, b0), planner, checker, query, until)

    def _search(self, query: _Query, start: FloatArray, goals: Sequence[FloatArray],
                planner: str, until: float, resolution: float) -> FloatArray | None:
        """OMPL's path (N, k) from ``start`` to one of ``goals``, edges checked at
        ``resolution``; None when none is found before ``until``.
        """
        si = _space_information(query, resolution)
        pdef = ob.ProblemDefinition(si)
        pdef.addStartState(_state(query, si, start))
        goal_states = ob.GoalStates(si)
        for x in goals:
            goal_states.addState(_state(query, si, x))
        pdef.setGoal(goal_states)
        algo = PLANNERS[planner](si)
        algo.setProblemDefinition(pdef)
        algo.setup()
        algo.solve(ob.PlannerTerminationCondition(lambda: budget_clock() > until))
        if not pdef.hasExactSolution():
            return None
        path = pdef.getSolutionPath()
        found = np.array([query.to_array(path.getState(i)) for i in range(path.getStateCount())])
        return query.unwrapped(found, start)

    def _checked(self, query: _Query, waypoints: FloatArray, checked: BoolArray, planner: str,
                 until: float) -> FloatArray | None:
        """``waypoints`` (N, k) with every edge checked at the query's resolution.

        ``checked`` (N - 1,) marks the edges checked already. An edge that fails is replaced
        by a path between its ends searched at the resolution (its edges checked there as
        they are made); None when that search finds nothing before ``until``.
        """
        out = [waypoints[0]]
        for a, b, done in zip(waypoints[:-1], waypoints[1:], checked, strict=True):
            if done or query.edge_free(a, b):
                out.append(b)
                continue
            detour = self._search(query, a, [b], planner, until, query.resolution)
            if detour is None:
                return None
            out.extend(detour[1:])
        return query.unwrapped(np.array(out))

    def _finish(self, g: Group, waypoints: FloatArray, started: tuple[float, float],
                planner: str, checker: object, query: _Query, until: float) -> Plan:
        """The plan of ``waypoints``, each checked exactly and every edge proved free
        (:meth:`_certified`: an edge not proved is replaced by a detour, searched before
        ``until``, whose edges are proved in turn); ``started``: the query's start on the
        wall clock and on :data:`budget_clock`.
        """
        t0, b0 = started
        waypoints = query.unwrapped(waypoints)  # a continuous joint: each edge the short way
        for x in waypoints:
            if self._exact_hit(checker, query.full(x)):  # pragma: no cover - conservative
                return Plan(PlanStatus.TIMEOUT, g.name, g.joints, np.zeros((0, g.size)),
                            time.perf_counter() - t0, planner,
                            "the exact check rejected a waypoint the fast check accepted",
                            processor_time=budget_clock() - b0)
        if not self.certify:
            return Plan(PlanStatus.SOLVED, g.name, g.joints, waypoints,
                        time.perf_counter() - t0, planner, "", query.full(waypoints[-1]),
                        processor_time=budget_clock() - b0)
        certified, refused = self._certified(query, waypoints, planner, until, REPAIR_DEPTH)
        if certified is None:
            assert refused is not None
            return Plan(PlanStatus.NOT_CERTIFIED, g.name, g.joints, np.zeros((0, g.size)),
                        time.perf_counter() - t0, planner,
                        f"the path found for '{g.name}' could not be proved collision-free "
                        f"and no detour that could was found in time: {refused}",
                        processor_time=budget_clock() - b0)
        waypoints = query.unwrapped(certified)
        return Plan(PlanStatus.SOLVED, g.name, g.joints, waypoints, time.perf_counter() - t0,
                    planner, "", query.full(waypoints[-1]), processor_time=budget_clock() - b0)

    def _certified(self, query: _Query, waypoints: FloatArray, planner: str, until: float,
                   depth: int) -> tuple[FloatArray | None, str | None]:
        """``waypoints`` (N, k) with every edge proved collision-free
        (:class:`~taskmatrix.skills.pinocchio.certify.EdgeCertifier`), and None; or None and
        why not. An edge not proved (too close to prove, or through an obstacle between the
        samples the check at the resolution took) is replaced by a path between its ends
        searched at the resolution before ``until``, itself certified the same way, at most
        ``depth`` detours deep.
        """
        cert = certifier(query.checker)  # type: ignore[arg-type]
        out = [waypoints[0]]
        for k, (a, b) in enumerate(zip(waypoints[:-1], waypoints[1:], strict=True)):
            proof = cert.prove(query.full(a), query.full(b))
            if proof.proved:
                out.append(b)
                continue
            pair = proof.pair or ("", "")
            why = (f"edge {k} {'collides' if proof.in_collision else 'is not provable'} "
                   f"at {proof.s:.4f} of its length ({pair[0]} ~ {pair[1]}, "
                   f"{1000 * proof.clearance:.3f} mm)")
            if depth <= 0:
                return None, why
            detour = self._search(query, a, [b], planner, until, query.resolution)
            if detour is None:
                return None, why
            fixed, refused = self._certified(query, detour, planner, until, depth - 1)
            if fixed is None:
                return None, refused
            out.extend(fixed[1:])
        return np.array(out), None

    def _checker(self, state: WorldState, g: Group, named: bool, ignore: Sequence[Ignore]
                 ) -> tuple[object, CheckCosts]:
        """The collision checker for this world and group, and its checks' costs, reused
        while the world is the same.

        A checker precomputes everything the group's motion cannot change, which costs far
        more than a plan (its certifier is made with it); it is kept for the same scene (the
        same ``Scene``: its objects' shapes, not only their names), the same joints outside
        the group, the same object poses, attachments and ignored objects. The costs are
        measured on a group's first checker and kept for the group: they are the robot's
        more than the world's.
        """
        outside = np.delete(state.q, g.q_indices)
        key = (
            id(state.scene),  # the scene is kept with the checker: its id is not reused
            g.name, tuple(sorted(ignore, key=repr)), outside.tobytes(),
            tuple((n, p.translation.tobytes(), p.rotation.tobytes())
                  for n, p in sorted(state.object_poses.items())),
            tuple(sorted((s, a.object, a.T_hand_object.matrix().tobytes())
                         for s, a in state.attachments.items())),
            tuple(sorted(state.removed)),
        )
        cached = self._checkers.get(key)
        if cached is None:
            checker = self.collision.checker(  # type: ignore[attr-defined]
                state, group=g.name if named else None, ignore=list(ignore))
            if self.certify:
                certifier(checker)  # its proofs' set-up too (pairs' motion weights, hulls)
            costs = self._group_costs.get((g.name, named))
            if costs is None:
                costs = self._group_costs[(g.name, named)] = self._costs(checker, state.q, g)
            cached = (checker, costs, state.scene)
            if len(self._checkers) >= 8:
                self._checkers.pop(next(iter(self._checkers)))
            self._checkers[key] = cached
        return cached[0], cached[1]

    def _costs(self, checker: object, q: FloatArray, g: Group) -> CheckCosts:
        if self.checks == "exact":
            return CheckCosts(0.0, 1.0, 1.0)
        if self.checks == "fast":
            return CheckCosts(1.0, 0.0, 0.0)
        lower, upper = self.robot.lower[g.q_indices], self.robot.upper[g.q_indices]
        return measure_costs(checker, np.asarray(q, dtype=float), g.q_indices, lower, upper)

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
        """The first three pairs in contact at ``q``: a held object's first, then the
        scene's, then the robot's own (what stands in the way before an elbow on a hip).
        """
        report = checker.report(q)  # type: ignore[attr-defined]
        rank = {"attached": 0, "scene": 1}
        contacts = sorted(report.contacts, key=lambda c: rank.get(c.kind, 2))
        pairs = [f"{c.first} ~ {c.second}" for c in contacts[:3]]
        return ", ".join(pairs) if pairs else "no exact contact (conservative check)"
