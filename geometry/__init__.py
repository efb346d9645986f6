"""Builders of the ngrve geometries: pillar-lattice symmetry cells and probes.

Physics-free: shapes carry names (``interface_*``, ``grip``, ``symmetry_*``, ``periodic_*``,
``axis``, ``rim``; the contract is :mod:`geometry.names`) and one refinement knob each; see
:mod:`geometry.cells` and :mod:`geometry.probe`. The package itself imports nothing: import
from its modules (:mod:`geometry.lattice` and :mod:`geometry.names` are pure Python, the OCC
builders :mod:`geometry.cells` and :mod:`geometry.images` load Netgen).
"""
