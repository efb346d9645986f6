"""Builders of the ngrve geometries: pillar-lattice symmetry cells and probes.

Physics-free: shapes carry names (``interface_*``, ``grip``, ``symmetry_*``, ``periodic_*``,
``axis``, ``rim``; the contract is :mod:`geometry.names`) and one refinement knob each; see
:mod:`geometry.cells` and :mod:`geometry.probe`. The package itself imports nothing: import
from its modules (:mod:`geometry.lattice`, :mod:`geometry.names` and :mod:`geometry.sizing` are
pure Python and :mod:`geometry.probe` loads Netgen only to build a shape; the OCC builders
:mod:`geometry.cells` and :mod:`geometry.images` load it on import).
"""
