"""Direct solves of the Taylor-Hood tangents: the first of sparsecholesky, pardiso, umfpack that
solves accurately, each factorisation refactorised in place for the next tangent; and Krylov
solves of a new tangent preconditioned by the last factorisation.

Krylov solves (:meth:`DirectSolver.krylov`): K x = r by GMRES, left-preconditioned by the last
factorisation P = K_old^-1 (of a tangent assembled earlier in the run), to the relative
tolerance eta in the preconditioned residual |P (r - K x)| <= eta |P r| (so eta bounds the
relative error of x where P is close to K^-1). It replaces a factorisation where the tangent has
changed too much for a chord iteration with P but little enough that GMRES converges in a few
iterations; each costs one product with K and one back-substitution (3D periodic cell, 48.7k
DOFs, 2 threads: sparsecholesky factorisation 4.7 s, product + back-substitution 0.08 s).

A solve K x = r on the free DOFs counts as failed when it raises, gives non-finite values, or
leaves a relative linear residual |K x - r| / |r| above ``check_tol`` (1e-6). Also the row weights
of the Newton merit (:func:`dof_weights`): 1 / force scale (N) on displacement rows, 1 / volume
scale (mm^3) on constraint rows.
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np

from .. import parallel

log = logging.getLogger(__name__)

INVERSES = ("sparsecholesky", "pardiso", "umfpack")
PARALLEL_INVERSE = "masterinverse"  # over MPI ranks: gathered to rank 0 and factorised there
KRYLOV_REFRESH = 0.5  # x maxiter: a Krylov solve that took more makes the next fresh tangent factorised


class DirectSolver:
    """Factorises tangents with the first direct solver that gives a finite, accurate solve.

    ``inverse="auto"`` tries sparsecholesky (fastest on the symmetric indefinite Taylor-Hood
    tangents when it works; being an LDL^T without pivoting it can meet a zero pivot), then
    pardiso (needs the ``fast`` extra, mkl), then umfpack. A solve counts as failed when it
    raises, gives non-finite values, or leaves a relative linear residual above ``check_tol``.
    A solver that failed is passed over for the next RETRY_AFTER factorisations, twice as many
    after each further failure (and RETRY_AFTER again after a success), then tried again: one
    near-singular tangent (an unstable detachment) does not leave the rest of the run on the
    slowest solver. The last candidate is never passed over.

    Each solver's factorisation object is kept and refactorised in place (``Update()``) when the
    next tangent is the same matrix on the same free DOFs (the sparsity pattern is that of the
    form, fixed for a run): the fill-reducing ordering and symbolic analysis are then done once
    per run, not once per tangent (nominal wedge, 3813 DOFs, 2 threads: sparsecholesky 18 ms
    against 30 ms a tangent, pardiso 20 ms against 86 ms). A factorisation that raises is
    dropped and made afresh next time.
    """

    RETRY_AFTER = 4

    def __init__(self, inverse: str = "auto", check_tol: float = 1e-6):
        if inverse != "auto" and inverse not in INVERSES:
            raise ValueError(f"inverse: unknown {inverse!r} (allowed: auto, {', '.join(INVERSES)})")
        self.candidates = list(INVERSES) if inverse == "auto" else [inverse]
        if parallel.world().distributed:  # the tangent gathered to rank 0 (ngrve.parallel)
            self.candidates = [PARALLEL_INVERSE]
        self.check_tol = check_tol
        self.factorizations = 0
        self.kept = None  # a checked inverse kept for tangent reuse (see the module docstring)
        # (factorisation count, vector) solved with the kept inverse by a bordered system
        self.kept_border: tuple = (-1, None)
        self.last = ""  # the solver of the last successful factorisation
        # the last successful factorisation (the preconditioner of Krylov solves), and the
        # values of the matrix it was made from (kept only with ``keep_values``, for checkpoints)
        self.pre = None
        self.pre_values = None
        self.keep_values = False
        self.stale = False  # a Krylov solve was slow: factorise the next fresh tangent
        self.krylov_last = 0  # GMRES iterations of the last Krylov solve
        self.used = {name: 0 for name in self.candidates}  # successful factorisations per solver
        self._skip = {name: 0 for name in self.candidates}  # factorisations still to pass over
        self._backoff = {name: self.RETRY_AFTER for name in self.candidates}
        # per solver: (matrix, free-DOF mask, factorisation) to refactorise in place
        self._factorizations: dict[str, tuple] = {}
        # wall time (s) spent per kind of work, for benchmarks
        # (constraint: path constraints' values and gradients in bordered solves)
        self.timings = {"assemble": 0.0, "residual": 0.0, "factor": 0.0, "solve": 0.0,
                        "constraint": 0.0, "krylov": 0.0}

    @property
    def name(self) -> str:
        """The solver most used so far (the first candidate before any factorisation)."""
        return max(self.candidates, key=lambda n: self.used[n]) if any(self.used.values()) else self.candidates[0]

    def solve(self, mat, freedofs, rhs, out) -> bool:
        """out <- K^-1 rhs on the free DOFs; False if every candidate failed. The inverse is
        kept (``kept``) for tangent reuse, and as the preconditioner of Krylov solves."""
        self.kept = self.pre = self.factor(mat, freedofs, rhs, out)
        self.stale = False
        self.pre_values = (mat.AsVector().FV().NumPy().copy()
                           if self.keep_values and self.pre is not None else None)
        return self.kept is not None

    @property
    def preconditions(self) -> bool:
        """Whether a Krylov solve may be tried: a factorisation exists and has not aged."""
        return self.pre is not None and not self.stale

    def krylov(self, mat, rhs, out, eta: float, maxiter: int) -> bool:
        """out <- K^-1 rhs by GMRES preconditioned with the last factorisation (module
        docstring), to the relative tolerance ``eta``; False if there is no factorisation, or
        GMRES did not reach eta within ``maxiter`` iterations or gave non-finite values."""
        if self.pre is None:
            return False
        from ngsolve.krylovspace import GMResSolver

        t0 = time.perf_counter()
        gmres = GMResSolver(mat=mat, pre=self.pre, tol=eta, maxiter=maxiter)
        gmres.Solve(rhs, out)
        r = gmres.residuals
        ok = (len(r) > 0 and all(math.isfinite(x) for x in r)
              and (r[0] == 0 or r[-1] <= eta * r[0])
              and parallel.world().all(bool(np.all(np.isfinite(out.FV().NumPy())))))
        return self._krylov_done(t0, gmres.iterations, maxiter, ok)

    def krylov_operator(self, operator, precondition, rhs: np.ndarray, eta: float,
                        maxiter: int) -> np.ndarray | None:
        """x with |M^-1 (rhs - A x)| <= eta |M^-1 rhs| by GMRES, for an operator given as
        ``operator(x)`` = M^-1 A x and ``precondition(r)`` = M^-1 r (numpy arrays; M^-1 made
        from the last factorisation by the caller: the bordered systems of path-following,
        :class:`ngrve.solve.newton.Bordered`); None where it did not converge."""
        if self.pre is None:
            return None
        t0 = time.perf_counter()
        x, its, ok = gmres(operator, precondition(rhs), eta, maxiter)
        return x if self._krylov_done(t0, its, maxiter, ok) else None

    def _krylov_done(self, t0: float, iterations: int, maxiter: int, ok: bool) -> bool:
        """The bookkeeping of a Krylov solve started at ``t0``: its time and iterations, and
        ``stale`` where it needed more than KRYLOV_REFRESH x ``maxiter`` (the next fresh
        tangent is then factorised)."""
        self.timings["krylov"] += time.perf_counter() - t0
        self.krylov_last = iterations
        if ok and iterations > KRYLOV_REFRESH * maxiter:
            self.stale = True
        if not ok:
            log.debug("krylov solve did not converge in %d iterations", iterations)
        return ok

    def solve_kept(self, rhs, out) -> None:
        """out <- K^-1 rhs with the kept inverse (a back-substitution)."""
        t0 = time.perf_counter()
        out.data = self.kept * rhs
        self.timings["solve"] += time.perf_counter() - t0

    def factor(self, mat, freedofs, rhs, out):
        """A checked inverse of ``mat`` on the free DOFs, kept for more right-hand sides, with
        ``out`` <- K^-1 ``rhs`` (the solve that checks it); None if every candidate failed."""
        free = np.array(list(freedofs), dtype=bool)
        check = rhs.CreateVector()
        world = parallel.world()
        for name in self.candidates:
            if self._skip[name] > 0 and name != self.candidates[-1]:
                self._skip[name] -= 1
                continue
            try:
                t0 = time.perf_counter()
                inv = self._factorise(name, mat, freedofs, free)
                t1 = time.perf_counter()
                self.factorizations += 1
                out.data = inv * rhs
                self.timings["factor"] += t1 - t0
                self.timings["solve"] += time.perf_counter() - t1
                x = out.FV().NumPy()
                if world.all(bool(np.all(np.isfinite(x)))):
                    check.data = mat * out - rhs
                    c, b = parallel.free_norm(check, free), parallel.free_norm(rhs, free)
                    if c <= self.check_tol * max(b, 1e-300):
                        self.last = name
                        self.used[name] += 1
                        self._backoff[name] = self.RETRY_AFTER
                        return inv
                log.info("direct solver %s gave an inaccurate solve; trying the next", name)
            except Exception as exc:  # NGSolve raises plain Exceptions from factorisations
                log.info("direct solver %s failed (%s); trying the next", name, exc)
                self._factorizations.pop(name, None)
            self._skip[name] = self._backoff[name]
            self._backoff[name] *= 2
        self.pre = None
        return None

    def checkpoint(self, form) -> dict[str, np.ndarray]:
        """The solver's state as arrays: passed-over counts and back-off per candidate, and the
        values of the kept tangent (``form.mat``, the matrix it was factorised from) if one is
        kept, so that a resumed run reuses the tangent the uninterrupted one would."""
        out = {"linear_skip": np.array([self._skip[n] for n in self.candidates]),
               "linear_backoff": np.array([self._backoff[n] for n in self.candidates])}
        if self.keep_values and self.pre is not None:
            # Krylov solves: the preconditioner's own matrix (form.mat may be a later tangent)
            out["kept_tangent"] = self.pre_values
            out["kept_solver"] = np.array(self.candidates.index(self.last))
            out["kept_chord"] = np.array(int(self.kept is not None))
            out["kept_stale"] = np.array(int(self.stale))
        elif self.kept is not None:
            out["kept_tangent"] = form.mat.AsVector().FV().NumPy().copy()
            out["kept_solver"] = np.array(self.candidates.index(self.last))
        return out

    def load_checkpoint(self, data, form, vec, freedofs) -> None:
        """Restore a :meth:`checkpoint`: the counts, and the kept tangent (with Krylov solves: the
        preconditioner, kept for chord iterations too where ``kept_chord``) factorised again
        from its stored values by the solver that made it (not counted: it replaces one made
        before)."""
        if "linear_skip" in data:
            for name, skip, backoff in zip(self.candidates, np.asarray(data["linear_skip"]),
                                           np.asarray(data["linear_backoff"])):
                self._skip[name], self._backoff[name] = int(skip), int(backoff)
        self.kept = self.pre = None
        self.stale = False
        if "kept_tangent" not in data:
            return
        form.AssembleLinearization(vec)  # the matrix, whose values are then those stored
        values = form.mat.AsVector().FV().NumPy()
        stored = np.asarray(data["kept_tangent"])
        if stored.shape != values.shape:
            raise ValueError(f"checkpoint: kept_tangent has {stored.shape} values, the form "
                             f"needs {values.shape}")
        values[:] = stored
        name = self.candidates[int(np.asarray(data["kept_solver"]))]
        self.pre = self._factorise(name, form.mat, freedofs, np.array(list(freedofs), dtype=bool))
        self.pre_values = stored.copy() if self.keep_values else None
        self.kept = self.pre if int(np.asarray(data.get("kept_chord", 1))) else None
        self.stale = bool(int(np.asarray(data.get("kept_stale", 0))))
        self.last = name

    def _factorise(self, name, mat, freedofs, free: np.ndarray):
        """The factorisation of ``mat`` by solver ``name``: the kept one refactorised in place if
        it was made for this matrix and these free DOFs, else a new one (then kept)."""
        kept = self._factorizations.get(name)
        if (kept is not None and kept[0] is mat and np.array_equal(kept[1], free)
                and name != PARALLEL_INVERSE):  # that one has no refactorisation in place
            kept[2].Update()
            return kept[2]
        inv = mat.Inverse(freedofs, inverse=name)
        self._factorizations[name] = (mat, free, inv)
        return inv


def gmres(apply, b: np.ndarray, eta: float, maxiter: int) -> tuple[np.ndarray, int, bool]:
    """GMRES (Saad and Schultz 1986; modified Gram-Schmidt, Givens rotations, no restart) for
    A x = b, A given by ``apply`` (already preconditioned): (x, iterations, converged), converged
    when |b - A x| <= eta |b| within ``maxiter`` iterations."""
    beta = float(np.linalg.norm(b))
    x = np.zeros_like(b)
    if beta == 0.0:
        return x, 0, True
    if not math.isfinite(beta):
        return x, 0, False
    V = [b / beta]
    H = np.zeros((maxiter + 1, maxiter))
    cs, sn = np.zeros(maxiter), np.zeros(maxiter)
    g = np.zeros(maxiter + 1)
    g[0] = beta
    k = -1
    for k in range(maxiter):
        w = apply(V[k])
        for i in range(k + 1):
            H[i, k] = float(np.dot(V[i], w))
            w -= H[i, k] * V[i]
        h_next = float(np.linalg.norm(w))
        H[k + 1, k] = h_next
        for i in range(k):
            H[i, k], H[i + 1, k] = (cs[i] * H[i, k] + sn[i] * H[i + 1, k],
                                    -sn[i] * H[i, k] + cs[i] * H[i + 1, k])
        r = math.hypot(H[k, k], H[k + 1, k])
        if r == 0.0 or not math.isfinite(r):
            return x, k + 1, False
        cs[k], sn[k] = H[k, k] / r, H[k + 1, k] / r
        H[k, k], H[k + 1, k] = r, 0.0
        g[k + 1], g[k] = -sn[k] * g[k], cs[k] * g[k]
        if abs(g[k + 1]) <= eta * beta or h_next <= 1e-14 * beta:
            break
        V.append(w / h_next)
    n = k + 1
    y = np.linalg.solve(np.triu(H[:n, :n]), g[:n])
    x = np.asarray(V[:n]).T @ y
    return x, n, bool(abs(g[n]) <= eta * beta and np.all(np.isfinite(x)))


def dof_weights(space, scales: dict[int, float]) -> np.ndarray:
    """Per-DOF weights 1 / scale for the components of a compound space."""
    w = np.ones(space.ndof)
    for comp, scale in scales.items():
        r = space.Range(comp)
        w[r.start:r.stop] = 1.0 / scale
    return w
