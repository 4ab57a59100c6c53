"""Speed of the exact combination check: robot A, 3^12 = 531,441 combinations at one pose.

Prints, from one run on this machine: the meet-in-the-middle engine, the naive
baseline (every combination's chain of 4×4 products, batched in numpy), a
per-case loop (extrapolated from a subset), their ratios, and the peak memory
of the fast scan. Run: ``.venv/bin/python -m benchmarks.bench_check``.
"""

from __future__ import annotations

import resource
import time
import tracemalloc

import numpy as np

from robotol.core.io.project import load_sample
from robotol.core.serial.check import combination_grid, scan_pose
from robotol.core.serial.kinematics import tool_position


def best_of(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def naive_batched(robot, q, grid) -> np.ndarray:
    """Every combination's full chain of 4×4 products, batched over combinations."""
    dev = grid.deviations(np.arange(grid.count))
    columns = {pid: dev[:, k] for k, pid in enumerate(grid.parameters)}
    points = tool_position(robot, np.broadcast_to(q, (grid.count, robot.dof)), columns)
    return np.linalg.norm(points - tool_position(robot, q), axis=1)


def main() -> None:
    study = load_sample("robot-a").main
    robot, q = study.robot, study.poses[0]
    grid = combination_grid(robot, 3)

    fast = best_of(lambda: scan_pose(robot, q, 1.0, levels=3), 20)
    tracemalloc.start()
    result = scan_pose(robot, q, 1.0, levels=3)
    _, fast_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()

    naive = best_of(lambda: naive_batched(robot, q, grid), 2)
    tracemalloc.start()
    distances = naive_batched(robot, q, grid)
    _, naive_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert abs(distances.max() - result.max_distance) < 1e-9  # same answer

    subset = 2000
    dev = grid.deviations(np.arange(subset))
    t0 = time.perf_counter()
    for k in range(subset):
        tool_position(robot, q, {pid: dev[k, c] for c, pid in enumerate(grid.parameters)})
    loop = (time.perf_counter() - t0) / subset * grid.count

    print(f"robot A, {grid.count:,} combinations at one pose (split {result.split[0]} x {result.split[1]})")
    print(f"  meet-in-the-middle scan   {fast * 1e3:9.2f} ms   peak {fast_peak / 2**20:7.1f} MiB")
    print(f"  naive batched 4x4 chain   {naive * 1e3:9.2f} ms   peak {naive_peak / 2**20:7.1f} MiB")
    print(f"  per-case loop (extrap.)   {loop * 1e3:9.0f} ms")
    print(f"  speed-up vs naive batched {naive / fast:9.0f} x   (target >= 300 x)")
    print(f"  speed-up vs per-case loop {loop / fast:9.0f} x")
    print(f"  process peak RSS          {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:9.1f} MiB")


if __name__ == "__main__":
    main()
