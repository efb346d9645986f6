"""Path constraints for following pull-off with the grip displacement d as an unknown.

Equilibrium on the free DOFs, R_f(U) = 0, with the grip DOFs at d (U = U_f + d e, e the
indicator of the grip DOFs of the pulling component), is closed by one path constraint per
step of size tau (Verhoosel, Remmers and Gutierrez, IJNME 2009, in its opening form), solved by
the bordered Newton system of :mod:`ngrve.solve.newton`:

- :class:`OpeningConstraint`: the bonded-area integral of the normal gap grows by tau,
      c(U) = int_Gamma b g(X + u) dA,   c(U) - c(U_n) = tau   (mm^3),
  which rises monotonically through a detachment, also where the grip has to move back
  (snap-back), so it passes turning points of d.
- :class:`RiksConstraint`: the Riks/Crisfield normal-plane constraint on the displacement DOFs
  (grip DOFs included, so d enters through them), about the direction t of the last accepted
  step (at the start: the equilibrium tangent, oriented so that the opening integral grows),
      t . (U - U_n) = tau,   |t| = 1   (mm),
  a linearised (updated normal plane) form of Crisfield's cylinder ||U - U_n|| = tau that
  keeps the bordered solve. It measures the whole body's motion, of which the detaching rim is
  a small part, so it needs far smaller steps through localised softening than the opening
  form: the reason Verhoosel et al. proposed the latter. Its plane also cuts the elastic
  unloading branch (damage frozen) past a peak; a riks step that closes the interface (the
  opening integral falls) is refused as "unloading" and the step cut.

Secant predictor: a step of size tau after an accepted step of size tau_n from (U_{n-1},
d_{n-1}) to (U_n, d_n) starts Newton from the extrapolation
    U = U_n + (tau / tau_n) (U_n - U_{n-1}),   d = d_n + (tau / tau_n) (d_n - d_{n-1})
(:meth:`PathConstraint.predict`) instead of from U_n: the secant predictor of arc-length
methods (Crisfield 1991, ch. 9), which starts the corrector on the path rather than a whole step
behind it. The first step of a path, and a step after a jump, start from U_n.

A constraint's own state (riks: its direction t; both: the previous step of the predictor) is
part of the checkpoint of a run (:meth:`PathConstraint.checkpoint`), so a resumed run follows
the path as the uninterrupted one.
"""

from __future__ import annotations

import math

import ngsolve as ng
import numpy as np

from .. import parallel

CONSTRAINTS = ("opening", "riks")


class PathConstraint:
    """What both constraints share: the start of a step (U_n, d_n, c_n) and the bonded-area
    integral of the gap c(U) on an :class:`~ngrve.physics.adhesion.AdhesionProblem`."""

    kind = ""

    def __init__(self, problem):
        self.problem = problem
        p = problem
        w = p.field.volume_weight()
        self._ds = ng.ds(definedon=p.region, intrules=p.rules)
        u_trial, _ = p.field.split()
        u, _ = p.field.fields()
        self._value_cf = (w * p.interface.b * p.interface.gap(u)).Compile()
        self._form = ng.BilinearForm(p.field.space)
        self._form += ng.Variation((w * p.interface.b * p.interface.gap(u_trial)).Compile() * self._ds)
        self.grad = p.field.gfu.vec.CreateVector()
        self.U_n = None
        self.d_n = self.c_n = 0.0
        # the secant predictor: the start of the step before (U_{n-1}, d_{n-1}), the size of
        # the step from there to U_n, and the size of the step being tried
        self.U_prev: np.ndarray | None = None
        self.d_prev = self.tau_prev = self._tau_try = 0.0

    def opening_integral(self) -> float:
        """c(U) = int_Gamma b g dA at the current solution (mm^3)."""
        return parallel.world().sum(ng.Integrate(self._value_cf * self._ds, self.problem.model.mesh))

    def _along_tangent(self, solver, dd: float) -> tuple[float, np.ndarray]:
        """(change of c, change of U) along the equilibrium tangent for a grip step dd (the
        tangent predictor of ``solver``); the state is left unchanged."""
        p = self.problem
        before = self.opening_integral()
        saved = p.save()
        U0 = p.field.gfu.vec.FV().NumPy().copy()
        solver.set_grip(p.grip_displacement + dd)
        change = self.opening_integral() - before
        dU = p.field.gfu.vec.FV().NumPy() - U0
        p.restore(saved)
        return change, dU

    def begin(self) -> None:
        """Store the start of a step (U_n, d_n, c_n); after an accepted step (U moved since the
        last start: a rejected step restores U_n) the old start becomes the predictor's
        U_{n-1}."""
        p = self.problem
        U = p.field.gfu.vec
        self.U_prev, self.d_prev, self.tau_prev = self._previous()
        self._tau_try = 0.0
        if self.U_n is None:
            self.U_n = U.CreateVector()
        self.U_n.data = U
        self.d_n = p.grip_displacement
        self.c_n = self.opening_integral()

    def _previous(self) -> tuple[np.ndarray | None, float, float]:
        """The predictor's previous step as the next :meth:`begin` takes it: the last start
        and the size tried from it where a step was accepted since, else as it was."""
        if (self.U_n is not None and self._tau_try > 0
                and parallel.world().any(not np.array_equal(self.problem.field.gfu.vec.FV().NumPy(),
                                                            self.U_n.FV().NumPy()))):
            return self.U_n.FV().NumPy().copy(), self.d_n, self._tau_try
        return self.U_prev, self.d_prev, self.tau_prev

    def predict(self, tau: float) -> float:
        """Move the state to the secant predictor of a step of size ``tau`` from the start
        stored by :meth:`begin` (where there is a previous step); returns the predicted grip
        displacement."""
        self._tau_try = tau
        if self.U_prev is None or self.tau_prev <= 0:
            return self.d_n
        s = tau / self.tau_prev
        U_n = self.U_n.FV().NumPy()
        self.problem.field.gfu.vec.FV().NumPy()[:] = U_n + s * (U_n - self.U_prev)
        return self.d_n + s * (self.d_n - self.d_prev)

    def accept(self) -> str:
        """"" if a converged state lies on the path being traced, else why not."""
        return ""

    def checkpoint(self) -> dict[str, np.ndarray]:
        """The predictor's previous step as the next step will take it (a resumed run has no
        last start to compare with)."""
        U_prev, d_prev, tau_prev = self._previous()
        if U_prev is None:
            return {}
        return {"path_previous": U_prev.copy(), "path_previous_step": np.array([d_prev, tau_prev])}

    def load_checkpoint(self, data) -> None:
        if "path_previous" in data:
            self.U_prev = np.asarray(data["path_previous"]).copy()
            self.d_prev, self.tau_prev = (float(v) for v in data["path_previous_step"])
            self._tau_try = 0.0  # already the previous step of the next one


