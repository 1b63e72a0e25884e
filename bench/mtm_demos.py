"""MTM-1 human standard time against robot time, for the demos on every bundled robot.

Each demo runs as a user runs it, ``taskmatrix run examples/programs/DEMO.yaml --robot R
--scene living_room --record DIR --json``, and its recorded trace is analysed by
``taskmatrix mtm --trace DIR --json`` (:mod:`taskmatrix.mtm.trace`): the run as MTM-1
elements, their TMU, the human standard time (1 TMU = 0.036 s). Figures per robot and demo:
``robot_s`` (simulated seconds of the whole run), ``robot_elements_s`` (of the spans that
became elements), ``human_s`` and ``tmu``, ``ratio`` (robot over human), ``elements``, and
the codes whose table values are unverified. A run that fails, or an analysis that cannot be
made, is reported with its reason instead of figures.

Run: ``taskmatrix bench mtm_demos [--quick]``: pick_up, put_down, vacuum, greet and tidy_up
on every bundled robot (TIAGo, one-armed, skips tidy_up); pick_up and put_down on TALOS and
G1 when quick. Each run loads its robot in a process of its own (some 15 s).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from bench.common import write_result

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = ("talos", "romeo", "g1", "tiago")
QUICK_ROBOTS = ("talos", "g1")
QUICK_DEMOS = ("pick_up", "put_down")
DEMOS = ("pick_up", "put_down", "vacuum", "greet", "tidy_up")
SKIPS = {("tiago", "tidy_up"): "TIAGo has one arm: the demo's recovery reaches with the other"}


def _taskmatrix(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "taskmatrix.cli", *args], capture_output=True,
                          text=True, cwd=ROOT, timeout=900)


def _last_line(text: str) -> str:
    lines = [x for x in text.strip().splitlines() if x.strip()]
    return lines[-1] if lines else ""


def measure(robot: str, demo: str) -> dict[str, Any]:
    """Run ``demo`` on ``robot`` recorded, analyse the trace; the figures or why not."""
    with tempfile.TemporaryDirectory(prefix="taskmatrix-mtm-bench-") as tmp:
        trace = Path(tmp) / "trace"
        ran = _taskmatrix("run", str(ROOT / "examples" / "programs" / f"{demo}.yaml"),
                          "--robot", robot, "--scene", "living_room", "--record", str(trace),
                          "--json")
        if ran.returncode != 0 or not (trace / "trace.json").exists():
            return {"available": False,
                    "reason": f"the run failed (exit {ran.returncode}): "
                              f"{_last_line(ran.stderr) or 'no trace written'}"}
        run_out = json.loads(ran.stdout)
        analysed = _taskmatrix("mtm", "--trace", str(trace), "--json")
        if analysed.returncode != 0:
            return {"available": False, "robot_s": run_out["simulated_s"],
                    "reason": f"the analysis failed (exit {analysed.returncode}): "
                              f"{_last_line(analysed.stderr)}"}
        mtm = json.loads(analysed.stdout)
    human = float(mtm["total_seconds"])
    robot_s = float(run_out["simulated_s"])
    return {
        "available": True,
        "robot_s": robot_s,
        "robot_elements_s": mtm.get("robot_seconds"),
        "human_s": human,
        "tmu": mtm["total_tmu"],
        "ratio": robot_s / human if human > 0 else None,
        "elements": len(mtm["elements"]),
        "codes": " ".join(e["code"] for e in mtm["elements"]),
        "unverified": mtm.get("unverified", []),
        "wall_s": run_out["wall_s"],
    }


def run(quick: bool = False, *, workers: int | None = None) -> dict[str, Any]:
    """Every demo (the quick ones when ``quick``) on every robot, ``workers`` at a time."""
    demos = QUICK_DEMOS if quick else DEMOS
    robots = QUICK_ROBOTS if quick else ROBOTS
    pairs = [(r, d) for r in robots for d in demos]
    todo = [(r, d) for r, d in pairs if (r, d) not in SKIPS]
    found: dict[tuple[str, str], dict[str, Any]] = {
        p: {"available": False, "reason": SKIPS[p]} for p in pairs if p in SKIPS}
    with ThreadPoolExecutor(max_workers=max(1, workers or os.cpu_count() or 1)) as pool:
        found.update(zip(todo, pool.map(lambda p: measure(*p), todo), strict=True))
    out: dict[str, dict[str, Any]] = {r: {} for r in robots}
    for r, d in pairs:
        out[r][d] = found[(r, d)]
    return {"demos": out, "config": {"quick": quick, "demos": list(demos),
                                     "robots": list(robots), "scene": "living_room"}}


def format_table(result: dict[str, Any]) -> str:
    """One row per robot and demo: robot seconds, human seconds, the ratio."""
    rows = [["robot", "demo", "robot s", "human s (MTM-1)", "TMU", "robot/human", "elements"]]
    for robot, by_demo in result["demos"].items():
        for demo, f in by_demo.items():
            if not f["available"]:
                rows.append([robot, demo, "—", "—", "—", "—", f"not available: {f['reason']}"])
                continue
            rows.append([robot, demo, f"{f['robot_s']:.2f}", f"{f['human_s']:.2f}",
                         f"{f['tmu']:.1f}", f"{f['ratio']:.1f}" if f["ratio"] else "—",
                         f"{f['elements']}: {f['codes']}"])
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]) - 1)]
    return "\n".join("  ".join([*(c.ljust(w) for c, w in zip(r[:-1], widths, strict=True)),
                                r[-1]]) for r in rows)


def main() -> None:
    """Run, write bench/results/mtm_demos.json (quick: bench/results/quick/), print the table."""
    quick = "--quick" in sys.argv[1:]
    result = run(quick=quick)
    print(f"written to {write_result('mtm_demos', result, quick=quick)}")
    print(format_table(result))


if __name__ == "__main__":
    main()
