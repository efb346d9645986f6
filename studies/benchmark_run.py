"""Where the wall time of one run goes: mesh, set-up (forms), assembly, factorisation, solves.

    python studies/benchmark_run.py [--fast] [--set table.key=value ...]

Runs the nominal configuration (or the one given by --set) once per direct solver
(sparsecholesky, pardiso, umfpack; pardiso needs the ``fast`` extra) and prints, per solver,
the total and per-Newton-iteration times; writes studies/out/benchmark_run.md. ``--fast`` uses the
axisymmetric cell at 10 elements along the radius (a few seconds) and is what CI runs.
"""

from __future__ import annotations

import argparse
import pathlib
import time

from ngrve.adhesion import AdhesionProblem
from ngrve.config import load_config
from ngrve.meshing import build_mesh
from ngrve.protocol import run_protocol
from ngrve.runtime import task_manager

OUT = pathlib.Path(__file__).parent / "out"


def measure(config) -> dict:
    t0 = time.perf_counter()
    with task_manager(config.solver.threads):
        model = build_mesh(config)
        t1 = time.perf_counter()
        problem = AdhesionProblem(config, model)
        t2 = time.perf_counter()
        result = run_protocol(problem)
    t3 = time.perf_counter()
    timings = problem.linear.timings
    return {
        "inverse": problem.linear.name, "dofs": problem.field.ndof,
        "pull_off_force": result.pull_off_force, "reason": result.reason,
        "steps": result.steps, "newton": result.newton_iterations,
        "factorizations": result.factorizations,
        # the path before softening (displacement steps), where the solver cannot pick a branch
        "pre_softening": [(r.displacement, r.force) for r in result.history
                          if r.phase == "compress" or r.damaged_area == 0.0],
        "mesh": t1 - t0, "setup": t2 - t1, "protocol": t3 - t2, "total": t3 - t0, **timings,
    }


def main(argv=None) -> list[dict]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="axisymmetric cell, for CI")
    parser.add_argument("--set", dest="overrides", action="append", default=[])
    args = parser.parse_args(argv)
    base = ["geometry.cell=axisym"] if args.fast else []
    rows = []
    for inverse in ("sparsecholesky", "pardiso", "umfpack"):
        config = load_config(None, base + args.overrides + [f"solver.inverse={inverse}"])
        try:
            rows.append(measure(config))
        except Exception as exc:  # a solver that is not installed is reported, not fatal
            rows.append({"inverse": inverse, "reason": f"unavailable: {exc}"})
    lines = ["| inverse | DOFs | pull-off (N) | steps | Newton | mesh s | setup s | assemble s | "
             "factor s | solve s | residual s | total s | per Newton (ms): assemble / factor |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "total" not in r:
            lines.append(f"| {r['inverse']} | {r['reason']} |")
            continue
        n = max(r["newton"], 1)
        lines.append(f"| {r['inverse']} | {r['dofs']} | {r['pull_off_force']:.5g} | {r['steps']} | "
                     f"{r['newton']} | {r['mesh']:.2f} | {r['setup']:.2f} | {r['assemble']:.2f} | "
                     f"{r['factor']:.2f} | {r['solve']:.2f} | {r['residual']:.2f} | {r['total']:.2f} | "
                     f"{1e3 * r['assemble'] / n:.1f} / {1e3 * r['factor'] / n:.1f} |")
    table = "\n".join(lines)
    print(table)
    OUT.mkdir(exist_ok=True)
    (OUT / "benchmark_run.md").write_text(f"# Wall-time split of one run\n\n{table}\n")
    return rows


if __name__ == "__main__":
    main()
