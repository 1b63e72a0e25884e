"""Planning benchmark: our planner against a strong and a naive OMPL baseline, on easy and
hard queries.

The planners, on the same queries, each given :data:`BUDGET` (1 s) of processor time:

- ``ours``: :class:`taskmatrix.skills.pinocchio.planning.OmplPlanner` as a task makes it
  (RRTConnect; validity the exact check's, the fast sphere check batched first where it is
  measured cheaper; a direct edge tried first; the search checks edges at 4 x 0.01 rad, the
  path it finds at 0.01 rad; OMPL's vertex reduction and rope shortcuts);
- ``strong``: OMPL RRTConnect over the *same* group-restricted exact check with the broad
  phase (the collision skill's checker for the group, ``PinocchioCollision.checker(state,
  group=...)``: its ``exact_in_collision``, the very checker ours uses), the same
  straight-edge try first (the direct edge sampled at 0.01 rad, max-norm, in bisection
  order), OMPL's discrete motion validator at ``0.01 * sqrt(k)`` rad and OMPL's simplifier
  (``reduceVertices``, ``ropeShortcutPath``) on what the search finds;
- ``naive``: as the benchmark's baseline always was: Pinocchio's ``computeCollisions``
  over every pair of the whole model and the scene (:class:`bench.naive.IndependentCheck`,
  no broad phase, no group restriction), no straight-edge try, OMPL's motion validator and
  simplifier as ``strong``.

The query sets (:func:`query_sets`):

- ``bundled``: TALOS right arm + torso in the living room, collision-free goals around the
  rest posture, from the rest posture (:func:`queries`): mostly a straight line;
- ``ROBOT/FAMILY``: the hard sets :mod:`bench.hard_problems` generates for TALOS, G1 and the
  Panda (shelves, cages, under a table, narrow passages), written as MoveIt planning scenes
  and requests under ``<results>/planning_problems/`` and read back as ``--moveit`` reads
  any directory;
- with ``--moveit DIR``: every request of every MoveIt planning scene under ``DIR``
  (:func:`bench.hard_problems.moveit_problems`), one set per robot, instead of the above.

Per set and planner: solved (a path within the budget), median, mean and p95 of the
processor time of every query (solved or not), the median path length (radians, joint space),
the colliding paths, and the ratios strong / ours and naive / ours of the median and p95.
Every path a planner returns is re-checked apart from how it was planned (:func:`recheck`):
by :func:`~taskmatrix.runtime.api.validate_path`'s proof that no configuration along an
edge collides, and by the independent exact check (:class:`bench.naive.IndependentCheck`)
every 0.001 rad. ``hard`` pools the hard sets.

Beside it, path simplifiers side by side on the same raw paths (:func:`compare_simplifiers`,
the variants in :data:`SIMPLIFIERS`) for bundled-scene queries whose straight edge is blocked:
our own random shortcuts against OMPL's ``PathSimplifier`` as the planner uses it and other
ways; each result checked once more, every edge at the resolution.

Run: ``taskmatrix bench planning [--quick] [--moveit DIR] [--json]`` (writes
``bench/results/planning.json``; a quick run ``bench/results/quick/planning.json``).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from ompl import base as ob
from ompl import geometric as og

from bench.common import results_dir, write_result
from bench.hard_problems import FAMILIES, ROBOTS, LoadedProblem, generate, moveit_problems
from bench.naive import IndependentCheck
from taskmatrix.robot.model import Group, Robot, load_robot
from taskmatrix.runtime.api import validate_path
from taskmatrix.skills.pinocchio.collision import PinocchioCollision
from taskmatrix.skills.pinocchio.planning import (
    SHORTCUT_EFFORT,
    OmplPlanner,
    _Query,
    _rope,
    bisection_order,
    ompl_simplified,
    shortcut_path,
)
from taskmatrix.skills.pinocchio.world import initial_state
from taskmatrix.world.scene import load_scene
from taskmatrix.world.state import WorldState

SCENE = "examples/scenes/living_room.yaml"
GROUP = "r_arm_torso"
RESOLUTION = 0.01
"""The planner's default edge resolution (radians, max-norm), the simplifiers' check's too."""
BUDGET = 1.0
"""Seconds of processor time a query may take (and OMPL's ``simplify``)."""
SIMPLIFIERS = ("ours", "ompl", "ompl_unbounded", "ompl_simplify", "ompl_rope_1")
"""``ours``: :func:`shortcut_path`; ``ompl``: what the planner does,
:func:`~taskmatrix.skills.pinocchio.planning.ompl_shortcuts` (``reduceVertices``, then
``ropeShortcutPath`` at ``ROPE_STEP``, 0.5 rad, its checks at most ``SHORTCUT_EFFORT`` times
the path's samples); ``ompl_unbounded``: the same without that bound; ``ompl_simplify``:
``PathSimplifier.simplify`` within :data:`BUDGET`; ``ompl_rope_1``: ``reduceVertices`` then
``ropeShortcutPath`` at its default step, 1 rad, as the baseline does. For each OMPL one, the
edges OMPL's motion check did not pass (the pieces of the edges it cut) are checked at the
resolution as part of it, and a result with one not free is not kept (``not_kept``)."""


