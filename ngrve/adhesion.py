"""The adhesion problem: incompressible substrate + cohesive interface against a rigid surface.

Total potential (N mm) of the substrate cell, stationary in (u, p):

    Pi(u, p; d) = int_Omega L(F, p) dV + int_Gamma phi(g(X + u); m, b) dA
                  + 1/2 kappa int_Sigma (u . n)^2 dA

with the bulk Lagrangian L of :mod:`ngrve.hyperelastic`, the interface potential phi of
:mod:`ngrve.cohesive` evaluated at the signed distance g of :mod:`ngrve.surfaces` (reference
area dA of the substrate's interface faces ``interface_*``), and a normal penalty kappa on
mirror faces that are not axis-aligned (Sigma; axis-aligned mirrors fix one component exactly).
The grip face is moved rigidly: u = (0, 0, d) (3D) or (0, d) (axisymmetric), d in mm, positive
away from the rigid surface. Axisymmetric integrals carry 2 pi r.

The force on the grip, F = <R(u), e_grip> (the residual tested with the indicator of the grip
DOFs of the pulling component, N), is tensile positive; divided by the pillars the cell holds it
is the force per pillar (lattice), times 1/fraction the force on the whole probe (probe).

Rate terms, as incremental potentials of one time step dt = |grip step| / loading.speed (s):

- ``solver.method = "dynamic"``: implicit Newmark (gamma, beta = (gamma + 1/2)^2 / 4),
      + 1/2 rho / (beta dt^2) int_Omega |u - u*|^2 dV,  u* = u_n + dt v_n + dt^2 (1/2 - beta) a_n,
  rho = material.density x 1e-3 (kg/mm^3 -> N s^2/mm^4); after the step
  a = (u - u*) / (beta dt^2), v = v_n + dt ((1 - gamma) a_n + gamma a); kinetic energy
  1/2 rho int |v|^2 dV.
- ``cohesive.viscosity = eta > 0`` (Gao and Bower 2004): + 1/2 eta / dt int_Gamma b c (g - g_n)^2 dA
  on bonded points still in the cohesive range (c = 1 while m < deltaf), a normal traction
  eta dg/dt; it dissipates eta / dt int b c (g - g_n)^2 dA per step.

History (per interface quadrature point, on an ``IntegrationRuleSpaceSurface``): the largest
opening since bonding m (mm) and the bond flag b (0/1); updated only after a step converges.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import ngsolve as ng
import numpy as np
from ngsolve.comp import IntegrationRuleSpaceSurface

from geometry.probe import ProbeGeometry

from . import newton
from .cohesive import dissipated_energy_density, effective_separation, interface_potential, make_law
from .config import Config
from .hyperelastic import MixedField, NeoHookean, bulk_energy, compiled_bulk_energy
from .meshing import MeshedModel
from .surfaces import rigid_surface

log = logging.getLogger(__name__)

_ALIGNED = 1e-12
MIRROR_PENALTY = 1e6  # normal penalty on inclined mirror faces, in units of mu / h (measured on the
# wedge in compression: 1e4 -> 1e5 moved the force by 1.6e-4, 1e5 -> 1e6 by 1.6e-5)
CLOSED_GAP = 1e-12  # mm: a point whose gap is at most this has touched (contact activation)


def interface_rule_order(order: int) -> int:
    """Order k of the interface quadrature space (``IntegrationRuleSpaceSurface``) whose points
    carry the damage history, for elements of ``order``: k = 2 x order, NGSolve's triangle rule
    of degree 2k (25 points for P2). From degree 8 on these are collapsed (Duffy) Gauss rules:
    invariant under swapping a triangle's vertices 1 and 2 (the collapse is at vertex 0), not
    under other renumberings. Mirrored copies of surface triangles must therefore swap vertices
    1 and 2 (geometry/images.py does), or the cells built from wedge images would sample the
    kinked contact and cohesive integrand at points that are not mirror images (measured with
    the swap 0-1: wedge vs triangle cell 0.14% apart in compression, the triangle's solution
    0.75% off mirror symmetry at 0.25 um indentation; with 1-2: 1.6e-7). The symmetric rules of
    degree <= 6 (12 points) avoid the question but sample the contact edge coarsely: the
    nominal pull-off moved by 2.2% at 6 elements along the radius."""
    return 2 * order


@dataclass(frozen=True)
class InterfaceState:
    """Interface figures of the current state (areas in mm^2 of the cell, energy in N mm)."""

    contact_area: float     # g <= 0
    bonded_area: float      # b = 1
    damaged_area: float     # bonded, past the peak opening
    open_bonded_area: float  # bonded, inside the cohesive range (m below the separation opening)
    dissipated_energy: float
    opening_change: float   # largest |e - e_last| / limit over bonded points in the cohesive range


class AdhesionProblem:
    """Forms, fields and history of one simulation; NGSolve objects live here, not in configs."""

    def __init__(self, config: Config, model: MeshedModel):
        self.config = config
        self.model = model
        mesh = model.mesh
        geo = model.geometry
        self.is_probe = isinstance(geo, ProbeGeometry)
        self.axisymmetric = mesh.dim == 2
        self.fraction = geo.fraction
        self.mu = config.material.shear_modulus
        h = model.rim_size
        K = config.cohesive.stiffness
        self.contact_stiffness = config.cohesive.contact_stiffness or max(10 * K, 100 * self.mu / h)
        self.law = make_law(config.cohesive)
        self.shear_ratio = config.cohesive.shear_ratio
        self.interface_names = ("interface_contact|interface_outer" if self.is_probe
                                else "interface_pillar|interface_backing")
        self.pull = 1 if self.axisymmetric else 2  # component index of the grip motion

        fixed, inclined = self._constraints(geo)
        self.field = MixedField(mesh, order=config.mesh.order, axisymmetric=self.axisymmetric,
                                fixed=fixed, periodic=bool(getattr(geo, "periodic_pairs", None)))
        self.inclined = inclined
        self.material = NeoHookean(self.mu)
        self.surface = rigid_surface(config.geometry)

        region = mesh.Boundaries(self.interface_names)
        self.region = region
        self.history_space = IntegrationRuleSpaceSurface(mesh, order=interface_rule_order(config.mesh.order),
                                                         definedon=region)
        self.rules = self.history_space.GetIntegrationRules()
        self.m = ng.GridFunction(self.history_space, "max_opening")
        self.b = ng.GridFunction(self.history_space, "bonded")
        self.e_ref = ng.GridFunction(self.history_space, "separation_at_last_step")
        self.delta_now = ng.GridFunction(self.history_space, "opening")
        dim = mesh.dim
        self.x_bond = [ng.GridFunction(self.history_space, f"bond_position_{i}") for i in range(dim)]
        self.n_bond = [ng.GridFunction(self.history_space, f"bond_normal_{i}") for i in range(dim)]
        self._scratch = ng.GridFunction(self.history_space)
        self.drag = ng.GridFunction(self.history_space, "drag_mask")
        self._init_history()

        self.dynamic = config.solver.method == "dynamic"
        self.eta = config.cohesive.viscosity
        self.rho = config.material.density * 1e-3  # N s^2 / mm^4
        gamma = config.solver.newmark_gamma
        self.newmark = (gamma, (gamma + 0.5) ** 2 / 4)
        self.dt = 0.0
        self.form = self._build_form(h)
        if self.eta > 0:
            self.g_ref.Set(self._solution_cfs()["opening"], definedon=self.region)
        if self.dynamic:  # at first contact the substrate approaches at the grip speed
            self.velocity.components[self.pull].Set(-config.loading.speed)
        self.free = self.field.space.FreeDofs()
        self.linear = newton.DirectSolver(config.solver.inverse)
        self.weights = newton.dof_weights(self.field.space, self._scales())
        self.grip_indicator = ng.GridFunction(self.field.space)
        self.grip_indicator.components[self.pull].Set(1, definedon=mesh.Boundaries("grip"))
        self.grip_displacement = 0.0
        self._residual = self.field.gfu.vec.CreateVector()

    # --- set-up ----------------------------------------------------------------------------
    def _constraints(self, geo):
        axes = self.model.mesh.dim
        comps = ("x", "y", "z")[:axes]
        fixed: dict[str, list[str]] = {c: ["grip"] for c in comps}
        inclined: dict[str, tuple[float, ...]] = {}
        for name, normal in geo.symmetry_normals.items():
            aligned = [i for i, n in enumerate(normal) if abs(abs(n) - 1) < _ALIGNED]
            if aligned:
                fixed[comps[aligned[0]]].append(name)
            else:
                inclined[name] = normal
        if self.axisymmetric:
            fixed["x"].append("axis")
        return {c: "|".join(v) for c, v in fixed.items()}, inclined

    def position(self, u=None):
        """Current position X + u (tuple of CFs; axisymmetric: (r, z))."""
        if u is None:
            u, _ = self.field.fields()
        X = (ng.x, ng.y, ng.z)
        return tuple(X[i] + u[i] for i in range(len(u)))

    def _gap_at(self, x):
        if self.axisymmetric:
            return self.surface.gap_axisymmetric(*x)
        return self.surface.gap(*x)

    def opening(self, u=None):
        """The signed distance g(X + u) (CF) of trial functions or of the solution."""
        return self._gap_at(self.position(u))

    def _solution_cfs(self):
        """Compiled CFs of the current solution (they follow gfu in place): opening g,
        effective separation e, position and surface normal."""
        if not hasattr(self, "_cfs"):
            self._cfs = {
                "opening": self.opening().Compile(),
                "separation": self.separation().Compile(),
                "bond": [cf.Compile() for cf in list(self.position()) + self._normal_components()],
            }
        return self._cfs

    def slip2(self, u=None):
        """|s|^2: squared slip tangential to the surface since bonding (mm^2; CF)."""
        slip = [xi - xb for xi, xb in zip(self.position(u), self.x_bond)]
        normal = sum(si * ni for si, ni in zip(slip, self.n_bond))
        return sum(si * si for si in slip) - normal * normal

    def separation(self, u=None):
        """Effective separation delta_e (CF) that drives damage."""
        return effective_separation(self.opening(u), self.slip2(u), self.shear_ratio, self.law)

    def _normal_components(self, h: float = 1e-7):
        """Central-difference gradient of g at the current position (CFs), unit length."""
        x = self.position()
        grad = []
        for i in range(len(x)):
            plus = tuple(xj + (h if j == i else 0.0) for j, xj in enumerate(x))
            minus = tuple(xj - (h if j == i else 0.0) for j, xj in enumerate(x))
            grad.append((self._gap_at(plus) - self._gap_at(minus)) / (2 * h))
        norm = ng.sqrt(sum(gi * gi for gi in grad) + 1e-30)
        return [gi / norm for gi in grad]

    def _build_form(self, h: float):
        f = self.field
        u, p = f.split()
        weight = f.volume_weight()
        form = ng.BilinearForm(f.space, symmetric=True)
        form += ng.Variation(compiled_bulk_energy(f, self.material, self.config.solver.compile)
                             * ng.dx)
        # interface drag 1/2 c |u - u_ref|^2 on Gamma (N/mm^3; c = 0 except in relax())
        self.relaxation = ng.Parameter(0.0)
        self.u_ref = ng.GridFunction(f.space)
        u_ref, _ = self.field.split(list(self.u_ref.components))
        drift = sum((ui - ri) * (ui - ri) for ui, ri in zip(u, u_ref))
        phi = interface_potential(self.law, self.opening(u), self.slip2(u), self.m, self.b,
                                  self.contact_stiffness, self.shear_ratio)
        form += ng.Variation((weight * (phi + 0.5 * self.relaxation * self.drag * drift)).Compile()
                             * ng.ds(definedon=self.region, intrules=self.rules))
        if self.dynamic:
            self.inertia = ng.Parameter(0.0)  # rho / (beta dt^2), N/mm^4
            self.u_pred = ng.GridFunction(f.space, "newmark_predictor")
            self.velocity = ng.GridFunction(f.space, "velocity")
            self.acceleration = ng.GridFunction(f.space, "acceleration")
            pred, _ = self.field.split(list(self.u_pred.components))
            jump = sum((ui - qi) * (ui - qi) for ui, qi in zip(u, pred))
            form += ng.Variation((0.5 * self.inertia * weight * jump).Compile() * ng.dx)
        if self.eta > 0:
            self.viscous = ng.Parameter(0.0)  # eta / dt, N/mm^3
            self.g_ref = ng.GridFunction(self.history_space, "opening_at_last_step")
            rate = self.opening(u) - self.g_ref
            form += ng.Variation((0.5 * self.viscous * weight * self._viscous_mask() * rate * rate).Compile()
                                 * ng.ds(definedon=self.region, intrules=self.rules))
        if self.inclined:
            kappa = MIRROR_PENALTY * self.mu / h
            for name, normal in self.inclined.items():
                un = sum(ni * ui for ni, ui in zip(normal, u))
                form += ng.Variation((0.5 * kappa * weight * un * un).Compile()
                                     * ng.ds(definedon=self.model.mesh.Boundaries(name)))
        return form

    def _viscous_mask(self):
        """1 on bonded points still in the cohesive range (m < deltaf), else 0 (CF)."""
        return self.b * ng.IfPos(self.law.separation_opening - self.m, 1.0, 0.0)

    # --- time steps (dynamic, viscous) -----------------------------------------------------------
    @property
    def timed(self) -> bool:
        """Whether steps are time steps (dynamic or viscous)."""
        return self.dynamic or self.eta > 0

    def begin_time_step(self, dt: float) -> None:
        """Set the rate terms for a step of dt seconds from the last accepted state."""
        self.dt = dt
        if self.dynamic:
            _, beta = self.newmark
            self.u_pred.vec.data = self.field.gfu.vec + dt * self.velocity.vec \
                + (dt * dt * (0.5 - beta)) * self.acceleration.vec
            self.inertia.Set(self.rho / (beta * dt * dt))
        if self.eta > 0:
            self.viscous.Set(self.eta / dt)

    def end_time_step(self) -> float:
        """After a converged time step (before :meth:`commit`): update velocity and acceleration;
        return the viscous dissipation of the step (N mm of the cell)."""
        dt = self.dt
        if self.dynamic:
            gamma, beta = self.newmark
            a_new = self.field.gfu.vec.CreateVector()
            a_new.data = (1.0 / (beta * dt * dt)) * (self.field.gfu.vec - self.u_pred.vec)
            self.velocity.vec.data += (dt * (1 - gamma)) * self.acceleration.vec + (dt * gamma) * a_new
            self.acceleration.vec.data = a_new
        if self.eta > 0:
            rate = self._solution_cfs()["opening"] - self.g_ref
            return ng.Integrate((self.field.volume_weight() * (self.eta / dt) * self._viscous_mask()
                                 * rate * rate) * ng.ds(definedon=self.region, intrules=self.rules),
                                self.model.mesh)
        return 0.0

    def kinetic_energy(self) -> float:
        """1/2 rho int |v|^2 dV of the cell (N mm); 0 unless dynamic."""
        if not self.dynamic:
            return 0.0
        v, _ = self.field.split(list(self.velocity.components))
        return 0.5 * self.rho * ng.Integrate(self.field.volume_weight() * sum(vi * vi for vi in v) * ng.dx,
                                             self.model.mesh)

    def _scales(self) -> dict[int, float]:
        c = self.config
        area = self.model.geometry.area if not self.is_probe else math.pi * self.model.geometry.contact_radius**2 * self.fraction
        force = max(c.loading.preload * self.fraction, c.cohesive.strength * area * 0.01)
        volume = ng.Integrate(self.field.volume_weight(), self.model.mesh)
        n_u = self.model.mesh.dim
        self.force_scale = force
        return {**{k: force for k in range(n_u)}, n_u: volume}

    def _init_history(self):
        act = self.config.cohesive.activation
        self.m.vec[:] = 0.0
        self.b.vec[:] = 0.0
        if act == "always":
            self._bond(np.ones(self.b.vec.size, dtype=bool))
        elif act == "contact":
            self._bond(self._opening_values() <= CLOSED_GAP)
        self.e_ref.Set(self._solution_cfs()["separation"], definedon=self.region)

    def _bond(self, new) -> None:
        """Bond the points ``new`` (mask) where they are now: store position and surface normal."""
        b = self.b.vec.FV().NumPy()
        new = new & (b == 0) if self.config.cohesive.activation == "contact" else new
        if not new.any():
            return
        for store, cf in zip(self.x_bond + self.n_bond, self._solution_cfs()["bond"]):
            self._scratch.Set(cf, definedon=self.region)
            store.vec.FV().NumPy()[new] = self._scratch.vec.FV().NumPy()[new]
        b[new] = 1.0

    # --- load and solve ----------------------------------------------------------------------
    def set_grip(self, d: float, predictor: str = "tangent") -> None:
        """Move the grip to d (mm); the rest of the body follows a predictor.

        ``"tangent"``: the tangent predictor (:func:`ngrve.newton.predict`); ``"rigid"``: the
        whole substrate translates with the grip (the direction of a detaching state, used for
        jumps where the tangent is near singular); ``"free"``: the stress-free substrate
        translated rigidly to d (u = d along the pull, p = 0), the state after a complete
        detachment.
        """
        if predictor == "free":
            self.field.gfu.vec[:] = 0.0
            self.field.gfu.components[self.pull].vec.data = d * self._ones_pull()
            self.grip_displacement = d
            return
        if predictor == "rigid":
            self.field.gfu.components[self.pull].vec.data += (d - self.grip_displacement) * \
                self._ones_pull()
            self.grip_displacement = d
            return
        target = ng.GridFunction(self.field.space)
        target.vec.data = self.field.gfu.vec
        target.components[self.pull].Set(d, definedon=self.model.mesh.Boundaries("grip"))
        increment = self.field.gfu.vec.CreateVector()
        increment.data = target.vec - self.field.gfu.vec
        if not newton.predict(self.form, self.field.gfu, self.free, increment, self.linear):
            self.field.gfu.vec.data += increment
        self.grip_displacement = d

    def _ones_pull(self):
        ones = self.field.gfu.components[self.pull].vec.CreateVector()
        one = ng.GridFunction(self.field.gfu.components[self.pull].space)
        one.Set(1.0)
        ones.data = one.vec
        return ones

    def solve(self, max_iterations: int | None = None, reuse: float | None = None) -> newton.NewtonResult:
        """Damped Newton from the current state (``reuse``: tangent reuse factor, default
        ``solver.tangent_reuse``)."""
        s = self.config.solver
        return newton.solve(self.form, self.field.gfu, self.free, self.weights,
                            tol=s.newton_tol, max_iterations=max_iterations or s.max_newton,
                            linear=self.linear, reuse=s.tangent_reuse if reuse is None else reuse,
                            line_search=s.line_search == "backtracking")

    def relax(self, max_pseudo_steps: int = 80, max_iterations: int = 200) -> newton.NewtonResult:
        """Reach equilibrium from a far state by pseudo-time relaxation of the interface.

        Adds the drag 1/2 c |u - u_ref|^2 on the bonded interface points past half the peak and
        not yet separated (a Gao-Bower viscosity eta / dt = c on the cohesive zone) and takes
        pseudo-time steps, u_ref <- u, each started from the linear extrapolation of the last
        two. c starts at 4 K and falls x 0.3 per easy step down to a tenth of the steepest
        softening slope of the law (the bulk stiffens every element-scale mode, so pseudo steps
        stay well posed far below the slope itself); failed steps raise it x 3.
        Every 4 pseudo steps, and when a step moved no point by more than 1e-3 of the peak
        opening, plain Newton (c = 0, at most 8 iterations) is tried from the current state.
        The work is bounded: pseudo steps stop after ``max_pseudo_steps`` or once
        ``max_iterations`` Newton iterations have been spent (reason "relaxation"), and an
        equilibrium with an inverted element is refused (reason "inverted_element").
        Used to jump over unstable stretches that displacement control cannot follow.
        """
        c_floor = 0.1 * self.law.softening_stiffness
        c = max(4 * self.law.stiffness, c_floor)
        its = facs = 0
        saved = self.save()
        settle = 1e-3 * self.law.peak_opening
        previous = self.field.gfu.vec.CreateVector()
        previous.data = self.field.gfu.vec
        here = self.field.gfu.vec.CreateVector()
        reason = "relaxation"
        for k in range(1, max_pseudo_steps + 1):
            if its >= max_iterations:
                break
            self.u_ref.vec.data = self.field.gfu.vec
            before = self._opening_values()
            self._set_drag_mask()
            here.data = self.field.gfu.vec
            self.field.gfu.vec.data = 2 * here - previous  # extrapolate in pseudo time
            self.relaxation.Set(c)
            r = self.solve(max_iterations=10, reuse=0.0)  # pseudo steps may fail: no retries
            its += r.iterations
            facs += r.factorizations
            if not r.converged:
                self.field.gfu.vec.data = here
                previous.data = here
                c *= 3
                log.debug("relax: c = %.3g after a failed pseudo step (%s)", c, r.reason)
                if c > 1e4 * self.law.stiffness:
                    break
                continue
            previous.data = here
            moved = float(np.max(np.abs(self._opening_values() - before)))
            log.debug("relax: c = %.3g, %d iterations, interface moved %.3g mm", c, r.iterations, moved)
            if moved < settle or k % 4 == 0:
                here.data = self.field.gfu.vec
                self.relaxation.Set(0.0)
                final = self.solve(max_iterations=8, reuse=0.0)
                its += final.iterations
                facs += final.factorizations
                if final.converged:
                    if self.admissible():
                        return newton.NewtonResult(True, its, final.residual, "converged", facs)
                    reason = "inverted_element"
                    break
                self.field.gfu.vec.data = here
            if r.iterations <= 4:
                c = max(0.3 * c, c_floor)
        self.relaxation.Set(0.0)
        self.restore(saved)
        log.debug("relax failed after %d Newton iterations (%s)", its, reason)
        return newton.NewtonResult(False, its, float("nan"), reason, facs)

    def free_state_reachable(self, d: float) -> bool:
        """Whether a jump from the current (converged) state to the stress-free substrate at
        grip displacement d is possible: that state is an exact equilibrium
        (:meth:`traction_free`) and its energy, every bond broken (w per bonded area), does not
        exceed the current total energy (the energy stored suffices to break what still holds;
        a dynamic snap with energy to spare runs through to separation). The state is left
        unchanged."""
        if self.config.cohesive.activation == "none":
            return False
        saved = self.save()
        elastic, interface = self.energies()
        state = self.state()
        current = elastic + interface + state.dissipated_energy
        self.set_grip(d, "free")
        free = self.traction_free()
        self.restore(saved)
        return free and self.law.work * state.bonded_area <= current

    def traction_free(self) -> bool:
        """Whether no interface point is inside the cohesive range (every opening >= the
        separation opening deltaf): the interface then carries no traction, and the stress-free
        substrate (``set_grip(d, "free")``) is an exact equilibrium."""
        return bool(np.all(self._opening_values() >= self.law.separation_opening))

    def lowest_z(self) -> float:
        """z of the lowest point of the substrate's interface face in the current state (mm;
        pillar tops, or the flat surface, at z = 0), over the interface quadrature points: how
        near the backing plane z = -h the substrate comes between the pillars."""
        self._scratch.Set(self._solution_cfs()["bond"][self.model.mesh.dim - 1], definedon=self.region)
        return float(np.min(self._scratch.vec.FV().NumPy()))

    def _set_drag_mask(self) -> None:
        """Drag only on bonded points near or past the peak and not yet separated."""
        self._scratch.Set(self._solution_cfs()["separation"], definedon=self.region)
        e = self._scratch.vec.FV().NumPy()
        law = self.law
        mask = (self.b.vec.FV().NumPy() > 0) & (e > 0.5 * law.peak_opening) & (e < law.separation_opening)
        self.drag.vec.FV().NumPy()[:] = mask.astype(float)

    def _opening_values(self) -> np.ndarray:
        self.delta_now.Set(self._solution_cfs()["opening"], definedon=self.region)
        return self.delta_now.vec.FV().NumPy().copy()

    def force(self) -> float:
        """Grip force of the cell (N, tensile positive)."""
        self.form.Apply(self.field.gfu.vec, self._residual)
        return ng.InnerProduct(self._residual, self.grip_indicator.vec)

    def force_per_unit(self) -> float:
        """Force per pillar (lattice) or on the whole probe (probe), N."""
        return self.force() / self.fraction

    def state(self) -> InterfaceState:
        """Interface figures; ``opening_change`` compares the change of effective separation e
        since the last accepted step with peak/2 (points below the peak) or (separation -
        peak)/8 (softening points), so that both the peak and the softening are resolved."""
        law = self.law
        self._scratch.Set(self._solution_cfs()["separation"], definedon=self.region)
        e = self._scratch.vec.FV().NumPy()
        before = self.e_ref.vec.FV().NumPy()
        lo = np.minimum(e, before)
        active = (self.b.vec.FV().NumPy() > 0) & (lo < law.separation_opening)
        limit = np.where(lo < law.peak_opening, 0.5 * law.peak_opening,
                         (law.separation_opening - law.peak_opening) / 8)
        change = float(np.max((np.abs(e - before) / limit)[active])) if active.any() else 0.0
        w = self.field.volume_weight()
        integ = lambda cf: ng.Integrate((w * cf) * ng.ds(definedon=self.region, intrules=self.rules),
                                        self.model.mesh)
        g = self._solution_cfs()["opening"]
        contact = integ(ng.IfPos(-g, 1.0, 0.0))
        bonded = integ(self.b)
        damaged = integ(self.b * ng.IfPos(self.m - law.peak_opening, 1.0, 0.0))
        open_bonded = integ(self.b * ng.IfPos(law.separation_opening - self.m, 1.0, 0.0)
                            * ng.IfPos(law.separation_opening - self._solution_cfs()["separation"], 1.0, 0.0))
        dissipated = integ(dissipated_energy_density(law, self.m, self.b))
        return InterfaceState(contact, bonded, damaged, open_bonded, dissipated, change)

    def commit(self) -> None:
        """Accept the converged state: bond closed points, raise the damage history."""
        act = self.config.cohesive.activation
        if act == "contact":
            self._bond(self._opening_values() <= CLOSED_GAP)
        self.e_ref.Set(self._solution_cfs()["separation"], definedon=self.region)
        if self.eta > 0:
            self.g_ref.Set(self._solution_cfs()["opening"], definedon=self.region)
        if act != "none":
            m, b = self.m.vec.FV().NumPy(), self.b.vec.FV().NumPy()
            np.maximum(m, np.where(b > 0, self.e_ref.vec.FV().NumPy(), 0.0), out=m)

    # --- energies ----------------------------------------------------------------------------
    def _energy_cfs(self):
        if not hasattr(self, "_ecfs"):
            u, p = self.field.fields()
            phi = interface_potential(self.law, self.opening(), self.slip2(), self.m, self.b,
                                      self.contact_stiffness, self.shear_ratio)
            self._ecfs = (bulk_energy(self.field, self.material, u, p).Compile(),
                          (self.field.volume_weight() * phi).Compile())
        return self._ecfs

    def admissible(self) -> bool:
        """False if an element is turned inside out somewhere (J <= 0 at a quadrature point):
        the bulk energy, with its ln J, is not finite there, while the residual, with 1/J, can
        still vanish, so Newton may converge to such a state (seen after relaxation jumps at
        the very end of detachment)."""
        bulk, _ = self._energy_cfs()
        return math.isfinite(ng.Integrate(bulk * ng.dx, self.model.mesh))

    def energies(self) -> tuple[float, float]:
        """(bulk elastic energy, interface potential) of the cell, N mm. The interface potential
        is the energy stored in the (secant-damaged) cohesive and contact springs."""
        bulk, interface = self._energy_cfs()
        mesh = self.model.mesh
        return (ng.Integrate(bulk * ng.dx, mesh),
                ng.Integrate(interface * ng.ds(definedon=self.region, intrules=self.rules), mesh))

    # --- checkpoints -------------------------------------------------------------------------
    def _history_fields(self):
        names = ["max_opening", "bonded", "separation_at_last_step"]
        names += [f"bond_position_{i}" for i in range(len(self.x_bond))]
        names += [f"bond_normal_{i}" for i in range(len(self.n_bond))]
        fields = dict(zip(names, [self.m, self.b, self.e_ref, *self.x_bond, *self.n_bond]))
        if self.dynamic:
            fields.update(velocity=self.velocity, acceleration=self.acceleration)
        if self.eta > 0:
            fields["opening_at_last_step"] = self.g_ref
        return fields

    def checkpoint(self) -> dict[str, np.ndarray]:
        """Everything a restart needs, as arrays: the (u, p) coefficient vector ``solution``, the
        grip displacement and the per-quadrature-point history."""
        out = {"solution": self.field.gfu.vec.FV().NumPy().copy(),
               "grip_displacement": np.array(self.grip_displacement)}
        for name, gf in self._history_fields().items():
            out[name] = gf.vec.FV().NumPy().copy()
        return out

    def load_checkpoint(self, data) -> None:
        """Restore a :meth:`checkpoint` (arrays must come from the same mesh and order)."""
        target = {"solution": self.field.gfu.vec, **{k: gf.vec for k, gf in self._history_fields().items()}}
        for name, vec in target.items():
            values = np.asarray(data[name])
            if values.shape != (vec.size,):
                raise ValueError(f"checkpoint: {name} has {values.shape} values, the problem "
                                 f"needs {vec.size} (different mesh or order?)")
            vec.FV().NumPy()[:] = values
        self.grip_displacement = float(np.asarray(data["grip_displacement"]))

    def save(self):
        vec = self.field.gfu.vec.CreateVector()
        vec.data = self.field.gfu.vec
        return vec, self.grip_displacement

    def restore(self, saved) -> None:
        vec, d = saved
        self.field.gfu.vec.data = vec
        self.grip_displacement = d
