"""Inverse design: the pillars (r, h/r, s/r) that best meet an objective on one tissue under a
strain limit, from a surrogate fitted to a design map and verified by a fresh, finer run.

Surrogate (:class:`Surrogate`): radial-basis interpolation (``scipy.interpolate.RBFInterpolator``,
thin-plate spline) in x = (ln r, ln h/r, ln s/r, ln E) of

- y_F = ln(pull-off stress / E*) (the dimensionless adhesion, smooth in ln E),
- y_e = ln(lambda_max - 1), lambda_max = max(stretch at the preload, stretch at the peak), the
  tissue's peak principal strain,
- y_ok = 1 where the run reached separation, 0 where it failed or stopped early (the feasible
  region: y_ok >= 1/2),

fitted to every map point (failed points only in y_ok). A design is feasible when it lies in the
bounds, its predicted strain is at most ``max_strain`` and y_ok >= 1/2. Objectives
(:data:`OBJECTIVES`):

- ``max-adhesion`` / ``min-adhesion``: the pull-off stress, over the points that separated;
- ``min-strain``: the least tissue deformation, the neural electrode's criterion of the paper's
  Sec. 4 ("contact with little local deformation"): y_e = ln(lambda_pre - 1), lambda_pre the
  tissue's peak principal stretch at the preload (:func:`ngrve.design.maps.preload_strain`), and
  y_ok = 1 where the run reached the preload, separated or not: the compression is solved where
  the detachment is not (on the 1.4 kPa tissue no map run separates: strength 14 E*, the tissue
  stretched beyond what its elements follow), so a design is found there. The strain limit then
  bounds the same preload strain; the pull-off is predicted where at least 5 points separated
  (NaN otherwise).

The optimum of the surrogate is found by
``scipy.optimize.differential_evolution`` (global, seeded: reproducible) with the constraints as
``NonlinearConstraint``s, polished by its own local search, and checked against the best map
point in the bounds. :func:`verify` runs the optimum at ``mesh.fidelity = "reference"`` and reports
predicted against computed figures.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import RBFInterpolator
from scipy.optimize import NonlinearConstraint, differential_evolution

from ngrve import tissues
from ngrve.config import ConfigError
from ngrve.design.maps import NOMINAL, peak_strain, preload_strain

log = logging.getLogger(__name__)



@dataclass(frozen=True)
class Objective:
    """What a design optimises: the figure ``figure`` of a map point (``pull_off_stress`` MPa or
    ``preload_strain``), minimised (``sense`` = +1) or maximised (-1), over the points that
    ``qualify`` (separated, or reached the preload); ``strain`` is the strain the limit bounds."""

    name: str
    figure: str
    sense: float

    @property
    def adhesion(self) -> bool:
        return self.figure == "pull_off_stress"

    def strain(self, point: dict) -> float:
        return peak_strain(point) if self.adhesion else preload_strain(point)

    def qualifies(self, point: dict) -> bool:
        """The point carries this objective's figures: for adhesion it separated with a positive
        pull-off and a known strain; for the strain it reached the preload."""
        if self.adhesion:
            return (bool(point.get("ok")) and _finite(point.get("pull_off_stress_over_E"))
                    and point["pull_off_stress_over_E"] > 0 and _finite(peak_strain(point)) and peak_strain(point) > 0)
        return _finite(preload_strain(point)) and preload_strain(point) > 0

    def value(self, point: dict) -> float:
        return _pull_off(point) if self.adhesion else preload_strain(point)

    def predicted(self, prediction: tuple[float, float, float]) -> float:
        """The figure from a (pull-off stress, strain, success) prediction."""
        return prediction[0] if self.adhesion else prediction[1]

    @property
    def qualifier(self) -> str:
        return "separated" if self.adhesion else "reached the preload"


OBJECTIVES = {o.name: o for o in (Objective("max-adhesion", "pull_off_stress", -1.0),
                                  Objective("min-adhesion", "pull_off_stress", 1.0),
                                  Objective("min-strain", "preload_strain", 1.0))}


def objective_named(name: str) -> Objective:
    """The objective ``name``; ConfigError naming the allowed ones."""
    try:
        return OBJECTIVES[name]
    except KeyError:
        raise ConfigError("--objective", f"unknown objective {name!r} (allowed: {', '.join(OBJECTIVES)})") from None


@dataclass(frozen=True)
class Bounds:
    """Manufacturable bounds (mm for r)."""

    r: tuple[float, float]
    h_over_r: tuple[float, float]
    s_over_r: tuple[float, float]

    def __post_init__(self):
        for name in ("r", "h_over_r", "s_over_r"):
            lo, hi = getattr(self, name)
            if not 0 < lo <= hi:
                raise ConfigError(f"--{name.replace('_', '-')}", f"bounds must satisfy 0 < low <= high, got {lo:g} {hi:g}")

    def log_box(self) -> list[tuple[float, float]]:
        return [(math.log(lo), math.log(hi)) for lo, hi in (self.r, self.h_over_r, self.s_over_r)]


@dataclass(frozen=True)
class Design:
    """A solved design: geometry, the surrogate's predictions, how it was found."""

    tissue: str
    E: float
    work: float
    r: float
    h_over_r: float
    s_over_r: float
    pull_off_stress: float      # MPa, predicted
    strain: float               # predicted: lambda_max - 1 (adhesion), lambda_pre - 1 (min-strain)
    feasible: float             # y_ok, predicted (>= 1/2)
    objective: str
    max_strain: float
    best_map_point: dict = field(default_factory=dict)
    evaluations: int = 0

    def keys(self) -> dict:
        """The dotted config keys of the design (a copy for a config or ``--set``)."""
        from ngrve.design.maps import point_keys

        return point_keys(self.tissue, self.r, self.h_over_r, self.s_over_r, E=self.E, work=self.work)


