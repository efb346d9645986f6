"""One run over MPI ranks (ngrve.parallel): ``mpirun -np 2 ngrve run`` against one process, a
rank killed mid-run and resumed, and the one-line errors (mpi4py missing, what is not
distributed). The runs need the ``mpi`` extra (mpi4py, mpich); without it they are skipped,
unless NGRVE_REQUIRE_MPI=1 (CI) makes that a failure."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ngrve.io.results import open_history

AXISYM = ["--set", "geometry.cell=axisym", "--set", "solver.threads=1"]
# the history columns compared, and the step count: a distributed run takes the same steps
COLUMNS = ("force", "displacement", "contact_area", "bonded_area", "dissipated_energy", "elastic_energy")
# |difference| / the column's largest value: the Newton tolerance (merit 1e-8 of the force and
# volume scales); round-off between the solvers (masterinverse against sparsecholesky) is far below
TOLERANCE = 1e-8


def _mpirun() -> str | None:
    beside = Path(sys.executable).parent / "mpirun"  # the mpich of the mpi extra, in this venv
    found = str(beside) if beside.exists() else shutil.which("mpirun")
    try:
        import mpi4py  # noqa: F401
    except ImportError:
        found = None
    if found is None and os.environ.get("NGRVE_REQUIRE_MPI"):
        pytest.fail("NGRVE_REQUIRE_MPI is set but mpirun or mpi4py is missing (pip install \".[mpi]\")")
    return found


MPIRUN = _mpirun()
needs_mpi = pytest.mark.skipif(MPIRUN is None, reason='needs the mpi extra: pip install ".[mpi]"')
# both cores: no other test beside these (pytest-xdist --dist loadgroup)
pytestmark = pytest.mark.xdist_group("mpi")


def _env() -> dict:
    return {**os.environ, "OMP_NUM_THREADS": "1"}


def _ngrve(*args, ranks: int = 0, timeout: float = 300, **kw) -> subprocess.CompletedProcess:
    cmd = ([MPIRUN, "-np", str(ranks)] if ranks else []) + [sys.executable, "-m", "ngrve", *args]
    return subprocess.run(cmd, env=_env(), capture_output=True, text=True, timeout=timeout, **kw)


def _compare(a, b) -> None:
    assert len(a.history["force"]) == len(b.history["force"])
    for key in COLUMNS:
        x, y = np.asarray(a.history[key], float), np.asarray(b.history[key], float)
        scale = max(np.abs(x).max(), 1e-300)
        assert np.abs(x - y).max() <= TOLERANCE * scale, key
    assert a.summary["pull_off_force"] == pytest.approx(b.summary["pull_off_force"], rel=TOLERANCE)
    assert a.summary["newton_iterations"] == b.summary["newton_iterations"]


@needs_mpi
def test_two_ranks_write_the_history_of_one_process(tmp_path):
    """The axisymmetric nominal cell over 2 ranks (rank 0 holds no elements, rank 1 all) and
    as one process: the same steps, forces and areas to the Newton tolerance; one history
    file, written by rank 0, that says how many ranks wrote it, and one summary printed. Its
    snapshots hold each rank's part: reading them as a field of the stored mesh is refused on
    one line."""
    one, two = tmp_path / "one.h5", tmp_path / "two.h5"
    p1 = _ngrve("run", *AXISYM, "-o", str(one))
    p2 = _ngrve("run", *AXISYM, "-o", str(two), ranks=2)
    assert p1.returncode == 0, p1.stderr
    assert p2.returncode == 0, p2.stderr
    assert p2.stdout.count("pull-off force") == 1
    a, b = open_history(one), open_history(two)
    assert b.complete and int(b.attrs["mpi_ranks"]) == 2 and "mpi_ranks" not in a.attrs
    assert int(b.attrs["dofs"]) == int(a.attrs["dofs"])  # the whole problem's DOFs, not a rank's
    _compare(a, b)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["one.h5", "two.h5"]
    assert a.deformed("peak").displacement is not None
    from ngrve.io.results import HistoryFileError

    with pytest.raises(HistoryFileError, match="written by 2 MPI ranks.*run the case as one process"):
        b.deformed("peak")


def _rank_pid(rank: int, marker: str) -> int | None:
    """The pid of the process of MPI rank ``rank`` whose command line contains ``marker``."""
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            cmdline = (proc / "cmdline").read_bytes().decode(errors="replace")
            environ = (proc / "environ").read_bytes().split(b"\0")
        except OSError:
            continue
        if marker in cmdline and "python" in cmdline and f"PMI_RANK={rank}".encode() in environ:
            return int(proc.name)
    return None


@needs_mpi
def test_a_rank_killed_mid_run_leaves_a_part_file_that_resumes(tmp_path):
    """Rank 1 killed (SIGKILL) once a few snapshots are written: the launcher stops, the
    ``.part`` history is readable and says it is incomplete; ``mpirun -np 2 ngrve run
    --resume`` finishes it with the history of the uninterrupted run."""
    out, whole = tmp_path / "killed.h5", tmp_path / "whole.h5"
    part = Path(str(out) + ".part")
    every = ["--set", "output.snapshot_every=4"]
    cmd = [MPIRUN, "-np", "2", sys.executable, "-m", "ngrve", "run", *AXISYM, *every, "-o", str(out)]
    proc = subprocess.Popen(cmd, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    killed = False
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if part.exists():
            try:
                steps = len(open_history(part).snapshots)
            except Exception:  # being written
                steps = 0
            if steps >= 3:
                pid = _rank_pid(1, str(out))
                if pid is not None:
                    os.kill(pid, signal.SIGKILL)
                    killed = True
                    break
        time.sleep(0.05)
    proc.wait(timeout=60)
    assert killed, "the run ended before rank 1 could be killed"
    assert proc.returncode != 0 and not out.exists()
    h = open_history(part)
    assert not h.complete and len(h.snapshots) >= 3
    resumed = _ngrve("run", "--resume", str(out), ranks=2)
    assert resumed.returncode == 0, resumed.stderr
    uninterrupted = _ngrve("run", *AXISYM, *every, "-o", str(whole), ranks=2)
    assert uninterrupted.returncode == 0, uninterrupted.stderr
    a, b = open_history(whole), open_history(out)
    assert b.complete and int(b.attrs["resumed"]) == 1
    _compare(a, b)


@needs_mpi
def test_what_is_not_distributed_is_refused_on_one_line(tmp_path):
    """The friction law over 2 ranks: one line naming the key and what is allowed, from rank 0
    alone, before any work (no history file); another command than ``run`` is refused too."""
    out = tmp_path / "run.h5"
    p = _ngrve("run", *AXISYM, "--set", "cohesive.friction=0.3", "-o", str(out), ranks=2, timeout=120)
    assert p.returncode != 0
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ngrve: error: cohesive.friction: must be 0.0 over 2 MPI"), p.stderr
    assert not out.exists() and not Path(str(out) + ".part").exists()
    r = _ngrve("mesh", "--set", "geometry.cell=axisym", ranks=2, timeout=120)
    lines = r.stderr.strip().splitlines()
    assert r.returncode != 0 and len(lines) == 1 and "only `ngrve run` is distributed" in lines[0], r.stderr


def test_an_mpi_launch_without_mpi4py_names_the_extra(tmp_path):
    """``mpirun -np 2 ngrve run`` where mpi4py is not installed (here: its import blocked, and
    the launcher's environment, PMI_SIZE = 2, as MPICH's hydra sets it): one line naming
    ``pip install ".[mpi]"``, a failed exit, no history file."""
    out = tmp_path / "run.h5"
    code = ("import sys; sys.modules['mpi4py'] = None; from ngrve.cli import main; "
            f"sys.exit(main(['run', '--set', 'geometry.cell=axisym', '-o', {str(out)!r}]))")
    env = {**_env(), "PMI_SIZE": "2", "PMI_RANK": "0"}
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "one of 2 MPI ranks" in lines[0] and 'pip install ".[mpi]"' in lines[0], proc.stderr
    assert not out.exists() and not (tmp_path / "run.h5.part").exists()


def test_a_snapshot_of_several_ranks_is_not_resumed_by_one_process():
    """Arrays gathered from 2 ranks (their part sizes stored beside them) are refused by one
    process with the rank count to resume with; one process's own pass through unchanged."""
    from ngrve.errors import NgrveError
    from ngrve.parallel import SERIAL

    own = {"solution": np.arange(5.0), "grip_displacement": np.array(0.1)}
    assert SERIAL.gather_arrays(own) is own and SERIAL.scatter_arrays(own) is own
    gathered = {"solution": np.arange(5.0), "solution.rank_sizes": np.array([0, 5])}
    with pytest.raises(NgrveError, match="written by 2 MPI ranks.*mpirun -np 2"):
        SERIAL.scatter_arrays(gathered)
