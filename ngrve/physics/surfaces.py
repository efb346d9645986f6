"""Rigid analytic surfaces: the signed distance g(x) (mm) from a current point x to the rigid body.

The pillared PDMS (193 x stiffer than the substrate) is rigid and not meshed. Its body is the
backing {z <= -h} united with the pillars {rho <= r, -h <= z <= 0}, where rho is the horizontal
distance to the nearest pillar axis, r the pillar radius and h the pillar height; pillar tops lie
in z = 0. With s = rho - r the signed distance is

    s <= 0 (over a pillar):    g = z                         (z >= 0, above the top)
                               g = max(z, s)                 (z < 0, inside: negative)
    s > 0 (between pillars):   g = min(sqrt(s^2 + z^2), z + h) (z >= 0: rim edge or backing)
                               g = min(s, z + h)             (z < 0: pillar side or backing)

exact for convex pillars on a lattice, continuous everywhere, and differentiated by NGSolve for
the contact normal. A rim rounded with radius f (``fillet``) is the Minkowski sum of the pillar
shrunk by f with a ball of radius f: its distance is that of the shrunk sharp pillar minus f
(exact outside the pillar), which makes the normal turn smoothly around the rim.

Inside the pillar the nearest face is not the face a penetrating point came through: near the
convex rim edge a point pressed a little through the top is nearer the side wall, and its
contact force would push it out sideways, round the edge, instead of back up. With the entry
face ``side`` (a history field: 0 = it came through the top, 1 = through the side wall) the
distance inside the pillar is that to its entry face,

    s <= 0, z < 0:  g = z (side = 0) or g = s (side = 1),

equal to the signed distance wherever that face is the nearer one (everywhere but the
bisector's wrong side of the edge). :meth:`PillarArray.beside` gives the entry face of a point
outside the pillar: 1 beside the side wall (s > 0, z < 0), 0 elsewhere. With a fillet f these
hold for the shrunk pillar (s and z + f), inside which no penalty penetration reaches. The nearest axis is searched among the pillar centres that can be nearest to
a point of the cell (one for the wedge, three for the triangle, seven for the periodic rhombus);
the axisymmetric cell has its pillar on the axis, rho = r_current. The flat surface of the probe
model is g = z. The pillared surface of the probe model (``surface = "pillars"``) searches the
pillars that a point of its sector within GAP_REACH pitches of the refined contact zone can be
nearest to (:func:`geometry.lattice.sector_centres`; in its half, ``probe_symmetry = "half"``,
within the travel more, as the travel carries points over the lattice); farther out the sphere stands well clear
of the pillar tops and the gap, to a pillar farther than the nearest, is only too large. Square roots are guarded (sqrt(max(., eta^2)), both IfPos branches are evaluated).
"""

from __future__ import annotations

from dataclasses import dataclass

import ngsolve as ng

from geometry.lattice import SQRT3, lattice_vectors, model_angle, sector_centres

from .cohesive import maximum, minimum

# mm, guard of square roots at the pillar axis and the rim edge (the gap is exact farther from
# them than this; 1e-9 made it 1e-9 off at the fillet's centre line, the continuity test's TOL)
_ETA = 1e-12


def _guarded_sqrt(a):
    return ng.sqrt(maximum(a, 0 * a + _ETA * _ETA))


