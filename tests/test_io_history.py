"""HDF5 histories (issue 4): schema round trip, xarray, crash safety under SIGKILL and resume,
post-processing from the file alone, clear errors for bad files and unwritable outputs.

The run is the nominal configuration on the axisymmetric cell at 8 elements along the radius
(about 6 s, one thread), which reaches separation; snapshots every 5 steps.
"""

import errno
import os
import shutil
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from ngrve.config import load_config
from ngrve.errors import NgrveError
from ngrve.io.history import SCHEMA, UNITS
from ngrve.solve.protocol import StepRecord
from ngrve.io.results import HistoryFileError, open_history
from ngrve.simulate import simulate

# on one test worker, in file order: its tests share one run, a module fixture (tests/conftest.py)
pytestmark = pytest.mark.xdist_group("io_history")

# one thread: assembly sums in a fixed order, so a resumed run retraces the uninterrupted one
# (with two, round-off differences can send the serrated detachment path along another branch,
# which moves the pull-off of this coarse mesh by up to 0.3%)
# the whole path (solver.snap_back = "follow"): ngrve upscale needs it
FAST = ["geometry.cell=axisym", "mesh.elements_per_radius=8", "output.snapshot_every=5",
        "solver.threads=1", "solver.snap_back=follow"]


def ngrve(*args, cwd=None, timeout=300):
    return subprocess.run([sys.executable, "-m", "ngrve", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    path = tmp_path_factory.mktemp("history") / "run.h5"
    sim = simulate(load_config(None, FAST + [f"output.file={path}"]))
    assert sim.result.completed, sim.result.reason
    return path, sim


def test_round_trip(run):
    path, sim = run
    assert path.exists() and not (path.parent / (path.name + ".part")).exists()
    h = open_history(path)
    assert h.schema == SCHEMA and h.complete
    assert h.config == sim.config
    for name in StepRecord.__annotations__:
        stored = h.history[name]
        expected = np.array([getattr(r, name) for r in sim.result.history])
        if stored.dtype.kind in "fi":
            np.testing.assert_array_equal(stored, expected.astype(stored.dtype))
        else:
            assert list(stored) == list(expected)
    assert h.summary["pull_off_force"] == sim.result.pull_off_force
    assert h.summary["apparent_pull_off_stress"] == pytest.approx(sim.apparent_pull_off_stress)
    assert h.summary["reason"] == "separated"
    assert h.attrs["linear_solves"] == "direct"  # solver.linear = "auto" below 10000 DOFs
    for key in ("ngrve_version", "ngsolve_version", "netgen_version", "host", "command_line",
                "created", "git_commit"):
        assert key in h.attrs
    with h5py.File(path, "r") as f:
        for group in ("history", "summary"):
            for name, ds in f[group].items():
                assert "units" in ds.attrs or name == "reason", (group, name)
                assert UNITS.get(name, "") == ds.attrs.get("units", ""), (group, name)


def test_snapshots_and_deformed_state(run, tmp_path):
    path, sim = run
    h = open_history(path)
    labels = {label: s.step for s in h.snapshots for label in s.labels}
    assert labels["first_contact"] == 0
    assert labels["last"] == sim.result.steps - 1
    assert labels["peak"] == int(np.argmax(h.history["force"]))
    assert h.history["phase"][labels["max_compression"]] == "compress"
    assert h.history["phase"][labels["max_compression"] + 1] == "retract"
    assert all(s.step % 5 == 0 or set(s.labels) - {"every"} for s in h.snapshots)

    state = h.deformed("peak")
    assert state.mesh.nv == sim.model.mesh.nv
    # the grip face moved rigidly by the stored grip displacement; J = 1 on average
    top = max(v.point[1] for v in state.mesh.vertices)
    u_grip = state.displacement(state.mesh(0.05, top))
    assert u_grip[1] == pytest.approx(h.history["displacement"][labels["peak"]], rel=1e-9)
    import ngsolve as ng

    volume = ng.Integrate(ng.x * ng.CF(1), state.mesh)
    mean_J = ng.Integrate(ng.x * state.J, state.mesh) / volume
    assert mean_J == pytest.approx(1.0, abs=1e-6)
    out = state.write_vtk(tmp_path / "peak.vtu")
    head = open(out, "rb").read()
    assert b'Name="displacement"' in head and b'Name="sigma_zz"' in head


def test_xarray_reads_history(run):
    xr = pytest.importorskip("xarray")
    pytest.importorskip("h5netcdf")
    path, sim = run
    ds = xr.open_dataset(path, engine="h5netcdf", group="history")
    assert ds.sizes["step"] == sim.result.steps
    assert ds["force"].attrs["units"] == "N"
    np.testing.assert_array_equal(ds["displacement"].values,
                                  [r.displacement for r in sim.result.history])
    ds.close()


def test_energy_balance_before_first_jump(run):
    """External work = elastic + interface + dissipated energy along the quasi-static path
    (trapezoidal work: within 0.5% of the work at the peak)."""
    _, sim = run
    h = sim.result.history
    first_jump = next((r.step for r in h if r.jump), len(h))
    peak = max(range(first_jump), key=lambda k: h[k].force)
    for r in h[:first_jump]:
        stored = r.elastic_energy + r.interface_energy + r.dissipated_energy
        assert abs(r.external_work - stored) < 5e-3 * h[peak].external_work, r


def test_lowest_point_of_the_substrate(run):
    """The substrate bulges down between the pillars under compression (incompressible: what
    the pillar pushes up goes round it), never through the backing plane z = -h, and is back at
    translated with the grip once separated (stress free: every point moved by d)."""
    _, sim = run
    h = sim.result.history
    low = np.array([r.lowest_z for r in h])
    height = sim.config.geometry.pillar_height
    assert np.all(np.isfinite(low))
    k = min(range(len(h)), key=lambda i: h[i].force)  # the largest compression
    assert -height < low[k] < -1e-4
    assert low.min() > -height
    assert low[-1] == pytest.approx(h[-1].displacement, abs=1e-6)


def test_resume_adds_a_later_column(run, tmp_path):
    """An unfinished file written before a history column existed (lowest_z, removed here)
    resumes: the column is added, NaN in the rows kept, measured in the steps run again."""
    from ngrve.simulate import resume

    path, sim = run
    part = tmp_path / "old.h5.part"
    shutil.copy(path, part)
    with h5py.File(part, "r+") as f:
        del f["history/lowest_z"]
        del f["summary"]
        f.attrs["complete"] = 0
        steps = sorted(int(k) for k in f["snapshots"])
        for k in steps[-2:]:  # the last snapshots lost: the tail is run again
            del f[f"snapshots/{k:04d}"]
    kept = steps[-3] + 1
    again = resume(tmp_path / "old.h5")
    assert again.result.completed
    low = open_history(tmp_path / "old.h5").history["lowest_z"]
    assert np.all(np.isnan(low[:kept])) and np.all(np.isfinite(low[kept:])) and len(low) > kept


def test_sigkill_mid_retract_then_resume(run, tmp_path):
    """SIGKILL during the retract branch leaves a .part file that h5py opens, with complete = 0
    and the rows of the steps done; --resume ends with the pull-off of the uninterrupted run
    (within 0.1%)."""
    _, sim = run
    out = tmp_path / "killed.h5"
    part = tmp_path / "killed.h5.part"
    args = [a for o in FAST for a in ("--set", o)]
    proc = subprocess.Popen([sys.executable, "-m", "ngrve", "run", *args, "-o", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    retract = 0
    deadline = time.time() + 240
    while time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
        try:
            with h5py.File(part, "r", locking=False) as f:
                retract = int(np.sum(f["history/phase"][()] == b"retract"))
        except (OSError, KeyError):
            continue
        if retract >= 10:
            proc.send_signal(signal.SIGKILL)
            break
    proc.wait()
    assert retract >= 10, "the run ended before it could be killed"
    assert part.exists() and not out.exists()
    with h5py.File(part, "r") as f:
        assert f.attrs["complete"] == 0
        rows = f["history/displacement"].shape[0]
        assert rows >= 10
        d = f["history/displacement"][()]
    reference = np.array([r.displacement for r in sim.result.history])
    np.testing.assert_allclose(d, reference[:rows], rtol=1e-9, atol=1e-12)
    h = open_history(out)  # finds the .part file
    assert not h.complete and h.steps == rows and "pull_off_force" not in h.summary
    kept = h.snapshots[-1].step + 1  # rows up to the last snapshot are kept by --resume

    result = ngrve("run", "--resume", str(out))
    assert result.returncode == 0, result.stderr
    assert out.exists() and not part.exists()
    resumed = open_history(out)
    assert resumed.complete and resumed.attrs["resumed"] == 1
    assert resumed.summary["pull_off_force"] == pytest.approx(sim.result.pull_off_force, rel=1e-3)
    np.testing.assert_array_equal(resumed.history["displacement"][:kept], d[:kept])
    assert resumed.history["step"].tolist() == list(range(resumed.steps))

    again = ngrve("run", "--resume", str(out))
    assert again.returncode == 1 and "finished run" in again.stderr
    assert len(again.stderr.strip().splitlines()) == 1


class _Interrupt(Exception):
    pass


def _interrupted_and_resumed(config, whole_sim, stop_at: int, out):
    """Run ``config`` into ``out`` until the step ``stop_at`` is accepted, resume it from its last
    snapshot, and check it against the uninterrupted simulation ``whole_sim``, to the last bit
    (also the state figures at the preload and the peak, taken from the snapshots before the
    restart)."""
    from ngrve.simulate import resume

    whole = whole_sim.result

    def stop(rec):
        if rec.step >= stop_at:
            raise _Interrupt

    with pytest.raises(_Interrupt):
        simulate(load_config(None, config), str(out), callback=stop)
    resumed = resume(out)
    again = resumed.result
    for key in ("tissue_stretch_preload", "tissue_mises_preload", "contact_area_preload",
                "tissue_stretch_peak", "tissue_mises_peak", "work_of_separation"):
        assert resumed.summary()[key] == whole_sim.summary()[key], key
    for name in ("displacement", "force", "newton_iterations", "factorizations", "step_size"):
        np.testing.assert_array_equal([getattr(r, name) for r in again.history],
                                      [getattr(r, name) for r in whole.history], err_msg=name)
    assert again.pull_off_force == whole.pull_off_force
    assert (again.steps, again.rejected_steps) == (whole.steps, whole.rejected_steps)


@pytest.mark.parametrize("stage", ["retract", "follow"])
def test_resume_continues_bit_identically(run, tmp_path, stage):
    """A run interrupted after a step of the given stage (displacement-controlled retraction, or
    path-following, whose constraint and kept tangent are checkpointed too) and resumed from its
    last snapshot gives the uninterrupted run's history to the last bit (one thread)."""
    _, sim = run
    h = sim.result.history
    peak = max(range(len(h)), key=lambda i: h[i].force)
    # retract: early in the retraction; follow: past the peak (path-following begins where the
    # retract branch softens, before the peak)
    stop_at = next(r.step for r in h if r.phase == "retract") + 3 if stage == "retract" else peak + 8
    _interrupted_and_resumed(FAST, sim, stop_at, tmp_path / "cut.h5")


def test_resume_with_krylov_solves_is_bit_identical(tmp_path):
    """With Krylov solves (solver.linear = "krylov") the preconditioner is the factorisation of
    an earlier tangent than the form's matrix: the checkpoint keeps that tangent's values, so a
    run interrupted on the path-following branch and resumed retraces the uninterrupted one to
    the last bit (one thread)."""
    config = FAST + ["solver.linear=krylov"]
    sim = simulate(load_config(None, config), "")
    whole = sim.result
    assert whole.completed, whole.reason
    h = whole.history
    _interrupted_and_resumed(config, sim, max(range(len(h)), key=lambda i: h[i].force) + 8,
                             tmp_path / "cut.h5")


def test_other_schema_is_refused(run, tmp_path):
    path, _ = run
    old = tmp_path / "old.h5"
    shutil.copy(path, old)
    with h5py.File(old, "r+") as f:
        f.attrs["schema"] = "ngrve-history/0.1"
    with pytest.raises(HistoryFileError, match=r"ngrve-history/0\.1.*reads 'ngrve-history/0\.2'"):
        open_history(old)
    result = ngrve("info", str(old))
    assert result.returncode == 1
    assert result.stderr.strip().splitlines() == [result.stderr.strip()]
    assert "schema" in result.stderr and "Traceback" not in result.stderr
    not_ours = tmp_path / "other.h5"
    with h5py.File(not_ours, "w") as f:
        f["x"] = 1
    with pytest.raises(HistoryFileError, match="no ngrve schema"):
        open_history(not_ours)


def test_info_plot_export_cli(run, tmp_path):
    path, sim = run
    copies = []
    for k in range(3):
        copies.append(tmp_path / f"run{k}.h5")
        shutil.copy(path, copies[-1])
    info = ngrve("info", *map(str, copies))
    assert info.returncode == 0, info.stderr
    lines = info.stdout.strip().splitlines()
    assert len(lines) == 4 and lines[0].startswith("file")
    assert f"{sim.result.pull_off_force * 1e3:.5g}" in lines[1] and "separated" in lines[1]
    fig = tmp_path / "curves.png"
    plot = ngrve("plot", *map(str, copies), "-o", str(fig))
    assert plot.returncode == 0, plot.stderr
    assert fig.stat().st_size > 10_000 and fig.read_bytes()[:4] == b"\x89PNG"
    vtu = tmp_path / "last.vtu"
    export = ngrve("export", str(path), "--step", "last", "-o", str(vtu))
    assert export.returncode == 0, export.stderr
    assert vtu.stat().st_size > 1000
    bad = ngrve("export", str(path), "--step", "3", "-o", str(vtu))
    assert bad.returncode == 1 and "no snapshot of step 3" in bad.stderr


def test_unwritable_output_is_one_line(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    result = ngrve("run", "--set", "geometry.cell=axisym", "-o", str(blocker / "run.h5"))
    assert result.returncode == 2
    assert result.stderr.strip().startswith("ngrve: error: output.file: cannot write")
    assert len(result.stderr.strip().splitlines()) == 1


def test_disk_full_stops_with_one_line(tmp_path, monkeypatch):
    """An ENOSPC from HDF5 while a row or a snapshot is flushed (the 13th flush: which of the two
    it is depends on the path's steps and peaks) stops the run with an OutputError that names
    output.file; the rows written before stay readable."""
    real_flush = h5py.File.flush
    calls = {"n": 0}

    def flush(self):
        calls["n"] += 1
        if calls["n"] > 12:
            raise OSError(errno.ENOSPC, "No space left on device")
        return real_flush(self)

    monkeypatch.setattr(h5py.File, "flush", flush)
    out = tmp_path / "full.h5"
    with pytest.raises(NgrveError, match="output.file: cannot write (step|snapshot) .*[Nn]o space left"):
        simulate(load_config(None, FAST + [f"output.file={out}"]))
    monkeypatch.setattr(h5py.File, "flush", real_flush)
    h = open_history(out)
    assert not h.complete and h.steps >= 5
    assert os.path.basename(h.path) == "full.h5.part"


def test_section_picture(run, tmp_path):
    """The Fig. 10-style section of the peak state is drawn from the file alone."""
    import matplotlib.image

    from ngrve.viz import plot_section

    path, _ = run
    png = plot_section(open_history(path).deformed("peak"), tmp_path / "section.png", window=0.2)
    img = matplotlib.image.imread(png)[..., :3]
    assert (img.max(axis=-1) - img.min(axis=-1) > 0.2).mean() > 0.05  # coloured field drawn


def test_periodic_snapshot_opens(tmp_path):
    """A state of the periodic cell (hexagonal, from wedge images, 3 el/r) reopens from its
    file alone: the rebuilt field is periodic (the displacement at a point of a side face
    periodic_k_minus equals that at its image on periodic_k_plus, to 1e-9 of the largest
    displacement; read through a non-periodic space, the identified DOFs would be off), and J
    averages to 1."""
    import ngsolve as ng

    from geometry.images import image_translations
    from geometry.names import periodic_side

    out = tmp_path / "periodic.h5"

    def stop(rec):
        if rec.step >= 1:
            raise _Interrupt

    config = load_config(None, ["geometry.cell=periodic", "mesh.build=wedge_images",
                                "mesh.elements_per_radius=3", "solver.threads=1"])
    with pytest.raises(_Interrupt):
        simulate(config, str(out), callback=stop)
    h = open_history(out)
    state = h.deformed("first_contact")
    mesh, u = state.mesh, state.displacement
    umax = float(np.max(np.abs(u.vec.FV().NumPy())))
    assert umax > 0
    pitch = config.geometry.pitch
    checked = 0
    for name, a in image_translations(pitch).items():
        k = name.split("_")[1]
        face = mesh.Boundaries(periodic_side(k, "minus"))
        points = {v for el in face.Elements() for v in el.vertices}
        for v in list(points)[:20]:
            x, y, z = mesh[v].point
            here = np.array(u(mesh(x, y, z)))
            there = np.array(u(mesh(x + a[0], y + a[1], z + a[2])))
            np.testing.assert_allclose(here, there, rtol=0, atol=1e-9 * umax)
            checked += 1
    assert checked >= 30
    J = ng.Integrate(state.J, mesh) / ng.Integrate(1, mesh)
    assert J == pytest.approx(1.0, abs=1e-6)


def test_profile_accounts_for_the_run(run):
    """The time split (profile/ in the file, RunResult.profile): every try of a phase is an
    accepted or a rejected step, the kinds of work add up to each phase's total, and the phases
    to the protocol's wall time."""
    path, sim = run
    h = open_history(path)
    profile = h.profile
    assert profile == sim.result.profile
    assert {"compress", "retract", "follow"} <= set(profile)
    assert sum(r["accepted"] for r in profile.values()) == sim.result.steps
    assert sum(r["tries"] for r in profile.values()) == sim.result.steps + sim.result.rejected_steps
    kinds = ("assemble", "factor", "solve", "krylov", "residual", "constraint", "interface", "other")
    for row in profile.values():
        assert sum(row[k] for k in kinds) == pytest.approx(row["total"], rel=1e-9, abs=1e-12)
        assert all(row[k] >= 0 for k in kinds[:-1])
    assert sum(r["total"] for r in profile.values()) == pytest.approx(sim.result.wall_time, rel=0.02)
    assert profile["follow"]["constraint"] > 0 and profile["compress"]["constraint"] == 0
    from ngrve.cli import profile_table

    table = profile_table(profile, sim.setup_seconds).splitlines()
    assert table[0] == "time split (s)" and table[-2].startswith("all") and table[-1].startswith("share")
    assert len(table) == len(profile) + 4


def test_upscale_cli(run, tmp_path):
    """``ngrve upscale CELL.h5 -o LAW.toml`` writes the homogenised law of the cell's run as a
    [cohesive] table that a probe config loads (the tables of ngrve.upscale, exactly); a run
    that did not finish is refused in one line."""
    from ngrve.upscale import law_of_run

    path, _ = run
    law_file = tmp_path / "law.toml"
    result = ngrve("upscale", str(path), "-o", str(law_file))
    assert result.returncode == 0, result.stderr
    config = load_config(law_file, ["geometry.model=probe"])
    law = law_of_run(path)
    c = config.cohesive
    assert c.law == "tabulated" and c.table_opening == law.openings and c.table_traction == law.tractions
    assert c.table_penetration == law.penetrations and c.table_pressure == law.pressures
    assert c.work == pytest.approx(law.law_work, rel=1e-12)
    unfinished = tmp_path / "unfinished.h5"
    shutil.copy(path, unfinished)
    with h5py.File(unfinished, "r+") as f:
        f.attrs["complete"] = 0
    bad = ngrve("upscale", str(unfinished))
    assert bad.returncode == 1 and len(bad.stderr.strip().splitlines()) == 1
    assert "did not separate" in bad.stderr
