"""Benchmark of the allocation to a yield target (issue 28) on robot A, r = 1 mm.

Robot A with Table 2's cost model (the sample's settings: k = 0.34, joint tolerances on the
encoder resolutions 2π/16000, 2π/20000, 2π/131072), survey scope, at Y = 0.9973 and
Y = 0.99994 for normal (±3σ) and uniform laws: the cost against the worst-case allocation and
the saving, the verification (robots per pose, method, lowest yield and its interval), the
statistical set's exact worst case, and the times of each phase against the worst-case
allocation run in the same process. The ratio of importance sampling's interval width to plain
Monte Carlo's at the same number of robots is printed for the 0.99994 case.

Run: ``.venv/bin/python -m benchmarks.bench_yield [--samples N]``.
"""

from __future__ import annotations

import argparse
import time

from robotol.core.allocation.first_allocation import allocate
from robotol.core.allocation.yield_allocation import allocate_for_yield
from robotol.core.distributions import StatisticalSettings, ToleranceDistribution
from robotol.core.io.project import load_project
from robotol.core.serial.yield_analysis import pose_yield


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=int, default=200_000, help="verification robots per pose")
    args = parser.parse_args()
    project = load_project("sample:robot-a")
    study, settings = project.main, project.allocation
    start = time.perf_counter()
    worst_case = allocate(study, settings)
    wc_s = time.perf_counter() - start
    print(f"worst-case allocation: cost {worst_case.cost:.2f}, "
          f"exact worst {worst_case.check.max_distance:.4f} mm, "
          f"{wc_s:.2f} s")
    for shape in ("normal", "uniform"):
        stats = StatisticalSettings().with_everywhere(ToleranceDistribution(shape))
        for target in (0.9973, 0.99994):
            start = time.perf_counter()
            result = allocate_for_yield(study, settings, stats, target, samples=args.samples,
                                        worst_case=worst_case)
            seconds = time.perf_counter() - start
            v = result.verification
            worst = v.poses[v.worst_pose]
            low, high = worst.interval
            links = {p: t.half_width for p, t in result.tolerances.items() if not p.startswith("q")}
            print(f"{shape:>7} Y={target}: cost {result.cost:.2f} vs {worst_case.cost:.2f} "
                  f"(saving {result.saving:.1f} %), {result.verdict}; lowest yield {worst.yield_:.6f} "
                  f"[{low:.6f}, {high:.6f}] at pose {v.worst_pose + 1} ({worst.method}, {worst.samples:,} "
                  f"robots + {worst.pilot_samples:,} pilot; {v.samples:,} in all); exact worst case "
                  f"{result.check.max_distance:.4f} mm; {len(result.calibration)} calibration rounds; "
                  f"{seconds:.1f} s ({seconds / wc_s:.1f}x the worst-case allocation)")
            print("         link half-widths [mm]: " + ", ".join(f"{p} {h:.3f}" for p, h in links.items()))
            if target == 0.99994:
                robot, q = result.study.robot, worst.q
                plain = pose_yield(robot, q, study.radius, stats, samples=args.samples, seed=99,
                                   method="monte carlo")
                weighted = pose_yield(robot, q, study.radius, stats, samples=args.samples, seed=99,
                                      method="importance sampling")
                width = lambda r: r.outside_interval[1] - r.outside_interval[0]  # noqa: E731
                ratio = width(plain) / width(weighted)
                print(f"         at pose {v.worst_pose + 1}: plain Monte Carlo {plain.failing} of "
                      f"{plain.samples:,} outside, interval width {width(plain):.2e}; importance sampling "
                      f"{width(weighted):.2e} ({ratio:.1f}x narrower, ≈{ratio**2:.0f}x fewer robots for the "
                      "same width)")


if __name__ == "__main__":
    main()
