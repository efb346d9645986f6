"""Plane geometry of a hexagonal pillar lattice and of its exact symmetry cells (no OCC, no physics).

Pillars of radius r sit on a hexagonal (triangular) lattice of pitch p (centre to centre, mm;
p = s + 2 r for an edge-to-edge gap s, SPEC "Pillar lattice") with lattice vectors
a1 = p (1, 0) and a2 = p (1/2, sqrt(3)/2). The area per pillar is the hexagonal cell area
A = (sqrt(3)/2) p^2 (mm^2). Under normal load the lattice has mirror planes through
neighbouring pillar centres and through their midpoints, so these plane cells are exact:

- ``wedge``: the 30-60-90 triangle (pillar centre, half-pitch point, centroid of three pillars),
  area A/12, holding a 30-degree sector of one pillar;
- ``triangle``: the equilateral triangle of three pillar centres, area A/2, holding three
  60-degree sectors (the paper's RVE);
- ``periodic``: the rhombus spanned by a1, a2 centred on one pillar, area A, holding the whole
  pillar; its opposite sides are identified by the translations a1 and a2;
- ``axisym``: the disc of the same area A, radius R = p sqrt(sqrt(3) / (2 pi)): an approximation.

Each polygon is given counter-clockwise; side k runs from vertex k to vertex k+1.

This module is the one home of the pitch, the lattice vectors and the cell area (the config,
the OCC cells, the wedge images and the rigid surfaces use it); it imports neither Netgen nor
NGSolve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

CELL_KINDS = ("wedge", "triangle", "periodic", "axisym")
SPACING_READINGS = ("gap", "pitch")
SQRT3 = math.sqrt(3.0)

# the paper's Table 2 (mm): pillar radius, edge-to-edge gaps, heights (h/2r = 0.25, 0.5, 1)
TABLE2_RADIUS = 0.070
TABLE2_GAPS = (0.128, 0.256, 0.512)
TABLE2_HEIGHTS = (0.035, 0.070, 0.140)


def table2_configuration(gap: float, height: float) -> int:
    """The paper's numbering of Table 2: 1-3 at s = 0.128 (h/2r = 0.25, 0.5, 1), 4-6 at 0.256,
    7-9 at 0.512."""
    return 3 * TABLE2_GAPS.index(gap) + TABLE2_HEIGHTS.index(height) + 1


def lattice_pitch(spacing: float, pillar_radius: float, spacing_is: str = "gap") -> float:
    """Centre-to-centre distance of neighbouring pillars (mm): ``spacing + 2 pillar_radius`` if
    ``spacing_is`` is ``"gap"`` (edge to edge), ``spacing`` if it is ``"pitch"``."""
    if spacing_is == "gap":
        return spacing + 2 * pillar_radius
    if spacing_is == "pitch":
        return spacing
    raise ValueError(f"spacing_is: unknown {spacing_is!r} (allowed: {', '.join(SPACING_READINGS)})")


def lattice_vectors(pitch: float) -> tuple[tuple[float, float], tuple[float, float]]:
    """The lattice vectors a1 = p (1, 0) and a2 = p (1/2, sqrt(3)/2) of pitch p (mm)."""
    return (pitch, 0.0), (pitch / 2, pitch * SQRT3 / 2)


def hexagonal_cell_area(pitch: float) -> float:
    """Area per pillar of a hexagonal lattice of pitch ``pitch`` (mm^2)."""
    return 0.5 * SQRT3 * pitch**2


def axisym_cell_radius(pitch: float) -> float:
    """Radius of the disc with the hexagonal cell's area (mm)."""
    return pitch * math.sqrt(SQRT3 / (2.0 * math.pi))


def cell_room(kind: str, pitch: float) -> float:
    """Distance (mm) from a pillar centre of symmetry cell ``kind`` to the nearest cell side or
    half-way to a neighbour: p / 2 for the wedge and triangle, the rhombus' inscribed radius
    p sqrt(3) / 4 for the periodic cell, the cell radius for the axisymmetric one."""
    if kind == "periodic":
        return pitch * SQRT3 / 4
    return axisym_cell_radius(pitch) if kind == "axisym" else pitch / 2


