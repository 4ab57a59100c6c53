"""ISO 286-1 standard tolerance grades IT5…IT12 for nominal sizes up to 500 mm.

The values are the printed table of ISO 286-1 (Table 1), not the formula it
was derived from. The formula (``i = 0.45 D^(1/3) + 0.001 D`` µm with ``D``
the geometric mean of the size range, times 7, 10, 16, 25, 40, 64, 100, 160
for IT5…IT12, then rounded) gives about a quarter of the entries a few µm
*smaller* than the printed ones, because the standard harmonised its table by
hand. A drawing that says "IT11" allows the printed width, so a tolerance
rounded to a grade here must be that printed width: a formula value would be
checked tighter than what the part may be made to. The tests compare this
table with the formula as an independent check of the typing.

A tolerance grade is a *width* (upper minus lower deviation); the symmetric
half-width is half of it. Units: sizes in mm, table values in µm, the
rounding helpers in mm.
"""

from __future__ import annotations

#: Upper limits (mm, inclusive) of the nominal size ranges; the first starts at 0.
SIZE_RANGES: tuple[tuple[float, float], ...] = tuple(
    zip((0.0, 3.0, 6.0, 10.0, 18.0, 30.0, 50.0, 80.0, 120.0, 180.0, 250.0, 315.0, 400.0),
        (3.0, 6.0, 10.0, 18.0, 30.0, 50.0, 80.0, 120.0, 180.0, 250.0, 315.0, 400.0, 500.0),
        strict=True)
)
#: Grades covered.
GRADES: tuple[int, ...] = (5, 6, 7, 8, 9, 10, 11, 12)
#: ISO 286-1 Table 1: IT5…IT12 in µm, one row per entry of :data:`SIZE_RANGES`.
_PRINTED_UM: tuple[tuple[int, ...], ...] = (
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


def size_range(nominal: float) -> tuple[float, float] | None:
    """The ISO 286 range ``(lo, hi]`` holding ``|nominal|`` (mm), or None outside 0 < size ≤ 500."""
    size = abs(float(nominal))
    if not 0.0 < size <= SIZE_RANGES[-1][1]:
        return None
    return next(limits for limits in SIZE_RANGES if size <= limits[1])


def it_value_um(grade: int, nominal: float) -> float:
    """Standard tolerance ``IT<grade>`` (a width, µm) for a nominal size in mm.

    Raises
    ------
    ValueError
        If the grade is not one of IT5…IT12 or the size is outside 0 < size ≤ 500 mm.
    """
    if grade not in GRADES:
        raise ValueError(f"ISO 286 grade IT{grade} is not tabulated here (IT5…IT12 only)")
    limits = size_range(nominal)
    if limits is None:
        raise ValueError(
            f"nominal size {nominal} mm is outside the ISO 286 table used here (0 < size <= 500 mm)")
    return float(_PRINTED_UM[SIZE_RANGES.index(limits)][GRADES.index(grade)])


def it_table() -> dict[tuple[float, float], dict[int, float]]:
    """The whole table: ``{(lo, hi): {grade: width µm}}``."""
    return {limits: {g: float(v) for g, v in zip(GRADES, row, strict=True)}
            for limits, row in zip(SIZE_RANGES, _PRINTED_UM, strict=True)}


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
