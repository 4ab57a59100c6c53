"""ISO 286 IT grades: the module's table against a second typing of ISO 286-1, the formula and
its structure."""

from __future__ import annotations

import math

import pytest

from robotol.core.allocation.iso286 import (
    GRADES,
    SIZE_RANGES,
    grade_label,
    grade_name,
    it_table,
    it_value_um,
    round_down_to_grade,
    size_range,
)

# ISO 286-1 Table 1, standard tolerances IT5…IT12 in µm, one row per size range
# (0–3, 3–6, …, 400–500 mm), typed again here from the standard.
PUBLISHED = (
    (4, 6, 10, 14, 25, 40, 60, 100),
    (5, 8, 12, 18, 30, 48, 75, 120),
    (6, 9, 15, 22, 36, 58, 90, 150),
    (8, 11, 18, 27, 43, 70, 110, 180),
    (9, 13, 21, 33, 52, 84, 130, 210),
    (11, 16, 25, 39, 62, 100, 160, 250),
    (13, 19, 30, 46, 74, 120, 190, 300),
    (15, 22, 35, 54, 87, 140, 220, 350),
    (18, 25, 40, 63, 100, 160, 250, 400),
    (20, 29, 46, 72, 115, 185, 290, 460),
    (23, 32, 52, 81, 130, 210, 320, 520),
    (25, 36, 57, 89, 140, 230, 360, 570),
    (27, 40, 63, 97, 155, 250, 400, 630),
)
MULTIPLIERS = {5: 7, 6: 10, 7: 16, 8: 25, 9: 40, 10: 64, 11: 100, 12: 160}


def formula_um(grade: int, lo: float, hi: float) -> float:
    """ISO 286-1 formula: i = 0.45 D^(1/3) + 0.001 D (D the geometric mean, 1·3 for the first
    range) times the grade's multiplier, rounded to 1 µm up to 100 µm, 5 µm up to 200, 10 above."""
    mean = math.sqrt(max(lo, 1.0) * hi)
    value = MULTIPLIERS[grade] * (0.45 * mean ** (1 / 3) + 0.001 * mean)
    step = 1.0 if value <= 100 else 5.0 if value <= 200 else 10.0
    return step * math.floor(value / step + 0.5)


@pytest.mark.parametrize(("grade", "size", "expected"), [
    (7, 280.0, 52), (6, 40.0, 16), (8, 100.0, 54),   # the three values
    (7, 30.0, 21), (9, 150.0, 100), (10, 200.0, 185), (12, 300.0, 520), (5, 315.0, 23),
    (6, 335.0, 36), (11, 75.0, 190), (6, 2.0, 6), (12, 450.0, 630),  # where the formula is lower
])
def test_published_values(grade, size, expected):
    assert it_value_um(grade, size) == expected


def test_table_is_the_printed_one():
    table = it_table()
    assert list(table) == list(SIZE_RANGES)
    for limits, printed in zip(SIZE_RANGES[:13], PUBLISHED, strict=True):
        machining = {int(g): v for g, v in table[limits].items() if g.isdigit() and 5 <= int(g) <= 12}
        assert machining == dict(zip(range(5, 13), printed, strict=True)), limits


def test_printed_table_is_the_formula_harmonised_upward():
    # The standard's hand-harmonised values are never below the formula and at most 20 % above
    # it (the 0-3 mm row); the rows 18-30, 80-315 mm agree exactly. A typing error in the
    # module's table would break one of these.
    exact = 0
    for (lo, hi), row in list(it_table().items())[:13]:
        for name, value in row.items():
            grade = int(name) if name.isdigit() and name != "01" else 0
            if not 5 <= grade <= 12:
                continue
            computed = formula_um(grade, lo, hi)
            assert computed <= value <= 1.2 * computed, (lo, hi, grade)
            exact += computed == value
            if lo in (18, 80, 120, 180, 250):
                assert computed == value, (lo, hi, grade)
    assert exact == 79  # of 104


