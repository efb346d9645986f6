"""Influence of the substrate thickness, which the paper does not state, on the nominal pull-off.

    python studies/verification/thickness.py [--fast | --converged]

Configuration 5 with czm3 (gap reading) on the wedge cell at 6 elements along the radius, the
substrate 0.3, 0.6 (ngrve's default), 1.0 and 2.0 mm thick; ``--fast`` (CI): the axisymmetric
cell at 10 el/r, 0.3, 0.6 and 1.2 mm. The layer is incompressible and laterally confined by the
cell's symmetry faces, so it cannot compress uniformly: the preload is taken by the local
indentation around the pillar, and the grip displacement at the preload hardly depends on the
thickness (measured: within 0.3%). The pull-off moves by up to 2.5% over 0.3-2 mm on the wedge at
6 el/r, not monotonically: the size of the scatter between the paper's meshes (6/8/10 el/r:
0.1850/0.1848/0.1813 mN), so within this resolution the thickness the paper left out does not
matter.

``--converged``: the axisymmetric cell at the ``mesh.fidelity`` presets standard and reference
(rim band l / 2 and l / 8), 0.3, 0.6, 1.0 and 2.0 mm, each pull-off with its change from
standard to reference as its mesh error, so that the thickness effect is measured above the
mesh's. Measured: at most 0.02% (0.18576, 0.18578, 0.18575, 0.18582 mN), so the wedge's 2.5% is
mesh error. Writes studies/out/thickness.md.
"""

from __future__ import annotations

import argparse
import pathlib
import time

from ngrve.config import load_config
from ngrve.simulate import simulate

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"


def _run(cell: str, keys: list[str], t: float, path: pathlib.Path) -> dict:
    """One run of ``cell`` with the config ``keys`` (mesh, solver) at substrate thickness t (mm)."""
    config = load_config(None, [f"geometry.cell={cell}", *keys, f"geometry.substrate_thickness={t}",
                                "output.snapshot_every=0", f"output.file={path}"])
    t0 = time.perf_counter()
    sim = simulate(config)
    r = sim.result
    return {"thickness": t, "pull_off_force": r.pull_off_force, "finished": r.completed,
            "preload_displacement": r.max_compression_displacement,
            "pull_off_displacement": r.pull_off_displacement, "dofs": sim.dofs,
            "wall": time.perf_counter() - t0}


def _report(lines: list[str], setup: str) -> None:
    """Print the table ``lines`` and write it to studies/out/thickness.md after ``setup``."""
    text = "\n".join(lines)
    print(text)
    (OUT / "thickness.md").write_text(
        f"# Substrate thickness\n\n{setup} The paper does not state its substrate thickness; ngrve "
        f"uses 0.6 mm.\n\n{text}\n")


def converged(thicknesses=(0.3, 0.6, 1.0, 2.0)) -> dict:
    """The axisymmetric cell at the standard and reference presets: pull-off per thickness with
    its mesh error |F_reference - F_standard|, and its change from 0.6 mm."""
    folder = OUT / "thickness"
    folder.mkdir(parents=True, exist_ok=True)
    rows = []
    for t in thicknesses:
        runs = {f: _run("axisym", [f"mesh.fidelity={f}", "solver.threads=1"], t,
                        folder / f"axisym-{f}-{t:g}.h5")
                for f in ("standard", "reference")}
        ref = runs["reference"]
        rows.append({**ref, "standard": runs["standard"]["pull_off_force"],
                     "error": abs(ref["pull_off_force"] - runs["standard"]["pull_off_force"]),
                     "finished": all(r["finished"] for r in runs.values()),
                     "wall": sum(r["wall"] for r in runs.values())})
    base = next(r for r in rows if r["thickness"] == 0.6)
    lines = ["| substrate thickness (mm) | DOFs (reference) | pull-off per pillar (mN) ± mesh error | vs 0.6 mm "
             "| grip at preload (mm) | grip at pull-off (mm) | wall s (both) |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        r["change"] = r["pull_off_force"] / base["pull_off_force"] - 1
        r["change_error"] = (r["error"] + base["error"]) / base["pull_off_force"]
        lines.append(f"| {r['thickness']:g} | {r['dofs']} | {1e3 * r['pull_off_force']:.5f} ± {1e3 * r['error']:.5f} | "
                     f"{100 * r['change']:+.2f}% ± {100 * r['change_error']:.2f}% | {r['preload_displacement']:.5f} | "
                     f"{r['pull_off_displacement']:.5f} | {r['wall']:.1f} |")
    _report(lines, "Axisymmetric cell, czm3, configuration 5, at the mesh.fidelity presets standard and "
                   "reference; each pull-off is the reference preset's, ± its change from the standard (its "
                   "mesh error); the change from 0.6 mm carries both bars.")
    return {"rows": rows}


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="axisymmetric cell (CI)")
    parser.add_argument("--converged", action="store_true",
                        help="axisymmetric cell at the standard and reference presets, with mesh errors")
    args = parser.parse_args(argv)
    if args.converged:
        return converged()
    cell, n, thicknesses = ("axisym", 10, (0.3, 0.6, 1.2)) if args.fast else ("wedge", 6, (0.3, 0.6, 1.0, 2.0))
    folder = OUT / "thickness"
    folder.mkdir(parents=True, exist_ok=True)
    rows = [_run(cell, [f"mesh.elements_per_radius={n}"], t, folder / f"{cell}-{t:g}.h5") for t in thicknesses]
    ref = next(r for r in rows if r["thickness"] == 0.6)["pull_off_force"]
    lines = ["| substrate thickness (mm) | DOFs | pull-off per pillar (mN) | vs 0.6 mm | grip at preload (mm) "
             "| grip at pull-off (mm) | wall s |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        r["change"] = r["pull_off_force"] / ref - 1
        lines.append(f"| {r['thickness']:g} | {r['dofs']} | {1e3 * r['pull_off_force']:.5f} | "
                     f"{100 * r['change']:+.2f}% | {r['preload_displacement']:.5f} | "
                     f"{r['pull_off_displacement']:.5f} | {r['wall']:.1f} |")
    _report(lines, f"{cell} cell, {n} el/r, czm3, configuration 5.")
    return {"rows": rows}


if __name__ == "__main__":
    main()
