"""Cost-minimal tolerances of a delta robot (Eqs. 20–21 of the delta paper) and their check.

Problem (Eq. 20–21)::

    min  g(t) = Σ_i r_i^0.34 / t_i                         (seven items, Table 2)
    s.t. f_p(t) = |σ_XE(pose p)| <= f_max  for every survey pose p
         t_min <= t_i <= t_max

Both first-order σ models make ``f_p² = Σ_i W_p,i t_i²`` (see
:func:`robotol.core.delta.deviation.variance_weights`), so each constraint is a
weighted sum of squares. With a single binding constraint and no active bound
the KKT conditions give the optimum in closed form
(:func:`kkt_single_constraint`): ``t_i ∝ (a_i / w_i)^{1/3}``.

The design is solved in ``u = ln t`` (convex objective and constraints, good
scaling) by the generalized reduced gradient solver of :mod:`robotol.core.optimize.grg`
(``solver="grg"``) or by SciPy's SLSQP (``solver="slsqp"``) as a cross-check.
Every design is followed by :func:`check_design`.

Units: millimetres and radians.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from robotol.core.delta.deviation import (
    ITEMS,
    deviation_jacobians,
    monte_carlo_sigma,
    sigma_centroid,
    sigma_closed_loop,
    variance_weights,
)
from robotol.core.delta.model import DeltaRobot
from robotol.core.progress import ProgressCallback, report, wrap_progress

__all__ = [
    "COST_EXPONENT",
    "MODELS",
    "MODEL_LABELS",
    "PASS_SLACK",
    "DeltaCheck",
    "DeltaDesignResult",
    "PoseCheck",
    "check_design",
    "cost",
    "design_tolerances",
    "kkt_single_constraint",
    "pose_weights",
]

#: Exponent of the nominal dimension in the cost of Eq. 20.
COST_EXPONENT = 0.34


def cost(sizes: np.ndarray, widths: np.ndarray) -> float:
    """Manufacturing cost ``g = Σ r_i^0.34 / t_i`` (Eq. 20).

    Parameters
    ----------
    sizes : array-like, shape (7,)
        Nominal dimensions ``r_i``, mm.
    widths : array-like, shape (7,)
        Tolerance widths ``t_i``, mm.

    Returns
    -------
    float
        ``g`` in mm^(0.34 − 1).
    """
    r = np.asarray(sizes, dtype=float)
    t = np.asarray(widths, dtype=float)
    return float(np.sum(r**COST_EXPONENT / t))


def kkt_single_constraint(a: np.ndarray, w: np.ndarray, f_max: float) -> np.ndarray:
    """Closed-form optimum of ``min Σ a_i/t_i`` s.t. ``Σ w_i t_i² <= f_max²``.

    Stationarity ``a_i / t_i² = 2 λ w_i t_i`` gives ``t_i = k (a_i / w_i)^{1/3}``,
    and the active constraint fixes ``k = f_max / √(Σ w_i^{1/3} a_i^{2/3})``.

    Parameters
    ----------
    a : array-like, shape (m,)
        Positive cost coefficients (``r_i^0.34`` for Eq. 20).
    w : array-like, shape (m,)
        Positive weights of ``t_i²`` in ``f²`` (dimensionless).
    f_max : float
        Allowance, mm.

    Returns
    -------
    ndarray, shape (m,)
        Optimal widths, mm (valid when no bound on ``t`` is active).
    """
    a = np.asarray(a, dtype=float)
    w = np.asarray(w, dtype=float)
    if np.any(a <= 0) or np.any(w <= 0):
        raise ValueError("a, w: closed form needs strictly positive coefficients and weights")
    k = f_max / np.sqrt(np.sum(w ** (1 / 3) * a ** (2 / 3)))
    return k * (a / w) ** (1 / 3)


def pose_weights(robot: DeltaRobot, model: str | None = None,
                 progress: ProgressCallback | None = None) -> np.ndarray:
    """``W[p, c, i]`` with ``σ_c(pose p)² = Σ_i W[p, c, i] t_i²``.

    Parameters
    ----------
    robot : DeltaRobot
    model : {"closed_loop", "centroid"}, optional
        Default ``robot.model``.
    progress : callable, optional

    Returns
    -------
    ndarray, shape (n_poses, 3, 7)
    """
    model = robot.model if model is None else model
    spw = robot.sigma_per_width()
    out = []
    poses = robot.poses_array
    for k, x in enumerate(poses):
        jac = deviation_jacobians(robot.geometry, x, axial_a=robot.axial_a,
                                  axial_b=robot.axial_b)
        out.append(variance_weights(jac, spw, model))
        report(progress, k + 1, len(poses))
    return np.array(out)


def _solve(fun: Callable[[np.ndarray], float], x0: np.ndarray, *,
           jac: Callable[[np.ndarray], np.ndarray], bounds: Sequence[tuple[float, float]],
           constraints: Sequence[Mapping[str, object]], solver: str, tol: float, maxiter: int,
           progress: ProgressCallback | None) -> tuple[np.ndarray, bool, str, int, str]:
    """The one call site of the optimiser: GRG (robotol.core.optimize.grg) or SciPy SLSQP.

    Returns ``(x, success, message, iterations, solver_used)``.
    """
    if solver == "grg":
        from robotol.core.optimize.grg import minimize_grg

        res = minimize_grg(fun, x0, jac=jac, bounds=list(bounds), constraints=tuple(constraints),
                           tol=tol, maxiter=maxiter, progress=progress)
        return np.asarray(res.x, dtype=float), bool(res.success), str(res.message), int(res.nit), \
            "grg"
    if solver != "slsqp":
        raise ValueError(f"solver: expected 'grg' or 'slsqp', got {solver!r}")
    from scipy.optimize import minimize

    it = [0]

    def callback(_xk: np.ndarray) -> None:
        it[0] += 1
        report(progress, it[0], maxiter)

    res = minimize(fun, x0, jac=jac, bounds=list(bounds), constraints=list(constraints),
                   method="SLSQP", tol=tol, options={"maxiter": maxiter}, callback=callback)
    return np.asarray(res.x, dtype=float), bool(res.success), str(res.message), int(res.nit), \
        "slsqp"


@dataclass(frozen=True)
class DeltaDesignResult:
    """Outcome of :func:`design_tolerances`.

    Attributes
    ----------
    robot : DeltaRobot
        The input robot with the designed tolerances (``±t_i/2``).
    widths : ndarray, shape (7,)
        Designed widths ``t_i``, mm.
    cost : float
        ``g`` of Eq. 20 at the optimum.
    f : ndarray, shape (n_poses,)
        ``f`` of Eq. 21 at every survey pose (design model), mm, constrained or not.
    active_poses : tuple of int
        Constrained poses whose constraint is binding (``f >= f_max (1 − 1e-6)``); indices
        into the robot's survey poses.
    active_bounds : dict
        Item id → ``"lower"`` / ``"upper"`` for widths at a bound.
    shares : dict
        Item id → share of ``f²`` at the most loaded constrained pose (sums to 1; Fig. 8 as
        data).
    share_pose : int
        Index of that pose among the robot's survey poses.
    weights : ndarray, shape (n_poses, 3, 7)
        The variance weights used.
    success : bool
    message : str
    iterations : int
    solver : str
        ``"grg"`` or ``"slsqp"``.
    model : str
        ``"closed_loop"`` or ``"centroid"``.
    """

    robot: DeltaRobot
    widths: np.ndarray
    cost: float
    f: np.ndarray
    active_poses: tuple[int, ...]
    active_bounds: dict[str, str]
    shares: dict[str, float]
    share_pose: int
    weights: np.ndarray
    success: bool
    message: str
    iterations: int
    solver: str
    model: str

    def to_dict(self) -> dict[str, object]:
        """The ``robotol delta-design --json`` document: the design and its check of both σ models."""
        check = check_design(self.robot, model=self.model)
        poses = self.robot.poses_array
        return {
            "robot": self.robot.name,
            "tolerances": {k: [float(lo), float(hi)] for k, (lo, hi) in self.robot.tolerances.items()},
            "check": check.to_dict(),
            "cost": float(self.cost),
            "active": {
                "poses": [{"index": int(i), "xyz": _floats(poses[i]), "f": float(self.f[i])}
                          for i in self.active_poses],
                "bounds": dict(self.active_bounds),
            },
            "shares": {"pose": int(self.share_pose), "of": "f^2", **self.shares},
            "widths": {k: float(t) for k, t in zip(ITEMS, self.widths, strict=True)},
            "c_pd": self.robot.c_pd(),
            "model": self.model,
            "solver": {"name": self.solver, "success": bool(self.success), "message": self.message,
                       "iterations": int(self.iterations)},
            "units": {"length": "mm", "angle": "rad"},
        }


def _floats(values: object) -> list[float]:
    return [float(v) for v in np.asarray(values, dtype=float).reshape(-1)]


def design_tolerances(robot: DeltaRobot, *, model: str | None = None, solver: str = "grg",
                      tol: float = 1e-10, maxiter: int = 500, poses: Sequence[int] | None = None,
                      progress: ProgressCallback | None = None) -> DeltaDesignResult:
    """Cost-minimal tolerance widths under ``f <= f_max`` at the survey poses (Eqs. 20–21).

    Parameters
    ----------
    robot : DeltaRobot
        Geometry, features, poses, ``f_max``, ``t_bounds`` and ``C_Pd`` settings.
    model : {"closed_loop", "centroid"}, optional
        σ model of the constraint; default ``robot.model``.
    solver : {"grg", "slsqp"}
        ``"grg"`` uses :func:`robotol.core.optimize.grg.minimize_grg`; ``"slsqp"`` SciPy's SLSQP
        (a cross-check).
    tol, maxiter
        Passed to the solver.
    poses : sequence of int, optional
        Subset of survey poses to constrain (default all); ``active_poses``, ``shares``
        and ``share_pose`` then refer to these poses only.
    progress : callable, optional
        ``progress(done, total) -> bool``; returning False raises ``Cancelled``.

    Returns
    -------
    DeltaDesignResult
    """
    model = robot.model if model is None else model
    weights_all = pose_weights(robot, model, wrap_progress(progress, 0.0, 0.2))
    n_poses = len(robot.poses)
    sel = list(range(n_poses)) if poses is None else sorted({int(p) for p in poses})
    if not sel or not all(0 <= p < n_poses for p in sel):
        raise ValueError(f"poses: expected indices among the {n_poses} survey poses, got "
                         f"{list(poses) if poses is not None else None}")
    wsum = weights_all[sel].sum(axis=1)                          # (m, 7): f_p² = wsum_p · t²
    a = robot.sizes**COST_EXPONENT
    fmax2 = robot.f_max**2
    lo, hi = robot.t_bounds
    t0 = np.full(7, np.sqrt(0.5 * fmax2 / wsum.sum(axis=1).max()))
    t0 = np.clip(t0, lo * 1.01, hi / 1.01)
    g0 = float(np.sum(a / t0))

    def fun(u: np.ndarray) -> float:
        return float(np.sum(a * np.exp(-u))) / g0

    def grad(u: np.ndarray) -> np.ndarray:
        return -a * np.exp(-u) / g0

    def make(p: int) -> dict[str, object]:
        wp = wsum[p]
        return {"type": "ineq",
                "fun": lambda u: 1.0 - float(wp @ np.exp(2 * u)) / fmax2,
                "jac": lambda u: -2.0 * wp * np.exp(2 * u) / fmax2}

    cons = [make(p) for p in range(len(sel))]
    bounds = [(float(np.log(lo)), float(np.log(hi)))] * 7
    u, ok, msg, nit, used = _solve(fun, np.log(t0), jac=grad, bounds=bounds, constraints=cons,
                                   solver=solver, tol=tol, maxiter=maxiter,
                                   progress=wrap_progress(progress, 0.2, 1.0))
    t = np.clip(np.exp(u), lo, hi)
    f_all = np.sqrt(weights_all.sum(axis=1) @ t**2)             # (n_poses,)
    worst = float(f_all[sel].max())
    if worst > robot.f_max:
        # restore strict feasibility of a solver answer that overshoots by its tolerance:
        # f is homogeneous of degree 1 in t, so a uniform scaling lands on the boundary
        t = np.clip(t * (robot.f_max / worst), lo, hi)
        f_all = np.sqrt(weights_all.sum(axis=1) @ t**2)
    # binding poses and the most loaded one are among the constrained poses only
    active = tuple(sorted(int(i) for i in set(sel) if f_all[i] >= robot.f_max * (1 - 1e-6)))
    act_b: dict[str, str] = {}
    for item, ti in zip(ITEMS, t, strict=True):
        if ti <= lo * (1 + 1e-6):
            act_b[item] = "lower"
        elif ti >= hi * (1 - 1e-6):
            act_b[item] = "upper"
    share_pose = int(sel[int(np.argmax(f_all[sel]))])
    contrib = weights_all[share_pose].sum(axis=0) * t**2
    shares = {item: float(c / contrib.sum()) for item, c in zip(ITEMS, contrib, strict=True)}
    return DeltaDesignResult(
        robot=robot.with_tolerances(t), widths=t, cost=cost(robot.sizes, t), f=f_all,
        active_poses=active, active_bounds=act_b, shares=shares, share_pose=share_pose,
        weights=weights_all, success=ok, message=msg, iterations=nit, solver=used, model=model)


#: σ models a check can be decided by: the linearised loop closure and the paper's Eq. 19.
MODELS = ("closed_loop", "centroid")
#: Relative slack of ``f <= f_max`` (rounding of σ, not a design margin).
PASS_SLACK = 1e-9
#: How a report names each σ model.
MODEL_LABELS = {"closed_loop": "closed-loop σ model", "centroid": "paper's Eq. 19 estimate"}


@dataclass(frozen=True)
class PoseCheck:
    """σ and f of one survey pose by both models (and optionally Monte Carlo).

    Attributes
    ----------
    xyz : ndarray, shape (3,)
        Pose, mm.
    sigma_centroid, sigma_closed_loop : ndarray, shape (3,)
        ``(σ_x, σ_y, σ_z)`` by Eq. 19 and by the linearised loop closure, mm.
    f_centroid, f_closed_loop : float
        ``f = |σ|`` (Eq. 21) of each model, mm.
    sigma_monte_carlo : ndarray, shape (3,) or None
        Monte Carlo σ of the exact perturbed kinematics, mm.
    governing_model : str
        The σ model that decides :attr:`passed` (``"closed_loop"`` or ``"centroid"``).
    passed : bool
        ``f <= f_max`` (within :data:`PASS_SLACK` relative) for the governing model.
    """

    xyz: np.ndarray
    sigma_centroid: np.ndarray
    sigma_closed_loop: np.ndarray
    f_centroid: float
    f_closed_loop: float
    sigma_monte_carlo: np.ndarray | None = None
    governing_model: str = "closed_loop"
    passed: bool = True

    @property
    def f(self) -> float:
        """``f`` of the governing σ model (the one the verdict uses), mm."""
        return self.f_closed_loop if self.governing_model == "closed_loop" else self.f_centroid

    @property
    def f_eq19(self) -> float:
        """``f`` of the paper's Eq. 19 estimate (the centroid model), mm."""
        return self.f_centroid

    @property
    def eq19_ratio(self) -> float:
        """``f_eq19 / f``: the paper's Eq. 19 estimate over the governing value (nan if f = 0)."""
        return self.f_centroid / self.f if self.f > 0 else float("nan")

    @property
    def f_monte_carlo(self) -> float | None:
        """``f`` of the Monte Carlo σ, mm."""
        s = self.sigma_monte_carlo
        return None if s is None else float(np.linalg.norm(s))

    def to_dict(self) -> dict[str, object]:
        """JSON-ready: pose, σ and f of both models, the governing f, the Eq. 19 ratio, the pass."""
        sigma = {"centroid": _floats(self.sigma_centroid), "closed_loop": _floats(self.sigma_closed_loop)}
        f = {"centroid": float(self.f_centroid), "closed_loop": float(self.f_closed_loop)}
        if self.sigma_monte_carlo is not None:
            sigma["monte_carlo"] = _floats(self.sigma_monte_carlo)
            f["monte_carlo"] = float(self.f_monte_carlo or 0.0)
        return {
            "xyz": _floats(self.xyz),
            "sigma": sigma,
            "f": f,
            "f_governing": float(self.f),
            "f_eq19": float(self.f_eq19),
            "eq19_ratio": float(self.eq19_ratio),
            "passed": bool(self.passed),
        }


