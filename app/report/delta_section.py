"""The section of a delta robot: geometry, requirement, design working, tolerances, σ check, plots.

:func:`delta_section` runs the parallel-link paper's numerics — optionally the
cost-minimal design of Eqs. 20–21 (:func:`robotol.core.delta.design_tolerances`),
then the σ check of Eqs. 19 and 21 at every survey pose
(:func:`robotol.core.delta.check_design`) — and turns them into blocks, one
named step per subsection. In workspace scope (a ``work_region`` given) the design is the
region design (:func:`robotol.core.delta.work_region.design_over_region`) and the section
states the region and its certificate (:func:`robotol.core.delta.region_certificate.certify_region`):
CERTIFIED, FAILS or NOT PROVEN (never coloured as a failure). Units: mm (widths t in µm in the
tables).
"""

from __future__ import annotations

import math

import numpy as np

from robotol.app.report.blocks import Block, Heading, PageBreak, Paragraph, Table
from robotol.app.report.cells import fmt, fmt_dev, iso286_grade_text
from robotol.app.report.charts import delta_plots
from robotol.app.report.options import ReportOptions
from robotol.app.report.scope import scope_phrase
from robotol.core.delta import (
    ITEMS,
    DeltaCheck,
    DeltaDesignResult,
    DeltaRobot,
    PoseCheck,
    check_design,
    design_tolerances,
)
from robotol.core.delta.design import MODEL_LABELS
from robotol.core.delta.design import cost as delta_cost
from robotol.core.delta.region_certificate import RegionCertificate, certify_region
from robotol.core.delta.work_region import DeltaRegionDesign, design_over_region
from robotol.core.progress import ProgressCallback, report, wrap_progress

__all__ = ["delta_section", "governing_verdict", "reference_model_note", "region_blocks"]


def delta_section(delta: DeltaRobot, options: ReportOptions, progress: ProgressCallback | None,
                  scope: str | None = None) -> tuple[list[Block], dict[str, object]]:
    """The section of the project's delta robot and its summary record.

    ``scope`` is the setting (``"survey"``, ``"workspace"`` or None: automatic, workspace when
    the robot has a work region).
    """
    from robotol.core.workspace.scope import resolve_scope

    in_region = resolve_scope(options.scope or scope, delta=delta) == "workspace"
    blocks: list[Block] = [PageBreak(), Heading(f"Delta robot {delta.name}")]
    blocks += _robot_blocks(delta)
    blocks += _requirement_blocks(delta)
    original = delta
    design = None
    region: DeltaRegionDesign | None = None
    if options.allocate and in_region:
        region = design_over_region(delta, progress=wrap_progress(progress, 0.0, 0.6))
        design = region.design
        delta = region.robot
        blocks += _design_blocks(original, design)
    elif options.allocate:
        design = design_tolerances(delta, progress=wrap_progress(progress, 0.0, 0.6))
        delta = design.robot
        blocks += _design_blocks(original, design)
    check = check_design(delta, progress=wrap_progress(progress, 0.6, 0.8))
    certificate = None
    if in_region:
        certificate = region.certificate if region is not None else \
            certify_region(delta, progress=wrap_progress(progress, 0.8, 0.95))
    blocks += _tolerance_blocks(delta, original if design is not None else None)
    blocks += _verification_blocks(check)
    if certificate is not None:
        blocks += region_blocks(certificate, region)
    blocks += _drawing_blocks(delta)
    if options.plots:
        blocks += delta_plots(original, delta, check, design.shares if design is not None else None,
                              ITEMS)
    report(progress, 1, 1)
    record = _delta_record(delta, check, designed=design is not None)
    if certificate is not None:
        record.update(_region_record(check, certificate))
    return blocks, record


