"""The figures of a set of trial outcomes, per robot and task."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np


def _percentile(values: list[float], q: float) -> float | None:
    return float(np.percentile(values, q)) if values else None


def _fail_ms(o: dict[str, Any]) -> float:
    """Milliseconds an infeasible trial took to fail: processor time where it was measured
    (outcomes of earlier runs have only the wall time).
    """
    return float(o.get("cpu_ms") or o["wall_ms"] or o["total_ms"])


def _cell(outcomes: list[dict[str, Any]]) -> dict[str, Any]:
    feasible = [o for o in outcomes if o["feasible"]]
    tested = [o for o in feasible if o["status"] != "setup-failed"]
    infeasible = [o for o in outcomes if not o["feasible"]]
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
        "infeasible_trials": len(infeasible),
        "infeasible_clean_failure_rate": (sum(o["passed"] for o in infeasible) / len(infeasible)
                                          if infeasible else None),
        "fail_p50_ms": _percentile(fail_ms, 50),
        "fail_p95_ms": _percentile(fail_ms, 95),
        "fail_max_ms": max(fail_ms) if fail_ms else None,
        "infeasible_by_kind": by_kind,
        "statuses": statuses,
    }


def summarize(outcomes: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """``{"trials": {robot: {task: figures}}, "overall": figures, "failures": [...]}``.

    Figures: ``feasible_success_rate`` over the feasible trials whose set-up (the reach
    before a ``grasp``, the reach and grasp before a ``position``) succeeded — those that
    tested the task; ``feasible_setup_failed`` counts the others (a failure of the task the
    set-up ran, counted in that task's own trials too); planning time (processor)
    ``plan_p50_ms``/``plan_p95_ms`` and execution (robot) time ``exec_p50_s``/``exec_p95_s``
    over the feasible trials that succeeded; ``feasible_by_shape`` the successes by the
    object's shape; ``infeasible_clean_failure_rate`` and the time to fail
    (``fail_p50_ms``/``fail_p95_ms``/``fail_max_ms``, processor) over the infeasible ones.
    ``failures`` lists every trial that did not pass, with its verdict and the kind of its
    first failure (``failed_kind``, empty when nothing failed).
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
                for o in items if not o["passed"]]
    return {"trials": table, "overall": _cell(items) if items else {}, "failures": failures}
