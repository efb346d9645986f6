"""The design package: tissue presets, the dimensionless groups and their scaling, the map's
points, the inverse design on a known surrogate, and bad input."""

import math

import numpy as np
import pytest

from ngrve.config import Config, ConfigError, load_config
from ngrve.design import groups as G
from ngrve.design.maps import FAST, TABLE2, MapSpec, point_config, point_keys, write_study
from ngrve.design.solve import Bounds, Surrogate, solve, tissue_values
from ngrve.tissues import TISSUES


# --- tissue presets -------------------------------------------------------------------------
def test_tissue_fills_modulus_and_work():
    c = load_config(None, ["material.tissue=bowel"])
    t = TISSUES["bowel"]
    assert c.material.shear_modulus == pytest.approx(t.E / 3, rel=1e-12)
    assert c.cohesive.work == t.work
    # the adhesive keeps czm3's strength and stiffness
    assert (c.cohesive.strength, c.cohesive.stiffness) == (Config().cohesive.strength, Config().cohesive.stiffness)
    assert Config.from_toml(c.to_toml()) == c  # round trip


def test_explicit_keys_win_over_the_tissue():
    c = load_config(None, ["material.tissue=aorta", "material.shear_modulus=0.01", "cohesive.work=1e-4",
                           "cohesive.preset=none"])
    assert (c.material.shear_modulus, c.cohesive.work) == (0.01, 1e-4)


def test_replace_takes_the_new_tissue():
    c = load_config(None, ["material.tissue=bowel"]).replace(**{"material.tissue": "neural"})
    assert c.material.shear_modulus == pytest.approx(TISSUES["neural"].E / 3)
    assert c.cohesive.work == TISSUES["neural"].work


@pytest.mark.parametrize("sets, key", [(["material.tissue=liver"], "material.tissue")])
def test_unknown_tissue_is_refused(sets, key):
    with pytest.raises(ConfigError) as err:
        load_config(None, sets)
    assert err.value.key == key and "neural" in err.value.message


def test_tissue_values_refuse_bad_input():
    with pytest.raises(ConfigError, match="--tissue"):
        tissue_values("liver", None, None)
    with pytest.raises(ConfigError, match=r"--E: must be in \[0.001, 1\]"):
        tissue_values(None, 5.0, None)
    with pytest.raises(ConfigError, match="--E"):
        tissue_values(None, None, None)
    assert tissue_values("pvc", None, None) == ("pvc", 0.015, 3e-4)


# --- groups and scaling ---------------------------------------------------------------------
def test_scaled_config_keeps_every_group():
    a = load_config(None, ["geometry.cell=axisym", "material.tissue=bowel"])
    b = G.scaled(a, 3.0, 0.1)
    assert G.groups(b).close_to(G.groups(a), rtol=1e-12)
    assert b.geometry.pillar_radius == pytest.approx(3 * a.geometry.pillar_radius)
    assert b.cohesive.work == pytest.approx(0.3 * a.cohesive.work)          # N/mm: modulus x length
    assert b.cohesive.stiffness == pytest.approx(a.cohesive.stiffness / 30)  # N/mm^3
    assert b.loading.preload == pytest.approx(0.9 * a.loading.preload)      # N: modulus x length^2


def test_paper_pressure_ratio():
    # 1.2e-4 N on sqrt(3)/2 0.396^2 mm^2 against E* = 0.02 MPa
    assert G.PRESSURE_RATIO == pytest.approx(1.2e-4 / (math.sqrt(3) / 2 * 0.396**2 * 0.02), rel=1e-12)


def test_map_point_has_the_nominal_groups_at_the_nominal_point():
    """The map's similarity rules give back the paper's nominal cell at r = 0.07, pvc."""
    c = point_config(point_keys("pvc", 0.070, 1.0, 0.256 / 0.070), {"geometry.cell": "axisym"})
    nominal = load_config(None, ["geometry.cell=axisym"])
    assert G.groups(c).close_to(G.groups(nominal), rtol=1e-9)


