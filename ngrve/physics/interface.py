"""The cohesive interface of the substrate: kinematics, the potential phi, and its history.

At a point X of the substrate's interface faces (reference area dA, names of
:mod:`geometry.names`), displaced by u (mm):

- the gap g = g(X + u) (mm), the signed distance to the rigid surface of :mod:`ngrve.physics.surfaces`
  (negative = penetration), inside the rigid body the distance to the face the point came
  through (its entry face); its unit normal n = grad g / |grad g| (central differences);
- the slip since bonding s = (x - x_b) - ((x - x_b) . n_b) n_b, |s|^2 (mm^2), with the position
  x_b and surface normal n_b where the point touched: a point whose gap closed during a step
  (g_n > 0 at the last accepted step, g <= 0 now) bonds, at the step's end, at the linear
  interpolation x_b = x_n + t (x - x_n), n_b = the normalised n_n + t (n - n_n), t = g_n / (g_n - g),
  not where it slid to (unbonded contact is frictionless) by the end of the step;
- the effective separation e = sqrt(max(g, 0)^2 + beta |s|^2) (mm) that drives damage;
- the potential phi(g, s; m, b) (N/mm) of :mod:`ngrve.physics.cohesive`.

History per interface quadrature point (:class:`InterfaceHistory`, on an
``IntegrationRuleSpaceSurface``): the largest effective separation since bonding m (mm), the
bond flag b (0/1), e at the last accepted step (mm), x_b and n_b, the gap, position and
surface normal at the last accepted step (g_n, x_n, n_n), with ``cohesive.contact =
"augmented"`` the contact multiplier lambda (MPa, the pressure of the last accepted step), and
the entry face (0/1: 1 where
the point was beside the pillar's side wall when it was last outside the rigid body,
``surfaces.PillarArray.beside``; kept while it is inside); it changes only when a step is
accepted (:meth:`Interface.commit`).

The entry face matters at a sharp rim only. With the nearest face, the point of the nominal
axisymmetric cell (czm3, sharp rim, rim band l / 8) pressed 0.19 um through the top
0.06 um from the edge was pushed out sideways, round the edge: the substrate slid round it
and frictionless contact stopped at d = -0.0068 mm, against -0.0209 mm with the entry face.

Bonding where the point touched makes the bonds independent of the compression step. Its
effect was small: nominal axisymmetric cell (10 el/r, 7 um fillet, czm3, interface rule of
order 4), pull-off at grip steps of 2 um against 0.5 um 0.19029 / 0.19189 mN (+0.84%) bonded
at the step's end, 0.19127 / 0.19244 mN (+0.61%) bonded where the points touched; the rest
was the serrated detachment that the finer 2D rule removes (:func:`interface_rule_order`).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import ngsolve as ng
import numpy as np
from ngsolve.comp import IntegrationRuleSpaceSurface

from ngrve import parallel

from ngrve.physics.cohesive import (as_mixity, contact_pressure, contact_potential,
                                    dissipated_energy_density, effective_separation,
                                    interface_potential, mode_scale2)

log = logging.getLogger(__name__)

CLOSED_GAP = 1e-12  # mm: a point whose gap is at most this has touched (contact activation)
NORMAL_STEP = 1e-7  # mm, central-difference step of the surface normal grad g / |grad g|


AXISYMMETRIC_RULE = 8  # x element order: interface quadrature order on 2D meshes
SOLID_RULE = 2         # x element order: on 3D meshes


def interface_rule_order(order: int, dim: int = 3, asked: int = 0) -> int:
    """Order k of the interface quadrature space (``IntegrationRuleSpaceSurface``) whose points
    carry the damage history, for elements of ``order`` on a mesh of dimension ``dim``:
    ``asked`` if > 0 (``mesh.interface_order``), else AXISYMMETRIC_RULE x order in 2D and
    SOLID_RULE x order in 3D.

    2D (segments, k + 1 points each: the nominal axisymmetric cell's 19 interface segments at
    10 el/r carry 95 / 171 / 323 points at k = 4 / 8 / 16): near the pull-off the discrete
    path is serrated, the force rising until the next quadrature point passes the peak
    opening and then dropping, and the pull-off is the top of a serration. Nominal
    axisymmetric cell, 10 el/r, 7 um fillet, czm3, pull-off in mN at grip steps of 2 um /
    0.5 um: k = 4 0.19127 / 0.19244 (+0.61%), k = 8 0.18892 / 0.18868 (-0.13%), k = 16
    0.18843 / 0.18849 (+0.03%). The serration put the pull-off about 2% high and made it
    depend on the step; at k = 16 it does not.

    3D: k = 2 x order, NGSolve's triangle rule of degree 2k (25 points for P2). From degree 8
    on these are collapsed (Duffy) Gauss rules: invariant under swapping a triangle's
    vertices 1 and 2 (the collapse is at vertex 0), not under other renumberings. Mirrored
    copies of surface triangles must therefore swap vertices 1 and 2 (geometry/images.py
    does), or the cells built from wedge images would sample the kinked contact and cohesive
    integrand at points that are not mirror images (measured with the swap 0-1: wedge vs
    triangle cell 0.14% apart in compression, the triangle's solution 0.75% off mirror
    symmetry at 0.25 um indentation; with 1-2: 1.6e-7). The symmetric rules of degree <= 6
    (12 points) avoid the question but sample the contact edge coarsely: the
    nominal pull-off moved by 2.2% at 6 elements along the radius."""
    if asked > 0:
        return asked
    return (AXISYMMETRIC_RULE if dim == 2 else SOLID_RULE) * order


@dataclass(frozen=True)
class InterfaceState:
    """Interface figures of the current state (areas in mm^2 of the cell, energy in N mm)."""

    contact_area: float     # g <= 0
    bonded_area: float      # b = 1
    damaged_area: float     # bonded, past the peak
    open_bonded_area: float  # bonded, inside the cohesive range (m below the separation)
    dissipated_energy: float
    separation_change: float  # largest |e - e_last| / limit over bonded points in the cohesive range


class InterfaceHistory:
    """The per-quadrature-point history of the interface region (see the module docstring)."""

    def __init__(self, mesh, region, order: int, rule_order: int | None = None,
                 augmented: bool = False):
        rule_order = interface_rule_order(order, mesh.dim) if rule_order is None else rule_order
        self.rule_order = rule_order
        self.space = IntegrationRuleSpaceSurface(mesh, order=rule_order, definedon=region)
        self.region = region
        self.rules = self.space.GetIntegrationRules()
        self.m = ng.GridFunction(self.space, "max_separation")
        self.b = ng.GridFunction(self.space, "bonded")
        self.e_last = ng.GridFunction(self.space, "separation_at_last_step")
        dim = mesh.dim
        self.x_bond = [ng.GridFunction(self.space, f"bond_position_{i}") for i in range(dim)]
        self.n_bond = [ng.GridFunction(self.space, f"bond_normal_{i}") for i in range(dim)]
        self.g_last = ng.GridFunction(self.space, "last_gap")
        self.x_last = [ng.GridFunction(self.space, f"last_position_{i}") for i in range(dim)]
        self.n_last = [ng.GridFunction(self.space, f"last_normal_{i}") for i in range(dim)]
        self.side = ng.GridFunction(self.space, "entry_side")
        self.multiplier = ng.GridFunction(self.space, "contact_multiplier") if augmented else None
        self._scratch = ng.GridFunction(self.space)

    def values(self, cf) -> np.ndarray:
        """The values of ``cf`` at the history's points (a copy)."""
        self._scratch.Set(cf, definedon=self.region)
        return self._scratch.vec.FV().NumPy().copy()

    def fields(self) -> dict[str, ng.GridFunction]:
        """The history by checkpoint name."""
        fields = {"max_separation": self.m, "bonded": self.b, "separation_at_last_step": self.e_last}
        fields.update({f"bond_position_{i}": gf for i, gf in enumerate(self.x_bond)})
        fields.update({f"bond_normal_{i}": gf for i, gf in enumerate(self.n_bond)})
        fields.update(self.last_fields())
        fields["entry_side"] = self.side
        if self.multiplier is not None:
            fields["contact_multiplier"] = self.multiplier
        return fields

    def last_fields(self) -> dict[str, ng.GridFunction]:
        """The gap, position and normal at the last accepted step, by checkpoint name."""
        fields = {"last_gap": self.g_last}
        fields.update({f"last_position_{i}": gf for i, gf in enumerate(self.x_last)})
        fields.update({f"last_normal_{i}": gf for i, gf in enumerate(self.n_last)})
        return fields


