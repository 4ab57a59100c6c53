"""What the window holds of the open project's results, and what each depends on.

:class:`HeldResults` is the job controller's typed store (:mod:`robotol.app.gui.jobs`): each result
with the inputs it was computed from, so the window can tell a current result from an out-of-date
one (:func:`result_inputs`, compared with ``==``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

from robotol.core.model import Project, RobotStudy

if TYPE_CHECKING:
    from robotol.core.allocation.first_allocation import AllocationResult, AutofixResult
    from robotol.core.delta import DeltaDesignResult
    from robotol.core.model import SerialRobot
    from robotol.core.serial.check import CheckResult
    from robotol.core.similarity.transfer import FamilyResult
    from robotol.core.workspace.search import AccuracyMap, WorkspaceResult

__all__ = ["TRACKED_KINDS", "HeldResults", "StoredInputs", "StoredTolerances", "result_inputs"]


#: Kinds of held result whose inputs are remembered, and the panel each is shown in.
TRACKED_KINDS = ("tolerances", "transfer", "delta", "workspace")


def result_inputs(kind: str, project: Project, robot: str) -> object:
    """What a result of ``kind`` depends on in ``project`` (compared with ``==``).

    ``robot`` names the study it was computed for (the sample for a transfer).
    """
    study = next((s for s in project.studies if s.robot.name == robot), None)
    if kind == "tolerances":
        return (study, project.allocation, project.check)
    if kind == "workspace":
        return (study, project.check)
    if kind == "transfer":
        return (project.studies, project.allocation, project.check.levels)
    if kind == "delta":
        return project.delta
    raise ValueError(f"no inputs are tracked for results of kind {kind!r}")


@dataclass(frozen=True)
class HeldResults:
    """The results the window holds for the open project (emptied when another one opens).

    A check, a workspace search and its map are kept with the study they were
    run on, so a caller can tell whether they still describe the robot as it
    now stands.
    """

    check: tuple[RobotStudy, CheckResult] | None = None
    """The check the Results tab shows."""
    checks: Mapping[str, tuple[RobotStudy, CheckResult]] = field(default_factory=dict)
    """The last check of each robot, by robot name."""
    allocation: AllocationResult | None = None
    autofix: AutofixResult | None = None
    tolerances: tuple[str, AllocationResult | AutofixResult | StoredTolerances] | None = None
    """``("allocation" | "auto-fix", result)``: the last of the two, which Apply puts in the project."""
    transfer: FamilyResult | None = None
    delta: DeltaDesignResult | None = None
    workspace: tuple[RobotStudy, WorkspaceResult] | None = None
    accuracy_map: AccuracyMap | None = None
    """The last accuracy map, of the study of :attr:`workspace`."""
    inputs: Mapping[str, tuple[str, tuple[Any, ...]]] = field(default_factory=dict)
    """``kind -> (robot name, accepted inputs)`` of each result of :data:`TRACKED_KINDS` held: the
    :func:`result_inputs` it was computed from, then those of the project after each Apply of it."""

    def stale(self, kind: str, project: Project) -> bool:
        """True when the held result of ``kind`` no longer matches ``project`` (False if none)."""
        held = self.inputs.get(kind)
        if held is None:
            return False
        robot, accepted = held
        return result_inputs(kind, project, robot) not in accepted

    def rebased(self, kind: str, project: Project) -> HeldResults:
        """These results with ``project`` also current for ``kind`` (it holds the applied result)."""
        held = self.inputs.get(kind)
        if held is None:
            return self
        robot, accepted = held
        return replace(self, inputs={**self.inputs,
                                     kind: (robot, (*accepted, result_inputs(kind, project, robot)))})

    def checks_of(self, studies: list[RobotStudy], levels: int) -> dict[str, CheckResult]:
        """The checks held of ``studies`` as they stand, at ``levels``, by robot name."""
        checks: dict[str, CheckResult] = {}
        for study in studies:
            checked, check = self.checks.get(study.robot.name, (None, None))
            if checked == study and check is not None and check.levels == levels:
                checks[study.robot.name] = check
        return checks


@dataclass(frozen=True)
class StoredTolerances:
    """An allocation or auto-fix read back from the project file: its robot and its document."""

    robot: SerialRobot
    """The study's robot with the stored tolerances (what Apply puts in the project)."""
    document: Mapping[str, object]
    """The result's ``to_dict()``, as the Allocation tab shows it."""

    def to_dict(self) -> dict[str, object]:
        return dict(self.document)


@dataclass(frozen=True)
class StoredInputs:
    """The inputs of a result read back out of date from the project file: only their hash is
    known, and it matches no project (the result stays out of date until it is re-run)."""

    digest: str
