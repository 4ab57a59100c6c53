"""Yield of a tolerance set: the fraction of built robots whose tool point stays inside r.

Every toleranced parameter deviates independently, ``δ_i = c_i + h_i · u_i`` (centre ``c``,
half-width ``h``, standardised ``u`` from the law of :mod:`robotol.core.distributions`). At one
pose ``q`` a robot is *inside* when its tool point lies within ``r`` of the nominal one (serial
paper Eq. 2's error, taken exactly, not linearised) and, when the study sets an orientation
limit, its tool frame is turned by at most that angle. The **yield** at ``q`` is the probability
of inside; its complement, the *fraction outside*, is what is estimated.

Three estimators, all pure numpy and deterministic given a seed:

* :func:`fast_outside` (for ranking and for the allocation's optimiser): the error linearised,
  ``e ≈ J δ`` (J the parameter Jacobian), and ``Q = |e|²`` fitted by a scaled χ² ``g·χ²_ν``
  with the exact mean and variance of Q under the laws (two moments, including the fourth
  cumulants of bounded laws; Welch–Satterthwaite). Smooth in the half-widths; an estimate only.
* plain Monte Carlo through exact forward kinematics, with the Clopper–Pearson 95 % interval
  (``scipy.stats.beta``) of the fraction outside;
* **importance sampling** for small fractions (below about 200 / samples): the robots are drawn
  from a *defensive mixture* (Hesterberg 1995) ``g = α f + (1 − α) h`` of the true law ``f`` and a
  widened one ``h``, each failing robot weighted by ``f/g ≤ 1/α``. Every law is written as a
  function of a standard normal (``u = F⁻¹(Φ(z))``, a Gaussian copula), and ``h`` inflates ``z``
  by λ only in the (at most 3, or 6 with an orientation limit) directions that move the
  linearised error (:func:`error_subspace`), so the weights depend on those few coordinates only. The
  widening is picked among three by pilot runs (smallest estimated relative variance). The
  interval is the normal one of the weighted mean (its standard error from the sample); with no
  failing robot at all it is ``[0, CP_upper(0, n) / α]``, a bound that holds because every
  weight is at most ``1/α``.

The forward kinematics is :func:`robotol.core.serial.kinematics.chain_motions` compiled per pose:
the motions no deviation touches are multiplied once into constant transforms, the tool point
(and the tool frame's axes) are carried from the tool back to the base, one cheap rotation or
translation per toleranced motion and sample. Units: mm and rad.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray
from scipy import special, stats

from robotol.core.distributions import StatisticalSettings, ToleranceDistribution
from robotol.core.model import RobotStudy, SerialRobot, Tolerance
from robotol.core.progress import ProgressCallback, report, wrap_progress
from robotol.core.serial.kinematics import (
    chain_motions,
    elementary_matrices,
    forward,
    motion_values,
    orientation_jacobian,
    parameter_jacobian,
)

Array = NDArray[np.float64]
Method = Literal["auto", "monte carlo", "importance sampling"]

#: z of a two-sided 95 % interval.
Z_95 = 1.959963984540054
#: Share of the true law in the importance-sampling mixture (every weight ≤ 1/α).
DEFENSIVE_SHARE = 0.1
#: Plain Monte Carlo is used when the fast estimate expects at least this many robots outside.
PLAIN_HITS = 200
#: Samples per chunk of the exact forward kinematics (bounds memory).
CHUNK = 20_000
#: The widenings λ of the error subspace tried by the pilot runs.
_WIDENINGS: tuple[float, ...] = (2.0, 3.0, 4.0)
_PILOT_SHARE = 0.1


# ---- Exact forward kinematics of many robots at one pose


@dataclass(frozen=True)
class _Step:
    kind: str  # "M": constant transform, "R"/"T": a toleranced rotation/translation
    axis: int
    value: float
    columns: tuple[int, ...]
    matrix: Array | None = None


class PoseKinematics:
    """The tool point (and frame) of many deviated robots at one pose ``q``, exactly.

    ``param_ids`` name the columns of the deviation matrices passed to :meth:`evaluate`.
    """

    def __init__(self, robot: SerialRobot, q: Sequence[float], param_ids: Sequence[str]) -> None:
        self.param_ids = tuple(param_ids)
        q_arr = np.asarray(q, dtype=float)
        column = {pid: k for k, pid in enumerate(self.param_ids)}
        values = motion_values(robot, q_arr)
        steps: list[_Step] = []
        constant = np.eye(4) if robot.base is None else np.array(robot.base, dtype=float)
        seen: set[str] = set()
        for motion, value in zip(chain_motions(robot), values, strict=True):
            cols = tuple(column[p] for p in motion.param_ids if p in column)
            seen.update(p for p in motion.param_ids if p in column)
            if not cols:
                constant = constant @ elementary_matrices(motion.kind, motion.axis, float(value))
                continue
            steps.append(_Step("M", 0, 0.0, (), constant))
            steps.append(_Step(motion.kind, motion.axis, float(value), cols))
            constant = np.eye(4)
        nominal = forward(robot, q_arr)
        frame = np.eye(4) if robot.flange is None else np.array(robot.flange, dtype=float)
        point = np.eye(4)
        point[:3, 3] = robot.tool
        steps.append(_Step("M", 0, 0.0, (), constant @ frame @ point))
        missing = set(self.param_ids) - seen
        if missing:
            raise ValueError(f"robot {robot.name!r} has no parameter {', '.join(sorted(missing))}")
        self._steps = tuple(steps)
        self.nominal_point: Array = nominal[:3, 3].copy()
        self.nominal_rotation: Array = nominal[:3, :3].copy()

    def evaluate(self, deviations: Array, *, rotations: bool = False) -> tuple[Array, Array | None]:
        """Tool points, shape (n, 3) mm, and tool rotations (n, 3, 3) if ``rotations``.

        ``deviations`` has shape (n, len(param_ids)): mm for lengths, rad for angles. The
        coordinates are carried as separate rows (elementwise arithmetic only: no small
        matrix products, which are slow per sample).
        """
        dev = np.asarray(deviations, dtype=float)
        n = dev.shape[0]
        last = self._steps[-1].matrix
        assert last is not None
        p = [np.full(n, last[i, 3]) for i in range(3)]
        rot = [[np.full(n, last[i, j]) for j in range(3)] for i in range(3)] if rotations else None
        for step in reversed(self._steps[:-1]):
            if step.kind == "M":
                m = step.matrix
                assert m is not None
                p = [_combine(m[i], p, m[i, 3]) for i in range(3)]
                if rot is not None:
                    rot = [[_combine(m[i], [rot[0][j], rot[1][j], rot[2][j]], 0.0) for j in range(3)]
                           for i in range(3)]
                continue
            value = np.full(n, step.value)
            for c in step.columns:
                value += dev[:, c]
            if step.kind == "T":
                p[step.axis] = p[step.axis] + value
                continue
            j, k = [(1, 2), (2, 0), (0, 1)][step.axis]
            cos, sin = np.cos(value), np.sin(value)
            p[j], p[k] = cos * p[j] - sin * p[k], sin * p[j] + cos * p[k]
            if rot is not None:
                rot[j], rot[k] = ([cos * a - sin * b for a, b in zip(rot[j], rot[k], strict=True)],
                                  [sin * a + cos * b for a, b in zip(rot[j], rot[k], strict=True)])
        points = np.stack(p, axis=1)
        if rot is None:
            return points, None
        return points, np.stack([np.stack(row, axis=1) for row in rot], axis=1)

    def errors(self, deviations: Array, *, angles: bool = False) -> tuple[Array, Array | None]:
        """Distance of each tool point from the nominal one (mm), and the angles if ``angles``.

        The angle (rad) of each tool frame's rotation from the nominal one (``2 asin(‖R − R0‖_F / 2√2)``).
        """
        p, rot = self.evaluate(deviations, rotations=angles)
        e = p - self.nominal_point
        distance = np.sqrt(e[:, 0] ** 2 + e[:, 1] ** 2 + e[:, 2] ** 2)
        if rot is None:
            return distance, None
        frob = np.sqrt(np.sum((rot - self.nominal_rotation) ** 2, axis=(1, 2)))
        return distance, 2.0 * np.arcsin(np.minimum(frob / (2.0 * math.sqrt(2.0)), 1.0))


def _combine(row: Array, values: list[Array], offset: float) -> Array:
    """``row[0]·values[0] + row[1]·values[1] + row[2]·values[2] + offset``.

    Skips zero and unit coefficients (a twist of ±90° is a signed permutation: almost free).
    """
    out: Array | None = None
    for c in range(3):
        coefficient = float(row[c])
        if abs(coefficient) < 1e-15:
            continue
        if coefficient == 1.0:
            term = values[c]
        else:
            term = -values[c] if coefficient == -1.0 else coefficient * values[c]
        out = term if out is None else out + term
    if out is None:
        return np.full(values[0].shape, offset)
    return out + offset if offset != 0.0 else out


# ---- Laws: drawing and densities of standardised deviations


def draw_standard(law: ToleranceDistribution, rng: np.random.Generator, n: int) -> Array:
    """``n`` standardised deviations ``u`` of ``law`` (band [-1, 1])."""
    if law.shape == "normal":
        return rng.normal(law.shift, 1.0 / law.sigmas, n)
    if law.shape == "uniform":
        return rng.uniform(-1.0, 1.0, n)
    return rng.triangular(-1.0, 0.0, 1.0, n)


def log_density(law: ToleranceDistribution, u: Array) -> Array:
    """Log of the density of ``u`` under ``law``; −inf outside the support."""
    with np.errstate(divide="ignore"):
        if law.shape == "normal":
            scale = 1.0 / law.sigmas
            z = (u - law.shift) / scale
            return -0.5 * z * z - math.log(scale * math.sqrt(2.0 * math.pi))
        inside = np.abs(u) <= 1.0
        if law.shape == "uniform":
            value = np.full(u.shape, math.log(0.5))
        else:
            value = np.log(np.maximum(1.0 - np.abs(u), 0.0))
        return np.where(inside, value, -np.inf)


# ---- Results


@dataclass(frozen=True)
class PoseYield:
    """The yield at one pose.

    Attributes
    ----------
    q : tuple of float
    samples : int
        Robots simulated for the estimate (pilot runs not included).
    pilot_samples : int
        Robots of the importance-sampling pilot runs (0 for plain Monte Carlo).
    failing : int
        Simulated robots outside r or beyond the orientation limit.
    outside : float
        Estimated fraction of robots outside.
    outside_interval : (float, float)
        Its 95 % interval.
    method : str
        ``"monte carlo"`` (Clopper–Pearson interval) or ``"importance sampling"``.
    fast_estimate : float
        The linearised two-moment estimate of the fraction outside (:func:`fast_outside`).
    max_distance : float
        The largest simulated distance, mm.
    seed : int or None
    widening : float or None
        The importance-sampling proposal's widening (λ or a), None for plain Monte Carlo.
    """

    q: tuple[float, ...]
    samples: int
    pilot_samples: int
    failing: int
    outside: float
    outside_interval: tuple[float, float]
    method: str
    fast_estimate: float
    max_distance: float
    seed: int | None
    widening: float | None = None

    @property
    def yield_(self) -> float:
        """Estimated fraction of robots inside."""
        return 1.0 - self.outside

    @property
    def interval(self) -> tuple[float, float]:
        """95 % interval of the yield."""
        return 1.0 - self.outside_interval[1], 1.0 - self.outside_interval[0]

    def meets(self, target: float) -> str:
        """How the interval lies against ``target``.

        ``"verified"`` (the whole interval ≥ target), ``"consistent"`` (the interval reaches
        the target) or ``"below"`` (the whole interval < target).
        """
        low, high = self.interval
        return "verified" if low >= target else "consistent" if high >= target else "below"

    def to_dict(self) -> dict[str, object]:
        """JSON entry: ``predicted`` (the yield), ``interval``, ``samples`` and the working."""
        return {
            "q": list(self.q), "predicted": self.yield_, "interval": list(self.interval),
            "samples": self.samples, "pilot_samples": self.pilot_samples, "method": self.method,
            "failing": self.failing, "outside": self.outside, "outside_interval": list(self.outside_interval),
            "fast_estimate": 1.0 - self.fast_estimate, "max_distance": self.max_distance,
            "seed": self.seed, "widening": self.widening,
        }


@dataclass(frozen=True)
class YieldStudy:
    """The yield at every pose of a study."""

    robot: str
    radius: float
    angle_limit: float | None
    distribution: str
    poses: tuple[PoseYield, ...]

    @property
    def worst_pose(self) -> int:
        """Index (from 0) of the pose with the lowest estimated yield."""
        return min(range(len(self.poses)), key=lambda k: self.poses[k].yield_, default=0)

    @property
    def min_yield(self) -> float:
        """The lowest estimated yield over the poses."""
        return min((p.yield_ for p in self.poses), default=1.0)

    @property
    def samples(self) -> int:
        """Robots simulated over all poses, pilots included."""
        return sum(p.samples + p.pilot_samples for p in self.poses)

    def meets(self, target: float) -> str:
        """The weakest :meth:`PoseYield.meets` over the poses."""
        order = ("below", "consistent", "verified")
        return min((p.meets(target) for p in self.poses), key=order.index, default="verified")


# ---- Public API


def toleranced(robot: SerialRobot) -> dict[str, Tolerance]:
    """The robot's tolerances of non-zero width (the parameters that vary)."""
    return {pid: tol for pid, tol in robot.tolerances().items() if not tol.is_zero}


