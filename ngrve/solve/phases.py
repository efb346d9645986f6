"""The phases of the compress-retract loop, one step each, run by
:class:`ngrve.solve.protocol.Protocol` (``pr`` below: its problem, solver, state and the step
bookkeeping every phase shares: accept, reject, count, growth, jumps).

- :func:`displacement`: one step of compress, unload, retract or jump under grip control, from
  the tangent predictor (a jump: from its next predictor, by relaxation); ``unload`` (before a
  shear phase, ``loading.shear_unload``) retracts until the force has fallen to the one the
  shear phase holds, a step past it by more than the tolerance repeated shorter (the secant),
  as compression treats the preload;
- :func:`follow`: one path-following step of arc size tau, the grip displacement an unknown.

Step control: a step is cut (x CUT) when Newton fails; its size is ruled by the change of
effective separation of the bonded points in the cohesive range, measured against half the
peak opening (below the peak) or an eighth of the softening length (past it), so that the peak
and the softening branch are resolved: a converged step that changed some point by more than
STEP_SLACK times that bound is repeated, cut in proportion, and the next step aims at
STEP_TARGET of it (grown x GROWTH, up to ``loading.max_step``, after an easy step). The slack
keeps converged steps that overshoot the aim a little (the change is not linear in the step
size): with a hard bound at 1 (and aim 0.9) repeating those steps was a fifth of the nominal
run's factorisations. A path-following step is also repeated where its grip step exceeds
``loading.max_step``, and the next arc step aims at STEP_TARGET of that bound too: grown x
GROWTH regardless, 18 of the nominal wedge's 19 rejected steps were arc steps over it by
1.04-1.5x, every other step.
"""

from __future__ import annotations

import dataclasses
import logging
import math

from .arclength import path_constraint
from .relaxation import relax

log = logging.getLogger("ngrve.solve.protocol")  # the loop's log, whichever module writes it

STEP_TARGET = 0.8      # of the opening-change bound, aimed at by the next step
STEP_SLACK = 1.25      # x the bound: a converged step changing more is repeated smaller (of the
# nominal run's 51 rejected steps, 23 were over the bound and 16 of those by at most 1.25x)
ARC_COLLAPSE = 1e-2    # of the first arc step: path-following has collapsed below it
FIRST_STEP = 0.25      # x max_step: the first compression step, and the first arc step's grip step
CUT = 0.5              # step factor after a failed solve
SECOND_CUT = 0.25      # arc step factor after a second failure in a row
MIN_CUT = 0.2          # smallest factor of a step repeated for its opening change
PRELOAD_CUT = (0.1, 0.95)  # bounds of the factor of a step that overshot the preload
PAST_PEAK = 0.95       # x the peak force: a snap-back below it is jumped (solver.snap_back = "jump")


