"""A cache of NGSolve's compiled kernels shared by every process on a machine (no ccache needed).

``CoefficientFunction.Compile(realcompile=True)`` writes the C++ source of an expression and
calls ``ngscxx -c code_0.cpp -o code_0.o`` (about 8 s a file here) and ``ngscxx -c
code_1.cpp`` on a small file that defines the process's code pointers
``compiled_code_pointerN``. The source of code_0 is a function of the expression alone
(constants are literals in it; meshes and history fields are passed at run time) except for
N, a counter of the process that numbers the pointers of every compilation in it. The cache
keys code_0 by the SHA-256 of its source with the pointers numbered from 0 (and of a salt: the
NGSolve version, the real ``ngscxx`` and the C++ compiler's version), stores the object file
with its pointer symbols renamed to that numbering, and hands it back with the symbols renamed
to the numbers the caller asked for (``objcopy --redefine-syms``): the machine code is that of
the same source, and the pointers are the caller's own.

:func:`main` is the command: a wrapper named ``ngscxx``, put first on PATH by
:mod:`ngrve.physics.compiled`, calls it with NGSolve's arguments. Standard library only, so that
it starts in milliseconds.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

POINTER = re.compile(rb"compiled_code_pointer(\d+)")
CACHE_ONLY = "NGRVE_KERNEL_CACHE_ONLY"  # set: a miss fails at once (exit 3) instead of compiling
AFTER = "NGRVE_KERNEL_AFTER"  # with CACHE_ONLY, a PID: a miss is compiled once it has exited
LOCK_AGE = 1800  # s: a lock older than this was left by a compilation that died


def canonical(source: bytes) -> tuple[bytes, int]:
    """``source`` with its code pointers numbered from 0, and the offset taken off."""
    numbers = [int(n) for n in POINTER.findall(source)]
    offset = min(numbers) if numbers else 0
    return POINTER.sub(lambda m: b"compiled_code_pointer%d" % (int(m[1]) - offset), source), offset


def _renamed(obj: Path, numbers: list[int], shift: int) -> None:
    """Rename the pointer symbols ``compiled_code_pointerN`` of ``obj`` to N + ``shift``."""
    if shift == 0 or not numbers:
        return
    with tempfile.NamedTemporaryFile("w", suffix=".syms", delete=False) as f:
        for n in numbers:
            f.write(f"compiled_code_pointer{n} compiled_code_pointer{n + shift}\n")
    try:
        subprocess.run(["objcopy", f"--redefine-syms={f.name}", str(obj)], check=True)
    finally:
        os.unlink(f.name)


def _detach(real: str, cache: str, text: bytes, name: str, after: int) -> None:
    """Compile ``text`` into the cache as ``name`` in a process of its own that waits until
    process ``after`` has exited (so that it takes no CPU from the run that asked for it)."""
    source = Path(cache) / (name + ".cpp")
    tmp = source.with_name(f"{source.name}.{os.getpid()}")
    tmp.write_bytes(text)
    os.replace(tmp, source)
    subprocess.Popen([sys.executable, __file__, "--after", str(after), real, cache, name],
                     start_new_session=True, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                     stderr=subprocess.DEVNULL, cwd=cache)


def compile_later(after: int, real: str, cache: str, name: str) -> int:
    """The detached compilation of :func:`_detach`: once ``after`` has exited, at the lowest
    CPU priority, one process per kernel (a lock file), stored atomically."""
    folder = Path(cache)
    lock = folder / (name + ".lock")
    try:
        if time.time() - lock.stat().st_mtime > LOCK_AGE:
            lock.unlink()
    except OSError:
        pass
    try:
        os.close(os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        return 0  # another process compiles it
    try:
        while Path(f"/proc/{after}").exists():
            time.sleep(0.5)
        if hasattr(os, "nice"):
            os.nice(19)
        source, stored = folder / (name + ".cpp"), folder / (name + ".o")
        obj = folder / f"{name}.o.{os.getpid()}"
        if not stored.exists() and subprocess.call([real, "-c", str(source), "-o", str(obj)]) == 0:
            os.replace(obj, stored)
        for path in (source, obj):
            path.unlink(missing_ok=True)
    finally:
        lock.unlink(missing_ok=True)
    return 0


def main(argv: list[str], real: str, cache: str, salt: str) -> int:
    """``ngscxx ARGS``: a ``-c SOURCE -o OBJECT`` call on a source with includes is answered
    from ``cache`` where it holds the kernel, else compiled by ``real`` and stored (with
    ``CACHE_ONLY`` set: fails, and with ``AFTER`` also set, compiles it after that process);
    any other call goes to ``real`` as it is."""
    if not (len(argv) == 4 and argv[0] == "-c" and argv[2] == "-o"):
        return subprocess.call([real, *argv])
    source = Path(argv[1]).read_bytes()
    if b"#include" not in source:  # the code pointers of this process: not cached
        return subprocess.call([real, *argv])
    text, offset = canonical(source)
    numbers = sorted({int(n) for n in POINTER.findall(text)})
    name = hashlib.sha256(salt.encode() + b"\0" + text).hexdigest()[:40]
    stored = Path(cache) / (name + ".o")
    obj = Path(argv[3])
    if stored.exists():
        shutil.copyfile(stored, obj)
        _renamed(obj, numbers, offset)
        return 0
    if os.environ.get(CACHE_ONLY):
        if os.environ.get(AFTER):
            _detach(real, cache, text, name, int(os.environ[AFTER]))
        return 3
    code = subprocess.call([real, *argv])
    if code != 0:
        return code
    tmp = stored.with_name(f"{stored.name}.{os.getpid()}")
    shutil.copyfile(obj, tmp)
    _renamed(tmp, [n + offset for n in numbers], -offset)
    os.replace(tmp, stored)
    return 0


if __name__ == "__main__":  # the wrapper's call: kernel_cache.py REAL CACHE SALT ARGS...
    if sys.argv[1] == "--after":  # kernel_cache.py --after PID REAL CACHE NAME
        sys.exit(compile_later(int(sys.argv[2]), *sys.argv[3:6]))
    sys.exit(main(sys.argv[4:], *sys.argv[1:4]))
