"""Coulomb friction and the shear phase (issue 30) against the sliding block's exact solution.

The sliding block: the periodic one-pillar cell with pillar_height = 0 (the rigid surface is the
flat plane z = 0), no adhesion, friction mu. Pressed by the preload, the incompressible layer
cannot thin (its sides are periodic): the contact pressure is uniform, p = F_n / A. Moved
sideways by t with the normal grip held, it sticks while the tangential force
    F_t = A t / (H / mu_s + 1 / eps_t)
(the layer in simple shear, exact for neo-Hookean, in series with the stick stiffness eps_t)
is below mu F_n, and then slides at F_t = mu F_n. Units: mm, N, MPa.
"""

import dataclasses
import math

import numpy as np
import pytest

from ngrve.config import load_config
from ngrve.errors import ConfigError
from ngrve.io.results import open_history
from ngrve.physics.friction import friction_potential
from ngrve.reference import sliding_block_stiffness
from ngrve.simulate import resume, simulate
from ngrve.solve.shear import traction_summary

pytestmark = pytest.mark.xdist_group("friction")

MU = 0.5
BLOCK = ["geometry.cell=periodic", "geometry.pillar_height=0", "cohesive.activation=none",
         f"cohesive.friction={MU}", "loading.shear_travel=0.07", "mesh.fidelity=custom",
         "mesh.elements_per_radius=2", "solver.method=displacement", "solver.threads=1",
         "output.snapshot_every=5"]
# F_t = mu F_n holds to the equilibrium's accuracy: Newton's tolerance (1e-8) on the force scale
# (the preload), x 10, relative to mu F_n
SLIDE_TOL = 10 * 1e-8 / MU


@pytest.fixture(scope="module")
def block(tmp_path_factory):
    path = tmp_path_factory.mktemp("block") / "block.h5"
    sim = simulate(load_config(None, BLOCK), str(path))
    assert sim.result.completed and sim.result.reason == "sheared", sim.result.reason
    return path, sim


def _stiffness(sim) -> float:
    """The sliding block's stick stiffness k (N/mm) of a run (ngrve.reference)."""
    c = sim.config
    return sliding_block_stiffness(c.geometry.cell_area, c.geometry.substrate_thickness,
                                   c.material.shear_modulus, sim.problem.friction.stiffness)


def test_potential_is_the_return_map():
    """phi_f: eps r^2 / 2 up to c1 = (1 - beta) tau / eps (exact stick), slope (the traction)
    tau beyond c2 = (1 + beta) tau / eps (exact slip), and in between a traction that turns
    from eps r to tau with a continuous slope (phi_f C2: traction and its slope continuous at
    c1 and c2, to the difference step); zero bound gives no traction."""
    from ngrve.physics.friction import STICK_ROUNDING, slip_limit

    eps, tau, beta = 50.0, 4e-4, STICK_ROUNDING
    c = tau / eps
    c1, c2 = (1 - beta) * c, (1 + beta) * c
    assert slip_limit(tau, eps) == pytest.approx(c2, rel=1e-12)

    def phi(r):
        return float(friction_potential(np.array(r * r), tau, eps))

    h = 1e-5 * c

    def traction(r):
        return (phi(r + h) - phi(r - h)) / (2 * h)

    def slope(r):
        return (traction(r + h) - traction(r - h)) / (2 * h)

    assert phi(0.5 * c) == pytest.approx(0.5 * eps * (0.5 * c) ** 2, rel=1e-12)
    assert traction(0.5 * c1) == pytest.approx(eps * 0.5 * c1, rel=1e-6)
    assert traction(3 * c) == pytest.approx(tau, rel=1e-6)
    assert traction(c2 + 10 * h) == pytest.approx(tau, rel=1e-6)
    delta = 2 * h
    for knot in (c1, c2):  # the traction and its slope are continuous at the band's ends
        assert abs(traction(knot + delta) - traction(knot - delta)) <= 2 * delta * eps * 1.01
        assert slope(knot - delta) == pytest.approx(slope(knot + delta), abs=1e-3 * eps)
    rs = np.linspace(0.0, 3 * c, 301)[1:]
    ts = np.array([traction(r) for r in rs])
    # convex (the traction never falls, to the difference noise) and bounded by tau
    assert np.all(np.diff(ts) >= -1e-9 * tau) and ts.max() <= tau * (1 + 1e-9)
    assert float(friction_potential(np.array(1e-4), 0.0, eps)) == 0.0


