"""Smooth sphere-on-flat verification (paper Sec. 3.1.1, Figs. 4 and 6).

    python studies/verification/smooth_verification.py [--fast | --large]

A compliant spherical cap (radius R = geometry.probe_radius = 1 mm, an input: the paper does not
give its probe) is pressed 0.2 mm onto the rigid flat and pulled off, with czm1 and czm2 at 1, 3
and 5 elements in the cohesive-zone length l = E* w / sigma^2 (0.034 and 0.142 mm; SPEC "Mesh
measure"), axisymmetric (exact for this geometry). ``--large``: the paper's 1 mm indentation on
a 5 mm probe (contact radius about 2.4 mm): the contact peels element by element, each a small
snap-back that the arc length traces, so a mesh level costs about 10-25 times the 1 mm probe's
(czm1 at 1 element in l: 952 steps, 194 s here). The paper's criteria: pull-off within 5%
between meshes of one law (it found 1% between 3 and 5 elements) and within 10% between the
laws (4.1% at 3 elements). References: JKR (3/2) pi w R, DMT 2 pi w R and the Maugis-Dugdale
pull-off at each law's Maugis parameter (ngrve.reference; note a0/R = 0.35 here, beyond the
small-contact assumption of all three). The 3D quarter model runs once (czm2, 1 element in
the cohesive zone) to show it agrees with the axisymmetric one at the same mesh measure.
Writes studies/out/smooth_verification.md, smooth_fig4.png, smooth_fig6.png and the runs under
studies/out/smooth/ (smooth-large/, smooth-fast/). ``--fast`` (CI): 1 and 2 elements in the
cohesive zone, no 3D run.
"""

from __future__ import annotations

import argparse
import pathlib
import time

from ngrve import reference
from ngrve.config import load_config
from ngrve.simulate import simulate

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"
PROBE = {"large": ["geometry.probe_radius=5", "geometry.probe_height=5", "loading.indentation=1.0",
                   "loading.max_step=0.02"],
         "small": ["geometry.probe_radius=1", "geometry.probe_height=1", "loading.indentation=0.2",
                   "loading.max_step=0.01"]}
MESHES = {False: (1, 3, 5), True: (1, 2)}  # elements in the cohesive-zone length


def folder_of(fast: bool, large: bool = False) -> pathlib.Path:
    return OUT / ("smooth-fast" if fast else "smooth-large" if large else "smooth")


def run(preset: str, n: float, symmetry: str = "axisym", fast: bool = False, large: bool = False) -> dict:
    folder = folder_of(fast, large)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{symmetry}-{preset}-{n:g}.h5"
    base = ["geometry.model=probe", "loading.preload=0"] + PROBE["large" if large else "small"]
    config = load_config(None, base + [f"cohesive.preset={preset}", f"geometry.probe_symmetry={symmetry}",
                                       f"mesh.elements_in_cohesive_zone={n}", f"output.file={path}"])
    t0 = time.perf_counter()
    sim = simulate(config)
    r = sim.result
    return {"preset": preset, "n": n, "symmetry": symmetry, "pull_off_force": r.pull_off_force,
            "finished": r.completed, "reason": r.reason, "dofs": sim.dofs,
            "steps": r.steps, "wall": time.perf_counter() - t0,
            "jumps": sum(x.jump for x in r.history),
            "curve": ([x.displacement for x in r.history], [x.force for x in r.history]),
            "config": config}


