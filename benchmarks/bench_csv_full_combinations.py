"""The full Fig. 10-style table as CSV: all 531,441 combinations of robot A at one pose (§VI.I).

Writes every row of the paper's 3^12 scan and checks the count, the distances' maximum against
the exact check, and random rows against the plain forward kinematics of their deviations (an
oracle independent of the streamed writer); prints the seconds it took. The test suite does the
same on the 4,096 corners (tests/core/test_csv_full_combinations.py).

    .venv/bin/python benchmarks/bench_csv_full_combinations.py
"""

from __future__ import annotations

import csv
import tempfile
import time
from pathlib import Path

import numpy as np

from robotol.core.io.csv_export import export_csv
from robotol.core.io.project import load_sample
from robotol.core.model import is_angular, parse_parameter_id
from robotol.core.serial.check import check_study
from robotol.core.serial.kinematics import tool_position


def write_and_check(tmp_path: Path) -> int:
    project = load_sample("robot-a")
    study = project.main
    check = check_study(study, levels=3)
    worst_pose = check.worst_pose
    path = tmp_path / "combinations.csv"
    rows = export_csv(project, path, "combinations", check=check, combinations=worst_pose + 1,
                      combination_levels=3)
    assert rows == 3**12 == 531_441
    with open(path, newline="", encoding="utf-8-sig") as handle:
        reader = csv.reader(handle)
        header = next(reader)
        table = [row for _, row in zip(range(rows + 1), reader, strict=False)]
    assert len(table) == rows
    distance = header.index(next(h for h in header if h.startswith("distance")))
    distances = np.array([float(row[distance]) for row in table])
    assert abs(distances.max() - check.poses[worst_pose].max_distance) < 1e-9
    # Random rows against the plain FK of their deviations: a row holds each parameter's value
    # (nominal, or the pose's q, plus the deviation) in deg or mm, then the tool point.
    robot = study.robot
    q = np.array(study.poses[worst_pose])
    parameters = list(robot.tolerances())
    columns = {p: next(k for k, h in enumerate(header) if h.split(" ")[0] == p) for p in parameters}
    point_columns = [header.index(next(h for h in header if h.split(" ")[0] == axis))
                     for axis in ("Px", "Py", "Pz")]
    nominal_point = tool_position(robot, q)
    for k in np.random.default_rng(0).choice(rows, 40, replace=False):
        deviations = {}
        for p, column in columns.items():
            value = float(table[k][column])
            if is_angular(robot, p):
                value = np.radians(value)
            name, index = parse_parameter_id(p)
            deviations[p] = np.array([value - (q[index] if name == "q" else robot.nominal(p))])
        point = tool_position(robot, q[None, :], deviations)[0]
        written = np.array([float(table[k][c]) for c in point_columns])
        assert np.abs(written - point).max() < 1e-8
        assert abs(np.linalg.norm(point - nominal_point) - distances[k]) < 1e-8
    return rows


if __name__ == "__main__":
    start = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder:
        written = write_and_check(Path(folder))
    print(f"{written:,} rows written and checked in {time.perf_counter() - start:.1f} s")
