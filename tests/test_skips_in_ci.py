"""The CI rule on skips (tests/skips_in_ci.py): under CI a skipped test fails the run and is
listed with its reason; elsewhere a skip is a skip. A strict xfail is no skip."""

from __future__ import annotations

import pytest

SUITE = {
    "test_suite": """
import pytest

def test_runs():
    pass

def test_needs_a_part():
    pytest.skip("no frobnicator installed")

@pytest.mark.xfail(strict=True, reason="a known limit")
def test_known_limit():
    assert False
""",
    "test_gone": 'import pytest\npytest.skip("no browser", allow_module_level=True)\n',
}


def run(pytester: pytest.Pytester, monkeypatch: pytest.MonkeyPatch, ci: str,
        **files: str) -> pytest.RunResult:
    monkeypatch.setenv("CI", ci)  # "" is unset, for os.environ.get
    pytester.makepyfile(**files)
    # (no hypothesis: its plugin costs seconds a run, and these suites have no use for it)
    return pytester.runpytest("-p", "skips_in_ci", "-p", "no:cacheprovider", "-p",
                              "no:hypothesispytest")


def test_under_ci_a_skip_fails_the_run_naming_the_test_and_why(pytester, monkeypatch):
    result = run(pytester, monkeypatch, "1", **SUITE)
    result.assert_outcomes(passed=1, skipped=2, xfailed=1)
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    result.stdout.fnmatch_lines(["*skipped under CI*",
                                 "SKIPPED test_gone.py: no browser",
                                 "SKIPPED test_suite.py::test_needs_a_part: "
                                 "no frobnicator installed",
                                 "2 skipped test(s)*"])
    assert "test_known_limit:" not in result.stdout.str(), "a strict xfail is no skip"


def test_outside_ci_a_skip_is_a_skip(pytester, monkeypatch):
    result = run(pytester, monkeypatch, "", **SUITE)
    result.assert_outcomes(passed=1, skipped=2, xfailed=1)
    assert result.ret == pytest.ExitCode.OK
    assert "skipped under CI" not in result.stdout.str()


def test_a_failing_run_keeps_its_status(pytester, monkeypatch):
    result = run(pytester, monkeypatch, "1",
                 test_bad="import pytest\ndef test_bad(): assert False\n"
                          "def test_skip(): pytest.skip('x')\n")
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    result.stdout.fnmatch_lines(["SKIPPED test_bad.py::test_skip: x"])
