"""Study scripts run in their fast mode and their figures are checked (examples are tests)."""

import importlib.util
import math
import pathlib

import numpy as np
import pytest

STUDIES = pathlib.Path(__file__).parent.parent / "studies"


def _load(name):
    path = next(p for p in (STUDIES / f"{name}.py", *STUDIES.glob(f"*/{name}.py")) if p.exists())
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_benchmark_run_fast():
    report = _load("benchmark_run").main(["--fast"])
    rows = report["solvers"]
    done = [r for r in rows if "total" in r]
    assert done, rows
    forces = [r["pull_off_force"] for r in done]
    # the direct solver changes the cost, not the path: identical up to damage onset ...
    first = done[0]["pre_softening"]
    for r in done[1:]:
        n = min(len(first), len(r["pre_softening"]))
        assert n > 10
        np.testing.assert_allclose(np.array(r["pre_softening"][:n]), np.array(first[:n]),
                                   rtol=1e-6, atol=1e-12)
    # ... and the pull-off within 0.5%: through the serrated detachment round-off picks the
    # branch (measured 0.2% between solvers at this mesh)
    assert max(forces) == pytest.approx(min(forces), rel=5e-3)
    for r in done:
        parts = r["assemble"] + r["factor"] + r["solve"] + r["residual"]
        assert 0 < parts <= r["protocol"] * 1.01
        # tangent reuse: at most one factorisation per Newton iteration, fewer when kept
        assert 0 < r["factorizations"] <= r["newton"]
    # `ngrve run` in a new process runs the same problem: same DOFs, pull-off within the 0.5%
    # the solvers differ by; its process time holds the run, the run its set-up
    (fresh,) = report["fresh"]
    assert fresh["dofs"] == done[0]["dofs"]
    assert fresh["pull_off_force"] == pytest.approx(forces[0], rel=5e-3)
    assert 0 < fresh["setup"] < fresh["run"] < fresh["process"]


def test_newton_histogram_fast():
    """The iteration histogram of the axisymmetric nominal run adds up: the phases' accepted
    steps and iterations plus the rejected tries' are the run's totals, each phase's
    histogram counts its steps and iterations, and path-following is not rejected step after
    step (measured: 1 rejected try of 88, for its opening change)."""
    (r,) = _load("newton_histogram").main(["--fast"])["reports"]
    phases = r["phases"]
    assert {"compress", "retract", "follow"} <= set(phases)
    assert sum(p["steps"] for p in phases.values()) == r["accepted_steps"]
    assert sum(p["iterations"] for p in phases.values()) + r["rejected_iterations"] == r["newton_iterations"]
    for p in phases.values():
        assert sum(p["histogram"]) == p["steps"]
        assert sum(i * n for i, n in enumerate(p["histogram"])) == p["iterations"]
    assert r["rejected_steps"] <= 2 and sum(r["rejected_because"].values()) == r["rejected_steps"]


def test_benchmark_history_fast():
    """Writer cost is measured; SIGKILLed runs leave consistent files; a resume matches."""
    report = _load("benchmark_history").main(["--fast", "--kills", "2"])
    for c in report["costs"]:
        assert 0 < c["writer_s"] < c["total_s"]
        assert c["size_kB"] > 0
    assert report["costs"][2]["snapshots"] >= report["costs"][2]["steps"] - 1
    assert report["trials"] and all(t[1] for t in report["trials"])
    if report["resume_rel_diff"] is not None:
        assert report["resume_rel_diff"] < 1e-3


def test_pictures_fast():
    """Every picture is written and non-empty; the damage map shows damaged points at the peak."""
    import os

    report = _load("pictures").main(["--fast"])
    for key, path in report["files"].items():
        assert os.path.getsize(path) > 5000, (key, path)
    assert 0.15e-3 < report["pull_off_force"] < 0.25e-3


def test_stability_fast():
    """Seven methods on the snap-back column (bilinear and exponential law) and the nominal
    axisymmetric cell (about 55 s). Displacement control without jumps stops at the column's
    peak (d ~ 0.70 mm with the bilinear law, 0.74 mm with the exponential, where the
    homogeneous solution turns back) and says why; arc-length traces the snap-back with the
    energy accounted to 1% and no jump, and so does Riks with the smooth law; every run ends
    with a reason; the finished quasi-static runs agree on the pull-off (column: sigma pi a^2
    within 2%; nominal: within 1.5% of arc-length, the viscous traction adding about 1%).
    Dynamic runs overshoot the smooth column's strength (inertia: +8% measured), not asserted."""
    import math

    rows = _load("stability").main(["--fast"])
    by = {(r["case"], r["method"]): r for r in rows}
    assert len(rows) == 21 and all(r["reason"] for r in rows)
    strength = 1e-3 * math.pi * 1.0**2
    for case, d_peak in (("column", 0.70), ("column-smooth", 0.74)):
        for method in ("plain", "damped"):
            r = by[case, method]
            assert not r["finished"] and "collapsed" in r["reason"]
            assert r["end_displacement"] == pytest.approx(d_peak, abs=0.02)
        assert by[case, "damped+jumps"]["jumps"] >= 1 and by[case, "damped+jumps"]["released"] > 0.2
    for case, method in (("column", "arclength"), ("column-smooth", "arclength"), ("column-smooth", "riks")):
        r = by[case, method]
        assert r["finished"] and r["jumps"] == 0 and abs(r["released"]) < 0.01, (case, method)
    for case, method in [("column", m) for m in ("damped+jumps", "arclength", "riks", "dynamic", "viscous")] + \
            [("column-smooth", m) for m in ("damped+jumps", "arclength", "riks", "viscous")]:
        assert by[case, method]["finished"], (case, method)
        assert by[case, method]["pull_off_force"] == pytest.approx(strength, rel=0.02), (case, method)
    ref = by["nominal", "arclength"]["pull_off_force"]
    for (case, method), r in by.items():
        if case == "nominal" and r["finished"]:
            assert r["pull_off_force"] == pytest.approx(ref, rel=0.015), method


