"""The homogenised traction-separation law of a pillared surface, from a lattice cell's run.

A lattice cell run gives the force F (N per pillar) on the grip displacement d (mm) of one
pillar's cell, of area A = sqrt(3)/2 pitch^2 (mm^2). Seen from a probe much larger than the
pitch, the pillared surface is a smooth surface (the envelope of the pillar tops) that carries,
per unit area, the traction

    T(Delta) = F(d) / A  (MPa)   at the opening Delta = d  (mm).

The cell's sides are mirror or periodic planes and the substrate is incompressible, so the
layer away from the pillars cannot stretch uniformly: the grip displacement is taken up near
the pillars and is the surface's own compliance at the probe scale (the substrate thickness,
0.4 to 1.0 mm, moved the cell's pull-off by under 0.15%: SPEC "Measured facts").

From a separated run, :func:`homogenised_law` takes

- tension: (0, 0), the accepted retract steps with 0 < d < d_peak (at most TENSION_KNOTS of
  them, evenly in d), the peak (d_peak, T_peak), and a linear drop to zero at
  Delta_f = d_peak + 2 (W - W_knots) / T_peak, with W = int_{d >= 0} F dd / A (N/mm) the
  cell's work of separation from d = 0 over all its steps (snap-back included) and W_knots
  the area under the knots up to the peak: the law's work is the cell's. A single-valued law
  cannot follow a snap-back (the grip moving back while the force falls); its work is what
  the probe-scale interface must dissipate. Where that drop would be shorter than
  MIN_DROP x d_peak it is that long instead (the law's larger work is reported);
- compression: the compress steps, (x, p) = (-d, -F / A), at most PRESSURE_KNOTS of them: a
  compliant contact, the pillars sinking into the substrate, continued past the cell's preload
  with its last slope.

What the curve does not carry: the cell's bonded area depends on how far it was pressed (the
substrate wraps the rim), so a point of the probe pressed less or more than the cell's preload
has another tensile law; and the pitch is not small against the probe's contact edge.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ngrve.errors import NgrveError
from ngrve.lengths import table_work

TENSION_KNOTS = 12   # knots of the rising branch (0 and the peak excluded)
PRESSURE_KNOTS = 8   # knots of the compression branch
MIN_DROP = 0.01      # x d_peak: the shortest drop from the peak to zero traction
UNTRACED = 0.5       # x the peak force: a jump from above it leaves the work of separation untraced
# (solver.snap_back = "jump" jumps from below 0.95 of the peak, down to about 0.77 on the nominal
# cells; path-following's own jump over the last ligament starts near 0.14)


class UpscaleError(NgrveError, ValueError):
    """A run that gives no homogenised law (not a separated lattice cell's, no tensile branch)."""


@dataclass(frozen=True)
class HomogenisedLaw:
    """A tabulated law (``cohesive.law = "tabulated"``) and the figures it was made from."""

    openings: tuple[float, ...]      # mm
    tractions: tuple[float, ...]     # MPa
    penetrations: tuple[float, ...]  # mm
    pressures: tuple[float, ...]     # MPa
    cell_area: float                 # mm^2 per pillar
    pull_off_force: float            # N per pillar, of the cell
    work: float                      # N/mm, the cell's work of separation from d = 0, per area
    law_work: float                  # N/mm, the table's (= work unless the drop was lengthened to MIN_DROP)
    source: str = ""

    def table(self) -> dict[str, str]:
        """The ``[cohesive]`` keys of this law, with their values as TOML text."""
        return {"preset": '"none"', "law": '"tabulated"',
                "table_opening": _toml_array(self.openings), "table_traction": _toml_array(self.tractions),
                "table_penetration": _toml_array(self.penetrations),
                "table_pressure": _toml_array(self.pressures)}

    def overrides(self) -> list[str]:
        """``--set`` style overrides that give a config this law."""
        return [f"cohesive.{key}={value}" for key, value in self.table().items()]

    def toml(self) -> str:
        """A ``[cohesive]`` table of this law, commented with where it came from, for a
        config file (``ngrve upscale``)."""
        units = {"table_opening": "mm", "table_traction": "MPa", "table_penetration": "mm",
                 "table_pressure": "MPa"}
        lines = [f"# homogenised law of {self.source or 'a lattice cell run'} (ngrve upscale)",
                 f"# cell: pull-off {self.pull_off_force:.6g} N per pillar, area {self.cell_area:.6g} mm^2;"
                 f" law: strength {max(self.tractions):.6g} MPa, work {self.law_work:.6g} N/mm"
                 f" (the cell's {self.work:.6g})", "[cohesive]"]
        for key, value in self.table().items():
            lines.append(f"{key} = {value}" + (f"  # {units[key]}" if key in units else ""))
        return "\n".join(lines) + "\n"


def _toml_array(values) -> str:
    return "[" + ", ".join(repr(float(v)) for v in values) + "]"


def _thinned(index: np.ndarray, d: np.ndarray, count: int) -> np.ndarray:
    """At most ``count`` of ``index``, the nearest to evenly spaced values of d."""
    if len(index) <= count:
        return index
    targets = np.linspace(d[index[0]], d[index[-1]], count)
    picked = sorted({int(index[np.argmin(np.abs(d[index] - t))]) for t in targets})
    return np.array(picked)


def homogenised_law(d, force, phase, cell_area: float, source: str = "") -> HomogenisedLaw:
    """The law from a cell's accepted steps: grip displacement ``d`` (mm), ``force`` (N per
    pillar, tensile positive) and ``phase`` ("compress" | "retract") of each."""
    d, force = np.asarray(d, dtype=float), np.asarray(force, dtype=float)
    phase = np.array([p.decode() if isinstance(p, bytes) else str(p) for p in phase])
    retract = np.flatnonzero(phase == "retract")
    compress = np.flatnonzero(phase == "compress")
    if len(retract) == 0 or len(compress) == 0:
        raise UpscaleError("homogenised law: the run needs compress and retract steps")
    if force[retract].max(initial=0.0) <= 0:
        raise UpscaleError("homogenised law: the run has no tensile force")
    peak = retract[np.argmax(force[retract])]
    d_peak, T_peak = d[peak], force[peak] / cell_area
    start = retract[np.argmax(d[retract] >= 0)]  # the first retract step at d >= 0
    if d[start] < 0 or start > peak:
        raise UpscaleError("homogenised law: the retract branch does not reach d >= 0 before its peak")
    # work of separation from d = 0: the trapezoids of the retract steps from the first at d >= 0
    # (the piece from d = 0 to it is one more trapezoid, from F(0) by interpolation)
    path = retract[retract >= start]
    before = retract[retract < start]
    F0 = (np.interp(0.0, [d[before[-1]], d[start]], [force[before[-1]], force[start]])
          if len(before) else 0.0)
    rise = path[path <= peak]
    post = path[path >= peak]
    work_rise = 0.5 * (F0 + force[start]) * d[start] + float(
        np.sum(0.5 * (force[rise[1:]] + force[rise[:-1]]) * np.diff(d[rise])))
    work_post = float(np.sum(0.5 * (force[post[1:]] + force[post[:-1]]) * np.diff(d[post])))
    work = (work_rise + work_post) / cell_area
    inside = rise[(d[rise] > 0) & (rise < peak)]
    inside = inside[d[inside] > np.maximum.accumulate(np.r_[0.0, d[inside][:-1]])]  # d rising
    knots = _thinned(inside, d, TENSION_KNOTS)
    e = np.array([0.0, *d[knots], d_peak])
    t = np.array([0.0, *np.maximum(force[knots], 0.0) / cell_area, T_peak])
    rise_table = table_work(e, t)  # the knots' own rise
    drop = max(2 * (work - rise_table) / T_peak, MIN_DROP * d_peak)
    openings, tractions = (*e, d_peak + drop), (*t, 0.0)
    law_work = rise_table + 0.5 * T_peak * drop
    pressed = compress[(d[compress] < 0) & (force[compress] < 0)]
    pressed = pressed[np.argsort(-d[pressed])]
    keep = [i for k, i in enumerate(pressed) if k == 0 or -force[i] > -force[pressed[k - 1]]]
    knots = _thinned(np.array(keep), -d, PRESSURE_KNOTS)
    return HomogenisedLaw(tuple(float(v) for v in openings), tuple(float(v) for v in tractions),
                          tuple(float(-d[i]) for i in knots), tuple(float(-force[i] / cell_area) for i in knots),
                          cell_area, float(force[peak]), float(work), law_work, source)


def law_of_run(path: str | os.PathLike) -> HomogenisedLaw:
    """:func:`homogenised_law` of a lattice cell's history file (a separated run)."""
    from ngrve.io.results import open_history

    h = open_history(path)
    if h.config.geometry.model != "lattice":
        raise UpscaleError(f"homogenised law: {path} is not a lattice cell's run")
    if not h.complete or h.summary.get("reason") != "separated":
        raise UpscaleError(f"homogenised law: {path} did not separate ({h.summary.get('reason', 'incomplete')})")
    x = h.history
    force, jump = np.asarray(x["force"], dtype=float), np.asarray(x["jump"], dtype=bool)
    peak = force.max(initial=0.0)
    high = np.flatnonzero(jump[1:] & (force[:-1] > UNTRACED * peak))
    if len(high):
        k = int(high[0])
        raise UpscaleError(
            f"homogenised law: {path} jumped from {force[k] / peak:.2f} of its peak force at d = "
            f"{x['displacement'][k]:.6g} mm, so its work of separation is not traced; run the cell "
            f"with solver.snap_back = \"follow\"")
    return homogenised_law(x["displacement"], x["force"], x["phase"], h.config.geometry.cell_area,
                           source=os.fspath(path))
