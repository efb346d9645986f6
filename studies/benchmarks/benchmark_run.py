"""Where the wall time of one run goes: mesh, set-up (forms), assembly, factorisation, solves.

    python studies/benchmarks/benchmark_run.py [--fast] [--set table.key=value ...] [--repeats N]

Runs the nominal configuration (or the one given by --set) once per direct solver
(sparsecholesky, pardiso, umfpack; pardiso needs the ``fast`` extra) and prints, per solver,
the total and per-Newton-iteration times. Then the run as a user starts it: ``ngrve run`` in a
new process, ``--repeats`` times (default 3; the median is quoted), whose set-up includes
compiling the bulk energy (from ccache where NGSolve's ``ngscxx`` finds it: the report says
whether it did). Writes studies/out/benchmark_run.md and benchmark_run.json (the medians).
``--fast`` uses the axisymmetric cell at 10 elements along the radius (a few seconds) with one
repeat and is what CI runs.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

from ngrve.physics.adhesion import AdhesionProblem
from ngrve.config import load_config
from ngrve.meshing import build_mesh
from ngrve.solve.protocol import Protocol
from ngrve.runtime import task_manager

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"


def measure(config) -> dict:
    t0 = time.perf_counter()
    with task_manager(config.solver.threads):
        model = build_mesh(config)
        t1 = time.perf_counter()
        problem = AdhesionProblem(config, model)
        t2 = time.perf_counter()
        protocol = Protocol(problem)
        result = protocol.run()
    t3 = time.perf_counter()
    linear = protocol.solver.linear
    timings = linear.timings
    return {
        "inverse": linear.name, "dofs": problem.field.ndof,
        "pull_off_force": result.pull_off_force, "reason": result.reason,
        "steps": result.steps, "newton": result.newton_iterations,
        "factorizations": result.factorizations,
        # the path before softening (displacement steps), where the solver cannot pick a branch
        "pre_softening": [(r.displacement, r.force) for r in result.history
                          if r.phase == "compress" or r.damaged_area == 0.0],
        "mesh": t1 - t0, "setup": t2 - t1, "protocol": t3 - t2, "total": t3 - t0, **timings,
    }


def fresh_run(overrides: list[str]) -> dict:
    """``ngrve run`` in a new process: the wall time of the process (imports, meshing, set-up
    with the compilation of the bulk energy, the run, the history file) and the run's summary."""
    from ngrve.io.results import open_history

    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "run.h5"
        command = [sys.executable, "-m", "ngrve", "run", *[a for o in overrides for a in ("--set", o)],
                   "-o", str(path)]
        t0 = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True, text=True)
        process = time.perf_counter() - t0
        s = open_history(path).summary
    return {"process": process, "run": float(s["wall_time_total"]), "setup": float(s["setup_time"]),
            "pull_off_force": float(s["pull_off_force"]), "dofs": int(s["dofs"]),
            "factorizations": int(s["factorizations"])}


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="axisymmetric cell, one repeat, for CI")
    parser.add_argument("--set", dest="overrides", action="append", default=[])
    parser.add_argument("--repeats", type=int, default=0, help="fresh-process runs (default 3, --fast 1)")
    args = parser.parse_args(argv)
    repeats = args.repeats or (1 if args.fast else 3)
    if repeats < 1:
        raise SystemExit(f"--repeats: {repeats} (allowed: >= 1)")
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
    fresh = [fresh_run(base + args.overrides) for _ in range(repeats)]
    medians = {k: statistics.median(r[k] for r in fresh) for k in ("process", "run", "setup")}
    # ngscxx calls ccache when /usr/bin/ccache exists (see README)
    medians.update(repeats=repeats, ccache=os.path.exists("/usr/bin/ccache"), dofs=fresh[0]["dofs"],
                   config=base + args.overrides)
    lines += ["", f"`ngrve run` in a new process, {repeats} time(s) (ccache "
              f"{'found' if medians['ccache'] else 'not found'} by ngscxx):", "",
              "| # | DOFs | pull-off (N) | factorisations | set-up s (compilation included) | run s | "
              "process s |", "|---|---|---|---|---|---|---|"]
    lines += [f"| {k + 1} | {r['dofs']} | {r['pull_off_force']:.5g} | {r['factorizations']} | "
              f"{r['setup']:.1f} | {r['run']:.1f} | {r['process']:.1f} |" for k, r in enumerate(fresh)]
    lines.append(f"| median | | | | {medians['setup']:.1f} | {medians['run']:.1f} | "
                 f"{medians['process']:.1f} |")
    table = "\n".join(lines)
    print(table)
    OUT.mkdir(exist_ok=True)
    (OUT / "benchmark_run.md").write_text(f"# Wall-time split of one run\n\n{table}\n")
    (OUT / "benchmark_run.json").write_text(json.dumps(medians, indent=1) + "\n")
    return {"solvers": rows, "fresh": fresh, "medians": medians}


if __name__ == "__main__":
    main()