def test_parametric_converged_table():
    """The converged Table 2 (``--converged``) from synthetic rows at the presets draft and
    standard: the finest mesh's pull-off with its change from the coarser as the bar, the
    apparent stress scaled alike, and the configuration and law ratios with the two bars added
    (a difference inside them is reported as not resolved)."""
    mod = _load("parametric")
    meshes = ("draft", "standard")
    forces = {("czm3", 0.128): (0.1900e-3, 0.1880e-3), ("czm3", 0.256): (0.1840e-3, 0.1860e-3),
              ("czm4", 0.256): (0.1690e-3, 0.1700e-3)}
    rows = []
    for (preset, s), pair in forces.items():
        for fidelity, F in zip(meshes, pair):
            area = np.sqrt(3) / 2 * (s + 0.14) ** 2
            rows.append({"reading": "gap", "preset": preset, "geometry.spacing": s,
                         "geometry.pillar_height": 0.035, "mesh.fidelity": fidelity,
                         "status": "done", "reason": "separated", "pull_off_force": F,
                         "apparent_pull_off_stress": F / area, "contact_max": 0.016,
                         "jumps": 1, "wall_time_total": 1.0})
    summary = {(r["preset"], r["config"]): r for r in mod.summarise(rows, meshes)}
    nominal = summary[("czm3", 4)]
    assert nominal["F_fine"] == pytest.approx(0.1860e-3) and nominal["F_error"] == pytest.approx(0.0020e-3)
    lines = mod.table(list(summary.values()), converged=True).splitlines()
    assert "| 0.1860 ± 0.0020 |" in next(x for x in lines if x.startswith("| gap | czm3 | 4 |"))
    q, bar = mod.ratio(list(summary.values()), ("gap", "czm3", 1), ("gap", "czm3", 4))
    assert q == pytest.approx(0.188 / 0.186 - 1)
    assert bar == pytest.approx(0.188 / 0.186 * (0.002 / 0.188 + 0.002 / 0.186))
    text = "\n".join(mod.answers(list(summary.values())))
    assert "configuration 1 (s = 0.128) against 4 (s = 0.256): +1.08% ± 2.16% (within the mesh error)" in text
    assert "configuration 4: czm3 against czm4 +9.41% ± 1.82%" in text


def test_parametric_fast():
    """Table 2 on the wedge at 4 el/r (gap reading, czm3): all nine separate; configuration 7
    (s = 0.512, h/2r = 0.25) alone touches the backing layer and has the highest pull-off and
    apparent stress; otherwise the pull-off per pillar depends on the spacing by less than 5%
    (measured 2.9% at 4 el/r, 1.8% between the means over 6/8/10 el/r)
    and not on the height, and the apparent stress falls with spacing. (The paper's "lower
    pull-off at s = 0.128 than at 0.256" is not asserted: measured at 4/6/8/10 el/r the
    0.128 - 0.256 difference is -2.8% / -0.8% / +1.4% / +2.1%, the sign of the mesh.)
    Cases equivalent to the run of a shorter pillar (its substrate stayed off its backing
    plane) are not computed; the one computed after all to check gives its equivalent's pull-off
    to round-off (measured: identical here; 2e-13 apart, same steps, in the matrix at 8 el/r)."""
    report = _load("parametric").main(["--fast"])
    assert not report["failed"], report["failed"]
    check = report["check"]
    assert check["direct_reason"] == "separated"
    assert check["direct"] == pytest.approx(check["reused"], rel=1e-9)
    assert report["computed"] <= 6  # h/2r = 1 never touches: s = 0.128, 0.256, 0.512 reused
    by = {r["config"]: r for r in report["summary"]}
    assert len(by) == 9
    assert [c for c, r in by.items() if r["backing"]] == [7]
    assert by[7]["F_mean"] == max(r["F_mean"] for r in by.values())
    assert by[7]["F_mean"] > 3 * by[8]["F_mean"] and by[7]["S_mean"] > by[4]["S_mean"]
    others = [r["F_mean"] for c, r in by.items() if c != 7]
    assert max(others) < 1.05 * min(others)
    for s in range(3):  # the height does not matter without backing contact
        F = [by[3 * s + 1 + h]["F_mean"] for h in range(3) if 3 * s + 1 + h != 7]
        assert max(F) == pytest.approx(min(F), rel=1e-3)
    for h in range(3):
        S = [by[3 * k + 1 + h]["S_mean"] for k in range(3)]
        if h == 0:
            assert S[0] > S[1]
        else:
            assert S[0] > S[1] > S[2]
    for key in ("fig8", "fig9", "fig10_1", "fig10_5", "fig10_7"):
        assert pathlib.Path(report["files"][key]).stat().st_size > 5000


