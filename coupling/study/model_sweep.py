"""The shock model over a sweep of slopes, fed with a synthetic surge.

Reads a TOML config (``campaigns/model_slopes.toml`` is the example), evaluates
:func:`shockmodel.wall_force_history` for all slopes in one call and writes the
Dataset (netCDF4) and a figure of the wall force.
"""

from __future__ import annotations

import dataclasses
import json
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from coupling.analysis.measures import force_measures
from coupling.fields.cf import write_netcdf
from coupling.records import ConfigError, from_mapping, load_toml, param, to_mapping
from shockmodel import wall_force_history
from shockmodel.surge import incoming_surge
from shockmodel.variables import attrs_of

log = logging.getLogger(__name__)
#: The ``title`` of the sweep's ``model.nc``.
SWEEP_TITLE = "the depth-averaged shock model of a granular impact on a rigid wall over a sweep of slopes"
SWEEP_SOURCE = "shockmodel fed with the synthetic surge of shockmodel.surge (no DEM)"


@dataclass(frozen=True)
class Sweep:
    slope_deg: tuple[float, ...] = param(unit="degree", doc="chute inclinations of the sweep")


@dataclass(frozen=True)
class Surge:
    m_tot: float = param(unit="kg", doc="released mass")
    rho_p: float = param(unit="kg m-3", doc="particle density")
    width: float = param(unit="m", doc="chute width")
    phi1: float = param(unit="1", doc="incoming volume fraction")
    travel: float = param(unit="m", doc="slide from the release to the wall")
    mu_bed: float = param(unit="1", doc="Coulomb friction on the bed")
    rise_time: float = param(unit="s", doc="arrival to peak thickness")
    duration: float = param(unit="s", doc="simulated time after the arrival", low=0.0, low_open=True)
    samples: int = param(unit="1", doc="time samples", low=2, high=1_000_000)


@dataclass(frozen=True)
class Model:
    phi_dz: float = param(unit="1", doc="dead-zone volume fraction")
    mu_dz: float = param(unit="1", doc="dead-zone friction on the bed")
    c_dz: float = param(unit="1", doc="dead-zone area / (l_dz h_dz)")
    h_plus: float = param(unit="m", doc="run-up above the bore height")
    k_hydrostatic: float = param(1.0, unit="1", doc="hydrostatic design coefficient")
    c_hydrodynamic: float = param(1.0, unit="1", doc="hydrodynamic design coefficient")


@dataclass(frozen=True)
class ModelSweep:
    sweep: Sweep
    surge: Surge
    model: Model


def load_config(path: str | Path) -> dict[str, dict]:
    """Read and type-check a model-sweep config (ranges are checked by the shock model).

    Parameters
    ----------
    path : str or Path
        TOML file with the tables ``[sweep]``, ``[surge]`` and ``[model]``.

    Returns
    -------
    dict
        The tables, numbers as floats (``samples`` as int), defaults filled in.

    Raises
    ------
    ConfigError
        Invalid TOML, unknown or missing tables and keys, wrong types, an empty
        sweep; one line naming the file and the key.
    """
    path = Path(path)
    raw = load_toml(path, "model-sweep config")
    tables = [f.name for f in dataclasses.fields(ModelSweep)]
    for table in raw:
        if table not in tables:
            raise ConfigError(f"{path}: unknown table [{table}]; allowed: {', '.join(tables)}")
    try:
        config = to_mapping(from_mapping(ModelSweep, raw))
    except ConfigError as err:
        raise ConfigError(f"{path}: {err}") from None
    if not config["sweep"]["slope_deg"]:
        raise ConfigError(f"{path}: sweep.slope_deg is empty")
    return config


