"""Traction of the paper's pillared treads (issue 30; the paper's Sec. 4 and Fig. 10): static and
sliding traction, the apparent friction coefficient and their split, against spacing and height.

    python studies/traction/traction.py [--fast] [--mesh N] [--workers N] [--runs FOLDER]
                                        [--mesh-series 2,3,4.5]

Every case is the periodic one-pillar cell (3D, hexagonal, no mirror plane: it may move
sideways), pressed to the preload P (N per pillar), then moved sideways along a1
(``loading.shear_direction = 0``) with the normal grip held (``loading.normal_control =
"displacement"``). Three grids, through ``ngrve sweep`` (one history file per run under
studies/out/traction/, resumable: finished runs are not run again), over the 9 Table 2
geometries (s = 0.128, 0.256, 0.512 mm edge to edge x h/2r = 0.25, 0.5, 1):

- **treads** (the capsule on bowel: traction with little adhesion): no adhesion
  (``cohesive.activation = "none"``), friction mu = 0 (the traction is then interlocking
  alone) and 0.3, preloads 6e-5 and 1.2e-4 N per pillar (half the paper's, and the paper's),
  travel TRAVEL, past the onset of gross sliding (the spacings whose cases at the paper's
  preload with friction do not slide within it run again with LONG_TRAVEL);
- **adhesive** (the three spacings at h/2r = 0.5): the paper's czm3 law (bonding on contact),
  mu = 0.3, the paper's preload,
  travel ADHESIVE_TRAVEL, then pulled off from the sheared state (``after_shear = "pull"``);
- **control**: the same, pulled off without shear (``shear_travel = 0``): adhesion after shear
  against adhesion without it.

Per case (:func:`ngrve.solve.shear.traction_summary`): the static traction (the peak F_t before
gross sliding, where at least 99% of the contact slips) and the sliding traction (the mean
over the sliding steps), per pillar and per unit area (F_t / A_cell, kPa), and F_t / F_n;
the split of F_t at the static peak into friction on the contact, normal pressure on the side
walls and rims (interlocking) and cohesive shear of the bonded area (``traction_friction``,
``traction_contact``, ``traction_cohesive``: they sum to F_t within round-off, checked); the
bulge, the depth -z_min the substrate reaches between the pillars at the preload, per height h
(1 = it touches the backing layer); and the pull-off after shear over the pull-off without it.
A bonded pillar does not slide within ADHESIVE_TRAVEL: its "static traction" is the F_t at the
end of the travel, and is marked so.

The rim is rounded with FILLET = 20 um (r / 3.5), not the default 7 um: at 3 el/r (rim
elements of 23 um) the unbonded substrate sliding over the 7 um fillet stalled Newton at the
onset of gross sliding (configuration 1, P = 0.06 mN, mu = 0.3: "steps collapsed at travel
0.0385 mm (stalled)", the same with ``friction_stiffness`` = K or without line search), and
the frictionless one failed in compression (line search, d = -0.008 mm); with 20 um both run
through (a contact that converges at a corner is issue 32).

``--mesh-series``: configuration 5 of the treads grid at the paper's preload and mu = 0.3 at
the listed elements per pillar radius, with the Richardson estimate of the static traction and
its error bar (:func:`ngrve.estimate.richardson`: three levels of one ratio, e.g. 2,3,4.5).
``--fast`` (CI): configuration 5 at 2 el/r, the treads at half the paper's preload (their
gross sliding starts near 0.026 mm) moved 0.035 mm, the adhesive one at the paper's 0.01 mm. The run files are
kept. Writes studies/out/traction.md, .json and traction.png (``--fast``: traction_fast.*).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import pathlib
import statistics
import time

import numpy as np

from geometry.lattice import TABLE2_GAPS, TABLE2_HEIGHTS, TABLE2_RADIUS, table2_configuration
from ngrve.estimate import richardson
from ngrve.io.results import open_history
from ngrve.sweep import sweep

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"
RUNS = OUT / "traction"
SPACINGS, HEIGHTS, RADIUS = TABLE2_GAPS, TABLE2_HEIGHTS, TABLE2_RADIUS  # the paper's Table 2
PRELOADS = (6e-5, 1.2e-4)        # N per pillar: half the paper's, and the paper's
FRICTIONS = (0.0, 0.3)
TRAVEL = 0.06                    # mm: past the onset of gross sliding of the unbonded treads (0.035-0.04)
LONG_TRAVEL = 0.1                # mm: the paper's preload at mu = 0.3 slides later (past 0.06)
ADHESIVE_TRAVEL = 0.05           # mm: a bonded pillar still sticks here (the layer shears)
MESH = 3                         # elements along the pillar radius
FILLET = 0.02                    # mm, rim radius (the default 7 um stalls at gross sliding: see below)
SPLIT = ("traction_friction", "traction_contact", "traction_cohesive")


configuration = table2_configuration  # the paper's numbering of Table 2, 1-9


def study_toml(spacings, heights, preloads, frictions, meshes, travel: float,
               adhesive: bool) -> str:
    """The sweep of one grid (module docstring); ``travel`` 0 is the control without shear."""
    cohesive = ['preset = "czm3"'] if adhesive else ['preset = "czm3"', 'activation = "none"']
    return "\n".join([
        "[base.geometry]", 'cell = "periodic"', f"rim_fillet = {FILLET!r}",
        "[base.cohesive]", *cohesive,
        "[base.loading]", f"shear_travel = {travel!r}",
        f'after_shear = "{"pull" if adhesive else "stop"}"',
        "[base.mesh]", 'fidelity = "custom"',
        "[base.solver]", "threads = 1",
        "[base.output]", "snapshot_every = 0",
        "[vary]",
        f'"geometry.spacing" = {list(spacings)}',
        f'"geometry.pillar_height" = {list(heights)}',
        f'"loading.preload" = {list(preloads)}',
        f'"cohesive.friction" = {list(frictions)}',
        f'"mesh.elements_per_radius" = {list(meshes)}', ""])


def run_grid(name: str, toml: str, workers: int | None, runs: pathlib.Path) -> list[dict]:
    """Sweep one grid into runs/name; the index rows with each finished run's figures."""
    folder = runs / name
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "study.toml").write_text(toml)
    rows = []
    for row in sweep(folder / "study.toml", folder, workers=workers):
        path = folder / row["file"]
        if row["status"] != "failed" and path.exists():
            row |= figures_of(open_history(path))
        rows.append(row)
    return rows


