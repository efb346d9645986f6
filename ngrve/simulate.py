"""One simulation from a config: mesh, problem, compress-retract protocol, HDF5 history.

``apparent_pull_off_stress`` (lattice cells) is the pull-off force per pillar over the
hexagonal cell area per pillar, sqrt(3)/2 pitch^2 (MPa).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Callable

from .adhesion import AdhesionProblem
from .config import Config
from .history import HistoryWriter
from .meshing import MeshedModel, build_mesh
from .protocol import RunResult, StepRecord, run_protocol
from .runtime import task_manager

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Simulation:
    config: Config
    model: MeshedModel
    problem: AdhesionProblem
    result: RunResult
    dofs: int
    setup_seconds: float
    wall_seconds: float

    @property
    def apparent_pull_off_stress(self) -> float | None:
        g = self.config.geometry
        return self.result.pull_off_force / g.cell_area if g.model == "lattice" else None

    def summary(self) -> dict:
        s = self.result.summary()
        s["dofs"] = self.dofs
        s["wall_time_total"] = self.wall_seconds
        s["setup_time"] = self.setup_seconds
        if self.apparent_pull_off_stress is not None:
            s["apparent_pull_off_stress"] = self.apparent_pull_off_stress
        s.pop("wall_time")
        return s


def simulate(config: Config, output: str | None = None,
             callback: Callable[[StepRecord], None] | None = None) -> Simulation:
    """Run ``config``; write the history to ``output`` (default ``config.output.file``; "" = none)."""
    path = config.output.file if output is None else output
    start = time.perf_counter()
    writer = HistoryWriter(path, config, StepRecord) if path else None
    try:
        with task_manager(config.solver.threads):
            model = build_mesh(config)
            problem = AdhesionProblem(config, model)
            setup = time.perf_counter() - start
            log.info("set-up %.2f s, %d DOFs", setup, problem.field.ndof)

            def on_step(rec: StepRecord) -> None:
                if writer:
                    writer.append(rec)
                if callback:
                    callback(rec)

            result = run_protocol(problem, on_step)
        sim = Simulation(config, model, problem, result, problem.field.ndof, setup,
                         time.perf_counter() - start)
        if writer:
            writer.finish(sim.summary())
        return sim
    finally:
        if writer:
            writer.close()
