"""The probe on the pillared surface: the direct model against the upscaled one, and at the paper's scale.

    python studies/probe_on_pillars.py [--fast] [--pillars 7,19,37,126] [--direct 4:pillar,4:centroid,7:pillar]

The paper multiplies its cell's pull-off by a guessed number of pillars (Sec. 3.2: 252 / 80 /
40 for its half-pillar cell, i.e. 126 pillars in contact, 40 or 20 on the contact perimeter).
Every probe here is sized for N pillars in contact under the cell's own mean pressure: Hertz
radius a = sqrt(N A / pi), preload N x 1.2e-4 N, and R from Hertz's mean pressure
4 E* a / (3 pi R) = 1.2e-4 N / A (A the cell area).

Upscaled (:mod:`ngrve.upscale`):

1. The cell: nominal configuration 5 (czm3, gap reading, the paper's preload 1.2e-4 N per
   pillar), axisymmetric cell, 7 um rim, mesh.fidelity = "reference" (-0.01% against the
   converged reference of studies/data/references.json); ``--fast``: 10 el/r (+1.4%).
2. Its homogenised law: T = F / A against the grip displacement, the drop after the peak
   carrying the cell's work past it, and the compression branch as a compliant contact.
3. The smooth probe (compliant spherical cap, axisymmetric) pressed onto the rigid flat that
   carries this law, and pulled off. Mesh: 5 elements in the law's cohesive-zone length
   E* W / T_peak^2 (``--fast``: 3).

Direct (``geometry.surface = "pillars"``, :mod:`geometry.probe`): the same compliant cap, its
symmetry sector (30 degrees over a pillar centre, 60 over a centroid), on the rigid pillars
themselves, DIRECT_ELEMENTS el/r at every rim the contact zone reaches (1.25 a_Hertz + p / 2).
Each direct probe is compared with the upscaled probe of the same R, preload and cap height
from two laws: the converged cell's, and a wedge cell's at the direct model's own mesh (so
that the difference is the upscaling's, not the mesh's). Per pillar of the sector (and its
copies in the whole probe): the fraction of its top bonded and the mean damage there, at the
preload and at the peak. Costs: DOFs, wall time and peak memory (each direct run in its own
process), and the DOFs of the direct meshes of larger probes (meshed, not run).

``--fast``: the cell at 10 el/r, one upscaled probe (7 pillars), and one direct probe pressing a
single pillar (R = 2 mm, 5e-5 N, 4 el/r) against the isolated pillar's wedge cell (s = 0.512
mm, the same preload and mesh): a sphere of R >> r bonded to one pillar top is that pillar
pulled off a thick substrate.

Writes studies/out/probe_on_pillars.md, probe_on_pillars_fig.png (laws and curves),
probe_on_pillars_map.png (pillars at the peak), probe_on_pillars_scene.html (and .png).
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import resource
import subprocess
import sys
import time

import numpy as np

from geometry.lattice import placement_sector, sector_centres
from ngrve import reference
from ngrve.config import load_config
from ngrve.io.results import open_history
from ngrve.meshing import build_mesh
from ngrve.physics.adhesion import problem_field
from ngrve.simulate import simulate
from ngrve.upscale import law_of_run

OUT = pathlib.Path(__file__).resolve().parent / "out"
RUNS = OUT / "probe_on_pillars"
CELL_PRELOAD = 1.2e-4  # N per pillar (SPEC "Loading protocol")
PAPER = {"all pillars in contact (paper: 252 / 2)": 126, "perimeter, upper (80 / 2)": 40,
         "perimeter, lower (40 / 2)": 20}
DIRECT_ELEMENTS = 4.0  # el/r of the direct probes (the wedge cell of the same mesh: 3.1% above
# the converged wedge on the nominal cell, studies/out/speed_accuracy.md)
DIRECT_HEIGHT = 2.0    # mm, cap height of the direct probes (and of their upscaled twins): >= 3.6 a at 7 pillars
# --fast: a probe pressing one pillar only; its contact zone refines that pillar alone (with the
# automatic zone, 22664 DOFs, the six neighbours' tops stayed unbonded: no point of theirs touched)
SINGLE = {"R": 2.0, "height": 1.0, "preload": 5e-5, "contact_radius": 0.2}
ISOLATED_SPACING = 0.512  # mm, gap: the largest of Table 2, the wedge cell of one pillar


def cell_run(fast: bool) -> pathlib.Path:
    """The cell's history (run here unless a finished one is found)."""
    name = "cell-axisym-10.h5" if fast else "cell-axisym-reference.h5"
    path = RUNS / name
    # the reference preset: -0.01% against the converged axisymmetric cell, and traced to
    # separation (the wide band n = 8, the earlier cell, collapses past 0.92 of its peak and jumps)
    mesh = ["mesh.elements_per_radius=10"] if fast else ["mesh.fidelity=reference"]
    if not path.exists():
        RUNS.mkdir(parents=True, exist_ok=True)
        # the whole equilibrium path: the law's work of separation is its integral
        simulate(load_config(None, ["geometry.cell=axisym", "solver.threads=1", *mesh,
                                    "solver.snap_back=follow",
                                    f"output.file={path}"]))
    return path


