"""Pull-off physics against analytic limits, symmetry equivalence and cohesive-shape
independence (issue 3). Regimes are stated per test; the slow cases run with ``-m slow``.

Units: mm, N, MPa. E* = 4 mu (incompressible plane-strain modulus).
"""

import math

import h5py
import numpy as np
import pytest

from ngrve import reference
from ngrve.physics.adhesion import AdhesionProblem
from ngrve.solve.solver import Solver
from ngrve.config import load_config
from ngrve.meshing import build_mesh
from ngrve.runtime import task_manager
from ngrve.simulate import simulate

W = 3.0e-4  # N/mm, work of adhesion of every preset


def _run(*overrides):
    return simulate(load_config(None, list(overrides)), output="")


def _isolated_pillar(sigma, n, mu=0.005, extra=()):
    """One sharp-rimmed pillar (a = 0.07 mm) on an axisymmetric cell of radius 20 a and
    thickness 20 a, touching only with its top (preload 1e-4 of the pull-off scale);
    K = 10 sigma^2 / (2 w), so that delta0 = deltaf / 10."""
    return _run("geometry.cell=axisym", "geometry.spacing_is=pitch", "geometry.spacing=2.67",
                "geometry.rim_fillet=0",
                "geometry.substrate_thickness=1.4", f"material.shear_modulus={mu}",
                "cohesive.preset=none", f"cohesive.strength={sigma}",
                f"cohesive.stiffness={10 * sigma**2 / (2 * W)}", f"mesh.elements_per_radius={n}",
                f"loading.preload={1e-4 * sigma * math.pi * 0.07**2}", *extra)


def test_strength_limit_flat_punch():
    """Cohesive zone much longer than the pillar: E* w / sigma^2 = 6 mm = 86 a, so the whole
    top reaches sigma together and F -> sigma pi a^2 (within 3%)."""
    sim = _isolated_pillar(sigma=0.001, n=10, extra=("cohesive.stiffness=5",))
    strength = 0.001 * math.pi * 0.07**2
    assert sim.result.completed, sim.result.reason
    assert sim.result.pull_off_force == pytest.approx(strength, rel=0.03)


def test_kendall_approached_from_below():
    """Small strains (mu = 0.5 MPa, w / (E* a) = 2e-3): as the cohesive zone shortens from
    l = E* w / sigma^2 = 0.14 a to 0.0175 a (< a/50) the pull-off rises towards Kendall's
    sqrt(8 pi E* w a^3), from below, and ends within 10% of it."""
    kendall = math.sqrt(8 * math.pi * 2.0 * W * 0.07**3)
    forces = [_isolated_pillar(sigma, n=40, mu=0.5, extra=("loading.max_step=0.0002",))
              .result.pull_off_force for sigma in (0.25, 0.7)]
    assert forces[0] < forces[1]
    assert forces[0] < kendall
    assert forces[1] == pytest.approx(kendall, rel=0.10)


def test_hertz_frictionless_sphere():
    """No adhesion, sphere R = 20 mm (hemispherical cap), indentation up to 0.02 mm, so
    a = sqrt(R d) <= 0.63 mm = 0.032 R: F = 4/3 E* R^1/2 d^3/2 within 3% for d >= 0.004 mm."""
    sim = _run("geometry.model=probe", "geometry.probe_radius=20", "geometry.probe_height=20",
               "cohesive.activation=none", "loading.indentation=0.02", "loading.preload=0",
               "mesh.elements_per_radius=3", "loading.max_step=0.004")
    h = sim.result.history
    d = np.array([-r.displacement for r in h if r.phase == "compress"])
    F = np.array([-r.force for r in h if r.phase == "compress"])
    E_star = 4 * 0.005
    sel = d >= 0.004
    ratio = F[sel] / (4 / 3 * E_star * math.sqrt(20) * d[sel] ** 1.5)
    assert sel.sum() >= 4
    assert np.all(np.abs(ratio - 1) < 0.03), ratio
    # no adhesion, no tension beyond round-off
    assert sim.result.pull_off_force < 1e-6 * -sim.result.max_compression_force


