"""Rate terms of the adhesion problem, as incremental potentials of one step (N mm).

Each term adds an energy to the total potential of :mod:`ngrve.physics.adhesion`, driven by an
``ngsolve.Parameter`` so that the form compiles once:

- :class:`Newmark` (``solver.method = "dynamic"``): implicit Newmark (gamma, beta =
  (gamma + 1/2)^2 / 4) over a time step dt = |grip step| / loading.speed (s),
      + 1/2 rho / (beta dt^2) int_Omega |u - u*|^2 dV,  u* = u_n + dt v_n + dt^2 (1/2 - beta) a_n,
  rho = material.density x 1e-3 (kg/mm^3 -> N s^2/mm^4); after the step
  a = (u - u*) / (beta dt^2), v = v_n + dt ((1 - gamma) a_n + gamma a); kinetic energy
  1/2 rho int |v|^2 dV.
- :class:`InterfaceViscosity` (``cohesive.viscosity = eta > 0``, Gao and Bower 2004):
      + 1/2 eta / dt int_Gamma b c (g - g_n)^2 dA
  on bonded points still in the cohesive range (c = 1 while m < the separation opening), a
  normal traction eta dg/dt; it dissipates eta / dt int b c (g - g_n)^2 dA per step.
- :class:`InterfaceDrag` (pseudo time, :mod:`ngrve.solve.relaxation`): 1/2 c int_Gamma
  D |u - u_ref|^2 dA on a mask D of interface points, c (N/mm^3) zero except while relaxing.
"""

from __future__ import annotations

import ngsolve as ng

from ngrve import parallel


def _squared_distance(u, v):
    return sum((ui - vi) * (ui - vi) for ui, vi in zip(u, v))


class Newmark:
    """Implicit Newmark inertia of the substrate (see the module docstring)."""

    def __init__(self, field, density: float, gamma: float, speed: float, pull: int):
        self.field = field
        self.rho = density * 1e-3  # N s^2 / mm^4
        self.gamma, self.beta = gamma, (gamma + 0.5) ** 2 / 4
        self.inertia = ng.Parameter(0.0)  # rho / (beta dt^2), N/mm^4
        self.u_pred = ng.GridFunction(field.space, "newmark_predictor")
        self.velocity = ng.GridFunction(field.space, "velocity")
        self.acceleration = ng.GridFunction(field.space, "acceleration")
        self.dt = 0.0
        # at first contact the substrate approaches at the grip speed
        self.velocity.components[pull].Set(-speed)

    def energy(self, u):
        """1/2 rho / (beta dt^2) |u - u*|^2 dV-density, weighted (CF)."""
        pred, _ = self.field.split(list(self.u_pred.components))
        return 0.5 * self.inertia * self.field.volume_weight() * _squared_distance(u, pred)

    def begin(self, dt: float) -> None:
        self.dt = dt
        beta = self.beta
        gfu = self.field.gfu
        self.u_pred.vec.data = gfu.vec + dt * self.velocity.vec \
            + (dt * dt * (0.5 - beta)) * self.acceleration.vec
        self.inertia.Set(self.rho / (beta * dt * dt))

    def end(self) -> None:
        """After a converged step: update velocity and acceleration."""
        dt, gamma, beta = self.dt, self.gamma, self.beta
        a_new = self.field.gfu.vec.CreateVector()
        a_new.data = (1.0 / (beta * dt * dt)) * (self.field.gfu.vec - self.u_pred.vec)
        self.velocity.vec.data += (dt * (1 - gamma)) * self.acceleration.vec + (dt * gamma) * a_new
        self.acceleration.vec.data = a_new

    def kinetic_energy(self) -> float:
        """1/2 rho int |v|^2 dV of the cell (N mm)."""
        v, _ = self.field.split(list(self.velocity.components))
        return 0.5 * self.rho * ng.Integrate(self.field.volume_weight() * sum(vi * vi for vi in v) * ng.dx,
                                             self.field.mesh)

    def fields(self) -> dict[str, ng.GridFunction]:
        return {"velocity": self.velocity, "acceleration": self.acceleration}


class InterfaceViscosity:
    """Gao-Bower interface viscosity eta (N s/mm^3) on the cohesive zone."""

    def __init__(self, interface, eta: float):
        self.interface = interface
        self.eta = eta
        self.viscous = ng.Parameter(0.0)  # eta / dt, N/mm^3
        self.g_last = ng.GridFunction(interface.history.space, "gap_at_last_step")
        self.dt = 0.0
        self.commit()

    def mask(self):
        """1 on bonded points still in the cohesive range (m < the separation opening), else 0."""
        i = self.interface
        return i.b * ng.IfPos(i.law.separation_opening - i.m, 1.0, 0.0)

    def energy(self, u):
        """1/2 eta / dt b c (g - g_n)^2, weighted (CF on the interface)."""
        rate = self.interface.gap(u) - self.g_last
        return 0.5 * self.viscous * self.interface.field.volume_weight() * self.mask() * rate * rate

    def begin(self, dt: float) -> None:
        self.dt = dt
        self.viscous.Set(self.eta / dt)

    def end(self) -> float:
        """The viscous dissipation of a converged step (N mm of the cell)."""
        i = self.interface
        rate = i.gap_cf - self.g_last
        return parallel.world().sum(ng.Integrate((i.field.volume_weight() * (self.eta / self.dt)
                                                  * self.mask() * rate * rate) * i.ds, i.field.mesh))

    def commit(self) -> None:
        self.g_last.Set(self.interface.gap_cf, definedon=self.interface.region)

    def fields(self) -> dict[str, ng.GridFunction]:
        return {"gap_at_last_step": self.g_last}


class InterfaceDrag:
    """The pseudo-time drag 1/2 c D |u - u_ref|^2 on the interface (c = 0 unless relaxing)."""

    def __init__(self, interface):
        self.interface = interface
        field = interface.field
        self.c = ng.Parameter(0.0)  # N/mm^3
        self.u_ref = ng.GridFunction(field.space)
        self.mask = ng.GridFunction(interface.history.space, "drag_mask")

    def energy(self, u):
        """1/2 c D |u - u_ref|^2 (N/mm; CF on the interface, unweighted)."""
        u_ref, _ = self.interface.field.split(list(self.u_ref.components))
        return 0.5 * self.c * self.mask * _squared_distance(u, u_ref)
