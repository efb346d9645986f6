"""`ngrve sweep`: study files crossed and zipped, validated before any run; one history file per
case and an index; finished cases skipped, a killed one resumed, a failing one recorded."""

import csv
import signal
import shutil
import subprocess
import sys
import time

import h5py
import pytest

from ngrve.errors import ConfigError
from ngrve.io.results import open_history
from ngrve.sweep import load_study, sweep

BASE = """
[base.geometry]
cell = "axisym"
[base.mesh]
elements_per_radius = 6
[base.solver]
threads = 1
"""


def _study(tmp_path, text):
    path = tmp_path / "study.toml"
    path.write_text(BASE + text)
    return path


def test_product_and_zip(tmp_path):
    study = _study(tmp_path, """
[vary]
"geometry.spacing" = [0.128, 0.256, 0.512]
"geometry.pillar_height" = [0.035, 0.070]
[zip]
"cohesive.preset" = ["czm3", "czm4"]
"loading.preload" = [1.2e-4, 1.0e-4]
""")
    cases = load_study(study, tmp_path / "out")
    assert len(cases) == 3 * 2 * 2
    assert {(c.values["cohesive.preset"], c.values["loading.preload"]) for c in cases} == {
        ("czm3", 1.2e-4), ("czm4", 1.0e-4)}
    assert len({c.path for c in cases}) == 12


@pytest.mark.parametrize("text, key", [
    ('[vary]\n"geometry.colour" = [1, 2]\n', "geometry.colour"),
    ('[vary]\n"geometry.spacing" = [0.256, -1.0]\n', "geometry.spacing"),
    ('[zip]\n"cohesive.preset" = ["czm3"]\n"loading.preload" = [1e-4, 2e-4]\n', "zip"),
    ('[vary]\n"geometry.spacing" = 0.256\n', "vary.geometry.spacing"),
    ('[sweep]\nworkers = 2\n', "sweep"),
])
def test_bad_study_is_refused_before_running(tmp_path, text, key):
    with pytest.raises(ConfigError) as info:
        load_study(_study(tmp_path, text), tmp_path / "out")
    assert info.value.key == key
    result = subprocess.run([sys.executable, "-m", "ngrve", "sweep", str(tmp_path / "study.toml"),
                             "-o", str(tmp_path / "out")], capture_output=True, text=True)
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
    assert not list((tmp_path / "out").glob("*.h5")) if (tmp_path / "out").exists() else True


