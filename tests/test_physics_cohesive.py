"""Cohesive laws of ngrve.physics.cohesive against analytic values (SPEC "Cohesive laws").

- bilinear law (sharp and rounded): work, peak, zero traction past separation, Phi' = T,
  delta0 / deltaf against the SPEC table;
- exponential (Xu-Needleman) law: work, peak, initial slope;
- the rounded ramp R_eps and its potential Q_eps;
- damage (secant unloading / reloading), dissipated energy, effective separation, contact and
  the assembled interface potential;
- the NGSolve CoefficientFunction path gives the NumPy values.

Integrals are computed with Gauss-Legendre on intervals split at the kinks of the law, exact
for the piecewise-quadratic bilinear tractions (up to round-off).
"""

import dataclasses
import math

import netgen.occ as occ
import ngsolve as ng
import numpy as np
import pytest

from ngrve.physics.cohesive import (
    CONTACT_ROUNDING,
    BilinearLaw,
    ExponentialLaw,
    TabulatedLaw,
    contact_potential,
    contact_pressure,
    damage_potential,
    dissipated_energy_density,
    effective_separation,
    interface_potential,
    make_law,
    ramp,
    ramp_potential,
)
from ngrve.config import COHESIVE_PRESETS, CohesiveConfig

PRESETS = ("czm1", "czm2", "czm3", "czm4")
SMOOTHINGS = (0.0, 0.05)
W = 3.0e-4  # N/mm, SPEC: the same work in every preset

# SPEC table: preset -> (sigma MPa, K N/mm^3, delta0 mm, deltaf mm), printed to 3 significant digits
SPEC_TABLE = {
    "czm1": (1.33e-2, 1.0, 0.0133, 0.0451),
    "czm2": (6.50e-3, 0.5, 0.0130, 0.0923),
    "czm3": (2.60e-2, 5.0, 0.0052, 0.0231),
    "czm4": (2.00e-2, 2.0, 0.0100, 0.0300),
}

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)


def gauss_integral(f, breaks, sub=1):
    """int f over [breaks[0], breaks[-1]], 8-point Gauss-Legendre on each of ``sub`` equal
    pieces of every interval between consecutive (sorted, distinct) breaks."""
    b = np.unique(np.asarray(breaks, dtype=float))
    total = 0.0
    for a0, a1 in zip(b[:-1], b[1:]):
        edges = np.linspace(a0, a1, sub + 1)
        for lo, hi in zip(edges[:-1], edges[1:]):
            xm, xr = 0.5 * (lo + hi), 0.5 * (hi - lo)
            total += xr * float(np.sum(_GL_W * f(xm + xr * _GL_X)))
    return total


def bilinear(preset, smoothing=0.05):
    p = COHESIVE_PRESETS[preset]
    return BilinearLaw(p.work, p.strength, p.stiffness, smoothing)


def exponential(preset):
    p = COHESIVE_PRESETS[preset]
    return ExponentialLaw(p.work, p.strength)


def kinks(law):
    """Break points of the bilinear traction (ends of the rounding intervals)."""
    e = law.eps
    return [law.delta0 - e, law.delta0 + e, law.deltaf - e, law.deltaf + e]


def central_difference(f, x, h):
    return (f(x + h) - f(x - h)) / (2 * h)


@pytest.fixture(scope="module")
def line_mesh():
    """A tiny 3D mesh covering x in [-0.1, 0.4] mm, to evaluate CFs of x."""
    box = occ.Box(occ.Pnt(-0.1, -0.05, -0.05), occ.Pnt(0.4, 0.05, 0.05))
    return ng.Mesh(occ.OCCGeometry(box).GenerateMesh(maxh=1.0))


def eval_cf_x(mesh, cf, xs):
    xs = np.asarray(xs, dtype=float)
    zero = np.zeros_like(xs)
    return np.asarray(cf(mesh(xs, zero, zero))).ravel()


# --------------------------------------------------------------------------------------------
# Bilinear law
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("preset", PRESETS)
def test_bilinear_openings_match_spec_table(preset):
    sigma, K, d0, df = SPEC_TABLE[preset]
    p = COHESIVE_PRESETS[preset]
    assert p.work == pytest.approx(W, rel=1e-15)
    assert p.strength == pytest.approx(sigma, rel=1e-15)
    assert p.stiffness == pytest.approx(K, rel=1e-15)
    law = bilinear(preset)
    # exact definitions
    assert law.delta0 == pytest.approx(sigma / K, rel=1e-14)
    assert law.deltaf == pytest.approx(2 * W / sigma, rel=1e-14)
    # the table, printed to 3 significant digits (half a unit of the last digit)
    assert law.delta0 == pytest.approx(d0, abs=5e-5)
    assert law.deltaf == pytest.approx(df, abs=5e-5)
    assert law.delta0 < law.deltaf
    assert law.eps == pytest.approx(0.05 * law.delta0, rel=1e-14)
    assert law.softening_stiffness == pytest.approx(sigma / (law.deltaf - law.delta0), rel=1e-14)
    assert law.separation_opening == pytest.approx(law.deltaf + law.eps, rel=1e-14)
    assert law.peak_opening == law.delta0


