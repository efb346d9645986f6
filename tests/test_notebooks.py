"""The notebooks under studies/notebooks run headless (nbclient) in their fast mode, in order
(tour, design, post-processing; the last reads the files of the first two), and print what
they promise; their paired .ipynb files hold the same cells as the percent-format .py files."""

import os
import re
import time
from pathlib import Path

import pytest

# on one test worker, in file order: its tests share the executed notebooks, a module fixture (tests/conftest.py)
pytestmark = pytest.mark.xdist_group("notebooks")

jupytext = pytest.importorskip("jupytext")
nbclient = pytest.importorskip("nbclient")

FOLDER = Path(__file__).parent.parent / "studies" / "notebooks"
ORDER = ("tour", "design", "postprocessing")


def _text(nb) -> str:
    out = []
    for cell in nb.cells:
        for o in cell.get("outputs", []):
            out.append(o.get("text", ""))
            out.append(str(o.get("data", {}).get("text/plain", "")))
    return "\n".join(out)


@pytest.fixture(scope="module")
def executed(tmp_path_factory):
    folder = tmp_path_factory.mktemp("notebooks")
    os.environ["NGRVE_FAST"] = "1"
    results, seconds = {}, {}
    try:
        for name in ORDER:
            nb = jupytext.read(FOLDER / f"{name}.py")
            start = time.perf_counter()
            nbclient.NotebookClient(nb, timeout=900, kernel_name="python3",
                                    resources={"metadata": {"path": str(folder)}}).execute()
            seconds[name] = time.perf_counter() - start
            results[name] = _text(nb)
    finally:
        os.environ.pop("NGRVE_FAST", None)
    print("notebook seconds:", {k: round(v, 1) for k, v in seconds.items()})
    return folder, results


def test_tour(executed):
    folder, out = executed
    found = re.search(r"pull-off force ([0-9.]+) mN per pillar", out["tour"])
    assert found, out["tour"][-2000:]
    assert 0.15 < float(found.group(1)) < 0.25  # nominal cell at a coarse mesh
    assert "separated" in out["tour"]
    assert re.search(r"(\d+) frames", out["tour"])
    assert (folder / "tour.h5").exists()


def test_design(executed):
    folder, out = executed
    lines = re.findall(r"gap ([0-9.]+) mm: pull-off ([0-9.]+) mN per pillar", out["design"])
    assert [g for g, _ in lines] == ["0.128", "0.256", "0.512"]
    assert all(0.05 < float(f) < 0.3 for _, f in lines)
    heights = re.findall(r"height ([0-9.]+) mm: pull-off ([0-9.]+) mN per pillar", out["design"])
    assert [h for h, _ in heights] == ["0.035", "0.070", "0.140"]
    assert len(list(folder.glob("design-*.h5"))) == 6


def test_postprocessing(executed):
    folder, out = executed
    assert out["postprocessing"].count("complete=True") == 7
    found = re.search(r"energy not accounted for at the end (\S+) N mm", out["postprocessing"])
    assert found
    assert (folder / "peak.vtu").exists()


@pytest.mark.parametrize("name", ORDER)
def test_pairs_in_sync(name):
    py = jupytext.read(FOLDER / f"{name}.py")
    ipynb = jupytext.read(FOLDER / f"{name}.ipynb")
    assert [c.source for c in py.cells] == [c.source for c in ipynb.cells]
