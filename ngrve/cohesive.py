"""Normal cohesive laws as interface potentials phi(delta; m, b), with damage and contact activation.

delta (mm) is the normal opening: the signed distance from a substrate interface point to the
rigid surface (negative = penetration). Potentials are per unit reference area (N mm / mm^2 =
N/mm); tractions T = dphi/ddelta in MPa, tensile positive.

Bilinear law (work w, strength sigma, stiffness K; delta0 = sigma/K, deltaf = 2 w / sigma):
the envelope traction is piecewise linear with slopes K_c (delta < 0, non-penetration), K
(0 < delta < delta0), -K_s = -sigma / (deltaf - delta0) and 0 (delta > deltaf). Written as

    T_env(delta) = K_c delta + (K - K_c) R(delta) - (K + K_s) R(delta - delta0) + K_s R(delta - deltaf)

with the ramp R(s) = max(s, 0). Newton stalls at the kinks, so R is rounded over |s| < eps,
eps = smoothing x delta0: R_eps(s) = (s + eps)^2 / (4 eps) there, C1 tractions, C2 potentials;
phi uses Q_eps = int R_eps. The rounding removes K eps^2 / 6 of the work (about 1e-4 w at the
default smoothing 0.05).

Exponential law (Xu-Needleman, normal part): phi = w [1 - (1 + delta/delta_c) exp(-delta/delta_c)]
with delta_c = w / (e sigma), peak traction sigma at delta_c, initial stiffness e sigma / delta_c.

Damage: the history m is the largest opening since bonding. Past the peak (m > delta_peak) the
point unloads along the secant k_s = T_env(m) / m to the origin and reloads along it to the
envelope; below the peak the law is elastic. Compression (delta < 0) is resisted by the
non-penetration stiffness K_c whatever the damage.

Tangential: a bonded point is held at its bond position x_b by a spring of stiffness
K_t (1 - D) on the slip tangential to the rigid surface (normal n_b at bonding),
phi_t = 1/2 K_t (1 - D) |(I - n_b n_b)(x - x_b)|^2, with 1 - D = k_s / K the secant fraction
(as Abaqus's uncoupled cohesive shear); unbonded contact is frictionless.

Activation: b = 1 for a bonded point (follows the law), b = 0 for an unbonded point (contact only:
the secant branch with k_s = 0). ``contact`` activation bonds a point when its gap first closes
(delta <= 0); ``always`` starts with every point bonded.

All functions accept NGSolve CoefficientFunctions or NumPy arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

try:  # NGSolve is always installed with ngrve; the NumPy path serves tests and plotting
    import ngsolve as ng
except ImportError:  # pragma: no cover
    ng = None


def _is_cf(*args) -> bool:
    return ng is not None and any(isinstance(a, ng.CoefficientFunction) for a in args)


def if_pos(c, a, b):
    """a where c > 0, else b (NGSolve IfPos or numpy.where; both branches are evaluated)."""
    if _is_cf(c, a, b):
        return ng.IfPos(c, a, b)
    return np.where(np.asarray(c) > 0, a, b)


def maximum(a, b):
    return if_pos(a - b, a, b)


def minimum(a, b):
    return if_pos(a - b, b, a)


def _exp(x):
    return ng.exp(x) if _is_cf(x) else np.exp(x)


def ramp(s, eps: float):
    """R_eps(s): max(s, 0) rounded quadratically over |s| < eps."""
    if eps <= 0:
        return if_pos(s, s, 0 * s)
    return if_pos(s + eps, if_pos(s - eps, s, (s + eps) * (s + eps) / (4 * eps)), 0 * s)


def ramp_potential(s, eps: float):
    """Q_eps(s) = int_-inf^s R_eps: max(s, 0)^2 / 2 rounded (s^2/2 + eps^2/6 past the rounding)."""
    if eps <= 0:
        return if_pos(s, s * s / 2, 0 * s)
    return if_pos(s + eps, if_pos(s - eps, s * s / 2 + eps * eps / 6,
                                  (s + eps) * (s + eps) * (s + eps) / (12 * eps)), 0 * s)


@dataclass(frozen=True)
class BilinearLaw:
    """Bilinear normal law (SPEC "Cohesive laws"), rounded at its kinks."""

    work: float          # N/mm
    strength: float      # MPa
    stiffness: float     # N/mm^3
    penalty: float       # N/mm^3, non-penetration stiffness K_c
    smoothing: float = 0.05

    @property
    def delta0(self) -> float:
        return self.strength / self.stiffness

    @property
    def deltaf(self) -> float:
        return 2 * self.work / self.strength

    @property
    def peak_opening(self) -> float:
        return self.delta0

    @property
    def separation_opening(self) -> float:
        """Opening beyond which the traction is zero (mm)."""
        return self.deltaf + self.eps

    @property
    def eps(self) -> float:
        return self.smoothing * self.delta0

    @property
    def _softening(self) -> float:
        return self.strength / (self.deltaf - self.delta0)

    @property
    def softening_stiffness(self) -> float:
        """Steepest negative slope of the traction (N/mm^3)."""
        return self._softening

    def envelope_potential(self, delta):
        K, Kc, Ks, e = self.stiffness, self.penalty, self._softening, self.eps
        phi = (0.5 * Kc * delta * delta + (K - Kc) * ramp_potential(delta, e)
               - (K + Ks) * ramp_potential(delta - self.delta0, e)
               + Ks * ramp_potential(delta - self.deltaf, e))
        return phi - (K - Kc) * ramp_potential(0.0, e)  # phi(0) = 0

    def envelope_traction(self, delta):
        K, Kc, Ks, e = self.stiffness, self.penalty, self._softening, self.eps
        return (Kc * delta + (K - Kc) * ramp(delta, e) - (K + Ks) * ramp(delta - self.delta0, e)
                + Ks * ramp(delta - self.deltaf, e))

    def secant_potential(self, delta, k_s):
        """Unloading branch of secant stiffness k_s in tension, K_c in compression."""
        Kc, e = self.penalty, self.eps
        return 0.5 * Kc * delta * delta + (k_s - Kc) * ramp_potential(delta, e) \
            - (k_s - Kc) * ramp_potential(0.0, e)


@dataclass(frozen=True)
class ExponentialLaw:
    """Xu-Needleman normal law with the same work and peak traction as a bilinear preset."""

    work: float
    strength: float
    penalty: float
    smoothing: float = 0.0  # unused: the law is smooth (its only kink, at delta = 0, is mild)

    @property
    def delta_c(self) -> float:
        return self.work / (math.e * self.strength)

    @property
    def stiffness(self) -> float:
        return math.e * self.strength / self.delta_c

    @property
    def peak_opening(self) -> float:
        return self.delta_c

    @property
    def softening_stiffness(self) -> float:
        """Steepest negative slope of the traction, K0 exp(-2) at 2 delta_c (N/mm^3)."""
        return self.stiffness * math.exp(-2)

    @property
    def separation_opening(self) -> float:
        """Opening where the traction has fallen to 1e-3 sigma (about 10.4 delta_c)."""
        return 10.4 * self.delta_c

    def envelope_potential(self, delta):
        d = maximum(delta, 0 * delta) / self.delta_c
        tension = self.work * (1 - (1 + d) * _exp(-d))
        compression = minimum(delta, 0 * delta)
        return tension + 0.5 * self.penalty * compression * compression

    def envelope_traction(self, delta):
        d = maximum(delta, 0 * delta) / self.delta_c
        compression = minimum(delta, 0 * delta)
        return self.work / self.delta_c * d * _exp(-d) + self.penalty * compression

    def secant_potential(self, delta, k_s):
        c = minimum(delta, 0 * delta)
        t = maximum(delta, 0 * delta)
        return 0.5 * self.penalty * c * c + 0.5 * k_s * t * t


def interface_potential(law, delta, m, bonded):
    """phi(delta; m, b) of the module docstring; ``m`` and ``bonded`` are history fields."""
    peak = law.peak_opening
    m_eff = maximum(m, 0 * m + peak)  # secant from the peak on; below it the law is elastic
    k_s = law.envelope_traction(m_eff) / m_eff
    unloading = law.secant_potential(delta, k_s)
    beyond = law.secant_potential(m_eff, k_s) + law.envelope_potential(delta) - law.envelope_potential(m_eff)
    damaged = if_pos(delta - m_eff, beyond, unloading)
    bonded_phi = if_pos(m - peak, damaged, law.envelope_potential(delta))
    contact_only = law.secant_potential(delta, 0.0)
    return bonded * bonded_phi + (1 - bonded) * contact_only


def stiffness_fraction(law, m):
    """1 - D: the secant stiffness over the initial stiffness, 1 below the peak opening."""
    peak = law.peak_opening
    m_eff = maximum(m, 0 * m + peak)
    return if_pos(m - peak, law.envelope_traction(m_eff) / m_eff / law.stiffness, 0 * m + 1.0)


def dissipated_energy_density(law, m, bonded):
    """Energy dissipated per unit area at a point with history m (N/mm): envelope work up to m
    minus the elastic energy on the secant, zero below the peak."""
    peak = law.peak_opening
    m_eff = maximum(m, 0 * m + peak)
    k_s = law.envelope_traction(m_eff) / m_eff
    lost = law.envelope_potential(m_eff) - law.secant_potential(m_eff, k_s)
    return bonded * if_pos(m - peak, lost, 0 * m)


def make_law(cohesive, penalty: float):
    """The law of a :class:`~ngrve.config.CohesiveConfig` with non-penetration stiffness ``penalty``."""
    if cohesive.law == "bilinear":
        return BilinearLaw(cohesive.work, cohesive.strength, cohesive.stiffness, penalty,
                           cohesive.smoothing)
    return ExponentialLaw(cohesive.work, cohesive.strength, penalty)
