"""Run benchmarks by name, write their results, and write the report with its plots.

``taskmatrix bench [NAME ...] [--quick] [--json] [--workers N] [--ray ADDRESS] [--note TEXT]``
calls :func:`run`: each benchmark ``bench/NAME.py`` runs (``run(quick=...)``, with
``workers`` and ``ray`` for those that take them: the trials on local worker processes or a
Ray cluster, the MTM demos' runs in parallel), its result goes with its provenance (commit,
date, machine, command: :func:`bench.common.provenance`) to ``bench/results/NAME.json``, and
then ``bench/REPORT.md`` is written anew from every result file there (those not run this
time as they were last written, each with its provenance), with plots in ``bench/plots/``.

A ``--quick`` run writes to ``bench/results/quick/`` instead (its report
``bench/results/quick/REPORT.md``, plots beside it): it never replaces a full run's figures,
and ``bench/REPORT.md`` is only ever written from full runs. ``TASKMATRIX_BENCH_RESULTS=DIR``
moves both (see :mod:`bench.common`). ``--robot NAME[,NAME]`` (the benchmarks that take
robots) and ``--task NAME[,NAME]`` (``trials``) run a part of a benchmark: its result goes to
the ``filtered/`` folder of the results, named for the part (``filtered/trials-panda+pr2.json``),
and never replaces the whole run's file nor enters the report.

Benchmarks run one after the other, never side by side: most of them measure wall time.
Without a name, :data:`DEFAULT` run; ``--quick`` runs them small (minutes on 2 cores).
"""

from __future__ import annotations

import importlib
import inspect
import json
import shlex
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from bench.common import (
    FILTERED,
    NOT_RECORDED,
    REPORT,
    RESULTS_DIR,
    code_state,
    provenance,
    report_path,
    results_root,
    utc_now,
    write_result,
)
from taskmatrix.errors import InputError

BENCH_DIR = Path(__file__).resolve().parent
PLOTS_DIR = BENCH_DIR / "plots"

DEFAULT = ("ik", "collision", "planning", "walks", "grasping", "executor", "trials",
           "mtm_demos")
"""What ``taskmatrix bench`` runs without a name (``viewer``, ``first_load`` and
``closing`` run by name only)."""
ORDER = (*DEFAULT, "viewer", "first_load", "closing")
REPORT_ORDER = ("trials", "planning", "walks", "ik", "collision", "grasping", "executor",
                "mtm_demos", "viewer", "first_load", "closing")
"""The sections of the report, in order."""
__all__ = ["DEFAULT", "ORDER", "REPORT", "RESULTS_DIR", "run", "write", "write_report"]


def load_module(name: str) -> Any:
    """The benchmark module ``bench.NAME``; an unknown name is an InputError."""
    if not name.isidentifier() or name in ("common", "naive", "runner"):
        raise InputError(f"unknown benchmark '{name}'; known: {', '.join(ORDER)}")
    try:
        return importlib.import_module(f"bench.{name}")
    except ModuleNotFoundError as exc:
        if exc.name != f"bench.{name}":
            raise
        raise InputError(f"unknown benchmark '{name}'; known: {', '.join(ORDER)}") from exc


def write(name: str, result: dict[str, Any], directory: Path | None = None, *,
          quick: bool | None = None, provenance_block: dict[str, Any] | None = None) -> Path:
    """Write ``result`` with its provenance to ``directory/NAME.json`` (by default where
    :func:`bench.common.write_result` puts it: the quick runs' directory for a quick one).
    """
    return write_result(name, result, quick=quick, directory=directory,
                        provenance_block=provenance_block)


def filtered_name(name: str, result: dict[str, Any], robots: Sequence[str] | None
                  ) -> str | None:
    """The file name (without ``.json``) of a run of part of benchmark ``name`` (by
    :func:`run`'s ``robots`` or ``tasks``: the command line's ``--robot``, ``--task``):
    ``NAME-PART``, PART the result's own ``config.filter`` when it says (``bench trials``:
    :func:`bench.trials.filter_label`), else the robots it ran on joined by ``+``; None when
    the part is the whole benchmark. (``options`` size a benchmark, as before: a run sized
    by them writes ``NAME.json``.)
    """
    config = result.get("config")
    if isinstance(config, dict) and "filter" in config:
        label = config["filter"]
    else:
        label = "+".join(robots) if robots is not None else None
    return None if label is None else f"{name}-{label}"


def table_of(name: str, result: dict[str, Any]) -> str:
    """The benchmark's own table when it has one, else the common one."""
    module = load_module(name)
    from bench.common import format_table

    formatter: Callable[[dict[str, Any]], str] = getattr(module, "format_table", format_table)
    return str(formatter(result))


