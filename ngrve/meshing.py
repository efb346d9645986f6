"""From a :class:`~ngrve.config.Config` to a meshed geometry with its statistics.

The sizes come from :mod:`ngrve.sizing` (the rim size h, the rim band, the probe's contact zone,
the presets and per-model defaults); this module builds the geometry with them and meshes it.
On pillars (``geometry.surface = "pillars"``) what is refined in the probe's contact zone are the
rims of the pillars it reaches (:func:`probe_rings`): on the 7-pillar probe (R = 5.28 mm,
8.4e-4 N, 5 el/r) a zone of 0.5 mm left the second ring of pillars, bonded over 43% of its tops
at the preload, unrefined.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import ngsolve as ng

from geometry.cells import CellGeometry, lattice_cell, rim_rings
from geometry.images import hexagon_vertices, image_translations, wedge_images
from geometry.lattice import (PillarSector, PlaneCell, model_angle, placement_sector,
                              sector_centres)
from geometry.names import AXIS, GRIP, INTERFACE_CONTACT, LATTICE_INTERFACE, PROBE_INTERFACE, SIDE
from geometry.probe import PillarRings, ProbeGeometry, probe
from geometry.stats import MeshStatistics, mesh_statistics, pillared_statistics

from . import parallel, sizing
from .config import Config
from .errors import ConfigError

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class MeshedModel:
    """A built geometry, its NGSolve mesh (curved to ``curve_order``) and its statistics."""

    geometry: CellGeometry | ProbeGeometry
    mesh: ng.Mesh
    statistics: MeshStatistics
    rim_size: float       # mm, requested element size at the rim / in the contact zone
    build_seconds: float  # wall time of geometry + meshing + curving
    # distributed over MPI ranks (:mod:`ngrve.parallel`): ``mesh`` is this rank's part, ``whole``
    # the undistributed mesh on rank 0 (None elsewhere); on one process ``whole`` is None
    whole: ng.Mesh | None = None

    @property
    def serial_mesh(self) -> ng.Mesh | None:
        """The whole mesh where this process has it: ``mesh`` on one process, ``whole`` on rank 0."""
        return self.whole if self.whole is not None else (None if parallel.world().distributed else self.mesh)


def probe_rings(config: Config, h: float, rho: float) -> PillarRings:
    """The pillar rims a probe on pillars refines: every pillar whose collar (or band) meets the
    contact zone of radius ``rho`` within the sector, cut as the lattice cells cut theirs
    (:func:`geometry.cells.rim_rings`); the contact zone between them of size max(h, pitch / 4)."""
    g = config.geometry
    cuts, sizes = rim_rings("wedge", g.pillar_radius, g.pitch, h, sizing.rim_band(config))
    angle = model_angle(g.probe_symmetry, g.probe_placement)
    centres = tuple(c for c in sector_centres(g.pitch, g.probe_placement, rho, cuts[-1], angle)
                    if math.hypot(*c) - cuts[-1] < rho)
    return PillarRings(centres, tuple(cuts), tuple(sizes), max(h, g.pitch / 4))


def build_geometry(config: Config) -> CellGeometry | ProbeGeometry:
    """The OCC geometry of ``config`` (not yet meshed)."""
    g, m = config.geometry, config.mesh
    h = sizing.rim_size(config)
    if g.model == "lattice":
        return lattice_cell(g.cell, g.pillar_radius, g.pitch, g.substrate_thickness, h,
                            max_size=m.max_size, grading=m.grading, band=sizing.rim_band(config),
                            backing_size=sizing.backing_size(config), backing_inner=m.backing_inner)
    rho = sizing.contact_zone_radius(config)
    # on pillars the sector or the half (Config refuses the others), cut at each pillar
    rings = probe_rings(config, h, rho) if g.surface == "pillars" else None
    return probe(g.probe_symmetry, g.probe_radius, g.probe_height, rho, h, max_size=m.max_size,
                 grading=m.grading, sector_angle=placement_sector(g.probe_placement), rings=rings)


def _wedge_images(config: Config):
    """The cell of ``config`` meshed from mirror images of its wedge (mesh.build = wedge_images)."""
    g, m = config.geometry, config.mesh
    if g.model != "lattice" or g.cell == "axisym":
        raise ConfigError("mesh.build", f"'wedge_images' needs a lattice wedge, triangle or periodic "
                          f"cell, not {g.model if g.model != 'lattice' else g.cell!r} (allowed: netgen)")
    h = sizing.rim_size(config)
    band = sizing.rim_band(config)
    wedge = lattice_cell("wedge", g.pillar_radius, g.pitch, g.substrate_thickness, h,
                         max_size=m.max_size, grading=m.grading, band=band,
                         backing_size=sizing.backing_size(config), backing_inner=m.backing_inner)
    wedge_mesh = ng.Mesh(wedge.generate_mesh())
    if g.cell == "wedge":
        return wedge, wedge_mesh
    mesh = ng.Mesh(wedge_images(wedge_mesh, g.cell, g.pitch))
    if g.cell == "triangle":
        target = lattice_cell("triangle", g.pillar_radius, g.pitch, g.substrate_thickness, h,
                              max_size=m.max_size, grading=m.grading, band=band)
        return target, mesh
    plane = PlaneCell("periodic", g.pitch, hexagon_vertices(g.pitch),
                      (PillarSector((0.0, 0.0), 0.0, 2 * math.pi),), 1.0)
    geometry = CellGeometry("periodic", 3, None, plane, g.pillar_radius, g.substrate_thickness, h,
                            wedge.max_size, m.grading, {}, image_translations(g.pitch))
    return geometry, mesh


def build_mesh(config: Config, curve_order: int | None = None) -> MeshedModel:
    """Build and mesh the geometry of ``config``; curve the mesh to the displacement order
    (``mesh.build = "wedge_images"``: straight elements, see :mod:`geometry.images`)."""
    start = time.perf_counter()
    world = parallel.world()
    if world.distributed:
        return _distributed_mesh(config, curve_order, start)
    if config.mesh.build == "wedge_images":
        geometry, mesh = _wedge_images(config)
    else:
        geometry = build_geometry(config)
        mesh = ng.Mesh(geometry.generate_mesh())
        mesh.Curve(curve_order or config.mesh.order)
    return _model(config, geometry, mesh, start)


def _distributed_mesh(config: Config, curve_order: int | None, start: float) -> MeshedModel:
    """This rank's part of the mesh of ``config`` (:mod:`ngrve.parallel`): rank 0 meshes the
    whole (and keeps it, curved, as ``MeshedModel.whole`` for the statistics and the history
    file) and distributes it; every rank curves its part with the geometry it built itself."""
    world = parallel.world()
    parallel.check(config)  # mesh.build = "wedge_images" among what is not distributed
    whole = None
    geometry = build_geometry(config)
    occ = geometry.occ_geometry()
    order = curve_order or config.mesh.order
    if world.root:
        netgen_mesh = occ.GenerateMesh(maxh=geometry.max_size, grading=geometry.grading)
        whole = ng.Mesh(netgen_mesh.Copy())
        whole.Curve(order)
        part = parallel.distribute(netgen_mesh)
    else:
        part = parallel.distribute(None, occ)
    mesh = ng.Mesh(part)
    mesh.Curve(order)
    model = _model(config, geometry, whole, start) if world.root else None
    statistics, rim_size = world.bcast((model.statistics, model.rim_size) if model is not None else None)
    return MeshedModel(geometry, mesh, statistics, rim_size, time.perf_counter() - start, whole)


def _model(config: Config, geometry, mesh, start: float) -> MeshedModel:
    seconds = time.perf_counter() - start
    h = sizing.rim_size(config)
    band = sizing.rim_band(config)
    if band is not None:
        h = band.size  # the element size at the rim is the band's
    if isinstance(geometry, ProbeGeometry) and geometry.rings is not None:
        stats = pillared_statistics(mesh, geometry.rings.centres, config.geometry.pillar_radius,
                                    PROBE_INTERFACE[0])
    elif isinstance(geometry, ProbeGeometry):
        stats = mesh_statistics(mesh, geometry.contact_radius, *PROBE_INTERFACE)
    else:
        stats = mesh_statistics(mesh, geometry.pillar_radius, *LATTICE_INTERFACE)
    log.info("mesh %s: %d elements, %.2f elements along the radius, %.3f s",
             getattr(geometry, "kind", "probe"), stats.elements, stats.elements_along_radius, seconds)
    return MeshedModel(geometry, mesh, stats, h, seconds)


def write_mesh(mesh: ng.Mesh, path: str) -> str:
    """Write ``mesh`` as ParaView VTK (``.vtu``) or Netgen (``.vol``, ``.vol.gz``); return the path."""
    if path.endswith(".vtu"):
        ng.VTKOutput(mesh, coefs=[], names=[], filename=path[: -len(".vtu")], subdivision=0).Do()
        return path
    if path.endswith(".vol") or path.endswith(".vol.gz"):
        mesh.ngmesh.Save(path)
        return path
    raise ValueError(f"output: unknown mesh format of {path!r} (allowed: .vtu, .vol, .vol.gz)")


def column_model(radius: float, length: float, h: float) -> MeshedModel:
    """An axisymmetric column (radius, length in mm) standing on its ``interface_contact`` end,
    held at the ``grip`` end, free ``side``; element size h at the interface, growing away from
    it. The snap-back problem of :mod:`studies.stability` and the path-following tests: pulled
    off a rigid flat, a long compliant column releases its stretch energy faster than the
    cohesive zone can absorb it."""
    from netgen import occ

    start = time.perf_counter()
    shape = occ.WorkPlane().Rectangle(radius, length).Face()
    for edge in shape.edges:
        c = edge.center
        if abs(c.y) < 1e-9:
            edge.name = INTERFACE_CONTACT
            edge.maxh = h
        elif abs(c.y - length) < 1e-9:
            edge.name = GRIP
        elif abs(c.x) < 1e-9:
            edge.name = AXIS
        else:
            edge.name = SIDE
    geo = ProbeGeometry("axisym", 2, shape, radius=radius, height=length, contact_radius=radius,
                        contact_size=h, max_size=4 * h, grading=0.3)
    mesh = ng.Mesh(geo.generate_mesh())
    mesh.Curve(2)
    return MeshedModel(geo, mesh, None, h, time.perf_counter() - start)

