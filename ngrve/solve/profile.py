"""Where the wall time of a run goes: seconds by phase and kind of work (``ngrve run --profile``).

Kinds: ``assemble`` (tangents), ``factor``, ``solve`` (back-substitutions), ``krylov`` (Krylov
solves of tangents preconditioned by an earlier factorisation), ``residual``
(residual evaluations of Newton and its line search), ``constraint`` (the path constraint's
value and gradient in each merit of a bordered solve), all from the direct solver's timings;
``interface`` (committing the interface history, its figures, the energies of each record:
what runs inside :meth:`Profile.clock`); ``other`` (the rest: the callbacks, so the history
file's rows; force residuals, the admissibility integral, the constraint's start, predictor
vector work, Python); ``total``; with ``tries`` (steps attempted) and ``accepted``. The rows
live in the loop's checkpointed state, so a resumed run's profile covers the whole run (the
tries before the last snapshot as they were).
"""

from __future__ import annotations

import contextlib
import time
from typing import Callable

PROFILE_COUNTS = ("tries", "accepted")
PROFILE_KINDS = ("assemble", "factor", "solve", "krylov", "residual", "constraint", "interface", "other",
                 "total") + PROFILE_COUNTS


class Profile:
    """The profile ``rows`` (phase -> kind -> seconds or count; kept by the caller) of a run
    whose direct solver accumulates its seconds by kind in ``timings``."""

    def __init__(self, rows: dict, timings: dict):
        self.rows, self.timings = rows, timings
        self.interface = 0.0  # s spent inside clock() so far

    @contextlib.contextmanager
    def clock(self):
        """Time spent inside counts as interface work."""
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.interface += time.perf_counter() - t0

    def run_try(self, stage: str, step: Callable[[], int]) -> None:
        """Run one try of ``stage`` (``step`` returns the steps it accepted) and add it to the
        profile: the direct solver's time by kind, the interface work, the rest, the counts."""
        before, t0, i0 = dict(self.timings), time.perf_counter(), self.interface
        accepted = step()
        seconds, interface = time.perf_counter() - t0, self.interface - i0
        row = self.rows.setdefault(stage, {k: 0 if k in PROFILE_COUNTS else 0.0 for k in PROFILE_KINDS})
        spent = {k: self.timings[k] - before.get(k, 0.0) for k in self.timings}
        for kind, value in spent.items():
            row[kind] = row.get(kind, 0.0) + value  # (a profile resumed from before a kind existed)
        row["interface"] += interface
        row["other"] += seconds - sum(spent.values()) - interface
        row["total"] += seconds
        row["tries"] += 1
        row["accepted"] += accepted

    def table(self) -> dict:
        """A copy of the rows (the module docstring says what they hold)."""
        return {stage: dict(row) for stage, row in self.rows.items()}
