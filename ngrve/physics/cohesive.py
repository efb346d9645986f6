"""Cohesive laws as interface potentials phi(delta, s; m, b), with damage and contact activation.

delta (mm) is the gap g of :mod:`ngrve.physics.interface`, the signed distance from a substrate
interface point to the rigid surface (negative = penetration; the normal opening where
positive); s (mm) the slip of a bonded point tangential to the surface since it bonded.
Potentials are per unit reference area (N mm / mm^2 = N/mm); tractions in MPa, tensile positive.

Mixed mode as in Abaqus's damage on the effective separation: with delta+ = max(delta, 0),
delta- = min(delta, 0) and the shear ratio beta = K_t / K,

    delta_e = sqrt(delta+^2 + beta |s|^2)
    phi = K_c Q_ec(-delta - ec) + b phi_d(delta_e; m)

The first term is frictionless non-penetration (stiffness K_c, its onset rounded over
ec = eps / 10 and shifted so that no force acts at a positive gap). With
``cohesive.contact = "augmented"`` it is the augmented Lagrangian K_c Q_ec(-delta - ec +
lambda / K_c), lambda >= 0 (MPa) the contact pressure of the last accepted step at the point
(one Uzawa update per accepted step, :meth:`ngrve.physics.interface.Interface.commit`): the
pressure is lambda + K_c (-delta - ec) where in contact, so that under a steady load the
penetration falls from p / K_c (the penalty's) to the step's change of pressure over K_c. The
second the
law on the effective separation, for bonded points only (b = 1), so the fracture energy w is
the same in opening and in shear and both tractions soften together
(``cohesive.mixed_mode = "effective"``, the default).

``mixed_mode = "bk"``: a mode-II fracture energy w_II of its own (``cohesive.work_shear``),
mixed by Benzeggagh and Kenane's rule (Compos. Sci. Technol. 56, 1996, 439) in the mode share
B = beta |s|^2 / delta_e^2 (the shear part of the elastic energy) with the exponent eta
(``cohesive.bk_exponent``, the mode-mixity weight):

    w_c(B) = w + (w_II - w) B^eta,   l^2 = w_c(B) / w,
    phi = K_c Q_ec(-delta - ec) + b l^2 phi_d(delta_e / l; m)

The law is scaled self-similarly in each mode: its stiffness K and its shape are kept (the
elastic part l^2 K (e / l)^2 / 2 = K e^2 / 2 does not see the mode), the onset opening and
the strength scale by l and the work by l^2, so pure shear softens from the strength
sqrt(beta w_II / w) sigma with the work w_II, and every mixity with w_c(B). The history m is the
largest normalised separation delta_e / l: the secant unloading stiffness k_s(m) is then the
same in every mode, and damage only grows (a point damaged in opening is as weak in shear).
phi is a function of (delta, s) only, so NGSolve derives traction and tangent as for the
default law; w_II = w gives l = 1 and the default law exactly.

Bilinear law (work w, strength sigma, stiffness K; delta0 = sigma/K, deltaf = 2 w / sigma):

    T(e) = K e - (K + K_s) R(e - delta0) + K_s R(e - deltaf),   K_s = sigma / (deltaf - delta0),

with the ramp R(x) = max(x, 0) rounded quadratically over |x| < eps, eps = smoothing x delta0
(R_eps = (x + eps)^2 / (4 eps) there): C1 tractions, C2 potentials, Phi = int T with
Q_eps = int R_eps. Newton stalls at unrounded kinks; the rounding removes K eps^2 / 6 of the
work (about 1e-4 w at the default smoothing 0.05).

Exponential law (Xu-Needleman, normal part): Phi = w [1 - (1 + e/delta_c) exp(-e/delta_c)],
delta_c = w / (e sigma), peak sigma at delta_c, initial stiffness e sigma / delta_c.

Damage: the history m is the largest effective separation since bonding. Past the peak
(m > e_peak) a point unloads along the secant k_s = T(m) / m to the origin and reloads along it
to the envelope, phi_d = k_s e^2 / 2 for e <= m and k_s m^2 / 2 + Phi(e) - Phi(m) beyond;
below the peak phi_d = Phi(e), elastic.

Activation: ``contact`` bonds a point when its gap first closes (delta <= 0), ``always``
starts with every point bonded, ``none`` never bonds (frictionless contact, no adhesion).

All functions accept NGSolve CoefficientFunctions or NumPy arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ngrve.lengths import BilinearOpenings, table_work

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
class BilinearLaw(BilinearOpenings):
    """Bilinear law (SPEC "Cohesive laws"), rounded at its kinks, on the effective separation;
    ``delta0`` and ``deltaf`` from :class:`~ngrve.lengths.BilinearOpenings`."""

    work: float          # N/mm
    strength: float      # MPa
    stiffness: float     # N/mm^3
    smoothing: float = 0.05

    @property
    def peak_opening(self) -> float:
        return self.delta0

    @property
    def separation_opening(self) -> float:
        """Separation beyond which the traction is zero (mm)."""
        return self.deltaf + self.eps

    @property
    def eps(self) -> float:
        return self.smoothing * self.delta0

    @property
    def softening_stiffness(self) -> float:
        """Steepest negative slope of the traction, sigma / (deltaf - delta0) (N/mm^3)."""
        return self.strength / (self.deltaf - self.delta0)

    def potential(self, e):
        """Phi(e) for e >= 0 (N/mm)."""
        K, Ks, eps = self.stiffness, self.softening_stiffness, self.eps
        return (0.5 * K * e * e - (K + Ks) * ramp_potential(e - self.delta0, eps)
                + Ks * ramp_potential(e - self.deltaf, eps))

    def traction(self, e):
        """T(e) = dPhi/de for e >= 0 (MPa)."""
        K, Ks, eps = self.stiffness, self.softening_stiffness, self.eps
        return K * e - (K + Ks) * ramp(e - self.delta0, eps) + Ks * ramp(e - self.deltaf, eps)


@dataclass(frozen=True)
class ExponentialLaw:
    """Xu-Needleman normal law with given work and peak traction, on the effective separation."""

    work: float
    strength: float
    smoothing: float = 0.05  # of the contact onset only; the law itself is smooth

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
    def separation_opening(self) -> float:
        """Separation where the traction has fallen to 1e-3 sigma (about 10.4 delta_c)."""
        return 10.4 * self.delta_c

    @property
    def eps(self) -> float:
        return self.smoothing * self.delta_c

    @property
    def softening_stiffness(self) -> float:
        """Steepest negative slope of the traction, K exp(-2) at 2 delta_c (N/mm^3)."""
        return self.stiffness * math.exp(-2)

    def potential(self, e):
        d = e / self.delta_c
        return self.work * (1 - (1 + d) * _exp(-d))

    def traction(self, e):
        d = e / self.delta_c
        return self.work / self.delta_c * d * _exp(-d)


def _ramp_sum(x, knots, slopes, eps: float, integrate: bool, linear_start: bool = False):
    """sum_i (s_i - s_{i-1}) R_eps(x - x_i) with s_{-1} = 0 (or its integral, the Q_eps sum):
    the continuous piecewise-linear function through knots x_0 < x_1 < ... with slope s_i
    on [x_i, x_{i+1}] and s_n beyond the last knot, zero before the first, its kinks rounded.
    ``linear_start``: the first term is s_0 (x - x_0) itself (or its square / 2), not rounded
    (for x >= x_0 only, as a law of the opening e >= 0)."""
    f = ramp_potential if integrate else ramp
    total, before = 0 * x, 0.0
    for i, (x_i, s_i) in enumerate(zip(knots, slopes)):
        if i == 0 and linear_start:
            total = s_i * ((x - x_i) * (x - x_i) / 2 if integrate else x - x_i)
        elif s_i != before:
            total = total + (s_i - before) * f(x - x_i, eps)
        before = s_i
    return total


@dataclass(frozen=True)
class TabulatedLaw:
    """Piecewise-linear law through (e_i, T_i), i = 0..n: e_0 = 0 < e_1 < ... < e_n (mm),
    T_0 = 0, T_i >= 0, T_n = 0 (MPa), zero beyond e_n; each kink rounded over eps = smoothing x
    the shortest interval, as the bilinear law's (which is the table (0, delta0, deltaf),
    (0, sigma, 0)). With slopes s_i = (T_{i+1} - T_i) / (e_{i+1} - e_i) and s_n = 0,

        T(e) = s_0 e + sum_{i>=1} (s_i - s_{i-1}) R_eps(e - e_i),
        Phi(e) = s_0 e^2 / 2 + sum_{i>=1} (s_i - s_{i-1}) Q_eps(e - e_i).

    ``penetrations`` x_j (0 < x_1 < ...; mm) and ``pressures`` p_j (MPa), optional: a compliant
    contact in place of the penalty, the pressure p(x) at penetration x = -delta through
    (0, 0), (x_j, p_j), continued with its last slope (a homogenised pillared surface whose
    pillars sink into the substrate: :mod:`ngrve.upscale`)."""

    openings: tuple[float, ...]
    tractions: tuple[float, ...]
    smoothing: float = 0.05
    penetrations: tuple[float, ...] = ()
    pressures: tuple[float, ...] = ()

    @property
    def slopes(self) -> tuple[float, ...]:
        e, T = self.openings, self.tractions
        return tuple((T[i + 1] - T[i]) / (e[i + 1] - e[i]) for i in range(len(e) - 1)) + (0.0,)

    @property
    def eps(self) -> float:
        return self.smoothing * min(b - a for a, b in zip(self.openings, self.openings[1:]))

    @property
    def stiffness(self) -> float:
        """Initial slope T_1 / e_1 (N/mm^3)."""
        return self.slopes[0]

    @property
    def strength(self) -> float:
        return max(self.tractions)

    @property
    def work(self) -> float:
        """int T de (N/mm), the trapezoidal sum of the table (the rounding removes a little)."""
        return table_work(self.openings, self.tractions)

    @property
    def peak_opening(self) -> float:
        """The opening of the largest traction (the first, where several are equal)."""
        return self.openings[self.tractions.index(self.strength)]

    @property
    def separation_opening(self) -> float:
        return self.openings[-1] + self.eps

    @property
    def softening_stiffness(self) -> float:
        """Steepest negative slope (N/mm^3)."""
        return max(-min(self.slopes), 0.0)

    def potential(self, e):
        return _ramp_sum(e, self.openings, self.slopes, self.eps, True, linear_start=True)

    def traction(self, e):
        return _ramp_sum(e, self.openings, self.slopes, self.eps, False, linear_start=True)

    def pressure_slopes(self) -> tuple[float, ...]:
        """Slopes of p(x) between the pressure knots (N/mm^3); the last continues beyond them."""
        x, p = (0.0,) + self.penetrations, (0.0,) + self.pressures
        return tuple((p[i + 1] - p[i]) / (x[i + 1] - x[i]) for i in range(len(x) - 1))


def damage_potential(law, e, m):
    """phi_d(e; m): the law with secant unloading past the peak (module docstring)."""
    peak = law.peak_opening
    m_eff = maximum(m, 0 * m + peak)
    k_s = law.traction(m_eff) / m_eff
    beyond = 0.5 * k_s * m_eff * m_eff + law.potential(e) - law.potential(m_eff)
    damaged = if_pos(e - m_eff, beyond, 0.5 * k_s * e * e)
    return if_pos(m - peak, damaged, law.potential(e))


@dataclass(frozen=True)
class ModeMixity:
    """How slip enters the damage (module docstring): the shear ratio beta = K_t / K, and the
    mode-II fracture energy over the normal one, w_II / w (1: one energy in every mode), mixed
    with the Benzeggagh-Kenane exponent eta."""

    shear_ratio: float = 1.0
    shear_work_ratio: float = 1.0
    exponent: float = 2.0

    @property
    def scaled(self) -> bool:
        """Whether the mode changes the law (w_II != w)."""
        return self.shear_work_ratio != 1.0


MODE_SHARE_GUARD = 1e-9  # added to B before B^eta: its derivatives stay finite at pure opening


def mode_mixity(cohesive) -> ModeMixity:
    """The :class:`ModeMixity` of a :class:`~ngrve.config.CohesiveConfig`."""
    if cohesive.mixed_mode == "bk":
        return ModeMixity(cohesive.shear_ratio, cohesive.work_shear / cohesive.work, cohesive.bk_exponent)
    return ModeMixity(cohesive.shear_ratio)


def as_mixity(mixity) -> ModeMixity:
    """``mixity`` itself, or the :class:`ModeMixity` of the shear ratio beta alone."""
    return mixity if isinstance(mixity, ModeMixity) else ModeMixity(float(mixity))


def _separation2(delta, slip2, beta: float, law):
    """delta_e^2 = max(delta, 0)^2 + beta |s|^2 + (1e-9 of the peak opening)^2 (the guard at 0)."""
    dpos = maximum(delta, 0 * delta)
    guard = (1e-9 * law.peak_opening) ** 2
    return dpos * dpos + beta * slip2 + guard


def _sqrt(x):
    return ng.sqrt(x) if _is_cf(x) else np.sqrt(x)


def _scale2(slip2, e2, mixity: ModeMixity):
    """l^2 = 1 + (w_II / w - 1) B^eta of a scaled mixity, B = beta |s|^2 / delta_e^2."""
    B = mixity.shear_ratio * slip2 / e2 + MODE_SHARE_GUARD
    return 1.0 + (mixity.shear_work_ratio - 1.0) * B ** mixity.exponent


def mode_scale2(delta, slip2, mixity, law):
    """l^2 = w_c(B) / w = 1 + (w_II / w - 1) B^eta, B = beta |s|^2 / delta_e^2 (1 where the
    mode does not change the law)."""
    mixity = as_mixity(mixity)
    if not mixity.scaled:
        return 1.0
    return _scale2(slip2, _separation2(delta, slip2, mixity.shear_ratio, law), mixity)


def _separation_and_scale2(delta, slip2, mixity: ModeMixity, law):
    """(delta_e / l, l^2), l^2 = 1 where the mode does not change the law."""
    e2 = _separation2(delta, slip2, mixity.shear_ratio, law)
    if not mixity.scaled:
        return _sqrt(e2), 1.0
    scale2 = _scale2(slip2, e2, mixity)
    return _sqrt(e2) / _sqrt(scale2), scale2


def effective_separation(delta, slip2, mixity, law):
    """The separation that drives damage, delta_e / l (module docstring; delta_e itself where the
    mode does not change the law). ``mixity``: a :class:`ModeMixity`, or the shear ratio beta."""
    return _separation_and_scale2(delta, slip2, as_mixity(mixity), law)[0]


def cohesive_potential(law, delta, slip2, m, mixity):
    """l^2 phi_d(delta_e / l; m) (N/mm), the bonded part of phi (module docstring)."""
    mixity = as_mixity(mixity)
    e, scale2 = _separation_and_scale2(delta, slip2, mixity, law)
    return scale2 * damage_potential(law, e, m) if mixity.scaled else damage_potential(law, e, m)


CONTACT_ROUNDING = 0.1  # contact onset rounded over 0.1 eps, shifted to start at delta = 0


def contact_potential(law, delta, penalty: float, shift=None):
    """Frictionless non-penetration K_c Q_ec(-delta - ec + shift) (N/mm): no force at positive
    gaps, the full penalty past a penetration of 2 ec; ``shift`` = lambda / K_c (mm, a CF or 0)
    the augmented Lagrangian's (module docstring; None: the penalty). A law with a pressure table
    (:class:`TabulatedLaw`) gives the compliant contact int p(x) dx, x = -delta - ec, instead,
    its kinks rounded over ec (no shift: a compliant contact is no constraint)."""
    ec = CONTACT_ROUNDING * law.eps
    if getattr(law, "pressures", ()):
        knots = (0.0,) + tuple(law.penetrations[:-1])
        return _ramp_sum(-delta - ec, knots, law.pressure_slopes(), ec, True)
    return penalty * ramp_potential(-delta - ec if shift is None else -delta - ec + shift, ec)


def contact_pressure(law, delta, penalty: float, shift=None):
    """The contact pressure p = -d(contact potential)/d delta (MPa, compressive positive) of
    :func:`contact_potential`: K_c R_ec(-delta - ec + shift), or the table's p(x)."""
    ec = CONTACT_ROUNDING * law.eps
    if getattr(law, "pressures", ()):
        knots = (0.0,) + tuple(law.penetrations[:-1])
        return _ramp_sum(-delta - ec, knots, law.pressure_slopes(), ec, False)
    return penalty * ramp(-delta - ec if shift is None else -delta - ec + shift, ec)


