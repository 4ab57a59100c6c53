"""``robotol import ROBOT.urdf`` in-process: the project it writes, then check and allocate on it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from robotol.app.cli import main
from robotol.core.io.project import load_project
from robotol.core.serial.chain import ChainRobot
from robotol.core.serial.kinematics import forward
from tests.core.test_urdf import robots_dir


def test_import_ur5_then_check_and_allocate(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ur5.robotol.json"
    urdf = robots_dir() / "ur_description/urdf/ur5_robot.urdf"
    assert main(["import", str(urdf), "--tip", "tool0", "--poses", "3", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "robot 'ur5' (6 joints from world to tool0" in text
    assert "shoulder_pan_joint" in text
    project = load_project(out)
    assert isinstance(project.main.robot, ChainRobot)
    assert len(project.main.poses) == 3
    assert json.loads(out.read_text())["robots"][0]["form"] == "chain"
    assert main(["check", str(out), "--levels", "2", "--scope", "survey", "--json"]) == 0
    check = json.loads(capsys.readouterr().out)
    assert check["verdict"] == "pass"
    assert check["poses"][0]["combinations"] == 2 ** 15
    allocated = tmp_path / "ur5-allocated.robotol.json"
    assert main(["allocate", str(out), "--levels", "2", "--scope", "survey", "-o", str(allocated)]) == 0
    assert "Verdict: PASS" in capsys.readouterr().out
    assert load_project(allocated).main.robot.tolerances() != project.main.robot.tolerances()


def test_import_urdf_options_and_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    panda = robots_dir() / "panda_description/urdf/panda.urdf"
    assert main(["import", str(panda), "--tip", "panda_hand_tcp", "--json", "--length-tol", "0",
                 "--angle-tol", "0", "--joint-tol", "0.01", "--radius", "2"]) == 0
    doc = json.loads(capsys.readouterr().out)
    robot = doc["robots"][0]
    assert robot["radius"] == 2
    assert len(robot["joints"]) == 7
    assert all(set(j.get("tolerances", {})) == {"q"} for j in robot["joints"])
    assert main(["import", str(panda), "-o", str(tmp_path / "p.robotol.json")]) == 2
    assert "give the tip link" in capsys.readouterr().err
    assert main(["import", str(panda), "--tip", "panda_rightfinger", "--json"]) == 2
    assert "mimic" in capsys.readouterr().err
    assert main(["import", str(panda), "--tip", "panda_hand", "--json", "--solver"]) == 2
    assert "--solver and --round read workbooks" in capsys.readouterr().err
    assert main(["import", str(panda), "--tip", "panda_hand", "--json", "--radius", "-1"]) == 2
    assert "radius" in capsys.readouterr().err
    assert not (tmp_path / "p.robotol.json").exists()


def test_import_urdf_as_dh_table(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    urdf = robots_dir() / "ur_description/urdf/ur5_robot.urdf"
    chain_out, dh_out = tmp_path / "chain.robotol.json", tmp_path / "dh.robotol.json"
    assert main(["import", str(urdf), "--tip", "tool0", "--poses", "3", "-o", str(chain_out)]) == 0
    assert "D-H" not in capsys.readouterr().out  # without --dh: the chain form, as before
    assert main(["import", str(urdf), "--tip", "tool0", "--poses", "3", "--dh", "-o", str(dh_out)]) == 0
    text = capsys.readouterr().out
    assert "written as a standard D-H table" in text
    assert "beta2 (joints 2 and 3), beta3 (joints 3 and 4)" in text
    doc = json.loads(dh_out.read_text())["robots"][0]
    assert doc.get("form", "dh") != "chain"
    assert doc["convention"] == "standard"
    assert [round(j["d"], 6) for j in doc["joints"]] == [89.159, 0, 0, 109.15, 94.65, 82.3]
    assert set(doc["joints"][1]["tolerances"]) == {"a", "alpha", "beta", "q"}  # the tilts of a parallel row
    chain, dh = load_project(chain_out).main, load_project(dh_out).main
    assert not isinstance(dh.robot, ChainRobot)
    assert dh.poses == chain.poses
    assert np.allclose(forward(dh.robot, dh.poses), forward(chain.robot, chain.poses), atol=1e-9, rtol=0)
    assert main(["check", str(dh_out), "--levels", "2", "--scope", "survey", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["poses"][0]["combinations"] == 2 ** 20

    panda = robots_dir() / "panda_description/urdf/panda.urdf"
    assert main(["import", str(panda), "--tip", "panda_hand_tcp", "--dh", "modified", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["robots"][0]["convention"] == "modified"
    assert "no joint needed Hayati's beta" in doc["notes"]
    with pytest.raises(SystemExit) as exit_info:
        main(["import", str(panda), "--tip", "panda_hand_tcp", "--dh", "craig", "--json"])
    assert exit_info.value.code == 2
    assert "invalid choice" in capsys.readouterr().err