def run(names: Sequence[str] | None = None, *, quick: bool = False, workers: int | None = None,
        ray: str | None = None, counts: tuple[int, int] | None = None,
        seed: int | None = None, results_dir: Path | None = None, report: Path | bool | None = True,
        plots_dir: Path | None = None, echo: Callable[[str], Any] | None = None,
        note: str | None = None, options: dict[str, dict[str, Any]] | None = None,
        robots: Sequence[str] | None = None, tasks: Sequence[str] | None = None
        ) -> dict[str, Any]:
    """Run the benchmarks ``names`` (:data:`DEFAULT` when empty); write each result with its
    provenance and, unless ``report`` is None or False, the report from every result there.

    Results go to ``results_dir`` (default :func:`bench.common.results_root`), a quick run's
    to its ``quick/`` subdirectory. The report (``report=True``) is
    :func:`bench.common.report_path` for the default directory, else ``REPORT.md`` in the
    directory the results went to; or the path given. ``counts`` (feasible, infeasible) sets
    the trials per robot and task of ``trials``, ``seed`` their first seed (a name that takes
    no seed given one is an InputError); ``options`` maps a benchmark to more
    keyword arguments of its ``run`` (sizes; they are recorded in the provenance); ``note``
    goes into every result's provenance (e.g. that the machine was shared). ``robots`` and
    ``tasks`` run part of each benchmark (those that take them; another given them is an
    InputError, as is a robot that is not bundled): the result of such a run is written to
    ``filtered/NAME-PART.json`` (:func:`filtered_name`), never over the whole run's. ``echo``
    (e.g. ``sys.stdout.write``) hears each table as it is ready. Returns the results by name.
    """
    chosen = list(names or DEFAULT)
    modules = {name: load_module(name) for name in chosen}  # every name checked first
    for option, value in (("robots", robots), ("tasks", tasks)):
        if value is None:
            continue
        flag = "--robot" if option == "robots" else "--task"
        without = [n for n, m in modules.items()
                   if option not in inspect.signature(m.run).parameters]
        if without:
            raise InputError(f"{flag} filters the benchmarks that take {option}; "
                             f"{', '.join(without)} takes none", field=flag)
    if robots is not None:
        from taskmatrix.robot.model import bundled_robots

        known = bundled_robots()
        unknown = [r for r in robots if r not in known]
        if unknown or not robots:
            raise InputError(f"unknown robot '{unknown[0] if unknown else ''}'; bundled "
                             f"robots: {', '.join(known)}", field="--robot")
    if seed is not None:
        seedless = [n for n, m in modules.items()
                    if "seed" not in inspect.signature(m.run).parameters]
        if seedless:
            raise InputError(f"--seed is the first seed of bench trials; {', '.join(seedless)} "
                             "takes none", field="--seed")
    for name in options or {}:
        if name not in modules:
            raise InputError(f"options for '{name}', which is not run; run: {', '.join(chosen)}")
    if results_dir is None:
        root, default_report = results_root(), report_path(quick)
    else:
        root, default_report = results_dir, None
    directory = root / "quick" if quick else root
    out: dict[str, Any] = {}
    for name, module in modules.items():
        accepted = inspect.signature(module.run).parameters
        kwargs: dict[str, Any] = {"quick": quick}
        if "workers" in accepted and workers is not None:
            kwargs["workers"] = workers
        if "ray" in accepted and ray is not None:
            kwargs["ray"] = ray
        if "counts" in accepted and counts is not None:
            kwargs["counts"] = counts
        if seed is not None:
            kwargs["seed"] = seed
        if robots is not None:
            kwargs["robots"] = tuple(robots)
        if tasks is not None:
            kwargs["tasks"] = tuple(tasks)
        extra = dict((options or {}).get(name, {}))
        unknown = sorted(set(extra) - set(accepted))
        if unknown:
            raise InputError(f"bench {name} takes no option {', '.join(unknown)}")
        kwargs.update(extra)
        started, code = utc_now(), code_state()
        t0 = time.perf_counter()
        result = module.run(**kwargs)
        result.setdefault("bench_wall_s", round(time.perf_counter() - t0, 1))
        recorded = {k: v for k, v in kwargs.items() if k != "quick"}
        block = provenance(quick=quick, started=started, note=note, code=code,
                           options={k: list(v) if isinstance(v, tuple) else v
                                    for k, v in recorded.items()})
        # a run on other queries than the benchmark's own (bench planning --moveit DIR)
        # names its own file, and a run of part of a benchmark (--robot, --task) writes
        # under filtered/: neither replaces the benchmark's figures
        name_of = result.pop("result_name", name)
        part = None if robots is None and tasks is None else filtered_name(name, result, robots)
        if part is None:
            path = write(name_of, result, directory, quick=quick, provenance_block=block)
        else:
            path = write(part, result, directory / FILTERED, quick=quick, provenance_block=block)
        out[name] = result
        if echo is not None:
            echo(f"{name} (written to {path}, {result['bench_wall_s']} s):\n"
                 f"{table_of(name, result)}\n")
    if report is not None and report is not False:
        if report is True:
            target = default_report or directory / "REPORT.md"
        else:
            target = report
        written = write_report(directory, target, plots_dir or target.parent / "plots")
        if echo is not None:
            echo(f"report written to {written}\n")
    return out


