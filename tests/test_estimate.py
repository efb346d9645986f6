"""Richardson extrapolation of ngrve.estimate against sampled power laws F = F_inf + C n^-p."""

import math

import pytest

from ngrve.estimate import richardson


@pytest.mark.parametrize("levels", ([5, 10, 20], [4, 5, 5 * 2**0.5, 10, 10 * 2**0.5], [1, 2, 4, 8]))
@pytest.mark.parametrize("p", (1.2, 2.5))
def test_recovers_the_limit_and_the_order(levels, p):
    """Three finest levels of one ratio (2 or sqrt 2) give F_inf to 1e-12 and p to 1e-9, with
    the last difference as the error bar, from below and from above."""
    for C in (0.03, -0.03):
        e = richardson([(n, 0.185 + C * n**-p) for n in levels])
        assert e.monotone and e.order == pytest.approx(p, rel=1e-9)
        assert e.estimate == pytest.approx(0.185, rel=1e-12) and e.reference == e.estimate
        assert e.error == pytest.approx(abs(C) * (levels[-2]**-p - levels[-1]**-p), rel=1e-9)
        assert [n for n, _ in e.levels] == levels[-3:]


def test_a_level_off_the_ratio_is_not_used():
    F = [(n, 0.185 + 0.03 * n**-1.5) for n in (5, 10, 20)]
    e = richardson(F + [(24, 0.3)])  # 24: 20 -> 24 is no refinement of ratio 2
    assert e.estimate == pytest.approx(0.185, rel=1e-12) and e.levels[-1][0] == 20


def test_no_estimate_below_the_order_or_without_monotone_convergence():
    """p = 0.6 is extrapolated at min_order 0.5, not at the default 1; alternating differences
    and growing ones give none; the finest level is then the reference."""
    F = [(n, 0.185 + 0.03 * n**-0.6) for n in (10, 20, 40)]
    assert math.isnan(richardson(F).estimate) and richardson(F).order == pytest.approx(0.6)
    assert richardson(F).reference == F[-1][1]
    assert richardson(F, min_order=0.5).estimate == pytest.approx(0.185, rel=1e-12)
    for forces in ((0.19, 0.18, 0.185), (0.19, 0.189, 0.185)):
        e = richardson(list(zip((1, 2, 4), forces)))
        assert e.monotone is False and math.isnan(e.order) and math.isnan(e.estimate)
        assert e.reference == forces[-1] and e.error == pytest.approx(abs(forces[-1] - forces[-2]))
        assert e.error_text() == ("not monotone" if forces[1] == 0.18 else "differences grow")


def test_fewer_than_three_levels_of_one_ratio():
    e = richardson([(1, 0.19), (2, 0.186)])
    assert e.monotone is None and e.reference == 0.186 and math.isnan(e.error)
    assert richardson([(1, 0.19), (2, 0.186), (3, 0.1855)]).monotone is None


def test_the_coarser_level_of_a_default_band_is_the_draft_mesh():
    """The default meshes' standard band (n = 2) halved would be coarser than r / 10 where its
    size is l / 2 (a sharp rim) or its core's rest is (a 3.5 um fillet): the coarser level is
    the band-free draft mesh; the axisymmetric cell's 7 um band halves to n = 1 as before; a
    user's own band of n = 1 is still refused (test_cli)."""
    from ngrve.config import load_config
    from ngrve.estimate import coarser

    for sets in (["geometry.cell=axisym", "geometry.rim_fillet=0"], ["geometry.rim_fillet=0.0035"]):
        coarse, key = coarser(load_config(None, sets))
        assert key == "mesh.rim_band_elements"
        assert (coarse.mesh.fidelity, coarse.mesh.rim_band_elements, coarse.mesh.rim_band_core) == ("custom", 0, 0)
    coarse, _ = coarser(load_config(None, ["geometry.cell=axisym"]))
    assert coarse.mesh.rim_band_elements == 1
