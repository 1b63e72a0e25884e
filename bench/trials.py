"""Randomized trials of reach, grasp, position, put_down and pick_up on every bundled robot.

Each trial is a pure function of ``(robot, task, seed, feasible)``
(:mod:`taskmatrix.trials`): a room with a table, the object on it (a ball, a cup or a carton
of drawn sizes, 4-14 cm in from the edge), clutter on the table and the floor, the robot at
its spot give or take, its arms perturbed from rest. Infeasible trials put the object (or its
place) on a cabinet 2.3-2.4 m high, in a closed glass case, or inside a solid block; they
must end in ``task-failed``, in the expected state, with the expected kind of failure (its
reason naming the case, the block or the target where it must), within their processor budget.

The object of a feasible trial is of a family (:mod:`taskmatrix.trials.families`: upright
things, tools lying flat, phones and books lying flat, bottles with a neck, things by a wall
or under a shelf, tables of other heights and depths), in turn with the seed; an infeasible
trial may also put the object just beyond reach on a counter that spans the room.

Figures per robot and task (``trials``): ``feasible_success_rate`` (target >= 98 %, over the
trials whose set-up succeeded), ``plan_p50_ms``/``plan_p95_ms`` (processor time in the
deliberating skills), ``exec_p50_s``/``exec_p95_s`` (the robot's time), and
``infeasible_clean_failure_rate`` (target 100 %) with the time to fail
(``fail_p50_ms``/``fail_p95_ms``/``fail_max_ms``). Per family of object (``families``): the
feasible success over every robot and task, per robot and per task (target >= 98 % too), and
the kinds a robot's hands were measured not to take. ``outcomes`` holds every trial.

The trial set: per robot and task, the feasible trials have seeds ``N, N+1, ...`` and the
infeasible ones ``N, N+1, ...`` too (a trial's key says which it is); a quick run has one of
each, the feasible one of seed ``N``, the infeasible one of seed ``N`` plus the robot's index.
``N``, the first seed, is 0 unless ``--seed N`` says otherwise; ``config.first_seed`` records
it, and the report states it.

Every bundled robot is in the trials, the Panda (a fixed base: trials drawn within reach of
where it stands; no head: its ``put_down`` trials, which look, are of a class of their own,
``lacks_head``, counted apart) and the PR2 too; see :mod:`taskmatrix.trials`.

``--robot NAME[,NAME]`` and ``--task NAME[,NAME]`` run a part of the trial set (the same
keys, hence the same trials, as in a run of them all); such a filtered run writes its own
file, ``bench/results/filtered/trials-ROBOTS[-TASKS].json`` (:func:`filter_label`), and never
replaces the full run's figures; an unknown robot or task is bad input naming the option.

Run: ``taskmatrix bench trials [--quick] [--seed N] [--workers N] [--ray ADDRESS]
[--robot NAMES] [--task NAMES]`` (writes bench/results/trials.json; quick:
bench/results/quick/trials.json; filtered: their ``filtered/`` folder).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from bench.common import FILTERED, results_dir, write_result
from taskmatrix.errors import InputError
from taskmatrix.trials import ROBOTS, TASKS, TrialKey, keys, run_trials, summarize

FULL = (50, 12)
"""Feasible and infeasible trials per robot and task, in a full run."""
QUICK = (1, 1)
"""The same in a quick run: the infeasible trial's seed is the first seed plus the robot's
index, so that the kinds of infeasible trials differ from robot to robot."""
FIRST_SEED = 0
"""The first seed of the trial set when none is given (``--seed``)."""
TARGET_SUCCESS = 0.98
TARGET_CLEAN = 1.0


def default_workers() -> int:
    """One worker process a core."""
    return max(1, os.cpu_count() or 1)


def code_version() -> str:
    """The commit the code is at, ``+changes`` when the package's sources differ from it."""
    root = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, text=True,
                              capture_output=True, timeout=30).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "src"], cwd=root,
                               text=True, capture_output=True, timeout=30).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return (head or "unknown") + ("+changes" if dirty else "")


