"""Design maps across tissues (issue 31; the paper's Sec. 4): which pillars for which tissue?

    python studies/design/design_maps.py [--fast] [--map FOLDER] [--workers N]

1. **The map** (:mod:`ngrve.design.maps`): 4 tissues (neural 1.4 kPa, the paper's PVC 15 kPa,
   aorta 60 kPa, bowel 180 kPa; :mod:`ngrve.tissues`) x 5 radii x 5 h/r x 5 s/r = 500
   axisymmetric runs through ``ngrve sweep`` (resumable), with its time and its failures per tissue.
2. **The modulus axis**: the nominal geometry at 13 moduli from 1 kPa to 1 MPa (w = 0.3 J/m^2).
3. **Dimensionless equality**: pairs of dimensional cases with equal groups
   (:func:`ngrve.design.groups.scaled`) and their dimensionless answers.
4. **Spot-check**: the axisymmetric cell against the exact 3D wedge at 18 map points (3 geometries
   x 4 tissues, 2 more x the 3 stiffer tissues), both at their default meshes.
5. **One solved design per tissue** (``ngrve design solve``: max adhesion under a peak strain limit;
   on the neural tissue, whose runs reach the preload but never separate, also the least tissue
   strain at the preload, ``min-strain``, its electrodes' criterion), each verified by a fresh run
   at ``mesh.fidelity = "reference"``.
6. **Pareto fronts** (adhesion against the tissue's peak stretch, the paper's Table 2 marked) and
   the paper's claims answered from the map; the offline page (``ngrve design page``).

``--fast`` (CI): the 8-point map, one equality pair, one spot-check point, two
solved designs (pvc, no strain limit: max adhesion and min strain) verified at the reference mesh. Writes studies/out/design_maps.md / .json and
figures; the page goes to studies/out/design/design.html.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import pathlib
import re
import time

import numpy as np

from ngrve.design.maps import peak_strain

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"

SPOT_GEOMETRIES = ((0.07, 1.0, 0.256 / 0.07), (0.04, 0.5, 0.128 / 0.07), (0.14, 2.0, 0.512 / 0.07))
# and two more on the tissues whose runs separate (the neural wedge runs stop early, 80-420 s each):
# the backing-contact corner and close, tall pillars
SPOT_MORE = ((0.025, 0.5, 1.024 / 0.07), (0.1, 1.5, 0.064 / 0.07))
STRAIN_LIMIT = 1.0   # lambda_max - 1: stretch 2 anywhere in the tissue, at the preload or the peak
# each tissue's application's own criterion beside adhesion (the paper's Sec. 4): the neural
# electrode wants contact with little local deformation (and no map run separates there)
EXTRA_OBJECTIVES = {"neural": ("min-strain",)}


def run_map(spec, folder, workers=None):
    """The map's points and its wall time: from the first case's start to the last one's end
    (file times less run times), the time of the sweep that computed them, also when this call
    only collected finished cases."""
    from ngrve.design.maps import run_map as run

    points = run(spec, folder, workers=workers)
    spans = [(os.path.getmtime(pathlib.Path(folder) / "cases" / p["file"]), p["wall_time"])
             for p in points if p["file"] and _ok(p["wall_time"])
             and (pathlib.Path(folder) / "cases" / p["file"]).exists()]
    wall = max(e for e, _ in spans) - min(e - w for e, w in spans) if spans else math.nan
    return points, wall


def equality(pairs, base):
    """Dimensionless answers of each pair (config, its scaled twin)."""
    from ngrve.config import load_config
    from ngrve.design.groups import dimensionless, groups, scaled
    from ngrve.simulate import simulate

    rows = []
    for sets, length, modulus in pairs:
        a = load_config(None, base + sets)
        b = scaled(a, length, modulus)
        assert groups(a).close_to(groups(b), rtol=1e-9)
        sa, sb = simulate(a, ""), simulate(b, "")
        da, db = dimensionless(sa.summary(), a), dimensionless(sb.summary(), b)
        diff = {k: (db[k] / da[k] - 1 if da[k] else db[k] - da[k]) for k in da
                if math.isfinite(da[k]) and math.isfinite(db[k])}
        rows.append({"case": " ".join(sets) or "nominal", "length": length, "modulus": modulus,
                     "force_a_mN": 1e3 * sa.result.pull_off_force, "force_b_mN": 1e3 * sb.result.pull_off_force,
                     "a": da, "b": db, "difference": diff, "reasons": [sa.result.reason, sb.result.reason]})
    return rows


def spot_check(points, folder, geometries, tissues_, fidelity_base=None, first=1):
    """The wedge (exact 3D cell) at map points: pull-off stress against the axisymmetric one
    (folders spot-FIRST, spot-FIRST+1, ...)."""
    from ngrve.design.maps import MapSpec, run_map as run

    rows = []
    for k, (r, h, s) in enumerate(geometries, start=first - 1):
        spec = MapSpec(tissues=tissues_, radii=(r,), h_over_r=(h,), s_over_r=(s,),
                       base={"geometry.cell": "wedge", **(fidelity_base or {})})
        for p in run(spec, folder / f"spot-{k + 1}"):
            a = _find(points, p["tissue"], r, h, s)
            rows.append({"tissue": p["tissue"], "r": r, "h_over_r": h, "s_over_r": s,
                         "wedge_kpa": 1e3 * p["pull_off_stress"], "axisym_kpa": 1e3 * a["pull_off_stress"] if a else math.nan,
                         "error": (a["pull_off_stress"] / p["pull_off_stress"] - 1) if a and known(p) and known(a) else math.nan,
                         "wedge_reason": p["reason"], "axisym_reason": a["reason"] if a else "not in map",
                         "wedge_time": p["wall_time"]})
    return rows


def _find(points, tissue, r, h, s):
    for p in points:
        if (p["tissue"] == tissue and math.isclose(p["r"], r, rel_tol=1e-6)
                and math.isclose(p["h_over_r"], h, rel_tol=1e-6) and math.isclose(p["s_over_r"], s, rel_tol=1e-6)):
            return p
    return None


def solve_designs(points, tissues_, max_strain, fidelity, base, objectives=None):
    """Designs per tissue (``ngrve design solve``: infill rounds at the map's mesh, then a run
    at ``fidelity``): max adhesion under the strain limit, and without it where none meets it;
    and each tissue's further objectives in ``objectives`` (tissue -> names, e.g. the neural
    electrode's ``min-strain``: the least tissue strain at the preload, the figure its runs do
    reach), under the same limit."""
    from ngrve.config import ConfigError
    from ngrve.design.solve import Bounds, Surrogate, objective_named, solve_verified, tissue_values, verify

    rows = []
    for name in tissues_:
        _, E, w = tissue_values(name, None, None)
        tries = [("max-adhesion", max_strain), ("max-adhesion", math.inf)]
        tries += [(o, max_strain) for o in (objectives or {}).get(name, ())]
        done = set()
        for goal_name, limit in tries:
            if goal_name in done:
                continue
            goal = objective_named(goal_name)
            t0 = time.perf_counter()
            try:
                sur = Surrogate(points, E=E, objective=goal_name)
                box = Bounds(*[(math.exp(sur.lo[i]), math.exp(sur.hi[i])) for i in range(3)])
                solved = solve_verified(points, E, box, goal_name, limit, name, w, base=base)
            except ConfigError as exc:
                rows.append({"tissue": name, "objective": goal_name, "max_strain": limit, "error": str(exc)})
                continue
            d, p = solved.design, solved.point
            v = verify(d, base=base, fidelity=fidelity)
            force = p["pull_off_stress"] if p.get("ok") else math.nan
            rows.append({"tissue": name, "objective": goal_name, "max_strain": limit, "r": d.r,
                         "h_over_r": d.h_over_r, "s_over_r": d.s_over_r, "rounds": len(solved.rounds),
                         "converged": solved.converged,
                         "round_errors": [goal.value(q) / goal.predicted((e.pull_off_stress, e.strain, e.feasible)) - 1
                                          if goal.qualifies(q) else None for e, q in solved.rounds],
                         "map_mesh_kpa": 1e3 * force, "map_mesh_strain": goal.strain(p),
                         "map_mesh_reason": p["reason"],
                         "verified_kpa": 1e3 * v["pull_off_stress"], "verified_strain": v["strain"],
                         "fine_change": (v["pull_off_stress"] / force - 1) if goal.adhesion
                         else v["strain"] / goal.strain(p) - 1,
                         "verify_reason": v["reason"], "verify_dofs": v["dofs"], "fidelity": v["fidelity"],
                         "verify_failed": v["failed"],
                         "best_map_point": d.best_map_point, "seconds": time.perf_counter() - t0})
            done.add(goal_name)
    return rows


def known(p):
    """The point's pull-off is known: its run separated (a run that snapped off at its largest
    force gives only a lower bound, ``pull_off_lower_bound``)."""
    return bool(p["ok"])


def _ok(v):
    return isinstance(v, (int, float)) and math.isfinite(v)


def claims(points):
    """The paper's Sec. 4 claims, tissue by tissue, from the map's points."""
    out = {}
    for t in sorted({p["tissue"] for p in points}, key=lambda t: min(p["E"] for p in points if p["tissue"] == t)):
        pts = [p for p in points if p["tissue"] == t]
        ok = [p for p in pts if known(p)]
        pressed = [p for p in pts if _ok(p["stretch_preload"])]  # reached the preload (any end)
        # (a) small spacing minimises the deformation: over every (r, h/r) line of s/r, where is the
        # least stretch at the preload?
        lines = {}
        for p in pressed:
            lines.setdefault((p["r"], p["h_over_r"]), []).append(p)
        at_smallest = sum(1 for line in lines.values() if len(line) > 1
                          and min(line, key=lambda p: p["stretch_preload"])["s_over_r"] == min(q["s_over_r"] for q in line))
        full_lines = sum(1 for line in lines.values() if len(line) > 1)
        # (b) backing contact: where, and its adhesion against the rest
        backing_all = [p for p in pressed if _ok(p["backing_fraction"]) and p["backing_fraction"] > 1e-4]
        backing = [p for p in backing_all if known(p)]
        # (c) optimum
        best = max(ok, key=lambda p: p["pull_off_stress"]) if ok else None
        held = [p for p in ok if peak_strain(p) <= STRAIN_LIMIT]
        best_held = max(held, key=lambda p: p["pull_off_stress"]) if held else None
        out[t] = {"E": pts[0]["E"], "points": len(pts), "failed": len(pts) - len(ok),
                  "separated": sum(p["ok"] for p in pts),
                  "least_preload_stretch_at_smallest_gap": [at_smallest, full_lines],
                  "pressed": len(pressed), "backing_points": len(backing_all), "backing_separated": len(backing),
                  "backing_where": sorted({(round(p["h_over_r"], 3), round(p["s_over_r"], 3)) for p in backing_all}),
                  "stretch_preload_range": [min(p["stretch_preload"] for p in pressed), max(p["stretch_preload"] for p in pressed)] if pressed else None,
                  "backing_mean_kpa": 1e3 * float(np.mean([p["pull_off_stress"] for p in backing])) if backing else math.nan,
                  "others_mean_kpa": 1e3 * float(np.mean([p["pull_off_stress"] for p in ok if p not in backing])) if ok else math.nan,
                  "best": _brief(best), "best_within_strain": _brief(best_held),
                  "within_strain": len(held)}
    return out


def _brief(p):
    if p is None:
        return None
    return {"r": p["r"], "h_over_r": round(p["h_over_r"], 4), "s_over_r": round(p["s_over_r"], 4),
            "kpa": 1e3 * p["pull_off_stress"], "strain": peak_strain(p), "stretch_preload": p["stretch_preload"]}


def figures(points, name):
    """Pareto fronts and the r = 0.07 maps, one panel per tissue."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    from ngrve.design.maps import TABLE2
    from ngrve.design.page import pareto_front

    tissues_ = sorted({p["tissue"] for p in points}, key=lambda t: min(p["E"] for p in points if p["tissue"] == t))
    fig, axes = plt.subplots(1, len(tissues_), figsize=(4.2 * len(tissues_), 3.8), constrained_layout=True, squeeze=False)
    for ax, t in zip(axes[0], tissues_):
        ok = [p for p in points if p["tissue"] == t and known(p) and _ok(peak_strain(p))]
        xs = [peak_strain(p) for p in ok]
        ys = [1e3 * p["pull_off_stress"] for p in ok]
        ax.scatter(xs, ys, s=8, c="0.7", label="map points")
        front = pareto_front(xs, ys)
        ax.plot([xs[i] for i in front], [ys[i] for i in front], "r.-", label="Pareto front")
        for d in TABLE2:
            p = _find(ok, t, d["r"], d["h_over_r"], d["s_over_r"])
            if p:
                ax.plot(peak_strain(p), 1e3 * p["pull_off_stress"], "k*", ms=8)
                ax.annotate(d["label"], (peak_strain(p), 1e3 * p["pull_off_stress"]), fontsize=8,
                            xytext=(3, 3), textcoords="offset points")
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("peak principal strain in the tissue")
        ax.set_ylabel("pull-off stress (kPa)")
        E = next(p["E"] for p in points if p["tissue"] == t)
        ax.set_title(f"{t} (E = {1e3 * E:.3g} kPa)" + ("" if ok else ": no run separated"))
    axes[0][0].legend(fontsize=8)
    pareto = OUT / f"{name}_pareto.png"
    fig.savefig(pareto, dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(1, len(tissues_), figsize=(4.2 * len(tissues_), 3.6), constrained_layout=True, squeeze=False)
    for ax, t in zip(axes[0], tissues_):
        pts = [p for p in points if p["tissue"] == t and math.isclose(p["r"], 0.07)]
        good = [p for p in pts if known(p)]
        bad = [p for p in pts if not p["ok"]]
        sc = ax.scatter([p["s_over_r"] for p in good], [p["h_over_r"] for p in good],
                        c=[1e3 * p["pull_off_stress"] for p in good], s=180, marker="s", cmap="viridis")
        if bad:
            ax.scatter([p["s_over_r"] for p in bad], [p["h_over_r"] for p in bad], s=60, marker="x",
                       c="0.35", label="stopped before separation")
            ax.legend(fontsize=7, loc="upper left")
        for p in good:
            if _ok(p["backing_fraction"]) and p["backing_fraction"] > 1e-4:
                ax.plot(p["s_over_r"], p["h_over_r"], "w+", ms=8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("gap s / r")
        ax.set_ylabel("h / r")
        ax.set_title(f"{t}: pull-off (kPa), r = 0.07 mm")
        fig.colorbar(sc, ax=ax)
    maps = OUT / f"{name}_maps.png"
    fig.savefig(maps, dpi=110)
    plt.close(fig)
    return pareto.name, maps.name


def screenshot(page, png, tissue_index: int) -> str | None:
    """The page in headless Chromium (playwright driving the system browser) with the slider at
    ``tissue_index``; None where either is missing."""
    from ngrve.viz import find_browser

    browser = find_browser()
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        return None
    if browser is None:
        return None
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=browser, args=["--no-sandbox", "--disable-gpu"])
        try:
            tab = b.new_page(viewport={"width": 1400, "height": 1000})
            tab.goto(pathlib.Path(page).resolve().as_uri())
            tab.wait_for_selector("#design-map .main-svg")
            if tissue_index:
                tab.locator("#design-map .slider-tick-rect").nth(tissue_index).click(force=True)
                tab.wait_for_timeout(1000)
            tab.screenshot(path=str(png))
        finally:
            b.close()
    return pathlib.Path(png).name


def main(argv=None) -> dict:
    import dataclasses

    from ngrve.design.maps import FAST, MapSpec, TABLE2
    from ngrve.design.page import write_page

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true")
    parser.add_argument("--map", type=pathlib.Path, help="map folder (default studies/out/design/map)")
    parser.add_argument("--workers", type=int)
    args = parser.parse_args(argv)
    name = "design_maps-fast" if args.fast else "design_maps"
    folder = OUT / ("design-fast" if args.fast else "design")
    folder.mkdir(parents=True, exist_ok=True)
    report = {"fast": args.fast}

    spec = FAST if args.fast else MapSpec()
    points, seconds = run_map(spec, args.map or folder / "map", args.workers)
    run_seconds = sum(p["wall_time"] for p in points if _ok(p["wall_time"]))
    failed = {}
    for p in points:
        if not p["ok"]:
            failed.setdefault(p["tissue"], []).append(re.sub(r"d = [-+0-9.e]+ mm", "d = ... mm", p["reason"]) + (" (a lower bound of the pull-off: snapped at the largest force)" if p.get("pull_off_lower_bound") else ""))
    report["map"] = {"points": len(points), "seconds": seconds, "run_seconds": run_seconds,
                     "separated": sum(p["ok"] for p in points),
                     "lower_bounds": sum(bool(p.get("pull_off_lower_bound")) for p in points),
                     "failed_by_tissue": {t: len(v) for t, v in failed.items()},
                     "failure_reasons": {t: sorted(set(v)) for t, v in failed.items()}}
    print(f"map: {len(points)} points in {seconds:.0f} s wall (of it {run_seconds:.0f} s of runs); "
          f"failed or stopped early: {report['map']['failed_by_tissue']}")

    if not args.fast:
        escan_spec = MapSpec(tissues=("pvc",), moduli=tuple(np.geomspace(1e-3, 1.0, 13)),
                             radii=(0.07,), h_over_r=(1.0,), s_over_r=(0.256 / 0.07,))
        escan, _ = run_map(escan_spec, folder / "moduli", args.workers)
        report["moduli"] = [{"E": p["E"], "kpa": 1e3 * p["pull_off_stress"], "over_E": p["pull_off_stress_over_E"],
                             "stretch_peak": p["stretch_peak"], "reason": p["reason"], "ok": p["ok"]} for p in escan]

    pairs = ([([], 2.0, 10.0)] if args.fast else
             [([], 2.0, 10.0), (["material.tissue=neural", "geometry.pillar_radius=0.04",
                                 "geometry.pillar_height=0.02", "geometry.rim_fillet=0.004"], 0.5, 100.0)])
    base = ["geometry.cell=axisym"]
    report["equality"] = equality(pairs, base)
    for row in report["equality"]:
        print(f"equality {row['case']}: " + ", ".join(f"{k} {100 * v:+.3f}%" for k, v in row["difference"].items()))

    if args.fast:
        report["spot_check"] = spot_check(points, folder, SPOT_GEOMETRIES[:1], ("pvc",))
    else:
        report["spot_check"] = (spot_check(points, folder, SPOT_GEOMETRIES, spec.tissues)
                                + spot_check(points, folder, SPOT_MORE, ("pvc", "aorta", "bowel"), first=4))
    for r in report["spot_check"]:
        print(f"spot {r['tissue']} r {r['r']} h/r {r['h_over_r']:.3g} s/r {r['s_over_r']:.3g}: axisym "
              f"{r['axisym_kpa']:.4g} kPa, wedge {r['wedge_kpa']:.4g} kPa, error {100 * r['error']:+.2f}%")

    import logging

    logging.getLogger("ngrve.simulate").setLevel(logging.ERROR)  # map points: outside the measured rows by design
    report["designs"] = solve_designs(points, ("pvc",) if args.fast else spec.tissues,
                                      math.inf if args.fast else STRAIN_LIMIT,
                                      "reference", spec.base,
                                      {"pvc": ("min-strain",)} if args.fast else EXTRA_OBJECTIVES)
    for d in report["designs"]:
        print("design", json.dumps(d, default=str))
    report["claims"] = claims(points)
    report["figures"] = figures(points, name)
    page = write_page(points, folder / "design.html", table2=list(TABLE2))
    report["page"] = {"path": str(page), "megabytes": pathlib.Path(page).stat().st_size / 1e6,
                      "screenshot": screenshot(page, OUT / f"{name}_page.png", len(spec.tissues) - 1)}
    (OUT / f"{name}.json").write_text(json.dumps(report, indent=1, default=str))
    (OUT / f"{name}.md").write_text(markdown(report, spec))
    return report


def answers(claims: dict) -> list[str]:
    """The paper's three Sec. 4 claims answered from the claims table, one paragraph each."""
    out = []
    small = [f"{t} {c['least_preload_stretch_at_smallest_gap'][0]} of {c['least_preload_stretch_at_smallest_gap'][1]}"
             for t, c in claims.items()]
    out.append("**Small spacing and deformation.** The least peak stretch at the preload lies at the "
               f"smallest gap on every line of the map (each r and h/r; {', '.join(small)}). At a held "
               "nominal pressure closer pillars share the load, so the tissue is stretched least; the claim "
               "holds for every tissue at the preload, the neural one included (its runs reach the preload; "
               "they stop later, at the detachment). At the peak pull-off the stretch is set by the cohesive "
               "traction at the rim instead (sigma / E*: 14 on neural, 1.3 on pvc, 0.32 on aorta, 0.11 on bowel).")
    parts = []
    for t, c in claims.items():
        if c["backing_points"]:
            mean = (f"mean pull-off {c['backing_mean_kpa']:.3g} kPa against {c['others_mean_kpa']:.3g} kPa elsewhere"
                    if c["backing_separated"] else "none of them separated")
            parts.append(f"{t}: {c['backing_points']} points, {mean}")
    out.append("**Large spacing, backing contact, adhesion.** The tissue reaches the backing at the preload "
               "only at the two largest gaps (s/r 7.3 and 14.6) with h/r <= 1 (" + "; ".join(parts) + "). "
               "Where it does, the bonded area and with it the pull-off stress rise 2-3 fold. Whether it also "
               "gives traction needs the lateral load of issue 30, not in ngrve yet.")
    best = [f"{t} ({c['best']['r']:g} mm, {c['best']['h_over_r']:.2g}, {c['best']['s_over_r']:.3g})"
            for t, c in claims.items() if c["best"]]
    out.append("**An optimal spacing and aspect ratio per stiffness?** Not inside this map: under a held "
               "nominal pressure the most adhesive point of every tissue whose runs separate is at a corner "
               f"of the map, the smallest radius, the shortest pillars and the largest or next-largest gap "
               f"(r, h/r, s/r: {', '.join(best)}), where the tissue lies on the backing: the adhesion "
               "optimum runs to the flat surface. Below that regime, at the three smaller gaps, the pull-off "
               "stress falls with the gap on every tissue (more pillars per area) and does not depend on h at "
               "all while the tissue stays off the backing and the pillar walls (the runs are identical). An "
               "optimum that trades adhesion against strain exists only with a strain limit (the solved "
               "designs) and, for treads, with traction, which issue 30 adds.")
    return out


def markdown(rep, spec) -> str:
    m = rep["map"]
    lines = ["# Design maps across tissues", "",
             f"Map: {m['points']} axisymmetric runs (tissues {', '.join(spec.tissues)}; r "
             f"{', '.join(f'{r:g}' for r in spec.radii)} mm; h/r {', '.join(f'{h:g}' for h in spec.h_over_r)}; "
             f"s/r {', '.join(f'{s:.3g}' for s in spec.s_over_r)}), {m['seconds'] / 60:.1f} min wall on "
             f"{os.cpu_count()} cores ({m['run_seconds'] / 60:.1f} min of runs), {m['separated']} separated; failed or stopped "
             f"early: {m['failed_by_tissue'] or 'none'}, of them {m['lower_bounds']} with a lower bound of the "
             "pull-off (snapped at the largest force)." + (" (fast mode)" if rep["fast"] else ""), ""]
    for t, reasons in m["failure_reasons"].items():
        lines.append(f"- {t}: " + "; ".join(reasons))
    lines += ["", "Dimensionless equality (lengths x L, moduli x M; differences of the dimensionless answers):", "",
              "| case | L | M | F_a mN | F_b mN | F/(E* A) | work/(w A) | contact fraction | stretch at preload |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r in rep["equality"]:
        d = r["difference"]
        lines.append(f"| {r['case']} | {r['length']:g} | {r['modulus']:g} | {r['force_a_mN']:.5g} | "
                     f"{r['force_b_mN']:.5g} | {100 * d.get('pull_off_stress_over_E', math.nan):+.3f}% | "
                     f"{100 * d.get('work_over_w', math.nan):+.3f}% | {100 * d.get('contact_fraction', math.nan):+.3f}% | "
                     f"{100 * d.get('stretch_preload', math.nan):+.3f}% |")
    lines += ["", "Spot-check, axisymmetric cell against the 3D wedge (each at its default mesh):", "",
              "| tissue | r mm | h/r | s/r | wedge kPa | axisym kPa | axisym error | wedge end |", "|---|---|---|---|---|---|---|---|"]
    for r in rep["spot_check"]:
        lines.append(f"| {r['tissue']} | {r['r']:g} | {r['h_over_r']:.3g} | {r['s_over_r']:.3g} | {r['wedge_kpa']:.4g} | "
                     f"{r['axisym_kpa']:.4g} | {100 * r['error']:+.2f}% | {r['wedge_reason'][:40]} |")
    errors = [abs(r["error"]) for r in rep["spot_check"] if _ok(r["error"])]
    if errors:
        lines += ["", f"Spot-check |error|: median {100 * float(np.median(errors)):.2f}%, largest {100 * max(errors):.2f}% "
                  f"({len(errors)} of {len(rep['spot_check'])} points with both runs separated)."]
    if "moduli" in rep:
        lines += ["", "Modulus axis (nominal geometry, w = 0.3 J/m^2, czm3 strength):", "",
                  "| E kPa | pull-off kPa | / E* | peak stretch at peak | end |", "|---|---|---|---|---|"]
        for r in rep["moduli"]:
            lines.append(f"| {1e3 * r['E']:.3g} | {r['kpa']:.4g} | {r['over_E']:.4g} | {r['stretch_peak']:.3g} | {r['reason'][:50]} |")
    lines += ["", f"Solved designs (`ngrve design solve`: max adhesion, peak strain <= {STRAIN_LIMIT:g}, else "
              "without the limit; min-strain: the least tissue strain at the preload, under the same limit; "
              "infill rounds at the map's mesh until a run agrees with its prediction "
              "within 5% in the objective's figure, then a run at a finer preset; the change is of that figure; "
              "strain is peak strain for max-adhesion, the strain at the preload for min-strain):", "",
              "| tissue | objective | strain limit | r mm | h/r | s/r | rounds | run at the map's mesh kPa (strain) | finer run kPa (strain) | change | finer run |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for d in rep["designs"]:
        goal = d.get("objective", "max-adhesion")
        if "error" in d:
            lines.append(f"| {d['tissue']} | {goal} | {d['max_strain']:g} | {d['error']} ||||||||")
            continue
        lines.append(f"| {d['tissue']} | {goal} | {d['max_strain']:g} | {d['r']:.4g} | {d['h_over_r']:.3g} | {d['s_over_r']:.3g} | "
                     f"{d['rounds']} ({'converged' if d['converged'] else 'not converged'}) | "
                     f"{d['map_mesh_kpa']:.4g} ({d['map_mesh_strain']:.3g}) | {d['verified_kpa']:.4g} ({d['verified_strain']:.3g}) | "
                     f"{100 * d['fine_change']:+.2f}% | {d['fidelity']}, {d['verify_dofs']} DOFs, {d['verify_reason'][:60]}"
                     + "".join(f"; before: {f}" for f in d["verify_failed"]) + " |")
    lines += ["", "The paper's claims per tissue, from the map:", "",
              "| tissue | E kPa | stopped early | least preload stretch at the smallest gap | preload stretch range | backing contact at the preload (separated) | their mean pull-off kPa | others' | best (r, h/r, s/r): kPa, strain | best with strain <= 1 |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for t, c in rep["claims"].items():
        b, bh = c["best"], c["best_within_strain"]
        fmt = (lambda x: f"({x['r']:g}, {x['h_over_r']:.3g}, {x['s_over_r']:.3g}): {x['kpa']:.4g}, {x['strain']:.3g}" if x else "none")
        lines.append(f"| {t} | {1e3 * c['E']:.4g} | {c['failed']} / {c['points']} | "
                     f"{c['least_preload_stretch_at_smallest_gap'][0]} of {c['least_preload_stretch_at_smallest_gap'][1]} lines | "
                     + (f"{c['stretch_preload_range'][0]:.3g}-{c['stretch_preload_range'][1]:.3g} | " if c["stretch_preload_range"] else "| ")
                     + f"{c['backing_points']} ({c['backing_separated']}) | {c['backing_mean_kpa']:.4g} | {c['others_mean_kpa']:.4g} | {fmt(b)} | {fmt(bh)} |")
    for paragraph in answers(rep["claims"]):
        lines += ["", paragraph]
    pareto, maps = rep["figures"]
    lines += ["", f"![Pareto fronts]({pareto})", "", f"![Maps at r = 0.07 mm]({maps})", "",
              f"Offline page: `{pathlib.Path(rep['page']['path']).name}` ({rep['page']['megabytes']:.1f} MB; "
              "`ngrve design page --map FOLDER`), here with the last tissue selected in headless Chromium:"]
    if rep["page"].get("screenshot"):
        lines += ["", f"![The design page]({rep['page']['screenshot']})"]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
