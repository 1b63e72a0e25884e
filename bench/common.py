"""What every benchmark shares: where results go, what each result records, a plain table.

Every result file a benchmark writes goes through :func:`write_result`, which adds the
:func:`provenance` block: the commit the code was at (and whether the work tree had changes
then, the benchmark's own outputs left out), the date (UTC, ISO 8601), the machine (CPU
model, logical cores, memory, operating system, Python, the load average when the result was
written: the project's machine is shared), the versions of the libraries the figures depend
on, and the exact command that wrote it.

Where results go: a full run's to ``bench/results/NAME.json`` (its report is
``bench/REPORT.md``); a ``--quick`` run's to ``bench/results/quick/NAME.json`` (its report
``bench/results/quick/REPORT.md``), so that a short check never replaces a full run's
figures; a run of part of a benchmark (``bench trials --robot panda,pr2``) to the
``filtered/`` folder of either (:data:`FILTERED`), under a name that says which part.
``TASKMATRIX_BENCH_RESULTS=DIR`` puts them in ``DIR`` and ``DIR/quick`` instead
(the full report then in ``DIR/REPORT.md``).
"""

from __future__ import annotations

import json
import os
import platform
import shlex
import subprocess
import sys
import time
from collections.abc import Callable, Iterable
from importlib import metadata
from pathlib import Path
from typing import Any

BENCH_DIR = Path(__file__).resolve().parent
ROOT = BENCH_DIR.parent
RESULTS_DIR = BENCH_DIR / "results"
"""The full runs' result files (unless ``TASKMATRIX_BENCH_RESULTS`` says otherwise)."""
REPORT = BENCH_DIR / "REPORT.md"
"""The report of the full runs (unless ``TASKMATRIX_BENCH_RESULTS`` says otherwise)."""
RESULTS_ENV = "TASKMATRIX_BENCH_RESULTS"
"""The environment variable naming another directory for the result files."""
QUICK = "quick"
"""The subdirectory of the results directory that quick runs write to."""
FILTERED = "filtered"
"""The subdirectory of a results directory (the full runs' or the quick ones') that a run of
part of a benchmark writes to (``bench trials --robot panda``: ``filtered/trials-panda.json``):
it never replaces the whole run's file, and the report is never written from it."""

LIBRARIES = ("pin", "coal", "numpy", "scipy", "ompl", "toppra", "eigenpy", "trimesh",
             "matplotlib", "ray", "taskmatrix")
"""Distributions whose versions a result records (those installed)."""
OUTPUTS = ("bench/results/", "bench/REPORT.md", "bench/plots/")
"""The benchmarks' own outputs: changes there do not make the tree count as changed."""
NOT_RECORDED = "not recorded"
"""What a provenance field says when it was not recorded at measurement time."""


def results_root() -> Path:
    """Where full runs write: ``$TASKMATRIX_BENCH_RESULTS`` or ``bench/results``."""
    named = os.environ.get(RESULTS_ENV)
    return Path(named).resolve() if named else RESULTS_DIR


def results_dir(quick: bool = False) -> Path:
    """The directory a run writes its results to: the root's ``quick/`` when ``quick``."""
    root = results_root()
    return root / QUICK if quick else root


def report_path(quick: bool = False) -> Path:
    """The report of the full runs (``bench/REPORT.md``) or of the quick ones."""
    if quick:
        return results_dir(True) / "REPORT.md"
    return REPORT if results_root() == RESULTS_DIR else results_root() / "REPORT.md"


# -- provenance -------------------------------------------------------------------------------
def _git(*args: str) -> str | None:
    try:
        done = subprocess.run(["git", *args], cwd=ROOT, text=True, capture_output=True,
                              timeout=30)
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout if done.returncode == 0 else None


def code_state() -> dict[str, Any]:
    """The commit the code is at, its date, and the work tree's changes (outputs left out)."""
    head = _git("rev-parse", "HEAD")
    if head is None:
        return {"commit": "unknown (not a git checkout)", "commit_date": "unknown",
                "dirty": "unknown", "dirty_paths": []}
    status = _git("status", "--porcelain", "--untracked-files=normal") or ""
    changed = [line[3:].strip().strip('"') for line in status.splitlines() if line.strip()]
    changed = [p for p in changed if not p.startswith(OUTPUTS)]
    return {"commit": head.strip(),
            "commit_date": (_git("show", "-s", "--format=%cI", "HEAD") or "").strip(),
            "dirty": bool(changed), "dirty_paths": changed[:20]}


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _memory_gib() -> float | str:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return round(int(line.split()[1]) / 2**20, 1)
    except (OSError, ValueError, IndexError):
        pass
    return "unknown"


