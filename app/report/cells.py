"""Table cells of a report: numbers, deviations and a tolerance's manufacturing meaning as text.

Formatting only; the one number looked up here, the ISO 286 grade, comes from
:func:`robotol.core.allocation.iso286.round_down_to_grade`. Units: mm and rad in, text out.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from robotol.core import units
from robotol.core.allocation.iso286 import GRADES, grade_label, round_down_to_grade
from robotol.core.model import SerialRobot, Tolerance, is_angular, parse_parameter_id

__all__ = ["ARCSEC_PER_RAD", "encoder_counts_needed", "fmt", "fmt_cost", "fmt_dev", "fmt_pair",
           "fmt_shown_dev", "iso286_grade_text", "tolerance_meaning"]

ARCSEC_PER_RAD = 180.0 * 3600.0 / math.pi
#: Relative slack for the last bit of ``2π/N`` computed in floating point (not a tolerance on the tolerance).
_FLOAT_SLACK = 1e-12


def encoder_counts_needed(half_width: float) -> int:
    """The fewest counts per revolution N whose resolution 2π/N does not exceed ``half_width`` (rad).

    ⌈2π/h⌉; the relative slack of 1e-12 only absorbs the rounding of ``2π/N`` itself, so a
    tolerance of exactly 2π/16000 needs 16,000 counts (never 15,984 or 16,001).
    """
    if not half_width > 0:
        raise ValueError(f"an encoder resolution needs a positive half-width, got {half_width!r}")
    return math.ceil(2.0 * math.pi / half_width * (1.0 - _FLOAT_SLACK))


def fmt(value: float | None, digits: int = 4, *, fixed: bool = False) -> str:
    """``value`` to ``digits`` significant digits (``fixed``: decimals, no ``-0``); ``—`` if missing."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    if fixed:
        text = f"{value:.{digits}f}"
        return text[1:] if text.startswith("-") and float(text) == 0 else text
    if value == 0:
        return "0"
    return f"{value:.{digits}g}"


def fmt_dev(value: float) -> str:
    """A signed deviation from nominal, ``0`` unsigned."""
    return "0" if value == 0 else f"{value:+.6g}"


def fmt_shown_dev(value: float, angular: bool, angle_unit: str) -> str:
    """A signed deviation (mm or rad) in the project's unit (:mod:`robotol.core.units`), ``0`` unsigned."""
    return units.deviation_text(value, angular, angle_unit)


def fmt_pair(pair: Sequence[float]) -> str:
    """A ``(lower, upper)`` tolerance, ``±h`` when symmetric."""
    lo, hi = pair
    return f"±{hi:.6g}" if lo == -hi else f"{lo:+.6g}/{hi:+.6g}"


def fmt_cost(value: float | None) -> str:
    """A cost to 4 significant digits, ``—`` if missing or not finite."""
    return "—" if value is None or not math.isfinite(value) else f"{value:.4g}"


def iso286_grade_text(half_width: float, nominal: float, *, with_width: bool = True) -> str:
    """The loosest ISO 286 grade (IT01…IT18) whose tolerance fits ``half_width`` at ``nominal`` (mm).

    ``with_width`` adds the grade's own half-width, e.g. ``"IT7 (±0.0125 mm)"``.
    """
    grade = round_down_to_grade(half_width, nominal, GRADES)
    if grade is None:
        return "finer than IT01" if 0 < abs(nominal) <= 3150 else "— (> 3150 mm)"
    label = grade_label(grade[0])
    return f"{label} (±{grade[1]:.4g} mm)" if with_width else label


def tolerance_meaning(robot: SerialRobot, pid: str, tol: Tolerance) -> str:
    """The manufacturing meaning of a tolerance: ISO 286 grade, encoder counts or arc-seconds."""
    name, _ = parse_parameter_id(pid)
    half = max(abs(tol.lower), abs(tol.upper))
    if is_angular(robot, pid) and name == "q" and tol.lower <= 0 <= tol.upper:
        half = min(-tol.lower, tol.upper)  # the encoder must resolve the tighter side
    if is_angular(robot, pid):
        if name == "q":
            if half <= 0:
                return "—"
            return f"encoder ≥ {encoder_counts_needed(half):,} counts/rev"
        return f"±{half * ARCSEC_PER_RAD:.1f}″ (arc-seconds, conversion)"
    nominal = abs(robot.nominal(pid)) if name != "q" else 0.0
    if nominal <= 0:
        return "— (zero nominal)"
    return iso286_grade_text(half, nominal)
