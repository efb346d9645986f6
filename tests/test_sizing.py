"""The sizing rules (ngrve/sizing.py): per-model default meshes (mesh.fidelity = "auto"), the
measured rows of README "Default meshes" against the stored converged references, and the
warning for a run outside every measured row."""

import json
from pathlib import Path

import pytest

from ngrve import sizing
from ngrve.config import Config, MeshConfig, load_config

REFERENCES = Path(__file__).resolve().parents[1] / "studies" / "data" / "references.json"
PRESET_DEFAULTS = {k: getattr(MeshConfig(), k) for k in sizing.PRESET_KEYS}


def _keys(config) -> dict:
    return {k: getattr(config.mesh, k) for k in sizing.PRESET_KEYS}


def test_auto_keeps_the_draft_mesh_of_the_wedge():
    """The default wedge (7 um fillet) keeps the mesh it had before "auto" (10 el/r, no band):
    the pinned runs and every stored wedge figure stay valid."""
    c = load_config(None, [])
    assert c.mesh.fidelity == "auto" and _keys(c) == PRESET_DEFAULTS
    assert sizing.auto_mesh(c)[0] == "draft"


@pytest.mark.parametrize("sets, name, band, core", [
    (["geometry.cell=axisym"], "standard", 2, 0),
    (["geometry.cell=axisym", "geometry.rim_fillet=0"], "standard", 2, 0),
    (["geometry.cell=axisym", "geometry.rim_fillet=0.0035"], "standard-core", 2, 3),
    (["geometry.rim_fillet=0.0035"], "standard-core", 2, 3),
    (["geometry.cell=triangle", "geometry.rim_fillet=0.002"], "standard-core", 2, 3),
    (["geometry.cell=periodic"], "draft", 0, 0),
    (["geometry.rim_fillet=0"], "draft", 0, 0),
])
def test_auto_follows_the_model_and_the_rim(sets, name, band, core):
    """The axisymmetric cell gets the standard band; every cell gets it with a core of 3
    fillets once its fillet is finer than the rim size r / 10; the keys round-trip through
    TOML as "auto"."""
    c = load_config(None, sets)
    assert sizing.auto_mesh(c)[0] == name
    assert (c.mesh.fidelity, c.mesh.rim_band_elements, c.mesh.rim_band_core) == ("auto", band, core)
    if band:
        assert (c.mesh.rim_band_inner, c.mesh.rim_band_outer) == sizing.FIDELITY_BAND_WIDTH
    assert Config.from_toml(c.to_toml()) == c


def test_auto_gives_way_to_the_users_mesh():
    """A mesh key given in --set / TOML (even at its default value) or set to another value in
    Python makes the mesh "custom"; the axisymmetric cell at 10 el/r then has no band."""
    given = load_config(None, ["geometry.cell=axisym", "mesh.elements_per_radius=10"])
    assert (given.mesh.fidelity, given.mesh.rim_band_elements) == ("custom", 0)
    python = Config(geometry=load_config(None, ["geometry.cell=axisym"]).geometry,
                    mesh=MeshConfig(elements_per_radius=6))
    assert (python.mesh.fidelity, python.mesh.elements_per_radius, python.mesh.rim_band_elements) == (
        "custom", 6, 0)
    explicit = load_config(None, ["geometry.cell=axisym", "mesh.fidelity=auto", "mesh.rim_band_elements=2"])
    assert explicit.mesh.fidelity == "auto"  # the automatic value itself may be repeated


def test_a_changed_config_resolves_its_mesh_afresh():
    """replace() of the cell or the rim re-resolves the default mesh: the axisymmetric cell's
    band does not follow the config to the wedge, and back."""
    axisym = load_config(None, ["geometry.cell=axisym"])
    wedge = axisym.replace(**{"geometry.cell": "wedge"})
    assert (wedge.mesh.fidelity, _keys(wedge)) == ("auto", PRESET_DEFAULTS)
    assert wedge.replace(**{"geometry.cell": "axisym"}) == axisym
    reference = load_config(None, ["geometry.cell=axisym", "mesh.fidelity=reference"])
    assert reference.replace(**{"geometry.cell": "wedge"}).mesh.rim_band_elements == 4


def test_probes_get_their_own_defaults():
    smooth = load_config(None, ["geometry.model=probe"])
    assert sizing.auto_mesh(smooth)[0] == "r/10"
    assert sizing.rim_size(smooth) == pytest.approx(smooth.geometry.pillar_radius / 10)
    finer = load_config(None, ["geometry.model=probe", "mesh.elements_in_cohesive_zone=4"])
    assert sizing.measured_row(finer).mesh == "l/4"
    pillars = load_config(None, ["geometry.model=probe", "geometry.probe_symmetry=sector",
                                 "geometry.surface=pillars"])
    assert sizing.rim_size(pillars) == pytest.approx(pillars.geometry.pillar_radius / 10)
    assert sizing.auto_mesh(pillars)[0] == "standard"  # the cells' standard band at its rims
    assert (pillars.mesh.rim_band_elements, pillars.mesh.rim_band_inner) == (2, 0.75)
    own = load_config(None, ["geometry.model=probe", "geometry.probe_symmetry=sector",
                             "geometry.surface=pillars", "mesh.elements_per_radius=10"])
    assert (own.mesh.rim_band_elements, sizing.measured_row(own).mesh) == (0, "r/10")


