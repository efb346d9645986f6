"""Geometry builders: exact cell areas and volumes, named shapes, the requested rim resolution,
periodic identification, and the probe cap."""

import math

import ngsolve as ng
import numpy as np
import pytest

from geometry.cells import RimBand, lattice_cell, pillar_array
from geometry.lattice import (CELL_KINDS, PROBE_PLACEMENTS, apex_to_pillar, axisym_cell_radius,
                              hexagonal_cell_area, lattice_pitch, lattice_vectors, min_periodic_pitch,
                              placement_sector, plane_cell, probe_lattice, sector_centres)
from geometry import names as contract
from geometry.probe import PillarRings, grip_radius, probe
from ngrve import reference
from geometry.stats import mesh_statistics, pillared_statistics

R_PILLAR = 0.070
PITCHES = (0.268, 0.396, 0.652)  # SPEC: s + 2r for s = 0.128, 0.256, 0.512 mm
FRACTIONS = {"wedge": 1 / 12, "triangle": 1 / 2, "periodic": 1.0, "axisym": 1.0}


@pytest.mark.parametrize("kind", CELL_KINDS)
@pytest.mark.parametrize("pitch", PITCHES)
def test_plane_cell_area_and_normals(kind, pitch):
    cell = plane_cell(kind, pitch)
    assert cell.fraction == pytest.approx(FRACTIONS[kind], rel=1e-15)
    assert cell.area == pytest.approx(FRACTIONS[kind] * math.sqrt(3) / 2 * pitch**2, rel=1e-14)
    if kind == "axisym":
        assert math.pi * axisym_cell_radius(pitch) ** 2 == pytest.approx(cell.area, rel=1e-14)
        return
    assert cell.polygon_area == pytest.approx(cell.area, rel=1e-12)
    centroid = np.mean(cell.vertices, axis=0)
    for k, n in enumerate(cell.side_normals):
        assert math.hypot(*n) == pytest.approx(1.0, rel=1e-14)
        mid = 0.5 * (np.array(cell.vertices[k]) + np.array(cell.vertices[(k + 1) % len(cell.vertices)]))
        assert np.dot(mid - centroid, n) > 0  # outward
    # the pillar sectors add up to the pillars the cell holds
    assert sum(s.angle for s in cell.sectors) / (2 * math.pi) == pytest.approx(cell.fraction, rel=1e-14)


@pytest.mark.parametrize("pitch", PITCHES)
def test_lattice_vectors_span_the_hexagonal_cell(pitch):
    a1, a2 = lattice_vectors(pitch)
    assert math.hypot(*a1) == pytest.approx(pitch, rel=1e-15)
    assert math.hypot(*a2) == pytest.approx(pitch, rel=1e-15)
    assert math.hypot(a2[0] - a1[0], a2[1] - a1[1]) == pytest.approx(pitch, rel=1e-15)  # 60 degrees
    assert a1[0] * a2[1] - a1[1] * a2[0] == pytest.approx(hexagonal_cell_area(pitch), rel=1e-15)


def test_lattice_pitch_reads_the_spacing():
    # SPEC "Pillar lattice": the gap reading p = s + 2r, the pitch reading p = s
    assert [lattice_pitch(s, R_PILLAR) for s in (0.128, 0.256, 0.512)] == pytest.approx(PITCHES)
    assert lattice_pitch(0.256, R_PILLAR, "pitch") == 0.256
    with pytest.raises(ValueError, match="spacing_is"):
        lattice_pitch(0.256, R_PILLAR, "edge")


def test_grip_radius_and_hertz_indentation():
    assert grip_radius(5.0, 5.0) == pytest.approx(5.0, rel=1e-15)  # hemisphere: its equator
    assert grip_radius(1.0, 0.2) == pytest.approx(0.6, rel=1e-15)  # sqrt(H (2R - H))
    d = reference.hertz_indentation(0.02, 5.0, 1.2e-4)
    assert reference.hertz_force(0.02, 5.0, d) == pytest.approx(1.2e-4, rel=1e-14)  # the inverse