def test_sweep_skips_resumes_and_records_failures(tmp_path):
    study = _study(tmp_path, """
[zip]
"geometry.spacing" = [0.128, 0.256, 0.256]
"mesh.build" = ["netgen", "netgen", "wedge_images"]
""")
    out = tmp_path / "out"
    # case 2 is killed mid-run before the sweep starts: the sweep must resume it
    cases = load_study(study, out)
    out.mkdir()
    own = tmp_path / "case2.toml"  # the case's own config (the sweep refuses another one's file)
    own.write_text(cases[1].config_toml)
    proc = subprocess.Popen([sys.executable, "-m", "ngrve", "run", str(own)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    part = cases[1].path + ".part"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
        try:
            with h5py.File(part, "r", locking=False) as f:
                if f["history/displacement"].shape[0] >= 30:
                    proc.send_signal(signal.SIGKILL)
                    break
        except (OSError, KeyError):
            continue
    proc.wait()
    assert open_history(cases[1].path).complete is False

    rows = sweep(study, out, workers=1)
    status = {r["case"]: r["status"] for r in rows}
    assert status == {1: "done", 2: "resumed", 3: "failed"}
    assert "mesh.build" in rows[2]["reason"]
    with open(out / "index.csv") as f:
        index = list(csv.DictReader(f))
    assert [r["status"] for r in index] == ["done", "resumed", "failed"]
    assert float(index[0]["pull_off_force"]) > 0 and index[0]["reason"] == "separated"

    (tmp_path / "uninterrupted").mkdir()
    fresh = sweep(_study(tmp_path / "uninterrupted", """
[zip]
"geometry.spacing" = [0.256]
"output.snapshot_every" = [5]
"""), tmp_path / "fresh", workers=1)
    assert fresh[0]["pull_off_force"] == pytest.approx(rows[1]["pull_off_force"], rel=1e-3)

    again = sweep(study, out, workers=1)
    assert [r["status"] for r in again] == ["skipped", "skipped", "failed"]


def test_sweep_on_a_dask_local_cluster(tmp_path):
    """The Dask path (a LocalCluster of one process with one thread) gives the pull-off of the
    process pool for every case, the same statuses and index, and skips finished cases on a
    rerun, through the same client and through ``ngrve sweep --dask local``."""
    pytest.importorskip("distributed")
    from ngrve.sweep import dask_client

    study = _study(tmp_path, """
[zip]
"geometry.spacing" = [0.128, 0.256, 0.256]
"mesh.build" = ["netgen", "netgen", "wedge_images"]
""")
    rows = []
    with dask_client("local", workers=1, threads=1) as client:
        dask_rows = sweep(study, tmp_path / "dask", executor=client, progress=rows.append)
        again = sweep(study, tmp_path / "dask", executor=client)  # same tasks: not taken from a cache
    assert [r["case"] for r in rows] == [1, 2, 3]  # progress in case order, as with the pool
    assert [r["status"] for r in dask_rows] == ["done", "done", "failed"]
    assert "mesh.build" in dask_rows[2]["reason"]
    assert [r["status"] for r in again] == ["skipped", "skipped", "failed"]

    pool_rows = sweep(study, tmp_path / "pool", workers=1)
    assert [r["status"] for r in pool_rows] == ["done", "done", "failed"]
    for d, p in zip(dask_rows[:2], pool_rows[:2]):
        assert d["pull_off_force"] > 0
        assert d["pull_off_force"] == pytest.approx(p["pull_off_force"], rel=1e-9)

    result = subprocess.run([sys.executable, "-m", "ngrve", "sweep", str(study), "-o", str(tmp_path / "dask"),
                             "--dask", "local", "--workers", "1"], capture_output=True, text=True)
    assert result.returncode == 1, result.stderr  # the failed case
    assert result.stdout.count("skipped") == 2
    with open(tmp_path / "dask" / "index.csv") as f:
        index = list(csv.DictReader(f))
    assert [r["status"] for r in index] == ["skipped", "skipped", "failed"]
    assert [float(r["pull_off_force"]) for r in index[:2]] == [r["pull_off_force"] for r in dask_rows[:2]]


def test_dask_option_refused_before_running(tmp_path, monkeypatch):
    from ngrve.sweep import dask_client

    study = _study(tmp_path, '[vary]\n"geometry.spacing" = [0.256]\n')
    result = subprocess.run([sys.executable, "-m", "ngrve", "sweep", str(study), "-o", str(tmp_path / "out"),
                             "--dask", "tcp://nowhere"], capture_output=True, text=True)
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1
    assert "--dask" in result.stderr and not (tmp_path / "out").exists()
    monkeypatch.setitem(sys.modules, "distributed", None)  # not installed
    with pytest.raises(ConfigError, match=r'--dask: needs distributed \(pip install "ngrve\[cluster\]"\)'):
        with dask_client("local"):
            pass


def test_changed_study_refuses_stale_files(tmp_path):
    """A case file left by another config in the folder is not skipped as finished: the case
    fails with a reason that says so, and the file is kept."""
    folder = tmp_path / "out"
    first = sweep(_study(tmp_path, '[vary]\n"geometry.spacing" = [0.256]\n'), folder, workers=1)
    assert first[0]["status"] == "done"
    rows = sweep(_study(tmp_path, '[vary]\n"geometry.spacing" = [0.128]\n'), folder, workers=1)
    assert rows[0]["status"] == "failed" and "another config" in rows[0]["reason"]
    assert (folder / first[0]["file"]).exists()
    # the same study in a copied folder: its run is recognised (only the file name differs)
    shutil.copytree(folder, tmp_path / "moved")
    again = sweep(_study(tmp_path, '[vary]\n"geometry.spacing" = [0.256]\n'), tmp_path / "moved", workers=1)
    assert again[0]["status"] == "skipped"
    assert again[0]["pull_off_force"] == first[0]["pull_off_force"]


def test_only_selected_cases_run(tmp_path):
    """``only`` runs the cases named; the index lists the others, finished ("skipped", with
    their figures) or "not run"; a case number the study has not is refused before any run."""
    study = _study(tmp_path, '[vary]\n"geometry.spacing" = [0.256, 0.512]\n')
    folder = tmp_path / "out"
    with pytest.raises(ConfigError, match="only: no case 3"):
        sweep(study, folder, workers=1, only={3})
    first = sweep(study, folder, workers=1, only={2})
    assert [r["status"] for r in first] == ["not run", "done"]
    assert not (folder / "case-001.h5").exists()
    second = sweep(study, folder, workers=1, only={1})
    assert [r["status"] for r in second] == ["done", "skipped"]
    assert second[1]["pull_off_force"] == first[1]["pull_off_force"]
    with open(folder / "index.csv") as f:
        assert [r["status"] for r in csv.DictReader(f)] == ["done", "skipped"]
