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


@dataclass(frozen=True)
class IntervalDual:
    """A value interval and its gradient intervals over each box of a batch.

    Attributes
    ----------
    lo, hi : ndarray, shape S
        Bounds of the value over each box.
    glo, ghi : ndarray, shape S + (3,)
        Bounds of the gradient with respect to the box's three coordinates.
    """

    lo: Array
    hi: Array
    glo: Array
    ghi: Array

    # -- construction -------------------------------------------------------------------------
    @classmethod
    def variable(cls, lo: Array, hi: Array, axis: int) -> IntervalDual:
        """The box coordinate ``axis`` (0, 1 or 2) over ``[lo, hi]``: gradient the unit vector."""
        lo = np.asarray(lo, dtype=float)
        hi = np.asarray(hi, dtype=float)
        g = np.zeros(lo.shape + (3,))
        g[..., axis] = 1.0
        return cls(lo, hi, g, g.copy())

    @classmethod
    def constant(cls, value: Array | float, shape: tuple[int, ...]) -> IntervalDual:
        """An exact constant (no rounding: it is the float the formula is defined with)."""
        v = np.broadcast_to(np.asarray(value, dtype=float), shape).copy()
        g = np.zeros(shape + (3,))
        return cls(v, v.copy(), g, g.copy())

    # -- arithmetic ---------------------------------------------------------------------------
    def __add__(self, other: IntervalDual | float) -> IntervalDual:
        if not isinstance(other, IntervalDual):
            c = np.asarray(other, dtype=float)
            return IntervalDual(_down(self.lo + c), _up(self.hi + c), self.glo, self.ghi)
        return IntervalDual(_down(self.lo + other.lo), _up(self.hi + other.hi),
                            _down(self.glo + other.glo), _up(self.ghi + other.ghi))

    __radd__ = __add__

    def __neg__(self) -> IntervalDual:
        return IntervalDual(-self.hi, -self.lo, -self.ghi, -self.glo)

    def __sub__(self, other: IntervalDual | float) -> IntervalDual:
        return self + (-other)

    def __rsub__(self, other: float) -> IntervalDual:
        return (-self) + other

    def scale(self, c: Array | float) -> IntervalDual:
        """Times an exact constant array ``c`` broadcast against the value's shape."""
        c = np.asarray(c, dtype=float)
        lo, hi = _iscale(c, self.lo, self.hi)
        glo, ghi = _iscale(c[..., None], self.glo, self.ghi)
        return IntervalDual(lo, hi, glo, ghi)

    def __mul__(self, other: IntervalDual | float) -> IntervalDual:
        if not isinstance(other, IntervalDual):
            return self.scale(other)
        lo, hi = _imul(self.lo, self.hi, other.lo, other.hi)
        a_lo, a_hi = _imul(self.lo[..., None], self.hi[..., None], other.glo, other.ghi)
        b_lo, b_hi = _imul(other.lo[..., None], other.hi[..., None], self.glo, self.ghi)
        return IntervalDual(lo, hi, _down(a_lo + b_lo), _up(a_hi + b_hi))

    __rmul__ = __mul__

    def square(self) -> IntervalDual:
        """``u²``: the value range is exact for an interval (no dependency), gradient ``2u u'``."""
        a, b = self.lo * self.lo, self.hi * self.hi
        hi = _up(np.maximum(a, b))
        lo = np.where((self.lo > 0) | (self.hi < 0), np.maximum(_down(np.minimum(a, b)), 0.0), 0.0)
        two_lo, two_hi = 2.0 * self.lo, 2.0 * self.hi            # exact (a power of two)
        glo, ghi = _imul(two_lo[..., None], two_hi[..., None], self.glo, self.ghi)
        return IntervalDual(lo, hi, glo, ghi)

    def reciprocal(self) -> IntervalDual:
        """``1/u``; a box whose interval contains 0 gets ``[−∞, ∞]`` (no finite bound)."""
        bad = (self.lo <= 0) & (self.hi >= 0)
        with np.errstate(divide="ignore", invalid="ignore"):
            lo = np.where(bad, -_INF, _down(1.0 / self.hi))
            hi = np.where(bad, _INF, _up(1.0 / self.lo))
        sq_lo, sq_hi = _imul(lo, hi, lo, hi)
        sq_lo = np.maximum(np.where(bad, 0.0, sq_lo), 0.0)
        sq_hi = np.where(bad, _INF, sq_hi)
        glo, ghi = _imul(-sq_hi[..., None], -sq_lo[..., None], self.glo, self.ghi)
        return IntervalDual(lo, hi, glo, ghi)

    def __truediv__(self, other: IntervalDual | float) -> IntervalDual:
        if not isinstance(other, IntervalDual):
            return self._div_const(float(other))
        return self * other.reciprocal()

    def _div_const(self, c: float) -> IntervalDual:
        """Division by an exact non-zero constant, each division rounded outwards."""
        a, b = self.lo / c, self.hi / c
        ga, gb = self.glo / c, self.ghi / c
        return IntervalDual(_down(np.minimum(a, b)), _up(np.maximum(a, b)),
                            _down(np.minimum(ga, gb)), _up(np.maximum(ga, gb)))

    def sqrt(self) -> IntervalDual:
        """``√u`` over the part of the box where ``u >= 0``; gradient ``u' / (2√u)``.

        A negative lower end is clipped to 0 (the value enclosure then covers the points where
        the root is real); the gradient is then unbounded (``[−∞, ∞]``).
        """
        lo = np.maximum(_down(np.sqrt(np.maximum(self.lo, 0.0))), 0.0)
        hi = _up(np.sqrt(np.maximum(self.hi, 0.0)))
        two = IntervalDual(2.0 * lo, 2.0 * hi, np.zeros_like(self.glo), np.zeros_like(self.ghi))
        inv = two.reciprocal()
        glo, ghi = _imul(inv.lo[..., None], inv.hi[..., None], self.glo, self.ghi)
        return IntervalDual(lo, hi, glo, ghi)

    def cos(self) -> IntervalDual:
        """``cos u`` (exact range of cos over the interval, widened for libm), gradient ``−sin u u'``."""
        clo, chi = _cos_range(self.lo, self.hi)
        slo, shi = _cos_range(self.lo - np.pi / 2, self.hi - np.pi / 2, shift_widen=True)
        glo, ghi = _imul(-shi[..., None], -slo[..., None], self.glo, self.ghi)
        return IntervalDual(clo, chi, glo, ghi)

    def sin(self) -> IntervalDual:
        """``sin u = cos(u − π/2)`` over the interval, gradient ``cos u u'``."""
        slo, shi = _cos_range(self.lo - np.pi / 2, self.hi - np.pi / 2, shift_widen=True)
        clo, chi = _cos_range(self.lo, self.hi)
        glo, ghi = _imul(clo[..., None], chi[..., None], self.glo, self.ghi)
        return IntervalDual(slo, shi, glo, ghi)

    # -- reductions ---------------------------------------------------------------------------
    def sum(self, axis: int) -> IntervalDual:
        """Sum over a value axis (a non-negative axis index of the value's shape)."""
        n = self.lo.shape[axis]
        # each of the n − 1 additions rounds once: widen by n ulps of the largest partial sum
        lo, hi = self.lo.sum(axis=axis), self.hi.sum(axis=axis)
        glo, ghi = self.glo.sum(axis=axis), self.ghi.sum(axis=axis)
        big = np.abs(self.lo).sum(axis=axis) + np.abs(self.hi).sum(axis=axis)
        gbig = np.abs(self.glo).sum(axis=axis) + np.abs(self.ghi).sum(axis=axis)
        e, ge = n * 2.3e-16 * big, n * 2.3e-16 * gbig
        return IntervalDual(_down(lo - e), _up(hi + e), _down(glo - ge), _up(ghi + ge))

    def __getitem__(self, index: object) -> IntervalDual:
        return IntervalDual(self.lo[index], self.hi[index], self.glo[index], self.ghi[index])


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


