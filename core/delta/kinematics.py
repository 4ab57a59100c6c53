"""Kinematics of the 3-DOF delta (parallel link) robot, Eqs. 9–15 of the delta paper.

Frames and conventions
----------------------
World frame at the centre of the fixed base, ``z`` up; the end-effector works
below the base (``z < 0``). Arm ``i`` (``i = 0, 1, 2`` here, 1..3 in the paper)
lies in the vertical plane at azimuth ``ψ_i = 0°, 120°, 240°`` with radial unit
vector ``u_i = (cos ψ_i, sin ψ_i, 0)``; its motor axis is ``v_i = (−sin ψ_i,
cos ψ_i, 0)`` (the local ``y`` axis of Eq. 16's ``A_5(θ)``).

- ``L1`` base radius: motor axis point ``B_i = L1 u_i``.
- ``L2`` active (first) link: elbow ``M_i = B_i + L2 (cos θ_i u_i − sin θ_i e_z)``;
  ``θ_i > 0`` turns the link downwards (Eq. 11 for arm 1).
- ``L3`` passive (second) link: ``|E_i − M_i| = L3`` (Eqs. 9, 10).
- ``L4`` platform radius: ``E_i = X_E + L4 u_i`` (Eq. 12); the platform keeps its
  orientation (parallelogram passive links).

Corrections to the printed equations (each is checked by a test):

- Eq. 11 ``M_2``, ``M_3``: both must be ``(L1 + L2 cos θ_i) u_i − L2 sin θ_i e_z``,
  i.e. ``M_2 = (−(L1 + L2 c)/2, +√3 (L1 + L2 c)/2, −L2 s)`` and
  ``M_3 = (−(L1 + L2 c)/2, −√3 (L1 + L2 c)/2, −L2 s)``. As printed, ``M_2``
  has ``+L1/2`` for ``−L1/2`` in x, and ``M_3`` has ``+L1/2`` in x and ``+√3 L1/2``
  in y where both should be negative; the printed base points ``B_2``, ``B_3``
  coincide at ``(L1/2, √3 L1/2, 0)``.
- Eq. 12 ``E_2`` is right; ``E_3 = (x − L4/2, y − √3 L4/2, z)`` is missing.
- Eq. 13 auxiliaries: ``E_3`` must be ``y − √3 L4/2 + √3 L1/2`` (printed
  ``+√3 L4/2``). With ``(D_i, E_i, z) = E_i − B_i`` the consistent coefficients
  are ``A_i = −(E_i − B_i)·u_i``, ``B_i = z``, ``C_i = (L3² − L2² − |E_i − B_i|²)
  / (2 L2)``: ``A_1 = L1 − L4 − x`` (printed with the opposite sign),
  ``A_2 = (D_2 − √3 E_2)/2`` (printed ``+√3``), ``A_3 = (D_3 + √3 E_3)/2`` (as
  printed, once ``E_3`` is fixed).
- Eq. 14: the roots of ``A cos θ + B sin θ = C`` are
  ``θ = atan2(B, A) ± acos(C / √(A² + B²))``; the printed combination of two
  arctangents is not a root. Here the knee-out root is used: the one whose elbow lies
  farther from the robot's axis (the larger ``cos θ``). Since
  ``cos θ₊ − cos θ₋ = −2 sin(atan2(B, A)) sin(acos(·))`` and ``B = z``, that is the
  ``+`` root for ``z < 0`` (the working region below the base) and the ``−`` root for
  ``z > 0``; at ``z = 0`` the two elbows are mirror images and ``+`` is taken.

Units: millimetres and radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robotol.core.errors import RoboTolError
from robotol.core.progress import ProgressCallback, report

__all__ = [
    "ARM_AZIMUTHS",
    "DeltaGeometry",
    "WorkspaceError",
    "arm_frames",
    "elbow_points",
    "forward_kinematics",
    "ik_coefficients",
    "in_workspace",
    "intersect_spheres",
    "inverse_kinematics",
    "passive_joint_angles",
    "platform_points",
    "sample_workspace",
]

#: Azimuths ψ_i of the three arms, rad.
ARM_AZIMUTHS = (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0)


class WorkspaceError(RoboTolError):
    """A pose outside the robot's workspace (no real inverse/forward solution)."""


