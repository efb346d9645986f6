"""ngrve: adhesive pull-off of soft incompressible substrates from rigid micro-pillared surfaces.

Units throughout: mm, N, MPa (= N/mm^2), s; energies in N mm; adhesion energy in N/mm.
"""

__version__ = "0.1.0"
