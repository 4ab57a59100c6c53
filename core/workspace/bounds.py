"""Linear worst-case bounds of the tool point error, batched over poses.

With ``J`` the 3×P parameter Jacobian at a pose, ``c`` the centres and ``h``
the half-widths of the tolerance intervals, the linearised tool point error
over the tolerance box is ``J (c + diag(h) s)`` for ``s`` in [-1, 1]^P. Its
largest norm is attained at a corner (the norm is convex), so

* ``corner_max`` = max over the 2^P sign vectors of ‖J c + J diag(h) s‖ is the
  linear model's exact worst case, and
* ``worst_case`` = ‖J c‖ + Σ_k ‖J_k‖ h_k ≥ ``corner_max`` (triangle
  inequality) costs O(P) per pose.

Both are first-order estimates of the exact distance (the exact check of
:mod:`robotol.core.serial.check`, serial paper Eqs. 5–6, is the verdict); the
workspace search (:mod:`robotol.core.workspace.search`) ranks poses by them.

Units: mm and rad (prismatic joint values in mm).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import NDArray

from robotol.core.model import SerialRobot

Array = NDArray[np.float64]
BoundKind = Literal["auto", "worst_case", "corner_max"]

#: Squared norms (poses × corners) per block when evaluating ``corner_max``: 512 KiB, so that
#: a block's passes stay in the cache (1 << 22 took 2.3× as long on this machine).
CORNER_BLOCK_ELEMENTS = 1 << 16
#: The one limit of corner enumeration, used everywhere (search, grid gap, certificate): up to
#: this many toleranced parameters (after merging equal columns in the certificate) the corners
#: of the tolerance box are enumerated per pose or box; beyond it a single pose still gets the
#: exact corner maximum by the meet-in-the-middle split of :func:`corner_max_bound`.
MAX_CORNER_PARAMETERS = 16
#: ``bound="auto"`` takes ``corner_max`` up to this many toleranced parameters.
AUTO_CORNER_PARAMETERS = 14


def joint_ranges(robot: SerialRobot) -> tuple[Array, Array]:
    """Lower and upper ends of every joint's ``qrange``, shape (n,) each (rad / mm)."""
    lower = np.array([j.qrange[0] for j in robot.joints], dtype=float)
    upper = np.array([j.qrange[1] for j in robot.joints], dtype=float)
    return lower, upper


def tolerance_vectors(robot: SerialRobot) -> tuple[list[str], Array, Array]:
    """The toleranced parameter ids, and the centres and half-widths of their intervals (mm / rad)."""
    tolerances = robot.tolerances()
    ids = list(tolerances)
    centre = np.array([tolerances[p].center for p in ids], dtype=float)
    half = np.array([tolerances[p].half_width for p in ids], dtype=float)
    return ids, centre, half


def corner_signs(count: int) -> Array:
    """Every sign vector of length ``count``, shape (2^count, count)."""
    codes = np.arange(1 << count)[:, None] >> np.arange(count)
    return ((codes & 1) * 2.0 - 1.0).astype(float)


def worst_case_bound(jac: Array, centre: Array, half: Array) -> Array:
    """‖J c‖ + Σ_k ‖J_k‖ h_k for a batch of Jacobians.

    Parameters
    ----------
    jac : ndarray, shape (..., 3, P)
        Parameter Jacobians (mm per mm, mm per rad).
    centre, half : ndarray, shape (P,)
        Centres and half-widths of the tolerance intervals (mm / rad).

    Returns
    -------
    ndarray, shape (...)
        Upper bound of the linearised error over the tolerance box, mm.
    """
    shift = np.linalg.norm(jac @ centre, axis=-1)
    return shift + np.linalg.norm(jac, axis=-2) @ half


