"""Meshes of the larger symmetry cells assembled from mirror images of the wedge mesh.

The wedge (30-60-90 triangle: pillar centre O, half-pitch point M, centroid C; sides
``symmetry_0`` = OM on a bond line, ``symmetry_1`` = MC on a perpendicular bisector,
``symmetry_2`` = CO on a 30-degree line) tiles the lattice by reflections in its sides:

- ``triangle``: the 6 images about the centroid (reflections in ``symmetry_1`` and
  ``symmetry_2``) fill the equilateral triangle of three pillar centres; its sides are images of
  ``symmetry_0`` and are named ``symmetry_k`` by the triangle's own side k;
- ``periodic``: the 12 images about the pillar centre (reflections in ``symmetry_0`` and
  ``symmetry_2``) fill the hexagonal (Wigner-Seitz) cell of one pillar; its six sides, images of
  ``symmetry_1``, are identified pairwise by the lattice translations a1, a2 and a2 - a1
  (``periodic_k_minus`` / ``periodic_k_plus``, k = 1, 2, 3).

Every image carries the wedge's own elements, so the cells are discretised exactly alike: a
solution symmetric under the lattice's mirrors is the same on each of them, to round-off
(also its surface quadrature points are mirror images; see ``wedge_images``). The
elements are straight (no curved geometry behind them). Physics-free.
"""

from __future__ import annotations

import math

import numpy as np
from netgen import meshing

from .lattice import SQRT3, lattice_vectors, plane_cell
from .names import periodic_name, periodic_side, symmetry_name

_INTERNAL = {"triangle": (symmetry_name(1), symmetry_name(2)),
             "periodic": (symmetry_name(0), symmetry_name(2))}
_OUTER = {"triangle": symmetry_name(0), "periodic": symmetry_name(1)}
_COUNT = {"triangle": 6, "periodic": 12}


def _reflection(p0, normal) -> tuple[np.ndarray, np.ndarray]:
    """x -> A x + b, the mirror in the vertical plane through p0 (x, y) with unit normal (x, y)."""
    n = np.array([normal[0], normal[1], 0.0])
    A = np.eye(3) - 2 * np.outer(n, n)
    b = 2 * np.dot(n[:2], p0) * n
    return A, b


def _wedge_sides(pitch: float):
    cell = plane_cell("wedge", pitch)
    return {symmetry_name(k): (np.array(cell.vertices[k]), cell.side_normals[k]) for k in range(3)}


