"""The adhesion problem: incompressible substrate + cohesive interface against a rigid surface.

Total potential (N mm) of the substrate cell, stationary in (u, p):

    Pi(u, p; d) = int_Omega L(F, p) dV + int_Gamma phi(g(X + u); m, b) dA
                  + 1/2 kappa int_Sigma (u . n)^2 dA  [+ rate terms]

with the bulk Lagrangian L of :mod:`ngrve.physics.hyperelastic`, the interface potential phi of
:mod:`ngrve.physics.interface` (reference area dA of the substrate's interface faces), and a
normal penalty kappa = MIRROR_PENALTY mu / h on mirror faces that are not axis-aligned (Sigma;
axis-aligned mirrors fix one component exactly). The rate terms of :mod:`ngrve.physics.rates`
(Newmark inertia, interface viscosity, the relaxation drag) are added where the run uses them.
The grip face is moved rigidly: u = (0, 0, d) (3D) or (0, d) (axisymmetric), d in mm, positive
away from the rigid surface; in a shear phase also sideways, u = (t cos theta, t sin theta, d)
with the travel t (mm) in the direction theta (``loading.shear_direction``). Axisymmetric
integrals carry 2 pi r. With ``cohesive.friction`` > 0 the interface potential adds the
friction potential phi_f of :mod:`ngrve.physics.friction` (its own form term: without
friction the forms are those of a run before friction existed).

The force on the grip, F = <R(u), e_grip> (the residual tested with the indicator of the grip
DOFs of the pulling component, N), is tensile positive; the tangential force F_t = <R(u), e_t>
(e_t: the grip DOFs of the in-plane components, weighted cos theta, sin theta) is the force that
drives the grip along the travel, positive where it resists the travel. At equilibrium it is the
interface's reaction to a rigid translation e of the whole body along the travel (the bulk
energy does not change under it), F_t = <R_interface(u), e>, which splits the interface
potential into its parts (:meth:`AdhesionProblem.traction_parts`):
    F_t = F_friction + F_contact + F_cohesive
friction (tangential tractions on contact, pillar tops and wherever the substrate touches),
contact (the frictionless normal pressure, whose normal has an in-plane part only on the side
walls and rims: the interlocking of substrate bulged between the pillars) and the cohesive
traction of bonded points (their shear, and their opening on inclined faces); the sum equals
F_t to the Newton tolerance; divided by the pillars the cell holds it
is the force per pillar (lattice), times 1/fraction the force on the whole probe (probe).

The problem composes its parts and owns none of their concerns: the field and bulk
(:mod:`ngrve.physics.hyperelastic`), the :class:`~ngrve.physics.interface.Interface` with its history,
the rate terms and the energies (:class:`Energies`, from the very integrands that are solved).
It iterates nothing: the solvers (:mod:`ngrve.solve`) act on it.
"""

from __future__ import annotations

import logging
import math

import ngsolve as ng
import numpy as np

from geometry.names import AXIS, GRIP, interface_region
from geometry.probe import ProbeGeometry
from ngrve.physics.cohesive import cohesive_potential, make_law, mode_mixity
from ngrve import parallel
from ngrve.config import Config
from ngrve.physics.compiled import energies_for
from ngrve.physics.hyperelastic import MixedField, NeoHookean, bulk_energy, bulk_request
from ngrve.meshing import MeshedModel
from ngrve.physics.surfaces import rigid_surface

from .friction import CoulombFriction
from .interface import Interface, interface_rule_order
from .rates import InterfaceDrag, InterfaceViscosity, Newmark

log = logging.getLogger(__name__)

_ALIGNED = 1e-12
MIRROR_PENALTY = 1e6  # normal penalty on inclined mirror faces, in units of mu / h (measured on the
# wedge in compression: 1e4 -> 1e5 moved the force by 1.6e-4, 1e5 -> 1e6 by 1.6e-5)
# the force scale of the Newton merit: the larger of the preload and FORCE_SCALE x sigma x the
# interface area (N)
FORCE_SCALE = 0.01
CONTACT_STIFFNESS = (10.0, 100.0)  # automatic K_c: max(10 K, 100 mu / h) (N/mm^3)
# names of old checkpoint arrays (files of schema 0.2 before the rename), by current name
_OLD_NAMES = {"max_separation": "max_opening", "gap_at_last_step": "opening_at_last_step"}


