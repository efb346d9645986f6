"""Speed against accuracy for the nominal pull-off: which model to pick for a given error.

    python studies/benchmarks/speed_accuracy.py [--fast]

Configuration 5 with czm3 (gap reading), default solver, one run at a time on all cores (the
wall times are this machine's). Models: the wedge cell (exact, 1/12 pillar) at 4, 5, 6, 7.071,
8, 10, 14.142 and 20 elements along the pillar radius (5, 7.071, 10, 14.142, 20 grow by sqrt 2),
the triangle (1/2 pillar, the paper's RVE) and periodic (one pillar) cells at 4 (same force per
pillar, more DOFs: what the exact symmetry cell saves), and the axisymmetric cell of equal area
(an approximation) at 5, 10, 20, 40 with P2/P1 and at 5, 10, 20 with P3/P2 elements.

References by Richardson extrapolation from each family's three finest levels that grow by one
ratio q (sqrt 2 or 2), F_ref = F_3 + (F_3 - F_2) / (q^p - 1), p = log_q((F_1 - F_2) / (F_2 - F_3))
(when the differences shrink monotonically with p >= MIN_ORDER = 0.5; otherwise the finest run
is the reference and the table says so): the hexagonal cells share the wedge's (exact cells:
the same force per pillar up to their own meshes' error), the axisymmetric cell has its own,
and its distance from the hexagonal reference is the error of the axisymmetric approximation.
Where the axisymmetric family gives no extrapolation, its reference is the finest rim-band run
stored in studies/data/references.json (``axisym_nominal_rim_band``, 0.875 um elements at the
rim, finer than any run here), not the finest run of the family itself (which would have no
error by construction). Errors are |F - F_ref| / F_ref. Writes studies/out/speed_accuracy.md and
speed_accuracy.png (error against wall time; wall time against DOFs).
``--fast`` (CI): axisymmetric P2 at 10, 20, 40 and the wedge at 4.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import time

from ngrve.config import load_config
from ngrve.io.results import open_history
from ngrve.simulate import simulate

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"
WEDGE_LEVELS = (4, 5, 6, round(5 * math.sqrt(2), 3), 8, 10, round(10 * math.sqrt(2), 3), 20)
FULL = ([("wedge", 2, n) for n in WEDGE_LEVELS]
        + [("triangle", 2, 4), ("periodic", 2, 4)]
        + [("axisym", 2, n) for n in (5, 10, 20, 40)] + [("axisym", 3, n) for n in (5, 10, 20)])
FAST = [("axisym", 2, n) for n in (10, 20, 40)] + [("wedge", 2, 4)]
REFERENCES = pathlib.Path(__file__).resolve().parents[1] / "data" / "references.json"
STORED_AXISYM = "axisym_nominal_rim_band"


def stored_reference(name: str) -> float:
    """A pull-off (N per pillar) stored in studies/data/references.json."""
    return float(json.loads(REFERENCES.read_text())[name]["pull_off_force"])


def run(cell: str, order: int, n: int, reuse: bool = False) -> dict:
    folder = OUT / "speed_accuracy"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{cell}-p{order}-{n}.h5"
    config = load_config(None, [f"geometry.cell={cell}", f"mesh.order={order}",
                                f"mesh.elements_per_radius={n}", "output.snapshot_every=0",
                                f"output.file={path}"])
    if reuse and path.exists() and (h := open_history(path)).complete:
        s = h.summary
        reason = s.get("reason", "")
        reason = reason.decode() if isinstance(reason, bytes) else str(reason)
        return {"cell": cell, "order": order, "n": n, "dofs": int(s["dofs"]),
                "pull_off_force": h.pull_off_force, "finished": reason == "separated", "reason": reason,
                "steps": int(s["steps"]), "newton": int(s["newton_iterations"]),
                "factorizations": int(s["factorizations"]), "wall": float(s["wall_time_total"])}
    t0 = time.perf_counter()
    sim = simulate(config)
    r = sim.result
    return {"cell": cell, "order": order, "n": n, "dofs": sim.dofs, "pull_off_force": r.pull_off_force,
            "finished": r.completed, "reason": r.reason, "steps": r.steps, "newton": r.newton_iterations,
            "factorizations": r.factorizations, "wall": time.perf_counter() - t0}


# the lowest observed order taken for an extrapolation: the pull-off converges at least as fast
# as the rim's square-root singularity allows; a lower one means the levels are not yet in the
# asymptotic range (and 1 / (q^p - 1) would put the reference many last differences away)
MIN_ORDER = 0.5


def richardson(levels: list[tuple[float, float]]) -> tuple[float, float | None, str]:
    """(reference, observed order or None, how) from (n, F) levels; uses the three finest whose
    n grow by one ratio q (2, or sqrt 2): F_ref = F_3 + (F_3 - F_2) / (q^p - 1) with
    q^p = (F_1 - F_2) / (F_2 - F_3), if p >= MIN_ORDER; else the finest run."""
    levels = sorted(levels)
    for k in range(len(levels) - 1, 1, -1):
        (n1, F1), (n2, F2), (n3, F3) = levels[k - 2], levels[k - 1], levels[k]
        q = n3 / n2
        if q > 1.3 and abs(n2 / n1 / q - 1) < 1e-3:
            d12, d23 = F1 - F2, F2 - F3
            if d12 * d23 > 0 and abs(d23) < abs(d12):
                p = math.log(d12 / d23) / math.log(q)
                if p < MIN_ORDER:
                    return F3, None, (f"finest ({n3:g} el/r; {n1:g}/{n2:g}/{n3:g} give p = {p:.2f}, "
                                      f"below {MIN_ORDER}: not yet asymptotic)")
                return (F3 + (F3 - F2) / (q**p - 1), p,
                        f"Richardson from {n1:g}/{n2:g}/{n3:g} el/r, p = {p:.2f}")
            return F3, None, f"finest ({n3:g} el/r; {n1:g}/{n2:g}/{n3:g} do not converge monotonically)"
    n, F = levels[-1]
    return F, None, f"finest ({n:g} el/r)"


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="axisym P2 at 5/10/20 and the wedge at 4 (CI)")
    parser.add_argument("--reuse", action="store_true",
                        help="take complete histories already in studies/out/speed_accuracy/ (their summaries)")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    rows = [run(*case, reuse=args.reuse) for case in (FAST if args.fast else FULL)]
    wall = time.perf_counter() - t0
    ok = [r for r in rows if r["finished"]]
    refs = {}
    hexagonal = [(r["n"], r["pull_off_force"]) for r in ok if r["cell"] == "wedge" and r["order"] == 2]
    refs["hexagonal"] = richardson(hexagonal) if hexagonal else (math.nan, None, "none")
    for order in (2, 3):
        levels = [(r["n"], r["pull_off_force"]) for r in ok if r["cell"] == "axisym" and r["order"] == order]
        if levels:
            refs[f"axisym P{order}"] = richardson(levels)
    # the axisymmetric reference: a Richardson estimate (P3 preferred), else the stored rim-band run
    extrapolated = [k for k in ("axisym P3", "axisym P2") if k in refs and refs[k][1] is not None]
    if extrapolated:
        ax_key = extrapolated[0]
    else:
        ax_key = "axisym stored"
        refs[ax_key] = (stored_reference(STORED_AXISYM), None,
                        f"studies/data/references.json: {STORED_AXISYM}")
    ax_ref = refs[ax_key][0]
    for r in rows:
        ref = ax_ref if r["cell"] == "axisym" else refs["hexagonal"][0]
        r["error"] = abs(r["pull_off_force"] / ref - 1) if r["finished"] else math.nan
        r["error_vs_hexagonal"] = abs(r["pull_off_force"] / refs["hexagonal"][0] - 1)
    lines = ["| cell | order | el/r | DOFs | pull-off (mN) | error vs its reference | vs hexagonal reference "
             "| steps | Newton | factorisations | wall s |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['cell']} | P{r['order']} | {r['n']:g} | {r['dofs']} | {1e3 * r['pull_off_force']:.5f} | "
                     f"{100 * r['error']:.2f}% | {100 * r['error_vs_hexagonal']:.2f}% | {r['steps']} | "
                     f"{r['newton']} | {r['factorizations']} | {r['wall']:.1f} |")
    lines += [""] + [f"- reference {k}: {1e3 * v[0]:.5f} mN ({v[2]})" for k, v in refs.items()]
    lines.append(f"- the axisymmetric rows are measured against the {ax_key} reference")
    lines += [f"- not finished: {r['cell']} P{r['order']} {r['n']} el/r ({r['reason']})" for r in rows if not r["finished"]]
    if len(ok) > 2:
        import numpy as np

        x = np.log([r["dofs"] for r in ok])
        y = np.log([r["wall"] for r in ok])
        slope = float(np.polyfit(x, y, 1)[0])
        lines.append(f"- wall time grows as DOFs^{slope:.2f} over these runs (all cells)")
    else:
        slope = math.nan
    text = "\n".join(lines)
    print(text)
    OUT.mkdir(exist_ok=True)
    figure(rows)
    (OUT / "speed_accuracy.md").write_text(
        "# Speed against accuracy (nominal pull-off, czm3)\n\n"
        + (f"{len(rows)} runs, {sum(r['wall'] for r in rows):.0f} s in all (figures from their histories), "
           "run one at a time." if args.reuse else f"{len(rows)} runs in {wall:.0f} s, one at a time.")
        + f"{' Fast mode.' if args.fast else ''}\n\n{text}\n\n![chart](speed_accuracy.png)\n")
    return {"rows": rows, "references": refs, "cost_exponent": slope, "wall": wall}


def figure(rows) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    groups = sorted({(r["cell"], r["order"]) for r in rows})
    for cell, order in groups:
        sel = sorted((r for r in rows if (r["cell"], r["order"]) == (cell, order) and r["finished"]),
                     key=lambda r: r["n"])
        if not sel:
            continue
        label = f"{cell} P{order}"
        a1.plot([r["wall"] for r in sel], [max(100 * r["error"], 1e-4) for r in sel], "o-", label=label)
        for r in sel:
            a1.annotate(f"{r['n']:g}", (r["wall"], max(100 * r["error"], 1e-4)), fontsize=7)
        a2.plot([r["dofs"] for r in sel], [r["wall"] for r in sel], "o-", label=label)
    a1.set_xscale("log"); a1.set_yscale("log")
    a1.set_xlabel("wall time (s)"); a1.set_ylabel("error of the pull-off vs reference (%)")
    a1.set_title("accuracy against cost (labels: el/r)")
    a2.set_xscale("log"); a2.set_yscale("log")
    a2.set_xlabel("DOFs"); a2.set_ylabel("wall time (s)"); a2.set_title("cost of one run")
    for a in (a1, a2):
        a.grid(alpha=0.3, which="both"); a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "speed_accuracy.png", dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
