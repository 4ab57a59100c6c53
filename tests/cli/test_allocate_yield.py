"""``robotol allocate --yield`` (issue 28), checked by an independent Monte Carlo oracle.

The oracle is written here on its own: the standard D-H row matrix in closed form applied to the
tool point, deviations drawn directly in mm/rad (σ = half-width / 3 for the normal law, the band
for the uniform law) with seeds unrelated to the allocation's, 200,000 robots per pose, and a
Wilson interval of its own.
"""

from __future__ import annotations

import contextlib
import io
import json
import math

import numpy as np
import pytest

from robotol.app.cli import main
from robotol.core.io.project import load_project
from robotol.core.serial.check import check_study

ORACLE_ROBOTS = 200_000


def _run(args: list[str]) -> tuple[int, str]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(args)
    return code, out.getvalue()


def _oracle_distances(robot, q, draws: dict[str, np.ndarray]) -> np.ndarray:
    """Distance of each robot's tool point from the nominal one, standard D-H rows in closed form."""
    n = len(next(iter(draws.values())))

    def point(dev):
        x, y, z = (np.full(n, robot.tool[i], dtype=float) for i in range(3))
        for i in reversed(range(robot.dof)):
            j = robot.joints[i]
            k = i + 1
            theta = j.theta + q[i] + dev.get(f"q{k}", 0.0) + dev.get(f"theta{k}", 0.0)
            d = j.d + dev.get(f"d{k}", 0.0)
            a = j.a + dev.get(f"a{k}", 0.0)
            alpha = j.alpha + dev.get(f"alpha{k}", 0.0)
            ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
            x, y, z = (ct * x - st * ca * y + st * sa * z + a * ct,
                       st * x + ct * ca * y - ct * sa * z + a * st,
                       sa * y + ca * z + d)
        return np.stack([x, y, z], axis=1)

    return np.linalg.norm(point(draws) - point({})[:1], axis=1)


def _wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def _oracle(robot, poses, radius, law: str, robots: int = ORACLE_ROBOTS, seed: int = 424242):
    tolerances = robot.tolerances()
    intervals = []
    for k, q in enumerate(poses):
        rng = np.random.default_rng([seed, k])
        draws = {}
        for pid, tol in tolerances.items():
            if law == "normal":
                draws[pid] = rng.normal(tol.center, tol.half_width / 3.0, robots)
            else:
                draws[pid] = rng.uniform(tol.lower, tol.upper, robots)
        outside = int(np.count_nonzero(_oracle_distances(robot, q, draws) > radius))
        intervals.append(_wilson(outside, robots))
    return intervals


@pytest.fixture(scope="module")
def worst_case_cost() -> float:
    code, text = _run(["allocate", "sample:robot-a", "--scope", "survey", "--json"])
    assert code == 0
    return float(json.loads(text)["cost"])


@pytest.mark.parametrize("law", ["normal", "uniform"])
def test_yield_0_9973_cheaper_than_worst_case_and_verified_by_an_independent_oracle(tmp_path, law,
                                                                                   worst_case_cost):
    out = tmp_path / "out.robotol.json"
    extra = [] if law == "normal" else ["--distribution", "uniform"]
    code, text = _run(["allocate", "sample:robot-a", "--scope", "survey", "--yield", "0.9973", *extra,
                       "--json", "-o", str(out)])
    assert code == 0
    doc = json.loads(text)
    block = doc["yield"]
    assert block["target"] == 0.9973
    assert block["distribution"] == law
    assert (block["sigmas"] == 3.0) if law == "normal" else block["sigmas"] is None
    assert doc["cost"] < worst_case_cost
    assert block["worst_case_cost"] == pytest.approx(worst_case_cost)
    assert len(block["poses"]) == 10
    for pose in block["poses"]:
        low, high = pose["interval"]
        assert low <= pose["predicted"] <= high
        assert pose["samples"] == 200_000
        assert high >= 0.9973
    # the written set, sampled by the oracle: the 95 % interval of the fraction outside reaches 0.27 %
    study = load_project(str(out)).main
    assert study.robot.tolerances() == load_project(str(out)).main.robot.tolerances()
    for low, _high in _oracle(study.robot, study.poses, study.radius, law):
        assert low <= 0.0027
    # the statistical set's exact worst case is shown, and it is the exact check's
    exact = check_study(study, levels=3)
    assert block["exact_worst_case"]["max_distance"] == pytest.approx(exact.max_distance)
    assert block["exact_worst_case"]["beyond_r"] == pytest.approx(exact.max_distance - 1.0)
    assert exact.max_distance > 1.0  # a yield allocation does not hold in the worst case, and says so


