"""Design maps: pull-off, work of separation, tissue strain and stress and contact over pillar
radius r, height h/r, gap s/r and tissue, one axisymmetric run per point, through
:func:`ngrve.sweep.sweep` (parallel, resumable after a kill: finished cases are skipped, killed
ones resumed from their ``.part``).

Every point is geometrically similar to the paper's nominal cell where it can be: rim fillet
f = 0.1 r (7 um at r = 70 um), substrate thickness t = 8.57 r (0.6 mm), initial gap 1.014 r
(0.071 mm), largest step 0.0286 r (0.002 mm); the tissue (:mod:`ngrve.tissues`) sets E and w, the
adhesive keeps the strength and stiffness of ``cohesive.preset`` (czm3); the preload holds the
nominal pressure at p* E* (:data:`ngrve.design.groups.PRESSURE_RATIO`, the paper's 0.0442), so
P = p* E* A with A = sqrt(3)/2 p^2 the cell area per pillar.

Per point (:func:`points`; units mm, N, MPa):

- ``pull_off_stress`` = F_pull / A (MPa) and ``work_of_separation`` = int F dd / A (N/mm) over the
  retraction's tensile part;
- ``stretch_preload``, ``stretch_peak``: the tissue's peak principal stretch at the end of the
  compression and at the peak pull-off; ``mises_preload``, ``mises_peak`` (MPa) its peak von
  Mises stress (:mod:`ngrve.physics.tissue`);
- ``contact_fraction`` = contact area / A at the preload, ``backing_fraction`` its part on the
  backing between the pillars;
- ``accuracy``: the mesh's measured error class (:func:`ngrve.sizing.accuracy`);
- ``ok``: the run reached separation; a run that failed or stopped early is kept with its
  ``reason`` (a point of the map, shaded on the page, not a hole);
- ``pull_off_lower_bound``: not ``ok``, but the run ended in an unstable detachment that began at
  its largest force (the jumps across it failed): that force is a lower bound of the pull-off.
  Only ``ok`` points enter the surrogate of :mod:`ngrve.design.solve` and the claims.
"""

from __future__ import annotations

import csv
import json
import logging
import math
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

from geometry.lattice import (TABLE2_GAPS, TABLE2_HEIGHTS, hexagonal_cell_area, lattice_pitch,
                             table2_configuration)
from ngrve import sizing, tissues
from ngrve.config import Config, ConfigError
from ngrve.design.groups import PRESSURE_RATIO

log = logging.getLogger(__name__)

NOMINAL = Config()
_R0 = NOMINAL.geometry.pillar_radius
FILLET_OVER_R = NOMINAL.geometry.rim_fillet / _R0
THICKNESS_OVER_R = NOMINAL.geometry.substrate_thickness / _R0
GAP0_OVER_R = NOMINAL.loading.initial_gap / _R0
STEP_OVER_R = NOMINAL.loading.max_step / _R0

# the paper's Table 2 (r = 0.07 mm, gaps 0.128 / 0.256 / 0.512 mm, h / 2r = 0.25 / 0.5 / 1),
# numbered as in the paper: configuration 3 (s - 1) + k for gap s-th and height k-th
TABLE2 = tuple({"label": str(table2_configuration(s, h)), "r": _R0, "h_over_r": h / _R0,
                "s_over_r": s / _R0} for s in TABLE2_GAPS for h in TABLE2_HEIGHTS)


