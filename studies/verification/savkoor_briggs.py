"""The adhesive sphere loaded sideways against Savkoor and Briggs: the bonded contact shrinks.

    python studies/verification/savkoor_briggs.py [--fast] [--mesh-series 1,1.41,2]

The case (issue 30, item 6): the compliant sphere (R = 5 mm, mu_s = 0.005 MPa, incompressible,
E* = 0.02 MPa) on the rigid flat, the half probe (``geometry.probe_symmetry = "half"``), the
bilinear law with w = 1e-5 N/mm, sigma = 1.5e-3 MPa, K = 5 N/mm^3 (l = E* w / sigma^2 =
0.089 mm; Maugis's lambda = 1.82; JKR's zero-load radius a0 = 0.561 mm = 6.3 l), the default
mixed mode (``cohesive.mixed_mode = "effective"``: one fracture energy w in opening and shear),
no friction. It is pressed to 4.712e-4 N (3 pi w R), which bonds a contact of radius 0.62 mm,
then unloaded to zero normal force (``loading.shear_unload = 1``): the bond's edge recedes to
the zero-load radius, on the branch where it is at the fracture criterion, as Savkoor and
Briggs assume. Then the grip travels 0.045 mm along x (just past the largest tangential
force, which comes at about 0.042 mm) with the normal force held at 0
(``loading.normal_control = "force"``).

Savkoor and Briggs (:func:`ngrve.reference.savkoor_briggs_radius`): with a toughness that does
not depend on the mode mix, (P1 - P)^2 = 6 pi w R P1 - 1.5 T^2 (nu = 1/2, P1 = K a^3 / R), so
at P = 0 the bonded radius falls from a0 to a0 / 2^(1/3) = 0.794 a0 at the critical
T_c = 3 pi w R / sqrt(1.5) = 3.85e-4 N, and past it, under the held travel, T falls along the
same relation (:func:`ngrve.reference.savkoor_briggs_shear`).

The model's bonded radius: a = sqrt(2 A / pi), A the half probe's intact bond (bonded interface
points whose effective separation has stayed below the law's peak opening: bonded_area -
damaged_area), the crack front of the cohesive zone; the contact radius (gap <= 0) is shown
beside it. Compared, at T / T_c = 0.25, 0.5, 0.75, 0.9 (interpolated between steps):

- the shrinkage a(T) / a(0) against Savkoor and Briggs's a(T) / a0 (a(0): the first shear
  step's, at T < 0.03 T_c);
- the radius a(T) itself against theirs (at lambda = 1.82 the cohesive zone is not small: the
  zero-load radius already differs from JKR's, and that offset is in this figure);
- the largest tangential force against T_c, and the radius there against a0 / 2^(1/3).

Where the cohesive model should differ: (1) lambda is finite, so the zone of softening
traction (about 0.3 l wide at the edge) is not a point, and the radius is defined only to its
width; the shrinkage ratio removes most of the normal problem's offset; (2) the mode mix: the
default law spends the same w in shear as in opening, as Savkoor and Briggs do, so it should
follow them; a law with a tougher mode II (``cohesive.mixed_mode = "bk"``, ``work_shear`` > w),
the mode-mixity-dependent toughness with which later treatments (Johnson, Proc. R. Soc. A 453,
1997, 163; Waters and Guduru, Proc. R. Soc. A 466, 2010, 1303) explain why measured contacts
shrink less than Savkoor and Briggs predict, would shrink less; (3) the grip is at H = 5 mm,
a finite body, not a half-space.

``--mesh-series``: elements per cohesive-zone length l in the contact zone (histories
studies/out/savkoor_briggs-N.h5; a finished one is read, not run again), each figure's error
at each mesh, its observed order and, where the three finest are monotone, the Richardson
estimate of the error (:func:`ngrve.estimate.richardson`).

``--bk-mesh N`` (default 1; 0: none): the same case with a mode-II fracture energy 3 w
(``cohesive.mixed_mode = "bk"``, ``work_shear = 3e-5``, ``bk_exponent = 2``) travelling 0.09 mm,
against the mode-dependent criterion G_I + G_II = w + (w_II - w) (G_II / G)^2
(:func:`ngrve.reference.savkoor_briggs_mixed_branch`).

``--stronger-mesh N`` (default 0: none): the case with the strength x sqrt(2) (l halves, a0 =
12.6 l, lambda = 2.58) at N elements per its own l: whether the model's departure from
Savkoor and Briggs shrinks as the cohesive zone does, as it should if that departure is the
zone's finite size.

``--fast`` (the test suite): one coarse mesh (0.6 el / l), pressed to an indentation of 0.038
mm (about the preload's force, in fewer steps) instead of the preload, the travel to 0.03 mm
(T to about 0.7 T_c, short of the peak), no other run.

Writes studies/out/savkoor_briggs.md (savkoor_briggs_fast.md) and its figure.
"""

