"""Peak figures of the tissue (the substrate) in one state: principal stretch and von Mises stress.

With the deformation gradient F of :meth:`~ngrve.physics.hyperelastic.MixedField.
deformation_gradient` (the axisymmetric one carries the hoop stretch), C = F^T F, B = F F^T and
J = det F (= 1 to the discretisation):

- principal stretches        lambda_i = sqrt(eig_i(C))                       (-)
- peak principal stretch     lambda_max = max_i lambda_i >= 1                (-)
- Cauchy stress              sigma = mu (B - I) / J - p I                    (MPa)
- von Mises stress           sigma_vM = sqrt(3/2 s : s),  s = dev sigma = mu dev(B) / J   (MPa)

(the pressure p drops out of s). Both are taken as the largest value over the points of a Gauss
rule of order 2 (k - 1) + 2 in every element of the substrate (k the displacement order): the
quadrature points of the forms themselves, where the finite-element stress is most accurate, not
the mesh vertices, where a P2 gradient jumps between elements. The point of the peak stretch
(reference coordinates) and the least J over the same points come with them: J falling far
below 1 at a point marks an element the mesh can no longer follow.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import ngsolve as ng
import numpy as np

from ngrve import parallel


@dataclass(frozen=True)
class TissueFigures:
    stretch: float   # peak principal stretch (-)
    mises: float     # peak von Mises stress (MPa)
    where: tuple[float, ...] = ()  # reference coordinates (mm) of the peak stretch's point
    least_J: float = float("nan")  # smallest det F over the points (1 to the discretisation)


class TissueProbe:
    """Evaluates :class:`TissueFigures` of the current solution of ``field`` (a MixedField) for
    a substrate of shear modulus ``mu`` (MPa)."""

    def __init__(self, field, mu: float):
        mesh = field.mesh
        order = 2 * (field.order - 1) + 2
        types = {el.type for el in mesh.Elements(ng.VOL)}
        self.points = mesh.MapToAllElements({et: ng.IntegrationRule(et, order) for et in types}, ng.VOL)
        u, _ = field.fields()
        F = field.deformation_gradient(u)
        self.C = (F.trans * F).Compile()
        J = ng.Det(F)
        self.J = J.Compile()
        self.X = ng.CF((ng.x, ng.y, ng.z)[:mesh.dim])
        B = F * F.trans
        s = mu * (B - ng.Trace(B) / 3 * ng.Id(3)) / J
        self.mises = ng.sqrt(1.5 * ng.InnerProduct(s, s)).Compile()

    def __call__(self) -> TissueFigures:
        world = parallel.world()
        if len(self.points) == 0:  # an MPI rank without elements (rank 0)
            stretch2, mises, where, least_J = -math.inf, -math.inf, (math.nan,) * self.X.dim, math.inf
        else:
            C = np.asarray(self.C(self.points)).reshape(-1, 3, 3)
            lam2 = np.linalg.eigvalsh(C).max(axis=1)
            k = int(np.argmax(lam2))
            stretch2 = float(lam2[k])
            mises = float(np.max(self.mises(self.points)))
            where = tuple(float(c) for c in np.asarray(self.X(self.points)).reshape(len(lam2), -1)[k])
            least_J = float(np.min(self.J(self.points)))
        if world.distributed:  # the largest stretch's place from the rank that has it
            best = world.max(stretch2)
            owner = world.min(world.rank if stretch2 == best else world.size)
            where = world.comm.bcast(where, root=owner)
            stretch2, mises, least_J = best, world.max(mises), world.min(least_J)
        return TissueFigures(float(np.sqrt(stretch2)), mises, where, least_J)
