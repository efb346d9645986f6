"""The homogenised law of a pillared surface (ngrve.upscale) and the tabulated law it feeds.

- From a synthetic cell path of known law: the table passes through the path's points, its
  work is the path's work of separation from d = 0 (snap-back included), and its compression
  branch is the path's pressure.
- On a column pulled off a flat (the homogeneous problem of test_solve_arclength, shear-free
  interface): the compressive force follows the pressure table and the pull-off is the table's
  strength limit T_peak pi a^2, with all of the table's work dissipated.
"""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from ngrve.config import load_config
from ngrve.meshing import column_model
from ngrve.physics.adhesion import AdhesionProblem
from ngrve.runtime import task_manager
from ngrve.solve.protocol import run_protocol
from ngrve.upscale import MIN_DROP, homogenised_law

AREA = 0.1358  # mm^2, a cell area


def _synthetic_path():
    """Compress along p = 0.04 x (MPa, x mm) to x = 0.02, back, rise along T = 0.03 d - 0.2 d^2
    to d = 0.05, then fall while the grip moves back (a snap-back) and forth."""
    d_c = -np.linspace(0.001, 0.02, 20)
    F_c = -0.04 * (-d_c) * AREA
    d_r = np.r_[np.linspace(-0.019, -0.001, 10), np.linspace(0.0, 0.05, 26)]
    T_r = np.where(d_r < 0, -0.04 * np.maximum(-d_r, 0), 0.03 * d_r - 0.2 * d_r**2)
    d_s = np.array([0.0505, 0.049, 0.047, 0.0475, 0.046])
    T_s = np.array([9.0e-4, 7.0e-4, 4.0e-4, 2.0e-4, 0.0])
    d = np.r_[d_c, d_r, d_s]
    F = np.r_[F_c, T_r * AREA, T_s * AREA]
    phase = ["compress"] * len(d_c) + ["retract"] * (len(d_r) + len(d_s))
    return d, F, phase


def test_law_of_a_synthetic_path():
    d, F, phase = _synthetic_path()
    law = homogenised_law(d, F, phase, AREA)
    e, T = np.array(law.openings), np.array(law.tractions)
    assert e[0] == 0 and T[0] == 0 and T[-1] == 0 and np.all(np.diff(e) > 0)
    # the rising knots are points of the path (T = 0.03 d - 0.2 d^2), the peak is its largest force
    np.testing.assert_allclose(T[1:-1], 0.03 * e[1:-1] - 0.2 * e[1:-1] ** 2, rtol=1e-12)
    assert law.pull_off_force == pytest.approx(F.max()) and e[-2] == 0.05
    # work from d = 0: the rise plus the work past the peak (negative here: the grip moves back)
    rise = np.linspace(0.0, 0.05, 26)
    t_rise = 0.03 * rise - 0.2 * rise**2
    d_tail, t_tail = np.r_[0.05, d[-5:]], np.r_[F.max(), F[-5:]] / AREA
    w_post = np.sum(0.5 * (t_tail[1:] + t_tail[:-1]) * np.diff(d_tail))
    assert w_post < 0
    assert law.work == pytest.approx(np.sum(0.5 * (t_rise[1:] + t_rise[:-1]) * np.diff(rise)) + w_post,
                                     rel=1e-12)
    # a single-valued law cannot give back work: the steepest drop allowed, and more work
    assert e[-1] - e[-2] == pytest.approx(MIN_DROP * 0.05, rel=1e-12)
    assert law.law_work > law.work
    # compression: pressure 0.04 x at the knots, rising
    x, p = np.array(law.penetrations), np.array(law.pressures)
    np.testing.assert_allclose(p, 0.04 * x, rtol=1e-12)
    assert len(x) <= 8 and x[0] == pytest.approx(0.001) and x[-1] == pytest.approx(0.02)


def test_law_needs_a_tensile_retract_branch():
    d, F, phase = _synthetic_path()
    with pytest.raises(ValueError, match="no tensile force"):
        homogenised_law(d, np.minimum(F, 0.0), phase, AREA)


RADIUS, LENGTH, MU = 1.0, 2.0, 50.0  # a column 1e4 x stiffer than the substrate: its own stretch is negligible
TABLE = {"table_opening": [0.0, 0.002, 0.006, 0.008, 0.0085],
         "table_traction": [0.0, 4e-4, 9e-4, 1e-3, 0.0],
         "table_penetration": [0.002, 0.006], "table_pressure": [2e-4, 1e-3]}


def _stretch(P: float) -> float:
    """Homogeneous uniaxial stretch of the incompressible neo-Hookean column under the nominal
    stress P (MPa): mu (lam - lam^-2) = P."""
    return brentq(lambda x: MU * (x - x**-2) - P, 0.2, 10.0)


def _pressure(x: float) -> float:
    xs, ps = [0.0] + TABLE["table_penetration"], [0.0] + TABLE["table_pressure"]
    if x <= xs[-1]:
        return float(np.interp(x, xs, ps))
    return ps[-1] + (ps[-1] - ps[-2]) / (xs[-1] - xs[-2]) * (x - xs[-1])


def test_tabulated_law_on_a_column():
    """A stiff column (its stretch L (lam - 1), from the homogeneous solution, is under 1e-4 of
    the grip motion) on a shear-free interface: at every compress step the force is
    -p(x) pi a^2 at the penetration x = -(d - L (lam - 1)) (within 2% of the preload: the
    rounding of the table's kinks); the pull-off is
    T_peak pi a^2 (the strength limit, within 1%), and at separation the table's work times the
    area has been dissipated (within 1%)."""
    overrides = ["geometry.model=probe", f"material.shear_modulus={MU}", "cohesive.preset=none",
                 "cohesive.law=tabulated", "cohesive.shear_ratio=0", "loading.preload=0.002",
                 "loading.max_step=0.001"]
    overrides += [f"cohesive.{k}={v}" for k, v in TABLE.items()]
    config = load_config(None, overrides)
    area = math.pi * RADIUS**2
    with task_manager(1):
        problem = AdhesionProblem(config, column_model(RADIUS, LENGTH, h=0.25))
        result = run_protocol(problem)
    assert result.completed, result.reason
    for r in result.history:
        if r.phase == "compress":
            P = -r.force / area
            x = -(r.displacement - LENGTH * (_stretch(-P) - 1))
            assert P == pytest.approx(_pressure(x), abs=0.02 * 0.002 / area)
    assert result.pull_off_force == pytest.approx(1e-3 * area, rel=0.01)
    law_work = sum(0.5 * (a + b) * (y - x) for a, b, x, y in zip(
        TABLE["table_traction"], TABLE["table_traction"][1:], TABLE["table_opening"], TABLE["table_opening"][1:]))
    assert result.history[-1].dissipated_energy == pytest.approx(law_work * area, rel=0.01)


def test_law_needs_the_traced_path(tmp_path):
    """A cell run that jumped over its snap-back (solver.snap_back = "jump", the default) has
    no traced work of separation: law_of_run refuses it, naming the key to set."""
    from ngrve.simulate import simulate
    from ngrve.upscale import UpscaleError, law_of_run

    path = tmp_path / "cell.h5"
    config = load_config(None, ["geometry.cell=axisym", "mesh.elements_per_radius=5", "solver.threads=1",
                                "output.snapshot_every=0", f"output.file={path}"])
    sim = simulate(config)
    assert sim.result.completed and any(r.jump for r in sim.result.history)
    with pytest.raises(UpscaleError, match='solver.snap_back = "follow"'):
        law_of_run(path)
