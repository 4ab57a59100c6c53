"""ISO 286 IT grades computed from the standard formula, against the printed table."""

from __future__ import annotations

import pytest

from core.iso286 import (
    GRADES,
    SIZE_RANGES,
    it_table,
    it_value_um,
    round_down_to_grade,
    size_range,
    tolerance_factor,
)

# ISO 286-1 Table 1, standard tolerances IT5…IT12 in µm, one row per size range
# (0–3, 3–6, …, 400–500 mm): the printed values, an oracle independent of the formula.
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


@pytest.mark.parametrize(("grade", "size", "expected"), [
    (7, 280.0, 52), (6, 40.0, 16), (8, 100.0, 54),   # the three values
    (7, 30.0, 21), (9, 150.0, 100), (10, 200.0, 185), (12, 300.0, 520), (5, 315.0, 23),
])
def test_published_values(grade, size, expected):
    assert it_value_um(grade, size) == expected


def test_formula_table_is_within_the_printed_table_and_never_looser():
    # farthest off: the 0-3 mm row (IT6 5 µm against a printed 6 µm)
    table = it_table()
    exact = 0
    for (lo, hi), printed in zip(SIZE_RANGES, PUBLISHED, strict=True):
        for grade, value in zip(GRADES, printed, strict=True):
            computed = table[(lo, hi)][grade]
            assert computed <= value, (lo, hi, grade)       # a computed grade is inside the printed one
            assert computed >= 0.8 * value, (lo, hi, grade)
            exact += computed == value
            if lo in (18, 80, 120, 180, 250):
                assert computed == value, (lo, hi, grade)   # these rows agree exactly
    assert exact >= 75  # of 104


def test_tolerance_factor_of_a_range():
    # i = 0.45 D^(1/3) + 0.001 D with D the geometric mean of 250 and 315 mm
    d = (250 * 315) ** 0.5
    assert tolerance_factor(250, 315) == pytest.approx(0.45 * d ** (1 / 3) + 0.001 * d, rel=1e-15)
    assert tolerance_factor(0, 3) == tolerance_factor(1, 3)


def test_size_ranges_are_closed_above():
    assert size_range(30.0) == (18.0, 30.0)
    assert size_range(30.0001) == (30.0, 50.0)
    assert size_range(-80.0) == (50.0, 80.0)
    assert size_range(0.0) is None
    assert size_range(500.5) is None
    with pytest.raises(ValueError, match="outside the ISO 286 table"):
        it_value_um(7, 600.0)
    with pytest.raises(ValueError, match="IT13"):
        it_value_um(13, 100.0)


def test_round_down_to_grade_picks_the_loosest_fitting_grade():
    # 100 mm: IT8 = 54 µm (±0.027), IT9 = 87 µm (±0.0435)
    assert round_down_to_grade(0.03, 100.0) == (8, pytest.approx(0.027))
    assert round_down_to_grade(0.0435, 100.0) == (9, pytest.approx(0.0435))
    assert round_down_to_grade(1.0, 100.0) == (12, pytest.approx(0.175))
    assert round_down_to_grade(0.005, 100.0) is None      # tighter than IT5 (±0.0075)
    assert round_down_to_grade(0.1, 0.0) is None          # no size, no grade