from __future__ import annotations

import argparse
import math
import pathlib

import numpy as np

from ngrve import reference
from ngrve.config import load_config
from ngrve.estimate import error_series, error_series_lines, richardson
from ngrve.io.results import open_history
from ngrve.simulate import simulate

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"
LEVELS = (0.25, 0.5, 0.75, 0.9)
CASE = ["geometry.model=probe", "geometry.probe_symmetry=half", "cohesive.preset=none",
        "cohesive.work=1e-5", "cohesive.strength=1.5e-3", "cohesive.stiffness=5",
        "loading.preload=4.712e-4", "loading.shear_unload=1", "loading.normal_control=force",
        "mesh.fidelity=custom", "mesh.contact_radius=0.8", "output.snapshot_every=0"]
FAST_MESH, FAST_TRAVEL, TRAVEL = 0.6, 0.03, 0.045
# the same contact with a mode-II fracture energy 3 w (Benzeggagh-Kenane, eta = 2): its
# predicted T_c is 1.84 x the plain one, reached at about twice the travel
BK = ["cohesive.mixed_mode=bk", "cohesive.work_shear=3e-5", "cohesive.bk_exponent=2"]
BK_TRAVEL = 0.09
# the same contact with the strength x sqrt(2): l halves (a0 = 12.6 l, Maugis's lambda 2.58),
# towards the small cohesive zone that Savkoor and Briggs's fracture mechanics assumes
STRONGER = ["cohesive.strength=2.1213e-3"]


# --fast presses to an indentation instead (about the preload's force): its compression steps
# grow (ngrve.solve.protocol's growth rule for an indentation), those to a preload do not
FAST_PRESS = ["loading.preload=0", "loading.indentation=0.038"]


def config_keys(mesh: float, travel: float = TRAVEL) -> list[str]:
    """The case at ``mesh`` elements per cohesive-zone length in the contact zone."""
    return CASE + [f"mesh.elements_in_cohesive_zone={mesh:g}", f"loading.shear_travel={travel:g}"]


def radius(area):
    """Radius (mm) of the circle whose half has the area (mm^2) of the half probe."""
    return np.sqrt(2 * np.asarray(area) / math.pi)


def shear_work(config) -> float:
    """The law's mode-II fracture energy (N/mm): ``work_shear`` under the "bk" mixed mode where
    it is set, else the one fracture energy w."""
    c = config.cohesive
    return c.work_shear if c.mixed_mode == "bk" and c.work_shear > 0 else c.work


def branch(config, P: float):
    """The fracture-mechanics prediction for a run's law under the held load P: (a0, T_c, a_c,
    radius(T)) by :func:`ngrve.reference.savkoor_briggs_mixed_branch`, Savkoor and Briggs's
    own criterion where the law has one fracture energy (``mixed_mode = "effective"``, or "bk"
    with w_II = w), else its mode-dependent version with the law's w_II and eta."""
    c, g = config.cohesive, config.geometry
    t_c, a_c, radius = reference.savkoor_briggs_mixed_branch(
        P, c.work, shear_work(config), c.bk_exponent, g.probe_radius, config.E_star, config.material.shear_modulus)
    return radius(0.0), t_c, a_c, radius


def predicted_curve(config, P: float, a0: float) -> tuple[np.ndarray, np.ndarray]:
    """(a, T) along the prediction of :func:`branch`, both branches, a from 0.6 a0 to a0."""
    c, g = config.cohesive, config.geometry
    a = np.linspace(0.6, 1.0, 161) * a0
    T = [reference.savkoor_briggs_mixed_shear(x, P, c.work, shear_work(config), c.bk_exponent,
                                              g.probe_radius, config.E_star,
                                              config.material.shear_modulus) for x in a]
    return a, np.array(T)


