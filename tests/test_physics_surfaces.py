"""Signed distance g of ngrve.physics.surfaces (rigid pillars on a backing, tops in z = 0) against the
analytic distance, evaluated as NGSolve CoefficientFunctions at points of a tiny mesh.

- sharp rim: over the top, beside the pillar, above the plane outside the footprint, inside the
  pillar, under the backing;
- rounded rim (fillet f): over the top, on the fillet (45 degrees), beside the pillar;
- continuity across z = 0 and rho = r (and z = -f, rho = r - f with a fillet);
- the lattice centre lists: the gap of random points of each cell equals the brute-force
  distance to every pillar within 3 pitches;
- the entry face: inside the pillar the distance to the face a point came through (top or
  side wall), outside it the signed distance whatever the face; which face a point outside is
  beside;
- the flat probe surface.
"""

import math

import netgen.occ as occ
import ngsolve as ng
import numpy as np
import pytest

from geometry.lattice import plane_cell
from ngrve.physics.surfaces import FlatSurface, PillarArray, lattice_centres

R = 0.07  # mm, pillar radius
H = 0.07  # mm, pillar height
PITCHES = (0.268, 0.396, 0.652)  # SPEC: s + 2r for s = 0.128, 0.256, 0.512 mm
TOL = 1e-9  # mm

rng = np.random.default_rng(2024)


@pytest.fixture(scope="module")
def mesh():
    """A box covering every evaluation point: x, y in [-0.9, 1.0], z in [-0.2, 0.1] mm."""
    box = occ.Box(occ.Pnt(-0.9, -0.9, -0.2), occ.Pnt(1.0, 1.0, 0.1))
    return ng.Mesh(occ.OCCGeometry(box).GenerateMesh(maxh=2.0))


def evaluate(mesh, cf, x, y, z):
    x, y, z = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (x, y, z)))
    return np.asarray(cf(mesh(x.ravel(), y.ravel(), z.ravel()))).ravel()


def gap3d(mesh, surface, x, y, z):
    return evaluate(mesh, surface.gap(ng.x, ng.y, ng.z), x, y, z)


def gap_axi(mesh, surface, rho, z):
    """gap_axisymmetric(r = x, z) at points (rho, 0, z)."""
    return evaluate(mesh, surface.gap_axisymmetric(ng.x, ng.z), rho, 0.0, z)


def gap_both(mesh, surface, rho, z, centre=(0.0, 0.0)):
    """The 3D gap at points at distance rho from ``centre`` (random azimuths), and the
    axisymmetric gap at (rho, z)."""
    rho, z = np.broadcast_arrays(np.asarray(rho, float), np.asarray(z, float))
    phi = rng.uniform(0, 2 * np.pi, rho.shape)
    g3 = gap3d(mesh, surface, centre[0] + rho * np.cos(phi), centre[1] + rho * np.sin(phi), z)
    ga = gap_axi(mesh, PillarArray(surface.radius, surface.height, fillet=surface.fillet), rho, z)
    return g3, ga


def check(mesh, surface, rho, z, expect, centre=(0.0, 0.0)):
    g3, ga = gap_both(mesh, surface, rho, z, centre)
    expect = np.broadcast_to(expect, g3.shape)
    np.testing.assert_allclose(g3, expect, rtol=0, atol=TOL)
    np.testing.assert_allclose(ga, expect, rtol=0, atol=TOL)
    return g3


# --------------------------------------------------------------------------------------------
# Sharp rim
# --------------------------------------------------------------------------------------------

SHARP = PillarArray(R, H)


@pytest.mark.parametrize("centre", ((0.0, 0.0), (0.15, -0.1)))
def test_sharp_over_the_top(mesh, centre):
    surf = PillarArray(R, H, centres=(centre,))
    rho = rng.uniform(0.0, R * 0.999, 60)
    z = rng.uniform(1e-4, 0.09, 60)
    check(mesh, surf, rho, z, z, centre)


def test_sharp_beside_the_pillar(mesh):
    rho = rng.uniform(R * 1.001, 0.5, 80)
    z = rng.uniform(-H * 0.999, -1e-4, 80)
    g = check(mesh, SHARP, rho, z, np.minimum(rho - R, z + H))
    # both branches are exercised
    assert np.any(rho - R < z + H) and np.any(rho - R > z + H)
    assert np.all(g > 0)


def test_sharp_above_the_plane_outside_the_footprint(mesh):
    rho = rng.uniform(R * 1.001, 0.6, 80)
    z = rng.uniform(1e-4, 0.09, 80)
    expect = np.minimum(np.hypot(rho - R, z), z + H)
    check(mesh, SHARP, rho, z, expect)
    assert np.any(np.hypot(rho - R, z) < z + H) and np.any(np.hypot(rho - R, z) > z + H)