def figures_of(h) -> dict:
    """The traction figures of one history (module docstring)."""
    c, H = h.config, h.history
    area = c.geometry.cell_area
    phase = np.asarray(H["phase"])
    shear = np.nonzero(phase == "shear")[0]
    out = {"cell_area": area, "reason": h.summary.get("reason", ""),
           "pull_off_force": float(h.summary.get("pull_off_force", math.nan) or math.nan),
           "wall": float(h.summary.get("wall_time_total", math.nan) or math.nan),
           "dofs": int(h.summary.get("dofs", 0) or 0)}
    compress = np.nonzero(phase == "compress")[0]
    if len(compress):
        last = compress[-1]
        out["preload_force"] = float(-H["force"][last])
        out["bulge"] = float(-H["lowest_z"][last] / c.geometry.pillar_height) \
            if c.geometry.pillar_height > 0 else math.nan
        out["contact_preload"] = float(H["contact_area"][last])
    if not len(shear):
        return out
    ft = H["tangential_force"][shear]
    out["split_residual"] = float(max(abs(sum(H[k][i] for k in SPLIT) - H["tangential_force"][i])
                                      for i in shear))
    for key in ("static_traction", "static_traction_travel", "static_friction_coefficient",
                "sliding_onset_travel", "sliding_traction", "sliding_friction_coefficient"):
        value = h.summary.get(key, math.nan)
        out[key] = float(value) if value != "" else math.nan
    peak = shear[int(np.argmin(abs(H["travel"][shear] - out["static_traction_travel"])))] \
        if math.isfinite(out["static_traction_travel"]) else shear[int(np.argmax(ft))]
    total = H["tangential_force"][peak]
    for k in SPLIT:
        out[f"{k}_share"] = float(H[k][peak] / total) if total else math.nan
    steady = [i for i in shear if H["travel"][i] >= out.get("sliding_onset_travel", math.inf)]
    for k in SPLIT:
        out[f"sliding_{k}_share"] = (float(np.mean([H[k][i] / H["tangential_force"][i] for i in steady]))
                                     if steady else math.nan)
    # the friction part over the normal force while sliding: mu where all of the contact is flat
    out["sliding_friction_part"] = (float(np.mean([H["traction_friction"][i] / -H["force"][i] for i in steady]))
                                    if steady else math.nan)
    out["bonded_after_shear"] = float(H["bonded_area"][shear[-1]])
    out["damaged_after_shear"] = float(H["damaged_area"][shear[-1]])
    return out


