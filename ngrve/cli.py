"""The ``ngrve`` command line: ``config``, ``mesh``, ``run`` (and ``run --resume``), ``sweep``,
``upscale``, ``design`` (:mod:`ngrve.design.cli`), ``info``, ``plot``, ``export``.

Bad input exits with status 2 and one line ``ngrve: error: KEY: reason`` on stderr, before any
meshing starts; no traceback.
"""

from __future__ import annotations

import argparse
import logging
import os
import sys

from ._version import __version__
from .errors import ConfigError, NgrveError
from .runtime import mpi_rank, mpi_ranks

EXIT_BAD_INPUT = 2


def _add_config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", nargs="?", help="run configuration (TOML); default: the nominal "
                   "configuration 5 (s = 0.256 mm gap, h = 0.070 mm) with czm3")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="TABLE.KEY=VALUE",
                   help="override one config key, e.g. --set geometry.cell=triangle (repeatable)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="ngrve",
        description="Adhesive pull-off of soft incompressible substrates from rigid "
                    "micro-pillared surfaces (NGSolve / Netgen OCC). Units: mm, N, MPa.")
    parser.add_argument("--version", action="version", version=f"ngrve {__version__}")
    parser.add_argument("-v", "--verbose", action="count", default=0, help="log more (-v, -vv)")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p_mesh = sub.add_parser("mesh", help="build the mesh of a config and print its statistics")
    _add_config_args(p_mesh)
    p_mesh.add_argument("-o", "--output", metavar="MESH",
                        help="also write the mesh: .vtu (ParaView) or .vol / .vol.gz (Netgen)")
    p_mesh.add_argument("--show-config", action="store_true", help="print the resolved config")

    p_config = sub.add_parser("config", help="print the resolved config as TOML, every key with "
                              "its unit and allowed range: a file to start from")
    _add_config_args(p_config)

    p_run = sub.add_parser("run", help="run one compress-retract simulation")
    _add_config_args(p_run)
    p_run.add_argument("-o", "--output", metavar="OUT.h5", help="history file (overrides output.file)")
    p_run.add_argument("--profile", action="store_true",
                       help="print where the time went: seconds by phase and kind of work "
                            "(also stored in the history file, group profile/)")
    p_run.add_argument("--error-estimate", action="store_true",
                       help="run the case again one mesh level coarser (twice the rim element) and "
                            "report |F_h - F_2h| as the mesh error estimate (stored in the history's "
                            "summary; the coarse history goes to OUT-coarse.h5)")
    p_run.add_argument("--resume", metavar="OUT.h5", help="continue the unfinished run of OUT.h5 "
                       "(its OUT.h5.part file) from its last snapshot; takes no config")

    p_sweep = sub.add_parser("sweep", help="run the cases of a study file in parallel, one history "
                             "file per case, plus index.csv")
    p_sweep.add_argument("study", metavar="STUDY.toml")
    p_sweep.add_argument("-o", "--output", required=True, metavar="FOLDER")
    p_sweep.add_argument("--workers", type=int, help="parallel runs (default: cores / NGSolve threads; "
                         "with --dask slurm: jobs, default one per case)")
    p_sweep.add_argument("--dask", metavar="local|tcp://HOST:PORT|slurm",
                         help="run the cases on Dask: a local cluster, the scheduler at that "
                              "address, or SLURM jobs (pip install \"ngrve[cluster]\")")

    p_up = sub.add_parser("upscale", help="the homogenised cohesive law of a lattice cell's run "
                          "(traction per cell area on the grip displacement), as a [cohesive] table "
                          "for a probe config")
    p_up.add_argument("file", metavar="CELL.h5")
    p_up.add_argument("-o", "--output", metavar="LAW.toml", help="write the table there (default: print it)")

    from .design.cli import add_parser as add_design_parser

    add_design_parser(sub)

    p_info = sub.add_parser("info", help="one-line summary of each history file (a table for many)")
    p_info.add_argument("files", nargs="+", metavar="OUT.h5")

    p_plot = sub.add_parser("plot", help="force-displacement curves of history files, pull-off "
                            "marked (--tangential: the shear phase)")
    p_plot.add_argument("files", nargs="+", metavar="OUT.h5")
    p_plot.add_argument("-o", "--output", default="ngrve-plot.png", metavar="FIG.png",
                        help="figure file (.png, .pdf, .svg; default ngrve-plot.png)")
    p_plot.add_argument("--tangential", action="store_true",
                        help="the shear phase instead: tangential force against travel, the "
                             "static traction marked, mu F_n dashed")

    p_export = sub.add_parser("export", help="write a stored state for ParaView (.vtu) or as an "
                              "offline webgui scene (--html)")
    p_export.add_argument("file", metavar="OUT.h5")
    p_export.add_argument("--step", default="peak", help="a step number or first_contact, "
                          "max_compression, peak, last (default peak)")
    p_export.add_argument("--html", action="store_true", help="write a self-contained HTML scene "
                          "(Netgen webgui, viewer inlined) instead of VTK")
    p_export.add_argument("--field", default="sigma_zz", choices=("sigma_zz", "pressure", "displacement"),
                          help="field of the HTML scene (default sigma_zz, MPa)")
    p_export.add_argument("-o", "--output", required=True, metavar="STATE.vtu|SCENE.html")
    return parser


