"""The shear phase: the grip moves sideways at a held normal grip, and its traction figures.

After the preload (``loading.shear_travel`` > 0) the grip moves along the in-plane direction
theta (``loading.shear_direction``) by the travel t (mm), in steps of the travel (phase
``shear``), with the normal grip either held at the preload's displacement d
(``loading.normal_control = "displacement"``) or moved so that the normal force stays at the
preload's last force F_0 (``"force"``, mixed control): d is then an unknown of each step,
closed by the constraint c(U) = F(U) - F_0 = 0 (:class:`NormalForce`) in the bordered Newton
system of path-following (:class:`ngrve.solve.newton.Bordered`), solved to
|c| <= CONSTRAINT_TOL |F_0| (|F_c|, the compression's largest force, where F_0 = 0). With
``loading.shear_unload`` > 0 the grip first unloads (phase ``unload``,
:mod:`ngrve.solve.phases`) to F_0 = (1 - shear_unload) F_c, which the travel then holds; then, as ``loading.after_shear`` says, back to t = 0 (phase ``reverse``, the
hysteresis), and the run stops ("sheared") or retracts and pulls off as without shear.

Each step: the grip moved to t + dt with the tangent predictor (:meth:`Solver.set_travel`),
damped Newton at fixed grip; a failed solve is cut (x CUT) down to ``min_step``; a step that
changed a bonded point's effective separation by more than STEP_SLACK of its bound is repeated
smaller (the cohesive bound of :mod:`ngrve.solve.phases`). The next step grows x GROWTH after an
easy step, up to ``loading.max_step``, and aims to change the slipping share of the contact
area by at most SLIP_CHANGE, so that the onset of gross sliding, where the stick zone vanishes,
is resolved by steps that are not repeated.

Traction figures (:func:`traction_summary`, in the history summary; F_t tangential force along
the travel, F_n = -force the compressive normal force, both per pillar / per probe, N):

- gross sliding: a step of the forward travel whose slip area is at least GROSS_SLIDING of the
  contact area (friction on, some contact); its onset, the first such step;
- static traction: the largest F_t of the forward travel up to the onset (the whole travel
  where the contact never slides as a whole); its travel, and the apparent static friction
  coefficient F_t / F_n at that step;
- sliding traction: the mean F_t over the steps of gross sliding after the onset, and the
  apparent sliding coefficient, the mean of F_t / F_n there (NaN without gross sliding).
"""

from __future__ import annotations

import math

import numpy as np

import ngsolve as ng

from .phases import CUT, FIRST_STEP, MIN_CUT, STEP_SLACK, STEP_TARGET

SHEARED = "sheared"    # the end reason of a run that stops after its shear phase
GROSS_SLIDING = 0.99   # of the contact area slipping: gross sliding
SLIP_CHANGE = 0.2      # largest change of the slipping share of the contact aimed at per step


def step(pr) -> None:
    """One step of the travel (``shear``: towards ``loading.shear_travel``; ``reverse``: back
    towards 0)."""
    st, p, cfg = pr.st, pr.problem, pr.loading
    saved = p.save()
    target = cfg.shear_travel if st.phase == "shear" else 0.0
    t_try = st.travel + st.step
    t_try = min(t_try, target) if st.phase == "shear" else max(t_try, target)
    pr.solver.set_travel(t_try)
    if cfg.normal_control == "force":
        if math.isnan(st.normal_force):  # the force of the preload's last step, held
            st.normal_force = st.force
        force = NormalForce(p, st.normal_force * p.fraction)
        # the constraint's scale: the held force, or the compression's where that is 0 (an
        # adhesive contact unloaded to zero normal force, loading.shear_unload = 1)
        scale = abs(force.target) or abs(st.f_min) * p.fraction
        result = pr.checked(pr.solver.solve_along(force, scale))
    else:
        result = pr.checked(pr.solver.solve())
    pr.count(result)
    if not result.converged:
        pr.reject(saved, result.reason)
        st.step *= CUT
        if abs(st.step) < pr.min_step:
            st.reason = (f"steps collapsed at travel {st.travel:.6g} mm during {st.phase} "
                         f"({result.reason})")
        return
    with pr.timing.clock():
        figures = p.state()
    change = figures.separation_change
    if change > STEP_SLACK and abs(st.step) > pr.min_step:
        pr.reject(saved, "opening change over the bound")
        st.step *= max(MIN_CUT, STEP_TARGET / change)
        return
    before = _slipping_share(pr.history[-1] if pr.history else None)
    f_n, f_t = p.forces_per_unit()
    rec, figures = pr.accept(result, p.grip_displacement, f_n, False, travel=t_try,
                             tangential_force=f_t)
    slip_change = abs(_slipping_share(rec) - before) / SLIP_CHANGE
    if t_try == target:
        _after_travel(pr)
    else:
        grown = st.step * pr.growth(result, max(change, slip_change))
        st.step = grown if abs(grown) <= pr.max_step else math.copysign(pr.max_step, grown)
    pr.accepted(rec)