class Interface:
    """Kinematics, potential and history of the interface of one problem.

    ``surface`` is the rigid surface (:func:`ngrve.physics.surfaces.rigid_surface`), ``law`` the
    cohesive law, ``activation`` one of "contact", "footprint", "always", "none" (footprint:
    the points touching at first contact bond then, no others later), ``penalty`` the contact
    stiffness K_c (N/mm^3), ``mixity`` the :class:`~ngrve.physics.cohesive.ModeMixity` (or the
    shear ratio beta alone), ``region`` the interface boundary, ``order``
    the element order (``rule_order``: the quadrature order of the history, default
    :func:`interface_rule_order`), ``augmented``: the contact as an augmented Lagrangian
    (:mod:`ngrve.physics.cohesive`) instead of the penalty.
    """

    def __init__(self, field, surface, law, activation: str, penalty: float, mixity,
                 region, order: int, rule_order: int | None = None, augmented: bool = False):
        self.field = field
        self.surface = surface
        self.law = law
        self.activation = activation
        self.penalty = penalty
        self.mixity = as_mixity(mixity)
        self.axisymmetric = field.axisymmetric
        self.history = InterfaceHistory(field.mesh, region, order, rule_order, augmented)
        self.region = region
        self.rules = self.history.rules
        self.m, self.b = self.history.m, self.history.b
        self.ds = ng.ds(definedon=region, intrules=self.rules)
        u, _ = field.fields()
        # compiled CFs of the current solution (they follow gfu in place)
        self.gap_cf = self.gap(u).Compile()
        self.separation_cf = self.separation(u).Compile()
        self.scale2_cf = (mode_scale2(self.gap(u), self.slip2(u), self.mixity, law).Compile()
                          if self.mixity.scaled else 1.0)  # l^2 of the mode mixity now
        self.bond_cfs = [cf.Compile() for cf in list(self.position(u)) + self._normal(u)]
        self._pressure_cf = None
        x = self.position(u)
        beside = (self.surface.beside_axisymmetric(*x) if self.axisymmetric
                  else self.surface.beside(*x))
        self.beside_cf = beside.Compile()
        self._start()

    # --- kinematics (of trial functions or of the solution) ----------------------------------
    def position(self, u):
        """Current position X + u (tuple of CFs; axisymmetric: (r, z))."""
        X = (ng.x, ng.y, ng.z)
        return tuple(X[i] + u[i] for i in range(len(u)))

    def _gap_at(self, x, side=None):
        if self.axisymmetric:
            return self.surface.gap_axisymmetric(*x, side=side)
        return self.surface.gap(*x, side=side)

    def gap(self, u):
        """The gap g(X + u) (CF), inside the rigid body to the entry face: it reads the history,
        so evaluate it at the history's points only (``self.ds``, :meth:`InterfaceHistory.values`)."""
        return self._gap_at(self.position(u), self.history.side)

    def signed_gap(self, u):
        """The signed distance of X + u to the rigid surface (CF of u alone, evaluable anywhere)."""
        return self._gap_at(self.position(u))

    def slip2(self, u):
        """|s|^2: squared slip tangential to the surface since bonding (mm^2; CF), as the
        squared norm of s = (x - x_b) - ((x - x_b) . n_b) n_b: never negative, and smooth at
        s = 0. (|x - x_b|^2 - ((x - x_b) . n_b)^2, equal for a unit n_b, cancels to round-off
        of either sign for points pulled straight off: compiled code, with fused multiply-adds,
        made it -1e-20 mm^2 there, below the effective separation's guard (1e-9 peak
        opening)^2 = 3e-23 mm^2, and the separation NaN.)"""
        h = self.history
        d = [xi - xb for xi, xb in zip(self.position(u), h.x_bond)]
        normal = sum(di * ni for di, ni in zip(d, h.n_bond))
        slip = [di - normal * ni for di, ni in zip(d, h.n_bond)]
        return sum(si * si for si in slip)

    def separation(self, u):
        """Effective separation e (CF) that drives damage."""
        return effective_separation(self.gap(u), self.slip2(u), self.mixity, self.law)

    def _normal(self, u):
        """Central-difference gradient of g at X + u (CFs), unit length."""
        x = self.position(u)
        side = self.history.side
        h = NORMAL_STEP
        grad = []
        for i in range(len(x)):
            plus = tuple(xj + (h if j == i else 0.0) for j, xj in enumerate(x))
            minus = tuple(xj - (h if j == i else 0.0) for j, xj in enumerate(x))
            grad.append((self._gap_at(plus, side) - self._gap_at(minus, side)) / (2 * h))
        norm = ng.sqrt(sum(gi * gi for gi in grad) + 1e-30)
        return [gi / norm for gi in grad]

    @property
    def pressure_cf(self):
        """The contact pressure of the current solution (compiled CF, built on first use)."""
        if self._pressure_cf is None:
            self._pressure_cf = self.contact_pressure(self.field.fields()[0]).Compile()
        return self._pressure_cf

    def contact_shift(self):
        """lambda / K_c (mm; CF) of the augmented contact, None for the penalty."""
        m = self.history.multiplier
        return m / self.penalty if m is not None else None

    def contact_potential(self, u):
        """The non-penetration part of phi (N/mm; CF) of the displacement ``u``."""
        return contact_potential(self.law, self.gap(u), self.penalty, self.contact_shift())

    def contact_pressure(self, u):
        """The contact pressure (MPa, compressive positive; CF) of the displacement ``u``."""
        return contact_pressure(self.law, self.gap(u), self.penalty, self.contact_shift())

    def potential(self, u):
        """phi(g, s; m, b) (N/mm; CF) of the displacement ``u`` (trial functions)."""
        return interface_potential(self.law, self.gap(u), self.slip2(u), self.m, self.b,
                                   self.penalty, self.mixity, self.contact_shift())

    # --- values at the history's points --------------------------------------------------------
    def gap_values(self) -> np.ndarray:
        return self.history.values(self.gap_cf)

    def separation_values(self) -> np.ndarray:
        return self.history.values(self.separation_cf)

    # --- history ---------------------------------------------------------------------------------
    def _start(self) -> None:
        """The history at first contact: nothing damaged; bonded everywhere ("always") or where
        the gap is closed ("contact")."""
        h = self.history
        h.m.vec[:] = 0.0
        h.b.vec[:] = 0.0
        if self.activation == "always":
            self._bond(np.ones(h.b.vec.size, dtype=bool))
        gap = None
        if self.activation in ("contact", "footprint"):
            gap = self.gap_values()
            self._bond(gap <= CLOSED_GAP)
        h.e_last.Set(self.separation_cf, definedon=self.region)
        self.remember(gap)

    def update_entry_side(self) -> None:
        """The entry face of each point from the accepted state: where the point is outside
        the rigid body (g_n > 0), the face it is beside; inside, the one it had."""
        h = self.history
        side = h.side.vec.FV().NumPy()
        outside = h.g_last.vec.FV().NumPy() > 0
        side[outside] = h.values(self.beside_cf)[outside]

    def remember(self, gap: np.ndarray | None = None) -> None:
        """Keep gap, position and normal of the accepted state (g_n, x_n, n_n) and the entry
        faces; ``gap``: its gaps where already evaluated."""
        h = self.history
        if gap is None:
            h.g_last.Set(self.gap_cf, definedon=self.region)
        else:
            h.g_last.vec.FV().NumPy()[:] = gap
        for store, cf in zip(h.x_last + h.n_last, self.bond_cfs):
            store.Set(cf, definedon=self.region)
        self.update_entry_side()

    def _bond(self, new: np.ndarray, gap: np.ndarray | None = None) -> None:
        """Bond the points ``new`` (mask): store position and surface normal where each touched,
        interpolated between the last accepted state and now by the gaps (``gap``: the gaps now;
        None: where they are now)."""
        h = self.history
        b = h.b.vec.FV().NumPy()
        new = new & (b == 0) if self.activation == "contact" else new
        if not parallel.world().any(new.any()):  # values() is collective over MPI ranks
            return
        now = [self.history.values(cf)[new] for cf in self.bond_cfs]
        if gap is not None:
            g_n = h.g_last.vec.FV().NumPy()[new]
            t = np.clip(g_n / np.maximum(g_n - gap[new], 1e-300), 0.0, 1.0)
            last = [gf.vec.FV().NumPy()[new] for gf in h.x_last + h.n_last]
            now = [xl + t * (xc - xl) for xl, xc in zip(last, now)]
            dim = len(h.x_bond)
            norm = np.sqrt(sum(ni * ni for ni in now[dim:])) + 1e-300
            now[dim:] = [ni / norm for ni in now[dim:]]
        for store, values in zip(h.x_bond + h.n_bond, now):
            store.vec.FV().NumPy()[new] = values
        b[new] = 1.0

    def commit(self) -> None:
        """Accept the converged state: the augmented contact's multiplier becomes the pressure
        now, bond the points that touched during the step (where they touched), raise the damage
        history, keep the state for the next step's bonds."""
        h = self.history
        if h.multiplier is not None:  # the Uzawa update, with this step's entry faces
            h.multiplier.vec.FV().NumPy()[:] = self.history.values(self.pressure_cf)
        gap = None
        if self.activation == "contact":
            gap = self.gap_values()
            self._bond(gap <= CLOSED_GAP, gap)
        h.e_last.Set(self.separation_cf, definedon=self.region)
        self.remember(gap)
        if self.activation != "none":
            m, b = h.m.vec.FV().NumPy(), h.b.vec.FV().NumPy()
            np.maximum(m, np.where(b > 0, h.e_last.vec.FV().NumPy(), 0.0), out=m)

    # --- figures ---------------------------------------------------------------------------------
    def state(self) -> InterfaceState:
        """Interface figures; ``separation_change`` compares the change of effective separation e
        since the last accepted step with peak/2 (points below the peak) or (separation -
        peak)/8 (softening points), so that both the peak and the softening are resolved."""
        law, h = self.law, self.history
        e = self.separation_values()
        before = h.e_last.vec.FV().NumPy()
        lo = np.minimum(e, before)
        active = (h.b.vec.FV().NumPy() > 0) & (lo < law.separation_opening)
        limit = np.where(lo < law.peak_opening, 0.5 * law.peak_opening,
                         (law.separation_opening - law.peak_opening) / 8)
        change = float(np.max((np.abs(e - before) / limit)[active])) if active.any() else 0.0
        world = parallel.world()
        change = world.max(change)
        w = self.field.volume_weight()
        mesh = self.field.mesh

        def integral(cf):
            return world.sum(ng.Integrate((w * cf) * self.ds, mesh))

        g = self.gap_cf
        contact = integral(ng.IfPos(-g, 1.0, 0.0))
        bonded = integral(self.b)
        damaged = integral(self.b * ng.IfPos(self.m - law.peak_opening, 1.0, 0.0))
        open_bonded = integral(self.b * ng.IfPos(law.separation_opening - self.m, 1.0, 0.0)
                               * ng.IfPos(law.separation_opening - self.separation_cf, 1.0, 0.0))
        dissipated = integral(dissipated_energy_density(law, self.m, self.b, self.scale2_cf))
        return InterfaceState(contact, bonded, damaged, open_bonded, dissipated, change)

    def _on_backing(self):
        """1 where a point is in contact with the backing plane between the pillars: gap closed
        (g <= 0) and the current point at or below the backing, z + h <= 0 (CF); None for a
        surface without a backing (the flat of the probe)."""
        height = getattr(self.surface, "height", None)
        if height is None:
            return None
        z = self.position(self.field.fields()[0])[-1]
        return ng.IfPos(-self.gap_cf, 1.0, 0.0) * ng.IfPos(-(z + height), 1.0, 0.0)

    def backing_contact_area(self) -> float:
        """Area (mm^2 of the cell) in contact with the backing plane (:meth:`_on_backing`); 0 for
        a surface without a backing."""
        below = self._on_backing()
        if below is None:
            return 0.0
        return parallel.world().sum(ng.Integrate((self.field.volume_weight() * below) * self.ds,
                                                 self.field.mesh))

    def backing_contact_from(self) -> float:
        """Least distance (mm, reference configuration) from the nearest pillar axis of an
        interface point in contact with the backing plane (:meth:`_on_backing`); nan where none
        is (or the surface has no backing)."""
        below = self._on_backing()
        if below is None:
            return math.nan
        rho = ng.x if self.axisymmetric else self.surface.axis_distance(ng.x, ng.y)
        touching = self.history.values(rho)[self.history.values(below) > 0.5]
        least = parallel.world().array_min(touching)
        return least if math.isfinite(least) else math.nan

    def traction_free(self) -> bool:
        """Whether no interface point is inside the cohesive range (every gap >= the separation
        opening): the interface then carries no traction."""
        return parallel.world().all(bool(np.all(self.gap_values() >= self.law.separation_opening)))

    def lowest_z(self) -> float:
        """z of the lowest point of the interface face in the current state (mm; pillar tops,
        or the flat surface, at z = 0), over the history's points."""
        return parallel.world().array_min(self.history.values(self.bond_cfs[self.field.mesh.dim - 1]))
