"""Same structure and similarity of two serial robots (serial paper §IV.I–II, Eqs. 8–9).

Two robots share one *structure* when they have the same joints, D-H
convention, twists and offsets, frame orientations, and the same set of
non-zero lengths with the same signs. They are *similar* when, besides, every
length of the sample is ``k`` times the target's (Eq. 8); ``k_r = r_A / r_B``
is the accuracy ratio (Eq. 9). :mod:`robotol.core.similarity.transfer` picks Problem 1,
2 or 3 from these.

Units: mm and rad.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType

from robotol.core.errors import RoboTolError
from robotol.core.model import SerialRobot, parse_parameter_id

#: Relative tolerance within which dimensional ratios count as equal (and k = k_r).
DEFAULT_RATIO_TOLERANCE = 1e-3
#: Angles closer than this count as equal (rad).
ANGLE_TOLERANCE = 1e-9


class StructureMismatch(RoboTolError):
    """Sample and target robots do not share one kinematic structure."""

    def __init__(self, sample: str, target: str, differences: Sequence[str]) -> None:
        self.differences = tuple(differences)
        super().__init__(
            f"robots {sample!r} and {target!r} do not have the same structure: "
            + "; ".join(self.differences)
        )


# ---- Classification (Eqs. 8–9)


@dataclass(frozen=True)
class Classification:
    """How a target robot relates to a sample robot of the same structure.

    Attributes
    ----------
    similar : bool
        Every dimensional ratio equals ``k`` within ``rtol`` (Eq. 8).
    k : float
        Dimensional ratio sample/target: the geometric mean of ``ratios``.
    ratios : mapping str -> float
        Ratio sample/target of every non-zero length, by parameter id (``"d1"``,
        ``"a2"``) or ``"tool_x"``, ``"base_z"``, ``"flange_y"``.
    differences : tuple of str
        Why the robots are not similar (empty when they are).
    rtol : float
        The relative tolerance used.
    """

    similar: bool
    k: float
    ratios: Mapping[str, float]
    differences: tuple[str, ...] = ()
    rtol: float = DEFAULT_RATIO_TOLERANCE

    def __post_init__(self) -> None:
        object.__setattr__(self, "ratios", MappingProxyType(dict(self.ratios)))

    @property
    def spread(self) -> float:
        """``max(ratios) / min(ratios) - 1``."""
        values = list(self.ratios.values())
        return max(values) / min(values) - 1.0

    def to_dict(self) -> dict[str, object]:
        """Plain data (JSON types) of the classification."""
        return {"similar": self.similar, "k": self.k, "ratios": dict(self.ratios),
                "spread": self.spread, "rtol": self.rtol, "differences": list(self.differences)}


def _angle_text(value: float) -> str:
    return f"{math.degrees(value):.6g}°"


def _same_angle(a: float, b: float) -> bool:
    return abs(math.remainder(a - b, 2.0 * math.pi)) <= ANGLE_TOLERANCE


def _frame_lengths(robot: SerialRobot) -> dict[str, float]:
    """Lengths outside the D-H table: tool point and base/flange translations, mm."""
    lengths = {f"tool_{axis}": v for axis, v in zip("xyz", robot.tool, strict=True)}
    for attr in ("base", "flange"):
        matrix = getattr(robot, attr)
        if matrix is not None:
            for axis, row in zip("xyz", matrix[:3], strict=True):
                lengths[f"{attr}_{axis}"] = row[3]
    return lengths


def _frame_rotation(matrix: tuple[tuple[float, ...], ...] | None) -> tuple[float, ...]:
    if matrix is None:
        return (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    return tuple(matrix[i][j] for i in range(3) for j in range(3))


def _lengths(robot: SerialRobot) -> dict[str, float]:
    """Every length of the structure: ``d``/``a`` of each row, then the frame lengths, mm."""
    lengths = {f"{name}{i}": getattr(joint, name)
               for i, joint in enumerate(robot.joints, start=1) for name in ("d", "a")}
    lengths.update(_frame_lengths(robot))
    return lengths


def structure_differences(sample_robot: SerialRobot, target_robot: SerialRobot) -> list[str]:
    """What keeps two robots from sharing one structure (empty list: same structure).

    Same structure means: the same number of joints, joint types, D-H
    convention, twists α, offsets θ and β, base/flange orientations, and the
    same set of non-zero lengths with the same signs (``d``, ``a``, the tool
    point, base/flange translations).
    """
    a, b = sample_robot, target_robot
    if a.dof != b.dof:
        return [f"joint count {a.dof} vs {b.dof}"]
    out = []
    if a.convention != b.convention:
        out.append(f"convention {a.convention} vs {b.convention}")
    for number, (ja, jb) in enumerate(zip(a.joints, b.joints, strict=True), start=1):
        if ja.joint_type != jb.joint_type:
            out.append(f"joint {number}: type {ja.joint_type} vs {jb.joint_type}")
        for name in ("alpha", "theta", "beta"):
            va, vb = getattr(ja, name), getattr(jb, name)
            if not _same_angle(va, vb):
                out.append(f"joint {number}: {name} {_angle_text(va)} vs {_angle_text(vb)}")
    for attr in ("base", "flange"):
        ra, rb = _frame_rotation(getattr(a, attr)), _frame_rotation(getattr(b, attr))
        if any(abs(x - y) > ANGLE_TOLERANCE for x, y in zip(ra, rb, strict=True)):
            out.append(f"{attr} orientation differs")
    la, lb = _lengths(a), _lengths(b)
    for key in la.keys() | lb.keys():
        va, vb = la.get(key, 0.0), lb.get(key, 0.0)
        where = _length_label(key)
        if (va == 0.0) != (vb == 0.0):
            out.append(f"{where} {va:g} vs {vb:g} mm (zero in one robot only)")
        elif va * vb < 0.0:
            out.append(f"{where} {va:g} vs {vb:g} mm (opposite signs)")
    return sorted(out, key=_difference_order)


def _length_label(key: str) -> str:
    if "_" in key:
        return key.replace("_", " ")
    name, index = parse_parameter_id(key)
    return f"joint {index + 1}: {name}"


def _difference_order(text: str) -> tuple[int, int, str]:
    if text.startswith("joint ") and text[6:7].isdigit():
        return (1, int(text[6:].split(":")[0]), text)
    return (0 if not text.startswith(("tool", "base", "flange")) else 2, 0, text)


def classify(
    sample_robot: SerialRobot, target_robot: SerialRobot, *, rtol: float = DEFAULT_RATIO_TOLERANCE
) -> Classification:
    """Dimensional ratios sample/target (Eq. 8) and whether the two robots are similar.

    Parameters
    ----------
    sample_robot, target_robot : SerialRobot
    rtol : float
        Ratios equal within this relative spread (``max/min - 1 <= rtol``) count as one k.

    Raises
    ------
    StructureMismatch (a ValueError)
        The robots do not share one structure; the message lists what differs,
        e.g. ``"joint 3: alpha -90° vs 0°"`` or ``"joint count 6 vs 5"``.
    """
    if not rtol >= 0.0:
        raise ValueError(f"ratio tolerance must be >= 0, got {rtol}")
    differences = structure_differences(sample_robot, target_robot)
    if differences:
        raise StructureMismatch(sample_robot.name, target_robot.name, differences)
    la, lb = _lengths(sample_robot), _lengths(target_robot)
    ratios = {key: la[key] / lb[key] for key in la if la[key] != 0.0}
    if not ratios:
        raise ValueError(
            f"robot {sample_robot.name!r} has no non-zero length: no dimensional ratio (Eq. 8)")
    k = math.exp(sum(math.log(r) for r in ratios.values()) / len(ratios))
    low = min(ratios, key=ratios.__getitem__)
    high = max(ratios, key=ratios.__getitem__)
    spread = ratios[high] / ratios[low] - 1.0
    similar = spread <= rtol
    notes: tuple[str, ...] = ()
    if not similar:
        notes = (
            f"dimensional ratios range from {ratios[low]:.6g} ({low}) to {ratios[high]:.6g} "
            f"({high}), a spread of {spread:.3%} > {rtol:.3%}",
            *(f"{key}: {la[key]:g}/{lb[key]:g} = {r:.6g}" for key, r in ratios.items()),
        )
    return Classification(similar=similar, k=k, ratios=ratios, differences=notes, rtol=rtol)


def accuracy_ratio(sample_radius: float, target_radius: float) -> float:
    """``k_r = r_A / r_B`` (Eq. 9), radii in mm."""
    if not (sample_radius > 0 and target_radius > 0):
        raise ValueError(f"radii must be > 0 mm, got {sample_radius} and {target_radius}")
    return float(sample_radius) / float(target_radius)


__all__ = [
    "ANGLE_TOLERANCE", "DEFAULT_RATIO_TOLERANCE", "Classification", "StructureMismatch",
    "accuracy_ratio", "classify", "structure_differences",
]