def _slipping_share(record) -> float:
    """Slip area / contact area of a step record (0 without contact or friction)."""
    if record is None:
        return 0.0
    contact = record.stick_area + record.slip_area
    return record.slip_area / contact if contact > 0 else 0.0


def _after_travel(pr) -> None:
    """The phase after the travel's end: reverse, retract, or stop (``loading.after_shear``)."""
    st, after = pr.st, pr.loading.after_shear
    if st.phase == "shear" and after in ("reverse", "reverse_pull"):
        st.phase, st.step = "reverse", -pr.max_step * FIRST_STEP
        return
    if after in ("pull", "reverse_pull"):
        st.phase, st.step = "retract", pr.max_step * FIRST_STEP
    else:
        st.reason = SHEARED


class NormalForce:
    """The mixed-control constraint of the shear phase: c(U) = F(U) - F_0 (N of the cell), F the
    normal grip force <R(U), e> (:meth:`AdhesionProblem.force`), its gradient K(U) e by central
    differences of the residual along e (a step of FORCE_STEP mm; the residual is piecewise
    smooth, so the difference is exact to round-off away from kinks). The interface of
    :mod:`ngrve.solve.arclength`'s constraints, for :meth:`Solver.solve_along`."""

    kind = "force"
    FORCE_STEP = 1e-7  # mm

    def __init__(self, problem, target: float):
        self.problem = problem
        self.target = target
        vec = problem.field.gfu.vec
        self._r = vec.CreateVector()
        self._shifted = vec.CreateVector()
        self._minus = vec.CreateVector()
        self.d_n = problem.grip_displacement
        self.U_n = vec.CreateVector()  # where a failed solve goes back to (solve_bordered)

    def begin(self) -> None:
        self.d_n = self.problem.grip_displacement
        self.U_n.data = self.problem.field.gfu.vec

    def predict(self, tau: float) -> float:
        """No predictor of its own: the step starts where the travel's predictor left it."""
        return self.problem.grip_displacement

    def residual_and_gradient(self, tau: float):
        p = self.problem
        vec, e, h = p.field.gfu.vec, p.grip_indicator.vec, self.FORCE_STEP
        p.form.Apply(vec, self._r)
        force = ng.InnerProduct(self._r, e)
        self._shifted.data = vec + h * e
        p.form.Apply(self._shifted, self._r)
        self._shifted.data = vec - h * e
        p.form.Apply(self._shifted, self._minus)
        self._r.data -= self._minus
        return force - self.target, self._r.FV().NumPy() / (2 * h)

    def accept(self) -> str:
        return ""

    def checkpoint(self) -> dict:
        return {}

    def load_checkpoint(self, data) -> None:
        pass


def traction_summary(history) -> dict[str, float]:
    """The traction figures of a run's step records (module docstring; N, mm, 1)."""
    forward = [r for r in history if r.phase == "shear"]
    nan = math.nan
    out = {"static_traction": nan, "static_traction_travel": nan, "static_friction_coefficient": nan,
           "sliding_onset_travel": nan, "sliding_traction": nan, "sliding_friction_coefficient": nan}
    if not forward:
        return out
    sliding = [r.slip_area > 0 and r.slip_area >= GROSS_SLIDING * (r.stick_area + r.slip_area)
               for r in forward]
    onset = sliding.index(True) if any(sliding) else len(forward) - 1
    peak = max(forward[:onset + 1], key=lambda r: r.tangential_force)
    out.update(static_traction=peak.tangential_force, static_traction_travel=peak.travel,
               static_friction_coefficient=_coefficient(peak))
    steady = [r for r, s in zip(forward[onset:], sliding[onset:]) if s]
    if steady:
        out.update(sliding_onset_travel=forward[onset].travel,
                   sliding_traction=float(np.mean([r.tangential_force for r in steady])),
                   sliding_friction_coefficient=float(np.mean([_coefficient(r) for r in steady])))
    return out


def _coefficient(record) -> float:
    """F_t / F_n of a step (F_n = -force, compressive positive; NaN without compression)."""
    return record.tangential_force / -record.force if record.force < 0 else math.nan