def test_boundary_name_contract():
    # the literal names the solver, the history files and user scripts rely on
    assert contract.interface_region("lattice") == "interface_pillar|interface_backing"
    assert contract.interface_region("probe") == "interface_contact|interface_outer"
    assert contract.interface_parts("probe") == ("interface_contact", "interface_outer")
    assert (contract.GRIP, contract.AXIS, contract.RIM) == ("grip", "axis", "rim")
    assert contract.symmetry_name(2) == "symmetry_2"
    assert contract.periodic_name(3) == "periodic_3"
    assert contract.periodic_side(1, "minus") == "periodic_1_minus"
    with pytest.raises(ValueError, match="side"):
        contract.periodic_side(1, "left")
    with pytest.raises(ValueError, match="model"):
        contract.interface_region("column")


def _boundary_measure(mesh, names):
    """Area of the named faces; axisymmetric meshes integrate 2 pi r along the edges."""
    weight = 2 * math.pi * ng.x if mesh.dim == 2 else 1.0
    return ng.Integrate(weight, mesh, ng.BND, definedon=mesh.Boundaries(names))


def _volume(mesh):
    weight = 2 * math.pi * ng.x if mesh.dim == 2 else 1.0
    return ng.Integrate(weight, mesh)


EXPECTED_NAMES = {
    "wedge": {"interface_pillar", "interface_backing", "grip", "symmetry_0", "symmetry_1", "symmetry_2"},
    "triangle": {"interface_pillar", "interface_backing", "grip", "symmetry_0", "symmetry_1", "symmetry_2"},
    "periodic": {"interface_pillar", "interface_backing", "grip", "periodic_1_minus", "periodic_1_plus",
                 "periodic_2_minus", "periodic_2_plus"},
    "axisym": {"interface_pillar", "interface_backing", "grip", "symmetry_0", "axis"},
}


@pytest.mark.parametrize("kind", CELL_KINDS)
@pytest.mark.parametrize("pitch", PITCHES)
@pytest.mark.parametrize("n", (6, 10))
def test_lattice_cell_mesh(kind, pitch, n):
    thickness = 0.6
    cell = lattice_cell(kind, R_PILLAR, pitch, thickness, R_PILLAR / n)
    mesh = ng.Mesh(cell.generate_mesh())
    mesh.Curve(2)
    assert set(mesh.GetBoundaries()) == EXPECTED_NAMES[kind]
    # exact areas: 1/12, 1/2 or 1 hexagonal cell; pillar tops to curved-geometry accuracy
    assert _boundary_measure(mesh, "interface_pillar|interface_backing") == pytest.approx(
        FRACTIONS[kind] * hexagonal_cell_area(pitch), rel=1e-10)
    assert _boundary_measure(mesh, "grip") == pytest.approx(cell.area, rel=1e-10)
    assert _boundary_measure(mesh, "interface_pillar") == pytest.approx(
        FRACTIONS[kind] * math.pi * R_PILLAR**2, rel=2e-5)
    assert _volume(mesh) == pytest.approx(cell.area * thickness, rel=1e-8)
    # the requested resolution: elements along the radius and element size at the rim
    stats = mesh_statistics(mesh, R_PILLAR)
    if mesh.dim == 3:
        assert 0.85 * n <= stats.elements_along_radius <= 1.2 * n, stats
        assert 0.8 <= stats.rim_edge_length / (R_PILLAR / n) <= 1.15, stats
        assert mesh.GetBBoundaries().count("rim") == len(cell.plane.sectors)
    else:
        assert 0.9 * n <= stats.elements_along_radius <= 1.1 * n, stats
        assert 0.8 <= stats.rim_edge_length / (R_PILLAR / n) <= 1.15, stats


@pytest.mark.parametrize("pitch", PITCHES)
def test_periodic_cell_identifies_opposite_faces(pitch):
    cell = lattice_cell("periodic", R_PILLAR, pitch, 0.6, R_PILLAR / 6)
    mesh = ng.Mesh(cell.generate_mesh())
    space = ng.Periodic(ng.H1(mesh, order=1))
    pts = np.array([p.p for p in mesh.ngmesh.Points()])
    for k, shift in cell.periodic_pairs.items():
        minus = _face_vertices(mesh, f"{k}_minus")
        plus = _face_vertices(mesh, f"{k}_plus")
        assert len(minus) == len(plus) > 0
        moved = pts[sorted(minus)] + np.array(shift)
        target = pts[sorted(plus)]
        # every vertex of the minus face lands on a vertex of the plus face
        dist = np.min(np.linalg.norm(moved[:, None, :] - target[None, :, :], axis=2), axis=1)
        assert dist.max() < 1e-10
    # one H1 DOF per identified vertex pair disappears from the free DOFs
    assert space.ndof - sum(space.FreeDofs()) > 0


