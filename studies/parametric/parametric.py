"""The parametric study of the paper (Table 2, Figs. 8-10): pillar spacing x aspect ratio.

    python studies/parametric/parametric.py [--fast] [--presets czm3,czm4] [--readings gap,pitch]
                                 [--workers N] [--all] [--runs FOLDER]

For each spacing reading (SPEC "Pillar lattice": ``gap``, s edge to edge, pitch s + 2r, the
default; ``pitch``, s centre to centre, where s > 2r: not for s = 0.128 mm) and cohesive preset,
the 9 configurations (s = 0.128, 0.256, 0.512 mm x h/2r = 0.25, 0.5, 1) run at the paper's three
meshes, 6, 8 and 10 elements along the pillar radius (its "3, 4, 5 elements in the cohesive
zone"; SPEC "Mesh measure"), on the wedge cell, through ``ngrve sweep`` (one history file per
run under studies/out/parametric/CELL-MESHES-READING-PRESET/, or under ``--runs``). The pillar
height enters a run only through the backing plane z = -h: a run whose substrate stayed above
its backing plane at every step (by deltaf / 10; by deltaf where the law acts at a distance,
``cohesive.activation = "always"``) is the same run for any taller pillar, which is then
recorded as equivalent to it rather than computed again (``--all`` computes every
case; ``--fast`` computes one equivalent case as well and reports both). Per configuration: the mean and standard
deviation over the meshes of the pull-off force per pillar (Fig. 8, with the zoomed panel) and
of the apparent pull-off stress (Fig. 9, with the sigma_n line), the contact area at the largest
compression (whether the substrate touches the backing layer between the pillars: more than
1.2 pi r^2 per pillar), and sections of configurations 1, 5 and 7 at the peak (Fig. 10).
Writes studies/out/parametric.md, parametric_fig8.png, parametric_fig9.png and
parametric_fig10_*.png (``--converged``: parametric_converged.md, ... ).

``--converged``: Table 2 with a mesh error. Each case runs on the wedge cell at the
``mesh.fidelity`` presets "draft" (10 el/r) and "standard" (10 el/r and a rim band of l / 2);
the table gives the standard's pull-off ± its change from the draft, an upper bound of the
standard's error where the error at least halves from draft to standard (nominal cell: -0.62%
and -0.01% against the converged reference of studies/data/references.json). ``--fast``: 4 elements along the radius, gap reading, czm3 (CI; the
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

from geometry.lattice import TABLE2_GAPS, TABLE2_HEIGHTS, TABLE2_RADIUS, table2_configuration
from ngrve.config import Config, load_config
from ngrve.io.results import open_history
from ngrve.solve.protocol import PAST_PEAK
from ngrve.sweep import load_study, sweep

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"
RUNS = OUT / "parametric"  # one folder of run files per reading and preset (--runs)
SPACINGS, HEIGHTS, RADIUS = TABLE2_GAPS, TABLE2_HEIGHTS, TABLE2_RADIUS  # the paper's Table 2
BACKING = 1.2  # contact area above BACKING x pi r^2 per pillar: the backing layer is touched


configuration = table2_configuration  # the paper's numbering of Table 2, 1-9


def mesh_key(meshes) -> str:
    """The config key that the meshes vary: fidelity presets by name, else el/r."""
    return "mesh.fidelity" if all(isinstance(m, str) for m in meshes) else "mesh.elements_per_radius"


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
        f'"{mesh_key(meshes)}" = {list(meshes)}', ""])


def _run_figures(row: dict, path: pathlib.Path) -> dict:
    h = open_history(path)
    low = [z for z in h.history["lowest_z"] if math.isfinite(z)] if "lowest_z" in h.history else []
    force = h.history["force"]
    return row | {"contact_max": float(max(h.history["contact_area"])),
                  # the path went on past the peak, down below PAST_PEAK x the peak, before it stopped
                  "peak_passed": bool(len(force) and force.max() > 0 and force[-1] <= PAST_PEAK * force.max()),
                  "jumps": int(sum(h.history["jump"])), "path": str(path),
                  "lowest_z": min(low) if len(low) == len(h.history["contact_area"]) else math.nan}


def run_group(reading: str, preset: str, meshes, cell: str, workers: int | None,
              reuse: bool = True, runs: pathlib.Path = RUNS) -> list[dict]:
    """Run one reading and preset. ``reuse``: the pillar height enters a run only through the
    backing plane z = -h; a run whose substrate stayed above its backing plane by a margin at
    every step (``lowest_z`` > margin - h) is the same run with any taller pillar, which is
    then not computed but recorded as "equivalent" to it. The margin: deltaf with
    ``cohesive.activation = "always"`` (the law acts within deltaf of the surface); else
    deltaf / 10 (only a touching point bonds, and contact acts at negative gaps only: the
    margin keeps the path between accepted steps off the plane too). A run that stopped past
    its peak (``peak_passed``) is the same run as far as it went, and its pull-off counts (see
    :func:`summarise`), so it is reused too. Heights run from the
    shortest up, one pass each, for the spacings and meshes not settled yet."""
    folder = runs / f"{cell}-{'-'.join(map(str, meshes))}-{reading}-{preset}"
    folder.mkdir(parents=True, exist_ok=True)
    study = folder / "study.toml"
    study.write_text(study_toml(reading, preset, meshes, cell))
    cases = load_study(study, folder)
    cohesive = Config.from_toml(cases[0].config_toml).cohesive
    margin = cohesive.deltaf if cohesive.activation == "always" else cohesive.deltaf / 10
    ladders: dict[tuple, list] = {}
    for case in cases:  # the heights of one spacing and mesh, shortest first
        key = (case.values["geometry.spacing"], case.values[mesh_key(meshes)])
        ladders.setdefault(key, []).append(case)
    for ladder in ladders.values():
        ladder.sort(key=lambda c: c.values["geometry.pillar_height"])
    pending = {key: 0 for key in ladders} if reuse else None
    done: dict[int, dict] = {}
    while pending is None or pending:
        only = None if pending is None else {ladders[k][i].number for k, i in pending.items()}
        for row in sweep(study, folder, workers=workers, only=only):
            if only is None or row["case"] in only:
                path = folder / row["file"]
                ok = row["status"] != "failed" and path.exists()
                done[row["case"]] = _run_figures(row, path) if ok else row
        if pending is None:
            break
        later = {}
        for key, i in pending.items():
            case = ladders[key][i]
            row = done[case.number]
            height = case.values["geometry.pillar_height"]
            if counts(row) and row["lowest_z"] > margin - height:
                for taller in ladders[key][i + 1:]:
                    done[taller.number] = row | taller.values | {
                        "case": taller.number, "status": "equivalent", "same_as": case.number}
            elif i + 1 < len(ladders[key]):
                later[key] = i + 1
        pending = later
    rows = [done[c.number] for c in cases]
    for row in rows:
        row["reading"], row["preset"] = reading, preset
    return rows


def counts(row: dict) -> bool:
    """A run whose pull-off counts: separated, or stopped past its peak (``peak_passed``)."""
    return row.get("reason") == "separated" or bool(row.get("peak_passed"))


def output_name(converged: bool) -> str:
    """The stem of the study's output files in studies/out."""
    return "parametric_converged" if converged else "parametric"


