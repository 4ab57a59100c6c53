"""What a verdict covers, in words: the one place a report phrases its scope.

A verdict holds at the survey poses (``survey`` scope, the papers' procedure) or
over the workspace (``workspace`` scope: the joint ranges of a serial robot, the
work region of a delta robot), per the project setting ``check.scope`` or the
report's option (:func:`robotol.core.workspace.scope.resolve_scope`).
"""

from __future__ import annotations

from robotol.core.workspace.scope import survey_phrase, workspace_phrase

__all__ = ["report_scope_phrase", "scope_phrase"]


def scope_phrase(poses: int) -> str:
    """``"at the 10 survey poses"`` (``"at the survey pose"`` for one): what a verdict covers."""
    return survey_phrase(poses)


def report_scope_phrase(scope: str, poses: int, kind: str = "serial") -> str:
    """``"at the 10 survey poses"``, or ``"at the 10 survey poses and over the workspace (joint
    ranges)"`` in workspace scope."""
    if scope == "workspace":
        return f"{survey_phrase(poses)} and {workspace_phrase(kind)}"
    return survey_phrase(poses)