@pytest.mark.parametrize("smoothing", SMOOTHINGS)
@pytest.mark.parametrize("preset", PRESETS)
def test_bilinear_work_of_separation(preset, smoothing):
    law = bilinear(preset, smoothing)
    K, eps = law.stiffness, law.eps
    upper = 3 * law.deltaf
    work = gauss_integral(law.traction, [0.0, *kinks(law), upper])
    if smoothing == 0:
        assert work == pytest.approx(W, rel=1e-9)
    else:
        assert work == pytest.approx(W, rel=1e-3)
        deficit = W - work
        assert deficit == pytest.approx(K * eps**2 / 6, rel=0.05)
    # the potential is the integral of the traction
    assert law.potential(np.array(0.0)) == pytest.approx(0.0, abs=1e-18)
    assert float(law.potential(np.array(upper))) == pytest.approx(work, rel=1e-9)


@pytest.mark.parametrize("preset", PRESETS)
def test_bilinear_peak_sharp(preset):
    law = bilinear(preset, 0.0)
    sigma, d0 = law.strength, law.delta0
    assert float(law.traction(np.array(d0))) == pytest.approx(sigma, rel=1e-12)
    e = np.linspace(0.0, 3 * law.deltaf, 20001)
    t = law.traction(e)
    assert t.max() <= sigma * (1 + 1e-12)
    # strictly below the peak on either side of delta0
    assert float(law.traction(np.array(d0 * (1 - 1e-3)))) < sigma * (1 - 0.5e-3)
    assert float(law.traction(np.array(d0 * (1 + 1e-3)))) < sigma
    # the two linear branches
    assert float(law.traction(np.array(0.5 * d0))) == pytest.approx(0.5 * sigma, rel=1e-12)
    mid = 0.5 * (d0 + law.deltaf)
    assert float(law.traction(np.array(mid))) == pytest.approx(0.5 * sigma, rel=1e-12)


@pytest.mark.parametrize("preset", PRESETS)
def test_bilinear_peak_rounded(preset):
    """Rounded law (smoothing 0.05): the maximum of K e - (K + K_s) (e - d0 + eps)^2 / (4 eps)
    is sigma (1 - smoothing K_s / (K + K_s)) at e* = d0 + eps (K - K_s) / (K + K_s)."""
    law = bilinear(preset, 0.05)
    sigma, K, Ks, eps, d0 = law.strength, law.stiffness, law.softening_stiffness, law.eps, law.delta0
    e_star = d0 + eps * (K - Ks) / (K + Ks)
    t_star = sigma * (1 - law.smoothing * Ks / (K + Ks))
    assert float(law.traction(np.array(e_star))) == pytest.approx(t_star, rel=1e-12)
    e = np.linspace(0.0, 3 * law.deltaf, 200001)
    t = law.traction(e)
    assert t.max() == pytest.approx(t_star, rel=1e-8)
    assert e[np.argmax(t)] == pytest.approx(e_star, abs=2 * (e[1] - e[0]))
    # the rounding lowers the peak, by less than smoothing x sigma
    assert t.max() < sigma
    assert sigma - t.max() < law.smoothing * sigma


@pytest.mark.parametrize("smoothing", SMOOTHINGS)
@pytest.mark.parametrize("preset", PRESETS)
def test_bilinear_zero_traction_beyond_separation(preset, smoothing):
    law = bilinear(preset, smoothing)
    e = np.linspace(law.deltaf + law.eps, 3 * law.deltaf, 501)
    t = law.traction(e)
    assert np.max(np.abs(t)) <= 1e-12 * law.strength
    # ... and positive before it
    e_in = np.linspace(1e-3 * law.delta0, law.deltaf - law.eps, 501)[:-1]
    assert np.all(law.traction(e_in) > 0)


