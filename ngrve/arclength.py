"""Path-following through pull-off: the grip displacement d becomes an unknown of each step.

Equilibrium on the free DOFs, R_f(U) = 0, with the grip DOFs at d (U = U_f + d e, e the
indicator of the grip DOFs of the pulling component), is closed by one path constraint per
step of size tau (Verhoosel, Remmers and Gutierrez, IJNME 2009, in its opening form):

- ``opening``: the bonded-area integral of the normal opening grows by tau,
      c(U) = int_Gamma b g(X + u) dA,   c(U) - c(U_n) = tau   (mm^3),
  which rises monotonically through a detachment, also where the grip has to move back
  (snap-back), so it passes turning points of d.
- ``riks``: the Riks/Crisfield normal-plane constraint on the displacement DOFs (grip DOFs
  included, so d enters through them), about the direction t of the last accepted step
  (at the start: the equilibrium tangent, oriented so that the opening integral grows),
      t . (U - U_n) = tau,   |t| = 1   (mm),
  a linearised (updated normal plane) form of Crisfield's cylinder ||U - U_n|| = tau that
  keeps the bordered solve below. It measures the whole body's motion, of which the
  detaching rim is a small part, so it needs far smaller steps through localised softening
  than the opening form: the reason Verhoosel et al. proposed the latter. Its plane also
  cuts the elastic unloading branch (damage frozen) past a peak; a riks step that closes the
  interface (the opening integral falls) is rejected as "unloading" and the step cut.

Each iteration solves the bordered system by two back-substitutions with one factorisation:
K_ff a = -R_f, K_ff b = -(K e)_f, dU = a + dd (b + e), and dd from the linearised constraint
g . dU = -(c - c_n - tau), g = dc/dU; residual backtracking as in :mod:`ngrve.newton`.
"""

from __future__ import annotations

import logging
import math
import time

import ngsolve as ng
import numpy as np

from .newton import DirectSolver, NewtonResult

log = logging.getLogger(__name__)

CONSTRAINTS = ("opening", "riks")
CONSTRAINT_TOL = 1e-6  # |constraint residual| / tau at convergence


class PathConstraint:
    """The path constraint of one kind on an :class:`~ngrve.adhesion.AdhesionProblem`."""

    def __init__(self, problem, kind: str = "opening"):
        if kind not in CONSTRAINTS:
            raise ValueError(f"constraint: unknown {kind!r} (allowed: {', '.join(CONSTRAINTS)})")
        self.problem = problem
        self.kind = kind
        p = problem
        space = p.field.space
        w = p.field.volume_weight()
        ds = ng.ds(definedon=p.region, intrules=p.rules)
        u_trial, _ = p.field.split()
        self._value_cf = (w * p.b * p.opening()).Compile()
        self._form = ng.BilinearForm(space)
        self._form += ng.Variation((w * p.b * p.opening(u_trial)).Compile() * ds)
        self._ds = ds
        self.grad = p.field.gfu.vec.CreateVector()
        # riks: the displacement DOFs that move (free or grip), and the direction t
        moving = np.array(list(p.free), dtype=bool) | (p.grip_indicator.vec.FV().NumPy() != 0)
        self._mask = np.zeros(p.field.ndof, dtype=bool)
        for c in range(len(p.field.components)):
            r = p.field.dofs_of(c)
            self._mask[r.start:r.stop] = moving[r.start:r.stop]
        self.direction: np.ndarray | None = None
        self.U_n = None

    # values and gradients at the current solution
    def opening_integral(self) -> float:
        return ng.Integrate(self._value_cf * self._ds, self.problem.model.mesh)

    def _unit(self, v: np.ndarray) -> np.ndarray | None:
        t = np.where(self._mask, v, 0.0)
        n = float(np.linalg.norm(t))
        return t / n if n > 0 else None

    def initial_tau(self, dd: float) -> float:
        """Arc length of a first step: the constraint's change along the equilibrium tangent
        for a grip step dd (riks: also its direction, oriented so that the opening grows)."""
        p = self.problem
        before = self.opening_integral()
        saved = p.save()
        U0 = p.field.gfu.vec.FV().NumPy().copy()
        p.set_grip(p.grip_displacement + dd)
        change = self.opening_integral() - before
        dU = p.field.gfu.vec.FV().NumPy() - U0
        p.restore(saved)
        if self.kind == "opening":
            return max(abs(change), 1e-12)
        t = self._unit(dU if change >= 0 else -dU)
        if t is None:
            raise ValueError("riks constraint: the tangent predictor does not move the body")
        self.direction = t
        return max(float(np.dot(t, dU)) * math.copysign(1.0, change), 1e-15)

    def begin(self) -> None:
        """Store the start of a step (U_n, d_n, c_n); riks: after an accepted step (U moved
        since the last start), the direction becomes that step's secant."""
        p = self.problem
        U = p.field.gfu.vec
        if self.kind == "riks" and self.U_n is not None:
            secant = self._unit(U.FV().NumPy() - self.U_n.FV().NumPy())
            if secant is not None:
                self.direction = secant
        if self.U_n is None:
            self.U_n = U.CreateVector()
        self.U_n.data = U
        self.d_n = p.grip_displacement
        self.c_n = self.opening_integral()
        if self.kind == "riks":
            if self.direction is None:
                raise ValueError("riks constraint: no direction (call initial_tau first)")
            self._t_dot_U_n = float(np.dot(self.direction, self.U_n.FV().NumPy()))

    def residual_and_gradient(self, tau: float) -> tuple[float, np.ndarray]:
        """(constraint residual, dc/dU as numpy array) at the current U (c does not depend on
        the grip displacement directly, only through the grip DOFs of U)."""
        if self.kind == "riks":
            t = self.direction
            return float(np.dot(t, self.problem.field.gfu.vec.FV().NumPy())) - self._t_dot_U_n - tau, t
        self._form.Apply(self.problem.field.gfu.vec, self.grad)
        return self.opening_integral() - self.c_n - tau, self.grad.FV().NumPy()


