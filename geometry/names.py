"""The boundary-name contract between the geometry builders and the solver (pure, no Netgen).

Every model names its boundary parts with these strings; the solver finds them by name in the
NGSolve mesh (``mesh.Boundaries(pattern)`` takes a regular expression, so ``"a|b"`` is the union).

faces (3D) / edges (2D axisymmetric):
  ``interface_pillar``   lattice cells: bottom face above the pillar tops (refined)
  ``interface_backing``  lattice cells: bottom face between the pillars
  ``interface_contact``  probe: the curved surface inside the contact radius (refined);
                         the column model's bonded end
  ``interface_outer``    probe: the curved surface outside it
  ``grip``               the face moved rigidly (the substrate's top)
  ``symmetry_k``         mirror faces, k = 0, 1, ...
  ``periodic_k_minus`` / ``periodic_k_plus``  faces identified by the lattice translation a_k;
                         ``periodic_k`` names the identification itself
  ``axis``               axisymmetric models: r = 0
  ``side``               the column model's free side
edges (3D) / vertex (2D): ``rim`` the pillar rim(s) on the bottom face.

The adhesive interface is ``interface_pillar|interface_backing`` on the lattice cells and
``interface_contact|interface_outer`` on the probe (:func:`interface_region`).
"""

from __future__ import annotations

INTERFACE_PILLAR = "interface_pillar"
INTERFACE_BACKING = "interface_backing"
INTERFACE_CONTACT = "interface_contact"
INTERFACE_OUTER = "interface_outer"
GRIP = "grip"
AXIS = "axis"
RIM = "rim"
SIDE = "side"

LATTICE_INTERFACE = (INTERFACE_PILLAR, INTERFACE_BACKING)
"""The lattice cells' interface parts: (refined part over the pillar tops, the rest)."""
PROBE_INTERFACE = (INTERFACE_CONTACT, INTERFACE_OUTER)
"""The probe's interface parts: (refined contact zone, the rest)."""
PERIODIC_SIDES = ("minus", "plus")


def symmetry_name(k: int) -> str:
    """Name of mirror face k: ``symmetry_k``."""
    return f"symmetry_{k}"


def periodic_name(k: int | str) -> str:
    """Name of the identification by the lattice translation a_k: ``periodic_k``."""
    return f"periodic_{k}"


def periodic_side(k: int | str, side: str) -> str:
    """Name of a face identified by a_k: ``periodic_k_minus`` or ``periodic_k_plus``."""
    if side not in PERIODIC_SIDES:
        raise ValueError(f"side: unknown {side!r} (allowed: {', '.join(PERIODIC_SIDES)})")
    return f"{periodic_name(k)}_{side}"


def region(*names: str) -> str:
    """The NGSolve boundary pattern of the union of ``names``: ``"a|b"``."""
    return "|".join(names)


def interface_parts(model: str) -> tuple[str, str]:
    """(refined, outside) interface parts of ``model``, ``"lattice"`` or ``"probe"``."""
    if model == "lattice":
        return LATTICE_INTERFACE
    if model == "probe":
        return PROBE_INTERFACE
    raise ValueError(f"model: unknown {model!r} (allowed: lattice, probe)")


def interface_region(model: str) -> str:
    """The NGSolve boundary pattern of the adhesive interface of ``model`` (``"lattice"``:
    ``interface_pillar|interface_backing``; ``"probe"``: ``interface_contact|interface_outer``)."""
    return region(*interface_parts(model))
