"""Parameter sweeps: many runs from one study file, in parallel, one history file per case.

Study file (TOML, SPEC "Interfaces"): ``[base]`` holds a run config as sub-tables
(``[base.geometry]``, ...) or ``base = "config.toml"`` (relative to the study file); ``[vary]``
maps dotted config keys to lists, crossed as a product; ``[zip]`` maps dotted keys to lists of
one common length, varied together (and crossed with ``[vary]``). Example, Table 2 of the paper::

    [base.mesh]
    elements_per_radius = 6
    [vary]
    "geometry.spacing" = [0.128, 0.256, 0.512]
    "geometry.pillar_height" = [0.035, 0.070, 0.140]

Every case is validated before any run starts. Case k writes ``FOLDER/case-KKK.h5``; a case
whose file exists is finished and skipped on a rerun, one with only ``case-KKK.h5.part`` was
killed and is resumed. ``FOLDER/index.csv`` lists every case: its varied values, status
(done, skipped, resumed, failed), the summary figures and the reason. A failing case is
recorded and does not stop the others. Cases run through any ``concurrent.futures.Executor``
(default: a local process pool with workers x NGSolve threads <= cores).
"""

from __future__ import annotations

import csv
import itertools
import logging
import multiprocessing
import os
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from .config import Config, ConfigError, _read_toml

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Case:
    number: int
    values: dict[str, Any]   # the varied dotted keys and their values
    config_toml: str         # the resolved config of the case (output.file set)
    path: str                # its history file


def _flatten(table: dict, prefix: str = "") -> dict[str, Any]:
    out = {}
    for key, value in table.items():
        if isinstance(value, dict):
            out.update(_flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def load_study(path: str | os.PathLike, folder: str | os.PathLike) -> list[Case]:
    """The validated cases of a study file (ConfigError names the offending key)."""
    path = Path(path)
    raw = _read_toml(path)
    unknown = set(raw) - {"base", "vary", "zip"}
    if unknown:
        raise ConfigError(sorted(unknown)[0], "unknown study table (allowed: base, vary, zip)")
    base = raw.get("base", {})
    if isinstance(base, str):
        base = _read_toml(path.parent / base)
    if not isinstance(base, dict):
        raise ConfigError("base", "must be a table of config tables or a config file name")
    vary = raw.get("vary", {})
    zipped = raw.get("zip", {})
    for table, name in ((vary, "vary"), (zipped, "zip")):
        for key, values in table.items():
            if not isinstance(values, list) or not values:
                raise ConfigError(f"{name}.{key}", "must be a non-empty list of values")
    lengths = {len(v) for v in zipped.values()}
    if len(lengths) > 1:
        raise ConfigError("zip", f"lists must have one common length, got {sorted(lengths)}")
    flat_base = _flatten(base)
    vary_keys = list(vary)
    zip_keys = list(zipped)
    zip_rows = list(zip(*zipped.values())) if zipped else [()]
    folder = Path(folder)
    cases = []
    for k, (combo, zrow) in enumerate(itertools.product(itertools.product(*vary.values()), zip_rows)):
        values = dict(zip(vary_keys, combo)) | dict(zip(zip_keys, zrow))
        flat = flat_base | values
        file = folder / f"case-{k + 1:03d}.h5"
        flat["output.file"] = str(file)
        try:
            config = Config.from_flat(flat)
        except ConfigError as exc:
            raise ConfigError(exc.key, f"case {k + 1} ({_describe(values)}): {exc.message}") from None
        cases.append(Case(k + 1, values, config.to_toml(), str(file)))
    return cases


def _with_threads(config_toml: str, threads: int) -> str:
    flat = Config.from_toml(config_toml).as_flat()
    flat["solver.threads"] = threads
    return Config.from_flat(flat).to_toml()


def _describe(values: dict) -> str:
    return ", ".join(f"{k} = {v}" for k, v in values.items()) or "base"


def run_case(case: Case) -> dict:
    """Run (or skip, or resume) one case in this process; never raises."""
    from .history import part_path
    from .results import open_history
    from .simulate import resume, simulate

    row = {"case": case.number, **case.values, "file": os.path.basename(case.path)}
    try:
        if os.path.exists(case.path):
            status = "skipped"
        elif os.path.exists(part_path(case.path)):
            resume(case.path, command_line=f"ngrve sweep (case {case.number}, resumed)")
            status = "resumed"
        else:
            simulate(Config.from_toml(case.config_toml), command_line=f"ngrve sweep (case {case.number})")
            status = "done"
        h = open_history(case.path)
        row |= {"status": status, **{k: h.summary.get(k, "") for k in SUMMARY}}
    except Exception as exc:  # a failing case is recorded, the others go on
        log.warning("case %d failed: %s", case.number, exc)
        row |= {"status": "failed", "reason": f"{type(exc).__name__}: {exc}".splitlines()[0]}
    return row


SUMMARY = ("pull_off_force", "apparent_pull_off_stress", "pull_off_displacement",
           "max_compression_force", "steps", "dofs", "wall_time_total", "reason")


def sweep(study: str | os.PathLike, folder: str | os.PathLike, workers: int | None = None,
          executor: Executor | None = None, progress: Callable[[dict], None] | None = None) -> list[dict]:
    """Run every case of ``study`` into ``folder``; returns the index rows (also written to
    ``folder/index.csv``). ``executor`` (e.g. a Dask ``distributed.Client``'s
    ``get_executor()``) replaces the default process pool of ``workers`` processes."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    cases = load_study(study, folder)
    cores = os.cpu_count() or 1
    threads = Config.from_toml(cases[0].config_toml).solver.threads
    if workers is None:
        workers = max(1, cores // threads) if threads else min(cores, len(cases))
    if threads == 0:  # share the cores between the workers
        per = max(1, cores // workers)
        cases = [Case(c.number, c.values, _with_threads(c.config_toml, per), c.path) for c in cases]
    rows = []
    own = executor is None
    # spawn, not fork: a forked child of a process whose NGSolve task manager has run
    # inherits its locks and can hang
    executor = executor or ProcessPoolExecutor(max_workers=workers,
                                               mp_context=multiprocessing.get_context("spawn"))
    try:
        for row in executor.map(run_case, cases):
            rows.append(row)
            if progress:
                progress(row)
    finally:
        if own:
            executor.shutdown()
    rows.sort(key=lambda r: r["case"])
    keys = ["case", *cases[0].values, "status", *SUMMARY, "file"]
    with open(folder / "index.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    return rows
