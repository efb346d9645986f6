"""Cohesive-law verification on the nominal RVE (paper Sec. 3.1.2, Fig. 5).

    python studies/verification/rve_verification.py [--fast] [--workers N]

Configuration 5 (s = 0.256 mm gap reading, h = 0.070 mm) with the four presets over a range of
meshes as wide as the paper's (it went from 2 to 40 elements in its cohesive-zone length, about 4
to 80 along the pillar radius by its own measure; SPEC "Mesh measure"): the axisymmetric cell at
4, 6, 8, 10, 14, 20, 28 and 40 elements along the radius (cheap: 2D), and the wedge cell, the
exact hexagonal cell, at the paper's 6, 8 and 10. Hillerborg lengths l = E* w / sigma^2 against
the pillar radius a = 0.070 mm: czm1 0.034 (l/a = 0.49), czm2 0.142 (2.0), czm3 0.0089 (0.13),
czm4 0.015 (0.21). The paper's findings: czm1 and czm2 disagree (their zone is not small against
a, so the law's shape matters), czm3 and czm4 agree within its 10% criterion (7.6%).
Writes studies/out/rve_verification.md and rve_fig5.png, runs under studies/out/rve/.
``--fast`` (CI): the axisymmetric cell at 4 and 8 elements along the radius.

Converged values (not in fast mode; ``--converged-only`` runs just these): each law on the
axisymmetric cell at the ``mesh.fidelity`` presets standard and reference (rim band of
min(fillet, l) / 2 and / 8), the reference's pull-off ± its change from the standard as its
mesh error; the law comparisons then carry both bars, and each row of the mesh table gets
its error against its law's converged axisymmetric value.
"""

from __future__ import annotations

import argparse
import pathlib
import time

from ngrve.config import load_config
from ngrve.simulate import simulate
from ngrve.sweep import sweep

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"
PRESETS = ("czm1", "czm2", "czm3", "czm4")
MESHES = {"axisym": {False: (4, 6, 8, 10, 14, 20, 28, 40), True: (4, 8)},
          "wedge": {False: (6, 8, 10), True: ()}}


def run_cell(cell: str, meshes, workers: int | None) -> list[dict]:
    folder = OUT / "rve" / f"{cell}-{'-'.join(map(str, meshes))}"
    folder.mkdir(parents=True, exist_ok=True)
    study = folder / "study.toml"
    study.write_text("\n".join([
        "[base.geometry]", f'cell = "{cell}"', "[base.solver]", "threads = 1",
        "[base.output]", "snapshot_every = 0", "[vary]",
        f'"cohesive.preset" = {list(PRESETS)}', f'"mesh.elements_per_radius" = {list(meshes)}', ""]))
    rows = sweep(study, folder, workers=workers)
    for r in rows:
        r["cell"] = cell
    return rows


def converged() -> dict[str, dict]:
    """Each law on the axisymmetric cell at the standard and reference presets:
    {preset: {"value": F_reference, "error": |F_reference - F_standard|, "finished": ...,
    "length": l (mm)}} (N)."""
    folder = OUT / "rve" / "axisym-converged"
    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    for p in PRESETS:
        forces, done, dofs = {}, True, 0
        for f in ("standard", "reference"):
            config = load_config(None, ["geometry.cell=axisym", f"cohesive.preset={p}", f"mesh.fidelity={f}",
                                        "solver.threads=1", "output.snapshot_every=0",
                                        f"output.file={folder / f'{p}-{f}.h5'}"])
            sim = simulate(config)
            forces[f], done, dofs = sim.result.pull_off_force, done and sim.result.completed, sim.dofs
        out[p] = {"value": forces["reference"], "error": abs(forces["reference"] - forces["standard"]),
                  "standard": forces["standard"], "finished": done, "dofs": dofs,
                  "length": config.cohesive.cohesive_zone_length(config.E_star)}
    return out


def _ratio(a: dict, b: dict) -> tuple[float, float]:
    """|a / b - 1| and its bar from the two mesh errors (relative errors added)."""
    r = a["value"] / b["value"]
    return abs(r - 1), r * (a["error"] / a["value"] + b["error"] / b["value"])