class Surrogate:
    """RBF surrogates of ln(F/(E* A)), ln(strain) and the success indicator (module docstring),
    for ``objective`` (its points, its strain)."""

    def __init__(self, points: list[dict], smoothing: float = 1e-3, E: float | None = None,
                 objective: str = "max-adhesion"):
        goal = objective_named(objective)
        pts = [p for p in points if all(_finite(p.get(k)) for k in ("r", "h_over_r", "s_over_r", "E"))]
        same = [p for p in pts if E is not None and math.isclose(p["E"], E, rel_tol=1e-9)]
        if len(same) >= 10:  # a tissue of the map: its own points (no smoothing across tissues)
            pts = same
        if len(pts) < 5:
            raise ConfigError("--map", f"needs at least 5 map points to fit a surrogate, got {len(pts)}")
        X = np.array([_x(p["r"], p["h_over_r"], p["s_over_r"], p["E"]) for p in pts])
        self.lo, self.hi = X.min(axis=0), X.max(axis=0)
        self.varied = self.hi > self.lo + 1e-12   # a map axis of one value is no input
        self.span = np.where(self.varied, self.hi - self.lo, 1.0)
        Z = self._z(X)
        ok = np.array([goal.qualifies(p) for p in pts])
        if ok.sum() < 5:
            raise ConfigError("--map", f"needs at least 5 map points that {goal.qualifier}, got {int(ok.sum())}")
        separated = np.array([OBJECTIVES["max-adhesion"].qualifies(p) for p in pts])
        self.points, self.objective = pts, goal
        self.force = (RBFInterpolator(Z[separated], np.log([p["pull_off_stress_over_E"] for p, o in zip(pts, separated) if o]),
                                      kernel="thin_plate_spline", smoothing=smoothing)
                      if separated.sum() >= 5 else None)
        self.strain_fit = RBFInterpolator(Z[ok], np.log([goal.strain(p) for p, o in zip(pts, ok) if o]),
                                          kernel="thin_plate_spline", smoothing=smoothing)
        self.success = RBFInterpolator(Z, ok.astype(float), kernel="linear", smoothing=smoothing)

    def _z(self, X):
        return ((np.atleast_2d(X) - self.lo) / self.span)[:, self.varied]

    def contains_E(self, E: float) -> bool:
        return self.lo[3] - 1e-9 <= math.log(E) <= self.hi[3] + 1e-9 if self.varied[3] \
            else math.isclose(math.log(E), self.lo[3], abs_tol=1e-9)

    def predict(self, r, h_over_r, s_over_r, E) -> tuple[float, float, float]:
        """(pull-off stress MPa (NaN without 5 separated points), strain, success indicator) at
        one design."""
        z = self._z(_x(r, h_over_r, s_over_r, E))
        force = (float(np.exp(self.force(z)[0])) * tissues.plane_strain_modulus(E) if self.force is not None
                 else math.nan)
        return force, float(np.exp(self.strain_fit(z)[0])), float(self.success(z)[0])