@dataclass(frozen=True)
class LinearYieldModel:
    """The linearised error at one pose: Jacobians for the fast two-moment estimate.

    ``position`` (3, P) mm per unit deviation and ``orientation`` (3, P) rad per unit
    deviation, columns ``param_ids``.
    """

    param_ids: tuple[str, ...]
    position: Array
    orientation: Array

    @classmethod
    def at(cls, robot: SerialRobot, q: Sequence[float], param_ids: Sequence[str]) -> LinearYieldModel:
        """The model of ``robot`` at pose ``q`` for ``param_ids``."""
        ids = list(param_ids)
        return cls(tuple(ids), parameter_jacobian(robot, q, ids), orientation_jacobian(robot, q, ids))

    def outside(self, centres: Array, half_widths: Array, laws: Sequence[ToleranceDistribution],
                radius: float, max_angle: float | None = None) -> float:
        """Fast estimate of the fraction outside (position and, with ``max_angle``, orientation)."""
        mean_u = np.array([law.mean for law in laws])
        var_u = np.array([law.variance for law in laws])
        k4_u = np.array([law.fourth_cumulant for law in laws])
        mean = centres + half_widths * mean_u
        var = half_widths**2 * var_u
        k4 = half_widths**4 * k4_u
        total = _quadratic_tail(self.position, mean, var, k4, radius)
        if max_angle is not None:
            total += _quadratic_tail(self.orientation, mean, var, k4, max_angle)
        return min(total, 1.0)


