"""A Monte Carlo check of a whole study: every survey pose, the outside fraction pooled (pure, no Qt).

Each pose is sampled by :func:`robotol.core.serial.monte_carlo.monte_carlo` (each tolerance
drawn independently, exact forward kinematics per sample); the study's share
outside r pools the poses' counts, with the Wilson score 95 % interval
(Wilson 1927) of that share. Unlike the exact check this is an estimate: no
sample outside does not prove that no combination is outside. It runs at any
number of toleranced parameters, where the exact check's 3^P combinations are
over the budget. With the study's orientation limit each sample's tool-frame rotation
angle is checked too, and a sample failing either limit counts as outside. Distances
in mm, angles in rad.

With no sample outside, the readable bound is the exact one-sided 95 % upper bound of the
outside share, 1 − 0.05^(1/n) (Clopper & Pearson 1934 at k = 0; ≈ 3/n, the "rule of three"):
0 of 1,000,000 gives 3.0e-4 %. :attr:`MonteCarloStudy.histogram` is the distribution of the
sampled distances (a bounded sample of each pose, drawn the same way), and
:meth:`MonteCarloStudy.to_dict` / :func:`monte_carlo_study_from_dict` store a study in a
project file.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from robotol.core.model import RobotStudy
from robotol.core.progress import ProgressCallback, wrap_progress
from robotol.core.serial.kinematics import forward
from robotol.core.serial.monte_carlo import MonteCarloResult, monte_carlo

#: z of a two-sided 95 % interval.
Z_95 = 1.959963984540054
#: Samples per pose the distance histogram draws (at most the study's own samples per pose).
HISTOGRAM_SAMPLES = 20_000
#: Bins of the distance histogram, from 0 to a little past the larger of r and the largest distance.
HISTOGRAM_BINS = 40


@dataclass(frozen=True)
class DistanceHistogram:
    """Counts of sampled distances from the nominal tool point, pooled over the poses.

    ``edges`` (mm, ``len(counts) + 1`` of them) and ``counts``; ``per_pose`` samples of
    each pose, drawn as the study draws them (same distribution and seed), not counted twice.
    """

    edges: tuple[float, ...]
    counts: tuple[int, ...]
    per_pose: int

    @property
    def samples(self) -> int:
        """Samples binned, over all poses."""
        return sum(self.counts)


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
    #: The distribution of the sampled distances (None in a study stored without one).
    histogram: DistanceHistogram | None = None

    @property
    def outside_upper_bound(self) -> float:
        """The 95 % upper bound of the outside share.

        Exact and one-sided, 1 − 0.05^(1/n), when no sample is outside; otherwise the
        upper end of the Wilson :attr:`outside_interval`.
        """
        if self.outside == 0 and self.samples > 0:
            return -math.expm1(math.log(0.05) / self.samples)
        return self.outside_interval[1]

    def to_dict(self) -> dict[str, object]:
        """A JSON-ready document (read back by :func:`monte_carlo_study_from_dict`)."""
        return {
            "robot": self.robot, "radius": self.radius, "angle_limit": self.angle_limit,
            "settings": {"distribution": self.settings.distribution, "samples": self.settings.samples,
                         "seed": self.settings.seed},
            "poses": [{"q": list(p.q), "samples": p.samples, "outside": p.outside,
                       "max_distance": p.max_distance, "mean_distance": p.mean_distance,
                       "outside_interval": list(p.outside_interval), "distribution": p.distribution,
                       "angle_limit": p.angle_limit, "max_angle": p.max_angle,
                       "outside_angle": p.outside_angle} for p in self.poses],
            "histogram": None if self.histogram is None else {
                "edges": list(self.histogram.edges), "counts": list(self.histogram.counts),
                "per_pose": self.histogram.per_pose},
        }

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
                           angle_limit=study.max_angle, histogram=distance_histogram(study, settings))


def distance_histogram(study: RobotStudy, settings: MonteCarloSettings,
                       per_pose: int = HISTOGRAM_SAMPLES) -> DistanceHistogram:
    """The distances of ``min(per_pose, settings.samples)`` samples of each pose, binned (mm).

    Drawn as :func:`robotol.core.serial.monte_carlo.monte_carlo` draws (each tolerance independently,
    uniform or normal with σ = width/6 clipped, pose k seeded ``seed + k``); exact forward
    kinematics per sample. The bins run from 0 to 1.05 × max(r, largest distance), r one of
    their edges.
    """
    count = min(per_pose, settings.samples)
    tolerances = study.robot.tolerances()
    distances = []
    for k, q in enumerate(study.poses):
        rng = np.random.default_rng(None if settings.seed is None else settings.seed + k)
        dev = {}
        for pid, tol in tolerances.items():
            if settings.distribution == "uniform":
                dev[pid] = rng.uniform(tol.lower, tol.upper, count)
            else:
                dev[pid] = np.clip(rng.normal(tol.center, tol.width / 6.0, count), tol.lower, tol.upper)
        q_arr = np.asarray(q, dtype=float)
        nominal = forward(study.robot, q_arr)[:3, 3]
        frames = forward(study.robot, np.broadcast_to(q_arr, (count, study.robot.dof)), dev)
        distances.append(np.linalg.norm(frames[:, :3, 3] - nominal, axis=-1))
    pooled = np.concatenate(distances) if distances else np.zeros(0)
    top = 1.05 * max(study.radius, float(pooled.max()) if pooled.size else 0.0)
    # r is a bin edge: every bin lies wholly inside or wholly beyond r.
    inside = int(np.clip(round(HISTOGRAM_BINS * study.radius / top), 1, HISTOGRAM_BINS - 1))
    edges = np.concatenate([np.linspace(0.0, study.radius, inside + 1),
                            np.linspace(study.radius, top, HISTOGRAM_BINS - inside + 1)[1:]])
    counts, _ = np.histogram(pooled, bins=edges)
    return DistanceHistogram(tuple(float(e) for e in edges), tuple(int(c) for c in counts), count)


def monte_carlo_study_from_dict(doc: Mapping[str, Any]) -> MonteCarloStudy:
    """The study a :meth:`MonteCarloStudy.to_dict` document holds.

    Raises KeyError, TypeError or ValueError for a malformed document.
    """
    settings = doc["settings"]
    poses = tuple(MonteCarloResult(
        q=tuple(float(v) for v in p["q"]), samples=int(p["samples"]), outside=int(p["outside"]),
        max_distance=float(p["max_distance"]), mean_distance=float(p["mean_distance"]),
        outside_interval=(float(p["outside_interval"][0]), float(p["outside_interval"][1])),
        distribution=str(p["distribution"]),
        angle_limit=None if p.get("angle_limit") is None else float(p["angle_limit"]),
        max_angle=None if p.get("max_angle") is None else float(p["max_angle"]),
        outside_angle=None if p.get("outside_angle") is None else int(p["outside_angle"]),
    ) for p in doc["poses"])
    if not poses or any(p.samples < 1 or not 0 <= p.outside <= p.samples for p in poses):
        raise ValueError("a Monte Carlo study needs poses with 0 <= outside <= samples")
    hist = doc.get("histogram")
    histogram = None
    if hist is not None:
        edges = tuple(float(e) for e in hist["edges"])
        counts = tuple(int(c) for c in hist["counts"])
        if len(edges) != len(counts) + 1 or any(c < 0 for c in counts):
            raise ValueError("a histogram needs one more edge than counts, and counts >= 0")
        histogram = DistanceHistogram(edges, counts, int(hist["per_pose"]))
    return MonteCarloStudy(
        robot=str(doc["robot"]), radius=float(doc["radius"]),
        settings=MonteCarloSettings(settings["distribution"], int(settings["samples"]),
                                    None if settings.get("seed") is None else int(settings["seed"])),
        poses=poses, angle_limit=None if doc.get("angle_limit") is None else float(doc["angle_limit"]),
        histogram=histogram)