def mirror_constraints(geometry, dim: int, axisymmetric: bool):
    """(Dirichlet patterns by component, inclined mirror normals by face name): the grip holds
    every component; an axis-aligned mirror face holds its normal component; the axis holds
    u_r; other mirror faces get the normal penalty."""
    comps = ("x", "y", "z")[:dim]
    fixed: dict[str, list[str]] = {c: [GRIP] for c in comps}
    inclined: dict[str, tuple[float, ...]] = {}
    for name, normal in geometry.symmetry_normals.items():
        aligned = [i for i, n in enumerate(normal) if abs(abs(n) - 1) < _ALIGNED]
        if aligned:
            fixed[comps[aligned[0]]].append(name)
        else:
            inclined[name] = normal
    if axisymmetric:
        fixed["x"].append(AXIS)
    return {c: "|".join(v) for c, v in fixed.items()}, inclined


def is_periodic(config: Config) -> bool:
    """Whether the run's cell has periodic side faces (the lattice's periodic cell)."""
    return config.geometry.model == "lattice" and config.geometry.cell == "periodic"


def problem_field(config: Config, mesh, geometry=None) -> tuple[MixedField, dict]:
    """The Taylor-Hood field of a run on ``mesh`` and the inclined mirror faces; with
    ``geometry``, its constraints (Dirichlet data do not change the DOFs: the stored-state
    reader builds its field with this, without them)."""
    axisymmetric = mesh.dim == 2
    fixed, inclined = mirror_constraints(geometry, mesh.dim, axisymmetric) if geometry else ({}, {})
    periodic = is_periodic(config)
    if geometry is not None and periodic != bool(getattr(geometry, "periodic_pairs", None)):
        raise ValueError(f"geometry: a {config.geometry.cell!r} cell of model "
                         f"{config.geometry.model!r} with periodic faces {geometry.periodic_pairs!r}")
    field = MixedField(mesh, order=config.mesh.order, axisymmetric=axisymmetric, fixed=fixed,
                       periodic=periodic)
    return field, inclined


