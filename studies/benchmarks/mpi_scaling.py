"""Strong scaling of one run over MPI ranks (:mod:`ngrve.parallel`) against one process.

    python studies/benchmarks/mpi_scaling.py [--fast] [--repeats N] [--ranks 2,3] [--set KEY=VALUE ...]

The same ``ngrve run`` (default: the nominal wedge at ``mesh.fidelity = "standard"``, 7348 DOFs)
as one process with 1 and with all cores' threads, and under ``mpirun -np N`` for each N of
``--ranks`` (one thread per rank), each repeated ``--repeats`` times (the median wall time is
quoted), one after another with nothing else running. Every variant must give the same
pull-off force; its steps and Newton iterations are printed beside it.

Rank 0 of NGSolve's distributed meshes holds no elements: with N ranks N - 1 assemble, and
``masterinverse`` gathers every tangent to rank 0, which builds its sparse matrix and
factorises it afresh (no refactorisation in place), while the others wait. So the run splits
into a part that is divided among the N - 1 workers, P (assembly, residuals, the interface
history: the kinds ``assemble``, ``residual`` and ``interface`` of the one-thread run's
profile), and a serial part S (everything else). Fitted to the 2-rank run (one worker,
T_2 = S + P), the model T_N = S + P / (N - 1) projects 16 and 64 ranks; its floor S is what no
number of ranks removes.

Writes studies/out/mpi_scaling.json and mpi_scaling.md. ``--fast``: the axisymmetric cell, one
repeat, 2 ranks (CI: the distributed run gives the one-process pull-off).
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

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"
DEFAULT_CASE = ["mesh.fidelity=standard"]
FAST_CASE = ["geometry.cell=axisym"]
PARALLEL_KINDS = ("assemble", "residual", "interface")  # divided among the workers
PROJECTED = (16, 64)


def _mpirun() -> str:
    beside = pathlib.Path(sys.executable).parent / "mpirun"
    return str(beside) if beside.exists() else "mpirun"


def variants(ranks: list[int], cores: int) -> list[dict]:
    """(label, ranks, threads per rank) of each variant: one process first."""
    out = [{"label": "1 process, 1 thread", "ranks": 1, "threads": 1}]
    if cores > 1:
        out.append({"label": f"1 process, {cores} threads", "ranks": 1, "threads": cores})
    out += [{"label": f"{n} ranks, 1 thread each", "ranks": n, "threads": 1} for n in ranks]
    return out


def run_once(variant: dict, case: list[str], folder: pathlib.Path, k: int) -> dict:
    """One ``ngrve run`` of ``case`` as ``variant``: wall time (s, the whole command) and its
    history's figures."""
    from ngrve.io.results import open_history

    out = folder / f"{variant['ranks']}r{variant['threads']}t-{k}.h5"
    sets = [a for c in case + [f"solver.threads={variant['threads']}"] for a in ("--set", c)]
    cmd = [sys.executable, "-m", "ngrve", "run", *sets, "-o", str(out)]
    if variant["ranks"] > 1:
        cmd = [_mpirun(), "-np", str(variant["ranks"]), *cmd]
    env = {**os.environ, "OMP_NUM_THREADS": str(variant["threads"])}
    t0 = time.perf_counter()
    done = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if done.returncode != 0 or not out.exists():
        raise RuntimeError(f"{variant['label']}: ngrve run failed ({done.returncode}): {done.stderr[-400:]}")
    h = open_history(out)
    kinds: dict[str, float] = {}  # seconds by kind of work over the phases (rank 0's)
    for phase in h.profile.values():
        for kind, value in phase.items():
            if kind not in ("tries", "accepted", "total") and isinstance(value, (int, float)):
                kinds[kind] = kinds.get(kind, 0.0) + float(value)
    return {"wall": wall, "pull_off_force": h.pull_off_force, "dofs": int(h.attrs["dofs"]),
            "steps": h.steps, "newton": int(h.summary["newton_iterations"]), "profile": kinds}


def project(rows: list[dict]) -> dict | None:
    """S and P of the module docstring from the one-thread run's profile and the 2-rank run,
    and T_N at the PROJECTED rank counts (None without a 2-rank row)."""
    one = next(r for r in rows if r["ranks"] == 1 and r["threads"] == 1)
    two = next((r for r in rows if r["ranks"] == 2), None)
    if two is None:
        return None
    P = sum(one["profile"].get(k, 0.0) for k in PARALLEL_KINDS)
    S = two["wall"] - P
    return {"parallel_s": P, "serial_s": S,
            "projected": {n: S + P / (n - 1) for n in PROJECTED},
            "measured": {r["ranks"]: r["wall"] for r in rows if r["ranks"] > 1}}


def table(rows: list[dict], model: dict | None, case: list[str]) -> str:
    one = rows[0]["wall"]
    lines = [f"# One run over MPI ranks against one process (`ngrve run --set {' --set '.join(case)}`)", "",
             "| variant | DOFs | pull-off (mN) | steps | Newton | wall s (median) | runs | vs 1 process, 1 thread |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['label']} | {r['dofs']} | {1e3 * r['pull_off_force']:.6f} | {r['steps']} | "
                     f"{r['newton']} | {r['wall']:.1f} | {r['repeats']} | {r['wall'] / one:.2f} |")
    if model:
        lines += ["", f"Model T_N = S + P / (N - 1): P = {model['parallel_s']:.1f} s (assembly, residuals, "
                  f"interface of the one-thread run), S = T_2 - P = {model['serial_s']:.1f} s."]
        for n, t in model["projected"].items():
            lines.append(f"- {n} ranks: {t:.1f} s projected ({t / one:.2f} x one process, one thread)")
        for n, t in model["measured"].items():
            if n > 2:
                lines.append(f"- {n} ranks: model {model['serial_s'] + model['parallel_s'] / (n - 1):.1f} s, "
                             f"measured {t:.1f} s (more ranks than cores here)")
    return "\n".join(lines) + "\n"


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="axisymmetric cell, one repeat, 2 ranks")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--ranks", default="2,3", help="comma-separated rank counts (> 1)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args(argv)
    from ngrve.runtime import cores

    case = (FAST_CASE if args.fast else DEFAULT_CASE) + args.overrides
    repeats = 1 if args.fast else args.repeats
    ranks = [2] if args.fast else [int(n) for n in args.ranks.split(",") if n]
    if any(n < 2 for n in ranks):
        raise SystemExit(f"--ranks: each must be >= 2, got {args.ranks!r}")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for variant in variants(ranks, 1 if args.fast else cores()):
            runs = [run_once(variant, case, pathlib.Path(tmp), k) for k in range(repeats)]
            row = {**variant, **{k: runs[0][k] for k in ("pull_off_force", "dofs", "steps", "newton", "profile")},
                   "wall": statistics.median(r["wall"] for r in runs), "walls": [r["wall"] for r in runs],
                   "repeats": repeats}
            rows.append(row)
            print(f"{row['label']:28s} {row['wall']:8.1f} s  pull-off {1e3 * row['pull_off_force']:.6f} mN, "
                  f"{row['steps']} steps, {row['newton']} Newton", flush=True)
    model = project(rows)
    report = {"case": case, "rows": rows, "model": model}
    OUT.mkdir(exist_ok=True)
    (OUT / "mpi_scaling.json").write_text(json.dumps(report, indent=1))
    text = table(rows, model, case)
    (OUT / "mpi_scaling.md").write_text(text)
    print(text)
    return report


if __name__ == "__main__":
    main()