@pytest.mark.xdist_group("smooth")  # validation runs the same histories in studies/out/smooth-fast
def test_smooth_verification_fast():
    """Sphere on flat (1 mm probe pressed 0.2 mm, axisymmetric), czm1 and czm2 at 1 and 2
    elements in the cohesive-zone length (about 35 s). The paper's criteria: within 5% between
    meshes of one law and within 10% between the laws (measured 1.6%, 1.6%, 2.7%). Each pull-off
    lies between JKR (3/2) pi w R (less 3%, the mesh) and DMT 2 pi w R, and within 5% of the
    Maugis-Dugdale value at the law's Maugis parameter (3.0 and 1.5 here; measured -3.0% and
    -1.1% at 2 elements: contact activation bonds only what touched, Maugis's attraction acts
    outside the contact too)."""
    from ngrve import reference

    report = _load("smooth_verification").main(["--fast"])
    assert all(r["finished"] for r in report["rows"]), [r["reason"] for r in report["rows"]]
    f = report["findings"]
    assert f["czm1 last two meshes"] < 0.05 and f["czm2 last two meshes"] < 0.05
    assert f["czm1 vs czm2"] < 0.10
    for r in report["rows"]:
        c = r["config"].cohesive
        R = r["config"].geometry.probe_radius
        jkr, dmt = reference.jkr_pull_off(c.work, R), reference.dmt_pull_off(c.work, R)
        assert 0.97 * jkr < r["pull_off_force"] < dmt, r["preset"]
    smooth = _load("smooth_verification")
    for r in report["rows"]:
        if r["n"] == 2:
            md = smooth.references(r["config"])["Maugis-Dugdale"]
            assert r["pull_off_force"] == pytest.approx(md, rel=0.05), r["preset"]


@pytest.mark.xdist_group("smooth")
def test_validation_fast(tmp_path):
    """The paper's validation arithmetic: with an experiment of 50 half-pillar forces (what its
    errors of about 400%, 60% and 19% imply), the scaled RVE forces give +404%, +60% and -20%,
    the experiment between the perimeter bounds; a user's CSV replaces the placeholder; a CSV
    without the micro-pillared row is refused by name."""
    validation = _load("validation")
    report = validation.main(["--fast"])
    F_half = report["pull_off_per_pillar"] / 2
    assert 0.15e-3 < report["pull_off_per_pillar"] < 0.25e-3
    mine = tmp_path / "mine.csv"
    mine.write_text(f"case,pull_off_force_N,source\nmicro-pillared,{50 * F_half!r},test\n"
                    f"smooth,{report['smooth'][0]['force']!r},test\n")
    again = validation.compare(report["pull_off_per_pillar"],
                               {r["preset"]: (r["force"], r["from"]) for r in report["smooth"]},
                               validation.read_experiments(mine))
    errors = [r["error"] for r in again["rows"]]
    assert errors[2:] == pytest.approx([252 / 50 - 1, 80 / 50 - 1, 40 / 50 - 1], rel=0.02)
    assert again["bounds"] and again["smooth"][0]["error"] == pytest.approx(0, abs=1e-12)
    bad = tmp_path / "bad.csv"
    bad.write_text("case,pull_off_force_N,source\nsmooth,1e-3,x\n")
    with pytest.raises(SystemExit, match="micro-pillared"):
        validation.read_experiments(bad)


def test_rve_verification_fast():
    """The paper's Fig. 5 findings on the axisymmetric nominal cell at 4 and 8 el/r (about 15 s):
    czm1 and czm2 (cohesive zones 0.49 a and 2.0 a) disagree by far more than the paper's 10%
    (measured 54.5% and 57.0%), czm3 and czm4 (0.13 a and 0.21 a) come together as the mesh
    resolves czm3's zone (18.9% at 4 el/r, 10.2% at 8; 8.3% on the wedge at 10), and the
    disagreement of czm1/czm2 stays over three times that of czm3/czm4."""
    report = _load("rve_verification").main(["--fast"])
    assert not report["failed"], [(r["cohesive.preset"], r["reason"]) for r in report["failed"]]
    f4, f8 = report["findings"][("axisym", 4)], report["findings"][("axisym", 8)]
    assert f4["czm1 vs czm2"] > 0.3 and f8["czm1 vs czm2"] > 0.3
    assert f8["czm3 vs czm4"] < f4["czm3 vs czm4"] and f8["czm3 vs czm4"] < 0.12
    assert f8["czm1 vs czm2"] > 3 * f8["czm3 vs czm4"]


def test_richardson_recovers_a_power_law():
    """F = F_inf + C n^-p sampled on levels that grow by 2 or by sqrt 2: the extrapolation gives
    F_inf back to 1e-9 and p to 1e-6 from the three finest levels of one ratio (a level off the
    ratio is not used); on the study's rounded levels 5, 7.071, 10, 14.142 (ratio sqrt 2 to 2e-5)
    F_inf to 1e-5; a sequence that does not converge monotonically, or converges with an order
    below MIN_ORDER, falls back to the finest."""
    richardson = _load("speed_accuracy").richardson
    r2 = 2 ** 0.5
    for levels, tol in (([5, 10, 20, 40], 1e-9), ([4, 5, 5 * r2, 10, 10 * r2], 1e-9),
                        ([4, 5, 7.071, 10, 14.142], 1e-5)):
        F = [(n, 0.185 + 0.03 * n ** -1.5) for n in levels]
        ref, p, how = richardson(F + [(6, 0.3)])  # 6: off the ratio, unused
        assert ref == pytest.approx(0.185, rel=tol) and p == pytest.approx(1.5, rel=1e3 * tol), how
    ref, p, how = richardson([(5, 0.19), (7.071, 0.18), (10, 0.185), (14.142, 0.183)])
    assert p is None and ref == 0.183 and "monotonically" in how
    # differences that barely shrink (p = 0.14, the axisymmetric P2 family 10/20/40 el/r once)
    # would extrapolate ten last differences away: the finest run is the reference
    F = [(n, 0.185 + 0.03 * n ** -0.14) for n in (10, 20, 40)]
    ref, p, how = richardson(F)
    assert p is None and ref == F[-1][1] and "not yet asymptotic" in how


