"""The ``taskmatrix`` command line.

Exit codes: 0 done, 1 the behaviour failed, 2 bad input (a file, an argument, a robot or a
scene that cannot be used), with a one-line reason on stderr. ``--json`` prints one JSON
object on stdout and nothing else there.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from taskmatrix.errors import InputError, TaskMatrixError

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2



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


def _check_one(path: Path) -> tuple[str, str]:
    """Validate one file by its kind; return (kind, summary). Raises InputError."""
    from taskmatrix.errors import SceneError
    from taskmatrix.yamlio import load_yaml

    root = load_yaml(path, error=SceneError)
    keys = set(root.value) if root.is_mapping() else set()
    if "urdf" in keys:
        from taskmatrix.robot.model import Robot
        from taskmatrix.robot.profile import load_profile

        robot = Robot(load_profile(path))
        return "robot profile", f"{robot.name}: {robot.nq} dof, hands {', '.join(robot.hands)}"
    if keys & {"fixtures", "objects", "agents", "placements"}:
        from taskmatrix.world.scene import load_scene

        scene = load_scene(path)
        return "scene", f"{scene.name}: {len(scene.objects)} objects and fixtures"
    raise SceneError("not a file taskmatrix knows: expected a scene (with 'fixtures' or "
                     "'objects') or a robot profile (with 'urdf')", file=path)


def cmd_check(args: argparse.Namespace) -> int:
    """Validate scene files and robot profiles; every error names file, line and field."""
    results = []
    failed = False
    for f in args.files:
        try:
            kind, summary = _check_one(Path(f))
            results.append({"file": f, "ok": True, "kind": kind, "summary": summary})
        except InputError as exc:
            failed = True
            results.append({"file": f, "ok": False, "error": str(exc)})
            if not args.json:
                sys.stderr.write(f"taskmatrix check: {exc}\n")
    text = "\n".join(f"ok  {r['file']} ({r['kind']}: {r['summary']})"
                     for r in results if r["ok"])
    _emit(args, {"ok": not failed, "files": results}, text or "no file was valid")
    return EXIT_BAD_INPUT if failed else EXIT_OK


def cmd_bench(args: argparse.Namespace) -> int:
    """Run benchmarks under bench/ and write bench/results/NAME.json."""
    import importlib

    root = Path(__file__).resolve().parents[2]
    if str(root) not in sys.path:
        sys.path.insert(0, str(root))
    from bench.common import format_table, write_result

    names = args.names or ["ik", "collision"]
    out: dict[str, Any] = {}
    for name in names:
        try:
            module = importlib.import_module(f"bench.{name}")
        except ModuleNotFoundError as exc:
            raise UsageError(f"unknown benchmark '{name}'", field="bench") from exc
        result = module.run(quick=args.quick)
        path = write_result(name, result)
        out[name] = result
        if not args.json:
            sys.stdout.write(f"{name} (written to {path}):\n{format_table(result)}\n")
    if args.json:
        payload = out[names[0]] if len(names) == 1 else out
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


def cmd_run(args: argparse.Namespace) -> int:
    """Run a task program file on a robot in a scene."""
    import time

    from taskmatrix.runtime.api import World, run
    from taskmatrix.runtime.program_file import load_program

    program_file = load_program(args.file)  # bad input is reported before any loading
    if args.dt <= 0:
        raise UsageError(f"--dt must be positive, got {args.dt}", field="--dt")
    world = World.load(args.robot, args.scene, seed=args.seed)
    t0 = time.perf_counter()
    status, reason, tasks, messages = "complete", "", [], []
    failed_at = None
    for program in program_file.programs:
        if not args.json:
            sys.stderr.write(f"[{world.state.time:7.2f} s] {program.name} ...\n")
        result = run(program, world, dt=args.dt, max_time=world.state.time + args.max_time)
        messages += [m.to_dict() for m in result.messages]
        for t in result.trace.timings.values():
            tasks.append({"name": t.name, "task": t.task, "start": round(t.start, 4),
                          "end": None if t.end is None else round(t.end, 4),
                          "duration": round(t.duration, 4), "status": t.status,
                          **({"reason": t.reason} if t.reason else {})})
        if not result.ok:
            status, reason, failed_at = result.status, result.reason, program.name
            break
    payload = {
        "status": status,
        "robot": world.skills.body.name,
        "program": str(args.file),
        "simulated_s": round(world.state.time, 4),
        "wall_s": round(time.perf_counter() - t0, 4),
        "tasks": tasks,
        "messages": messages,
        "world": world_summary(world.state),
    }
    if failed_at is not None:
        payload["failed"] = {"state": failed_at, "reason": reason}
    text = "\n".join(f"{t['name']:14s} {t['status']:14s} {t['duration']:7.2f} s"
                     + (f"  {t['reason']}" if t.get("reason") else "") for t in tasks)
    _emit(args, payload, text + f"\n{status} after {payload['simulated_s']} s simulated")
    if failed_at is not None:
        sys.stderr.write(f"taskmatrix run: {failed_at} failed: {reason}\n")
        return EXIT_FAILED
    return EXIT_OK


def cmd_demo(args: argparse.Namespace) -> int:
    """Run a named demo on a robot."""
    from taskmatrix.demos import run_demo

    payload, text = run_demo(args.name, robot=args.robot, scene=args.scene)
    _emit(args, payload, text)
    return EXIT_OK if payload.get("ok", True) else EXIT_FAILED


# -------------------------------------------------------------------------------------------
class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> Any:  # one line, exit 2
        self.exit(EXIT_BAD_INPUT, f"taskmatrix: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``taskmatrix`` command."""
    parser = _Parser(prog="taskmatrix", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("robots", help="list the bundled robots")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_robots)

    p = sub.add_parser("check", help="validate scene files and robot profiles")
    p.add_argument("files", nargs="+", metavar="FILE")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("run", help="run a task program file on a robot in a scene")
    p.add_argument("file", metavar="FILE", help="a task program file (YAML)")
    p.add_argument("--robot", required=True, help="bundled robot name or profile path")
    p.add_argument("--scene", required=True, help="scene file or example name")
    p.add_argument("--seed", type=int, default=0, help="random seed (planning)")
    p.add_argument("--dt", type=float, default=0.01, help="seconds per tick")
    p.add_argument("--max-time", type=float, default=120.0,
                   help="simulated seconds each program may run")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("demo", help="run a demo: reachability")
    p.add_argument("name", help="demo name (reachability)")
    p.add_argument("--robot", default="talos", help="bundled robot name or profile path")
    p.add_argument("--scene", default="living_room", help="scene file or example name")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("bench", help="run benchmarks (ik, collision)")
    p.add_argument("names", nargs="*", metavar="NAME")
    p.add_argument("--quick", action="store_true", help="a short run")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_bench)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``taskmatrix`` console command."""
    parser = build_parser()
    args = parser.parse_args(argv)
    func: Callable[[argparse.Namespace], int] = args.func
    warnings.simplefilter("ignore", UserWarning)  # Pinocchio's parser warnings, not ours
    try:
        return func(args)
    except InputError as exc:
        sys.stderr.write(f"taskmatrix {args.command}: {exc}\n")
        return EXIT_BAD_INPUT
    except TaskMatrixError as exc:
        sys.stderr.write(f"taskmatrix {args.command}: {exc}\n")
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
