"""The dimensionless form of the pillar-array problem, and the scaling that keeps it.

An incompressible neo-Hookean tissue (E* = 4 mu, MPa) against rigid pillars (radius r, height h,
edge-to-edge gap s, rim fillet f; mm) with a bilinear law (work w, N/mm; strength sigma, MPa;
stiffness K, N/mm^3), pressed to a preload P (N per pillar) on a cell of area A (mm^2) and pulled
off, has by dimensional analysis (lengths scale with r, stresses with E*) the answers

    sigma_pull / E* = F_pull / (E* A) = Pi(a/l, sigma/E*, K r/E*, h/r, s/r, t/r, f/r, P/(E* A))

with a/l = r sigma^2 / (E* w) (l the Hillerborg cohesive-zone length, :mod:`ngrve.lengths`) and
t the substrate thickness; likewise the work of separation per area over w, the tissue's peak
principal stretch (itself dimensionless), its peak von Mises stress over E* and the contact
fraction (of which the backing's share, once the tissue reaches the backing between the pillars,
is part of the answer, not an input). Two of the cohesive groups (a/l and sigma/E*) carry the
physics: a/l the fracture-to-strength transition at small strain (SPEC "Analytic anchors"),
sigma/E* the strain at which the tissue lets go (sigma/E* >~ 1: finite strain). K r/E* only sets
the stiff initial rise (delta0/deltaf small); the mesh, given per pillar radius, and the path
controls (initial gap, step) scale with r.

:func:`scaled` maps a config to the one with every length times ``length`` and every modulus
times ``modulus`` (so forces times modulus x length^2): equal groups, so equal dimensionless
answers to the solver tolerance. It reads each key's unit from the config's own metadata, the one
home of the units. The preload rule of the design maps holds the nominal pressure at a fixed share
of E*: P = p* E* A with the paper's p* (1.2e-4 N on the nominal cell of 0.1358 mm^2 against
E* = 0.02 MPa: p* = 0.0442). Pure Python: imports neither Netgen nor NGSolve.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from ngrve.config import Config, _SECTIONS
from ngrve.lengths import cohesive_zone_length

# the exponents (a, b) of length^a x modulus^b by unit; time is held fixed (quasi-static)
UNIT_SCALING = {"mm": (1, 0), "MPa": (0, 1), "N/mm": (1, 1), "N/mm^3": (-1, 1), "N": (2, 1),
                "mm/s": (1, 0), "N s/mm^3": (-1, 1), "kg/mm^3": (-2, 1), "deg": (0, 0),
                "": (0, 0)}


def paper_pressure_ratio() -> float:
    """p* = P / (E* A) of the paper's nominal case (1.2e-4 N per pillar on configuration 5)."""
    c = Config()
    return c.loading.preload / (c.E_star * c.geometry.cell_area)


PRESSURE_RATIO = paper_pressure_ratio()


@dataclass(frozen=True)
class Groups:
    """The dimensionless inputs of a lattice config (module docstring)."""

    a_over_l: float          # r sigma^2 / (E* w)
    strength_ratio: float    # sigma / E*
    stiffness_ratio: float   # K r / E*
    h_over_r: float
    s_over_r: float          # edge-to-edge gap / r
    t_over_r: float
    fillet_over_r: float
    pressure_ratio: float    # P / (E* A)

    def close_to(self, other: "Groups", rtol: float = 1e-9) -> bool:
        return all(abs(getattr(self, f.name) - getattr(other, f.name))
                   <= rtol * max(abs(getattr(self, f.name)), abs(getattr(other, f.name)), 1e-300)
                   for f in fields(self))


def groups(config: Config) -> Groups:
    """The groups of a lattice-cell config."""
    g, c, E = config.geometry, config.cohesive, config.E_star
    r = g.pillar_radius
    return Groups(r / cohesive_zone_length(E, c.work, c.strength), c.strength / E,
                  c.stiffness * r / E, g.pillar_height / r, (g.pitch - 2 * r) / r,
                  g.substrate_thickness / r, g.rim_fillet / r,
                  config.loading.preload / (E * g.cell_area))


def scaled(config: Config, length: float, modulus: float) -> Config:
    """``config`` with every length times ``length`` and every modulus times ``modulus`` (each
    key scaled by its unit, :data:`UNIT_SCALING`); a cohesive or tissue preset becomes its
    values (preset "none", tissue "none"), the output file is kept."""
    flat = config.as_flat()
    for name, section in _SECTIONS.items():
        for spec in fields(section):
            bounds = spec.metadata.get("bounds")
            if bounds is None:
                continue
            try:
                a, b = UNIT_SCALING[bounds.unit]
            except KeyError:
                raise ValueError(f"{name}.{spec.name}: no scaling for unit {bounds.unit!r}") from None
            if (a, b) == (0, 0):
                continue
            key = f"{name}.{spec.name}"
            factor = length**a * modulus**b
            value = flat[key]
            flat[key] = tuple(v * factor for v in value) if isinstance(value, tuple) else value * factor
    flat["cohesive.preset"] = "none"
    flat["material.tissue"] = "none"
    return Config.from_flat(flat)


def dimensionless(summary: dict, config: Config) -> dict[str, float]:
    """The dimensionless answers of a run's summary (module docstring)."""
    g, E, w = config.geometry, config.E_star, config.cohesive.work
    A = g.cell_area
    nan = float("nan")
    return {"pull_off_stress_over_E": summary["pull_off_force"] / (E * A),
            "work_over_w": summary.get("work_of_separation", nan) / (w * A),
            "stretch_preload": summary.get("tissue_stretch_preload", nan),
            "stretch_peak": summary.get("tissue_stretch_peak", nan),
            "mises_preload_over_E": summary.get("tissue_mises_preload", nan) / E,
            "mises_peak_over_E": summary.get("tissue_mises_peak", nan) / E,
            "contact_fraction": summary.get("contact_area_preload", nan) / A,
            "backing_fraction": summary.get("backing_contact_area_preload", nan) / A}
