"""Regenerate studies/REPORT.md from the study scripts.

    python studies/make_report.py [--fast] [--collect]

Runs the studies in turn (smooth_verification, rve_verification, validation, parametric with
czm3/czm4 under both spacing readings, thickness, rim_band (the fillet table), backing, anchors, probe_on_pillars, design_maps, speed_accuracy,
stability, benchmark_run;
``--fast``: their fast modes; ``--only a,b``: those studies, the others' outputs collected as
they are), then writes studies/REPORT.md: what the paper states next to what each study
measured, with the tables the studies wrote under studies/out/ and their figures copied to
studies/report/. ``--collect`` only re-assembles the report
from the outputs already there; a study with no output there keeps its section of the earlier
report, marked as kept. The report ends with the project's performance targets, measured from
those outputs (``targets``). Prints the wall time of each study.
"""

from __future__ import annotations

import argparse
import datetime
import importlib.util
import pathlib
import time

HERE = pathlib.Path(__file__).parent
OUT = HERE / "out"

STUDIES = [
    ("smooth_verification", [], "Smooth sphere-on-flat verification (paper Sec. 3.1.1, Figs. 4 and 6)",
     "The paper: pull-off within 1% between 3 and 5 elements in the cohesive zone, czm1 and czm2 "
     "within 4.1% at 3 elements (3D quarter model in Abaqus; the probe radius is not stated)."),
    ("rve_verification", [], "Cohesive laws on the nominal RVE (paper Sec. 3.1.2, Fig. 5)",
     "The paper: czm1 and czm2 give inconsistent pull-off per pillar (their cohesive zones exceed the "
     "pillar radius); czm3 and czm4 agree within 10% (7.6%)."),
    ("validation", [], "Validation arithmetic (paper Sec. 3.2, Fig. 7)",
     "The paper: RVE force scaled by 252 / 80 / 40 gives about 400% / 60% / 19% error against its "
     "experiment, which lies between the two perimeter bounds; the smooth model 27% (czm1) and 22% "
     "(czm2). The measured values are not printed in the paper: ngrve ships placeholders."),
    ("parametric", ["--presets", "czm3,czm4", "--readings", "gap,pitch"],
     "Parametric study (paper Sec. 3.3, Table 2, Figs. 8-10)",
     "The paper: the spacing matters only when the pillars are close (s = 0.128 mm: lower pull-off "
     "per pillar) or far apart and short (configuration 7: the substrate touches the backing layer, "
     "pull-off and apparent stress rise); the apparent stress falls with spacing otherwise; pull-off "
     "per pillar below 0.20 mN except configuration 7 (Fig. 8b). It states neither the spacing "
     "reading nor the substrate thickness: both readings are run here (the pitch reading cannot "
     "place s = 0.128 mm), and the thickness study below shows its influence."),
    ("thickness", [], "Substrate thickness (not stated in the paper)", ""),
    ("rim_band", ["--fillets", "0.008,0.007,0.005,0.0035,0.002,0.001,0.0005", "--levels", "4,8",
                  "--core", "3"], "Rim fillet and converged pull-off (not in the paper)",
     "The paper models a sharp rim at about 6, 8 and 10 elements along the radius and reports "
     "the mean and spread over those meshes, not a converged value."),
    ("backing", ["--levels", "1,2,4,8,16"], "Configuration 7: backing contact converged (not in the paper)",
     "The paper: configuration 7 (s = 0.512 mm, h/2r = 0.25) is the one case whose substrate "
     "touches the backing layer; its pull-off and apparent stress rise (Fig. 8b)."),
    ("anchors", [], "Analytic anchors at mesh families of ratio 2 (not in the paper)",
     "The paper compares no simulation with an analytic limit; its checks are mesh and law "
     "comparisons. SPEC lists the linear-elastic anchors used here."),
    ("probe_on_pillars", [], "The probe on the pillared surface, direct and upscaled (not in the paper)",
     "The paper calls a model of the whole pillared probe 'not practical' and multiplies its "
     "half-pillar RVE's force by 252 (all 126 pillars in contact), 80 or 40 (40 or 20 pillars on "
     "the contact perimeter)."),
    ("design_maps", [], "Design maps across tissues (paper Sec. 4)",
     "The paper: small spacing may suit very soft (1-10 kPa) neural tissue, reducing local "
     "deformation; large spacing and small aspect ratio, with backing contact, may combine "
     "adhesion and traction (aorta, 0.1-1 MPa); optimal spacings and aspect ratios may exist for "
     "each stiffness. It runs one substrate (15 kPa)."),
    ("friction", [], "Friction and the shear phase against exact solutions (not in the paper)",
     "The paper measures normal pull-off only and leaves lateral friction 'a topic of future "
     "investigation'; its Sec. 4 guesses that traction comes from the substrate deforming "
     "between the pillars."),
    ("savkoor_briggs", ["--mesh-series", "1,1.414,2", "--bk-mesh", "1"],
     "The adhesive sphere under a tangential load: Savkoor and Briggs (not in the paper)",
     "The paper measures normal pull-off only; sideways, an adhesive contact shrinks before it "
     "slides (Savkoor and Briggs 1977), which is where adhesion and traction meet."),
    ("traction", [], "Traction of the Table 2 treads (paper Sec. 4, not in its study)",
     "The paper leaves lateral friction 'a topic of future investigation' and guesses (Sec. 4, "
     "Fig. 10) that traction comes from the substrate deforming between the pillars, so that an "
     "optimal spacing and aspect ratio exist for each tissue stiffness."),
    ("speed_accuracy", [], "Speed against accuracy", ""),
    ("stability", [], "Where the solution methods fail",
     "The paper used dynamic implicit steps 'because of convergence difficulties during separation' "
     "and dropped runs that did not converge before the pull-off."),
    ("benchmark_run", [], "Where the wall time of one run goes", ""),
]
def _sections(report: str) -> dict[str, str]:
    """The sections of an earlier report by title (``## title`` up to the next one), each
    marked once as kept from that report."""
    head = report.split("\n\n", 2)[1] if report.count("\n\n") > 1 else ""
    generated = head.split(" by ")[0].replace("Generated ", "")
    out = {}
    for chunk in report.split("\n## ")[1:]:
        title, body = chunk.split("\n", 1)
        if body.rstrip().endswith("(not run)"):
            continue
        mark = f"*(Section kept from the earlier report ({generated}): its study was not run here.)*\n\n"
        if body.startswith("\n*(Section kept"):
            mark = ""
        out[title] = f"## {title}\n\n{mark}{body.lstrip(chr(10))}".rstrip("\n") + "\n"
    return out