def references(config) -> dict[str, float]:
    c = config.cohesive
    R, w, E = config.geometry.probe_radius, c.work, config.E_star
    return {"JKR": reference.jkr_pull_off(w, R), "DMT": reference.dmt_pull_off(w, R),
            "Maugis-Dugdale": reference.maugis_dugdale_pull_off(c.strength, R, w, E),
            "lambda": reference.maugis_parameter(c.strength, R, w, E),
            "a0/R": reference.jkr_zero_load_radius(w, R, E) / R}


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="1 and 2 elements in l, no 3D (CI)")
    parser.add_argument("--large", action="store_true", help="5 mm probe pressed 1 mm (slow)")
    args = parser.parse_args(argv)
    meshes = MESHES[args.fast]
    t0 = time.perf_counter()
    rows = [run(p, n, fast=args.fast, large=args.large) for p in ("czm1", "czm2") for n in meshes]
    if not args.fast:
        rows.append(run("czm2", 1, "quarter", large=args.large))
    wall = time.perf_counter() - t0
    by = {(r["preset"], r["n"], r["symmetry"]): r for r in rows}
    lines = ["| model | preset | elements in l | DOFs | steps | pull-off (mN) | vs finest of the law "
             "| JKR (mN) | Maugis-Dugdale (mN) | lambda | wall s |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    findings = {}
    for r in rows:
        ref = references(r["config"])
        finest = by[(r["preset"], meshes[-1], "axisym")]["pull_off_force"]
        lines.append(f"| {r['symmetry']} | {r['preset']} | {r['n']:g} | {r['dofs']} | {r['steps']} | "
                     f"{1e3 * r['pull_off_force']:.4f} | {100 * (r['pull_off_force'] / finest - 1):+.2f}% | "
                     f"{1e3 * ref['JKR']:.4f} | {1e3 * ref['Maugis-Dugdale']:.4f} | {ref['lambda']:.2f} | "
                     f"{r['wall']:.1f} |")
    for p in ("czm1", "czm2"):
        F = [by[(p, n, "axisym")]["pull_off_force"] for n in meshes]
        findings[f"{p} last two meshes"] = abs(F[-1] / F[-2] - 1)
    mid = meshes[1]
    findings["czm1 vs czm2"] = abs(by[("czm1", mid, "axisym")]["pull_off_force"]
                                   / by[("czm2", mid, "axisym")]["pull_off_force"] - 1)
    if ("czm2", 1, "quarter") in by:
        findings["quarter vs axisym (czm2, 1 el)"] = abs(by[("czm2", 1, "quarter")]["pull_off_force"]
                                                         / by[("czm2", 1, "axisym")]["pull_off_force"] - 1)
    text = "\n".join(lines)
    summary = "\n".join(f"- {k}: {100 * v:.2f}%" for k, v in findings.items())
    print(text)
    print(summary)
    figures(rows, meshes)
    (OUT / "smooth_verification.md").write_text(
        "# Smooth sphere-on-flat verification (Figs. 4, 6)\n\n"
        f"{'Fast mode: ' if args.fast else ''}{'R = 5 mm, pressed 1 mm' if args.large else 'R = 1 mm, pressed 0.2 mm'}, axisymmetric; "
        f"{len(rows)} runs in {wall:.0f} s. The paper: 1% between "
        "3 and 5 elements, 4.1% between czm1 and czm2 at 3 elements (criteria 5% and 10%).\n\n"
        f"{text}\n\n{summary}\n\n![fig4](smooth_fig4.png)\n![fig6](smooth_fig6.png)\n")
    return {"rows": rows, "findings": findings, "wall": wall}


def figures(rows, meshes) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for p, marker in (("czm1", "o"), ("czm2", "s")):
        sel = [r for r in rows if r["preset"] == p and r["symmetry"] == "axisym"]
        ax.plot([r["n"] for r in sel], [1e3 * r["pull_off_force"] for r in sel], marker=marker, label=p)
    ref = references(rows[0]["config"])
    ax.axhline(1e3 * ref["JKR"], color="k", ls="--", lw=1, label="JKR (3/2) pi w R")
    ax.set_xlabel("elements in the cohesive-zone length")
    ax.set_ylabel("pull-off force (mN)")
    ax.set_xticks(list(meshes))
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title("Fig. 4: smooth contact, pull-off against mesh")
    fig.tight_layout()
    fig.savefig(OUT / "smooth_fig4.png", dpi=120)
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
    for ax, p in zip(axes, ("czm1", "czm2")):
        for r in rows:
            if r["preset"] == p:
                d, F = r["curve"]
                ax.plot(d, [1e3 * f for f in F], label=f"{r['symmetry']}, {r['n']:g} el")
        ax.set_title(f"Fig. 6: {p}")
        ax.set_xlabel("grip displacement (mm)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("force (mN, tensile +)")
    fig.tight_layout()
    fig.savefig(OUT / "smooth_fig6.png", dpi=120)
    plt.close("all")


if __name__ == "__main__":
    main()
