"""Coulomb friction on contact: an incremental potential per step, with a stick/slip return map.

At a point of the substrate's interface (reference area dA, :mod:`ngrve.physics.interface`) with
current position x = X + u (mm):

- the anchor x_a (mm): where the point would sit with no elastic tangential slip; the
  elastic slip is its tangential offset from there,
      v = P (x - x_a),   P = I - n n,
  n the unit normal of the rigid surface at the last accepted step (``Interface`` history n_n);
- the slip bound tau_y = mu p_n (MPa), mu the friction coefficient (``cohesive.friction``), p_n
  the contact pressure at the last accepted step (:func:`ngrve.physics.cohesive.contact_pressure`,
  compressive positive; zero out of contact);
- the potential of the step (N/mm), the penalty-regularised Coulomb law (eps_t = tangential
  stiffness, N/mm^3, ``cohesive.friction_stiffness``, 0 = the contact stiffness K_c), with
  r = |v|, c = tau_y / eps_t and the band c1 = (1 - beta) c < r < c2 = (1 + beta) c
  (beta = STICK_ROUNDING) over which the traction t(r) = d phi_f / d r turns from eps_t r to
  tau_y with a slope falling linearly from eps_t to 0:

      t(r) = eps_t r                                              r <= c1   (stick)
           = eps_t c1 + eps_t [(c2 - c1)^2 - (c2 - r)^2] / (2 (c2 - c1))   c1 < r < c2
           = tau_y                                                r >= c2   (slip)

  and phi_f = int_0^r t. Beyond c2 the traction vector tau_y v / |v| is the return map of the
  law, the trial traction scaled back onto the slip surface |t| = tau_y. phi_f is convex and C2
  (the plain penalty law, the band shrunk to nothing, is only C1: where a step moved the slip
  front, Newton's tangent jumped at every point it crossed, and on the half probe the partial
  slip stalled at Q = 0.31 mu P), so NGSolve derives residual and tangent as for the other
  energies.

Accepting a step (:meth:`CoulombFriction.commit`) updates the history: where the point slipped
(|v| > c2) the anchor follows it, x_a <- x_a + (|v| - c2) v / |v|, so that the elastic slip left
is c2, where the traction is tau_y and its slope along v zero from both sides (the next step
starts where the tangent is continuous); the slip increment |v| - c2 adds to the accumulated
slip and tau_y times it to the frictional dissipation (N/mm); then p_n and n are
those of the accepted state, and a point out of contact (p_n = 0) gets its anchor at its
current position (it carries no tangential traction, and starts sticking where it touches).
A point that touched down during the step (no bound in it: it moved freely) counts as slipping
in that step, not sticking: in gross sliding the contact's leading edge touches down every
step, and counted as sticking those points kept up to 1% of the contact "sticking" after the
stick zone had gone (the periodic tread: every sticking point after the onset was one).

Stick tolerance: the elastic slip of a sticking point is at most c2 = (1 + beta) mu p_n / eps_t,
with the default eps_t = K_c (1 + beta) mu times the penalty penetration p_n / K_c (of order
1e-5 mm at the nominal preload); below c1 the law is the exact linear stick.

The pressure is lagged (that of the last accepted step) so that the step's problem has a
potential and a symmetric tangent (the direct and Cholesky-type solvers of :mod:`ngrve.solve`
need one): where p_n is steady (a held normal load, a steady slide) the law is exact; where it
changes within a step, tau_y is one step behind, an error of the order of the pressure change
per step (a point that closes during a step feels friction from the next step on).

With the cohesive law: a bonded point in contact carries both, the cohesive shear of its slip
since bonding (``cohesive.shear_ratio``, :mod:`ngrve.physics.cohesive`) and the friction on its
contact pressure; their tractions add. A bonded point that is open (g > 0) has p_n = 0: no
friction, the cohesive traction only.
"""

from __future__ import annotations

from dataclasses import dataclass

import ngsolve as ng
import numpy as np

SLIP_GUARD = 1e-24  # mm^2, added to |v|^2 under the square root (both IfPos branches are evaluated)
STICK_ROUNDING = 0.1  # beta: half-width of the stick-slip band, in units of tau_y / eps_t


def friction_potential(v2, bound, stiffness: float):
    """phi_f (N/mm) of the squared elastic slip ``v2`` = |v|^2 (mm^2), the slip bound tau_y
    (MPa) and the tangential stiffness eps_t (N/mm^3); CFs or arrays (module docstring)."""
    cf = isinstance(v2, ng.CoefficientFunction)
    if not cf:
        v2, bound = np.asarray(v2, dtype=float), np.asarray(bound, dtype=float)
    sqrt = ng.sqrt if cf else np.sqrt
    eps, beta = stiffness, STICK_ROUNDING
    r = sqrt(v2 + SLIP_GUARD)
    c1, c2 = (1 - beta) * bound / eps, (1 + beta) * bound / eps
    width = 2 * beta * bound / eps  # c2 - c1
    guarded = width + SLIP_GUARD  # divides (bound 0 out of contact, where the band is empty)
    q = c2 - r
    band = (eps * c1 * c1 / 2 + eps * c1 * (r - c1)
            + eps * (width * width * (r - c1) + (q * q * q - width * width * width) / 3) / (2 * guarded))
    at_c2 = eps * c1 * c1 / 2 + eps * c1 * width + eps * width * width / 3
    slip = at_c2 + bound * (r - c2)
    stick = 0.5 * eps * v2
    if cf:
        return ng.IfPos(r - c2, slip, ng.IfPos(r - c1, band, stick))
    return np.where(r > c2, slip, np.where(r > c1, band, stick))