def fast_outside_many(models: Sequence[LinearYieldModel], centres: Array, half_widths: Array,
                      laws: Sequence[ToleranceDistribution], radius: float,
                      max_angle: float | None = None) -> Array:
    """:meth:`LinearYieldModel.outside` of several poses at once (same parameters), shape (K,)."""
    mean = centres + half_widths * np.array([law.mean for law in laws])
    var = half_widths**2 * np.array([law.variance for law in laws])
    k4 = half_widths**4 * np.array([law.fourth_cumulant for law in laws])
    total = quadratic_tails(np.stack([m.position for m in models]), mean, var, k4, radius)
    if max_angle is not None:
        total = total + quadratic_tails(np.stack([m.orientation for m in models]), mean, var, k4, max_angle)
    return np.minimum(total, 1.0)


def fast_outside(robot: SerialRobot, q: Sequence[float], radius: float, statistics: StatisticalSettings,
                 max_angle: float | None = None) -> float:
    """The linearised two-moment estimate of the fraction of robots outside at ``q``."""
    tols = toleranced(robot)
    if not tols:
        return 0.0
    ids = list(tols)
    model = LinearYieldModel.at(robot, q, ids)
    return model.outside(np.array([tols[p].center for p in ids]), np.array([tols[p].half_width for p in ids]),
                         [statistics.of(p) for p in ids], radius, max_angle)