def _load(args):
    from .config import load_config

    overrides = list(args.overrides)
    if getattr(args, "output", None) and args.command == "run":
        overrides.append(f"output.file={args.output!r}".replace("'", '"'))
    return load_config(args.config, overrides)


def _print_rows(rows, out) -> None:
    for label, value in rows:
        print(f"{label:<21}{value}", file=out)


def _mesh_rows(config, model) -> list[tuple[str, str]]:
    g, s = config.geometry, model.statistics
    kind = f"lattice/{g.cell}" if g.model == "lattice" else f"probe/{g.probe_symmetry}"
    rows = [("model", f"{kind}  (dim {s.dim})")]
    if g.model == "lattice":
        rows += [("pitch", f"{g.pitch:.6g} mm  (spacing {g.spacing:g} mm read as {g.spacing_is})"),
                 ("cell area", f"{model.geometry.area:.6g} mm^2  ({model.geometry.fraction:.6g} pillar)")]
    radius = "pillar radius" if g.model == "lattice" or g.surface == "pillars" else "contact zone"
    rows += [
        ("elements", f"{s.elements}  (vertices {s.vertices}, surface elements {s.surface_elements})"),
        ("rim size asked", f"{model.rim_size:.4g} mm"),
        *_band_rows(config),
        ("edge at rim", f"{s.rim_edge_length:.4g} mm (mean)"),
        ("refined surface", f"{s.refined_surface_elements} elements, mean edge "
                            f"{s.mean_edge_length_refined:.4g} mm"),
        (f"along {radius}", f"{s.elements_along_radius:.3g} elements"),
        ("build time", f"{model.build_seconds:.3f} s"),
    ]
    return rows


def _band_rows(config) -> list[tuple[str, str]]:
    from .sizing import rim_band

    m, band = config.mesh, rim_band(config)
    preset = f"  (mesh.fidelity = {m.fidelity})" if m.fidelity != "custom" else ""
    if band is None:
        return [("rim band", f"none{preset}")] if preset else []
    return [("rim band", f"{band.size * 1e3:.3g} um elements from {band.inner * 1e3:.3g} um inside "
                         f"to {band.outer * 1e3:.3g} um outside the rim{preset}")]


def cmd_config(args, out=sys.stdout) -> int:
    """``ngrve config [CONFIG] [--set ...]``: the resolved config, ranges as comments (the keys'
    meanings: ``python -c "import ngrve.config; help(ngrve.config)"``)."""
    print(_load(args).to_toml(ranges=True), end="", file=out)
    return 0


def cmd_mesh(args, out=sys.stdout) -> int:
    from .meshing import build_mesh, write_mesh
    from .runtime import task_manager

    config = _load(args)
    if args.output and not (args.output.endswith((".vtu", ".vol", ".vol.gz"))):
        raise ConfigError("--output", f"unknown mesh format of {args.output!r} "
                          "(allowed: .vtu, .vol, .vol.gz)")
    if args.show_config:
        print(config.to_toml(), file=out)
    with task_manager(config.solver.threads):
        model = build_mesh(config)
    rows = _mesh_rows(config, model)
    if args.output:
        rows.append(("written", write_mesh(model.mesh, args.output)))
    _print_rows(rows, out)
    return 0