def _x(r, h, s, E):
    return np.log([r, h, s, E])


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and math.isfinite(v)


def solve(surrogate: Surrogate, E: float, bounds: Bounds, objective: str = "max-adhesion",
          max_strain: float = math.inf, tissue: str = "none", work: float | None = None,
          seed: int = 1) -> Design:
    """The best design of the surrogate for a tissue of modulus E (MPa) in ``bounds`` with its
    strain (the objective's) at most ``max_strain`` (module docstring). ConfigError, before any
    optimisation, for an unknown objective or one the surrogate was not fitted for, E or bounds
    outside the map, or constraints that no design meets (naming the tightest)."""
    goal = objective_named(objective)
    if goal.adhesion != surrogate.objective.adhesion:  # the adhesion objectives share one fit
        raise ConfigError("--objective", f"{objective} needs a surrogate fitted for it "
                          f"(Surrogate(..., objective={objective!r})), not for {surrogate.objective.name}")
    if not max_strain > 0:
        raise ConfigError("--max-strain", f"must be > 0, got {max_strain:g}")
    lo_E, hi_E = math.exp(surrogate.lo[3]), math.exp(surrogate.hi[3])
    if not surrogate.contains_E(E):
        raise ConfigError("--E", f"{E:g} MPa is outside the map's tissue moduli [{lo_E:g}, {hi_E:g}] MPa")
    names = ("r", "h_over_r", "s_over_r")
    for i, name in enumerate(names):
        lo, hi = getattr(bounds, name)
        mlo, mhi = math.exp(surrogate.lo[i]), math.exp(surrogate.hi[i])
        if lo < mlo * (1 - 1e-9) or hi > mhi * (1 + 1e-9):
            raise ConfigError(f"--{name.replace('_', '-')}", f"bounds [{lo:g}, {hi:g}] leave the map's "
                              f"range [{mlo:.4g}, {mhi:.4g}] (the surrogate does not extrapolate)")
    box = bounds.log_box()
    free = [i for i, (lo, hi) in enumerate(box) if hi > lo]  # a bound of one value is fixed

    def full(y_free):
        y = np.array([lo for lo, _ in box])
        y[free] = y_free
        return y

    def predict(y):
        return surrogate.predict(*np.exp(y), E)

    _check_feasible(predict, bounds, max_strain, goal)
    n = [0]

    def f(y):
        n[0] += 1
        return goal.sense * math.log(goal.predicted(predict(full(y))))

    constraints = [NonlinearConstraint(lambda y: predict(full(y))[2], 0.5, np.inf)]
    if math.isfinite(max_strain):
        constraints.append(NonlinearConstraint(lambda y: math.log(predict(full(y))[1]), -np.inf,
                                               math.log(max_strain)))
    if free:
        res = differential_evolution(f, [box[i] for i in free], constraints=constraints, seed=seed,
                                     tol=1e-8, maxiter=300, polish=True)
        y = full(res.x)
    else:
        y = full([])
    r, h, s = np.exp(y)
    force, strain, ok = predict(y)
    best = _best_map_point(surrogate, E, bounds, max_strain, goal)
    design = Design(tissue, E, work if work is not None else math.nan, float(r), float(h), float(s),
                    force, strain, ok, objective, max_strain, best, n[0])
    log.info("design: r %.4g mm, h/r %.3g, s/r %.3g: %.4g MPa, strain %.3g (%d evaluations)",
             r, h, s, force, strain, n[0])
    return design