def test_speed_accuracy_fast():
    """Axisymmetric P2 at 10, 20, 40 el/r, the standard preset (band 2) and the wedge at 4 el/r
    (about 60 s), against the converged references stored in studies/data/references.json: the
    uniform family's errors fall with the mesh (measured 1.42%, 1.08%, 0.31%) from above; the
    standard preset is within its claimed 0.3% (measured 0.05%) and on the Pareto front (it
    beats 40 el/r on both counts); the chart is drawn (wall times are figures, not asserted)."""
    study = _load("speed_accuracy")
    report = study.main(["--fast"])
    assert all(r["finished"] for r in report["rows"])
    ref, bar = report["references"]["axisym"]
    assert (ref, bar) == study.fidelity_reference("axisym")
    ax = sorted((r for r in report["rows"] if r["cell"] == "axisym" and r["family"] == "uniform"),
                key=lambda r: r["n"])
    errors = [r["error"] for r in ax]
    assert errors[0] > errors[1] > errors[2] > 0
    assert all(r["pull_off_force"] > ref for r in ax)
    standard = next(r for r in report["rows"] if r["preset"] == "standard" and r["cell"] == "axisym")
    assert standard["error"] < 0.003 + bar / ref
    assert standard in report["pareto"] and ax[2] not in report["pareto"]
    assert (pathlib.Path(STUDIES) / "out" / "speed_accuracy.png").stat().st_size > 5000


def test_thickness_fast():
    """Axisymmetric nominal cell, substrate 0.3, 0.6 and 1.2 mm (about 20 s): the incompressible,
    laterally confined layer cannot compress uniformly, so the grip displacement at the preload
    changes by under 1% (measured 0.35%), and the pull-off per pillar by under 3%, the scatter
    between the paper's meshes (measured +1.6% and +0.9%)."""
    rows = _load("thickness").main(["--fast"])["rows"]
    assert all(r["finished"] for r in rows)
    d = [r["preload_displacement"] for r in rows]
    assert max(d) / min(d) > 0.99
    assert all(abs(r["change"]) < 0.03 for r in rows)


@pytest.mark.slow
def test_thickness_converged():
    """The axisymmetric cell at the standard and reference presets, 0.3-2 mm (8 runs, about
    40 s): the converged pull-off changes from 0.6 mm by under 0.1% (measured at most 0.02%),
    and each change is within its two mesh bars."""
    rows = _load("thickness").main(["--converged"])["rows"]
    assert all(r["finished"] for r in rows)
    assert all(abs(r["change"]) < 0.001 for r in rows)
    assert all(abs(r["change"]) <= r["change_error"] for r in rows if r["thickness"] != 0.6)


def test_rim_band_fast():
    """Axisymmetric nominal cell with the rim band at n = 2 and 4 (7 um fillet, about 20 s): both
    separate, the finer band has the finer rim element, and its pull-off is nearer the finest
    band run stored in studies/data/references.json (n = 8 there) and within 1% of it
    (measured: 0.48% and 0.25% above, one thread). Not n = 1 and 2: the family is not
    asymptotic there (references: -0.04% between them), and a change of the path within its
    step error (the arc-length secant predictor: n = 2 moved +0.05%) reorders them."""
    study = _load("rim_band")
    ref = study.reference("axisym_nominal_rim_band")["pull_off_force"]
    rows = study.main(["--fast"])["rows"]
    assert all(r["finished"] for r in rows)
    coarse, fine = rows
    assert fine["band_size"] == pytest.approx(coarse["band_size"] / 2)
    assert abs(fine["pull_off_force"] - ref) < abs(coarse["pull_off_force"] - ref)
    assert abs(fine["pull_off_force"] / ref - 1) < 0.01
    assert all(1 < r["stretch_preload"] < 3 for r in rows)  # the tissue's peak stretch, reported


def test_axisym_rim_band_family_converges(tmp_path):
    """The convergence family of the default 7 um rim on the axisymmetric cell: rim band
    n = 4, 8, 16 (element 1.75, 0.875, 0.44 um; core of 3 fillets; about 50 s). The differences
    shrink with an observed order of at least 1 (|d2| <= |d1| / 2), and the converged value
    (the Richardson estimate where the family is monotone, else the finest level) agrees with
    the independent wide-band reference (studies/data/references.json,
    axisym_nominal_rim_band's family) within the sum of the two error bars (the last
    difference and the reference's). Measured before the arc-length secant predictor -0.00068,
    -0.00003 mN (p = 4.5, estimate 0.185738); with it 0.186403, 0.185790, 0.185792 mN:
    -0.00061, +0.000002 mN, converged to 1e-5 of the pull-off, where the sign of the last
    difference is the path's round-off, not the mesh's (no Richardson estimate: not monotone)."""
    import math

    study = _load("rim_band")
    rows = [study.run(0.007, n, tmp_path, core=3.0) for n in (4, 8, 16)]
    assert all(r["finished"] for r in rows), [r["reason"] for r in rows]
    forces = [r["pull_off_force"] for r in rows]
    d1, d2 = forces[1] - forces[0], forces[2] - forces[1]
    assert abs(d2) <= 0.5 * abs(d1), forces
    e = study.extrapolate(forces)
    value = e["estimate"] if e["monotone"] else forces[-1]
    ref = study.reference("fidelity_references")["axisym"]
    assert math.isfinite(value)
    assert abs(value - ref["value"]) <= abs(d2) + ref["error_bar"], (forces, e, ref)


def test_rim_band_core_fast(tmp_path):
    """The 3.5 um fillet with a fillet-scale core (n = 4, 2316 DOFs, about 20 s) against its
    stored converged value (core band n = 16, 0.19745 ± 0.00013 over n = 4 / 8 / 16; the
    uniform band's n = 4 and 8 agree within 0.05%): within 0.1% (measured 0.03% below), and
    the core halves the uniform band's DOFs (4192 at n = 4)."""
    study = _load("rim_band")
    stored = study.reference("axisym_nominal_fillets")["rows"]["3.5"]
    row = study.run(0.0035, 4, tmp_path, core=3.0)
    assert row["finished"]
    assert 1e3 * row["pull_off_force"] == pytest.approx(stored["value"], rel=1e-3)
    assert row["dofs"] < 0.6 * 4192


