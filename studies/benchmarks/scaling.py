"""Cost of one tangent against DOFs: assembly, factorisation by each direct solver, back-
substitution, a Krylov solve preconditioned with an earlier factorisation, and an iterative
solve that factorises no tangent at all.

    python studies/benchmarks/scaling.py [--fast] [--threads N] [--timeout S] [--case LABEL=key=value,...]
                                         [--only LABEL:ROUTE ...] [--collect]

Cases (default): the periodic one-pillar cell at the draft preset (10 el/r), the standard
preset (rim band l / 2) and a rim band l / 2.83 (about 220k DOFs); the 3D probe (quarter,
R = 5 mm, czm3) at 0.1, 0.15 and 0.25 elements in the cohesive zone. In a new process per
route (so that its peak memory is its own), for each direct solver:
the tangent at first contact is assembled (median of 3) and factorised afresh; the body is
brought to equilibrium 0.5 um into contact (U_0, solved as a run solves it), where K(U_0) is
refactorised in place (``Update``, as a run does) and a back-substitution timed; the grip
moves 0.5 um further along the tangent of U_0 (the next step's tangent predictor), and the first
Newton correction there, with K(U_1), is solved by GMRES preconditioned with the factorisation
of K(U_0) to the relative tolerance 1e-6 (the "krylov" route of ``solver.linear``:
iterations, seconds). The cost of factorising depends on the sparsity
pattern, not on the state; the Krylov figure is that of one 0.5 um step's change. Peak memory is the process's high-water mark (the
mesh, the forms and the factorisation).

The iterative route (row "iterative", NGSolve's own solvers only): MINRES on the symmetric
indefinite Taylor-Hood tangent K (u, p), preconditioned block-diagonally (:func:`block_preconditioner`):

    P = diag(A_x^-1, A_y^-1, A_z^-1, mu M_p^-1 ~ Jacobi),
    A_i = int mu grad u_i . grad v_i dx (+ int K_c [g <= 0] u_z v_z ds on the pulled component),

each A_i^-1 a BDDC preconditioner (NGSolve's, wirebasket coarse problem solved directly), the
pressure block the inverse of the Schur complement's spectral equivalent, the pressure mass
over mu. P is made once, from the reference configuration and the contact set, and is never
refactorised; its set-up and one MINRES solve to the relative residual 1e-6 are timed: in
their own process, of the tangent predictor's system at first contact (no factorisation
made, so the peak memory is the route's own); and, in the sparsecholesky process, of the
Newton correction at U_1 above, with its error against the direct solve. The cases are the
cells with axis-aligned constraints only: on the wedge and triangle cells the inclined mirror
planes are a penalty of 1e6 mu / h on u . n (``adhesion.MIRROR_PENALTY``) that couples the
components, which a block-diagonal preconditioner does not see (MINRES does not converge in
2000 iterations on the wedge at 4 el/r).

Prints a table; writes studies/out/scaling.json and the table as scaling.md after every row
(a stopped run keeps its rows), and scaling.png (seconds per Newton iteration and peak memory
against DOFs, log-log) at the end. ``--only LABEL:ROUTE`` runs those and keeps the stored rows of the others;
``--collect`` writes the table and plot of the stored rows again. umfpack and pardiso are not run
at the largest levels (``ROUTES``). ``--fast``: the periodic cell at 4 el/r,
sparsecholesky and the iterative route (CI: the figures exist, a Krylov solve and MINRES
converge, and MINRES agrees with the direct solve).
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import statistics
import subprocess
import sys
import time

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"
_BAND = ["geometry.cell=periodic", "mesh.fidelity=custom", "mesh.elements_per_radius=10",
         "mesh.rim_band_inner=0.75", "mesh.rim_band_outer=1.5"]  # the standard preset's band
_PROBE = ["geometry.model=probe", "geometry.probe_symmetry=quarter", "mesh.fidelity=custom"]
CASES = {"periodic draft": ["geometry.cell=periodic", "mesh.fidelity=draft"],
         "periodic standard": ["geometry.cell=periodic", "mesh.fidelity=standard"],
         "periodic band l/2.83": _BAND + ["mesh.rim_band_elements=2.83"],
         "probe 0.1 el/zone": _PROBE + ["mesh.elements_in_cohesive_zone=0.1"],
         "probe 0.15 el/zone": _PROBE + ["mesh.elements_in_cohesive_zone=0.15"],
         "probe 0.25 el/zone": _PROBE + ["mesh.elements_in_cohesive_zone=0.25"]}
FAST = {"periodic 4 el/r": ["geometry.cell=periodic", "mesh.fidelity=custom", "mesh.elements_per_radius=4"]}
SOLVERS = ("sparsecholesky", "pardiso", "umfpack")
ITERATIVE = "iterative"
ETA = 1e-6
MINRES_MAXITER = 2000
STEP = 5e-4  # mm, the grip move to U_0 and on to U_1 (a run's first step, FIRST_STEP x max_step)


def block_preconditioner(p):
    """The block-diagonal preconditioner of the iterative route (module docstring) for the
    problem ``p`` at its current state: (operator, set-up seconds, the forms it refers to, to
    be kept alive with it). 3D cells only: the forms carry no axisymmetric volume weight."""
    import ngsolve as ng
    from ngsolve import ds, dx, grad

    t0 = time.perf_counter()
    space, mu = p.field.space, p.mu
    components = space.components
    in_contact = ng.IfPos(-p.interface.gap_cf, 1.0, 0.0)
    blocks = []
    for i, V in enumerate(components[:-1]):
        u, v = V.TnT()
        a = ng.BilinearForm(V, symmetric=True)
        a += mu * grad(u) * grad(v) * dx
        if i == p.pull:
            a += p.interface.penalty * in_contact * u * v * ds(definedon=p.region)
        pre = ng.Preconditioner(a, "bddc", coarsetype="direct")
        a.Assemble()
        blocks.append((a, pre))
    Q = components[-1]
    q, r = Q.TnT()
    mass = ng.BilinearForm(Q, symmetric=True)
    mass += (1 / mu) * q * r * dx
    mass.Assemble()
    operators = [pre.mat for _, pre in blocks] + [mass.mat.CreateSmoother(Q.FreeDofs())]
    P = None
    for i, B in enumerate(operators):
        E = ng.Embedding(space.ndof, space.Range(i))
        P = E @ B @ E.T if P is None else P + E @ B @ E.T
    project = ng.Projector(p.free, True)
    # the forms are returned too: the preconditioners refer to them
    return project @ P @ project, time.perf_counter() - t0, (blocks, mass)


def minres(mat, P, rhs, sol) -> tuple[int, float, bool]:
    """MINRES on ``mat`` preconditioned by ``P`` to ETA: (iterations, seconds, converged)."""
    from ngsolve.krylovspace import MinResSolver

    t0 = time.perf_counter()
    solver = MinResSolver(mat=mat, pre=P, tol=ETA, maxiter=MINRES_MAXITER)
    sol[:] = 0
    solver.Solve(rhs=rhs, sol=sol)
    return solver.iterations, time.perf_counter() - t0, solver.iterations < MINRES_MAXITER


def _peak_mib() -> float:
    """This process's peak resident memory so far (MiB)."""
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    return 0.0


