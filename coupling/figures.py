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
        Result of :func:`coupling.model_sweep.evaluate`.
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