def _hertz_ratios(*overrides):
    """F / F_Hertz at each compression step of the frictionless sphere above (R = 20 mm, 3 el/r,
    grip steps of 4 um to d = 0.02 mm)."""
    sim = _run("geometry.model=probe", "geometry.probe_radius=20", "geometry.probe_height=20",
               "cohesive.activation=none", "loading.indentation=0.02", "loading.preload=0",
               "mesh.elements_per_radius=3", "loading.max_step=0.004", *overrides)
    h = [r for r in sim.result.history if r.phase == "compress"]
    d = np.array([-r.displacement for r in h])
    return np.array([-r.force for r in h]) / (4 / 3 * 4 * 0.005 * math.sqrt(20) * d ** 1.5)


@pytest.mark.slow
def test_augmented_contact_removes_most_of_a_soft_penalty_s_penetration():
    """The sphere above on a contact 250 x softer than the automatic one (K_c = 0.2 N/mm^3: a
    penetration p / K_c of up to 7% of the indentation): the penalty's force falls 7.1% below the
    stiff contact's at d = 0.02 mm, the augmented contact's (its multiplier one step behind) 2.8%
    (measured 2026-12-24: 0.94899 and 0.99329 against 1.02115 of the Hertz force). Asserted: the
    augmented contact leaves at most half of the penalty's deficit at the last two steps, and
    equals the penalty at the automatic stiffness to 0.1%."""
    stiff, soft = _hertz_ratios(), _hertz_ratios("cohesive.contact_stiffness=0.2")
    augmented = _hertz_ratios("cohesive.contact_stiffness=0.2", "cohesive.contact=augmented")
    assert np.all(stiff[-2:] - soft[-2:] > 0.05), (stiff, soft)
    assert np.all(stiff[-2:] - augmented[-2:] < 0.5 * (stiff[-2:] - soft[-2:])), (stiff, augmented, soft)
    stiff_augmented = _hertz_ratios("cohesive.contact=augmented")
    np.testing.assert_allclose(stiff_augmented, stiff, rtol=1e-3)


def test_augmented_contact_gives_the_penalty_s_pull_off_where_the_penalty_is_stiff():
    """The nominal axisymmetric cell: the automatic contact stiffness leaves a penetration of
    about 0.1 um at the preload, so the augmented contact may move the pull-off by its effect on
    the preload's grip only (0.18608 against 0.18571 mN, +0.2%, measured 2026-12-24): within
    0.5%, and both separate. A stale multiplier acting beyond its range would bond the
    retracting substrate and move it far more."""
    penalty = _run("geometry.cell=axisym")
    augmented = _run("geometry.cell=axisym", "cohesive.contact=augmented")
    assert penalty.result.reason == augmented.result.reason == "separated"
    assert augmented.result.pull_off_force == pytest.approx(penalty.result.pull_off_force, rel=5e-3)
    assert augmented.result.max_compression_force == pytest.approx(penalty.result.max_compression_force, rel=0.02)


def _forces_of_cells(*overrides):
    """Force per pillar of the wedge, triangle and periodic cells after grip displacements
    -4, -8, -4 um (compression) and 4, 12 um (tension), reached in 1 um steps."""
    out = {}
    for cell in ("wedge", "triangle", "periodic"):
        cfg = load_config(None, [f"geometry.cell={cell}", *overrides])
        with task_manager(cfg.solver.threads):
            problem = AdhesionProblem(cfg, build_mesh(cfg))
            solver = Solver(problem)
            forces = []
            d = 0.0
            for target in (-0.004, -0.008, -0.004, 0.004, 0.012):
                for d in np.linspace(d, target, int(round(abs(target - d) / 0.001)) + 1)[1:]:
                    solver.set_grip(d)
                    result = solver.solve()
                    assert result.converged, (cell, d, result)
                    problem.commit()
                forces.append(problem.force_per_unit())
        out[cell] = np.array(forces)
    return out


