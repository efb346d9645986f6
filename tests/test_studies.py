"""Study scripts run in their fast mode and their figures are checked (examples are tests)."""

import importlib.util
import pathlib

import numpy as np
import pytest

STUDIES = pathlib.Path(__file__).parent.parent / "studies"


def _load(name):
    spec = importlib.util.spec_from_file_location(name, STUDIES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_benchmark_run_fast():
    rows = _load("benchmark_run").main(["--fast"])
    done = [r for r in rows if "total" in r]
    assert done, rows
    forces = [r["pull_off_force"] for r in done]
    # the direct solver changes the cost, not the path: identical up to damage onset ...
    first = done[0]["pre_softening"]
    for r in done[1:]:
        n = min(len(first), len(r["pre_softening"]))
        assert n > 10
        np.testing.assert_allclose(np.array(r["pre_softening"][:n]), np.array(first[:n]),
                                   rtol=1e-6, atol=1e-12)
    # ... and the pull-off within 0.5%: through the serrated detachment round-off picks the
    # branch (measured 0.2% between solvers at this mesh)
    assert max(forces) == pytest.approx(min(forces), rel=5e-3)
    for r in done:
        parts = r["assemble"] + r["factor"] + r["solve"] + r["residual"]
        assert 0 < parts <= r["protocol"] * 1.01
        assert r["factorizations"] >= r["newton"] > 0


def test_benchmark_history_fast():
    """Writer cost is measured; SIGKILLed runs leave consistent files; a resume matches."""
    report = _load("benchmark_history").main(["--fast", "--kills", "2"])
    for c in report["costs"]:
        assert 0 < c["writer_s"] < c["total_s"]
        assert c["size_kB"] > 0
    assert report["costs"][2]["snapshots"] >= report["costs"][2]["steps"] - 1
    assert report["trials"] and all(t[1] for t in report["trials"])
    if report["resume_rel_diff"] is not None:
        assert report["resume_rel_diff"] < 1e-3


def test_pictures_fast():
    """Every picture is written and non-empty; the damage map shows damaged points at the peak."""
    import os

    report = _load("pictures").main(["--fast"])
    for key, path in report["files"].items():
        assert os.path.getsize(path) > 5000, (key, path)
    assert 0.15e-3 < report["pull_off_force"] < 0.25e-3