#: Robots per pose of the importance-sampling verification below: a quarter of the default
#: 200,000 (the tests above check the default) keeps its intervals about 10 times narrower than
#: the 6e-5 asked, at half the test's time.
IS_SAMPLES = 50_000


def test_yield_0_99994_verified_by_importance_sampling_within_its_distance_to_one(tmp_path):
    code, text = _run(["allocate", "sample:robot-a", "--scope", "survey", "--yield", "0.99994",
                       "--yield-samples", str(IS_SAMPLES), "--json"])
    assert code == 0
    block = json.loads(text)["yield"]
    assert block["verdict"] in ("verified", "consistent")
    for pose in block["poses"]:
        low, high = pose["interval"]
        assert high - low <= 1 - 0.99994
        assert pose["method"] == "importance sampling"
        assert pose["samples"] == IS_SAMPLES
        assert pose["pilot_samples"] == 3 * IS_SAMPLES // 10  # three pilot runs of 10 % each
    # an oracle of 500,000 plain robots at the worst pose agrees with the importance sampling
    tolerances = {pid: tuple(v) for pid, v in json.loads(text)["tolerances"].items()}
    study = load_project("sample:robot-a").main
    from robotol.core.model import Tolerance

    robot = study.robot.with_tolerances({p: Tolerance(*v) for p, v in tolerances.items()}, clear=True)
    worst = block["poses"][block["worst_pose"]]
    (low, high), = _oracle(robot, [worst["q"]], 1.0, "normal", robots=500_000, seed=77)
    is_low, is_high = (1 - worst["interval"][1], 1 - worst["interval"][0])
    assert low <= is_high
    assert is_low <= high


def test_yield_text_output_and_refusals(tmp_path):
    code, text = _run(["allocate", "sample:robot-a", "--scope", "survey", "--yield", "0.99",
                       "--yield-samples", "20000"])
    assert code == 0
    assert "allocation to a yield of 0.99" in text
    assert "Assumptions: deviations independent" in text
    assert "Exact worst case of this set" in text
    assert "saving" in text
    assert main(["allocate", "sample:robot-a", "--yield", "1.5"]) == 2
    assert main(["allocate", "sample:robot-a", "--yield", "0.99", "--distribution", "uniform",
                 "--sigmas", "4"]) == 2


def test_project_target_is_the_default_and_worst_case_overrides_it(tmp_path):
    import dataclasses

    from robotol.core.distributions import StatisticalSettings
    from robotol.core.io.project import save_project

    path = tmp_path / "p.robotol.json"
    project = dataclasses.replace(load_project("sample:robot-a"), statistics=StatisticalSettings(target=0.99))
    save_project(project, path)
    code, text = _run(["allocate", str(path), "--scope", "survey", "--yield-samples", "5000", "--json"])
    assert code == 0
    assert json.loads(text)["yield"]["target"] == 0.99
    code, text = _run(["allocate", str(path), "--scope", "survey", "--worst-case", "--json"])
    assert code == 0
    assert "yield" not in json.loads(text)
    assert main(["allocate", str(path), "--worst-case", "--yield", "0.9"]) == 2
