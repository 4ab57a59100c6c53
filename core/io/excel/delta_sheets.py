"""The delta robot's readable sheets: geometry, features, poses and work region, and its design.

The hidden-free ``Delta`` sheet (``key | type | value | unit`` rows) is what
:func:`robotol.core.io.excel.read_workbook` reads back; these sheets are written for the
designer and ignored on import:

=============== ================================================================
Delta geometry  base radius L1, upper arm L2, lower arm L3, platform radius L4 [mm],
                motor angle limits θ [° or rad], f_max [mm], tolerance bounds [mm],
                σ model, C_Pd setting, work region (cylinder radius, z range) [mm]
Delta features  per item: feature kind, nominal size, lower/upper deviation and
                width [mm], C_Pd, length / width / axial offset [mm]
Delta poses     survey poses x, y, z [mm]; with a design, f [mm] (parallel paper
                Eq. 19) and pass/fail at each
Delta design    the design (Eqs. 20-21): per item the designed deviations and width
                [mm], C_Pd and share of f²; the verdict, cost and solver in the note;
                with a work region, a "work region verdict" block (certified / fails /
                not proven, the proven bound, the worst pose found) and the verdict in the note
=============== ================================================================

Units: mm and rad inside; mm and the project's angle unit (° or rad) in the workbook.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from robotol.core.io.excel.schema import DELTA_DESIGN, Column
from robotol.core.io.excel.tables import Table, angle, flatten_document
from robotol.core.units import angle_symbol

if TYPE_CHECKING:
    from robotol.core.delta import DeltaCheck, DeltaRobot

DELTA_GEOMETRY = "Delta geometry"
DELTA_FEATURES = "Delta features"
DELTA_POSES = "Delta poses"

#: Feature kind of each item (robotol.core.delta.ITEM_KINDS, repeated so io imports no delta code).
_KIND_OF = {"radial_axis": "cylinder", "radial_bearing": "cylinder", "thrust_bearing": "plane",
            "ball": "sphere", "socket": "sphere", "link1_length": "dimensional",
            "link2_length": "dimensional"}


def delta_geometry_table(robot: DeltaRobot, unit: str = "deg") -> Table:
    """The Delta geometry sheet of a ``DeltaRobot``: ``quantity | value | unit`` rows (angles in ``unit``)."""
    region = getattr(robot, "work_region", None)
    rows: list[list[object]] = [
        ["robot", robot.name, ""],
        ["base radius L1", robot.L1, "mm"],
        ["upper arm L2", robot.L2, "mm"],
        ["lower arm L3", robot.L3, "mm"],
        ["platform radius L4", robot.L4, "mm"],
        ["motor angle theta min", angle(robot.theta_limits[0], unit), angle_symbol(unit)],
        ["motor angle theta max", angle(robot.theta_limits[1], unit), angle_symbol(unit)],
        ["accuracy f_max", robot.f_max, "mm"],
        ["tightest width t", robot.t_bounds[0], "mm"],
        ["loosest width t", robot.t_bounds[1], "mm"],
        ["sigma model", robot.model, ""],
        ["C_Pd setting pd", robot.cpd.pd, ""],
    ]
    if region is None:
        rows.append(["work region", "none given (the survey poses only)", ""])
    else:
        rows.append(["work region radius", "the whole workspace" if region.radius is None else region.radius,
                     "" if region.radius is None else "mm"])
        z = region.z_range
        for k, label in enumerate(("work region z low", "work region z high")):
            rows.append([label, "the workspace's" if z is None else z[k], "" if z is None else "mm"])
    columns = [Column("quantity", width=26), Column("value", width=18), Column("unit", width=8)]
    return Table(DELTA_GEOMETRY, columns, rows, angle_unit=unit,
                 note="Delta robot geometry (parallel paper Fig. 1); import reads the Delta sheet, not this.")


def delta_features_table(robot: DeltaRobot) -> Table:
    """The Delta features sheet: each toleranced feature with its kind, tolerance [mm] and C_Pd."""
    cpd = robot.c_pd()
    rows = []
    for f in robot.features:
        lower, upper = f.tolerance
        rows.append([f.item, f.kind, f.size, lower, upper, upper - lower,
                     cpd.get(f.item), f.length, f.width, f.axial_offset])
    columns = [Column("feature", width=16), Column("kind", width=12), Column("size", "length"),
               Column("lower", "length"), Column("upper", "length"), Column("width t", "length"),
               Column("C_Pd"), Column("length", "length"), Column("width", "length"),
               Column("axial offset", "length")]
    return Table(DELTA_FEATURES, columns, rows,
                 note="Toleranced features (parallel paper Table 1): deviations and width t in mm; C_Pd "
                      "converts t to the standard deviation of the deviation parameters (Eqs. 3-8).")


def delta_poses_table(robot: DeltaRobot, design: Mapping[str, Any] | None = None,
                      check: DeltaCheck | None = None) -> Table:
    """The Delta poses sheet: the survey poses [mm] and the σ check at each (1-based poses).

    ``check`` (a ``DeltaCheck`` of the robot as it stands) or, with a design document, its check
    gives per pose f under the governing model (which decides the verdict), f under the
    closed-loop model and the paper's Eq. 19 estimate (labelled so), the governing model and the
    verdict.
    """
    checked: list[Mapping[str, object]] = []
    if check is not None:
        checked = [{"f_governing": p.f_closed_loop if p.governing_model == "closed_loop" else p.f_centroid,
                    "f": {"centroid": p.f_centroid, "closed_loop": p.f_closed_loop},
                    "model": p.governing_model, "passed": p.passed} for p in check.poses]
    elif design is not None:
        checked = list((design.get("check") or {}).get("poses") or [])
        model = (design.get("check") or {}).get("model", design.get("model"))
        checked = [{**c, "model": c.get("model", model)} for c in checked]
    columns = [Column("pose", width=6, number_format="0"), Column("x", "length"), Column("y", "length"),
               Column("z", "length")]
    if checked:
        columns += [Column("f (governs)", "length", 14), Column("f closed loop", "length", 14),
                    Column("f Eq. 19 estimate", "length", 16), Column("governing model", width=16),
                    Column("verdict", width=8)]
    rows = []
    for k, xyz in enumerate(robot.poses):
        row: list[object] = [k + 1, *xyz]
        if k < len(checked):
            raw = checked[k].get("f")
            models: Mapping[str, object] = raw if isinstance(raw, Mapping) else {}
            passed = checked[k].get("passed")
            row += [checked[k].get("f_governing"), models.get("closed_loop"), models.get("centroid"),
                    _MODEL_NAMES.get(str(checked[k].get("model")), checked[k].get("model")),
                    None if passed is None else ("PASS" if passed else "FAIL")]
        rows.append(row)
    note = "Survey poses of the delta's tool centre point, mm (pose numbers from 1)"
    if checked:
        governing = {str(c.get("model")) for c in checked}
        failing = [str(k + 1) for k, c in enumerate(checked) if c.get("passed") is False]
        note += ("; f = |σ| at each pose (parallel paper Eq. 21) under each σ model, mm: the governing "
                 f"model ({', '.join(sorted(_MODEL_NAMES.get(g, g) for g in governing))}) decides the "
                 "verdict, the paper's Eq. 19 estimate is for comparison only. Verdict: "
                 + (f"FAIL at pose(s) {', '.join(failing)}" if failing else "PASS at every pose"))
    return Table(DELTA_POSES, columns, rows, note=note + ".")


#: How the workbook names the σ models.
_MODEL_NAMES = {"closed_loop": "closed loop", "centroid": "Eq. 19 estimate"}


def delta_design_table(doc: Mapping[str, Any]) -> Table:
    """The Delta design sheet of a ``DeltaDesignResult.to_dict()``: per item, with the verdict in the note."""
    check = doc.get("check") or {}
    tolerances = doc.get("tolerances") or {}
    widths = doc.get("widths") or {}
    cpd = doc.get("c_pd") or {}
    shares = doc.get("shares") or {}
    rows = []
    for item, pair in tolerances.items():
        rows.append([item, _KIND_OF.get(item, ""), pair[0], pair[1], widths.get(item, pair[1] - pair[0]),
                     cpd.get(item), shares.get(item)])
    passed = check.get("passed")
    verdict = "PASS" if passed else "FAIL"
    worst = check.get("worst_pose")
    solver = doc.get("solver") or {}
    note = (f"Delta robot tolerance design (parallel paper Eqs. 19-21). Verdict: {verdict}: largest f = "
            f"{_number(check.get('max_f'))} mm against f_max = {_number(check.get('f_max'))} mm"
            f"{'' if worst is None else f' at pose {int(worst) + 1}'} "
            f"(model {check.get('model', doc.get('model'))}); "
            f"cost {_number(doc.get('cost'))}; solver {solver.get('name', '')}: {solver.get('message', '')}. "
            "f at each pose: the Delta poses sheet.")
    region = doc.get("workspace") if isinstance(doc.get("workspace"), Mapping) else None
    if region is not None:
        note += f" Work region: {region.get('headline', region.get('verdict'))}"
        rows += [[None] * 7, *_region_rows(region)]
    # Below the items, the rest of the result as key | value rows (f per pose: the Delta poses sheet).
    summary = {k: v for k, v in doc.items() if k not in ("tolerances", "widths", "c_pd", "shares", "check")}
    summary["check"] = {k: v for k, v in check.items() if k not in ("poses", "worst_pose")}
    if worst is not None:
        summary["check"]["worst pose (from 1)"] = int(worst) + 1    # as the note and the poses sheet
    rows.append([None] * 7)
    rows += [[key, value] for key, _, value in flatten_document(summary)]
    columns = [Column("item", width=16), Column("kind", width=12), Column("lower", "length"),
               Column("upper", "length"), Column("width t", "length"), Column("C_Pd"),
               Column("share of f^2", number_format="0.0%")]
    return Table(DELTA_DESIGN, columns, rows, note=note)


#: The work region's verdict in words (not proven is never worded as a failure).
_REGION_WORDS = {"certified": "CERTIFIED", "fails": "FAILS", "undecided": "NOT PROVEN"}


def _region_rows(region: Mapping[str, Any]) -> list[list[object]]:
    """The "work region verdict" block: ``key | value | unit`` rows of the region's certificate."""
    cylinder = region.get("region") or {}
    z = cylinder.get("z_range") or [None, None]
    worst = region.get("worst") or {}
    xyz = worst.get("xyz") or [None, None, None]
    return [
        ["work region verdict", _REGION_WORDS.get(str(region.get("verdict")), region.get("verdict"))],
        ["work region radius", cylinder.get("radius"), "mm"],
        ["work region z low", z[0], "mm"],
        ["work region z high", z[1], "mm"],
        ["proven bound on f", region.get("upper_bound"), "mm"],
        ["f_max", region.get("f_max"), "mm"],
        ["worst pose found x", xyz[0], "mm"],
        ["worst pose found y", xyz[1], "mm"],
        ["worst pose found z", xyz[2], "mm"],
        ["worst f found", worst.get("f"), "mm"],
        ["cells examined", region.get("cells")],
        ["cell budget", region.get("budget")],
    ]