def test_sliding_block_sticks_then_slides_at_mu_fn(block):
    """Stick: F_t linear in t with the series stiffness to 1e-3 (the layer's shear is exact; the
    stick spring is the contact stiffness); slide: F_t = mu F_n to SLIDE_TOL, the whole contact
    slipping; the onset at t* = mu F_n / k within one step."""
    _, sim = block
    r = sim.result
    config = sim.config
    area = config.geometry.cell_area
    k = _stiffness(sim)
    shear = [rec for rec in r.history if rec.phase == "shear"]
    f_n = -shear[0].force
    assert f_n == pytest.approx(config.loading.preload, rel=0.02)
    stick = [rec for rec in shear if rec.slip_area == 0]
    slide = [rec for rec in shear if rec.stick_area == 0 and rec.slip_area > 0]
    assert len(stick) >= 10 and len(slide) >= 5
    for rec in stick:
        assert rec.tangential_force == pytest.approx(k * rec.travel, rel=1e-3)
        assert rec.tangential_force < MU * f_n
        assert rec.stick_area == pytest.approx(area, rel=1e-9)
    for rec in slide:
        assert rec.tangential_force / -rec.force == pytest.approx(MU, rel=SLIDE_TOL)
        assert rec.slip_area == pytest.approx(area, rel=1e-9)
    onset = MU * f_n / k
    assert stick[-1].travel < onset <= slide[0].travel
    assert slide[0].travel - stick[-1].travel <= config.loading.max_step * (1 + 1e-9)
    t = r.traction
    assert t["sliding_friction_coefficient"] == pytest.approx(MU, rel=SLIDE_TOL)
    assert t["static_traction"] == pytest.approx(MU * f_n, rel=SLIDE_TOL)
    assert t["sliding_onset_travel"] == slide[0].travel


def test_sliding_block_energy_balance(block):
    """Step by step over the travel, the work of the grip = the change of stored elastic and
    interface energy + the frictional dissipation, to 1e-6 of the step's work, for every step
    that sticks or slides throughout (there the trapezoidal work is exact: F_t linear in t
    while sticking, constant while sliding; the one step of the onset is neither); the
    dissipation grows by mu F_n per unit slip of the sliding steps."""
    _, sim = block
    h = sim.result.history

    def stored(rec):
        return rec.elastic_energy + rec.interface_energy + rec.friction_dissipation

    def state(rec):
        return "slide" if rec.stick_area == 0 and rec.slip_area > 0 else "stick"

    checked = 0
    for a, b in zip(h, h[1:]):
        if b.phase != "shear" or state(a) != state(b):
            continue
        work = b.external_work - a.external_work
        assert stored(b) - stored(a) == pytest.approx(work, rel=1e-6)
        checked += 1
    assert checked >= 25
    slide = [rec for rec in h if rec.phase == "shear" and state(rec) == "slide"]
    a, b = slide[1], slide[-1]
    assert (b.friction_dissipation - a.friction_dissipation) == pytest.approx(
        MU * -a.force * (b.travel - a.travel), rel=1e-6)


def test_shear_direction_of_an_isotropic_flat(block):
    """The flat is isotropic: sliding at 90 degrees gives the same traction curve (to 1e-6 of
    mu F_n; the periodic cell's mesh is not symmetric under the rotation)."""
    _, sim = block
    turned = simulate(load_config(None, BLOCK + ["loading.shear_direction=90",
                                                  "loading.shear_travel=0.03"]), "").result
    scale = MU * -sim.result.history[-1].force
    ref = {round(rec.travel, 12): rec.tangential_force for rec in sim.result.history
           if rec.phase == "shear"}
    pairs = [(ref[round(rec.travel, 12)], rec.tangential_force) for rec in turned.history
             if rec.phase == "shear" and round(rec.travel, 12) in ref]
    assert len(pairs) >= 10
    for a, b in pairs:
        assert b == pytest.approx(a, abs=1e-6 * scale)