class OpeningConstraint(PathConstraint):
    """c(U) - c(U_n) = tau (mm^3)."""

    kind = "opening"

    def initial_tau(self, solver, dd: float) -> float:
        """Arc length of a first step: the change of c along the tangent for a grip step dd."""
        change, _ = self._along_tangent(solver, dd)
        return max(abs(change), 1e-12)

    def residual_and_gradient(self, tau: float) -> tuple[float, np.ndarray]:
        """(constraint residual, dc/dU as numpy array) at the current U (c does not depend on
        the grip displacement directly, only through the grip DOFs of U)."""
        self._form.Apply(self.problem.field.gfu.vec, self.grad)
        return self.opening_integral() - self.c_n - tau, self.grad.FV().NumPy()


class RiksConstraint(PathConstraint):
    """t . (U - U_n) = tau (mm), t the unit direction of the last accepted step."""

    kind = "riks"

    def __init__(self, problem):
        super().__init__(problem)
        p = problem
        # the displacement DOFs that move (free or grip)
        moving = np.array(list(p.free), dtype=bool) | (p.grip_indicator.vec.FV().NumPy() != 0)
        self._mask = np.zeros(p.field.space.ndof, dtype=bool)
        for c in range(len(p.field.components)):
            r = p.field.dofs_of(c)
            self._mask[r.start:r.stop] = moving[r.start:r.stop]
        self.direction: np.ndarray | None = None
        self._t_dot_U_n = 0.0
        # over MPI ranks (t and U cumulated): each DOF counted once in t . U
        self._owned = parallel.owned_mask(p.field.space)

    def _dot(self, a: np.ndarray, b: np.ndarray) -> float:
        return parallel.world().owned_dot(a, b, self._owned)

    def _unit(self, v: np.ndarray) -> np.ndarray | None:
        t = np.where(self._mask, v, 0.0)
        n = parallel.world().owned_norm(t, self._owned)
        return t / n if n > 0 else None

    def initial_tau(self, solver, dd: float) -> float:
        """Arc length of a first step along the tangent for a grip step dd, and the direction
        t, oriented so that the opening integral grows."""
        change, dU = self._along_tangent(solver, dd)
        t = self._unit(dU if change >= 0 else -dU)
        if t is None:
            raise ValueError("riks constraint: the tangent predictor does not move the body")
        self.direction = t
        return max(self._dot(t, dU) * math.copysign(1.0, change), 1e-15)

    def begin(self) -> None:
        """After an accepted step (U moved since the last start) the direction becomes that
        step's secant; then the start of the step is stored."""
        U = self.problem.field.gfu.vec
        if self.U_n is not None:
            secant = self._unit(U.FV().NumPy() - self.U_n.FV().NumPy())
            if secant is not None:
                self.direction = secant
        super().begin()
        if self.direction is None:
            raise ValueError("riks constraint: no direction (call initial_tau first)")
        self._t_dot_U_n = self._dot(self.direction, self.U_n.FV().NumPy())

    def residual_and_gradient(self, tau: float) -> tuple[float, np.ndarray]:
        t = self.direction
        # the gradient as the bordered solve takes it, distributed: t on the owned DOFs
        g = t if self._owned is None else np.where(self._owned, t, 0.0)
        return self._dot(t, self.problem.field.gfu.vec.FV().NumPy()) - self._t_dot_U_n - tau, g

    def accept(self) -> str:
        # the normal plane also cuts the elastic unloading branch (damage frozen), an
        # equilibrium path too: a step onto it is not the detachment being traced
        return "unloading" if self.opening_integral() < self.c_n else ""

    def checkpoint(self) -> dict[str, np.ndarray]:
        out = super().checkpoint()
        if self.direction is not None:
            out["riks_direction"] = self.direction.copy()
        if self.U_n is not None:
            out["riks_start"] = self.U_n.FV().NumPy().copy()
        return out

    def load_checkpoint(self, data) -> None:
        super().load_checkpoint(data)
        if "riks_direction" in data:
            self.direction = np.asarray(data["riks_direction"]).copy()
        if "riks_start" in data:
            self.U_n = self.problem.field.gfu.vec.CreateVector()
            self.U_n.FV().NumPy()[:] = np.asarray(data["riks_start"])


def path_constraint(problem, kind: str = "opening") -> PathConstraint:
    """The path constraint ``kind`` ("opening" | "riks") on ``problem``."""
    if kind not in CONSTRAINTS:
        raise ValueError(f"constraint: unknown {kind!r} (allowed: {', '.join(CONSTRAINTS)})")
    return {"opening": OpeningConstraint, "riks": RiksConstraint}[kind](problem)
