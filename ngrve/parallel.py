"""One run distributed over MPI ranks: the world of ranks, its reductions, the distributed mesh,
and the gathering of per-rank arrays for the history file.

``mpirun -np N ngrve run ...`` (N > 1; needs the ``mpi`` extra, ``pip install ".[mpi]"``: mpi4py
and an MPI from the package index) runs one simulation on NGSolve's distributed meshes: rank 0
meshes the geometry and hands the elements out (Netgen's ``Mesh.Distribute``, METIS; rank 0
keeps none), every rank builds the same OCC geometry so that its part of the mesh can be curved,
assembles its part of the energy's residual and tangent, and the tangents are solved by
NGSolve's ``masterinverse`` (gathered to rank 0 and factorised there). Every rank runs the same
protocol on globally reduced figures, so that every decision (step size, convergence, stop) is
the same on all of them; rank 0 alone writes the history.

Vectors of a distributed space are *cumulated* (each rank holds the full value of every DOF it
shares: solutions, indicators, directions) or *distributed* (the true value is the sum over the
ranks: assembled residuals and gradients). The reductions of numpy arrays here follow that:

    dot(a, b)       = sum_ranks sum_i a_i b_i           a distributed, b cumulated (exact),
    owned_dot(a, b) = sum_ranks sum_{i owned} a_i b_i   a, b cumulated (each DOF counted once),

where a DOF is owned by the lowest rank that holds it (``ParallelDofs.MasterDofs``). On one
process (:data:`SERIAL`) every reduction is the identity and nothing is imported.
"""

from __future__ import annotations

import logging
import math
from functools import lru_cache

import numpy as np

from .errors import NgrveError
from .runtime import mpi_ranks

log = logging.getLogger(__name__)

MPI_EXTRA = 'pip install ".[mpi]"'


class World:
    """The ranks of one run (``comm`` an mpi4py communicator; None: one process)."""

    def __init__(self, comm=None):
        self.comm = comm
        self.size = 1 if comm is None else comm.size
        self.rank = 0 if comm is None else comm.rank

    @property
    def distributed(self) -> bool:
        return self.size > 1

    @property
    def root(self) -> bool:
        """Whether this rank writes (rank 0)."""
        return self.rank == 0

    # --- reductions of scalars ------------------------------------------------------------------
    def sum(self, x: float) -> float:
        return x if self.comm is None else self.comm.allreduce(x)

    def max(self, x: float) -> float:
        if self.comm is None:
            return x
        from mpi4py import MPI
        return self.comm.allreduce(x, op=MPI.MAX)

    def min(self, x: float) -> float:
        return -self.max(-x)

    def any(self, flag: bool) -> bool:
        return bool(flag) if self.comm is None else bool(self.max(1 if flag else 0))

    def all(self, flag: bool) -> bool:
        return not self.any(not flag)

    def bcast(self, obj):
        """``obj`` of rank 0 on every rank."""
        return obj if self.comm is None else self.comm.bcast(obj, root=0)

    # --- reductions of local arrays -------------------------------------------------------------
    def array_max(self, a: np.ndarray, empty: float = -math.inf) -> float:
        """max over every rank's entries of ``a`` (``empty`` where no rank has any)."""
        local = float(np.max(a)) if a.size else empty
        return self.max(local)

    def array_min(self, a: np.ndarray, empty: float = math.inf) -> float:
        return -self.array_max(-a, -empty)

    def dot(self, a: np.ndarray, b: np.ndarray) -> float:
        """sum_i a_i b_i over the ranks, one factor distributed, the other cumulated."""
        return self.sum(float(np.dot(a, b)))

    def owned_dot(self, a: np.ndarray, b: np.ndarray, owned: np.ndarray | None) -> float:
        """sum_i a_i b_i over the ranks of two cumulated arrays, each DOF once (``owned``: this
        rank's DOFs, :func:`owned_mask`; None on one process)."""
        if owned is None:
            return float(np.dot(a, b))
        return self.sum(float(np.dot(a[owned], b[owned])))

    def owned_norm(self, a: np.ndarray, owned: np.ndarray | None) -> float:
        return math.sqrt(max(self.owned_dot(a, a, owned), 0.0))

    # --- per-rank arrays for the history file --------------------------------------------------
    def gather_arrays(self, arrays: dict) -> dict | None:
        """Rank 0: every array of ``arrays`` with the ranks' parts concatenated in rank order and,
        per key, the part sizes under ``"<key>.rank_sizes"``; other ranks: None. Scalars (0-d
        arrays) are rank 0's."""
        if self.comm is None:
            return arrays
        out = {}
        for key in sorted(arrays):
            value = np.asarray(arrays[key])
            if value.ndim == 0:
                if self.root:
                    out[key] = value
                continue
            parts = self.comm.gather(value, root=0)
            if self.root:
                out[key] = np.concatenate(parts)
                out[f"{key}.{RANK_SIZES}"] = np.array([len(p) for p in parts], dtype=np.int64)
        return out if self.root else None

    def scatter_arrays(self, arrays: dict | None) -> dict:
        """The inverse of :meth:`gather_arrays`: rank 0 holds the gathered arrays (other ranks
        None); every rank gets its part. A file written by another number of ranks is refused."""
        if self.comm is None:
            ranks = written_by(arrays)
            if ranks > 1:
                raise NgrveError(f"--resume: the snapshot was written by {ranks} MPI ranks; "
                                 f"resume it with `mpirun -np {ranks} ngrve run --resume ...`")
            return arrays
        keys = self.bcast(sorted(k for k in arrays if not k.endswith(RANK_SIZES)) if self.root else None)
        out = {}
        for key in keys:
            if self.root:
                value = np.asarray(arrays[key])
                sizes = arrays.get(f"{key}.{RANK_SIZES}")
                if value.ndim == 0:
                    parts = [value] * self.size
                elif sizes is None or len(sizes) != self.size:
                    parts = None
                else:
                    parts = np.split(value, np.cumsum(sizes)[:-1])
            else:
                parts = None
            ok = self.bcast(parts is not None if self.root else None)
            if not ok:
                raise NgrveError(f"--resume: the snapshot's {key} was not written by {self.size} "
                                 "MPI ranks; resume with the number of ranks that wrote it")
            out[key] = self.comm.scatter(parts, root=0)
        return out