@pytest.mark.parametrize("smoothing", SMOOTHINGS)
@pytest.mark.parametrize("preset", PRESETS)
def test_bilinear_potential_derivative_is_traction(preset, smoothing):
    law = bilinear(preset, smoothing)
    h = 1e-7 * law.deltaf
    e = np.linspace(1e-3 * law.delta0, 2.9 * law.deltaf, 1001)
    if smoothing == 0:  # the traction has kinks at delta0 and deltaf: keep away from them
        keep = (np.abs(e - law.delta0) > 10 * h) & (np.abs(e - law.deltaf) > 10 * h)
        e = e[keep]
    else:  # include the rounding intervals themselves
        e = np.concatenate([e, *[k + np.linspace(-law.eps, law.eps, 21) for k in (law.delta0, law.deltaf)]])
    fd = central_difference(law.potential, e, h)
    t = law.traction(e)
    np.testing.assert_allclose(fd, t, rtol=1e-6, atol=1e-6 * law.strength)


@pytest.mark.parametrize("preset", PRESETS)
def test_bilinear_rounded_traction_is_c1(preset):
    law = bilinear(preset, 0.05)
    d = 1e-9 * law.delta0
    for k in kinks(law):
        left, right = law.traction(np.array([k - d, k + d]))
        assert abs(right - left) <= 4 * law.stiffness * d
        # slopes from either side agree (C1)
        h = 1e-6 * law.eps
        sl = (law.traction(np.array(k - d)) - law.traction(np.array(k - d - h))) / h
        sr = (law.traction(np.array(k + d + h)) - law.traction(np.array(k + d))) / h
        assert float(sr) == pytest.approx(float(sl), abs=1e-4 * law.stiffness)


# --------------------------------------------------------------------------------------------
# Exponential law
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("preset", PRESETS)
def test_exponential_law(preset):
    law = exponential(preset)
    w, sigma = law.work, law.strength
    dc = law.delta_c
    assert dc == pytest.approx(w / (math.e * sigma), rel=1e-14)
    # work of separation
    work = gauss_integral(law.traction, [0.0, 40 * dc], sub=400)
    assert work == pytest.approx(w, rel=1e-3)
    assert work == pytest.approx(w * (1 - 41 * math.exp(-40)), rel=1e-10)
    assert float(law.potential(np.array(40 * dc))) == pytest.approx(work, rel=1e-10)
    # peak sigma at delta_c
    assert float(law.traction(np.array(dc))) == pytest.approx(sigma, rel=1e-6)
    e = np.linspace(0.0, 20 * dc, 200001)
    t = law.traction(e)
    assert t.max() == pytest.approx(sigma, rel=1e-8)
    assert e[np.argmax(t)] == pytest.approx(dc, abs=2 * (e[1] - e[0]))
    # initial slope e sigma / delta_c
    h = 1e-8 * dc
    slope = float(law.traction(np.array(h))) / h
    assert slope == pytest.approx(math.e * sigma / dc, rel=1e-6)
    assert law.stiffness == pytest.approx(math.e * sigma / dc, rel=1e-14)
    # Phi' = T
    e = np.linspace(1e-3 * dc, 15 * dc, 301)
    np.testing.assert_allclose(
        central_difference(law.potential, e, 1e-4 * dc), law.traction(e), rtol=1e-6, atol=1e-8 * sigma
    )
    # steepest softening slope K exp(-2) at 2 delta_c
    assert law.softening_stiffness == pytest.approx(law.stiffness * math.exp(-2), rel=1e-14)
    fd2 = central_difference(law.traction, np.array(2 * dc), 1e-5 * dc)
    assert float(-fd2) == pytest.approx(law.softening_stiffness, rel=1e-6)
    # separation opening 10.4 delta_c, where the traction is 10.4 exp(-9.4) sigma = 8.6e-4 sigma
    # (the docstring's "1e-3 sigma" is rounded)
    assert law.separation_opening == pytest.approx(10.4 * dc, rel=1e-14)
    t_sep = float(law.traction(np.array(law.separation_opening)))
    assert t_sep == pytest.approx(10.4 * math.exp(-9.4) * sigma, rel=1e-10)
    assert 0.5e-3 * sigma < t_sep < 1e-3 * sigma


# --------------------------------------------------------------------------------------------
# Ramp
# --------------------------------------------------------------------------------------------

EPS = 0.3


def test_ramp_outside_rounding_is_max():
    s = np.concatenate([np.linspace(-5, -EPS, 101), np.linspace(EPS, 5, 101)])
    np.testing.assert_allclose(ramp(s, EPS), np.maximum(s, 0), rtol=0, atol=1e-15)
    q_expect = np.where(s > 0, s * s / 2 + EPS**2 / 6, 0.0)
    np.testing.assert_allclose(ramp_potential(s, EPS), q_expect, rtol=1e-14, atol=1e-15)


