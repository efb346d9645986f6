"""The mixed-mode cohesive law (``cohesive.mixed_mode = "bk"``, :mod:`ngrve.physics.cohesive`):
the Benzeggagh-Kenane fracture energy w_c(B) = w + (w_II - w) B^eta along paths of fixed mode
share, the damage carried between modes, and a bonded flat block sheared off in pure mode II,
where the law's own curve is the exact answer. Units: mm, N, MPa.
"""

import math

import numpy as np
import pytest

from ngrve.config import load_config
from ngrve.errors import ConfigError
from ngrve.physics.cohesive import (BilinearLaw, ExponentialLaw, ModeMixity, cohesive_potential,
                                    damage_potential, effective_separation, mode_scale2)
from ngrve.simulate import simulate

CZM3 = BilinearLaw(3.0e-4, 2.6e-2, 5.0)
# the kink rounding takes K eps^2 / 6 (about 1.9e-4 w) from the work; the path's quadrature 1e-6
WORK_TOL = 5e-4


def path_work(law, mixity, angle: float, end: float, n: int = 200_001) -> float:
    """Work of the interface along opening delta = angle x s with the slip s from 0 to ``end``,
    the history m lagging one point (each increment is an incremental potential's step)."""
    s = np.linspace(0.0, end, n)
    d = angle * s
    e = effective_separation(d, s * s, mixity, law)
    m = np.concatenate([[0.0], np.maximum.accumulate(e)[:-1]])
    return float(np.sum(cohesive_potential(law, d[1:], s[1:] ** 2, m[1:], mixity)
                        - cohesive_potential(law, d[:-1], s[:-1] ** 2, m[1:], mixity)))


@pytest.mark.parametrize("law", [CZM3, ExponentialLaw(3.0e-4, 2.6e-2)], ids=["bilinear", "exponential"])
@pytest.mark.parametrize("beta, ratio, eta", [(1.0, 3.0, 2.0), (0.5, 0.4, 1.45), (2.0, 5.0, 1.0)])
@pytest.mark.parametrize("angle", [0.0, 0.6, 1.0, 3.0])
def test_work_to_separation_is_the_bk_energy(law, beta, ratio, eta, angle):
    """Separated along a path of fixed mode share B = beta s^2 / (delta^2 + beta s^2), the work
    done is w + (w_II - w) B^eta."""
    mixity = ModeMixity(beta, ratio, eta)
    B = beta / (angle**2 + beta)
    expected = law.work * (1 + (ratio - 1) * B**eta)
    end = 1.2 * 20 * law.separation_opening * math.sqrt(max(ratio, 1.0)) / math.sqrt(angle**2 + beta)
    assert path_work(law, mixity, angle, end) == pytest.approx(expected, rel=WORK_TOL)


def test_equal_energies_are_the_effective_law():
    """w_II = w: no scaling, the default law's expressions exactly."""
    s = np.linspace(0, 0.03, 301)
    d = np.linspace(-0.01, 0.02, 301)
    m = np.full_like(s, 0.008)
    e = effective_separation(d, s * s, 1.0, CZM3)
    assert np.array_equal(effective_separation(d, s * s, ModeMixity(1.0, 1.0, 3.0), CZM3), e)
    assert np.array_equal(cohesive_potential(CZM3, d, s * s, m, ModeMixity(1.0)),
                          damage_potential(CZM3, e, m))


def test_damage_is_carried_between_modes():
    """A point opened past the peak in pure mode I and unloaded is as weak in shear: its secant
    stiffness k_s(m) is the same in every mode (the elastic part does not see the mode)."""
    mixity = ModeMixity(1.0, 4.0, 2.0)
    m = 2.5 * CZM3.delta0
    k_s = float(CZM3.traction(m) / m)
    small = 0.2 * CZM3.delta0
    opening = cohesive_potential(CZM3, np.array([small]), np.array([0.0]), np.array([m]), mixity)
    shear = cohesive_potential(CZM3, np.array([0.0]), np.array([small**2]), np.array([m]), mixity)
    assert opening[0] == pytest.approx(0.5 * k_s * small**2, rel=1e-8)
    assert shear[0] == pytest.approx(0.5 * k_s * small**2, rel=1e-8)
    # and the shear onset is sqrt(w_II / w) later: the normalised separation is e / l
    assert float(mode_scale2(np.array([0.0]), np.array([small**2]), mixity, CZM3)[0]) == pytest.approx(4.0, rel=1e-8)


@pytest.mark.parametrize("overrides, key", [
    (["cohesive.mixed_mode=bk"], "cohesive.work_shear"),                       # no mode-II energy
    (["cohesive.work_shear=6e-4"], "cohesive.work_shear"),                     # without bk
    (["cohesive.mixed_mode=bk", "cohesive.work_shear=6e-4", "cohesive.bk_exponent=0.5"],
     "cohesive.bk_exponent"),
    (["cohesive.mixed_mode=bk", "cohesive.work_shear=6e-4", "cohesive.bk_exponent=12"],
     "cohesive.bk_exponent"),
    (["cohesive.mixed_mode=bk", "cohesive.work_shear=-1e-4"], "cohesive.work_shear"),
    (["cohesive.mixed_mode=mixed"], "cohesive.mixed_mode"),
])
def test_bad_mixed_mode_input_names_the_key(overrides, key):
    with pytest.raises(ConfigError) as err:
        load_config(None, overrides)
    assert err.value.key == key, str(err.value)


@pytest.mark.xdist_group("friction")
def test_bonded_block_shears_off_along_the_mode_two_law():
    """A flat rigid surface bonded to the whole periodic layer (``activation = "always"``, no
    friction) and moved sideways: the interface is in pure mode II (the contact keeps the normal
    opening at or below 0) and uniform, the layer in simple shear (tau = mu_s gamma, exact for
    neo-Hookean), so each step's F_t / A is the law's shear traction l T(s / l) at the slip
    s = t - F_t H / (A mu_s), through the onset, the peak and the softening (the layer,
    mu_s / H = 3.3 N/mm^3, is stiffer than the softening, 1.45 N/mm^3: the path is stable), and
    the energy dissipated per area is w_II."""
    ratio = 3.0
    config = load_config(None, [
        "geometry.cell=periodic", "geometry.pillar_height=0", "cohesive.activation=always",
        "material.shear_modulus=2.0", "loading.shear_travel=0.045", "mesh.fidelity=custom",
        "mesh.elements_per_radius=2", "solver.method=displacement", "solver.threads=1",
        "output.snapshot_every=0", "cohesive.mixed_mode=bk",
        f"cohesive.work_shear={ratio * CZM3.work!r}"])
    sim = simulate(config, "")
    c = config
    A, G, H = c.geometry.cell_area, c.material.shear_modulus, c.geometry.substrate_thickness
    shear = [r for r in sim.result.history if r.phase == "shear"]
    assert sim.result.reason == "sheared"
    t = np.array([r.travel for r in shear])
    F = np.array([r.tangential_force for r in shear])
    s = t - F * H / (A * G)
    expected = math.sqrt(ratio) * CZM3.traction(s / math.sqrt(ratio))
    assert F.max() / A > 0.9 * math.sqrt(ratio) * CZM3.strength     # it went over the peak ...
    assert F[-1] == pytest.approx(0.0, abs=1e-9)                     # ... and came off
    # Newton's tolerance (1e-8 of the force scale) x 10, relative to sigma
    np.testing.assert_allclose(F / A, expected, rtol=0, atol=1e-6 * CZM3.strength)
    assert shear[-1].dissipated_energy / A == pytest.approx(ratio * CZM3.work, rel=WORK_TOL)
