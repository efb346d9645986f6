"""One simulation from a config: mesh, problem, compress-retract protocol, HDF5 history.

``apparent_pull_off_stress`` (lattice cells) is the pull-off force per pillar over the
hexagonal cell area per pillar, sqrt(3)/2 pitch^2 (MPa).

Snapshots (:mod:`ngrve.io.history`) are written at the first accepted step (first contact), at the
end of compression (maximum compression), at the peak pull-off (once the force has fallen
below it), every ``output.snapshot_every``-th step and at the last step; each holds what
:func:`resume` needs to continue the run from that step.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from . import sizing
from .config import Config
from .errors import NgrveError
from .io.history import HistoryWriter, part_path
from .meshing import MeshedModel, build_mesh
from .physics.adhesion import AdhesionProblem
from .physics.tissue import TissueProbe
from .solve.protocol import Protocol, ProtocolState, RunResult, StepRecord
from . import parallel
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
    output: str = ""   # the history file ("" if none was written)

    @property
    def apparent_pull_off_stress(self) -> float | None:
        g = self.config.geometry
        return self.result.pull_off_force / g.cell_area if g.model == "lattice" else None

    figures: dict = dataclasses.field(default_factory=dict)  # _StateFigures

    def summary(self) -> dict:
        s = self.result.summary()
        s["work_of_separation"] = work_of_separation(self.result.history)
        s |= self.figures
        s["dofs"] = self.dofs
        s["wall_time_total"] = self.wall_seconds
        s["setup_time"] = self.setup_seconds
        if self.apparent_pull_off_stress is not None:
            s["apparent_pull_off_stress"] = self.apparent_pull_off_stress
        s.pop("wall_time")
        return s


RISING = 0.99  # x the peak force: a run that stopped at or above it stopped before its peak


def _ends_compression(rec: StepRecord, st: ProtocolState) -> bool:
    """The accepted step ``rec`` is the last of the compression (the preload or indentation)."""
    return rec.phase == "compress" and st.phase != "compress"


def _at_peak(rec: StepRecord, st: ProtocolState) -> bool:
    """The accepted step ``rec`` carries the largest tensile force so far."""
    return rec.force > 0 and rec.force >= st.peak_f


def _warn_unrefined_backing(config, area: float, start: float) -> None:
    """Warn where the substrate reached the backing layer on a mesh not refined there (README
    "Backing contact"): the bond it makes there detaches as a crack of its own, which the mesh
    between the pillars does not resolve."""
    m = config.mesh
    if m.backing_elements > 0 and m.backing_inner <= start:
        return
    inner = sizing.BACKING_INNER * start
    log.warning("the substrate reached the backing layer between the pillars (%.4g mm^2 of the "
                "cell at the preload, from %.4g mm of the pillar axis) where the mesh is not "
                "refined: the detachment of that bond is not resolved and the pull-off may be far "
                "off (Table 2 configuration 7, axisymmetric cell: 26%% low); set mesh.backing_elements = 2 and "
                "mesh.backing_inner = %.3g, and loading.preload_tolerance = 0.001",
                area, start, inner)


class _StateFigures:
    """The tissue's peak principal stretch and von Mises stress (:mod:`ngrve.physics.tissue`) and
    the contact split at the end of compression (the preload) and at the peak pull-off; the
    peak's state is kept at every new peak and evaluated once the run has ended."""

    def __init__(self, problem: AdhesionProblem):
        self.problem = problem
        self.probe = TissueProbe(problem.field, problem.mu)
        self.figures: dict[str, float] = {}
        self.peak_arrays: dict | None = None

    def on_accept(self, rec: StepRecord, st: ProtocolState, arrays: dict | None = None) -> None:
        """``arrays``: a checkpoint of this step already taken (the snapshots'), else None."""
        if _ends_compression(rec, st):
            self.at_preload(rec.contact_area)
        if _at_peak(rec, st):
            self.peak_arrays = arrays if arrays is not None else self.problem.checkpoint()

    def at_preload(self, contact_area: float) -> None:
        t = self.probe()
        interface = self.problem.interface
        backing = interface.backing_contact_area()
        self.figures |= {"tissue_stretch_preload": t.stretch, "tissue_mises_preload": t.mises,
                         "contact_area_preload": contact_area,
                         "backing_contact_area_preload": backing}
        if backing > 0:
            start = interface.backing_contact_from()
            self.figures["backing_contact_from_preload"] = start
            _warn_unrefined_backing(self.problem.config, backing, start)

    def at_stop(self, result: RunResult) -> None:
        """A run that stopped on an inverted element: the tissue figures of its last accepted
        state (``tissue_*_last``: peak stretch, where it is, least J), and a warning that says
        whether the force was still rising, i.e. the mesh, not the detachment, gave out."""
        if result.completed or "inverted_element" not in result.reason or not result.history:
            return
        t = self.probe()
        self.figures |= {"tissue_stretch_last": t.stretch, "tissue_J_last": t.least_J}
        self.figures |= {f"tissue_stretch_last_{'xyz'[i]}": c for i, c in enumerate(t.where)}
        force, peak = result.history[-1].force, result.pull_off_force
        rising = force > 0 and force >= RISING * peak
        at = ", ".join(f"{'xyz'[i]} = {c:.5g}" for i, c in enumerate(t.where))
        log.warning("stopped on an inverted element %s: at the last converged state the largest "
                    "stretch is %.3g at %s mm (least J %.3g)%s", "with the force still rising"
                    if rising else "past the peak", t.stretch, at, t.least_J,
                    ": the mesh gave out before the detachment (its elements there cannot follow "
                    "the stretch), so the peak force is a lower bound of the pull-off" if rising else "")

    def finish(self) -> dict[str, float]:
        if self.peak_arrays is not None:
            last = self.problem.checkpoint()
            self.problem.load_checkpoint(self.peak_arrays)
            t = self.probe()
            self.problem.load_checkpoint(last)
            self.figures |= {"tissue_stretch_peak": t.stretch, "tissue_mises_peak": t.mises}
        return self.figures