def pose_yield(
    robot: SerialRobot,
    q: Sequence[float],
    radius: float,
    statistics: StatisticalSettings,
    *,
    samples: int = 200_000,
    seed: int | None = 0,
    max_angle: float | None = None,
    method: Method = "auto",
    progress: ProgressCallback | None = None,
) -> PoseYield:
    """The yield of ``robot``'s tolerances at pose ``q`` (module docstring: the estimators).

    Parameters
    ----------
    robot : SerialRobot
        Its non-zero tolerances vary, each by the law ``statistics.of(param_id)``.
    q : sequence of float, shape (dof,)
    radius : float
        r, mm.
    samples : int
        Robots simulated (importance sampling: after the pilot runs of 10 % each).
    seed : int or None
        ``np.random.default_rng`` seed; the same seed gives the same answer.
    max_angle : float or None
        The orientation limit, rad.
    method : {"auto", "monte carlo", "importance sampling"}
        ``auto``: plain Monte Carlo when the fast estimate expects at least
        :data:`PLAIN_HITS` robots outside among ``samples``, else importance sampling.
    """
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 100:
        raise ValueError(f"samples per pose must be a whole number >= 100, got {samples!r}")
    if not radius > 0:
        raise ValueError(f"radius must be > 0 mm, got {radius}")
    tols = toleranced(robot)
    if not tols:
        raise ValueError(f"robot {robot.name!r} has no toleranced parameter to sample")
    ids = list(tols)
    centres = np.array([tols[p].center for p in ids])
    halves = np.array([tols[p].half_width for p in ids])
    laws = [statistics.of(p) for p in ids]
    model = LinearYieldModel.at(robot, q, ids)
    fast = model.outside(centres, halves, laws, radius, max_angle)
    if method == "auto":
        method = "monte carlo" if fast * samples >= PLAIN_HITS else "importance sampling"
    kin = PoseKinematics(robot, q, ids)
    rng = np.random.default_rng(seed)
    q_t = tuple(float(v) for v in q)

    def failing(u: Array) -> tuple[NDArray[np.bool_], float]:
        dist, angle = kin.errors(centres + halves * u, angles=max_angle is not None)
        bad = dist > radius
        if angle is not None and max_angle is not None:
            bad |= angle > max_angle
        return bad, float(dist.max())

    if method == "monte carlo":
        hits, worst, done = 0, 0.0, 0
        while done < samples:
            n = min(CHUNK, samples - done)
            u = np.column_stack([draw_standard(law, rng, n) for law in laws])
            bad, top = failing(u)
            hits += int(np.count_nonzero(bad))
            worst = max(worst, top)
            done += n
            report(progress, done, samples)
        return PoseYield(q_t, samples, 0, hits, hits / samples, clopper_pearson(hits, samples), "monte carlo",
                         fast, worst, seed)
    if method != "importance sampling":
        raise ValueError(f"method must be 'auto', 'monte carlo' or 'importance sampling', got {method!r}")
    rows = model.position if max_angle is None else np.vstack([model.position, model.orientation])
    subspace = error_subspace(rows, halves, laws)
    pilot = max(100, int(samples * _PILOT_SHARE))
    choices = range(3)
    best, best_score = 1, math.inf
    for choice in choices:
        estimate = _importance_run(rng, laws, choice, pilot, failing, None, subspace)
        score = estimate.relative_variance
        if score < best_score:
            best, best_score = choice, score
    main = _importance_run(rng, laws, best, samples, failing, wrap_progress(progress, 0.0, 1.0), subspace)
    widening = _WIDENINGS[best]
    return PoseYield(q_t, samples, 3 * pilot, main.hits, main.mean, main.interval(), "importance sampling",
                     fast, main.max_distance, seed, widening)


