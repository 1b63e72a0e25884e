"""The parser both command lines share: a usage error is one line on stderr, exit code 2."""

import subprocess
import sys

import pytest

from taskmatrix.cliutil import EXIT_BAD_INPUT, CommandParser


@pytest.mark.parametrize("module, args, message", [
    ("taskmatrix.cli", ["run"], "the following arguments are required: FILE, --robot"),
    ("taskmatrix.cli", ["fly"], "invalid choice: 'fly'"),
    ("taskmatrix.viz.cli", ["report"], "the following arguments are required: TRACE_DIR"),
    ("taskmatrix.viz.cli", ["view", "x", "--port", "70000"], "a port is 0 to 65535"),
])
def test_a_usage_error_is_one_line_and_exit_2(module, args, message):
    out = subprocess.run([sys.executable, "-m", module, *args], capture_output=True,
                         text=True, check=False)
    assert out.returncode == EXIT_BAD_INPUT, out.stderr
    assert out.stderr.startswith("taskmatrix: ") and out.stderr.count("\n") == 1, out.stderr
    assert message in out.stderr
    assert out.stdout == ""


def test_subcommands_made_with_the_parser_class_do_the_same(capsys):
    parser = CommandParser(prog="taskmatrix")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=CommandParser)
    sub.add_parser("go").add_argument("--speed", type=float)
    with pytest.raises(SystemExit) as exc:
        parser.parse_args(["go", "--speed", "fast"])
    assert exc.value.code == EXIT_BAD_INPUT
    assert capsys.readouterr().err == (
        "taskmatrix: argument --speed: invalid float value: 'fast'\n")


def test_the_notes_go_to_standard_error_as_it_is_when_they_come(capsys, monkeypatch):
    """The library's notes (the ``taskmatrix`` logger's INFO lines: a robot's first fit)
    are shown on the standard error of the moment, once each, however often ``main`` runs
    in one process and whatever standard error was when it first ran."""
    import io
    import logging

    from taskmatrix.cli import main

    monkeypatch.setattr(sys, "stderr", io.StringIO())  # main's first run: another stderr
    assert main(["check", "kitchen"]) == 0
    monkeypatch.undo()
    assert main(["check", "kitchen"]) == 0
    capsys.readouterr()
    logging.getLogger("taskmatrix").info("a note")
    assert capsys.readouterr().err == "taskmatrix: a note\n"