def work_of_separation(history: list[StepRecord]) -> float:
    """Work of the tensile force over the retraction, int F dd where F > 0 (N mm per pillar /
    per probe), by the trapezoidal rule over the accepted steps."""
    rows = [(r.displacement, max(r.force, 0.0)) for r in history if r.phase == "retract"]
    return float(sum(0.5 * (f0 + f1) * (d1 - d0) for (d0, f0), (d1, f1) in zip(rows, rows[1:])))


class _Snapshots:
    """Decides which accepted steps are kept as snapshots and writes them."""

    def __init__(self, writer: HistoryWriter, checkpoint: Callable[[], dict], every: int):
        self.writer, self.checkpoint, self.every = writer, checkpoint, every
        self.peak: tuple[int, dict, dict] | None = None
        self.peak_written = -1
        self.last_step = -1

    def on_accept(self, rec: StepRecord, st: ProtocolState) -> dict | None:
        """Keep or write this step's snapshot; returns the checkpoint taken (None if none)."""
        labels = []
        if rec.step == 0:
            labels.append("first_contact")
        if _ends_compression(rec, st):
            labels.append("max_compression")
        if self.every and rec.step % self.every == 0:
            labels.append("every")
        state = dataclasses.asdict(st)
        at_peak = _at_peak(rec, st)
        arrays = self.checkpoint() if (at_peak or labels) else None
        if at_peak:
            self.peak = (rec.step, arrays, state)
        elif self.peak is not None and self.peak[0] > self.peak_written:
            self._write_peak()
        if labels:
            self._write(rec.step, labels, arrays, state)
        self.last_step = rec.step
        self.last_state = state
        return arrays

    def _write_peak(self) -> None:
        step, arrays, state = self.peak
        self._write(step, ["peak"], arrays, state, exclusive=True)
        self.peak_written = step

    def _write(self, step, labels, arrays, state, exclusive=False) -> None:
        """Write one snapshot: the ranks' arrays gathered to rank 0, which writes them."""
        arrays = parallel.world().gather_arrays(arrays)
        if self.writer is not None:
            self.writer.snapshot(step, labels, arrays, state, exclusive=exclusive)

    def finish(self) -> None:
        if self.peak is not None and self.peak[0] > self.peak_written:
            self._write_peak()
        if self.last_step >= 0:
            self._write(self.last_step, ["last"], self.checkpoint(), self.last_state, exclusive=True)


def simulate(config: Config, output: str | None = None,
             callback: Callable[[StepRecord], None] | None = None,
             command_line: str | None = None) -> Simulation:
    """Run ``config``; write the history to ``output`` (default ``config.output.file``; "" = none)."""
    path = config.output.file if output is None else output
    return _run(config, path, callback, command_line)


