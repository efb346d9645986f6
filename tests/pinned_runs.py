"""A fixed set of runs whose figures pin the solver's behaviour across restructurings (issue 15).

Each case runs with one thread (assembly sums in a fixed order, so a run is repeatable to the
last bit) and is summarised by its pull-off, its step, rejection, Newton and factorisation
counts, and its force-displacement path. ``tests/data/pinned_runs.json`` holds the figures of
the code they were stored with; ``tests/test_behaviour_pinned.py`` (slow) reruns the cases and
compares. A change that alters behaviour on purpose regenerates the file in its own commit and
says why:

    python tests/pinned_runs.py --store            # all cases (about 4 min, one thread)
    python tests/pinned_runs.py --store CASE ...   # some of them

Cases:

- ``wedge6``: the nominal wedge at 6 elements along the radius;
- ``axisym10``: the nominal axisymmetric cell at 10 el/r;
- ``triangle_images4``: the triangle cell built from wedge images at 4 el/r;
- ``probe_czm1``: the smooth probe (R = 1 mm, pressed 0.2 mm, czm1, 1 element in l);
- ``column_opening`` / ``column_riks``: the snap-back column of tests/test_solve_arclength.py under
  both path constraints (bilinear and exponential laws);
- ``dynamic_axisym10`` / ``viscous_axisym10``: the nominal axisymmetric cell under implicit
  Newmark steps, and with the Gao-Bower interface viscosity of studies/benchmarks/stability.py;
- ``resumed_axisym8``: the nominal axisymmetric cell at 8 el/r, interrupted after 60 accepted
  steps (snapshots every 5) and resumed from its history file.
"""

from __future__ import annotations

import json
import pathlib
import sys
import tempfile

DATA = pathlib.Path(__file__).parent / "data" / "pinned_runs.json"

ONE_THREAD = ["solver.threads=1"]
# the bulk energy as it was when the figures were stored (compiled and interpreted energies
# differ in round-off, and solver.compile = "auto" compiles once a process has the compiled
# energy of the layout, so a case's figures would depend on the cases run before it)
INTERPRETED, COMPILED = ["solver.compile=none"], ["solver.compile=real"]
COLUMN = ["geometry.model=probe", "material.shear_modulus=0.005", "cohesive.preset=none",
          "cohesive.work=1e-4", "cohesive.strength=1e-3", "cohesive.stiffness=1.0",
          "cohesive.shear_ratio=0", "loading.preload=1e-5", "loading.max_step=0.02",
          "solver.snap_back=follow"]  # the traced snap-back (the cells pin the default jump)
AXISYM10 = ["geometry.cell=axisym", "mesh.elements_per_radius=10"]

CASES: dict[str, list[str]] = {
    "wedge6": ["mesh.elements_per_radius=6"],
    "axisym10": AXISYM10,
    "triangle_images4": ["geometry.cell=triangle", "mesh.elements_per_radius=4",
                         "mesh.build=wedge_images"],
    "probe_czm1": ["geometry.model=probe", "loading.preload=0", "geometry.probe_radius=1",
                   "geometry.probe_height=1", "loading.indentation=0.2", "loading.max_step=0.01",
                   "cohesive.preset=czm1", "mesh.elements_in_cohesive_zone=1"],
    "column_opening": COLUMN + ["solver.method=arclength", "solver.arc_constraint=opening",
                                "cohesive.law=bilinear"],
    "column_riks": COLUMN + ["solver.method=arclength", "solver.arc_constraint=riks",
                             "cohesive.law=exponential"],
    "dynamic_axisym10": AXISYM10 + ["solver.method=dynamic"],
    "viscous_axisym10": AXISYM10 + ["solver.method=displacement"],  # + viscosity, see _config
    "resumed_axisym8": ["geometry.cell=axisym", "mesh.elements_per_radius=8",
                        "output.snapshot_every=5"],
}
COMPILED_CASES = ("triangle_images4",)  # 5548 DOFs: compiled by "auto" when stored
RESUME_AFTER = 60  # accepted steps before the interruption of resumed_axisym8


def _config(name: str):
    from ngrve.config import load_config

    overrides = CASES[name] + ONE_THREAD + (COMPILED if name in COMPILED_CASES else INTERPRETED)
    if name.startswith("viscous"):
        probe = load_config(None, overrides)
        eta = 0.01 * probe.cohesive.strength / probe.loading.speed  # as studies/benchmarks/stability.py
        overrides = overrides + [f"cohesive.viscosity={eta:.6g}"]
    return load_config(None, overrides)


def _figures(result) -> dict:
    h = result.history
    return {
        "completed": result.completed,
        "reason": result.reason,
        "pull_off_force": result.pull_off_force,
        "pull_off_displacement": result.pull_off_displacement,
        "max_compression_force": result.max_compression_force,
        "separation_displacement": result.separation_displacement,
        "steps": result.steps,
        "rejected_steps": result.rejected_steps,
        "newton_iterations": result.newton_iterations,
        "factorizations": result.factorizations,
        "jumps": sum(r.jump for r in h),
        "displacement": [r.displacement for r in h],
        "force": [r.force for r in h],
        "dissipated_energy": [r.dissipated_energy for r in h],
    }


class _Interrupt(Exception):
    pass


def run_case(name: str) -> dict:
    """The figures of case ``name`` run with the current code."""
    if name.startswith("column"):
        from ngrve.physics.adhesion import AdhesionProblem
        from ngrve.meshing import column_model
        from ngrve.solve.protocol import run_protocol
        from ngrve.runtime import task_manager

        config = _config(name)
        with task_manager(config.solver.threads):
            problem = AdhesionProblem(config, column_model(1.0, 10.0, h=0.125))
            return _figures(run_protocol(problem))
    from ngrve.simulate import resume, simulate

    if name.startswith("resumed"):
        with tempfile.TemporaryDirectory() as tmp:
            path = str(pathlib.Path(tmp) / "run.h5")

            def stop(rec):
                if rec.step + 1 >= RESUME_AFTER:
                    raise _Interrupt

            try:
                simulate(_config(name), path, callback=stop)
            except _Interrupt:
                pass
            return _figures(resume(path).result)
    return _figures(simulate(_config(name), "").result)


def stored() -> dict:
    """The stored figures by case (each with the commit it was stored with)."""
    return json.loads(DATA.read_text()) if DATA.exists() else {}


def store(names) -> None:
    import subprocess

    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=DATA.parent).stdout.strip()
    data = stored()
    for name in names:
        data[name] = {**run_case(name), "stored_with": commit}
        print(f"{name}: pull-off {data[name]['pull_off_force']:.8g} N, {data[name]['steps']} steps, "
              f"{data[name]['newton_iterations']} Newton iterations, "
              f"{data[name]['factorizations']} factorisations", flush=True)
    DATA.parent.mkdir(parents=True, exist_ok=True)
    DATA.write_text(json.dumps(data, indent=0) + "\n")


if __name__ == "__main__":
    args = sys.argv[1:]
    if not args or args[0] != "--store":
        sys.exit(__doc__)
    store(args[1:] or list(CASES))
