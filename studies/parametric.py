"""The parametric study of the paper (Table 2, Figs. 8-10): pillar spacing x aspect ratio.

    python studies/parametric.py [--fast] [--presets czm3,czm4] [--readings gap,pitch]
                                 [--workers N]

For each spacing reading (SPEC "Pillar lattice": ``gap``, s edge to edge, pitch s + 2r, the
default; ``pitch``, s centre to centre, where s > 2r: not for s = 0.128 mm) and cohesive preset,
the 9 configurations (s = 0.128, 0.256, 0.512 mm x h/2r = 0.25, 0.5, 1) run at the paper's three
meshes, 6, 8 and 10 elements along the pillar radius (its "3, 4, 5 elements in the cohesive
zone"; SPEC "Mesh measure"), on the wedge cell, through ``ngrve sweep`` (one history file per
run under studies/out/parametric/READING-PRESET/). Per configuration: the mean and standard
deviation over the meshes of the pull-off force per pillar (Fig. 8, with the zoomed panel) and
of the apparent pull-off stress (Fig. 9, with the sigma_n line), the contact area at the largest
compression (whether the substrate touches the backing layer between the pillars: more than
1.2 pi r^2 per pillar), and sections of configurations 1, 5 and 7 at the peak (Fig. 10).
Writes studies/out/parametric.md, parametric_fig8.png, parametric_fig9.png and
parametric_fig10_*.png. ``--fast``: 4 elements along the radius, gap reading, czm3 (CI; the
axisymmetric cell is no substitute here: its circle of equal area puts the s = 0.128 mm pull-off
above the 0.256 one, 0.1876 vs 0.1860 mN at 8 el/r, where the hexagonal cells agree with the
paper).
"""

from __future__ import annotations

import argparse
import csv
import math
import pathlib
import statistics
import time

from ngrve.config import load_config
from ngrve.results import open_history
from ngrve.sweep import sweep

OUT = pathlib.Path(__file__).parent / "out"
SPACINGS = (0.128, 0.256, 0.512)
HEIGHTS = (0.035, 0.070, 0.140)  # h/2r = 0.25, 0.5, 1
RADIUS = 0.070
BACKING = 1.2  # contact area above BACKING x pi r^2 per pillar: the backing layer is touched


def configuration(spacing: float, height: float) -> int:
    """Table 2 numbering: 1-3 at s = 0.128 (h/2r = 0.25, 0.5, 1), 4-6 at 0.256, 7-9 at 0.512."""
    return 3 * SPACINGS.index(spacing) + HEIGHTS.index(height) + 1


def study_toml(reading: str, preset: str, meshes, cell: str) -> str:
    spacings = [s for s in SPACINGS if reading == "gap" or s > 2 * RADIUS]
    return "\n".join([
        "[base.geometry]", f'cell = "{cell}"', f'spacing_is = "{reading}"',
        "[base.cohesive]", f'preset = "{preset}"',
        "[base.solver]", "threads = 1",
        "[base.output]", "snapshot_every = 0",
        "[vary]",
        f'"geometry.spacing" = {list(spacings)}',
        f'"geometry.pillar_height" = {list(HEIGHTS)}',
        f'"mesh.elements_per_radius" = {list(meshes)}', ""])


def run_group(reading: str, preset: str, meshes, cell: str, workers: int | None) -> list[dict]:
    folder = OUT / "parametric" / f"{cell}-{'-'.join(map(str, meshes))}-{reading}-{preset}"
    folder.mkdir(parents=True, exist_ok=True)
    study = folder / "study.toml"
    study.write_text(study_toml(reading, preset, meshes, cell))
    rows = sweep(study, folder, workers=workers)
    for row in rows:
        row["reading"], row["preset"] = reading, preset
        path = folder / row["file"]
        if row["status"] != "failed" and path.exists():
            h = open_history(path)
            row["contact_max"] = float(max(h.history["contact_area"]))
            row["jumps"] = int(sum(h.history["jump"]))
            row["path"] = str(path)
    return rows


