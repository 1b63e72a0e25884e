"""Planning benchmark: our planner against a naive OMPL baseline on the same queries.

The same reach-style queries (TALOS right arm + torso in the living room: collision-free
goals around the rest posture, from the rest posture) are solved by

- ours: :class:`taskmatrix.skills.pinocchio.planning.OmplPlanner` (RRTConnect; validity is
  the exact check's, the fast sphere check batched first where it is measured cheaper;
  edge samples in bisection order; the search checks edges at 4 x 0.01 rad and the path it
  finds is checked at 0.01 rad), and
- the baseline: OMPL RRTConnect with Pinocchio's full ``computeCollisions`` over the whole
  model and the scene as the state validity checker, OMPL's own discrete motion validator at
  a step of ``0.01 * sqrt(k)`` rad (the same samples as our max-norm step of 0.01 rad on a
  diagonal move), and OMPL's path simplifier (vertex reduction and rope shortcuts).

Beside it, in the same run, path simplifiers side by side (:func:`compare_simplifiers`, the
variants in :data:`SIMPLIFIERS`): our own random shortcuts
(:func:`~taskmatrix.skills.pinocchio.planning.shortcut_path`: greedy vertex reduction, then
30 random shortcuts, each checked with the two pieces of the edges it cuts), which the
planner used to make, against OMPL's ``PathSimplifier`` as the planner now uses it and two
other ways, on the same raw paths: the planner's own with shortcutting off (the search's
path, every edge checked at the resolution, detours included), for the bench's queries from
the rest posture (mostly a straight line: the direct edge needs no search, so there is
nothing to simplify) and for queries whose straight edge is blocked (the search always
runs). Each result is checked once more, every edge at the resolution by the planner's own
check; the figures are path length (radians, joint space), processor time of the
simplification and of that check, by subset (``straight``: the raw path is the direct edge;
``searched``: it is not).

Every path either planner returns is re-checked apart from how it was planned
(:func:`recheck`): by :func:`~taskmatrix.runtime.api.validate_path`'s proof that no
configuration along an edge collides, and by the independent exact check
(:class:`bench.naive.IndependentCheck`) every 0.001 rad; the colliding paths are counted per
planner (ours proves its paths before it returns them; the baseline samples at 0.01 rad).

Run: ``taskmatrix bench planning [--quick] [--json]`` (writes bench/results/planning.json).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import pinocchio as pin
from ompl import base as ob
from ompl import geometric as og

from bench.common import format_table as common_table
from bench.common import write_result
from bench.naive import IndependentCheck
from taskmatrix.robot.model import Robot, load_robot
from taskmatrix.runtime.api import validate_path
from taskmatrix.skills.pinocchio.collision import PinocchioCollision
from taskmatrix.skills.pinocchio.planning import (
    SHORTCUT_EFFORT,
    OmplPlanner,
    _Query,
    _rope,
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


def baseline_plan(robot: Robot, state: WorldState, geom: Any, goal: np.ndarray,
                  budget: float) -> tuple[bool, float, float, np.ndarray]:
    """The naive baseline: full computeCollisions as validity checker. Whether it found a
    path, the seconds, the path's length and the path (M, k) (empty when none)."""
    g = robot.group(GROUP)
    model, data = robot.model, robot.model.createData()
    gm, gd = geom
    q = state.q.copy()

    def valid(s: Any) -> bool:
        for i in range(g.size):
            q[g.q_indices[i]] = s[i]
        return not pin.computeCollisions(model, data, gm, gd, q, True)

    t0 = time.perf_counter()
    space = ob.RealVectorStateSpace(g.size)
    bounds = ob.RealVectorBounds(g.size)
    for i in range(g.size):
        bounds.setLow(i, float(robot.lower[g.q_indices][i]))
        bounds.setHigh(i, float(robot.upper[g.q_indices][i]))
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    si.setStateValidityChecker(valid)
    si.setStateValidityCheckingResolution(0.01 * np.sqrt(g.size) / space.getMaximumExtent())
    si.setup()
    pdef = ob.ProblemDefinition(si)
    start, target = si.allocState(), si.allocState()
    for i in range(g.size):
        start[i] = float(state.q[g.q_indices][i])
        target[i] = float(goal[i])
    pdef.setStartAndGoalStates(start, target)
    planner = og.RRTConnect(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    planner.solve(budget)
    if not pdef.hasExactSolution():
        return False, time.perf_counter() - t0, 0.0, np.zeros((0, g.size))
    path = pdef.getSolutionPath()
    simplifier = og.PathSimplifier(si)
    simplifier.reduceVertices(path)
    simplifier.ropeShortcutPath(path)
    elapsed = time.perf_counter() - t0
    pts = np.array([[path.getState(k)[i] for i in range(g.size)]
                    for k in range(path.getStateCount())])
    return True, elapsed, float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1))), pts


FINE_STEP = 0.001
"""Radians (max-norm): the independent sampled re-check of every returned path, ten times
finer than the planner's resolution."""


