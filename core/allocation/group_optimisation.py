"""The surrogate optimisation of one tolerance group (serial paper §III.II, Eqs. 3–4).

In each group the symmetric half-widths ``h`` minimise the reciprocal-power cost
``Σ b_i / (2 h_i)`` of :mod:`robotol.core.allocation.cost` subject to the per-axis bound

    g_k(h) = ‖ |J_k| h ‖₂ ≤ share

at every survey pose k, with ``J_k`` the (3, n) parameter Jacobian at the pose
(why this bound: see :mod:`robotol.core.allocation.first_allocation`). With an orientation limit each
pose adds the same bound of the tool frame's rotation angle,

    g_k^ω(h) = ‖ |J_ω,k| h ‖₂ ≤ angle share,

``J_ω,k`` the (3, n) orientation Jacobian (:func:`robotol.core.serial.kinematics.orientation_jacobian`,
rad per rad; to first order the rotation error's angle is ``‖J_ω δ‖``, so this bounds it over
the box as ``g_k`` bounds the distance). The problem is convex and smooth for ``h > 0``
and is solved with GRG (:func:`robotol.core.optimize.grg.minimize_grg`) or, as the independent
cross-check, with SciPy's SLSQP.

Units: mm and rad; half-widths ``h`` (``±h``).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from robotol.core.allocation.problem import AllocationError
from robotol.core.optimize.grg import GRGResult, minimize_grg
from robotol.core.progress import ProgressCallback

Array = NDArray[np.float64]


def surrogate_worst_case(jacobians: Array, half_widths: Array) -> Array:
    """The allocation constraint ``‖ |J_k| h ‖₂`` at every pose, mm.

    Parameters
    ----------
    jacobians : ndarray, shape (P, 3, n)
        Parameter Jacobians at P poses (mm per mm / mm per rad).
    half_widths : ndarray, shape (n,)
        Symmetric half-widths h (mm / rad).

    Returns
    -------
    ndarray, shape (P,)
        An upper bound of ``max ‖J_k δ‖`` over the box ``|δ| <= h`` at each pose.
    """
    jac = np.asarray(jacobians, dtype=float)
    h = np.asarray(half_widths, dtype=float)
    return np.linalg.norm(np.abs(jac) @ h, axis=-1)


# ---- The optimisation of one group


@dataclass(frozen=True)
class GroupOptimum:
    """Optimum of one group's allocation problem.

    Attributes
    ----------
    half_widths : ndarray, shape (n,)
        Optimal half-widths, mm / rad.
    cost : float
        Σ b_i / (2 h_i) at the optimum.
    constraint : ndarray, shape (P,)
        The surrogate worst case at each pose, mm (<= share at a feasible point).
    result : GRGResult
        The solver's own report (for ``method="slsqp"`` converted to the same fields).
    method : str
    angle_constraint : ndarray, shape (P,), or None
        The surrogate rotation angle ``‖ |J_ω,k| h ‖`` at each pose, rad (None without an
        angle share).
    """

    half_widths: Array
    cost: float
    constraint: Array
    result: GRGResult
    method: str
    angle_constraint: Array | None = None


def optimise_group(
    jacobians: Array,
    coefficients: Array,
    bounds: Sequence[tuple[float, float]],
    share: float,
    *,
    method: Literal["grg", "slsqp"] = "grg",
    progress: ProgressCallback | None = None,
    angle_jacobians: Array | None = None,
    angle_share: float | None = None,
) -> GroupOptimum:
    """Minimise ``Σ b_i / (2 h_i)`` subject to ``‖ |J_k| h ‖ <= share`` at every pose.

    With ``angle_jacobians`` and ``angle_share`` also ``‖ |J_ω,k| h ‖ <= angle_share``.

    Parameters
    ----------
    jacobians : array-like, shape (P, 3, n)
        Parameter Jacobians at the survey poses.
    coefficients : array-like, shape (n,)
        Cost coefficients b_i of :func:`allocation.cost.cost_coefficients` (cost = Σ b_i / width_i).
    bounds : sequence of (tightest, loosest), length n
        Half-width bounds, mm / rad.
    share : float
        The group's share of r, mm.
    method : {"grg", "slsqp"}
        ``"grg"`` (the product) or SciPy's SLSQP (the independent cross-check).
    progress : callable, optional
        Per solver iteration; False cancels.
    angle_jacobians : array-like, shape (P, 3, n), optional
        Orientation Jacobians at the same poses (rad per rad, 0 for lengths).
    angle_share : float, optional
        The group's share of the orientation limit, rad (with ``angle_jacobians``).

    Raises
    ------
    AllocationError
        If the tightest bounds alone already exceed the share at some pose.
    """
    jac = np.asarray(jacobians, dtype=float)
    if jac.ndim != 3 or jac.shape[1] != 3:
        raise ValueError(f"jacobians must have shape (P, 3, n), got {jac.shape}")
    n = jac.shape[2]
    b = np.asarray(coefficients, dtype=float).reshape(-1)
    if b.shape != (n,):
        raise ValueError(f"coefficients must have shape ({n},), got {b.shape}")
    lo = np.array([bd[0] for bd in bounds], dtype=float)
    hi = np.array([bd[1] for bd in bounds], dtype=float)
    if lo.shape != (n,) or hi.shape != (n,):
        raise ValueError(f"bounds must give {n} (tightest, loosest) pairs")
    if share <= 0:
        raise ValueError(f"share must be > 0 mm, got {share}")
    at_tightest = surrogate_worst_case(jac, lo)
    if np.any(at_tightest > share):
        k = int(np.argmax(at_tightest))
        raise AllocationError(
            f"even the tightest bounds give a worst case of {at_tightest[k]:.4g} mm at survey pose "
            f"{k + 1}, more than the share of {share:.4g} mm: loosen r or tighten the bounds")
    turn = _angle_rows(angle_jacobians, angle_share, jac.shape, lo)
    if turn is not None:
        return _optimise_both(jac, turn, float(angle_share), b, lo, hi, share,  # type: ignore[arg-type]
                              method=method, progress=progress)

    # Scaled variables x_i = h_i / h_typ_i, h_typ_i = share / max_k ‖J_k[:, i]‖: the
    # half-width that alone would use the whole share. Parameters with no effect at
    # any pose are set to their loosest bound and left out.
    col = np.linalg.norm(jac, axis=1).max(axis=0) if len(jac) else np.zeros(n)
    free = col > 1e-12 * max(float(col.max(initial=0.0)), 1.0)
    h = hi.copy()
    nf = int(free.sum())
    if nf == 0:
        empty = GRGResult(x=np.zeros(0), fun=0.0, success=True, message="no parameter has an effect",
                          nit=0, nfev=0, njev=0, max_violation=0.0, active=(),
                          multipliers=np.zeros(len(jac)))
        return GroupOptimum(h, float(np.sum(b / (2 * h))), surrogate_worst_case(jac, h), empty, method)
    h_typ = share / col[free]
    m_mat = np.abs(jac[:, :, free]) * (h_typ / share)[None, None, :]  # (P, 3, nf)
    fixed_part = np.abs(jac[:, :, ~free]) @ hi[~free] / share  # (P, 3)
    xlo, xhi = lo[free] / h_typ, hi[free] / h_typ
    result, x = _solve_scaled(m_mat, fixed_part, b[free] / 2.0 / h_typ, xlo, xhi,
                              method=method, progress=progress)
    h[free] = np.clip(x, xlo, xhi) * h_typ
    return GroupOptimum(
        half_widths=h, cost=float(np.sum(b / (2.0 * h))), constraint=surrogate_worst_case(jac, h),
        result=result, method=method,
    )


def _angle_rows(angle_jacobians: Array | None, angle_share: float | None,
                shape: tuple[int, ...], lo: Array) -> Array | None:
    """The orientation Jacobians of the poses where the group turns the tool (None: no angle rows)."""
    if angle_jacobians is None or angle_share is None:
        return None
    turn = np.asarray(angle_jacobians, dtype=float)
    if turn.shape != shape:
        raise ValueError(f"angle_jacobians must have shape {shape}, got {turn.shape}")
    if not angle_share > 0:
        raise ValueError(f"angle_share must be > 0 rad, got {angle_share}")
    turning = np.abs(turn).max(axis=(1, 2), initial=0.0) > 0.0
    if not np.any(turning):
        return None  # the group cannot turn the tool: the position problem alone
    at_tightest = surrogate_worst_case(turn, lo)
    if np.any(at_tightest > angle_share):
        k = int(np.argmax(at_tightest))
        raise AllocationError(
            f"even the tightest bounds give a rotation of {at_tightest[k]:.4g} rad at survey pose "
            f"{k + 1}, more than the share of {angle_share:.4g} rad of the orientation limit: "
            "loosen the limit or tighten the bounds")
    return turn


def _optimise_both(jac: Array, turn: Array, angle_share: float, b: Array, lo: Array, hi: Array,
                   share: float, *, method: str, progress: ProgressCallback | None) -> GroupOptimum:
    """The group problem with the position rows (per pose, mm) and the angle rows (rad).

    Both kinds of row are divided by their share, so each reads ``1 - g / share >= 0``;
    the variables are scaled by the half-width that alone would use a whole share (the
    smaller of the two).
    """
    full_turn = turn
    turn = turn[np.abs(turn).max(axis=(1, 2)) > 0.0]  # only the poses where the group turns the tool
    col = np.linalg.norm(jac, axis=1).max(axis=0)
    col_turn = np.linalg.norm(turn, axis=1).max(axis=0)
    reach = np.maximum(col / share, col_turn / angle_share)  # share used per unit half-width
    free = reach > 1e-12 * max(float(reach.max(initial=0.0)), 1.0 / share)
    h = hi.copy()
    h_typ = 1.0 / reach[free]
    rows = np.concatenate([np.abs(jac) / share, np.abs(turn) / angle_share])  # (P + P', 3, n)
    m_mat = rows[:, :, free] * h_typ[None, None, :]
    fixed_part = rows[:, :, ~free] @ hi[~free]
    xlo, xhi = lo[free] / h_typ, hi[free] / h_typ
    result, x = _solve_scaled(m_mat, fixed_part, b[free] / 2.0 / h_typ, xlo, xhi,
                              method=method, progress=progress)
    h[free] = np.clip(x, xlo, xhi) * h_typ
    return GroupOptimum(
        half_widths=h, cost=float(np.sum(b / (2.0 * h))), constraint=surrogate_worst_case(jac, h),
        result=result, method=method, angle_constraint=surrogate_worst_case(full_turn, h),
    )


def _solve_scaled(m_mat: Array, fixed_part: Array, beta: Array, xlo: Array, xhi: Array, *,
                  method: str, progress: ProgressCallback | None) -> tuple[GRGResult, Array]:
    """Minimise Σ beta/x subject to ‖m_mat·x + fixed_part‖ ≤ 1 per row, xlo ≤ x ≤ xhi.

    The scaled group problem both optimisations share (rows of shares, variables of typical
    half-widths); GRG, or SciPy's SLSQP as its cross-check. Returns the result and x.
    """
    x0 = np.clip(np.full(len(beta), 1.0 / len(beta)), xlo, xhi)
    f0 = float(np.sum(beta / x0))

    def objective(x: Array) -> float:
        return float(np.sum(beta / x)) / f0

    def objective_grad(x: Array) -> Array:
        return -beta / (x * x) / f0

    def constraint(x: Array) -> Array:
        return 1.0 - np.linalg.norm(m_mat @ x + fixed_part, axis=-1)

    def constraint_jac(x: Array) -> Array:
        v = m_mat @ x + fixed_part  # (rows, 3)
        norm = np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-300)
        return -np.einsum("pa,pai->pi", v / norm, m_mat)

    box = list(zip(xlo, xhi, strict=True))
    if method == "grg":
        result = minimize_grg(objective, x0, jac=objective_grad, bounds=box,
                              constraints=[{"type": "ineq", "fun": constraint, "jac": constraint_jac}],
                              tol=1e-9, maxiter=500, progress=progress)
        return result, np.asarray(result.x, dtype=float)
    if method == "slsqp":
        return _slsqp(objective, objective_grad, constraint, constraint_jac, x0, box)
    raise ValueError(f"method must be 'grg' or 'slsqp', got {method!r}")


def _slsqp(
    objective: Callable[[Array], float],
    objective_grad: Callable[[Array], Array],
    constraint: Callable[[Array], Array],
    constraint_jac: Callable[[Array], Array],
    x0: Array,
    box: list[tuple[float, float]],
) -> tuple[GRGResult, Array]:
    """The same problem through SciPy's SLSQP (the cross-check of GRG)."""
    from scipy.optimize import minimize

    res = minimize(objective, x0, jac=objective_grad, method="SLSQP", bounds=box,
                   constraints=[{"type": "ineq", "fun": constraint, "jac": constraint_jac}],
                   options={"ftol": 1e-14, "maxiter": 1000})
    x = np.asarray(res.x, dtype=float)
    violation = float(max(0.0, -float(np.min(constraint(x)))))
    converted = GRGResult(x=x, fun=float(res.fun), success=bool(res.success), message=str(res.message),
                          nit=int(res.nit), nfev=int(res.nfev), njev=int(res.njev),
                          max_violation=violation, active=(), multipliers=np.zeros(0))
    return converted, x


__all__ = ["GroupOptimum", "optimise_group", "surrogate_worst_case"]