def step(problem, constraint: PathConstraint, tau: float, tol: float, max_iterations: int,
         linear: DirectSolver, min_alpha: float = 1.0 / 64, reuse: float = 0.0,
         line_search: bool = True) -> NewtonResult:
    """One constrained step of size ``tau`` from the current (converged) state; on success the
    problem's grip displacement is the new d, on failure the start of the step is restored.
    ``reuse``: tangent reuse as in :func:`ngrve.newton.solve` (the bordering vector b is kept
    with the tangent it was solved with); ``line_search=False``: full steps (plain Newton).
    A step that fails is not repeated here as full Newton (as :func:`ngrve.newton.solve` does):
    its failure is a fresh tangent's (a kept one that fails is only dropped), and the protocol
    cuts tau instead. On the nominal wedge a full-Newton repeat converged after 3 of 17 such
    failures and doubled the cost of the other 14."""
    result = _step(problem, constraint, tau, tol, max_iterations, linear, min_alpha, reuse, line_search)
    if not result.converged:
        linear.kept = None
    return result


def _step(problem, constraint, tau, tol, max_iterations, linear, min_alpha, reuse, line_search=True):
    p = problem
    U = p.field.gfu.vec
    free = np.array(list(p.free), dtype=bool)
    e = p.grip_indicator.vec
    w = p.weights
    R = U.CreateVector()
    Ke = U.CreateVector()
    a = U.CreateVector()
    b = U.CreateVector()
    U0 = U.CreateVector()
    constraint.begin()
    d = p.grip_displacement
    start = linear.factorizations
    e_np = e.FV().NumPy()

    def merit(cval: float) -> float:
        p.form.Apply(U, R)
        r = R.FV().NumPy()
        m = float(np.max(np.abs(w[free] * r[free])))
        return max(m, tol * abs(cval) / (CONSTRAINT_TOL * abs(tau)))

    cval, g = constraint.residual_and_gradient(tau)
    m = merit(cval)
    reason = "max_iterations"
    it = fresh_count = 0
    if reuse <= 0:
        linear.kept = None
    while fresh_count < max_iterations and it < 3 * max_iterations:
        if not math.isfinite(m):
            reason = "not_finite"
            break
        fresh = linear.kept is None
        if fresh:
            t0 = time.perf_counter()
            p.form.AssembleLinearization(U)
            linear.timings["assemble"] += time.perf_counter() - t0
            fresh_count += 1
            if not linear.solve(p.form.mat, p.free, R, a):
                reason = "singular"
                break
        else:
            linear.solve_kept(R, a)
        if linear.kept_border[0] != linear.factorizations:
            # b for this tangent (the factorisation count names it: a refactorisation in place
            # keeps the inverse object); form.mat is the matrix it was factorised from
            Ke.data = p.form.mat * e
            b.data = -1.0 * (linear.kept * Ke)
            linear.kept_border = (linear.factorizations, b.CreateVector())
            linear.kept_border[1].data = b
        else:
            b.data = linear.kept_border[1]
        a.data = -1.0 * a
        a_np, b_np = a.FV().NumPy(), b.FV().NumPy()
        t_np = b_np + e_np  # d U / d d along the equilibrium tangent
        denom = float(np.dot(g, t_np))
        if abs(denom) < 1e-300:
            reason = "singular"
            break
        dd = (-cval - float(np.dot(g, a_np))) / denom
        dU = a_np + dd * t_np
        U0.data = U
        d0 = d
        alpha = 1.0
        it += 1
        while True:
            U.FV().NumPy()[:] = U0.FV().NumPy() + alpha * dU
            d = d0 + alpha * dd
            cval, g = constraint.residual_and_gradient(tau)
            m_new = merit(cval)
            if m_new <= tol or m_new < (1 - 1e-4 * alpha) * m or not line_search:
                break
            alpha *= 0.5
            if alpha < min_alpha:
                break
        if alpha < min_alpha:
            if fresh:
                reason = "line_search"
                break
            U.data = U0  # the kept tangent does not lead downhill: assemble afresh
            d = d0
            cval, g = constraint.residual_and_gradient(tau)
            m = merit(cval)
            linear.kept = None
            continue
        if reuse <= 0 or alpha < 1 or m_new > reuse * m:
            linear.kept = None  # as in ngrve.newton: keep only while full steps contract by rho
        m = m_new
        log.debug("arc it %d merit %.3e alpha %.3g dd %.3e%s", it, m, alpha, dd,
                  "" if fresh else " (kept tangent)")
        if m <= tol:
            if constraint.kind == "riks" and constraint.opening_integral() < constraint.c_n:
                # the normal plane also cuts the elastic unloading branch (damage frozen), an
                # equilibrium path too: a step onto it is not the detachment being traced
                reason = "unloading"
                break
            p.grip_displacement = d
            return NewtonResult(True, it, m, "converged", linear.factorizations - start)
    U.data = constraint.U_n
    p.grip_displacement = constraint.d_n
    return NewtonResult(False, it, m, reason, linear.factorizations - start)