def test_history_and_summary_carry_the_traction(block):
    """The history columns (with units), the summary figures and ngrve info."""
    path, sim = block
    h = open_history(path)
    assert h.schema == "ngrve-history/0.3"
    for name, unit in (("travel", "mm"), ("tangential_force", "N"), ("stick_area", "mm^2"),
                       ("slip_area", "mm^2"), ("friction_dissipation", "N mm")):
        assert name in h.history
    np.testing.assert_array_equal(h.history["tangential_force"],
                                  [r.tangential_force for r in sim.result.history])
    assert h.summary["sliding_friction_coefficient"] == pytest.approx(MU, rel=SLIDE_TOL)
    assert traction_summary(sim.result.history) == sim.result.traction
    assert math.isnan(traction_summary([])["static_traction"])


def test_resume_mid_shear_is_bit_identical(block, tmp_path):
    """A run stopped in the shear phase (anchors, bounds and slip are checkpointed) and resumed
    from its last snapshot retraces the uninterrupted one to the last bit (one thread)."""
    _, sim = block
    whole = sim.result
    sliding = next(r.step for r in whole.history if r.slip_area > 0)

    class Stop(Exception):
        pass

    def stop(rec):
        if rec.step >= sliding + 3:
            raise Stop

    out = tmp_path / "cut.h5"
    with pytest.raises(Stop):
        simulate(load_config(None, BLOCK), str(out), callback=stop)
    again = resume(out).result
    for name in ("travel", "tangential_force", "force", "slip_area", "friction_dissipation",
                 "newton_iterations"):
        np.testing.assert_array_equal([getattr(r, name) for r in again.history],
                                      [getattr(r, name) for r in whole.history], err_msg=name)
    assert again.traction == whole.traction


def test_reverse_and_pull_after_shear(block):
    """Travel 0.06 mm there (sliding from 0.054) and back: the way back sticks throughout (its
    stick range is 2 mu F_n / k = 0.108 mm), so F_t falls with the stick stiffness k from mu F_n
    to mu F_n - k t_max at t = 0 (to 1e-3 of mu F_n), the residual tangential force of the
    hysteresis; the run then pulls off and separates."""
    _, whole = block
    sim = simulate(load_config(None, BLOCK + ["loading.shear_travel=0.06",
                                              "loading.after_shear=reverse_pull"]), "")
    r = sim.result
    assert r.reason == "separated", r.reason
    phases = [rec.phase for rec in r.history]
    assert phases.index("reverse") < phases.index("retract")
    back = [rec for rec in r.history if rec.phase == "reverse"]
    assert all(rec.slip_area == 0 for rec in back)
    assert back[-1].travel == 0.0
    k = _stiffness(sim)
    limit = MU * -back[-1].force
    assert back[-1].tangential_force == pytest.approx(limit - k * 0.06, abs=1e-3 * limit)
    assert back[-1].tangential_force < 0


@pytest.mark.parametrize("overrides, key", [
    (["loading.shear_travel=0.01"], "loading.shear_travel"),  # the wedge has mirror planes
    (["geometry.cell=axisym", "loading.shear_travel=0.01"], "loading.shear_travel"),
    (["geometry.cell=periodic", "loading.shear_travel=0.01", "solver.method=dynamic"],
     "loading.shear_travel"),
    (["cohesive.friction=-0.1"], "cohesive.friction"),
    (["loading.shear_direction=360"], "loading.shear_direction"),
    (["loading.after_shear=slide"], "loading.after_shear"),
    (["geometry.cell=periodic", "loading.shear_travel=0.01", "loading.shear_unload=1.2"],
     "loading.shear_unload"),
    (["loading.shear_unload=0.5"], "loading.shear_unload"),  # no shear phase to unload before
    (["geometry.model=probe", "geometry.surface=pillars", "geometry.probe_symmetry=sector",
      "geometry.pillar_height=0"], "geometry.pillar_height"),
])
def test_bad_shear_input_names_the_key(overrides, key):
    with pytest.raises(ConfigError) as err:
        load_config(None, overrides)
    assert err.value.key == key, str(err.value)