def interface_potential(law, delta, slip2, m, bonded, penalty: float, mixity, shift=None):
    """phi(delta, s; m, b) of the module docstring; ``m`` and ``bonded`` are history fields,
    ``mixity`` a :class:`ModeMixity` (or the shear ratio beta), ``shift`` the contact's
    lambda / K_c (None: the penalty)."""
    return (contact_potential(law, delta, penalty, shift)
            + bonded * cohesive_potential(law, delta, slip2, m, mixity))


def dissipated_energy_density(law, m, bonded, scale2=1.0):
    """Energy dissipated per unit area at a point with history m (N/mm): the work of the law up
    to m minus the elastic energy on the secant, zero below the peak; ``scale2`` l^2 of the
    mode mixity now (``mixed_mode = "bk"``: exact for a point whose mixity stayed as it is while
    it damaged)."""
    peak = law.peak_opening
    m_eff = maximum(m, 0 * m + peak)
    lost = law.potential(m_eff) - 0.5 * law.traction(m_eff) * m_eff
    return bonded * scale2 * if_pos(m - peak, lost, 0 * m)


def make_law(cohesive):
    """The law of a :class:`~ngrve.config.CohesiveConfig`."""
    if cohesive.law == "bilinear":
        return BilinearLaw(cohesive.work, cohesive.strength, cohesive.stiffness, cohesive.smoothing)
    if cohesive.law == "tabulated":
        return TabulatedLaw(cohesive.table_opening, cohesive.table_traction, cohesive.smoothing,
                            cohesive.table_penetration, cohesive.table_pressure)
    return ExponentialLaw(cohesive.work, cohesive.strength, cohesive.smoothing)
