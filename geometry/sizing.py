"""Netgen ``maxh`` to ask for so that the measured element size lands on the requested h, and the
rim band a cell builder is given (sizes in mm; :mod:`ngrve.sizing` turns a run's config into them).

Measured with :mod:`geometry.stats` on the lattice cells (2 to 40 elements along the radius):
Netgen's mean edge length on a refined 3D face comes out 5-12% above the ``maxh`` asked for, so
3D faces and edges get 0.9 h (measured mean within about 7% of h); a 2D edge is divided into
about length / maxh segments, rounded, and 0.97 h gives r / h segments within 10%.
"""

from dataclasses import dataclass

MAXH_3D = 0.9
MAXH_2D = 0.97


def maxh(h: float, dim: int) -> float:
    """Netgen ``maxh`` for a target element size ``h`` (mm) on a ``dim``-D mesh."""
    return (MAXH_3D if dim == 3 else MAXH_2D) * h


@dataclass(frozen=True)
class RimBand:
    """A band of element size ``size`` (mm) around the rim on the bottom face: from
    ``inner`` mm inside the rim (on the pillar top, where the crack front runs before the peak)
    to ``outer`` mm outside it (on the backing, where the substrate wraps the rim under the
    preload), graded by Netgen to ``rim_size`` elsewhere on the pillar top. With ``core`` > 0
    the size ``size`` holds only within ``core`` mm of the rim on both sides (a fillet's
    scale), and the rest of the band has ``coarse`` (the cohesive zone's scale)."""

    inner: float
    outer: float
    size: float
    core: float = 0.0
    coarse: float = 0.0
