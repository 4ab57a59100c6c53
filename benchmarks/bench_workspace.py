"""Benchmark of the workspace verification (issue 8) on robot A.

Prints the screen's throughput (poses per second, with the triangle bound only
and with the linear corner maximum), the time of a full workspace
verification (``find_worst_pose``: screen, exact checks at the candidates,
local search, final exact check) and the time exact checks at the same number
of poses would take, extrapolated from a measured subset, as ratios.

Run: ``.venv/bin/python benchmarks/bench_workspace.py [--samples N] [--subset K]``.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from robotol.core.io.project import load_project
from robotol.core.model import RobotStudy, Tolerance
from robotol.core.serial.check import scan_pose
from robotol.core.workspace.search import find_worst_pose

# Serial paper Table 11 (§VI.IV, after auto-fix); joint tolerances as Table 2.
TABLE_11 = {"d1": 0.100, "a1": 0.100, "a2": 0.096, "a3": 0.104, "d4": 0.100, "d6": 0.382}


def timed(fn):
    start = time.perf_counter()
    value = fn()
    return value, time.perf_counter() - start


def screen_only(study: RobotStudy, samples: int, bound: str) -> float:
    """Seconds of the screen alone (one candidate, no local search)."""
    _, seconds = timed(lambda: find_worst_pose(study, samples=samples, candidates=1, refine=0,
                                               include_survey=False, levels=2, bound=bound))
    return seconds


def exact_seconds_per_pose(study: RobotStudy, subset: int, levels: int) -> float:
    rng = np.random.default_rng(1)
    lower = [j.qrange[0] for j in study.robot.joints]
    upper = [j.qrange[1] for j in study.robot.joints]
    poses = rng.uniform(lower, upper, (subset, study.robot.dof))
    _, seconds = timed(lambda: [scan_pose(study.robot, q, study.radius, levels=levels) for q in poses])
    return seconds / subset


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=100_000)
    parser.add_argument("--subset", type=int, default=200, help="exact checks measured to extrapolate")
    args = parser.parse_args()

    table2 = load_project("sample:robot-a").main
    table11 = table2.with_robot(table2.robot.with_tolerances(
        {p: Tolerance.symmetric(h) for p, h in TABLE_11.items()}))
    n = args.samples
    print(f"Robot A, {len(table2.robot.tolerances())} toleranced parameters, r = {table2.radius:g} mm, "
          f"{n:,} poses screened")

    print("\nScreen throughput (poses per second)")
    for name, study in (("Table 2", table2), ("Table 11", table11)):
        triangle = screen_only(study, n, "worst_case")
        corner = screen_only(study, n, "corner_max")
        print(f"  {name:<9} triangle bound {n / triangle:>10,.0f}/s   corner max (where needed) "
              f"{n / corner:>10,.0f}/s")

    for levels in (3, 2):
        per_pose = exact_seconds_per_pose(table2, args.subset, levels)
        print(f"\nExact check, {levels} levels ({levels ** 12:,} combinations per pose): "
              f"{1e3 * per_pose:.3f} ms per pose (measured at {args.subset} poses)")
        for name, study in (("Table 2", table2), ("Table 11", table11)):
            result, seconds = timed(lambda s=study, lv=levels: find_worst_pose(s, samples=n, levels=lv))
            exact_total = per_pose * n
            print(f"  {name:<9} workspace verification {seconds:6.2f} s "
                  f"(worst {result.max_distance:.6f} mm, {result.exceeding:,} of {n:,} exceed r "
                  f"linearly, {result.evaluations} local-search checks); exact checks at {n:,} poses "
                  f"≈ {exact_total:7.1f} s; ratio {exact_total / seconds:5.1f}x")
            q = ", ".join(f"{math.degrees(v):.2f}" for v in result.worst_q)
            print(f"            worst pose [deg] ({q}), passed: {result.passed}")


if __name__ == "__main__":
    main()
