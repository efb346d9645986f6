"""Regenerate studies/REPORT.md from the study scripts.

    python studies/make_report.py [--fast] [--collect]

Runs the studies in turn (smooth_verification, parametric with czm3/czm4 under both spacing
readings, stability, benchmark_run; ``--fast``: their fast modes), then writes
studies/REPORT.md: what the paper states next to what each study measured, with the tables
and figures the studies wrote under studies/out/. ``--collect`` only re-assembles the report
from the outputs already there. Prints the wall time of each study.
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
    ("parametric", ["--presets", "czm3,czm4", "--readings", "gap,pitch"],
     "Parametric study (paper Sec. 3.3, Table 2, Figs. 8-10)",
     "The paper: the spacing matters only when the pillars are close (s = 0.128 mm: lower pull-off "
     "per pillar) or far apart and short (configuration 7: the substrate touches the backing layer, "
     "pull-off and apparent stress rise); the apparent stress falls with spacing otherwise; pull-off "
     "per pillar below 0.20 mN except configuration 7 (Fig. 8b). It states neither the spacing "
     "reading nor the substrate thickness: both readings are run here (the pitch reading cannot "
     "place s = 0.128 mm), and the thickness is 0.6 mm (its influence on the nominal pull-off was "
     "measured below 0.15% between 0.4 and 1.0 mm)."),
    ("stability", [], "Where the solution methods fail",
     "The paper used dynamic implicit steps 'because of convergence difficulties during separation' "
     "and dropped runs that did not converge before the pull-off."),
    ("benchmark_run", [], "Where the wall time of one run goes", ""),
]


def _load(name):
    spec = importlib.util.spec_from_file_location(name, HERE / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true")
    parser.add_argument("--collect", action="store_true", help="only assemble the report")
    args = parser.parse_args(argv)
    times = {}
    if not args.collect:
        for name, extra, _, _ in STUDIES:
            t0 = time.perf_counter()
            _load(name).main((["--fast"] if args.fast else extra) if name != "benchmark_run" or args.fast
                             else [])
            times[name] = time.perf_counter() - t0
    parts = [f"# ngrve study report\n\nGenerated {datetime.date.today()} by `python studies/make_report.py"
             f"{' --fast' if args.fast else ''}`"
             + (f"; total {sum(times.values()) / 60:.1f} min "
                f"({', '.join(f'{k} {v:.0f} s' for k, v in times.items())})" if times else "")
             + ". Figures are under studies/out/.\n"]
    for name, _, title, paper in STUDIES:
        md = OUT / f"{name}.md"
        body = md.read_text().split("\n", 1)[1] if md.exists() else "(not run)\n"
        body = body.replace("](", "](out/")
        parts.append(f"## {title}\n\n" + (f"**Paper.** {paper}\n\n" if paper else "") + f"**ngrve.**{body}")
    report = "\n".join(parts)
    (HERE / "REPORT.md").write_text(report)
    return {"times": times, "report": str(HERE / "REPORT.md")}


if __name__ == "__main__":
    main()