def test_ramp_inside_rounding():
    s = np.linspace(-EPS, EPS, 101)
    np.testing.assert_allclose(ramp(s, EPS), (s + EPS) ** 2 / (4 * EPS), rtol=1e-14, atol=1e-16)
    np.testing.assert_allclose(ramp_potential(s, EPS), (s + EPS) ** 3 / (12 * EPS), rtol=1e-14, atol=1e-16)
    assert np.all(ramp(s, EPS) >= np.maximum(s, 0) - 1e-15)


def test_ramp_sharp():
    s = np.linspace(-2, 2, 401)
    np.testing.assert_array_equal(ramp(s, 0.0), np.maximum(s, 0))
    np.testing.assert_allclose(ramp_potential(s, 0.0), np.maximum(s, 0) ** 2 / 2, rtol=1e-15, atol=0)


@pytest.mark.parametrize("knot", (-EPS, EPS))
def test_ramp_continuity_and_c1(knot):
    d = 1e-10
    h = 1e-6
    for f, df in ((ramp_potential, ramp), (ramp, None)):
        left, right = f(np.array([knot - d, knot + d]), EPS)
        assert abs(right - left) <= 2 * d * 1.0 + 1e-15
        # one-sided slopes agree
        sl = (f(np.array(knot - d), EPS) - f(np.array(knot - d - h), EPS)) / h
        sr = (f(np.array(knot + d + h), EPS) - f(np.array(knot + d), EPS)) / h
        assert float(sr) == pytest.approx(float(sl), abs=1e-5)
        if df is not None:  # Q' = R
            assert float(sl) == pytest.approx(float(df(np.array(knot), EPS)), abs=1e-5)
    # the slope of R is 0 at -eps and 1 at +eps
    slope = (ramp(np.array(knot + h), EPS) - ramp(np.array(knot - h), EPS)) / (2 * h)
    assert float(slope) == pytest.approx(0.0 if knot < 0 else 1.0, abs=1e-5)


def test_ramp_potential_derivative_is_ramp():
    s = np.linspace(-1, 1, 401)
    h = 1e-7
    np.testing.assert_allclose(
        central_difference(lambda v: ramp_potential(v, EPS), s, h), ramp(s, EPS), rtol=1e-6, atol=1e-7
    )


# --------------------------------------------------------------------------------------------
# Damage and dissipation
# --------------------------------------------------------------------------------------------

# a homogenised-looking table: a stiffening-then-softening rise to its peak and a steep drop
ROUGH = TabulatedLaw((0.0, 0.01, 0.03, 0.045, 0.0455, 0.047), (0.0, 3e-4, 8e-4, 1.39e-3, 1.2e-3, 0.0))


def through_bilinear_knots(preset, smoothing=0.05):
    p = bilinear(preset, smoothing)
    return TabulatedLaw((0.0, p.delta0, p.deltaf), (0.0, p.strength, 0.0), smoothing)


LAWS = [pytest.param(bilinear(p, s), id=f"{p}-bilinear-{s}") for p in PRESETS for s in SMOOTHINGS] + [
    pytest.param(exponential(p), id=f"{p}-exponential") for p in PRESETS] + [
    pytest.param(through_bilinear_knots("czm3"), id="czm3-tabulated"), pytest.param(ROUGH, id="rough-tabulated")]


def past_peak(law):
    """A history between the peak and full separation."""
    if isinstance(law, BilinearLaw):
        return 0.5 * (law.delta0 + law.deltaf)
    if isinstance(law, TabulatedLaw):
        return 0.5 * (law.peak_opening + law.openings[-1])
    return 3 * law.delta_c


@pytest.mark.parametrize("law", LAWS)
def test_damage_below_peak_is_elastic(law):
    e = np.linspace(0.0, 3 * law.separation_opening, 601)
    for m in (0.0, 0.3 * law.peak_opening, 0.999 * law.peak_opening):
        phi = damage_potential(law, e, np.full_like(e, m))
        np.testing.assert_allclose(phi, law.potential(e), rtol=1e-14, atol=1e-20)