@dataclass(frozen=True)
class DeltaCheck:
    """Check of a robot's tolerances against ``f_max`` at every survey pose.

    The verdict is decided by one σ model, :attr:`governing_model` (by default the
    closed-loop linearisation); the other is computed for comparison only. The
    paper's Eq. 19 estimate is kept on every pose as :attr:`PoseCheck.f_eq19`
    with its ratio to the governing value.

    Attributes
    ----------
    passed : bool
        Every pose passes (``f <= f_max`` within 1e-9 relative) for the governing model.
    f_max : float
        mm.
    governing_model : str
        σ model deciding ``passed``: ``"closed_loop"`` or ``"centroid"`` (Eq. 19).
    poses : tuple of PoseCheck
    """

    passed: bool
    f_max: float
    governing_model: str
    poses: tuple[PoseCheck, ...]

    @property
    def model(self) -> str:
        """Alias of :attr:`governing_model`."""
        return self.governing_model

    @property
    def f(self) -> list[float]:
        """The governing ``f`` per survey pose, mm."""
        return [p.f for p in self.poses]

    @property
    def worst_pose(self) -> int:
        """Index of the pose with the largest governing ``f`` (0 with no pose)."""
        return int(np.argmax(self.f)) if self.poses else 0

    @property
    def max_f(self) -> float:
        """The largest governing ``f``, mm (0 with no pose)."""
        return max(self.f, default=0.0)

    def to_dict(self) -> dict[str, object]:
        """JSON-ready verdict: ``passed``, ``f_max``, the governing model and every pose."""
        return {
            "passed": bool(self.passed),
            "f_max": float(self.f_max),
            "model": self.governing_model,
            "governing_model": self.governing_model,
            "max_f": float(self.max_f),
            "worst_pose": self.worst_pose,
            "poses": [p.to_dict() for p in self.poses],
        }


