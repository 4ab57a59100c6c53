"""Interval arithmetic with first derivatives, vectorised over boxes (for the region certificate).

An :class:`IntervalDual` holds, for every box of a batch, an interval ``[lo, hi]`` that contains
every value a quantity takes over the box, and intervals containing every value of its gradient
with respect to the box's three coordinates. Propagating them through a formula gives both the
*natural* enclosure of a function over a box and the enclosure of its gradient that the
mean-value form needs (:func:`mean_value_upper`).

Rounding (why every enclosure is rigorous)
-----------------------------------------
IEEE 754 double precision rounds ``+ − × ÷ √`` correctly, i.e. the computed result of an
operation on two floats lies within half an ulp of the exact one. Every such result is moved one
ulp outwards (``numpy.nextafter`` towards ∓∞), so the exact result of the operation on the
current endpoints lies inside the new interval; by induction the exact value of the formula
lies inside the final interval. ``cos`` and ``sin`` (used for the box's azimuth only) come from
the C library, whose documented maximum error on x86-64 is below 2 ulp; their values (|·| ≤ 1,
ulp ≤ 2.3e-16) are widened by 1e-15 absolute, more than 4 ulp.

Nothing here knows about robots. Units are those of the caller.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["IntervalDual", "mean_value_upper"]

Array = NDArray[np.float64]
_INF = np.inf
#: Absolute widening of a libm cos/sin value (> 4 ulp of any number of magnitude <= 1).
_TRIG_WIDEN = 1e-15


def _down(x: Array) -> Array:
    return np.nextafter(x, -_INF)


def _up(x: Array) -> Array:
    return np.nextafter(x, _INF)


def _imul(alo: Array, ahi: Array, blo: Array, bhi: Array) -> tuple[Array, Array]:
    """Interval product, rounded outwards (0 × ∞ counts as 0: the ∞ ends are never attained)."""
    with np.errstate(invalid="ignore"):
        p = np.stack(np.broadcast_arrays(alo * blo, alo * bhi, ahi * blo, ahi * bhi))
    p = np.where(np.isnan(p), 0.0, p)
    return _down(p.min(axis=0)), _up(p.max(axis=0))


def _iscale(c: Array, lo: Array, hi: Array) -> tuple[Array, Array]:
    """Interval times an exact constant array ``c`` (any sign), rounded outwards (0 × ∞ = 0)."""
    with np.errstate(invalid="ignore"):
        a, b = c * lo, c * hi
    a, b = np.where(np.isnan(a), 0.0, a), np.where(np.isnan(b), 0.0, b)
    return _down(np.minimum(a, b)), _up(np.maximum(a, b))


def _isqr(lo: Array, hi: Array) -> tuple[Array, Array]:
    """Exact range of ``u²`` over an interval, rounded outwards."""
    a, b = lo * lo, hi * hi
    out_hi = _up(np.maximum(a, b))
    out_lo = np.where((lo > 0) | (hi < 0), np.maximum(_down(np.minimum(a, b)), 0.0), 0.0)
    return out_lo, out_hi


def _irecip(lo: Array, hi: Array) -> tuple[Array, Array]:
    """``1/u``; ``[−∞, ∞]`` where the interval contains 0."""
    bad = (lo <= 0) & (hi >= 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(bad, -_INF, _down(1.0 / hi)), np.where(bad, _INF, _up(1.0 / lo))


def _isqrt(lo: Array, hi: Array) -> tuple[Array, Array]:
    return np.maximum(_down(np.sqrt(np.maximum(lo, 0.0))), 0.0), _up(np.sqrt(np.maximum(hi, 0.0)))


def _idivc(lo: Array, hi: Array, c: float) -> tuple[Array, Array]:
    a, b = lo / c, hi / c
    return _down(np.minimum(a, b)), _up(np.maximum(a, b))


@dataclass(frozen=True)
class IntervalDual:
    """A value interval, its gradient intervals and the value at the box centre, per box.

    Every node of a formula carries three enclosures over each box ``c ± h``: of its value
    (``lo, hi``), of its gradient (``glo, ghi``) and of its value at the centre point ``c``
    (``clo, chi``). After each operation the value enclosure is intersected with the
    mean-value form ``[clo − Σ_j h_j |g_j|, chi + Σ_j h_j |g_j|]`` (the mean-value theorem
    on the box, with ``|g_j|`` the largest magnitude of the gradient enclosure), which keeps
    the dependency on the box variables from piling up along the formula: the enclosure of a
    node overestimates its range by ``O(h²)`` instead of ``O(h)``.

    Attributes
    ----------
    lo, hi : ndarray, shape S
        Bounds of the value over each box.
    glo, ghi : ndarray, shape S + (3,)
        Bounds of the gradient with respect to the box's three coordinates.
    clo, chi : ndarray, shape S
        Bounds of the value at the box's centre.
    h : ndarray, broadcastable to S + (3,)
        The box's half-widths.
    """

    lo: Array
    hi: Array
    glo: Array
    ghi: Array
    clo: Array
    chi: Array
    h: Array

    # -- construction -------------------------------------------------------------------------
    @classmethod
    def variable(cls, lo: Array, hi: Array, axis: int) -> IntervalDual:
        """The box coordinate ``axis`` (0, 1 or 2) over ``[lo, hi]`` of boxes of half-widths ``h``.

        ``lo`` and ``hi`` are the ``axis`` column of the boxes; the half-widths of all three
        axes are set by :meth:`with_half_widths` (zero until then).
        """
        lo = np.asarray(lo, dtype=float)
        hi = np.asarray(hi, dtype=float)
        g = np.zeros(lo.shape + (3,))
        g[..., axis] = 1.0
        centre = 0.5 * (lo + hi)                      # a float; the centre is defined as it
        return cls(lo, hi, g, g.copy(), centre, centre.copy(), np.zeros(lo.shape + (3,)))

    def with_half_widths(self, h: Array) -> IntervalDual:
        """The same node on boxes of half-widths ``h`` (shape S + (3,))."""
        return IntervalDual(self.lo, self.hi, self.glo, self.ghi, self.clo, self.chi,
                            np.asarray(h, dtype=float))

    def _make(self, lo: Array, hi: Array, glo: Array, ghi: Array, clo: Array, chi: Array,
              h: Array | None = None) -> IntervalDual:
        """A result node, its value enclosure tightened by the mean-value form."""
        h = self.h if h is None else h
        g = np.maximum(np.abs(glo), np.abs(ghi))
        with np.errstate(invalid="ignore"):
            terms = np.where(h == 0, 0.0, _up(g * h))
        rad = _up(terms.sum(axis=-1) * (1 + 8 * 2.3e-16))
        rad = np.where(np.isnan(rad), _INF, rad)
        lo = np.maximum(lo, _down(clo - rad))
        hi = np.minimum(hi, _up(chi + rad))
        return IntervalDual(lo, hi, glo, ghi, clo, chi, h)

    # -- arithmetic ---------------------------------------------------------------------------
    def __add__(self, other: IntervalDual | float | Array) -> IntervalDual:
        if not isinstance(other, IntervalDual):
            c = np.asarray(other, dtype=float)
            return self._make(_down(self.lo + c), _up(self.hi + c), self.glo, self.ghi,
                              _down(self.clo + c), _up(self.chi + c))
        return self._make(_down(self.lo + other.lo), _up(self.hi + other.hi),
                          _down(self.glo + other.glo), _up(self.ghi + other.ghi),
                          _down(self.clo + other.clo), _up(self.chi + other.chi), _wider(self, other))

    __radd__ = __add__

    def __neg__(self) -> IntervalDual:
        return IntervalDual(-self.hi, -self.lo, -self.ghi, -self.glo, -self.chi, -self.clo, self.h)

    def __sub__(self, other: IntervalDual | float | Array) -> IntervalDual:
        return self + (-other)

    def __rsub__(self, other: float) -> IntervalDual:
        return (-self) + other

    def scale(self, c: Array | float) -> IntervalDual:
        """Times an exact constant array ``c`` broadcast against the value's shape."""
        c = np.asarray(c, dtype=float)
        lo, hi = _iscale(c, self.lo, self.hi)
        glo, ghi = _iscale(c[..., None], self.glo, self.ghi)
        clo, chi = _iscale(c, self.clo, self.chi)
        h = np.broadcast_to(self.h, lo.shape + (3,)) if lo.shape + (3,) != self.h.shape else self.h
        return self._make(lo, hi, glo, ghi, clo, chi, h)

    def __mul__(self, other: IntervalDual | float) -> IntervalDual:
        if not isinstance(other, IntervalDual):
            return self.scale(other)
        lo, hi = _imul(self.lo, self.hi, other.lo, other.hi)
        a_lo, a_hi = _imul(self.lo[..., None], self.hi[..., None], other.glo, other.ghi)
        b_lo, b_hi = _imul(other.lo[..., None], other.hi[..., None], self.glo, self.ghi)
        clo, chi = _imul(self.clo, self.chi, other.clo, other.chi)
        return self._make(lo, hi, _down(a_lo + b_lo), _up(a_hi + b_hi), clo, chi, _wider(self, other))

    __rmul__ = __mul__

    def square(self) -> IntervalDual:
        """``u²``: the value range is exact for an interval (no dependency), gradient ``2u u'``."""
        lo, hi = _isqr(self.lo, self.hi)
        clo, chi = _isqr(self.clo, self.chi)
        two_lo, two_hi = 2.0 * self.lo, 2.0 * self.hi            # exact (a power of two)
        glo, ghi = _imul(two_lo[..., None], two_hi[..., None], self.glo, self.ghi)
        return self._make(lo, hi, glo, ghi, clo, chi)

    def reciprocal(self) -> IntervalDual:
        """``1/u``; a box whose interval contains 0 gets ``[−∞, ∞]`` (no finite bound)."""
        lo, hi = _irecip(self.lo, self.hi)
        clo, chi = _irecip(self.clo, self.chi)
        bad = ~np.isfinite(lo) | ~np.isfinite(hi)
        sq_lo, sq_hi = _imul(lo, hi, lo, hi)
        sq_lo = np.maximum(np.where(bad, 0.0, sq_lo), 0.0)
        sq_hi = np.where(bad, _INF, sq_hi)
        glo, ghi = _imul(-sq_hi[..., None], -sq_lo[..., None], self.glo, self.ghi)
        return self._make(lo, hi, glo, ghi, clo, chi)

    def __truediv__(self, other: IntervalDual | float) -> IntervalDual:
        if not isinstance(other, IntervalDual):
            return self._div_const(float(other))
        return self * other.reciprocal()

    def _div_const(self, c: float) -> IntervalDual:
        """Division by an exact non-zero constant, each division rounded outwards."""
        lo, hi = _idivc(self.lo, self.hi, c)
        glo, ghi = _idivc(self.glo, self.ghi, c)
        clo, chi = _idivc(self.clo, self.chi, c)
        return self._make(lo, hi, glo, ghi, clo, chi)

    def sqrt(self) -> IntervalDual:
        """``√u`` over the part of the box where ``u >= 0``; gradient ``u' / (2√u)``.

        A negative lower end is clipped to 0 (the value enclosure then covers the points where
        the root is real); the gradient is then unbounded (``[−∞, ∞]``).
        """
        lo, hi = _isqrt(self.lo, self.hi)
        clo, chi = _isqrt(self.clo, self.chi)
        inv_lo, inv_hi = _irecip(2.0 * lo, 2.0 * hi)
        glo, ghi = _imul(inv_lo[..., None], inv_hi[..., None], self.glo, self.ghi)
        return self._make(lo, hi, glo, ghi, clo, chi)

    def cos(self) -> IntervalDual:
        """``cos u`` (exact range of cos over the interval, widened for libm), gradient ``−sin u u'``."""
        clo, chi = _cos_range(self.lo, self.hi)
        slo, shi = _cos_range(self.lo - np.pi / 2, self.hi - np.pi / 2, shift_widen=True)
        glo, ghi = _imul(-shi[..., None], -slo[..., None], self.glo, self.ghi)
        cclo, cchi = _cos_range(self.clo, self.chi)
        return self._make(clo, chi, glo, ghi, cclo, cchi)

    def sin(self) -> IntervalDual:
        """``sin u = cos(u − π/2)`` over the interval, gradient ``cos u u'``."""
        slo, shi = _cos_range(self.lo - np.pi / 2, self.hi - np.pi / 2, shift_widen=True)
        clo, chi = _cos_range(self.lo, self.hi)
        glo, ghi = _imul(clo[..., None], chi[..., None], self.glo, self.ghi)
        cslo, cshi = _cos_range(self.clo - np.pi / 2, self.chi - np.pi / 2, shift_widen=True)
        return self._make(slo, shi, glo, ghi, cslo, cshi)

    # -- reductions ---------------------------------------------------------------------------
    def sum(self, axis: int) -> IntervalDual:
        """Sum over a value axis (a non-negative axis index of the value's shape)."""
        n = self.lo.shape[axis]

        def total(lo: Array, hi: Array) -> tuple[Array, Array]:
            # recursive or pairwise summation errs by at most n ulps of Σ|x|: widen by that
            big = np.abs(lo).sum(axis=axis) + np.abs(hi).sum(axis=axis)
            e = n * 2.3e-16 * big
            return _down(lo.sum(axis=axis) - e), _up(hi.sum(axis=axis) + e)

        lo, hi = total(self.lo, self.hi)
        glo, ghi = total(self.glo, self.ghi)
        clo, chi = total(self.clo, self.chi)
        h = np.asarray(np.broadcast_to(self.h, self.lo.shape + (3,)).take(0, axis=axis), dtype=float)
        return self._make(lo, hi, glo, ghi, clo, chi, h)

    def __getitem__(self, index: tuple[slice | None, ...]) -> IntervalDual:
        return IntervalDual(self.lo[index], self.hi[index], self.glo[index], self.ghi[index],
                            self.clo[index], self.chi[index], self.h[index])


