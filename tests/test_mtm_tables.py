"""MTM-1 tables and element codes: every table, its boundaries, past the table, the weight
allowance, confidence, and worked examples read off the card by hand.
"""

import re
from pathlib import Path

import pytest

from taskmatrix.mtm import MtmError, load_tables, parse_code
from taskmatrix.mtm.tables import POUND, SECTIONS, SOURCES, table_text

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT.parent / "shared" / "reference" / "mtm1.yaml"


def tmu(code: str) -> float:
    return parse_code(code).tmu


# -- the shipped file ------------------------------------------------------------------------
def test_shipped_tables_are_the_reference_file():
    if not REFERENCE.exists():  # an optional part beside the checkout (CI has it)
        pytest.skip(f"the shared reference {REFERENCE} is not next to this checkout")
    assert table_text() == REFERENCE.read_text()


def test_section_provenance_matches_the_files_comments():
    text = table_text()
    for section, prov in SECTIONS.items():
        if section == "weight_allowance":
            line = next(s for s in text.splitlines() if s.strip().startswith("weight_allowance:"))
        else:
            line = next(s for s in text.splitlines() if s.startswith(f"{section}:"))
        comment = line.split("#", 1)[1] if "#" in line else ""
        if section in ("grasp", "release", "eye", "body"):
            continue  # entries carry their own confidence; sources in the comment
        assert f"confidence {prov.confidence}" in comment or (
            prov.confidence == "1" and "the rest 1" in comment), (section, comment)
        for source in prov.sources:
            assert source in comment, (section, source, comment)
    for key, description in SOURCES.items():
        assert f"{key} = {description}" in " ".join(
            s.lstrip("# ").strip() for s in text.splitlines()[:12]).replace("  ", " ")


def test_tmu_is_0_036_seconds():
    assert load_tables().tmu_seconds == 0.036


# -- reach ---------------------------------------------------------------------------------
@pytest.mark.parametrize("code, expected", [
    ("R0.75A", 2.0), ("R1A", 2.5), ("R1C", 3.6), ("R2B", 4.0), ("R10A", 8.7), ("R10B", 11.5),
    ("R10C", 12.9), ("R10D", 12.9), ("R10E", 10.5), ("R12B", 12.9), ("R20B", 18.6),
    ("R30A", 17.5), ("R30B", 25.8), ("R30C", 26.7), ("R30E", 22.9),
    ("mR10A", 7.3), ("R10Am", 7.3), ("mR30B", 23.2), ("R4Bm", 4.3),
])
def test_reach_rows(code, expected):
    assert tmu(code) == expected


@pytest.mark.parametrize("code, row_code", [
    ("R0.5A", "R0.75A"),   # 3/4 inch or less: the 0.75 row
    ("R0.1B", "R0.75B"),
    ("R3/4A", "R0.75A"),
    ("R0.8B", "R1B"),      # between rows: the next row up
    ("R11B", "R12B"),
    ("R10.1A", "R12A"),
    ("R29B", "R30B"),
    ("R13C", "R14C"),
])
def test_reach_between_rows_takes_the_next_row_up(code, row_code):
    assert tmu(code) == tmu(row_code)
    assert "next row up" in parse_code(code).rule or code == "R3/4A"


@pytest.mark.parametrize("code, expected", [
    ("R31A", 17.9), ("R40A", 21.5), ("R35B", 29.3), ("R40C", 33.7), ("R32E", 24.1),
    ("R30.5B", 26.2),   # 25.8 + 0.5 x 0.7 = 26.15, printed to 0.1
])
def test_reach_past_the_table_adds_per_inch(code, expected):
    assert tmu(code) == expected


@pytest.mark.parametrize("code", ["mR31A", "R40Bm"])
def test_reach_in_motion_past_the_table_is_an_error(code):
    with pytest.raises(MtmError, match="no value past 30"):
        parse_code(code)


def test_reach_confidence_is_c_for_4_to_30_inches_only():
    assert parse_code("R4B").confidence == "C"
    assert parse_code("R30B").confidence == "C"
    assert parse_code("R3.5B").confidence == "C"  # read on the 4-inch row
    assert parse_code("R3B").confidence == "1"
    assert parse_code("R3B").sources == ("S1",)
    assert parse_code("R31B").confidence == "1"


