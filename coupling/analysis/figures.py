"""Figures written to files (matplotlib, no screen needed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402


def plot_model_sweep(ds: xr.Dataset, path: str | Path) -> None:
    """Wall force against time per slope, and peak and residual force against slope.

    Parameters
    ----------
    ds : xarray.Dataset
        Result of :func:`coupling.analysis.model_sweep.evaluate`.
    path : str or Path
        Image file to write (format from the suffix).
    """
    fig, (ax_t, ax_s) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    slopes = ds.slope_deg.values
    colours = plt.cm.viridis_r((slopes - slopes.min()) / max(float(np.ptp(slopes)), 1e-9))
    for colour, slope in zip(colours, ds.slope_deg.values):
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
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _case_label(ds: xr.Dataset, i: int) -> str:
    import json

    swept = json.loads(ds.attrs.get("swept", "[]"))
    names = [n.rsplit(".", 1)[-1] for n in swept]
    parts = [f"{n} = {ds[n].values[i]:g}" for n in names if n in ds.coords and np.ndim(ds[n].values) == 1]
    return ", ".join(parts) or str(ds.case_id.values[i])


def band(ax, t, mean, std, colour, width, label):
    """A mean line with a band of one standard deviation (over packings) where there is one."""
    ax.plot(t, mean, color=colour, lw=width, label=label)
    if bool(np.isfinite(std).any()):
        ax.fill_between(t, mean - std, mean + std, color=colour, alpha=0.25, lw=0)


def plot_campaign(ds: xr.Dataset, directory: str | Path) -> list[Path]:
    """Wall force against time, DEM against the shock model, one panel per case; and peaks per case.

    With several packings a case shows the mean and a band of one standard
    deviation over the packings, for the DEM and for the model fed with each
    packing's own incoming flow.

    Parameters
    ----------
    ds : xarray.Dataset
        A campaign Dataset (:func:`coupling.campaign.assemble.assemble`).
    directory : str or Path
        Where the PNG files are written.

    Returns
    -------
    list of Path
        The figure files.
    """
    from coupling.atomic import atomic_output

    directory = Path(directory)
    n = ds.sizes["case"]
    cols = min(n, 4)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False, sharey=True,
                             constrained_layout=True)  # fmt: skip
    for i, ax in enumerate(axes.flat):
        if i >= n:
            ax.set_visible(False)
            continue
        one = ds.isel(case=i)
        band(ax, one.force_time, one.force_wall_mean, one.force_wall_std, "0.4", 0.8, "DEM")
        band(ax, one.time, one.model_force_wall_mean, one.model_force_wall_std, "C3", 1.6, "shock model (DEM inflow)")
        ax.set_title(_case_label(ds, i), fontsize="medium")
        ax.set_xlabel("time since release (s)")
        if i % cols == 0:
            ax.set_ylabel("wall force (N)")
    axes.flat[0].legend(fontsize="small")
    forces = directory / "campaign_forces.png"
    with atomic_output(forces) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    x = np.arange(n)
    for name, marker, colour, label in (("dem_peak", "o", "0.3", "DEM peak"), ("model_peak", "x", "C3", "model peak"),
                                        ("dem_residual", "s", "0.3", "DEM residual"),
                                        ("model_residual", "+", "C3", "model residual")):  # fmt: skip
        ax.errorbar(x, ds[f"{name}_mean"], yerr=ds[f"{name}_std"].fillna(0.0), fmt=marker, color=colour,
                    mfc="none", ms=8, capsize=3, label=label)  # fmt: skip
    ax.set_xticks(x, [_case_label(ds, i) for i in range(n)], rotation=20, ha="right", fontsize="small")
    ax.set_ylabel("force (N)")
    ax.legend(fontsize="small")
    peaks = directory / "campaign_peaks.png"
    with atomic_output(peaks) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return [forces, peaks]
