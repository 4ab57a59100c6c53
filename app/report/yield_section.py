"""The report's "Statistical yield" section (issue 28): the yield of a robot's tolerances.

Shown for every serial robot when the project sets a yield target
(``project.statistics.target``): the predicted fraction of robots inside r at each survey pose
by Monte Carlo through exact kinematics (:func:`robotol.core.serial.yield_analysis.study_yield`,
importance sampling for small fractions), with its 95 % interval, the robots simulated and the
method, and the assumptions the yield rests on. It does not change the report's worst-case
verdict; it is stated beside it.
"""

from __future__ import annotations

from robotol.app.report.blocks import Block, Heading, Paragraph, Table
from robotol.core.model import Project, RobotStudy
from robotol.core.progress import ProgressCallback
from robotol.core.serial.yield_analysis import YieldStudy, study_yield, toleranced

__all__ = ["YIELD_ASSUMPTIONS", "yield_section"]

#: Robots per pose the report simulates.
REPORT_SAMPLES = 100_000
#: The report's seed (fixed: the same project gives the same report).
REPORT_SEED = 28

YIELD_ASSUMPTIONS = (
    "Every toleranced parameter deviates independently of every other (no correlations are modelled).",
    "Each deviation follows the law stated (a normal law is not truncated at the tolerance band: a "
    "process without full inspection makes parts outside it; rejecting them could only raise the yield).",
    "The yield at a pose is the predicted fraction of robots built with these laws whose tool point lies "
    "inside r (and within the orientation limit, if one is set); it is an estimate with the interval "
    "given, not a guarantee for any single robot, and it says nothing about the poses not listed.",
    "Rigid links and joints, as for every verdict of this report; no wear, load or thermal effects.",
)


def yield_section(project: Project, study: RobotStudy,
                  progress: ProgressCallback | None = None) -> tuple[list[Block], dict[str, object] | None]:
    """The section's blocks and a JSON-ready record (None when the project sets no target)."""
    target = project.statistics.target
    if target is None or not study.poses or not toleranced(study.robot):
        return [], None
    result = study_yield(study, project.statistics, samples=REPORT_SAMPLES, seed=REPORT_SEED,
                         progress=progress)
    return _blocks(result, target, project), _record(result, target)


def _blocks(result: YieldStudy, target: float, project: Project) -> list[Block]:
    rows = []
    for k, p in enumerate(result.poses, start=1):
        low, high = p.interval
        rows.append((str(k), f"{p.yield_:.6f}", f"[{low:.6f}, {high:.6f}]", f"{p.samples:,}", p.method,
                     p.meets(target)))
    verdict = result.meets(target)
    words = {"verified": "meets the target at every survey pose (whole interval above it)",
             "consistent": "is consistent with the target (every interval reaches it)",
             "below": "is BELOW the target at some pose"}[verdict]
    return [
        Heading(f"Statistical yield of {result.robot}", 2),
        Paragraph(f"Target yield {target:.6g}; laws: {project.statistics.label()}. The predicted yield "
                  f"{words}; lowest {result.min_yield:.6f} at pose {result.worst_pose + 1}.",
                  "pass" if verdict == "verified" else "note" if verdict == "consistent" else "fail"),
        Table(("pose", "yield", "95 % interval", "robots", "method", "against the target"), tuple(rows),
              caption="Monte Carlo through exact forward kinematics; importance sampling (defensive "
                      "mixture, weights ≤ 10) where the fraction outside is small.", align="rrrrll"),
        Paragraph("Assumptions: " + " ".join(YIELD_ASSUMPTIONS), "note"),
    ]


def _record(result: YieldStudy, target: float) -> dict[str, object]:
    return {"target": target, "distribution": result.distribution, "verdict": result.meets(target),
            "min_predicted": result.min_yield, "poses": [p.to_dict() for p in result.poses]}