def displacement(pr) -> None:
    """One step of compress, retract or jump: the grip moves by ``step`` (a jump: by
    JUMP_STEP x max_step with its next predictor)."""
    st, p, cfg = pr.st, pr.problem, pr.loading
    saved = p.save()
    d_try = st.d + st.step
    if st.phase == "compress" and cfg.indentation > 0:
        d_try = max(d_try, -cfg.indentation)
    if p.timed:
        p.begin_time_step(abs(d_try - st.d) / cfg.speed)
    jumping = bool(st.jump_attempts)
    predictor = st.jump_attempts[0] if jumping else "tangent"
    pr.solver.set_grip(d_try, predictor=predictor)
    # a relaxation jump refuses inverted states itself
    result = (relax(p, pr.solver) if jumping and predictor != "free"
              else pr.checked(pr.solver.solve()))
    if jumping and predictor != "free" and result.converged and p.interface.traction_free():
        result = _land_free(pr, d_try, result)
    pr.count(result)
    if not result.converged:
        pr.reject(saved, result.reason)
        if jumping:
            st.jump_attempts.pop(0)
            if not st.jump_attempts and st.snap_jump:
                # no equilibrium to jump to from a snap-back: trace the unstable branch instead,
                # as solver.snap_back = "follow" would (the pull-off came before it)
                log.warning("snap-back at d = %.6g mm: no jump found (%s); following the unstable "
                            "branch to separation from here", st.d, result.reason)
                st.snap_jump, st.follow_snap_backs = False, True
                st.mode, st.tau, st.tau_min = "arclength", 0.0, -1.0
            elif not st.jump_attempts:
                st.reason = (f"unstable detachment at d = {st.d:.6g} mm: displacement control "
                             f"cannot follow it and the relaxation jumps failed ({result.reason})")
            return
        st.step *= CUT
        if abs(st.step) < pr.min_step:
            pr.collapsed(result)
        return
    with pr.timing.clock():
        figures = p.state()
    f_try = p.force_per_unit()
    change = figures.separation_change
    if change > STEP_SLACK and abs(st.step) > pr.min_step and not jumping:
        pr.reject(saved, "opening change over the bound")
        st.step *= max(MIN_CUT, STEP_TARGET / change)
        return
    goal = _force_goal(pr)
    if goal is not None and goal.overshot(f_try) and abs(st.step) > pr.min_step:
        pr.reject(saved, f"{goal.name} overshot")
        frac = (goal.target - st.force) / (f_try - st.force) if f_try != st.force else 0.5
        st.step *= min(max(frac, PRELOAD_CUT[0]), PRELOAD_CUT[1])
        return
    if p.timed:
        st.viscous_energy += p.end_time_step() * pr.per_unit
    previous_force = st.force
    # a step accepted at the smallest size although it broke the opening-change bound is a
    # jump too: the path is discontinuous there
    rec, figures = pr.accept(result, d_try, f_try, jumping or change > STEP_SLACK)
    st.jump_attempts, st.snap_jump = [], False
    _next_after_displacement(pr, rec, figures, previous_force)
    if not st.reason and rec.phase == st.phase:
        grown = st.step * pr.growth(result, change)
        st.step = grown if abs(grown) <= pr.max_step else math.copysign(pr.max_step, grown)
    pr.accepted(rec)


def _land_free(pr, d: float, relaxed):
    """A relaxation that ended with nothing inside the cohesive range (every bond broken)
    has reached the stress-free substrate up to its tolerance: land on it exactly (the
    Newton check of that state), keeping the relaxed state if that check fails."""
    p = pr.problem
    saved = p.save()
    pr.solver.set_grip(d, predictor="free")
    exact = pr.checked(pr.solver.solve())
    if not exact.converged:
        p.restore(saved)
        return relaxed
    return dataclasses.replace(exact, iterations=relaxed.iterations + exact.iterations,
                               factorizations=relaxed.factorizations + exact.factorizations)


@dataclasses.dataclass(frozen=True)
class ForceGoal:
    """The force (N per unit) at which a displacement phase ends: reached once the force has
    passed ``reached_at`` in the direction it moves (``sense``: -1 falling, +1 rising); a step
    that takes it past ``overshot_at`` is repeated shorter, aimed at ``target`` by the secant."""

    name: str
    target: float
    reached_at: float
    overshot_at: float
    sense: int

    def reached(self, force: float) -> bool:
        return self.sense * (force - self.reached_at) >= 0

    def overshot(self, force: float) -> bool:
        return self.sense * (force - self.overshot_at) > 0


def _force_goal(pr) -> ForceGoal | None:
    """The force goal of the phase under way: compression to the preload (within
    ``preload_tolerance`` of it), the unloading before a shear phase to the force that phase
    holds (within ``preload_tolerance`` x the compressive force at the end of the compression);
    None for compression to an indentation and the other phases."""
    st, cfg = pr.st, pr.loading
    if st.phase == "compress" and cfg.indentation == 0:
        return ForceGoal("preload", -cfg.preload, -cfg.preload * (1 - cfg.preload_tolerance),
                         -cfg.preload * (1 + cfg.preload_tolerance), -1)
    if st.phase == "unload":
        tol = cfg.preload_tolerance * abs(st.f_min)
        return ForceGoal("unload", st.normal_force, st.normal_force - tol, st.normal_force + tol, 1)
    return None


