"""The compress-retract protocol as explicit phases, with adaptive steps.

Starting at first contact (grip displacement d = 0 mm; the approach is free rigid motion), the
grip moves towards the surface (d < 0) until the compressive force reaches the preload (N per
pillar or per probe; hit within loading.preload_tolerance) or d reaches -indentation, then away from it until
the surfaces have separated: the force is back to zero (|F| <= SEPARATION_TOL x the larger of
the pull-off force and the preload) and no bonded interface point is inside the cohesive range.

Phases (:attr:`ProtocolState.stage`), each one kind of step:

- ``compress``: displacement control towards the surface, tangent predictor + damped Newton;
- ``retract``: displacement control away from it; once the retract branch softens (damage
  grows, or a tensile force falls) and ``solver.method = "arclength"``, ``follow``;
- ``follow``: path-following (:mod:`ngrve.solve.arclength`), the grip displacement an unknown;
  where its arc step has been cut below ARC_COLLAPSE of its first one, the discrete path
  breaks up (the last ligament, a few quadrature points wide, snaps; on the nominal wedge every
  step that small was one of that stall, the force within 0.5% over it, at 6, 8 and 10 el/r),
  and the protocol jumps; with ``solver.snap_back = "jump"`` (the default) it also jumps where
  an accepted arc step turned back in grip displacement (a snap-back: under grip control the
  state there is unstable and the grip's body snaps) with the force below PAST_PEAK of its
  peak, so that the pull-off (the largest force, which comes before) is not missed by a dip
  on the way to it; "follow" traces the unstable branch to separation;
- ``jump``: a grip step of JUMP_STEP x max_step over an unstable stretch, flagged in the
  history: straight to the stress-free substrate where that is possible (an exact equilibrium,
  nothing inside the cohesive range, and the energy stored suffices to break every bond left),
  else by pseudo-time relaxation (:mod:`ngrve.solve.relaxation`) from a rigid-translation
  predictor, then from the tangent predictor; if all fail the run stops and says where.
  Where the force of the last accepted step is the largest so far (steps collapsed on the
  rising branch, as on fine rim meshes before the peak), the relaxations come first and the
  stress-free substrate last; a relaxation that ends with nothing inside the cohesive range
  lands on the stress-free substrate exactly.
  Displacement control jumps too, where its steps collapse below ``min_step`` on the retract
  branch;
- ``unload`` (``loading.shear_unload`` > 0): after the preload, grip-displacement steps away
  from the surface until the force has fallen to the one the shear phase holds;
- ``shear`` and ``reverse`` (``loading.shear_travel`` > 0): after the preload, the grip moves
  sideways by the travel and, where asked, back, the normal grip held (:mod:`ngrve.solve.shear`);
  then the run stops ("sheared") or retracts as above (``loading.after_shear``);
- ``done``: separated, or stopped with a reason.

The steps of each phase, and the step control (cuts, the opening-change bound, growth), are in
:mod:`ngrve.solve.phases` (constants named there); time by phase and kind of work in
:mod:`ngrve.solve.profile`.

Every step is accepted on one path (:meth:`Protocol.accept`: commit the interface history,
record the step, update the peak), after which the phase decides what comes next. The external
work done by the grip, W = int F dd (N mm per pillar / per probe), is integrated by the
trapezoidal rule over accepted steps, with the tangential work int F_t dt of a shear phase; with
the bulk elastic energy, the interface potential (friction's included) and the dissipated
cohesive and frictional energies it closes the energy balance of a path without jumps.

All loop state is in :class:`ProtocolState`, a flat record of numbers, and the arrays of
:meth:`Protocol.checkpoint` (problem, path constraint, kept tangent): a run checkpointed after
any accepted step and resumed from it (:mod:`ngrve.simulate`) continues as the uninterrupted one
(bit for bit with one thread).
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from dataclasses import asdict, dataclass, field
from typing import Callable

from . import phases, shear
from .arclength import path_constraint
from .phases import FIRST_STEP, PAST_PEAK, STEP_TARGET  # noqa: F401 (PAST_PEAK: the studies' import)
from .profile import Profile
from .solver import Solver

log = logging.getLogger(__name__)

SEPARATION_TOL = 1e-3  # x max(pull-off, preload): the force is back to zero
JUMP_STEP = 0.25       # x max_step: the grip step of a jump
GROWTH = 1.5           # step factor after an easy step
EASY_ITERATIONS = 4    # Newton iterations of an easy step (without tangent reuse)
EASY_TANGENTS = 2      # fresh tangents of an easy step (with tangent reuse)
CONTACT_ITERATIONS = 15  # Newton iterations of an easy compression step (see Protocol.growth)
MIN_STEP = 1e-3        # x max_step: displacement steps have collapsed below it
MIN_TIME_STEP = 1e-7   # x max_step: time steps (dynamic, viscous) shrink until inertia or
# viscosity carries the body through an unstable detachment
UNSEPARATED = (2.0, 50.0)  # not separated by d = 2 |d_min| + 50 x the separation opening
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
    travel: float = 0.0          # mm, sideways grip displacement along loading.shear_direction
    tangential_force: float = 0.0  # N per pillar / per probe, along the travel, resisting it positive
    stick_area: float = 0.0      # mm^2 per pillar / per probe: in contact and sticking (friction)
    slip_area: float = 0.0       # mm^2 per pillar / per probe: in contact and slipping
    friction_dissipation: float = 0.0  # N mm per pillar / per probe, since first contact
    # tangential_force by origin (N per unit; AdhesionProblem.traction_parts), runs with a shear phase
    traction_friction: float = 0.0
    traction_contact: float = 0.0  # normal pressure on side walls and rims: interlocking
    traction_cohesive: float = 0.0

@dataclass
class ProtocolState:
    """Where the loop stands after an accepted step (plain numbers; see module docstring).
    Fields added after schema 0.2 was first written have defaults that reproduce the older
    behaviour on resume."""

    phase: str = "compress"        # the grip's motion: "compress" | "unload" | "retract" | "shear" | "reverse"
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
    tau_min: float = -1.0          # arc step below which path-following has collapsed (< 0: unset)
    arc_failures: int = 0          # failed arc steps in a row
    jump_attempts: list = field(default_factory=list)  # predictors still to try in a jump
    snap_jump: bool = False        # the jump under way leaves a snap-back of path-following
    follow_snap_backs: bool = False  # a snap-back's jump failed: later snap-backs are followed
    reason: str = ""               # why the run ended ("" while it goes on)
    separation: float = math.nan   # mm, grip displacement at separation
    travel: float = 0.0            # mm, sideways grip displacement of the last accepted step
    tangential_force: float = 0.0  # N per unit, of the last accepted step
    normal_force: float = math.nan  # N per unit, held in the shear phase (normal_control = "force"; the unload's target)
    # wall time (s) by phase and kind of work, and tries and accepted steps by phase
    profile: dict = field(default_factory=dict)

    @property
    def stage(self) -> str:
        """The phase of the next step: compress | shear | reverse | retract | follow | jump |
        done."""
        if self.reason:
            return "done"
        if self.jump_attempts:
            return "jump"
        return "follow" if self.mode == "arclength" else self.phase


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
    profile: dict = field(default_factory=dict, repr=False)  # see Protocol.profile
    traction: dict = field(default_factory=dict)  # shear figures (ngrve.solve.shear.traction_summary)

    def summary(self) -> dict:
        d = asdict(self)
        d.pop("history")
        d.pop("profile")
        d.update(d.pop("traction"))
        return d


def free_state_reachable(problem, d: float) -> bool:
    """Whether a jump from the current (converged) state to the stress-free substrate at grip
    displacement d is possible: that state is an exact equilibrium (no interface point inside
    the cohesive range: :meth:`Interface.traction_free`) and its energy, every bond broken (w
    per bonded area), does not exceed the current total energy (the energy stored suffices to
    break what still holds; a dynamic snap with energy to spare runs through to separation).
    The state is left unchanged."""
    if problem.config.cohesive.activation == "none":
        return False
    saved = problem.save()
    elastic, interface = problem.energies()
    state = problem.state()
    current = elastic + interface + state.dissipated_energy
    problem.move_grip(d, "free")
    free = problem.interface.traction_free()
    problem.restore(saved)
    return free and problem.law.work * state.bonded_area <= current


def jump_attempts(problem, d: float, rising: bool = False) -> list[str]:
    """Predictors tried, in order, to jump to grip displacement d from the current state:
    the stress-free substrate ("free") where a jump to it is possible
    (:func:`free_state_reachable`), then relaxation from a rigid translation, then from the
    tangent predictor. ``rising`` (the current force the largest so far): the stress-free
    substrate last, after the relaxations, which find the nearest equilibrium."""
    attempts = ["rigid", "tangent"]
    if free_state_reachable(problem, d):
        attempts.insert(len(attempts) if rising else 0, "free")
    return attempts


class Protocol:
    """The compress-retract loop on ``problem`` (an :class:`~ngrve.physics.adhesion.
    AdhesionProblem`); ``callback`` receives every accepted step, ``on_accept(record, state)``
    too, with the state from which the loop continues (for checkpoints). To resume, pass the
    ``state`` and ``history`` of a checkpoint and :meth:`load_checkpoint` its arrays. The
    steps of the phases are :mod:`ngrve.solve.phases`; they share this loop's bookkeeping
    (:meth:`accept`, :meth:`reject`, :meth:`count`, :meth:`checked`, :meth:`growth`, the jumps
    and the end of the run)."""

    def __init__(self, problem, callback: Callable[[StepRecord], None] | None = None,
                 min_step: float | None = None, state: ProtocolState | None = None,
                 history: list[StepRecord] | None = None,
                 on_accept: Callable[[StepRecord, ProtocolState], None] | None = None):
        self.problem = problem
        self.solver = Solver(problem)
        self.callback, self.on_accept = callback, on_accept
        cfg = problem.config
        self.loading, self.settings = cfg.loading, cfg.solver
        self.max_step = self.loading.max_step
        self.min_step = min_step or self.max_step * (MIN_TIME_STEP if problem.timed else MIN_STEP)
        self.per_unit = 1.0 / problem.fraction
        self.history = list(history or [])
        self.st = state or ProtocolState(step=-self.max_step * FIRST_STEP)
        self.st.steps = len(self.history)
        self.constraint = None  # the path constraint, made on entering "follow"
        self._t0 = 0.0  # wall clock at the start of run()
        self.timing = Profile(self.st.profile, self.solver.linear.timings)

    # --- checkpoints -------------------------------------------------------------------------
    def checkpoint(self) -> dict:
        """The arrays a resume needs besides the state: the problem's, the path constraint's and
        the linear solver's (its kept tangent)."""
        out = self.problem.checkpoint()
        out.update(self.solver.checkpoint())
        if self.constraint is not None:
            out.update(self.constraint.checkpoint())
        return out

    def load_checkpoint(self, arrays) -> None:
        p = self.problem
        p.load_checkpoint(arrays)
        if self.st.mode == "arclength":
            self.constraint = path_constraint(p, self.settings.arc_constraint)
            self.constraint.load_checkpoint(arrays)
        self.solver.load_checkpoint(arrays)

    # --- the loop ----------------------------------------------------------------------------
    def run(self) -> RunResult:
        st = self.st
        self._t0 = time.perf_counter()
        steps = {"compress": phases.displacement, "unload": phases.displacement,
                 "retract": phases.displacement,
                 "jump": phases.displacement, "follow": phases.follow,
                 "shear": shear.step, "reverse": shear.step}
        while st.stage != "done":
            if len(self.history) >= MAX_STEPS:
                st.reason = f"step limit {MAX_STEPS} reached"
                break
            stage, before = st.stage, len(self.history)

            def one_try() -> int:
                steps[stage](self)
                return len(self.history) - before

            self.timing.run_try(stage, one_try)
        st.elapsed += time.perf_counter() - self._t0
        return RunResult(
            completed=st.reason in ("separated", shear.SHEARED), reason=st.reason,
            pull_off_force=st.peak_f, pull_off_displacement=st.peak_d,
            max_compression_force=st.f_min, max_compression_displacement=st.d_min,
            separation_displacement=st.separation, steps=len(self.history),
            rejected_steps=st.rejected, newton_iterations=st.newton_iterations,
            factorizations=st.factorizations, wall_time=st.elapsed, history=self.history,
            profile=self.timing.table(),
            traction=shear.traction_summary(self.history) if self.loading.shear_travel > 0 else {})

    # --- what the phases share ---------------------------------------------------------------
    def checked(self, result):
        """A converged result whose state has an inverted element counts as failed (the step is
        then cut)."""
        if result.converged and not self.problem.admissible():
            log.info("converged to a state with an inverted element: rejected")
            return dataclasses.replace(result, converged=False, reason="inverted_element")
        return result

    def count(self, result) -> None:
        self.st.newton_iterations += result.iterations
        self.st.factorizations += result.factorizations

    def reject(self, saved, why: str) -> None:
        self.problem.restore(saved)
        self.st.rejected += 1
        log.debug("step rejected at d = %.6g mm (%s): %s", self.st.d, self.st.phase, why)

    def jump_off_path(self) -> None:
        """Leave path-following (back to displacement control, the constraint dropped) and jump
        from the last accepted state."""
        st = self.st
        st.mode, st.tau, st.tau_min, self.constraint = "displacement", 0.0, -1.0, None
        self.start_jump()

    def start_jump(self) -> None:
        """Jump from the last accepted state. Where its force is the largest so far (the path
        still rising: steps collapsed before the peak), the nearest equilibrium (relaxation)
        is tried before the stress-free substrate, which would skip the rest of the rise."""
        st = self.st
        st.step = self.max_step * JUMP_STEP
        st.jump_attempts = jump_attempts(self.problem, self.problem.grip_displacement + st.step,
                                         rising=st.force > 0 and st.force >= st.peak_f)

    def collapsed(self, result) -> None:
        """Displacement steps have collapsed below min_step: jump (retract), or stop."""
        st, p = self.st, self.problem
        if p.dynamic or self.settings.on_unstable == "stop":
            kind = "time steps" if p.dynamic else "steps"
            st.reason = f"{kind} collapsed at d = {st.d:.6g} mm during {st.phase} ({result.reason})"
        elif st.phase == "retract":
            log.info("steps collapsed at d = %.6g mm; trying a jump", st.d)
            self.start_jump()
        else:
            during = "compression" if st.phase == "compress" else st.phase
            st.reason = f"steps collapsed at d = {st.d:.6g} mm during {during} ({result.reason})"

    def growth(self, result, change: float) -> float:
        """Factor for the next step after an accepted one: x GROWTH after an easy step (<=
        EASY_ITERATIONS Newton iterations, or with tangent reuse <= EASY_TANGENTS factorisations
        in the Newton loop: the predictor's do not count, nor the cheap iterations with a kept
        tangent), else x 1; never more
        than the opening-change bound allows (``change`` of this step, 1 = at the bound:
        x STEP_TARGET / change), so that a grown step is not rejected by that bound next.

        A compression step to an indentation is easy up to CONTACT_ITERATIONS Newton
        iterations: each one moves the contact front, and Newton's iterations go to finding its
        new active set, whatever the step size (JKR probe, 2.5 el/r: 11.9 iterations per step
        at 5 um steps, 12.6 at steps grown to 20 um), so the counts above never let it grow
        (220 steps of 5 um to the 1.1 mm indentation; grown, 57 steps, the same pull-off to 5
        digits). Its accuracy is bounded by the opening change and where the points touched
        (:mod:`ngrve.physics.interface`), not by the step, and the last step is cut to the
        indentation exactly. Compression to a preload keeps the counts above: where its last
        step lands within the preload's tolerance (loading.preload_tolerance) sets the bonded area, and
        grown steps moved the pull-offs by up to 0.2% (the axisymmetric rim-band family at
        7 um, the 3.5 um default row: 8e-4).

        Counted in Newton iterations (Krylov solves, or no tangent reuse), a retract step that
        still presses (force < 0: the contact unloads) is easy up to CONTACT_ITERATIONS too:
        its count is the contact set's, not the step's (Table 2 configuration 7 on the wedge,
        backing contact meshed, Krylov solves: 6-8 iterations at 9.6e-6 mm steps as at larger
        ones, so that the steps never grew from the preload's last, secant-cut step: 49 steps
        in 35 min for 0.1 um of grip travel at 88k DOFs). With tangent reuse the fresh
        tangents count, which those steps keep at 0-2."""
        reuse = self.settings.tangent_reuse
        if self.st.phase == "compress" and self.loading.indentation > 0:
            easy = result.iterations <= CONTACT_ITERATIONS
        elif self.solver.method == "krylov" or reuse <= 0:
            unloading = self.st.phase in ("unload", "retract") and self.st.force < 0
            easy = result.iterations <= (CONTACT_ITERATIONS if unloading else EASY_ITERATIONS)
        else:
            easy = result.factorizations - result.predicted <= EASY_TANGENTS
        grow = GROWTH if easy else 1.0
        return min(grow, STEP_TARGET / change) if change > 0 else grow

    def accept(self, result, d_new: float, f_new: float, jump: bool,
               travel: float | None = None, tangential_force: float = 0.0):
        """Accept the converged state: commit the interface history, record the step, update
        the peak. ``travel`` and ``tangential_force``: of a shear step (default: the travel
        unchanged; a run with a shear phase measures the tangential force of every step).
        Returns (record, interface figures of the committed step)."""
        st, p = self.st, self.problem
        t_new = st.travel if travel is None else travel
        parts = {}
        if self.loading.shear_travel > 0:
            if travel is None:
                tangential_force = p.forces_per_unit()[1]
            parts = p.traction_parts()  # of the converged state, before its commit
        with self.timing.clock():
            p.commit()
            figures = p.state()  # of the committed state (damage includes this step)
            elastic, interface = p.energies()
            kinetic, lowest = p.kinetic_energy(), p.lowest_z()
            friction = p.friction_state()
        st.external_work += (0.5 * (st.force + f_new) * (d_new - st.d)
                             + 0.5 * (st.tangential_force + tangential_force) * (t_new - st.travel))
        u = self.per_unit
        sliding = ((friction.stick_area * u, friction.slip_area * u, friction.dissipated_energy * u)
                   if friction is not None else (0.0, 0.0, 0.0))
        rec = StepRecord(len(self.history), st.phase, d_new, f_new, st.step, result.iterations,
                         result.factorizations, result.residual,
                         st.elapsed + time.perf_counter() - self._t0, figures.contact_area * u,
                         figures.bonded_area * u, figures.damaged_area * u, figures.dissipated_energy * u,
                         elastic * u, interface * u, st.external_work, jump,
                         kinetic * u, st.viscous_energy, lowest, t_new, tangential_force, *sliding,
                         parts.get("friction", 0.0), parts.get("contact", 0.0),
                         parts.get("cohesive", 0.0))
        self.history.append(rec)
        st.d, st.force, st.steps = d_new, f_new, len(self.history)
        st.travel, st.tangential_force = t_new, tangential_force
        if self.callback is not None:
            self.callback(rec)
        if st.force > st.peak_f:
            st.peak_f, st.peak_d = st.force, st.d
        return rec, figures

    def accepted(self, rec) -> None:
        if self.on_accept is not None:
            self.on_accept(rec, self.st)

    def end_if_separated(self, figures, past_peak: bool) -> None:
        """Separated when the force is back to zero and no bonded point is open (``past_peak``:
        and d beyond the peak; path-following may meet separation behind it, after a
        snap-back); given up when d is far beyond any separation."""
        st = self.st
        if (past_peak and abs(st.force) <= SEPARATION_TOL * max(st.peak_f, -st.f_min)
                and figures.open_bonded_area == 0.0):
            st.reason, st.separation = "separated", st.d
        elif st.d > UNSEPARATED[0] * abs(st.d_min) + UNSEPARATED[1] * self.problem.law.separation_opening:
            st.reason = f"not separated by d = {st.d:.6g} mm"


def run_protocol(problem, callback: Callable[[StepRecord], None] | None = None,
                 min_step: float | None = None) -> RunResult:
    """Run compression and retraction on ``problem`` from first contact."""
    return Protocol(problem, callback, min_step).run()
