"""A bounded local ascent: polish a candidate maximum inside a box.

The workspace search, the certificate and the delta work region all end the same way: a good
point was found by screening, and a few exact evaluations nearby should push it to the local
maximum. :func:`polish_maximum` does that with :func:`scipy.optimize.minimize` (the Nelder–Mead
simplex method with ``bounds=``, so every evaluated point lies in the box) and returns the best
point it evaluated, which is never worse than the start. Nothing here knows about robots.

The initial simplex is scipy's own: scipy moves each coordinate of the start by 5 % of its value.
The ascent runs in coordinates where the start is the point (1, …, 1) and one unit is
``20 × step`` of each side of the box, so that 5 % is a move of ``step`` of each side (scipy
reflects a vertex beyond the upper side back inside). A simplex stays near its start; scipy's
bounded Powell, used here before, searches each line over its whole segment inside the box and
stopped after one sweep: from robot A's three best screened poses with the serial paper's
Table 11 tolerances it reached 1.0968, 1.0962 and 1.0978 mm in about 85 evaluations each, having
moved two of the six joints, where the known worst is 1.0985 mm (tests/core/test_certify.py).
A simplex clipped onto a face of the box can flatten there; while the best point lies on the
boundary and the last run improved it, the ascent starts again from it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["DEFAULT_STEP", "PolishedMaximum", "polish_maximum"]

Array = NDArray[np.float64]

#: The initial simplex's edge, as a fraction of each side of the box.
DEFAULT_STEP = 0.05
#: scipy's move of each coordinate for its default initial simplex (a fraction of the coordinate).
_SCIPY_SIMPLEX_MOVE = 0.05


@dataclass(frozen=True)
class PolishedMaximum:
    """The best point :func:`polish_maximum` evaluated.

    Attributes
    ----------
    x : ndarray
        The point, inside ``[lower, upper]``.
    value : float
        ``objective(x)``: at least the start's value.
    evaluations : int
        Calls of the objective, the start included.
    """

    x: Array
    value: float
    evaluations: int


def polish_maximum(objective: Callable[[Array], float], x0: Array, lower: Array, upper: Array, *,
                   max_evaluations: int = 200, step: float = DEFAULT_STEP, xtol: float = 1e-6,
                   ftol: float = 1e-9) -> PolishedMaximum:
    """Maximise ``objective`` locally from ``x0`` inside the box ``[lower, upper]``.

    Parameters
    ----------
    objective : callable
        ``objective(x) -> float``, evaluated only at points inside the box.
    x0 : ndarray
        The start (clipped into the box).
    lower, upper : ndarray
        The box, same length as ``x0``; a zero-width side is held fixed.
    max_evaluations : int
        Most calls of ``objective`` after the start (one simplex step may run past it by at most
        the number of free sides).
    step : float
        The initial simplex's edge along each side, as a fraction of that side (0 < step ≤ 0.5).
    xtol : float
        Stop when every vertex lies within this fraction of each side of the best one ...
    ftol : float
        ... and every vertex's value within this of the best value (the objective's unit).

    Returns
    -------
    PolishedMaximum
        The best point evaluated; deterministic for a deterministic objective (no clock, no
        random numbers).
    """
    from scipy.optimize import minimize

    if not 0.0 < step <= 0.5:
        raise ValueError(f"step must lie in (0, 0.5], got {step}")
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    start = np.clip(np.asarray(x0, dtype=float), lower, upper)
    start_value = float(objective(start))
    best: list[Array | float] = [start, start_value]
    calls = [1]
    free = np.flatnonzero(upper > lower)
    if free.size == 0 or max_evaluations < 1:
        return PolishedMaximum(start, start_value, calls[0])
    low, high = lower[free], upper[free]
    # One unit of the ascent's coordinates: 20 × step of each side, so scipy's 5 % is `step`.
    unit = (high - low) * (step / _SCIPY_SIMPLEX_MOVE)

    def ascend(centre: Array, centre_value: float, budget: int) -> None:
        """One Nelder–Mead run in coordinates v = 1 + (x − centre) / unit (the centre is v = 1)."""
        ones = np.ones(free.size)

        def negative(v: Array) -> float:
            if np.array_equal(v, ones):          # scipy's first vertex: the centre, already known
                return -centre_value
            x = centre.copy()
            x[free] = np.clip(centre[free] + (v - 1.0) * unit, low, high)
            value = float(objective(x))
            calls[0] += 1
            if value > float(best[1]):
                best[0], best[1] = x, value
            return -value

        bounds = list(zip(1.0 + (low - centre[free]) / unit, 1.0 + (high - centre[free]) / unit,
                          strict=True))
        minimize(negative, ones, method="Nelder-Mead", bounds=bounds,
                 options={"maxfev": budget + 1, "xatol": xtol * _SCIPY_SIMPLEX_MOVE / step,
                          "fatol": ftol})

    # A simplex clipped onto a face can flatten there and stall short of the face's maximum: while
    # the best point lies on the box's boundary, the last run improved it and the budget lasts,
    # start again from it.
    while (budget := int(max_evaluations) + 1 - calls[0]) >= 1:
        centre, before = np.asarray(best[0]), float(best[1])
        ascend(centre.copy(), before, budget)
        x_free = np.asarray(best[0])[free]
        if not np.any((x_free <= low) | (x_free >= high)) or float(best[1]) <= before + ftol:
            break
    x_best = best[0]
    assert isinstance(x_best, np.ndarray)
    return PolishedMaximum(x_best, float(best[1]), calls[0])
