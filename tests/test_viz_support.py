"""Fixtures shared by the viz and browser tests: one recorded run per session."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GRASP_BALL = ROOT / "examples" / "tasks" / "grasp_ball.yaml"


def record_run(program: Path | str, directory: Path, *, robot: str = "talos",
               scene: str = "living_room", demo: bool = False) -> Path:
    """Run a behaviour (or a demo by name) with ``--record`` into ``directory``."""
    from taskmatrix.cli import main

    args = (["demo", str(program)] if demo else ["run", str(program)])
    args += ["--robot", robot, "--scene", scene, "--record", str(directory), "--json"]
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(args)
    assert code in (0, 1), f"{args}: exit {code}"
    assert json.loads(out.getvalue())["record"] == str(directory)
    return directory


@pytest.fixture(scope="session", name="grasp_trace")
def grasp_trace_fixture(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A trace of examples/tasks/grasp_ball.yaml on TALOS in the living room."""
    return record_run(GRASP_BALL, tmp_path_factory.mktemp("viz") / "grasp_ball")


@pytest.fixture(scope="session", name="grasp_playback")
def grasp_playback_fixture(grasp_trace: Path):  # noqa: ANN201 - a Playback
    from taskmatrix.viz.playback import load_playback

    return load_playback(grasp_trace)


def viz_main(argv: list[str]) -> int:
    """``taskmatrix ARGV`` through the real entry point (which registers ``view`` and
    ``report``), argparse's exits returned as exit codes."""
    from taskmatrix.cli import main

    try:
        return main(argv)
    except SystemExit as exc:  # argparse's errors: one line, exit 2
        return int(exc.code or 0)


__all__ = ["GRASP_BALL", "ROOT", "grasp_playback_fixture", "grasp_trace_fixture", "record_run",
           "viz_main"]
