"""Pseudo-time relaxation: equilibrium from a far state, to jump over an unstable stretch.

Adds the drag 1/2 c |u - u_ref|^2 (:class:`ngrve.physics.rates.InterfaceDrag`) on the bonded
interface points past half the peak and not yet separated (a Gao-Bower viscosity eta / dt = c on
the cohesive zone) and takes pseudo-time steps, u_ref <- u, each started from the linear
extrapolation of the last two. c (N/mm^3) starts at START_DRAG x K and falls x EASE per easy
step (at most EASY_ITERATIONS Newton iterations) down to FLOOR_DRAG x the steepest softening
slope of the law (the bulk stiffens every element-scale mode, so pseudo steps stay well posed
far below the slope itself); failed steps raise it x STIFFEN, and past GIVE_UP_DRAG x K the
relaxation gives up. Every PLAIN_EVERY pseudo steps, and when a step moved no point by more than
SETTLED x the peak opening, plain Newton (c = 0, at most PLAIN_ITERATIONS iterations) is tried
from the current state. The work is bounded: pseudo steps stop after ``max_pseudo_steps`` or
once ``max_iterations`` Newton iterations have been spent (reason "relaxation"), and an
equilibrium with an inverted element is refused (reason "inverted_element"). On failure the
state is restored.
"""

from __future__ import annotations

import logging

import numpy as np

from .. import parallel

from .newton import NewtonResult

log = logging.getLogger(__name__)

# The schedule was tuned in earlier sessions on the snap-back column (tests/test_solve_arclength.py,
# studies/benchmarks/stability.py) and the nominal cells, where jumps over the last ligament's snap are
# made; the budget (80 pseudo steps, 200 iterations) is that of commit 78e0523.
START_DRAG = 4.0        # x K: the first pseudo step's drag
FLOOR_DRAG = 0.1        # x the steepest softening slope: the smallest drag
EASE = 0.3              # drag factor after an easy pseudo step
STIFFEN = 3.0           # drag factor after a failed pseudo step
GIVE_UP_DRAG = 1e4      # x K: no pseudo step converges below this drag
EASY_ITERATIONS = 4     # Newton iterations of an easy pseudo step
PSEUDO_ITERATIONS = 10  # Newton iterations of one pseudo step
PLAIN_EVERY = 4         # pseudo steps between tries of plain Newton
PLAIN_ITERATIONS = 8    # Newton iterations of such a try
SETTLED = 1e-3          # x the peak opening: a pseudo step that moved no point more has settled
DRAG_ONSET = 0.5        # x the peak separation: the drag acts on bonded points past this
MAX_PSEUDO_STEPS = 80
MAX_ITERATIONS = 200


def drag_mask(problem) -> np.ndarray:
    """1 on bonded points near or past the peak and not yet separated, else 0."""
    interface = problem.interface
    law = interface.law
    e = interface.separation_values()
    mask = ((interface.b.vec.FV().NumPy() > 0) & (e > DRAG_ONSET * law.peak_opening)
            & (e < law.separation_opening))
    return mask.astype(float)


def relax(problem, solver, max_pseudo_steps: int = MAX_PSEUDO_STEPS,
          max_iterations: int = MAX_ITERATIONS) -> NewtonResult:
    """Relax ``problem`` (an :class:`~ngrve.physics.adhesion.AdhesionProblem`) from its current
    state to an equilibrium at its current grip displacement with ``solver``
    (:class:`~ngrve.solve.solver.Solver`; see the module docstring)."""
    law = problem.interface.law
    drag = problem.drag
    vec = problem.field.gfu.vec
    c_floor = FLOOR_DRAG * law.softening_stiffness
    c = max(START_DRAG * law.stiffness, c_floor)
    its = facs = 0
    saved = problem.save()
    settle = SETTLED * law.peak_opening
    previous = vec.CreateVector()
    previous.data = vec
    here = vec.CreateVector()
    reason = "relaxation"
    for k in range(1, max_pseudo_steps + 1):
        if its >= max_iterations:
            break
        drag.u_ref.vec.data = vec
        before = problem.interface.gap_values()
        drag.mask.vec.FV().NumPy()[:] = drag_mask(problem)
        here.data = vec
        vec.data = 2 * here - previous  # extrapolate in pseudo time
        drag.c.Set(c)
        r = solver.solve(max_iterations=PSEUDO_ITERATIONS, reuse=0.0)  # no retries
        its += r.iterations
        facs += r.factorizations
        if not r.converged:
            vec.data = here
            previous.data = here
            c *= STIFFEN
            log.debug("relax: c = %.3g after a failed pseudo step (%s)", c, r.reason)
            if c > GIVE_UP_DRAG * law.stiffness:
                break
            continue
        previous.data = here
        moved = parallel.world().array_max(np.abs(problem.interface.gap_values() - before), 0.0)
        log.debug("relax: c = %.3g, %d iterations, interface moved %.3g mm", c, r.iterations, moved)
        if moved < settle or k % PLAIN_EVERY == 0:
            here.data = vec
            drag.c.Set(0.0)
            final = solver.solve(max_iterations=PLAIN_ITERATIONS, reuse=0.0)
            its += final.iterations
            facs += final.factorizations
            if final.converged:
                if problem.admissible():
                    return NewtonResult(True, its, final.residual, "converged", facs)
                reason = "inverted_element"
                break
            vec.data = here
        if r.iterations <= EASY_ITERATIONS:
            c = max(EASE * c, c_floor)
    drag.c.Set(0.0)
    problem.restore(saved)
    log.debug("relax failed after %d Newton iterations (%s)", its, reason)
    return NewtonResult(False, its, float("nan"), reason, facs)
