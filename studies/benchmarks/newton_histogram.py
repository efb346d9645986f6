"""Where the Newton iterations of a run go: a per-step histogram by phase, and the rejected tries.

    python studies/benchmarks/newton_histogram.py [--fast] [--set table.key=value ...] [FILE.h5 ...]

Runs the nominal configuration (or the one given by --set; one thread, so that the counts are
repeatable) and reads its history, or reads the history files given: for each phase (compress,
retract under displacement control, follow = path-following, jump) the accepted steps, their
Newton iterations and factorisations, and the histogram of iterations per step; then the
iterations and factorisations of the rejected tries (the run's totals less the accepted
steps'), and the reasons the tries were rejected (from the protocol's log). Writes
studies/out/newton_histogram.json. ``--fast``: the axisymmetric cell (CI).
"""

from __future__ import annotations

import argparse
import collections
import json
import logging
import pathlib
import tempfile

import numpy as np

from ngrve.config import load_config
from ngrve.io.results import open_history
from ngrve.simulate import simulate

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"


class _Rejections(logging.Handler):
    """Counts the protocol's "step rejected ... : why" lines by their reason's first words."""

    def __init__(self):
        super().__init__(logging.DEBUG)
        self.reasons: collections.Counter = collections.Counter()

    def emit(self, record):
        text = record.getMessage()
        if text.startswith("step rejected"):
            why = text.split("): ", 1)[-1]
            self.reasons[" ".join(w for w in why.split()[:2] if not w[0].isdigit())] += 1


def histogram(path: str) -> dict:
    """The per-phase table of a finished history file."""
    h = open_history(path)
    it = np.asarray(h.history["newton_iterations"], dtype=int)
    fa = np.asarray(h.history["factorizations"], dtype=int)
    phase = [p.decode() if isinstance(p, bytes) else str(p) for p in h.history["phase"]]
    jump = np.asarray(h.history["jump"], dtype=bool)
    profile = h.profile or {}
    follow_tries = int(profile.get("follow", {}).get("accepted", 0))
    rows = {}
    # the history names a phase compress / retract; path-following steps are the retract
    # steps the profile counts as "follow" (the last ones of the retract branch, before a jump)
    kinds = np.array(phase, dtype=object)
    retract = np.flatnonzero(kinds == "retract")
    if follow_tries and len(retract):
        jumps = retract[jump[retract]]
        ends = jumps[0] if len(jumps) else retract[-1] + 1
        follow = [i for i in retract if i < ends][-follow_tries:]
        kinds[follow] = "follow"
        kinds[jumps] = "jump"
    for name in ("compress", "retract", "follow", "jump"):
        m = kinds == name
        if m.any():
            rows[name] = {"steps": int(m.sum()), "iterations": int(it[m].sum()),
                          "factorizations": int(fa[m].sum()),
                          "histogram": np.bincount(it[m]).tolist()}
    s = h.summary
    total_it, total_fa = int(s["newton_iterations"]), int(s["factorizations"])
    return {"phases": rows, "accepted_steps": len(it), "rejected_steps": int(s["rejected_steps"]),
            "newton_iterations": total_it, "factorizations": total_fa,
            "rejected_iterations": total_it - int(it.sum()),
            "rejected_factorizations": total_fa - int(fa.sum()),
            "pull_off_force": float(s["pull_off_force"])}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*")
    ap.add_argument("--fast", action="store_true")
    ap.add_argument("--set", action="append", default=[])
    args = ap.parse_args(argv)
    reports = []
    if args.files:
        reports = [{"file": f, **histogram(f)} for f in args.files]
    else:
        sets = (["geometry.cell=axisym"] if args.fast else []) + ["solver.threads=1", *args.set]
        handler = _Rejections()
        log = logging.getLogger("ngrve.solve.protocol")
        level = log.level
        log.addHandler(handler)
        log.setLevel(logging.DEBUG)
        try:
            with tempfile.TemporaryDirectory() as tmp:
                out = str(pathlib.Path(tmp) / "run.h5")
                simulate(load_config(None, sets), out)
                reports = [{"file": " ".join(sets), **histogram(out),
                            "rejected_because": dict(handler.reasons)}]
        finally:
            log.removeHandler(handler)
            log.setLevel(level)
    for r in reports:
        print(f"{r['file']}: {r['accepted_steps']} accepted + {r['rejected_steps']} rejected steps, "
              f"{r['newton_iterations']} Newton iterations, {r['factorizations']} factorisations, "
              f"pull-off {1e3 * r['pull_off_force']:.5f} mN")
        print("| phase | steps | iterations | factorisations | steps with 0, 1, 2, ... iterations |")
        print("|---|---|---|---|---|")
        for name, row in r["phases"].items():
            print(f"| {name} | {row['steps']} | {row['iterations']} | {row['factorizations']} | "
                  f"{row['histogram']} |")
        print(f"| rejected tries | {r['rejected_steps']} | {r['rejected_iterations']} | "
              f"{r['rejected_factorizations']} | {r.get('rejected_because', '')} |")
    OUT.mkdir(exist_ok=True)
    (OUT / "newton_histogram.json").write_text(json.dumps(reports, indent=2))
    return {"reports": reports}


if __name__ == "__main__":
    main()
