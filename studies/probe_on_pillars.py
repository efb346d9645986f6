"""The probe on the pillared surface, upscaled: the lattice cell's force path as the law of a smooth probe.

    python studies/probe_on_pillars.py [--fast] [--pillars 7,19,37,126]

The paper multiplies its cell's pull-off by a guessed number of pillars (Sec. 3.2: 252 / 80 /
40 for its half-pillar cell, i.e. 126 pillars in contact, 40 or 20 on the contact perimeter).
Here the probe is computed with the pillared surface homogenised (:mod:`ngrve.upscale`):

1. The cell: nominal configuration 5 (czm3, gap reading, the paper's preload 1.2e-4 N per
   pillar), axisymmetric cell, 7 um rim, with the rim band n = 8 (the converged reference of
   studies/data/references.json, axisym_nominal_rim_band); ``--fast``: 10 el/r (+1.4%).
2. Its homogenised law: T = F / A against the grip displacement (A the cell area), the drop
   after the peak carrying the cell's work past it, and the compression branch as a compliant
   contact.
3. The smooth probe (compliant spherical cap, axisymmetric, ``geometry.model = "probe"``) pressed
   onto the rigid flat that carries this law, and pulled off. Each probe is sized for N pillars
   in contact under the cell's own mean pressure: Hertz radius a = sqrt(N A / pi), preload
   N x 1.2e-4 N, and R from Hertz's mean pressure 4 E* a / (3 pi R) = 1.2e-4 N / A.
   Mesh: 5 elements in the law's cohesive-zone length E* W / T_peak^2 (``--fast``: 3; at 2 the
   7-pillar probe's last detachment jumps and its relaxation fails).

Per probe: the bonded pillars (bonded area / A at the preload), the pull-off, and its
multiplier M = F_probe / F_cell, against the pillars in contact, the perimeter pillars
2 pi a_b / pitch (a_b the bonded radius), and the smooth-probe estimates of the law's work W
and strength: JKR 1.5 pi W R and Maugis-Dugdale with sigma0 = T_peak (ngrve.reference).
Writes studies/out/probe_on_pillars.md and probe_on_pillars_fig.png.

Not here yet: the direct model of the pillared probe, against which the upscaled one is to be
checked; and a cell pressed as far as a probe of the experiment's scale presses its pillars
(1 mm into a 5 mm probe gives about 4 times the cell's preload per pillar).
"""

from __future__ import annotations

import argparse
import math
import pathlib
import time

import numpy as np

from ngrve import reference
from ngrve.config import load_config
from ngrve.simulate import simulate
from ngrve.upscale import law_of_run

OUT = pathlib.Path(__file__).resolve().parent / "out"
RUNS = OUT / "probe_on_pillars"
CELL_PRELOAD = 1.2e-4  # N per pillar (SPEC "Loading protocol")
PAPER = {"all pillars in contact (paper: 252 / 2)": 126, "perimeter, upper (80 / 2)": 40,
         "perimeter, lower (40 / 2)": 20}


def cell_run(fast: bool) -> pathlib.Path:
    """The cell's history (run here unless a finished one is found)."""
    name = "cell-axisym-10.h5" if fast else "cell-axisym-band8.h5"
    path = RUNS / name
    mesh = ["mesh.elements_per_radius=10"] if fast else ["mesh.rim_band_elements=8"]
    if not path.exists():
        RUNS.mkdir(parents=True, exist_ok=True)
        # the whole equilibrium path: the law's work of separation is its integral
        simulate(load_config(None, ["geometry.cell=axisym", "solver.threads=1", *mesh,
                                    "solver.snap_back=follow",
                                    f"output.file={path}"]))
    return path


def probe_size(pillars: float, cell_area: float, E_star: float) -> tuple[float, float, float]:
    """(a, R, preload) of a probe with ``pillars`` in contact at the cell's mean pressure."""
    a = math.sqrt(pillars * cell_area / math.pi)
    pressure = CELL_PRELOAD / cell_area
    R = 4 * E_star * a / (3 * math.pi * pressure)
    return a, R, pillars * CELL_PRELOAD