def _assembled(config):
    """The problem of ``config`` (inside the caller's task manager) and the median of 3
    assemblies of its tangent at the reference state."""
    from ngrve.meshing import build_mesh
    from ngrve.physics.adhesion import AdhesionProblem

    p = AdhesionProblem(config, build_mesh(config))
    times = []
    for _ in range(3):
        t0 = time.perf_counter()
        p.form.AssembleLinearization(p.field.gfu.vec)
        times.append(time.perf_counter() - t0)
    return p, statistics.median(times)


def measure_iterative(sets: list[str], threads: int) -> dict:
    """The iterative route alone, in this process: no tangent is factorised."""
    import ngsolve as ng

    from ngrve.config import load_config
    from ngrve.runtime import task_manager

    config = load_config(None, sets + [f"solver.threads={threads}", "solver.compile=real"])
    with task_manager(threads):
        p, assemble = _assembled(config)
        form, vec = p.form, p.field.gfu.vec
        res, du = vec.CreateVector(), vec.CreateVector()
        form.Apply(vec, res)
        res.data += form.mat * p.grip_increment(-STEP)  # the tangent predictor's system
        res.data = ng.Projector(p.free, True) * res
        P, setup, _forms = block_preconditioner(p)
        its, seconds, ok = minres(form.mat, P, res, du)
        check = vec.CreateVector()
        check.data = res - form.mat * du
        check.data = ng.Projector(p.free, True) * check
        relative = ng.Norm(check) / ng.Norm(res)
    return {"dofs": p.field.ndof, "nze": form.mat.nze, "inverse": ITERATIVE,
            "assemble": assemble, "setup": setup, "minres": seconds if ok else None,
            "minres_iterations": its, "relative_residual": relative, "peak_mib": _peak_mib()}