def probe_size(pillars: float, cell_area: float, E_star: float) -> tuple[float, float, float]:
    """(a, R, preload) of a probe with ``pillars`` in contact at the cell's mean pressure."""
    a = math.sqrt(pillars * cell_area / math.pi)
    pressure = CELL_PRELOAD / cell_area
    R = 4 * E_star * a / (3 * math.pi * pressure)
    return a, R, pillars * CELL_PRELOAD


def run_probe(law, pillars: float, n_l: float, height: float | None = None, tag: str = "") -> dict:
    base = load_config(None, [])
    a, R, preload = probe_size(pillars, law.cell_area, base.E_star)
    height = height or min(R, 5.0)
    path = RUNS / f"probe-{pillars:g}-{n_l:g}{tag}.h5"
    config = load_config(None, ["geometry.model=probe", f"geometry.probe_radius={R!r}",
                                f"geometry.probe_height={height!r}", f"loading.preload={preload!r}",
                                f"mesh.elements_in_cohesive_zone={n_l}", "solver.threads=1",
                                "loading.max_step=0.01", f"output.file={path}"] + law.overrides())
    if not _finished_with(path, config):  # a finished run of this very config is read back
        simulate(config)
    h = open_history(path)
    bonded = float(h.history["bonded_area"].max())
    a_b = math.sqrt(bonded / math.pi)
    W, sigma, E = law.work, max(law.tractions), config.E_star
    pitch = base.geometry.pitch
    return {"pillars": pillars, "R": R, "a": a, "preload": preload, "dofs": int(h.attrs["dofs"]),
            "pull_off_force": h.pull_off_force, "M": h.pull_off_force / law.pull_off_force,
            "bonded_pillars": bonded / law.cell_area, "perimeter": 2 * math.pi * a_b / pitch,
            "jkr": reference.jkr_pull_off(W, R) / law.pull_off_force,
            "md": reference.maugis_dugdale_pull_off(sigma, R, W, E) / law.pull_off_force,
            "lambda": reference.maugis_parameter(sigma, R, W, E), "reason": h.summary["reason"],
            "completed": bool(h.summary["completed"]), "steps": h.steps,
            "wall": float(h.summary["wall_time_total"]),
            "curve": (h.history["displacement"], h.history["force"])}


def _finished_with(path: pathlib.Path, config) -> bool:
    """Whether ``path`` holds a finished run of ``config``."""
    if not path.exists():
        return False
    stored = open_history(path)
    return stored.complete and stored.config.to_dict() == config.to_dict()


