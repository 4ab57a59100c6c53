"""core.verification.verify_study: each scope runs what it asks, and one combined verdict.

The oracles are the parts themselves, run independently: the survey check, the grid-to-box gap and
the workspace certificate; the combined verdict and exit code follow DESIGN.md's table.
"""

from __future__ import annotations

import dataclasses

import pytest

from robotol.core.io.project import load_project
from robotol.core.model import Tolerance
from robotol.core.serial.check import check_study
from robotol.core.verification import EXIT_CODES, VERDICTS, verify_study
from robotol.core.workspace.box_gap import grid_gap
from robotol.core.workspace.certificate import certify_workspace

TABLE_11 = {"d1": 0.15, "a1": 0.15, "a2": 0.15, "a3": 0.15, "d4": 0.15, "d6": 0.15,
            "q1": 0.000393, "q2": 0.000393, "q3": 0.000393, "q4": 0.000314, "q5": 0.000314,
            "q6": 0.000314}


@pytest.fixture(scope="module")
def study():
    return load_project("sample:robot-a").main


def test_survey_scope_is_the_check_and_its_gaps(study):
    v = verify_study(study, scope="survey", levels=2)
    check = check_study(study, levels=2)
    assert v.scope == "survey"
    assert v.certificate is None
    assert v.check.max_distance == check.max_distance
    assert [p.outside for p in v.check.poses] == [p.outside for p in check.poses]
    assert len(v.gaps) == len(study.poses)
    first = grid_gap(study.robot, study.poses[0], study.radius, levels=2)
    assert v.gaps[0].box_upper_bound == first.box_upper_bound
    assert v.verdict == ("pass" if check.passed else "fails")
    assert v.exit_code == EXIT_CODES[v.verdict]
    assert v.headline().startswith("PASS at the 10 survey poses")


def test_a_small_budget_is_not_proven_and_never_a_failure(study):
    v = verify_study(study, scope="workspace", levels=2, budget=3, gaps=False)
    alone = certify_workspace(study.robot, study.radius, levels=2, budget=3)
    assert v.certificate is not None
    assert v.certificate.verdict == alone.verdict == "undecided"
    assert v.certificate.upper_bound == alone.upper_bound
    assert v.check.passed
    assert v.verdict == "not_proven"
    assert not v.passed
    assert v.exit_code == 4
    assert "NOT PROVEN" in v.headline()
    assert "FAIL" not in v.headline().replace("no pose above r found", "")


def test_a_pose_outside_fails_in_both_scopes(study):
    loose = study.robot.with_tolerances({p: Tolerance.symmetric(1.5 * h) for p, h in TABLE_11.items()})
    failing = dataclasses.replace(study, robot=loose)
    for scope in ("survey", "workspace"):
        v = verify_study(failing, scope=scope, levels=2, budget=50, gaps=False)
        assert not v.check.passed
        assert v.verdict == "fails"
        assert v.exit_code == 1
        assert v.headline().startswith("FAILS")


def test_nothing_to_verify_runs_no_certificate(study):
    bare = dataclasses.replace(study, robot=study.robot.with_tolerances({}, clear=True))
    v = verify_study(bare, scope="workspace")
    assert v.verdict == "nothing"
    assert v.exit_code == 3
    assert v.certificate is None
    assert v.gaps == ()


def test_every_verdict_has_an_exit_code():
    assert set(VERDICTS) == set(EXIT_CODES)