def measure(sets: list[str], inverse: str, threads: int) -> dict:
    """The figures of one case and one direct solver, in this process."""
    from ngrve.config import load_config
    from ngrve.runtime import task_manager
    from ngrve.solve.linear import DirectSolver
    from ngrve.solve.solver import Solver

    config = load_config(None, sets + [f"solver.threads={threads}", "solver.compile=real",
                                       f"solver.inverse={inverse}", "solver.linear=krylov"])
    with task_manager(threads):
        p, assemble = _assembled(config)
        form, vec, free = p.form, p.field.gfu.vec, p.free
        res, du = vec.CreateVector(), vec.CreateVector()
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
        iterative = {}
        if inverse == "sparsecholesky":  # the iterative route on the same system, against K(U_1)^-1
            import ngsolve as ng

            res.data = ng.Projector(free, True) * res
            P, setup, _forms = block_preconditioner(p)
            x = vec.CreateVector()
            its, seconds, converged = minres(form.mat, P, res, x)
            inv.Update()
            du.data = inv * res
            x.data -= du
            iterative = {"u1_setup": setup, "u1_minres": seconds if converged else None,
                         "u1_minres_iterations": its, "u1_minres_error": ng.Norm(x) / ng.Norm(du)}
    return {"dofs": p.field.ndof, "nze": form.mat.nze, "inverse": inverse,
            "assemble": assemble, "residual": residual, "factor": fresh,
            "update": update, "back_substitution": back, "krylov": krylov if ok else None,
            "krylov_iterations": linear.krylov_last, "peak_mib": _peak_mib(), **iterative}


# the direct solvers slower than sparsecholesky at every size measured are not run at the
# largest levels (each would take a quarter of an hour there): pardiso factorises 1.5x and
# back-substitutes 6-9x slower, umfpack 1.5x and 2-6x (periodic draft / standard, 2 threads)
ROUTES = {"periodic standard": ("sparsecholesky", "pardiso", ITERATIVE),
          "periodic band l/2.83": ("sparsecholesky", ITERATIVE),
          "probe 0.15 el/zone": ("sparsecholesky", "pardiso", ITERATIVE),
          "probe 0.25 el/zone": ("sparsecholesky", ITERATIVE)}


def _run_one(label: str, route: str, args) -> dict:
    """One case and route in a process of its own: its row, or why it failed."""
    extra = [a for c in args.case for a in ("--case", c)] + (["--fast"] if args.fast else [])
    cmd = [sys.executable, __file__, "--one", label, route, "--threads", str(args.threads), *extra]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=args.timeout)
    except subprocess.TimeoutExpired:
        print(f"{label} {route}: over {args.timeout:g} s", flush=True)
        return {"case": label, "inverse": route, "failed": f"over {args.timeout:g} s"}
    if done.returncode != 0:
        print(f"{label} {route}: failed: {done.stderr.strip().splitlines()[-1:]}", flush=True)
        return {"case": label, "inverse": route, "failed": done.stderr[-500:]}
    row = {"case": label, **json.loads(done.stdout.strip().splitlines()[-1])}
    if route == ITERATIVE:
        print(f"{label:<20} {row['dofs']:>7d} {route:<15} assemble {row['assemble']:.3f} s  "
              f"set-up {row['setup']:.2f} s  minres {row['minres'] or float('nan'):.2f} s "
              f"({row['minres_iterations']} its)  peak {row['peak_mib']:.0f} MiB", flush=True)
    else:
        print(f"{label:<20} {row['dofs']:>7d} {route:<15} assemble {row['assemble']:.3f} s  "
              f"factor {row['factor']:.2f} s  update {row['update']:.2f} s  back "
              f"{row['back_substitution']:.3f} s  krylov {row['krylov'] or float('nan'):.2f} s "
              f"({row['krylov_iterations']} its)  peak {row['peak_mib']:.0f} MiB", flush=True)
    return row


