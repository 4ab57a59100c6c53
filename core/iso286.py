"""ISO 286-1 standard tolerance grades IT5…IT12 for nominal sizes up to 500 mm.

The table is *computed*, not typed in: for each nominal size range
``(D_lo, D_hi]`` the standard tolerance factor is

    i = 0.45 · D^(1/3) + 0.001 · D   [µm],  D = sqrt(D_lo · D_hi)  [mm]

(the geometric mean of the range; the first range 0–3 mm uses D = sqrt(1·3)),
and grade ``ITn`` is ``multiplier(n) · i`` with the multipliers 7, 10, 16, 25,
40, 64, 100, 160 for IT5…IT12. Values are rounded to 1 µm up to 100 µm, to
5 µm up to 200 µm and to 10 µm above.

The printed table of ISO 286-1 was harmonised by hand after the same
computation, and about a quarter of its entries (mostly the 0–10 mm rows
and the coarse grades) are a few µm *larger* than the formula gives (at most
17 %, in the 0–3 mm row); the formula's values are never larger than
the printed ones, so a tolerance rounded down to a computed grade is always
inside the printed grade as well. The tests check the computed table against
the printed values.

A tolerance grade is a *width* (upper minus lower deviation); the symmetric
half-width is half of it. Units: sizes in mm, table values in µm, the
rounding helpers in mm.
"""

from __future__ import annotations

import math

#: Upper limits (mm, inclusive) of the nominal size ranges; the first starts at 0.
SIZE_RANGES: tuple[tuple[float, float], ...] = tuple(
    zip((0.0, 3.0, 6.0, 10.0, 18.0, 30.0, 50.0, 80.0, 120.0, 180.0, 250.0, 315.0, 400.0),
        (3.0, 6.0, 10.0, 18.0, 30.0, 50.0, 80.0, 120.0, 180.0, 250.0, 315.0, 400.0, 500.0),
        strict=True)
)
#: Grades covered and their multipliers of the tolerance factor i.
GRADE_MULTIPLIERS: dict[int, int] = {5: 7, 6: 10, 7: 16, 8: 25, 9: 40, 10: 64, 11: 100, 12: 160}
GRADES: tuple[int, ...] = tuple(GRADE_MULTIPLIERS)


def size_range(nominal: float) -> tuple[float, float] | None:
    """The ISO 286 range ``(lo, hi]`` holding ``|nominal|`` (mm), or None outside 0 < size ≤ 500."""
    size = abs(float(nominal))
    if not 0.0 < size <= SIZE_RANGES[-1][1]:
        return None
    for lo, hi in SIZE_RANGES:
        if size <= hi:
            return lo, hi
    return None  # pragma: no cover - unreachable


def tolerance_factor(lo: float, hi: float) -> float:
    """Standard tolerance factor i (µm) of the size range ``(lo, hi]`` in mm."""
    mean = math.sqrt(max(lo, 1.0) * hi)
    return 0.45 * mean ** (1.0 / 3.0) + 0.001 * mean


def _round_it(value_um: float) -> float:
    step = 1.0 if value_um <= 100.0 else 5.0 if value_um <= 200.0 else 10.0
    return step * math.floor(value_um / step + 0.5)


def it_value_um(grade: int, nominal: float) -> float:
    """Standard tolerance ``IT<grade>`` (a width, µm) for a nominal size in mm.

    Raises
    ------
    ValueError
        If the grade is not one of IT5…IT12 or the size is outside 0 < size ≤ 500 mm.
    """
    if grade not in GRADE_MULTIPLIERS:
        raise ValueError(f"ISO 286 grade IT{grade} is not tabulated here (IT5…IT12 only)")
    limits = size_range(nominal)
    if limits is None:
        raise ValueError(
            f"nominal size {nominal} mm is outside the ISO 286 table used here (0 < size <= 500 mm)")
    return _round_it(GRADE_MULTIPLIERS[grade] * tolerance_factor(*limits))


def it_table() -> dict[tuple[float, float], dict[int, float]]:
    """The whole computed table: ``{(lo, hi): {grade: width µm}}``."""
    return {
        (lo, hi): {g: _round_it(m * tolerance_factor(lo, hi)) for g, m in GRADE_MULTIPLIERS.items()}
        for lo, hi in SIZE_RANGES
    }


def round_down_to_grade(half_width: float, nominal: float) -> tuple[int, float] | None:
    """The loosest IT grade whose symmetric half-width (mm) does not exceed ``half_width``.

    Parameters
    ----------
    half_width : float
        A symmetric tolerance ±half_width, mm.
    nominal : float
        The feature's nominal size, mm.

    Returns
    -------
    (grade, half_width_mm) or None
        None when the size is outside the table or ``half_width`` is tighter than IT5.
    """
    if size_range(nominal) is None:
        return None
    best: tuple[int, float] | None = None
    for grade in GRADES:
        half = 0.5e-3 * it_value_um(grade, nominal)
        if half <= half_width * (1.0 + 1e-12):
            best = (grade, half)
    return best