def run_probe(law, pillars: float, n_l: float) -> dict:
    base = load_config(None, [])
    a, R, preload = probe_size(pillars, law.cell_area, base.E_star)
    path = RUNS / f"probe-{pillars:g}-{n_l:g}.h5"
    config = load_config(None, ["geometry.model=probe", f"geometry.probe_radius={R!r}",
                                f"geometry.probe_height={min(R, 5.0)!r}", f"loading.preload={preload!r}",
                                f"mesh.elements_in_cohesive_zone={n_l}", "solver.threads=1",
                                "loading.max_step=0.01", f"output.file={path}"] + law.overrides())
    t0 = time.perf_counter()
    sim = simulate(config)
    wall = time.perf_counter() - t0
    r = sim.result
    bonded = max(x.bonded_area for x in r.history)
    a_b = math.sqrt(bonded / math.pi)
    W, sigma, E = law.work, max(law.tractions), config.E_star
    pitch = base.geometry.pitch
    return {"pillars": pillars, "R": R, "a": a, "preload": preload, "dofs": sim.dofs,
            "pull_off_force": r.pull_off_force, "M": r.pull_off_force / law.pull_off_force,
            "bonded_pillars": bonded / law.cell_area, "perimeter": 2 * math.pi * a_b / pitch,
            "jkr": reference.jkr_pull_off(W, R) / law.pull_off_force,
            "md": reference.maugis_dugdale_pull_off(sigma, R, W, E) / law.pull_off_force,
            "lambda": reference.maugis_parameter(sigma, R, W, E), "reason": r.reason,
            "completed": r.completed, "steps": r.steps, "wall": wall,
            "curve": (np.array([x.displacement for x in r.history]), np.array([x.force for x in r.history]))}


def figure(law, rows, path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    x = [-v for v in reversed(law.penetrations)] + list(law.openings)
    y = [-v for v in reversed(law.pressures)] + list(law.tractions)
    left.plot([1e3 * v for v in x], [1e3 * v for v in y], "k.-")
    left.set(xlabel="opening (um)", ylabel="traction (kPa)", title="homogenised law of the cell")
    for r in rows:
        d, F = r["curve"]
        right.plot(d, F / law.pull_off_force, label=f"R = {r['R']:.2f} mm ({r['bonded_pillars']:.0f} bonded)")
    right.set(xlabel="grip displacement (mm)", ylabel="force / cell pull-off", title="upscaled probes")
    right.axhline(0, color="0.7", lw=0.5)
    right.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="cell at 10 el/r, one probe (7 pillars), 3 el in l")
    parser.add_argument("--pillars", default="", help="comma-separated pillars in contact (default 7,19,37,126)")
    parser.add_argument("--elements", type=float, default=0.0,
                        help="elements in the law's cohesive-zone length (default 5, --fast 3)")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    cell = cell_run(args.fast)
    law = law_of_run(cell)
    pillars = [float(p) for p in args.pillars.split(",") if p] or ([7.0] if args.fast else [7.0, 19.0, 37.0, 126.0])
    n_l = args.elements or (3.0 if args.fast else 5.0)
    rows = [run_probe(law, p, n_l) for p in pillars]
    wall = time.perf_counter() - t0
    T_peak = max(law.tractions)
    l_h = load_config(None, []).E_star * law.work / T_peak**2
    lines = [f"Cell: {cell.name} (pull-off {1e3 * law.pull_off_force:.5f} mN per pillar, cell area "
             f"{law.cell_area:.5f} mm^2). Its homogenised law: strength {1e3 * T_peak:.4f} kPa at "
             f"{1e3 * law.openings[-2]:.2f} um, "
             f"work {law.work:.4g} N/mm (the law's {law.law_work:.4g}), cohesive-zone length E* W / T^2 = "
             f"{l_h:.3f} mm; {len(law.openings)} tension and {len(law.pressures)} compression knots.",
             f"Probes: {n_l:g} elements in that length, one thread; {len(rows)} runs, {wall:.0f} s in all"
             f"{' (fast mode)' if args.fast else ''}.", "",
             "| pillars (Hertz) | R (mm) | preload (N) | DOFs | bonded pillars | perimeter pillars | "
             "pull-off (N) | M = F / F_cell | JKR | Maugis-Dugdale (lambda) | steps | wall s | end |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['pillars']:g} | {r['R']:.3f} | {r['preload']:.3e} | {r['dofs']} | "
                     f"{r['bonded_pillars']:.1f} | {r['perimeter']:.1f} | {r['pull_off_force']:.4e} | "
                     f"{r['M']:.2f} | {r['jkr']:.2f} | {r['md']:.2f} ({r['lambda']:.2f}) | {r['steps']} | "
                     f"{r['wall']:.0f} | {r['reason']} |")
    lines += ["", "The paper's multipliers, per pillar: " + ", ".join(f"{k}: {v}" for k, v in PAPER.items()) + "."]
    print("\n".join(lines))
    OUT.mkdir(exist_ok=True)
    fig = OUT / "probe_on_pillars_fig.png"
    figure(law, rows, fig)
    (OUT / "probe_on_pillars.md").write_text("# The probe on the pillared surface, upscaled\n\n"
                                             + "\n".join(lines) + f"\n\n![force curves]({fig.name})\n")
    return {"law": law, "rows": rows, "wall": wall, "cell": str(cell)}


if __name__ == "__main__":
    main()
