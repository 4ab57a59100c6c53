"""Monte Carlo of a tolerance set at one pose: random deviations through exact kinematics.

Each toleranced parameter is drawn independently inside its interval (uniform, or normal with the
interval = ±3σ), and the sampled tool points give the fraction outside r with its Wilson interval.
Units: mm and rad.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from robotol.core.model import SerialRobot
from robotol.core.progress import ProgressCallback, report
from robotol.core.serial.kinematics import forward
from robotol.core.serial.rotation_split import rotation_angle

__all__ = ["MonteCarloResult", "monte_carlo"]


@dataclass(frozen=True)
class MonteCarloResult:
    """Random deviations within the tolerances at one pose."""

    q: tuple[float, ...]
    samples: int
    outside: int
    max_distance: float
    mean_distance: float
    #: Wilson 95 % confidence interval of the outside fraction.
    outside_interval: tuple[float, float]
    distribution: str
    #: The orientation limit, rad; with it ``outside`` counts samples failing either limit.
    angle_limit: float | None = None
    #: Largest sampled angle of the tool frame's rotation error, rad (None without a limit).
    max_angle: float | None = None
    #: Samples turned by more than the limit (None without a limit).
    outside_angle: int | None = None

    @property
    def outside_fraction(self) -> float:
        """Share of the samples outside r (0..1)."""
        return self.outside / self.samples


def _wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    p = k / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def monte_carlo(
    robot: SerialRobot,
    q: Sequence[float],
    radius: float,
    *,
    samples: int = 100_000,
    distribution: Literal["uniform", "normal"] = "uniform",
    seed: int | None = 0,
    chunk: int = 50_000,
    progress: ProgressCallback | None = None,
    max_angle: float | None = None,
) -> MonteCarloResult:
    """Monte Carlo check: each tolerance sampled independently, exact FK per sample.

    ``uniform`` draws over the interval; ``normal`` centres a normal on the
    interval with σ = width/6 (±3σ spans it) and clips to the interval. With
    ``max_angle`` (rad) each sample's tool-frame rotation angle is checked too.
    """
    if samples < 1:
        raise ValueError(f"samples must be >= 1, got {samples}")
    if distribution not in ("uniform", "normal"):
        raise ValueError(f"distribution must be 'uniform' or 'normal', got {distribution!r}")
    rng = np.random.default_rng(seed)
    tolerances = robot.tolerances()
    q_arr = np.asarray(q, dtype=float)
    if max_angle is not None and not 0 < max_angle <= math.pi:
        raise ValueError(f"max_angle must be > 0 and <= pi rad, got {max_angle}")
    nominal = forward(robot, q_arr)
    p0, r0 = nominal[:3, 3], nominal[:3, :3]
    outside, worst, total = 0, 0.0, 0.0
    outside_angle, worst_angle = 0, 0.0
    done = 0
    while done < samples:
        n = min(chunk, samples - done)
        dev = {}
        for pid, tol in tolerances.items():
            if distribution == "uniform":
                dev[pid] = rng.uniform(tol.lower, tol.upper, n)
            else:
                dev[pid] = np.clip(rng.normal(tol.center, tol.width / 6.0, n), tol.lower, tol.upper)
        frames = forward(robot, np.broadcast_to(q_arr, (n, robot.dof)), dev)
        dist = np.linalg.norm(frames[:, :3, 3] - p0, axis=-1)
        beyond = dist > radius
        if max_angle is not None:
            angle = rotation_angle(r0.T @ frames[:, :3, :3])
            outside_angle += int(np.count_nonzero(angle > max_angle))
            worst_angle = max(worst_angle, float(angle.max()))
            beyond |= angle > max_angle
        outside += int(np.count_nonzero(beyond))
        worst = max(worst, float(dist.max()))
        total += float(dist.sum())
        done += n
        report(progress, done, samples)
    return MonteCarloResult(
        q=tuple(float(v) for v in q), samples=samples, outside=outside, max_distance=worst,
        mean_distance=total / samples, outside_interval=_wilson(outside, samples),
        distribution=distribution, angle_limit=max_angle,
        max_angle=worst_angle if max_angle is not None else None,
        outside_angle=outside_angle if max_angle is not None else None,
    )


# ---- Linear bounds
