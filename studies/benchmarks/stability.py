"""Where each solution method fails: the same pull-offs under six methods.

    python studies/benchmarks/stability.py [--fast]

Cases:

- ``column``: the snap-back column of tests/test_solve_arclength.py (axisymmetric, a = 1 mm,
  L = 10 mm, mu = 0.005 MPa, frictionless cohesive base sigma = 1e-3 MPa, K = 1 N/mm^3,
  w = 1e-4 N/mm): pull-off sigma pi a^2 = 3.1416e-3 N, and past the peak the grip has to move
  back (snap-back), which displacement control cannot follow.
- ``column-smooth``: the same column with the exponential (Xu-Needleman) law of the same w and
  sigma: the same pull-off and snap-back, without the bilinear law's (rounded) kink at the peak.
- ``nominal``: configuration 5 with czm3 (wedge cell at 6 elements along the radius; ``--fast``:
  the axisymmetric cell at 10).

Methods (config overrides, nothing tuned per case):

- ``plain``: displacement control, plain Newton (full steps), no jumps;
- ``damped``: displacement control, damped Newton (backtracking), no jumps;
- ``damped+jumps``: displacement control, damped Newton, unstable detachments jumped by
  pseudo-time relaxation and flagged (``solver.method = "displacement"``);
- ``arclength``: the default method (displacement steps until softening, then path-following
  with the opening constraint), tracing the snap-back (``solver.snap_back = "follow"``; the
  default "jump" would jump it); jumps only where its steps collapse;
- ``riks``: the same with the Riks/Crisfield normal-plane constraint on the displacement DOFs
  (``solver.arc_constraint = "riks"``);
- ``dynamic``: implicit Newmark (gamma = 0.6) at the paper's 0.01 mm/s with the substrate's
  density;
- ``viscous``: damped+jumps with a Gao-Bower interface viscosity eta = 0.01 sigma / v (the
  viscous traction at the grip speed is 1% of the strength).

Each run: finished or not and why (snap-back, divergence, step collapse), the pull-off force,
the grip displacement where it ended, steps, Newton iterations, factorisations, flagged jumps,
wall time, and the energy that left the quasi-static bookkeeping by the end,
(W_ext - elastic - interface - dissipated - kinetic - viscous) / W_ext: zero for a path traced
without jumps; otherwise the energy released in jumps, in the free recoil of the stretched body
once its last bond has gone (viscous runs), or removed by the Newmark damping (dynamic runs).
Writes studies/out/stability.md and studies/out/stability.png (the column: force against grip
displacement per method).
"""

from __future__ import annotations

import argparse
import math
import pathlib
import time

from ngrve.physics.adhesion import AdhesionProblem
from ngrve.config import load_config
from ngrve.meshing import build_mesh, column_model
from ngrve.solve.protocol import run_protocol
from ngrve.runtime import task_manager

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"

METHODS = {
    "plain": ["solver.method=displacement", "solver.line_search=none", "solver.on_unstable=stop",
              "solver.tangent_reuse=0"],
    "damped": ["solver.method=displacement", "solver.on_unstable=stop"],
    "damped+jumps": ["solver.method=displacement"],
    "arclength": ["solver.method=arclength", "solver.snap_back=follow"],
    "riks": ["solver.method=arclength", "solver.arc_constraint=riks", "solver.snap_back=follow"],
    "dynamic": ["solver.method=dynamic"],
    "viscous": ["solver.method=displacement"],  # + cohesive.viscosity per case
}

COLUMN = dict(radius=1.0, length=10.0, h=0.125)
COLUMN_CONFIG = ["geometry.model=probe", "material.shear_modulus=0.005", "cohesive.preset=none",
                 "cohesive.work=1e-4", "cohesive.strength=1e-3", "cohesive.stiffness=1.0",
                 "cohesive.shear_ratio=0", "loading.preload=1e-5", "loading.max_step=0.02"]


def cases(fast: bool) -> dict[str, list[str]]:
    nominal = ["geometry.cell=axisym", "mesh.elements_per_radius=10"] if fast else \
        ["mesh.elements_per_radius=6"]
    return {"column": COLUMN_CONFIG, "column-smooth": COLUMN_CONFIG + ["cohesive.law=exponential"],
            "nominal": nominal}


