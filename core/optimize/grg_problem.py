"""The scaled problem that :func:`optimize.grg.minimize_grg` iterates on (steps 1–2 of its method).

Internal to :mod:`robotol.core.optimize.grg`. The caller's problem in scaled variables
``z = [x / D, slacks]``: every inequality row gets a slack, every row is divided by
the infinity norm of its gradient, the objective by its start magnitude. Also the
phase-1 problem on artificial violation variables, and the finite-difference
Jacobian used when the caller gives no derivatives.

Units are whatever the caller's functions use; the scaled problem is dimensionless.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

_EPS = float(np.finfo(float).eps)

Array = np.ndarray


@dataclass
class ConstraintSpec:
    """One validated constraint of the caller: ``kind`` "eq" or "ineq", ``fun``, ``jac``, ``args``."""

    kind: str
    fun: Callable[..., object]
    jac: Callable[..., object] | None
    args: tuple[object, ...]


def fd_jacobian(
    func: Callable[[Array], Array], x: Array, f0: Array, lo: Array, hi: Array, typ: Array
) -> Array:
    """Finite-difference Jacobian, shape (k, n), of ``func`` (returning shape (k,))."""
    n = x.size
    h = _EPS ** (1.0 / 3.0) * np.maximum(np.abs(x), typ)
    out = np.empty((f0.size, n))
    for j in range(n):
        hj = h[j]

        def at(step: float, j: int = j) -> Array:
            xp = x.copy()
            xp[j] += step
            return func(xp)

        up = x[j] + 2 * hj <= hi[j]
        dn = x[j] - 2 * hj >= lo[j]
        if (up and dn) or (not up and not dn):
            out[:, j] = (at(hj) - at(-hj)) / (2 * hj)
        elif up:
            out[:, j] = (-3 * f0 + 4 * at(hj) - at(2 * hj)) / (2 * hj)
        else:
            out[:, j] = (3 * f0 - 4 * at(-hj) + at(-2 * hj)) / (2 * hj)
    return out


class ScaledProblem:
    """The user problem in scaled variables ``z = [x / D, slacks]``.

    Scaled objective ``F = fscale * f(D u)``; scaled rows ``C_i = rho_i g_i(D u) - s_i``
    (``- s_i`` only for inequality rows).
    """

    def __init__(
        self,
        fun: Callable[[Array], float],
        jac: Callable[[Array], ArrayLike] | None,
        specs: list[ConstraintSpec],
        xs: Array,
        lo: Array,
        hi: Array,
    ) -> None:
        self.fun, self.ujac, self.specs = fun, jac, specs
        self.n = n = xs.size
        self.xs = xs
        self.xlo, self.xhi = lo, hi
        self.nfev = 0
        self.njev = 0
        self.D = np.ones(n)

        f0 = self._f(xs)
        if not np.isfinite(f0):
            raise ValueError(f"fun(x0) is not finite ({f0!r})")
        g_parts = []
        for i, sp in enumerate(specs):
            v = np.atleast_1d(np.asarray(sp.fun(xs, *sp.args), dtype=np.float64))
            if v.ndim != 1 or v.size == 0:
                raise ValueError(f"constraints[{i}]['fun'] must return a scalar or 1-D array, "
                                 f"got shape {v.shape}")
            if not np.all(np.isfinite(v)):
                raise ValueError(f"constraints[{i}]['fun'](x0) is not finite: {v}")
            g_parts.append(v)
        self.sizes = [v.size for v in g_parts]
        self.m = int(sum(self.sizes))
        self.is_ineq = np.concatenate(
            [np.full(k, sp.kind == "ineq") for k, sp in zip(self.sizes, specs, strict=True)]
        ) if specs else np.zeros(0, bool)
        self.slack_rows = np.flatnonzero(self.is_ineq)
        self.p = self.slack_rows.size
        self.N = n + self.p

        self._cache: dict[str, tuple[bytes, float | Array]] = {}
        self.rescale(xs)

    def rescale(self, x: Array) -> None:
        """Set the variable, objective and row scales from the point ``x`` (caller's units)."""
        lo, hi = self.xlo, self.xhi
        width = hi - lo
        with np.errstate(invalid="ignore"):
            scale = np.where(np.isfinite(width) & (width > 0), np.minimum(1.0, width), 1.0)
        D = np.maximum(np.where(np.abs(x) > 0, np.abs(x), scale), 1e-12)
        first = not hasattr(self, "fscale")
        # variables only ever get a larger scale, so that ones shrinking to 0 stay resolved
        self.D = D if first else np.maximum(self.D, np.abs(x))
        self._cache.clear()
        f0 = self._f(x)
        gu = self._grad(x) * self.D
        fmag = max(abs(f0), float(np.max(np.abs(gu))))
        fscale = 1.0 / fmag if np.isfinite(fmag) and fmag > 0 else 1.0
        if first:
            self.fscale_cap = 1e6 * fscale
        self.fscale = min(fscale, self.fscale_cap)
        self.rho = np.ones(self.m)
        if self.m:
            Ju = self._gjac(x) * self.D
            rn = np.max(np.abs(Ju), axis=1)
            ok = np.isfinite(rn) & (rn > 1e-8)
            self.rho = np.where(ok, 1.0 / np.where(ok, rn, 1.0), 1.0)
        self.lo = np.concatenate([lo / self.D, np.zeros(self.p)])
        self.hi = np.concatenate([hi / self.D, np.full(self.p, np.inf)])
        self._cache.clear()

    def wants_rescale(self, z: Array, F: float) -> bool:
        """True when the variables or the objective have drifted far from their scales."""
        grown = float(np.max(np.abs(z[: self.n]))) > 10.0
        shrunk = abs(F) < 1e-2 and self.fscale < 0.1 * self.fscale_cap
        return grown or shrunk

    def z_of(self, x: Array) -> Array:
        """Scaled variables for ``x``, slacks set to the (non-negative) scaled row values."""
        z = np.zeros(self.N)
        z[: self.n] = np.clip(x / self.D, self.lo[: self.n], self.hi[: self.n])
        if self.p:
            z[self.n:] = np.maximum(self.rho[self.slack_rows] * self.raw_cons(z)[self.slack_rows],
                                    0.0)
        return z

    @property
    def is_slack(self) -> Array:
        """Bool per column of ``z``: True for the slacks (column ``-e_i`` of row ``i``)."""
        return np.arange(self.N) >= self.n

    # -- user-unit evaluations
    def x_of(self, z: Array) -> Array:
        """The user's variables ``x = z[:n] * D`` of scaled variables ``z``."""
        return z[: self.n] * self.D

    def _f(self, x: Array) -> float:
        self.nfev += 1
        v = np.asarray(self.fun(x), dtype=np.float64)
        if v.size != 1:
            raise ValueError(f"fun must return a scalar, got shape {v.shape}")
        return float(v.reshape(()))

    def _grad(self, x: Array) -> Array:
        self.njev += 1
        if self.ujac is not None:
            gr = np.asarray(self.ujac(x), dtype=np.float64).reshape(-1)
            if gr.shape != (self.n,):
                raise ValueError(f"jac must return shape ({self.n},), got {gr.shape}")
            return gr
        f0 = np.array([self._f(x)])
        return fd_jacobian(lambda y: np.array([self._f(y)]), x, f0, self.xlo, self.xhi,
                            self.D)[0]

    def _g(self, x: Array) -> Array:
        if not self.specs:
            return np.zeros(0)
        return np.concatenate([
            np.atleast_1d(np.asarray(sp.fun(x, *sp.args), dtype=np.float64)).reshape(-1)
            for sp in self.specs
        ])

    def _gjac(self, x: Array) -> Array:
        blocks = []
        for sp, k in zip(self.specs, self.sizes, strict=True):
            if sp.jac is not None:
                b = np.asarray(sp.jac(x, *sp.args), dtype=np.float64).reshape(k, self.n)
            else:
                def one(y: Array, sp: ConstraintSpec = sp) -> Array:
                    return np.atleast_1d(np.asarray(sp.fun(y, *sp.args), dtype=np.float64))
                b = fd_jacobian(one, x, one(x), self.xlo, self.xhi, self.D)
            blocks.append(b)
        return np.vstack(blocks) if blocks else np.zeros((0, self.n))

    def _cached(self, name: str, z: Array, compute: Callable[[], float | Array]) -> float | Array:
        key = z.tobytes()
        hit = self._cache.get(name)
        if hit is not None and hit[0] == key:
            return hit[1]
        val = compute()
        self._cache[name] = (key, val)
        return val

    # -- scaled interface used by the GRG core
    def value(self, z: Array) -> float:
        """Scaled objective ``fscale * f(x)`` at ``z`` (cached)."""
        return float(self._cached("f", z, lambda: self.fscale * self._f(self.x_of(z))))

    def grad(self, z: Array) -> Array:
        """Gradient of :meth:`value` with respect to ``z``, zero on the slacks (cached)."""
        def compute() -> Array:
            out = np.zeros(self.N)
            out[: self.n] = self.fscale * self._grad(self.x_of(z)) * self.D
            return out
        return np.asarray(self._cached("g", z, compute))

    def raw_cons(self, z: Array) -> Array:
        """The user's constraint values ``g(x)`` at ``z``, unscaled and without slacks (cached)."""
        return np.asarray(self._cached("c", z, lambda: self._g(self.x_of(z))))

    def cons(self, z: Array) -> Array:
        """Scaled constraints ``rho * g(x)``, minus the slack on each inequality row; 0 when feasible."""
        c = self.rho * self.raw_cons(z)
        c[self.slack_rows] -= z[self.n:]
        return c

    def jac(self, z: Array) -> Array:
        """Jacobian of :meth:`cons` with respect to ``z``, shape (m, N) (cached)."""
        def compute() -> Array:
            J = np.zeros((self.m, self.N))
            if self.m:
                J[:, : self.n] = self.rho[:, None] * self._gjac(self.x_of(z)) * self.D
                J[self.slack_rows, self.n + np.arange(self.p)] = -1.0
            return J
        return np.asarray(self._cached("J", z, compute))

    def violation(self, z: Array) -> float:
        """Largest violation of the constraints and bounds at ``z``, in the user's units (0 if feasible)."""
        x = self.x_of(z)
        g = self.raw_cons(z)
        v = [0.0]
        if self.m:
            eq = ~self.is_ineq
            if np.any(eq):
                v.append(float(np.max(np.abs(g[eq]))))
            if np.any(self.is_ineq):
                v.append(float(np.max(-g[self.is_ineq])))
        v.append(float(np.max(self.xlo - x)))
        v.append(float(np.max(x - self.xhi)))
        return max(v)


class Phase1Problem:
    """Phase-1 problem: minimise ``sum(a+ + a-)`` s.t. ``C(z) + a+ - a- = 0``."""

    def __init__(self, P: ScaledProblem) -> None:
        self.P, self.m, self.Nz = P, P.m, P.N
        self.N = self.Nz + 2 * self.m

    @property
    def is_slack(self) -> Array:
        """Bool per column: the problem's slacks and the artificials ``a+``, ``a-``."""
        return np.concatenate([self.P.is_slack, np.ones(2 * self.m, bool)])

    def x_of(self, z: Array) -> Array:
        """The user's variables of the phase-1 point ``z`` (artificials dropped)."""
        return self.P.x_of(z[: self.Nz])

    def value(self, z: Array) -> float:
        """Phase-1 objective: the sum of the artificial variables."""
        return float(np.sum(z[self.Nz:]))

    def grad(self, z: Array) -> Array:
        """Gradient of :meth:`value`: 1 on the artificials, 0 elsewhere."""
        out = np.zeros(self.N)
        out[self.Nz:] = 1.0
        return out

    def cons(self, z: Array) -> Array:
        """Phase-1 constraints ``C(z) + a+ - a-``."""
        m, Nz = self.m, self.Nz
        return self.P.cons(z[:Nz]) + z[Nz: Nz + m] - z[Nz + m:]

    def jac(self, z: Array) -> Array:
        """Jacobian of :meth:`cons`: the problem's Jacobian, then ``I`` and ``-I`` for the artificials."""
        eye = np.eye(self.m)
        return np.hstack([self.P.jac(z[: self.Nz]), eye, -eye])


__all__ = ["ConstraintSpec", "Phase1Problem", "ScaledProblem", "fd_jacobian"]