@pytest.mark.parametrize("law", LAWS)
def test_damage_secant_unloading_and_reloading(law):
    m = past_peak(law)
    k_s = float(law.traction(np.array(m))) / m
    assert 0 < k_s < law.stiffness
    # unloading / reloading along the secant to the origin
    e_in = np.linspace(0.0, m, 301)
    phi_in = damage_potential(law, e_in, np.full_like(e_in, m))
    np.testing.assert_allclose(phi_in, 0.5 * k_s * e_in**2, rtol=1e-12, atol=1e-20)
    h = 1e-7 * m
    e_mid = e_in[1:-1]
    fd = central_difference(lambda v: damage_potential(law, v, np.full_like(v, m)), e_mid[e_mid < m - 2 * h], h)
    np.testing.assert_allclose(fd, k_s * e_mid[e_mid < m - 2 * h], rtol=1e-6, atol=1e-9 * law.strength)
    # continuous at e = m
    d = 1e-10 * m
    left, at, right = damage_potential(law, np.array([m - d, m, m + d]), np.full(3, m))
    assert at == pytest.approx(0.5 * k_s * m * m, rel=1e-12)
    assert left == pytest.approx(at, rel=1e-8)
    assert right == pytest.approx(at, rel=1e-8)
    # past m the point rejoins the envelope: phi' = T
    e_out = np.linspace(m * (1 + 1e-4), 3 * law.separation_opening, 301)
    fd = central_difference(lambda v: damage_potential(law, v, np.full_like(v, m)), e_out, h)
    np.testing.assert_allclose(fd, law.traction(e_out), rtol=1e-6, atol=1e-6 * law.strength)
    # and equals k_s m^2 / 2 + Phi(e) - Phi(m) there
    phi_out = damage_potential(law, e_out, np.full_like(e_out, m))
    expect = 0.5 * k_s * m * m + law.potential(e_out) - law.potential(np.array(m))
    np.testing.assert_allclose(phi_out, expect, rtol=1e-12)


@pytest.mark.parametrize("smoothing", SMOOTHINGS)
@pytest.mark.parametrize("preset", PRESETS)
def test_damage_after_full_separation(preset, smoothing):
    """Past deltaf + eps the secant stiffness is zero: no force for any e."""
    law = bilinear(preset, smoothing)
    m = 1.5 * law.separation_opening
    e = np.linspace(0.0, 3 * law.separation_opening, 301)
    phi = damage_potential(law, e, np.full_like(e, m))
    fd = central_difference(lambda v: damage_potential(law, v, np.full_like(v, m)), e[1:], 1e-5 * m)
    assert np.max(np.abs(fd)) <= 1e-8 * law.strength
    assert np.ptp(phi) <= 1e-12 * law.work


@pytest.mark.parametrize("smoothing", SMOOTHINGS)
@pytest.mark.parametrize("preset", PRESETS)
def test_dissipated_energy_bilinear(preset, smoothing):
    law = bilinear(preset, smoothing)
    full = W - law.stiffness * law.eps**2 / 6  # the work of the rounded law
    for m in (law.separation_opening, 1.2 * law.separation_opening, 3 * law.deltaf):
        d = float(dissipated_energy_density(law, np.array(m), 1.0))
        assert d == pytest.approx(full, rel=1e-9)
        assert d == pytest.approx(W, rel=1e-3)
        assert float(dissipated_energy_density(law, np.array(m), 0.0)) == 0.0
    m_below = np.linspace(0.0, law.delta0, 51)[:-1]
    np.testing.assert_array_equal(dissipated_energy_density(law, m_below, 1.0), np.zeros_like(m_below))
    if smoothing == 0:
        # the triangle (0, 0), (delta0, sigma), (m, T(m)) lies between envelope and secant
        m = np.linspace(law.delta0 * 1.01, law.deltaf * 0.99, 41)
        t = law.traction(m)
        np.testing.assert_allclose(
            dissipated_energy_density(law, m, 1.0), 0.5 * (m * law.strength - law.delta0 * t), rtol=1e-12
        )
    # nondecreasing in m
    m = np.linspace(0.0, 1.5 * law.separation_opening, 2001)
    dd = np.diff(dissipated_energy_density(law, m, 1.0))
    assert np.all(dd >= -1e-12 * W)


@pytest.mark.parametrize("preset", PRESETS)
def test_dissipated_energy_exponential(preset):
    law = exponential(preset)
    d = float(dissipated_energy_density(law, np.array(40 * law.delta_c), 1.0))
    assert d == pytest.approx(law.work, rel=1e-3)
    m_below = np.linspace(0.0, law.delta_c, 21)[:-1]
    np.testing.assert_array_equal(dissipated_energy_density(law, m_below, 1.0), np.zeros_like(m_below))


# --------------------------------------------------------------------------------------------
# Effective separation, contact, interface potential
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("beta", (0.0, 0.5, 1.0, 2.0))
@pytest.mark.parametrize("preset", PRESETS)
def test_effective_separation(preset, beta):
    law = bilinear(preset)
    rng = np.random.default_rng(12345)
    delta = rng.uniform(-law.delta0, 2 * law.deltaf, 500)
    slip2 = rng.uniform(0.0, law.deltaf**2, 500)
    slip2[:50] = 0.0
    got = effective_separation(delta, slip2, beta, law)
    expect = np.sqrt(np.maximum(delta, 0) ** 2 + beta * slip2)
    np.testing.assert_allclose(got, expect, rtol=0, atol=1e-9 * law.peak_opening)
    # closed (delta <= 0) and no slip: only the guard remains
    closed = effective_separation(np.array([-law.delta0, 0.0]), np.zeros(2), beta, law)
    assert np.all(closed > 0)
    assert np.all(closed <= 1.01e-9 * law.peak_opening)


