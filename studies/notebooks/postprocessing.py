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
# # Post-processing from history files alone
#
# Nothing is re-run here: the runs of the other notebooks (`tour.h5`, `design-*.h5`) are read
# back with `ngrve.open_history`: config, arrays, summary, snapshots and deformed states.

# %%
import glob

import matplotlib.pyplot as plt
from ngsolve.webgui import Draw

from ngrve import open_history
from ngrve.viz import plot_histories

files = sorted(glob.glob("*.h5"))
histories = [open_history(f) for f in files]
for h in histories:
    g = h.config.geometry
    print(f"{h.path:>18}  {g.cell:>8}  gap {g.spacing:.3f} mm  complete={h.complete}  "
          f"pull-off {h.pull_off_force * 1e3:.4f} mN  steps {h.steps}")

# %%
fig, ax = plt.subplots(figsize=(7, 4.5))
plot_histories(histories, ax=ax)
plt.show()

# %% [markdown]
# ## Energies of one run
# External work against elastic, interface and dissipated energy: they balance on the traced
# path; a flagged jump releases energy.

# %%
h = histories[-1]
r = h.history
fig, ax = plt.subplots(figsize=(6, 4))
for key in ("external_work", "elastic_energy", "interface_energy", "dissipated_energy"):
    ax.plot(r["displacement"], r[key] * 1e6, label=key)
ax.set_xlabel("grip displacement d (mm)")
ax.set_ylabel("energy (N mm x 1e-6)")
ax.legend(fontsize=8)
plt.show()
balance = r["external_work"][-1] - (r["elastic_energy"][-1] + r["interface_energy"][-1]
                                    + r["dissipated_energy"][-1])
print(f"{h.path}: energy not accounted for at the end {balance:.3e} N mm "
      f"({balance / r['external_work'][-1]:.1%} of the work; jumps: {int(r['jump'].sum())})")

# %% [markdown]
# ## A deformed state and a ParaView file

# %%
state = h.deformed("peak")
Draw(state.pull_stress, state.mesh, deformation=state.displacement)
print(state.write_vtk("peak.vtu"))