def cmd_run(args, out=sys.stdout) -> int:
    from .simulate import resume, simulate

    command_line = "ngrve " + " ".join(sys.argv[1:])
    if args.resume:
        if args.config or args.overrides or args.output:
            raise ConfigError("--resume", "takes only the history file; the config is the stored one")
        config = None
    else:
        config = _load(args)
        if args.error_estimate:
            from .estimate import coarser

            coarser(config)  # a coarser level that is no valid mesh is refused before any work
    progress = _progress_bar(out)
    try:
        step = progress.update if progress else None
        sim = (resume(args.resume, callback=step, command_line=command_line) if args.resume
               else simulate(config, callback=step, command_line=command_line))
        config = sim.config
    finally:
        if progress:
            progress.close()
    r = sim.result
    unit = "per pillar" if config.geometry.model == "lattice" else "whole probe"
    rows = _mesh_rows(config, sim.model) + [
        ("DOFs", str(sim.dofs)),
        ("pull-off force", f"{r.pull_off_force:.6g} N {unit}  ({r.pull_off_force * 1e3:.4g} mN) "
                           f"at d = {r.pull_off_displacement:.5g} mm"),
    ]
    if sim.apparent_pull_off_stress is not None:
        rows.append(("apparent stress", f"{sim.apparent_pull_off_stress:.6g} MPa"))
    rows += _traction_rows(r.traction, unit)
    rows += [
        ("max compression", f"{r.max_compression_force:.6g} N at d = {r.max_compression_displacement:.5g} mm"),
        ("steps", f"{r.steps} accepted, {r.rejected_steps} rejected, {r.newton_iterations} Newton "
                  f"iterations"),
        ("end", r.reason),
        ("wall time", f"{sim.wall_seconds:.2f} s (set-up {sim.setup_seconds:.2f} s)"),
        ("history", sim.output or "(none)"),
    ]
    if args.error_estimate:
        rows += _error_estimate_rows(sim, out)
    _print_rows(rows, out)
    if args.profile:
        print(profile_table(r.profile, sim.setup_seconds), file=out)
    return 0 if r.completed else 1


def _error_estimate_rows(sim, out) -> list[tuple[str, str]]:
    """Run the coarser level of ``sim`` (:mod:`ngrve.estimate`), store the estimate with the
    history, and return its rows."""
    from .estimate import estimate_error
    from .io.history import add_summary

    progress = _progress_bar(out)
    try:
        est = estimate_error(sim.config, sim.result.pull_off_force, sim.output,
                             callback=progress.update if progress else None)
    finally:
        if progress:
            progress.close()
    if sim.output and mpi_rank() == 0:
        add_summary(sim.output, est.summary())
    ended = "" if est.coarse_completed else "  (the coarse run did not separate)"
    return [("coarse pull-off", f"{est.coarse_pull_off_force:.6g} N  ({est.changed} halved){ended}"),
            ("mesh error estimate", f"{est.estimate:.3g} N  ({100 * est.relative:.2f}%, |F_h - F_2h|: "
                                    "an indicator, not a bound, before the asymptotic range)"),
            ("coarse history", est.coarse_output or "(none)")]


def profile_table(profile: dict, setup: float) -> str:
    """The time split of a run (:meth:`ngrve.solve.protocol.Protocol.profile`) as a text table,
    seconds by phase and kind, with the share of the run's protocol time."""
    kinds = ("assemble", "factor", "solve", "krylov", "residual", "constraint", "interface", "other",
             "total")
    total = sum(row["total"] for row in profile.values()) or 1.0
    lines = [f"{'phase':<10}" + "".join(f"{k:>11}" for k in kinds) + f"{'tries':>7}{'accepted':>9}"]
    profile = {stage: {"krylov": 0.0, **row} for stage, row in profile.items()}  # (older files)
    rows = list(profile.items()) + [("all", {k: sum(r[k] for r in profile.values())
                                              for k in kinds + ("tries", "accepted")})]
    for stage, row in rows:
        lines.append(f"{stage:<10}" + "".join(f"{row[k]:>11.2f}" for k in kinds)
                     + f"{row['tries']:>7d}{row['accepted']:>9d}")
    share = {k: sum(r[k] for r in profile.values()) / total for k in kinds[:-1]}
    lines.append(f"{'share':<10}" + "".join(f"{100 * share[k]:>10.1f}%" for k in kinds[:-1])
                 + f"  (set-up {setup:.2f} s: mesh, forms, compilation)")
    return "time split (s)\n" + "\n".join(lines)