@dataclass(frozen=True)
class DeltaGeometry:
    """Nominal link lengths of a delta robot (Fig. 5), mm.

    Attributes
    ----------
    L1 : float
        Base radius: centre of the base to each motor axis, mm.
    L2 : float
        Active (first) link length, motor axis to elbow ball centre, mm.
    L3 : float
        Passive (second) link length, ball centre to ball centre, mm.
    L4 : float
        Platform radius: tool centre point to each platform ball centre, mm.
    """

    L1: float
    L2: float
    L3: float
    L4: float

    def __post_init__(self) -> None:
        for name in ("L1", "L2", "L3", "L4"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise ValueError(f"{name}: must be a number in mm, got {v!r}")
            if not math.isfinite(float(v)) or float(v) <= 0:
                raise ValueError(f"{name}: must be a finite positive length in mm, got {v!r}")
            object.__setattr__(self, name, float(v))
        if abs(self.L1 - self.L4) > self.L2 + self.L3:
            raise ValueError(f"L3: links too short, the tool cannot reach the base axis "
                             f"(need |L1 - L4| <= L2 + L3, got |{self.L1} - {self.L4}| > "
                             f"{self.L2} + {self.L3})")


def arm_frames() -> tuple[np.ndarray, np.ndarray]:
    """Radial and motor-axis unit vectors of the three arms.

    Returns
    -------
    u : ndarray, shape (3, 3)
        ``u[i]`` radial unit vector of arm ``i`` (world frame).
    v : ndarray, shape (3, 3)
        ``v[i]`` motor axis unit vector of arm ``i``, ``v = e_z × u``.
    """
    a = np.asarray(ARM_AZIMUTHS)
    u = np.stack([np.cos(a), np.sin(a), np.zeros(3)], axis=1)
    v = np.stack([-np.sin(a), np.cos(a), np.zeros(3)], axis=1)
    return u, v


def _as_points(xyz: np.ndarray | list[float] | list[list[float]], name: str = "xyz") -> np.ndarray:
    p = np.asarray(xyz, dtype=float)
    if p.ndim == 0 or p.shape[-1] != 3:
        raise ValueError(f"{name}: expected shape (..., 3), got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name}: contains NaN or infinity")
    return p


def elbow_points(geometry: DeltaGeometry, theta: np.ndarray) -> np.ndarray:
    """Elbow ball centres ``M_i`` (Eq. 11, corrected).

    Parameters
    ----------
    geometry : DeltaGeometry
    theta : array-like, shape (..., 3)
        Active joint angles, rad.

    Returns
    -------
    ndarray, shape (..., 3, 3)
        ``M[..., i, :]`` in the world frame, mm.
    """
    th = _as_points(theta, "theta")
    u, _ = arm_frames()
    radial = geometry.L1 + geometry.L2 * np.cos(th)           # (..., 3)
    m = radial[..., None] * u                                   # (..., 3, 3)
    m[..., 2] = -geometry.L2 * np.sin(th)
    return m


def platform_points(geometry: DeltaGeometry, xyz: np.ndarray) -> np.ndarray:
    """Platform ball centres ``E_i = X_E + L4 u_i`` (Eq. 12, with ``E_3`` added).

    Parameters
    ----------
    geometry : DeltaGeometry
    xyz : array-like, shape (..., 3)
        Tool centre point ``X_E``, mm.

    Returns
    -------
    ndarray, shape (..., 3, 3)
    """
    p = _as_points(xyz)
    u, _ = arm_frames()
    return p[..., None, :] + geometry.L4 * u


def ik_coefficients(geometry: DeltaGeometry, xyz: np.ndarray) -> tuple[np.ndarray, ...]:
    """Coefficients of ``A_i cos θ_i + B_i sin θ_i = C_i`` (Eq. 13, corrected).

    Parameters
    ----------
    geometry : DeltaGeometry
    xyz : array-like, shape (..., 3)
        Tool centre point, mm.

    Returns
    -------
    A, B, C : ndarray, shape (..., 3)
        ``A_i = −(E_i − B_i)·u_i``, ``B_i = z``,
        ``C_i = (L3² − L2² − |E_i − B_i|²) / (2 L2)``; mm.
    """
    p = _as_points(xyz)
    u, _ = arm_frames()
    rel = platform_points(geometry, p) - geometry.L1 * u        # E_i − B_i, (..., 3, 3)
    a = -np.einsum("...ij,ij->...i", rel, u)
    b = np.broadcast_to(p[..., 2:3], a.shape).copy()
    c = (geometry.L3**2 - geometry.L2**2 - np.einsum("...ij,...ij->...i", rel, rel)) / (
        2.0 * geometry.L2)
    return a, b, c


def _ik_raw(geometry: DeltaGeometry, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Knee-out root of Eq. 14 per arm and whether it is real: ``(theta, ok)``, shape (..., 3).

    ``A = B = 0`` (the platform joint on the motor axis, ``z = 0``) leaves
    ``0 = C``: a root (any θ; π/2 is returned) only when ``C = 0``, else none.
    """
    a, b, c = ik_coefficients(geometry, p)
    r = np.hypot(a, b)
    degenerate = r <= 1e-12 * (geometry.L1 + geometry.L2 + geometry.L3 + geometry.L4)
    ratio = np.where(degenerate, 0.0, c / np.where(degenerate, 1.0, r))
    ok = np.where(degenerate, np.abs(c) <= 1e-9 * geometry.L2, np.abs(ratio) <= 1.0)
    sign = np.where(b > 0, -1.0, 1.0)                 # knee out: "+" below the base, "−" above
    theta = np.arctan2(b, a) + sign * np.arccos(np.clip(ratio, -1.0, 1.0))
    theta = (theta + np.pi) % (2 * np.pi) - np.pi
    return theta, ok


def _below_centre_plane(geometry: DeltaGeometry, p: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """True where ``p`` lies below the plane of the three FK sphere centres."""
    u, _ = arm_frames()
    centres = elbow_points(geometry, theta) - geometry.L4 * u
    n = np.cross(centres[..., 1, :] - centres[..., 0, :], centres[..., 2, :] - centres[..., 0, :])
    n = n * np.sign(n[..., 2:3] + (n[..., 2:3] == 0))          # normal pointing up
    return np.einsum("...j,...j->...", p - centres[..., 0, :], n) < 0


def in_workspace(geometry: DeltaGeometry, xyz: np.ndarray,
                 theta_limits: tuple[float, float] | None = None) -> np.ndarray:
    """Whether each pose is in the workspace.

    A pose is in the workspace when every arm has a real knee-out solution of
    Eq. 14, the angles lie within ``theta_limits`` and the pose is the lower
    of the two forward solutions (below the plane of the three sphere centres),
    so that :func:`forward_kinematics` returns it.

    Parameters
    ----------
    geometry : DeltaGeometry
    xyz : array-like, shape (..., 3)
        Poses, mm.
    theta_limits : (float, float), optional
        Inclusive range of every active angle, rad.

    Returns
    -------
    ndarray of bool, shape (...)
    """
    p = _as_points(xyz)
    theta, each_arm = _ik_raw(geometry, p)
    ok = np.asarray(each_arm.all(axis=-1))
    if theta_limits is not None:
        lo, hi = theta_limits
        ok &= ((theta >= lo) & (theta <= hi)).all(axis=-1)
    return ok & _below_centre_plane(geometry, p, theta)


def inverse_kinematics(geometry: DeltaGeometry, xyz: np.ndarray,
                       theta_limits: tuple[float, float] | None = None) -> np.ndarray:
    """Active joint angles for tool centre points (Eq. 14, corrected; knee-out mode).

    Knee out: the elbow farther from the robot's axis, i.e. Eq. 14's ``+`` root below
    the base (``z < 0``) and its ``−`` root above it (see the module docstring).

    Parameters
    ----------
    geometry : DeltaGeometry
    xyz : array-like, shape (..., 3)
        Tool centre points ``X_E``, mm.
    theta_limits : (float, float), optional
        Allowed range of each active angle, rad; poses needing angles outside it
        are outside the workspace.

    Returns
    -------
    ndarray, shape (..., 3)
        ``θ_i`` in ``(−π, π]``, rad.

    Raises
    ------
    WorkspaceError
        If any pose is outside the workspace (see :func:`in_workspace`); the
        message names the first offending pose and arm.
    """
    p = _as_points(xyz)
    theta, ok = _ik_raw(geometry, p)
    bad = ~ok
    if theta_limits is not None:
        lo, hi = theta_limits
        bad |= (theta < lo) | (theta > hi)
    below = _below_centre_plane(geometry, p, theta)
    bad_pose = bad.any(axis=-1) | ~below
    if np.any(bad_pose):
        idx = tuple(int(i) for i in np.argwhere(bad_pose)[0])
        where = f" at index {idx}" if idx else ""
        point = p[idx] if idx else p
        arms = np.flatnonzero(bad[idx]) + 1
        if not np.all(ok[idx]):
            why = f"arm {int(np.flatnonzero(~ok[idx])[0]) + 1} cannot reach it"
        elif arms.size:
            why = f"arm {int(arms[0])} would need θ = {float(theta[idx][arms[0] - 1]):.4f} rad, " \
                  f"outside theta_limits {theta_limits}"
        else:
            why = "it is not the lower assembly of the forward kinematics"
        raise WorkspaceError(f"xyz{where} = {np.round(point, 6).tolist()} mm is outside the "
                             f"workspace: {why}")
    return theta


def intersect_spheres(centres: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Lower intersection point of three spheres (trilateration), vectorised.

    Parameters
    ----------
    centres : array-like, shape (..., 3, 3)
        Sphere centres ``centres[..., i, :]``, mm.
    radii : array-like, shape (..., 3)
        Sphere radii, mm.

    Returns
    -------
    ndarray, shape (..., 3)
        The intersection with the smaller world ``z``.

    Raises
    ------
    WorkspaceError
        If the spheres do not meet (for some element of the batch).
    """
    c = np.asarray(centres, dtype=float)
    r = np.asarray(radii, dtype=float)
    c1, c2, c3 = c[..., 0, :], c[..., 1, :], c[..., 2, :]
    d12 = c2 - c1
    d = np.linalg.norm(d12, axis=-1)
    ex = d12 / d[..., None]
    d13 = c3 - c1
    i = np.einsum("...j,...j->...", ex, d13)
    ey = d13 - i[..., None] * ex
    j = np.linalg.norm(ey, axis=-1)
    ey = ey / j[..., None]
    ez = np.cross(ex, ey)
    r1, r2, r3 = r[..., 0], r[..., 1], r[..., 2]
    x = (r1**2 - r2**2 + d**2) / (2 * d)
    y = (r1**2 - r3**2 + i**2 + j**2) / (2 * j) - i * x / j
    h2 = r1**2 - x**2 - y**2
    if np.any(h2 < 0) or not np.all(np.isfinite(h2)):
        raise WorkspaceError("the three passive links cannot meet: the joint angles are "
                             "outside the workspace")
    sign = np.where(ez[..., 2] > 0, -1.0, 1.0)
    h = sign * np.sqrt(h2)
    return c1 + x[..., None] * ex + y[..., None] * ey + h[..., None] * ez


def forward_kinematics(geometry: DeltaGeometry, theta: np.ndarray) -> np.ndarray:
    """Tool centre point for given active angles (lower assembly), vectorised.

    Intersects the spheres of radius ``L3`` about ``M_i − L4 u_i`` (Eqs. 9–12).

    Parameters
    ----------
    geometry : DeltaGeometry
    theta : array-like, shape (..., 3)
        Active joint angles, rad.

    Returns
    -------
    ndarray, shape (..., 3)
        ``X_E``, mm.

    Raises
    ------
    WorkspaceError
        If the passive links cannot close the loop.
    """
    th = _as_points(theta, "theta")
    u, _ = arm_frames()
    centres = elbow_points(geometry, th) - geometry.L4 * u
    radii = np.full(th.shape, geometry.L3)
    return intersect_spheres(centres, radii)


def passive_joint_angles(geometry: DeltaGeometry, xyz: np.ndarray,
                         theta: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Angles at the passive joints (Eq. 15).

    Parameters
    ----------
    geometry : DeltaGeometry
    xyz : array-like, shape (..., 3)
        Tool centre point ``X_E``, mm.
    theta : array-like, shape (..., 3), optional
        Active angles; computed by :func:`inverse_kinematics` when omitted.

    Returns
    -------
    phi : ndarray, shape (..., 3)
        Angle at ``M_i`` between ``M_i→B_i`` and ``M_i→E_i`` (link 1 to link 2), rad.
    psi : ndarray, shape (..., 3)
        Angle at ``E_i`` between ``E_i→M_i`` and ``E_i→X_E`` (link 2 to platform), rad.
    """
    p = _as_points(xyz)
    th = inverse_kinematics(geometry, p) if theta is None else _as_points(theta, "theta")
    u, _ = arm_frames()
    m = elbow_points(geometry, th)
    e = platform_points(geometry, p)
    b = np.broadcast_to(geometry.L1 * u, m.shape)

    def angle(o: np.ndarray, a: np.ndarray, c: np.ndarray) -> np.ndarray:
        va, vc = a - o, c - o
        cos = np.einsum("...j,...j->...", va, vc) / (
            np.linalg.norm(va, axis=-1) * np.linalg.norm(vc, axis=-1))
        return np.arccos(np.clip(cos, -1.0, 1.0))

    return angle(m, b, e), angle(e, m, np.broadcast_to(p[..., None, :], e.shape))


def sample_workspace(geometry: DeltaGeometry, n: int, *, seed: int = 0,
                     theta_limits: tuple[float, float] | None = None,
                     radius: float | None = None, z_range: tuple[float, float] | None = None,
                     progress: ProgressCallback | None = None) -> np.ndarray:
    """Uniform random poses inside the workspace (rejection sampling in a cylinder).

    Parameters
    ----------
    geometry : DeltaGeometry
    n : int
        Number of poses wanted.
    seed : int
        Seed for ``np.random.default_rng``.
    theta_limits : (float, float), optional
        Active-angle range, rad (see :func:`in_workspace`).
    radius : float, optional
        Radius of the sampling cylinder about the z axis, mm; default
        ``L1 + L2 + L3 − L4``.
    z_range : (float, float), optional
        Height range of the sampling cylinder, mm; default ``(−(L2 + L3), 0)``.
    progress : callable, optional
        ``progress(done, total) -> bool``; returning False raises ``Cancelled``.

    Returns
    -------
    ndarray, shape (n, 3)
        Poses, mm.
    """
    if n < 1:
        raise ValueError(f"n: need at least one pose, got {n}")
    rng = np.random.default_rng(seed)
    rmax = geometry.L1 + geometry.L2 + geometry.L3 - geometry.L4 if radius is None else radius
    zlo, zhi = (-(geometry.L2 + geometry.L3), 0.0) if z_range is None else z_range
    out: list[np.ndarray] = []
    have = 0
    for _ in range(1000):
        m = max(4 * (n - have), 1024)
        rr = rmax * np.sqrt(rng.random(m))
        az = 2 * np.pi * rng.random(m)
        pts = np.stack([rr * np.cos(az), rr * np.sin(az), zlo + (zhi - zlo) * rng.random(m)], 1)
        keep = pts[in_workspace(geometry, pts, theta_limits)]
        out.append(keep)
        have += len(keep)
        report(progress, min(have, n), n)
        if have >= n:
            return np.concatenate(out)[:n]
    raise WorkspaceError("sample_workspace: the sampling cylinder hardly meets the workspace; "
                         "check radius, z_range and theta_limits")