# -- move and the weight allowance ------------------------------------------------------------
@pytest.mark.parametrize("code, expected", [
    ("M0.75A", 2.0), ("M1C", 3.4), ("M10B", 12.2), ("M12C", 15.2), ("M16A", 16.0),
    ("M30A", 27.1), ("M30B", 24.3), ("M30C", 30.7), ("M30Bm", 22.7), ("mM8B", 7.2),
    ("M11B", 13.4),       # next row up: 12
    ("M0.3C", 2.0),
    ("M31B", 24.9), ("M40A", 35.1), ("M34C", 34.1),   # past the table: + per inch
])
def test_move_values(code, expected):
    assert tmu(code) == expected


def test_move_in_motion_has_no_value_past_30_inches():
    with pytest.raises(MtmError, match="no value past 30"):
        parse_code("M31Bm")


@pytest.mark.parametrize("weight, factor, static", [
    ("0kg", 1.0, 0.0), ("2.5lb", 1.0, 0.0),            # up to 2.5 lb: no allowance
    ("2.6lb", 1.06, 2.2), ("7.5lb", 1.06, 2.2),        # the row boundary belongs to the row
    ("7.6lb", 1.11, 3.9), ("12.5lb", 1.11, 3.9),
    ("20lb", 1.22, 7.4), ("47.5lb", 1.50, 16.0),
    ("5kg", 1.11, 3.9),                                # 11.02 lb
    ("1kg", 1.0, 0.0),                                 # 2.20 lb
    ("1.2kg", 1.06, 2.2),                              # 2.65 lb
])
def test_weight_allowance_rows(weight, factor, static):
    element = parse_code(f"M20B/{weight}")
    assert element.tmu == round(18.2 * factor + static, 1)


def test_weight_allowance_worked_examples():
    # M20B with 5 kg in the hand: 18.2 x 1.11 + 3.9 = 24.102 -> 24.1
    assert tmu("M20B/5kg") == 24.1
    # M30C with 30 lb: 30.7 x 1.33 + 10.8 = 51.631 -> 51.6
    assert tmu("M30C/30lb") == 51.6
    # the allowance lowers the confidence to the allowance table's (one source)
    assert parse_code("M20B/5kg").confidence == "1"
    assert parse_code("M20B/1kg").confidence == "C"


def test_weight_past_the_table_is_an_error():
    with pytest.raises(MtmError, match="past the weight allowance table"):
        parse_code("M20B/48lb")
    with pytest.raises(MtmError, match="past the weight allowance table"):
        parse_code(f"M20B/{47.6 * POUND:.3f}kg")


def test_weight_per_hand_in_the_tables():
    tables = load_tables()
    # 10 kg carried in two hands is 5 kg per hand
    assert tables.move(20, "B", 10 / POUND / 2).tmu == tmu("M20B/5kg")


# -- turn ----------------------------------------------------------------------------------
@pytest.mark.parametrize("code, expected", [
    ("T30S", 2.8), ("T90S", 5.4), ("T180S", 9.4), ("T45M", 5.5), ("T180L", 28.2),
    ("T15S", 2.8),      # 30 degrees or less: the 30-degree row
    ("T100M", 9.6),     # next row up: 105
])
def test_turn(code, expected):
    assert tmu(code) == expected


def test_turn_past_180_degrees_is_an_error():
    with pytest.raises(MtmError, match="past the table"):
        parse_code("T200S")