@pytest.fixture(scope="module")
def cell_forces():
    """Each cell meshed by Netgen on its own, 5 elements along the radius."""
    return _forces_of_cells("mesh.elements_per_radius=5")


@pytest.mark.slow
@pytest.mark.xdist_group("cells")  # one worker computes the module fixture
@pytest.mark.parametrize("cell", ["triangle", "periodic"])
def test_symmetry_cells_agree(cell_forces, cell):
    """Wedge (1/12), triangle (1/2) and periodic (1) cells: same force per pillar within 1% in
    tension after a compression cycle (their meshes differ, so not to round-off). About 5 min
    on one core (the three runs of the fixture): slow; the cells' equivalence is the default
    suite's test_symmetry_cells_alike_agree, their pull-off test_symmetry_cells_pull_off. The
    compression states are not compared here: at 5 elements along the radius the contact on the
    rounded rim (fillet 7 um, half an element) is resolved differently by each mesh (periodic vs
    wedge: 1.3% at 4 um indentation); the pull-off comparison is the slow test below."""
    np.testing.assert_allclose(cell_forces[cell][3:], cell_forces["wedge"][3:], rtol=0.01)


@pytest.fixture(scope="module")
def image_cell_forces():
    """The cells built from wedge images, 4 elements along the radius."""
    return _forces_of_cells("mesh.elements_per_radius=4", "mesh.build=wedge_images")


def test_symmetry_cells_alike_agree(image_cell_forces):
    """Discretised alike (mirror images of one wedge mesh, 4 elements along the radius), the
    wedge (1/12, two axis-aligned mirrors and an inclined one held by a penalty), the triangle
    (1/2, inclined mirror sides) and the hexagonal periodic cell (periodic sides) are the same
    discrete problem for a mirror-symmetric solution: the same force per pillar in compression
    and tension to 1e-5 (measured 8e-7 triangle vs wedge, 1.2e-6 periodic vs triangle; what is
    left is the mirror penalty, MIRROR_PENALTY). This fails if the interface quadrature is not
    invariant under mirroring (NGSolve's collapsed degree-8 rule gave 0.14% in compression and
    0.8% in tension) or if a cell's mirror or periodic conditions are wrong."""
    f = image_cell_forces
    np.testing.assert_allclose(f["periodic"], f["triangle"], rtol=1e-5)
    np.testing.assert_allclose(f["triangle"], f["wedge"], rtol=1e-5)


def test_smoothing_does_not_move_pull_off():
    """Nominal configuration, axisymmetric cell at the standard preset (the rim band): rounding
    the kinks over 5% of delta0 (the default) against 1% moves the pull-off force by less than
    0.5% (measured 0.11%, one and two threads alike). Not the uniform 20 el/r mesh it was
    measured on before: there the 1% run has two detachment branches 0.5% apart (0.18687 and
    about 0.1878 mN) that round-off picks (thread count, compiled or interpreted energy)."""
    forces = [_run("geometry.cell=axisym", "mesh.fidelity=standard",
                   f"cohesive.smoothing={s}").result.pull_off_force for s in (0.05, 0.01)]
    assert forces[0] == pytest.approx(forces[1], rel=0.005)


def test_axisym_mesh_convergence():
    """Nominal configuration, axisymmetric cell, 10/20/40 elements along the radius: the
    pull-off falls as the contact edge is resolved and the finest two agree within 1%.
    Measured with the interface rule of order 16 (one run each, interpreted): 0.18843 /
    0.18780 / 0.18636 mN; the differences grow (-0.33%, -0.77%), so this family is not in
    its asymptotic range and no order is asserted (with the serrated rule of order 4 it was
    0.19029 / 0.18772 / 0.18589, differences shrinking, but those moved by up to 0.6% with
    the grip step)."""
    F = [_run("geometry.cell=axisym", f"mesh.elements_per_radius={n}").result.pull_off_force
         for n in (10, 20, 40)]
    assert F[0] > F[1] > F[2]  # convergence from above, as the contact edge is resolved
    assert F[2] == pytest.approx(F[1], rel=0.01)