def test_size_ranges_are_closed_above():
    assert size_range(30.0) == (18.0, 30.0)
    assert size_range(30.0001) == (30.0, 50.0)
    assert size_range(-80.0) == (50.0, 80.0)
    assert size_range(0.0) is None
    assert size_range(500.5) == (500.0, 630.0)
    assert size_range(3150.0) == (2500.0, 3150.0)
    assert size_range(3150.5) is None
    with pytest.raises(ValueError, match="outside the ISO 286 table"):
        it_value_um(7, 3200.0)
    with pytest.raises(ValueError, match="IT19"):
        it_value_um(19, 100.0)


def test_round_down_to_grade_picks_the_loosest_fitting_grade():
    # 100 mm: IT8 = 54 µm (±0.027), IT9 = 87 µm (±0.0435)
    assert round_down_to_grade(0.03, 100.0) == (8, pytest.approx(0.027))
    assert round_down_to_grade(0.0435, 100.0) == (9, pytest.approx(0.0435))
    assert round_down_to_grade(1.0, 100.0) == (12, pytest.approx(0.175))
    assert round_down_to_grade(0.005, 100.0) is None      # tighter than IT5 (±0.0075)
    assert round_down_to_grade(0.1, 0.0) is None          # no size, no grade
    # 75 mm: the printed IT11 is 190 µm (±0.095; the formula gives 185): a drawing's IT11
    assert round_down_to_grade(0.095, 75.0) == (11, pytest.approx(0.095))
    assert round_down_to_grade(0.094, 75.0) == (10, pytest.approx(0.06))


# ---- The whole table: IT01…IT18, 0…3150 mm (ISO 286-1:2010 Table 1)

#: Multipliers of the standard tolerance factor, IT5…IT18 (IT1…IT4 above 500 mm: 2, 2.7, 3.7, 5).
ALL_MULTIPLIERS = {**MULTIPLIERS, 13: 250, 14: 400, 15: 640, 16: 1000, 17: 1600, 18: 2500}
_ABOVE_500 = {1: 2.0, 2: 2.7, 3: 3.7, 4: 5.0}
#: The standard's rounding of IT5…IT18: (calculated value up to, step ≤ 500 mm, step > 500 mm), µm.
_ROUNDING = ((60, 1, 1), (100, 1, 2), (200, 5, 5), (500, 10, 10), (1000, 20, 20), (2000, 50, 50),
             (5000, 100, 100), (10000, 200, 200), (20000, 500, 500), (50000, 1000, 1000))


def standard_formula_um(name: str, lo: float, hi: float) -> float:
    """ISO 286-1's formula at the geometric mean D of (lo, hi] (1·3 for the first range), µm:
    up to 500 mm i = 0.45 D^(1/3) + 0.001 D, IT01 = 0.3 + 0.008 D, IT0 = 0.5 + 0.012 D,
    IT1 = 0.8 + 0.020 D, IT2…IT4 geometric between IT1 and IT5; above 500 mm I = 0.004 D + 2.1
    times 2, 2.7, 3.7, 5 (IT1…IT4) and the common multipliers. IT5…IT18 rounded as the standard
    rounds; IT01…IT4 unrounded."""
    d = math.sqrt(max(lo, 1.0) * hi)
    if hi <= 500:
        i = 0.45 * d ** (1 / 3) + 0.001 * d
        it1 = 0.8 + 0.020 * d
        direct = {"01": 0.3 + 0.008 * d, "0": 0.5 + 0.012 * d, "1": it1}
        if name in direct:
            return direct[name]
        grade = int(name)
        if grade <= 4:
            return it1 * (7 * i / it1) ** ((grade - 1) / 4)
        value = ALL_MULTIPLIERS[grade] * i
    else:
        unit = 0.004 * d + 2.1
        grade = int(name)
        if grade <= 4:
            return _ABOVE_500[grade] * unit
        value = ALL_MULTIPLIERS[grade] * unit
    step = next(small if hi <= 500 else large for top, small, large in _ROUNDING if value <= top)
    return step * math.floor(value / step + 0.5)


