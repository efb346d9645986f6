"""Tissue presets: the substrate's modulus and its adhesion energy with PDMS; mm, N, MPa.

``material.tissue = NAME`` fills ``material.shear_modulus = E / 3`` (incompressible, nu = 1/2)
and ``cohesive.work = w`` wherever the config does not give them; explicit keys stay the main
interface and win. The cohesive strength and stiffness stay the adhesive's (czm3 by default):
no tissue below has a measured traction-separation law with PDMS.

Presets (E: Young's modulus at small strain; w: adhesion energy with PDMS):

- ``neural`` (electrodes on the cortex): E = 1.389 kPa, the flat-punch indentation modulus of
  bovine gray matter, S. Budday et al., "Mechanical properties of gray and white matter brain
  tissue by indentation", J. Mech. Behav. Biomed. Mater. 46 (2015) 318-330 (white matter:
  1.895 kPa; the paper's Sec. 4 quotes 1-10 kPa for neural tissue). w = 3.0e-4 N/mm is *assumed*
  (the paper's PDMS / PVC value): no PDMS-brain adhesion energy is known to us.
- ``pvc`` (the paper's synthetic substrate, PVC plastisol): E = 15 kPa (mu = 5 kPa, the paper's
  Table 1), w = 3.0e-4 N/mm (the paper's presets). The reference case of every study.
- ``aorta`` (a stent graft on the intima): E = 60.3 kPa, the instantaneous nanoindentation modulus
  of the inner half of the porcine descending thoracic aortic wall, A. Hemmasizadeh, M. Autieri,
  K. Darvish, "Multilayer material properties of aorta determined from nanoindentation tests",
  J. Mech. Behav. Biomed. Mater. 15 (2012) 199-207 (outer half 70.3 kPa). Tensile tests of the
  whole wall give 0.1-1 MPa (the paper's Sec. 4); an indenting pillar loads the surface layer.
  w = 3.0e-4 N/mm is *assumed*, as for ``neural``.
- ``bowel`` (capsule treads on the small-bowel mucosa): E = 180 kPa, the low-strain modulus of
  porcine small intestine along the circumference in planar biaxial tests, B. S. Terry, X. Wang,
  J. A. Schoen, M. E. Rentschler, "A preconditioning protocol and biaxial mechanical measurement
  of the small intestine", Int. J. Exp. Comput. Biomech. 2(4) (2014) (longitudinal: 307 kPa).
  w = 5.5e-4 N/mm (0.055 mJ/cm^2), the mean peel strength of porcine small-bowel mucosa on
  micro-patterned PDMS and other capsule materials, B. S. Terry et al., "Small intestine mucosal
  adhesivity to in vivo capsule robot materials", J. Mech. Behav. Biomed. Mater. 15 (2012) 24-32
  (tack: 1.98e-3 N/mm).

The moduli come from different tests (indentation, biaxial tension): they place each tissue on
the 1 kPa - 1 MPa axis of the design maps, no more. Pure Python: imports neither Netgen nor NGSolve.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tissue:
    name: str
    E: float          # MPa, Young's modulus at small strain
    work: float       # N/mm, adhesion energy with PDMS
    work_measured: bool
    source: str

    @property
    def shear_modulus(self) -> float:
        """mu = E / 3 (MPa), incompressible."""
        return self.E / 3

    @property
    def E_star(self) -> float:
        """Plane-strain modulus (MPa), :func:`plane_strain_modulus`."""
        return plane_strain_modulus(self.E)


def plane_strain_modulus(E: float) -> float:
    """E* = E / (1 - nu^2) = 4 E / 3 (MPa) of an incompressible tissue of Young's modulus E."""
    return 4 * E / 3


TISSUES: dict[str, Tissue] = {t.name: t for t in (
    Tissue("neural", 1.389e-3, 3.0e-4, False, "Budday et al. 2015, JMBBM 46:318 (gray matter, indentation)"),
    Tissue("pvc", 1.5e-2, 3.0e-4, True, "Kern, Long, Rentschler 2018, Mech. Mater. 119:65 (Table 1)"),
    Tissue("aorta", 6.03e-2, 3.0e-4, False, "Hemmasizadeh et al. 2012, JMBBM 15:199 (inner wall, nanoindentation)"),
    Tissue("bowel", 1.8e-1, 5.5e-4, True, "Terry et al. 2014, IJECB 2(4) (biaxial); Terry et al. 2012, JMBBM 15:24 (peel)"),
)}

# the range of tissue moduli the design maps cover (MPa), the paper's Sec. 4 span
E_RANGE = (1.0e-3, 1.0)


def tissue(name: str) -> Tissue:
    """The preset ``name``; KeyError names the allowed ones."""
    try:
        return TISSUES[name]
    except KeyError:
        raise KeyError(f"unknown tissue {name!r} (allowed: {', '.join(TISSUES)})") from None
