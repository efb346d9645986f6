"""Mesh error estimate of a pull-off from the same case one mesh level coarser.

The run is repeated with the element size at the rim doubled (h -> 2 h): the refinement knob
that sets it halved, ``mesh.rim_band_elements`` where a rim band is built, else
``mesh.elements_in_cohesive_zone`` where given, else ``mesh.elements_per_radius``. A default or
preset band (``mesh.fidelity`` not "custom") whose half would be coarser than the rim size
r / 10 is dropped instead: the coarser level of the standard band is the draft mesh. The
estimate of the mesh error of the pull-off F_h (N per pillar, or per probe) is

    e = |F_h - F_2h|,

which bounds the error of F_h where the mesh family converges with an order p >= 1 (the error
is then e / (2^p - 1)). Before the asymptotic range it need not: on the nominal axisymmetric
cell (czm3, 7 um fillet), against the converged rim-band reference 0.18579 mN
(studies/data/references.json), e / true error was 0.88 at 10 el/r, 0.31 at 20 and 2.5 at 40
el/r; 0.09, 0.64 and 51 for the rim band at n = 2, 4 and 8. A single pair of levels is an
indicator of the size of the error, not a bound; the converged references are in
studies/data/references.json.

Three levels n_1 < n_2 < n_3 of one ratio q = n_2 / n_1 = n_3 / n_2 (n: elements per length,
growing with refinement) with pull-offs F_1, F_2, F_3 extrapolate (Richardson) where they
converge monotonically, d_12 = F_1 - F_2 and d_23 = F_2 - F_3 of one sign with |d_23| < |d_12|:
the observed order is p = ln(d_12 / d_23) / ln q and, where p is at least the caller's minimum,

    F_inf = F_3 + (F_3 - F_2) / (q^p - 1),

with the last difference |d_23| as its error bar (:func:`richardson`).
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass

from .config import Config
from .errors import ConfigError

log = logging.getLogger(__name__)


def coarser(config: Config) -> tuple[Config, str]:
    """``config`` one mesh level coarser (twice the element size at the rim) and the key changed.
    Raises :class:`ConfigError` naming that key if the coarser level is not a valid mesh."""
    m = config.mesh
    if m.rim_band_elements > 0:
        key, value = "rim_band_elements", m.rim_band_elements / 2
    elif m.elements_in_cohesive_zone > 0:
        key, value = "elements_in_cohesive_zone", m.elements_in_cohesive_zone / 2
    else:
        key, value = "elements_per_radius", m.elements_per_radius / 2
    try:
        coarse = dataclasses.replace(config, mesh=dataclasses.replace(m, fidelity="custom", **{key: value}))
    except ConfigError as exc:
        if m.fidelity == "custom" or key != "rim_band_elements":
            raise ConfigError("--error-estimate", f"the coarser level (mesh.{key} = {value:g}) is "
                              f"not a valid mesh ({exc}); refine mesh.{key} first") from None
        # a default or preset band whose half would be coarser than the rim size: the next
        # coarser mesh is the band-free draft one (valid wherever the band's mesh is)
        coarse = dataclasses.replace(config, mesh=dataclasses.replace(
            m, fidelity="custom", rim_band_elements=0.0, rim_band_core=0.0))
    return coarse, f"mesh.{key}"


@dataclass(frozen=True)
class MeshErrorEstimate:
    pull_off_force: float         # N, of the run itself (h)
    coarse_pull_off_force: float  # N, one level coarser (2 h)
    estimate: float               # N, |F_h - F_2h|
    changed: str                  # the config key halved, e.g. "mesh.elements_per_radius"
    coarse_completed: bool        # whether the coarse run separated
    coarse_output: str = ""       # its history file ("" if none)

    @property
    def relative(self) -> float:
        return self.estimate / abs(self.pull_off_force) if self.pull_off_force else float("nan")

    def summary(self) -> dict:
        """The figures stored in the history's ``summary/`` group."""
        return {"mesh_error_estimate": self.estimate,
                "coarse_pull_off_force": self.coarse_pull_off_force,
                "mesh_error_estimate_level": self.changed,
                "coarse_completed": int(self.coarse_completed)}


def coarse_path(path: str) -> str:
    """The history file of the coarse run beside ``path``: OUT.h5 -> OUT-coarse.h5."""
    if not path:
        return ""
    stem, dot, ext = path.rpartition(".")
    return f"{stem}-coarse.{ext}" if dot and "/" not in ext else f"{path}-coarse"


