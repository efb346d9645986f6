"""Damped Newton for stationary points of an NGSolve energy form (``Variation``).

Given the residual R(U) = dPi/dU and its tangent K(U) = d^2 Pi/dU^2 assembled by NGSolve, each
iteration solves K dU = -R on the free DOFs and takes U <- U + alpha dU, with alpha halved from 1
until the merit m(U) = max_i |w_i R_i| (w_i = 1 / scale of DOF i: force scale for displacement
rows, volume scale for constraint rows) drops (backtracking on the residual, valid for saddle
points too). Converged when m <= tol; stopped as "stalled" when m has not fallen by a factor STALL_RATIO
over STALL_WINDOW iterations (a converging Newton gains orders of magnitude there). The solver returns a :class:`NewtonResult`; it never prints.

Tangent reuse (modified Newton, ``reuse`` = rho > 0): a factorised tangent K(U_k) is kept by the
:class:`DirectSolver` and used again, also in the next load step, as long as every iteration
taken with it, the first included, is a full step (alpha = 1) that reduces the merit by at least
the factor rho (m_new <= rho m); an iteration that contracts less, or whose line search fails,
drops it, and the next one assembles and factorises afresh. A solve that fails with reuse is
repeated from its start as full Newton (an arc-length step is not: :func:`ngrve.arclength.step`).
Assembling the tangent (second derivatives of the energy by NGSolve) and factorising it cost
about 10 times a residual evaluation here (nominal wedge: 20 ms and 18 ms against 3 ms), so a
chord iteration that contracts by rho <= 0.25 is cheaper than a Newton iteration that would
gain the same.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

log = logging.getLogger(__name__)

INVERSES = ("sparsecholesky", "pardiso", "umfpack")
# give up when the merit has not fallen by STALL_RATIO over STALL_WINDOW iterations
STALL_WINDOW = 5
STALL_RATIO = 0.3


@dataclass(frozen=True)
class NewtonResult:
    converged: bool
    iterations: int
    residual: float        # final merit, scaled (dimensionless, compared with tol)
    reason: str            # "converged" | "max_iterations" | "line_search" | "stalled" | "not_finite" | "singular"
    factorizations: int


class DirectSolver:
    """Factorises tangents with the first direct solver that gives a finite, accurate solve.

    ``inverse="auto"`` tries sparsecholesky (fastest on the symmetric indefinite Taylor-Hood
    tangents when it works; being an LDL^T without pivoting it can meet a zero pivot), then
    pardiso (needs the ``fast`` extra, mkl), then umfpack. A solve counts as failed when it
    raises, gives non-finite values, or leaves a relative linear residual above ``check_tol``.
    A solver that failed is passed over for the next RETRY_AFTER factorisations, twice as many
    after each further failure (and RETRY_AFTER again after a success), then tried again: one
    near-singular tangent (an unstable detachment) does not leave the rest of the run on the
    slowest solver. The last candidate is never passed over.

    Each solver's factorisation object is kept and refactorised in place (``Update()``) when the
    next tangent is the same matrix on the same free DOFs (the sparsity pattern is that of the
    form, fixed for a run): the fill-reducing ordering and symbolic analysis are then done once
    per run, not once per tangent (nominal wedge, 3813 DOFs, 2 threads: sparsecholesky 18 ms
    against 30 ms a tangent, pardiso 20 ms against 86 ms). A factorisation that raises is
    dropped and made afresh next time.
    """

    RETRY_AFTER = 4

    def __init__(self, inverse: str = "auto", check_tol: float = 1e-6):
        if inverse != "auto" and inverse not in INVERSES:
            raise ValueError(f"inverse: unknown {inverse!r} (allowed: auto, {', '.join(INVERSES)})")
        self.candidates = list(INVERSES) if inverse == "auto" else [inverse]
        self.check_tol = check_tol
        self.factorizations = 0
        self.kept = None  # a checked inverse kept for tangent reuse (see the module docstring)
        # (factorisation count, vector) solved with the kept inverse by a caller (arclength)
        self.kept_border: tuple = (-1, None)
        self.last = ""  # the solver of the last successful factorisation
        self.used = {name: 0 for name in self.candidates}  # successful factorisations per solver
        self._skip = {name: 0 for name in self.candidates}  # factorisations still to pass over
        self._backoff = {name: self.RETRY_AFTER for name in self.candidates}
        # per solver: (matrix, free-DOF mask, factorisation) to refactorise in place
        self._factorizations: dict[str, tuple] = {}
        # wall time (s) spent per kind of work, for benchmarks
        self.timings = {"assemble": 0.0, "residual": 0.0, "factor": 0.0, "solve": 0.0}

    @property
    def name(self) -> str:
        """The solver most used so far (the first candidate before any factorisation)."""
        return max(self.candidates, key=lambda n: self.used[n]) if any(self.used.values()) else self.candidates[0]

    def solve(self, mat, freedofs, rhs, out) -> bool:
        """out <- K^-1 rhs on the free DOFs; False if every candidate failed. The inverse is
        kept (``kept``) for tangent reuse."""
        self.kept = self.factor(mat, freedofs, rhs, out)
        return self.kept is not None

    def solve_kept(self, rhs, out) -> None:
        """out <- K^-1 rhs with the kept inverse (a back-substitution)."""
        t0 = time.perf_counter()
        out.data = self.kept * rhs
        self.timings["solve"] += time.perf_counter() - t0

    def factor(self, mat, freedofs, rhs, out):
        """A checked inverse of ``mat`` on the free DOFs, kept for more right-hand sides, with
        ``out`` <- K^-1 ``rhs`` (the solve that checks it); None if every candidate failed."""
        free = np.array(list(freedofs), dtype=bool)
        check = rhs.CreateVector()
        for name in self.candidates:
            if self._skip[name] > 0 and name != self.candidates[-1]:
                self._skip[name] -= 1
                continue
            try:
                t0 = time.perf_counter()
                inv = self._factorise(name, mat, freedofs, free)
                t1 = time.perf_counter()
                self.factorizations += 1
                out.data = inv * rhs
                self.timings["factor"] += t1 - t0
                self.timings["solve"] += time.perf_counter() - t1
                x = out.FV().NumPy()
                if np.all(np.isfinite(x)):
                    check.data = mat * out - rhs
                    c, b = check.FV().NumPy()[free], rhs.FV().NumPy()[free]
                    if np.linalg.norm(c) <= self.check_tol * max(np.linalg.norm(b), 1e-300):
                        self.last = name
                        self.used[name] += 1
                        self._backoff[name] = self.RETRY_AFTER
                        return inv
                log.info("direct solver %s gave an inaccurate solve; trying the next", name)
            except Exception as exc:  # NGSolve raises plain Exceptions from factorisations
                log.info("direct solver %s failed (%s); trying the next", name, exc)
                self._factorizations.pop(name, None)
            self._skip[name] = self._backoff[name]
            self._backoff[name] *= 2
        return None

    def _factorise(self, name, mat, freedofs, free: np.ndarray):
        """The factorisation of ``mat`` by solver ``name``: the kept one refactorised in place if
        it was made for this matrix and these free DOFs, else a new one (then kept)."""
        kept = self._factorizations.get(name)
        if kept is not None and kept[0] is mat and np.array_equal(kept[1], free):
            kept[2].Update()
            return kept[2]
        inv = mat.Inverse(freedofs, inverse=name)
        self._factorizations[name] = (mat, free, inv)
        return inv


def dof_weights(space, scales: dict[int, float]) -> np.ndarray:
    """Per-DOF weights 1 / scale for the components of a compound space."""
    w = np.ones(space.ndof)
    for comp, scale in scales.items():
        r = space.Range(comp)
        w[r.start:r.stop] = 1.0 / scale
    return w


def solve(form, gfu, freedofs, weights: np.ndarray, tol: float = 1e-8, max_iterations: int = 30,
          linear: DirectSolver | None = None, min_alpha: float = 1.0 / 64, reuse: float = 0.0,
          callback: Callable[[int, float, float], None] | None = None,
          line_search: bool = True) -> NewtonResult:
    """Damped Newton on ``form`` (a BilinearForm holding a ``Variation``) from ``gfu``.

    ``weights`` scales the residual rows (see :func:`dof_weights`); ``linear`` is kept by the
    caller across solves so that its choice of direct solver (and a kept tangent) sticks;
    ``reuse`` is the contraction factor rho of tangent reuse (0: a fresh tangent every
    iteration); ``callback(it, merit, alpha)`` is called after every iteration;
    ``line_search=False`` is plain Newton (full steps whatever the residual does).
    ``max_iterations`` bounds the fresh tangents; iterations with a kept one are bounded by
    three times as many in all.
    """
    linear = linear or DirectSolver()
    if reuse <= 0:
        return _solve(form, gfu, freedofs, weights, tol, max_iterations, linear, min_alpha, 0.0, callback,
                      line_search)
    start = gfu.vec.CreateVector()
    start.data = gfu.vec
    first = _solve(form, gfu, freedofs, weights, tol, max_iterations, linear, min_alpha, reuse, callback,
                   line_search)
    if first.converged:
        return first
    log.debug("newton with tangent reuse failed (%s); full Newton from the start", first.reason)
    gfu.vec.data = start
    linear.kept = None
    again = _solve(form, gfu, freedofs, weights, tol, max_iterations, linear, min_alpha, 0.0, callback,
                   line_search)
    return NewtonResult(again.converged, first.iterations + again.iterations, again.residual,
                        again.reason, first.factorizations + again.factorizations)


def _solve(form, gfu, freedofs, weights, tol, max_iterations, linear, min_alpha, reuse, callback,
           line_search=True):
    start = linear.factorizations
    free = np.array(list(freedofs), dtype=bool)
    res = gfu.vec.CreateVector()
    du = gfu.vec.CreateVector()
    u0 = gfu.vec.CreateVector()
    if reuse <= 0:
        linear.kept = None

    def merit() -> float:
        t0 = time.perf_counter()
        form.Apply(gfu.vec, res)
        linear.timings["residual"] += time.perf_counter() - t0
        r = res.FV().NumPy()
        m = float(np.max(np.abs(weights[free] * r[free]))) if free.any() else 0.0
        return m if math.isfinite(m) else math.inf

    def result(converged, it, m, reason):
        return NewtonResult(converged, it, m, reason, linear.factorizations - start)

    m = merit()
    merits = [m]
    fresh_count = it = 0
    while True:
        if m <= tol:
            return result(True, it, m, "converged")
        if fresh_count >= max_iterations or it >= 3 * max_iterations:
            break
        if not math.isfinite(m):
            return result(False, it, m, "not_finite")
        fresh = linear.kept is None
        if fresh:
            t0 = time.perf_counter()
            form.AssembleLinearization(gfu.vec)
            linear.timings["assemble"] += time.perf_counter() - t0
            fresh_count += 1
            if not linear.solve(form.mat, freedofs, res, du):
                return result(False, it, m, "singular")
        else:
            linear.solve_kept(res, du)
        it += 1
        u0.data = gfu.vec
        alpha = 1.0
        while True:
            gfu.vec.data = u0 - alpha * du
            m_new = merit()
            if m_new <= tol or m_new < (1 - 1e-4 * alpha) * m or not line_search:
                break
            alpha *= 0.5
            if alpha < min_alpha:
                break
        if alpha < min_alpha:
            gfu.vec.data = u0
            if fresh:
                return result(False, it, m, "line_search")
            linear.kept = None  # the kept tangent does not lead downhill: assemble afresh
            m = merit()
            continue
        if reuse <= 0 or alpha < 1 or m_new > reuse * m:
            linear.kept = None  # keep a tangent only while full steps with it contract by rho
        m = m_new
        merits.append(m)
        log.debug("newton it %d merit %.3e alpha %.3g%s", it, m, alpha, "" if fresh else " (kept tangent)")
        if len(merits) > STALL_WINDOW and m > tol and m > STALL_RATIO * merits[-1 - STALL_WINDOW]:
            return result(False, it, m, "stalled")
        if callback is not None:
            callback(it, m, alpha)
    return result(False, it, m, "max_iterations")


def predict(form, gfu, freedofs, increment, linear: DirectSolver | None = None) -> bool:
    """Tangent predictor for a change of Dirichlet data.

    ``increment`` holds the prescribed change on the Dirichlet DOFs (zero on the free DOFs).
    With K and R at the current state, the free DOFs move by -K_ff^-1 (R_f + K_fd increment_d),
    so the first Newton iterate of the new load step starts on the tangent of the path instead
    of with the whole change concentrated in the elements next to the loaded boundary.
    Returns False if the tangent could not be factorised (the state is then unchanged).
    """
    linear = linear or DirectSolver()
    res = gfu.vec.CreateVector()
    du = gfu.vec.CreateVector()
    form.AssembleLinearization(gfu.vec)
    form.Apply(gfu.vec, res)
    res.data += form.mat * increment
    if not linear.solve(form.mat, freedofs, res, du):
        return False
    gfu.vec.data += increment - du
    return True
