"""The solvers of one adhesion problem: equilibrium at a fixed grip, path-following steps, and
the grip moved along the tangent of the path.

A :class:`Solver` holds what persists between the steps of a run: the direct solver (its choice
of factorisation, a tangent kept for reuse, the refactorisation in place), the Newton options of
``[solver]`` and the merit weights w_i = 1 / scale of DOF i (force scale, N, on displacement
rows; volume scale, mm^3, on the pressure rows: :meth:`AdhesionProblem.scales`).
"""

from __future__ import annotations

import dataclasses
import logging

from .. import parallel
from .linear import DirectSolver, dof_weights
from .newton import Bordered, Equilibrium, NewtonOptions, NewtonResult, predict, solve, solve_bordered


log = logging.getLogger(__name__)

KRYLOV_ITERATIONS = 30  # GMRES iterations allowed for a Krylov solve (solver.linear = "krylov")
KRYLOV_DOFS = 10000     # solver.linear = "auto": Krylov solves from this many DOFs (README)


def linear_method(linear: str, ndof: int) -> str:
    """"direct" or "krylov" for ``solver.linear`` on a problem of ``ndof`` DOFs."""
    if linear != "auto":
        return linear
    if parallel.world().distributed:  # bordered Krylov solves are of local arrays
        return "direct"
    return "krylov" if ndof >= KRYLOV_DOFS else "direct"


class Solver:
    """Newton solves on ``problem`` (an :class:`~ngrve.physics.adhesion.AdhesionProblem`)."""

    def __init__(self, problem):
        self.problem = problem
        s = problem.config.solver
        self.linear = DirectSolver(s.inverse)
        self.weights = dof_weights(problem.field.space, problem.scales())
        self.method = linear_method(s.linear, problem.field.ndof)
        krylov = KRYLOV_ITERATIONS if self.method == "krylov" else 0
        self.linear.keep_values = krylov > 0
        log.info("linear solves: %s (%d DOFs)", self.method, problem.field.ndof)
        self.options = NewtonOptions(tol=s.newton_tol, max_iterations=s.max_newton,
                                     reuse=s.tangent_reuse, line_search=s.line_search == "backtracking",
                                     krylov=krylov)
        self._pending = 0  # factorisations of predictors, counted with the next solve
        self._equilibrium = Equilibrium(problem.form, problem.field.gfu.vec, problem.free,
                                        self.weights, self.linear)

    def set_grip(self, d: float, predictor: str = "tangent") -> None:
        """Move the grip to d (mm); the rest of the body follows a predictor: ``"tangent"``, the
        tangent predictor (:func:`ngrve.solve.newton.predict`: the first Newton iterate starts
        on the tangent of the path), else the problem's own (:meth:`AdhesionProblem.move_grip`:
        ``"rigid"``, ``"free"``)."""
        p = self.problem
        if predictor != "tangent":
            p.move_grip(d, predictor)
            return
        self._predict(p.grip_increment(d))
        p.grip_displacement = d

    def set_travel(self, t: float) -> None:
        """Move the grip sideways to the travel t (mm, along ``loading.shear_direction``), the
        rest of the body along the tangent predictor."""
        p = self.problem
        self._predict(p.travel_increment(t))
        p.travel = t

    def _predict(self, increment) -> None:
        """Move the grip DOFs by ``increment`` and the free DOFs along the tangent of the path
        (:func:`ngrve.solve.newton.predict`; the grip step alone where it fails)."""
        p = self.problem
        vec = p.field.gfu.vec
        before = self.linear.factorizations
        if not predict(p.form, vec, p.free, increment, self.linear, self.options.krylov):
            vec.data += increment
        self._pending += self.linear.factorizations - before

    def _counted(self, result: NewtonResult) -> NewtonResult:
        """``result`` with the factorisations of the predictors since the last solve added."""
        pending, self._pending = self._pending, 0
        return (dataclasses.replace(result, factorizations=result.factorizations + pending,
                                    predicted=pending) if pending else result)

    def solve(self, max_iterations: int | None = None, reuse: float | None = None) -> NewtonResult:
        """Damped Newton from the current state at fixed grip (``reuse``: tangent reuse factor,
        default ``solver.tangent_reuse``)."""
        o = self.options
        o = dataclasses.replace(o, max_iterations=max_iterations or o.max_iterations,
                                reuse=o.reuse if reuse is None else reuse)
        return self._counted(solve(self._equilibrium, o))

    def solve_along(self, constraint, tau: float) -> NewtonResult:
        """One path-following step of size ``tau`` (:mod:`ngrve.solve.arclength`) from the
        current (converged) state, the grip displacement an unknown, Newton started from the
        constraint's secant predictor; on success the grip is at the new d, on failure the
        start of the step is restored."""
        p = self.problem
        constraint.begin()
        d = constraint.predict(tau)
        system = Bordered(p.form, p.field.gfu.vec, p.free, self.weights, self.linear,
                          p.grip_indicator.vec, constraint, tau, d, self.options.tol)
        result = solve_bordered(system, self.options)
        p.grip_displacement = system.d if result.converged else constraint.d_n
        return self._counted(result)

    def checkpoint(self) -> dict:
        return self.linear.checkpoint(self.problem.form)

    def load_checkpoint(self, arrays) -> None:
        p = self.problem
        self.linear.load_checkpoint(arrays, p.form, p.field.gfu.vec, p.free)
