"""Threads a process may use (ngrve.runtime.cores) and NGSolve's kernel cache
(ngrve.physics.kernel_cache): counts and files, no timings."""

import shutil
import subprocess
import sys
import time

import pytest

from ngrve import runtime
from ngrve.physics import kernel_cache


@pytest.mark.parametrize("environ, affinity, quota, expect", [
    ({}, 8, None, 8),                                   # the affinity mask alone
    ({"OMP_NUM_THREADS": "1"}, 2, None, 1),             # the usual share of a process
    ({"OMP_NUM_THREADS": "4,2"}, 8, None, 4),           # a list per nesting level: the first
    ({"OMP_NUM_THREADS": "16"}, 2, None, 2),            # never more than the mask
    ({"SLURM_CPUS_PER_TASK": "3"}, 64, None, 3),        # a SLURM task's CPUs
    ({"OMP_NUM_THREADS": "x", "SLURM_CPUS_PER_TASK": "0"}, 4, None, 4),  # unreadable: ignored
    ({}, 8, 2, 2),                                      # a container's quota
    ({"OMP_NUM_THREADS": "6"}, 8, 3, 3),
])
def test_cores_is_the_smallest_allotment(environ, affinity, quota, expect):
    assert runtime.cores(environ, affinity=affinity, quota=quota) == expect


@pytest.mark.parametrize("files, expect", [
    ({"cpu.max": "150000 100000\n"}, 2),   # 1.5 CPUs: rounded up
    ({"cpu.max": "100000 100000\n"}, 1),
    ({"cpu.max": "max 100000\n"}, None),   # no quota
    ({"cpu/cpu.cfs_quota_us": "300000\n", "cpu/cpu.cfs_period_us": "100000\n"}, 3),  # cgroup v1
    ({"cpu/cpu.cfs_quota_us": "-1\n", "cpu/cpu.cfs_period_us": "100000\n"}, None),
    ({}, None),
])
def test_cgroup_quota(tmp_path, files, expect):
    for name, text in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    assert runtime.cgroup_quota(tmp_path) == expect


def test_task_manager_takes_the_allotment(monkeypatch):
    """solver.threads = 0 with OMP_NUM_THREADS=1 runs NGSolve on one thread, whatever the
    affinity mask holds."""
    import ngsolve as ng

    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    with runtime.task_manager(0):
        assert ng.GetNumThreads() == 1


def test_canonical_numbers_the_pointers_from_zero():
    text, offset = kernel_cache.canonical(b"p = compiled_code_pointer12; q = compiled_code_pointer14;")
    assert (text, offset) == (b"p = compiled_code_pointer0; q = compiled_code_pointer2;", 12)


C_SOURCE = b"""#include <stddef.h>
extern void * compiled_code_pointer%d;
extern void * compiled_code_pointer%d;
void * first(void) { return compiled_code_pointer%d; }
void * second(void) { return compiled_code_pointer%d; }
"""


def _symbols(obj):
    out = subprocess.run(["nm", str(obj)], capture_output=True, text=True, check=True).stdout
    return sorted(line.split()[-1] for line in out.splitlines() if "compiled_code_pointer" in line)


@pytest.mark.skipif(not (shutil.which("cc") and shutil.which("objcopy") and shutil.which("nm")),
                    reason="needs cc, objcopy and nm")
def test_kernel_cache_answers_a_renumbered_source(tmp_path, monkeypatch):
    """The same kernel asked with other pointer numbers (a process that compiled something
    before) is answered from the cache without calling the compiler, and its object refers to
    the pointers asked for; another source or another salt misses; CACHE_ONLY fails a miss
    without compiling."""
    calls = tmp_path / "calls"
    real = tmp_path / "cxx"
    real.write_text(f"#!/bin/sh\necho x >> {calls}\nexec cc -x c \"$@\"\n")
    real.chmod(0o755)
    cache = tmp_path / "cache"
    cache.mkdir()

    def ask(a, b, salt="s", body=C_SOURCE):
        src, obj = tmp_path / "code_0.cpp", tmp_path / "code_0.o"
        src.write_bytes(body % (a, b, a, b))
        obj.unlink(missing_ok=True)
        code = kernel_cache.main(["-c", str(src), "-o", str(obj)], str(real), str(cache), salt)
        return code, (_symbols(obj) if obj.exists() else None)

    def compiled():
        return len(calls.read_text().split()) if calls.exists() else 0

    assert ask(3, 5) == (0, ["compiled_code_pointer3", "compiled_code_pointer5"])
    assert compiled() == 1 and len(list(cache.glob("*.o"))) == 1
    assert _symbols(next(cache.glob("*.o"))) == ["compiled_code_pointer0", "compiled_code_pointer2"]
    assert ask(12, 14) == (0, ["compiled_code_pointer12", "compiled_code_pointer14"])
    assert ask(0, 2) == (0, ["compiled_code_pointer0", "compiled_code_pointer2"])
    assert compiled() == 1  # both from the cache
    assert ask(12, 13)[0] == 0 and compiled() == 2  # other pointers used: another kernel
    assert ask(3, 5, salt="other NGSolve")[0] == 0 and compiled() == 3
    monkeypatch.setenv(kernel_cache.CACHE_ONLY, "1")
    assert ask(20, 30) == (3, None) and compiled() == 3
    assert ask(7, 9) == (0, ["compiled_code_pointer7", "compiled_code_pointer9"])


@pytest.mark.skipif(not shutil.which("cc"), reason="needs cc")
def test_a_miss_is_compiled_after_the_process_has_ended(tmp_path, monkeypatch):
    """With CACHE_ONLY and AFTER = a running process, a miss fails at once and its kernel
    appears in the cache only after that process has ended."""
    real = tmp_path / "cxx"
    real.write_text("#!/bin/sh\nexec cc -x c \"$@\"\n")
    real.chmod(0o755)
    cache = tmp_path / "cache"
    cache.mkdir()
    src = tmp_path / "code_0.cpp"
    src.write_bytes(C_SOURCE % (1, 2, 1, 2))
    waiter = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(2)"])
    monkeypatch.setenv(kernel_cache.CACHE_ONLY, "1")
    monkeypatch.setenv(kernel_cache.AFTER, str(waiter.pid))
    assert kernel_cache.main(["-c", str(src), "-o", str(tmp_path / "o.o")], str(real), str(cache), "s") == 3
    assert not list(cache.glob("*.o"))
    waiter.wait()
    for _ in range(100):
        if list(cache.glob("*.o")):
            break
        time.sleep(0.1)
    assert [p.suffix for p in cache.iterdir()] == [".o"]  # the source and the lock are gone


@pytest.mark.parametrize("environ, expect", [({}, 1), ({"PMI_SIZE": "1"}, 1), ({"PMI_SIZE": "2"}, 2),
                                             ({"OMPI_COMM_WORLD_SIZE": "4"}, 4), ({"PMIX_SIZE": "x"}, 1)])
def test_mpi_ranks_from_the_launcher(environ, expect):
    from ngrve.runtime import mpi_ranks

    assert mpi_ranks(environ) == expect
