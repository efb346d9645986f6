"""Test-session set-up shared by every module.

Parallel test workers (pytest-xdist, ``-n auto``, as the README's test command runs them): each
worker process is pinned to a core of its own (``os.sched_setaffinity``), so that ngrve's "all
cores" (``solver.threads = 0``, :func:`ngrve.runtime.cores`) and a sweep's default workers
(workers x threads <= cores) count that one core, and two workers never run four NGSolve
threads on two cores (NGSolve's task manager spins while it waits; oversubscribed it slows
down several times).

Tests that share a module-scoped fixture are kept on one worker in file order by an
``xdist_group`` mark (``--dist loadgroup``); no test needs what another one wrote (the
validation study reads the smooth study's finished histories where they exist, else runs
the same cases itself).
"""

import os


def _pin_worker() -> None:
    worker = os.environ.get("PYTEST_XDIST_WORKER", "")
    if not worker.startswith("gw") or not hasattr(os, "sched_setaffinity"):
        return
    available = sorted(os.sched_getaffinity(0))
    index = int(worker[2:])
    if int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1")) > len(available):
        return  # more workers than cores: leave the scheduling to the system
    os.sched_setaffinity(0, {available[index % len(available)]})


_pin_worker()
