"""Figures written to files.

Figures are made with :class:`matplotlib.figure.Figure` directly, never through
``pyplot``: library code chooses no backend and opens no window, so importing
this module leaves a notebook's backend alone.
"""

from __future__ import annotations

import json
import textwrap
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from coupling.atomic import atomic_output

#: Characters per line of a setting's label on a campaign figure (longer labels wrap).
LABEL_WIDTH = 45


def new_figure(figsize: tuple[float, float], rows: int = 1, cols: int = 1, **subplots: Any) -> tuple[Figure, Any]:
    """A figure with constrained layout and its axes (``Figure.subplots`` with ``subplots`` options)."""
    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.subplots(rows, cols, **subplots)


def save(fig: Figure, path: str | Path, dpi: int = 110) -> Path:
    """Write a figure (format from the suffix), atomically; return its path."""
    path = Path(path)
    with atomic_output(path) as tmp:
        fig.savefig(tmp, dpi=dpi)
    return path


def colours(name: str, values: np.ndarray) -> np.ndarray:
    """Colours of a named colormap for ``values``, scaled to their range."""
    values = np.asarray(values, dtype=float)
    span = max(float(np.ptp(values)), 1e-9) if values.size else 1.0
    return matplotlib.colormaps[name]((values - values.min()) / span)


#: How the peak and residual forces of the DEM and of the model are drawn: (measure, marker, colour, label).
MEASURE_STYLES = (
    ("dem_peak", "o", "0.3", "DEM peak"),
    ("model_peak", "x", "C3", "model peak"),
    ("dem_residual", "s", "0.3", "DEM residual"),
    ("model_residual", "+", "C3", "model residual"),
)


def measure_errorbars(ax, x, mean: Callable[[str], Any], sd: Callable[[str], Any], line: str = "", **style) -> None:
    """Peak and residual forces of DEM and model against ``x``, with error bars of their spread over packings.

    ``mean(name)`` and ``sd(name)`` give the values of a measure of
    :data:`MEASURE_STYLES`; ``line`` is appended to each marker (``"-"``
    joins the points).
    """
    for name, marker, colour, label in MEASURE_STYLES:
        ax.errorbar(
            x, mean(name), yerr=sd(name), fmt=marker + line, color=colour, mfc="none", capsize=3, label=label, **style
        )


def band(ax, t, mean, std, colour, width, label):
    """A mean line with a band of one standard deviation (over packings) where there is one."""
    ax.plot(t, mean, color=colour, lw=width, label=label)
    if bool(np.isfinite(std).any()):
        ax.fill_between(t, mean - std, mean + std, color=colour, alpha=0.25, lw=0)


def plot_model_sweep(ds: xr.Dataset, path: str | Path) -> Path:
    """Wall force against time per slope, and peak and residual force against slope.

    Parameters
    ----------
    ds : xarray.Dataset
        Result of :func:`coupling.analysis.model_sweep.evaluate`.
    path : str or Path
        Image file to write (format from the suffix).

    Returns
    -------
    Path
        The file written.
    """
    fig, (ax_t, ax_s) = new_figure((11, 4.2), 1, 2)
    for colour, slope in zip(colours("viridis_r", ds.slope_deg.values), ds.slope_deg.values):
        one = ds.sel(slope_deg=slope)
        ax_t.plot(one.time, one.force_wall, color=colour, label=f"{slope:g}°")
    ax_t.set(xlabel="time since arrival (s)", ylabel="wall force F (N)", title="shock model: wall force")
    ax_t.legend(title="slope", fontsize="small")
    ax_s.plot(ds.slope_deg, ds.force_peak, "o-", label="model: peak")
    ax_s.plot(ds.slope_deg, ds.force_residual, "s-", label="model: residual")
    ax_s.plot(ds.slope_deg, ds.force_hydrostatic.max("time"), "--", label="hydrostatic, peak of $h_1$")
    ax_s.plot(ds.slope_deg, ds.force_hydrodynamic.max("time"), ":", label="hydrodynamic, peak")
    ax_s.set(xlabel="slope (degrees)", ylabel="force (N)", title="peak and residual force")
    ax_s.legend(fontsize="small")
    return save(fig, path, dpi=120)


def value_text(value: Any) -> str:
    """A swept value as a label: numbers in ``g`` format, anything else (a shape, a law, a flag) as it is."""
    return f"{value:g}" if isinstance(value, (int, float, np.number)) and not isinstance(value, bool) else str(value)


