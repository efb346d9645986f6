"""ngrve: adhesive pull-off of soft incompressible substrates from rigid micro-pillared surfaces.

Units throughout: mm, N, MPa (= N/mm^2), s; energies in N mm; adhesion energy in N/mm.
"""

from ._version import __version__

__all__ = ["open_history", "load_config"]


def __getattr__(name):
    """Lazy top-level API (importing ngrve does not load NGSolve)."""
    if name == "open_history":
        from .io.results import open_history

        return open_history
    if name == "load_config":
        from .config import load_config

        return load_config
    raise AttributeError(f"module 'ngrve' has no attribute {name!r}")
