"""Table 2 configuration 7 converged: the substrate that reaches the backing layer, meshed there.

    python studies/verification/backing.py [--fast] [--cell axisym|wedge] [--levels 1,2,4,8]
                                           [--rim standard] [--inner MM] [--preset czm3]
                                           [--threads N]

Configuration 7 (s = 0.512 mm, h/2r = 0.25: h = 0.035 mm, gap reading, czm3 or ``--preset``,
preload 0.12 mN per pillar) is the one Table 2 case whose substrate bulges between the pillars
onto the backing layer under the preload (paper Fig. 8b: "pull-off and apparent stress
rise"). There it bonds (contact activation), and the pull-off is the detachment of that bond: a cohesive crack of its
own, between the pillars, where the lattice meshes have elements of up to half the pitch. The
study runs it

1. on the plain mesh of the rim preset (``--rim``, mesh.fidelity), with the default preload
   tolerance (2%) and with 0.1% (``loading.preload_tolerance = 0.001``: the bonded area at
   the preload grows fast with the load, so where in the 2% band the preload lands moves the
   pull-off); the second run gives the distance from the pillar axis at which the substrate
   touched the backing (``backing_contact_from_preload``), and ``mesh.backing_inner`` is set
   to 0.8 x that distance (``--inner``: given);
2. with ``mesh.backing_elements`` = n (elements of l / n, l = E* w / sigma^2, 8.9 um for czm3,
   on the backing face beyond ``backing_inner``) for the ``--levels`` (ratio 2), preload within
   0.1%.

The refined family gives an observed order and a Richardson estimate where it is monotone
(:func:`ngrve.estimate.richardson`); otherwise the value is the finest level's and the error
bar the largest difference among the last three levels. ``--fast`` (CI): the axisymmetric cell
with the draft rim, levels 2 and 4.

Writes studies/out/backing.md (``--fast``: backing-fast.md; a 3D cell: backing-CELL.md;
another preset: backing-PRESET.md) and the runs under studies/out/backing[-CELL][-PRESET][-fast]/.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import time

from geometry.lattice import TABLE2_GAPS, TABLE2_HEIGHTS
from ngrve.config import load_config
from ngrve.estimate import richardson
from ngrve.simulate import simulate
from ngrve.sizing import BACKING_INNER, cohesive_length

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"
# Table 2 configuration 7 (geometry.lattice.table2_configuration): the widest gap, the lowest pillar
CONFIGURATION_7 = [f"geometry.spacing={TABLE2_GAPS[2]}", f"geometry.pillar_height={TABLE2_HEIGHTS[0]}"]
TIGHT = 0.001  # loading.preload_tolerance of the converged runs


def run(folder: pathlib.Path, name: str, keys: list[str], threads: int) -> dict:
    config = load_config(None, CONFIGURATION_7 + keys + [f"solver.threads={threads}",
                                                         "output.snapshot_every=0"])
    t0 = time.perf_counter()
    sim = simulate(config, str(folder / f"{name}.h5"))
    r = sim.result
    compress = [rec.force for rec in r.history if rec.phase == "compress"]
    return {"name": name, "keys": keys, "pull_off_force": r.pull_off_force,
            "pull_off_displacement": r.pull_off_displacement, "finished": r.completed,
            "reason": r.reason, "dofs": sim.dofs, "steps": r.steps, "newton": r.newton_iterations,
            "preload": -compress[-1] if compress else math.nan,
            "backing_area": sim.figures.get("backing_contact_area_preload", 0.0),
            "backing_from": sim.figures.get("backing_contact_from_preload", math.nan),
            "wall": time.perf_counter() - t0, "length": cohesive_length(config)}


def family_value(levels: list[tuple[float, float]]) -> dict:
    """Richardson where monotone with order >= 1; else the finest level with the largest
    difference among the last three as its error bar."""
    e = richardson(levels, min_order=1.0)
    forces = [F for _, F in sorted(levels)][-3:]
    spread = max(forces) - min(forces) if len(forces) > 1 else math.nan
    if math.isfinite(e.estimate):
        return {"value": e.estimate, "bar": abs(e.estimate - e.finest), "order": e.order,
                "how": f"Richardson, observed order {e.order:.2f}"}
    return {"value": forces[-1], "bar": spread, "order": e.order,
            "how": "finest level; the bar is the spread of the last " f"{len(forces)} levels"
                   + (" (not monotone)" if e.monotone is False else "")}


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="axisym, draft rim, levels 2 and 4 (CI)")
    parser.add_argument("--cell", default="axisym", help="geometry.cell: axisym or wedge")
    parser.add_argument("--levels", default="1,2,4,8", help="mesh.backing_elements n, ratio 2")
    parser.add_argument("--rim", default="standard", help="mesh.fidelity of the rim")
    parser.add_argument("--inner", type=float, default=0.0,
                        help="mesh.backing_inner (mm); 0 = 0.8 x where the plain mesh touched")
    parser.add_argument("--preset", default="czm3", help="cohesive.preset (czm3: Table 2's)")
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args(argv)
    cell = "axisym" if args.fast else args.cell
    rim = "draft" if args.fast else args.rim
    levels = [2.0, 4.0] if args.fast else [float(x) for x in args.levels.split(",")]
    name = ("backing" + ("" if cell == "axisym" else f"-{cell}")
            + ("" if args.preset == "czm3" else f"-{args.preset}") + ("-fast" if args.fast else ""))
    folder = OUT / name
    folder.mkdir(parents=True, exist_ok=True)
    base = [f"geometry.cell={cell}", f"mesh.fidelity={rim}", f"cohesive.preset={args.preset}"]
    plain = run(folder, "plain-tol2", base, args.threads)
    tight = run(folder, "plain-tol0.1", base + [f"loading.preload_tolerance={TIGHT}"], args.threads)
    inner = args.inner or round(BACKING_INNER * tight["backing_from"], 3)
    refined = [run(folder, f"backing{n:g}", base + [f"loading.preload_tolerance={TIGHT}",
                                                    f"mesh.backing_elements={n}",
                                                    f"mesh.backing_inner={inner}"], args.threads)
               for n in levels]
    done = [(n, r["pull_off_force"]) for n, r in zip(levels, refined) if math.isfinite(r["pull_off_force"])]
    value = family_value(done)
    lines = ["| mesh | backing element (um) | preload tolerance | DOFs | preload (mN) | backing contact "
             "at the preload (mm^2 of the cell) | from (mm) | pull-off (mN) | change | ended | wall s |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    previous = None
    for r, n in [(plain, None), (tight, None)] + list(zip(refined, levels)):
        element = f"{1e3 * r['length'] / n:.2f}" if n else "-"
        tol = "2%" if r is plain else "0.1%"
        change = "" if previous is None or n is None else f"{1e3 * (r['pull_off_force'] - previous):+.5f}"
        previous = r["pull_off_force"] if n else None
        ended = "separated" if r["finished"] else r["reason"]
        lines.append(f"| {'plain' if n is None else f'backing n = {n:g}'} | {element} | {tol} | "
                     f"{r['dofs']} | {1e3 * r['preload']:.5f} | {r['backing_area']:.5f} | "
                     f"{r['backing_from']:.4f} | {1e3 * r['pull_off_force']:.5f} | {change} | {ended} | "
                     f"{r['wall']:.1f} |")
    converged = value["value"]
    summary = [
        f"Converged (refined family): {1e3 * converged:.5f} mN ± {1e3 * value['bar']:.5f} "
        f"({value['how']}; backing refined beyond {inner:g} mm of the pillar axis).",
        f"The plain mesh against it: {100 * (plain['pull_off_force'] / converged - 1):+.1f}% with the "
        f"default 2% preload tolerance, {100 * (tight['pull_off_force'] / converged - 1):+.1f}% with 0.1%."]
    text = "\n".join(lines) + "\n\n" + "\n".join(summary)
    print(text)
    title = "Axisymmetric" if cell == "axisym" else cell.capitalize()
    (OUT / f"{name}.md").write_text(
        f"# Configuration 7: backing contact converged\n\n{title} cell, Table 2 configuration 7 "
        f"(s = 0.512 mm, h = 0.035 mm), {args.preset}, rim preset {rim}, {args.threads} thread(s)."
        f"{' Fast mode.' if args.fast else ''}\n\n{text}\n")
    result = {"plain": plain, "tight": tight, "refined": refined, "levels": levels, "inner": inner,
              "value": value}
    (folder / "backing.json").write_text(json.dumps(result, indent=1, default=str))
    return result


if __name__ == "__main__":
    main()