def test_anchors_fast():
    """The bilinear flat punch at small strain (w = 3e-8 N/mm) against SPEC's boundary-element
    curve, at a / l = 1 (10 and 20 el/r) and 8 (rim band l / 2 and l / 4), and the strength
    limit (l = 86 a), about 30 s. At the finer level each is within 0.3% of its anchor (the
    table's three digits are 0.1%; measured -0.05%, +0.07%); the two levels differ by under
    0.2% (measured 0.04%, 0.09%); the strength limit is approached from below, within 1%
    (measured -0.27%)."""
    study = _load("anchors")
    result = study.main(["--fast"])
    assert all(r["finished"] for r in result["rows"])
    fams = {(f["case"], f["a_over_l"]): f for f in result["families"]}
    for x in (1.0, 8.0):
        f = fams[("bilinear punch", x)]
        assert f["anchor"] == study.reference.BILINEAR_FLAT_PUNCH[x]
        assert abs(f["finest_error"]) < 0.003, f
        assert abs(f["differences"][0]) / f["ratios"][-1] < 0.002, f
    strength = next(f for (case, _), f in fams.items() if case == "strength limit")
    assert -0.01 < strength["finest_error"] < 0


def test_kendall_deficit_halves_with_the_cohesive_zone():
    """Beyond the boundary-element table the bilinear punch approaches Kendall from below with
    a deficit 1 - F / F_Kendall proportional to l / a (the table's own trend: 0.120 -> 0.065 from
    a / l = 8 to 16). At a / l = 32 and 64 (small strain, rim band l / 4, about 15 s): both below
    Kendall, the deficit at 64 within 0.4-0.6 of that at 32 (measured 0.0327 and 0.0160: 0.49),
    and within 3.5% of Kendall at a / l = 64 (measured 1.60%)."""
    study = _load("anchors")
    folder = study.OUT / "anchors"
    folder.mkdir(parents=True, exist_ok=True)
    rows = [study.flat_punch(x, 1, folder) for x in (32.0, 64.0)]
    assert all(r["finished"] for r in rows)
    deficits = [1 - r["ratio"] for r in rows]
    assert all(d > 0 for d in deficits)
    assert 0.4 < deficits[1] / deficits[0] < 0.6, deficits
    assert deficits[1] < 0.035


