"""Pictures of runs from their history files (matplotlib, no display needed).

Forces are drawn in mN (N x 1e3) per pillar for lattice cells and for the whole probe for probe
models, against the grip displacement in mm (positive away from the surface).
"""

from __future__ import annotations

import os


def _figure_module():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "module://matplotlib_inline.backend_inline"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def curve_label(history) -> str:
    g, c = history.config.geometry, history.config.cohesive
    model = g.cell if g.model == "lattice" else f"probe {g.probe_symmetry}"
    name = os.path.basename(history.path)
    return f"{name}: {model}, {c.preset if c.preset != 'none' else c.law}"


def plot_histories(histories, path: str | os.PathLike | None = None, ax=None):
    """Force-displacement curves of several histories with their pull-off points marked.
    Returns the written path, or the axes if ``path`` is None."""
    plt = _figure_module()
    own = ax is None
    if own:
        fig, ax = plt.subplots(figsize=(6.4, 4.4), constrained_layout=True)
    units = set()
    for h in histories:
        d, force = h.history["displacement"], h.history["force"] * 1e3
        line, = ax.plot(d, force, lw=1.4, label=curve_label(h) + ("" if h.complete else " (incomplete)"))
        if len(force):
            k = int(force.argmax())
            ax.plot(d[k], force[k], "o", color=line.get_color(), ms=6)
            ax.annotate(f"{force[k]:.4g} mN", (d[k], force[k]), textcoords="offset points",
                        xytext=(6, 6), fontsize=8, color=line.get_color())
        units.add(h.attrs.get("force_unit_of", "pillar"))
    per = "per pillar" if units == {"pillar"} else ("whole probe" if units == {"probe"} else "per pillar / probe")
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.margins(x=0.1, y=0.1)
    ax.set_xlabel("grip displacement d (mm), positive away from the surface")
    ax.set_ylabel(f"force F (mN, {per}), tensile positive")
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    if not own or path is None:
        return ax
    path = os.fspath(path)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return path
