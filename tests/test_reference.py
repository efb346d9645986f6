"""The analytic references of ngrve.reference against the values SPEC prints for them."""

import math

import pytest

from ngrve import reference


def test_dugdale_flat_punch_matches_spec_column():
    """SPEC's Dugdale column (closed form, three digits) at a / l = 0.25..16; the limits: the
    strength sigma pi a^2 as a / l -> 0 (ratio sqrt(pi a / (8 l))), Kendall as a / l -> oo."""
    spec = {0.25: 0.313, 0.5: 0.443, 1: 0.627, 2: 0.827, 4: 0.916, 8: 0.959, 16: 0.979}
    for x, value in spec.items():
        assert reference.dugdale_flat_punch_ratio(x) == pytest.approx(value, abs=6e-4)
    x = 1e-4
    assert reference.dugdale_flat_punch_ratio(x) == pytest.approx(math.sqrt(math.pi * x / 8), rel=1e-3)
    assert 0.995 < reference.dugdale_flat_punch_ratio(1e4) < 1
    with pytest.raises(ValueError, match="a_over_l"):
        reference.dugdale_flat_punch_ratio(0)


def test_bilinear_curve_lies_below_dugdale_and_kendall():
    """The bilinear law's curve (SPEC table) rises with a / l, stays below the Dugdale curve
    (the same w and sigma spread over a longer zone) and below Kendall."""
    xs = sorted(reference.BILINEAR_FLAT_PUNCH)
    values = [reference.BILINEAR_FLAT_PUNCH[x] for x in xs]
    assert values == sorted(values) and values[-1] < 1
    assert all(v < reference.dugdale_flat_punch_ratio(x) for x, v in zip(xs, values))


def test_cattaneo_mindlin_limits():
    """Small Q: Mindlin's tangential stiffness 8 G a / (2 - nu); Q = mu P: the stick zone vanishes
    and delta = 3 mu P (2 - nu) / (16 G a); Q beyond mu P is refused."""
    import math

    import pytest

    from ngrve.reference import mindlin_displacement, mindlin_stick_radius

    G, nu, a, mu, P = 0.005, 0.5, 0.5, 0.5, 1e-3
    Q = 1e-6 * mu * P
    assert Q / mindlin_displacement(G, nu, a, Q, mu, P) == pytest.approx(8 * G * a / (2 - nu), rel=1e-5)
    assert mindlin_displacement(G, nu, a, mu * P, mu, P) == pytest.approx(3 * mu * P * (2 - nu) / (16 * G * a))
    assert mindlin_stick_radius(a, mu * P, mu, P) == 0.0
    assert mindlin_stick_radius(a, 0.5 * mu * P, mu, P) == pytest.approx(a * 0.5 ** (1 / 3))
    with pytest.raises(ValueError, match="partial slip"):
        mindlin_displacement(G, nu, a, 1.01 * mu * P, mu, P)
    assert math.isclose(mindlin_stick_radius(a, 0.0, mu, P), a)


LEVELS = (0.25, 0.5, 0.75, 0.9)


def _coulomb_errors(nu: float, cells: int):
    rows = reference.coulomb_partial_slip(LEVELS, nu, cells)
    radius = [r["stick_radius"] / (1 - r["level"]) ** (1 / 3) - 1 for r in rows]
    displacement = [r["displacement"] / (1 - (1 - r["level"]) ** (2 / 3)) - 1 for r in rows]
    return radius, displacement