def summarise(shear_rows: list[dict], control: list[dict], grid: str) -> list[dict]:
    """One row per case of a shear grid, with the control's pull-off of the same cell."""
    without = {(float(r["geometry.spacing"]), float(r["geometry.pillar_height"]),
                float(r["loading.preload"])): r.get("pull_off_force", math.nan) for r in control}
    out = []
    for r in shear_rows:
        s, h, P = (float(r["geometry.spacing"]), float(r["geometry.pillar_height"]),
                   float(r["loading.preload"]))
        row = {"grid": grid, "config": configuration(s, h), "spacing": s, "h_over_2r": h / (2 * RADIUS),
               "preload": P, "mu": float(r["cohesive.friction"]), **{k: v for k, v in r.items()
                                                                   if not k.startswith(("geometry.", "loading.", "cohesive.", "mesh."))}}
        area = r.get("cell_area", math.nan)
        for key in ("static_traction", "sliding_traction"):
            row[f"{key}_per_area"] = r.get(key, math.nan) / area if area else math.nan  # MPa
        F0 = without.get((s, h, P), math.nan)
        row["pull_off_without_shear"] = F0
        row["pull_off_ratio"] = r.get("pull_off_force", math.nan) / F0 if F0 else math.nan
        out.append(row)
    return out


def _f(x, scale=1.0, fmt=".3f"):
    return format(scale * x, fmt) if isinstance(x, (int, float)) and math.isfinite(x) else "-"