PLANNERS = ("ours", "strong", "naive")
TARGETS = {"solved_rate": 0.99, "median_ms": 4.0, "p95_ms": 40.0, "colliding": 0,
           "strong_vs_ours_median": 10.0}
"""Issue 17's acceptance on the hard sets: solved, median and p95 (processor ms), colliding
paths, and ours at least this many times faster than the strong baseline at the median."""
SEED = 0
"""The hard sets' seed (the same files every run)."""


def queries(robot: Robot, state: WorldState, exact: Any, n: int, seed: int) -> list[np.ndarray]:
    """Collision-free goals of the group around the rest posture."""
    g = robot.group(GROUP)
    rng = np.random.default_rng(seed)
    lo, hi = robot.lower[g.q_indices], robot.upper[g.q_indices]
    rest = state.q[g.q_indices]
    out: list[np.ndarray] = []
    while len(out) < n:
        x = np.clip(rest + rng.uniform(-1.2, 1.2, g.size), lo, hi)
        q = state.q.copy()
        q[g.q_indices] = x
        if not exact.exact_in_collision(q):
            out.append(x)
    return out


def _ompl_plan(robot: Robot, g: Group, state: WorldState, goals: list[np.ndarray],
               valid: Any, budget: float) -> tuple[bool, np.ndarray]:
    """OMPL RRTConnect from ``state``'s group values to any of ``goals`` with ``valid(x)``
    (the group's values) as validity, OMPL's discrete motion validator at ``0.01 * sqrt(k)``
    rad, and OMPL's simplifier (``reduceVertices``, ``ropeShortcutPath``) on what it finds;
    the search stops once ``budget`` processor seconds have passed since the call."""
    until = time.process_time() + budget
    k = g.size
    space = ob.RealVectorStateSpace(k)
    bounds = ob.RealVectorBounds(k)
    lower, upper = robot.sample_lower[g.q_indices], robot.sample_upper[g.q_indices]
    for i in range(k):
        bounds.setLow(i, float(lower[i]))
        bounds.setHigh(i, float(upper[i]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    x = np.empty(k)

    def checker(s: Any) -> bool:
        for i in range(k):
            x[i] = s[i]
        return bool(valid(x))

    si.setStateValidityChecker(checker)
    si.setStateValidityCheckingResolution(0.01 * np.sqrt(k) / space.getMaximumExtent())
    si.setup()
    pdef = ob.ProblemDefinition(si)
    start = si.allocState()
    for i in range(k):
        start[i] = float(state.q[g.q_indices][i])
    pdef.addStartState(start)
    targets = ob.GoalStates(si)
    for goal in goals:
        s = si.allocState()
        for i in range(k):
            s[i] = float(goal[i])
        targets.addState(s)
    pdef.setGoal(targets)
    planner = og.RRTConnect(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    planner.solve(ob.PlannerTerminationCondition(lambda: time.process_time() > until))
    if not pdef.hasExactSolution():
        return False, np.zeros((0, k))
    path = pdef.getSolutionPath()
    simplifier = og.PathSimplifier(si)
    simplifier.reduceVertices(path)
    simplifier.ropeShortcutPath(path)
    return True, np.array([[path.getState(j)[i] for i in range(k)]
                           for j in range(path.getStateCount())])


def strong_plan(robot: Robot, g: Group, state: WorldState, goals: list[np.ndarray],
                checker: Any, budget: float) -> tuple[bool, np.ndarray]:
    """The strong baseline: the direct edge to each goal first (its samples at
    :data:`RESOLUTION`, max-norm, in bisection order, by the checker's exact check), then
    :func:`_ompl_plan` over the same exact check."""
    q = state.q.copy()
    idx = g.q_indices
    exact = checker.exact_in_collision

    def valid(x: np.ndarray) -> bool:
        q[idx] = x
        return not exact(q)

    start = state.q[idx]
    for goal in goals:
        if not valid(goal):
            continue
        n = max(1, int(np.ceil(np.max(np.abs(goal - start)) / RESOLUTION)))
        s = np.linspace(0.0, 1.0, n + 1)[1:]
        if all(valid(start + s[i] * (goal - start)) for i in bisection_order(n)):
            return True, np.array([start, goal])
    return _ompl_plan(robot, g, state, goals, valid, budget)


def naive_plan(robot: Robot, g: Group, state: WorldState, goals: list[np.ndarray],
               naive: IndependentCheck, budget: float) -> tuple[bool, np.ndarray]:
    """The naive baseline: :func:`_ompl_plan` with ``computeCollisions`` over every pair of
    the whole model and the scene as validity, no straight-edge try."""
    q = state.q.copy()
    idx = g.q_indices

    def valid(x: np.ndarray) -> bool:
        q[idx] = x
        return not pin.computeCollisions(robot.model, naive.data, naive.gm, naive.gd, q, True)

    return _ompl_plan(robot, g, state, goals, valid, budget)


FINE_STEP = 0.001
"""Radians (max-norm): the independent sampled re-check of every returned path, ten times
finer than the planner's resolution."""


def recheck_path(robot: Robot, g: Group, state: WorldState, path: np.ndarray,
                 independent: IndependentCheck, checker: Any) -> dict[str, Any]:
    """One path (M, k) of group ``g`` re-checked two ways, apart from how it was planned:
    :func:`~taskmatrix.runtime.api.validate_path`'s proof (on the collision skill's checker
    of the world) and the independent exact check (:class:`IndependentCheck`, built apart
    from the collision skill) at every :data:`FINE_STEP` along each edge."""
    t0 = time.process_time()
    proof = validate_path(checker, g.name, path)
    ms = 1000 * (time.process_time() - t0)
    t1 = time.process_time()
    hits = independent.path_hits(state.q, g, path, step=FINE_STEP, broad_phase=True)
    return {"certified": bool(proof.certified), "proof_collides": bool(proof.in_collision),
            "sampled_colliding": hits > 0, "colliding": bool(proof.in_collision or hits > 0),
            "proof_ms": ms, "sampled_ms": 1000 * (time.process_time() - t1)}


def recheck(robot: Robot, state: WorldState, paths: list[np.ndarray],
            independent: IndependentCheck, checker: Any, group: str = "") -> dict[str, Any]:
    """Paths (M, k) of ``group`` (:data:`GROUP` by default) re-checked (:func:`recheck_path`)
    and counted: ``certified``, ``not_certified`` (of them ``proof_collides``: a
    configuration in collision found), ``sampled_colliding`` (a sample in collision), and
    ``colliding`` (either found one); the processor milliseconds of the proof (median, max)."""
    g = robot.group(group or GROUP)
    return summarise_rechecks([recheck_path(robot, g, state, p, independent, checker)
                               for p in paths])


def summarise_rechecks(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The counts of :func:`recheck` from :func:`recheck_path`'s rows."""
    ms = [r["proof_ms"] for r in rows]
    certified = sum(r["certified"] for r in rows)
    return {"paths": len(rows), "certified": certified, "not_certified": len(rows) - certified,
            "proof_collides": sum(r["proof_collides"] for r in rows),
            "sampled_colliding": sum(r["sampled_colliding"] for r in rows),
            "colliding": sum(r["colliding"] for r in rows), "fine_step_rad": FINE_STEP,
            "proof_ms_median": float(np.median(ms)) if ms else 0.0,
            "proof_ms_max": float(np.max(ms)) if ms else 0.0}


def blocked_pairs(robot: Robot, query: _Query, state: WorldState, exact: Any, n: int,
                  seed: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Start and goal pairs, both collision-free around the rest posture, whose straight edge
    is in collision at the resolution: queries that always need the search."""
    out: list[tuple[np.ndarray, np.ndarray]] = []
    rng_seed = seed
    while len(out) < n:
        drawn = queries(robot, state, exact, 2 * n, seed=rng_seed)
        rng_seed += 1000
        for a, b in zip(drawn[0::2], drawn[1::2], strict=True):
            if len(out) < n and not query.edge_free(a, b):
                out.append((a, b))
    return out


def _simplify(simplifier: Any, path: Any) -> None:
    until = time.process_time() + BUDGET
    simplifier.simplify(path, ob.PlannerTerminationCondition(lambda: time.process_time() > until))


def _rope_default(simplifier: Any, path: Any) -> None:
    simplifier.reduceVertices(path)
    simplifier.ropeShortcutPath(path)


OMPL_VARIANTS = {"ompl": _rope, "ompl_unbounded": _rope, "ompl_simplify": _simplify,
                 "ompl_rope_1": _rope_default}


def simplify(name: str, query: _Query, raw: np.ndarray, seed: int) -> tuple[np.ndarray, bool]:
    """The path (M, k) simplifier ``name`` (one of :data:`SIMPLIFIERS`) makes of ``raw``, and
    whether it kept it (False: an edge of OMPL's result failed the check, ``raw`` is kept)."""
    if name == "ours":
        return shortcut_path(raw, query.edge_free, np.random.default_rng(seed)), True
    effort = SHORTCUT_EFFORT if name == "ompl" else float("inf")
    path, free = ompl_simplified(query, raw, OMPL_VARIANTS[name], effort=effort)
    return (path, True) if free else (raw, False)


def _length(path: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))


def compare_simplifiers(robot: Robot, state: WorldState, planner: OmplPlanner,
                        pairs: list[tuple[np.ndarray, np.ndarray]], budget: float,
                        seed: int) -> dict[str, Any]:
    """Every simplifier on the same raw paths of ``pairs`` (start, goal of the group).

    Returns, by subset (``straight``, ``searched``), the number of queries and per simplifier
    the median and mean length (rad), the median ratio of its length to ours, the processor
    milliseconds of the simplification (median, total, median ratio to ours), how many of
    its results were not kept (an OMPL one with a piece not free), and the processor
    milliseconds of checking every edge of the result again at the resolution (median) with
    how many failed. Queries whose raw plan failed are counted apart.
    """
    g = robot.group(GROUP)
    rows: dict[str, list[dict[str, dict[str, float]]]] = {"straight": [], "searched": []}
    unsolved = 0
    for k, (start, goal) in enumerate(pairs):
        st = state.copy()
        st.q[g.q_indices] = start
        raw = planner.plan(st, GROUP, goal, time_budget=budget, resolution=RESOLUTION,
                           shortcut=False)
        if not raw.ok:
            unsolved += 1
            continue
        checker, costs = planner._checker(st, g, True, ())
        query = _Query(robot, g, st.q, checker, costs, RESOLUTION)
        row: dict[str, dict[str, float]] = {}
        for name in SIMPLIFIERS:
            t0 = time.process_time()
            path, kept = simplify(name, query, raw.path, seed + k)
            t1 = time.process_time()
            free = all(query.edge_free(a, b) for a, b in zip(path[:-1], path[1:], strict=True))
            t2 = time.process_time()
            row[name] = {"length": _length(path), "ms": 1000 * (t1 - t0),
                         "check_ms": 1000 * (t2 - t1), "free": float(free),
                         "kept": float(kept), "waypoints": float(len(path))}
        rows["straight" if len(raw.path) == 2 else "searched"].append(row)
    out: dict[str, Any] = {"queries": len(pairs), "unsolved": unsolved}
    for subset, subset_rows in rows.items():
        figures: dict[str, Any] = {"queries": len(subset_rows)}
        for name in SIMPLIFIERS if subset_rows else ():
            length = [r[name]["length"] for r in subset_rows]
            ms = [r[name]["ms"] for r in subset_rows]
            check = [r[name]["check_ms"] for r in subset_rows]
            ratio = [r[name]["length"] / r["ours"]["length"] for r in subset_rows]
            time_ratio = [r[name]["ms"] / r["ours"]["ms"] for r in subset_rows
                          if r["ours"]["ms"] > 0.5]
            figures[name] = {
                "length_median_rad": float(np.median(length)),
                "length_mean_rad": float(np.mean(length)),
                "length_vs_ours_median": float(np.median(ratio)),
                "ms_median": float(np.median(ms)),
                "ms_total": float(np.sum(ms)),
                "check_ms_median": float(np.median(check)),
                "ms_vs_ours_median": float(np.median(time_ratio)) if time_ratio else None,
                "waypoints_median": float(np.median([r[name]["waypoints"]
                                                     for r in subset_rows])),
                "not_kept": int(sum(r[name]["kept"] == 0.0 for r in subset_rows)),
                "failed_check": int(sum(r[name]["free"] == 0.0 for r in subset_rows)),
            }
        out[subset] = figures
    return out


def bundled_problems(robot: Robot, collision: PinocchioCollision, n: int
                     ) -> list[LoadedProblem]:
    """The bundled set: TALOS's group :data:`GROUP` in the living room, ``n`` goals around
    the rest posture (:func:`queries`), each from the rest posture."""
    state = initial_state(robot, load_scene(SCENE))
    exact = collision.checker(state)
    return [LoadedProblem(f"bundled/{k:03d}", robot, state, GROUP, [goal], (), Path(SCENE),
                          Path(""))
            for k, goal in enumerate(queries(robot, state, exact, n, seed=2))]


def hard_problems(count: int, directory: Path, robots: dict[str, Robot],
                  collisions: dict[str, PinocchioCollision]
                  ) -> tuple[dict[str, list[LoadedProblem]], dict[str, dict[str, Any]]]:
    """The hard sets, generated (:func:`bench.hard_problems.generate`, ``count`` problems a
    robot and family, seed :data:`SEED`) into ``directory`` and read back from its files as
    ``--moveit`` reads them; by set name ``ROBOT/FAMILY``, with how each was generated."""
    sets: dict[str, list[LoadedProblem]] = {}
    generated: dict[str, dict[str, Any]] = {}
    for name in ROBOTS:
        robot = robots.setdefault(name, load_robot(name))
        collision = collisions.setdefault(name, PinocchioCollision(robot))
        for family in FAMILIES:
            t0 = time.process_time()
            made = generate(name, family, count, SEED, directory, budget=BUDGET,
                            collision=collision)
            loaded = moveit_problems(directory / name, {name: robot},
                                     lambda r: None)
            wanted = {p.request for p in made.problems}
            sets[f"{name}/{family}"] = [p for p in loaded if p.request in wanted]
            generated[f"{name}/{family}"] = {
                "group": made.group, "problems": len(made.problems), "scenes": made.scenes,
                "scenes_redrawn": made.scenes_redrawn, "goals_redrawn": made.goals_redrawn,
                "from_rest": sum(p.start_kind == "rest" for p in made.problems),
                "from_goal": sum(p.start_kind == "goal" for p in made.problems),
                "generation_s": round(time.process_time() - t0, 2),
                "directory": str(directory / name)}
    return sets, generated


class _Bench:
    """The planners of each robot, the checkers of each world (made before any timing)."""

    def __init__(self) -> None:
        self.planners: dict[str, OmplPlanner] = {}
        self.collisions: dict[str, PinocchioCollision] = {}
        self.naive: dict[int, IndependentCheck] = {}

    def planner(self, robot: Robot) -> OmplPlanner:
        if robot.name not in self.planners:
            collision = self.collisions.setdefault(robot.name, PinocchioCollision(robot))
            self.planners[robot.name] = OmplPlanner(robot, collision, seed=1)
        return self.planners[robot.name]

    def run(self, p: LoadedProblem) -> dict[str, Any]:
        """Each planner on problem ``p``: processor ms, solved, length, the re-check."""
        robot = p.robot
        g = robot.group(p.group)
        row: dict[str, Any] = {"label": p.label, "refused": p.refused}
        if not p.goals:
            return row
        planner = self.planner(robot)
        # the world's checker, set up once a world as a task's first plan would (not timed)
        checker, _ = planner._checker(p.state, g, True, p.ignore)
        key = id(p.state.scene)
        if key not in self.naive:
            self.naive[key] = IndependentCheck(robot, p.state, ignore=p.ignore)
        naive = self.naive[key]
        for name in PLANNERS:
            t0 = time.process_time()
            if name == "ours":
                plan = planner.plan(p.state, p.group, p.goals, time_budget=BUDGET,
                                    ignore=p.ignore)
                ok, path, seconds = plan.ok, plan.path, plan.processor_time
            elif name == "strong":
                ok, path = strong_plan(robot, g, p.state, p.goals, checker, BUDGET)
                seconds = time.process_time() - t0
            else:
                ok, path = naive_plan(robot, g, p.state, p.goals, naive, BUDGET)
                seconds = time.process_time() - t0
            entry: dict[str, Any] = {"ms": 1000 * seconds, "found": bool(ok),
                                     "solved": bool(ok) and seconds <= BUDGET}
            if ok:
                entry["length"] = _length(path)
                entry["waypoints"] = len(path)
                entry["recheck"] = recheck_path(robot, g, p.state, path, naive, checker)
            row[name] = entry
        return row


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Per planner: queries, solved (within the budget), the processor ms of every query
    (median, mean, p95), the median path length, the re-check's counts; and the ratios."""
    planned = [r for r in rows if "ours" in r]
    out: dict[str, Any] = {"problems": len(rows), "refused": len(rows) - len(planned),
                           "planners": {}}
    for name in PLANNERS:
        entries = [r[name] for r in planned]
        ms = [e["ms"] for e in entries]
        lengths = [e["length"] for e in entries if e["found"]]
        checks = [e["recheck"] for e in entries if e["found"]]
        solved = sum(e["solved"] for e in entries)
        out["planners"][name] = {
            "queries": len(entries), "solved": solved,
            "solved_rate": solved / len(entries) if entries else 0.0,
            "median_ms": float(np.median(ms)) if ms else 0.0,
            "mean_ms": float(np.mean(ms)) if ms else 0.0,
            "p95_ms": float(np.percentile(ms, 95)) if ms else 0.0,
            "path_length_median_rad": float(np.median(lengths)) if lengths else 0.0,
            "straight": sum(e.get("waypoints") == 2 for e in entries),
            "recheck": summarise_rechecks(checks),
            "colliding": sum(c["colliding"] for c in checks),
        }
    f = out["planners"]
    ratios = {}
    for base in ("strong", "naive"):
        for stat in ("median_ms", "p95_ms"):
            ours = f["ours"][stat]
            ratios[f"{base}_vs_ours_{stat[:-3]}"] = f[base][stat] / ours if ours > 0 else None
    out["ratios"] = ratios
    return out


def _targets(hard: dict[str, Any]) -> dict[str, Any]:
    """Issue 17's targets beside ours on the pooled hard sets, and whether each is met."""
    ours = hard["planners"]["ours"]
    figures = {"solved_rate": ours["solved_rate"], "median_ms": ours["median_ms"],
               "p95_ms": ours["p95_ms"], "colliding": ours["colliding"],
               "strong_vs_ours_median": hard["ratios"]["strong_vs_ours_median"]}
    met = {"solved_rate": figures["solved_rate"] >= TARGETS["solved_rate"],
           "median_ms": figures["median_ms"] <= TARGETS["median_ms"],
           "p95_ms": figures["p95_ms"] <= TARGETS["p95_ms"],
           "colliding": figures["colliding"] == 0,
           "strong_vs_ours_median": (figures["strong_vs_ours_median"] or 0.0)
           >= TARGETS["strong_vs_ours_median"]}
    return {"target": TARGETS, "ours": figures, "met": met}


def run(quick: bool = False, moveit: str | None = None, bundled: int | None = None,
        hard: int | None = None, simplifiers: int | None = None, progress: bool = True
        ) -> dict[str, Any]:
    """Run the three planners on the query sets (see the module's docstring); return the
    figures. ``bundled``, ``hard`` (a robot and family) and ``simplifiers`` (blocked pairs)
    are the counts (by default 30, 30, 10; quick 8, 5, 5); with ``moveit`` a directory of
    MoveIt scenes and requests is the only set."""
    n_bundled = bundled if bundled is not None else (8 if quick else 30)
    n_hard = hard if hard is not None else (5 if quick else 30)
    n_blocked = simplifiers if simplifiers is not None else (5 if quick else 10)
    bench = _Bench()
    robots: dict[str, Robot] = {}
    sets: dict[str, list[LoadedProblem]] = {}
    generated: dict[str, dict[str, Any]] = {}
    if moveit is not None:
        from taskmatrix.skills.pinocchio import make_skills

        skills: dict[str, Any] = {}
        for p in moveit_problems(Path(moveit), robots,
                                 lambda r: skills.setdefault(r.name, make_skills(r))):
            sets.setdefault(f"moveit/{p.robot.name}", []).append(p)
    else:
        talos = robots.setdefault("talos", load_robot("talos"))
        collision = bench.collisions.setdefault("talos", PinocchioCollision(talos))
        sets["bundled"] = bundled_problems(talos, collision, n_bundled)
        directory = results_dir(quick) / "planning_problems"
        hard_sets, generated = hard_problems(n_hard, directory, robots, bench.collisions)
        sets.update(hard_sets)
    rows: dict[str, list[dict[str, Any]]] = {}
    for name, problems in sets.items():
        rows[name] = [bench.run(p) for p in problems]
        if progress:
            print(f"bench planning: {name} done, {time.process_time():.0f} s of processor time "
                  "so far", file=sys.stderr, flush=True)
    result: dict[str, Any] = {"config": {
        "quick": quick, "budget_s": BUDGET, "resolution_rad": RESOLUTION, "seed": SEED,
        "moveit": moveit, "bundled": n_bundled, "hard_per_robot_and_family": n_hard,
        "clock": "processor time (time.process_time) of the planning process"}}
    summaries: dict[str, Any] = {}
    for name, problems in sets.items():
        first = problems[0] if problems else None
        summaries[name] = {"robot": first.robot.name if first else "",
                           "group": first.group if first else "",
                           **summarise(rows[name]), **({"generated": generated[name]}
                                                       if name in generated else {})}
    result["sets"] = summaries
    hard_names = [n for n in sets if n != "bundled"]
    if hard_names:
        pooled = summarise([r for n in hard_names for r in rows[n]])
        result["hard"] = pooled
        result["hard_by_robot"] = {
            robot: summarise([r for n in hard_names if summaries[n]["robot"] == robot
                              for r in rows[n]])
            for robot in dict.fromkeys(summaries[n]["robot"] for n in hard_names)}
        result["targets"] = _targets(pooled)
    result["queries"] = {name: rows[name] for name in rows}
    if moveit is not None:  # written as planning_moveit.json, beside the benchmark's own
        result["result_name"] = "planning_moveit"
    if "bundled" in summaries:
        f = summaries["bundled"]["planners"]
        result["robots"] = {"talos": {  # the report's and the plot's summary: the bundled set
            "group": GROUP, "queries": summaries["bundled"]["problems"],
            "solved_rate": f["ours"]["solved_rate"], "median_ms": f["ours"]["median_ms"],
            "p95_ms": f["ours"]["p95_ms"],
            "path_length_rad": f["ours"]["path_length_median_rad"],
            "baseline_solved_rate": f["naive"]["solved_rate"],
            "baseline_median_ms": f["naive"]["median_ms"],
            "baseline_p95_ms": f["naive"]["p95_ms"],
            "baseline_path_length_rad": f["naive"]["path_length_median_rad"],
            "speedup": summaries["bundled"]["ratios"]["naive_vs_ours_median"]}}
        talos = robots["talos"]
        state = sets["bundled"][0].state
        planner = bench.planner(talos)
        g = talos.group(GROUP)
        checker, costs = planner._checker(state, g, True, ())
        query = _Query(talos, g, state.q, checker, costs, RESOLUTION)
        result["simplifiers"] = {"blocked": compare_simplifiers(
            talos, state, planner, blocked_pairs(talos, query, state, checker, n_blocked,
                                                 seed=3), BUDGET, seed=200)}
    return result


def _row(name: str, planner: str, f: dict[str, Any], ratios: dict[str, Any] | None) -> list[str]:
    ratio = ""
    if ratios is not None and planner == "ours":
        def r(x: Any) -> str:
            return "-" if x is None else f"{x:.1f}"
        ratio = (f"strong/ours {r(ratios['strong_vs_ours_median'])} / "
                 f"{r(ratios['strong_vs_ours_p95'])}, naive/ours "
                 f"{r(ratios['naive_vs_ours_median'])} / {r(ratios['naive_vs_ours_p95'])}")
    return [name, planner, f"{f['solved']}/{f['queries']}", f"{f['median_ms']:.1f}",
            f"{f['mean_ms']:.1f}", f"{f['p95_ms']:.1f}", f"{f['path_length_median_rad']:.2f}",
            str(f["colliding"]), ratio]


def format_table(result: dict[str, Any]) -> str:
    """Per set and planner: solved, processor ms (median, mean, p95), path length, colliding
    paths, the ratios at the median / p95; the pooled hard sets and the targets; then the
    simplifiers."""
    header = ["set", "planner", "solved", "median ms", "mean ms", "p95 ms", "length rad",
              "colliding", "ratios (median / p95)"]
    table = [header]
    blocks = list(result.get("sets", {}).items())
    if "hard" in result:
        blocks += [(f"hard: {robot}", f) for robot, f in result.get("hard_by_robot", {}).items()]
        blocks.append(("hard: all", result["hard"]))
    for name, s in blocks:
        for planner in PLANNERS:
            table.append(_row(name, planner, s["planners"][planner], s["ratios"]))
    widths = [max(len(r[i]) for r in table) for i in range(len(header))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
             for r in table]
    generated = {n: s["generated"] for n, s in result.get("sets", {}).items() if "generated" in s}
    if generated:
        lines += ["", "hard sets generated (scenes, scenes redrawn, goals redrawn): " + "; ".join(
            f"{n} {g['scenes']}, {g['scenes_redrawn']}, {g['goals_redrawn']}"
            for n, g in generated.items())]
    t = result.get("targets")
    if t:
        lines += ["", "issue 17's targets on the hard sets (ours / target / met): " + "; ".join(
            f"{k} {t['ours'][k] if t['ours'][k] is None else round(t['ours'][k], 3)} / "
            f"{t['target'][k]} / {'yes' if t['met'][k] else 'no'}" for k in t["target"])]
    lines += ["", f"colliding: paths the proof (validate_path) or the independent exact check "
                  f"every {FINE_STEP} rad finds in collision"]
    lines += _simplifier_lines(result)
    return "\n".join(lines)


def _simplifier_lines(result: dict[str, Any]) -> list[str]:
    lines = ["", "simplifiers on the same raw paths (length: rad; ms: "
             "processor, OMPL's with the check of the pieces it leaves unchecked; not kept: "
             "results with a piece not free; check ms, failed check: every edge of the "
             "result checked again at the resolution; medians, ratios per query):"]
    header = ["queries", "subset", "n", "simplifier", "len median", "len mean", "len/ours",
              "ms median", "ms/ours", "not kept", "check ms", "failed check"]
    table = [header]
    for queries_name, by_subset in result.get("simplifiers", {}).items():
        for subset in ("straight", "searched"):
            figures = by_subset.get(subset, {})
            for name in SIMPLIFIERS:
                f = figures.get(name)
                if f is None:
                    continue
                table.append([queries_name, subset, str(figures["queries"]), name,
                              f"{f['length_median_rad']:.3f}", f"{f['length_mean_rad']:.3f}",
                              f"{f['length_vs_ours_median']:.3f}", f"{f['ms_median']:.1f}",
                              "-" if f["ms_vs_ours_median"] is None
                              else f"{f['ms_vs_ours_median']:.2f}",
                              str(f["not_kept"]), f"{f['check_ms_median']:.1f}",
                              str(f["failed_check"])])
    widths = [max(len(r[i]) for r in table) for i in range(len(header))]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in table]
    return lines


def main() -> None:
    """Run the full benchmark, write bench/results/planning.json, print the table."""
    result = run(quick=False)
    print(f"written to {write_result('planning', result)}")
    print(format_table(result))


if __name__ == "__main__":
    main()
