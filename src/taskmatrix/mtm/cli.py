"""``taskmatrix mtm``: MTM-1 analysis of a run or of a written sequence; compilation.

- ``taskmatrix mtm --trace DIR [--json|--csv]``: the run recorded in DIR, as MTM-1 elements;
  ``--trace DIR1 DIR2 ...``: several runs side by side.
- ``taskmatrix mtm --sequence TEXT [--json|--csv]``: a sequence written by hand (or a file).
- ``taskmatrix mtm --compile FILE -o machine.yaml [--scene S]``: a sequence with bindings,
  compiled into a behaviour file that ``taskmatrix run`` runs on any robot.

Bad input (an unknown code, a malformed distance, an unbound object, an unknown target) is an
:class:`~taskmatrix.mtm.errors.MtmError`: one line on stderr, exit code 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from taskmatrix.mtm.errors import MtmError

# The analysis of a trace (numpy, the trace reader) and the compiler (scenes) are imported by
# the option that uses them: `taskmatrix` imports this module to build its parser.


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register the ``mtm`` subcommand on the subparsers of ``taskmatrix.cli.build_parser``."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "mtm", help="MTM-1: analyse a run or a sequence, compile a sequence into a machine",
        description=__doc__.splitlines()[0])
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--trace", metavar="DIR", nargs="+",
                      help="a run recorded with `run --record DIR`; several: side by side")
    what.add_argument("--sequence", metavar="TEXT",
                      help="elements written by hand, e.g. 'R20B G1A M30B RL1', or a file")
    what.add_argument("--compile", metavar="FILE",
                      help="a sequence with bindings, one element a line (R20B ball)")
    out = p.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="print one JSON object")
    out.add_argument("--csv", action="store_true", help="print CSV, one row per element")
    p.add_argument("-o", "--output", metavar="FILE", help="with --compile: the machine file")
    p.add_argument("--scene", default="living_room",
                   help="with --compile: the scene whose objects the bindings name "
                        "(file or example name; default living_room)")
    p.add_argument("--name", help="with --compile: the machine's name (default: the file's)")
    p.set_defaults(func=cmd_mtm)
    return p


def cmd_mtm(args: argparse.Namespace) -> int:
    """Run ``taskmatrix mtm``; return the exit code (bad input raises MtmError: exit 2)."""
    if args.compile is not None:
        return _compile(args)
    if args.output is not None:
        raise MtmError("-o is for --compile", field="-o")
    if args.trace is not None and len(args.trace) > 1:
        return _side_by_side(args)
    if args.trace is not None:
        from taskmatrix.mtm.trace import analyse_trace

        analysis = analyse_trace(args.trace[0])
    else:
        from taskmatrix.mtm.sequence import analyse_sequence, read_sequence_argument

        text, file = read_sequence_argument(args.sequence)
        analysis = analyse_sequence(text, file=file)
    if args.json:
        sys.stdout.write(json.dumps(analysis.to_dict()) + "\n")
    elif args.csv:
        sys.stdout.write(analysis.to_csv())
    else:
        sys.stdout.write(analysis.to_text() + "\n")
    return 0


def _side_by_side(args: argparse.Namespace) -> int:
    from taskmatrix.mtm.form import side_by_side
    from taskmatrix.mtm.trace import analyse_trace

    if args.csv:
        raise MtmError("--csv takes one trace", field="--csv")
    analyses = [analyse_trace(d) for d in args.trace]
    names = [str(a.source.get("robot") or d) for a, d in zip(analyses, args.trace, strict=True)]
    if args.json:
        sys.stdout.write(json.dumps({"runs": [a.to_dict() for a in analyses]}) + "\n")
    else:
        sys.stdout.write(side_by_side(analyses, names) + "\n")
    return 0


def _compile(args: argparse.Namespace) -> int:
    from taskmatrix.mtm.compiler import compile_file

    if args.csv:
        raise MtmError("--csv is for an analysis, not --compile", field="--csv")
    path = Path(args.compile)
    result = compile_file(path, scene=args.scene, name=args.name)
    text = result.yaml_text()
    for warning in result.warnings:
        sys.stderr.write(f"taskmatrix mtm: note: {warning}\n")
    if args.output:
        Path(args.output).write_text(text, encoding="utf-8")
    payload: dict[str, Any] = {"machine": result.name, "output": args.output,
                               "warnings": result.warnings,
                               "states": [s.to_dict() for s in result.states],
                               "total_tmu": result.analysis.total_tmu,
                               "total_seconds": result.analysis.total_seconds}
    if args.json:
        if not args.output:
            payload["yaml"] = text
        sys.stdout.write(json.dumps(payload) + "\n")
    elif args.output:
        sys.stdout.write(f"wrote {args.output}: machine {result.name}, "
                         f"{len(result.states)} states from {len(result.analysis.entries)} "
                         f"elements "
                         f"({result.analysis.total_tmu:.1f} TMU = "
                         f"{result.analysis.total_seconds:.2f} s human standard time)\n")
    else:
        sys.stdout.write(text)
    return 0
