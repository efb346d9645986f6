"""Study scripts run in their fast mode and their figures are checked (examples are tests)."""

import importlib.util
import pathlib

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
    # the direct solver changes the cost, not the answer
    assert max(forces) == pytest.approx(min(forces), rel=1e-6)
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
