"""The analytic anchors of SPEC at mesh families that can be extrapolated, each with its mesh error.

    python studies/verification/anchors.py [--fast] [--levels 0,1,2] [--ratios 0.25,...,64]

1. **Flat punch with the bilinear law, at small strain**: an isolated sharp-rimmed rigid pillar
   (a = 0.07 mm) on an axisymmetric substrate of radius 20 a and thickness 20 a, mu = 0.005 MPa
   (E* = 0.02 MPa), w = 3e-8 N/mm (pull-off displacement about 0.01 a), sigma from a / l with
   l = E* w / sigma^2, K = 100 sigma^2 / (2 w) (delta0 = deltaf / 100: at a / l = 0.25 the rise
   matters, 1/5, 1/20 and 1/100 gave 0.2940, 0.2998 and 0.3013 against 0.301; at a / l = 4, 1/20
   and 1/100 gave 0.7934 alike). F / F_Kendall,
   F_Kendall = sqrt(8 pi E* w a^3), against SPEC's boundary-element curve
   (:data:`ngrve.reference.BILINEAR_FLAT_PUNCH`, a / l = 0.25..16) and, beyond it (a / l = 32,
   64), against Kendall's limit, approached from below. The strain is what separates the
   finite-strain model from those linear limits: at a / l = 8 (level 1) w = 3e-6 / 3e-7 / 3e-8
   N/mm gave F / F_Kendall = 0.8850 / 0.8814 / 0.8800 against 0.880, a finite-strain excess
   that falls about like sqrt(w), i.e. like the pull-off displacement over a; the study prints
   this series (``strain`` rows).
2. **Strength limit**: the same punch with sigma = 0.001 MPa (l = 6 mm = 86 a, w = 3e-4 N/mm,
   mu = 0.005): F / (sigma pi a^2) -> 1.
3. **Hertz**: a frictionless rigid flat under a sphere R = 20 mm, no adhesion, indentation
   0.02 mm (a = 0.63 mm = 0.032 R): F / ((4/3) E* R^(1/2) d^(3/2)) at d = 0.02 mm.

Mesh levels k = 0, 1, 2 with a constant ratio 2 in the element size at the rim (the probe's:
in its contact zone). Punch: where l / 2 is finer than r / 10, the rim band of ``n`` = 2 2^k
elements in l (``mesh.rim_band_elements``, from 3 l inside the rim to 6 l outside, graded to
r / 10); otherwise 10 2^k elements along the radius. Hertz: 3 2^k elements along the Hertz
radius. Each family gives an observed order p and, where monotone with p >= 1, a
Richardson estimate (:func:`ngrve.estimate.richardson`) whose error bar is the last difference
(else the finest level with that bar).
The error printed against the anchor is that of the finest level; the anchor's own accuracy
(0.02% for the boundary elements, the half-space against a 20 a layer: about +0.2% by Shull's
fit at a / h = 0.05) is the floor.

``--fast`` (CI): a / l = 1 and 8 and the strength limit at levels 0 and 1 (about 20 s).
Writes studies/out/anchors.md and anchors.json.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import time

from ngrve import reference
from ngrve.config import load_config
from ngrve.estimate import richardson
from ngrve.simulate import simulate

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"

A = 0.07          # mm, pillar radius
MU = 0.005        # MPa
E_STAR = 4 * MU   # MPa
W_SMALL = 3e-8    # N/mm: small strain (pull-off displacement about 0.01 a)
WORKS = (3e-6, 3e-7, 3e-8)  # N/mm: the strain series at a / l = 8
RATIOS = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0)


def punch_mesh(length: float, level: int) -> tuple[list[str], float, str]:
    """Mesh keys, rim element size (mm) and label of level k for a cohesive zone of ``length``."""
    h0 = A / 10
    n = 2 * 2**level
    if length / 2 < h0:
        return [f"mesh.rim_band_elements={n}"], length / n, f"band l/{n}"
    el = 10 * 2**level
    return [f"mesh.elements_per_radius={el}"], A / el, f"{el} el/r"


def punch_config(sigma: float, work: float, level: int, output: str = ""):
    length = E_STAR * work / sigma**2
    keys, size, label = punch_mesh(length, level)
    overrides = ["geometry.cell=axisym", "geometry.spacing_is=pitch", "geometry.spacing=2.67",
                 "geometry.rim_fillet=0", f"geometry.substrate_thickness={20 * A:g}",
                 f"material.shear_modulus={MU}", "cohesive.preset=none", f"cohesive.work={work}",
                 f"cohesive.strength={sigma:.8g}", f"cohesive.stiffness={100 * sigma**2 / (2 * work):.8g}",
                 f"loading.preload={1e-4 * sigma * math.pi * A**2:.6g}", "solver.threads=1",
                 "output.snapshot_every=0", f"output.file={output}", *keys]
    return load_config(None, overrides), size, label


def _run(config) -> dict:
    t0 = time.perf_counter()
    sim = simulate(config, config.output.file)
    r = sim.result
    return {"pull_off_force": r.pull_off_force, "finished": r.completed, "end": r.reason,
            "dofs": sim.dofs, "wall": time.perf_counter() - t0}


def flat_punch(a_over_l: float, level: int, folder: pathlib.Path, work: float = W_SMALL) -> dict:
    length = A / a_over_l
    sigma = math.sqrt(E_STAR * work / length)
    config, size, label = punch_config(sigma, work, level, str(folder / f"punch-{a_over_l:g}-{level}-{work:g}.h5"))
    row = _run(config)
    kendall = reference.kendall_pull_off(E_STAR, work, A)
    case = "bilinear punch" if work == W_SMALL else f"strain, w = {work:g} N/mm"
    tabulated = a_over_l in reference.BILINEAR_FLAT_PUNCH
    row.update(case=case, a_over_l=a_over_l, level=level, mesh=label, size=size, work=work,
               ratio=row["pull_off_force"] / kendall, anchor=reference.BILINEAR_FLAT_PUNCH.get(a_over_l, 1.0),
               anchor_name="boundary elements" if tabulated else "Kendall")
    return row


def strength(level: int, folder: pathlib.Path) -> dict:
    sigma, work = 0.001, 3e-4
    config, size, label = punch_config(sigma, work, level, str(folder / f"strength-{level}.h5"))
    row = _run(config)
    row.update(case="strength limit", a_over_l=A / (E_STAR * work / sigma**2), level=level, mesh=label,
               size=size, ratio=row["pull_off_force"] / reference.strength_limit(sigma, A), anchor=1.0,
               anchor_name="sigma pi a^2")
    return row


def hertz(level: int, folder: pathlib.Path) -> dict:
    R, d = 20.0, 0.02
    n = 3 * 2**level
    config = load_config(None, ["geometry.model=probe", f"geometry.probe_radius={R:g}",
                                f"geometry.probe_height={R:g}", "cohesive.activation=none",
                                f"loading.indentation={d}", "loading.preload=0", f"mesh.elements_per_radius={n}",
                                "loading.max_step=0.004", "solver.threads=1", "output.snapshot_every=0",
                                f"output.file={folder / f'hertz-{level}.h5'}"])
    t0 = time.perf_counter()
    sim = simulate(config, config.output.file)
    F = -min(r.force for r in sim.result.history)   # compressive force at the full indentation
    compress = [r for r in sim.result.history if r.phase == "compress" and r.displacement < 0]
    ratios = {f"{-r.displacement:.3g}": -r.force / reference.hertz_force(E_STAR, R, -r.displacement)
              for r in compress}
    return {"case": "Hertz", "a_over_l": None, "ratio_at_depth": ratios, "level": level, "mesh": f"{n} el/a_Hertz",
            "size": reference.hertz_radius(R, d) / n, "pull_off_force": F, "finished": sim.result.completed,
            "end": sim.result.reason, "dofs": sim.dofs, "wall": time.perf_counter() - t0,
            "ratio": F / reference.hertz_force(E_STAR, R, d), "anchor": 1.0, "anchor_name": "Hertz"}


def families(rows: list[dict]) -> list[dict]:
    """Per case: the levels' ratios, observed order, Richardson estimate and error bar, and the
    errors of the finest level and of the estimate against the anchor."""
    out = []
    keys = sorted({(r["case"], r["a_over_l"]) for r in rows}, key=lambda k: (k[0], k[1] or 0.0))
    for case, x in keys:
        fam = sorted((r for r in rows if (r["case"], r["a_over_l"]) == (case, x) and r["finished"]),
                     key=lambda r: r["level"])
        if not fam:
            continue
        levels = [(2.0**r["level"], r["ratio"]) for r in fam]
        e = richardson(levels, min_order=1.0)
        extrapolated = math.isfinite(e.estimate)
        estimate = e.reference  # the finest level where the family does not extrapolate
        order = e.order if extrapolated else None
        how = f"Richardson, p = {e.order:.2f}" if extrapolated else "finest"
        diffs = [b["ratio"] - a["ratio"] for a, b in zip(fam, fam[1:])]
        anchor = fam[-1]["anchor"]
        out.append({"case": case, "a_over_l": x, "meshes": [r["mesh"] for r in fam],
                    "ratios": [r["ratio"] for r in fam], "differences": diffs, "order": order,
                    "estimate": estimate, "error_bar": abs(diffs[-1]) if diffs else float("nan"),
                    "anchor": anchor, "anchor_name": fam[-1]["anchor_name"],
                    "finest_error": fam[-1]["ratio"] / anchor - 1, "estimate_error": estimate / anchor - 1,
                    "monotone": all(d * diffs[0] > 0 for d in diffs) if diffs else False,
                    "how": how, "levels_run": len([r for r in rows if (r["case"], r["a_over_l"]) == (case, x)])})
    return out


def _lines(rows: list[dict], fams: list[dict]) -> list[str]:
    lines = ["| anchor | a / l | level | mesh | rim element (um) | DOFs | F / anchor scale | anchor | error | ended | wall s |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        x = "" if r["a_over_l"] is None else f"{r['a_over_l']:.3g}"
        lines.append(f"| {r['case']} | {x} | {r['level']} | {r['mesh']} | {1e3 * r['size']:.3f} | {r['dofs']} | "
                     f"{r['ratio']:.4f} | {r['anchor']:.3f} ({r['anchor_name']}) | "
                     f"{100 * (r['ratio'] / r['anchor'] - 1):+.2f}% | {r['end']} | {r['wall']:.1f} |")
    lines += ["", "| anchor | a / l | levels | differences | observed order | Richardson estimate ± bar | "
              "anchor | finest level against it | estimate against it |", "|---|---|---|---|---|---|---|---|---|"]
    for f in fams:
        x = "" if f["a_over_l"] is None else f"{f['a_over_l']:.3g}"
        diffs = ", ".join(f"{d:+.4f}" for d in f["differences"])
        order = f"{f['order']:.2f}" if f["order"] is not None else "-"
        lines.append(f"| {f['case']} | {x} | {', '.join(f['meshes'])} | {diffs} | {order} | "
                     f"{f['estimate']:.4f} ± {f['error_bar']:.4f} | {f['anchor']:.3f} ({f['anchor_name']}) | "
                     f"{100 * f['finest_error']:+.2f}% | {100 * f['estimate_error']:+.2f}% |")
    hertz = [r for r in rows if r["case"] == "Hertz" and r["finished"]]
    if hertz:
        finest = max(hertz, key=lambda r: r["level"])
        depths = ", ".join(f"{d} mm: {v:.4f}" for d, v in finest["ratio_at_depth"].items())
        lines += ["", f"Hertz, F / F_Hertz against the indentation at {finest['mesh']} (a / R = sqrt(d / R)): {depths}"]
    return lines


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="a / l = 1, 8 and the strength limit, levels 0, 1 (CI)")
    parser.add_argument("--levels", default="0,1,2", help="mesh levels k (element size halves per level)")
    parser.add_argument("--ratios", default=",".join(f"{x:g}" for x in RATIOS), help="a / l of the bilinear punch")
    parser.add_argument("--no-hertz", action="store_true", help="skip the Hertz family")
    args = parser.parse_args(argv)
    levels = [0, 1] if args.fast else [int(k) for k in args.levels.split(",")]
    ratios = (1.0, 8.0) if args.fast else tuple(float(x) for x in args.ratios.split(","))
    folder = OUT / "anchors"
    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows = [flat_punch(x, k, folder) for x in ratios for k in levels]
    rows += [strength(k, folder) for k in levels]
    if not args.fast:
        rows += [flat_punch(8.0, 1, folder, work) for work in WORKS if work != W_SMALL]
    if not (args.fast or args.no_hertz):
        rows += [hertz(k, folder) for k in levels]
    fams = families(rows)
    wall = time.perf_counter() - t0
    lines = _lines(rows, fams)
    text = "\n".join(lines)
    print(text)
    mode = "fast mode (CI)" if args.fast else "full"
    (OUT / "anchors.md").write_text(
        "# Analytic anchors\n\n"
        f"Analytic anchors at mesh families of ratio 2 ({mode}); {len(rows)} runs in {wall:.0f} s, one thread. "
        "Punch: isolated sharp-rimmed rigid pillar, a = 0.07 mm, axisymmetric substrate 20 a wide and thick, "
        "mu = 0.005 MPa; bilinear law at w = 3e-8 N/mm (small strain; 'strain' rows: larger w), sigma from a / l; strength limit at "
        "sigma = 0.001 MPa, w = 3e-4 N/mm. Hertz: R = 20 mm, frictionless, d = 0.02 mm. 'F / anchor scale' is "
        "F / F_Kendall (punch), F / (sigma pi a^2) (strength) or F / F_Hertz.\n\n" + text + "\n")
    (OUT / "anchors.json").write_text(json.dumps({"rows": rows, "families": fams}, indent=1, default=str))
    return {"rows": rows, "families": fams, "wall": wall}


if __name__ == "__main__":
    main()
