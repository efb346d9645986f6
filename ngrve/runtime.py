"""Threads of NGSolve's task manager: workers x threads must not exceed the cores."""

from __future__ import annotations

import os


def cores() -> int:
    """Cores this process may use (its CPU affinity: a batch scheduler's or a test worker's
    share of the machine, not all of its cores)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def task_manager(threads: int = 0):
    """``ngsolve.TaskManager`` with ``threads`` threads (0 = all cores); use as a context."""
    import ngsolve as ng  # here: cores() is used where NGSolve is not loaded (the sweep's parent)

    ng.SetNumThreads(threads or cores())
    return ng.TaskManager()