def slip_limit(bound, stiffness: float):
    """c2 = (1 + beta) tau_y / eps_t (mm): the elastic slip beyond which a point slips."""
    return (1 + STICK_ROUNDING) * bound / stiffness


@dataclass(frozen=True)
class FrictionState:
    """Friction figures of the last accepted state (areas mm^2, energy N mm, of the cell)."""

    stick_area: float        # in contact, not slipping in the last step (nor touching down)
    slip_area: float         # in contact, slipping or touching down in the last step
    dissipated_energy: float  # int tau_y dslip dA since first contact


class CoulombFriction:
    """Coulomb friction of ``interface`` (an :class:`~ngrve.physics.interface.Interface`) with
    coefficient ``coefficient`` (mu >= 0) and tangential stiffness ``stiffness`` (eps_t > 0,
    N/mm^3); its history lives on the interface's quadrature points."""

    def __init__(self, interface, coefficient: float, stiffness: float):
        if coefficient < 0 or stiffness <= 0:
            raise ValueError(f"friction: coefficient {coefficient!r} must be >= 0 and stiffness "
                             f"{stiffness!r} > 0")
        self.interface = interface
        self.mu = coefficient
        self.stiffness = stiffness
        h = interface.history
        space = h.space
        self.dim = len(h.x_last)
        self.anchor = [ng.GridFunction(space, f"friction_anchor_{i}") for i in range(self.dim)]
        self.bound = ng.GridFunction(space, "friction_bound")
        self.slip = ng.GridFunction(space, "friction_slip")
        self.dissipated = ng.GridFunction(space, "friction_dissipated")
        self.sliding = ng.GridFunction(space, "friction_sliding")
        u, _ = interface.field.fields()
        self._slip_cfs = [c.Compile() for c in self.elastic_slip(u)]
        self._pressure_cf = interface.pressure_cf
        self._renew(np.zeros(h.b.vec.size, dtype=bool))

    # --- kinematics and potential --------------------------------------------------------------
    def elastic_slip(self, u) -> list:
        """v = P (x - x_a) (CFs, mm) of the displacement ``u``."""
        n = self.interface.history.n_last
        d = [xi - xa for xi, xa in zip(self.interface.position(u), self.anchor)]
        normal = sum(di * ni for di, ni in zip(d, n))
        return [di - normal * ni for di, ni in zip(d, n)]

    def potential(self, u):
        """phi_f (N/mm; CF) of the displacement ``u`` (trial functions)."""
        v = self.elastic_slip(u)
        return friction_potential(sum(vi * vi for vi in v), self.bound, self.stiffness)

    # --- history -----------------------------------------------------------------------------------
    def _renew(self, slipped: np.ndarray) -> None:
        """Pressure, bound and anchors of the accepted state: p_n now, tau_y = mu p_n; points
        out of contact re-anchored where they are; ``slipped`` marks the sliding points."""
        h = self.interface.history
        pressure = h.values(self._pressure_cf)
        self.bound.vec.FV().NumPy()[:] = self.mu * pressure
        free = pressure <= 0
        for anchor, position in zip(self.anchor, h.x_last):
            anchor.vec.FV().NumPy()[free] = position.vec.FV().NumPy()[free]
        self.sliding.vec.FV().NumPy()[:] = np.where(slipped & ~free, 1.0, 0.0)

    def commit(self) -> None:
        """The return map of an accepted step (module docstring); call after
        :meth:`Interface.commit`, which keeps the accepted positions and normals."""
        h = self.interface.history
        v = np.array([h.values(cf) for cf in self._slip_cfs])
        norm = np.sqrt(np.sum(v * v, axis=0))
        bound = self.bound.vec.FV().NumPy()
        limit = slip_limit(bound, self.stiffness)
        slipped = norm > limit
        excess = np.where(slipped, norm - limit, 0.0)
        direction = np.divide(v, norm, out=np.zeros_like(v), where=norm > 0)
        for anchor, di in zip(self.anchor, direction):
            anchor.vec.FV().NumPy()[:] += excess * di
        self.slip.vec.FV().NumPy()[:] += excess
        self.dissipated.vec.FV().NumPy()[:] += bound * excess
        self._renew(slipped | (bound <= 0))

    def fields(self) -> dict[str, ng.GridFunction]:
        """The history by checkpoint name."""
        out = {f"friction_anchor_{i}": gf for i, gf in enumerate(self.anchor)}
        out.update({"friction_bound": self.bound, "friction_slip": self.slip,
                    "friction_dissipated": self.dissipated, "friction_sliding": self.sliding})
        return out

    # --- figures -------------------------------------------------------------------------------------
    def state(self) -> FrictionState:
        """Stick and slip areas and the dissipated energy of the last accepted state."""
        itf = self.interface
        w = itf.field.volume_weight()
        mesh = itf.field.mesh

        def integral(cf):
            return ng.Integrate((w * cf) * itf.ds, mesh)

        contact = ng.IfPos(self.bound, 1.0, 0.0)
        return FrictionState(integral(contact * (1 - self.sliding)), integral(contact * self.sliding),
                             integral(self.dissipated))