@pytest.mark.xdist_group("design-runs")
def test_equal_groups_give_equal_dimensionless_answers():
    """Two dimensional cases with equal groups (lengths x 2, moduli x 10; axisym at its default,
    standard mesh) give the same dimensionless pull-off, work and tissue figures to 0.2%
    (measured: pull-off 0.036%, work 0.030%, stretch at the preload 0.10%; absolute tolerances in
    mm, e.g. the surface normal's difference step, are not scaled; at the draft mesh the work
    differed by 0.31%)."""
    from ngrve.simulate import simulate

    a = load_config(None, ["geometry.cell=axisym"])
    b = G.scaled(a, 2.0, 10.0)
    da = G.dimensionless(simulate(a, "").summary(), a)
    db = G.dimensionless(simulate(b, "").summary(), b)
    for key in ("pull_off_stress_over_E", "work_over_w", "contact_fraction", "stretch_preload"):
        assert db[key] == pytest.approx(da[key], rel=2e-3), key
    assert da["pull_off_stress_over_E"] > 0.05


# --- map study ------------------------------------------------------------------------------
def test_map_study_validates_every_point(tmp_path):
    n = write_study(FAST, tmp_path / "study.toml")
    from ngrve.sweep import load_study

    cases = load_study(tmp_path / "study.toml", tmp_path / "cases")
    assert n == len(cases) == FAST.size
    c = Config.from_toml(cases[-1].config_toml)
    assert c.material.tissue == FAST.tissues[-1] and c.geometry.cell == "axisym"
    with pytest.raises(ConfigError, match="tissues: unknown tissue 'liver'"):
        MapSpec(tissues=("liver",))
    with pytest.raises(ConfigError, match="radii"):
        MapSpec(radii=(-1.0,))


def test_table2_in_the_default_map():
    spec = MapSpec()
    for d in TABLE2:
        assert any(math.isclose(d["h_over_r"], h) for h in spec.h_over_r)
        assert any(math.isclose(d["s_over_r"], s) for s in spec.s_over_r)
        assert d["r"] in spec.radii
    assert spec.size >= 500


# --- inverse design on a known surrogate ----------------------------------------------------
def _analytic_points():
    """A map of an analytic response: adhesion / E* = 0.1 exp(-(ln r/0.05)^2 - (ln h/1.2)^2 -
    (ln s/3)^2), strain = 0.3 h / r^0: the unconstrained optimum is r 0.05, h/r 1.2, s/r 3; with
    strain <= 0.3, h/r = 1."""
    pts = []
    for E in (0.01, 0.1):
        for r in np.geomspace(0.025, 0.1, 6):
            for h in np.geomspace(0.5, 2.0, 6):
                for s in np.geomspace(1.0, 8.0, 6):
                    f = 0.1 * math.exp(-math.log(r / 0.05)**2 - math.log(h / 1.2)**2 - math.log(s / 3)**2)
                    pts.append({"tissue": "x", "E": E, "r": r, "h_over_r": h, "s_over_r": s, "ok": True,
                                "pull_off_stress_over_E": f, "pull_off_stress": f * 4 * E / 3,
                                "stretch_preload": 1 + 0.3 * h, "stretch_peak": 1 + 0.2 * h})
    return pts


def test_optimiser_finds_the_known_optimum():
    sur = Surrogate(_analytic_points(), smoothing=0.0)
    bounds = Bounds((0.025, 0.1), (0.5, 2.0), (1.0, 8.0))
    free = solve(sur, 0.01, bounds, "max-adhesion")
    assert (free.r, free.h_over_r, free.s_over_r) == pytest.approx((0.05, 1.2, 3.0), rel=0.03)
    assert free.pull_off_stress == pytest.approx(0.1 * 4 * 0.01 / 3, rel=0.01)
    held = solve(sur, 0.01, bounds, "max-adhesion", max_strain=0.3)
    assert held.h_over_r == pytest.approx(1.0, rel=0.02) and held.strain <= 0.3 * 1.001
    low = solve(sur, 0.01, bounds, "min-adhesion")
    assert low.pull_off_stress < 0.2 * free.pull_off_stress  # at a corner of the box


def test_design_constraint_errors():
    sur = Surrogate(_analytic_points(), smoothing=0.0)
    bounds = Bounds((0.025, 0.1), (0.5, 2.0), (1.0, 8.0))
    with pytest.raises(ConfigError) as err:
        solve(sur, 0.01, bounds, max_strain=0.05)
    assert err.value.key == "--max-strain" and "tightest constraint" in err.value.message
    assert "least peak strain there is 0.15" in err.value.message
    with pytest.raises(ConfigError, match="--objective"):
        solve(sur, 0.01, bounds, "max-fun")
    with pytest.raises(ConfigError, match="--E"):
        solve(sur, 1.0, bounds)
    with pytest.raises(ConfigError, match="--r"):
        solve(sur, 0.01, Bounds((0.01, 0.1), (0.5, 2.0), (1.0, 8.0)))
    with pytest.raises(ConfigError, match="--h-over-r"):
        Bounds((0.025, 0.1), (2.0, 0.5), (1.0, 8.0))


