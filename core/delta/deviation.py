"""Deviation model of the delta robot and its end-effector σ (Eqs. 16–19 of the delta paper).

Each arm carries 24 small deviation parameters, drawn from the seven toleranced
items of the paper's Table 2 (``ITEMS``):

=====  ======================  =========  ==============================================
item   Table 2                 feature    parameters of arm i (``ARM_PARAMETERS``)
=====  ======================  =========  ==============================================
t1     radial axis ``a``       cylinder   ``a_u a_w a_alpha a_gamma``: motor shaft axis,
                                          in the rotating link frame (Eq. 16, ``·_ia``)
t2     radial bearing ``b``    cylinder   ``b_u b_w b_alpha b_gamma``: bearing bore axis,
                                          in the fixed base frame (Eq. 16, ``·_jb``)
t3     thrust bearing ``c``    plane      ``c1_w c2_w``: axial position of the two thrust
                                          faces (Eq. 16, ``δy_ic − δy_jc``)
t4     ball ``d``              sphere     ``dM_u dM_v dM_w`` on the active link end and
                                          ``dE_u dE_v dE_w`` on the platform (Eq. 17, ``·_d``)
t5     socket ``e``            sphere     ``eM_u eM_v eM_w`` and ``eE_u eE_v eE_w`` at the
                                          two ends of the passive link (Eq. 17, ``·_e``)
t6     first-link length       dim.       ``L2``
t7     second-link length      dim.       ``L3``
=====  ======================  =========  ==============================================

Arm-local frame (origin at the motor axis point ``B_i``): ``x`` radial ``u_i``,
``y`` along the motor axis ``v_i``, ``z`` up. The motor rotation is
``R_y(θ)`` exactly as in Eq. 16's ``A_5(θ)``. A cylinder's ``u``/``w`` shift the
axis along local ``x``/``z`` and ``alpha``/``gamma`` turn it about local
``x``/``z`` through the feature centre, which sits ``axial_a`` (shaft) or
``axial_b`` (bore) along the motor axis from the arm plane.

Exact perturbed chain of arm ``i`` (used by the Monte Carlo):

- elbow ball centre ``J_M = B_i + T_b(T_c(R_y(θ) T_a((L2 + δL2) e_x + d_M)))``;
- platform ball centre ``J_E = X + R_i (L4 e_x + d_E)``;
- socket-centre distance of the passive link ``ℓ_i = |(L3 + δL3) e_z + e_E − e_M|``
  (rod frame, rod axis third);
- loop closure ``|J_E − J_M| = ℓ_i`` for the three arms, solved for ``X`` with
  the commanded (nominal) ``θ``.

Two first-order models of ``σ_XE``:

- **centroid** (the paper's Eq. 19): each arm as an open serial chain with its
  passive joints frozen at the nominal ``φ_i, ψ_i`` (Eq. 18), ``X_E`` the mean
  of the three arm estimates, ``σ_x = √(σ_x1² + σ_x2² + σ_x3²) / 3``;
- **closed loop**: the three constraints linearised,
  ``n_i · (dX + dJ_E,i − dJ_M,i) = dℓ_i`` with ``n_i = (E_i − M_i)/L3``, so
  ``dX = N⁻¹ r``.

Units: millimetres and radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from robotol.core.delta.kinematics import (
    DeltaGeometry,
    arm_frames,
    elbow_points,
    intersect_spheres,
    inverse_kinematics,
    platform_points,
)
from robotol.core.progress import ProgressCallback, report

__all__ = [
    "ARM_PARAMETERS",
    "ITEMS",
    "ITEM_KINDS",
    "PARAMETER_ITEM",
    "DeviationJacobians",
    "MonteCarloSigma",
    "deviation_jacobians",
    "monte_carlo_sigma",
    "open_chain_positions",
    "perturbed_arm_points",
    "perturbed_forward_kinematics",
    "sigma_centroid",
    "sigma_closed_loop",
    "variance_weights",
]

#: The seven toleranced items of Table 2, in order t1..t7.
ITEMS: tuple[str, ...] = (
    "radial_axis", "radial_bearing", "thrust_bearing", "ball", "socket",
    "link1_length", "link2_length",
)
#: Feature kind of each item.
ITEM_KINDS: dict[str, str] = {
    "radial_axis": "cylinder", "radial_bearing": "cylinder", "thrust_bearing": "plane",
    "ball": "sphere", "socket": "sphere", "link1_length": "dimensional",
    "link2_length": "dimensional",
}

#: The 24 deviation parameters of one arm.
ARM_PARAMETERS: tuple[str, ...] = (
    "a_u", "a_w", "a_alpha", "a_gamma",
    "b_u", "b_w", "b_alpha", "b_gamma",
    "c1_w", "c2_w",
    "L2",
    "dM_u", "dM_v", "dM_w",
    "eM_u", "eM_v", "eM_w",
    "L3",
    "eE_u", "eE_v", "eE_w",
    "dE_u", "dE_v", "dE_w",
)
#: Index into ``ITEMS`` of each of the 24 arm parameters, shape (24,).
PARAMETER_ITEM = np.array([0] * 4 + [1] * 4 + [2] * 2 + [5] + [3] * 3 + [4] * 3 + [6]
                          + [4] * 3 + [3] * 3)
_NP = len(ARM_PARAMETERS)
_EX, _EY, _EZ = np.eye(3)


def _rot_apply(omega: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v`` by rotation vectors ``omega`` (Rodrigues), both (..., 3)."""
    angle = np.linalg.norm(omega, axis=-1, keepdims=True)
    safe = np.where(angle > 0, angle, 1.0)
    k = omega / safe
    cos, sin = np.cos(angle), np.sin(angle)
    kv = np.einsum("...j,...j->...", k, v)[..., None]
    return v * cos + np.cross(k, v) * sin + k * kv * (1.0 - cos)