def test_axisym_pull_off_does_not_depend_on_the_grip_step():
    """The interface quadrature resolves the detachment within each element (order 16 on 2D
    meshes): the nominal axisymmetric pull-off at 10 el/r with grip steps of at most 0.5 um
    is that of 2 um steps within 0.1% (measured +0.03%; with the rule of order 4 the
    detachment was serrated point by point and the finer steps gave +0.61%)."""
    coarse, fine = (_run("geometry.cell=axisym", "mesh.elements_per_radius=10", "solver.compile=none",
                         f"loading.max_step={h}")
                    .result for h in (0.002, 0.0005))
    assert coarse.completed and fine.completed
    assert fine.pull_off_force == pytest.approx(coarse.pull_off_force, rel=1e-3)


def test_nominal_axisym_counts():
    """Counts, not times (issues 17, 29), on one thread: the nominal axisymmetric cell at 10
    el/r takes at most 140 factorisations (the tangent predictors' included), 500 Newton
    iterations and 2 rejected steps (measured 127, 481 and 1 over 87 accepted steps, 133, 476
    and 1 before a kept tangent's failed full step was no longer damped; the
    factorisations counted 97 while the predictors' 36 went uncounted; before the arc-length
    secant predictor and the grip-step aim of path-following 623 iterations and 18 rejected
    steps), and jumping its
    snap-back (the default) costs at most 60% of the Newton iterations of tracing it to
    separation for the same pull-off, bitwise."""
    jumped, traced = (_run("geometry.cell=axisym", "solver.threads=1", f"solver.snap_back={mode}").result
                      for mode in ("jump", "follow"))
    assert jumped.completed and traced.completed
    assert jumped.factorizations <= 140
    assert jumped.newton_iterations <= 500 and jumped.rejected_steps <= 2
    assert jumped.newton_iterations <= 0.6 * traced.newton_iterations
    assert jumped.pull_off_force == traced.pull_off_force


def test_contact_compression_steps_grow():
    """Counts (issue 29): a smooth probe (R = 1 mm, czm1, 1 element in l, one thread) pressed
    0.2 mm with steps up to 0.01 mm. Every compression step moves the contact front and costs
    Newton iterations for its new active set whatever its size, so its steps grow on
    iterations <= protocol.CONTACT_ITERATIONS: from 0.0025 mm x 1.5 per step to 0.01 mm, the
    indentation takes at most 25 steps (4 to grow, 18 at the largest, and the last one cut to
    the indentation) and 15 Newton iterations per step (measured 22 steps, 267 iterations;
    before, under the counts of easy steps, 43 steps of at most 0.0084 mm, 474 iterations)."""
    from ngrve.solve.protocol import CONTACT_ITERATIONS

    records = []

    class Compressed(Exception):
        pass

    def stop_after_compression(rec):
        if rec.phase != "compress":
            raise Compressed
        records.append(rec)

    config = load_config(None, ["geometry.model=probe", "loading.preload=0", "geometry.probe_radius=1",
                                "geometry.probe_height=1", "loading.indentation=0.2",
                                "loading.max_step=0.01", "cohesive.preset=czm1",
                                "mesh.elements_in_cohesive_zone=1", "solver.threads=1"])
    with pytest.raises(Compressed):
        simulate(config, output="", callback=stop_after_compression)
    assert records[-1].displacement == pytest.approx(-0.2, abs=1e-12)
    assert len(records) <= 25
    assert max(abs(r.step_size) for r in records) == pytest.approx(0.01, rel=1e-9)
    assert sum(r.newton_iterations for r in records) <= CONTACT_ITERATIONS * len(records)


