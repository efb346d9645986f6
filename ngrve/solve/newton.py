"""One damped Newton loop for stationary points of an NGSolve energy form (``Variation``).

Given the residual R(U) = dPi/dU and its tangent K(U) = d^2 Pi/dU^2 assembled by NGSolve, each
iteration solves K dU = -R on the free DOFs and takes U <- U + alpha dU, with alpha halved from 1
until the merit m(U) = max_i |w_i R_i| (w_i = 1 / scale of DOF i: force scale for displacement
rows, volume scale for constraint rows; :func:`ngrve.solve.linear.dof_weights`) drops
(backtracking on the residual, valid for saddle points too). Converged when m <= tol; stopped as
"stalled" when m has not fallen by a factor STALL_RATIO over STALL_WINDOW iterations (a
converging Newton gains orders of magnitude there). The loop returns a :class:`NewtonResult`; it
never prints.

What differs between its users is a :class:`System`, the hooks of the loop:

- :class:`Equilibrium` (displacement steps and relaxation): the Dirichlet data are fixed, the
  Newton direction is -K_ff^-1 R_f;
- :class:`Bordered` (path-following): the grip displacement d is one more unknown, closed by a
  path constraint c(U) = 0 (:mod:`ngrve.solve.arclength`); each iteration solves the bordered
  system by two back-substitutions with one factorisation,
      K_ff a = -R_f,  K_ff b = -(K e)_f,  dU = a + dd (b + e),  dd = -(c + g . a) / (g . (b + e)),
  g = dc/dU, e the indicator of the grip DOFs of the pulling component; its merit is the larger
  of the residual merit and tol |c| / (CONSTRAINT_TOL tau); it does not stop on a stall, and it
  asks its constraint whether a converged state is the path being traced.

Tangent reuse (modified Newton, ``reuse`` = rho > 0): a factorised tangent K(U_k) is kept by the
:class:`~ngrve.solve.linear.DirectSolver` and used again, also in the next load step, as long as
every iteration taken with it, the first included, is a full step (alpha = 1) that reduces the
merit by at least the factor rho (m_new <= rho m); an iteration that contracts less drops it,
and the next one assembles and factorises afresh. A kept tangent is tried at the full step only:
where that step does not lower the merit it is not taken (nor damped: from a damped step, fresh
tangents were damped too, 6-12 wasted iterations per compression step of the JKR probe) and the
iteration is repeated from the same state with a fresh tangent. An equilibrium
solve that fails with reuse is repeated from its start as full Newton (:func:`solve`); a
bordered one is not (:func:`solve_bordered`): its failure is a fresh tangent's, and the protocol
cuts its step instead (on the nominal wedge a full-Newton repeat converged after 3 of 17 such
failures and doubled the cost of the other 14). Assembling the tangent (second derivatives of
the energy by NGSolve) and factorising it cost about 10 times a residual evaluation here
(nominal wedge: 20 ms and 18 ms against 3 ms), so a chord iteration that contracts by
rho <= 0.25 is cheaper than a Newton iteration that would gain the same.

Krylov solves (``krylov`` = k > 0, ``solver.linear = "krylov"``): where a fresh tangent is
needed, it is assembled and K dU = -R is solved by GMRES preconditioned with the last
factorisation (:meth:`~ngrve.solve.linear.DirectSolver.krylov`; a bordered system solves its
second right-hand side K b = -K e the same way) to the relative tolerance
eta = min(KRYLOV_ETA, max(KRYLOV_ETA_MIN, KRYLOV_AIM tol / m)), so that the linear error alone
would leave a merit below KRYLOV_AIM x tol; the Newton iteration is then one of the exact
tangent, without its factorisation. Where GMRES does not reach eta within k iterations the
tangent is factorised as before; where it needed more than linear.KRYLOV_REFRESH x k, the next fresh
tangent is factorised (the preconditioner has aged). The tangent predictor solves the same way
(to KRYLOV_PREDICT).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .. import parallel
from .linear import DirectSolver

log = logging.getLogger(__name__)

# give up when the merit has not fallen by STALL_RATIO over STALL_WINDOW iterations
STALL_WINDOW = 5
STALL_RATIO = 0.3
# backtracking: a step is taken when it lowers the merit by the fraction ARMIJO x alpha, and
# alpha is halved down to MIN_ALPHA
ARMIJO = 1e-4
MIN_ALPHA = 1.0 / 64
# iterations with a kept tangent count too, up to KEPT_BUDGET x max_iterations in all
KEPT_BUDGET = 3
CONSTRAINT_TOL = 1e-6  # |constraint residual| / tau at convergence of a bordered solve
# Krylov solves of fresh tangents (options.krylov > 0): relative tolerance (krylov_tolerance)
KRYLOV_ETA = 1e-2
KRYLOV_ETA_MIN = 1e-7
KRYLOV_AIM = 0.1
KRYLOV_PREDICT = 1e-3  # the tangent predictor's


@dataclass(frozen=True)
class NewtonResult:
    converged: bool
    iterations: int
    residual: float        # final merit, scaled (dimensionless, compared with tol)
    # "converged" | "max_iterations" | "line_search" | "stalled" | "not_finite" | "singular",
    # or the reason a constraint refused a converged state ("unloading")
    reason: str
    factorizations: int
    predicted: int = 0  # of the factorisations, those of predictors before the Newton loop


@dataclass(frozen=True)
class NewtonOptions:
    """Tolerance and budget of one solve. ``max_iterations`` bounds the fresh tangents;
    ``reuse`` is the contraction factor rho of tangent reuse (0: a fresh tangent every
    iteration); ``line_search=False`` is plain Newton (full steps whatever the residual does)."""

    tol: float = 1e-8
    max_iterations: int = 30
    reuse: float = 0.0
    line_search: bool = True
    min_alpha: float = MIN_ALPHA
    krylov: int = 0  # GMRES iterations allowed for a Krylov solve of a fresh tangent (0: none)


class System:
    """The hooks of :func:`iterate` for one kind of solve (see the module docstring).

    The loop calls :meth:`merit` (which also leaves the residual in ``res``), assembles the
    tangent of ``form`` at ``vec``, solves it into ``du`` and calls :meth:`direction`; then
    :meth:`mark` before the line search, :meth:`move` for each trial alpha, :meth:`back` to the
    marked state, and :meth:`accept` on convergence.
    """

    stalls = True  # whether the loop stops on a stall

    def __init__(self, form, vec, freedofs, weights: np.ndarray, linear: DirectSolver):
        self.form, self.vec, self.freedofs, self.linear = form, vec, freedofs, linear
        self.free = np.array(list(freedofs), dtype=bool)
        self.weights = weights
        self.res = vec.CreateVector()
        self.du = vec.CreateVector()
        self.u0 = vec.CreateVector()

    def residual_merit(self) -> float:
        """max |w R| over the free DOFs at the current state (R left in ``res``)."""
        t0 = time.perf_counter()
        self.form.Apply(self.vec, self.res)
        self.linear.timings["residual"] += time.perf_counter() - t0
        r = parallel.cumulated(self.res).FV().NumPy()
        m = float(np.max(np.abs(self.weights[self.free] * r[self.free]))) if self.free.any() else 0.0
        m = parallel.world().max(m if math.isfinite(m) else math.inf)
        return m if math.isfinite(m) else math.inf

    merit = residual_merit

    def direction(self, fresh: bool) -> bool:
        """Complete the direction from ``du`` = K^-1 R; False if it does not exist."""
        return True

    def krylov_solve(self, eta: float, maxiter: int) -> bool:
        """``du`` <- K^-1 R with the tangent just assembled, by a Krylov solve preconditioned
        with the last factorisation (and whatever else :meth:`direction` needs with this
        tangent); False where a solve did not converge."""
        return self.linear.krylov(self.form.mat, self.res, self.du, eta, maxiter)

    def mark(self) -> None:
        self.u0.data = self.vec

    def move(self, alpha: float) -> None:
        self.vec.data = self.u0 - alpha * self.du

    def back(self) -> None:
        self.vec.data = self.u0

    def accept(self) -> str:
        """"" if a converged state is accepted, else the reason it is not."""
        return ""


class Equilibrium(System):
    """Equilibrium on the free DOFs with the Dirichlet data fixed (displacement steps)."""


class Bordered(System):
    """Equilibrium with the grip displacement d as unknown, closed by ``constraint`` at step
    size ``tau`` (:mod:`ngrve.solve.arclength`); ``grip`` is the indicator vector e."""

    stalls = False

    def __init__(self, form, vec, freedofs, weights, linear, grip, constraint, tau: float,
                 d: float, tol: float):
        super().__init__(form, vec, freedofs, weights, linear)
        self.constraint, self.tau, self.tol = constraint, tau, tol
        self.e = grip
        self.e_np = grip.FV().NumPy()
        self.Ke = vec.CreateVector()
        self.b = vec.CreateVector()
        self.d = self.d0 = d
        self.c, self.g = 0.0, None  # constraint residual and gradient, set by merit()
        self.solved = False  # dU and dd were solved whole for the tangent just assembled (krylov_solve)

    def merit(self) -> float:
        t0 = time.perf_counter()
        self.c, self.g = self.constraint.residual_and_gradient(self.tau)
        self.linear.timings["constraint"] += time.perf_counter() - t0
        m = self.residual_merit()
        return max(m, self.tol * abs(self.c) / (CONSTRAINT_TOL * abs(self.tau)))

    def krylov_solve(self, eta: float, maxiter: int) -> bool:
        """The bordered system of this tangent,
            [K_ff  (K e)_f] [dU_f]     [R_f]
            [g_f^T  g . e ] [dd  ] = - [c  ],
        by GMRES (:func:`ngrve.solve.linear.gmres`) on all n + 1 unknowns at once, left-
        preconditioned by the same system with K_ff^-1 replaced by the last factorisation P
        (the chord solve: x = P r + y b, y = (s - g . P r) / (g . b + g . e), b = -P (K e)_f).
        Solving a and b of :meth:`direction` apart would not do: near a limit point K_ff is
        nearly singular, a and b are large and nearly parallel, and only their combination is
        small; two inexact solves do not cancel as two exact ones do."""
        linear, K, free = self.linear, self.form.mat, self.free
        if linear.pre is None:
            return False
        self.Ke.data = K * self.e
        self.b.data = -1.0 * (linear.pre * self.Ke)
        b_np = self.b.FV().NumPy().copy()
        k_np = np.where(free, self.Ke.FV().NumPy(), 0.0)
        g_f = np.where(free, self.g, 0.0)
        gamma = float(np.dot(self.g, self.e_np))
        denom = float(np.dot(g_f, b_np)) + gamma
        if not abs(denom) > 1e-300:
            return False
        x_vec, y_vec = self.Ke.CreateVector(), self.Ke.CreateVector()
        x_np = x_vec.FV().NumPy()

        def chord(r: np.ndarray, s: float) -> np.ndarray:  # M^-1 [r; s]
            x_np[:] = r
            y_vec.data = linear.pre * x_vec
            Pr = y_vec.FV().NumPy()
            y = (s - float(np.dot(g_f, Pr))) / denom
            return np.append(Pr + y * b_np, y)

        def operator(z: np.ndarray) -> np.ndarray:  # M^-1 A z
            x, y = z[:-1], z[-1]
            x_np[:] = x
            y_vec.data = K * x_vec
            top = np.where(free, y_vec.FV().NumPy(), 0.0) + y * k_np
            return chord(top, float(np.dot(g_f, x)) + gamma * y)

        rhs = np.append(-np.where(free, self.res.FV().NumPy(), 0.0), -self.c)
        z = linear.krylov_operator(operator, lambda r: chord(r[:-1], r[-1]), rhs, eta, maxiter)
        if z is None:
            return False
        self.dd = float(z[-1])
        self.dU = z[:-1] + self.dd * self.e_np
        self.solved = True
        return True

    def direction(self, fresh: bool) -> bool:
        linear = self.linear
        if self.solved:
            self.solved = False
            return True
        if linear.kept_border[0] != linear.factorizations:
            # b for this tangent (the factorisation count names it: a refactorisation in place
            # keeps the inverse object); form.mat is the matrix it was factorised from
            self.Ke.data = self.form.mat * self.e
            self.b.data = -1.0 * (linear.kept * self.Ke)
            linear.kept_border = (linear.factorizations, self.b.CreateVector())
            linear.kept_border[1].data = self.b
        else:
            self.b.data = linear.kept_border[1]
        self.du.data = -1.0 * self.du
        a_np, b_np = self.du.FV().NumPy(), self.b.FV().NumPy()
        t_np = b_np + self.e_np  # d U / d d along the equilibrium tangent
        world = parallel.world()  # g distributed, a and t cumulated
        denom = world.dot(self.g, t_np)
        if abs(denom) < 1e-300:
            return False
        self.dd = (-self.c - world.dot(self.g, a_np)) / denom
        self.dU = a_np + self.dd * t_np
        return True

    def mark(self) -> None:
        super().mark()
        self.d0 = self.d

    def move(self, alpha: float) -> None:
        self.vec.FV().NumPy()[:] = self.u0.FV().NumPy() + alpha * self.dU
        self.d = self.d0 + alpha * self.dd

    def back(self) -> None:
        super().back()
        self.d = self.d0

    def accept(self) -> str:
        return self.constraint.accept()


def iterate(system: System, options: NewtonOptions,
            callback: Callable[[int, float, float], None] | None = None) -> NewtonResult:
    """The damped Newton loop on ``system`` from its current state; ``callback(it, merit,
    alpha)`` is called after every iteration."""
    linear, o = system.linear, options
    start = linear.factorizations

    def result(converged, it, m, reason):
        return NewtonResult(converged, it, m, reason, linear.factorizations - start)

    if o.reuse <= 0:
        linear.kept = None
    m = system.merit()
    log.debug("newton start merit %.3e%s", m, " (kept tangent)" if linear.kept is not None else "")
    merits = [m]
    fresh_count = it = 0
    while True:
        if m <= o.tol:
            refused = system.accept()
            return result(not refused, it, m, refused or "converged")
        if fresh_count >= o.max_iterations or it >= KEPT_BUDGET * o.max_iterations:
            return result(False, it, m, "max_iterations")
        if not math.isfinite(m):
            return result(False, it, m, "not_finite")
        fresh = linear.kept is None
        if fresh:
            t0 = time.perf_counter()
            system.form.AssembleLinearization(system.vec)
            linear.timings["assemble"] += time.perf_counter() - t0
            fresh_count += 1
            if not (o.krylov > 0 and linear.preconditions
                    and system.krylov_solve(krylov_tolerance(m, o.tol), o.krylov)):
                if not linear.solve(system.form.mat, system.freedofs, system.res, system.du):
                    return result(False, it, m, "singular")
        else:
            linear.solve_kept(system.res, system.du)
        if not system.direction(fresh):
            return result(False, it, m, "singular")
        it += 1
        system.mark()
        alpha = 1.0
        while True:
            system.move(alpha)
            m_new = system.merit()
            taken = m_new <= o.tol or m_new < (1 - ARMIJO * alpha) * m or not o.line_search
            if taken or not fresh:  # a kept tangent is tried at the full step only
                break
            alpha *= 0.5
            if alpha < o.min_alpha:
                system.back()
                return result(False, it, m, "line_search")
        if not taken:
            # the kept tangent's full step does not lead downhill: it is not taken, damped
            # either (from a damped step fresh tangents were damped too: JKR probe, 6-12
            # wasted iterations per compression step), and the iteration is repeated from
            # the same state with a fresh tangent
            system.back()
            linear.kept = None
            m = system.merit()
            continue
        if o.reuse <= 0 or alpha < 1 or m_new > o.reuse * m:
            linear.kept = None  # keep a tangent only while full steps with it contract by rho
        m = m_new
        merits.append(m)
        log.debug("newton it %d merit %.3e alpha %.3g%s", it, m, alpha, "" if fresh else " (kept tangent)")
        if (system.stalls and len(merits) > STALL_WINDOW and m > o.tol
                and m > STALL_RATIO * merits[-1 - STALL_WINDOW]):
            return result(False, it, m, "stalled")
        if callback is not None:
            callback(it, m, alpha)


def krylov_tolerance(m: float, tol: float) -> float:
    """Relative tolerance eta of a Krylov solve at merit m:
    the linear error alone would leave a merit eta m; aimed at KRYLOV_AIM x tol where the
    iteration is near convergence, never looser than KRYLOV_ETA, nor tighter than
    KRYLOV_ETA_MIN (the second derivatives' round-off)."""
    return min(KRYLOV_ETA, max(KRYLOV_ETA_MIN, KRYLOV_AIM * tol / m))


def solve(system: Equilibrium, options: NewtonOptions,
          callback: Callable[[int, float, float], None] | None = None) -> NewtonResult:
    """Damped Newton on an equilibrium ``system``; with tangent reuse, a failed solve is
    repeated from its start as full Newton (the state is left at the last iterate of a failure)."""
    if options.reuse <= 0:
        return iterate(system, options, callback)
    start = system.vec.CreateVector()
    start.data = system.vec
    first = iterate(system, options, callback)
    if first.converged:
        return first
    log.debug("newton with tangent reuse failed (%s); full Newton from the start", first.reason)
    system.vec.data = start
    system.linear.kept = None
    again = iterate(system, dataclasses.replace(options, reuse=0.0), callback)
    return NewtonResult(again.converged, first.iterations + again.iterations, again.residual,
                        again.reason, first.factorizations + again.factorizations)


def solve_bordered(system: Bordered, options: NewtonOptions) -> NewtonResult:
    """Damped Newton on a bordered ``system``; on failure its state goes back to the start of the
    step (the constraint's U_n) and no tangent is kept."""
    result = iterate(system, options)
    if not result.converged:
        system.vec.data = system.constraint.U_n
        system.linear.kept = None
    return result


def predict(form, vec, freedofs, increment, linear: DirectSolver, krylov: int = 0) -> bool:
    """Tangent predictor for a change of Dirichlet data.

    ``increment`` holds the prescribed change on the Dirichlet DOFs (zero on the free DOFs).
    With K and R at the current state, the free DOFs move by -K_ff^-1 (R_f + K_fd increment_d),
    so the first Newton iterate of the new load step starts on the tangent of the path instead
    of with the whole change concentrated in the elements next to the loaded boundary.
    With ``krylov`` > 0 the tangent is solved by GMRES preconditioned with the last
    factorisation (to KRYLOV_PREDICT) where that converges, else factorised.
    Returns False if the tangent could not be factorised (the state is then unchanged).
    """
    res = vec.CreateVector()
    du = vec.CreateVector()
    t0 = time.perf_counter()
    form.AssembleLinearization(vec)
    t1 = time.perf_counter()
    form.Apply(vec, res)
    linear.timings["assemble"] += t1 - t0
    linear.timings["residual"] += time.perf_counter() - t1
    res.data += form.mat * increment
    if not (krylov > 0 and linear.preconditions
            and linear.krylov(form.mat, res, du, KRYLOV_PREDICT, krylov)):
        if not linear.solve(form.mat, freedofs, res, du):
            return False
    vec.data += increment - du
    return True