def case_label(ds: xr.Dataset, i: int) -> str:
    """What distinguishes setting ``i`` of a campaign Dataset: its swept values, or its slope and width.

    The packing count follows when there is more than one packing.
    """
    names = json.loads(ds.attrs.get("swept_coordinates", "[]"))
    parts = [f"{n} = {value_text(ds[n].values[i])}" for n in names if n in ds.coords and ds[n].dims == ("case",)]
    if not parts:  # nothing swept: say what the one setting is
        scene = json.loads(str(np.ravel(ds["scene"].isel(case=i).values)[0]))
        g = scene["geometry"]
        parts = [f"slope {g['slope_deg']:g}°, width {g['width']:g} m"]
    count = int(ds["count"].isel(case=i)) if "count" in ds else 1
    return ", ".join(parts) + (f" ({count} packings)" if count > 1 else "")


def model_label(ds: xr.Dataset) -> str:
    """The shock model's settings as a legend label: its window and where mu_dz comes from."""
    conversion = json.loads(ds.attrs.get("conversion", "{}"))
    model = json.loads(ds.attrs.get("model_settings", "{}"))
    window = f"{conversion['window']:g} d50 window" if "window" in conversion else "window ?"
    source = {"bed": "bed friction", "residual": "fit to DEM residual"}.get(model.get("mu_dz", ""), "?")
    return f"shock model ({window}, mu_dz: {source})"


def campaign_title(ds: xr.Dataset) -> str:
    """The campaign, what it sweeps and how many packings each setting has."""
    swept = json.loads(ds.attrs.get("swept", "[]"))
    return (
        f"campaign {ds.attrs.get('campaign', '?')}: {ds.sizes['case']} setting(s)"
        f"{' sweeping ' + ', '.join(swept) if swept else ''}, {ds.sizes.get('packing', 1)} packing(s) each"
    )


def campaign_forces_figure(ds: xr.Dataset) -> Figure:
    """Wall force against time, DEM against the shock model, one panel per setting (mean and sd band)."""
    n = ds.sizes["case"]
    cols = min(n, 4)
    rows = -(-n // cols)
    fig, axes = new_figure((4.2 * cols, 3.2 * rows + 0.4), rows, cols, squeeze=False, sharey=True)
    for i, ax in enumerate(axes.flat):
        if i >= n:
            ax.set_visible(False)
            continue
        one = ds.isel(case=i)
        band(ax, one.force_time, one.force_wall_mean, one.force_wall_std, "0.4", 0.8, "DEM")
        band(ax, one.time, one.model_force_wall_mean, one.model_force_wall_std, "C3", 1.6, model_label(ds))
        ax.set_title(textwrap.fill(case_label(ds, i), LABEL_WIDTH), fontsize="medium")
        ax.set_xlabel("time since release (s)")
        if i % cols == 0:
            ax.set_ylabel("wall force (N)")
    axes.flat[0].legend(fontsize="small")
    fig.suptitle(campaign_title(ds), fontsize="medium")
    return fig


def campaign_peaks_figure(ds: xr.Dataset) -> Figure:
    """Peak and residual force of DEM and model per setting, with their spread over packings."""
    n = ds.sizes["case"]
    labels = [textwrap.fill(case_label(ds, i), LABEL_WIDTH) for i in range(n)]
    steep = n > 6  # many settings: wider, with the labels upright enough to fit
    longest = max((len(line) for label in labels for line in label.splitlines()), default=0)
    lines = max((label.count("\n") + 1 for label in labels), default=1)
    size = (max(6.0, 0.6 * n + 2.0), 4.4 + (0.07 * longest if steep else 0.0) + 0.2 * lines)
    fig, ax = new_figure(size)
    x = np.arange(n)
    measure_errorbars(ax, x, lambda m: ds[f"{m}_mean"], lambda m: ds[f"{m}_std"].fillna(0.0), ms=8)
    ax.set_xticks(x, labels, rotation=70 if steep else 20, ha="right", fontsize="small")
    ax.set_ylabel("force (N, mean and sd over packings)")
    ax.set_title(f"{campaign_title(ds)}\nmodel: {model_label(ds).removeprefix('shock model ')}", fontsize="small")
    ax.legend(fontsize="small")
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