def direct_overrides(R: float, height: float, preload: float, placement: str,
                     elements: float) -> list[str]:
    """A direct probe's config. It traces its snap-backs (solver.snap_back = "follow"): on the
    7-pillar probe over a pillar the jump's relaxation, from 0.95 of the peak as the outer ring
    let go, ended on an inverted element after 480 s."""
    return ["geometry.model=probe", "geometry.surface=pillars", "geometry.probe_symmetry=sector",
            f"geometry.probe_placement={placement}", f"geometry.probe_radius={R!r}",
            f"geometry.probe_height={height!r}", f"loading.preload={preload!r}",
            f"mesh.elements_per_radius={elements!r}", "solver.snap_back=follow"]


def run_direct(name: str, overrides: list[str]) -> dict:
    """One direct probe in its own process (``ngrve run``; a finished file is reused): its
    history, wall time and peak memory (the largest child process so far, in MiB: run the
    probes smallest first)."""
    path, cost = RUNS / f"{name}.h5", RUNS / f"{name}.cost.json"
    if not (path.exists() and cost.exists()):
        RUNS.mkdir(parents=True, exist_ok=True)
        args = [a for o in overrides for a in ("--set", o)]
        t0 = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "ngrve", "run", *args, "-o", str(path)],
                              capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if not path.exists():
            raise RuntimeError(f"{name}: ngrve run failed ({done.returncode}): {done.stderr[-400:]}")
        memory = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        cost.write_text(json.dumps({"wall": wall, "memory_mib": memory}))
    costs = json.loads(cost.read_text())
    history = open_history(path)
    summary = history.summary
    return {"name": name, "path": path, "history": history, "dofs": int(history.attrs["dofs"]),
            "pull_off_force": history.pull_off_force, "reason": summary.get("reason", "?"),
            "completed": bool(summary.get("completed", 0)), "steps": history.steps,
            "wall": costs["wall"], "memory_mib": costs["memory_mib"],
            "curve": (history.history["displacement"], history.history["force"])}


def pillar_states(history, which: str) -> list[dict]:
    """Per pillar of the sector at a snapshot: centre (mm), copies in the whole probe (the
    sector's part of its top times 2 pi / alpha), the fraction of its top bonded, the mean
    damage of its bonded top, and the bonded points outside its rim (the wrap)."""
    g = history.config.geometry
    angle = placement_sector(g.probe_placement)
    d = history.interface(which)
    x, y, bonded, damage = d["x"], d["y"], d["bonded"] > 0, d["damage"]
    centres = np.array(sector_centres(g.pitch, g.probe_placement, float(np.hypot(x, y).max()),
                                      g.pillar_radius))
    nearest = np.argmin(np.hypot(x[:, None] - centres[None, :, 0], y[:, None] - centres[None, :, 1]), axis=1)
    rho = np.hypot(x - centres[nearest, 0], y - centres[nearest, 1])
    out = []
    for k, (cx, cy) in enumerate(centres):
        top = (nearest == k) & (rho < g.pillar_radius)
        if not top.any():
            continue
        if math.hypot(cx, cy) < 1e-9:
            share = angle / (2 * math.pi)
        elif abs(cy) < 1e-9 or abs(-math.sin(angle) * cx + math.cos(angle) * cy) < 1e-9:
            share = 0.5
        else:
            share = 1.0
        on = top & bonded
        out.append({"centre": (float(cx), float(cy)), "distance": math.hypot(cx, cy),
                    "copies": share * 2 * math.pi / angle, "bonded": float(on.sum() / top.sum()),
                    "damage": float(damage[on].mean()) if on.any() else math.nan,
                    "wrap": int(((nearest == k) & ~top & bonded).sum())})
    return out


def pillar_counts(states: list[dict]) -> dict:
    """Whole-probe pillar counts: tops bonded (sum of copies x bonded fraction), and the pillars
    more than half bonded that are intact (mean damage < 0.5) or damaged (>= 0.5)."""
    held = [s for s in states if s["bonded"] > 0.5]
    return {"bonded": sum(s["copies"] * s["bonded"] for s in states),
            "intact": sum(s["copies"] for s in held if s["damage"] < 0.5),
            "damaged": sum(s["copies"] for s in held if s["damage"] >= 0.5)}


