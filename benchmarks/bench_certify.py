"""Benchmark of the workspace certificate (issue 16 item 3) on robot A, r = 1 mm.

Prints the branch and bound's throughput (boxes per second), robot A's verdicts with
Table 2's tolerances (the sample's) and Table 11's, and the ratio of the certificate's
time to the plain grid screen (``find_worst_pose`` with its defaults) in the same run.

Run: ``.venv/bin/python benchmarks/bench_certify.py [--budget N]``.
"""

from __future__ import annotations

import argparse
import time

from robotol.core.io.project import load_project
from robotol.core.model import RobotStudy, Tolerance
from robotol.core.workspace.certificate import certify_workspace
from robotol.core.workspace.search import find_worst_pose

# Serial paper Table 11 (§VI.IV, after auto-fix); joint tolerances as Table 2.
TABLE_11 = {"d1": 0.100, "a1": 0.100, "a2": 0.096, "a3": 0.104, "d4": 0.100, "d6": 0.382}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--budget", type=int, default=400_000, help="most boxes per certificate")
    args = parser.parse_args()
    study = load_project("sample:robot-a").main
    table11 = study.robot.with_tolerances({p: Tolerance.symmetric(h) for p, h in TABLE_11.items()})
    for name, robot in (("Table 2", study.robot), ("Table 11", table11)):
        start = time.perf_counter()
        screen = find_worst_pose(RobotStudy(robot, study.radius))
        screen_s = time.perf_counter() - start
        cert = certify_workspace(robot, study.radius, budget=args.budget)
        bound = "-" if cert.upper_bound is None else f"{cert.upper_bound:.6f} mm"
        rate = cert.boxes_examined / cert.seconds if cert.seconds else float("nan")
        print(f"{name}: {cert.verdict.upper()}  upper bound {bound}  worst {cert.worst.max_distance:.6f} mm"
              f" at q = {tuple(round(v, 4) for v in cert.worst.q)}")
        print(f"  {cert.boxes_examined:,} boxes ({cert.boxes_left:,} left, {rate:,.0f} boxes/s), "
              f"{cert.seconds:.1f} s; fixed joints {cert.fixed_joints}; rho2 {cert.rho2:.6f} mm; "
              f"{cert.reason}")
        print(f"  grid screen (find_worst_pose, 10^5 poses): worst {screen.max_distance:.6f} mm in "
              f"{screen_s:.1f} s; certificate / screen = {cert.seconds / screen_s:.1f}x")


if __name__ == "__main__":
    main()
