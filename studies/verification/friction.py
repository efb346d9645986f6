"""Friction and the shear phase against exact solutions: the sliding block, and the smooth sphere
against the partial slip of Cattaneo and Mindlin.

    python studies/verification/friction.py [--fast] [--history FILE.h5] [--mesh N]

The sliding block (both modes): the periodic one-pillar cell with pillar_height = 0 (the rigid
flat), no adhesion, friction mu = 0.5, pressed by the nominal preload and moved 0.07 mm sideways.
The incompressible layer, periodic at its sides, cannot thin: the contact pressure is uniform,
and the block sticks with F_t = A t / (H / mu_s + 1 / eps_t) (the layer's simple shear, exact for
neo-Hookean, in series with the stick spring) until F_t = mu F_n, then slides there. Reported:
the stick slope against that, F_t / F_n while sliding, the onset against t* = mu F_n / k, and the
energy balance (work of the grip against stored energy + frictional dissipation).

Cattaneo-Mindlin (not with --fast; about an hour on this machine): the compliant sphere (R = 5 mm, mu_s = 0.005 MPa, incompressible) on the rigid flat, no
adhesion, friction mu = 0.5: pressed by P (1e-3 N; --fast 3e-4 N), then moved sideways along x
with the normal grip held (the half probe, ``geometry.probe_symmetry = "half"``). For nu = 1/2
the normal and tangential problems uncouple, and the contact of radius a (measured at the
preload) sticks inside c = a (1 - Q / (mu P))^(1/3) (:func:`ngrve.reference.mindlin_stick_radius`)
while its tangential displacement grows as :func:`ngrve.reference.mindlin_displacement`.

Compared, at Q / (mu P) = 0.25, 0.5, 0.75, 0.9 (interpolated between steps):

- the stick share of the contact area, (c / a)^2, measured as stick_area / (stick + slip area)
  over the interface quadrature points;
- the travel: the grip moves by the contact's displacement plus the body's own compliance C_b Q
  (the cap between the contact and the grip, and the stick spring), which the half-space
  solution does not hold. C_b is taken from the first shear step (where Q / (mu P) < 0.1 the
  contact sticks throughout: t = (C_b + (2 - nu) / (8 G a)) Q), so the comparison is of the
  partial-slip part, t - C_b Q, against delta(Q).

The stick radius c / a = sqrt(stick share) is compared with (1 - Q / (mu P))^(1/3) too, and
with Coulomb's exact partial slip for nu = 1/2 (:data:`ngrve.reference.COULOMB_STICK_RADIUS`,
the half-space solution without Mindlin's tractions parallel to Q), which it should meet.

``--mesh-series 0.7071,1,1.414``: the same case at each mesh (elements per 0.07 mm in the
contact zone, a / 5.7, a / 8, a / 11.3; 15.8k, 24.8k, 37.2k DOFs; histories
studies/out/cattaneo_mindlin-N.h5 with a snapshot per step, about 1 GB at 1.414; a finished one
is read, not run again): each figure's error against Cattaneo-Mindlin (and the stick radius's
against Coulomb) at each Q level and mesh, its observed order and, where
the three finest levels are monotone at one ratio, the Richardson estimate of the error
(:func:`ngrve.estimate.richardson`, error bar the last difference).

Writes studies/out/friction.md. The target of issue 30 is 3% at a converged mesh.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import time

import numpy as np

from ngrve import reference
from ngrve.config import load_config
from ngrve.estimate import error_series, error_series_lines
from ngrve.io.results import open_history
from ngrve.simulate import simulate

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"
MU = 0.5
LEVELS = (0.25, 0.5, 0.75, 0.9)


BLOCK = ["geometry.cell=periodic", "geometry.pillar_height=0", "cohesive.activation=none",
         f"cohesive.friction={MU}", "loading.shear_travel=0.07", "mesh.fidelity=custom",
         "mesh.elements_per_radius=2", "solver.method=displacement", "output.snapshot_every=0"]


def sliding_block() -> dict:
    """The sliding block's figures (module docstring)."""
    t0 = time.perf_counter()
    sim = simulate(load_config(None, BLOCK), str(OUT / "friction_block.h5"))
    wall = time.perf_counter() - t0
    c = sim.config
    k = reference.sliding_block_stiffness(c.geometry.cell_area, c.geometry.substrate_thickness,
                                          c.material.shear_modulus, sim.problem.friction.stiffness)
    shear = [r for r in sim.result.history if r.phase == "shear"]
    stick = [r for r in shear if r.slip_area == 0]
    slide = [r for r in shear if r.stick_area == 0 and r.slip_area > 0]
    f_n = -shear[0].force
    slope = np.polyfit([r.travel for r in stick], [r.tangential_force for r in stick], 1)[0]
    balance = max(abs((b.elastic_energy + b.interface_energy + b.friction_dissipation)
                      - (a.elastic_energy + a.interface_energy + a.friction_dissipation)
                      - (b.external_work - a.external_work)) / abs(b.external_work - a.external_work)
                  for a, b in zip(shear, shear[1:]) if (a.slip_area == 0) == (b.slip_area == 0))
    return {"dofs": sim.dofs, "wall": wall, "slope": slope, "expected_slope": k,
            "sliding_ratio": float(np.mean([r.tangential_force / -r.force for r in slide])),
            "onset": (stick[-1].travel, slide[0].travel), "expected_onset": MU * f_n / k,
            "balance": balance, "steps": len(sim.result.history),
            "newton": sim.result.newton_iterations}


