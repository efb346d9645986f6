"""Cost of one tangent against DOFs: assembly, factorisation by each direct solver, back-
substitution, and a Krylov solve preconditioned with an earlier factorisation.

    python studies/benchmarks/scaling.py [--fast] [--threads N] [--timeout S] [--case LABEL=key=value,...]

For each case (default: the periodic one-pillar cell at 6 el/r, the draft preset (10 el/r) and
the standard preset), in a new process per direct solver (so that its peak memory is its own):
the tangent at first contact is assembled (median of 3) and factorised afresh; the body is
brought to equilibrium 0.5 um into contact (U_0, solved as a run solves it), where K(U_0) is
refactorised in place (``Update``, as a run does) and a back-substitution timed; the grip
moves 0.5 um further along the tangent of U_0 (the next step's tangent predictor), and the first
Newton correction there, with K(U_1), is solved by GMRES preconditioned with the factorisation
of K(U_0) to the relative tolerance 1e-6 (the "krylov" route of ``solver.linear``:
iterations, seconds). The cost of factorising depends on the sparsity
pattern, not on the state; the Krylov figure is that of one 0.5 um step's change. Peak memory is the process's high-water mark (the
mesh, the forms and the factorisation).

Prints a table and writes studies/out/scaling.json and scaling.png (seconds against DOFs,
log-log). ``--fast``: the wedge cell at 4 el/r, sparsecholesky only (CI: the figures exist and
a Krylov solve converges).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import statistics
import subprocess
import sys
import time

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"
CASES = {"periodic 6 el/r": ["geometry.cell=periodic", "mesh.elements_per_radius=6"],
         "periodic draft": ["geometry.cell=periodic", "mesh.fidelity=draft"],
         "periodic standard": ["geometry.cell=periodic", "mesh.fidelity=standard"]}
FAST = {"wedge 4 el/r": ["mesh.elements_per_radius=4"]}
SOLVERS = ("sparsecholesky", "pardiso", "umfpack")
ETA = 1e-6
STEP = 5e-4  # mm, the grip move to U_0 and on to U_1 (a run's first step, FIRST_STEP x max_step)


def measure(sets: list[str], inverse: str, threads: int) -> dict:
    """The figures of one case and one direct solver, in this process."""
    from ngrve.config import load_config
    from ngrve.meshing import build_mesh
    from ngrve.physics.adhesion import AdhesionProblem
    from ngrve.runtime import task_manager
    from ngrve.solve.linear import DirectSolver
    from ngrve.solve.solver import Solver

    config = load_config(None, sets + [f"solver.threads={threads}", "solver.compile=real",
                                       f"solver.inverse={inverse}", "solver.linear=krylov"])
    with task_manager(threads):
        p = AdhesionProblem(config, build_mesh(config))
        form, vec, free = p.form, p.field.gfu.vec, p.free
        res, du = vec.CreateVector(), vec.CreateVector()
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            form.AssembleLinearization(vec)
            times.append(time.perf_counter() - t0)
        form.Apply(vec, res)
        t0 = time.perf_counter()
        form.Apply(vec, res)
        residual = time.perf_counter() - t0
        t0 = time.perf_counter()
        inv = form.mat.Inverse(free, inverse=inverse)
        fresh = time.perf_counter() - t0
        # U_0: equilibrium STEP into contact, solved as a run solves it (krylov route)
        solver = Solver(p)
        solver.set_grip(-STEP)
        if not solver.solve().converged:
            raise RuntimeError("no equilibrium at U_0")
        form.AssembleLinearization(vec)
        t0 = time.perf_counter()
        inv.Update()  # refactorised in place at U_0, as a run does
        update = time.perf_counter() - t0
        form.Apply(vec, res)
        du.data = inv * res
        t0 = time.perf_counter()
        du.data = inv * res
        back = time.perf_counter() - t0
        # U_1: STEP further along the tangent of U_0 (the tangent predictor of the next step);
        # the first Newton correction there, by GMRES preconditioned with K(U_0)'s factorisation
        increment = p.grip_increment(-2 * STEP)
        res.data += form.mat * increment
        du.data = inv * res
        vec.data += increment - du
        form.AssembleLinearization(vec)
        form.Apply(vec, res)
        linear = DirectSolver(inverse)
        linear.pre = inv
        t0 = time.perf_counter()
        ok = linear.krylov(form.mat, res, du, ETA, 60)
        krylov = time.perf_counter() - t0
    peak = 0
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            peak = int(line.split()[1]) / 1024
    return {"dofs": p.field.ndof, "nze": form.mat.nze, "inverse": inverse,
            "assemble": statistics.median(times), "residual": residual, "factor": fresh,
            "update": update, "back_substitution": back, "krylov": krylov if ok else None,
            "krylov_iterations": linear.krylov_last, "peak_mib": peak}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fast", action="store_true")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=900.0, help="s per case and solver")
    ap.add_argument("--case", action="append", default=[], help="LABEL=key=value,key=value")
    ap.add_argument("--one", nargs=2, help=argparse.SUPPRESS)  # (internal) LABEL INVERSE
    args = ap.parse_args(argv)
    cases = dict(FAST if args.fast else CASES)
    for c in args.case:
        label, _, sets = c.partition("=")
        cases[label] = sets.split(",")
    if args.one:
        print(json.dumps(measure(cases[args.one[0]], args.one[1], args.threads)))
        return {}
    solvers = ("sparsecholesky",) if args.fast else SOLVERS
    rows = []
    for label, sets in cases.items():
        for inverse in solvers:
            extra = [a for c in args.case for a in ("--case", c)] + (["--fast"] if args.fast else [])
            cmd = [sys.executable, __file__, "--one", label, inverse, "--threads",
                   str(args.threads), *extra]
            try:
                done = subprocess.run(cmd, capture_output=True, text=True, timeout=args.timeout)
            except subprocess.TimeoutExpired:
                print(f"{label} {inverse}: over {args.timeout:g} s", flush=True)
                rows.append({"case": label, "inverse": inverse, "failed": f"over {args.timeout:g} s"})
                continue
            if done.returncode != 0:
                print(f"{label} {inverse}: failed: {done.stderr.strip().splitlines()[-1:]}", flush=True)
                rows.append({"case": label, "inverse": inverse, "failed": done.stderr[-500:]})
                continue
            row = {"case": label, **json.loads(done.stdout.strip().splitlines()[-1])}
            rows.append(row)
            print(f"{label:<20} {row['dofs']:>7d} {inverse:<15} assemble {row['assemble']:.3f} s  "
                  f"factor {row['factor']:.2f} s  update {row['update']:.2f} s  back "
                  f"{row['back_substitution']:.3f} s  krylov {row['krylov'] or float('nan'):.2f} s "
                  f"({row['krylov_iterations']} its)  peak {row['peak_mib']:.0f} MiB", flush=True)
    report = {"threads": args.threads, "eta": ETA, "rows": rows}
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "scaling.json").write_text(json.dumps(report, indent=1))
    _plot(rows, OUT / "scaling.png")
    return report


def _plot(rows, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if "dofs" in r]
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for inverse in SOLVERS:
        pts = sorted((r["dofs"], r["update"]) for r in ok if r["inverse"] == inverse)
        if pts:
            ax.loglog(*zip(*pts), "o-", label=f"{inverse}: refactorisation")
    for key, label, style in (("assemble", "assembly", "s--"), ("back_substitution", "back-substitution", "^--"),
                              ("krylov", "Krylov solve (sparsecholesky)", "d-")):
        pts = sorted((r["dofs"], r[key]) for r in ok if r["inverse"] == "sparsecholesky" and r[key])
        if pts:
            ax.loglog(*zip(*pts), style, label=label)
    ax.set_xlabel("DOFs")
    ax.set_ylabel("s per tangent")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
