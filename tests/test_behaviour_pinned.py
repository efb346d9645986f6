"""Behaviour kept across restructurings (issue 15): the pinned runs of tests/pinned_runs.py,
rerun with one thread, give the stored pull-off, step, rejection, Newton and factorisation
counts and force-displacement path (tests/data/pinned_runs.json).

Counts must agree exactly; forces and displacements to 1e-9 relative of the run's largest
force or displacement (round-off: one thread sums in a fixed order, and the reported energies,
which steer no step, are the only figures computed differently). About 6 min: slow.
"""

import numpy as np
import pytest

from pinned_runs import CASES, run_case, stored

PINNED = stored()
COUNTS = ("completed", "reason", "steps", "rejected_steps", "newton_iterations", "factorizations",
          "jumps")
RTOL = 1e-9


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(CASES))
def test_pinned_run_unchanged(name):
    assert name in PINNED, f"{name}: not stored; run python tests/pinned_runs.py --store {name}"
    want, got = PINNED[name], run_case(name)
    assert {k: got[k] for k in COUNTS} == {k: want[k] for k in COUNTS}
    for key in ("pull_off_force", "max_compression_force"):
        assert got[key] == pytest.approx(want[key], rel=RTOL, abs=RTOL * abs(want["max_compression_force"]))
    for key in ("displacement", "force", "dissipated_energy"):
        w = np.asarray(want[key])
        np.testing.assert_allclose(got[key], w, rtol=0, atol=RTOL * max(np.max(np.abs(w)), 1e-300),
                                   err_msg=key)
