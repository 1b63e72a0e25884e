"""Under CI (the environment variable ``CI`` set), a skipped test fails the run.

A skip is allowed only for an optional part of the machine that is missing (Chromium or
Graphviz outside CI, the shared MTM reference file beside the checkout); CI installs all of
them, so a skip there means a test did not run that should have. The run then exits with
pytest's "tests failed" status and the summary lists each skipped test with its reason. An
expected failure (``xfail``, strict everywhere here) is not a skip.

Loaded by ``conftest.py``; with pytest-xdist only the controller, which sees every worker's
reports, counts and judges.
"""

from __future__ import annotations

import os

import pytest


def under_ci() -> bool:
    """Whether this run is CI's: ``CI`` set to anything but empty."""
    return bool(os.environ.get("CI"))


def _reason(report: pytest.CollectReport | pytest.TestReport) -> str:
    longrepr = report.longrepr
    if isinstance(longrepr, tuple | list) and len(longrepr) == 3:  # (path, line, reason)
        return str(longrepr[2]).removeprefix("Skipped: ")
    return str(longrepr)


class SkipsInCi:
    """Counts the skips of a run and, under CI, fails the run when there is one."""

    def __init__(self) -> None:
        self.skipped: list[tuple[str, str]] = []

    def _note(self, report: pytest.CollectReport | pytest.TestReport) -> None:
        if report.skipped and not hasattr(report, "wasxfail"):
            self.skipped.append((report.nodeid, _reason(report)))

    def pytest_runtest_logreport(self, report: pytest.TestReport) -> None:
        self._note(report)

    def pytest_collectreport(self, report: pytest.CollectReport) -> None:
        self._note(report)

    @pytest.hookimpl(trylast=True)
    def pytest_sessionfinish(self, session: pytest.Session) -> None:
        if self.skipped and under_ci() and session.exitstatus in (pytest.ExitCode.OK,
                                                                   pytest.ExitCode.NO_TESTS_COLLECTED):
            session.exitstatus = pytest.ExitCode.TESTS_FAILED

    def pytest_terminal_summary(self, terminalreporter: pytest.TerminalReporter) -> None:
        if not (self.skipped and under_ci()):
            return
        terminalreporter.section("skipped under CI: the run fails", sep="=", red=True,
                                 bold=True)
        for nodeid, reason in self.skipped:
            terminalreporter.line(f"SKIPPED {nodeid}: {reason}")
        terminalreporter.line(f"{len(self.skipped)} skipped test(s): under CI (CI set) every "
                              "test runs; install what the reason names")


def pytest_configure(config: pytest.Config) -> None:
    """Register the counter, on the controller only (an xdist worker has ``workerinput``)."""
    if not hasattr(config, "workerinput"):
        config.pluginmanager.register(SkipsInCi(), "skips-in-ci")
