"""The exact check again after an edit, recomputing only the side of the split the edit changed.

:func:`robotol.core.serial.check.check_study` splits the chain at every survey pose into a prefix
(the motions before the split, every variant of their toleranced parameters applied to the base)
and a suffix (the motions from the split on, applied to the tool point), then combines the two
sides in one matrix product (the meet-in-the-middle evaluation of the module's docstring; serial
paper Eqs. 5–6). An edit of one parameter changes the variants of one elementary motion, so of
one side only: :func:`check_study_incremental` keeps both sides of every pose in a
:class:`CheckCache` and, given the cache of the previous check, rebuilds only the sides whose
inputs differ, then the combination. The result is the same :class:`CheckResult`, bit for bit,
as ``check_study`` computes: the same functions build each side and scan the combinations; only
the work of an unchanged side is skipped.

A side is reused when everything it is built from is equal: the split index, the kind and axis of
each of its motions and the exact values (nominal + joint value + deviation levels) of each
variant, and the base (prefix) or the flange, the tool point and whether the rotations are kept
(suffix). Units: mm and rad.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from robotol.core.model import RobotStudy
from robotol.core.progress import ProgressCallback, wrap_progress
from robotol.core.serial.check import (
    DEFAULT_MAX_COMBINATIONS,
    CheckResult,
    _chain_values,
    _check_layout,
    _join,
    _Prefix,
    _prefix_side,
    _scan_chain,
    _Suffix,
    _suffix_side,
)
from robotol.core.serial.kinematics import ElementaryMotion

__all__ = ["CheckCache", "check_study_incremental"]

Array = NDArray[np.float64]
#: What a side is built from (see the module docstring); equal keys give equal sides.
SideKey = tuple[object, ...]


@dataclass(frozen=True)
class CheckCache:
    """Both sides of the split at every pose of the last check, by what each was built from.

    Attributes
    ----------
    prefixes, suffixes : dict
        Side key → side, for the poses of the check that made the cache.
    built : tuple of int
        ``(prefix sides built, suffix sides built)`` by that check (the rest were reused).
    """

    prefixes: dict[SideKey, _Prefix] = field(default_factory=dict)
    suffixes: dict[SideKey, _Suffix] = field(default_factory=dict)
    built: tuple[int, int] = (0, 0)


def _motion_keys(chain: Sequence[ElementaryMotion], variants: Sequence[Array], motions: range
                 ) -> tuple[object, ...]:
    return tuple((chain[k].kind, repr(chain[k].axis), variants[k].tobytes()) for k in motions)


def _matrix_key(matrix: object) -> bytes | None:
    return None if matrix is None else np.asarray(matrix, dtype=float).tobytes()


def check_study_incremental(
    study: RobotStudy,
    *,
    levels: int = 3,
    keep_distances: bool = False,
    max_combinations: int = DEFAULT_MAX_COMBINATIONS,
    progress: ProgressCallback | None = None,
    cache: CheckCache | None = None,
) -> tuple[CheckResult, CheckCache]:
    """:func:`~robotol.core.serial.check.check_study` reusing the sides ``cache`` holds.

    Returns the check (equal, bit for bit, to ``check_study`` with the same arguments) and the
    cache to pass to the next call. ``progress`` sees the whole job as 1000 steps; False cancels.
    """
    if not study.poses:
        raise ValueError(f"robot {study.robot.name!r} has no survey poses to check")
    robot = study.robot
    grid, table = _check_layout(robot, levels, max_combinations)
    orientation = study.max_angle is not None
    if orientation and not 0 < float(study.max_angle or 0.0) <= np.pi:
        raise ValueError(f"max_angle must be > 0 and <= pi rad, got {study.max_angle}")
    old = cache if cache is not None else CheckCache()
    prefixes: dict[SideKey, _Prefix] = {}
    suffixes: dict[SideKey, _Suffix] = {}
    built_prefix = built_suffix = 0
    n = len(study.poses)
    motions = table.motions
    base_key, flange_key = _matrix_key(robot.base), _matrix_key(robot.flange)
    poses = []
    for k, pose in enumerate(study.poses):
        q = tuple(float(v) for v in pose)
        if len(q) != robot.dof:
            raise ValueError(f"pose has {len(q)} joint values, robot has {robot.dof}")
        chain = _chain_values(q, table)
        split, variants = chain.split, chain.variants
        prefix_key: SideKey = (split, base_key, *_motion_keys(motions, variants, range(split)))
        suffix_key: SideKey = (split, flange_key, tuple(robot.tool), orientation,
                               *_motion_keys(motions, variants, range(split, len(motions))))
        prefix = prefixes.get(prefix_key) or old.prefixes.get(prefix_key)
        if prefix is None:
            prefix = _prefix_side(robot, chain)
            built_prefix += 1
        suffix = suffixes.get(suffix_key) or old.suffixes.get(suffix_key)
        if suffix is None:
            suffix = _suffix_side(robot, chain, orientation)
            built_suffix += 1
        prefixes[prefix_key], suffixes[suffix_key] = prefix, suffix
        poses.append(_scan_chain(_join(prefix, suffix, orientation), grid, q, study.radius,
                                 keep_distances=keep_distances,
                                 progress=wrap_progress(progress, k / n, (k + 1) / n),
                                 max_angle=study.max_angle))
    result = CheckResult(robot=robot.name, radius=study.radius, levels=int(levels), poses=tuple(poses),
                         parameters=grid.parameters, angle_limit=study.max_angle)
    return result, CheckCache(prefixes, suffixes, (built_prefix, built_suffix))
