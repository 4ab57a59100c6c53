"""What a verdict covers: the survey poses or the whole workspace (issue 16 item 1).

A project's ``check.scope`` setting (:class:`robotol.core.model.CheckSettings`) is
``"survey"`` (the papers' procedure: the verdict holds at the survey poses),
``"workspace"`` (the verdict holds over the joint-range box of a serial robot, or
the work region of a delta robot) or None, automatic: ``"workspace"`` whenever a
joint range (any ``qlim``) or a delta work region is given, else ``"survey"``.

The workspace verdict of a serial robot is the certificate of
:func:`robotol.core.workspace.certificate.certify_workspace`: CERTIFIED (a proven upper bound
≤ r over the joint ranges and the continuous tolerance box), FAILS (a real pose
above r) or NOT PROVEN (undecided: the budget ran out, or the user's time limit stopped it; the
bound, how far above r it lies and the worst pose found are stated, never as a failure).
With an orientation limit the certificate covers the rotation angle too
(:func:`robotol.core.workspace.certificate.rotation_bound`, a bound at every pose) and its line says
which: the orientation is CERTIFIED only by that bound; otherwise its scope is the survey
poses and the workspace search (:data:`ORIENTATION_SEARCHED`), never a proof.

Units: mm and rad.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from robotol.core.model import SCOPES, RobotStudy, SerialRobot

if TYPE_CHECKING:
    from robotol.core.delta import DeltaRobot
    from robotol.core.progress import ProgressCallback
    from robotol.core.workspace.certificate import WorkspaceCertificate

__all__ = [
    "DEFAULT_BUDGET", "DEFAULT_TIME_LIMIT", "SCOPES", "certify_study", "has_joint_ranges",
    "not_proven_text", "resolve_scope", "survey_phrase", "workspace_document", "workspace_phrase",
    "workspace_verdict_line",
    "ORIENTATION_SEARCHED", "orientation_clause",
]

#: What an orientation verdict covers when its bound does not prove it over the workspace.
ORIENTATION_SEARCHED = "survey poses and workspace search"

#: Boxes the certificate may examine by default (robot A, Table 2: certified well within it).
DEFAULT_BUDGET = 200_000
#: No time limit by default: the verdict depends on the inputs and the budget only (a limit is the
#: user's stop, and the verdict then says "stopped after S s").
DEFAULT_TIME_LIMIT: float | None = None


def has_joint_ranges(robot: SerialRobot) -> bool:
    """True if any joint of ``robot`` carries a joint range (``qlim``)."""
    return any(j.qlim is not None for j in robot.joints)


def resolve_scope(setting: str | None, *, studies: tuple[RobotStudy, ...] | list[RobotStudy] = (),
                  delta: DeltaRobot | None = None) -> str:
    """The scope a verdict covers: ``setting`` if given, else automatic.

    Automatic is ``"workspace"`` when any study's robot has a joint range, or the
    delta robot has a work region (:attr:`DeltaRobot.work_region`), else ``"survey"``.
    """
    if setting is not None:
        if setting not in SCOPES:
            raise ValueError(f"scope: expected one of {', '.join(SCOPES)}, got {setting!r}")
        return setting
    if any(has_joint_ranges(s.robot) for s in studies):
        return "workspace"
    if delta is not None and getattr(delta, "work_region", None) is not None:
        return "workspace"
    return "survey"


def survey_phrase(poses: int) -> str:
    """``"at the 10 survey poses"`` (``"at the survey pose"`` for one)."""
    return "at the survey pose" if poses == 1 else f"at the {poses} survey poses"


def workspace_phrase(kind: str = "serial") -> str:
    """``"over the workspace (joint ranges)"``, or ``"(the delta's work region)"``."""
    return "over the workspace (the delta's work region)" if kind == "delta" else \
        "over the workspace (joint ranges)"


def certify_study(study: RobotStudy, *, levels: int = 3, budget: int = DEFAULT_BUDGET,
                  time_limit: float | None = DEFAULT_TIME_LIMIT,
                  progress: ProgressCallback | None = None) -> WorkspaceCertificate:
    """The workspace certificate of a study's robot and radius (:func:`certify_workspace`).

    Raises :class:`robotol.core.workspace.certificate.NothingToVerify` for a robot without tolerances.
    """
    from robotol.core.workspace.certificate import certify_workspace

    return certify_workspace(study.robot, study.radius, levels=levels, budget=budget,
                             time_limit=time_limit, progress=progress, max_angle=study.max_angle)


def workspace_document(certificate: WorkspaceCertificate) -> dict[str, object]:
    """The JSON ``"workspace"`` entry of a certificate.

    Keys: ``verdict``, ``worst``, ``screened``, ``exceeding``, ``upper_bound`` (None when it
    fails) and the rest of the certificate.
    """
    return certificate.to_dict()


def _degrees(q: tuple[float, ...]) -> str:
    return "(" + ", ".join(f"{math.degrees(v):.2f}" for v in q) + ")°"


def orientation_clause(certificate: WorkspaceCertificate, angle_unit: str = "rad") -> str:
    """``"; orientation CERTIFIED …"`` (or FAILS / UNDECIDED, with its scope), ``""`` without a limit."""
    from robotol.core import units

    c = certificate
    if c.angle_limit is None or c.angle_verdict is None:
        return ""

    def angle(value: float | None) -> str:
        return units.value_text(float(value or 0.0), True, angle_unit)

    limit = angle(c.angle_limit)
    found = c.worst_angle.max_angle if c.worst_angle is not None else None
    if c.angle_verdict == "certified":
        return (f"; orientation CERTIFIED {workspace_phrase()}: proven bound {angle(c.angle_bound)} "
                f"<= limit {limit} at every pose")
    if c.angle_verdict == "fails":
        q = _degrees(c.worst_angle.q) if c.worst_angle is not None else "?"
        return f"; orientation FAILS at q = {q}: {angle(found)} > limit {limit}"
    return (f"; orientation not certified (bound {angle(c.angle_bound)} > limit {limit}): largest "
            f"angle found {angle(found)} <= limit, scope {ORIENTATION_SEARCHED}")


def workspace_verdict_line(certificate: WorkspaceCertificate, angle_unit: str = "rad") -> str:
    """The workspace verdict in one line.

    ``CERTIFIED over the workspace (joint ranges) …``, ``FAILS … at q = …`` or
    ``NOT PROVEN …: bound … mm, … % above r`` (:func:`not_proven_text`); with an orientation
    limit the position's
    verdict, then :func:`orientation_clause` (angles in ``angle_unit``).
    """
    line = _position_line(certificate)
    if certificate.angle_limit is not None:
        line = "position " + line + orientation_clause(certificate, angle_unit)
    return line


def _position_line(certificate: WorkspaceCertificate) -> str:
    c = certificate
    r = c.radius
    worst = c.worst
    verdict = c.position_verdict or c.verdict
    if verdict == "certified":
        return (f"CERTIFIED {workspace_phrase()}: proven bound {c.upper_bound:.6f} mm <= r = {r:g} mm "
                f"for every pose and every deviation in the tolerance box (worst pose found "
                f"{worst.max_distance:.6f} mm; {c.boxes_examined:,} boxes)")
    if verdict == "fails":
        return (f"FAILS {workspace_phrase()} at q = {_degrees(worst.q)}: {worst.max_distance:.6f} mm "
                f"> r = {r:g} mm ({worst.outside:,} of {worst.combinations:,} combinations outside)")
    return not_proven_text(c)


def not_proven_text(certificate: WorkspaceCertificate) -> str:
    """``NOT PROVEN: bound 1.0154 mm, 1.5 % above r; no pose above r found`` (with its stop).

    Prefixed by ``stopped after S s:`` when the user's time limit stopped the run.
    """
    c = certificate
    bound = c.upper_bound if c.upper_bound is not None else float("nan")
    above = 100.0 * (bound - c.radius) / c.radius
    stop = ""
    if c.reason.startswith("stopped after"):
        stop = c.reason.split(" (")[0] + ": "
    return (f"{stop}NOT PROVEN {workspace_phrase()}: bound {bound:.4f} mm, {above:.1f} % above r = "
            f"{c.radius:g} mm; no pose above r found (worst {c.worst.max_distance:.6f} mm at q = "
            f"{_degrees(c.worst.q)}; {c.boxes_examined:,} boxes; {c.reason})")
