"""Energies compiled to machine code: when NGSolve's ``Compile(realcompile=True)`` pays, and
the fallback where it cannot be done.

``solver.compile`` = "real" compiles every energy it is asked for, "none" none, "auto" those of
problems at least as large as a threshold by energy and mesh dimension (:data:`AUTO_DOFS`),
measured on this machine (2 cores, one NGSolve thread, P2; ms per tangent / per residual):

- bulk, 2D (axisymmetric): interpreted 14.0 / 2.97 at 707 DOFs, 87.7 / 19.3 at 4192; compiled
  4.9 / 1.32 and 35.8 / 3.55; compiling takes 3.2 s with ccache holding the code (12 s
  without), which a run of about 250 tangents and 1500 residuals repays from about 1500 DOFs;
- bulk, 3D: from 2500 DOFs (the nominal wedge cell at 10 el/r has 3237);
- interface (the cohesive potential phi with contact, and the drag term), 3D, nominal wedge:
  interpreted 29-33 / 8-10 ms, compiled 7.6-9.9 / 1.7-2.8 ms, for 2.7 s of compilation with
  ccache warm (13.5 s cold): about 20 ms on each of ~300 tangents and 7 ms on each of ~1300
  residuals, 15 s of a 95 s run, from 2500 DOFs;
- interface, 2D: 1.1 / 0.4 ms interpreted, 0.5 / 0.2 compiled at 707 DOFs, for 2.7-15 s of
  compilation: never worth it, so "auto" does not compile it.

A compiled bulk energy refers to the trial functions only, so it is kept for the process
(:func:`energies_for`, :func:`ngrve.physics.hyperelastic.bulk_request`); a compiled interface energy refers
to the problem's interface history and is made per problem.

**Kernel cache.** NGSolve writes the C++ source of a compiled energy and calls ``ngscxx`` on it
(about 8 s a file here, 25 s for the nominal wedge's energies where no ccache is installed).
ngrve puts a wrapper named ``ngscxx`` first on PATH that answers such a call from a cache shared
by every process on the machine (:mod:`ngrve.physics.kernel_cache`: keyed by the source, the
NGSolve version, the real ``ngscxx`` and the C++ compiler). The cache is
``$NGRVE_KERNEL_CACHE`` (``off``: none), else ``$XDG_CACHE_HOME/ngrve/kernels``, else
``~/.cache/ngrve/kernels``.

**First runs.** ``solver.compile = "auto"`` takes a kernel from the cache where it is there;
where it is not, the run is interpreted (as ``"none"``) and the kernel is compiled into the
cache by a process of its own that waits until the run's process has exited and then compiles
at the lowest CPU priority (nice 19). It cannot compile during the run: NGSolve's worker
threads yield their core to any runnable process while they wait, so a compiler beside a run
slows it whatever its priority (measured, nominal wedge, 2 threads: 35.9 s against 22.8 s
interpreted). So a newcomer's first run costs what ``"none"`` costs, and the runs after it (about
25 s of compilation later, once per machine) are compiled from their first step, the same to
the last bit in every process. With the cache off ("auto" without a cache) the energies of
large problems are compiled before the run as by ``"real"``, which always waits for the
compiler.
"""

from __future__ import annotations

import hashlib
import logging
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

from ngsolve import CF

from ngrve.physics import kernel_cache as kernel_cache_script
from ngrve.physics.kernel_cache import AFTER, CACHE_ONLY

logger = logging.getLogger(__name__)

COMPILE_MODES = ("auto", "real", "none")
# "auto": DOFs from which an energy is compiled, by energy and mesh dimension (None: never)
AUTO_DOFS = {"bulk": {2: 1500, 3: 2500}, "interface": {2: None, 3: 2500}}


def check_mode(mode: str) -> None:
    if mode not in COMPILE_MODES:
        raise ValueError(f"compile: unknown mode {mode!r} (allowed: {', '.join(COMPILE_MODES)})")