def test_coulomb_partial_slip_is_mindlin_for_nu_zero_and_nearly_for_nu_half():
    """nu = 0, where Mindlin's solution is exact: the half-space solver's stick radius within
    2.5% of (1 - Q / (mu P))^(1/3) on 32 cells across the contact (measured +0.1..+0.9%), its
    displacement within 0.3% of Mindlin's (measured -0.1..+0.1%). nu = 1/2, where Mindlin's
    parallel tractions are not Coulomb's: the same to 2.5% and 0.5% (measured +0.1..+1.0%,
    -0.3..-0.1%),
    so Mindlin's formulas are the right reference for the incompressible half probe."""
    for nu, delta_tol in ((0.0, 3e-3), (0.5, 5e-3)):
        radius, displacement = _coulomb_errors(nu, 32)
        assert max(abs(e) for e in radius) < 0.025, (nu, radius)
        assert max(abs(e) for e in displacement) < delta_tol, (nu, displacement)
    with pytest.raises(ValueError, match="levels"):
        reference.coulomb_partial_slip([0.97])
    with pytest.raises(ValueError, match="cells"):
        reference.coulomb_partial_slip([0.5], cells=4)


@pytest.mark.slow
def test_coulomb_partial_slip_converges_to_mindlin_for_nu_zero():
    """Refining 32 -> 64 cells, nu = 0: the largest error of the stick radius against Mindlin
    over the four levels falls (measured 0.93% -> 0.71%; a cell-by-cell stick area, so not at
    every level), to below 1%, and the displacement's to below 0.1% (measured 0.10% -> 0.06%)."""
    coarse, coarse_d = _coulomb_errors(0.0, 32)
    fine, fine_d = _coulomb_errors(0.0, 64)
    assert max(map(abs, fine)) < max(map(abs, coarse)), (coarse, fine)
    assert max(map(abs, fine)) < 0.01 and max(map(abs, fine_d)) < 1e-3, (fine, fine_d)


@pytest.mark.slow
def test_coulomb_stick_radius_table_is_the_solver_s():
    """COULOMB_STICK_RADIUS is what coulomb_partial_slip gives for nu = 1/2 on 128 cells
    (to 5e-5, its five digits; about 2 min alone), within its bar of Mindlin's radius up to
    Q = 0.75 mu P and below Mindlin's at 0.9 mu P by more than its bar."""
    rows = reference.coulomb_partial_slip(LEVELS, 0.5, 128, steps=38)
    for row in rows:
        value, bar = reference.COULOMB_STICK_RADIUS[row["level"]]
        assert row["stick_radius"] == pytest.approx(value, abs=5e-5)
        mindlin = (1 - row["level"]) ** (1 / 3)
        if row["level"] < 0.8:
            assert abs(value - mindlin) < 2 * bar
        else:
            assert mindlin - value > bar


def test_savkoor_briggs_is_the_fracture_criterion_with_mindlins_bonded_energy():
    """At the returned radius a the mode-I energy release rate of JKR, (P1 - P)^2 / (8 pi E* a^3)
    (P1 = 4 E* a^3 / (3 R)), plus the mode-II one of the bonded circle, taken here by a central
    difference of the complementary energy T^2 C(a) / 2 of Mindlin's compliance
    C = (2 - nu) / (8 G a) over the contact area, equals w (to the difference's 1e-8); T = 0 is
    JKR's radius (a0 at P = 0); at T_c the radius is a0 / 2^(1/3) (P = 0) and a larger T is
    refused; savkoor_briggs_shear inverts the radius on the stable branch (to 1e-6 T_c)."""
    import math

    import pytest

    from ngrve.reference import (jkr_zero_load_radius, savkoor_briggs_critical_shear,
                                 savkoor_briggs_radius, savkoor_briggs_shear)

    w, R, E, G, nu = 1e-5, 5.0, 0.02, 0.005, 0.5
    assert savkoor_briggs_radius(0.0, 0.0, w, R, E, G) == pytest.approx(jkr_zero_load_radius(w, R, E))
    for P in (0.0, 2e-4, 1e-3):
        t_c = savkoor_briggs_critical_shear(P, w, R, E, G)
        for T in (0.0, 0.3 * t_c, 0.8 * t_c):
            a = savkoor_briggs_radius(P, T, w, R, E, G, nu)
            p1 = 4 * E * a**3 / (3 * R)
            g_1 = (p1 - P) ** 2 / (8 * math.pi * E * a**3)
            h = 1e-6 * a
            energy = [T * T / 2 * (2 - nu) / (8 * G * r) for r in (a - h, a + h)]
            g_2 = (energy[0] - energy[1]) / (2 * h) / (2 * math.pi * a)
            assert g_1 + g_2 == pytest.approx(w, rel=1e-8), (P, T)
            # (at T = 0 the square root lifts round-off to about sqrt(1e-16) of T_c)
            assert savkoor_briggs_shear(a, P, w, R, E, G, nu) == pytest.approx(T, abs=1e-6 * t_c)
    t_c = savkoor_briggs_critical_shear(0.0, w, R, E, G)
    a0 = savkoor_briggs_radius(0.0, 0.0, w, R, E, G)
    assert savkoor_briggs_radius(0.0, t_c * (1 - 1e-12), w, R, E, G) == pytest.approx(a0 * 2 ** (-1 / 3), rel=1e-5)
    with pytest.raises(ValueError, match="critical"):
        savkoor_briggs_radius(0.0, 1.01 * t_c, w, R, E, G)
    assert math.isnan(savkoor_briggs_shear(1.01 * a0, 0.0, w, R, E, G))


