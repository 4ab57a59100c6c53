"""The values that go on the drawing: each tolerance rounded as the project's allocation settings say.

A checked tolerance such as ``±0.0299999`` mm is not what a designer writes on
a drawing. :func:`drawing_values` rounds every deviation *inward* (towards
nominal, so the drawing interval lies inside the checked one) by the
project's rounding settings (:class:`robotol.core.model.AllocationSettings`):

* lengths: to an ISO 286 grade (``iso_grades``: the loosest of IT5…IT12 that
  fits, written ``±IT/2``), else to the ``link_grid``, else to 0.001 mm;
* joint angles: to an encoder resolution ±2π/N (``encoder_counts``: the
  coarsest listed encoder that fits, a resolution within 0.1 % of the checked
  value counting as that value, as the allocation counts them), else to 1 µrad;
* other angles: to 1 µrad.

The ISO 286 grade shown next to a length is the loosest grade whose width
fits the *rounded* interval (:func:`robotol.core.allocation.iso286.round_down_to_grade`
over IT01…IT18), so grade and value agree. :func:`drawing_blocks` then runs the
same exact check (:func:`robotol.core.serial.check.check_study`) on the rounded values.
Units: mm and rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from robotol.app.report.blocks import Block, Heading, Paragraph, Table
from robotol.app.report.cells import ARCSEC_PER_RAD
from robotol.app.report.scope import scope_phrase
from robotol.core.allocation.iso286 import GRADES, grade_label, round_down_to_grade
from robotol.core.model import (
    AllocationSettings,
    Project,
    RobotStudy,
    SerialRobot,
    Tolerance,
    is_angular,
    parse_parameter_id,
)
from robotol.core.serial.check import check_study

__all__ = ["ANGLE_STEP", "LENGTH_STEP", "SAME_RESOLUTION", "DrawingValue", "drawing_blocks", "drawing_values"]

#: Rounding step of a length without a grid or ISO grades, mm.
LENGTH_STEP = 0.001
#: Rounding step of an angle without encoder resolutions, rad.
ANGLE_STEP = 1e-6
_EPS = 1e-9  # in units of a step: a value already on the step stays
#: Two encoder resolutions this close (relative) are the same one (as in allocation.first_allocation).
SAME_RESOLUTION = 1e-3


@dataclass(frozen=True)
class DrawingValue:
    """One parameter's tolerance as checked and as written on the drawing.

    Attributes
    ----------
    parameter : str
    checked, drawing : Tolerance
        Deviations, mm or rad; ``drawing`` lies inside ``checked``.
    unit : str
        ``"mm"`` or ``"rad"``.
    rule : str
        How it was rounded, e.g. ``"ISO 286 IT7"``, ``"grid 0.01 mm"``, ``"encoder 2π/16384"``.
    meaning : str
        The ISO 286 grade of the rounded width, the encoder it needs, or arc-seconds.
    """

    parameter: str
    checked: Tolerance
    drawing: Tolerance
    unit: str
    rule: str
    meaning: str


def _inward(tol: Tolerance, step: float) -> Tolerance | None:
    lower = round(math.ceil(tol.lower / step - _EPS) * step, 12) + 0.0   # + 0.0: no -0.0
    upper = round(math.floor(tol.upper / step + _EPS) * step, 12) + 0.0
    if lower > upper or (upper - lower) <= 0 < tol.width:
        return None
    return Tolerance(lower, upper)


def _length(robot: SerialRobot, pid: str, tol: Tolerance, settings: AllocationSettings
            ) -> tuple[Tolerance, str]:
    name, _ = parse_parameter_id(pid)
    nominal = abs(robot.nominal(pid)) if name != "q" else 0.0
    if settings.iso_grades and nominal > 0:
        graded = round_down_to_grade(min(-tol.lower, tol.upper), nominal)
        if graded is not None:
            return Tolerance(-graded[1], graded[1]), f"ISO 286 {grade_label(graded[0])}"
    if settings.link_grid:
        rounded = _inward(tol, float(settings.link_grid))
        if rounded is not None:
            return rounded, f"grid {settings.link_grid:g} mm"
    rounded = _inward(tol, LENGTH_STEP)
    return (rounded, f"to {LENGTH_STEP:g} mm") if rounded is not None else (tol, "as checked")


def _joint(tol: Tolerance, settings: AllocationSettings) -> tuple[Tolerance, str]:
    half = min(-tol.lower, tol.upper)
    for counts in sorted(set(settings.encoder_counts)):        # coarsest first
        resolution = 2.0 * math.pi / counts
        if resolution <= half * (1.0 + SAME_RESOLUTION):
            return Tolerance(-resolution, resolution), f"encoder 2π/{counts}"
    rounded = _inward(tol, ANGLE_STEP)
    rule = f"to {ANGLE_STEP:g} rad" + (" (finer than every encoder listed)"
                                       if settings.encoder_counts else "")
    return (rounded, rule) if rounded is not None else (tol, "as checked")


def _meaning(robot: SerialRobot, pid: str, tol: Tolerance) -> str:
    name, _ = parse_parameter_id(pid)
    half = min(-tol.lower, tol.upper) if tol.lower <= 0 <= tol.upper else tol.width / 2
    if is_angular(robot, pid):
        if name == "q":
            if half <= 0:
                return "—"
            counts = math.ceil(2.0 * math.pi / half * (1.0 - SAME_RESOLUTION))
            return f"encoder ≥ {counts:,} counts/rev"
        return f"±{half * ARCSEC_PER_RAD:.1f}″"
    nominal = abs(robot.nominal(pid)) if name != "q" else 0.0
    if nominal <= 0:
        return "— (zero nominal)"
    graded = round_down_to_grade(tol.width / 2, nominal, GRADES)
    if graded is None:
        return "finer than IT01" if nominal <= 3150 else "— (> 3150 mm)"
    return f"{grade_label(graded[0])} ({float(graded[1]) * 2e3:g} µm wide)"


def drawing_values(robot: SerialRobot, settings: AllocationSettings) -> list[DrawingValue]:
    """Every toleranced parameter's drawing value, rounded inward by ``settings``."""
    out = []
    for pid, tol in robot.tolerances().items():
        name, _ = parse_parameter_id(pid)
        angular = is_angular(robot, pid)
        if not angular:
            drawing, rule = _length(robot, pid, tol, settings)
        elif name == "q":
            drawing, rule = _joint(tol, settings)
        else:
            rounded = _inward(tol, ANGLE_STEP)
            drawing, rule = (rounded, f"to {ANGLE_STEP:g} rad") if rounded else (tol, "as checked")
        out.append(DrawingValue(pid, tol, drawing, "rad" if angular else "mm", rule,
                                _meaning(robot, pid, drawing)))
    return out


