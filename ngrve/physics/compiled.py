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
(:func:`ngrve.physics.hyperelastic.compiled_bulk_energy`); a compiled interface energy refers
to the problem's interface history and is made per problem (ccache makes the repeat cheap).
"""

from __future__ import annotations

import logging
import os
import shutil
import sys

from ngsolve import CF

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


def compiler() -> bool:
    """Whether NGSolve's compiler wrapper ``ngscxx`` can be called (it is looked up on PATH;
    a virtual environment that is not activated has it beside its python, which is then put
    on PATH)."""
    if shutil.which("ngscxx"):
        return True
    here = os.path.dirname(sys.executable)
    if os.access(os.path.join(here, "ngscxx"), os.X_OK):
        os.environ["PATH"] = here + os.pathsep + os.environ.get("PATH", "")
        return True
    return False


def real_compiled(energy: CF, what: str) -> CF | None:
    """``energy`` compiled to machine code, or None (with a warning naming ``what``) where that
    is not possible: no ``ngscxx``, or the compiler failed."""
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


def energy_for(energy: CF, mode: str, what: str, ndof: int, dim: int) -> CF:
    """``energy`` as the forms take it: compiled to machine code where ``mode`` asks for it
    (:func:`wanted`) and that is possible, else interpreted (``Compile()``)."""
    if wanted(mode, what, ndof, dim):
        compiled = real_compiled(energy, what)
        if compiled is not None:
            return compiled
    return energy.Compile()
