"""Post-processing from a history file alone (schema of :mod:`ngrve.io.history`).

``open_history(path)`` gives the config, the history arrays, the summary, the snapshots and
``deformed(step)``: the mesh rebuilt from the file (Netgen's own format, no builder, no
geometry; elements are straight) with the displacement u (mm), the pressure p (MPa) and the
Cauchy stress sigma = mu (B - I) / J - p I (MPa) of that state, ready for
``ngsolve.webgui.Draw`` or :meth:`DeformedState.write_vtk` (ParaView; warp by ``displacement``).
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from ngrve._version import __version__
from ngrve.config import Config
from ngrve.errors import NgrveError
from ngrve.parallel import written_by
from .history import PART, READABLE, SCHEMA


SHEAR_COLUMNS = ("travel", "tangential_force", "stick_area", "slip_area", "friction_dissipation",
                 "traction_friction", "traction_contact", "traction_cohesive")


class HistoryFileError(NgrveError):
    """A file that is not an ngrve history, or of another schema version."""


def resolve_path(path: str | os.PathLike) -> str:
    """``path`` itself or, if only the unfinished ``path.part`` exists, that."""
    path = os.fspath(path)
    if not os.path.exists(path) and os.path.exists(path + PART):
        return path + PART
    return path


def _decode(value):
    value = value[()] if isinstance(value, h5py.Dataset) else value
    if isinstance(value, bytes):
        return value.decode()
    if isinstance(value, np.generic):
        return value.item()
    return value


@dataclass(frozen=True)
class SnapshotInfo:
    step: int
    labels: tuple[str, ...]
    displacement: float  # mm, grip
    state: str = field(default="{}", repr=False)  # protocol state (JSON) to resume from


@dataclass
class History:
    """The contents of one history file (arrays are read once, on opening)."""

    path: str
    schema: str
    complete: bool
    attrs: dict
    config: Config
    history: dict[str, np.ndarray]
    summary: dict
    snapshots: list[SnapshotInfo] = field(default_factory=list)
    profile: dict = field(default_factory=dict)  # phase -> kind -> s (or count); see io.history

    @property
    def pull_off_force(self) -> float:
        """N per pillar / per probe: from the summary, or the largest force so far."""
        if "pull_off_force" in self.summary:
            return float(self.summary["pull_off_force"])
        force = self.history.get("force", np.zeros(0))
        return float(max(force.max(initial=0.0), 0.0))

    @property
    def steps(self) -> int:
        return len(self.history.get("step", ()))

    def find_snapshot(self, which: int | str = "peak") -> SnapshotInfo:
        """A snapshot by step number or label ("first_contact", "max_compression", "peak",
        "last"); "peak" and "last" fall back to the nearest snapshot kept so far."""
        if not self.snapshots:
            raise HistoryFileError(f"{self.path}: no snapshots stored")
        if isinstance(which, (int, np.integer)) or (isinstance(which, str) and which.isdigit()):
            step = int(which)
            for s in self.snapshots:
                if s.step == step:
                    return s
            raise HistoryFileError(f"{self.path}: no snapshot of step {step} (stored: "
                                   f"{', '.join(str(s.step) for s in self.snapshots)})")
        for s in self.snapshots:
            if which in s.labels:
                return s
        if which == "last":
            return self.snapshots[-1]
        if which == "peak" and self.steps:
            peak = int(np.argmax(self.history["force"]))
            return min(self.snapshots, key=lambda s: abs(s.step - peak))
        raise HistoryFileError(f"{self.path}: no snapshot labelled {which!r} (labels: first_contact, "
                               "max_compression, peak, last, or a step number)")

    def snapshot(self, which: int | str = "peak") -> dict[str, np.ndarray]:
        """The arrays of a snapshot (see :meth:`find_snapshot`)."""
        info = self.find_snapshot(which)
        with _open(self.path) as f:
            g = f["snapshots"][f"{info.step:04d}"]
            arrays = {k: v[()] for k, v in g.items()}
            latest = f.get("resume")
            if latest is not None and int(latest.attrs.get("step", -1)) == info.step:
                arrays.update({k: v[()] for k, v in latest.items()})  # (see io.history)
            return arrays

    def mesh_vertices(self) -> np.ndarray | None:
        """Vertex coordinates of the stored mesh (mm), or None."""
        with _open(self.path) as f:
            return f["mesh/vertices"][()] if "mesh" in f else None

    def mesh(self):
        """The mesh rebuilt from the file (ngsolve.Mesh, straight elements)."""
        import ngsolve as ng
        from netgen.meshing import Mesh as NetgenMesh

        with _open(self.path) as f:
            if "mesh" not in f:
                raise HistoryFileError(f"{self.path}: no mesh stored")
            data = f["mesh/netgen_vol_gz"][()].tobytes()
        with tempfile.TemporaryDirectory() as tmp:
            name = os.path.join(tmp, "mesh.vol.gz")
            Path(name).write_bytes(data)
            ngmesh = NetgenMesh()
            ngmesh.Load(name)
        return ng.Mesh(ngmesh)

    def deformed(self, which: int | str = "peak") -> "DeformedState":
        """The state of a snapshot on the mesh from the file."""
        return self._deformed(which)[0]

    def _deformed(self, which):
        """(DeformedState, the snapshot's arrays, the field holding the state)."""
        import ngsolve as ng

        from ngrve.physics.hyperelastic import NeoHookean
        from ngrve.physics.adhesion import problem_field

        info = self.find_snapshot(which)
        arrays = self.snapshot(info.step)
        mesh = self.mesh()
        field_, _ = problem_field(self.config, mesh)
        vec = arrays["solution"]
        ranks = written_by(arrays)
        if ranks > 1:  # ngrve.parallel.World.gather_arrays: each rank's part in its own numbering
            raise HistoryFileError(f"{self.path}: snapshot {info.step} was written by {ranks} MPI "
                                   "ranks, each in its own DOF numbering, not the stored mesh's: its "
                                   f"fields can be resumed (mpirun -np {ranks} ngrve run --resume), "
                                   "not read here; run the case as one process to export them")
        if vec.size != field_.gfu.vec.size:
            raise HistoryFileError(f"{self.path}: snapshot {info.step} has {vec.size} values, the "
                                   f"mesh from the file gives {field_.gfu.vec.size}")
        field_.gfu.vec.FV().NumPy()[:] = vec
        u, p = field_.fields()
        displacement = ng.GridFunction(ng.VectorH1(mesh, order=field_.order), "displacement")
        pressure = ng.GridFunction(ng.H1(mesh, order=field_.order - 1), "pressure")
        if field_.periodic:  # identified DOFs take their values through the periodic space
            displacement.Set(ng.CF(tuple(u)))
            pressure.Set(p)
        else:
            for target, source in zip(displacement.components, u):
                target.vec.data = source.vec
            pressure.vec.data = p.vec
        F = field_.deformation_gradient(u, on_axis=True)
        sigma = NeoHookean(self.config.material.shear_modulus).cauchy(F, p)
        state = DeformedState(info, mesh, displacement, pressure, sigma, ng.Det(F), field_.axisymmetric)
        return state, arrays, field_

    def interface(self, which: int | str = "peak") -> dict[str, np.ndarray]:
        """Per interface quadrature point of a snapshot (the history's own points): reference
        position ``x``, ``y`` (3D) or ``r`` (axisymmetric) in mm, current ``gap`` g (mm; the
        signed distance to the rigid surface), ``max_separation`` m (mm; the largest effective
        separation since bonding), ``bonded`` (0/1) and ``damage`` = 1 - secant stiffness / K of
        the law (0 intact, 1 separated)."""
        import ngsolve as ng

        from geometry.names import interface_region

        from ngrve.physics.cohesive import make_law, mode_mixity
        from ngrve.physics.interface import Interface
        from ngrve.physics.surfaces import rigid_surface

        state, arrays, field_ = self._deformed(which)
        cfg = self.config
        # files without the attribute were written with the rule of order 2 x element order
        order = int(self.attrs.get("interface_rule_order", 2 * cfg.mesh.order))
        law = make_law(cfg.cohesive)
        interface = Interface(field_, rigid_surface(cfg), law, cfg.cohesive.activation,
                              0.0, mode_mixity(cfg.cohesive),
                              state.mesh.Boundaries(interface_region(cfg.geometry.model)),
                              cfg.mesh.order, rule_order=order)
        m = np.asarray(arrays["max_separation" if "max_separation" in arrays else "max_opening"])
        size = interface.history.m.vec.size
        if m.size != size:
            raise HistoryFileError(f"{self.path}: interface history of snapshot {state.snapshot.step} "
                                   f"has {m.size} points, the mesh gives {size}")
        values = interface.history.values
        out = {("r" if state.axisymmetric else "x"): values(ng.x)}
        if not state.axisymmetric:
            out["y"] = values(ng.y)
        out["gap"] = interface.gap_values()
        out["max_separation"], out["bonded"] = m, np.asarray(arrays["bonded"])
        safe = np.where(m > 0, m, 1.0)
        secant = np.where(m > 0, np.asarray(law.traction(safe)) / (law.stiffness * safe), 1.0)
        out["damage"] = np.where(out["bonded"] > 0, np.clip(1 - secant, 0, 1), 0.0)
        return out


@dataclass
class DeformedState:
    """A stored state rebuilt on its mesh (NGSolve objects; not for configs)."""

    snapshot: SnapshotInfo
    mesh: object
    displacement: object  # VectorH1 GridFunction, mm ((u_r, u_z) if axisymmetric)
    pressure: object      # H1 GridFunction, MPa
    sigma: object         # 3x3 Cauchy stress CF, MPa (axisymmetric: (r, theta, z))
    J: object             # det F CF (1 up to discretisation)
    axisymmetric: bool

    @property
    def pull_stress(self):
        """sigma_zz (3D) or sigma_zz of the meridian plane (axisymmetric), MPa."""
        return self.sigma[8]

    def write_vtk(self, path: str | os.PathLike, subdivision: int = 1) -> str:
        """A ParaView ``.vtu`` of the state: displacement, pressure, sigma_zz, von Mises, J."""
        import ngsolve as ng

        path = os.fspath(path)
        if not path.endswith(".vtu"):
            raise ValueError(f"output: a VTK file must end in .vtu, got {path!r}")
        s = self.sigma
        dev = s - (s[0] + s[4] + s[8]) / 3 * ng.Id(3)
        von_mises = ng.sqrt(1.5 * ng.InnerProduct(dev, dev))
        ng.VTKOutput(self.mesh, coefs=[self.displacement, self.pressure, self.pull_stress,
                                       von_mises, self.J],
                     names=["displacement", "pressure", "sigma_zz", "von_mises", "J"],
                     filename=path[: -len(".vtu")], subdivision=subdivision).Do()
        return path


def _open(path):
    return h5py.File(path, "r", locking=False)


def open_history(path: str | os.PathLike) -> History:
    """Read a history file (finished, running or killed); see the module docstring."""
    path = resolve_path(path)
    if not os.path.exists(path):
        raise HistoryFileError(f"{path}: no such history file")
    try:
        f = _open(path)
    except OSError as exc:
        raise HistoryFileError(f"{path}: not a readable HDF5 file ({exc})") from None
    with f:
        schema = _decode(f.attrs.get("schema", ""))
        if schema not in READABLE:
            found = f"schema {schema!r}" if schema else "no ngrve schema attribute"
            raise HistoryFileError(f"{path}: {found}; this ngrve {__version__} reads "
                                   f"{' or '.join(repr(s) for s in READABLE)}")
        attrs = {k: _decode(v) for k, v in f.attrs.items()}
        config = Config.from_toml(attrs["config_toml"])
        history = {k: v[()] for k, v in f["history"].items()}
        rows = len(next(iter(history.values()))) if history else 0
        for name in SHEAR_COLUMNS:  # schema 0.2: no shear phase, no friction
            history.setdefault(name, np.zeros(rows))
        if "phase" in history:
            history["phase"] = np.array([p.decode() if isinstance(p, bytes) else p
                                         for p in history["phase"]])
        summary = {k: _decode(v) for k, v in f.get("summary", {}).items()}
        profile = {stage: {k: _decode(v) for k, v in g.items()} for stage, g in f.get("profile", {}).items()}
        snapshots = []
        for name, g in f.get("snapshots", {}).items():
            if g.attrs.get("written", 0):
                snapshots.append(SnapshotInfo(int(g.attrs["step"]), tuple(json.loads(g.attrs["labels"])),
                                              float(g.attrs["displacement"]),
                                              _decode(g.attrs.get("state", "{}"))))
    snapshots.sort(key=lambda s: s.step)
    return History(path, schema, bool(attrs.get("complete", 0)), attrs, config, history, summary,
                   snapshots, profile)

