"""Tests for :mod:`optimize.grg`: closed-form KKT optima, Hock–Schittkowski, SLSQP cross-checks."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize, rosen, rosen_der

from robotol.core.optimize.grg import GRGIteration, GRGResult, minimize_grg
from robotol.core.progress import Cancelled

# ---- closed-form KKT optima of  min sum c_i / t_i

C = np.array([0.01, 1.0, 100.0, 5.0, 2.0])
W = np.array([1e3, 1.0, 0.1, 10.0, 0.5])


def _recip(c: np.ndarray):
    return (lambda t: float(np.sum(c / t))), (lambda t: -c / t**2)


def _linear_optimum(c: np.ndarray, w: np.ndarray, b: float) -> tuple[np.ndarray, float]:
    """t_i = b sqrt(c_i / w_i) / sum_j sqrt(c_j w_j); multiplier (sum sqrt(c w) / b)^2."""
    s = np.sum(np.sqrt(c * w))
    return b * np.sqrt(c / w) / s, (s / b) ** 2


def _quadratic_optimum(c: np.ndarray, w: np.ndarray, b: float) -> tuple[np.ndarray, float]:
    """Stationarity c_i/t_i^2 = 2 lam w_i t_i gives t_i = k (c_i/w_i)^(1/3), lam = 1/(2 k^3)."""
    k = np.sqrt(b / np.sum(w ** (1 / 3) * c ** (2 / 3)))
    return k * (c / w) ** (1 / 3), 1.0 / (2.0 * k**3)


@pytest.mark.parametrize("analytic", [True, False])
def test_linear_budget_matches_closed_form(analytic: bool) -> None:
    b = 2.0
    t_star, lam = _linear_optimum(C, W, b)
    f, df = _recip(C)
    con = {"type": "ineq", "fun": lambda t: b - W @ t}
    if analytic:
        con["jac"] = lambda t: -W
    res = minimize_grg(f, np.full(C.size, 1e-4), jac=df if analytic else None,
                       bounds=[(1e-6, 100.0)] * C.size, constraints=[con])
    assert isinstance(res, GRGResult)
    assert res.success, res.message
    np.testing.assert_allclose(res.x, t_star, rtol=1e-6)
    assert res.fun == pytest.approx(np.sum(np.sqrt(C * W)) ** 2 / b, rel=1e-10)
    assert res.active == (0,)
    np.testing.assert_allclose(res.multipliers, [lam], rtol=1e-5)
    assert res.max_violation <= 1e-9


def test_linear_budget_with_active_upper_bound() -> None:
    b = 2.0
    t_free, _ = _linear_optimum(C, W, b)
    u = 0.5 * t_free[2]  # cap the variable that wants to be largest
    # bound active: t_2 = u, the rest share b' = b - w_2 u by the same formula
    rest = np.array([0, 1, 3, 4])
    t_rest, lam = _linear_optimum(C[rest], W[rest], b - W[2] * u)
    t_star = np.empty(C.size)
    t_star[2], t_star[rest] = u, t_rest
    # KKT sign of the bound multiplier: c_2/u^2 - lam w_2 >= 0, so the bound is truly active
    assert C[2] / u**2 - lam * W[2] > 0
    f, df = _recip(C)
    bounds = [(1e-6, 100.0)] * C.size
    bounds[2] = (1e-6, u)
    res = minimize_grg(f, np.full(C.size, 1e-4), jac=df, bounds=bounds,
                       constraints=[{"type": "ineq", "fun": lambda t: b - W @ t}])
    assert res.success, res.message
    np.testing.assert_allclose(res.x, t_star, rtol=1e-6)
    assert res.x[2] == u
    np.testing.assert_allclose(res.multipliers, [lam], rtol=1e-5)


def test_quadratic_budget_matches_closed_form() -> None:
    b = 0.3
    t_star, lam = _quadratic_optimum(C, W, b)
    f, df = _recip(C)
    res = minimize_grg(f, np.full(C.size, 1e-3), jac=df, bounds=[(1e-6, 10.0)] * C.size,
                       constraints=[{"type": "ineq", "fun": lambda t: b - W @ t**2,
                                     "jac": lambda t: -2 * W * t}])
    assert res.success, res.message
    np.testing.assert_allclose(res.x, t_star, rtol=1e-6)
    np.testing.assert_allclose(res.multipliers, [lam], rtol=1e-5)
    assert res.active == (0,)


def test_quadratic_budget_with_active_lower_bound() -> None:
    b = 0.3
    t_free, _ = _quadratic_optimum(C, W, b)
    j = 1
    low = 1.5 * t_free[j]
    rest = np.array([i for i in range(C.size) if i != j])
    t_rest, lam = _quadratic_optimum(C[rest], W[rest], b - W[j] * low**2)
    t_star = np.empty(C.size)
    t_star[j], t_star[rest] = low, t_rest
    # lower-bound multiplier 2 lam w_j l - c_j / l^2 must be >= 0
    assert 2 * lam * W[j] * low - C[j] / low**2 > 0
    f, df = _recip(C)
    bounds = [(1e-6, 10.0)] * C.size
    bounds[j] = (low, 10.0)
    res = minimize_grg(f, np.full(C.size, 1e-3), jac=df, bounds=bounds,
                       constraints=[{"type": "ineq", "fun": lambda t: b - W @ t**2}])
    assert res.success, res.message
    np.testing.assert_allclose(res.x, t_star, rtol=1e-6)
    assert res.x[j] == low


def test_inactive_constraint_has_zero_multiplier() -> None:
    b = 2.0
    t_star, _ = _linear_optimum(C, W, b)
    f, df = _recip(C)
    res = minimize_grg(f, np.full(C.size, 1e-4), jac=df, bounds=[(1e-6, 100.0)] * C.size,
                       constraints=[{"type": "ineq", "fun": lambda t: [b - W @ t, 10.0 - t.sum()]}])
    assert res.success, res.message
    np.testing.assert_allclose(res.x, t_star, rtol=1e-6)
    assert res.active == (0,)
    assert res.multipliers[1] == 0.0


# ---- Rosenbrock with an active bound


def test_rosenbrock_bounded_optimum_on_bound() -> None:
    # x1 <= 0.5 binds: with x1 fixed the best x2 is x1^2, and (1 - x1)^2 falls up to x1 = 0.5,
    # so x* = (0.5, 0.25), f* = 0.25, and df/dx1 = -1 < 0 there (bound multiplier 1).
    bounds = [(-1.5, 0.5), (-0.5, 2.0)]
    ref = minimize(rosen, [-1.2, 1.0], jac=rosen_der, method="L-BFGS-B", bounds=bounds,
                   options={"ftol": 1e-15, "gtol": 1e-12})
    np.testing.assert_allclose(ref.x, [0.5, 0.25], atol=1e-6)
    for jac in (rosen_der, None):
        res = minimize_grg(rosen, [-1.2, 1.0], jac=jac, bounds=bounds)
        assert res.success, res.message
        assert res.x[0] == 0.5
        np.testing.assert_allclose(res.x, [0.5, 0.25], rtol=1e-7)
        assert res.fun == pytest.approx(0.25, rel=1e-10)
        assert res.fun <= ref.fun + 1e-12
        assert res.active == ()


# ---- Hock–Schittkowski


def test_hs71_published_optimum() -> None:
    def f(x: np.ndarray) -> float:
        return float(x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2])

    cons = [{"type": "ineq", "fun": lambda x: np.prod(x) - 25.0},
            {"type": "eq", "fun": lambda x: x @ x - 40.0}]
    res = minimize_grg(f, [1.0, 5.0, 5.0, 1.0], bounds=[(1.0, 5.0)] * 4, constraints=cons)
    assert res.success, res.message
    assert res.fun == pytest.approx(17.0140173, rel=1e-6)
    np.testing.assert_allclose(res.x, [1.0, 4.7429994, 3.8211503, 1.3794082], rtol=1e-6)
    assert res.active == (0, 1)
    # published multipliers (product constraint, sphere constraint) in grad f = sum l_i grad g_i
    np.testing.assert_allclose(res.multipliers, [0.55229366, -0.16146857], rtol=1e-5)
    assert res.max_violation <= 1e-8


def test_hs7_equality_constraint_infeasible_start() -> None:
    res = minimize_grg(lambda x: float(np.log1p(x[0] ** 2) - x[1]), [2.0, 2.0],
                       constraints={"type": "eq",
                                    "fun": lambda x: (1 + x[0] ** 2) ** 2 + x[1] ** 2 - 4.0})
    assert res.success, res.message
    assert res.fun == pytest.approx(-np.sqrt(3.0), rel=1e-6)
    np.testing.assert_allclose(res.x, [0.0, np.sqrt(3.0)], atol=1e-6)


# ---- random reciprocal-cost problems against SLSQP


def _random_problem(seed: int):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(6, 13))
    c = rng.uniform(0.5, 50.0, n)
    t_ref = rng.uniform(0.02, 0.3, n)
    A = np.abs(rng.normal(size=(3, n))) + 0.05
    b = A @ t_ref * rng.uniform(0.7, 1.3, 3)
    M = rng.normal(size=(n, n))
    Q = M @ M.T / n + 0.1 * np.eye(n)
    bq = float(t_ref @ Q @ t_ref) * rng.uniform(0.6, 1.4)

    def g(t: np.ndarray) -> np.ndarray:
        return np.concatenate([b - A @ t, [bq - t @ Q @ t]])

    def dg(t: np.ndarray) -> np.ndarray:
        return np.vstack([-A, -2.0 * (Q @ t)])

    bounds = [(1e-3, 0.5)] * n
    return n, c, g, dg, bounds, t_ref


def _slsqp_reference(f, df, g, dg, bounds, s: np.ndarray):
    """SLSQP on the problem rescaled by ``t = s * y`` and ``f / f(s)``.

    Unscaled, SLSQP stalls far from the optimum on these problems (costs ~1e5 at the
    start, gradients ~1e7), so the reference is computed where it is well conditioned.
    """
    f_s = f(s)
    cons = [{"type": "ineq", "fun": lambda y: g(s * y), "jac": lambda y: dg(s * y) * s}]
    ref = minimize(lambda y: f(s * y) / f_s, np.full(s.size, 0.5),
                   jac=lambda y: df(s * y) * s / f_s, method="SLSQP",
                   bounds=[(lo / si, hi / si) for (lo, hi), si in zip(bounds, s, strict=True)],
                   constraints=cons, options={"ftol": 1e-15, "maxiter": 1000})
    assert ref.success, ref.message
    return s * ref.x, ref.fun * f_s


@pytest.mark.parametrize("seed", range(20))
def test_random_reciprocal_problems_match_slsqp(seed: int) -> None:
    n, c, g, dg, bounds, t_ref = _random_problem(seed)
    f, df = _recip(c)
    x_ref, f_ref = _slsqp_reference(f, df, g, dg, bounds, t_ref)
    # even seeds start at a feasible point far from the optimum, odd ones at an infeasible one
    x0 = np.full(n, 2e-3) if seed % 2 == 0 else 2.0 * t_ref
    assert np.all(g(x0) > 0) == (seed % 2 == 0)
    res = minimize_grg(f, x0, jac=df, bounds=bounds,
                       constraints=[{"type": "ineq", "fun": g, "jac": dg}])
    assert res.success, res.message
    assert res.max_violation <= 1e-8
    assert res.fun == pytest.approx(f_ref, rel=1e-6)
    assert res.fun <= f_ref * (1 + 1e-9)
    np.testing.assert_allclose(res.x, x_ref, rtol=1e-5)
    # KKT: multipliers of inequality rows are non-negative, zero off the active set
    lam = res.multipliers
    assert np.all(lam >= -1e-8)
    inactive = [i for i in range(lam.size) if i not in res.active]
    assert np.all(lam[inactive] == 0.0)
    # stationarity on the variables off their bounds: grad f = sum lam_i grad g_i
    lo, hi = np.array(bounds).T
    free = (res.x > lo + 1e-9) & (res.x < hi - 1e-9)
    resid = df(res.x) - dg(res.x).T @ lam
    np.testing.assert_allclose(resid[free], 0.0, atol=1e-5 * np.max(np.abs(df(res.x))))


# ---- history, progress and cancel


def test_history_is_feasible_and_descending() -> None:
    f, df = _recip(C)
    res = minimize_grg(f, np.full(C.size, 1e-4), jac=df, bounds=[(1e-6, 100.0)] * C.size,
                       constraints=[{"type": "ineq", "fun": lambda t: 2.0 - W @ t}])
    hist = res.iterations
    assert len(hist) == res.nit + 1
    assert all(isinstance(h, GRGIteration) for h in hist)
    assert [h.nit for h in hist] == list(range(res.nit + 1))
    funs = np.array([h.fun for h in hist])
    assert np.all(np.diff(funs) <= 1e-12 * funs[:-1])
    assert max(h.max_violation for h in hist) <= 1e-9
    assert hist[-1].reduced_gradient_norm <= 1e-8
    assert hist[0].step_length == 0.0
    assert res.nfev >= res.nit
    assert res.njev >= res.nit


def test_progress_reports_and_cancel_raises() -> None:
    calls: list[tuple[int, int]] = []

    def record(done: int, total: int) -> bool:
        calls.append((done, total))
        return True

    res = minimize_grg(rosen, [-1.2, 1.0], jac=rosen_der, maxiter=200, progress=record)
    assert res.success
    assert calls
    assert all(total == 200 for _, total in calls)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)

    def stop_at_three(done: int, total: int) -> bool:
        return done < 3

    with pytest.raises(Cancelled):
        minimize_grg(rosen, [-1.2, 1.0], jac=rosen_der, progress=stop_at_three)


def test_maxiter_reports_failure() -> None:
    res = minimize_grg(rosen, [-1.2, 1.0], jac=rosen_der, maxiter=3)
    assert not res.success
    assert "maximum number of iterations" in res.message
    assert res.nit == 3


# ---- bad input


def test_bad_inputs_raise_value_error() -> None:
    with pytest.raises(ValueError, match=r"1-D array, got shape \(2, 2\)"):
        minimize_grg(rosen, np.ones((2, 2)))
    with pytest.raises(ValueError, match="finite"):
        minimize_grg(rosen, [1.0, np.nan])
    with pytest.raises(ValueError, match="lower bound greater than upper bound for variable 1"):
        minimize_grg(rosen, [0.0, 0.0], bounds=[(0, 1), (2, 1)])
    with pytest.raises(ValueError, match=r"one \(lo, hi\) pair per variable"):
        minimize_grg(rosen, [0.0, 0.0], bounds=[(0, 1)])
    with pytest.raises(ValueError, match="'eq' or 'ineq'"):
        minimize_grg(rosen, [0.0, 0.0], constraints=[{"type": "le", "fun": np.sum}])
    with pytest.raises(ValueError, match="tol"):
        minimize_grg(rosen, [0.0, 0.0], tol=0.0)


# ---- infeasible starts


def test_phase1_recovers_when_restoration_fails(monkeypatch: pytest.MonkeyPatch) -> None:
    import robotol.core.optimize.grg as grg

    real = grg._restore_all
    calls = []

    def fail_first(*args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            return args[1], False  # force the phase-1 GRG on the artificial variables
        return real(*args, **kwargs)

    monkeypatch.setattr(grg, "_restore_all", fail_first)
    cons = [{"type": "ineq", "fun": lambda x: np.prod(x) - 25.0},
            {"type": "eq", "fun": lambda x: x @ x - 40.0}]
    res = minimize_grg(lambda x: float(x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2]),
                       [1.0, 5.0, 5.0, 1.0], bounds=[(1.0, 5.0)] * 4, constraints=cons)
    assert len(calls) == 2
    assert res.success, res.message
    assert "phase-1" in res.message
    assert res.fun == pytest.approx(17.0140173, rel=1e-6)
    assert res.iterations[0].nit > 0  # history starts after the phase-1 iterations


def test_infeasible_problem_reports_failure() -> None:
    res = minimize_grg(lambda x: float(x @ x), [0.0, 0.0], bounds=[(None, 2.0), (None, None)],
                       constraints={"type": "ineq", "fun": lambda x: x[0] - 3.0})
    assert not res.success
    assert "no feasible point" in res.message
    assert res.max_violation == pytest.approx(1.0)
    assert res.x[0] == 2.0