def test_sharp_inside_the_pillar(mesh):
    rho = rng.uniform(0.0, R * 0.999, 80)
    z = rng.uniform(-H * 0.999, -1e-4, 80)
    g = check(mesh, SHARP, rho, z, np.maximum(z, rho - R))
    assert np.all(g < 0)


def test_sharp_under_the_backing(mesh):
    rho = rng.uniform(R * 1.001, 0.6, 60)
    z = rng.uniform(-0.19, -H * 1.001, 60)
    g = check(mesh, SHARP, rho, z, z + H)
    assert np.all(g < 0)


def test_sharp_on_the_axis_and_on_the_boundary(mesh):
    # on the pillar axis (guarded square root) and on the top, the side, the backing
    np.testing.assert_allclose(gap3d(mesh, SHARP, 0.0, 0.0, [0.03, -0.02]), [0.03, -0.02], atol=TOL)
    np.testing.assert_allclose(gap3d(mesh, SHARP, [0.03, R, 0.3], 0.0, [0.0, -0.03, -H]), 0.0, atol=TOL)


# --------------------------------------------------------------------------------------------
# Rounded rim
# --------------------------------------------------------------------------------------------

FILLETS = (0.007, 0.02)


@pytest.mark.parametrize("f", FILLETS)
def test_fillet_over_the_top(mesh, f):
    surf = PillarArray(R, H, fillet=f)
    rho = rng.uniform(0.0, (R - f) * 0.999, 60)
    z = rng.uniform(1e-4, 0.09, 60)
    check(mesh, surf, rho, z, z)


@pytest.mark.parametrize("f", FILLETS)
def test_fillet_at_45_degrees(mesh, f):
    surf = PillarArray(R, H, fillet=f)
    t = np.array([0.3, 0.9, 1.0, 1.5, 3.0, 6.0]) * f
    c = math.cos(math.pi / 4)
    rho = R - f + t * c
    z = -f + t * c
    g = check(mesh, surf, rho, z, t - f)
    off = t != f
    assert np.all((g[off] < 0) == (t[off] < f))


@pytest.mark.parametrize("f", FILLETS)
def test_fillet_beside_the_pillar(mesh, f):
    surf = PillarArray(R, H, fillet=f)
    z = rng.uniform(-H * 0.6, -f * 1.001, 60)
    rho = R + rng.uniform(1e-4, 0.9, 60) * (z + H)  # rho - r < z + h: the pillar side is nearest
    check(mesh, surf, rho, z, rho - R)


@pytest.mark.parametrize("f", FILLETS)
def test_fillet_above_outside(mesh, f):
    """Outside the pillar the rounded rim is exact: distance to the torus of the rim."""
    surf = PillarArray(R, H, fillet=f)
    rho = rng.uniform(R - f + 1e-4, 0.5, 80)
    z = rng.uniform(-f + 1e-4, 0.09, 80)
    expect = np.minimum(np.hypot(rho - (R - f), z + f) - f, z + H)
    g = check(mesh, surf, rho, z, expect)
    assert np.any(g > 0) and np.any(np.hypot(rho - (R - f), z + f) - f < z + H)


# --------------------------------------------------------------------------------------------
# Continuity
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("f", (0.0, *FILLETS))
def test_continuity(mesh, f):
    surf = PillarArray(R, H, fillet=f)
    d = 1e-12
    # across z = 0 (and z = -f) for rho on both sides of the rim
    rho = np.linspace(0.0, 0.4, 81)
    for z0 in {0.0, -f}:
        lo, _ = gap_both(mesh, surf, rho, z0 - d)
        hi, _ = gap_both(mesh, surf, rho, z0 + d)
        np.testing.assert_allclose(lo, hi, rtol=0, atol=TOL)
        lo, hi = gap_axi(mesh, surf, rho, z0 - d), gap_axi(mesh, surf, rho, z0 + d)
        np.testing.assert_allclose(lo, hi, rtol=0, atol=TOL)
    # across rho = r (and rho = r - f) for z above, beside and below the pillar
    z = np.linspace(-0.15, 0.08, 93)
    for r0 in {R, R - f}:
        lo, _ = gap_both(mesh, surf, r0 - d, z)
        hi, _ = gap_both(mesh, surf, r0 + d, z)
        np.testing.assert_allclose(lo, hi, rtol=0, atol=TOL)
        lo, hi = gap_axi(mesh, surf, r0 - d, z), gap_axi(mesh, surf, r0 + d, z)
        np.testing.assert_allclose(lo, hi, rtol=0, atol=TOL)


# --------------------------------------------------------------------------------------------
# Entry face
# --------------------------------------------------------------------------------------------