def corner_max_bound(jac: Array, centre: Array, half: Array) -> Array:
    """Maximum over the box's corners of ‖J (c + diag(h) s)‖: the linear model's exact worst case.

    Evaluated meet-in-the-middle: with the parameters split into halves A and
    B, every corner point is ``a_i + b_j`` (``a_i`` = J c + the A-part of one
    sign vector, ``b_j`` the B-part), so the 2^P squared norms of a pose are
    ``|a_i|² + |b_j|² + 2 a_i·b_j``. The two norms ride in the product as two more
    rows, ``[a_i, |a_i|², 1] · [2 b_j, 1, |b_j|²]``: one (2^|A| × 5)·(5 × 2^|B|)
    product per pose makes every squared norm, summed in the same order as written.

    Parameters
    ----------
    jac : ndarray, shape (..., 3, P)
    centre, half : ndarray, shape (P,)

    Returns
    -------
    ndarray, shape (...)
        mm. Blocks bound the memory to about :data:`CORNER_BLOCK_ELEMENTS` elements, for any P
        (the work is 2^P per pose: cheap up to ~26 parameters for one pose).
    """
    batch = jac.shape[:-2]
    generators, shift, n_a, signs_a, signs_b = _halves(jac, centre, half)
    per_pose = len(signs_a) * len(signs_b)
    block = max(1, CORNER_BLOCK_ELEMENTS // per_pose)
    rows_a = max(1, CORNER_BLOCK_ELEMENTS // len(signs_b))  # above ~16 parameters: A in slices too
    out = np.full(len(generators), -np.inf)
    for start in range(0, len(generators), block):
        part = slice(start, start + block)
        b = generators[part, :, n_a:] @ signs_b.T  # (m, 3, CB)
        right = np.empty((len(b), 5, len(signs_b)))
        np.multiply(b, 2.0, out=right[:, :3])
        right[:, 3] = 1.0
        right[:, 4] = np.einsum("bxc,bxc->bc", b, b)
        for first in range(0, len(signs_a), rows_a):
            a = generators[part, :, :n_a] @ signs_a[first:first + rows_a].T  # (m, 3, ca)
            a += shift[part, :, None]
            left = np.empty((len(a), a.shape[2], 5))
            left[:, :, :3] = a.transpose(0, 2, 1)
            left[:, :, 3] = np.einsum("bxc,bxc->bc", a, a)
            left[:, :, 4] = 1.0
            d2 = np.matmul(left, right)  # (m, ca, CB): every squared norm
            out[part] = np.maximum(out[part], d2.reshape(len(d2), -1).max(axis=1))
    out = np.sqrt(np.maximum(out, 0.0))
    return out.reshape(batch)


def corner_split_bound(jac: Array, centre: Array, half: Array) -> Array:
    """``max_i ‖a_i‖ + max_j ‖b_j‖`` ≥ ``corner_max``, for a batch of Jacobians (..., 3, P), mm.

    With the halves A and B of :func:`corner_max_bound`, every corner point is ``a_i + b_j``
    and ‖a_i + b_j‖ ≤ ‖a_i‖ + ‖b_j‖ (triangle inequality), so the sum of the two halves'
    largest norms bounds the corner maximum from above. It costs 2^|A| + 2^|B| norms per
    pose instead of 2^P and lies within a few per cent of ``corner_max`` on the sample
    robots, so a screen can skip the exact corners of poses it proves unimportant.
    """
    batch = jac.shape[:-2]
    generators, shift, n_a, signs_a, signs_b = _halves(jac, centre, half)
    block = max(1, CORNER_BLOCK_ELEMENTS // (len(signs_a) + len(signs_b)))
    out = np.empty(len(generators))
    for start in range(0, len(generators), block):
        part = slice(start, start + block)
        a = generators[part, :, :n_a] @ signs_a.T + shift[part, :, None]
        b = generators[part, :, n_a:] @ signs_b.T
        out[part] = np.linalg.norm(a, axis=1).max(axis=1) + np.linalg.norm(b, axis=1).max(axis=1)
    return out.reshape(batch)


def _halves(jac: Array, centre: Array, half: Array) -> tuple[Array, Array, int, Array, Array]:
    """The meet-in-the-middle's parts of Jacobians (..., 3, P), flattened to (N, 3, P).

    The generators J_k h_k (N, 3, P), the shift J c (N, 3), the size of half A and the sign
    vectors of halves A and B.
    """
    n_param = jac.shape[-1]
    jac = jac.reshape(-1, 3, n_param)
    n_a = n_param // 2
    return jac * half, jac @ centre, n_a, corner_signs(n_a), corner_signs(n_param - n_a)


def resolve_bound(bound: str, n_param: int, corners_affordable: bool = True) -> str:
    """``"worst_case"`` or ``"corner_max"`` for ``bound`` and ``n_param`` toleranced parameters."""
    if bound not in ("auto", "worst_case", "corner_max"):
        raise ValueError(f"bound must be 'auto', 'worst_case' or 'corner_max', got {bound!r}")
    if bound == "auto":
        return "corner_max" if corners_affordable and n_param <= AUTO_CORNER_PARAMETERS else "worst_case"
    if bound == "corner_max" and n_param > MAX_CORNER_PARAMETERS:
        raise ValueError(f"bound 'corner_max' needs at most {MAX_CORNER_PARAMETERS} toleranced "
                         f"parameters, the robot has {n_param}")
    return bound


def linear_error(jac: Array, centre: Array, half: Array, bound: str) -> Array:
    """The bound ``bound`` (resolved) for a batch of Jacobians (..., 3, P), shape (...), mm."""
    if bound == "corner_max":
        return corner_max_bound(jac, centre, half).reshape(jac.shape[:-2])
    return worst_case_bound(jac, centre, half)


__all__ = [
    "AUTO_CORNER_PARAMETERS", "CORNER_BLOCK_ELEMENTS", "MAX_CORNER_PARAMETERS", "Array", "BoundKind",
    "corner_max_bound", "corner_signs", "corner_split_bound", "joint_ranges", "linear_error", "resolve_bound",
    "tolerance_vectors", "worst_case_bound",
]
