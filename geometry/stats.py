"""Mesh statistics of a built cell or probe: counts and the element size at the refined zone.

``elements_along_radius`` is the measure of SPEC "Mesh measure": the pillar radius divided by the
mean edge length h of the surface mesh on the pillar tops (3D) or the number of segments on the
pillar top (2D axisymmetric, where it is an exact count). ``rim_edge_length`` is the mean length
of the mesh segments along the rim edge (3D) or of the two segments meeting at the rim (2D).
A probe on the pillars (:func:`pillared_statistics`) measures both at the pillar rims inside its
contact zone: the segments on the rim circles, and the pillar radius over the mean edge on the
pillar tops.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .names import INTERFACE_BACKING, INTERFACE_PILLAR


@dataclass(frozen=True)
class MeshStatistics:
    dim: int
    vertices: int
    elements: int
    surface_elements: int
    refined_surface_elements: int
    mean_edge_length_refined: float  # mm, on the refined interface part
    rim_edge_length: float           # mm, along the rim (nan if the shape has none)
    elements_along_radius: float     # pillar (or contact-zone) radius / mean refined edge length


def _boundary_elements(mesh, names: set[str]) -> list[list[int]]:
    from ngsolve import BND

    return [[v.nr for v in el.vertices] for el in mesh.Elements(BND) if el.mat in names]


def _edges(elements: list[list[int]]) -> set[tuple[int, int]]:
    """Undirected vertex pairs of the sides of the given boundary elements."""
    out = set()
    for v in elements:
        pairs = [(v[0], v[1])] if len(v) == 2 else [(v[k], v[(k + 1) % len(v)]) for k in range(len(v))]
        out.update((min(a, b), max(a, b)) for a, b in pairs)
    return out


def _mean_length(points: np.ndarray, pairs) -> float:
    if not pairs:
        return float("nan")
    idx = np.asarray(sorted(pairs))
    return float(np.linalg.norm(points[idx[:, 0]] - points[idx[:, 1]], axis=1).mean())


def mesh_statistics(mesh, radius: float, refined: str = INTERFACE_PILLAR,
                    outside: str = INTERFACE_BACKING) -> MeshStatistics:
    """Statistics of an NGSolve mesh whose refined surface region ``refined`` (of radius
    ``radius``, mm) meets the surface region ``outside`` along the rim."""
    points = np.array([p.p for p in mesh.ngmesh.Points()])
    inner = _boundary_elements(mesh, {refined})
    outer = _boundary_elements(mesh, {outside})
    inner_edges = _edges(inner)
    h = _mean_length(points, inner_edges)
    if mesh.dim == 3:
        rim = inner_edges & _edges(outer)
        along = radius / h
    else:
        rim_vertices = {v for s in inner for v in s} & {v for s in outer for v in s}
        rim = {e for e in inner_edges | _edges(outer) if rim_vertices & set(e)}
        along = float(len(inner))
    return _statistics(mesh, len(inner), h, _mean_length(points, rim), along)


def _statistics(mesh, refined: int, h: float, rim: float, along: float) -> MeshStatistics:
    """The counts of ``mesh`` with the refined zone's figures."""
    from ngsolve import BND

    return MeshStatistics(dim=mesh.dim, vertices=mesh.nv, elements=mesh.ne,
                          surface_elements=sum(1 for _ in mesh.Elements(BND)),
                          refined_surface_elements=refined, mean_edge_length_refined=h,
                          rim_edge_length=rim, elements_along_radius=along)


# a vertex within RIM_TOL x the radius of a rim circle lies on it (Netgen places the vertices of
# a cut curve on the curve)
RIM_TOL = 1e-6


def pillared_statistics(mesh, centres, radius: float, refined: str) -> MeshStatistics:
    """Statistics of a probe on the pillars (3D): its surface region ``refined`` is cut at the
    rims, the circles of ``radius`` (mm) about the pillar ``centres`` (x, y; mm). The refined
    part is the pillar tops (surface elements whose vertices are all within the rim of one
    pillar); ``rim_edge_length`` is the mean segment on the rim circles, and
    ``elements_along_radius`` the radius over the tops' mean edge."""
    points = np.array([p.p for p in mesh.ngmesh.Points()])
    xy = points[:, :2]
    c = np.asarray(centres, dtype=float).reshape(-1, 2)
    rho = np.linalg.norm(xy[:, None, :] - c[None, :, :], axis=2)  # vertex x centre
    nearest = np.argmin(rho, axis=1)
    rho_min = rho[np.arange(len(xy)), nearest]
    on_rim = np.abs(rho_min - radius) <= RIM_TOL * radius
    inside = rho_min <= radius * (1 + RIM_TOL)
    elements = _boundary_elements(mesh, {refined})
    tops = [v for v in elements if inside[v].all() and len(set(nearest[v])) == 1]
    edges = _edges(tops)
    rim = {(a, b) for a, b in edges if on_rim[a] and on_rim[b] and nearest[a] == nearest[b]}
    h = _mean_length(points, edges)
    return _statistics(mesh, len(tops), h, _mean_length(points, rim), radius / h)