def resume(path: str | os.PathLike, callback: Callable[[StepRecord], None] | None = None,
           command_line: str | None = None) -> Simulation:
    """Continue the run whose unfinished history is ``path.part`` (or ``path`` itself if it
    ends in ``.part``) from its last snapshot; its history rows after that step are dropped and
    computed again."""
    from .io.results import HistoryFileError, _decode, open_history

    path = os.fspath(path)
    final = path[: -len(".part")] if path.endswith(".part") else path
    part = part_path(final)
    if not os.path.exists(part):
        if os.path.exists(final):
            raise NgrveError(f"--resume: {final} is a finished run (complete = 1); nothing to resume")
        raise NgrveError(f"--resume: neither {final} nor {part} exists")
    h = open_history(part)
    if not h.snapshots:
        log.info("no snapshot in %s: starting again", part)
        return _run(h.config, final, callback, command_line)
    info = h.snapshots[-1]
    world = parallel.world()

    def snapshot(step):  # over MPI ranks: read by rank 0, each rank given its part
        return world.scatter_arrays(h.snapshot(step) if world.root else None)

    arrays = snapshot(info.step)
    state = ProtocolState(**json.loads(info.state))
    rows = info.step + 1
    records = [StepRecord(**{k: _decode(h.history[k][i]) for k in StepRecord.__annotations__
                             if k in h.history})  # columns added later take their defaults
               for i in range(rows)]
    stored = h.mesh_vertices()
    # the state figures of steps before the restart come from their snapshots, read now (the
    # writer holds the file open below)
    def earlier(label):
        return next((s.step for s in h.snapshots if label in s.labels and s.step <= info.step), None)

    preload_step, peak_step = earlier("max_compression"), earlier("peak")
    preload_arrays = snapshot(preload_step) if preload_step is not None else None
    peak_arrays = snapshot(peak_step) if peak_step is not None and state.peak_f > 0 else None
    log.info("resuming %s from step %d (d = %.6g mm)", part, info.step, info.displacement)

    def prepare(protocol: Protocol, writer: HistoryWriter, figures: _StateFigures) -> None:
        whole = protocol.problem.model.serial_mesh  # rank 0's over MPI ranks
        differs = False
        if whole is not None and stored is not None:
            mine = np.array([v.point for v in whole.vertices])
            differs = stored.shape != mine.shape or not np.allclose(stored, mine, atol=1e-12)
        if world.bcast(differs):
            raise HistoryFileError(f"--resume: the mesh rebuilt from the stored config differs from "
                                   f"the one in {part} (another netgen version?)")
        if preload_arrays is not None:
            protocol.load_checkpoint(preload_arrays)
            figures.at_preload(records[preload_step].contact_area)
        figures.peak_arrays = peak_arrays
        protocol.load_checkpoint(arrays)
        if writer is not None:  # rank 0 (ngrve.parallel)
            writer.truncate(rows)

    return _run(h.config, final, callback, command_line, resume=(prepare, state, records))


def _run(config: Config, path: str, callback, command_line, resume=None) -> Simulation:
    world = parallel.world()
    parallel.check(config)
    start = time.perf_counter()
    writer = None
    accuracy, known = sizing.accuracy(config)
    if not known and world.root:
        log.warning(accuracy)
    try:
        with task_manager(config.solver.threads):
            model = build_mesh(config)
            if path and world.root:  # rank 0 alone writes (ngrve.parallel)
                writer = HistoryWriter(path, config, StepRecord, mesh=model.serial_mesh,
                                       command_line=command_line, resume=resume is not None)
                if world.distributed:
                    writer.set_attributes(mpi_ranks=world.size)
            problem = AdhesionProblem(config, model)
            state = records = None
            if resume is not None:
                prepare, state, records = resume
            snapshots = None

            def on_step(rec: StepRecord) -> None:
                if writer:
                    writer.append(rec)
                if callback and world.root:
                    callback(rec)

            figures = _StateFigures(problem)

            def on_accept(rec: StepRecord, st: ProtocolState) -> None:
                # one checkpoint of a peak step serves both (the snapshots' holds the figures')
                arrays = snapshots.on_accept(rec, st) if snapshots else None
                figures.on_accept(rec, st, arrays)

            protocol = Protocol(problem, on_step, state=state, history=records, on_accept=on_accept)
            if writer:  # provenance: what solver.linear = "auto" chose, the mesh's measured error
                writer.set_attributes(dofs=problem.field.ndof,
                                      interface_rule_order=problem.interface.history.rule_order,
                                      linear_solves=protocol.solver.method, mesh_error=accuracy)
            if resume is not None:
                prepare(protocol, writer, figures)
            setup = time.perf_counter() - start
            log.info("set-up %.2f s, %d DOFs", setup, problem.field.ndof)
            if path:  # on every rank: a snapshot gathers the ranks' arrays
                snapshots = _Snapshots(writer, protocol.checkpoint, config.output.snapshot_every)
            result = protocol.run()
            figures.at_stop(result)
            if snapshots:
                snapshots.finish()
            state_figures = figures.finish()
        sim = Simulation(config, model, problem, result, problem.field.ndof, setup,
                         time.perf_counter() - start, path, state_figures)
        if writer:
            writer.profile(result.profile)
            writer.finish(sim.summary())
        return sim
    finally:
        if writer:
            writer.close()
