"""Netgen ``maxh`` to ask for so that the measured element size lands on the requested h.

Measured with :mod:`geometry.stats` on the lattice cells (2 to 40 elements along the radius):
Netgen's mean edge length on a refined 3D face comes out 5-12% above the ``maxh`` asked for, so
3D faces and edges get 0.9 h (measured mean within about 7% of h); a 2D edge is divided into
about length / maxh segments, rounded, and 0.97 h gives r / h segments within 10%.
"""

MAXH_3D = 0.9
MAXH_2D = 0.97


def maxh(h: float, dim: int) -> float:
    """Netgen ``maxh`` for a target element size ``h`` (mm) on a ``dim``-D mesh."""
    return (MAXH_3D if dim == 3 else MAXH_2D) * h
