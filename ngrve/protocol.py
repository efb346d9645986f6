"""The compress-retract protocol under displacement control with adaptive steps.

Starting at first contact (grip displacement d = 0 mm; the approach is free rigid motion), the
grip moves towards the surface (d < 0) until the compressive force reaches the preload (N per
pillar or per probe; hit within ``PRELOAD_TOL``) or d reaches -indentation, then away from it
until the surfaces have separated: the force is back to zero (|F| <= ``SEPARATION_TOL`` x the
larger of the pull-off force and the preload) and no bonded interface point is inside the cohesive range.

Each step is predicted on the tangent and corrected by the damped Newton. A step is cut (x 1/2)
when Newton fails, and its size is ruled by the change of effective separation of the bonded
points in the cohesive range, measured against half the peak opening (below the peak) or an
eighth of the softening length (past it), so that the peak and the softening branch are
resolved: a converged step that changed some point by more than ``STEP_SLACK`` (1.25) times
that bound is repeated, cut in proportion, and the next step aims at ``STEP_TARGET`` (0.8) of it
(grown x 3/2, up to ``loading.max_step``, after an easy step: <= 4 Newton iterations; with
tangent reuse, <= 2 fresh tangents). The slack keeps converged steps that overshoot the aim a
little (the change is not linear in the step size): with a hard bound at 1 (and aim 0.9)
repeating those steps was a fifth of the nominal run's factorisations. When steps collapse below
``min_step`` on the retract branch (an unstable detachment that displacement control cannot
follow), a jump of max_step/4 is made and flagged in the history: straight to the stress-free
substrate where that is possible (an exact equilibrium, nothing inside the cohesive range, and
the energy stored suffices to break every bond left: a snap with energy to spare runs through
to separation), else by pseudo-time relaxation (:meth:`AdhesionProblem.relax`, bounded work,
inverted states refused) from a rigid-translation predictor, then from the tangent predictor;
if all fail the run stops and says where. Path-following (once the retract branch softens)
jumps the same way where its arc step has been cut below ``ARC_COLLAPSE`` (1e-2) of its first
one: there the discrete path breaks up (the last ligament, a few quadrature points wide,
snaps), and on the nominal wedge every step that small was one of that stall (the force
within 0.5% over it, at 6, 8 and 10 el/r).

The external work done by the grip, W = int F dd (N mm per pillar / per probe), is integrated
by the trapezoidal rule over accepted steps; with the bulk elastic energy, the interface
potential and the dissipated cohesive energy it closes the energy balance of a path without
jumps (a jump releases energy that a quasi-static path cannot account for).

The loop state (:class:`ProtocolState`) is a flat record of numbers so that a run can be
checkpointed after any accepted step and resumed from it (:mod:`ngrve.simulate`).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from dataclasses import asdict, dataclass, field
from typing import Callable

from .adhesion import AdhesionProblem
from .arclength import PathConstraint
from .arclength import step as arc_step

log = logging.getLogger(__name__)

PRELOAD_TOL = 0.02
SEPARATION_TOL = 1e-3
STEP_TARGET = 0.8  # of the opening-change bound, aimed at by the next step
STEP_SLACK = 1.25  # x the bound: a converged step changing more is repeated smaller
# path-following has collapsed (the discrete path breaks up) once its step is cut below this
# fraction of the first arc step
ARC_COLLAPSE = 1e-2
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
    elastic_energy: float      # N mm, bulk, per pillar / per probe
    interface_energy: float    # N mm, stored in cohesive and contact springs
    external_work: float       # N mm, int F dd since first contact
    jump: bool                 # reached by a jump over an unstable stretch
    kinetic_energy: float = 0.0  # N mm, 1/2 rho int |v|^2 (solver.method = "dynamic")
    viscous_energy: float = 0.0  # N mm, dissipated by the interface viscosity since first contact
    lowest_z: float = math.nan   # mm, lowest point of the substrate's interface face (tops at z = 0)


@dataclass
class ProtocolState:
    """Where the loop stands after an accepted step (all plain numbers; see module docstring)."""

    phase: str = "compress"
    d: float = 0.0                 # mm, grip displacement of the last accepted step
    force: float = 0.0             # N per unit
    step: float = 0.0              # mm, next step (signed)
    d_min: float = 0.0
    f_min: float = 0.0
    peak_f: float = 0.0
    peak_d: float = 0.0
    external_work: float = 0.0
    steps: int = 0                 # accepted steps so far
    rejected: int = 0
    newton_iterations: int = 0
    factorizations: int = 0
    elapsed: float = 0.0           # s of protocol wall time before this (re)start
    mode: str = "displacement"     # "displacement" | "arclength" (path-following)
    tau: float = 0.0               # next arc-length step (mm^3 opening / mm Riks)
    damaged_area: float = 0.0      # mm^2 of the cell at the last accepted step
    viscous_energy: float = 0.0    # N mm per unit dissipated by the interface viscosity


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



def _checked(problem: AdhesionProblem, result):
    """A converged result whose state has an inverted element counts as failed (the step is
    then cut)."""
    if result.converged and not problem.admissible():
        log.info("converged to a state with an inverted element: rejected")
        return dataclasses.replace(result, converged=False, reason="inverted_element")
    return result


def _growth(result, reuse: float, change: float) -> float:
    """Factor for the next step after an accepted one: x 1.5 after an easy step (<= 4 Newton
    iterations, or with tangent reuse <= 2 fresh tangents: its cheap iterations with a kept
    tangent do not count), else x 1; never more than the opening-change bound allows
    (``change`` of this step, 1 = at the bound: x STEP_TARGET / change), so that a grown step is
    not rejected by that bound next."""
    easy = result.factorizations <= 2 if reuse > 0 else result.iterations <= 4
    grow = 1.5 if easy else 1.0
    return min(grow, STEP_TARGET / change) if change > 0 else grow

def _jump_attempts(problem: AdhesionProblem, max_step: float) -> list[tuple[str, float]]:
    """Predictors and grip steps tried, in order, to jump over an unstable stretch from the
    current state: relaxation from a rigid translation, then from the tangent predictor;
    first of all the stress-free substrate ("free"), where a jump to it is possible
    (:meth:`AdhesionProblem.free_state_reachable`)."""
    dd = max_step / 4
    attempts = [("rigid", dd), ("tangent", dd)]
    if problem.free_state_reachable(problem.grip_displacement + dd):
        attempts.insert(0, ("free", dd))
    return attempts


def run_protocol(problem: AdhesionProblem, callback: Callable[[StepRecord], None] | None = None,
                 min_step: float | None = None, state: ProtocolState | None = None,
                 history: list[StepRecord] | None = None,
                 on_accept: Callable[[StepRecord, ProtocolState], None] | None = None) -> RunResult:
    """Run compression and retraction on ``problem``; ``callback`` receives every accepted step.

    To resume, pass the ``state`` and ``history`` of a checkpoint together with a ``problem``
    restored to it. ``on_accept(record, state)`` is called after every accepted step with the
    state from which the loop would continue (for checkpoints).
    """
    cfg = problem.config.loading
    law = problem.law
    max_step = cfg.max_step
    # time steps (dynamic, viscous) shrink until inertia or viscosity carries the body through
    # an unstable detachment
    min_step = min_step or max_step * (1e-7 if problem.timed else 1e-3)
    per_unit = 1.0 / problem.fraction
    preload = cfg.preload
    indentation = cfg.indentation

    t0 = time.perf_counter()
    history = list(history or [])
    st = state or ProtocolState(step=-max_step / 4)
    st.steps = len(history)
    separation = float("nan")
    reason = ""
    jumped = False
    jump_attempts: list[tuple[str, float]] = []

    def record(result, state, jump, f_new, d_new):
        st.external_work += 0.5 * (st.force + f_new) * (d_new - st.d)
        elastic, interface = problem.energies()
        rec = StepRecord(len(history), st.phase, d_new, f_new, st.step, result.iterations,
                         result.factorizations, result.residual,
                         st.elapsed + time.perf_counter() - t0, state.contact_area * per_unit,
                         state.bonded_area * per_unit, state.damaged_area * per_unit,
                         state.dissipated_energy * per_unit, elastic * per_unit,
                         interface * per_unit, st.external_work, jump,
                         problem.kinetic_energy() * per_unit, st.viscous_energy, problem.lowest_z())
        history.append(rec)
        st.d, st.force, st.steps = d_new, f_new, len(history)
        if callback is not None:
            callback(rec)
        return rec

    def ended(state, past_peak: bool) -> tuple[str, float]:
        """(reason, separation displacement) once the retract branch is over, else ("", nan):
        separated when the force is back to zero and no bonded point is open (``past_peak``:
        and d beyond the peak; path-following may meet separation behind it, after a
        snap-back)."""
        if (past_peak and abs(st.force) <= SEPARATION_TOL * max(st.peak_f, -st.f_min)
                and state.open_bonded_area == 0.0):
            return "separated", st.d
        if st.d > 2 * abs(st.d_min) + 50 * law.separation_opening:
            return f"not separated by d = {st.d:.6g} mm", float("nan")
        return "", float("nan")

    arc = None
    arclength = problem.config.solver.method == "arclength"
    tau_min = 0.0
    failures = 0  # consecutive failed arc-length steps
    while len(history) < MAX_STEPS:
        saved = problem.save()
        if st.mode == "arclength":
            if arc is None:
                arc = PathConstraint(problem, problem.config.solver.arc_constraint)
                # first arc step: the constraint's change along a max_step / 4 tangent step
                # (a resumed run keeps its tau; riks takes its direction from the tangent)
                tau0 = arc.initial_tau(max_step / 4)
                if st.tau <= 0:
                    st.tau = tau0
                tau_min = st.tau * ARC_COLLAPSE
            s = problem.config.solver
            result = _checked(problem, arc_step(problem, arc, st.tau, s.newton_tol, s.max_newton,
                                                problem.linear, reuse=s.tangent_reuse,
                                                line_search=s.line_search == "backtracking"))
            st.newton_iterations += result.iterations
            st.factorizations += result.factorizations
            if not result.converged:
                problem.restore(saved)
                st.rejected += 1
                failures += 1
                st.tau *= 0.5 if failures == 1 else 0.25  # a second failure in a row: cut harder
                if st.tau < tau_min and problem.config.solver.on_unstable == "stop":
                    reason = f"path-following steps collapsed at d = {st.d:.6g} mm ({result.reason})"
                    break
                if st.tau < tau_min:
                    # the discrete path breaks up (the last ligament, a few quadrature points
                    # wide, snaps): jump as displacement control does, and flag it
                    log.info("path-following stalled at d = %.6g mm (%s); trying a jump",
                             st.d, result.reason)
                    st.mode, st.tau, arc = "displacement", 0.0, None
                    jump_attempts = _jump_attempts(problem, max_step)
                    st.step, jumped = jump_attempts[0][1], True
                continue
            state = problem.state()
            d_try = problem.grip_displacement
            if state.opening_change > STEP_SLACK or abs(d_try - st.d) > max_step:
                problem.restore(saved)
                st.rejected += 1
                st.tau *= max(0.2, STEP_TARGET / max(state.opening_change, abs(d_try - st.d) / max_step))
                continue
            failures = 0
            f_try = problem.force_per_unit()
            change = state.opening_change
            problem.commit()
            state = problem.state()
            st.step = d_try - st.d
            rec = record(result, state, False, f_try, d_try)
            if st.force > st.peak_f:
                st.peak_f, st.peak_d = st.force, st.d
            reason, separation = ended(state, past_peak=True)
            st.tau *= _growth(result, s.tangent_reuse, change)
            if on_accept is not None:
                on_accept(rec, st)
            if reason:
                break
            continue
        d_try = st.d + st.step
        if st.phase == "compress" and indentation > 0:
            d_try = max(d_try, -indentation)
        if problem.timed:
            problem.begin_time_step(abs(d_try - st.d) / cfg.speed)
        problem.set_grip(d_try, predictor=jump_attempts[0][0] if jumped else "tangent")
        # a relaxation jump refuses inverted states itself
        relaxing = jumped and jump_attempts[0][0] != "free"
        result = problem.relax() if relaxing else _checked(problem, problem.solve())
        st.newton_iterations += result.iterations
        st.factorizations += result.factorizations
        if not result.converged:
            problem.restore(saved)
            st.rejected += 1
            if jumped:
                jump_attempts.pop(0)
                if not jump_attempts:
                    reason = (f"unstable detachment at d = {st.d:.6g} mm: displacement control cannot "
                              f"follow it and the relaxation jumps failed ({result.reason})")
                    break
                st.step = jump_attempts[0][1]
                continue
            st.step *= 0.5
            if abs(st.step) < min_step:
                if problem.dynamic or problem.config.solver.on_unstable == "stop":
                    kind = "time steps" if problem.dynamic else "steps"
                    reason = f"{kind} collapsed at d = {st.d:.6g} mm during {st.phase} ({result.reason})"
                    break
                if st.phase == "retract":
                    log.info("steps collapsed at d = %.6g mm; trying a jump", st.d)
                    jump_attempts = _jump_attempts(problem, max_step)
                    st.step, jumped = jump_attempts[0][1], True
                    continue
                reason = f"steps collapsed at d = {st.d:.6g} mm during compression ({result.reason})"
                break
            continue
        state = problem.state()
        f_try = problem.force_per_unit()
        change = state.opening_change
        if state.opening_change > STEP_SLACK and abs(st.step) > min_step and not jumped:
            problem.restore(saved)
            st.rejected += 1
            st.step *= max(0.2, STEP_TARGET / state.opening_change)
            continue
        if (st.phase == "compress" and indentation == 0 and f_try < -preload * (1 + PRELOAD_TOL)
                and abs(st.step) > min_step):
            problem.restore(saved)
            st.rejected += 1
            frac = (-preload - st.force) / (f_try - st.force) if f_try != st.force else 0.5
            st.step *= min(max(frac, 0.1), 0.95)
            continue
        if problem.timed:
            st.viscous_energy += problem.end_time_step() * per_unit
        problem.commit()
        state = problem.state()  # the figures of the committed state (damage includes this step)
        previous_force = st.force
        # a step accepted at the smallest size although it broke the opening-change bound is a
        # jump too: the path is discontinuous there
        rec = record(result, state, jumped or change > STEP_SLACK, f_try, d_try)
        jumped = False
        if st.force > st.peak_f:
            st.peak_f, st.peak_d = st.force, st.d
        # softening: damage grows (also under a compressive force: a JKR-like contact peels at
        # its edge before the force turns tensile), or a tensile force falls
        if (arclength and st.phase == "retract"
                and (state.damaged_area > st.damaged_area or 0 < st.force < previous_force)):
            log.info("softening at d = %.6g mm: path-following from here", st.d)
            st.mode = "arclength"
        st.damaged_area = state.damaged_area
        if st.phase == "compress":
            if st.force < st.f_min:
                st.d_min, st.f_min = st.d, st.force
            if (st.d <= -indentation + 1e-12) if indentation > 0 else (st.force <= -preload * (1 - PRELOAD_TOL)):
                st.phase = "retract"
                st.step = abs(st.step)
        else:
            # (a jump lands past the peak even where a snap-back took d behind it)
            reason, separation = ended(state, past_peak=st.d > st.peak_d or rec.jump)
        if not reason and rec.phase == st.phase:
            grown = st.step * _growth(result, problem.config.solver.tangent_reuse, change)
            st.step = grown if abs(grown) <= max_step else math.copysign(max_step, grown)
        if on_accept is not None:
            on_accept(rec, st)
        if reason:
            break
    else:
        reason = f"step limit {MAX_STEPS} reached"

    st.elapsed += time.perf_counter() - t0
    return RunResult(
        completed=reason == "separated", reason=reason,
        pull_off_force=st.peak_f, pull_off_displacement=st.peak_d,
        max_compression_force=st.f_min, max_compression_displacement=st.d_min,
        separation_displacement=separation, steps=len(history), rejected_steps=st.rejected,
        newton_iterations=st.newton_iterations, factorizations=st.factorizations,
        wall_time=st.elapsed, history=history)
