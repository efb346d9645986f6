"""The direct-solver chain of ngrve.solve.linear: a solver that fails once is tried again later."""

import ngsolve as ng
import numpy as np
from netgen.geom2d import unit_square

from ngrve.solve.linear import DirectSolver


class _Flaky:
    """A matrix whose sparsecholesky factorisation fails on the calls listed (1-based)."""

    def __init__(self, mat, failing):
        self.mat, self.failing, self.calls = mat, set(failing), 0

    def Inverse(self, freedofs, inverse):
        if inverse == "sparsecholesky":
            self.calls += 1
            if self.calls in self.failing:
                raise RuntimeError("zero pivot")
        return self.mat.Inverse(freedofs, inverse=inverse)

    def __mul__(self, vec):
        return self.mat * vec


def _laplace():
    mesh = ng.Mesh(unit_square.GenerateMesh(maxh=0.3))
    fes = ng.H1(mesh, order=1, dirichlet="left")
    u, v = fes.TnT()
    a = ng.BilinearForm(ng.grad(u) * ng.grad(v) * ng.dx + u * v * ng.dx).Assemble()
    f = ng.LinearForm(v * ng.dx).Assemble()
    return a.mat, fes.FreeDofs(), f.vec


def test_failed_solver_is_tried_again_after_a_backoff():
    """sparsecholesky fails at its 1st and 2nd attempts: umfpack (or pardiso) takes those
    factorisations and the RETRY_AFTER (4) and then 8 that follow each failure; afterwards
    sparsecholesky is back. Every solve is the exact one."""
    mat, free, rhs = _laplace()
    exact = rhs.CreateVector()
    exact.data = mat.Inverse(free, inverse="umfpack") * rhs
    flaky = _Flaky(mat, failing={1, 2})
    linear = DirectSolver()
    out = rhs.CreateVector()
    used = []
    for _ in range(16):
        assert linear.solve(flaky, free, rhs, out)
        used.append(linear.last)
        assert np.allclose(out.FV().NumPy(), exact.FV().NumPy(), rtol=1e-10, atol=1e-14)
    fallback = [name != "sparsecholesky" for name in used]
    # attempt 1 fails; 4 passed over; attempt 2 (factorisation 6) fails; 8 passed over
    assert fallback == [True] * 14 + [False] * 2
    # sparsecholesky tried 4 times: 3 factorisations made afresh (the two that failed are
    # dropped), the 4th the 3rd's refactorised in place
    assert flaky.calls == 3 and linear.name != "sparsecholesky"  # the most used


def test_refactorisation_in_place_solves_the_new_values():
    """A second tangent of the same matrix (same pattern, new values) is factorised by updating
    the kept factorisation: the same inverse object, and the exact solve of the new values (a
    stale factorisation would give the old solution, 4x off here)."""
    mesh = ng.Mesh(unit_square.GenerateMesh(maxh=0.3))
    fes = ng.H1(mesh, order=2, dirichlet="left")
    u, v = fes.TnT()
    c = ng.Parameter(1.0)
    a = ng.BilinearForm(ng.grad(u) * ng.grad(v) * ng.dx + c * u * v * ng.dx)
    rhs = ng.LinearForm(v * ng.dx).Assemble().vec
    for inverse in ("sparsecholesky", "umfpack"):
        linear = DirectSolver(inverse)
        out, exact = rhs.CreateVector(), rhs.CreateVector()
        kept = []
        for value in (1.0, 400.0):
            c.Set(value)
            a.Assemble()
            exact.data = a.mat.Inverse(fes.FreeDofs(), inverse="umfpack") * rhs
            assert linear.solve(a.mat, fes.FreeDofs(), rhs, out)
            kept.append(linear.kept)
            assert np.allclose(out.FV().NumPy(), exact.FV().NumPy(), rtol=1e-10, atol=1e-14)
        assert kept[0] is kept[1] and linear.factorizations == 2
