"""The ``taskmatrix`` command line.

Exit codes: 0 done, 1 the behaviour failed, 2 bad input (a file, an argument, a robot or a
scene that cannot be used), with a one-line reason on stderr. ``--json`` prints one JSON
object on stdout and nothing else there.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import yaml

from taskmatrix.backends import BACKENDS
from taskmatrix.cliutil import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, CommandParser
from taskmatrix.errors import InputError, SceneError, TaskMatrixError
from taskmatrix.mtm.cli import add_parser as add_mtm_parser
from taskmatrix.viz.cli import add_parsers as add_viz_parsers
from taskmatrix.viz.cli import add_run_options as add_view_options
from taskmatrix.viz.cli import view_after_run, write_replay
from taskmatrix.yamlio import load_yaml

# Each command imports what it runs (the robot layer, the runtime, the machines, scenes, the
# demos) inside its function: those load numpy, Pinocchio, coal and OMPL, a second or more that
# `taskmatrix --help`, `mtm --sequence` or a `check` of one scene should not wait for.


class UsageError(InputError):
    """A command-line argument that cannot be used."""


def resolve_scene_path(name_or_path: str) -> Path:
    """A scene file from a path or an example name; an unknown one names ``--scene``."""
    from taskmatrix.runtime.api import scene_path

    try:
        return scene_path(name_or_path)
    except InputError as exc:
        raise UsageError(exc.message, field="--scene") from exc


def _emit(args: argparse.Namespace, payload: dict[str, Any], text: str) -> None:
    if getattr(args, "json", False):
        sys.stdout.write(json.dumps(payload, indent=None, sort_keys=False) + "\n")
    else:
        sys.stdout.write(text.rstrip("\n") + "\n")


# -------------------------------------------------------------------------------------------
def cmd_robots(args: argparse.Namespace) -> int:
    """List the bundled robots with their degrees of freedom, hands, head and base."""
    from taskmatrix.robot.model import bundled_robots, load_robot

    robots = {}
    for name in bundled_robots():
        robots[name] = load_robot(name).describe()
    lines = [f"{'robot':8s} {'dof':>4s} {'base':7s} {'hands (arm dof + fingers)':34s} head"]
    for name, d in robots.items():
        hands = ", ".join(f"{s} {h['arm_dof']}+{h['fingers']}" for s, h in d["hands"].items())
        head = f"{d['head']['group']} ({d['head']['dof']})" if d["head"] else "none"
        lines.append(f"{name:8s} {d['dof']:>4d} {d['base']:7s} {hands:34s} {head}")
    _emit(args, {"robots": robots}, "\n".join(lines))
    return EXIT_OK


def cmd_port(args: argparse.Namespace) -> int:
    """Draft a robot profile from a URDF (and an SRDF), saying what it guessed and what to check.

    The guesses go to stderr, one a line (``--json``: all in one object on stdout). Exit 0
    once the draft is written, even when it does not load yet (the last line says why); 2 on
    bad input, with nothing written.
    """
    from taskmatrix.robot.port import port

    result = port(args.urdf, args.output, srdf=args.srdf, package_dirs=args.package_dir,
                  name=args.name, samples=args.samples, seed=args.seed, force=args.force)
    if args.json:
        sys.stdout.write(json.dumps(result.to_dict()) + "\n")
        return EXIT_OK
    for guess in result.guesses:
        sys.stderr.write(f"taskmatrix port: guess: {guess.line()}\n")
    for warning in result.warnings:
        sys.stderr.write(f"taskmatrix port: warning: {warning}\n")
    if result.rest_collisions:
        pairs = ", ".join(f"{a}/{b}" for a, b in result.rest_collisions)
        sys.stderr.write(f"taskmatrix port: check: the rest posture is in self-collision: "
                         f"{pairs}\n")
    wrote = f"wrote {result.profile}" + (f" and {result.srdf}" if result.srdf_written else "")
    if result.loads:
        sys.stdout.write(f"{wrote}; it loads (taskmatrix check {result.profile})\n")
    else:
        sys.stdout.write(f"{wrote}; it does not load yet\n")
        sys.stderr.write(f"taskmatrix port: the draft does not load yet: {result.error}\n")
    return EXIT_OK


def _check_one(path: Path) -> tuple[str, str]:
    """Validate one file by its kind; return (kind, summary). Raises InputError."""
    root = load_yaml(path, error=SceneError)
    keys = set(root.value) if root.is_mapping() else set()
    if "urdf" in keys:
        from taskmatrix.robot.model import Robot
        from taskmatrix.robot.profile import load_profile

        robot = Robot(load_profile(path))
        for warning in robot.warnings:
            sys.stderr.write(f"taskmatrix check: warning: {warning}\n")
        return "robot profile", f"{robot.name}: {robot.dof} dof, hands {', '.join(robot.hands)}"
    if keys & {"machine", "sequence", "task"}:
        from taskmatrix.mdm import check_behaviour

        spec, warnings = check_behaviour(path)
        for warning in warnings:
            sys.stderr.write(f"taskmatrix check: warning: {warning}\n")
        return "behaviour", (f"{spec.name}: {len(spec.states)} states, "
                             f"{len(spec.transitions)} transitions"
                             + (f", {len(warnings)} warnings" if warnings else ""))
    from taskmatrix.world.moveit import is_planning_scene, load_planning_scene

    if is_planning_scene(path):
        moveit = load_planning_scene(path)
        return "MoveIt planning scene", (f"{moveit.name}: {len(moveit.objects)} collision "
                                         "objects (frames resolved when a robot loads it)")
    if keys & {"fixtures", "objects", "agents", "placements"}:
        from taskmatrix.skills.pinocchio.scene_check import load_checked_scene

        scene = load_checked_scene(path)
        return "scene", f"{scene.name}: {len(scene.objects)} objects and fixtures"
    raise SceneError("not a file taskmatrix knows: expected a scene (with 'fixtures' or "
                     "'objects'), a behaviour (with 'machine', 'sequence' or 'task') or a "
                     "robot profile (with 'urdf')", file=path)


def checked_path(name_or_path: str) -> Path:
    """A file to check: a path, or the name of a bundled scene, program or task file
    (``living_room``) or of a bundled robot (``talos``: its profile); a name that is none of
    them is read as a path (no such file).
    """
    from taskmatrix.bundled import find_example
    from taskmatrix.robot.model import BUNDLED_DIR, bundled_robots

    path = Path(name_or_path)
    if path.exists():
        return path
    found = {kind: p for kind in ("scenes", "programs", "tasks")
             if (p := find_example(kind, name_or_path)) is not None}
    if name_or_path in bundled_robots():
        found["robots"] = BUNDLED_DIR / name_or_path / "profile.yaml"
    if len(found) > 1:
        kinds = " and a bundled ".join(kind.removesuffix("s") for kind in found)
        raise UsageError(f"'{name_or_path}' names a bundled {kinds}; give the file's path",
                         field="FILE")
    return next(iter(found.values()), path)


def cmd_check(args: argparse.Namespace) -> int:
    """Validate scene files, behaviour files and robot profiles (paths, or the names of
    bundled examples); every error names file, line and field.
    """
    results = []
    failed = False
    for f in args.files:
        try:
            kind, summary = _check_one(checked_path(f))
            results.append({"file": f, "ok": True, "kind": kind, "summary": summary})
        except InputError as exc:
            failed = True
            lines = str(exc).splitlines() or [str(exc)]
            results.append({"file": f, "ok": False, "error": lines[0], "errors": lines})
            if not args.json:
                sys.stderr.writelines(f"taskmatrix check: {line}\n" for line in lines)
    text = "\n".join(f"ok  {r['file']} ({r['kind']}: {r['summary']})"
                     for r in results if r["ok"])
    _emit(args, {"ok": not failed, "files": results}, text or "no file was valid")
    return EXIT_BAD_INPUT if failed else EXIT_OK


def bench_runner() -> Any:
    """The ``bench.runner`` module of the source checkout that taskmatrix runs from.

    A checkout holds the package at ``ROOT/src/taskmatrix`` and the benchmarks at
    ``ROOT/bench``; an installed package (a wheel) has no benchmarks.

    Raises:
        UsageError: taskmatrix does not run from a checkout.
    """
    import importlib
    from importlib import resources

    package = Path(str(resources.files("taskmatrix")))
    root = package.parent.parent
    if not (package.parent.name == "src" and (root / "pyproject.toml").is_file()
            and (root / "bench" / "runner.py").is_file()):
        raise UsageError(f"the benchmarks (bench/) are in the source checkout, not in the "
                         f"installed package ({package}): run it from a clone of the "
                         f"taskmatrix repository, installed with `pip install -e .`")
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    return importlib.import_module("bench.runner")


def cmd_bench(args: argparse.Namespace) -> int:
    """Run benchmarks under bench/, write bench/results/NAME.json and bench/REPORT.md (a
    quick run: bench/results/quick/), each result with its provenance.

    The benchmarks are part of the source checkout, not of the installed package: this
    runs when taskmatrix itself runs from a checkout (``pip install -e .``, or ``src`` on
    ``PYTHONPATH``), and otherwise says so and exits 2.
    """
    runner = bench_runner()
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {args.workers}", field="--workers")
    counts = None
    if args.trials is not None:
        try:
            feasible, infeasible = (int(v) for v in args.trials.split(","))
        except ValueError:
            raise UsageError(f"--trials must be two whole numbers F,I, got {args.trials!r}",
                             field="--trials") from None
        if feasible < 0 or infeasible < 0 or feasible + infeasible == 0:
            raise UsageError(f"--trials must be two counts, not negative, not both 0, got "
                             f"{args.trials!r}", field="--trials")
        counts = (feasible, infeasible)
    if args.seed is not None and args.seed < 0:
        raise UsageError(f"--seed must be 0 or more, got {args.seed}", field="--seed")
    robots = None if args.robot is None else [n.strip() for n in args.robot.split(",")]
    tasks = None if args.task is None else [n.strip() for n in args.task.split(",")]
    options = None
    if args.moveit is not None:
        if args.names != ["planning"]:
            raise UsageError("--moveit DIR is an option of bench planning alone: "
                             "taskmatrix bench planning --moveit DIR", field="--moveit")
        options = {"planning": {"moveit": args.moveit}}
    out = runner.run(args.names, quick=args.quick, workers=args.workers, ray=args.ray,
                     counts=counts, seed=args.seed, note=args.note, robots=robots,
                     tasks=tasks, options=options,
                     echo=None if args.json else sys.stdout.write)
    if args.json:
        payload = out[args.names[0]] if len(args.names) == 1 else out
        sys.stdout.write(json.dumps(payload) + "\n")
    return EXIT_OK


def world_summary(state: Any) -> dict[str, Any]:
    """Object positions, what each hand holds, objects removed: JSON-friendly."""
    return {
        "objects": {n: [round(float(v), 4) for v in state.object_poses[n].translation]
                    for n in state.present_objects()},
        "held": {side: att.object for side, att in state.attachments.items()},
        "removed": sorted(state.removed),
    }


def parse_params(pairs: list[str]) -> dict[str, Any]:
    """``--param k=v`` values; ``v`` is read as YAML (``3``, ``true``, ``[1, 2]``, text)."""
    out: dict[str, Any] = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise UsageError(f"a parameter is written key=value, got {pair!r}", field="--param")
        try:
            out[key] = yaml.safe_load(value) if value else ""
        except yaml.YAMLError:
            out[key] = value
    return out


class Progress:
    """Shows on a terminal (stderr) when each state starts and how it ends."""

    def __init__(self, stream: Any) -> None:
        self.stream = stream

    def started(self, name: str, task: str, time: float) -> None:
        """A task instance started."""
        self.stream.write(f"[{time:7.2f} s] {'  ' * name.count('/')}{name} ({task}) started\n")

    def heard(self, message: Any) -> None:
        """A message was sent."""
        if message.kind == "planning-started":
            return
        what = message.kind + (f" [{message.failure_kind}]" if message.failure_kind else "") \
            + (f": {message.reason}" if message.reason else "")
        self.stream.write(f"[{message.time:7.2f} s] {'  ' * message.source.count('/')}"
                          f"{message.source} {what}\n")


def failure_summary(program: Any, result: Any) -> dict[str, Any]:
    """``--json``'s ``failed``: where and why a run failed.

    ``reason`` is the run's headline (the program's reason: at most 200 characters, naming
    the first failure and, when another ended the run, that one); ``state`` the instance
    whose failure ended the run (for a machine, the innermost of the uncaught chain),
    ``first`` the one that failed first (at any depth, caught or not); ``kind`` the kind of
    the failure that ended the run; ``causes`` the details, one line each, each once: the
    program's (for a machine, the first failure and its details, then the chain down to the
    state that ended it).
    """
    from taskmatrix.mdm import Machine

    failures = [m for m in result.messages if m.kind == "task-failed"]
    mine = [m for m in failures if m.source == program.name]
    state = first = program.name
    if isinstance(program, Machine) and program.last is not None:
        state = program.last[0]
        first = program.first[0] if program.first is not None else state
    if result.error is not None:  # a task's hook raised: that task ended the run
        state = first = result.error.task
    return {"state": state, "first": first, "reason": result.reason,
            "kind": None if result.kind is None else str(result.kind),
            "causes": list(mine[-1].causes) if mine else []}


def run_behaviour(args: argparse.Namespace, path: Path) -> int:
    """Run a behaviour file (a machine, a sequence or one task) as ``taskmatrix run`` does."""
    from taskmatrix.mdm import load_behaviour, single_program
    from taskmatrix.runtime.api import World, make_backend
    from taskmatrix.runtime.executor import Executor, tick_report

    spec = load_behaviour(path)  # bad input is reported before any loading
    for warning in spec.check():
        sys.stderr.write(f"taskmatrix {args.command}: warning: {warning}\n")
    params = parse_params(args.param or [])
    program = single_program(spec, params)
    if args.dt <= 0:
        raise UsageError(f"--dt must be positive, got {args.dt}", field="--dt")
    if args.rate is not None and not args.realtime:
        raise UsageError("--rate paces a --realtime run: give --realtime too", field="--rate")
    if args.rate is not None:
        if args.rate <= 0:
            raise UsageError(f"--rate must be positive, got {args.rate}", field="--rate")
        args.dt = 1.0 / args.rate  # a tick of the simulated clock per period
    if args.max_time <= 0:
        raise UsageError(f"--max-time must be positive, got {args.max_time}", field="--max-time")
    scene_file = resolve_scene_path(args.scene)
    world = World.load(args.robot, str(scene_file), seed=args.seed,
                       backend=getattr(args, "backend", "kinematic"))
    note = world.standing.note() if world.standing is not None else None
    if note:
        sys.stderr.write(f"{note}\n")
    executor = Executor(world.state, world.skills.body, world.skills, dt=args.dt,
                        planning_time=args.planning_time, backend=make_backend(world))
    if not args.json:
        progress = Progress(sys.stderr)
        executor.listeners.append(progress.heard)
        executor.on_start.append(progress.started)
    t0 = time.perf_counter()
    result = executor.run(program, max_time=args.max_time, realtime=args.realtime)
    wall = time.perf_counter() - t0
    from taskmatrix.runtime.record import task_entries

    tasks = task_entries(result.trace)
    payload: dict[str, Any] = {
        "status": result.status,
        "robot": world.skills.body.name,
        "program": str(path),
        "scene": str(scene_file),
        "seed": args.seed,
        "backend": world.backend,
        "simulated_s": round(result.simulated_time, 4),
        "planning_time": args.planning_time,
        "ticks": tick_report(executor.tick_wall, args.dt) | {"realtime": args.realtime},
        "planning_s": round(sum(b - a for t in result.trace.timings.values()
                                for a, b in t.planning), 4),
        "wall_s": round(wall, 4),
        "tasks": tasks,
        "messages": [m.to_dict() for m in result.messages],
        "world": world_summary(world.state),
    }
    if world.standing is not None:
        payload["placement"] = world.standing.to_dict()
    failed = None
    if not result.ok:
        failed = failure_summary(program, result)
        payload["failed"] = failed
    record_dir = args.record
    if getattr(args, "view", False) and not record_dir:
        record_dir = tempfile.mkdtemp(prefix="taskmatrix-run-")
    if record_dir:
        from taskmatrix.runtime.record import save_record

        meta = {k: v for k, v in payload.items() if k not in ("tasks", "messages")}
        meta |= {"robot": args.robot, "robot_name": world.skills.body.name, "dt": args.dt,
                 "reason": result.reason, "kind": failed["kind"] if failed else None,
                 "params": params,
                 "machine": spec.describe() if program.task_name == "machine" else None}
        hands = sorted(world.skills.body.hands)
        save_record(record_dir, result.trace, meta,
                    objects=list(world.state.object_poses), hands=hands)
        payload["record"] = str(record_dir)
        try:
            payload["replay"] = str(write_replay(record_dir))
        except InputError as exc:
            sys.stderr.write(f"taskmatrix {args.command}: warning: no replay.html: {exc}\n")
    text = "\n".join(f"{t['name']:28s} {t['status']:14s} {t['duration']:7.2f} s"
                     + (f"  {t['reason']}" if t.get("reason") else "") for t in tasks)
    thinking = (f", {payload['planning_s']} s of it planning" if args.planning_time == "charged"
                else ", planning not counted")
    ticks = payload["ticks"]
    paced = (f"\nreal time at {ticks['rate_hz']:g} Hz: {ticks['misses']} of {ticks['ticks']} "
             f"ticks missed their deadline; tick work p50 {ticks['p50_ms']} ms, p99 "
             f"{ticks['p99_ms']} ms, max {ticks['max_ms']} ms") if args.realtime else ""
    _emit(args, payload, text + f"\n{result.status} after {payload['simulated_s']} s "
                                f"simulated{thinking} ({payload['wall_s']} s wall){paced}")
    if failed is not None:
        sys.stderr.write(f"taskmatrix {args.command}: {program.name} failed "
                         f"[{failed['kind']}]: {failed['reason']}\n")
    if result.error is not None and getattr(args, "debug", False):
        import traceback

        sys.stderr.write("".join(traceback.format_exception(result.error.error)))
    if getattr(args, "view", False):
        view_after_run(record_dir, args)
    return EXIT_FAILED if failed is not None else EXIT_OK


def behaviour_file(name_or_path: str) -> Path:
    """A behaviour file from a path or a bundled program's name (``pick_up``).

    A bare name (no folder, no suffix) that is neither a file nor a bundled program is an
    error that lists the programs; anything else is read as a path (no such file).
    """
    from taskmatrix.bundled import example_names, file_or_example

    found = file_or_example("programs", name_or_path)
    if found is not None:
        return found
    path = Path(name_or_path)
    if path.name == name_or_path and not path.suffix:
        raise UsageError(f"no behaviour file or bundled program '{name_or_path}'; bundled "
                         f"programs: {', '.join(example_names('programs'))}", field="FILE")
    return path


def cmd_run(args: argparse.Namespace) -> int:
    """Run a behaviour file (a path or a bundled program's name) on a robot in a scene."""
    return run_behaviour(args, behaviour_file(args.file))


def cmd_demo(args: argparse.Namespace) -> int:
    """Run a named demo on a robot: a bundled program (taskmatrix/examples/programs), or
    reachability.
    """
    from taskmatrix.bundled import example_names, find_example
    from taskmatrix.demos import DEMOS, run_demo

    if args.name in DEMOS:
        payload, text = run_demo(args.name, robot=args.robot, scene=args.scene)
        note = payload.get("placement", {}).get("note")
        if note:
            sys.stderr.write(f"{note}\n")
        _emit(args, payload, text)
        return EXIT_OK if payload.get("ok", True) else EXIT_FAILED
    path = find_example("programs", args.name)
    if path is None:
        known = sorted([*DEMOS, *example_names("programs")])
        raise UsageError(f"unknown demo '{args.name}'; demos: {', '.join(known)}",
                         field="demo")
    return run_behaviour(args, path)


def cmd_plan(args: argparse.Namespace) -> int:
    """Plan a MoveIt ``MotionPlanRequest`` for a robot in a scene (ours or a MoveIt
    ``PlanningScene``): the status, processor time, path length and the path. Exit 0 when
    a path is found, 1 when the request fails (its status and reason on stderr), 2 on bad
    input.
    """
    from taskmatrix.runtime.api import World, plan_request
    from taskmatrix.world.moveit import load_motion_request

    request = load_motion_request(args.request)  # bad input before anything loads
    scene_file = resolve_scene_path(args.scene)
    world = World.load(args.robot, str(scene_file), seed=args.seed)
    result = plan_request(world, request, seed=args.seed)
    waypoints = [[round(float(v), 6) for v in row] for row in result.path]
    payload: dict[str, Any] = {
        "status": str(result.status),
        "time": round(float(result.processor_time), 4),
        "path_length": round(result.length(), 6),
        "joints": list(result.joints),
        "waypoints": waypoints,
        "group": result.group,
        "planner": result.planner,
        "wall_s": round(float(result.planning_time), 4),
        "robot": world.skills.body.name,
        "scene": str(scene_file),
        "request": str(args.request),
        "seed": args.seed,
    }
    if not result.ok:
        payload["reason"] = result.reason
        payload["kind"] = str(result.status.kind)
    lines = [f"{result.status}: group {result.group}, {result.planner}, "
             f"{payload['time']} s processor time, path length {payload['path_length']}"]
    if waypoints:
        lines.append("joints: " + " ".join(result.joints))
        lines += [" ".join(f"{v:.4f}" for v in row) for row in waypoints]
    _emit(args, payload, "\n".join(lines))
    if not result.ok:
        sys.stderr.write(f"taskmatrix plan: {result.status} [{result.status.kind}]: "
                         f"{result.reason}\n")
        return EXIT_FAILED
    return EXIT_OK


# -------------------------------------------------------------------------------------------
def add_run_options(p: argparse.ArgumentParser) -> None:
    """``--view`` (and its options), from the viewer's package."""
    add_view_options(p)


def _run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--param", action="append", metavar="K=V",
                   help="a machine parameter (repeatable); V is read as YAML")
    p.add_argument("--seed", type=int, default=0, help="random seed (planning)")
    p.add_argument("--backend", choices=BACKENDS, default="kinematic",
                   help="what moves the robot: kinematic (commands carried out exactly, the "
                        "default) or mujoco (physics; docs/backends.md)")
    p.add_argument("--dt", type=float, default=0.01, help="seconds per tick")
    p.add_argument("--max-time", type=float, default=300.0,
                   help="simulated seconds the behaviour may run")
    p.add_argument("--record", metavar="DIR", help="write the trace to this directory")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--realtime", action="store_true",
                   help="pace the ticks to the wall clock and report deadline misses and "
                        "the ticks' p50/p99/max")
    p.add_argument("--rate", type=float, default=None, metavar="HZ",
                   help="ticks per second of a --realtime run (default 100, i.e. --dt 0.01)")
    p.add_argument("--planning-time", choices=("charged", "free"),
                   default=os.environ.get("TASKMATRIX_PLANNING_TIME", "charged"),
                   help="charged (the default, or $TASKMATRIX_PLANNING_TIME): planning takes "
                        "the simulated time its processor time took, and the world goes on "
                        "meanwhile; free: it takes none, so that a seed gives one trace")
    p.add_argument("--debug", action="store_true",
                   help="on a task's unexpected exception, print its traceback too")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``taskmatrix`` command."""
    parser = CommandParser(prog="taskmatrix", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=CommandParser)

    p = sub.add_parser("robots", help="list the bundled robots")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_robots)

    p = sub.add_parser("port", help="draft a robot profile from a URDF (and an SRDF)")
    p.add_argument("urdf", metavar="URDF", help="the robot's URDF file")
    p.add_argument("--srdf", metavar="FILE", help="its SRDF (MoveIt's, as it is); without "
                   "one, or if it disables no collision pairs, one is computed")
    p.add_argument("-o", "--output", required=True, metavar="PROFILE",
                   help="the profile to write (.yaml); a computed SRDF goes next to it")
    p.add_argument("--package-dir", action="append", default=[], metavar="DIR",
                   help="directory that package:// mesh paths are resolved against "
                        "(repeatable)")
    p.add_argument("--name", help="the robot's name (default: the URDF's)")
    p.add_argument("--samples", type=int, default=10000,
                   help="random configurations to find the collision pairs to disable")
    p.add_argument("--seed", type=int, default=0, help="random seed of those samples")
    p.add_argument("--force", action="store_true", help="replace files that exist")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_port)

    p = sub.add_parser("check", help="validate scene, behaviour and robot profile files")
    p.add_argument("files", nargs="+", metavar="FILE",
                   help="a file, or a bundled scene, program, task or robot's name "
                        "(living_room, talos)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("run", help="run a behaviour file on a robot in a scene")
    p.add_argument("file", metavar="FILE", help="a behaviour file (YAML): machine, sequence "
                   "or task; or a bundled program's name (pick_up)")
    p.add_argument("--robot", required=True, help="bundled robot name or profile path")
    p.add_argument("--scene", required=True, help="scene file or example name")
    _run_options(p)
    add_run_options(p)
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("demo", help="run a demo: pick_up, put_down, vacuum, greet, tidy_up, "
                       "reachability")
    p.add_argument("name", help="demo name")
    p.add_argument("--robot", default="talos", help="bundled robot name or profile path")
    p.add_argument("--scene", default="living_room", help="scene file or example name")
    _run_options(p)
    add_run_options(p)
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("plan", help="plan a MoveIt MotionPlanRequest for a robot in a scene")
    p.add_argument("--robot", required=True, help="bundled robot name or profile path")
    p.add_argument("--scene", required=True, help="scene file (ours, or a MoveIt "
                   "PlanningScene in YAML or JSON) or example name")
    p.add_argument("--request", required=True, metavar="FILE",
                   help="a MoveIt MotionPlanRequest (YAML or JSON)")
    p.add_argument("--seed", type=int, default=0, help="random seed (planning, IK)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_plan)

    add_mtm_parser(sub)
    add_viz_parsers(sub)

    p = sub.add_parser("bench", help="run benchmarks, write bench/results/ and bench/REPORT.md")
    p.add_argument("names", nargs="*", metavar="NAME",
                   help="ik, collision, planning, walks, grasping, executor, trials, mtm_demos, "
                        "viewer (default: all but viewer)")
    p.add_argument("--quick", action="store_true",
                   help="a short run (minutes), written to bench/results/quick/, never over "
                        "a full run's results")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--workers", type=int, metavar="N",
                   help="worker processes for the trials and the demo runs (default: one a core)")
    p.add_argument("--ray", metavar="ADDRESS",
                   help="run the trials on the Ray cluster at ADDRESS (pip install "
                        "'taskmatrix[ray]')")
    p.add_argument("--trials", metavar="F,I",
                   help="feasible and infeasible trials per robot and task (default 50,12)")
    p.add_argument("--seed", type=int, metavar="N",
                   help="the first seed of the trials (default 0): each robot and task's "
                        "trials have seeds N, N+1, ...; the report states it")
    p.add_argument("--robot", metavar="NAME[,NAME]",
                   help="only these robots (bench trials and the benchmarks that take "
                        "robots); written to bench/results/filtered/, never over a whole "
                        "run's results")
    p.add_argument("--task", metavar="NAME[,NAME]",
                   help="only these trial tasks (bench trials): reach, grasp, position, "
                        "put_down, pick_up; written to bench/results/filtered/")
    p.add_argument("--note", metavar="TEXT",
                   help="a remark recorded in each result's provenance (e.g. that the "
                        "machine was shared)")
    p.add_argument("--moveit", metavar="DIR",
                   help="bench planning on every MoveIt planning scene under DIR and the "
                        "requests beside each (docs/planning.md)")
    p.set_defaults(func=cmd_bench)
    return parser


class _Notes(logging.StreamHandler):  # type: ignore[type-arg]
    """A handler writing to whatever ``sys.stderr`` is when a note comes (not when it was
    made: ``main`` may run again in the same process with standard error replaced).
    """

    @property  # type: ignore[override]
    def stream(self) -> Any:
        return sys.stderr

    @stream.setter
    def stream(self, value: Any) -> None:
        pass


def _show_notes() -> None:
    """Show the library's notes (the ``taskmatrix`` logger at INFO: a robot's first load
    fitting its meshes) on standard error, a line each, as ``taskmatrix: ...``; once a
    process.
    """
    log = logging.getLogger("taskmatrix")
    if not any(isinstance(h, _Notes) for h in log.handlers):
        handler = _Notes()
        handler.setFormatter(logging.Formatter("taskmatrix: %(message)s"))
        log.addHandler(handler)
        log.setLevel(logging.INFO)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``taskmatrix`` console command."""
    parser = build_parser()
    args = parser.parse_args(argv)
    func: Callable[[argparse.Namespace], int] = args.func
    warnings.simplefilter("ignore", UserWarning)  # Pinocchio's parser warnings, not ours
    _show_notes()
    try:
        return func(args)
    except InputError as exc:  # one line each (a scene's layout may have several problems)
        sys.stderr.writelines(f"taskmatrix {args.command}: {line}\n"
                              for line in str(exc).splitlines() or [""])
        return EXIT_BAD_INPUT
    except TaskMatrixError as exc:
        sys.stderr.write(f"taskmatrix {args.command}: {exc}\n")
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