@dataclass(frozen=True)
class PillarArray:
    """Rigid pillars of radius r and height h on a backing plane, tops in z = 0."""

    radius: float
    height: float
    centres: tuple[tuple[float, float], ...] = ((0.0, 0.0),)
    fillet: float = 0.0  # mm, radius of the rounded rim (0 = sharp)

    def gap(self, x, y, z, side=None):
        """Distance of the current point (x, y, z) (CFs) to the pillar array (mm): signed
        (``side`` None), or inside the pillar to the entry face ``side`` (module doc)."""
        return self._gap_rho(self._rho(x, y), z, side)

    def gap_axisymmetric(self, r, z, side=None):
        """:meth:`gap` for a pillar on the axis; r = current radial coordinate (mm)."""
        return self._gap_rho(r, z, side)

    def beside(self, x, y, z):
        """Entry face of a point outside the pillar: 1 beside the side wall, else 0 (CF)."""
        return self._beside_rho(self._rho(x, y), z)

    def beside_axisymmetric(self, r, z):
        """:meth:`beside` for a pillar on the axis."""
        return self._beside_rho(r, z)

    def axis_distance(self, x, y):
        """Distance (mm, CF) of the point (x, y) from the nearest pillar axis."""
        return self._rho(x, y)

    def _rho(self, x, y):
        rho2 = None
        for cx, cy in self.centres:
            d2 = (x - cx) * (x - cx) + (y - cy) * (y - cy)
            rho2 = d2 if rho2 is None else minimum(rho2, d2)
        return _guarded_sqrt(rho2)

    def _beside_rho(self, rho, z):
        f = self.fillet
        return ng.IfPos(rho - (self.radius - f), ng.IfPos(-(z + f), 1.0, 0.0), 0.0)

    def _gap_rho(self, rho, z, side=None):
        # a rounded rim of radius f: distance to the sharp pillar shrunk by f, minus f
        f = self.fillet
        s = rho - (self.radius - f)
        zt = z + f
        inside = maximum(zt, s) if side is None else ng.IfPos(side - 0.5, s, zt)
        over = ng.IfPos(zt, zt, inside)
        pillar = ng.IfPos(zt, _guarded_sqrt(s * s + zt * zt), s)
        pillar = ng.IfPos(s, pillar, over) - f
        return minimum(pillar, z + self.height)


@dataclass(frozen=True)
class FlatSurface:
    """The rigid plane z = 0 (probe model)."""

    def gap(self, x, y, z, side=None):
        return z

    def gap_axisymmetric(self, r, z, side=None):
        return z

    def beside(self, x, y, z):
        return 0 * z

    def beside_axisymmetric(self, r, z):
        return 0 * z


def lattice_centres(kind: str, pitch: float) -> tuple[tuple[float, float], ...]:
    """Pillar centres that can be nearest to a point of symmetry cell ``kind`` (see module doc)."""
    a1, a2 = lattice_vectors(pitch)
    if kind in ("wedge", "axisym"):
        return ((0.0, 0.0),)
    if kind == "triangle":
        return ((0.0, 0.0), a1, a2)
    if kind == "periodic":
        out = [(0.0, 0.0)]
        for i, j in ((1, 0), (-1, 0), (0, 1), (0, -1), (1, -1), (-1, 1)):
            out.append((i * a1[0] + j * a2[0], i * a1[1] + j * a2[1]))
        return tuple(out)
    raise ValueError(f"cell: unknown kind {kind!r}")


# pitches beyond the probe's refined contact zone within which the gap is exact
GAP_REACH = 2.0


def probe_centres(config) -> tuple[tuple[float, float], ...]:
    """The pillar centres the gap of a probe on pillars searches (see the module doc)."""
    from ngrve.sizing import contact_zone_radius

    g = config.geometry
    radius = contact_zone_radius(config) + GAP_REACH * g.pitch
    # a sideways travel moves the substrate's points over the lattice by up to the travel
    reach = g.pitch / SQRT3 * (1 + 1e-9) + config.loading.shear_travel
    return sector_centres(g.pitch, g.probe_placement, radius, reach,
                          model_angle(g.probe_symmetry, g.probe_placement))


def rigid_surface(config) -> PillarArray | FlatSurface:
    """The rigid surface of a :class:`~ngrve.config.Config`: the flat of the probe model, the
    pillars under a probe, or the pillar array seen from its symmetry cell."""
    g = config.geometry
    if g.model == "probe":
        if g.surface == "flat":
            return FlatSurface()
        return PillarArray(g.pillar_radius, g.pillar_height, probe_centres(config), g.rim_fillet)
    return PillarArray(g.pillar_radius, g.pillar_height, lattice_centres(g.cell, g.pitch),
                       g.rim_fillet)