def _face_vertices(mesh, name):
    return {v.nr for el in mesh.Elements(ng.BND) if el.mat == name for v in el.vertices}


def test_periodic_cell_rejects_pillar_crossing_sides():
    pitch = 0.99 * min_periodic_pitch(R_PILLAR)
    with pytest.raises(ValueError, match="pitch"):
        lattice_cell("periodic", R_PILLAR, pitch, 0.6, 0.01)


@pytest.mark.parametrize("kind", ("wedge", "triangle", "periodic"))
def test_symmetry_normals_match_mesh_normals(kind):
    cell = lattice_cell(kind, R_PILLAR, 0.396, 0.6, R_PILLAR / 6)
    mesh = ng.Mesh(cell.generate_mesh())
    _assert_mirror_normals(mesh, cell.symmetry_normals)


def _assert_mirror_normals(mesh, normals):
    """The mean outward normal of each named mirror face is the given one."""
    n = ng.specialcf.normal(3)
    for name, normal in normals.items():
        area = ng.Integrate(1, mesh, ng.BND, definedon=mesh.Boundaries(name))
        mean = [ng.Integrate(n[i], mesh, ng.BND, definedon=mesh.Boundaries(name)) / area
                for i in range(3)]
        assert np.allclose(mean, normal, atol=1e-10)


@pytest.mark.parametrize("bad", [dict(pillar_radius=-1.0), dict(pitch=0.1), dict(thickness=0.0),
                                 dict(rim_size=0.0)])
def test_lattice_cell_rejects_bad_input(bad):
    args = dict(pillar_radius=R_PILLAR, pitch=0.396, thickness=0.6, rim_size=0.01) | bad
    with pytest.raises(ValueError, match=next(iter(bad))):
        lattice_cell("wedge", args["pillar_radius"], args["pitch"], args["thickness"], args["rim_size"])


@pytest.mark.parametrize("kind", CELL_KINDS)
def test_pillar_array_volume(kind):
    pitch, height, backing = 0.396, 0.07, 0.035
    shape = pillar_array(kind, R_PILLAR, pitch, height, backing)
    cell = plane_cell(kind, pitch)
    pillar_area = cell.fraction * math.pi * R_PILLAR**2
    if kind == "axisym":  # the meridian section: plate rectangle and pillar rectangle
        expected = axisym_cell_radius(pitch) * backing + R_PILLAR * height
    else:
        expected = cell.area * backing + pillar_area * height
    assert shape.mass == pytest.approx(expected, rel=1e-6)


@pytest.mark.parametrize("symmetry", ("axisym", "quarter", "half", "sector30", "sector60"))
def test_probe_cap(symmetry):
    R, H, rho = 5.0, 2.0, 1.0
    h = 0.02 if symmetry == "axisym" else 0.1
    if symmetry.startswith("sector"):
        # max_size: the coarse default leaves a curving error of 2e-5 in the volume (1e-6 here)
        geo = probe("sector", R, H, rho, h, max_size=0.25, sector_angle=math.radians(int(symmetry[6:])))
        assert geo.fraction == pytest.approx(int(symmetry[6:]) / 360)
    else:
        geo = probe(symmetry, R, H, rho, h)
    mesh = ng.Mesh(geo.generate_mesh())
    mesh.Curve(2)
    assert {"interface_contact", "interface_outer", "grip"} <= set(mesh.GetBoundaries())
    volume = _volume(mesh) / geo.fraction
    assert volume == pytest.approx(math.pi * H**2 * (3 * R - H) / 3, rel=1e-5)
    # spherical cap area up to the radial distance rho: 2 pi R (R - sqrt(R^2 - rho^2))
    contact = _boundary_measure(mesh, "interface_contact") / geo.fraction
    assert contact == pytest.approx(2 * math.pi * R * (R - math.sqrt(R**2 - rho**2)), rel=1e-5)
    grip = _boundary_measure(mesh, "grip") / geo.fraction
    assert grip == pytest.approx(math.pi * geo.grip_radius**2, rel=1e-5)  # curved rim in 3D
    stats = mesh_statistics(mesh, rho, "interface_contact", "interface_outer")
    assert 0.85 <= stats.mean_edge_length_refined / h <= 1.15, stats


