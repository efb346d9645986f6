"""The ``ngrve`` command line: bad input is one line naming the key, exit 2, no traceback, no
meshing; ``ngrve mesh`` builds and writes a mesh."""

import subprocess
import sys

import pytest


def ngrve(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "ngrve", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


BAD_INPUT = [
    (["--set", "geometry.colour=red"], "geometry.colour", "allowed"),
    (["--set", "foo.bar=1"], "foo", "allowed"),
    (["--set", "geometry.pillar_radius=abc"], "geometry.pillar_radius", "> 0"),
    (["--set", "mesh.order=true"], "mesh.order", ">= 2"),
    (["--set", "geometry.pillar_height=-0.07"], "geometry.pillar_height", ">= 0"),
    (["--set", "geometry.spacing=0.128", "--set", "geometry.spacing_is=pitch"], "geometry.spacing",
     "2 x pillar_radius"),
    (["--set", "geometry.substrate_thickness=0.05"], "geometry.substrate_thickness",
     "pillar_height"),
    (["--set", "cohesive.preset=none", "--set", "cohesive.stiffness=0.01"], "cohesive.stiffness",
     "must exceed strength**2/(2*work)"),
    (["--set", "cohesive.preset=czm9"], "cohesive.preset", "czm1"),
    (["--set", "cohesive.strength=0.02"], "cohesive.strength", "preset"),
    (["--set", "geometry.cell=hexagon"], "geometry.cell", "wedge"),
    (["--set", "nonsense"], "--set", "table.key=value"),
]


@pytest.mark.parametrize("command", ["mesh", "run"])
@pytest.mark.parametrize("args, key, allowed", BAD_INPUT)
def test_bad_input_is_one_line(tmp_path, command, args, key, allowed):
    out = tmp_path / "out.h5"
    result = ngrve(command, *args, *(["-o", str(out)] if command == "run" else []))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(f"ngrve: error: {key}")
    assert allowed in lines[0]
    assert "Traceback" not in result.stderr
    assert result.stdout == ""  # failed before any meshing
    assert not out.exists()


def test_bad_config_file(tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[geometry\ncell = 'wedge'\n")
    result = ngrve("mesh", str(cfg))
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
    assert str(cfg) in result.stderr
    missing = ngrve("mesh", str(tmp_path / "missing.toml"))
    assert missing.returncode == 2 and "missing.toml" in missing.stderr


def test_mesh_command_writes_vtu(tmp_path):
    cfg = tmp_path / "c.toml"
    cfg.write_text('[geometry]\ncell = "triangle"\n[mesh]\nelements_per_radius = 6\n')
    result = ngrve("mesh", str(cfg), "-o", str(tmp_path / "m.vtu"))
    assert result.returncode == 0, result.stderr
    assert "lattice/triangle" in result.stdout
    assert (tmp_path / "m.vtu").stat().st_size > 1000
    along = [line for line in result.stdout.splitlines() if line.startswith("along pillar radius")]
    assert 0.85 * 6 <= float(along[0].split()[-2]) <= 1.2 * 6


def test_help_lists_commands():
    result = ngrve("--help")
    assert result.returncode == 0
    assert "mesh" in result.stdout and "run" in result.stdout


def test_error_estimate_refuses_a_coarser_level_that_is_no_mesh(tmp_path):
    """A rim band of n = 1 halved (n = 0.5) would be coarser than the rim size: refused in one
    line naming --error-estimate, before any meshing."""
    out = tmp_path / "out.h5"
    result = ngrve("run", "--error-estimate", "--set", "geometry.cell=axisym", "--set",
                   "mesh.rim_band_elements=1", "-o", str(out))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ngrve: error: --error-estimate"), result.stderr
    assert "mesh.rim_band_elements = 0.5" in lines[0]
    assert result.stdout == "" and not out.exists()


def test_error_estimate_runs_the_coarser_level(tmp_path):
    """Axisymmetric nominal cell at 6 el/r (about 15 s with its 3 el/r partner): the coarse run
    has half the elements along the radius, its history lies beside the run's, and the run's
    summary holds |F_6 - F_3| and the coarse pull-off, which is the coarse file's own."""
    from ngrve.io.results import open_history

    out = tmp_path / "fine.h5"
    result = ngrve("run", "--error-estimate", "--set", "geometry.cell=axisym", "--set",
                   "mesh.elements_per_radius=6", "--set", "solver.threads=1", "-o", str(out))
    assert result.returncode == 0, result.stderr
    assert "mesh error estimate" in result.stdout
    fine, coarse = open_history(out), open_history(tmp_path / "fine-coarse.h5")
    assert coarse.complete and coarse.config.mesh.elements_per_radius == 3
    s = fine.summary
    assert s["coarse_pull_off_force"] == coarse.pull_off_force
    assert s["mesh_error_estimate"] == abs(fine.pull_off_force - coarse.pull_off_force)
    assert s["mesh_error_estimate_level"] == "mesh.elements_per_radius"
    assert 0 < s["mesh_error_estimate"] < 0.1 * fine.pull_off_force


def test_config_prints_a_file_to_start_from(tmp_path):
    """`ngrve config` prints every key with its unit and range (or choices); the file loads
    back to the same config; the keys mesh.fidelity sets are comments, so that an edited cell
    gets its own default mesh."""
    from ngrve.config import load_config

    result = ngrve("config", "--set", "geometry.cell=axisym")
    assert result.returncode == 0, result.stderr
    text = result.stdout
    assert "pillar_radius = 0.07  # > 0 mm" in text
    assert 'cell = "axisym"  # one of "wedge", "triangle", "periodic", "axisym"' in text
    assert '# rim_band_elements = 2.0  # >= 0; set by mesh.fidelity = "auto"' in text
    path = tmp_path / "my.toml"
    path.write_text(text)
    assert load_config(path) == load_config(None, ["geometry.cell=axisym"])
    path.write_text(text.replace('cell = "axisym"', 'cell = "wedge"'))
    assert load_config(path) == load_config(None, [])
    bad = ngrve("config", "--set", "geometry.pillar_radius=-1")
    assert bad.returncode == 2 and "geometry.pillar_radius" in bad.stderr
