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
