"""``ngrve design map | solve | page`` on the 8-point fast map (pvc and bowel, r = 0.07 mm,
h/r 0.5 and 1, Table 2's two smaller gaps), and their bad input: one line naming the option,
exit 2, before any run."""

import json
import math
import subprocess
import sys

import pytest

pytestmark = pytest.mark.xdist_group("design-runs")


def ngrve(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "ngrve", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=600)


@pytest.fixture(scope="module")
def fast_map(tmp_path_factory):
    folder = tmp_path_factory.mktemp("design") / "map"
    done = ngrve("design", "map", "--fast", "--workers", "1", "-o", str(folder))
    assert done.returncode == 0, done.stderr[-2000:]
    return folder, done.stdout


def test_map_writes_every_point(fast_map):
    folder, stdout = fast_map
    points = json.loads((folder / "map.json").read_text())["points"]
    assert len(points) == 8 and "8 points" in stdout
    for p in points:
        assert p["ok"] and not p["pull_off_lower_bound"], p
        # the preload is held at the paper's share of E*: the contact fraction at the preload is
        # a property of the geometry, nearly the same on both tissues (finite strain differs)
        assert 0.05 < p["contact_fraction"] < 0.6 and p["backing_fraction"] == 0.0
        assert p["stretch_preload"] > 1 and p["stretch_peak"] > 1 and p["mises_peak"] > 0
        assert p["work_of_separation"] > 0
    by = {(p["tissue"], round(p["h_over_r"], 3), round(p["s_over_r"], 3)): p for p in points}
    nominal = by[("pvc", 1.0, round(0.256 / 0.07, 3))]
    # the nominal point is the paper's nominal cell (axisym, standard): 0.18571 mN per pillar
    assert nominal["pull_off_stress"] * math.sqrt(3) / 2 * 0.396**2 == pytest.approx(1.8571e-4, rel=2e-3)
    # closer pillars: more pillars per area, higher pull-off stress (the paper's Fig. 8c)
    assert by[("pvc", 1.0, round(0.128 / 0.07, 3))]["pull_off_stress"] > nominal["pull_off_stress"]


def test_map_resumes_without_rerunning(fast_map):
    folder, _ = fast_map
    before = {f.name: f.stat().st_mtime for f in (folder / "cases").glob("case-*.h5")}
    done = ngrve("design", "map", "--fast", "--workers", "1", "-o", str(folder))
    assert done.returncode == 0, done.stderr[-1000:]
    after = {f.name: f.stat().st_mtime for f in (folder / "cases").glob("case-*.h5")}
    assert before == after and len(after) == 8


def test_solve_prints_a_table_to_copy(fast_map):
    folder, _ = fast_map
    done = ngrve("design", "solve", "--map", str(folder), "--tissue", "pvc", "--no-verify")
    assert done.returncode == 0, done.stderr[-1000:]
    out = done.stdout
    assert "pillar_radius" in out and "geometry.spacing = " in out and 'material.tissue = "pvc"' in out
    # max adhesion on this map: the smaller gap (more pillars per area)
    gap = float(out.split("geometry.spacing = ")[1].split()[0])
    assert gap < 0.2


def test_page_is_written(fast_map, tmp_path):
    folder, _ = fast_map
    page = tmp_path / "design.html"
    done = ngrve("design", "page", "--map", str(folder), "-o", str(page))
    assert done.returncode == 0, done.stderr[-1000:]
    text = page.read_text()
    assert 'id="design-map"' in text and "<script src" not in text


@pytest.mark.parametrize("args, key", [
    (["solve", "--tissue", "liver"], "--tissue"),
    (["solve", "--tissue", "pvc", "--max-strain", "1e-4"], "--max-strain"),
    (["solve", "--tissue", "pvc", "--objective", "fun"], "--objective"),
    (["solve", "--E", "3.0"], "--E"),
    (["solve", "--tissue", "pvc", "--r", "0.01", "0.2"], "--r"),
])
def test_solve_bad_input(fast_map, args, key):
    folder, _ = fast_map
    done = ngrve("design", *args, "--map", str(folder), "--no-verify")
    assert done.returncode == 2, done.stderr
    assert done.stderr.startswith(f"ngrve: error: {key}") and "Traceback" not in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


def test_map_bad_input(tmp_path):
    done = ngrve("design", "map", "--tissues", "pvc,liver", "-o", str(tmp_path / "m"))
    assert done.returncode == 2 and done.stderr.startswith("ngrve: error: tissues: unknown tissue 'liver'")
    assert not (tmp_path / "m" / "cases").exists()
    done = ngrve("design", "page", "--map", str(tmp_path / "nothing"), "-o", str(tmp_path / "p.html"))
    assert done.returncode == 2 and "--map" in done.stderr