@pytest.mark.parametrize("placement", PROBE_PLACEMENTS)
def test_sector_centres_hold_the_nearest_pillar(placement):
    """Every point of the sector within the radius has its nearest pillar of the whole lattice
    among sector_centres (reach p / sqrt(3)), and the sector's sides are mirror lines of the
    lattice under the apex (each centre's mirror image is a centre)."""
    pitch, radius = 0.396, 1.2
    angle = placement_sector(placement)
    near = np.array(sector_centres(pitch, placement, radius, pitch / math.sqrt(3) * (1 + 1e-9)))
    every = np.array(probe_lattice(pitch, placement, radius + 2 * pitch))
    rng = np.random.default_rng(7)
    rho, theta = radius * np.sqrt(rng.random(4000)), angle * rng.random(4000)
    pts = np.column_stack([rho * np.cos(theta), rho * np.sin(theta)])
    d_near = np.min(np.linalg.norm(pts[:, None, :] - near[None], axis=2), axis=1)
    d_every = np.min(np.linalg.norm(pts[:, None, :] - every[None], axis=2), axis=1)
    assert np.allclose(d_near, d_every, atol=1e-12)
    for phi in (0.0, angle):  # reflection in the line at angle phi
        c, s = math.cos(2 * phi), math.sin(2 * phi)
        image = every @ np.array([[c, s], [s, -c]]).T
        gaps = np.min(np.linalg.norm(image[:, None, :] - every[None], axis=2), axis=1)
        inside = np.linalg.norm(every, axis=1) < radius + pitch
        assert np.all(gaps[inside] < 1e-9)
    assert apex_to_pillar(pitch, R_PILLAR, placement) == pytest.approx(
        np.min(np.linalg.norm(every, axis=1)) - R_PILLAR if placement == "centroid" else 0.0)


def test_probe_on_pillars_rings():
    """The sector probe with pillar rings: mirror normals as built, each pillar top of the rings
    meshed at its size, the rest of the contact zone coarser."""
    R, H, rho, pitch, h = 5.28, 2.0, 0.5, 0.396, R_PILLAR / 4
    centres = sector_centres(pitch, "pillar", rho, R_PILLAR + 2 * h)
    centres = tuple(c for c in centres if math.hypot(*c) - (R_PILLAR + 2 * h) < rho)
    assert centres == ((0.0, 0.0), (pitch, 0.0))
    rings = PillarRings(centres, (R_PILLAR, R_PILLAR + 2 * h), (h, h), pitch / 4)
    geo = probe("sector", R, H, rho, h, sector_angle=math.pi / 6, rings=rings)
    mesh = ng.Mesh(geo.generate_mesh())
    _assert_mirror_normals(mesh, geo.symmetry_normals)
    pts = np.array([v.point for v in mesh.vertices])
    top, between = [], []
    for el in mesh.Elements(ng.BND):
        if el.mat != "interface_contact":
            continue
        xyz = pts[[v.nr for v in el.vertices]]
        edge = np.mean([np.linalg.norm(xyz[i] - xyz[(i + 1) % 3]) for i in range(3)])
        d = min(math.hypot(*(xyz.mean(axis=0)[:2] - c)) for c in centres)
        (top if d < R_PILLAR - h else between if d > R_PILLAR + 4 * h else []).append(edge)
    assert 0.8 <= np.mean(top) / h <= 1.2, np.mean(top)
    assert np.mean(between) > 2 * h
    # the statistics measure at the pillar rims (both pillars' tops), not at the zone's edge
    stats = pillared_statistics(mesh, centres, R_PILLAR, "interface_contact")
    assert 0.8 <= stats.rim_edge_length / h <= 1.2, stats.rim_edge_length
    assert 0.8 * R_PILLAR / h <= stats.elements_along_radius <= 1.2 * R_PILLAR / h
    assert stats.refined_surface_elements > 0