# -- the report -------------------------------------------------------------------------------
def _read_results(directory: Path) -> dict[str, dict[str, Any]]:
    results = {}
    for name in ORDER:
        path = directory / f"{name}.json"
        if path.is_file():
            try:
                results[name] = json.loads(path.read_text())
            except json.JSONDecodeError:
                continue
    return results


def _pct(x: float | None) -> str:
    return "—" if x is None else f"{100 * x:.1f} %"


def _num(x: float | None, digits: int = 0) -> str:
    return "—" if x is None else f"{x:.{digits}f}"


def _md_table(head: list[str], rows: list[list[str]]) -> list[str]:
    out = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def _provenance(result: dict[str, Any]) -> dict[str, Any]:
    """The result's provenance block (a file written before there was one: its ``meta``)."""
    if isinstance(result.get("provenance"), dict):
        return dict(result["provenance"])
    meta = result.get("meta", {})
    return {"date": meta.get("when", NOT_RECORDED), "commit": NOT_RECORDED,
            "command": NOT_RECORDED, "machine": {"python": meta.get("python", NOT_RECORDED)}}


def _short(commit: Any) -> str:
    """A commit's short hash; anything else up to its first ';' (``not recorded``)."""
    text = str(commit)
    if len(text) == 40 and all(c in "0123456789abcdef" for c in text):
        return text[:7]
    return text.split(";")[0]


def _tree(p: dict[str, Any]) -> str:
    dirty = p.get("dirty", NOT_RECORDED)
    if dirty is False:
        return "clean"
    if dirty is True:
        paths = p.get("dirty_paths") or []
        return "changed: " + ", ".join(f"`{x}`" for x in paths[:5]) + (" …" if len(paths) > 5
                                                                       else "")
    return str(dirty).split(";")[0]


def _command(p: dict[str, Any]) -> str:
    """The command, readable: ``taskmatrix ...`` or ``python ...`` for the interpreter's and
    the console script's paths, without ``--note`` (each result says its note).
    """
    text = str(p.get("command", NOT_RECORDED))
    try:
        argv = shlex.split(text)
    except ValueError:
        argv = []
    if not argv or not Path(argv[0]).name.startswith("python"):
        return text.split(" (")[0].split(";")[0]  # a command stated, or not recorded
    argv = ["python", *argv[1:]]
    if len(argv) > 1 and Path(argv[1]).name == "taskmatrix":
        argv = ["taskmatrix", *argv[2:]]
    out: list[str] = []
    skip = False
    for arg in argv:
        if skip:
            skip = False
        elif arg == "--note":
            skip = True
        elif not arg.startswith("--note="):
            out.append(arg)
    return shlex.join(out)


def _machine(p: dict[str, Any], *, short: bool = False) -> str:
    m = p.get("machine", {})
    cpu = str(m.get("cpu", NOT_RECORDED))
    if cpu == NOT_RECORDED:
        return NOT_RECORDED + (f" (Python {m['python'].split(' ')[0]})" if "python" in m else "")
    load = m.get("load_average_1_5_15_min")
    parts = [cpu.replace("(R)", "").replace(" Processor", ""),
             f"{m.get('logical_cores', '?')} logical cores", f"{m.get('memory_gib', '?')} GiB"]
    if not short:
        parts += [str(m.get("os", "?")), f"Python {m.get('python', '?')}"]
    if isinstance(load, list):
        parts.append("load " + "/".join(f"{x:g}" for x in load))
    return ", ".join(parts)


def _when(result: dict[str, Any]) -> str:
    """One sentence: when, at which commit, by which command, on what (and any note)."""
    p = _provenance(result)
    quick = p.get("quick", result.get("config", {}).get("quick"))
    text = (f"{p.get('date', NOT_RECORDED)}" + (" (quick)" if quick else "")
            + f" at commit `{_short(p.get('commit', NOT_RECORDED))}` ({_tree(p)}) by "
            f"`{_command(p)}` on {_machine(p)}")
    if p.get("note"):
        note = str(p["note"]).rstrip(".")
        text += f". {note[:1].upper()}{note[1:]}"
    return text


def _provenance_table(results: dict[str, dict[str, Any]], directory: Path, base: Path
                      ) -> list[str]:
    rows = []
    for name in REPORT_ORDER:
        if name not in results:
            continue
        p = _provenance(results[name])
        rows.append([f"[`{name}.json`]({_rel(directory / f'{name}.json', base)})",
                     str(p.get("date", NOT_RECORDED)), f"`{_short(p.get('commit'))}`",
                     _tree(p), f"`{_command(p)}`" + (" (quick)" if p.get("quick") else ""),
                     _machine(p, short=True)])
    return _md_table(["result", "date (UTC)", "commit", "tree", "command", "machine"], rows)


