# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # A tour of ngrve
#
# Build the nominal symmetry cell (configuration 5 of the paper's Table 2: pillar radius
# 0.070 mm, height 0.070 mm, gap 0.256 mm, czm3), draw its mesh and the rigid pillars, run the
# pull-off with a live force-displacement curve, and look at the state at the peak.
# Units: mm, N, MPa. Set `NGRVE_FAST=1` for a coarse mesh (as CI does).

# %%
import os

import matplotlib.pyplot as plt
import ngsolve as ng
from IPython.display import display
from ngsolve.webgui import Draw
from tqdm.auto import tqdm

from geometry.cells import pillar_array
from ngrve import open_history
from ngrve.config import load_config
from ngrve.meshing import build_mesh
from ngrve.simulate import simulate

FAST = bool(os.environ.get("NGRVE_FAST"))
n = 4 if FAST else 10  # elements along the pillar radius
config = load_config(None, [f"mesh.elements_per_radius={n}", "output.file=tour.h5"])
g = config.geometry
print(f"pitch {g.pitch:.3f} mm, cell {g.cell}, {n} elements along the radius")

# %% [markdown]
# ## The cell and the rigid pillars
# The substrate is meshed; the pillared PDMS is a rigid analytic surface and is drawn here
# only as an OCC solid.

# %%
model = build_mesh(config)
print(model.statistics)
Draw(model.mesh)

# %%
Draw(pillar_array(g.cell, g.pillar_radius, g.pitch, g.pillar_height))

# %% [markdown]
# ## Pull-off with a live curve

# %%
fig, ax = plt.subplots(figsize=(6, 4))
ax.set_xlabel("grip displacement d (mm)")
ax.set_ylabel("force per pillar (mN)")
line, = ax.plot([], [], lw=1.5)
handle = display(fig, display_id=True)
bar = tqdm(desc="steps", unit="step")
d, F = [], []


def progress(rec):
    d.append(rec.displacement)
    F.append(rec.force * 1e3)
    bar.update(1)
    if rec.step % 10 == 0:
        line.set_data(d, F)
        ax.relim()
        ax.autoscale_view()
        handle.update(fig)


sim = simulate(config, callback=progress)
bar.close()
line.set_data(d, F)
ax.relim()
ax.autoscale_view()
handle.update(fig)
plt.close(fig)
pull_off_mN = sim.result.pull_off_force * 1e3
print(f"pull-off force {pull_off_mN:.4f} mN per pillar, apparent stress "
      f"{sim.apparent_pull_off_stress * 1e3:.4f} kPa, {sim.dofs} DOFs, {sim.wall_seconds:.1f} s, "
      f"{sim.result.reason}")

# %% [markdown]
# ## The state at the peak, from the history file
# Coloured by the Cauchy stress sigma_zz (MPa) on the deformed mesh; then the interface
# opening g (mm) on the substrate's bottom face.

# %%
history = open_history("tour.h5")
peak = history.deformed("peak")
print(peak.snapshot)
Draw(peak.pull_stress, peak.mesh, deformation=peak.displacement, name="sigma_zz")

# %%
problem = sim.problem
problem.load_checkpoint(history.snapshot("peak"))
Draw(problem.gap(), sim.model.mesh, draw_vol=False, name="gap")

# %% [markdown]
# ## The history as an animation (interpolated between snapshots)

# %%
frames = ng.GridFunction(peak.displacement.space, multidim=0)
for snap in history.snapshots:
    frames.AddMultiDimComponent(history.deformed(snap.step).displacement.vec)
print(f"{len(frames.vecs)} frames")
Draw(frames, peak.mesh, interpolate_multidim=True, animate=True, deformation=True)