# -- single-valued tables ---------------------------------------------------------------------
@pytest.mark.parametrize("code, expected, confidence", [
    ("G1A", 2.0, "C"), ("G1B", 3.5, "C"), ("G1C1", 7.3, "C"), ("G1C2", 8.7, "C"),
    ("G1C3", 10.8, "1"), ("G2", 5.6, "1"), ("G3", 5.6, "1"), ("G4A", 7.3, "1"),
    ("G4B", 9.1, "1"), ("G4C", 12.9, "1"), ("G5", 0.0, "C"),
    ("RL1", 2.0, "C"), ("RL2", 0.0, "1"),
    ("APA", 10.6, "C"), ("APB", 16.2, "C"),
    ("EF", 7.3, "C"),
    ("P1SE", 5.6, "C"), ("P1SSE", 9.1, "C"), ("P2SE", 16.2, "C"), ("P1SD", 11.2, "1"),
    ("P1NSE", 10.4, "1"), ("P2NSD", 26.6, "1"), ("P3SE", 43.0, "1"), ("P3NSD", 53.4, "1"),
    ("FM", 8.5, "C"), ("FMP", 19.1, "C"), ("LM", 7.1, "C"), ("TBC1", 18.6, "C"),
    ("TBC2", 37.2, "C"), ("B", 29.0, "C"), ("S", 29.0, "1"), ("KOK", 29.0, "1"),
    ("AB", 31.9, "C"), ("AS", 31.9, "1"), ("AKOK", 31.9, "1"), ("KBK", 69.4, "1"),
    ("AKBK", 76.7, "1"), ("SIT", 34.7, "1"), ("STD", 43.4, "1"),
])
def test_single_values(code, expected, confidence):
    element = parse_code(code)
    assert (element.tmu, element.confidence) == (expected, confidence)


def test_position_difficult_is_easy_plus_5_6_throughout():
    for fit in "123":
        for symmetry in ("S", "SS", "NS"):
            assert tmu(f"P{fit}{symmetry}D") == pytest.approx(tmu(f"P{fit}{symmetry}E") + 5.6)


@pytest.mark.parametrize("code, expected", [
    ("D1E", 4.0), ("D1D", 5.7), ("D2E", 7.5), ("D2D", 11.8), ("D3E", 22.9), ("D3D", 34.7)])
def test_disengage_values_are_unverified_and_marked(code, expected):
    element = parse_code(code)
    assert element.tmu == expected and element.confidence == "U"
    assert element.tmu_text.endswith(" U")
    assert element.to_dict()["unverified"] is True


@pytest.mark.parametrize("code, expected", [
    ("ET20/40", 7.6),      # 15.2 x 20 / 40
    ("ET10/100", 1.5),
    ("ET40/10", 20.0),     # at most 20
    ("ET0/50", 0.0),
])
def test_eye_travel_formula(code, expected):
    assert tmu(code) == expected


@pytest.mark.parametrize("code, expected", [
    ("W1P", 15.0), ("W4P", 60.0), ("W3PO", 51.0), ("W10FT", 53.0),
    ("LM15", 7.1), ("LM10", 7.1), ("LM20", 9.6),          # + 0.5 per cm past 15 cm
    ("SS30C1", 17.0), ("SS40C1", 19.0), ("SS30C2", 34.1), ("SS35C2", 36.1),
])
def test_body_motions_with_counts_and_distances(code, expected):
    assert tmu(code) == expected


def test_pace_length_from_the_walk_values():
    # 15.0 TMU a pace / 5.3 TMU a foot = 2.83 feet = 0.863 m
    assert load_tables().pace_length_m == pytest.approx(0.8626, abs=1e-3)


# -- bad codes -------------------------------------------------------------------------------
@pytest.mark.parametrize("code, message", [
    ("X1", "unknown element code 'X1'"),
    ("G1X", "unknown element code 'G1X'"),
    ("R2.5.0B", "malformed distance '2.5.0'"),
    ("R2x0B", "malformed distance '2x0'"),
    ("RB", "malformed distance nothing"),
    ("R0B", "must be positive"),
    ("R20", "reach case must be A, B, C, D or E"),
    ("R20Z", "reach case"),
    ("mR20C", "only reaches A and B"),
    ("mR20Am", "both ends"),
    ("M20D", "move case must be A, B or C"),
    ("M20Am", "only move B"),
    ("M20B/3", "malformed weight"),
    ("ET", "eye travel needs T/D"),
    ("SS20C1", "under 30 cm"),
    ("W0P", "positive"),
])
def test_bad_codes_name_the_code(code, message):
    with pytest.raises(MtmError, match=re.escape(message)) as info:
        parse_code(code)
    assert f"'{code}'" in str(info.value)
