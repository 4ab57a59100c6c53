"""Verification over the whole workspace, not only at the survey poses.

The serial paper checks its tolerances at a handful of survey poses (§VI,
Table 10). A tolerance set can pass there and still fail elsewhere in the
joint ranges. This module searches the ranges for the worst pose and maps the
error over two joints:

* :func:`find_worst_pose` — a seeded screen of many random poses with a cheap
  linear worst-case bound (:mod:`robotol.core.workspace.bounds`) from batched
  parameter Jacobians, the exact combination check
  (:func:`robotol.core.serial.check.scan_pose`, serial paper Eqs. 5–6) at the most
  critical, diversified candidates, and a bounded local search (scipy's Nelder–Mead
  with bounds, :func:`robotol.core.optimize.polish.polish_maximum`, on the exact corner
  check) around the worst of them.
* :func:`accuracy_map` — the linear worst-case error over a grid of two
  joints, the others fixed or maximised over by sampling (a heat map).
* :func:`verify_workspace` — the two in one job, as the GUI and
  ``robotol export --workspace`` run them: the search, then the map with the
  other joints at the worst pose found.

:func:`robotol.core.allocation.workspace_allocation.allocate_over_workspace` repeats an
allocation until the search finds no failing pose.

With an orientation limit (``study.max_angle``) the search maximises the normalised
score ``max(distance / r, angle / max_angle)``, reported in mm as
``max(distance, angle · r / max_angle)``: the screen takes the larger of the position
bound and the same linear bound of the rotation angle (from the orientation Jacobian,
:func:`robotol.core.serial.kinematics.orientation_jacobian`, scaled by ``r / max_angle``), the
exact checks judge both limits, and the result reports the worst distance and the worst
angle found, each with its pose.

Units: mm and rad (prismatic joint values in mm).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from robotol.core.model import RobotStudy, SerialRobot
from robotol.core.progress import ProgressCallback, report, wrap_progress
from robotol.core.serial.check import DEFAULT_MAX_COMBINATIONS, PoseCheck, largest_errors, scan_pose
from robotol.core.serial.kinematics import orientation_jacobian, parameter_jacobian
from robotol.core.workspace.accuracy_map import AccuracyMap, accuracy_map
from robotol.core.workspace.bounds import (
    AUTO_CORNER_PARAMETERS,
    CORNER_BLOCK_ELEMENTS,
    MAX_CORNER_PARAMETERS,
    Array,
    BoundKind,
    corner_max_bound,
    corner_split_bound,
    joint_ranges,
    linear_error,
    resolve_bound,
    tolerance_vectors,
    worst_case_bound,
)
from robotol.core.workspace.defaults import (
    DEFAULT_MAP_JOINTS,
    DEFAULT_MAP_STEPS,
    DEFAULT_SAMPLES,
    DEFAULT_SEED,
)

#: Share of :func:`verify_workspace`'s progress the search takes (the map is cheap).
SEARCH_PROGRESS_SHARE = 0.95
#: Poses per batch of the screen (memory ≈ 8 bytes × 3 × P × this, plus temporaries).
SCREEN_CHUNK = 20_000
#: The local ascent stops when its simplex spans at most this fraction of each joint range and
#: its vertices' exact distances agree within REFINE_FTOL mm (both must hold). 1 nm is far below
#: any tolerance; against 1e-5 and 1e-9 mm it takes 34-40 % fewer exact checks (robot A 869 ->
#: 575, UR5 668 -> 399), and the worst distances found move by at most 4e-8 mm.
REFINE_XTOL = 1e-3
REFINE_FTOL = 1e-6


# ---- Results


@dataclass(frozen=True)
class WorkspaceCandidate:
    """One pose the search checked exactly.

    Attributes
    ----------
    q : tuple of float
        Joint values (rad / mm).
    bound : float
        Its linear estimate (``worst_case`` or ``corner_max``), mm.
    max_distance : float
        Its exact largest distance at the search's levels, mm.
    origin : str
        ``"screen"`` (a screened pose), ``"survey"`` (a survey pose of the
        study) or ``"refined"`` (the end of a local search).
    max_angle : float or None
        Its exact largest rotation-error angle, rad (None without an orientation limit;
        with one, ``bound`` is the normalised score's, mm).
    """

    q: tuple[float, ...]
    bound: float
    max_distance: float
    origin: str
    max_angle: float | None = None

    def to_dict(self) -> dict[str, object]:
        """Plain data (JSON types): pose (rad or mm), bound and distance (mm), angle (rad), origin."""
        return {"q": list(self.q), "bound": self.bound, "max_distance": self.max_distance,
                "origin": self.origin, "max_angle": self.max_angle}


@dataclass(frozen=True)
class WorkspaceResult:
    """The worst pose found over the joint ranges and how the search got there.

    Attributes
    ----------
    robot : str
    radius : float
        Permitted sphere radius r, mm.
    levels : int
        Levels per toleranced parameter of the exact checks.
    worst : PoseCheck
        Exact check (at ``levels``) of the worst pose found.
    screened : int
        Random poses screened with the linear bound.
    exceeding : int
        Screened poses whose linear bound (``bound``) exceeds r.
    exceeding_worst_case : int
        Screened poses whose triangle bound ``worst_case`` exceeds r (≥ the
        ``corner_max`` count: the triangle inequality over-estimates).
    bound : {"worst_case", "corner_max"}
        The bound ``exceeding`` counts and the screen ranks by.
    max_bound : float
        Largest screen bound, mm.
    candidates : tuple of WorkspaceCandidate
        Every pose checked exactly, worst first.
    evaluations : int
        Exact corner checks spent by the local search.
    seed : int or None
    angle_limit : float or None
        The orientation limit, rad (None: position only; then the search is the distance's).
    worst_angle : PoseCheck or None
        With a limit: the exact check of the pose with the largest rotation angle found.
    worst_distance : PoseCheck or None
        With a limit: the exact check of the pose with the largest distance found
        (``worst`` is the pose of the largest normalised score).
    """

    robot: str
    radius: float
    levels: int
    worst: PoseCheck
    screened: int
    exceeding: int
    exceeding_worst_case: int
    bound: str
    max_bound: float
    candidates: tuple[WorkspaceCandidate, ...]
    evaluations: int
    seed: int | None
    angle_limit: float | None = None
    worst_angle: PoseCheck | None = None
    worst_distance: PoseCheck | None = None

    @property
    def worst_q(self) -> tuple[float, ...]:
        """Joint values of the worst pose found (rad / mm)."""
        return self.worst.q

    @property
    def max_distance(self) -> float:
        """Exact largest distance found, mm (without a limit: at the worst pose)."""
        return self.worst.max_distance if self.worst_distance is None else self.worst_distance.max_distance

    @property
    def max_angle(self) -> float | None:
        """Exact largest rotation-error angle found, rad (None without an orientation limit)."""
        return None if self.worst_angle is None else self.worst_angle.max_angle

    @property
    def passed(self) -> bool:
        """True if no combination at the worst pose found lies outside r."""
        return self.worst.passed

    def failing_poses(self) -> list[tuple[float, ...]]:
        """Poses the search checked exactly and found outside r (or beyond the angle limit), worst first."""
        limit = self.angle_limit
        return [c.q for c in self.candidates if c.max_distance > self.radius
                or (limit is not None and c.max_angle is not None and c.max_angle > limit)]

    def to_dict(self) -> dict[str, object]:
        """The ``"workspace"`` entry of ``robotol check --workspace --json``."""
        return {
            "robot": self.robot,
            "radius": self.radius,
            "levels": self.levels,
            "passed": self.passed,
            "worst": {
                "q": list(self.worst.q),
                "max_distance": self.worst.max_distance,
                "combinations": self.worst.combinations,
                "outside": self.worst.outside,
                "outside_percent": self.worst.outside_percent,
                "worst": dict(self.worst.worst),
                "max_angle": self.worst.max_angle,
                "outside_angle": self.worst.outside_angle,
            },
            "screened": self.screened,
            "exceeding": self.exceeding,
            "exceeding_worst_case": self.exceeding_worst_case,
            "bound": self.bound,
            "max_bound": self.max_bound,
            "evaluations": self.evaluations,
            "seed": self.seed,
            "candidates": [c.to_dict() for c in self.candidates],
            "angle_limit": self.angle_limit,
            "max_distance": self.max_distance,
            "max_angle": self.max_angle,
            "worst_distance": _pose_entry(self.worst_distance),
            "worst_angle": _pose_entry(self.worst_angle),
        }


def _pose_entry(check: PoseCheck | None) -> dict[str, object] | None:
    """``{"q", "max_distance", "max_angle"}`` of one exact check (None for none)."""
    if check is None:
        return None
    return {"q": list(check.q), "max_distance": check.max_distance, "max_angle": check.max_angle}


# ---- Worst-pose search


@dataclass(frozen=True)
class _LinearModel:
    """The robot's toleranced parameters and the linear bound the search ranks poses by."""

    robot: SerialRobot
    ids: list[str]
    centre: Array
    half: Array
    kind: str
    lower: Array
    upper: Array
    #: ``r / max_angle`` (mm per rad) with an orientation limit: the angle bound's weight in the score.
    angle_weight: float | None = None

    def bound_at(self, q: Array) -> float:
        """The linear bound (with a limit: of the normalised score) at one pose ``q`` (n,), mm."""
        pose = np.asarray(q)[None]
        jac = parameter_jacobian(self.robot, pose, self.ids)
        value = float(linear_error(jac, self.centre, self.half, self.kind)[0])
        if self.angle_weight is None:
            return value
        turn = orientation_jacobian(self.robot, pose, self.ids)
        return max(value, self.angle_weight * float(linear_error(turn, self.centre, self.half, self.kind)[0]))

    def score(self, check: PoseCheck) -> float:
        """The exact score of a check, mm: its distance, or ``max(distance, angle · r / max_angle)``."""
        return self.score_of(check.max_distance, check.max_angle)

    def score_of(self, distance: float, angle: float | None) -> float:
        """The exact score of a pose's largest distance (mm) and angle (rad), mm."""
        if self.angle_weight is None or angle is None:
            return distance
        return max(distance, angle * self.angle_weight)


@dataclass(frozen=True)
class _Screen:
    """Phase 1's result: the ``pool`` best screened poses and the counts over every pose."""

    pool_q: Array
    pool_score: Array
    exceeding: int
    exceeding_worst_case: int
    max_bound: float


def _check_search_arguments(samples: int, candidates: int, levels: int, refine: int,
                            refine_levels: int, max_evaluations: int) -> None:
    if int(samples) != samples or samples < 1:
        raise ValueError(f"samples must be a positive integer, got {samples}")
    if int(candidates) != candidates or candidates < 1:
        raise ValueError(f"candidates must be a positive integer, got {candidates}")
    if refine < 0 or max_evaluations < 1:
        raise ValueError(f"refine must be >= 0 and max_evaluations >= 1, got {refine}, "
                         f"{max_evaluations}")
    if int(levels) != levels or levels < 2 or int(refine_levels) != refine_levels or refine_levels < 2:
        raise ValueError(f"levels and refine_levels must be integers >= 2, got {levels}, {refine_levels}")


def _screen(model: _LinearModel, radius: float, samples: int, pool_size: int,
            rng: np.random.Generator, progress: ProgressCallback | None) -> _Screen:
    """Phase 1: ``samples`` uniform poses ranked by the linear bound, in chunks of SCREEN_CHUNK.

    ``worst_case`` >= ``corner_max``, so corners are needed only where the
    triangle bound exceeds r (to count) or ranks the pose into the pool.
    """
    robot, centre, half = model.robot, model.centre, model.half
    pool_q = np.empty((0, robot.dof))
    pool_score = np.empty(0)
    exceeding = exceeding_worst_case = 0
    max_bound = 0.0
    report(progress, 0, samples)
    for start in range(0, samples, SCREEN_CHUNK):
        n = min(SCREEN_CHUNK, samples - start)
        q = rng.uniform(model.lower, model.upper, (n, robot.dof))
        jac = parameter_jacobian(robot, q, model.ids)
        triangle = worst_case_bound(jac, centre, half)
        turn = None
        if model.angle_weight is not None:
            turn = orientation_jacobian(robot, q, model.ids)
            triangle = np.maximum(triangle, model.angle_weight * worst_case_bound(turn, centre, half))
        exceeding_worst_case += int(np.count_nonzero(triangle > radius))
        keep = min(pool_size, n)
        top = np.argpartition(-triangle, keep - 1)[:keep]
        if model.kind == "corner_max":
            needed = np.union1d(np.flatnonzero(triangle > radius), top)
            score = np.full(n, -np.inf)
            score[needed] = _corner_scores(model, jac[needed], None if turn is None else turn[needed],
                                           radius, keep)
            top = np.argpartition(-score, keep - 1)[:keep]
        else:
            score = triangle
        exceeding += int(np.count_nonzero(score > radius))
        max_bound = max(max_bound, float(score.max()))
        pool_q = np.concatenate([pool_q, q[top]])
        pool_score = np.concatenate([pool_score, score[top]])
        if len(pool_score) > pool_size:
            best = np.argpartition(-pool_score, pool_size - 1)[:pool_size]
            pool_q, pool_score = pool_q[best], pool_score[best]
        report(progress, start + n, samples)
    return _Screen(pool_q=pool_q, pool_score=pool_score, exceeding=exceeding,
                   exceeding_worst_case=exceeding_worst_case, max_bound=max_bound)


#: Poses per batch of exact corner maxima in :func:`_corner_scores`.
CORNER_SCORE_BATCH = 1024
#: Relative margin on :func:`corner_split_bound` for the rounding of the two computations: the
#: split bound and ``corner_max`` sum the same terms in other orders, a few ulps apart (1e-15).
SPLIT_ROUNDING_MARGIN = 1e-9


def _corner_scores(model: _LinearModel, jac: Array, turn: Array | None, radius: float,
                   keep: int) -> Array:
    """The screen's ``corner_max`` score of each pose wherever it can matter, else −inf.

    A score matters if it can exceed r (the count of exceeding poses), or be among the
    ``keep`` largest (the pool, and the largest bound). Poses are taken in decreasing order
    of :func:`corner_split_bound` (an upper bound of the score) and scored exactly in
    batches until the next upper bound is neither above r nor above the ``keep``-th largest
    exact score so far: no pose left can then change the count, the pool or the maximum,
    so they are the same as with every pose scored (up to exact ties). Robot A's default
    search scores 30,720 of the 78,386 poses that need corners.
    """
    upper = corner_split_bound(jac, model.centre, model.half)
    if turn is not None and model.angle_weight is not None:
        upper = np.maximum(upper, model.angle_weight * corner_split_bound(turn, model.centre, model.half))
    upper *= 1.0 + SPLIT_ROUNDING_MARGIN
    score = np.full(len(jac), -np.inf)
    kth_largest = -np.inf
    order = np.argsort(-upper, kind="stable")
    for start in range(0, len(order), CORNER_SCORE_BATCH):
        batch = order[start:start + CORNER_SCORE_BATCH]
        if upper[batch[0]] <= radius and upper[batch[0]] < kth_largest:
            break
        score[batch] = corner_max_bound(jac[batch], model.centre, model.half)
        if turn is not None and model.angle_weight is not None:
            score[batch] = np.maximum(score[batch], model.angle_weight
                                      * corner_max_bound(turn[batch], model.centre, model.half))
        scored = start + len(batch)
        if scored >= keep:
            kth_largest = float(np.partition(score[order[:scored]], scored - keep)[scored - keep])
    return score


def _diversified_top(q: Array, score: Array, lower: Array, upper: Array, count: int,
                     separation: float) -> list[int]:
    """Indices of the ``count`` best scores, skipping poses within ``separation`` of a chosen one.

    Distances are Euclidean over joint values scaled to [0, 1] by their ranges.
    """
    span = np.where(upper > lower, upper - lower, 1.0)
    scaled = (q - lower) / span
    chosen: list[int] = []
    for index in np.argsort(-score, kind="stable"):
        if len(chosen) >= count:
            break
        if chosen and np.min(np.linalg.norm(scaled[chosen] - scaled[index], axis=1)) < separation:
            continue
        chosen.append(int(index))
    return chosen


def _survey_starts(model: _LinearModel, poses: Sequence[Sequence[float]]) -> list[tuple[Array, float, str]]:
    """The survey poses inside the joint ranges, with their linear bound.

    A revolute joint without limits turns freely: 3.5 rad is the pose -2.78 rad of ±π.
    """
    unlimited = np.array([j.qlim is None and j.joint_type == "revolute" for j in model.robot.joints])
    starts = []
    for q in poses:
        q_arr = np.array(q, dtype=float)
        q_arr[unlimited] = np.remainder(q_arr[unlimited] + math.pi, 2 * math.pi) - math.pi
        if np.all(q_arr >= model.lower) and np.all(q_arr <= model.upper):
            starts.append((q_arr, model.bound_at(q_arr), "survey"))
    return starts


Checked = list[tuple[PoseCheck, WorkspaceCandidate]]


def _check_exactly(model: _LinearModel, starts: Sequence[tuple[Array, float, str]], radius: float, *,
                   levels: int, max_combinations: int, progress: ProgressCallback | None,
                   max_angle: float | None = None) -> Checked:
    """Phase 2: the exact check (``scan_pose``, Eqs. 5–6) of every start pose, worst first."""
    checked: Checked = []
    for k, (q, score_k, origin) in enumerate(starts):
        check = scan_pose(model.robot, q, radius, levels=levels, max_combinations=max_combinations,
                          max_angle=max_angle)
        checked.append((check, _candidate(check, score_k, origin)))
        report(progress, k + 1, len(starts))
    checked.sort(key=lambda item: -model.score(item[0]))
    return checked


def _candidate(check: PoseCheck, bound: float, origin: str) -> WorkspaceCandidate:
    return WorkspaceCandidate(check.q, bound, check.max_distance, origin, max_angle=check.max_angle)


def _refine(
    model: _LinearModel, q0: Array, lower: Array, upper: Array, *, levels: int,
    max_evaluations: int, max_combinations: int, step: float,
    progress: ProgressCallback | None, max_angle: float | None = None,
) -> tuple[Array, int]:
    """The exact largest distance (or score) at ``levels``, maximised from ``q0`` inside the ranges.

    :func:`robotol.core.optimize.polish.polish_maximum`, the one bounded local ascent (scipy's
    Nelder–Mead with ``bounds=``), its initial simplex ``step`` of each range. Returns the best
    pose evaluated and the exact checks spent (the start's included).
    """
    from robotol.core.optimize.polish import polish_maximum

    robot = model.robot
    if not np.any(upper > lower):
        return q0, 0
    evaluations = 0

    def objective(q: Array) -> float:
        nonlocal evaluations
        evaluations += 1
        report(progress, min(evaluations, max_evaluations), max_evaluations)
        return model.score_of(*largest_errors(robot, q, levels=levels, max_combinations=max_combinations,
                                              max_angle=max_angle))

    best = polish_maximum(objective, q0, lower, upper, max_evaluations=max_evaluations - 1, step=step,
                          xtol=REFINE_XTOL, ftol=REFINE_FTOL)
    return best.x, best.evaluations


def _local_search(model: _LinearModel, checked: Checked, radius: float, *, samples: int, refine: int,
                  refine_levels: int, levels: int, max_evaluations: int, max_combinations: int,
                  progress: ProgressCallback | None, max_angle: float | None = None
                  ) -> tuple[Checked, int]:
    """Phase 3: refine the ``refine`` worst checked poses; their end points checked at ``levels``.

    Returns the refined candidates and the exact corner checks spent.
    """
    robot = model.robot
    refined: Checked = []
    evaluations = 0
    n_refine = min(refine, len(checked))
    # The initial simplex edge, as a fraction of each range: about half the screen's spacing.
    step = 0.5 * (samples ** (-1.0 / max(1, robot.dof)))
    step = min(0.1, max(0.01, step))
    for k in range(n_refine):
        q_start = np.array(checked[k][0].q)
        q_end, used = _refine(
            model, q_start, model.lower, model.upper, levels=refine_levels,
            max_evaluations=max_evaluations, max_combinations=max_combinations, step=step,
            progress=wrap_progress(progress, 0.6 + 0.38 * k / n_refine, 0.6 + 0.38 * (k + 1) / n_refine),
            max_angle=max_angle,
        )
        evaluations += used
        check = scan_pose(robot, q_end, radius, levels=levels, max_combinations=max_combinations,
                          max_angle=max_angle)
        bound_end = model.bound_at(np.asarray(check.q))
        refined.append((check, _candidate(check, bound_end, "refined")))
    return refined, evaluations


def find_worst_pose(
    study: RobotStudy,
    *,
    samples: int = DEFAULT_SAMPLES,
    candidates: int = 20,
    levels: int = 3,
    seed: int | None = DEFAULT_SEED,
    refine: int = 3,
    refine_levels: int = 2,
    max_evaluations: int = 400,
    include_survey: bool = True,
    bound: BoundKind = "auto",
    pool: int = 2000,
    separation: float = 0.1,
    max_combinations: int = DEFAULT_MAX_COMBINATIONS,
    progress: ProgressCallback | None = None,
) -> WorkspaceResult:
    """Search the joint ranges (``DHJoint.qrange``) for the pose with the largest exact error.

    1. Screen ``samples`` poses drawn uniformly over the joint ranges
       (``np.random.default_rng(seed)``) with a linear bound from batched
       parameter Jacobians, in chunks of :data:`SCREEN_CHUNK`. Every pose
       gets the triangle bound ``worst_case``; with ``bound="corner_max"``
       (the default of ``"auto"`` up to :data:`AUTO_CORNER_PARAMETERS`
       toleranced parameters) the poses whose triangle bound exceeds r or
       ranks them among a chunk's ``pool`` best also get the linear model's
       exact worst case ``corner_max``, which then ranks and counts (a pose
       whose triangle bound is within r cannot exceed r by corners), wherever
       a cheaper upper bound says it can change the count or the pool
       (:func:`_corner_scores`). The ``pool`` best poses are kept across chunks.
    2. Check exactly (:func:`robotol.core.serial.check.scan_pose` at ``levels``) the
       ``candidates`` best poses, diversified (no two closer than
       ``separation`` in joint space scaled to [0, 1] per joint), and the
       study's survey poses that lie inside the ranges (a revolute joint
       without limits taken modulo 2π).
    3. From the ``refine`` worst of those, maximise the exact distance at
       ``refine_levels`` (2 = the corners, fast) by the bounded local ascent
       :func:`robotol.core.optimize.polish.polish_maximum` over q (at most
       ``max_evaluations`` checks each, or one simplex step more), and check the end points
       exactly at ``levels``.

    Parameters
    ----------
    study : RobotStudy
        Robot with tolerances, radius r (mm) and survey poses.
    samples : int
        Poses screened (10^5 or more for a 6R robot).
    candidates : int
        Screened poses checked exactly.
    levels : int
        Levels per parameter of the exact checks (3 = the paper's).
    seed : int or None
        Seed of the screen's poses.
    progress : callable, optional
        ``progress(done, total) -> bool`` over the whole job (1000 steps);
        False cancels (:class:`core.Cancelled`).

    Returns
    -------
    WorkspaceResult
        The worst pose found is a lower bound of the true worst over the
        ranges: it is a real pose, checked exactly.
    """
    robot = study.robot
    _check_search_arguments(samples, candidates, levels, refine, refine_levels, max_evaluations)
    samples, candidates, levels = int(samples), int(candidates), int(levels)
    ids, centre, half = tolerance_vectors(robot)
    lower, upper = joint_ranges(robot)
    limit = study.max_angle
    model = _LinearModel(robot, ids, centre, half, resolve_bound(bound, len(ids)), lower, upper,
                         angle_weight=None if limit is None else study.radius / limit)
    rng = np.random.default_rng(seed)

    screen = _screen(model, study.radius, samples, max(int(pool), candidates), rng,
                     wrap_progress(progress, 0.0, 0.45))
    chosen = _diversified_top(screen.pool_q, screen.pool_score, lower, upper, candidates, separation)
    starts = [(screen.pool_q[i], float(screen.pool_score[i]), "screen") for i in chosen]
    if include_survey:
        starts += _survey_starts(model, study.poses)
    checked = _check_exactly(model, starts, study.radius, levels=levels,
                             max_combinations=max_combinations,
                             progress=wrap_progress(progress, 0.45, 0.6), max_angle=limit)
    refined, evaluations = _local_search(
        model, checked, study.radius, samples=samples, refine=refine, refine_levels=refine_levels,
        levels=levels, max_evaluations=max_evaluations, max_combinations=max_combinations,
        progress=progress, max_angle=limit)
    checked = sorted(checked + refined, key=lambda item: -model.score(item[0]))
    by_angle = by_distance = None
    if limit is not None:
        by_angle = max((c for c, _ in checked), key=lambda c: c.max_angle or 0.0)
        by_distance = max((c for c, _ in checked), key=lambda c: c.max_distance)
    report(progress, 1000, 1000)
    return WorkspaceResult(
        robot=robot.name, radius=study.radius, levels=levels, worst=checked[0][0],
        screened=samples, exceeding=screen.exceeding,
        exceeding_worst_case=screen.exceeding_worst_case, bound=model.kind,
        max_bound=screen.max_bound, candidates=tuple(c for _, c in checked),
        evaluations=evaluations, seed=seed, angle_limit=limit, worst_angle=by_angle,
        worst_distance=by_distance,
    )



# ---- Search, then map


def default_map_joints(dof: int) -> tuple[int, int]:
    """Joints (from 1) the accuracy map shows first: 2 and 3 (:data:`DEFAULT_MAP_JOINTS`), or 1 and 2.

    For a 6R arm the first joint turns the whole arm about the base axis and
    the wrist joints carry short levers, so joints 2 and 3 move the tool point
    farthest and decide most of the error (robot A: the worst poses differ
    mainly in q2 and q3, docs/workspace.md). A 2-joint robot maps both.
    """
    if dof < 2:
        raise ValueError(f"an accuracy map needs a robot with at least 2 joints, got {dof}")
    return DEFAULT_MAP_JOINTS if dof >= max(DEFAULT_MAP_JOINTS) else (1, 2)


@dataclass(frozen=True)
class WorkspaceVerification:
    """The worst-pose search over the joint ranges and the accuracy map at the worst pose found.

    Attributes
    ----------
    workspace : WorkspaceResult
    accuracy_map : AccuracyMap
        The other joints at ``workspace.worst_q``.
    """

    workspace: WorkspaceResult
    accuracy_map: AccuracyMap

    @property
    def passed(self) -> bool:
        """True if no combination at the worst pose found lies outside r."""
        return self.workspace.passed

    def to_dict(self) -> dict[str, object]:
        """Plain data (JSON types) of the search and of the accuracy map."""
        return {"workspace": self.workspace.to_dict(), "accuracy_map": self.accuracy_map.to_dict()}


def verify_workspace(
    study: RobotStudy,
    *,
    samples: int = DEFAULT_SAMPLES,
    levels: int = 3,
    seed: int | None = DEFAULT_SEED,
    max_combinations: int = DEFAULT_MAX_COMBINATIONS,
    map_joints: tuple[int, int] | None = None,
    map_steps: int = DEFAULT_MAP_STEPS,
    progress: ProgressCallback | None = None,
) -> WorkspaceVerification:
    """Search the joint ranges for the worst pose, then map the error over two joints there.

    Parameters
    ----------
    study : RobotStudy
        Robot with tolerances, radius r (mm) and survey poses.
    samples, levels, seed, max_combinations
        Of :func:`find_worst_pose`.
    map_joints : (int, int), optional
        Joints (from 1) on the map's x and y axes (default :func:`default_map_joints`).
    map_steps : int
        Grid points per axis of :func:`accuracy_map`.
    progress : callable, optional
        ``progress(done, total) -> bool`` over both (the search takes
        :data:`SEARCH_PROGRESS_SHARE`); False cancels (:class:`core.Cancelled`).

    Returns
    -------
    WorkspaceVerification
    """
    joint_x, joint_y = default_map_joints(study.robot.dof) if map_joints is None else map_joints
    workspace = find_worst_pose(study, samples=samples, levels=levels, seed=seed,
                                max_combinations=max_combinations,
                                progress=wrap_progress(progress, 0.0, SEARCH_PROGRESS_SHARE))
    amap = accuracy_map(study, joint_x, joint_y, steps=map_steps, q=workspace.worst_q,
                        progress=wrap_progress(progress, SEARCH_PROGRESS_SHARE, 1.0))
    return WorkspaceVerification(workspace=workspace, accuracy_map=amap)


__all__ = [
    "AUTO_CORNER_PARAMETERS", "CORNER_BLOCK_ELEMENTS", "DEFAULT_MAP_JOINTS", "DEFAULT_MAP_STEPS",
    "DEFAULT_SAMPLES", "DEFAULT_SEED", "MAX_CORNER_PARAMETERS", "SCREEN_CHUNK",
    "SEARCH_PROGRESS_SHARE", "AccuracyMap", "BoundKind", "WorkspaceCandidate", "WorkspaceResult",
    "WorkspaceVerification", "accuracy_map", "corner_max_bound", "default_map_joints",
    "find_worst_pose", "verify_workspace", "worst_case_bound",
]