def _trials_section(result: dict[str, Any], plots: dict[str, str]) -> list[str]:
    cfg = result.get("config", {})
    overall = result.get("overall", {})
    first_seed = cfg.get("first_seed", 0)  # a result from before --seed: its seeds began at 0
    lines = ["## Randomized trials (`bench trials`)", "",
             f"Written {_when(result)}. {cfg.get('trials')} trials, "
             f"{cfg.get('feasible_per_cell')} feasible and {cfg.get('infeasible_per_cell')} "
             f"infeasible per robot and task, seeds from {first_seed}, "
             f"on {cfg.get('workers')} "
             f"{cfg.get('backend')} worker(s), {cfg.get('wall_s')} s. Targets: feasible "
             "success >= 98 %, infeasible trials failing cleanly with the right reason "
             "100 %. Success is over the trials whose set-up (the reach before `grasp`, "
             "the reach and grasp before `position`) succeeded; `set-up failed` counts the "
             "others. Planning: wall time in the deliberating skills; execution: the "
             "robot's (simulated) time; time to fail: wall time of the program under test. "
             "A robot that cannot walk gets trials drawn within reach of where it stands "
             "(`standing`); a trial whose task needs a part the robot lacks (`put_down`, "
             "which looks, without a head) counts in neither figure but as `lacking`, which "
             "must fail cleanly for want of that part (docs/robustness.md).",
             ""]
    rows = []
    for robot, by_task in result["trials"].items():
        for task, c in by_task.items():
            tested = c["feasible_trials"] - c["feasible_setup_failed"]
            shapes = ", ".join(f"{s} {v['passed']}/{v['trials']}"
                               for s, v in sorted(c.get("feasible_by_shape", {}).items()))
            rows.append([robot, task, f"{tested}/{c['feasible_trials']}",
                         _pct(c["feasible_success_rate"]), shapes, _num(c["plan_p50_ms"]),
                         _num(c["plan_p95_ms"]), _num(c["exec_p50_s"], 2),
                         f"{c['infeasible_trials']}", _pct(c["infeasible_clean_failure_rate"]),
                         _num(c["fail_p50_ms"]), _num(c["fail_max_ms"]),
                         _lacking(c)])
    lines += _md_table(["robot", "task", "tested / feasible", "success", "by shape",
                        "plan p50 ms", "plan p95 ms", "exec p50 s", "infeasible", "clean",
                        "fail p50 ms", "fail max ms", "lacking: failed cleanly"], rows)
    if overall:
        tested_all = overall.get("feasible_trials", 0) - overall.get("feasible_setup_failed", 0)
        lines += ["", f"Overall: feasible success {_pct(overall.get('feasible_success_rate'))} "
                      f"of {tested_all} "
                      f"tested; infeasible clean failures "
                      f"{_pct(overall.get('infeasible_clean_failure_rate'))} of "
                      f"{overall.get('infeasible_trials')}; slowest failure "
                      f"{_num(overall.get('fail_max_ms'))} ms; statuses "
                      f"{overall.get('statuses')}."]
    for key, caption in (("trials_success", "Success per robot and task"),
                         ("trials_planning", "Planning time of the successful feasible trials"),
                         ("trials_fail_time", "Time to fail of the infeasible trials")):
        if key in plots:
            lines += ["", f"![{caption}]({plots[key]})"]
    failures = result.get("failures", [])
    if failures:
        groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
        for f in failures:
            robot, task = f["label"].split("/")[:2]
            groups.setdefault((robot, task, _gist(f["verdict"])), []).append(f)
        lines += ["", f"Trials that did not pass ({len(failures)}), by robot, task and verdict "
                      "(numbers left out; every outcome is in `bench/results/trials.json`):", ""]
        for (robot, task, _), items in groups.items():
            seeds = ", ".join(f["label"].split("/", 2)[2] for f in items[:6])
            more = f", … ({len(items)} in all)" if len(items) > 6 else ""
            lines.append(f"- {robot} {task}, {len(items)} × ({seeds}{more}): "
                         f"{items[0]['verdict'][:240]}")
    return lines


def _lacking(cell: dict[str, Any]) -> str:
    """``lacks_head 48/50`` (``N not run`` for those not run), ``(standing)`` when the
    trials were drawn within reach of where the robot stands; ``—`` when neither.
    """
    out = [f"{kind} " + (f"{v['clean']}/{v['trials'] - v['not_run']}" if v["not_run"] <
                         v["trials"] else f"{v['trials']} not run")
           for kind, v in sorted(cell.get("lacking_by_part", {}).items())]
    if cell.get("standing_trials"):
        out.append("(standing)")
    return " ".join(out) or "—"


def _gist(verdict: str) -> str:
    """A verdict without its numbers and after its first clause: what kind of failure."""
    import re

    return re.sub(r"[-0-9.]+", "#", verdict)[:90]


