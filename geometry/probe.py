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

The grip face is the disc of radius sqrt(H (2 R - H)) (:func:`grip_radius`, the one home of that
formula). Netgen is imported only to build or mesh a shape: importing this module does not load it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .names import AXIS, GRIP, INTERFACE_CONTACT, INTERFACE_OUTER, symmetry_name
from .sizing import maxh

PROBE_SYMMETRIES = ("axisym", "quarter")
_TOL = 1e-9


def grip_radius(radius: float, height: float) -> float:
    """Radius (mm) of the grip face z = H of the cap of height H of a sphere of radius R (mm),
    sqrt(H (2 R - H))."""
    return math.sqrt(height * (2 * radius - height))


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

    @property
    def fraction(self) -> float:
        """Part of the whole probe the model holds (1 for axisym, 1/4 for quarter)."""
        return 1.0 if self.symmetry == "axisym" else 0.25

    @property
    def grip_radius(self) -> float:
        return grip_radius(self.radius, self.height)

    def occ_geometry(self):
        from netgen import occ

        return occ.OCCGeometry(self.shape, dim=self.dim)

    def generate_mesh(self):
        return self.occ_geometry().GenerateMesh(maxh=self.max_size, grading=self.grading)


def probe(symmetry: str, radius: float, height: float, contact_radius: float,
          contact_size: float, max_size: float = 0.0, grading: float = 0.3) -> ProbeGeometry:
    """Build the probe cap; ``max_size`` 0 picks height / 4."""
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
    if symmetry == "axisym":
        shape, normals = _axisym(radius, height, contact_radius, contact_size), {}
    elif symmetry == "quarter":
        shape = _quarter(radius, height, contact_radius, contact_size)
        normals = {symmetry_name(0): (-1.0, 0.0, 0.0), symmetry_name(1): (0.0, -1.0, 0.0)}
    else:
        raise ValueError(f"symmetry: unknown {symmetry!r} (allowed: {', '.join(PROBE_SYMMETRIES)})")
    dim = 2 if symmetry == "axisym" else 3
    return ProbeGeometry(symmetry, dim, shape, radius, height, contact_radius, contact_size,
                         max_size, grading, normals)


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
    for face in shape.faces:
        c = face.center
        pts = [(v.p.x, v.p.y, v.p.z) for v in face.vertices]
        if abs(c.x) < _TOL:
            face.name = symmetry_name(0)
        elif abs(c.y) < _TOL:
            face.name = symmetry_name(1)
        elif abs(c.z - H) < _TOL:
            face.name = GRIP
        elif pts and all(_on_sphere(*p, R) for p in pts):
            inside = math.hypot(c.x, c.y) < rho
            face.name = INTERFACE_CONTACT if inside else INTERFACE_OUTER
            if inside:
                face.maxh = maxh(h, 3)
    return shape
