"""Generalized reduced gradient (GRG) solver for smooth constrained minimisation.

This is the method behind Excel Solver's "GRG Nonlinear" (Lasdon–Waren GRG2,
Abadie–Carpentier), written for small dense problems (a few to a few dozen
variables). It is general: nothing here knows about robots.

Problem solved::

    minimise    f(x)
    subject to  g_eq(x)  = 0          (each "eq" constraint, scalar or 1-D array)
                g_in(x) >= 0          (each "ineq" constraint, scalar or 1-D array)
                lo <= x <= hi         (bounds, +-inf allowed)

Method
------
1. Each inequality row gets a slack ``s >= 0`` with ``g(x) - s = 0``, so every
   constraint is an equality and every variable (``x`` and slacks) only has bounds.
2. Internally the variables are divided by a typical magnitude, every constraint row
   by the infinity norm of its gradient, and the objective by ``max(|f|, |grad f|)``
   at the start point, so that tolerances are relative.
3. At each iteration one *basic* variable per constraint row is chosen: the slack of
   every inactive inequality (slack off its bound), so that only active rows constrain
   the step; for the other rows (equalities, active inequalities) by QR with column
   pivoting on their rows of the constraint Jacobian, the columns weighted by the
   distance of each variable to its nearest bound (variables at a bound are never
   chosen unless the Jacobian needs them). The basis is kept while it holds those
   slacks, stays well conditioned and its other variables stay away from their bounds.
4. The reduced gradient ``r = grad_N f - (B^-1 N)^T grad_B f`` is formed for the
   non-basic variables. Non-basics at a bound whose reduced gradient points outward are
   held fixed; the others are *superbasic*.
5. The search direction on the superbasics is ``-H r`` with ``H`` a BFGS inverse
   Hessian of the reduced objective (reset to a scaled identity whenever the basis
   changes). A projected backtracking (Armijo) line search moves the superbasics; at
   every trial point the basic variables are restored onto ``g = 0`` by Newton steps
   with the basis Jacobian. A trial whose restoration fails is shortened; a trial
   that drives a basic variable through its bound is shortened so that the variable
   lands on the bound (regula falsi on the restored points, as rows are nonlinear),
   after which the basis changes.
6. Convergence: the infinity norm of the projected reduced gradient (in the scaled
   problem) is at most ``tol``.

An infeasible start is first pulled onto the constraints by a least-norm Newton
restoration and, if that fails, by a phase 1 that runs the same GRG iteration on the
sum of artificial violation variables.

Units are whatever the caller's functions use; the solver is unit-agnostic.

Modules: the scaled and phase-1 problems are in :mod:`robotol.core.optimize.grg_problem`, the
iteration (steps 3–6) in :mod:`robotol.core.optimize.grg_iteration`; this module validates the
input, finds a feasible start and drives the runs.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from robotol.core.optimize.grg_iteration import FEAS_TOL, ReducedGradientRun, at_bounds
from robotol.core.optimize.grg_problem import ConstraintSpec, Phase1Problem, ScaledProblem
from robotol.core.progress import ProgressCallback

__all__ = ["GRGIteration", "GRGResult", "minimize_grg"]

_ACTIVE_TOL = 1e-8  # scaled slack under which an inequality row is reported active
_MAX_RESCALES = 30

Array = np.ndarray


# ---- Public API


@dataclass(frozen=True)
class GRGIteration:
    """One iterate of :func:`minimize_grg` (feasible phase only).

    Attributes
    ----------
    nit : int
        Iteration number; 0 is the first feasible point.
    x : ndarray, shape (n,)
        The iterate, in the caller's units.
    fun : float
        Objective value at ``x``.
    max_violation : float
        Largest constraint or bound violation at ``x`` (caller's units).
    step_length : float
        Euclidean norm of ``x`` minus the previous iterate (0 for ``nit == 0``).
    reduced_gradient_norm : float
        Infinity norm of the projected reduced gradient of the scaled problem at ``x``.
    """

    nit: int
    x: Array
    fun: float
    max_violation: float
    step_length: float
    reduced_gradient_norm: float


@dataclass(frozen=True)
class GRGResult:
    """Outcome of :func:`minimize_grg`.

    Attributes
    ----------
    x : ndarray, shape (n,)
        Best point found (the last feasible iterate).
    fun : float
        Objective value at ``x``.
    success : bool
        True if the convergence test passed at a feasible point.
    message : str
        Why the iteration stopped.
    nit : int
        Iterations done (phase 1 and phase 2 together).
    nfev : int
        Objective evaluations, finite-difference ones included.
    njev : int
        Objective gradient evaluations (analytic or finite-difference).
    max_violation : float
        Largest constraint or bound violation at ``x`` (caller's units).
    active : tuple of int
        Indices of active constraint rows: every equality row and the inequality rows
        at zero slack. Rows are counted over all constraints, flattened in order.
    multipliers : ndarray, shape (m,)
        Lagrange multiplier estimates per constraint row, such that
        ``grad f = sum_i multipliers[i] * grad g_i`` on the free variables;
        ``>= 0`` for inequality rows at a KKT point, 0 for inactive ones.
    iterations : tuple of GRGIteration
        History of the feasible iterates.
    """

    x: Array
    fun: float
    success: bool
    message: str
    nit: int
    nfev: int
    njev: int
    max_violation: float
    active: tuple[int, ...]
    multipliers: Array
    iterations: tuple[GRGIteration, ...] = field(default=(), repr=False)


def minimize_grg(
    fun: Callable[[Array], float],
    x0: ArrayLike,
    *,
    jac: Callable[[Array], ArrayLike] | None = None,
    bounds: Sequence[tuple[float | None, float | None]] | None = None,
    constraints: Sequence[Mapping[str, object]] | Mapping[str, object] = (),
    tol: float = 1e-8,
    maxiter: int = 500,
    progress: ProgressCallback | None = None,
) -> GRGResult:
    """Minimise ``fun`` under bounds and smooth constraints with the GRG method.

    Parameters
    ----------
    fun : callable ``fun(x) -> float``
        Objective; ``x`` is an ndarray of shape (n,).
    x0 : array-like, shape (n,)
        Start point. It is clipped into the bounds; it need not satisfy the
        constraints.
    jac : callable ``jac(x) -> array-like, shape (n,)``, optional
        Gradient of ``fun``. Default: central finite differences (one-sided, second
        order, next to a bound).
    bounds : sequence of (lo, hi), length n, optional
        Per-variable bounds; ``None`` or +-inf means unbounded. ``lo == hi`` fixes a
        variable.
    constraints : dict or sequence of dict
        SciPy SLSQP style: ``{"type": "eq" | "ineq", "fun": g, "jac": dg, "args": ()}``.
        ``"ineq"`` means ``g(x) >= 0``. ``g`` may return a scalar or an array of shape
        (k,); ``dg`` (optional, else finite differences) returns shape (k, n) or (n,).
    tol : float
        Convergence tolerance on the infinity norm of the projected reduced gradient of
        the internally scaled problem (variables relative to their start magnitude,
        objective relative to its start magnitude). Must be positive.
    maxiter : int
        Maximum number of iterations (phase 1 included).
    progress : callable ``progress(done, total) -> bool``, optional
        Called once per iteration with ``total = maxiter``; returning False raises
        :class:`core.Cancelled`.

    Returns
    -------
    GRGResult
        Solution, status, counters, active rows, multipliers and history.

    Raises
    ------
    ValueError
        If ``x0`` is not a finite 1-D array, the bounds do not match it or cross, a
        constraint is malformed, or ``fun``/the constraints are not finite at ``x0``.
    core.Cancelled
        If ``progress`` returns False.
    """
    x0 = _check_x0(x0)
    n = x0.size
    lo, hi = _check_bounds(bounds, n)
    specs = _check_constraints(constraints)
    if not (np.isfinite(tol) and tol > 0):
        raise ValueError(f"tol must be a positive finite number, got {tol!r}")
    if int(maxiter) != maxiter or maxiter < 0:
        raise ValueError(f"maxiter must be a non-negative integer, got {maxiter!r}")
    maxiter = int(maxiter)

    xs = np.clip(x0, lo, hi)
    problem = ScaledProblem(fun, jac, specs, xs, lo, hi)
    return _solve(problem, tol, maxiter, progress)


# ---- Private API: input validation


def _check_x0(x0: ArrayLike) -> Array:
    try:
        x = np.array(x0, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"x0 must be a 1-D array of numbers: {exc}") from None
    if x.ndim != 1 or x.size == 0:
        raise ValueError(f"x0 must be a non-empty 1-D array, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        bad = np.flatnonzero(~np.isfinite(x)).tolist()
        raise ValueError(f"x0 must be finite (NaN or inf at indices {bad})")
    return x


def _check_bounds(
    bounds: Sequence[tuple[float | None, float | None]] | None, n: int
) -> tuple[Array, Array]:
    lo = np.full(n, -np.inf)
    hi = np.full(n, np.inf)
    if bounds is None:
        return lo, hi
    bounds = list(bounds)
    if len(bounds) != n:
        raise ValueError(f"bounds must have one (lo, hi) pair per variable: got {len(bounds)} "
                         f"pairs for x0 of shape ({n},)")
    for i, pair in enumerate(bounds):
        try:
            a, b = pair
        except (TypeError, ValueError):
            raise ValueError(f"bounds[{i}] must be a (lo, hi) pair, got {pair!r}") from None
        a = -np.inf if a is None else float(a)
        b = np.inf if b is None else float(b)
        if np.isnan(a) or np.isnan(b):
            raise ValueError(f"bounds[{i}] contains NaN: {pair!r}")
        if a > b:
            raise ValueError(f"lower bound greater than upper bound for variable {i}: "
                             f"{a!r} > {b!r}")
        lo[i], hi[i] = a, b
    return lo, hi


def _check_constraints(
        constraints: Sequence[Mapping[str, object]] | Mapping[str, object]) -> list[ConstraintSpec]:
    if isinstance(constraints, Mapping):
        constraints = [constraints]
    specs = []
    for i, con in enumerate(constraints):
        if not isinstance(con, Mapping):
            raise ValueError(f"constraints[{i}] must be a dict, got {type(con).__name__}")
        kind = con.get("type")
        if kind not in ("eq", "ineq"):
            raise ValueError(f"constraints[{i}]['type'] must be 'eq' or 'ineq', got {kind!r}")
        cfun = con.get("fun")
        if not callable(cfun):
            raise ValueError(f"constraints[{i}]['fun'] must be callable")
        cjac = con.get("jac")
        if cjac is not None and not callable(cjac):
            raise ValueError(f"constraints[{i}]['jac'] must be callable or None")
        args = con.get("args", ())
        if not isinstance(args, Iterable):
            raise TypeError(f"'{type(args).__name__}' object is not iterable")  # as tuple(args) says
        specs.append(ConstraintSpec(kind, cfun, cjac, tuple(args)))
    return specs


# ---- Private API: driver


def _restore_all(P: ScaledProblem, z: Array, maxiter: int = 40) -> tuple[Array, bool]:
    """Least-norm Newton restoration of all free variables onto ``C(z) = 0`` (bounded)."""
    lo, hi = P.lo, P.hi
    z = np.clip(z, lo, hi)
    with np.errstate(all="ignore"):
        c = P.cons(z)
        res = float(np.max(np.abs(c))) if c.size else 0.0
        for _ in range(maxiter):
            if not np.isfinite(res):
                return z, False
            if res <= FEAS_TOL:
                return z, True
            J = P.jac(z)
            if not np.all(np.isfinite(J)):
                return z, False
            free = lo < hi
            dz = np.zeros_like(z)
            for _ in range(z.size + 1):
                cols = np.flatnonzero(free)
                if cols.size == 0:
                    break
                d = np.linalg.lstsq(J[:, cols], -c, rcond=None)[0]
                dz[:] = 0.0
                dz[cols] = d
                atlo, athi = at_bounds(z, lo, hi)
                block = free & ((atlo & (dz < 0)) | (athi & (dz > 0)))
                if not np.any(block):
                    break
                free &= ~block
            t = 1.0
            for _ in range(30):
                zn = np.clip(z + t * dz, lo, hi)
                cn = P.cons(zn)
                new = float(np.max(np.abs(cn)))
                if np.isfinite(new) and new < res:
                    break
                t *= 0.5
            else:
                return z, False
            z, c, res = zn, cn, new
        return z, res <= FEAS_TOL


def _solve(P: ScaledProblem, tol: float, maxiter: int, progress: ProgressCallback | None) -> GRGResult:
    m = P.m
    z = P.z_of(P.xs)
    nit = 0
    phase1_note = ""
    feasible = m == 0 or float(np.max(np.abs(P.cons(z)))) <= FEAS_TOL
    if not feasible:
        z, feasible = _restore_all(P, z)
    if not feasible:
        z, feasible, msg1, it1 = _phase1(P, z, tol, maxiter, progress)
        nit += it1
        phase1_note = f" (after {it1} phase-1 iterations)"
        if not feasible:
            return GRGResult(
                x=P.x_of(z), fun=P.value(z) / P.fscale, success=False,
                message=f"no feasible point found: phase 1 stopped with '{msg1}'",
                nit=nit, nfev=P.nfev, njev=P.njev, max_violation=P.violation(z),
                active=(), multipliers=np.zeros(m), iterations=())

    history = _History(P)
    rescales = 0
    while True:
        run = ReducedGradientRun(P, P.lo, P.hi, tol, progress, maxiter)
        run.rescale = P.wants_rescale if rescales < _MAX_RESCALES else None
        z, ok, msg, it, pi, _ = run.run(
            z, nit, None, functools.partial(history.record, base=nit, skip_first=rescales > 0))
        nit += it
        if msg != "rescale":
            break
        x = P.x_of(z)
        P.rescale(x)
        z = P.z_of(x)
        rescales += 1
    active, multipliers = _active_set(P, z, pi)
    return GRGResult(
        x=P.x_of(z), fun=P.value(z) / P.fscale, success=ok, message=msg + phase1_note,
        nit=nit, nfev=P.nfev, njev=P.njev, max_violation=P.violation(z),
        active=active, multipliers=multipliers, iterations=tuple(history.items))


def _phase1(P: ScaledProblem, z: Array, tol: float, maxiter: int, progress: ProgressCallback | None
            ) -> tuple[Array, bool, str, int]:
    """Phase 1 from the infeasible ``z``: GRG on the artificial violations, then restoration.

    Returns ``(z, feasible, phase-1 message, phase-1 iterations)``.
    """
    m = P.m
    Q = Phase1Problem(P)
    c = P.cons(z)
    zq = np.concatenate([z, np.maximum(-c, 0.0), np.maximum(c, 0.0)])
    loq = np.concatenate([P.lo, np.zeros(2 * m)])
    hiq = np.concatenate([P.hi, np.full(2 * m, np.inf)])
    run1 = ReducedGradientRun(Q, loq, hiq, tol, progress, maxiter)
    zq, _, msg1, it1, _, _ = run1.run(zq, 0, 0.1 * FEAS_TOL, None)
    z, feasible = _restore_all(P, zq[: P.N])
    return z, feasible, msg1, it1


def _active_set(P: ScaledProblem, z: Array, pi: Array) -> tuple[tuple[int, ...], Array]:
    """Active rows (every equality, inequalities at zero slack) and caller-unit multipliers."""
    m = P.m
    multipliers = pi * P.rho / P.fscale
    slack = z[P.n:]
    active_rows = [i for i in range(m) if not P.is_ineq[i]]
    active_rows += [int(i) for k, i in enumerate(P.slack_rows) if slack[k] <= _ACTIVE_TOL]
    inactive = np.ones(m, bool)
    inactive[active_rows] = False
    multipliers[inactive] = 0.0  # exact zero for rows off the active set (round-off otherwise)
    return tuple(sorted(active_rows)), multipliers


@dataclass
class _History:
    """The feasible iterates of all runs on ``P``, in the caller's units."""

    P: ScaledProblem
    items: list[GRGIteration] = field(default_factory=list)

    def record(self, k: int, zk: Array, fk: float, step: float, rg: float, base: int = 0,
               skip_first: bool = False) -> None:
        if k == 0 and skip_first:
            return  # same point as the last record of the previous (differently scaled) run
        P = self.P
        self.items.append(GRGIteration(nit=base + k, x=P.x_of(zk).copy(), fun=fk / P.fscale,
                                       max_violation=P.violation(zk), step_length=step,
                                       reduced_gradient_norm=rg))