def _planning_sets(result: dict[str, Any]) -> list[str]:
    """The planners per query set (and the hard sets pooled), and issue 17's targets."""
    blocks = list(result.get("sets", {}).items())
    blocks += [(f"hard: {robot}", f) for robot, f in result.get("hard_by_robot", {}).items()]
    if "hard" in result:
        blocks.append(("hard: all", result["hard"]))
    rows = []
    for name, s in blocks:
        ratios = s.get("ratios", {})
        for planner, f in s.get("planners", {}).items():
            ratio = "" if planner == "ours" else (
                f"{_num(ratios.get(f'{planner}_vs_ours_median'), 1)} / "
                f"{_num(ratios.get(f'{planner}_vs_ours_p95'), 1)}")
            rows.append([name, planner, f"{f.get('solved')} / {f.get('queries')}",
                         _num(f.get("median_ms"), 1), _num(f.get("mean_ms"), 1),
                         _num(f.get("p95_ms"), 1), _num(f.get("path_length_median_rad"), 2),
                         str(f.get("colliding")), ratio])
    lines = ["Processor time of every query (1 s budget), solved within it, median path length "
             "(rad), colliding paths (the proof of `validate_path` or the independent exact "
             "check every 0.001 rad finds a collision), and the baseline's time over ours at "
             "the median / p95. `strong`: OMPL RRTConnect over the collision skill's group "
             "checker (the exact check behind the broad phase), the same straight-edge try; "
             "`naive`: every pair, no broad phase.", ""]
    lines += _md_table(["set", "planner", "solved", "median ms", "mean ms", "p95 ms",
                        "length rad", "colliding", "its time / ours"], rows)
    t = result.get("targets")
    if t:
        lines += ["", "Issue 17's targets on the hard sets, pooled: " + "; ".join(
            f"{k} {_num(t['ours'][k], 3)} (target {t['target'][k]}: "
            f"{'met' if t['met'][k] else 'not met'})" for k in t["target"]) + "."]
    return lines


def _planning_section(result: dict[str, Any], plots: dict[str, str]) -> list[str]:
    lines = ["## Planning against a strong and a naive baseline (`bench planning`)", "",
             f"Written {_when(result)}.", ""]
    if "sets" in result:
        plot = ["", f"![Planning time on the bundled set, ours and the naive baseline]"
                    f"({plots['planning']})"] if "planning" in plots else []
        return lines + _planning_sets(result) + plot + _simplifier_section(result)
    rows = []
    for robot, f in result.get("robots", {}).items():
        rows.append([robot, str(f.get("group")), str(f.get("queries")),
                     _pct(f.get("solved_rate")), _num(f.get("median_ms"), 1),
                     _num(f.get("p95_ms"), 1), _pct(f.get("baseline_solved_rate")),
                     _num(f.get("baseline_median_ms"), 1), _num(f.get("baseline_p95_ms"), 1),
                     _num(f.get("speedup"), 1)])
    lines += _md_table(["robot", "group", "queries", "solved", "median ms", "p95 ms",
                        "baseline solved", "baseline median ms", "baseline p95 ms",
                        "speed-up"], rows)
    if "planning" in plots:
        lines += ["", f"![Planning time, ours and the baseline]({plots['planning']})"]
    return lines + _simplifier_section(result)


def _simplifier_section(result: dict[str, Any]) -> list[str]:
    lines: list[str] = []
    simplifier_rows = []
    for queries, by_subset in result.get("simplifiers", {}).items():
        for subset in ("straight", "searched"):
            figures = by_subset.get(subset, {})
            for name, f in figures.items():
                if isinstance(f, dict):
                    simplifier_rows.append([
                        queries, subset, str(figures.get("queries")), name,
                        _num(f.get("length_median_rad"), 3),
                        _num(f.get("length_vs_ours_median"), 3), _num(f.get("ms_median"), 1),
                        _num(f.get("ms_vs_ours_median"), 2), str(f.get("not_kept")),
                        str(f.get("failed_check"))])
    if simplifier_rows:
        lines += ["", "Path simplifiers on the same raw paths (the planner's with shortcutting "
                  "off): `ours` the random shortcuts the planner used to make, `ompl` what it "
                  "makes now (OMPL's `reduceVertices` and `ropeShortcutPath` at 0.5 rad), two "
                  "other OMPL ways. Length in radians, processor time (OMPL's with the check "
                  "of the pieces it leaves unchecked), medians, ratios to ours per query; "
                  "`straight`: the raw path is the direct edge.", ""]
        lines += _md_table(["queries", "subset", "n", "simplifier", "length rad",
                            "length / ours", "ms", "ms / ours", "not kept", "failed check"],
                           simplifier_rows)
    return lines