def compare(h) -> dict:
    """The comparison of a history with the prediction for its law (module docstring)."""
    H, c = h.history, h.config
    shear = np.flatnonzero(H["phase"] == "shear")
    if len(shear) < 3:
        raise ValueError(f"{h.path}: fewer than 3 shear steps")
    P = float(np.mean(-H["force"][shear]))
    T = H["tangential_force"][shear]
    bond = radius(H["bonded_area"][shear] - H["damaged_area"][shear])
    contact = radius(H["contact_area"][shear])
    a0, t_c, a_c, exact_radius = branch(c, P)
    peak = int(np.argmax(T))
    rows = []
    for x in LEVELS:
        if x * t_c > T[peak]:
            continue
        k = int(np.searchsorted(T[:peak + 1], x * t_c))
        f = (x * t_c - T[k - 1]) / (T[k] - T[k - 1])
        a = bond[k - 1] + f * (bond[k] - bond[k - 1])
        exact = exact_radius(x * t_c)
        rows.append({"x": x, "radius": a, "expected_radius": exact,
                     "radius_error": a / exact - 1, "shrinkage": a / bond[0],
                     "expected_shrinkage": exact / a0,
                     "shrinkage_error": (a / bond[0]) / (exact / a0) - 1})
    return {"P": P, "a0": a0, "T_c": t_c, "a_c": a_c, "T0": float(T[0]), "bond0": float(bond[0]),
            "contact0": float(contact[0]), "peak": float(T[peak]),
            "peak_error": float(T[peak]) / t_c - 1, "peak_radius": float(bond[peak]),
            "peak_shrinkage": float(bond[peak] / bond[0]), "rows": rows,
            "law": (f"bk, w_II = {c.cohesive.work_shear:g} N/mm, eta = {c.cohesive.bk_exponent:g}"
                    if c.cohesive.mixed_mode == "bk" else "effective (one fracture energy)"),
            "curve": {"T": T, "bond": bond, "contact": contact, "travel": H["travel"][shear]},
            "prediction": predicted_curve(c, P, a0),
            "reason": str(h.summary.get("reason", "")),
            "dofs": int(h.summary.get("dofs", h.attrs.get("dofs", 0)) or 0),
            "wall": float(h.summary.get("wall_time_total", float("nan")))}


def report(r: dict, keys: list[str]) -> str:
    lines = [f"Savkoor and Briggs, `{' '.join(keys)}`", "",
             f"held normal force P = {r['P']:.3g} N; JKR zero-load radius a0 = {r['a0']:.4f} mm, "
             f"the model's bonded radius at the first shear step (T = {r['T0'] / r['T_c']:.3f} T_c) "
             f"{r['bond0']:.4f} mm ({100 * (r['bond0'] / r['a0'] - 1):+.2f}%), its contact radius "
             f"{r['contact0']:.4f} mm; {r['dofs']} DOFs, {r['wall']:.0f} s, ended: {r['reason']}", "",
             f"law: {r['law']}; largest tangential force {r['peak']:.4e} N against T_c = "
             f"{r['T_c']:.4e} N ({100 * r['peak_error']:+.2f}%); bonded radius there "
             f"{r['peak_shrinkage']:.4f} a(0) against a_c / a0 = {r['a_c'] / r['a0']:.4f}", "",
             "| T / T_c | a(T) / a(0) | prediction a / a0 | error | a(T) mm | prediction mm | "
             "error |", "|---|---|---|---|---|---|---|"]
    for row in r["rows"]:
        lines.append(f"| {row['x']:.2f} | {row['shrinkage']:.4f} | {row['expected_shrinkage']:.4f} | "
                     f"{100 * row['shrinkage_error']:+.2f}% | {row['radius']:.4f} | "
                     f"{row['expected_radius']:.4f} | {100 * row['radius_error']:+.2f}% |")
    return "\n".join(lines)


SERIES_FIGURES = (("shrinkage", "expected_shrinkage", "a(T) / a(0)"),
                  ("radius", "expected_radius", "a(T) (mm)"))


def series(results: dict[float, dict]) -> list[dict]:
    """Per T level and figure: its error at each mesh, the observed order and the Richardson
    estimate with its bar (:func:`ngrve.estimate.error_series`); and the same for the largest
    tangential force."""
    table = error_series(results, LEVELS, SERIES_FIGURES)
    errors = [(m, results[m]["peak_error"]) for m in sorted(results)]
    table.append({"x": "peak", "figure": "largest T against T_c", "errors": errors,
                  "extrapolation": richardson(errors)})
    return table