def _write(rows: list[dict], threads: int) -> dict:
    report = {"threads": threads, "eta": ETA, "rows": rows}
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "scaling.json").write_text(json.dumps(report, indent=1))
    (OUT / "scaling.md").write_text(f"# Cost of one tangent against DOFs ({threads} thread(s))\n\n"
                                    + table(rows) + "\n")
    return report


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fast", action="store_true")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=900.0, help="s per case and solver")
    ap.add_argument("--case", action="append", default=[], help="LABEL=key=value,key=value")
    ap.add_argument("--only", action="append", default=[],
                    help="LABEL:ROUTE to run (repeatable); the rows of studies/out/scaling.json "
                         "for other cases and routes are kept")
    ap.add_argument("--collect", action="store_true",
                    help="write the table and plot of studies/out/scaling.json again, running nothing")
    ap.add_argument("--one", nargs=2, help=argparse.SUPPRESS)  # (internal) LABEL INVERSE
    args = ap.parse_args(argv)
    if args.collect:
        report = json.loads((OUT / "scaling.json").read_text())
        _write(report["rows"], report["threads"])
        print(table(report["rows"]))
        _plot(report["rows"], OUT / "scaling.png")
        return report
    cases = dict(FAST if args.fast else CASES)
    for c in args.case:
        label, _, sets = c.partition("=")
        cases[label] = sets.split(",")
    if args.one:
        label, route = args.one
        row = (measure_iterative(cases[label], args.threads) if route == ITERATIVE
               else measure(cases[label], route, args.threads))
        print(json.dumps(row))
        return {}
    if args.only:
        plan = [tuple(o.rsplit(":", 1)) for o in args.only]
        unknown = [lab for lab, _ in plan if lab not in cases]
        if unknown:
            raise SystemExit(f"--only: unknown case(s) {unknown} (cases: {', '.join(cases)})")
        old = json.loads((OUT / "scaling.json").read_text())["rows"] if (OUT / "scaling.json").exists() else []
        rows = [r for r in old if (r["case"], r["inverse"]) not in plan]
    else:
        default = ("sparsecholesky", ITERATIVE) if args.fast else SOLVERS + (ITERATIVE,)
        plan = [(label, route) for label in cases for route in
                (default if args.fast else ROUTES.get(label, default))]
        rows = []
    for label, route in plan:
        rows.append(_run_one(label, route, args))
        _write(rows, args.threads)  # after every row: a stopped run keeps its rows
    rows.sort(key=lambda r: (list(cases).index(r["case"]) if r["case"] in cases else len(cases),
                             (SOLVERS + (ITERATIVE,)).index(r["inverse"])))
    report = _write(rows, args.threads)
    print(table(rows))
    _plot(rows, OUT / "scaling.png")
    return report


def per_newton(row: dict, krylov: bool = False) -> float | None:
    """Seconds of one Newton iteration's linear algebra by a row's route, assembly included:
    a refactorisation and back-substitution (direct), one GMRES solve preconditioned with an
    earlier factorisation (``krylov``: solver.linear = "krylov", the default from 10000 DOFs),
    or one MINRES solve (iterative, its set-up made once per run and not counted)."""
    if row.get("inverse") == ITERATIVE:
        return row["assemble"] + row["minres"] if row.get("minres") else None
    if krylov:
        return row["assemble"] + row["krylov"] if row.get("krylov") else None
    return row["assemble"] + row["update"] + row["back_substitution"]