def block_report(b: dict) -> str:
    return "\n".join([
        f"Sliding block: {b['dofs']} DOFs, {b['steps']} steps, {b['newton']} Newton iterations, "
        f"{b['wall']:.1f} s", "",
        "| figure | measured | exact | error |", "|---|---|---|---|",
        f"| stick slope F_t / t (N/mm) | {b['slope']:.6g} | {b['expected_slope']:.6g} | "
        f"{100 * (b['slope'] / b['expected_slope'] - 1):+.3f}% |",
        f"| sliding F_t / F_n | {b['sliding_ratio']:.10f} | {MU} | "
        f"{b['sliding_ratio'] / MU - 1:+.1e} |",
        f"| onset of sliding (mm) | between {b['onset'][0]:.5f} and {b['onset'][1]:.5f} | "
        f"{b['expected_onset']:.5f} | within the step |",
        f"| energy balance per step (worst) | {b['balance']:.1e} of the step's work | 0 | |"])


def config_keys(preload: float, mesh: float, travel: float) -> list[str]:
    """The half probe with friction, sheared along x (``mesh``: elements per pillar radius
    0.07 mm in the contact zone, 1.3 Hertz radii wide)."""
    a = reference.hertz_radius(5.0, reference.hertz_indentation(0.02, 5.0, preload))
    return ["geometry.model=probe", "geometry.probe_symmetry=half", "cohesive.activation=none",
            f"cohesive.friction={MU}", f"loading.preload={preload}",
            f"loading.shear_travel={travel}", "mesh.fidelity=custom",
            f"mesh.elements_per_radius={mesh}", f"mesh.contact_radius={1.3 * a:.4g}",
            "loading.max_step=0.004", "solver.linear=direct", "output.snapshot_every=1"]


def compare(h) -> dict:
    """The partial-slip comparison of a history (module docstring)."""
    H = h.history
    phase = H["phase"]
    shear = np.flatnonzero(phase == "shear")
    if len(shear) < 3:
        raise ValueError(f"{h.path}: fewer than 3 shear steps")
    before = shear[0] - 1
    P = -H["force"][before]
    contact = H["stick_area"][before] + H["slip_area"][before]
    a = math.sqrt(contact / math.pi)
    G = h.config.material.shear_modulus
    nu = 0.5
    Q, t = H["tangential_force"][shear], H["travel"][shear]
    stick = H["stick_area"][shear] / (H["stick_area"][shear] + H["slip_area"][shear])
    compliance = t[0] / Q[0] - (2 - nu) / (8 * G * a)
    rows = []
    for x in LEVELS:
        if x * MU * P > Q.max():
            continue
        k = int(np.searchsorted(Q, x * MU * P))
        w = (x * MU * P - Q[k - 1]) / (Q[k] - Q[k - 1])
        travel = t[k - 1] + w * (t[k] - t[k - 1])
        share = stick[k - 1] + w * (stick[k] - stick[k - 1])
        expected_share = (reference.mindlin_stick_radius(a, x * MU * P, MU, P) / a) ** 2
        slip_part = travel - compliance * x * MU * P
        expected_slip = reference.mindlin_displacement(G, nu, a, x * MU * P, MU, P)
        coulomb = reference.COULOMB_STICK_RADIUS[x][0]
        rows.append({"x": x, "stick_share": share, "expected_share": expected_share,
                     "share_error": share / expected_share - 1,
                     "stick_radius": math.sqrt(share), "expected_radius": math.sqrt(expected_share),
                     "radius_error": math.sqrt(share / expected_share) - 1,
                     "coulomb_radius": coulomb, "coulomb_error": math.sqrt(share) / coulomb - 1,
                     "slip_part": slip_part,
                     "expected_slip": expected_slip, "slip_error": slip_part / expected_slip - 1})
    hertz_a = reference.hertz_radius(5.0, reference.hertz_indentation(h.config.E_star, 5.0, P))
    return {"P": P, "a": a, "hertz_a": hertz_a, "compliance": compliance, "rows": rows,
            "dofs": int(h.summary.get("dofs", h.attrs.get("dofs", 0)) or 0),
            "wall": float(h.summary.get("wall_time_total", float("nan")))}