def _check_feasible(predict, bounds: Bounds, max_strain: float, goal: Objective) -> None:
    """A grid over the bounds: ConfigError naming the tightest constraint if no node meets all."""
    axes = [np.linspace(lo, hi, 9) for lo, hi in bounds.log_box()]
    grid = np.array(np.meshgrid(*axes, indexing="ij")).reshape(3, -1).T
    preds = np.array([predict(y) for y in grid])
    strain_ok = preds[:, 1] <= max_strain
    run_ok = preds[:, 2] >= 0.5
    if np.any(strain_ok & run_ok):
        return
    if not np.any(run_ok):
        raise ConfigError("bounds", f"no design in the bounds {goal.qualifier} on the map (every "
                          "map run there failed or stopped early): move the bounds")
    least = float(preds[run_ok, 1].min())
    kind = "peak strain" if goal.adhesion else "strain at the preload"
    raise ConfigError("--max-strain", f"{max_strain:g} is the tightest constraint: no design in the "
                      f"bounds meets it (the least {kind} there is {least:.3g}); raise it or "
                      "widen the bounds")


def _best_map_point(surrogate: Surrogate, E: float, bounds: Bounds, max_strain: float,
                    goal: Objective) -> dict:
    """The best map point (by ``goal``) of the tissue nearest in E inside the bounds and the
    strain limit."""
    Es = sorted({p["E"] for p in surrogate.points}, key=lambda e: abs(math.log(e / E)))
    cand = [p for p in surrogate.points if p["E"] == Es[0] and goal.qualifies(p)
            and bounds.r[0] <= p["r"] <= bounds.r[1] and bounds.h_over_r[0] <= p["h_over_r"] <= bounds.h_over_r[1]
            and bounds.s_over_r[0] <= p["s_over_r"] <= bounds.s_over_r[1] and goal.strain(p) <= max_strain]
    if not cand:
        return {}
    best = min(cand, key=lambda p: goal.sense * goal.value(p))
    return ({k: best[k] for k in ("E", "r", "h_over_r", "s_over_r")}
            | {"pull_off_stress": _pull_off(best), "strain": goal.strain(best)})


def _pull_off(point: dict) -> float:
    """The pull-off stress of a point that separated (MPa); NaN otherwise (a run that stopped
    early holds at most a lower bound)."""
    return point.get("pull_off_stress", math.nan) if point.get("ok") else math.nan


@dataclass(frozen=True)
class Solved:
    """The outcome of :func:`solve_verified`: the chosen design, its run at the map's mesh, and
    every infill round (the surrogate's optimum and what its run gave)."""

    design: Design
    point: dict                      # the chosen design's run, at the map's mesh
    rounds: list = field(default_factory=list)
    converged: bool = False          # the last optimum's run agreed with its prediction


def solve_verified(points: list[dict], E: float, bounds: Bounds, objective: str = "max-adhesion",
                   max_strain: float = math.inf, tissue: str = "none", work: float | None = None,
                   base: dict | None = None, tol: float = 0.05, max_rounds: int = 6,
                   evaluate=None) -> Solved:
    """A surrogate optimum verified by runs: optimise the surrogate, run its optimum at the map's
    mesh (``evaluate(keys) -> point``, default :func:`ngrve.design.maps.evaluate`), add the run to
    the points and refit, until a run agrees with its prediction (pull-off within ``tol``, its
    strain within the limit) or ``max_rounds`` runs; then the best run that meets the limit,
    the best map point if no run beats it. The agreement is of the objective's figure (the
    pull-off, or the strain at the preload for ``min-strain``)."""
    from ngrve.design.maps import evaluate as run_point

    evaluate = evaluate or (lambda keys: run_point(keys, base))
    goal = objective_named(objective)
    pts = list(points)
    rounds = []
    converged = False
    for _ in range(max_rounds):
        design = solve(Surrogate(pts, E=E, objective=objective), E, bounds, objective, max_strain, tissue, work)
        point = evaluate(design.keys())
        rounds.append((design, point))
        pts.append(point)
        if goal.qualifies(point) and abs(goal.value(point) / goal.predicted(
                (design.pull_off_stress, design.strain, design.feasible)) - 1) <= tol \
                and goal.strain(point) <= max_strain * (1 + tol):
            converged = True
            break
    good = [(d, p) for d, p in rounds if goal.qualifies(p) and goal.strain(p) <= max_strain]
    best = design.best_map_point
    if best and not math.isclose(best["E"], E, rel_tol=1e-9):
        best = {}  # a map point of another modulus is no design for this one
    best_value = (best["pull_off_stress"] if goal.adhesion else best["strain"]) if best else math.nan
    if good:
        d, p = min(good, key=lambda dp: goal.sense * goal.value(dp[1]))
        if not best or goal.sense * goal.value(p) <= goal.sense * best_value:
            return Solved(d, p, rounds, converged)
    if best:  # no verified run beats the best map point: take it
        match = next(q for q in points if all(math.isclose(q[k], best[k], rel_tol=1e-9)
                                               for k in ("E", "r", "h_over_r", "s_over_r")) and goal.qualifies(q))
        d = dataclasses.replace(design, r=match["r"], h_over_r=match["h_over_r"], s_over_r=match["s_over_r"],
                                pull_off_stress=_pull_off(match), strain=goal.strain(match))
        return Solved(d, match, rounds, converged)
    raise ConfigError("--max-strain", f"no run of the surrogate's optima met the strain limit "
                      f"{max_strain:g} in {len(rounds)} rounds")


