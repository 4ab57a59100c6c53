"""Delta (parallel link) robot: the domain model.

A :class:`DeltaRobot` holds the geometry ``L1..L4`` (Fig. 5, Eqs. 9–15 of the
delta paper, Takematsu et al.), the seven toleranced items of Table 2 as GD&T
features (:class:`DeltaFeature`, Eqs. 1–8), survey poses, the allowance ``f_max``
of Eq. 21 and the settings that turn a defective rate ``P_d`` into ``C_Pd``
(:class:`CPdSettings`). The numerics live in the sibling modules
:mod:`~robotol.core.delta.kinematics`, :mod:`~robotol.core.delta.deviation` and
:mod:`~robotol.core.delta.design`.

``DeltaRobot.to_dict()`` / ``DeltaRobot.from_dict(d)`` use plain JSON types;
a delta project file is
``{"format": "robotol-project", "version": 1, "name": ..., "delta": robot.to_dict()}``.

A tolerance is stored as deviations ``(lower, upper)`` in mm; the zone width
``t = upper − lower`` is what Eqs. 1–8 and 20–21 use (the deviations are
assumed centred, ``μ = 0``, per the paper's assumption (1)).

Units: millimetres and radians.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from robotol.core import limits
from robotol.core.delta import gdt
from robotol.core.delta.deviation import ARM_PARAMETERS, ITEM_KINDS, ITEMS, PARAMETER_ITEM
from robotol.core.delta.kinematics import DeltaGeometry, WorkspaceError, inverse_kinematics

__all__ = ["CPdSettings", "DeltaFeature", "DeltaRobot", "DeltaWorkRegion"]


def _finite(name: str, value: object, *, positive: bool = False, allow_zero: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name}: must be a number, got {value!r}")
    try:
        v = float(value)
    except OverflowError:
        raise ValueError(f"{name}: must be a finite number, got a huge integer") from None
    if not math.isfinite(v):
        raise ValueError(f"{name}: must be finite, got {value!r}")
    if positive and not (v > 0 or (allow_zero and v == 0)):
        raise ValueError(f"{name}: must be {'>= 0' if allow_zero else '> 0'}, got {value!r}")
    return v


@dataclass(frozen=True)
class DeltaFeature:
    """One toleranced item of Table 2 as a GD&T feature.

    Attributes
    ----------
    item : str
        One of ``ITEMS`` (``"radial_axis"`` … ``"link2_length"``); its feature kind
        is ``ITEM_KINDS[item]``.
    size : float
        Nominal dimension ``r_i`` of Eq. 20, mm (a diameter for the cylinders,
        spheres and the thrust face; the link length for the two links).
    tolerance : (float, float)
        Deviations ``(lower, upper)``, mm; the zone width is ``upper − lower > 0``.
    length : float, optional
        Cylinder: feature length ``L`` (Eq. 6). Plane: face length ``L1`` (Eq. 2). mm.
    width : float, optional
        Plane: face width ``L2`` (Eq. 2). mm.
    axial_offset : float, optional
        Cylinders ``a`` and ``b``: position of the feature centre along the motor
        axis, measured from the arm plane, mm.
    """

    item: str
    size: float
    tolerance: tuple[float, float]
    length: float | None = None
    width: float | None = None
    axial_offset: float | None = None

    def __post_init__(self) -> None:
        if self.item not in ITEMS:
            raise ValueError(f"item: unknown toleranced item {self.item!r}; expected one of "
                             f"{ITEMS}")
        pre = f"features.{self.item}"
        object.__setattr__(self, "size", _finite(f"{pre}.size", self.size, positive=True))
        tol = tuple(self.tolerance)
        if len(tol) != 2:
            raise ValueError(f"{pre}.tolerance: expected (lower, upper), got {self.tolerance!r}")
        lo = _finite(f"{pre}.tolerance", tol[0])
        hi = _finite(f"{pre}.tolerance", tol[1])
        if not hi > lo:
            raise ValueError(f"{pre}.tolerance: upper must exceed lower, got ({lo}, {hi})")
        object.__setattr__(self, "tolerance", (lo, hi))
        kind = ITEM_KINDS[self.item]
        need_len = kind in ("cylinder", "plane")
        for name, needed in (("length", need_len), ("width", kind == "plane"),
                             ("axial_offset", kind == "cylinder")):
            v = getattr(self, name)
            if needed and v is None:
                raise ValueError(f"{pre}.{name}: required for a {kind} feature")
            if v is not None:
                positive = name != "axial_offset"
                object.__setattr__(self, name, _finite(f"{pre}.{name}", v, positive=positive))

    @property
    def kind(self) -> str:
        """Feature kind: ``"plane"``, ``"cylinder"``, ``"sphere"`` or ``"dimensional"``."""
        return ITEM_KINDS[self.item]

    @property
    def width_t(self) -> float:
        """Zone width ``t = upper − lower``, mm."""
        return self.tolerance[1] - self.tolerance[0]

    def to_dict(self) -> dict[str, object]:
        """Plain-JSON form (the item id is the key in the robot's ``features``)."""
        d: dict[str, object] = {"size": self.size, "tolerance": list(self.tolerance)}
        for name in ("length", "width", "axial_offset"):
            v = getattr(self, name)
            if v is not None:
                d[name] = v
        return d


@dataclass(frozen=True)
class CPdSettings:
    """How ``C_Pd`` is obtained from the defective rate (Eqs. 1, 5).

    Attributes
    ----------
    pd : float
        Defective rate ``P_d`` in (0, 1); the paper uses 0.0027.
    zones : tuple of (kind, zone model)
        Zone model per feature kind; kinds not listed use ``gdt.DEFAULT_ZONE``.
    """

    pd: float = 0.0027
    zones: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        pd = _finite("cpd.pd", self.pd)
        if not 0 < pd < 1:
            raise ValueError(f"cpd.pd: defective rate must lie in (0, 1), got {pd}")
        object.__setattr__(self, "pd", pd)
        zones = tuple(sorted((str(k), str(z)) for k, z in dict(self.zones).items()))
        for k, z in zones:
            if k not in gdt.ZONE_MODELS:
                raise ValueError(f"cpd.zones: unknown feature kind {k!r}")
            if z not in gdt.ZONE_MODELS[k]:
                raise ValueError(f"cpd.zones.{k}: unknown zone model {z!r}; expected one of "
                                 f"{tuple(gdt.ZONE_MODELS[k])}")
        object.__setattr__(self, "zones", zones)

    def zone(self, kind: str) -> str:
        """Zone model name used for ``kind``."""
        return dict(self.zones).get(kind, gdt.DEFAULT_ZONE[kind])

    def value(self, kind: str) -> float:
        """``C_Pd`` of a feature kind, computed by :func:`robotol.core.delta.gdt.cpd`."""
        return _cached_cpd(kind, self.pd, self.zone(kind))


_CPD_CACHE: dict[tuple[str, float, str], float] = {}


def _cached_cpd(kind: str, pd: float, zone: str) -> float:
    key = (kind, pd, zone)
    if key not in _CPD_CACHE:
        _CPD_CACHE[key] = gdt.cpd(kind, pd, zone=zone)
    return _CPD_CACHE[key]


_DEFAULT_THETA_LIMITS = (-math.pi / 3, math.pi / 2)


@dataclass(frozen=True)
class DeltaWorkRegion:
    """The region the delta robot must meet ``f <= f_max`` over (issue 16 item 2).

    The region is the workspace reachable within ``DeltaRobot.theta_limits``,
    cut by an optional cylinder about the z axis.

    Attributes
    ----------
    radius : float, optional
        Radius of the cylinder, mm (None: no radial limit beyond the workspace).
    z_range : (float, float), optional
        Heights ``(low, high)`` of the cylinder, mm (None: the workspace's).
    """

    radius: float | None = None
    z_range: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.radius is not None:
            object.__setattr__(self, "radius", _finite("work_region.radius", self.radius, positive=True))
        if self.z_range is not None:
            z = tuple(self.z_range)
            if len(z) != 2:
                raise ValueError(f"work_region.z_range: expected (low, high), got {self.z_range!r}")
            lo, hi = (_finite("work_region.z_range", v) for v in z)
            if not lo < hi:
                raise ValueError(f"work_region.z_range: low must be below high, got ({lo}, {hi})")
            object.__setattr__(self, "z_range", (lo, hi))

    def to_dict(self) -> dict[str, object]:
        """Plain JSON: ``{"radius": mm or null, "z_range": [low, high] or null}``."""
        return {"radius": self.radius, "z_range": None if self.z_range is None else list(self.z_range)}

    @classmethod
    def from_dict(cls, d: object) -> DeltaWorkRegion:
        """The region of :meth:`to_dict`'s form; raises ValueError naming the field."""
        if not isinstance(d, Mapping):
            raise ValueError("delta.work_region: expected an object {\"radius\", \"z_range\"}")
        unknown = set(d) - {"radius", "z_range"}
        if unknown:
            raise ValueError(f"delta.work_region: unknown keys {sorted(unknown)}")
        z = d.get("z_range")
        if z is not None and not isinstance(z, (list, tuple)):
            raise ValueError("delta.work_region.z_range: expected a pair (low, high)")
        return cls(radius=d.get("radius"), z_range=None if z is None else tuple(z))

    def contains(self, xyz: np.ndarray) -> np.ndarray:
        """Whether each point, shape (..., 3) mm, lies in the cylinder (the workspace test is apart)."""
        p = np.asarray(xyz, dtype=float)
        ok = np.ones(p.shape[:-1], dtype=bool)
        if self.radius is not None:
            ok &= np.hypot(p[..., 0], p[..., 1]) <= self.radius
        if self.z_range is not None:
            ok &= (p[..., 2] >= self.z_range[0]) & (p[..., 2] <= self.z_range[1])
        return ok


@dataclass(frozen=True)
class DeltaRobot:
    """A delta robot with its toleranced items, survey poses and design settings.

    Attributes
    ----------
    name : str
    L1, L2, L3, L4 : float
        Base radius, active link, passive link, platform radius (Fig. 5), mm.
    features : tuple of DeltaFeature
        The seven items of Table 2, in ``ITEMS`` order.
    poses : tuple of (x, y, z)
        Survey poses of the tool centre point, mm; each must be in the workspace.
    f_max : float
        Allowance on ``f = |σ_XE|`` (Eq. 21), mm; default 0.05.
    cpd : CPdSettings
        Defective rate and zone models for ``C_Pd``.
    theta_limits : (float, float)
        Range of the active angles, rad; defines the workspace with the geometry.
    t_bounds : (float, float)
        Smallest and largest tolerance width the design may choose, mm.
    model : {"closed_loop", "centroid"}
        σ model the design constrains (the check reports both).
    description : str
        Free text (for the sample: what real robot it is sized like).
    work_region : DeltaWorkRegion, optional
        Where ``f <= f_max`` must hold in workspace scope (None: no region given; the
        scope is then the survey poses unless asked, and the θ-limited workspace).
    """

    name: str
    L1: float
    L2: float
    L3: float
    L4: float
    features: tuple[DeltaFeature, ...]
    poses: tuple[tuple[float, float, float], ...]
    f_max: float = 0.05
    cpd: CPdSettings = field(default_factory=CPdSettings)
    theta_limits: tuple[float, float] = _DEFAULT_THETA_LIMITS
    t_bounds: tuple[float, float] = (0.001, 0.5)
    model: str = "closed_loop"
    description: str = ""
    work_region: DeltaWorkRegion | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise ValueError(f"name: must be a non-empty string, got {self.name!r}")
        geom = DeltaGeometry(self.L1, self.L2, self.L3, self.L4)   # validates L1..L4
        for n in ("L1", "L2", "L3", "L4"):
            object.__setattr__(self, n, getattr(geom, n))
        feats = tuple(self.features)
        if tuple(getattr(f, "item", None) for f in feats) != ITEMS:
            raise ValueError(f"features: expected the seven items {ITEMS} in that order, got "
                             f"{tuple(getattr(f, 'item', f) for f in feats)}")
        for f, length in ((feats[5], self.L2), (feats[6], self.L3)):
            if abs(f.size - length) > 1e-9 * length:
                raise ValueError(f"features.{f.item}.size: must equal the link length "
                                 f"{length} mm, got {f.size}")
        object.__setattr__(self, "features", feats)
        object.__setattr__(self, "f_max", _finite("f_max", self.f_max, positive=True))
        if not isinstance(self.cpd, CPdSettings):
            raise ValueError(f"cpd: expected CPdSettings, got {type(self.cpd).__name__}")
        lim = tuple(self.theta_limits)
        if len(lim) != 2:
            raise ValueError(f"theta_limits: expected (low, high), got {self.theta_limits!r}")
        lo, hi = (_finite("theta_limits", v) for v in lim)
        if not lo < hi:
            raise ValueError(f"theta_limits: low must be below high, got ({lo}, {hi})")
        object.__setattr__(self, "theta_limits", (lo, hi))
        tb = tuple(self.t_bounds)
        if len(tb) != 2:
            raise ValueError(f"t_bounds: expected (min, max), got {self.t_bounds!r}")
        tlo, thi = (_finite("t_bounds", v, positive=True) for v in tb)
        if not tlo < thi:
            raise ValueError(f"t_bounds: min must be below max, got ({tlo}, {thi})")
        object.__setattr__(self, "t_bounds", (tlo, thi))
        if self.model not in ("closed_loop", "centroid"):
            raise ValueError(f"model: expected 'closed_loop' or 'centroid', got {self.model!r}")
        if not isinstance(self.description, str):
            raise ValueError("description: must be a string")
        if self.work_region is not None and not isinstance(self.work_region, DeltaWorkRegion):
            raise ValueError(f"work_region: expected DeltaWorkRegion, got {type(self.work_region).__name__}")
        poses = []
        for k, pose in enumerate(self.poses):
            p = tuple(pose)
            if len(p) != 3:
                raise ValueError(f"poses[{k}]: expected (x, y, z), got {pose!r}")
            poses.append(tuple(_finite(f"poses[{k}]", v) for v in p))
        if not poses:
            raise ValueError("poses: at least one survey pose is required")
        for k, p in enumerate(poses):
            try:
                inverse_kinematics(geom, np.array(p), self.theta_limits)
            except WorkspaceError as exc:
                raise ValueError(f"poses[{k}]: {exc}") from None
        object.__setattr__(self, "poses", tuple(poses))

    # ---- Public API

    @property
    def geometry(self) -> DeltaGeometry:
        """The nominal geometry ``L1..L4``."""
        return DeltaGeometry(self.L1, self.L2, self.L3, self.L4)

    @property
    def axial_a(self) -> float:
        """Axial offset of the shaft feature ``a``, mm."""
        return float(self.features[0].axial_offset)  # type: ignore[arg-type]

    @property
    def axial_b(self) -> float:
        """Axial offset of the bore feature ``b``, mm."""
        return float(self.features[1].axial_offset)  # type: ignore[arg-type]

    @property
    def poses_array(self) -> np.ndarray:
        """Survey poses, shape (n, 3), mm."""
        return np.array(self.poses, dtype=float)

    @property
    def widths(self) -> np.ndarray:
        """Tolerance widths ``t_1..t_7``, shape (7,), mm."""
        return np.array([f.width_t for f in self.features])

    @property
    def sizes(self) -> np.ndarray:
        """Nominal dimensions ``r_1..r_7`` of Eq. 20, shape (7,), mm."""
        return np.array([f.size for f in self.features])

    @property
    def tolerances(self) -> dict[str, tuple[float, float]]:
        """Item id → ``(lower, upper)`` deviations, mm."""
        return {f.item: f.tolerance for f in self.features}

    def c_pd(self) -> dict[str, float]:
        """``C_Pd`` of each item (computed from ``cpd.pd`` and the zone models)."""
        return {f.item: self.cpd.value(f.kind) for f in self.features}

    def sigma_per_width(self) -> np.ndarray:
        """``σ_k / t_item(k)`` of the 24 arm parameters (Eqs. 1, 3, 6, 7, 8), shape (24,).

        Positions in mm per mm of tolerance, orientations in rad per mm.
        """
        out = np.zeros(len(ARM_PARAMETERS))
        for k, name in enumerate(ARM_PARAMETERS):
            f = self.features[PARAMETER_ITEM[k]]
            par = name.split("_", 1)[1] if "_" in name else "d"
            sig = gdt.deviation_sigmas(f.kind, 1.0, self.cpd.value(f.kind), length=f.length,
                                       width=f.width)
            out[k] = sig[par]
        return out

    def parameter_sigmas(self, widths: Sequence[float] | np.ndarray | None = None) -> np.ndarray:
        """Standard deviations of the 72 deviation parameters, shape (3, 24), mm or rad.

        Parameters
        ----------
        widths : array-like, shape (7,), optional
            Tolerance widths to use instead of the stored ones, mm.
        """
        t = self.widths if widths is None else np.asarray(widths, dtype=float).reshape(7)
        row = self.sigma_per_width() * t[PARAMETER_ITEM]
        return np.tile(row, (3, 1))

    def with_tolerances(self, tolerances: Mapping[str, Sequence[float]] | Sequence[float]
                        | np.ndarray) -> DeltaRobot:
        """A copy with new tolerances.

        Parameters
        ----------
        tolerances : mapping or array-like, shape (7,)
            Item id → ``(lower, upper)``, or seven widths ``t_i`` (stored as ``±t/2``).
        """
        new: dict[str, tuple[float, float]]
        if isinstance(tolerances, Mapping):
            new = {k: (float(lo), float(hi)) for k, (lo, hi) in tolerances.items()}
            unknown = set(new) - set(ITEMS)
            if unknown:
                raise ValueError(f"tolerances: unknown items {sorted(unknown)}")
        else:
            t = np.asarray(tolerances, dtype=float).reshape(7)
            new = {item: (-w / 2, w / 2) for item, w in zip(ITEMS, t.tolist(), strict=True)}
        feats = tuple(replace(f, tolerance=new.get(f.item, f.tolerance)) for f in self.features)
        return replace(self, features=feats)

    def to_dict(self) -> dict[str, object]:
        """Plain-JSON form, inverse of :meth:`from_dict`."""
        doc: dict[str, object] = {
            "name": self.name,
            "description": self.description,
            "units": {"length": "mm", "angle": "rad"},
            "geometry": {"L1": self.L1, "L2": self.L2, "L3": self.L3, "L4": self.L4},
            "theta_limits": list(self.theta_limits),
            "features": {f.item: f.to_dict() for f in self.features},
            "poses": [list(p) for p in self.poses],
            "f_max": self.f_max,
            "cpd": {"pd": self.cpd.pd, "zones": dict(self.cpd.zones)},
            "t_bounds": list(self.t_bounds),
            "model": self.model,
        }
        if self.work_region is not None:
            doc["work_region"] = self.work_region.to_dict()
        return doc

    @classmethod
    def from_dict(cls, d: object) -> DeltaRobot:
        """Build a robot from :meth:`to_dict` output; raises ValueError naming the field.

        ``d`` is any parsed JSON value; one that is not an object is refused (ValueError) too.
        """
        if not isinstance(d, Mapping):
            raise ValueError(f"delta: expected an object, got {type(d).__name__}")
        try:
            geom = d["geometry"]
            feats_d = d["features"]
        except KeyError as exc:
            raise ValueError(f"delta.{exc.args[0]}: missing") from None
        if not isinstance(feats_d, Mapping):
            raise ValueError("delta.features: expected an object keyed by item id")
        missing = [i for i in ITEMS if i not in feats_d]
        extra = [k for k in feats_d if k not in ITEMS]
        if missing or extra:
            raise ValueError(f"delta.features: missing {missing}, unknown {extra}")
        feats = []
        for item in ITEMS:
            fd = feats_d[item]
            if not isinstance(fd, Mapping):
                raise ValueError(f"delta.features.{item}: expected an object, got {type(fd).__name__}")
            try:
                feats.append(DeltaFeature(
                    item=item, size=fd["size"], tolerance=tuple(fd["tolerance"]),
                    length=fd.get("length"), width=fd.get("width"),
                    axial_offset=fd.get("axial_offset")))
            except KeyError as exc:
                raise ValueError(f"delta.features.{item}.{exc.args[0]}: missing") from None
        cpd_d = d.get("cpd", {})
        if not isinstance(cpd_d, Mapping) or not isinstance(cpd_d.get("zones", {}), Mapping):
            raise ValueError("delta.cpd: expected an object {\"pd\": rate, \"zones\": {kind: model}}")
        if not isinstance(geom, Mapping):
            raise ValueError("delta.geometry: expected an object with L1..L4")
        poses = d.get("poses", ())
        if not isinstance(poses, (list, tuple)) or not all(isinstance(p, (list, tuple)) for p in poses):
            raise ValueError("delta.poses: expected a list of (x, y, z) points")
        if len(poses) > limits.MAX_POSES:
            raise ValueError(f"delta.poses: {len(poses):,} poses, at most {limits.MAX_POSES:,}")
        kwargs: dict[str, Any] = {}
        for key in ("f_max", "model", "description"):
            if key in d:
                kwargs[key] = d[key]
        if d.get("work_region") is not None:
            kwargs["work_region"] = DeltaWorkRegion.from_dict(d["work_region"])
        for key in ("theta_limits", "t_bounds"):
            if key in d:
                if not isinstance(d[key], (list, tuple)):
                    raise ValueError(f"delta.{key}: expected a pair (low, high)")
                kwargs[key] = tuple(d[key])
        try:
            return cls(
                name=d.get("name", ""), L1=geom["L1"], L2=geom["L2"], L3=geom["L3"],
                L4=geom["L4"], features=tuple(feats),
                poses=tuple(tuple(p) for p in d.get("poses", ())),
                cpd=CPdSettings(pd=cpd_d.get("pd", 0.0027), zones=tuple(
                    dict(cpd_d.get("zones", {})).items())),
                **kwargs)
        except KeyError as exc:
            raise ValueError(f"delta.geometry.{exc.args[0]}: missing") from None
        except TypeError as exc:
            raise ValueError(f"delta: {exc}") from None