def targets(out: pathlib.Path = OUT) -> str:
    """The performance targets of the project (27-run parametric study under 10 min, nominal run
    at 10 el/r under 30 s, its error against the extrapolated reference under 1%), measured
    from the outputs under ``out``: the parametric group czm3 / gap reading (wall time from the
    first of its runs starting to the last finishing, in the sweep that computed them), the
    median of benchmark_run's ``ngrve run`` in new processes, the speed_accuracy wedge 10 el/r
    run against that study's hexagonal reference."""
    import json
    import os
    import re

    from ngrve.io.results import open_history

    rows = []
    group = sorted((out / "parametric" / "wedge-6-8-10-gap-czm3").glob("case-*.h5"))
    if group:
        spans = [(os.path.getmtime(f), float(open_history(f).summary.get("wall_time_total", 0)))
                 for f in group]
        wall = max(e for e, _ in spans) - min(e - w for e, w in spans)
        rows.append(f"| Table 2 study (27 runs, czm3, gap reading, 6/8/10 el/r) | under 10 min | "
                    f"{wall / 60:.1f} min ({len(group)} computed, {27 - len(group)} equivalent; "
                    f"{sum(w for _, w in spans):.0f} s of run time, two runs at a time) | "
                    f"{'yes' if wall < 600 else 'no'} |")
    bench = out / "benchmark_run.json"
    if bench.exists() and not (b := json.loads(bench.read_text()))["config"]:  # the nominal config
        ccache = "found" if b["ccache"] else "not found"
        rows.append(f"| nominal run, wedge 10 el/r ({b['dofs']} DOFs), `ngrve run` in a new process | "
                    f"under 30 s | {b['run']:.1f} s, median of {b['repeats']} (set-up {b['setup']:.1f} s "
                    f"with the compilation of the bulk energy, ccache {ccache}; {b['process']:.1f} s "
                    f"with Python's start and imports) | {'yes' if b['run'] < 30 else 'no'} |")
    run = out / "speed_accuracy" / "wedge-p2-10.h5"
    md = out / "speed_accuracy.md"
    if run.exists() and md.exists():
        h = open_history(run)
        ref = re.search(r"- reference hexagonal: ([0-9.]+) mN \((.*)\)", md.read_text())
        if ref:
            error = abs(1e3 * h.pull_off_force / float(ref.group(1)) - 1)
            extrapolated = ref.group(2).startswith("Richardson")
            met = "no" if error >= 0.01 else "yes" if extrapolated else "no extrapolation"
            rows.append(f"| its error against the extrapolated reference | under 1% | {100 * error:.2f}% "
                        f"against {ref.group(1)} mN ({ref.group(2)}) | {met} |")
    if not rows:
        return ""
    return ("## Performance targets\n\n**ngrve.** Measured on this machine by the runs above.\n\n"
            "| target | asked | measured | met |\n|---|---|---|---|\n" + "\n".join(rows) + "\n")


