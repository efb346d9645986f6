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

A constraint's own state (riks: its direction t) is part of the checkpoint of a run
(:meth:`PathConstraint.checkpoint`), so a resumed run follows the path as the uninterrupted one.
"""

from __future__ import annotations

import math

import ngsolve as ng
import numpy as np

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

    def opening_integral(self) -> float:
        """c(U) = int_Gamma b g dA at the current solution (mm^3)."""
        return ng.Integrate(self._value_cf * self._ds, self.problem.model.mesh)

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
        """Store the start of a step (U_n, d_n, c_n)."""
        p = self.problem
        U = p.field.gfu.vec
        if self.U_n is None:
            self.U_n = U.CreateVector()
        self.U_n.data = U
        self.d_n = p.grip_displacement
        self.c_n = self.opening_integral()

    def accept(self) -> str:
        """"" if a converged state lies on the path being traced, else why not."""
        return ""

    def checkpoint(self) -> dict[str, np.ndarray]:
        return {}

    def load_checkpoint(self, data) -> None:
        pass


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
        self._mask = np.zeros(p.field.ndof, dtype=bool)
        for c in range(len(p.field.components)):
            r = p.field.dofs_of(c)
            self._mask[r.start:r.stop] = moving[r.start:r.stop]
        self.direction: np.ndarray | None = None
        self._t_dot_U_n = 0.0

    def _unit(self, v: np.ndarray) -> np.ndarray | None:
        t = np.where(self._mask, v, 0.0)
        n = float(np.linalg.norm(t))
        return t / n if n > 0 else None

    def initial_tau(self, solver, dd: float) -> float:
        """Arc length of a first step along the tangent for a grip step dd, and the direction
        t, oriented so that the opening integral grows."""
        change, dU = self._along_tangent(solver, dd)
        t = self._unit(dU if change >= 0 else -dU)
        if t is None:
            raise ValueError("riks constraint: the tangent predictor does not move the body")
        self.direction = t
        return max(float(np.dot(t, dU)) * math.copysign(1.0, change), 1e-15)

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
        self._t_dot_U_n = float(np.dot(self.direction, self.U_n.FV().NumPy()))

    def residual_and_gradient(self, tau: float) -> tuple[float, np.ndarray]:
        t = self.direction
        return float(np.dot(t, self.problem.field.gfu.vec.FV().NumPy())) - self._t_dot_U_n - tau, t

    def accept(self) -> str:
        # the normal plane also cuts the elastic unloading branch (damage frozen), an
        # equilibrium path too: a step onto it is not the detachment being traced
        return "unloading" if self.opening_integral() < self.c_n else ""

    def checkpoint(self) -> dict[str, np.ndarray]:
        out = {}
        if self.direction is not None:
            out["riks_direction"] = self.direction.copy()
        if self.U_n is not None:
            out["riks_start"] = self.U_n.FV().NumPy().copy()
        return out

    def load_checkpoint(self, data) -> None:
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