def report(result: dict, keys: list[str]) -> str:
    lines = [f"Cattaneo-Mindlin, `{' '.join(keys)}`", "",
             f"P = {result['P']:.5g} N, contact radius a = {result['a']:.4g} mm (Hertz "
             f"{result['hertz_a']:.4g}), body compliance C_b = {result['compliance']:.4g} mm/N, "
             f"{result['dofs']} DOFs, {result['wall']:.0f} s", "",
             "| Q / (mu P) | stick share | Cattaneo-Mindlin | error | stick radius c / a | "
             "Cattaneo-Mindlin | error | Coulomb, nu = 1/2 | error | slip part of travel mm | "
             "Cattaneo-Mindlin | error |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        lines.append(f"| {r['x']:.2f} | {r['stick_share']:.4f} | {r['expected_share']:.4f} | "
                     f"{100 * r['share_error']:+.1f}% | {r['stick_radius']:.4f} | "
                     f"{r['expected_radius']:.4f} | {100 * r['radius_error']:+.1f}% | "
                     f"{r['coulomb_radius']:.4f} | {100 * r['coulomb_error']:+.1f}% | "
                     f"{r['slip_part']:.5f} | {r['expected_slip']:.5f} | {100 * r['slip_error']:+.1f}% |")
    return "\n".join(lines)


SERIES_FIGURES = (("stick_radius", "expected_radius", "stick radius c / a"),
                  ("stick_radius", "coulomb_radius", "stick radius against Coulomb, nu = 1/2"),
                  ("slip_part", "expected_slip", "slip part of travel (mm)"))


def series(results: dict[float, dict]) -> dict:
    """Per Q level and figure: its relative error against Cattaneo-Mindlin at each mesh (the
    reference takes each mesh's own measured contact radius a), the observed order, and the
    Richardson estimate of that error with its bar (``results``: :func:`compare` by mesh;
    :func:`ngrve.estimate.error_series`)."""
    table = []
    for row in error_series(results, LEVELS, SERIES_FIGURES):
        ex = row["extrapolation"]
        table.append(row | {"order": ex.order, "estimate": ex.estimate, "bar": ex.error,
                            "extrapolated": math.isfinite(ex.estimate), "monotone": ex.monotone})
    return {"rows": table}


def series_report(result: dict, runs: dict[float, dict]) -> str:
    meshes = sorted(runs)
    head = " | ".join(f"{m:g} el / 0.07 mm" for m in meshes)
    lines = ["Cattaneo-Mindlin mesh series (the half probe above at each mesh; error against "
             "Cattaneo-Mindlin with each mesh's own contact radius):", "",
             " | ".join(f"{m:g}: {runs[m]['dofs']} DOFs, a = {runs[m]['a']:.4g} mm, {runs[m]['wall']:.0f} s"
                        for m in meshes), "",
             f"| Q / (mu P) | figure | {head} | order | Richardson error |",
             "|---|---|" + "---|" * len(meshes) + "---|---|"]
    return "\n".join(lines + error_series_lines(result["rows"]))


def mindlin(mesh: float, path, run: bool, parts: list[str]) -> dict:
    """The Cattaneo-Mindlin case at ``mesh`` (run into ``path`` if ``run``, else read from it)
    compared (:func:`compare`), its report appended to ``parts``."""
    keys = config_keys(1e-3, mesh, 0.07)
    if run:
        simulate(load_config(None, keys + [f"output.file={path}"]))
    result = compare(open_history(path))
    parts.append(report(result, keys))
    return result


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fast", action="store_true")
    ap.add_argument("--history", help="compare an existing run instead of running one")
    ap.add_argument("--mesh", type=float, default=1.0, help="elements per 0.07 mm in the contact zone")
    ap.add_argument("--mesh-series", default="",
                    help="comma-separated meshes (elements per 0.07 mm), e.g. 0.5,0.707,1")
    args = ap.parse_args(argv)
    meshes = [float(m) for m in args.mesh_series.split(",") if m.strip()]
    if meshes and (len(meshes) < 2 or min(meshes) <= 0):
        raise SystemExit(f"--mesh-series: at least two meshes > 0 (got {args.mesh_series!r})")
    OUT.mkdir(exist_ok=True)
    block = sliding_block()
    parts = [block_report(block)]
    result = {"block": block}
    if meshes:
        runs = {}
        for m in meshes:
            path = OUT / f"cattaneo_mindlin-{m:g}.h5"
            runs[m] = mindlin(m, path, run=not path.exists(), parts=parts)
        result["series"] = series(runs)
        parts.append(series_report(result["series"], runs))
        path = OUT / f"cattaneo_mindlin-{max(meshes):g}.h5"  # the finest, drawn below
        result["mindlin"] = runs[max(meshes)]
    elif not args.fast or args.history:
        path = args.history or OUT / "cattaneo_mindlin.h5"
        result["mindlin"] = mindlin(args.mesh, path, run=not args.history, parts=parts)
    from ngrve.viz import plot_traction

    histories = [open_history(OUT / "friction_block.h5")]
    if "mindlin" in result:
        histories.append(open_history(path))
    figure = "friction_fast.png" if args.fast else "friction.png"
    plot_traction(histories, OUT / figure)
    parts.append(f"![tangential force against travel]({figure})")
    text = "\n\n".join(parts)
    print(text)
    name = "friction_fast.md" if args.fast else "friction.md"
    (OUT / name).write_text(f"# Friction and the shear phase against exact solutions\n\n{text}\n")
    return result


if __name__ == "__main__":
    main()
