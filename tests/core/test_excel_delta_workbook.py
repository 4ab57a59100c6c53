"""A delta workbook worth opening (issue 26): the verdict and f at every pose by default (the
governing model's, the closed loop's and the Eq. 19 estimate labelled as such), 1-based poses, and
only the settings a delta robot uses."""

from __future__ import annotations

from pathlib import Path

import openpyxl
import pytest

from robotol.app.cli import main
from robotol.core.delta import check_design
from robotol.core.io.excel import read_workbook
from robotol.core.io.project import load_sample


@pytest.fixture(scope="module")
def book(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("delta") / "d.xlsx"
    assert main(["export", "sample:delta", str(path)]) in (0, 1)   # FAIL at pose 10: exit 1
    return path


def test_the_default_delta_export_states_the_verdict_and_f_at_every_pose(book: Path) -> None:
    check = check_design(load_sample("delta").delta)
    ws = openpyxl.load_workbook(book)["Delta poses"]
    rows = [[c.value for c in row] for row in ws.iter_rows()]
    at = next(k for k, r in enumerate(rows) if r[0] == "pose")              # below the note's rows
    note, header = " ".join(str(r[0]) for r in rows[:at]), rows[at]
    assert header[:4] == ["pose", "x [mm]", "y [mm]", "z [mm]"]
    assert header[4:] == ["f (governs) [mm]", "f closed loop [mm]", "f Eq. 19 estimate [mm]",
                          "governing model", "verdict"]
    body = rows[at + 1:]
    assert [r[0] for r in body] == list(range(1, len(check.poses) + 1))       # poses from 1
    for row, pose in zip(body, check.poses, strict=True):
        assert row[5] == pytest.approx(pose.f_closed_loop, rel=1e-12)
        assert row[6] == pytest.approx(pose.f_centroid, rel=1e-12)
        assert row[8] == ("PASS" if pose.passed else "FAIL")
        assert row[7] == "closed loop"
    failing = [str(k + 1) for k, p in enumerate(check.poses) if not p.passed]
    assert failing == ["10"]
    assert "FAIL at pose(s) 10" in note
    assert "Eq. 19 estimate is for comparison only" in note
    assert "f centroid" not in " ".join(str(v) for r in rows for v in r)


def test_a_delta_workbook_shows_only_delta_settings_and_reads_back(book: Path) -> None:
    settings = [r[0] for r in openpyxl.load_workbook(book)["Settings"].iter_rows(min_row=2, values_only=True)]
    assert settings == ["workbook version", "project name", "notes", "angle unit"]
    delta = openpyxl.load_workbook(book)["Delta"]
    assert not any(str(r[0]).startswith("units.") for r in delta.iter_rows(min_row=2, values_only=True))
    assert read_workbook(book).delta == load_sample("delta").delta


def test_a_delta_workbook_imports_without_serial_blocks_the_sample_lacked(book: Path,
                                                                          tmp_path: Path) -> None:
    """Import writes no ``check``/``allocation`` block into a delta project that never had one;
    a delta project whose check settings were changed keeps them, and serial projects keep both."""
    import json
    from dataclasses import replace

    from robotol.core.io.project import SAMPLES_DIR, project_from_dict, project_to_dict
    from robotol.core.model import CheckSettings

    out = tmp_path / "d.robotol.json"
    assert main(["import", str(book), "-o", str(out)]) == 0
    back = json.loads(out.read_text(encoding="utf-8"))
    original = json.loads((SAMPLES_DIR / "delta.robotol.json").read_text(encoding="utf-8"))
    assert "check" not in original
    assert "allocation" not in original
    assert "check" not in back
    assert "allocation" not in back
    assert back["delta"] == original["delta"]
    assert project_from_dict(back) == load_sample("delta")                # and it still loads
    changed = replace(load_sample("delta"), check=CheckSettings(levels=2))
    assert project_to_dict(changed)["check"]["levels"] == 2               # a user's change is kept
    assert project_from_dict(project_to_dict(changed)) == changed
    serial = project_to_dict(load_sample("robot-a"))
    assert "check" in serial                                              # serial files unchanged
    assert "allocation" in serial
