"""Contact activation bonds a point where it touched (ngrve.physics.interface).

A rigid translation of the axisymmetric nominal cell towards the pillar lattice, from first
contact (the pillar tops, gap 0) by 0.08 mm: points of the substrate over the backing (gap
0.07 mm = the pillar height, a gap linear in the translation) close their gap during the
step, and are bonded at the height of the backing, z = -0.07 mm, where they touched, not at
z = -0.08 mm where the frictionless step left them. Points that were in contact at the start
keep the bond made there.
"""

from __future__ import annotations

import numpy as np
import pytest

from ngrve.config import load_config
from ngrve.meshing import build_mesh
from ngrve.physics.adhesion import AdhesionProblem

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
