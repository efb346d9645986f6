"""Exactly incompressible neo-Hookean bulk as a mixed (u, p) energy for NGSolve, 3D and axisymmetric.

With the deformation gradient F = I + grad u, C = F^T F, J = det F and the shear modulus mu (MPa),
the bulk is the Lagrangian (energy density, N mm / mm^3 = MPa)

    L(F, p) = mu/2 (tr C - 3 - 2 ln J) - p (J - 1),

stationary in the displacement u (mm) and in the pressure-like multiplier p (MPa), which enforces
J = 1 exactly in the weak sense; no bulk modulus, no penalty, no locking. Its derivatives are

    P = dL/dF = mu (F - F^-T) - p J F^-T            (first Piola-Kirchhoff stress, MPa)
    sigma = P F^T / J = mu (B - I) / J - p I        (Cauchy stress, B = F F^T)

so p = 0 in the stress-free reference state. Homogeneous uniaxial stretch lambda with free lateral
faces gives F = diag(lambda^-1/2, lambda^-1/2, lambda), p = mu (lambda^-1 - 1) and
P_33 = mu (lambda - lambda^-2), the check of the tests.

Discretisation: Taylor-Hood, continuous P_k displacements and continuous P_(k-1) pressure
(k >= 2), inf-sup stable. Axisymmetric problems use the meridian plane (r, z) = (x, y) of a 2D
mesh, u = (u_r, u_z) and the hoop stretch 1 + u_r / r,

    F = [[1 + du_r/dr, 0, du_r/dz], [0, 1 + u_r/r, 0], [du_z/dr, 0, 1 + du_z/dz]],

and volume integrals carry the weight 2 pi r, so energies and forces are those of the whole body
of revolution. The pressure is eliminated by nothing: the saddle-point tangent is symmetric
indefinite.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import ngsolve as ng
from ngsolve import CF, Det, Id, Inv, Trace, grad, log

from ngrve.physics.compiled import energies_for

AXES = ("x", "y", "z")
AXIS_TOL = 1e-12  # mm: points with r below this are on the axis


@dataclass(frozen=True)
class NeoHookean:
    """Incompressible neo-Hookean solid of shear modulus ``mu`` (MPa)."""

    mu: float

    def lagrangian(self, F, p):
        """L(F, p) = mu/2 (tr C - 3 - 2 ln J) - p (J - 1) (MPa)."""
        J = Det(F)
        return 0.5 * self.mu * (Trace(F.trans * F) - 3 - 2 * log(J)) - p * (J - 1)

    def first_piola(self, F, p):
        """P = mu (F - F^-T) - p J F^-T (MPa)."""
        Finv_T = Inv(F).trans
        return self.mu * (F - Finv_T) - p * Det(F) * Finv_T

    def cauchy(self, F, p):
        """sigma = mu (F F^T - I) / J - p I (MPa)."""
        return self.mu * (F * F.trans - Id(3)) / Det(F) - p * Id(3)


class MixedField:
    """Taylor-Hood space of displacement components and pressure on a 3D or axisymmetric mesh.

    ``fixed`` maps a displacement component ("x", "y", "z"; axisymmetric: "x" = r, "y" = z) to a
    boundary-name pattern where that component is prescribed (Dirichlet). ``periodic`` wraps
    every component in ``ngsolve.Periodic`` (mesh identifications made by the geometry).
    """

    def __init__(self, mesh, order: int = 2, axisymmetric: bool = False,
                 fixed: dict[str, str] | None = None, periodic: bool = False):
        if order < 2:
            raise ValueError(f"order: Taylor-Hood needs displacement order >= 2, got {order}")
        if axisymmetric and mesh.dim != 2:
            raise ValueError("axisymmetric: needs a 2D mesh of the meridian plane")
        if not axisymmetric and mesh.dim != 3:
            raise ValueError("mesh: a non-axisymmetric problem needs a 3D mesh")
        self.mesh = mesh
        self.order = order
        self.axisymmetric = axisymmetric
        self.periodic = periodic
        self.components = AXES[: mesh.dim]
        fixed = dict(fixed or {})
        unknown = set(fixed) - set(self.components)
        if unknown:
            raise ValueError(f"fixed: unknown components {sorted(unknown)} (allowed: {self.components})")
        wrap = ng.Periodic if periodic else (lambda s: s)
        spaces = [wrap(ng.H1(mesh, order=order, dirichlet=fixed.get(c, ""))) for c in self.components]
        spaces.append(wrap(ng.H1(mesh, order=order - 1)))
        self.space = ng.FESpace(spaces)
        self.gfu = ng.GridFunction(self.space)

    @property
    def ndof(self) -> int:
        """The number of DOFs of the whole problem (over every MPI rank: ``ndofglobal``)."""
        return self.space.ndofglobal

    # --- kinematics of trial functions / grid functions -----------------------------------
    def split(self, fields=None):
        """(u, grad_u, p) of trial functions (``fields=None``) or of a tuple of components."""
        parts = self.space.TrialFunction() if fields is None else fields
        *u, p = parts
        return u, p

    def deformation_gradient(self, u, on_axis: bool = False) -> CF:
        """3x3 F = I + grad u (3D) or the axisymmetric F with the hoop stretch 1 + u_r / r;
        ``on_axis``: the hoop stretch's limit 1 + du_r/dr at r = 0 (for drawing and
        post-processing at points on the axis; quadrature never evaluates there)."""
        if not self.axisymmetric:
            return Id(3) + CF(tuple(grad(ui) for ui in u), dims=(3, 3))
        ur, uz = u
        r = ng.x
        gr, gz = grad(ur), grad(uz)
        hoop = ur / r
        if on_axis:
            hoop = ng.IfPos(r - AXIS_TOL, ur / ng.IfPos(r - AXIS_TOL, r, 1.0), gr[0])
        return CF((1 + gr[0], 0, gr[1],
                   0, 1 + hoop, 0,
                   gz[0], 0, 1 + gz[1]), dims=(3, 3))

    def volume_weight(self) -> CF | float:
        """Weight of volume integrals: 2 pi r (axisymmetric) or 1."""
        return 2 * math.pi * ng.x if self.axisymmetric else 1.0

    def fields(self):
        """(u, p) of the current solution as CFs (u a tuple of components)."""
        comps = self.gfu.components
        return list(comps[:-1]), comps[-1]

    def dofs_of(self, component: int) -> range:
        """DOF range of component ``component`` (0.. dim-1 displacement, dim pressure)."""
        return self.space.Range(component)


def bulk_energy(field: MixedField, material: NeoHookean, u=None, p=None) -> CF:
    """The integrand of the bulk Lagrangian times the volume weight (for ``dx``)."""
    if u is None:
        u, p = field.split()
    F = field.deformation_gradient(u)
    return field.volume_weight() * material.lagrangian(F, p)


def compiled_bulk_energy(field: MixedField, material: NeoHookean, mode: str = "auto") -> CF:
    """:func:`bulk_energy` of the trial functions, ``Compile``d for a ``Variation``.

    ``mode``: ``"real"`` compiles it to machine code (``Compile(realcompile=True)``: assembly of
    the tangent about 2-3x faster than interpreted, for about 7 s of C++ compilation, under 1 s
    where the kernel cache holds this code: :mod:`ngrve.physics.kernel_cache`);
    ``"auto"`` takes a compiled energy of this layout if the process has one, and compiles one
    for fields of at least ``compiled.AUTO_DOFS["bulk"]`` DOFs (3D 2500: the nominal wedge cell at 10
    el/r has 3237; 2D 1500: the axisymmetric cell at 40 el/r has 1978, with the rim band at
    n = 8 4192; smaller runs finish before compilation would pay); ``"none"`` interprets. A
    compiled energy is kept for the rest of the process and reused by every field of the same
    layout (dimension, order, periodicity) and shear modulus: its code
    refers to the trial functions through their differential operators, not their mesh, so it
    assembles the same matrices on any mesh (checked in the tests). Where compilation is not
    possible (no ``ngscxx`` or compiler) the interpreted energy is used and a warning logged.
    """
    return energies_for([bulk_request(field, material)], mode, field.ndof, field.mesh.dim)[0]


def bulk_request(field: MixedField, material: NeoHookean) -> tuple[CF, str, tuple]:
    """The bulk energy as a request of :func:`ngrve.physics.compiled.energies_for`: its key is
    the field's layout and the shear modulus (the compiled code is the same on every mesh)."""
    key = ("bulk", field.axisymmetric, field.order, len(field.components), field.periodic, material.mu)
    return bulk_energy(field, material), "bulk", key
