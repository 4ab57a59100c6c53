"""The orientation part of the exact check: every combination's rotation-error angle by the split.

The tool frame's rotation in combination ``(i, j)`` is ``P_i·S_j``: ``P_i`` a prefix
rotation (the base and the motions before the split), ``S_j`` a suffix rotation (the
motions from the split on and the flange). With the nominal ``P0``, ``S0`` and
``R0 = P0·S0`` the rotation error ``R0ᵀ·P_i·S_j`` has

    trace(R0ᵀ P_i S_j) = trace(U_i W_j),   U_i = P0ᵀ P_i,   W_j = S_j S0ᵀ,

and with ``U_i = I + a_i``, ``W_j = I + b_j`` (both small for small tolerances)

    3 - trace = α_i + β_j - vec(a_i) · vec(b_jᵀ),   α_i = -trace a_i,  β_j = -trace b_j,

so all ``N_prefix × N_suffix`` traces are one (Np × 9) @ (9 × Ns) product per block (α and
β folded in as two more columns), as
the distances are (:mod:`robotol.core.serial.check`). Nothing is linearised. The angle follows
from ``3 - trace = 4 sin²(θ/2)``: ``θ = 2 arcsin(√(3 - trace) / 2)``, which keeps a tiny
rotation's angle accurate where ``arccos((trace - 1) / 2)`` would lose half the digits.
The diagonal of ``a`` (≈ -θ²/2) is recomputed from the off-diagonal entries through the
unit length of each column, so it carries relative, not absolute, rounding.

Units: rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


def rotation_deviation(rotations: Array) -> Array:
    """``R - I`` of rotation matrices, shape (..., 3, 3), with an accurate diagonal.

    ``R_kk - 1`` by subtraction has an absolute error of ~1e-16, as large as the whole
    ``-θ²/2`` of a rotation by 1e-8 rad. With column ``k`` of unit length,
    ``R_kk - 1 = -s / (1 + √(1 - s))``, ``s`` the sum of squares of the column's other two
    entries: used wherever ``R_kk > 0``.
    """
    r = np.asarray(rotations, dtype=float)
    deviation = r - np.eye(3)
    for k in range(3):
        others = [m for m in range(3) if m != k]
        s = np.sum(r[..., others, k] ** 2, axis=-1)
        accurate = -s / (1.0 + np.sqrt(np.clip(1.0 - s, 0.0, None)))
        deviation[..., k, k] = np.where(r[..., k, k] > 0, accurate, deviation[..., k, k])
    return deviation


def rotation_angle(rotations: Array) -> Array:
    """Rotation angle of rotation matrices (..., 3, 3), rad in [0, π]: atan2 of skew part and trace."""
    r = np.asarray(rotations, dtype=float)
    skew = np.stack([r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0],
                     r[..., 1, 0] - r[..., 0, 1]], axis=-1)
    twice_cos = 2.0 + np.trace(rotation_deviation(r), axis1=-2, axis2=-1)  # trace - 1 = 2 cos θ
    return np.arctan2(np.linalg.norm(skew, axis=-1), twice_cos)  # |skew| = 2 sin θ


def angle_of_gap(gap: Array | float) -> Array:
    """The angle θ (rad) of a rotation with ``3 - trace = gap``: ``2 arcsin(√gap / 2)``."""
    return 2.0 * np.arcsin(np.sqrt(np.clip(gap, 0.0, 4.0)) / 2.0)


def gap_of_angle(angle: float) -> float:
    """``3 - trace`` of a rotation by ``angle`` rad: ``4 sin²(θ/2)``."""
    return 4.0 * math.sin(angle / 2.0) ** 2


@dataclass(frozen=True)
class RotationSplit:
    """The prefix and suffix terms of ``3 - trace(R0ᵀ P_i S_j)`` at one pose.

    ``prefix`` holds the rows ``[vec(a_i), α_i, 1]`` and ``suffix`` the columns
    ``[-vec(b_jᵀ), 1, β_j]``, so one product gives the whole block.
    """

    prefix: Array  # (Np, 11)
    suffix: Array  # (11, Ns)

    def gaps(self, rows: slice, cols: slice, out: Array | None = None) -> Array:
        """``3 - trace`` of every combination of the block (>= 0), into ``out`` if given."""
        gap = np.matmul(self.prefix[rows], self.suffix[:, cols], out=out)
        np.maximum(gap, 0.0, out=gap)
        return gap


def rotation_split(prefix: Array, prefix_nominal: Array, suffix: Array,
                   suffix_nominal: Array) -> RotationSplit:
    """The split of the rotation errors from prefix rotations (Np, 3, 3) and suffix rotations (Ns, 3, 3)."""
    u = np.einsum("ba,kbc->kac", prefix_nominal, prefix)  # P0ᵀ P_i
    w = suffix @ suffix_nominal.T  # S_j S0ᵀ
    a = rotation_deviation(u)
    b = rotation_deviation(w)
    n_p, n_s = len(a), len(b)
    rows = np.empty((n_p, 11))
    rows[:, :9] = a.reshape(-1, 9)
    rows[:, 9] = -np.trace(a, axis1=-2, axis2=-1)
    rows[:, 10] = 1.0
    cols = np.empty((11, n_s))
    cols[:9] = -b.transpose(0, 2, 1).reshape(-1, 9).T
    cols[9] = 1.0
    cols[10] = -np.trace(b, axis1=-2, axis2=-1)
    return RotationSplit(prefix=rows, suffix=cols)