def test_flat_lattice_surface_is_the_plane():
    """pillar_height = 0: the gap is z everywhere above the plane (over a pillar and between)."""
    import ngsolve as ng

    from ngrve.physics.surfaces import rigid_surface

    config = load_config(None, ["geometry.cell=periodic", "geometry.pillar_height=0"])
    surface = rigid_surface(config)
    mesh = ng.Mesh(ng.unit_cube.GenerateMesh(maxh=0.5))
    for x, y, z in ((0.0, 0.0, 0.01), (0.1, 0.05, 0.002), (0.13, 0.0, 0.03)):
        g = surface.gap(ng.CF(x), ng.CF(y), ng.CF(z))
        assert g(mesh(0.5, 0.5, 0.5)) == pytest.approx(z, abs=1e-12)


def test_traction_parts_sum_to_the_tangential_force(block):
    """F_t = friction + contact + cohesive (the interface's reaction to a rigid translation), to
    1e-6 of mu F_n at every step of the travel; on the flat without adhesion it is all friction
    (the contact normal is vertical: no interlocking)."""
    _, sim = block
    shear = [rec for rec in sim.result.history if rec.phase == "shear"]
    scale = MU * -shear[-1].force
    for rec in shear:
        total = rec.traction_friction + rec.traction_contact + rec.traction_cohesive
        assert total == pytest.approx(rec.tangential_force, abs=1e-6 * scale)
        assert abs(rec.traction_contact) <= 1e-9 * scale and rec.traction_cohesive == 0.0


def test_pillared_cell_traction_splits_into_three_parts():
    """The periodic one-pillar cell (czm3, mu = 0.3, 3 el/r, 6670 DOFs) sheared by 0.01 mm:
    friction, the contact pressure on the rim (interlocking) and the cohesive shear of the bonded
    top all carry part of F_t, and they sum to it to the Newton tolerance (measured at most
    1.3e-12 N, against F_t = 1.8e-5 N at 0.02 mm, split 79% / 6% / 15%)."""
    sim = simulate(load_config(None, ["geometry.cell=periodic", "cohesive.friction=0.3",
                                      "loading.shear_travel=0.01", "mesh.fidelity=custom",
                                      "mesh.elements_per_radius=3", "solver.threads=1"]), "")
    shear = [rec for rec in sim.result.history if rec.phase == "shear"]
    assert sim.result.reason == "sheared" and len(shear) >= 5
    # equilibrium holds to the Newton tolerance on the force scale (the preload here): x 10
    tol = 10 * sim.config.solver.newton_tol * sim.config.loading.preload
    for rec in shear:
        parts = (rec.traction_friction, rec.traction_contact, rec.traction_cohesive)
        assert sum(parts) == pytest.approx(rec.tangential_force, abs=tol)
    last = shear[-1]
    assert last.traction_friction > 0 and last.traction_cohesive > 0
    assert abs(last.traction_contact) > 1e-3 * last.tangential_force