@pytest.mark.parametrize("smoothing", SMOOTHINGS)
@pytest.mark.parametrize("preset", PRESETS)
def test_contact_potential(preset, smoothing):
    law = bilinear(preset, smoothing)
    Kc = 10 * law.stiffness
    ec = CONTACT_ROUNDING * law.eps
    # no force, no energy at positive gaps
    dpos = np.linspace(0.0, 3 * law.deltaf, 301)
    np.testing.assert_array_equal(contact_potential(law, dpos, Kc), np.zeros_like(dpos))
    # past a penetration of 2 ec: the full penalty stiffness
    dneg = np.linspace(-2 * law.delta0, -2 * ec, 301)[:-1] - 1e-3 * law.delta0
    phi = contact_potential(law, dneg, Kc)
    h = 1e-7 * law.delta0
    fd = central_difference(lambda v: contact_potential(law, v, Kc), dneg, h)
    # d phi / d delta = -K_c R_ec(-delta - ec) = K_c (delta + ec): stiffness K_c, onset shifted by ec
    np.testing.assert_allclose(fd, Kc * (dneg + ec), rtol=1e-6, atol=1e-9 * Kc * law.delta0)
    # phi - K_c delta^2 / 2 - K_c ec delta is a constant (K_c ec^2 (1/2 + 1/6))
    rest = phi - 0.5 * Kc * dneg**2 - Kc * ec * dneg
    np.testing.assert_allclose(rest, Kc * ec**2 * (0.5 + 1 / 6), rtol=1e-6, atol=1e-12 * Kc * law.delta0**2)
    # second derivative K_c
    H = 1e-3 * law.delta0
    c = lambda v: contact_potential(law, v, Kc)  # noqa: E731
    fd2 = (c(dneg + H) - 2 * c(dneg) + c(dneg - H)) / H**2
    np.testing.assert_allclose(fd2, Kc, rtol=1e-6)
    if smoothing == 0:  # no rounding: exactly the penalty K_c delta^2 / 2
        np.testing.assert_allclose(phi, 0.5 * Kc * dneg**2, rtol=1e-14)
    # compressive (pushing out) and monotone force in the rounding zone
    dz = np.linspace(-3 * ec, 0.0, 301)
    force = central_difference(lambda v: contact_potential(law, v, Kc), dz, 1e-3 * max(ec, 1e-6 * law.delta0))
    assert np.all(force <= 1e-12 * Kc * law.delta0)
    assert np.all(np.diff(force) >= -1e-9 * Kc * law.delta0)


@pytest.mark.parametrize("law", LAWS)
def test_interface_potential(law):
    Kc = 10 * law.stiffness
    beta = 1.0
    delta = np.linspace(-law.peak_opening, 3 * law.separation_opening, 401)
    slip2 = np.full_like(delta, (0.3 * law.peak_opening) ** 2)
    for m in (0.0, past_peak(law)):
        mm = np.full_like(delta, m)
        # unbonded: contact only, whatever the slip and history
        phi0 = interface_potential(law, delta, slip2, mm, np.zeros_like(delta), Kc, beta)
        np.testing.assert_array_equal(phi0, contact_potential(law, delta, Kc))
        assert np.all(phi0[delta >= 0] == 0.0)
        # bonded without slip at an open gap: the damage potential of the opening
        dpos = delta[delta > 0.01 * law.peak_opening]
        phi1 = interface_potential(law, dpos, np.zeros_like(dpos), mm[: dpos.size], np.ones_like(dpos), Kc, beta)
        np.testing.assert_allclose(phi1, damage_potential(law, dpos, np.full_like(dpos, m)), rtol=1e-10, atol=1e-20)
        # bonded, closed, with slip: contact + damage of sqrt(beta) |s|
        dneg = delta[delta < 0]
        s2 = slip2[: dneg.size]
        phi2 = interface_potential(law, dneg, s2, mm[: dneg.size], np.ones_like(dneg), Kc, beta)
        expect = contact_potential(law, dneg, Kc) + damage_potential(law, np.sqrt(beta * s2), np.full_like(dneg, m))
        np.testing.assert_allclose(phi2, expect, rtol=1e-10)
    # bonded, intact: the opening traction d phi / d delta is the law's traction
    dpos = np.linspace(0.05, 2.5, 101) * law.peak_opening
    h = 1e-7 * law.peak_opening
    fd = central_difference(
        lambda v: interface_potential(law, v, np.zeros_like(v), np.zeros_like(v), np.ones_like(v), Kc, beta), dpos, h
    )
    np.testing.assert_allclose(fd, law.traction(dpos), rtol=1e-6, atol=1e-6 * law.strength)