def _progress(started: float, total: int) -> Any:
    done = [0]

    def said(outcome: dict[str, Any]) -> None:
        done[0] += 1
        mark = "ok  " if outcome["passed"] else "FAIL"
        sys.stderr.write(f"[{time.perf_counter() - started:6.0f} s {done[0]:4d}/{total}] "
                         f"{mark} {outcome['label']}: {outcome['verdict'][:110]}\n")

    return said


def chosen(names: str | Sequence[str] | None, known: tuple[str, ...], option: str
           ) -> tuple[str, ...]:
    """The names a filter option (``--robot``, ``--task``) chooses, each once, in the order
    of ``known`` (all of them when None); a name not known is an InputError naming the
    option and what is known. ``names`` is a sequence or one comma-separated string.
    """
    if names is None:
        return known
    given = names.split(",") if isinstance(names, str) else list(names)
    given = [str(n).strip() for n in given]
    unknown = [n for n in given if n not in known]
    if unknown or not given:
        what = "robot" if option == "--robot" else "task"
        raise InputError(f"unknown trial {what} '{unknown[0] if unknown else ''}'; known: "
                         f"{', '.join(known)}", field=option)
    return tuple(n for n in known if n in given)


def filter_label(robots: tuple[str, ...], tasks: tuple[str, ...]) -> str | None:
    """``panda+pr2`` (or ``panda+pr2-reach+grasp``, or ``all-reach``) for a run of part of
    the trial set, None for a run of them all.
    """
    if set(robots) == set(ROBOTS) and set(tasks) == set(TASKS):
        return None
    label = "+".join(robots) if set(robots) != set(ROBOTS) else "all"
    return label + ("-" + "+".join(tasks) if set(tasks) != set(TASKS) else "")


