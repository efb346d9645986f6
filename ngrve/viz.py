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


def _axes(ax):
    """(pyplot, figure or None, axes, whether the figure is ours) for a curve plot."""
    plt = _figure_module()
    if ax is not None:
        return plt, None, ax, False
    fig, ax = plt.subplots(figsize=(6.4, 4.4), constrained_layout=True)
    return plt, fig, ax, True


def _per(histories) -> str:
    """What the forces of ``histories`` are per: pillar, whole probe, or both."""
    units = {h.attrs.get("force_unit_of", "pillar") for h in histories}
    return ("per pillar" if units == {"pillar"} else
            "whole probe" if units == {"probe"} else "per pillar / probe")


def _finish(plt, fig, ax, own: bool, path, xlabel: str, ylabel: str, x_margin: float):
    """Zero line, labels, legend and grid; write and close an own figure to ``path`` (returned),
    else return the axes."""
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.margins(x=x_margin, y=0.1)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    if not own or path is None:
        return ax
    path = os.fspath(path)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return path


def _curve(ax, h, x, y):
    """One history's curve, labelled (incomplete runs say so); returns its line."""
    line, = ax.plot(x, y, lw=1.4, label=curve_label(h) + ("" if h.complete else " (incomplete)"))
    return line


def _mark(ax, line, x: float, y: float, dy: int) -> None:
    """A point of ``line`` marked and annotated with its force (mN)."""
    ax.plot(x, y, "o", color=line.get_color(), ms=6)
    ax.annotate(f"{y:.4g} mN", (x, y), textcoords="offset points", xytext=(6, dy), fontsize=8,
                color=line.get_color())


def plot_histories(histories, path: str | os.PathLike | None = None, ax=None):
    """Force-displacement curves of several histories with their pull-off points marked.
    Returns the written path, or the axes if ``path`` is None."""
    plt, fig, ax, own = _axes(ax)
    for h in histories:
        d, force = h.history["displacement"], h.history["force"] * 1e3
        line = _curve(ax, h, d, force)
        if len(force):
            k = int(force.argmax())
            _mark(ax, line, d[k], force[k], 6)
    return _finish(plt, fig, ax, own, path, "grip displacement d (mm), positive away from the surface",
                   f"force F (mN, {_per(histories)}), tensile positive", 0.1)


def plot_traction(histories, path: str | os.PathLike | None = None, ax=None):
    """Tangential force against travel of the shear phases (``shear``, ``reverse``) of several
    histories, the static traction marked, and mu F_n dashed where the run had friction.
    Returns the written path, or the axes if ``path`` is None."""
    plt, fig, ax, own = _axes(ax)
    for h in histories:
        H = h.history
        sheared = (H["phase"] == "shear") | (H["phase"] == "reverse")
        if not sheared.any():
            raise ValueError(f"{h.path}: no shear phase (loading.shear_travel = 0); "
                             "ngrve plot without --tangential draws its pull-off")
        t = H["travel"][sheared]
        line = _curve(ax, h, t, H["tangential_force"][sheared] * 1e3)
        static = h.summary.get("static_traction")
        if isinstance(static, float) and static == static:
            _mark(ax, line, h.summary["static_traction_travel"], static * 1e3, -12)
        mu = h.config.cohesive.friction
        if mu > 0:
            ax.plot(t, -mu * H["force"][sheared] * 1e3, "--", lw=0.9, color=line.get_color(), alpha=0.7)
    return _finish(plt, fig, ax, own, path, "travel t (mm) along loading.shear_direction",
                   f"tangential force F_t (mN, {_per(histories)}); dashed: mu F_n", 0.05)


# --- offline webgui scenes ---------------------------------------------------------------------

