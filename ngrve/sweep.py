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
(default: a local process pool with workers x NGSolve threads <= cores) or a Dask
``distributed.Client`` (:func:`dask_client`: a local cluster, a scheduler address or SLURM jobs,
``pip install "ngrve[cluster]"``); distributed is imported only when used.
"""

from __future__ import annotations

import contextlib
import csv
import itertools
import logging
import multiprocessing
import os
import shutil
import sys
import threading
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Collection
from urllib.parse import urlsplit

from . import runtime
from .config import Config, ConfigError, _read_toml

if TYPE_CHECKING:
    import distributed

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


# NGSolve's thread count and task manager are per process: one case at a time in a process,
# also in a Dask worker given several threads
_ONE_CASE = threading.Lock()


def _same_run(a: Config, b: Config) -> bool:
    """The same run up to the NGSolve thread count (which a rerun with other workers changes)
    and the file name it was written to (a study folder moved or copied keeps its runs)."""
    import dataclasses

    def strip(c):
        return dataclasses.replace(c, solver=dataclasses.replace(c.solver, threads=0),
                                   output=dataclasses.replace(c.output, file="-"))

    return strip(a) == strip(b)


def run_case(case: Case) -> dict:
    """Run (or skip, or resume) one case in this process; never raises."""
    with _ONE_CASE:
        return _run_case(case)


def _run_case(case: Case) -> dict:
    from .io.history import part_path
    from .simulate import resume, simulate

    row = _row(case)
    try:
        if (os.path.exists(case.path) or os.path.exists(part_path(case.path))) and _of_another_run(case):
            raise ConfigError("study", f"{case.path} holds a run of another config (the study "
                                       "changed?): remove it or use another folder")
        if os.path.exists(case.path):
            status = "skipped"
        elif os.path.exists(part_path(case.path)):
            resume(case.path, command_line=f"ngrve sweep (case {case.number}, resumed)")
            status = "resumed"
        else:
            simulate(Config.from_toml(case.config_toml), command_line=f"ngrve sweep (case {case.number})")
            status = "done"
        row |= _summary(case, status)
    except Exception as exc:  # a failing case is recorded, the others go on
        log.warning("case %d failed: %s", case.number, exc)
        row |= {"status": "failed", "reason": f"{type(exc).__name__}: {exc}".splitlines()[0]}
    return row


def _row(case: Case) -> dict:
    return {"case": case.number, **case.values, "file": os.path.basename(case.path)}


def _of_another_run(case: Case) -> bool:
    """Whether the file of ``case`` (finished or partial) holds a run of another config."""
    from .io.results import open_history

    return not _same_run(open_history(case.path).config, Config.from_toml(case.config_toml))


def _summary(case: Case, status: str) -> dict:
    """``status`` and the summary figures of the finished file of ``case``."""
    from .io.results import open_history

    h = open_history(case.path)
    return {"status": status, **{k: h.summary.get(k, "") for k in SUMMARY}}


SUMMARY = ("pull_off_force", "apparent_pull_off_stress", "pull_off_displacement",
           "max_compression_force", "work_of_separation", "tissue_stretch_preload",
           "tissue_stretch_peak", "tissue_mises_preload", "tissue_mises_peak",
           "contact_area_preload", "backing_contact_area_preload", "steps", "dofs",
           "wall_time_total", "reason")


def _default_workers(threads: int, cases: int, cores: int) -> int:
    """Parallel runs on one machine: workers x NGSolve threads <= cores."""
    return max(1, cores // threads) if threads else min(cores, cases)


def _is_dask_client(executor) -> bool:
    distributed = sys.modules.get("distributed")  # no Client without distributed imported
    return distributed is not None and isinstance(executor, distributed.Client)


def _listed(case: Case) -> dict:
    """The index row of a case not selected to run: its finished file's summary, or "not run"."""
    row = _row(case)
    try:
        if os.path.exists(case.path) and not _of_another_run(case):
            return row | _summary(case, "skipped")
    except Exception as exc:  # listed as not run, with the reason
        return row | {"status": "not run", "reason": f"{type(exc).__name__}: {exc}".splitlines()[0]}
    return row | {"status": "not run"}