def _next_after_displacement(pr, rec, figures, previous_force: float) -> None:
    """The phase after an accepted displacement step: follow once the retract branch
    softens, retract once compression reached the preload (or the indentation), done once
    separated."""
    st, cfg = pr.st, pr.loading
    # softening: damage grows (also under a compressive force: a JKR-like contact peels at
    # its edge before the force turns tensile), or a tensile force falls
    if (pr.settings.method == "arclength" and st.phase == "retract"
            and (figures.damaged_area > st.damaged_area or 0 < st.force < previous_force)):
        log.info("softening at d = %.6g mm: path-following from here", st.d)
        st.mode = "arclength"
    st.damaged_area = figures.damaged_area
    if st.phase == "compress":
        if st.force < st.f_min:
            st.d_min, st.f_min = st.d, st.force
        reached = (st.d <= -cfg.indentation + 1e-12 if cfg.indentation > 0
                   else _force_goal(pr).reached(st.force))
        if reached and cfg.shear_unload > 0:
            # the force the shear phase holds, reached by unloading first (loading.shear_unload)
            st.phase, st.step = "unload", pr.max_step * FIRST_STEP
            st.normal_force = (1 - cfg.shear_unload) * st.force
        elif reached and cfg.shear_travel > 0:
            st.phase, st.step = "shear", pr.max_step * FIRST_STEP
        elif reached:
            st.phase = "retract"
            st.step = abs(st.step)
    elif st.phase == "unload":
        if _force_goal(pr).reached(st.force):
            st.phase, st.step = "shear", pr.max_step * FIRST_STEP
    else:
        # (a jump lands past the peak even where a snap-back took d behind it)
        pr.end_if_separated(figures, past_peak=st.d > st.peak_d or rec.jump)


def follow(pr) -> None:
    """One path-following step of size tau."""
    st, p = pr.st, pr.problem
    saved = p.save()
    if pr.constraint is None:
        pr.constraint = path_constraint(p, pr.settings.arc_constraint)
    if st.tau <= 0 or (pr.constraint.kind == "riks" and pr.constraint.direction is None):
        # entering (or resuming a file without the constraint's state): the first arc step
        # is the constraint's change along a FIRST_STEP x max_step tangent step
        tau0 = pr.constraint.initial_tau(pr.solver, pr.max_step * FIRST_STEP)
        if st.tau <= 0:
            st.tau = tau0
    if st.tau_min < 0:
        st.tau_min = st.tau * ARC_COLLAPSE
    result = pr.checked(pr.solver.solve_along(pr.constraint, st.tau))
    pr.count(result)
    if not result.converged:
        pr.reject(saved, result.reason)
        st.arc_failures += 1
        st.tau *= CUT if st.arc_failures == 1 else SECOND_CUT  # a second failure: cut harder
        if st.tau < st.tau_min:
            if pr.settings.on_unstable == "stop":
                st.reason = f"path-following steps collapsed at d = {st.d:.6g} mm ({result.reason})"
                return
            log.info("path-following stalled at d = %.6g mm (%s); trying a jump", st.d, result.reason)
            pr.jump_off_path()
        return
    with pr.timing.clock():
        figures = p.state()
    d_try = p.grip_displacement
    change = figures.separation_change
    if change > STEP_SLACK or abs(d_try - st.d) > pr.max_step:
        pr.reject(saved, f"opening change {change:.3g}, grip step {abs(d_try - st.d) / pr.max_step:.3g} "
                            "of their bounds")
        st.tau *= max(MIN_CUT, STEP_TARGET / max(change, abs(d_try - st.d) / pr.max_step))
        return
    st.arc_failures = 0
    f_try = p.force_per_unit()
    st.step = d_try - st.d
    rec, figures = pr.accept(result, d_try, f_try, False)
    pr.end_if_separated(figures, past_peak=True)
    if (not st.reason and pr.settings.snap_back == "jump" and not st.follow_snap_backs
            and st.step < 0 and 0 < st.force < PAST_PEAK * st.peak_f):
        # the path turns back well past its peak: unstable under grip control, which jumps
        log.info("snap-back at d = %.6g mm, force %.3g of the peak: jumping", st.d,
                 st.force / st.peak_f)
        pr.jump_off_path()
        st.snap_jump = True
    else:  # the grip step is bounded too (by max_step): aim below both bounds
        st.tau *= pr.growth(result, max(change, abs(st.step) / pr.max_step))
    pr.accepted(rec)