def trial_set(quick: bool = False, *, robots: tuple[str, ...] = ROBOTS,
              tasks: tuple[str, ...] = TASKS, counts: tuple[int, int] | None = None,
              seed: int = FIRST_SEED) -> list[TrialKey]:
    """The keys of the trials a run draws (see the module's docstring): ``counts`` feasible
    and infeasible trials per robot and task (QUICK or FULL by default), seeds from ``seed``.
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise InputError(f"the first seed is a whole number, 0 or more; got {seed!r}",
                         field="--seed")
    if quick and counts is None:
        return [k for i, robot in enumerate(robots) for task in tasks
                for k in (TrialKey(robot, task, seed, True),
                          TrialKey(robot, task, seed + i, False))]
    feasible, infeasible = counts or FULL
    return keys(robots, tasks, feasible, infeasible, first_seed=seed)


def run(quick: bool = False, *, workers: int | None = None, ray: str | None = None,
        robots: str | Sequence[str] | None = None, tasks: str | Sequence[str] | None = None,
        counts: tuple[int, int] | None = None, seed: int = FIRST_SEED,
        progress: bool = True) -> dict[str, Any]:
    """Run the suite (``counts`` feasible and infeasible trials per robot and task: QUICK
    or FULL by default; seeds from ``seed`` on, see the module's docstring) on ``robots``
    and ``tasks`` (all when None; see :func:`chosen`); return the figures and every outcome.
    ``config.filter`` is the run's :func:`filter_label` (None: the whole set).
    """
    robots = chosen(robots, ROBOTS, "--robot")
    tasks = chosen(tasks, TASKS, "--task")
    feasible, infeasible = counts or (QUICK if quick else FULL)
    suite = trial_set(quick, robots=robots, tasks=tasks, counts=counts, seed=seed)
    n_workers = workers or default_workers()
    code = code_version()
    t0 = time.perf_counter()
    outcomes = run_trials(suite, workers=n_workers, ray_address=ray,
                          progress=_progress(t0, len(suite)) if progress else None)
    wall = time.perf_counter() - t0
    summary = summarize(outcomes)
    return {
        "trials": summary["trials"],
        "overall": summary["overall"],
        "targets": {"feasible_success_rate": TARGET_SUCCESS,
                    "infeasible_clean_failure_rate": TARGET_CLEAN},
        "config": {"quick": quick, "feasible_per_cell": feasible,
                   "infeasible_per_cell": infeasible, "first_seed": seed,
                   "robots": list(robots), "filter": filter_label(robots, tasks),
                   "tasks": list(tasks), "workers": n_workers, "backend": "ray" if ray
                   else "local", "trials": len(suite), "wall_s": round(wall, 1),
                   "code": code},
        "families": summary["families"],
        "failures": summary["failures"],
        "outcomes": outcomes,
    }


def _rate(x: float | None) -> str:
    return "—" if x is None else f"{100 * x:.0f}%"


def _ms(x: float | None) -> str:
    return "—" if x is None else f"{x:.0f}"


def format_table(result: dict[str, Any]) -> str:
    """One row per robot and task: success, planning and execution time, clean failures
    (of the infeasible trials, and of those the robot lacks a part for: ``lacking``); the
    first seed above, the figures per family of object below (:func:`format_families`).
    """
    head = ["robot", "task", "feasible", "success", "plan p50 ms", "plan p95 ms",
            "exec p50 s", "infeasible", "clean", "fail p50 ms", "fail max ms", "lacking",
            "clean"]
    rows = [head]
    for robot, by_task in result["trials"].items():
        for task, c in by_task.items():
            tested = c["feasible_trials"] - c["feasible_setup_failed"]
            rows.append([robot, task, f"{tested}/{c['feasible_trials']}",
                         _rate(c["feasible_success_rate"]), _ms(c["plan_p50_ms"]),
                         _ms(c["plan_p95_ms"]),
                         "—" if c["exec_p50_s"] is None else f"{c['exec_p50_s']:.2f}",
                         str(c["infeasible_trials"]), _rate(c["infeasible_clean_failure_rate"]),
                         _ms(c["fail_p50_ms"]), _ms(c["fail_max_ms"]),
                         str(c.get("lacking_trials", 0)),
                         _rate(c.get("lacking_clean_failure_rate"))])
    widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
    table = "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True))
                      for r in rows)
    seed = result.get("config", {}).get("first_seed")
    first = f"first seed {seed}\n" if seed is not None else ""
    return first + table + ("\n\n" + format_families(result) if result.get("families") else "")


def format_families(result: dict[str, Any]) -> str:
    """One row per family of object: its feasible success over every robot and task, then
    per robot (``passed/tested``), and the kinds a robot's hands were measured not to take
    (not drawn for it).
    """
    families = result.get("families", {})
    robots = list(result["trials"])
    head = ["family", "success", *robots, "not drawn"]
    rows = [head]
    for name, f in families.items():
        cells = [f"{c['passed']}/{c['trials']}" if (c := f["robots"].get(r)) else "—"
                 for r in robots]
        missing = "; ".join(f"{r}: {', '.join(k)}" for r, k in f.get("not_drawn_for", {}).items())
        rows.append([name, f"{_rate(f['feasible_success_rate'])} ({f['passed']}/{f['trials']})",
                     *cells, missing or "—"])
    widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True))
                     for r in rows)


def main() -> None:
    """Run the suite (``--quick``: small; ``--seed N``: the first seed), write its result
    file, print the table.
    """
    parser = argparse.ArgumentParser(prog="python -m bench.trials")
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--seed", type=int, default=FIRST_SEED)
    parser.add_argument("--robot", metavar="NAME[,NAME]")
    parser.add_argument("--task", metavar="NAME[,NAME]")
    args = parser.parse_args()
    quick = args.quick
    result = run(quick=quick, seed=args.seed, robots=args.robot, tasks=args.task)
    label = result["config"]["filter"]
    directory = results_dir(quick) / FILTERED if label else None
    name = f"trials-{label}" if label else "trials"
    print(f"written to {write_result(name, result, quick=quick, directory=directory)}")
    print(format_table(result))


if __name__ == "__main__":
    main()
