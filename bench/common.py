"""What every benchmark shares: where results go, and a plain table of them."""

from __future__ import annotations

import json
import platform
import time
from pathlib import Path
from typing import Any

RESULTS_DIR = Path(__file__).resolve().parent / "results"


def write_result(name: str, result: dict[str, Any]) -> Path:
    """Write ``result`` with the machine and the time to ``bench/results/NAME.json``."""
    RESULTS_DIR.mkdir(parents=True, exist_ok=True)
    path = RESULTS_DIR / f"{name}.json"
    payload = dict(result)
    payload.setdefault("meta", {
        "when": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "machine": platform.machine(),
        "python": platform.python_version(),
    })
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(payload, indent=2) + "\n")
    tmp.replace(path)  # never a half-written results file
    return path


def format_table(result: dict[str, Any]) -> str:
    """A plain-text table of ``result["robots"]``: one row a robot, one column a figure."""
    rows = result.get("robots", {})
    if not rows:
        return json.dumps(result, indent=2)
    columns: list[str] = []
    for figures in rows.values():
        for key, value in figures.items():
            if isinstance(value, int | float | str) and key not in columns:
                columns.append(key)

    def cell(value: Any) -> str:
        if isinstance(value, float):
            return f"{value:.4g}"
        return str(value)

    table = [["robot", *columns]]
    table += [[name, *(cell(f.get(c, "")) for c in columns)] for name, f in rows.items()]
    widths = [max(len(r[i]) for r in table) for i in range(len(table[0]))]
    return "\n".join("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True))
                     for r in table)


def per_robot(names: Any, measure: Any, *args: Any) -> tuple[dict[str, Any], dict[str, str]]:
    """``measure(name, *args)`` for each robot; robots that cannot be loaded, with why."""
    from taskmatrix.errors import RobotDescriptionError

    robots: dict[str, Any] = {}
    skipped: dict[str, str] = {}
    for name in names:
        try:
            robots[name] = measure(name, *args)
        except RobotDescriptionError as exc:
            skipped[name] = str(exc)
    return robots, skipped
