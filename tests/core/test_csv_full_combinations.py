"""The Fig. 10-style table as CSV: every combination of robot A's corners at one pose (§VI.I).

The paper's figure shows the 2^12 = 4,096 corner combinations; this test writes all of them,
checks the count, the distances' maximum against the exact check, and EVERY row against the plain
forward kinematics of its deviations (an oracle independent of the streamed writer). The full 3^12
= 531,441-row table is written and checked the same way by
``benchmarks/bench_csv_full_combinations.py``.
"""

from __future__ import annotations

import csv

import numpy as np

from robotol.core.io.csv_export import export_csv
from robotol.core.io.project import load_sample
from robotol.core.model import is_angular, parse_parameter_id
from robotol.core.serial.check import check_study
from robotol.core.serial.kinematics import tool_position


def test_every_corner_combination_of_robot_a_is_written_and_each_row_is_its_forward_kinematics(
        tmp_path):
    project = load_sample("robot-a")
    study = project.main
    check = check_study(study, levels=2)
    worst_pose = check.worst_pose
    path = tmp_path / "combinations.csv"
    rows = export_csv(project, path, "combinations", check=check, combinations=worst_pose + 1,
                      combination_levels=2)
    assert rows == 2**12 == 4_096
    with open(path, newline="", encoding="utf-8-sig") as handle:
        reader = csv.reader(handle)
        header = next(reader)
        table = np.array([[float(v) if _number(v) else np.nan for v in row] for row in reader])
    assert len(table) == rows
    distance = header.index(next(h for h in header if h.startswith("distance")))
    distances = table[:, distance]
    assert abs(distances.max() - check.poses[worst_pose].max_distance) < 1e-9
    # Every row against the plain FK of its deviations: a row holds each parameter's value
    # (nominal, or the pose's q, plus the deviation) in deg or mm, then the tool point.
    robot = study.robot
    q = np.array(study.poses[worst_pose])
    deviations = {}
    for p in robot.tolerances():
        column = next(k for k, h in enumerate(header) if h.split(" ")[0] == p)
        values = table[:, column]
        if is_angular(robot, p):
            values = np.radians(values)
        name, index = parse_parameter_id(p)
        deviations[p] = values - (q[index] if name == "q" else robot.nominal(p))
        # Each parameter takes exactly its two bounds over the table (the corners).
        assert len(np.unique(np.round(deviations[p], 12))) == 2
    points = tool_position(robot, np.broadcast_to(q, (rows, q.size)), deviations)
    columns = [header.index(next(h for h in header if h.split(" ")[0] == axis))
               for axis in ("Px", "Py", "Pz")]
    assert np.abs(table[:, columns] - points).max() < 1e-8
    nominal_point = tool_position(robot, q)
    assert np.abs(np.linalg.norm(points - nominal_point, axis=1) - distances).max() < 1e-8


def _number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
