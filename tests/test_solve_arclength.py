"""Path-following through a snap-back (issue 5): a long compliant column pulled off a flat.

The column (radius a = 1 mm, length L = 10 mm, axisymmetric, mu = 0.005 MPa) rests on a rigid
flat with a frictionless cohesive interface (shear_ratio = 0; sigma = 1e-3 MPa, K = 1 N/mm^3,
w = 1e-4 N/mm: delta0 = 1e-3 mm, deltaf = 0.2 mm). Its grip end is held. Under uniform
traction P (nominal) the column stretches homogeneously, P = mu (lambda - lambda^-2), and on
the softening branch delta = deltaf - (deltaf - delta0) P / sigma (bilinear), so the grip moves by

    d(P) = delta(P) + L (lambda(P) - 1),

which turns back after the peak (dd/dP > 0 on the softening branch) because
L > 3 mu (deltaf - delta0) / sigma = 3 mm: a snap-back that displacement control jumps over.
The held grip end (u_r = 0) disturbs the homogeneous state within about a of it, hence the
tolerances below.
"""

import math

import pytest
from scipy.optimize import brentq

from ngrve.physics.adhesion import AdhesionProblem
from ngrve.config import load_config
from ngrve.meshing import column_model
from ngrve.solve.protocol import PAST_PEAK, run_protocol
from ngrve.runtime import task_manager

# on one test worker, in file order: its tests share the path-following runs, a module fixture (tests/conftest.py)
pytestmark = pytest.mark.xdist_group("solve_arclength")

A, L, MU = 1.0, 10.0, 0.005
SIGMA, K, W = 1e-3, 1.0, 1e-4
DELTA0, DELTAF = SIGMA / K, 2 * W / SIGMA


def _pull(method: str, constraint: str = "opening", law: str = "bilinear", snap_back: str = "follow"):
    config = load_config(None, [f"solver.arc_constraint={constraint}", f"cohesive.law={law}",
        f"solver.snap_back={snap_back}", "solver.threads=1",
        "geometry.model=probe", f"material.shear_modulus={MU}", "cohesive.preset=none",
        f"cohesive.work={W}", f"cohesive.strength={SIGMA}", f"cohesive.stiffness={K}",
        "cohesive.shear_ratio=0", "loading.preload=1e-5", "loading.max_step=0.02",
        f"solver.method={method}"])
    with task_manager(config.solver.threads):
        problem = AdhesionProblem(config, column_model(A, L, h=0.125))
        return run_protocol(problem)


@pytest.fixture(scope="module", params=[("opening", "bilinear"), ("riks", "exponential")],
                ids=["opening-bilinear", "riks-exponential"])
def arc(request):
    """Both path constraints: the opening integral, and Riks's normal plane with the smooth
    exponential law (same w and sigma, so the same pull-off sigma pi a^2 and w pi a^2
    dissipated; its softening branch also turns back: the steepest slope sigma / (e delta_c)
    = 0.010 MPa/mm exceeds the column's 3 mu / L = 0.0015). Riks with the bilinear law stalls
    at the peak, where the path in DOF space turns by more than 90 degrees at the rounded
    kink, and falls back to a flagged jump (studies/benchmarks/stability.py)."""
    return _pull("arclength", *request.param), request.param[1]


def _softening_opening(P: float, law: str) -> float:
    """Opening on the softening branch where the traction is P (MPa)."""
    if law == "bilinear":
        return DELTAF - (DELTAF - DELTA0) * P / SIGMA
    delta_c = W / (math.e * SIGMA)  # Xu-Needleman: T = e sigma (delta / delta_c) exp(-delta / delta_c)
    return brentq(lambda x: math.e * SIGMA * x / delta_c * math.exp(-x / delta_c) - P,
                  delta_c, 50 * delta_c)


def _homogeneous_d(P: float, law: str = "bilinear") -> float:
    lam = brentq(lambda x: MU * (x - x**-2) - P, 1.0, 10.0)
    return _softening_opening(P, law) + L * (lam - 1)


def test_arclength_follows_snap_back(arc):
    arc, law = arc
    h = arc.history
    assert arc.completed, arc.reason
    assert not any(r.jump for r in h)
    area = math.pi * A**2
    # uniform traction: the strength limit
    assert arc.pull_off_force == pytest.approx(SIGMA * area, rel=0.02)
    k_peak = max(range(len(h)), key=lambda k: h[k].force)
    after = [r for r in h[k_peak:] if r.force > 0.05 * arc.pull_off_force]
    d_min = min(r.displacement for r in after)
    # the grip moved back by more than half its peak displacement while the force fell
    assert d_min < 0.5 * h[k_peak].displacement
    # and along the homogeneous solution (within 5% of the peak displacement)
    for r in after[1:]:
        P = r.force / area
        if 0.2 < P / SIGMA < 0.9:
            assert r.displacement == pytest.approx(_homogeneous_d(P, law), abs=0.05 * h[k_peak].displacement)


def test_energy_balance_through_snap_back(arc):
    """W_ext = elastic + interface + dissipated along the traced path, to 1% of the total
    work; at separation all of it has been dissipated, w pi a^2."""
    h = arc[0].history
    total = max(r.external_work for r in h)
    for r in h:
        stored = r.elastic_energy + r.interface_energy + r.dissipated_energy
        assert abs(r.external_work - stored) < 0.01 * total, r
    assert h[-1].dissipated_energy == pytest.approx(W * math.pi * A**2, rel=0.01)


def test_jump_at_the_snap_back_keeps_the_pull_off(arc):
    """With solver.snap_back = "jump" the path is the followed one up to the snap-back (the
    same pull-off: one thread, so the same steps), then jumps once the force is below PAST_PEAK of the peak:
    fewer steps, and at separation every bond is broken all the same (w pi a^2 dissipated)."""
    follow, law = arc
    if law != "bilinear":
        pytest.skip("one law suffices: the jump does not depend on it")
    jumped = _pull("arclength", snap_back="jump")
    assert jumped.completed, jumped.reason
    assert jumped.pull_off_force == pytest.approx(follow.pull_off_force, rel=1e-12)
    h = jumped.history
    k = next(i for i, r in enumerate(h) if r.jump)
    assert h[k - 1].force < PAST_PEAK * jumped.pull_off_force
    assert h[k - 1].displacement < h[k - 2].displacement  # it jumped where the path turned back
    assert h[-1].dissipated_energy == pytest.approx(W * math.pi * A**2, rel=0.01)
    assert jumped.newton_iterations < follow.newton_iterations


def test_displacement_control_jumps_over_it():
    """The same pull under displacement control cannot follow the snap-back: it jumps (flagged)
    and its energy balance misses the elastic energy released in the jump."""
    disp = _pull("displacement")
    assert any(r.jump for r in disp.history)
    last = disp.history[-1]
    assert last.external_work > 1.2 * (last.elastic_energy + last.interface_energy + last.dissipated_energy)
    # the column stores far more elastic energy at the peak than the w pi a^2 its bonds need:
    # the jump lands on the stress-free column, exactly (no elastic energy, no force), with
    # every bond broken
    first = next(r for r in disp.history if r.jump)
    peak = max(r.elastic_energy for r in disp.history)
    assert peak > 2 * W * math.pi * A**2
    assert first.elastic_energy <= 1e-12 * peak and abs(first.force) <= 1e-12 * SIGMA * math.pi * A**2
    assert first.dissipated_energy == pytest.approx(W * math.pi * A**2, rel=0.01)
