"""One self-contained, offline HTML page of a design map (plotly, its JavaScript inlined).

A design map is a set of axisymmetric pull-off runs over tissue x pillar radius r x aspect
ratio h/r x gap s/r. The page shows, for the tissue picked with a slider:

* maps of the pull-off stress (kPa) over (s/r, h/r), one panel per pillar radius (up to five,
  spread over the radii when there are more), on one colour scale per tissue; runs that failed
  or stopped before separation (``ok`` false) carry grey crosses ("run failed / stopped early"),
  so the failure region shows instead of a hole; under the cross, the colour of the force it
  reached where that is a lower bound of the pull-off (``pull_off_lower_bound``);
* the Pareto front of pull-off stress against the peak principal stretch in the tissue at the
  peak pull-off: every run that reached separation as a faint marker, the non-dominated ones
  (most adhesion for least stretch) joined by a line, the paper's Table 2 designs labelled;
* on hover, each run's figures: geometry, pull-off stress, work of separation, stretch and
  von Mises stress at the preload and the peak, contact and backing fractions, mesh accuracy,
  status and how the run ended.

``write_page(points, path)`` writes the file; the figure's ``<div>`` has the id ``design-map``.
"""

from __future__ import annotations

import math
import numbers
import os

import plotly.graph_objects as go
from plotly.subplots import make_subplots

DIV_ID = "design-map"
MAX_RADII = 5
FAILED_LABEL = "run failed / stopped early"  # coloured below where its pull-off is known
COLORSCALE = "Viridis"

# hover lines: label, key of the point, format (None: text as is)
HOVER_FIELDS = [
    ("tissue", "tissue", None),
    ("E (MPa)", "E", ".4g"),
    ("r (mm)", "r", ".4g"),
    ("h/r", "h_over_r", ".4g"),
    ("s/r", "s_over_r", ".4g"),
    ("pull-off stress (kPa)", "pull_off_kpa", ".4g"),
    ("pull-off stress / E", "pull_off_stress_over_E", ".3g"),
    ("work of separation (N/mm)", "work_of_separation", ".3g"),
    ("stretch at preload", "stretch_preload", ".4g"),
    ("stretch at peak", "stretch_peak", ".4g"),
    ("von Mises at preload (MPa)", "mises_preload", ".3g"),
    ("von Mises at peak (MPa)", "mises_peak", ".3g"),
    ("contact fraction", "contact_fraction", ".3f"),
    ("backing fraction", "backing_fraction", ".3f"),
    ("accuracy", "accuracy", None),
    ("status", "status", None),
    ("reason", "reason", None),
]
HOVERTEMPLATE = "<br>".join(f"{label}: %{{customdata[{i}]}}"
                            for i, (label, _, _) in enumerate(HOVER_FIELDS)) + "<extra></extra>"


def pareto_front(xs, ys) -> list[int]:
    """Indices of the non-dominated points when minimising x and maximising y, by increasing x.

    A point is dominated when another has x <= and y >= with one of them strict; of exact
    duplicates one is kept. Points with a missing (None or non-finite) x or y are left out.
    """
    usable = [i for i, (x, y) in enumerate(zip(xs, ys)) if _finite(x) and _finite(y)]
    usable.sort(key=lambda i: (xs[i], -ys[i]))
    front, best = [], -math.inf
    for i in usable:
        if ys[i] > best:
            front.append(i)
            best = ys[i]
    return front


def write_page(points: list[dict], path, *, title: str = "ngrve design map",
               table2: list[dict] | None = None) -> str:
    """Write one self-contained HTML file (plotly's JS inlined: include_plotlyjs=True, no
    <script src=...>, no CDN, works with no network) and return its path."""
    fig = build_figure(points, title=title, table2=table2)
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fig.write_html(path, include_plotlyjs=True, include_mathjax=False, full_html=True,
                   div_id=DIV_ID, config={"responsive": True, "displaylogo": False})
    return path