def recheck(robot: Robot, state: WorldState, paths: list[np.ndarray],
            independent: IndependentCheck, checker: Any) -> dict[str, Any]:
    """Every path (M, k) of :data:`GROUP` re-checked two ways, apart from how it was
    planned: :func:`~taskmatrix.runtime.api.validate_path`'s proof (on the collision skill's
    checker of the world) and the independent exact check (:class:`IndependentCheck`, built
    apart from the collision skill) at every :data:`FINE_STEP` along each edge. Counts of
    paths: ``certified``, ``not_certified`` (of them ``proof_collides``: a configuration in
    collision found), ``sampled_colliding`` (a sample in collision), and ``colliding``
    (either found one); the processor milliseconds of the proof (median, max)."""
    g = robot.group(GROUP)
    certified = proof_collides = sampled = colliding = 0
    ms = []
    for path in paths:
        t0 = time.process_time()
        proof = validate_path(checker, GROUP, path)
        ms.append(1000 * (time.process_time() - t0))
        hits = independent.path_hits(state.q, g, path, step=FINE_STEP)
        certified += proof.certified
        proof_collides += proof.in_collision
        sampled += hits > 0
        colliding += proof.in_collision or hits > 0
    return {"paths": len(paths), "certified": certified,
            "not_certified": len(paths) - certified, "proof_collides": proof_collides,
            "sampled_colliding": sampled, "colliding": colliding, "fine_step_rad": FINE_STEP,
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


def run(quick: bool = False) -> dict[str, Any]:
    """Run both planners on the same queries; return the figures."""
    n = 40 if quick else 200
    budget = BUDGET
    robot = load_robot("talos")
    state = initial_state(robot, load_scene(SCENE))
    collision = PinocchioCollision(robot)
    exact = collision.checker(state)
    goals = queries(robot, state, exact, n, seed=2)
    planner = OmplPlanner(robot, collision, seed=1)
    planner.plan(state, GROUP, goals[0])  # builds the group's checker once, as a task would
    ours_t, ours_ok, ours_len, ours_paths = [], 0, [], []
    for goal in goals:
        plan = planner.plan(state, GROUP, goal, time_budget=budget)
        ours_t.append(plan.planning_time)
        if plan.ok:
            ours_ok += 1
            ours_len.append(plan.length())
            ours_paths.append(plan.path)
    naive = IndependentCheck(robot, state)
    geom = (naive.gm, naive.gd)
    base_t, base_ok, base_len, base_paths = [], 0, [], []
    for goal in goals:
        ok, elapsed, length, path = baseline_plan(robot, state, geom, goal, budget)
        base_t.append(elapsed)
        if ok:
            base_ok += 1
            base_len.append(length)
            base_paths.append(path)
    # every returned path re-checked apart from its planner: the proof, and 0.001 rad samples
    proof_checker = collision.checker(state, group=GROUP)
    rechecked = {"ours": recheck(robot, state, ours_paths, naive, proof_checker),
                 "baseline": recheck(robot, state, base_paths, naive, proof_checker)}
    median, base_median = float(np.median(ours_t)), float(np.median(base_t))
    # the simplifiers on the same raw paths: the queries above, and blocked ones
    g = robot.group(GROUP)
    checker, costs = planner._checker(state, g, True, ())
    query = _Query(robot, g, state.q, checker, costs, RESOLUTION)
    rest = state.q[g.q_indices]
    simplifiers = {
        "from_rest": compare_simplifiers(robot, state, planner, [(rest, x) for x in goals],
                                         budget, seed=100),
        "blocked": compare_simplifiers(robot, state, planner,
                                       blocked_pairs(robot, query, state, exact,
                                                     10 if quick else 40, seed=3),
                                       budget, seed=200),
    }
    return {"simplifiers": simplifiers, "recheck": rechecked, "robots": {"talos": {
        "group": GROUP,
        "queries": n,
        "solved_rate": ours_ok / n,
        "median_ms": 1000 * median,
        "p95_ms": 1000 * float(np.percentile(ours_t, 95)),
        "path_length_rad": float(np.median(ours_len)) if ours_len else 0.0,
        "baseline_solved_rate": base_ok / n,
        "baseline_median_ms": 1000 * base_median,
        "baseline_p95_ms": 1000 * float(np.percentile(base_t, 95)),
        "baseline_path_length_rad": float(np.median(base_len)) if base_len else 0.0,
        "speedup": base_median / median,
    }}}


def format_table(result: dict[str, Any]) -> str:
    """The planners' table, the re-check of their paths, then the simplifiers' by query set
    and subset."""
    lines = [common_table(result), "", "returned paths re-checked (validate_path's proof; "
             f"the independent exact check every {FINE_STEP} rad):"]
    for name, f in result.get("recheck", {}).items():
        lines.append(f"  {name}: {f['paths']} paths, {f['certified']} certified, "
                     f"{f['not_certified']} not ({f['proof_collides']} found colliding), "
                     f"{f['sampled_colliding']} colliding at {f['fine_step_rad']} rad, "
                     f"{f['colliding']} colliding in all; proof {f['proof_ms_median']:.1f} ms "
                     f"median, {f['proof_ms_max']:.1f} max")
    lines += ["", "simplifiers on the same raw paths (length: rad; ms: "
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
    return "\n".join(lines)


def main() -> None:
    """Run the full benchmark, write bench/results/planning.json, print the table."""
    result = run(quick=False)
    print(f"written to {write_result('planning', result)}")
    print(format_table(result))


if __name__ == "__main__":
    main()
