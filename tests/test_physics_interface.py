"""Contact activation bonds a point where it touched (ngrve.physics.interface).

A rigid translation of the axisymmetric nominal cell towards the pillar lattice, from first
contact (the pillar tops, gap 0) by 0.08 mm: points of the substrate over the backing (gap
0.07 mm = the pillar height, a gap linear in the translation) close their gap during the
step, and are bonded at the height of the backing, z = -0.07 mm, where they touched, not at
z = -0.08 mm where the frictionless step left them. Points that were in contact at the start
keep the bond made there.
"""

from __future__ import annotations

import logging

import numpy as np
import pytest

from ngrve.config import load_config
from ngrve.meshing import build_mesh
from ngrve.physics.adhesion import AdhesionProblem
from ngrve.physics.compiled import compiler

STEP = 0.08  # mm, rigid translation towards the surface


@pytest.fixture(scope="module")
def translated():
    config = load_config(None, ["geometry.cell=axisym", "mesh.elements_per_radius=4",
                                "solver.threads=1"])
    problem = AdhesionProblem(config, build_mesh(config))
    h = problem.interface.history
    before = {"gap": h.g_last.vec.FV().NumPy().copy(), "bonded": h.b.vec.FV().NumPy().copy(),
              "z": h.x_last[1].vec.FV().NumPy().copy(), "r": h.x_last[0].vec.FV().NumPy().copy(),
              "z_bond": h.x_bond[1].vec.FV().NumPy().copy()}
    problem.field.gfu.components[1].Set(-STEP)  # u_z, everywhere
    problem.commit()
    return config, problem, before


def test_points_over_the_backing_bond_where_they_touched(translated):
    config, problem, before = translated
    h = problem.interface.history
    height = config.geometry.pillar_height
    far = (before["bonded"] == 0) & (before["gap"] > height - 1e-9)  # gap = pillar height
    assert far.sum() >= 10
    assert np.all(h.b.vec.FV().NumPy()[far] == 1)
    z_bond = h.x_bond[1].vec.FV().NumPy()[far]
    assert np.max(np.abs(z_bond - (before["z"][far] - height))) < 1e-10
    r_bond = h.x_bond[0].vec.FV().NumPy()[far]
    assert np.max(np.abs(r_bond - before["r"][far])) < 1e-12
    normal = np.array([gf.vec.FV().NumPy()[far] for gf in h.n_bond])
    assert np.max(np.abs(normal - np.array([[0.0], [1.0]]))) < 1e-6  # the backing's normal


def test_points_bonded_before_keep_their_bond(translated):
    _, problem, before = translated
    h = problem.interface.history
    old = before["bonded"] == 1
    assert old.sum() >= 10  # the pillar tops, bonded at first contact
    assert np.array_equal(h.x_bond[1].vec.FV().NumPy()[old], before["z_bond"][old])


def test_the_state_is_kept_for_the_next_step(translated):
    _, problem, before = translated
    h = problem.interface.history
    assert np.max(np.abs(h.x_last[1].vec.FV().NumPy() - (before["z"] - STEP))) < 1e-12
    assert np.max(np.abs(h.g_last.vec.FV().NumPy() - problem.interface.gap_values())) == 0.0


def test_footprint_bonds_the_pillar_tops_only():
    """``cohesive.activation = "footprint"``: the points touching at first contact (the flat
    pillar top, r <= r_p - rim fillet, gap 0) bond then; the same 0.08 mm translation closes the
    gaps over the backing, and none of them bonds (contact activation bonds them, above)."""
    config = load_config(None, ["geometry.cell=axisym", "mesh.elements_per_radius=4",
                                "solver.threads=1", "cohesive.activation=footprint"])
    problem = AdhesionProblem(config, build_mesh(config))
    h = problem.interface.history
    r = h.x_last[0].vec.FV().NumPy().copy()
    gap = h.g_last.vec.FV().NumPy().copy()
    bonded = h.b.vec.FV().NumPy().copy()
    flat = config.geometry.pillar_radius - config.geometry.rim_fillet
    assert np.array_equal(bonded == 1, gap <= 1e-12)
    assert np.all(bonded[r < flat - 1e-9] == 1) and np.all(bonded[r > flat + 1e-9] == 0)
    problem.field.gfu.components[1].Set(-STEP)
    problem.commit()
    assert np.array_equal(h.b.vec.FV().NumPy(), bonded)
    assert np.all(problem.interface.gap_values()[r > config.geometry.pillar_radius] < 0)


