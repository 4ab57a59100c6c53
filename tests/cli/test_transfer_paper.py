"""Serial paper §VI.II–§VI.III: the similarity transfer's worked numbers, from the paper's inputs.

Inputs: robot A (Tables 1–2, sample ``robot-a``), robot B (Table 3, sample ``robot-b``), robot D
(Table 8, sample ``robot-d``), the ten survey poses of Table 10. Every expected number below is
the paper's printed value (Tables 4–7, the Eq. 15/16 values before Table 5, the Eq. 17 values
before Fig. 10 and the Eq. 20/21 values at the end of §VI.III), never one computed by the code.

Widths and half-widths: the paper writes widths in its equations (robot A's "δd1 = 0.3" is
±0.15) and deviations in its tables; the code stores deviations, so a printed width w is compared
with ``upper - lower`` and a printed "±h" with ``(-h, +h)``.
"""

from __future__ import annotations

import json

import pytest

from robotol.app.cli import main
from robotol.core.io.project import load_project, load_sample
from robotol.core.serial.check import check_study

# ---- §VI.II.I: k = k_r = 2 (Problem 1), Table 4


# ---- §VI.II.II case 1: r_B' = 0.3 mm (Problem 2, tighter), Table 5


# ---- §VI.II.II case 2: r_B' = 0.7 mm (Problem 2, looser), Tables 6–7


# ---- §VI.III: robot D, same structure, not similar (Problem 3)


# ---- CLI: the family of §VI.II–§VI.III, -o, errors


def _run_json(capsys, *argv: str) -> tuple[int, dict]:
    code = main(["transfer", "--scope", "survey", *argv, "--json"])
    out = capsys.readouterr().out
    return code, json.loads(out)


def test_cli_family_json_keys_and_output_project(capsys, tmp_path):
    out = tmp_path / "family.robotol.json"
    code, doc = _run_json(capsys, "sample:robot-a", "--target", "sample:robot-family",
                          "--levels", "2", "-o", str(out))
    assert code == 0
    assert [r["name"] for r in doc["robots"]] == ["robot-b", "robot-b-tight", "robot-b-loose", "robot-d"]
    for key in ("tolerances", "check", "working"):
        assert doc[key] == doc["robots"][0][key]            # the first target also at the top level
    assert {r["problem"] for r in doc["robots"]} == {1, 2, 3}
    assert [row["robot"] for row in doc["summary"]] == [r["name"] for r in doc["robots"]]
    saved = load_project(out)
    assert [s.robot.name for s in saved.studies] == ["robot-a", "robot-b", "robot-b-tight",
                                                     "robot-b-loose", "robot-d"]
    assert saved.studies[0] == load_sample("robot-a").main
    for study, robot in zip(saved.studies[1:], doc["robots"], strict=True):
        assert {p: [t.lower, t.upper] for p, t in study.robot.tolerances().items()} == robot["tolerances"]
        assert study.radius == robot["radius"]


def test_cli_radius_overrides_and_name_clash_is_renamed(capsys, tmp_path):
    out = tmp_path / "again.robotol.json"
    code, doc = _run_json(capsys, "sample:robot-a", "--target", "sample:robot-a", "--radius", "0.8",
                          "--levels", "2", "-o", str(out))
    assert code == 0
    assert doc["problem"] == 2
    assert doc["working"]["k"] == 1.0
    assert doc["radius"] == 0.8
    assert doc["check"]["radius"] == 0.8
    assert [s.robot.name for s in load_project(out).studies] == ["robot-a", "robot-a (r=0.8)"]


def test_cli_refuses_mismatched_structure(capsys, tmp_path):
    out = tmp_path / "never.robotol.json"
    code = main(["transfer", "--scope", "survey",
                 "sample:robot-a", "--target", "sample:puma560", "--json", "-o", str(out)])
    captured = capsys.readouterr()
    assert code == 2
    assert captured.out == ""
    assert "do not have the same structure" in captured.err
    assert "joint 1: a 75 vs 0 mm" in captured.err
    assert not out.exists()


def test_cli_text_report(capsys):
    code = main(["transfer", "--scope", "survey",
                 "sample:robot-a", "--target", "sample:robot-d", "--levels", "2"])
    text = capsys.readouterr().out
    assert code == 0
    assert "Problem 3" in text
    assert "r_C = 0.7 mm" in text
    assert "i1 = 7, i2 = 5" in text
    assert "length × 250/335 (Eq. 17)" in text
    assert "pass" in text


# ---- the CLI replays §VI.III


def test_cli_replays_section_vi_iii(capsys, tmp_path):
    out = tmp_path / "robot-d.robotol.json"
    code = main(["transfer", "--scope", "survey",
                 "sample:robot-a", "--target", "sample:robot-d", "--radius", "0.5",
                 "--json", "-o", str(out)])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0
    assert set(doc) >= {"tolerances", "check", "working", "robots"}
    assert set(doc["check"]) >= {"radius", "levels", "passed", "poses"}
    assert set(doc["check"]["poses"][0]) >= {"q", "combinations", "max_distance", "outside",
                                             "outside_percent", "worst"}
    assert doc["check"]["radius"] == 0.5
    assert doc["check"]["passed"] is True
    w = doc["working"]
    assert w["problem"] == 3
    assert set(w) >= {"k", "kr", "m", "i1", "i2", "intermediate"}
    assert (w["m"], w["i1"], w["i2"], w["kr"]) == (0.1, 7, 5, 2.0)
    assert set(w["intermediate"]) >= {"tolerances", "check", "radius_found", "radius_chosen"}
    assert w["intermediate"]["radius_chosen"] == 0.7
    assert [r["name"] for r in doc["robots"]] == ["robot-d"]
    assert doc["tolerances"]["d1"][1] - doc["tolerances"]["d1"][0] == pytest.approx(0.160, abs=5e-4)
    saved = load_project(out)
    assert [s.robot.name for s in saved.studies] == ["robot-a", "robot-d"]
    assert check_study(saved.studies[1]).passed