def region_blocks(certificate: RegionCertificate, region: DeltaRegionDesign | None = None) -> list[Block]:
    """The work region (cylinder ∩ θ-limited workspace) and its certificate's verdict."""
    radius, zlo, zhi = certificate.cylinder
    style = {"certified": "pass", "fails": "fail"}.get(certificate.verdict, "note")
    rows = [("radius R", f"{radius:g} mm"), ("heights z", f"{zlo:g} … {zhi:g} mm"),
            ("cells examined", f"{certificate.cells:,} of {certificate.budget:,}"),
            ("proven bound on f", "—" if certificate.gap is None and certificate.verdict != "certified"
             else f"{certificate.upper_bound:.5f} mm"),
            ("worst pose found", "(" + ", ".join(f"{v:.1f}" for v in certificate.worst_xyz)
             + f") mm, f = {certificate.worst_f:.5f} mm ({certificate.worst_feature})")]
    blocks: list[Block] = [
        Heading("Verification over the work region", 2),
        Paragraph("The work region is the cylinder below, within the active-angle range. Its "
                  "certificate bounds f (Eq. 21) on every cell of a branch and bound over the "
                  "cylinder (interval arithmetic, mean-value form) and searches every cell, the "
                  "side, both discs and both rims for the largest f; the verdict depends on the "
                  "inputs and the budget of cells only."),
        Table(("quantity", "value"), tuple(rows), caption="The work region and its certificate.",
              align="ll"),
        Paragraph(certificate.headline(), style),
    ]
    if region is not None:
        blocks.append(Paragraph(
            f"Region design: {len(region.added_poses)} poses of the region added to the survey poses "
            f"in {len(region.rounds)} rounds, designed to f_max (1 − {region.margin:g}); "
            f"{region.reason}.", "note"))
    return blocks


def _region_record(check: DeltaCheck, certificate: RegionCertificate) -> dict[str, object]:
    """The summary keys of the work region: verdict, scope and what was achieved."""
    verdict = ("fail" if not check.passed or certificate.verdict == "fails" else
               "pass" if certificate.verdict == "certified" else "not proven")
    achieved = (f"max f {certificate.upper_bound:.4f} mm (proven)" if certificate.verdict == "certified"
                else f"max f found {certificate.worst_f:.4f} mm")
    return {"passed": verdict == "pass", "verdict": verdict, "scope": "over the work region",
            "achieved": achieved, "workspace": certificate.to_dict()}


def _robot_blocks(delta: DeltaRobot) -> list[Block]:
    geometry = Table(
        ("quantity", "value"),
        (("L1 base radius", f"{delta.L1:g} mm"), ("L2 active link", f"{delta.L2:g} mm"),
         ("L3 passive link", f"{delta.L3:g} mm"), ("L4 platform radius", f"{delta.L4:g} mm"),
         ("active angle range", f"{math.degrees(delta.theta_limits[0]):.1f} … "
                                f"{math.degrees(delta.theta_limits[1]):.1f}°"),
         ("defective rate P_d", f"{delta.cpd.pd:g}"),
         ("σ model of the design", delta.model.replace("_", " "))),
        caption="Geometry (parallel-link paper Fig. 5) and settings.", align="ll")
    blocks: list[Block] = [Heading("The robot", 2)]
    if delta.description:
        blocks.append(Paragraph(delta.description))
    blocks.append(geometry)
    return blocks


def _requirement_blocks(delta: DeltaRobot) -> list[Block]:
    poses = Table(("pose", "x [mm]", "y [mm]", "z [mm]"),
                  tuple((str(k), fmt(x, 2, fixed=True), fmt(y, 2, fixed=True), fmt(z, 2, fixed=True))
                        for k, (x, y, z) in enumerate(delta.poses, start=1)),
                  caption="Survey poses of the tool centre point.")
    return [Heading("The requirement", 2),
            Paragraph(f"At every survey pose the end-effector's positional standard deviation "
                      f"f = |σ_XE| (Eq. 21) must not exceed f_max = {delta.f_max:g} mm, with each "
                      f"feature's deviations taken as σ = δmax / C_Pd (Eqs. 1–8) for a defective "
                      f"rate P_d = {delta.cpd.pd:g}."),
            poses]