def _traction_rows(traction: dict, unit: str) -> list[tuple[str, str]]:
    """The shear phase's figures (:func:`ngrve.solve.shear.traction_summary`), if it had one."""
    if not traction:
        return []
    t = traction
    rows = [("static traction", f"{t['static_traction']:.6g} N {unit} at travel "
                                f"{t['static_traction_travel']:.5g} mm, F_t/F_n "
                                f"{t['static_friction_coefficient']:.4g}")]
    if t["sliding_traction"] == t["sliding_traction"]:  # not NaN: the contact slid as a whole
        rows.append(("sliding traction", f"{t['sliding_traction']:.6g} N {unit} from travel "
                                         f"{t['sliding_onset_travel']:.5g} mm, F_t/F_n "
                                         f"{t['sliding_friction_coefficient']:.4g}"))
    else:
        rows.append(("sliding traction", "no gross sliding over the travel"))
    return rows


def _info_row(h) -> dict[str, str]:
    g, c = h.config.geometry, h.config.cohesive
    model = f"{g.model}/{g.cell}" if g.model == "lattice" else f"probe/{g.probe_symmetry}"
    s = h.summary
    stress = s.get("apparent_pull_off_stress")
    m = h.config.mesh
    mesh = (f"{m.elements_in_cohesive_zone:g}/l" if m.elements_in_cohesive_zone
            else f"{m.elements_per_radius:g}/r")
    if m.rim_band_elements > 0:
        mesh += f" band {m.rim_band_elements:g}"
    return {
        "file": h.path, "complete": "yes" if h.complete else "NO",
        "model": model, "cohesive": c.preset if c.preset != "none" else c.law,
        "mesh": mesh, "dofs": str(s.get("dofs", h.attrs.get("dofs", ""))), "steps": str(h.steps),
        "pull-off mN": f"{h.pull_off_force * 1e3:.5g}",
        "stress kPa": f"{stress * 1e3:.4g}" if stress is not None else "",
        "traction mN": (f"{s['static_traction'] * 1e3:.5g}"
                        if isinstance(s.get("static_traction"), float) else ""),
        "wall s": f"{s['wall_time_total']:.1f}" if "wall_time_total" in s else "",
        "end": str(s.get("reason", "running or killed")),
    }


def cmd_sweep(args, out=sys.stdout) -> int:
    import contextlib

    from .config import Config
    from .sweep import check_dask_spec, dask_client, load_study, sweep

    if args.workers is not None and args.workers < 1:
        raise ConfigError("--workers", f"must be >= 1, got {args.workers}")
    if args.dask is not None:
        check_dask_spec(args.dask)
    cases = load_study(args.study, args.output)  # validates every case before any run
    print(f"{len(cases)} cases -> {args.output}", file=out)
    client = contextlib.nullcontext()
    if args.dask is not None:
        threads = Config.from_toml(cases[0].config_toml).solver.threads
        workers = args.workers or (len(cases) if args.dask == "slurm" else None)
        client = dask_client(args.dask, workers=workers, threads=threads)

    def progress(row):
        force = row.get("pull_off_force")
        text = f"{force * 1e3:.5g} mN" if isinstance(force, float) else row.get("reason", "")
        print(f"  case {row['case']:3d} {row['status']:<8} {text}", file=out, flush=True)

    with client as executor:
        rows = sweep(args.study, args.output, workers=args.workers, executor=executor, progress=progress)
    failed = [r for r in rows if r["status"] == "failed"]
    print(f"index: {args.output}/index.csv ({len(rows) - len(failed)} finished, {len(failed)} failed)",
          file=out)
    return 1 if failed else 0


def cmd_upscale(args, out=sys.stdout) -> int:
    from .config import Config
    from .upscale import law_of_run

    law = law_of_run(args.file)
    text = law.toml()
    Config.from_toml(text)  # the table is a valid config before it is written
    if not args.output:
        print(text, end="", file=out)
        return 0
    try:
        with open(args.output, "w") as f:
            f.write(text)
    except OSError as exc:
        raise ConfigError("--output", f"cannot write {args.output!r}: {exc.strerror}") from None
    print(f"{args.output}: strength {max(law.tractions):.6g} MPa, work {law.law_work:.6g} N/mm, "
          f"{len(law.openings)} tension and {len(law.pressures)} compression knots; use it as "
          f"ngrve run {args.output} --set geometry.model=probe ...", file=out)
    return 0