@pytest.mark.skipif(not compiler(), reason="no ngscxx (C++ compilation) here")
@pytest.mark.parametrize("straight", [False, True], ids=["slipped", "pulled_straight_off"])
def test_compiled_interface_energy_matches_interpreted(caplog, straight):
    """solver.compile = "real" compiles the interface energy (cohesive potential with contact,
    and the drag term) to machine code with the bulk ("auto" does so for 3D problems of 2500
    DOFs or more): on a coarse wedge cell, in a state with penetration, cohesive opening,
    softening and separated points, partly bonded, with damage and slip since bonding (or
    ``straight``: every point moved along the bond normal only, where the squared slip cancels
    to round-off, which compiled code once made negative and the separation NaN), the
    problem's residual and tangent must equal the interpreted problem's to round-off (1e-11)."""
    import ngsolve as ng

    def problem(mode):
        config = load_config(None, ["geometry.cell=wedge", "mesh.elements_per_radius=4",
                                    "solver.threads=1", f"solver.compile={mode}"])
        p = AdhesionProblem(config, build_mesh(config))
        law, h, region = p.law, p.interface.history, p.interface.region
        ux, uy, uz = p.field.gfu.components[:3]
        top = 2.0 * law.separation_opening  # u_z from -top to +top: every branch of the law
        uz.Set(-top * ng.sin(40 * ng.x + 25 * ng.y + 0.3))
        if not straight:
            ux.Set(0.3 * top * ng.cos(30 * ng.y))
            uy.Set(0.2 * top * ng.sin(20 * ng.x))
        p.field.gfu.components[3].Set(1e-4 * ng.cos(10 * ng.x))
        h.b.Set(ng.IfPos(ng.sin(70 * ng.x * ng.y + 1.0), 1.0, 0.0), definedon=region)
        h.m.Set(law.separation_opening * (0.5 + 0.5 * ng.sin(55 * ng.x - 12 * ng.y)), definedon=region)
        for i, (xb, nb) in enumerate(zip(h.x_bond, h.n_bond)):
            xb.Set((ng.x, ng.y, ng.z)[i] + (0.0 if straight else 0.1 * top * ng.sin(9 * (i + 1) * ng.x)),
                   definedon=region)
            nb.Set(1.0 if i == 2 else 0.0, definedon=region)
        p.form.AssembleLinearization(p.field.gfu.vec)
        res = p.field.gfu.vec.CreateVector()
        p.form.Apply(p.field.gfu.vec, res)
        return p, p.form.mat.AsVector().FV().NumPy().copy(), res.FV().NumPy().copy()

    interpreted, K2, R2 = problem("none")
    with caplog.at_level(logging.INFO, logger="ngrve.physics.compiled"):
        compiled, K1, R1 = problem("real")
    assert "interface energy compiled to machine code" in caplog.text  # no fallback
    g = interpreted.interface.gap_values()
    law = interpreted.law
    assert (g < 0).any() and ((g > 0) & (g < law.peak_opening)).any()
    assert ((g > law.peak_opening) & (g < law.separation_opening)).any() and (g > law.separation_opening).any()
    assert np.max(np.abs(K1 - K2)) <= 1e-11 * np.max(np.abs(K2))
    assert np.max(np.abs(R1 - R2)) <= 1e-11 * np.max(np.abs(R2))


def test_points_pressed_through_the_top_keep_it_as_their_contact_face(translated):
    """The points over the pillar top, pressed 0.08 mm through it, measure their penetration
    to the top they came through (gap -0.08 mm), not to the side wall that is nearer for every
    one within 0.08 mm of it (all of them: r = 0.07 mm); the signed distance of
    AdhesionProblem.gap() still takes the nearer face (of the pillar, or of the backing plane
    z = -h), and can be evaluated anywhere."""
    config, problem, before = translated
    a, h = config.geometry.pillar_radius, config.geometry.pillar_height
    top = before["bonded"] == 1
    gap = problem.interface.gap_values()[top]
    np.testing.assert_allclose(gap, -STEP, rtol=0, atol=1e-10)
    assert np.all(problem.interface.history.side.vec.FV().NumPy()[top] == 0)
    u, _ = problem.field.fields()
    signed = problem.interface.history.values(problem.interface.signed_gap(u))[top]
    nearer = np.minimum(np.maximum(-STEP, before["r"][top] - a), h - STEP)
    np.testing.assert_allclose(signed, nearer, rtol=0, atol=1e-10)
    assert np.any(signed > -STEP + 1e-3)
    mesh = problem.field.mesh
    for r in (0.01, 0.065, 0.069):
        expect = min(max(-STEP, r - a), h - STEP)
        assert problem.gap()(mesh(r, 0.0)) == pytest.approx(expect, abs=1e-10)
