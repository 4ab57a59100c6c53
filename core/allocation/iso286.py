"""ISO 286-1 standard tolerance grades IT01…IT18 for nominal sizes up to 3150 mm.

The values are the printed table of ISO 286-1:2010 (Table 1, IT1…IT18 up to
3150 mm; IT01 and IT0 only up to 500 mm, where the standard gives them), not
the formula it was derived from. The formula (``i = 0.45 D^(1/3) + 0.001 D``
µm up to 500 mm, ``I = 0.004 D + 2.1`` µm above, ``D`` the geometric mean of
the size range, times the grade's multiplier, then rounded) differs from a
good part of the printed entries by a few per cent, because the standard
harmonised its table by hand. A drawing that says "IT11" allows the printed
width, so a tolerance rounded to a grade here must be that printed width. The
tests compare this table with the formula as an independent check of the
typing.

A tolerance grade is a *width* (upper minus lower deviation); the symmetric
half-width is half of it. Units: sizes in mm, table values in µm, the
rounding helpers in mm.

Grades are named by their number as text (``"01"``, ``"0"``, ``"1"`` … ``"18"``);
the functions also take ``int`` grades 0…18 and names with the ``IT`` prefix.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = [
    "FINE_GRADES_MAX_SIZE", "GRADES", "ROUNDING_GRADES", "SIZE_RANGES", "grade_label",
    "grade_name", "it_table", "it_value_um", "round_down_to_grade", "size_range",
]

_UPPER = (3.0, 6.0, 10.0, 18.0, 30.0, 50.0, 80.0, 120.0, 180.0, 250.0, 315.0, 400.0, 500.0,
          630.0, 800.0, 1000.0, 1250.0, 1600.0, 2000.0, 2500.0, 3150.0)
#: The nominal size ranges ``(lo, hi]`` in mm; the first starts at 0.
SIZE_RANGES: tuple[tuple[float, float], ...] = tuple(zip((0.0, *_UPPER[:-1]), _UPPER, strict=True))
#: Grade names, finest first.
GRADES: tuple[str, ...] = ("01", "0", *(str(n) for n in range(1, 19)))
#: IT01 and IT0 are given by the standard only up to this size, mm.
FINE_GRADES_MAX_SIZE = 500.0
#: Grades :func:`round_down_to_grade` rounds to by default: the machining grades IT5…IT12.
ROUNDING_GRADES: tuple[int, ...] = tuple(range(5, 13))

# ISO 286-1 Table 1 in µm, one row per size range, columns IT01, IT0, IT1 … IT18
# (None: not given by the standard).
_N = None
_PRINTED_UM: tuple[tuple[float | None, ...], ...] = (
    (0.3, 0.5, 0.8, 1.2, 2, 3, 4, 6, 10, 14, 25, 40, 60, 100, 140, 250, 400, 600, 1000, 1400),
    (0.4, 0.6, 1, 1.5, 2.5, 4, 5, 8, 12, 18, 30, 48, 75, 120, 180, 300, 480, 750, 1200, 1800),
    (0.4, 0.6, 1, 1.5, 2.5, 4, 6, 9, 15, 22, 36, 58, 90, 150, 220, 360, 580, 900, 1500, 2200),
    (0.5, 0.8, 1.2, 2, 3, 5, 8, 11, 18, 27, 43, 70, 110, 180, 270, 430, 700, 1100, 1800, 2700),
    (0.6, 1, 1.5, 2.5, 4, 6, 9, 13, 21, 33, 52, 84, 130, 210, 330, 520, 840, 1300, 2100, 3300),
    (0.6, 1, 1.5, 2.5, 4, 7, 11, 16, 25, 39, 62, 100, 160, 250, 390, 620, 1000, 1600, 2500, 3900),
    (0.8, 1.2, 2, 3, 5, 8, 13, 19, 30, 46, 74, 120, 190, 300, 460, 740, 1200, 1900, 3000, 4600),
    (1, 1.5, 2.5, 4, 6, 10, 15, 22, 35, 54, 87, 140, 220, 350, 540, 870, 1400, 2200, 3500, 5400),
    (1.2, 2, 3.5, 5, 8, 12, 18, 25, 40, 63, 100, 160, 250, 400, 630, 1000, 1600, 2500, 4000, 6300),
    (2, 3, 4.5, 7, 10, 14, 20, 29, 46, 72, 115, 185, 290, 460, 720, 1150, 1850, 2900, 4600, 7200),
    (2.5, 4, 6, 8, 12, 16, 23, 32, 52, 81, 130, 210, 320, 520, 810, 1300, 2100, 3200, 5200, 8100),
    (3, 5, 7, 9, 13, 18, 25, 36, 57, 89, 140, 230, 360, 570, 890, 1400, 2300, 3600, 5700, 8900),
    (4, 6, 8, 10, 15, 20, 27, 40, 63, 97, 155, 250, 400, 630, 970, 1550, 2500, 4000, 6300, 9700),
    (_N, _N, 9, 11, 16, 22, 32, 44, 70, 110, 175, 280, 440, 700, 1100, 1750, 2800, 4400, 7000, 11000),
    (_N, _N, 10, 13, 18, 25, 36, 50, 80, 125, 200, 320, 500, 800, 1250, 2000, 3200, 5000, 8000,
     12500),
    (_N, _N, 11, 15, 21, 28, 40, 56, 90, 140, 230, 360, 560, 900, 1400, 2300, 3600, 5600, 9000,
     14000),
    (_N, _N, 13, 18, 24, 33, 47, 66, 105, 165, 260, 420, 660, 1050, 1650, 2600, 4200, 6600, 10500,
     16500),
    (_N, _N, 15, 21, 29, 39, 55, 78, 125, 195, 310, 500, 780, 1250, 1950, 3100, 5000, 7800, 12500,
     19500),
    (_N, _N, 18, 25, 35, 46, 65, 92, 150, 230, 370, 600, 920, 1500, 2300, 3700, 6000, 9200, 15000,
     23000),
    (_N, _N, 22, 30, 41, 55, 78, 110, 175, 280, 440, 700, 1100, 1750, 2800, 4400, 7000, 11000,
     17500, 28000),
    (_N, _N, 26, 36, 50, 68, 96, 135, 210, 330, 540, 860, 1350, 2100, 3300, 5400, 8600, 13500,
     21000, 33000),
)


def grade_name(grade: int | str) -> str:
    """The canonical name of a grade (``7``, ``"7"``, ``"IT7"`` → ``"7"``; ``"IT01"`` → ``"01"``).

    Raises
    ------
    ValueError
        If ``grade`` is not one of IT01, IT0, IT1…IT18.
    """
    if isinstance(grade, bool):
        raise ValueError(f"ISO 286 grade {grade!r} is not a grade")
    text = str(grade).strip().upper().removeprefix("IT") if isinstance(grade, str) else \
        str(int(grade)) if isinstance(grade, int) and grade >= 0 else "?"
    if text not in GRADES:
        raise ValueError(f"ISO 286 grade IT{str(grade).upper().removeprefix('IT')} does not exist "
                         "(IT01, IT0, IT1…IT18)")
    return text


def grade_label(grade: int | str) -> str:
    """``"IT7"`` for grade 7 (``"IT01"`` for ``"01"``)."""
    return "IT" + grade_name(grade)


def size_range(nominal: float) -> tuple[float, float] | None:
    """The ISO 286 range ``(lo, hi]`` holding ``|nominal|`` (mm), or None outside 0 < size ≤ 3150."""
    size = abs(float(nominal))
    if not 0.0 < size <= SIZE_RANGES[-1][1]:
        return None
    return next(limits for limits in SIZE_RANGES if size <= limits[1])


def it_value_um(grade: int | str, nominal: float) -> float:
    """Standard tolerance ``IT<grade>`` (a width, µm) for a nominal size in mm.

    Raises
    ------
    ValueError
        If the grade is not one of IT01, IT0, IT1…IT18, the size is outside
        0 < size ≤ 3150 mm, or IT01 / IT0 is asked above 500 mm (the standard
        gives them only up to 500 mm).
    """
    name = grade_name(grade)
    limits = size_range(nominal)
    if limits is None:
        raise ValueError(
            f"nominal size {nominal} mm is outside the ISO 286 table (0 < size <= 3150 mm)")
    value = _PRINTED_UM[SIZE_RANGES.index(limits)][GRADES.index(name)]
    if value is None:
        raise ValueError(f"ISO 286-1 gives IT{name} only for nominal sizes up to "
                         f"{FINE_GRADES_MAX_SIZE:g} mm, not for {nominal} mm")
    return float(value)


def it_table() -> dict[tuple[float, float], dict[str, float]]:
    """The whole table: ``{(lo, hi): {grade name: width µm}}`` (IT01, IT0 only up to 500 mm)."""
    return {limits: {g: float(v) for g, v in zip(GRADES, row, strict=True) if v is not None}
            for limits, row in zip(SIZE_RANGES, _PRINTED_UM, strict=True)}


def round_down_to_grade(half_width: float, nominal: float,
                        grades: Sequence[int | str] = ROUNDING_GRADES
                        ) -> tuple[int | str, float] | None:
    """The loosest IT grade among ``grades`` whose symmetric half-width (mm) does not exceed ``half_width``.

    Parameters
    ----------
    half_width : float
        A symmetric tolerance ±half_width, mm.
    nominal : float
        The feature's nominal size, mm.
    grades : sequence of int or str
        Grades to choose from (default IT5…IT12, the machining grades the
        allocation rounds to); pass :data:`GRADES` for all. Grades the standard
        does not give at this size (IT01, IT0 above 500 mm) are skipped.

    Returns
    -------
    (grade, half_width_mm) or None
        ``grade`` as given in ``grades``; None when the size is outside the table
        or ``half_width`` is tighter than every grade.
    """
    if size_range(nominal) is None:
        return None
    best: tuple[int | str, float] | None = None
    for grade in sorted(grades, key=lambda g: GRADES.index(grade_name(g))):
        try:
            half = 0.5e-3 * it_value_um(grade, nominal)
        except ValueError:
            continue
        if half <= half_width * (1.0 + 1e-12):
            best = (grade, half)
    return best
