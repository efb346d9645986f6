"""``ngrve design map | solve | page``: the design package's commands (registered by
:mod:`ngrve.cli`). Bad input exits before any run with one line naming the offending option."""

from __future__ import annotations

import argparse
import math
import sys

from ngrve.errors import ConfigError


def add_parser(sub) -> None:
    p = sub.add_parser("design", help="design maps across tissues, the inverse design on them, "
                       "an offline page of the maps")
    dsub = p.add_subparsers(dest="design_command", required=True, metavar="DESIGN_COMMAND")

    p_map = dsub.add_parser("map", help="run (or resume) a design map: axisymmetric runs over tissue "
                            "x r x h/r x s/r through ngrve sweep; writes FOLDER/map.csv and map.json")
    p_map.add_argument("-o", "--output", required=True, metavar="FOLDER")
    p_map.add_argument("--tissues", default=None, help="comma-separated tissue presets "
                       "(default: neural,pvc,aorta,bowel)")
    p_map.add_argument("--radii", default=None, help="comma-separated pillar radii, mm")
    p_map.add_argument("--h-over-r", default=None, help="comma-separated h/r values")
    p_map.add_argument("--s-over-r", default=None, help="comma-separated gap s/r values")
    p_map.add_argument("--cell", default="axisym", help="lattice cell of every point (default axisym)")
    p_map.add_argument("--fast", action="store_true", help="the 4-point map of the tests")
    p_map.add_argument("--workers", type=int, help="parallel runs (default: one per core)")

    p_solve = dsub.add_parser("solve", help="the best pillars for a tissue under a strain limit, from "
                              "a map's surrogate, verified by a finer run")
    p_solve.add_argument("--map", required=True, metavar="FOLDER", help="a finished design map")
    p_solve.add_argument("--tissue", help="tissue preset (neural, pvc, aorta, bowel)")
    p_solve.add_argument("--E", type=float, help="tissue Young's modulus, MPa (overrides the preset's)")
    p_solve.add_argument("--w", type=float, help="adhesion energy, N/mm (overrides the preset's)")
    p_solve.add_argument("--objective", default="max-adhesion",
                         help="max-adhesion | min-adhesion | min-strain (the least tissue strain at the preload)")
    p_solve.add_argument("--max-strain", type=float, default=math.inf,
                         help="peak principal strain limit in the tissue, lambda_max - 1 (default none)")
    p_solve.add_argument("--r", nargs=2, type=float, metavar=("LOW", "HIGH"), help="radius bounds, mm")
    p_solve.add_argument("--h-over-r", nargs=2, type=float, metavar=("LOW", "HIGH"))
    p_solve.add_argument("--s-over-r", nargs=2, type=float, metavar=("LOW", "HIGH"))
    p_solve.add_argument("--no-verify", action="store_true", help="skip the verification run")

    p_page = dsub.add_parser("page", help="one self-contained offline HTML page of a map")
    p_page.add_argument("--map", required=True, metavar="FOLDER")
    p_page.add_argument("-o", "--output", default="design.html", metavar="PAGE.html")


def _floats(text: str | None, name: str):
    if text is None:
        return None
    try:
        return tuple(float(v) for v in text.split(","))
    except ValueError:
        raise ConfigError(name, f"must be comma-separated numbers, got {text!r}") from None


def run(args, out=sys.stdout) -> int:
    return {"map": cmd_map, "solve": cmd_solve, "page": cmd_page}[args.design_command](args, out)


def cmd_map(args, out) -> int:
    import dataclasses

    from ngrve.design.maps import FAST, MapSpec, run_map

    if args.workers is not None and args.workers < 1:
        raise ConfigError("--workers", f"must be >= 1, got {args.workers}")
    spec = FAST if args.fast else MapSpec()
    changes = {k: v for k, v in (("tissues", tuple(args.tissues.split(",")) if args.tissues else None),
                                 ("radii", _floats(args.radii, "--radii")),
                                 ("h_over_r", _floats(args.h_over_r, "--h-over-r")),
                                 ("s_over_r", _floats(args.s_over_r, "--s-over-r"))) if v is not None}
    spec = dataclasses.replace(spec, base={**spec.base, "geometry.cell": args.cell}, **changes)
    print(f"design map: {spec.size} points -> {args.output}", file=out, flush=True)
    bar = _tqdm(spec.size)
    points = run_map(spec, args.output, workers=args.workers,
                     progress=(lambda row: bar.update(1)) if bar else None)
    if bar:
        bar.close()
    failed = {}
    for p in points:
        if not p["ok"]:
            failed[p["tissue"]] = failed.get(p["tissue"], 0) + 1
    print(f"{len(points)} points, {len(points) - sum(failed.values())} separated; failed or stopped "
          f"early by tissue: {failed or 'none'}", file=out)
    print(f"points: {args.output}/map.csv, {args.output}/map.json", file=out)
    return 0


def _tqdm(total):
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return tqdm(total=total, desc="map points", file=sys.stderr, disable=not sys.stderr.isatty())


