"""The characteristic lengths of a cohesive law (SPEC "Cohesive laws", "Mesh measure"); mm, N, MPa.

With work of adhesion w (N/mm), peak traction sigma (MPa) and initial stiffness K (N/mm^3):

- opening at peak traction of the bilinear law:        delta0 = sigma / K         (mm)
- opening at full separation of the bilinear law:      deltaf = 2 w / sigma       (mm)
- Hillerborg cohesive-zone length (M = 1):             l = E* w / sigma^2         (mm)
- work of a tabulated (piecewise-linear) law:          w = sum (T_i + T_i+1) / 2 (e_i+1 - e_i)  (N/mm)

with E* the plane-strain modulus of the substrate (MPa). This module is their one home: the
config (:class:`~ngrve.config.CohesiveConfig`), the laws (:class:`~ngrve.physics.cohesive.BilinearLaw`)
and the analytic references (:mod:`ngrve.reference`) use it. Pure Python: it imports neither
Netgen nor NGSolve.
"""

from __future__ import annotations


def bilinear_delta0(strength: float, stiffness: float) -> float:
    """Opening at peak traction of the bilinear law, sigma / K (mm)."""
    return strength / stiffness


def bilinear_deltaf(work: float, strength: float) -> float:
    """Opening at full separation of the bilinear law, 2 w / sigma (mm)."""
    return 2 * work / strength


def table_work(openings, tractions) -> float:
    """Work (N/mm) of the piecewise-linear law through (openings (mm), tractions (MPa)): the
    trapezoidal sum, the area under the table."""
    return float(sum(0.5 * (tractions[i] + tractions[i + 1]) * (openings[i + 1] - openings[i])
                     for i in range(len(openings) - 1)))


def cohesive_zone_length(E_star: float, w: float, sigma: float) -> float:
    """Hillerborg length E* w / sigma^2 (mm) for a plane-strain modulus E_star (MPa)."""
    return E_star * w / sigma**2


class BilinearOpenings:
    """``delta0`` and ``deltaf`` of a bilinear law, for a class with the attributes ``work``
    (N/mm), ``strength`` (MPa) and ``stiffness`` (N/mm^3)."""

    __slots__ = ()

    @property
    def delta0(self) -> float:
        """Opening at peak traction, strength/stiffness (mm)."""
        return bilinear_delta0(self.strength, self.stiffness)

    @property
    def deltaf(self) -> float:
        """Opening at full separation of the bilinear law, 2 work/strength (mm)."""
        return bilinear_deltaf(self.work, self.strength)
