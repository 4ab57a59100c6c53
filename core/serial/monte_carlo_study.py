"""A Monte Carlo check of a whole study: every survey pose, the outside fraction pooled (pure, no Qt).

Each pose is sampled by :func:`robotol.core.serial.check.monte_carlo` (each tolerance
drawn independently, exact forward kinematics per sample); the study's share
outside r pools the poses' counts, with the Wilson score 95 % interval
(Wilson 1927) of that share. Unlike the exact check this is an estimate: no
sample outside does not prove that no combination is outside. It runs at any
number of toleranced parameters, where the exact check's 3^P combinations are
over the budget. With the study's orientation limit each sample's tool-frame rotation
angle is checked too, and a sample failing either limit counts as outside. Distances
in mm, angles in rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from robotol.core.model import RobotStudy
from robotol.core.progress import ProgressCallback, wrap_progress
from robotol.core.serial.check import MonteCarloResult, monte_carlo

#: z of a two-sided 95 % interval.
Z_95 = 1.959963984540054


@dataclass(frozen=True)
class MonteCarloSettings:
    """How each pose is sampled.

    ``distribution`` is ``"uniform"`` or ``"normal"`` (σ = width/6), ``samples`` per pose, and
    the random ``seed`` (None: a fresh one).
    """

    distribution: Literal["uniform", "normal"] = "uniform"
    samples: int = 100_000
    seed: int | None = 0

    def __post_init__(self) -> None:
        if self.distribution not in ("uniform", "normal"):
            raise ValueError(f"distribution must be 'uniform' or 'normal', got {self.distribution!r}")
        if isinstance(self.samples, bool) or not isinstance(self.samples, int) or self.samples < 1:
            raise ValueError(f"samples per pose must be a whole number >= 1, got {self.samples!r}")


@dataclass(frozen=True)
class MonteCarloStudy:
    """The Monte Carlo check of every survey pose of one robot."""

    robot: str
    radius: float
    settings: MonteCarloSettings
    poses: tuple[MonteCarloResult, ...]
    #: The orientation limit, rad (None: position only).
    angle_limit: float | None = None

    @property
    def samples(self) -> int:
        """Samples drawn over all poses."""
        return sum(p.samples for p in self.poses)

    @property
    def outside(self) -> int:
        """Samples whose tool point lies outside r (or beyond the angle limit), over all poses."""
        return sum(p.outside for p in self.poses)

    @property
    def outside_fraction(self) -> float:
        """The pooled fraction of samples outside r."""
        return self.outside / self.samples if self.samples else 0.0

    @property
    def outside_interval(self) -> tuple[float, float]:
        """Wilson 95 % interval of the pooled outside fraction."""
        return wilson_interval(self.outside, self.samples)

    @property
    def max_distance(self) -> float:
        """The largest sampled distance from the nominal tool point, mm."""
        return max((p.max_distance for p in self.poses), default=0.0)

    @property
    def max_angle(self) -> float | None:
        """The largest sampled rotation-error angle, rad (None without an angle limit)."""
        angles = [p.max_angle for p in self.poses if p.max_angle is not None]
        return max(angles) if angles else None

    @property
    def outside_angle(self) -> int | None:
        """Samples beyond the angle limit, over all poses (None without a limit)."""
        counts = [p.outside_angle for p in self.poses if p.outside_angle is not None]
        return sum(counts) if counts else None

    @property
    def worst_pose(self) -> int:
        """Index (from 0) of the pose with the largest sampled distance."""
        return max(range(len(self.poses)), key=lambda k: self.poses[k].max_distance, default=0)


def wilson_interval(outside: int, samples: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval of ``outside / samples`` (both ends in [0, 1])."""
    if samples <= 0:
        return 0.0, 1.0
    p = outside / samples
    denominator = 1 + z * z / samples
    centre = (p + z * z / (2 * samples)) / denominator
    half = z * math.sqrt(p * (1 - p) / samples + z * z / (4 * samples * samples)) / denominator
    return max(0.0, centre - half), min(1.0, centre + half)


def monte_carlo_study(study: RobotStudy, settings: MonteCarloSettings | None = None,
                      progress: ProgressCallback | None = None) -> MonteCarloStudy:
    """Sample every survey pose of ``study``; pose k uses seed ``settings.seed + k`` (if set).

    Raises
    ------
    ValueError
        The study has no survey pose or no toleranced parameter.
    """
    if not study.poses:
        raise ValueError(f"robot {study.robot.name!r} has no survey pose to sample")
    if not study.robot.tolerances():
        raise ValueError(f"robot {study.robot.name!r} has no toleranced parameter to sample")
    settings = settings or MonteCarloSettings()
    count = len(study.poses)
    results = []
    for k, q in enumerate(study.poses):
        seed = None if settings.seed is None else settings.seed + k
        results.append(monte_carlo(study.robot, q, study.radius, samples=settings.samples,
                                   distribution=settings.distribution, seed=seed,
                                   progress=wrap_progress(progress, k / count, (k + 1) / count),
                                   max_angle=study.max_angle))
    return MonteCarloStudy(study.robot.name, study.radius, settings, tuple(results),
                           angle_limit=study.max_angle)