def test_krylov_solves_agree_with_direct_ones():
    """solver.linear = "krylov" (GMRES preconditioned with an earlier factorisation, issue 29)
    against "direct" on the nominal axisymmetric cell, one thread: the same pull-off within
    2e-3 (the two take different steps, and the path's step error is of that order: 1e-3 for a
    4x finer grip step in test_axisym_pull_off_does_not_depend_on_the_grip_step; measured
    0.11%), at most a fifth of the factorisations and 70% of the Newton iterations (measured 14
    against 133, 268 against 476), no more rejected steps."""
    direct, krylov = (_run("geometry.cell=axisym", "solver.threads=1", f"solver.linear={m}").result
                      for m in ("direct", "krylov"))
    assert direct.completed and krylov.completed, krylov.reason
    assert krylov.pull_off_force == pytest.approx(direct.pull_off_force, rel=2e-3)
    assert krylov.factorizations <= 0.2 * direct.factorizations
    assert krylov.newton_iterations <= 0.7 * direct.newton_iterations
    assert krylov.rejected_steps <= direct.rejected_steps


def test_run_writes_history(tmp_path):
    out = tmp_path / "run.h5"
    sim = simulate(load_config(None, ["geometry.cell=axisym", "mesh.elements_per_radius=8",
                                      f"output.file={out}"]))
    with h5py.File(out, "r") as f:
        assert f.attrs["complete"] == 1
        assert f["summary/pull_off_force"][()] == pytest.approx(sim.result.pull_off_force)
        d, F = f["history/displacement"][()], f["history/force"][()]
        assert len(d) == sim.result.steps and F.max() == pytest.approx(sim.result.pull_off_force)
        assert f["history/force"].attrs["units"] == "N"
        assert "[geometry]" in f.attrs["config_toml"]


def test_default_nominal_run_separates():
    """``ngrve run`` without a config (wedge cell, czm3, 10 el/r; about 40 s): traced to full
    separation, with no inverted element in any recorded state (relaxation jumps that land on
    one are refused; the final ligament's jump then lands on the stress-free substrate). The pull-off lies between the limits of SPEC: below Kendall's
    sqrt(8 pi E* w a^3) = 0.227 mN (the cohesive zone, l = 0.13 a, is not short) and below the
    strength limit sigma pi a^2 = 0.40 mN, above 70% of Kendall (the flat punch of
    test_kendall_approached_from_below gives 87% at l = 0.14 a; measured here 80%)."""
    sim = _run()
    assert sim.config.mesh.elements_per_radius == 10 and sim.config.geometry.cell == "wedge"
    assert sim.result.completed, sim.result.reason
    # no state of the history has an inverted element (its ln J energy would not be finite),
    # the jumps over the final ligament included
    assert all(math.isfinite(r.elastic_energy) for r in sim.result.history)
    kendall = reference.kendall_pull_off(0.02, W, 0.07)
    assert 0.7 * kendall < sim.result.pull_off_force < kendall < reference.strength_limit(0.026, 0.07)


@pytest.mark.slow
def test_czm3_czm4_agree_nominal():
    """The paper's criterion: czm3 and czm4 (cohesive zones 0.0089 and 0.015 mm, both below the
    pillar radius) give pull-off forces per pillar within 10% on the nominal wedge cell, at 10
    elements along the radius (the paper compared at its finest mesh, 20 el/r: 7.6%).
    Measured: 0.18132 vs 0.16621 mN, 8.3%; at 6 el/r, where czm3's zone is shorter than one
    element (h = 0.0117 mm), 0.18497 vs 0.16521 mN, 10.7%."""
    F3, F4 = (_run(f"cohesive.preset={p}", "mesh.elements_per_radius=10").result.pull_off_force
              for p in ("czm3", "czm4"))
    assert abs(F3 - F4) / max(F3, F4) < 0.10


