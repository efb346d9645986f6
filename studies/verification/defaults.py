"""Every model's default mesh against its converged answer (README "Default meshes").

    python studies/verification/defaults.py [--fast] [--rows axisym,wedge-3.5,...]

Runs each model a user reaches with one key (``geometry.cell``, ``geometry.model``,
``geometry.probe_symmetry``, ``geometry.surface``) and each rim fillet (7, 3.5, 2 um and sharp)
at its default mesh (``mesh.fidelity = "auto"``, :func:`ngrve.sizing.auto_mesh`), in a new
process each, with the default threads, and compares the pull-off with the converged reference
of its row. The rows' stored figures are :data:`ngrve.sizing.MEASURED` (what the run-time
warning reads, recorded in studies/data/references.json, ``default_meshes``); this script
measures them again: pull-off, error against the reference, DOFs, wall time, and whether the
run's figure agrees with the stored one.

``--fast`` (CI): the axisymmetric cell at the 7 and 3.5 um fillets (about 20 s). ``--rows``: the
rows by name (model, or model-fillet in um: ``axisym``, ``axisym-3.5``, ``wedge-2``,
``probe-axisym``, ...). The expensive rows (triangle, periodic, the 3D probes) are only run when
named. Writes studies/out/defaults.md and defaults.json.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import subprocess
import sys

from ngrve import sizing

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"
CHEAP = ("axisym", "axisym-3.5", "axisym-2", "axisym-0", "wedge", "wedge-3.5", "wedge-2", "wedge-0",
         "probe-axisym")
FAST = ("axisym", "axisym-3.5")


def row_name(row: sizing.MeasuredRow) -> str:
    """``model`` for the default 7 um rim (and the smooth probes), else ``model-fillet_um``."""
    if row.rim_fillet is None or abs(row.rim_fillet - 0.007) < 1e-12:
        return row.model
    return f"{row.model}-{1e3 * row.rim_fillet:g}"


def default_rows() -> dict[str, sizing.MeasuredRow]:
    """The measured rows that are their model's default mesh, by name."""
    from ngrve.config import load_config

    return {row_name(r): r for r in sizing.MEASURED
            if sizing.auto_mesh(load_config(None, sizing.row_settings(r)))[0] == r.mesh}


def run_row(row: sizing.MeasuredRow, folder: pathlib.Path) -> dict:
    """One default run of ``row`` in a new process (``ngrve run``), its figures from the history."""
    from ngrve.io.results import open_history

    path = folder / f"{row_name(row)}.h5"
    command = [sys.executable, "-m", "ngrve", "run", "-o", str(path), "--set", "output.snapshot_every=0"]
    for key in sizing.row_settings(row):
        command += ["--set", key]
    done = subprocess.run(command, capture_output=True, text=True)
    h = open_history(path) if path.exists() else None
    if h is None:
        return {"name": row_name(row), "error": done.stderr.strip().splitlines()[-1:]}
    s = h.summary
    pull_off = 1e3 * h.pull_off_force
    return {"name": row_name(row), "model": row.model, "rim_fillet": row.rim_fillet, "mesh": row.mesh,
            "pull_off": pull_off, "stored": row.pull_off, "reference": row.reference,
            "error": pull_off / row.reference - 1 if row.reference else None,
            "change_from_stored": pull_off / row.pull_off - 1 if row.pull_off else None,
            "dofs": int(s["dofs"]), "wall": float(s["wall_time_total"]), "reason": s.get("reason", ""),
            "mesh_error_attribute": h.attrs.get("mesh_error", ""),
            "warned": "mesh error not known" in done.stderr}


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="the axisymmetric 7 and 3.5 um rows (CI)")
    parser.add_argument("--rows", default="", help="comma-separated row names (default: the cheap rows)")
    args = parser.parse_args(argv)
    rows = default_rows()
    names = FAST if args.fast else (args.rows.split(",") if args.rows else CHEAP)
    unknown = [n for n in names if n not in rows]
    if unknown:
        parser.error(f"--rows: unknown {', '.join(unknown)} (allowed: {', '.join(rows)})")
    folder = OUT / "defaults"
    folder.mkdir(parents=True, exist_ok=True)
    measured = [run_row(rows[n], folder) for n in names]
    lines = ["| row | mesh | DOFs | pull-off (mN) | stored (mN) | converged (mN) | error | wall s | end |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in measured:
        if "pull_off" not in r:
            lines.append(f"| {r['name']} | failed: {r['error']} |||||||")
            continue
        error = f"{100 * r['error']:+.2f}%" if r["error"] is not None else "not known"
        lines.append(f"| {r['name']} | {r['mesh']} | {r['dofs']} | {r['pull_off']:.5f} | "
                     f"{r['stored'] if r['stored'] is not None else '-'} | {r['reference'] or '-'} | "
                     f"{error} | {r['wall']:.1f} | {r['reason']} |")
    text = "# Default meshes\n\n" + "\n".join(lines) + "\n"
    (OUT / ("defaults-fast.md" if args.fast else "defaults.md")).write_text(text)
    (OUT / ("defaults-fast.json" if args.fast else "defaults.json")).write_text(json.dumps(measured, indent=1))
    print(text)
    return {"rows": measured}


if __name__ == "__main__":
    main()
