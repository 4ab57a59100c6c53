"""A bounded local ascent: polish a candidate maximum inside a box.

The workspace search, the certificate and the delta work region all end the same way: a good
point was found by screening, and a few exact evaluations nearby should push it to the local
maximum. :func:`polish_maximum` does that with :func:`scipy.optimize.minimize` (Powell's
derivative-free method with ``bounds=``, in coordinates scaled to the unit box, so every evaluated
point lies in the box and no start simplex is made by hand) and returns the best point it
evaluated, which is never worse than the start. Nothing here knows about robots.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["PolishedMaximum", "polish_maximum"]

Array = NDArray[np.float64]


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
                   max_evaluations: int = 200, xtol: float = 1e-6, ftol: float = 1e-9) -> PolishedMaximum:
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
        Most calls of ``objective`` after the start (Powell may exceed it by one line search).
    xtol, ftol : float
        Powell's stopping tolerances: on the step as a fraction of each side, and on the value.

    Returns
    -------
    PolishedMaximum
        The best point evaluated; deterministic for a deterministic objective.
    """
    from scipy.optimize import minimize

    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    start = np.clip(np.asarray(x0, dtype=float), lower, upper)
    best: list[Array | float] = [start, float(objective(start))]
    calls = [1]
    free = np.flatnonzero(upper > lower)
    if free.size == 0 or max_evaluations < 1:
        return PolishedMaximum(start, float(best[1]), calls[0])
    low, span = lower[free], upper[free] - lower[free]

    def negative(u: Array) -> float:
        x = start.copy()
        x[free] = np.clip(low + u * span, lower[free], upper[free])
        value = float(objective(x))
        calls[0] += 1
        if value > float(best[1]):
            best[0], best[1] = x, value
        return -value

    minimize(negative, (start[free] - low) / span, method="Powell", bounds=[(0.0, 1.0)] * free.size,
             options={"maxfev": int(max_evaluations), "xtol": xtol, "ftol": ftol})
    x_best = best[0]
    assert isinstance(x_best, np.ndarray)
    return PolishedMaximum(x_best, float(best[1]), calls[0])