def verify(design: Design, base: dict | None = None, fidelity: str = "reference") -> dict:
    """A fresh run of ``design`` on a finer mesh than the map's: ``mesh.fidelity`` (the reference
    preset, band n = 8 at the rim), and if that run does not separate, the map's standard band
    with twice its elements (n = 4 on the axisymmetric cell): the reference band has met the
    surface instability under the preload that SPEC records for fine rim meshes (bowel, r =
    0.025 mm, s/r 14.6: steps collapsed in compression at n = 8, separated at n = 4). For
    ``min-strain`` a run that reaches the preload is enough; its pull-off is NaN unless it
    separated."""
    from ngrve import sizing
    from ngrve.design.maps import evaluate, point_config

    keys = design.keys()
    finer = {"geometry.cell": "axisym", **(base or {}), "mesh.fidelity": fidelity}
    tries = [(fidelity, finer)]
    standard = sizing.preset_mesh(point_config(keys, finer), "standard")
    if standard["rim_band_elements"] > 0:
        n = 2 * standard["rim_band_elements"]
        tries.append((f"standard band x2 (n = {n:g})", finer | {f"mesh.{k}": v for k, v in standard.items()}
                      | {"mesh.fidelity": "custom", "mesh.rim_band_elements": n}))
    goal = objective_named(design.objective)
    failed = []
    for name, mesh in tries:
        point = evaluate(keys, mesh)
        if goal.qualifies(point):
            break
        failed.append(f"{name}: {point['reason'][:80]}")
    strain = goal.strain(point)
    force = _pull_off(point)
    return {"pull_off_stress": force, "strain": strain, "reason": point["reason"],
            "dofs": point["dofs"], "wall_time": point["wall_time"], "fidelity": name, "failed": failed,
            "pull_off_error": force / design.pull_off_stress - 1 if design.pull_off_stress else math.nan,
            "strain_error": strain / design.strain - 1 if design.strain else math.nan}


def tissue_values(name: str | None, E: float | None, work: float | None) -> tuple[str, float, float]:
    """(tissue name, E MPa, w N/mm) from a preset name and/or explicit values (explicit win)."""
    if name and name != "none":
        try:
            t = tissues.tissue(name)
        except KeyError as exc:
            raise ConfigError("--tissue", str(exc.args[0])) from None
        return name, E if E is not None else t.E, work if work is not None else t.work
    if E is None:
        raise ConfigError("--E", "give the tissue's Young's modulus (MPa) or --tissue NAME")
    lo, hi = tissues.E_RANGE
    if not lo <= E <= hi:
        raise ConfigError("--E", f"must be in [{lo:g}, {hi:g}] MPa (the design maps' range), got {E:g}")
    return "none", E, work if work is not None else NOMINAL.cohesive.work  # the paper's presets' w
