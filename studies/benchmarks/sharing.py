"""Runs that share a machine, and what a first run costs: whole ``ngrve run`` processes.

    python studies/benchmarks/sharing.py [--fast] [--repeats N] [--set table.key=value ...]

1. **Side by side.** One run alone with ``OMP_NUM_THREADS=1``, then two such runs started
   together (each told to use half of a 2-core machine), ``--repeats`` times in turn; the
   ratio pair time / alone time per repeat, its median quoted (issue target: at most 1.2).
2. **A sweep against one after another.** ``ngrve sweep`` of ``--cases`` copies of the case
   (its default workers: workers x threads <= cores) against the same cases run one after
   another by ``ngrve run`` with its default threads (all the cores the process may use); the
   throughput ratio (issue target: at least 1.8 on 2 cores).
3. **First run.** ``solver.compile = "auto"`` with an empty kernel cache (a newcomer's first
   run), ``"none"``, and ``"auto"`` with the cache filled (every later run), each
   ``--repeats`` times in a new process; the detached compilation a first run leaves behind
   is ended before the next run is timed.

Prints a table and writes studies/out/sharing.json. ``--fast`` is the axisymmetric cell at
its default mesh with one repeat and two sweep cases (CI: counts and ratios are checked, not
times).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time

OUT = pathlib.Path(__file__).resolve().parents[1] / "out"
NGRVE = [sys.executable, "-m", "ngrve.cli"]


def _run(sets: list[str], env: dict, out: pathlib.Path) -> subprocess.Popen:
    args = [*NGRVE, "run", *[a for s in sets for a in ("--set", s)], "-o", str(out)]
    return subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True)


def _wait(procs: list[subprocess.Popen], t0: float) -> float:
    for p in procs:
        _, err = p.communicate()
        if p.returncode != 0:
            raise RuntimeError(f"ngrve run failed ({p.returncode}): {err.strip()[-400:]}")
    return time.perf_counter() - t0


def _end_detached(cache: pathlib.Path) -> None:
    """End the kernel compilations a run left behind in ``cache`` (they wait for its exit)."""
    out = subprocess.run(["pgrep", "-f", f"kernel_cache.py --after .* {cache}"],
                         capture_output=True, text=True).stdout
    for pid in out.split():
        try:
            os.killpg(int(pid), signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass


def side_by_side(sets, env, work, repeats) -> dict:
    one = {**env, "OMP_NUM_THREADS": "1"}
    alone, pair = [], []
    for i in range(repeats):
        t0 = time.perf_counter()
        alone.append(_wait([_run(sets, one, work / f"alone{i}.h5")], t0))
        t0 = time.perf_counter()
        pair.append(_wait([_run(sets, one, work / f"pair{i}{k}.h5") for k in "ab"], t0))
    ratios = [p / a for p, a in zip(pair, alone)]
    return {"alone_s": alone, "pair_s": pair, "ratio_median": statistics.median(ratios)}


def _toml(value: str) -> str:
    """A --set value as a TOML value: numbers and booleans as they are, else a string."""
    try:
        float(value)
        return value
    except ValueError:
        return value if value in ("true", "false") else json.dumps(value)


def sweep_throughput(sets, env, work, cases) -> dict:
    study = work / "study.toml"
    flat = dict(s.split("=", 1) for s in sets)
    tables: dict[str, list[str]] = {}
    for key, value in flat.items():
        table, name = key.split(".", 1)
        tables.setdefault(table, []).append(f"{name} = {_toml(value)}")
    lines = [f"[base.{t}]\n" + "\n".join(v) for t, v in tables.items()]
    # the cases differ in a key that changes nothing (the snapshot stride)
    lines.append("[vary]\n\"output.snapshot_every\" = [" + ", ".join(str(10 + i) for i in range(cases)) + "]")
    study.write_text("\n".join(lines) + "\n")
    t0 = time.perf_counter()
    subprocess.run([*NGRVE, "sweep", str(study), "-o", str(work / "sweep")], env=env, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    swept = time.perf_counter() - t0
    t0 = time.perf_counter()
    for i in range(cases):
        _wait([_run(sets, env, work / f"seq{i}.h5")], time.perf_counter())
    sequential = time.perf_counter() - t0
    return {"cases": cases, "sweep_s": swept, "sequential_s": sequential,
            "throughput_ratio": sequential / swept}


def first_run(sets, env, work, repeats) -> dict:
    rows = {"auto_empty_cache": [], "none": [], "auto_cached": []}
    warm = work / "warm-cache"
    for i in range(repeats):
        cache = pathlib.Path(tempfile.mkdtemp(dir=work))
        t0 = time.perf_counter()
        rows["auto_empty_cache"].append(
            _wait([_run(sets, {**env, "NGRVE_KERNEL_CACHE": str(cache)}, work / f"first{i}.h5")], t0))
        _end_detached(cache)
        shutil.rmtree(cache, ignore_errors=True)
        t0 = time.perf_counter()
        rows["none"].append(_wait([_run([*sets, "solver.compile=none"], env, work / f"none{i}.h5")], t0))
        if i == 0:  # fill the warm cache once ("real" waits for the compiler)
            _wait([_run([*sets, "solver.compile=real"], {**env, "NGRVE_KERNEL_CACHE": str(warm)},
                        work / "fill.h5")], time.perf_counter())
        t0 = time.perf_counter()
        rows["auto_cached"].append(
            _wait([_run(sets, {**env, "NGRVE_KERNEL_CACHE": str(warm)}, work / f"cached{i}.h5")], t0))
    return {k: {"runs_s": v, "median_s": statistics.median(v)} for k, v in rows.items()}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fast", action="store_true")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--cases", type=int, default=8)
    ap.add_argument("--set", action="append", default=[])
    args = ap.parse_args(argv)
    sets = list(args.set)
    repeats, cases = args.repeats, args.cases
    if args.fast:
        sets = ["geometry.cell=axisym", *sets]
        repeats, cases = 1, 2
    env = {k: v for k, v in os.environ.items() if k != "OMP_NUM_THREADS"}
    with tempfile.TemporaryDirectory() as tmp:
        work = pathlib.Path(tmp)
        report = {"sets": sets, "cores": os.cpu_count(),
                  "side_by_side": side_by_side(sets, env, work, repeats),
                  "sweep": sweep_throughput(sets, env, work, cases),
                  "first_run": first_run(sets, env, work, repeats)}
    OUT.mkdir(exist_ok=True)
    (OUT / "sharing.json").write_text(json.dumps(report, indent=2))
    s, w, f = report["side_by_side"], report["sweep"], report["first_run"]
    print(f"case: {' '.join(sets) or 'nominal'}; medians of {repeats}")
    print(f"alone (1 thread)       {statistics.median(s['alone_s']):8.2f} s")
    print(f"two side by side       {statistics.median(s['pair_s']):8.2f} s  (x{s['ratio_median']:.2f} alone)")
    print(f"sweep of {w['cases']} cases        {w['sweep_s']:8.2f} s  against {w['sequential_s']:.2f} s "
          f"one after another: throughput x{w['throughput_ratio']:.2f}")
    for k, v in f.items():
        print(f"{k:22s} {v['median_s']:8.2f} s  ({', '.join(f'{t:.2f}' for t in v['runs_s'])})")
    return report


if __name__ == "__main__":
    main()