def _dev(value: float) -> str:
    return "0" if value == 0 else f"{value:+.6g}"


def drawing_blocks(study: RobotStudy, project: Project, levels: int) -> list[Block]:
    """The drawing values' table and the exact check of exactly those values."""
    values = drawing_values(study.robot, project.allocation)
    if not values:
        return []
    rows = tuple((v.parameter, _dev(v.drawing.lower), _dev(v.drawing.upper), v.unit, v.rule,
                  v.meaning) for v in values)
    rounded = study.robot.with_tolerances({v.parameter: v.drawing for v in values}, clear=True)
    check = check_study(study.with_robot(rounded), levels=levels,
                        max_combinations=project.check.max_combinations)
    changed = sum(1 for v in values if v.drawing != v.checked)
    verdict = (f"{changed} of {len(values)} values rounded (each drawing interval lies inside the "
               f"checked one, an encoder resolution within {100 * SAME_RESOLUTION:g} % of it counting "
               f"as the same). The same exact check of exactly these values: "
               f"{'PASS' if check.passed else 'FAIL'} {scope_phrase(len(check.poses))}, largest "
               f"distance {check.max_distance:.6f} mm against r = {check.radius:g} mm.")
    settings = project.allocation
    how = ", ".join(part for part in (
        "lengths to ISO 286 grades IT5…IT12" if settings.iso_grades else "",
        f"lengths to a {settings.link_grid:g} mm grid" if settings.link_grid else "",
        f"joints to encoders of {', '.join(f'{n:,}' for n in settings.encoder_counts)} counts/rev"
        if settings.encoder_counts else "") if part)
    text = ("Each tolerance as it goes on the drawing, rounded towards nominal by the project's "
            f"rounding settings ({how or 'none set: lengths to 0.001 mm, angles to 1 µrad'}). The "
            "ISO 286 column is the loosest grade whose width fits the rounded interval.")
    return [Heading("Values for the drawing", 2), Paragraph(text),
            Table(("parameter", "lower", "upper", "unit", "rounding", "ISO 286 / meaning"), rows,
                  caption="Drawing tolerances (deviations from nominal).", align="lrrlll"),
            Paragraph(verdict, "pass" if check.passed else "fail")]