def test_make_report_collects(tmp_path, monkeypatch):
    """The report assembles every study's section from the study outputs (here written by the
    test, one per study with a figure, so that it does not depend on which study tests ran
    before it) with the paper's statements, copies the figures it shows, leaves out a figure
    no section shows, and refuses an unknown study by name."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    make_report = _load("make_report")
    out = tmp_path / "out"
    out.mkdir()
    monkeypatch.setattr(make_report, "OUT", out)
    for name, *_ in make_report.STUDIES:
        fig, ax = plt.subplots()
        ax.plot([0, 1], [0, 1])
        fig.savefig(out / f"{name}_fig.png")
        plt.close(fig)
        (out / f"{name}.md").write_text(f"# {name}\n\nRESULT OF {name}\n\n![chart]({name}_fig.png)\n")
    (out / "unused.png").write_bytes((out / f"{make_report.STUDIES[0][0]}_fig.png").read_bytes())
    report = make_report.main(["--collect", "--output", str(tmp_path / "REPORT.md")])
    text = (tmp_path / "REPORT.md").read_text()
    for name, _, title, paper in make_report.STUDIES:
        section = text.split(f"## {title}\n")[1].split("\n## ")[0]
        assert f"RESULT OF {name}" in section and f"](report/{name}_fig.png)" in section
        if paper:
            assert paper[:40] in section
    assert report["figures"] == sorted(f"{name}_fig.png" for name, *_ in make_report.STUDIES)
    for name in report["figures"]:
        assert (tmp_path / "report" / name).stat().st_size > 1000
    with pytest.raises(SystemExit, match="unknown studies"):
        make_report.main(["--only", "nonsense", "--output", str(tmp_path / "x.md")])


def test_make_report_keeps_sections_of_studies_not_run(tmp_path, monkeypatch):
    """A study with no output under studies/out/ keeps its section of the earlier report, marked
    once as kept (also when the report is assembled again); one with output gets it; one with
    neither says it was not run."""
    make_report = _load("make_report")
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "parametric.md").write_text("# Parametric\n\nNEW TABLE\n")
    monkeypatch.setattr(make_report, "OUT", tmp_path / "out")
    titles = {name: title for name, _, title, _ in make_report.STUDIES}
    report = tmp_path / "REPORT.md"
    report.write_text(f"# ngrve study report\n\nGenerated 2026-01-02 by `x`; total 45.7 min (a 1 s). Each section "
                      f"says whether its study ran in fast mode.\n\n"
                      f"## {titles['speed_accuracy']}\n\n**ngrve.**\nOLD CHART\n\n"
                      f"## {titles['parametric']}\n\nOLD TABLE\n")
    for _ in range(2):
        make_report.main(["--collect", "--output", str(report)])
        text = report.read_text()
        kept = text.split(f"## {titles['speed_accuracy']}\n")[1].split("\n## ")[0]
        assert "OLD CHART" in kept and kept.count("kept from the earlier report (2026-01-02)") == 1
        assert "NEW TABLE" in text and "OLD TABLE" not in text
        assert text.split(f"## {titles['thickness']}\n")[1].split("\n## ")[0].strip() == "**ngrve.**(not run)"
        # the run that made the outputs stays named, with its wall times, re-assembled once
        head = text.split("\n\n")[1]
        assert head.startswith("Generated 2026-01-02 by `x`; total 45.7 min (a 1 s); re-assembled ")
        assert head.count("re-assembled") == 1 and "--collect" in head


def test_probe_on_pillars_fast():
    """The upscaled probe (cell at 10 el/r, its homogenised law on a smooth probe sized for 7
    pillars in contact at the cell's mean preload pressure, 3 elements in the law's
    cohesive-zone length, about 35 s): it separates; its pull-off is below the bound T_peak x bonded area
    (no point of the law carries more than its strength); and it lies within 25% of the
    Maugis-Dugdale estimate with the law's work and strength (lambda about 1.1; the law is not
    Dugdale's and the bonded area is the preload's, not free to grow: measured +8% here, +12%
    at 5 el in l). The cell's work of separation from d = 0 is the law's (the drop carries the work past
    the peak).

    The direct model on one pillar (R = 2 mm pressing a single pillar with 5e-5 N, its 1/12
    sector at 4 el/r): it separates; only the pillar under the apex bonds, over its flat top
    at least ((r - fillet) / r)^2 = 0.81 of the top; and its pull-off is that of the isolated
    pillar's wedge cell (s = 0.512 mm, the same preload and mesh) within 5%. A sphere of
    R >> r on one pillar is that pillar pulled off a thick substrate: the sag across the top,
    r^2 / 2R = 1.2 um, is a quarter of delta0; the cell's 0.6 mm layer is stiffer by Shull's
    +0.75% (a / t = 0.12), its neighbours move it by under 0.3% (SPEC), and the two meshes
    differ away from the rim."""
    report = _load("probe_on_pillars").main(["--fast"])
    (row,) = report["rows"]
    law = report["law"]
    assert row["completed"] and row["reason"] == "separated"
    assert row["M"] < row["bonded_pillars"]
    assert row["M"] == pytest.approx(row["md"], rel=0.25)
    assert law.law_work == pytest.approx(law.work, rel=1e-3)
    single = report["single"]
    assert single["completed"] and single["reason"] == "separated"
    apex, *others = single["compressed"]
    assert apex["distance"] == 0 and apex["bonded"] >= (1 - 0.007 / 0.07) ** 2
    assert all(s["bonded"] == 0 and s["wrap"] == 0 for s in others)
    assert single["ratio"] == pytest.approx(1.0, abs=0.05)


# direct / upscaled pull-off of a small pillared probe: measured 0.982 (4 pillars, over a centroid)
# and 1.038 (7, over a pillar) against the twin from the wedge cell at the direct mesh. The direct
# model's rims at 4 el/r carry the wedge cell's mesh error there (+3.2% on the nominal cell's
# pull-off), which the smooth twin feels only through the law (+0.3% at 7 pillars, +3.0% at 4),
# and the contact edge crosses discrete pillars that the twin smears out
UPSCALED_TOLERANCE = 0.05


@pytest.mark.slow
def test_direct_probe_against_upscaled(tmp_path, monkeypatch):
    """The direct model of a small pillared probe (4 pillars in contact, apex over a centroid,
    the 1/6 sector at 4 el/r, 25831 DOFs, 42 min on 2 cores) against its upscaled twin: the
    smooth probe of the same R, preload and cap height whose interface carries the homogenised
    law of the nominal wedge cell at the same 4 el/r. They agree within UPSCALED_TOLERANCE; the
    direct run passes its peak (its force falls below 0.9 of it; at 0.8 of its peak this one's
    path-following collapsed and the jumps met an inverted element), the twin separates."""
    pp = _load("probe_on_pillars")
    monkeypatch.setattr(pp, "RUNS", tmp_path)
    from ngrve.upscale import law_of_run

    law_mesh = law_of_run(pp.mesh_cell_run())
    (row,) = pp.direct_rows([(4.0, "centroid")], law_mesh, law_mesh, 5.0)
    twin = row["twins"][1]
    assert row["curve"][1][-1] < 0.9 * row["pull_off_force"] and twin["reason"] == "separated"
    assert row["pull_off_force"] / twin["pull_off_force"] == pytest.approx(1.0, abs=UPSCALED_TOLERANCE)


def test_scaling_fast():
    """The cost-per-tangent benchmark measures each route in a process of its own: the DOFs of
    the case, positive times, a back-substitution cheaper than the factorisation it uses, a
    Krylov solve of the moved tangent, preconditioned with the first one's factorisation, that
    converges within its 60 iterations; and the iterative route (block-preconditioned MINRES,
    no factorisation): it converges at first contact to its relative residual 1e-6, and at U_1
    it agrees with the direct solve of the same system to 1e-4 (measured 2.7e-6 at 237
    iterations), using less memory than the factorising process (222 against 401 MiB)."""
    report = _load("scaling").main(["--fast", "--threads", "1"])
    direct, iterative = report["rows"]
    for row in (direct, iterative):
        assert "failed" not in row, row.get("failed")
        assert row["dofs"] > 1000 and row["nze"] > row["dofs"]
    assert min(direct["assemble"], direct["factor"], direct["update"], direct["residual"]) > 0
    assert direct["back_substitution"] < direct["factor"]
    assert direct["krylov"] is not None and 0 < direct["krylov_iterations"] <= 60
    assert iterative["dofs"] == direct["dofs"] and iterative["minres"] is not None
    assert iterative["relative_residual"] < 1e-5
    assert direct["u1_minres"] is not None and direct["u1_minres_error"] < 1e-4
    assert iterative["peak_mib"] < direct["peak_mib"]
    assert (STUDIES / "out" / "scaling.png").stat().st_size > 10_000
    assert "fastest route" in (STUDIES / "out" / "scaling.md").read_text()


def test_defaults_fast():
    """README "Default meshes": the axisymmetric cell at its default mesh (mesh.fidelity =
    "auto", the standard band) with the 7 and 3.5 um fillets, each an `ngrve run` process
    (about 20 s): within 1% of the converged reference plus its bar (measured -0.05% and
    -0.79%), the stored row's pull-off to 0.05% (the threads change the round-off), the history's
    ``mesh_error`` attribute the row's error, and no warning."""
    rows = _load("defaults").main(["--fast"])["rows"]
    assert [r["name"] for r in rows] == ["axisym", "axisym-3.5"]
    for r in rows:
        assert r["reason"] == "separated", r
        assert abs(r["error"]) < 0.01, r
        assert abs(r["change_from_stored"]) < 5e-4, r
        assert r["mesh_error_attribute"].startswith("mesh error ") and not r["warned"], r