@pytest.mark.parametrize("placement", PROBE_PLACEMENTS)
def test_half_probe_on_pillars(placement):
    """The half probe on pillars (y >= 0): its centres are those of the whole lattice that reach
    the half plane, mirror images of each other in the x axis (a mirror line of the lattice frame
    for both placements), and the ones of the sector among them; the half cap, cut at each pillar
    as the sector is, has one mirror face of normal -y, the volume and contact area of half the
    cap, and the pillar tops meshed at their size."""
    from geometry.lattice import model_angle

    # rho = 0.5 would put the six neighbours' outer cuts (0.396 + 0.105 mm) 1 um past the zone's
    # edge: slivers Netgen does not mesh
    R, H, rho, pitch, h = 5.28, 2.0, 0.55, 0.396, R_PILLAR / 4
    reach = R_PILLAR + 2 * h
    assert model_angle("half", placement) == math.pi
    assert model_angle("sector", placement) == placement_sector(placement)
    half = [c for c in sector_centres(pitch, placement, rho, reach, math.pi)
            if math.hypot(*c) - reach < rho]
    every = [c for c in probe_lattice(pitch, placement, rho + reach)
             if c[1] >= -reach and math.hypot(*c) - reach < rho]
    assert sorted(half) == sorted(every)
    for x, y in half:
        if y > reach:
            continue  # its image is below the half plane's reach
        assert min(math.hypot(x - u, -y - v) for u, v in half) < 1e-9
    sector = [c for c in sector_centres(pitch, placement, rho, reach) if math.hypot(*c) - reach < rho]
    assert set(sector) <= set(half) and len(half) > len(sector)
    rings = PillarRings(tuple(half), (R_PILLAR, reach), (h, h), pitch / 4)
    geo = probe("half", R, H, rho, h, rings=rings)
    assert geo.fraction == 0.5 and geo.rings is rings
    mesh = ng.Mesh(geo.generate_mesh())
    mesh.Curve(2)
    assert {"symmetry_0", "interface_contact", "interface_outer", "grip"} <= set(mesh.GetBoundaries())
    assert "symmetry_1" not in mesh.GetBoundaries()
    _assert_mirror_normals(mesh, geo.symmetry_normals)
    assert _volume(mesh) / geo.fraction == pytest.approx(math.pi * H**2 * (3 * R - H) / 3, rel=1e-4)
    contact = _boundary_measure(mesh, "interface_contact") / geo.fraction
    assert contact == pytest.approx(2 * math.pi * R * (R - math.sqrt(R**2 - rho**2)), rel=1e-4)
    stats = pillared_statistics(mesh, tuple(half), R_PILLAR, "interface_contact")
    assert 0.8 <= stats.rim_edge_length / h <= 1.2, stats.rim_edge_length


def test_probe_rejects_contact_zone_beyond_grip():
    with pytest.raises(ValueError, match="contact_radius"):
        probe("axisym", 5.0, 0.1, 2.0, 0.01)


def test_axisym_rim_band_sizes():
    """A rim band of size h/8 from r - 0.02 to r + 0.04 mm: the bottom edge's segments next to
    the rim are h/8 long (within 10%), those on the pillar top away from the band about h, and
    the names follow the contract (the rim vertex between a pillar and a backing segment)."""
    r, h = 0.07, 0.007
    band = RimBand(inner=0.02, outer=0.04, size=h / 8)
    geo = lattice_cell("axisym", r, 0.396, 0.6, h, band=band)
    mesh = ng.Mesh(geo.generate_mesh())
    lengths = {"band": [], "top": []}
    for el in mesh.Elements(ng.BND):
        if el.mat not in contract.LATTICE_INTERFACE:
            continue
        x = sorted(mesh[v].point[0] for v in el.vertices)
        where = "band" if r - band.inner + 1e-9 < x[0] and x[1] < r + band.outer - 1e-9 else (
            "top" if x[1] < r - band.inner - h else None)
        if where:
            lengths[where].append(x[1] - x[0])
        assert (el.mat == contract.INTERFACE_PILLAR) == (x[1] <= r + 1e-9)
    assert np.mean(lengths["band"]) == pytest.approx(band.size, rel=0.1)
    assert np.max(lengths["band"]) < 1.3 * band.size
    assert np.mean(lengths["top"]) == pytest.approx(h, rel=0.15)
    assert len(lengths["band"]) >= (band.inner + band.outer) / band.size * 0.9


