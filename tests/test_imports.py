"""The pure modules import without Netgen or NGSolve (issue 15): reading a config, the lattice
geometry, the boundary-name contract and the analytic references must not pay for (or need)
the finite-element stack. Each check runs in a fresh interpreter, so that nothing imported by
the test session hides an eager import."""

import subprocess
import sys

import pytest

PURE = ("ngrve.config", "geometry.lattice")
HOMES = ("ngrve.lengths", "ngrve.reference", "geometry.probe", "geometry.names")  # the one homes of shared formulas


def _loaded_heavy(modules: tuple[str, ...]) -> list[str]:
    code = (f"import sys\nimport {', '.join(modules)}\n"
            "print(' '.join(m for m in ('netgen', 'ngsolve') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return done.stdout.split()


def test_config_and_lattice_load_neither_netgen_nor_ngsolve():
    assert _loaded_heavy(PURE) == []


def test_formula_homes_load_neither_netgen_nor_ngsolve():
    assert _loaded_heavy(HOMES) == []


def test_version_has_one_home_and_no_cycle():
    """The version lives in ngrve._version (a leaf): the history writer takes it from there,
    not from the package that lazily imports the writer (the former ngrve <-> ngrve.io cycle),
    and the installed metadata agrees."""
    import ast
    import importlib.metadata
    import pathlib

    import ngrve
    from ngrve._version import __version__

    root = pathlib.Path(ngrve.__file__).parent
    for path in root.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and any(a.name == "__version__" for a in node.names):
                assert node.module in ("_version", "ngrve._version"), (path, node.module)
    assert ngrve.__version__ == __version__ == importlib.metadata.version("ngrve")