def estimate_error(config: Config, pull_off_force: float, output: str = "",
                   callback=None) -> MeshErrorEstimate:
    """Run ``config`` one mesh level coarser (history beside ``output``, see :func:`coarse_path`)
    and compare its pull-off with ``pull_off_force`` (N) of the run at ``config``."""
    from .simulate import simulate

    coarse, changed = coarser(config)
    path = coarse_path(output)
    log.info("error estimate: %s halved, coarse run to %s", changed, path or "(no file)")
    sim = simulate(coarse, path, callback=callback)
    F2 = sim.result.pull_off_force
    return MeshErrorEstimate(pull_off_force, F2, abs(pull_off_force - F2), changed,
                             sim.result.completed, sim.output)


# levels whose ratios agree to this are of one ratio; ratios below RATIO_MIN are not refinements
RATIO_TOL = 1e-3
RATIO_MIN = 1.3


@dataclass(frozen=True)
class Extrapolation:
    """Richardson extrapolation of a mesh family (module docstring; :func:`richardson`)."""

    finest: float              # F_3, or the finest level where no three levels share a ratio
    estimate: float            # F_inf; nan where the family does not extrapolate
    order: float               # observed order p; nan where not monotone
    error: float               # |d_23|, the last difference; nan without three levels
    monotone: bool | None      # None: no three levels of one ratio
    levels: tuple = ()         # the three (n, F) used

    @property
    def reference(self) -> float:
        """The estimate where there is one, else the finest level."""
        return self.estimate if math.isfinite(self.estimate) else self.finest

    def error_text(self) -> str:
        """For a family of relative errors: the estimate and its bar in percent ("+1.23% +-
        0.45%"), or why there is none ("order below 1"; "differences grow": one sign, the last the
        larger, so not yet asymptotic; "not monotone": the differences change sign)."""
        if math.isfinite(self.estimate):
            return f"{100 * self.estimate:+.2f}% +- {100 * self.error:.2f}%"
        if self.monotone is False and len(self.levels) == 3:
            (_, f1), (_, f2), (_, f3) = self.levels
            if (f1 - f2) * (f2 - f3) > 0:
                return "differences grow"
        return "order below 1" if self.monotone else "not monotone"


def richardson(levels, min_order: float = 1.0) -> Extrapolation:
    """Extrapolate the three finest of ``levels`` ((n, F) pairs, any order) that grow by one
    ratio q >= RATIO_MIN; the estimate needs a monotone family of observed order >= ``min_order``."""
    levels = sorted(levels)
    for k in range(len(levels) - 1, 1, -1):
        (n1, F1), (n2, F2), (n3, F3) = used = tuple(levels[k - 2: k + 1])
        q = n3 / n2
        if q < RATIO_MIN or abs(n2 / n1 / q - 1) >= RATIO_TOL:
            continue
        d12, d23 = F1 - F2, F2 - F3
        monotone = d12 * d23 > 0 and abs(d23) < abs(d12)
        order = math.log(d12 / d23) / math.log(q) if monotone else math.nan
        estimate = F3 + (F3 - F2) / (q**order - 1) if monotone and order >= min_order else math.nan
        return Extrapolation(F3, estimate, order, abs(d23), monotone, used)
    finest = levels[-1][1] if levels else math.nan
    return Extrapolation(finest, math.nan, math.nan, math.nan, None)


def error_series(results: dict, levels, figures) -> list[dict]:
    """The relative errors of a mesh family per load level and figure, each with its
    :func:`richardson` extrapolation.

    ``results``: mesh (elements per length, growing with refinement) -> {"rows": [...]}, each
    row a dict with its level ``x`` and the figures; ``figures``: (key, exact key, label)
    triples. For each of ``levels`` that every mesh has, and each figure: {"x", "figure",
    "errors": [(mesh, row[key] / row[exact key] - 1)] by mesh, "extrapolation"}."""
    table = []
    for x in levels:
        rows = {m: next((r for r in res["rows"] if r["x"] == x), None) for m, res in results.items()}
        if any(r is None for r in rows.values()):
            continue
        for key, exact_key, label in figures:
            errors = [(m, rows[m][key] / rows[m][exact_key] - 1) for m in sorted(rows)]
            table.append({"x": x, "figure": label, "errors": errors, "extrapolation": richardson(errors)})
    return table


def error_series_lines(table: list[dict]) -> list[str]:
    """Markdown rows "| level | figure | error at each mesh | observed order | Richardson
    error |" of an :func:`error_series` table (a numeric level to two decimals)."""
    lines = []
    for row in table:
        ex = row["extrapolation"]
        x = f"{row['x']:.2f}" if isinstance(row["x"], (int, float)) else str(row["x"])
        errors = " | ".join(f"{100 * e:+.2f}%" for _, e in row["errors"])
        order = f"{ex.order:.2f}" if math.isfinite(ex.order) else "-"
        lines.append(f"| {x} | {row['figure']} | {errors} | {order} | {ex.error_text()} |")
    return lines