@pytest.mark.parametrize("kind", ["wedge", "periodic"])
def test_prism_rim_band_sizes(kind):
    """A rim band of size h/2 from r - 0.02 to r + 0.04 mm on a 3D cell (around every pillar
    centre of the periodic cell): the interface triangles inside the band have mean edges of
    the band's size (within 15%: Netgen's 3D faces come out 5-12% above the maxh asked for,
    which asks 0.9 x), those on the pillar top inside it graded towards h, the band's faces
    cover exactly its ring, and the names follow the contract (pillar triangles within r)."""
    r, h = 0.07, 0.014
    band = RimBand(inner=0.02, outer=0.04, size=h / 2)
    geo = lattice_cell(kind, r, 0.396, 0.6, h, band=band)
    mesh = ng.Mesh(geo.generate_mesh())
    centres = np.array([s.centre for s in plane_cell(kind, 0.396).sectors])
    lengths = {"band": [], "top": []}
    band_area = 0.0
    for el in mesh.Elements(ng.BND):
        if el.mat not in contract.LATTICE_INTERFACE:
            continue
        p = np.array([mesh[v].point[:2] for v in el.vertices])
        dist = np.min(np.hypot(*(p[:, None, :] - centres[None, :, :]).transpose(2, 0, 1)), axis=1)
        edges = [np.linalg.norm(p[i] - p[j]) for i, j in ((0, 1), (1, 2), (2, 0))]
        if np.all(dist > r - band.inner - 1e-9) and np.all(dist < r + band.outer + 1e-9):
            lengths["band"] += edges
            (ax, ay), (bx, by) = p[1] - p[0], p[2] - p[0]
            band_area += 0.5 * abs(ax * by - ay * bx)
        elif np.all(dist < r - band.inner - h):
            lengths["top"] += edges
        assert (el.mat == contract.INTERFACE_PILLAR) == bool(np.all(dist <= r + 1e-9))
    assert np.mean(lengths["band"]) == pytest.approx(band.size, rel=0.15)
    # graded from the band to h (the pillar top inside it is only 3.6 h wide)
    assert 1.3 * band.size < np.mean(lengths["top"]) < 1.15 * h
    ring = math.pi * ((r + band.outer) ** 2 - (r - band.inner) ** 2) * FRACTIONS[kind]
    # the band's faces are the ring: its straight triangles' chords change the area by about
    # s^3 / (12 R) per segment of length s on an arc of radius R (measured: under 4e-5)
    assert band_area == pytest.approx(ring, rel=1e-3)


def test_axisym_rim_band_core_sizes():
    """A band of 2.2 um (l / 4) from r - 0.027 to r + 0.053 mm with a core of 0.125 um within
    1.5 um of the rim (a 0.5 um fillet, 3 radii, n = 4): the segments inside the core are
    0.125 um long (within 10%), those in the band beyond 3 um from the rim about 2.2 um, and
    the whole bottom edge takes about 3 times fewer segments than the uniform band would
    (measured 525 elements in all against 9954, for which Netgen's surface mesher fails)."""
    r, h = 0.07, 0.007
    band = RimBand(inner=0.027, outer=0.053, size=0.000125, core=0.0015, coarse=0.0022)
    mesh = ng.Mesh(lattice_cell("axisym", r, 0.396, 0.6, h, band=band).generate_mesh())
    lengths = {"core": [], "band": []}
    for el in mesh.Elements(ng.BND):
        if el.mat not in contract.LATTICE_INTERFACE:
            continue
        x = sorted(mesh[v].point[0] for v in el.vertices)
        if r - band.core - 1e-9 < x[0] and x[1] < r + band.core + 1e-9:
            lengths["core"].append(x[1] - x[0])
        elif (x[1] < r - 2 * band.core or x[0] > r + 2 * band.core) and (
                r - band.inner + 1e-9 < x[0] and x[1] < r + band.outer - 1e-9):
            lengths["band"].append(x[1] - x[0])
    assert np.mean(lengths["core"]) == pytest.approx(band.size, rel=0.1)
    assert len(lengths["core"]) >= 2 * band.core / band.size * 0.9
    assert np.mean(lengths["band"]) == pytest.approx(band.coarse, rel=0.15)
    assert np.max(lengths["band"]) < 1.3 * band.coarse