def study_yield(study: RobotStudy, statistics: StatisticalSettings, *, samples: int = 200_000,
                seed: int | None = 0, poses: Sequence[Sequence[float]] | None = None, method: Method = "auto",
                progress: ProgressCallback | None = None) -> YieldStudy:
    """:func:`pose_yield` at every survey pose (or at ``poses``); pose k uses seed ``seed + k``."""
    chosen = study.poses if poses is None else tuple(tuple(float(v) for v in q) for q in poses)
    if not chosen:
        raise ValueError(f"robot {study.robot.name!r} has no survey pose to sample")
    count = len(chosen)
    results = tuple(
        pose_yield(study.robot, q, study.radius, statistics, samples=samples,
                   seed=None if seed is None else seed + k, max_angle=study.max_angle, method=method,
                   progress=wrap_progress(progress, k / count, (k + 1) / count))
        for k, q in enumerate(chosen))
    return YieldStudy(study.robot.name, study.radius, study.max_angle, statistics.label(), results)


def clopper_pearson(failing: int, samples: int, confidence: float = 0.95) -> tuple[float, float]:
    """Clopper–Pearson ("exact") interval of a binomial fraction ``failing / samples``."""
    if samples <= 0:
        return 0.0, 1.0
    tail = (1.0 - confidence) / 2.0
    low = 0.0 if failing == 0 else float(stats.beta.ppf(tail, failing, samples - failing + 1))
    high = 1.0 if failing == samples else float(stats.beta.ppf(1.0 - tail, failing + 1, samples - failing))
    return low, high