def gap_side(mesh, surface, rho, z, side, centre=(0.15, -0.1)):
    """The 3D and axisymmetric gap with the entry face ``side`` (0 / 1) at (rho, z)."""
    rho, z = np.broadcast_arrays(np.asarray(rho, float), np.asarray(z, float))
    phi = rng.uniform(0, 2 * np.pi, rho.shape)
    x, y = centre[0] + rho * np.cos(phi), centre[1] + rho * np.sin(phi)
    side = ng.CF(float(side))
    g3 = evaluate(mesh, surface.gap(ng.x, ng.y, ng.z, side=side), x, y, z)
    axi = PillarArray(surface.radius, surface.height, fillet=surface.fillet)
    ga = evaluate(mesh, axi.gap_axisymmetric(ng.x, ng.z, side=side), rho, 0.0, z)
    return g3, ga


@pytest.mark.parametrize("f", (0.0, 0.007))
def test_entry_face_inside_the_pillar(mesh, f):
    """Under the top of the (shrunk) pillar the gap is the distance to the entry face: z + f
    through the top, rho - (r - f) through the side wall, whichever is nearer; minus f."""
    surf = PillarArray(R, H, centres=((0.15, -0.1),), fillet=f)
    rho = rng.uniform(0.0, (R - f) * 0.999, 80)
    z = -f - rng.uniform(1e-4, 0.5 * H, 80)
    for side, expect in ((0, z + f - f), (1, rho - (R - f) - f)):
        g3, ga = gap_side(mesh, surf, rho, z, side)
        np.testing.assert_allclose(g3, expect, rtol=0, atol=TOL)
        np.testing.assert_allclose(ga, expect, rtol=0, atol=TOL)
    # near the edge the two differ: the top is not the nearest face of a point pushed through
    # it beside the side wall
    near = (R - f - rho < -(z + f))
    assert near.any() and (~near).any()


@pytest.mark.parametrize("f", (0.0, 0.007))
def test_entry_face_outside_is_the_signed_distance(mesh, f):
    """Outside the pillar (over the top, round the rim, beside it, above the backing) the entry
    face changes nothing."""
    surf = PillarArray(R, H, centres=((0.15, -0.1),), fillet=f)
    rho = np.concatenate([rng.uniform(0.0, R, 40), rng.uniform(R * 1.001, 0.4, 80)])
    z = np.concatenate([rng.uniform(1e-4, 0.09, 40), rng.uniform(-0.9 * H, 0.09, 80)])
    signed, _ = gap_both(mesh, surf, rho, z, centre=(0.15, -0.1))
    outside = signed > 0
    assert outside.sum() > 80
    for side in (0, 1):
        g3, ga = gap_side(mesh, surf, rho[outside], z[outside], side)
        np.testing.assert_allclose(g3, signed[outside], rtol=0, atol=TOL)
        np.testing.assert_allclose(ga, signed[outside], rtol=0, atol=TOL)


@pytest.mark.parametrize("f", (0.0, 0.007))
def test_beside_the_side_wall(mesh, f):
    """1 outside the (shrunk) pillar's radius below its top, 0 over the top and above it."""
    surf = PillarArray(R, H, centres=((0.15, -0.1),), fillet=f)
    axi = PillarArray(R, H, fillet=f)
    rho = np.concatenate([rng.uniform(R - f + 1e-4, 0.4, 40), rng.uniform(0.0, 0.4, 40)])
    z = np.concatenate([-f - rng.uniform(1e-4, 0.9 * H, 40), -f + rng.uniform(1e-4, 0.1, 40)])
    expect = np.repeat([1.0, 0.0], 40)
    phi = rng.uniform(0, 2 * np.pi, rho.shape)
    x, y = 0.15 + rho * np.cos(phi), -0.1 + rho * np.sin(phi)
    np.testing.assert_array_equal(evaluate(mesh, surf.beside(ng.x, ng.y, ng.z), x, y, z), expect)
    np.testing.assert_array_equal(
        evaluate(mesh, axi.beside_axisymmetric(ng.x, ng.z), rho, 0.0, z), expect)
    flat = FlatSurface()
    assert np.all(evaluate(mesh, flat.beside(ng.x, ng.y, ng.z), x, y, z) == 0)


# --------------------------------------------------------------------------------------------
# Lattice centres
# --------------------------------------------------------------------------------------------


