"""The working of a similarity transfer (serial paper §IV–§V), as typed records.

:func:`robotol.core.similarity.transfer.transfer` shows its working the way §VI.II–III
write it out: the ratios ``k`` and ``k_r`` (Eqs. 8–9), the intermediate robot
(B of Problem 2, C of Problem 3 with the r_C its exact check found), the common
divisor ``m`` with ``i1`` and ``i2`` (Eqs. 13, 18), every tolerance before and
after each scaling with the rule applied (Eqs. 11, 15–17, 20–21), the exact
check of the first approximation and what the auto-fix changed.

Every record has ``to_dict()``: plain JSON data, the ``"working"`` entry of
``robotol transfer --json``. Tolerances are deviations in mm or rad.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from robotol.core.model import Tolerance, tolerances_to_dict
from robotol.core.serial.check import CheckResult

#: The cost model the working names (``TransferWorking.cost_model``).
COST_MODEL = "robotol.core.allocation.cost.tolerance_cost"


def _pair(tolerance: Tolerance | None) -> list[float] | None:
    return None if tolerance is None else [tolerance.lower, tolerance.upper]


def _frozen(tolerances: Mapping[str, Tolerance]) -> Mapping[str, Tolerance]:
    return MappingProxyType(dict(tolerances))


def check_record(check: CheckResult) -> dict[str, object]:
    """``check.to_dict()`` with the 1-based ``failing_poses``."""
    doc = check.to_dict()
    doc["failing_poses"] = check.failing_poses()
    return doc


@dataclass(frozen=True)
class ScalingRow:
    """One tolerance scaled by one rule: ``after = before × factor``.

    Attributes
    ----------
    parameter : str
        Parameter id (``"d1"``, ``"q3"``).
    before, after : Tolerance
        Deviations before and after (mm or rad).
    factor : float
    rule : str
        The rule and its equation, e.g. ``"length / k (Eq. 11)"``.
    """

    parameter: str
    before: Tolerance
    factor: float
    after: Tolerance
    rule: str

    def to_dict(self) -> dict[str, object]:
        """Plain data (JSON types): parameter, deviations before and after (mm or rad), factor, rule."""
        return {"parameter": self.parameter, "from": _pair(self.before), "factor": self.factor,
                "to": _pair(self.after), "rule": self.rule}


@dataclass(frozen=True)
class RadiusSearch:
    """How Problem 3's phase 1 found r_C (§V, Table 10): exact check, then rounded up.

    Attributes
    ----------
    found : float
        Largest distance of robot C over the survey poses, mm.
    chosen : float
        ``found`` rounded up to a multiple of ``step``, mm (the paper's 0.7).
    step : float
        mm.
    levels : int
        Levels of that check (2 = the corners of Fig. 10).
    per_pose : tuple of float
        Largest distance at each survey pose, mm.
    """

    found: float
    chosen: float
    step: float
    levels: int
    per_pose: tuple[float, ...]


@dataclass(frozen=True, eq=False)
class IntermediateRobot:
    """Robot B (Problem 2, Eqs. 12–14) or C (Problem 3, Eq. 17) between sample and target.

    Attributes
    ----------
    name : {"B", "C"}
    robot : str
        Name of the intermediate robot.
    radius : float
        Its radius r_B = r_A / k or r_C, mm.
    rows : tuple of ScalingRow
        Sample → intermediate.
    tolerances : mapping str -> Tolerance
    check : CheckResult
        Its exact check at the target's survey poses.
    radius_search : RadiusSearch or None
        Problem 3 only.
    """

    name: str
    robot: str
    radius: float
    rows: tuple[ScalingRow, ...]
    tolerances: Mapping[str, Tolerance]
    check: CheckResult
    radius_search: RadiusSearch | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "rows", tuple(self.rows))
        object.__setattr__(self, "tolerances", _frozen(self.tolerances))

    def to_dict(self) -> dict[str, object]:
        """Plain data (JSON types) of robot B or C, with the radius search for C."""
        doc: dict[str, object] = {
            "name": self.name, "robot": self.robot, "radius": self.radius,
            "rows": [r.to_dict() for r in self.rows],
            "tolerances": tolerances_to_dict(self.tolerances), "check": check_record(self.check),
        }
        search = self.radius_search
        if search is not None:
            doc.update(radius_found=search.found, radius_chosen=search.chosen,
                       radius_step=search.step, radius_levels=search.levels,
                       radius_per_pose=list(search.per_pose))
        return doc


@dataclass(frozen=True, eq=False)
class FirstApproximation:
    """The scaled tolerances on the target and their exact check."""

    tolerances: Mapping[str, Tolerance]
    check: CheckResult

    def __post_init__(self) -> None:
        object.__setattr__(self, "tolerances", _frozen(self.tolerances))

    def to_dict(self) -> dict[str, object]:
        """Plain data (JSON types): the tolerances and their exact check."""
        return {"tolerances": tolerances_to_dict(self.tolerances), "check": check_record(self.check)}


@dataclass(frozen=True)
class ToleranceChange:
    """One tolerance the auto-fix changed (``None``: absent before or after)."""

    parameter: str
    before: Tolerance | None
    after: Tolerance | None

    def to_dict(self) -> dict[str, object]:
        """Plain data (JSON types): the deviations before and after (mm or rad; None if absent)."""
        return {"parameter": self.parameter, "before": _pair(self.before), "after": _pair(self.after)}


@dataclass(frozen=True)
class AutofixRecord:
    """Whether the first approximation needed the auto-fix, and what it did.

    Attributes
    ----------
    needed : bool
        The first approximation failed its exact check.
    applied : bool
        The auto-fix ran.
    steps : int
        Its steps (0 when it did not run).
    changed : tuple of ToleranceChange
    cost_before, cost_after : float or None
        Tolerance cost before and after it (None when it did not run).
    message : str
        Why it stopped, ``"auto-fix disabled"``, or empty.
    """

    needed: bool
    applied: bool = False
    steps: int = 0
    changed: tuple[ToleranceChange, ...] = ()
    cost_before: float | None = None
    cost_after: float | None = None
    message: str = ""

    def to_dict(self) -> dict[str, object]:
        """Plain data (JSON types); the steps and costs only when the auto-fix ran."""
        doc: dict[str, object] = {"needed": self.needed, "applied": self.applied}
        if self.applied:
            doc.update(steps=self.steps, changed=[c.to_dict() for c in self.changed],
                       cost_before=self.cost_before, cost_after=self.cost_after, message=self.message)
        elif self.message:
            doc["message"] = self.message
        return doc


@dataclass(frozen=True, eq=False)
class TransferWorking:
    """Every step of one transfer (serial paper Problems 1–3), for display.

    Attributes
    ----------
    problem : int
        1, 2 or 3 (§IV.II, §V).
    sample, target : str
        Robot names.
    sample_radius, target_radius : float
        r_A and the target's r, mm.
    sample_tolerances : mapping str -> Tolerance
    similar : bool
        All dimensional ratios equal within ``rtol`` (Eq. 8).
    k, kr : float
        Dimensional ratio (Eq. 8) and accuracy ratio r_A / r_target (Eq. 9).
    ratios : mapping str -> float
        Sample / target per non-zero length.
    differences : tuple of str
        Why the robots are not similar.
    rtol : float
    m : float or None
        Common divisor, mm (Eqs. 13, 18; None in Problem 1).
    i1, i2 : int or None
        ``r_from / m`` and ``r_target / m``.
    factor : float
        ``i2 / i1`` (Problems 2–3) or ``1 / k`` on lengths (Problem 1).
    joint_rule : {"scaled", "kept"}
    levels : int
        Levels of the exact check of the result.
    poses_from : {"target", "sample"}
        Whose survey poses the checks used.
    intermediate : IntermediateRobot or None
        Robot B or C (None in Problem 1).
    rows : tuple of ScalingRow
        The scaling to the target's requirement.
    first_approximation : FirstApproximation
    autofix : AutofixRecord
    failing_poses : tuple of int
        1-based poses where the final check fails.
    verdict : {"pass", "pass after auto-fix", "FAIL"}
    cost : float
    cost_model : str
    """

    problem: int
    sample: str
    sample_radius: float
    sample_tolerances: Mapping[str, Tolerance]
    target: str
    target_radius: float
    similar: bool
    k: float
    kr: float
    ratios: Mapping[str, float]
    differences: tuple[str, ...]
    rtol: float
    m: float | None
    i1: int | None
    i2: int | None
    factor: float
    joint_rule: str
    levels: int
    poses_from: str
    intermediate: IntermediateRobot | None
    rows: tuple[ScalingRow, ...]
    first_approximation: FirstApproximation
    autofix: AutofixRecord
    failing_poses: tuple[int, ...]
    verdict: str
    cost: float
    cost_model: str = COST_MODEL

    def __post_init__(self) -> None:
        object.__setattr__(self, "sample_tolerances", _frozen(self.sample_tolerances))
        object.__setattr__(self, "ratios", MappingProxyType(dict(self.ratios)))
        for name in ("differences", "rows", "failing_poses"):
            object.__setattr__(self, name, tuple(getattr(self, name)))

    def to_dict(self) -> dict[str, object]:
        """The ``"working"`` entry of ``robotol transfer --json`` (keys in the paper's order)."""
        return {
            "sample": {"name": self.sample, "radius": self.sample_radius,
                       "tolerances": tolerances_to_dict(self.sample_tolerances)},
            "target": {"name": self.target, "radius": self.target_radius},
            "similar": self.similar, "k": self.k, "kr": self.kr,
            "ratios": dict(self.ratios), "differences": list(self.differences),
            "rtol": self.rtol, "m": self.m, "i1": self.i1, "i2": self.i2, "factor": self.factor,
            "joint_rule": self.joint_rule, "levels": self.levels, "poses_from": self.poses_from,
            "intermediate": None if self.intermediate is None else self.intermediate.to_dict(),
            "rows": [r.to_dict() for r in self.rows],
            "problem": self.problem,
            "first_approximation": self.first_approximation.to_dict(),
            "autofix": self.autofix.to_dict(),
            "failing_poses": list(self.failing_poses),
            "verdict": self.verdict,
            "cost": self.cost,
            "cost_model": self.cost_model,
        }


__all__ = [
    "COST_MODEL", "AutofixRecord", "FirstApproximation", "IntermediateRobot", "RadiusSearch",
    "ScalingRow", "ToleranceChange", "TransferWorking", "check_record",
]