# ---- Private API


def _quadratic_tail(jac: Array, mean: Array, var: Array, k4: Array, limit: float) -> float:
    """P(|J x|² > limit²) for independent x of the given means, variances and κ4 (one pose)."""
    return float(quadratic_tails(jac[None], mean, var, k4, limit)[0])


def quadratic_tails(jac: Array, mean: Array, var: Array, k4: Array, limit: float) -> Array:
    """P(|J_k x|² > limit²) for each of K Jacobians ``jac`` (K, 3, P).

    From a scaled χ² ``g·χ²_ν`` with the exact mean and variance of ``Q = |J x|²`` (Welch–Satterthwaite):
    E Q = tr Σ + |μ|², Var Q = 2 tr Σ² + 4 μᵀΣμ + Σ_i κ4_i ‖J_i‖⁴ (μ = J E x, Σ = J diag(var) Jᵀ).
    """
    mu = jac @ mean
    sigma = np.einsum("kip,p,kjp->kij", jac, var, jac)
    expect = np.einsum("kii->k", sigma) + np.sum(mu * mu, axis=1)
    column = np.sum(jac * jac, axis=1)
    variance = (2.0 * np.sum(sigma * sigma, axis=(1, 2)) + 4.0 * np.einsum("ki,kij,kj->k", mu, sigma, mu)
                + column**2 @ k4)
    safe = np.maximum(expect, 1e-300)
    variance = np.maximum(variance, 1e-12 * safe * safe)
    scale = variance / (2.0 * safe)
    dof = 2.0 * safe * safe / variance
    return np.where(expect > 0, special.chdtrc(dof, limit * limit / scale), 0.0)


@dataclass(frozen=True)
class _WeightedEstimate:
    samples: int
    hits: int
    mean: float
    std: float
    max_distance: float

    @property
    def relative_variance(self) -> float:
        return math.inf if self.hits < 2 or self.mean <= 0 else (self.std / self.mean) ** 2

    def interval(self) -> tuple[float, float]:
        if self.hits == 0:
            return 0.0, min(1.0, clopper_pearson(0, self.samples)[1] / DEFENSIVE_SHARE)
        half = Z_95 * self.std / math.sqrt(self.samples)
        return max(0.0, self.mean - half), min(1.0, self.mean + half)


def from_standard_normal(law: ToleranceDistribution, z: Array) -> Array:
    """The law's standardised deviation ``u = F⁻¹(Φ(z))`` of standard normal ``z`` (a Gaussian copula)."""
    if law.shape == "normal":
        return law.shift + z / law.sigmas
    if law.shape == "uniform":
        return 2.0 * special.ndtr(z) - 1.0
    low, high = special.ndtr(z), special.ndtr(-z)  # Φ(z) and 1 − Φ(z), each accurate in its tail
    return np.where(z < 0, -1.0 + np.sqrt(2.0 * low), 1.0 - np.sqrt(2.0 * high))