def series_report(table: list[dict], runs: dict[float, dict]) -> str:
    meshes = sorted(runs)
    head = " | ".join(f"{m:g} el / l" for m in meshes)
    lines = ["Savkoor and Briggs mesh series (elements per cohesive-zone length l in the contact "
             "zone):", "",
             ", ".join(f"{m:g}: {runs[m]['dofs']} DOFs, {runs[m]['wall']:.0f} s" for m in meshes),
             "", f"| T / T_c | figure | {head} | order | Richardson error |",
             "|---|---|" + "---|" * len(meshes) + "---|---|"]
    return "\n".join(lines + error_series_lines(table))


def plot(results: dict[str, dict], path: pathlib.Path) -> None:
    """a / a(0) against T / T_c of the plain criterion: each run (``results`` by label) and the
    prediction for its law (both branches), the contact radius of the first run dotted."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.2))
    first = next(iter(results.values()))
    t_ref = first["T_c"]  # the plain criterion's, at the held load
    drawn = set()
    for k, (label, r) in enumerate(results.items()):
        colour = f"C{k}"
        c = r["curve"]
        ax.plot(c["T"] / t_ref, c["bond"] / r["bond0"], ".-", ms=3, color=colour, label=label)
        if r["law"] not in drawn:
            a, T = r["prediction"]
            ax.plot(T / t_ref, a / r["a0"], "-", color="k" if not drawn else "grey", lw=1.2,
                    label=f"prediction, {r['law']}")
            drawn.add(r["law"])
    c = first["curve"]
    ax.plot(c["T"] / t_ref, c["contact"] / first["contact0"], ":", color="grey",
            label="contact (gap <= 0), " + next(iter(results)))
    ax.set_xlabel("T / T_c (Savkoor-Briggs)")
    ax.set_ylabel("bonded radius a / a(0)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run_or_read(keys: list[str], path: pathlib.Path, parts: list[str]) -> dict:
    if not path.exists():
        simulate(load_config(None, keys + [f"output.file={path}"]))
    result = compare(open_history(path))
    parts.append(report(result, keys))
    return result


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fast", action="store_true")
    ap.add_argument("--mesh-series", default="1,1.414,2",
                    help="comma-separated meshes (elements per cohesive-zone length)")
    ap.add_argument("--bk-mesh", type=float, default=1.0,
                    help="the mesh of the tougher-mode-II run (0: none)")
    ap.add_argument("--stronger-mesh", type=float, default=0.0,
                    help="the mesh (el / l) of the run with the strength x sqrt(2) (0: none)")
    args = ap.parse_args(argv)
    meshes = [FAST_MESH] if args.fast else [float(m) for m in args.mesh_series.split(",") if m.strip()]
    if not meshes or min(meshes) <= 0:
        raise SystemExit(f"--mesh-series: meshes > 0 (got {args.mesh_series!r})")
    OUT.mkdir(exist_ok=True)
    parts, runs = [], {}
    for m in meshes:
        path = OUT / ("savkoor_briggs_fast.h5" if args.fast else f"savkoor_briggs-{m:g}.h5")
        if args.fast and path.exists():
            path.unlink()
        keys = config_keys(m, FAST_TRAVEL) + FAST_PRESS if args.fast else config_keys(m)
        runs[m] = run_or_read(keys, path, parts)
    result = {"runs": runs}
    if len(runs) >= 2:
        result["series"] = series(runs)
        parts.append(series_report(result["series"], runs))
    drawn = {f"{m:g} el / l": runs[m] for m in sorted(runs, reverse=True)}
    if not args.fast and args.bk_mesh > 0:
        path = OUT / f"savkoor_briggs_bk-{args.bk_mesh:g}.h5"
        result["bk"] = run_or_read(config_keys(args.bk_mesh, BK_TRAVEL) + BK, path, parts)
        drawn[f"w_II = 3 w, {args.bk_mesh:g} el / l"] = result["bk"]
    if not args.fast and args.stronger_mesh > 0:
        path = OUT / f"savkoor_briggs_stronger-{args.stronger_mesh:g}.h5"
        result["stronger"] = run_or_read(config_keys(args.stronger_mesh) + STRONGER, path, parts)
        drawn[f"sigma x sqrt(2), {args.stronger_mesh:g} el / l"] = result["stronger"]
    figure = "savkoor_briggs_fast.png" if args.fast else "savkoor_briggs.png"
    plot(drawn, OUT / figure)
    parts.append(f"![bonded radius against the tangential load]({figure})")
    text = "\n\n".join(parts)
    print(text)
    name = "savkoor_briggs_fast.md" if args.fast else "savkoor_briggs.md"
    (OUT / name).write_text(f"# The adhesive sphere under a tangential load\n\n{text}\n")
    return result


if __name__ == "__main__":
    main()
