"""Incompressible neo-Hookean mixed (u, p) core against analytic solutions.

- homogeneous uniaxial stretch/compression: P = mu (lambda - lambda^-2), J = 1, 3D and
  axisymmetric, reaction force from the discrete residual on the grip;
- convergence rates on smooth manufactured finite-strain solutions (isochoric maps, so J = 1
  exactly): Taylor-Hood P2/P1 must give |u - u_h|_H1 = O(h^2) and ||p - p_h||_L2 = O(h^2).
"""

import math

import ngsolve as ng
import numpy as np
import pytest
from ngsolve import CF, Id, cos, pi, sin, sqrt, x, y, z
from ngsolve.meshes import MakeStructured2DMesh, MakeStructured3DMesh
from netgen.occ import X, Y, Z, Box, OCCGeometry, Pnt, Rectangle

from ngrve.solve import newton
from ngrve.solve.linear import DirectSolver, dof_weights
from ngrve.physics.compiled import compiler
from ngrve.physics.hyperelastic import MixedField, NeoHookean, bulk_energy, compiled_bulk_energy

MU = 0.005  # MPa, the substrate (SPEC Table 1)
STRETCHES = [0.6, 0.8, 0.95, 1.1, 1.5, 2.0]


def _energy_form(field, material, extra=None):
    u, p = field.split()
    energy = bulk_energy(field, material, u, p)
    if extra is not None:
        energy = energy + extra(u, p)
    form = ng.BilinearForm(field.space, symmetric=True)
    form += ng.Variation(energy.Compile() * ng.dx)
    return form


def _reaction(form, field, component, boundary):
    """Consistent reaction: residual tested with the indicator of the boundary's DOFs."""
    indicator = ng.GridFunction(field.space)
    indicator.components[component].Set(1, definedon=field.mesh.Boundaries(boundary))
    res = field.gfu.vec.CreateVector()
    form.Apply(field.gfu.vec, res)
    return ng.InnerProduct(res, indicator.vec)


def _stretch_path(field, form, component, boundary, coord, lam, length, scales):
    """Ramp the grip displacement to (lam - 1) * length in a few steps; return the result."""
    weights = dof_weights(field.space, scales)
    linear = DirectSolver()
    free = field.space.FreeDofs()
    system = newton.Equilibrium(form, field.gfu.vec, free, weights, linear)
    target = ng.GridFunction(field.space)
    increment = field.gfu.vec.CreateVector()
    for s in np.linspace(0, 1, 5)[1:]:
        stretch = 1 + s * (lam - 1)
        target.vec.data = field.gfu.vec
        target.components[component].Set((stretch - 1) * coord,
                                         definedon=field.mesh.Boundaries(boundary))
        increment.data = target.vec - field.gfu.vec
        assert newton.predict(form, field.gfu.vec, free, increment, linear)
        result = newton.solve(system, newton.NewtonOptions(tol=1e-10))
        assert result.converged, result
    return result


def _j_error(field):
    u, _ = field.fields()
    J = ng.Det(field.deformation_gradient(u))
    return math.sqrt(ng.Integrate((J - 1) ** 2, field.mesh) / ng.Integrate(1, field.mesh))


@pytest.fixture(scope="module")
def cube_mesh():
    box = Box(Pnt(0, 0, 0), Pnt(1, 1, 1))
    box.faces.Min(X).name = "x0"
    box.faces.Min(Y).name = "y0"
    box.faces.Min(Z).name = "z0"
    box.faces.Max(Z).name = "top"
    return ng.Mesh(OCCGeometry(box).GenerateMesh(maxh=0.5))


@pytest.mark.parametrize("lam", STRETCHES)
def test_uniaxial_3d(cube_mesh, lam):
    field = MixedField(cube_mesh, order=2, fixed={"x": "x0", "y": "y0", "z": "z0|top"})
    form = _energy_form(field, NeoHookean(MU))
    _stretch_path(field, form, 2, "top", z, lam, 1.0, {0: MU, 1: MU, 2: MU, 3: 1.0})
    force = _reaction(form, field, 2, "top")  # unit reference area
    exact = MU * (lam - lam**-2)
    assert force == pytest.approx(exact, rel=1e-8)
    assert _j_error(field) < 1e-9
    _, p = field.fields()
    assert ng.Integrate(p, cube_mesh) == pytest.approx(MU * (1 / lam - 1), rel=1e-7)