def _number(value: object) -> str:
    return f"{value:.6g}" if isinstance(value, (int, float)) and math.isfinite(value) else str(value)


#: What each readable sheet holds, for the Read me sheet.
DESCRIPTIONS = {
    DELTA_GEOMETRY: "delta geometry L1-L4 [mm], motor angle limits, f_max, work region",
    DELTA_FEATURES: "toleranced features: kind, size, deviations [mm], C_Pd",
    DELTA_POSES: "survey poses [mm] and, after a design, f at each [mm]",
    DELTA_DESIGN: "delta tolerance design (Eqs. 19-21): verdict, widths, C_Pd, shares of f^2",
}


def delta_tables(robot: DeltaRobot, design: Mapping[str, Any] | None, unit: str = "deg",
                 check: DeltaCheck | None = None) -> list[Table]:
    """The readable delta sheets, in order (the design sheet only with a design document).

    ``check`` (a ``DeltaCheck``) puts the verdict and f at each pose on the Delta poses sheet.
    """
    tables = [delta_geometry_table(robot, unit), delta_features_table(robot),
              delta_poses_table(robot, design, check)]
    if design is not None:
        tables.append(delta_design_table(design))
    return tables


__all__ = ["DELTA_FEATURES", "DELTA_GEOMETRY", "DELTA_POSES", "DESCRIPTIONS", "delta_design_table",
           "delta_features_table", "delta_geometry_table", "delta_poses_table", "delta_tables"]