def check_design(robot: DeltaRobot, *, model: str | None = None, mc_samples: int = 0,
                 seed: int = 0, progress: ProgressCallback | None = None) -> DeltaCheck:
    """σ and ``f`` of the robot's current tolerances at every survey pose.

    Parameters
    ----------
    robot : DeltaRobot
    model : {"closed_loop", "centroid"}, optional
        Model that decides ``passed``; default ``robot.model``.
    mc_samples : int
        If > 0, also a Monte Carlo of the exact perturbed kinematics per pose.
    seed : int
        Seed of the Monte Carlo (pose ``k`` uses ``seed + k``).
    progress : callable, optional
        ``progress(done, total) -> bool``; returning False raises ``Cancelled``.

    Returns
    -------
    DeltaCheck
    """
    model = robot.model if model is None else model
    if model not in MODELS:
        raise ValueError(f"model: expected one of {MODELS}, got {model!r}")
    sig = robot.parameter_sigmas()
    out = []
    n = len(robot.poses)
    for k, x in enumerate(robot.poses_array):
        jac = deviation_jacobians(robot.geometry, x, axial_a=robot.axial_a,
                                  axial_b=robot.axial_b)
        sc, sl = sigma_centroid(jac, sig), sigma_closed_loop(jac, sig)
        mc = None
        if mc_samples > 0:
            mc = monte_carlo_sigma(robot.geometry, x, sig, axial_a=robot.axial_a,
                                   axial_b=robot.axial_b, samples=mc_samples,
                                   seed=seed + k).sigma
        f_c, f_l = float(np.linalg.norm(sc)), float(np.linalg.norm(sl))
        f = f_l if model == "closed_loop" else f_c
        out.append(PoseCheck(xyz=x, sigma_centroid=sc, sigma_closed_loop=sl, f_centroid=f_c,
                             f_closed_loop=f_l, sigma_monte_carlo=mc, governing_model=model,
                             passed=bool(f <= robot.f_max * (1 + PASS_SLACK))))
        report(progress, k + 1, n)
    return DeltaCheck(passed=all(p.passed for p in out), f_max=robot.f_max,
                      governing_model=model, poses=tuple(out))