def test_infill_rounds_converge_on_the_truth():
    """solve_verified on a coarse map (3 values per axis) of the analytic response, each round's
    optimum evaluated by the analytic truth: the rounds converge (a run within 5% of its
    prediction) and the design lies within 10% of the true optimum (r 0.05, h/r 1.2, s/r 3)."""
    from ngrve.design.solve import solve_verified

    def truth(r, h, s, E=0.01):
        f = 0.1 * math.exp(-math.log(r / 0.05)**2 - math.log(h / 1.2)**2 - math.log(s / 3)**2)
        return {"tissue": "x", "E": E, "r": r, "h_over_r": h, "s_over_r": s, "ok": True,
                "pull_off_stress_over_E": f, "pull_off_stress": f * 4 * E / 3,
                "stretch_preload": 1 + 0.3 * h, "stretch_peak": 1 + 0.2 * h, "reason": "separated"}

    coarse = [truth(r, h, s) for r in (0.025, 0.05, 0.1) for h in (0.5, 1.0, 2.0) for s in (1.0, 2.8, 8.0)]
    calls = []

    def evaluate(keys):
        r = keys["geometry.pillar_radius"]
        p = truth(r, keys["geometry.pillar_height"] / r, keys["geometry.spacing"] / r)
        calls.append(p)
        return p

    solved = solve_verified(coarse, 0.01, Bounds((0.025, 0.1), (0.5, 2.0), (1.0, 8.0)), tissue="pvc",
                            evaluate=evaluate)
    assert solved.converged and 1 <= len(solved.rounds) == len(calls) <= 6
    d = solved.design
    assert (d.r, d.h_over_r, d.s_over_r) == pytest.approx((0.05, 1.2, 3.0), rel=0.1)
    assert solved.point["pull_off_stress"] == pytest.approx(0.1 * 4 * 0.01 / 3, rel=0.02)


def _unseparated(r, h, s, E=0.01):
    """A map point of a tissue whose runs reach the preload and never separate (the 1.4 kPa
    neural tissue's case): preload strain 0.1 exp((ln r/0.05)^2 + (ln h/1.2)^2 + (ln s/3)^2),
    least (0.1) at r 0.05, h/r 1.2, s/r 3; the runs with h/r > 1.8 stop in compression (no
    preload stretch)."""
    e = 0.1 * math.exp(math.log(r / 0.05)**2 + math.log(h / 1.2)**2 + math.log(s / 3)**2)
    reached = h <= 1.8
    return {"tissue": "x", "E": E, "r": r, "h_over_r": h, "s_over_r": s, "ok": False,
            "pull_off_stress_over_E": math.nan, "pull_off_stress": math.nan,
            "stretch_preload": 1 + e if reached else math.nan, "stretch_peak": math.nan,
            "reason": "unstable detachment at d = 0.1 mm: ..." if reached
            else "steps collapsed at d = -0.02 mm during compression (inverted_element)"}