@pytest.mark.slow
def test_symmetry_cells_pull_off():
    """Wedge, triangle and periodic cells discretised alike (mesh.build = wedge_images, 5
    elements along the radius): the same pull-off per pillar within 1% (the issue's bound;
    the cells are the same discrete problem to 1e-6 before damage, see
    test_symmetry_cells_alike_agree, and the serrated detachment's branch noise is ~0.2%).
    About 9 minutes. (Each cell meshed by Netgen on its own differs by up to 6% at this mesh:
    the pull-off at 5 elements along the radius carries that much discretisation error.)"""
    F = [_run(f"geometry.cell={c}", "mesh.elements_per_radius=5", "mesh.build=wedge_images")
         .result.pull_off_force for c in ("wedge", "triangle", "periodic")]
    assert F[1] == pytest.approx(F[0], rel=0.01) and F[2] == pytest.approx(F[0], rel=0.01)


@pytest.mark.slow
def test_jkr_sphere_peak_tension():
    """JKR regime: sphere R = 30 mm, sigma = 0.0085 MPa, K = 1.2 N/mm^3 (delta0 = deltaf / 10):
    Maugis lambda = 2 sigma (R / (pi w K_JKR^2))^(1/3) = 6.0 > 5 with K_JKR = 4 E* / 3, and
    a0 = (9 pi w R^2 / (2 E*))^(1/3) = 5.76 mm = 0.19 R. Pressed to 1.1 mm (Hertz radius ~ a0),
    then pulled: the peak tensile force is (3/2) pi w R within 5%. About 15 minutes."""
    sim = _run("geometry.model=probe", "geometry.probe_radius=30", "geometry.probe_height=30",
               "cohesive.preset=none", "cohesive.strength=0.0085", "cohesive.stiffness=1.204",
               "loading.indentation=1.1", "loading.preload=0", "loading.max_step=0.02",
               "mesh.elements_per_radius=2.5")
    assert sim.result.pull_off_force == pytest.approx(1.5 * math.pi * W * 30, rel=0.05)


@pytest.mark.slow
def test_steps_collapsing_before_the_peak_do_not_cut_the_rise():
    """Nominal axisymmetric cell, 2 um fillet, rim band n = 16 with a core (0.125 um at the
    rim, 7837 DOFs, about 140 s): path-following collapses at d = 0.04555 mm while the force is
    still rising (0.19702 mN). A jump straight to the stress-free substrate recorded that as
    the pull-off, 0.58% below the n = 8 run (0.19816 mN, whose peak is at d = 0.0462). The jump
    now relaxes to the nearest equilibrium first, lands on the rising path (0.19784 mN at d =
    0.04605) and goes on: the pull-off is within 0.25% of the n = 8 run (measured -0.16%)."""
    sim = _run("geometry.cell=axisym", "geometry.rim_fillet=0.002", "mesh.rim_band_elements=16",
               "mesh.rim_band_core=3", "solver.threads=1")
    assert sim.result.completed
    assert sim.result.pull_off_force == pytest.approx(0.19816e-3, rel=0.0025)
    forces = [r.force for r in sim.result.history]
    k = int(np.argmax(forces))
    assert forces[k + 1] < forces[k]  # the recorded peak is followed by a falling force


def test_sharp_rim_separates_at_three_band_levels():
    """The paper's sharp rim, nominal axisymmetric cell (czm3), rim band l / 2, l / 4, l / 8
    (1002 / 1624 / 2944 DOFs, about 25 s in all): every run goes through the preload and
    separates. With the nearest face as the contact face inside the pillar, points pressed
    through the top beside the edge were pushed out round it and band l / 8 stopped in
    compression (d = -0.0185 mm); the entry face (ngrve.physics.surfaces) carries it through.
    Each pull-off is within 5% of the small-strain bilinear flat punch of SPEC at a / l = 7.9,
    0.878 F_Kendall = 0.200 mN (measured -3.0%, -2.3%, -0.9%: the sharp rim is not converged,
    see studies/REPORT.md)."""
    a, w, e_star = 0.07, 3.0e-4, 0.02
    length = e_star * w / 0.026**2
    table = reference.BILINEAR_FLAT_PUNCH
    ratio = float(np.interp(a / length, list(table), list(table.values())))
    anchor = ratio * reference.kendall_pull_off(e_star, w, a)
    assert anchor == pytest.approx(0.200e-3, rel=0.003)  # SPEC's figure
    for n in (2, 4, 8):
        sim = _run("geometry.cell=axisym", "geometry.rim_fillet=0", f"mesh.rim_band_elements={n}",
                   "solver.threads=1")
        assert sim.result.completed, (n, sim.result.reason)
        assert sim.result.pull_off_force == pytest.approx(anchor, rel=0.05), n