class Energies:
    """Bulk elastic energy and interface potential (N mm of the cell) of the current state, each
    evaluated by a form holding the same integrand that the problem solves (its own quadrature
    rules)."""

    def __init__(self, field, material, bulk, interface_density, ds):
        self.field = field
        self.bulk = ng.BilinearForm(field.space, symmetric=True)
        self.bulk += ng.Variation(bulk * ng.dx)
        self.interface = ng.BilinearForm(field.space, symmetric=True)
        self.interface += ng.Variation(interface_density * ds)
        u, p = field.fields()
        self._bulk_now = bulk_energy(field, material, u, p).Compile()

    def __call__(self) -> tuple[float, float]:
        vec = self.field.gfu.vec
        world = parallel.world()
        return world.sum(self.bulk.Energy(vec)), world.sum(self.interface.Energy(vec))

    def admissible(self) -> bool:
        """False if an element is turned inside out somewhere (J <= 0 at a point of NGSolve's
        default integration rule, order 5, finer than the form's own): the bulk energy, with
        its ln J, is not finite there, while the residual, with 1/J, can still vanish, so
        Newton may converge to such a state (seen after relaxation jumps at the very end of
        detachment)."""
        return math.isfinite(parallel.world().sum(ng.Integrate(self._bulk_now * ng.dx, self.field.mesh)))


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
        self.pull = 1 if self.axisymmetric else 2  # component index of the grip motion
        h = model.rim_size
        c = config.cohesive
        self.field, self.inclined = problem_field(config, mesh, geo)
        self.material = NeoHookean(self.mu)
        self.region = mesh.Boundaries(interface_region("probe" if self.is_probe else "lattice"))
        K_c = c.contact_stiffness or max(CONTACT_STIFFNESS[0] * c.stiffness,
                                         CONTACT_STIFFNESS[1] * self.mu / h)
        self.interface = Interface(self.field, rigid_surface(config), make_law(c),
                                   c.activation, K_c, mode_mixity(c), self.region, config.mesh.order,
                                   interface_rule_order(config.mesh.order, mesh.dim,
                                                        config.mesh.interface_order),
                                   augmented=c.contact == "augmented")
        self.law = self.interface.law
        self.rules = self.interface.rules
        self.friction = (CoulombFriction(self.interface, c.friction, c.friction_stiffness or K_c)
                         if c.friction > 0 else None)
        self.drag = InterfaceDrag(self.interface)
        self.newmark = (Newmark(self.field, config.material.density, config.solver.newmark_gamma,
                                config.loading.speed, self.pull)
                        if config.solver.method == "dynamic" else None)
        self.viscosity = InterfaceViscosity(self.interface, c.viscosity) if c.viscosity > 0 else None
        self.form, self.energies = self._forms(h)
        self.free = self.field.space.FreeDofs()
        self.grip_indicator = ng.GridFunction(self.field.space)
        self.grip_indicator.components[self.pull].Set(1, definedon=mesh.Boundaries(GRIP))
        self.grip_displacement = 0.0
        theta = math.radians(config.loading.shear_direction)
        self.shear_direction = (math.cos(theta), math.sin(theta))
        self.travel = 0.0  # mm, sideways grip displacement along shear_direction
        self.travel_indicator = None
        if not self.axisymmetric:
            self.travel_indicator = ng.GridFunction(self.field.space)
            for k, c_k in enumerate(self.shear_direction):
                self.travel_indicator.components[k].Set(c_k, definedon=mesh.Boundaries(GRIP))
        self._residual = self.field.gfu.vec.CreateVector()
        self._parts = None  # the forms of traction_parts, made on first use

    # --- set-up ----------------------------------------------------------------------------
    def _forms(self, h: float):
        """The total potential as one form, and the energies from the same integrands."""
        f = self.field
        u, _ = f.split()
        weight = f.volume_weight()
        form = ng.BilinearForm(f.space, symmetric=True)
        ds = self.interface.ds
        phi = self.interface.potential(u)
        bulk, interface = energies_for(
            [bulk_request(f, self.material), (weight * (phi + self.drag.energy(u)), "interface", None)],
            self.config.solver.compile, f.ndof, self.model.mesh.dim)
        form += ng.Variation(bulk * ng.dx)
        form += ng.Variation(interface * ds)
        interface_density = weight * phi
        if self.friction is not None:
            friction = weight * self.friction.potential(u)
            form += ng.Variation(friction.Compile() * ds)
            interface_density = interface_density + friction
        if self.newmark is not None:
            form += ng.Variation(self.newmark.energy(u).Compile() * ng.dx)
        if self.viscosity is not None:
            form += ng.Variation(self.viscosity.energy(u).Compile() * ds)
        kappa = MIRROR_PENALTY * self.mu / h
        for name, normal in self.inclined.items():
            un = sum(ni * ui for ni, ui in zip(normal, u))
            form += ng.Variation((0.5 * kappa * weight * un * un).Compile()
                                 * ng.ds(definedon=self.model.mesh.Boundaries(name)))
        return form, Energies(f, self.material, bulk, interface_density.Compile(), ds)

    def scales(self) -> dict[int, float]:
        """The force scale (N) of the displacement components and the volume scale (mm^3) of
        the pressure, by component: the larger of the preload and FORCE_SCALE x sigma x the
        interface area, and the volume of the cell."""
        c = self.config
        geo = self.model.geometry
        area = math.pi * geo.contact_radius**2 * self.fraction if self.is_probe else geo.area
        force = max(c.loading.preload * self.fraction, c.cohesive.strength * area * FORCE_SCALE)
        volume = parallel.world().sum(ng.Integrate(self.field.volume_weight(), self.model.mesh))
        n_u = self.model.mesh.dim
        return {**{k: force for k in range(n_u)}, n_u: volume}

    # --- kinematics of the solution ------------------------------------------------------------
    def gap(self, u=None):
        """The signed distance g(X + u) (mm; CF) to the rigid surface of trial functions ``u`` or
        of the solution: a CF of u alone, to draw or to evaluate anywhere. Inside the rigid body
        the contact measures the distance to the entry face instead (:meth:`Interface.gap`, a
        history held at the interface's quadrature points only)."""
        if u is None:
            u, _ = self.field.fields()
        return self.interface.signed_gap(u)

    # --- time steps (dynamic, viscous) -----------------------------------------------------------
    @property
    def dynamic(self) -> bool:
        return self.newmark is not None

    @property
    def timed(self) -> bool:
        """Whether steps are time steps (dynamic or viscous)."""
        return self.newmark is not None or self.viscosity is not None

    def begin_time_step(self, dt: float) -> None:
        """Set the rate terms for a step of dt seconds from the last accepted state."""
        for term in (self.newmark, self.viscosity):
            if term is not None:
                term.begin(dt)

    def end_time_step(self) -> float:
        """After a converged time step (before :meth:`commit`): update velocity and acceleration;
        return the viscous dissipation of the step (N mm of the cell)."""
        if self.newmark is not None:
            self.newmark.end()
        return self.viscosity.end() if self.viscosity is not None else 0.0

    def kinetic_energy(self) -> float:
        """1/2 rho int |v|^2 dV of the cell (N mm); 0 unless dynamic."""
        return self.newmark.kinetic_energy() if self.newmark is not None else 0.0

    # --- the grip ------------------------------------------------------------------------------
    def move_grip(self, d: float, predictor: str) -> None:
        """Move the grip to d (mm) with the whole body: ``"rigid"``, the substrate translates
        with the grip (the direction of a detaching state, used for jumps where the tangent is
        near singular); ``"free"``, the stress-free substrate translated rigidly to d (u = d
        along the pull, p = 0), the state after a complete detachment. (The tangent predictor
        is the solver's: :meth:`ngrve.solve.solver.Solver.set_grip`.)"""
        gfu = self.field.gfu
        if predictor == "free":
            gfu.vec[:] = 0.0
            gfu.components[self.pull].vec.data = d * self._ones(self.pull)
            if self.travel != 0.0:  # the substrate translated with the sheared grip
                for k, c_k in enumerate(self.shear_direction):
                    gfu.components[k].vec.data = (self.travel * c_k) * self._ones(k)
        elif predictor == "rigid":
            gfu.components[self.pull].vec.data += (d - self.grip_displacement) * self._ones(self.pull)
        else:
            raise ValueError(f"predictor: unknown {predictor!r} (allowed: rigid, free)")
        self.grip_displacement = d

    def grip_increment(self, d: float):
        """The change of the coefficient vector that moves the grip DOFs to d (zero elsewhere)."""
        gfu = self.field.gfu
        target = ng.GridFunction(self.field.space)
        target.vec.data = gfu.vec
        target.components[self.pull].Set(d, definedon=self.model.mesh.Boundaries(GRIP))
        increment = gfu.vec.CreateVector()
        increment.data = target.vec - gfu.vec
        return increment

    def travel_increment(self, t: float):
        """The change of the coefficient vector that moves the grip DOFs sideways to the travel
        t (mm) along the shear direction (zero elsewhere)."""
        gfu = self.field.gfu
        increment = gfu.vec.CreateVector()
        increment.data = (t - self.travel) * self.travel_indicator.vec
        return increment

    def _ones(self, k: int):
        ones = self.field.gfu.components[k].vec.CreateVector()
        one = ng.GridFunction(self.field.gfu.components[k].space)
        one.Set(1.0)
        ones.data = one.vec
        return ones

    def admissible(self) -> bool:
        """False if an element is turned inside out (:meth:`Energies.admissible`)."""
        return self.energies.admissible()

    # --- figures -------------------------------------------------------------------------------
    def force(self) -> float:
        """Grip force of the cell (N, tensile positive)."""
        self.form.Apply(self.field.gfu.vec, self._residual)
        return ng.InnerProduct(self._residual, self.grip_indicator.vec)

    def force_per_unit(self) -> float:
        """Force per pillar (lattice) or on the whole probe (probe), N."""
        return self.force() / self.fraction

    def forces_per_unit(self) -> tuple[float, float]:
        """(normal F, tangential F_t) per pillar / per probe (N) from one residual."""
        self.form.Apply(self.field.gfu.vec, self._residual)
        normal = ng.InnerProduct(self._residual, self.grip_indicator.vec)
        if self.travel_indicator is None:
            return normal / self.fraction, 0.0
        return (normal / self.fraction,
                ng.InnerProduct(self._residual, self.travel_indicator.vec) / self.fraction)

    def traction_parts(self) -> dict[str, float]:
        """F_t split into friction, contact and cohesive parts, per pillar / per probe (N; module
        docstring): each part's residual tested with the rigid translation along the travel."""
        if self._parts is None:
            self._parts = self._part_forms()
        out = {}
        for name, form in self._parts.items():
            form.Apply(self.field.gfu.vec, self._residual)
            out[name] = ng.InnerProduct(self._residual, self._translation.vec) / self.fraction
        return out

    def _part_forms(self) -> dict:
        f, itf = self.field, self.interface
        u, _ = f.split()
        w = f.volume_weight()
        parts = {"contact": itf.contact_potential(u),
                 "cohesive": itf.b * cohesive_potential(self.law, itf.gap(u), itf.slip2(u), itf.m,
                                                        itf.mixity)}
        if self.friction is not None:
            parts["friction"] = self.friction.potential(u)
        forms = {}
        for name, density in parts.items():
            form = ng.BilinearForm(f.space, symmetric=True)
            form += ng.Variation((w * density).Compile() * itf.ds)
            forms[name] = form
        self._translation = ng.GridFunction(f.space)
        for k, c_k in enumerate(self.shear_direction):
            self._translation.components[k].Set(c_k)
        return forms

    def friction_state(self):
        """The friction figures of the last accepted state (:class:`FrictionState`), or None."""
        return self.friction.state() if self.friction is not None else None

    def state(self):
        """The interface figures of the current state (:class:`InterfaceState`)."""
        return self.interface.state()

    def lowest_z(self) -> float:
        return self.interface.lowest_z()

    def commit(self) -> None:
        """Accept the converged state: bond closed points, raise the damage history."""
        if self.viscosity is not None:
            self.viscosity.commit()
        self.interface.commit()
        if self.friction is not None:
            self.friction.commit()

    # --- checkpoints -------------------------------------------------------------------------
    def _history_fields(self) -> dict:
        fields = dict(self.interface.history.fields())
        for term in (self.newmark, self.viscosity, self.friction):
            if term is not None:
                fields.update(term.fields())
        return fields

    def checkpoint(self) -> dict[str, np.ndarray]:
        """Everything a restart needs, as arrays: the (u, p) coefficient vector ``solution``, the
        grip displacement and the per-quadrature-point history."""
        out = {"solution": self.field.gfu.vec.FV().NumPy().copy(),
               "grip_displacement": np.array(self.grip_displacement)}
        if self.travel != 0.0:
            out["grip_travel"] = np.array(self.travel)
        for name, gf in self._history_fields().items():
            out[name] = gf.vec.FV().NumPy().copy()
        return out

    def load_checkpoint(self, data) -> None:
        """Restore a :meth:`checkpoint` (arrays must come from the same mesh and order)."""
        target = {"solution": self.field.gfu.vec, **{k: gf.vec for k, gf in self._history_fields().items()}}
        last = self.interface.history.last_fields()
        older = not all(name in data for name in last)  # written before bonds were interpolated
        for name, vec in target.items():
            if (older and name in last) or (name == "entry_side" and name not in data):
                continue  # written before it was kept: computed below
            key = name if name in data or name not in _OLD_NAMES else _OLD_NAMES[name]
            values = np.asarray(data[key])
            if values.shape != (vec.size,):
                raise ValueError(f"checkpoint: {name} has {values.shape} values, the problem "
                                 f"needs {vec.size} (different mesh or order?)")
            vec.FV().NumPy()[:] = values
        self.grip_displacement = float(np.asarray(data["grip_displacement"]))
        self.travel = float(np.asarray(data["grip_travel"])) if "grip_travel" in data else 0.0
        if older:
            self.interface.remember()
        elif "entry_side" not in data:
            self.interface.update_entry_side()

    def save(self):
        vec = self.field.gfu.vec.CreateVector()
        vec.data = self.field.gfu.vec
        return vec, self.grip_displacement, self.travel

    def restore(self, saved) -> None:
        vec, d, t = saved
        self.field.gfu.vec.data = vec
        self.grip_displacement, self.travel = d, t