def mean_value_upper(at_centre: IntervalDual, over_box: IntervalDual, half_widths: Array) -> Array:
    """Upper bound of a function over each box by the mean-value form, capped by the natural one.

    For ``x`` in a box with centre ``c`` and half-widths ``h``, the mean-value theorem gives
    ``F(x) = F(c) + ∇F(ξ) · (x − c)`` with ``ξ`` in the box, hence
    ``F(x) <= F(c) + Σ_j h_j max |∇F_j over the box|``. The excess over the true maximum is
    ``O(h²)`` (the gradient enclosure shrinks with the box), where the natural enclosure's is
    ``O(h)``; the smaller of the two is returned, rounded outwards. Non-finite terms give ∞.

    Parameters
    ----------
    at_centre : IntervalDual
        The function's enclosure at the centre points (degenerate boxes), shape (n,).
    over_box : IntervalDual
        Its enclosure and gradient enclosure over the boxes, shape (n,).
    half_widths : ndarray, shape (n, 3)

    Returns
    -------
    ndarray, shape (n,)
    """
    g = np.maximum(np.abs(over_box.glo), np.abs(over_box.ghi))
    with np.errstate(invalid="ignore"):
        terms = _up(g * half_widths)
        terms = np.where(half_widths == 0, 0.0, terms)
    slack = _up(terms.sum(axis=1) * (1 + 8 * 2.3e-16))
    mv = _up(at_centre.hi + slack)
    mv = np.where(np.isfinite(mv), mv, _INF)
    natural = np.where(np.isfinite(over_box.hi), over_box.hi, _INF)
    return np.minimum(mv, natural)