@pytest.mark.parametrize("lam", STRETCHES)
def test_uniaxial_axisymmetric(lam):
    R0, L = 0.3, 0.5
    face = Rectangle(R0, L).Face()
    face.edges.Min(Y).name = "bottom"
    face.edges.Max(Y).name = "top"
    face.edges.Min(X).name = "axis"
    face.edges.Max(X).name = "outer"
    mesh = ng.Mesh(OCCGeometry(face, dim=2).GenerateMesh(maxh=0.15))
    field = MixedField(mesh, order=2, axisymmetric=True, fixed={"x": "axis", "y": "bottom|top"})
    form = _energy_form(field, NeoHookean(MU))
    area = math.pi * R0**2
    _stretch_path(field, form, 1, "top", y, lam, L, {0: MU * area, 1: MU * area, 2: area * L})
    force = _reaction(form, field, 1, "top")
    assert force == pytest.approx(MU * (lam - lam**-2) * area, rel=1e-8)
    assert _j_error(field) < 1e-9
    # the lateral surface moves to the incompressible radius R0 / sqrt(lam)
    ur = field.gfu.components[0]
    assert ur(mesh(R0, 0.5 * L)) == pytest.approx(R0 * (lam**-0.5 - 1), rel=1e-7, abs=1e-12)


def _rate(hs, errors):
    return np.polyfit(np.log(hs), np.log(errors), 1)[0]


def _manufactured_solve(field, material, u_exact, F_exact, p_exact, order=8):
    """Solve L(F,p) stationary with the load  -int P(F*, p*) : grad v  and Dirichlet u = u*.

    For the exact (u*, p*) the weak residual int P* : grad v equals int b . v + int_N t . v
    (b = -Div P*, t = P* N), so this load manufactures them without differentiating P*.
    """
    P_exact = material.first_piola(F_exact, p_exact)
    form = _energy_form(field, material,
                        extra=lambda u, p: -field.volume_weight()
                        * ng.InnerProduct(P_exact, field.deformation_gradient(u) - Id(3)))
    for k, uk in enumerate(u_exact):
        field.gfu.components[k].Set(uk)  # start from the interpolant; Dirichlet data included
    n_u = len(u_exact)
    h3 = 1.0 / ng.Integrate(1, field.mesh)
    weights = dof_weights(field.space, {**{k: material.mu * 1e-3 for k in range(n_u)}, n_u: 1e-3 / h3})
    system = newton.Equilibrium(form, field.gfu.vec, field.space.FreeDofs(), weights, DirectSolver())
    result = newton.solve(system, newton.NewtonOptions(tol=1e-8))
    assert result.converged, result
    u_h, p_h = field.fields()
    G = field.deformation_gradient(u_h) - F_exact
    w = field.volume_weight()
    e_u = math.sqrt(ng.Integrate(w * ng.InnerProduct(G, G), field.mesh, order=order))
    e_p = math.sqrt(ng.Integrate(w * (p_h - p_exact) ** 2, field.mesh, order=order))
    return e_u, e_p


def test_convergence_rate_3d_manufactured():
    """Three isochoric shears composed: phi = S3 o S2 o S1, J = 1 exactly, strains ~ 0.6."""
    mu, a, b, c = 1.0, 0.2, 0.2, 0.2
    X_, Y_, Z_ = x, y, z
    x1 = X_ + a * sin(pi * Y_)
    F1 = CF((1, a * pi * cos(pi * Y_), 0, 0, 1, 0, 0, 0, 1), dims=(3, 3))
    y2 = Y_ + b * sin(pi * x1)
    F2 = CF((1, 0, 0, b * pi * cos(pi * x1), 1, 0, 0, 0, 1), dims=(3, 3))
    z3 = Z_ + c * sin(pi * x1) * sin(pi * y2)
    F3 = CF((1, 0, 0, 0, 1, 0, c * pi * cos(pi * x1) * sin(pi * y2),
             c * pi * sin(pi * x1) * cos(pi * y2), 1), dims=(3, 3))
    u_exact = (x1 - X_, y2 - Y_, z3 - Z_)
    F_exact = F3 * F2 * F1
    p_exact = 0.5 * mu * cos(pi * X_) * (1 + Y_)
    hs, eu, ep = [], [], []
    for n in (2, 4, 8):
        mesh = MakeStructured3DMesh(hexes=False, nx=n, ny=n, nz=n)
        dirichlet = "left|right|front|back|bottom"  # top is loaded by the manufactured traction
        field = MixedField(mesh, order=2, fixed={k: dirichlet for k in "xyz"})
        e_u, e_p = _manufactured_solve(field, NeoHookean(mu), u_exact, F_exact, p_exact)
        hs.append(1 / n), eu.append(e_u), ep.append(e_p)
    assert _rate(hs, eu) == pytest.approx(2.0, abs=0.25), eu
    assert _rate(hs, ep) >= 1.8, ep
    assert eu[-1] < 0.02