def level(row: dict, meshes) -> int:
    """Index of a run's mesh in ``meshes`` (coarsest first)."""
    value = row[mesh_key(meshes)]
    same = [value == m if isinstance(m, str) else float(value) == float(m) for m in meshes]
    return same.index(True)


def summarise(rows: list[dict], meshes=(6, 8, 10)) -> list[dict]:
    """Per reading, preset and configuration: the mean and standard deviation over the meshes
    (the paper's measure), and the finest mesh's pull-off with its change from the next coarser
    one, |F_h - F_coarser|: the mesh error estimate of the converged table (``--converged``)."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        key = (r["reading"], r["preset"], float(r["geometry.spacing"]), float(r["geometry.pillar_height"]))
        groups.setdefault(key, []).append(r)
    out = []
    for (reading, preset, s, h), rs in sorted(groups.items()):
        ok = [r for r in rs if r["status"] != "failed" and counts(r)]
        F = [float(r["pull_off_force"]) for r in ok]
        S = [float(r["apparent_pull_off_stress"]) for r in ok]
        contact = max((r["contact_max"] for r in ok), default=math.nan)
        by_level = {level(r, meshes): float(r["pull_off_force"]) for r in ok}
        finest = len(meshes) - 1
        F_fine = by_level.get(finest, math.nan)
        F_err = abs(F_fine - by_level[finest - 1]) if finest - 1 in by_level else math.nan
        out.append({
            "reading": reading, "preset": preset, "config": configuration(s, h), "spacing": s,
            "height": h, "runs": len(rs), "finished": len(ok),
            "F_mean": statistics.fmean(F) if F else math.nan,
            "F_std": statistics.stdev(F) if len(F) > 1 else 0.0,
            "S_mean": statistics.fmean(S) if S else math.nan,
            "S_std": statistics.stdev(S) if len(S) > 1 else 0.0,
            "F_fine": F_fine, "F_error": F_err,
            "contact": contact, "backing": contact > BACKING * math.pi * RADIUS**2,
            "jumps": sum(r.get("jumps", 0) for r in ok),
            "computed": sum(r["status"] != "equivalent" for r in rs),
            "wall": sum(float(r["wall_time_total"] or 0) for r in ok if r["status"] != "equivalent"),
        })
    return out


def table(summary: list[dict], converged: bool = False) -> str:
    """The Table 2 rows: mean ± std over the meshes, or (``converged``) the finest mesh's
    pull-off ± its change from the coarser one, with the apparent stress scaled alike."""
    force = ("pull-off per pillar, finest mesh ± change from the coarser (mN) | apparent stress (kPa)"
             if converged else "pull-off per pillar (mN) | apparent stress (kPa)")
    lines = [f"| reading | preset | config | s (mm) | h/2r | runs finished (computed) | {force} "
             "| contact at max compression (mm^2) | backing touched | jumps |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in summary:
        F, dF = (r["F_fine"], r["F_error"]) if converged else (r["F_mean"], r["F_std"])
        S, dS = ((F * r["S_mean"] / r["F_mean"], dF * r["S_mean"] / r["F_mean"]) if converged
                 else (r["S_mean"], r["S_std"]))
        lines.append(
            f"| {r['reading']} | {r['preset']} | {r['config']} | {r['spacing']:g} | {r['height'] / (2 * RADIUS):g} | "
            f"{r['finished']}/{r['runs']} ({r['computed']}) | {1e3 * F:.4f} ± {1e3 * dF:.4f} | "
            f"{1e3 * S:.3f} ± {1e3 * dS:.3f} | {r['contact']:.4f} | "
            f"{'yes' if r['backing'] else 'no'} | {r['jumps']} |")
    return "\n".join(lines)


def ratio(summary: list[dict], a: tuple, b: tuple) -> tuple[float, float] | None:
    """F_a / F_b - 1 of two (reading, preset, config) rows of a converged table, and its bar:
    the two mesh errors added (relative), so that the difference is resolved when it exceeds it."""
    rows = {(r["reading"], r["preset"], r["config"]): r for r in summary}
    if a not in rows or b not in rows:
        return None
    Fa, Fb = rows[a]["F_fine"], rows[b]["F_fine"]
    bar = (Fa / Fb) * (rows[a]["F_error"] / Fa + rows[b]["F_error"] / Fb)
    return Fa / Fb - 1, bar


def answers(summary: list[dict]) -> list[str]:
    """The questions of the converged Table 2: the lower pull-off per pillar at s = 0.128 mm,
    and czm3 against czm4 (the paper: 7.6%)."""
    lines = []
    for preset in sorted({r["preset"] for r in summary}):
        for low, nominal in ((1, 4), (2, 5)):
            q = ratio(summary, ("gap", preset, low), ("gap", preset, nominal))
            if q and math.isfinite(q[0]):
                lines.append(f"- {preset}, gap reading: configuration {low} (s = 0.128) against {nominal} "
                             f"(s = 0.256): {100 * q[0]:+.2f}% ± {100 * q[1]:.2f}% "
                             f"({'resolved' if abs(q[0]) > q[1] else 'within the mesh error'})")
    for reading in sorted({r["reading"] for r in summary}):
        for config in sorted({r["config"] for r in summary}):
            q = ratio(summary, (reading, "czm3", config), (reading, "czm4", config))
            if q and math.isfinite(q[0]):
                lines.append(f"- {reading} reading, configuration {config}: czm3 against czm4 "
                             f"{100 * q[0]:+.2f}% ± {100 * q[1]:.2f}% (the paper, configuration 5: +7.6%)")
    return lines


def figures(summary: list[dict], rows: list[dict], sigma_n: float, meshes=(6, 8, 10),
            converged: bool = False) -> dict[str, str]:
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
        F = [1e3 * r["F_fine" if converged else "F_mean"] for r in sel]
        dF = [1e3 * r["F_error" if converged else "F_std"] for r in sel]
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
    axes[0].set_title("Fig. 8: pull-off force per pillar ("
                      + (f"{meshes[-1]} ± change from {meshes[-2]}" if converged else
                         f"mean ± std over {'/'.join(map(str, meshes))}") + ")")
    axes[1].set_title("zoomed")
    axes[1].set_xlabel("configuration (Table 2)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    name = output_name(converged)
    files["fig8"] = str(OUT / f"{name}_fig8.png")
    fig.savefig(files["fig8"], dpi=120)
    ax9.axhline(1e3 * sigma_n, color="k", ls="--", lw=1, label="sigma_n (czm3)")
    ax9.set_yscale("log")
    ax9.set_xticks(range(1, 10))
    ax9.set_xlabel("configuration (Table 2)")
    ax9.set_ylabel("apparent pull-off stress (kPa)")
    ax9.set_title("Fig. 9: apparent pull-off stress")
    ax9.legend(fontsize=8)
    fig9.tight_layout()
    files["fig9"] = str(OUT / f"{name}_fig9.png")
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
        best = max(cands, key=lambda r: level(r, meshes))
        state = open_history(best["path"]).deformed("peak")
        files[f"fig10_{config}"] = plot_section(
            state, OUT / f"{name}_fig10_{config}.png",
            title=f"configuration {config} at the pull-off peak ({reading}, {preset})")
    return files


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="4 el/r, gap reading, czm3")
    parser.add_argument("--converged", action="store_true",
                        help="the mesh.fidelity presets draft and standard instead of 6/8/10 el/r: "
                             "the standard's pull-off ± its change from the draft")
    parser.add_argument("--presets", default="czm3")
    parser.add_argument("--readings", default="gap")
    parser.add_argument("--workers", type=int)
    parser.add_argument("--all", action="store_true",
                        help="compute every case, also those equivalent to a shorter pillar")
    parser.add_argument("--runs", type=pathlib.Path, default=RUNS, help="folder of the run files")
    args = parser.parse_args(argv)
    cell, meshes = ("wedge", (4,)) if args.fast else ("wedge", (6, 8, 10))
    if args.converged:
        meshes = ("draft", "standard")
    t0 = time.perf_counter()
    rows = []
    for reading in args.readings.split(","):
        for preset in args.presets.split(","):
            rows += run_group(reading, preset, meshes, cell, args.workers, reuse=not args.all,
                              runs=args.runs)
    wall = time.perf_counter() - t0
    check = None
    equivalent = [r for r in rows if r["status"] == "equivalent"]
    if args.fast and equivalent:
        # one equivalent case computed after all: the reuse must give exactly its run
        r = equivalent[-1]
        folder = args.runs / f"{cell}-{'-'.join(map(str, meshes))}-{r['reading']}-{r['preset']}"
        direct = {x["case"]: x for x in sweep(folder / "study.toml", folder, only={r["case"]})}[r["case"]]
        check = {"case": r["case"], "same_as": r["same_as"], "direct": direct.get("pull_off_force"),
                 "reused": r["pull_off_force"], "direct_reason": direct.get("reason")}
    summary = summarise(rows, meshes)
    text = table(summary, args.converged)
    failed = [r for r in rows if r["status"] == "failed" or r.get("reason") != "separated"]
    computed = [r for r in rows if r["status"] != "equivalent"]
    walls = sorted(float(r["wall_time_total"]) for r in computed if r.get("wall_time_total"))
    median = statistics.median(walls) if walls else math.nan
    unit = "" if args.converged else " el/r"
    lines = [f"{len(rows)} cases ({cell}, meshes {', '.join(map(str, meshes))}{unit}), "
             f"{len(rows) - len(failed)} separated, {len(failed)} not; {len(computed)} computed, "
             f"{len(equivalent)} equivalent to the run of a shorter pillar (the substrate stayed off "
             f"that run's backing plane: the same run); run time {sum(walls):.0f} s "
             f"in all, median run {median:.1f} s; this invocation's wall time {wall:.0f} s (one "
             f"NGSolve thread per run, two runs at a time; runs found finished are not run again)."]
    if check:
        lines.append(f"- reuse checked: case {check['case']} computed directly gives "
                     f"{check['direct']!r} N, its equivalent (case {check['same_as']}) {check['reused']!r} N")
    for r in failed:
        lines.append(f"- case {r['case']} (s = {r['geometry.spacing']}, h = {r['geometry.pillar_height']}, "
                     f"{r['preset']}, {r.get(mesh_key(meshes))}) did not separate: {r.get('reason')}; "
                     + ("its peak was passed (the force fell below "
                        f"{PAST_PEAK:g} of it), so its pull-off counts" if r.get("peak_passed") else "not counted"))
    if args.converged:
        lines += answers(summary)
    print(text)
    print("\n".join(lines))
    OUT.mkdir(exist_ok=True)
    files = figures(summary, rows, load_config(None, []).cohesive.strength, meshes, args.converged)
    name = output_name(args.converged)
    with open(OUT / f"{name}.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(summary[0]))
        writer.writeheader()
        writer.writerows(summary)
    (OUT / f"{name}.md").write_text(
        f"# Parametric study (Table 2{', converged' if args.converged else ''})\n\n" + "\n".join(lines) + "\n\n" + text + "\n\n"
        + "\n".join(f"![{k}]({pathlib.Path(v).name})" for k, v in files.items()) + "\n")
    return {"rows": rows, "summary": summary, "wall": wall, "files": files, "failed": failed,
            "check": check, "computed": len(computed)}


if __name__ == "__main__":
    main()
