"""Threads: how many CPUs this process may use, and holding NGSolve, MKL and OpenBLAS to them.

NGSolve's task-manager threads (and OpenBLAS's and MKL's) spin while they wait, so a process
that starts more threads than it has CPUs does not merely share them: two nominal runs side by
side, each taking both cores of a 2-core machine, took 97 s each against 14 s alone. The number
of CPUs a process may use (:func:`cores`) is the smallest of

- its CPU affinity mask (``taskset``, a batch scheduler's binding, a test worker's pinning);
- ``OMP_NUM_THREADS`` where set (the usual way to hand a process its share);
- ``SLURM_CPUS_PER_TASK`` inside a SLURM job;
- the cgroup CPU quota (``cpu.max``, cgroup v2, or ``cpu.cfs_quota_us / cpu.cfs_period_us``,
  v1), rounded up: a container limited to 1.5 CPUs gets 2 threads.

A process started by an MPI launcher (``mpirun -np N``, ``mpiexec``, ``srun --mpi``) as one of
N > 1 ranks (:func:`mpi_ranks`, :func:`mpi_rank`, read from the launcher's environment, so that
nothing imports mpi4py outside a launcher) runs its share of one distributed run
(:mod:`ngrve.parallel`); each rank should then get cores / N threads.

``solver.threads = 0`` means that number; :func:`task_manager` sets NGSolve's threads to it and
limits the BLAS and MKL (pardiso) thread pools already loaded into the process to the same.
"""

from __future__ import annotations

import ctypes
import logging
import math
import os
from pathlib import Path

logger = logging.getLogger(__name__)

CGROUP = Path("/sys/fs/cgroup")


def _positive_int(text: str | None) -> int | None:
    try:
        value = int(str(text).strip().split(",")[0])  # OMP_NUM_THREADS may be a list per level
    except (TypeError, ValueError):
        return None
    return value if value > 0 else None


def _affinity() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def cgroup_quota(root: Path = CGROUP) -> int | None:
    """CPUs granted by the cgroup CPU quota (rounded up), or None where there is no quota."""
    try:
        quota, period = (root / "cpu.max").read_text().split()[:2]  # cgroup v2: "max 100000"
    except (OSError, ValueError):
        try:  # cgroup v1
            quota = (root / "cpu" / "cpu.cfs_quota_us").read_text()
            period = (root / "cpu" / "cpu.cfs_period_us").read_text()
        except OSError:
            return None
    try:
        q, p = int(quota), int(period)
    except ValueError:  # "max": no quota
        return None
    return max(1, math.ceil(q / p)) if q > 0 and p > 0 else None


def cores(environ: dict | None = None, affinity: int | None = None,
          quota: int | None | bool = False) -> int:
    """CPUs this process may use: the smallest of its affinity mask, ``OMP_NUM_THREADS``,
    ``SLURM_CPUS_PER_TASK`` and the cgroup quota (module docstring). The arguments replace
    the process's own environment, affinity count and quota (for tests; ``quota=False``: read
    the cgroup)."""
    environ = os.environ if environ is None else environ
    limits = [_affinity() if affinity is None else affinity,
              _positive_int(environ.get("OMP_NUM_THREADS")),
              _positive_int(environ.get("SLURM_CPUS_PER_TASK")),
              cgroup_quota() if quota is False else quota]
    return max(1, min(n for n in limits if n))


def _loaded_libraries(*stems: str) -> list[str]:
    """Paths of the shared libraries loaded into this process whose file name starts with one
    of ``stems`` (Linux: /proc/self/maps; elsewhere none)."""
    try:
        maps = Path("/proc/self/maps").read_text()
    except OSError:
        return []
    paths = {line.split()[-1] for line in maps.splitlines() if "/" in line}
    return sorted(p for p in paths if os.path.basename(p).startswith(stems))


def limit_library_threads(threads: int) -> None:
    """Hold the thread pools of the MKL (pardiso) and OpenBLAS libraries loaded into this
    process to ``threads``."""
    setters = {"libmkl_rt": "MKL_Set_Num_Threads", "libopenblas": "openblas_set_num_threads",
               "libscipy_openblas": "scipy_openblas_set_num_threads64_"}
    for path in _loaded_libraries(*setters):
        stem = next(s for s in setters if os.path.basename(path).startswith(s))
        try:
            getattr(ctypes.CDLL(path), setters[stem])(ctypes.c_int(threads))
        except (OSError, AttributeError) as exc:  # another build without that symbol
            logger.debug("cannot set the threads of %s: %s", path, exc)


def task_manager(threads: int = 0):
    """``ngsolve.TaskManager`` with ``threads`` threads (0 = :func:`cores`), with the MKL and
    OpenBLAS pools held to the same number; use as a context."""
    import ngsolve as ng  # here: cores() is used where NGSolve is not loaded (the sweep's parent)

    n = threads or cores()
    limit_library_threads(n)
    ng.SetNumThreads(n)
    return ng.TaskManager()


# the world size that MPI launchers hand each rank: MPICH / Intel MPI (hydra, PMI), Open MPI,
# MVAPICH, PMIx
MPI_SIZE_VARIABLES = ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE", "MV2_COMM_WORLD_SIZE", "PMIX_SIZE")


def mpi_ranks(environ=None) -> int:
    """The number of MPI ranks this process was started as one of (1 outside a launcher)."""
    environ = os.environ if environ is None else environ
    sizes = [_positive_int(environ.get(name)) for name in MPI_SIZE_VARIABLES]
    return max([s for s in sizes if s] or [1])


# the rank of this process, as the launchers hand it (MPICH / Intel MPI, Open MPI, MVAPICH, PMIx)
MPI_RANK_VARIABLES = ("PMI_RANK", "OMPI_COMM_WORLD_RANK", "MV2_COMM_WORLD_RANK", "PMIX_RANK")


def mpi_rank(environ=None) -> int:
    """The rank of this process among its launcher's ranks (0 outside a launcher)."""
    environ = os.environ if environ is None else environ
    for name in MPI_RANK_VARIABLES:
        value = environ.get(name, "")
        if value.isdigit():
            return int(value)
    return 0
