"""Manufacturing cost models of a set of tolerances.

Reciprocal power (parallel-link paper Eq. 20, there with k = 0.34)::

    cost = Σ_i  c_i · size_i^k / t_i

with ``t_i`` the tolerance *width* (upper − lower deviation), ``c_i`` the
user's weight of parameter ``i`` (``AllocationSettings.weights``, default 1)
and ``size_i`` the feature size:

* a length (``d``, ``a``, the ``q`` of a prismatic joint): its nominal
  ``|value|`` in mm, at least :data:`MIN_SIZE` (a toleranced zero offset still
  costs something);
* an angle (``theta``, ``alpha``, ``beta``, the ``q`` of a revolute joint): the
  robot's reference length ``L`` (:func:`reference_length`), and the angle's
  width is taken as the arc ``L · t`` it sweeps at that radius, so the term is
  ``c · L^k / (L · t)``. An angular tolerance then costs what a linear
  tolerance of the same effect at the tool would cost on a part of size L,
  which makes angular and linear terms comparable (robot A: a ±0.000393 rad
  joint costs ≈ 12, a ±0.15 mm link of 335 mm ≈ 24).

Parameters with zero width are exact and are left out of the sum (their term
would be infinite). Units: mm and rad.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from robotol.core.model import AllocationSettings, SerialRobot, Tolerance, is_angular

#: Smallest feature size (mm) a length parameter is costed with.
MIN_SIZE = 1.0


def reference_length(robot: SerialRobot) -> float:
    """Reference length L of a robot, mm: Σ(|a_i| + |d_i|) + |tool| (an upper bound of its reach)."""
    total = sum(j.length for j in robot.joints) + math.hypot(*robot.tool)
    return max(total, MIN_SIZE)


def parameter_size(robot: SerialRobot, param_id: str) -> float:
    """The size the cost model uses for ``param_id``: nominal length or L (mm)."""
    if is_angular(robot, param_id):
        return reference_length(robot)
    return max(abs(robot.nominal(param_id)), MIN_SIZE)


def cost_coefficients(
    robot: SerialRobot, param_ids: Sequence[str], settings: AllocationSettings
) -> NDArray[np.float64]:
    """``b_i`` such that the cost of widths ``t`` is ``Σ b_i / t_i``, shape (len(param_ids),).

    Units: b_i in cost·mm for lengths, cost·rad for angles.
    """
    k = float(settings.cost_exponent)
    length = reference_length(robot)
    out = np.empty(len(param_ids))
    for n, pid in enumerate(param_ids):
        weight = float(settings.weights.get(pid, 1.0))
        if weight < 0 or not math.isfinite(weight):
            raise ValueError(f"cost weight of {pid} must be a finite number >= 0, got {weight}")
        if is_angular(robot, pid):
            out[n] = weight * length**k / length
        else:
            out[n] = weight * parameter_size(robot, pid) ** k
    return out


def cost_of(
    robot: SerialRobot, tolerances: Mapping[str, Tolerance], settings: AllocationSettings
) -> float:
    """Cost of the given tolerances on ``robot`` (zero-width ones are exact and cost nothing)."""
    ids = [pid for pid, tol in tolerances.items() if not tol.is_zero]
    if not ids:
        return 0.0
    coefficients = cost_coefficients(robot, ids, settings)
    widths = np.array([tolerances[pid].width for pid in ids])
    return float(np.sum(coefficients / widths))


#: The default settings (a frozen value, shared).
DEFAULT_SETTINGS = AllocationSettings()


def tolerance_cost(robot: SerialRobot, settings: AllocationSettings = DEFAULT_SETTINGS) -> float:
    """Cost of the robot's own (non-zero) tolerances under the reciprocal-power model."""
    return cost_of(robot, robot.tolerances(), settings)