def cmd_info(args, out=sys.stdout) -> int:
    from .io.results import open_history

    rows = [_info_row(open_history(path)) for path in args.files]
    keys = list(rows[0])
    width = {k: max(len(k), *(len(r[k]) for r in rows)) for k in keys}
    if len(rows) > 1:
        print("  ".join(k.ljust(width[k]) for k in keys).rstrip(), file=out)
    for r in rows:
        print("  ".join(r[k].ljust(width[k]) for k in keys).rstrip(), file=out)
    return 0


def cmd_plot(args, out=sys.stdout) -> int:
    from .io.results import open_history
    from .viz import plot_histories, plot_traction

    if not args.output.endswith((".png", ".pdf", ".svg")):
        raise ConfigError("--output", f"unknown figure format of {args.output!r} (allowed: .png, .pdf, .svg)")
    histories = [open_history(path) for path in args.files]
    if args.tangential:
        try:
            print(plot_traction(histories, args.output), file=out)
        except ValueError as exc:
            raise ConfigError("--tangential", str(exc)) from None
        return 0
    print(plot_histories(histories, args.output), file=out)
    return 0


def cmd_export(args, out=sys.stdout) -> int:
    from .io.results import open_history

    wanted = ".html" if args.html else ".vtu"
    if not args.output.endswith(wanted):
        raise ConfigError("--output", f"{args.output!r} must end in {wanted}"
                          + (" with --html" if args.html else " (or give --html for a scene)"))
    state = open_history(args.file).deformed(args.step)
    if args.html:
        from .viz import write_scene

        print(write_scene(state, args.output, field=args.field), file=out)
    else:
        print(state.write_vtk(args.output), file=out)
    return 0


def cmd_design(args, out=sys.stdout) -> int:
    from .design.cli import run

    return run(args, out)


class _Bar:
    """A one-line progress display on a terminal: step, displacement, force."""

    def __init__(self, stream):
        self.stream = stream

    def update(self, rec) -> None:
        self.stream.write(f"\r  step {rec.step:4d}  {rec.phase:8s}  d = {rec.displacement:+.5f} mm  "
                          f"F = {rec.force:+.4e} N ")
        self.stream.flush()

    def close(self) -> None:
        self.stream.write("\n")
        self.stream.flush()


def _progress_bar(out):
    """tqdm-like single-line progress on interactive terminals; quiet in CI logs and pipes."""
    stream = sys.stderr
    return _Bar(stream) if stream.isatty() and mpi_rank() == 0 else None


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    level = [logging.WARNING, logging.INFO, logging.DEBUG][min(args.verbose, 2)]
    if mpi_rank() != 0:  # the other MPI ranks log errors only (rank 0 speaks for the run)
        level = max(level, logging.ERROR)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s")
    # over MPI ranks (ngrve.parallel) rank 0 alone prints
    errors = sys.stderr if mpi_rank() == 0 else open(os.devnull, "w")
    try:
        commands = {"config": cmd_config, "mesh": cmd_mesh, "run": cmd_run, "sweep": cmd_sweep,
                    "info": cmd_info, "plot": cmd_plot, "export": cmd_export, "upscale": cmd_upscale,
                    "design": cmd_design}
        out = sys.stdout  # the stream of now, not of import time
        if mpi_ranks() > 1:
            from . import parallel

            world = parallel.world()  # a one-line error where mpi4py is missing
            if args.command != "run":
                raise NgrveError(f"started as one of {world.size} MPI ranks: of the commands only "
                                 f"`ngrve run` is distributed over ranks; run `ngrve {args.command}` "
                                 "as one process")
            if not world.root:
                out = open(os.devnull, "w")
        return commands[args.command](args, out)
    except ConfigError as exc:
        print(f"ngrve: error: {exc}", file=errors)
        return EXIT_BAD_INPUT
    except NgrveError as exc:
        print(f"ngrve: error: {exc}", file=errors)
        return 1
    except KeyboardInterrupt:
        print("ngrve: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
