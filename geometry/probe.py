"""Netgen OCC builders of the smooth-contact probe: a compliant spherical cap on a rigid grip.

The cap of a sphere of radius R (mm) has its lowest point at the origin and its centre at
(0, 0, R); it is cut by the plane z = H (the cap height, 0 < H <= R), which is the ``grip`` face
moved rigidly. The curved surface is split by the cylinder of radius rho (the expected contact
radius, mm) about the z axis into ``interface_contact`` (rho > radial distance; refined to
element size h) and ``interface_outer``. Both are adhesive surfaces (names: :mod:`geometry.names`).

- ``axisym``: the half profile in the (r, z) plane as (x, y), edges ``interface_contact``,
  ``interface_outer``, ``grip``, ``axis``; and the inner edge r = rho, z > z(rho).
- ``quarter``: the quarter cap x, y >= 0 with mirror faces ``symmetry_0`` (x = 0, normal -x) and
  ``symmetry_1`` (y = 0, normal -y).
- ``half``: the half cap y >= 0 with the mirror face ``symmetry_0`` (y = 0, normal -y): the
  probe's symmetry under a load in the x-z plane (a sideways travel along x). With ``rings``
  (a probe on pillars, whose lattice frame has a mirror line on the x axis) it is cut at the
  pillars as the sector is.
- ``sector``: the sector 0 <= theta <= alpha of the cap (alpha = ``sector_angle``, 30 or 60
  degrees: the symmetry sector of a pillar lattice under the apex,
  :func:`geometry.lattice.placement_sector`), mirror faces ``symmetry_0`` (y = 0, normal -y) and
  ``symmetry_1`` (theta = alpha, normal (-sin alpha, cos alpha, 0)). With ``rings`` (a probe on
  pillars) the curved surface is also cut by the vertical cylinders of radii ``rings.cuts``
  about each pillar centre of ``rings.centres`` (reference positions: the incompressible
  substrate's surface points move little sideways under normal load), and the part inside cut k
  (the pillar top, the rim's collar or band) gets its size ``rings.sizes[k]``; the rest of the
  contact zone gets ``rings.between``.

The grip face is the disc of radius sqrt(H (2 R - H)) (:func:`grip_radius`, the one home of that
formula). Netgen is imported only to build or mesh a shape: importing this module does not load it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .names import AXIS, GRIP, INTERFACE_CONTACT, INTERFACE_OUTER, symmetry_name
from .sizing import maxh

PROBE_SYMMETRIES = ("axisym", "quarter", "half", "sector")
_TOL = 1e-9
_SEAM = 97.0  # degrees


def grip_radius(radius: float, height: float) -> float:
    """Radius (mm) of the grip face z = H of the cap of height H of a sphere of radius R (mm),
    sqrt(H (2 R - H))."""
    return math.sqrt(height * (2 * radius - height))


@dataclass(frozen=True)
class PillarRings:
    """Refinement of a probe's contact zone at the pillar rims: pillar ``centres`` (x, y) (mm),
    the radii ``cuts`` (mm, increasing) about each centre with the element size ``sizes`` (mm)
    of the disc or ring that ends at each, and the size ``between`` (mm) of the contact zone
    between them (:func:`geometry.cells.rim_rings` gives cuts and sizes)."""

    centres: tuple[tuple[float, float], ...]
    cuts: tuple[float, ...]
    sizes: tuple[float, ...]
    between: float


@dataclass(frozen=True)
class ProbeGeometry:
    symmetry: str
    dim: int
    shape: object
    radius: float
    height: float
    contact_radius: float
    contact_size: float
    max_size: float
    grading: float
    symmetry_normals: dict[str, tuple[float, ...]] = field(default_factory=dict)
    sector_angle: float = 0.0  # rad, sector symmetry only
    rings: PillarRings | None = None

    @property
    def fraction(self) -> float:
        """Part of the whole probe the model holds (1 for axisym, 1/4 for quarter, 1/2 for half,
        alpha / 2 pi for a sector of angle alpha)."""
        if self.symmetry == "sector":
            return self.sector_angle / (2 * math.pi)
        return {"axisym": 1.0, "quarter": 0.25, "half": 0.5}[self.symmetry]

    @property
    def grip_radius(self) -> float:
        return grip_radius(self.radius, self.height)

    def occ_geometry(self):
        from netgen import occ

        return occ.OCCGeometry(self.shape, dim=self.dim)

    def generate_mesh(self):
        return self.occ_geometry().GenerateMesh(maxh=self.max_size, grading=self.grading)


def probe(symmetry: str, radius: float, height: float, contact_radius: float,
          contact_size: float, max_size: float = 0.0, grading: float = 0.3,
          sector_angle: float = math.pi / 6, rings: PillarRings | None = None) -> ProbeGeometry:
    """Build the probe cap; ``max_size`` 0 picks height / 4; ``sector_angle`` (rad) for
    ``symmetry = "sector"`` only, ``rings`` for "sector" and "half"."""
    for name, value in (("radius", radius), ("height", height), ("contact_radius", contact_radius),
                        ("contact_size", contact_size)):
        if not value > 0:
            raise ValueError(f"{name}: must be > 0 mm, got {value}")
    if height > radius:
        raise ValueError(f"height: must not exceed the radius {radius} mm, got {height}")
    grip = grip_radius(radius, height)
    if contact_radius >= grip:
        raise ValueError(f"contact_radius: must be below the grip radius {grip:.6g} mm, "
                         f"got {contact_radius}")
    max_size = max_size or max(contact_size, height / 4)
    if rings is not None and symmetry not in ("sector", "half"):
        raise ValueError(f"rings: need symmetry 'sector' or 'half', got {symmetry!r}")
    if symmetry == "sector":
        if not 0 < sector_angle <= math.pi / 3 + _TOL:
            raise ValueError(f"sector_angle: must be in (0, pi/3] rad, got {sector_angle}")
        shape = _sector(radius, height, contact_radius, contact_size, sector_angle, rings)
        normals = {symmetry_name(0): (0.0, -1.0, 0.0),
                   symmetry_name(1): (-math.sin(sector_angle), math.cos(sector_angle), 0.0)}
        return ProbeGeometry(symmetry, 3, shape, radius, height, contact_radius, contact_size,
                             max_size, grading, normals, sector_angle, rings)
    if symmetry == "axisym":
        shape, normals = _axisym(radius, height, contact_radius, contact_size), {}
    elif symmetry == "quarter":
        shape = _quarter(radius, height, contact_radius, contact_size)
        normals = {symmetry_name(0): (-1.0, 0.0, 0.0), symmetry_name(1): (0.0, -1.0, 0.0)}
    elif symmetry == "half":
        shape = _half(radius, height, contact_radius, contact_size, rings)
        normals = {symmetry_name(0): (0.0, -1.0, 0.0)}
    else:
        raise ValueError(f"symmetry: unknown {symmetry!r} (allowed: {', '.join(PROBE_SYMMETRIES)})")
    dim = 2 if symmetry == "axisym" else 3
    return ProbeGeometry(symmetry, dim, shape, radius, height, contact_radius, contact_size,
                         max_size, grading, normals, rings=rings)


def _on_sphere(x: float, y: float, z: float, R: float) -> bool:
    return abs(math.sqrt(x * x + y * y + (z - R) ** 2) - R) < 1e-7 * R


def _axisym(R: float, H: float, rho: float, h: float):
    from netgen import occ

    disc = occ.WorkPlane().Circle(0, R, R).Face()
    inner = disc * occ.WorkPlane().Rectangle(rho, H).Face()
    outer = disc * occ.WorkPlane().MoveTo(rho, 0).Rectangle(R - rho, H).Face()
    shape = occ.Glue([inner, outer])
    for edge in shape.edges:
        pts = [(v.p.x, v.p.y) for v in edge.vertices]
        c = edge.center
        if all(abs(x) < _TOL for x, _ in pts):
            edge.name = AXIS
        elif all(abs(y - H) < _TOL for _, y in pts):
            edge.name = GRIP
        elif all(_on_sphere(x, 0.0, y, R) for x, y in pts) and not all(abs(x - rho) < _TOL for x, _ in pts):
            edge.name = INTERFACE_CONTACT if c.x < rho else INTERFACE_OUTER
            if c.x < rho:
                edge.maxh = maxh(h, 2)
    return shape


def _quarter(R: float, H: float, rho: float, h: float):
    from netgen import occ

    cap = occ.Sphere(occ.Pnt(0, 0, R), R) * occ.Box(occ.Pnt(0, 0, 0), occ.Pnt(R, R, H))
    cyl = occ.Cylinder(occ.Pnt(0, 0, 0), occ.Z, r=rho, h=H)
    shape = occ.Glue([cap * cyl, cap - cyl])
    return _name_cap_faces(shape, R, H, rho, ((1.0, 0.0), (0.0, 1.0)),
                           lambda face, inside: h if inside else None)


def _half(R: float, H: float, rho: float, h: float, rings: PillarRings | None = None):
    from netgen import occ

    cap = occ.Sphere(occ.Pnt(0, 0, R), R) * occ.Box(occ.Pnt(-R, 0, 0), occ.Pnt(R, R, H))
    if rings is not None:  # a probe on pillars: cut as the sector is
        return _name_cap_faces(_plugged(cap, R, H, rho, rings), R, H, rho, ((0.0, 1.0),),
                               _ring_size(h, rings))
    cyl = occ.Cylinder(occ.Pnt(0, 0, 0), occ.Z, r=rho, h=H)
    shape = occ.Glue([cap * cyl, cap - cyl])
    return _name_cap_faces(shape, R, H, rho, ((0.0, 1.0),),
                           lambda face, inside: h if inside else None)


def _name_cap_faces(shape, R: float, H: float, rho: float, mirrors, size):
    """Name the faces of a 3D cap and set their sizes: ``symmetry_k`` where a face (its vertices
    and its centre) lies in the vertical plane through the z axis of unit normal ``mirrors[k]``
    (nx, ny); ``grip`` at z = H; the sphere ``interface_contact`` inside the radial distance
    ``rho`` and ``interface_outer`` outside it, of element size ``size(face, inside)`` (mm, or
    None to leave it to the grading)."""
    for face in shape.faces:
        c = face.center
        pts = [(v.p.x, v.p.y, v.p.z) for v in face.vertices]
        mirror = next((k for k, (nx, ny) in enumerate(mirrors)
                       if pts and abs(nx * c.x + ny * c.y) < _TOL
                       and all(abs(nx * x + ny * y) < _TOL for x, y, _ in pts)), None)
        if mirror is not None:
            face.name = symmetry_name(mirror)
        elif abs(c.z - H) < _TOL:
            face.name = GRIP
        elif pts and all(_on_sphere(*p, R) for p in pts):
            inside = math.hypot(c.x, c.y) < rho
            face.name = INTERFACE_CONTACT if inside else INTERFACE_OUTER
            h = size(face, inside)
            if h is not None:
                face.maxh = maxh(h, 3)
    return shape


def _ring_of(face, rings: PillarRings) -> int | None:
    """Index of the smallest cut about one pillar centre whose disc holds the face (its vertices
    and its centre), or None."""
    pts = [(v.p.x, v.p.y) for v in face.vertices] + [(face.center.x, face.center.y)]
    best = None
    for cx, cy in rings.centres:
        for k, cut in enumerate(rings.cuts):
            if all(math.hypot(x - cx, y - cy) <= cut + 1e-7 for x, y in pts):
                best = k if best is None else min(best, k)
                break
    return best


def _sector(R: float, H: float, rho: float, h: float, alpha: float, rings: PillarRings | None):
    from netgen import occ

    L = 2 * R
    wedge = occ.WorkPlane().MoveTo(0, 0).LineTo(L, 0).LineTo(L, L * math.tan(alpha)).Close().Face()
    cap = occ.Sphere(occ.Pnt(0, 0, R), R) * wedge.Extrude(H)
    return _name_cap_faces(_plugged(cap, R, H, rho, rings), R, H, rho,
                           ((0.0, 1.0), (-math.sin(alpha), math.cos(alpha))), _ring_size(h, rings))


def _plugged(cap, R: float, H: float, rho: float, rings: PillarRings | None):
    """The cap glued with plugs: the contact zone's (radius rho about the z axis) and, with
    ``rings``, one per cut about each pillar centre."""
    from netgen import occ

    def cylinder(cx, cy, radius):
        # a plug reaching ``radius`` into the cap above the sphere (a cut through the whole cap
        # would split the volume into slivers); the seam turned off the mirror planes (at
        # multiples of 30 degrees through a pillar centre): a seam in a cutting plane empties
        # the intersection
        far = min(math.hypot(cx, cy) + radius, R)
        top = min(R - math.sqrt(R * R - far * far) + radius, H)
        axis = occ.Axis(occ.Pnt(cx, cy, 0), occ.Z)
        return occ.Cylinder(occ.Pnt(cx, cy, 0), occ.Z, r=radius, h=top).Rotate(axis, _SEAM) * cap

    pieces = [cap, cylinder(0.0, 0.0, rho)]
    for cx, cy in rings.centres if rings else ():
        pieces += [cylinder(cx, cy, cut) for cut in rings.cuts]
    return occ.Glue(pieces)


def _ring_size(h: float, rings: PillarRings | None):
    """The element size of a cap face: its ring's about a pillar, else the contact zone's
    (``rings.between`` on pillars, h without), else None (left to the grading)."""
    def size(face, inside):
        ring = _ring_of(face, rings) if rings else None
        if ring is not None:
            return rings.sizes[ring]
        return (rings.between if rings else h) if inside else None

    return size