def wanted(mode: str, energy: str, ndof: int, dim: int) -> bool:
    """Whether ``mode`` asks for the energy ``energy`` ("bulk" | "interface") of a problem of
    ``ndof`` DOFs on a mesh of dimension ``dim`` in machine code."""
    check_mode(mode)
    if mode != "auto":
        return mode == "real"
    threshold = AUTO_DOFS[energy][dim]
    return threshold is not None and ndof >= threshold


def _real_compiler() -> str | None:
    """Path of NGSolve's own ``ngscxx`` (on PATH, else beside this python), or None."""
    here = os.path.join(os.path.dirname(sys.executable), "ngscxx")
    if os.access(here, os.X_OK):
        return here
    found = shutil.which("ngscxx")
    if found and not _is_wrapper(found):
        return found
    return None


def _is_wrapper(path: str) -> bool:
    try:
        with open(path, "rb") as f:
            return WRAPPER_MARK in f.read(200)
    except OSError:
        return False


WRAPPER_MARK = b"# ngrve kernel cache"
# NGSolve's wrappers start Python twice to learn its flags (about 0.6 s a call); the file of
# code pointers (no includes: plain C data) and the link are done here with those flags known
WRAPPERS = {
    "ngscxx": """#!/bin/sh
# ngrve kernel cache: NGSolve's ngscxx calls answered from a cache (ngrve/physics/kernel_cache.py)
if [ $# -eq 4 ] && [ "$1" = -c ] && [ "$3" = -o ] && ! grep -q '#include' "$2"; then
  exec '{cxx}' -fPIC -c "$2" -o "$4"
fi
exec '{python}' '{script}' '{real}' '{cache}' '{salt}' "$@"
""",
    "ngsld": """#!/bin/sh
# ngrve kernel cache: NGSolve's ngsld with its link flags known
exec '{cxx}' {link} "$@"
""",
}


def kernel_cache() -> Path | None:
    """The folder of the kernel cache (module docstring), or None where it is off."""
    spec = os.environ.get("NGRVE_KERNEL_CACHE")
    if spec is not None:
        return None if spec.strip().lower() in ("", "off", "0", "none") else Path(spec)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "ngrve" / "kernels"


def _cxx() -> str:
    """The C++ compiler NGSolve's ``ngscxx`` calls."""
    toolset = "/opt/rh/gcc-toolset-14/root/usr/bin/g++"
    return toolset if os.path.exists(toolset) else "c++"


def _salt(real: str) -> str:
    import ngsolve

    try:
        cxx = subprocess.run([_cxx(), "--version"], capture_output=True, text=True, timeout=10).stdout
    except (OSError, subprocess.SubprocessError):
        cxx = ""
    with open(real, "rb") as f:
        script = hashlib.sha256(f.read()).hexdigest()
    return " ".join([ngsolve.__version__, script, (cxx.splitlines() or ["no c++"])[0]])


_WRAPPED: dict[tuple[str, str], str] = {}