def test_every_printed_value_is_near_the_formula():
    """Every entry within the hand harmonisation of the formula: IT5…IT18 within −3 %…+21 % of
    the rounded formula (exact for most), IT01…IT4 within ±22 % of the unrounded one. A typing
    error (a digit dropped, swapped or shifted) falls outside."""
    exact = total = 0
    for (lo, hi), row in it_table().items():
        for name, value in row.items():
            computed = standard_formula_um(name, lo, hi)
            fine = name in ("01", "0") or int(name) <= 4
            low, high = (0.78, 1.29) if fine else (0.97, 1.21)
            assert low * computed <= value <= high * computed, (lo, hi, name, value, computed)
            if not fine:
                total += 1
                exact += value == computed
    assert total == 21 * 14
    assert exact >= 220, exact           # about three quarters of IT5…IT18 are the formula itself


def test_table_structure():
    """Rows rise with the grade, columns with the size, and from IT7 on every fifth grade is ten
    times the grade (the R5 series the standard builds IT6…IT18 on)."""
    table = it_table()
    for limits, row in table.items():
        values = [row[g] for g in GRADES if g in row]
        assert values == sorted(values), limits
        assert len(set(values)) == len(values), limits
        assert ("01" in row) == (limits[1] <= 500)
        for grade in range(7, 14):
            assert row[str(grade + 5)] == 10 * row[str(grade)], (limits, grade)
    for grade in GRADES:
        column = [row[grade] for row in table.values() if grade in row]
        assert column == sorted(column), grade


@pytest.mark.parametrize(("grade", "size", "expected"), [
    ("7", 25.0, 21), (6, 60.0, 19), ("IT11", 200.0, 290), (12, 600.0, 700),
    (17, 3000.0, 21000), (18, 3000.0, 33000),        # 2500–3150 mm: IT17 = 21 mm, IT18 = 33 mm
    ("01", 2.0, 0.3), ("0", 450.0, 6), (1, 1000.0, 11), (4, 2800.0, 68), (13, 1.0, 140),
    (16, 2200.0, 11000), (14, 100.0, 870),
])
def test_spot_values(grade, size, expected):
    assert it_value_um(grade, size) == expected


def test_fine_grades_stop_at_500_mm():
    assert it_value_um("01", 500.0) == 4
    assert it_value_um("IT0", 500.0) == 6
    for grade in ("01", "0", "IT01", 0):
        with pytest.raises(ValueError, match=r"only for nominal sizes up to 500 mm"):
            it_value_um(grade, 500.5)
    assert it_value_um(1, 500.5) == 9


def test_grade_names():
    assert grade_name(7) == grade_name("IT7") == grade_name("7") == "7"
    assert grade_name("it01") == "01"
    assert grade_name(0) == "0"
    assert grade_label("01") == "IT01"
    for bad in (19, -1, "IT001", "x", True):
        with pytest.raises(ValueError, match="does not exist|is not a grade"):
            grade_name(bad)


def test_rounding_to_every_grade_and_large_sizes():
    # default: the machining grades IT5…IT12, as the allocation rounds
    assert round_down_to_grade(1.0, 100.0)[0] == 12
    # all grades: 100 mm, IT15 = 1400 µm (±0.7) <= ±1.0 < IT16's ±1.1
    assert round_down_to_grade(1.0, 100.0, GRADES) == ("15", pytest.approx(0.7))
    assert round_down_to_grade(0.0004, 10.0, GRADES) == ("0", pytest.approx(0.0003))
    assert round_down_to_grade(0.0001, 10.0, GRADES) is None     # finer than IT01 (±0.0002)
    # 1000 mm: IT01/IT0 are skipped, IT1 = 11 µm is the finest
    assert round_down_to_grade(0.006, 1000.0, GRADES) == ("1", pytest.approx(0.0055))
    assert round_down_to_grade(0.004, 1000.0, GRADES) is None
    # 1600–2000 mm: IT11 = 920 µm (±0.46) <= ±0.5 < IT12's ±0.75
    assert round_down_to_grade(0.5, 2000.0) == (11, pytest.approx(0.46))
    assert round_down_to_grade(0.5, 3200.0) is None              # outside the table
