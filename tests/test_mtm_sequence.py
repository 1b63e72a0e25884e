"""Sequences written by hand: parsing, the limiting-motion rule, renderings, the command line."""

import csv
import io
import json

import pytest

from taskmatrix.mtm import MtmError, analyse_sequence, parse_sequence
from taskmatrix.mtm.sequence import read_sequence_argument


def run_mtm(argv: list[str]) -> int:
    """``taskmatrix mtm ARGV`` through the real entry point: the exit code, output on the
    captured stdout/stderr.
    """
    from taskmatrix import cli

    try:
        return cli.main(["mtm", *argv])
    except SystemExit as exc:  # argparse's errors: one line, exit 2
        return int(exc.code or 0)


def test_worked_example_get_and_put():
    # R20B 18.6 + G1A 2.0 + M30B 24.3 + RL1 2.0 = 46.9 TMU = 1.688 s
    analysis = analyse_sequence("R20B G1A M30B RL1")
    assert [e.element.code for e in analysis.entries] == ["R20B", "G1A", "M30B", "RL1"]
    assert [e.column for e in analysis.entries] == ["right"] * 4
    assert analysis.total_tmu == 46.9
    assert analysis.total_seconds == pytest.approx(1.688)


def test_worked_example_with_position_and_weight():
    # R16C 17.0 + G1A 2.0 + M14C/3kg (16.9 x 1.06 + 2.2 = 20.1) + P1SE 5.6 + RL1 2.0 = 46.7
    analysis = analyse_sequence("R16C G1A M14C/3kg P1SE RL1")
    assert [e.element.tmu for e in analysis.entries] == [17.0, 2.0, 20.1, 5.6, 2.0]
    assert analysis.total_tmu == 46.7


def test_two_hands_limiting_motion():
    # line 1: R20B (18.6) with R10A (8.7): 18.6 counts; line 2: G1A (2.0) with G1B (3.5)
    analysis = analyse_sequence("R20B G1A | R10A G1B")
    assert len(analysis.lines) == 2
    first, second = analysis.lines
    assert [(e.column, e.element.code, e.counted) for e in first.entries] == [
        ("left", "R20B", True), ("right", "R10A", False)]
    assert [(e.column, e.counted) for e in second.entries] == [("left", False), ("right", True)]
    assert analysis.total_tmu == 18.6 + 3.5


def test_eyes_and_body_get_their_column_and_limit_too():
    analysis = analyse_sequence("EF | R4A")   # eye focus 7.3 with a reach of 6.1
    line = analysis.lines[0]
    assert {e.column: e.counted for e in line.entries} == {"eyes": True, "right": False}
    assert analysis.total_tmu == 7.3
    plain = analyse_sequence("W3P TBC1")
    assert [e.column for e in plain.entries] == ["body", "body"]


def test_left_hand_only_and_lines_and_comments():
    analysis = analyse_sequence("# get the part\nR20B G1A |\n  M30B |   # carry\n; RL1 |")
    assert [e.column for e in analysis.entries] == ["left"] * 4
    assert analysis.total_tmu == 46.9


def test_bindings_are_kept_and_ignored_by_the_analysis():
    lines = parse_sequence("R20B ball\nG1A ball\nM30B ball -> shelf\nRL1")
    steps = [s for line in lines for s in line]
    assert [(s.object, s.target) for s in steps] == [
        ("ball", None), ("ball", None), ("ball", "shelf"), (None, None)]
    assert [s.line for s in steps] == [1, 2, 3, 4]
    assert analyse_sequence("R20B ball\nG1A ball\nM30B ball->shelf\nRL1").total_tmu == 46.9


@pytest.mark.parametrize("text, message", [
    ("R20B G1A XYZ RL1", "element 3"),
    ("R20B G1A M3.x0B RL1", "malformed distance '3.x0'"),
    ("R20B | R20B | R20B", "one '|'"),
    ("", "no element"),
    ("# nothing", "no element"),
    ("M30B ball -> ", "followed by one target"),
    ("M30B ball cup -> shelf", "one object per element"),
    ("R20B ball G1A ball", "alone on its side"),
    ("ball R20B", "expected an element code"),
])
def test_bad_sequences(text, message):
    with pytest.raises(MtmError, match=message):
        analyse_sequence(text)