def _mtm_section(result: dict[str, Any], plots: dict[str, str]) -> list[str]:
    lines = ["## MTM-1 time against robot time for the demos (`bench mtm_demos`)", "",
             f"Written {_when(result)}. Each demo is run with `taskmatrix run ... --record "
             "DIR` and analysed with `taskmatrix mtm --trace DIR --json`.", ""]
    rows = []
    for robot, by_demo in result.get("demos", {}).items():
        for demo, f in by_demo.items():
            if not f.get("available"):
                rows.append([robot, demo, "—", "—", "—", f"not available: {f.get('reason')}"])
            else:
                rows.append([robot, demo, _num(f["robot_s"], 2), _num(f["human_s"], 2),
                             _num(f["ratio"], 1), f"`{f['codes']}`"])
    lines += _md_table(["robot", "demo", "robot s", "human s (MTM-1)", "robot / human",
                        "elements"], rows)
    if "mtm" in plots:
        lines += ["", f"![Robot and human time per demo]({plots['mtm']})"]
    return lines


def _generic_section(name: str, result: dict[str, Any]) -> list[str]:
    lines = [f"## `bench {name}`", "", f"Written {_when(result)}.", ""]
    rows = _generic_rows(result)
    if rows:
        lines += rows
    else:
        lines.append("```\n" + json.dumps(result, indent=1)[:3000] + "\n```")
    return lines


def _collision_section(result: dict[str, Any]) -> list[str]:
    lines = ["## The fast collision check against the exact ones (`bench collision`)", "",
             f"Written {_when(result)}.", "",
             f"Per robot, {result.get('scene', 'the scene')}, configurations near rest "
             f"(the arm + torso group's joints perturbed by "
             f"{result.get('perturbation_rad', '?')} rad): medians per configuration. "
             "Baselines: the plain full mesh check (Pinocchio's `computeCollisions` over "
             "every pair of the whole model and the scene, no broad phase, no early stop) "
             "and Pinocchio's broad phase (the same pairs behind coal's broad phase, "
             "stopping at the first contact), and the group's own exact check (only the "
             "pairs the group can change, behind the broad phase: what the planner can use "
             "instead). Ours: the group's fast sphere check, batched "
             f"({result.get('batch', '?')} a call) and one configuration a call. A speed-up "
             "below 1 is a slow-down.", "",
             "On CPU time (the process's own; waiting for a core on a shared machine does "
             "not add to it):", ""]
    head = ["robot", "group", "full mesh µs", "broad phase µs", "group exact µs",
            "fast batched µs", "fast single µs", "batched vs full mesh",
            "batched vs broad phase", "batched vs group exact", "single vs full mesh",
            "single vs broad phase"]

    def ratio(f: dict[str, Any], over: str, under: str) -> float | None:
        a, b = f.get(over), f.get(under)
        return a / b if isinstance(a, float) and isinstance(b, float) and b > 0 else None

    def rows(clock: str) -> list[list[str]]:
        out = []
        for robot, f in result.get("robots", {}).items():
            out.append([robot, str(f.get("group")), _num(f.get(f"full{clock}_us")),
                        _num(f.get(f"exact_broadphase{clock}_us")),
                        _num(f.get(f"group_exact{clock}_us")),
                        _num(f.get(f"group_batched{clock}_us")),
                        _num(f.get(f"group_single{clock}_us")),
                        _x(f.get(f"speedup_group_batched{clock}")),
                        _x(f.get(f"speedup_group_batched_vs_broadphase{clock}")),
                        _x(ratio(f, f"group_exact{clock}_us", f"group_batched{clock}_us")),
                        _x(f.get(f"speedup_group_single{clock}")),
                        _x(f.get(f"speedup_group_single_vs_broadphase{clock}"))])
        return out

    if any("full_cpu_us" in f for f in result.get("robots", {}).values()):
        lines += _md_table(head, rows("_cpu"))
        lines += ["", "On wall time (a long call, such as the full mesh check, is interrupted "
                      "more often on a loaded machine than a short one):", ""]
    lines += _md_table(head, rows(""))
    lines += ["", "The fast checks' answers, and the rest of the figures (the whole model's "
                  "fast check, the robot's own pairs only, set-up time, leaf spheres):", ""]
    lines += _generic_rows(result, ("false_positive_rate", "full_false_positive_rate",
                                    "collision_rate", "missed", "configs", "full_self_us",
                                    "fast_batched_us", "fast_single_us", "leaf_spheres",
                                    "setup_s"))
    return lines