def _design_blocks(original: DeltaRobot, design: DeltaDesignResult) -> list[Block]:
    """The cost-minimal design's working (Eqs. 20–21) and each item's share of f² (Fig. 8)."""
    delta = design.robot
    active = ", ".join(str(p + 1) for p in design.active_poses) or "none"
    bounds = ", ".join(f"{k} ({v})" for k, v in design.active_bounds.items()) or "none"
    return [
        Heading("Design working", 2),
        Paragraph(f"Cost-minimal widths of Eqs. 20–21 (min Σ r_i^0.34 / t_i subject to f ≤ f_max "
                  f"at every pose, {delta.t_bounds[0]:g} ≤ t ≤ {delta.t_bounds[1]:g} mm), solved by "
                  f"{design.solver.upper()} in {design.iterations} iterations "
                  f"({'converged' if design.success else 'NOT converged: ' + design.message}). "
                  f"Cost {delta_cost(original.sizes, original.widths):.5g} → {design.cost:.5g}. "
                  f"Binding poses: {active}; widths at a bound: {bounds}.",
                  "pass" if design.success else "fail"),
        Table(("item", "share of f² [%]"),
              tuple((item, f"{100 * design.shares[item]:.1f}") for item in ITEMS),
              caption=f"Each item's share of f² at pose {design.share_pose + 1}, the most "
                      "loaded one (the paper's Fig. 8 as numbers).", align="lr"),
    ]


def _tolerance_blocks(delta: DeltaRobot, original: DeltaRobot | None) -> list[Block]:
    """The seven items' final tolerances, C_Pd, ISO 286 grade and cost (and the widths before a design)."""
    c_pd = delta.c_pd()
    rows = []
    for feature in delta.features:
        item_cost = delta_cost(np.array([feature.size]), np.array([feature.width_t]))
        row: tuple[str, ...] = (
               feature.item, feature.kind, f"{feature.size:g}", fmt_dev(feature.tolerance[0]),
               fmt_dev(feature.tolerance[1]), f"{feature.width_t * 1e3:.2f}",
               f"{c_pd[feature.item]:.4g}",
               iso286_grade_text(feature.width_t / 2, feature.size, with_width=False),
               f"{item_cost:.4g}")
        if original is not None:
            lower, upper = original.tolerances[feature.item]
            row = row[:3] + (f"±{(upper - lower) / 2:g}",) + row[3:]
        rows.append(row)
    columns = ["item", "feature", "size [mm]", "lower [mm]", "upper [mm]", "t [µm]", "C_Pd",
               "ISO 286", "cost r^0.34/t"]
    if original is not None:
        columns.insert(3, "before [mm]")
    total = delta_cost(delta.sizes, delta.widths)
    return [Heading("Final tolerances", 2),
            Paragraph(f"Seven toleranced items (the paper's Table 2); cost g = Σ r_i^0.34 / t_i = "
                      f"{total:.5g} (Eq. 20). ISO 286: the loosest IT grade whose width fits t."),
            Table(tuple(columns), tuple(rows), caption="Tolerances to manufacture to.",
                  align="ll" + "r" * (len(columns) - 4) + "lr")]


def governing_verdict(check: DeltaCheck) -> str:
    """``"PASS by the closed-loop σ model (governs)"``: the verdict and the model deciding it."""
    return (f"{'PASS' if check.passed else 'FAIL'} by the "
            f"{MODEL_LABELS[check.governing_model]} (governs)")


def reference_model_note(check: DeltaCheck) -> str:
    """The σ model that does not decide the verdict, labelled so, with the ratio of its largest f to
    the governing largest f, e.g. ``"paper's Eq. 19 estimate — not used for the verdict, ratio 1.15"``."""
    other = "centroid" if check.governing_model == "closed_loop" else "closed_loop"
    other_max = max((_other_f(p, other) for p in check.poses), default=0.0)
    ratio = f", ratio {other_max / check.max_f:.2f}" if check.max_f > 0 else ""
    return f"{MODEL_LABELS[other]} — not used for the verdict{ratio}"


def _other_f(pose: PoseCheck, model: str) -> float:
    return pose.f_centroid if model == "centroid" else pose.f_closed_loop


