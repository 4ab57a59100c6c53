"""How toleranced parameters vary over a production run: the statistical-tolerancing settings.

A tolerance ``[lower, upper]`` is a band; a production process puts each part's
deviation somewhere in (or, for a normal process, occasionally beyond) it. The
statistical view of issue 28 models every toleranced parameter as an independent
random deviation ``δ = centre + half_width · u`` with ``u`` a *standardised* deviation
(the band is ``u ∈ [-1, 1]``) drawn from one of three laws:

* ``normal``: ``u ~ N(shift, (1/sigmas)²)``: the band is ± ``sigmas`` σ around its middle
  (``sigmas = 3`` by default, i.e. process capability Cp = sigmas / 3 = 1), and ``shift`` moves
  the mean by that fraction of the half-width (Cpk = Cp · (1 − |shift|)). The normal is **not**
  truncated at the band: a process without 100 % inspection does make parts outside it, which is
  the conservative reading (rejecting them could only raise the yield);
* ``uniform``: ``u ~ U(-1, 1)`` (anything in the band equally likely: the most pessimistic
  bounded law of a given band's width for sums of many terms);
* ``triangular``: ``u ~ Tri(-1, 0, 1)`` (mode at the middle; the sum of two uniforms).

Correlations are out of scope: every parameter varies independently of every other.
:class:`StatisticalSettings` holds one law for the link parameters (``theta``, ``d``, ``a``,
``alpha``, ``beta``), one for the joints (``q``, i.e. the joint zero/encoder error) and
optional overrides per parameter id, and the project's yield target (None: allocate for the
worst case, the papers' procedure). Pure data, no numerics beyond the moments.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType

#: The laws a toleranced parameter may follow.
SHAPES = ("normal", "uniform", "triangular")
#: The default number of σ per half-width of a normal law (Cp = 1).
DEFAULT_SIGMAS = 3.0
_PARAM_ID = re.compile(r"^(theta|d|a|alpha|beta|q)([1-9][0-9]*)$")


def _number(value: object, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{what} must be a finite number, got {str(value)[:40]!r}")
    return float(value)


@dataclass(frozen=True)
class ToleranceDistribution:
    """The law of one toleranced parameter's standardised deviation ``u`` (band = [-1, 1]).

    Parameters
    ----------
    shape : {"normal", "uniform", "triangular"}
    sigmas : float
        Normal only: the half-width in σ (k of "band = ±k σ"); 0.5 ≤ sigmas ≤ 12.
    shift : float
        Normal only: the mean's offset from the band's middle as a fraction of the
        half-width, −1 < shift < 1 (0: centred).
    """

    shape: str = "normal"
    sigmas: float = DEFAULT_SIGMAS
    shift: float = 0.0

    def __post_init__(self) -> None:
        if self.shape not in SHAPES:
            raise ValueError(f"distribution must be one of {', '.join(SHAPES)}, got {str(self.shape)[:40]!r}")
        sigmas = _number(self.sigmas, "sigmas (half-width in σ)")
        shift = _number(self.shift, "mean shift (fraction of the half-width)")
        if not 0.5 <= sigmas <= 12.0:
            raise ValueError(f"sigmas (half-width in σ) must be between 0.5 and 12, got {sigmas:g}")
        if not -1.0 < shift < 1.0:
            raise ValueError(f"mean shift must be between -1 and 1 half-widths, got {shift:g}")
        if self.shape != "normal" and (sigmas != DEFAULT_SIGMAS or shift != 0.0):
            raise ValueError(f"sigmas and a mean shift apply to the normal law only, not to {self.shape}")
        object.__setattr__(self, "sigmas", sigmas)
        object.__setattr__(self, "shift", shift)

    @classmethod
    def from_capability(cls, cp: float, cpk: float | None = None, *,
                        high_side: bool = True) -> ToleranceDistribution:
        """A normal law of process capability ``cp`` (= sigmas/3) and ``cpk`` (default = cp).

        ``Cpk = Cp · (1 − |shift|)``; the mean moves towards the upper limit unless
        ``high_side`` is False.
        """
        cp = _number(cp, "Cp")
        cpk = cp if cpk is None else _number(cpk, "Cpk")
        if cp <= 0 or not 0 < cpk <= cp:
            raise ValueError(f"need Cp > 0 and 0 < Cpk <= Cp, got Cp {cp:g}, Cpk {cpk:g}")
        shift = 1.0 - cpk / cp
        return cls("normal", sigmas=3.0 * cp, shift=shift if high_side else -shift)

    @property
    def cp(self) -> float | None:
        """Process capability Cp = band / 6σ (normal only, else None)."""
        return self.sigmas / 3.0 if self.shape == "normal" else None

    @property
    def cpk(self) -> float | None:
        """Cpk = Cp · (1 − |shift|) (normal only, else None)."""
        return None if self.cp is None else self.cp * (1.0 - abs(self.shift))

    @property
    def mean(self) -> float:
        """Mean of ``u`` (half-widths)."""
        return self.shift

    @property
    def variance(self) -> float:
        """Variance of ``u`` (half-widths²): 1/sigmas², 1/3 (uniform), 1/6 (triangular)."""
        return {"normal": 1.0 / self.sigmas**2, "uniform": 1.0 / 3.0, "triangular": 1.0 / 6.0}[self.shape]

    @property
    def fourth_cumulant(self) -> float:
        """κ4 of ``u`` (half-widths⁴): 0 (normal), −2/15 (uniform), −1/60 (triangular)."""
        return {"normal": 0.0, "uniform": -2.0 / 15.0, "triangular": -1.0 / 60.0}[self.shape]

    def label(self) -> str:
        """``"normal ±3σ"``, ``"normal ±4σ, shift +0.2"``, ``"uniform"``."""
        if self.shape != "normal":
            return self.shape
        text = f"normal ±{self.sigmas:g}σ"
        return text if self.shift == 0 else f"{text}, mean shift {self.shift:+g}·half-width"

    def to_text(self) -> str:
        """The workbook's cell text: ``"uniform"``, ``"normal k=3"``, ``"normal k=4 shift=0.25"``."""
        if self.shape != "normal":
            return self.shape
        text = f"normal k={self.sigmas!r}"
        return text if self.shift == 0 else f"{text} shift={self.shift!r}"

    @classmethod
    def from_text(cls, text: str) -> ToleranceDistribution:
        """The law of a cell text (:meth:`to_text`); a ValueError says what is expected."""
        match = re.fullmatch(r"\s*(normal|uniform|triangular)\s*(?:k\s*=\s*([-+0-9.eE]+))?\s*"
                             r"(?:shift\s*=\s*([-+0-9.eE]+))?\s*", str(text).lower())
        if match is None:
            raise ValueError(f"expected a law such as 'normal k=3', 'normal k=4 shift=0.2', 'uniform' or "
                             f"'triangular', got {str(text)[:40]!r}")
        shape, sigmas, shift = match.groups()
        try:
            return cls(shape, float(sigmas) if sigmas else DEFAULT_SIGMAS, float(shift) if shift else 0.0)
        except ValueError as exc:
            raise ValueError(f"{exc} (in {str(text)[:40]!r})") from None

    def to_dict(self) -> dict[str, object]:
        """``{"shape": ..., "sigmas": ..., "shift": ...}`` (the normal's fields only for a normal)."""
        if self.shape != "normal":
            return {"shape": self.shape}
        doc: dict[str, object] = {"shape": "normal", "sigmas": self.sigmas}
        if self.shift:
            doc["shift"] = self.shift
        return doc

    @classmethod
    def from_dict(cls, doc: object, where: str) -> ToleranceDistribution:
        """The law of a project-file object; a ValueError names ``where``."""
        if isinstance(doc, str):
            doc = {"shape": doc}
        if not isinstance(doc, dict):
            raise ValueError(f"{where}: must be an object like {{\"shape\": \"normal\", \"sigmas\": 3}}")
        unknown = sorted(set(doc) - {"shape", "sigmas", "shift"})
        if unknown:
            raise ValueError(f"{where}: unknown field(s) {', '.join(map(str, unknown))[:200]}")
        try:
            return cls(doc.get("shape", "normal"), doc.get("sigmas", DEFAULT_SIGMAS), doc.get("shift", 0.0))
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None