def _executor_section(result: dict[str, Any]) -> list[str]:
    lines = ["## The executor: overhead per tick and message, fixate's speed "
             "(`bench executor`)", "", f"Written {_when(result)}.", "",
             "Per robot in the living room, at 100 Hz: the wall time per tick of a program "
             "that does nothing (the executor's own cost), per message of programs that "
             "complete at once, and the real-time factor (simulated seconds per wall "
             "second) of a fixate on a ball rolling to and fro across the table: 1 is real "
             "time, below 1 slower than real time.", ""]
    rows = []
    for robot, f in result.get("robots", {}).items():
        rows.append([robot, _num(f.get("tick_us")), _num(f.get("tick_cpu_us")),
                     _num(f.get("message_us"), 1), _num(f.get("message_cpu_us"), 1),
                     _num(f.get("fixate_realtime_factor"), 2),
                     _num(f.get("fixate_realtime_factor_cpu"), 2),
                     _num(f.get("fixate_seconds"), 1), _num(f.get("fixate_wall_s"), 1),
                     _num(f.get("fixate_cpu_s"), 1), str(f.get("fixate_status", "—")),
                     _num(f.get("fixate_error_deg"), 2), str(f.get("fixate_blocked", "—"))])
    lines += _md_table(["robot", "idle tick µs", "(CPU)", "message µs", "(CPU)",
                        "fixate real-time factor", "(on CPU time)", "fixate simulated s",
                        "wall s", "CPU s", "fixate ended", "view error at the end °",
                        "a step blocked"], rows)
    lines += ["", "On CPU time: simulated seconds per second of the process's own CPU time, "
                  "which waiting for a core on a shared machine does not add to."]
    return lines


def _x(x: float | None) -> str:
    return "—" if x is None else f"{x:.2g}×" if x < 10 else f"{x:.0f}×"


def _generic_rows(result: dict[str, Any], only: Sequence[str] | None = None) -> list[str]:
    robots = result.get("robots", {})
    columns: list[str] = []
    for figures in robots.values():
        for key, value in figures.items():
            if isinstance(value, int | float) and not isinstance(value, bool) \
                    and key not in columns and (only is None or key in only):
                columns.append(key)
    rows = [[robot, *(_num(f.get(c), 3) if isinstance(f.get(c), float) else str(f.get(c, ""))
                      for c in columns)] for robot, f in robots.items()]
    return _md_table(["robot", *columns], rows) if rows else []


def write_report(results_dir: Path | None = None, report: Path | None = None,
                 plots_dir: Path | None = None) -> Path:
    """Write the report from every result file in ``results_dir`` (the full runs' by
    default, into ``bench/REPORT.md``); return its path.
    """
    results_dir = results_root() if results_dir is None else results_dir
    report = report_path() if report is None else report
    plots_dir = report.parent / "plots" if plots_dir is None else plots_dir
    results = _read_results(results_dir)
    quick = results_dir.name == "quick"
    plots = make_plots(results, plots_dir, relative_to=report.parent)
    lines = ["# Benchmark report" + (" (quick runs)" if quick else ""), "",
             "Written by `taskmatrix bench` (`bench/runner.py`) from the result files in "
             f"`{_rel(results_dir, report.parent)}/`; each result records when, at which "
             "commit, by which command and on what machine it was measured (its "
             "`provenance`). Regenerate with `taskmatrix bench` (all: about an hour on 2 "
             "cores, the trials most of it) or `taskmatrix bench NAME`. "
             + ("These are quick runs (`--quick`): small checks, not the figures; those are "
                "in `bench/REPORT.md`." if quick else
                "A quick run (`taskmatrix bench --quick`) writes `bench/results/quick/` "
                "and its own report there, never these."), ""]
    if results:
        lines += ["Where each section's figures come from:", "",
                  *_provenance_table(results, results_dir, report.parent), "",
                  "Each file's `provenance` holds the rest: the exact command line, the "
                  "commit's date, the changed paths, the OS, the library versions, and for "
                  "results measured before there was a provenance block, what was not "
                  "recorded and how the rest was filled in.", "",
                  "Times depend on the machine and on what else ran on it (each result "
                  "records the load average when it was written; this project's machine is "
                  "shared): ratios against a baseline measured in the same run are what to "
                  "compare.", ""]
    if not plots and results:
        lines += ["(No plots: matplotlib is not installed.)", ""]
    for name in REPORT_ORDER:
        if name not in results:
            continue
        result = results[name]
        if name == "trials" and "trials" in result:
            section = _trials_section(result, plots)
        elif name == "planning":
            section = _planning_section(result, plots)
        elif name == "mtm_demos" and "demos" in result:
            section = _mtm_section(result, plots)
        elif name == "collision":
            section = _collision_section(result)
        elif name == "executor":
            section = _executor_section(result)
        else:
            section = _generic_section(name, result)
        lines += [*section, ""]
    report.parent.mkdir(parents=True, exist_ok=True)
    tmp = report.with_suffix(".md.tmp")
    tmp.write_text("\n".join(lines))
    tmp.replace(report)
    return report


def _rel(path: Path, base: Path) -> str:
    try:
        return str(path.resolve().relative_to(base.resolve()))
    except ValueError:
        return str(path)


