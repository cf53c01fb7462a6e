"""Figures written to files.

Figures are made with :class:`matplotlib.figure.Figure` directly, never through
``pyplot``: library code chooses no backend and opens no window, so importing
this module leaves a notebook's backend alone.
"""

from __future__ import annotations

import json
import textwrap
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from coupling.analysis.figure_style import (
    figure_legend,
    footnote,
    label_outer,
    legend_below,
    letter_panels,
    scene_label,
    scene_name,
    setting_text,
    spread_note,
    variable_label,
)
from coupling.atomic import atomic_output
from coupling.dem.scene import ENGINE_NAMES, tiers_name

#: Characters per line of a setting's label on a campaign figure (longer labels wrap).
LABEL_WIDTH = 45


def new_figure(figsize: tuple[float, float], rows: int = 1, cols: int = 1, **subplots: Any) -> tuple[Figure, Any]:
    """A figure with constrained layout and its axes (``Figure.subplots`` with ``subplots`` options).

    Parameters
    ----------
    figsize : tuple of float
        The figure's (width, height), in inches.
    rows, cols : int
        The grid of panels.
    **subplots : Any
        Further keyword arguments of :meth:`matplotlib.figure.Figure.subplots` (``squeeze``, ``sharex``, ...).

    Returns
    -------
    tuple of (matplotlib.figure.Figure, Any)
        The figure and what ``Figure.subplots`` returns (one axes, or an array of them).
    """
    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.subplots(rows, cols, **subplots)


def save(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Write a figure (format from the suffix), atomically; return its path.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : str or pathlib.Path
        The file written; its suffix chooses the format.
    dpi : int
        The resolution, in dots per inch.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path = Path(path)
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=dpi)
    return path


def colours(name: str, values: np.ndarray) -> np.ndarray:
    """Colours of a named colormap for ``values``, scaled to their range.

    Parameters
    ----------
    name : str
        A matplotlib colormap's name.
    values : numpy.ndarray
        The values coloured; the lowest gets the map's first colour, the highest its last.

    Returns
    -------
    numpy.ndarray
        One RGBA row per value.
    """
    values = np.asarray(values, dtype=float)
    span = max(float(np.ptp(values)), 1e-9) if values.size else 1.0
    return matplotlib.colormaps[name]((values - values.min()) / span)


#: How the peak and residual forces measured (by the DEM, or the depth-averaged tier) and of the model are drawn:
#: (measure, marker, colour, label); ``{measured}`` is the tier that measured (:func:`measure_errorbars`).
MEASURE_STYLES = (
    ("dem_peak", "o", "0.3", "{measured} peak"),
    ("model_peak", "x", "C3", "model peak"),
    ("dem_residual", "s", "0.3", "{measured} residual"),
    ("model_residual", "+", "C3", "model residual"),
)


def band(ax, t, mean, std, colour, width, label):
    """A mean line with a band of one standard deviation (over packings) where there is one.

    Samples without a mean are left out, so that the line joins the samples it has: a campaign of cases on
    different grids (the two tiers) holds each case on the union of their times, NaN at the others'.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The panel drawn on.
    t : array_like
        The sample times, in s.
    mean : array_like
        The mean over packings at each time (NaN: no sample).
    std : array_like or float
        The standard deviation over packings, broadcast to ``mean``'s shape (NaN: no band there).
    colour : str
        A matplotlib colour, of the line and its band.
    width : float
        The line width, in points.
    label : str
        The line's legend label.
    """
    t, mean = np.asarray(t, dtype=float), np.asarray(mean, dtype=float)
    std = np.broadcast_to(np.asarray(std, dtype=float), mean.shape)
    keep = np.isfinite(mean)
    t, mean, std = t[keep], mean[keep], std[keep]
    ax.plot(t, mean, color=colour, lw=width, label=label)
    if bool(np.isfinite(std).any()):
        ax.fill_between(t, mean - std, mean + std, color=colour, alpha=0.25, lw=0)


@dataclass(frozen=True)
class Curve:
    """One time series of a history panel: its mean over packings, their sd (NaN: no band), how it is drawn."""

    time: Any
    mean: Any
    sd: Any
    colour: str
    width: float
    label: str


#: How the DEM's history is drawn beside the model's.
DEM_COLOUR, MODEL_COLOUR = "0.35", "C3"
#: The measured force of each tier (the depth-averaged tier's apart from the DEM's grey).
MEASURED_COLOURS = {"dem": DEM_COLOUR, "depth_averaged": "C0"}