@dataclass(frozen=True)
class MapSpec:
    """The axes of a map (a product) and what every point shares."""

    tissues: tuple[str, ...] = ("neural", "pvc", "aorta", "bowel")
    radii: tuple[float, ...] = (0.025, 0.04, 0.07, 0.1, 0.14)          # mm
    h_over_r: tuple[float, ...] = (0.5, 0.75, 1.0, 1.5, 2.0)
    s_over_r: tuple[float, ...] = (0.128 / _R0 / 2, 0.128 / _R0, 0.256 / _R0, 0.512 / _R0, 1.024 / _R0)
    pressure_ratio: float = PRESSURE_RATIO
    base: dict = field(default_factory=lambda: {"geometry.cell": "axisym"})
    moduli: tuple[float, ...] = ()   # MPa: if given, every tissue at each of these (its own w)

    def __post_init__(self):
        for name in self.tissues:
            if name not in tissues.TISSUES:
                raise ConfigError("tissues", f"unknown tissue {name!r} (allowed: {', '.join(tissues.TISSUES)})")
        for key, values in (("radii", self.radii), ("h_over_r", self.h_over_r), ("s_over_r", self.s_over_r)):
            if not values or min(values) <= 0:
                raise ConfigError(key, f"must be a non-empty list of values > 0, got {list(values)}")
        lo, hi = tissues.E_RANGE
        if any(not lo <= E <= hi for E in self.moduli):
            raise ConfigError("moduli", f"must lie in [{lo:g}, {hi:g}] MPa, got {list(self.moduli)}")
        if not 0 < self.pressure_ratio < 1:
            raise ConfigError("pressure_ratio", f"must be in (0, 1), got {self.pressure_ratio}")

    @property
    def size(self) -> int:
        return len(self.tissues) * max(1, len(self.moduli)) * len(self.radii) * len(self.h_over_r) * len(self.s_over_r)

    def rows(self) -> list[dict]:
        """The point keys (:func:`point_keys`) of every point, tissue (and modulus) slowest."""
        moduli = self.moduli or (None,)
        return [point_keys(t, r, h, s, self.pressure_ratio, E) for t in self.tissues for E in moduli
                for r in self.radii for h in self.h_over_r for s in self.s_over_r]


# the map of the tests and the studies' fast mode: 8 points (Table 2's two lower gaps and heights)
FAST = MapSpec(tissues=("pvc", "bowel"), radii=(0.07,), h_over_r=(0.5, 1.0),
               s_over_r=(0.128 / _R0, 0.256 / _R0))


def point_keys(tissue: str, r: float, h_over_r: float, s_over_r: float,
               pressure_ratio: float = PRESSURE_RATIO, E: float | None = None,
               work: float | None = None) -> dict:
    """The dotted config keys of one map point (module docstring); ``E`` (MPa) and ``work``
    (N/mm) instead of the tissue's own modulus and adhesion energy. ``tissue = "none"``: a tissue
    given by E (and work) alone; ConfigError without E."""
    t = None if tissue == "none" else tissues.tissue(tissue)
    if t is None and E is None:
        raise ConfigError("--E", "a design without a tissue preset needs the tissue's modulus")
    E = t.E if E is None else E
    w = work if work is not None and math.isfinite(work) else (t.work if t else NOMINAL.cohesive.work)
    label = tissue if t is not None and E == t.E and w == t.work else "none"  # else not the preset
    s = s_over_r * r
    area = hexagonal_cell_area(lattice_pitch(s, r, "gap"))
    return {"material.tissue": label, "material.shear_modulus": E / 3, "cohesive.work": w,
            "geometry.pillar_radius": r, "geometry.pillar_height": h_over_r * r,
            "geometry.spacing": s, "geometry.spacing_is": "gap",
            "geometry.rim_fillet": FILLET_OVER_R * r,
            "geometry.substrate_thickness": THICKNESS_OVER_R * r,
            "loading.initial_gap": GAP0_OVER_R * r, "loading.max_step": STEP_OVER_R * r,
            "loading.preload": pressure_ratio * tissues.plane_strain_modulus(E) * area}


def _adhesive() -> dict:
    """The adhesive every point shares: czm3's strength and stiffness (its work is the tissue's)."""
    czm = Config().cohesive
    return {"cohesive.preset": "none", "cohesive.strength": czm.strength,
            "cohesive.stiffness": czm.stiffness}


def point_config(keys: dict, base: dict | None = None) -> Config:
    """The validated config of a point's keys over ``base`` (dotted keys; the rest defaults)."""
    return Config.from_flat(_adhesive() | (base or {}) | keys)


def _toml_value(v) -> str:
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    return repr(float(v)) if isinstance(v, float) else str(v)


