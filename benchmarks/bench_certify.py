"""Benchmark of the workspace certificate (issue 24 item 8), r = 1 mm.

Prints, for every case of issue 24, the verdict, the proven bound, the worst pose found, the
boxes examined to decide and in all (the verdict's measure of work: the same on every machine;
"all" includes the splits that bring the bound within 2 % of the worst pose) and the CPU seconds
(this machine's, informative only; two cores may share one run's work):

* robot A (``sample:robot-a``, Table 2 tolerances), every tolerance × 1.080 (worst pose ≈ 0.99 r)
  and × 1.0963 (≈ 1.005 r), and robot A with a tool offset (30, 0, 20) mm;
* UR5, UR10, Panda, Kinova and SO-100 imported from example-robot-data with the import's default
  tolerances and five poses (``robotol import … --base/--tip``), when that package is installed.

Run: ``.venv/bin/python benchmarks/bench_certify.py [--budget N] [--tightness F] [--only NAME]``.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import os
import tempfile
import time
from pathlib import Path

from robotol.core.io.project import load_project
from robotol.core.model import RobotStudy, SerialRobot, Tolerance
from robotol.core.workspace.certificate import TIGHTNESS, certify_workspace

#: (name, URDF path below example-robot-data's robots/, --base, --tip)
ARMS = (
    ("UR5", "ur_description/urdf/ur5_robot.urdf", "world", "tool0"),
    ("UR10", "ur_description/urdf/ur10_robot.urdf", "world", "tool0"),
    ("Panda", "panda_description/urdf/panda.urdf", None, "panda_hand_tcp"),
    ("Kinova", "kinova_description/robots/kinova.urdf", None, "j2s6s200_end_effector"),
    ("SO-100", "so_arm_description/urdf/so100.urdf", None, None),
)


def scaled(robot: SerialRobot, factor: float) -> SerialRobot:
    """``robot`` with every tolerance interval scaled by ``factor``."""
    return robot.with_tolerances({p: Tolerance(t.lower * factor, t.upper * factor)
                                  for p, t in robot.tolerances().items()})


def _robots_dir() -> Path | None:
    """example-robot-data's ``robots/`` folder (the cmeel wheel's data), or None."""
    import sys

    share = Path(sys.prefix) / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" \
        / "site-packages" / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
    return share if share.is_dir() else None


def cases(folder: Path) -> list[tuple[str, RobotStudy]]:
    """The benchmark's studies (real arms only with example-robot-data installed)."""
    from robotol.app.cli import main

    study = load_project("sample:robot-a").main
    out = [("robot A", study),
           ("robot A x1.080", dataclasses.replace(study, robot=scaled(study.robot, 1.080))),
           ("robot A x1.0963", dataclasses.replace(study, robot=scaled(study.robot, 1.0963))),
           ("robot A tool (30,0,20)", dataclasses.replace(
               study, robot=dataclasses.replace(study.robot, tool=(30.0, 0.0, 20.0))))]
    robots = _robots_dir()
    for name, urdf, base, tip in ARMS if robots is not None else ():
        target = folder / f"{name}.robotol.json"
        argv = ["import", str(robots / urdf), "-o", str(target)]
        argv += ["--base", base] if base else []
        argv += ["--tip", tip] if tip else []
        with contextlib.redirect_stdout(io.StringIO()):
            main(argv)
        out.append((name, load_project(str(target)).main))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--budget", type=int, default=200_000, help="most boxes per certificate")
    parser.add_argument("--tightness", type=float, default=TIGHTNESS,
                        help="after CERTIFIED, tighten the bound to within this fraction of the worst pose")
    parser.add_argument("--only", action="append", default=None, help="run only this case (repeatable)")
    args = parser.parse_args()
    print(f"{'case':24s} {'P':>3s} {'verdict':>10s} {'bound mm':>10s} {'worst mm':>9s} {'ratio':>6s} "
          f"{'decide':>7s} {'boxes':>7s} {'CPU s':>7s} {'wall s':>7s}  fixed joints; reason")
    with tempfile.TemporaryDirectory() as tmp:
        for name, study in cases(Path(tmp)):
            if args.only and name not in args.only:
                continue
            start, wall = time.process_time(), time.perf_counter()
            try:
                cert = certify_workspace(study.robot, study.radius, budget=args.budget,
                                         tightness=args.tightness)
            except Exception as exc:  # a benchmark reports, it does not stop
                print(f"{name:24s} error: {exc}")
                continue
            seconds, wall = time.process_time() - start, time.perf_counter() - wall
            bound = "-" if cert.upper_bound is None else f"{cert.upper_bound:.4f}"
            ratio = "-" if cert.upper_bound is None else f"{cert.upper_bound / cert.worst.max_distance:.4f}"
            print(f"{name:24s} {len(study.robot.tolerances()):3d} {cert.verdict:>10s} {bound:>10s} "
                  f"{cert.worst.max_distance:9.4f} {ratio:>6s} {cert.boxes_to_decide:7,d} "
                  f"{cert.boxes_examined:7,d} {seconds:7.1f} {wall:7.1f}  "
                  f"{cert.fixed_joints}; {cert.reason}", flush=True)


if __name__ == "__main__":
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    main()