def _slope_at_zero(law: ToleranceDistribution) -> float:
    """du/dz of :func:`from_standard_normal` at z = 0: 1/k, 2φ(0), φ(0)."""
    phi0 = 1.0 / math.sqrt(2.0 * math.pi)
    return {"normal": 1.0 / law.sigmas, "uniform": 2.0 * phi0, "triangular": phi0}[law.shape]


def error_subspace(jacobians: Array, half_widths: Array, laws: Sequence[ToleranceDistribution]) -> Array:
    """Orthonormal basis (P, r) of the directions of the standard normals ``z`` that move the error.

    The row space of ``J · diag(h · du/dz)`` (``jacobians`` (rows, P): position, and orientation
    when limited; du/dz of :func:`from_standard_normal` at 0), r ≤ rows.
    """
    scaled = jacobians * (half_widths * np.array([_slope_at_zero(law) for law in laws]))
    _, values, vt = np.linalg.svd(scaled, full_matrices=False)
    keep = values > 1e-12 * max(float(values.max(initial=0.0)), 1e-300)
    return np.asarray(vt[keep].T, dtype=np.float64)


def _importance_run(rng: np.random.Generator, laws: Sequence[ToleranceDistribution], choice: int,
                    samples: int, failing: Callable[[Array], tuple[NDArray[np.bool_], float]],
                    progress: ProgressCallback | None,
                    subspace: Array | None = None) -> _WeightedEstimate:
    """``samples`` robots from the defensive mixture with widening number ``choice``.

    Every law is written as ``u = F⁻¹(Φ(z))`` of a standard normal ``z``
    (:func:`from_standard_normal`), and the proposal widens ``z`` by λ only inside ``subspace``
    (the directions that move the linearised error, :func:`error_subspace`):
    ``z + (λ − 1) V Vᵀ z``. The density ratio, the same in z as in u, involves only the r ≤ 6
    coordinates ``Vᵀ z`` (``log h/f = −½ (1/λ² − 1)|Vᵀz|² − r log λ``), so the weights stay well
    behaved whatever the number of parameters.
    """
    lam = _WIDENINGS[choice]
    basis = subspace if subspace is not None and subspace.size else np.eye(len(laws))
    total, total_sq, hits, worst, done = 0.0, 0.0, 0, 0.0, 0
    while done < samples:
        n = min(CHUNK, samples - done)
        own = rng.random(n) < DEFENSIVE_SHARE
        z = rng.standard_normal((n, len(laws)))
        inflate = np.where(own, 0.0, lam - 1.0)
        z = z + inflate[:, None] * ((z @ basis) @ basis.T)
        along = z @ basis
        log_ratio = (-0.5 * (1.0 / lam**2 - 1.0) * np.sum(along * along, axis=1)
                     - basis.shape[1] * math.log(lam))
        u = np.column_stack([from_standard_normal(law, z[:, k]) for k, law in enumerate(laws)])
        with np.errstate(over="ignore", invalid="ignore"):
            weight = 1.0 / (DEFENSIVE_SHARE + (1.0 - DEFENSIVE_SHARE) * np.exp(np.minimum(log_ratio, 700.0)))
        weight = np.nan_to_num(weight, nan=0.0)
        bad, top = failing(u)
        values = np.where(bad, weight, 0.0)
        total += float(values.sum())
        total_sq += float(np.sum(values * values))
        hits += int(np.count_nonzero(bad))
        worst = max(worst, top)
        done += n
        report(progress, done, samples)
    mean = total / samples
    var = max(total_sq / samples - mean * mean, 0.0) * samples / max(samples - 1, 1)
    return _WeightedEstimate(samples, hits, mean, math.sqrt(var), worst)


def pose_tolerances(robot: SerialRobot, half_widths: Mapping[str, float]) -> SerialRobot:
    """``robot`` with symmetric tolerances ``±half_widths`` exactly (others cleared)."""
    return robot.with_tolerances({pid: Tolerance.symmetric(h) for pid, h in half_widths.items()}, clear=True)