def test_the_warning_names_what_is_unmeasured():
    """Outside every measured row a run is told so in one line that names the setting and
    points to --error-estimate; the nominal default is inside a row, with its error."""
    text, known = sizing.accuracy(load_config(None, ["geometry.spacing=0.128"]))
    assert not known and "geometry.spacing = 0.128" in text and "--error-estimate" in text
    text, known = sizing.accuracy(load_config(None, ["geometry.rim_fillet=0.001"]))
    assert not known and "rim_fillet" in text and "\n" not in text
    text, known = sizing.accuracy(load_config(None, ["mesh.elements_per_radius=6"]))
    assert not known and "mesh custom" in text
    text, known = sizing.accuracy(load_config(None, []))
    assert known and "mesh error -0.62%" in text, text


def _references() -> dict:
    return json.loads(REFERENCES.read_text())


def test_row_references_are_the_stored_converged_answers():
    """The rows' converged references come from studies/data/references.json: the axisymmetric
    cell's fidelity reference (7 um) and fillet table (3.5, 2 um); the hexagonal cells' the
    wedge's fidelity reference (7 um), and at 3.5 and 2 um the axisymmetric value times the
    7 um ratio wedge / axisym with the bars added (value bar + value x ratio bar)."""
    refs = _references()
    fid, fillets = refs["fidelity_references"], refs["axisym_nominal_fillets"]["rows"]
    axisym = {0.007: (fid["axisym"]["value"] * 1e3, fid["axisym"]["error_bar"] * 1e3),
              0.0035: (fillets["3.5"]["value"], fillets["3.5"]["error_bar"]),
              0.002: (fillets["2"]["value"], fillets["2"]["error_bar"])}
    wedge = (fid["wedge"]["value"] * 1e3, fid["wedge"]["error_bar"] * 1e3)
    ratio = wedge[0] / axisym[0.007][0]
    ratio_bar = wedge[1] / wedge[0] + axisym[0.007][1] / axisym[0.007][0]
    for row in sizing.MEASURED:
        if row.reference is None:
            assert row.error is None and "not" in (row.note or "not known"), row
            continue
        if row.model.startswith("probe"):  # the smooth probes' own family (a quarter is an axisym)
            probe = refs["default_meshes"]["references"][row.model.replace("quarter", "axisym")]
            assert (row.reference, row.reference_bar) == (probe["value"], probe["error_bar"]), row
            continue
        value, bar = axisym[row.rim_fillet]
        if row.model != "axisym" and row.rim_fillet == 0.007:
            value, bar = wedge
        elif row.model != "axisym":
            value, bar = value * ratio, bar + value * ratio_bar
        assert row.reference == pytest.approx(value, abs=5e-6), row
        assert bar - 5e-6 <= row.reference_bar <= bar + 1e-5, row  # rounded up


def test_measured_rows_agree_with_the_stored_record():
    """studies/data/references.json (``default_meshes``) records the rows as measured; the
    library's table (what the warning reads) is that record."""
    stored = {(r["model"], r["rim_fillet"], r["mesh"]): r for r in _references()["default_meshes"]["rows"]}
    assert len(stored) == len(sizing.MEASURED)
    for row in sizing.MEASURED:
        entry = stored[(row.model, row.rim_fillet, row.mesh)]
        assert (entry["pull_off"], entry["dofs"], entry["reference"]) == (row.pull_off, row.dofs, row.reference)


DEFAULT_ROWS = [r for r in sizing.MEASURED
                if sizing.auto_mesh(load_config(None, sizing.row_settings(r)))[0] == r.mesh]


def test_every_model_and_rim_has_its_default_row():
    """README's rows: the four cells at 7 um, the wedge and the axisymmetric cell at 3.5 and 2 um
    and sharp, the three probes."""
    names = {(r.model, r.rim_fillet) for r in DEFAULT_ROWS}
    assert names >= {(c, 0.007) for c in ("wedge", "triangle", "periodic", "axisym")}
    assert names >= {(c, f) for c in ("wedge", "axisym") for f in (0.0035, 0.002, 0.0)}
    assert names >= {("probe-axisym", None), ("probe-quarter", None), ("probe-sector", 0.007)}


@pytest.mark.parametrize("row", DEFAULT_ROWS, ids=lambda r: f"{r.model}-{r.rim_fillet}-{r.mesh}")
def test_the_default_mesh_of_each_row_is_within_one_percent(row):
    """The default mesh of each model and rim has a stored error within 1% of the converged
    answer (plus that answer's error bar), or its row says why not (README "Default meshes")."""
    if row.error is None:
        assert "not within 1%" in row.note, row
    else:
        assert abs(row.error) <= 0.01 + row.reference_bar / row.reference, row


@pytest.mark.parametrize("row", DEFAULT_ROWS, ids=lambda r: f"{r.model}-{r.rim_fillet}-{r.mesh}")
def test_every_default_row_is_found_by_its_config(row):
    """A run of the row's model and rim at its default mesh is inside that row (the warning
    reads it): a known error, or the row's reason it is not known."""
    config = load_config(None, sizing.row_settings(row))
    assert sizing.measured_row(config) == row
    text, known = sizing.accuracy(config)
    assert known == (row.error is not None) and "\n" not in text


@pytest.mark.slow
@pytest.mark.parametrize("row", [r for r in DEFAULT_ROWS if r.model == "axisym"],
                         ids=lambda r: f"axisym-{r.rim_fillet}")
def test_the_cheap_rows_are_measured_again(row):
    """Each axisymmetric row's default run, again (a few seconds each): its pull-off the stored
    one to 0.05% (threads change the round-off), its DOFs the stored ones."""
    from ngrve.simulate import simulate

    sim = simulate(load_config(None, sizing.row_settings(row) + ["output.snapshot_every=0"]), output="")
    assert sim.dofs == row.dofs
    assert 1e3 * sim.result.pull_off_force == pytest.approx(row.pull_off, rel=5e-4)