RANK_SIZES = "rank_sizes"
SERIAL = World(None)


def written_by(arrays: dict) -> int:
    """The number of MPI ranks whose parts :meth:`World.gather_arrays` put into ``arrays`` (1:
    one process's own arrays)."""
    return max([len(v) for k, v in arrays.items() if k.endswith(RANK_SIZES)] or [1])

# config keys whose code keeps rank-local arrays in global decisions: refused over MPI ranks
# (key, the value allowed, what the other values need)
DISTRIBUTED_KEYS = (
    ("solver.linear", ("auto", "direct"), "Krylov solves of the bordered system are dense numpy GMRES"),
    ("solver.inverse", ("auto",), "over MPI ranks the tangent is solved by masterinverse"),
    ("solver.method", ("arclength", "displacement"), "the dynamic method is not distributed"),
    ("cohesive.friction", (0.0,), "the friction law's slip state is not distributed"),
    ("loading.shear_travel", (0.0,), "the shear phase is not distributed"),
    ("mesh.build", ("netgen",), "wedge_images is not distributed"),
)


def check(config) -> None:
    """ConfigError (one line, before any work) where ``config`` asks for something that one run
    over MPI ranks does not do (:data:`DISTRIBUTED_KEYS`); nothing on one process."""
    from .errors import ConfigError

    w = world()
    if not w.distributed:
        return
    for key, allowed, why in DISTRIBUTED_KEYS:
        table, name = key.split(".")
        value = getattr(getattr(config, table), name)
        if value not in allowed:
            raise ConfigError(key, f"must be {' or '.join(map(repr, allowed))} over {w.size} MPI "
                              f"ranks, got {value!r} ({why}; run one process)")


@lru_cache(maxsize=1)
def world() -> World:
    """The world of this process: :data:`SERIAL` outside an MPI launcher (or with one rank), else
    MPI_COMM_WORLD through mpi4py; an MPI launch without mpi4py is a one-line error naming the
    install extra."""
    n = mpi_ranks()
    if n <= 1:
        return SERIAL
    try:
        from mpi4py import MPI
    except ImportError:
        raise NgrveError(f"started as one of {n} MPI ranks, but mpi4py is not installed: install "
                         f"the mpi extra ({MPI_EXTRA}), or run one process") from None
    comm = MPI.COMM_WORLD
    if comm.size != n:
        raise NgrveError(f"the launcher started {n} ranks but MPI_COMM_WORLD has {comm.size}: "
                         "mpi4py is built against another MPI than the launcher's (use the "
                         "mpirun of the mpich package that the mpi extra installs)")
    log.info("one run over %d MPI ranks (this is rank %d)", comm.size, comm.rank)
    return World(comm)


def owned_mask(space) -> np.ndarray | None:
    """The DOFs of ``space`` this rank owns (None on one process)."""
    pardofs = space.ParallelDofs()
    if pardofs is None or world().size == 1:
        return None
    return np.array(list(pardofs.MasterDofs()), dtype=bool)


def cumulated(vec):
    """A cumulated copy of the NGSolve vector ``vec`` (``vec`` itself on one process)."""
    if world().size == 1:
        return vec
    out = vec.CreateVector()
    out.data = vec
    out.Cumulate()
    return out


def free_norm(vec, free: np.ndarray) -> float:
    """The Euclidean norm of the NGSolve vector ``vec`` (either status) over the DOFs ``free``
    (a mask), over every rank (NGSolve's ``Norm`` counts each DOF of a cumulated vector once)."""
    import ngsolve as ng

    v = vec.CreateVector()
    v.data = vec
    v.Cumulate()
    v.FV().NumPy()[~free] = 0.0
    return float(ng.Norm(v))


def distribute(netgen_mesh=None, geometry=None):
    """This rank's part of a netgen mesh: rank 0 passes the whole ``netgen_mesh`` (emptied by
    the distribution) and keeps no elements; the other ranks receive theirs and attach
    ``geometry`` (an OCCGeometry they built themselves), so that the part can be curved."""
    w = world()
    if w.root:
        return netgen_mesh.Distribute(w.comm)
    from netgen.meshing import Mesh as NetgenMesh

    part = NetgenMesh.Receive(w.comm)
    if geometry is not None:
        part.SetGeometry(geometry)
    return part
