"""Mesh error estimate of a pull-off from the same case one mesh level coarser.

The run is repeated with the element size at the rim doubled (h -> 2 h): the refinement knob
that sets it halved, ``mesh.rim_band_elements`` where a rim band is built, else
``mesh.elements_in_cohesive_zone`` where given, else ``mesh.elements_per_radius``. The
estimate of the mesh error of the pull-off F_h (N per pillar, or per probe) is

    e = |F_h - F_2h|,

which bounds the error of F_h where the mesh family converges with an order p >= 1 (the error
is then e / (2^p - 1)). Before the asymptotic range it need not: on the nominal axisymmetric
cell (czm3, 7 um fillet), against the converged rim-band reference 0.18579 mN
(studies/data/references.json), e / true error was 0.88 at 10 el/r, 0.31 at 20 and 2.5 at 40
el/r; 0.09, 0.64 and 51 for the rim band at n = 2, 4 and 8. A single pair of levels is an
indicator of the size of the error, not a bound; the converged references are in
studies/data/references.json.
"""

from __future__ import annotations

import dataclasses
import logging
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
        raise ConfigError("--error-estimate", f"the coarser level (mesh.{key} = {value:g}) is not a "
                          f"valid mesh ({exc}); refine mesh.{key} first") from None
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
