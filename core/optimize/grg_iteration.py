"""The reduced-gradient iteration of :func:`robotol.core.optimize.grg.minimize_grg` (steps 3–6 of its method).

Internal to :mod:`robotol.core.optimize.grg`. One :class:`ReducedGradientRun` iterates on a
scaled problem (``value, grad, cons, jac`` over ``z``, bounds ``lo <= z <= hi``):
per iteration it chooses a basis and forms the reduced gradient, picks a BFGS
direction on the superbasics, runs a projected line search whose trial points are
restored onto the constraints by Newton steps on the basics, and updates the BFGS
inverse Hessian at the accepted point.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import scipy.linalg

from robotol.core.progress import ProgressCallback, report

FEAS_TOL = 1e-10  # scaled constraint residual accepted as feasible
BOUND_TOL = 1e-12  # scaled distance under which a variable counts as at its bound
_NEWTON_MAXITER = 12
_LS_MAXITER = 40
_LAND_MAXITER = 30

Array = np.ndarray
#: scipy.linalg.lu_factor's ``(lu, piv)`` of a basis matrix.
LUFactors = tuple[np.ndarray, np.ndarray]


class ScaledFunctions(Protocol):
    """What the iteration needs of a scaled problem (:class:`optimize.grg_problem.ScaledProblem`)."""

    def value(self, z: Array) -> float:
        """The scaled objective at ``z``."""
        ...

    def grad(self, z: Array) -> Array:
        """Gradient of :meth:`value`, shape (N,)."""
        ...

    def cons(self, z: Array) -> Array:
        """The scaled equality constraints at ``z``, shape (m,); 0 when feasible."""
        ...

    def jac(self, z: Array) -> Array:
        """Jacobian of :meth:`cons`, shape (m, N)."""
        ...

    def x_of(self, z: Array) -> Array:
        """The user's variables (their units) of the scaled point ``z``."""
        ...

    @property
    def is_slack(self) -> Array:
        """Mask of the slack columns, shape (N,): slacks of inactive rows are basic."""
        ...


