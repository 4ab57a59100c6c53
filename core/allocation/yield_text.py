"""The text of an allocation to a yield target (issue 28), shared by the CLI and the window.

``robotol allocate --yield`` prints it; Run → Allocate for a yield target… shows it. Angles in the
project's unit, lengths in mm.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from robotol.core import units
from robotol.core.model import SerialRobot, Tolerance, is_angular

if TYPE_CHECKING:
    from robotol.core.allocation.yield_allocation import WorkspaceYieldResult, YieldAllocationResult

#: What the yield means, printed with every yield (text and report).
ASSUMPTIONS = ("deviations independent (no correlations); the yield is the predicted fraction of "
               "robots built with these laws whose tool point lies inside r (and within the orientation "
               "limit) at each pose, not a guarantee for any single robot")


def _tolerance(robot: SerialRobot, pid: str, tol: Tolerance, angle_unit: str) -> str:
    return units.tolerance_text(tol.lower, tol.upper, is_angular(robot, pid), angle_unit, with_unit=True)


def format_yield_report(result: YieldAllocationResult, angle_unit: str = "deg") -> str:
    """The yield allocation as text: tolerances beside the worst case's, the poses, the worst case."""
    study, robot = result.study, result.study.robot
    wc = result.worst_case
    lines = [f"Robot {robot.name}: allocation to a yield of {result.target:.6g} at every survey pose, "
             f"r = {study.radius:g} mm", f"Distributions: {result.statistics.label()}",
             f"Assumptions: {ASSUMPTIONS}", "",
             f"{'param':<7} {'yield target':>20} {'worst case':>20}"]
    for pid, tol in result.tolerances.items():
        other = wc.tolerances.get(pid)
        lines.append(f"{pid:<7} {_tolerance(robot, pid, tol, angle_unit):>20} "
                     f"{_tolerance(robot, pid, other, angle_unit) if other else '-':>20}")
    lines += ["", f"{'pose':>4} {'yield':>10} {'95 % interval':>25} {'samples':>9} {'method':>19} "
                  f"{'fast est.':>10}"]
    for k, p in enumerate(result.verification.poses, start=1):
        low, high = p.interval
        lines.append(f"{k:>4} {p.yield_:>10.6f} {f'[{low:.6f}, {high:.6f}]':>25} {p.samples:>9,} "
                     f"{p.method:>19} {1 - p.fast_estimate:>10.6f}")
    check = result.check
    beyond = check.max_distance - study.radius
    lines += [
        "",
        f"Verification: independent Monte Carlo (new seeds), {result.verification.samples:,} robots in all; "
        f"lowest yield {result.verification.min_yield:.6f} at pose {result.verification.worst_pose + 1}: "
        + {"verified": "the target is met (whole interval above it)",
           "consistent": "consistent with the target (the interval reaches it)",
           "below": "BELOW the target"}[result.verdict],
        f"Exact worst case of this set: {check.max_distance:.6f} mm at pose {check.worst_pose + 1} "
        + (f"({beyond:.6f} mm outside r; {check.outside:,} of {check.combinations:,} combinations outside)"
           if beyond > 0 else "(inside r: the set also passes the worst case)"),
        f"Cost: {result.cost:.6g} (worst-case allocation {wc.cost:.6g}; saving {result.saving:.1f} %)",
    ]
    lines += [f"note: {n}" for n in result.notes]
    return "\n".join(lines)


def format_workspace_yield(workspace: WorkspaceYieldResult) -> str:
    """The yield at the worst poses the workspace search found."""
    lines = ["", f"Workspace: yield at the {len(workspace.workspace.poses)} worst poses found over the joint "
                 f"ranges (after {workspace.rounds} allocation round(s), {len(workspace.added)} pose(s) "
                 "added)"]
    for p in workspace.workspace.poses:
        low, high = p.interval
        lines.append(f"  q = [{', '.join(f'{v:.4f}' for v in p.q)}]: {p.yield_:.6f} [{low:.6f}, {high:.6f}]")
    lines.append(f"Verdict (survey poses and workspace): {workspace.verdict}")
    return "\n".join(lines)