def mesh_dofs(overrides: list[str]) -> tuple[int, float]:
    """(DOFs, mesh seconds) of a direct probe's mesh, built but not run (the run's own field)."""
    t0 = time.perf_counter()
    config = load_config(None, overrides)
    model = build_mesh(config)
    field, _ = problem_field(config, model.mesh, model.geometry)
    return field.ndof, time.perf_counter() - t0


def figure(law, rows, path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4))
    x = [-v for v in reversed(law.penetrations)] + list(law.openings)
    y = [-v for v in reversed(law.pressures)] + list(law.tractions)
    left.plot([1e3 * v for v in x], [1e3 * v for v in y], "k.-")
    left.set(xlabel="opening (um)", ylabel="traction (kPa)", title="homogenised law of the cell")
    for r in rows:
        d, F = r["curve"]
        right.plot(d, F / law.pull_off_force, label=f"R = {r['R']:.2f} mm ({r['bonded_pillars']:.0f} bonded)")
    right.set(xlabel="grip displacement (mm)", ylabel="force / cell pull-off", title="upscaled probes")
    right.axhline(0, color="0.7", lw=0.5)
    right.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def unfolded(states: list[dict], angle: float) -> list[tuple[float, float, dict]]:
    """The sector's pillars mapped to the whole probe by the mirror group of the sector (its
    sides at 0 and ``angle``): (x, y, state) per pillar, each once."""
    out: list[tuple[float, float, dict]] = []
    turns = int(round(2 * math.pi / angle)) // 2
    for s in states:
        cx, cy = s["centre"]
        for k in range(turns):
            phi = 2 * k * angle
            for mirror in (False, True):
                x, y = (cx, -cy) if mirror else (cx, cy)
                x, y = math.cos(phi) * x - math.sin(phi) * y, math.sin(phi) * x + math.cos(phi) * y
                if all(math.hypot(x - u, y - v) > 1e-6 for u, v, _ in out):
                    out.append((x, y, s))
    return out