def _verification_blocks(check: DeltaCheck) -> list[Block]:
    """The σ check's verdict (its governing model named), σ and f of both models at every pose."""
    other = "centroid" if check.governing_model == "closed_loop" else "closed_loop"
    rows = []
    for k, p in enumerate(check.poses, start=1):
        sigma = p.sigma_closed_loop if check.governing_model == "closed_loop" else p.sigma_centroid
        ratio = _other_f(p, other) / p.f if p.f > 0 else math.nan
        rows.append((str(k), *(f"{v:.5f}" for v in sigma), f"{p.f:.5f}", f"{_other_f(p, other):.5f}",
                     fmt(ratio, 2, fixed=True), "pass" if p.passed else "FAIL"))
    worst = check.worst_pose
    verdict = (f"{governing_verdict(check)} — the largest f is {check.max_f:.5f} mm at pose "
               f"{worst + 1} against f_max = {check.f_max:g} mm, {scope_phrase(len(check.poses))}.")
    other_worst = max(range(len(check.poses)), key=lambda k: _other_f(check.poses[k], other),
                      default=0)
    other_max = _other_f(check.poses[other_worst], other) if check.poses else 0.0
    note = (f"For comparison only: {reference_model_note(check)} (its largest f over the "
            f"governing one): {other_max:.5f} mm at pose {other_worst + 1}"
            + (f", {'above' if other_max > check.f_max else 'within'} f_max." if check.poses else "."))
    governing = MODEL_LABELS[check.governing_model]
    other_short = "Eq. 19" if other == "centroid" else "closed loop"
    return [Heading(f"Verification {scope_phrase(len(check.poses))}", 2),
            Paragraph(verdict, "pass" if check.passed else "fail"),
            Paragraph(note, "note"),
            Table(("pose", "σx [mm]", "σy [mm]", "σz [mm]", "f (governs) [mm]",
                   f"f {other_short}, not used [mm]", f"ratio {other_short} / governing",
                   "verdict"), tuple(rows),
                  caption=f"σ and f of the {governing}, which decides the verdict; f of the "
                          f"{MODEL_LABELS[other]} for comparison only.", align="lrrrrrrl")]


#: Drawing values of the delta's items: half-widths rounded down to 0.1 µm, mm.
DRAWING_STEP = 1e-4


def _drawing_blocks(delta: DeltaRobot) -> list[Block]:
    """The items' tolerances as they go on the drawing (±t/2 rounded down to 0.1 µm, with the ISO 286
    grade of the rounded width) and the σ check of exactly those values."""
    halves = np.floor(delta.widths / 2 / DRAWING_STEP + 1e-9) * DRAWING_STEP
    rounded = delta.with_tolerances(2 * halves)
    check = check_design(rounded)
    rows = tuple((f.item, f"{f.size:g}", f"±{h:.4f}", f"{2e3 * h:.1f}",
                  iso286_grade_text(h, f.size, with_width=False))
                 for f, h in zip(delta.features, halves, strict=True))
    return [Heading("Values for the drawing", 2),
            Paragraph(f"Each half-width t/2 rounded down to {DRAWING_STEP * 1e3:g} µm; the ISO 286 "
                      "column is the loosest grade whose width fits the rounded t."),
            Table(("item", "size [mm]", "tolerance [mm]", "t [µm]", "ISO 286"), rows,
                  caption="Drawing tolerances.", align="lrrrl"),
            Paragraph(f"The same σ check of exactly these values: {governing_verdict(check)}, largest "
                      f"f {check.max_f:.5f} mm against f_max = {check.f_max:g} mm, "
                      f"{scope_phrase(len(check.poses))}.", "pass" if check.passed else "fail")]


def _delta_record(delta: DeltaRobot, check: DeltaCheck, *, designed: bool) -> dict[str, object]:
    """The summary row of the delta robot (JSON-ready)."""
    return {
        "name": delta.name, "kind": "delta", "passed": check.passed,
        "requirement": f"f_max = {check.f_max:g} mm", "achieved": f"max f {check.max_f:.4f} mm",
        "f_max": check.f_max, "f": check.f, "governing_model": check.governing_model,
        "scope": scope_phrase(len(check.poses)),
        "check": check.to_dict(), "cost": delta_cost(delta.sizes, delta.widths),
        "tolerances": {f.item: list(f.tolerance) for f in delta.features},
        "designed": designed,
    }
