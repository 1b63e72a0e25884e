"""The figures of a set of trial outcomes, per robot and task.

Three classes of trial, by their outcome's ``kind``: feasible ones (``feasible``), infeasible
ones (how they were made so, :data:`~taskmatrix.trials.spec.INFEASIBLE_KINDS`), and those the
robot lacks a part for (:data:`~taskmatrix.trials.spec.LACKING_KINDS`), which count in
neither the feasible success nor the infeasible clean failures: they have figures of their
own (``lacking_*``).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from taskmatrix.trials.families import KINDS
from taskmatrix.trials.spec import FEASIBLE, LACKING_KINDS


def _percentile(values: list[float], q: float) -> float | None:
    return float(np.percentile(values, q)) if values else None


def _fail_ms(o: dict[str, Any]) -> float:
    """Milliseconds an infeasible trial took to fail: processor time where it was measured
    (outcomes of earlier runs have only the wall time).
    """
    return float(o.get("cpu_ms") or o["wall_ms"] or o["total_ms"])


def _family(o: dict[str, Any]) -> str:
    """A feasible trial's object's family (``upright`` for outcomes of runs before there were
    families: their objects were all upright).
    """
    return str(o.get("extra", {}).get("family", "upright"))


def by_family(outcomes: Iterable[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per family of object, over the feasible trials that tested the task (their set-up
    succeeded): ``trials``, ``passed``, ``feasible_success_rate``, and the same per robot
    (``robots``) and per task (``tasks``); ``kinds`` counts the trials per kind of object;
    ``not_drawn_for`` lists, per robot, the family's kinds its hands were measured not to take
    (none drawn; see :mod:`taskmatrix.trials.families`).
    """
    out: dict[str, dict[str, Any]] = {}
    not_taken: dict[str, set[str]] = {}
    for o in outcomes:
        extra = o.get("extra", {})
        if extra.get("not_taken"):
            not_taken.setdefault(o["robot"], set()).update(extra["not_taken"])
        if o["kind"] != FEASIBLE or o["status"] == "setup-failed":
            continue
        f = out.setdefault(_family(o), {"trials": 0, "passed": 0, "robots": {}, "tasks": {},
                                        "kinds": {}})
        f["trials"] += 1
        f["passed"] += int(o["passed"])
        for axis, name in (("robots", o["robot"]), ("tasks", o["task"])):
            cell = f[axis].setdefault(name, {"trials": 0, "passed": 0})
            cell["trials"] += 1
            cell["passed"] += int(o["passed"])
        shape = str(extra.get("shape", "?"))
        f["kinds"][shape] = f["kinds"].get(shape, 0) + 1
    for f in out.values():
        f["feasible_success_rate"] = f["passed"] / f["trials"]
        for axis in ("robots", "tasks"):
            for cell in f[axis].values():
                cell["feasible_success_rate"] = cell["passed"] / cell["trials"]
    for name, f in out.items():
        missing = {robot: sorted(kinds & set(KINDS.get(name, ())))
                   for robot, kinds in sorted(not_taken.items())}
        f["not_drawn_for"] = {robot: kinds for robot, kinds in missing.items() if kinds}
    return out


def lacking(outcome: dict[str, Any]) -> bool:
    """Whether ``outcome`` is of a trial the robot lacks a part for."""
    return outcome["kind"] in LACKING_KINDS