def lu_factor(matrix: np.ndarray) -> LUFactors:
    """LU of a basis matrix, without scipy's LinAlgWarning.

    An exactly singular pivot gives non-finite steps that the callers already
    reject, so the warning is not news.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", scipy.linalg.LinAlgWarning)
        return scipy.linalg.lu_factor(matrix)


def at_bounds(z: Array, lo: Array, hi: Array) -> tuple[Array, Array]:
    """Masks of the components of ``z`` at their lower and upper bounds (within ``BOUND_TOL``)."""
    with np.errstate(invalid="ignore"):
        atlo = z <= lo + BOUND_TOL * np.maximum(1.0, np.abs(np.where(np.isfinite(lo), lo, 0)))
        athi = z >= hi - BOUND_TOL * np.maximum(1.0, np.abs(np.where(np.isfinite(hi), hi, 0)))
    return atlo, athi


def choose_basis(J: Array, z: Array, lo: Array, hi: Array, prev: Array | None,
                 slack: Array) -> Array:
    """Pick one basic column per row: the slack of every inactive row, then by pivoted QR.

    ``slack`` (bool, one per column) marks the slack-like columns, each a unit column
    ``+-e_i`` of a single row ``i`` (slacks, phase-1 artificials). A row whose slack is
    off its bound (an inactive inequality, or a violated row in phase 1) takes that
    slack as its basic variable; the other rows (equalities, active inequalities) get
    theirs by QR with column pivoting on their rows of ``J``, the columns weighted by
    the distance of each variable to its nearest bound, so that variables at a bound
    are chosen only when the Jacobian needs them. The previous basis is kept while it
    still holds every such slack, stays well conditioned and its variables stay away
    from their bounds.
    """
    m, N = J.shape
    dist = np.minimum(z - lo, hi - z)
    off = dist > BOUND_TOL * np.maximum(1.0, np.abs(z))
    # distances are in scaled units (variables ~1, slacks in units of their row's
    # gradient), so they compare across x and slacks; capped so far is simply "far"
    w = np.where(off, np.minimum(dist, 10.0), 0.0)
    free_slacks = np.flatnonzero(slack & off)
    slack_row = np.argmax(np.abs(J[:, free_slacks]), axis=0) if m else free_slacks
    # a basic slack may come close to 0 (the line search lands it there); other basics may not
    if (prev is not None and np.all(np.where(slack[prev], off[prev], w[prev] >= 0.1))
            and np.linalg.cond(J[:, prev]) < 1e8):
        held = set(slack_row[np.isin(free_slacks, prev)].tolist())
        if held == set(slack_row.tolist()):
            return prev
    by_row: dict[int, int] = {}
    for k in np.argsort(-dist[free_slacks], kind="stable"):  # the farthest slack of each row
        by_row.setdefault(int(slack_row[k]), int(free_slacks[k]))
    basic_slacks = np.array(sorted(by_row.values()), dtype=int)
    rows = np.setdiff1d(np.arange(m), np.array(sorted(by_row), dtype=int))
    cols = np.setdiff1d(np.arange(N), basic_slacks)
    if cols.size >= rows.size:
        sub = J[np.ix_(rows, cols)]
        for weights in (w[cols], np.maximum(w[cols], 1e-3), np.ones(cols.size)):
            if rows.size:
                _, piv = scipy.linalg.qr(sub * weights, mode="r", pivoting=True)
                picked = cols[piv[: rows.size]]
            else:
                picked = np.zeros(0, int)
            basis = np.sort(np.concatenate([basic_slacks, picked]))
            if np.linalg.cond(J[:, basis]) < 1e10:
                return basis
    for weights in (w, np.maximum(w, 1e-3), np.ones_like(w)):
        _, piv = scipy.linalg.qr(J * weights, mode="r", pivoting=True)
        basis = np.sort(piv[:m])
        if np.linalg.cond(J[:, basis]) < 1e10:
            return basis
    raise np.linalg.LinAlgError("constraint Jacobian is rank deficient")


@dataclass
class SearchStep:
    """What a line-search trial needs from the current iterate."""

    z: Array
    f: float
    Sidx: Array
    dS: Array
    basis: Array
    lu: LUFactors | None  # None without basic variables
    J: Array
    r: Array


@dataclass
class _Iterate:
    """What one run carries from an iteration to the next (scaled problem)."""

    z: Array
    f: float
    g: Array
    J: Array
    pi: Array  # multipliers of the basis at the last reduced-gradient step
    basis: Array | None = None
    H: Array | None = None  # BFGS inverse Hessian on the superbasics ``S_prev``
    S_prev: Array | None = None
    gamma: float | None = None  # scale of a fresh ``H = gamma * I``
    last_step: float = 0.0  # caller-unit length of the last accepted step
    force_reset: bool = False
    stalls: int = 0
    it: int = 0


@dataclass(frozen=True)
class _Reduced:
    """Basis factors and reduced gradient at the current iterate."""

    changed: bool  # the basis differs from the previous iteration's
    basis: Array  # basic variables (also stored as ``_Iterate.basis``)
    lu: LUFactors | None  # None without basic variables
    r: Array  # reduced gradient, 0 on the basics
    Sidx: Array  # superbasic variables
    rabs: float  # infinity norm of r on the superbasics
    rg: float  # the convergence measure: projected reduced gradient, relative


class _Stop(Exception):
    """Ends a run with ``ok`` and ``message``: a control-flow signal, not an error."""

    def __init__(self, ok: bool, message: str) -> None:
        super().__init__(message)
        self.ok, self.message = ok, message


class ReducedGradientRun:
    """One GRG run on a scaled problem (``value, grad, cons, jac`` over ``z``)."""

    def __init__(self, P: ScaledFunctions, lo: Array, hi: Array, tol: float,
                 progress: ProgressCallback | None, maxiter: int) -> None:
        self.P, self.lo, self.hi, self.tol = P, lo, hi, tol
        self.progress, self.maxiter = progress, maxiter
        self.rescale: Callable[[Array, float], bool] | None = None

    def run(self, z: Array, done0: int, target: float | None,
            record: Callable[[int, Array, float, float, float], None] | None
            ) -> tuple[Array, bool, str, int, Array, Array | None]:
        """Iterate from the feasible ``z``; return ``(z, ok, message, nit, pi, basis)``."""
        P = self.P
        z = z.copy()
        f = P.value(z)
        g = P.grad(z)
        J = P.jac(z)
        s = _Iterate(z=z, f=f, g=g, J=J, pi=np.zeros(J.shape[0]))
        try:
            while True:
                report(self.progress, done0 + s.it, self.maxiter)
                red = self._reduced_gradient(s)
                if record is not None:
                    record(s.it, s.z, s.f, s.last_step, red.rg)
                self._stop_if_done(s, red, done0, target)
                dS, fresh = self._direction(s, red)
                st = SearchStep(z=s.z, f=s.f, Sidx=red.Sidx, dS=dS, basis=red.basis, lu=red.lu, J=s.J,
                                r=red.r)
                accepted = self._line_search(st, fresh)
                if accepted is None:
                    if not fresh:
                        s.force_reset = True
                        s.it += 1
                        continue
                    ok = red.rg <= np.sqrt(self.tol)
                    raise _Stop(ok, "converged to limited accuracy (line search stalled)" if ok
                                else "line search failed to decrease the objective")
                self._accept(s, red, accepted, fresh)
        except _Stop as stop:
            return s.z, stop.ok, stop.message, s.it, s.pi, s.basis

    # -- steps 3–4: basis and reduced gradient

    def _reduced_gradient(self, s: _Iterate) -> _Reduced:
        """Choose the basis (restoring feasibility if it drifted) and form the reduced gradient."""
        P, lo, hi = self.P, self.lo, self.hi
        m, N = s.J.shape
        if m:
            try:
                new_basis = choose_basis(s.J, s.z, lo, hi, s.basis, P.is_slack)
            except np.linalg.LinAlgError as exc:
                raise _Stop(False, str(exc)) from None
            changed = s.basis is None or not np.array_equal(new_basis, s.basis)
            s.basis = basis = new_basis
            lu = lu_factor(s.J[:, basis])
            if float(np.max(np.abs(P.cons(s.z)))) > FEAS_TOL:
                if not self._restore(s.z, basis, lu):
                    raise _Stop(False, "lost feasibility and could not restore it")
                s.f, s.g, s.J = P.value(s.z), P.grad(s.z), P.jac(s.z)
                lu = lu_factor(s.J[:, basis])
            s.pi = scipy.linalg.lu_solve(lu, s.g[basis], trans=1)
            r = s.g - s.J.T @ s.pi
            r[basis] = 0.0
            nonbasic = np.ones(N, bool)
            nonbasic[basis] = False
        else:
            changed = s.basis is None
            s.basis = basis = np.zeros(0, int)
            lu = None
            r = s.g.copy()
            nonbasic = np.ones(N, bool)
        z = s.z
        atlo, athi = at_bounds(z, lo, hi)
        # non-basics at a bound whose reduced gradient points outward are held fixed
        S = nonbasic & ~((atlo & (r > 0)) | (athi & (r < 0)) | (atlo & athi))
        Sidx = np.flatnonzero(S)
        rabs = float(np.max(np.abs(r[Sidx]))) if Sidx.size else 0.0
        rg = (float(np.max(np.abs(r[Sidx]) * np.maximum(1.0, np.abs(z[Sidx]))))
              / max(1.0, abs(s.f))) if Sidx.size else 0.0
        return _Reduced(changed=changed, basis=basis, lu=lu, r=r, Sidx=Sidx, rabs=rabs, rg=rg)

    def _stop_if_done(self, s: _Iterate, red: _Reduced, done0: int, target: float | None) -> None:
        """Raise :class:`_Stop` on a reached target, a wanted rescale, convergence or maxiter."""
        if target is not None and s.f <= target:
            raise _Stop(True, "target reached")
        if self.rescale is not None and s.it > 0 and self.rescale(s.z, s.f):
            raise _Stop(False, "rescale")
        if red.rg <= self.tol:
            raise _Stop(True, "converged: projected reduced gradient below tol")
        if s.it >= self.maxiter - done0:
            raise _Stop(False, "maximum number of iterations reached")

    # -- step 5: search direction, line search, BFGS update

    def _direction(self, s: _Iterate, red: _Reduced) -> tuple[Array, bool]:
        """``dS = -H r`` on the superbasics; ``fresh`` when ``H`` is (re)set to a scaled identity."""
        Sidx = red.Sidx
        rS = red.r[Sidx]
        if s.gamma is None:
            s.gamma = 0.1 / red.rabs
        fresh = False
        if red.changed or s.force_reset or s.H is None or s.S_prev is None:
            s.H = s.gamma * np.eye(Sidx.size)
            fresh = True
        else:
            s.H = _carry_over(s.H, s.S_prev, Sidx, s.gamma)
        s.force_reset = False
        dS = -s.H @ rS
        if dS @ rS >= -1e-12 * np.linalg.norm(dS) * np.linalg.norm(rS):
            s.H = s.gamma * np.eye(Sidx.size)
            dS = -s.gamma * rS
            fresh = True
        return dS, fresh

    def _line_search(self, st: SearchStep, fresh: bool) -> tuple[Array, float, float] | None:
        """Projected backtracking (Armijo) search along ``st.dS``: ``(z, f, alpha)`` or None."""
        f = st.f
        alpha = 1.0
        accepted = None
        landings = 0
        over: tuple[float, float] | None = None  # shortest step seen to push a basic out, its gap
        for _ in range(_LS_MAXITER):
            kind, out = self._trial(alpha, st)
            if kind in ("restore", "nan"):
                alpha *= 0.25
            elif kind == "basic":
                landings += 1
                if over is None or alpha < over[0]:
                    over = (alpha, out[1])
                shrink = out[0] if landings <= 6 else 0.5
                alpha *= min(max(shrink, 0.0), 0.999999) if landings <= 6 else 0.5
            else:
                zt, ft, slope = out
                if slope >= 0:
                    break
                if ft <= f + 1e-4 * slope:
                    accepted = (zt, ft, alpha)
                    break
                denom = 2.0 * (ft - f - slope)
                quad = -slope * alpha / denom if denom > 0 else 0.5 * alpha
                alpha = min(max(quad, 0.1 * alpha), 0.5 * alpha)
            if alpha < 1e-18:
                break
        if accepted is not None and over is not None and accepted[2] < over[0]:
            accepted = self._land(st, accepted, *over)
        if accepted is not None and fresh and accepted[2] == 1.0 and landings == 0:
            # steepest-descent step accepted at once: try longer ones
            for _ in range(8):
                kind, out = self._trial(4.0 * accepted[2], st)
                if kind != "ok" or out[1] >= accepted[1] or out[2] >= 0:
                    break
                accepted = (out[0], out[1], 4.0 * accepted[2])
        return accepted

    def _land(self, st: SearchStep, accepted: tuple[Array, float, float], a_out: float,
              gap_out: float) -> tuple[Array, float, float]:
        """Lengthen an accepted step up to where a basic variable reaches its bound.

        With nonlinear rows the linear estimate of that step falls short, and a step
        ending just inside the bound leaves the basis unchanged for the next iteration,
        which then crawls. Regula falsi (Illinois) on the smallest signed distance of a
        basic variable to its bound, between the accepted step (inside) and ``a_out``
        (``gap_out < 0``, outside); each trial is kept only if ``f`` does not rise.
        """
        zt, ft, a_in = accepted
        gap_in = self._basic_gap(zt, st.basis)
        fa, fb = gap_in, gap_out  # interpolation values (Illinois halves a retained one)
        last = ""
        for _ in range(_LAND_MAXITER):
            if gap_in <= BOUND_TOL or a_out - a_in <= 1e-15 * a_out:
                break
            a = a_in + (a_out - a_in) * fa / (fa - fb)
            kind, out = self._trial(a, st)
            if kind == "ok":
                if out[1] > ft:
                    break
                zt, ft, a_in = out[0], out[1], a
                gap_in = fa = self._basic_gap(zt, st.basis)
                if last == "in":
                    fb *= 0.5
                last = "in"
            elif kind == "basic":
                a_out, fb = a, out[1]
                if last == "out":
                    fa *= 0.5
                last = "out"
            else:
                break
        return zt, ft, a_in

    def _basic_gap(self, z: Array, basis: Array) -> float:
        """Smallest distance of a basic variable to its nearer bound (scaled units)."""
        return float(np.min(np.minimum(z[basis] - self.lo[basis], self.hi[basis] - z[basis])))

    def _accept(self, s: _Iterate, red: _Reduced, accepted: tuple[Array, float, float],
                fresh: bool) -> None:
        """Move to the accepted point, update ``H``; raise :class:`_Stop` after three stalls."""
        P = self.P
        zt, ft, _ = accepted
        gt, Jt = P.grad(zt), P.jac(zt)
        self._bfgs_update(s, red, zt, gt, Jt, fresh)
        z, f = s.z, s.f
        step = float(np.max(np.abs(zt - z)))
        df = abs(f - ft)
        s.stalls = s.stalls + 1 if (step <= 1e-14 * max(1.0, float(np.max(np.abs(z))))
                                    and df <= 1e-15 * max(1.0, abs(f))) else 0
        s.last_step = float(np.linalg.norm(P.x_of(zt) - P.x_of(z)))
        s.z, s.f, s.g, s.J = zt, ft, gt, Jt
        s.S_prev = red.Sidx
        s.it += 1
        if s.stalls >= 3:
            ok = red.rg <= np.sqrt(self.tol)
            raise _Stop(ok, "converged to limited accuracy (no further progress)" if ok
                        else "stopped: no further progress")

    def _bfgs_update(self, s: _Iterate, red: _Reduced, zt: Array, gt: Array, Jt: Array,
                     fresh: bool) -> None:
        """BFGS update of the reduced inverse Hessian from ``s.z`` to ``zt``, same basis."""
        Sidx = red.Sidx
        rt: Array | None
        if s.J.shape[0]:
            try:
                lut = lu_factor(Jt[:, red.basis])
                pit = scipy.linalg.lu_solve(lut, gt[red.basis], trans=1)
                rt = gt - Jt.T @ pit
            except (ValueError, np.linalg.LinAlgError):
                rt = None
        else:
            rt = gt
        if rt is None:
            return
        sv = (zt - s.z)[Sidx]
        yv = (rt - red.r)[Sidx]
        sy = float(sv @ yv)
        if sy > 1e-12 * np.linalg.norm(sv) * np.linalg.norm(yv) and sy > 0:
            s.gamma = sy / float(yv @ yv)
            H = s.gamma * np.eye(Sidx.size) if fresh else s.H
            assert H is not None  # _direction set H before this step
            rho_ = 1.0 / sy
            V = np.eye(Sidx.size) - rho_ * np.outer(sv, yv)
            s.H = V @ H @ V.T + rho_ * np.outer(sv, sv)

    # -- Newton restoration and one line-search trial

    # Newton restoration of the basic variables, with a chord Jacobian refreshed on need
    def _restore(self, zt: Array, basis: Array, lu: LUFactors | None) -> bool:
        P = self.P
        with np.errstate(all="ignore"):
            c = P.cons(zt)
            res = float(np.max(np.abs(c))) if c.size else 0.0
            refreshed = False
            for _ in range(_NEWTON_MAXITER):
                if not np.isfinite(res):
                    return False
                if res <= FEAS_TOL:
                    return True
                zt[basis] -= scipy.linalg.lu_solve(lu, c)
                c = P.cons(zt)
                new = float(np.max(np.abs(c)))
                if not np.isfinite(new):
                    return False
                if new > 0.25 * res:
                    if new > 2.0 * res and refreshed:
                        return False
                    Jt = P.jac(zt)
                    if not np.all(np.isfinite(Jt)):
                        return False
                    lu = lu_factor(Jt[:, basis])
                    refreshed = True
                res = new
            return res <= FEAS_TOL

    def _trial(self, alpha: float, st: SearchStep) -> tuple[str, Any]:
        """Evaluate the line-search point at step ``alpha``; return ``(status, payload)``."""
        lo, hi, S, B = self.lo, self.hi, st.Sidx, st.basis
        zt = st.z.copy()
        zt[S] = np.clip(st.z[S] + alpha * st.dS, lo[S], hi[S])
        dN = zt - st.z
        if B.size:
            zt[B] = st.z[B] - scipy.linalg.lu_solve(st.lu, st.J[:, S] @ dN[S])
            if not self._restore(zt, B, st.lu):
                return "restore", None
            zb, lb, hb = zt[B], lo[B], hi[B]
            over = np.maximum(lb - zb, zb - hb)
            if np.any(over > 0):
                if np.max(over) <= 1e-12:
                    zt[B] = np.clip(zb, lb, hb)
                else:
                    move = np.abs(zb - st.z[B])
                    room = np.where(zb < lb, st.z[B] - lb, hb - st.z[B])
                    viol = over > 0
                    theta = float(np.min(np.maximum(room[viol], 0.0) / move[viol]))
                    return "basic", (theta, -float(np.max(over)))
        with np.errstate(all="ignore"):
            ft = self.P.value(zt)
        if not np.isfinite(ft):
            return "nan", None
        return "ok", (zt, ft, float(st.r[S] @ dN[S]))


def _carry_over(H: Array, S_prev: Array, Sidx: Array, gamma: float) -> Array:
    """``H`` on the new superbasics ``Sidx``: the block of those also in ``S_prev``, else ``gamma I``."""
    pos = {j: k for k, j in enumerate(S_prev)}
    Hn = gamma * np.eye(Sidx.size)
    keep = [(a, pos[j]) for a, j in enumerate(Sidx) if j in pos]
    if keep:
        ia = np.array([a for a, _ in keep])
        ib = np.array([b for _, b in keep])
        Hn[np.ix_(ia, ia)] = H[np.ix_(ib, ib)]
    return Hn


__all__ = ["BOUND_TOL", "FEAS_TOL", "ReducedGradientRun", "ScaledFunctions", "SearchStep", "at_bounds",
           "choose_basis", "lu_factor"]