def _wider(a: IntervalDual, b: IntervalDual) -> Array:
    """The half-widths of a node made of two (the same boxes; the one with more dimensions)."""
    return a.h if a.h.ndim >= b.h.ndim else b.h


def _cos_range(lo: Array, hi: Array, shift_widen: bool = False) -> tuple[Array, Array]:
    """Enclosure of ``cos`` over ``[lo, hi]``: endpoint values, or ±1 where an extremum lies inside.

    ``shift_widen`` accounts for the rounding of ``u − π/2`` (one ulp of ``|u| + π/2``, which
    moves cos by at most that much since |cos'| <= 1).
    """
    width = hi - lo
    k_max = np.ceil(lo / (2 * np.pi))                    # first multiple of 2π at or above lo
    has_max = (k_max * 2 * np.pi <= hi) | (width >= 2 * np.pi)
    k_min = np.ceil((lo - np.pi) / (2 * np.pi))
    has_min = (k_min * 2 * np.pi + np.pi <= hi) | (width >= 2 * np.pi)
    a, b = np.cos(lo), np.cos(hi)
    extra = _TRIG_WIDEN + (4.5e-16 * (np.abs(lo) + np.abs(hi) + 2.0) if shift_widen else 0.0)
    out_lo = np.where(has_min, -1.0, np.minimum(a, b) - extra)
    out_hi = np.where(has_max, 1.0, np.maximum(a, b) + extra)
    return np.maximum(out_lo, -1.0), np.minimum(out_hi, 1.0)


def mean_value_upper(over_box: IntervalDual) -> Array:
    """Upper bound of a function over each box: the mean-value form, capped by the natural one.

    For ``x`` in a box with centre ``c`` and half-widths ``h``, the mean-value theorem gives
    ``F(x) = F(c) + ∇F(ξ) · (x − c)`` with ``ξ`` in the box, hence
    ``F(x) <= F(c) + Σ_j h_j max |∇F_j over the box|``. The excess over the true maximum is
    ``O(h²)`` (the gradient enclosure shrinks with the box), where the natural enclosure's is
    ``O(h)``; the node's value enclosure already is the smaller of the two
    (:meth:`IntervalDual._make`), so its upper end is returned (∞ if not finite).

    Parameters
    ----------
    over_box : IntervalDual
        The function's enclosures over the boxes, shape (n,).

    Returns
    -------
    ndarray, shape (n,)
    """
    return np.where(np.isfinite(over_box.hi), over_box.hi, _INF)