@pytest.mark.xdist_group("design-runs")
def test_design_maps_fast():
    """studies/design/design_maps.py --fast: the 8-point map (all separate), the equality pair
    (lengths x 2, moduli x 10: the dimensionless pull-off to 0.2%), the axisymmetric cell against
    the 3D wedge at the nominal point (within 1.5%: the axisym standard mesh is -0.04% from its
    converged answer, the wedge draft -0.62%, and the two cells' converged answers differ by
    0.07%), two solved designs verified at the reference mesh (max adhesion: the smaller gap,
    the pull-off within 5%; min strain at the preload: the smaller gap too, the paper's "small
    spacing minimises deformation", its finer run reaching the preload), the figures and the
    page. The peak stretch is a pointwise maximum at the rim: it moved by -14% from the map's
    mesh to the reference (0.287 to 0.247), a mesh error reported in the table, not asserted."""
    rep = _load("design_maps").main(["--fast"])
    assert rep["map"]["points"] == 8 and rep["map"]["separated"] == 8
    (pair,) = rep["equality"]
    assert abs(pair["difference"]["pull_off_stress_over_E"]) < 2e-3, pair
    (spot,) = rep["spot_check"]
    assert abs(spot["error"]) < 0.015, spot
    design, least = rep["designs"]
    assert design["objective"] == "max-adhesion" and least["objective"] == "min-strain"
    assert design["verify_reason"] == "separated" and abs(design["fine_change"]) < 0.05, design
    assert design["s_over_r"] == pytest.approx(0.128 / 0.07, rel=0.05)  # the smaller gap of the map
    assert least["s_over_r"] == pytest.approx(0.128 / 0.07, rel=0.05), least
    assert least["fidelity"] == "reference" and 0 < least["verified_strain"] < 1, least
    for name in rep["figures"]:
        assert (STUDIES / "out" / name).stat().st_size > 10_000
    assert rep["page"]["megabytes"] > 1


def test_friction_fast():
    """studies/verification/friction.py --fast: the sliding block's stick slope against the
    layer's simple shear in series with the stick spring (1e-3), F_t / F_n = mu while sliding
    (2e-7: Newton's tolerance on the force scale, x 10), the onset of sliding inside the step that
    brackets mu F_n / k, and the energy balance
    of every step that sticks or slides throughout (1e-6 of its work)."""
    block = _load("friction").main(["--fast"])["block"]
    assert block["slope"] == pytest.approx(block["expected_slope"], rel=1e-3)
    assert block["sliding_ratio"] == pytest.approx(0.5, rel=2e-7)
    assert block["onset"][0] < block["expected_onset"] <= block["onset"][1]
    assert block["balance"] < 1e-6
    assert (STUDIES / "out" / "friction_fast.md").stat().st_size > 200


def test_friction_mesh_series_extrapolates_the_error():
    """studies/verification/friction.py's Cattaneo-Mindlin mesh series: a figure whose error
    against the reference falls like h^2 over meshes of one ratio sqrt(2) (each mesh with a
    reference of its own, as each measures its own contact radius) is extrapolated to 0 with
    order 2; an error that changes sign between the meshes is reported as not monotone."""
    friction = _load("friction")
    runs = {}
    for m in (0.5, 0.7071, 1.0):
        rows = []
        for x in friction.LEVELS:
            exact_radius, exact_slip = (1 - x) ** (1 / 3), 0.01 / m  # the slip's reference per mesh
            rows.append({"x": x, "stick_radius": exact_radius * (1 - 0.05 * (0.5 / m) ** 2),
                         "expected_radius": exact_radius, "coulomb_radius": exact_radius,
                         "slip_part": exact_slip * (1 + 0.01 * (-1) ** round(2 * m)),
                         "expected_slip": exact_slip})
        runs[m] = {"rows": rows, "dofs": 1, "a": 0.57, "wall": 1.0}
    table = friction.series(runs)["rows"]
    radius = [r for r in table if r["figure"].startswith("stick radius")]
    slip = [r for r in table if r["figure"].startswith("slip part")]
    assert len(radius) == 2 * len(slip) == 2 * len(friction.LEVELS)  # against Mindlin and Coulomb
    for r in radius:
        assert r["extrapolated"] and r["order"] == pytest.approx(2.0, abs=2e-3)
        assert abs(r["estimate"]) < 1e-4 and r["errors"][-1][1] == pytest.approx(-0.0125, rel=1e-9)
    assert all(not r["extrapolated"] and r["monotone"] is False for r in slip)
    assert "not monotone" in friction.series_report({"rows": table}, runs)