NORMAL_3_SIGMA = ToleranceDistribution()


def parameter_kind(param_id: str) -> str:
    """``"joint"`` for a joint variable ``q<i>``, ``"link"`` for every other parameter."""
    return "joint" if param_id.startswith("q") else "link"


@dataclass(frozen=True)
class StatisticalSettings:
    """The project's statistical-tolerancing settings (issue 28).

    Parameters
    ----------
    link, joint : ToleranceDistribution
        The law of every link parameter and of every joint variable.
    parameters : mapping param id -> ToleranceDistribution
        Overrides for single parameters (``{"d1": uniform}``).
    target : float or None
        The yield the allocation aims at, 0.5 ≤ target < 1 (None: the worst case).
    """

    link: ToleranceDistribution = NORMAL_3_SIGMA
    joint: ToleranceDistribution = NORMAL_3_SIGMA
    parameters: Mapping[str, ToleranceDistribution] = field(default_factory=dict)
    target: float | None = None

    def __post_init__(self) -> None:
        for name in ("link", "joint"):
            if not isinstance(getattr(self, name), ToleranceDistribution):
                raise ValueError(f"statistics: {name} must be a ToleranceDistribution")
        if not isinstance(self.parameters, Mapping):
            raise ValueError("statistics: parameters must map parameter ids to distributions")
        checked: dict[str, ToleranceDistribution] = {}
        for key, value in self.parameters.items():
            if not isinstance(key, str) or _PARAM_ID.match(key) is None:
                raise ValueError(f"statistics: {str(key)[:40]!r} is not a parameter id such as 'd1' or 'q3'")
            if not isinstance(value, ToleranceDistribution):
                raise ValueError(f"statistics: the distribution of {key} must be a ToleranceDistribution")
            checked[key] = value
        object.__setattr__(self, "parameters", MappingProxyType(checked))
        if self.target is not None:
            target = _number(self.target, "yield target")
            if not 0.5 <= target < 1.0:
                raise ValueError(f"yield target must be at least 0.5 and below 1, got {target:g}")
            object.__setattr__(self, "target", target)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, StatisticalSettings):
            return NotImplemented
        return (self.link, self.joint, dict(self.parameters), self.target) == \
            (other.link, other.joint, dict(other.parameters), other.target)

    def __hash__(self) -> int:
        return hash((self.link, self.joint, tuple(sorted(self.parameters.items())), self.target))

    def of(self, param_id: str) -> ToleranceDistribution:
        """The law of ``param_id``: its override, else its kind's."""
        if param_id in self.parameters:
            return self.parameters[param_id]
        return self.joint if parameter_kind(param_id) == "joint" else self.link

    def with_everywhere(self, distribution: ToleranceDistribution) -> StatisticalSettings:
        """These settings with ``distribution`` for every kind and no per-parameter override."""
        return replace(self, link=distribution, joint=distribution, parameters={})

    @property
    def is_default(self) -> bool:
        """True for the defaults (a project file then leaves the section out)."""
        return self == StatisticalSettings()

    def label(self) -> str:
        """``"links normal ±3σ, joints normal ±3σ"`` plus the overrides."""
        text = self.link.label() if self.link == self.joint else \
            f"links {self.link.label()}, joints {self.joint.label()}"
        if self.parameters:
            text += "; " + ", ".join(f"{k} {v.label()}" for k, v in self.parameters.items())
        return text

    def to_dict(self) -> dict[str, object]:
        """The project file's ``"statistics"`` object."""
        doc: dict[str, object] = {"link": self.link.to_dict(), "joint": self.joint.to_dict()}
        if self.parameters:
            doc["parameters"] = {k: v.to_dict() for k, v in self.parameters.items()}
        if self.target is not None:
            doc["target"] = self.target
        return doc

    @classmethod
    def from_dict(cls, doc: object) -> StatisticalSettings:
        """The settings of a project file's ``"statistics"`` object (ValueError naming the field)."""
        if not isinstance(doc, dict):
            raise ValueError("\"statistics\" must be an object")
        unknown = sorted(set(doc) - {"link", "joint", "parameters", "target"})
        if unknown:
            raise ValueError(f"\"statistics\": unknown setting(s) {', '.join(map(str, unknown))[:200]}")
        overrides = doc.get("parameters", {})
        if not isinstance(overrides, dict):
            raise ValueError("\"statistics\".\"parameters\" must be an object of parameter id -> law")
        try:
            return cls(
                link=ToleranceDistribution.from_dict(doc.get("link", {}), "\"statistics\".\"link\""),
                joint=ToleranceDistribution.from_dict(doc.get("joint", {}), "\"statistics\".\"joint\""),
                parameters={k: ToleranceDistribution.from_dict(v, f"\"statistics\".\"parameters\".{k}")
                            for k, v in overrides.items()},
                target=doc.get("target"))
        except ValueError as exc:
            text = str(exc)
            prefix = "" if text.startswith("\"statistics\"") else "\"statistics\": "
            raise ValueError(prefix + text) from None