GROUPS = ("verification", "parametric", "benchmarks", "design", "traction")  # the folders of the study scripts


def study_path(name: str) -> pathlib.Path:
    """The script of study ``name``: studies/NAME.py or studies/GROUP/NAME.py."""
    for folder in ("", *GROUPS):
        path = HERE / folder / f"{name}.py"
        if path.exists():
            return path
    raise FileNotFoundError(f"study {name!r}: no {name}.py under {HERE}")


def _load(name):
    spec = importlib.util.spec_from_file_location(name, study_path(name))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main(argv=None) -> dict:
    import sys

    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true")
    parser.add_argument("--collect", action="store_true", help="only assemble the report")
    parser.add_argument("--only", default="", help="comma-separated studies to run")
    parser.add_argument("--output", type=pathlib.Path, default=HERE / "REPORT.md",
                        help="report file; its figures go to report/ beside it")
    args = parser.parse_args(argv)
    only = {x for x in args.only.split(",") if x}
    unknown = only - {name for name, *_ in STUDIES}
    if unknown:
        raise SystemExit(f"--only: unknown studies {sorted(unknown)} (allowed: {', '.join(n for n, *_ in STUDIES)})")
    times = {}
    if not args.collect:
        for name, extra, _, _ in STUDIES:
            if only and name not in only:
                continue
            t0 = time.perf_counter()
            _load(name).main((["--fast"] if args.fast else extra) if name != "benchmark_run" or args.fast
                             else [])
            times[name] = time.perf_counter() - t0
    import re
    import shutil

    command = f"`python studies/make_report.py{' ' + ' '.join(argv) if argv else ''}`"
    generated = (f"Generated {datetime.date.today()} by {command}"
                 + (f"; total {sum(times.values()) / 60:.1f} min "
                    f"({', '.join(f'{k} {v:.0f} s' for k, v in times.items())})" if times else ""))
    earlier_report = args.output.read_text() if args.output.exists() else ""
    # re-assembling keeps the line of the run that made the outputs (its date and wall times)
    earlier = (re.search(r"^(Generated .*?)(?:; re-assembled .*?)?\. Each section", earlier_report, re.M)
               if args.collect else None)
    if earlier:
        generated = f"{earlier.group(1)}; re-assembled {datetime.date.today()} by {command}"
    parts = [f"# ngrve study report\n\n{generated}"
             ". Each section says whether its study ran in fast mode; figures are copied to report/.\n"]

    figures_dir = args.output.parent / "report"
    figures_dir.mkdir(parents=True, exist_ok=True)
    previous = _sections(earlier_report) if earlier_report else {}
    for name, _, title, paper in STUDIES:
        md = OUT / f"{name}.md"
        if not md.exists() and title in previous:  # a study not run here keeps its last section
            parts.append(previous[title])
            continue
        body = md.read_text().split("\n", 1)[1] if md.exists() else "(not run)\n"
        for png in re.findall(r"\]\(([^)]+\.png)\)", body):
            if (OUT / png).exists():
                shutil.copy(OUT / png, figures_dir / pathlib.Path(png).name)
        body = re.sub(r"\]\(([^)]+\.png)\)", lambda m: f"](report/{pathlib.Path(m.group(1)).name})", body)
        parts.append(f"## {title}\n\n" + (f"**Paper.** {paper}\n\n" if paper else "") + f"**ngrve.**{body}")
    if section := targets():
        parts.append(section)
    elif "Performance targets" in previous:
        parts.append(previous["Performance targets"])
    report = "\n".join(parts)
    args.output.write_text(report)
    return {"times": times, "report": str(args.output), "figures": sorted(p.name for p in figures_dir.glob("*.png"))}


if __name__ == "__main__":
    main()