def _os_name() -> str:
    pretty = platform.system()
    try:
        for line in Path("/etc/os-release").read_text().splitlines():
            if line.startswith("PRETTY_NAME="):
                pretty = line.split("=", 1)[1].strip().strip('"')
    except OSError:
        pass
    return f"{pretty}; {platform.system()} {platform.release()} {platform.machine()}"


def machine() -> dict[str, Any]:
    """The machine: CPU model, logical cores, memory, OS, Python, and its load now."""
    try:
        load: list[float] | str = [round(x, 2) for x in os.getloadavg()]
    except OSError:
        load = "unknown"
    return {"cpu": _cpu_model(), "logical_cores": os.cpu_count() or "unknown",
            "memory_gib": _memory_gib(), "os": _os_name(),
            "python": f"{platform.python_version()} ({platform.python_implementation()})",
            "load_average_1_5_15_min": load}


def libraries() -> dict[str, str]:
    """Versions of the installed :data:`LIBRARIES` (read from their metadata, not imported)."""
    out = {}
    for name in LIBRARIES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return out


def command_line() -> str:
    """The command this process runs, as typed (the interpreter's own arguments too)."""
    argv = getattr(sys, "orig_argv", None) or [sys.executable, *sys.argv]
    return shlex.join(argv)


def provenance(*, quick: bool, started: str | None = None, note: str | None = None,
               options: dict[str, Any] | None = None, code: dict[str, Any] | None = None
               ) -> dict[str, Any]:
    """The block every result file carries: code, date, machine, libraries, command.

    ``code`` is :func:`code_state` when the benchmark started (by default: now); should the
    code have changed since, ``code_at_write`` says how it is now. ``started`` is when the
    benchmark started (UTC ISO), ``note`` a remark of whoever ran it (e.g. that the machine
    was shared), ``options`` the arguments the benchmark ran with beyond ``quick`` (sizes,
    workers).
    """
    now = code_state()
    block: dict[str, Any] = {
        **(code or now),
        "date": utc_now(),
        "started": started or NOT_RECORDED,
        "command": command_line(),
        "cwd": os.getcwd(),
        "quick": quick,
        "machine": machine(),
        "libraries": libraries(),
    }
    if code is not None and code != now:
        block["code_at_write"] = now
    if options:
        block["options"] = options
    if note:
        block["note"] = note
    return block


def utc_now() -> str:
    """Now, UTC, ISO 8601 to the second."""
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def is_quick(result: dict[str, Any]) -> bool:
    """Whether ``result`` comes from a quick run, by what it says (or by ``--quick`` among
    this process's arguments, for a benchmark whose result does not say).
    """
    for where in (result.get("provenance"), result.get("config"), result):
        if isinstance(where, dict) and isinstance(where.get("quick"), bool):
            return bool(where["quick"])
    return "--quick" in sys.argv[1:]


def write_result(name: str, result: dict[str, Any], *, quick: bool | None = None,
                 directory: Path | None = None,
                 provenance_block: dict[str, Any] | None = None) -> Path:
    """Write ``result`` with its :func:`provenance` to ``DIRECTORY/NAME.json``, whole or not
    at all, and return the path. ``quick`` (by default, what :func:`is_quick` says) picks the
    directory when none is given: a quick run's never goes where the full runs' results are.
    """
    quick = is_quick(result) if quick is None else quick
    directory = results_dir(quick) if directory is None else directory
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{name}.json"
    payload = {k: v for k, v in result.items() if k not in ("meta", "provenance")}
    payload["provenance"] = provenance_block or provenance(quick=quick)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(payload, indent=2) + "\n")
    tmp.replace(path)  # never a half-written results file
    return path


# -- tables and loops -------------------------------------------------------------------------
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


def per_robot(names: Iterable[str], measure: Callable[..., Any], *args: Any) -> dict[str, Any]:
    """``measure(name, *args)`` for each robot, by name. A robot that cannot be loaded (or
    measured) raises: a benchmark never leaves a robot out in silence.
    """
    return {name: measure(name, *args) for name in names}


def per_variant(variants: Iterable[str], measure: Callable[[str], dict[str, Any]]
                ) -> dict[str, Any]:
    """``measure(variant)``'s figures for each variant, flat: ``{variant}_{figure}``."""
    return {f"{variant}_{key}": value for variant in variants
            for key, value in measure(variant).items()}