def test_errors_name_the_line():
    with pytest.raises(MtmError) as info:
        analyse_sequence("R20B\nG1A\nM30Q")
    assert info.value.line == 3
    assert "element 3" in str(info.value) and "M30Q" in str(info.value)


def test_json_has_elements_codes_tmu_and_totals():
    payload = analyse_sequence("R20B G1A M30B RL1 D1E").to_dict()
    assert [(e["code"], e["tmu"]) for e in payload["elements"]] == [
        ("R20B", 18.6), ("G1A", 2.0), ("M30B", 24.3), ("RL1", 2.0), ("D1E", 4.0)]
    assert payload["total_tmu"] == 50.9
    assert payload["total_seconds"] == pytest.approx(50.9 * 0.036, abs=1e-3)
    assert payload["unverified"] == ["D1E"]
    assert payload["elements"][4]["confidence"] == "U"
    assert "limiting motion" in payload["limiting_motion_rule"]
    json.dumps(payload)


def test_text_marks_unverified_values_and_parentheses():
    text = analyse_sequence("D1E | R20B").to_text()
    assert "(4.0 U)" in text
    assert "U: commonly published value" in text
    assert "46.9" in analyse_sequence("R20B G1A M30B RL1").to_text()


def test_csv_one_row_per_element_and_a_total():
    rows = list(csv.DictReader(io.StringIO(analyse_sequence("R20B G1A | R10A D1E").to_csv())))
    assert [r["code"] for r in rows] == ["R20B", "R10A", "G1A", "D1E", ""]
    assert rows[-1]["line"] == "total" and rows[-1]["tmu"] == "22.6"
    assert rows[3]["confidence"] == "U"
    assert [r["counted"] for r in rows[:4]] == ["yes", "no", "no", "yes"]


def test_sequence_argument_may_be_a_file(tmp_path):
    f = tmp_path / "get.mtm"
    f.write_text("R20B G1A\n")
    assert read_sequence_argument(str(f)) == ("R20B G1A\n", str(f))
    assert read_sequence_argument("R20B G1A") == ("R20B G1A", None)


# -- the command line ---------------------------------------------------------------------
def test_cli_sequence_json(capsys):
    assert run_mtm(["--sequence", "R20B G1A M30B RL1", "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["total_tmu"] == 46.9
    assert [e["code"] for e in payload["elements"]] == ["R20B", "G1A", "M30B", "RL1"]


def test_cli_sequence_text_and_csv(capsys):
    assert run_mtm(["--sequence", "R20B G1A M30B RL1"]) == 0
    assert "46.9 TMU" in capsys.readouterr().out
    assert run_mtm(["--sequence", "R20B G1A", "--csv"]) == 0
    assert capsys.readouterr().out.startswith("line,column,code,tmu")


@pytest.mark.parametrize("sequence, message", [
    ("R20B Q7 RL1", "unknown element code 'Q7'"),
    ("R2.0.0B", "malformed distance"),
    ("M40Bm", "no value past 30"),
])
def test_cli_bad_sequence_exits_2_with_one_line(capsys, sequence, message):
    assert run_mtm(["--sequence", sequence]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_cli_needs_one_of_trace_sequence_compile(capsys):
    assert run_mtm([]) == 2
    assert run_mtm(["--sequence", "R20B", "--trace", "x"]) == 2


def test_example_sequences_parse_and_analyse():
    from pathlib import Path

    examples = sorted((Path(__file__).resolve().parents[1] / "examples" / "mtm").glob("*.mtm"))
    assert examples
    for path in examples:
        text, file = read_sequence_argument(str(path))
        assert analyse_sequence(text, file=file).total_tmu > 0
    text, file = read_sequence_argument(str(examples[-1]))
    two = analyse_sequence(text, file=file)
    # R14B 14.4 + G1A 2.0 + M10C 13.5 (limits M10B 12.2) + P1SE 5.6 + RL1 2.0
    assert two.total_tmu == 37.5
