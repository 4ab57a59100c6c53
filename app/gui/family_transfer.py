"""The family transfer's two window steps: a solved sample first, and Apply to all targets.

:class:`FamilyTransferMixin` gives :class:`~robotol.app.gui.main_window.MainWindow`
the step ``sample:robot-family`` needs before it can transfer (its robots are the
targets only: the serial paper's solved robot A goes in front of them, one undo step,
after the user agrees) and Apply to all targets (every target's transferred
tolerances in one undo step; issue 27 item 6).
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, cast

from PySide6.QtWidgets import QMessageBox

from robotol.core.io.project import load_sample

if TYPE_CHECKING:
    from PySide6.QtWidgets import QStatusBar, QWidget

    from robotol.app.gui.jobs import JobController
    from robotol.app.gui.project_document import ProjectDocument

#: The bundled solved robot a transfer offers as its sample when the first robot has no tolerances.
TRANSFER_SAMPLE = "robot-a"


class FamilyTransferMixin:
    """The family-transfer steps of the main window (mixed in before QMainWindow)."""

    document: ProjectDocument
    jobs: JobController

    if TYPE_CHECKING:  # the window's own
        def statusBar(self) -> QStatusBar: ...  # noqa: N802 - Qt's name
        def show_error(self, title: str, message: str) -> None: ...
        def select_robot(self, index: int) -> None: ...

    def _transfer_sample_ready(self) -> bool:
        """The first robot is the transfer's sample: without tolerances, offer a solved one first.

        ``sample:robot-family`` holds only the targets (robots B, B', D); the step it needs is
        robot A, the serial paper's solved sample, in front of them (one undo step).
        """
        project = self.document.project
        if not project.studies or project.studies[0].robot.tolerances():
            return True
        names = {s.robot.name for s in project.studies}
        offer = next((s for s in load_sample(TRANSFER_SAMPLE).studies if s.robot.name not in names), None)
        first = project.studies[0].robot.name
        if offer is None or not self.ask_transfer_sample(first, offer.robot.name):
            self.show_error("Cannot transfer", f"The transfer copies the first robot's tolerances (the "
                            f"sample) to the others, and {first} has none: allocate them first, or put "
                            "a solved robot first (Edit → Add family robots from).")
            return False
        self.document.apply(replace(project, studies=(offer, *project.studies)),
                            f"Take {offer.robot.name} as the transfer's sample")
        self.select_robot(0)
        self.statusBar().showMessage(f"{offer.robot.name} ({TRANSFER_SAMPLE}) is the sample robot; "
                                     f"its tolerances go to the {len(project.studies)} others", 8000)
        return True

    def ask_transfer_sample(self, first: str, offered: str) -> bool:
        """Ask to put the solved sample robot ``offered`` first (a modal box; tests replace this)."""
        answer = QMessageBox.question(
            cast("QWidget", self), "Transfer needs a solved sample",
            f"The transfer copies the tolerances of the first robot, the sample, to the others; "
            f"{first} has none.\n\nAdd {offered} (sample:{TRANSFER_SAMPLE}, solved in the serial "
            "paper) as the sample robot and transfer? (One undo step.)",
            QMessageBox.StandardButton.Yes | QMessageBox.StandardButton.Cancel,
            QMessageBox.StandardButton.Yes)
        return answer == QMessageBox.StandardButton.Yes

    def apply_transfer_to_all(self) -> bool:
        """Put every target's transferred tolerances into the project, as one undo step."""
        family = self.jobs.results.transfer
        if family is None or not family.results:
            self.show_error("No transfer to apply", "Run a transfer to the family first.")
            return False
        if self.jobs.is_stale("transfer"):
            self.show_error("Result out of date", "The project changed since this transfer was computed: "
                            "re-run it (Re-run transfer) and apply the new result.")
            return False
        project = self.document.project
        applied = []
        for result in family.results:
            index = next((k for k, s in enumerate(project.studies)
                          if s.robot.name == result.robot.name and s.robot.dof == result.robot.dof), None)
            if index is not None:
                project = project.replace_study(index, project.studies[index].with_robot(result.robot))
                applied.append(result.robot.name)
        if not applied:
            self.show_error("Cannot apply", "The project holds none of the transfer's target robots "
                            "any more.")
            return False
        self.document.apply(project, f"Apply transferred tolerances to {len(applied)} robots")
        self.jobs.results = self.jobs.results.rebased("transfer", self.document.project)
        self.jobs.update_staleness()
        self.statusBar().showMessage(f"Applied the transferred tolerances to {', '.join(applied)}", 8000)
        return True