def sweep(study: str | os.PathLike, folder: str | os.PathLike, workers: int | None = None,
          executor: Executor | distributed.Client | None = None,
          progress: Callable[[dict], None] | None = None,
          only: Collection[int] | None = None) -> list[dict]:
    """Run every case of ``study`` into ``folder``; returns the index rows (also written to
    ``folder/index.csv``). ``executor``, a ``concurrent.futures.Executor`` or a Dask
    ``distributed.Client`` (see :func:`dask_client`; its cluster then sets the workers),
    replaces the default process pool of ``workers`` processes. ``progress`` gets each row, in
    case order. ``only``: the case numbers to run; the others are listed from their finished
    files (status "skipped") or as "not run"."""
    client = executor if _is_dask_client(executor) else None
    remote = False  # workers elsewhere: solver.threads = 0 is all the cores each may use there
    if client is not None:
        folder = Path(folder).absolute()  # the workers' working directory may be another one
        executor = client.get_executor(pure=False)  # pure: a rerun could get the earlier rows
        workers = _dask_local_workers(client)
        remote = workers is None
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    every = load_study(study, folder)
    if only is not None:
        unknown = set(only) - {c.number for c in every}
        if unknown:
            raise ConfigError("only", f"no case {min(unknown)} in the study (cases 1 to {len(every)})")
    rows = [_listed(c) for c in every if only is not None and c.number not in only]
    selected = [c for c in every if only is None or c.number in only]
    cores = runtime.cores()
    threads = Config.from_toml(every[0].config_toml).solver.threads
    if workers is None:
        workers = _default_workers(threads, max(1, len(selected)), cores)
    if threads == 0 and not remote:  # share the cores between the workers
        per = max(1, cores // workers)
        selected = [Case(c.number, c.values, _with_threads(c.config_toml, per), c.path) for c in selected]
    own = executor is None
    # spawn, not fork: a forked child of a process whose NGSolve task manager has run
    # inherits its locks and can hang
    executor = executor or ProcessPoolExecutor(max_workers=workers,
                                               mp_context=multiprocessing.get_context("spawn"))
    try:
        for row in executor.map(run_case, selected):
            rows.append(row)
            if progress:
                progress(row)
    finally:
        if own:
            executor.shutdown()
    rows.sort(key=lambda r: r["case"])
    keys = ["case", *every[0].values, "status", *SUMMARY, "file"]
    with open(folder / "index.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)
    return rows


def _dask_local_workers(client) -> int | None:
    """Worker processes of a Client's LocalCluster (they share this machine's cores); None for
    other clusters."""
    from distributed import LocalCluster

    info = client.scheduler_info(n_workers=-1)["workers"].values()
    if any(w.get("nthreads", 1) > 1 for w in info):
        log.warning("Dask workers with several threads run one ngrve case at a time each; "
                    "start them with one thread (dask worker --nthreads 1)")
    return max(1, len(info)) if isinstance(client.cluster, LocalCluster) else None


def check_dask_spec(spec: str) -> str:
    """``spec`` checked: ``"local"``, ``"slurm"`` or a scheduler address ``tcp://host:port``."""
    if spec in ("local", "slurm"):
        return spec
    try:
        url = urlsplit(spec)
        ok = url.scheme in ("tcp", "tls") and url.hostname and url.port and not url.path.strip("/")
    except ValueError:
        ok = False
    if not ok:
        raise ConfigError("--dask", f"must be local, slurm or a scheduler address tcp://host:port, "
                                    f"got {spec!r}")
    return spec


@contextlib.contextmanager
def dask_client(spec: str, workers: int | None = None, threads: int = 1, memory: str | None = None):
    """A Dask ``distributed.Client`` for :func:`sweep`, closed (with the cluster it started) on
    exit. ``spec``:

    - ``"local"``: a LocalCluster of ``workers`` processes with one Dask thread each (default:
      cores / ``threads``, so workers x NGSolve threads <= cores, as the process pool);
    - ``"tcp://host:port"``: the running scheduler there (its workers need ngrve installed and
      the output folder at the same path; ``workers`` and ``threads`` are the cluster's);
    - ``"slurm"``: a dask_jobqueue SLURMCluster scaled to ``workers`` jobs (default 1), each one
      Dask worker with one thread booking ``threads`` CPUs (at least 1; ``--cpus-per-task``) and
      ``memory``; queue, account, walltime and a missing ``memory`` come from Dask's jobqueue
      configuration (``~/.config/dask/jobqueue.yaml``).

    ``threads`` is the NGSolve threads of each case (``solver.threads``; 0 = all cores).
    """
    spec = check_dask_spec(spec)
    if spec not in ("local", "slurm") and workers:
        log.warning("workers = %d ignored: the scheduler at %s has its own workers", workers, spec)
    try:
        import distributed
        if spec == "slurm":
            import dask_jobqueue
    except ImportError as exc:
        raise ConfigError("--dask", f"needs {exc.name} (pip install \"ngrve[cluster]\")") from None
    cluster = None
    try:
        if spec == "local":
            cores = runtime.cores()
            workers = workers or _default_workers(threads, cores, cores)
            if threads and workers * threads > cores:
                log.warning("%d Dask workers x %d NGSolve threads exceed the %d cores",
                            workers, threads, cores)
            cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True)
        elif spec == "slurm":
            if shutil.which("sbatch") is None:
                raise ConfigError("--dask", "slurm: no sbatch here (run on a SLURM login node)")
            kwargs = {"memory": memory} if memory else {}
            try:
                cluster = dask_jobqueue.SLURMCluster(cores=1, processes=1, job_cpu=max(1, threads), **kwargs)
            except ValueError as exc:  # e.g. no memory given: a long message with an example
                first = str(exc).splitlines()[0].removesuffix(", for example:")
                raise ConfigError("--dask", f"slurm: {first} (memory: jobqueue.slurm.memory in "
                                            "~/.config/dask/jobqueue.yaml)") from None
            cluster.scale(jobs=workers or 1)
        try:
            client = distributed.Client(cluster or spec, timeout="20s")
        except OSError as exc:
            raise ConfigError("--dask", f"no Dask scheduler at {spec}: {str(exc).splitlines()[0]}") from None
        log.info("Dask dashboard: %s", client.dashboard_link)
        with client:
            yield client
    finally:
        if cluster is not None:
            cluster.close()
