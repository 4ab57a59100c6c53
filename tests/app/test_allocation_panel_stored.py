"""Issue 25 item 5: a stored allocation the panel cannot read clears it and says why, never raises."""

from __future__ import annotations

import json

import pytest

from robotol.core.allocation.first_allocation import allocate
from robotol.core.io.project import load_sample
from robotol.core.model import RobotStudy


@pytest.fixture(scope="module")
def stored() -> tuple[RobotStudy, dict]:
    project = load_sample("robot-a")
    study = RobotStudy(project.main.robot, project.main.radius, project.main.poses[:1])
    return study, json.loads(json.dumps(allocate(study, levels=2).to_dict(), default=float))


def _broken(doc: dict, how: str) -> dict:
    doc = json.loads(json.dumps(doc))
    if how == "no check":
        del doc["check"]
    elif how == "text cost":
        doc["cost"] = "cheap"
    else:
        doc["check"]["radius"] = "1"
    return doc


@pytest.mark.parametrize("how", ["no check", "text cost", "text radius"])
def test_5_a_stored_allocation_it_cannot_read_is_not_a_crash(qtbot, stored, how):
    from robotol.app.gui.panels.allocation_panel import AllocationPanel

    study, doc = stored
    panel = AllocationPanel()
    qtbot.addWidget(panel)
    panel.set_allocation(doc, study=study)
    assert panel.summary.text().startswith(("PASS", "FAIL"))
    panel.set_allocation(_broken(doc, how), study=study)  # KeyError 'check' / format 'g' before
    assert panel.summary.text().startswith("This stored result cannot be shown")
    assert panel.tolerances.rowCount() == 0


def test_5_an_autofix_step_without_a_cost_shows_an_empty_cell(qtbot, stored):
    """A NaN cost is stored as null (JSON has no NaN); the panel read it with math.isnan."""
    from robotol.app.gui.panels.allocation_panel import AllocationPanel

    study, doc = stored
    step = {"index": 0, "action": "start", "changed": [], "tolerances": doc["tolerances"],
            "max_distance": 0.5, "outside": 0, "passed": True, "cost": None, "note": ""}
    autofix = {**doc, "steps": [step], "cost_before": 1.0, "cost_after": 1.0, "passed": True,
               "message": "done"}
    panel = AllocationPanel()
    qtbot.addWidget(panel)
    panel.set_autofix(autofix, study=study)
    assert panel.summary.text().startswith("PASS")
    assert panel.steps.rowCount() == 1