def history_figure(panels: Sequence[tuple[str, Sequence[Curve]]], ylabel: str, note: str, title: str = "") -> Figure:
    """Time series against time, one panel per setting, sharing both axes, lettered, one legend under them.

    This is the one "DEM against the model" history figure of the package
    (the campaign's forces, the study's figures 4 and 6, the notebook's).

    Parameters
    ----------
    panels : sequence of (str, sequence of Curve)
        Each panel's title and its curves.
    ylabel : str
        The quantity drawn (the label of the left panels).
    note : str
        The footnote: what the bands are (:func:`coupling.analysis.figure_style.spread_note`).
    title : str
        The figure's title.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not written).
    """
    n = len(panels)
    cols = min(n, 4)
    rows = -(-n // cols)
    fig, axes = new_figure((3.8 * cols, 3.0 * rows + 1.0), rows, cols, squeeze=False, sharex=True, sharey=True)
    for ax, (name, curves) in zip(axes.flat, panels):
        for c in curves:
            band(ax, c.time, c.mean, c.sd, c.colour, c.width, c.label)
        ax.set_title(textwrap.fill(name, LABEL_WIDTH), fontsize="medium")
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    label_outer(axes, "time since release (s)", ylabel)
    letter_panels(axes.flat)
    figure_legend(fig, axes.flat)
    footnote(fig, note)
    if title:
        fig.suptitle(title, fontsize="medium")
    return fig


def measure_errorbars(
    ax,
    x,
    mean: Callable[[str], Any],
    sd: Callable[[str], Any],
    line: str = "",
    measured: str = "DEM",
    **style,
) -> None:
    """Peak and residual forces measured and of the model against ``x``, with error bars of their packing spread.

    ``mean(name)`` and ``sd(name)`` give the values of a measure of
    :data:`MEASURE_STYLES`; ``line`` is appended to each marker (``"-"``
    joins the points); ``measured`` names the tier that measured the ``dem_*``
    measures (:func:`coupling.dem.scene.tiers_name`).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The panel drawn on.
    x : array_like
        The abscissa of the points (one per setting).
    mean : callable
        The measure's name -> its values at ``x``.
    sd : callable
        The measure's name -> the half-lengths of its error bars (sd over packings) at ``x``.
    line : str
        Appended to each marker's format string.
    measured : str
        The tier named in the labels of the measured forces.
    **style
        Further keyword arguments of :meth:`matplotlib.axes.Axes.errorbar`.
    """
    for name, marker, colour, label in MEASURE_STYLES:
        text = label.format(measured=measured)
        ax.errorbar(
            x, mean(name), yerr=sd(name), fmt=marker + line, color=colour, mfc="none", capsize=3, label=text, **style
        )


def value_text(value: Any) -> str:
    """A swept value as a label: numbers in ``g`` format, anything else (a shape, a law, a flag) as it is."""
    return f"{value:g}" if isinstance(value, (int, float, np.number)) and not isinstance(value, bool) else str(value)


def swept_coordinates(ds: xr.Dataset) -> list[str]:
    """The coordinates of a campaign Dataset that are swept scene parameters (one value per setting).

    The one record of them is the Dataset's ``swept_coordinates`` attribute
    (written by :func:`coupling.campaign.assemble.assemble`); a time axis such
    as ``thermo_time`` is never one.
    """
    names = json.loads(ds.attrs.get("swept_coordinates", "[]"))
    return [n for n in names if n in ds.coords and ds[n].dims == ("case",)]


def case_label(ds: xr.Dataset, i: int) -> str:
    """What distinguishes setting ``i`` of a campaign Dataset: its swept values, or its slope and width.

    The packing count follows when there is more than one packing.

    Parameters
    ----------
    ds : xarray.Dataset
        A campaign Dataset, with a ``case`` dimension (and a ``scene`` variable where nothing is swept).
    i : int
        The setting's position along ``case``.

    Returns
    -------
    str
        The swept values as words (:func:`coupling.analysis.figure_style.setting_text`), comma-separated.
    """
    parts = [setting_text(n, ds[n].values[i]) for n in swept_coordinates(ds)]
    if not parts:  # nothing swept: say what the one setting is
        scene = json.loads(str(np.ravel(ds["scene"].isel(case=i).values)[0]))
        g = scene["geometry"]
        parts = [setting_text("slope_deg", g["slope_deg"]) + ", " + setting_text("geometry.width", g["width"])]
    count = int(ds["count"].isel(case=i)) if "count" in ds else 1
    return ", ".join(parts) + (f" ({count} packings)" if count > 1 else "")


def model_label(ds: xr.Dataset) -> str:
    """The shock model's settings as a legend label: its window and where mu_dz comes from."""
    conversion = json.loads(ds.attrs.get("conversion", "{}"))
    model = json.loads(ds.attrs.get("model_settings", "{}"))
    window = f"{conversion['window']:g} $d_{{50}}$ window" if "window" in conversion else "window ?"
    source = {"bed": "bed friction", "residual": "fit to DEM residual"}.get(model.get("mu_dz", ""), "?")
    return f"shock model ({window}, $\\mu_{{dz}}$: {source})"


def campaign_title(ds: xr.Dataset) -> str:
    """The campaign, what it sweeps and how many packings each setting has."""
    swept = [scene_name(k) for k in json.loads(ds.attrs.get("swept", "[]"))]
    settings, packings = ds.sizes["case"], ds.sizes.get("packing", 1)
    return (
        f"campaign {ds.attrs.get('campaign', '?')}: {settings} setting{'s' if settings > 1 else ''}"
        f"{' sweeping ' + ', '.join(swept) if swept else ''}, {packings} packing{'s' if packings > 1 else ''} each"
    )


def setting_engines(ds: xr.Dataset) -> list[str]:
    """The tier (``numerics.engine``) of each setting of a campaign Dataset.

    Its coordinate ``engine``; in a campaign file written before it had one,
    each setting's scene says it (DEM by default).
    """
    if "engine" in ds.coords and ds["engine"].dims == ("case",):
        return [str(e) for e in ds["engine"].values]
    out = []
    for i in range(ds.sizes["case"]):
        texts = [t for t in np.ravel(ds["scene"].isel(case=i).values) if isinstance(t, str) and t]
        out.append(json.loads(texts[0]).get("numerics", {}).get("engine", "dem"))
    return out


def packing_counts(ds: xr.Dataset) -> np.ndarray:
    """How many packings of each setting of a campaign Dataset finished."""
    return ds["count"].values if "count" in ds else np.ones(ds.sizes["case"])


def campaign_forces_figure(ds: xr.Dataset) -> Figure:
    """Wall force against time, measured against the shock model, one panel per setting (mean and sd band).

    The measured force is labelled by the setting's tier (:func:`setting_engines`): "DEM" or "depth-averaged tier".
    """
    panels = []
    for i, engine in enumerate(setting_engines(ds)):
        one = ds.isel(case=i)
        curves = (
            Curve(
                one.force_time,
                one.force_wall_mean,
                one.force_wall_std,
                MEASURED_COLOURS[engine],
                0.8,
                ENGINE_NAMES[engine],
            ),
            Curve(one.time, one.model_force_wall_mean, one.model_force_wall_std, MODEL_COLOUR, 1.6, model_label(ds)),
        )
        panels.append((case_label(ds, i), curves))
    note = spread_note(packing_counts(ds), "bands")
    return history_figure(panels, variable_label("force_wall", model=True), note, campaign_title(ds))


def numeric_sweep(ds: xr.Dataset) -> str | None:
    """The one swept coordinate of a campaign Dataset when it is its only one and numeric, else None."""
    names = swept_coordinates(ds)
    if len(names) == 1 and np.issubdtype(ds[names[0]].dtype, np.number):
        return names[0]
    return None


def campaign_peaks_figure(ds: xr.Dataset) -> Figure:
    """Peak and residual force measured (by each setting's tier) and of the model per setting, with their spread.

    A sweep of one numeric parameter is drawn against its values (a numeric
    axis named by the parameter); any other sweep has one tick per setting.
    """
    n = ds.sizes["case"]
    numeric = numeric_sweep(ds)
    labels = [textwrap.fill(case_label(ds, i), LABEL_WIDTH) for i in range(n)]
    steep = n > 6 and numeric is None  # many settings: wider, with the labels upright enough to fit
    longest = max((len(line) for label in labels for line in label.splitlines()), default=0)
    lines = max((label.count("\n") + 1 for label in labels), default=1) if numeric is None else 1
    size = (max(6.0, 0.6 * n + 2.0), 4.8 + (0.07 * longest if steep else 0.0) + 0.2 * lines)
    fig, ax = new_figure(size)
    x = ds[numeric].values if numeric is not None else np.arange(n)
    measured = tiers_name(setting_engines(ds))
    measure_errorbars(ax, x, lambda m: ds[f"{m}_mean"], lambda m: ds[f"{m}_std"].fillna(0.0), measured=measured, ms=8)
    if numeric is not None:
        ax.set_xlabel(scene_label(numeric))
    else:
        ax.set_xticks(x, labels, rotation=70 if steep else 20, ha="right", fontsize="small")
    ax.set_ylabel("force (N)")
    ax.set_title(f"{campaign_title(ds)}\nmodel: {model_label(ds).removeprefix('shock model ')}", fontsize="small")
    legend_below(ax, ncol=4)
    footnote(fig, spread_note(packing_counts(ds), "bars"))
    return fig


def plot_campaign(ds: xr.Dataset, forces: str | Path, peaks: str | Path) -> list[Path]:
    """Write the two figures of a campaign Dataset: forces against time, and peaks per setting.

    With several packings a setting shows the mean and a band (or bar) of one
    standard deviation over the packings, for the DEM and for the model fed
    with each packing's own incoming flow.  The title names the campaign, what
    it sweeps and its packings; each panel names its setting; the legend names
    the model's settings.

    Parameters
    ----------
    ds : xarray.Dataset
        A campaign Dataset (:func:`coupling.campaign.assemble.assemble`).
    forces, peaks : str or Path
        The image files to write (format from the suffix).

    Returns
    -------
    list of Path
        The figure files.
    """
    return [save(campaign_forces_figure(ds), forces), save(campaign_peaks_figure(ds), peaks)]
