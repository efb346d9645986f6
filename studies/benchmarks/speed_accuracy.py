"""Speed against accuracy for the nominal pull-off: which model and mesh to pick for a given error.

    python studies/benchmarks/speed_accuracy.py [--fast] [--reuse]

Configuration 5 with czm3 (gap reading), default solver, one run at a time on all cores (the
wall times are this machine's). Models and meshes:

- ``uniform``: n elements along the pillar radius, no rim band: the wedge cell (exact, 1/12
  pillar) at 4, 5, 6, 7.071, 8 and 10 (5, 7.071, 10 grow by sqrt 2), the triangle
  (1/2 pillar, the paper's RVE) and periodic (one pillar) cells at 4 (same force per pillar,
  more DOFs: what the exact symmetry cell saves), the axisymmetric cell of equal area (an
  approximation) at 5, 10, 20, 40 with P2/P1 and at 5, 10, 20 with P3/P2 elements;
- ``band``: 10 el/r and the rim band of the fidelity presets (n elements in min(fillet, l) from
  0.75 l inside to 1.5 l outside the rim): axisym n = 1, 2, 4, 8, 16, wedge n = 1, 2, 4.

The rows of the ``mesh.fidelity`` presets are marked (draft = uniform 10, standard = band 2,
reference = band 8 on the axisymmetric cell and band 4 on the 3D cells). Errors are |F / F_ref -
1| against the converged references stored in studies/data/references.json
(``fidelity_references``): the hexagonal cells (wedge, triangle, periodic) share the wedge's,
the axisymmetric cell has its own, and its distance from the hexagonal one is the error of the
axisymmetric approximation. Each uniform family's own Richardson estimate (from its three finest
levels that grow by one ratio, when the differences shrink monotonically with an observed order
of at least MIN_ORDER) is listed for comparison. The Pareto front (no other run both faster and
more accurate) is marked. Writes studies/out/speed_accuracy.md and speed_accuracy.png (error
against wall time; wall time against DOFs).
``--fast`` (CI): axisymmetric P2 at 10, 20, 40 el/r and band 2, and the wedge at 4 el/r.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import pathlib
import time

from ngrve import estimate as mesh_estimate
from ngrve.config import load_config
from ngrve.io.results import open_history
from ngrve.simulate import simulate
from ngrve.sizing import FIDELITY_BAND_WIDTH, FIDELITY_BANDS

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"
WEDGE_LEVELS = (4, 5, 6, round(5 * math.sqrt(2), 3), 8, 10)
FULL = ([("uniform", "wedge", 2, n) for n in WEDGE_LEVELS]
        + [("uniform", "triangle", 2, 4), ("uniform", "periodic", 2, 4)]
        + [("uniform", "axisym", 2, n) for n in (5, 10, 20, 40)]
        + [("uniform", "axisym", 3, n) for n in (5, 10, 20)]
        + [("band", "axisym", 2, n) for n in (1, 2, 4, 8, 16)]
        + [("band", "wedge", 2, n) for n in (1, 2, 4)])
FAST = [("uniform", "axisym", 2, n) for n in (10, 20, 40)] + [("band", "axisym", 2, 2), ("uniform", "wedge", 2, 4)]
REFERENCES = pathlib.Path(__file__).resolve().parents[1] / "data" / "references.json"


def fidelity_reference(cell: str) -> tuple[float, float]:
    """(value, error bar) in N per pillar of the converged nominal pull-off of ``cell``'s kind
    ("axisym", or the hexagonal cells: the wedge's), studies/data/references.json."""
    ref = json.loads(REFERENCES.read_text())["fidelity_references"]["axisym" if cell == "axisym" else "wedge"]
    return float(ref["value"]), float(ref["error_bar"])


def preset_of(config) -> str:
    """The mesh.fidelity preset whose mesh ``config`` has, or "" (the presets' one home is
    :mod:`ngrve.sizing`)."""
    for name in FIDELITY_BANDS:
        preset = load_config(None, [f"geometry.cell={config.geometry.cell}", f"mesh.fidelity={name}"]).mesh
        if dataclasses.replace(preset, fidelity="custom") == config.mesh:
            return name
    return ""


def run(family: str, cell: str, order: int, n: float, reuse: bool = False) -> dict:
    folder = OUT / "speed_accuracy"
    folder.mkdir(parents=True, exist_ok=True)
    if family == "uniform":
        path = folder / f"{cell}-p{order}-{n:g}.h5"
        mesh = [f"mesh.order={order}", f"mesh.elements_per_radius={n}"]
    else:
        path = folder / f"{cell}-band{n:g}.h5"
        inner, outer = FIDELITY_BAND_WIDTH
        mesh = [f"mesh.rim_band_elements={n}", f"mesh.rim_band_inner={inner}", f"mesh.rim_band_outer={outer}"]
    config = load_config(None, [f"geometry.cell={cell}", *mesh, "output.snapshot_every=0", f"output.file={path}"])
    row = {"family": family, "cell": cell, "order": order, "n": n, "preset": preset_of(config)}
    if reuse and path.exists() and (h := open_history(path)).complete:
        s = h.summary
        reason = s.get("reason", "")
        reason = reason.decode() if isinstance(reason, bytes) else str(reason)
        return row | {"dofs": int(s["dofs"]), "pull_off_force": h.pull_off_force, "finished": reason == "separated",
                      "reason": reason, "steps": int(s["steps"]), "newton": int(s["newton_iterations"]),
                      "factorizations": int(s["factorizations"]), "wall": float(s["wall_time_total"])}
    t0 = time.perf_counter()
    sim = simulate(config)
    r = sim.result
    return row | {"dofs": sim.dofs, "pull_off_force": r.pull_off_force, "finished": r.completed, "reason": r.reason,
                  "steps": r.steps, "newton": r.newton_iterations, "factorizations": r.factorizations,
                  "wall": time.perf_counter() - t0}


def pareto(rows: list[dict]) -> list[dict]:
    """The finished rows that no other finished row beats on both wall time and error."""
    ok = [r for r in rows if r["finished"]]
    return sorted((r for r in ok if not any(o["wall"] <= r["wall"] and o["error"] <= r["error"]
                                            and (o["wall"], o["error"]) != (r["wall"], r["error"]) for o in ok)),
                  key=lambda r: r["wall"])


# the lowest observed order taken for an extrapolation: the pull-off converges at least as fast
# as the rim's square-root singularity allows; a lower one means the levels are not yet in the
# asymptotic range (and 1 / (q^p - 1) would put the reference many last differences away)
MIN_ORDER = 0.5


def richardson(levels: list[tuple[float, float]]) -> tuple[float, float | None, str]:
    """(reference, observed order or None, how) from (n, F) levels: the Richardson estimate
    of :func:`ngrve.estimate.richardson` from the three finest whose n grow by one ratio (2, or
    sqrt 2), if their order is at least MIN_ORDER; else the finest run."""
    e = mesh_estimate.richardson(levels, MIN_ORDER)
    extrapolated = math.isfinite(e.estimate)
    if e.monotone is None:
        how = f"finest ({max(levels)[0]:g} el/r)"
    else:
        (n1, _), (n2, _), (n3, _) = e.levels
        family = f"{n1:g}/{n2:g}/{n3:g}"
        if extrapolated:
            how = f"Richardson from {family} el/r, p = {e.order:.2f}"
        elif e.monotone:
            how = f"finest ({n3:g} el/r; {family} give p = {e.order:.2f}, below {MIN_ORDER}: not yet asymptotic)"
        else:
            how = f"finest ({n3:g} el/r; {family} do not converge monotonically)"
    return e.reference, e.order if extrapolated else None, how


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
    refs = {"hexagonal": fidelity_reference("wedge"), "axisym": fidelity_reference("axisym")}
    families = {}
    for r in ok:
        if r["family"] == "uniform":
            families.setdefault(f"{r['cell']} P{r['order']}", []).append((r["n"], r["pull_off_force"]))
    extrapolations = {k: richardson(v) for k, v in families.items() if len(v) >= 3}
    for r in rows:
        ref = refs["axisym" if r["cell"] == "axisym" else "hexagonal"][0]
        r["error"] = abs(r["pull_off_force"] / ref - 1) if r["finished"] else math.nan
        r["error_vs_hexagonal"] = abs(r["pull_off_force"] / refs["hexagonal"][0] - 1) if r["finished"] else math.nan
    front = pareto(rows)
    lines = ["| cell | mesh | preset | DOFs | pull-off (mN) | error vs its reference | vs hexagonal reference "
             "| steps | Newton | factorisations | wall s | Pareto |", "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        mesh = f"P{r['order']} {r['n']:g} el/r" if r["family"] == "uniform" else f"band {r['n']:g}"
        lines.append(f"| {r['cell']} | {mesh} | {r['preset']} | {r['dofs']} | {1e3 * r['pull_off_force']:.5f} | "
                     f"{100 * r['error']:.2f}% | {100 * r['error_vs_hexagonal']:.2f}% | {r['steps']} | "
                     f"{r['newton']} | {r['factorizations']} | {r['wall']:.1f} | {'yes' if r in front else ''} |")
    lines += [""] + [f"- reference {k}: {1e3 * v[0]:.5f} +- {1e3 * v[1]:.5f} mN (studies/data/references.json, "
                     f"fidelity_references)" for k, v in refs.items()]
    lines += [f"- {k} family's own estimate: {1e3 * v[0]:.5f} mN ({v[2]})" for k, v in extrapolations.items()]
    lines += [f"- not finished: {r['cell']} {r['family']} {r['n']:g} ({r['reason']})" for r in rows if not r["finished"]]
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
    figure(rows, front)
    (OUT / "speed_accuracy.md").write_text(
        "# Speed against accuracy (nominal pull-off, czm3)\n\n"
        + (f"{len(rows)} runs, {sum(r['wall'] for r in rows):.0f} s in all (figures from their histories), "
           "run one at a time." if args.reuse else f"{len(rows)} runs in {wall:.0f} s, one at a time.")
        + f"{' Fast mode.' if args.fast else ''}\n\n{text}\n\n![chart](speed_accuracy.png)\n")
    return {"rows": rows, "references": refs, "extrapolations": extrapolations, "pareto": front,
            "cost_exponent": slope, "wall": wall}


def figure(rows, front) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    groups = sorted({(r["family"], r["cell"], r["order"]) for r in rows})
    for family, cell, order in groups:
        sel = sorted((r for r in rows if (r["family"], r["cell"], r["order"]) == (family, cell, order)
                      and r["finished"]), key=lambda r: r["n"])
        if not sel:
            continue
        label = f"{cell} P{order}" if family == "uniform" else f"{cell} band"
        a1.plot([r["wall"] for r in sel], [max(100 * r["error"], 1e-3) for r in sel], "o-", label=label)
        for r in sel:
            a1.annotate(r["preset"] or f"{r['n']:g}", (r["wall"], max(100 * r["error"], 1e-3)), fontsize=7)
        a2.plot([r["dofs"] for r in sel], [r["wall"] for r in sel], "o-", label=label)
    if front:
        a1.plot([r["wall"] for r in front], [max(100 * r["error"], 1e-3) for r in front], "k--", lw=0.8,
                label="Pareto front")
        a1.plot([r["wall"] for r in front], [max(100 * r["error"], 1e-3) for r in front], "ko", mfc="none", ms=10)
    a1.set_xscale("log"); a1.set_yscale("log")
    a1.set_xlabel("wall time (s)"); a1.set_ylabel("error of the pull-off vs converged reference (%)")
    a1.set_title("accuracy against cost (labels: el/r, band n or preset)")
    a2.set_xscale("log"); a2.set_yscale("log")
    a2.set_xlabel("DOFs"); a2.set_ylabel("wall time (s)"); a2.set_title("cost of one run")
    for a in (a1, a2):
        a.grid(alpha=0.3, which="both"); a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "speed_accuracy.png", dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