def summarise(rows: list[dict]) -> list[dict]:
    """Mean and standard deviation over the meshes, per reading, preset and configuration."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        key = (r["reading"], r["preset"], float(r["geometry.spacing"]), float(r["geometry.pillar_height"]))
        groups.setdefault(key, []).append(r)
    out = []
    for (reading, preset, s, h), rs in sorted(groups.items()):
        ok = [r for r in rs if r["status"] != "failed" and r.get("reason") == "separated"]
        F = [float(r["pull_off_force"]) for r in ok]
        S = [float(r["apparent_pull_off_stress"]) for r in ok]
        contact = max((r["contact_max"] for r in ok), default=math.nan)
        out.append({
            "reading": reading, "preset": preset, "config": configuration(s, h), "spacing": s,
            "height": h, "runs": len(rs), "finished": len(ok),
            "F_mean": statistics.fmean(F) if F else math.nan,
            "F_std": statistics.stdev(F) if len(F) > 1 else 0.0,
            "S_mean": statistics.fmean(S) if S else math.nan,
            "S_std": statistics.stdev(S) if len(S) > 1 else 0.0,
            "contact": contact, "backing": contact > BACKING * math.pi * RADIUS**2,
            "jumps": sum(r.get("jumps", 0) for r in ok),
            "wall": sum(float(r["wall_time_total"] or 0) for r in ok),
        })
    return out


def table(summary: list[dict]) -> str:
    lines = ["| reading | preset | config | s (mm) | h/2r | runs finished | pull-off per pillar (mN) "
             "| apparent stress (kPa) | contact at max compression (mm^2) | backing touched | jumps |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in summary:
        lines.append(
            f"| {r['reading']} | {r['preset']} | {r['config']} | {r['spacing']:g} | {r['height'] / (2 * RADIUS):g} | "
            f"{r['finished']}/{r['runs']} | {1e3 * r['F_mean']:.4f} ± {1e3 * r['F_std']:.4f} | "
            f"{1e3 * r['S_mean']:.3f} ± {1e3 * r['S_std']:.3f} | {r['contact']:.4f} | "
            f"{'yes' if r['backing'] else 'no'} | {r['jumps']} |")
    return "\n".join(lines)


def figures(summary: list[dict], rows: list[dict], sigma_n: float) -> dict[str, str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    files = {}
    groups = sorted({(r["reading"], r["preset"]) for r in summary})
    fig, axes = plt.subplots(2, 1, figsize=(7, 6.5))
    fig9, ax9 = plt.subplots(figsize=(7, 3.6))
    width = 0.8 / max(len(groups), 1)
    for k, (reading, preset) in enumerate(groups):
        sel = [r for r in summary if (r["reading"], r["preset"]) == (reading, preset)]
        x = [r["config"] - 0.4 + (k + 0.5) * width for r in sel]
        F = [1e3 * r["F_mean"] for r in sel]
        dF = [1e3 * r["F_std"] for r in sel]
        for ax in axes:
            ax.bar(x, F, width, yerr=dF, capsize=2, label=f"{reading}, {preset}")
        ax9.bar(x, [1e3 * r["S_mean"] for r in sel], width, yerr=[1e3 * r["S_std"] for r in sel],
                capsize=2, label=f"{reading}, {preset}")
    for ax in axes:
        ax.set_xticks(range(1, 10))
        ax.set_ylabel("pull-off force per pillar (mN)")
        ax.grid(axis="y", alpha=0.3)
    finite = [1e3 * r["F_mean"] for r in summary if math.isfinite(r["F_mean"]) and not r["backing"]]
    if finite:
        axes[1].set_ylim(0.95 * min(finite), 1.03 * max(finite))
    axes[0].set_title("Fig. 8: pull-off force per pillar (mean ± std over 6/8/10 el/r)")
    axes[1].set_title("zoomed")
    axes[1].set_xlabel("configuration (Table 2)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    files["fig8"] = str(OUT / "parametric_fig8.png")
    fig.savefig(files["fig8"], dpi=120)
    ax9.axhline(1e3 * sigma_n, color="k", ls="--", lw=1, label="sigma_n (czm3)")
    ax9.set_yscale("log")
    ax9.set_xticks(range(1, 10))
    ax9.set_xlabel("configuration (Table 2)")
    ax9.set_ylabel("apparent pull-off stress (kPa)")
    ax9.set_title("Fig. 9: apparent pull-off stress")
    ax9.legend(fontsize=8)
    fig9.tight_layout()
    files["fig9"] = str(OUT / "parametric_fig9.png")
    fig9.savefig(files["fig9"], dpi=120)
    plt.close("all")
    # Fig. 10: sections at the peak of configurations 1, 5, 7 (finest mesh, first group)
    from ngrve.viz import plot_section

    reading, preset = groups[0]
    for config in (1, 5, 7):
        cands = [r for r in rows if (r["reading"], r["preset"]) == (reading, preset) and "path" in r
                 and configuration(float(r["geometry.spacing"]), float(r["geometry.pillar_height"])) == config]
        if not cands:
            continue
        best = max(cands, key=lambda r: float(r["mesh.elements_per_radius"]))
        state = open_history(best["path"]).deformed("peak")
        files[f"fig10_{config}"] = plot_section(
            state, OUT / f"parametric_fig10_{config}.png",
            title=f"configuration {config} at the pull-off peak ({reading}, {preset})")
    return files


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="4 el/r, gap reading, czm3")
    parser.add_argument("--presets", default="czm3")
    parser.add_argument("--readings", default="gap")
    parser.add_argument("--workers", type=int)
    args = parser.parse_args(argv)
    cell, meshes = ("wedge", (4,)) if args.fast else ("wedge", (6, 8, 10))
    t0 = time.perf_counter()
    rows = []
    for reading in args.readings.split(","):
        for preset in args.presets.split(","):
            rows += run_group(reading, preset, meshes, cell, args.workers)
    wall = time.perf_counter() - t0
    summary = summarise(rows)
    text = table(summary)
    failed = [r for r in rows if r["status"] == "failed" or r.get("reason") != "separated"]
    walls = sorted(float(r["wall_time_total"]) for r in rows if r.get("wall_time_total"))
    median = walls[len(walls) // 2] if walls else math.nan
    lines = [f"{len(rows)} runs ({cell}, meshes {', '.join(map(str, meshes))} el/r), "
             f"{len(rows) - len(failed)} separated, {len(failed)} not; sweep wall time {wall:.0f} s, "
             f"median run {median:.1f} s (one NGSolve thread per run, two runs at a time)."]
    for r in failed:
        lines.append(f"- not separated: case {r['case']} {r.get('file')}: {r.get('reason')}")
    print(text)
    print("\n".join(lines))
    OUT.mkdir(exist_ok=True)
    files = figures(summary, rows, load_config(None, []).cohesive.strength)
    with open(OUT / "parametric.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(summary[0]))
        writer.writeheader()
        writer.writerows(summary)
    (OUT / "parametric.md").write_text(
        "# Parametric study (Table 2)\n\n" + "\n".join(lines) + "\n\n" + text + "\n\n"
        + "\n".join(f"![{k}]({pathlib.Path(v).name})" for k, v in files.items()) + "\n")
    return {"rows": rows, "summary": summary, "wall": wall, "files": files, "failed": failed}


if __name__ == "__main__":
    main()