def _ry(theta: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``R_y(θ) v`` with ``R_y`` of Eq. 16 (maps e_x to (cos θ, 0, −sin θ))."""
    c, s = np.cos(theta)[..., None], np.sin(theta)[..., None]
    x, y, z = v[..., 0:1], v[..., 1:2], v[..., 2:3]
    return np.concatenate([c * x + s * z, y, -s * x + c * z], axis=-1)


def _to_world(v_local: np.ndarray) -> np.ndarray:
    """Arm-local vectors (..., 3 arms, 3) to world: columns u_i, v_i, e_z."""
    u, v = arm_frames()
    return (v_local[..., 0:1] * u + v_local[..., 1:2] * v
            + v_local[..., 2:3] * np.array([0.0, 0.0, 1.0]))


def _rod_frames(geometry: DeltaGeometry, xyz: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Nominal rod frames, shape (3 arms, 3, 3): columns e1, e2, n (n = (E − M)/|E − M|)."""
    _, v = arm_frames()
    n = platform_points(geometry, xyz) - elbow_points(geometry, theta)
    n = n / np.linalg.norm(n, axis=-1, keepdims=True)
    e1 = v - np.einsum("ij,ij->i", v, n)[:, None] * n
    e1 /= np.linalg.norm(e1, axis=-1, keepdims=True)
    e2 = np.cross(n, e1)
    return np.stack([e1, e2, n], axis=-1)


def _split(delta: np.ndarray) -> dict[str, np.ndarray]:
    d = np.asarray(delta, dtype=float)
    if d.shape[-2:] != (3, _NP):
        raise ValueError(f"delta: expected shape (..., 3, {_NP}), got {d.shape}")
    names = ARM_PARAMETERS
    return {n: d[..., i] for i, n in enumerate(names)}


def _vec(p: dict[str, np.ndarray], prefix: str) -> np.ndarray:
    return np.stack([p[prefix + "_u"], p[prefix + "_v"], p[prefix + "_w"]], axis=-1)


def perturbed_arm_points(geometry: DeltaGeometry, theta: np.ndarray, delta: np.ndarray, *,
                         axial_a: float, axial_b: float) -> tuple[np.ndarray, ...]:
    """Exact perturbed joint points of the three arms (no linearisation).

    Parameters
    ----------
    geometry : DeltaGeometry
    theta : array-like, shape (3,)
        Commanded active angles, rad.
    delta : array-like, shape (n, 3, 24)
        Deviation parameters per sample and arm, in ``ARM_PARAMETERS`` order (mm, rad).
    axial_a, axial_b : float
        Axial positions of the shaft (a) and bore (b) feature centres, mm.

    Returns
    -------
    j_m : ndarray, shape (n, 3, 3)
        Elbow ball centres, world, mm.
    platform : ndarray, shape (n, 3, 3)
        Platform ball centre minus tool point, ``J_E − X``, world, mm.
    ell : ndarray, shape (n, 3)
        Socket-centre distance of each passive link, mm.
    link_rotation : ndarray, shape (n, 3, 3)
        Rotation vectors (world) of each active link's deviation (for the open chain).
    """
    p = _split(delta)
    th = np.broadcast_to(np.asarray(theta, dtype=float), p["L2"].shape)
    zeros = np.zeros_like(p["L2"])
    c_a = np.array([0.0, axial_a, 0.0])
    c_b = np.array([0.0, axial_b, 0.0])
    # link frame: nominal link end plus ball d, then the shaft deviation T_a
    pt = np.stack([geometry.L2 + p["L2"], zeros, zeros], axis=-1) + _vec(p, "dM")
    om_a = np.stack([p["a_alpha"], zeros, p["a_gamma"]], axis=-1)
    pt = c_a + _rot_apply(om_a, pt - c_a) + np.stack([p["a_u"], zeros, p["a_w"]], axis=-1)
    pt = _ry(th, pt)                                                  # motor rotation A_5
    pt = pt + np.stack([zeros, p["c1_w"] - p["c2_w"], zeros], axis=-1)  # thrust faces
    om_b = np.stack([p["b_alpha"], zeros, p["b_gamma"]], axis=-1)
    pt = c_b + _rot_apply(om_b, pt - c_b) + np.stack([p["b_u"], zeros, p["b_w"]], axis=-1)
    pt = pt + np.array([geometry.L1, 0.0, 0.0])
    j_m = _to_world(pt)
    plat = _to_world(np.stack([np.full_like(zeros, geometry.L4), zeros, zeros], -1)
                     + _vec(p, "dE"))
    rod = _vec(p, "eE") - _vec(p, "eM")
    rod[..., 2] += geometry.L3 + p["L3"]
    ell = np.linalg.norm(rod, axis=-1)
    # world rotation vector of link 1 to first order is enough for reporting; exact
    # composition is done in open_chain_positions
    omega = _to_world(om_b + _ry(th, om_a))
    return j_m, plat, ell, omega


def perturbed_forward_kinematics(geometry: DeltaGeometry, theta: np.ndarray, delta: np.ndarray,
                                 *, axial_a: float, axial_b: float) -> np.ndarray:
    """Tool point of the perturbed robot at commanded angles, exact and vectorised.

    Parameters
    ----------
    geometry, theta, delta, axial_a, axial_b
        As in :func:`perturbed_arm_points`.

    Returns
    -------
    ndarray, shape (n, 3)
        ``X_E`` of each sample, mm (lower assembly).
    """
    j_m, plat, ell, _ = perturbed_arm_points(geometry, theta, delta,
                                             axial_a=axial_a, axial_b=axial_b)
    return intersect_spheres(j_m - plat, ell)


def open_chain_positions(geometry: DeltaGeometry, xyz: np.ndarray, delta: np.ndarray, *,
                         axial_a: float, axial_b: float) -> np.ndarray:
    """Exact open-chain estimate of ``X_E`` from each arm, passive joints frozen (Eq. 18).

    The passive link is carried rigidly by the active link at its nominal relative
    orientation; the estimate of arm ``i`` is its lower socket centre minus the
    platform offset. This is the chain whose σ enters the centroid formula (Eq. 19).

    Parameters
    ----------
    geometry : DeltaGeometry
    xyz : array-like, shape (3,)
        Nominal pose, mm.
    delta : array-like, shape (n, 3, 24)
    axial_a, axial_b : float

    Returns
    -------
    ndarray, shape (n, 3 arms, 3)
        Per-arm estimates of ``X_E``, mm.
    """
    x0 = np.asarray(xyz, dtype=float)
    theta = inverse_kinematics(geometry, x0)
    p = _split(delta)
    j_m, plat, _, _ = perturbed_arm_points(geometry, theta, delta, axial_a=axial_a,
                                           axial_b=axial_b)
    rod0 = _rod_frames(geometry, x0, theta)                # (3, 3, 3) world columns
    u, v = arm_frames()
    local = np.stack([u, v, np.broadcast_to([0.0, 0.0, 1.0], (3, 3))], axis=-1)  # world<-local
    rod_local = np.einsum("ikj,ikl->ijl", local, rod0)      # local^T rod0, (3, 3, 3)
    zeros = np.zeros_like(p["L2"])
    om_a = np.stack([p["a_alpha"], zeros, p["a_gamma"]], axis=-1)
    om_b = np.stack([p["b_alpha"], zeros, p["b_gamma"]], axis=-1)
    th = np.broadcast_to(theta, zeros.shape)
    rod_vec = _vec(p, "eE") - _vec(p, "eM")
    upper = -_vec(p, "eM")
    lower_off = _vec(p, "eE")
    lower_off[..., 2] += geometry.L3 + p["L3"]

    def carry(w_rod: np.ndarray) -> np.ndarray:
        w = np.einsum("ijl,...il->...ij", rod_local, w_rod)   # rod -> arm-local
        w = _ry(-th, w)                                         # -> link frame
        w = _rot_apply(om_a, w)
        w = _ry(th, w)
        w = _rot_apply(om_b, w)
        return _to_world(w)

    del rod_vec
    lower = j_m + carry(upper) + carry(lower_off)
    return lower - plat


@dataclass(frozen=True)
class DeviationJacobians:
    """First-order sensitivities of the tool point to the 72 deviation parameters.

    Attributes
    ----------
    xyz : ndarray, shape (3,)
        Pose, mm.
    theta : ndarray, shape (3,)
        Active angles at the pose, rad.
    closed_loop : ndarray, shape (3, 3, 24)
        ``[component, arm, parameter]``: ``∂X_E/∂δ`` from the linearised loop closure
        (mm per mm or mm per rad).
    open_chain : ndarray, shape (3, 3, 24)
        ``[arm, component, parameter]``: ``∂X_i/∂δ_i`` of each arm's open chain.
    """

    xyz: np.ndarray
    theta: np.ndarray
    closed_loop: np.ndarray
    open_chain: np.ndarray


def deviation_jacobians(geometry: DeltaGeometry, xyz: np.ndarray, *, axial_a: float,
                        axial_b: float) -> DeviationJacobians:
    """Analytic first-order model of the deviations at one pose (Eqs. 16–18 linearised).

    Parameters
    ----------
    geometry : DeltaGeometry
    xyz : array-like, shape (3,)
        Nominal pose, mm (must be in the workspace).
    axial_a, axial_b : float
        Axial positions of the shaft and bore feature centres, mm.

    Returns
    -------
    DeviationJacobians
    """
    x0 = np.asarray(xyz, dtype=float).reshape(3)
    theta = inverse_kinematics(geometry, x0)
    c_a = np.array([0.0, axial_a, 0.0])
    c_b = np.array([0.0, axial_b, 0.0])
    dj = np.zeros((3, _NP, 3))        # d J_M (local) per arm, parameter
    om = np.zeros((3, _NP, 3))        # link rotation (local)
    dp = np.zeros((3, _NP, 3))        # d (J_E - X) (local)
    dl = np.zeros((3, _NP))           # d ell
    idx = {n: k for k, n in enumerate(ARM_PARAMETERS)}
    p0 = np.array([geometry.L2, 0.0, 0.0])
    for i in range(3):
        def ry(v: np.ndarray, t: float = theta[i]) -> np.ndarray:
            return (_ry(np.asarray(t), np.asarray(v, dtype=float)))
        m0 = ry(p0)
        dj[i, idx["a_u"]] = ry(_EX)
        dj[i, idx["a_w"]] = ry(_EZ)
        dj[i, idx["a_alpha"]] = ry(np.cross(_EX, p0 - c_a))
        dj[i, idx["a_gamma"]] = ry(np.cross(_EZ, p0 - c_a))
        om[i, idx["a_alpha"]] = ry(_EX)
        om[i, idx["a_gamma"]] = ry(_EZ)
        dj[i, idx["b_u"]] = _EX
        dj[i, idx["b_w"]] = _EZ
        dj[i, idx["b_alpha"]] = np.cross(_EX, m0 - c_b)
        dj[i, idx["b_gamma"]] = np.cross(_EZ, m0 - c_b)
        om[i, idx["b_alpha"]] = _EX
        om[i, idx["b_gamma"]] = _EZ
        dj[i, idx["c1_w"]] = _EY
        dj[i, idx["c2_w"]] = -_EY
        dj[i, idx["L2"]] = ry(_EX)
        for k, e in zip("uvw", np.eye(3), strict=True):
            dj[i, idx["dM_" + k]] = ry(e)
            dp[i, idx["dE_" + k]] = e
        dl[i, idx["L3"]] = 1.0
        dl[i, idx["eE_w"]] = 1.0
        dl[i, idx["eM_w"]] = -1.0
    # local -> world
    dj_w = _to_world(np.moveaxis(dj, 0, 1)).transpose(1, 0, 2)   # (3 arms, 24, 3)
    om_w = _to_world(np.moveaxis(om, 0, 1)).transpose(1, 0, 2)
    dp_w = _to_world(np.moveaxis(dp, 0, 1)).transpose(1, 0, 2)
    rod0 = _rod_frames(geometry, x0, theta)                      # (3, 3, 3)
    n = rod0[..., 2]                                              # (3 arms, 3)
    # closed loop: N dX = r,  r_ik = n_i . (dJ_M - dP) + d ell
    r = np.einsum("ij,ikj->ik", n, dj_w - dp_w) + dl              # (3 arms, 24)
    ninv = np.linalg.inv(n)                                       # (3 comp, 3 arms)
    closed = ninv[:, :, None] * r[None, :, :]                     # (3, 3, 24)
    # open chain: dX_i = dJ_M + Ω × (L3 n) + R_rod (eE − eM) + n dL3 − dP
    lever = geometry.L3 * n                                       # (3, 3)
    open_ = dj_w + np.cross(om_w, lever[:, None, :]) - dp_w       # (3, 24, 3)
    for k, col in zip("uvw", range(3), strict=True):
        open_[:, idx["eE_" + k]] += rod0[:, :, col]
        open_[:, idx["eM_" + k]] -= rod0[:, :, col]
    open_[:, idx["L3"]] += n
    return DeviationJacobians(xyz=x0, theta=theta, closed_loop=closed,
                              open_chain=open_.transpose(0, 2, 1))


def _check_sigma(sigma: np.ndarray) -> np.ndarray:
    s = np.asarray(sigma, dtype=float)
    if s.shape != (3, _NP):
        raise ValueError(f"sigma: expected shape (3, {_NP}), got {s.shape}")
    if not np.all(np.isfinite(s)) or np.any(s < 0):
        raise ValueError("sigma: standard deviations must be finite and >= 0")
    return s


def sigma_closed_loop(jac: DeviationJacobians, sigma: np.ndarray) -> np.ndarray:
    """σ of the tool point from the linearised loop closure.

    Parameters
    ----------
    jac : DeviationJacobians
    sigma : array-like, shape (3 arms, 24)
        Standard deviations of the parameters (mm, rad), independent normals.

    Returns
    -------
    ndarray, shape (3,)
        ``(σ_x, σ_y, σ_z)``, mm.
    """
    s = _check_sigma(sigma)
    return np.sqrt(np.einsum("cak,ak->c", jac.closed_loop**2, s**2))


def sigma_centroid(jac: DeviationJacobians, sigma: np.ndarray) -> np.ndarray:
    """σ of the tool point by the paper's centroid formula (Eq. 19).

    ``σ_x = √(σ_x1² + σ_x2² + σ_x3²) / 3`` with ``σ_xi`` the σ of arm ``i``'s open
    chain (passive joints frozen), likewise for ``y`` and ``z``.

    Parameters
    ----------
    jac : DeviationJacobians
    sigma : array-like, shape (3 arms, 24)

    Returns
    -------
    ndarray, shape (3,)
        ``(σ_x, σ_y, σ_z)``, mm.
    """
    s = _check_sigma(sigma)
    per_arm = np.einsum("ack,ak->ac", jac.open_chain**2, s**2)     # σ_ci² per arm
    return np.sqrt(per_arm.sum(axis=0)) / 3.0


def variance_weights(jac: DeviationJacobians, sigma_per_width: np.ndarray,
                     model: str = "closed_loop") -> np.ndarray:
    """Weights ``W`` with ``σ_c² = Σ_i W[c, i] t_i²`` (seven items, Table 2).

    Every σ of a deviation parameter is proportional to its item's tolerance
    width ``t_i`` (Eqs. 1–8), so both first-order models give the squared σ of
    each component as a weighted sum of ``t_i²``.

    Parameters
    ----------
    jac : DeviationJacobians
    sigma_per_width : array-like, shape (24,)
        ``σ_k / t_item(k)`` of each arm parameter (same for the three arms).
    model : {"closed_loop", "centroid"}

    Returns
    -------
    ndarray, shape (3, 7)
        Dimensionless weights.
    """
    c = np.asarray(sigma_per_width, dtype=float).reshape(_NP)
    if model == "closed_loop":
        per = np.einsum("cak,k->ck", jac.closed_loop**2, c**2)
    elif model == "centroid":
        per = np.einsum("ack,k->ck", jac.open_chain**2, c**2) / 9.0
    else:
        raise ValueError(f"model: expected 'closed_loop' or 'centroid', got {model!r}")
    w = np.zeros((3, len(ITEMS)))
    np.add.at(w.T, PARAMETER_ITEM, per.T)
    return w


@dataclass(frozen=True)
class MonteCarloSigma:
    """Monte Carlo estimate of the tool-point σ.

    Attributes
    ----------
    sigma : ndarray, shape (3,)
        Sample standard deviations of ``X_E − X_nominal`` per component, mm.
    mean : ndarray, shape (3,)
        Sample mean of ``X_E − X_nominal`` (second-order bias), mm.
    stderr : ndarray, shape (3,)
        Approximate standard error of ``sigma`` (normal theory, ``σ/√(2n)``), mm.
    samples : int
    seed : int
    """

    sigma: np.ndarray
    mean: np.ndarray
    stderr: np.ndarray
    samples: int
    seed: int


def monte_carlo_sigma(geometry: DeltaGeometry, xyz: np.ndarray, sigma: np.ndarray, *,
                      axial_a: float, axial_b: float, samples: int = 100_000, seed: int = 0,
                      chunk: int = 50_000, progress: ProgressCallback | None = None
                      ) -> MonteCarloSigma:
    """σ of the tool point by Monte Carlo of the exact perturbed forward kinematics.

    Draws all 72 deviation parameters as independent normals
    (``np.random.default_rng(seed)``), closes the loop exactly at the nominal
    ``θ`` of the pose and takes the sample statistics of ``X_E``.

    Parameters
    ----------
    geometry : DeltaGeometry
    xyz : array-like, shape (3,)
        Nominal pose, mm.
    sigma : array-like, shape (3, 24)
        Parameter standard deviations (mm, rad).
    axial_a, axial_b : float
        Axial positions of the shaft and bore feature centres, mm.
    samples : int
        Number of samples.
    seed : int
        Seed for ``np.random.default_rng``.
    chunk : int
        Samples per vectorised batch (bounds memory).
    progress : callable, optional
        ``progress(done, total) -> bool``; returning False raises ``Cancelled``.

    Returns
    -------
    MonteCarloSigma
    """
    s = _check_sigma(sigma)
    if samples < 2:
        raise ValueError(f"samples: need at least 2, got {samples}")
    x0 = np.asarray(xyz, dtype=float).reshape(3)
    theta = inverse_kinematics(geometry, x0)
    rng = np.random.default_rng(seed)
    total = np.zeros(3)
    total2 = np.zeros(3)
    done = 0
    while done < samples:
        m = min(chunk, samples - done)
        delta = rng.standard_normal((m, 3, _NP)) * s
        dx = perturbed_forward_kinematics(geometry, theta, delta, axial_a=axial_a,
                                          axial_b=axial_b) - x0
        total += dx.sum(axis=0)
        total2 += (dx**2).sum(axis=0)
        done += m
        report(progress, done, samples)
    mean = total / samples
    var = (total2 - samples * mean**2) / (samples - 1)
    sd = np.sqrt(np.maximum(var, 0.0))
    return MonteCarloSigma(sigma=sd, mean=mean, stderr=sd / np.sqrt(2.0 * samples),
                           samples=int(samples), seed=int(seed))