@pytest.mark.parametrize("kwargs", [dict(inner=0.0, outer=0.01, size=0.001),
                                    dict(inner=0.01, outer=0.01, size=0.01),
                                    dict(inner=0.01, outer=0.01, size=0.001, core=0.002, coarse=0.0005),
                                    dict(inner=0.01, outer=0.01, size=0.001, core=-1.0, coarse=0.002)])
def test_rim_band_rejects_bad_input(kwargs):
    for kind in ("axisym", "wedge"):
        with pytest.raises(ValueError, match="band"):
            lattice_cell(kind, 0.07, 0.396, 0.6, 0.007, band=RimBand(**kwargs))


def test_axisym_backing_size_beyond_inner():
    """``backing_size`` s = 2 um beyond ``backing_inner`` 0.25 mm (the Table 2 configuration 7
    cell, R = 0.342 mm): the bottom edge's segments there are s long (within 10%), the backing
    between the collar and 0.25 mm is left to the grading (segments far above s), and nothing
    changes on the pillar top."""
    r, h, s, inner = 0.07, 0.007, 0.002, 0.25
    plain = ng.Mesh(lattice_cell("axisym", r, 0.652, 0.6, h).generate_mesh())
    mesh = ng.Mesh(lattice_cell("axisym", r, 0.652, 0.6, h, backing_size=s,
                                backing_inner=inner).generate_mesh())

    def segments(m):
        out = {"outer": [], "middle": [], "top": []}
        for el in m.Elements(ng.BND):
            if el.mat not in contract.LATTICE_INTERFACE:
                continue
            x = sorted(m[v].point[0] for v in el.vertices)
            where = "outer" if x[0] >= inner - 1e-9 else ("top" if x[1] <= r + 1e-9 else "middle")
            out[where].append(x[1] - x[0])
        return out

    refined, coarse = segments(mesh), segments(plain)
    R = axisym_cell_radius(0.652)
    assert np.mean(refined["outer"]) == pytest.approx(s, rel=0.1)
    assert sum(refined["outer"]) == pytest.approx(R - inner, rel=1e-9)
    assert np.max(refined["middle"]) > 5 * s
    assert len(refined["top"]) == len(coarse["top"])
    assert np.mean(coarse["outer"] if coarse["outer"] else [R]) > 5 * s


def test_prism_backing_size_beyond_inner():
    """The wedge of configuration 7 with ``backing_size`` 8 um beyond 0.25 mm of the pillar
    axis: its interface triangles there have mean edges of 8 um (within 15%), those of the
    backing between the collar and 0.25 mm are coarser, and the refined triangles cover the
    wedge's backing beyond 0.25 mm (its area to 1e-3)."""
    r, h, s, inner, pitch = 0.07, 0.014, 0.008, 0.25, 0.652
    geo = lattice_cell("wedge", r, pitch, 0.6, h, backing_size=s, backing_inner=inner)
    mesh = ng.Mesh(geo.generate_mesh())
    lengths, middle, area = [], [], 0.0
    for el in mesh.Elements(ng.BND):
        if el.mat != contract.INTERFACE_BACKING:
            continue
        p = np.array([mesh[v].point[:2] for v in el.vertices])
        dist = np.hypot(p[:, 0], p[:, 1])
        edges = [np.linalg.norm(p[i] - p[j]) for i, j in ((0, 1), (1, 2), (2, 0))]
        if np.all(dist >= inner - 1e-9):
            lengths += edges
            (ax, ay), (bx, by) = p[1] - p[0], p[2] - p[0]
            area += 0.5 * abs(ax * by - ay * bx)
        elif np.all(dist < inner - 2 * s):
            middle += edges
    assert np.mean(lengths) == pytest.approx(s, rel=0.15)
    assert np.mean(middle) > 1.5 * s
    wedge = hexagonal_cell_area(pitch) / 12
    assert area == pytest.approx(wedge - math.pi * inner**2 / 12, rel=1e-3)


@pytest.mark.parametrize("kwargs", [{"backing_size": -1e-3}, {"backing_size": 1e-3, "backing_inner": 0.4}])
def test_backing_size_rejects_bad_input(kwargs):
    with pytest.raises(ValueError, match="backing_"):
        lattice_cell("wedge", 0.07, 0.652, 0.6, 0.007, **kwargs)
