"""HDF5 history of a run, written row by row so that it stays readable after a crash.

Layout (schema ``ngrve-history/0.1``): root attributes ``schema``, ``ngrve_version``,
``ngsolve_version``, ``config_toml`` (the resolved config), ``complete`` (0 while running or
after a crash, 1 when the run returned); group ``history`` with one dataset per
:class:`~ngrve.protocol.StepRecord` field, one row per converged step, each with a ``units``
attribute, flushed after every row; group ``summary`` with one scalar dataset per figure of the
run result (``pull_off_force`` in N, ``pull_off_displacement`` in mm, ``apparent_pull_off_stress``
in MPa for lattice cells, ...) and the run's ``reason``.
"""

from __future__ import annotations

import dataclasses
import os

import h5py
import numpy as np

from . import __version__
from .errors import ConfigError

SCHEMA = "ngrve-history/0.1"

UNITS = {
    "step": "1", "phase": "", "displacement": "mm", "force": "N", "step_size": "mm",
    "newton_iterations": "1", "factorizations": "1", "residual": "1", "wall_time": "s",
    "contact_area": "mm^2", "bonded_area": "mm^2", "damaged_area": "mm^2",
    "dissipated_energy": "N mm", "jump": "1",
    "pull_off_force": "N", "pull_off_displacement": "mm", "max_compression_force": "N",
    "max_compression_displacement": "mm", "separation_displacement": "mm",
    "apparent_pull_off_stress": "MPa", "wall_time_total": "s", "dofs": "1",
}


class HistoryWriter:
    """Appends step records to ``path``; use as a context manager."""

    def __init__(self, path: str | os.PathLike, config, record_type):
        self.path = os.fspath(path)
        try:
            self.file = h5py.File(self.path, "w")
        except OSError as exc:
            raise ConfigError("output.file", f"cannot write {self.path!r}: {exc}") from None
        import ngsolve

        f = self.file
        f.attrs["schema"] = SCHEMA
        f.attrs["ngrve_version"] = __version__
        f.attrs["ngsolve_version"] = ngsolve.__version__
        f.attrs["config_toml"] = config.to_toml()
        f.attrs["complete"] = 0
        self.fields = [fl.name for fl in dataclasses.fields(record_type)]
        group = f.create_group("history")
        for name in self.fields:
            kind = record_type.__annotations__[name]
            dtype = h5py.string_dtype() if kind in ("str", str) else (
                "i8" if kind in ("int", int, "bool", bool) else "f8")
            ds = group.create_dataset(name, shape=(0,), maxshape=(None,), dtype=dtype, chunks=(256,))
            ds.attrs["units"] = UNITS.get(name, "")
        f.flush()

    def append(self, record) -> None:
        group = self.file["history"]
        for name in self.fields:
            ds = group[name]
            n = ds.shape[0]
            ds.resize((n + 1,))
            value = getattr(record, name)
            ds[n] = int(value) if isinstance(value, bool) else value
        self.file.flush()

    def finish(self, summary: dict) -> None:
        group = self.file.require_group("summary")
        for key, value in summary.items():
            if isinstance(value, (bool, np.bool_)):
                value = int(value)
            ds = group.create_dataset(key, data=value)
            if key in UNITS:
                ds.attrs["units"] = UNITS[key]
        self.file.attrs["complete"] = 1
        self.file.flush()

    def close(self) -> None:
        if self.file:
            self.file.close()
            self.file = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def read_summary(path: str | os.PathLike) -> dict:
    """Summary figures, ``complete`` and the history arrays of a history file (also while the
    run is still writing it: HDF5 file locking is bypassed for this read-only access)."""
    with h5py.File(path, "r", locking=False) as f:
        out = {"complete": bool(f.attrs["complete"]), "config_toml": f.attrs["config_toml"]}
        out["summary"] = {k: (v[()].decode() if isinstance(v[()], bytes) else v[()])
                          for k, v in f.get("summary", {}).items()}
        out["history"] = {k: v[()] for k, v in f["history"].items()}
    return out