# --------------------------------------------------------------------------------------------
# NGSolve CoefficientFunction path and make_law
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("law", [bilinear("czm3", 0.05), bilinear("czm2", 0.0), exponential("czm4")], ids=str)
def test_cf_path_matches_numpy(line_mesh, law):
    xs = np.linspace(-0.05, 0.35, 97)
    x = ng.x
    m = past_peak(law)
    Kc, beta, s2 = 10 * law.stiffness, 0.7, (0.2 * law.peak_opening) ** 2
    cases = [
        (law.traction(x), law.traction(xs)),
        (law.potential(x), law.potential(xs)),
        (ramp(x - law.peak_opening, law.eps), ramp(xs - law.peak_opening, law.eps)),
        (ramp_potential(x - law.peak_opening, law.eps), ramp_potential(xs - law.peak_opening, law.eps)),
        (damage_potential(law, x, ng.CF(m)), damage_potential(law, xs, np.full_like(xs, m))),
        (dissipated_energy_density(law, x, ng.CF(1.0)), dissipated_energy_density(law, xs, 1.0)),
        (contact_potential(law, x, Kc), contact_potential(law, xs, Kc)),
        (effective_separation(x, ng.CF(s2), beta, law), effective_separation(xs, s2, beta, law)),
        (
            interface_potential(law, x, ng.CF(s2), ng.CF(m), ng.CF(1.0), Kc, beta),
            interface_potential(law, xs, s2, np.full_like(xs, m), 1.0, Kc, beta),
        ),
    ]
    for cf, ref in cases:
        assert isinstance(cf, ng.CoefficientFunction)
        got = eval_cf_x(line_mesh, cf, xs)
        scale = max(np.max(np.abs(ref)), 1e-30)
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-12 * scale)


def test_make_law():
    law = make_law(CohesiveConfig.from_preset("czm1", smoothing=0.1))
    assert law == BilinearLaw(3.0e-4, 1.33e-2, 1.0, 0.1)
    law = make_law(CohesiveConfig.from_preset("czm4", law="exponential", smoothing=0.02))
    assert law == ExponentialLaw(3.0e-4, 2.0e-2, 0.02)