def random_points_in_polygon(vertices, n):
    """Uniform random points in a convex polygon (fan triangulation from the first vertex)."""
    v = np.asarray(vertices, dtype=float)
    tris = [(v[0], v[i], v[i + 1]) for i in range(1, len(v) - 1)]
    areas = np.array([abs((b - a)[0] * (c - a)[1] - (b - a)[1] * (c - a)[0]) / 2 for a, b, c in tris])
    which = rng.choice(len(tris), size=n, p=areas / areas.sum())
    u, w = rng.uniform(size=(2, n))
    flip = u + w > 1
    u[flip], w[flip] = 1 - u[flip], 1 - w[flip]
    a = np.array([tris[k][0] for k in which])
    b = np.array([tris[k][1] for k in which])
    c = np.array([tris[k][2] for k in which])
    return a + u[:, None] * (b - a) + w[:, None] * (c - a)


def lattice_points(pitch, around, reach):
    """All hexagonal lattice points (a1 = (p, 0), a2 = (p/2, p sqrt3/2)) within ``reach`` of
    ``around``."""
    n = int(math.ceil(reach / pitch)) + 3
    i, j = np.meshgrid(np.arange(-n, n + 1), np.arange(-n, n + 1))
    pts = np.stack([pitch * (i + 0.5 * j), pitch * math.sqrt(3) / 2 * j], axis=-1).reshape(-1, 2)
    return pts[np.hypot(*(pts - around).T) <= reach]


def brute_force_gap(xy, z, pitch, f):
    """Distance from (x, y, z), z > 0, to the union of all rounded pillars within 3 pitches and
    the backing."""
    out = np.empty(len(xy))
    for k, p in enumerate(xy):
        c = lattice_points(pitch, p, 3 * pitch)
        rho = np.hypot(*(c - p).T)
        d = np.where(rho <= R - f, z, np.hypot(rho - (R - f), z + f) - f)
        out[k] = min(d.min(), z + H)
    return out


@pytest.mark.parametrize("f", (0.0, 0.007))
@pytest.mark.parametrize("pitch", PITCHES)
@pytest.mark.parametrize("kind", ("triangle", "periodic"))
def test_lattice_centres_give_the_nearest_pillar(mesh, kind, pitch, f):
    centres = lattice_centres(kind, pitch)
    assert len(centres) == {"triangle": 3, "periodic": 7}[kind]
    surf = PillarArray(R, H, centres=centres, fillet=f)
    xy = random_points_in_polygon(plane_cell(kind, pitch).vertices, 300)
    # the cell's corners too (farthest from its own pillar)
    xy = np.concatenate([xy, np.asarray(plane_cell(kind, pitch).vertices, float) * (1 - 1e-9)])
    for z in (0.01, 0.001):
        g = gap3d(mesh, surf, xy[:, 0], xy[:, 1], z)
        expect = brute_force_gap(xy, z, pitch, f)
        np.testing.assert_allclose(g, expect, rtol=0, atol=TOL)
    # the test is not trivial: some points are over a pillar, some not, and for some the nearest
    # pillar is not the one at the origin
    rho0 = np.hypot(xy[:, 0], xy[:, 1])
    assert np.any(rho0 < R - f) and np.any(rho0 > R)
    off_origin = [np.hypot(*(lattice_points(pitch, p, 3 * pitch) - p).T).min() < np.hypot(*p) - 1e-9 for p in xy]
    assert any(off_origin)


def test_lattice_centres_single_and_unknown():
    assert lattice_centres("wedge", 0.396) == ((0.0, 0.0),)
    assert lattice_centres("axisym", 0.396) == ((0.0, 0.0),)
    p = 0.396
    tri = np.array(lattice_centres("triangle", p))
    np.testing.assert_allclose(tri, plane_cell("triangle", p).vertices, rtol=0, atol=1e-15)
    per = np.array(lattice_centres("periodic", p))
    np.testing.assert_allclose(per[0], (0.0, 0.0), atol=0)
    np.testing.assert_allclose(np.hypot(*per[1:].T), p, rtol=1e-14)  # the six nearest neighbours
    assert len({(round(a, 12), round(b, 12)) for a, b in per}) == 7
    with pytest.raises(ValueError, match="unknown kind"):
        lattice_centres("square", p)


# --------------------------------------------------------------------------------------------
# Flat surface
# --------------------------------------------------------------------------------------------


def test_flat_surface(mesh):
    flat = FlatSurface()
    x = rng.uniform(-0.8, 0.9, 50)
    y = rng.uniform(-0.8, 0.9, 50)
    z = rng.uniform(-0.19, 0.09, 50)
    np.testing.assert_allclose(evaluate(mesh, flat.gap(ng.x, ng.y, ng.z), x, y, z), z, rtol=0, atol=1e-14)
    np.testing.assert_allclose(
        evaluate(mesh, flat.gap_axisymmetric(ng.x, ng.z), np.abs(x), 0.0, z), z, rtol=0, atol=1e-14
    )
    assert flat.gap(1.0, 2.0, -0.25) == -0.25