def build_figure(points: list[dict], *, title: str = "ngrve design map",
                 table2: list[dict] | None = None) -> go.Figure:
    """The plotly figure of the page: map panels on top, the Pareto panel below, a tissue slider."""
    points = [dict(p, pull_off_kpa=_kpa(p.get("pull_off_stress"))) for p in points]
    tissues = list(dict.fromkeys(p["tissue"] for p in points))
    radii = _pick_radii(sorted({p["r"] for p in points}))
    ncols = max(len(radii), 1)

    fig = make_subplots(
        rows=2, cols=ncols, row_heights=[0.45, 0.55], vertical_spacing=0.14,
        horizontal_spacing=0.05 if ncols > 1 else 0.2,
        specs=[[{} for _ in range(ncols)], [{"colspan": ncols}] + [None] * (ncols - 1)],
        subplot_titles=[f"r = {r:g} mm" for r in radii] + ["Pareto front: adhesion against tissue stretch"])
    owner = []  # the tissue of each trace, for the slider's visibility masks

    def add(trace, row, col, tissue):
        trace.visible = tissue == tissues[0]
        fig.add_trace(trace, row=row, col=col)
        owner.append(tissue)

    size = _marker_size(points)
    map_domain = fig.layout.yaxis.domain  # the top row's vertical extent, for the colour bars
    for tissue in tissues:
        mine = [p for p in points if p["tissue"] == tissue]
        good = [p for p in mine if _reached(p)]
        lo, hi = _range([p["pull_off_kpa"] for p in good])
        bar_shown, failed_shown = False, False
        for col, r in enumerate(radii, start=1):
            cell = [p for p in mine if math.isclose(p["r"], r, rel_tol=1e-9)]
            ok = [p for p in cell if _reached(p)]
            bad = [p for p in cell if _stopped(p) or not _reached(p)]
            show_bar = bool(ok) and not bar_shown
            bar_shown |= show_bar
            add(go.Scatter(
                x=[p["s_over_r"] for p in ok], y=[p["h_over_r"] for p in ok], mode="markers",
                name=f"{tissue}, r = {r:g} mm", showlegend=False,
                marker=dict(symbol="square", size=size, color=[p["pull_off_kpa"] for p in ok],
                            colorscale=COLORSCALE, cmin=lo, cmax=hi, showscale=show_bar,
                            line=dict(width=0.5, color="white"),
                            colorbar=dict(title=dict(text="pull-off<br>stress (kPa)"),
                                          y=sum(map_domain) / 2, len=map_domain[1] - map_domain[0],
                                          x=1.01)),
                customdata=[_hover(p) for p in ok], hovertemplate=HOVERTEMPLATE), 1, col, tissue)
            if bad:
                add(go.Scatter(
                    x=[p["s_over_r"] for p in bad], y=[p["h_over_r"] for p in bad], mode="markers",
                    name=FAILED_LABEL, legendgroup="failed", showlegend=not failed_shown,
                    marker=dict(symbol="x", size=max(size * 0.6, 6), color="rgba(120,120,120,0.85)",
                                line=dict(width=1, color="rgb(90,90,90)")),
                    customdata=[_hover(p) for p in bad], hovertemplate=HOVERTEMPLATE), 1, col, tissue)
                failed_shown = True
        _add_pareto(add, tissue, good, table2 or [])

    for col in range(1, ncols + 1):
        fig.update_xaxes(title_text="s/r (gap / radius)", **_grid_axis(p["s_over_r"] for p in points),
                         row=1, col=col)
        fig.update_yaxes(**_grid_axis(p["h_over_r"] for p in points), row=1, col=col)
    fig.update_yaxes(title_text="h/r (height / radius)", row=1, col=1)
    fig.update_xaxes(title_text="peak principal stretch in the tissue at pull-off", row=2, col=1)
    fig.update_yaxes(title_text="pull-off stress (kPa)", row=2, col=1)

    steps = []
    for tissue in tissues:
        mask = [t == tissue for t in owner]
        steps.append(dict(method="update", label=_tissue_label(tissue, points),
                          args=[{"visible": mask}, {"title.text": f"{title}: {_tissue_label(tissue, points)}"}]))
    fig.update_layout(
        title=dict(text=f"{title}: {_tissue_label(tissues[0], points)}" if tissues else title,
                   x=0.02, y=0.99, yref="container", yanchor="top"),
        template="plotly_white", height=950, margin=dict(t=160, b=90, l=70, r=40),
        legend=dict(orientation="h", x=0, y=-0.1, yanchor="top"),
        sliders=[dict(active=0, steps=steps, x=0.0, y=1.05, len=1.0, yanchor="bottom",
                      currentvalue=dict(prefix="tissue: "), pad=dict(t=0, b=10))] if steps else [])
    return fig