# --------------------------------------------------------------------------------------------
# Tabulated law
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("smoothing", SMOOTHINGS)
@pytest.mark.parametrize("preset", PRESETS)
def test_tabulated_through_bilinear_knots_is_the_bilinear_law(line_mesh, preset, smoothing):
    """The table (0, delta0, deltaf), (0, sigma, 0) is the bilinear law: the same sum of rounded
    ramps (every preset has delta0 < deltaf - delta0, so the same rounding width), to
    round-off, in NumPy and as NGSolve CFs; and the config's law is built from the table."""
    law, table = bilinear(preset, smoothing), through_bilinear_knots(preset, smoothing)
    e = np.linspace(0.0, 1.5 * law.deltaf, 3001)
    scale = law.strength
    np.testing.assert_allclose(table.traction(e), law.traction(e), rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(table.potential(e), law.potential(e), rtol=0, atol=1e-12 * law.work)
    x = ng.CoefficientFunction(ng.x)
    xs = np.linspace(0.0, 0.35, 41)
    np.testing.assert_allclose(eval_cf_x(line_mesh, table.traction(x), xs),
                               eval_cf_x(line_mesh, law.traction(x), xs), rtol=0, atol=1e-12 * scale)
    for name in ("peak_opening", "separation_opening", "stiffness", "strength", "softening_stiffness"):
        assert getattr(table, name) == pytest.approx(getattr(law, name), rel=1e-12), name
    assert table.work == pytest.approx(law.work, rel=1e-12)
    config = CohesiveConfig(preset="none", law="tabulated", table_opening=table.openings,
                            table_traction=table.tractions, smoothing=smoothing)
    assert make_law(config) == table
    assert (config.work, config.strength, config.stiffness) == pytest.approx((law.work, law.strength, law.stiffness))


def test_tabulated_law_interpolates_its_table():
    """Sharp (smoothing 0): T(e_i) = T_i, linear in between, zero beyond e_n; Phi' = T and
    Phi(e_n) = the trapezoidal work of the table; rounded, Phi' = T still."""
    sharp = dataclasses.replace(ROUGH, smoothing=0.0)
    e, T = np.array(sharp.openings), np.array(sharp.tractions)
    np.testing.assert_allclose(sharp.traction(e), T, rtol=0, atol=1e-15)
    mid = 0.5 * (e[1:] + e[:-1])
    np.testing.assert_allclose(sharp.traction(mid), 0.5 * (T[1:] + T[:-1]), rtol=0, atol=1e-15)
    assert sharp.traction(np.array([0.05, 1.0])).tolist() == [0.0, 0.0]
    assert float(sharp.potential(np.array(e[-1]))) == pytest.approx(sharp.work, rel=1e-12)
    assert sharp.peak_opening == 0.045 and sharp.strength == 1.39e-3
    assert sharp.softening_stiffness == pytest.approx(1.2e-3 / 0.0015)
    for law in (sharp, ROUGH):
        x = np.linspace(1e-4, 0.05, 997)
        h = 1e-7
        np.testing.assert_allclose(central_difference(law.potential, x, h), law.traction(x),
                                   rtol=0, atol=1e-6 * law.strength)


def test_tabulated_contact_is_its_pressure_table():
    """With a pressure table the contact traction -d phi/d delta is p(x) at penetration
    x = -delta - ec through (0, 0) and the table, continued with its last slope, zero at
    positive gaps; without one it is the penalty."""
    law = TabulatedLaw((0.0, 0.01, 0.02), (0.0, 1e-3, 0.0), 0.0, (0.01, 0.02), (1e-3, 4e-3))
    x = np.array([-0.01, 0.0, 0.005, 0.01, 0.015, 0.02, 0.03])
    want = np.array([0.0, 0.0, 0.5e-3, 1e-3, 2.5e-3, 4e-3, 7e-3])
    pressure = -central_difference(lambda d: contact_potential(law, d, 123.0), -x, 1e-8)
    np.testing.assert_allclose(pressure, want, rtol=0, atol=1e-9)
    plain = dataclasses.replace(law, penetrations=(), pressures=())
    pressure = -central_difference(lambda d: contact_potential(plain, d, 123.0), -x[-1:], 1e-8)
    assert pressure[0] == pytest.approx(123.0 * 0.03, rel=1e-6)


def test_augmented_contact_is_the_penalty_shifted_by_its_multiplier():
    """K_c Q_ec(-delta - ec + lambda / K_c): the pressure is lambda + K_c (-delta - ec) past the
    rounding, the derivative of the potential; it vanishes at gaps beyond lambda / K_c (the
    last step's pressure acts to that range); lambda = 0 is the penalty, exactly."""
    law = bilinear("czm3", 0.05)
    Kc = 10 * law.stiffness
    ec = CONTACT_ROUNDING * law.eps
    lam = 0.02  # MPa
    shift = lam / Kc
    inside = np.linspace(-2 * law.delta0, shift - 2 * ec, 201)
    p = contact_pressure(law, inside, Kc, shift)
    np.testing.assert_allclose(p, lam + Kc * (-inside - ec), rtol=1e-12, atol=1e-12 * lam)
    h = 1e-7 * law.delta0
    fd = central_difference(lambda v: contact_potential(law, v, Kc, shift), inside, h)
    np.testing.assert_allclose(-fd, p, rtol=1e-6, atol=1e-9 * lam)
    beyond = np.linspace(shift + 1e-9 * law.delta0, shift + 3 * law.deltaf, 101)
    np.testing.assert_array_equal(contact_pressure(law, beyond, Kc, shift), np.zeros_like(beyond))
    delta = np.linspace(-2 * law.delta0, law.deltaf, 301)
    np.testing.assert_array_equal(contact_pressure(law, delta, Kc, 0.0), contact_pressure(law, delta, Kc))
    np.testing.assert_array_equal(contact_potential(law, delta, Kc, 0.0), contact_potential(law, delta, Kc))


def test_augmented_contact_needs_the_penalty():
    from ngrve.config import ConfigError, load_config

    with pytest.raises(ConfigError, match="cohesive.contact"):
        load_config(None, ["cohesive.preset=none", "cohesive.law=tabulated", "cohesive.contact=augmented",
                           "cohesive.table_opening=[0, 0.001, 0.01]", "cohesive.table_traction=[0, 0.01, 0]",
                           "cohesive.table_penetration=[0.001, 0.01]", "cohesive.table_pressure=[0.01, 0.2]"])
    with pytest.raises(ConfigError, match="cohesive.contact"):
        load_config(None, ["cohesive.contact=lagrange"])