def min_periodic_pitch(pillar_radius: float) -> float:
    """Smallest pitch for which a pillar fits inside the rhombic cell centred on it (mm)."""
    return 4.0 * pillar_radius / SQRT3


@dataclass(frozen=True)
class PillarSector:
    """The part of one pillar top inside a cell: centre (x, y) and the angular range (rad)."""

    centre: tuple[float, float]
    start: float
    stop: float

    @property
    def angle(self) -> float:
        return self.stop - self.start


@dataclass(frozen=True)
class PlaneCell:
    """A symmetry cell of the lattice in the plane of the pillar tops.

    ``vertices`` is the counter-clockwise polygon (empty for ``axisym``), ``sectors`` the pillar
    tops inside it, ``fraction`` the number of pillars the cell holds (1/12, 1/2 or 1), and
    ``side_normals`` the outward unit normal of each polygon side.
    """

    kind: str
    pitch: float
    vertices: tuple[tuple[float, float], ...]
    sectors: tuple[PillarSector, ...]
    fraction: float

    @property
    def area(self) -> float:
        return self.fraction * hexagonal_cell_area(self.pitch)

    @property
    def side_normals(self) -> tuple[tuple[float, float], ...]:
        normals = []
        n = len(self.vertices)
        for k in range(n):
            (x0, y0), (x1, y1) = self.vertices[k], self.vertices[(k + 1) % n]
            length = math.hypot(x1 - x0, y1 - y0)
            normals.append(((y1 - y0) / length, -(x1 - x0) / length))
        return tuple(normals)

    @property
    def polygon_area(self) -> float:
        """Shoelace area of ``vertices`` (equals ``area`` for the polygonal cells)."""
        v = self.vertices
        return 0.5 * sum(v[k][0] * v[(k + 1) % len(v)][1] - v[(k + 1) % len(v)][0] * v[k][1]
                         for k in range(len(v)))


def plane_cell(kind: str, pitch: float) -> PlaneCell:
    """The plane symmetry cell ``kind`` of a hexagonal lattice of pitch ``pitch`` (mm)."""
    p = pitch
    a1, a2 = lattice_vectors(p)
    if kind == "wedge":
        vertices = ((0.0, 0.0), (p / 2, 0.0), (p / 2, p / (2 * SQRT3)))
        sectors = (PillarSector((0.0, 0.0), 0.0, math.pi / 6),)
        fraction = 1.0 / 12.0
    elif kind == "triangle":
        vertices = ((0.0, 0.0), a1, a2)
        sectors = (
            PillarSector(vertices[0], 0.0, math.pi / 3),
            PillarSector(vertices[1], 2 * math.pi / 3, math.pi),
            PillarSector(vertices[2], 4 * math.pi / 3, 5 * math.pi / 3),
        )
        fraction = 0.5
    elif kind == "periodic":
        vertices = tuple(
            (s * a1[0] + t * a2[0], s * a1[1] + t * a2[1])
            for s, t in ((-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5))
        )
        sectors = (PillarSector((0.0, 0.0), 0.0, 2 * math.pi),)
        fraction = 1.0
    elif kind == "axisym":
        vertices = ()
        sectors = (PillarSector((0.0, 0.0), 0.0, 2 * math.pi),)
        fraction = 1.0
    else:
        raise ValueError(f"cell: unknown kind {kind!r} (allowed: {', '.join(CELL_KINDS)})")
    return PlaneCell(kind, p, vertices, sectors, fraction)


# --- the lattice under a probe ---------------------------------------------------------------
PROBE_PLACEMENTS = ("pillar", "centroid")


def placement_sector(placement: str) -> float:
    """Angle (rad) of the exact symmetry sector of a probe whose apex lies over a pillar centre
    (``"pillar"``: the point group 6mm, a 30-degree sector, 1/12) or over the centroid of three
    pillars (``"centroid"``: 3m, a 60-degree sector, 1/6). Other placements have less symmetry:
    over the midpoint of two neighbours 2mm (a quarter), anywhere else on a mirror line one
    mirror (a half), in general none (the whole probe)."""
    if placement == "pillar":
        return math.pi / 6
    if placement == "centroid":
        return math.pi / 3
    raise ValueError(f"placement: unknown {placement!r} (allowed: {', '.join(PROBE_PLACEMENTS)})")


