"""A proof over the delta robot's work region: CERTIFIED, FAILS or NOT PROVEN (issue 24 item 7).

The quantity is ``f(X) = |σ_XE(X)|`` of the design model (Eq. 21 of the delta paper; Eq. 19 for
``"centroid"``, the linearised loop closure for ``"closed_loop"``) at the robot's tolerance
widths, over the work region: the cylinder ``r <= R``, ``z_low <= z <= z_high`` (cylindrical
coordinates ``(r, φ, z)`` about the robot's axis) intersected with the θ-limited workspace.

Closed form of ``f²`` used here (the same algebra as
:func:`robotol.core.delta.deviation.deviation_jacobians`, written as a formula of ``X``):

- Eq. 13/14 per arm ``a``: ``A = (L1 − L4) − r cos(φ − ψ_a)``, ``B = z``,
  ``C = (L3² − L2² − (r² + z² − 2 (L1 − L4) r cos(φ − ψ_a) + (L1 − L4)²)) / (2 L2)``,
  ``ρ = √(A² + B²)``, ``κ = C/ρ``, ``w = √(1 − κ²)``; the knee-out root below the base
  (``z <= 0``) is ``θ = atan2(B, A) + acos κ``, so ``cos θ = (A κ − B w)/ρ`` and
  ``sin θ = (B κ + A w)/ρ`` (no transcendental function is needed);
- the unit rod vector ``n_a = (X + (L4 − L1 − L2 cos θ) u_a + L2 sin θ e_z) / L3`` (Eqs. 9–12);
- each of the 24 sensitivities of an arm is affine in ``(cos θ, sin θ)``:
  ``v_k(θ) = P_k + cos θ Q_k + sin θ S_k`` (world vectors of the arm, the motor rotation
  ``R_y(θ)`` of Eq. 16 being linear in them);
- closed loop: ``r_ak = n_a · (dJ_ak − dP_ak) + dℓ_ak`` and, with ``g_a = (n_b × n_c)/det N``
  the columns of ``N⁻¹``, ``f² = Σ_a |n_b × n_c|² / det(N)² · Σ_k σ_k² r_ak²``;
- centroid (Eq. 19): ``f² = (1/9) Σ_a Σ_k σ_k² |dJ_ak − dP_ak + L3 Ω_ak × n_a|²`` plus the
  rod-frame terms of the socket parameters, whose norms are exactly 1.

The proof is a branch and bound over cells ``[r] × [φ] × [z]`` of the cylinder. On each cell
the formula is evaluated in interval arithmetic with first derivatives
(:mod:`robotol.core.delta.region_intervals`, outward rounding); the cell's bound on ``f²`` is the
mean-value form ``F(c) + Σ_j h_j max|∂F/∂v_j|`` (or the natural enclosure if smaller), whose
excess over the true maximum shrinks as ``O(h²)``. The highest-bound cells are split first
(in halves across their longest side, lengths in mm with the azimuth's arc at the outer
radius), deterministically (ties by creation order). Cells the interval test shows to lie
outside the workspace or outside ``theta_limits`` are dropped.

Beside the bounds, every examined cell contributes poses to a search: its centre, and for a
cell on the region's boundary the centre's projections on each boundary face it touches (the
side ``r = R``, the bottom and top discs) and edge (the bottom and top rims). The best poses
found are polished by :func:`robotol.core.optimize.polish.polish_maximum` inside their face
or edge. A pose with ``f > f_max`` (within the survey check's relative slack, 1e-9) is a
failure; when every cell's bound is within ``f_max`` the region is CERTIFIED; when the budget
of cells is spent first the verdict is NOT PROVEN with the bound and its gap above ``f_max``.
The verdict depends on the inputs and the budget only, never on the clock.

Floating point: the bound holds for the formula in exact arithmetic on the float geometry.
The float constants ``u_a`` (|u_a| = 1 within 1e-16) and the float evaluation of the survey
check differ from it by less than 1e-12 relative (tested), far inside the slack of 1e-9.

Units: millimetres and radians.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from robotol.core.delta.deviation import ARM_PARAMETERS, PARAMETER_ITEM
from robotol.core.delta.kinematics import ARM_AZIMUTHS, arm_frames, in_workspace
from robotol.core.delta.model import DeltaRobot, DeltaWorkRegion
from robotol.core.delta.region_intervals import IntervalDual, mean_value_upper
from robotol.core.progress import ProgressCallback, report

if TYPE_CHECKING:
    from robotol.core.optimize.polish import PolishedMaximum

__all__ = ["DEFAULT_REGION_BUDGET", "RegionCertificate", "certify_region", "region_cylinder",
           "region_f"]

Array = NDArray[np.float64]

#: Cells examined by default.
DEFAULT_REGION_BUDGET = 10_000
#: Relative slack of ``f <= f_max`` (the survey check's :data:`~robotol.core.delta.design.PASS_SLACK`).
_SLACK = 1e-9
#: Cells split per batch (vectorised together; the order of splits does not depend on it
#: beyond the batch boundaries, which are a fixed function of the inputs).
_BATCH = 256
_NP = len(ARM_PARAMETERS)


# --------------------------------------------------------------------------------------------
# the formula's constants
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Tables:
    """Constant vectors of the 24 sensitivities per arm, world frame, affine in (cos θ, sin θ)."""

    p: Array        # (3 arms, 24, 3): dJ − dP at cos θ = sin θ = 0
    q: Array        # (3, 24, 3): coefficient of cos θ
    s: Array        # (3, 24, 3): coefficient of sin θ
    dl: Array       # (24,): dℓ
    op: Array       # (3, 24, 3): link rotation Ω, constant part
    oq: Array
    os: Array
    unit: Array     # (24,) 1 where the centroid column is a rod-frame unit vector (socket, L3)


def _ry_cs(c: float, s: float, v: Array) -> Array:
    """``R_y(θ) v`` of Eq. 16 written with ``c = cos θ``, ``s = sin θ`` (affine in both)."""
    return np.array([c * v[0] + s * v[2], v[1], -s * v[0] + c * v[2]])


def _local_columns(robot: DeltaRobot, c: float, s: float) -> tuple[Array, Array, Array, Array]:
    """``dJ_M``, ``Ω``, ``dP`` (local, (24, 3)) and ``dℓ`` (24,) as in ``deviation_jacobians``."""
    g = robot.geometry
    ex, ey, ez = np.eye(3)
    c_a = np.array([0.0, robot.axial_a, 0.0])
    c_b = np.array([0.0, robot.axial_b, 0.0])
    p0 = np.array([g.L2, 0.0, 0.0])
    idx = {n: k for k, n in enumerate(ARM_PARAMETERS)}
    dj = np.zeros((_NP, 3))
    om = np.zeros((_NP, 3))
    dp = np.zeros((_NP, 3))
    dl = np.zeros(_NP)
    m0 = _ry_cs(c, s, p0)
    dj[idx["a_u"]] = _ry_cs(c, s, ex)
    dj[idx["a_w"]] = _ry_cs(c, s, ez)
    dj[idx["a_alpha"]] = _ry_cs(c, s, np.cross(ex, p0 - c_a))
    dj[idx["a_gamma"]] = _ry_cs(c, s, np.cross(ez, p0 - c_a))
    om[idx["a_alpha"]] = _ry_cs(c, s, ex)
    om[idx["a_gamma"]] = _ry_cs(c, s, ez)
    dj[idx["b_u"]] = ex
    dj[idx["b_w"]] = ez
    dj[idx["b_alpha"]] = np.cross(ex, m0) - np.cross(ex, c_b)
    dj[idx["b_gamma"]] = np.cross(ez, m0) - np.cross(ez, c_b)
    om[idx["b_alpha"]] = ex
    om[idx["b_gamma"]] = ez
    dj[idx["c1_w"]] = ey
    dj[idx["c2_w"]] = -ey
    dj[idx["L2"]] = _ry_cs(c, s, ex)
    for k, e in zip("uvw", np.eye(3), strict=True):
        dj[idx["dM_" + k]] = _ry_cs(c, s, e)
        dp[idx["dE_" + k]] = e
    dl[idx["L3"]] = 1.0
    dl[idx["eE_w"]] = 1.0
    dl[idx["eM_w"]] = -1.0
    return dj, om, dp, dl


def _tables(robot: DeltaRobot) -> _Tables:
    u, v = arm_frames()
    ez = np.array([0.0, 0.0, 1.0])
    cols: dict[tuple[float, float], tuple[Array, Array]] = {}
    dl = np.zeros(_NP)
    for cs in ((0.0, 0.0), (1.0, 0.0), (0.0, 1.0)):
        dj, om, dp, dl = _local_columns(robot, *cs)
        world = np.empty((3, _NP, 3))
        omega = np.empty((3, _NP, 3))
        for a in range(3):
            frame = np.stack([u[a], v[a], ez])             # local -> world: l @ frame
            world[a] = (dj - dp) @ frame
            omega[a] = om @ frame
        cols[cs] = (world, omega)
    base, obase = cols[(0.0, 0.0)]
    unit = np.zeros(_NP)
    for name in ("eE_u", "eE_v", "eE_w", "eM_u", "eM_v", "eM_w", "L3"):
        unit[ARM_PARAMETERS.index(name)] = 1.0
    return _Tables(p=base, q=cols[(1.0, 0.0)][0] - base, s=cols[(0.0, 1.0)][0] - base, dl=dl,
                   op=obase, oq=cols[(1.0, 0.0)][1] - obase, os=cols[(0.0, 1.0)][1] - obase,
                   unit=unit)


# --------------------------------------------------------------------------------------------
# f² in interval arithmetic (and in floats at points)
# --------------------------------------------------------------------------------------------
def _f2_interval(robot: DeltaRobot, tables: _Tables, sig2: Array, lower: Array, upper: Array,
                 model: str) -> tuple[IntervalDual, NDArray[np.bool_]]:
    """Enclosure of ``f²`` and its gradient over cells ``[lower, upper]`` in (r, φ, z).

    Returns the enclosure and, per cell, a flag "certainly outside the workspace or θ limits".
    """
    g = robot.geometry
    n = lower.shape[0]
    centre = 0.5 * (lower + upper)            # the centres IntervalDual.variable takes
    # half-widths rounded up so that |x − centre| <= h for every x of the cell
    h = np.maximum(np.nextafter(upper - centre, np.inf), np.nextafter(centre - lower, np.inf))
    r = IntervalDual.variable(lower[:, 0], upper[:, 0], 0).with_half_widths(h)
    phi = IntervalDual.variable(lower[:, 1], upper[:, 1], 1).with_half_widths(h)
    z = IntervalDual.variable(lower[:, 2], upper[:, 2], 2).with_half_widths(h)
    x = r * phi.cos()
    y = r * phi.sin()
    d = g.L1 - g.L4
    r2z2 = r.square() + z.square()
    outside = np.zeros(n, dtype=bool)
    normals: list[tuple[IntervalDual, IntervalDual, IntervalDual]] = []
    cos_sin: list[tuple[IntervalDual, IntervalDual]] = []
    ua, _ = arm_frames()
    for a, psi in enumerate(ARM_AZIMUTHS):
        proj = r * (phi - psi).cos()                                   # X · u_a
        big_a = d - proj
        big_c = (g.L3**2 - g.L2**2 - (r2z2 - proj.scale(2.0 * d) + d * d)) / (2.0 * g.L2)
        rho = (big_a.square() + z.square()).sqrt()
        kappa = big_c / rho
        w = (1.0 - kappa.square()).sqrt()
        cos_t = (big_a * kappa - z * w) / rho
        sin_t = (z * kappa + big_a * w) / rho
        outside |= (kappa.lo > 1.0) | (kappa.hi < -1.0)             # no arm reaches the cell
        k = cos_t.scale(-g.L2) + (g.L4 - g.L1)
        nx = (x + k.scale(ua[a, 0])) / g.L3
        ny = (y + k.scale(ua[a, 1])) / g.L3
        nz = (z + sin_t.scale(g.L2)) / g.L3
        normals.append((nx, ny, nz))
        cos_sin.append((cos_t, sin_t))
    if model == "closed_loop":
        # rods n_a = (X − Q_a)/L3 with Q_a = M_a − L4 u_a; the near-parallel rods make
        # n_b × n_c and det N differences of large products, so both are written with the
        # well-sized chords Q_b − Q_c (identities: (X − Q_b) × (X − Q_c) = (X − Q_b) × (Q_b − Q_c)
        # and det [X − Q_a; X − Q_b; X − Q_c] = (Q_b − Q_a) · ((X − Q_b) × (Q_b − Q_c)))
        total: IntervalDual | None = None
        quads = []
        for a in range(3):
            cos_t, sin_t = cos_sin[a]
            rad = cos_t.scale(g.L2) + (g.L1 - g.L4)
            quads.append((rad.scale(ua[a, 0]), rad.scale(ua[a, 1]), sin_t.scale(-g.L2)))
        chords = [tuple(quads[(a + 1) % 3][j] - quads[(a + 2) % 3][j] for j in range(3)) for a in range(3)]
        rods = [tuple(c.scale(g.L3) for c in normals[a]) for a in range(3)]
        crosses = [_cross(rods[(a + 1) % 3], chords[a]) for a in range(3)]
        det = _dot(tuple(quads[1][j] - quads[0][j] for j in range(3)), crosses[0])
        inv_det2 = det.square().reciprocal()
        nvec = normals
        for a in range(3):
            cos_t, sin_t = cos_sin[a]
            nx, ny, nz = (c[:, None] for c in nvec[a])                # (n, 1) against (24,)
            ra = (nx.scale(tables.p[a, :, 0]) + ny.scale(tables.p[a, :, 1])
                  + nz.scale(tables.p[a, :, 2]) + tables.dl)
            cq = nx.scale(tables.q[a, :, 0]) + ny.scale(tables.q[a, :, 1]) + nz.scale(tables.q[a, :, 2])
            cs = nx.scale(tables.s[a, :, 0]) + ny.scale(tables.s[a, :, 1]) + nz.scale(tables.s[a, :, 2])
            ra = ra + cq * cos_t[:, None] + cs * sin_t[:, None]
            rho2 = ra.square().scale(sig2).sum(axis=1)
            cr = crosses[a]
            term = (cr[0].square() + cr[1].square() + cr[2].square()) * rho2
            total = term if total is None else total + term
        assert total is not None
        # |n_b × n_c|² / det(N)² = L3² |(X − Q_b) × (Q_b − Q_c)|² / det[X − Q]²
        return (total * inv_det2).scale(g.L3**2), outside
    total = None
    for a in range(3):
        cos_t, sin_t = cos_sin[a]
        nv = tuple(c[:, None] for c in normals[a])
        comps = []
        for j in range(3):
            j1, j2 = (j + 1) % 3, (j + 2) % 3
            # (Ω × n)_j = Ω_j1 n_j2 − Ω_j2 n_j1 with Ω = op + cos θ oq + sin θ os
            part = (nv[j2].scale(tables.op[a, :, j1]) - nv[j1].scale(tables.op[a, :, j2])
                    + (nv[j2].scale(tables.oq[a, :, j1]) - nv[j1].scale(tables.oq[a, :, j2]))
                    * cos_t[:, None]
                    + (nv[j2].scale(tables.os[a, :, j1]) - nv[j1].scale(tables.os[a, :, j2]))
                    * sin_t[:, None])
            lin = (cos_t[:, None].scale(tables.q[a, :, j]) + sin_t[:, None].scale(tables.s[a, :, j])
                   + tables.p[a, :, j])
            comps.append(lin + part.scale(g.L3))
        norm2 = comps[0].square() + comps[1].square() + comps[2].square() + tables.unit
        term = norm2.scale(sig2).sum(axis=1)
        total = term if total is None else total + term
    assert total is not None
    return total / 9.0, outside


def _cross(a: tuple[IntervalDual, ...], b: tuple[IntervalDual, ...]) -> tuple[IntervalDual, ...]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a: tuple[IntervalDual, ...], b: tuple[IntervalDual, ...]) -> IntervalDual:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _f2_points(robot: DeltaRobot, tables: _Tables, sig2: Array, rpz: Array, model: str) -> Array:
    """``f²`` at points (r, φ, z), shape (n, 3), in floats (the same formula as the cells)."""
    g = robot.geometry
    r, phi, z = rpz[:, 0], rpz[:, 1], rpz[:, 2]
    xyz = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
    ua, _ = arm_frames()
    d = g.L1 - g.L4
    normals, cs = [], []
    for a, psi in enumerate(ARM_AZIMUTHS):
        proj = r * np.cos(phi - psi)
        big_a = d - proj
        big_c = (g.L3**2 - g.L2**2 - (r * r + z * z - 2 * d * proj + d * d)) / (2 * g.L2)
        rho = np.hypot(big_a, z)
        kappa = np.clip(big_c / rho, -1.0, 1.0)
        w = np.sqrt(1.0 - kappa**2)
        c_t, s_t = (big_a * kappa - z * w) / rho, (z * kappa + big_a * w) / rho
        k = g.L4 - g.L1 - g.L2 * c_t
        normals.append((xyz + k[:, None] * ua[a] + np.stack([0 * z, 0 * z, g.L2 * s_t], 1)) / g.L3)
        cs.append((c_t, s_t))
    if model == "closed_loop":
        nmat = np.stack(normals, axis=1)                                # (n, 3 arms, 3)
        det = np.linalg.det(nmat)
        total = np.zeros(len(r))
        for a in range(3):
            c_t, s_t = cs[a]
            vec = tables.p[a] + c_t[:, None, None] * tables.q[a] + s_t[:, None, None] * tables.s[a]
            ra = np.einsum("nj,nkj->nk", normals[a], vec) + tables.dl
            cr = np.cross(normals[(a + 1) % 3], normals[(a + 2) % 3])
            total += np.sum(cr**2, axis=1) * (ra**2 @ sig2)
        return total / det**2
    total = np.zeros(len(r))
    for a in range(3):
        c_t, s_t = cs[a]
        lin = tables.p[a] + c_t[:, None, None] * tables.q[a] + s_t[:, None, None] * tables.s[a]
        om = tables.op[a] + c_t[:, None, None] * tables.oq[a] + s_t[:, None, None] * tables.os[a]
        col = lin + g.L3 * np.cross(om, normals[a][:, None, :])
        total += (np.sum(col**2, axis=2) + tables.unit) @ sig2
    return total / 9.0


def _sig2(robot: DeltaRobot, widths: Array | None) -> Array:
    t = robot.widths if widths is None else np.asarray(widths, dtype=float).reshape(7)
    return (robot.sigma_per_width() * t[PARAMETER_ITEM]) ** 2


def region_f(robot: DeltaRobot, xyz: Array, *, widths: Array | None = None,
             model: str | None = None) -> Array:
    """``f = |σ_XE|`` (Eq. 21) of the robot's widths at poses ``xyz`` (n, 3), mm, vectorised.

    The formula the certificate bounds; it equals ``check_design``'s governing ``f`` within
    1e-12 relative at every pose of the workspace below the base.
    """
    model = robot.model if model is None else model
    p = np.asarray(xyz, dtype=float).reshape(-1, 3)
    rpz = np.stack([np.hypot(p[:, 0], p[:, 1]), np.arctan2(p[:, 1], p[:, 0]), p[:, 2]], axis=1)
    return np.sqrt(np.maximum(_f2_points(robot, _tables(robot), _sig2(robot, widths), rpz, model), 0.0))


# --------------------------------------------------------------------------------------------
# the certificate
# --------------------------------------------------------------------------------------------
def region_cylinder(robot: DeltaRobot) -> tuple[float, float, float]:
    """``(R, z_low, z_high)`` of the robot's work region, the defaults filled in (mm).

    Without a radius the cylinder reaches ``L1 + L2 + L3 − L4``; without a z range it is
    ``(−(L2 + L3), 0)``, as :func:`~robotol.core.delta.kinematics.sample_workspace`'s.
    """
    g = robot.geometry
    region = robot.work_region if robot.work_region is not None else DeltaWorkRegion()
    radius = g.L1 + g.L2 + g.L3 - g.L4 if region.radius is None else float(region.radius)
    zlo, zhi = (-(g.L2 + g.L3), 0.0) if region.z_range is None else region.z_range
    return radius, float(zlo), float(zhi)


@dataclass(frozen=True)
class RegionCertificate:
    """The verdict on ``f <= f_max`` over the delta robot's work region.

    Attributes
    ----------
    verdict : str
        ``"certified"`` (every cell's bound within ``f_max``), ``"fails"`` (a pose of the region
        with ``f > f_max``) or ``"undecided"`` (the budget of cells ran out first: NOT PROVEN,
        worded so, never as a failure).
    upper_bound : float or None
        Proven ``max f`` over the region (certified), or over what is left (not proven), mm;
        None when it fails.
    worst_xyz : tuple of float
        The pose of the region with the largest ``f`` found, mm.
    worst_f : float
        Its ``f``, mm.
    worst_feature : str
        Where it lies: ``"interior"``, ``"side"``, ``"bottom"``, ``"top"``, ``"bottom rim"``,
        ``"top rim"``.
    candidates : tuple of tuple of float
        The best pose found in each of the first cells (worst first): the local maxima the
        design adds as survey poses.
    candidate_f : tuple of float
    f_max : float
    cells : int
        Cells examined (the work done; the budget counts them).
    budget : int
    poses : int
        Poses evaluated by the search.
    model : str
    cylinder : (float, float, float)
        ``(R, z_low, z_high)``, mm.
    reason : str
        Why it stopped, in words.
    """

    verdict: str
    upper_bound: float | None
    worst_xyz: tuple[float, float, float]
    worst_f: float
    worst_feature: str
    candidates: tuple[tuple[float, float, float], ...]
    candidate_f: tuple[float, ...]
    f_max: float
    cells: int
    budget: int
    poses: int
    model: str
    cylinder: tuple[float, float, float]
    reason: str

    @property
    def passed(self) -> bool:
        """Certified (a proof), not merely no failure found."""
        return self.verdict == "certified"

    @property
    def gap(self) -> float | None:
        """``upper_bound / f_max − 1`` (None without a finite bound)."""
        if self.upper_bound is None or not math.isfinite(self.upper_bound):
            return None
        return self.upper_bound / self.f_max - 1.0

    def headline(self) -> str:
        """One line: the verdict with its numbers (not proven is never worded as a failure)."""
        x, y, z = self.worst_xyz
        at = f"({x:.1f}, {y:.1f}, {z:.1f}) mm"
        if self.verdict == "certified":
            return (f"CERTIFIED over the work region: f <= {self.upper_bound:.5f} mm <= f_max "
                    f"{self.f_max} mm ({self.cells:,} cells; worst pose found f = {self.worst_f:.5f} mm "
                    f"at {at}, {self.worst_feature})")
        if self.verdict == "fails":
            return (f"FAILS over the work region: f = {self.worst_f:.5f} mm > f_max {self.f_max} mm "
                    f"at {at} ({self.worst_feature}; {self.cells:,} cells)")
        if self.gap is None:
            return (f"NOT PROVEN over the work region: no finite bound yet (cells still reach past the "
                    f"workspace's edge); no pose above f_max {self.f_max} mm found (worst f = "
                    f"{self.worst_f:.5f} mm at {at}; {self.cells:,} of {self.budget:,} cells)")
        gap = 100.0 * self.gap
        return (f"NOT PROVEN over the work region: bound {self.upper_bound:.5f} mm, {gap:.2f} % above "
                f"f_max {self.f_max} mm; no pose above f_max found (worst f = {self.worst_f:.5f} mm at "
                f"{at}; {self.cells:,} of {self.budget:,} cells)")

    def to_dict(self) -> dict[str, object]:
        """The JSON ``"workspace"`` entry of a delta robot (keys of the search kept)."""
        radius, zlo, zhi = self.cylinder
        bound = self.upper_bound if self.upper_bound is not None and math.isfinite(self.upper_bound) else None
        return {
            "verdict": self.verdict, "passed": self.passed, "upper_bound": bound,
            "gap": self.gap,
            "worst": {"xyz": list(self.worst_xyz), "f": self.worst_f, "feature": self.worst_feature},
            "f_max": self.f_max, "cells": self.cells, "budget": self.budget,
            "screened": self.poses, "exceeding": int(self.verdict == "fails"),
            "model": self.model, "region": {"radius": radius, "z_range": [zlo, zhi]},
            "candidates": [{"xyz": list(p), "f": f} for p, f in zip(self.candidates, self.candidate_f,
                                                                    strict=True)],
            "reason": self.reason, "headline": self.headline(),
        }


def _initial_cells(radius: float, zlo: float, zhi: float) -> tuple[Array, Array]:
    """4 (r) × 4 (φ, 30° each over the sector −60° … 60°, arm 1's plane on a cell edge) × 2 (z).

    The sector is enough: the three arms are identical (the same features and σ per
    parameter, :meth:`DeltaRobot.parameter_sigmas` tiles one row for the three arms) and
    placed 120° apart, so turning X by 120° about z permutes the arms and leaves f unchanged;
    the cylinder is turned into itself. Every pose of the region is such a turn of a pose of
    the sector (tested to 1e-15 relative).
    """
    rs = np.linspace(0.0, radius, 5)
    ps = np.linspace(-math.pi / 3, math.pi / 3, 5)
    zs = np.linspace(zlo, zhi, 3)
    lo, hi = [], []
    for i in range(4):
        for j in range(4):
            for k in range(2):
                lo.append((rs[i], ps[j], zs[k]))
                hi.append((rs[i + 1], ps[j + 1], zs[k + 1]))
    return np.array(lo), np.array(hi)


_FEATURES = ("interior", "side", "bottom", "top", "bottom rim", "top rim")


def _probe_points(lo: Array, hi: Array, radius: float, zlo: float, zhi: float
                  ) -> tuple[Array, NDArray[np.int_], NDArray[np.int_]]:
    """Centre of every cell and its projections on the boundary faces and edges it touches.

    Returns ``(points (m, 3), owner cell index (m,), feature index (m,))``.
    """
    c = 0.5 * (lo + hi)
    pts, owner, feat = [c], [np.arange(len(c))], [np.zeros(len(c), dtype=int)]
    side = hi[:, 0] >= radius
    bottom = lo[:, 2] <= zlo
    top = hi[:, 2] >= zhi
    for mask, rr, zz, f in ((side, radius, None, 1), (bottom, None, zlo, 2), (top, None, zhi, 3),
                            (side & bottom, radius, zlo, 4), (side & top, radius, zhi, 5)):
        idx = np.flatnonzero(mask)
        p = c[idx].copy()
        if rr is not None:
            p[:, 0] = rr
        if zz is not None:
            p[:, 2] = zz
        pts.append(p)
        owner.append(idx)
        feat.append(np.full(len(idx), f))
    return np.concatenate(pts), np.concatenate(owner), np.concatenate(feat)


def certify_region(robot: DeltaRobot, *, widths: Array | None = None, model: str | None = None,
                   budget: int = DEFAULT_REGION_BUDGET,
                   progress: ProgressCallback | None = None) -> RegionCertificate:
    """Prove ``f <= f_max`` over the work region, find a pose above it, or say NOT PROVEN.

    Parameters
    ----------
    robot : DeltaRobot
        Geometry, tolerances (or ``widths``), ``f_max``, ``theta_limits`` and ``work_region``
        (None: the θ-limited workspace below the base).
    widths : array-like, shape (7,), optional
        Tolerance widths to certify instead of the robot's, mm.
    model : {"closed_loop", "centroid"}, optional
        σ model (default ``robot.model``).
    budget : int
        Most cells examined (a count of work: the verdict is the same on every machine).
    progress : callable, optional
        ``progress(done, total) -> bool`` in cells; returning False raises ``Cancelled``.

    Returns
    -------
    RegionCertificate
    """
    from robotol.core.optimize.polish import polish_maximum

    model = robot.model if model is None else model
    if model not in ("closed_loop", "centroid"):
        raise ValueError(f"model: expected 'closed_loop' or 'centroid', got {model!r}")
    if budget < 1:
        raise ValueError(f"budget: need at least one cell, got {budget}")
    radius, zlo, zhi = region_cylinder(robot)
    if zhi > 0:
        raise ValueError(f"work_region.z_range: the certificate covers the region below the base "
                         f"(z <= 0), got z_high = {zhi} mm")
    tables, sig2 = _tables(robot), _sig2(robot, widths)
    limit = robot.f_max * (1 + _SLACK)
    limit2 = limit * limit
    lo0, hi0 = _initial_cells(radius, zlo, zhi)
    n_first = len(lo0)

    best_per_root = np.full(n_first, -1.0)
    best_pt_root = np.zeros((n_first, 3))
    best_feat_root = np.zeros(n_first, dtype=int)
    heap: list[tuple[float, int, int]] = []                     # (−bound², seq, slot)
    store_lo: list[Array] = []
    store_hi: list[Array] = []
    store_root: list[int] = []
    cells = 0
    poses = 0
    seq = 0
    failed = False
    proven2 = [0.0]                                             # largest bound² of a closed cell

    def examine(lo: Array, hi: Array, roots: NDArray[np.int_]) -> None:
        nonlocal cells, poses, seq, failed
        f2_box, outside = _f2_interval(robot, tables, sig2, lo, hi, model)
        bound2 = mean_value_upper(f2_box)
        cells += len(lo)
        pts, owner, feat = _probe_points(lo, hi, radius, zlo, zhi)
        xyz = np.stack([pts[:, 0] * np.cos(pts[:, 1]), pts[:, 0] * np.sin(pts[:, 1]), pts[:, 2]], 1)
        ok = in_workspace(robot.geometry, xyz, robot.theta_limits) & ~outside[owner]
        if np.any(ok):
            f = np.sqrt(np.maximum(_f2_points(robot, tables, sig2, pts[ok], model), 0.0))
            poses += int(ok.sum())
            o, ft, pp = roots[owner[ok]], feat[ok], pts[ok]
            order = np.lexsort((np.arange(len(f)), -f))
            for i in order[::-1]:                               # ascending: the best is written last
                if f[i] > best_per_root[o[i]]:
                    best_per_root[o[i]], best_pt_root[o[i]], best_feat_root[o[i]] = f[i], pp[i], ft[i]
            if float(f.max()) > limit:
                failed = True
        for i in range(len(lo)):
            if outside[i]:
                continue
            if not bound2[i] > limit2:
                proven2[0] = max(proven2[0], float(bound2[i]))
                continue
            store_lo.append(lo[i])
            store_hi.append(hi[i])
            store_root.append(int(roots[i]))
            heapq.heappush(heap, (-float(bound2[i]), seq, len(store_lo) - 1))
            seq += 1

    examine(lo0, hi0, np.arange(n_first))
    scale_r = radius
    while heap and not failed and cells < budget:
        take = min(_BATCH, len(heap), max(1, (budget - cells) // 2))
        parents = [heapq.heappop(heap) for _ in range(take)]
        lo_c, hi_c, roots = [], [], []
        for _, _, slot in parents:
            lo, hi = store_lo[slot], store_hi[slot]
            sides = np.array([hi[0] - lo[0], (hi[1] - lo[1]) * max(hi[0], 1e-9 * scale_r), hi[2] - lo[2]])
            j = int(np.argmax(sides))
            mid = 0.5 * (lo[j] + hi[j])
            a_hi, b_lo = hi.copy(), lo.copy()
            a_hi[j], b_lo[j] = mid, mid
            lo_c += [lo, b_lo]
            hi_c += [a_hi, hi]
            roots += [store_root[slot]] * 2
        examine(np.array(lo_c), np.array(hi_c), np.array(roots))
        report(progress, min(cells, budget), budget)

    # polish the best pose of each first cell inside its face or edge (deterministic)
    order = [int(i) for i in np.lexsort((np.arange(n_first), -best_per_root)) if best_per_root[i] >= 0]
    cand_pts: list[tuple[float, float, float]] = []
    cand_f: list[float] = []
    worst_feature = "interior"
    worst_f = -1.0
    worst_xyz = (0.0, 0.0, zlo)
    for rank, i in enumerate(order):
        start, feature = best_pt_root[i], int(best_feat_root[i])
        if rank < 6:
            start = _polish(robot, tables, sig2, model, start, feature, radius, zlo, zhi, polish_maximum)
        x = _xyz(start)
        fx = float(np.sqrt(max(_f2_points(robot, tables, sig2, start[None], model)[0], 0.0)))
        if not bool(in_workspace(robot.geometry, np.array(x)[None], robot.theta_limits)[0]):
            fx = float(best_per_root[i])
            x = _xyz(best_pt_root[i])
        poses += 1
        cand_pts.append(x)
        cand_f.append(fx)
        if fx > worst_f:
            worst_f, worst_xyz, worst_feature = fx, x, _FEATURES[feature]
    ranked = sorted(range(len(cand_f)), key=lambda k: (-cand_f[k], k))
    cand_pts = [cand_pts[k] for k in ranked]
    cand_f = [cand_f[k] for k in ranked]
    if worst_f > limit:
        failed = True
    report(progress, budget, budget)
    cyl = (radius, zlo, zhi)
    if failed:
        return RegionCertificate("fails", None, worst_xyz, worst_f, worst_feature, tuple(cand_pts),
                                 tuple(cand_f), robot.f_max, cells, budget, poses, model, cyl,
                                 "a pose of the region has f above f_max")
    if not heap:
        return RegionCertificate("certified", float(math.sqrt(proven2[0])),
                                 worst_xyz, worst_f, worst_feature, tuple(cand_pts), tuple(cand_f),
                                 robot.f_max, cells, budget, poses, model, cyl,
                                 "every cell's bound is within f_max")
    bound = float(math.sqrt(-heap[0][0]))
    return RegionCertificate("undecided", bound, worst_xyz, worst_f, worst_feature, tuple(cand_pts),
                             tuple(cand_f), robot.f_max, cells, budget, poses, model, cyl,
                             f"budget of {budget:,} cells spent with cells left whose bound is above f_max")


def _xyz(rpz: Array) -> tuple[float, float, float]:
    return (float(rpz[0] * math.cos(rpz[1])), float(rpz[0] * math.sin(rpz[1])), float(rpz[2]))


def _polish(robot: DeltaRobot, tables: _Tables, sig2: Array, model: str, start: Array, feature: int,
            radius: float, zlo: float, zhi: float,
            polish_maximum: Callable[..., PolishedMaximum]) -> Array:
    """Local ascent of ``f`` from ``start`` within its face or edge of the cylinder."""
    lower = np.array([0.0, start[1] - math.pi / 6, zlo])
    upper = np.array([radius, start[1] + math.pi / 6, zhi])
    if feature in (1, 4, 5):
        lower[0] = upper[0] = radius
    if feature in (2, 4):
        lower[2] = upper[2] = zlo
    if feature in (3, 5):
        lower[2] = upper[2] = zhi

    def objective(p: Array) -> float:
        x = np.array(_xyz(p))
        if not bool(in_workspace(robot.geometry, x[None], robot.theta_limits)[0]):
            return -1.0
        return float(_f2_points(robot, tables, sig2, p[None], model)[0])

    return np.asarray(polish_maximum(objective, start, lower, upper, max_evaluations=150).x, dtype=float)
