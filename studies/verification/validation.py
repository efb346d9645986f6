"""Validation arithmetic of the paper (Sec. 3.2, Fig. 7): RVE and smooth model against experiment.

    python studies/verification/validation.py [--fast] [--experiments FILE.csv]

The paper compares the peak pull-off of its half-pillar RVE, scaled by

- 2 (one pillar),
- 252 (the 126 pillars in the contact area): about 400% error,
- 80 (40 pillars on the contact perimeter at the peak, upper bound): 60%,
- 40 (20 perimeter pillars, lower bound): 19%, the experiment lying between the two bounds,

and its smooth sphere-on-flat model (scaled by 4 from its quarter; ngrve's is axisymmetric and
gives the whole force) at 5 elements in the cohesive zone: 27% (czm1) and 22% (czm2).
The measured forces are not in the paper: they are read from ``studies/data/experiments.csv``,
which ships clearly labelled PLACEHOLDERS (the micro-pillared one derived from the paper's own
ratios, 25 pillar forces) for users to replace with their own.

The RVE force is the nominal configuration 5 with czm3 on the wedge cell at 10 elements along the
radius (``--fast``: the axisymmetric cell at 10); the smooth force is read from the histories of
``studies/verification/smooth_verification.py`` when they exist (its finest mesh), else it is run here at
the smooth study's fast settings. Writes studies/out/validation.md and validation_fig7.png.
"""

from __future__ import annotations

import argparse
import csv
import pathlib
import time

from ngrve.config import load_config
from ngrve.io.results import open_history
from ngrve.simulate import simulate

HERE = pathlib.Path(__file__).resolve().parent
OUT = HERE.parent / "out"
EXPERIMENTS = HERE.parent / "data" / "experiments.csv"
# scale factors applied to the half-pillar RVE force, with the paper's errors
SCALINGS = [("FEA-RVE (half pillar)", 1, None), ("per pillar", 2, None),
            ("126 pillars in the contact area", 252, 4.00),
            ("40 perimeter pillars (upper bound)", 80, 0.60),
            ("20 perimeter pillars (lower bound)", 40, 0.19)]
PAPER_SMOOTH = {"czm1": 0.27, "czm2": 0.22}


def read_experiments(path: pathlib.Path) -> dict[str, tuple[float, str]]:
    """{case: (force N, source)} from a CSV with columns case, pull_off_force_N, source
    (lines starting with # are comments)."""
    with open(path, newline="") as f:
        rows = csv.DictReader(line for line in f if not line.lstrip().startswith("#"))
        out = {}
        for r in rows:
            try:
                out[r["case"].strip()] = (float(r["pull_off_force_N"]), r.get("source", "").strip())
            except (KeyError, ValueError) as exc:
                raise SystemExit(f"{path}: each row needs case and a numeric pull_off_force_N ({exc})")
    for case in ("micro-pillared", "smooth"):
        if case not in out:
            raise SystemExit(f"{path}: no row for case {case!r}")
    return out


def rve_force(fast: bool) -> tuple[float, dict]:
    overrides = ["geometry.cell=axisym"] if fast else []
    config = load_config(None, overrides + ["mesh.elements_per_radius=10",
                                            f"output.file={OUT / 'validation-rve.h5'}"])
    t0 = time.perf_counter()
    sim = simulate(config)
    return sim.result.pull_off_force, {"cell": config.geometry.cell, "dofs": sim.dofs,
                                       "wall": time.perf_counter() - t0,
                                       "completed": sim.result.completed}