def test_min_strain_designs_where_no_run_separates():
    """The least preload strain on a map where no run separated: the adhesion objectives have no
    surrogate (a clear error), min-strain finds the known optimum, the runs that stopped in
    compression are outside its feasible region, and a strain limit below the least strain is
    refused naming the strain at the preload."""
    from ngrve.design.solve import solve_verified

    pts = [_unseparated(r, h, s) for r in np.geomspace(0.025, 0.1, 6) for h in np.geomspace(0.5, 2.0, 6)
           for s in np.geomspace(1.0, 8.0, 6)]
    with pytest.raises(ConfigError, match="needs at least 5 map points that separated, got 0"):
        Surrogate(pts, smoothing=0.0)
    sur = Surrogate(pts, smoothing=0.0, objective="min-strain")
    bounds = Bounds((0.025, 0.1), (0.5, 2.0), (1.0, 8.0))
    with pytest.raises(ConfigError, match="--objective"):
        solve(sur, 0.01, bounds, "max-adhesion")  # fitted for the strain, not the adhesion
    d = solve(sur, 0.01, bounds, "min-strain")
    assert (d.r, d.h_over_r, d.s_over_r) == pytest.approx((0.05, 1.2, 3.0), rel=0.03)
    assert d.strain == pytest.approx(0.1, rel=0.01) and math.isnan(d.pull_off_stress)
    assert d.best_map_point["strain"] == pytest.approx(min(p["stretch_preload"] - 1 for p in pts if p["ok"] is False
                                                           and math.isfinite(p["stretch_preload"])))
    # only the points that stopped in compression: no design there
    with pytest.raises(ConfigError, match="no design in the bounds reached the preload"):
        solve(sur, 0.01, Bounds((0.025, 0.1), (1.95, 2.0), (1.0, 8.0)), "min-strain")
    with pytest.raises(ConfigError) as err:
        solve(sur, 0.01, bounds, "min-strain", max_strain=0.05)
    assert err.value.key == "--max-strain" and "least strain at the preload there is 0.1" in err.value.message

    calls = []

    def evaluate(keys):
        r = keys["geometry.pillar_radius"]
        calls.append(_unseparated(r, keys["geometry.pillar_height"] / r, keys["geometry.spacing"] / r))
        return calls[-1]

    coarse = [_unseparated(r, h, s) for r in (0.025, 0.05, 0.1) for h in (0.5, 1.0, 2.0) for s in (1.0, 2.8, 8.0)]
    solved = solve_verified(coarse, 0.01, bounds, "min-strain", tissue="neural", evaluate=evaluate)
    assert solved.converged and 1 <= len(solved.rounds) == len(calls) <= 6
    assert (solved.design.r, solved.design.h_over_r, solved.design.s_over_r) == pytest.approx((0.05, 1.2, 3.0), rel=0.1)
    assert solved.point["stretch_preload"] - 1 == pytest.approx(0.1, rel=0.02)


def test_design_solve_command_on_a_map_where_no_run_separated(tmp_path, capsys):
    """``ngrve design solve --objective min-strain --no-verify`` on a map folder of the analytic
    unseparated tissue: the printed design is the known optimum, with its strain at the preload
    and no pull-off; the default objective on the same map is one line naming --map."""
    import dataclasses
    import json

    from ngrve.cli import main
    from ngrve.design.maps import MapSpec

    pts = [_unseparated(r, h, s) for r in np.geomspace(0.025, 0.1, 6) for h in np.geomspace(0.5, 2.0, 6)
           for s in np.geomspace(1.0, 8.0, 6)]
    (tmp_path / "map.json").write_text(json.dumps({"points": pts}).replace("NaN", "null"))
    (tmp_path / "spec.json").write_text(json.dumps(dataclasses.asdict(MapSpec())))
    assert main(["design", "solve", "--map", str(tmp_path), "--E", "0.01", "--objective", "min-strain",
                 "--no-verify"]) == 0
    out = capsys.readouterr().out
    assert "min-strain, strain at the preload <= inf" in out and "pull-off stress not known" in out
    radius = float(out.split("pillar_radius")[1].split()[0])
    assert "cohesive.work = 0.0003" in out and "material.tissue = \"none\"" in out
    assert radius == pytest.approx(0.05, rel=0.03)
    assert main(["design", "solve", "--map", str(tmp_path), "--E", "0.01", "--no-verify"]) != 0
    err = capsys.readouterr().err
    assert "--map" in err and "that separated, got 0" in err and len(err.strip().splitlines()) == 1


@pytest.mark.xdist_group("design-runs")
def test_backing_contact_of_table2_configurations_7_and_9():
    """The paper's Table 2 configuration 7 (s = 0.512 mm, h = 0.035 mm; its Sec. 3.3: the
    substrate touches the backing) against 9 (h = 0.140 mm), under the paper's preload per pillar
    (1.2e-4 N), on the axisymmetric cell at its default mesh: at the preload 14.0% of the cell
    touches the backing in 7 (of 18.3% in contact), none in 9 (its contact, the pillar top and
    rim, is 4.3% of the cell). (The design maps hold the nominal pressure instead: 73% in 7.)"""
    from ngrve.simulate import simulate

    area = {}
    for h in (0.035, 0.140):
        c = load_config(None, ["geometry.cell=axisym", "geometry.spacing=0.512", f"geometry.pillar_height={h}"])
        s = simulate(c, "").summary()
        area[h] = (s["backing_contact_area_preload"] / c.geometry.cell_area,
                   s["contact_area_preload"] / c.geometry.cell_area)
    backing7, contact7 = area[0.035]
    backing9, contact9 = area[0.140]
    assert 0.1 < backing7 < contact7 < 1
    assert backing9 == 0.0 and 0.03 < contact9 < 0.06