def table(rows: list[dict]) -> str:
    """The rows as a markdown table, and the fastest route per case."""
    lines = ["| case | DOFs | route | assemble s | factor s (fresh / in place) | back-subst. s | "
             "Krylov s (its) | iterative set-up s | MINRES s (its) | per Newton s | peak MiB |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    best = {}
    for r in rows:
        if "dofs" not in r:
            lines.append(f"| {r['case']} | | {r['inverse']} | failed: {str(r['failed'])[-60:].strip()} "
                         "| | | | | | |")
            continue
        t = per_newton(r)
        for route, seconds in ((r["inverse"], t), (f"{r['inverse']} + Krylov", per_newton(r, True))):
            if seconds is not None and seconds < best.get(r["case"], (math.inf, ""))[0]:
                best[r["case"]] = (seconds, route)
        if r["inverse"] == ITERATIVE:
            lines.append(f"| {r['case']} | {r['dofs']} | iterative | {r['assemble']:.3f} | | | | "
                         f"{r['setup']:.2f} | {r['minres'] or math.nan:.2f} ({r['minres_iterations']}) | "
                         f"{t or math.nan:.2f} | {r['peak_mib']:.0f} |")
            continue
        krylov = f"{r['krylov']:.3f} ({r['krylov_iterations']})" if r.get("krylov") else "-"
        lines.append(f"| {r['case']} | {r['dofs']} | {r['inverse']} | {r['assemble']:.3f} | "
                     f"{r['factor']:.2f} / {r['update']:.2f} | {r['back_substitution']:.3f} | {krylov} | "
                     f"| | {t:.2f} | {r['peak_mib']:.0f} |")
    lines += ["", "Per Newton: assembly + refactorisation in place + back-substitution (direct), "
              "assembly + MINRES (iterative); \"+ Krylov\": assembly + GMRES preconditioned with "
              "the factorisation of an earlier tangent (solver.linear = \"krylov\").", "",
              "| case | fastest route per Newton iteration | s |", "|---|---|---|"]
    lines += [f"| {case} | {route} | {t:.2f} |" for case, (t, route) in best.items()]
    u1 = [r for r in rows if r.get("u1_minres_iterations")]
    if u1:
        lines += ["", "The iterative route at U_1 (0.5 um into contact), against K(U_1)^-1:", "",
                  "| case | DOFs | MINRES its | s | error |", "|---|---|---|---|---|"]
        lines += [f"| {r['case']} | {r['dofs']} | {r['u1_minres_iterations']} | "
                  f"{r['u1_minres'] or math.nan:.2f} | {r['u1_minres_error']:.1e} |" for r in u1]
    return "\n".join(lines)


def _plot(rows, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if "dofs" in r]
    fig, (ax, mem) = plt.subplots(1, 2, figsize=(11, 4.5))
    colour = {route: f"C{i}" for i, route in enumerate(SOLVERS + (ITERATIVE, "krylov"))}
    for model, marker in (("periodic", "o"), ("probe", "s"), ("wedge", "^")):
        mine = [r for r in ok if r["case"].startswith(model)]
        if not mine:
            continue
        for inverse in SOLVERS + (ITERATIVE,):
            pts = sorted((r["dofs"], per_newton(r), r["peak_mib"]) for r in mine
                         if r["inverse"] == inverse and per_newton(r))
            if pts:
                x, t, m = zip(*pts)
                ax.loglog(x, t, marker + "-", color=colour[inverse], label=f"{model}: {inverse}")
                mem.loglog(x, m, marker + "-", color=colour[inverse], label=f"{model}: {inverse}")
        pts = sorted((r["dofs"], per_newton(r, True)) for r in mine
                     if r["inverse"] == "sparsecholesky" and r.get("krylov"))
        if pts:
            ax.loglog(*zip(*pts), marker + ":", color=colour["krylov"],
                      label=f"{model}: Krylov on an old factorisation")
    ax.set_xlabel("DOFs")
    ax.set_ylabel("s per Newton iteration (assembly + solve)")
    mem.set_xlabel("DOFs")
    mem.set_ylabel("peak memory of the process (MiB)")
    for a in (ax, mem):
        a.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    mem.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
