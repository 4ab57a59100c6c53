"""GRG on Hock–Schittkowski problems with their published optima and starting points.

Problems, starting points, x* and f* from W. Hock and K. Schittkowski, *Test Examples for
Nonlinear Programming Codes*, Lecture Notes in Economics and Mathematical Systems 187
(Springer, 1981), written with ``g(x) >= 0`` for inequalities as SciPy's SLSQP takes them.
Each published f* is cross-checked by evaluating f at the published x* (and x* for
feasibility). Convex problems (convex objective, linear equalities, concave ``g``) must
reach f* to 1e-6 relative (1e-8 absolute where f* = 0); on the others, whose local optima
depend on the start, GRG must do no worse than SLSQP from the same start.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pytest
from scipy.optimize import minimize

from robotol.core.optimize.grg import minimize_grg

Array = np.ndarray
SQRT2 = np.sqrt(2.0)


@dataclass(frozen=True)
class HSProblem:
    """One Hock–Schittkowski problem: ``min f`` s.t. ``eq(x) = 0``, ``ineq(x) >= 0``, bounds."""

    number: int
    f: Callable[[Array], float]
    x0: tuple[float, ...]
    x_star: tuple[float, ...]
    f_star: float
    convex: bool
    eq: Callable[[Array], Any] | None = None
    ineq: Callable[[Array], Any] | None = None
    bounds: tuple[tuple[float | None, float | None], ...] | None = None
    # the published x* of some problems has 7 significant digits: its feasibility and f(x*)
    # agree with the published f* only to that rounding
    x_star_tol: float = 1e-9
    f_star_rel: float = 1e-9
    constraints: list[dict[str, Any]] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        cons = []
        if self.eq is not None:
            cons.append({"type": "eq", "fun": self.eq})
        if self.ineq is not None:
            cons.append({"type": "ineq", "fun": self.ineq})
        object.__setattr__(self, "constraints", cons)

    def violation(self, x: Array) -> float:
        v = [0.0]
        if self.eq is not None:
            v.append(float(np.max(np.abs(np.atleast_1d(self.eq(x))))))
        if self.ineq is not None:
            v.append(float(np.max(-np.atleast_1d(self.ineq(x)))))
        if self.bounds is not None:
            lo = np.array([-np.inf if a is None else a for a, _ in self.bounds])
            hi = np.array([np.inf if b is None else b for _, b in self.bounds])
            v += [float(np.max(lo - x)), float(np.max(x - hi))]
        return max(v)


def _a(*v: Any) -> Array:
    return np.array(v, dtype=float)


PROBLEMS = [
    HSProblem(6, lambda x: (1 - x[0]) ** 2, (-1.2, 1.0), (1.0, 1.0), 0.0, False,
              eq=lambda x: 10 * (x[1] - x[0] ** 2)),
    HSProblem(7, lambda x: np.log(1 + x[0] ** 2) - x[1], (2.0, 2.0), (0.0, np.sqrt(3.0)),
              -np.sqrt(3.0), False, eq=lambda x: (1 + x[0] ** 2) ** 2 + x[1] ** 2 - 4),
    HSProblem(9, lambda x: np.sin(np.pi * x[0] / 12) * np.cos(np.pi * x[1] / 16), (0.0, 0.0),
              (-3.0, -4.0), -0.5, False, eq=lambda x: 4 * x[0] - 3 * x[1]),
    HSProblem(14, lambda x: (x[0] - 2) ** 2 + (x[1] - 1) ** 2, (2.0, 2.0),
              ((np.sqrt(7) - 1) / 2, (np.sqrt(7) + 1) / 4), 9 - 23 * np.sqrt(7) / 8, True,
              eq=lambda x: x[0] - 2 * x[1] + 1, ineq=lambda x: -x[0] ** 2 / 4 - x[1] ** 2 + 1),
    HSProblem(21, lambda x: 0.01 * x[0] ** 2 + x[1] ** 2 - 100, (-1.0, -1.0), (2.0, 0.0), -99.96,
              True, ineq=lambda x: 10 * x[0] - x[1] - 10, bounds=((2, 50), (-50, 50))),
    HSProblem(26, lambda x: (x[0] - x[1]) ** 2 + (x[1] - x[2]) ** 4, (-2.6, 2.0, 2.0),
              (1.0, 1.0, 1.0), 0.0, False,
              eq=lambda x: (1 + x[1] ** 2) * x[0] + x[2] ** 4 - 3),
    HSProblem(28, lambda x: (x[0] + x[1]) ** 2 + (x[1] + x[2]) ** 2, (-4.0, 1.0, 1.0),
              (0.5, -0.5, 0.5), 0.0, True, eq=lambda x: x[0] + 2 * x[1] + 3 * x[2] - 1),
    HSProblem(35, lambda x: (9 - 8 * x[0] - 6 * x[1] - 4 * x[2] + 2 * x[0] ** 2 + 2 * x[1] ** 2
                             + x[2] ** 2 + 2 * x[0] * x[1] + 2 * x[0] * x[2]),
              (0.5, 0.5, 0.5), (4 / 3, 7 / 9, 4 / 9), 1 / 9, True,
              ineq=lambda x: 3 - x[0] - x[1] - 2 * x[2], bounds=((0, None),) * 3),
    HSProblem(39, lambda x: -x[0], (2.0, 2.0, 2.0, 2.0), (1.0, 1.0, 0.0, 0.0), -1.0, False,
              eq=lambda x: _a(x[1] - x[0] ** 3 - x[2] ** 2, x[0] ** 2 - x[1] - x[3] ** 2)),
    HSProblem(40, lambda x: -x[0] * x[1] * x[2] * x[3], (0.8, 0.8, 0.8, 0.8),
              (2 ** (-1 / 3), 2 ** (-1 / 2), 2 ** (-11 / 12), 2 ** (-1 / 4)), -0.25, False,
              eq=lambda x: _a(x[0] ** 3 + x[1] ** 2 - 1, x[0] ** 2 * x[3] - x[2],
                              x[3] ** 2 - x[1])),
    HSProblem(42, lambda x: (x[0] - 1) ** 2 + (x[1] - 2) ** 2 + (x[2] - 3) ** 2 + (x[3] - 4) ** 2,
              (1.0, 1.0, 1.0, 1.0), (2.0, 2.0, 0.6 * SQRT2, 0.8 * SQRT2), 28 - 10 * SQRT2, False,
              eq=lambda x: _a(x[0] - 2, x[2] ** 2 + x[3] ** 2 - 2)),
    HSProblem(43, lambda x: (x[0] ** 2 + x[1] ** 2 + 2 * x[2] ** 2 + x[3] ** 2 - 5 * x[0] - 5 * x[1]
                             - 21 * x[2] + 7 * x[3]),
              (0.0, 0.0, 0.0, 0.0), (0.0, 1.0, 2.0, -1.0), -44.0, True,
              ineq=lambda x: _a(
                  8 - x[0] ** 2 - x[1] ** 2 - x[2] ** 2 - x[3] ** 2 - x[0] + x[1] - x[2] + x[3],
                  10 - x[0] ** 2 - 2 * x[1] ** 2 - x[2] ** 2 - 2 * x[3] ** 2 + x[0] + x[3],
                  5 - 2 * x[0] ** 2 - x[1] ** 2 - x[2] ** 2 - 2 * x[0] + x[1] + x[3])),
    HSProblem(48, lambda x: (x[0] - 1) ** 2 + (x[1] - x[2]) ** 2 + (x[3] - x[4]) ** 2,
              (3.0, 5.0, -3.0, 2.0, -2.0), (1.0,) * 5, 0.0, True,
              eq=lambda x: _a(np.sum(x) - 5, x[2] - 2 * (x[3] + x[4]) + 3)),
    HSProblem(51, lambda x: (x[0] - x[1]) ** 2 + (x[1] + x[2] - 2) ** 2 + (x[3] - 1) ** 2
              + (x[4] - 1) ** 2,
              (2.5, 0.5, 2.0, -1.0, 0.5), (1.0,) * 5, 0.0, True,
              eq=lambda x: _a(x[0] + 3 * x[1] - 4, x[2] + x[3] - 2 * x[4], x[1] - x[4])),
    HSProblem(65, lambda x: (x[0] - x[1]) ** 2 + (x[0] + x[1] - 10) ** 2 / 9 + (x[2] - 5) ** 2,
              (-5.0, 5.0, 0.0), (3.650461821, 3.65046168, 4.6204170507), 0.9535288567, True,
              ineq=lambda x: 48 - x[0] ** 2 - x[1] ** 2 - x[2] ** 2,
              bounds=((-4.5, 4.5), (-4.5, 4.5), (-5, 5)), f_star_rel=1e-6),
    HSProblem(71, lambda x: x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2], (1.0, 5.0, 5.0, 1.0),
              (1.0, 4.7429994, 3.8211503, 1.3794082), 17.0140173, False,
              eq=lambda x: x @ x - 40, ineq=lambda x: np.prod(x) - 25, bounds=((1, 5),) * 4,
              x_star_tol=1e-5, f_star_rel=1e-7),
    HSProblem(76, lambda x: (x[0] ** 2 + 0.5 * x[1] ** 2 + x[2] ** 2 + 0.5 * x[3] ** 2 - x[0] * x[2]
                             + x[2] * x[3] - x[0] - 3 * x[1] + x[2] - x[3]),
              (0.5, 0.5, 0.5, 0.5), (3 / 11, 23 / 11, 0.0, 6 / 11), -103 / 22, True,
              ineq=lambda x: _a(5 - x[0] - 2 * x[1] - x[2] - x[3],
                                4 - 3 * x[0] - x[1] - 2 * x[2] + x[3], x[1] + 4 * x[2] - 1.5),
              bounds=((0, None),) * 4),
    HSProblem(77, lambda x: ((x[0] - 1) ** 2 + (x[0] - x[1]) ** 2 + (x[2] - 1) ** 2
                             + (x[3] - 1) ** 4 + (x[4] - 1) ** 6),
              (2.0,) * 5, (1.166172, 1.182111, 1.380257, 1.506036, 0.6109203), 0.24150513, False,
              eq=lambda x: _a(x[0] ** 2 * x[3] + np.sin(x[3] - x[4]) - 2 * SQRT2,
                              x[1] + x[2] ** 4 * x[3] ** 2 - 8 - SQRT2),
              x_star_tol=1e-5, f_star_rel=2e-6),
    HSProblem(79, lambda x: ((x[0] - 1) ** 2 + (x[0] - x[1]) ** 2 + (x[1] - x[2]) ** 2
                             + (x[2] - x[3]) ** 4 + (x[3] - x[4]) ** 4),
              (2.0,) * 5, (1.191127, 1.362603, 1.472818, 1.635017, 1.679081), 0.0787768209, False,
              eq=lambda x: _a(x[0] + x[1] ** 2 + x[2] ** 3 - 2 - 3 * SQRT2,
                              x[1] - x[2] ** 2 + x[3] + 2 - 2 * SQRT2, x[0] * x[4] - 2),
              x_star_tol=1e-5, f_star_rel=1e-6),
    HSProblem(100, lambda x: ((x[0] - 10) ** 2 + 5 * (x[1] - 12) ** 2 + x[2] ** 4
                              + 3 * (x[3] - 11) ** 2 + 10 * x[4] ** 6 + 7 * x[5] ** 2 + x[6] ** 4
                              - 4 * x[5] * x[6] - 10 * x[5] - 8 * x[6]),
              (1.0, 2.0, 0.0, 4.0, 0.0, 1.0, 1.0),
              (2.330499, 1.951372, -0.4775414, 4.365726, -0.6244870, 1.038131, 1.594227),
              680.6300573, False,
              ineq=lambda x: _a(
                  127 - 2 * x[0] ** 2 - 3 * x[1] ** 4 - x[2] - 4 * x[3] ** 2 - 5 * x[4],
                  282 - 7 * x[0] - 3 * x[1] - 10 * x[2] ** 2 - x[3] + x[4],
                  196 - 23 * x[0] - x[1] ** 2 - 6 * x[5] ** 2 + 8 * x[6],
                  -4 * x[0] ** 2 - x[1] ** 2 + 3 * x[0] * x[1] - 2 * x[2] ** 2 - 5 * x[5]
                  + 11 * x[6]),
              x_star_tol=1e-4, f_star_rel=1e-6),
    HSProblem(113, lambda x: (x[0] ** 2 + x[1] ** 2 + x[0] * x[1] - 14 * x[0] - 16 * x[1]
                              + (x[2] - 10) ** 2 + 4 * (x[3] - 5) ** 2 + (x[4] - 3) ** 2
                              + 2 * (x[5] - 1) ** 2 + 5 * x[6] ** 2 + 7 * (x[7] - 11) ** 2
                              + 2 * (x[8] - 10) ** 2 + (x[9] - 7) ** 2 + 45),
              (2.0, 3.0, 5.0, 5.0, 1.0, 2.0, 7.0, 3.0, 6.0, 10.0),
              (2.171996, 2.363683, 8.773926, 5.095984, 0.9906548, 1.430574, 1.321644, 9.828726,
               8.280092, 8.375927),
              24.3062091, True,
              ineq=lambda x: _a(
                  105 - 4 * x[0] - 5 * x[1] + 3 * x[6] - 9 * x[7],
                  -10 * x[0] + 8 * x[1] + 17 * x[6] - 2 * x[7],
                  8 * x[0] - 2 * x[1] - 5 * x[8] + 2 * x[9] + 12,
                  -3 * (x[0] - 2) ** 2 - 4 * (x[1] - 3) ** 2 - 2 * x[2] ** 2 + 7 * x[3] + 120,
                  -5 * x[0] ** 2 - 8 * x[1] - (x[2] - 6) ** 2 + 2 * x[3] + 40,
                  -0.5 * (x[0] - 8) ** 2 - 2 * (x[1] - 4) ** 2 - 3 * x[4] ** 2 + x[5] + 30,
                  -x[0] ** 2 - 2 * (x[1] - 2) ** 2 + 2 * x[0] * x[1] - 14 * x[4] + 6 * x[5],
                  3 * x[0] - 6 * x[1] - 12 * (x[8] - 8) ** 2 + 7 * x[9]),
              x_star_tol=1e-4, f_star_rel=1e-6),
]

IDS = [f"HS{p.number}" for p in PROBLEMS]


def _close(value: float, target: float, rel: float) -> bool:
    return abs(value - target) <= (rel * abs(target) if target != 0 else 1e-8)


def test_the_set_is_large_enough() -> None:
    assert len(PROBLEMS) >= 15
    assert sum(p.convex for p in PROBLEMS) >= 8
    assert len({p.number for p in PROBLEMS}) == len(PROBLEMS)


@pytest.mark.parametrize("problem", PROBLEMS, ids=IDS)
def test_published_optimum_is_consistent(problem: HSProblem) -> None:
    """f at the published x* gives the published f*, and x* is feasible (to its rounding)."""
    x = np.array(problem.x_star)
    assert x.size == len(problem.x0)
    assert problem.violation(x) <= problem.x_star_tol
    assert _close(float(problem.f(x)), problem.f_star, problem.f_star_rel), problem.f(x)


def _slsqp(problem: HSProblem) -> Any:
    return minimize(problem.f, np.array(problem.x0), method="SLSQP", bounds=problem.bounds,
                    constraints=problem.constraints, options={"ftol": 1e-12, "maxiter": 500})


def _grg(problem: HSProblem) -> Any:
    return minimize_grg(problem.f, problem.x0, bounds=problem.bounds,
                        constraints=problem.constraints)


@pytest.mark.parametrize("problem", [p for p in PROBLEMS if p.convex],
                         ids=[f"HS{p.number}" for p in PROBLEMS if p.convex])
def test_convex_problem_reaches_published_optimum(problem: HSProblem) -> None:
    res = _grg(problem)
    assert res.success, res.message
    assert res.max_violation <= 1e-8
    assert _close(res.fun, problem.f_star, 1e-6), (res.fun, problem.f_star)
    assert problem.violation(res.x) <= 1e-8


@pytest.mark.parametrize("problem", [p for p in PROBLEMS if not p.convex],
                         ids=[f"HS{p.number}" for p in PROBLEMS if not p.convex])
def test_nonconvex_problem_no_worse_than_slsqp(problem: HSProblem) -> None:
    res = _grg(problem)
    ref = _slsqp(problem)
    assert res.success, res.message
    assert res.max_violation <= 1e-8
    assert problem.violation(res.x) <= 1e-8
    # SLSQP's own flag is False on HS71 and HS100 at the optimum: compare where it ended
    if problem.violation(ref.x) <= 1e-6:
        assert res.fun <= ref.fun + 1e-8 * max(1.0, abs(ref.fun)), (res.fun, ref.fun)
    # every one of these starts leads to the published (local) optimum
    assert _close(res.fun, problem.f_star, 1e-6), (res.fun, problem.f_star)


def test_basis_holds_the_slacks_of_inactive_rows() -> None:
    """Rows 0 and 2 inactive (slack > 0): their slacks are basic even when far structural
    columns would pivot first; row 1 is active (slack 0) and gets a structural column."""
    from robotol.core.optimize.grg_iteration import choose_basis

    J = np.array([[1.0, 0.5, -1.0, 0.0, 0.0],
                  [0.3, 1.0, 0.0, -1.0, 0.0],
                  [1.0, 1.0, 0.0, 0.0, -1.0]])
    z = np.array([0.0, 0.0, 0.01, 0.0, 2.0])
    lo = np.array([-np.inf, -np.inf, 0.0, 0.0, 0.0])
    hi = np.full(5, np.inf)
    slack = np.array([False, False, True, True, True])
    basis = choose_basis(J, z, lo, hi, None, slack)
    assert set(basis.tolist()) >= {2, 4}
    assert 3 not in basis
    assert basis.size == 3
    # a previous basis with a structural column in an inactive row is not kept
    assert set(choose_basis(J, z, lo, hi, np.array([0, 1, 4]), slack).tolist()) >= {2, 4}
