"""Pull-off of the nominal lattice cell with a graded band of fine elements at the rim.

    python studies/verification/rim_band.py [--fast] [--cell axisym] [--fillets 0.007,0.0035,0] [--levels 1,2,4,8]

Configuration 5 with czm3 (gap reading), axisymmetric cell (``--cell``: or a 3D cell, whose
band is built around its pillar rim alike), one thread. The rim band
(``mesh.rim_band_elements`` = n) puts elements of min(rim_fillet, l) / n (l = E* w / sigma^2 =
0.0089 mm; l alone for the sharp rim) from 3 l inside the rim to 6 l outside it, graded to
h = r / 10 elsewhere on the pillar top: the refinement where the crack front runs before the
peak and where the substrate wraps the rim, not everywhere. The levels grow by 2, so that
successive differences give an observed order p = log2(d1 / d2) and, where they are
monotone with p >= 1, a Richardson estimate F_h - d / (2^p - 1) with the last difference as
its error bar. ``--core C`` (``mesh.rim_band_core``) keeps the fillet's size only within C
fillet radii of the rim and l / n in the rest of the band, so that small fillets are affordable
(the fillet table in studies/data/references.json, ``axisym_nominal_fillets``, was measured
with ``--core 3`` at n = 4 and 8). ``--fast`` (CI): the default 7 um fillet at n = 2 and 4,
checked against the finest band run stored in studies/data/references.json.

Per run also the tissue's peak principal stretch at the preload (:mod:`ngrve.physics.tissue`):
how the strain at the rim grows as the fillet shrinks and the mesh refines.

Writes studies/out/rim_band.md and rim_band.json.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import time

from ngrve.config import load_config
from ngrve.estimate import richardson
from ngrve.simulate import simulate
from ngrve.sizing import rim_band

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"
REFERENCES = pathlib.Path(__file__).resolve().parents[1] / "data" / "references.json"


def reference(name: str) -> dict:
    """A stored reference value (with how it was obtained) from studies/data/references.json."""
    return json.loads(REFERENCES.read_text())[name]


def stored_lines() -> str:
    """The stored references of studies/data/references.json that this study measured, as
    report lines (value, error bar, how)."""
    refs = json.loads(REFERENCES.read_text())
    lines = ["Stored references (studies/data/references.json):", ""]
    band = refs.get("axisym_nominal_rim_band")
    if band:
        lines.append(f"- default 7 um rim, converged: {1e3 * band['pull_off_force']:.5f} mN "
                     f"± {1e3 * band['error_bar']:.5f} ({band['config']}). {band['note']}")
    fillets = refs.get("axisym_nominal_fillets")
    if fillets:
        for f, row in fillets["rows"].items():
            value = (f"{row['value']:.5f} ± {row['error_bar']:.5f} mN" if row.get("value") is not None
                     else "no converged value")
            lines.append(f"- fillet {f} um: {value}" + (f" ({row['note']})" if row.get("note") else ""))
        lines.append(f"- {fillets['note']}")
    sharp = refs.get("sharp_rim_trials")
    if sharp:
        lines.append(f"- sharp rim, ways through the compression tried ({sharp['config']}):")
        lines += [f"  - {row}" for row in sharp["rows"]]
        lines.append(f"  - {sharp['note']}")
        if "sharp_estimate" in sharp:
            est = sharp["sharp_estimate"]
            lines.append(f"  - sharp rim, where it separates: {est['value']:.4f} ± {est['spread']:.4f} mN ({est['note']})")
    wedge = refs.get("wedge_nominal_rim_band")
    if wedge:
        rows = ", ".join(f"n = {n}: {row['pull_off_force']:.5f} mN ({row['dofs']} DOFs, {row['wall_s']} s)"
                         for n, row in wedge["rows"].items())
        lines.append(f"- wedge cell, 7 um rim: {rows}. {wedge['note']}")
    if "modelling_choices" in refs:
        lines += [f"- {row}" for row in refs["modelling_choices"]["rows"]]
    return "\n".join(lines)


def run(fillet: float, n: float, folder: pathlib.Path, core: float = 0.0, cell: str = "axisym") -> dict:
    config = load_config(None, [f"geometry.cell={cell}", f"geometry.rim_fillet={fillet}",
                                f"mesh.rim_band_elements={n}", f"mesh.rim_band_core={core}",
                                "solver.threads=1", "output.snapshot_every=0"])
    t0 = time.perf_counter()
    tag = f"-core{core:g}" if core > 0 else ""
    sim = simulate(config, str(folder / f"fillet{1e3 * fillet:g}um-n{n:g}{tag}.h5"))
    r = sim.result
    return {"fillet": fillet, "n": n, "band_size": rim_band(config).size,
            "pull_off_force": r.pull_off_force, "finished": r.completed, "reason": r.reason,
            "stretch_preload": sim.figures.get("tissue_stretch_preload", math.nan),
            "dofs": sim.dofs, "steps": r.steps, "newton": r.newton_iterations,
            "wall": time.perf_counter() - t0}


def extrapolate(forces: list[float]) -> dict:
    """Observed order and Richardson estimate (:func:`ngrve.estimate.richardson`, order >= 1)
    from the last three of a ratio-2 family."""
    e = richardson([(2.0**i, F) for i, F in enumerate(forces)], min_order=1.0)
    return {"order": e.order, "estimate": e.estimate, "error": e.error, "monotone": e.monotone}


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="7 um fillet, n = 2 and 4 (CI)")
    parser.add_argument("--fillets", default="0.007,0.0035,0", help="rim fillet radii, mm")
    parser.add_argument("--levels", default="1,2,4,8", help="rim band elements n, ratio 2")
    parser.add_argument("--cell", default="axisym", help="geometry.cell: axisym, wedge, triangle, periodic")
    parser.add_argument("--core", type=float, default=0.0,
                        help="mesh.rim_band_core: fillet-sized elements only within core x fillet of the rim")
    args = parser.parse_args(argv)
    fillets = [0.007] if args.fast else [float(x) for x in args.fillets.split(",")]
    levels = [2.0, 4.0] if args.fast else [float(x) for x in args.levels.split(",")]
    name = "rim_band" + ("" if args.cell == "axisym" else f"-{args.cell}") + ("-fast" if args.fast else "")
    folder = OUT / name
    folder.mkdir(parents=True, exist_ok=True)
    rows = [run(f, n, folder, args.core, args.cell) for f in fillets for n in levels]
    lines = ["| rim fillet (um) | n | band element (um) | DOFs | pull-off (mN) | change | peak stretch at the preload | ended | wall s |",
             "|---|---|---|---|---|---|---|---|---|"]
    families = {}
    for f in fillets:
        family = [r for r in rows if r["fillet"] == f]
        forces = [r["pull_off_force"] for r in family if r["finished"]]
        families[f] = extrapolate(forces) if len(forces) == len(family) else extrapolate([])
        previous = None
        for r in family:
            change = ("" if previous is None or not r["finished"]
                      else f"{1e3 * (r['pull_off_force'] - previous):+.5f}")
            previous = r["pull_off_force"] if r["finished"] else None
            lines.append(f"| {1e3 * f:g} | {r['n']:g} | {1e3 * r['band_size']:.3f} | {r['dofs']} | "
                         f"{1e3 * r['pull_off_force']:.5f} | {change} | {r['stretch_preload']:.4g} | "
                         f"{r['reason']} | {r['wall']:.1f} |")
    summary = ["| rim fillet (um) | observed order | Richardson estimate (mN) | error bar (mN) |",
               "|---|---|---|---|"]
    for f, e in families.items():
        why = {None: "needs three finished levels", True: "order < 1", False: "not monotone"}
        est = (f"{1e3 * e['estimate']:.5f}" if math.isfinite(e["estimate"])
               else f"none ({why[e['monotone']]})")
        summary.append(f"| {1e3 * f:g} | {e['order']:.2f} | {est} | {1e3 * e['error']:.5f} |")
    text = "\n".join(lines) + "\n\n" + "\n".join(summary) + "\n\n" + stored_lines()
    print(text)
    band = ("band of min(fillet, l) / n from 3 l inside to 6 l outside the rim"
            + (f", the fillet's size only within {args.core:g} fillets of the rim (l / n beyond)"
               if args.core > 0 else ""))
    cell = "Axisymmetric" if args.cell == "axisym" else args.cell.capitalize()
    (OUT / f"{name}.md").write_text(
        f"# Rim band convergence\n\n{cell} nominal cell, czm3, {band}."
        f"{' Fast mode.' if args.fast else ''}\n\n{text}\n")
    (folder / "rim_band.json").write_text(json.dumps({"rows": rows, "families": {
        str(k): v for k, v in families.items()}}, indent=1))
    return {"rows": rows, "families": families}


if __name__ == "__main__":
    main()