def write_study(spec: MapSpec, path: str | os.PathLike) -> int:
    """The map as a study file for ``ngrve sweep``: ``[base]`` the shared keys, ``[zip]`` one
    list per point key; returns the number of cases. Every point is validated first."""
    rows = spec.rows()
    for i, keys in enumerate(rows):
        try:
            point_config(keys, spec.base)
        except ConfigError as exc:
            raise ConfigError(exc.key, f"map point {i + 1} ({_describe(keys)}): {exc.message}") from None
    tables: dict[str, dict] = {}
    for key, value in (_adhesive() | spec.base).items():
        table, name = key.rsplit(".", 1)
        tables.setdefault(table, {})[name] = value
    lines = ["# ngrve design map (ngrve.design.maps): one axisymmetric run per point", ""]
    for table, values in tables.items():
        lines.append(f"[base.{table}]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in values.items()]
        lines.append("")
    lines.append("[zip]")
    for key in rows[0]:
        lines.append(f'"{key}" = [{", ".join(_toml_value(r[key]) for r in rows)}]')
    Path(path).write_text("\n".join(lines) + "\n")
    return len(rows)


def _describe(keys: dict) -> str:
    return ", ".join(f"{k} = {keys[k]:g}" if isinstance(keys[k], float) else f"{k} = {keys[k]}"
                     for k in ("material.tissue", "geometry.pillar_radius", "geometry.pillar_height",
                               "geometry.spacing"))


POINT_FIELDS = ("tissue", "E", "r", "h_over_r", "s_over_r", "status", "ok", "pull_off_lower_bound", "reason",
                "pull_off_stress", "pull_off_stress_over_E", "work_of_separation",
                "stretch_preload", "stretch_peak", "mises_preload", "mises_peak",
                "contact_fraction", "backing_fraction", "accuracy", "dofs", "wall_time", "file")


def _float(row: dict, key: str) -> float:
    try:
        return float(row.get(key, ""))
    except (TypeError, ValueError):
        return math.nan


def _count(value: float) -> int | float:
    return int(value) if math.isfinite(value) else value


def point_from_row(row: dict, base: dict) -> dict:
    """A map point from a sweep index row (its zipped keys and summary figures) of a map whose
    points share the dotted keys ``base``."""
    keys = {k: row[k] for k in row if "." in k}
    config = point_config({k: _parse(v) for k, v in keys.items()}, base)
    g = config.geometry
    A = g.cell_area
    r = g.pillar_radius
    E = 3 * config.material.shear_modulus
    force = _float(row, "pull_off_force")
    status = row.get("status", "not run")
    finished = status in ("done", "skipped", "resumed")
    ok = finished and row.get("reason") == "separated"
    return {"tissue": config.material.tissue, "E": E, "r": r, "h_over_r": g.pillar_height / r,
            "s_over_r": (g.pitch - 2 * r) / r, "status": status, "ok": ok,
            "pull_off_lower_bound": finished and not ok and _snapped_at_peak(row),
            "reason": row.get("reason", ""),
            "pull_off_stress": force / A, "pull_off_stress_over_E": force / A / config.E_star,
            "work_of_separation": _float(row, "work_of_separation") / A,
            "stretch_preload": _float(row, "tissue_stretch_preload"),
            "stretch_peak": _float(row, "tissue_stretch_peak"),
            "mises_preload": _float(row, "tissue_mises_preload"),
            "mises_peak": _float(row, "tissue_mises_peak"),
            "contact_fraction": _float(row, "contact_area_preload") / A,
            "backing_fraction": _float(row, "backing_contact_area_preload") / A,
            "accuracy": accuracy_class(config),
            "dofs": _count(_float(row, "dofs")), "wall_time": _float(row, "wall_time_total"),
            "file": row.get("file", "")}


def peak_strain(point: dict) -> float:
    """lambda_max - 1 of a map point: the larger of its peak stretches at the preload and at the
    peak pull-off, less one (NaN if neither is known)."""
    values = [v for v in (point.get("stretch_preload"), point.get("stretch_peak"))
              if isinstance(v, (int, float)) and math.isfinite(v)]
    return max(values) - 1 if values else math.nan


def preload_strain(point: dict) -> float:
    """lambda_pre - 1 of a map point: its peak principal stretch at the end of the compression,
    less one (NaN if the run did not reach the preload)."""
    v = point.get("stretch_preload")
    return v - 1 if isinstance(v, (int, float)) and math.isfinite(v) else math.nan


def _snapped_at_peak(row: dict) -> bool:
    """Whether a run that did not reach separation ended in an unstable detachment that began at
    its largest tensile force (the steps collapsed there and the jumps across failed): that force
    is a lower bound of the pull-off, not the pull-off. On the 1.4 kPa tissue the 3D wedge's
    snap came at 1.4-4.8 times the axisymmetric cell's force, so the onset is numerical there."""
    reason = str(row.get("reason", ""))
    if not reason.startswith("unstable detachment at d = ") or not _float(row, "pull_off_force") > 0:
        return False
    d_snap = float(reason.removeprefix("unstable detachment at d = ").split(" mm")[0])
    return math.isclose(_float(row, "pull_off_displacement"), d_snap, rel_tol=1e-5, abs_tol=1e-9)


def accuracy_class(config: Config) -> str:
    """The mesh's preset name and the measured error of that preset on the nominal case of the
    same cell (README "Default meshes"; the map's points are similar to it, fillet 0.1 r)."""
    name = sizing._signature(config)
    nominal = Config.from_flat({"geometry.cell": config.geometry.cell})
    text, known = sizing.accuracy(nominal)
    error = text.split(" for ")[0].removeprefix("mesh error ") if known else "not measured"
    return f"{name} (nominal-case error {error})"


def _parse(value):
    if not isinstance(value, str):
        return value
    try:
        return float(value)
    except ValueError:
        return value


def evaluate(keys: dict, base: dict | None = None) -> dict:
    """One fresh run of a point's keys over ``base`` (no history file), as a map point."""
    from ngrve.simulate import simulate

    base = MapSpec().base if base is None else base
    try:
        row = {**keys, **simulate(point_config(keys, base), "").summary(), "status": "done"}
    except Exception as exc:  # a failing run is a point too
        row = {**keys, "status": "failed", "reason": f"{type(exc).__name__}: {exc}".splitlines()[0]}
    return point_from_row(row, base)


def run_map(spec: MapSpec, folder: str | os.PathLike, workers: int | None = None,
            progress: Callable[[dict], None] | None = None) -> list[dict]:
    """Run (or resume) the map ``spec`` into ``folder`` (``study.toml``, ``cases/``) and write
    its points to ``map.csv`` and ``map.json``; returns the points."""
    from ngrve.sweep import sweep

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    study = folder / "study.toml"
    n = write_study(spec, study)
    (folder / "spec.json").write_text(json.dumps(asdict(spec), indent=1))
    log.info("design map: %d points into %s", n, folder)
    rows = sweep(study, folder / "cases", workers=workers, progress=progress)
    points = [point_from_row(row, spec.base) for row in rows]
    write_points(points, folder)
    return points


def write_points(points: list[dict], folder: str | os.PathLike) -> None:
    folder = Path(folder)
    with open(folder / "map.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=POINT_FIELDS)
        w.writeheader()
        w.writerows(points)
    (folder / "map.json").write_text(json.dumps({"points": points, "table2": list(TABLE2)}, indent=0,
                                                default=str).replace("NaN", "null"))


def read_spec(folder: str | os.PathLike) -> MapSpec:
    """The spec a map folder was run with (``spec.json``)."""
    path = Path(folder) / "spec.json"
    if not path.exists():
        raise ConfigError("--map", f"{path} does not exist (run `ngrve design map -o {folder}` first)")
    raw = json.loads(path.read_text())
    return MapSpec(**{k: tuple(v) if isinstance(v, list) else v for k, v in raw.items()})


def read_points(folder: str | os.PathLike) -> list[dict]:
    """The points of a finished map folder (``map.json``); missing figures are NaN."""
    path = Path(folder) / "map.json"
    if not path.exists():
        raise ConfigError("--map", f"{path} does not exist (run `ngrve design map -o {folder}` first)")
    points = json.loads(path.read_text())["points"]
    return [{k: (math.nan if v is None else v) for k, v in p.items()} for p in points]