def test_plot_tangential(block, tmp_path, capsys):
    """ngrve plot --tangential draws the shear phase; a history without one is refused in one
    line naming the option."""
    from ngrve.cli import main

    path, _ = block
    figure = tmp_path / "traction.png"
    assert main(["plot", "--tangential", str(path), "-o", str(figure)]) == 0
    assert figure.stat().st_size > 5000
    plain = tmp_path / "plain.h5"
    simulate(load_config(None, ["geometry.cell=axisym", "mesh.elements_per_radius=4",
                                "solver.threads=1"]), str(plain))
    capsys.readouterr()
    assert main(["plot", "--tangential", str(plain), "-o", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--tangential" in err and "no shear phase" in err


def test_normal_force_held_during_the_shear(block):
    """loading.normal_control = "force": the normal grip displacement is an unknown of each step,
    so the normal force stays at the preload's last force to CONSTRAINT_TOL (1e-6) while the
    travel goes on. On the flat block the held grip holds it too: the same traction curve (to
    1e-6 of mu F_n). On the pillared cell (czm3, mu = 0.3, 3 el/r) the held grip lets the normal
    force drift (0.13% by 0.02 mm); the held force moves the grip instead."""
    from ngrve.solve.newton import CONSTRAINT_TOL

    _, sim = block
    held = simulate(load_config(None, BLOCK + ["loading.normal_control=force"]), "").result
    assert held.reason == "sheared", held.reason
    start = next(r for r in held.history if r.phase == "shear")
    target = held.history[start.step - 1].force
    ref = {round(r.travel, 12): r.tangential_force for r in sim.result.history if r.phase == "shear"}
    scale = MU * -target
    for rec in (r for r in held.history if r.phase == "shear"):
        assert rec.force == pytest.approx(target, rel=CONSTRAINT_TOL)
        if round(rec.travel, 12) in ref:
            assert rec.tangential_force == pytest.approx(ref[round(rec.travel, 12)], abs=1e-6 * scale)
    assert held.traction["sliding_friction_coefficient"] == pytest.approx(MU, rel=1e-6)

    pillared = ["geometry.cell=periodic", "cohesive.friction=0.3", "loading.shear_travel=0.01",
                "mesh.fidelity=custom", "mesh.elements_per_radius=3", "solver.threads=1"]
    runs = {control: simulate(load_config(None, pillared + [f"loading.normal_control={control}"]),
                              "").result for control in ("displacement", "force")}
    free, fixed = ([r for r in runs[c].history if r.phase == "shear"] for c in ("force", "displacement"))
    target = runs["force"].history[free[0].step - 1].force
    assert all(r.force == pytest.approx(target, rel=CONSTRAINT_TOL) for r in free)
    assert abs(free[-1].displacement - free[0].displacement) > 1e-6  # the grip moved (mm)
    assert all(r.displacement == fixed[0].displacement for r in fixed)
    assert abs(fixed[-1].force - target) > 10 * CONSTRAINT_TOL * abs(target)  # and drifted there


def test_unload_before_the_shear_reaches_and_holds_its_force():
    """loading.shear_unload = x: after the preload the grip retracts (phase "unload") until the
    compressive force has fallen to (1 - x) F_c within preload_tolerance x F_c, never past it
    by more (a step that overshoots is repeated shorter); the shear phase then holds exactly
    (1 - x) F_c under force control (to CONSTRAINT_TOL), and the travel starts from where the
    unloading ended. The grip moved away from the surface while unloading (d increased)."""
    from ngrve.solve.newton import CONSTRAINT_TOL

    x = 0.6
    cfg = load_config(None, BLOCK + ["loading.shear_travel=0.01", f"loading.shear_unload={x}",
                                     "loading.normal_control=force"])
    run = simulate(cfg, "").result
    assert run.reason == "sheared", run.reason
    phases = [r.phase for r in run.history]
    first, last = phases.index("unload"), len(phases) - 1 - phases[::-1].index("unload")
    assert set(phases[first:last + 1]) == {"unload"} and phases[last + 1] == "shear"
    f_c = run.history[first - 1].force
    target, tol = (1 - x) * f_c, cfg.loading.preload_tolerance * abs(f_c)
    unload = run.history[first:last + 1]
    assert all(r.force <= target + tol for r in unload)
    assert abs(unload[-1].force - target) <= tol
    assert all(b.displacement > a.displacement for a, b in zip(run.history[first - 1:last], unload))
    shear = [r for r in run.history if r.phase == "shear"]
    assert all(r.force == pytest.approx(target, rel=CONSTRAINT_TOL) for r in shear)
    assert shear[-1].travel == pytest.approx(0.01)



def test_a_failed_force_controlled_step_is_cut_and_tried_again(monkeypatch):
    """Under force control a shear step whose bordered Newton solve fails goes back to where it
    started and is cut (x CUT), as under the held grip (before, the failed solve looked for the
    start of the step on the force constraint, which had none, and the run died). The first two
    bordered solves are made to fail after their first iteration: the run still ends sheared,
    two tries more than without, the first travel step a quarter of the uncut one, and the
    force held."""
    from ngrve.solve import newton
    from ngrve.solve.newton import CONSTRAINT_TOL

    keys = BLOCK + ["loading.shear_travel=0.01", "loading.normal_control=force"]
    free = simulate(load_config(None, keys), "").result
    real, failed = newton.iterate, []

    def failing(system, options, *args, **kwargs):
        if isinstance(system, newton.Bordered) and len(failed) < 2:
            first = real(system, dataclasses.replace(options, max_iterations=1), *args, **kwargs)
            failed.append(first)
            return dataclasses.replace(first, converged=False, reason="made to fail")
        return real(system, options, *args, **kwargs)

    monkeypatch.setattr(newton, "iterate", failing)
    cut = simulate(load_config(None, keys), "").result
    assert cut.reason == "sheared", cut.reason
    assert len(failed) == 2 and cut.rejected_steps == free.rejected_steps + 2
    first = [next(r for r in run.history if r.phase == "shear") for run in (free, cut)]
    assert first[1].travel == pytest.approx(0.25 * first[0].travel, rel=1e-12)
    shear = [r for r in cut.history if r.phase == "shear"]
    target = cut.history[shear[0].step - 1].force
    assert all(r.force == pytest.approx(target, rel=CONSTRAINT_TOL) for r in shear)


PILLARED_PROBE = ["geometry.model=probe", "geometry.surface=pillars", "geometry.probe_radius=2",
                  "geometry.probe_height=1", "geometry.spacing=0.512", "loading.preload=5e-5",
                  "mesh.contact_radius=0.2", "mesh.fidelity=custom", "mesh.elements_per_radius=4",
                  "solver.threads=1", "output.snapshot_every=0"]


@pytest.mark.slow
def test_pillared_half_probe_is_the_sector_twice_over():
    """The probe on pillars as a half (y >= 0) against its 30-degree sector (one pillar pressed,
    R = 2 mm, 4 el/r, czm3): the same pull-off per probe within 2% (different meshes of one rim
    size; measured 0.17076 against 0.17057 mN, +0.11%, at 11035 and 3030 DOFs; about 70 s)."""
    runs = {sym: simulate(load_config(None, PILLARED_PROBE + [f"geometry.probe_symmetry={sym}"]),
                          "").result for sym in ("sector", "half")}
    for sym, run in runs.items():
        assert run.reason == "separated", (sym, run.reason)
    assert runs["half"].pull_off_force == pytest.approx(runs["sector"].pull_off_force, rel=0.02)


def test_pillared_half_probe_shears():
    """The probe on pillars as a half, sheared 0.01 mm along x with mu = 0.3 (a travel the sector
    cannot take): its tangential force splits into friction, interlocking and cohesive parts
    that sum to it (to 1e-6 of mu F_n, as on the sliding block), the normal grip held."""
    sim = simulate(load_config(None, PILLARED_PROBE + [
        "geometry.probe_symmetry=half", "cohesive.friction=0.3", "loading.shear_travel=0.01"]), "")
    assert sim.result.reason == "sheared", sim.result.reason
    shear = [r for r in sim.result.history if r.phase == "shear"]
    assert shear[-1].travel == pytest.approx(0.01) and shear[-1].tangential_force > 0
    scale = 0.3 * -shear[-1].force  # mu F_n: the parts sum to F_t to the equilibrium's 1e-6 of it
    for r in shear:
        parts = r.traction_friction + r.traction_contact + r.traction_cohesive
        assert parts == pytest.approx(r.tangential_force, abs=1e-6 * scale)
        assert r.displacement == shear[0].displacement