def test_strong_punch_stops_on_the_rim_element_with_its_stretch(caplog):
    """Issue 29's strong punch (axisymmetric, a = 0.05 mm, sharp rim, sigma = 0.08 MPa = 4 E*,
    w = 3e-4 N/mm, a / l = 53, one element in l): the cohesive traction (16 mu) stretches the
    substrate at the rim corner past what its elements follow, and the run stops on an inverted
    element with the force still rising (measured 0.68 of Kendall's force at n = 1, 0.38 at 3,
    0.26 at 6: a failure load falling like h^0.5 with the rim element h, as the corner's strain
    ~ F h^-1/2 of a bonded incompressible punch; stretch 7.7-8.0 at the corner at each level).
    The stop says so: the last state's peak stretch (> 5) lies at the rim corner (within 2 um),
    its least J < 0.5, and the warning names the rising force."""
    caplog.set_level("WARNING", logger="ngrve.simulate")
    sim = _run("geometry.cell=axisym", "geometry.spacing_is=pitch", "geometry.spacing=2.67",
               "geometry.pillar_radius=0.05", "geometry.rim_fillet=0", "geometry.substrate_thickness=1.0",
               "cohesive.preset=none", "cohesive.work=3e-4", "cohesive.strength=0.08",
               "cohesive.stiffness=1066.67", "loading.preload=6.3e-8", "mesh.rim_band_elements=1",
               "solver.threads=1")
    assert not sim.result.completed and "inverted_element" in sim.result.reason
    f = sim.figures
    assert f["tissue_stretch_last"] > 5
    assert f["tissue_J_last"] < 0.5
    assert abs(f["tissue_stretch_last_x"] - 0.05) < 2e-3 and abs(f["tissue_stretch_last_y"]) < 2e-3
    assert any("with the force still rising" in r.getMessage() for r in caplog.records)
    assert sim.result.history[-1].force >= 0.99 * sim.result.pull_off_force


def test_unloading_steps_grow_with_krylov_solves():
    """Counts (issue 29): Table 2 configuration 7 (s = 0.512, h = 0.035 mm) on the wedge, draft
    mesh, Krylov solves (solver.linear = "krylov", counted in Newton iterations), one thread.
    The substrate presses on the backing layer at the preload; unloading it costs 5-9 Newton
    iterations a step whatever the step (the contact set's count), so that, easy only at <= 4,
    the retraction kept the preload's last step (8.7e-5 mm here; 3e-6 mm, secant-cut, with a
    0.1% preload tolerance). Easy up to CONTACT_ITERATIONS while the force is compressive, the
    steps grow by more than 4x: measured 8 retract steps under compression (22 before, none
    grown), the whole run 120 steps and 699 Newton iterations (130 and 757), the pull-off
    1.08831 mN (1.08878: -0.04%)."""
    records = []

    class Unloaded(Exception):
        pass

    def stop_once_tensile(rec):
        if rec.phase != "compress" and rec.force >= 0:
            raise Unloaded
        records.append(rec)

    config = load_config(None, ["geometry.spacing=0.512", "geometry.pillar_height=0.035",
                                "mesh.fidelity=draft", "solver.linear=krylov", "solver.threads=1"])
    with pytest.raises(Unloaded):
        simulate(config, output="", callback=stop_once_tensile)
    unloading = [r for r in records if r.phase == "retract"]
    assert 0 < len(unloading) <= 12
    assert max(r.step_size for r in unloading) > 4 * unloading[0].step_size
