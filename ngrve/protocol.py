"""The compress-retract protocol under displacement control with adaptive steps.

Starting at first contact (grip displacement d = 0 mm; the approach is free rigid motion), the
grip moves towards the surface (d < 0) until the compressive force reaches the preload (N per
pillar or per probe; hit within ``PRELOAD_TOL``) or d reaches -indentation, then away from it
until the surfaces have separated: the force is back to zero (|F| <= ``SEPARATION_TOL`` x the
larger of the pull-off force and the preload) and no bonded interface point is inside the cohesive range.

Each step is predicted on the tangent and corrected by the damped Newton. A step is cut (x 1/2)
when Newton fails, cut in proportion when the change of effective separation of a bonded point
in the cohesive range exceeds half the peak opening (below the peak) or an eighth of the softening
length (past it), so that the peak and the softening branch are resolved, and grown (x 3/2,
up to ``loading.max_step``) after an easy step (<= 4 iterations). When steps collapse below
``min_step`` on the retract branch (an unstable detachment that displacement control cannot
follow), a jump is made by pseudo-time relaxation (:meth:`AdhesionProblem.relax`), trying
max_step/4 from a rigid-translation predictor, then from the tangent predictor, then max_step,
and flagged in the history; if all fail the run stops and says where.
"""

from __future__ import annotations

import logging
import time
from dataclasses import asdict, dataclass, field
from typing import Callable

from .adhesion import AdhesionProblem

log = logging.getLogger(__name__)

PRELOAD_TOL = 0.02
SEPARATION_TOL = 1e-3
MAX_STEPS = 4000


@dataclass(frozen=True)
class StepRecord:
    step: int
    phase: str                 # "compress" | "retract"
    displacement: float        # mm, grip, positive away from the surface
    force: float               # N per pillar (lattice) or whole probe, tensile positive
    step_size: float           # mm
    newton_iterations: int
    factorizations: int
    residual: float            # final Newton merit (scaled)
    wall_time: float           # s since the start of the protocol
    contact_area: float        # mm^2 per pillar / per probe
    bonded_area: float
    damaged_area: float
    dissipated_energy: float   # N mm per pillar / per probe
    jump: bool                 # reached by a jump over an unstable stretch


@dataclass(frozen=True)
class RunResult:
    completed: bool
    reason: str
    pull_off_force: float           # N (max tensile force), per pillar / per probe
    pull_off_displacement: float    # mm
    max_compression_force: float    # N (most negative force)
    max_compression_displacement: float
    separation_displacement: float  # mm, nan if not separated
    steps: int
    rejected_steps: int
    newton_iterations: int
    factorizations: int
    wall_time: float
    history: list[StepRecord] = field(repr=False)

    def summary(self) -> dict:
        d = asdict(self)
        d.pop("history")
        return d


def run_protocol(problem: AdhesionProblem, callback: Callable[[StepRecord], None] | None = None,
                 min_step: float | None = None) -> RunResult:
    """Run compression and retraction on ``problem``; ``callback`` receives every accepted step."""
    cfg = problem.config.loading
    law = problem.law
    max_step = cfg.max_step
    min_step = min_step or max_step * 1e-3
    per_unit = 1.0 / problem.fraction
    preload = cfg.preload
    indentation = cfg.indentation

    t0 = time.perf_counter()
    history: list[StepRecord] = []
    rejected = newton_its = factorizations = 0
    phase = "compress"
    d, force = 0.0, 0.0
    step = -max_step / 4
    d_min, f_min = 0.0, 0.0
    peak_f, peak_d = 0.0, 0.0
    separation = float("nan")
    reason = ""
    jumped = False
    jump_attempts: list[tuple[str, float]] = []

    def record(result, state, jump):
        rec = StepRecord(len(history), phase, d, force, step, result.iterations, result.factorizations,
                         result.residual, time.perf_counter() - t0, state.contact_area * per_unit,
                         state.bonded_area * per_unit, state.damaged_area * per_unit,
                         state.dissipated_energy * per_unit, jump)
        history.append(rec)
        if callback is not None:
            callback(rec)

    while len(history) < MAX_STEPS:
        saved = problem.save()
        d_try = d + step
        if phase == "compress" and indentation > 0:
            d_try = max(d_try, -indentation)
        problem.set_grip(d_try, predictor=jump_attempts[0][0] if jumped else "tangent")
        result = problem.relax() if jumped else problem.solve()
        newton_its += result.iterations
        factorizations += result.factorizations
        if not result.converged:
            problem.restore(saved)
            rejected += 1
            if jumped:
                jump_attempts.pop(0)
                if not jump_attempts:
                    reason = (f"unstable detachment at d = {d:.6g} mm: displacement control cannot "
                              f"follow it and the relaxation jumps failed ({result.reason})")
                    break
                step = jump_attempts[0][1]
                continue
            step *= 0.5
            if abs(step) < min_step:
                if phase == "retract":
                    log.info("steps collapsed at d = %.6g mm; trying a jump", d)
                    jump_attempts = [("rigid", max_step / 4), ("tangent", max_step / 4),
                                     ("rigid", max_step)]
                    step, jumped = jump_attempts[0][1], True
                    continue
                reason = f"steps collapsed at d = {d:.6g} mm during compression ({result.reason})"
                break
            continue
        state = problem.state()
        f_try = problem.force_per_unit()
        if state.opening_change > 1 and abs(step) > min_step and not jumped:
            problem.restore(saved)
            rejected += 1
            step *= max(0.2, 0.8 / state.opening_change)
            continue
        if (phase == "compress" and indentation == 0 and f_try < -preload * (1 + PRELOAD_TOL)
                and abs(step) > min_step):
            problem.restore(saved)
            rejected += 1
            frac = (-preload - force) / (f_try - force) if f_try != force else 0.5
            step *= min(max(frac, 0.1), 0.95)
            continue
        problem.commit()
        d, force = d_try, f_try
        record(result, state, jumped)
        jumped = False
        if force > peak_f:
            peak_f, peak_d = force, d
        if phase == "compress":
            if force < f_min:
                d_min, f_min = d, force
            done = (d <= -indentation + 1e-12) if indentation > 0 else (force <= -preload * (1 - PRELOAD_TOL))
            if done:
                phase = "retract"
                step = abs(step)
                continue
        else:
            if (d > peak_d and abs(force) <= SEPARATION_TOL * max(peak_f, -f_min)
                    and state.open_bonded_area == 0.0):
                separation = d
                reason = "separated"
                break
            if d > 2 * abs(d_min) + 50 * law.separation_opening:
                reason = f"not separated by d = {d:.6g} mm"
                break
        if result.iterations <= 4:
            step = (1.5 * step) if abs(1.5 * step) <= max_step else (max_step if step > 0 else -max_step)
    else:
        reason = f"step limit {MAX_STEPS} reached"

    return RunResult(
        completed=reason == "separated", reason=reason,
        pull_off_force=peak_f, pull_off_displacement=peak_d,
        max_compression_force=f_min, max_compression_displacement=d_min,
        separation_displacement=separation, steps=len(history), rejected_steps=rejected,
        newton_iterations=newton_its, factorizations=factorizations,
        wall_time=time.perf_counter() - t0, history=history)