def test_savkoor_briggs_with_a_mode_dependent_toughness():
    """w_II = w: the mixed-mode branch is Savkoor and Briggs's closed form (T_c, a_c = a0 /
    2^(1/3) at P = 0, a(T)) to 1e-9. w_II = 3 w, eta = 2: at the returned T the release rates
    G_I (JKR's) and G_II = c T^2 / (8 pi E* a^3) meet w + (w_II - w) (G_II / G)^eta to 1e-10,
    and the tougher mode II carries a larger T_c (here 1.84 T_c of the plain criterion), the
    contact shrinking less at a given T."""
    import math

    import pytest

    from ngrve.reference import (savkoor_briggs_critical_shear, savkoor_briggs_mixed_branch,
                                 savkoor_briggs_mixed_shear, savkoor_briggs_radius)

    w, R, E, G, nu = 1e-5, 5.0, 0.02, 0.005, 0.5
    for P in (0.0, 5e-4):
        t_c, a_c, radius = savkoor_briggs_mixed_branch(P, w, w, 2.0, R, E, G)
        assert t_c == pytest.approx(savkoor_briggs_critical_shear(P, w, R, E, G), rel=1e-9)
        for x in (0.0, 0.5, 0.9):
            assert radius(x * t_c) == pytest.approx(savkoor_briggs_radius(P, x * t_c, w, R, E, G), rel=1e-9)
    assert savkoor_briggs_mixed_branch(0.0, w, w, 2.0, R, E, G)[1] == pytest.approx(
        savkoor_briggs_radius(0.0, 0.0, w, R, E, G) * 2 ** (-1 / 3), rel=1e-6)
    c = E * (2 - nu) / (4 * G)
    for a in (0.45, 0.5, 0.55):
        T = savkoor_briggs_mixed_shear(a, 0.0, w, 3 * w, 2.0, R, E, G)
        g_1 = (4 * E * a**3 / (3 * R)) ** 2 / (8 * math.pi * E * a**3)
        g_2 = c * T * T / (8 * math.pi * E * a**3)
        assert g_1 + g_2 == pytest.approx(w + 2 * w * (g_2 / (g_1 + g_2)) ** 2, rel=1e-10)
    tough, _, tough_radius = savkoor_briggs_mixed_branch(0.0, w, 3 * w, 2.0, R, E, G)
    plain = savkoor_briggs_critical_shear(0.0, w, R, E, G)
    assert tough / plain == pytest.approx(1.84, abs=0.01)
    assert tough_radius(0.9 * plain) > savkoor_briggs_radius(0.0, 0.9 * plain, w, R, E, G)
    with pytest.raises(ValueError, match="work_shear"):
        savkoor_briggs_mixed_shear(0.5, 0.0, w, 0.5 * w, 2.0, R, E, G)