_SCENE_TEMPLATE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<meta name="viewport" content="width=device-width, user-scalable=no"/>
<style>body {{ margin: 0; overflow: hidden; }}</style>
</head>
<body>
<script>
{viewer}
</script>
<script>
var render_data = {data};
const scene = new webgui.Scene();
scene.init(document.body, render_data, {{preserveDrawingBuffer: true}});
</script>
</body>
</html>
"""


CAMERA_TILT = 120  # degrees about x: 3D cells seen from below (the interface) and aside


def viewer_script() -> str:
    """The Netgen webgui viewer (``webgui.js``) shipped by the PyPI package
    ``webgui_jupyter_widgets`` (the ``jupyter`` extra), to inline into offline scenes."""
    try:
        import webgui_jupyter_widgets
    except ImportError:
        raise RuntimeError("scene: offline scenes need the viewer of the package "
                           "webgui_jupyter_widgets (pip install 'ngrve[jupyter]')") from None
    path = os.path.join(os.path.dirname(webgui_jupyter_widgets.__file__), "js", "webgui.js")
    with open(path, encoding="utf-8") as f:
        return f.read()


def scene_data(cf, mesh, **draw_args) -> dict:
    """The render data of ``Draw(cf, mesh, **draw_args)`` without a Jupyter widget."""
    import inspect

    import netgen.webgui as nw
    import ngsolve.webgui  # noqa: F401  (registers the NGSolve draw types)

    kwargs = nw._get_draw_default_args()
    kwargs.update(draw_args)
    kwargs["encoding"] = "b64"
    for t in inspect.getmro(type(cf)):
        if t in nw._registered_draw_types:
            return nw._registered_draw_types[t](cf, (mesh,), kwargs)
    raise TypeError(f"scene: cannot draw a {type(cf).__name__}")


def _robust_range(mesh, cf, low: float = 2.0, high: float = 98.0) -> tuple[float, float]:
    """Colour range of ``cf`` from percentiles of its vertex values, so that the singular
    stress at the rim corner does not wash out the picture."""
    import numpy as np

    P = np.array([v.point for v in mesh.vertices])
    shrink = P.mean(axis=0) + (P - P.mean(axis=0)) * (1 - 1e-7)  # just inside the cell
    values = np.array(cf(mesh(*shrink.T))).ravel()
    values = values[np.isfinite(values)]
    if values.size == 0:
        return 0.0, 1.0
    lo, hi = np.percentile(values, [low, high])
    return float(lo), float(hi if hi > lo else lo + 1e-12)


def write_scene(state, path: str | os.PathLike, field: str = "sigma_zz",
                deformed: bool = True, title: str | None = None) -> str:
    """A self-contained HTML scene (viewer inlined, opens without internet) of a
    :class:`~ngrve.io.results.DeformedState`: ``field`` is ``"sigma_zz"`` (MPa), ``"pressure"``
    (MPa) or ``"displacement"`` (mm, magnitude), drawn on the deformed mesh if ``deformed``."""
    import json

    import ngsolve as ng

    fields = {"sigma_zz": lambda: state.pull_stress, "pressure": lambda: state.pressure,
              "displacement": lambda: ng.Norm(state.displacement)}
    if field not in fields:
        raise ValueError(f"field: unknown {field!r} (allowed: {', '.join(fields)})")
    cf = fields[field]()
    deformation = state.displacement  # axisymmetric: (u_r, u_z) in the meridian plane (x, y)
    settings = {}
    if not state.axisymmetric:  # look at the interface from below and aside
        settings = {"camera": {"transformations": [{"type": "rotateX", "angle": CAMERA_TILT}]}}
    lo, hi = _robust_range(state.mesh, cf)
    settings["Colormap"] = {"autoscale": False, "min": lo, "max": hi}
    if state.axisymmetric:
        # the 2D viewer would lift a scalar field out of the plane as "deformation": deform the
        # mesh itself instead
        if deformed:
            state.mesh.SetDeformation(state.displacement)
        try:
            data = scene_data(cf, state.mesh, name=field, deformation=False, settings=settings,
                              autoscale=False, min=lo, max=hi)
        finally:
            state.mesh.UnsetDeformation()
    else:
        data = scene_data(cf, state.mesh, name=field, deformation=deformation if deformed else False,
                          settings=settings, autoscale=False, min=lo, max=hi)
    label = title or f"ngrve: {field}, step {state.snapshot.step} (d = {state.snapshot.displacement:.5g} mm)"
    html = _SCENE_TEMPLATE.format(title=label, viewer=viewer_script(), data=json.dumps(data))
    path = os.fspath(path)
    with open(path, "w", encoding="utf-8") as f:
        f.write(html)
    return path


def find_browser() -> str | None:
    """A Chromium binary for headless screenshots (``chromium``, ``chromium-browser``,
    ``google-chrome``), or None."""
    import shutil

    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def screenshot(html: str | os.PathLike, png: str | os.PathLike, width: int = 800,
               height: int = 600, browser: str | None = None, budget_ms: int = 8000) -> str:
    """Render an offline scene in headless Chromium (software WebGL) and save a PNG."""
    import subprocess
    import tempfile

    browser = browser or find_browser()
    if browser is None:
        raise RuntimeError("screenshot: no Chromium found (Debian: apt-get install chromium)")
    html, png = os.path.abspath(html), os.path.abspath(png)
    with tempfile.TemporaryDirectory() as profile:
        cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader",
               "--enable-unsafe-swiftshader", "--allow-file-access-from-files",
               "--disable-background-networking", "--disable-component-update", "--disable-sync",
               "--no-first-run", f"--user-data-dir={profile}", f"--window-size={width},{height}",
               f"--virtual-time-budget={budget_ms}", f"--screenshot={png}", f"file://{html}"]
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if done.returncode != 0 or not os.path.exists(png):
        raise RuntimeError(f"screenshot: {browser} failed ({done.returncode}): {done.stderr[-300:]}")
    return png


# --- static pictures of stored states -----------------------------------------------------------

def _section_points(state, nx: int, nz: int, x_max: float, z_max: float):
    """Reference points of the section through the pillar centre: the meridian plane
    (axisymmetric) or the mirror plane y = 0 of a 3D cell, 0 <= x <= x_max, 0 <= z <= z_max."""
    import numpy as np

    top = max(v.point[-1] for v in state.mesh.vertices)
    xs = np.linspace(0.0, x_max, nx)
    zs = np.linspace(0.0, min(top, z_max), nz)
    X, Z = np.meshgrid(xs, zs)
    return X, Z


def _evaluate(state, cf, X, Z, ncomp: int):
    import numpy as np

    mesh = state.mesh
    if state.axisymmetric:
        pts = mesh(X.ravel(), Z.ravel())
    else:
        pts = mesh(X.ravel(), np.full(X.size, 1e-9), Z.ravel())
    values = np.array(cf(pts)).reshape(X.size, -1)[:, :ncomp]
    return values.reshape(*X.shape, ncomp)


def plot_section(state, path: str | os.PathLike, window: float | None = None,
                 n: int = 120, title: str | None = None) -> str:
    """Fig. 10-style picture: the deformed section through the pillar centre, coloured by
    sigma_zz (MPa), within ``window`` mm of the pillar axis (default: 3 pillar radii, or the
    cell), drawn on the deformed coordinates (mm)."""
    import numpy as np

    plt = _figure_module()
    xmax = max(v.point[0] for v in state.mesh.vertices)
    window = min(window or xmax, xmax)
    X, Z = _section_points(state, n, n, window * (1 - 1e-9), 1.5 * window)
    dim = 2 if state.axisymmetric else 3
    u = _evaluate(state, state.displacement, X, Z, dim)
    s = _evaluate(state, state.pull_stress, X, Z, 1)[..., 0]
    xd, zd = X + u[..., 0], Z + u[..., -1]
    fig, ax = plt.subplots(figsize=(6.4, 4.8), constrained_layout=True)
    lo, hi = np.nanpercentile(s, [2, 98])
    mesh_plot = ax.pcolormesh(xd, zd, s, shading="gouraud", cmap="coolwarm",
                              vmin=min(lo, -abs(hi)), vmax=max(hi, abs(lo)))
    ax.plot(xd[0], zd[0], "k-", lw=1.0)  # the substrate's bottom face (the interface)
    fig.colorbar(mesh_plot, ax=ax, label="Cauchy stress sigma_zz (MPa)")
    ax.set_aspect("equal")
    ax.set_xlabel("r (mm)" if state.axisymmetric else "x (mm), section y = 0")
    ax.set_ylabel("z (mm)")
    ax.set_title(title or f"step {state.snapshot.step}, d = {state.snapshot.displacement:.4g} mm")
    path = os.fspath(path)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return path


def plot_interface(history, which: int | str = "peak", path: str | os.PathLike = "interface.png") -> str:
    """The interface at a snapshot: gap g (mm) and damage (0 intact .. 1 separated) of every
    interface quadrature point, over the reference bottom face (3D: a map; axisymmetric:
    against r)."""
    import numpy as np

    plt = _figure_module()
    data = history.interface(which)
    info = history.find_snapshot(which)
    if "r" in data:
        fig, (a, b) = plt.subplots(2, 1, figsize=(6.4, 5.2), sharex=True, constrained_layout=True)
        order = np.argsort(data["r"])
        a.plot(data["r"][order], data["gap"][order] * 1e3, ".", ms=3)
        a.set_ylabel("gap g (um)")
        b.plot(data["r"][order], data["damage"][order], ".", ms=3, color="C3")
        b.set_ylabel("damage")
        b.set_xlabel("r (mm)")
    else:
        fig, (a, b) = plt.subplots(1, 2, figsize=(9.6, 4.2), constrained_layout=True)
        for ax, key, label, cmap in ((a, "gap", "gap g (um)", "viridis"),
                                     (b, "damage", "damage", "magma_r")):
            scale = 1e3 if key == "gap" else 1.0
            sc = ax.scatter(data["x"], data["y"], c=data[key] * scale, s=6, cmap=cmap)
            fig.colorbar(sc, ax=ax, label=label)
            ax.set_aspect("equal")
            ax.set_xlabel("x (mm)")
            ax.set_ylabel("y (mm)")
    fig.suptitle(f"interface at step {info.step} (d = {info.displacement:.4g} mm)")
    path = os.fspath(path)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return path
