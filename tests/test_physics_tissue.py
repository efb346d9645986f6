"""The tissue's peak figures (ngrve.physics.tissue) on homogeneous uniaxial states, 3D and
axisymmetric: F = diag(lambda^-1/2, lambda^-1/2, lambda), so the peak principal stretch is
max(lambda, lambda^-1/2) and the von Mises stress |sigma_zz - sigma_xx| = mu |lambda^2 - 1/lambda|."""

import math

import ngsolve as ng
import pytest
from netgen.occ import X, Y, Box, OCCGeometry, Pnt, Rectangle

from ngrve.physics.hyperelastic import MixedField
from ngrve.physics.tissue import TissueProbe

MU = 0.005


@pytest.mark.parametrize("lam", [0.6, 1.0, 1.5, 3.0])
def test_uniaxial_3d(lam):
    mesh = ng.Mesh(OCCGeometry(Box(Pnt(0, 0, 0), Pnt(1, 1, 1))).GenerateMesh(maxh=0.5))
    field = MixedField(mesh, order=2)
    lateral = lam**-0.5 - 1
    for comp, cf in zip(field.gfu.components, (lateral * ng.x, lateral * ng.y, (lam - 1) * ng.z)):
        comp.Set(cf)
    t = TissueProbe(field, MU)()
    assert t.stretch == pytest.approx(max(lam, lam**-0.5), rel=1e-10)
    assert t.mises == pytest.approx(MU * abs(lam**2 - 1 / lam), rel=1e-9, abs=1e-14)


@pytest.mark.parametrize("lam", [0.6, 1.5, 3.0])
def test_uniaxial_axisymmetric(lam):
    face = Rectangle(0.3, 0.5).Face()
    mesh = ng.Mesh(OCCGeometry(face, dim=2).GenerateMesh(maxh=0.15))
    field = MixedField(mesh, order=2, axisymmetric=True)
    field.gfu.components[0].Set((lam**-0.5 - 1) * ng.x)   # u_r: the hoop stretch lambda^-1/2 too
    field.gfu.components[1].Set((lam - 1) * ng.y)
    t = TissueProbe(field, MU)()
    assert t.stretch == pytest.approx(max(lam, lam**-0.5), rel=1e-10)
    assert t.mises == pytest.approx(MU * abs(lam**2 - 1 / lam), rel=1e-9)