def _install_wrapper(real: str, cache: Path) -> str | None:
    """The folder of the cache's wrappers ``ngscxx`` and ``ngsld`` in front of ``real``
    (written once), or None where they cannot be written."""
    import ngsolve.config

    key = (real, str(cache))
    if key in _WRAPPED:
        return _WRAPPED[key]
    values = dict(python=sys.executable, script=kernel_cache_script.__file__, real=real,
                  cache=cache, salt=_salt(real).replace("'", ""), cxx=_cxx(),
                  link=ngsolve.config.get_link_lib_args())
    texts = {name: text.format(**values) for name, text in WRAPPERS.items()}
    folder = cache / "bin" / hashlib.sha256("".join(texts.values()).encode()).hexdigest()[:16]
    try:
        folder.mkdir(parents=True, exist_ok=True)  # the cache too: folder is inside it
        for name, text in texts.items():
            script = folder / name
            if not script.exists() or script.read_text() != text:
                tmp = folder / f"{name}.{os.getpid()}"
                tmp.write_text(text)
                tmp.chmod(tmp.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
                tmp.replace(script)
    except OSError as exc:
        logger.warning("kernel cache %s not writable (%s): compiling without it", cache, exc)
        return None
    _WRAPPED[key] = str(folder)
    return str(folder)


def compiler() -> bool:
    """Whether NGSolve's compiler wrapper ``ngscxx`` can be called. Its folder (beside this
    python where a virtual environment is not activated) is put on PATH, and, where the kernel
    cache is on, the cache's wrapper before it."""
    real = _real_compiler()
    if real is None:
        return False
    path = os.environ.get("PATH", "").split(os.pathsep)
    wanted_first = [os.path.dirname(real)]
    cache = kernel_cache()
    if cache is not None:
        wrapper = _install_wrapper(real, cache)
        if wrapper is not None:
            wanted_first.insert(0, wrapper)
    rest = [p for p in path if p not in wanted_first and not _is_wrapper(os.path.join(p, "ngscxx"))]
    os.environ["PATH"] = os.pathsep.join(wanted_first + rest)
    return True


def _from_cache(energy: CF, what: str) -> CF | None:
    """``energy`` in machine code where the kernel cache holds it, else None (at once; the
    kernel is then compiled into the cache after this process has exited)."""
    os.environ[CACHE_ONLY] = "1"  # the wrapper fails at once on a miss
    os.environ[AFTER] = str(os.getpid())
    try:
        compiled = energy.Compile(realcompile=True, wait=True)
    except Exception:  # not in the cache
        logger.info("%s energy interpreted: not in the kernel cache %s yet (compiled there when "
                    "this process has ended)", what, kernel_cache())
        return None
    finally:
        del os.environ[CACHE_ONLY], os.environ[AFTER]
    logger.info("%s energy compiled to machine code (kernel cache)", what)
    return compiled


def real_compiled(energy: CF, what: str) -> CF | None:
    """``energy`` compiled to machine code (waiting for the compiler, stored in the kernel
    cache where it is on), or None (with a warning naming ``what``) where that is not possible:
    no ``ngscxx``, or the compiler failed."""
    if not compiler():
        logger.warning("no ngscxx on PATH: the %s energy is interpreted (solver.compile)", what)
        return None
    try:
        compiled = energy.Compile(realcompile=True, wait=True)
    except Exception as exc:  # NGSolve raises NgException when the compiler fails
        logger.warning("compiling the %s energy failed (%s): interpreted instead", what, exc)
        return None
    logger.info("%s energy compiled to machine code", what)
    return compiled


_PROCESS: dict[tuple, CF] = {}  # energies compiled in this process that any problem may reuse


def energies_for(requests: list[tuple[CF, str, tuple | None]], mode: str, ndof: int,
                 dim: int) -> list[CF]:
    """The energies of ``requests`` (energy, "bulk" | "interface", key) as the forms take them:
    compiled to machine code where ``mode`` asks for it (:func:`wanted`) and that is possible,
    else interpreted (``Compile()``). An energy with a key (not None) is kept for the process
    and reused by later requests with the same key. "auto" looks every energy up in the kernel
    cache before it compiles any in the background (NGSolve compiles one at a time: a look-up
    queued behind a compilation would wait for it)."""
    check_mode(mode)
    out: list[CF | None] = [_PROCESS.get(key) if mode != "none" and key is not None else None
                            for _, _, key in requests]
    todo = [i for i, (_, what, _) in enumerate(requests)
            if out[i] is None and wanted(mode, what, ndof, dim)]
    if mode == "auto" and todo and compiler() and kernel_cache() is not None:
        for i in todo:
            out[i] = _from_cache(*requests[i][:2])
    for i in todo:
        energy, what, key = requests[i]
        if out[i] is None and (mode == "real" or kernel_cache() is None):
            out[i] = real_compiled(energy, what)
        if out[i] is not None and key is not None:
            _PROCESS[key] = out[i]
    return [c if c is not None else energy.Compile() for c, (energy, _, _) in zip(out, requests)]