def evaluate(config: dict[str, dict]) -> xr.Dataset:
    """Evaluate the shock model over the sweep of a loaded config.

    Parameters
    ----------
    config : dict
        As returned by :func:`load_config`.

    Returns
    -------
    xarray.Dataset
        The model's time history with a ``slope_deg`` dimension, plus
        ``force_peak`` and ``force_residual`` (as
        :func:`coupling.analysis.measures.force_measures` defines them).
    """
    surge, model = dict(config["surge"]), config["model"]
    time = np.linspace(0.0, surge.pop("duration"), surge.pop("samples"))
    slopes = config["sweep"]["slope_deg"]
    axis = xr.Variable("slope_deg", np.asarray(slopes, dtype=float), attrs_of("slope_deg"))
    slope = xr.DataArray(axis, coords={"slope_deg": axis})
    incoming = incoming_surge(time, slope_deg=slope, **surge)
    ds = wall_force_history(
        incoming, slope_deg=slope, m_tot=surge["m_tot"], rho_p=surge["rho_p"], width=surge["width"], **model
    )
    measures = force_measures(ds.force_wall, dim="time")
    ds["force_peak"] = measures.peak
    ds["force_residual"] = measures.residual
    ds.attrs["config"] = json.dumps(config, sort_keys=True)
    return ds


def plot_model_sweep(ds: xr.Dataset, path: str | Path) -> Path:
    """Wall force against time per slope, and peak and residual force against slope.

    Parameters
    ----------
    ds : xarray.Dataset
        Result of :func:`evaluate`.
    path : str or Path
        Image file to write (format from the suffix).

    Returns
    -------
    Path
        The file written.
    """
    from coupling.analysis.figure_style import legend_below, letter_panels, scene_label, setting_text, variable_label
    from coupling.analysis.figures import colours, new_figure, save  # matplotlib only when the figure is made

    fig, (ax_t, ax_s) = new_figure((11, 4.6), 1, 2)
    for colour, slope in zip(colours("viridis_r", ds.slope_deg.values), ds.slope_deg.values):
        one = ds.sel(slope_deg=slope)
        ax_t.plot(one.time, one.force_wall, color=colour, label=setting_text("slope_deg", slope))
    ax_t.set(xlabel="time since arrival (s)", ylabel=variable_label("force_wall", model=True))
    ax_t.set_title("shock model: wall force")
    ax_t.legend(fontsize="small")
    ax_s.plot(ds.slope_deg, ds.force_peak, "o-", label="model: peak")
    ax_s.plot(ds.slope_deg, ds.force_residual, "s-", label="model: residual")
    k = float(ds.k_hydrostatic) if "k_hydrostatic" in ds else 1.0
    c_d = float(ds.c_hydrodynamic) if "c_hydrodynamic" in ds else 1.0
    ax_s.plot(ds.slope_deg, ds.force_hydrostatic.max("time"), "--", label=f"hydrostatic ($k$ = {k:g}), peak of $h_1$")
    ax_s.plot(ds.slope_deg, ds.force_hydrodynamic.max("time"), ":", label=f"hydrodynamic ($C_d$ = {c_d:g}), peak")
    ax_s.set(xlabel=scene_label("slope_deg"), ylabel="force (N)")
    ax_s.set_title("peak and residual force")
    legend_below(ax_s)
    letter_panels((ax_t, ax_s))
    return save(fig, path, dpi=120)


def run(config_path: str | Path, out_dir: str | Path) -> tuple[Path, Path]:
    """Load a config, evaluate it, write ``model.nc`` and ``model.png`` into ``out_dir``.

    Parameters
    ----------
    config_path : str or Path
        The model-sweep config (:func:`load_config`).
    out_dir : str or Path
        The directory written into (made, with its parents, if missing).

    Returns
    -------
    tuple of Path
        The netCDF file and the figure.

    Raises
    ------
    ConfigError
        The config is invalid (:func:`load_config`).
    """
    config = load_config(config_path)
    ds = evaluate(config)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    nc, png = out_dir / "model.nc", out_dir / "model.png"
    write_netcdf(ds, nc, title=SWEEP_TITLE, source=SWEEP_SOURCE)
    plot_model_sweep(ds, png)
    for slope, peak, residual in zip(ds.slope_deg.values, ds.force_peak.values, ds.force_residual.values):
        log.info("slope %5.1f deg: peak %8.1f N, residual %8.1f N", slope, peak, residual)
    return nc, png