def smooth_forces(fast: bool) -> dict[str, tuple[float, str]]:
    """{preset: (total pull-off N, where it came from)} for czm1 and czm2."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("smooth_verification", HERE / "smooth_verification.py")
    smooth = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(smooth)
    out = {}
    folder = smooth.folder_of(fast)
    finest = smooth.MESHES[fast][-1]
    for preset in ("czm1", "czm2"):
        path = folder / f"axisym-{preset}-{finest:g}.h5"
        if path.exists() and (h := open_history(path)).complete:
            out[preset] = (h.pull_off_force, f"{folder.name}/{path.name}")
            continue
        r = smooth.run(preset, finest, fast=fast)
        out[preset] = (r["pull_off_force"], f"run here ({finest:g} el in l)")
    return out


def compare(F_pillar: float, smooth: dict[str, tuple[float, str]],
            experiments: dict[str, tuple[float, str]]) -> dict:
    """The paper's arithmetic: scaled RVE forces and smooth forces against the experiments."""
    F_half = F_pillar / 2
    E, _ = experiments["micro-pillared"]
    E_s, _ = experiments["smooth"]
    rows = [{"label": label, "factor": factor, "force": factor * F_half,
             "error": (factor * F_half - E) / E, "paper": paper} for label, factor, paper in SCALINGS]
    smooth_rows = [{"preset": p, "force": F, "from": where, "error": (F - E_s) / E_s,
                    "paper": PAPER_SMOOTH[p]} for p, (F, where) in smooth.items()]
    bounds = rows[3]["force"] >= E >= rows[4]["force"]
    return {"rows": rows, "smooth": smooth_rows, "experiment": E, "bounds": bounds,
            "pull_off_per_pillar": F_pillar}


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="axisymmetric RVE, fast smooth runs (CI)")
    parser.add_argument("--experiments", type=pathlib.Path, default=EXPERIMENTS)
    args = parser.parse_args(argv)
    OUT.mkdir(exist_ok=True)
    experiments = read_experiments(args.experiments)
    F_pillar, info = rve_force(args.fast)
    report = compare(F_pillar, smooth_forces(args.fast), experiments)
    rows, smooth_rows, E = report["rows"], report["smooth"], report["experiment"]
    source = experiments["micro-pillared"][1]
    E_s, source_s = experiments["smooth"]
    lines = [f"Experiment (micro-pillared): {1e3 * E:.4g} mN, {source}. RVE: {info['cell']} cell, "
             f"10 el/r, {info['dofs']} DOFs, pull-off per pillar {1e3 * F_pillar:.5f} mN.", "",
             "| scaling | factor x half-pillar force | force (mN) | error vs experiment | paper's error |",
             "|---|---|---|---|---|"]
    for r in rows:
        paper = f"{100 * r['paper']:.0f}%" if r["paper"] is not None else ""
        lines.append(f"| {r['label']} | {r['factor']} | {1e3 * r['force']:.4f} | "
                     f"{100 * r['error']:+.1f}% | {paper} |")
    lines += ["", f"Experiment (smooth): {1e3 * E_s:.4g} mN, {source_s}.", "",
              "| smooth model | pull-off (mN) | from | error vs experiment | paper's error |",
              "|---|---|---|---|---|"]
    for r in smooth_rows:
        lines.append(f"| {r['preset']} | {1e3 * r['force']:.4f} | {r['from']} | {100 * r['error']:+.1f}% | "
                     f"{100 * r['paper']:.0f}% |")
    lines += ["", "Experiment between the perimeter bounds (the paper's finding): "
              f"{'yes' if report['bounds'] else 'no'}."]
    if args.fast:
        lines += ["", "Fast mode: the smooth runs are at 2 elements in the cohesive zone (5 in full)."]
    text = "\n".join(lines)
    print(text)
    figure(rows, E, OUT / "validation_fig7.png")
    (OUT / "validation.md").write_text(
        "# Validation arithmetic (Fig. 7)\n\nThe experimental values are PLACEHOLDERS unless "
        f"{args.experiments.name} was replaced (see its header).\n\n{text}\n\n![fig7](validation_fig7.png)\n")
    report["rve"] = info
    return report


def figure(rows, E, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 3.8))
    labels = [r["label"].replace(" (", "\n(") for r in rows] + ["experiment"]
    values = [1e3 * r["force"] for r in rows] + [1e3 * E]
    ax.bar(range(len(values)), values, color=["tab:blue"] * len(rows) + ["tab:gray"])
    ax.set_xticks(range(len(values)), labels, fontsize=7)
    ax.set_yscale("log")
    ax.set_ylabel("peak pull-off force (mN)")
    ax.set_title("Fig. 7: RVE pull-off scaled against experiment (placeholder unless replaced)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