def _kpa(stress: float) -> str:
    return f"{stress * 1e3:.4g} kPa" if math.isfinite(stress) else "not known"


def cmd_solve(args, out) -> int:
    import time

    from ngrve.design.maps import read_points, read_spec
    from ngrve.design.solve import (Bounds, Surrogate, objective_named, solve, solve_verified,
                                    tissue_values, verify)

    t0 = time.perf_counter()
    goal = objective_named(args.objective)
    name, E, w = tissue_values(args.tissue, args.E, args.w)
    points = read_points(args.map)
    base = read_spec(args.map).base
    surrogate = Surrogate(points, E=E, objective=goal.name)
    _quiet_mesh_warnings()
    kind = "peak strain" if goal.adhesion else "strain at the preload"

    def box(given, i):
        return tuple(given) if given else (math.exp(surrogate.lo[i]), math.exp(surrogate.hi[i]))

    def ran(p):
        return (f"pull-off {_kpa(p['pull_off_stress'] if p.get('ok') else math.nan)}, {kind} {goal.strain(p):.3g}"
                if goal.qualifies(p) else "")

    bounds = Bounds(box(args.r, 0), box(args.h_over_r, 1), box(args.s_over_r, 2))
    rows = [("tissue", f"{name} (E {E:g} MPa, w {w:g} N/mm)"),
            ("objective", f"{goal.name}, {kind} <= {args.max_strain:g}")]
    if args.no_verify:
        design = solve(surrogate, E, bounds, goal.name, args.max_strain, name, w)
    else:
        solved = solve_verified(points, E, bounds, goal.name, args.max_strain, name, w, base=base)
        design = solved.design
        for k, (d, p) in enumerate(solved.rounds, start=1):
            rows.append((f"round {k}", f"r {d.r:.4g} mm, h/r {d.h_over_r:.3g}, s/r {d.s_over_r:.3g}: predicted "
                                       f"pull-off {_kpa(d.pull_off_stress)}, {kind} {d.strain:.3g}; run {ran(p)}"
                                       f"{'; ' if ran(p) else ''}{p['reason'][:60]}"))
        rows.append(("infill", "converged (a run agreed with its prediction)" if solved.converged
                     else f"not converged in {len(solved.rounds)} rounds: the best run is taken"))
    rows += [("pillar_radius", f"{design.r:.4g} mm"),
             ("pillar_height", f"{design.h_over_r * design.r:.4g} mm  (h/r {design.h_over_r:.3g})"),
             ("spacing (gap)", f"{design.s_over_r * design.r:.4g} mm  (s/r {design.s_over_r:.3g})"),
             ("predicted", f"pull-off stress {_kpa(design.pull_off_stress)}, {kind} {design.strain:.3g}")]
    if not args.no_verify:
        p = solved.point
        rows.append(("at the map's mesh", f"{ran(p)} ({p['reason']})"))
    if design.best_map_point:
        b = design.best_map_point
        rows.append(("best map point", f"r {b['r']:.4g} mm, h/r {b['h_over_r']:.3g}, s/r {b['s_over_r']:.3g}: "
                                       f"pull-off {_kpa(b['pull_off_stress'])}, {kind} {b['strain']:.3g} (E {b['E']:g} MPa)"))
    if not args.no_verify:
        v = verify(design, base=base)
        change = (goal.value(v) / goal.value(p) - 1) if goal.adhesion else (v["strain"] / goal.strain(p) - 1)
        rows.append(("finer mesh", f"pull-off {_kpa(v['pull_off_stress'])}, {kind} {v['strain']:.3g} ({100 * change:+.2f}% "
                                   f"from the map's mesh in the objective's figure); fidelity {v['fidelity']}, "
                                   f"{v['dofs']} DOFs, {v['wall_time']:.1f} s, {v['reason']}"
                                   + "".join(f"; before: {f}" for f in v["failed"])))
    rows.append(("time", f"{time.perf_counter() - t0:.1f} s"))
    for label, value in rows:
        print(f"{label:<19}{value}", file=out)
    print("\n# config keys of the design (ngrve run --set KEY=VALUE, or a TOML file)", file=out)
    for key, value in {**base, **design.keys()}.items():
        text = f'"{value}"' if isinstance(value, str) else f"{value:.6g}"
        print(f"{key} = {text}", file=out)
    return 0


def _quiet_mesh_warnings() -> None:
    """The design's runs are outside the measured rows of README "Default meshes" by design (other
    radii, tissues); their accuracy class is the map's (``accuracy`` of each point), so the
    per-run warning is noise here."""
    import logging

    logging.getLogger("ngrve.simulate").setLevel(logging.ERROR)


def cmd_page(args, out) -> int:
    from ngrve.design.maps import TABLE2, read_points
    from ngrve.design.page import write_page

    if not args.output.endswith(".html"):
        raise ConfigError("--output", f"{args.output!r} must end in .html")
    points = read_points(args.map)
    print(write_page(points, args.output, table2=list(TABLE2)), file=out)
    return 0
