"""The ``view`` and ``report`` commands, and the hooks ``taskmatrix run`` calls.

- ``taskmatrix view TRACE_DIR [--port P] [--host H]``: serve the live viewer until Ctrl-C
  (or SIGTERM); prints its address on stdout, never opens a browser.
- ``taskmatrix report TRACE_DIR [--out DIR] [--keyframes N] [--json]``: write every picture.
- :func:`add_run_options` adds ``--view`` and ``--port`` to ``run`` and ``demo``;
  :func:`view_after_run` serves the run just recorded; :func:`write_replay` writes
  ``DIR/replay.html`` beside a trace.

Bad input (a missing or corrupt trace directory, a port out of range) raises an
:class:`~taskmatrix.errors.InputError` that the command line prints on one line, exit 2.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
from pathlib import Path
from typing import Any

from taskmatrix.cliutil import EXIT_BAD_INPUT, EXIT_OK, CommandParser
from taskmatrix.errors import InputError, TaskMatrixError

# The viewer (viser), the report (matplotlib), the replay and the trace reader are imported by
# the command that uses them: `taskmatrix` imports this module to build its parser.


class ViewOptionError(InputError):
    """A ``view`` option that cannot be used."""


def _port(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a port is a number, got {text!r}") from None
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"a port is 0 to 65535 (0: any free one), got {port}")
    return port


def _view_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--port", type=_port, default=0,
                   help="port of the viewer (default: a free one)")
    p.add_argument("--host", default="127.0.0.1",
                   help="address to serve on (default 127.0.0.1: this machine only)")


def add_run_options(p: argparse.ArgumentParser) -> None:
    """``--view`` and ``--port`` for ``run`` and ``demo``."""
    p.add_argument("--view", action="store_true",
                   help="after the run, show it in the web viewer until Ctrl-C")
    p.add_argument("--port", type=_port, default=0,
                   help="port of the viewer with --view (default: a free one)")


def add_parsers(subparsers: Any) -> None:
    """Register the ``view`` and ``report`` subcommands."""
    p = subparsers.add_parser("view", help="show a recorded run in a web 3D viewer")
    p.add_argument("trace", metavar="TRACE_DIR", help="a directory written by --record")
    _view_options(p)
    p.set_defaults(func=cmd_view)

    p = subparsers.add_parser("report", help="write pictures of a recorded run: timeline, "
                              "joint plots, machine diagram, key frames")
    p.add_argument("trace", metavar="TRACE_DIR", help="a directory written by --record")
    p.add_argument("--out", metavar="DIR", help="where to write (default TRACE_DIR/report)")
    p.add_argument("--keyframes", type=int, default=6, metavar="N",
                   help="key frames in the strip (0: none)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_report)


def serve_until_stopped(record_dir: str | Path, *, host: str = "127.0.0.1", port: int = 0,
                        command: str = "view", url_on_stdout: bool = True) -> int:
    """Serve the viewer on ``record_dir`` until Ctrl-C or SIGTERM; returns exit code 0.

    The address goes to stdout (one line), or only to stderr when ``url_on_stdout`` is
    false (``--json`` keeps stdout for its one object).
    """
    from taskmatrix.viz.viewer import serve

    viewer = serve(record_dir, host=host, port=port)
    previous = signal.getsignal(signal.SIGTERM)
    signal.signal(signal.SIGTERM, lambda *_: viewer._stop.set())
    try:
        if url_on_stdout:
            sys.stdout.write(viewer.url + "\n")
            sys.stdout.flush()
        sys.stderr.write(f"taskmatrix {command}: viewer of {record_dir} at {viewer.url} "
                         "(Ctrl-C to stop)\n")
        viewer.wait()
    finally:
        viewer.stop()
        signal.signal(signal.SIGTERM, previous)
    return EXIT_OK


def cmd_view(args: argparse.Namespace) -> int:
    """``taskmatrix view TRACE_DIR``."""
    from taskmatrix.runtime.record import load_record

    load_record(args.trace)  # a bad directory is reported before anything loads
    return serve_until_stopped(args.trace, host=args.host, port=args.port)


def cmd_report(args: argparse.Namespace) -> int:
    """``taskmatrix report TRACE_DIR``."""
    from taskmatrix.viz.report import write_report

    if args.keyframes < 0:
        raise ViewOptionError(f"--keyframes must be 0 or more, got {args.keyframes}",
                              field="--keyframes")
    report = write_report(args.trace, args.out, keyframes=args.keyframes)
    for note in report.notes:
        sys.stderr.write(f"taskmatrix report: note: {note}\n")
    if args.json:
        sys.stdout.write(json.dumps({"directory": str(report.directory),
                                     "files": [str(f) for f in report.files],
                                     "notes": report.notes}) + "\n")
    else:
        sys.stdout.write("\n".join(str(f) for f in report.files) + "\n")
    return EXIT_OK


def view_after_run(record_dir: str | Path, args: argparse.Namespace) -> int:
    """Serve the viewer on the run just recorded in ``record_dir`` (``run --view``) until
    Ctrl-C; with ``--json`` the address is written on stderr only.
    """
    return serve_until_stopped(record_dir, port=getattr(args, "port", 0) or 0,
                               command=getattr(args, "command", "run"),
                               url_on_stdout=not getattr(args, "json", False))


def write_replay(record_dir: str | Path) -> Path:
    """Write ``record_dir/replay.html``, the self-contained replay; returns its path."""
    from taskmatrix.viz.replay import write_replay as write

    return write(record_dir)


def main(argv: list[str] | None = None) -> int:
    """``python -m taskmatrix.viz.cli view|report ...``: the two commands on their own, with
    the command line's error handling (a one-line reason on stderr, exit 2 for bad input).
    """
    parser = CommandParser(prog="taskmatrix")
    add_parsers(parser.add_subparsers(dest="command", required=True,
                                      parser_class=CommandParser))
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except TaskMatrixError as exc:
        sys.stderr.write(f"taskmatrix {args.command}: {exc}\n")
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
