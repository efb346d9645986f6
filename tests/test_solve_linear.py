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


def test_krylov_solve_with_an_earlier_factorisation():
    """GMRES preconditioned with the factorisation of an earlier tangent (c = 1) solves a changed
    one (c = 3) to its tolerance: the relative error of x within 10 eta (the preconditioned
    residual bounds it up to the conditioning of P K, close to 1 here); no factorisation is
    made for it. Without a factorisation, or with too few iterations, it reports failure."""
    mesh = ng.Mesh(unit_square.GenerateMesh(maxh=0.2))
    fes = ng.H1(mesh, order=2, dirichlet="left")
    u, v = fes.TnT()
    c = ng.Parameter(1.0)
    a = ng.BilinearForm(ng.grad(u) * ng.grad(v) * ng.dx + 100 * c * u * v * ng.dx)
    rhs = ng.LinearForm(v * ng.dx).Assemble().vec
    linear = DirectSolver("sparsecholesky")
    out, exact = rhs.CreateVector(), rhs.CreateVector()
    a.Assemble()
    assert not linear.krylov(a.mat, rhs, out, 1e-6, 30)  # nothing to precondition with
    assert linear.solve(a.mat, fes.FreeDofs(), rhs, out)
    # the values the preconditioner was made from are not kept unless asked (checkpoints)
    assert linear.pre is not None and linear.pre_values is None
    c.Set(3.0)
    a.Assemble()
    exact.data = a.mat.Inverse(fes.FreeDofs(), inverse="umfpack") * rhs
    x = exact.FV().NumPy()
    for eta in (1e-3, 1e-8):
        assert linear.krylov(a.mat, rhs, out, eta, 30)
        err = np.linalg.norm(out.FV().NumPy() - x) / np.linalg.norm(x)
        assert err <= 10 * eta
        assert 0 < linear.krylov_last <= 30
    assert linear.factorizations == 1
    assert not linear.krylov(a.mat, rhs, out, 1e-12, 1)


def test_gmres_solves_a_nonsymmetric_system_to_its_tolerance():
    """ngrve.solve.linear.gmres (used on the bordered systems of path-following): on a
    nonsymmetric, indefinite 40 x 40 system with eigenvalues away from 0 it reaches the asked
    relative residual in at most n iterations, and reports failure when given too few."""
    from ngrve.solve.linear import gmres

    rng = np.random.default_rng(3)
    n = 40
    A = np.diag(np.linspace(-3.0, 5.0, n) + 0.05) + 0.3 * rng.standard_normal((n, n)) / np.sqrt(n)
    b = rng.standard_normal(n)
    for eta in (1e-4, 1e-10):
        x, its, ok = gmres(lambda v: A @ v, b, eta, n)
        assert ok and its <= n
        assert np.linalg.norm(b - A @ x) <= eta * np.linalg.norm(b) * (1 + 1e-6)
    x, its, ok = gmres(lambda v: A @ v, b, 1e-10, 3)
    assert not ok and its == 3
    assert gmres(lambda v: A @ v, np.zeros(n), 1e-8, 5)[1:] == (0, True)