def table(rows: list[dict]) -> str:
    lines = ["| grid | config | s (mm) | h/2r | P (mN) | mu | static F_t (mN) | static (kPa) | F_t/F_n static "
             "| sliding (kPa) | F_t/F_n sliding | split at peak: friction / interlocking / cohesive (%) "
             "| bulge -z_min/h | pull-off after / without shear | end |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (r["grid"] != "treads", r["mu"], r["preload"], r["config"])):
        split = " / ".join(_f(r.get(f"{k}_share", math.nan), 100, ".0f") for k in SPLIT)
        lines.append(
            f"| {r['grid']} | {r['config']} | {r['spacing']:g} | {r['h_over_2r']:g} | {1e3 * r['preload']:g} | {r['mu']:g} | "
            f"{_f(r.get('static_traction', math.nan), 1e3, '.4f')} | {_f(r['static_traction_per_area'], 1e3)} | "
            f"{_f(r.get('static_friction_coefficient', math.nan))} | {_f(r['sliding_traction_per_area'], 1e3)} | "
            f"{_f(r.get('sliding_friction_coefficient', math.nan))} | {split} | {_f(r.get('bulge', math.nan), 1, '.2f')} | "
            f"{_f(r['pull_off_ratio'])} | {r.get('reason', r.get('status'))} |")
    return "\n".join(lines)


def answer(rows: list[dict]) -> list[str]:
    """The paper's guess, from the treads table: does the traction rise where the substrate
    deforms most between the pillars (the bulge), and is there an optimal spacing per height?
    Measured by the apparent coefficient F_t / F_n at the static peak (at a held load per pillar
    the traction per area also scales with the pillar density 1 / A_cell, which says nothing of
    the mechanism), and its interlocking part F_interlocking / F_n."""
    lines = []
    for mu in sorted({r["mu"] for r in rows}):
        for P in sorted({r["preload"] for r in rows}):
            sel = [r for r in rows if r["mu"] == mu and r["preload"] == P
                   and math.isfinite(r.get("static_friction_coefficient", math.nan))
                   and math.isfinite(r.get("bulge", math.nan))]
            if len(sel) < 3:
                continue
            x = np.array([r["bulge"] for r in sel])
            y = np.array([r["static_friction_coefficient"] for r in sel])
            inter = np.array([r.get("traction_contact_share", math.nan) * r["static_friction_coefficient"]
                              for r in sel])
            rho = float(np.corrcoef(x, y)[0, 1]) if np.std(x) > 0 and np.std(y) > 0 else math.nan
            rho_i = (float(np.corrcoef(x, inter)[0, 1])
                     if np.std(x) > 0 and np.all(np.isfinite(inter)) and np.std(inter) > 0 else math.nan)
            best = max(sel, key=lambda r: r["static_friction_coefficient"])
            per_height = []
            for h in sorted({r["h_over_2r"] for r in sel}):
                col = sorted((r for r in sel if r["h_over_2r"] == h), key=lambda r: r["spacing"])
                top = max(col, key=lambda r: r["static_friction_coefficient"])
                inside = 0 < col.index(top) < len(col) - 1
                per_height.append(f"h/2r = {h:g}: s = {top['spacing']:g} mm "
                                  f"({'inside the range' if inside else 'at its end'})")
            lines.append(
                f"- mu = {mu:g}, P = {1e3 * P:g} mN per pillar: static F_t / F_n "
                f"{y.min():.3f}-{y.max():.3f} (the interlocking part {np.nanmin(inter):+.3f} to "
                f"{np.nanmax(inter):+.3f}), its correlation with the bulge r = {rho:+.2f} (the "
                f"interlocking part's r = {rho_i:+.2f}); the largest at configuration {best['config']} "
                f"(s = {best['spacing']:g} mm, h/2r = {best['h_over_2r']:g}: {best['static_friction_coefficient']:.3f}); "
                "the best spacing per height: " + "; ".join(per_height))
    return lines


def verdict(rows: list[dict]) -> str:
    """The answer to the paper's guess in one paragraph, from the figures of the table."""
    treads = [r for r in rows if r["grid"] == "treads" and math.isfinite(r.get("static_friction_coefficient", math.nan))]
    bonded = [r for r in rows if r["grid"] == "adhesive"]
    if not treads:
        return ""

    def span(values, fmt=".3f"):
        values = [v for v in values if math.isfinite(v)]
        return f"{min(values):{fmt}}-{max(values):{fmt}}" if values else "-"

    parts = []
    dry = [r for r in treads if r["mu"] == 0]
    if dry:
        parts.append(f"Without friction (mu = 0) the treads resist with interlocking alone: F_t / F_n = "
                     f"{span([r['static_friction_coefficient'] for r in dry])}.")
    for P in sorted({r["preload"] for r in treads if r["mu"] > 0}):
        wet = [r for r in treads if r["mu"] > 0 and r["preload"] == P]
        backing = [r for r in wet if r.get("bulge", 0) >= 0.99]
        free = [r for r in wet if r.get("bulge", 0) < 0.99]
        line = (f"With mu = {wet[0]['mu']:g} at P = {1e3 * P:g} mN per pillar, static F_t / F_n = "
                f"{span([r['static_friction_coefficient'] for r in wet])}, of which the interlocking "
                f"(pressure on the rims and side walls) is {span([100 * r['traction_contact_share'] for r in wet], '.0f')}% "
                f"and friction on the contact the rest")
        if backing and free:
            line += (f"; where the substrate reaches the backing layer (configurations "
                     f"{', '.join(str(r['config']) for r in backing)}) F_t / F_n is "
                     f"{span([r['static_friction_coefficient'] for r in backing])} against "
                     f"{span([r['static_friction_coefficient'] for r in free])} elsewhere")
        parts.append(line + ".")
    heights = {}
    for r in treads:
        heights.setdefault((r["spacing"], r["preload"], r["mu"]), []).append(r)
    same = sum(1 for group in heights.values()
               if len({round(r["static_friction_coefficient"], 9) for r in group if r.get("bulge", 0) < 0.99}) == 1)
    parts.append(f"The pillar height enters only through the backing layer: in {same} of {len(heights)} "
                 "spacing-load-friction groups the heights whose substrate stays off the backing give the "
                 "same traction to 9 digits.")
    wet = [r for r in treads if r["mu"] > 0]
    if wet:
        top = max(wet, key=lambda r: r["preload"])["preload"]
        best = max((r for r in wet if r["preload"] == top and r.get("bulge", 0) < 0.99),
                   key=lambda r: r["static_friction_coefficient"], default=None)
        dense = max((r for r in wet if r["preload"] == top), key=lambda r: r["static_traction_per_area"])
        parts.append(
            "So the paper's guess holds in part: the substrate deforming between the pillars does add "
            "traction, more at the larger preload, but it is the smaller part, friction on the contact "
            f"carrying {span([100 * r['traction_friction_share'] for r in wet], '.0f')}% of it; at a held "
            "load per pillar F_t / F_n is largest at the widest spacing that keeps the substrate off the "
            + (f"backing (configuration {best['config']}, {best['static_friction_coefficient']:.3f}), " if best else "backing, ")
            + "and backing contact lowers it: an optimal spacing exists only as the widest one short of "
            "backing contact. Per unit area the traction follows the pillar density 1 / A_cell "
            f"(largest at s = {dense['spacing']:g} mm: {1e3 * dense['static_traction_per_area']:.3f} kPa).")
    if bonded:
        parts.append(f"Bonded (czm3) treads do not slide within the travel: F_t / F_n = "
                     f"{span([r['static_friction_coefficient'] for r in bonded])} at its end, rising with the "
                     f"spacing, the cohesive shear {span([100 * r['traction_cohesive_share'] for r in bonded], '.0f')}% "
                     f"of it; their pull-off after the shear is {span([r['pull_off_ratio'] for r in bonded])} of "
                     "the pull-off without it.")
    return " ".join(parts)


def plot(rows: list[dict], path: pathlib.Path) -> str:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    mus, loads = sorted({r["mu"] for r in rows}), sorted({r["preload"] for r in rows})
    fig, axes = plt.subplots(2, len(mus), figsize=(4.2 * len(mus), 6.6), squeeze=False)
    for j, mu in enumerate(mus):
        ax, bx = axes[0][j], axes[1][j]
        for P, ls in zip(loads, ("--", "-")):
            for h, color in zip(sorted({r["h_over_2r"] for r in rows}), ("C0", "C1", "C2")):
                sel = sorted((r for r in rows if r["mu"] == mu and r["preload"] == P and r["h_over_2r"] == h),
                             key=lambda r: r["spacing"])
                ax.plot([r["spacing"] for r in sel], [1e3 * r["static_traction_per_area"] for r in sel],
                        ls, color=color, marker="o", label=f"h/2r = {h:g}, P = {1e3 * P:g} mN")
                bx.plot([r["spacing"] for r in sel],
                        [r.get("static_friction_coefficient", math.nan) for r in sel], ls, color=color,
                        marker="s")
        ax.set_title(f"mu = {mu:g}")
        ax.set_xlabel("spacing s (mm)")
        ax.set_ylabel("static traction per area (kPa)")
        ax.grid(alpha=0.3)
        bx.set_xlabel("spacing s (mm)")
        bx.set_ylabel("static F_t / F_n")
        if mu > 0:
            bx.axhline(mu, color="k", lw=0.8, ls=":")
        bx.grid(alpha=0.3)
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return str(path)


def mesh_series(meshes, workers, runs) -> dict:
    """Configuration 5 of the treads grid, the paper's preload, mu = 0.3, at ``meshes`` el/r:
    static and sliding traction and the Richardson estimate of the static (h ~ 1 / (el/r))."""
    rows = run_grid("mesh-series", study_toml((0.256,), (0.070,), (1.2e-4,), (0.3,), meshes, TRAVEL,
                                              adhesive=False), workers, runs)
    rows.sort(key=lambda r: float(r["mesh.elements_per_radius"]))
    n = [float(r["mesh.elements_per_radius"]) for r in rows]
    f = [r.get("static_traction", math.nan) for r in rows]
    out = {"meshes": n, "static_traction": f, "dofs": [r.get("dofs") for r in rows],
           "wall": [r.get("wall") for r in rows],
           "sliding_traction": [r.get("sliding_traction", math.nan) for r in rows]}
    out["richardson"] = dataclasses.asdict(richardson(list(zip(n, f))))
    return out


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="configuration 5, 2 el/r, short travels")
    parser.add_argument("--mesh", type=float, default=MESH, help="elements along the pillar radius")
    parser.add_argument("--workers", type=int)
    parser.add_argument("--runs", type=pathlib.Path, default=RUNS)
    parser.add_argument("--mesh-series", default="", help="el/r of one ratio for configuration 5, e.g. 2,3,4.5")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    mesh = 2 if args.fast else args.mesh
    geometry = dict(spacings=(0.256,), heights=(0.070,)) if args.fast else dict(spacings=SPACINGS, heights=HEIGHTS)
    travel, adhesive_travel = (0.035, 0.01) if args.fast else (TRAVEL, ADHESIVE_TRAVEL)
    runs, name = (args.runs / "fast", "traction_fast") if args.fast else (args.runs, "traction")
    treads = run_grid(f"treads-{mesh:g}", study_toml(**geometry, preloads=(6e-5,) if args.fast else PRELOADS,
                                                     frictions=FRICTIONS, meshes=(mesh,), travel=travel,
                                                     adhesive=False), args.workers, runs)
    def unslid(r):  # the paper's preload with friction, no gross sliding within TRAVEL
        return (float(r["loading.preload"]) == 1.2e-4 and float(r["cohesive.friction"]) == 0.3
                and not math.isfinite(r.get("sliding_traction", math.nan)))

    later = sorted({float(r["geometry.spacing"]) for r in treads if unslid(r)})
    if later and not args.fast:  # those spacings again with a longer travel, to gross sliding
        longer = run_grid(f"treads-long-{mesh:g}", study_toml(spacings=later, heights=geometry["heights"],
                                                              preloads=(1.2e-4,), frictions=(0.3,),
                                                              meshes=(mesh,), travel=LONG_TRAVEL,
                                                              adhesive=False), args.workers, runs)
        treads = [r for r in treads if not (unslid(r) or float(r["geometry.spacing"]) in later
                                            and float(r["loading.preload"]) == 1.2e-4
                                            and float(r["cohesive.friction"]) == 0.3)] + longer
    bonded = dict(spacings=geometry["spacings"], heights=(0.070,), preloads=(1.2e-4,), frictions=(0.3,),
                  meshes=(mesh,), adhesive=True)
    adhesive = run_grid(f"bonded-{mesh:g}", study_toml(**bonded, travel=adhesive_travel), args.workers, runs)
    control = run_grid(f"unsheared-{mesh:g}", study_toml(**bonded, travel=0.0), args.workers, runs)
    rows = summarise(treads, [], "treads") + summarise(adhesive, control, "adhesive")
    series = mesh_series([float(k) for k in args.mesh_series.split(",")], args.workers, runs) \
        if args.mesh_series else None
    wall = time.perf_counter() - t0
    every = treads + adhesive + control
    walls = [r["wall"] for r in every if math.isfinite(r.get("wall", math.nan))]
    dofs = [r.get("dofs", 0) for r in every if r.get("dofs")]
    text = table(rows)
    lines = [f"{len(treads)} tread runs, {len(adhesive)} adhesive runs and {len(control)} controls "
             f"(periodic cell, {mesh:g} el/r, rim fillet {1e3 * FILLET:g} um, travel {travel:g}"
             f"{f' (P = 0.12 mN, mu = 0.3, s = {later}: {LONG_TRAVEL:g})' if later and not args.fast else ''} / "
             f"{adhesive_travel:g} mm), run time "
             f"{sum(walls):.0f} s in all, median run {statistics.median(walls) if walls else math.nan:.1f} s, "
             f"DOFs {min(dofs, default=0)}-{max(dofs, default=0)}; this invocation {wall:.0f} s (one NGSolve "
             f"thread per run; finished runs are not run again).",
             f"- the split F_friction + F_interlocking + F_cohesive - F_t: at most "
             f"{max((r.get('split_residual', 0.0) for r in rows), default=math.nan):.2e} N over every shear step"]
    for r in rows:
        ended = r.get("reason") in ("sheared", "separated")
        slid = math.isfinite(r.get("sliding_traction", math.nan))
        if not ended or (r["grid"] == "treads" and r["mu"] > 0 and not slid):
            lines.append(f"- {r['grid']} configuration {r['config']}, P = {1e3 * r['preload']:g} mN, "
                         f"mu = {r['mu']:g}: end {r.get('reason', r.get('status'))!r}"
                         + ("" if slid else "; no gross sliding within the travel"))
    if not args.fast and not series:
        lines.append("- not measured here: the mesh error (one mesh, 3 el/r; `--mesh-series 2,3,4.5` gives the "
                     "Richardson bar of configuration 5), the default 7 um rim (20 um here: see the module "
                     "docstring), the standard mesh preset (about 100k DOFs per cell)")
    answers = [verdict(rows), ""] + answer([r for r in rows if r["grid"] == "treads"])
    if series:
        rs = series["richardson"]
        lines.append(f"- mesh series (treads, configuration 5, P = 0.12 mN, mu = 0.3) at {series['meshes']} el/r "
                     f"({series['dofs']} DOFs, {[round(w or 0) for w in series['wall']]} s): static traction "
                     + ", ".join(f"{1e3 * f:.5f}" for f in series["static_traction"]) + " mN"
                     + (f"; Richardson {1e3 * rs['estimate']:.5f} ± {1e3 * rs['error']:.5f} mN "
                        f"(order {rs['order']:.2f})" if math.isfinite(rs["estimate"]) else
                        f"; {dict([(False, 'not monotone'), (None, 'no three levels of one ratio')]).get(rs['monotone'], 'order below 1')}, "
                        f"so no Richardson estimate; the last difference {1e3 * rs['error']:.5f} mN "
                        f"({100 * rs['error'] / abs(series['static_traction'][-1]):.1f}% of the finest)"))
    print(text)
    print("\n".join(lines + answers))
    OUT.mkdir(exist_ok=True)
    figure = plot([r for r in rows if r["grid"] == "treads"], OUT / f"{name}.png")
    (OUT / f"{name}.md").write_text(
        "# Traction of the Table 2 treads\n\n" + "\n".join(lines) + "\n\n" + text + "\n\n"
        + "**The paper's guess.** " + "\n".join(answers) + f"\n\n![traction]({pathlib.Path(figure).name})\n")
    report = {"rows": rows, "series": series, "wall": wall, "lines": lines, "answers": answers,
              "figure": figure}
    (OUT / f"{name}.json").write_text(json.dumps(report, indent=1, default=str))
    return report


if __name__ == "__main__":
    main()
