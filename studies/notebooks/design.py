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
# # Designing a pillar array: spacing and height
#
# A short loop over the pillar gap (the paper's spacings 0.128, 0.256, 0.512 mm, read as edge
# to edge) at the nominal height, on the axisymmetric cell (fast; its error against the exact
# cells is measured in the studies), and the pull-off force per pillar and apparent pull-off
# stress of each. Every run leaves a history file `design-*.h5` for post-processing.

# %%
import os

import matplotlib.pyplot as plt
from tqdm.auto import tqdm

from ngrve.config import load_config
from ngrve.simulate import simulate

FAST = bool(os.environ.get("NGRVE_FAST"))
n = 6 if FAST else 20


def design(output, *overrides):
    """One axisymmetric run: (pull-off mN per pillar, apparent stress kPa, how it ended)."""
    sim = simulate(load_config(None, ["geometry.cell=axisym", f"mesh.elements_per_radius={n}",
                                      f"output.file={output}", *overrides]))
    return sim.result.pull_off_force * 1e3, sim.apparent_pull_off_stress * 1e3, sim.result.reason


gaps = [0.128, 0.256, 0.512]
rows = [(gap, *design(f"design-{gap}.h5", f"geometry.spacing={gap}"))
        for gap in tqdm(gaps, desc="designs")]
for gap, force, stress, reason in rows:
    print(f"gap {gap:.3f} mm: pull-off {force:.4f} mN per pillar, apparent stress {stress:.4f} kPa ({reason})")

# %% [markdown]
# And the pillar height (h / 2r = 0.25, 0.5, 1) at the nominal gap.

# %%
heights = [0.035, 0.070, 0.140]
tall = [(height, *design(f"design-h{height}.h5", f"geometry.pillar_height={height}"))
        for height in tqdm(heights, desc="heights")]
for height, force, _, reason in tall:
    print(f"height {height:.3f} mm: pull-off {force:.4f} mN per pillar ({reason})")

# %%
fig, (a, b, c) = plt.subplots(1, 3, figsize=(12, 3.5), constrained_layout=True)
a.plot(gaps, [r[1] for r in rows], "o-")
a.set_xlabel("gap s (mm)")
a.set_ylabel("pull-off per pillar (mN)")
b.plot(gaps, [r[2] for r in rows], "s-")
b.set_xlabel("gap s (mm)")
b.set_ylabel("apparent pull-off stress (kPa)")
c.plot(heights, [t[1] for t in tall], "^-")
c.set_xlabel("pillar height h (mm)")
c.set_ylabel("pull-off per pillar (mN)")
plt.show()