def _cell(outcomes: list[dict[str, Any]]) -> dict[str, Any]:
    feasible = [o for o in outcomes if o["kind"] == FEASIBLE]
    tested = [o for o in feasible if o["status"] != "setup-failed"]
    infeasible = [o for o in outcomes if o["kind"] != FEASIBLE and not lacking(o)]
    lack = [o for o in outcomes if lacking(o)]
    run = [o for o in lack if o["status"] != "not-run"]
    by_part: dict[str, dict[str, int]] = {}
    for o in lack:
        k = by_part.setdefault(o["kind"], {"trials": 0, "not_run": 0, "clean": 0})
        k["trials"] += 1
        k["not_run"] += int(o["status"] == "not-run")
        k["clean"] += int(o["passed"])
    ok = [o for o in tested if o["passed"]]
    plan = [o["plan_ms"] for o in ok]
    execution = [o["exec_s"] for o in ok]
    fail_ms = [_fail_ms(o) for o in infeasible]
    by_kind: dict[str, dict[str, int]] = {}
    for o in infeasible:
        k = by_kind.setdefault(o["kind"], {"trials": 0, "clean": 0})
        k["trials"] += 1
        k["clean"] += int(o["passed"])
    by_shape: dict[str, dict[str, int]] = {}
    by_family: dict[str, dict[str, int]] = {}
    for o in tested:
        k = by_family.setdefault(_family(o), {"trials": 0, "passed": 0})
        k["trials"] += 1
        k["passed"] += int(o["passed"])
    for o in tested:
        k = by_shape.setdefault(o.get("extra", {}).get("shape", "?"), {"trials": 0, "passed": 0})
        k["trials"] += 1
        k["passed"] += int(o["passed"])
    statuses: dict[str, int] = {}
    for o in outcomes:
        statuses[o["status"]] = statuses.get(o["status"], 0) + 1
    return {
        "feasible_trials": len(feasible),
        "feasible_setup_failed": len(feasible) - len(tested),
        "feasible_success_rate": len(ok) / len(tested) if tested else None,
        "plan_p50_ms": _percentile(plan, 50),
        "plan_p95_ms": _percentile(plan, 95),
        "exec_p50_s": _percentile(execution, 50),
        "exec_p95_s": _percentile(execution, 95),
        "wall_p50_ms": _percentile([o["wall_ms"] for o in ok], 50),
        "feasible_by_shape": by_shape,
        "feasible_by_family": by_family,
        "infeasible_trials": len(infeasible),
        "infeasible_clean_failure_rate": (sum(o["passed"] for o in infeasible) / len(infeasible)
                                          if infeasible else None),
        "fail_p50_ms": _percentile(fail_ms, 50),
        "fail_p95_ms": _percentile(fail_ms, 95),
        "fail_max_ms": max(fail_ms) if fail_ms else None,
        "infeasible_by_kind": by_kind,
        "standing_trials": sum(bool(o.get("extra", {}).get("standing")) for o in outcomes),
        "lacking_trials": len(lack),
        "lacking_not_run": len(lack) - len(run),
        "lacking_clean_failure_rate": (sum(o["passed"] for o in run) / len(run)
                                       if run else None),
        "lacking_by_part": by_part,
        "statuses": statuses,
    }


def summarize(outcomes: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """``{"trials": {robot: {task: figures}}, "overall": figures, "families": {family:
    figures}, "failures": [...]}``.

    Figures: ``feasible_success_rate`` over the feasible trials whose set-up (the reach
    before a ``grasp``, the reach and grasp before a ``position``) succeeded — those that
    tested the task; ``feasible_setup_failed`` counts the others (a failure of the task the
    set-up ran, counted in that task's own trials too); planning time (processor)
    ``plan_p50_ms``/``plan_p95_ms`` and execution (robot) time ``exec_p50_s``/``exec_p95_s``
    over the feasible trials that succeeded; ``feasible_by_shape`` the successes by the
    object's kind, ``feasible_by_family`` by its family; ``families`` the figures per
    family of object over every robot and task (:func:`by_family`);
    ``infeasible_clean_failure_rate`` and the time to fail
    (``fail_p50_ms``/``fail_p95_ms``/``fail_max_ms``, processor) over the infeasible ones.
    ``failures`` lists every trial that did not pass, with its verdict and the kind of its
    first failure (``failed_kind``, empty when nothing failed).

    The trials the robot lacks a part for (a ``put_down``, which looks, on a robot without a
    head): ``lacking_trials``, of which ``lacking_not_run`` were not run (no hand with
    fingers), ``lacking_clean_failure_rate`` over those run (each must fail saying what is
    missing), ``lacking_by_part``. ``standing_trials`` counts the trials drawn within reach
    of where the robot stands, for it cannot walk (a fixed base): its feasible figures are
    of what it can do without walking.
    """
    items = list(outcomes)
    table: dict[str, dict[str, Any]] = {}
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for o in items:
        groups.setdefault((o["robot"], o["task"]), []).append(o)
    for (robot, task), group in groups.items():
        table.setdefault(robot, {})[task] = _cell(group)
    failures = [{"label": o["label"], "kind": o["kind"], "status": o["status"],
                 "failed_kind": o.get("failed_kind", ""), "verdict": o["verdict"],
                 "description": o["description"]}
                for o in items if not o["passed"] and o["status"] != "not-run"]
    return {"trials": table, "overall": _cell(items) if items else {},
            "families": by_family(items), "failures": failures}