def test_traction_fast():
    """studies/traction/traction.py --fast (configuration 5 at 2 el/r): the split of F_t into
    friction, interlocking and cohesive shear sums to F_t within round-off (1e-9 N against F_t of
    order 1e-5 N) at every shear step; without friction the friction part is exactly zero and
    the unbonded tread has no gross sliding to report; with mu = 0.3 it slides, its friction
    part there carrying mu F_n within 5% (the rest of the contact force is on the rim, whose
    inclined normal turns part of the friction out of the travel), and the adhesive run is
    pulled off after its shear."""
    report = _load("traction").main(["--fast"])
    rows = {(r["grid"], r["mu"]): r for r in report["rows"]}
    for r in report["rows"]:
        assert r["split_residual"] < 1e-9, r
    dry, wet = rows[("treads", 0.0)], rows[("treads", 0.3)]
    assert dry["reason"] == wet["reason"] == "sheared"
    assert dry["traction_friction_share"] == 0.0
    assert math.isnan(dry["sliding_traction"])
    assert math.isfinite(wet["sliding_traction"]) and wet["sliding_traction"] > 0
    assert wet["sliding_friction_part"] == pytest.approx(0.3, rel=0.05)
    bonded = rows[("adhesive", 0.3)]
    assert bonded["reason"] == "separated" and 0.5 < bonded["pull_off_ratio"] < 1.5
    assert (STUDIES / "out" / "traction_fast.md").stat().st_size > 500


def test_backing_fast(caplog):
    """studies/verification/backing.py --fast: Table 2 configuration 7 (s = 0.512 mm, h = 0.035
    mm) on the axisymmetric cell, draft rim. The substrate bulges onto the backing layer between
    the pillars and bonds there (from about 0.29-0.31 mm of the pillar axis at the preload);
    the pull-off is that bond's detachment. On the plain mesh (elements of up to 0.2 mm there)
    each run warns, naming mesh.backing_elements. Refined with l / 2 and l / 4 beyond 0.8 x
    that distance, the pull-off agrees within 1% (measured 1.37957 / 1.38389 mN, 0.3%) and the
    plain mesh is more than 10% below it (measured 1.21574 mN, -12.2%; with the default 2%
    preload tolerance 1.05087, -24.1%). Each run with the 0.1% tolerance lands its preload within 0.1%.
    The refined runs separate: the bond's peeling snaps back where no jump (relaxation) finds an
    equilibrium (at d = 0.0181 / 0.0180 mm), and the protocol follows the unstable branch from
    there (before, those runs stopped there, after the peak)."""
    caplog.set_level("WARNING", logger="ngrve.simulate")
    result = _load("backing").main(["--fast"])
    warned = [r.getMessage() for r in caplog.records if "backing layer" in r.getMessage()]
    assert len(warned) == 2 and all("mesh.backing_elements" in w for w in warned)
    plain, tight, (f2, f4) = result["plain"], result["tight"], result["refined"]
    assert 0.25 < tight["backing_from"] < 0.342
    assert result["inner"] == pytest.approx(0.8 * tight["backing_from"], abs=1e-3)
    assert f2["pull_off_force"] == pytest.approx(f4["pull_off_force"], rel=0.01)
    assert f2["finished"] and f4["finished"]
    assert tight["pull_off_force"] < 0.9 * f4["pull_off_force"]
    assert plain["pull_off_force"] < tight["pull_off_force"]
    for r in (tight, f2, f4):
        assert r["preload"] == pytest.approx(1.2e-4, rel=1e-3)
        assert r["backing_area"] > 0.05  # mm^2 of the cell: the bond the refinement resolves


def test_savkoor_briggs_fast():
    """studies/verification/savkoor_briggs.py --fast (the half probe, 0.6 el / l, pressed to an
    indentation, T to about 0.7 T_c; about 80 s): the grip unloads to zero normal force and the
    travel holds it (to 1e-6 of the preload); the bonded radius there is JKR's zero-load radius
    within 5% (the edge's cohesive zone, 0.3 l wide, is 5% of a0: the radius is defined to that
    width; measured -2.2% at this mesh, +1.1 / +2.2 / +4.3% at 1 / 1.41 / 2 el / l); the bond
    shrinks as T grows, a(T) / a(0) within 1% of Savkoor and Briggs's at T = 0.25 and 0.5 T_c
    (measured +0.06% / +0.19%; +0.1 / +0.4 / +0.2% and +0.0 / +0.8 / +0.5% on the study's
    meshes)."""
    result = _load("savkoor_briggs").main(["--fast"])
    (r,) = result["runs"].values()
    assert r["reason"] == "sheared", r["reason"]
    assert abs(r["P"]) < 1e-6 * 4.712e-4
    assert r["bond0"] == pytest.approx(r["a0"], rel=0.05)
    rows = {row["x"]: row for row in r["rows"]}
    for x in (0.25, 0.5):
        assert rows[x]["shrinkage"] < 1
        assert abs(rows[x]["shrinkage_error"]) < 0.01, rows[x]
    assert r["peak"] < r["T_c"]
    assert (STUDIES / "out" / "savkoor_briggs_fast.md").stat().st_size > 500


@pytest.mark.xdist_group("mpi")
def test_mpi_scaling_fast():
    """The strong-scaling benchmark of one run over MPI ranks (studies/benchmarks/mpi_scaling.py,
    axisymmetric cell): the 2-rank run has the one-process run's DOFs, steps, Newton iterations
    and pull-off (to the Newton tolerance, 1e-8 relative), and its table is written."""
    from test_parallel import MPIRUN

    if MPIRUN is None:
        pytest.skip('needs the mpi extra: pip install ".[mpi]"')
    report = _load("mpi_scaling").main(["--fast"])
    one, two = report["rows"]
    assert (one["ranks"], two["ranks"]) == (1, 2)
    assert (two["dofs"], two["steps"], two["newton"]) == (one["dofs"], one["steps"], one["newton"])
    assert two["pull_off_force"] == pytest.approx(one["pull_off_force"], rel=1e-8)
    assert report["model"]["parallel_s"] > 0
    assert "2 ranks, 1 thread each" in (STUDIES / "out" / "mpi_scaling.md").read_text()