def _add_pareto(add, tissue, good, table2):
    """The Pareto panel of one tissue: all runs that separated, the front, the Table 2 designs."""
    pts = [p for p in good if p.get("ok") and _finite(p.get("stretch_peak"))]
    xs = [p["stretch_peak"] for p in pts]
    ys = [p["pull_off_kpa"] for p in pts]
    add(go.Scatter(x=xs, y=ys, mode="markers", name="runs that separated",
                   marker=dict(size=7, color="rgba(31,119,180,0.3)"),
                   customdata=[_hover(p) for p in pts], hovertemplate=HOVERTEMPLATE), 2, 1, tissue)
    front = [pts[i] for i in pareto_front(xs, ys)]
    add(go.Scatter(x=[p["stretch_peak"] for p in front], y=[p["pull_off_kpa"] for p in front],
                   mode="lines+markers", name="Pareto front (max adhesion, min stretch)",
                   line=dict(color="rgb(214,39,40)", width=2), marker=dict(size=8),
                   customdata=[_hover(p) for p in front], hovertemplate=HOVERTEMPLATE), 2, 1, tissue)
    marked, labels = [], []
    for design in table2:
        match = next((p for p in pts if all(math.isclose(p[k], design[k], rel_tol=1e-6)
                                            for k in ("r", "h_over_r", "s_over_r"))), None)
        if match is not None:
            marked.append(match)
            labels.append(str(design["label"]))
    add(go.Scatter(x=[p["stretch_peak"] for p in marked], y=[p["pull_off_kpa"] for p in marked],
                   mode="markers+text", name="Table 2 designs", text=labels, textposition="top center",
                   marker=dict(symbol="star", size=13, color="rgb(255,127,14)",
                               line=dict(width=1, color="black")),
                   customdata=[_hover(p) for p in marked], hovertemplate=HOVERTEMPLATE), 2, 1, tissue)


def _finite(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)


def _kpa(v):
    return v * 1e3 if _finite(v) else None


def _reached(p) -> bool:
    """The run has a pull-off stress to colour: it separated, or it stopped at an unstable
    detachment that began at its largest force (``pull_off_lower_bound``: a lower bound, under
    a grey cross)."""
    value = bool(p.get("ok")) or bool(p.get("pull_off_lower_bound"))
    return (value and p.get("status") in ("done", "skipped", "resumed")
            and p["pull_off_kpa"] is not None)


def _stopped(p) -> bool:
    """The run failed or stopped before separation: shaded by a grey cross."""
    return not (bool(p.get("ok")) and p.get("status") in ("done", "skipped", "resumed"))


def _range(values) -> tuple[float, float]:
    values = [v for v in values if _finite(v)]
    if not values:
        return 0.0, 1.0
    lo, hi = min(values), max(values)
    return (lo, hi) if hi > lo else (lo - 0.5 * abs(lo) - 1e-12, hi + 0.5 * abs(hi) + 1e-12)


def _pick_radii(radii: list[float]) -> list[float]:
    """All radii, or five spread evenly over them when there are more."""
    if len(radii) <= MAX_RADII:
        return radii
    return [radii[round(i * (len(radii) - 1) / (MAX_RADII - 1))] for i in range(MAX_RADII)]


def _grid_axis(values) -> dict:
    """A map axis with ticks at the grid's levels; logarithmic for positive levels spread over
    more than a factor of three (a geometric grid)."""
    levels = sorted({v for v in values if _finite(v)})
    log = bool(levels) and levels[0] > 0 and levels[-1] > 3 * levels[0]
    axis = dict(type="log" if log else "linear")
    if 0 < len(levels) <= 12:
        axis.update(tickvals=levels, ticktext=[f"{v:g}" for v in levels])
    return axis


def _marker_size(points) -> float:
    """Square markers about as large as a grid cell of the densest axis."""
    levels = max(len({p["s_over_r"] for p in points}), len({p["h_over_r"] for p in points}), 1)
    return max(8.0, min(30.0, 200.0 / levels))


def _tissue_label(tissue: str, points) -> str:
    E = next((p.get("E") for p in points if p["tissue"] == tissue), None)
    return f"{tissue} (E = {E:g} MPa)" if _finite(E) else tissue


def _hover(p) -> list[str]:
    """The hover lines' values of one point, formatted ("n/a" where a figure is missing)."""
    out = []
    for _, key, fmt in HOVER_FIELDS:
        v = p.get(key)
        if fmt is None:
            out.append("n/a" if v is None or v == "" else str(v))
        else:
            out.append(format(v, fmt) if _finite(v) else "n/a")
    return out
