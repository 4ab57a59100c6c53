"""The values that go on the drawing: each tolerance rounded as the project's allocation settings say.

A checked tolerance such as ``±0.0299999`` mm is not what a designer writes on
a drawing. :func:`drawing_values` rounds every deviation *inward* (towards
nominal, so the drawing interval lies inside the checked one, never wider by
any amount) by the project's rounding settings
(:class:`robotol.core.model.AllocationSettings`):

* lengths: to an ISO 286 grade (``iso_grades``: the loosest of IT5…IT12 that
  fits, written ``±IT/2``), else to the ``link_grid``, else to 0.001 mm;
* joint angles: to an encoder resolution ±2π/N (``encoder_counts``: the
  coarsest listed encoder whose resolution does not exceed the checked
  half-width), else to 1 µrad;
* other angles: to 1 µrad.

Every number printed derives from the value it describes: the encoder a joint
needs is ⌈2π/h⌉ of its drawing half-width h (2π/16000 needs 16,000 counts), and
the ISO 286 grade shown next to a length is the loosest grade whose width fits
the *rounded* interval (:func:`robotol.core.allocation.iso286.round_down_to_grade`
over IT01…IT18). Printed deviations are cut (not rounded) to six significant
digits towards nominal, so the text never states a wider value than was
checked. :func:`drawing_blocks` verifies exactly the rounded values in the
project's scope (:func:`robotol.core.verification.verify_study`: the survey
poses, and the workspace certificate in workspace scope).
Units: mm and rad inside; angles shown in the project's angle unit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from decimal import ROUND_DOWN, Decimal

from robotol.app.report.blocks import Block, Heading, Paragraph, Table
from robotol.app.report.cells import ARCSEC_PER_RAD, encoder_counts_needed
from robotol.core import units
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
from robotol.core.verification import Verification, verify_study
from robotol.core.workspace.scope import DEFAULT_BUDGET

__all__ = ["ANGLE_STEP", "LENGTH_STEP", "DrawingValue", "drawing_blocks", "drawing_values",
           "inward_text"]

#: Rounding step of a length without a grid or ISO grades, mm.
LENGTH_STEP = 0.001
#: Rounding step of an angle without encoder resolutions, rad.
ANGLE_STEP = 1e-6
_EPS = 1e-9  # in units of a step: a value already on the step (to the last bits) stays
#: Significant digits of a printed drawing deviation (cut towards nominal).
PRINTED_DIGITS = 6


@dataclass(frozen=True)
class DrawingValue:
    """One parameter's tolerance as checked and as written on the drawing.

    Attributes
    ----------
    parameter : str
    checked, drawing : Tolerance
        Deviations, mm or rad; ``drawing`` lies inside ``checked`` (never wider by any amount).
    unit : str
        ``"mm"`` or ``"rad"`` (core units; the report shows angles in the project's unit).
    rule : str
        How it was rounded, e.g. ``"ISO 286 IT7"``, ``"grid 0.01 mm"``, ``"encoder 2π/16384"``.
    meaning : str
        The ISO 286 grade of the rounded width, the encoder it needs (⌈2π/h⌉), or arc-seconds.
    """

    parameter: str
    checked: Tolerance
    drawing: Tolerance
    unit: str
    rule: str
    meaning: str


def _inside(rounded: Tolerance, tol: Tolerance) -> bool:
    return tol.lower <= rounded.lower and rounded.upper <= tol.upper


def _inward(tol: Tolerance, step: float) -> Tolerance | None:
    """``tol`` with each deviation moved towards nominal onto a multiple of ``step`` (None: empty)."""
    k_lo = math.ceil(tol.lower / step - _EPS)
    k_hi = math.floor(tol.upper / step + _EPS)
    lower = round(k_lo * step, 12) + 0.0   # + 0.0: no -0.0
    upper = round(k_hi * step, 12) + 0.0
    if lower < tol.lower:                  # the last bits said "on the step" but it lies outside
        lower = round((k_lo + 1) * step, 12) + 0.0
    if upper > tol.upper:
        upper = round((k_hi - 1) * step, 12) + 0.0
    if lower > upper or (upper - lower) <= 0 < tol.width:
        return None
    return Tolerance(lower, upper)


def _length(robot: SerialRobot, pid: str, tol: Tolerance, settings: AllocationSettings
            ) -> tuple[Tolerance, str]:
    name, _ = parse_parameter_id(pid)
    nominal = abs(robot.nominal(pid)) if name != "q" else 0.0
    if settings.iso_grades and nominal > 0:
        graded = round_down_to_grade(min(-tol.lower, tol.upper), nominal)
        if graded is not None and _inside(Tolerance(-graded[1], graded[1]), tol):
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
        if 0 < resolution <= half:                             # never wider, not even by 0.1 %
            return Tolerance(-resolution, resolution), f"encoder 2π/{counts}"
    rounded = _inward(tol, ANGLE_STEP)
    rule = "to 1 µrad" + (" (finer than every encoder listed)" if settings.encoder_counts else "")
    return (rounded, rule) if rounded is not None else (tol, "as checked")


def _meaning(robot: SerialRobot, pid: str, tol: Tolerance) -> str:
    name, _ = parse_parameter_id(pid)
    half = min(-tol.lower, tol.upper) if tol.lower <= 0 <= tol.upper else tol.width / 2
    if is_angular(robot, pid):
        if name == "q":
            if half <= 0:
                return "—"
            return f"encoder ≥ {encoder_counts_needed(half):,} counts/rev"
        return f"±{half * ARCSEC_PER_RAD:.1f}″ (arc-seconds, conversion)"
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
            drawing, rule = (rounded, "to 1 µrad") if rounded else (tol, "as checked")
        out.append(DrawingValue(pid, tol, drawing, "rad" if angular else "mm", rule,
                                _meaning(robot, pid, drawing)))
    return out


def inward_text(value: float, angular: bool = False, angle_unit: str = "rad",
                digits: int = PRINTED_DIGITS) -> str:
    """A signed deviation in the shown unit, cut (never rounded up) to ``digits`` significant digits.

    ``+0.000314159265`` rad prints ``+0.000314159``; the printed magnitude never exceeds the value.
    """
    shown = units.to_shown(value, angular, angle_unit)
    if shown == 0:
        return "0"
    exact = Decimal(repr(abs(shown)))
    quantum = Decimal(1).scaleb(exact.adjusted() - digits + 1)
    cut = exact.quantize(quantum, rounding=ROUND_DOWN).normalize()
    text = f"{cut:f}"
    return ("+" if shown > 0 else "-") + text


def _shown_rule(rule: str, angle_unit: str) -> str:
    """A rounding rule as shown: in a degree project the 1 µrad step is labelled as a conversion."""
    if angle_unit != "deg" or "1 µrad" not in rule:
        return rule
    step = units.number(math.degrees(ANGLE_STEP), 6)
    return rule.replace("1 µrad", f"1 µrad (= {step}°, a conversion)")


def drawing_blocks(study: RobotStudy, project: Project, levels: int, *, scope: str | None = None,
                   budget: int | None = None, time_limit: float | None = None,
                   verified: Verification | None = None) -> list[Block]:
    """The drawing values' table and the verification of exactly those values in ``scope``.

    ``scope`` (default: the project's ``check.scope``, automatic) is what the verdict covers
    (:func:`robotol.core.verification.verify_study`): the survey poses, or also the workspace.
    ``verified`` is the verification of ``study`` itself in that scope, reused when no value
    changes on rounding (the drawing is then the checked robot).
    """
    values = drawing_values(study.robot, project.allocation)
    if not values:
        return []
    unit = project.display.angle_unit
    symbol = units.angle_symbol(unit)
    rows = tuple((v.parameter, inward_text(v.drawing.lower, v.unit == "rad", unit),
                  inward_text(v.drawing.upper, v.unit == "rad", unit),
                  symbol if v.unit == "rad" else "mm", _shown_rule(v.rule, unit), v.meaning) for v in values)
    rounded = study.robot.with_tolerances({v.parameter: v.drawing for v in values}, clear=True)
    unchanged = all(v.drawing == v.checked for v in values)
    verification = verified if unchanged and verified is not None else verify_study(
        study.with_robot(rounded), scope=scope or project.check.scope, levels=levels,
        max_combinations=project.check.max_combinations, budget=budget or DEFAULT_BUDGET,
        time_limit=time_limit, gaps=False)
    check = verification.check
    changed = sum(1 for v in values if v.drawing != v.checked)
    verdict = (f"{changed} of {len(values)} values rounded (each drawing interval lies inside the "
               f"checked one). The same verification of exactly these values: "
               f"{verification.headline()}; largest distance at the survey poses "
               f"{check.max_distance:.6f} mm against r = {check.radius:g} mm.")
    settings = project.allocation
    how = ", ".join(part for part in (
        "lengths to ISO 286 grades IT5…IT12" if settings.iso_grades else "",
        f"lengths to a {settings.link_grid:g} mm grid" if settings.link_grid else "",
        f"joints to encoders of {', '.join(f'{n:,}' for n in settings.encoder_counts)} counts/rev"
        if settings.encoder_counts else "") if part)
    plain = _shown_rule("none set: lengths to 0.001 mm, angles to 1 µrad", unit)
    text = ("Each tolerance as it goes on the drawing, rounded towards nominal by the project's "
            f"rounding settings ({how or plain}); an "
            "encoder is used only when its resolution 2π/N is not wider than the checked tolerance. "
            "Printed values are cut towards nominal. The encoder column is ⌈2π/h⌉ of the drawing "
            "value h (a conversion); the ISO 286 column is the loosest grade whose width fits the "
            "rounded interval.")
    style = "pass" if verification.passed else "fail" if verification.verdict == "fails" else "note"
    return [Heading("Values for the drawing", 2), Paragraph(text),
            Table(("parameter", "lower", "upper", "unit", "rounding", "ISO 286 / meaning"), rows,
                  caption="Drawing tolerances (deviations from nominal).", align="lrrlll"),
            Paragraph(verdict, style)]
