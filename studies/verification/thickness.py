"""Influence of the substrate thickness, which the paper does not state, on the nominal pull-off.

    python studies/verification/thickness.py [--fast]

Configuration 5 with czm3 (gap reading) on the wedge cell at 6 elements along the radius, the
substrate 0.3, 0.6 (ngrve's default), 1.0 and 2.0 mm thick; ``--fast`` (CI): the axisymmetric
cell at 10 el/r, 0.3, 0.6 and 1.2 mm. The layer is incompressible and laterally confined by the
cell's symmetry faces, so it cannot compress uniformly: the preload is taken by the local
indentation around the pillar, and the grip displacement at the preload hardly depends on the
thickness (measured: within 0.3%). The pull-off moves by up to 2.5% over 0.3-2 mm on the wedge at
6 el/r, not monotonically: the size of the scatter between the paper's meshes (6/8/10 el/r:
0.1850/0.1848/0.1813 mN), so within this resolution the thickness the paper left out does not
matter. Writes studies/out/thickness.md.
"""

from __future__ import annotations

import argparse
import pathlib
import time

from ngrve.config import load_config
from ngrve.simulate import simulate

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="axisymmetric cell (CI)")
    args = parser.parse_args(argv)
    cell, n, thicknesses = ("axisym", 10, (0.3, 0.6, 1.2)) if args.fast else ("wedge", 6, (0.3, 0.6, 1.0, 2.0))
    folder = OUT / "thickness"
    folder.mkdir(parents=True, exist_ok=True)
    rows = []
    for t in thicknesses:
        config = load_config(None, [f"geometry.cell={cell}", f"mesh.elements_per_radius={n}",
                                    f"geometry.substrate_thickness={t}", "output.snapshot_every=0",
                                    f"output.file={folder / f'{cell}-{t:g}.h5'}"])
        t0 = time.perf_counter()
        sim = simulate(config)
        r = sim.result
        rows.append({"thickness": t, "pull_off_force": r.pull_off_force, "finished": r.completed,
                     "preload_displacement": r.max_compression_displacement,
                     "pull_off_displacement": r.pull_off_displacement, "dofs": sim.dofs,
                     "wall": time.perf_counter() - t0})
    ref = next(r for r in rows if r["thickness"] == 0.6)["pull_off_force"]
    lines = ["| substrate thickness (mm) | DOFs | pull-off per pillar (mN) | vs 0.6 mm | grip at preload (mm) "
             "| grip at pull-off (mm) | wall s |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        r["change"] = r["pull_off_force"] / ref - 1
        lines.append(f"| {r['thickness']:g} | {r['dofs']} | {1e3 * r['pull_off_force']:.5f} | "
                     f"{100 * r['change']:+.2f}% | {r['preload_displacement']:.5f} | "
                     f"{r['pull_off_displacement']:.5f} | {r['wall']:.1f} |")
    text = "\n".join(lines)
    print(text)
    (OUT / "thickness.md").write_text(
        f"# Substrate thickness\n\n{cell} cell, {n} el/r, czm3, configuration 5. The paper does not state "
        f"its substrate thickness; ngrve uses 0.6 mm.\n\n{text}\n")
    return {"rows": rows}


if __name__ == "__main__":
    main()