def map_figure(directs: list[dict], path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    fig, axes = plt.subplots(1, len(directs), figsize=(4.2 * len(directs), 4.2), squeeze=False)
    for ax, d in zip(axes[0], directs):
        g = d["history"].config.geometry
        angle = placement_sector(g.probe_placement)
        extent = 0.0
        for x, y, s in unfolded(d["peak"], angle):
            if s["bonded"] <= 0.02:
                color = "0.85"
            else:
                color = plt.cm.RdYlGn(1 - s["damage"]) if not math.isnan(s["damage"]) else "0.85"
            ax.add_patch(Circle((x, y), g.pillar_radius, color=color, ec="k", lw=0.3,
                                alpha=0.3 + 0.7 * min(s["bonded"], 1.0)))
            if s["bonded"] > 0:  # the window: the bonded pillars and two pitches around them
                extent = max(extent, math.hypot(x, y) + 2 * g.pitch)
        ax.set(xlim=(-extent, extent), ylim=(-extent, extent), aspect="equal", xlabel="x (mm)",
               ylabel="y (mm)", title=f"{d['label']}: pillars at the peak")
    fig.text(0.5, 0.01, "colour: 1 - mean damage of the bonded top (green intact, red separated); "
             "opacity: bonded fraction; grey: not bonded", ha="center", fontsize=8)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    fig.savefig(path, dpi=120)
    plt.close(fig)


def curves_figure(directs: list[dict], path: pathlib.Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for d, color in zip(directs, ("C0", "C1", "C2", "C3")):
        x, F = d["curve"]
        ax.plot(x, 1e3 * F, color=color, label=f"direct, {d['label']}")
        for twin, style in zip(d["twins"], ("--", ":")):
            x, F = twin["curve"]
            ax.plot(x, 1e3 * F, style, color=color, label=f"upscaled ({twin['law_name']})")
    ax.axhline(0, color="0.7", lw=0.5)
    ax.set(xlabel="grip displacement (mm)", ylabel="force on the whole probe (mN)",
           title="direct and upscaled probes on the pillars")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def scene(direct: dict, html: pathlib.Path) -> str:
    """The deformed sector at the peak, sigma_zz, as an offline webgui scene (and its PNG
    where Chromium is installed)."""
    from ngrve.viz import find_browser, screenshot, write_scene

    write_scene(direct["history"].deformed("peak"), html, field="sigma_zz",
                title=f"direct probe {direct['label']}: sigma_zz (MPa) at the peak")
    if find_browser():
        try:
            screenshot(html, html.with_suffix(".png"))
            return f"![scene]({html.with_suffix('.png').name})"
        except RuntimeError as error:
            return f"(scene not rendered: {error})"
    return f"(scene: {html.name}; no Chromium to render it)"


def single_pillar(cell_law) -> dict:
    """--fast: a probe pressing one pillar (SINGLE) against that pillar's wedge cell at the
    isolated spacing, the same preload and DIRECT_ELEMENTS."""
    R, H, F = SINGLE["R"], SINGLE["height"], SINGLE["preload"]
    direct = run_direct(f"direct-single-{DIRECT_ELEMENTS:g}",
                        direct_overrides(R, H, F, "pillar", DIRECT_ELEMENTS)
                        + [f"mesh.contact_radius={SINGLE['contact_radius']!r}", "solver.threads=1"])
    cell_path = RUNS / f"cell-wedge-isolated-{DIRECT_ELEMENTS:g}.h5"
    if not cell_path.exists():
        simulate(load_config(None, [f"geometry.spacing={ISOLATED_SPACING}", f"loading.preload={F!r}",
                                    f"mesh.elements_per_radius={DIRECT_ELEMENTS!r}", "solver.threads=1",
                                    f"output.file={cell_path}"]))
    cell = open_history(cell_path)
    states = pillar_states(direct["history"], "max_compression")
    return {**direct, "label": "one pillar", "cell_pull_off": cell.pull_off_force,
            "ratio": direct["pull_off_force"] / cell.pull_off_force, "preload": F, "R": R,
            "compressed": states, "peak": pillar_states(direct["history"], "peak")}


def direct_rows(specs: list[tuple[float, str]], law, law_mesh, n_l: float) -> list[dict]:
    """The direct probes of ``specs`` (pillars, placement), smallest first, each with its
    upscaled twins (the same R, preload and cap height) from ``law`` and ``law_mesh``."""
    base = load_config(None, [])
    rows = []
    for pillars, placement in sorted(specs, key=lambda s: (s[0], placement_sector(s[1]))):
        a, R, preload = probe_size(pillars, law.cell_area, base.E_star)
        row = run_direct(f"direct-{pillars:g}-{placement}-{DIRECT_ELEMENTS:g}",
                         direct_overrides(R, DIRECT_HEIGHT, preload, placement, DIRECT_ELEMENTS))
        twins = []
        for twin_law, name, tag in ((law, "converged cell", "-h2"), (law_mesh, "cell at the direct mesh", "-h2-mesh")):
            twin = run_probe(twin_law, pillars, n_l, height=DIRECT_HEIGHT, tag=tag)
            twins.append({**twin, "law_name": name})
        row.update(label=f"{pillars:g} pillars, over a {placement}", pillars=pillars, R=R, a=a,
                   preload=preload, placement=placement, twins=twins,
                   compressed=pillar_states(row["history"], "max_compression"),
                   peak=pillar_states(row["history"], "peak"))
        rows.append(row)
    return rows


def mesh_cell_run() -> pathlib.Path:
    """The nominal wedge cell at the direct probes' mesh (DIRECT_ELEMENTS el/r), traced."""
    path = RUNS / f"cell-wedge-{DIRECT_ELEMENTS:g}.h5"
    if not path.exists():
        RUNS.mkdir(parents=True, exist_ok=True)
        simulate(load_config(None, [f"mesh.elements_per_radius={DIRECT_ELEMENTS!r}",
                                    "solver.snap_back=follow", f"output.file={path}"]))
    return path


def _fmt_counts(states: list[dict]) -> str:
    c = pillar_counts(states)
    return f"{c['bonded']:.1f} / {c['intact']:g} / {c['damaged']:g}"


def direct_lines(directs: list[dict], F_cell: float) -> list[str]:
    lines = ["| direct probe | R (mm) | preload (N) | DOFs | steps | wall (s) | memory (MiB) | pull-off (mN) "
             "| M = F / F_cell | upscaled, converged cell (mN) | upscaled, cell at this mesh (mN) | "
             "direct / upscaled at this mesh | tops bonded / intact / damaged at the preload | at the peak | end |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for d in directs:
        conv, mesh = d["twins"]
        lines.append(f"| {d['label']} | {d['R']:.3f} | {d['preload']:.3e} | {d['dofs']} | {d['steps']} | "
                     f"{d['wall']:.0f} | {d['memory_mib']:.0f} | {1e3 * d['pull_off_force']:.4f} | "
                     f"{d['pull_off_force'] / F_cell:.2f} | {1e3 * conv['pull_off_force']:.4f} | "
                     f"{1e3 * mesh['pull_off_force']:.4f} | {d['pull_off_force'] / mesh['pull_off_force']:.3f} | "
                     f"{_fmt_counts(d['compressed'])} | {_fmt_counts(d['peak'])} | {d['reason']} |")
    lines += ["", "Per pillar of the sector (distance from the apex in mm; copies in the whole probe): "
              "bonded fraction of the top at the preload -> at the peak, mean damage of the bonded top at the peak."]
    for d in directs:
        parts = [f"{s['distance']:.3f} (x{s['copies']:g}): {c['bonded']:.2f} -> {s['bonded']:.2f}, "
                 f"{s['damage']:.2f}" for c, s in zip(d["compressed"], d["peak"]) if c["bonded"] > 0]
        lines.append(f"- {d['label']}: " + "; ".join(parts))
    return lines


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="cell at 10 el/r, one probe (7 pillars), 3 el in l, "
                        "one direct probe on a single pillar")
    parser.add_argument("--pillars", default="", help="comma-separated pillars in contact (default 7,19,37,126)")
    parser.add_argument("--elements", type=float, default=0.0,
                        help="elements in the law's cohesive-zone length (default 5, --fast 3)")
    parser.add_argument("--direct", default="4:pillar,4:centroid,7:pillar",
                        help="direct probes, pillars:placement, comma-separated ('' for none)")
    parser.add_argument("--meshed", default="19,37", help="pillars of the direct meshes built, not run")
    args = parser.parse_args(argv)
    t0 = time.perf_counter()
    cell = cell_run(args.fast)
    law = law_of_run(cell)
    pillars = [float(p) for p in args.pillars.split(",") if p] or ([7.0] if args.fast else [7.0, 19.0, 37.0, 126.0])
    n_l = args.elements or (3.0 if args.fast else 5.0)
    rows = [run_probe(law, p, n_l) for p in pillars]
    single, directs, meshed = None, [], []
    if args.fast:
        single = single_pillar(law)
    else:
        specs = [(float(p), pl) for p, pl in (item.split(":") for item in args.direct.split(",") if item)]
        if specs:
            law_mesh = law_of_run(mesh_cell_run())
            directs = direct_rows(specs, law, law_mesh, n_l)
        base = load_config(None, [])
        for p in (float(q) for q in args.meshed.split(",") if q):
            a, R, preload = probe_size(p, law.cell_area, base.E_star)
            meshed.append((p, R, *mesh_dofs(direct_overrides(R, DIRECT_HEIGHT, preload, "pillar",
                                                            DIRECT_ELEMENTS))))
    wall = time.perf_counter() - t0
    T_peak = max(law.tractions)
    l_h = load_config(None, []).E_star * law.work / T_peak**2
    lines = [f"Cell: {cell.name} (pull-off {1e3 * law.pull_off_force:.5f} mN per pillar, cell area "
             f"{law.cell_area:.5f} mm^2). Its homogenised law: strength {1e3 * T_peak:.4f} kPa at "
             f"{1e3 * law.openings[-2]:.2f} um, "
             f"work {law.work:.4g} N/mm (the law's {law.law_work:.4g}), cohesive-zone length E* W / T^2 = "
             f"{l_h:.3f} mm; {len(law.openings)} tension and {len(law.pressures)} compression knots.",
             f"Probes: {n_l:g} elements in that length, one thread; {len(rows)} runs, {wall:.0f} s in all"
             f"{' (fast mode)' if args.fast else ''}.", "",
             "| pillars (Hertz) | R (mm) | preload (N) | DOFs | bonded pillars | perimeter pillars | "
             "pull-off (N) | M = F / F_cell | JKR | Maugis-Dugdale (lambda) | steps | wall s | end |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['pillars']:g} | {r['R']:.3f} | {r['preload']:.3e} | {r['dofs']} | "
                     f"{r['bonded_pillars']:.1f} | {r['perimeter']:.1f} | {r['pull_off_force']:.4e} | "
                     f"{r['M']:.2f} | {r['jkr']:.2f} | {r['md']:.2f} ({r['lambda']:.2f}) | {r['steps']} | "
                     f"{r['wall']:.0f} | {r['reason']} |")
    lines += ["", "The paper's multipliers, per pillar: " + ", ".join(f"{k}: {v}" for k, v in PAPER.items()) + "."]
    OUT.mkdir(exist_ok=True)
    pictures = ["![force curves](probe_on_pillars_fig.png)"]
    if single is not None:
        c = pillar_counts(single["compressed"])
        lines += ["", f"Direct probe on one pillar (R = {single['R']:g} mm, {single['preload']:.1e} N, "
                  f"{DIRECT_ELEMENTS:g} el/r, {single['dofs']} DOFs, {single['wall']:.0f} s): pull-off "
                  f"{1e3 * single['pull_off_force']:.4f} mN, the isolated pillar's wedge cell (s = "
                  f"{ISOLATED_SPACING} mm, the same preload and mesh) {1e3 * single['cell_pull_off']:.4f} mN, "
                  f"ratio {single['ratio']:.4f}; tops bonded at the preload {c['bonded']:.2f}; {single['reason']}."]
    if directs:
        directs_figs = OUT / "probe_on_pillars_direct.png"
        curves_figure(directs, directs_figs)
        map_figure(directs, OUT / "probe_on_pillars_map.png")
        lines += ["", f"Direct probes ({DIRECT_ELEMENTS:g} el/r at the rims, cap height {DIRECT_HEIGHT:g} mm, "
                  "2 threads; their upscaled twins have the same R, preload and cap height):", ""]
        lines += direct_lines(directs, law.pull_off_force)
        pictures += ["![direct and upscaled](probe_on_pillars_direct.png)",
                     "![pillars at the peak](probe_on_pillars_map.png)",
                     scene(directs[0], OUT / "probe_on_pillars_scene.html")]
    if meshed:
        lines += ["", "Direct meshes of larger probes (pillar placement, built, not run): "
                  + "; ".join(f"{p:g} pillars (R = {R:.2f} mm): {n} DOFs, meshed in {t:.0f} s"
                              for p, R, n, t in meshed) + "."]
    print("\n".join(lines))
    fig = OUT / "probe_on_pillars_fig.png"
    figure(law, rows, fig)
    (OUT / "probe_on_pillars.md").write_text("# The probe on the pillared surface, direct and upscaled\n\n"
                                             + "\n".join(lines) + "\n\n" + "\n\n".join(pictures) + "\n")
    return {"law": law, "rows": rows, "wall": wall, "cell": str(cell), "single": single,
            "directs": directs, "meshed": meshed}


if __name__ == "__main__":
    main()
