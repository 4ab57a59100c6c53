"""``robotol delta-design P [--json] [-o OUT]``: cost-minimal delta-robot tolerances.

Runs :func:`core.delta.design_tolerances` (Eqs. 20–21 of the delta paper) on the
project's delta robot, then :func:`core.delta.check_design` on the result, and
prints the seven tolerances, the per-pose σ and ``f`` of both σ models, the
cost, the binding constraint and each tolerance's share of ``f²``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from core.delta import ITEMS, DeltaRobot, check_design, design_tolerances

SAMPLES_DIR = Path(__file__).resolve().parents[2] / "resources" / "samples"


class _InputError(Exception):
    pass


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    """Register the ``delta-design`` sub-command."""
    parser = subparsers.add_parser(
        "delta-design", help="cost-minimal tolerances of a delta robot (f <= f_max)",
        description="Design the seven tolerances of a delta robot (delta paper, Eqs. 20-21) "
                    "and check f = |sigma| at every survey pose.")
    parser.add_argument("project", help="project file (*.robotol.json) or sample:NAME")
    parser.add_argument("--json", action="store_true", help="print one JSON document")
    parser.add_argument("-o", "--output", dest="output", default=None, metavar="OUT",
                        help="write the project with the designed tolerances to OUT")
    parser.set_defaults(run=run)


def _load_project(spec: str) -> dict[str, Any]:
    if spec.startswith("sample:"):
        name = spec[len("sample:"):]
        path = SAMPLES_DIR / f"{name}.robotol.json"
        if not name or not path.is_file():
            known = sorted(p.name[: -len(".robotol.json")]
                           for p in SAMPLES_DIR.glob("*.robotol.json"))
            raise _InputError(f"{spec}: no such sample; known samples: {', '.join(known)}")
    else:
        path = Path(spec)
        if not path.is_file():
            raise _InputError(f"{spec}: no such file")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise _InputError(f"{spec}: cannot read project JSON ({exc})") from None
    if not isinstance(doc, dict) or doc.get("format") != "robotol-project":
        raise _InputError(f"{spec}: not a robotol project (format must be 'robotol-project')")
    version = doc.get("version")
    if not isinstance(version, int) or version > 1:
        raise _InputError(f"{spec}: unsupported project version {version!r} (this robotol "
                          "reads version 1)")
    if doc.get("delta") is None:
        raise _InputError(f"{spec}: the project holds no delta robot (key 'delta')")
    return doc


def _floats(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        return [float(x) for x in v.tolist()]
    if isinstance(v, (np.floating, float)):
        return float(v)
    return v


def build_report(robot: DeltaRobot) -> tuple[dict[str, Any], DeltaRobot]:
    """Design and check; returns the JSON document and the robot with the new tolerances."""
    res = design_tolerances(robot)
    chk = check_design(res.robot)
    poses = robot.poses_array
    doc: dict[str, Any] = {
        "robot": robot.name,
        "tolerances": {k: [float(lo), float(hi)] for k, (lo, hi) in res.robot.tolerances.items()},
        "check": {
            "passed": bool(chk.passed),
            "f_max": float(chk.f_max),
            "model": chk.model,
            "poses": [{
                "xyz": _floats(p.xyz),
                "sigma": {"centroid": _floats(p.sigma_centroid),
                          "closed_loop": _floats(p.sigma_closed_loop)},
                "f": {"centroid": p.f_centroid, "closed_loop": p.f_closed_loop},
            } for p in chk.poses],
        },
        "cost": float(res.cost),
        "active": {
            "poses": [{"index": i, "xyz": _floats(poses[i]), "f": float(res.f[i])}
                      for i in res.active_poses],
            "bounds": dict(res.active_bounds),
        },
        "shares": {"pose": res.share_pose, "of": "f^2", **res.shares},
        "widths": {k: float(t) for k, t in zip(ITEMS, res.widths, strict=True)},
        "c_pd": robot.c_pd(),
        "model": res.model,
        "solver": {"name": res.solver, "success": res.success, "message": res.message,
                   "iterations": res.iterations},
        "units": {"length": "mm", "angle": "rad"},
    }
    return doc, res.robot


def _write_atomic(path: Path, doc: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(doc, fh, indent=2, allow_nan=False)
            fh.write("\n")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _print_table(doc: dict[str, Any]) -> None:
    out = sys.stdout
    out.write(f"delta-design: {doc['robot']}  (model {doc['model']}, solver "
              f"{doc['solver']['name']})\n\n")
    out.write(f"{'item':<16}{'t [mm]':>10}{'lower [mm]':>12}{'upper [mm]':>12}"
              f"{'C_Pd':>8}{'share f^2':>11}\n")
    for item in ITEMS:
        lo, hi = doc["tolerances"][item]
        out.write(f"{item:<16}{hi - lo:>10.5f}{lo:>12.5f}{hi:>12.5f}{doc['c_pd'][item]:>8.3f}"
                  f"{100 * doc['shares'][item]:>10.1f}%\n")
    out.write(f"\ncost g = {doc['cost']:.3f}   f_max = {doc['check']['f_max']} mm   "
              f"passed: {doc['check']['passed']}\n\n")
    out.write(f"{'pose':>4}  {'x':>8} {'y':>8} {'z':>8}  {'f centroid':>11} "
              f"{'f closed':>9}\n")
    active = {a["index"] for a in doc["active"]["poses"]}
    for k, p in enumerate(doc["check"]["poses"]):
        x, y, z = p["xyz"]
        mark = "  <- active" if k in active else ""
        out.write(f"{k:>4}  {x:>8.1f} {y:>8.1f} {z:>8.1f}  {p['f']['centroid']:>11.5f} "
                  f"{p['f']['closed_loop']:>9.5f}{mark}\n")
    if doc["active"]["bounds"]:
        out.write(f"\nwidths at a bound: {doc['active']['bounds']}\n")


def run(args: argparse.Namespace) -> int:
    """Run the command; 0 on success, 2 on a bad input, 1 if the design fails its check."""
    try:
        project = _load_project(args.project)
        try:
            robot = DeltaRobot.from_dict(project["delta"])
        except ValueError as exc:
            raise _InputError(f"{args.project}: {exc}") from None
        doc, designed = build_report(robot)
    except _InputError as exc:
        sys.stderr.write(f"robotol delta-design: {exc}\n")
        return 2
    if not all(math.isfinite(v) for v in doc["widths"].values()):
        sys.stderr.write("robotol delta-design: the solver returned non-finite tolerances\n")
        return 1
    output = getattr(args, "output", None)
    if output:
        new = dict(project)
        new["delta"] = designed.to_dict()
        try:
            _write_atomic(Path(output), new)
        except OSError as exc:
            sys.stderr.write(f"robotol delta-design: cannot write {output}: {exc}\n")
            return 2
    if args.json:
        json.dump(doc, sys.stdout, indent=1, allow_nan=False)
        sys.stdout.write("\n")
    else:
        _print_table(doc)
    return 0 if doc["check"]["passed"] else 1