def apex_to_pillar(pitch: float, pillar_radius: float, placement: str) -> float:
    """Distance (mm) from the probe's apex to the nearest pillar rim (0 over a pillar: the apex
    is on its top; p / sqrt(3) - r over a centroid)."""
    placement_sector(placement)
    return 0.0 if placement == "pillar" else pitch / SQRT3 - pillar_radius


def probe_lattice(pitch: float, placement: str, radius: float) -> tuple[tuple[float, float], ...]:
    """Pillar centres (mm) within ``radius`` of the probe's apex at the origin, nearest first, in
    the frame of its symmetry sector {0 <= theta <= :func:`placement_sector`}, whose sides are
    mirror lines of the lattice: over a pillar, the lattice as it is (mirrors at 0 and 30
    degrees); over a centroid, the lattice shifted by the centroid (a1 + a2) / 3 and turned by
    -30 degrees (its mirrors at 30, 90, 150 degrees go to 0, 60, 120)."""
    placement_sector(placement)
    a1, a2 = lattice_vectors(pitch)
    if placement == "pillar":
        shift, turn = (0.0, 0.0), 0.0
    else:
        shift, turn = ((a1[0] + a2[0]) / 3, (a1[1] + a2[1]) / 3), -math.pi / 6
    c, s = math.cos(turn), math.sin(turn)
    n = int(radius / pitch * 2 / SQRT3) + 2
    out = []
    for i in range(-n, n + 1):
        for j in range(-n, n + 1):
            x = i * a1[0] + j * a2[0] - shift[0]
            y = i * a1[1] + j * a2[1] - shift[1]
            x, y = c * x - s * y, s * x + c * y
            if math.hypot(x, y) <= radius:
                out.append((x, y))
    out.sort(key=lambda q: (round(math.hypot(*q), 12), math.atan2(q[1], q[0])))
    return tuple(out)


def sector_distance(point: tuple[float, float], angle: float) -> float:
    """Distance (mm) from ``point`` to the sector {0 <= theta <= angle} of the plane (angle <= pi)."""
    x, y = point
    theta = math.atan2(y, x)
    if 0.0 <= theta <= angle:
        return 0.0
    best = math.inf
    for ex, ey in ((1.0, 0.0), (math.cos(angle), math.sin(angle))):
        t = x * ex + y * ey
        best = min(best, math.hypot(x, y) if t <= 0 else math.hypot(x - t * ex, y - t * ey))
    return best


def model_angle(symmetry: str, placement: str) -> float:
    """Angle (rad) of the part of the plane a probe on pillars models, {0 <= theta <= angle}:
    the symmetry sector of its placement (:func:`placement_sector`) for ``"sector"``, pi for
    ``"half"`` (y >= 0: the frame of :func:`probe_lattice` has a mirror line on the x axis for
    both placements, so the half is exact under loads in the x-z plane, a sideways travel
    along x among them)."""
    if symmetry == "half":
        placement_sector(placement)
        return math.pi
    if symmetry == "sector":
        return placement_sector(placement)
    raise ValueError(f"symmetry: a probe on pillars is a 'sector' or a 'half', got {symmetry!r}")


def sector_centres(pitch: float, placement: str, radius: float,
                   reach: float, angle: float | None = None) -> tuple[tuple[float, float], ...]:
    """The centres of :func:`probe_lattice` within ``radius`` + ``reach`` of the apex and within
    ``reach`` of the sector {0 <= theta <= angle} (default: the placement's symmetry sector;
    pi: the half plane y >= 0): the pillars that a point of the sector within ``radius``
    of the apex can be nearest to when ``reach`` >= p / sqrt(3) (the circumradius of a pillar's
    Voronoi hexagon), or whose discs of radius ``reach`` meet that part of the sector."""
    if angle is None:
        angle = placement_sector(placement)
    return tuple(q for q in probe_lattice(pitch, placement, radius + reach)
                 if sector_distance(q, angle) <= reach)