def test_convergence_rate_axisymmetric_manufactured():
    """Isochoric inflation r = sqrt(R^2 + c) of a hollow cylinder, then the shear z += k(r)."""
    mu, c, k = 1.0, 0.3, 0.15
    R, Z_ = x, y
    rho = sqrt(R * R + c)
    F_infl = CF((R / rho, 0, 0, 0, rho / R, 0, 0, 0, 1), dims=(3, 3))
    F_shear = CF((1, 0, 0, 0, 1, 0, k * pi * cos(pi * rho), 0, 1), dims=(3, 3))
    u_exact = (rho - R, k * sin(pi * rho))
    F_exact = F_shear * F_infl
    p_exact = mu * (0.3 * R * R - 0.2 * Z_)
    hs, eu, ep = [], [], []
    for n in (4, 8, 16):
        mesh = MakeStructured2DMesh(quads=False, nx=n, ny=n, mapping=lambda s, t: (0.5 + s, t))
        dirichlet = "left|right|bottom"
        field = MixedField(mesh, order=2, axisymmetric=True, fixed={"x": dirichlet, "y": dirichlet})
        e_u, e_p = _manufactured_solve(field, NeoHookean(mu), u_exact, F_exact, p_exact)
        hs.append(1 / n), eu.append(e_u), ep.append(e_p)
    assert _rate(hs, eu) == pytest.approx(2.0, abs=0.25), eu
    assert _rate(hs, ep) >= 1.8, ep


def _assembled(field, energy):
    """(tangent values, residual) of the energy form of ``energy`` at the field's state."""
    form = ng.BilinearForm(field.space, symmetric=True)
    form += ng.Variation(energy * ng.dx)
    form.AssembleLinearization(field.gfu.vec)
    res = field.gfu.vec.CreateVector()
    form.Apply(field.gfu.vec, res)
    return form.mat.AsVector().FV().NumPy().copy(), res.FV().NumPy().copy()


@pytest.mark.skipif(not compiler(), reason="no ngscxx (C++ compilation) here")
def test_compiled_energy_reused_on_another_mesh():
    """The bulk energy compiled to machine code once (solver.compile) is reused for fields of
    the same layout on other meshes: on a mesh it was not compiled from, in a finitely deformed
    state, it must assemble the interpreted residual and tangent to round-off (1e-12)."""
    material = NeoHookean(MU)

    def field_on(maxh):
        mesh = ng.Mesh(OCCGeometry(Box(Pnt(0, 0, 0), Pnt(1, 1, 1))).GenerateMesh(maxh=maxh))
        return MixedField(mesh, order=2)

    first, other = field_on(0.6), field_on(0.4)
    compiled = compiled_bulk_energy(first, material, "real")
    assert compiled_bulk_energy(other, material, "real") is compiled  # the process cache
    assert compiled_bulk_energy(other, material, "none") is not compiled
    u, p = other.gfu.components[:3], other.gfu.components[3]
    for i, ui in enumerate(u):
        ui.Set(0.1 * sin(2 * x + y) * (i + 1) + 0.05 * z * z)
    p.Set(0.01 * cos(x + z))
    (K1, R1), (K2, R2) = (_assembled(other, e) for e in (compiled, bulk_energy(other, material).Compile()))
    assert np.max(np.abs(K1 - K2)) <= 1e-12 * np.max(np.abs(K2))
    assert np.max(np.abs(R1 - R2)) <= 1e-12 * np.max(np.abs(R2))


@pytest.mark.skipif(not compiler(), reason="no ngscxx (C++ compilation) here")
def test_compiled_axisymmetric_energy_matches_interpreted():
    """The axisymmetric bulk energy compiled to machine code ("auto" compiles 2D fields of 1500
    DOFs or more) assembles the interpreted residual and tangent to round-off (1e-12) in a
    finitely deformed state of a meridian section off the axis (r in [0.5, 1.5])."""
    material = NeoHookean(MU)
    mesh = ng.Mesh(OCCGeometry(Rectangle(1, 1).Face().Move((0.5, 0, 0)), dim=2).GenerateMesh(maxh=0.3))
    field = MixedField(mesh, order=2, axisymmetric=True)
    ur, uz, p = field.gfu.components
    ur.Set(0.05 * sin(2 * x + y) * x)
    uz.Set(0.08 * cos(x - y) + 0.03 * x * y)
    p.Set(0.01 * cos(x + y))
    (K1, R1), (K2, R2) = (_assembled(field, e) for e in (compiled_bulk_energy(field, material, "real"),
                                                          bulk_energy(field, material).Compile()))
    assert np.max(np.abs(R2)) > 1e-6 * MU  # a deformed state: the residual is not zero
    assert np.max(np.abs(K1 - K2)) <= 1e-12 * np.max(np.abs(K2))
    assert np.max(np.abs(R1 - R2)) <= 1e-12 * np.max(np.abs(R2))
