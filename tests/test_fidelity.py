"""The mesh.fidelity presets keep their accuracy claims (README "Fidelity presets").

Each preset's pull-off of the nominal case (configuration 5, czm3, gap reading, 7 um rim fillet)
is measured against the converged reference of its cell stored in studies/data/references.json
(``fidelity_references``: the rim-band families of issue 16, value and error bar). The claims
are README's: the error bound of each preset is the measured error rounded up, plus the
reference's own error bar. One thread, so the runs are deterministic.
"""

import json
import pathlib

import pytest

from ngrve.config import load_config
from ngrve.simulate import simulate

REFERENCES = pathlib.Path(__file__).resolve().parents[1] / "studies" / "data" / "references.json"
# |error| bounds (relative) claimed in README, by cell and preset
CLAIMS = {"axisym": {"draft": 0.015, "standard": 0.003, "reference": 0.0005},
          "wedge": {"draft": 0.01, "standard": 0.003, "reference": 0.003}}


def _reference(cell: str) -> tuple[float, float]:
    ref = json.loads(REFERENCES.read_text())["fidelity_references"][cell]
    return ref["value"], ref["error_bar"]


def _error(cell: str, fidelity: str) -> float:
    config = load_config(None, [f"geometry.cell={cell}", f"mesh.fidelity={fidelity}", "solver.threads=1",
                                "output.snapshot_every=0"])
    sim = simulate(config, output="")
    assert sim.result.completed, sim.result.reason
    value, _ = _reference(cell)
    return sim.result.pull_off_force / value - 1


@pytest.mark.parametrize("fidelity", ["draft", "standard"])
def test_axisym_presets_keep_their_claims(fidelity):
    error = _error("axisym", fidelity)
    value, bar = _reference("axisym")
    assert abs(error) <= CLAIMS["axisym"][fidelity] + bar / value, error


@pytest.mark.slow
@pytest.mark.parametrize("cell, fidelity", [("axisym", "reference"), ("wedge", "draft"), ("wedge", "standard"),
                                                  ("wedge", "reference")])
def test_presets_keep_their_claims(cell, fidelity):
    error = _error(cell, fidelity)
    value, bar = _reference(cell)
    assert abs(error) <= CLAIMS[cell][fidelity] + bar / value, error