def image_maps(kind: str, pitch: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """The affine maps (A, b) of the wedge images that fill cell ``kind`` (see the docstring)."""
    if kind not in _INTERNAL:
        raise ValueError(f"kind: wedge images build 'triangle' or 'periodic', got {kind!r}")
    sides = _wedge_sides(pitch)
    centroid = np.array([pitch / 3, pitch / (6 * SQRT3), 0.0])  # of the wedge O, M, C
    maps = [(np.eye(3), np.zeros(3))]
    keys = [centroid]
    frontier = list(maps)
    while frontier and len(maps) <= _COUNT[kind]:
        A, b = frontier.pop()
        for name in _INTERNAL[kind]:
            p0, normal = sides[name]
            # the side's plane in the image: reflect in the image of the side
            q0 = A @ np.array([*p0, 0.0]) + b
            m = A @ np.array([normal[0], normal[1], 0.0])
            R, r = _reflection(q0[:2], m[:2])
            A2, b2 = R @ A, R @ b + r
            key = A2 @ centroid + b2
            if not any(np.allclose(key, k, rtol=0, atol=1e-9 * pitch) for k in keys):
                keys.append(key)
                maps.append((A2, b2))
                frontier.append((A2, b2))
    if len(maps) != _COUNT[kind]:
        raise RuntimeError(f"wedge images of {kind}: found {len(maps)}, expected {_COUNT[kind]}")
    return maps


def _merge(points: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Unique points (within tol) and the index of each input point among them."""
    from scipy.spatial import cKDTree

    tree = cKDTree(points)
    index = -np.ones(len(points), dtype=np.int64)
    unique = []
    for i in range(len(points)):
        if index[i] >= 0:
            continue
        near = tree.query_ball_point(points[i], tol)
        index[near] = len(unique)
        unique.append(points[i])
    return np.array(unique), index


def _translations(pitch: float) -> dict[int, tuple[float, float, float]]:
    """k -> the lattice translation a_k (k = 1, 2, 3; a3 = a2 - a1) that identifies the
    hexagonal cell's opposite sides ``periodic_k_minus`` and ``periodic_k_plus``."""
    a1, a2 = ((*a, 0.0) for a in lattice_vectors(pitch))
    return {1: a1, 2: a2, 3: (a2[0] - a1[0], a2[1], 0.0)}


def _hexagon_sides(pitch: float):
    """Lattice translations that identify the hexagonal cell's opposite sides."""
    return {k: np.array(a) for k, a in _translations(pitch).items()}


def image_translations(pitch: float) -> dict[str, tuple[float, float, float]]:
    """``periodic_k`` -> the translation from side ``periodic_k_minus`` to ``periodic_k_plus``."""
    return {periodic_name(k): a for k, a in _translations(pitch).items()}


def wedge_images(wedge_mesh, kind: str, pitch: float):
    """A ``netgen.meshing.Mesh`` of cell ``kind`` made of mirror images of ``wedge_mesh``
    (an ``ngsolve.Mesh`` of the wedge cell with its named faces)."""
    from ngsolve import BND, VOL

    maps = image_maps(kind, pitch)
    P = np.array([v.point for v in wedge_mesh.vertices])
    tets = np.array([[v.nr for v in el.vertices] for el in wedge_mesh.Elements(VOL)])
    faces, names = [], []
    for el in wedge_mesh.Elements(BND):
        faces.append([v.nr for v in el.vertices])
        names.append(el.mat)
    faces = np.array(faces)
    names = np.array(names)
    keep = ~np.isin(names, _INTERNAL[kind])
    all_points, all_tets, all_faces, all_names = [], [], [], []
    for k, (A, b) in enumerate(maps):
        offset = k * len(P)
        all_points.append(P @ A.T + b)
        flip = np.linalg.det(A) < 0
        t = tets + offset
        f = faces[keep] + offset
        if flip:  # a mirror reverses orientation: renumber to keep it positive
            t = t[:, [1, 0, 2, 3]]
            # swap vertices 1 and 2 of surface triangles: the collapsed (Duffy) quadrature
            # rules of degree >= 8 are invariant under that swap only (collapse at vertex 0), so
            # the quadrature points of the copy are the mirror images of the original's
            f = f[:, [0, 2, 1]]
        all_tets.append(t)
        all_faces.append(f)
        all_names.append(names[keep])
    points, index = _merge(np.vstack(all_points), tol=1e-9 * pitch)
    tets = index[np.vstack(all_tets)]
    faces = index[np.vstack(all_faces)]
    names = np.concatenate(all_names)
    names = _rename_outer(kind, pitch, points, faces, names)

    mesh = meshing.Mesh(dim=3)
    pids = [mesh.Add(meshing.MeshPoint(meshing.Pnt(*p))) for p in points]
    mesh.SetMaterial(1, "substrate")
    for t in tets:
        mesh.Add(meshing.Element3D(1, [pids[i] for i in t]))
    bc_names = sorted(set(names))
    for j, name in enumerate(bc_names):
        mesh.Add(meshing.FaceDescriptor(surfnr=j + 1, domin=1, domout=0, bc=j + 1))
        mesh.SetBCName(j, name)
    lookup = {name: j + 1 for j, name in enumerate(bc_names)}
    for f, name in zip(faces, names):
        mesh.Add(meshing.Element2D(lookup[name], [pids[i] for i in f]))
    if kind == "periodic":
        from scipy.spatial import cKDTree

        tree = cKDTree(points)
        for nr, (key, a) in enumerate(_hexagon_sides(pitch).items(), start=1):
            minus = np.unique(faces[names == periodic_side(key, "minus")])
            plus = set(np.unique(faces[names == periodic_side(key, "plus")]).tolist())
            for i in minus:
                dist, j = tree.query(points[i] + a)
                if dist > 1e-9 * pitch or j not in plus:
                    raise RuntimeError(f"{periodic_name(key)}: no image of point {points[i]} "
                                       "on the plus side")
                mesh.AddPointIdentification(pids[i], pids[j], identnr=nr,
                                            type=meshing.IdentificationType.PERIODIC)
    return mesh


def _rename_outer(kind, pitch, points, faces, names):
    """Name the outer sides by the target cell: the triangle's ``symmetry_k`` or the
    hexagon's ``periodic_k_minus|plus``."""
    names = names.astype(object)
    outer = names == _OUTER[kind]
    centres = points[faces[outer]].mean(axis=1)
    if kind == "triangle":
        cell = plane_cell("triangle", pitch)
        labels = []
        for c in centres:
            dist = [abs((c[0] - x0) * nx + (c[1] - y0) * ny)
                    for (x0, y0), (nx, ny) in zip(cell.vertices, cell.side_normals)]
            labels.append(symmetry_name(int(np.argmin(dist))))
    else:
        labels = []
        sides = _hexagon_sides(pitch)
        for c in centres:
            best = None
            for key, a in sides.items():
                s = float(np.dot(c, a) / np.dot(a, a))  # +-1/2 on the sides normal to a
                for sign, tag in ((-1, "minus"), (1, "plus")):
                    err = abs(s - sign * 0.5)
                    if best is None or err < best[0]:
                        best = (err, periodic_side(key, tag))
            labels.append(best[1])
    names[outer] = labels
    return names.astype(str)


def hexagon_vertices(pitch: float) -> tuple[tuple[float, float], ...]:
    """Corners of the hexagonal cell of the pillar at the origin (counter-clockwise)."""
    rho = pitch / SQRT3
    return tuple((rho * math.cos(math.pi / 6 + k * math.pi / 3), rho * math.sin(math.pi / 6 + k * math.pi / 3))
                 for k in range(6))
