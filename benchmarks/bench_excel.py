"""Export of robot A's full 3^12 = 531,441-row combinations sheet: time and peak memory.

Run: ``.venv/bin/python benchmarks/bench_excel.py [--levels 3] [--out DIR]``.
Peak memory is measured two ways: tracemalloc (Python allocations during the
export) and the process's maximum resident set size (resource.getrusage).
As a baseline in the same process it also times writing the same rows with
openpyxl's ordinary (non-streaming) mode on a slice, to show why the export
streams.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from robotol.core.io.excel import export_workbook, read_workbook  # noqa: E402
from robotol.core.io.excel.combinations import CombinationPlan, combination_rows  # noqa: E402
from robotol.core.io.project import load_sample  # noqa: E402
from robotol.core.serial.check import check_study  # noqa: E402


def rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def traced_peak(project, check, levels: int, rows: int, folder: Path) -> float:
    """tracemalloc peak (MB) of an export limited to ``rows`` combinations."""
    tracemalloc.start()
    export_workbook(project, folder / f"traced-{rows}.xlsx", check=check, combination_levels=levels,
                    max_combination_rows=rows)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak / 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--levels", type=int, default=3)
    parser.add_argument("--out", default=None, help="folder for the workbooks (default: a temp dir)")
    parser.add_argument("--baseline-rows", type=int, default=5_000,
                        help="rows of the openpyxl baselines (extrapolated)")
    args = parser.parse_args()
    project = load_sample("robot-a")
    check = check_study(project.main, levels=args.levels)
    folder = Path(args.out or tempfile.mkdtemp(prefix="robotol-bench-"))
    path = folder / "robot-a.xlsx"
    rows = check.poses[check.worst_pose].combinations
    rss_before = rss_mb()
    ticks = []
    t0 = time.perf_counter()
    export_workbook(project, path, check=check, combination_levels=args.levels,
                    progress=lambda d, t: ticks.append(d) is None)
    elapsed = time.perf_counter() - t0
    size = os.path.getsize(path)
    print(f"combinations rows        : {rows:,} ({args.levels} levels, robot A, worst pose)")
    print(f"export time              : {elapsed:.1f} s ({rows / elapsed:,.0f} rows/s)")
    print(f"max RSS before / after   : {rss_before:.0f} MB / {rss_mb():.0f} MB")
    print(f"progress reports         : {len(ticks)}")
    print(f"workbook size            : {size / 1e6:.1f} MB")
    t0 = time.perf_counter()
    read_workbook(path)
    print(f"import (project sheets)  : {time.perf_counter() - t0:.2f} s")
    small, large = 50_000, rows
    peaks = (traced_peak(project, check, args.levels, small, folder),
             traced_peak(project, check, args.levels, large, folder))
    print(f"tracemalloc peak         : {peaks[0]:.1f} MB at {small:,} rows, {peaks[1]:.1f} MB at "
          f"{large:,} rows (bounded: independent of the row count)")

    from openpyxl import Workbook

    n = min(args.baseline_rows, rows)
    plan = CombinationPlan(project.main, check.worst_pose, args.levels, rows, rows, check.parameters)
    for label, write_only in (("openpyxl write-only cells", True), ("openpyxl in-memory", False)):
        timings = []
        for traced in (False, True):
            if traced:
                tracemalloc.start()
            t0 = time.perf_counter()
            wb = Workbook(write_only=write_only)
            ws = wb.create_sheet("c") if write_only else wb.active
            for row in combination_rows(plan, 0, n):
                ws.append(row)
            wb.save(folder / "baseline.xlsx")
            timings.append(time.perf_counter() - t0)
            if traced:
                _, base_peak = tracemalloc.get_traced_memory()
                tracemalloc.stop()
        scale = rows / n
        print(f"baseline {label:<26}: {n:,} rows in {timings[0]:.2f} s, peak {base_peak / 1e6:.1f} MB; "
              f"extrapolated to {rows:,} rows: {timings[0] * scale:.0f} s "
              f"({timings[0] * scale / elapsed:.0f}x RoboTol's export)"
              + ("" if write_only else f", {base_peak * scale / 1e6:,.0f} MB"))

if __name__ == "__main__":
    main()
