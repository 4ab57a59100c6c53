"""``robotol autofix --yield`` and ``robotol transfer --yield`` (issue 28), against the independent
Monte Carlo oracle of :mod:`tests.cli.test_allocate_yield` (closed-form D-H rows, deviations drawn
in mm/rad with their own seeds, Wilson intervals).

The set to fix is robot A's worst-case allocation with every tolerance multiplied by 5 (the worst
case then lies far outside r and about 12 % of robots fall outside at the worst pose).
"""

from __future__ import annotations

import json

import pytest

from robotol.app.cli import main
from robotol.core.io.project import load_project, load_sample, save_project
from robotol.core.model import Tolerance
from tests.cli.test_allocate_yield import _oracle, _run

TARGET = 0.9973
ORACLE_ROBOTS = 100_000


@pytest.fixture(scope="module")
def widened(tmp_path_factory) -> str:
    project = load_sample("robot-a")
    study = project.main
    wide = {pid: Tolerance(5 * t.lower, 5 * t.upper) for pid, t in study.robot.tolerances().items()}
    path = tmp_path_factory.mktemp("yield") / "a5.robotol.json"
    save_project(project.replace_study(0, study.with_robot(study.robot.with_tolerances(wide))), path)
    return str(path)


def _outside_fractions(robot, poses, radius, law, seed):
    """The oracle's (fraction outside, Wilson interval) per pose."""
    return _oracle(robot, poses, radius, law, robots=ORACLE_ROBOTS, seed=seed)


@pytest.mark.parametrize("law", ["normal", "uniform"])
def test_autofix_yield_narrows_until_an_independent_oracle_finds_the_target(tmp_path, widened, law):
    out = tmp_path / "fixed.robotol.json"
    code, text = _run(["autofix", widened, "--yield", str(TARGET), "--distribution", law,
                       "--yield-samples", "20000", "--scope", "survey", "--json", "-o", str(out)])
    assert code == 0
    doc = json.loads(text)
    block = doc["yield"]
    assert block["target"] == TARGET
    assert block["distribution"] == law
    assert block["sigmas"] == (3.0 if law == "normal" else None)
    assert all({"predicted", "interval", "samples"} <= set(p) for p in block["poses"])
    assert all(p["predicted"] >= TARGET for p in block["poses"])
    assert len(block["steps"]) > 2
    assert block["steps"][-1]["verified"]
    assert doc["cost"] > block["cost_before"]

    before = load_project(widened).main
    after = load_project(out).main
    assert load_project(out).statistics.link.shape == law
    # the input set really fails the target somewhere (the oracle's whole interval above 1 - Y) ...
    given = _outside_fractions(before.robot, before.poses, before.radius, law, seed=9191)
    assert max(low for low, _ in given) > 1 - TARGET
    # ... the fixed set reaches it at every pose (the interval reaches down to 1 - Y or below) ...
    fixed = _outside_fractions(after.robot, after.poses, after.radius, law, seed=9292)
    assert all(low <= 1 - TARGET for low, _ in fixed)
    # ... without narrowing everything far past the target (the worst pose is still near it).
    assert max(high for _, high in fixed) > 0.2 * (1 - TARGET)
    # only narrowed, never loosened or shifted
    for pid, tol in after.robot.tolerances().items():
        old = before.robot.tolerances()[pid]
        assert old.lower - 1e-12 <= tol.lower <= tol.upper <= old.upper + 1e-12
        assert tol.center == pytest.approx(old.center, abs=1e-12)


def test_autofix_yield_keeps_a_set_that_meets_the_target_and_prints_text(capsys):
    code, text = _run(["autofix", "sample:robot-a", "--yield", str(TARGET), "--yield-samples", "5000",
                       "--scope", "survey", "--json"])
    assert code == 0
    doc = json.loads(text)
    assert len(doc["yield"]["steps"]) == 1
    assert doc["yield"]["steps"][0]["changed"] == []
    given = load_sample("robot-a").main.robot.tolerances()
    assert doc["tolerances"] == {pid: [t.lower, t.upper] for pid, t in given.items()}
    code, text = _run(["autofix", "sample:robot-a", "--yield", str(TARGET), "--yield-samples", "5000",
                       "--scope", "survey"])
    assert code == 0
    assert "Verdict: target reached" in text
    assert "independent" in text


def test_autofix_yield_refusals(capsys):
    assert main(["autofix", "sample:robot-a", "--yield", "1.5"]) == 2
    assert "--yield must be" in capsys.readouterr().err
    assert main(["autofix", "sample:robot-a", "--yield", "0.99", "--scope", "workspace"]) == 2
    assert "survey poses" in capsys.readouterr().err


def test_transfer_yield_fixes_each_target_checked_by_the_oracle(tmp_path, widened):
    out = tmp_path / "family.robotol.json"
    code, text = _run(["transfer", widened, "--target", "sample:robot-b", "--radius", "0.5",
                       "--yield", str(TARGET), "--yield-samples", "10000", "--scope", "survey",
                       "--json", "-o", str(out)])
    assert code == 0
    doc = json.loads(text)
    robot_doc = doc["robots"][0]
    assert robot_doc["yield"]["target"] == TARGET
    assert doc["yield"] == robot_doc["yield"]
    assert robot_doc["check"]["max_distance"] > 0.5  # the similarity result alone fails the worst case
    assert robot_doc["transfer_tolerances"] != robot_doc["tolerances"]
    for pid, (low, high) in robot_doc["tolerances"].items():
        t_low, t_high = robot_doc["transfer_tolerances"][pid]
        assert t_low - 1e-12 <= low <= high <= t_high + 1e-12
    saved = load_project(out)
    target = saved.studies[1]
    assert target.radius == 0.5
    assert target.robot.tolerances() == {pid: Tolerance(*v) for pid, v in robot_doc["tolerances"].items()}
    fixed = _outside_fractions(target.robot, target.poses, target.radius, "normal", seed=9393)
    assert all(low <= 1 - TARGET for low, _ in fixed)
    assert max(high for _, high in fixed) > 0.2 * (1 - TARGET)