def make_plots(results: dict[str, dict[str, Any]], plots_dir: Path, *, relative_to: Path
               ) -> dict[str, str]:
    """PNG plots of the results, by key, as paths relative to ``relative_to``; empty when
    matplotlib is missing.
    """
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return {}
    plots_dir.mkdir(parents=True, exist_ok=True)
    out: dict[str, str] = {}

    def save(fig: Any, key: str) -> None:
        path = plots_dir / f"{key}.png"
        fig.tight_layout()
        fig.savefig(path, dpi=90)
        plt.close(fig)
        out[key] = _rel(path, relative_to)

    trials = results.get("trials")
    if trials and trials.get("trials"):
        table = trials["trials"]
        robots = list(table)
        tasks = sorted({t for r in table.values() for t in r}, key=_task_order)
        fig, axes = plt.subplots(1, 2, figsize=(11, 3.6), sharey=True)
        width = 0.8 / max(1, len(robots))
        for k, robot in enumerate(robots):
            xs = [i + (k - (len(robots) - 1) / 2) * width for i in range(len(tasks))]
            for ax, key in zip(axes, ("feasible_success_rate", "infeasible_clean_failure_rate"),
                               strict=True):
                ys = [100 * (table[robot].get(t, {}).get(key) or 0.0) for t in tasks]
                ax.bar(xs, ys, width, label=robot)
        for ax, title, target in zip(axes, ("feasible: success %", "infeasible: clean failure %"),
                                     (98, 100), strict=True):
            ax.axhline(target, color="k", lw=0.8, ls="--")
            ax.set_xticks(range(len(tasks)), tasks)
            ax.set_title(title)
            ax.set_ylim(0, 105)
        axes[0].legend(fontsize=8, ncol=2)
        save(fig, "trials_success")
        outcomes = trials.get("outcomes", [])
        planned: dict[tuple[str, str], list[float]] = {(o["robot"], o["task"]): []
                                                       for o in outcomes}
        for o in outcomes:
            if o["feasible"] and o["passed"]:
                planned[(o["robot"], o["task"])].append(o["plan_ms"])
        cells = [(k, v) for k, v in sorted(planned.items(), key=lambda kv: (
            _task_order(kv[0][1]), kv[0][0])) if v]
        if cells:
            fig, ax = plt.subplots(figsize=(11, 3.6))
            ax.boxplot([v for _, v in cells], showfliers=True)
            ax.set_xticks(range(1, len(cells) + 1), [f"{t}\n{r}" for (r, t), _ in cells],
                          fontsize=7)
            ax.set_ylabel("planning ms (processor)")
            ax.set_yscale("log")
            save(fig, "trials_planning")
        kinds: dict[str, list[float]] = {}
        for o in outcomes:
            if not o["feasible"]:
                kinds.setdefault(f"{o['task']}\n{o['kind']}", []).append(
                    (o.get("cpu_ms") or o["wall_ms"] or o["total_ms"]) / 1000)
        if kinds:
            fig, ax = plt.subplots(figsize=(11, 3.6))
            names = sorted(kinds, key=lambda s: (_task_order(s.split("\n")[0]), s))
            ax.boxplot([kinds[n] for n in names])
            ax.set_xticks(range(1, len(names) + 1), names, fontsize=7)
            ax.set_ylabel("time to fail, s (wall)")
            save(fig, "trials_fail_time")
    planning = results.get("planning")
    if planning and planning.get("robots"):
        fig, ax = plt.subplots(figsize=(6, 3.2))
        labels, ours, base = [], [], []
        for robot, f in planning["robots"].items():
            labels.append(robot)
            ours.append([f.get("median_ms", 0), f.get("p95_ms", 0)])
            base.append([f.get("baseline_median_ms", 0), f.get("baseline_p95_ms", 0)])
        for i, (o, b) in enumerate(zip(ours, base, strict=True)):
            ax.bar([i - 0.3, i - 0.1], o, 0.2, color=["#2e86c1", "#85c1e9"])
            ax.bar([i + 0.1, i + 0.3], b, 0.2, color=["#c0392b", "#f1948a"])
        ax.set_xticks(range(len(labels)), labels)
        ax.set_ylabel("ms per query")
        ax.set_yscale("log")
        ax.set_title("ours (blue: median, p95) and the naive baseline (red)")
        save(fig, "planning")
    mtm = results.get("mtm_demos")
    if mtm and mtm.get("demos"):
        pairs = [(r, d, f) for r, by in mtm["demos"].items() for d, f in by.items()
                 if f.get("available")]
        if pairs:
            fig, ax = plt.subplots(figsize=(11, 3.6))
            xs = list(range(len(pairs)))
            ax.bar([x - 0.2 for x in xs], [f["robot_s"] for _, _, f in pairs], 0.4,
                   label="robot (simulated)")
            ax.bar([x + 0.2 for x in xs], [f["human_s"] for _, _, f in pairs], 0.4,
                   label="human (MTM-1)")
            ax.set_xticks(list(xs), [f"{d}\n{r}" for r, d, _ in pairs], fontsize=7)
            ax.set_ylabel("seconds")
            ax.legend(fontsize=8)
            save(fig, "mtm")
    return out


def _task_order(task: str) -> int:
    order = ("reach", "grasp", "position", "pick_up", "put_down")
    return order.index(task) if task in order else len(order)
