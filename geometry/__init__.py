"""Netgen OCC builders of the ngrve geometries: pillar-lattice symmetry cells and probes.

Physics-free: shapes carry names (``interface_*``, ``grip``, ``symmetry_*``, ``periodic_*``,
``axis``, ``rim``) and one refinement knob each; see :mod:`geometry.cells` and
:mod:`geometry.probe`.
"""

from .cells import CellGeometry, lattice_cell, pillar_array
from .lattice import (CELL_KINDS, PlaneCell, axisym_cell_radius, hexagonal_cell_area,
                      min_periodic_pitch, plane_cell)

__all__ = ["CELL_KINDS", "CellGeometry", "PlaneCell", "axisym_cell_radius", "hexagonal_cell_area",
           "lattice_cell", "min_periodic_pitch", "pillar_array", "plane_cell"]