def run(case: str, base: list[str], method: str) -> dict:
    overrides = base + METHODS[method]
    probe = load_config(None, base)
    if method == "viscous":
        eta = 0.01 * probe.cohesive.strength / probe.loading.speed
        overrides = overrides + [f"cohesive.viscosity={eta:.6g}"]
    config = load_config(None, overrides)
    t0 = time.perf_counter()
    with task_manager(config.solver.threads):
        model = column_model(**COLUMN) if case.startswith("column") else build_mesh(config)
        problem = AdhesionProblem(config, model)
        result = run_protocol(problem)
    wall = time.perf_counter() - t0
    h = result.history
    last = h[-1]
    stored = (last.elastic_energy + last.interface_energy + last.dissipated_energy
              + last.kinetic_energy + last.viscous_energy)
    work = max(r.external_work for r in h)
    return {
        "case": case, "method": method, "finished": result.completed, "reason": result.reason,
        "pull_off_force": result.pull_off_force, "pull_off_displacement": result.pull_off_displacement,
        "end_displacement": last.displacement, "steps": result.steps,
        "newton": result.newton_iterations, "factorizations": result.factorizations,
        "jumps": sum(r.jump for r in h), "wall": wall,
        "released": (last.external_work - stored) / work if work > 0 else math.nan,
        "viscous_share": last.viscous_energy / work if work > 0 else math.nan,
        "max_kinetic": max(r.kinetic_energy for r in h),
        "curve": ([r.displacement for r in h], [r.force for r in h]),
        "dofs": problem.field.ndof,
    }


def table(rows: list[dict]) -> str:
    lines = ["| case | method | finished | why it ended | pull-off (N) | vs arc-length | d at end (mm) "
             "| steps | Newton | factorisations | jumps | energy not accounted | wall s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    ref = {r["case"]: r["pull_off_force"] for r in rows if r["method"] == "arclength"}
    for r in rows:
        rel = r["pull_off_force"] / ref[r["case"]] - 1 if r["case"] in ref else math.nan
        lines.append(
            f"| {r['case']} | {r['method']} | {'yes' if r['finished'] else 'no'} | {r['reason']} | "
            f"{r['pull_off_force']:.5g} | {100 * rel:+.2f}% | {r['end_displacement']:.5g} | {r['steps']} | "
            f"{r['newton']} | {r['factorizations']} | {r['jumps']} | {100 * r['released']:.2f}% | "
            f"{r['wall']:.1f} |")
    return "\n".join(lines)


def figure(rows: list[dict], path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    styles = {"arclength": ("k", "-", 2.0), "riks": ("tab:gray", "--", 1.5), "damped+jumps": ("tab:red", "--", 1.2),
              "dynamic": ("tab:blue", ":", 1.5), "viscous": ("tab:green", "-.", 1.2),
              "damped": ("tab:orange", "-", 1.0), "plain": ("tab:purple", "-", 0.8)}
    for r in rows:
        if r["case"] != "column":
            continue
        color, ls, lw = styles[r["method"]]
        d, F = r["curve"]
        ax.plot(d, [1e3 * f for f in F], color=color, ls=ls, lw=lw,
                label=f"{r['method']} ({'finished' if r['finished'] else 'failed'}, {r['jumps']} jumps)")
    ax.set_xlabel("grip displacement d (mm)")
    ax.set_ylabel("force (mN)")
    ax.set_title("Snap-back column: displacement control jumps, arc-length turns back")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="axisymmetric nominal cell (CI)")
    args = parser.parse_args(argv)
    rows = []
    for case, base in cases(args.fast).items():
        for method in METHODS:
            rows.append(run(case, base, method))
    text = table(rows)
    print(text)
    OUT.mkdir(exist_ok=True)
    figure(rows, OUT / "stability.png")
    (OUT / "stability.md").write_text(
        "# Stability of the solution methods\n\n"
        f"{'Fast mode (axisymmetric nominal cell).' if args.fast else 'Nominal: wedge cell, 6 el/r.'}"
        " Pull-off relative to the arc-length run of the same case. Energy not accounted: "
        "(W_ext - elastic - interface - dissipated - kinetic - viscous) / W_ext at the end "
        "(jumps, free recoil after the last bond, Newmark damping).\n\n"
        f"{text}\n\n![column](stability.png)\n")
    return rows


if __name__ == "__main__":
    main()
