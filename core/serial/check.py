"""Checks of a toleranced robot against its permitted error sphere.

* :func:`scan_pose` / :func:`check_study` — the exact combination check of the
  serial paper (§III.II Eqs. 5–6, §VI): every toleranced parameter at ``L``
  levels over its interval, every combination evaluated by exact forward
  kinematics, the distance of each perturbed tool point from the nominal one
  compared with r.
* :func:`monte_carlo` — random deviations within the tolerances.
* :func:`linear_bounds` — first-order bounds from the parameter Jacobian.

How the exact check is fast
---------------------------
Forward kinematics is a product of elementary motions and every toleranced
parameter belongs to one of them. Split the chain after motion ``s``: every
combination's tool point is ``R_i s_j + t_i`` with ``(R_i, t_i)`` one of the
prefix transforms (the product of the variants of motions ``< s``) and ``s_j``
one of the suffix points (motions ``>= s`` applied to the tool point). With
the nominal prefix/suffix split off,

    |p_ij - p0|² = |w_i|² + |Δs_j|² + 2 (R_iᵀ w_i) · Δs_j,
    w_i = R_i s0 + t_i - p0,  Δs_j = s_j - s0,

so all ``N_prefix × N_suffix`` squared distances are one matrix product with
an inner dimension of 5 (a meet-in-the-middle evaluation, exact: nothing is
linearised, and the small terms keep rounding at ~1e-12 mm). The split is
chosen to balance the two sides; blocks bound the memory.

With an orientation limit (``max_angle``) the rotation error's trace of every
combination is again a prefix-times-suffix product, with an inner dimension of 9
(:mod:`robotol.core.serial.rotation_split`); a combination fails if it lies outside r
or turns the tool frame by more than the limit.

Units: mm and rad.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robotol.core.errors import RoboTolError
from robotol.core.limits import MAX_LEVELS
from robotol.core.model import RobotStudy, SerialRobot
from robotol.core.progress import ProgressCallback, report, wrap_progress
from robotol.core.serial.kinematics import (
    ElementaryMotion,
    chain_motions,
    elementary_matrices,
)
from robotol.core.serial.rotation_split import (
    RotationSplit,
    angle_of_gap,
    gap_of_angle,
    rotation_split,
)

Array = NDArray[np.float64]

#: Elements of one block of the distance matrix (memory ≈ 8 bytes × this × ~3).
BLOCK_ELEMENTS = 1 << 21
DEFAULT_MAX_COMBINATIONS = 200_000_000


#: The verdict of a check on a robot without any toleranced parameter: never a PASS.
NOTHING_TO_VERIFY = "nothing to verify"


class TooManyCombinations(RoboTolError):
    """The exact check would exceed its budget of combinations."""


# ---- Combination grid


@dataclass(frozen=True)
class CombinationGrid:
    """The combinations of an exact check: each toleranced parameter at its levels.

    Combination ``k`` is the C-order (row-major) multi-index over
    ``parameters``: the first parameter varies slowest.

    Attributes
    ----------
    parameters : tuple of str
        Toleranced parameter ids in chain order.
    levels : tuple of ndarray
        Deviation levels of each parameter, mm or rad.
    """

    parameters: tuple[str, ...]
    levels: tuple[Array, ...]

    @property
    def shape(self) -> tuple[int, ...]:
        """Levels per parameter, one axis of the grid each."""
        return tuple(len(lv) for lv in self.levels)

    @property
    def count(self) -> int:
        """Number of combinations: the product of the levels (``levels ** n`` when uniform)."""
        return math.prod(self.shape)

    def deviations(self, indices: ArrayLike) -> Array:
        """Deviation of every parameter for combination indices, shape (k, n_parameters)."""
        idx = np.asarray(indices, dtype=np.int64).reshape(-1)
        if idx.size and (idx.min() < 0 or idx.max() >= self.count):
            raise IndexError(f"combination index out of range 0..{self.count - 1}")
        if not self.parameters:
            return np.zeros((idx.size, 0))
        multi = np.unravel_index(idx, self.shape)
        return np.stack([lv[m] for lv, m in zip(self.levels, multi, strict=True)], axis=-1)


def combination_grid(
    robot: SerialRobot, levels: int = 3, *, max_combinations: int | None = None
) -> CombinationGrid:
    """Grid of ``levels`` deviations over each non-zero tolerance of ``robot``.

    With ``max_combinations`` the count ``levels ** n`` is compared with the budget before
    any level is built, and :class:`TooManyCombinations` is raised above it.
    """
    if isinstance(levels, bool) or not isinstance(levels, (int, float, np.integer)) \
            or not 2 <= levels <= MAX_LEVELS or int(levels) != levels:
        raise RoboTolError(f"levels must be a whole number from 2 to {MAX_LEVELS:,}, got {levels!r}")
    levels = int(levels)
    tolerances = robot.tolerances()
    order = [pid for m in chain_motions(robot) for pid in m.param_ids if pid in tolerances]
    if max_combinations is not None:
        _check_budget(len(order), int(levels), max_combinations)
    return CombinationGrid(
        parameters=tuple(order),
        levels=tuple(np.array(tolerances[pid].levels(int(levels))) for pid in order),
    )


def _check_budget(parameters: int, levels: int, max_combinations: int) -> None:
    """Refuse ``levels ** parameters`` combinations above the budget, with a hint that fits."""
    total = levels ** parameters  # a Python int: exact, and nothing is allocated
    if total <= max_combinations:
        return
    count = f"{total:,}" if total < 10**15 else f"about 10^{len(str(total)) - 1}"
    corners = 2 ** parameters
    if levels > 2 and corners <= max_combinations:
        hint = f"check the corners only (2 levels, {corners:,} combinations) or run a Monte Carlo check"
    else:
        hint = "run a Monte Carlo check or the linear bounds instead"
    raise TooManyCombinations(
        f"{count} combinations per pose ({parameters} toleranced parameters at {levels} levels) "
        f"exceed the budget of {max_combinations:,}; {hint}"
    )


# ---- Meet-in-the-middle evaluation


@dataclass(frozen=True)
class _SplitChain:
    """Prefix transforms and suffix points of one pose, split after motion ``split``."""

    nominal: Array  # (3,) nominal tool point p0
    rotations: Array  # (Np, 3, 3) prefix R_i
    u: Array  # (Np, 3) R_iᵀ w_i
    c: Array  # (Np,) |w_i|²
    w: Array  # (Np, 3) w_i
    ds: Array  # (Ns, 3) Δs_j
    e: Array  # (Ns,) |Δs_j|²
    orientation: RotationSplit | None = None  # the rotation errors' split (with an angle limit)
    left: Array = field(default_factory=lambda: np.zeros((0, 5)))  # (Np, 5) [u_i, c_i, 1]
    right: Array = field(default_factory=lambda: np.zeros((5, 0)))  # (5, Ns) [2 Δs_j; 1; e_j]

    @property
    def n_prefix(self) -> int:
        return len(self.c)

    @property
    def n_suffix(self) -> int:
        return len(self.e)

    def squared_distances(self, rows: slice, cols: slice) -> Array:
        """|p_ij - p0|² of a block, one product (may round a few ulps below 0: see ``_store``'s caller)."""
        return self.left[rows] @ self.right[:, cols]

    def points(self, indices: NDArray[np.integer]) -> Array:
        i, j = np.divmod(indices, self.n_suffix)
        offset = self.w[i] + np.einsum("kab,kb->ka", self.rotations[i], self.ds[j])
        return self.nominal + offset


@dataclass(frozen=True)
class _Motions:
    """A robot's elementary motions and what every pose of a check shares.

    Made once per robot and grid (:func:`_check_layout` keeps it for the next pose). A motion
    that cannot move (no joint variable, no toleranced parameter, nominal value exactly 0) is an
    identity matrix and is left out: multiplying by an exact identity changes no bit of a product,
    and robot A's 30 motions become 16 (every β, and the untoleranced zero d, a and α).

    Everything about the layout of the variants is fixed by the robot and the grid, so it is laid
    out here once: the variants of all motions, then each motion's nominal value, form one vector
    per pose, and :func:`_chain_values` makes every motion's matrices from it with one
    :func:`~robotol.core.serial.kinematics.elementary_matrices` call per kind and axis (one call
    per motion and side cost about 1.1 of robot A's 2 ms corner check).
    """

    motions: tuple[ElementaryMotion, ...]
    nominals: Array  # (M,) each motion's nominal value, the joint variable excluded
    joints: NDArray[np.intp]  # (M,) the joint whose variable the motion adds (any, if it adds none)
    moves_with_q: NDArray[np.bool_]  # (M,) whether the motion adds its joint's variable
    #: (L, V) the levels added to the motion's value, one row per toleranced parameter of the
    #: motion in C order (zero where a motion has fewer), V the variants of all motions
    offsets: Array
    owner: NDArray[np.intp]  # (V,) the motion of each variant
    slices: tuple[slice, ...]  # (M,) where each motion's variants lie in the vector
    split: int  # the balanced split index (:func:`_best_split`)
    #: (kind, axis, indices into the per-pose vector [variants, nominal values])
    groups: tuple[tuple[str, int, NDArray[np.intp]], ...]


def _motions_of(robot: SerialRobot, grid: CombinationGrid) -> _Motions:
    level_of = dict(zip(grid.parameters, grid.levels, strict=True))
    motions, nominals, levels = [], [], []
    for motion in chain_motions(robot):
        nominal = motion.nominal(robot)
        own = tuple(level_of[pid] for pid in motion.param_ids if pid in level_of)
        if own or nominal != 0.0 or "q" in motion.params:
            motions.append(motion)
            nominals.append(nominal)
            levels.append(own)
    sizes = [math.prod(len(level) for level in own) for own in levels]
    depth = max((len(own) for own in levels), default=0)
    offsets = np.zeros((depth, sum(sizes)))
    start = 0
    for own, size in zip(levels, sizes, strict=True):
        for row, level in enumerate(own):  # C order: the first parameter varies slowest
            inner = math.prod(len(later) for later in own[row + 1:])
            offsets[row, start:start + size] = np.tile(np.repeat(level, inner), size // (len(level) * inner))
        start += size
    owner = np.repeat(np.arange(len(motions)), sizes)
    motion_of_entry = np.concatenate([owner, np.arange(len(motions))])
    groups = []
    for kind, axis in sorted({(m.kind, m.axis) for m in motions}):
        entries = np.flatnonzero([motions[k].kind == kind and motions[k].axis == axis
                                  for k in motion_of_entry])
        groups.append((kind, axis, entries))
    return _Motions(tuple(motions), np.array(nominals, dtype=float),
                    np.array([m.joint for m in motions], dtype=np.intp),
                    np.array(["q" in m.params for m in motions], dtype=bool), offsets, owner,
                    _slices(sizes), _best_split(sizes), tuple(groups))


def _slices(sizes: Sequence[int]) -> tuple[slice, ...]:
    ends = np.cumsum(sizes).tolist()
    return tuple(slice(end - size, end) for size, end in zip(sizes, ends, strict=True))


def _best_split(sizes: Sequence[int]) -> int:
    """Split index s balancing prod(sizes[:s]) against prod(sizes[s:])."""
    total = math.prod(sizes)
    best, best_cost, left = 0, total, 1
    for s in range(len(sizes) + 1):
        cost = max(left, total // left)
        if cost < best_cost:
            best, best_cost = s, cost
        if s < len(sizes):
            left *= sizes[s]
    return best


@dataclass(frozen=True)
class _ChainAtPose:
    """Every motion of a :class:`_Motions` table at one pose: its variants and matrices."""

    variants: list[Array]  # each motion's values over its own toleranced parameters, C order
    matrices: list[Array]  # (V_k, 4, 4) each motion's matrix per variant
    nominal_matrices: Array  # (M, 4, 4) each motion's nominal matrix
    split: int


@dataclass(frozen=True)
class _Prefix:
    """The prefix side of a split: motions ``< split`` applied to the base, every variant."""

    transforms: Array  # (Np, 4, 4) prefix transforms; nominal: (4, 4) nominal prefix transform
    nominal: Array


@dataclass(frozen=True)
class _Suffix:
    """The suffix side of a split: motions ``>= split`` applied to the tool point, every variant."""

    points: Array  # (Ns, 4) suffix points (homogeneous)
    nominal: Array  # (4,) nominal suffix point
    rotations: Array  # (Ns, 3, 3) suffix rotations (only with ``orientation``; else the tool's)
    rotation: Array  # (3, 3) nominal suffix rotation


def _chain_values(q: Sequence[float], table: _Motions) -> _ChainAtPose:
    """Each motion's variants and matrices at pose ``q``.

    A motion's value is its nominal value plus the joint variable (when it adds it); a variant
    adds the levels of the motion's toleranced parameters one at a time, in order, so each value
    is rounded exactly as ``(value + level_1) + level_2`` (the zero rows of ``offsets`` add
    exactly nothing).
    """
    values = table.nominals + np.where(table.moves_with_q, np.asarray(q, dtype=float)[table.joints], 0.0)
    vector = values[table.owner]
    for row in table.offsets:
        vector = vector + row
    entries = np.concatenate([vector, values])
    matrices = np.empty((entries.size, 4, 4))
    for kind, axis, at in table.groups:
        matrices[at] = elementary_matrices(kind, axis, entries[at])
    n = vector.size
    return _ChainAtPose([vector[at] for at in table.slices], [matrices[at] for at in table.slices],
                        matrices[n:], table.split)


def _prefix_side(robot: SerialRobot, chain: _ChainAtPose) -> _Prefix:
    prefix = np.eye(4)[None] if robot.base is None else np.array(robot.base, dtype=float)[None]
    prefix_nominal = prefix[0].copy()
    for k in range(chain.split):
        prefix = (prefix[:, None] @ chain.matrices[k][None]).reshape(-1, 4, 4)
        prefix_nominal = prefix_nominal @ chain.nominal_matrices[k]
    return _Prefix(prefix, prefix_nominal)


def _suffix_side(robot: SerialRobot, chain: _ChainAtPose, orientation: bool) -> _Suffix:
    tool = np.eye(4) if robot.flange is None else np.array(robot.flange, dtype=float)
    tool_point = tool @ np.array([*robot.tool, 1.0])
    suffix = tool_point[None]
    suffix_nominal = tool_point.copy()
    suffix_rotations = tool[None, :3, :3]
    suffix_rotation = tool[:3, :3]
    for k in range(len(chain.matrices) - 1, chain.split - 1, -1):
        mats = chain.matrices[k]
        suffix = np.einsum("vab,nb->vna", mats, suffix).reshape(-1, 4)
        nominal_matrix = chain.nominal_matrices[k]
        suffix_nominal = nominal_matrix @ suffix_nominal
        if orientation:
            suffix_rotations = (mats[:, None, :3, :3] @ suffix_rotations[None]).reshape(-1, 3, 3)
            suffix_rotation = nominal_matrix[:3, :3] @ suffix_rotation
    return _Suffix(suffix, suffix_nominal, suffix_rotations, suffix_rotation)


def _join(prefix: _Prefix, suffix: _Suffix, orientation: bool = False) -> _SplitChain:
    """The combination of a prefix and a suffix side (the module docstring's w_i, Δs_j)."""
    p0 = (prefix.nominal @ suffix.nominal)[:3]
    rotations = prefix.transforms[:, :3, :3]
    w = np.einsum("kab,b->ka", rotations, suffix.nominal[:3]) + prefix.transforms[:, :3, 3] - p0
    u = np.einsum("kba,kb->ka", rotations, w)
    ds = suffix.points[:, :3] - suffix.nominal[:3]
    c, e = np.einsum("ka,ka->k", w, w), np.einsum("ka,ka->k", ds, ds)
    left = np.empty((len(c), 5))
    left[:, :3], left[:, 3], left[:, 4] = u, c, 1.0
    right = np.empty((5, len(e)))
    right[:3], right[3], right[4] = 2.0 * ds.T, 1.0, e
    return _SplitChain(
        nominal=p0, rotations=rotations, u=u, c=c, w=w, ds=ds, e=e,
        orientation=rotation_split(rotations, prefix.nominal[:3, :3], suffix.rotations,
                                   suffix.rotation) if orientation else None,
        left=left, right=right,
    )


_Layout = tuple[CombinationGrid, "_Motions"]
#: The last layout asked for, with its robot (kept alive, so ``is`` cannot match another robot).
_last_layout: tuple[SerialRobot, int, int | None, _Layout] | None = None


def _check_layout(robot: SerialRobot, levels: int, max_combinations: int | None) -> _Layout:
    """The grid and the motions table of ``robot``'s check, kept for its next pose.

    A workspace search checks one robot at hundreds of poses; making both again at each took
    about half of robot A's 1.6 ms corner check. Robots are frozen and hashable; the kept grid's
    levels are read-only. The last robot is found without hashing it (20 µs a call).
    """
    global _last_layout
    last = _last_layout  # one read: another thread may replace it
    if last is not None and last[0] is robot and last[1] == levels and last[2] == max_combinations:
        return last[3]
    layout = _kept_layout(robot, levels, max_combinations)
    _last_layout = (robot, levels, max_combinations, layout)
    return layout


@functools.lru_cache(maxsize=64)
def _kept_layout(robot: SerialRobot, levels: int, max_combinations: int | None) -> _Layout:
    grid = combination_grid(robot, levels, max_combinations=max_combinations)
    for level in grid.levels:
        level.flags.writeable = False
    return grid, _motions_of(robot, grid)


def _split_chain(robot: SerialRobot, q: Sequence[float], table: _Motions,
                 orientation: bool = False) -> _SplitChain:
    chain = _chain_values(q, table)
    return _join(_prefix_side(robot, chain), _suffix_side(robot, chain, orientation), orientation)


# ---- Results


@dataclass(frozen=True)
class PoseCheck:
    """The exact check at one survey pose.

    Attributes
    ----------
    q : tuple of float
    combinations : int
    max_distance : float
        Largest distance of a combination's tool point from the nominal one, mm.
    outside : int
        Combinations farther than r.
    worst : dict
        Deviation of each toleranced parameter in the worst combination (mm / rad).
    nominal : tuple of float
        Nominal tool point, mm.
    distances : ndarray or None
        Distance of every combination (only with ``keep_distances=True``), mm.
    angle_limit : float or None
        The orientation limit the check ran with, rad (None: position only; then every
        angle field is None).
    max_angle : float or None
        Largest angle of a combination's tool-frame rotation error ``R_nomᵀ·R``, rad.
    outside_angle : int or None
        Combinations turned by more than the limit (``outside`` counts a combination
        failing either limit once).
    worst_angle, worst_angle_index : dict, int or None
        Deviations (mm / rad) and index of the combination with the largest angle.
    angles : ndarray or None
        Angle of every combination (``keep_distances=True`` with a limit), rad.
    """

    q: tuple[float, ...]
    radius: float
    combinations: int
    max_distance: float
    outside: int
    worst: dict[str, float]
    worst_index: int
    nominal: tuple[float, float, float]
    worst_point: tuple[float, float, float]
    distances: Array | None = field(default=None, repr=False, compare=False)
    split: tuple[int, int] = (1, 1)
    angle_limit: float | None = None
    max_angle: float | None = None
    outside_angle: int | None = None
    worst_angle: dict[str, float] | None = None
    worst_angle_index: int | None = None
    angles: Array | None = field(default=None, repr=False, compare=False)

    @property
    def outside_percent(self) -> float:
        """Share of the combinations outside r (or beyond the angle limit), in percent."""
        return 100.0 * self.outside / self.combinations if self.combinations else 0.0

    @property
    def passed(self) -> bool:
        """True if no combination lies outside r (Eq. 6) or beyond the angle limit."""
        return self.outside == 0

    def to_dict(self) -> dict[str, object]:
        """The per-pose entry of ``robotol check --json``."""
        return {
            "q": list(self.q),
            "combinations": self.combinations,
            "max_distance": self.max_distance,
            "outside": self.outside,
            "outside_percent": self.outside_percent,
            "passed": self.passed,
            "worst": dict(self.worst),
            "nominal": list(self.nominal),
            "worst_point": list(self.worst_point),
            "max_angle": self.max_angle,
            "outside_angle": self.outside_angle,
            "worst_angle": None if self.worst_angle is None else dict(self.worst_angle),
        }


@dataclass(frozen=True)
class CheckResult:
    """The exact check at every survey pose of a study."""

    robot: str
    radius: float
    levels: int
    poses: tuple[PoseCheck, ...]
    parameters: tuple[str, ...] = ()
    #: The orientation limit, rad (None: position only).
    angle_limit: float | None = None

    @property
    def nothing_to_verify(self) -> bool:
        """True when the robot carries no toleranced parameter: there is nothing to prove."""
        return not self.parameters

    @property
    def passed(self) -> bool:
        """Every combination inside r at every pose, and at least one parameter toleranced."""
        return not self.nothing_to_verify and all(p.passed for p in self.poses)

    @property
    def verdict(self) -> str:
        """``"pass"``, ``"fail"`` or ``"nothing to verify"`` (no toleranced parameter)."""
        if self.nothing_to_verify:
            return NOTHING_TO_VERIFY
        return "pass" if self.passed else "fail"

    @property
    def max_distance(self) -> float:
        """Largest distance from the nominal tool point over all poses, mm."""
        return max((p.max_distance for p in self.poses), default=0.0)

    @property
    def worst_pose(self) -> int:
        """Index of the pose with the largest distance."""
        return int(np.argmax([p.max_distance for p in self.poses])) if self.poses else -1

    @property
    def max_angle(self) -> float | None:
        """Largest rotation-error angle over all poses, rad (None without an angle limit)."""
        angles = [p.max_angle for p in self.poses if p.max_angle is not None]
        return max(angles) if angles else None

    @property
    def worst_angle_pose(self) -> int | None:
        """Index of the pose with the largest angle (None without an angle limit)."""
        angles = [-1.0 if p.max_angle is None else p.max_angle for p in self.poses]
        return int(np.argmax(angles)) if self.max_angle is not None else None

    @property
    def outside_angle(self) -> int | None:
        """Combinations beyond the angle limit, summed over the poses (None without a limit)."""
        counts = [p.outside_angle for p in self.poses if p.outside_angle is not None]
        return sum(counts) if counts else None

    @property
    def combinations(self) -> int:
        """Combinations checked, summed over the poses."""
        return sum(p.combinations for p in self.poses)

    @property
    def outside(self) -> int:
        """Combinations outside r or beyond the angle limit, summed over the poses."""
        return sum(p.outside for p in self.poses)

    def failing_poses(self) -> list[int]:
        """1-based numbers of the poses with a combination outside r."""
        return [k for k, pose in enumerate(self.poses, start=1) if not pose.passed]

    def to_dict(self) -> dict[str, object]:
        """The document ``robotol check --json`` prints (DESIGN.md contract)."""
        return {
            "robot": self.robot,
            "radius": self.radius,
            "levels": self.levels,
            "passed": self.passed,
            "verdict": self.verdict,
            "max_distance": self.max_distance,
            "max_angle": self.max_angle,
            "angle_limit": self.angle_limit,
            "parameters": list(self.parameters),
            "poses": [p.to_dict() for p in self.poses],
        }


class _AngleFields(TypedDict, total=False):
    """The orientation fields of a :class:`PoseCheck` (given only with an orientation limit)."""

    angle_limit: float | None
    max_angle: float | None
    outside_angle: int | None
    worst_angle: dict[str, float] | None
    worst_angle_index: int | None
    angles: Array | None


# ---- Public API


def scan_pose(
    robot: SerialRobot,
    q: Sequence[float] | Array,
    radius: float,
    *,
    levels: int = 3,
    keep_distances: bool = False,
    max_combinations: int = DEFAULT_MAX_COMBINATIONS,
    progress: ProgressCallback | None = None,
    max_angle: float | None = None,
) -> PoseCheck:
    """Exact combination check at one pose (serial paper Eqs. 5–6).

    Parameters
    ----------
    robot : SerialRobot
        With its tolerances; parameters of zero width do not vary.
    q : sequence of float, length n
        The survey pose (rad / mm).
    radius : float
        Permitted sphere radius r, mm.
    levels : int
        Levels per toleranced parameter (2 = corners, 3 = lower/nominal/upper).
    keep_distances : bool
        Keep every combination's distance (for tables and plots).
    max_combinations : int
        Refuse with :class:`TooManyCombinations` above this count.
    progress : callable, optional
        ``progress(done, total) -> bool`` in combinations; False cancels.
    max_angle : float, optional
        Orientation limit, rad: every combination's tool-frame rotation error is
        evaluated too, and a combination beyond it counts as outside.
    """
    q_tuple, grid, chain = _chain_at(robot, q, levels, max_combinations, max_angle)
    return _scan_chain(chain, grid, q_tuple, radius, keep_distances=keep_distances, progress=progress,
                       max_angle=max_angle)


def _chain_at(robot: SerialRobot, q: Sequence[float] | Array, levels: int, max_combinations: int,
              max_angle: float | None) -> tuple[tuple[float, ...], CombinationGrid, _SplitChain]:
    """The pose as floats, the grid and the split chain at ``q``, after checking the arguments."""
    if max_angle is not None and not 0 < max_angle <= math.pi:
        raise ValueError(f"max_angle must be > 0 and <= pi rad, got {max_angle}")
    q_tuple = tuple(float(v) for v in q)
    if len(q_tuple) != robot.dof:
        raise ValueError(f"pose has {len(q_tuple)} joint values, robot has {robot.dof}")
    grid, table = _check_layout(robot, levels, max_combinations)
    return q_tuple, grid, _split_chain(robot, q_tuple, table, orientation=max_angle is not None)


def largest_errors(
    robot: SerialRobot,
    q: Sequence[float] | Array,
    *,
    levels: int = 3,
    max_combinations: int = DEFAULT_MAX_COMBINATIONS,
    max_angle: float | None = None,
) -> tuple[float, float | None]:
    """The largest distance (mm) and, with ``max_angle``, the largest angle (rad) at pose ``q``.

    :func:`scan_pose`'s ``max_distance`` and ``max_angle``, the same numbers bit for bit (the same
    blocks of the same products), without the rest of its check: the counts, the worst
    combination's deviations and point. A local search evaluates only these, hundreds of times
    per start; at robot A's corners this takes about a third less time than :func:`scan_pose`.
    """
    _, _, chain = _chain_at(robot, q, levels, max_combinations, max_angle)
    n_p, n_s, turn = chain.n_prefix, chain.n_suffix, chain.orientation
    col_block = min(n_s, BLOCK_ELEMENTS)
    row_block, best, best_gap = max(1, BLOCK_ELEMENTS // col_block), -1.0, -1.0
    for r0 in range(0, n_p, row_block):
        rows = slice(r0, min(n_p, r0 + row_block))
        for c0 in range(0, n_s, col_block):
            cols = slice(c0, min(n_s, c0 + col_block))
            best = max(best, float(chain.squared_distances(rows, cols).max()))
            if turn is not None:
                best_gap = max(best_gap, float(turn.gaps(rows, cols).max()))
    return math.sqrt(max(best, 0.0)), None if turn is None else float(angle_of_gap(best_gap))


def _scan_chain(chain: _SplitChain, grid: CombinationGrid, q_tuple: tuple[float, ...], radius: float,
                *, keep_distances: bool, progress: ProgressCallback | None,
                max_angle: float | None) -> PoseCheck:
    """Every combination of a split chain against r (and the angle limit): the pose's check."""
    total = grid.count
    n_p, n_s = chain.n_prefix, chain.n_suffix
    col_block = min(n_s, BLOCK_ELEMENTS)
    row_block = max(1, BLOCK_ELEMENTS // col_block)
    r2 = radius * radius
    turn = chain.orientation
    gap_limit = gap_of_angle(max_angle) if max_angle is not None and max_angle < math.pi else math.inf
    best_gap, best_gap_index, outside_angle = -1.0, 0, 0
    angles = np.empty(total) if keep_distances and turn is not None else None
    size = min(n_p, row_block) * col_block if turn is not None else 0
    gap_buffer, flag_buffer = np.empty(size), np.empty((2, size), dtype=bool)
    best = -1.0
    best_index = 0
    outside = 0
    distances = np.empty(total) if keep_distances else None
    done = 0
    report(progress, 0, total)
    for r0 in range(0, n_p, row_block):
        rows = slice(r0, min(n_p, r0 + row_block))
        for c0 in range(0, n_s, col_block):
            cols = slice(c0, min(n_s, c0 + col_block))
            d2 = chain.squared_distances(rows, cols)
            flat = int(np.argmax(d2))
            if d2.flat[flat] > best:
                best = float(d2.flat[flat])
                i, j = divmod(flat, d2.shape[1])
                best_index = (rows.start + i) * n_s + cols.start + j
            if turn is None:
                outside += int(np.count_nonzero(d2 > r2))
            else:  # preallocated blocks: a fresh array per block costs more than the product
                shape = d2.shape
                gaps = turn.gaps(rows, cols, out=gap_buffer[:d2.size].reshape(shape))
                flat = int(np.argmax(gaps))
                if gaps.flat[flat] > best_gap:
                    best_gap = float(gaps.flat[flat])
                    i, j = divmod(flat, gaps.shape[1])
                    best_gap_index = (rows.start + i) * n_s + cols.start + j
                beyond = np.greater(gaps, gap_limit, out=flag_buffer[0, :d2.size].reshape(shape))
                outside_angle += int(np.count_nonzero(beyond))
                far = np.greater(d2, r2, out=flag_buffer[1, :d2.size].reshape(shape))
                outside += int(np.count_nonzero(np.logical_or(beyond, far, out=beyond)))
                if angles is not None:
                    _store(angles, angle_of_gap(gaps), rows, cols, n_p, n_s)
            if distances is not None:
                _store(distances, np.sqrt(np.maximum(d2, 0.0, out=d2)), rows, cols, n_p, n_s)
            done += d2.size
            report(progress, done, total)
    worst_deviation = grid.deviations([best_index])[0]
    worst_point = chain.points(np.array([best_index]))[0]
    angle_fields: _AngleFields = {}
    if turn is not None:
        angle_fields = {
            "angle_limit": float(max_angle),  # type: ignore[arg-type]
            "max_angle": float(angle_of_gap(best_gap)),
            "outside_angle": outside_angle,
            "worst_angle": {pid: float(v) for pid, v in zip(
                grid.parameters, grid.deviations([best_gap_index])[0], strict=True)},
            "worst_angle_index": int(best_gap_index),
            "angles": angles,
        }
    return PoseCheck(
        q=q_tuple,
        radius=float(radius),
        combinations=total,
        max_distance=math.sqrt(max(best, 0.0)),
        outside=outside,
        worst={pid: float(v) for pid, v in zip(grid.parameters, worst_deviation, strict=True)},
        worst_index=int(best_index),
        nominal=tuple(float(v) for v in chain.nominal),  # type: ignore[arg-type]
        worst_point=tuple(float(v) for v in worst_point),  # type: ignore[arg-type]
        distances=distances,
        split=(n_p, n_s),
        **angle_fields,
    )


def _store(values: Array, block: Array, rows: slice, cols: slice, n_p: int, n_s: int) -> None:
    """Write one block of a per-combination array (C order over prefix × suffix)."""
    if cols.start == 0 and cols.stop == n_s:
        values[rows.start * n_s: rows.stop * n_s] = block.reshape(-1)
    else:
        values.reshape(n_p, n_s)[rows, cols] = block


def combination_points(
    robot: SerialRobot, q: Sequence[float], indices: ArrayLike, *, levels: int = 3
) -> Array:
    """Perturbed tool points of the given combinations at pose ``q``, shape (k, 3), mm."""
    grid, table = _check_layout(robot, levels, None)
    idx = np.asarray(indices, dtype=np.int64).reshape(-1)
    if idx.size and (idx.min() < 0 or idx.max() >= grid.count):
        raise IndexError(f"combination index out of range 0..{grid.count - 1}")
    return _split_chain(robot, tuple(float(v) for v in q), table).points(idx)


def check_study(
    study: RobotStudy,
    *,
    levels: int = 3,
    keep_distances: bool = False,
    max_combinations: int = DEFAULT_MAX_COMBINATIONS,
    progress: ProgressCallback | None = None,
) -> CheckResult:
    """Exact combination check at every survey pose of ``study`` (serial paper §VI).

    ``progress`` sees the whole job as 1000 steps; False cancels. With the study's
    orientation limit (``study.max_angle``) every combination's angle is checked too.
    """
    if not study.poses:
        raise ValueError(f"robot {study.robot.name!r} has no survey poses to check")
    grid = combination_grid(study.robot, levels, max_combinations=max_combinations)
    n = len(study.poses)
    poses = tuple(
        scan_pose(
            study.robot, q, study.radius, levels=levels, keep_distances=keep_distances,
            max_combinations=max_combinations, progress=wrap_progress(progress, k / n, (k + 1) / n),
            max_angle=study.max_angle,
        )
        for k, q in enumerate(study.poses)
    )
    return CheckResult(
        robot=study.robot.name, radius=study.radius, levels=int(levels), poses=poses,
        parameters=grid.parameters, angle_limit=study.max_angle,
    )


# ---- Monte Carlo