def converged_lines(conv: dict[str, dict]) -> list[str]:
    lines = ["| law | l (mm) | DOFs (reference) | converged pull-off (mN) ± mesh error | standard preset (mN) |",
             "|---|---|---|---|---|"]
    for p, c in conv.items():
        lines.append(f"| {p} | {c['length']:.3g} | {c['dofs']} | {1e3 * c['value']:.5f} ± {1e3 * c['error']:.5f} | "
                     f"{1e3 * c['standard']:.5f} |")
    lines.append("")
    for a, b in (("czm1", "czm2"), ("czm3", "czm4")):
        d, bar = _ratio(conv[a], conv[b])
        lines.append(f"- converged, {a} vs {b}: {100 * d:.2f}% ± {100 * bar:.2f}%")
    return lines


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="axisymmetric cell at 4 and 8 el/r (CI)")
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--converged-only", action="store_true", help="only the converged values")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    rows = []
    for cell in ("axisym", "wedge"):
        meshes = MESHES[cell][args.fast]
        if meshes and not args.converged_only:
            rows += run_cell(cell, meshes, args.workers)
    conv = {} if args.fast else converged()
    wall = time.perf_counter() - t0
    F = {(r["cell"], r["cohesive.preset"], int(r["mesh.elements_per_radius"])): float(r["pull_off_force"])
         for r in rows if r["status"] != "failed" and r.get("reason") == "separated"}
    lines = ["| cell | el/r | " + " | ".join(f"{p} (mN)" for p in PRESETS) + " | czm1 vs czm2 | czm3 vs czm4 |",
             "|---|---|" + "---|" * (len(PRESETS) + 2)]
    findings = {}
    for cell in ("axisym", "wedge"):
        for n in MESHES[cell][args.fast] if rows else ():
            vals = [F.get((cell, p, n)) for p in PRESETS]
            cells = [f"{1e3 * v:.4f}" if v else "failed" for v in vals]
            if cell == "axisym" and conv:
                cells = [c if not v else f"{c} ({100 * (v / conv[p]['value'] - 1):+.1f}%)"
                         for c, v, p in zip(cells, vals, PRESETS)]
            d12 = abs(vals[0] / vals[1] - 1) if vals[0] and vals[1] else float("nan")
            d34 = abs(vals[2] / vals[3] - 1) if vals[2] and vals[3] else float("nan")
            findings[(cell, n)] = {"czm1 vs czm2": d12, "czm3 vs czm4": d34}
            lines.append(f"| {cell} | {n} | " + " | ".join(cells) + f" | {100 * d12:.1f}% | {100 * d34:.1f}% |")
    failed = [r for r in rows if r["status"] == "failed" or r.get("reason") != "separated"]
    if conv:
        lines += ["", "Axisymmetric rows: in brackets the error against the law's converged value below.", "",
                  "Converged (axisymmetric cell, the reference preset ± its change from the standard):", "",
                  *converged_lines(conv)]
    text = "\n".join(lines)
    print(text)
    if rows:
        figure(F, args.fast)
    (OUT / "rve_verification.md").write_text(
        "# Cohesive-law verification on the nominal RVE (Fig. 5)\n\n"
        f"{len(rows)} runs ({len(failed)} not separated) in {wall:.0f} s. Paper: czm1 and czm2 disagree "
        "(cohesive zone longer than the pillar radius); czm3 and czm4 within 10% (7.6%).\n\n"
        f"{text}\n\n![fig5](rve_fig5.png)\n")
    return {"rows": rows, "forces": F, "findings": findings, "wall": wall, "failed": failed, "converged": conv}


def figure(F, fast: bool) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for p, marker in zip(PRESETS, "osD^"):
        for cell, ls in (("axisym", "-"), ("wedge", "--")):
            pts = sorted((n, f) for (c, q, n), f in F.items() if c == cell and q == p)
            if pts:
                ax.plot([n for n, _ in pts], [1e3 * f for _, f in pts], marker=marker, ls=ls,
                        label=f"{p}, {cell}")
    ax.set_xscale("log")
    ax.set_xlabel("elements along the pillar radius")
    ax.set_ylabel("pull-off force per pillar (mN)")
    ax.set_title("Fig. 5: nominal RVE, cohesive laws against mesh")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(OUT / "rve_fig5.png", dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
